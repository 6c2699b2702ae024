//! `paracord soak`: fault-injected fleet runs in virtual time.
//!
//! Each run drives the real stage and motion machines
//! ([`ExecutorMachine`], [`TrackerMachine`]) and the real table lookups
//! through a simulated message layer, on a virtual clock that advances in
//! ticks of [`TICK_MS`] ms (no sleeping). The faults of a run are drawn from
//! its seed: trackers late on stages (0–3·dt), stalls long enough to trip the
//! silence deadline, messages delayed (reordering them) and duplicated,
//! executors crashed and restarted with their state lost (rebuilt from the
//! newest progress of every robot and the control history, as iceoryx2's
//! history gives them), trackers crashed at any moment and restarted where
//! their journal says the robot is (its last progress report) with the
//! command history's last command, weight changes for two stages ahead from random robots, and
//! a table hot swap to a new version.
//!
//! Checked on every run, on the simulated poses at every tick, with the run
//! report's clearance computation: no two bodies overlap deeper than
//! [`COLLISION_DEPTH`]; every robot reaches its goal; every stage's commands
//! from all executors are one joint action of one entry of the table at the
//! joint state they name (no executor commands a move the table does not
//! give, and all agree); the achieved losses equal those of the strategy
//! the table gives under the weights in force stage by stage (the planned
//! ones when no weights changed).
//!
//! `PARACORD_SOAK_TRACE=1` prints every command, note and progress report of
//! the runs on stderr (meant for one replayed run).
//!
//! A tracker crashed mid-stage resumes at the start cell of that stage (its
//! last report said it left it): the simulated robot steps back within the
//! stage's swept region, which the table checked, and does the stage again.

use std::collections::BTreeMap;
use std::path::PathBuf;
use std::time::{Duration, Instant};

use serde::Serialize;

use crate::build::{self, BuildOptions};
use crate::fleet::ipc::{
    command_kind, control_kind, progress_status, Command, Control, Progress, MAX_FLEET_ROBOTS, MAX_WEIGHTS,
};
use crate::fleet::motion::{Faults, Resume, TrackOutput, TrackerMachine};
use crate::fleet::report::COLLISION_DEPTH;
use crate::fleet::stage::{Clock, ExecOutput, ExecutorMachine};
use crate::model::geometry::{self, Shape};
use crate::model::scenario::{self, CollisionModel, LossConvention, Scenario, ScenarioError};
use crate::model::synthetic::SplitMix64;
use crate::progress::Silent;
use crate::table::{self, TableLoadError, TableLookupError, TableView};

/// Virtual milliseconds per tick: messages are delivered, machines stepped
/// and clearances sampled at this grain.
pub const TICK_MS: u64 = 5;

/// The bundled delay-robust scenarios the soak runs by default.
const BUNDLED: [(&str, &str); 4] = [
    (
        "scenarios/demo-three-crossing.json",
        include_str!("../../scenarios/demo-three-crossing.json"),
    ),
    (
        "scenarios/four-crossing.json",
        include_str!("../../scenarios/four-crossing.json"),
    ),
    (
        "scenarios/warehouse-four.json",
        include_str!("../../scenarios/warehouse-four.json"),
    ),
    (
        "tests/data/fleet/bay-swap.json",
        include_str!("../../tests/data/fleet/bay-swap.json"),
    ),
];

/// How a soak is run.
#[derive(Clone, Debug)]
pub struct SoakOptions {
    /// Number of runs, spread over the scenarios in turn.
    pub runs: u64,
    /// Run k uses seed `seed + k`.
    pub seed: u64,
    /// Scenario files (default: the bundled delay-robust ones).
    pub scenarios: Vec<PathBuf>,
    /// Build every scenario in this collision model instead of its own.
    pub model: Option<CollisionModel>,
    /// Threads running the runs (0 = all cores).
    pub threads: usize,
    /// Print progress on stderr.
    pub verbose: bool,
}

/// Why a soak could not run.
#[derive(Debug, thiserror::Error)]
pub enum SoakError {
    /// A scenario is unusable.
    #[error(transparent)]
    Scenario(#[from] ScenarioError),
    /// A table could not be built.
    #[error(transparent)]
    Solve(#[from] crate::solver::SolveError),
    /// A built table did not read back.
    #[error(transparent)]
    Table(#[from] TableLoadError),
    /// A table lookup failed.
    #[error(transparent)]
    Lookup(#[from] TableLookupError),
    /// `--runs 0`.
    #[error("--runs: must be at least 1, got 0")]
    NoRuns,
    /// More robots than the fleet messages carry.
    #[error("{scenario}: {robots} robots; fleet messages carry at most {MAX_FLEET_ROBOTS}")]
    TooManyRobots {
        /// Scenario.
        scenario: String,
        /// Its robots.
        robots: usize,
    },
    /// A scenario has no plan from its start.
    #[error("{0}: no collision-free plan from the start; nothing to soak")]
    NoPlan(String),
}

/// One run that broke a rule.
#[derive(Clone, Debug, Serialize, schemars::JsonSchema)]
pub struct Violation {
    /// The run's seed.
    pub seed: u64,
    /// Its scenario file.
    pub scenario: String,
    /// What went wrong.
    pub what: String,
    /// A command that replays exactly this run.
    pub replay: String,
}

/// Per scenario figures.
#[derive(Clone, Debug, Serialize, schemars::JsonSchema)]
pub struct ScenarioSoak {
    /// Scenario file.
    pub scenario: String,
    /// Collision model the table was built in.
    pub collision_model: CollisionModel,
    /// Runs on it.
    pub runs: u64,
    /// Runs where every robot reached its goal.
    pub arrived: u64,
    /// Runs with an overlap deeper than the touching tolerance.
    pub collisions: u64,
    /// Smallest clearance seen, metres.
    pub min_clearance: f64,
}

/// What a soak found.
#[derive(Clone, Debug, Serialize, schemars::JsonSchema)]
pub struct SoakReport {
    /// Runs made.
    pub runs: u64,
    /// Runs where every robot reached its goal.
    pub arrived: u64,
    /// Runs with an overlap deeper than the touching tolerance.
    pub collisions: u64,
    /// Faults injected, a count per kind.
    pub faults: BTreeMap<String, u64>,
    /// Smallest clearance seen over every run, metres (negative: overlap).
    pub min_clearance: f64,
    /// Virtual seconds simulated.
    pub virtual_seconds: f64,
    /// Wall seconds the soak took.
    pub seconds: f64,
    /// Per scenario.
    pub scenarios: Vec<ScenarioSoak>,
    /// Runs that broke a rule (collisions count here only on delay-robust tables).
    pub violations: Vec<Violation>,
}

impl SoakReport {
    /// 0 when no rule was broken, 1 otherwise.
    pub fn exit_code(&self) -> i32 {
        i32::from(!self.violations.is_empty())
    }

    /// The report as text.
    pub fn to_text(&self) -> String {
        use std::fmt::Write;
        let mut s = String::new();
        let _ = writeln!(
            s,
            "paracord soak: {} runs in {:.1} s ({:.0} virtual s)",
            self.runs, self.seconds, self.virtual_seconds
        );
        let _ = writeln!(s, "  scenario                                model         runs  arrived  collisions  min clearance");
        for sc in &self.scenarios {
            let _ = writeln!(
                s,
                "  {:<38}  {:<12}  {:>5}  {:>7}  {:>10}  {:>13}",
                sc.scenario,
                model_name(sc.collision_model),
                sc.runs,
                sc.arrived,
                sc.collisions,
                fmt_clearance(sc.min_clearance)
            );
        }
        let faults: Vec<String> = self.faults.iter().map(|(k, v)| format!("{k} {v}")).collect();
        let _ = writeln!(s, "  faults injected: {}", faults.join(", "));
        let _ = writeln!(
            s,
            "  arrived {} of {}, collisions {}, min clearance {}",
            self.arrived,
            self.runs,
            self.collisions,
            fmt_clearance(self.min_clearance)
        );
        if self
            .scenarios
            .iter()
            .any(|sc| sc.collision_model == CollisionModel::Synchronous && sc.collisions > 0)
        {
            let _ = writeln!(
                s,
                "  collisions on synchronous tables are reported, not counted as violations: late robots are what delay_robust is for"
            );
        }
        for v in self.violations.iter().take(10) {
            let _ = writeln!(
                s,
                "  VIOLATION seed {} ({}): {}\n    replay: {}",
                v.seed, v.scenario, v.what, v.replay
            );
        }
        if self.violations.len() > 10 {
            let _ = writeln!(s, "  ... and {} more violations", self.violations.len() - 10);
        }
        let _ = writeln!(
            s,
            "  result: {}",
            if self.violations.is_empty() {
                "no rule broken (exit 0)".to_string()
            } else {
                format!("{} runs broke a rule (exit 1)", self.violations.len())
            }
        );
        s
    }
}

/// A clearance for the text report: overlaps within the touching tolerance
/// read as touching rather than as a negative zero.
fn fmt_clearance(d: f64) -> String {
    if (-COLLISION_DEPTH..5e-5).contains(&d) {
        "0 (touching)".into()
    } else {
        format!("{d:.4} m")
    }
}

fn model_name(m: CollisionModel) -> &'static str {
    match m {
        CollisionModel::Synchronous => "synchronous",
        CollisionModel::DelayRobust => "delay_robust",
    }
}

/// One scenario, built once and shared by its runs.
struct Prepared {
    label: String,
    bytes: Vec<u8>,
    shapes: Vec<Shape>,
    model: CollisionModel,
}

fn prepare(label: &str, sc: Scenario, model: Option<CollisionModel>) -> Result<Prepared, SoakError> {
    let mut sc = sc;
    if let Some(m) = model {
        sc.collision_model = m;
    }
    if sc.robots.len() > MAX_FLEET_ROBOTS {
        return Err(SoakError::TooManyRobots {
            scenario: label.to_string(),
            robots: sc.robots.len(),
        });
    }
    let built = build::build(&sc, BuildOptions::default(), &Silent)?;
    let bytes = table::to_bytes(built.parts());
    let view = TableView::parse(&bytes)?;
    if table::select::select(&view, view.start_state(), &view.meta().weights)?.is_none() {
        return Err(SoakError::NoPlan(label.to_string()));
    }
    Ok(Prepared {
        label: label.to_string(),
        shapes: sc.robots.iter().map(|r| r.shape.clone()).collect(),
        model: sc.collision_model,
        bytes,
    })
}

/// Runs the soak.
pub fn run(opts: &SoakOptions) -> Result<SoakReport, SoakError> {
    if opts.runs == 0 {
        return Err(SoakError::NoRuns);
    }
    let started = Instant::now();
    let mut prepared = Vec::new();
    if opts.scenarios.is_empty() {
        for (label, text) in BUNDLED {
            prepared.push(prepare(label, scenario::parse(label, text)?, opts.model)?);
        }
    } else {
        for f in &opts.scenarios {
            prepared.push(prepare(&f.display().to_string(), scenario::load(f)?, opts.model)?);
        }
    }
    let threads = match opts.threads {
        0 => std::thread::available_parallelism().map_or(1, |n| n.get()),
        t => t,
    }
    .max(1);
    let next = std::sync::atomic::AtomicU64::new(0);
    let done = std::sync::atomic::AtomicU64::new(0);
    let mut outcomes: Vec<(u64, RunOutcome)> = std::thread::scope(|s| {
        let handles: Vec<_> = (0..threads)
            .map(|_| {
                s.spawn(|| {
                    let mut mine = Vec::new();
                    let views: Vec<TableView<'_>> = prepared
                        .iter()
                        .map(|p| TableView::parse(&p.bytes).expect("parsed once already"))
                        .collect();
                    loop {
                        let k = next.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
                        if k >= opts.runs {
                            break;
                        }
                        let which = (k % prepared.len() as u64) as usize;
                        let seed = opts.seed.wrapping_add(k);
                        mine.push((k, one_run(&views[which], &prepared[which], seed)));
                        let d = done.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1;
                        if opts.verbose && d.is_multiple_of(1000) {
                            eprintln!("paracord soak: {d} of {} runs", opts.runs);
                        }
                    }
                    mine
                })
            })
            .collect();
        handles
            .into_iter()
            .flat_map(|h| h.join().unwrap_or_default())
            .collect()
    });
    outcomes.sort_by_key(|(k, _)| *k);
    let mut report = SoakReport {
        runs: 0,
        arrived: 0,
        collisions: 0,
        faults: BTreeMap::new(),
        min_clearance: f64::INFINITY,
        virtual_seconds: 0.0,
        seconds: 0.0,
        scenarios: prepared
            .iter()
            .map(|p| ScenarioSoak {
                scenario: p.label.clone(),
                collision_model: p.model,
                runs: 0,
                arrived: 0,
                collisions: 0,
                min_clearance: f64::INFINITY,
            })
            .collect(),
        violations: Vec::new(),
    };
    for (k, o) in outcomes {
        let which = (k % prepared.len() as u64) as usize;
        let p = &prepared[which];
        let sc = &mut report.scenarios[which];
        report.runs += 1;
        sc.runs += 1;
        report.arrived += u64::from(o.arrived);
        sc.arrived += u64::from(o.arrived);
        report.collisions += u64::from(o.collided);
        sc.collisions += u64::from(o.collided);
        report.min_clearance = report.min_clearance.min(o.min_clearance);
        sc.min_clearance = sc.min_clearance.min(o.min_clearance);
        report.virtual_seconds += o.virtual_ms as f64 / 1000.0;
        for (kind, n) in o.faults.iter() {
            *report.faults.entry(kind.to_string()).or_default() += n;
        }
        let seed = opts.seed.wrapping_add(k);
        let mut problems = o.problems;
        if o.collided && p.model == CollisionModel::DelayRobust {
            problems.insert(0, format!("bodies overlap: clearance {:.6} m", o.min_clearance));
        }
        for what in problems {
            let model = match opts.model {
                Some(m) => format!(" --model {}", model_name(m)),
                None => String::new(),
            };
            report.violations.push(Violation {
                seed,
                scenario: p.label.clone(),
                what,
                replay: format!(
                    "paracord soak --runs 1 --seed {seed} --scenario {}{model}",
                    p.label
                ),
            });
        }
    }
    report.seconds = started.elapsed().as_secs_f64();
    Ok(report)
}

/// The fault kinds, in report order.
const FAULT_KINDS: [&str; 8] = [
    "tracker_late",
    "tracker_stall",
    "message_delayed",
    "message_duplicated",
    "executor_restart",
    "tracker_restart",
    "weight_change",
    "table_swap",
];

/// What one run did.
struct RunOutcome {
    arrived: bool,
    collided: bool,
    min_clearance: f64,
    virtual_ms: u64,
    faults: Vec<(&'static str, u64)>,
    problems: Vec<String>,
}

/// A message in flight.
enum Msg {
    /// To tracker `to`.
    Command { to: usize, cmd: Command },
    /// To executor `to`.
    Progress { to: usize, p: Progress },
    /// To executor `to` (boxed: a control message carries a 512-byte path).
    Control { to: usize, c: Box<Control> },
    /// A new table version on offer to executor `to`.
    Table { to: usize, version: u64 },
}

/// The simulated message layer: messages delivered at a tick, after a drawn delay.
struct Wire {
    queue: BTreeMap<(u64, u64), Msg>,
    seq: u64,
    max_delay_ticks: u64,
    dup_per_mille: u64,
    delayed: u64,
    duplicated: u64,
}

impl Wire {
    fn send(&mut self, rng: &mut SplitMix64, now_tick: u64, msg: Msg) {
        let delay = rng.below(self.max_delay_ticks + 1);
        self.delayed += u64::from(delay > 0);
        if rng.below(1000) < self.dup_per_mille {
            self.duplicated += 1;
            let again = match &msg {
                Msg::Command { to, cmd } => Msg::Command { to: *to, cmd: *cmd },
                Msg::Progress { to, p } => Msg::Progress { to: *to, p: *p },
                Msg::Control { to, c } => Msg::Control {
                    to: *to,
                    c: c.clone(),
                },
                Msg::Table { to, version } => Msg::Table {
                    to: *to,
                    version: *version,
                },
            };
            let d2 = rng.below(self.max_delay_ticks * 2 + 1);
            self.queue.insert((now_tick + 1 + d2, self.seq), again);
            self.seq += 1;
        }
        self.queue.insert((now_tick + 1 + delay, self.seq), msg);
        self.seq += 1;
    }
}

fn clock(tick: u64) -> Clock {
    let ms = tick * TICK_MS;
    Clock {
        mono: Duration::from_millis(ms),
        wall_ns: 1_700_000_000_000_000_000 + ms * 1_000_000,
    }
}

/// The losses of a sequence of joint states under the table's convention.
fn losses_of(path: &[Vec<u32>], goal: &[u32], loss: LossConvention) -> Vec<u32> {
    (0..goal.len())
        .map(|i| {
            let costed = |k: usize| !(path[k][i] == goal[i] && path[k + 1][i] == goal[i]);
            let stages = path.len().saturating_sub(1);
            match loss {
                LossConvention::TimeAway => (0..stages).filter(|&k| costed(k)).count() as u32,
                LossConvention::Arrival => (0..stages).rev().find(|&k| costed(k)).map_or(0, |k| k as u32 + 1),
            }
        })
        .collect()
}

/// Per robot, the weights sent in a weight change (1 to 5, whole numbers).
fn draw_weights(rng: &mut SplitMix64, n: usize) -> [f64; MAX_WEIGHTS] {
    let mut w = [1.0; MAX_WEIGHTS];
    for x in w.iter_mut().take(n) {
        *x = 1.0 + rng.below(5) as f64;
    }
    w
}

fn one_run(view: &TableView<'_>, p: &Prepared, seed: u64) -> RunOutcome {
    let mut rng = SplitMix64::new(seed);
    let meta = view.meta();
    let n = meta.robots.len();
    let dt_ms = (meta.dt * 1000.0).round() as u64;
    let goal: Vec<u32> = (0..n).map(|i| view.goal_cell(i)).collect();
    let mut problems: Vec<String> = Vec::new();
    let mut faults: BTreeMap<&'static str, u64> = FAULT_KINDS.iter().map(|k| (*k, 0)).collect();

    // Faults of this run.
    let mut tracker_faults: Vec<Faults> = vec![Faults::default(); n];
    let horizon_stages = 4 * (view.meta().robots.iter().map(|r| r.cells as u64).sum::<u64>()).max(8);
    for f in tracker_faults.iter_mut() {
        for stage in 1..=horizon_stages {
            if rng.below(100) < 15 {
                f.delays.push((stage, rng.below(3 * dt_ms + 1)));
            }
        }
        if rng.below(100) < 10 {
            // Long enough to trip the executor's silence deadline (max(4 dt, 2 s)).
            let stage = 1 + rng.below(horizon_stages / 4 + 1);
            let silence = (4 * dt_ms).max(2000);
            f.delays.push((stage, silence + 200 + rng.below(2 * silence)));
        }
    }
    let stall_ms = (4 * dt_ms).max(2000);
    let drawn_faults = tracker_faults.clone();
    let mut wire = Wire {
        queue: BTreeMap::new(),
        seq: 0,
        max_delay_ticks: rng.below((dt_ms / 5 / TICK_MS).max(1) + 1),
        dup_per_mille: [0, 20, 100][rng.below(3) as usize],
        delayed: 0,
        duplicated: 0,
    };
    let mut exec_crash_at: Option<(u64, usize, u64)> = (rng.below(100) < 30).then(|| {
        let at = rng.below(horizon_stages * dt_ms / TICK_MS / 3 + 1);
        (
            at,
            rng.below(n as u64) as usize,
            (100 + rng.below(2000)) / TICK_MS,
        )
    });
    let mut tracker_crash: Option<(u64, usize, u64)> = (rng.below(100) < 30).then(|| {
        let at = rng.below(horizon_stages * dt_ms / TICK_MS / 3 + 1);
        (
            at,
            rng.below(n as u64) as usize,
            (100 + rng.below(2000)) / TICK_MS,
        )
    });
    let mut weight_change_at: Option<u64> =
        (rng.below(100) < 40).then(|| rng.below(horizon_stages * dt_ms / TICK_MS / 4 + 1));
    let mut swap_at: Option<u64> =
        (rng.below(100) < 20).then(|| rng.below(horizon_stages * dt_ms / TICK_MS / 3 + 1));

    // The fleet.
    let names: Vec<String> = meta.robots.iter().map(|r| r.name.clone()).collect();
    let mut execs: Vec<Option<ExecutorMachine>> = names
        .iter()
        .map(|name| ExecutorMachine::new(meta, name, None, clock(0)).ok())
        .collect();
    let mut version = 1u64;
    let mut exec_version: Vec<u64> = vec![1; n];
    let mut trackers: Vec<Option<TrackerMachine>> = Vec::with_capacity(n);
    let mut initial: Vec<Progress> = Vec::new();
    for (i, f) in tracker_faults.iter().enumerate() {
        let mut first = Vec::new();
        let m = TrackerMachine::new(meta, view.roadmaps(), i, f.clone(), None, clock(0), &mut |o| {
            first.push(o)
        });
        for o in first {
            if let TrackOutput::Progress(pr) = o {
                initial.push(pr);
            }
        }
        trackers.push(m.ok());
    }
    if trackers.iter().any(Option::is_none) || execs.iter().any(Option::is_none) {
        problems.push("the table's robots could not be set up".into());
        return RunOutcome {
            arrived: false,
            collided: false,
            min_clearance: f64::INFINITY,
            virtual_ms: 0,
            faults: Vec::new(),
            problems,
        };
    }
    for pr in &initial {
        for to in 0..n {
            wire.send(&mut rng, 0, Msg::Progress { to, p: *pr });
        }
    }
    // History as iceoryx2 keeps it: each robot's newest progress, every
    // control message, each executor's last command.
    let mut newest: Vec<Progress> = initial.clone();
    let mut controls: Vec<Control> = Vec::new();
    let mut last_cmd: Vec<Option<Command>> = vec![None; n];
    // Per stage, the first command of each robot.
    let mut stage_cmds: BTreeMap<u64, Vec<Option<Command>>> = BTreeMap::new();
    // Boundaries as the trackers finished them: per robot, cell at the end of each stage.
    let mut done_cells: Vec<Vec<u32>> = initial.iter().map(|pr| vec![pr.cell]).collect();
    let mut exec_down: Option<(usize, u64)> = None;
    let mut tracker_down: Option<(usize, u64, Resume)> = None;
    let mut weight_seq = 1000u64;
    let mut min_clearance = f64::INFINITY;
    let limit_ticks = (horizon_stages * (4 * dt_ms).max(2000) * 3 + 60_000) / TICK_MS;
    let mut tick = 0u64;
    let mut poses: Vec<Option<geometry::Pose>> = vec![None; n];
    let mut outs: Vec<ExecOutput> = Vec::new();
    let mut touts: Vec<TrackOutput> = Vec::new();
    let mut arrived = false;
    let trace = std::env::var_os("PARACORD_SOAK_TRACE").is_some();
    if trace {
        eprintln!("faults {faults:?} exec crash {exec_crash_at:?} tracker crash {tracker_crash:?} weights {weight_change_at:?} swap {swap_at:?} delays {:?}", tracker_faults.iter().map(|f| f.delays.len()).collect::<Vec<_>>());
    }
    while tick < limit_ticks {
        tick += 1;
        let now = clock(tick);
        // Scheduled faults.
        if let Some((at, i, down)) = exec_crash_at {
            if tick >= at {
                execs[i] = None;
                exec_down = Some((i, tick + down));
                exec_crash_at = None;
                *faults.entry("executor_restart").or_default() += 1;
            }
        }
        if let Some((i, back)) = exec_down {
            if tick >= back {
                if let Ok(mut m) = ExecutorMachine::new(meta, &names[i], None, now) {
                    for c in &controls {
                        m.control(c, now, &mut |_| {});
                    }
                    for pr in &newest {
                        m.progress(*pr, now);
                    }
                    execs[i] = Some(m);
                }
                exec_down = None;
            }
        }
        if let Some((at, i, down)) = tracker_crash {
            if tick >= at && trackers[i].is_some() {
                // The faults already used up stay used up.
                if let Some(t) = trackers[i].take() {
                    tracker_faults[i] = t.faults().clone();
                }
                // Its journal: where its last progress report left the robot.
                let resume = Resume {
                    stage_done: newest[i].stage_done,
                    cell: newest[i].cell,
                    prev_cell: newest[i].prev_cell,
                };
                tracker_down = Some((i, tick + down, resume));
                tracker_crash = None;
                *faults.entry("tracker_restart").or_default() += 1;
            }
        }
        if let Some((i, back, resume)) = tracker_down {
            if tick >= back {
                touts.clear();
                let m = TrackerMachine::new(
                    meta,
                    view.roadmaps(),
                    i,
                    tracker_faults[i].clone(),
                    Some(resume),
                    now,
                    &mut |o| touts.push(o),
                );
                trackers[i] = m.ok();
                // The command history: the last command its executor sent
                // (perhaps while it was down).
                if let (Some(t), Some(c)) = (trackers[i].as_mut(), last_cmd[i]) {
                    t.command(c);
                }
                for o in touts.drain(..) {
                    if let TrackOutput::Progress(pr) = o {
                        newest[i] = pr;
                        for to in 0..n {
                            wire.send(&mut rng, tick, Msg::Progress { to, p: pr });
                        }
                    }
                }
                tracker_down = None;
            }
        }
        if let Some(at) = weight_change_at {
            if tick >= at {
                let current = last_cmd.iter().flatten().map(|c| c.stage).max().unwrap_or(0);
                weight_seq += 1;
                let c = Control {
                    seq: weight_seq,
                    apply_at_stage: current + 2,
                    kind: control_kind::WEIGHTS,
                    count: n as u32,
                    weights: draw_weights(&mut rng, n),
                    ..Control::default()
                };
                controls.push(c);
                for to in 0..n {
                    wire.send(&mut rng, tick, Msg::Control { to, c: Box::new(c) });
                }
                weight_change_at = None;
                *faults.entry("weight_change").or_default() += 1;
            }
        }
        if let Some(at) = swap_at {
            if tick >= at {
                version += 1;
                for to in 0..n {
                    wire.send(&mut rng, tick, Msg::Table { to, version });
                }
                swap_at = None;
                *faults.entry("table_swap").or_default() += 1;
            }
        }
        // Deliver what is due.
        while let Some(entry) = wire.queue.first_entry() {
            if entry.key().0 > tick {
                break;
            }
            match entry.remove() {
                Msg::Command { to, cmd } => {
                    if let Some(t) = trackers[to].as_mut() {
                        t.command(cmd);
                    }
                }
                Msg::Progress { to, p: pr } => {
                    if let Some(e) = execs[to].as_mut() {
                        e.progress(pr, now);
                    }
                }
                Msg::Control { to, c } => {
                    if let Some(e) = execs[to].as_mut() {
                        e.control(&c, now, &mut |o| outs.push(o));
                    }
                }
                Msg::Table { to, version: v } => {
                    if let Some(e) = execs[to].as_mut() {
                        if e.offer_table(meta, v, &mut |_| {}) {
                            exec_version[to] = v;
                        } else {
                            problems.push(format!(
                                "executor {} refused table version {v} of its own scenario",
                                names[to]
                            ));
                        }
                    }
                }
            }
        }
        // Trackers move.
        for i in 0..n {
            let Some(t) = trackers[i].as_mut() else { continue };
            touts.clear();
            t.step(now, &mut |o| touts.push(o));
            for o in touts.drain(..) {
                if let TrackOutput::Progress(pr) = o {
                    if trace {
                        eprintln!(
                            "t={} tracker {i}: stage_done {} cell {} prev {} status {}",
                            tick * TICK_MS,
                            pr.stage_done,
                            pr.cell,
                            pr.prev_cell,
                            pr.status
                        );
                    }
                    if pr.status == progress_status::DONE && pr.stage_done as usize == done_cells[i].len() {
                        done_cells[i].push(pr.cell);
                    }
                    newest[i] = pr;
                    for to in 0..n {
                        wire.send(&mut rng, tick, Msg::Progress { to, p: pr });
                    }
                }
            }
        }
        // Executors decide.
        for i in 0..n {
            let Some(e) = execs[i].as_mut() else { continue };
            e.step(view, exec_version[i], now, &mut |o| outs.push(o));
            for o in outs.drain(..) {
                if trace {
                    match &o {
                        ExecOutput::Send(c) => eprintln!(
                            "t={} exec {i} sends stage {} kind {} {}->{}",
                            tick * TICK_MS,
                            c.stage,
                            c.kind,
                            c.from_cell,
                            c.target_cell
                        ),
                        ExecOutput::Note(n) => eprintln!("t={} exec {i}: {n}", tick * TICK_MS),
                        ExecOutput::Exit(_) => {}
                    }
                }
                if let ExecOutput::Send(cmd) = o {
                    if cmd.kind != command_kind::HALT_NOW {
                        let slot = stage_cmds.entry(cmd.stage).or_insert_with(|| vec![None; n]);
                        if slot[i].is_none() {
                            slot[i] = Some(cmd);
                        }
                    }
                    last_cmd[i] = Some(cmd);
                    wire.send(&mut rng, tick, Msg::Command { to: i, cmd });
                }
            }
        }
        // Clearance at this instant.
        for (i, t) in trackers.iter().enumerate() {
            // A crashed tracker's robot stays where it was.
            if let Some(t) = t {
                poses[i] = Some(t.pose(now));
            }
        }
        for a in 0..n {
            for b in a + 1..n {
                if let (Some(pa), Some(pb)) = (poses[a], poses[b]) {
                    let d = geometry::signed_distance(&p.shapes[a], &pa, &p.shapes[b], &pb);
                    if d.is_nan() {
                        problems.push(format!(
                            "clearance of {} and {} is not a number",
                            names[a], names[b]
                        ));
                    }
                    min_clearance = min_clearance.min(d);
                }
            }
        }
        // Done: every robot at its goal cell, at rest, nothing in flight.
        let all_home = (0..n).all(|i| {
            trackers[i].as_ref().is_some_and(|t| {
                !t.moving() && t.cell() == goal[i] && newest[i].status == progress_status::DONE
            })
        });
        if all_home && wire.queue.is_empty() && exec_down.is_none() && tracker_down.is_none() {
            arrived = true;
            break;
        }
    }
    // Delays that were used up: the stages they lengthened did run.
    for (i, drawn) in drawn_faults.iter().enumerate() {
        let left = trackers[i].as_ref().map_or(&tracker_faults[i], |t| t.faults());
        for d in &drawn.delays {
            if !left.delays.contains(d) {
                let kind = if d.1 > stall_ms {
                    "tracker_stall"
                } else {
                    "tracker_late"
                };
                *faults.entry(kind).or_default() += 1;
            }
        }
    }
    *faults.entry("message_delayed").or_default() += wire.delayed;
    *faults.entry("message_duplicated").or_default() += wire.duplicated;
    if !arrived {
        let at: Vec<String> = (0..n)
            .map(|i| {
                format!(
                    "{} at cell {:?} (goal {})",
                    names[i],
                    trackers[i].as_ref().map(|t| t.cell()),
                    goal[i]
                )
            })
            .collect();
        problems.push(format!(
            "not every robot arrived within {} virtual s: {}",
            limit_ticks * TICK_MS / 1000,
            at.join(", ")
        ));
    }

    problems.extend(check_commands(view, &stage_cmds));

    // Achieved losses against the table's strategy under the weights in force.
    if arrived {
        let stages = done_cells.iter().map(|c| c.len()).max().unwrap_or(1);
        let path: Vec<Vec<u32>> = (0..stages)
            .map(|k| {
                (0..n)
                    .map(|i| *done_cells[i].get(k).unwrap_or(&goal[i]))
                    .collect()
            })
            .collect();
        let achieved = losses_of(&path, &goal, meta.loss);
        match expected(view, &controls, n) {
            Ok(want) if want == achieved => {}
            Ok(want) => problems.push(format!(
                "achieved losses {achieved:?}, the table's strategy under the weights in force gives {want:?}"
            )),
            Err(e) => problems.push(format!("walking the table: {e}")),
        }
    }
    RunOutcome {
        arrived,
        collided: min_clearance < -COLLISION_DEPTH,
        min_clearance,
        virtual_ms: tick * TICK_MS,
        faults: faults.into_iter().collect(),
        problems,
    }
}

/// Per stage, whether the first command of every robot is one joint action
/// of one entry of the table at the joint state the commands name (so every
/// executor decided from the same state and no one moved where the table
/// does not go). Returns what is wrong, one line per stage.
fn check_commands(view: &TableView<'_>, stage_cmds: &BTreeMap<u64, Vec<Option<Command>>>) -> Vec<String> {
    let mut problems = Vec::new();
    for (stage, cmds) in stage_cmds {
        let Some(first) = cmds.iter().flatten().next() else {
            continue;
        };
        if cmds.iter().flatten().any(|c| c.state != first.state) {
            problems.push(format!(
                "stage {stage}: executors decided from different joint states"
            ));
            continue;
        }
        let state = first.state;
        let Ok(count) = view.entry_count(state) else {
            problems.push(format!("stage {stage}: state {state} is not in the table"));
            continue;
        };
        let fits = (0..count).any(|e| {
            view.entry_index(state, e).is_ok_and(|g| {
                cmds.iter().enumerate().all(|(i, c)| match c {
                    None => true,
                    Some(c) => view.robot_step(state, g, i).is_ok_and(|(_, to)| {
                        to == c.target_cell && (to != c.from_cell) == (c.kind == command_kind::MOVE)
                    }),
                })
            })
        });
        if !fits {
            problems.push(format!(
                "stage {stage}: the commands are no joint action of the table at state {state}"
            ));
        }
    }

    problems
}

/// The losses the table gives from the start when stage k is decided with
/// the weights in force for k (the newest change with `apply_at_stage <= k`,
/// else the table's defaults).
fn expected(view: &TableView<'_>, controls: &[Control], n: usize) -> Result<Vec<u32>, TableLookupError> {
    let goal: Vec<u32> = (0..n).map(|i| view.goal_cell(i)).collect();
    let mut state = view.start_state();
    let mut path = vec![(0..n).map(|i| view.cell_of(state, i)).collect::<Vec<u32>>()];
    let defaults = view.meta().weights.clone();
    let limit = view.states().min(1 << 20);
    for stage in 1..=limit {
        if state == view.goal_state() {
            break;
        }
        let in_force = controls
            .iter()
            .filter(|c| c.apply_at_stage <= stage)
            .max_by_key(|c| (c.apply_at_stage, c.seq));
        let w: Vec<f64> = match in_force {
            Some(c) => c.weights[..n].to_vec(),
            None => defaults.clone(),
        };
        let Some(e) = table::select::select(view, state, &w)? else {
            break;
        };
        match view.follow(state, e)? {
            Some((next, _)) => state = next,
            None => break,
        }
        path.push((0..n).map(|i| view.cell_of(state, i)).collect());
    }
    Ok(losses_of(&path, &goal, view.meta().loss))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn bundled(runs: u64, model: Option<CollisionModel>) -> SoakReport {
        run(&SoakOptions {
            runs,
            seed: 7,
            scenarios: Vec::new(),
            model,
            threads: 1,
            verbose: false,
        })
        .expect("soak runs")
    }

    #[test]
    fn delay_robust_fleets_arrive_without_collision_under_every_fault_kind() {
        let r = bundled(120, None);
        assert_eq!(r.runs, 120);
        assert!(r.violations.is_empty(), "{}", r.to_text());
        assert_eq!((r.arrived, r.collisions), (120, 0));
        assert!(r.min_clearance >= -COLLISION_DEPTH, "{}", r.min_clearance);
        for kind in FAULT_KINDS {
            assert!(
                r.faults[kind] > 0,
                "no {kind} injected in 120 runs: {:?}",
                r.faults
            );
        }
    }

    #[test]
    fn the_same_faults_on_synchronous_tables_do_collide() {
        let r = bundled(120, Some(CollisionModel::Synchronous));
        assert!(r.collisions > 0, "{}", r.to_text());
        assert!(r.min_clearance < -COLLISION_DEPTH);
        assert!(
            r.violations.iter().all(|v| !v.what.contains("overlap")),
            "collisions on synchronous tables are reported, not violations"
        );
    }

    #[test]
    fn a_run_replays_exactly_from_its_seed() {
        let scenario = PathBuf::from(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/scenarios/four-crossing.json"
        ));
        let once = |seed| {
            run(&SoakOptions {
                runs: 1,
                seed,
                scenarios: vec![scenario.clone()],
                model: None,
                threads: 1,
                verbose: false,
            })
            .expect("soak runs")
        };
        let (a, b) = (once(41), once(41));
        assert_eq!(a.faults, b.faults);
        assert_eq!(a.min_clearance.to_bits(), b.min_clearance.to_bits());
        assert_eq!(a.virtual_seconds.to_bits(), b.virtual_seconds.to_bits());
    }

    #[test]
    fn a_command_the_table_does_not_give_is_reported() {
        let bytes = crate::fleet::stage::tests::table_bytes("scenarios/crossing.json");
        let view = TableView::parse(&bytes).expect("table");
        let state = view.start_state();
        let cmd = |robot: u32, kind: u32, to: u32| Command {
            stage: 1,
            state,
            robot,
            kind,
            from_cell: 0,
            target_cell: to,
            ..Command::default()
        };
        let e = table::select::select(&view, state, &[1.0, 1.0])
            .expect("lookup")
            .expect("plan");
        let g = view.entry_index(state, e).expect("entry");
        let given: Vec<Option<Command>> = (0..2)
            .map(|i| {
                let (moves, to) = view.robot_step(state, g, i).expect("a step");
                Some(cmd(
                    i as u32,
                    if moves {
                        command_kind::MOVE
                    } else {
                        command_kind::HALT
                    },
                    to,
                ))
            })
            .collect();
        let mut stages = BTreeMap::new();
        stages.insert(1, given.clone());
        assert!(
            check_commands(&view, &stages).is_empty(),
            "the table's own action passes"
        );
        // Both robots halting at the start is no entry's action.
        stages.insert(
            1,
            vec![
                Some(cmd(0, command_kind::HALT, 0)),
                Some(cmd(1, command_kind::HALT, 0)),
            ],
        );
        assert_eq!(check_commands(&view, &stages).len(), 1);
        // Executors that disagree on the state.
        let mut other = given;
        if let Some(c) = other[1].as_mut() {
            c.state += 1;
        }
        stages.insert(1, other);
        assert!(check_commands(&view, &stages)[0].contains("different joint states"));
    }

    #[test]
    fn losses_follow_the_table_convention() {
        let path = vec![
            vec![0, 0],
            vec![1, 0],
            vec![2, 1],
            vec![2, 2],
            vec![1, 2],
            vec![2, 2],
        ];
        assert_eq!(losses_of(&path, &[2, 2], LossConvention::TimeAway), vec![4, 3]);
        assert_eq!(losses_of(&path, &[2, 2], LossConvention::Arrival), vec![5, 3]);
    }
}
