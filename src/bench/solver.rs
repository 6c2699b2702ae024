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
use crate::solver::fixed_path;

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
    /// The DP on one thread, seconds.
    pub dp_s: f64,
    /// Joint states per second of the DP on one thread.
    pub dp_states_per_s: f64,
    /// The DP on all cores (the wavefront), seconds.
    pub dp_all_cores_s: f64,
    /// Writing the table file (checksums, write, fsync), seconds.
    pub write_s: f64,
    /// Pairwise tables and DP on all cores plus the write: `paracord build`
    /// without its start-up and scenario parsing, seconds.
    pub end_to_end_s: f64,
    /// Joint states per second of pairwise tables + DP, both on all cores.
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
            let (mut one, mut all, mut dp, mut dp_all, mut write, mut end_to_end) = (
                Vec::new(),
                Vec::new(),
                Vec::new(),
                Vec::new(),
                Vec::new(),
                Vec::new(),
            );
            let table_file =
                std::env::temp_dir().join(format!("paracord-bench-solver-{}.table", std::process::id()));
            let mut last = None;
            let mut table_bytes = 0;
            for _ in 0..runs {
                let t = Instant::now();
                drop(cspace::build(&scenario, 1, &Silent));
                one.push(t.elapsed().as_secs_f64());
                let built = build::build(&scenario, BuildOptions { threads: 0 }, &Silent)
                    .map_err(|e| BenchError::input(&file.name, e))?;
                all.push(built.cspace_seconds);
                dp_all.push(built.solve_seconds);
                let t = Instant::now();
                let written = crate::table::write_file(&table_file, built.parts());
                write.push(t.elapsed().as_secs_f64());
                let _ = std::fs::remove_file(&table_file);
                table_bytes = written.map_err(BenchError::io(format!("writing {}", table_file.display())))?;
                end_to_end.push(built.cspace_seconds + built.solve_seconds + write[write.len() - 1]);
                if let build::Space::FixedPaths(cs) = &built.space {
                    let t = Instant::now();
                    drop(fixed_path::solve(cs, 1, &Silent).map_err(|e| BenchError::input(&file.name, e))?);
                    dp.push(t.elapsed().as_secs_f64());
                }
                last = Some(built);
            }
            let Some(built) = last else {
                continue;
            };
            let states = built.meta.states;
            // Clamped so a rate stays finite however coarse the clock.
            let (one, all, dp) = (median(one), median(all), median(dp).max(1e-9));
            let (dp_all, write, end_to_end) = (median(dp_all), median(write), median(end_to_end));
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
                dp_all_cores_s: dp_all,
                write_s: write,
                end_to_end_s: end_to_end,
                build_states_per_s: states as f64 / (all + dp_all),
            };
            eprintln!(
                "paracord bench solver: {robots}x{cells}: {states} states, DP {:.3} s on one thread ({:.1} M states/s), {:.3} s on all cores, end to end {:.3} s, {}",
                dp,
                case.dp_states_per_s / 1e6,
                dp_all,
                end_to_end,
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
            "Median of {} run(s); all cores = {} threads; DP states/s is the one-thread DP's; end to end = pairwise tables and DP on all cores + writing the table file.\n\n",
            self.runs, self.cores
        ));
        s.push_str("| robots × cells | joint states | pairwise, 1 thread | pairwise, all cores | DP, 1 thread | DP, all cores | write | end to end | DP states/s | build states/s | table | bytes/state |\n");
        s.push_str("|---|---|---|---|---|---|---|---|---|---|---|---|\n");
        for c in &self.cases {
            s.push_str(&format!(
                "| {} × {} | {} | {} | {} | {} | {} | {} | {} | {:.1} M | {:.1} M | {} | {:.1} |\n",
                c.robots,
                c.cells_per_robot,
                c.states,
                fmt_ns(c.cspace_1_thread_s * 1e9),
                fmt_ns(c.cspace_all_cores_s * 1e9),
                fmt_ns(c.dp_s * 1e9),
                fmt_ns(c.dp_all_cores_s * 1e9),
                fmt_ns(c.write_s * 1e9),
                fmt_ns(c.end_to_end_s * 1e9),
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
