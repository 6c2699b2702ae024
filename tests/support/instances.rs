//! Test support for `tests/offline/properties.rs`: a seeded instance generator, a
//! geometry of its own (polyline poses, cell layout, signed distances) and a
//! brute-force multi-objective search over joint states.
//!
//! Nothing here calls paracord's solver. The geometry re-implements what
//! docs/design.md, "The model" specifies from the generator's own data (waypoints, bodies,
//! speeds), so it can judge paracord's geometry rather than repeat it.

#![allow(dead_code)]

use std::collections::VecDeque;

use paracord::cspace::fixed_path::{CSpace, BOTH_MOVE, I_MOVES, J_MOVES, STATE_FREE};
use paracord::model::scenario::{self, Scenario};
use parry2d_f64::math::{Isometry, Point, Vector};
use parry2d_f64::query;
use parry2d_f64::shape::{Ball, ConvexPolygon, Shape as ParryShape};
use serde_json::json;

/// Interiors overlapping by more than this count as a collision in every
/// independent check: what paracord promises (docs/design.md, "Collision
/// models": a transition called free never overlaps by more than 1e-7 m).
pub const PEN_TOL: f64 = 1e-7;

// ---------------------------------------------------------------------------
// Random numbers
// ---------------------------------------------------------------------------

use super::{planar, rng};

use planar::{point_polygon_sd, polygon_polygon_sd};

/// The fixed-path generator's random numbers.
pub type Rng = rng::SplitMix<0x5DEE_CE66_D1CE_4E5B>;

// ---------------------------------------------------------------------------
// Instances
// ---------------------------------------------------------------------------

/// A robot body in its own frame.
#[derive(Clone, Debug, PartialEq)]
pub enum Body {
    /// Disc of this radius centred on the reference point.
    Disc(f64),
    /// Convex polygon, vertices counter-clockwise.
    Polygon(Vec<[f64; 2]>),
}

impl Body {
    /// Largest distance of a body point from the reference point.
    pub fn reach(&self) -> f64 {
        match self {
            Body::Disc(r) => *r,
            Body::Polygon(v) => v.iter().map(|p| p[0].hypot(p[1])).fold(0.0, f64::max),
        }
    }
}

/// Collision model of an instance.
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

/// One robot of an instance.
#[derive(Clone, Debug)]
pub struct RobotSpec {
    /// Body.
    pub body: Body,
    /// Metres per second.
    pub speed: f64,
    /// Waypoints `[x, y, theta]`.
    pub waypoints: Vec<[f64; 3]>,
    /// Whether the file gives headings (`[x, y, theta]`) or not (`[x, y]`, theta 0).
    pub headings: bool,
}

/// An instance: what the generator knows, independently of paracord's parse.
#[derive(Clone, Debug)]
pub struct Spec {
    /// Seconds per stage.
    pub dt: f64,
    /// Collision model.
    pub model: Model,
    /// Robots.
    pub robots: Vec<RobotSpec>,
}

/// The cells of one robot laid out independently (docs/design.md, "The model").
#[derive(Clone, Debug)]
pub struct Layout {
    /// Metres of arc per stage.
    pub step: f64,
    /// Arc length of every cell, 0..=last.
    pub arcs: Vec<f64>,
}

impl Layout {
    /// Index of the goal cell.
    pub fn last(&self) -> u32 {
        (self.arcs.len() - 1) as u32
    }
}

impl Spec {
    /// The scenario JSON of this instance.
    pub fn json(&self) -> String {
        let robots: Vec<serde_json::Value> = self
            .robots
            .iter()
            .enumerate()
            .map(|(i, r)| {
                let shape = match &r.body {
                    Body::Disc(rad) => json!({ "disc": { "radius": rad } }),
                    Body::Polygon(v) => json!({ "polygon": { "vertices": v } }),
                };
                let path: Vec<Vec<f64>> = r
                    .waypoints
                    .iter()
                    .map(|w| if r.headings { w.to_vec() } else { w[..2].to_vec() })
                    .collect();
                json!({ "name": format!("r{i}"), "shape": shape, "speed": r.speed, "path": path })
            })
            .collect();
        let v = json!({
            "name": "prop",
            "dt": self.dt,
            "collision_model": self.model.name(),
            "robots": robots,
        });
        serde_json::to_string(&v).expect("json")
    }

    /// Reads a hand-written scenario JSON into a spec (without paracord).
    pub fn from_json(text: &str) -> Spec {
        let v: serde_json::Value = serde_json::from_str(text).expect("scenario json");
        let model = match v["collision_model"].as_str().unwrap_or("synchronous") {
            "delay_robust" => Model::DelayRobust,
            _ => Model::Synchronous,
        };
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
                let path = r["path"].as_array().expect("path");
                let headings = path.iter().any(|w| w.as_array().expect("waypoint").len() == 3);
                let waypoints = path
                    .iter()
                    .map(|w| {
                        let w = w.as_array().expect("waypoint");
                        let f = |k: usize| w.get(k).and_then(|x| x.as_f64()).unwrap_or(0.0);
                        [f(0), f(1), f(2)]
                    })
                    .collect();
                RobotSpec {
                    body,
                    speed: r["speed"].as_f64().expect("speed"),
                    waypoints,
                    headings,
                }
            })
            .collect();
        Spec {
            dt: v["dt"].as_f64().expect("dt"),
            model,
            robots,
        }
    }

    /// Parses and validates through paracord.
    pub fn scenario(&self) -> Result<Scenario, String> {
        scenario::parse("prop", &self.json()).map_err(|e| e.to_string())
    }

    /// Number of robots.
    pub fn n(&self) -> usize {
        self.robots.len()
    }

    /// Cumulative arc length at each waypoint of robot i.
    fn waypoint_arcs(&self, i: usize) -> Vec<f64> {
        let w = &self.robots[i].waypoints;
        let mut arcs = vec![0.0];
        for k in 1..w.len() {
            let d = (w[k][0] - w[k - 1][0]).hypot(w[k][1] - w[k - 1][1]);
            arcs.push(arcs[k - 1] + d);
        }
        arcs
    }

    /// Path length of robot i.
    pub fn length(&self, i: usize) -> f64 {
        *self.waypoint_arcs(i).last().expect("waypoints")
    }

    /// Own cell layout: cell c at `min(c * v * dt, length)`, last cell
    /// `ceil(length / (v * dt))` guarded by 1e-9 against exact multiples.
    pub fn layout(&self, i: usize) -> Layout {
        let len = self.length(i);
        let step = self.robots[i].speed * self.dt;
        let last = ((len / step - 1e-9).ceil()).max(1.0) as usize;
        let arcs = (0..=last)
            .map(|c| {
                if c == last {
                    len
                } else {
                    (c as f64 * step).min(len)
                }
            })
            .collect();
        Layout { step, arcs }
    }

    /// Own pose of robot i at arc length s: linear in arc length on each segment,
    /// heading included.
    pub fn pose(&self, i: usize, s: f64) -> [f64; 3] {
        let w = &self.robots[i].waypoints;
        let arcs = self.waypoint_arcs(i);
        let s = s.clamp(0.0, arcs[arcs.len() - 1]);
        let mut k = 0;
        while k + 2 < w.len() && arcs[k + 1] <= s {
            k += 1;
        }
        let u = ((s - arcs[k]) / (arcs[k + 1] - arcs[k])).clamp(0.0, 1.0);
        let lerp = |a: f64, b: f64| a + (b - a) * u;
        [
            lerp(w[k][0], w[k + 1][0]),
            lerp(w[k][1], w[k + 1][1]),
            lerp(w[k][2], w[k + 1][2]),
        ]
    }
}

/// Everything an independent check needs about one instance, precomputed.
pub struct Geo<'a> {
    /// The instance.
    pub spec: &'a Spec,
    /// Its scenario as paracord parsed it (for `paracord::model::geometry::signed_distance`).
    pub scen: &'a Scenario,
    /// Own layouts.
    pub layouts: Vec<Layout>,
    parry: Vec<Box<dyn ParryShape>>,
}

impl<'a> Geo<'a> {
    /// Precomputes layouts and parry shapes.
    pub fn new(spec: &'a Spec, scen: &'a Scenario) -> Geo<'a> {
        let layouts = (0..spec.n()).map(|i| spec.layout(i)).collect();
        let parry = spec
            .robots
            .iter()
            .map(|r| -> Box<dyn ParryShape> {
                match &r.body {
                    Body::Disc(rad) => Box::new(Ball::new(*rad)),
                    Body::Polygon(v) => Box::new(
                        ConvexPolygon::from_convex_polyline(
                            v.iter().map(|p| Point::new(p[0], p[1])).collect(),
                        )
                        .expect("convex polygon"),
                    ),
                }
            })
            .collect();
        Geo {
            spec,
            scen,
            layouts,
            parry,
        }
    }

    /// Goal cell of every robot.
    pub fn lasts(&self) -> Vec<u32> {
        self.layouts.iter().map(|l| l.last()).collect()
    }

    /// Own pose of robot i during a stage that starts at `cell`, at stage time t in
    /// 0..1: moving robots cover `v * dt` of arc per stage and wait at the next
    /// cell if they get there early; halting robots stay.
    pub fn stage_pose(&self, i: usize, cell: u32, moving: bool, t: f64) -> [f64; 3] {
        let l = &self.layouts[i];
        let s0 = l.arcs[cell as usize];
        let s = if moving {
            (s0 + t * l.step).min(l.arcs[cell as usize + 1])
        } else {
            s0
        };
        self.spec.pose(i, s)
    }

    /// A bound on how fast any point of robot i's body moves while it steps
    /// (metres per unit of stage time): arc speed plus turn rate times reach.
    pub fn point_speed(&self, i: usize) -> f64 {
        let w = &self.spec.robots[i].waypoints;
        let mut rate: f64 = 0.0;
        for k in 1..w.len() {
            let len = (w[k][0] - w[k - 1][0]).hypot(w[k][1] - w[k - 1][1]);
            rate = rate.max((w[k][2] - w[k - 1][2]).abs() / len);
        }
        self.layouts[i].step * (1.0 + rate * self.spec.robots[i].body.reach())
    }

    /// The smallest own signed distance of robots i and j over samples of the
    /// stage from cells (ci, cj) in which they advance as `(mi, mj)` says,
    /// and the margin that makes it conclusive: if the minimum exceeds the
    /// margin, no instant of the stage (of any timing, in the delay-robust
    /// model) has them overlapping or even touching. Shared clock: `k + 1`
    /// instants; both moving in the delay-robust model: `(k + 1)^2` pairs.
    #[allow(clippy::too_many_arguments)]
    pub fn sample_pair(
        &self,
        i: usize,
        j: usize,
        ci: u32,
        cj: u32,
        mi: bool,
        mj: bool,
        k: usize,
    ) -> (f64, f64) {
        let sd = |ti: f64, tj: f64| {
            self.own_sd(
                i,
                self.stage_pose(i, ci, mi, ti),
                j,
                self.stage_pose(j, cj, mj, tj),
            )
        };
        let half = 0.5 / k as f64;
        let vi = if mi { self.point_speed(i) } else { 0.0 };
        let vj = if mj { self.point_speed(j) } else { 0.0 };
        let mut min = f64::INFINITY;
        if mi && mj && self.spec.model == Model::DelayRobust {
            for a in 0..=k {
                for b in 0..=k {
                    min = min.min(sd(a as f64 / k as f64, b as f64 / k as f64));
                }
            }
        } else {
            for a in 0..=k {
                let t = a as f64 / k as f64;
                min = min.min(sd(t, t));
            }
        }
        (min, (vi + vj) * half)
    }

    /// Own signed distance (SAT) of robots i and j at these poses.
    pub fn own_sd(&self, i: usize, pi: [f64; 3], j: usize, pj: [f64; 3]) -> f64 {
        own_signed_distance(&self.spec.robots[i].body, pi, &self.spec.robots[j].body, pj)
    }

    /// paracord's `geometry::signed_distance`.
    pub fn paracord_sd(&self, i: usize, pi: [f64; 3], j: usize, pj: [f64; 3]) -> f64 {
        let pose = |p: [f64; 3]| paracord::model::geometry::Pose {
            x: p[0],
            y: p[1],
            theta: p[2],
        };
        paracord::model::geometry::signed_distance(
            &self.scen.robots[i].shape,
            &pose(pi),
            &self.scen.robots[j].shape,
            &pose(pj),
        )
    }

    /// parry2d-f64 queried directly on shapes built from the instance.
    pub fn parry_sd(&self, i: usize, pi: [f64; 3], j: usize, pj: [f64; 3]) -> f64 {
        let ii = Isometry::new(Vector::new(pi[0], pi[1]), pi[2]);
        let ij = Isometry::new(Vector::new(pj[0], pj[1]), pj[2]);
        let (a, b) = (self.parry[i].as_ref(), self.parry[j].as_ref());
        match query::contact(&ii, a, &ij, b, 0.0) {
            Ok(Some(c)) => c.dist.min(0.0),
            Ok(None) => query::distance(&ii, a, &ij, b).expect("parry distance"),
            Err(_) => panic!("parry does not support this shape pair"),
        }
    }

    /// All three signed distances must show no penetration deeper than [`PEN_TOL`].
    pub fn check_clear(&self, i: usize, pi: [f64; 3], j: usize, pj: [f64; 3]) -> Result<(), String> {
        let own = self.own_sd(i, pi, j, pj);
        let par = self.paracord_sd(i, pi, j, pj);
        let pry = self.parry_sd(i, pi, j, pj);
        if own < -PEN_TOL || par < -PEN_TOL || pry < -PEN_TOL {
            return Err(format!(
                "robots {i} at {pi:?} and {j} at {pj:?} overlap: own sd {own:e}, paracord sd {par:e}, parry sd {pry:e}"
            ));
        }
        Ok(())
    }

    /// Checks one stage of a joint plan: from `cells`, robots in `mask` advance.
    /// Every pair is sampled at `sync + 1` instants of the shared clock; in the
    /// delay-robust model pairs that both move are also sampled at
    /// `(grid + 1)^2` pairs of independent instants.
    pub fn check_stage(&self, cells: &[u32], mask: u32, sync: usize, grid: usize) -> Result<(), String> {
        let n = cells.len();
        let moving = |i: usize| mask >> i & 1 == 1;
        for i in 0..n {
            for j in i + 1..n {
                for k in 0..=sync {
                    let t = k as f64 / sync as f64;
                    let pi = self.stage_pose(i, cells[i], moving(i), t);
                    let pj = self.stage_pose(j, cells[j], moving(j), t);
                    self.check_clear(i, pi, j, pj)
                        .map_err(|e| format!("stage from {cells:?} mask {mask:b}, t = {t}: {e}"))?;
                }
                if self.spec.model == Model::DelayRobust && moving(i) && moving(j) && grid > 0 {
                    for a in 0..=grid {
                        let ti = a as f64 / grid as f64;
                        let pi = self.stage_pose(i, cells[i], true, ti);
                        for b in 0..=grid {
                            let tj = b as f64 / grid as f64;
                            let pj = self.stage_pose(j, cells[j], true, tj);
                            self.check_clear(i, pi, j, pj).map_err(|e| {
                                format!("stage from {cells:?} mask {mask:b}, t_{i} = {ti}, t_{j} = {tj}: {e}")
                            })?;
                        }
                    }
                }
            }
        }
        Ok(())
    }
}

// ---------------------------------------------------------------------------
// Own signed distance
// ---------------------------------------------------------------------------

fn place(v: &[[f64; 2]], p: [f64; 3]) -> Vec<[f64; 2]> {
    let (s, c) = p[2].sin_cos();
    v.iter()
        .map(|q| [p[0] + c * q[0] - s * q[1], p[1] + s * q[0] + c * q[1]])
        .collect()
}

/// Own signed distance of two placed bodies: positive apart, minus the
/// penetration depth when interiors overlap.
pub fn own_signed_distance(a: &Body, pa: [f64; 3], b: &Body, pb: [f64; 3]) -> f64 {
    match (a, b) {
        (Body::Disc(ra), Body::Disc(rb)) => (pa[0] - pb[0]).hypot(pa[1] - pb[1]) - ra - rb,
        (Body::Disc(r), Body::Polygon(v)) => point_polygon_sd([pa[0], pa[1]], &place(v, pb)) - r,
        (Body::Polygon(v), Body::Disc(r)) => point_polygon_sd([pb[0], pb[1]], &place(v, pa)) - r,
        (Body::Polygon(va), Body::Polygon(vb)) => polygon_polygon_sd(&place(va, pa), &place(vb, pb)),
    }
}

// ---------------------------------------------------------------------------
// Random instances
// ---------------------------------------------------------------------------

/// What kind of random instance to draw.
#[derive(Clone, Copy, Debug)]
pub struct GenOptions {
    /// Robots (2 to 4; [`random_crowd`] draws more).
    pub robots: usize,
    /// Collision model.
    pub model: Model,
    /// Largest goal-cell index per robot (smallest is 3).
    pub max_cells: usize,
}

/// A random convex CCW polygon: points at sorted angles on an ellipse, shifted
/// off the reference point a little.
pub fn random_polygon(rng: &mut Rng) -> Vec<[f64; 2]> {
    let k = rng.int(3, 6);
    let rho = rng.range(0.2, 0.42);
    let aspect = rng.range(0.6, 1.4);
    // Now and then the reference point lies far off the body's middle, even outside it.
    let off = if rng.chance(0.2) { 0.45 } else { 0.08 };
    let (ox, oy) = (rng.range(-off, off), rng.range(-off, off));
    let gaps: Vec<f64> = (0..k).map(|_| rng.range(0.5, 1.5)).collect();
    let total: f64 = gaps.iter().sum();
    let mut ang = rng.range(0.0, std::f64::consts::TAU);
    let mut pts = Vec::with_capacity(k);
    for g in gaps {
        pts.push([ox + rho * aspect * ang.cos(), oy + rho / aspect * ang.sin()]);
        ang += g / total * std::f64::consts::TAU;
    }
    pts
}

fn random_robot(rng: &mut Rng, dt: f64, max_cells: usize) -> Option<RobotSpec> {
    use std::f64::consts::PI;
    let body = if rng.chance(0.5) {
        Body::Polygon(random_polygon(rng))
    } else {
        Body::Disc(if rng.chance(0.1) {
            rng.range(0.03, 0.1)
        } else {
            rng.range(0.2, 0.45)
        })
    };
    // From one side of the workspace to roughly the other, through the middle.
    let phi = rng.range(0.0, 2.0 * PI);
    let r0 = rng.range(1.5, 2.2);
    let r1 = rng.range(1.5, 2.2);
    let phi1 = phi + PI + rng.range(-0.7, 0.7);
    let a = [r0 * phi.cos(), r0 * phi.sin()];
    let b = [r1 * phi1.cos(), r1 * phi1.sin()];
    let extra = rng.int(0, 2);
    let mut pts = vec![a];
    let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
    let len = dx.hypot(dy);
    let wild = rng.chance(0.15);
    for k in 0..extra {
        if wild {
            // Anywhere: sharp turns, U-turns and self-crossing paths.
            pts.push([rng.range(-2.0, 2.0), rng.range(-2.0, 2.0)]);
            continue;
        }
        let u = (k as f64 + 1.0) / (extra as f64 + 1.0) + rng.range(-0.1, 0.1);
        let off = rng.range(-0.9, 0.9);
        pts.push([a[0] + u * dx - off * dy / len, a[1] + u * dy + off * dx / len]);
    }
    pts.push(b);
    for w in pts.windows(2) {
        if (w[1][0] - w[0][0]).hypot(w[1][1] - w[0][1]) < 0.3 {
            return None;
        }
    }
    // Headings: none, one fixed heading, or turning between waypoints.
    let turns = matches!(body, Body::Polygon(_));
    let mode = if turns { rng.below(3) } else { rng.below(2) };
    let fixed = rng.range(-PI, PI);
    let waypoints: Vec<[f64; 3]> = pts
        .iter()
        .map(|p| {
            let th = match mode {
                0 => 0.0,
                1 => fixed,
                _ => rng.range(-PI, PI),
            };
            [p[0], p[1], th]
        })
        .collect();
    let length: f64 = pts
        .windows(2)
        .map(|w| (w[1][0] - w[0][0]).hypot(w[1][1] - w[0][1]))
        .sum();
    let cells = rng.int(3, max_cells) as f64;
    // Sometimes an exact number of steps, sometimes a shorter last step.
    let frac = if rng.chance(0.4) { 0.0 } else { rng.range(0.1, 0.9) };
    let speed = length / (dt * (cells - frac));
    Some(RobotSpec {
        body,
        speed,
        waypoints,
        headings: mode != 0 || rng.chance(0.3),
    })
}

/// A random valid instance (robots clear at their starts and goals), with
/// paracord's parse of it.
pub fn random_spec(rng: &mut Rng, opts: GenOptions) -> (Spec, Scenario) {
    for _ in 0..10_000 {
        let dt = rng.range(0.5, 1.5);
        let robots: Option<Vec<RobotSpec>> = (0..opts.robots)
            .map(|_| random_robot(rng, dt, opts.max_cells))
            .collect();
        let Some(robots) = robots else { continue };
        let spec = Spec {
            dt,
            model: opts.model,
            robots,
        };
        if let Ok(scen) = spec.scenario() {
            return (spec, scen);
        }
    }
    panic!("no valid random instance in 10000 tries");
}

/// A random valid instance of 5 to 8 robots (what the DP's wider kernels
/// serve) small enough for the brute force: every robot has `min_last` to
/// `max_last` steps (with 2 to 3 steps, 3 or 4 cells: at most 4^8 = 65536
/// joint states), smaller bodies than [`random_spec`]'s, starts spread around a
/// circle and goals on chords of random length, so some paths cross and
/// others do not.
pub fn random_crowd(
    rng: &mut Rng,
    robots: usize,
    model: Model,
    min_last: usize,
    max_last: usize,
) -> (Spec, Scenario) {
    use std::f64::consts::{PI, TAU};
    for _ in 0..10_000 {
        let dt = rng.range(0.5, 1.5);
        let base = rng.range(0.0, TAU);
        let mut specs = Vec::with_capacity(robots);
        for i in 0..robots {
            let body = if rng.chance(0.4) {
                let v = random_polygon(rng);
                let scale = rng.range(0.4, 0.6);
                Body::Polygon(v.iter().map(|p| [p[0] * scale, p[1] * scale]).collect())
            } else {
                Body::Disc(rng.range(0.1, 0.28))
            };
            let phi = base + TAU * i as f64 / robots as f64 + rng.range(-0.2, 0.2) * TAU / robots as f64;
            let phi1 = phi + rng.range(PI / 3.0, PI) * if rng.chance(0.5) { 1.0 } else { -1.0 };
            let (r0, r1) = (rng.range(1.8, 2.6), rng.range(1.8, 2.6));
            let a = [r0 * phi.cos(), r0 * phi.sin()];
            let b = [r1 * phi1.cos(), r1 * phi1.sin()];
            let mut pts = vec![a];
            if rng.chance(0.3) {
                let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
                let len = dx.hypot(dy);
                let off = rng.range(-0.6, 0.6);
                pts.push([a[0] + 0.5 * dx - off * dy / len, a[1] + 0.5 * dy + off * dx / len]);
            }
            pts.push(b);
            let turns = matches!(body, Body::Polygon(_)) && rng.chance(0.5);
            let th = rng.range(-PI, PI);
            let waypoints: Vec<[f64; 3]> = pts
                .iter()
                .map(|p| [p[0], p[1], if turns { rng.range(-PI, PI) } else { th }])
                .collect();
            let length: f64 = pts
                .windows(2)
                .map(|w| (w[1][0] - w[0][0]).hypot(w[1][1] - w[0][1]))
                .sum();
            let last = rng.int(min_last, max_last) as f64;
            let frac = if rng.chance(0.4) { 0.0 } else { rng.range(0.1, 0.9) };
            specs.push(RobotSpec {
                body,
                speed: length / (dt * (last - frac)),
                waypoints,
                headings: true,
            });
        }
        let spec = Spec {
            dt,
            model,
            robots: specs,
        };
        if let Ok(scen) = spec.scenario() {
            return (spec, scen);
        }
    }
    panic!("no valid random crowd of {robots} robots in 10000 tries");
}

// ---------------------------------------------------------------------------
// Brute force
// ---------------------------------------------------------------------------

/// Mixed-radix index of a joint state, robot 0 most significant (the table's order).
pub fn state_index(lasts: &[u32], cells: &[u32]) -> usize {
    let mut s = 0usize;
    for (c, l) in cells.iter().zip(lasts) {
        s = s * (*l as usize + 1) + *c as usize;
    }
    s
}

fn state_cells(lasts: &[u32], mut s: usize) -> Vec<u32> {
    let mut cells = vec![0u32; lasts.len()];
    for i in (0..lasts.len()).rev() {
        let d = lasts[i] as usize + 1;
        cells[i] = (s % d) as u32;
        s /= d;
    }
    cells
}

fn no_worse(a: &[u32], b: &[u32]) -> bool {
    a.iter().zip(b).all(|(x, y)| x <= y)
}

/// Forward multi-objective label-correcting search from `from`.
///
/// Per stage every robot not at its goal halts or advances one cell (all
/// halting included), robots at their goal halt; a robot pays one stage for
/// every stage that starts with it away from its goal. `ok(cells, mask)` says
/// whether the stage from `cells` in which exactly the robots of `mask`
/// advance is valid (mask 0: whether `cells` itself is). Keeps only
/// non-dominated labels per state; returns the unique minimal loss vectors at
/// the goal, sorted.
pub fn brute_pareto(lasts: &[u32], from: &[u32], mut ok: impl FnMut(&[u32], u32) -> bool) -> Vec<Vec<u32>> {
    let n = lasts.len();
    let states: usize = lasts.iter().map(|l| *l as usize + 1).product();
    if !ok(from, 0) {
        return Vec::new();
    }
    let mut labels: Vec<Vec<Vec<u32>>> = vec![Vec::new(); states];
    let mut queue: VecDeque<(usize, Vec<u32>)> = VecDeque::new();
    let s0 = state_index(lasts, from);
    labels[s0].push(vec![0; n]);
    queue.push_back((s0, vec![0; n]));
    let goal = state_index(lasts, lasts);
    while let Some((s, label)) = queue.pop_front() {
        if !labels[s].contains(&label) || s == goal {
            continue;
        }
        let cells = state_cells(lasts, s);
        let away: u32 = (0..n).filter(|&i| cells[i] < lasts[i]).map(|i| 1 << i).sum();
        let next_label: Vec<u32> = (0..n).map(|i| label[i] + (away >> i & 1)).collect();
        for mask in 0..(1u32 << n) {
            if mask & !away != 0 || !ok(&cells, mask) {
                continue;
            }
            let succ: Vec<u32> = (0..n).map(|i| cells[i] + (mask >> i & 1)).collect();
            let s2 = state_index(lasts, &succ);
            if labels[s2].iter().any(|l| no_worse(l, &next_label)) {
                continue;
            }
            labels[s2].retain(|l| !no_worse(&next_label, l));
            labels[s2].push(next_label.clone());
            queue.push_back((s2, next_label.clone()));
        }
    }
    let mut out = std::mem::take(&mut labels[goal]);
    out.sort();
    out
}

/// Transition validity read from paracord's pairwise tables: both endpoint
/// states free for every pair, and each pair's bit for what its two robots do.
pub fn table_ok(cs: &CSpace, cells: &[u32], mask: u32) -> bool {
    let n = cells.len();
    for i in 0..n {
        for j in i + 1..n {
            let p = cs.pair(i, j);
            let (ci, cj) = (cells[i] as usize, cells[j] as usize);
            let (mi, mj) = ((mask >> i & 1) as usize, (mask >> j & 1) as usize);
            if p.get(ci, cj) & STATE_FREE == 0 || p.get(ci + mi, cj + mj) & STATE_FREE == 0 {
                return false;
            }
            let need = match (mi, mj) {
                (0, 0) => STATE_FREE,
                (1, 0) => I_MOVES,
                (0, 1) => J_MOVES,
                _ => BOTH_MOVE,
            };
            if p.get(ci, cj) & need == 0 {
                return false;
            }
        }
    }
    true
}

/// Pairwise validity decided by dense sampling with the own signed distance:
/// a collision only when some sample penetrates deeper than [`PEN_TOL`].
/// Sampling can miss collisions, never invent them.
pub struct Sampled {
    lasts: Vec<u32>,
    /// Per pair (i < j, row by row): per (ci, cj), validity of [halt-halt, i moves, j moves, both].
    pairs: Vec<(usize, usize, Vec<[bool; 4]>)>,
}

impl Sampled {
    /// Samples every pair: `sync + 1` instants per stage, and in the
    /// delay-robust model `(grid + 1)^2` instant pairs when both move.
    pub fn new(geo: &Geo<'_>, sync: usize, grid: usize) -> Sampled {
        let lasts = geo.lasts();
        let n = lasts.len();
        let mut pairs = Vec::new();
        for i in 0..n {
            for j in i + 1..n {
                let mut v = Vec::new();
                for ci in 0..=lasts[i] {
                    for cj in 0..=lasts[j] {
                        let clear = |mi: bool, mj: bool, ti: f64, tj: f64| {
                            let pi = geo.stage_pose(i, ci, mi, ti);
                            let pj = geo.stage_pose(j, cj, mj, tj);
                            geo.own_sd(i, pi, j, pj) >= -PEN_TOL
                        };
                        let line = |mi: bool, mj: bool| {
                            (0..=sync).all(|k| {
                                let t = k as f64 / sync as f64;
                                clear(mi, mj, t, t)
                            })
                        };
                        let free = clear(false, false, 0.0, 0.0);
                        let i_can = ci < lasts[i];
                        let j_can = cj < lasts[j];
                        let both = i_can
                            && j_can
                            && match geo.spec.model {
                                Model::Synchronous => line(true, true),
                                Model::DelayRobust => (0..=grid).all(|a| {
                                    (0..=grid).all(|b| {
                                        clear(true, true, a as f64 / grid as f64, b as f64 / grid as f64)
                                    })
                                }),
                            };
                        v.push([
                            free,
                            free && i_can && line(true, false),
                            free && j_can && line(false, true),
                            free && both,
                        ]);
                    }
                }
                pairs.push((i, j, v));
            }
        }
        Sampled { lasts, pairs }
    }

    /// Whether the stage from `cells` moving `mask` is valid under sampling.
    pub fn ok(&self, cells: &[u32], mask: u32) -> bool {
        self.pairs.iter().all(|(i, j, v)| {
            let (ci, cj) = (cells[*i] as usize, cells[*j] as usize);
            let k = (mask >> i & 1) as usize | ((mask >> j & 1) as usize) << 1;
            v[ci * (self.lasts[*j] as usize + 1) + cj][k]
        })
    }
}

// ---------------------------------------------------------------------------
// Path classes (two robots)
// ---------------------------------------------------------------------------

/// The 8-connected components of the invalid cell pairs of pair (0, 1): a
/// component id per cell (`usize::MAX` for free cells), the count, and the
/// row length. Ids follow robot 0's cells: the component reached first along
/// robot 0's path has id 0.
///
/// A monotone path can never separate two 4-adjacent cells, nor two cells
/// touching along the main diagonal; it separates anti-diagonal neighbours
/// (a+1, b) and (a, b+1) only by the joint step (a, b) -> (a+1, b+1), which
/// crosses the middle of the two and so must be rejected when the obstacle
/// is convex. [`signature`] reports such a split as an error.
pub fn obstacle_components(cs: &CSpace) -> (Vec<usize>, usize, usize) {
    let p = cs.pair(0, 1);
    let rows = cs.robots[0].len();
    let cols = cs.robots[1].len();
    let mut comp = vec![usize::MAX; rows * cols];
    let mut count = 0;
    for start in 0..rows * cols {
        if comp[start] != usize::MAX || p.bits[start] & STATE_FREE != 0 {
            continue;
        }
        let mut stack = vec![start];
        comp[start] = count;
        while let Some(c) = stack.pop() {
            let (a, b) = ((c / cols) as isize, (c % cols) as isize);
            let mut near = Vec::new();
            for (da, db) in [
                (-1, -1),
                (-1, 0),
                (-1, 1),
                (0, -1),
                (0, 1),
                (1, -1),
                (1, 0),
                (1, 1),
            ] {
                let (x, y) = (a + da, b + db);
                if x >= 0 && y >= 0 && (x as usize) < rows && (y as usize) < cols {
                    near.push(x as usize * cols + y as usize);
                }
            }
            for d in near {
                if comp[d] == usize::MAX && p.bits[d] & STATE_FREE == 0 {
                    comp[d] = count;
                    stack.push(d);
                }
            }
        }
        count += 1;
    }
    (comp, count, cols)
}

/// The class signature of a monotone path of cells `(s_0, s_1)`: per obstacle
/// component, `Some(true)` when the path passes below/right of it (robot 0
/// first: the component's cells lie above the path's cells of their column),
/// `Some(false)` when above/left, `None` when the path has no column in common
/// with it. An error if the path enters a component or splits one.
pub fn signature(
    path: &[(u32, u32)],
    comps: &(Vec<usize>, usize, usize),
) -> Result<Vec<Option<bool>>, String> {
    let (comp, count, cols) = comps;
    let mut range: std::collections::BTreeMap<u32, (u32, u32)> = Default::default();
    for &(a, b) in path {
        let e = range.entry(a).or_insert((b, b));
        e.0 = e.0.min(b);
        e.1 = e.1.max(b);
    }
    let mut sig: Vec<Option<bool>> = vec![None; *count];
    for (cell, &k) in comp.iter().enumerate() {
        if k == usize::MAX {
            continue;
        }
        let (a, b) = ((cell / cols) as u32, (cell % cols) as u32);
        let Some(&(lo, hi)) = range.get(&a) else { continue };
        let side = if b > hi {
            true
        } else if b < lo {
            false
        } else {
            return Err(format!("path {path:?} enters obstacle cell ({a}, {b})"));
        };
        match sig[k] {
            None => sig[k] = Some(side),
            Some(s) if s != side => return Err(format!("path {path:?} splits obstacle component {k}")),
            _ => {}
        }
    }
    Ok(sig)
}
