//! `paracord plot` and `paracord replay` through the real binary: every SVG
//! is parsed as XML and its content checked against the data it shows (the
//! `solve --json` strategies and the library's pairwise tables), for 2, 3 and
//! 4 robots on fixed paths and on roadmaps, from scenarios and from tables;
//! bad flags and traces are rejected with messages that name them.

use crate::support::harness;

use std::path::Path;

use harness::json::{cells as cells_of, u32s};
use harness::{root, solve_json as solve, Output, TestDir};
use paracord::cspace::fixed_path::{self as cspace, STATE_FREE};
use paracord::model::scenario::{self, CollisionModel};
use paracord::progress::Silent;
use paracord::table::TableView;
use roxmltree::{Document, Node};
use serde_json::{json, Value};

/// `paracord ARGS` in the crate root.
fn run(args: &[&str]) -> Output {
    harness::paracord(args)
}

/// `paracord ARGS` in the crate root, which must exit 0.
fn ok(args: &[&str]) -> Output {
    let out = run(args);
    assert_eq!(out.code(), Some(0), "paracord {args:?} failed: {}", out.stderr);
    out
}

/// Every bundled fixed-path scenario and the 4-robot fixture, as paths
/// relative to the crate (roadmap scenarios: [`roadmap_inputs`]).
fn inputs() -> Vec<String> {
    let mut v = harness::json::bundled_scenarios(false);
    v.push("tests/data/plots/four-crossing.json".to_string());
    v
}

/// Every bundled roadmap scenario (2, 3 and 4 robots) and the tiny fixture.
fn roadmap_inputs() -> Vec<String> {
    let mut v = harness::json::bundled_scenarios(true);
    v.push("tests/data/plots/tiny-roadmap.json".to_string());
    v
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
    let dir = TestDir::new("cspace");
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

/// The stages (1-based) that cost robot `i` of a strategy (its joint states
/// `cells`, ending at every goal) under the scenario's loss convention
/// (docs/reference.md): `time_away`, every stage but those it begins at its goal
/// and stays; `arrival`, those too unless it stays at its goal for good.
fn costly_stages(cells: &[Vec<u32>], i: usize, arrival: bool) -> Vec<usize> {
    let goal = cells[cells.len() - 1][i];
    let at = |k: usize| cells[k][i] == goal;
    (1..cells.len())
        .filter(|&st| !(at(st - 1) && at(st) && (!arrival || (st..cells.len()).all(at))))
        .collect()
}

/// The cells robot `i` visits in a strategy, in order of first visit.
fn first_visits(cells: &[Vec<u32>], i: usize) -> Vec<u32> {
    let mut v: Vec<u32> = Vec::new();
    for c in cells {
        if !v.contains(&c[i]) {
            v.push(c[i]);
        }
    }
    v
}

#[test]
fn roadmap_planes_shade_where_the_bodies_overlap_at_the_cells_of_the_chosen_route() {
    use paracord::model::geometry::static_clear;
    let dir = TestDir::new("roadmap-cspace");
    let mut robots_seen = Vec::new();
    for input in roadmap_inputs() {
        let sc = scenario::load(&root().join(&input)).expect("scenario");
        let n = sc.robots.len();
        robots_seen.push(n);
        let built = paracord::build::build(&sc, Default::default(), &Silent).expect("build");
        let rs = built.roadmap_space().expect("a roadmap build");
        let sol = solve(&input, &[]);
        let strategies = sol["strategies"].as_array().expect("strategies");
        let chosen = sol["selected"].as_u64().expect("selected") as usize;
        let route = cells_of(&strategies[chosen]);
        // `solve --json` cells are the library's cell numbers: their poses agree.
        let poses = strategies[chosen]["poses"].as_array().expect("poses");
        for (k, st) in route.iter().enumerate() {
            for i in 0..n {
                let want = pose_of(&poses[k][i]);
                let got = rs.robots[i].poses[st[i] as usize].to_array();
                assert!(
                    (0..3).all(|d| (got[d] - want[d]).abs() < 1e-9),
                    "{input}: robot {i} cell {} is at {got:?}, solve says {want:?}",
                    st[i]
                );
            }
        }
        let svg = plot(&input, "cspace", &[], &dir.join("c.svg"));
        let doc = parse(&svg, &input);
        let figure = one(doc.root_element(), "paracord-figure");
        assert_eq!(attr(figure, "data-kind"), "cspace");
        assert_eq!(attr(figure, "data-problem"), "roadmaps");
        assert!(groups(figure, "cube").is_empty(), "{input}: no cube for roadmaps");
        // The caption says what the axes and the shading are.
        let caption = one(figure, "caption");
        let text: String = elements(caption, "text")
            .iter()
            .filter_map(|t| t.text())
            .collect::<Vec<_>>()
            .join(" ");
        for needle in [
            "roadmap: axes are the cells".to_string(),
            format!("visit in strategy {chosen}, in order of first visit"),
            "shaded = bodies overlap".to_string(),
        ] {
            assert!(
                text.contains(&needle),
                "{input}: caption {text:?} lacks {needle:?}"
            );
        }
        let axes: Vec<Vec<u32>> = (0..n).map(|i| first_visits(&route, i)).collect();
        let planes = groups(figure, "pair");
        assert_eq!(planes.len(), n * (n - 1) / 2, "{input}: one plane per pair");
        let mut overlapping = 0;
        for (g, pair) in planes.iter().zip(&rs.pairs) {
            let (i, j) = (pair.i, pair.j);
            let label = format!("{input} pair ({i},{j})");
            assert_eq!(attr(*g, "data-pair"), format!("{i},{j}"));
            let listed = |k: &str| -> Vec<u32> { nums(&attr(*g, k)).iter().map(|c| *c as u32).collect() };
            assert_eq!(
                listed("data-cells-i"),
                axes[i],
                "{label}: x axis = robot {i}'s route"
            );
            assert_eq!(
                listed("data-cells-j"),
                axes[j],
                "{label}: y axis = robot {j}'s route"
            );
            let map = Map::of(*g);
            let invalid = one(*g, "invalid");
            assert_eq!(attr(invalid, "data-block"), "1", "{label}: drawn exactly");
            let rects: Vec<[f64; 4]> = elements(invalid, "rect")
                .iter()
                .map(|r| {
                    let (x, y, w, h) = (num(*r, "x"), num(*r, "y"), num(*r, "width"), num(*r, "height"));
                    [x, x + w, y, y + h]
                })
                .collect();
            for (a, &ci) in axes[i].iter().enumerate() {
                for (b, &cj) in axes[j].iter().enumerate() {
                    let (px, py) = map.to_px(a as f64, b as f64);
                    let shaded = covered(&rects, px, py);
                    let overlap = !pair.ok(ci as usize, cj as usize);
                    let clear = static_clear(
                        &sc.robots[i].shape,
                        &rs.robots[i].poses[ci as usize],
                        &sc.robots[j].shape,
                        &rs.robots[j].poses[cj as usize],
                    );
                    assert_eq!(
                        overlap, !clear,
                        "{label}: the motion table's standing bit is the static check"
                    );
                    assert_eq!(
                        shaded, overlap,
                        "{label}: cells ({ci},{cj}) shaded iff the bodies overlap there"
                    );
                    overlapping += overlap as usize;
                }
            }
            // The chosen strategy, and those whose cells all lie on both axes.
            let fits = |k: usize| {
                cells_of(&strategies[k])
                    .iter()
                    .all(|c| axes[i].contains(&c[i]) && axes[j].contains(&c[j]))
            };
            let mut want: Vec<usize> = (0..strategies.len()).filter(|&k| fits(k)).collect();
            want.sort();
            let drawn = groups(*g, "strategy");
            let mut got: Vec<usize> = drawn
                .iter()
                .map(|d| attr(*d, "data-strategy").parse().expect("index"))
                .collect();
            got.sort();
            assert!(want.contains(&chosen));
            assert_eq!(got, want, "{label}: the chosen strategy and those on its axes");
            for d in &drawn {
                let k: usize = attr(*d, "data-strategy").parse().expect("index");
                assert_eq!(
                    attr(*d, "data-chosen") == "true",
                    k == chosen,
                    "{label}: strategy {k} chosen?"
                );
                let lines = elements(*d, "polyline");
                assert_eq!(lines.len(), 1, "{label}: strategy {k} is one path");
                let pts = points(lines[0]);
                let cells = cells_of(&strategies[k]);
                assert_eq!(
                    pts.len(),
                    cells.len(),
                    "{label}: strategy {k}: one vertex per stage boundary"
                );
                for (t, (pt, c)) in pts.iter().zip(&cells).enumerate() {
                    let (x, y) = map.to_world(pt.0, pt.1);
                    let a = axes[i].iter().position(|v| *v == c[i]).expect("on the axis") as f64;
                    let b = axes[j].iter().position(|v| *v == c[j]).expect("on the axis") as f64;
                    assert!(
                        (x - a).abs() < 0.3 && (y - b).abs() < 0.3,
                        "{label}: strategy {k} vertex {t} at ({x:.2},{y:.2}), expected ({a},{b})"
                    );
                }
            }
        }
        assert!(overlapping > 0, "{input}: some pair of robots meets on the route");
    }
    for n in [2, 3, 4] {
        assert!(robots_seen.contains(&n), "no {n}-robot roadmap input was plotted");
    }
}

#[test]
fn timing_cells_match_each_strategys_moves_and_waits() {
    let dir = TestDir::new("timing");
    let mut roadmap_robots = Vec::new();
    for input in inputs().into_iter().chain(roadmap_inputs()) {
        let spec = harness::json::read(&input);
        let arrival = spec["loss"].as_str() == Some("arrival");
        if harness::json::is_roadmap(&input) {
            roadmap_robots.push(spec["robots"].as_array().expect("robots").len());
        }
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
            // Stage st's cell spans x from st - 1 to st in the panel's map.
            let map = Map::of(*panel);
            let rows = groups(*panel, "row");
            assert_eq!(rows.len(), n, "{input}: one row per robot");
            for (i, row) in rows.iter().enumerate() {
                assert_eq!(attr(*row, "data-robot"), i.to_string());
                let rects = elements(*row, "rect");
                let want = costly_stages(&cells, i, arrival);
                assert_eq!(
                    want.len(),
                    losses[i] as usize,
                    "{input} strategy {k} robot {i}: the loss counts the stages that cost"
                );
                assert_eq!(
                    rects.len(),
                    want.len(),
                    "{input} strategy {k} robot {i}: one cell per stage that costs"
                );
                for (r, &st) in rects.iter().zip(&want) {
                    let (x0, _) = map.to_world(num(*r, "x"), 0.0);
                    let (x1, _) = map.to_world(num(*r, "x") + num(*r, "width"), 0.0);
                    assert!(
                        x0 > st as f64 - 1.0 - 0.05 && x1 < st as f64 + 0.05 && x1 > x0,
                        "{input} strategy {k} robot {i}: a cell in stage {st}'s column, drawn at {x0:.2}..{x1:.2}"
                    );
                    let moved = cells[st][i] != cells[st - 1][i];
                    let filled = attr(*r, "fill") != "none";
                    assert_eq!(
                        filled, moved,
                        "{input} strategy {k} robot {i} stage {st}: moving is filled, waiting is outlined"
                    );
                }
            }
        }
    }
    for n in [2, 3, 4] {
        assert!(
            roadmap_robots.contains(&n),
            "no {n}-robot roadmap input was drawn"
        );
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
    let scenario = harness::json::read(input);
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
        // The start: the path's first waypoint, or the start node of a roadmap.
        let start = match spec["path"].get(0) {
            Some(p0) => (p0[0].as_f64().expect("x"), p0[1].as_f64().expect("y")),
            None => {
                let p = pose_of(&poses[0][i]);
                (p[0], p[1])
            }
        };
        let dot = elements(one(*g, "start"), "circle");
        near(
            (num(dot[0], "cx"), num(dot[0], "cy")),
            map.to_px(start.0, start.1),
            "start",
        );
        let free_motion = spec["goal"].is_object();
        if spec.get("roadmap").is_some() || free_motion {
            // The route: one polyline along the edges (lattice steps) through every pose of the strategy.
            let route = one(*g, "route");
            assert_eq!(attr(route, "data-strategy"), chosen.to_string());
            let lines = elements(route, "polyline");
            assert_eq!(lines.len(), 1, "{input} robot {i}: one route");
            let pts = points(lines[0]);
            for (k, p) in poses.iter().enumerate() {
                let [x, y, _] = pose_of(&p[i]);
                let q = map.to_px(x, y);
                let d = pts
                    .windows(2)
                    .map(|w| segment_distance(q, w[0], w[1]))
                    .fold(f64::INFINITY, f64::min);
                assert!(
                    d <= 1.5,
                    "{input} robot {i}: the route passes the pose of stage boundary {k} ({d:.1} px off)"
                );
            }
        }
        let goal = pose_of(&poses[poses.len() - 1][i]);
        let square = elements(one(*g, "goal"), "rect");
        let centre = (
            num(square[0], "x") + num(square[0], "width") / 2.0,
            num(square[0], "y") + num(square[0], "height") / 2.0,
        );
        near(centre, map.to_px(goal[0], goal[1]), "goal");
    }
    check_roadmap_edges(input, &scenario, ws, &map);
}

/// Distance from point `p` to the segment `a`-`b`.
fn segment_distance(p: (f64, f64), a: (f64, f64), b: (f64, f64)) -> f64 {
    let (dx, dy) = (b.0 - a.0, b.1 - a.1);
    let len2 = dx * dx + dy * dy;
    let u = if len2 > 0.0 {
        (((p.0 - a.0) * dx + (p.1 - a.1) * dy) / len2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    (p.0 - a.0 - u * dx).hypot(p.1 - a.1 - u * dy)
}

/// Robot `i`'s roadmap in scenario JSON: a key naming it (shared roadmaps
/// by name, inline ones by robot) and its `nodes` / `edges` object.
fn roadmap_spec(scenario: &Value, i: usize) -> Option<(String, &Value)> {
    let r = scenario["robots"][i].get("roadmap")?;
    Some(match r.as_str() {
        Some(name) => (format!("named {name}"), &scenario["roadmaps"][name]),
        None => (format!("inline {i}"), r),
    })
}

/// On roadmaps: one `roadmap` group per distinct roadmap naming its robots,
/// one `edge` polyline per edge through its nodes and waypoints, one dot per node.
fn check_roadmap_edges(input: &str, scenario: &Value, ws: Node<'_, '_>, map: &Map) {
    let n = scenario["robots"].as_array().expect("robots").len();
    let mut maps: Vec<(String, &Value, Vec<usize>)> = Vec::new();
    for i in 0..n {
        let Some((key, spec)) = roadmap_spec(scenario, i) else {
            return;
        };
        match maps.iter_mut().find(|m| m.0 == key) {
            Some(m) => m.2.push(i),
            None => maps.push((key, spec, vec![i])),
        }
    }
    let drawn = groups(ws, "roadmap");
    assert_eq!(
        drawn.len(),
        maps.len(),
        "{input}: one drawing per distinct roadmap"
    );
    for (g, (key, spec, robots)) in drawn.iter().zip(&maps) {
        let on: Vec<String> = robots.iter().map(|r| r.to_string()).collect();
        assert_eq!(attr(*g, "data-robots"), on.join(","), "{input}: robots on {key}");
        let node = |name: &str| {
            let p = &spec["nodes"][name];
            (p[0].as_f64().expect("x"), p[1].as_f64().expect("y"))
        };
        let edges = spec["edges"].as_array().expect("edges");
        let drawn_edges = groups(*g, "edge");
        assert_eq!(
            drawn_edges.len(),
            edges.len(),
            "{input} {key}: one polyline per edge"
        );
        for (k, (d, e)) in drawn_edges.iter().zip(edges).enumerate() {
            let (from, to) = (e[0].as_str().expect("from"), e[1].as_str().expect("to"));
            assert_eq!(attr(*d, "data-edge"), k.to_string());
            assert_eq!(attr(*d, "data-from"), from, "{input} {key} edge {k}");
            assert_eq!(attr(*d, "data-to"), to, "{input} {key} edge {k}");
            let mut want = vec![node(from)];
            for p in e.get(2).and_then(|v| v.as_array()).into_iter().flatten() {
                want.push((p[0].as_f64().expect("x"), p[1].as_f64().expect("y")));
            }
            want.push(node(to));
            let lines = elements(*d, "polyline");
            assert_eq!(lines.len(), 1, "{input} {key} edge {k}: one polyline");
            let got = points(lines[0]);
            assert_eq!(
                got.len(),
                want.len(),
                "{input} {key} edge {k}: through every waypoint"
            );
            for (p, w) in got.iter().zip(&want) {
                let q = map.to_px(w.0, w.1);
                assert!(
                    (p.0 - q.0).abs() <= 1.5 && (p.1 - q.1).abs() <= 1.5,
                    "{input} {key} edge {k}: vertex at {p:?}, expected {q:?}"
                );
            }
        }
        let nodes = spec["nodes"].as_object().expect("nodes");
        let dots = elements(one(*g, "nodes"), "circle");
        assert_eq!(dots.len(), nodes.len(), "{input} {key}: one dot per node");
        for (name, p) in nodes {
            let q = map.to_px(p[0].as_f64().expect("x"), p[1].as_f64().expect("y"));
            assert!(
                dots.iter()
                    .any(|c| (num(*c, "cx") - q.0).abs() <= 1.5 && (num(*c, "cy") - q.1).abs() <= 1.5),
                "{input} {key}: node {name} drawn"
            );
        }
    }
}

#[test]
fn workspace_outlines_sit_at_the_chosen_strategys_poses() {
    let dir = TestDir::new("workspace");
    for input in inputs().into_iter().chain(roadmap_inputs()) {
        let sol = solve(&input, &[]);
        let chosen = sol["selected"].as_u64().expect("a selected strategy") as usize;
        let svg = plot(&input, "workspace", &[], &dir.join("w.svg"));
        check_workspace(&input, &svg, &sol, chosen);
    }
}

#[test]
fn strategy_and_weights_flags_single_out_the_strategy_drawn() {
    let dir = TestDir::new("choice");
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
    let dir = TestDir::new("table");
    // three-roadmaps: from a table the roadmap planes are recomputed with the
    // static check, from the scenario read from the motion tables.
    for input in [
        "scenarios/rotating-polygons.json",
        "tests/data/plots/four-crossing.json",
        "scenarios/three-roadmaps.json",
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
    let dir = TestDir::new("large");
    let file = paracord::model::synthetic::crossing_star(3, 200, 7, CollisionModel::Synchronous);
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
    let dir = TestDir::new("bad");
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
        assert_eq!(r.code(), Some(code), "{args:?}: exit code; stderr {}", r.stderr);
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
    let dir = TestDir::new("replay");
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
        assert_eq!(r.code(), Some(1), "{message}: {}", r.stderr);
        let want = format!("--trace {t}: {message}");
        assert!(r.stderr.contains(&want), "expected {want:?} in {:?}", r.stderr);
    }
}

#[test]
fn a_recording_of_the_executive_becomes_a_trace_that_checks() {
    use paracord::fleet::ipc::{command_kind, Command as Cmd, PoseReport, Progress};
    use paracord::fleet::report::Recording;
    use paracord::fleet::trace::{Decision, Trace};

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
    let dir = TestDir::new("recording");
    let file = dir.join("run.json");
    trace.write(&file).expect("write");
    assert_eq!(Trace::load(&file, &meta).expect("reads back"), trace);
}

#[test]
fn a_roadmap_recording_tells_waiting_from_resting_at_the_goal() {
    use paracord::fleet::ipc::{command_kind, Command as Cmd, Progress};
    use paracord::fleet::report::Recording;
    use paracord::fleet::trace::Trace;

    let sc = scenario::load(&root().join("tests/data/plots/tiny-roadmap.json")).expect("scenario");
    let built = paracord::build::build(&sc, Default::default(), &Silent).expect("build");
    let rs = built.roadmap_space().expect("roadmaps");
    let (start, goal) = (
        [rs.robots[0].geometry.start, rs.robots[1].geometry.start],
        [rs.robots[0].geometry.goal, rs.robots[1].geometry.goal],
    );
    let meta = built.meta.clone();
    let ms = |m: u64| 1_000_000_000 + m * 1_000_000;
    let progress = |robot: u32, stage: u64, cell: u32, at: u64| Progress {
        stage_done: stage,
        robot,
        cell,
        sent_ns: ms(at),
        ..Progress::default()
    };
    let command = |robot: u32, stage: u64, kind: u32, from: u32, to: u32, at: u64| Cmd {
        stage,
        robot,
        kind,
        from_cell: from,
        target_cell: to,
        sent_ns: ms(at),
        ..Cmd::default()
    };
    // r1 rests at its goal (a node, not the last cell) while r0 waits, then r0 goes.
    let rec = Recording {
        progress: vec![
            progress(0, 0, start[0], 0),
            progress(1, 0, goal[1], 0),
            progress(0, 1, start[0], 200),
            progress(1, 1, goal[1], 200),
            progress(0, 2, goal[0], 400),
            progress(1, 2, goal[1], 400),
        ],
        poses: vec![],
        commands: vec![
            command(0, 1, command_kind::HALT, start[0], start[0], 1),
            command(1, 1, command_kind::HALT, goal[1], goal[1], 1),
            command(0, 2, command_kind::MOVE, start[0], goal[0], 201),
            command(1, 2, command_kind::HALT, goal[1], goal[1], 201),
        ],
        start_ns: ms(0),
        end_ns: ms(500),
    };
    assert!(
        goal[1] + 1 < meta.robots[1].cells,
        "the goal is not the last cell"
    );
    let inferred = Trace::from_recording(&meta, &rec);
    let given = Trace::from_recording_to(&meta, &goal, &rec);
    for t in [&inferred, &given] {
        t.check(&meta).expect("checks");
        let held: Vec<&Vec<String>> = t.stages.iter().map(|s| &s.held).collect();
        assert_eq!(held, [&vec!["r0".to_string()], &vec![]], "only r0 waits");
    }
}

#[test]
fn a_roadmap_replay_page_carries_the_roadmaps_and_moves_along_the_edges() {
    let dir = TestDir::new("roadmap-replay");
    let input = "scenarios/three-roadmaps.json";
    let page = dir.join("r.html");
    let r = ok(&["replay", input, "-o", page.to_str().expect("path")]);
    assert!(r.stdout.contains("on roadmaps"), "{}", r.stdout);
    let html = std::fs::read_to_string(&page).expect("page");
    let start = html.find("id=\"paracord-data\">").expect("data block") + "id=\"paracord-data\">".len();
    let end = start + html[start..].find("</script>").expect("end of data");
    let data: Value = serde_json::from_str(&html[start..end]).expect("data JSON");
    let spec = harness::json::read(input);
    let maps = data["roadmaps"].as_array().expect("roadmaps");
    assert_eq!(maps.len(), 3, "three inline roadmaps, each drawn once");
    let mut route_points = Vec::new();
    for (i, m) in maps.iter().enumerate() {
        assert_eq!(m["robots"], json!([i]));
        let (_, rm) = roadmap_spec(&spec, i).expect("a roadmap");
        let edges = m["edges"].as_array().expect("edges");
        assert_eq!(edges.len(), rm["edges"].as_array().expect("edges").len());
        let pts: Vec<Vec<(f64, f64)>> = edges
            .iter()
            .map(|e| {
                e.as_array()
                    .expect("edge")
                    .iter()
                    .map(|p| (p[0].as_f64().expect("x"), p[1].as_f64().expect("y")))
                    .collect()
            })
            .collect();
        route_points.push(pts);
    }
    // The trace follows the chosen strategy: at every stage boundary the
    // robots are at its poses, and in between on their roadmaps' edges.
    let sol = solve(input, &[]);
    let s = harness::json::selected(&sol);
    let poses = s["poses"].as_array().expect("poses");
    let dt = sol["dt"].as_f64().expect("dt");
    let trace = &data["trace"];
    assert_eq!(trace["stages"].as_array().expect("stages").len(), poses.len() - 1);
    for (i, r) in trace["robots"].as_array().expect("robots").iter().enumerate() {
        for p in r["poses"].as_array().expect("poses") {
            let (t, x, y) = (
                p["t"].as_f64().expect("t"),
                p["x"].as_f64().expect("x"),
                p["y"].as_f64().expect("y"),
            );
            let k = (t / dt).round();
            if (t - k * dt).abs() < 1e-9 {
                let want = pose_of(&poses[k as usize][i]);
                assert!(
                    (x - want[0]).abs() < 1e-9 && (y - want[1]).abs() < 1e-9,
                    "robot {i} at stage boundary {k}"
                );
            }
            let off = route_points[i]
                .iter()
                .flat_map(|e| e.windows(2).map(|w| segment_distance((x, y), w[0], w[1])))
                .fold(f64::INFINITY, f64::min);
            assert!(off < 1e-6, "robot {i} at t = {t} is {off} m off its roadmap");
        }
    }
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

/// The free-motion scenarios (2 and 3 robots, disc and polygon goals).
const FREE: [&str; 2] = ["scenarios/two-rooms.json", "scenarios/doorway-three.json"];

/// Builds `input` into a table file in `dir` and returns its path and bytes.
fn build_table(input: &str, dir: &TestDir, name: &str) -> (String, Vec<u8>) {
    let t = dir.join(name);
    let t = t.to_str().expect("utf-8 path").to_string();
    ok(&["build", input, "-o", &t]);
    let bytes = std::fs::read(&t).unwrap_or_else(|e| panic!("{t}: {e}"));
    (t, bytes)
}

fn pair(v: &Value) -> (f64, f64) {
    (v[0].as_f64().expect("x"), v[1].as_f64().expect("y"))
}

fn near_px(a: (f64, f64), b: (f64, f64), what: &str) {
    assert!(
        (a.0 - b.0).abs() <= 1.5 && (a.1 - b.1).abs() <= 1.5,
        "{what}: drawn at {a:?}, expected {b:?}"
    );
}

/// The centre of a `rect`.
fn rect_centre(r: Node<'_, '_>) -> (f64, f64) {
    (
        num(r, "x") + num(r, "width") / 2.0,
        num(r, "y") + num(r, "height") / 2.0,
    )
}

/// Checks the free-motion background of a workspace figure against the
/// scenario JSON (`None`: drawn from a table alone) and the table.
fn check_free_background(label: &str, doc: &Document<'_>, scenario: Option<&Value>, view: &TableView<'_>) {
    let ws = one(doc.root_element(), "workspace");
    let map = Map::of(ws);
    let free = one(ws, "free-motion");
    let meta = view.meta();
    let n = meta.robots.len();
    match scenario {
        Some(spec) => {
            assert_eq!(attr(free, "data-workspace"), "scenario", "{label}");
            // Bounds: one rect from (xmin, ymax) to (xmax, ymin) in pixels.
            let b = &spec["workspace"]["bounds"];
            let (lo, hi) = (pair(&b[0]), pair(&b[1]));
            let bounds = one(free, "bounds");
            assert_eq!(
                attr(bounds, "data-bounds"),
                format!("{},{},{},{}", lo.0, lo.1, hi.0, hi.1),
                "{label}: bounds"
            );
            let r = elements(bounds, "rect");
            assert_eq!(r.len(), 1, "{label}: the bounds are one rect");
            let (a, c) = (map.to_px(lo.0, hi.1), map.to_px(hi.0, lo.1));
            near_px(
                (num(r[0], "x"), num(r[0], "y")),
                a,
                &format!("{label}: bounds corner"),
            );
            near_px(
                (
                    num(r[0], "x") + num(r[0], "width"),
                    num(r[0], "y") + num(r[0], "height"),
                ),
                c,
                &format!("{label}: bounds corner"),
            );
            // Obstacles: one filled polygon each, at its vertices.
            let want = spec["workspace"]["obstacles"].as_array().expect("obstacles");
            let drawn = groups(free, "obstacle");
            assert_eq!(drawn.len(), want.len(), "{label}: one polygon per obstacle");
            for (k, (g, o)) in drawn.iter().zip(want).enumerate() {
                assert_eq!(attr(*g, "data-obstacle"), k.to_string());
                let vs: Vec<(f64, f64)> = o.as_array().expect("vertices").iter().map(pair).collect();
                let poly = elements(*g, "polygon");
                assert_eq!(poly.len(), 1, "{label}: obstacle {k} is one polygon");
                let pts = points(poly[0]);
                assert_eq!(pts.len(), vs.len(), "{label}: obstacle {k} vertices");
                for (p, v) in pts.iter().zip(&vs) {
                    near_px(*p, map.to_px(v.0, v.1), &format!("{label}: obstacle {k}"));
                }
            }
            // Goal regions: a ring of the disc's radius, or the polygon closed.
            let regions = groups(free, "goal-region");
            assert_eq!(regions.len(), n, "{label}: one goal region per robot");
            for (i, g) in regions.iter().enumerate() {
                assert_eq!(attr(*g, "data-robot"), i.to_string());
                let goal = &spec["robots"][i]["goal"];
                let what = format!("{label}: robot {i}'s goal region");
                match goal.get("polygon") {
                    None => {
                        assert_eq!(attr(*g, "data-shape"), "disc", "{what}");
                        let c = elements(*g, "circle");
                        assert_eq!(c.len(), 1, "{what}: one circle");
                        let centre = pair(&goal["center"]);
                        near_px(
                            (num(c[0], "cx"), num(c[0], "cy")),
                            map.to_px(centre.0, centre.1),
                            &what,
                        );
                        let r = goal["radius"].as_f64().expect("radius");
                        assert!(
                            (num(c[0], "r") - r * map.scale()).abs() <= 1.0,
                            "{what}: radius to scale"
                        );
                    }
                    Some(v) => {
                        assert_eq!(attr(*g, "data-shape"), "polygon", "{what}");
                        let vs: Vec<(f64, f64)> = v.as_array().expect("polygon").iter().map(pair).collect();
                        let pts = points(elements(*g, "polyline")[0]);
                        assert_eq!(pts.len(), vs.len() + 1, "{what}: closed");
                        for (p, v) in pts.iter().zip(&vs) {
                            near_px(*p, map.to_px(v.0, v.1), &what);
                        }
                    }
                }
            }
        }
        None => {
            assert_eq!(attr(free, "data-workspace"), "none", "{label}");
            for class in ["bounds", "obstacle", "goal-region"] {
                assert!(
                    groups(free, class).is_empty(),
                    "{label}: no {class} without the scenario"
                );
            }
        }
    }
    // The lattices: each distinct one once, its points at the table's cell poses.
    let lattices = groups(free, "lattice");
    let mut covered = vec![false; n];
    for g in &lattices {
        let on: Vec<usize> = attr(*g, "data-robots")
            .split(',')
            .map(|r| r.parse().expect("robot"))
            .collect();
        let i = on[0];
        let cells = meta.robots[i].cells;
        assert_eq!(
            attr(*g, "data-cells"),
            cells.to_string(),
            "{label}: robot {i}'s cells"
        );
        let maps = view.roadmaps().expect("free motion has cell graphs");
        let steps = maps[i].edges.len();
        assert_eq!(
            attr(*g, "data-steps"),
            steps.to_string(),
            "{label}: robot {i}'s steps"
        );
        // Every robot on it has the same cells at the same places.
        for &j in &on {
            covered[j] = true;
            assert_eq!(
                meta.robots[j].cells, cells,
                "{label}: robots {on:?} share a lattice"
            );
            for c in 0..cells {
                assert_eq!(
                    view.pose(j, c),
                    view.pose(i, c),
                    "{label}: robots {on:?} share a lattice"
                );
            }
        }
        let small = (cells as usize) <= 20_000;
        let expect = match (small, steps <= 5_000) {
            (true, true) => "steps points",
            (true, false) => "points",
            (false, _) => "none",
        };
        assert_eq!(
            attr(*g, "data-drawn"),
            expect,
            "{label}: robot {i}'s lattice drawn by the size rule"
        );
        let dots = elements(one(*g, "points"), "circle");
        assert_eq!(
            dots.len(),
            if small { cells as usize } else { 0 },
            "{label}: one dot per cell"
        );
        for (c, d) in dots.iter().enumerate() {
            let [x, y, _] = view.pose(i, c as u32);
            near_px(
                (num(*d, "cx"), num(*d, "cy")),
                map.to_px(x, y),
                &format!("{label}: robot {i} cell {c}"),
            );
        }
        let lines = elements(one(*g, "steps"), "polyline");
        if expect == "steps points" {
            assert_eq!(lines.len(), steps, "{label}: one line per step");
            let h = meta.robots[i].speed * meta.dt;
            let px: Vec<(f64, f64)> = (0..cells)
                .map(|c| {
                    let [x, y, _] = view.pose(i, c);
                    map.to_px(x, y)
                })
                .collect();
            let is_cell = |p: (f64, f64)| {
                px.iter()
                    .any(|q| (p.0 - q.0).abs() <= 1.5 && (p.1 - q.1).abs() <= 1.5)
            };
            for l in &lines {
                let pts = points(*l);
                assert_eq!(pts.len(), 2, "{label}: a step is one segment");
                assert!(
                    is_cell(pts[0]) && is_cell(pts[1]),
                    "{label}: a step joins two cells"
                );
                let len = (pts[0].0 - pts[1].0).hypot(pts[0].1 - pts[1].1);
                assert!(
                    (len - h * map.scale()).abs() <= 1.5,
                    "{label}: a step is speed * dt long"
                );
            }
        }
    }
    assert!(
        covered.iter().all(|c| *c),
        "{label}: every robot's lattice is drawn"
    );
    // The goal sets: the table's, one square per cell at its pose.
    let sets = groups(free, "goal-set");
    assert_eq!(sets.len(), n, "{label}: one goal set per robot");
    for (i, g) in sets.iter().enumerate() {
        let want: Vec<u32> = match view.goal_sets() {
            Some(s) => s[i].clone(),
            None => vec![view.goal_cell(i)],
        };
        let listed: Vec<String> = want.iter().map(|c| c.to_string()).collect();
        assert_eq!(
            attr(*g, "data-cells"),
            listed.join(","),
            "{label}: robot {i}'s goal set"
        );
        let squares = elements(*g, "rect");
        assert_eq!(squares.len(), want.len(), "{label}: one square per goal cell");
        for (r, &c) in squares.iter().zip(&want) {
            let [x, y, _] = view.pose(i, c);
            near_px(
                rect_centre(*r),
                map.to_px(x, y),
                &format!("{label}: robot {i} goal cell {c}"),
            );
        }
    }
}

#[test]
fn free_motion_workspace_draws_bounds_obstacles_lattices_goal_regions_and_the_strategy() {
    let dir = TestDir::new("free-workspace");
    for input in FREE {
        let (_, bytes) = build_table(input, &dir, "t.table");
        let view = TableView::parse(&bytes).expect("table parses");
        let spec = harness::json::read(input);
        let sol = solve(input, &[]);
        let chosen = sol["selected"].as_u64().expect("a selected strategy") as usize;
        let svg = plot(input, "workspace", &[], &dir.join("w.svg"));
        let doc = parse(&svg, input);
        assert_eq!(
            attr(one(doc.root_element(), "paracord-figure"), "data-problem"),
            "free-motion"
        );
        assert!(
            groups(doc.root_element(), "roadmap").is_empty(),
            "{input}: lattices are not drawn as roadmaps"
        );
        check_free_background(input, &doc, Some(&spec), &view);
        // Starts, routes along the lattice steps, trails and designated goals.
        check_workspace(input, &svg, &sol, chosen);
    }
}

#[test]
fn a_free_motion_table_plots_its_lattices_alone_and_with_scenario_its_workspace() {
    let dir = TestDir::new("free-table");
    let input = "scenarios/two-rooms.json";
    let (table, bytes) = build_table(input, &dir, "two-rooms.table");
    let view = TableView::parse(&bytes).expect("table parses");
    let out = dir.join("alone.svg");
    let o = out.to_str().expect("path");
    let res = ok(&["plot", &table, "--kind", "workspace", "-o", o]);
    assert!(
        res.stdout.contains("no bounds, obstacles or goal regions") && res.stdout.contains("--scenario"),
        "the table-only figure says what it lacks: {}",
        res.stdout
    );
    let svg = std::fs::read_to_string(&out).expect("svg");
    let doc = parse(&svg, "table alone");
    check_free_background("table alone", &doc, None, &view);
    assert!(svg.contains("from a table alone"), "the legend says so");
    let sol = solve(input, &[]);
    check_workspace(
        input,
        &svg,
        &sol,
        sol["selected"].as_u64().expect("selected") as usize,
    );
    // With --scenario: the scenario's figure.
    let with = plot(&table, "workspace", &["--scenario", input], &dir.join("with.svg"));
    let from_scenario = plot(input, "workspace", &[], &dir.join("scen.svg"));
    assert_eq!(
        with, from_scenario,
        "table + --scenario draws what the scenario draws"
    );
    check_free_background(
        "table + scenario",
        &parse(&with, "with"),
        Some(&harness::json::read(input)),
        &view,
    );
    // Another scenario, or a scenario beside a scenario, is refused by name.
    for (args, want) in [
        (
            vec![
                "plot",
                &table,
                "--kind",
                "workspace",
                "--scenario",
                "scenarios/doorway-three.json",
                "-o",
                o,
            ],
            "--scenario scenarios/doorway-three.json: ",
        ),
        (
            vec![
                "plot",
                &table,
                "--kind",
                "workspace",
                "--scenario",
                "scenarios/h-map.json",
                "-o",
                o,
            ],
            "--scenario scenarios/h-map.json: not a free-motion scenario",
        ),
        (
            vec!["plot", input, "--kind", "workspace", "--scenario", input, "-o", o],
            "--scenario scenarios/two-rooms.json: scenarios/two-rooms.json is a scenario itself",
        ),
    ] {
        let r = run(&args);
        assert_ne!(r.code(), Some(0), "{args:?} should fail");
        assert!(
            r.stderr.contains(want),
            "{args:?}: expected {want:?} in {}",
            r.stderr
        );
        assert!(!r.stderr.contains("panicked"), "{}", r.stderr);
    }
}

/// Checks every cell of a cost-to-go figure against `solve --json --from`
/// at its joint state (with `weights`, or the table's defaults); returns the
/// count of cells per status.
fn check_cost_to_go(
    label: &str,
    table: &str,
    svg: &str,
    view: &TableView<'_>,
    fixed: (usize, u32),
    weights: &[f64],
) -> [usize; 3] {
    let doc = parse(svg, label);
    let ws = one(doc.root_element(), "workspace");
    let map = Map::of(ws);
    let g = one(ws, "cost-to-go");
    let robot = 1 - fixed.0;
    assert_eq!(attr(g, "data-robot"), robot.to_string(), "{label}");
    assert_eq!(attr(g, "data-fixed-robot"), fixed.0.to_string(), "{label}");
    assert_eq!(attr(g, "data-fixed-cell"), fixed.1.to_string(), "{label}");
    let cells = groups(g, "cell");
    let n = view.meta().robots[robot].cells;
    assert_eq!(
        cells.len(),
        n as usize,
        "{label}: one square per cell of robot {robot}"
    );
    let w: Vec<String> = weights.iter().map(|w| w.to_string()).collect();
    let mut counts = [0; 3];
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for (c, cell) in cells.iter().enumerate() {
        assert_eq!(attr(*cell, "data-cell"), c.to_string(), "{label}: cells in order");
        let mut joint = [0u32; 2];
        joint[fixed.0] = fixed.1;
        joint[robot] = c as u32;
        let from = format!("{},{}", joint[0], joint[1]);
        let what = format!("{label}: cell {c} (joint state {from})");
        let rect = elements(*cell, "rect");
        assert_eq!(rect.len(), 1, "{what}: one square");
        let [x, y, _] = view.pose(robot, c as u32);
        near_px(rect_centre(rect[0]), map.to_px(x, y), &what);
        let out = run(&[
            "solve",
            table,
            "--json",
            "--from",
            &from,
            "--weights",
            &w.join(","),
        ]);
        match attr(*cell, "data-status").as_str() {
            "cost" => {
                counts[0] += 1;
                assert_eq!(out.code(), Some(0), "{what}: solve --from fails: {}", out.stderr);
                let sol: Value = serde_json::from_str(&out.stdout).expect("solve JSON");
                let k = sol["selected"]
                    .as_u64()
                    .unwrap_or_else(|| panic!("{what}: solve selects nothing"))
                    as usize;
                let losses = u32s(&sol["strategies"][k]["losses"]);
                let want: f64 = losses.iter().zip(weights).map(|(l, w)| *l as f64 * w).sum();
                let got = num(*cell, "data-cost");
                assert!(
                    (got - want).abs() <= 1e-9 * want.abs().max(1.0),
                    "{what}: cost {got}, solve says {want} ({losses:?})"
                );
                let listed: Vec<String> = losses.iter().map(|l| l.to_string()).collect();
                assert_eq!(attr(*cell, "data-losses"), listed.join(","), "{what}: losses");
                assert_eq!(
                    attr(*cell, "data-entry"),
                    k.to_string(),
                    "{what}: the selected entry"
                );
                lo = lo.min(got);
                hi = hi.max(got);
            }
            "collides" => {
                counts[1] += 1;
                assert_ne!(
                    out.code(),
                    Some(0),
                    "{what}: drawn as overlapping, but solve --from accepts it"
                );
                assert!(out.stderr.contains("overlap"), "{what}: {}", out.stderr);
            }
            "no-strategy" => {
                counts[2] += 1;
                assert_eq!(out.code(), Some(0), "{what}: {}", out.stderr);
                let sol: Value = serde_json::from_str(&out.stdout).expect("solve JSON");
                assert_eq!(sol["strategies"], json!([]), "{what}: drawn without a strategy");
            }
            other => panic!("{what}: unknown status {other:?}"),
        }
    }
    if counts[0] > 0 {
        assert_eq!(num(g, "data-min"), lo, "{label}: smallest cost");
        assert_eq!(num(g, "data-max"), hi, "{label}: largest cost");
    }
    let scale = one(doc.root_element(), "scale");
    assert_eq!(
        attr(scale, "data-min"),
        attr(g, "data-min"),
        "{label}: the legend's scale"
    );
    counts
}

#[test]
fn cost_to_go_cells_hold_the_weighted_cost_solve_gives_from_each_joint_state() {
    let dir = TestDir::new("cost-to-go");
    for (input, fix, weights) in [
        ("scenarios/two-rooms.json", None, None),
        ("scenarios/two-rooms.json", Some("b=30"), Some("1,3")),
        ("scenarios/h-map.json", Some("1=2"), Some("2,1")),
    ] {
        let (table, bytes) = build_table(input, &dir, "t.table");
        let view = TableView::parse(&bytes).expect("table parses");
        let mut extra = Vec::new();
        if let Some(f) = fix {
            extra.extend(["--fix", f]);
        }
        if let Some(w) = weights {
            extra.extend(["--weights", w]);
        }
        let label = format!("{input} {extra:?}");
        let svg = plot(input, "cost-to-go", &extra, &dir.join("c.svg"));
        let fixed = match fix {
            None => (0, view.cells(view.start_state())[0]),
            Some(f) => {
                let (r, c) = f.split_once('=').expect("R=C");
                let names: Vec<&str> = view.meta().robots.iter().map(|r| r.name.as_str()).collect();
                let r = names
                    .iter()
                    .position(|n| *n == r)
                    .unwrap_or_else(|| r.parse().expect("robot"));
                (r, c.parse().expect("cell"))
            }
        };
        let w: Vec<f64> = match weights {
            Some(t) => t.split(',').map(|x| x.parse().expect("weight")).collect(),
            None => view.meta().weights.clone(),
        };
        let counts = check_cost_to_go(&label, &table, &svg, &view, fixed, &w);
        assert!(counts[0] > 0, "{label}: some cell has a cost");
        if fix.is_none() {
            // From the scenario the workspace is drawn under the cells.
            assert_eq!(
                attr(
                    one(parse(&svg, &label).root_element(), "free-motion"),
                    "data-workspace"
                ),
                "scenario"
            );
        }
        // From the table the costs are the scenario's.
        let from_table = plot(&table, "cost-to-go", &extra, &dir.join("ct.svg"));
        let doc_t = parse(&from_table, "from table");
        let costs = |d: &Document<'_>| -> Vec<String> {
            groups(d.root_element(), "cell")
                .iter()
                .map(|c| {
                    format!(
                        "{}/{}",
                        attr(*c, "data-status"),
                        c.attribute("data-cost").unwrap_or("")
                    )
                })
                .collect()
        };
        assert_eq!(
            costs(&doc_t),
            costs(&parse(&svg, &label)),
            "{label}: the table's costs are the scenario's"
        );
    }
}

#[test]
fn cost_to_go_draws_overlapping_cells_apart_from_cells_with_a_cost() {
    // Robot b held in the doorway of two-rooms: robot a's cells beside it overlap.
    let dir = TestDir::new("cost-to-go-overlap");
    let input = "scenarios/two-rooms.json";
    let (table, bytes) = build_table(input, &dir, "t.table");
    let view = TableView::parse(&bytes).expect("table parses");
    // The doorway cell of b's lattice: the point (4.5, 2.5).
    let door = (0..view.meta().robots[1].cells)
        .find(|&c| {
            let [x, y, _] = view.pose(1, c);
            (x - 4.5).abs() < 1e-9 && (y - 2.5).abs() < 1e-9
        })
        .expect("a cell in the doorway");
    let fix = format!("1={door}");
    let svg = plot(&table, "cost-to-go", &["--fix", &fix], &dir.join("c.svg"));
    let counts = check_cost_to_go(
        input,
        &table,
        &svg,
        &view,
        (1, door),
        &view.meta().weights.clone(),
    );
    assert!(
        counts[1] > 0,
        "some of a's cells overlap b in the doorway: {counts:?}"
    );
    let overlap = groups(parse(&svg, input).root_element(), "cell")
        .iter()
        .filter(|c| attr(**c, "data-status") == "collides")
        .map(|c| {
            elements(*c, "rect")[0]
                .attribute("fill")
                .unwrap_or("")
                .to_string()
        })
        .collect::<Vec<_>>();
    assert!(
        overlap.iter().all(|f| f == "#C8C8C8"),
        "overlapping cells are light grey: {overlap:?}"
    );
}

#[test]
fn bad_cost_to_go_flags_are_named_in_the_error() {
    let dir = TestDir::new("cost-to-go-flags");
    let out = dir.join("c.svg");
    let o = out.to_str().expect("path");
    let two = "scenarios/two-rooms.json";
    for (args, want) in [
        (
            vec![
                "plot",
                "scenarios/doorway-three.json",
                "--kind",
                "cost-to-go",
                "-o",
                o,
            ],
            "two robots",
        ),
        (
            vec![
                "plot",
                "scenarios/fig5-three-crossing.json",
                "--kind",
                "cost-to-go",
                "-o",
                o,
            ],
            "has 3 (",
        ),
        (
            vec!["plot", two, "--kind", "cost-to-go", "--fix", "x=1", "-o", o],
            "--fix x=1: no robot \"x\"; the robots are 0 (a), 1 (b)",
        ),
        (
            vec!["plot", two, "--kind", "cost-to-go", "--fix", "0=99999", "-o", o],
            "--fix 0=99999: robot a has cells 0 to ",
        ),
        (
            vec!["plot", two, "--kind", "cost-to-go", "--fix", "b=nowhere", "-o", o],
            "--fix b=nowhere: robot b has no cell \"nowhere\"",
        ),
        (
            vec!["plot", two, "--kind", "cost-to-go", "--fix", "0", "-o", o],
            "--fix 0: give ROBOT=CELL",
        ),
        (
            vec!["plot", two, "--kind", "cost-to-go", "--strategy", "0", "-o", o],
            "--strategy 0: the cost-to-go figure",
        ),
        (
            vec!["plot", two, "--kind", "workspace", "--fix", "0=1", "-o", o],
            "--fix 0=1: only --kind cost-to-go",
        ),
        (
            vec!["plot", two, "--kind", "cost-to-go", "--weights", "1,-1", "-o", o],
            "--weights 1,-1",
        ),
    ] {
        let r = run(&args);
        assert_ne!(r.code(), Some(0), "{args:?} should fail");
        assert!(
            r.stderr.contains(want),
            "{args:?}: expected {want:?} in {}",
            r.stderr
        );
        assert!(!r.stderr.contains("panicked"), "{}", r.stderr);
        assert!(!out.exists(), "{args:?} wrote a figure");
    }
    // A node name is a cell: b at lattice point "0,0" is b's start.
    let by_name = plot(two, "cost-to-go", &["--fix", "b=0,0"], &dir.join("n.svg"));
    let doc = parse(&by_name, "by name");
    let g = one(doc.root_element(), "cost-to-go");
    let view_bytes = build_table(two, &dir, "t.table").1;
    let view = TableView::parse(&view_bytes).expect("table");
    assert_eq!(
        attr(g, "data-fixed-cell"),
        view.cells(view.start_state())[1].to_string()
    );
}

#[test]
fn a_free_motion_replay_page_carries_the_workspace_and_goal_sets() {
    let dir = TestDir::new("free-replay");
    let input = "scenarios/doorway-three.json";
    let page = dir.join("r.html");
    let r = ok(&["replay", input, "-o", page.to_str().expect("path")]);
    assert!(r.stdout.contains("in free motion"), "{}", r.stdout);
    let html = std::fs::read_to_string(&page).expect("page");
    let start = html.find("id=\"paracord-data\">").expect("data block") + "id=\"paracord-data\">".len();
    let end = start + html[start..].find("</script>").expect("end of data");
    let data: Value = serde_json::from_str(&html[start..end]).expect("data JSON");
    let spec = harness::json::read(input);
    let free = &data["free_motion"];
    // Numbers compared as numbers (the file writes 7, the page 7.0).
    let flat = |v: &Value| -> Vec<f64> {
        let mut out = Vec::new();
        let mut stack = vec![v.clone()];
        while let Some(x) = stack.pop() {
            match x {
                Value::Array(a) => stack.extend(a.into_iter().rev()),
                Value::Number(n) => out.push(n.as_f64().expect("number")),
                other => panic!("not a number: {other}"),
            }
        }
        out
    };
    assert_eq!(
        flat(&free["bounds"]),
        flat(&spec["workspace"]["bounds"]),
        "bounds"
    );
    assert_eq!(
        flat(&free["obstacles"]),
        flat(&spec["workspace"]["obstacles"]),
        "obstacles"
    );
    let (_, bytes) = build_table(input, &dir, "t.table");
    let view = TableView::parse(&bytes).expect("table");
    for (i, set) in free["goal_sets"]
        .as_array()
        .expect("goal sets")
        .iter()
        .enumerate()
    {
        let want: Vec<u32> = view
            .goal_sets()
            .map(|s| s[i].clone())
            .unwrap_or_else(|| vec![view.goal_cell(i)]);
        let got: Vec<(f64, f64)> = set.as_array().expect("set").iter().map(pair).collect();
        assert_eq!(got.len(), want.len(), "robot {i}'s goal set");
        for (p, c) in got.iter().zip(&want) {
            let [x, y, _] = view.pose(i, *c);
            assert!(
                (p.0 - x).abs() < 1e-9 && (p.1 - y).abs() < 1e-9,
                "robot {i} goal cell {c}"
            );
        }
        let region = &free["goal_regions"][i];
        match spec["robots"][i]["goal"].get("polygon") {
            Some(v) => assert_eq!(flat(&region["polygon"]), flat(v), "robot {i}'s goal polygon"),
            None => {
                let goal = &spec["robots"][i]["goal"];
                assert_eq!(
                    flat(&region["disc"]["center"]),
                    flat(&goal["center"]),
                    "robot {i}'s goal centre"
                );
                assert_eq!(
                    region["disc"]["radius"].as_f64(),
                    goal["radius"].as_f64(),
                    "robot {i}'s goal radius"
                );
            }
        }
    }
    for m in data["roadmaps"].as_array().expect("lattices") {
        assert_eq!(m["lattice"], json!(true), "lattices are marked");
    }
    // The trace is the selected strategy's, at its poses at stage boundaries.
    let sol = solve(input, &[]);
    let poses = harness::json::selected(&sol)["poses"]
        .as_array()
        .expect("poses")
        .clone();
    let trace = &data["trace"];
    assert_eq!(trace["stages"].as_array().expect("stages").len(), poses.len() - 1);
    let dt = sol["dt"].as_f64().expect("dt");
    for (i, r) in trace["robots"].as_array().expect("robots").iter().enumerate() {
        for p in r["poses"].as_array().expect("poses") {
            let t = p["t"].as_f64().expect("t");
            let k = (t / dt).round();
            if (t - k * dt).abs() < 1e-9 {
                let want = pose_of(&poses[k as usize][i]);
                assert!(
                    (p["x"].as_f64().expect("x") - want[0]).abs() < 1e-9
                        && (p["y"].as_f64().expect("y") - want[1]).abs() < 1e-9
                );
            }
        }
    }
}
