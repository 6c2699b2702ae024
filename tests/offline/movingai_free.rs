//! `paracord import movingai --free` (docs/reference.md, "import movingai"):
//! the same instance imported as a roadmap scenario and as a free-motion
//! scenario is the same problem, so the two answer the same.
//!
//! - The bundled instances, through the binary: `solve --json` of both
//!   imports gives the same loss vectors from the start, and each minimal
//!   strategy's poses, replayed on the other import's scenario file, are a
//!   conflict-free walk there with the same losses, from the same start
//!   poses to the same goal poses. (Equal loss vectors may come with
//!   different, equally good walks: the tables number cells differently and
//!   break ties by cell number.)
//! - Small seeded maps with blocked cells and cut-off pockets, through the
//!   library, with and without pruning, with the obstacles as written (one
//!   rectangle per row run of blocked cells) and split into the unit squares
//!   of the cells: each robot's lattice cells sit at
//!   the roadmap's nodes (one to one, by position) and its steps join the
//!   same cells as the roadmap's edges; from every joint state the two
//!   tables hold the same loss vectors, and every walk of either table,
//!   carried over by position, is a minimal strategy of the other.
//!
//! A failure prints the map and the scenario files.

use crate::support::harness;
use crate::support::rng;

use std::collections::{BTreeSet, HashMap};

use harness::json::{num, u32s};
use harness::{paracord as run, TestDir};
use paracord::build::{build, BuildOptions};
use paracord::import::movingai::{self, ImportOptions};
use paracord::model::scenario;
use paracord::progress::Silent;
use paracord::table::{self, select, TableView};
use serde_json::Value;

type Rng = rng::SplitMix<0x6d61_7066_6672_6565>;

/// The bundled instances and the agent counts the test imports.
const BUNDLED: &[(&str, &[usize])] = &[("tiny-4x4", &[1, 2, 3, 4]), ("room-8x8", &[1, 2, 3])];

/// `paracord import movingai MAP SCEN --agents K -o OUT EXTRA`, which must
/// succeed; the scenario written.
fn import(dir: &TestDir, stem: &str, agents: usize, out: &str, extra: &[&str]) -> Value {
    let map = format!("tests/data/movingai/{stem}.map");
    let scen = format!("tests/data/movingai/{stem}.scen");
    let out = dir.arg(out);
    let k = agents.to_string();
    let mut args = vec!["import", "movingai", &map, &scen, "--agents", &k, "-o", &out];
    args.extend_from_slice(extra);
    let o = run(&args);
    assert_eq!(o.code(), Some(0), "import failed:\n{}", o.describe());
    serde_json::from_str(&std::fs::read_to_string(&out).expect("scenario written")).expect("json")
}

/// A strategy of `solve --json`: its losses and its poses, stage by stage.
type Strategy = (Vec<u32>, Vec<Vec<[f64; 3]>>);

/// Every strategy `solve --json` prints for `file`.
fn solve(file: &str) -> Vec<Strategy> {
    let o = run(&["solve", file, "--json"]);
    assert_eq!(o.code(), Some(0), "solve failed:\n{}", o.describe());
    let out = o.stdout_json();
    out["strategies"]
        .as_array()
        .expect("strategies")
        .iter()
        .map(|s| {
            let poses = s["poses"]
                .as_array()
                .expect("poses")
                .iter()
                .map(|joint| {
                    joint
                        .as_array()
                        .expect("joint pose")
                        .iter()
                        .map(|p| [num(&p[0]), num(&p[1]), num(&p[2])])
                        .collect()
                })
                .collect();
            (u32s(&s["losses"]), poses)
        })
        .collect()
}

#[test]
fn bundled_instances_imported_free_solve_as_their_roadmap_imports() {
    let dir = TestDir::new("bundled");
    for &(stem, counts) in BUNDLED {
        for &k in counts {
            let road_file = format!("{stem}-{k}-roadmap.json");
            let free_file = format!("{stem}-{k}-free.json");
            let road = import(&dir, stem, k, &road_file, &[]);
            let free = import(&dir, stem, k, &free_file, &["--free"]);
            let what = format!("{stem} with {k} agents");

            // The free-motion scenario is what the reference says it is.
            assert!(free.get("roadmaps").is_none(), "{what}: roadmaps in {free}");
            for field in ["dt", "collision_model", "loss", "name"] {
                assert_eq!(free[field], road[field], "{what}: {field}");
            }
            assert_eq!(free["lattice"], "grid4", "{what}");
            let nodes = road["roadmaps"]["grid"]["nodes"].as_object().expect("nodes");
            let bounds = &free["workspace"]["bounds"];
            let (w, h) = (
                num(&bounds[1][0]) - num(&bounds[0][0]),
                num(&bounds[1][1]) - num(&bounds[0][1]),
            );
            assert_eq!(
                (num(&bounds[0][0]), num(&bounds[1][1])),
                (-0.5, 0.5),
                "{what}: cell (0, 0) is centred on [0, 0]"
            );
            let covered = obstacle_cells(&free);
            assert_eq!(
                nodes.len() + covered.len(),
                (w * h) as usize,
                "{what}: every cell is a node or under an obstacle"
            );
            for (x, y) in &covered {
                let name = format!("{x},{}", -y);
                assert!(
                    !nodes.contains_key(&name),
                    "{what}: node {name} is under an obstacle"
                );
            }
            let robots = free["robots"].as_array().expect("robots");
            for (r, q) in robots.iter().zip(road["robots"].as_array().expect("robots")) {
                assert_eq!(r["shape"], q["shape"], "{what}");
                assert_eq!(r["speed"], q["speed"], "{what}");
                let at = |node: &Value| &nodes[node.as_str().expect("node name")];
                assert_eq!(&r["start"], at(&q["start"]), "{what}: {} start", r["name"]);
                assert_eq!(&r["goal"]["center"], at(&q["goal"]), "{what}: {} goal", r["name"]);
                assert_eq!(num(&r["goal"]["radius"]), 0.1, "{what}");
            }

            // The answers.
            let road_answer = solve(&dir.arg(&road_file));
            let free_answer = solve(&dir.arg(&free_file));
            assert!(!road_answer.is_empty(), "{what}: no strategy");
            let losses = |a: &[Strategy]| a.iter().map(|s| s.0.clone()).collect::<Vec<_>>();
            assert_eq!(
                losses(&free_answer),
                losses(&road_answer),
                "{what}: loss vectors from the start"
            );
            // Equal loss vectors may be reached along different, equally good
            // walks (the two tables number their cells differently, and ties
            // go by cell number), so each answer's poses are replayed on the
            // other import's scenario.
            for ((l, free_poses), (_, road_poses)) in free_answer.iter().zip(&road_answer) {
                let (fa, ra) = (free_poses.first(), road_poses.first());
                assert_eq!(fa, ra, "{what}: start poses of {l:?}");
                let (fz, rz) = (free_poses.last(), road_poses.last());
                assert_eq!(fz, rz, "{what}: final poses of {l:?}");
                if let Err(e) = replay_on_roadmap(&road, free_poses, l) {
                    panic!("{what}: the free import's strategy {l:?} on the roadmap: {e}\n{free_poses:?}");
                }
                if let Err(e) = replay_in_workspace(&free, road_poses, l) {
                    panic!(
                        "{what}: the roadmap import's strategy {l:?} in the workspace: {e}\n{road_poses:?}"
                    );
                }
            }
        }
    }
}

/// The cell centres under the obstacles of free-motion scenario `sc`, each
/// obstacle checked to be a counter-clockwise rectangle one cell high over
/// whole cells, apart from the others, and a maximal run (no cell left or
/// right of it is under an obstacle).
fn obstacle_cells(sc: &Value) -> BTreeSet<(i64, i64)> {
    let mut cells = BTreeSet::new();
    let mut runs = Vec::new();
    for o in sc["workspace"]["obstacles"].as_array().expect("obstacles") {
        let v: Vec<[f64; 2]> = o
            .as_array()
            .expect("vertices")
            .iter()
            .map(|p| [num(&p[0]), num(&p[1])])
            .collect();
        let ([x0, y0], [x1, y1]) = (v[0], v[2]);
        assert_eq!(
            v,
            [[x0, y0], [x1, y0], [x1, y1], [x0, y1]],
            "obstacle {o} is not a counter-clockwise rectangle"
        );
        let (a, b, y) = (x0 + 0.5, x1 - 0.5, y0 + 0.5);
        assert!(
            y1 - y0 == 1.0 && a.fract() == 0.0 && y.fract() == 0.0 && b >= a,
            "obstacle {o} is not a row of whole cells"
        );
        for x in a as i64..=b as i64 {
            assert!(cells.insert((x, y as i64)), "cell ({x}, {y}) under two obstacles");
        }
        runs.push((a as i64, b as i64, y as i64));
    }
    for (a, b, y) in runs {
        assert!(
            !cells.contains(&(a - 1, y)) && !cells.contains(&(b + 1, y)),
            "the run of cells {a}..={b} at y = {y} is not maximal"
        );
    }
    cells
}

/// `arrival` losses of a walk: per robot, the first stage from which it
/// stays at its goal (`at_goal(stage, robot)`).
fn arrival_losses(stages: usize, robots: usize, at_goal: impl Fn(usize, usize) -> bool) -> Vec<u32> {
    (0..robots)
        .map(|i| {
            (0..stages)
                .rev()
                .take_while(|&k| at_goal(k, i))
                .last()
                .unwrap_or(stages) as u32
        })
        .collect()
}

/// Whether `poses` is a walk on roadmap scenario `sc`'s grid: every pose a
/// node, every stage a wait or an edge, no two robots on one node or
/// swapping, ending at the goals with `losses` (arrival).
fn replay_on_roadmap(sc: &Value, poses: &[Vec<[f64; 3]>], losses: &[u32]) -> Result<(), String> {
    let grid = &sc["roadmaps"]["grid"];
    let nodes: HashMap<(i64, i64), String> = grid["nodes"]
        .as_object()
        .ok_or("no nodes")?
        .iter()
        .map(|(name, p)| (key([num(&p[0]), num(&p[1]), 0.0]), name.clone()))
        .collect();
    let edges: BTreeSet<(String, String)> = grid["edges"]
        .as_array()
        .ok_or("no edges")?
        .iter()
        .flat_map(|e| {
            let (a, b) = (
                e[0].as_str().unwrap_or("").to_string(),
                e[1].as_str().unwrap_or("").to_string(),
            );
            [(a.clone(), b.clone()), (b, a)]
        })
        .collect();
    let robots = sc["robots"].as_array().ok_or("no robots")?;
    let names: Vec<Vec<String>> = poses
        .iter()
        .enumerate()
        .map(|(k, joint)| {
            joint
                .iter()
                .map(|p| {
                    nodes
                        .get(&key(*p))
                        .cloned()
                        .ok_or(format!("stage {k}: {p:?} is no node"))
                })
                .collect::<Result<Vec<_>, _>>()
        })
        .collect::<Result<_, _>>()?;
    for (k, joint) in names.iter().enumerate() {
        for i in 0..joint.len() {
            for j in 0..i {
                if joint[i] == joint[j] {
                    return Err(format!("stage {k}: robots {j} and {i} both on {}", joint[i]));
                }
                if k > 0 && names[k - 1][i] == joint[j] && names[k - 1][j] == joint[i] {
                    return Err(format!("stage {k}: robots {j} and {i} swap"));
                }
            }
            if k > 0
                && names[k - 1][i] != joint[i]
                && !edges.contains(&(names[k - 1][i].clone(), joint[i].clone()))
            {
                return Err(format!(
                    "stage {k}: robot {i} jumps from {} to {}",
                    names[k - 1][i],
                    joint[i]
                ));
            }
        }
    }
    let goal = |i: usize| robots[i]["goal"].as_str().unwrap_or("").to_string();
    let mine = arrival_losses(names.len(), robots.len(), |k, i| names[k][i] == goal(i));
    if mine != losses {
        return Err(format!("arrival losses of the walk are {mine:?}"));
    }
    Ok(())
}

/// Whether `poses` is a walk in free-motion scenario `sc`: every pose a
/// lattice point (integer offset from the robot's start) inside the bounds
/// and off the obstacles, every stage a wait or a unit step, no two robots
/// at one point or swapping, ending in the goal discs with `losses`
/// (arrival).
fn replay_in_workspace(sc: &Value, poses: &[Vec<[f64; 3]>], losses: &[u32]) -> Result<(), String> {
    let ws = &sc["workspace"];
    let b = &ws["bounds"];
    let blocked = obstacle_cells(sc);
    let robots = sc["robots"].as_array().ok_or("no robots")?;
    for (k, joint) in poses.iter().enumerate() {
        for (i, p) in joint.iter().enumerate() {
            let start = &robots[i]["start"];
            let (dx, dy) = (p[0] - num(&start[0]), p[1] - num(&start[1]));
            if dx.fract() != 0.0 || dy.fract() != 0.0 {
                return Err(format!("stage {k}: robot {i} at {p:?}, off its lattice"));
            }
            let inside = p[0] - 0.3 >= num(&b[0][0])
                && p[1] - 0.3 >= num(&b[0][1])
                && p[0] + 0.3 <= num(&b[1][0])
                && p[1] + 0.3 <= num(&b[1][1]);
            if !inside || blocked.contains(&key(*p)) {
                return Err(format!(
                    "stage {k}: robot {i} at {p:?}, outside the bounds or on an obstacle"
                ));
            }
            if k > 0 {
                let q = poses[k - 1][i];
                let d = (p[0] - q[0]).abs() + (p[1] - q[1]).abs();
                if d != 0.0 && d != 1.0 {
                    return Err(format!("stage {k}: robot {i} moves from {q:?} to {p:?}"));
                }
                for j in 0..i {
                    if poses[k - 1][j] == *p && joint[j] == q {
                        return Err(format!("stage {k}: robots {j} and {i} swap"));
                    }
                }
            }
            if let Some(j) = joint[..i].iter().position(|o| o == p) {
                return Err(format!("stage {k}: robots {j} and {i} both at {p:?}"));
            }
        }
    }
    let in_goal = |k: usize, i: usize| {
        let g = &robots[i]["goal"];
        let c = [num(&g["center"][0]), num(&g["center"][1])];
        (poses[k][i][0] - c[0]).hypot(poses[k][i][1] - c[1]) <= num(&g["radius"])
    };
    let mine = arrival_losses(poses.len(), robots.len(), in_goal);
    if mine != losses {
        return Err(format!("arrival losses of the walk are {mine:?}"));
    }
    Ok(())
}

/// A `width` x `height` map with about `blocked` of its cells blocked, a
/// wall or two that may cut pockets off, and a `.scen` of `agents` agents
/// with distinct starts and goals that can reach each other; `None` when the
/// draw leaves no such agents.
fn random_instance(
    rng: &mut Rng,
    width: usize,
    height: usize,
    blocked: f64,
    agents: usize,
) -> Option<(String, String)> {
    let mut open: Vec<Vec<bool>> = (0..height)
        .map(|_| (0..width).map(|_| rng.unit() >= blocked).collect())
        .collect();
    if rng.unit() < 0.5 {
        let x = rng.below(width);
        for row in &mut open {
            row[x] = false;
        }
    }
    let mut text = format!("type octile\nheight {height}\nwidth {width}\nmap\n");
    for row in &open {
        text.extend(row.iter().map(|o| if *o { '.' } else { '@' }));
        text.push('\n');
    }
    // Components, 4-connected.
    let mut comp = vec![vec![usize::MAX; width]; height];
    let mut cells_of: Vec<Vec<[usize; 2]>> = Vec::new();
    for y in 0..height {
        for x in 0..width {
            if !open[y][x] || comp[y][x] != usize::MAX {
                continue;
            }
            let id = cells_of.len();
            let mut todo = vec![[x, y]];
            let mut cells = Vec::new();
            comp[y][x] = id;
            while let Some([cx, cy]) = todo.pop() {
                cells.push([cx, cy]);
                for [nx, ny] in [
                    [cx.wrapping_sub(1), cy],
                    [cx + 1, cy],
                    [cx, cy.wrapping_sub(1)],
                    [cx, cy + 1],
                ] {
                    if nx < width && ny < height && open[ny][nx] && comp[ny][nx] == usize::MAX {
                        comp[ny][nx] = id;
                        todo.push([nx, ny]);
                    }
                }
            }
            cells_of.push(cells);
        }
    }
    let mut starts: Vec<[usize; 2]> = Vec::new();
    let mut goals: Vec<[usize; 2]> = Vec::new();
    let mut scen = String::from("version 1\n");
    for _ in 0..agents * 20 {
        if starts.len() == agents {
            break;
        }
        let big: Vec<&Vec<[usize; 2]>> = cells_of.iter().filter(|c| c.len() >= 2).collect();
        if big.is_empty() {
            return None;
        }
        let cells = big[rng.below(big.len())];
        let (s, g) = (cells[rng.below(cells.len())], cells[rng.below(cells.len())]);
        if s == g || starts.contains(&s) || goals.contains(&g) {
            continue;
        }
        starts.push(s);
        goals.push(g);
        scen.push_str(&format!(
            "0\tm.map\t{width}\t{height}\t{}\t{}\t{}\t{}\t0\n",
            s[0], s[1], g[0], g[1]
        ));
    }
    (starts.len() == agents).then_some((text, scen))
}

/// A scenario file built into a table.
struct Built {
    json: String,
    bytes: Vec<u8>,
}

impl Built {
    fn new(file: &scenario::ScenarioFile) -> Built {
        let json = serde_json::to_string_pretty(file).expect("serialises");
        let sc = scenario::parse("imported.json", &json).unwrap_or_else(|e| panic!("{e:#}\n{json}"));
        let built =
            build(&sc, BuildOptions { threads: 1 }, &Silent).unwrap_or_else(|e| panic!("{e:#}\n{json}"));
        Built {
            json,
            bytes: table::to_bytes(built.parts()),
        }
    }

    fn view(&self) -> TableView<'_> {
        TableView::parse(&self.bytes).expect("table parses")
    }
}

/// A position `[x, y]` of integers as a key (and -0 as 0).
fn key(p: [f64; 3]) -> (i64, i64) {
    assert!(
        p[0].fract() == 0.0 && p[1].fract() == 0.0 && p[2] == 0.0,
        "{p:?} is no cell centre"
    );
    (p[0] as i64, p[1] as i64)
}

/// Whether `states` (a walk with `losses` under `arrival`, from another
/// table) is one in `view`: from each stage k on, `max(0, l - k)` is a loss
/// vector of M(states[k]), and the last state is the goal.
fn check_walk_in(view: &TableView<'_>, losses: &[u32], states: &[u64]) -> Result<(), String> {
    for (k, &s) in states.iter().enumerate() {
        let left: Vec<u32> = losses.iter().map(|l| l.saturating_sub(k as u32)).collect();
        let there: Vec<Vec<u32>> = select::all_from(view, s)
            .map_err(|e| e.to_string())?
            .into_iter()
            .map(|w| w.losses)
            .collect();
        if !there.contains(&left) {
            return Err(format!("stage {k}: {left:?} is not among {there:?}"));
        }
    }
    let last = *states.last().ok_or("an empty walk")?;
    let n = view.meta().robots.len();
    if !(0..n).all(|i| view.in_goal(i, view.cell_of(last, i))) {
        return Err("it does not end at the goals".into());
    }
    Ok(())
}

/// The two imports of one instance answer the same; `Err` says where not.
fn compare(road: &Built, free: &Built) -> Result<usize, String> {
    let (rv, fv) = (road.view(), free.view());
    let n = rv.meta().robots.len();
    if fv.meta().robots.len() != n {
        return Err("robot counts differ".into());
    }
    // Free cell c of robot i is roadmap cell to_road[i][c]: the one at its place.
    let mut to_road: Vec<Vec<u32>> = Vec::new();
    let (rg, fg) = (
        rv.roadmaps().ok_or("no roadmap")?,
        fv.roadmaps().ok_or("no lattice")?,
    );
    for i in 0..n {
        let (rc, fc) = (rv.meta().robots[i].cells, fv.meta().robots[i].cells);
        if rc != fc {
            return Err(format!("robot {i}: {rc} roadmap nodes, {fc} lattice cells"));
        }
        let at: HashMap<(i64, i64), u32> = (0..rc).map(|c| (key(rv.pose(i, c)), c)).collect();
        let map: Vec<u32> = (0..fc)
            .map(|c| {
                at.get(&key(fv.pose(i, c))).copied().ok_or_else(|| {
                    format!(
                        "robot {i}: lattice cell at {:?} is no roadmap node",
                        fv.pose(i, c)
                    )
                })
            })
            .collect::<Result<_, _>>()?;
        for c in 0..fc {
            let steps = |g: &paracord::model::cells::RoadmapGeometry, c: u32, m: &dyn Fn(u32) -> u32| {
                g.steps_from(c).iter().map(|s| m(s.to)).collect::<BTreeSet<u32>>()
            };
            let lattice = steps(&fg[i], c, &|d| map[d as usize]);
            let roadmap = steps(&rg[i], map[c as usize], &|d| d);
            if lattice != roadmap {
                return Err(format!(
                    "robot {i}: steps from {:?}: lattice to {lattice:?}, roadmap to {roadmap:?}",
                    fv.pose(i, c)
                ));
            }
        }
        to_road.push(map);
    }
    let road_state = |s: u64| -> Result<u64, String> {
        let cells: Vec<u32> = (0..n).map(|i| to_road[i][fv.cell_of(s, i) as usize]).collect();
        rv.state_index(&cells).map_err(|e| e.to_string())
    };
    let mut to_free: Vec<HashMap<u32, u32>> = Vec::new();
    for map in &to_road {
        to_free.push(map.iter().enumerate().map(|(f, r)| (*r, f as u32)).collect());
    }
    let free_state = |s: u64| -> Result<u64, String> {
        let cells: Vec<u32> = (0..n).map(|i| to_free[i][&rv.cell_of(s, i)]).collect();
        fv.state_index(&cells).map_err(|e| e.to_string())
    };
    if road_state(fv.start_state())? != rv.start_state() {
        return Err("start states differ".into());
    }
    let mut strategies = 0;
    for s in 0..fv.meta().states {
        let r = road_state(s)?;
        let (fw, rw) = (select::all_from(&fv, s), select::all_from(&rv, r));
        let (fw, rw) = match (fw, rw) {
            (Ok(f), Ok(r)) => (f, r),
            (Err(_), Err(_)) => continue,
            (f, r) => {
                return Err(format!(
                    "state {s}: free {:?}, roadmap {:?}",
                    f.map(|_| ()),
                    r.map(|_| ())
                ))
            }
        };
        let losses = |w: &[select::Walk]| w.iter().map(|w| w.losses.clone()).collect::<Vec<_>>();
        if losses(&fw) != losses(&rw) {
            return Err(format!(
                "from {:?}: free {:?}, roadmap {:?}",
                (0..n).map(|i| fv.pose(i, fv.cell_of(s, i))).collect::<Vec<_>>(),
                losses(&fw),
                losses(&rw)
            ));
        }
        // Each table's walks, carried over cell by cell (by position) into
        // the other table: from every stage on, what is left of the walk's
        // losses is a minimal loss vector there (arrival: max(0, l - k)).
        for w in &fw {
            let road_states: Vec<u64> = w
                .states
                .iter()
                .map(|&f| road_state(f))
                .collect::<Result<_, _>>()?;
            check_walk_in(&rv, &w.losses, &road_states)
                .map_err(|e| format!("the free walk {:?} from {s} on the roadmap: {e}", w.losses))?;
        }
        for w in &rw {
            let free_states: Vec<u64> = w
                .states
                .iter()
                .map(|&r| free_state(r))
                .collect::<Result<_, _>>()?;
            check_walk_in(&fv, &w.losses, &free_states)
                .map_err(|e| format!("the roadmap walk {:?} on the lattices: {e}", w.losses))?;
        }
        strategies += fw.len();
    }
    Ok(strategies)
}

#[test]
fn generated_maps_imported_free_have_the_roadmaps_cells_steps_and_strategies() {
    let mut compared = 0;
    let mut strategies = 0;
    for seed in 0..40u64 {
        let mut rng = Rng::new(seed);
        let (w, h) = (3 + rng.below(4), 2 + rng.below(3));
        let agents = 1 + rng.below(3);
        let Some((map_text, scen_text)) = random_instance(&mut rng, w, h, 0.25, agents) else {
            continue;
        };
        let map = movingai::parse_map("m.map", &map_text).expect("map");
        let scen = movingai::parse_scen("m.scen", &scen_text).expect("scen");
        for prune in [true, false] {
            let options = ImportOptions { prune };
            let road = movingai::to_scenario("gen", &map, &scen, agents, &options).expect("roadmap import");
            let free = movingai::to_free_scenario("gen", &map, &scen, agents, &options).expect("free import");
            // The form, one unit square a cell, for comparison.
            let mut squares = free.clone();
            if let Some(ws) = squares.workspace.as_mut() {
                ws.obstacles = ws
                    .obstacles
                    .iter()
                    .flat_map(|o| {
                        let ([x0, y0], [x1, y1]) = (o[0], o[2]);
                        (0..(x1 - x0) as usize).map(move |k| {
                            let x = x0 + k as f64;
                            vec![[x, y0], [x + 1.0, y0], [x + 1.0, y1], [x, y1]]
                        })
                    })
                    .collect();
            }
            let road = Built::new(&road);
            for (form, file) in [("rows", &free), ("unit squares", &squares)] {
                let free = Built::new(file);
                match compare(&road, &free) {
                    Ok(k) => strategies += k,
                    Err(e) => panic!(
                        "seed {seed}, prune {prune}, obstacles as {form}: {e}\nmap:\n{map_text}scen:\n{scen_text}roadmap import:\n{}\nfree import:\n{}",
                        road.json, free.json
                    ),
                }
            }
            compared += 1;
        }
    }
    assert!(compared >= 40, "only {compared} instances compared");
    assert!(strategies >= 1000, "only {strategies} strategies compared");
}
