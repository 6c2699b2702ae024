//! The command-line contract of docs/reference.md, checked on the bundled
//! scenarios through the real `paracord` binary: the `solve --json` output,
//! `--from` and `--weights`, `build` + `inspect --json`, solving from a table,
//! and a scenario with no plan.

use crate::support::harness;

use std::path::Path;
use std::time::Duration;

use harness::json::{num, read as read_json, u32s};
use harness::{root, Output, TestCommand, TestDir};
use serde_json::Value;

/// Generous deadline for one run of the binary: a watchdog against hangs, not
/// a performance assertion.
const WATCHDOG: Duration = Duration::from_secs(300);

/// Asserts exit 0 and returns stdout parsed as JSON.
fn json(out: &Output) -> Value {
    assert_eq!(out.code(), Some(0), "command failed:\n{}", out.describe());
    assert!(!out.stderr.contains("panicked"), "{}", out.describe());
    out.stdout_json()
}

/// Runs the binary in `cwd`; kills it and fails the test after [`WATCHDOG`].
fn run_in(cwd: &Path, args: &[&str]) -> Output {
    TestCommand::paracord()
        .args(args)
        .current_dir(cwd)
        .deadline(WATCHDOG)
        .run()
}

/// Runs the binary in the crate root (so `scenarios/x.json` resolves).
fn run(args: &[&str]) -> Output {
    run_in(root(), args)
}

/// The bundled fixed-path scenarios, as paths relative to the crate root
/// (roadmap scenarios have their own contract tests in `tests/offline/roadmaps.rs`).
fn scenarios() -> Vec<String> {
    let files = harness::json::bundled_scenarios(false);
    assert!(!files.is_empty(), "no bundled scenarios");
    files
}

/// What the scenario file says about one robot, computed here from
/// docs/reference.md rather than asked of paracord.
struct RobotFacts {
    name: String,
    /// `n_i`, the goal cell.
    goal: u32,
    /// `[x, y, theta]` of the first and last waypoint.
    first: [f64; 3],
    last: [f64; 3],
}

fn pose_of(waypoint: &Value) -> [f64; 3] {
    let w: Vec<f64> = waypoint.as_array().expect("waypoint").iter().map(num).collect();
    [w[0], w[1], w.get(2).copied().unwrap_or(0.0)]
}

fn robot_facts(scenario: &Value) -> Vec<RobotFacts> {
    let dt = num(&scenario["dt"]);
    scenario["robots"]
        .as_array()
        .expect("robots")
        .iter()
        .map(|r| {
            let path = r["path"].as_array().expect("path");
            let length: f64 = path
                .windows(2)
                .map(|w| {
                    let (a, b) = (pose_of(&w[0]), pose_of(&w[1]));
                    ((b[0] - a[0]).powi(2) + (b[1] - a[1]).powi(2)).sqrt()
                })
                .sum();
            let steps = length / (num(&r["speed"]) * dt);
            let goal = if (steps - steps.round()).abs() < 1e-9 {
                steps.round()
            } else {
                steps.ceil()
            };
            RobotFacts {
                name: r["name"].as_str().expect("name").to_string(),
                goal: goal as u32,
                first: pose_of(&path[0]),
                last: pose_of(&path[path.len() - 1]),
            }
        })
        .collect()
}

fn assert_pose_near(got: &Value, want: [f64; 3], what: &str) {
    let got: Vec<f64> = got.as_array().expect("pose").iter().map(num).collect();
    assert_eq!(got.len(), 3, "{what}: a pose is [x, y, theta], got {got:?}");
    for k in 0..3 {
        assert!(
            (got[k] - want[k]).abs() < 1e-6,
            "{what}: pose {got:?}, expected {want:?}"
        );
    }
}

/// Checks one strategy of `solve --json` against the contract, starting from `from`.
fn check_strategy(label: &str, s: &Value, from: &[u32], facts: &[RobotFacts]) {
    let n = facts.len();
    let cells: Vec<Vec<u32>> = s["cells"].as_array().expect("cells").iter().map(u32s).collect();
    let losses = u32s(&s["losses"]);
    let poses = s["poses"].as_array().expect("poses");
    assert_eq!(losses.len(), n, "{label}: one loss per robot");
    assert!(!cells.is_empty(), "{label}: no cells");
    assert_eq!(cells[0], from, "{label}: cells[0] is not the start state");
    let goal: Vec<u32> = facts.iter().map(|f| f.goal).collect();
    assert_eq!(
        cells[cells.len() - 1],
        goal,
        "{label}: the last cells entry is not the goal"
    );
    for (k, c) in cells.iter().enumerate() {
        assert_eq!(c.len(), n, "{label}: cells[{k}] has {} entries", c.len());
    }
    for (k, w) in cells.windows(2).enumerate() {
        for (i, (&a, &b)) in w[0].iter().zip(&w[1]).enumerate() {
            assert!(
                b == a || b == a + 1,
                "{label}: robot {i} goes from cell {a} to {b} between stages {k} and {}",
                k + 1
            );
        }
    }
    for (i, f) in facts.iter().enumerate() {
        // The stage after which robot i's cell stays at its goal.
        let stays_from = (0..cells.len())
            .rev()
            .take_while(|&k| cells[k][i] == f.goal)
            .last()
            .expect("the last state is the goal");
        assert_eq!(
            losses[i] as usize, stays_from,
            "{label}: losses[{i}] ({}) is not the stage after which {} stays at its goal",
            losses[i], f.name
        );
    }
    assert_eq!(
        poses.len(),
        cells.len(),
        "{label}: one poses entry per cells entry"
    );
    for (k, p) in poses.iter().enumerate() {
        let p = p.as_array().expect("poses[k]");
        assert_eq!(p.len(), n, "{label}: poses[{k}] has {} robots", p.len());
        for (i, pose) in p.iter().enumerate() {
            let xyz = pose.as_array().expect("pose");
            assert_eq!(xyz.len(), 3, "{label}: poses[{k}][{i}] is {pose}");
            assert!(
                xyz.iter().all(|x| x.is_number()),
                "{label}: poses[{k}][{i}] is {pose}"
            );
        }
    }
    for (i, f) in facts.iter().enumerate() {
        if from.iter().all(|&c| c == 0) {
            assert_pose_near(
                &poses[0][i],
                f.first,
                &format!("{label}: {} at the start", f.name),
            );
        }
        assert_pose_near(
            &poses[poses.len() - 1][i],
            f.last,
            &format!("{label}: {} at its goal", f.name),
        );
    }
}

/// Checks the whole `solve --json` output; returns the loss vectors.
fn check_solve_output(label: &str, out: &Value, scenario: &Value, from: &[u32]) -> Vec<Vec<u32>> {
    for key in ["scenario", "robots", "dt", "collision_model", "strategies"] {
        assert!(out.get(key).is_some(), "{label}: no top-level {key:?} in {out}");
    }
    let facts = robot_facts(scenario);
    assert_eq!(out["scenario"], scenario["name"], "{label}: scenario name");
    let names: Vec<&str> = facts.iter().map(|f| f.name.as_str()).collect();
    assert_eq!(out["robots"], serde_json::json!(names), "{label}: robot names");
    assert_eq!(num(&out["dt"]), num(&scenario["dt"]), "{label}: dt");
    let model = scenario
        .get("collision_model")
        .cloned()
        .unwrap_or_else(|| "synchronous".into());
    assert_eq!(out["collision_model"], model, "{label}: collision_model");
    let strategies = out["strategies"].as_array().expect("strategies");
    let losses: Vec<Vec<u32>> = strategies.iter().map(|s| u32s(&s["losses"])).collect();
    for w in losses.windows(2) {
        assert!(
            w[0] < w[1],
            "{label}: strategies not in ascending lexicographic order of losses: {losses:?}"
        );
    }
    for (k, s) in strategies.iter().enumerate() {
        check_strategy(&format!("{label}: strategies[{k}]"), s, from, &facts);
    }
    losses
}

/// Index of the loss vector with the smallest weighted sum, the first among ties.
fn expected_selection(losses: &[Vec<u32>], weights: &[f64]) -> Option<usize> {
    let sum = |l: &Vec<u32>| -> f64 { l.iter().zip(weights).map(|(&x, w)| x as f64 * w).sum() };
    let mut best: Option<(f64, usize)> = None;
    for (k, l) in losses.iter().enumerate() {
        let s = sum(l);
        if best.is_none_or(|(b, _)| s < b) {
            best = Some((s, k));
        }
    }
    best.map(|(_, k)| k)
}

#[test]
fn solve_json_follows_the_interface_on_every_bundled_scenario() {
    for file in scenarios() {
        let scenario = read_json(&file);
        let out = json(&run(&["solve", &file, "--json"]));
        let n = scenario["robots"].as_array().expect("robots").len();
        let losses = check_solve_output(&file, &out, &scenario, &vec![0; n]);
        assert!(!losses.is_empty(), "{file}: a bundled scenario has no strategy");
    }
}

#[test]
fn default_selection_minimises_the_unweighted_sum() {
    for file in scenarios() {
        let out = json(&run(&["solve", &file, "--json"]));
        let losses: Vec<Vec<u32>> = out["strategies"]
            .as_array()
            .expect("strategies")
            .iter()
            .map(|s| u32s(&s["losses"]))
            .collect();
        let n = losses[0].len();
        let expected = expected_selection(&losses, &vec![1.0; n]);
        assert_eq!(
            out["selected"].as_u64().map(|k| k as usize),
            expected,
            "{file}: selected, losses {losses:?}"
        );
    }
}

#[test]
fn from_flag_answers_from_another_state_on_the_way() {
    for file in scenarios() {
        let scenario = read_json(&file);
        let start = json(&run(&["solve", &file, "--json"]));
        let first = &start["strategies"][0];
        let k = 2;
        let via = u32s(&first["cells"][k]);
        let arg = via.iter().map(|c| c.to_string()).collect::<Vec<_>>().join(",");
        let out = json(&run(&["solve", &file, "--json", "--from", &arg]));
        let label = format!("{file} --from {arg}");
        let losses = check_solve_output(&label, &out, &scenario, &via);
        if let Some(from) = out.get("from") {
            assert_eq!(u32s(from), via, "{label}: the `from` field");
        }
        // The rest of the first strategy is a plan from `via`, so some minimal
        // strategy from `via` is at least as good for every robot.
        let tail: Vec<u32> = u32s(&first["losses"])
            .iter()
            .map(|&l| l.saturating_sub(k as u32))
            .collect();
        assert!(
            losses.iter().any(|l| l.iter().zip(&tail).all(|(a, b)| a <= b)),
            "{label}: no strategy is as good as the tail {tail:?} of the start's first strategy: {losses:?}"
        );
    }
}

#[test]
fn weights_flag_changes_the_selected_strategy() {
    let mut changed = false;
    for file in scenarios() {
        let out = json(&run(&["solve", &file, "--json"]));
        let losses: Vec<Vec<u32>> = out["strategies"]
            .as_array()
            .expect("strategies")
            .iter()
            .map(|s| u32s(&s["losses"]))
            .collect();
        let n = losses[0].len();
        let mut seen = Vec::new();
        for favoured in 0..n {
            let weights: Vec<f64> = (0..n).map(|i| if i == favoured { 100.0 } else { 1.0 }).collect();
            let arg = weights
                .iter()
                .map(|w| w.to_string())
                .collect::<Vec<_>>()
                .join(",");
            let out = json(&run(&["solve", &file, "--json", "--weights", &arg]));
            let selected = out["selected"].as_u64().map(|k| k as usize);
            assert_eq!(
                selected,
                expected_selection(&losses, &weights),
                "{file} --weights {arg}: selected, losses {losses:?}"
            );
            seen.push(selected);
        }
        seen.dedup();
        changed |= seen.len() > 1;
    }
    assert!(changed, "no bundled scenario's selection changes with --weights");
}

#[test]
fn built_table_is_described_by_inspect_and_solves_like_the_scenario() {
    let dir = TestDir::new("build-inspect-solve");
    for file in scenarios() {
        let scenario = read_json(&file);
        let facts = robot_facts(&scenario);
        let stem = Path::new(&file)
            .file_stem()
            .and_then(|s| s.to_str())
            .expect("stem");
        let table = dir.join(format!("{stem}.tbl"));
        let table_arg = table.to_str().expect("utf-8 path");
        let built = run(&["build", &file, "-o", table_arg, "--json"]);
        assert_eq!(built.code(), Some(0), "{}", built.describe());

        let info = json(&run(&["inspect", table_arg, "--json"]));
        for key in [
            "format_version",
            "robots",
            "states",
            "valid_states",
            "entries",
            "bytes",
            "build_seconds",
        ] {
            assert!(
                info.get(key).is_some(),
                "{file}: inspect --json has no {key:?}: {info}"
            );
        }
        assert_eq!(
            info["format_version"],
            paracord::table::FORMAT_VERSION,
            "{file}: format_version"
        );
        let robots = info["robots"].as_array().expect("robots");
        assert_eq!(robots.len(), facts.len(), "{file}: robots");
        let mut states = 1u64;
        for (r, f) in robots.iter().zip(&facts) {
            assert_eq!(r["name"], f.name.as_str(), "{file}: robot name");
            assert_eq!(r["cells"], f.goal + 1, "{file}: cells of {}", f.name);
            states *= (f.goal + 1) as u64;
        }
        assert_eq!(info["states"], states, "{file}: states");
        let valid = info["valid_states"].as_u64().expect("valid_states");
        assert!(
            0 < valid && valid <= states,
            "{file}: {valid} valid of {states} states"
        );
        assert!(info["entries"].as_u64().expect("entries") >= 1, "{file}: entries");
        let size = std::fs::metadata(&table).expect("the table exists").len();
        assert_eq!(info["bytes"], size, "{file}: bytes");
        assert!(num(&info["build_seconds"]) >= 0.0, "{file}: build_seconds");

        let from_table = json(&run(&["solve", table_arg, "--json"]));
        let from_scenario = json(&run(&["solve", &file, "--json"]));
        for key in [
            "scenario",
            "robots",
            "dt",
            "collision_model",
            "strategies",
            "selected",
        ] {
            assert_eq!(
                from_table[key], from_scenario[key],
                "{file}: solve TABLE and solve SCENARIO differ in {key:?}"
            );
        }
    }
}

/// Two discs swapping ends of one corridor, head-on: both ends are clear,
/// but neither robot can get past the other.
const HEAD_ON: &str = r#"{
  "name": "head-on-corridor",
  "dt": 0.5,
  "robots": [
    { "name": "west", "shape": { "disc": { "radius": 0.4 } }, "speed": 1.0, "path": [[0.0, 0.0], [4.0, 0.0]] },
    { "name": "east", "shape": { "disc": { "radius": 0.4 } }, "speed": 1.0, "path": [[4.0, 0.0], [0.0, 0.0]] }
  ]
}
"#;

#[test]
fn scenario_without_a_plan_exits_zero_with_no_strategies_and_says_so() {
    let dir = TestDir::new("no-plan");
    std::fs::write(dir.join("head-on.json"), HEAD_ON).expect("write the scenario");
    let built = run_in(&dir, &["build", "head-on.json", "-o", "head-on.tbl", "--json"]);
    assert_eq!(built.code(), Some(0), "{}", built.describe());
    for input in ["head-on.json", "head-on.tbl"] {
        let out = run_in(&dir, &["solve", input, "--json"]);
        let json = json(&out);
        assert_eq!(
            json["strategies"],
            serde_json::json!([]),
            "{input}: {}",
            out.describe()
        );
        assert!(
            json.get("selected").is_none_or(|s| s.is_null()),
            "{input}: something was selected"
        );
        assert!(
            out.stderr
                .lines()
                .any(|l| l.starts_with(&format!("{input}: ")) && l.contains("no") && l.contains("plan")),
            "{input}: no sentence on stderr saying there is no plan:\n{}",
            out.describe()
        );
    }
}
