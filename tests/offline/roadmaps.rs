//! The command-line contract for roadmap scenarios (docs/reference.md, "Roadmap
//! scenarios" and "solve --json output"): every bundled roadmap scenario
//! solves into strategies whose poses start at the start nodes, end at the
//! goal nodes, move at most one step of `speed * dt` per stage, and whose
//! losses are what the scenario's loss convention says of the walk; tables
//! built from them answer the same; `import movingai` writes scenarios that
//! solve. Property tests against an independent search are in
//! `tests/offline/roadmap_properties.rs`.

use crate::support::harness;

use harness::json::{num, u32s};
use harness::{paracord as run, paracord_ok as run_ok, root, TestDir};
use serde_json::Value;

/// The bundled roadmap scenarios.
fn roadmap_scenarios() -> Vec<String> {
    let v = harness::json::bundled_scenarios(true);
    assert!(
        v.len() >= 3,
        "expected the bundled roadmap scenarios, found {v:?}"
    );
    v
}

/// Robot `r`'s roadmap object in scenario `sc` (named or inline).
fn roadmap_of<'a>(sc: &'a Value, r: &'a Value) -> &'a Value {
    match &r["roadmap"] {
        Value::String(name) => &sc["roadmaps"][name.as_str()],
        inline => inline,
    }
}

fn node_at(map: &Value, node: &Value) -> [f64; 2] {
    let p = &map["nodes"][node.as_str().expect("node name")];
    [num(&p[0]), num(&p[1])]
}

#[test]
fn solve_json_of_every_roadmap_scenario_walks_from_the_start_nodes_to_the_goal_nodes() {
    for file in roadmap_scenarios() {
        let sc: Value = harness::json::read(&file);
        let out: Value = serde_json::from_str(&run_ok(&["solve", &file, "--json"])).expect("solve json");
        let robots = sc["robots"].as_array().expect("robots");
        let dt = num(&sc["dt"]);
        let arrival = sc["loss"] == "arrival";
        let strategies = out["strategies"].as_array().expect("strategies");
        assert!(!strategies.is_empty(), "{file}: no strategies");
        let losses: Vec<Vec<u32>> = strategies.iter().map(|s| u32s(&s["losses"])).collect();
        for w in losses.windows(2) {
            assert!(
                w[0] < w[1],
                "{file}: losses not ascending and distinct: {losses:?}"
            );
        }
        for (k, s) in strategies.iter().enumerate() {
            let poses = s["poses"].as_array().expect("poses");
            let cells = s["cells"].as_array().expect("cells");
            assert_eq!(
                poses.len(),
                cells.len(),
                "{file} strategy {k}: poses and cells per stage"
            );
            for (i, r) in robots.iter().enumerate() {
                let map = roadmap_of(&sc, r);
                let (start, goal) = (node_at(map, &r["start"]), node_at(map, &r["goal"]));
                let at = |stage: usize| -> [f64; 2] {
                    let p = &poses[stage][i];
                    [num(&p[0]), num(&p[1])]
                };
                let near = |a: [f64; 2], b: [f64; 2]| (a[0] - b[0]).hypot(a[1] - b[1]) < 1e-9;
                assert!(
                    near(at(0), start),
                    "{file} strategy {k}: robot {i} does not start at its start node"
                );
                assert!(
                    near(at(poses.len() - 1), goal),
                    "{file} strategy {k}: robot {i} does not end at its goal node"
                );
                // One step per stage at most: no further than speed * dt (straight-line).
                let step = num(&r["speed"]) * dt;
                for st in 1..poses.len() {
                    let (a, b) = (at(st - 1), at(st));
                    assert!(
                        (a[0] - b[0]).hypot(a[1] - b[1]) <= step + 1e-9,
                        "{file} strategy {k}: robot {i} jumps {:?} -> {:?} at stage {st}",
                        a,
                        b
                    );
                }
                // The loss is what the convention says of this walk.
                let cell = |st: usize| cells[st][i].as_u64().expect("cell");
                let goal_cell = cell(cells.len() - 1);
                let stages = cells.len() - 1;
                let want = if arrival {
                    (0..stages)
                        .rev()
                        .find(|&st| cell(st) != goal_cell)
                        .map_or(0, |st| st + 1) as u32
                } else {
                    (0..stages)
                        .filter(|&st| !(cell(st) == goal_cell && cell(st + 1) == goal_cell))
                        .count() as u32
                };
                assert_eq!(losses[k][i], want, "{file} strategy {k}: robot {i}'s loss");
            }
        }
    }
}

#[test]
fn h_map_has_exactly_two_symmetric_minimal_strategies() {
    let out: Value =
        serde_json::from_str(&run_ok(&["solve", "scenarios/h-map.json", "--json"])).expect("json");
    let losses: Vec<Vec<u32>> = out["strategies"]
        .as_array()
        .expect("strategies")
        .iter()
        .map(|s| u32s(&s["losses"]))
        .collect();
    assert_eq!(losses.len(), 2, "{losses:?}");
    assert_eq!(
        losses[0],
        [losses[1][1], losses[1][0]],
        "not symmetric: {losses:?}"
    );
    assert_ne!(losses[0][0], losses[0][1], "one of them must wait: {losses:?}");
}

#[test]
fn roadmap_table_answers_like_the_scenario_and_inspect_describes_it() {
    let dir = TestDir::new("table");
    for file in roadmap_scenarios() {
        let table = dir.join("t.paracord");
        let t = table.to_str().expect("utf-8");
        run_ok(&["build", &file, "-o", t]);
        let from_table = run_ok(&["solve", t, "--json"]);
        let from_scenario = run_ok(&["solve", &file, "--json"]);
        assert_eq!(
            from_table, from_scenario,
            "{file}: table and scenario answer differently"
        );
        let inspect: Value = serde_json::from_str(&run_ok(&["inspect", t, "--json"])).expect("inspect json");
        assert_eq!(inspect["problem"], "Roadmaps", "{file}");
        let sc: Value = harness::json::read(&file);
        let loss = sc.get("loss").and_then(|l| l.as_str()).unwrap_or("time_away");
        assert_eq!(inspect["loss"], loss, "{file}");
        let out: Value = serde_json::from_str(&from_table).expect("json");
        let first = &out["strategies"][0]["cells"];
        let last = &out["strategies"][0]["cells"][first.as_array().expect("cells").len() - 1];
        for (i, r) in inspect["robots"].as_array().expect("robots").iter().enumerate() {
            assert_eq!(r["start_cell"], first[0][i], "{file}: robot {i} start cell");
            assert_eq!(r["goal_cell"], last[i], "{file}: robot {i} goal cell");
        }
        // --from another state on the way answers with the rest of that walk.
        let mid = &first[first.as_array().expect("cells").len() / 2];
        let from = u32s(mid)
            .iter()
            .map(|c| c.to_string())
            .collect::<Vec<_>>()
            .join(",");
        let rest: Value =
            serde_json::from_str(&run_ok(&["solve", t, "--json", "--from", &from])).expect("json");
        assert!(
            !rest["strategies"].as_array().expect("strategies").is_empty(),
            "{file}: nothing from {from}"
        );
    }
}

#[test]
fn imported_movingai_instance_is_a_roadmap_scenario_that_solves() {
    let dir = TestDir::new("import");
    let out = dir.join("tiny.json");
    let o = out.to_str().expect("utf-8");
    let imported = run(&[
        "import",
        "movingai",
        "tests/data/movingai/tiny-4x4.map",
        "tests/data/movingai/tiny-4x4.scen",
        "--agents",
        "3",
        "-o",
        o,
    ]);
    let stderr = &imported.stderr;
    assert_eq!(imported.code(), Some(0), "import failed: {stderr}");
    assert!(
        stderr.contains("3 agents on 14 free cells"),
        "import said: {stderr}"
    );
    let sc: Value = serde_json::from_str(&std::fs::read_to_string(&out).expect("written")).expect("json");
    assert_eq!(sc["loss"], "arrival");
    assert_eq!(sc["robots"].as_array().expect("robots").len(), 3);
    let solved: Value = serde_json::from_str(&run_ok(&["solve", o, "--json"])).expect("json");
    let strategies = solved["strategies"].as_array().expect("strategies");
    assert!(!strategies.is_empty(), "no strategies for the imported instance");
    // Each agent's loss is at least its single-agent shortest path (the scen's last column).
    let scen = std::fs::read_to_string(root().join("tests/data/movingai/tiny-4x4.scen")).expect("scen");
    let optimal: Vec<u32> = scen
        .lines()
        .skip(1)
        .take(3)
        .map(|l| {
            l.split_whitespace()
                .last()
                .expect("length")
                .parse::<f64>()
                .expect("number") as u32
        })
        .collect();
    for s in strategies {
        for (l, o) in u32s(&s["losses"]).iter().zip(&optimal) {
            assert!(l >= o, "loss {l} below the single-agent optimum {o}");
        }
    }
}

#[test]
fn damaged_roadmap_sections_are_refused_or_checked_never_a_panic() {
    use paracord::table::{self, TableView};
    let sc = paracord::model::scenario::load(&root().join("scenarios/h-map.json")).expect("scenario");
    let built = paracord::build::build(&sc, Default::default(), &paracord::progress::Silent).expect("build");
    let bytes = table::to_bytes(built.parts());
    let view = TableView::parse(&bytes).expect("intact table parses");
    let section = view
        .meta()
        .sections
        .iter()
        .find(|s| s.name == "roadmap")
        .expect("a roadmap section")
        .clone();
    // Where the body starts: the header's body offset (bytes 24..32).
    let body = u64::from_le_bytes(bytes[24..32].try_into().expect("8 bytes")) as usize;
    let (start, len) = (body + section.offset as usize, section.len as usize);
    assert!(len > 0);
    let (mut refused, mut accepted) = (0, 0);
    for k in 0..len {
        for bit in [0u8, 3, 7] {
            let mut damaged = bytes.clone();
            damaged[start + k] ^= 1 << bit;
            // Parsing skips the body checksum (files are verified on load);
            // whatever it accepts must still be safe to follow.
            match TableView::parse(&damaged) {
                Err(_) => refused += 1,
                Ok(v) => {
                    accepted += 1;
                    let _ = paracord::table::select::all_from(&v, v.start_state());
                    assert!(
                        v.verify_body().is_err(),
                        "a flipped bit at {k} passed the body checksum"
                    );
                }
            }
        }
    }
    assert!(
        refused > 0,
        "no damaged roadmap section was refused ({accepted} accepted)"
    );
}
