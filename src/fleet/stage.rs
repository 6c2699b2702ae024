//! The stage protocol of one robot's executor, as a pure state machine
//! (docs/design.md, "The executive").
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
    let (moves, target) = view
        .robot_step(state, g, me)
        .map_err(|e| TableLookupError::Corrupt {
            state,
            what: format!("entry {entry} {e}"),
        })?;
    debug_assert_eq!(cell, view.cell_of(state, me), "the state holds the robot's cell");
    Ok(Some(Decision {
        entry,
        moves,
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
        let mut weights = [0.0; MAX_FLEET_ROBOTS];
        weights.copy_from_slice(&c.weights[..MAX_FLEET_ROBOTS]);
        let slot = WeightsSlot {
            apply_at: c.apply_at_stage,
            seq: c.seq,
            weights,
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
        if r >= self.robots || p.stage_done > crate::fleet::ipc::MAX_STAGE {
            return;
        }
        // Newest by stage, then by send time: a report that arrives after a
        // later one of the same robot (reordered, duplicated) changes nothing.
        match &self.latest[r] {
            Some(old) if (old.stage_done, old.sent_ns) > (p.stage_done, p.sent_ns) => {}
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
            // from the cell it reports. HALTED stopped between cells on
            // stage k+1 and reports the cell it began it from: it stands at
            // boundary k, where the only decisions are those for stage k+1,
            // made already by every executor that was running (the same
            // ones: they are a function of the boundary); an executor
            // restarted meanwhile makes its own again and sends it, and its
            // halted robot goes on.
            lo = lo.min(p.stage_done);
            hi = hi.max(p.stage_done);
        }
        if hi > lo.saturating_add(1) {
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
            // A huge dt must not overflow the deadline (it then never passes).
            silence: silence.unwrap_or_else(|| {
                Duration::try_from_secs_f64((4.0 * meta.dt).max(2.0)).unwrap_or(Duration::MAX)
            }),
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
                    // Reporting again since the halt, or halted between cells
                    // on this stage (a tracker that stopped there says nothing
                    // more until it is told the stage again).
                    let back = p.sent_ns > self.halted_at_ns || p.status == progress_status::HALTED;
                    if back
                        && p.stage_done.checked_add(1) == Some(c.stage)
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

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::fleet::ipc::{control_kind, progress_status};
    use crate::table::TableView;

    /// The bytes of a table built in memory from a bundled scenario.
    pub fn table_bytes(scenario: &str) -> Vec<u8> {
        let text = std::fs::read_to_string(format!("{}/{scenario}", env!("CARGO_MANIFEST_DIR")))
            .expect("scenario file");
        let sc = crate::model::scenario::parse(scenario, &text).expect("valid scenario");
        let built = crate::build::build(&sc, Default::default(), &crate::progress::Silent).expect("builds");
        crate::table::to_bytes(built.parts())
    }

    fn at(ms: u64) -> Clock {
        Clock {
            mono: Duration::from_millis(ms),
            wall_ns: 1_000_000_000 + ms * 1_000_000,
        }
    }

    fn done(robot: u32, stage_done: u64, cell: u32, prev_cell: u32, now: Clock) -> Progress {
        Progress {
            stage_done,
            robot,
            cell,
            prev_cell,
            status: progress_status::DONE,
            sent_ns: now.wall_ns,
            ..Progress::default()
        }
    }

    fn weights(seq: u64, apply_at: u64, w: &[f64]) -> Control {
        let mut c = Control {
            seq,
            apply_at_stage: apply_at,
            kind: control_kind::WEIGHTS,
            count: w.len() as u32,
            ..Control::default()
        };
        c.weights[..w.len()].copy_from_slice(w);
        c
    }

    /// Steps a machine and returns what it said.
    fn step(m: &mut ExecutorMachine, view: &TableView<'_>, now: Clock) -> Vec<ExecOutput> {
        let mut out = Vec::new();
        m.step(view, 1, now, &mut |o| out.push(o));
        out
    }

    fn sent(out: &[ExecOutput]) -> Vec<Command> {
        out.iter()
            .filter_map(|o| match o {
                ExecOutput::Send(c) => Some(*c),
                _ => None,
            })
            .collect()
    }

    /// A fleet of executor machines with trackers that carry out every command
    /// at once: the protocol alone, in virtual time.
    struct Fleet<'a> {
        view: TableView<'a>,
        machines: Vec<ExecutorMachine>,
        cells: Vec<u32>,
        stage_done: Vec<u64>,
        /// Every command sent, in order, per robot.
        log: Vec<Vec<Command>>,
        now_ms: u64,
    }

    impl<'a> Fleet<'a> {
        fn new(bytes: &'a [u8]) -> Fleet<'a> {
            let view = TableView::parse(bytes).expect("table parses");
            let n = view.robots();
            let machines: Vec<ExecutorMachine> = view
                .meta()
                .robots
                .iter()
                .map(|r| ExecutorMachine::new(view.meta(), &r.name, None, at(0)).expect("robot in table"))
                .collect();
            let cells: Vec<u32> = (0..n).map(|i| view.cell_of(view.start_state(), i)).collect();
            let mut f = Fleet {
                view,
                machines,
                cells,
                stage_done: vec![0; n],
                log: vec![Vec::new(); n],
                now_ms: 0,
            };
            for r in 0..n {
                f.report(r, f.cells[r]);
            }
            f
        }

        fn report(&mut self, r: usize, prev: u32) {
            let p = done(r as u32, self.stage_done[r], self.cells[r], prev, at(self.now_ms));
            for m in &mut self.machines {
                m.progress(p, at(self.now_ms));
            }
        }

        /// Steps every machine once and carries out the commands; false when
        /// nobody was told anything new.
        fn round(&mut self) -> bool {
            self.now_ms += 10;
            let mut any = false;
            for i in 0..self.machines.len() {
                let out = step(&mut self.machines[i], &self.view, at(self.now_ms));
                for c in sent(&out) {
                    assert_eq!(c.robot as usize, i, "a machine commands only its own robot");
                    if c.kind != command_kind::HALT_NOW && c.stage == self.stage_done[i] + 1 {
                        any = true;
                        self.log[i].push(c);
                        let prev = self.cells[i];
                        self.cells[i] = c.target_cell;
                        self.stage_done[i] = c.stage;
                        self.report(i, prev);
                    }
                }
            }
            any
        }

        fn run(&mut self) {
            for _ in 0..1000 {
                if !self.round() {
                    return;
                }
            }
            panic!("the fleet did not settle in 1000 rounds");
        }

        /// Per robot, the last stage at which it moved (its loss on fixed paths).
        fn losses(&self) -> Vec<u32> {
            self.log
                .iter()
                .map(|l| {
                    l.iter()
                        .filter(|c| c.kind == command_kind::MOVE)
                        .map(|c| c.stage as u32)
                        .max()
                        .unwrap_or(0)
                })
                .collect()
        }
    }

    fn planned(view: &TableView<'_>, weights: &[f64]) -> Vec<u32> {
        let s = view.start_state();
        let e = crate::table::select::select(view, s, weights)
            .expect("lookup")
            .expect("a plan");
        view.losses(view.entry_index(s, e).expect("entry"))
    }

    #[test]
    fn the_barrier_waits_for_every_robot_before_the_first_stage() {
        let bytes = table_bytes("scenarios/crossing.json");
        let view = TableView::parse(&bytes).expect("table");
        let mut m = ExecutorMachine::new(view.meta(), "r0", None, at(0)).expect("r0");
        m.progress(done(0, 0, 0, 0, at(1)), at(1));
        assert!(
            sent(&step(&mut m, &view, at(2))).is_empty(),
            "r1 has not reported yet"
        );
        m.progress(done(1, 0, 0, 0, at(3)), at(3));
        let cmds = sent(&step(&mut m, &view, at(4)));
        assert_eq!(cmds.len(), 1);
        assert_eq!((cmds[0].stage, cmds[0].robot, cmds[0].from_cell), (1, 0, 0));
    }

    #[test]
    fn a_late_robot_makes_the_others_hold() {
        let bytes = table_bytes("scenarios/crossing.json");
        let view = TableView::parse(&bytes).expect("table");
        let mut m = ExecutorMachine::new(view.meta(), "r0", None, at(0)).expect("r0");
        m.progress(done(0, 0, 0, 0, at(1)), at(1));
        m.progress(done(1, 0, 0, 0, at(1)), at(1));
        let first = sent(&step(&mut m, &view, at(2)));
        assert_eq!(first[0].stage, 1);
        // r0 finishes stage 1; r1 is late.
        m.progress(done(0, 1, first[0].target_cell, 0, at(500)), at(500));
        for t in [600, 800, 1200] {
            assert!(
                sent(&step(&mut m, &view, at(t))).is_empty(),
                "no stage 2 while r1 is on stage 1 (t = {t} ms)"
            );
        }
        // A robot more than one stage ahead of another is no boundary either.
        m.progress(done(1, 1, 1, 0, at(1300)), at(1300));
        let second = sent(&step(&mut m, &view, at(1310)));
        assert_eq!(second.len(), 1);
        assert_eq!(second[0].stage, 2);
    }

    #[test]
    fn a_silent_tracker_is_halted_and_its_stage_sent_again_when_it_is_back() {
        let bytes = table_bytes("scenarios/crossing.json");
        let view = TableView::parse(&bytes).expect("table");
        let mut m = ExecutorMachine::new(view.meta(), "r0", Some(Duration::from_secs(2)), at(0)).expect("r0");
        m.progress(done(0, 0, 0, 0, at(1)), at(1));
        m.progress(done(1, 0, 0, 0, at(1)), at(1));
        let cmd = sent(&step(&mut m, &view, at(10)))[0];
        assert!(
            sent(&step(&mut m, &view, at(1500))).is_empty(),
            "inside the deadline nothing happens"
        );
        let out = step(&mut m, &view, at(2100));
        let halts = sent(&out);
        assert_eq!(halts.len(), 1);
        assert_eq!(halts[0].kind, command_kind::HALT_NOW);
        assert_eq!(
            halts[0].stage, cmd.stage,
            "the halt names the stage it interrupts"
        );
        assert!(out
            .iter()
            .any(|o| matches!(o, ExecOutput::Note(ExecNote::TrackerSilent { stage: 1, .. }))));
        assert!(sent(&step(&mut m, &view, at(2500))).is_empty(), "halted once");
        // The tracker reports again (restarted), without having done stage 1.
        m.progress(done(0, 0, 0, 0, at(3000)), at(3000));
        let again = sent(&step(&mut m, &view, at(3010)));
        assert_eq!(again.len(), 1);
        assert_eq!(
            (again[0].stage, again[0].kind, again[0].target_cell),
            (cmd.stage, cmd.kind, cmd.target_cell)
        );
    }

    #[test]
    fn a_tracker_halted_between_cells_gets_its_stage_again_without_reporting_anew() {
        // Found by the soak: the tracker reported HALTED before the executor's
        // own silence deadline passed; after the deadline it said nothing more,
        // and the stage was never sent again.
        let bytes = table_bytes("scenarios/crossing.json");
        let view = TableView::parse(&bytes).expect("table");
        let mut m = ExecutorMachine::new(view.meta(), "r0", Some(Duration::from_secs(2)), at(0)).expect("r0");
        m.progress(done(0, 0, 0, 0, at(1)), at(1));
        m.progress(done(1, 0, 0, 0, at(1)), at(1));
        let cmd = sent(&step(&mut m, &view, at(10)))[0];
        let halted = Progress {
            status: progress_status::HALTED,
            ..done(0, 0, 0, 0, at(100))
        };
        m.progress(halted, at(100));
        let out = step(&mut m, &view, at(2100));
        let cmds = sent(&out);
        assert_eq!(cmds.first().map(|c| c.kind), Some(command_kind::HALT_NOW));
        let again = cmds
            .iter()
            .find(|c| c.kind != command_kind::HALT_NOW)
            .copied()
            .or_else(|| sent(&step(&mut m, &view, at(2110))).first().copied());
        assert_eq!(
            again.map(|c| (c.stage, c.target_cell)),
            Some((cmd.stage, cmd.target_cell)),
            "{out:?}"
        );
    }

    #[test]
    fn on_a_coordinated_table_every_robots_decision_is_its_next_cell_on_its_groups_plan() {
        // The 12-robot crossing grid, one component cut into groups of 3
        // (one level) and of 1 (over levels): along the selected schedule,
        // each robot's decision moves it to its next cell of the plan, or
        // holds it where the plan does.
        let scenario = "tests/data/groups/crossing-grid.json";
        let text = std::fs::read_to_string(format!("{}/{scenario}", env!("CARGO_MANIFEST_DIR")))
            .expect("scenario file");
        let sc = crate::model::scenario::parse(scenario, &text).expect("valid scenario");
        for size in [None, Some(1)] {
            let bytes =
                crate::build::groups::fleet_bytes(&sc, Default::default(), size, &crate::progress::Silent)
                    .expect("builds");
            let view = TableView::parse(&bytes).expect("parses");
            assert!(view.unit_plans().is_some(), "{size:?}: a coordinated table");
            let mut state = view.start_state();
            let mut stages = 0;
            while !view.is_goal_state(state) {
                let entry = crate::table::select::select(&view, state, &sc.weights)
                    .expect("lookup")
                    .expect("a plan");
                let (next, _) = view
                    .follow(state, entry)
                    .expect("follow")
                    .expect("not at the goal");
                for r in 0..view.meta().robots.len() {
                    let (now, then) = (view.cell_of(state, r), view.cell_of(next, r));
                    let d = decide(&view, state, r, now, &sc.weights)
                        .expect("lookup")
                        .expect("a plan");
                    assert_eq!(d.target, then, "{size:?} stage {} robot {r}", stages + 1);
                    assert_eq!(d.moves, then != now);
                    assert_eq!(d.pose, view.pose(r, d.target));
                }
                state = next;
                stages += 1;
            }
            assert!(
                stages >= 28,
                "{size:?}: every lane has 29 cells, got {stages} stages"
            );
        }
    }

    #[test]
    fn the_fleet_runs_to_the_planned_losses() {
        let bytes = table_bytes("scenarios/crossing.json");
        let mut f = Fleet::new(&bytes);
        f.run();
        let goal: Vec<u32> = (0..2).map(|i| f.view.goal_cell(i)).collect();
        assert_eq!(f.cells, goal, "every robot at its goal");
        assert_eq!(f.losses(), planned(&f.view, &f.view.meta().weights.clone()));
    }

    #[test]
    fn an_executor_rebuilt_mid_run_from_observed_progress_makes_the_same_decisions() {
        let bytes = table_bytes("scenarios/demo-three-crossing.json");
        let mut whole = Fleet::new(&bytes);
        whole.run();
        for rebuild_at in [1u64, 4, 9] {
            let mut f = Fleet::new(&bytes);
            while f.stage_done.iter().min().copied().unwrap_or(0) < rebuild_at {
                assert!(f.round(), "the run ended before stage {rebuild_at}");
            }
            // Executor 1 restarts with its state lost; it hears each robot's
            // newest progress again (as iceoryx2's history gives it).
            let name = f.view.meta().robots[1].name.clone();
            let mut fresh = ExecutorMachine::new(f.view.meta(), &name, None, at(f.now_ms)).expect("robot");
            for r in 0..f.cells.len() {
                fresh.progress(
                    done(r as u32, f.stage_done[r], f.cells[r], f.cells[r], at(f.now_ms)),
                    at(f.now_ms),
                );
            }
            f.machines[1] = fresh;
            f.run();
            let key = |l: &Vec<Command>| {
                l.iter()
                    .map(|c| (c.stage, c.kind, c.target_cell))
                    .collect::<Vec<_>>()
            };
            for r in 0..f.cells.len() {
                assert_eq!(
                    key(&f.log[r]),
                    key(&whole.log[r]),
                    "robot {r}, executor 1 rebuilt at stage {rebuild_at}"
                );
            }
        }
    }

    #[test]
    fn a_weight_change_for_stage_k_is_applied_at_k_by_every_machine() {
        let bytes = table_bytes("scenarios/crossing.json");
        let mut base = Fleet::new(&bytes);
        base.run();
        let mut f = Fleet::new(&bytes);
        let k = 3;
        let change = weights(7, k, &[1.0, 10.0]);
        for m in &mut f.machines {
            m.control(&change, at(0), &mut |_| {});
        }
        f.run();
        for (r, log) in f.log.iter().enumerate() {
            for c in log {
                let expect = if c.stage >= k { 7 } else { 0 };
                assert_eq!(c.weights_seq, expect, "robot {r} stage {}", c.stage);
            }
        }
        assert_ne!(f.losses(), base.losses(), "priority to r1 changes the plan");
        assert!(
            f.losses()[1] < base.losses()[1],
            "r1 arrives earlier: {:?} vs {:?}",
            f.losses(),
            base.losses()
        );
    }

    #[test]
    fn a_weight_change_that_arrives_late_applies_from_the_next_undecided_stage() {
        let bytes = table_bytes("scenarios/crossing.json");
        let mut f = Fleet::new(&bytes);
        for _ in 0..4 {
            f.round();
        }
        let next = f.machines[0].last_sent().expect("commanded").stage + 1;
        let mut notes = Vec::new();
        f.machines[0].control(&weights(9, 1, &[1.0, 10.0]), at(f.now_ms), &mut |o| notes.push(o));
        assert!(
            matches!(notes.as_slice(), [ExecOutput::Note(ExecNote::LateWeights { apply_at: 1, from })] if *from == next),
            "{notes:?}"
        );
    }

    #[test]
    fn duplicated_reordered_and_stale_progress_are_harmless() {
        let bytes = table_bytes("scenarios/crossing.json");
        let mut whole = Fleet::new(&bytes);
        whole.run();
        let mut f = Fleet::new(&bytes);
        let mut history: Vec<Progress> = Vec::new();
        for _ in 0..200 {
            // Replay every earlier report again, newest first, before each round.
            for p in history.iter().rev() {
                for m in &mut f.machines {
                    m.progress(*p, at(f.now_ms));
                }
            }
            for r in 0..f.cells.len() {
                history.push(done(
                    r as u32,
                    f.stage_done[r],
                    f.cells[r],
                    f.cells[r],
                    at(f.now_ms),
                ));
            }
            if !f.round() {
                break;
            }
        }
        let key = |l: &Vec<Command>| {
            l.iter()
                .map(|c| (c.stage, c.kind, c.target_cell))
                .collect::<Vec<_>>()
        };
        for r in 0..f.cells.len() {
            assert_eq!(key(&f.log[r]), key(&whole.log[r]), "robot {r}");
            let stages: Vec<u64> = f.log[r].iter().map(|c| c.stage).collect();
            assert_eq!(
                stages,
                (1..=stages.len() as u64).collect::<Vec<_>>(),
                "each stage commanded once, in order"
            );
        }
    }

    #[test]
    fn an_older_report_of_the_same_stage_arriving_late_does_not_hide_a_newer_one() {
        let bytes = table_bytes("scenarios/crossing.json");
        let view = TableView::parse(&bytes).expect("table");
        let mut m = ExecutorMachine::new(view.meta(), "r0", Some(Duration::from_secs(2)), at(0)).expect("r0");
        m.progress(done(0, 0, 0, 0, at(1)), at(1));
        m.progress(done(1, 0, 0, 0, at(1)), at(1));
        sent(&step(&mut m, &view, at(10)));
        let moving = Progress {
            status: progress_status::MOVING,
            ..done(0, 0, 0, 0, at(20))
        };
        let halted = Progress {
            status: progress_status::HALTED,
            ..done(0, 0, 0, 0, at(30))
        };
        m.progress(halted, at(40));
        m.progress(moving, at(50)); // sent before the halt, delivered after it
        let cmds = sent(&step(&mut m, &view, at(2100)));
        assert!(
            cmds.iter()
                .any(|c| c.kind != command_kind::HALT_NOW && c.stage == 1),
            "the robot is known halted, so its stage is sent again: {cmds:?}"
        );
    }

    #[test]
    fn progress_from_an_unknown_robot_index_is_ignored() {
        let bytes = table_bytes("scenarios/crossing.json");
        let view = TableView::parse(&bytes).expect("table");
        let mut m = ExecutorMachine::new(view.meta(), "r0", None, at(0)).expect("r0");
        m.progress(done(0, 0, 0, 0, at(1)), at(1));
        m.progress(done(7, 0, 0, 0, at(1)), at(1));
        assert!(
            sent(&step(&mut m, &view, at(2))).is_empty(),
            "robot 7 does not stand in for r1"
        );
    }

    #[test]
    fn a_new_table_version_is_taken_only_for_the_same_scenario_and_robots() {
        let bytes = table_bytes("scenarios/crossing.json");
        let view = TableView::parse(&bytes).expect("table");
        let mut m = ExecutorMachine::new(view.meta(), "r0", None, at(0)).expect("r0");
        let mut out = Vec::new();
        assert!(m.offer_table(view.meta(), 2, &mut |o| out.push(o)));
        assert!(matches!(
            out.as_slice(),
            [ExecOutput::Note(ExecNote::SwitchedTable { version: 2 })]
        ));
        let mut other = view.meta().clone();
        other.scenario_hash ^= 1;
        out.clear();
        assert!(!m.offer_table(&other, 3, &mut |o| out.push(o)));
        assert!(matches!(
            out.as_slice(),
            [ExecOutput::Note(ExecNote::RefusedTable { version: 3, .. })]
        ));
        let mut renamed = view.meta().clone();
        renamed.robots[1].name = "someone-else".into();
        assert!(!m.offer_table(&renamed, 4, &mut |_| {}));
    }

    #[test]
    fn a_table_version_swap_mid_run_keeps_the_plan() {
        let bytes = table_bytes("scenarios/crossing.json");
        let again = table_bytes("scenarios/crossing.json");
        let mut whole = Fleet::new(&bytes);
        whole.run();
        let mut f = Fleet::new(&bytes);
        for _ in 0..3 {
            f.round();
        }
        let v2 = TableView::parse(&again).expect("table");
        for m in &mut f.machines {
            assert!(m.offer_table(v2.meta(), 2, &mut |_| {}));
        }
        f.view = v2;
        f.run();
        let key = |l: &Vec<Command>| {
            l.iter()
                .map(|c| (c.stage, c.kind, c.target_cell))
                .collect::<Vec<_>>()
        };
        for r in 0..f.cells.len() {
            assert_eq!(key(&f.log[r]), key(&whole.log[r]), "robot {r}");
        }
    }

    #[test]
    fn stop_halts_the_robot_then_exits() {
        let bytes = table_bytes("scenarios/crossing.json");
        let view = TableView::parse(&bytes).expect("table");
        let mut m = ExecutorMachine::new(view.meta(), "r1", None, at(0)).expect("r1");
        let stop = Control {
            kind: control_kind::STOP,
            ..Control::default()
        };
        let mut out = Vec::new();
        m.control(&stop, at(5), &mut |o| out.push(o));
        assert!(
            matches!(out.first(), Some(ExecOutput::Send(c)) if c.kind == command_kind::HALT_NOW && c.robot == 1)
        );
        assert!(matches!(out.last(), Some(ExecOutput::Exit(ExecExit::Stopped))));
    }

    #[test]
    fn an_unknown_robot_is_refused_naming_the_known_ones() {
        let bytes = table_bytes("scenarios/crossing.json");
        let view = TableView::parse(&bytes).expect("table");
        let e = ExecutorMachine::new(view.meta(), "r9", None, at(0)).expect_err("no r9");
        assert_eq!(
            e.to_string(),
            "robot \"r9\" is not in the fleet's table (robots: r0, r1)"
        );
    }
}
