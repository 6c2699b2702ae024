//! The schemas of what paracord prints (`schemas/*.schema.json`, one per
//! [`Output`]), applied to real outputs of the binary: valid as printed, and
//! strict, so a value of the wrong type or a field its object does not
//! declare fails. Shared by `tests/offline/schema.rs` and the one
//! `bench --quick` run in `tests/fleet/bench_quick.rs`.

use super::harness::root;

use std::path::{Path, PathBuf};

use paracord::cli::schema::Output;
use serde_json::Value;

/// A JSON file, read and parsed (a failure names the file).
pub fn read_json(file: &Path) -> Value {
    let text =
        std::fs::read_to_string(file).unwrap_or_else(|e| panic!("cannot read {}: {e}", file.display()));
    serde_json::from_str(&text).unwrap_or_else(|e| panic!("{} is not JSON: {e}", file.display()))
}

/// Every way `instance` fails `validator`, each as "pointer: message".
pub fn errors(validator: &jsonschema::Validator, instance: &Value) -> Vec<String> {
    validator
        .iter_errors(instance)
        .map(|e| format!("{}: {e}", e.instance_path))
        .collect()
}

pub fn output_schema_file(output: Output) -> PathBuf {
    root().join("schemas").join(output.file_name())
}

pub fn output_schema(output: Output) -> Value {
    read_json(&output_schema_file(output))
}

pub fn output_validator(output: Output) -> jsonschema::Validator {
    let file = output_schema_file(output);
    jsonschema::validator_for(&output_schema(output))
        .unwrap_or_else(|e| panic!("{} is not a valid JSON Schema: {e}", file.display()))
}

/// Fails unless `instance` validates against the schema of `output`.
pub fn assert_valid(validator: &jsonschema::Validator, output: Output, instance: &Value, what: &str) {
    let errs = errors(validator, instance);
    assert!(
        errs.is_empty(),
        "{what} fails {}:\n{}",
        output.file_name(),
        errs.join("\n")
    );
}

/// RFC 6901 pointer of an object key.
fn pointer_key(k: &str) -> String {
    k.replace('~', "~0").replace('/', "~1")
}

/// Every leaf (number, string, boolean) and every object of `v`, by pointer.
fn walk(v: &Value, at: String, leaves: &mut Vec<(String, Value)>, objects: &mut Vec<String>) {
    match v {
        Value::Object(m) => {
            objects.push(at.clone());
            for (k, x) in m {
                walk(x, format!("{at}/{}", pointer_key(k)), leaves, objects);
            }
        }
        Value::Array(a) => {
            for (i, x) in a.iter().enumerate() {
                walk(x, format!("{at}/{i}"), leaves, objects);
            }
        }
        Value::Null => {}
        leaf => leaves.push((at, leaf.clone())),
    }
}

/// A value of the wrong type for `leaf`: a string for a number, a number for
/// a string, a string for a boolean.
fn wrong_type(leaf: &Value) -> Value {
    match leaf {
        Value::Number(n) => Value::String(n.to_string()),
        Value::String(_) => Value::from(7),
        _ => Value::String("true".into()),
    }
}

/// The schema is strict on `instance`, a real output it accepts: every value
/// (up to `limit` of them, spread over the whole output) given the wrong
/// type fails validation at that value, and so does every object given a
/// field its type does not declare.
pub fn assert_rejects_mutations(
    validator: &jsonschema::Validator,
    output: Output,
    instance: &Value,
    limit: usize,
) {
    let (mut leaves, mut objects) = (Vec::new(), Vec::new());
    walk(instance, String::new(), &mut leaves, &mut objects);
    assert!(
        !leaves.is_empty(),
        "{}: nothing to mutate in {instance}",
        output.name()
    );
    let stride = leaves.len().div_ceil(limit).max(1);
    for (at, leaf) in leaves.iter().step_by(stride) {
        let mut bad = instance.clone();
        *bad.pointer_mut(at).expect("a leaf found by walk") = wrong_type(leaf);
        let errs = errors(validator, &bad);
        assert!(
            errs.iter().any(|e| e.starts_with(&format!("{at}:"))),
            "{}: {at} = {} (a {} replaced) passes, or fails elsewhere:\n{}",
            output.file_name(),
            wrong_type(leaf),
            if leaf.is_number() { "number" } else { "value" },
            errs.join("\n")
        );
    }
    for at in &objects {
        let mut bad = instance.clone();
        bad.pointer_mut(at)
            .and_then(Value::as_object_mut)
            .expect("an object found by walk")
            .insert("not_a_field".into(), Value::from(1));
        assert!(
            !validator.is_valid(&bad),
            "{}: an unknown field at {at:?} passes",
            output.file_name()
        );
    }
}
