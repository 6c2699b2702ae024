//! Fleets beyond one exact table: coordinated groups against prioritised
//! planning and, where it is affordable, the exact table, as the fleet grows.
//!
//! Inputs: [`crate::model::synthetic::warehouse`] with 4, 8, 12, 16, 24 and
//! 32 robots (`--quick`: 4, 8 and 16): discs on L-shaped aisle paths, one
//! component of interacting robots, fixed paths, synchronous, `loss:
//! time`. For each size, in the same process and run:
//!
//! - **coordinated**: `solve --group-size 3` (groups of at most 3 solved
//!   exactly, coordinated as super-robots, over levels where one would be
//!   too large), equal weights;
//! - **prioritised**: `solve --prioritised` (scenario order, equal weights);
//! - **exact**: the one table `build` writes and its equal-weight selection
//!   from the start, for 4 robots only (8 robots on these paths are
//!   10^13 joint states).
//!
//! Each is timed once from the scenario (pairwise tables included) with
//! this process's resident high-water mark reset before it. The lower bound
//! beside them is every robot's own shortest time summed (no method can do
//! better; prioritised planning gives the first robot its own).

use std::time::Instant;

use serde::{Deserialize, Serialize};

use super::report::{fmt_bytes, fmt_ns, loglog_svg, Series};
use super::roadmap::{peak_rss, reset_peak_rss};
use super::BenchError;
use crate::build::groups::Coordination;
use crate::build::{self, BuildOptions, Space};
use crate::model::synthetic;
use crate::progress::Silent;
use crate::table::{self, select, TableView};

/// How one method did on one fleet.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub(crate) struct ScaleRun {
    /// `coordinated`, `prioritised` or `exact`.
    pub method: String,
    /// Seconds from the scenario to the joint plan (pairwise tables included).
    pub seconds: f64,
    /// Peak resident memory of this process during it (Linux VmHWM, reset before).
    pub peak_rss_bytes: Option<u64>,
    /// Sum over the robots of the stages before each is at its goal for good.
    pub sum_of_losses: u64,
    /// The largest loss: stages until the last robot arrives.
    pub makespan: u32,
    /// Joint states of every dynamic program run (each group's table, each
    /// level's coordination; 0 for prioritised planning).
    pub dp_states: u64,
    /// Bytes of the table the method's fleet runs on (the coordinated
    /// table `build` writes, or the exact one; 0 for prioritised planning,
    /// which builds none).
    pub table_bytes: u64,
    /// Levels of coordination (coordinated only: 1 when one coordination held every group).
    #[serde(default)]
    pub levels: Option<usize>,
}

/// One fleet size.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub(crate) struct ScaleCase {
    /// The generated scenario's name.
    pub scenario: String,
    /// Robots.
    pub robots: usize,
    /// Cells of the longest path.
    pub max_cells: u32,
    /// Every robot's own shortest time, summed: a lower bound on the sum of losses.
    pub lower_bound: u64,
    /// The methods, in the order coordinated, prioritised, exact (where run).
    pub runs: Vec<ScaleRun>,
}

/// The suite's figures.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub(crate) struct ScaleResults {
    /// Every fleet size.
    pub cases: Vec<ScaleCase>,
}

/// Most robots the exact table is built for.
const EXACT_UP_TO: usize = 4;

/// Robots per coordinated group.
const GROUP_SIZE: usize = 3;

/// Each robot's losses in `cells` (boundaries × robots): the stages before
/// it is at its last cell of the plan for good.
fn losses_of(cells: &[Vec<u32>]) -> Vec<u32> {
    cells
        .last()
        .map_or_else(Vec::new, |goals| crate::solver::arrivals(cells, goals))
}

fn run_of(method: &str, t: Instant, losses: &[u32], dp_states: u64, table_bytes: u64) -> ScaleRun {
    ScaleRun {
        method: method.to_string(),
        seconds: t.elapsed().as_secs_f64(),
        peak_rss_bytes: peak_rss(),
        sum_of_losses: losses.iter().map(|&l| l as u64).sum(),
        makespan: losses.iter().copied().max().unwrap_or(0),
        dp_states,
        table_bytes,
        levels: None,
    }
}

/// Runs the suite.
pub(crate) fn run(quick: bool) -> Result<ScaleResults, BenchError> {
    let sizes: &[usize] = if quick {
        &[4, 8, 16]
    } else {
        &[4, 8, 12, 16, 24, 32]
    };
    let options = BuildOptions { threads: 0 };
    let mut cases = Vec::new();
    for &n in sizes {
        let file = synthetic::warehouse(n);
        let name = file.name.clone();
        let scenario = synthetic::validated(&file).map_err(|e| BenchError::input(&name, e))?;
        let weights = vec![1.0; n];
        let mut runs = Vec::new();

        // Coordinated groups.
        reset_peak_rss();
        let t = Instant::now();
        let coordination = Coordination {
            group_size: Some(GROUP_SIZE),
            weights: &weights,
            tables: true,
        };
        let (groups, coordinated) =
            build::groups::build_fleet(&scenario, options, Some(coordination), &Silent)
                .map_err(|e| BenchError::input(&name, e))?;
        // The warehouse is one component, cut into groups: one coordination.
        let [c] = &coordinated[..] else {
            return Err(BenchError::input(
                &name,
                "not one component of coordinated groups",
            ));
        };
        if !groups.groups.is_empty() {
            return Err(BenchError::input(
                &name,
                "robots outside the coordinated component",
            ));
        }
        let cells = c.joint_cells(n);
        let dp_states = c.level_states
            + c.members
                .iter()
                .map(|m| m.group.built.space.states())
                .sum::<u64>();
        let mut coordinated_run = run_of("coordinated", t, &losses_of(&cells), dp_states, 0);
        // The coordinated table `build` writes (not timed: the plan is done).
        coordinated_run.table_bytes = table::to_bytes(c.table_parts(&scenario)).len() as u64;
        coordinated_run.levels = Some(c.levels.len());
        runs.push(coordinated_run);
        // Freed before the next method's peak is measured.
        drop((groups, coordinated));

        // Prioritised planning, in scenario order.
        reset_peak_rss();
        let t = Instant::now();
        let space = build::space_of(&scenario, options, &Silent).map_err(|e| BenchError::input(&name, e))?;
        let Space::FixedPaths(cs) = &space else {
            return Err(BenchError::input(&name, "not a fixed-path scenario"));
        };
        let order: Vec<usize> = (0..n).collect();
        let cells = crate::solver::prioritised::plan(cs, &order).map_err(|e| BenchError::input(&name, e))?;
        runs.push(run_of("prioritised", t, &losses_of(&cells), 0, 0));
        let max_cells = cs.robots.iter().map(|r| r.last).max().unwrap_or(0);
        let lower_bound = cs.robots.iter().map(|r| r.last as u64).sum();
        drop(space);

        // The exact table, where affordable.
        if n <= EXACT_UP_TO {
            reset_peak_rss();
            let t = Instant::now();
            let built = build::build(&scenario, options, &Silent).map_err(|e| BenchError::input(&name, e))?;
            let bytes = table::to_bytes(built.parts());
            let view = TableView::parse(&bytes).map_err(|e| BenchError::input(&name, e))?;
            let start = view.start_state();
            let losses =
                match select::select(&view, start, &weights).map_err(|e| BenchError::input(&name, e))? {
                    Some(e) => {
                        select::walk(&view, start, e)
                            .map_err(|e| BenchError::input(&name, e))?
                            .losses
                    }
                    None => {
                        return Err(BenchError::input(
                            &name,
                            "the exact table has no plan from the start",
                        ))
                    }
                };
            runs.push(run_of("exact", t, &losses, view.states(), bytes.len() as u64));
        }
        for r in &runs {
            eprintln!(
                "paracord bench scale: {name}: {} {:.3} s, sum of losses {} (bound {lower_bound}), makespan {}",
                r.method, r.seconds, r.sum_of_losses, r.makespan
            );
        }
        cases.push(ScaleCase {
            scenario: name,
            robots: n,
            max_cells: max_cells + 1,
            lower_bound,
            runs,
        });
    }
    Ok(ScaleResults { cases })
}

impl ScaleResults {
    /// The suite's Markdown section.
    pub(crate) fn to_markdown(&self) -> String {
        let mut s =
            String::from("## Scale: coordinated groups against prioritised planning and the exact table\n\n");
        s.push_str(
            "Warehouse fleets (`synthetic::warehouse`: discs on L-shaped aisle paths, one component). \
             Time = scenario to joint plan (pairwise tables included), one run each in the same process; \
             peak = this process's resident high-water mark during it (reset before). Sum of losses and \
             makespan under equal weights, against the sum of every robot's own shortest time (a lower \
             bound). DP states = joint states of every DP run (groups and levels); table = the bytes of \
             the coordinated table `build` writes (or the exact table).\n\n",
        );
        s.push_str("| fleet | robots | longest path (cells) | method | time | peak memory | sum of losses (bound) | makespan | DP states | table | levels |\n");
        s.push_str("|---|---|---|---|---|---|---|---|---|---|---|\n");
        for c in &self.cases {
            for r in &c.runs {
                s.push_str(&format!(
                    "| {} | {} | {} | {} | {} | {} | {} ({}) | {} | {} | {} | {} |\n",
                    c.scenario,
                    c.robots,
                    c.max_cells,
                    r.method,
                    fmt_ns(r.seconds * 1e9),
                    r.peak_rss_bytes.map_or("-".into(), fmt_bytes),
                    r.sum_of_losses,
                    c.lower_bound,
                    r.makespan,
                    r.dp_states,
                    fmt_bytes(r.table_bytes),
                    r.levels.map_or("-".into(), |l| l.to_string()),
                ));
            }
        }
        s.push('\n');
        s
    }

    /// Time to a joint plan against fleet size, per method.
    pub(crate) fn svg(&self) -> String {
        let series: Vec<Series> = ["coordinated", "prioritised", "exact"]
            .iter()
            .map(|m| Series {
                name: m.to_string(),
                points: self
                    .cases
                    .iter()
                    .flat_map(|c| {
                        c.runs
                            .iter()
                            .filter(|r| r.method == *m)
                            .map(|r| (c.robots as f64, r.seconds))
                    })
                    .collect(),
            })
            .filter(|s| !s.points.is_empty())
            .collect();
        loglog_svg(
            "Warehouse fleets: time to a joint plan",
            "robots",
            "",
            "seconds",
            "s",
            &series,
        )
    }
}
