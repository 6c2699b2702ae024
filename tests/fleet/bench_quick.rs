//! `paracord bench --quick` through the real binary: every suite runs, its
//! JSON holds together and validates against `schemas/bench.schema.json`
//! (strictly: wrong types and unknown fields fail). The suite's one quick
//! bench run, since it takes half a minute. Speed is never asserted here; the figures
//! belong to the benchmark report, and this only keeps the suites from
//! rotting.

use crate::support::harness;
use crate::support::output_schema::{assert_rejects_mutations, assert_valid, output_validator};

use std::time::Duration;

use harness::{TestCommand, TestDir};
use paracord::cli::schema::Output;
use serde_json::Value;

/// A watchdog against a hung peer, not a speed limit: quick mode takes well
/// under a minute in release builds, a few minutes in debug builds.
const WATCHDOG: Duration = Duration::from_secs(900);

/// Every object with a `p50_ns` (a latency) or a `median_ns` (a summary),
/// with the path that leads to it.
fn distributions<'a>(v: &'a Value, path: String, out: &mut Vec<(String, &'a Value)>) {
    match v {
        Value::Object(m) => {
            if m.contains_key("p50_ns") || m.contains_key("median_ns") {
                out.push((path.clone(), v));
            }
            for (k, x) in m {
                distributions(x, format!("{path}.{k}"), out);
            }
        }
        Value::Array(a) => {
            for (i, x) in a.iter().enumerate() {
                distributions(x, format!("{path}[{i}]"), out);
            }
        }
        _ => {}
    }
}

fn u(v: &Value, key: &str, path: &str) -> u64 {
    v.get(key)
        .and_then(Value::as_u64)
        .unwrap_or_else(|| panic!("{path}.{key}: missing or not a whole number in {v}"))
}

fn cases<'a>(results: &'a Value, suite: &str) -> &'a Vec<Value> {
    let cases = results[suite]["cases"]
        .as_array()
        .unwrap_or_else(|| panic!("{suite}.cases: missing"));
    assert!(!cases.is_empty(), "{suite}.cases: empty");
    cases
}

#[test]
fn quick_bench_runs_every_suite_and_writes_ordered_percentiles() {
    // The fleet suite starts a real fleet.
    let _one = harness::one_fleet_at_a_time();
    let dir = TestDir::new("bench-quick");
    let json = dir.join("bench.json");
    let svg = dir.join("svg");
    let output = TestCommand::paracord()
        .arg("bench")
        .arg("--quick")
        .arg("--json")
        .arg(&json)
        .arg("--svg")
        .arg(&svg)
        .deadline(WATCHDOG)
        .run();
    let stdout = &output.stdout;
    assert!(
        output.success(),
        "paracord bench --quick failed:\n{}",
        output.describe()
    );

    let text = std::fs::read_to_string(&json).expect("reading the --json file");
    let results: Value = serde_json::from_str(&text).expect("the --json file is JSON");
    let validator = output_validator(Output::Bench);
    assert_valid(&validator, Output::Bench, &results, &output.command);
    assert_rejects_mutations(&validator, Output::Bench, &results, 600);
    let mut bad = results.clone();
    bad["ipc"]["cases"][0]["rate"] = "10Hz".into();
    assert!(!validator.is_valid(&bad), "an unknown IPC rate passes");
    // Fleet: a real four-robot run, every stage decided, percentiles ordered.
    let fleet = &results["fleet"];
    assert_eq!(
        fleet["outcome"], "arrived",
        "the bench fleet did not arrive: {fleet}"
    );
    assert_eq!(u(fleet, "robots", "fleet"), 4);
    for key in ["boundary_to_command", "progress_to_command"] {
        let l = &fleet[key];
        assert!(u(l, "count", key) > 0, "{key}: no decisions in {fleet}");
        let f = |k: &str| {
            l[k].as_f64()
                .unwrap_or_else(|| panic!("{key}.{k} missing in {fleet}"))
        };
        assert!(
            f("p50_us") <= f("p99_us") && f("p99_us") <= f("max_us"),
            "{key}: unordered {l}"
        );
    }
    assert_eq!(results["quick"], Value::Bool(true));
    assert!(results["command"]
        .as_str()
        .is_some_and(|c| c.starts_with("paracord bench")));
    for suite in ["ipc", "lookup", "attach", "solver", "fleet", "roadmap"] {
        assert!(results[suite].is_object(), "suite {suite} missing from {text}");
        assert!(
            stdout.contains("| "),
            "the report on stdout has no Markdown table:\n{stdout}"
        );
    }

    let mut found = Vec::new();
    distributions(&results, "$".into(), &mut found);
    assert!(found.len() >= 20, "only {} distributions in {text}", found.len());
    for (path, d) in &found {
        assert!(u(d, "count", path) > 0, "{path}: count 0");
        if d.get("p50_ns").is_some() {
            let (p50, p99, p999, max) = (
                u(d, "p50_ns", path),
                u(d, "p99_ns", path),
                u(d, "p99_9_ns", path),
                u(d, "max_ns", path),
            );
            assert!(
                p50 <= p99 && p99 <= p999 && p999 <= max,
                "{path}: percentiles out of order: {d}"
            );
            assert!(p50 > 0, "{path}: a latency of 0 ns: {d}");
        } else {
            let (min, med, max) = (
                u(d, "min_ns", path),
                u(d, "median_ns", path),
                u(d, "max_ns", path),
            );
            assert!(min <= med && med <= max, "{path}: summary out of order: {d}");
        }
    }

    // IPC: every message path, rate and wait mode, over the three transports.
    let ipc = cases(&results, "ipc");
    assert_eq!(ipc.len(), 2 * 3 * 2 * 3, "ipc cases: {ipc:?}");
    for transport in ["iceoryx2", "unix-socket", "iceoryx2-raw"] {
        for path in ["command", "progress"] {
            for rate in ["100Hz", "1kHz", "flat-out"] {
                for wait in ["busy-poll", "event"] {
                    assert!(
                        ipc.iter().any(|c| c["transport"] == transport
                            && c["path"] == path
                            && c["rate"] == rate
                            && c["wait"] == wait),
                        "no ipc case {transport} {path} {rate} {wait}"
                    );
                }
            }
        }
    }
    let comparisons = results["ipc"]["comparisons"].as_array().expect("ipc.comparisons");
    assert_eq!(comparisons.len(), 12);
    assert!(comparisons
        .iter()
        .all(|c| c["p99_speedup"].as_f64().is_some_and(|r| r > 0.0)));
    // Each comparison holds the raw reference's own figures and the ratios to them.
    for c in comparisons {
        let (p50, p99) = (u(c, "raw_p50_ns", "ipc"), u(c, "raw_p99_ns", "ipc"));
        assert!(0 < p50 && p50 <= p99, "raw iceoryx2 p50 {p50} p99 {p99}: {c}");
        let ratio = c["vs_raw_p99"].as_f64().expect("vs_raw_p99");
        let expected = u(c, "iceoryx2_p99_ns", "ipc") as f64 / p99 as f64;
        assert!(
            (ratio - expected).abs() <= 1e-9 * expected,
            "vs_raw_p99 {ratio}, from the figures {expected}"
        );
    }

    // Lookup: a small and a large table.
    let lookup = cases(&results, "lookup");
    assert!(lookup.len() >= 2);
    assert!(lookup
        .iter()
        .all(|c| u(c, "states", "lookup") > 0 && u(c, "bytes", "lookup") > 0));

    // Attach: both ways to the first lookup, on tables that grow.
    let attach = cases(&results, "attach");
    assert!(attach.len() >= 2);
    let bytes: Vec<u64> = attach.iter().map(|c| u(c, "bytes", "attach")).collect();
    assert!(bytes.windows(2).all(|w| w[0] < w[1]), "attach sizes {bytes:?}");
    assert!(attach
        .iter()
        .all(|c| c["speedup"].as_f64().is_some_and(|r| r > 0.0)));

    // Solver: 2, 3 and 4 robots, with positive throughput.
    let solver = cases(&results, "solver");
    for n in [2, 3, 4] {
        assert!(
            solver.iter().any(|c| c["robots"] == n),
            "solver has no {n}-robot case"
        );
    }
    assert!(solver
        .iter()
        .all(|c| c["dp_states_per_s"].as_f64().is_some_and(|r| r > 0.0) && u(c, "states", "solver") > 0));

    // Free motion: each lattice with both tables, states the product of the
    // cells, the navigation function 6 bytes per state (cost u32 + action
    // u16) plus the cell poses and graphs, the Pareto table more.
    let free = cases(&results, "free");
    let f = |c: &Value, k: &str| {
        c[k].as_f64()
            .unwrap_or_else(|| panic!("free.{k}: missing or not a number in {c}"))
    };
    for (side, robots) in [(16u64, 2u64), (8, 3), (32, 2)] {
        let of = |kind: &str| {
            free.iter()
                .find(|c| c["kind"] == kind && c["side"] == side && c["robots"] == robots)
                .unwrap_or_else(|| panic!("free: no {kind} case {side}x{side}, {robots} robots in {free:?}"))
        };
        let (pareto, nav) = (of("pareto"), of("navigation"));
        for c in [pareto, nav] {
            let cells: Vec<u64> = c["cells"]
                .as_array()
                .expect("free.cells")
                .iter()
                .map(|x| x.as_u64().expect("free.cells: whole numbers"))
                .collect();
            assert_eq!(cells, vec![side * side; robots as usize], "free cells: {c}");
            let states = u(c, "states", "free");
            assert_eq!(states, cells.iter().product::<u64>(), "free states: {c}");
            let (valid, entries) = (u(c, "valid_states", "free"), u(c, "entries", "free"));
            assert!(0 < valid && valid < states, "free valid_states: {c}");
            // An open workspace: every valid state reaches the goal.
            assert!(entries >= valid, "free entries: {c}");
            let bytes = u(c, "table_bytes", "free");
            assert!(
                (f(c, "bytes_per_state") - bytes as f64 / states as f64).abs() < 1e-9,
                "free bytes_per_state: {c}"
            );
            assert!(
                f(c, "pairwise_s") > 0.0 && f(c, "dp_s") > 0.0,
                "free seconds: {c}"
            );
            let rate = f(c, "dp_states_per_s");
            assert!(
                (rate * f(c, "dp_s") / states as f64 - 1.0).abs() < 1e-6,
                "free dp_states_per_s: {c}"
            );
            assert!(
                u(c, "peak_rss_bytes", "free") > bytes,
                "free peak below the table: {c}"
            );
            assert!(u(c, "runs", "free") >= 1);
        }
        assert_eq!(u(nav, "entries", "free"), u(nav, "valid_states", "free"), "{nav}");
        assert_eq!(
            nav["weights"].as_array().map(Vec::len),
            Some(robots as usize),
            "{nav}"
        );
        let nav_bps = f(nav, "bytes_per_state");
        assert!((6.0..8.0).contains(&nav_bps), "navigation bytes per state: {nav}");
        if u(nav, "states", "free") >= 1 << 20 {
            assert!(nav_bps < 6.5, "navigation bytes per state on 1 M states: {nav}");
        }
        assert!(
            f(pareto, "bytes_per_state") > nav_bps + 6.0,
            "the Pareto table is not larger than the navigation function: {pareto} vs {nav}"
        );
    }
    let skipped = results["free"]["skipped"].as_array().expect("free.skipped");
    assert!(
        skipped.iter().any(|k| k["kind"] == "navigation"
            && k["side"] == 32
            && k["robots"] == 3
            && k["reason"].as_str().is_some_and(|r| r.contains("--huge"))),
        "free.skipped does not name the --huge case: {skipped:?}"
    );
    assert!(
        stdout.contains("## Free motion") && stdout.contains("| navigation function | 32×32 | 2 |"),
        "the report has no free-motion table:\n{stdout}"
    );

    // Scale: warehouse fleets of 4, 8 and 16 robots; every method's sum of
    // losses at least the sum of shortest times and at least its makespan;
    // the exact table for 4 robots only, never worse than the others.
    let scale = cases(&results, "scale");
    let sizes: Vec<u64> = scale.iter().map(|c| u(c, "robots", "scale")).collect();
    assert_eq!(sizes, vec![4, 8, 16], "scale sizes");
    for c in scale {
        let runs = c["runs"].as_array().expect("scale.runs");
        let methods: Vec<&str> = runs
            .iter()
            .map(|r| r["method"].as_str().expect("method"))
            .collect();
        let want: &[&str] = if u(c, "robots", "scale") <= 4 {
            &["coordinated", "prioritised", "exact"]
        } else {
            &["coordinated", "prioritised"]
        };
        assert_eq!(methods, want, "scale methods: {c}");
        let bound = u(c, "lower_bound", "scale");
        for r in runs {
            let sum = u(r, "sum_of_losses", "scale");
            assert!(sum >= bound && sum >= u(r, "makespan", "scale"), "scale run: {r}");
        }
        if let Some(exact) = runs.iter().find(|r| r["method"] == "exact") {
            let best = u(exact, "sum_of_losses", "scale");
            assert!(
                runs.iter().all(|r| u(r, "sum_of_losses", "scale") >= best),
                "an exact minimal strategy under equal weights is beaten: {c}"
            );
        }
    }
    assert!(
        stdout.contains("## Scale"),
        "the report has no scale table:\n{stdout}"
    );

    for plot in ["ipc.svg", "lookup.svg", "attach.svg", "solver.svg", "scale.svg"] {
        let s = std::fs::read_to_string(svg.join(plot)).unwrap_or_else(|e| panic!("{plot}: {e}"));
        assert!(
            s.starts_with("<svg") && s.trim_end().ends_with("</svg>"),
            "{plot} is not an SVG document"
        );
    }
}
