//! `paracord plot` and `paracord replay` through the real binary: every SVG
//! is parsed as XML and its content checked against the data it shows (the
//! `solve --json` strategies and the library's pairwise tables), for 2, 3 and
//! 4 robots, from scenarios and from tables; bad flags and traces are
//! rejected with messages that name them.

use std::path::{Path, PathBuf};
use std::process::Command;

use paracord::cspace::{self, STATE_FREE};
use paracord::progress::Silent;
use paracord::scenario::{self, CollisionModel};
use roxmltree::{Document, Node};
use serde_json::{json, Value};

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

struct Out {
    code: i32,
    stdout: String,
    stderr: String,
}

fn run(args: &[&str]) -> Out {
    let out = Command::new(env!("CARGO_BIN_EXE_paracord"))
        .args(args)
        .current_dir(root())
        .output()
        .unwrap_or_else(|e| panic!("cannot run paracord {args:?}: {e}"));
    Out {
        code: out.status.code().unwrap_or(-1),
        stdout: String::from_utf8_lossy(&out.stdout).into_owned(),
        stderr: String::from_utf8_lossy(&out.stderr).into_owned(),
    }
}

fn ok(args: &[&str]) -> Out {
    let out = run(args);
    assert_eq!(out.code, 0, "paracord {args:?} failed: {}", out.stderr);
    out
}

/// A fresh, private scratch directory for one test.
fn scratch(test: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("paracord-plots-{test}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap_or_else(|e| panic!("cannot create {}: {e}", dir.display()));
    dir
}

/// Every bundled fixed-path scenario and the 4-robot fixture, as paths
/// relative to the crate (roadmap scenarios: [`roadmap_inputs`]).
fn inputs() -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(root().join("scenarios"))
        .expect("scenarios/")
        .filter_map(|e| e.ok())
        .map(|e| format!("scenarios/{}", e.file_name().to_string_lossy()))
        .filter(|p| p.ends_with(".json") && !is_roadmap(p))
        .collect();
    v.sort();
    v.push("tests/data/plots/four-crossing.json".to_string());
    v
}

/// Whether a bundled scenario has robots on roadmaps.
fn is_roadmap(file: &str) -> bool {
    let text = std::fs::read_to_string(root().join(file)).expect("readable scenario");
    let v: Value = serde_json::from_str(&text).expect("scenario JSON");
    v["robots"]
        .as_array()
        .expect("robots")
        .iter()
        .any(|r| r.get("roadmap").is_some())
}

fn solve(input: &str, extra: &[&str]) -> Value {
    let mut args = vec!["solve", input, "--json"];
    args.extend_from_slice(extra);
    let out = ok(&args);
    serde_json::from_str(&out.stdout).unwrap_or_else(|e| panic!("solve {input}: not JSON: {e}"))
}

fn plot(input: &str, kind: &str, extra: &[&str], out: &Path) -> String {
    let o = out.to_str().expect("utf-8 path");
    let mut args = vec!["plot", input, "--kind", kind, "-o", o];
    args.extend_from_slice(extra);
    let res = ok(&args);
    assert!(
        res.stdout.contains(o),
        "plot should say what it wrote: {}",
        res.stdout
    );
    std::fs::read_to_string(out).unwrap_or_else(|e| panic!("{o}: {e}"))
}

fn parse<'a>(svg: &'a str, what: &str) -> Document<'a> {
    let doc = Document::parse(svg).unwrap_or_else(|e| panic!("{what}: not XML: {e}"));
    assert_eq!(doc.root_element().tag_name().name(), "svg", "{what}");
    doc
}

fn groups<'a, 'i>(node: Node<'a, 'i>, class: &str) -> Vec<Node<'a, 'i>> {
    node.descendants()
        .filter(|n| n.tag_name().name() == "g" && n.attribute("class") == Some(class))
        .collect()
}

fn one<'a, 'i>(node: Node<'a, 'i>, class: &str) -> Node<'a, 'i> {
    let g = groups(node, class);
    assert_eq!(g.len(), 1, "expected one <g class={class:?}>");
    g[0]
}

fn elements<'a, 'i>(node: Node<'a, 'i>, tag: &str) -> Vec<Node<'a, 'i>> {
    node.descendants()
        .filter(|n| n.tag_name().name() == tag)
        .collect()
}

fn attr(node: Node<'_, '_>, name: &str) -> String {
    node.attribute(name)
        .unwrap_or_else(|| panic!("<{}> has no {name}", node.tag_name().name()))
        .to_string()
}

fn num(node: Node<'_, '_>, name: &str) -> f64 {
    attr(node, name)
        .parse()
        .unwrap_or_else(|_| panic!("{name} is not a number"))
}

fn nums(text: &str) -> Vec<f64> {
    text.split(',')
        .map(|t| t.trim().parse().expect("number"))
        .collect()
}

fn points(node: Node<'_, '_>) -> Vec<(f64, f64)> {
    attr(node, "points")
        .split_whitespace()
        .map(|p| {
            let xy = nums(p);
            (xy[0], xy[1])
        })
        .collect()
}

fn u32s(v: &Value) -> Vec<u32> {
    v.as_array()
        .expect("array")
        .iter()
        .map(|x| x.as_u64().expect("integer") as u32)
        .collect()
}

fn cells_of(strategy: &Value) -> Vec<Vec<u32>> {
    strategy["cells"]
        .as_array()
        .expect("cells")
        .iter()
        .map(u32s)
        .collect()
}

/// The linear map a group declares with `data-world` and `data-px`.
struct Map {
    world: Vec<f64>,
    px: Vec<f64>,
}

impl Map {
    fn of(g: Node<'_, '_>) -> Map {
        Map {
            world: nums(&attr(g, "data-world")),
            px: nums(&attr(g, "data-px")),
        }
    }
    fn to_px(&self, x: f64, y: f64) -> (f64, f64) {
        let (w, p) = (&self.world, &self.px);
        (
            p[0] + (x - w[0]) / (w[1] - w[0]) * (p[1] - p[0]),
            p[2] + (y - w[2]) / (w[3] - w[2]) * (p[3] - p[2]),
        )
    }
    fn to_world(&self, px: f64, py: f64) -> (f64, f64) {
        let (w, p) = (&self.world, &self.px);
        (
            w[0] + (px - p[0]) / (p[1] - p[0]) * (w[1] - w[0]),
            w[2] + (py - p[2]) / (p[3] - p[2]) * (w[3] - w[2]),
        )
    }
    /// Pixels per world unit along x.
    fn scale(&self) -> f64 {
        (self.px[1] - self.px[0]) / (self.world[1] - self.world[0])
    }
}

fn check_strategy_groups(label: &str, within: Node<'_, '_>, sol: &Value) -> Vec<Vec<(f64, f64)>> {
    let strategies = sol["strategies"].as_array().expect("strategies");
    let gs = groups(within, "strategy");
    assert_eq!(
        gs.len(),
        strategies.len(),
        "{label}: one path per minimal strategy"
    );
    let selected = sol["selected"].as_u64().map(|k| k as usize);
    let mut out = Vec::new();
    for (k, (g, s)) in gs.iter().zip(strategies).enumerate() {
        assert_eq!(
            attr(*g, "data-strategy"),
            k.to_string(),
            "{label}: strategies in order"
        );
        let losses: Vec<String> = u32s(&s["losses"]).iter().map(|l| l.to_string()).collect();
        assert_eq!(
            attr(*g, "data-losses"),
            losses.join(","),
            "{label}: strategy {k} losses"
        );
        assert_eq!(
            attr(*g, "data-chosen") == "true",
            selected == Some(k),
            "{label}: strategy {k} chosen?"
        );
        let lines = elements(*g, "polyline");
        assert_eq!(lines.len(), 1, "{label}: strategy {k} is one path");
        let pts = points(lines[0]);
        assert_eq!(
            pts.len(),
            cells_of(s).len(),
            "{label}: strategy {k} has one vertex per stage boundary"
        );
        out.push(pts);
    }
    out
}

#[test]
fn cspace_planes_shade_exactly_the_overlapping_cells_and_draw_every_strategy_through_them() {
    let dir = scratch("cspace");
    let mut robots_seen = Vec::new();
    for input in inputs() {
        let sc = scenario::load(&root().join(&input)).expect("scenario");
        let n = sc.robots.len();
        robots_seen.push(n);
        let sol = solve(&input, &[]);
        let svg = plot(&input, "cspace", &[], &dir.join("c.svg"));
        let doc = parse(&svg, &input);
        let figure = one(doc.root_element(), "paracord-figure");
        assert_eq!(attr(figure, "data-kind"), "cspace");
        assert_eq!(attr(figure, "data-robots"), n.to_string());
        let cs = cspace::build(&sc, 1, &Silent).expect("fixed paths");
        let strategies = sol["strategies"].as_array().expect("strategies");
        if n == 3 {
            // The cube: three cylinders, one 3-D path per strategy.
            let cube = one(figure, "cube");
            let cyl = groups(cube, "cylinder");
            let pairs: Vec<String> = cyl.iter().map(|g| attr(*g, "data-pair")).collect();
            assert_eq!(pairs, ["0,1", "0,2", "1,2"], "{input}");
            for g in &cyl {
                let rects: usize = attr(*g, "data-rects").parse().expect("rects");
                let sides: usize = attr(*g, "data-sides").parse().expect("sides");
                assert!(
                    rects > 0 && sides >= 4,
                    "{input}: every pair of the scenario meets"
                );
                assert_eq!(
                    elements(*g, "polygon").len(),
                    2 * rects + sides,
                    "{input}: both caps and every side"
                );
            }
            let paths = check_strategy_groups(&input, cube, &sol);
            let markers = elements(one(cube, "markers"), "circle");
            let at = |c: Node<'_, '_>| (num(c, "cx"), num(c, "cy"));
            for p in &paths {
                let (s, g) = (at(markers[0]), at(markers[1]));
                assert!(
                    (p[0].0 - s.0).abs() <= 1.0 && (p[0].1 - s.1).abs() <= 1.0,
                    "{input}: starts at the start"
                );
                let e = p[p.len() - 1];
                assert!(
                    (e.0 - g.0).abs() <= 1.0 && (e.1 - g.1).abs() <= 1.0,
                    "{input}: ends at the goal"
                );
            }
            continue;
        }
        let mut overlapping = 0;
        let planes = groups(figure, "pair");
        assert_eq!(planes.len(), n * (n - 1) / 2, "{input}: one plane per pair");
        for (g, pair) in planes.iter().zip(&cs.pairs) {
            let (i, j) = (pair.i, pair.j);
            let label = format!("{input} pair ({i},{j})");
            assert_eq!(attr(*g, "data-pair"), format!("{i},{j}"));
            let map = Map::of(*g);
            let invalid = one(*g, "invalid");
            assert_eq!(
                attr(invalid, "data-block"),
                "1",
                "{label}: small tables are drawn exactly"
            );
            let rects: Vec<[f64; 4]> = elements(invalid, "rect")
                .iter()
                .map(|r| {
                    let (x, y, w, h) = (num(*r, "x"), num(*r, "y"), num(*r, "width"), num(*r, "height"));
                    [x, x + w, y, y + h]
                })
                .collect();
            for ci in 0..cs.robots[i].len() {
                for cj in 0..pair.cols {
                    let (px, py) = map.to_px(ci as f64, cj as f64);
                    let shaded = rects
                        .iter()
                        .any(|r| r[0] < px && px < r[1] && r[2] < py && py < r[3]);
                    let overlap = pair.get(ci, cj) & STATE_FREE == 0;
                    assert_eq!(
                        shaded, overlap,
                        "{label}: cell ({ci},{cj}) shaded iff the robots overlap there"
                    );
                    overlapping += overlap as usize;
                }
            }
            let paths = check_strategy_groups(&label, *g, &sol);
            for (k, (p, s)) in paths.iter().zip(strategies).enumerate() {
                for (t, (pt, cells)) in p.iter().zip(cells_of(s)).enumerate() {
                    let (x, y) = map.to_world(pt.0, pt.1);
                    assert!(
                        (x - cells[i] as f64).abs() < 0.3 && (y - cells[j] as f64).abs() < 0.3,
                        "{label}: strategy {k} vertex {t} at ({x:.2},{y:.2}), cells ({},{})",
                        cells[i],
                        cells[j]
                    );
                }
            }
        }
        assert!(overlapping > 0, "{input}: some pair of robots meets");
    }
    for n in [2, 3, 4] {
        assert!(robots_seen.contains(&n), "no {n}-robot input was plotted");
    }
}

#[test]
fn timing_cells_match_each_strategys_moves_and_waits() {
    let dir = scratch("timing");
    for input in inputs() {
        let sol = solve(&input, &[]);
        let svg = plot(&input, "timing", &[], &dir.join("t.svg"));
        let doc = parse(&svg, &input);
        let panels = groups(doc.root_element(), "timing");
        let strategies = sol["strategies"].as_array().expect("strategies");
        assert_eq!(
            panels.len(),
            strategies.len(),
            "{input}: one panel per minimal strategy"
        );
        let n = sol["robots"].as_array().expect("robots").len();
        for (k, (panel, s)) in panels.iter().zip(strategies).enumerate() {
            let losses = u32s(&s["losses"]);
            let cells = cells_of(s);
            let title = losses
                .iter()
                .map(|l| l.to_string())
                .collect::<Vec<_>>()
                .join(", ");
            assert!(
                svg.contains(&format!("strategy {k}: losses [{title}]")),
                "{input}: losses in the title of panel {k}"
            );
            let rows = groups(*panel, "row");
            assert_eq!(rows.len(), n, "{input}: one row per robot");
            let mut stage_w = None;
            for (i, row) in rows.iter().enumerate() {
                assert_eq!(attr(*row, "data-robot"), i.to_string());
                let rects = elements(*row, "rect");
                assert_eq!(
                    rects.len(),
                    losses[i] as usize,
                    "{input} strategy {k} robot {i}: one cell per stage before its goal"
                );
                let mut last_x = f64::NEG_INFINITY;
                for (st, r) in rects.iter().enumerate() {
                    let moved = cells[st + 1][i] != cells[st][i];
                    let filled = attr(*r, "fill") != "none";
                    assert_eq!(
                        filled,
                        moved,
                        "{input} strategy {k} robot {i} stage {}: moving is filled, waiting is outlined",
                        st + 1
                    );
                    let x = num(*r, "x");
                    assert!(x > last_x, "{input}: stages left to right");
                    if st > 0 {
                        let w = x - last_x;
                        let w0 = *stage_w.get_or_insert(w);
                        assert!((w - w0).abs() <= 1.0, "{input}: one column per stage");
                    }
                    last_x = x;
                }
            }
        }
    }
}

/// `[x, y]` of every vertex of `body` (scenario JSON) at `pose`.
fn body_outline(body: &Value, pose: [f64; 3]) -> Option<Vec<(f64, f64)>> {
    let v = body["polygon"]["vertices"].as_array()?;
    let (s, c) = pose[2].sin_cos();
    Some(
        v.iter()
            .map(|p| {
                let (x, y) = (p[0].as_f64().expect("x"), p[1].as_f64().expect("y"));
                (pose[0] + c * x - s * y, pose[1] + s * x + c * y)
            })
            .collect(),
    )
}

fn pose_of(v: &Value) -> [f64; 3] {
    let a: Vec<f64> = v
        .as_array()
        .expect("pose")
        .iter()
        .map(|x| x.as_f64().expect("num"))
        .collect();
    [a[0], a[1], a[2]]
}

fn check_workspace(input: &str, svg: &str, sol: &Value, chosen: usize) {
    let doc = parse(svg, input);
    let scenario: Value =
        serde_json::from_str(&std::fs::read_to_string(root().join(input)).expect("scenario")).expect("JSON");
    let ws = one(doc.root_element(), "workspace");
    let map = Map::of(ws);
    let sy = (map.px[3] - map.px[2]) / (map.world[3] - map.world[2]);
    assert!(
        (map.scale() + sy).abs() < 0.01 * map.scale(),
        "{input}: drawn to scale (equal axes)"
    );
    let strategy = &sol["strategies"][chosen];
    let poses = strategy["poses"].as_array().expect("poses");
    let robots = groups(ws, "robot");
    assert_eq!(robots.len(), scenario["robots"].as_array().expect("robots").len());
    let near = |a: (f64, f64), b: (f64, f64), what: &str| {
        assert!(
            (a.0 - b.0).abs() <= 1.5 && (a.1 - b.1).abs() <= 1.5,
            "{input}: {what}: drawn at {a:?}, expected {b:?}"
        );
    };
    for (i, g) in robots.iter().enumerate() {
        let spec = &scenario["robots"][i];
        let body = &spec["shape"];
        let trail = one(*g, "trail");
        assert_eq!(attr(trail, "data-strategy"), chosen.to_string());
        let outlines: Vec<Node<'_, '_>> = trail
            .children()
            .filter(|c| c.is_element() && matches!(c.tag_name().name(), "circle" | "polyline"))
            .collect();
        assert_eq!(
            outlines.len(),
            poses.len(),
            "{input} robot {i}: one outline per stage boundary"
        );
        for (k, (o, p)) in outlines.iter().zip(poses).enumerate() {
            let pose = pose_of(&p[i]);
            let what = format!("robot {i} at stage boundary {k}");
            match body_outline(body, pose) {
                None => {
                    assert_eq!(o.tag_name().name(), "circle", "{what}: a disc");
                    near((num(*o, "cx"), num(*o, "cy")), map.to_px(pose[0], pose[1]), &what);
                    let r = body["disc"]["radius"].as_f64().expect("radius");
                    assert!(
                        (num(*o, "r") - r * map.scale()).abs() <= 1.0,
                        "{input} {what}: radius to scale"
                    );
                }
                Some(vertices) => {
                    let pts = points(*o);
                    assert_eq!(pts.len(), vertices.len() + 1, "{what}: a closed outline");
                    for (v, pt) in vertices.iter().zip(&pts) {
                        near(*pt, map.to_px(v.0, v.1), &what);
                    }
                }
            }
        }
        let path0 = &spec["path"][0];
        let start = (path0[0].as_f64().expect("x"), path0[1].as_f64().expect("y"));
        let dot = elements(one(*g, "start"), "circle");
        near(
            (num(dot[0], "cx"), num(dot[0], "cy")),
            map.to_px(start.0, start.1),
            "start",
        );
        let goal = pose_of(&poses[poses.len() - 1][i]);
        let square = elements(one(*g, "goal"), "rect");
        let centre = (
            num(square[0], "x") + num(square[0], "width") / 2.0,
            num(square[0], "y") + num(square[0], "height") / 2.0,
        );
        near(centre, map.to_px(goal[0], goal[1]), "goal");
    }
}

#[test]
fn workspace_outlines_sit_at_the_chosen_strategys_poses() {
    let dir = scratch("workspace");
    for input in inputs() {
        let sol = solve(&input, &[]);
        let chosen = sol["selected"].as_u64().expect("a selected strategy") as usize;
        let svg = plot(&input, "workspace", &[], &dir.join("w.svg"));
        check_workspace(&input, &svg, &sol, chosen);
    }
}

#[test]
fn strategy_and_weights_flags_single_out_the_strategy_drawn() {
    let dir = scratch("choice");
    let input = "scenarios/crossing.json";
    let sol = solve(input, &[]);
    let svg = plot(input, "workspace", &["--strategy", "1"], &dir.join("w.svg"));
    check_workspace(input, &svg, &sol, 1);
    // Weights that favour r1 select [14, 10], as `solve --weights` says.
    let weighted = solve(input, &["--weights", "1,5"]);
    let k = weighted["selected"].as_u64().expect("selected") as usize;
    assert_eq!(k, 1);
    let svg = plot(input, "cspace", &["--weights", "1,5"], &dir.join("c.svg"));
    let doc = parse(&svg, input);
    let chosen: Vec<String> = groups(doc.root_element(), "strategy")
        .iter()
        .filter(|g| attr(**g, "data-chosen") == "true")
        .map(|g| attr(*g, "data-strategy"))
        .collect();
    assert_eq!(chosen, [k.to_string()]);
    let svg = plot(input, "timing", &["--strategy", "1"], &dir.join("t.svg"));
    assert!(svg.contains("strategy 1: losses [14, 10]  (chosen)"));
}

#[test]
fn plots_of_a_table_are_the_plots_of_its_scenario() {
    let dir = scratch("table");
    for input in [
        "scenarios/rotating-polygons.json",
        "tests/data/plots/four-crossing.json",
    ] {
        let table = dir.join("t.paracord");
        ok(&["build", input, "-o", table.to_str().expect("path"), "--json"]);
        for kind in ["cspace", "timing", "workspace"] {
            let a = plot(input, kind, &[], &dir.join("a.svg"));
            let b = plot(table.to_str().expect("path"), kind, &[], &dir.join("b.svg"));
            assert!(
                a == b,
                "{input} {kind}: the table's figure differs from the scenario's"
            );
        }
    }
}

#[test]
fn three_robots_of_200_cells_plot_in_well_under_5_mb() {
    let dir = scratch("large");
    let file = paracord::synthetic::crossing_star(3, 200, 7, CollisionModel::Synchronous);
    let sc_path = dir.join("star3x200.json");
    std::fs::write(&sc_path, serde_json::to_string(&file).expect("JSON")).expect("write scenario");
    let table = dir.join("star.paracord");
    ok(&[
        "build",
        sc_path.to_str().expect("path"),
        "-o",
        table.to_str().expect("path"),
        "--json",
    ]);
    let t = table.to_str().expect("path");
    let sol = solve(t, &[]);
    for kind in ["cspace", "timing", "workspace"] {
        let out = dir.join(format!("{kind}.svg"));
        let svg = plot(t, kind, &[], &out);
        let bytes = std::fs::metadata(&out).expect("svg").len();
        assert!(bytes < 5 << 20, "{kind}: {bytes} bytes, more than 5 MB");
        let doc = parse(&svg, kind);
        if kind == "cspace" {
            let cube = one(doc.root_element(), "cube");
            assert_eq!(groups(cube, "cylinder").len(), 3);
            check_strategy_groups("star3x200", cube, &sol);
        }
    }
}

#[test]
fn bad_plot_flags_and_inputs_are_named_in_the_error() {
    let dir = scratch("bad");
    let out = dir.join("x.svg");
    let o = out.to_str().expect("path");
    let cases: Vec<(Vec<&str>, i32, &str)> = vec![
        (
            vec!["plot", "scenarios/crossing.json", "--kind", "cspace", "--strategy", "7", "-o", o],
            1,
            "--strategy 7: the start state has 2 minimal strategies (give 0 to 1)",
        ),
        (
            vec!["plot", "scenarios/crossing.json", "--kind", "timing", "--weights", "1,2,3", "-o", o],
            1,
            "--weights 1,2,3: needs one weight per robot (2), got 3",
        ),
        (
            vec!["plot", "scenarios/crossing.json", "--kind", "timing", "--weights", "1,-2", "-o", o],
            1,
            "--weights 1,-2: weight 1 must be > 0, got -2",
        ),
        (
            vec!["plot", "scenarios/crossing.json", "--kind", "cspace", "-o", "fig.png"],
            1,
            "-o fig.png: plot writes SVG; give a file name ending in .svg",
        ),
        (
            vec!["plot", "scenarios/crossing.json", "--kind", "roadmap", "-o", o],
            2,
            "'roadmap' for '--kind <KIND>'",
        ),
        (
            vec!["plot", "scenarios/crossing.json", "--kind", "cspace", "--strategy", "1", "--weights", "1,1", "-o", o],
            2,
            "--strategy <K>",
        ),
        (
            vec!["plot", "no/such.json", "--kind", "cspace", "-o", o],
            1,
            "no/such.json: cannot read",
        ),
        (
            vec!["plot", "tests/data/plots/no-plan.json", "--kind", "timing", "-o", o],
            1,
            "head-on: no collision-free plan takes every robot to its goal from the start, so there is no timing diagram to draw",
        ),
        (
            vec!["replay", "scenarios/crossing.json", "-o", o],
            1,
            "replay writes an HTML page; give a file name ending in .html",
        ),
    ];
    for (args, code, message) in cases {
        let r = run(&args);
        assert_eq!(r.code, code, "{args:?}: exit code; stderr {}", r.stderr);
        assert!(
            r.stderr.contains(message),
            "{args:?}: expected {message:?} in {:?}",
            r.stderr
        );
    }
    assert!(!out.exists(), "no figure is written on error");
    // Without a plan, the coordination space is still worth a look.
    let svg = plot("tests/data/plots/no-plan.json", "cspace", &[], &out);
    let doc = parse(&svg, "no-plan");
    assert!(groups(doc.root_element(), "strategy").is_empty());
    assert!(!elements(one(doc.root_element(), "invalid"), "rect").is_empty());
}

/// A recorded run in the trace format, made from a strategy of `solve
/// --json` with robot `late` arriving `delay` seconds late at every boundary.
fn trace_of(sol: &Value, k: usize, late: usize, delay: f64) -> Value {
    let s = &sol["strategies"][k];
    let cells = cells_of(s);
    let poses = s["poses"].as_array().expect("poses");
    let dt = sol["dt"].as_f64().expect("dt");
    let names: Vec<String> = sol["robots"]
        .as_array()
        .expect("robots")
        .iter()
        .map(|r| r.as_str().expect("name").to_string())
        .collect();
    let lasts: Vec<u32> = (0..names.len()).map(|i| cells[cells.len() - 1][i]).collect();
    let stage_len = dt + delay;
    let robots: Vec<Value> = names
        .iter()
        .enumerate()
        .map(|(i, name)| {
            let mut v = Vec::new();
            for (b, p) in poses.iter().enumerate() {
                let [x, y, theta] = pose_of(&p[i]);
                let t = b as f64 * stage_len - if i == late || b == 0 { 0.0 } else { delay };
                v.push(json!({ "t": t, "x": x, "y": y, "theta": theta }));
            }
            json!({ "name": name, "poses": v })
        })
        .collect();
    let stages: Vec<Value> = (1..cells.len())
        .map(|st| {
            let decisions: Vec<&str> = (0..names.len())
                .map(|i| {
                    if cells[st][i] != cells[st - 1][i] {
                        "move"
                    } else {
                        "halt"
                    }
                })
                .collect();
            let held: Vec<&String> = (0..names.len())
                .filter(|&i| cells[st][i] == cells[st - 1][i] && cells[st - 1][i] != lasts[i])
                .map(|i| &names[i])
                .collect();
            json!({ "stage": st, "t_start": (st - 1) as f64 * stage_len, "t_end": st as f64 * stage_len,
                    "decisions": decisions, "held": held })
        })
        .collect();
    json!({ "format": "paracord-trace", "version": 1, "scenario": sol["scenario"], "dt": dt,
            "robots": robots, "stages": stages })
}

#[test]
fn replay_page_is_self_contained_and_bad_traces_are_named() {
    let dir = scratch("replay");
    let input = "scenarios/fig6-s-curves.json";
    let page = dir.join("r.html");
    let p = page.to_str().expect("path");
    let r = ok(&["replay", input, "-o", p]);
    assert!(r.stdout.contains("replay of fig6-s-curves"), "{}", r.stdout);
    let html = std::fs::read_to_string(&page).expect("page");
    for needle in ["<script src", "<link", "https://", "@import", "url("] {
        assert!(
            !html.contains(needle),
            "the page must not load anything ({needle:?} found)"
        );
    }
    let without_svg_ns = html.replace("http://www.w3.org/2000/svg", "");
    assert!(!without_svg_ns.contains("http://"), "no network addresses");
    assert!(html.contains("id=\"slider\"") && html.contains("id=\"play\""));

    let sol = solve(input, &[]);
    let good = trace_of(&sol, 0, 1, 0.2);
    let trace = dir.join("run.json");
    std::fs::write(&trace, good.to_string()).expect("trace");
    let t = trace.to_str().expect("path");
    let r = ok(&["replay", input, "--trace", t, "-o", p]);
    assert!(r.stdout.contains("recorded run"), "{}", r.stdout);

    let mut bad_cases: Vec<(Value, String)> = Vec::new();
    let mut v = good.clone();
    v["robots"][1]["name"] = json!("zz");
    bad_cases.push((
        v,
        "robots [\"s1\", \"zz\", \"cross\"] do not match the table's [\"s1\", \"s2\", \"cross\"]".into(),
    ));
    let mut v = good.clone();
    v["robots"][0]["poses"][3]["t"] = json!(-1.0);
    bad_cases.push((
        v,
        "robots[0].poses[3].t: -1 s is earlier than the pose before it".into(),
    ));
    let mut v = good.clone();
    v["stages"][2]["decisions"] = json!(["move"]);
    bad_cases.push((v, "stages[2].decisions: needs one per robot (3), got 1".into()));
    let mut v = good.clone();
    v["stages"][0]["held"] = json!(["nobody"]);
    bad_cases.push((v, "stages[0].held[0]: no robot named \"nobody\"".into()));
    let mut v = good.clone();
    v["stages"][1]["decisions"][0] = json!("jump");
    bad_cases.push((v, "stages[1].decisions[0]: unknown variant `jump`".into()));
    let mut v = good.clone();
    v["version"] = json!(9);
    bad_cases.push((v, "version: this paracord reads version 1, got 9".into()));
    let mut v = good.clone();
    v["scenario_hash"] = json!("0000000000000000");
    bad_cases.push((
        v,
        "recorded on scenario \"fig6-s-curves\" (hash 0000000000000000)".into(),
    ));
    for (v, message) in bad_cases {
        std::fs::write(&trace, v.to_string()).expect("trace");
        let r = run(&["replay", input, "--trace", t, "-o", p]);
        assert_eq!(r.code, 1, "{message}: {}", r.stderr);
        let want = format!("--trace {t}: {message}");
        assert!(r.stderr.contains(&want), "expected {want:?} in {:?}", r.stderr);
    }
}

#[test]
fn a_recording_of_the_executive_becomes_a_trace_that_checks() {
    use paracord::ipc::{command_kind, Command as Cmd, PoseReport, Progress};
    use paracord::plot::replay::{Decision, Trace};
    use paracord::report::Recording;

    let sc = scenario::load(&root().join("scenarios/crossing.json")).expect("scenario");
    let built = paracord::build::build(&sc, Default::default(), &Silent).expect("build");
    let meta = built.meta.clone();
    let s0 = 1_000_000_000u64;
    let ms = |m: u64| s0 + m * 1_000_000;
    let progress = |robot: u32, stage: u64, cell: u32, at: u64| Progress {
        stage_done: stage,
        robot,
        cell,
        x: cell as f64,
        sent_ns: ms(at),
        ..Progress::default()
    };
    let command = |robot: u32, stage: u64, kind: u32, from: u32, at: u64| Cmd {
        stage,
        robot,
        kind,
        from_cell: from,
        target_cell: from + (kind == command_kind::MOVE) as u32,
        sent_ns: ms(at),
        ..Cmd::default()
    };
    let rec = Recording {
        progress: vec![
            progress(0, 0, 0, 0),
            progress(1, 0, 0, 1),
            progress(0, 1, 1, 500),
            progress(1, 1, 0, 530),
        ],
        poses: vec![PoseReport {
            stage: 1,
            robot: 0,
            x: 0.5,
            t_ns: ms(250),
            ..PoseReport::default()
        }],
        commands: vec![
            command(0, 1, command_kind::MOVE, 0, 2),
            command(1, 1, command_kind::HALT, 0, 3),
        ],
        start_ns: s0,
        end_ns: ms(600),
    };
    let trace = Trace::from_recording(&meta, &rec);
    trace
        .check(&meta)
        .expect("a recording's trace satisfies the format");
    assert_eq!(trace.stages.len(), 1);
    let st = &trace.stages[0];
    assert_eq!(st.decisions, [Decision::Move, Decision::Halt]);
    assert_eq!(st.held, ["r1"]);
    assert!((st.t_start - 0.002).abs() < 1e-9 && (st.t_end - 0.530).abs() < 1e-9);
    let xs: Vec<f64> = trace.robots[0].poses.iter().map(|p| p.x).collect();
    assert_eq!(xs, [0.0, 0.5, 1.0], "progress and telemetry merged in time order");
    // And what it writes reads back.
    let dir = scratch("recording");
    let file = dir.join("run.json");
    trace.write(&file).expect("write");
    assert_eq!(Trace::load(&file, &meta).expect("reads back"), trace);
}

/// Whether point (x, y) of the coordination plane lies inside one of `rects`.
fn covered(rects: &[[f64; 4]], x: f64, y: f64) -> bool {
    rects.iter().any(|r| r[0] < x && x < r[1] && r[2] < y && y < r[3])
}

#[test]
fn simplified_invalid_sets_cover_exactly_the_invalid_cells() {
    use paracord::plot::cspace::simplify;
    use paracord::plot::PairGrid;
    let mut seed = 0x2545_f491_4f6c_dd1du64;
    let mut next = move || {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        seed
    };
    for case in 0..40 {
        let (rows, cols) = (2 + (next() % 30) as usize, 2 + (next() % 30) as usize);
        // Blobs and speckle, like real invalid sets and worse.
        let (cx, cy, r) = (
            (next() % rows as u64) as f64,
            (next() % cols as u64) as f64,
            (next() % 12) as f64,
        );
        let invalid: Vec<bool> = (0..rows * cols)
            .map(|k| {
                let (i, j) = ((k / cols) as f64, (k % cols) as f64);
                (i - cx).hypot(j - cy) < r || next() % 17 == 0
            })
            .collect();
        let grid = PairGrid {
            i: 0,
            j: 1,
            rows,
            cols,
            invalid,
        };
        let s = simplify(&grid);
        assert_eq!(s.block, 1, "case {case}: small grids are drawn exactly");
        assert_eq!(s.invalid_cells, grid.invalid.iter().filter(|b| **b).count());
        for ci in 0..rows {
            for cj in 0..cols {
                assert_eq!(
                    covered(&s.rects, ci as f64, cj as f64),
                    grid.get(ci, cj),
                    "case {case}: cell ({ci},{cj})"
                );
            }
        }
        let area: f64 = s.rects.iter().map(|r| (r[1] - r[0]) * (r[3] - r[2])).sum();
        assert!(
            (area - s.invalid_cells as f64).abs() < 1e-9,
            "case {case}: rectangles do not overlap"
        );
        // Every outline edge separates an invalid cell from a valid one (or the border).
        let inv = |i: isize, j: isize| {
            i >= 0 && j >= 0 && (i as usize) < rows && (j as usize) < cols && grid.get(i as usize, j as usize)
        };
        let mut boundary = 0;
        for i in -1..rows as isize {
            for j in -1..cols as isize {
                boundary += (inv(i, j) != inv(i + 1, j)) as usize + (inv(i, j) != inv(i, j + 1)) as usize;
            }
        }
        let length: f64 = s
            .outline
            .iter()
            .map(|[(x0, y0), (x1, y1)]| (x1 - x0) + (y1 - y0))
            .sum();
        assert!(
            (length - boundary as f64).abs() < 1e-9,
            "case {case}: the outline is the whole boundary"
        );
        for [(x0, y0), (x1, y1)] in &s.outline {
            let vertical = x0 == x1;
            let (from, to) = if vertical { (*y0, *y1) } else { (*x0, *x1) };
            let mut m = from + 0.5;
            while m < to {
                let (a, b) = if vertical {
                    (covered(&s.rects, x0 - 0.25, m), covered(&s.rects, x0 + 0.25, m))
                } else {
                    (covered(&s.rects, m, y0 - 0.25), covered(&s.rects, m, y0 + 0.25))
                };
                assert_ne!(a, b, "case {case}: outline edge {x0},{y0}..{x1},{y1} at {m}");
                m += 1.0;
            }
        }
    }
    // A checkerboard of 200 × 200 cells needs 20,000 rectangles exactly;
    // blocks keep it drawable, conservatively (every invalid cell stays shaded).
    let (rows, cols) = (200, 200);
    let grid = PairGrid {
        i: 0,
        j: 1,
        rows,
        cols,
        invalid: (0..rows * cols).map(|k| (k / cols + k % cols) % 2 == 0).collect(),
    };
    let s = simplify(&grid);
    assert!(s.block > 1 && s.rects.len() <= paracord::plot::cspace::MAX_RECTS_PER_PAIR);
    for ci in 0..rows {
        for cj in 0..cols {
            if grid.get(ci, cj) {
                assert!(covered(&s.rects, ci as f64, cj as f64), "cell ({ci},{cj}) lost");
            }
        }
    }
}
