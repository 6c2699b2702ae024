//! The coordination space of robots on fixed paths: the cells of each robot
//! along its path, and the pairwise validity tables that exploit its
//! cylindrical structure (docs/design.md, "The model"): N(N−1)/2 two-dimensional tables,
//! built once with continuous checks, so the DP never calls geometry.

use super::{parallel_map, thread_count};
use crate::model::cells::{cell_arc, cell_count};
use crate::model::geometry::{self, CheckStats, Motion, Path, Pose};
use crate::model::math::Real;
use crate::model::scenario::{CollisionModel, Scenario};
use crate::progress::Progress;

/// Pair bit: the two robots are clear of each other at cells (ci, cj).
pub const STATE_FREE: u8 = 1;
/// Pair bit: robot i may advance ci → ci+1 while robot j holds at cj.
pub const I_MOVES: u8 = 2;
/// Pair bit: robot j may advance cj → cj+1 while robot i holds at ci.
pub const J_MOVES: u8 = 4;
/// Pair bit: both may advance in the same stage.
pub const BOTH_MOVE: u8 = 8;

/// The bits a pair table holds at cells (ci, cj) for two robots that never
/// meet (their goal cells `last_i`, `last_j`): the state free, and every
/// move that exists free.
pub(crate) fn clear_bits(ci: usize, cj: usize, last_i: usize, last_j: usize) -> u8 {
    let mut clear = STATE_FREE;
    if ci < last_i {
        clear |= I_MOVES;
    }
    if cj < last_j {
        clear |= J_MOVES;
    }
    if ci < last_i && cj < last_j {
        clear |= BOTH_MOVE;
    }
    clear
}

/// The cells of one robot along its path.
#[derive(Clone, Debug)]
pub struct RobotCells {
    /// Index of the goal cell; cells run 0..=last.
    pub last: u32,
    /// Arc length of each cell.
    pub arc: Vec<Real>,
    /// Pose at each cell.
    pub poses: Vec<Pose>,
    /// Motion of each step c → c+1 (index c).
    pub steps: Vec<Motion>,
}

impl RobotCells {
    /// Lays out the cells of a robot on `path` at `speed` for stages of `dt` seconds.
    pub(crate) fn new(path: &Path, speed: Real, dt: Real) -> RobotCells {
        let len = path.length();
        let per_stage = speed * dt;
        let last = cell_count(len, speed, dt) as u32;
        let arc: Vec<Real> = (0..=last).map(|c| cell_arc(c, last, len, per_stage)).collect();
        let poses = arc.iter().map(|s| path.pose_at(*s)).collect();
        let steps = (0..last as usize)
            .map(|c| Motion::along(path, arc[c], arc[c + 1], per_stage))
            .collect();
        RobotCells {
            last,
            arc,
            poses,
            steps,
        }
    }

    /// Number of cells (last + 1).
    pub fn len(&self) -> usize {
        self.last as usize + 1
    }

    /// Always false: a path has at least two cells.
    pub fn is_empty(&self) -> bool {
        false
    }
}

/// Validity of every cell pair and stage transition of robots i < j.
#[derive(Clone, Debug)]
pub struct PairTable {
    /// First robot.
    pub i: usize,
    /// Second robot.
    pub j: usize,
    /// Cells of robot j (row length).
    pub cols: usize,
    /// Bits per (ci, cj) at `ci * cols + cj`: [`STATE_FREE`], [`I_MOVES`], [`J_MOVES`], [`BOTH_MOVE`].
    pub bits: Vec<u8>,
}

impl PairTable {
    /// The bits at cells (ci, cj).
    #[inline]
    pub fn get(&self, ci: usize, cj: usize) -> u8 {
        self.bits[ci * self.cols + cj]
    }
}

/// Counts reported by a coordination-space build.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct CspaceStats {
    /// Pairwise validity decisions: one per cell pair and one per possible transition.
    pub collision_checks: u64,
    /// Geometric work behind them.
    pub geometry: CheckStats,
}

/// The coordination space: every robot's cells and every pair's table.
#[derive(Clone, Debug)]
pub struct CSpace {
    /// Collision model the tables were built for.
    pub model: CollisionModel,
    /// Cells per robot, in scenario order.
    pub robots: Vec<RobotCells>,
    /// One table per pair i < j, in order (0,1), (0,2), .., (1,2), ..
    pub pairs: Vec<PairTable>,
    /// What the build counted.
    pub stats: CspaceStats,
}

impl CSpace {
    /// Joint states: the product of the robots' cell counts (saturating:
    /// a fleet of many robots may have more than a `u64` counts).
    pub fn states(&self) -> u64 {
        self.robots
            .iter()
            .fold(1u64, |s, r| s.saturating_mul(r.len() as u64))
    }

    /// Whether robot `r` at cell `cr` (advancing to the next when `mr`) and
    /// robot `q` at `cq` (advancing when `mq`) are clear of each other for
    /// that stage, as their pair table records it.
    pub fn clear(&self, r: usize, cr: u32, mr: bool, q: usize, cq: u32, mq: bool) -> bool {
        let (lo, hi, clo, chi, mlo, mhi) = if r < q {
            (r, q, cr, cq, mr, mq)
        } else {
            (q, r, cq, cr, mq, mr)
        };
        let need = match (mlo, mhi) {
            (false, false) => STATE_FREE,
            (true, false) => I_MOVES,
            (false, true) => J_MOVES,
            (true, true) => BOTH_MOVE,
        };
        self.pair(lo, hi).get(clo as usize, chi as usize) & need != 0
    }

    /// The table of pair (i, j), i < j.
    pub fn pair(&self, i: usize, j: usize) -> &PairTable {
        let n = self.robots.len();
        // Pairs are stored row by row of the upper triangle.
        let idx = i * (2 * n - i - 1) / 2 + (j - i - 1);
        &self.pairs[idx]
    }
}

/// A scenario that is not a fixed-path scenario was given to the fixed-path build.
#[derive(Debug, thiserror::Error)]
#[error(
    "robot {robot} moves on a roadmap; the fixed-path coordination space needs every robot on a fixed path"
)]
pub struct NotFixedPaths {
    /// The first robot on a roadmap.
    pub robot: String,
}

/// Builds the cells and pairwise tables of a fixed-path scenario, on
/// `threads` threads (0 = all cores), reporting rows done to `progress`.
pub fn build(scenario: &Scenario, threads: usize, progress: &dyn Progress) -> Result<CSpace, NotFixedPaths> {
    let mut robots: Vec<RobotCells> = Vec::with_capacity(scenario.robots.len());
    for r in &scenario.robots {
        match r.path() {
            Some(p) => robots.push(RobotCells::new(p, r.speed, scenario.dt)),
            None => {
                return Err(NotFixedPaths {
                    robot: r.name.clone(),
                })
            }
        }
    }
    let n = robots.len();
    let mut pairs = Vec::new();
    for i in 0..n {
        for j in i + 1..n {
            pairs.push(PairTable {
                i,
                j,
                cols: robots[j].len(),
                bits: Vec::with_capacity(robots[i].len() * robots[j].len()),
            });
        }
    }
    let threads = thread_count(threads);
    // The work items: every row (pair p, cell ci of robot i), pair by pair.
    let rows: Vec<(usize, usize)> = pairs
        .iter()
        .enumerate()
        .flat_map(|(p, t)| (0..robots[t.i].len()).map(move |ci| (p, ci)))
        .collect();
    progress.start("pairwise tables", 2 * rows.len() as u64);
    let shapes: Vec<&geometry::Shape> = scenario.robots.iter().map(|r| &r.shape).collect();
    let model = scenario.collision_model;
    let mut stats = CspaceStats::default();

    // Phase 1: which cell pairs are free.
    let (free_rows, _) = parallel_map(threads, rows.len(), |k, _: &mut ()| {
        let (p, ci) = rows[k];
        let (i, j) = (pairs[p].i, pairs[p].j);
        let row: Vec<u8> = robots[j]
            .poses
            .iter()
            .map(|pose_j| geometry::static_clear(shapes[i], &robots[i].poses[ci], shapes[j], pose_j) as u8)
            .collect();
        progress.inc(1);
        row
    });
    let mut free: Vec<Vec<u8>> = pairs
        .iter()
        .map(|p| Vec::with_capacity(robots[p.i].len() * p.cols))
        .collect();
    for (&(p, _), row) in rows.iter().zip(free_rows) {
        free[p].extend_from_slice(&row);
    }
    let cells: u64 = free.iter().map(|f| f.len() as u64).sum();
    stats.collision_checks += cells;
    stats.geometry.distance_queries += cells;

    // Phase 2: which transitions are, reading phase 1.
    let (bit_rows, geos) = parallel_map(threads, rows.len(), |k, geo: &mut CheckStats| {
        let (p, ci) = rows[k];
        let (i, j, cols) = (pairs[p].i, pairs[p].j, pairs[p].cols);
        let (ri, rj) = (&robots[i], &robots[j]);
        let f = |a: usize, b: usize| free[p][a * cols + b] != 0;
        let mut checks = 0u64;
        let mut row = vec![0u8; cols];
        for (cj, cell) in row.iter_mut().enumerate() {
            if !f(ci, cj) {
                *cell = 0;
                continue;
            }
            let mut b = STATE_FREE;
            let i_can = ci < ri.last as usize;
            let j_can = cj < rj.last as usize;
            if i_can {
                checks += 1;
                if f(ci + 1, cj)
                    && geometry::sync_clear(
                        shapes[i],
                        &ri.steps[ci],
                        shapes[j],
                        &Motion::stationary(rj.poses[cj]),
                        geo,
                    )
                {
                    b |= I_MOVES;
                }
            }
            if j_can {
                checks += 1;
                if f(ci, cj + 1)
                    && geometry::sync_clear(
                        shapes[i],
                        &Motion::stationary(ri.poses[ci]),
                        shapes[j],
                        &rj.steps[cj],
                        geo,
                    )
                {
                    b |= J_MOVES;
                }
            }
            if i_can && j_can {
                checks += 1;
                let ends_free = f(ci + 1, cj + 1);
                let clear = ends_free
                    && match model {
                        CollisionModel::Synchronous => {
                            geometry::sync_clear(shapes[i], &ri.steps[ci], shapes[j], &rj.steps[cj], geo)
                        }
                        CollisionModel::DelayRobust => {
                            // Either robot may finish first: both single moves must be
                            // valid, and the swept regions must not meet.
                            b & (I_MOVES | J_MOVES) == (I_MOVES | J_MOVES)
                                && geometry::swept_clear(
                                    shapes[i],
                                    &ri.steps[ci],
                                    shapes[j],
                                    &rj.steps[cj],
                                    geo,
                                )
                        }
                    };
                if clear {
                    b |= BOTH_MOVE;
                }
            }
            *cell = b;
        }
        progress.inc(1);
        (row, checks)
    });
    for (&(p, _), (row, checks)) in rows.iter().zip(bit_rows) {
        pairs[p].bits.extend_from_slice(&row);
        stats.collision_checks += checks;
    }
    for g in &geos {
        stats.geometry.add(g);
    }
    progress.finish();
    Ok(CSpace {
        model,
        robots,
        pairs,
        stats,
    })
}
