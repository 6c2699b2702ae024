//! Several hosts (`--features zenoh`): each "host" is its own iceoryx2 root
//! on this machine, with its own publisher of the table, its own bridge and
//! the trackers and executors of its robots; the bridges talk Zenoh over
//! loopback TCP. Real processes, one fleet at a time, harness watchdogs.
//!
//! - `demo --hosts 3` runs a delay-robust fleet to the planned losses, each
//!   robot on its own host, every bridge carrying progress both ways;
//! - `demo --hosts 3 --partition 2:4:2000`: host 2 cut off for 2 s mid-run,
//!   the others hold at the barrier, nothing collides, all arrive as planned;
//! - a bridge killed with SIGKILL mid-run holds the fleet; restarted, it
//!   rejoins and the run completes as planned;
//! - a host with another table is refused, named with both tables, and no
//!   robot moves;
//! - a host that joins late fetches the table over Zenoh (resuming a part
//!   left by an earlier attempt) and gets the weights set before it came.

use crate::support::fleet;
use crate::support::harness;
use crate::support::output_schema::{assert_rejects_mutations, assert_valid, output_validator};

use std::path::PathBuf;
use std::time::{Duration, Instant};

use fleet::*;
use harness::{one_fleet_at_a_time, TestCommand, TestDir};
use paracord::cli::schema::Output;
use paracord::fleet::ipc;
use serde_json::Value;

/// One simulated host of a test fleet.
struct Host {
    name: String,
    /// Its iceoryx2 root, as the processes under it see it.
    root: String,
    _dir: TestDir,
    port: u16,
}

fn free_port() -> u16 {
    std::net::TcpListener::bind("127.0.0.1:0")
        .and_then(|l| l.local_addr())
        .map(|a| a.port())
        .expect("a free loopback port")
}

/// Hosts `a`, `b`, ... with fixed roots (the fleet lock makes this test the
/// only user; iceoryx2 keeps a small file per root in /dev/shm for good).
fn hosts(n: usize) -> Vec<Host> {
    (0..n)
        .map(|i| {
            let name = ((b'a' + i as u8) as char).to_string();
            let dir = PathBuf::from(format!("/dev/shm/paracord-test-hosts/{name}"));
            let root = ipc::prepare_ipc_root("test", &dir).expect("host root");
            Host {
                name,
                root,
                _dir: TestDir::at(dir),
                port: free_port(),
            }
        })
        .collect()
}

impl Host {
    fn spawn(&self, fleet: &mut Fleet, role: &str, args: &[&str]) {
        let role = format!("{role}-{}", self.name);
        let daemon = TestCommand::paracord()
            .args(args)
            .args(["--ipc-root", &self.root])
            .deadline(FLEET_WATCHDOG)
            .spawn(&role, &fleet.log_path(&role));
        fleet.procs.push(daemon);
    }

    fn publisher(&self, fleet: &mut Fleet, table: &std::path::Path) {
        let (t, f) = (table.display().to_string(), fleet.name.clone());
        self.spawn(fleet, "publisher", &["publish", &t, "--fleet", &f]);
    }

    /// This host's bridge, connecting to the bridges of `peers`.
    fn bridge(&self, fleet: &mut Fleet, peers: &[&Host]) {
        let f = fleet.name.clone();
        let listen = format!("tcp/127.0.0.1:{}", self.port);
        let mut args = vec![
            "bridge".to_string(),
            "--fleet".into(),
            f,
            "--host".into(),
            self.name.clone(),
            "--listen".into(),
            listen,
        ];
        for p in peers {
            args.push("--connect".into());
            args.push(format!("tcp/127.0.0.1:{}", p.port));
        }
        let args: Vec<&str> = args.iter().map(String::as_str).collect();
        self.spawn(fleet, "bridge", &args);
    }

    fn robot(&self, fleet: &mut Fleet, robot: &str) {
        let f = fleet.name.clone();
        self.spawn(
            fleet,
            &format!("track-{robot}"),
            &["track-sim", "--fleet", &f, "--robot", robot],
        );
        self.spawn(
            fleet,
            &format!("exec-{robot}"),
            &["exec", "--fleet", &f, "--robot", robot],
        );
    }

    /// Watches the fleet from this host: its own robots' services and the
    /// ones its bridge publishes.
    fn observer(&self, fleet: &Fleet, table: &Table) -> Observer {
        Observer::under(&fleet.name, table, Some(&self.root))
    }

    fn run_ok(&self, fleet: &mut Fleet, role: &str, args: &[&str]) -> String {
        let mut all: Vec<&str> = args.to_vec();
        all.extend(["--ipc-root", &self.root]);
        fleet.run_ok(&format!("{role}-{}", self.name), &all)
    }
}

fn wait_until(fleet: &mut Fleet, what: &str, limit: Duration, mut done: impl FnMut(&mut Fleet) -> bool) {
    let deadline = Instant::now() + limit;
    while !done(fleet) {
        fleet.check_running();
        if Instant::now() > deadline {
            fleet.fail(&format!("watchdog: {what} did not happen within {limit:?}"));
        }
        std::thread::sleep(Duration::from_millis(20));
    }
}

/// `paracord stop` on every host, then each of `roles` must exit 0.
fn stop_hosts(fleet: &mut Fleet, hosts: &[&Host], roles: &[&str]) {
    let f = fleet.name.clone();
    for h in hosts {
        h.run_ok(fleet, "stop", &["stop", "--fleet", &f]);
    }
    for role in roles {
        let status = fleet.wait_exit(role, EXIT_WATCHDOG);
        assert!(status.success(), "{role} exited with {status} after stop");
    }
}

fn log(fleet: &Fleet, role: &str) -> String {
    std::fs::read_to_string(fleet.log_path(role)).unwrap_or_default()
}

/// `paracord demo --hosts ...` of `scenario` (a fixture); status and report.
fn demo_on_hosts(fleet: &mut Fleet, scenario: &str, extra: &[&str]) -> Value {
    let (status, report) = fleet.demo(scenario, extra);
    let ok = status.success() && report["outcome"] == "arrived" && report["collisions"] == 0;
    if !ok {
        fleet.fail(&format!("demo {extra:?} exited with {status}:\n{report:#}"));
    }
    for r in report["robots"].as_array().expect("robots") {
        assert_eq!(r["lost"], false, "{r}");
        assert_eq!(r["achieved_loss"], r["planned_loss"], "robot off its plan: {r}");
    }
    report
}

#[test]
fn three_hosts_run_a_delay_robust_fleet_to_the_planned_losses() {
    let lock = one_fleet_at_a_time();
    let mut fleet = Fleet::new(&lock, "hosts3");
    let report = demo_on_hosts(&mut fleet, "three-robust.json", &["--hosts", "3"]);
    // The report with hosts is one the report schema describes, strictly.
    let validator = output_validator(Output::Report);
    assert_valid(&validator, Output::Report, &report, "demo --hosts 3 --json");
    assert_rejects_mutations(&validator, Output::Report, &report, 200);
    let robots = report["robots"].as_array().expect("robots");
    let placed: Vec<(&str, &str)> = robots
        .iter()
        .map(|r| (r["name"].as_str().unwrap(), r["host"].as_str().unwrap()))
        .collect();
    assert_eq!(placed, [("a", "h1"), ("b", "h2"), ("c", "h3")]);
    let hosts = report["hosts"].as_array().expect("the report lists the hosts");
    assert_eq!(hosts.len(), 3);
    for h in hosts {
        // Each host's robot reports at least once per stage (18 planned), and
        // it hears the other two.
        let (sent, received) = (
            h["sent"]["progress"].as_u64().unwrap(),
            h["received"]["progress"].as_u64().unwrap(),
        );
        assert!(sent >= 18, "{h}");
        assert!(received >= 2 * 18, "{h}");
        assert_eq!(h["dropped"]["foreign_table"], 0, "{h}");
        assert_eq!(h["dropped"]["malformed"], 0, "{h}");
    }
}

#[test]
fn a_host_cut_off_for_two_seconds_holds_the_others_and_everyone_arrives_as_planned() {
    let lock = one_fleet_at_a_time();
    let mut fleet = Fleet::new(&lock, "partition");
    let report = demo_on_hosts(
        &mut fleet,
        "three-robust.json",
        &["--hosts", "3", "--partition", "2:4:2000"],
    );
    let h2 = &report["hosts"][1];
    assert!(
        h2["dropped"]["cut"].as_u64().unwrap() > 0,
        "host 2 was never cut: {h2}"
    );
    // Nobody passed the stage boundary without host 2's robot: every robot
    // stood at the barrier for most of the cut.
    for r in report["robots"].as_array().expect("robots") {
        let waited = r["barrier_wait_seconds"].as_f64().unwrap();
        assert!(
            waited >= 1.5,
            "{} waited {waited} s during a 2 s cut: {r}",
            r["name"]
        );
    }
}

#[test]
fn a_bridge_killed_mid_run_holds_the_fleet_and_rejoins_when_restarted() {
    let lock = one_fleet_at_a_time();
    let mut fleet = Fleet::new(&lock, "bridgekill");
    let table = fleet.build("three-robust.json", "t.table");
    let hs = hosts(2);
    let (a, b) = (&hs[0], &hs[1]);
    a.publisher(&mut fleet, &table.path);
    b.publisher(&mut fleet, &table.path);
    a.bridge(&mut fleet, &[]);
    b.bridge(&mut fleet, &[a]);
    a.robot(&mut fleet, "a");
    b.robot(&mut fleet, "b");
    a.robot(&mut fleet, "c");
    let mut obs = a.observer(&fleet, &table);
    fleet.wait_for(&mut obs, "stage 3 seen on host a", RUN_WATCHDOG, |o| {
        o.fleet_stage() >= 3
    });
    fleet.kill("bridge-b");
    let killed_at = obs.fleet_stage();
    // Without host b's bridge nobody can finish more than the stage in
    // hand, and host a's bridge says host b went silent.
    let hold_until = Instant::now() + Duration::from_millis(4000);
    while Instant::now() < hold_until {
        obs.pump();
        std::thread::sleep(Duration::from_millis(20));
    }
    let held_at = obs.fleet_stage();
    assert!(
        held_at <= killed_at + 1,
        "the fleet went on from stage {killed_at} to {held_at} without host b's bridge"
    );
    assert!(!obs.all_at_goal(), "arrived without host b");
    fleet.restart("bridge-b");
    fleet.wait_for(
        &mut obs,
        "every robot at its goal after the restart",
        RUN_WATCHDOG,
        |o| o.all_at_goal(),
    );
    assert_arrivals_as_planned(&fleet, &obs, &table);
    let seen = log(&fleet, "bridge-a");
    let silent = seen.find("host b silent");
    let joined = seen.rfind("host b joined with the same table");
    assert!(
        silent.is_some() && joined > silent,
        "host a's bridge did not see host b go silent and join again:\n{seen}"
    );
    stop_hosts(
        &mut fleet,
        &[a, b],
        &["bridge-a", "bridge-b", "exec-a-a", "exec-b-b", "exec-c-a"],
    );
}

#[test]
fn a_host_with_another_table_is_refused_naming_both_and_no_robot_moves() {
    let lock = one_fleet_at_a_time();
    let mut fleet = Fleet::new(&lock, "foreign");
    let ours = fleet.build("cross-sync.json", "ours.table");
    // The same robots, another table: the scenario under another name.
    let text = std::fs::read_to_string(fixture("cross-sync.json")).unwrap();
    let mut other: Value = serde_json::from_str(&text).unwrap();
    other["name"] = Value::from("cross-sync-elsewhere");
    let scenario = fleet.dir.join("elsewhere.json");
    let theirs = fleet.dir.join("theirs.table");
    std::fs::write(&scenario, other.to_string()).unwrap();
    let (s, t) = (scenario.display().to_string(), theirs.display().to_string());
    fleet.run_ok("build-theirs", &["build", &s, "-o", &t]);
    let hs = hosts(2);
    let (a, b) = (&hs[0], &hs[1]);
    a.publisher(&mut fleet, &ours.path);
    b.publisher(&mut fleet, &theirs);
    a.bridge(&mut fleet, &[]);
    b.bridge(&mut fleet, &[a]);
    a.robot(&mut fleet, &ours.robots[0]);
    b.robot(&mut fleet, &ours.robots[1]);
    let mut obs = a.observer(&fleet, &ours);
    wait_until(
        &mut fleet,
        "both bridges refusing the other host",
        Duration::from_secs(30),
        |f| log(f, "bridge-a").contains("host b refused") && log(f, "bridge-b").contains("host a refused"),
    );
    let line = log(&fleet, "bridge-a")
        .lines()
        .find(|l| l.contains("host b refused"))
        .unwrap_or_default()
        .to_string();
    let crc = |file: &std::path::Path| format!("{:08x}", crc32fast::hash(&std::fs::read(file).unwrap()));
    assert!(
        line.contains(&crc(&theirs)) && line.contains(&crc(&ours.path)),
        "the refusal names both tables' checksums ({} theirs, {} ours): {line}",
        crc(&theirs),
        crc(&ours.path)
    );
    // Three more seconds: host a's robot never gets a stage to move.
    let until = Instant::now() + Duration::from_secs(3);
    while Instant::now() < until {
        obs.pump();
        std::thread::sleep(Duration::from_millis(20));
    }
    assert!(
        obs.stage_commands(0).is_empty(),
        "host a's robot was commanded: {:?}",
        obs.commands_seen
    );
    assert!(
        obs.latest[1].is_none(),
        "host b's robot's progress reached host a: {:?}",
        obs.latest[1]
    );
    stop_hosts(&mut fleet, &[a, b], &["bridge-a", "bridge-b"]);
}

#[test]
fn a_host_that_joins_late_fetches_the_table_and_gets_the_weights_in_force() {
    let lock = one_fleet_at_a_time();
    let mut fleet = Fleet::new(&lock, "latejoin");
    let table = fleet.build("three-robust.json", "t.table");
    // Weights that favour c pick another plan than the defaults.
    let (t, w) = (table.path.display().to_string(), "1,1,10");
    let solved = json(&fleet.run_ok("solve-weighted", &["solve", &t, "--weights", w, "--json"]));
    let selected = solved["selected"].as_u64().unwrap() as usize;
    let weighted = harness::json::u32s(&solved["strategies"][selected]["losses"]);
    assert_ne!(
        weighted, table.planned,
        "the weights must change the plan for this test to mean anything"
    );
    let hs = hosts(3);
    let (a, b, c) = (&hs[0], &hs[1], &hs[2]);
    a.publisher(&mut fleet, &table.path);
    b.publisher(&mut fleet, &table.path);
    a.bridge(&mut fleet, &[]);
    b.bridge(&mut fleet, &[a]);
    a.robot(&mut fleet, "a");
    b.robot(&mut fleet, "b");
    wait_until(&mut fleet, "hosts a and b joined", Duration::from_secs(30), |f| {
        log(f, "bridge-a").contains("host b joined")
    });
    // The weights, set on host a before host c exists (the fleet waits at
    // stage 0 for robot c).
    let f = fleet.name.clone();
    a.run_ok(
        &mut fleet,
        "set-weights",
        &["set-weights", "--fleet", &f, w, "--at-stage", "1"],
    );
    std::thread::sleep(Duration::from_millis(1500));
    // Host c lacks the table file: its publisher fetches it over Zenoh from
    // a host's bridge (a's or b's: both serve it), resuming a part left by an earlier attempt (the
    // first 1000 bytes, with the CRC-32 of the table they belong to).
    let fetched = fleet.dir.join("c.table");
    let bytes = std::fs::read(&table.path).unwrap();
    std::fs::write(fleet.dir.join("c.table.part"), &bytes[..1000]).unwrap();
    let crc = format!("{:08x}\n", crc32fast::hash(&bytes));
    std::fs::write(fleet.dir.join("c.table.part.crc"), &crc).unwrap();
    let (t, at) = (fetched.display().to_string(), format!("tcp/127.0.0.1:{}", a.port));
    c.spawn(
        &mut fleet,
        "publisher",
        &["publish", &t, "--fleet", &f, "--fetch", "--connect", &at],
    );
    c.bridge(&mut fleet, &[a, b]);
    c.robot(&mut fleet, "c");
    let planned = Table {
        planned: weighted,
        ..table.clone()
    };
    let mut obs = c.observer(&fleet, &planned);
    fleet.wait_for(
        &mut obs,
        "every robot at its goal, seen from host c",
        RUN_WATCHDOG,
        |o| o.all_at_goal(),
    );
    assert_arrivals_as_planned(&fleet, &obs, &planned);
    assert_eq!(std::fs::read(&fetched).unwrap(), bytes, "host c's fetched table");
    let fetch_log = log(&fleet, "publisher-c");
    assert!(
        fetch_log.contains("resuming at byte 1000 of")
            && fetch_log.contains(&format!("fetched {} bytes from host", bytes.len())),
        "host c's publisher did not resume and fetch the table from host a or b:\n{fetch_log}"
    );
    stop_hosts(&mut fleet, &[a, b, c], &["bridge-a", "bridge-b", "bridge-c"]);
}
