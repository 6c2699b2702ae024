//! The offline table build: scenario → coordination space → DP → table.

use std::time::Instant;

pub mod coordinate;
pub mod groups;

use crate::cspace::fixed_path::{self as cspace, CSpace, CspaceStats};
use crate::cspace::roadmap::RoadmapSpace;
use crate::model::scenario::{LossConvention, Scenario, MAX_STATES, MAX_TABLE_ROBOTS};
use crate::progress::Progress;
use crate::solver::navigation::NavSolution;
use crate::solver::{self, Solution, SolveError};
use crate::table::{
    NavArrays, ProblemKind, RobotMeta, ShapeMeta, TableArrays, TableBody, TableMeta, TableParts,
};

/// How to run a build.
#[derive(Clone, Copy, Debug, Default)]
pub struct BuildOptions {
    /// Threads for the pairwise tables (0 = all cores).
    pub threads: usize,
}

/// The coordination space a build solved over.
#[derive(Debug)]
pub enum Space {
    /// Fixed paths: cells along each path, pairwise cell tables.
    FixedPaths(CSpace),
    /// Roadmaps: each robot's cell graph, pairwise motion tables.
    Roadmaps(RoadmapSpace),
}

impl Space {
    /// Joint states: the product of the robots' cell counts.
    pub fn states(&self) -> u64 {
        match self {
            Space::FixedPaths(cs) => cs.states(),
            Space::Roadmaps(rs) => rs.states(),
        }
    }

    /// Cells of robot `robot`.
    pub fn cells(&self, robot: usize) -> usize {
        match self {
            Space::FixedPaths(cs) => cs.robots[robot].len(),
            Space::Roadmaps(rs) => rs.robots[robot].cells() as usize,
        }
    }

    /// Robots.
    pub fn robots(&self) -> usize {
        match self {
            Space::FixedPaths(cs) => cs.robots.len(),
            Space::Roadmaps(rs) => rs.robots.len(),
        }
    }
}

/// What the DP produced: the complete sets of minimal strategies, or (for
/// a scenario with an `objective`) one weighted navigation function.
#[derive(Debug)]
pub enum Solved {
    /// The Pareto table's arrays.
    Strategies(Solution),
    /// The navigation function's arrays.
    Navigation(NavSolution),
}

impl Solved {
    /// Entries: minimal strategies summed over states (navigation function:
    /// the states it reaches, one strategy each).
    pub fn entries(&self) -> u64 {
        match self {
            Solved::Strategies(s) => s.entries(),
            Solved::Navigation(n) => n.reached,
        }
    }

    /// States whose robots are clear of each other.
    pub fn valid_states(&self) -> u64 {
        match self {
            Solved::Strategies(s) => s.valid_states,
            Solved::Navigation(n) => n.valid_states,
        }
    }

    /// The most strategies at one state.
    pub fn max_entries(&self) -> u32 {
        match self {
            Solved::Strategies(s) => s.max_entries,
            Solved::Navigation(n) => (n.reached > 0) as u32,
        }
    }

    /// Cells per robot.
    pub fn cells(&self) -> &[u32] {
        match self {
            Solved::Strategies(s) => &s.cells,
            Solved::Navigation(n) => &n.cells,
        }
    }

    /// Strategies from joint state `state`.
    pub fn strategies_at(&self, state: usize) -> u64 {
        match self {
            Solved::Strategies(s) => (s.offsets[state + 1] - s.offsets[state]) as u64,
            Solved::Navigation(n) => (n.cost[state] != solver::navigation::UNREACHABLE) as u64,
        }
    }
}

/// The result of a build, before it is written anywhere.
#[derive(Debug)]
pub struct Built {
    /// The coordination space (cells and pairwise tables).
    pub space: Space,
    /// The DP's arrays.
    pub solution: Solved,
    /// Self-description for the table.
    pub meta: TableMeta,
    /// Seconds spent on the pairwise tables.
    pub cspace_seconds: f64,
    /// Seconds spent in the DP.
    pub solve_seconds: f64,
}

impl Built {
    /// What [`crate::table::write`] needs.
    pub fn parts(&self) -> TableParts<'_> {
        let (poses, roadmaps) = match &self.space {
            Space::FixedPaths(cs) => (
                cs.robots
                    .iter()
                    .map(|r| r.poses.iter().map(|p| p.to_array()).collect())
                    .collect(),
                None,
            ),
            Space::Roadmaps(rs) => (
                rs.robots
                    .iter()
                    .map(|r| r.poses.iter().map(|p| p.to_array()).collect())
                    .collect(),
                Some(rs.robots.iter().map(|r| r.geometry.clone()).collect()),
            ),
        };
        // Goal sets are recorded only when some robot has more than its goal cell.
        let goal_sets = match &self.space {
            Space::Roadmaps(rs) if rs.goal_sets.iter().any(|s| s.len() > 1) => Some(rs.goal_sets.clone()),
            _ => None,
        };
        TableParts {
            meta: self.meta.clone(),
            arrays: match &self.solution {
                Solved::Strategies(s) => TableBody::Strategies(table_arrays(s)),
                Solved::Navigation(n) => TableBody::Navigation(NavArrays {
                    weights: &n.weights,
                    cost: &n.cost,
                    policy: &n.policy,
                    valid_states: n.valid_states,
                    reached: n.reached,
                }),
            },
            poses,
            roadmaps,
            goal_sets,
            units: None,
        }
    }

    /// Counts from the coordination-space build.
    pub(crate) fn cspace_stats(&self) -> CspaceStats {
        match &self.space {
            Space::FixedPaths(cs) => cs.stats,
            Space::Roadmaps(rs) => rs.stats,
        }
    }

    /// Index of the start joint state (fixed paths: 0).
    pub(crate) fn start_state(&self) -> u64 {
        match &self.space {
            Space::FixedPaths(_) => 0,
            Space::Roadmaps(rs) => rs
                .robots
                .iter()
                .fold(0u64, |s, r| s * r.cells() as u64 + r.geometry.start as u64),
        }
    }

    /// The fixed-path coordination space, for a fixed-path build.
    pub fn cspace(&self) -> Option<&CSpace> {
        match &self.space {
            Space::FixedPaths(cs) => Some(cs),
            Space::Roadmaps(_) => None,
        }
    }

    /// The roadmap coordination space, for a roadmap build.
    pub fn roadmap_space(&self) -> Option<&RoadmapSpace> {
        match &self.space {
            Space::FixedPaths(_) => None,
            Space::Roadmaps(rs) => Some(rs),
        }
    }
}

/// Builds the complete table of minimal strategies for a validated scenario:
/// one table for the whole fleet. A fleet whose joint space is too large
/// for one table is refused, naming its independent groups when it splits
/// into several ([`groups::build_groups`] solves those group by group).
pub fn build(
    scenario: &Scenario,
    options: BuildOptions,
    progress: &dyn Progress,
) -> Result<Built, SolveError> {
    let t0 = Instant::now();
    let space = space_of(scenario, options, progress)?;
    let states = space.states();
    if states > MAX_STATES || space.robots() > MAX_TABLE_ROBOTS {
        let groups = groups::components(&space);
        return Err(if groups.len() > 1 {
            SolveError::SplitsIntoGroups {
                groups: groups::names(scenario, &groups),
                states,
            }
        } else if states > MAX_STATES {
            SolveError::TooManyStates { states }
        } else {
            SolveError::TooManyRobots {
                robots: space.robots(),
            }
        });
    }
    solve_in(scenario, space, options, progress, t0)
}

/// The coordination space of a validated scenario: every robot's cells and
/// every pair's table.
pub fn space_of(
    scenario: &Scenario,
    options: BuildOptions,
    progress: &dyn Progress,
) -> Result<Space, SolveError> {
    if scenario.is_roadmap() {
        Ok(Space::Roadmaps(crate::cspace::roadmap::build(
            scenario,
            options.threads,
            progress,
        )))
    } else if scenario.objective.is_some() {
        Err(SolveError::Unsupported(
            "a navigation function needs robots on roadmaps or in free motion; these are on fixed paths"
                .into(),
        ))
    } else {
        let cs = cspace::build(scenario, options.threads, progress)
            .map_err(|e| SolveError::Unsupported(e.to_string()))?;
        Ok(Space::FixedPaths(cs))
    }
}

/// The DP over `space`, the coordination space of `scenario`, and the
/// table's self-description; `t0` is when the build began.
pub(crate) fn solve_in(
    scenario: &Scenario,
    space: Space,
    options: BuildOptions,
    progress: &dyn Progress,
    t0: Instant,
) -> Result<Built, SolveError> {
    let t1 = Instant::now();
    let solution = match &space {
        Space::Roadmaps(rs) => match &scenario.objective {
            None => Solved::Strategies(solver::roadmap::solve(rs, scenario.loss, progress)?),
            Some(weights) => {
                Solved::Navigation(solver::navigation::solve(rs, scenario.loss, weights, progress)?)
            }
        },
        Space::FixedPaths(cs) => {
            Solved::Strategies(solver::fixed_path::solve(cs, options.threads, progress)?)
        }
    };
    let t2 = Instant::now();
    let (problem, cells): (ProblemKind, Vec<u32>) = match &space {
        Space::FixedPaths(cs) => (
            ProblemKind::FixedPaths,
            cs.robots.iter().map(|c| c.len() as u32).collect(),
        ),
        Space::Roadmaps(rs) => (
            ProblemKind::Roadmaps,
            rs.robots.iter().map(|c| c.cells()).collect(),
        ),
    };
    let states = space.states();
    let stats = match &space {
        Space::FixedPaths(cs) => cs.stats,
        Space::Roadmaps(rs) => rs.stats,
    };
    let meta = TableMeta {
        states,
        valid_states: solution.valid_states(),
        entries: solution.entries(),
        max_entries: solution.max_entries(),
        collision_checks: stats.collision_checks,
        build_seconds: (t2 - t0).as_secs_f64(),
        ..table_meta(scenario, problem, &cells)
    };
    Ok(Built {
        space,
        solution,
        meta,
        cspace_seconds: (t1 - t0).as_secs_f64(),
        solve_seconds: (t2 - t1).as_secs_f64(),
    })
}

/// The self-description of a table of `scenario`'s robots, robot i with
/// `cells[i]` cells; its counts are left 0 (the writer fills in states and
/// entries from the arrays it writes).
pub(crate) fn table_meta(scenario: &Scenario, problem: ProblemKind, cells: &[u32]) -> TableMeta {
    TableMeta {
        scenario: scenario.name.clone(),
        scenario_hash: scenario.hash,
        problem,
        collision_model: scenario.collision_model,
        // On fixed paths the two conventions coincide.
        loss: match (problem, scenario.loss) {
            (ProblemKind::Roadmaps, LossConvention::Arrival) => LossConvention::Arrival,
            _ => LossConvention::TimeAway,
        },
        dt: scenario.dt,
        robots: scenario
            .robots
            .iter()
            .zip(cells)
            .map(|(r, c)| RobotMeta {
                name: r.name.clone(),
                cells: *c,
                speed: r.speed,
                shape: match r.shape.disc_radius() {
                    Some(radius) => ShapeMeta::Disc(radius),
                    None => ShapeMeta::Polygon(r.shape.polygon_vertices()),
                },
                path: match (problem, r.path()) {
                    (ProblemKind::FixedPaths, Some(p)) => p.waypoints(),
                    _ => Vec::new(),
                },
            })
            .collect(),
        // A navigation function's table records the weights it was built for.
        weights: match &scenario.objective {
            Some(w) => w.iter().map(|x| *x as f64).collect(),
            None => scenario.weights.clone(),
        },
        states: 0,
        valid_states: 0,
        entries: 0,
        max_entries: 0,
        collision_checks: 0,
        build_seconds: 0.0,
        built_by: format!("paracord {}", env!("CARGO_PKG_VERSION")),
        sections: Vec::new(),
    }
}

// The solvers and the table agree on the goal's "no continuation" marker.
const _: () = assert!(solver::NO_NEXT == crate::table::NO_NEXT);

/// A solution's arrays as the table writer takes them.
pub(crate) fn table_arrays(s: &Solution) -> TableArrays<'_> {
    TableArrays {
        robots: s.robots,
        offsets: &s.offsets,
        losses: &s.losses,
        next: &s.next,
        actions: &s.actions,
        valid_states: s.valid_states,
        max_entries: s.max_entries,
    }
}
