//! The offline build, swept over robots and cells per robot: pairwise tables
//! on one thread and on all cores, the DP (one thread), and the table's
//! bytes per joint state.
//!
//! Inputs are the criterion benches' (`benches/dp.rs`, `benches/pairwise_tables.rs`):
//! [`crate::model::synthetic::crossing_star`] with seed 1, synchronous model. Each
//! figure is the median of a few runs (one with `--quick`); the criterion
//! benches give the careful per-size statistics, this suite the sweep in one
//! command and its log-log plot.

use std::time::Instant;

use serde::{Deserialize, Serialize};

use super::report::{self, fmt_bytes, fmt_ns, Series};
use super::BenchError;
use crate::build::{self, BuildOptions};
use crate::cspace::fixed_path as cspace;
use crate::model::scenario::CollisionModel;
use crate::progress::Silent;

/// One size.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub(crate) struct SolverCase {
    /// Robots.
    pub robots: usize,
    /// Cells per robot (steps of the synthetic generator).
    pub cells_per_robot: u32,
    /// Joint states.
    pub states: u64,
    /// Entries (minimal strategies summed over states).
    pub entries: u64,
    /// Bytes of the written table.
    pub table_bytes: u64,
    /// Table bytes per joint state.
    pub bytes_per_state: f64,
    /// Pairwise tables on one thread, seconds.
    pub cspace_1_thread_s: f64,
    /// Pairwise tables on all cores, seconds.
    pub cspace_all_cores_s: f64,
    /// The DP, seconds.
    pub dp_s: f64,
    /// Joint states per second of the DP.
    pub dp_states_per_s: f64,
    /// Joint states per second of pairwise tables (all cores) + DP.
    pub build_states_per_s: f64,
}

/// The solver suite's figures.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub(crate) struct SolverResults {
    /// Threads used for "all cores".
    pub cores: usize,
    /// Runs per figure (the median is reported).
    pub runs: usize,
    /// Every size.
    pub cases: Vec<SolverCase>,
}

/// Robots and the cells per robot swept for them.
fn sizes(quick: bool) -> Vec<(usize, Vec<u32>)> {
    if quick {
        vec![(2, vec![100, 300]), (3, vec![25, 50]), (4, vec![10, 20])]
    } else {
        vec![
            (2, vec![100, 200, 500, 1000]),
            (3, vec![25, 50, 100, 200]),
            (4, vec![10, 20, 30, 50]),
        ]
    }
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[(v.len() - 1) / 2]
}

/// Runs the suite.
pub(crate) fn run(quick: bool) -> Result<SolverResults, BenchError> {
    let runs = if quick { 1 } else { 3 };
    let mut cases = Vec::new();
    for (robots, cells_list) in sizes(quick) {
        for cells in cells_list {
            let file = crate::model::synthetic::crossing_star(robots, cells, 1, CollisionModel::Synchronous);
            let scenario =
                crate::model::synthetic::validated(&file).map_err(|e| BenchError::input(&file.name, e))?;
            let (mut one, mut all, mut dp) = (Vec::new(), Vec::new(), Vec::new());
            let mut last = None;
            for _ in 0..runs {
                let t = Instant::now();
                drop(cspace::build(&scenario, 1, &Silent));
                one.push(t.elapsed().as_secs_f64());
                let built = build::build(&scenario, BuildOptions { threads: 0 }, &Silent)
                    .map_err(|e| BenchError::input(&file.name, e))?;
                all.push(built.cspace_seconds);
                dp.push(built.solve_seconds);
                last = Some(built);
            }
            let Some(built) = last else {
                continue;
            };
            let states = built.meta.states;
            let table_bytes = crate::table::to_bytes(built.parts()).len() as u64;
            // Clamped so a rate stays finite however coarse the clock.
            let (one, all, dp) = (median(one), median(all), median(dp).max(1e-9));
            let case = SolverCase {
                robots,
                cells_per_robot: cells,
                states,
                entries: built.solution.entries(),
                table_bytes,
                bytes_per_state: table_bytes as f64 / states as f64,
                cspace_1_thread_s: one,
                cspace_all_cores_s: all,
                dp_s: dp,
                dp_states_per_s: states as f64 / dp,
                build_states_per_s: states as f64 / (all + dp),
            };
            eprintln!(
                "paracord bench solver: {robots}x{cells}: {states} states, DP {:.3} s ({:.1} M states/s), {}",
                dp,
                case.dp_states_per_s / 1e6,
                fmt_bytes(table_bytes)
            );
            cases.push(case);
        }
    }
    Ok(SolverResults {
        cores: std::thread::available_parallelism().map(|n| n.get()).unwrap_or(1),
        runs,
        cases,
    })
}

impl SolverResults {
    /// The suite's Markdown section.
    pub(crate) fn to_markdown(&self) -> String {
        let mut s = String::from("## Solver: pairwise tables + DP (synthetic star crossing, seed 1)\n\n");
        s.push_str(&format!(
            "Median of {} run(s); all cores = {} threads; the DP runs on one thread.\n\n",
            self.runs, self.cores
        ));
        s.push_str("| robots × cells | joint states | pairwise, 1 thread | pairwise, all cores | DP | DP states/s | build states/s | table | bytes/state |\n");
        s.push_str("|---|---|---|---|---|---|---|---|---|\n");
        for c in &self.cases {
            s.push_str(&format!(
                "| {} × {} | {} | {} | {} | {} | {:.1} M | {:.1} M | {} | {:.1} |\n",
                c.robots,
                c.cells_per_robot,
                c.states,
                fmt_ns(c.cspace_1_thread_s * 1e9),
                fmt_ns(c.cspace_all_cores_s * 1e9),
                fmt_ns(c.dp_s * 1e9),
                c.dp_states_per_s / 1e6,
                c.build_states_per_s / 1e6,
                fmt_bytes(c.table_bytes),
                c.bytes_per_state
            ));
        }
        s.push('\n');
        s
    }

    /// DP and pairwise-table time against joint states, one line per robot count, log-log.
    pub(crate) fn svg(&self) -> String {
        let mut series = Vec::new();
        let mut robots: Vec<usize> = self.cases.iter().map(|c| c.robots).collect();
        robots.dedup();
        for n in robots {
            let of = |f: &dyn Fn(&SolverCase) -> f64| -> Vec<(f64, f64)> {
                self.cases
                    .iter()
                    .filter(|c| c.robots == n)
                    .map(|c| (c.states as f64, f(c)))
                    .collect()
            };
            series.push(Series {
                name: format!("DP, {n} robots"),
                points: of(&|c| c.dp_s),
            });
            series.push(Series {
                name: format!("pairwise, {n} robots"),
                points: of(&|c| c.cspace_all_cores_s),
            });
        }
        report::loglog_svg(
            "Build time against joint states",
            "joint states",
            "",
            "seconds",
            "s",
            &series,
        )
    }
}
