//! Roadmap tables: the whole build (cell graphs, pairwise motion tables, the
//! label-setting DP) on the two sizes, and the table against a
//! single-query solver answering many start states.
//!
//! Inputs, made with `paracord import movingai` from the files beside them:
//! `benches/data/open-8x8-three.json` (3 robots on an open 8×8 four-connected
//! grid, 262,144 joint states), `benches/data/room-8x8-four.json` (4 robots
//! on an 8×8 grid with 12 shelf cells, 52 free cells, 7.3 M joint states),
//! `benches/data/open-8x8-four.json` (4 robots on the open grid, 16.8 M) and
//! `benches/data/wall-8x8-four.json` (4 robots on an 8×8 grid with a wall of
//! 6 cells, 11.3 M); the 4-robot ones are skipped with `--quick`, which uses
//! the bundled `scenarios/warehouse-four.json` instead. All use `loss:
//! arrival` and the synchronous model, as the MAPF convention does.
//!
//! DP baseline in the same run, where it takes under two minutes: the
//! label-setting alone ([`crate::solver::roadmap::solve_plain`], the DP
//! before the interaction-free states were settled first), once.
//!
//! Single-query baseline in the same run: [`super::single_query::min_sum`], joint-space A*
//! for the equal-weight sum of losses (MAPF sum of costs) from one start state,
//! over the same coordination space. Query states are drawn with a fixed seed
//! among the valid joint states; the table answers each with the weighted
//! selection and a walk to the goal.

use std::time::Instant;

use serde::{Deserialize, Serialize};

use super::report::{fmt_bytes, fmt_ns};
use super::BenchError;
use crate::build::{self, BuildOptions};
use crate::progress::Silent;
use crate::table::select;
use crate::table::{self, TableView};

/// One input.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub(crate) struct RoadmapCase {
    /// Scenario file.
    pub file: String,
    /// Robots.
    pub robots: usize,
    /// Cells per robot.
    pub cells: Vec<u32>,
    /// Joint states.
    pub states: u64,
    /// Entries.
    pub entries: u64,
    /// Table bytes.
    pub table_bytes: u64,
    /// Builds timed (the median is reported).
    pub runs: usize,
    /// Pairwise motion tables, seconds (median).
    pub pairwise_s: f64,
    /// The DP, seconds (median).
    pub dp_s: f64,
    /// Peak resident memory of this process during the build (the pairwise
    /// tables, the DP and the table's bytes), bytes (Linux VmHWM, reset before).
    pub peak_rss_bytes: Option<u64>,
    /// The label-setting alone on the same space, seconds (one run), where measured.
    #[serde(default)]
    pub plain_dp_s: Option<f64>,
    /// Start states answered in the comparison.
    pub queries: usize,
    /// Median seconds of one A* query.
    pub astar_median_s: f64,
    /// Median search nodes A* expanded.
    pub astar_median_expanded: u64,
    /// Median seconds of one table answer (select + walk to the goal).
    pub table_answer_median_s: f64,
    /// Queries after which build + table answers cost less than A* queries.
    pub break_even_queries: Option<u64>,
    /// Whether every A* optimum equalled the table's minimal equal-weight sum.
    pub sums_agree: bool,
}

/// The suite's figures.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub(crate) struct RoadmapResults {
    /// Every input.
    pub cases: Vec<RoadmapCase>,
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[(v.len() - 1) / 2]
}

/// Resets this process's VmHWM to its current resident size (Linux
/// `clear_refs` 5), so the next reading is the peak of what follows.
pub(super) fn reset_peak_rss() {
    let _ = std::fs::write("/proc/self/clear_refs", "5");
}

pub(super) fn peak_rss() -> Option<u64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kb: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb * 1024)
}

/// Runs the suite.
pub(crate) fn run(quick: bool) -> Result<RoadmapResults, BenchError> {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    // (file, builds timed, A* queries, the plain DP too)
    let inputs: Vec<(&str, usize, usize, bool)> = if quick {
        vec![
            ("scenarios/warehouse-four.json", 1, 20, true),
            ("benches/data/open-8x8-three.json", 1, 10, true),
        ]
    } else {
        vec![
            ("benches/data/open-8x8-three.json", 5, 50, true),
            ("benches/data/room-8x8-four.json", 1, 10, true),
            ("benches/data/open-8x8-four.json", 1, 10, false),
            ("benches/data/wall-8x8-four.json", 1, 10, false),
        ]
    };
    let mut cases = Vec::new();
    for (file, runs, queries, with_plain) in inputs {
        reset_peak_rss();
        let scenario =
            crate::model::scenario::load(&root.join(file)).map_err(|e| BenchError::input(file, e))?;
        let (mut pairwise, mut dp) = (Vec::new(), Vec::new());
        let mut last = None;
        for _ in 0..runs {
            let built = build::build(&scenario, BuildOptions { threads: 0 }, &Silent)
                .map_err(|e| BenchError::input(file, e))?;
            pairwise.push(built.cspace_seconds);
            dp.push(built.solve_seconds);
            last = Some(built);
        }
        let Some(built) = last else { continue };
        let bytes = table::to_bytes(built.parts());
        let peak_rss_bytes = peak_rss();
        let view = TableView::parse(&bytes).map_err(|e| BenchError::input(file, e))?;
        let Some(space) = built.roadmap_space() else {
            return Err(BenchError::input(file, "not a roadmap scenario"));
        };
        let plain_dp_s = if with_plain {
            let t = Instant::now();
            crate::solver::roadmap::solve_plain(space, scenario.loss, &Silent)
                .map_err(|e| BenchError::input(file, e))?;
            Some(t.elapsed().as_secs_f64())
        } else {
            None
        };
        // Query states: valid joint states with a plan, drawn with a fixed seed.
        let mut rng = 0x9E37_79B9_7F4A_7C15u64;
        let mut picks = Vec::new();
        let mut tries = 0;
        while picks.len() < queries && tries < 1_000_000 {
            tries += 1;
            rng ^= rng << 13;
            rng ^= rng >> 7;
            rng ^= rng << 17;
            let s = rng % view.states();
            if view.entry_count(s).unwrap_or(0) > 0 {
                picks.push(s);
            }
        }
        let weights = vec![1.0; view.robots()];
        let (mut astar, mut expanded, mut answer) = (Vec::new(), Vec::new(), Vec::new());
        let mut agree = true;
        for &s in &picks {
            let cells = view.cells(s);
            let t = Instant::now();
            let q = super::single_query::min_sum(space, scenario.loss, &cells);
            astar.push(t.elapsed().as_secs_f64());
            expanded.push(q.expanded as f64);
            let t = Instant::now();
            let e = select::select(&view, s, &weights).map_err(|e| BenchError::input(file, e))?;
            let walk = match e {
                Some(e) => Some(select::walk(&view, s, e).map_err(|e| BenchError::input(file, e))?),
                None => None,
            };
            answer.push(t.elapsed().as_secs_f64());
            let table_sum = walk.map(|w| w.losses.iter().sum::<u32>());
            agree &= table_sum == q.sum;
        }
        let (astar_m, answer_m) = (median(astar), median(answer));
        let build_s = median(pairwise.clone()) + median(dp.clone());
        let break_even = (astar_m > answer_m).then(|| (build_s / (astar_m - answer_m)).ceil() as u64);
        let case = RoadmapCase {
            file: file.to_string(),
            robots: view.robots(),
            cells: view.meta().robots.iter().map(|r| r.cells).collect(),
            states: view.states(),
            entries: view.meta().entries,
            table_bytes: bytes.len() as u64,
            runs,
            pairwise_s: median(pairwise),
            dp_s: median(dp),
            peak_rss_bytes,
            plain_dp_s,
            queries: picks.len(),
            astar_median_s: astar_m,
            astar_median_expanded: median(expanded) as u64,
            table_answer_median_s: answer_m,
            break_even_queries: break_even,
            sums_agree: agree,
        };
        eprintln!(
            "paracord bench roadmap: {file}: {} states, pairwise {:.3} s, DP {:.3} s, A* median {:.3} ms",
            case.states,
            case.pairwise_s,
            case.dp_s,
            astar_m * 1e3
        );
        cases.push(case);
    }
    Ok(RoadmapResults { cases })
}

impl RoadmapResults {
    /// The suite's Markdown section.
    pub(crate) fn to_markdown(&self) -> String {
        let mut s = String::from("## Roadmaps: whole table against single-query A*\n\n");
        s.push_str(
            "Build = pairwise motion tables + DP (both on all cores), median of the runs; \
             label-setting alone = the same DP without settling the interaction-free states first \
             (the previous solver; same table), one run in the same process; peak = this process's \
             resident high-water mark during the build (reset before it) and per joint state. A* = joint-space A* for \
             the equal-weight sum from one start state (median over the query states); table answer = \
             weighted selection + walk to the goal.\n\n",
        );
        s.push_str("| input | robots | joint states | entries | pairwise | DP | label-setting alone | peak memory (per state) | table | A* per query | table answer | break-even queries | 1,000 queries: table vs A* | A* = table |\n");
        s.push_str("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n");
        for c in &self.cases {
            let build = c.pairwise_s + c.dp_s;
            s.push_str(&format!(
                "| {} | {} | {} | {} | {} | {} | {} | {} | {} | {} ({} nodes) | {} | {} | {} vs {} | {} |\n",
                c.file,
                c.robots,
                c.states,
                c.entries,
                fmt_ns(c.pairwise_s * 1e9),
                fmt_ns(c.dp_s * 1e9),
                c.plain_dp_s.map_or("-".into(), |p| format!(
                    "{} ({:.1}x)",
                    fmt_ns(p * 1e9),
                    p / c.dp_s.max(1e-9)
                )),
                c.peak_rss_bytes.map_or("-".into(), |b| format!(
                    "{} ({:.0} B)",
                    fmt_bytes(b),
                    b as f64 / c.states.max(1) as f64
                )),
                fmt_bytes(c.table_bytes),
                fmt_ns(c.astar_median_s * 1e9),
                c.astar_median_expanded,
                fmt_ns(c.table_answer_median_s * 1e9),
                c.break_even_queries.map_or("never".into(), |b| b.to_string()),
                fmt_ns((build + 1000.0 * c.table_answer_median_s) * 1e9),
                fmt_ns(1000.0 * c.astar_median_s * 1e9),
                if c.sums_agree { "yes" } else { "NO" }
            ));
        }
        s.push('\n');
        s
    }
}
