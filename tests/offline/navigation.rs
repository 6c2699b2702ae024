//! The weighted navigation function (docs/reference.md, "The navigation
//! function"; paper §V eqs. 20–22), judged against the Pareto table of the
//! same scenario, itself checked against an independent forward search in
//! `tests/offline/free_motion.rs` and `tests/offline/roadmap_properties.rs`:
//!
//! - on random free-motion workspaces (both lattices, both collision models,
//!   obstacles, goal sets of one and of several cells, disc and polygon
//!   bodies; 2 and 3 robots) and on the bundled roadmap scenarios, for random
//!   whole weights: at *every* joint state the stored cost is the least
//!   Σ βᵢ·Lᵢ over the Pareto table's minimal strategies there (or both have
//!   none), and the strategy the navigation function walks from there has
//!   the loss vector of one of those minimal strategies, whose weighted sum
//!   is that cost;
//! - through the command line: `build --weights`, `inspect`, `solve`, and
//!   the refusals (`solve --weights` with other weights).
//!
//! Cases come from fixed seeds; a failure prints the scenario JSON.

use crate::support::free_search;
use crate::support::harness;

use free_search::{random_scenario, Rng};
use paracord::build::{build, BuildOptions};
use paracord::model::pareto::weighted;
use paracord::model::scenario;
use paracord::progress::Silent;
use paracord::table::{self, select, TableView};
use serde_json::Value;

/// Builds `json` into table bytes.
fn table_of(json: &str) -> Result<Vec<u8>, String> {
    let scen = scenario::parse("nav-prop", json).map_err(|e| format!("paracord refused it: {e}"))?;
    let built =
        build(&scen, BuildOptions { threads: 1 }, &Silent).map_err(|e| format!("build failed: {e}"))?;
    Ok(table::to_bytes(built.parts()))
}

/// `json` with loss `time_away` and, when `weights` is given, an objective.
fn with_objective(json: &str, weights: Option<&[u32]>) -> String {
    let mut v: Value = serde_json::from_str(json).expect("scenario JSON");
    v["loss"] = "time_away".into();
    if let Some(w) = weights {
        v["objective"] = serde_json::json!({ "weights": w });
    }
    v.to_string()
}

/// Checks the navigation function of `json` for `weights` against its
/// Pareto table at every joint state; returns the states with a strategy.
fn check_against_pareto(json: &str, weights: &[u32]) -> Result<u64, String> {
    let pareto_bytes = table_of(&with_objective(json, None))?;
    let nav_bytes = table_of(&with_objective(json, Some(weights)))?;
    let pareto = TableView::parse(&pareto_bytes).map_err(|e| e.to_string())?;
    let nav = TableView::parse(&nav_bytes).map_err(|e| e.to_string())?;
    if nav.navigation() != Some(weights) {
        return Err(format!("the table says it was built for {:?}", nav.navigation()));
    }
    if nav.states() != pareto.states() {
        return Err(format!("{} states against {}", nav.states(), pareto.states()));
    }
    let beta: Vec<f64> = weights.iter().map(|w| *w as f64).collect();
    let mut reached = 0;
    for s in 0..pareto.states() {
        let minimal: Vec<Vec<u32>> = select::all_from(&pareto, s)
            .map_err(|e| e.to_string())?
            .into_iter()
            .map(|w| w.losses)
            .collect();
        let best = minimal
            .iter()
            .map(|l| weighted(l.iter().copied(), &beta).round() as u32)
            .min();
        let cost = nav.nav_cost(s).map_err(|e| e.to_string())?;
        if cost != best {
            return Err(format!(
                "state {s} (cells {:?}): navigation cost {cost:?}, least weighted sum of the minimal strategies {best:?} (minimal {minimal:?})",
                pareto.cells(s)
            ));
        }
        let Some(cost) = cost else { continue };
        reached += 1;
        let g = nav.entry_index(s, 0).map_err(|e| e.to_string())?;
        let walked = nav.entry_losses(g).map_err(|e| format!("state {s}: {e}"))?;
        let sum = weighted(walked.iter().copied(), &beta).round() as u32;
        if sum != cost || !minimal.contains(&walked) {
            return Err(format!(
                "state {s} (cells {:?}): the navigation function walks losses {walked:?} (weighted {sum}, cost {cost}); minimal strategies {minimal:?}",
                pareto.cells(s)
            ));
        }
        // The executors' selection takes that one strategy whatever the weights.
        let e = select::select(&nav, s, &[1.0; 8][..nav.meta().robots.len()]).map_err(|e| e.to_string())?;
        if e != Some(0) {
            return Err(format!("state {s}: select gave {e:?}"));
        }
    }
    Ok(reached)
}

fn random_weights(rng: &mut Rng, n: usize) -> Vec<u32> {
    (0..n).map(|_| 1 + rng.below(5) as u32).collect()
}

fn random_cases(robots: usize, cases: u64, seed: u64, max_cells: usize, max_states: usize) {
    let (mut reached, mut unequal) = (0u64, 0u32);
    for k in 0..cases {
        let mut rng = Rng::new(seed.wrapping_mul(1_000_003).wrapping_add(k));
        let (json, _) = random_scenario(&mut rng, robots, max_cells, max_states);
        let weights = random_weights(&mut rng, robots);
        unequal += weights.windows(2).any(|w| w[0] != w[1]) as u32;
        match check_against_pareto(&json, &weights) {
            Ok(r) => reached += r,
            Err(e) => panic!("case {k} (seed {seed}), weights {weights:?}: {e}\nscenario: {json}"),
        }
    }
    assert!(reached > 0 && unequal > 0, "the cases checked nothing");
    eprintln!("{robots} robots, {cases} cases: {reached} joint states with a strategy checked");
}

#[test]
fn two_robot_navigation_functions_give_the_least_weighted_pareto_loss_at_every_state() {
    random_cases(2, 60, 21, 50, 2500);
}

#[test]
fn three_robot_navigation_functions_give_the_least_weighted_pareto_loss_at_every_state() {
    random_cases(3, 15, 22, 14, 2500);
}

fn bundled(name: &str) -> String {
    std::fs::read_to_string(harness::root().join("scenarios").join(name)).expect("bundled scenario")
}

#[test]
fn bundled_roadmap_and_free_motion_scenarios_agree_with_their_pareto_tables() {
    let mut rng = Rng::new(23);
    for name in [
        "three-roadmaps.json",
        "h-map.json",
        "two-rooms.json",
        "doorway-three.json",
    ] {
        let json = bundled(name);
        let n = serde_json::from_str::<Value>(&json).expect("json")["robots"]
            .as_array()
            .expect("robots")
            .len();
        for weights in [
            vec![1; n],
            random_weights(&mut rng, n),
            random_weights(&mut rng, n),
        ] {
            let reached = check_against_pareto(&json, &weights)
                .unwrap_or_else(|e| panic!("{name}, weights {weights:?}: {e}"));
            assert!(reached > 0, "{name}: no state reached");
        }
    }
}

#[test]
fn two_rooms_weights_pick_the_robot_that_goes_first() {
    // Weights [1, 2] make b's stage dearer: b goes through first, a waits.
    for (weights, losses) in [([1u32, 2], [17u32, 12]), ([2, 1], [12, 17])] {
        let bytes = table_of(&with_objective(&bundled("two-rooms.json"), Some(&weights))).expect("build");
        let view = TableView::parse(&bytes).expect("table");
        let g = view
            .entry_index(view.start_state(), 0)
            .expect("a strategy from the start");
        assert_eq!(view.entry_losses(g).expect("walk"), losses, "weights {weights:?}");
        assert_eq!(
            view.nav_cost(view.start_state()).expect("state"),
            Some(weights[0] * losses[0] + weights[1] * losses[1])
        );
    }
}

#[test]
fn build_weights_inspect_and_solve_through_the_command_line() {
    let dir = harness::TestDir::new("nav-cli");
    let table = dir.path().join("two-rooms-nav.table");
    let scenario = harness::root().join("scenarios").join("two-rooms.json");
    let t = table.display().to_string();
    let s = scenario.display().to_string();
    let out = harness::paracord(&["build", &s, "-o", &t, "--weights", "1,2", "--json"]);
    assert!(out.status.success(), "build --weights: {}", out.stderr);
    let summary: Value = serde_json::from_str(&out.stdout).expect("build JSON");
    assert_eq!(summary["start_strategies"], 1);
    // 6 bytes per joint state, plus the cell graphs and poses.
    let per_state = summary["bytes_per_state"].as_f64().expect("bytes_per_state");
    assert!((6.0..20.0).contains(&per_state), "bytes per state {per_state}");

    let out = harness::paracord(&["inspect", &t, "--json"]);
    assert!(out.status.success(), "inspect: {}", out.stderr);
    let inspect: Value = serde_json::from_str(&out.stdout).expect("inspect JSON");
    assert_eq!(inspect["navigation_weights"], serde_json::json!([1, 2]));
    assert_eq!(inspect["weights"], serde_json::json!([1.0, 2.0]));

    let out = harness::paracord(&["solve", &t, "--json"]);
    assert!(out.status.success(), "solve: {}", out.stderr);
    let solved: Value = serde_json::from_str(&out.stdout).expect("solve JSON");
    let strategies = solved["strategies"].as_array().expect("strategies");
    assert_eq!(strategies.len(), 1);
    assert_eq!(strategies[0]["losses"], serde_json::json!([17, 12]));
    assert_eq!(solved["selected"], 0);

    let out = harness::paracord(&["solve", &t, "--weights", "1,1"]);
    assert!(
        !out.status.success(),
        "solve --weights 1,1 on a table built for [1, 2] was accepted"
    );
    assert!(
        out.stderr.contains("--weights 1,1") && out.stderr.contains("built for weights [1, 2]"),
        "{}",
        out.stderr
    );
    // The same weights are fine.
    let out = harness::paracord(&["solve", &t, "--weights", "1,2", "--json"]);
    assert!(out.status.success(), "solve --weights 1,2: {}", out.stderr);
}
