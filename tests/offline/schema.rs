//! The JSON Schemas in `schemas/` are the ones the code generates.
//!
//! `scenario.schema.json` accepts every bundled scenario and rejects
//! structural mistakes. The schemas of what paracord prints
//! (`solve.schema.json`, `inspect.schema.json`, `report.schema.json`,
//! `bench.schema.json`) accept real outputs of the binary (`solve --json` on
//! every bundled scenario, `inspect --json`, `demo --json` runs; the one
//! `bench --quick --json` run of the suite is checked against
//! `bench.schema.json` in `tests/fleet/bench_quick.rs`), and reject those
//! outputs once a value has the wrong type or an object holds a field its
//! type does not declare.

use crate::support::harness;

use std::path::{Path, PathBuf};
use std::time::Duration;

use crate::support::output_schema::{
    assert_rejects_mutations, assert_valid, errors, output_schema, output_schema_file, output_validator,
    read_json,
};
use harness::{one_fleet_at_a_time, root, TestCommand, TestDir};
use paracord::cli::schema::Output;
use serde_json::Value;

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
        ("free-unknown-lattice.json", "/lattice"),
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
    for file in json_files(&bad) {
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

// ---------------------------------------------------------------------------
// The schemas of what paracord prints
// ---------------------------------------------------------------------------

/// A `paracord demo` run on a short fixture (a few seconds); against hangs.
const DEMO_DEADLINE: Duration = Duration::from_secs(120);

/// `paracord ARGS` in the crate root under the harness's default deadline
/// (a watchdog that kills it and fails the test).
fn paracord(args: &[&str]) -> harness::Output {
    harness::paracord(args)
}

#[test]
fn checked_in_output_schemas_are_the_generated_schemas_byte_for_byte() {
    for output in Output::ALL {
        let file = output_schema_file(output);
        let on_disk = std::fs::read_to_string(&file).unwrap_or_default();
        let generated = paracord::cli::schema::json_schema_text(output);
        assert!(
            on_disk == generated,
            "{} is out of date with the code; regenerate it with\n\n    \
             cargo run --release -- schema --output {} > schemas/{}\n",
            file.display(),
            output.name(),
            output.file_name()
        );
    }
}

#[test]
fn output_schemas_are_valid_draft_2020_12_schemas() {
    for output in Output::ALL {
        let schema = output_schema(output);
        assert_eq!(
            schema["$schema"],
            "https://json-schema.org/draft/2020-12/schema",
            "{}",
            output.file_name()
        );
        assert!(
            jsonschema::meta::is_valid(&schema),
            "{} fails its meta-schema",
            output.file_name()
        );
        output_validator(output);
    }
}

#[test]
fn schema_command_prints_every_schema() {
    let out = paracord(&["schema"]);
    out.assert_success();
    assert!(
        out.stdout == paracord::model::scenario::json_schema_text(),
        "`paracord schema` no longer prints the scenario schema"
    );
    for output in Output::ALL {
        let out = paracord(&["schema", "--output", output.name()]);
        out.assert_success();
        assert!(
            out.stdout == paracord::cli::schema::json_schema_text(output),
            "`paracord schema --output {}` is not the generated schema",
            output.name()
        );
    }
    let out = paracord(&["schema", "--output", "nonsense"]);
    assert_eq!(out.code(), Some(2), "{}", out.describe());
}

#[test]
fn solve_json_of_a_fleet_of_several_groups_validates_against_the_solve_schema() {
    let validator = output_validator(Output::Solve);
    let path = root()
        .join("tests/data/groups/clusters.json")
        .display()
        .to_string();
    for extra in [&[][..], &["--weights", "1,2,3,1,2,3"][..]] {
        let mut args = vec!["solve", path.as_str(), "--json"];
        args.extend_from_slice(extra);
        let out = paracord(&args);
        let json = out.assert_success().stdout_json();
        assert_valid(&validator, Output::Solve, &json, &out.command);
        assert_eq!(
            json["groups"].as_array().map(Vec::len),
            Some(3),
            "{}",
            out.describe()
        );
    }
    // Coordinated groups: `coordinations` and `exact: false`.
    let grid = root()
        .join("tests/data/groups/crossing-grid.json")
        .display()
        .to_string();
    let out = paracord(&["solve", &grid, "--json"]);
    let json = out.assert_success().stdout_json();
    assert_valid(&validator, Output::Solve, &json, &out.command);
    assert!(
        json["coordinations"][0]["losses"].is_array(),
        "{}",
        out.describe()
    );
    let mut bad = json.clone();
    bad["coordinations"][0]["selected"] = serde_json::json!(-1);
    assert!(!validator.is_valid(&bad), "a negative selected schedule passes");
}

#[test]
fn solve_json_of_every_bundled_scenario_validates_against_the_solve_schema() {
    let validator = output_validator(Output::Solve);
    let files = json_files(&root().join("scenarios"));
    assert!(
        files.iter().any(|f| read_json(f).get("roadmaps").is_some()),
        "no roadmap scenario bundled"
    );
    for file in &files {
        let path = file.display().to_string();
        let out = paracord(&["solve", &path, "--json"]);
        let json = out.assert_success().stdout_json();
        assert_valid(&validator, Output::Solve, &json, &out.command);
        let strategies = json["strategies"].as_array().expect("strategies");
        assert!(
            !strategies.is_empty() && json["selected"].is_u64(),
            "{}",
            out.describe()
        );

        // Other weights, and another joint state: the second of the first plan.
        let robots = json["robots"].as_array().map_or(0, Vec::len);
        let weights: Vec<String> = (1..=robots).map(|i| i.to_string()).collect();
        let weights = weights.join(",");
        let out = paracord(&["solve", &path, "--json", "--weights", &weights]);
        assert_valid(
            &validator,
            Output::Solve,
            &out.assert_success().stdout_json(),
            &out.command,
        );
        if let Some(next) = strategies[0]["cells"].get(1) {
            let from: Vec<String> = next
                .as_array()
                .expect("cells")
                .iter()
                .map(|c| c.to_string())
                .collect();
            let from = from.join(",");
            let out = paracord(&["solve", &path, "--json", "--from", &from]);
            let json = out.assert_success().stdout_json();
            assert_valid(&validator, Output::Solve, &json, &out.command);
            assert_eq!(json["from"].to_string(), next.to_string(), "{}", out.describe());
        }
    }

    // No collision-free plan: no strategies and no `selected`.
    let no_plan = root().join("tests/data/plots/no-plan.json").display().to_string();
    let out = paracord(&["solve", &no_plan, "--json"]);
    let json = out.assert_success().stdout_json();
    assert_eq!(json["strategies"], Value::Array(vec![]), "{}", out.describe());
    assert!(json.get("selected").is_none(), "{}", out.describe());
    assert_valid(&validator, Output::Solve, &json, &out.command);
}

#[test]
fn solve_schema_rejects_wrong_types_and_unknown_fields() {
    let validator = output_validator(Output::Solve);
    for scenario in ["scenarios/crossing.json", "scenarios/h-map.json"] {
        let out = paracord(&["solve", scenario, "--json"]);
        let json = out.assert_success().stdout_json();
        assert_valid(&validator, Output::Solve, &json, &out.command);
        assert_rejects_mutations(&validator, Output::Solve, &json, 400);
        let mut bad = json.clone();
        bad.as_object_mut().expect("an object").remove("strategies");
        assert!(
            !validator.is_valid(&bad),
            "solve output without strategies passes"
        );
        let mut bad = json.clone();
        bad["collision_model"] = "sometimes".into();
        assert!(!validator.is_valid(&bad), "an unknown collision model passes");
        let mut bad = json;
        bad["strategies"][0]["poses"][0][0] = serde_json::json!([0.0, 0.0]);
        assert!(!validator.is_valid(&bad), "a pose of two numbers passes");
    }
}

#[test]
fn inspect_json_and_solve_json_of_built_tables_validate() {
    let dir = TestDir::new("inspect");
    let inspect = output_validator(Output::Inspect);
    let solve = output_validator(Output::Solve);
    for scenario in ["crossing", "h-map", "demo-three-crossing"] {
        let table = dir.arg(&format!("{scenario}.tbl"));
        let input = format!("scenarios/{scenario}.json");
        paracord(&["build", &input, "-o", &table]).assert_success();

        let out = paracord(&["inspect", &table, "--json"]);
        let json = out.assert_success().stdout_json();
        assert_valid(&inspect, Output::Inspect, &json, &out.command);
        assert_rejects_mutations(&inspect, Output::Inspect, &json, 400);
        let mut bad = json.clone();
        bad["scenario_hash"] = "not hex".into();
        assert!(!inspect.is_valid(&bad), "a scenario hash that is not hex passes");
        let mut bad = json.clone();
        bad["problem"] = "Teleport".into();
        assert!(!inspect.is_valid(&bad), "an unknown problem class passes");
        if scenario == "h-map" {
            assert!(json["robots"][0]["roadmap_nodes"].is_u64(), "{}", out.describe());
        }

        let out = paracord(&["solve", &table, "--json"]);
        assert_valid(
            &solve,
            Output::Solve,
            &out.assert_success().stdout_json(),
            &out.command,
        );
    }
    // A table set: `inspect` adds its groups.
    let set = dir.arg("clusters.set");
    paracord(&["build", "tests/data/groups/clusters.json", "-o", &set]).assert_success();
    let out = paracord(&["inspect", &set, "--json"]);
    let json = out.assert_success().stdout_json();
    assert_eq!(
        json["groups"].as_array().map(|g| g.len()),
        Some(3),
        "{}",
        out.describe()
    );
    assert_valid(&inspect, Output::Inspect, &json, &out.command);
    assert_rejects_mutations(&inspect, Output::Inspect, &json, 400);
    let mut bad = json.clone();
    bad["groups"][0]["robots"] = serde_json::json!("a0");
    assert!(
        !inspect.is_valid(&bad),
        "a group whose robots are not a list passes"
    );
}

#[test]
fn demo_json_run_reports_validate_against_the_report_schema() {
    let lock = one_fleet_at_a_time();
    let validator = output_validator(Output::Report);
    let fixture = root()
        .join("tests/data/fleet/cross-sync.json")
        .display()
        .to_string();
    for (label, extra, exit) in [
        ("arrived", &[][..], 0),
        ("stalled", &["--stall", "east:3", "--deadline", "3"][..], 3),
    ] {
        let fleet = lock.fleet_name(&format!("schema-{label}"));
        let out = TestCommand::paracord()
            .args(["demo", fixture.as_str(), "--json", "--fleet", fleet.as_str()])
            .args(extra)
            .current_dir(root())
            .deadline(DEMO_DEADLINE)
            .run();
        assert_eq!(out.code(), Some(exit), "{}", out.describe());
        let json = out.stdout_json();
        assert_valid(&validator, Output::Report, &json, &out.command);
        assert_rejects_mutations(&validator, Output::Report, &json, 400);
        if label == "stalled" {
            // The robots that did not arrive have no achieved loss or arrival time.
            assert!(json["robots"][0]["achieved_loss"].is_null(), "{}", out.describe());
        }
        let mut bad = json;
        bad["outcome"] = "perhaps".into();
        assert!(!validator.is_valid(&bad), "an unknown outcome passes");
    }
}
