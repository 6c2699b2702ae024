//! The JSON Schema in `schemas/scenario.schema.json` is the one the code
//! generates, accepts every bundled scenario, and rejects structural mistakes.

use std::path::{Path, PathBuf};

use serde_json::Value;

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

fn schema_file() -> PathBuf {
    root().join("schemas").join("scenario.schema.json")
}

fn checked_in_schema() -> Value {
    let text = std::fs::read_to_string(schema_file())
        .unwrap_or_else(|e| panic!("cannot read {}: {e}", schema_file().display()));
    serde_json::from_str(&text).unwrap_or_else(|e| panic!("{} is not JSON: {e}", schema_file().display()))
}

fn validator() -> jsonschema::Validator {
    jsonschema::validator_for(&checked_in_schema())
        .unwrap_or_else(|e| panic!("{} is not a valid JSON Schema: {e}", schema_file().display()))
}

fn read_json(file: &Path) -> Value {
    let text =
        std::fs::read_to_string(file).unwrap_or_else(|e| panic!("cannot read {}: {e}", file.display()));
    serde_json::from_str(&text).unwrap_or_else(|e| panic!("{} is not JSON: {e}", file.display()))
}

/// The `.json` files of a directory, sorted.
fn json_files(dir: &Path) -> Vec<PathBuf> {
    let mut files: Vec<PathBuf> = std::fs::read_dir(dir)
        .unwrap_or_else(|e| panic!("cannot list {}: {e}", dir.display()))
        .map(|e| e.expect("directory entry").path())
        .filter(|p| p.extension().is_some_and(|x| x == "json"))
        .collect();
    files.sort();
    files
}

fn errors(validator: &jsonschema::Validator, instance: &Value) -> Vec<String> {
    validator
        .iter_errors(instance)
        .map(|e| format!("{}: {e}", e.instance_path))
        .collect()
}

#[test]
fn checked_in_schema_is_the_generated_schema_byte_for_byte() {
    let on_disk = std::fs::read_to_string(schema_file()).unwrap_or_default();
    let generated = paracord::model::scenario::json_schema_text();
    assert!(
        on_disk == generated,
        "{} is out of date with the code; regenerate it with\n\n    \
         cargo run --release -- schema > schemas/scenario.schema.json\n",
        schema_file().display()
    );
}

#[test]
fn schema_is_a_valid_draft_2020_12_schema() {
    let schema = checked_in_schema();
    assert_eq!(schema["$schema"], "https://json-schema.org/draft/2020-12/schema");
    assert!(
        jsonschema::meta::is_valid(&schema),
        "the schema fails its meta-schema"
    );
    validator();
}

#[test]
fn every_bundled_scenario_validates_against_the_schema_and_loads() {
    let validator = validator();
    let files = json_files(&root().join("scenarios"));
    assert!(!files.is_empty(), "no scenarios/*.json found");
    for file in files {
        let errs = errors(&validator, &read_json(&file));
        assert!(
            errs.is_empty(),
            "{} fails the schema:\n{}",
            file.display(),
            errs.join("\n")
        );
        if let Err(e) = paracord::model::scenario::load(&file) {
            panic!(
                "{} validates against the schema but does not load:\n{e}",
                file.display()
            );
        }
    }
}

#[test]
fn structurally_bad_fixtures_fail_the_schema() {
    let validator = validator();
    let bad = root().join("tests").join("data").join("bad");
    for (fixture, where_) in [
        ("unknown-top-level-field.json", ""),
        ("unknown-robot-field.json", "/robots/1"),
        ("speed-wrong-type.json", "/robots/1/speed"),
        ("nan-dt.json", "/dt"),
        ("missing-speed.json", "/robots/1"),
        ("missing-name.json", ""),
        ("waypoint-with-four-numbers.json", "/robots/1/path/1"),
        ("unknown-shape.json", "/robots/1/shape"),
        ("unknown-collision-model.json", "/collision_model"),
        ("scenario-as-array.json", ""),
    ] {
        let instance = read_json(&bad.join(fixture));
        let errs = errors(&validator, &instance);
        assert!(!errs.is_empty(), "bad/{fixture} passes the schema");
        assert!(
            errs.iter().any(|e| e.starts_with(&format!("{where_}:"))),
            "bad/{fixture}: no schema error at {where_:?}:\n{}",
            errs.join("\n")
        );
    }
}

#[test]
fn schema_is_never_stricter_than_the_loader() {
    // Whatever the schema rejects, `scenario::load` must reject too; otherwise
    // the schema would turn away files paracord accepts. (The reverse need not
    // hold: the loader also checks values, e.g. that speeds are positive.)
    let validator = validator();
    let bad = root().join("tests").join("data").join("bad");
    let known_bug = ["scenario-as-array.json"]; // see tests/bad_input.rs
    for file in json_files(&bad) {
        if known_bug.iter().any(|k| file.ends_with(k)) {
            continue;
        }
        let Ok(instance) = serde_json::from_str::<Value>(&std::fs::read_to_string(&file).unwrap_or_default())
        else {
            continue; // not JSON at all: nothing for the schema to say
        };
        if !validator.is_valid(&instance) {
            assert!(
                paracord::model::scenario::load(&file).is_err(),
                "{} fails the schema but loads",
                file.display()
            );
        }
    }
}
