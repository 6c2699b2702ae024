//! The JSON Schemas of what paracord prints, generated from the Rust types
//! that print it: `paracord schema --output solve|inspect|report|bench`,
//! kept in `schemas/` beside the scenario schema and checked by
//! `tests/offline/schema.rs` (the checked-in files must be the generated text, and
//! real outputs must validate against them).
//!
//! The schemas describe what is written, not what would be accepted: a field
//! is required unless it may be left out, an optional value that is written
//! as `null` says so, and no object may hold a field its type does not
//! declare (`additionalProperties: false`), so a field added to an output
//! type without regenerating the schema fails the tests.

use schemars::generate::SchemaSettings;
use schemars::transform::{transform_subschemas, Transform};
use schemars::{JsonSchema, Schema};

/// A JSON output of paracord that has a schema.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Output {
    /// `paracord solve --json`.
    Solve,
    /// `paracord inspect --json`.
    Inspect,
    /// The run report of `paracord demo --json`.
    Report,
    /// The file `paracord bench --json FILE` writes.
    Bench,
}

impl Output {
    /// Every output, in the order of the `--output` values.
    pub const ALL: [Output; 4] = [Output::Solve, Output::Inspect, Output::Report, Output::Bench];

    /// The `--output` value.
    pub fn name(self) -> &'static str {
        match self {
            Output::Solve => "solve",
            Output::Inspect => "inspect",
            Output::Report => "report",
            Output::Bench => "bench",
        }
    }

    /// The file under `schemas/` that holds the schema.
    pub fn file_name(self) -> String {
        format!("{}.schema.json", self.name())
    }

    /// The schema's title: the command that prints the output.
    fn title(self) -> &'static str {
        match self {
            Output::Solve => "paracord solve --json",
            Output::Inspect => "paracord inspect --json",
            Output::Report => "paracord demo --json (run report)",
            Output::Bench => "paracord bench --json FILE",
        }
    }
}

/// Marks every object schema that lists its properties as closed: a field
/// not declared is an error.
#[derive(Clone, Copy, Debug)]
struct ClosedObjects;

impl Transform for ClosedObjects {
    fn transform(&mut self, schema: &mut Schema) {
        if let Some(object) = schema.as_object_mut() {
            if object.contains_key("properties") && !object.contains_key("additionalProperties") {
                object.insert("additionalProperties".into(), false.into());
            }
        }
        transform_subschemas(self, schema);
    }
}

fn schema_of<T: JsonSchema>(title: &str) -> serde_json::Value {
    let generator = SchemaSettings::draft2020_12()
        .for_serialize()
        .with_transform(ClosedObjects)
        .into_generator();
    let mut schema = generator.into_root_schema_for::<T>();
    schema.insert("title".into(), title.into());
    schema.to_value()
}

/// The JSON Schema of `output`.
pub(crate) fn json_schema(output: Output) -> serde_json::Value {
    let title = output.title();
    match output {
        Output::Solve => schema_of::<super::output::SolveOutput>(title),
        Output::Inspect => schema_of::<super::output::InspectOutput>(title),
        Output::Report => schema_of::<crate::fleet::report::RunReport>(title),
        Output::Bench => schema_of::<crate::bench::BenchResults>(title),
    }
}

/// The JSON Schema of `output` as the pretty-printed text kept at
/// `schemas/NAME.schema.json` (see [`Output::file_name`]).
pub fn json_schema_text(output: Output) -> String {
    let mut text = serde_json::to_string_pretty(&json_schema(output)).unwrap_or_default();
    text.push('\n');
    text
}
