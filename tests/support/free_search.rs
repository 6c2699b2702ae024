//! Test support for `tests/offline/free_motion.rs`: a seeded generator of small
//! free-motion scenarios (disc and translating convex polygon robots in a
//! workspace with convex obstacles), an own reading of the scenario JSON, an
//! own lattice per robot (docs/reference.md, "Free motion"), own exact
//! geometry, and a forward multi-objective search over the joint lattice.
//!
//! Nothing here calls paracord: the lattice, the goal sets, every clearance
//! (robot to obstacle, robot to robot in both collision models) and the
//! search are computed from the JSON by this file's own code. Bodies
//! translate, so every check is exact in configuration space: body A at
//! `pa` and body B at `pb` overlap exactly when `pb - pa` lies in the
//! configuration obstacle {a - b} (a convex polygon, possibly grown by a
//! disc's radius); over a stage `pb - pa` runs along a segment (one clock)
//! or over a parallelogram (delay-robust, both moving: any two instants).

#![allow(dead_code)]

use serde_json::{json, Value};

use super::{planar, rng};

use planar::{point_polygon_sd, point_segment_distance};

/// Seeded random numbers of this generator.
pub type Rng = rng::SplitMix<0xF4EE_0011>;

/// Interiors may overlap by this much and still count as touching (the
/// reference's tolerance at rest).
pub const TOUCH: f64 = 5e-8;

/// A lattice point within this of a goal region is in it.
pub const GOAL_TOL: f64 = 1e-9;

/// Collision model.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Model {
    Synchronous,
    DelayRobust,
}

/// Loss convention.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Loss {
    TimeAway,
    Arrival,
}

/// Lattice kind.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Lattice {
    Grid4,
    Hex,
}

/// A goal region.
#[derive(Clone, Debug)]
pub enum Goal {
    Disc([f64; 2], f64),
    Polygon(Vec<[f64; 2]>),
}

impl Goal {
    /// Whether lattice point `p` is in the region.
    pub fn contains(&self, p: [f64; 2]) -> bool {
        match self {
            Goal::Disc(c, r) => (p[0] - c[0]).hypot(p[1] - c[1]) <= r + GOAL_TOL,
            Goal::Polygon(v) => point_polygon_sd(p, v) <= GOAL_TOL,
        }
    }
}

/// A robot body in its own frame.
#[derive(Clone, Debug)]
pub enum Body {
    Disc(f64),
    Polygon(Vec<[f64; 2]>),
}

/// One robot as the JSON gives it.
#[derive(Clone, Debug)]
pub struct Robot {
    pub name: String,
    pub body: Body,
    pub speed: f64,
    pub start: [f64; 2],
    pub goal: Goal,
}

/// A free-motion scenario as the JSON gives it.
#[derive(Clone, Debug)]
pub struct Spec {
    pub dt: f64,
    pub model: Model,
    pub loss: Loss,
    pub lattice: Lattice,
    pub bounds: [[f64; 2]; 2],
    pub obstacles: Vec<Vec<[f64; 2]>>,
    pub robots: Vec<Robot>,
}

fn pt(v: &Value) -> [f64; 2] {
    [v[0].as_f64().expect("x"), v[1].as_f64().expect("y")]
}

fn pts(v: &Value) -> Vec<[f64; 2]> {
    v.as_array().expect("points").iter().map(pt).collect()
}

impl Spec {
    /// Reads free-motion scenario JSON.
    pub fn from_json(text: &str) -> Spec {
        let v: Value = serde_json::from_str(text).expect("scenario JSON");
        let model = match v["collision_model"].as_str().unwrap_or("synchronous") {
            "delay_robust" => Model::DelayRobust,
            _ => Model::Synchronous,
        };
        let loss = match v["loss"].as_str().unwrap_or("time_away") {
            "arrival" => Loss::Arrival,
            _ => Loss::TimeAway,
        };
        let lattice = match v["lattice"].as_str().unwrap_or("grid4") {
            "hex" => Lattice::Hex,
            _ => Lattice::Grid4,
        };
        let b = &v["workspace"]["bounds"];
        let obstacles = v["workspace"]["obstacles"]
            .as_array()
            .map(|o| o.iter().map(pts).collect())
            .unwrap_or_default();
        let robots = v["robots"]
            .as_array()
            .expect("robots")
            .iter()
            .map(|r| {
                let g = &r["goal"];
                let goal = if g.get("polygon").is_some() {
                    Goal::Polygon(pts(&g["polygon"]))
                } else {
                    Goal::Disc(pt(&g["center"]), g["radius"].as_f64().expect("radius"))
                };
                Robot {
                    name: r["name"].as_str().expect("name").to_string(),
                    body: match r["shape"]["disc"]["radius"].as_f64() {
                        Some(radius) => Body::Disc(radius),
                        None => Body::Polygon(pts(&r["shape"]["polygon"]["vertices"])),
                    },
                    speed: r["speed"].as_f64().expect("speed"),
                    start: pt(&r["start"]),
                    goal,
                }
            })
            .collect();
        Spec {
            dt: v["dt"].as_f64().expect("dt"),
            model,
            loss,
            lattice,
            bounds: [pt(&b[0]), pt(&b[1])],
            obstacles,
            robots,
        }
    }

    pub fn n(&self) -> usize {
        self.robots.len()
    }
}

// ---------------------------------------------------------------------------
// Own exact disc geometry
// ---------------------------------------------------------------------------

fn cross(o: [f64; 2], a: [f64; 2], b: [f64; 2]) -> f64 {
    (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])
}

/// Distance between segments p0–p1 and q0–q1 (0 when they cross).
pub fn segment_distance(p0: [f64; 2], p1: [f64; 2], q0: [f64; 2], q1: [f64; 2]) -> f64 {
    let (d1, d2) = (cross(q0, q1, p0), cross(q0, q1, p1));
    let (d3, d4) = (cross(p0, p1, q0), cross(p0, p1, q1));
    if ((d1 > 0.0 && d2 < 0.0) || (d1 < 0.0 && d2 > 0.0))
        && ((d3 > 0.0 && d4 < 0.0) || (d3 < 0.0 && d4 > 0.0))
    {
        return 0.0;
    }
    point_segment_distance(p0, q0, q1)
        .min(point_segment_distance(p1, q0, q1))
        .min(point_segment_distance(q0, p0, p1))
        .min(point_segment_distance(q1, p0, p1))
}

/// Signed distance from segment a–b to a convex CCW polygon (negative when
/// an end lies inside).
fn segment_polygon_sd(a: [f64; 2], b: [f64; 2], poly: &[[f64; 2]]) -> f64 {
    let inside = point_polygon_sd(a, poly).min(point_polygon_sd(b, poly));
    if inside <= 0.0 {
        return inside;
    }
    let n = poly.len();
    (0..n)
        .map(|k| segment_distance(a, b, poly[k], poly[(k + 1) % n]))
        .fold(f64::INFINITY, f64::min)
}

// ---------------------------------------------------------------------------
// Own lattice
// ---------------------------------------------------------------------------

/// One robot's own lattice: cells (points), steps, goal set.
#[derive(Clone, Debug)]
pub struct OwnLattice {
    /// Spacing h = speed * dt.
    pub h: f64,
    /// Every cell's point.
    pub at: Vec<[f64; 2]>,
    /// Neighbours joined by a clear step, per cell.
    pub steps: Vec<Vec<usize>>,
    /// Whether each cell is in the goal set.
    pub goal: Vec<bool>,
    /// The start cell (None: the start is not a cell).
    pub start: Option<usize>,
}

/// The convex hull of `pts`, counter-clockwise, without repeated or
/// collinear points (1 or 2 points when degenerate).
pub fn hull(mut pts: Vec<[f64; 2]>) -> Vec<[f64; 2]> {
    pts.sort_by(|a, b| a.partial_cmp(b).expect("finite"));
    pts.dedup();
    if pts.len() < 3 {
        return pts;
    }
    let mut lower: Vec<[f64; 2]> = Vec::new();
    for p in &pts {
        while lower.len() >= 2 && cross(lower[lower.len() - 2], lower[lower.len() - 1], *p) <= 0.0 {
            lower.pop();
        }
        lower.push(*p);
    }
    let mut upper: Vec<[f64; 2]> = Vec::new();
    for p in pts.iter().rev() {
        while upper.len() >= 2 && cross(upper[upper.len() - 2], upper[upper.len() - 1], *p) <= 0.0 {
            upper.pop();
        }
        upper.push(*p);
    }
    lower.pop();
    upper.pop();
    lower.extend(upper);
    lower
}

/// The configuration obstacle of body `a` against body `b`: the set of
/// `d = pb - pa` at which they overlap is the hull returned (a point, or a
/// convex polygon) grown by the radius returned.
fn cobstacle(a: &Body, b: &Body) -> (Vec<[f64; 2]>, f64) {
    match (a, b) {
        (Body::Disc(ra), Body::Disc(rb)) => (vec![[0.0, 0.0]], ra + rb),
        (Body::Polygon(va), Body::Disc(rb)) => (hull(va.clone()), *rb),
        (Body::Disc(ra), Body::Polygon(vb)) => (hull(vb.iter().map(|p| [-p[0], -p[1]]).collect()), *ra),
        (Body::Polygon(va), Body::Polygon(vb)) => (
            hull(
                va.iter()
                    .flat_map(|p| vb.iter().map(move |q| [p[0] - q[0], p[1] - q[1]]))
                    .collect(),
            ),
            0.0,
        ),
    }
}

fn edges_of(s: &[[f64; 2]]) -> Vec<([f64; 2], [f64; 2])> {
    match s.len() {
        1 => vec![(s[0], s[0])],
        2 => vec![(s[0], s[1])],
        n => (0..n).map(|k| (s[k], s[(k + 1) % n])).collect(),
    }
}

/// Whether the convex hulls `p` and `q` (1, 2 or more points) are at least
/// `r` apart (`r` = 0: their interiors do not overlap), touching within [`TOUCH`].
fn apart(p: &[[f64; 2]], q: &[[f64; 2]], r: f64) -> bool {
    if p.len() >= 3 && q.len() >= 3 {
        return planar::polygon_polygon_sd(p, q) >= r - TOUCH;
    }
    let inside = |x: &[f64; 2], poly: &[[f64; 2]]| poly.len() >= 3 && point_polygon_sd(*x, poly) < 0.0;
    if p.iter().any(|x| inside(x, q)) || q.iter().any(|x| inside(x, p)) {
        return false;
    }
    let mut d = f64::INFINITY;
    for (a0, a1) in edges_of(p) {
        for (b0, b1) in edges_of(q) {
            d = d.min(segment_distance(a0, a1, b0, b1));
        }
    }
    if r == 0.0 {
        d > 0.0
    } else {
        d >= r - TOUCH
    }
}

/// Whether a body at `p` is a cell: inside the bounds, clear of every obstacle.
fn own_cell(spec: &Spec, body: &Body, p: [f64; 2]) -> bool {
    let [lo, hi] = spec.bounds;
    let within =
        |x: f64, y: f64| x >= lo[0] - TOUCH && y >= lo[1] - TOUCH && x <= hi[0] + TOUCH && y <= hi[1] + TOUCH;
    let inside = match body {
        Body::Disc(r) => within(p[0] - r, p[1] - r) && within(p[0] + r, p[1] + r),
        Body::Polygon(v) => v.iter().all(|q| within(p[0] + q[0], p[1] + q[1])),
    };
    // An obstacle is a body at the origin: d = -p.
    inside
        && spec.obstacles.iter().all(|o| {
            let (core, r) = cobstacle(body, &Body::Polygon(o.clone()));
            apart(&[[-p[0], -p[1]]], &core, r)
        })
}

/// Whether a body swept from `a` to `b` is clear of every obstacle.
fn own_step(spec: &Spec, body: &Body, a: [f64; 2], b: [f64; 2]) -> bool {
    spec.obstacles.iter().all(|o| {
        let (core, r) = cobstacle(body, &Body::Polygon(o.clone()));
        apart(&[[-a[0], -a[1]], [-b[0], -b[1]]], &core, r)
    })
}

impl OwnLattice {
    /// Lays out robot `i`'s lattice from the spec alone.
    pub fn new(spec: &Spec, i: usize) -> OwnLattice {
        let rb = &spec.robots[i];
        let h = rb.speed * spec.dt;
        let s = rb.start;
        let place = |a: i64, b: i64| -> [f64; 2] {
            match spec.lattice {
                Lattice::Grid4 => [s[0] + h * a as f64, s[1] + h * b as f64],
                Lattice::Hex => [
                    s[0] + h * (a as f64 + b as f64 / 2.0),
                    s[1] + h * (b as f64 * 3f64.sqrt() / 2.0),
                ],
            }
        };
        // Generous: every point of the bounds is within this many steps of the start.
        let [lo, hi] = spec.bounds;
        let far =
            ((hi[0] - lo[0]).abs() + (hi[1] - lo[1]).abs() + (s[0] - lo[0]).abs() + (s[1] - lo[1]).abs()) / h;
        let k = far.ceil() as i64 * 2 + 2;
        let mut coords = Vec::new();
        let mut at = Vec::new();
        for b in -k..=k {
            for a in -k..=k {
                let p = place(a, b);
                if own_cell(spec, &rb.body, p) {
                    coords.push((a, b));
                    at.push(p);
                }
            }
        }
        let dirs: &[(i64, i64)] = match spec.lattice {
            Lattice::Grid4 => &[(1, 0), (-1, 0), (0, 1), (0, -1)],
            Lattice::Hex => &[(1, 0), (-1, 0), (0, 1), (0, -1), (1, -1), (-1, 1)],
        };
        let find = |c: (i64, i64)| coords.iter().position(|x| *x == c);
        let steps = coords
            .iter()
            .enumerate()
            .map(|(ci, &(a, b))| {
                dirs.iter()
                    .filter_map(|(da, db)| find((a + da, b + db)))
                    .filter(|&d| own_step(spec, &rb.body, at[ci], at[d]))
                    .collect()
            })
            .collect();
        let goal = at.iter().map(|p| rb.goal.contains(*p)).collect();
        OwnLattice {
            h,
            start: find((0, 0)),
            at,
            steps,
            goal,
        }
    }

    /// The cell at point `p` (within 1e-9), if any.
    pub fn cell_at(&self, p: [f64; 2]) -> Option<usize> {
        self.at
            .iter()
            .position(|q| (q[0] - p[0]).abs() <= 1e-9 && (q[1] - p[1]).abs() <= 1e-9)
    }

    /// Cells reachable from `c`.
    pub fn reachable(&self, c: usize) -> Vec<bool> {
        let mut seen = vec![false; self.at.len()];
        let mut stack = vec![c];
        seen[c] = true;
        while let Some(x) = stack.pop() {
            for &y in &self.steps[x] {
                if !seen[y] {
                    seen[y] = true;
                    stack.push(y);
                }
            }
        }
        seen
    }
}

/// A search label: joint cells, "done" bits (`arrival`), losses.
type Label = (Vec<usize>, u32, Vec<u32>);

/// Own geometry of a whole scenario.
pub struct Own {
    pub spec: Spec,
    pub lat: Vec<OwnLattice>,
}

impl Own {
    pub fn new(spec: Spec) -> Own {
        let lat = (0..spec.n()).map(|i| OwnLattice::new(&spec, i)).collect();
        Own { spec, lat }
    }

    /// Whether robots i and j, going from points `a0` to `a1` and `b0` to
    /// `b1` in one stage (equal points: halting), stay clear in the scenario's model.
    pub fn pair_ok(
        &self,
        i: usize,
        a0: [f64; 2],
        a1: [f64; 2],
        j: usize,
        b0: [f64; 2],
        b1: [f64; 2],
    ) -> bool {
        let (core, r) = cobstacle(&self.spec.robots[i].body, &self.spec.robots[j].body);
        let d = |a: [f64; 2], b: [f64; 2]| [b[0] - a[0], b[1] - a[1]];
        let (ma, mb) = (a0 != a1, b0 != b1);
        let region = if ma && mb && self.spec.model == Model::DelayRobust {
            // Any instant of one against any instant of the other.
            hull(vec![d(a0, b0), d(a0, b1), d(a1, b0), d(a1, b1)])
        } else {
            // A shared clock: the relative position runs along a segment.
            hull(vec![d(a0, b0), d(a1, b1)])
        };
        apart(&region, &core, r)
    }

    /// Whether joint cells `c` are pairwise clear.
    pub fn free(&self, c: &[usize]) -> bool {
        let n = c.len();
        (0..n).all(|i| {
            (i + 1..n).all(|j| {
                let (p, q) = (self.lat[i].at[c[i]], self.lat[j].at[c[j]]);
                self.pair_ok(i, p, p, j, q, q)
            })
        })
    }

    /// Whether the stage from joint cells `a` to `b` is valid: each robot
    /// halts or steps, all pairs clear.
    pub fn stage_ok(&self, a: &[usize], b: &[usize]) -> bool {
        let n = a.len();
        for i in 0..n {
            if a[i] != b[i] && !self.lat[i].steps[a[i]].contains(&b[i]) {
                return false;
            }
        }
        (0..n).all(|i| {
            (i + 1..n).all(|j| {
                let (li, lj) = (&self.lat[i], &self.lat[j]);
                self.pair_ok(i, li.at[a[i]], li.at[b[i]], j, lj.at[a[j]], lj.at[b[j]])
            })
        })
    }

    fn in_goal(&self, i: usize, c: usize) -> bool {
        self.lat[i].goal[c]
    }

    /// The Pareto-minimal loss vectors of every joint plan from joint cells
    /// `from` to a state where every robot is in its goal set, by a forward
    /// multi-objective label-setting search (labels taken in order of
    /// their loss sum). `arrival` keeps a per-robot "done" bit: a robot in its
    /// goal set may be declared done, pays nothing from then on and must stay
    /// in its goal set.
    pub fn pareto_from(&self, from: &[usize]) -> Vec<Vec<u32>> {
        let n = from.len();
        if !self.free(from) {
            return Vec::new();
        }
        let dims: Vec<usize> = self.lat.iter().map(|l| l.at.len()).collect();
        let key = |c: &[usize], done: u32| -> usize {
            let mut k = 0usize;
            for i in 0..n {
                k = k * dims[i] + c[i];
            }
            k * (1 << n) + done as usize
        };
        let arrival = self.spec.loss == Loss::Arrival;
        let mut labels: std::collections::HashMap<usize, Vec<Vec<u32>>> = Default::default();
        let mut goals: Vec<Vec<u32>> = Vec::new();
        // Buckets by loss sum: (cells, done, losses).
        let mut buckets: Vec<Vec<Label>> = vec![Vec::new()];
        let dominated =
            |set: &[Vec<u32>], l: &[u32]| set.iter().any(|m| m.iter().zip(l).all(|(x, y)| x <= y));
        // Initial "done" choices: any subset of the robots in their goal sets.
        let can: Vec<usize> = (0..n).filter(|&i| self.in_goal(i, from[i])).collect();
        let masks: Vec<u32> = if arrival {
            (0..1u32 << can.len())
                .map(|m| {
                    can.iter()
                        .enumerate()
                        .filter(|(k, _)| m >> k & 1 == 1)
                        .fold(0, |a, (_, i)| a | 1 << i)
                })
                .collect()
        } else {
            vec![0]
        };
        for m in masks {
            buckets[0].push((from.to_vec(), m, vec![0; n]));
        }
        let mut sum = 0;
        while sum < buckets.len() {
            let bucket = std::mem::take(&mut buckets[sum]);
            for (c, done, l) in bucket {
                let all_goal = if arrival {
                    done == (1 << n) - 1
                } else {
                    (0..n).all(|i| self.in_goal(i, c[i]))
                };
                if dominated(&goals, &l) {
                    continue;
                }
                let k = key(&c, done);
                let here = labels.entry(k).or_default();
                if dominated(here, &l) {
                    continue;
                }
                here.push(l.clone());
                if all_goal {
                    goals.retain(|g| !(l.iter().zip(g).all(|(x, y)| x <= y)));
                    goals.push(l);
                    continue;
                }
                // Every joint action.
                let mut next = vec![0usize; n];
                self.each_action(&c, done, 0, &mut next, &mut |b: &[usize]| {
                    if !self.stage_ok(&c, b) {
                        return;
                    }
                    let mut l2 = l.clone();
                    for i in 0..n {
                        let free = if arrival {
                            done >> i & 1 == 1
                        } else {
                            self.in_goal(i, c[i]) && self.in_goal(i, b[i])
                        };
                        l2[i] += (!free) as u32;
                    }
                    let s2: usize = l2.iter().map(|x| *x as usize).sum();
                    let mut push = |d: u32| {
                        if buckets.len() <= s2 {
                            buckets.resize_with(s2 + 1, Vec::new);
                        }
                        buckets[s2].push((b.to_vec(), d, l2.clone()));
                    };
                    if arrival {
                        let can: Vec<usize> = (0..n)
                            .filter(|&i| done >> i & 1 == 0 && self.in_goal(i, b[i]))
                            .collect();
                        for m in 0..1u32 << can.len() {
                            let add = can
                                .iter()
                                .enumerate()
                                .filter(|(k, _)| m >> k & 1 == 1)
                                .fold(0, |a, (_, i)| a | 1 << i);
                            push(done | add);
                        }
                    } else {
                        push(0);
                    }
                });
            }
            sum += 1;
        }
        goals.sort();
        goals
    }

    /// Calls `f` with every joint successor of `c` (robot by robot: halt or
    /// each step; a done robot only within its goal set).
    fn each_action(
        &self,
        c: &[usize],
        done: u32,
        i: usize,
        next: &mut Vec<usize>,
        f: &mut dyn FnMut(&[usize]),
    ) {
        if i == c.len() {
            if next.iter().zip(c).any(|(a, b)| a != b) {
                f(next);
            }
            return;
        }
        next[i] = c[i];
        self.each_action(c, done, i + 1, next, f);
        for &d in &self.lat[i].steps[c[i]] {
            if done >> i & 1 == 1 && !self.in_goal(i, d) {
                continue;
            }
            next[i] = d;
            self.each_action(c, done, i + 1, next, f);
        }
        next[i] = c[i];
    }

    /// The loss vector of a schedule of joint cells, recomputed from goal membership.
    pub fn schedule_losses(&self, cells: &[Vec<usize>]) -> Vec<u32> {
        let n = self.spec.n();
        (0..n)
            .map(|i| match self.spec.loss {
                Loss::TimeAway => (0..cells.len() - 1)
                    .filter(|&k| !(self.in_goal(i, cells[k][i]) && self.in_goal(i, cells[k + 1][i])))
                    .count() as u32,
                Loss::Arrival => {
                    let mut k = cells.len() - 1;
                    while k > 0 && self.in_goal(i, cells[k - 1][i]) {
                        k -= 1;
                    }
                    k as u32
                }
            })
            .collect()
    }
}

// ---------------------------------------------------------------------------
// Random scenarios
// ---------------------------------------------------------------------------

/// A random convex obstacle inside `bounds`: a rectangle, rotated or not, or a triangle.
fn random_obstacle(rng: &mut Rng, w: f64, h: f64) -> Vec<[f64; 2]> {
    let c = [rng.range(0.5, w - 0.5), rng.range(0.5, h - 0.5)];
    match rng.below(3) {
        0 => {
            let (a, b) = (rng.range(0.2, 1.2), rng.range(0.2, 1.2));
            vec![
                [c[0] - a, c[1] - b],
                [c[0] + a, c[1] - b],
                [c[0] + a, c[1] + b],
                [c[0] - a, c[1] + b],
            ]
        }
        1 => {
            let (a, b, t) = (
                rng.range(0.2, 1.0),
                rng.range(0.1, 0.6),
                rng.range(0.0, std::f64::consts::PI),
            );
            let (ct, st) = (t.cos(), t.sin());
            [[-a, -b], [a, -b], [a, b], [-a, b]]
                .iter()
                .map(|p| [c[0] + p[0] * ct - p[1] * st, c[1] + p[0] * st + p[1] * ct])
                .collect()
        }
        _ => {
            let r = rng.range(0.3, 0.9);
            let t = rng.range(0.0, std::f64::consts::TAU);
            (0..3)
                .map(|k| {
                    let a = t + k as f64 * std::f64::consts::TAU / 3.0;
                    [c[0] + r * a.cos(), c[1] + r * a.sin()]
                })
                .collect()
        }
    }
}

/// What a random scenario covers.
#[derive(Clone, Copy, Debug, Default)]
pub struct Kinds {
    pub hex: bool,
    pub delay_robust: bool,
    pub arrival: bool,
    pub multi_goal: bool,
    pub polygon_goal: bool,
    pub polygon_body: bool,
    pub obstacles: usize,
}

/// A random free-motion scenario of `robots` disc robots, each lattice at
/// most `max_cells` cells and the joint space at most `max_states`, every
/// start a cell and every goal set reachable by the own lattice; its JSON.
pub fn random_scenario(rng: &mut Rng, robots: usize, max_cells: usize, max_states: usize) -> (String, Kinds) {
    'again: loop {
        let w = rng.range(3.0, 5.5);
        let hgt = rng.range(2.5, 4.5);
        let dt = rng.range(0.5, 1.0);
        let lattice = if rng.below(2) == 0 { "grid4" } else { "hex" };
        let model = if rng.below(2) == 0 {
            "synchronous"
        } else {
            "delay_robust"
        };
        let loss = if rng.below(2) == 0 { "time_away" } else { "arrival" };
        let obstacles: Vec<Vec<[f64; 2]>> = (0..rng.below(4)).map(|_| random_obstacle(rng, w, hgt)).collect();
        let mut kinds = Kinds {
            hex: lattice == "hex",
            delay_robust: model == "delay_robust",
            arrival: loss == "arrival",
            obstacles: obstacles.len(),
            ..Kinds::default()
        };
        let mut rs = Vec::new();
        for i in 0..robots {
            let (shape, radius) = match rng.below(3) {
                0 => {
                    kinds.polygon_body = true;
                    let (a, b) = (rng.range(0.1, 0.3), rng.range(0.1, 0.3));
                    let v = if rng.below(2) == 0 {
                        vec![[-a, -b], [a, -b], [a, b], [-a, b]]
                    } else {
                        vec![[-a, -b], [a, -b * 0.5], [0.0, b]]
                    };
                    (json!({ "polygon": { "vertices": v } }), a.hypot(b))
                }
                _ => {
                    let r = rng.range(0.15, 0.35);
                    (json!({ "disc": { "radius": r } }), r)
                }
            };
            let speed = rng.range(0.8, 1.3);
            let start = [rng.range(radius, w - radius), rng.range(radius, hgt - radius)];
            let goal = match rng.below(3) {
                0 => {
                    // A goal region of several cells.
                    kinds.multi_goal = true;
                    json!({ "center": [rng.range(0.0, w), rng.range(0.0, hgt)], "radius": rng.range(0.8, 1.5) * speed * dt })
                }
                1 => {
                    kinds.polygon_goal = true;
                    let c = [rng.range(0.5, w - 0.5), rng.range(0.5, hgt - 0.5)];
                    let (a, b) = (rng.range(0.3, 1.2), rng.range(0.3, 1.2));
                    json!({ "polygon": [[c[0] - a, c[1] - b], [c[0] + a, c[1] - b], [c[0] + a, c[1] + b], [c[0] - a, c[1] + b]] })
                }
                _ => {
                    json!({ "center": [rng.range(0.0, w), rng.range(0.0, hgt)], "radius": rng.range(0.2, 0.6) * speed * dt })
                }
            };
            rs.push(json!({
                "name": format!("r{i}"), "shape": shape, "speed": speed,
                "start": start, "goal": goal,
            }));
        }
        let v = json!({
            "name": "free-prop", "dt": dt, "collision_model": model, "loss": loss, "lattice": lattice,
            "workspace": { "bounds": [[0.0, 0.0], [w, hgt]], "obstacles": obstacles },
            "robots": rs,
        });
        let text = v.to_string();
        let own = Own::new(Spec::from_json(&text));
        let mut states = 1usize;
        for l in &own.lat {
            let Some(s) = l.start else { continue 'again };
            if l.at.len() > max_cells || !l.reachable(s).iter().zip(&l.goal).any(|(r, g)| *r && *g) {
                continue 'again;
            }
            states *= l.at.len();
        }
        let starts: Vec<usize> = own.lat.iter().map(|l| l.start.unwrap_or(0)).collect();
        if states > max_states || !own.free(&starts) {
            continue;
        }
        if kinds.multi_goal && own.lat.iter().all(|l| l.goal.iter().filter(|g| **g).count() < 2) {
            kinds.multi_goal = false;
        }
        return (text, kinds);
    }
}
