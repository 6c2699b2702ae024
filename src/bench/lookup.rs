//! The executor's per-stage decision, timed one decision at a time: from the
//! joint state's cells to the command for its robot (look up M(s), select by
//! weights, read the action and the target pose).
//!
//! Two tables from [`crate::model::synthetic::crossing_star`] (seed 1):
//!
//! - small (3 robots × 25 cells, 17,576 states, about 400 kB): random
//!   states, over and over, so the table stays in cache (hot);
//! - large (3 × 200, 8.1 M states, 176 MB; 3 × 100 with `--quick`): distinct
//!   random states after the caches were flushed by streaming through a
//!   scratch buffer larger than the last-level cache, so nearly every
//!   decision misses the caches and the TLB (cold), as at a real stage
//!   boundary after the executor slept.
//!
//! Each decision is timed with two `Instant::now()` calls; their cost on
//! this machine is measured and reported beside the figures (not subtracted).
//! States without a strategy (robots overlapping) are timed but not counted,
//! since the executor holds there without deciding.

use std::hint::black_box;
use std::time::Instant;

use serde::{Deserialize, Serialize};

use super::report::{self, fmt_bytes, fmt_ns, Latency};
use super::BenchError;
use crate::build::{self, BuildOptions};
use crate::fleet::ipc::{command_kind, Command};
use crate::model::scenario::CollisionModel;
use crate::model::synthetic::SplitMix64;
use crate::progress::Silent;
use crate::table::{self, TableLayout, TableLoadError, TableLookupError};

/// Why a decision could not be made.
#[derive(Debug, thiserror::Error)]
pub enum DecisionError {
    /// The bytes do not match the layout.
    #[error(transparent)]
    View(#[from] TableLoadError),
    /// A lookup failed (bad cells or a corrupted table).
    #[error(transparent)]
    Lookup(#[from] TableLookupError),
}

/// The executor's per-stage path for robot `me` at the joint state `cells`,
/// with `weights`: `table.view()`, `state_index`, the goal check and
/// [`crate::fleet::executor::decide`], then the command it would send (timestamps
/// left 0). `None` at the goal or where no strategy exists. Allocates nothing.
pub fn decide(
    layout: &TableLayout,
    bytes: &[u8],
    cells: &[u32],
    weights: &[f64],
    me: usize,
) -> Result<Option<Command>, DecisionError> {
    let view = layout.view(bytes)?;
    let state = view.state_index(cells)?;
    if state == view.goal_state() {
        return Ok(None);
    }
    let Some(d) = crate::fleet::executor::decide(&view, state, me, cells[me], weights)? else {
        return Ok(None);
    };
    let [x, y, theta] = d.pose;
    Ok(Some(Command {
        stage: 1,
        state,
        robot: me as u32,
        kind: if d.moves {
            command_kind::MOVE
        } else {
            command_kind::HALT
        },
        from_cell: cells[me],
        target_cell: d.target,
        x,
        y,
        theta,
        speed: view.meta().robots[me].speed,
        dt: view.meta().dt,
        table_version: 1,
        weights_seq: 0,
        decision_ns: 0,
        sent_ns: 0,
    }))
}

/// The table bytes of `crossing_star(robots, cells, 1, synchronous)`, built in memory.
pub fn synthetic_table(robots: usize, cells: u32) -> Result<Vec<u8>, BenchError> {
    let file = crate::model::synthetic::crossing_star(robots, cells, 1, CollisionModel::Synchronous);
    let scenario = crate::model::synthetic::validated(&file).map_err(|e| BenchError::input(&file.name, e))?;
    let built = build::build(&scenario, BuildOptions { threads: 0 }, &Silent)
        .map_err(|e| BenchError::input(&file.name, e))?;
    Ok(table::to_bytes(built.parts()))
}

/// Weights 1, 2, 3, ... (distinct, so selection really compares sums).
pub fn bench_weights(robots: usize) -> Vec<f64> {
    (0..robots).map(|i| 1.0 + i as f64).collect()
}

/// One table's decision latency.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub(crate) struct LookupCase {
    /// `3x200`: robots × cells per robot.
    pub table: String,
    /// Joint states.
    pub states: u64,
    /// Table bytes.
    pub bytes: u64,
    /// How states were drawn and how warm the caches were.
    pub access: String,
    /// Decisions at states with a strategy.
    pub decision: Latency,
    /// Sampled states without a strategy (timed, not counted).
    pub skipped_no_strategy: u64,
    /// Whether p99 < 1 µs.
    pub target_met: bool,
}

/// The lookup suite's figures.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub(crate) struct LookupResults {
    /// The target.
    pub target: String,
    /// Cost of the two clock reads around each decision (included in the figures).
    pub timer_overhead: Latency,
    /// Every table.
    pub cases: Vec<LookupCase>,
}

/// Runs the suite.
pub(crate) fn run(quick: bool) -> Result<LookupResults, BenchError> {
    let mut h = report::histogram();
    for _ in 0..100_000 {
        let t = Instant::now();
        let d = black_box(Instant::now()) - t;
        h.saturating_record((d.as_nanos() as u64).max(1));
    }
    let timer_overhead =
        Latency::from_histogram(&h).ok_or_else(|| BenchError::input("timer overhead", "no samples"))?;
    let samples = if quick { 20_000 } else { 200_000 };
    let mut cases = vec![measure(3, 25, samples, false, quick)?];
    let large = if quick { 100 } else { 200 };
    cases.push(measure(3, large, samples, true, quick)?);
    cases.push(measure_coordinated(samples, quick)?);
    Ok(LookupResults {
        target: "decision p99 < 1 µs (coordinated table: < 2 µs)".into(),
        timer_overhead,
        cases,
    })
}

/// Times `samples` decisions on the `robots × cells` table; `cold`: distinct
/// states after flushing the caches, else random states, repeated.
fn measure(
    robots: usize,
    cells: u32,
    samples: usize,
    cold: bool,
    quick: bool,
) -> Result<LookupCase, BenchError> {
    let label = format!("{robots}x{cells}");
    let bytes = synthetic_table(robots, cells)?;
    let layout = TableLayout::parse(&bytes).map_err(|e| BenchError::input(&label, e))?;
    let per_robot: Vec<u32> = layout.meta().robots.iter().map(|r| r.cells).collect();
    let weights = bench_weights(robots);
    let mut rng = SplitMix64::new(0x5EED ^ cells as u64);
    let mut states: Vec<u32> = Vec::with_capacity(samples * robots);
    if cold {
        let mut seen = std::collections::HashSet::with_capacity(samples);
        while seen.len() < samples {
            let c: Vec<u32> = per_robot.iter().map(|&n| rng.below(n as u64) as u32).collect();
            if seen.insert(c.clone()) {
                states.extend_from_slice(&c);
            }
        }
        drop(seen);
        flush_caches(if quick { 64 << 20 } else { 1 << 30 });
    } else {
        for _ in 0..samples {
            states.extend(per_robot.iter().map(|&n| rng.below(n as u64) as u32));
        }
        // Warm up: one pass over the states.
        for (k, c) in states.chunks_exact(robots).enumerate() {
            let _ = black_box(decide(&layout, &bytes, c, &weights, k % robots));
        }
    }
    let (decision, skipped) = time_decisions(&layout, &bytes, &states, &weights, &label)?;
    let access = if cold {
        format!(
            "{samples} distinct random states, caches flushed first ({} scratch)",
            fmt_bytes(if quick { 64 << 20 } else { 1 << 30 })
        )
    } else {
        format!("{samples} random states, table in cache")
    };
    eprintln!(
        "paracord bench lookup: {label} ({}): p50 {} p99 {}",
        if cold { "cold" } else { "hot" },
        fmt_ns(decision.p50_ns as f64),
        fmt_ns(decision.p99_ns as f64)
    );
    Ok(LookupCase {
        table: label,
        states: layout.meta().states,
        bytes: bytes.len() as u64,
        access,
        target_met: decision.p99_ns < 1_000,
        decision,
        skipped_no_strategy: skipped,
    })
}

/// Times one decision per joint state of `states` (the robots' cells, one
/// state after another; robot k mod N decides the k-th): the latencies of
/// those with a strategy, and how many had none.
fn time_decisions(
    layout: &TableLayout,
    bytes: &[u8],
    states: &[u32],
    weights: &[f64],
    label: &str,
) -> Result<(Latency, u64), BenchError> {
    let robots = layout.meta().robots.len();
    let mut h = report::histogram();
    let mut skipped = 0;
    for (k, c) in states.chunks_exact(robots).enumerate() {
        let t = Instant::now();
        let r = black_box(decide(
            black_box(layout),
            black_box(bytes),
            black_box(c),
            weights,
            k % robots,
        ));
        let d = t.elapsed();
        match r {
            Ok(Some(_)) => h.saturating_record((d.as_nanos() as u64).max(1)),
            Ok(None) => skipped += 1,
            Err(e) => return Err(BenchError::input(format!("table {label}, cells {c:?}"), e)),
        }
    }
    let decision = Latency::from_histogram(&h)
        .ok_or_else(|| BenchError::input(label, "no sampled state had a strategy"))?;
    Ok((decision, skipped))
}

/// Times `samples` decisions on the coordinated table of
/// [`crate::model::synthetic::crossing_grid`] (12 robots in one component,
/// cut into groups of 3): distinct random joint states of the super-robots'
/// plans, given as the robots' cells, after flushing the caches. The
/// decision there adds finding each super-robot's boundary from its robots'
/// cells (a binary search) to an exact table's.
fn measure_coordinated(samples: usize, quick: bool) -> Result<LookupCase, BenchError> {
    let file = crate::model::synthetic::crossing_grid(6);
    let label = "coordinated grid".to_string();
    let scenario = crate::model::synthetic::validated(&file).map_err(|e| BenchError::input(&label, e))?;
    let weights = scenario.weights.clone();
    let bytes = build::groups::fleet_bytes(&scenario, BuildOptions::default(), None, &Silent)
        .map_err(|e| BenchError::input(&label, e))?;
    let layout = TableLayout::parse(&bytes).map_err(|e| BenchError::input(&label, e))?;
    let view = layout.view(&bytes).map_err(|e| BenchError::input(&label, e))?;
    let robots = view.meta().robots.len();
    let units = view.unit_plans().map_or(0, |u| u.len());
    let label = format!("{label} ({robots} robots, {units} super-robots)");
    let states_n = view.states();
    let mut rng = SplitMix64::new(0xC00D);
    let mut seen = std::collections::HashSet::with_capacity(samples);
    let mut cells: Vec<u32> = Vec::with_capacity(samples.min(states_n as usize) * robots);
    while seen.len() < samples.min(states_n as usize / 2) {
        let s = rng.below(states_n);
        if seen.insert(s) {
            cells.extend(view.cells(s));
        }
    }
    drop(seen);
    let scratch = if quick { 64 << 20 } else { 1 << 30 };
    flush_caches(scratch);
    let (decision, skipped) = time_decisions(&layout, &bytes, &cells, &weights, &label)?;
    eprintln!(
        "paracord bench lookup: {label} (cold): p50 {} p99 {}",
        fmt_ns(decision.p50_ns as f64),
        fmt_ns(decision.p99_ns as f64)
    );
    Ok(LookupCase {
        table: label,
        states: states_n,
        bytes: bytes.len() as u64,
        access: format!(
            "{} distinct random states of the plans, caches flushed first ({} scratch)",
            decision.count + skipped,
            fmt_bytes(scratch as u64)
        ),
        target_met: decision.p99_ns < 2_000,
        decision,
        skipped_no_strategy: skipped,
    })
}

/// Evicts the caches by writing and reading `bytes` of scratch memory.
fn flush_caches(bytes: usize) {
    let mut scratch = vec![0u64; bytes / 8];
    for (i, x) in scratch.iter_mut().enumerate() {
        *x = i as u64;
    }
    black_box(scratch.iter().fold(0u64, |a, &x| a.wrapping_add(x)));
}

impl LookupResults {
    /// The suite's Markdown section.
    pub(crate) fn to_markdown(&self) -> String {
        let mut s = String::from("## Lookup: the executor's decision (cells → command)\n\n");
        s.push_str(&format!(
            "Target: {}. Clock reads around each decision cost p50 {} (included).\n\n",
            self.target,
            fmt_ns(self.timer_overhead.p50_ns as f64)
        ));
        s.push_str("| table | states | bytes | access | decisions | p50 | p99 | p99.9 | max | target |\n");
        s.push_str("|---|---|---|---|---|---|---|---|---|---|\n");
        for c in &self.cases {
            s.push_str(&format!(
                "| {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |\n",
                c.table,
                c.states,
                fmt_bytes(c.bytes),
                c.access,
                c.decision.count,
                fmt_ns(c.decision.p50_ns as f64),
                fmt_ns(c.decision.p99_ns as f64),
                fmt_ns(c.decision.p99_9_ns as f64),
                fmt_ns(c.decision.max_ns as f64),
                if c.target_met { "met" } else { "missed" }
            ));
        }
        s.push('\n');
        s
    }

    /// p50, p99 and p99.9 per table.
    pub(crate) fn svg(&self) -> String {
        let groups: Vec<(String, Vec<(String, f64)>)> = self
            .cases
            .iter()
            .map(|c| {
                (
                    format!("{} {}", c.table, fmt_bytes(c.bytes)),
                    vec![
                        ("p50".to_string(), c.decision.p50_ns as f64),
                        ("p99".to_string(), c.decision.p99_ns as f64),
                        ("p99.9".to_string(), c.decision.p99_9_ns as f64),
                    ],
                )
            })
            .collect();
        report::bars_svg("Executor decision latency", "per decision", &groups)
    }
}
