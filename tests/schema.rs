//! The JSON Schemas in `schemas/` are the ones the code generates.
//!
//! `scenario.schema.json` accepts every bundled scenario and rejects
//! structural mistakes. The schemas of what paracord prints
//! (`solve.schema.json`, `inspect.schema.json`, `report.schema.json`,
//! `bench.schema.json`) accept real outputs of the binary (`solve --json` on
//! every bundled scenario, `inspect --json`, `demo --json` runs,
//! `bench --quick --json`), and reject those outputs once a value has the
//! wrong type or an object holds a field its type does not declare.

use std::os::unix::process::CommandExt;
use std::path::{Path, PathBuf};
use std::process::{Command, ExitStatus, Stdio};
use std::sync::{Mutex, MutexGuard};
use std::time::{Duration, Instant};

use paracord::cli::schema::Output;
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

// ---------------------------------------------------------------------------
// The schemas of what paracord prints
// ---------------------------------------------------------------------------

const BIN: &str = env!("CARGO_BIN_EXE_paracord");

/// A short command (`solve`, `build`, `inspect`, `schema`); against hangs.
const TOOL_WATCHDOG: Duration = Duration::from_secs(300);
/// A `paracord demo` run on a short fixture (a few seconds).
const DEMO_WATCHDOG: Duration = Duration::from_secs(120);
/// `paracord bench --quick` (well under a minute in release builds).
const BENCH_WATCHDOG: Duration = Duration::from_secs(900);

/// The tests that start fleets (demo, bench) hold this: one at a time.
static FLEET: Mutex<()> = Mutex::new(());

fn one_fleet_at_a_time() -> MutexGuard<'static, ()> {
    FLEET.lock().unwrap_or_else(|e| e.into_inner())
}

fn output_schema_file(output: Output) -> PathBuf {
    root().join("schemas").join(output.file_name())
}

fn output_schema(output: Output) -> Value {
    read_json(&output_schema_file(output))
}

fn output_validator(output: Output) -> jsonschema::Validator {
    let file = output_schema_file(output);
    jsonschema::validator_for(&output_schema(output))
        .unwrap_or_else(|e| panic!("{} is not a valid JSON Schema: {e}", file.display()))
}

/// A scratch directory for one test.
fn scratch(test: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("paracord-test-schema-{test}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("creating the scratch directory");
    dir
}

/// What a finished `paracord` run printed.
struct Finished {
    status: ExitStatus,
    stdout: String,
    stderr: String,
    command: String,
}

impl Finished {
    fn describe(&self) -> String {
        format!(
            "`{}` exited with {}\n--- stdout\n{}\n--- stderr\n{}",
            self.command, self.status, self.stdout, self.stderr
        )
    }

    /// Its stdout as JSON.
    fn json(&self) -> Value {
        serde_json::from_str(&self.stdout)
            .unwrap_or_else(|e| panic!("stdout is not JSON ({e}):\n{}", self.describe()))
    }

    fn assert_success(&self) -> &Finished {
        assert!(self.status.success(), "{}", self.describe());
        self
    }
}

/// Runs `paracord ARGS` in the crate root, its output going to files in
/// `dir`; kills it (and every process it started: it leads its own process
/// group) and fails if it runs longer than `limit`.
fn paracord(dir: &Path, label: &str, args: &[&str], limit: Duration) -> Finished {
    let command = format!("paracord {}", args.join(" "));
    let (out, err) = (dir.join(format!("{label}.out")), dir.join(format!("{label}.err")));
    let file =
        |p: &Path| std::fs::File::create(p).unwrap_or_else(|e| panic!("creating {}: {e}", p.display()));
    let mut child = Command::new(BIN)
        .args(args)
        .current_dir(root())
        .stdin(Stdio::null())
        .stdout(file(&out))
        .stderr(file(&err))
        .process_group(0)
        .spawn()
        .unwrap_or_else(|e| panic!("starting `{command}`: {e}"));
    let started = Instant::now();
    let read = |p: &Path| std::fs::read_to_string(p).unwrap_or_default();
    let status = loop {
        if let Some(status) = child.try_wait().expect("waiting for paracord") {
            break status;
        }
        if started.elapsed() > limit {
            let _ = Command::new("kill")
                .args(["-KILL", "--", &format!("-{}", child.id())])
                .stderr(Stdio::null())
                .status();
            let _ = child.kill();
            let _ = child.wait();
            panic!(
                "watchdog: `{command}` still running after {limit:?}; killed\n--- stderr\n{}",
                read(&err)
            );
        }
        std::thread::sleep(Duration::from_millis(20));
    };
    Finished {
        status,
        stdout: read(&out),
        stderr: read(&err),
        command,
    }
}

/// Fails unless `instance` validates against the schema of `output`.
fn assert_valid(validator: &jsonschema::Validator, output: Output, instance: &Value, what: &str) {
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
fn assert_rejects_mutations(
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
    let dir = scratch("command");
    let out = paracord(&dir, "scenario", &["schema"], TOOL_WATCHDOG);
    out.assert_success();
    assert!(
        out.stdout == paracord::model::scenario::json_schema_text(),
        "`paracord schema` no longer prints the scenario schema"
    );
    for output in Output::ALL {
        let out = paracord(
            &dir,
            output.name(),
            &["schema", "--output", output.name()],
            TOOL_WATCHDOG,
        );
        out.assert_success();
        assert!(
            out.stdout == paracord::cli::schema::json_schema_text(output),
            "`paracord schema --output {}` is not the generated schema",
            output.name()
        );
    }
    let out = paracord(
        &dir,
        "unknown",
        &["schema", "--output", "nonsense"],
        TOOL_WATCHDOG,
    );
    assert_eq!(out.status.code(), Some(2), "{}", out.describe());
}

#[test]
fn solve_json_of_every_bundled_scenario_validates_against_the_solve_schema() {
    let dir = scratch("solve");
    let validator = output_validator(Output::Solve);
    let files = json_files(&root().join("scenarios"));
    assert!(
        files.iter().any(|f| read_json(f).get("roadmaps").is_some()),
        "no roadmap scenario bundled"
    );
    for file in &files {
        let path = file.display().to_string();
        let out = paracord(&dir, "solve", &["solve", &path, "--json"], TOOL_WATCHDOG);
        let json = out.assert_success().json();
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
        let out = paracord(
            &dir,
            "weights",
            &["solve", &path, "--json", "--weights", &weights],
            TOOL_WATCHDOG,
        );
        assert_valid(
            &validator,
            Output::Solve,
            &out.assert_success().json(),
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
            let out = paracord(
                &dir,
                "from",
                &["solve", &path, "--json", "--from", &from],
                TOOL_WATCHDOG,
            );
            let json = out.assert_success().json();
            assert_valid(&validator, Output::Solve, &json, &out.command);
            assert_eq!(json["from"].to_string(), next.to_string(), "{}", out.describe());
        }
    }

    // No collision-free plan: no strategies and no `selected`.
    let no_plan = root().join("tests/data/plots/no-plan.json").display().to_string();
    let out = paracord(&dir, "no-plan", &["solve", &no_plan, "--json"], TOOL_WATCHDOG);
    let json = out.assert_success().json();
    assert_eq!(json["strategies"], Value::Array(vec![]), "{}", out.describe());
    assert!(json.get("selected").is_none(), "{}", out.describe());
    assert_valid(&validator, Output::Solve, &json, &out.command);
}

#[test]
fn solve_schema_rejects_wrong_types_and_unknown_fields() {
    let dir = scratch("solve-strict");
    let validator = output_validator(Output::Solve);
    for scenario in ["scenarios/crossing.json", "scenarios/h-map.json"] {
        let out = paracord(&dir, "solve", &["solve", scenario, "--json"], TOOL_WATCHDOG);
        let json = out.assert_success().json();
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
    let dir = scratch("inspect");
    let inspect = output_validator(Output::Inspect);
    let solve = output_validator(Output::Solve);
    for scenario in ["crossing", "h-map", "demo-three-crossing"] {
        let table = dir.join(format!("{scenario}.tbl")).display().to_string();
        let input = format!("scenarios/{scenario}.json");
        paracord(&dir, "build", &["build", &input, "-o", &table], TOOL_WATCHDOG).assert_success();

        let out = paracord(&dir, "inspect", &["inspect", &table, "--json"], TOOL_WATCHDOG);
        let json = out.assert_success().json();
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

        let out = paracord(&dir, "solve", &["solve", &table, "--json"], TOOL_WATCHDOG);
        assert_valid(&solve, Output::Solve, &out.assert_success().json(), &out.command);
    }
}

#[test]
fn demo_json_run_reports_validate_against_the_report_schema() {
    let _fleet = one_fleet_at_a_time();
    let dir = scratch("report");
    let validator = output_validator(Output::Report);
    let fixture = root()
        .join("tests/data/fleet/cross-sync.json")
        .display()
        .to_string();
    for (label, extra, exit) in [
        ("arrived", &[][..], 0),
        ("stalled", &["--stall", "east:3", "--deadline", "3"][..], 3),
    ] {
        let fleet = format!("t-schema-{label}-{}", std::process::id());
        let mut args = vec!["demo", fixture.as_str(), "--json", "--fleet", fleet.as_str()];
        args.extend_from_slice(extra);
        let out = paracord(&dir, label, &args, DEMO_WATCHDOG);
        assert_eq!(out.status.code(), Some(exit), "{}", out.describe());
        let json = out.json();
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

#[test]
fn bench_quick_json_validates_against_the_bench_schema() {
    let _fleet = one_fleet_at_a_time();
    let dir = scratch("bench");
    let validator = output_validator(Output::Bench);
    let file = dir.join("bench.json");
    let path = file.display().to_string();
    let out = paracord(
        &dir,
        "bench",
        &["bench", "--quick", "--json", &path],
        BENCH_WATCHDOG,
    );
    out.assert_success();
    let json = read_json(&file);
    for suite in ["ipc", "lookup", "attach", "solver", "fleet", "roadmap"] {
        assert!(json[suite].is_object(), "suite {suite} missing from {json}");
    }
    assert_valid(&validator, Output::Bench, &json, &path);
    assert_rejects_mutations(&validator, Output::Bench, &json, 600);
    let mut bad = json;
    bad["ipc"]["cases"][0]["rate"] = "10Hz".into();
    assert!(!validator.is_valid(&bad), "an unknown IPC rate passes");
}
