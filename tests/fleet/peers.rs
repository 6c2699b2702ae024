//! Foreign and buggy peers of a running fleet, as separate OS processes over
//! real iceoryx2 shared memory (docs/design.md, "The executive"): the test
//! process joins the fleet through the library's own services and publishes
//! what a genuine process never would, and the fleet must ignore it, with a
//! log line, and run as planned.
//!
//! - A corrupted table sample (one body byte flipped, header and metadata
//!   checksums intact, so that only the body checksum catches it) is refused
//!   by every executor before any command, as the first table and as a new
//!   version.
//! - Table samples of another scenario, or of a version not newer than the
//!   one in use, and a REPLACE_TABLE naming another scenario's table.
//! - Weight changes for another fleet size or with weights that are not
//!   positive, and control messages of unknown kind.
//! - Progress naming an unknown robot index, another robot than its service,
//!   or a cell the robot does not have.
//! - Progress for a stage far in the future or far in the past.
//!
//! In every case each process stays up (no panic), no robot gets a command
//! it would not have got (one per stage, no HALT_NOW, as many MOVEs as cells
//! to its goal, from the table version and weights in force) and every robot
//! arrives at the stage planned. Every test takes the harness's fleet lock
//! and has a fleet name of its own; the fleet's logs are in
//! `$TMPDIR/paracord-FLEET/ROLE.log` and are shown when a test fails.
//!
//! Fixtures (`tests/data/fleet/`): `cross-sync.json` (two discs crossing,
//! dt 0.2 s, losses [8, 11]) and `cross-weights.json` (who yields is decided
//! at stage 9: [14, 17] with weights 1,1, [17, 14] with 1,10).

use crate::support::harness;

use std::fs;
use std::ops::RangeInclusive;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use harness::json::u32s;
use harness::{Daemon, FleetLock, TestCommand, TestDir};
use iceoryx2::prelude::*;
use paracord::fleet::ipc::{
    self, command_kind, control_kind, progress_status, Command, Control, Progress, Receiver, Sender,
    TablePublisher, Wakeup,
};
use paracord::table::{TableView, HEADER_LEN};
use serde_json::Value;

/// Backstop for every daemon: after this its watchdog kills it.
const FLEET_WATCHDOG: Duration = Duration::from_secs(180);
/// A short command (`build`, `inspect`, `solve`, `stop`).
const TOOL_WATCHDOG: Duration = Duration::from_secs(30);
/// A fleet run reaching its goal, or a log line appearing.
const RUN_WATCHDOG: Duration = Duration::from_secs(40);
/// A daemon exiting after STOP.
const EXIT_WATCHDOG: Duration = Duration::from_secs(15);

/// `sent_ns` of every message this test forges, so that its own observer
/// (which hears them too) can tell them from the fleet's.
const FORGED_NS: u64 = 42;

fn fixture(name: &str) -> PathBuf {
    harness::root().join("tests/data/fleet").join(name)
}

// ---------------------------------------------------------------------------
// A fleet of processes
// ---------------------------------------------------------------------------

/// A table built for a test.
struct Table {
    path: PathBuf,
    robots: Vec<String>,
    goal: Vec<u32>,
    /// Losses of the strategy the default weights select from the start.
    planned: Vec<u32>,
}

impl Table {
    fn bytes(&self) -> Vec<u8> {
        fs::read(&self.path).unwrap_or_else(|e| panic!("cannot read {}: {e}", self.path.display()))
    }

    fn hash(&self) -> u64 {
        scenario_hash(&self.bytes())
    }
}

fn scenario_hash(bytes: &[u8]) -> u64 {
    TableView::parse(bytes)
        .expect("a valid table")
        .meta()
        .scenario_hash
}

/// The processes of one fleet, logging to `$TMPDIR/paracord-FLEET/ROLE.log`.
struct Fleet {
    name: String,
    // Dropped (killed, logs shown on failure) before the directory.
    procs: Vec<Daemon>,
    dir: TestDir,
}

impl Fleet {
    fn new(lock: &FleetLock, test: &str) -> Fleet {
        let name = lock.fleet_name(test);
        let dir = TestDir::at(harness::demo_log_dir(&name));
        Fleet {
            name,
            procs: Vec::new(),
            dir,
        }
    }

    fn log_path(&self, role: &str) -> PathBuf {
        self.dir.join(format!("{role}.log"))
    }

    fn log(&self, role: &str) -> String {
        String::from_utf8_lossy(&fs::read(self.log_path(role)).unwrap_or_default()).into_owned()
    }

    fn fail(&self, msg: &str) -> ! {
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

    fn spawn(&mut self, role: &str, args: &[&str]) {
        let daemon = TestCommand::paracord()
            .args(args)
            .deadline(FLEET_WATCHDOG)
            .spawn(role, &self.log_path(role));
        self.procs.push(daemon);
    }

    fn publisher(&mut self, table: &Table) {
        let (t, f) = (table.path.display().to_string(), self.name.clone());
        self.spawn("publisher", &["publish", &t, "--fleet", &f]);
    }

    /// Trackers, then executors, of every robot of `table`.
    fn robots(&mut self, table: &Table) {
        let f = self.name.clone();
        for r in &table.robots {
            self.spawn(&format!("track-{r}"), &["track-sim", "--fleet", &f, "--robot", r]);
        }
        for r in &table.robots {
            self.spawn(&format!("exec-{r}"), &["exec", "--fleet", &f, "--robot", r]);
        }
    }

    /// Runs a command that must succeed; its stdout.
    fn run_ok(&self, role: &str, args: &[&str]) -> String {
        let out = TestCommand::paracord()
            .args(args)
            .deadline(TOOL_WATCHDOG)
            .capture_to(&self.dir, role)
            .run();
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

    /// Builds `scenario` into this fleet's directory and describes the table.
    fn build(&self, scenario: &str, file: &str) -> Table {
        let path = self.dir.join(file);
        let (s, p) = (
            fixture(scenario).display().to_string(),
            path.display().to_string(),
        );
        self.run_ok(&format!("build-{file}"), &["build", &s, "-o", &p]);
        let inspect: Value = harness::json::parse(&self.run_ok("inspect", &["inspect", &p, "--json"]));
        let solve: Value = harness::json::parse(&self.run_ok("solve", &["solve", &p, "--json"]));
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

    /// Fails if a daemon has exited, or if any log tells of a panic.
    fn check_running(&mut self) {
        for i in 0..self.procs.len() {
            if self.procs[i].exited().is_none() {
                if let Some(s) = self.procs[i].try_wait() {
                    let role = self.procs[i].role().to_string();
                    self.fail(&format!("{role} exited unexpectedly with {s}"));
                }
            }
        }
        for p in &self.procs {
            if p.log().contains("panicked") {
                self.fail(&format!("{} panicked", p.role()));
            }
        }
    }

    /// Polls `peer` until `cond` holds; fails after `limit` or when a daemon dies.
    fn wait_for(
        &mut self,
        peer: &mut Peer,
        what: &str,
        limit: Duration,
        cond: impl Fn(&Fleet, &Peer) -> bool,
    ) {
        let deadline = Instant::now() + limit;
        loop {
            peer.pump();
            if cond(self, peer) {
                return;
            }
            self.check_running();
            if Instant::now() > deadline {
                self.fail(&format!(
                    "watchdog: {what} did not happen within {limit:?}; latest progress {:?}",
                    peer.latest
                ));
            }
            std::thread::sleep(Duration::from_millis(5));
        }
    }

    /// Waits until the log of every role in `roles` contains `line`.
    fn wait_log(&mut self, peer: &mut Peer, roles: &[String], line: &str) {
        let what = format!("{line:?} in the logs of {}", roles.join(", "));
        self.wait_for(peer, &what, RUN_WATCHDOG, |f, _| {
            roles.iter().all(|r| f.log(r).contains(line))
        });
    }

    /// Every robot at its goal, then the checks of every test: each process
    /// still up, and every robot commanded exactly as planned from table
    /// `version` with the table's default weights.
    fn finish(&mut self, peer: &mut Peer, table: &Table, version: u64) {
        self.finish_from(peer, table, version..=version);
    }

    /// [`finish`](Self::finish), the commands from table versions in
    /// `versions`, never an older one after a newer one.
    fn finish_from(&mut self, peer: &mut Peer, table: &Table, versions: RangeInclusive<u64>) {
        self.wait_for(peer, "every robot at its goal", RUN_WATCHDOG, |_, p| {
            p.all_at_goal()
        });
        // A moment for anything late to show.
        let settle = Instant::now() + Duration::from_millis(300);
        while Instant::now() < settle {
            peer.pump();
            std::thread::sleep(Duration::from_millis(10));
        }
        self.check_running();
        let arrived = peer.arrival_stages();
        let planned: Vec<Option<u32>> = table.planned.iter().map(|&l| Some(l)).collect();
        if arrived != planned {
            self.fail(&format!(
                "robots {:?} arrived at stages {arrived:?}, planned {planned:?}",
                table.robots
            ));
        }
        self.assert_commanded_as_planned(peer, table, versions);
    }

    /// One command per stage 1..=k per robot, no HALT_NOW, as many MOVEs as
    /// cells to its goal (fixed paths), all from table versions in
    /// `versions` (never an older one after a newer one) and the default
    /// weights.
    fn assert_commanded_as_planned(&self, peer: &Peer, table: &Table, versions: RangeInclusive<u64>) {
        for (r, name) in table.robots.iter().enumerate() {
            let cmds: Vec<&Command> = peer
                .commands_seen
                .iter()
                .filter(|c| c.robot as usize == r)
                .collect();
            let stages: Vec<u64> = cmds.iter().map(|c| c.stage).collect();
            let moves = cmds.iter().filter(|c| c.kind == command_kind::MOVE).count();
            let ok = stages == (1..=stages.len() as u64).collect::<Vec<_>>()
                && cmds.iter().all(|c| c.kind != command_kind::HALT_NOW)
                && moves == table.goal[r] as usize
                && cmds
                    .iter()
                    .all(|c| versions.contains(&c.table_version) && c.weights_seq == 0)
                && cmds.windows(2).all(|w| w[0].table_version <= w[1].table_version);
            if !ok {
                self.fail(&format!(
                    "{name}: expected one command per stage, no HALT_NOW, {} MOVEs, table versions {versions:?}, \
                     default weights; got (stage, kind, target, version, weights) {:?}",
                    table.goal[r],
                    cmds.iter()
                        .map(|c| (c.stage, c.kind, c.target_cell, c.table_version, c.weights_seq))
                        .collect::<Vec<_>>()
                ));
            }
        }
    }

    /// `paracord stop`; every daemon must exit 0.
    fn stop(&mut self) {
        let f = self.name.clone();
        self.run_ok("stop", &["stop", "--fleet", &f]);
        for i in 0..self.procs.len() {
            if self.procs[i].exited().is_some() {
                continue;
            }
            let role = self.procs[i].role().to_string();
            match self.procs[i].wait_timeout(EXIT_WATCHDOG) {
                Some(s) if s.success() => {}
                Some(s) => self.fail(&format!("{role} exited with {s} after `paracord stop`")),
                None => self.fail(&format!(
                    "{role} did not exit within {EXIT_WATCHDOG:?} of `paracord stop`"
                )),
            }
        }
    }
}

impl Drop for Fleet {
    fn drop(&mut self) {
        if std::thread::panicking() {
            let own: Vec<&Path> = self.procs.iter().map(|p| p.log_path()).collect();
            eprintln!("{}", harness::log_tails(&self.dir, &own));
        }
    }
}

fn execs(table: &Table) -> Vec<String> {
    table.robots.iter().map(|r| format!("exec-{r}")).collect()
}

// ---------------------------------------------------------------------------
// The foreign peer: a node of the fleet in the test process
// ---------------------------------------------------------------------------

/// Joins the fleet from the test process: observes every robot's progress
/// and commands (as `paracord demo` does), and publishes whatever a test
/// forges on the fleet's table, control and progress services.
struct Peer {
    fleet: String,
    goal: Vec<u32>,
    latest: Vec<Option<Progress>>,
    progress_seen: Vec<Progress>,
    commands_seen: Vec<Command>,
    progress_rx: Vec<Receiver<Progress>>,
    commands_rx: Vec<Receiver<Command>>,
    progress_tx: Vec<Sender<Progress>>,
    control_tx: Sender<Control>,
    table_tx: Option<TablePublisher>,
    last_hello: Option<Instant>,
    wake: Wakeup,
    node: Node<ipc::Svc>,
}

impl Peer {
    fn new(fleet: &str, table: &Table) -> Peer {
        let name = format!("paracord.{fleet}.peer");
        // Signal handling off: this is the test harness's process.
        let node = NodeBuilder::new()
            .name(&NodeName::new(&name).expect("node name"))
            .config(&ipc::config())
            .signal_handling_mode(SignalHandlingMode::Disabled)
            .create::<ipc::Svc>()
            .expect("creating the peer node");
        let wake = Wakeup::new(&node, fleet).expect("fleet events");
        let progress = |r: &String| ipc::progress_service(&node, fleet, r).expect("progress service");
        Peer {
            fleet: fleet.to_string(),
            goal: table.goal.clone(),
            latest: vec![None; table.robots.len()],
            progress_seen: Vec::new(),
            commands_seen: Vec::new(),
            progress_rx: table
                .robots
                .iter()
                .map(|r| Receiver::new(progress(r), "progress").expect("progress subscriber"))
                .collect(),
            commands_rx: table
                .robots
                .iter()
                .map(|r| {
                    let service = ipc::command_service(&node, fleet, r).expect("command service");
                    Receiver::new(service, "command").expect("command subscriber")
                })
                .collect(),
            progress_tx: table
                .robots
                .iter()
                .map(|r| Sender::new(progress(r), "progress").expect("progress publisher"))
                .collect(),
            control_tx: Sender::new(
                ipc::control_service(&node, fleet).expect("control service"),
                "control",
            )
            .expect("control publisher"),
            table_tx: None,
            last_hello: None,
            wake,
            node,
        }
    }

    /// Takes in what arrived; answers hellos with this peer's history, and
    /// now and then asks for the others'.
    fn pump(&mut self) {
        let woke = self.wake.wait(Duration::ZERO).expect("reading fleet events");
        if woke.hello {
            for tx in &self.progress_tx {
                tx.update_connections().expect("progress connections");
            }
            self.control_tx.update_connections().expect("control connections");
            if let Some(t) = &self.table_tx {
                t.update_connections().expect("table connections");
                self.wake.notify(ipc::EV_TABLE).expect("notifying the fleet");
            }
        }
        for (i, rx) in self.progress_rx.iter().enumerate() {
            let (latest, seen) = (&mut self.latest[i], &mut self.progress_seen);
            rx.drain(|p| {
                // Only the fleet's own reports: not what this test forged.
                if p.sent_ns == FORGED_NS || p.robot as usize != i {
                    return;
                }
                if latest.is_none_or(|l| p.stage_done >= l.stage_done) {
                    *latest = Some(p);
                }
                seen.push(p);
            })
            .expect("receiving progress");
        }
        for rx in &self.commands_rx {
            rx.drain(|c| self.commands_seen.push(c))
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

    /// Publishes `bytes` on the fleet's table service as `version` (a second
    /// publisher beside `paracord publish`, or the only one).
    fn publish_table(&mut self, bytes: &[u8], version: u64, hash: u64) {
        if self.table_tx.is_none() {
            // Room for any table of these tests without a second segment.
            let tx = TablePublisher::new(&self.node, &self.fleet).expect("table publisher");
            self.table_tx = Some(tx);
        }
        let tx = self.table_tx.as_ref().expect("table publisher");
        tx.publish(bytes, version, hash).expect("publishing the table");
        self.wake.notify(ipc::EV_TABLE).expect("notifying the fleet");
    }

    fn send_control(&self, c: Control) {
        self.control_tx.send(c).expect("sending control");
        self.wake.notify(ipc::EV_CONTROL).expect("notifying the fleet");
    }

    /// Sends `p` on the progress service of robot `service` (whatever robot `p` names).
    fn send_progress(&self, service: usize, mut p: Progress) {
        p.sent_ns = FORGED_NS;
        self.progress_tx[service].send(p).expect("sending progress");
        self.wake.notify(ipc::EV_PROGRESS).expect("notifying the fleet");
    }

    fn all_at_goal(&self) -> bool {
        self.latest
            .iter()
            .zip(&self.goal)
            .all(|(p, &g)| p.is_some_and(|p| p.cell == g && p.status == progress_status::DONE))
    }

    /// The stage every robot has finished.
    fn fleet_stage(&self) -> u64 {
        self.latest
            .iter()
            .map(|p| p.map_or(0, |p| p.stage_done))
            .min()
            .unwrap_or(0)
    }

    /// The stage at which each robot first reported being done at its goal.
    fn arrival_stages(&self) -> Vec<Option<u32>> {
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
}

/// `bytes` with one byte in the middle of the body flipped; the header
/// (with the body checksum it stores) and the metadata are left intact.
fn flip_body_byte(bytes: &[u8]) -> Vec<u8> {
    let body_offset = u64::from_le_bytes(bytes[24..32].try_into().expect("8 bytes")) as usize;
    assert!(body_offset >= HEADER_LEN && body_offset < bytes.len());
    let mut bad = bytes.to_vec();
    let at = body_offset + (bytes.len() - body_offset) / 2;
    bad[at] ^= 0x5a;
    assert!(
        TableView::parse(&bad).is_ok(),
        "header and metadata still parse: only the body checksum can catch it"
    );
    assert!(TableView::parse(&bad).unwrap().verify_body().is_err());
    bad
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

fn report(robot: u32, stage_done: u64, cell: u32) -> Progress {
    Progress {
        stage_done,
        robot,
        cell,
        prev_cell: cell,
        status: progress_status::DONE,
        ..Progress::default()
    }
}

// ---------------------------------------------------------------------------
// Tables
// ---------------------------------------------------------------------------

#[test]
fn corrupted_table_sample_is_refused_before_any_move() {
    let one = harness::one_fleet_at_a_time();
    let mut fleet = Fleet::new(&one, "corruptshm");
    let table = fleet.build("cross-sync.json", "table.paracord");
    let good = table.bytes();
    let bad = flip_body_byte(&good);
    let mut peer = Peer::new(&fleet.name.clone(), &table);
    // The fleet's only table is the corrupted one (no `paracord publish`).
    peer.publish_table(&bad, 1, table.hash());
    fleet.robots(&table);
    fleet.wait_log(
        &mut peer,
        &execs(&table),
        "table version 1 refused: body checksum mismatch",
    );
    // Both trackers stand ready, so a verified table would have been moving
    // the fleet for a second: nothing is commanded.
    fleet.wait_for(&mut peer, "the trackers' first reports", RUN_WATCHDOG, |_, p| {
        p.latest.iter().all(Option::is_some)
    });
    let quiet = Instant::now() + Duration::from_secs(1);
    while Instant::now() < quiet {
        peer.pump();
        std::thread::sleep(Duration::from_millis(10));
    }
    fleet.check_running();
    if !peer.commands_seen.is_empty() || peer.fleet_stage() != 0 {
        fleet.fail(&format!(
            "commands from a corrupted table: {:?}; fleet stage {}",
            peer.commands_seen,
            peer.fleet_stage()
        ));
    }
    for role in execs(&table) {
        if fleet.log(&role).contains("verified table version 1") {
            fleet.fail(&format!("{role} verified the corrupted table"));
        }
    }
    // The executors kept waiting for a valid table: they take the next one.
    peer.publish_table(&good, 2, table.hash());
    fleet.wait_log(&mut peer, &execs(&table), "verified table version 2");
    fleet.finish(&mut peer, &table, 2);
    drop(peer);
    fleet.stop();
}

#[test]
fn corrupted_new_table_version_is_refused_and_the_fleet_keeps_its_table() {
    let one = harness::one_fleet_at_a_time();
    let mut fleet = Fleet::new(&one, "corruptv2");
    let table = fleet.build("cross-sync.json", "table.paracord");
    let bad = flip_body_byte(&table.bytes());
    let mut peer = Peer::new(&fleet.name.clone(), &table);
    fleet.publisher(&table);
    fleet.robots(&table);
    fleet.wait_for(&mut peer, "stage 2", RUN_WATCHDOG, |_, p| p.fleet_stage() >= 2);
    peer.publish_table(&bad, 2, table.hash());
    fleet.wait_log(
        &mut peer,
        &execs(&table),
        "table version 2 refused: body checksum mismatch",
    );
    fleet.finish(&mut peer, &table, 1);
    for role in execs(&table) {
        if fleet.log(&role).contains("switched to table version 2") {
            fleet.fail(&format!("{role} switched to the corrupted version"));
        }
    }
    drop(peer);
    fleet.stop();
}

#[test]
fn valid_new_version_from_the_publisher_is_verified_and_taken() {
    let one = harness::one_fleet_at_a_time();
    let mut fleet = Fleet::new(&one, "newversion");
    let table = fleet.build("cross-weights.json", "table.paracord");
    let mut peer = Peer::new(&fleet.name.clone(), &table);
    fleet.publisher(&table);
    fleet.robots(&table);
    fleet.wait_for(&mut peer, "stage 2", RUN_WATCHDOG, |_, p| p.fleet_stage() >= 2);
    let (t, f) = (table.path.display().to_string(), fleet.name.clone());
    let said = fleet.run_ok("replace", &["publish", &t, "--fleet", &f, "--replace"]);
    assert!(
        said.contains("table version 2 published"),
        "publish --replace said: {said}"
    );
    let execs = execs(&table);
    fleet.wait_log(&mut peer, &execs, "verified table version 2");
    fleet.wait_log(&mut peer, &execs, "switched to table version 2");
    fleet.finish_from(&mut peer, &table, 1..=2);
    if !peer.commands_seen.iter().any(|c| c.table_version == 2) {
        fleet.fail("no command came from table version 2");
    }
    drop(peer);
    fleet.stop();
}

#[test]
fn table_samples_of_another_scenario_or_an_old_version_are_ignored() {
    let one = harness::one_fleet_at_a_time();
    let mut fleet = Fleet::new(&one, "tableversions");
    let table = fleet.build("cross-sync.json", "table.paracord");
    let foreign = fleet.build("three-robust.json", "foreign.paracord");
    let mut peer = Peer::new(&fleet.name.clone(), &table);
    fleet.publisher(&table);
    fleet.robots(&table);
    fleet.wait_for(&mut peer, "stage 1", RUN_WATCHDOG, |_, p| p.fleet_stage() >= 1);
    // Another scenario's table, valid, as the next version.
    peer.publish_table(&foreign.bytes(), 2, foreign.hash());
    fleet.wait_log(
        &mut peer,
        &execs(&table),
        "refused table version 2: built from scenario \"three-robust\"",
    );
    // The fleet's own table again, as a version it already runs.
    peer.publish_table(&table.bytes(), 1, table.hash());
    fleet.wait_log(
        &mut peer,
        &execs(&table),
        "table version 1 published again (a restarted publisher, or another process); keeping the one attached",
    );
    // A replacement request naming another scenario's table, sent as a raw
    // control message (not through `publish --replace`, which checks it).
    let path = foreign.path.display().to_string();
    let mut replace = Control {
        seq: 7,
        kind: control_kind::REPLACE_TABLE,
        path_len: path.len() as u32,
        ..Control::default()
    };
    replace.path[..path.len()].copy_from_slice(path.as_bytes());
    peer.send_control(replace);
    fleet.wait_log(
        &mut peer,
        &["publisher".to_string()],
        &format!("replacement {path} refused: scenario \"three-robust\""),
    );
    fleet.finish(&mut peer, &table, 1);
    drop(peer);
    fleet.stop();
}

// ---------------------------------------------------------------------------
// Control
// ---------------------------------------------------------------------------

#[test]
fn weights_for_another_fleet_size_or_not_positive_and_unknown_control_are_ignored() {
    // cross-weights: with 1,10 from stage 9 north would go first.
    let one = harness::one_fleet_at_a_time();
    let mut fleet = Fleet::new(&one, "badweights");
    let table = fleet.build("cross-weights.json", "table.paracord");
    assert_eq!(table.planned, [14, 17], "the fixture's plan with weights 1,1");
    let mut peer = Peer::new(&fleet.name.clone(), &table);
    fleet.publisher(&table);
    fleet.robots(&table);
    fleet.wait_for(&mut peer, "the first commands", RUN_WATCHDOG, |_, p| {
        (0..2).all(|r| p.commands_seen.iter().any(|c| c.robot == r))
    });
    // Three weights for two robots (the first two would turn the run round).
    peer.send_control(weights(101, 9, &[1.0, 10.0, 1.0]));
    // Two weights, one of them not positive.
    peer.send_control(weights(102, 9, &[1.0, -10.0]));
    peer.send_control(weights(103, 9, &[f64::NAN, 10.0]));
    // A kind nobody knows.
    peer.send_control(Control {
        seq: 104,
        kind: 99,
        ..Control::default()
    });
    let execs = execs(&table);
    fleet.wait_log(
        &mut peer,
        &execs,
        "ignored a weight change (seq 101, 3 weights, from stage 9): needs one weight per robot (2), got 3",
    );
    fleet.wait_log(&mut peer, &execs, "ignored a weight change (seq 102");
    fleet.wait_log(&mut peer, &execs, "ignored a weight change (seq 103");
    fleet.wait_log(
        &mut peer,
        &execs,
        "ignored a control message of unknown kind 99 (seq 104)",
    );
    let publisher = ["publisher".to_string()];
    fleet.wait_log(
        &mut peer,
        &publisher,
        "weight change (seq 101) not relayed: needs one weight per robot (2), got 3",
    );
    fleet.wait_log(&mut peer, &publisher, "weight change (seq 102) not relayed");
    fleet.wait_log(
        &mut peer,
        &publisher,
        "ignored a control message of unknown kind 99",
    );
    fleet.finish(&mut peer, &table, 1);
    drop(peer);
    fleet.stop();
}

// ---------------------------------------------------------------------------
// Progress
// ---------------------------------------------------------------------------

#[test]
fn progress_naming_an_unknown_robot_or_a_missing_cell_is_ignored() {
    let one = harness::one_fleet_at_a_time();
    let mut fleet = Fleet::new(&one, "badrobot");
    let table = fleet.build("cross-sync.json", "table.paracord");
    let mut peer = Peer::new(&fleet.name.clone(), &table);
    fleet.publisher(&table);
    fleet.robots(&table);
    fleet.wait_for(&mut peer, "stage 2", RUN_WATCHDOG, |_, p| p.fleet_stage() >= 2);
    let k = peer.fleet_stage();
    // On east's service, an index no robot has; on north's, a cell north
    // does not have.
    peer.send_progress(0, report(7, k, 1));
    peer.send_progress(1, report(1, k, 10_000));
    let execs = execs(&table);
    fleet.wait_log(
        &mut peer,
        &execs,
        "ignored progress on the progress service of robot east naming robot index 7",
    );
    fleet.wait_log(&mut peer, &execs, "ignored progress from robot north for stage");
    fleet.wait_log(&mut peer, &execs, "cell 10000 (from 10000), but it has");
    fleet.finish(&mut peer, &table, 1);
    drop(peer);
    fleet.stop();
}

#[test]
fn progress_naming_another_robots_index_is_ignored() {
    let one = harness::one_fleet_at_a_time();
    let mut fleet = Fleet::new(&one, "otherrobot");
    let table = fleet.build("cross-sync.json", "table.paracord");
    let mut peer = Peer::new(&fleet.name.clone(), &table);
    fleet.publisher(&table);
    fleet.robots(&table);
    fleet.wait_for(&mut peer, "stage 2", RUN_WATCHDOG, |_, p| p.fleet_stage() >= 2);
    let k = peer.fleet_stage();
    // North's index on east's service, north at its goal.
    peer.send_progress(0, report(1, k + 1, table.goal[1]));
    fleet.wait_log(
        &mut peer,
        &execs(&table),
        "ignored progress on the progress service of robot east naming robot index 1",
    );
    fleet.finish(&mut peer, &table, 1);
    drop(peer);
    fleet.stop();
}

#[test]
fn progress_for_a_stage_far_in_the_future_or_the_past_is_ignored() {
    let one = harness::one_fleet_at_a_time();
    let mut fleet = Fleet::new(&one, "badstage");
    let table = fleet.build("cross-sync.json", "table.paracord");
    let mut peer = Peer::new(&fleet.name.clone(), &table);
    fleet.publisher(&table);
    fleet.robots(&table);
    fleet.wait_for(&mut peer, "stage 3", RUN_WATCHDOG, |_, p| p.fleet_stage() >= 3);
    // East, 60 stages from now (taken, the fleet would wait for it forever),
    // then back at the start.
    peer.send_progress(0, report(0, 60, 0));
    peer.send_progress(0, report(0, 0, 0));
    let execs = execs(&table);
    fleet.wait_log(
        &mut peer,
        &execs,
        "ignored progress from robot east for stage 60: no robot can have finished a stage past",
    );
    fleet.wait_log(
        &mut peer,
        &execs,
        "ignored progress from robot east for stage 0: it has already reported stage",
    );
    fleet.finish(&mut peer, &table, 1);
    drop(peer);
    fleet.stop();
}
