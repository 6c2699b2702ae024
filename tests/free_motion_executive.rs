//! A free-motion table run by the executive unchanged, as separate OS
//! processes over real iceoryx2 shared memory: `paracord demo` builds the
//! table of `tests/data/fleet/free-rooms.json` (the two-rooms workspace of
//! `scenarios/two-rooms.json`, delay_robust, at speed 4 and dt 0.25 so a run
//! takes about 4.5 s; minimal strategies [12, 17] and [17, 12]), publishes
//! it, starts one executor and one simulated tracker per robot, and reports
//! the run. The fleet must arrive with the planned losses and no collision,
//! also when the trackers are late at random.
//!
//! Processes start through the test harness under its watchdogs and fleet
//! lock (`tests/support/harness.rs`, `tests/support/fleet.rs`).

#[path = "support/fleet.rs"]
mod fleet;
#[path = "support/harness.rs"]
mod harness;

use std::process::ExitStatus;

use fleet::Fleet;
use serde_json::Value;

/// Exit 0, no collision, every robot arrived with the losses planned at the start.
fn assert_arrived_as_planned(fleet: &Fleet, status: ExitStatus, report: &Value) {
    let robots = report["robots"].as_array().cloned().unwrap_or_default();
    let ok = status.code() == Some(0)
        && report["exit_code"] == 0
        && report["outcome"] == "arrived"
        && report["collisions"] == 0
        && robots.len() == 2
        && robots
            .iter()
            .all(|r| r["lost"] == false && r["achieved_loss"] == r["planned_loss"]);
    if !ok {
        fleet.fail(&format!(
            "expected exit 0, no collision and achieved == planned for both robots; exit {status}, report:\n{report:#}"
        ));
    }
}

#[test]
fn free_motion_delay_robust_fleet_arrives_with_the_planned_losses_and_no_collision() {
    let one = harness::one_fleet_at_a_time();
    let mut fleet = Fleet::new(&one, "free");
    let (status, report) = fleet.demo("free-rooms.json", &[]);
    assert_arrived_as_planned(&fleet, status, &report);
    let mut planned: Vec<u64> = report["robots"]
        .as_array()
        .expect("robots")
        .iter()
        .map(|r| r["planned_loss"].as_u64().expect("planned_loss"))
        .collect();
    planned.sort();
    assert_eq!(planned, [12, 17], "one robot waits at the door");
}

#[test]
fn free_motion_delay_robust_fleet_stays_collision_free_when_trackers_are_late() {
    // The robot through the door first (a, with equal weights) is late
    // while the other waits, and the other is late on its way in.
    for delays in [["a:5:300", "b:9:250"], ["b:3:400", "a:11:200"]] {
        let one = harness::one_fleet_at_a_time();
        let mut fleet = Fleet::new(&one, "free-late");
        let extra = ["--delay", delays[0], "--delay", delays[1]];
        let (status, report) = fleet.demo("free-rooms.json", &extra);
        if report["collisions"] != 0 {
            fleet.fail(&format!("delays {delays:?}: a collision:\n{report:#}"));
        }
        assert_arrived_as_planned(&fleet, status, &report);
    }
}
