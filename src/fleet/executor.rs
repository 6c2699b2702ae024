//! The executor daemon of one robot (DESIGN.md §5): attaches to the fleet's
//! table in shared memory, follows every robot's progress, and at each stage
//! boundary tells its own robot's tracker to move or halt.
//!
//! The stage protocol: stage k+1 is decided only once every robot has
//! reported the end of stage k. The decision is a pure function of the joint
//! state at that boundary and the weights in force for stage k+1 (see
//! [`crate::table::select`]), so every executor makes the same one without talking
//! to the others, and an executor that restarts mid-run rejoins the same
//! plan. A robot that is late or silent keeps the others at their cells.
//!
//! The per-stage path (drain messages, look up, select, send) works on
//! fixed-size arrays and allocates nothing.

use std::time::{Duration, Instant};

use crate::table::{TableLookupError, TableView};

use crate::fleet::ipc::{
    self, command_kind, control_kind, Command, Control, IpcError, Progress, Receiver, Sender, TableReceiver,
    Wakeup, MAX_FLEET_ROBOTS,
};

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

/// Why an executor stopped.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ExecExit {
    /// A STOP control message arrived.
    Stopped,
    /// SIGINT or SIGTERM.
    Signal,
}

/// Why an executor could not run.
#[derive(Debug, thiserror::Error)]
pub enum ExecutorError {
    /// Shared-memory failure.
    #[error(transparent)]
    Ipc(#[from] IpcError),
    /// The fleet's table does not list this robot.
    #[error("robot {robot:?} is not in the fleet's table (robots: {known})")]
    UnknownRobot {
        /// Name asked for.
        robot: String,
        /// Names in the table.
        known: String,
    },
    /// The fleet name is unusable.
    #[error("{0}")]
    BadFleet(String),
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
    let moves = action != 0;
    let target = view
        .step_target(me, cell, action)
        .map_err(|what| TableLookupError::Corrupt {
            state,
            what: format!("entry {entry} {what}"),
        })?;
    Ok(Some(Decision {
        entry,
        moves,
        target,
        pose: view.pose(me, target),
    }))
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

/// The fleet as one executor sees it.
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
            if p.status == ipc::progress_status::HALTED {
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

fn say(robot: &str, msg: std::fmt::Arguments<'_>) {
    eprintln!("paracord exec {robot}: {msg}");
}

/// Runs the executor of one robot until STOP or a termination signal.
pub fn run(opts: &ExecOptions) -> Result<ExecExit, ExecutorError> {
    ipc::check_fleet_name(&opts.fleet).map_err(ExecutorError::BadFleet)?;
    let node = ipc::node(&opts.fleet, &format!("exec.{}", opts.robot))?;
    let wake = Wakeup::new(&node, &opts.fleet)?;
    let tables = TableReceiver::new(&node, &opts.fleet)?;
    let control = Receiver::new(ipc::control_service(&node, &opts.fleet)?, "control")?;
    // 1. The table.
    let started = Instant::now();
    let mut told = Duration::from_secs(2);
    let mut stopped = false;
    let table = tables.wait_for(&wake, |waited, refused| {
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
        control.drain(|c| stopped |= c.kind == control_kind::STOP)?;
        Ok::<_, IpcError>(stopped)
    })?;
    let Some(table) = table else {
        return Ok(if stopped {
            ExecExit::Stopped
        } else {
            ExecExit::Signal
        });
    };
    let mut table = table;
    let (me, robots, dt, speed, hash) = {
        let m = table.layout().meta();
        let me = m
            .robots
            .iter()
            .position(|r| r.name == opts.robot)
            .ok_or_else(|| ExecutorError::UnknownRobot {
                robot: opts.robot.clone(),
                known: m
                    .robots
                    .iter()
                    .map(|r| r.name.as_str())
                    .collect::<Vec<_>>()
                    .join(", "),
            })?;
        (me, m.robots.len(), m.dt, m.robots[me].speed, m.scenario_hash)
    };
    let mut defaults = [1.0; MAX_FLEET_ROBOTS];
    defaults[..robots].copy_from_slice(&table.layout().meta().weights);
    say(
        &opts.robot,
        format_args!(
            "attached table version {} of scenario {:?} ({} robots, {} states, {} bytes) in {:.1} ms",
            table.version(),
            table.layout().meta().scenario,
            robots,
            table.layout().meta().states,
            table.bytes().len(),
            started.elapsed().as_secs_f64() * 1e3
        ),
    );
    let silence = opts
        .silence
        .unwrap_or_else(|| Duration::from_secs_f64((4.0 * dt).max(2.0)));

    // 2. The fleet's topics.
    let names: Vec<String> = table
        .layout()
        .meta()
        .robots
        .iter()
        .map(|r| r.name.clone())
        .collect();
    let commands = Sender::new(ipc::command_service(&node, &opts.fleet, &opts.robot)?, "command")?;
    let mut progress: Vec<Receiver<Progress>> = Vec::with_capacity(robots);
    for name in &names {
        progress.push(Receiver::new(
            ipc::progress_service(&node, &opts.fleet, name)?,
            "progress",
        )?);
    }
    wake.notify(ipc::EV_HELLO)?;

    let mut fleet = FleetView {
        robots,
        latest: [None; MAX_FLEET_ROBOTS],
        weights: [None; WEIGHT_SLOTS],
        defaults,
    };
    let mut last_sent: Option<Command> = None;
    let mut waiting_since = Instant::now();
    let mut silence_reported = false;
    let mut halted_at_ns = 0u64;
    let mut no_plan_reported = u64::MAX;
    let mut last_clean = Instant::now();
    let mut reported_wait = false;
    let mut cells = [0u32; MAX_FLEET_ROBOTS];

    let mut last_progress_rx = Instant::now();
    let mut woke = ipc::Woke::default();
    loop {
        // Drain everything that arrived; any of it may complete a boundary.
        if woke.hello || wake.drain(ipc::EV_HELLO)? {
            commands.update_connections()?;
        }
        let mut stop = false;
        let mut late_weights = false;
        let next_stage = last_sent.map(|c| c.stage + 1).unwrap_or(1);
        control.drain(|c| match c.kind {
            control_kind::STOP => stop = true,
            control_kind::WEIGHTS => {
                late_weights |= fleet.remember_weights(&c) && c.apply_at_stage < next_stage;
            }
            _ => {}
        })?;
        if late_weights {
            say(
                &opts.robot,
                format_args!(
                    "a weight change arrived after its stage had been decided; it applies from now on"
                ),
            );
        }
        if stop {
            halt_now(&commands, &wake, me, last_sent.as_ref())?;
            say(&opts.robot, format_args!("stop requested; robot halted"));
            return Ok(ExecExit::Stopped);
        }
        if let Some(new) = tables.poll()? {
            match new {
                Ok(t) => {
                    let m = t.layout().meta();
                    let same_fleet = m.scenario_hash == hash
                        && m.robots.len() == robots
                        && m.robots.iter().zip(&names).all(|(r, n)| &r.name == n);
                    if same_fleet {
                        say(
                            &opts.robot,
                            format_args!("switched to table version {}", t.version()),
                        );
                        table = t;
                    } else {
                        say(
                            &opts.robot,
                            format_args!(
                                "refused table version {}: built from scenario {:?} (hash {:016x}), this fleet runs hash {:016x}",
                                t.version(),
                                m.scenario,
                                m.scenario_hash,
                                hash
                            ),
                        );
                    }
                }
                Err(refused) => say(&opts.robot, format_args!("{refused}; keeping the current table")),
            }
        }
        for rx in &progress {
            rx.drain(|p| {
                fleet.note(p);
                last_progress_rx = Instant::now();
            })?;
        }

        // The stage protocol.
        let now = Instant::now();
        if let Some(k) = fleet.boundary(&mut cells) {
            let already = last_sent.is_some_and(|c| c.stage > k);
            if !already {
                let view = match table.view() {
                    Ok(v) => v,
                    Err(e) => {
                        say(&opts.robot, format_args!("table unusable: {e}; holding"));
                        return Err(ExecutorError::Ipc(IpcError {
                            what: "reading the table".into(),
                            detail: e.to_string(),
                        }));
                    }
                };
                let state = match view.state_index(&cells[..robots]) {
                    Ok(s) => s,
                    Err(e) => {
                        say(
                            &opts.robot,
                            format_args!("progress reports an impossible state: {e}; holding"),
                        );
                        woke = wake.wait(Duration::from_millis(200))?;
                        if woke.signal {
                            halt_now(&commands, &wake, me, last_sent.as_ref())?;
                            return Ok(ExecExit::Signal);
                        }
                        continue;
                    }
                };
                if state != view.goal_state() {
                    let (w, seq) = fleet.weights_for(k + 1);
                    match decide(&view, state, me, cells[me], &w[..robots]) {
                        Ok(Some(d)) => {
                            let mine = cells[me];
                            let moves = d.moves;
                            let target = d.target;
                            let [x, y, theta] = d.pose;
                            let cmd = Command {
                                stage: k + 1,
                                state,
                                robot: me as u32,
                                kind: if moves {
                                    command_kind::MOVE
                                } else {
                                    command_kind::HALT
                                },
                                from_cell: mine,
                                target_cell: target,
                                x,
                                y,
                                theta,
                                speed,
                                dt,
                                table_version: table.version(),
                                weights_seq: seq,
                                decision_ns: last_progress_rx.elapsed().as_nanos() as u64,
                                sent_ns: ipc::now_ns(),
                            };
                            commands.send(cmd)?;
                            wake.notify(ipc::EV_COMMAND)?;
                            last_sent = Some(cmd);
                            waiting_since = now;
                            silence_reported = false;
                            reported_wait = false;
                        }
                        Ok(None) => {
                            if no_plan_reported != state {
                                say(
                                    &opts.robot,
                                    format_args!(
                                        "no strategy reaches the goal from joint state {:?}; holding",
                                        &cells[..robots]
                                    ),
                                );
                                no_plan_reported = state;
                            }
                        }
                        Err(e) => say(&opts.robot, format_args!("{e}; holding")),
                    }
                }
            }
        }
        // Nothing decided for a while: say whom the fleet waits for.
        if !reported_wait && now.duration_since(waiting_since) > silence {
            let target = last_sent.map(|c| c.stage).unwrap_or(0);
            let missing: Vec<&str> = (0..robots)
                .filter(|&r| {
                    fleet.latest[r]
                        .is_none_or(|p| p.status == ipc::progress_status::HALTED || p.stage_done < target)
                })
                .map(|r| names[r].as_str())
                .collect();
            if !missing.is_empty() {
                say(
                    &opts.robot,
                    format_args!("holding at stage {target}: waiting for {}", missing.join(", ")),
                );
            }
            reported_wait = true;
        }

        // Our own tracker silent on its command: halt it where it is.
        if let Some(c) = last_sent {
            let done = fleet.latest[me].is_some_and(|p| p.stage_done >= c.stage);
            if !done && !silence_reported && now.duration_since(waiting_since) > silence {
                say(
                    &opts.robot,
                    format_args!(
                        "tracker silent for {:.1} s on stage {}; halting the robot, the fleet holds",
                        silence.as_secs_f64(),
                        c.stage
                    ),
                );
                halt_now(&commands, &wake, me, Some(&c))?;
                silence_reported = true;
                halted_at_ns = ipc::now_ns();
            }
            // It is back (restarted, or reporting again after the halt) and
            // has not done the stage: send the stage's command again.
            if silence_reported {
                if let Some(p) = fleet.latest[me] {
                    if p.sent_ns > halted_at_ns
                        && p.stage_done + 1 == c.stage
                        && p.status != ipc::progress_status::MOVING
                    {
                        let mut again = c;
                        again.sent_ns = ipc::now_ns();
                        commands.send(again)?;
                        wake.notify(ipc::EV_COMMAND)?;
                        say(
                            &opts.robot,
                            format_args!("tracker is back; sent stage {} again", c.stage),
                        );
                        silence_reported = false;
                        waiting_since = now;
                    }
                }
            }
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

        woke = wake.wait(Duration::from_millis(250))?;
        if woke.signal {
            halt_now(&commands, &wake, me, last_sent.as_ref())?;
            say(&opts.robot, format_args!("signal received; robot halted"));
            return Ok(ExecExit::Signal);
        }
    }
}

fn halt_now(
    commands: &Sender<Command>,
    wake: &Wakeup,
    me: usize,
    last: Option<&Command>,
) -> Result<(), IpcError> {
    let mut cmd = last.copied().unwrap_or(Command {
        robot: me as u32,
        ..Command::default()
    });
    cmd.kind = command_kind::HALT_NOW;
    cmd.sent_ns = ipc::now_ns();
    commands.send(cmd)?;
    wake.notify(ipc::EV_COMMAND)
}
