//! A fleet of real processes for the tests that run the executive
//! (`tests/fleet/executive.rs`, `tests/fleet/chaos.rs`): the daemons of one fleet under
//! the harness's watchdogs, an observer of its progress and commands in the
//! test process, and the checks on what it saw.

#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::ExitStatus;
use std::time::{Duration, Instant};

use super::harness::json::u32s;
use super::harness::{self, Daemon, FleetLock, Output, TestCommand, TestDir};
use iceoryx2::node::NodeView;
use iceoryx2::prelude::*;
use paracord::fleet::ipc::{self, command_kind, progress_status, Command, Progress, Receiver, Wakeup};
use serde_json::Value;

/// Backstop for every daemon a fleet starts: after this its watchdog kills it.
pub const FLEET_WATCHDOG: Duration = Duration::from_secs(240);
/// A `paracord demo` run (its own deadline is a few seconds; this is against hangs).
pub const DEMO_WATCHDOG: Duration = Duration::from_secs(90);
/// A short command (`build`, `stop`, `set-weights`, a refused `publish`).
pub const TOOL_WATCHDOG: Duration = Duration::from_secs(30);
/// A fleet run started by hand reaching its goal.
pub const RUN_WATCHDOG: Duration = Duration::from_secs(40);
/// A daemon exiting after STOP or SIGTERM.
pub const EXIT_WATCHDOG: Duration = Duration::from_secs(15);

pub fn fixture(name: &str) -> PathBuf {
    harness::root().join("tests/data/fleet").join(name)
}

// ---------------------------------------------------------------------------
// A fleet of processes
// ---------------------------------------------------------------------------

/// The processes of one fleet, with their logs in `$TMPDIR/paracord-FLEET/`
/// (where `paracord demo` logs the fleet it starts, too).
pub struct Fleet {
    pub name: String,
    // Daemons are dropped (killed, and their logs shown if the test fails)
    // before the directory is.
    pub procs: Vec<Daemon>,
    pub dir: TestDir,
}

impl Fleet {
    /// A fleet named after `test`; only a test holding the fleet lock starts one.
    pub fn new(lock: &FleetLock, test: &str) -> Fleet {
        let name = lock.fleet_name(test);
        let dir = TestDir::at(harness::demo_log_dir(&name));
        Fleet {
            name,
            procs: Vec::new(),
            dir,
        }
    }

    pub fn log_path(&self, role: &str) -> PathBuf {
        self.dir.join(format!("{role}.log"))
    }

    /// Fails the test with `msg` and the state of every process (Drop kills
    /// the rest and shows every log).
    pub fn fail(&self, msg: &str) -> ! {
        let states: Vec<String> = self
            .procs
            .iter()
            .map(|p| match p.exited() {
                Some(s) => format!("{} exited with {s}", p.role()),
                None => format!("{} running", p.role()),
            })
            .collect();
        panic!("fleet {}: {msg}\nprocesses: {}", self.name, states.join(", "));
    }

    /// Starts a daemon; its stdout and stderr go (appended) to `ROLE.log`.
    pub fn spawn(&mut self, role: &str, args: &[&str]) {
        let daemon = TestCommand::paracord()
            .args(args)
            .deadline(FLEET_WATCHDOG)
            .spawn(role, &self.log_path(role));
        self.procs.push(daemon);
    }

    pub fn publisher(&mut self, table: &Path) {
        let (t, f) = (table.display().to_string(), self.name.clone());
        self.spawn("publisher", &["publish", &t, "--fleet", &f]);
    }

    pub fn tracker(&mut self, robot: &str) {
        self.tracker_with(robot, &[]);
    }

    /// A tracker with more `track-sim` flags (`--delay STAGE:MS`, ...).
    pub fn tracker_with(&mut self, robot: &str, extra: &[&str]) {
        let f = self.name.clone();
        let mut args = vec!["track-sim", "--fleet", &f, "--robot", robot];
        args.extend_from_slice(extra);
        self.spawn(&format!("track-{robot}"), &args);
    }

    pub fn executor(&mut self, robot: &str) {
        let f = self.name.clone();
        self.spawn(
            &format!("exec-{robot}"),
            &["exec", "--fleet", &f, "--robot", robot],
        );
    }

    /// Runs a command to its end (killed after `limit`); stdout in
    /// `ROLE.stdout`, stderr in `ROLE.log`, both returned.
    pub fn run(&mut self, role: &str, args: &[&str], limit: Duration) -> Output {
        TestCommand::paracord()
            .args(args)
            .deadline(limit)
            .capture_to(&self.dir, role)
            .run()
    }

    /// Runs a command that must succeed; returns its stdout.
    pub fn run_ok(&mut self, role: &str, args: &[&str]) -> String {
        let out = self.run(role, args, TOOL_WATCHDOG);
        if !out.status.success() {
            self.fail(&format!(
                "`paracord {}` failed with {}:\n{}",
                args.join(" "),
                out.status,
                out.stderr
            ));
        }
        out.stdout
    }

    pub fn index(&self, role: &str) -> usize {
        self.procs
            .iter()
            .rposition(|p| p.role() == role && p.exited().is_none())
            .unwrap_or_else(|| self.fail(&format!("no running process {role}")))
    }

    /// SIGKILLs a daemon and reaps it.
    pub fn kill(&mut self, role: &str) {
        let i = self.index(role);
        self.procs[i].kill();
    }

    /// Sends SIGTERM to one daemon (not its group).
    pub fn terminate(&self, role: &str) {
        let p = &self.procs[self.index(role)];
        if !p.signal("TERM") {
            self.fail(&format!("kill -TERM {} ({role}) failed", p.pid()));
        }
    }

    /// Starts a daemon again with the arguments it had.
    pub fn restart(&mut self, role: &str) {
        let command = self
            .procs
            .iter()
            .rev()
            .find(|p| p.role() == role)
            .unwrap_or_else(|| self.fail(&format!("no process {role} to restart")))
            .command()
            .clone();
        let daemon = command.spawn(role, &self.log_path(role));
        self.procs.push(daemon);
    }

    /// Fails if a daemon that should be running has exited.
    pub fn check_running(&mut self) {
        for i in 0..self.procs.len() {
            if self.procs[i].exited().is_none() {
                if let Some(s) = self.procs[i].try_wait() {
                    let role = self.procs[i].role().to_string();
                    self.fail(&format!("{role} exited unexpectedly with {s}"));
                }
            }
        }
    }

    /// Waits until the daemon `role` exits; its status.
    pub fn wait_exit(&mut self, role: &str, limit: Duration) -> ExitStatus {
        let i = self.index(role);
        self.procs[i]
            .wait_timeout(limit)
            .unwrap_or_else(|| self.fail(&format!("watchdog: {role} did not exit within {limit:?}")))
    }

    /// `paracord stop`, then every daemon must exit 0.
    pub fn stop(&mut self) {
        let f = self.name.clone();
        self.run_ok("stop", &["stop", "--fleet", &f]);
        let running: Vec<String> = self
            .procs
            .iter()
            .filter(|p| p.exited().is_none())
            .map(|p| p.role().to_string())
            .collect();
        for role in running {
            let s = self.wait_exit(&role, EXIT_WATCHDOG);
            if !s.success() {
                self.fail(&format!("{role} exited with {s} after `paracord stop`"));
            }
        }
    }

    /// Builds `scenario` into this fleet's directory and describes the table.
    pub fn build(&mut self, scenario: &str, file: &str) -> Table {
        let path = self.dir.join(file);
        let (s, p) = (
            fixture(scenario).display().to_string(),
            path.display().to_string(),
        );
        self.run_ok(&format!("build-{file}"), &["build", &s, "-o", &p, "--json"]);
        let inspect = json(&self.run_ok("inspect", &["inspect", &p, "--json"]));
        let solve = json(&self.run_ok("solve", &["solve", &p, "--json"]));
        let robots = inspect["robots"].as_array().expect("inspect robots");
        let selected = solve["selected"].as_u64().expect("solve selected") as usize;
        Table {
            path,
            robots: robots
                .iter()
                .map(|r| r["name"].as_str().expect("name").to_string())
                .collect(),
            goal: robots
                .iter()
                .map(|r| r["goal_cell"].as_u64().expect("goal_cell") as u32)
                .collect(),
            planned: u32s(&solve["strategies"][selected]["losses"]),
        }
    }

    /// Starts publisher, trackers and executors of `table`, in that order.
    pub fn start(&mut self, table: &Table) {
        self.start_with(table, &[]);
    }

    /// [`Fleet::start`] with `tracker_args` given to every tracker.
    pub fn start_with(&mut self, table: &Table, tracker_args: &[&str]) {
        self.publisher(&table.path);
        for r in &table.robots {
            self.tracker_with(r, tracker_args);
        }
        for r in &table.robots {
            self.executor(r);
        }
    }

    /// Polls `obs` until `cond` holds; fails after `limit` or when a daemon dies.
    pub fn wait_for(
        &mut self,
        obs: &mut Observer,
        what: &str,
        limit: Duration,
        cond: impl Fn(&Observer) -> bool,
    ) {
        self.wait_for_pumping(obs, || {}, what, limit, cond);
    }

    /// [`Fleet::wait_for`], calling `pump` on every poll too (to drain
    /// another subscriber of the test).
    pub fn wait_for_pumping(
        &mut self,
        obs: &mut Observer,
        mut pump: impl FnMut(),
        what: &str,
        limit: Duration,
        cond: impl Fn(&Observer) -> bool,
    ) {
        let deadline = Instant::now() + limit;
        loop {
            obs.pump();
            pump();
            if cond(obs) {
                return;
            }
            self.check_running();
            if Instant::now() > deadline {
                self.fail(&format!(
                    "watchdog: {what} did not happen within {limit:?}; latest progress {:?}",
                    obs.latest
                ));
            }
            std::thread::sleep(Duration::from_millis(10));
        }
    }

    /// Polls until no node of this fleet (alive or dead) other than `except` remains.
    pub fn wait_nodes_gone(&self, what: &str, dead_only: bool) {
        let deadline = Instant::now() + Duration::from_secs(10);
        loop {
            let nodes: Vec<(String, bool)> = fleet_nodes(&self.name)
                .into_iter()
                .filter(|(_, alive)| !dead_only || !alive)
                .collect();
            if nodes.is_empty() {
                return;
            }
            if Instant::now() > deadline {
                self.fail(&format!("{what}: nodes still there after 10 s: {nodes:?}"));
            }
            std::thread::sleep(Duration::from_millis(50));
        }
    }

    /// Runs `paracord demo --json` with this fleet's name; exit status and report.
    pub fn demo(&mut self, scenario: &str, extra: &[&str]) -> (ExitStatus, Value) {
        let (s, f) = (fixture(scenario).display().to_string(), self.name.clone());
        let mut args = vec!["demo", &s, "--json", "--fleet", &f];
        args.extend_from_slice(extra);
        let out = self.run("demo", &args, DEMO_WATCHDOG);
        let report: Value = serde_json::from_str(&out.stdout).unwrap_or_else(|e| {
            self.fail(&format!(
                "demo exited with {} and printed no report ({e}):\n{}{}",
                out.status, out.stdout, out.stderr
            ))
        });
        (out.status, report)
    }
}

impl Drop for Fleet {
    fn drop(&mut self) {
        if std::thread::panicking() {
            // The logs of the commands run to their end and of the processes
            // a `paracord demo` started; the daemons show their own.
            let own: Vec<&Path> = self.procs.iter().map(|p| p.log_path()).collect();
            eprintln!("{}", harness::log_tails(&self.dir, &own));
        }
    }
}

pub fn json(text: &str) -> Value {
    harness::json::parse(text)
}

/// A table built for a test.
#[derive(Clone)]
pub struct Table {
    pub path: PathBuf,
    pub robots: Vec<String>,
    pub goal: Vec<u32>,
    /// Losses of the strategy the default weights select from the start.
    pub planned: Vec<u32>,
}

/// Nodes of `fleet`: (name, alive).
pub fn fleet_nodes(fleet: &str) -> Vec<(String, bool)> {
    let prefix = format!("paracord.{fleet}.");
    let mut out = Vec::new();
    let _ = Node::<ipc::Svc>::list(&ipc::config(), |state| {
        let (details, alive) = match &state {
            NodeState::Alive(v) => (v.details().clone(), true),
            NodeState::Dead(v) => (v.details().clone(), false),
            _ => (None, false),
        };
        if let Some(d) = details {
            if d.name().as_str().starts_with(&prefix) {
                out.push((d.name().as_str().to_string(), alive));
            }
        }
        CallbackProgression::Continue
    });
    out
}

// ---------------------------------------------------------------------------
// An observer in the test process
// ---------------------------------------------------------------------------

/// Subscribes to every robot's progress and commands, as `paracord demo` does.
pub struct Observer {
    pub goal: Vec<u32>,
    pub latest: Vec<Option<Progress>>,
    pub progress_seen: Vec<Progress>,
    pub commands_seen: Vec<Command>,
    pub last_hello: Option<Instant>,
    pub progress: Vec<Receiver<Progress>>,
    pub commands: Vec<Receiver<Command>>,
    pub wake: Wakeup,
    pub _node: Node<ipc::Svc>,
}

impl Observer {
    pub fn new(fleet: &str, table: &Table) -> Observer {
        Observer::under(fleet, table, None)
    }

    /// An observer under iceoryx2 root `root` (one "host" of several; `None`:
    /// the test process's root).
    pub fn under(fleet: &str, table: &Table, root: Option<&str>) -> Observer {
        let name = format!("paracord.{fleet}.observer");
        // Signal handling off: this is the test harness's process.
        let node = NodeBuilder::new()
            .name(&NodeName::new(&name).expect("node name"))
            .config(&match root {
                Some(r) => ipc::config_for(Some(r)),
                None => ipc::config(),
            })
            .signal_handling_mode(SignalHandlingMode::Disabled)
            .create::<ipc::Svc>()
            .expect("creating the observer node");
        let wake = Wakeup::new(&node, fleet).expect("fleet events");
        let progress = table
            .robots
            .iter()
            .map(|r| Receiver::new(ipc::progress_service(&node, fleet, r).unwrap(), "progress").unwrap())
            .collect();
        let commands = table
            .robots
            .iter()
            .map(|r| Receiver::new(ipc::command_service(&node, fleet, r).unwrap(), "command").unwrap())
            .collect();
        Observer {
            goal: table.goal.clone(),
            latest: vec![None; table.robots.len()],
            progress_seen: Vec::new(),
            commands_seen: Vec::new(),
            last_hello: None,
            progress,
            commands,
            wake,
            _node: node,
        }
    }

    /// Takes in everything that arrived; now and then asks publishers for their history.
    pub fn pump(&mut self) {
        self.wake.drain_all().expect("draining fleet events");
        // Messages number a robot within its table (its group's, for a
        // table set); what robot i's services carry is kept as robot i's.
        for (i, rx) in self.progress.iter().enumerate() {
            let (latest, seen) = (&mut self.latest[i], &mut self.progress_seen);
            rx.drain(|mut p| {
                p.robot = i as u32;
                if latest.is_none_or(|l| p.stage_done >= l.stage_done) {
                    *latest = Some(p);
                }
                seen.push(p);
            })
            .expect("receiving progress");
        }
        for (i, rx) in self.commands.iter().enumerate() {
            rx.drain(|mut c| {
                c.robot = i as u32;
                self.commands_seen.push(c)
            })
            .expect("receiving commands");
        }
        if self
            .last_hello
            .is_none_or(|t| t.elapsed() > Duration::from_millis(300))
        {
            self.wake.notify(ipc::EV_HELLO).expect("notifying the fleet");
            self.last_hello = Some(Instant::now());
        }
    }

    /// Every robot reported being done at its goal cell.
    pub fn all_at_goal(&self) -> bool {
        self.latest
            .iter()
            .zip(&self.goal)
            .all(|(p, &g)| p.is_some_and(|p| p.cell == g && p.status == progress_status::DONE))
    }

    /// The stage every robot has finished.
    pub fn fleet_stage(&self) -> u64 {
        self.latest
            .iter()
            .map(|p| p.map_or(0, |p| p.stage_done))
            .min()
            .unwrap_or(0)
    }

    /// The stage at which each robot first reported being done at its goal.
    pub fn arrival_stages(&self) -> Vec<Option<u32>> {
        (0..self.goal.len())
            .map(|r| {
                self.progress_seen
                    .iter()
                    .filter(|p| {
                        p.robot as usize == r && p.cell == self.goal[r] && p.status == progress_status::DONE
                    })
                    .map(|p| p.stage_done as u32)
                    .min()
            })
            .collect()
    }

    /// Move/halt commands of robot `r`, one per stage, first sent first.
    pub fn stage_commands(&self, r: usize) -> Vec<Command> {
        let mut out: Vec<Command> = Vec::new();
        for c in &self.commands_seen {
            if c.robot as usize == r
                && c.kind != command_kind::HALT_NOW
                && !out.iter().any(|o| o.stage == c.stage)
            {
                out.push(*c);
            }
        }
        out.sort_by_key(|c| c.stage);
        out
    }
}

pub fn wait_alive(fleet: &mut Fleet, role: &str) {
    let deadline = Instant::now() + Duration::from_secs(10);
    while !ipc::node_alive(&fleet.name, role) {
        fleet.check_running();
        if Instant::now() > deadline {
            fleet.fail(&format!("node {role} did not come up within 10 s"));
        }
        std::thread::sleep(Duration::from_millis(20));
    }
}

pub fn assert_arrivals_as_planned(fleet: &Fleet, obs: &Observer, table: &Table) {
    let arrived = obs.arrival_stages();
    let planned: Vec<Option<u32>> = table.planned.iter().map(|&l| Some(l)).collect();
    if arrived != planned {
        fleet.fail(&format!(
            "robots {:?} arrived at stages {arrived:?}, planned {planned:?}",
            table.robots
        ));
    }
}

// ---------------------------------------------------------------------------
// Clearance, recomputed here from recorded poses
// ---------------------------------------------------------------------------

/// A track's position at `t`: linear between poses, held before the first
/// and after the last.
pub fn track_at(track: &[(f64, f64, f64)], t: f64) -> (f64, f64) {
    let k = track.partition_point(|p| p.0 <= t);
    if k == 0 {
        return (track[0].1, track[0].2);
    }
    if k == track.len() {
        return (track[k - 1].1, track[k - 1].2);
    }
    let (a, b) = (track[k - 1], track[k]);
    let u = if b.0 > a.0 { (t - a.0) / (b.0 - a.0) } else { 1.0 };
    (a.1 + (b.1 - a.1) * u, a.2 + (b.2 - a.2) * u)
}

/// Two discs of radii summing to `radii` moving along the piecewise-linear
/// tracks `a` and `b`: the smallest signed distance, exact on every interval
/// between poses (both move linearly there), and the separate episodes of
/// overlap deeper than `depth`.
pub fn disc_clearance(a: &[(f64, f64, f64)], b: &[(f64, f64, f64)], radii: f64, depth: f64) -> (f64, usize) {
    let mut times: Vec<f64> = a.iter().chain(b).map(|p| p.0).collect();
    times.sort_by(f64::total_cmp);
    times.dedup();
    let gap = |t: f64| {
        let (p, q) = (track_at(a, t), track_at(b, t));
        (p.0 - q.0, p.1 - q.1)
    };
    let (mut min, mut episodes) = (f64::INFINITY, 0);
    for w in times.windows(2) {
        let (d0, d1) = (gap(w[0]), gap(w[1]));
        // |d0 + (d1 - d0) u| over u in [0, 1].
        let (vx, vy) = (d1.0 - d0.0, d1.1 - d0.1);
        let vv = vx * vx + vy * vy;
        let u = if vv > 0.0 {
            (-(d0.0 * vx + d0.1 * vy) / vv).clamp(0.0, 1.0)
        } else {
            0.0
        };
        let lo = (d0.0 + vx * u).hypot(d0.1 + vy * u) - radii;
        let start = d0.0.hypot(d0.1) - radii;
        min = min.min(lo).min(d1.0.hypot(d1.1) - radii);
        // The distance is convex over the interval, so it is deep over one
        // part of it at most: an episode begins here if that part does not
        // start at the interval's start (where the previous one went on).
        if lo < -depth && start >= -depth {
            episodes += 1;
        }
    }
    (min, episodes)
}
