//! The simulated tracker: a robot's motion controller for demos and tests.
//! It moves its robot along its path, or along its roadmap's edges, in real
//! time at the commanded speed,
//! reports pose telemetry while moving and progress at the end of every
//! stage, and can be told to be late on a stage or to stall.
//!
//! The motion itself is [`TrackerMachine`] (in [`crate::fleet::motion`]);
//! this module is the process loop around it.
//!
//! A real robot's tracker speaks the same two message types: [`Command`] in,
//! [`Progress`] (and optionally [`PoseReport`]) out.

use std::time::Duration;

use crate::fleet::executor::SystemClock;
use crate::fleet::ipc::{
    self, control_kind, IpcError, PoseReport, Progress, Receiver, Sender, TableReceiver, Wakeup,
};
use crate::fleet::journal::{Journal, TrackerState};
use crate::fleet::motion::{Faults, GroundError, Resume, TrackOutput, TrackerMachine};
use crate::model::cells::RoadmapGeometry;

/// How a simulated tracker is started.
#[derive(Clone, Debug, Default)]
pub struct TrackOptions {
    /// Fleet name.
    pub fleet: String,
    /// Robot name.
    pub robot: String,
    /// `(stage, extra milliseconds)`: that stage takes this much longer.
    pub delays: Vec<(u64, u64)>,
    /// From this stage on the robot stops moving and reporting.
    pub stall: Option<u64>,
    /// Pose telemetry rate while moving.
    pub pose_hz: f64,
}

/// Why a tracker could not run.
#[derive(Debug, thiserror::Error)]
pub enum TrackerError {
    /// Shared-memory failure.
    #[error(transparent)]
    Ipc(#[from] IpcError),
    /// The fleet name is unusable.
    #[error(transparent)]
    BadFleet(#[from] ipc::FleetNameError),
    /// The robot is not in the table.
    #[error("robot {robot:?} is not in the fleet's table")]
    UnknownRobot {
        /// Name asked for.
        robot: String,
    },
    /// The robot's path or roadmap in the table is unusable.
    #[error("robot {robot:?}: {source}")]
    Ground {
        /// The robot.
        robot: String,
        /// What is wrong.
        source: GroundError,
    },
}

fn say(robot: &str, msg: std::fmt::Arguments<'_>) {
    eprintln!("paracord track-sim {robot}: {msg}");
}

/// Runs the simulated tracker until STOP or a termination signal.
pub fn run(opts: &TrackOptions) -> Result<(), TrackerError> {
    ipc::check_fleet_name(&opts.fleet)?;
    ipc::check_room_to_start(&format!("starting the tracker of robot {:?}", opts.robot))?;
    let node = ipc::node(&opts.fleet, &format!("track.{}", opts.robot))?;
    let wake = Wakeup::new(&node, &opts.fleet)?;
    let tables = TableReceiver::for_robot(&node, &opts.fleet, &opts.robot)?;
    let control = Receiver::new(ipc::control_service(&node, &opts.fleet)?, "control")?;
    // The robot's geometry, from the table.
    let mut told = Duration::from_secs(2);
    let mut stop = false;
    let table = tables.wait_for(&wake, |waited, _| {
        if waited >= told {
            say(
                &opts.robot,
                format_args!("waiting for the table of fleet {:?}", opts.fleet),
            );
            told = waited + Duration::from_secs(10);
        }
        control.drain(|c| stop |= c.kind == control_kind::STOP)?;
        Ok::<_, IpcError>(stop)
    })?;
    let Some(table) = table else { return Ok(()) };
    let meta = table.layout().meta().clone();
    let roadmaps: Option<Vec<RoadmapGeometry>> = table.layout().roadmaps().map(|r| r.to_vec());
    drop(table);
    let me = meta
        .robots
        .iter()
        .position(|r| r.name == opts.robot)
        .ok_or_else(|| TrackerError::UnknownRobot {
            robot: opts.robot.clone(),
        })?;

    let commands = Receiver::new(ipc::command_service(&node, &opts.fleet, &opts.robot)?, "command")?;
    let progress = Sender::new(
        ipc::progress_service(&node, &opts.fleet, &opts.robot)?,
        "progress",
    )?;
    let poses = Sender::new(ipc::pose_service(&node, &opts.fleet, &opts.robot)?, "pose")?;
    wake.notify(ipc::EV_HELLO)?;

    // A restarted tracker finds its robot where the killed one left it.
    let journal = Journal::of_tracker(&opts.fleet, &opts.robot);
    let resume = resume_from(&journal, opts, meta.scenario_hash);

    let clock = SystemClock::start();
    let mut outbox = Outbox {
        robot: &opts.robot,
        progress: &progress,
        poses: &poses,
        wake: &wake,
        failed: None,
        journal: &journal,
        state: TrackerState {
            fleet: opts.fleet.clone(),
            scenario_hash: meta.scenario_hash,
            robot: opts.robot.clone(),
            stage_done: 0,
            cell: 0,
            prev_cell: 0,
            pid: std::process::id(),
        },
    };
    let faults = Faults {
        delays: opts.delays.clone(),
        stall: opts.stall,
    };
    let mut machine = TrackerMachine::new(
        &meta,
        roadmaps.as_deref(),
        me,
        faults,
        resume,
        clock.now(),
        &mut |o| outbox.put(o),
    )
    .map_err(|source| TrackerError::Ground {
        robot: opts.robot.clone(),
        source,
    })?;
    let tick = Duration::from_secs_f64(1.0 / opts.pose_hz.clamp(1.0, 1000.0));
    let mut serve = || -> Result<(), TrackerError> {
        loop {
            if let Some(e) = outbox.failed.take() {
                return Err(e.into());
            }
            let woke = wake.wait(machine.wait(clock.now(), tick))?;
            if woke.signal {
                say(
                    &opts.robot,
                    format_args!("signal received; robot halted, exiting"),
                );
                return Ok(());
            }
            if woke.hello {
                progress.update_connections()?;
            }
            let mut stop = false;
            control.drain(|c| stop |= c.kind == control_kind::STOP)?;
            if stop {
                return Ok(());
            }
            commands.drain(|c| machine.command(c))?;
            machine.step(clock.now(), &mut |o| outbox.put(o));
        }
    };
    let result = serve();
    // A clean exit: the robot's run is over, and so is its journal.
    if let Err(e) = journal.remove() {
        say(&opts.robot, format_args!("{e}"));
    }
    result
}
/// Carries out what the machine returns: reports sent (progress wakes the
/// executors), notes logged, the first send failure kept.
struct Outbox<'a> {
    robot: &'a str,
    progress: &'a Sender<Progress>,
    poses: &'a Sender<PoseReport>,
    wake: &'a Wakeup,
    failed: Option<IpcError>,
    journal: &'a Journal,
    state: TrackerState,
}

impl Outbox<'_> {
    fn put(&mut self, o: TrackOutput) {
        let sent = match o {
            TrackOutput::Progress(p) => {
                // Where the robot is, before anyone hears it: a tracker
                // killed after this report resumes from it.
                self.state.stage_done = p.stage_done;
                self.state.cell = p.cell;
                self.state.prev_cell = p.prev_cell;
                if let Err(e) = self.journal.save(&self.state) {
                    say(self.robot, format_args!("{e}"));
                }
                self.progress
                    .send(p)
                    .and_then(|()| self.wake.notify(ipc::EV_PROGRESS))
            }
            TrackOutput::Pose(p) => self.poses.send(p),
            TrackOutput::Note(n) => {
                say(self.robot, format_args!("{n}"));
                Ok(())
            }
        };
        if let Err(e) = sent {
            self.failed.get_or_insert(e);
        }
    }
}

/// Where the robot is, from the journal of a killed predecessor: only for
/// this fleet, robot and scenario, and only while another process of the
/// fleet runs (a journal with nobody left is an earlier run's; it is
/// removed).
fn resume_from(journal: &Journal, opts: &TrackOptions, scenario_hash: u64) -> Option<Resume> {
    let state = match journal.load::<TrackerState>() {
        Ok(s) => s?,
        Err(e) => {
            say(&opts.robot, format_args!("ignoring the journal: {e}"));
            return None;
        }
    };
    let me = format!("track.{}", opts.robot);
    let others = ipc::live_roles(&opts.fleet).into_iter().any(|r| r != me);
    if !others
        || state.fleet != opts.fleet
        || state.robot != opts.robot
        || state.scenario_hash != scenario_hash
    {
        say(
            &opts.robot,
            format_args!(
                "discarding the journal of an earlier run (pid {}, stage {} done at cell {})",
                state.pid, state.stage_done, state.cell
            ),
        );
        let _ = journal.remove();
        return None;
    }
    Some(Resume {
        stage_done: state.stage_done,
        cell: state.cell,
        prev_cell: state.prev_cell,
    })
}
