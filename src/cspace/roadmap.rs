//! The coordination space of robots on roadmaps: a network of coordination
//! spaces, one per combination of edges (paper §IV), kept as pairwise tables
//! over the robots' *motions* so the solver never calls geometry.
//!
//! Robot i has `cells_i + steps_i` motions: motion `m < cells_i` holds still
//! at cell `m`, motion `cells_i + k` is step `k` of its cell graph. For every
//! pair i < j one bit per motion pair says whether the two motions can share a
//! stage: both bodies clear at its start and end, and clear throughout in the
//! scenario's collision model (docs/design.md, "The model"), checked continuously as for
//! fixed paths. A joint transition is valid when every pair's bit is set.

use super::{parallel_map, thread_count};
use crate::cspace::fixed_path::CspaceStats;
use crate::model::geometry::{self, CheckStats, Motion, Shape};
use crate::model::math::{Real, TOUCH_TOLERANCE};
use crate::model::scenario::{CollisionModel, Route, Scenario};
use crate::progress::Progress;

use crate::model::cells::CellGraph;

/// Validity of every motion pair of robots i < j.
#[derive(Clone, Debug)]
pub struct MotionPairs {
    /// First robot.
    pub i: usize,
    /// Second robot.
    pub j: usize,
    /// Motions of robot j (row length).
    pub cols: usize,
    /// One bit per (mi, mj) at `mi * cols + mj`.
    pub bits: Vec<u64>,
}

impl MotionPairs {
    /// Whether motions `mi` of robot i and `mj` of robot j can share a stage.
    #[inline]
    pub fn ok(&self, mi: usize, mj: usize) -> bool {
        let k = mi * self.cols + mj;
        self.bits[k >> 6] >> (k & 63) & 1 == 1
    }
}

/// The coordination space of a roadmap scenario.
#[derive(Clone, Debug)]
pub struct RoadmapSpace {
    /// Collision model the tables were built for.
    pub model: CollisionModel,
    /// Each robot's cell graph.
    pub robots: Vec<CellGraph>,
    /// Each robot's goal set, sorted: its goal cell on a roadmap, the cells
    /// of its goal region in free motion.
    pub goal_sets: Vec<Vec<u32>>,
    /// One table per pair i < j, in order (0,1), (0,2), .., (1,2), ..
    pub pairs: Vec<MotionPairs>,
    /// Per robot, the largest distance of a body point from its reference point.
    pub reach: Vec<Real>,
    /// What the build counted.
    pub stats: CspaceStats,
}

impl RoadmapSpace {
    /// Joint states: the product of the robots' cell counts (saturating:
    /// a fleet of many robots may have more than a `u64` counts).
    pub fn states(&self) -> u64 {
        self.robots
            .iter()
            .fold(1u64, |s, r| s.saturating_mul(r.cells() as u64))
    }

    /// The table of pair (i, j), i < j.
    pub fn pair(&self, i: usize, j: usize) -> &MotionPairs {
        let n = self.robots.len();
        &self.pairs[i * (2 * n - i - 1) / 2 + (j - i - 1)]
    }

    /// Whether `cell` is in robot `robot`'s goal set.
    pub(crate) fn in_goal(&self, robot: usize, cell: u32) -> bool {
        self.goal_sets[robot].binary_search(&cell).is_ok()
    }

    /// Whether robots at `cells` are pairwise clear.
    pub(crate) fn state_free(&self, cells: &[u32]) -> bool {
        self.pairs
            .iter()
            .all(|p| p.ok(cells[p.i] as usize, cells[p.j] as usize))
    }
}

/// One robot's motions: where each starts and ends, and what it does.
struct Motions {
    from: Vec<u32>,
    to: Vec<u32>,
    motion: Vec<Motion>,
}

fn motions_of(g: &CellGraph) -> Motions {
    let cells = g.cells() as usize;
    let mut m = Motions {
        from: (0..cells as u32).collect(),
        to: (0..cells as u32).collect(),
        motion: g.poses.iter().map(|p| Motion::stationary(*p)).collect(),
    };
    for c in 0..cells as u32 {
        for s in g.geometry.steps_from(c) {
            m.from.push(c);
            m.to.push(s.to);
        }
    }
    m.motion.extend(g.motions.iter().cloned());
    m
}

/// The motions of one robot bucketed by the centre of their bounding
/// circles, to find those that can meet a given motion of another robot.
struct Near {
    /// Bucket side: at least the largest distance at which two motions' bodies can meet.
    side: Real,
    lo: [Real; 2],
    dims: [usize; 2],
    /// Motions per bucket, row by row, in ascending motion order.
    start: Vec<u32>,
    members: Vec<u32>,
    /// Per motion: its circle's centre and radius grown by the body's reach.
    circles: Vec<([Real; 2], Real)>,
}

impl Near {
    /// Buckets `motions` of a body of reach `reach`, for queries by motions
    /// whose circle radius plus reach is at most `other`.
    fn new(motions: &[Motion], reach: Real, other: Real) -> Near {
        let circles: Vec<([Real; 2], Real)> = motions
            .iter()
            .map(|m| {
                let (c, r) = m.bounds();
                ([c.x, c.y], r + reach)
            })
            .collect();
        let own = circles.iter().map(|c| c.1).fold(0.0, Real::max);
        let side = (own + other).max(1e-9) * (1.0 + 1e-9) + TOUCH_TOLERANCE;
        let mut lo = [Real::INFINITY; 2];
        let mut hi = [Real::NEG_INFINITY; 2];
        for (c, _) in &circles {
            for k in 0..2 {
                lo[k] = lo[k].min(c[k]);
                hi[k] = hi[k].max(c[k]);
            }
        }
        if circles.is_empty() {
            lo = [0.0; 2];
            hi = [0.0; 2];
        }
        // Far-flung coordinates would need too many buckets: cap each axis.
        let dims = [0, 1].map(|k| (((hi[k] - lo[k]) / side) as usize + 1).min(4096));
        let side_k = [0, 1].map(|k| side.max((hi[k] - lo[k]) / dims[k] as Real));
        let side = side_k[0].max(side_k[1]);
        let dims = [0, 1].map(|k| (((hi[k] - lo[k]) / side) as usize + 1).min(4096));
        let bucket = |c: &[Real; 2]| -> usize {
            let x = (((c[0] - lo[0]) / side) as usize).min(dims[0] - 1);
            let y = (((c[1] - lo[1]) / side) as usize).min(dims[1] - 1);
            y * dims[0] + x
        };
        let mut count = vec![0u32; dims[0] * dims[1] + 1];
        for (c, _) in &circles {
            count[bucket(c) + 1] += 1;
        }
        for k in 1..count.len() {
            count[k] += count[k - 1];
        }
        let mut fill = count.clone();
        let mut members = vec![0u32; circles.len()];
        for (m, (c, _)) in circles.iter().enumerate() {
            let b = bucket(c);
            members[fill[b] as usize] = m as u32;
            fill[b] += 1;
        }
        Near {
            side,
            lo,
            dims,
            start: count,
            members,
            circles,
        }
    }

    /// Calls `f(b)` for every motion b whose body can meet that of motion
    /// `m` (a body of reach `reach`), in ascending order of b.
    fn each(&self, m: &Motion, reach: Real, mut f: impl FnMut(usize)) {
        let (c, r) = m.bounds();
        let (c, r) = ([c.x, c.y], r + reach);
        let cell =
            |k: usize| (((c[k] - self.lo[k]) / self.side).floor() as i64).clamp(-1, self.dims[k] as i64);
        let (x, y) = (cell(0), cell(1));
        let mut found: Vec<u32> = Vec::new();
        for by in (y - 1).max(0)..=(y + 1).min(self.dims[1] as i64 - 1) {
            for bx in (x - 1).max(0)..=(x + 1).min(self.dims[0] as i64 - 1) {
                let b = by as usize * self.dims[0] + bx as usize;
                for &other in &self.members[self.start[b] as usize..self.start[b + 1] as usize] {
                    let (oc, or) = self.circles[other as usize];
                    let d = (oc[0] - c[0]).hypot(oc[1] - c[1]);
                    if d <= r + or + TOUCH_TOLERANCE {
                        found.push(other);
                    }
                }
            }
        }
        found.sort_unstable();
        for b in found {
            f(b as usize);
        }
    }
}

/// Builds each robot's cell graph and every pair's motion table on `threads`
/// threads (0 = all cores). `scenario` must be a roadmap scenario.
pub fn build(scenario: &Scenario, threads: usize, progress: &dyn Progress) -> RoadmapSpace {
    let goal_sets: Vec<Vec<u32>> = scenario
        .robots
        .iter()
        .map(|r| match &r.route {
            Route::Roadmap(rr) => CellGraph::goal_set_of(rr),
            // A fixed path is a one-edge roadmap from node 0 to node 1.
            Route::Path(_) => vec![1],
        })
        .collect();
    let robots: Vec<CellGraph> = scenario
        .robots
        .iter()
        .map(|r| match &r.route {
            Route::Roadmap(rr) => CellGraph::layout(rr, r.speed, scenario.dt),
            Route::Path(p) => CellGraph::layout(
                &crate::model::roadmap::RobotRoadmap {
                    map: std::sync::Arc::new(crate::model::roadmap::Roadmap::from_path(
                        r.name.clone(),
                        p.clone(),
                    )),
                    start: 0,
                    goal: 1,
                    goals: vec![1],
                },
                r.speed,
                scenario.dt,
            ),
        })
        .collect();
    let threads = thread_count(threads);
    let model = scenario.collision_model;
    let shapes: Vec<&Shape> = scenario.robots.iter().map(|r| &r.shape).collect();
    let motions: Vec<Motions> = robots.iter().map(motions_of).collect();
    let n = robots.len();
    let mut ids = Vec::new();
    for i in 0..n {
        for j in i + 1..n {
            ids.push((i, j));
        }
    }
    let rows: u64 = ids.iter().map(|(i, _)| motions[*i].from.len() as u64).sum();
    progress.start("pairwise motion tables", rows);
    let mut stats = CspaceStats::default();
    let mut pairs = Vec::with_capacity(ids.len());
    for &(i, j) in &ids {
        let (mi, mj) = (&motions[i], &motions[j]);
        let (ci, cj) = (robots[i].cells() as usize, robots[j].cells() as usize);
        let (si, sj) = (shapes[i], shapes[j]);
        // Only motions whose bodies' bounding circles meet are checked: every
        // other pair is clear in every model (each body stays within its
        // motion's circle, grown by the body's reach, throughout the stage).
        let near_j = Near::new(
            &mj.motion,
            sj.reach(),
            mi.motion.iter().map(|m| m.bounds().1).fold(0.0, Real::max) + si.reach(),
        );
        // Static clearance of the cell pairs that can touch; every motion check reads it.
        let mut free = vec![true; ci * cj];
        for a in 0..ci {
            near_j.each(&mi.motion[a], si.reach(), |b| {
                if b < cj {
                    free[a * cj + b] =
                        geometry::static_clear(si, &robots[i].poses[a], sj, &robots[j].poses[b]);
                    stats.collision_checks += 1;
                    stats.geometry.distance_queries += 1;
                }
            });
        }
        let cols = mj.from.len();
        let total_rows = mi.from.len();
        // Rows of single moves first (delay_robust double moves read them).
        let single = |a: usize, b: usize, geo: &mut CheckStats| -> bool {
            let (ends_a, ends_b) = ((mi.from[a], mi.to[a]), (mj.from[b], mj.to[b]));
            free[ends_a.0 as usize * cj + ends_b.0 as usize]
                && free[ends_a.1 as usize * cj + ends_b.1 as usize]
                && (a < ci && b < cj || geometry::sync_clear(si, &mi.motion[a], sj, &mj.motion[b], geo))
        };
        // One row: the motions of j that cannot share a stage with motion a.
        let row = |a: usize, geo: &mut CheckStats| -> (Vec<u32>, u64) {
            let mut clash = Vec::new();
            let mut checks = 0u64;
            near_j.each(&mi.motion[a], si.reach(), |b| {
                let (a_moves, b_moves) = (a >= ci, b >= cj);
                checks += (a_moves || b_moves) as u64;
                let ok = if a_moves && b_moves {
                    match model {
                        CollisionModel::Synchronous => single(a, b, geo),
                        CollisionModel::DelayRobust => {
                            // Either may finish first: each single move against the
                            // other's start, the other's end, and the swept regions.
                            let ends = |x: u32, y: u32| free[x as usize * cj + y as usize];
                            ends(mi.from[a], mj.from[b])
                                && ends(mi.to[a], mj.to[b])
                                && ends(mi.to[a], mj.from[b])
                                && ends(mi.from[a], mj.to[b])
                                && geometry::swept_clear(si, &mi.motion[a], sj, &mj.motion[b], geo)
                        }
                    }
                } else {
                    single(a, b, geo)
                };
                if !ok {
                    clash.push(b as u32);
                }
            });
            (clash, checks)
        };
        let (done, geos) = parallel_map(threads, total_rows, |a, geo: &mut CheckStats| {
            let r = row(a, geo);
            progress.inc(1);
            r
        });
        for g in &geos {
            stats.geometry.add(g);
        }
        let mut bits = vec![u64::MAX; (total_rows * cols).div_ceil(64)];
        for (a, (clash, checks)) in done.into_iter().enumerate() {
            stats.collision_checks += checks;
            for b in clash {
                let k = a * cols + b as usize;
                bits[k >> 6] &= !(1 << (k & 63));
            }
        }
        pairs.push(MotionPairs { i, j, cols, bits });
    }
    progress.finish();
    RoadmapSpace {
        model,
        robots,
        goal_sets,
        pairs,
        reach: shapes.iter().map(|s| s.reach()).collect(),
        stats,
    }
}
