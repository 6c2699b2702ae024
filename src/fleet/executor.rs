//! The executor daemon of one robot (docs/design.md, "The executive"): attaches to the fleet's
//! table in shared memory, follows every robot's progress, and at each stage
//! boundary tells its own robot's tracker to move or halt.
//!
//! The stage protocol itself is [`ExecutorMachine`] (in
//! [`crate::fleet::stage`]); this module is the thin I/O loop around it:
//! wait on the fleet's event service, drain every subscriber into the
//! machine, let it step, and send what it returns.
//!
//! What the machine is fed is checked first:
//! - **The table.** Attaching parses the sample's header and metadata (their
//!   checksums included) in time independent of its size; the body checksum
//!   is then computed a slice per pass of the loop, and the machine decides
//!   from a table only once all three checksums have matched. A sample that
//!   fails is refused, naming its version and the checksum: the executor
//!   keeps waiting for a valid table, or keeps the one it has. A new version
//!   must be newer than the one in use and is verified the same way while
//!   the fleet runs on the current one.
//! - **Peers.** Progress and control come from any process of the fleet, so
//!   a foreign or buggy one is ignored, with a log line (repeats rate-limited):
//!   progress that names another robot than the service it came on, a cell
//!   the robot does not have or an unknown status; progress for a stage no
//!   tracker can have finished yet (more than one past a robot's known
//!   stage, or past the stage after this robot's last command), or older
//!   than the robot's newest report; weight changes for another fleet size
//!   or with weights that are not positive; control messages of unknown kind.
//!
//! The per-stage path (drain messages, look up, select, send) works on
//! fixed-size arrays and allocates nothing.

use std::fmt;
use std::time::{Duration, Instant};

use crate::fleet::ipc::{
    self, control_kind, progress_status, AttachedTable, BodyCheck, Command, Control, IpcError, Progress,
    Receiver, Sender, TableReceiver, Wakeup, MAX_FLEET_ROBOTS, MAX_WEIGHTS,
};
pub use crate::fleet::stage::UnknownRobot;
pub use crate::fleet::stage::{decide, Decision, ExecExit};
use crate::fleet::stage::{Clock, ExecOutput, ExecutorMachine};
use crate::table::select::check_weights;
use crate::table::TableMeta;

/// How an executor is started.
#[derive(Clone, Debug)]
pub struct ExecOptions {
    /// Fleet name (scopes every service).
    pub fleet: String,
    /// Robot name, as in the scenario.
    pub robot: String,
    /// How long the tracker may stay silent on a command before its robot is
    /// halted where it is (default: 4 stages, at least 2 s).
    pub silence: Option<Duration>,
}

/// Why an executor could not run.
#[derive(Debug, thiserror::Error)]
pub enum ExecutorError {
    /// Shared-memory failure.
    #[error(transparent)]
    Ipc(#[from] IpcError),
    /// The fleet's table does not list this robot.
    #[error(transparent)]
    UnknownRobot(#[from] UnknownRobot),
    /// The fleet name is unusable.
    #[error(transparent)]
    BadFleet(#[from] crate::fleet::ipc::FleetNameError),
}

fn say(robot: &str, msg: fmt::Arguments<'_>) {
    eprintln!("paracord exec {robot}: {msg}");
}

/// Bytes of table body checksummed per pass of the loop: a few milliseconds
/// at most, so messages keep being drained while a large table is verified.
const CHECK_SLICE: usize = 16 << 20;

/// Most control messages kept for the machine while the first table is
/// awaited (it keeps 8 weight changes; the newest count).
const HEARD_MAX: usize = 32;

/// The machines' clock, read from the system.
pub(crate) struct SystemClock(Instant);

impl SystemClock {
    pub(crate) fn start() -> SystemClock {
        SystemClock(Instant::now())
    }

    pub(crate) fn now(&self) -> Clock {
        Clock {
            mono: self.0.elapsed(),
            wall_ns: ipc::now_ns(),
        }
    }
}

/// A table whose checksums all matched, and the machine made from it.
struct Ready {
    table: AttachedTable,
    machine: ExecutorMachine,
}

/// Waits for the first table and verifies it; a table that fails is refused
/// and the next one waited for. Control messages heard meanwhile are kept in
/// `heard` for the machine; a STOP or a signal ends the wait (`Err` inside).
fn first_table(
    opts: &ExecOptions,
    wake: &Wakeup,
    tables: &TableReceiver,
    control: &Receiver<Control>,
    clock: &SystemClock,
    heard: &mut Vec<Control>,
) -> Result<Result<Ready, ExecExit>, ExecutorError> {
    let mut stopped = false;
    let mut keep = |c: Control, stopped: &mut bool| {
        *stopped |= c.kind == control_kind::STOP;
        if heard.len() >= HEARD_MAX {
            heard.remove(0);
        }
        heard.push(c);
    };
    loop {
        let mut told = Duration::from_secs(2);
        let table = tables.wait_for(wake, |waited, refused| {
            if let Some(r) = refused {
                say(&opts.robot, format_args!("{r}; waiting for a valid table"));
            }
            if waited >= told {
                say(
                    &opts.robot,
                    format_args!(
                        "waiting for the table of fleet {:?} (is `paracord publish TABLE --fleet {}` running?)",
                        opts.fleet, opts.fleet
                    ),
                );
                told = waited + Duration::from_secs(10);
            }
            control.drain(|c| keep(c, &mut stopped))?;
            Ok::<_, IpcError>(stopped)
        })?;
        let Some(table) = table else {
            return Ok(Err(if stopped {
                ExecExit::Stopped
            } else {
                ExecExit::Signal
            }));
        };
        if table.fleet().group_of(&opts.robot).is_none() {
            return Err(UnknownRobot {
                robot: opts.robot.clone(),
                known: table.fleet().robot_names().join(", "),
            }
            .into());
        }
        let machine = ExecutorMachine::new(table.layout().meta(), &opts.robot, opts.silence, clock.now())?;
        let meta = table.layout().meta();
        say(
            &opts.robot,
            format_args!(
                "attached table version {} of scenario {:?} ({} robots, {} states, {} bytes) in {:.1} ms",
                table.version(),
                meta.scenario,
                meta.robots.len(),
                meta.states,
                table.bytes().len(),
                clock.now().mono.as_secs_f64() * 1e3
            ),
        );
        let mut check = table.body_check();
        let verdict = loop {
            if let Some(v) = table.check_body(&mut check, CHECK_SLICE) {
                break v;
            }
            if wake.wait(Duration::ZERO)?.signal {
                return Ok(Err(ExecExit::Signal));
            }
            control.drain(|c| keep(c, &mut stopped))?;
            if stopped {
                return Ok(Err(ExecExit::Stopped));
            }
        };
        match verdict {
            Ok(took) => {
                say(
                    &opts.robot,
                    format_args!(
                        "verified table version {} (header, metadata and body checksums) in {:.1} ms",
                        table.version(),
                        took.as_secs_f64() * 1e3
                    ),
                );
                return Ok(Ok(Ready { table, machine }));
            }
            Err(r) => say(&opts.robot, format_args!("{r}; waiting for a valid table")),
        }
    }
}

/// Runs the executor of one robot until STOP or a termination signal.
pub fn run(opts: &ExecOptions) -> Result<ExecExit, ExecutorError> {
    ipc::check_fleet_name(&opts.fleet)?;
    ipc::check_room_to_start(&format!("starting the executor of robot {:?}", opts.robot))?;
    let node = ipc::node(&opts.fleet, &format!("exec.{}", opts.robot))?;
    let wake = Wakeup::new(&node, &opts.fleet)?;
    let tables = TableReceiver::for_robot(&node, &opts.fleet, &opts.robot)?;
    let control = Receiver::new(ipc::control_service(&node, &opts.fleet)?, "control")?;
    // 1. A table whose every checksum matched.
    let clock = SystemClock::start();
    let mut heard = Vec::new();
    let Ready {
        mut table,
        mut machine,
    } = match first_table(opts, &wake, &tables, &control, &clock, &mut heard)? {
        Ok(ready) => ready,
        Err(x) => return Ok(x),
    };

    // 2. The fleet's topics.
    let meta = table.layout().meta();
    let commands = Sender::new(ipc::command_service(&node, &opts.fleet, &opts.robot)?, "command")?;
    let mut progress: Vec<Receiver<Progress>> = Vec::with_capacity(meta.robots.len());
    for r in &meta.robots {
        progress.push(Receiver::new(
            ipc::progress_service(&node, &opts.fleet, &r.name)?,
            "progress",
        )?);
    }
    let fleet = table.fleet();
    let mut gate = Gate::of_group(
        meta,
        &opts.robot,
        fleet.robot_names().len(),
        &fleet.groups()[table.group()].robots,
    );
    wake.notify(ipc::EV_HELLO)?;

    // 3. The loop: drain everything into the machine, step it, send what it says.
    let mut outbox = Outbox {
        robot: &opts.robot,
        commands: &commands,
        wake: &wake,
        exit: None,
        failed: None,
    };
    for c in heard.drain(..) {
        if let Some(c) = gate.control(&c) {
            machine.control(&c, clock.now(), &mut |o| outbox.put(o));
        }
    }
    // A newer table version being verified while the fleet runs on `table`.
    let mut candidate: Option<(AttachedTable, BodyCheck)> = None;
    let mut last_clean = Instant::now();
    let mut woke = ipc::Woke::default();
    loop {
        if woke.signal {
            machine.signal(clock.now(), &mut |o| outbox.put(o));
        }
        if woke.hello || wake.drain(ipc::EV_HELLO)? {
            commands.update_connections()?;
        }
        control.drain(|c| {
            if let Some(c) = gate.control(&c) {
                machine.control(&c, clock.now(), &mut |o| outbox.put(o));
            }
        })?;
        if let Some(new) = tables.poll()? {
            match new {
                Err(refused) => gate.complain(
                    Complaint::Table,
                    format_args!("{refused}; keeping table version {}", table.version()),
                ),
                Ok(t) if t.version() == table.version() => gate.complain(
                    Complaint::Table,
                    format_args!(
                        "table version {} published again (a restarted publisher, or another process); keeping the one attached",
                        t.version()
                    ),
                ),
                Ok(t) if t.version() < table.version() => gate.complain(
                    Complaint::Table,
                    format_args!(
                        "table version {} ignored: this executor runs version {} (versions only increase)",
                        t.version(),
                        table.version()
                    ),
                ),
                Ok(t)
                    if candidate
                        .as_ref()
                        .is_some_and(|(c, _)| t.version() <= c.version()) =>
                {
                    gate.complain(
                        Complaint::Table,
                        format_args!(
                            "table version {} ignored: version {} is being verified (versions only increase)",
                            t.version(),
                            candidate.as_ref().map_or(0, |(c, _)| c.version())
                        ),
                    )
                }
                Ok(t) => {
                    let check = t.body_check();
                    if let Some((old, _)) = candidate.replace((t, check)) {
                        say(
                            &opts.robot,
                            format_args!(
                                "table version {} was replaced by a newer one before it was verified",
                                old.version()
                            ),
                        );
                    }
                }
            }
        }
        let finished = match candidate.as_mut() {
            Some((t, check)) => t.check_body(check, CHECK_SLICE),
            None => None,
        };
        // `candidate` is taken only once its check has finished.
        if let Some((verdict, (t, _))) = finished.and_then(|v| candidate.take().map(|c| (v, c))) {
            match verdict {
                Ok(took) => {
                    say(
                        &opts.robot,
                        format_args!(
                            "verified table version {} (header, metadata and body checksums) in {:.1} ms",
                            t.version(),
                            took.as_secs_f64() * 1e3
                        ),
                    );
                    if machine.offer_table(t.layout().meta(), t.version(), &mut |o| outbox.put(o)) {
                        table = t;
                    }
                }
                Err(r) => gate.complain(
                    Complaint::Table,
                    format_args!("{r}; keeping table version {}", table.version()),
                ),
            }
        }
        for (i, rx) in progress.iter().enumerate() {
            rx.drain(|p| gate.offer(i, p))?;
        }
        let last = machine.last_sent().map(|c| c.stage);
        gate.judge(last, |p| machine.progress(p, clock.now()));
        if outbox.exit.is_none() {
            let view = table.view().map_err(|e| {
                say(&opts.robot, format_args!("table unusable: {e}; holding"));
                ExecutorError::Ipc(IpcError {
                    what: "reading the table".into(),
                    detail: e.to_string(),
                })
            })?;
            machine.step(&view, table.version(), clock.now(), &mut |o| outbox.put(o));
        }
        if let Some(e) = outbox.failed.take() {
            return Err(e.into());
        }
        if let Some(x) = outbox.exit {
            return Ok(x);
        }

        // Dead-node cleanup lists directories and allocates; the publisher does
        // it every second, executors only as a fallback.
        if last_clean.elapsed() > Duration::from_secs(5) {
            let cleaned = ipc::clean_dead_nodes(&node);
            if cleaned > 0 {
                say(
                    &opts.robot,
                    format_args!("removed the resources of {cleaned} dead process(es)"),
                );
            }
            last_clean = Instant::now();
        }
        // While a table is being verified, only look for messages between slices.
        let wait = if candidate.is_some() {
            Duration::ZERO
        } else {
            Duration::from_millis(250)
        };
        woke = wake.wait(wait)?;
    }
}

/// Carries out what the machine returns: commands sent (and the tracker
/// woken), notes logged, the exit and the first send failure kept.
struct Outbox<'a> {
    robot: &'a str,
    commands: &'a Sender<Command>,
    wake: &'a Wakeup,
    exit: Option<ExecExit>,
    failed: Option<IpcError>,
}

impl Outbox<'_> {
    fn put(&mut self, o: ExecOutput) {
        match o {
            ExecOutput::Send(cmd) => {
                if let Err(e) = self
                    .commands
                    .send(cmd)
                    .and_then(|()| self.wake.notify(ipc::EV_COMMAND))
                {
                    self.failed.get_or_insert(e);
                }
            }
            ExecOutput::Note(n) => say(self.robot, format_args!("{n}")),
            ExecOutput::Exit(x) => self.exit = Some(x),
        }
    }
}

// ---------------------------------------------------------------------------
// What peers send, checked before the machine sees it
// ---------------------------------------------------------------------------

/// The kinds of message ignored, each with its own log rate limit.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Complaint {
    /// Progress naming another robot than the service it came on.
    WrongRobot,
    /// Progress naming a cell the robot does not have, or an unknown status.
    Malformed,
    /// Progress older than the robot's newest report.
    Stale,
    /// Progress for a stage no tracker can have finished yet.
    Ahead,
    /// More progress waiting to be judged than a fleet ever sends.
    Overflow,
    /// A weight change for another fleet size or with unusable weights.
    Weights,
    /// A control message of a kind this executor does not know.
    UnknownControl,
    /// A table sample refused or ignored.
    Table,
}

const COMPLAINTS: usize = 8;

/// A kind of complaint is logged at most [`COMPLAINT_BURST`] times per this
/// long; the next line of that kind says how many were left unsaid.
const COMPLAINT_EVERY: Duration = Duration::from_secs(5);

/// Lines of one kind of complaint per [`COMPLAINT_EVERY`].
const COMPLAINT_BURST: u32 = 3;

/// Most progress reports kept waiting for the reports of other robots.
const PENDING_MAX: usize = 64;

/// A progress report not yet handed to the machine.
#[derive(Clone, Copy, Debug)]
struct Pending {
    /// Service it came on (= the robot index it names).
    robot: usize,
    p: Progress,
    /// Passes of the loop it has waited.
    passes: u32,
}

/// How a report relates to what the fleet has reported so far.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Verdict {
    /// Possible: hand it to the machine.
    Accept,
    /// Older than the robot's newest report.
    Stale {
        /// The robot's newest stage.
        newest: u64,
    },
    /// A robot has not reported anything yet: it cannot be judged.
    Wait,
    /// No tracker can have finished that stage yet.
    Ahead {
        /// The highest stage any robot can have finished.
        bound: u64,
    },
}

/// Checks what peers send before the machine sees it. A genuine tracker
/// reports stage k only after its executor commanded it, which happens only
/// once every robot has reported stage k-1; so no genuine report is more than
/// one stage ahead of any robot's, nor more than one past this executor's last
/// command. Progress is judged after every service has been drained (a
/// report whose stage needs another robot's report waits one more pass for
/// it), in arrival order.
struct Gate {
    robot: String,
    names: Vec<String>,
    /// Robots in the fleet: more than in the table when it is one group's
    /// table of a table set.
    fleet_robots: usize,
    /// Per robot of the table, its index in the fleet (weight changes list
    /// every robot of the fleet).
    in_fleet: Vec<usize>,
    cells: [u32; MAX_FLEET_ROBOTS],
    robots: usize,
    /// Per robot, the newest stage handed to the machine.
    accepted: [Option<u64>; MAX_FLEET_ROBOTS],
    pending: Vec<Pending>,
    /// Per kind of complaint: when its current window began, and how many
    /// lines it has had in it.
    said: [Option<(Instant, u32)>; COMPLAINTS],
    unsaid: [u64; COMPLAINTS],
}

impl Gate {
    /// The gate of `robot` deciding from `meta`, one group's table in a
    /// fleet of `fleet_robots` whose robot i is the fleet's `in_fleet[i]`.
    fn of_group(meta: &TableMeta, robot: &str, fleet_robots: usize, in_fleet: &[usize]) -> Gate {
        Gate {
            fleet_robots,
            in_fleet: in_fleet.to_vec(),
            ..Gate::new(meta, robot)
        }
    }

    fn new(meta: &TableMeta, robot: &str) -> Gate {
        let robots = meta.robots.len().min(MAX_FLEET_ROBOTS);
        let mut cells = [0; MAX_FLEET_ROBOTS];
        for (c, r) in cells.iter_mut().zip(&meta.robots) {
            *c = r.cells;
        }
        Gate {
            robot: robot.to_string(),
            names: meta.robots.iter().map(|r| r.name.clone()).collect(),
            fleet_robots: robots,
            in_fleet: (0..robots).collect(),
            cells,
            robots,
            accepted: [None; MAX_FLEET_ROBOTS],
            pending: Vec::with_capacity(PENDING_MAX),
            said: [None; COMPLAINTS],
            unsaid: [0; COMPLAINTS],
        }
    }

    /// Logs a complaint, at most [`COMPLAINT_BURST`] times per
    /// [`COMPLAINT_EVERY`] for its kind.
    fn complain(&mut self, kind: Complaint, msg: fmt::Arguments<'_>) {
        let k = kind as usize;
        let window = match self.said[k] {
            Some((since, lines)) if since.elapsed() < COMPLAINT_EVERY => (since, lines),
            _ => (Instant::now(), 0),
        };
        if window.1 >= COMPLAINT_BURST {
            self.unsaid[k] += 1;
            return;
        }
        let unsaid = std::mem::take(&mut self.unsaid[k]);
        self.said[k] = Some((window.0, window.1 + 1));
        if unsaid > 0 {
            say(
                &self.robot,
                format_args!("{msg} (and {unsaid} more like it since the last such line)"),
            );
        } else {
            say(&self.robot, msg);
        }
    }

    /// What the machine should see of control message `c`, if anything: a
    /// weight change names every robot of the fleet and is cut down to the
    /// robots of the table (in a table set, the group's).
    fn control(&mut self, c: &Control) -> Option<Control> {
        match c.kind {
            control_kind::STOP => Some(*c),
            control_kind::WEIGHTS => {
                let count = (c.count as usize).min(c.weights.len());
                match check_weights(&c.weights[..count], self.fleet_robots) {
                    Ok(()) => {
                        let mut local = *c;
                        local.count = self.in_fleet.len() as u32;
                        local.weights = [0.0; MAX_WEIGHTS];
                        for (w, &r) in local.weights.iter_mut().zip(&self.in_fleet) {
                            *w = c.weights[r];
                        }
                        Some(local)
                    }
                    Err(e) => {
                        let robots = self.fleet_robots;
                        self.complain(
                            Complaint::Weights,
                            format_args!(
                                "ignored a weight change (seq {}, {} weights, from stage {}): {e} (this fleet has {robots} robots)",
                                c.seq, c.count, c.apply_at_stage
                            ),
                        );
                        None
                    }
                }
            }
            // For the publisher.
            control_kind::REPLACE_TABLE => None,
            kind => {
                self.complain(
                    Complaint::UnknownControl,
                    format_args!("ignored a control message of unknown kind {kind} (seq {})", c.seq),
                );
                None
            }
        }
    }

    /// A report received on the progress service of robot `robot`: checked
    /// on its own, then kept to be judged by [`Gate::judge`].
    fn offer(&mut self, robot: usize, p: Progress) {
        let name = self.names.get(robot).map_or("?", String::as_str);
        if p.robot as usize != robot {
            let msg = format!(
                "ignored progress on the progress service of robot {name} naming robot index {} (stage {}, cell {}); \
                 robot indices are 0 to {}",
                p.robot,
                p.stage_done,
                p.cell,
                self.robots.saturating_sub(1)
            );
            self.complain(Complaint::WrongRobot, format_args!("{msg}"));
            return;
        }
        let cells = self.cells[robot];
        if p.cell >= cells || p.prev_cell >= cells {
            let msg = format!(
                "ignored progress from robot {name} for stage {}: cell {} (from {}), but it has {cells} cells",
                p.stage_done, p.cell, p.prev_cell
            );
            self.complain(Complaint::Malformed, format_args!("{msg}"));
            return;
        }
        if !matches!(
            p.status,
            progress_status::DONE | progress_status::MOVING | progress_status::HALTED
        ) {
            let msg = format!(
                "ignored progress from robot {name} for stage {}: unknown status {}",
                p.stage_done, p.status
            );
            self.complain(Complaint::Malformed, format_args!("{msg}"));
            return;
        }
        if self.pending.len() >= PENDING_MAX {
            let old = self.pending.remove(0);
            let msg = format!(
                "more than {PENDING_MAX} progress reports wait for robots that have not reported; \
                 dropped robot {}'s for stage {}",
                self.names.get(old.robot).map_or("?", String::as_str),
                old.p.stage_done
            );
            self.complain(Complaint::Overflow, format_args!("{msg}"));
        }
        self.pending.push(Pending { robot, p, passes: 0 });
    }

    /// How report `p` of robot `r` relates to what has been accepted and what
    /// waits (`last`: the stage of this executor's last command).
    fn verdict(&self, r: usize, p: &Progress, last: Option<u64>) -> Verdict {
        let s = p.stage_done;
        if let Some(newest) = self.accepted[r] {
            if s < newest {
                return Verdict::Stale { newest };
            }
            if s == newest {
                return Verdict::Accept;
            }
        }
        let mut bound = last.map_or(u64::MAX, |l| l.saturating_add(1));
        if s > bound {
            return Verdict::Ahead { bound };
        }
        let mut unknown = false;
        for q in (0..self.robots).filter(|&q| q != r) {
            // What robot q has certainly reached: its accepted stage, else the
            // lowest it claims in what waits, else (nothing heard) stage 0.
            let base = self.accepted[q].or_else(|| {
                self.pending
                    .iter()
                    .filter(|w| w.robot == q)
                    .map(|w| w.p.stage_done)
                    .min()
            });
            unknown |= base.is_none();
            bound = bound.min(base.unwrap_or(0).saturating_add(1));
        }
        if s <= bound {
            Verdict::Accept
        } else if unknown {
            Verdict::Wait
        } else {
            Verdict::Ahead { bound }
        }
    }

    /// Hands every report that is possible to `feed`, in arrival order,
    /// until none more is; drops stale ones, and those still ahead after a
    /// pass of grace, with a log line.
    fn judge(&mut self, last: Option<u64>, mut feed: impl FnMut(Progress)) {
        loop {
            let mut changed = false;
            let mut i = 0;
            while i < self.pending.len() {
                let w = self.pending[i];
                match self.verdict(w.robot, &w.p, last) {
                    Verdict::Accept => {
                        self.pending.remove(i);
                        let a = &mut self.accepted[w.robot];
                        *a = Some(a.map_or(w.p.stage_done, |s| s.max(w.p.stage_done)));
                        feed(w.p);
                        changed = true;
                    }
                    Verdict::Stale { newest } => {
                        self.pending.remove(i);
                        let msg = format!(
                            "ignored progress from robot {} for stage {}: it has already reported stage {newest} \
                             (a restarted tracker, or another process)",
                            self.names[w.robot], w.p.stage_done
                        );
                        self.complain(Complaint::Stale, format_args!("{msg}"));
                    }
                    Verdict::Wait | Verdict::Ahead { .. } => i += 1,
                }
            }
            if !changed {
                break;
            }
        }
        let mut i = 0;
        while i < self.pending.len() {
            let w = self.pending[i];
            match self.verdict(w.robot, &w.p, last) {
                Verdict::Ahead { bound } if w.passes > 0 => {
                    self.pending.remove(i);
                    let done = self.accepted[..self.robots]
                        .iter()
                        .map(|a| a.unwrap_or(0))
                        .min()
                        .unwrap_or(0);
                    let msg = format!(
                        "ignored progress from robot {} for stage {}: no robot can have finished a stage past \
                         {bound} yet (the fleet has finished stage {done})",
                        self.names[w.robot], w.p.stage_done
                    );
                    self.complain(Complaint::Ahead, format_args!("{msg}"));
                }
                _ => {
                    self.pending[i].passes += 1;
                    i += 1;
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fleet::stage::tests::table_bytes;
    use crate::table::TableView;

    fn report(robot: u32, stage_done: u64, cell: u32) -> Progress {
        Progress {
            stage_done,
            robot,
            cell,
            prev_cell: cell.saturating_sub(1),
            status: progress_status::DONE,
            ..Progress::default()
        }
    }

    fn gate() -> Gate {
        let bytes = table_bytes("scenarios/crossing.json");
        let view = TableView::parse(&bytes).expect("table");
        Gate::new(view.meta(), "r0")
    }

    fn fed(g: &mut Gate, last: Option<u64>) -> Vec<(u32, u64)> {
        let mut out = Vec::new();
        g.judge(last, |p| out.push((p.robot, p.stage_done)));
        out
    }

    #[test]
    fn the_first_reports_of_a_fleet_pass() {
        let mut g = gate();
        g.offer(0, report(0, 0, 0));
        assert_eq!(fed(&mut g, None), [(0, 0)], "stage 0 needs nobody else's report");
        g.offer(1, report(1, 0, 0));
        assert_eq!(fed(&mut g, None), [(1, 0)]);
    }

    #[test]
    fn a_report_far_ahead_of_the_fleet_is_dropped_after_a_pass_of_grace() {
        let mut g = gate();
        g.offer(0, report(0, 3, 3));
        g.offer(1, report(1, 3, 3));
        assert_eq!(fed(&mut g, Some(3)).len(), 2);
        g.offer(1, report(1, 40, 3));
        assert!(fed(&mut g, Some(3)).is_empty());
        assert_eq!(g.pending.len(), 1, "waits one pass");
        assert!(fed(&mut g, Some(3)).is_empty());
        assert!(g.pending.is_empty(), "then dropped");
        // The genuine next report still passes.
        g.offer(1, report(1, 4, 4));
        assert_eq!(fed(&mut g, Some(4)), [(1, 4)]);
    }

    #[test]
    fn a_report_one_ahead_of_a_lagging_report_waits_for_it() {
        let mut g = gate();
        g.offer(0, report(0, 4, 4));
        g.offer(1, report(1, 4, 4));
        fed(&mut g, Some(5));
        // r1 finished 6 (so r0 finished 5): r0's report of 5 comes late.
        g.offer(1, report(1, 6, 6));
        assert!(fed(&mut g, Some(5)).is_empty());
        g.offer(0, report(0, 5, 5));
        assert_eq!(fed(&mut g, Some(5)), [(0, 5), (1, 6)]);
    }

    #[test]
    fn reports_drained_together_are_judged_together() {
        // A restarted executor hears everyone's newest report at once.
        let mut g = gate();
        g.offer(0, report(0, 7, 7));
        g.offer(1, report(1, 0, 0)); // foreign, far in the past
        g.offer(1, report(1, 8, 8));
        assert_eq!(fed(&mut g, None), [(1, 0), (1, 8), (0, 7)]);
        g.offer(1, report(1, 2, 2));
        assert!(fed(&mut g, None).is_empty(), "stale: dropped");
        assert!(g.pending.is_empty());
    }

    #[test]
    fn no_report_passes_the_stage_after_the_last_command() {
        let mut g = gate();
        g.offer(0, report(0, 2, 2));
        g.offer(1, report(1, 2, 2));
        fed(&mut g, Some(2));
        g.offer(0, report(0, 4, 4));
        assert!(fed(&mut g, Some(2)).is_empty());
    }

    #[test]
    fn progress_naming_another_robot_or_a_missing_cell_is_not_kept() {
        let mut g = gate();
        g.offer(0, report(1, 0, 0));
        g.offer(0, report(7, 0, 0));
        g.offer(0, report(0, 0, 10_000));
        let mut bad = report(0, 0, 0);
        bad.status = 9;
        g.offer(0, bad);
        assert!(g.pending.is_empty());
    }

    #[test]
    fn weights_for_another_fleet_size_or_not_positive_are_refused() {
        let mut g = gate();
        let mut c = Control {
            kind: control_kind::WEIGHTS,
            count: 3,
            ..Control::default()
        };
        c.weights[..3].copy_from_slice(&[1.0, 2.0, 1.0]);
        assert!(g.control(&c).is_none());
        c.count = 2;
        assert_eq!(
            g.control(&c).map(|l| (l.count, l.weights[..2].to_vec())),
            Some((2, vec![1.0, 2.0]))
        );
        c.weights[1] = f64::NAN;
        assert!(g.control(&c).is_none());
        c.count = u32::MAX;
        assert!(g.control(&c).is_none());
        c.kind = 77;
        assert!(g.control(&c).is_none());
        c.kind = control_kind::STOP;
        assert!(g.control(&c).is_some());
    }

    #[test]
    fn a_groups_gate_takes_its_robots_weights_from_a_fleet_wide_change() {
        let bytes = table_bytes("scenarios/crossing.json");
        let view = TableView::parse(&bytes).expect("table");
        // The table's robots r0, r1 are robots 3 and 1 of a fleet of 5.
        let mut g = Gate::of_group(view.meta(), "r0", 5, &[3, 1]);
        let mut c = Control {
            kind: control_kind::WEIGHTS,
            count: 2,
            ..Control::default()
        };
        c.weights[..5].copy_from_slice(&[1.0, 2.0, 3.0, 4.0, 5.0]);
        assert!(g.control(&c).is_none(), "two weights for a fleet of five");
        c.count = 5;
        let local = g.control(&c).expect("five weights");
        assert_eq!(local.count, 2);
        assert_eq!(local.weights[..3], [4.0, 2.0, 0.0]);
    }
}
