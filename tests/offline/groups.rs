//! Fleets that split into independent groups (docs/reference.md, "Fleets of
//! several groups"): robots whose motions never collide are solved group by
//! group, each group exactly as if it were alone.
//!
//! - The library: a fleet made of a bundled scenario and a far-away copy of
//!   it (fixed paths on both collision models, roadmaps) splits into the two
//!   copies; each group's DP arrays (every joint state, not only the start)
//!   equal those of the scenario built alone; and where one table for the
//!   whole fleet is affordable, its minimal loss vectors from the start are
//!   exactly the product of the groups' sets.
//! - The interaction graph is transitive: a robot joins a group through any
//!   robot it meets, and a robot far from all is a group of its own.
//! - The command line: `solve --json` on a fleet of clusters lists each
//!   cluster's strategies as `solve` gives them for the cluster alone, selects
//!   in each group by its robots' weights, and its joint plan is the groups'
//!   selected plans side by side, clear of collisions at every stage
//!   boundary; `--from` is split by group; `build` of a fleet too large for
//!   one table names its groups; a group without a plan empties the joint
//!   plan and is named; `build` of a fleet that fits one table lists its
//!   groups.

use crate::support::harness;

use std::time::Duration;

use harness::json::{num, u32s};
use harness::{root, Output, TestCommand, TestDir};
use paracord::build::groups::{build_groups, components};
use paracord::build::{build, BuildOptions, Solved};
use paracord::model::scenario::{self, Scenario};
use paracord::progress::Silent;
use paracord::solver::Solution;
use paracord::table::{self, select, TableView};
use serde_json::{json, Value};

const WATCHDOG: Duration = Duration::from_secs(300);

fn run(args: &[&str]) -> Output {
    TestCommand::paracord()
        .args(args)
        .current_dir(root())
        .deadline(WATCHDOG)
        .run()
}

fn solve_json(file: &str, extra: &[&str]) -> Value {
    let mut args = vec!["solve", file, "--json"];
    args.extend_from_slice(extra);
    let out = run(&args);
    out.assert_success();
    out.stdout_json()
}

fn bundled(name: &str) -> Value {
    let text = std::fs::read_to_string(root().join("scenarios").join(name)).expect("bundled scenario");
    serde_json::from_str(&text).expect("bundled scenario is JSON")
}

/// Adds `dx` to the x of every point of a point list `[[x, y, ..], ..]`.
fn shift_points(points: &mut Value, dx: f64) {
    for p in points.as_array_mut().expect("a point list") {
        p[0] = json!(p[0].as_f64().expect("x") + dx);
    }
}

/// The robots of `scenario` moved `dx` metres along x, renamed `NAME+suffix`.
fn shifted_robots(scenario: &Value, dx: f64, suffix: &str) -> Vec<Value> {
    let robots = scenario["robots"].as_array().expect("robots");
    robots
        .iter()
        .map(|r| {
            let mut r = r.clone();
            r["name"] = json!(format!("{}{suffix}", r["name"].as_str().expect("name")));
            if r.get("path").is_some() {
                shift_points(&mut r["path"], dx);
            }
            match r.get_mut("roadmap") {
                // A shared roadmap: the copy's, shifted under the same name + suffix.
                Some(Value::String(name)) => *name = format!("{name}{suffix}"),
                Some(map) => shift_roadmap(map, dx),
                None => {}
            }
            r
        })
        .collect()
}

/// Moves a roadmap `{ "nodes": {..}, "edges": [..] }` `dx` metres along x.
fn shift_roadmap(map: &mut Value, dx: f64) {
    for node in map["nodes"].as_object_mut().expect("nodes").values_mut() {
        node[0] = json!(node[0].as_f64().expect("x") + dx);
    }
    for edge in map["edges"].as_array_mut().expect("edges") {
        if let Some(via) = edge.get_mut(2) {
            shift_points(via, dx);
        }
    }
}

/// `scenario` with its robots and a copy of them `dx` metres away.
fn with_far_copy(scenario: &Value, dx: f64) -> Value {
    let mut fleet = scenario.clone();
    fleet["name"] = json!(format!("{}-twice", scenario["name"].as_str().expect("name")));
    let mut robots = scenario["robots"].as_array().expect("robots").clone();
    robots.extend(shifted_robots(scenario, dx, "b"));
    fleet["robots"] = json!(robots);
    if let Some(maps) = scenario["roadmaps"].as_object() {
        for (name, map) in maps {
            let mut copy = map.clone();
            shift_roadmap(&mut copy, dx);
            fleet["roadmaps"][format!("{name}b")] = copy;
        }
    }
    fleet
}

fn parse(v: &Value) -> Scenario {
    let label = format!("{}.json", v["name"].as_str().expect("name"));
    scenario::parse(&label, &v.to_string()).unwrap_or_else(|e| panic!("{e}"))
}

fn strategies(built: &paracord::build::Built) -> &Solution {
    match &built.solution {
        Solved::Strategies(s) => s,
        Solved::Navigation(_) => panic!("a Pareto table was expected"),
    }
}

/// Minimal loss vectors from the start of a freshly built table.
fn start_losses(built: &paracord::build::Built) -> Vec<Vec<u32>> {
    let bytes = table::to_bytes(built.parts());
    let view = TableView::parse(&bytes).expect("a valid table");
    select::all_from(&view, view.start_state())
        .expect("walks")
        .into_iter()
        .map(|w| w.losses)
        .collect()
}

#[test]
fn a_fleet_of_two_far_apart_copies_is_two_groups_each_solved_exactly_as_alone() {
    let mut cases: Vec<Value> = Vec::new();
    for name in [
        "crossing.json",
        "fig5-three-crossing.json",
        "three-roadmaps.json",
        "h-map.json",
    ] {
        cases.push(bundled(name));
    }
    // Fixed paths under the delay-robust model too.
    let mut robust = bundled("crossing.json");
    robust["collision_model"] = json!("delay_robust");
    robust["name"] = json!("crossing-robust");
    cases.push(robust);

    for base in &cases {
        let alone = parse(base);
        let n = alone.robots.len();
        let fleet = parse(&with_far_copy(base, 1000.0));
        let groups = build_groups(&fleet, BuildOptions::default(), &Silent)
            .expect("the fleet builds")
            .groups;
        let want: Vec<Vec<usize>> = vec![(0..n).collect(), (n..2 * n).collect()];
        let got: Vec<Vec<usize>> = groups.iter().map(|g| g.robots.clone()).collect();
        assert_eq!(got, want, "{}: groups", alone.name);

        let reference = build(&alone, BuildOptions::default(), &Silent).expect("the scenario builds");
        for g in &groups {
            // Every joint state's minimal strategies, their actions and
            // continuations: the whole table, not only the start.
            assert_eq!(
                strategies(&g.built),
                strategies(&reference),
                "{}: group {:?} differs from the scenario solved alone",
                alone.name,
                g.robots
            );
            assert_eq!(g.built.meta.robots.len(), n);
        }

        // One table for the whole fleet (affordable for two copies of two
        // robots): its minimal loss vectors from the start are the product
        // of the groups' sets.
        if n > 2 {
            continue;
        }
        let whole = build(&fleet, BuildOptions::default(), &Silent).expect("the whole fleet builds");
        let own = start_losses(&reference);
        let mut product: Vec<Vec<u32>> = Vec::new();
        for a in &own {
            for b in &own {
                product.push(a.iter().chain(b).copied().collect());
            }
        }
        product.sort();
        assert_eq!(
            start_losses(&whole),
            product,
            "{}: the fleet's Pareto set from the start is not the product of its groups' sets",
            alone.name
        );
    }
}

fn disc(name: &str, path: Value) -> Value {
    json!({"name": name, "shape": {"disc": {"radius": 0.3}}, "speed": 1.0, "path": path})
}

#[test]
fn robots_join_a_group_through_any_robot_they_meet_and_a_lone_robot_is_its_own_group() {
    // r0 and r2 run parallel 4 m apart and never meet; r1 crosses both; r3 is
    // far from everyone; r4 crosses r3 only.
    let fleet = json!({
        "name": "chain",
        "dt": 0.5,
        "robots": [
            disc("r0", json!([[0.0, 0.0], [10.0, 0.0]])),
            disc("r3", json!([[100.0, 0.0], [110.0, 0.0]])),
            disc("r1", json!([[5.0, -5.0], [5.0, 9.0]])),
            disc("r2", json!([[0.0, 4.0], [10.0, 4.0]])),
            disc("r4", json!([[105.0, -5.0], [105.0, 5.0]])),
            disc("r5", json!([[200.0, 0.0], [201.0, 0.0]])),
        ]
    });
    let sc = parse(&fleet);
    let space = paracord::build::space_of(&sc, BuildOptions::default(), &Silent).expect("space");
    assert_eq!(components(&space), vec![vec![0, 2, 3], vec![1, 4], vec![5]]);
}

/// A fleet of disc robots: two crossings far apart and one robot alone.
fn clusters() -> (Value, Vec<Value>) {
    let a = json!({
        "name": "cluster-a",
        "dt": 0.5,
        "robots": [
            disc("a0", json!([[0.0, 0.0], [6.0, 0.0]])),
            disc("a1", json!([[3.0, -3.0], [3.0, 3.0]])),
        ]
    });
    let b = json!({
        "name": "cluster-b",
        "dt": 0.5,
        "robots": [
            disc("b0", json!([[50.0, 0.0], [56.0, 0.0]])),
            disc("b1", json!([[52.0, 0.4], [58.0, 0.4]])),
            disc("b2", json!([[53.0, -4.0], [53.0, 3.0]])),
        ]
    });
    let c = json!({
        "name": "cluster-c",
        "dt": 0.5,
        "robots": [disc("c0", json!([[0.0, 50.0], [4.0, 50.0]]))]
    });
    let mut robots: Vec<Value> = Vec::new();
    // Interleaved, so that groups are not runs of the file's robots.
    for (i, r) in [("a", 0), ("b", 0), ("c", 0), ("a", 1), ("b", 1), ("b", 2)] {
        let cluster = match i {
            "a" => &a,
            "b" => &b,
            _ => &c,
        };
        robots.push(cluster["robots"][r].clone());
    }
    let fleet = json!({"name": "clusters", "dt": 0.5, "robots": robots});
    (fleet, vec![a, b, c])
}

fn write(dir: &TestDir, name: &str, v: &Value) -> String {
    let path = dir.arg(name);
    std::fs::write(&path, serde_json::to_string_pretty(v).expect("json")).expect("write");
    path
}

fn names(v: &Value) -> Vec<String> {
    v.as_array()
        .expect("names")
        .iter()
        .map(|s| s.as_str().expect("a name").to_string())
        .collect()
}

fn weighted(losses: &[u32], weights: &[f64]) -> f64 {
    losses.iter().zip(weights).map(|(l, w)| *l as f64 * w).sum()
}

#[test]
fn solve_lists_each_cluster_as_alone_selects_per_group_and_joins_the_selected_plans() {
    let dir = TestDir::new("groups-solve");
    let (fleet, clusters) = clusters();
    let fleet_file = write(&dir, "clusters.json", &fleet);
    let robots = names(&json!(fleet["robots"]
        .as_array()
        .expect("robots")
        .iter()
        .map(|r| r["name"].clone())
        .collect::<Vec<_>>()));

    for weights in ["1,1,1,1,1,1", "1,3,1,2,1,1", "3,1,1,1,2,1"] {
        let w: Vec<f64> = weights.split(',').map(|x| x.parse().expect("weight")).collect();
        let out = solve_json(&fleet_file, &["--weights", weights]);
        let groups = out["groups"].as_array().expect("groups for a fleet of clusters");
        assert_eq!(groups.len(), 3, "{out:#}");
        assert_eq!(names(&out["robots"]), robots);

        let mut joint_losses = vec![0u32; robots.len()];
        let mut plans: Vec<(Vec<usize>, Vec<Vec<u32>>)> = Vec::new();
        for (g, cluster) in groups.iter().zip(&clusters) {
            assert_eq!(g["exact"], json!(true));
            let members = names(&g["robots"]);
            let alone_names = names(&json!(cluster["robots"]
                .as_array()
                .expect("robots")
                .iter()
                .map(|r| r["name"].clone())
                .collect::<Vec<_>>()));
            assert_eq!(members, alone_names, "groups in the order of their first robot");
            let alone_file = write(
                &dir,
                &format!("{}.json", cluster["name"].as_str().expect("name")),
                cluster,
            );
            let index: Vec<usize> = members
                .iter()
                .map(|m| robots.iter().position(|r| r == m).expect("a fleet robot"))
                .collect();
            let group_weights: Vec<String> = index.iter().map(|&i| w[i].to_string()).collect();
            let alone = solve_json(&alone_file, &["--weights", &group_weights.join(",")]);
            assert_eq!(
                g["strategies"], alone["strategies"],
                "group {members:?}: not the cluster's strategies alone"
            );
            assert_eq!(g["selected"], alone["selected"], "group {members:?}: selected");
            // The selection minimises the group's weighted sum.
            let k = g["selected"].as_u64().expect("selected") as usize;
            let gw: Vec<f64> = index.iter().map(|&i| w[i]).collect();
            let best = g["strategies"]
                .as_array()
                .expect("strategies")
                .iter()
                .map(|s| weighted(&u32s(&s["losses"]), &gw))
                .fold(f64::INFINITY, f64::min);
            assert_eq!(weighted(&u32s(&g["strategies"][k]["losses"]), &gw), best);
            let chosen = &g["strategies"][k];
            for (slot, &i) in index.iter().enumerate() {
                joint_losses[i] = u32s(&chosen["losses"])[slot];
            }
            let cells = plan_cells(chosen);
            plans.push((index, cells));
        }

        // The top level: one joint plan, selected.
        let strategies = out["strategies"].as_array().expect("strategies");
        assert_eq!(strategies.len(), 1, "{out:#}");
        assert_eq!(out["selected"], json!(0));
        let joint = &strategies[0];
        assert_eq!(u32s(&joint["losses"]), joint_losses);
        let cells = plan_cells(joint);
        let longest = plans.iter().map(|(_, c)| c.len()).max().expect("plans");
        assert_eq!(cells.len(), longest);
        for (k, joint_cells) in cells.iter().enumerate() {
            for (index, plan) in &plans {
                for (slot, &i) in index.iter().enumerate() {
                    assert_eq!(
                        joint_cells[i],
                        plan[k.min(plan.len() - 1)][slot],
                        "stage {k} robot {i}"
                    );
                }
            }
        }
        // Clear at every stage boundary: discs of radius 0.3 at least 0.6 apart.
        for (k, poses) in joint["poses"].as_array().expect("poses").iter().enumerate() {
            let p: Vec<(f64, f64)> = poses
                .as_array()
                .expect("poses at a boundary")
                .iter()
                .map(|q| (num(&q[0]), num(&q[1])))
                .collect();
            for a in 0..p.len() {
                for b in a + 1..p.len() {
                    let d = ((p[a].0 - p[b].0).powi(2) + (p[a].1 - p[b].1).powi(2)).sqrt();
                    assert!(
                        d >= 0.6 - 1e-9,
                        "stage {k}: {} and {} {d} m apart",
                        robots[a],
                        robots[b]
                    );
                }
            }
        }
    }
}

#[test]
fn solve_from_a_fleet_state_splits_it_by_group_and_refuses_a_wrong_cell_count() {
    let dir = TestDir::new("groups-from");
    let (fleet, clusters) = clusters();
    let fleet_file = write(&dir, "clusters.json", &fleet);
    // a0 at cell 2, b0 at 1, c0 at 3, a1 at 0, b1 at 2, b2 at 0.
    let out = solve_json(&fleet_file, &["--from", "2,1,3,0,2,0"]);
    assert_eq!(u32s(&out["from"]), vec![2, 1, 3, 0, 2, 0]);
    let a = write(&dir, "a.json", &clusters[0]);
    let alone = solve_json(&a, &["--from", "2,0"]);
    assert_eq!(out["groups"][0]["strategies"], alone["strategies"]);
    let b = write(&dir, "b.json", &clusters[1]);
    let alone = solve_json(&b, &["--from", "1,2,0"]);
    assert_eq!(out["groups"][1]["strategies"], alone["strategies"]);

    let bad = run(&["solve", &fleet_file, "--json", "--from", "1,2"]);
    bad.assert_failure();
    assert!(
        bad.stderr.contains("--from 1,2") && bad.stderr.contains("the fleet has 6 robots"),
        "{}",
        bad.describe()
    );
}

#[test]
fn a_fleet_too_large_for_one_table_solves_by_groups_and_build_names_the_groups() {
    // Three lanes 2 m apart, 200 m long at dt 0.1: 2001 cells each, 8e9 joint
    // states for one table, three groups of 2001 states.
    let dir = TestDir::new("groups-lanes");
    let lanes = json!({
        "name": "three-lanes",
        "dt": 0.1,
        "robots": [
            disc("r0", json!([[0.0, 0.0], [200.0, 0.0]])),
            disc("r1", json!([[0.0, 2.0], [200.0, 2.0]])),
            disc("r2", json!([[0.0, 4.0], [200.0, 4.0]])),
        ]
    });
    let file = write(&dir, "three-lanes.json", &lanes);
    let out = solve_json(&file, &[]);
    let groups = out["groups"].as_array().expect("groups");
    assert_eq!(groups.len(), 3);
    for g in groups {
        let s = g["strategies"].as_array().expect("strategies");
        assert_eq!(s.len(), 1);
        assert_eq!(u32s(&s[0]["losses"]), vec![2000]);
    }
    assert_eq!(u32s(&out["strategies"][0]["losses"]), vec![2000, 2000, 2000]);

    // `build` writes a table set: one table of 2001 states per lane.
    let table = dir.arg("t.table");
    run(&["build", &file, "-o", &table]).assert_success();
    let inspected = run(&["inspect", &table, "--json"]);
    let groups = inspected.assert_success().stdout_json()["groups"].clone();
    assert_eq!(
        groups.as_array().map(|g| g.len()),
        Some(3),
        "{}",
        inspected.describe()
    );
    for (g, name) in groups.as_array().into_iter().flatten().zip(["r0", "r1", "r2"]) {
        assert_eq!(g["robots"], json!([name]));
        assert_eq!(g["states"], json!(2001));
    }
    // One table for the whole fleet is refused, naming the groups.
    let joint = dir.arg("joint.table");
    let built = run(&["build", &file, "-o", &joint, "--joint"]);
    built.assert_failure();
    for needle in [
        "three-lanes.json: robots: ",
        "3 independent groups ([r0], [r1], [r2])",
        "8012006001 joint states",
        "`paracord build` without --joint writes a table set",
    ] {
        assert!(
            built.stderr.contains(needle),
            "{needle:?} missing:\n{}",
            built.describe()
        );
    }
    assert!(
        !std::path::Path::new(&joint).exists(),
        "a refused build wrote {joint}"
    );
}

#[test]
fn a_fleet_of_twenty_four_robots_in_twelve_crossings_solves_each_crossing_as_alone() {
    // More robots than one table holds (8): twelve copies of the bundled
    // crossing, 100 m apart.
    let dir = TestDir::new("groups-24");
    let base = bundled("crossing.json");
    let mut robots: Vec<Value> = Vec::new();
    for k in 0..12 {
        robots.extend(shifted_robots(&base, 100.0 * k as f64, &format!("-{k}")));
    }
    let mut fleet = base.clone();
    fleet["name"] = json!("twelve-crossings");
    fleet["robots"] = json!(robots);
    let file = write(&dir, "twelve-crossings.json", &fleet);
    let out = solve_json(&file, &[]);
    let alone = solve_json("scenarios/crossing.json", &[]);
    let groups = out["groups"].as_array().expect("groups");
    assert_eq!(groups.len(), 12);
    let mut losses: Vec<u32> = Vec::new();
    for (k, g) in groups.iter().enumerate() {
        assert_eq!(names(&g["robots"]), vec![format!("r0-{k}"), format!("r1-{k}")]);
        let got: Vec<(Value, Value)> = g["strategies"]
            .as_array()
            .expect("strategies")
            .iter()
            .map(|s| (s["losses"].clone(), s["cells"].clone()))
            .collect();
        let want: Vec<(Value, Value)> = alone["strategies"]
            .as_array()
            .expect("strategies")
            .iter()
            .map(|s| (s["losses"].clone(), s["cells"].clone()))
            .collect();
        assert_eq!(got, want, "group {k}");
        assert_eq!(g["selected"], alone["selected"]);
        let k = alone["selected"].as_u64().expect("selected") as usize;
        losses.extend(u32s(&alone["strategies"][k]["losses"]));
    }
    assert_eq!(u32s(&out["strategies"][0]["losses"]), losses);
}

#[test]
fn a_group_without_a_plan_empties_the_joint_plan_and_is_named_on_stderr() {
    // b0 and b1 meet head-on on one lane: no plan for them; a0 alone has one.
    let dir = TestDir::new("groups-no-plan");
    let fleet = json!({
        "name": "head-on",
        "dt": 0.5,
        "robots": [
            disc("a0", json!([[0.0, 50.0], [4.0, 50.0]])),
            disc("b0", json!([[0.0, 0.0], [6.0, 0.0]])),
            disc("b1", json!([[6.0, 0.2], [0.0, 0.2]])),
        ]
    });
    let file = write(&dir, "head-on.json", &fleet);
    let out = run(&["solve", &file, "--json"]);
    out.assert_success();
    let json = out.stdout_json();
    assert_eq!(json["strategies"], json!([]), "{}", out.describe());
    assert!(json.get("selected").is_none(), "{}", out.describe());
    let groups = json["groups"].as_array().expect("groups");
    assert_eq!(groups.len(), 2);
    assert_eq!(groups[0]["strategies"].as_array().map(Vec::len), Some(1));
    assert_eq!(groups[1]["strategies"], json!([]));
    assert!(
        out.stderr
            .contains("head-on.json: no collision-free plan takes robots b0, b1 to their goals"),
        "{}",
        out.describe()
    );
}

#[test]
fn build_of_a_fleet_of_groups_writes_a_table_set_or_with_joint_one_table() {
    let dir = TestDir::new("groups-build");
    let file = write(
        &dir,
        "crossing-twice.json",
        &with_far_copy(&bundled("crossing.json"), 1000.0),
    );
    let set = dir.arg("t.set");
    let out = run(&["build", &file, "-o", &set, "--json"]);
    out.assert_success();
    let summary = out.stdout_json();
    let groups = json!([["r0", "r1"], ["r0b", "r1b"]]);
    assert_eq!(summary["groups"], groups, "{}", out.describe());
    assert_eq!(summary["table_set"], json!(true));
    // Each group's table is the crossing's: 121 states, 2 strategies from
    // the start; the fleet has their product.
    let tables = summary["group_tables"].as_array().expect("group_tables");
    assert_eq!(tables.len(), 2);
    for t in tables {
        assert_eq!(
            (t["states"].clone(), t["start_strategies"].clone()),
            (json!(121), json!(2))
        );
    }
    assert_eq!(summary["start_strategies"], json!(4));
    assert_eq!(summary["states"], json!(242));
    let inspected = run(&["inspect", &set, "--json"]).assert_success().stdout_json();
    assert_eq!(inspected["groups"].as_array().map(|g| g.len()), Some(2));
    assert_eq!(inspected["start_strategies"], json!(4));
    let names: Vec<&str> = inspected["robots"]
        .as_array()
        .into_iter()
        .flatten()
        .filter_map(|r| r["name"].as_str())
        .collect();
    assert_eq!(names, ["r0", "r1", "r0b", "r1b"]);
    // `solve` of the set answers as `solve` of the scenario does.
    assert_eq!(solve_json(&set, &[]), solve_json(&file, &[]));
    let text = run(&["build", &file, "-o", &set]);
    assert!(
        text.assert_success()
            .stdout
            .contains("a table set of 2 independent groups"),
        "{}",
        text.describe()
    );

    // A damaged set is refused naming why; a command that reads one table
    // names a set as such.
    let bytes = std::fs::read(&set).expect("the set");
    let cut = dir.arg("cut.set");
    std::fs::write(&cut, &bytes[..bytes.len() - 8]).expect("write");
    let out = run(&["inspect", &cut]);
    assert!(
        out.assert_failure().stderr.contains("truncated"),
        "{}",
        out.describe()
    );
    // plot and replay draw the whole fleet along the joint plan `solve`
    // prints for the set: every robot, each trail as long as that plan.
    let joint = &solve_json(&set, &[])["strategies"][0];
    let losses = u32s(&joint["losses"]);
    let boundaries = joint["cells"].as_array().expect("cells").len();
    let listed = format!(
        "losses [{}]",
        losses.iter().map(u32::to_string).collect::<Vec<_>>().join(", ")
    );
    let ws = dir.arg("ws.svg");
    let out = run(&["plot", &set, "--kind", "workspace", "-o", &ws]);
    assert!(
        out.assert_success().stdout.contains(&listed),
        "{listed}: {}",
        out.describe()
    );
    let svg = std::fs::read_to_string(&ws).expect("the figure");
    assert!(
        svg.contains(r#"data-robots="4" data-strategies="1" data-chosen="0""#),
        "{svg}"
    );
    assert_eq!(svg.matches(r#"<g class="robot""#).count(), 4);
    assert_eq!(
        svg.matches(&format!(
            r#"class="trail" data-strategy="0" data-poses="{boundaries}""#
        ))
        .count(),
        4,
        "every robot's trail spans the joint plan's {boundaries} boundaries"
    );
    let out = run(&["replay", &set, "-o", &dir.arg("r.html")]);
    assert!(
        out.assert_success().stdout.contains(&format!(
            "{listed}, chosen by weights [1, 1, 1, 1] ({} stages)",
            boundaries - 1
        )),
        "{}",
        out.describe()
    );
    // What is of one table is refused for a set, naming it.
    let out = run(&["plot", &set, "--kind", "cost-to-go", "-o", &dir.arg("c.svg")]);
    assert!(
        out.assert_failure()
            .stderr
            .contains("a table set: the cost-to-go figure is of two robots of one table"),
        "{}",
        out.describe()
    );
    let out = run(&[
        "plot",
        &set,
        "--kind",
        "timing",
        "--strategy",
        "1",
        "-o",
        &dir.arg("t.svg"),
    ]);
    assert!(
        out.assert_failure().stderr.contains("--strategy 1:") && out.stderr.contains("is a table set"),
        "{}",
        out.describe()
    );

    // --joint: one table holding the product.
    let joint = dir.arg("t.table");
    let out = run(&["build", &file, "-o", &joint, "--json", "--joint"]);
    let summary = out.assert_success().stdout_json();
    assert_eq!(summary["groups"], groups, "{}", out.describe());
    assert_eq!(summary["table_set"], json!(false));
    assert_eq!(summary["start_strategies"], json!(4));
    assert_eq!(summary["states"], json!(121 * 121));
    let text = run(&["build", &file, "-o", &joint, "--joint"]);
    assert!(
        text.assert_success().stdout.contains(
            "the fleet splits into 2 independent groups ([r0, r1], [r0b, r1b]): this one table (--joint)"
        ),
        "{}",
        text.describe()
    );
    assert!(run(&["inspect", &joint, "--json"])
        .assert_success()
        .stdout_json()
        .get("groups")
        .is_none());
    // One group: no `groups`, one table.
    let one = run(&["build", "scenarios/crossing.json", "-o", &joint, "--json"]);
    let one = one.assert_success().stdout_json();
    assert!(one.get("groups").is_none());
    assert_eq!(one["table_set"], json!(false));
}

// ---------------------------------------------------------------------------
// Coordinated groups: one component too large for one table
// ---------------------------------------------------------------------------

/// Twelve discs (r 0.3, 1 m/s, dt 0.5) on a grid of lanes 2 m apart: six run
/// east (h0..h5) and six north (v0..v5), each 14 m (29 cells), so every east
/// lane crosses every north lane and the twelve robots form one component;
/// starts and goals lie clear of every other lane.
fn crossing_grid() -> Value {
    let mut robots = Vec::new();
    for k in 0..6 {
        let y = 2.0 * k as f64;
        robots.push(disc(&format!("h{k}"), json!([[-2.0, y], [12.0, y]])));
    }
    for k in 0..6 {
        let x = 2.0 * k as f64;
        robots.push(disc(&format!("v{k}"), json!([[x, -2.0], [x, 12.0]])));
    }
    json!({"name": "crossing-grid", "dt": 0.5, "robots": robots})
}

/// A joint plan's cells: per stage boundary, each robot's cell.
fn plan_cells(plan: &Value) -> Vec<Vec<u32>> {
    plan["cells"]
        .as_array()
        .expect("cells")
        .iter()
        .map(u32s)
        .collect()
}

/// Where each robot's centre is over a joint plan on polyline paths (2-D
/// points), moving each stage from one cell to the next at the scenario's
/// speed along the polyline (a shorter last cell is reached early) and
/// halting otherwise: per stage, per robot, 41 points evenly in time.
fn sampled_centres(v: &Value, plan: &Value) -> Vec<Vec<Vec<[f64; 2]>>> {
    let robots = v["robots"].as_array().expect("robots");
    let dt = num(&v["dt"]);
    // Per robot: its polyline's points and its speed.
    let lines: Vec<(Vec<[f64; 2]>, f64)> = robots
        .iter()
        .map(|r| {
            let points = r["path"]
                .as_array()
                .expect("path")
                .iter()
                .map(|p| [num(&p[0]), num(&p[1])])
                .collect();
            (points, num(&r["speed"]))
        })
        .collect();
    let length = |r: usize| {
        let p = &lines[r].0;
        p.windows(2)
            .map(|w| ((w[1][0] - w[0][0]).powi(2) + (w[1][1] - w[0][1]).powi(2)).sqrt())
            .sum::<f64>()
    };
    let lengths: Vec<f64> = (0..robots.len()).map(length).collect();
    // The point at arc length `d` along robot r's polyline.
    let point = |r: usize, mut d: f64| {
        let p = &lines[r].0;
        for w in p.windows(2) {
            let l = ((w[1][0] - w[0][0]).powi(2) + (w[1][1] - w[0][1]).powi(2)).sqrt();
            if d <= l || l == 0.0 {
                let t = if l == 0.0 { 0.0 } else { d / l };
                return [
                    w[0][0] + t * (w[1][0] - w[0][0]),
                    w[0][1] + t * (w[1][1] - w[0][1]),
                ];
            }
            d -= l;
        }
        *p.last().expect("a path")
    };
    let cells = plan_cells(plan);
    let step = |r: usize| lines[r].1 * dt;
    let arc = |r: usize, c: u32| (c as f64 * step(r)).min(lengths[r]);
    (0..cells.len().saturating_sub(1))
        .map(|k| {
            (0..robots.len())
                .map(|r| {
                    let (c0, c1) = (cells[k][r], cells[k + 1][r]);
                    assert!(c1 == c0 || c1 == c0 + 1, "robot {r} jumps from cell {c0} to {c1}");
                    let (s0, s1) = (arc(r, c0), arc(r, c1));
                    (0..=40)
                        .map(|s| point(r, s0 + (s as f64 / 40.0 * step(r)).min(s1 - s0)))
                        .collect()
                })
                .collect()
        })
        .collect()
}

fn dist(a: [f64; 2], b: [f64; 2]) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)).sqrt()
}

/// The smallest distance between the centres of two robots over a joint
/// plan ([`sampled_centres`]), the robots keeping the same clock.
fn min_centre_distance(v: &Value, plan: &Value) -> f64 {
    let mut best = f64::INFINITY;
    for stage in sampled_centres(v, plan) {
        for a in 0..stage.len() {
            for b in a + 1..stage.len() {
                for (pa, pb) in stage[a].iter().zip(&stage[b]) {
                    best = best.min(dist(*pa, *pb));
                }
            }
        }
    }
    best
}

/// The smallest distance between the centres of two robots over a joint
/// plan whatever their relative timing within each stage: every sampled
/// point of one robot's stage against every point of the other's (the
/// regions they sweep, as the delay-robust model judges them).
fn min_swept_distance(v: &Value, plan: &Value) -> f64 {
    let mut best = f64::INFINITY;
    for stage in sampled_centres(v, plan) {
        for a in 0..stage.len() {
            for b in a + 1..stage.len() {
                for pa in &stage[a] {
                    for pb in &stage[b] {
                        best = best.min(dist(*pa, *pb));
                    }
                }
            }
        }
    }
    best
}

#[test]
fn twelve_robots_whose_lanes_all_cross_solve_as_coordinated_groups_without_a_collision() {
    let dir = TestDir::new("groups-grid");
    let grid = crossing_grid();
    let file = write(&dir, "grid.json", &grid);
    // The bundled copy other tests use is this scenario.
    let bundled: Value = serde_json::from_str(
        &std::fs::read_to_string(root().join("tests/data/groups/crossing-grid.json")).expect("fixture"),
    )
    .expect("json");
    assert_eq!(
        bundled, grid,
        "tests/data/groups/crossing-grid.json differs from crossing_grid()"
    );
    let out = solve_json(&file, &[]);
    let names: Vec<String> = names(&out["robots"]);
    // One component of twelve: cut into groups of at most 3, none exact.
    let groups = out["groups"].as_array().expect("groups");
    let mut seen: Vec<String> = Vec::new();
    for g in groups {
        let robots: Vec<String> = g["robots"]
            .as_array()
            .expect("robots")
            .iter()
            .map(|r| r.as_str().expect("name").to_string())
            .collect();
        assert!((1..=3).contains(&robots.len()), "group {robots:?}");
        assert_eq!(g["exact"], json!(false), "{g}");
        assert!(g["selected"].is_u64(), "every group has a plan alone: {g}");
        seen.extend(robots);
    }
    seen.sort();
    let mut all = names.clone();
    all.sort();
    assert_eq!(seen, all, "the groups partition the robots");
    let c = &out["coordinations"][0];
    assert_eq!(c["groups"].as_array().map(|g| g.len()), Some(groups.len()));
    assert!(!c["losses"].as_array().expect("schedules").is_empty());
    // Each group's strategies are its Pareto set alone: the same loss
    // vectors as `solve` of a scenario of just its robots.
    for g in groups {
        let robots = self::names(&g["robots"]);
        let alone = json!({
            "name": "alone",
            "dt": 0.5,
            "robots": grid["robots"]
                .as_array()
                .expect("robots")
                .iter()
                .filter(|r| robots.iter().any(|n| r["name"] == json!(n)))
                .cloned()
                .collect::<Vec<_>>(),
        });
        let alone = solve_json(&write(&dir, "alone.json", &alone), &[]);
        let of = |v: &Value| -> Vec<Vec<u32>> {
            v["strategies"]
                .as_array()
                .expect("strategies")
                .iter()
                .map(|s| u32s(&s["losses"]))
                .collect()
        };
        assert_eq!(of(g), of(&alone), "group {robots:?}: not its Pareto set alone");
    }

    // The joint plan: every robot from its start to its goal, one cell per
    // stage at most, its loss the stage it arrives for good, and no two
    // discs closer than 0.6 m at any time (checked here from the lanes
    // alone, not from paracord's tables).
    let plan = &out["strategies"][0];
    let cells = plan_cells(plan);
    let first = &cells[0];
    let last = cells.last().expect("a plan");
    assert!(first.iter().all(|&c| c == 0), "from the start: {first:?}");
    assert!(last.iter().all(|&c| c == 28), "every lane has 29 cells: {last:?}");
    let losses = u32s(&plan["losses"]);
    for (r, &l) in losses.iter().enumerate() {
        let arrives = cells.iter().position(|b| b[r] == 28).expect("arrives") as u32;
        assert_eq!(l, arrives, "robot {}'s loss", names[r]);
        assert!(l >= 28, "robot {} cannot arrive before 28 stages", names[r]);
    }
    let d = min_centre_distance(&grid, plan);
    assert!(d >= 0.6 - 1e-9, "two discs come {d} m apart (radii 0.3)");

    // In groups of 4 (three super-robots) the plan is collision-free too.
    let fours = solve_json(&file, &["--group-size", "4"]);
    assert_eq!(fours["groups"].as_array().map(|g| g.len()), Some(3), "{fours}");
    let d = min_centre_distance(&grid, &fours["strategies"][0]);
    assert!(d >= 0.6 - 1e-9, "--group-size 4: two discs come {d} m apart");
    // Groups of 1: twelve super-robots are more than one coordination
    // holds, so they are coordinated over levels (pairs of super-robots
    // alone, and so on up); still collision-free, each level's super-robots
    // the unions of the level below's.
    let ones = solve_json(&file, &["--group-size", "1"]);
    let levels = ones["coordinations"][0]["levels"]
        .as_array()
        .expect("levels")
        .clone();
    assert!(levels.len() >= 2, "{}", ones["coordinations"]);
    assert_eq!(levels[0].as_array().map(|l| l.len()), Some(12));
    for pair in levels.windows(2) {
        let below: Vec<Vec<String>> = pair[0]
            .as_array()
            .expect("level")
            .iter()
            .map(self::names)
            .collect();
        for unit in pair[1].as_array().expect("level") {
            let unit = self::names(unit);
            // Every super-robot is a union of whole super-robots below.
            for b in &below {
                let inside = b.iter().filter(|r| unit.contains(r)).count();
                assert!(inside == 0 || inside == b.len(), "{unit:?} splits {b:?}");
            }
        }
        assert!(pair[1].as_array().map(|l| l.len()) < pair[0].as_array().map(|l| l.len()));
    }
    let top = levels.last().and_then(|l| l.as_array()).map(|l| l.len());
    assert_eq!(
        ones["coordinations"][0]["losses"][0].as_array().map(|l| l.len()),
        top,
        "losses are per super-robot of the last level"
    );
    let d = min_centre_distance(&grid, &ones["strategies"][0]);
    assert!(d >= 0.6 - 1e-9, "--group-size 1: two discs come {d} m apart");
    assert!(
        u32s(&ones["strategies"][0]["losses"]).iter().all(|&l| l >= 28),
        "{}",
        ones["strategies"][0]
    );

    // A group size out of range, and a table, are refused.
    let out = run(&["solve", &file, "--group-size", "5"]);
    assert!(
        out.assert_failure()
            .stderr
            .contains("--group-size 5: must be 1 to 4"),
        "{}",
        out.describe()
    );
    // `build` writes one coordinated table for the component (its groups
    // those of `solve`), and solved from that table the selected plan is
    // the one above, with the same losses.
    let table = dir.arg("grid.table");
    let built = run(&["build", &file, "-o", &table, "--json"]);
    let summary = built.assert_success().stdout_json();
    assert_eq!(summary["table_set"], json!(false), "{summary}");
    let g = &summary["group_tables"][0];
    assert_eq!(g["exact"], json!(false), "{summary}");
    assert_eq!(g["levels"][0], c["groups"], "{summary}");
    let from_table = solve_json(&table, &[]);
    let selected = from_table["selected"].as_u64().expect("selected") as usize;
    let chosen = &from_table["strategies"][selected];
    assert_eq!(plan_cells(chosen), cells, "the table's selected plan");
    assert_eq!(u32s(&chosen["losses"]), losses);
    // `inspect` reads it.
    let inspected = run(&["inspect", &table, "--json"]);
    assert_eq!(
        inspected.assert_success().stdout_json()["robots"]
            .as_array()
            .map(|r| r.len()),
        Some(12),
        "{}",
        inspected.describe()
    );
}

#[test]
fn plot_and_replay_of_one_coordinated_component_draw_its_coordinated_table_plan() {
    // The grid as a scenario is one component no exact table holds: plot
    // and replay draw it from its coordinated table (they refused it).
    let dir = TestDir::new("groups-grid-plot");
    let file = write(&dir, "grid.json", &crossing_grid());
    let solved = solve_json(&file, &[]);
    let losses = u32s(&solved["strategies"][0]["losses"]);
    let page = dir.arg("grid.html");
    let out = run(&["replay", &file, "-o", &page]);
    let said = out.assert_success().stdout.clone() + &out.stderr;
    assert!(
        said.contains(&format!("losses {losses:?}")),
        "replay draws solve's selected plan {losses:?}:\n{}",
        out.describe()
    );
    let html = std::fs::read_to_string(&page).expect("replay page");
    for r in names(&solved["robots"]) {
        assert!(
            html.contains(&format!("\"{r}\"")),
            "robot {r} missing from the page"
        );
    }
    let svg = dir.arg("grid.svg");
    run(&["plot", &file, "--kind", "workspace", "-o", &svg]).assert_success();
    assert!(std::fs::read_to_string(&svg).expect("svg").starts_with("<svg"));
}

#[test]
fn a_coordinated_component_and_an_exact_group_build_one_table_set_whose_plan_is_solves_and_plot_draws() {
    // The grid beside a far copy of the bundled crossing: two components,
    // the grid cut into coordinated groups, the crossing exact. `build`
    // writes a table set of one coordinated table and one exact table, and
    // solved from it the joint plan is the scenario's.
    let dir = TestDir::new("groups-mixed");
    let mut fleet = crossing_grid();
    let far = shifted_robots(&bundled("crossing.json"), 1000.0, "-far");
    fleet["robots"].as_array_mut().expect("robots").extend(far);
    fleet["name"] = json!("grid-and-crossing");
    // The fixture tests/fleet/executive.rs runs is this fleet.
    let fixture: Value = serde_json::from_str(
        &std::fs::read_to_string(root().join("tests/data/groups/grid-and-crossing.json")).expect("fixture"),
    )
    .expect("json");
    assert_eq!(fixture, fleet, "tests/data/groups/grid-and-crossing.json differs");
    let file = write(&dir, "mixed.json", &fleet);
    let table = dir.arg("mixed.table");
    let built = run(&["build", &file, "-o", &table, "--json"]);
    let summary = built.assert_success().stdout_json();
    assert_eq!(summary["table_set"], json!(true), "{summary}");
    let kinds: Vec<(usize, Value)> = summary["group_tables"]
        .as_array()
        .expect("group_tables")
        .iter()
        .map(|g| (g["robots"].as_array().map_or(0, |r| r.len()), g["exact"].clone()))
        .collect();
    assert_eq!(kinds, [(12, json!(false)), (2, json!(true))], "{summary}");
    let from_set = solve_json(&table, &[]);
    let from_scenario = solve_json(&file, &[]);
    assert_eq!(
        plan_cells(&from_set["strategies"][0]),
        plan_cells(&from_scenario["strategies"][0]),
        "the set's joint plan"
    );
    assert_eq!(
        from_set["strategies"][0]["losses"],
        from_scenario["strategies"][0]["losses"]
    );
    // plot and replay of the scenario draw the set `build` writes for it:
    // the same figure and page as of the set file, every robot along the
    // joint plan; what is of one table is refused naming the set it builds.
    for (kind, out) in [("workspace", "svg"), ("timing", "svg"), ("replay", "html")] {
        let draw = |input: &str, name: &str| {
            let file = dir.arg(&format!("{name}-{kind}.{out}"));
            let args: Vec<&str> = match kind {
                "replay" => vec!["replay", input, "-o", &file],
                _ => vec!["plot", input, "--kind", kind, "-o", &file],
            };
            let said = run(&args).assert_success().stdout.clone();
            let text = std::fs::read_to_string(&file).expect("the drawing");
            // What is said names the files; the rest must be the same.
            let plain = |t: &str| t.replace(&file, "OUTPUT").replace(input, "INPUT");
            (plain(&said), plain(&text))
        };
        let (said_set, from_set) = draw(&table, "set");
        let (said_scenario, from_scenario) = draw(&file, "scenario");
        assert_eq!(said_scenario, said_set, "{kind}: what plot/replay say");
        assert!(
            from_scenario == from_set,
            "{kind} of the scenario differs from the set's"
        );
        if out == "svg" {
            assert!(
                from_set.contains(r#"data-robots="14""#),
                "{kind}: not every robot drawn"
            );
        }
    }
    let out = run(&[
        "plot",
        &file,
        "--kind",
        "timing",
        "--strategy",
        "0",
        "-o",
        &dir.arg("s.svg"),
    ]);
    assert!(
        out.assert_failure().stderr.contains("--strategy 0: ")
            && out.stderr.contains("builds as a table set of 2 groups"),
        "{}",
        out.describe()
    );
}

#[test]
fn coordinated_groups_of_a_delay_robust_fleet_keep_the_swept_regions_apart() {
    // The 12-robot grid in the delay-robust model: every stage of the
    // coordinated plan keeps every two robots' swept regions apart (checked
    // from the lanes over every pair of times within the stage, so a late
    // or stopped robot collides with no one); also over levels (groups of
    // 1). The same check fails on the synchronous plan, whose robots cross
    // within a stage of each other.
    let dir = TestDir::new("groups-robust");
    let mut grid = crossing_grid();
    let file = write(&dir, "sync.json", &grid);
    let sync = solve_json(&file, &[]);
    let d = min_swept_distance(&grid, &sync["strategies"][0]);
    assert!(
        d < 0.6,
        "the synchronous plan is already delay-robust ({d} m): the check shows nothing"
    );
    grid["collision_model"] = json!("delay_robust");
    let file = write(&dir, "robust.json", &grid);
    for extra in [&[][..], &["--group-size", "1"][..]] {
        let out = solve_json(&file, extra);
        assert_eq!(out["collision_model"], json!("delay_robust"));
        assert!(out["coordinations"][0].is_object(), "{extra:?}: not coordinated");
        let plan = &out["strategies"][0];
        let d = min_swept_distance(&grid, plan);
        assert!(
            d >= 0.6 - 1e-9,
            "{extra:?}: two swept regions come {d} m apart (radii 0.3)"
        );
        assert!(
            plan_cells(plan).last().expect("plan").iter().all(|&c| c == 28),
            "{extra:?}: everyone arrives"
        );
    }
}

#[test]
fn the_sixteen_robot_warehouse_solves_over_levels_of_coordinated_groups_without_a_collision() {
    // scenarios/scale/warehouse-sixteen.json: sixteen discs on L-shaped aisle
    // paths, one component. By default it is cut into groups of 3; the six
    // groups' coordination space is far past one level's, so they are
    // coordinated over two levels. Checked from the polylines alone: every
    // robot reaches the end of its path, never faster than its own shortest
    // time, and no two discs come closer than 0.6 m.
    let file = "scenarios/scale/warehouse-sixteen.json";
    let scenario: Value =
        serde_json::from_str(&std::fs::read_to_string(root().join(file)).expect("bundled")).expect("json");
    let out = solve_json(file, &[]);
    let groups = out["groups"].as_array().expect("groups");
    assert!(
        groups.iter().all(|g| g["exact"] == json!(false)),
        "{}",
        out["groups"]
    );
    assert!(groups.iter().all(|g| names(&g["robots"]).len() <= 3));
    let c = &out["coordinations"][0];
    assert!(c["levels"].as_array().expect("levels").len() >= 2, "{c}");
    let plan = &out["strategies"][0];
    let cells = plan_cells(plan);
    let losses = u32s(&plan["losses"]);
    for (r, robot) in scenario["robots"].as_array().expect("robots").iter().enumerate() {
        let p = robot["path"].as_array().expect("path");
        let length: f64 = p
            .windows(2)
            .map(|w| {
                ((num(&w[1][0]) - num(&w[0][0])).powi(2) + (num(&w[1][1]) - num(&w[0][1])).powi(2)).sqrt()
            })
            .sum();
        let last = (length / 0.5 - 1e-9).ceil() as u32;
        let arrives = cells.iter().position(|b| b[r] == last);
        assert_eq!(
            arrives.map(|k| k as u32),
            Some(losses[r]),
            "robot {r} (last cell {last})"
        );
        assert!(
            losses[r] >= last,
            "robot {r} arrives in {} stages, faster than its path",
            losses[r]
        );
    }
    assert!(cells
        .last()
        .expect("plan")
        .iter()
        .zip(&cells[0])
        .all(|(a, b)| a >= b));
    let d = min_centre_distance(&scenario, plan);
    assert!(d >= 0.6 - 1e-9, "two discs come {d} m apart (radii 0.3)");
    let prioritised = solve_json(file, &["--prioritised"]);
    let d = min_centre_distance(&scenario, &prioritised["strategies"][0]);
    assert!(d >= 0.6 - 1e-9, "prioritised: two discs come {d} m apart");
}

#[test]
fn groups_whose_strategies_always_block_each_other_are_refused_naming_them_never_planned_through() {
    // q runs a lane east; p1 (slow: 0.02 m/s) starts on the lane and leaves
    // it northwards, taking 60 stages to clear it; p2 comes round and parks
    // at its goal on the lane at stage 26. Jointly there is a plan (q waits
    // for p1, p2 waits for q). With groups of 2, p1 and p2 (whose paths
    // cross, the heaviest pair) are one group whose own best strategy has
    // one of them on q's lane at every stage, so no schedule of whole
    // stages lets q pass: refused, naming the groups, and no plan printed.
    let dir = TestDir::new("groups-parked");
    let mut slow = disc("p1", json!([[0.0, 0.0], [0.0, 3.0]]));
    slow["speed"] = json!(0.02);
    let fleet = json!({
        "name": "parked-on-a-lane",
        "dt": 0.5,
        "robots": [
            disc("q", json!([[-5.0, 0.0], [15.0, 0.0]])),
            slow,
            disc("p2", json!([[-2.0, 1.0], [10.0, 1.0], [10.0, 0.0]])),
        ]
    });
    let file = write(&dir, "parked.json", &fleet);
    let out = run(&["solve", &file, "--group-size", "2", "--json"]);
    let failed = out.assert_failure();
    assert!(
        failed.stderr.contains(
            "robots: q, p1, p2: groups q and p1, p2 cannot pass each other with their selected strategies"
        ),
        "{}",
        out.describe()
    );
    assert!(
        failed.stdout.trim().is_empty(),
        "a plan was printed: {}",
        out.describe()
    );
    // `build` refuses it the same way at build time, and writes no table.
    let table = dir.arg("parked.table");
    let out = run(&["build", &file, "--group-size", "2", "-o", &table]);
    assert!(
        out.assert_failure().stderr.contains(
            "robots: q, p1, p2: groups q and p1, p2 cannot pass each other with their selected strategies"
        ),
        "{}",
        out.describe()
    );
    assert!(
        !std::path::Path::new(&table).exists(),
        "a refused build wrote {table}"
    );
    // The same fleet as one exact group has a plan, in which q waits for p1
    // and p2 for q.
    let exact = solve_json(&file, &[]);
    let losses = u32s(&exact["strategies"][0]["losses"]);
    assert!(losses[0] > 40 && losses[2] > 26, "{losses:?}");
    assert!(min_centre_distance(&fleet, &exact["strategies"][0]) >= 0.6 - 1e-9);
}

// ---------------------------------------------------------------------------
// The prioritised-planning baseline
// ---------------------------------------------------------------------------

#[test]
fn prioritised_planning_is_collision_free_and_never_beats_the_pareto_set() {
    // Twelve robots on crossing lanes: every robot arrives, no two discs
    // come closer than 0.6 m, the first robot planned keeps its own
    // shortest time, and the sums are reported beside the coordinated plan's.
    let grid = crossing_grid();
    let file = root()
        .join("tests/data/groups/crossing-grid.json")
        .display()
        .to_string();
    let out = solve_json(&file, &["--prioritised"]);
    let plan = &out["strategies"][0];
    let order = names(&out["prioritised"]);
    assert_eq!(order.len(), 12);
    assert_eq!(order[0], "h0", "equal weights: scenario order");
    let losses = u32s(&plan["losses"]);
    assert_eq!(losses[0], 28, "the first robot is never held");
    let cells = plan_cells(plan);
    assert!(
        cells.last().expect("a plan").iter().all(|&c| c == 28),
        "everyone arrives"
    );
    let d = min_centre_distance(&grid, plan);
    assert!(d >= 0.6 - 1e-9, "prioritised: two discs come {d} m apart");
    let coordinated = solve_json(&file, &[]);
    let sum = |v: &Value| u32s(&v["strategies"][0]["losses"]).iter().sum::<u32>();
    eprintln!(
        "crossing-grid: sum of losses {} prioritised, {} coordinated groups of 3",
        sum(&out),
        sum(&coordinated)
    );

    // On the bundled crossing (two robots) no prioritised plan beats a
    // minimal strategy, whichever robot goes first.
    let pareto = solve_json("scenarios/crossing.json", &[]);
    let minimal: Vec<Vec<u32>> = pareto["strategies"]
        .as_array()
        .expect("strategies")
        .iter()
        .map(|s| u32s(&s["losses"]))
        .collect();
    for weights in ["1,1", "1,2"] {
        let p = solve_json(
            "scenarios/crossing.json",
            &["--prioritised", "--weights", weights],
        );
        let l = u32s(&p["strategies"][0]["losses"]);
        assert!(
            minimal.iter().any(|m| m.iter().zip(&l).all(|(a, b)| a <= b)),
            "weights {weights}: prioritised losses {l:?} are not dominated by a minimal strategy of {minimal:?}"
        );
    }
    // Refused: a table, --from, roadmaps.
    let out = run(&["solve", "scenarios/h-map.json", "--prioritised"]);
    assert!(
        out.assert_failure().stderr.contains("fixed paths"),
        "{}",
        out.describe()
    );
}
