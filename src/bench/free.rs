//! Free motion: the whole table build (lattices, pairwise motion tables, the
//! DP) for robots on open square workspaces, the Pareto table next to the
//! weighted navigation function on the same lattices.
//!
//! Inputs are generated here, not read from files: an open `n`×`n` workspace
//! (no obstacles), lattice spacing 1 (speed 1, `dt` 1, so `n`×`n` cells per
//! robot), discs of radius 0.3 on `grid4`, `loss: time_away`, the
//! `delay_robust` collision model (the one the bundled free-motion scenarios
//! use and a fleet under delays needs). Robot `i` starts in corner `i`
//! (bottom-left, top-right, bottom-right, top-left) and goes to the opposite
//! corner, with a goal radius of 0.1 so every goal set is one cell. The
//! navigation function is built for weights 1, 2, … (one per robot).
//!
//! Sizes: the targets (Pareto table, 2 robots on 32×32 < 2 s and 3
//! robots on 16×16 < 60 s; navigation function, 2 robots on 64×64 < 10 s),
//! each next to the other kind on the same lattices. The navigation function
//! of 3 robots on 32×32 (1.07 G joint states, about 10 GB of memory, tens of
//! minutes) runs only with `--huge`; the Pareto table there does not fit in
//! memory and is listed as skipped. `--quick` uses 16×16 and 32×32 for 2
//! robots and 8×8 for 3.

use serde::{Deserialize, Serialize};

use super::report::{fmt_bytes, fmt_ns};
use super::roadmap::{peak_rss, reset_peak_rss};
use super::BenchError;
use crate::build::{self, BuildOptions, Solved};
use crate::progress::Silent;
use crate::table;

/// Which table a case builds.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub(crate) enum FreeKind {
    /// The complete sets of minimal strategies (label-setting DP).
    Pareto,
    /// The weighted navigation function (Dial's algorithm), 6 bytes per state.
    Navigation,
}

impl FreeKind {
    fn label(self) -> &'static str {
        match self {
            FreeKind::Pareto => "Pareto table",
            FreeKind::Navigation => "navigation function",
        }
    }
}

/// One build.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub(crate) struct FreeCase {
    /// Which table.
    pub kind: FreeKind,
    /// Side of the square workspace, metres (= cells along a side).
    pub side: u32,
    /// Robots.
    pub robots: usize,
    /// Cells per robot.
    pub cells: Vec<u32>,
    /// Joint states (the product of the cells).
    pub states: u64,
    /// Joint states whose robots are clear of each other.
    pub valid_states: u64,
    /// Entries (minimal strategies summed over states; navigation function:
    /// states with a strategy).
    pub entries: u64,
    /// Weights of the navigation function (empty for the Pareto table).
    pub weights: Vec<u32>,
    /// Builds timed (the median is reported).
    pub runs: usize,
    /// Pairwise motion tables (all cores), seconds (median).
    pub pairwise_s: f64,
    /// The DP (one thread), seconds (median).
    pub dp_s: f64,
    /// Joint states per second of the DP.
    pub dp_states_per_s: f64,
    /// Joint states per second of pairwise tables + DP.
    pub build_states_per_s: f64,
    /// Bytes of the table as written.
    pub table_bytes: u64,
    /// Table bytes per joint state.
    pub bytes_per_state: f64,
    /// Peak resident memory of this process over one build, bytes (Linux
    /// VmHWM, reset before each build; the largest of the runs).
    pub peak_rss_bytes: Option<u64>,
    /// The target for pairwise + DP, seconds.
    pub target_s: Option<f64>,
    /// The memory target for the peak, bytes.
    pub target_bytes: Option<u64>,
    /// Whether the median build (and the peak, if targeted) met the targets.
    pub target_met: Option<bool>,
}

/// A case not run, and why.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub(crate) struct FreeSkipped {
    /// Which table.
    pub kind: FreeKind,
    /// Side of the square workspace.
    pub side: u32,
    /// Robots.
    pub robots: usize,
    /// Joint states.
    pub states: u64,
    /// Why it did not run (and how to run it, if it can).
    pub reason: String,
}

/// The suite's figures.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub(crate) struct FreeResults {
    /// The collision model of every case.
    pub collision_model: String,
    /// Every build.
    pub cases: Vec<FreeCase>,
    /// Cases not run.
    pub skipped: Vec<FreeSkipped>,
}

/// Why the Pareto table of 3 robots on 32×32 is not built.
const PARETO_32X3_SKIPPED: &str = "does not fit: at 16 to 21 bytes per joint state (measured on 2 robots on \
    64×64 and 3 on 16×16) the table alone would take 17 to 23 GB, and the DP holds more while it runs";

/// One case to run.
struct Spec {
    kind: FreeKind,
    side: u32,
    robots: usize,
    runs: usize,
    target_s: Option<f64>,
    target_bytes: Option<u64>,
}

/// The scenario JSON of `robots` robots on an open `side`×`side` workspace.
fn scenario_json(kind: FreeKind, side: u32, robots: usize) -> String {
    let n = side as f64;
    let (lo, hi) = (0.5, n - 0.5);
    let corners = [(lo, lo), (hi, hi), (hi, lo), (lo, hi)];
    let opposite = [(hi, hi), (lo, lo), (lo, hi), (hi, lo)];
    let robots: Vec<serde_json::Value> = (0..robots)
        .map(|i| {
            serde_json::json!({
                "name": format!("r{i}"),
                "shape": { "disc": { "radius": 0.3 } },
                "speed": 1.0,
                "start": [corners[i].0, corners[i].1],
                "goal": { "center": [opposite[i].0, opposite[i].1], "radius": 0.1 },
            })
        })
        .collect();
    let mut s = serde_json::json!({
        "name": format!("open-{side}x{side}-{}", robots.len()),
        "dt": 1.0,
        "collision_model": "delay_robust",
        "loss": "time_away",
        "lattice": "grid4",
        "workspace": { "bounds": [[0.0, 0.0], [n, n]], "obstacles": [] },
        "robots": robots,
    });
    if kind == FreeKind::Navigation {
        let weights: Vec<u32> = (1..=robots.len() as u32).collect();
        s["objective"] = serde_json::json!({ "weights": weights });
    }
    s.to_string()
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[(v.len() - 1) / 2]
}

/// A writer that only counts: the table's length without a copy of it.
#[derive(Default)]
struct Counter {
    pos: u64,
    len: u64,
}

impl std::io::Write for Counter {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        self.pos += buf.len() as u64;
        self.len = self.len.max(self.pos);
        Ok(buf.len())
    }
    fn flush(&mut self) -> std::io::Result<()> {
        Ok(())
    }
}

impl std::io::Seek for Counter {
    fn seek(&mut self, to: std::io::SeekFrom) -> std::io::Result<u64> {
        let base = |b: u64, d: i64| {
            b.checked_add_signed(d)
                .ok_or_else(|| std::io::Error::other("seek before the start"))
        };
        self.pos = match to {
            std::io::SeekFrom::Start(p) => p,
            std::io::SeekFrom::Current(d) => base(self.pos, d)?,
            std::io::SeekFrom::End(d) => base(self.len, d)?,
        };
        Ok(self.pos)
    }
}

fn states_of(side: u32, robots: usize) -> u64 {
    (side as u64 * side as u64).pow(robots as u32)
}

/// Runs the suite; `huge` adds the navigation function of 3 robots on 32×32.
pub(crate) fn run(quick: bool, huge: bool) -> Result<FreeResults, BenchError> {
    use FreeKind::{Navigation, Pareto};
    let spec = |kind, side, robots, runs, target_s| Spec {
        kind,
        side,
        robots,
        runs,
        target_s,
        target_bytes: None,
    };
    let mut specs = if quick {
        vec![
            spec(Pareto, 16, 2, 1, None),
            spec(Navigation, 16, 2, 1, None),
            spec(Pareto, 8, 3, 1, None),
            spec(Navigation, 8, 3, 1, None),
            spec(Navigation, 32, 2, 1, None),
            spec(Pareto, 32, 2, 1, None),
        ]
    } else {
        vec![
            spec(Pareto, 32, 2, 3, Some(2.0)),
            spec(Navigation, 32, 2, 3, None),
            spec(Pareto, 16, 3, 3, Some(60.0)),
            spec(Navigation, 16, 3, 3, None),
            spec(Navigation, 64, 2, 3, Some(10.0)),
            spec(Pareto, 64, 2, 3, None),
        ]
    };
    let mut skipped = vec![FreeSkipped {
        kind: Pareto,
        side: 32,
        robots: 3,
        states: states_of(32, 3),
        reason: PARETO_32X3_SKIPPED.into(),
    }];
    if huge {
        specs.push(Spec {
            target_bytes: Some(8 << 30),
            ..spec(Navigation, 32, 3, 1, None)
        });
    } else {
        skipped.push(FreeSkipped {
            kind: Navigation,
            side: 32,
            robots: 3,
            states: states_of(32, 3),
            reason: "about 10 GB of memory and tens of minutes: run `paracord bench free --huge`".into(),
        });
    }
    let mut cases = Vec::new();
    for s in specs {
        let name = format!("{} {}×{}, {} robots", s.kind.label(), s.side, s.side, s.robots);
        let scenario = crate::model::scenario::parse(&name, &scenario_json(s.kind, s.side, s.robots))
            .map_err(|e| BenchError::input(&name, e))?;
        let (mut pairwise, mut dp, mut peak) = (Vec::new(), Vec::new(), None::<u64>);
        let mut last = None;
        for _ in 0..s.runs {
            // The previous build is dropped first: one table in memory at a time.
            drop(last.take());
            reset_peak_rss();
            let built = build::build(&scenario, BuildOptions { threads: 0 }, &Silent)
                .map_err(|e| BenchError::input(&name, e))?;
            peak = match (peak, peak_rss()) {
                (Some(a), Some(b)) => Some(a.max(b)),
                (a, b) => a.or(b),
            };
            pairwise.push(built.cspace_seconds);
            dp.push(built.solve_seconds);
            last = Some(built);
        }
        let Some(built) = last else { continue };
        let weights = match &built.solution {
            Solved::Navigation(n) => n.weights.clone(),
            Solved::Strategies(_) => Vec::new(),
        };
        let table_bytes = table::write(Counter::default(), built.parts())
            .map_err(|e| BenchError::input(&name, format!("writing the table: {e}")))?;
        let states = built.meta.states;
        let (pairwise_s, dp_s) = (median(pairwise), median(dp));
        let target_met = match (s.target_s, s.target_bytes) {
            (None, None) => None,
            (t, b) => Some(
                t.is_none_or(|t| pairwise_s + dp_s < t) && b.is_none_or(|b| peak.is_some_and(|p| p <= b)),
            ),
        };
        let case = FreeCase {
            kind: s.kind,
            side: s.side,
            robots: s.robots,
            cells: built.solution.cells().to_vec(),
            states,
            valid_states: built.solution.valid_states(),
            entries: built.solution.entries(),
            weights,
            runs: s.runs,
            pairwise_s,
            dp_s,
            dp_states_per_s: states as f64 / dp_s,
            build_states_per_s: states as f64 / (pairwise_s + dp_s),
            table_bytes,
            bytes_per_state: table_bytes as f64 / states as f64,
            peak_rss_bytes: peak,
            target_s: s.target_s,
            target_bytes: s.target_bytes,
            target_met,
        };
        drop(built);
        eprintln!(
            "paracord bench free: {name}: {states} states, pairwise {:.3} s, DP {:.3} s, {:.2} bytes/state, peak {}",
            case.pairwise_s,
            case.dp_s,
            case.bytes_per_state,
            case.peak_rss_bytes.map_or("-".into(), fmt_bytes)
        );
        cases.push(case);
    }
    Ok(FreeResults {
        collision_model: "delay_robust".into(),
        cases,
        skipped,
    })
}

impl FreeResults {
    /// The suite's Markdown section.
    pub(crate) fn to_markdown(&self) -> String {
        let mut s = String::from("## Free motion: Pareto table and navigation function on open lattices\n\n");
        s.push_str(&format!(
            "Open square workspaces, one cell per square metre (speed 1, dt 1), discs r 0.3 on grid4, \
             corner to opposite corner, `time_away`, `{}`; navigation weights 1, 2, …. Build = pairwise \
             motion tables (all cores) + DP (one thread), median of the runs; states/s = joint states per \
             second of the DP; peak = this process's resident high-water mark over one build.\n\n",
            self.collision_model
        ));
        s.push_str("| table | lattice | robots | joint states | runs | pairwise | DP | DP states/s | table | bytes/state | peak memory | target |\n");
        s.push_str("|---|---|---|---|---|---|---|---|---|---|---|---|\n");
        for c in &self.cases {
            let target = match (c.target_s, c.target_bytes, c.target_met) {
                (_, _, None) => "-".to_string(),
                (t, b, Some(met)) => {
                    let mut want = Vec::new();
                    if let Some(t) = t {
                        want.push(format!("< {}", fmt_ns(t * 1e9)));
                    }
                    if let Some(b) = b {
                        want.push(format!("≤ {} GiB", b >> 30));
                    }
                    format!("{}: {}", want.join(", "), if met { "met" } else { "MISSED" })
                }
            };
            s.push_str(&format!(
                "| {} | {}×{} | {} | {} | {} | {} | {} | {:.2} M | {} | {:.2} | {} | {} |\n",
                c.kind.label(),
                c.side,
                c.side,
                c.robots,
                c.states,
                c.runs,
                fmt_ns(c.pairwise_s * 1e9),
                fmt_ns(c.dp_s * 1e9),
                c.dp_states_per_s / 1e6,
                fmt_bytes(c.table_bytes),
                c.bytes_per_state,
                c.peak_rss_bytes.map_or("-".into(), fmt_bytes),
                target
            ));
        }
        s.push('\n');
        for k in &self.skipped {
            s.push_str(&format!(
                "Not run: {} {}×{}, {} robots ({} joint states): {}.\n",
                k.kind.label(),
                k.side,
                k.side,
                k.robots,
                k.states,
                k.reason
            ));
        }
        if !self.skipped.is_empty() {
            s.push('\n');
        }
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn generated_scenarios_parse_with_one_cell_goal_sets() {
        for kind in [FreeKind::Pareto, FreeKind::Navigation] {
            let sc = crate::model::scenario::parse("t", &scenario_json(kind, 4, 3)).unwrap();
            assert_eq!(sc.objective.is_some(), kind == FreeKind::Navigation);
            let built = build::build(&sc, BuildOptions { threads: 1 }, &Silent).unwrap();
            assert_eq!(built.solution.cells(), &[16, 16, 16]);
            assert_eq!(built.meta.states, states_of(4, 3));
            assert!(built
                .roadmap_space()
                .unwrap()
                .goal_sets
                .iter()
                .all(|g| g.len() == 1));
        }
    }

    #[test]
    fn the_counter_measures_what_to_bytes_writes() {
        let sc = crate::model::scenario::parse("t", &scenario_json(FreeKind::Navigation, 5, 2)).unwrap();
        let built = build::build(&sc, BuildOptions { threads: 1 }, &Silent).unwrap();
        let n = table::write(Counter::default(), built.parts()).unwrap();
        assert_eq!(n, table::to_bytes(built.parts()).len() as u64);
    }
}
