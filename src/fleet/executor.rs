//! The executor daemon of one robot (docs/design.md, "The executive"): attaches to the fleet's
//! table in shared memory, follows every robot's progress, and at each stage
//! boundary tells its own robot's tracker to move or halt.
//!
//! The stage protocol itself is [`ExecutorMachine`] (in
//! [`crate::fleet::stage`]); this module is the thin I/O loop around it:
//! wait on the fleet's event service, drain every subscriber into the
//! machine, let it step, and send what it returns.
//!
//! The per-stage path (drain messages, look up, select, send) works on
//! fixed-size arrays and allocates nothing.

use std::time::{Duration, Instant};

use crate::fleet::ipc::{
    self, control_kind, Command, IpcError, Progress, Receiver, Sender, TableReceiver, Wakeup,
};
pub use crate::fleet::stage::{decide, Decision, ExecExit};
use crate::fleet::stage::{Clock, ExecOutput, ExecutorMachine, UnknownRobot};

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

fn say(robot: &str, msg: std::fmt::Arguments<'_>) {
    eprintln!("paracord exec {robot}: {msg}");
}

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

/// Runs the executor of one robot until STOP or a termination signal.
pub fn run(opts: &ExecOptions) -> Result<ExecExit, ExecutorError> {
    ipc::check_fleet_name(&opts.fleet)?;
    let node = ipc::node(&opts.fleet, &format!("exec.{}", opts.robot))?;
    let wake = Wakeup::new(&node, &opts.fleet)?;
    let tables = TableReceiver::new(&node, &opts.fleet)?;
    let control = Receiver::new(ipc::control_service(&node, &opts.fleet)?, "control")?;
    // 1. The table.
    let clock = SystemClock::start();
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
    let Some(mut table) = table else {
        return Ok(if stopped {
            ExecExit::Stopped
        } else {
            ExecExit::Signal
        });
    };
    let mut machine = ExecutorMachine::new(table.layout().meta(), &opts.robot, opts.silence, clock.now())?;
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

    // 2. The fleet's topics.
    let commands = Sender::new(ipc::command_service(&node, &opts.fleet, &opts.robot)?, "command")?;
    let mut progress: Vec<Receiver<Progress>> = Vec::with_capacity(meta.robots.len());
    for r in &meta.robots {
        progress.push(Receiver::new(
            ipc::progress_service(&node, &opts.fleet, &r.name)?,
            "progress",
        )?);
    }
    wake.notify(ipc::EV_HELLO)?;

    // 3. The loop: drain everything into the machine, step it, send what it says.
    let mut outbox = Outbox {
        robot: &opts.robot,
        commands: &commands,
        wake: &wake,
        exit: None,
        failed: None,
    };
    let mut last_clean = Instant::now();
    let mut woke = ipc::Woke::default();
    loop {
        if woke.signal {
            machine.signal(clock.now(), &mut |o| outbox.put(o));
        }
        if woke.hello || wake.drain(ipc::EV_HELLO)? {
            commands.update_connections()?;
        }
        control.drain(|c| machine.control(&c, clock.now(), &mut |o| outbox.put(o)))?;
        if let Some(new) = tables.poll()? {
            match new {
                Ok(t) => {
                    if machine.offer_table(t.layout().meta(), t.version(), &mut |o| outbox.put(o)) {
                        table = t;
                    }
                }
                Err(refused) => say(&opts.robot, format_args!("{refused}; keeping the current table")),
            }
        }
        for rx in &progress {
            rx.drain(|p| machine.progress(p, clock.now()))?;
        }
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
        woke = wake.wait(Duration::from_millis(250))?;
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
