//! `paracord soak` through the real binary: fault-injected fleet runs in
//! virtual time, their JSON report, the synchronous negative control and bad flags.

#![allow(dead_code)]
use crate::support::harness;

use std::time::Duration;

use harness::json::read as read_json;
use harness::{TestCommand, TestDir};

const FAULT_KINDS: [&str; 8] = [
    "tracker_late",
    "tracker_stall",
    "message_delayed",
    "message_duplicated",
    "executor_restart",
    "tracker_restart",
    "weight_change",
    "table_swap",
];

#[test]
fn soak_of_delay_robust_fleets_reports_every_robot_home_and_no_collision() {
    let dir = TestDir::new("soak-robust");
    let out = TestCommand::paracord()
        .args([
            "soak",
            "--runs",
            "400",
            "--seed",
            "11",
            "--json",
            &dir.arg("soak.json"),
        ])
        .deadline(Duration::from_secs(240))
        .run();
    out.assert_success();
    let r = read_json(&dir.arg("soak.json"));
    assert_eq!(r["runs"], 400, "{r}");
    assert_eq!(r["arrived"], 400, "{r}");
    assert_eq!(r["collisions"], 0, "{r}");
    assert!(r["min_clearance"].as_f64().expect("a number") >= -1e-6, "{r}");
    assert_eq!(r["violations"].as_array().map(Vec::len), Some(0), "{r}");
    let injected = FAULT_KINDS
        .iter()
        .filter(|k| r["faults"][**k].as_u64().unwrap_or(0) > 0)
        .count();
    assert!(injected >= 4, "at least four kinds of fault: {}", r["faults"]);
    assert_eq!(
        r["scenarios"].as_array().map(Vec::len),
        Some(4),
        "the bundled delay-robust scenarios"
    );
    assert!(out.stdout.contains("no rule broken"), "{}", out.describe());
}

#[test]
fn the_same_faults_on_synchronous_tables_show_collisions_and_are_not_counted_as_failures() {
    let dir = TestDir::new("soak-sync");
    let out = TestCommand::paracord()
        .args([
            "soak",
            "--runs",
            "200",
            "--model",
            "synchronous",
            "--json",
            &dir.arg("soak.json"),
        ])
        .deadline(Duration::from_secs(240))
        .run();
    out.assert_success();
    let r = read_json(&dir.arg("soak.json"));
    assert!(r["collisions"].as_u64().expect("a count") > 0, "{r}");
    assert!(r["min_clearance"].as_f64().expect("a number") < -1e-6, "{r}");
    assert!(out.stdout.contains("reported, not counted"), "{}", out.describe());
}

#[test]
fn soak_refuses_zero_runs_and_a_missing_scenario_naming_them() {
    let out = TestCommand::paracord().args(["soak", "--runs", "0"]).run();
    out.assert_failure();
    assert!(out.stderr.contains("--runs"), "{}", out.describe());
    let out = TestCommand::paracord()
        .args(["soak", "--runs", "1", "--scenario", "no/such/file.json"])
        .run();
    out.assert_failure();
    assert!(out.stderr.contains("no/such/file.json"), "{}", out.describe());
    assert!(!out.stderr.contains("panicked"), "{}", out.describe());
}
