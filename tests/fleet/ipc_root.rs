//! One iceoryx2 root per host (`--ipc-root DIR`, `PARACORD_IPC_ROOT`): two
//! roots on one machine are two hosts whose processes never meet, even with
//! the same fleet name. Real processes over real iceoryx2 services:
//!
//! - a publisher of fleet F under root A keeps serving while a whole demo of
//!   a fleet also named F runs under root B to the planned losses, and
//!   `paracord stop --fleet F` under root A stops that publisher (and under
//!   B it finds nothing to stop);
//! - each root gets its own node and shared-memory files (a prefix of its
//!   own), and none of them appears under the default root.

use crate::support::fleet;
use crate::support::harness;

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use fleet::*;
use harness::{one_fleet_at_a_time, TestCommand, TestDir};

/// Entries of `dir/nodes` (an iceoryx2 root's node directory): one per node
/// of that root.
fn nodes_under(root: &Path) -> Vec<PathBuf> {
    std::fs::read_dir(root.join("nodes"))
        .into_iter()
        .flatten()
        .flatten()
        .map(|e| e.path())
        .collect()
}

fn wait_until(what: &str, fleet: &Fleet, limit: Duration, mut done: impl FnMut() -> bool) {
    let deadline = Instant::now() + limit;
    while !done() {
        if Instant::now() > deadline {
            fleet.fail(&format!("{what}: not after {limit:?}"));
        }
        std::thread::sleep(Duration::from_millis(50));
    }
}

#[test]
fn two_roots_keep_two_fleets_of_one_name_apart() {
    let lock = one_fleet_at_a_time();
    let mut fleet = Fleet::new(&lock, "roots");
    let table = fleet.build("cross-sync.json", "cross.table");
    assert!(!table.planned.is_empty());
    // Fixed names (the fleet lock makes this test the only user): iceoryx2
    // keeps one small management file per root in /dev/shm for good.
    let root_a = TestDir::at(PathBuf::from("/dev/shm/paracord-test-host-a"));
    let root_b = TestDir::at(PathBuf::from("/dev/shm/paracord-test-host-b"));
    let (a, b) = (root_a.arg(""), root_b.arg(""));
    let default_before = harness::iceoryx2_files();

    // Host A: a publisher of fleet F.
    let publisher = TestCommand::paracord()
        .args([
            "publish",
            &table.path.display().to_string(),
            "--fleet",
            &fleet.name,
        ])
        .args(["--ipc-root", &a])
        .deadline(FLEET_WATCHDOG)
        .spawn("publisher-a", &fleet.log_path("publisher-a"));
    fleet.procs.push(publisher);
    wait_until("host A's publisher node", &fleet, Duration::from_secs(20), || {
        !nodes_under(root_a.path()).is_empty()
    });
    // Its shared memory carries root A's own prefix: nothing new under the
    // default root or with iceoryx2's default prefix while it serves.
    let new: Vec<PathBuf> = harness::iceoryx2_files()
        .difference(&default_before)
        .cloned()
        .collect();
    assert!(
        new.is_empty(),
        "host A's publisher made files of the default root: {new:?}"
    );

    // Host B: a whole demo of a fleet of the same name, through the
    // environment variable this time.
    let (s, f) = (
        fixture("cross-sync.json").display().to_string(),
        fleet.name.clone(),
    );
    let out = TestCommand::paracord()
        .args(["demo", &s, "--json", "--fleet", &f])
        .env("PARACORD_IPC_ROOT", &b)
        .deadline(DEMO_WATCHDOG)
        .capture_to(&fleet.dir, "demo-b")
        .run();
    let report = json(&out.stdout);
    if !(out.status.success() && report["outcome"] == "arrived" && report["collisions"] == 0) {
        fleet.fail(&format!(
            "the demo under root B did not arrive cleanly:\n{}",
            out.describe()
        ));
    }
    let as_planned = report["robots"].as_array().is_some_and(|robots| {
        robots
            .iter()
            .all(|r| r["lost"] == false && r["achieved_loss"] == r["planned_loss"])
    });
    assert!(
        as_planned,
        "the demo under root B: losses against the plan:\n{report:#}"
    );
    fleet.check_running();

    // Root B found nothing of fleet F's publisher; root A's stop reaches it.
    let stop_b = fleet.run(
        "stop-b",
        &["stop", "--fleet", &f, "--ipc-root", &b],
        TOOL_WATCHDOG,
    );
    fleet.check_running();
    let stop_a = fleet.run(
        "stop-a",
        &["stop", "--fleet", &f, "--ipc-root", &a],
        TOOL_WATCHDOG,
    );
    let status = fleet.wait_exit("publisher-a", EXIT_WATCHDOG);
    assert!(
        status.success(),
        "host A's publisher: {status}\nstop under B: {}\nstop under A: {}",
        stop_b.describe(),
        stop_a.describe()
    );
    wait_until("host A's nodes gone", &fleet, Duration::from_secs(10), || {
        nodes_under(root_a.path()).is_empty()
    });
    assert!(nodes_under(root_b.path()).is_empty(), "nodes left under root B");

    // Nothing of either host under the default root.
    let new: Vec<PathBuf> = harness::iceoryx2_files()
        .difference(&default_before)
        .cloned()
        .collect();
    assert!(new.is_empty(), "files appeared under the default root: {new:?}");
}
