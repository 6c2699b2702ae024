//! Free motion (docs/reference.md, "Free-motion scenarios"; paper §V): the
//! Pareto table over the joint lattice, judged against the independent
//! references of `tests/support/free_search.rs` (own lattice, own goal sets,
//! own exact geometry of translating bodies, own forward multi-objective search; nothing of
//! paracord's solver or geometry):
//!
//! - random small workspaces with 0–3 convex obstacles (rectangles, rotated
//!   rectangles, triangles), both lattices, both collision models, both
//!   losses, goal discs of one cell and of several, goal polygons, disc and
//!   translating polygon bodies (rectangles, triangles); 2 robots and 3: paracord's cells, steps and goal sets are the own ones; the loss
//!   vectors of M(s) from the start and from random joint states are the own
//!   search's; every minimal strategy from the start is checked pose by pose
//!   (each robot halts or moves exactly h_i to a neighbouring lattice point,
//!   clear of the obstacles, robots clear of each other in the model, losses
//!   recomputed from the poses, ending with every robot in its goal set);
//! - the bundled two-rooms scenario: [12, 17] and [17, 12], through the
//!   library and through `paracord solve --json`;
//! - the bundled three-robot doorway scenario, checked the same way.
//!
//! Cases come from fixed seeds; a failure prints the scenario JSON.

use crate::support::free_search;
use crate::support::harness;

use free_search::{random_scenario, Own, Rng, Spec};
use paracord::build::{build, BuildOptions};
use paracord::model::scenario;
use paracord::progress::Silent;
use paracord::table::{self, select, TableView};

macro_rules! ensure {
    ($cond:expr, $($fmt:tt)+) => {
        if !$cond {
            return Err(format!($($fmt)+));
        }
    };
}

/// A built free-motion scenario: its table bytes and the own reading.
struct Case {
    json: String,
    own: Own,
    bytes: Vec<u8>,
}

impl Case {
    fn new(json: &str) -> Result<Case, String> {
        let scen = scenario::parse("free-prop", json).map_err(|e| format!("paracord refused it: {e}"))?;
        let built =
            build(&scen, BuildOptions { threads: 1 }, &Silent).map_err(|e| format!("build failed: {e}"))?;
        Ok(Case {
            json: json.to_string(),
            own: Own::new(Spec::from_json(json)),
            bytes: table::to_bytes(built.parts()),
        })
    }

    fn view(&self) -> TableView<'_> {
        TableView::parse(&self.bytes).expect("table parses")
    }

    /// Paracord's cell `c` of robot `i` as the own cell at the same point.
    fn own_cell(&self, view: &TableView<'_>, i: usize, c: u32) -> Result<usize, String> {
        let p = view.pose(i, c);
        self.own.lat[i]
            .cell_at([p[0], p[1]])
            .ok_or_else(|| format!("robot {i}: paracord's cell {c} at {p:?} is no own cell"))
    }

    /// Paracord's joint state of own joint cells.
    fn state_of(&self, view: &TableView<'_>, own: &[usize]) -> Result<u64, String> {
        let mut cells = Vec::new();
        for (i, &o) in own.iter().enumerate() {
            let mut found = None;
            for c in 0..view.meta().robots[i].cells {
                if self.own_cell(view, i, c)? == o {
                    found = Some(c);
                }
            }
            cells.push(found.ok_or_else(|| format!("robot {i}: own cell {o} is no cell of paracord's"))?);
        }
        view.state_index(&cells).map_err(|e| e.to_string())
    }

    /// Cells, steps and goal sets: paracord's are the own ones.
    fn check_lattices(&self) -> Result<(), String> {
        let view = self.view();
        let graphs = view.roadmaps().ok_or("a free-motion table without cell graphs")?;
        for (i, lat) in self.own.lat.iter().enumerate() {
            let cells = view.meta().robots[i].cells;
            ensure!(
                cells as usize == lat.at.len(),
                "robot {i}: paracord has {cells} cells, the own lattice {}",
                lat.at.len()
            );
            let map: Vec<usize> = (0..cells)
                .map(|c| self.own_cell(&view, i, c))
                .collect::<Result<_, _>>()?;
            for c in 0..cells {
                let o = map[c as usize];
                let mut theirs: Vec<usize> = graphs[i]
                    .steps_from(c)
                    .iter()
                    .map(|s| map[s.to as usize])
                    .collect();
                let mut mine = lat.steps[o].clone();
                theirs.sort();
                mine.sort();
                ensure!(
                    theirs == mine,
                    "robot {i}: steps from {:?}: paracord {:?}, own {:?}",
                    lat.at[o],
                    theirs.iter().map(|x| lat.at[*x]).collect::<Vec<_>>(),
                    mine.iter().map(|x| lat.at[*x]).collect::<Vec<_>>()
                );
                ensure!(
                    view.in_goal(i, c) == lat.goal[o],
                    "robot {i}: cell {:?} in the goal set: paracord {}, own {}",
                    lat.at[o],
                    view.in_goal(i, c),
                    lat.goal[o]
                );
            }
            ensure!(
                Some(map[view.cell_of(view.start_state(), i) as usize]) == lat.start,
                "robot {i}: start cells differ"
            );
            ensure!(
                lat.goal[map[view.goal_cell(i) as usize]],
                "robot {i}: the designated goal cell is not in the own goal set"
            );
        }
        Ok(())
    }

    /// Loss vectors of M(own joint cells) equal the own forward search's.
    fn check_pareto(&self, own: &[usize]) -> Result<(), String> {
        let view = self.view();
        let s = self.state_of(&view, own)?;
        let mut theirs: Vec<Vec<u32>> = select::all_from(&view, s)
            .map_err(|e| e.to_string())?
            .into_iter()
            .map(|w| w.losses)
            .collect();
        theirs.sort();
        let mine = self.own.pareto_from(own);
        ensure!(
            theirs == mine,
            "from {:?}: paracord {theirs:?}, own search {mine:?}",
            own.iter()
                .enumerate()
                .map(|(i, c)| self.own.lat[i].at[*c])
                .collect::<Vec<_>>()
        );
        Ok(())
    }

    /// Every minimal strategy from the start, pose by pose.
    fn check_schedules(&self) -> Result<usize, String> {
        let view = self.view();
        let n = self.own.spec.n();
        let walks = select::all_from(&view, view.start_state()).map_err(|e| e.to_string())?;
        for w in &walks {
            let mut cells: Vec<Vec<usize>> = Vec::new();
            for (k, &s) in w.states.iter().enumerate() {
                let mut joint = Vec::new();
                for i in 0..n {
                    let p = view.pose(i, view.cell_of(s, i));
                    ensure!(p[2] == 0.0, "stage {k}: robot {i} has heading {}", p[2]);
                    let c = self.own.lat[i]
                        .cell_at([p[0], p[1]])
                        .ok_or_else(|| format!("stage {k}: robot {i} at {p:?}, no own cell"))?;
                    joint.push(c);
                }
                if let Some(prev) = cells.last() {
                    for i in 0..n {
                        let (a, b) = (self.own.lat[i].at[prev[i]], self.own.lat[i].at[joint[i]]);
                        let d = (a[0] - b[0]).hypot(a[1] - b[1]);
                        let h = self.own.lat[i].h;
                        ensure!(
                            d == 0.0 || (d - h).abs() <= 1e-9 * h.max(1.0),
                            "stage {k}: robot {i} moves {d} from {a:?} to {b:?}, not 0 or h = {h}"
                        );
                    }
                    ensure!(
                        self.own.stage_ok(prev, &joint),
                        "stage {k}: {:?} -> {:?} is not a clear step of the own lattices (obstacles or robots)",
                        prev,
                        joint
                    );
                } else {
                    ensure!(self.own.free(&joint), "the start overlaps");
                }
                cells.push(joint);
            }
            let last = cells.last().ok_or("an empty walk")?;
            ensure!(
                (0..n).all(|i| self.own.lat[i].goal[last[i]]),
                "strategy {:?} ends with a robot outside its goal set",
                w.losses
            );
            let got = self.own.schedule_losses(&cells);
            ensure!(
                got == w.losses,
                "strategy {:?}: losses recomputed from its poses are {got:?}",
                w.losses
            );
        }
        Ok(walks.len())
    }

    fn run(&self, check: impl FnOnce(&Case) -> Result<(), String>) -> Result<(), String> {
        check(self).map_err(|e| format!("{e}\nscenario: {}", self.json))
    }
}

/// Random joint states: own cells drawn per robot, kept when pairwise clear.
fn random_states(own: &Own, rng: &mut Rng, count: usize) -> Vec<Vec<usize>> {
    let mut out = Vec::new();
    for _ in 0..count * 20 {
        if out.len() == count {
            break;
        }
        let c: Vec<usize> = own.lat.iter().map(|l| rng.below(l.at.len())).collect();
        if own.free(&c) {
            out.push(c);
        }
    }
    out
}

/// `cases` random scenarios of `robots` robots, each checked in full.
fn random_cases(robots: usize, cases: u64, seed: u64, max_cells: usize, max_states: usize) {
    let (mut hex, mut robust, mut arrival, mut multi, mut poly, mut obst, mut strategies) =
        (0, 0, 0, 0, 0, 0, 0);
    let mut bodies = 0;
    for k in 0..cases {
        let mut rng = Rng::new(seed.wrapping_mul(1_000_003).wrapping_add(k));
        let (json, kinds) = random_scenario(&mut rng, robots, max_cells, max_states);
        let case = Case::new(&json).unwrap_or_else(|e| panic!("case {k}: {e}\nscenario: {json}"));
        let result = case.run(|c| {
            c.check_lattices()?;
            let starts: Vec<usize> = c.own.lat.iter().map(|l| l.start.unwrap_or(0)).collect();
            c.check_pareto(&starts)?;
            for s in random_states(&c.own, &mut rng, 3) {
                c.check_pareto(&s)?;
            }
            strategies += c.check_schedules()?;
            Ok(())
        });
        if let Err(e) = result {
            panic!("case {k} (seed {seed}): {e}");
        }
        hex += kinds.hex as u32;
        robust += kinds.delay_robust as u32;
        arrival += kinds.arrival as u32;
        multi += kinds.multi_goal as u32;
        poly += kinds.polygon_goal as u32;
        obst += (kinds.obstacles > 0) as u32;
        bodies += kinds.polygon_body as u32;
    }
    // The cases must cover what they claim to.
    for (what, count) in [
        ("hex lattices", hex),
        ("grid4 lattices", cases as u32 - hex),
        ("delay_robust", robust),
        ("synchronous", cases as u32 - robust),
        ("arrival", arrival),
        ("time_away", cases as u32 - arrival),
        ("goal sets of several cells", multi),
        ("goal polygons", poly),
        ("obstacles", obst),
        ("polygon bodies", bodies),
    ] {
        assert!(count > 0, "no case with {what} among {cases}");
    }
    assert!(strategies > 0, "no strategy checked");
    eprintln!(
        "{robots} robots, {cases} cases: {hex} hex, {robust} delay_robust, {arrival} arrival, {multi} with goal sets of several cells, {poly} goal polygons, {bodies} with polygon bodies, {obst} with obstacles; {strategies} strategies checked pose by pose"
    );
}

#[test]
fn two_robot_tables_match_the_own_forward_search_on_random_workspaces() {
    random_cases(2, 200, 11, 50, 2500);
}

#[test]
fn three_robot_tables_match_the_own_forward_search_on_random_workspaces() {
    random_cases(3, 40, 12, 16, 3000);
}

fn bundled(name: &str) -> String {
    std::fs::read_to_string(harness::root().join("scenarios").join(name)).expect("bundled scenario")
}

#[test]
fn two_rooms_has_the_minimal_strategies_12_17_and_17_12_from_the_start() {
    let case = Case::new(&bundled("two-rooms.json")).expect("two-rooms builds");
    let view = case.view();
    let losses: Vec<Vec<u32>> = select::all_from(&view, view.start_state())
        .expect("walks")
        .into_iter()
        .map(|w| w.losses)
        .collect();
    assert_eq!(losses, vec![vec![12, 17], vec![17, 12]]);
    case.run(|c| {
        c.check_lattices()?;
        c.check_schedules().map(|_| ())
    })
    .unwrap_or_else(|e| panic!("{e}"));
    // Through the binary: the same losses, poses [x, y, 0] on the lattice.
    let out = harness::solve_json(
        &harness::root()
            .join("scenarios/two-rooms.json")
            .display()
            .to_string(),
        &[],
    );
    let strategies = out["strategies"].as_array().expect("strategies");
    let got: Vec<Vec<u64>> = strategies
        .iter()
        .map(|s| {
            s["losses"]
                .as_array()
                .expect("losses")
                .iter()
                .map(|x| x.as_u64().expect("u64"))
                .collect()
        })
        .collect();
    assert_eq!(got, vec![vec![12, 17], vec![17, 12]]);
    for s in strategies {
        assert_eq!(
            s["poses"][0],
            serde_json::json!([[0.5, 0.5, 0.0], [7.5, 0.5, 0.0]])
        );
        let last = s["poses"]
            .as_array()
            .expect("poses")
            .last()
            .expect("a pose")
            .clone();
        assert_eq!(last, serde_json::json!([[7.5, 5.5, 0.0], [0.5, 5.5, 0.0]]));
        assert_eq!(
            s["cells"].as_array().map(|c| c.len()),
            s["poses"].as_array().map(|p| p.len())
        );
    }
}

#[test]
fn three_robot_doorway_matches_the_own_search_and_its_schedules_check_pose_by_pose() {
    let case = Case::new(&bundled("doorway-three.json")).expect("doorway-three builds");
    case.run(|c| {
        c.check_lattices()?;
        let starts: Vec<usize> = c.own.lat.iter().map(|l| l.start.unwrap_or(0)).collect();
        c.check_pareto(&starts)?;
        let n = c.check_schedules()?;
        ensure!(n >= 2, "only {n} minimal strategies through one doorway");
        Ok(())
    })
    .unwrap_or_else(|e| panic!("{e}"));
}

#[test]
fn the_hex_lattice_moves_in_six_headings_of_length_h() {
    // two-rooms on a hex lattice: every step of the start cell is h long, in
    // a heading that is a multiple of 60 degrees.
    let json = bundled("two-rooms.json").replace("\"grid4\"", "\"hex\"");
    let case = Case::new(&json).expect("hex two-rooms builds");
    let view = case.view();
    let g = &view.roadmaps().expect("cell graphs")[0];
    let mut headings = std::collections::BTreeSet::new();
    for c in 0..view.meta().robots[0].cells {
        let p = view.pose(0, c);
        for s in g.steps_from(c) {
            let q = view.pose(0, s.to);
            let (dx, dy) = (q[0] - p[0], q[1] - p[1]);
            assert!(
                (dx.hypot(dy) - 1.0).abs() < 1e-9,
                "a step of length {}",
                dx.hypot(dy)
            );
            let deg = dy.atan2(dx).to_degrees().rem_euclid(360.0);
            assert!((deg / 60.0 - (deg / 60.0).round()).abs() < 1e-6, "heading {deg}");
            headings.insert((deg / 60.0).round() as i64 % 6);
        }
    }
    assert_eq!(headings.len(), 6, "headings used: {headings:?}");
    case.run(|c| {
        c.check_lattices()?;
        c.check_schedules().map(|_| ())
    })
    .unwrap_or_else(|e| panic!("{e}"));
}

#[test]
fn inspect_lists_each_goal_set_holding_the_designated_goal_cell() {
    // two-rooms with goal discs of radius 1.1: each goal set is the corner
    // cell and its two lattice neighbours.
    let json = bundled("two-rooms.json").replace("\"radius\": 0.6", "\"radius\": 1.1");
    let dir = harness::TestDir::new("free-inspect");
    std::fs::write(dir.path().join("wide.json"), &json).expect("write");
    let (scen, table) = (dir.arg("wide.json"), dir.arg("wide.tbl"));
    harness::paracord_ok(&["build", &scen, "-o", &table]);
    let out: serde_json::Value =
        serde_json::from_str(&harness::paracord_ok(&["inspect", &table, "--json"])).expect("inspect JSON");
    let own = Own::new(Spec::from_json(&json));
    for (i, r) in out["robots"].as_array().expect("robots").iter().enumerate() {
        let set: Vec<u64> = r["goal_set"]
            .as_array()
            .expect("goal_set")
            .iter()
            .map(|c| c.as_u64().expect("cell"))
            .collect();
        assert_eq!(set.len(), 3, "robot {i}: {r}");
        assert_eq!(set.len(), own.lat[i].goal.iter().filter(|g| **g).count());
        assert!(
            set.windows(2).all(|w| w[0] < w[1]),
            "robot {i}: not ascending: {set:?}"
        );
        assert!(
            set.contains(&r["goal_cell"].as_u64().expect("goal_cell")),
            "robot {i}: {r}"
        );
    }
    // Its strategies end at the designated cells, the corners.
    let solved = harness::solve_json(&scen, &[]);
    for s in solved["strategies"].as_array().expect("strategies") {
        let last = s["poses"]
            .as_array()
            .expect("poses")
            .last()
            .expect("a pose")
            .clone();
        assert_eq!(last, serde_json::json!([[7.5, 5.5, 0.0], [0.5, 5.5, 0.0]]));
    }
    // Without goal sets of several cells, inspect says nothing of them.
    let plain = dir.arg("plain.tbl");
    let rooms = harness::root()
        .join("scenarios/two-rooms.json")
        .display()
        .to_string();
    harness::paracord_ok(&["build", &rooms, "-o", &plain]);
    let out: serde_json::Value =
        serde_json::from_str(&harness::paracord_ok(&["inspect", &plain, "--json"])).expect("inspect JSON");
    assert!(out["robots"][0].get("goal_set").is_none(), "{out}");
}

#[test]
fn a_goal_set_split_by_an_obstacle_ends_strategies_in_whichever_part_is_nearer() {
    // One robot; its goal polygon holds the cells (2.5, 0.5) and (4.5, 0.5),
    // split by an obstacle on (3.5, 0.5): no loss-free way joins them. The
    // designated goal cell is (2.5, 0.5) (equally near the polygon's centre,
    // lower number); from (5.5, 0.5) the minimal strategy stops at
    // (4.5, 0.5) after one stage instead of going round, and at (4.5, 0.5)
    // the robot is home: one halting entry, loss 0.
    let json = r#"{
      "name": "split-goal", "dt": 1.0, "lattice": "grid4",
      "workspace": { "bounds": [[0, 0], [6, 2]], "obstacles": [[[3.2, 0], [3.8, 0], [3.8, 1.0], [3.2, 1.0]]] },
      "robots": [ { "name": "r", "shape": { "disc": { "radius": 0.3 } }, "speed": 1.0, "start": [0.5, 0.5],
                    "goal": { "polygon": [[2.2, 0.2], [4.8, 0.2], [4.8, 0.8], [2.2, 0.8]] } } ]
    }"#;
    let case = Case::new(json).expect("builds");
    case.run(|c| c.check_lattices()).unwrap_or_else(|e| panic!("{e}"));
    let view = case.view();
    let cell_at = |x: f64, y: f64| {
        (0..view.meta().robots[0].cells)
            .find(|&c| {
                let p = view.pose(0, c);
                (p[0] - x).abs() < 1e-9 && (p[1] - y).abs() < 1e-9
            })
            .expect("a cell there")
    };
    assert_eq!(view.goal_cell(0), cell_at(2.5, 0.5));
    let walk = |x: f64, y: f64| {
        let s = view.state_index(&[cell_at(x, y)]).expect("a state");
        select::all_from(&view, s).expect("walks")
    };
    let from_start = walk(0.5, 0.5);
    assert_eq!(from_start.len(), 1);
    assert_eq!(from_start[0].losses, [2]);
    assert_eq!(
        view.cell_of(*from_start[0].states.last().expect("a state"), 0),
        cell_at(2.5, 0.5)
    );
    let from_right = walk(5.5, 0.5);
    assert_eq!(from_right.len(), 1);
    assert_eq!(from_right[0].losses, [1]);
    assert_eq!(from_right[0].states.len(), 2);
    assert_eq!(view.cell_of(from_right[0].states[1], 0), cell_at(4.5, 0.5));
    let home = walk(4.5, 0.5);
    assert_eq!(home.len(), 1);
    assert_eq!((home[0].losses.clone(), home[0].states.len()), (vec![0], 1));
    for own in [[0usize], [5]] {
        case.run(|c| c.check_pareto(&own))
            .unwrap_or_else(|e| panic!("{e}"));
    }
}
