//! Test support for `tests/offline/roadmap_properties.rs`: a seeded generator of small
//! roadmap scenarios, an own reading of roadmap scenario JSON, an own cell
//! layout and stage motion of each robot (docs/reference.md, "Roadmap scenarios"),
//! own signed distances, a forward multi-objective search over joint states
//! and a classic multi-agent path finding (MAPF) search on grids.
//!
//! Nothing here calls paracord's solver or geometry. The forward search reads
//! only paracord's cell graphs (cells and steps) and pairwise motion bits;
//! everything geometric is recomputed from the scenario JSON; the MAPF search
//! works on grid coordinates alone.

#![allow(dead_code)]

use std::cmp::Reverse;
use std::collections::{BTreeMap, BinaryHeap, VecDeque};

use paracord::cspace::roadmap::RoadmapSpace;
use serde_json::{json, Value};

/// Interiors overlapping by more than this count as a collision in the
/// independent geometric checks: what paracord promises (docs/design.md,
/// "Collision models": a transition called free never overlaps by more than
/// 1e-7 m).
pub const PEN_TOL: f64 = 1e-7;

// ---------------------------------------------------------------------------
// Random numbers
// ---------------------------------------------------------------------------

use super::{planar, rng};

use planar::{point_polygon_sd, polygon_polygon_sd};

/// The roadmap generator's random numbers.
pub type Rng = rng::SplitMix<0x726f_6164_6d61_7073>;

// ---------------------------------------------------------------------------
// Scenarios, as the test reads them
// ---------------------------------------------------------------------------

/// A robot body in its own frame (headings stay 0 on roadmaps).
#[derive(Clone, Debug, PartialEq)]
pub enum Body {
    /// Disc of this radius centred on the reference point.
    Disc(f64),
    /// Convex polygon, vertices counter-clockwise.
    Polygon(Vec<[f64; 2]>),
}

/// Collision model.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Model {
    /// One clock.
    Synchronous,
    /// Swept regions, any timing.
    DelayRobust,
}

impl Model {
    /// Name in scenario files.
    pub fn name(self) -> &'static str {
        match self {
            Model::Synchronous => "synchronous",
            Model::DelayRobust => "delay_robust",
        }
    }
}

/// Loss convention.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Loss {
    /// A stage costs a robot unless it begins the stage at its goal and halts.
    TimeAway,
    /// A robot's loss is the stage of its final arrival at its goal.
    Arrival,
}

impl Loss {
    /// Name in scenario files.
    pub fn name(self) -> &'static str {
        match self {
            Loss::TimeAway => "time_away",
            Loss::Arrival => "arrival",
        }
    }
}

/// A roadmap: named nodes and undirected polyline edges `(from, to, via)`.
#[derive(Clone, Debug, Default)]
pub struct MapSpec {
    /// Nodes in the order the generator made them (not the cell order).
    pub nodes: Vec<(String, [f64; 2])>,
    /// Edges in file order.
    pub edges: Vec<(String, String, Vec<[f64; 2]>)>,
}

impl MapSpec {
    fn json(&self) -> Value {
        let nodes: serde_json::Map<String, Value> =
            self.nodes.iter().map(|(n, p)| (n.clone(), json!(p))).collect();
        let edges: Vec<Value> = self
            .edges
            .iter()
            .map(|(a, b, via)| {
                if via.is_empty() {
                    json!([a, b])
                } else {
                    json!([a, b, via])
                }
            })
            .collect();
        json!({ "nodes": nodes, "edges": edges })
    }

    fn from_json(v: &Value) -> MapSpec {
        let pt = |p: &Value| -> [f64; 2] {
            let p = p.as_array().expect("point");
            [p[0].as_f64().expect("x"), p[1].as_f64().expect("y")]
        };
        let nodes = v["nodes"]
            .as_object()
            .expect("nodes")
            .iter()
            .map(|(n, p)| (n.clone(), pt(p)))
            .collect();
        let edges = v["edges"]
            .as_array()
            .expect("edges")
            .iter()
            .map(|e| {
                let e = e.as_array().expect("edge");
                let via = e
                    .get(2)
                    .map(|w| w.as_array().expect("via").iter().map(pt).collect())
                    .unwrap_or_default();
                (
                    e[0].as_str().expect("from").to_string(),
                    e[1].as_str().expect("to").to_string(),
                    via,
                )
            })
            .collect();
        MapSpec { nodes, edges }
    }

    /// Position of node `name`.
    pub fn at(&self, name: &str) -> [f64; 2] {
        self.nodes.iter().find(|(n, _)| n == name).expect("node").1
    }
}

/// Which roadmap a robot moves on.
#[derive(Clone, Debug)]
pub enum MapRef {
    /// A top-level `roadmaps` entry.
    Named(String),
    /// Its own, given inline.
    Inline(MapSpec),
}

/// One robot of a roadmap scenario.
#[derive(Clone, Debug)]
pub struct RobotSpec {
    /// Body.
    pub body: Body,
    /// Metres per second.
    pub speed: f64,
    /// Its roadmap.
    pub map: MapRef,
    /// Start node.
    pub start: String,
    /// Goal node.
    pub goal: String,
}

/// A roadmap scenario as the test knows it, independently of paracord's parse.
#[derive(Clone, Debug)]
pub struct Spec {
    /// Seconds per stage.
    pub dt: f64,
    /// Collision model.
    pub model: Model,
    /// Loss convention (`None`: not written, the default `time_away`).
    pub loss: Option<Loss>,
    /// Top-level roadmaps.
    pub maps: BTreeMap<String, MapSpec>,
    /// Robots.
    pub robots: Vec<RobotSpec>,
}

impl Spec {
    /// Number of robots.
    pub fn n(&self) -> usize {
        self.robots.len()
    }

    /// The loss convention in force.
    pub fn loss(&self) -> Loss {
        self.loss.unwrap_or(Loss::TimeAway)
    }

    /// Robot i's roadmap.
    pub fn map(&self, i: usize) -> &MapSpec {
        match &self.robots[i].map {
            MapRef::Named(n) => &self.maps[n],
            MapRef::Inline(m) => m,
        }
    }

    /// The scenario JSON.
    pub fn json(&self) -> String {
        let robots: Vec<Value> = self
            .robots
            .iter()
            .enumerate()
            .map(|(i, r)| {
                let shape = match &r.body {
                    Body::Disc(rad) => json!({ "disc": { "radius": rad } }),
                    Body::Polygon(v) => json!({ "polygon": { "vertices": v } }),
                };
                let map = match &r.map {
                    MapRef::Named(n) => json!(n),
                    MapRef::Inline(m) => m.json(),
                };
                json!({ "name": format!("r{i}"), "shape": shape, "speed": r.speed,
                        "roadmap": map, "start": r.start, "goal": r.goal })
            })
            .collect();
        let mut v = json!({
            "name": "roadmap-prop",
            "dt": self.dt,
            "collision_model": self.model.name(),
            "robots": robots,
        });
        if !self.maps.is_empty() {
            let maps: serde_json::Map<String, Value> =
                self.maps.iter().map(|(n, m)| (n.clone(), m.json())).collect();
            v["roadmaps"] = Value::Object(maps);
        }
        if let Some(l) = self.loss {
            v["loss"] = json!(l.name());
        }
        serde_json::to_string(&v).expect("json")
    }

    /// Reads a roadmap scenario JSON (without paracord).
    pub fn from_json(text: &str) -> Spec {
        let v: Value = serde_json::from_str(text).expect("scenario json");
        let model = match v["collision_model"].as_str().unwrap_or("synchronous") {
            "delay_robust" => Model::DelayRobust,
            _ => Model::Synchronous,
        };
        let loss = v["loss"].as_str().map(|l| match l {
            "arrival" => Loss::Arrival,
            _ => Loss::TimeAway,
        });
        let maps = v["roadmaps"]
            .as_object()
            .map(|o| {
                o.iter()
                    .map(|(n, m)| (n.clone(), MapSpec::from_json(m)))
                    .collect()
            })
            .unwrap_or_default();
        let robots = v["robots"]
            .as_array()
            .expect("robots")
            .iter()
            .map(|r| {
                let body = if let Some(rad) = r["shape"]["disc"]["radius"].as_f64() {
                    Body::Disc(rad)
                } else {
                    Body::Polygon(
                        r["shape"]["polygon"]["vertices"]
                            .as_array()
                            .expect("vertices")
                            .iter()
                            .map(|p| [p[0].as_f64().expect("x"), p[1].as_f64().expect("y")])
                            .collect(),
                    )
                };
                let map = match &r["roadmap"] {
                    Value::String(n) => MapRef::Named(n.clone()),
                    m => MapRef::Inline(MapSpec::from_json(m)),
                };
                RobotSpec {
                    body,
                    speed: r["speed"].as_f64().expect("speed"),
                    map,
                    start: r["start"].as_str().expect("start").to_string(),
                    goal: r["goal"].as_str().expect("goal").to_string(),
                }
            })
            .collect();
        Spec {
            dt: v["dt"].as_f64().expect("dt"),
            model,
            loss,
            maps,
            robots,
        }
    }
}

// ---------------------------------------------------------------------------
// Own cell layout and stage motion
// ---------------------------------------------------------------------------

fn arcs_of(poly: &[[f64; 2]]) -> Vec<f64> {
    let mut arcs = vec![0.0];
    for k in 1..poly.len() {
        let d = (poly[k][0] - poly[k - 1][0]).hypot(poly[k][1] - poly[k - 1][1]);
        arcs.push(arcs[k - 1] + d);
    }
    arcs
}

fn point_at(poly: &[[f64; 2]], arcs: &[f64], s: f64) -> [f64; 2] {
    let s = s.clamp(0.0, arcs[arcs.len() - 1]);
    let mut k = 0;
    while k + 2 < poly.len() && arcs[k + 1] <= s {
        k += 1;
    }
    let u = ((s - arcs[k]) / (arcs[k + 1] - arcs[k])).clamp(0.0, 1.0);
    [
        poly[k][0] + (poly[k + 1][0] - poly[k][0]) * u,
        poly[k][1] + (poly[k + 1][1] - poly[k][1]) * u,
    ]
}

/// Steps of an edge of length `len` at `per` metres per stage:
/// `ceil(len / per)`, guarded by 1e-9 against exact multiples.
pub fn steps_of(len: f64, per: f64) -> usize {
    ((len / per - 1e-9).ceil()).max(1.0) as usize
}

/// One step of an own cell graph.
#[derive(Clone, Debug, PartialEq)]
pub struct OwnStep {
    /// Cell it leaves.
    pub from: u32,
    /// Cell it reaches.
    pub to: u32,
    /// Edge index (file order).
    pub edge: usize,
    /// Arc length along the edge (from its `from` node) where it starts.
    pub from_arc: f64,
    /// Arc length where it ends.
    pub to_arc: f64,
}

/// A robot's cell graph laid out from the scenario text: cells `0..nodes`
/// are the nodes in name order, then each edge's interior cells, edge by
/// edge, at `k * speed * dt` from its `from` node.
#[derive(Clone, Debug)]
pub struct OwnGraph {
    /// Position of every cell.
    pub cells: Vec<[f64; 2]>,
    /// Every step, both directions of every edge piece.
    pub steps: Vec<OwnStep>,
    /// Each edge's polyline and arc lengths.
    pub edges: Vec<(Vec<[f64; 2]>, Vec<f64>)>,
    /// Metres per stage.
    pub per: f64,
    /// Start cell.
    pub start: u32,
    /// Goal cell.
    pub goal: u32,
}

impl OwnGraph {
    /// Lays out robot i of `spec`.
    pub fn new(spec: &Spec, i: usize) -> OwnGraph {
        let map = spec.map(i);
        let r = &spec.robots[i];
        let per = r.speed * spec.dt;
        let mut names: Vec<&String> = map.nodes.iter().map(|(n, _)| n).collect();
        names.sort();
        let index = |n: &str| names.iter().position(|m| m.as_str() == n).expect("known node") as u32;
        let mut cells: Vec<[f64; 2]> = names.iter().map(|n| map.at(n)).collect();
        let mut steps = Vec::new();
        let mut edges = Vec::new();
        for (e, (a, b, via)) in map.edges.iter().enumerate() {
            let mut poly = vec![map.at(a)];
            poly.extend(via.iter().copied());
            poly.push(map.at(b));
            let arcs = arcs_of(&poly);
            let len = arcs[arcs.len() - 1];
            let k = steps_of(len, per);
            let mut chain = vec![(index(a), 0.0)];
            for s in 1..k {
                let arc = s as f64 * per;
                chain.push((cells.len() as u32, arc));
                cells.push(point_at(&poly, &arcs, arc));
            }
            chain.push((index(b), len));
            for w in chain.windows(2) {
                let ((ca, sa), (cb, sb)) = (w[0], w[1]);
                steps.push(OwnStep {
                    from: ca,
                    to: cb,
                    edge: e,
                    from_arc: sa,
                    to_arc: sb,
                });
                steps.push(OwnStep {
                    from: cb,
                    to: ca,
                    edge: e,
                    from_arc: sb,
                    to_arc: sa,
                });
            }
            edges.push((poly, arcs));
        }
        OwnGraph {
            cells,
            steps,
            edges,
            per,
            start: index(&r.start),
            goal: index(&r.goal),
        }
    }

    /// The step from cell `a` to cell `b`, if there is one.
    pub fn step(&self, a: u32, b: u32) -> Option<&OwnStep> {
        self.steps.iter().find(|s| s.from == a && s.to == b)
    }

    /// Position during a stage at stage time t in 0..1: halting at `a` when
    /// `a == b`, else along the step at `per` metres per stage, waiting at `b`
    /// once there. `None` if `a` and `b` are not joined by a step.
    pub fn stage_at(&self, a: u32, b: u32, t: f64) -> Option<[f64; 2]> {
        if a == b {
            return Some(self.cells[a as usize]);
        }
        let s = self.step(a, b)?;
        let (poly, arcs) = &self.edges[s.edge];
        let span = (s.to_arc - s.from_arc).abs();
        let moved = (t * self.per).min(span);
        let arc = if s.to_arc >= s.from_arc {
            s.from_arc + moved
        } else {
            s.from_arc - moved
        };
        Some(point_at(poly, arcs, arc))
    }
}

// ---------------------------------------------------------------------------
// Own signed distances (translation only)
// ---------------------------------------------------------------------------

fn placed(v: &[[f64; 2]], p: [f64; 2]) -> Vec<[f64; 2]> {
    v.iter().map(|q| [q[0] + p[0], q[1] + p[1]]).collect()
}

/// How far apart two bodies at these positions are: their signed distance
/// (negative: the interiors overlap, by the penetration depth).
pub fn clearance(a: &Body, pa: [f64; 2], b: &Body, pb: [f64; 2]) -> f64 {
    match (a, b) {
        (Body::Disc(ra), Body::Disc(rb)) => (pa[0] - pb[0]).hypot(pa[1] - pb[1]) - ra - rb,
        (Body::Disc(r), Body::Polygon(v)) => point_polygon_sd(pa, &placed(v, pb)) - r,
        (Body::Polygon(v), Body::Disc(r)) => point_polygon_sd(pb, &placed(v, pa)) - r,
        (Body::Polygon(va), Body::Polygon(vb)) => polygon_polygon_sd(&placed(va, pa), &placed(vb, pb)),
    }
}

/// Largest distance of a body point from its reference point.
pub fn reach(b: &Body) -> f64 {
    match b {
        Body::Disc(r) => *r,
        Body::Polygon(v) => v.iter().map(|p| p[0].hypot(p[1])).fold(0.0, f64::max),
    }
}

// ---------------------------------------------------------------------------
// Own checks of a schedule
// ---------------------------------------------------------------------------

/// Own geometry of a whole scenario.
pub struct OwnGeo<'a> {
    /// The scenario.
    pub spec: &'a Spec,
    /// Every robot's own cell graph.
    pub graphs: Vec<OwnGraph>,
}

impl<'a> OwnGeo<'a> {
    /// Lays out every robot.
    pub fn new(spec: &'a Spec) -> OwnGeo<'a> {
        let graphs = (0..spec.n()).map(|i| OwnGraph::new(spec, i)).collect();
        OwnGeo { spec, graphs }
    }

    /// Goal cells.
    pub fn goals(&self) -> Vec<u32> {
        self.graphs.iter().map(|g| g.goal).collect()
    }

    /// Start cells.
    pub fn starts(&self) -> Vec<u32> {
        self.graphs.iter().map(|g| g.start).collect()
    }

    /// Checks one stage from joint cells `a` to `b`: every robot halts or
    /// takes a step of its own cell graph, and no two bodies' interiors
    /// overlap by more than [`PEN_TOL`] at `samples + 1` instants of the shared
    /// clock, nor (delay-robust model, both moving) at any of
    /// `(grid + 1)^2` pairs of independent instants.
    pub fn check_stage(&self, a: &[u32], b: &[u32], samples: usize, grid: usize) -> Result<(), String> {
        let n = a.len();
        for i in 0..n {
            if a[i] != b[i] && self.graphs[i].step(a[i], b[i]).is_none() {
                return Err(format!(
                    "robot {i} goes from cell {} to cell {}, not a step",
                    a[i], b[i]
                ));
            }
        }
        let pos = |i: usize, t: f64| self.graphs[i].stage_at(a[i], b[i], t).expect("checked step");
        for i in 0..n {
            for j in i + 1..n {
                let (bi, bj) = (&self.spec.robots[i].body, &self.spec.robots[j].body);
                let both = a[i] != b[i] && a[j] != b[j];
                let mut worst = (f64::INFINITY, 0.0, 0.0);
                let mut probe = |ti: f64, tj: f64| {
                    let c = clearance(bi, pos(i, ti), bj, pos(j, tj));
                    if c < worst.0 {
                        worst = (c, ti, tj);
                    }
                };
                for k in 0..=samples {
                    let t = k as f64 / samples as f64;
                    probe(t, t);
                }
                if both && self.spec.model == Model::DelayRobust {
                    for x in 0..=grid {
                        for y in 0..=grid {
                            probe(x as f64 / grid as f64, y as f64 / grid as f64);
                        }
                    }
                }
                if worst.0 < -PEN_TOL {
                    return Err(format!(
                        "robots {i} and {j} overlap by {:e} at stage times ({}, {}) going {:?} -> {:?}",
                        -worst.0, worst.1, worst.2, a, b
                    ));
                }
            }
        }
        Ok(())
    }
}

impl OwnGeo<'_> {
    /// The smallest own clearance of robots i and j over samples of one
    /// stage in which robot i goes from cell `a.0` to `a.1` and robot j from
    /// `b.0` to `b.1` (equal cells: it halts), and the margin that makes it
    /// conclusive: if the minimum exceeds the margin, the bodies are clear at
    /// every instant of the stage (of any relative timing, in the
    /// delay-robust model when both move), so the motions may share it.
    /// Shared clock: `k + 1` instants; both moving, delay-robust: `(k + 1)^2`
    /// pairs of instants. Motions whose bodies cannot come near each other
    /// are decided from their start alone. `None` if a move is not a step of
    /// the own cell graph.
    pub fn sample_motions(
        &self,
        i: usize,
        a: (u32, u32),
        j: usize,
        b: (u32, u32),
        k: usize,
    ) -> Option<(f64, f64)> {
        let (gi, gj) = (&self.graphs[i], &self.graphs[j]);
        let (bi, bj) = (&self.spec.robots[i].body, &self.spec.robots[j].body);
        gi.stage_at(a.0, a.1, 0.0)?;
        gj.stage_at(b.0, b.1, 0.0)?;
        let (mi, mj) = (a.0 != a.1, b.0 != b.1);
        // Metres per unit of stage time (the pace of a step; a short last
        // step is covered at the same pace, then the robot waits).
        let vi = if mi { gi.per } else { 0.0 };
        let vj = if mj { gj.per } else { 0.0 };
        let at = |ti: f64, tj: f64| {
            let pi = gi.stage_at(a.0, a.1, ti).expect("a step");
            let pj = gj.stage_at(b.0, b.1, tj).expect("a step");
            clearance(bi, pi, bj, pj)
        };
        let margin = (vi + vj) * 0.5 / k as f64;
        // Over the whole stage each body moves at most one step.
        let start = at(0.0, 0.0);
        let lower = start - (vi + vj);
        if lower > margin + 1e-7 {
            return Some((lower, margin));
        }
        let mut min = f64::INFINITY;
        if mi && mj && self.spec.model == Model::DelayRobust {
            for x in 0..=k {
                for y in 0..=k {
                    min = min.min(at(x as f64 / k as f64, y as f64 / k as f64));
                }
            }
        } else {
            for x in 0..=k {
                let t = x as f64 / k as f64;
                min = min.min(at(t, t));
            }
        }
        Some((min, margin))
    }
}

/// The loss vector of a schedule of joint cells (from its first state to its
/// last), recomputed under `loss`.
pub fn schedule_losses(cells: &[Vec<u32>], goals: &[u32], loss: Loss) -> Vec<u32> {
    let n = goals.len();
    (0..n)
        .map(|i| match loss {
            Loss::TimeAway => (0..cells.len().saturating_sub(1))
                .filter(|&k| !(cells[k][i] == goals[i] && cells[k + 1][i] == goals[i]))
                .count() as u32,
            Loss::Arrival => {
                let mut k = cells.len() - 1;
                while k > 0 && cells[k - 1][i] == goals[i] {
                    k -= 1;
                }
                // The schedule ends at the goal; if it did not, nothing counts as arrival.
                if cells[cells.len() - 1][i] == goals[i] {
                    k as u32
                } else {
                    u32::MAX
                }
            }
        })
        .collect()
}

// ---------------------------------------------------------------------------
// Forward multi-objective search over paracord's cell graphs and motion bits
// ---------------------------------------------------------------------------

const MAXN: usize = 4;
type Lab = [u32; MAXN];

fn no_worse(a: &Lab, b: &Lab) -> bool {
    a.iter().zip(b).all(|(x, y)| x <= y)
}

/// The joint transition graph of a roadmap space, read from its cell graphs
/// and pairwise motion bits only.
pub struct Joint<'a> {
    rs: &'a RoadmapSpace,
    n: usize,
    dims: Vec<usize>,
    strides: Vec<usize>,
    /// Goal cells.
    pub goal: Vec<u32>,
    /// Per robot, per cell: the motions available (motion index, cell it leads to), halt first.
    options: Vec<Vec<Vec<(usize, u32)>>>,
}

impl<'a> Joint<'a> {
    /// Reads the cell graphs of `rs`.
    pub fn new(rs: &'a RoadmapSpace) -> Joint<'a> {
        let n = rs.robots.len();
        assert!(n <= MAXN, "at most {MAXN} robots");
        let dims: Vec<usize> = rs.robots.iter().map(|g| g.geometry.cells() as usize).collect();
        let mut strides = vec![1usize; n];
        for i in (0..n.saturating_sub(1)).rev() {
            strides[i] = strides[i + 1] * dims[i + 1];
        }
        let options = rs
            .robots
            .iter()
            .map(|g| {
                let geo = &g.geometry;
                let cells = geo.cells() as usize;
                (0..cells)
                    .map(|c| {
                        let mut o = vec![(c, c as u32)];
                        let (lo, hi) = (geo.step_offsets[c] as usize, geo.step_offsets[c + 1] as usize);
                        for k in lo..hi {
                            o.push((cells + k, geo.steps[k].to));
                        }
                        o
                    })
                    .collect()
            })
            .collect();
        Joint {
            rs,
            n,
            dims,
            strides,
            goal: rs.robots.iter().map(|g| g.geometry.goal).collect(),
            options,
        }
    }

    /// Number of joint states.
    pub fn states(&self) -> usize {
        self.dims.iter().product()
    }

    /// Own index of joint cells.
    pub fn index(&self, cells: &[u32]) -> usize {
        cells
            .iter()
            .zip(&self.strides)
            .map(|(c, s)| *c as usize * s)
            .sum()
    }

    /// Joint cells of an own index.
    pub fn cells(&self, mut s: usize) -> Vec<u32> {
        let mut out = vec![0; self.n];
        for (c, stride) in out.iter_mut().zip(&self.strides) {
            *c = (s / stride) as u32;
            s %= stride;
        }
        out
    }

    /// Whether the robots at `cells` are pairwise clear (every pair's halt–halt bit).
    pub fn free(&self, cells: &[u32]) -> bool {
        (0..self.n)
            .all(|i| (i + 1..self.n).all(|j| self.rs.pair(i, j).ok(cells[i] as usize, cells[j] as usize)))
    }

    /// Whether the stage from joint cells `a` to `b` is a valid joint
    /// transition (each robot halts or takes a step; every pair's bit set).
    pub fn transition_ok(&self, a: &[u32], b: &[u32]) -> bool {
        let mut motions = Vec::with_capacity(self.n);
        for i in 0..self.n {
            match self.options[i][a[i] as usize].iter().find(|o| o.1 == b[i]) {
                Some(o) => motions.push(o.0),
                None => return false,
            }
        }
        (0..self.n).all(|i| (i + 1..self.n).all(|j| self.rs.pair(i, j).ok(motions[i], motions[j])))
    }

    /// Calls `f` with every joint cells one valid stage away from `cur`;
    /// robots in `frozen` (a bit mask) halt.
    pub fn successors(&self, cur: &[u32], frozen: u32, f: &mut dyn FnMut(&[u32])) {
        let mut motion = [0usize; MAXN];
        let mut next = [0u32; MAXN];
        self.rec(0, cur, frozen, &mut motion, &mut next, f);
    }

    fn rec(
        &self,
        i: usize,
        cur: &[u32],
        frozen: u32,
        motion: &mut [usize; MAXN],
        next: &mut [u32; MAXN],
        f: &mut dyn FnMut(&[u32]),
    ) {
        if i == self.n {
            f(&next[..self.n]);
            return;
        }
        let opts = &self.options[i][cur[i] as usize];
        let opts = if frozen >> i & 1 == 1 {
            &opts[..1]
        } else {
            &opts[..]
        };
        for &(m, to) in opts {
            if (0..i).all(|j| self.rs.pair(j, i).ok(motion[j], m)) {
                motion[i] = m;
                next[i] = to;
                self.rec(i + 1, cur, frozen, motion, next, f);
            }
        }
    }

    /// The fewest stages from `from` to the goal over valid transitions
    /// (breadth-first, losses ignored), `None` if unreachable.
    pub fn fewest_stages(&self, from: &[u32]) -> Option<u32> {
        if !self.free(from) {
            return None;
        }
        let goal = self.index(&self.goal);
        let mut dist = vec![u32::MAX; self.states()];
        let s0 = self.index(from);
        dist[s0] = 0;
        let mut queue = VecDeque::from([s0]);
        while let Some(s) = queue.pop_front() {
            if s == goal {
                return Some(dist[s]);
            }
            let cur = self.cells(s);
            let d = dist[s];
            self.successors(&cur, 0, &mut |next| {
                let t = self.index(next);
                if dist[t] == u32::MAX {
                    dist[t] = d + 1;
                    queue.push_back(t);
                }
            });
        }
        None
    }

    /// The Pareto set M(from) by a forward multi-objective label-setting
    /// search (Martins' algorithm): labels taken in increasing order of their
    /// loss sum, each state keeping its non-dominated labels, labels that a
    /// terminal label is no worse than dropped.
    ///
    /// `time_away`: a stage costs robot i one unless it begins at its goal and
    /// halts; terminal is the goal state. `arrival`: the state carries a
    /// "done" bit per robot; a robot at its goal may become done at no cost,
    /// and then halts for good at no cost; every robot not done pays one per
    /// stage; terminal is every robot done.
    ///
    /// Returns the terminal labels, sorted (empty if `from` is not free or
    /// the goal cannot be reached).
    pub fn pareto(&self, loss: Loss, from: &[u32]) -> Vec<Vec<u32>> {
        let n = self.n;
        if !self.free(from) {
            return Vec::new();
        }
        let all = (1u32 << n) - 1;
        let masks = match loss {
            Loss::TimeAway => 1,
            Loss::Arrival => 1usize << n,
        };
        let key = |s: usize, done: u32| s * masks + done as usize;
        let goal_state = self.index(&self.goal);
        let terminal = match loss {
            Loss::TimeAway => key(goal_state, 0),
            Loss::Arrival => key(goal_state, all),
        };
        let mut labels: Vec<Vec<Lab>> = vec![Vec::new(); self.states() * masks];
        let mut heap: BinaryHeap<Reverse<(u32, Lab, usize)>> = BinaryHeap::new();

        fn offer(
            labels: &mut [Vec<Lab>],
            heap: &mut BinaryHeap<Reverse<(u32, Lab, usize)>>,
            terminal: usize,
            k: usize,
            l: Lab,
        ) {
            if labels[terminal].iter().any(|t| no_worse(t, &l)) {
                return;
            }
            if labels[k].iter().any(|t| no_worse(t, &l)) {
                return;
            }
            labels[k].retain(|t| !no_worse(&l, t));
            labels[k].push(l);
            heap.push(Reverse((l.iter().sum(), l, k)));
        }

        offer(
            &mut labels,
            &mut heap,
            terminal,
            key(self.index(from), 0),
            [0; MAXN],
        );
        while let Some(Reverse((_, l, k))) = heap.pop() {
            if !labels[k].contains(&l) {
                continue; // dominated after it was queued
            }
            if k == terminal {
                continue;
            }
            let (s, done) = (k / masks, (k % masks) as u32);
            let cur = self.cells(s);
            match loss {
                Loss::TimeAway => {
                    self.successors(&cur, 0, &mut |next| {
                        let mut l2 = l;
                        for i in 0..n {
                            if !(cur[i] == self.goal[i] && next[i] == cur[i]) {
                                l2[i] += 1;
                            }
                        }
                        offer(&mut labels, &mut heap, terminal, key(self.index(next), 0), l2);
                    });
                }
                Loss::Arrival => {
                    for (i, (c, g)) in cur.iter().zip(&self.goal).enumerate() {
                        if done >> i & 1 == 0 && c == g {
                            offer(&mut labels, &mut heap, terminal, key(s, done | 1 << i), l);
                        }
                    }
                    let mut l2 = l;
                    for (i, x) in l2.iter_mut().enumerate().take(n) {
                        *x += (done >> i & 1 == 0) as u32;
                    }
                    self.successors(&cur, done, &mut |next| {
                        offer(&mut labels, &mut heap, terminal, key(self.index(next), done), l2);
                    });
                }
            }
        }
        let mut out: Vec<Vec<u32>> = labels[terminal].iter().map(|l| l[..n].to_vec()).collect();
        out.sort();
        out
    }
}

// ---------------------------------------------------------------------------
// Random roadmap scenarios
// ---------------------------------------------------------------------------

/// Most cells any robot's cell graph may have in a generated instance.
pub const MAX_CELLS: usize = 24;

/// What a generated instance contains, for the counts a test asserts.
#[derive(Clone, Debug, Default)]
pub struct Kinds {
    /// All robots on one named roadmap.
    pub shared: bool,
    /// Some robot on an inline roadmap.
    pub inline: bool,
    /// Some edge is a polyline.
    pub polyline: bool,
    /// Some robot is a polygon.
    pub polygon: bool,
}

fn random_map(rng: &mut Rng, nodes: usize, side: f64, names: &[String]) -> MapSpec {
    let mut pts: Vec<[f64; 2]> = Vec::new();
    let (mut side, mut misses) = (side, 0);
    while pts.len() < nodes {
        let p = [rng.range(0.0, side), rng.range(0.0, side)];
        if pts.iter().all(|q| (p[0] - q[0]).hypot(p[1] - q[1]) >= 0.95) {
            pts.push(p);
        } else {
            // Crowded: widen the square a little rather than search forever.
            misses += 1;
            if misses % 100 == 0 {
                side += 0.1;
            }
        }
    }
    let dist = |a: usize, b: usize| (pts[a][0] - pts[b][0]).hypot(pts[a][1] - pts[b][1]);
    let mut pairs: Vec<(usize, usize)> = Vec::new();
    for k in 1..nodes {
        // Joined to one of its two nearest predecessors: connected, mostly short edges.
        let mut near: Vec<usize> = (0..k).collect();
        near.sort_by(|&a, &b| dist(a, k).total_cmp(&dist(b, k)));
        let to = near[rng.below(near.len().min(2))];
        pairs.push((to, k));
    }
    for _ in 0..rng.int(0, 3) {
        let (a, b) = (rng.below(nodes), rng.below(nodes));
        if a != b && dist(a, b) < 2.6 && !pairs.iter().any(|&(x, y)| (x, y) == (a, b) || (x, y) == (b, a)) {
            pairs.push((a, b));
        }
    }
    let edges = pairs
        .into_iter()
        .map(|(a, b)| {
            let (a, b) = if rng.chance(0.5) { (a, b) } else { (b, a) };
            let (pa, pb) = (pts[a], pts[b]);
            let (dx, dy) = (pb[0] - pa[0], pb[1] - pa[1]);
            let mut via = Vec::new();
            if rng.chance(0.35) {
                let bends = rng.int(1, 2);
                for k in 1..=bends {
                    let u = k as f64 / (bends + 1) as f64;
                    let off = rng.range(0.15, 0.45) * if rng.chance(0.5) { 1.0 } else { -1.0 };
                    via.push([pa[0] + u * dx - off * dy, pa[1] + u * dy + off * dx]);
                }
            }
            (names[a].clone(), names[b].clone(), via)
        })
        .collect();
    MapSpec {
        nodes: names[..nodes].iter().cloned().zip(pts).collect(),
        edges,
    }
}

fn random_body(rng: &mut Rng) -> Body {
    if rng.chance(0.3) {
        let k = rng.int(3, 5);
        let rho = rng.range(0.18, 0.38);
        let aspect = rng.range(0.7, 1.4);
        let gaps: Vec<f64> = (0..k).map(|_| rng.range(0.6, 1.4)).collect();
        let total: f64 = gaps.iter().sum();
        let mut ang = rng.range(0.0, std::f64::consts::TAU);
        let (ox, oy) = (rng.range(-0.06, 0.06), rng.range(-0.06, 0.06));
        let mut pts = Vec::with_capacity(k);
        for g in gaps {
            pts.push([ox + rho * aspect * ang.cos(), oy + rho / aspect * ang.sin()]);
            ang += g / total * std::f64::consts::TAU;
        }
        Body::Polygon(pts)
    } else {
        Body::Disc(rng.range(0.15, 0.45))
    }
}

/// Cells of a robot on `map` at `per` metres per stage.
fn cell_count(map: &MapSpec, per: f64) -> usize {
    let mut cells = map.nodes.len();
    for (a, b, via) in &map.edges {
        let mut poly = vec![map.at(a)];
        poly.extend(via.iter().copied());
        poly.push(map.at(b));
        let arcs = arcs_of(&poly);
        cells += steps_of(arcs[arcs.len() - 1], per) - 1;
    }
    cells
}

/// A random roadmap scenario with `robots` robots: all on one named roadmap,
/// each on its own (named or inline), or mixed; straight and polyline edges;
/// discs and convex polygons; random collision model and loss convention;
/// every robot with at most [`MAX_CELLS`] cells ([`random_spec_within`]
/// takes another limit). May be invalid (robots
/// overlapping at their starts or goals): the caller parses it.
pub fn random_spec(rng: &mut Rng, robots: usize) -> (Spec, Kinds) {
    random_spec_within(rng, robots, MAX_CELLS)
}

/// [`random_spec`] with every robot at most `max_cells` cells.
pub fn random_spec_within(rng: &mut Rng, robots: usize, max_cells: usize) -> (Spec, Kinds) {
    let mut letters: Vec<String> = ["a", "b", "c", "d", "e", "f", "g", "h", "k", "m"]
        .iter()
        .map(|s| s.to_string())
        .collect();
    loop {
        rng.shuffle(&mut letters);
        let dt = rng.range(0.5, 1.2);
        let model = if rng.chance(0.5) {
            Model::Synchronous
        } else {
            Model::DelayRobust
        };
        let loss = match rng.below(3) {
            0 => None,
            1 => Some(Loss::TimeAway),
            _ => Some(Loss::Arrival),
        };
        let pers: Vec<f64> = (0..robots).map(|_| rng.range(0.6, 1.3)).collect();
        // 0: all on one shared roadmap, 1: a roadmap each, 2: robots 0 and 1 share one.
        let mode = match rng.below(20) {
            0..=8 => 0,
            9..=14 => 1,
            _ => 2,
        };
        let mut maps = BTreeMap::new();
        let mut kinds = Kinds {
            shared: mode == 0 || (mode == 2 && robots == 2),
            ..Kinds::default()
        };
        let side = rng.range(2.6, 3.6);
        let mut specs = Vec::new();
        let count = rng.int(5, 8);
        let shared = random_map(rng, count, side, &letters);
        maps.insert("M".to_string(), shared.clone());
        let mut used_shared = false;
        let mut taken: Vec<(usize, String, String)> = Vec::new();
        for (i, per) in pers.iter().enumerate() {
            let on_shared = mode == 0 || (mode == 2 && i < 2);
            let body = random_body(rng);
            kinds.polygon |= matches!(body, Body::Polygon(_));
            let (map, mref) = if on_shared {
                used_shared = true;
                (shared.clone(), MapRef::Named("M".into()))
            } else {
                let own: Vec<String> = letters.iter().map(|l| format!("{l}{i}")).collect();
                let count = rng.int(4, 7);
                let m = random_map(rng, count, side, &own);
                if rng.chance(0.5) {
                    kinds.inline = true;
                    (m.clone(), MapRef::Inline(m))
                } else {
                    let name = format!("own{i}");
                    maps.insert(name.clone(), m.clone());
                    (m, MapRef::Named(name))
                }
            };
            kinds.polyline |= map.edges.iter().any(|e| !e.2.is_empty());
            let names: Vec<&String> = map.nodes.iter().map(|(n, _)| n).collect();
            let group = if on_shared { 0 } else { i + 1 };
            // On a shared map, starts and goals are distinct nodes; often the
            // robots trade places. Goals lie far from starts (best of three
            // tries), so paths cross the middle and robots meet.
            let pick = |rng: &mut Rng, avoid: &[&String], away: Option<&String>| {
                let mut best: Option<(f64, String)> = None;
                for _ in 0..3 {
                    let c = loop {
                        let c = names[rng.below(names.len())];
                        if !avoid.contains(&c) {
                            break c;
                        }
                    };
                    let d = away.map_or(0.0, |a| {
                        let (p, q) = (map.at(a), map.at(c));
                        (p[0] - q[0]).hypot(p[1] - q[1])
                    });
                    if best.as_ref().is_none_or(|b| d > b.0) {
                        best = Some((d, c.clone()));
                    }
                }
                best.expect("three tries").1
            };
            let same: Vec<&(usize, String, String)> = taken.iter().filter(|t| t.0 == group).collect();
            let starts: Vec<&String> = same.iter().map(|t| &t.1).collect();
            let goals: Vec<&String> = same.iter().map(|t| &t.2).collect();
            let start = pick(rng, &starts, None);
            let goal = if on_shared && !same.is_empty() && rng.chance(0.75) && !goals.contains(&&same[0].1) {
                same[0].1.clone()
            } else if rng.chance(0.08) && !goals.contains(&&start) {
                start.clone()
            } else {
                pick(rng, &goals, Some(&start))
            };
            taken.push((group, start.clone(), goal.clone()));
            specs.push(RobotSpec {
                body,
                speed: per / dt,
                map: mref,
                start,
                goal,
            });
        }
        if !used_shared {
            maps.remove("M");
        }
        let spec = Spec {
            dt,
            model,
            loss,
            maps,
            robots: specs,
        };
        if (0..robots).all(|i| cell_count(spec.map(i), pers[i]) <= max_cells) {
            return (spec, kinds);
        }
    }
}

// ---------------------------------------------------------------------------
// Multi-agent path finding on grids
// ---------------------------------------------------------------------------

/// A 4-connected grid with walls; cell (x, y) is `y * w + x`.
#[derive(Clone, Debug)]
pub struct Grid {
    /// Columns.
    pub w: usize,
    /// Rows.
    pub h: usize,
    /// Whether each cell is free.
    pub free: Vec<bool>,
}

impl Grid {
    /// Free 4-neighbours of cell `c`.
    pub fn neighbours(&self, c: usize) -> Vec<usize> {
        let (x, y) = (c % self.w, c / self.w);
        let mut out = Vec::with_capacity(4);
        if x > 0 {
            out.push(c - 1);
        }
        if x + 1 < self.w {
            out.push(c + 1);
        }
        if y > 0 {
            out.push(c - self.w);
        }
        if y + 1 < self.h {
            out.push(c + self.w);
        }
        out.retain(|&d| self.free[d]);
        out
    }

    /// Free cells connected to `c`.
    pub fn component(&self, c: usize) -> Vec<usize> {
        let mut seen = vec![false; self.free.len()];
        let mut out = vec![c];
        seen[c] = true;
        let mut k = 0;
        while k < out.len() {
            for d in self.neighbours(out[k]) {
                if !seen[d] {
                    seen[d] = true;
                    out.push(d);
                }
            }
            k += 1;
        }
        out
    }

    /// Fewest moves from cell `a` to cell `b` alone on the grid (`None` if apart).
    pub fn distance(&self, a: usize, b: usize) -> Option<u32> {
        let mut dist = vec![u32::MAX; self.free.len()];
        dist[a] = 0;
        let mut queue = VecDeque::from([a]);
        while let Some(c) = queue.pop_front() {
            if c == b {
                return Some(dist[c]);
            }
            for d in self.neighbours(c) {
                if dist[d] == u32::MAX {
                    dist[d] = dist[c] + 1;
                    queue.push_back(d);
                }
            }
        }
        None
    }

    /// The node name of cell `c`: `"x,y"`.
    pub fn name(&self, c: usize) -> String {
        format!("{},{}", c % self.w, c / self.w)
    }

    /// A roadmap scenario as a movingai import writes one: one shared
    /// roadmap, nodes `"x,y"` at `[x, -y]`, straight unit edges between
    /// 4-neighbours, discs of radius 0.3, speed 1, dt 1, synchronous, arrival.
    pub fn scenario_json(&self, starts: &[usize], goals: &[usize]) -> String {
        let mut nodes = serde_json::Map::new();
        let mut edges = Vec::new();
        for c in 0..self.free.len() {
            if !self.free[c] {
                continue;
            }
            let (x, y) = (c % self.w, c / self.w);
            nodes.insert(self.name(c), json!([x as f64, -(y as f64)]));
            for d in self.neighbours(c) {
                if d > c {
                    edges.push(json!([self.name(c), self.name(d)]));
                }
            }
        }
        let robots: Vec<Value> = starts
            .iter()
            .zip(goals)
            .enumerate()
            .map(|(i, (s, g))| {
                json!({ "name": format!("a{i}"), "shape": { "disc": { "radius": 0.3 } }, "speed": 1.0,
                        "roadmap": "grid", "start": self.name(*s), "goal": self.name(*g) })
            })
            .collect();
        serde_json::to_string(&json!({
            "name": format!("grid-{}x{}", self.w, self.h),
            "dt": 1.0,
            "collision_model": "synchronous",
            "loss": "arrival",
            "roadmaps": { "grid": { "nodes": nodes, "edges": edges } },
            "robots": robots,
        }))
        .expect("json")
    }
}

/// The optimal sum of costs of a MAPF instance (vertex and swap conflicts,
/// unit moves, waits allowed; an agent's cost is the time of its final
/// arrival at its goal): Dijkstra over (positions, done mask), where an agent
/// at its goal may become done at no cost and then stays, and every agent not
/// done pays one per time step. `None` if there is no solution.
pub fn mapf_sum_of_costs(grid: &Grid, starts: &[usize], goals: &[usize]) -> Option<u32> {
    let n = starts.len();
    let cells = grid.free.len();
    let all = (1u32 << n) - 1;
    let key = |pos: &[usize], done: u32| -> usize {
        let mut k = 0;
        for p in pos {
            k = k * cells + p;
        }
        (k << n) | done as usize
    };
    let unkey = |mut k: usize| -> (Vec<usize>, u32) {
        let done = (k & all as usize) as u32;
        k >>= n;
        let mut pos = vec![0; n];
        for i in (0..n).rev() {
            pos[i] = k % cells;
            k /= cells;
        }
        (pos, done)
    };
    let mut dist = vec![u32::MAX; cells.pow(n as u32) << n];
    let k0 = key(starts, 0);
    dist[k0] = 0;
    let mut heap = BinaryHeap::from([Reverse((0u32, k0))]);
    let target = key(goals, all);
    while let Some(Reverse((d, k))) = heap.pop() {
        if d > dist[k] {
            continue;
        }
        if k == target {
            return Some(d);
        }
        let (pos, done) = unkey(k);
        let mut relax = |k2: usize, d2: u32, heap: &mut BinaryHeap<Reverse<(u32, usize)>>| {
            if d2 < dist[k2] {
                dist[k2] = d2;
                heap.push(Reverse((d2, k2)));
            }
        };
        for i in 0..n {
            if done >> i & 1 == 0 && pos[i] == goals[i] {
                relax(key(&pos, done | 1 << i), d, &mut heap);
            }
        }
        let options: Vec<Vec<usize>> = (0..n)
            .map(|i| {
                let mut o = vec![pos[i]];
                if done >> i & 1 == 0 {
                    o.extend(grid.neighbours(pos[i]));
                }
                o
            })
            .collect();
        let cost = n as u32 - done.count_ones();
        let mut next = vec![0usize; n];
        let mut idx = vec![0usize; n];
        'outer: loop {
            for i in 0..n {
                next[i] = options[i][idx[i]];
            }
            let ok = (0..n)
                .all(|i| (i + 1..n).all(|j| next[i] != next[j] && !(next[i] == pos[j] && next[j] == pos[i])));
            if ok {
                relax(key(&next, done), d + cost, &mut heap);
            }
            for i in 0..n {
                idx[i] += 1;
                if idx[i] < options[i].len() {
                    continue 'outer;
                }
                idx[i] = 0;
            }
            break;
        }
    }
    None
}

/// A random MAPF instance: a `w` x `h` grid with a few walls, `agents`
/// agents with distinct starts and distinct goals in one connected component
/// (in 40% of instances the agents trade places in a cycle).
pub fn random_mapf(rng: &mut Rng, w: usize, h: usize, agents: usize) -> (Grid, Vec<usize>, Vec<usize>) {
    loop {
        let walls = rng.int(1, (w * h) / 5);
        let mut free = vec![true; w * h];
        for _ in 0..walls {
            free[rng.below(w * h)] = false;
        }
        let grid = Grid { w, h, free };
        let cells: Vec<usize> = (0..w * h).filter(|&c| grid.free[c]).collect();
        if cells.is_empty() {
            continue;
        }
        let comp = grid.component(cells[rng.below(cells.len())]);
        if comp.len() < 2 * agents + 2 {
            continue;
        }
        let mut pool = comp.clone();
        rng.shuffle(&mut pool);
        let starts: Vec<usize> = pool[..agents].to_vec();
        // Often the agents trade places, which forces them to interact.
        let goals: Vec<usize> = if rng.chance(0.4) {
            (0..agents).map(|i| starts[(i + 1) % agents]).collect()
        } else {
            rng.shuffle(&mut pool);
            pool[..agents].to_vec()
        };
        return (grid, starts, goals);
    }
}
