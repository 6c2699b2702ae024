//! The run-trace format: what `paracord demo --trace RUN` records and
//! `paracord replay --trace RUN` animates.
//!
//! # The trace file (`--trace RUN`)
//!
//! JSON, version 1:
//!
//! ```json
//! {
//!   "format": "paracord-trace",
//!   "version": 1,
//!   "scenario": "demo-three-crossing",
//!   "scenario_hash": "0123456789abcdef",
//!   "dt": 0.5,
//!   "robots": [
//!     { "name": "a", "poses": [ { "t": 0.0, "x": -5.0, "y": 0.0, "theta": 0.0 },
//!                               { "t": 0.02, "x": -4.98, "y": 0.0, "theta": 0.0 } ] }
//!   ],
//!   "stages": [
//!     { "stage": 1, "t_start": 0.001, "t_end": 0.52,
//!       "decisions": ["move", "halt", "move"], "held": ["b"] }
//!   ]
//! }
//! ```
//!
//! - `robots`: the table's robots, same names, same order; `poses` are the
//!   positions the trackers reported, `t` in seconds from the start of the
//!   run, in non-decreasing order (at least one per robot).
//! - `stages`: numbered 1, 2, .. in order; `t_start` is when the first
//!   command of the stage was sent, `t_end` when the last robot reported the
//!   stage done; `decisions` has one entry per robot, in robot order:
//!   `move`, `halt` or `none` (no command recorded); `held` names the robots
//!   told to halt before reaching their goal.
//! - `scenario_hash` (optional) is the table's scenario hash in 16 hex
//!   digits; when present it must match the table being replayed on.
//! - Roadmap runs use the same format: poses are the recorded `x`, `y`,
//!   `theta` (the trackers' arc lengths along the current edge are not
//!   needed), and a robot halted anywhere but at its goal cell is held.

use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::fleet::ipc::command_kind;
use crate::fleet::report::Recording;
use crate::table::TableMeta;

/// `format` of every trace file.
pub const TRACE_FORMAT: &str = "paracord-trace";
/// The trace version this build reads and writes.
pub const TRACE_VERSION: u32 = 1;
/// A run of the fleet: where every robot was when, and what each stage decided.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Trace {
    /// Always [`TRACE_FORMAT`].
    pub format: String,
    /// Always [`TRACE_VERSION`].
    pub version: u32,
    /// Scenario name.
    pub scenario: String,
    /// Scenario hash of the table the run used, 16 hex digits.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub scenario_hash: Option<String>,
    /// Seconds per stage.
    pub dt: f64,
    /// Per robot, in table order.
    pub robots: Vec<TraceRobot>,
    /// Per stage, in order from stage 1.
    pub stages: Vec<TraceStage>,
}

/// One robot's reported positions.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TraceRobot {
    /// Robot name, as in the table.
    pub name: String,
    /// Positions in time order.
    pub poses: Vec<TracePose>,
}

/// A robot's position at one instant.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TracePose {
    /// Seconds from the start of the run.
    pub t: f64,
    /// Metres.
    pub x: f64,
    /// Metres.
    pub y: f64,
    /// Radians.
    pub theta: f64,
}

/// What one stage decided.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TraceStage {
    /// Stage number (1 = the first).
    pub stage: u64,
    /// Seconds from the start of the run when the stage was commanded.
    pub t_start: f64,
    /// Seconds from the start of the run when every robot had finished it.
    pub t_end: f64,
    /// Per robot, in table order.
    pub decisions: Vec<Decision>,
    /// Robots told to halt before reaching their goal.
    pub held: Vec<String>,
}

/// One robot's command for one stage.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Decision {
    /// Move to another cell (the next one on a fixed path, a neighbouring
    /// one along an edge on a roadmap).
    Move,
    /// Stay at the current cell.
    Halt,
    /// No command was recorded.
    None,
}

/// Why a trace file cannot be replayed.
#[derive(Debug, thiserror::Error)]
pub enum TraceError {
    /// The file could not be read.
    #[error("cannot read: {0}")]
    Read(std::io::Error),
    /// Not JSON of the trace format.
    #[error("{path}: {message}")]
    Parse {
        /// Where in the document.
        path: String,
        /// What the parser said.
        message: String,
    },
    /// A value the format does not allow.
    #[error("{path}: {message}")]
    Invalid {
        /// Where in the document, e.g. `robots[1].poses[3].t`.
        path: String,
        /// What is wrong.
        message: String,
    },
    /// Recorded with other robots than the table has.
    #[error("robots {trace:?} do not match the table's {table:?}")]
    Robots {
        /// Names in the trace.
        trace: Vec<String>,
        /// Names in the table.
        table: Vec<String>,
    },
    /// Recorded on another scenario.
    #[error("recorded on scenario {trace:?} (hash {trace_hash}), but the table is built from {table:?} (hash {table_hash})")]
    Scenario {
        /// Scenario in the trace.
        trace: String,
        /// Its hash.
        trace_hash: String,
        /// Scenario of the table.
        table: String,
        /// Its hash.
        table_hash: String,
    },
}

fn invalid(path: String, message: impl Into<String>) -> TraceError {
    TraceError::Invalid {
        path,
        message: message.into(),
    }
}

impl Trace {
    /// Reads and checks a trace file against the table it is replayed on.
    pub fn load(file: &Path, meta: &TableMeta) -> Result<Trace, TraceError> {
        let text = std::fs::read_to_string(file).map_err(TraceError::Read)?;
        Trace::parse(&text, meta)
    }

    /// Parses and checks trace JSON against the table it is replayed on.
    pub(crate) fn parse(text: &str, meta: &TableMeta) -> Result<Trace, TraceError> {
        let de = &mut serde_json::Deserializer::from_str(text);
        let trace: Trace = serde_path_to_error::deserialize(de).map_err(|e| TraceError::Parse {
            path: match e.path().to_string() {
                p if p == "." => "trace".to_string(),
                p => p,
            },
            message: e.inner().to_string(),
        })?;
        trace.check(meta)?;
        Ok(trace)
    }

    /// Checks every rule of the format, and that the trace fits `meta`.
    pub fn check(&self, meta: &TableMeta) -> Result<(), TraceError> {
        if self.format != TRACE_FORMAT {
            return Err(invalid(
                "format".into(),
                format!("must be {TRACE_FORMAT:?}, got {:?}", self.format),
            ));
        }
        if self.version != TRACE_VERSION {
            return Err(invalid(
                "version".into(),
                format!(
                    "this paracord reads version {TRACE_VERSION}, got {}",
                    self.version
                ),
            ));
        }
        let table_hash = format!("{:016x}", meta.scenario_hash);
        if let Some(h) = &self.scenario_hash {
            if !h.eq_ignore_ascii_case(&table_hash) {
                return Err(TraceError::Scenario {
                    trace: self.scenario.clone(),
                    trace_hash: h.clone(),
                    table: meta.scenario.clone(),
                    table_hash,
                });
            }
        }
        if !(self.dt.is_finite() && self.dt > 0.0) {
            return Err(invalid("dt".into(), format!("must be > 0, got {}", self.dt)));
        }
        let names: Vec<String> = self.robots.iter().map(|r| r.name.clone()).collect();
        let table: Vec<String> = meta.robots.iter().map(|r| r.name.clone()).collect();
        if names != table {
            return Err(TraceError::Robots { trace: names, table });
        }
        for (i, r) in self.robots.iter().enumerate() {
            if r.poses.is_empty() {
                return Err(invalid(format!("robots[{i}].poses"), "needs at least one pose"));
            }
            let mut prev = f64::NEG_INFINITY;
            for (k, p) in r.poses.iter().enumerate() {
                for (field, v) in [("t", p.t), ("x", p.x), ("y", p.y), ("theta", p.theta)] {
                    if !v.is_finite() {
                        return Err(invalid(
                            format!("robots[{i}].poses[{k}].{field}"),
                            format!("must be a finite number, got {v}"),
                        ));
                    }
                }
                if p.t < prev {
                    return Err(invalid(
                        format!("robots[{i}].poses[{k}].t"),
                        format!("{} s is earlier than the pose before it ({prev} s)", p.t),
                    ));
                }
                prev = p.t;
            }
        }
        for (k, s) in self.stages.iter().enumerate() {
            let at = |f: &str| format!("stages[{k}].{f}");
            if s.stage != k as u64 + 1 {
                return Err(invalid(
                    at("stage"),
                    format!("expected {}, got {}", k + 1, s.stage),
                ));
            }
            if !(s.t_start.is_finite() && s.t_end.is_finite()) {
                return Err(invalid(at("t_start"), "times must be finite numbers"));
            }
            if s.t_end < s.t_start {
                return Err(invalid(
                    at("t_end"),
                    format!("{} s is before t_start {} s", s.t_end, s.t_start),
                ));
            }
            if s.decisions.len() != table.len() {
                return Err(invalid(
                    at("decisions"),
                    format!("needs one per robot ({}), got {}", table.len(), s.decisions.len()),
                ));
            }
            for (h, name) in s.held.iter().enumerate() {
                if !table.contains(name) {
                    return Err(invalid(
                        format!("stages[{k}].held[{h}]"),
                        format!("no robot named {name:?} (robots: {})", table.join(", ")),
                    ));
                }
            }
        }
        Ok(())
    }

    /// Writes the trace as JSON.
    pub fn write(&self, file: &Path) -> std::io::Result<()> {
        let text = serde_json::to_string_pretty(self).map_err(std::io::Error::other)?;
        std::fs::write(file, text + "\n")
    }

    /// The trace of a recorded run of the executive on the table described by
    /// `meta`: poses from the trackers' progress reports and pose telemetry,
    /// stages from the executors' commands and the progress reports that
    /// ended them. Times are seconds from `rec.start_ns`. Each robot's goal
    /// cell (to tell waiting from resting) is its last cell on a fixed path;
    /// on a roadmap, where the table's meta does not say, the cell it last
    /// reported ([`Trace::from_recording_to`] takes the goals instead).
    pub fn from_recording(meta: &TableMeta, rec: &Recording) -> Trace {
        let goals: Vec<u32> = (0..meta.robots.len() as u32)
            .map(|i| match meta.problem {
                crate::table::ProblemKind::FixedPaths => meta.robots[i as usize].cells - 1,
                crate::table::ProblemKind::Roadmaps => rec
                    .progress
                    .iter()
                    .filter(|p| p.robot == i)
                    .max_by_key(|p| (p.stage_done, p.sent_ns))
                    .map_or(u32::MAX, |p| p.cell),
            })
            .collect();
        Trace::from_recording_to(meta, &goals, rec)
    }

    /// [`Trace::from_recording`] with every robot's goal cell given
    /// (`TableView::goal_cell`): a robot told to halt anywhere else is held.
    pub fn from_recording_to(meta: &TableMeta, goals: &[u32], rec: &Recording) -> Trace {
        let n = meta.robots.len();
        let secs = |ns: u64| ns.saturating_sub(rec.start_ns) as f64 / 1e9;
        let mut poses: Vec<Vec<TracePose>> = vec![Vec::new(); n];
        for p in &rec.progress {
            if let Some(v) = poses.get_mut(p.robot as usize) {
                v.push(TracePose {
                    t: secs(p.sent_ns),
                    x: p.x,
                    y: p.y,
                    theta: p.theta,
                });
            }
        }
        for p in &rec.poses {
            if let Some(v) = poses.get_mut(p.robot as usize) {
                v.push(TracePose {
                    t: secs(p.t_ns),
                    x: p.x,
                    y: p.y,
                    theta: p.theta,
                });
            }
        }
        let robots = meta
            .robots
            .iter()
            .zip(poses)
            .map(|(r, mut v)| {
                v.retain(|p| [p.t, p.x, p.y, p.theta].iter().all(|x| x.is_finite()));
                v.sort_by(|a, b| a.t.total_cmp(&b.t));
                if v.is_empty() {
                    let p = r.path.first().copied().unwrap_or([0.0; 3]);
                    v.push(TracePose {
                        t: 0.0,
                        x: p[0],
                        y: p[1],
                        theta: p[2],
                    });
                }
                TraceRobot {
                    name: r.name.clone(),
                    poses: v,
                }
            })
            .collect();
        let last_stage = rec.commands.iter().map(|c| c.stage).max().unwrap_or(0);
        let mut stages = Vec::new();
        for st in 1..=last_stage {
            let mut decisions = vec![Decision::None; n];
            let mut held = Vec::new();
            let mut t_start = f64::INFINITY;
            for c in rec.commands.iter().filter(|c| c.stage == st) {
                let i = c.robot as usize;
                if i >= n {
                    continue;
                }
                t_start = t_start.min(secs(c.sent_ns));
                decisions[i] = if c.kind == command_kind::MOVE {
                    Decision::Move
                } else {
                    Decision::Halt
                };
                let name = &meta.robots[i].name;
                let goal = goals.get(i).copied().unwrap_or(meta.robots[i].cells - 1);
                let waits = c.kind == command_kind::HALT && c.from_cell != goal;
                if waits && !held.contains(name) {
                    held.push(name.clone());
                } else if !waits {
                    held.retain(|h| h != name);
                }
            }
            if !t_start.is_finite() {
                t_start = stages.last().map(|s: &TraceStage| s.t_end).unwrap_or(0.0);
            }
            let t_end = rec
                .progress
                .iter()
                .filter(|p| p.stage_done == st)
                .map(|p| secs(p.sent_ns))
                .fold(t_start, f64::max);
            stages.push(TraceStage {
                stage: st,
                t_start,
                t_end,
                decisions,
                held,
            });
        }
        Trace {
            format: TRACE_FORMAT.to_string(),
            version: TRACE_VERSION,
            scenario: meta.scenario.clone(),
            scenario_hash: Some(format!("{:016x}", meta.scenario_hash)),
            dt: meta.dt,
            robots,
            stages,
        }
    }
}
