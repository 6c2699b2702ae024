//! `paracord import movingai --free` (docs/reference.md, "import movingai"):
//! the same instance imported as a roadmap scenario and as a free-motion
//! scenario is the same problem, so the two answer the same.
//!
//! - The bundled instances, through the binary: `solve --json` of both
//!   imports gives the same loss vectors from the start and the same poses,
//!   stage by stage, along every minimal strategy.
//! - Small seeded maps with blocked cells and cut-off pockets, through the
//!   library, with and without pruning: each robot's lattice cells sit at
//!   the roadmap's nodes (one to one, by position) and its steps join the
//!   same cells as the roadmap's edges; from every joint state the two
//!   tables hold the same loss vectors and the same walks, pose by pose.
//!
//! A failure prints the map and the scenario files.

#[path = "support/harness.rs"]
mod harness;
#[path = "support/rng.rs"]
mod rng;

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
    let mut args = vec![
        "import", "movingai", &map, &scen, "--agents", &k, "-o", &out,
    ];
    args.extend_from_slice(extra);
    let o = run(&args);
    assert_eq!(o.code(), Some(0), "import failed:\n{}", o.describe());
    serde_json::from_str(&std::fs::read_to_string(&out).expect("scenario written")).expect("json")
}

/// `(losses, poses)` of every strategy `solve --json` prints for `file`.
fn solve(file: &str) -> Vec<(Vec<u32>, Vec<Vec<[f64; 3]>>)> {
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
            let obstacles = free["workspace"]["obstacles"].as_array().expect("obstacles");
            let bounds = &free["workspace"]["bounds"];
            let (w, h) = (num(&bounds[1][0]) - num(&bounds[0][0]), num(&bounds[1][1]) - num(&bounds[0][1]));
            assert_eq!(
                nodes.len() + obstacles.len(),
                (w * h) as usize,
                "{what}: every cell is a node or an obstacle"
            );
            for o in obstacles {
                let v: Vec<[f64; 2]> = o
                    .as_array()
                    .expect("vertices")
                    .iter()
                    .map(|p| [num(&p[0]), num(&p[1])])
                    .collect();
                let c = [(v[0][0] + v[2][0]) / 2.0, (v[0][1] + v[2][1]) / 2.0];
                assert_eq!(
                    v,
                    [
                        [c[0] - 0.5, c[1] - 0.5],
                        [c[0] + 0.5, c[1] - 0.5],
                        [c[0] + 0.5, c[1] + 0.5],
                        [c[0] - 0.5, c[1] + 0.5]
                    ],
                    "{what}: obstacle {o} is not a counter-clockwise unit square"
                );
                let name = format!("{},{}", c[0], -c[1]);
                assert!(!nodes.contains_key(&name), "{what}: node {name} is also an obstacle");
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
            let losses = |a: &[(Vec<u32>, Vec<Vec<[f64; 3]>>)]| a.iter().map(|s| s.0.clone()).collect::<Vec<_>>();
            assert_eq!(
                losses(&free_answer),
                losses(&road_answer),
                "{what}: loss vectors from the start"
            );
            for ((l, free_poses), (_, road_poses)) in free_answer.iter().zip(&road_answer) {
                assert_eq!(
                    free_poses, road_poses,
                    "{what}: poses of the strategy with losses {l:?}"
                );
            }
        }
    }
}

/// A `width` x `height` map with about `blocked` of its cells blocked, a
/// wall or two that may cut pockets off, and a `.scen` of `agents` agents
/// with distinct starts and goals that can reach each other; `None` when the
/// draw leaves no such agents.
fn random_instance(rng: &mut Rng, width: usize, height: usize, blocked: f64, agents: usize) -> Option<(String, String)> {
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
        let built = build(&sc, BuildOptions { threads: 1 }, &Silent).unwrap_or_else(|e| panic!("{e:#}\n{json}"));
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

/// The two imports of one instance answer the same; `Err` says where not.
fn compare(road: &Built, free: &Built) -> Result<usize, String> {
    let (rv, fv) = (road.view(), free.view());
    let n = rv.meta().robots.len();
    if fv.meta().robots.len() != n {
        return Err("robot counts differ".into());
    }
    // Free cell c of robot i is roadmap cell to_road[i][c]: the one at its place.
    let mut to_road: Vec<Vec<u32>> = Vec::new();
    let (rg, fg) = (rv.roadmaps().ok_or("no roadmap")?, fv.roadmaps().ok_or("no lattice")?);
    for i in 0..n {
        let (rc, fc) = (rv.meta().robots[i].cells, fv.meta().robots[i].cells);
        if rc != fc {
            return Err(format!("robot {i}: {rc} roadmap nodes, {fc} lattice cells"));
        }
        let at: HashMap<(i64, i64), u32> = (0..rc).map(|c| (key(rv.pose(i, c)), c)).collect();
        let map: Vec<u32> = (0..fc)
            .map(|c| {
                at.get(&key(fv.pose(i, c)))
                    .copied()
                    .ok_or_else(|| format!("robot {i}: lattice cell at {:?} is no roadmap node", fv.pose(i, c)))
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
    if road_state(fv.start_state())? != rv.start_state() {
        return Err("start states differ".into());
    }
    let poses = |v: &TableView<'_>, w: &select::Walk| -> Vec<Vec<[f64; 3]>> {
        w.states
            .iter()
            .map(|&s| (0..n).map(|i| v.pose(i, v.cell_of(s, i))).collect())
            .collect()
    };
    let mut strategies = 0;
    for s in 0..fv.meta().states {
        let r = road_state(s)?;
        let (fw, rw) = (select::all_from(&fv, s), select::all_from(&rv, r));
        let (fw, rw) = match (fw, rw) {
            (Ok(f), Ok(r)) => (f, r),
            (Err(_), Err(_)) => continue,
            (f, r) => return Err(format!("state {s}: free {:?}, roadmap {:?}", f.map(|_| ()), r.map(|_| ()))),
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
        for (a, b) in fw.iter().zip(&rw) {
            if poses(&fv, a) != poses(&rv, b) {
                return Err(format!(
                    "from {:?}, losses {:?}: free walk {:?}, roadmap walk {:?}",
                    (0..n).map(|i| fv.pose(i, fv.cell_of(s, i))).collect::<Vec<_>>(),
                    a.losses,
                    poses(&fv, a),
                    poses(&rv, b)
                ));
            }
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
            let (road, free) = (Built::new(&road), Built::new(&free));
            match compare(&road, &free) {
                Ok(k) => strategies += k,
                Err(e) => panic!(
                    "seed {seed}, prune {prune}: {e}\nmap:\n{map_text}scen:\n{scen_text}roadmap import:\n{}\nfree import:\n{}",
                    road.json, free.json
                ),
            }
            compared += 1;
        }
    }
    assert!(compared >= 40, "only {compared} instances compared");
    assert!(strategies >= 1000, "only {strategies} strategies compared");
}
