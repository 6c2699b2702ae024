//! The offline table build: scenario → coordination space → DP → table.

use std::time::Instant;

use crate::cspace::{self, CSpace, CspaceStats};
use crate::progress::Progress;
use crate::scenario::Scenario;
use crate::solver::{self, Solution, SolveError};
use crate::table::{LossKind, ProblemKind, RobotMeta, ShapeMeta, TableMeta, TableParts};

/// How to run a build.
#[derive(Clone, Copy, Debug, Default)]
pub struct BuildOptions {
    /// Threads for the pairwise tables (0 = all cores).
    pub threads: usize,
}

/// The result of a build, before it is written anywhere.
#[derive(Debug)]
pub struct Built {
    /// The coordination space (cells and pairwise tables).
    pub cspace: CSpace,
    /// The DP's arrays.
    pub solution: Solution,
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
        TableParts {
            meta: self.meta.clone(),
            solution: &self.solution,
            poses: self
                .cspace
                .robots
                .iter()
                .map(|r| r.poses.iter().map(|p| p.to_array()).collect())
                .collect(),
        }
    }

    /// Counts from the coordination-space build.
    pub fn cspace_stats(&self) -> CspaceStats {
        self.cspace.stats
    }
}

/// Builds the complete table of minimal strategies for a validated scenario.
pub fn build(
    scenario: &Scenario,
    options: BuildOptions,
    progress: &dyn Progress,
) -> Result<Built, SolveError> {
    let t0 = Instant::now();
    let cspace = cspace::build(scenario, options.threads, progress);
    let t1 = Instant::now();
    let solution = solver::fixed_path::solve(&cspace, progress)?;
    let t2 = Instant::now();
    let meta = TableMeta {
        scenario: scenario.name.clone(),
        scenario_hash: scenario.hash,
        problem: ProblemKind::FixedPaths,
        collision_model: scenario.collision_model,
        loss: LossKind::TimeAway,
        dt: scenario.dt,
        robots: scenario
            .robots
            .iter()
            .zip(&cspace.robots)
            .map(|(r, c)| RobotMeta {
                name: r.name.clone(),
                cells: c.len() as u32,
                speed: r.speed,
                shape: match r.shape.disc_radius() {
                    Some(radius) => ShapeMeta::Disc(radius),
                    None => ShapeMeta::Polygon(r.shape.polygon_vertices()),
                },
                path: r.path.waypoints(),
            })
            .collect(),
        weights: scenario.weights.clone(),
        states: cspace.states(),
        valid_states: solution.valid_states,
        entries: solution.entries(),
        max_entries: solution.max_entries,
        collision_checks: cspace.stats.collision_checks,
        build_seconds: (t2 - t0).as_secs_f64(),
        built_by: format!("paracord {}", env!("CARGO_PKG_VERSION")),
        sections: Vec::new(),
    };
    Ok(Built {
        cspace,
        solution,
        meta,
        cspace_seconds: (t1 - t0).as_secs_f64(),
        solve_seconds: (t2 - t1).as_secs_f64(),
    })
}
