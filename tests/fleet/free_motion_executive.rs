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

use crate::support::fleet;
use crate::support::harness;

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

/// The navigation function of the same workspace, built for weights [1, 2]
/// (`objective` in the fixture): robot b, weighted twice, goes through the
/// door first, so the plan is [17, 12], one strategy per state.
#[test]
fn navigation_function_fleet_arrives_as_planned_with_no_collision_also_when_late() {
    for extra in [&[][..], &["--delay", "b:4:300", "--delay", "a:10:250"][..]] {
        let one = harness::one_fleet_at_a_time();
        let mut fleet = Fleet::new(&one, "free-nav");
        let (status, report) = fleet.demo("free-rooms-nav.json", extra);
        assert_arrived_as_planned(&fleet, status, &report);
        let planned: Vec<u64> = report["robots"]
            .as_array()
            .expect("robots")
            .iter()
            .map(|r| r["planned_loss"].as_u64().expect("planned_loss"))
            .collect();
        assert_eq!(planned, [17, 12], "weights [1, 2]: a waits for b ({extra:?})");
    }
}

/// `set-weights` on a fleet running a navigation function is refused, naming
/// the weights it was built for, and the fleet runs on to its goal.
#[test]
fn set_weights_on_a_navigation_function_fleet_is_refused_and_the_fleet_arrives() {
    let one = harness::one_fleet_at_a_time();
    let mut fleet = Fleet::new(&one, "free-nav-w");
    let table = fleet.build("free-rooms-nav.json", "nav.table");
    assert_eq!(table.planned, [17, 12], "solve on the navigation function");
    let mut obs = fleet::Observer::new(&fleet.name.clone(), &table);
    fleet.start(&table);
    fleet.wait_for(
        &mut obs,
        "the first commands",
        std::time::Duration::from_secs(60),
        |o| (0..o.goal.len()).all(|r| !o.stage_commands(r).is_empty()),
    );
    let f = fleet.name.clone();
    let out = fleet.run(
        "set-weights",
        &["set-weights", "--fleet", &f, "1,1"],
        std::time::Duration::from_secs(30),
    );
    let refused = out.status.code().is_some_and(|c| c != 0)
        && out
            .stderr
            .contains("runs a navigation function built for weights [1, 2]");
    if !refused {
        fleet.fail(&format!(
            "set-weights should be refused naming the weights [1, 2]; exit {}, stderr:\n{}",
            out.status, out.stderr
        ));
    }
    fleet.wait_for(
        &mut obs,
        "every robot at its goal",
        std::time::Duration::from_secs(60),
        fleet::Observer::all_at_goal,
    );
    fleet.stop();
}
