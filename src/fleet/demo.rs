//! `paracord demo`: the whole system on one scenario. Builds the table,
//! starts the publisher, one simulated tracker and one executor process per
//! robot, records the run over shared memory, stops everything and reports.

use std::fs::File;
use std::path::{Path, PathBuf};
use std::process::{Child, Command as Process, Stdio};
use std::time::{Duration, Instant};

use crate::build::{self, BuildOptions};
use crate::fleet::hosts::{BridgeReport, HostReport};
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
    /// Spread the fleet over this many simulated hosts (robots round-robin),
    /// each with its own iceoryx2 root, publisher and bridge, the bridges
    /// joined over Zenoh on loopback (`--features zenoh`). 0 or 1: one host,
    /// no bridge.
    pub hosts: usize,
    /// `(host, stage, ms)`: that host's bridge (1-based) drops everything it
    /// sends and receives for `ms` milliseconds once one of its robots has
    /// finished `stage`.
    pub partitions: Vec<(usize, u64, u64)>,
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
    /// `--hosts` asked of a binary built without Zenoh.
    #[error("--hosts: this paracord was built without Zenoh; run `cargo run --release --features zenoh -- demo --hosts K`")]
    ZenohNotBuilt,
    /// A `--hosts`/`--partition` value that cannot be used.
    #[error("{flag} {value}: {why}")]
    Hosts {
        /// The flag.
        flag: &'static str,
        /// Its value.
        value: String,
        /// What is wrong.
        why: String,
    },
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
        /// Which part: `host`, `stage` or `milliseconds`.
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
    /// Starts `exe args` as `role`, logging to `dir/ROLE.log`, under iceoryx2
    /// root `root` (`None`: this process's).
    fn spawn_on(
        &mut self,
        root: Option<&str>,
        exe: &Path,
        dir: &Path,
        role: &str,
        args: &[String],
    ) -> Result<(), DemoError> {
        let log = dir.join(format!("{role}.log"));
        let file = File::create(&log).map_err(io(format!("creating {}", log.display())))?;
        let mut process = Process::new(exe);
        if let Some(root) = root {
            process.env(ipc::IPC_ROOT_ENV, root);
        }
        let child = process
            .args(args)
            .stdin(Stdio::null())
            .stdout(Stdio::null())
            .stderr(file)
            .spawn()
            .map_err(io(format!("starting {role}")))?;
        self.children.push((role.to_string(), child, log));
        Ok(())
    }

    fn spawn(&mut self, exe: &Path, dir: &Path, role: &str, args: &[String]) -> Result<(), DemoError> {
        self.spawn_on(None, exe, dir, role, args)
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
    // The hosts: one (this process's iceoryx2 root), or --hosts K, each
    // with a root of its own so that no shared memory crosses between them.
    let hosts = plan_hosts(opts, &names)?;
    let host_of: Vec<usize> = (0..n).map(|r| r % hosts.len()).collect();
    // Record the run: the recorder subscribes before any process starts,
    // so it holds every robot's report from stage 0 on (a subscriber that
    // joins later gets only the newest sample of each, and a gap would
    // count as a stage away from the goal in the report). With several
    // hosts it watches each robot on the robot's own host.
    let mut nodes = Vec::with_capacity(hosts.len());
    for h in &hosts {
        nodes.push(match &h.root {
            Some(root) => ipc::node_with(&fleet_name, "demo", &ipc::config_for(Some(root)))?,
            None => ipc::node(&fleet_name, "demo")?,
        });
    }
    let wakes = nodes
        .iter()
        .map(|node| Wakeup::new(node, &fleet_name))
        .collect::<Result<Vec<_>, _>>()?;
    let wake = &wakes[0];
    let mut progress = Vec::new();
    let mut poses = Vec::new();
    let mut commands = Vec::new();
    for (r, name) in names.iter().enumerate() {
        let node = &nodes[host_of[r]];
        progress.push(Receiver::new(
            ipc::progress_service(node, &fleet_name, name)?,
            "progress",
        )?);
        poses.push(Receiver::new(
            ipc::pose_service(node, &fleet_name, name)?,
            "pose",
        )?);
        commands.push(Receiver::new(
            ipc::command_service(node, &fleet_name, name)?,
            "command",
        )?);
    }
    let controls = nodes
        .iter()
        .map(|node| Sender::new(ipc::control_service(node, &fleet_name)?, "control"))
        .collect::<Result<Vec<_>, _>>()?;
    for (i, h) in hosts.iter().enumerate() {
        let root = h.root.as_deref();
        let suffix = if hosts.len() > 1 {
            format!("-{}", h.name)
        } else {
            String::new()
        };
        fleet.spawn_on(
            root,
            &exe,
            &dir,
            &format!("publisher{suffix}"),
            &["publish".into(), table_arg.clone(), "--fleet".into(), f.clone()],
        )?;
        if hosts.len() > 1 {
            let mut args = vec![
                "bridge".to_string(),
                "--fleet".into(),
                f.clone(),
                "--host".into(),
                h.name.clone(),
                "--listen".into(),
                format!("tcp/127.0.0.1:{}", h.port),
                "--report".into(),
                dir.join(format!("bridge-{}.json", h.name)).display().to_string(),
            ];
            for earlier in &hosts[..i] {
                args.push("--connect".into());
                args.push(format!("tcp/127.0.0.1:{}", earlier.port));
            }
            if let Some((_, stage, ms)) = opts.partitions.iter().find(|p| p.0 == i + 1) {
                args.push("--cut-link".into());
                args.push(format!("{stage}:{ms}"));
            }
            fleet.spawn_on(root, &exe, &dir, &format!("bridge-{}", h.name), &args)?;
        }
    }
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
    for (r, name) in names.iter().enumerate().filter(|_| opts.ros_domain.is_none()) {
        let mut args = vec![
            "track-sim".to_string(),
            "--fleet".into(),
            f.clone(),
            "--robot".into(),
            name.clone(),
        ];
        for (robot, stage, ms) in &opts.delays {
            if robot == name {
                args.push("--delay".into());
                args.push(format!("{stage}:{ms}"));
            }
        }
        for (robot, stage) in &opts.stalls {
            if robot == name {
                args.push("--stall".into());
                args.push(stage.to_string());
            }
        }
        let root = hosts[host_of[r]].root.as_deref();
        fleet.spawn_on(root, &exe, &dir, &format!("track-{name}"), &args)?;
    }
    for (r, name) in names.iter().enumerate() {
        fleet.spawn_on(
            hosts[host_of[r]].root.as_deref(),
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

    for w in &wakes {
        w.notify(ipc::EV_HELLO)?;
    }

    // A plan takes at most sum(losses) stages (max on fixed paths).
    let max_planned = (2 * planned.iter().copied().max().unwrap_or(0)).max(planned.iter().sum()) as f64 / 2.0;
    let injected: f64 = opts.delays.iter().map(|d| d.2 as f64 / 1000.0).sum::<f64>()
        + opts.partitions.iter().map(|p| p.2 as f64 / 1000.0).sum::<f64>();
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
    // With several hosts the first host's events stand for all (its bridge
    // wakes it with every other host's progress); a short timeout covers
    // the rest.
    let tick = Duration::from_millis(if hosts.len() > 1 { 20 } else { 100 });
    loop {
        if wake.wait(tick)?.signal {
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

    // Stop everything: a STOP for the fleet on every host, then wait for every process.
    for (control, w) in controls.iter().zip(&wakes) {
        control.send(Control {
            seq: ipc::now_ns(),
            kind: control_kind::STOP,
            ..Control::default()
        })?;
        w.notify(ipc::EV_CONTROL)?;
    }
    let killed = fleet.reap(Duration::from_secs(5));
    if !killed.is_empty() {
        eprintln!(
            "paracord demo: had to kill {} (did not stop in 5 s)",
            killed.join(", ")
        );
        for node in &nodes {
            ipc::clean_dead_nodes(node);
        }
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
    if hosts.len() > 1 {
        report.hosts = Some(host_reports(&hosts, &names, &host_of, &dir));
        for (r, robot) in report.robots.iter_mut().enumerate() {
            robot.host = Some(hosts[host_of[r]].name.clone());
        }
    }
    let _ = std::fs::remove_file(&table_path);
    Ok(report)
}

/// One simulated host of a demo.
struct Host {
    name: String,
    /// Its iceoryx2 root (`None`: this process's; the one-host demo).
    root: Option<String>,
    /// Its bridge's loopback port.
    port: u16,
}

/// The hosts of `opts` (`--hosts`, `--partition` checked against the robots).
fn plan_hosts(opts: &DemoOptions, names: &[String]) -> Result<Vec<Host>, DemoError> {
    let k = opts.hosts.max(1);
    let bad = |flag: &'static str, value: String, why: String| DemoError::Hosts { flag, value, why };
    if k > names.len() {
        return Err(bad(
            "--hosts",
            k.to_string(),
            format!(
                "the scenario has {} robots; give each host at least one (at most {} hosts)",
                names.len(),
                names.len()
            ),
        ));
    }
    for &(h, stage, ms) in &opts.partitions {
        if h == 0 || h > k || k == 1 {
            return Err(bad(
                "--partition",
                format!("{h}:{stage}:{ms}"),
                format!("host {h} is not one of the {k} hosts (--hosts K numbers them 1 to K; a partition needs K >= 2)"),
            ));
        }
    }
    if k == 1 {
        return Ok(vec![Host {
            name: "h1".into(),
            root: None,
            port: 0,
        }]);
    }
    if !cfg!(feature = "zenoh") {
        return Err(DemoError::ZenohNotBuilt);
    }
    if opts.ros_domain.is_some() {
        return Err(bad(
            "--hosts",
            k.to_string(),
            "runs paracord's simulated trackers; drop --ros (a ROS 2 robot on its own host runs ros-tracker beside that host's bridge)".into(),
        ));
    }
    let mut hosts = Vec::with_capacity(k);
    for i in 1..=k {
        // The same roots for every demo (fleet names keep concurrent demos
        // apart): iceoryx2 leaves a small file per root in /dev/shm.
        let dir = PathBuf::from(format!("{}/paracord-hosts/h{i}", ipc::SHM_DIR));
        let root = ipc::prepare_ipc_root("--hosts", &dir)
            .map_err(|e| bad("--hosts", k.to_string(), e.to_string()))?;
        // A free loopback port, asked of the kernel; the bridge listens on it.
        let port = std::net::TcpListener::bind("127.0.0.1:0")
            .and_then(|l| l.local_addr())
            .map(|a| a.port())
            .map_err(io("finding a free loopback port for a bridge"))?;
        hosts.push(Host {
            name: format!("h{i}"),
            root: Some(root),
            port,
        });
    }
    Ok(hosts)
}

/// Each host's robots and its bridge's counts (zero when its report is missing).
fn host_reports(hosts: &[Host], names: &[String], host_of: &[usize], dir: &Path) -> Vec<HostReport> {
    hosts
        .iter()
        .enumerate()
        .map(|(i, h)| {
            let file = dir.join(format!("bridge-{}.json", h.name));
            let bridge: BridgeReport = std::fs::read_to_string(&file)
                .ok()
                .and_then(|t| serde_json::from_str(&t).ok())
                .unwrap_or_else(|| {
                    eprintln!(
                        "paracord demo: no report from the bridge of host {} ({}); its counts show as 0",
                        h.name,
                        file.display()
                    );
                    BridgeReport::default()
                });
            let _ = std::fs::remove_file(&file);
            HostReport {
                name: h.name.clone(),
                robots: (0..names.len())
                    .filter(|&r| host_of[r] == i)
                    .map(|r| names[r].clone())
                    .collect(),
                sent: bridge.sent,
                received: bridge.received,
                dropped: bridge.dropped,
                progress_latency: bridge.progress_latency,
            }
        })
        .collect()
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

/// Parses `STAGE:MS` of flag `flag`.
pub(crate) fn parse_stage_ms(flag: &'static str, text: &str) -> Result<(u64, u64), FaultFlagError> {
    match text.split_once(':') {
        Some((s, ms)) => Ok((
            whole(flag, text, "stage", s)?,
            whole(flag, text, "milliseconds", ms)?,
        )),
        None => Err(FaultFlagError::Form {
            flag,
            text: text.to_string(),
            form: "STAGE:MS",
            example: "4:1500",
        }),
    }
}

/// Parses `HOST:STAGE:MS` (`--partition`; HOST counts from 1).
pub(crate) fn parse_partition(text: &str) -> Result<(usize, u64, u64), FaultFlagError> {
    let parts: Vec<&str> = text.split(':').collect();
    match parts.as_slice() {
        [h, s, ms] => Ok((
            whole("--partition", text, "host", h)? as usize,
            whole("--partition", text, "stage", s)?,
            whole("--partition", text, "milliseconds", ms)?,
        )),
        _ => Err(FaultFlagError::Form {
            flag: "--partition",
            text: text.to_string(),
            form: "HOST:STAGE:MS",
            example: "2:4:1500",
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
