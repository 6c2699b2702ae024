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
    /// What the build counted.
    pub stats: CspaceStats,
}

impl RoadmapSpace {
    /// Joint states: the product of the robots' cell counts.
    pub fn states(&self) -> u64 {
        self.robots.iter().map(|r| r.cells() as u64).product()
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
        // Static clearance of every cell pair first; every motion check reads it.
        let mut free = vec![false; ci * cj];
        for a in 0..ci {
            for b in 0..cj {
                free[a * cj + b] = geometry::static_clear(si, &robots[i].poses[a], sj, &robots[j].poses[b]);
            }
        }
        stats.collision_checks += (ci * cj) as u64;
        stats.geometry.distance_queries += (ci * cj) as u64;
        let cols = mj.from.len();
        let total_rows = mi.from.len();
        // Rows of single moves first (delay_robust double moves read them).
        let single = |a: usize, b: usize, geo: &mut CheckStats| -> bool {
            let (ends_a, ends_b) = ((mi.from[a], mi.to[a]), (mj.from[b], mj.to[b]));
            free[ends_a.0 as usize * cj + ends_b.0 as usize]
                && free[ends_a.1 as usize * cj + ends_b.1 as usize]
                && (a < ci && b < cj || geometry::sync_clear(si, &mi.motion[a], sj, &mj.motion[b], geo))
        };
        let row = |a: usize, geo: &mut CheckStats| -> (Vec<bool>, u64) {
            let mut out = vec![false; cols];
            let mut checks = 0u64;
            for (b, slot) in out.iter_mut().enumerate() {
                let (a_moves, b_moves) = (a >= ci, b >= cj);
                checks += (a_moves || b_moves) as u64;
                *slot = if a_moves && b_moves {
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
            }
            (out, checks)
        };
        let (done, geos) = parallel_map(threads, total_rows, |a, geo: &mut CheckStats| {
            let r = row(a, geo);
            progress.inc(1);
            r
        });
        for g in &geos {
            stats.geometry.add(g);
        }
        let mut bits = vec![0u64; (total_rows * cols).div_ceil(64)];
        for (a, (r, checks)) in done.into_iter().enumerate() {
            stats.collision_checks += checks;
            for (b, ok) in r.into_iter().enumerate() {
                if ok {
                    let k = a * cols + b;
                    bits[k >> 6] |= 1 << (k & 63);
                }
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
        stats,
    }
}
