//! `paracord demo`: the whole system on one scenario. Builds the table,
//! starts the publisher, one simulated tracker and one executor process per
//! robot, records the run over shared memory, stops everything and reports.

use std::fs::File;
use std::path::{Path, PathBuf};
use std::process::{Child, Command as Process, Stdio};
use std::time::{Duration, Instant};

use crate::build::{self, BuildOptions};
use crate::fleet::ipc::{self, control_kind, Control, IpcError, Receiver, Sender, Wakeup};
use crate::fleet::report::{self, Recording, RunReport};
use crate::model::scenario::{self, ScenarioError};
use crate::progress::Silent;
use crate::table;
use crate::table::select;

/// The scenario `paracord demo` runs when given none.
pub(crate) const DEFAULT_SCENARIO: &str = include_str!("../../scenarios/demo-three-crossing.json");

/// How a demo is run.
#[derive(Clone, Debug, Default)]
pub struct DemoOptions {
    /// Scenario file; the bundled default when `None`.
    pub scenario: Option<PathBuf>,
    /// Fleet name (default `demo-PID`).
    pub fleet: Option<String>,
    /// `(robot, stage, ms)`: that robot's tracker takes `ms` longer over that stage.
    pub delays: Vec<(String, u64, u64)>,
    /// `(robot, stage)`: that robot's tracker stalls from that stage on.
    pub stalls: Vec<(String, u64)>,
    /// Seconds after which a robot that has not arrived counts as lost
    /// (default: twice the planned time plus the injected delays plus 5 s).
    pub deadline: Option<f64>,
    /// Print progress lines while running.
    pub verbose: bool,
    /// Write the recorded run here, for `paracord replay --trace`.
    pub trace: Option<PathBuf>,
    /// Drive the robots through ROS 2 instead: each robot's tracker is a
    /// `ros-tracker` and its robot a `ros-sim`, talking over DDS on loopback
    /// in this domain (the binary must be built with `--features ros2`).
    pub ros_domain: Option<u16>,
    /// Cut every component of more robots than this into coordinated
    /// groups (`build --group-size`); `None`: only a component one table
    /// cannot hold, into groups of 3.
    pub group_size: Option<usize>,
}

/// Why a demo could not run.
#[derive(Debug, thiserror::Error)]
pub enum DemoError {
    /// Bad scenario.
    #[error(transparent)]
    Scenario(#[from] ScenarioError),
    /// The build failed.
    #[error("{file}: {error}")]
    Solve {
        /// The scenario file.
        file: String,
        /// Why.
        error: crate::solver::SolveError,
    },
    /// Shared-memory failure.
    #[error(transparent)]
    Ipc(#[from] IpcError),
    /// A file or process could not be handled.
    #[error("{what}: {error}")]
    Io {
        /// What was being done.
        what: String,
        /// The error.
        error: std::io::Error,
    },
    /// A `--delay`/`--stall` robot that is not in the scenario.
    #[error("{flag}: no robot named {robot:?} in scenario {scenario:?} (robots: {known})")]
    UnknownRobot {
        /// Which flag.
        flag: &'static str,
        /// The name given.
        robot: String,
        /// Scenario.
        scenario: String,
        /// Robot names.
        known: String,
    },
    /// `--ros` asked of a binary built without ROS 2.
    #[error("--ros: this paracord was built without ROS 2 support; run `cargo run --release --features ros2 -- demo --ros`")]
    RosNotBuilt,
    /// `--delay`/`--stall` with `--ros`: those faults are the simulated tracker's.
    #[error("{0} acts on paracord's simulated tracker, which --ros replaces with ros-tracker and ros-sim; drop one of them")]
    RosFaults(&'static str),
    /// The start state has no plan.
    #[error("scenario {0:?}: no collision-free plan from the start; nothing to run")]
    NoPlan(String),
    /// A process of the fleet exited early.
    #[error("{role} exited early with {status}; its log: {log}")]
    ChildFailed {
        /// Which process.
        role: String,
        /// Exit status.
        status: String,
        /// Path of its log.
        log: String,
    },
    /// The table could not be read back.
    #[error(transparent)]
    Table(#[from] crate::table::TableLoadError),
    /// The table could not answer for the start state.
    #[error(transparent)]
    Lookup(#[from] crate::table::TableLookupError),
    /// The fleet name is unusable.
    #[error(transparent)]
    BadFleet(#[from] ipc::FleetNameError),
}

/// Why a `--delay` or `--stall` value cannot be used.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum FaultFlagError {
    /// Not of the form the flag takes.
    #[error("{flag} {text}: expected {form}, e.g. {example}")]
    Form {
        /// The flag.
        flag: &'static str,
        /// The value given.
        text: String,
        /// The form it takes.
        form: &'static str,
        /// An example.
        example: &'static str,
    },
    /// A part that must be a whole number is not.
    #[error("{flag} {text}: {part} {value:?} is not a whole number")]
    Number {
        /// The flag.
        flag: &'static str,
        /// The value given.
        text: String,
        /// Which part: `stage` or `milliseconds`.
        part: &'static str,
        /// That part as given.
        value: String,
    },
}

fn io(what: impl Into<String>) -> impl FnOnce(std::io::Error) -> DemoError {
    let what = what.into();
    move |error| DemoError::Io { what, error }
}

struct Fleet {
    children: Vec<(String, Child, PathBuf)>,
}

impl Fleet {
    fn spawn(&mut self, exe: &Path, dir: &Path, role: &str, args: &[String]) -> Result<(), DemoError> {
        let log = dir.join(format!("{role}.log"));
        let file = File::create(&log).map_err(io(format!("creating {}", log.display())))?;
        let child = Process::new(exe)
            .args(args)
            .stdin(Stdio::null())
            .stdout(Stdio::null())
            .stderr(file)
            .spawn()
            .map_err(io(format!("starting {role}")))?;
        self.children.push((role.to_string(), child, log));
        Ok(())
    }

    fn check(&mut self) -> Result<(), DemoError> {
        for (role, child, log) in &mut self.children {
            if let Ok(Some(status)) = child.try_wait() {
                return Err(DemoError::ChildFailed {
                    role: role.clone(),
                    status: status.to_string(),
                    log: log.display().to_string(),
                });
            }
        }
        Ok(())
    }

    /// Waits for every child to exit, killing those still running after
    /// `grace`. The fleet's own processes go first (a tracker holds its
    /// robot as it exits); then the simulated ROS 2 robots, which are not
    /// part of the fleet and do not hear its STOP, are asked to exit
    /// (SIGTERM, through `kill`).
    fn reap(&mut self, grace: Duration) -> Vec<String> {
        let is_robot = |role: &str| role.starts_with("ros-sim-");
        let mut killed = Vec::new();
        for robots in [false, true] {
            let deadline = Instant::now() + grace;
            for (role, child, _) in self.children.iter_mut().filter(|c| is_robot(&c.0) == robots) {
                if robots {
                    let _ = Process::new("kill")
                        .args(["-TERM", &child.id().to_string()])
                        .stderr(Stdio::null())
                        .status();
                }
                loop {
                    match child.try_wait() {
                        Ok(Some(_)) => break,
                        Ok(None) if Instant::now() < deadline => {
                            std::thread::sleep(Duration::from_millis(20))
                        }
                        _ => {
                            let _ = child.kill();
                            let _ = child.wait();
                            killed.push(role.clone());
                            break;
                        }
                    }
                }
            }
        }
        self.children.clear();
        killed
    }
}

impl Drop for Fleet {
    fn drop(&mut self) {
        for (_, child, _) in &mut self.children {
            let _ = child.kill();
            let _ = child.wait();
        }
    }
}

/// Runs the demo; returns the report (its `exit_code` is the program's).
pub fn run(opts: &DemoOptions) -> Result<RunReport, DemoError> {
    let (label, text) = match &opts.scenario {
        Some(p) => (
            p.display().to_string(),
            std::fs::read_to_string(p).map_err(|error| ScenarioError::Read {
                file: p.display().to_string(),
                error,
            })?,
        ),
        None => (
            "demo-three-crossing.json (bundled)".to_string(),
            DEFAULT_SCENARIO.to_string(),
        ),
    };
    let scenario = scenario::parse(&label, &text)?;
    let names: Vec<String> = scenario.robots.iter().map(|r| r.name.clone()).collect();
    let known = names.join(", ");
    for (flag, robot) in opts
        .delays
        .iter()
        .map(|d| ("--delay", &d.0))
        .chain(opts.stalls.iter().map(|s| ("--stall", &s.0)))
    {
        if !names.contains(robot) {
            return Err(DemoError::UnknownRobot {
                flag,
                robot: robot.clone(),
                scenario: scenario.name.clone(),
                known,
            });
        }
    }

    if opts.ros_domain.is_some() {
        if !cfg!(feature = "ros2") {
            return Err(DemoError::RosNotBuilt);
        }
        if !opts.delays.is_empty() {
            return Err(DemoError::RosFaults("--delay"));
        }
        if !opts.stalls.is_empty() {
            return Err(DemoError::RosFaults("--stall"));
        }
    }
    let fleet_name = opts
        .fleet
        .clone()
        .unwrap_or_else(|| format!("demo-{}", std::process::id()));
    ipc::check_fleet_name(&fleet_name)?;
    let dir = std::env::temp_dir().join(format!("paracord-{fleet_name}"));
    std::fs::create_dir_all(&dir).map_err(io(format!("creating {}", dir.display())))?;
    let table_path = dir.join("table.paracord");
    // A fleet of independent groups runs on a table set: each robot's
    // executor decides from its own group's table, and a group's robots wait
    // only for each other at stage boundaries.
    // Robots that meet but that one table cannot hold (or more than
    // --group-size of them) run on a coordinated table, as `build` writes it.
    // Serialised once: the same bytes go to the file the publisher loads and
    // to the views the planned losses are read from.
    let bytes = build::groups::fleet_bytes(&scenario, BuildOptions::default(), opts.group_size, &Silent)
        .map_err(|error| DemoError::Solve {
            file: label.clone(),
            error,
        })?;
    std::fs::write(&table_path, &bytes).map_err(io(format!("writing {}", table_path.display())))?;
    let fleet_layout = table::FleetLayout::parse(&bytes)?;
    let n = names.len();
    let (mut planned, mut goal, mut goal_sets) = (vec![0u32; n], vec![0u32; n], vec![Vec::new(); n]);
    for (k, g) in fleet_layout.groups().iter().enumerate() {
        let view = fleet_layout.view(&bytes, k)?;
        let start = view.start_state();
        let weights: Vec<f64> = g.robots.iter().map(|&r| scenario.weights[r]).collect();
        let losses = match select::select(&view, start, &weights) {
            Ok(Some(e)) => view.entry_index(start, e).map(|g| view.losses(g))?,
            _ => return Err(DemoError::NoPlan(scenario.name.clone())),
        };
        for (i, &r) in g.robots.iter().enumerate() {
            planned[r] = losses[i];
            goal[r] = view.goal_cell(i);
            // A robot is home anywhere in its goal set (free motion), else at its goal cell.
            goal_sets[r] = match view.goal_sets() {
                Some(sets) => sets[i].clone(),
                None => vec![goal[r]],
            };
        }
    }
    let meta = fleet_layout.fleet_meta();
    // Messages number robots within their table (their group's, for a
    // table set); the recording numbers them in the fleet.
    let mut in_fleet = vec![0u32; n];
    for g in fleet_layout.groups() {
        for (i, &r) in g.robots.iter().enumerate() {
            in_fleet[r] = i as u32;
        }
    }
    drop(fleet_layout);

    let exe = std::env::current_exe().map_err(io("finding the paracord executable"))?;
    let mut fleet = Fleet { children: Vec::new() };
    let f = fleet_name.clone();
    let table_arg = table_path.display().to_string();
    // Record the run: the recorder subscribes before any process starts,
    // so it holds every robot's report from stage 0 on (a subscriber that
    // joins later gets only the newest sample of each, and a gap would
    // count as a stage away from the goal in the report).
    let node = ipc::node(&fleet_name, "demo")?;
    let wake = Wakeup::new(&node, &fleet_name)?;
    let mut progress = Vec::new();
    let mut poses = Vec::new();
    let mut commands = Vec::new();
    for name in &names {
        progress.push(Receiver::new(
            ipc::progress_service(&node, &fleet_name, name)?,
            "progress",
        )?);
        poses.push(Receiver::new(
            ipc::pose_service(&node, &fleet_name, name)?,
            "pose",
        )?);
        commands.push(Receiver::new(
            ipc::command_service(&node, &fleet_name, name)?,
            "command",
        )?);
    }
    let control = Sender::new(ipc::control_service(&node, &fleet_name)?, "control")?;
    fleet.spawn(
        &exe,
        &dir,
        "publisher",
        &["publish".into(), table_arg, "--fleet".into(), f.clone()],
    )?;
    for name in names.iter().filter(|_| opts.ros_domain.is_some()) {
        let domain = opts.ros_domain.unwrap_or_default().to_string();
        let dds = [
            "--domain".to_string(),
            domain,
            "--dds-network".into(),
            "127.0.0.1".into(),
        ];
        let mut sim = vec![
            "ros-sim".to_string(),
            "--table".into(),
            table_path.display().to_string(),
            "--robot".into(),
            name.clone(),
        ];
        sim.extend(dds.iter().cloned());
        fleet.spawn(&exe, &dir, &format!("ros-sim-{name}"), &sim)?;
        let mut tracker = vec![
            "ros-tracker".to_string(),
            "--fleet".into(),
            f.clone(),
            "--robot".into(),
            name.clone(),
        ];
        tracker.extend(dds.iter().cloned());
        fleet.spawn(&exe, &dir, &format!("track-{name}"), &tracker)?;
    }
    for name in names.iter().filter(|_| opts.ros_domain.is_none()) {
        let mut args = vec![
            "track-sim".to_string(),
            "--fleet".into(),
            f.clone(),
            "--robot".into(),
            name.clone(),
        ];
        for (r, stage, ms) in &opts.delays {
            if r == name {
                args.push("--delay".into());
                args.push(format!("{stage}:{ms}"));
            }
        }
        for (r, stage) in &opts.stalls {
            if r == name {
                args.push("--stall".into());
                args.push(stage.to_string());
            }
        }
        fleet.spawn(&exe, &dir, &format!("track-{name}"), &args)?;
    }
    for name in &names {
        fleet.spawn(
            &exe,
            &dir,
            &format!("exec-{name}"),
            &[
                "exec".into(),
                "--fleet".into(),
                f.clone(),
                "--robot".into(),
                name.clone(),
            ],
        )?;
    }

    wake.notify(ipc::EV_HELLO)?;

    // A plan takes at most sum(losses) stages (max on fixed paths).
    let max_planned = (2 * planned.iter().copied().max().unwrap_or(0)).max(planned.iter().sum()) as f64 / 2.0;
    let injected: f64 = opts.delays.iter().map(|d| d.2 as f64 / 1000.0).sum();
    let deadline_s = opts
        .deadline
        .unwrap_or(2.0 * max_planned * scenario.dt + injected + 5.0);
    let mut rec = Recording {
        start_ns: ipc::now_ns(),
        ..Recording::default()
    };
    let started = Instant::now();
    let mut latest_cells: Vec<Option<(u32, u32)>> = vec![None; names.len()];
    let mut last_line = Instant::now();
    let mut interrupted = false;
    loop {
        if wake.wait(Duration::from_millis(100))?.signal {
            interrupted = true;
            break;
        }
        for (i, rx) in progress.iter().enumerate() {
            drain_renumbered(rx, in_fleet[i], i, |p| {
                latest_cells[i] = Some((p.cell, p.status));
                rec.progress.push(p);
            })?;
        }
        for (i, rx) in poses.iter().enumerate() {
            drain_renumbered(rx, in_fleet[i], i, |p| rec.poses.push(p))?;
        }
        for (i, rx) in commands.iter().enumerate() {
            drain_renumbered(rx, in_fleet[i], i, |c| rec.commands.push(c))?;
        }
        let arrived = latest_cells
            .iter()
            .zip(&goal)
            .all(|(c, g)| c.is_some_and(|(cell, status)| cell == *g && status == ipc::progress_status::DONE));
        if arrived {
            break;
        }
        if started.elapsed().as_secs_f64() > deadline_s {
            break;
        }
        if opts.verbose && last_line.elapsed() > Duration::from_secs(1) {
            let stage = rec.progress.iter().map(|p| p.stage_done).max().unwrap_or(0);
            eprintln!(
                "paracord demo: {:.0} s, stage {stage}",
                started.elapsed().as_secs_f64()
            );
            last_line = Instant::now();
        }
        fleet.check()?;
    }
    rec.end_ns = ipc::now_ns();

    // Stop everything: a STOP for the fleet, then wait for every process.
    control.send(Control {
        seq: ipc::now_ns(),
        kind: control_kind::STOP,
        ..Control::default()
    })?;
    wake.notify(ipc::EV_CONTROL)?;
    let killed = fleet.reap(Duration::from_secs(5));
    if !killed.is_empty() {
        eprintln!(
            "paracord demo: had to kill {} (did not stop in 5 s)",
            killed.join(", ")
        );
        ipc::clean_dead_nodes(&node);
    }
    for (i, rx) in poses.iter().enumerate() {
        drain_renumbered(rx, in_fleet[i], i, |p| rec.poses.push(p))?;
    }
    if interrupted {
        eprintln!("paracord demo: interrupted; every robot was halted");
    }
    if let Some(p) = &opts.trace {
        crate::fleet::trace::Trace::from_recording_to(&meta, &goal, &rec)
            .write(p)
            .map_err(io(format!("writing the trace {}", p.display())))?;
    }
    let mut report = report::build(&meta, &goal, &goal_sets, &fleet_name, &planned, &rec);
    if let Some(d) = opts.ros_domain {
        report.trackers = format!("ros2 (DDS domain {d})");
    }
    let _ = std::fs::remove_file(&table_path);
    Ok(report)
}

/// A message numbering its robot within its table.
trait Numbered {
    fn robot(&mut self) -> &mut u32;
}

impl Numbered for ipc::Progress {
    fn robot(&mut self) -> &mut u32 {
        &mut self.robot
    }
}

impl Numbered for ipc::PoseReport {
    fn robot(&mut self) -> &mut u32 {
        &mut self.robot
    }
}

impl Numbered for ipc::Command {
    fn robot(&mut self) -> &mut u32 {
        &mut self.robot
    }
}

/// Drains robot `i`'s service `rx`, keeping the messages that number it
/// `local` (its index in its table: its group's, in a table set; others are
/// a foreign or buggy peer's), renumbered `i`, its index in the fleet.
fn drain_renumbered<T: Numbered + std::fmt::Debug + iceoryx2::prelude::ZeroCopySend + Copy + 'static>(
    rx: &Receiver<T>,
    local: u32,
    i: usize,
    mut keep: impl FnMut(T),
) -> Result<(), ipc::IpcError> {
    rx.drain(|mut m| {
        if *m.robot() == local {
            *m.robot() = i as u32;
            keep(m);
        }
    })
}

fn whole(flag: &'static str, text: &str, part: &'static str, value: &str) -> Result<u64, FaultFlagError> {
    value.parse().map_err(|_| FaultFlagError::Number {
        flag,
        text: text.to_string(),
        part,
        value: value.to_string(),
    })
}

/// Parses `ROBOT:STAGE:MS`.
pub(crate) fn parse_delay(text: &str) -> Result<(String, u64, u64), FaultFlagError> {
    let parts: Vec<&str> = text.split(':').collect();
    match parts.as_slice() {
        [r, s, ms] if !r.is_empty() => Ok((
            r.to_string(),
            whole("--delay", text, "stage", s)?,
            whole("--delay", text, "milliseconds", ms)?,
        )),
        _ => Err(FaultFlagError::Form {
            flag: "--delay",
            text: text.to_string(),
            form: "ROBOT:STAGE:MS",
            example: "r0:3:400",
        }),
    }
}

/// Parses `ROBOT:STAGE`.
pub(crate) fn parse_stall(text: &str) -> Result<(String, u64), FaultFlagError> {
    match text.split_once(':') {
        Some((r, s)) if !r.is_empty() => Ok((r.to_string(), whole("--stall", text, "stage", s)?)),
        _ => Err(FaultFlagError::Form {
            flag: "--stall",
            text: text.to_string(),
            form: "ROBOT:STAGE",
            example: "r1:4",
        }),
    }
}
