//! The stage protocol of one robot's executor, as a pure state machine
//! (DESIGN.md §5).
//!
//! The machine takes events — a progress report from any robot, a control
//! message, a new table version on offer, and the passing of time — and
//! returns, through a sink, the commands to send to its robot's tracker and
//! the notes to log. It reads no clock and does no I/O: time comes in as a
//! [`Clock`], so it runs the same in a real process
//! ([`crate::fleet::executor::run`], a thin loop around it) and in virtual
//! time.
//!
//! The protocol:
//! - **Barrier.** Stage k+1 is decided only once every robot has reported
//!   the end of stage k (a robot reporting MOVING with `stage_done` k has
//!   finished k and started k+1 from its `prev_cell`; one HALTED between
//!   cells keeps everyone waiting).
//! - **Agreement.** The decision is a pure function of the joint state at
//!   that boundary and of the weights in force for stage k+1 ([`decide`]),
//!   so every executor makes the same one without talking to the others, and
//!   an executor rebuilt mid-run from what it observes rejoins the same plan.
//! - **Weights** carry the stage they apply from; the newest by
//!   (`apply_at_stage`, `seq`) in force at a stage wins.
//! - **Silence.** A tracker silent on its command past the deadline is told
//!   to halt now (HALT_NOW); the fleet holds at the barrier. When it reports
//!   again without having done the stage, the stage's command is sent again.
//! - **Table versions** are accepted only for the same scenario and robots.
//!
//! Messages are idempotent: duplicated, reordered or stale progress never
//! moves a robot's known stage backwards, and a stage is commanded once.

use std::fmt;
use std::time::Duration;

use crate::fleet::ipc::{
    command_kind, control_kind, progress_status, Command, Control, Progress, MAX_FLEET_ROBOTS,
};
use crate::table::{TableLookupError, TableMeta, TableView};

/// A moment as the machines see it, injected by their caller: a monotonic
/// time for deadlines, and the wall-clock time (ns since the Unix epoch)
/// stamped on messages.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Clock {
    /// Monotonic time since any fixed origin; only differences matter.
    pub mono: Duration,
    /// Wall-clock ns since the Unix epoch, for message stamps.
    pub wall_ns: u64,
}

/// Why an executor stopped.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ExecExit {
    /// A STOP control message arrived.
    Stopped,
    /// SIGINT or SIGTERM.
    Signal,
}

/// What one robot does at a stage boundary.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Decision {
    /// Index, within M(state), of the strategy the weights select.
    pub entry: u64,
    /// Whether the robot moves this stage (fixed paths: advances one cell;
    /// roadmaps: along one step of its cell graph).
    pub moves: bool,
    /// The cell it is at when the stage ends.
    pub target: u32,
    /// `[x, y, theta]` at `target`.
    pub pose: [f64; 3],
}

/// The decision of robot `me`, at cell `cell` of joint state `state`, under
/// `weights`: a pure function of its inputs, so every executor reaches the
/// same one. `None` when no strategy leaves the state. Allocates nothing.
pub fn decide(
    view: &TableView<'_>,
    state: u64,
    me: usize,
    cell: u32,
    weights: &[f64],
) -> Result<Option<Decision>, TableLookupError> {
    let Some(entry) = crate::table::select::select(view, state, weights)? else {
        return Ok(None);
    };
    let g = view.entry_index(state, entry)?;
    let action = view.action(g, me);
    let target = view
        .step_target(me, cell, action)
        .map_err(|e| TableLookupError::Corrupt {
            state,
            what: format!("entry {entry} {e}"),
        })?;
    Ok(Some(Decision {
        entry,
        moves: action != 0,
        target,
        pose: view.pose(me, target),
    }))
}

/// What the executor machine asks its caller to do.
#[derive(Debug)]
pub enum ExecOutput {
    /// Send this command to the robot's tracker (and wake it).
    Send(Command),
    /// Log this.
    Note(ExecNote),
    /// Stop running: the robot has been told to halt.
    Exit(ExecExit),
}

/// Something worth a log line.
#[derive(Debug)]
pub enum ExecNote {
    /// A weight change arrived after the stage it applies from was decided.
    LateWeights {
        /// The stage it asked for.
        apply_at: u64,
        /// The first stage it can still decide.
        from: u64,
    },
    /// A STOP arrived; the robot was halted.
    StopRequested,
    /// A termination signal; the robot was halted.
    Signal,
    /// Now deciding from this table version.
    SwitchedTable {
        /// Its version.
        version: u64,
    },
    /// A table version built from another scenario or robots was refused.
    RefusedTable {
        /// Its version.
        version: u64,
        /// Its scenario's name.
        scenario: String,
        /// Its scenario hash.
        hash: u64,
        /// The hash this fleet runs.
        ours: u64,
    },
    /// Progress reports add up to a joint state the table does not have.
    ImpossibleState(TableLookupError),
    /// No strategy leaves the fleet's joint state.
    NoPlan {
        /// The joint state's cells.
        cells: Vec<u32>,
    },
    /// The table could not answer.
    Lookup(TableLookupError),
    /// Nothing was decided for a while: the fleet waits for these robots.
    Waiting {
        /// The stage held at.
        stage: u64,
        /// The robots' names.
        missing: Vec<String>,
    },
    /// The tracker was silent on its command past the deadline; halted.
    TrackerSilent {
        /// The deadline.
        silence: Duration,
        /// The stage it did not finish.
        stage: u64,
    },
    /// The tracker reported again without having done its stage; sent again.
    TrackerBack {
        /// The stage sent again.
        stage: u64,
    },
}

impl fmt::Display for ExecNote {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ExecNote::LateWeights { apply_at, from } => write!(
                f,
                "a weight change for stage {apply_at} arrived after its stage had been decided; it applies from stage {from}"
            ),
            ExecNote::StopRequested => write!(f, "stop requested; robot halted"),
            ExecNote::Signal => write!(f, "signal received; robot halted"),
            ExecNote::SwitchedTable { version } => write!(f, "switched to table version {version}"),
            ExecNote::RefusedTable {
                version,
                scenario,
                hash,
                ours,
            } => write!(
                f,
                "refused table version {version}: built from scenario {scenario:?} (hash {hash:016x}), this fleet runs hash {ours:016x}"
            ),
            ExecNote::ImpossibleState(e) => write!(f, "progress reports an impossible state: {e}; holding"),
            ExecNote::NoPlan { cells } => {
                write!(f, "no strategy reaches the goal from joint state {cells:?}; holding")
            }
            ExecNote::Lookup(e) => write!(f, "{e}; holding"),
            ExecNote::Waiting { stage, missing } => {
                write!(f, "holding at stage {stage}: waiting for {}", missing.join(", "))
            }
            ExecNote::TrackerSilent { silence, stage } => write!(
                f,
                "tracker silent for {:.1} s on stage {stage}; halting the robot, the fleet holds",
                silence.as_secs_f64()
            ),
            ExecNote::TrackerBack { stage } => write!(f, "tracker is back; sent stage {stage} again"),
        }
    }
}

/// Weights in force from a stage on.
#[derive(Clone, Copy, Debug)]
struct WeightsSlot {
    apply_at: u64,
    seq: u64,
    weights: [f64; MAX_FLEET_ROBOTS],
}

/// Up to this many weight changes are remembered (the newest win).
const WEIGHT_SLOTS: usize = 8;

/// The fleet as one executor sees it: each robot's newest progress and the
/// weight changes heard of.
#[derive(Clone, Debug)]
struct FleetView {
    robots: usize,
    latest: [Option<Progress>; MAX_FLEET_ROBOTS],
    weights: [Option<WeightsSlot>; WEIGHT_SLOTS],
    defaults: [f64; MAX_FLEET_ROBOTS],
}

impl FleetView {
    fn weights_for(&self, stage: u64) -> ([f64; MAX_FLEET_ROBOTS], u64) {
        let mut best: Option<&WeightsSlot> = None;
        for w in self.weights.iter().flatten() {
            if w.apply_at <= stage && best.is_none_or(|b| (w.apply_at, w.seq) > (b.apply_at, b.seq)) {
                best = Some(w);
            }
        }
        match best {
            Some(w) => (w.weights, w.seq),
            None => (self.defaults, 0),
        }
    }

    /// Remembers a weight change; false when it is a repeat or for another fleet size.
    fn remember_weights(&mut self, c: &Control) -> bool {
        if c.count as usize != self.robots || self.weights.iter().flatten().any(|w| w.seq == c.seq) {
            return false;
        }
        let slot = WeightsSlot {
            apply_at: c.apply_at_stage,
            seq: c.seq,
            weights: c.weights,
        };
        // Replace an empty slot, else the oldest.
        let idx = self.weights.iter().position(|w| w.is_none()).unwrap_or_else(|| {
            let mut oldest = 0;
            for (k, w) in self.weights.iter().enumerate() {
                if let (Some(w), Some(o)) = (w, &self.weights[oldest]) {
                    if (w.apply_at, w.seq) < (o.apply_at, o.seq) {
                        oldest = k;
                    }
                }
            }
            oldest
        });
        self.weights[idx] = Some(slot);
        true
    }

    fn note(&mut self, p: Progress) {
        let r = p.robot as usize;
        if r >= self.robots {
            return;
        }
        match &self.latest[r] {
            Some(old) if old.stage_done > p.stage_done => {}
            _ => self.latest[r] = Some(p),
        }
    }

    /// The boundary the fleet stands at: (k, cells at the end of stage k),
    /// when every robot has reported stage k (or k+1, whose start cell is
    /// then used). None while someone is missing or behind.
    fn boundary(&self, cells: &mut [u32; MAX_FLEET_ROBOTS]) -> Option<u64> {
        let mut lo = u64::MAX;
        let mut hi = 0;
        for r in 0..self.robots {
            let p = self.latest[r].as_ref()?;
            // MOVING with stage_done k has finished stage k and started k+1,
            // from the cell it reports; HALTED stopped between cells.
            if p.status == progress_status::HALTED {
                return None;
            }
            lo = lo.min(p.stage_done);
            hi = hi.max(p.stage_done);
        }
        if hi > lo + 1 {
            return None;
        }
        for (r, cell) in cells.iter_mut().enumerate().take(self.robots) {
            let p = self.latest[r].as_ref()?;
            *cell = if p.stage_done == lo { p.cell } else { p.prev_cell };
        }
        Some(lo)
    }
}

/// Why an executor machine cannot be made for a robot.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("robot {robot:?} is not in the fleet's table (robots: {known})")]
pub struct UnknownRobot {
    /// Name asked for.
    pub robot: String,
    /// Names in the table.
    pub known: String,
}

/// One robot's executor: the stage protocol, deterministic and clock-injected.
#[derive(Clone, Debug)]
pub struct ExecutorMachine {
    me: usize,
    names: Vec<String>,
    hash: u64,
    speed: f64,
    dt: f64,
    silence: Duration,
    fleet: FleetView,
    last_sent: Option<Command>,
    waiting_since: Duration,
    last_progress_rx: Duration,
    silence_reported: bool,
    halted_at_ns: u64,
    no_plan_reported: u64,
    reported_wait: bool,
    cells: [u32; MAX_FLEET_ROBOTS],
}

impl ExecutorMachine {
    /// The executor of robot `robot` on a table described by `meta`, started
    /// at `now`. `silence`: how long its tracker may be silent on a command
    /// (default 4 stages, at least 2 s).
    pub fn new(
        meta: &TableMeta,
        robot: &str,
        silence: Option<Duration>,
        now: Clock,
    ) -> Result<ExecutorMachine, UnknownRobot> {
        let names: Vec<String> = meta.robots.iter().map(|r| r.name.clone()).collect();
        let me = names
            .iter()
            .position(|n| n == robot)
            .ok_or_else(|| UnknownRobot {
                robot: robot.to_string(),
                known: names.join(", "),
            })?;
        let robots = names.len().min(MAX_FLEET_ROBOTS);
        let mut defaults = [1.0; MAX_FLEET_ROBOTS];
        for (d, w) in defaults.iter_mut().zip(&meta.weights) {
            *d = *w;
        }
        Ok(ExecutorMachine {
            me,
            hash: meta.scenario_hash,
            speed: meta.robots[me].speed,
            dt: meta.dt,
            silence: silence.unwrap_or_else(|| Duration::from_secs_f64((4.0 * meta.dt).max(2.0))),
            fleet: FleetView {
                robots,
                latest: [None; MAX_FLEET_ROBOTS],
                weights: [None; WEIGHT_SLOTS],
                defaults,
            },
            names,
            last_sent: None,
            waiting_since: now.mono,
            last_progress_rx: now.mono,
            silence_reported: false,
            halted_at_ns: 0,
            no_plan_reported: u64::MAX,
            reported_wait: false,
            cells: [0; MAX_FLEET_ROBOTS],
        })
    }

    /// This robot's index in the table.
    pub fn robot(&self) -> usize {
        self.me
    }

    /// The silence deadline in force.
    pub fn silence(&self) -> Duration {
        self.silence
    }

    /// The last command sent (the stage this robot was last told).
    pub fn last_sent(&self) -> Option<Command> {
        self.last_sent
    }

    /// A progress report from any robot (duplicates and stale ones are harmless).
    pub fn progress(&mut self, p: Progress, now: Clock) {
        self.fleet.note(p);
        self.last_progress_rx = now.mono;
    }

    /// A control message: STOP halts the robot and exits; weights are
    /// remembered for the stage they apply from.
    pub fn control(&mut self, c: &Control, now: Clock, out: &mut impl FnMut(ExecOutput)) {
        match c.kind {
            control_kind::STOP => {
                self.halt_now(now, out);
                out(ExecOutput::Note(ExecNote::StopRequested));
                out(ExecOutput::Exit(ExecExit::Stopped));
            }
            control_kind::WEIGHTS => {
                let next_stage = self.last_sent.map_or(1, |c| c.stage + 1);
                if self.fleet.remember_weights(c) && c.apply_at_stage < next_stage {
                    out(ExecOutput::Note(ExecNote::LateWeights {
                        apply_at: c.apply_at_stage,
                        from: next_stage,
                    }));
                }
            }
            _ => {}
        }
    }

    /// A termination signal: halt the robot and exit.
    pub fn signal(&mut self, now: Clock, out: &mut impl FnMut(ExecOutput)) {
        self.halt_now(now, out);
        out(ExecOutput::Note(ExecNote::Signal));
        out(ExecOutput::Exit(ExecExit::Signal));
    }

    /// A new table version on offer: true when it may replace the current one
    /// (same scenario hash, same robots in the same order).
    pub fn offer_table(&mut self, meta: &TableMeta, version: u64, out: &mut impl FnMut(ExecOutput)) -> bool {
        let same = meta.scenario_hash == self.hash
            && meta.robots.len() == self.names.len()
            && meta.robots.iter().zip(&self.names).all(|(r, n)| &r.name == n);
        out(ExecOutput::Note(if same {
            ExecNote::SwitchedTable { version }
        } else {
            ExecNote::RefusedTable {
                version,
                scenario: meta.scenario.clone(),
                hash: meta.scenario_hash,
                ours: self.hash,
            }
        }));
        same
    }

    /// The protocol at `now`, deciding from `view` (table version `version`):
    /// commands the next stage when the fleet stands at a boundary, reports
    /// whom it waits for, and halts a silent tracker.
    pub fn step(&mut self, view: &TableView<'_>, version: u64, now: Clock, out: &mut impl FnMut(ExecOutput)) {
        let robots = self.fleet.robots;
        if let Some(k) = self.fleet.boundary(&mut self.cells) {
            let already = self.last_sent.is_some_and(|c| c.stage > k);
            if !already {
                match view.state_index(&self.cells[..robots]) {
                    Err(e) => out(ExecOutput::Note(ExecNote::ImpossibleState(e))),
                    Ok(state) if state != view.goal_state() => {
                        self.decide_stage(view, version, k, state, now, out)
                    }
                    Ok(_) => {}
                }
            }
        }
        // Nothing decided for a while: say whom the fleet waits for.
        if !self.reported_wait && now.mono.saturating_sub(self.waiting_since) > self.silence {
            let target = self.last_sent.map_or(0, |c| c.stage);
            let missing: Vec<String> = (0..robots)
                .filter(|&r| {
                    self.fleet.latest[r]
                        .is_none_or(|p| p.status == progress_status::HALTED || p.stage_done < target)
                })
                .map(|r| self.names[r].clone())
                .collect();
            if !missing.is_empty() {
                out(ExecOutput::Note(ExecNote::Waiting {
                    stage: target,
                    missing,
                }));
            }
            self.reported_wait = true;
        }
        // Our own tracker silent on its command: halt it where it is.
        if let Some(c) = self.last_sent {
            let done = self.fleet.latest[self.me].is_some_and(|p| p.stage_done >= c.stage);
            if !done && !self.silence_reported && now.mono.saturating_sub(self.waiting_since) > self.silence {
                out(ExecOutput::Note(ExecNote::TrackerSilent {
                    silence: self.silence,
                    stage: c.stage,
                }));
                self.halt_now(now, out);
                self.silence_reported = true;
                self.halted_at_ns = now.wall_ns;
            }
            // It is back (restarted, or reporting again after the halt) and
            // has not done the stage: send the stage's command again.
            if self.silence_reported {
                if let Some(p) = self.fleet.latest[self.me] {
                    if p.sent_ns > self.halted_at_ns
                        && p.stage_done + 1 == c.stage
                        && p.status != progress_status::MOVING
                    {
                        let mut again = c;
                        again.sent_ns = now.wall_ns;
                        out(ExecOutput::Send(again));
                        out(ExecOutput::Note(ExecNote::TrackerBack { stage: c.stage }));
                        self.silence_reported = false;
                        self.waiting_since = now.mono;
                    }
                }
            }
        }
    }

    fn decide_stage(
        &mut self,
        view: &TableView<'_>,
        version: u64,
        k: u64,
        state: u64,
        now: Clock,
        out: &mut impl FnMut(ExecOutput),
    ) {
        let robots = self.fleet.robots;
        let me = self.me;
        let (w, seq) = self.fleet.weights_for(k + 1);
        match decide(view, state, me, self.cells[me], &w[..robots]) {
            Ok(Some(d)) => {
                let [x, y, theta] = d.pose;
                let cmd = Command {
                    stage: k + 1,
                    state,
                    robot: me as u32,
                    kind: if d.moves {
                        command_kind::MOVE
                    } else {
                        command_kind::HALT
                    },
                    from_cell: self.cells[me],
                    target_cell: d.target,
                    x,
                    y,
                    theta,
                    speed: self.speed,
                    dt: self.dt,
                    table_version: version,
                    weights_seq: seq,
                    decision_ns: now.mono.saturating_sub(self.last_progress_rx).as_nanos() as u64,
                    sent_ns: now.wall_ns,
                };
                out(ExecOutput::Send(cmd));
                self.last_sent = Some(cmd);
                self.waiting_since = now.mono;
                self.silence_reported = false;
                self.reported_wait = false;
            }
            Ok(None) => {
                if self.no_plan_reported != state {
                    out(ExecOutput::Note(ExecNote::NoPlan {
                        cells: self.cells[..robots].to_vec(),
                    }));
                    self.no_plan_reported = state;
                }
            }
            Err(e) => out(ExecOutput::Note(ExecNote::Lookup(e))),
        }
    }

    /// Tells the tracker to halt wherever it is (HALT_NOW), repeating the
    /// last command's stage and cells so the tracker knows where it stands.
    fn halt_now(&self, now: Clock, out: &mut impl FnMut(ExecOutput)) {
        let mut cmd = self.last_sent.unwrap_or(Command {
            robot: self.me as u32,
            ..Command::default()
        });
        cmd.kind = command_kind::HALT_NOW;
        cmd.sent_ns = now.wall_ns;
        out(ExecOutput::Send(cmd));
    }
}
