//! The test harness itself (`tests/support/harness.rs`): the watchdog of a
//! command run to its end fires and shows what it printed, a daemon is killed
//! with its process group when dropped or when its deadline passes, output
//! assertions show the command's output, fleet names never repeat.

use crate::support::harness;

use std::path::Path;
use std::time::Duration;

use harness::{TestCommand, TestDir};

/// Whether process `pid` exists (a zombie counts as gone: it runs nothing).
fn alive(pid: u32) -> bool {
    std::fs::read_to_string(format!("/proc/{pid}/stat"))
        .is_ok_and(|s| !s.rsplit(')').next().unwrap_or("").trim_start().starts_with('Z'))
}

/// Reads the pid a shell wrote to `file`, waiting up to 10 s for it.
fn pid_in(file: &Path) -> u32 {
    for _ in 0..1000 {
        if let Some(pid) = std::fs::read_to_string(file)
            .ok()
            .and_then(|s| s.trim().parse().ok())
        {
            return pid;
        }
        std::thread::sleep(Duration::from_millis(10));
    }
    panic!("no pid in {}", file.display());
}

#[test]
#[should_panic(expected = "watchdog: `sh -c echo said-so-far")]
fn a_command_past_its_deadline_is_killed_and_the_test_fails_naming_it() {
    TestCommand::new("sh")
        .args(["-c", "echo said-so-far; echo warned-so-far >&2; sleep 60"])
        .deadline(Duration::from_millis(300))
        .run();
}

#[test]
fn the_watchdog_message_shows_what_the_command_printed_and_kills_its_group() {
    let dir = TestDir::new("watchdog");
    let pidfile = dir.join("grandchild.pid");
    let script = format!(
        "sleep 60 & echo $! > {}; echo said-so-far; echo warned-so-far >&2; wait",
        pidfile.display()
    );
    let run = std::thread::spawn(move || {
        TestCommand::new("sh")
            .args(["-c", &script])
            .deadline(Duration::from_millis(500))
            .run()
    });
    let message = match run.join() {
        Ok(out) => panic!("the watchdog did not fire: {}", out.describe()),
        Err(e) => e
            .downcast::<String>()
            .map(|s| *s)
            .unwrap_or_else(|_| "a panic without a message".into()),
    };
    assert!(
        message.contains("said-so-far") && message.contains("warned-so-far"),
        "{message}"
    );
    let grandchild = pid_in(&pidfile);
    for _ in 0..100 {
        if !alive(grandchild) {
            return;
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    panic!("the command's child {grandchild} outlived the watchdog");
}

#[test]
fn a_command_that_ends_returns_its_output() {
    let out = TestCommand::new("sh")
        .args(["-c", "echo out; echo err >&2; exit 3"])
        .env("PARACORD_HARNESS_PROBE", "1")
        .run();
    assert_eq!(out.code(), Some(3));
    assert_eq!((out.stdout.as_str(), out.stderr.as_str()), ("out\n", "err\n"));
    assert_eq!(out.command, "sh -c echo out; echo err >&2; exit 3");
    out.assert_failure();
}

#[test]
#[should_panic(expected = "no/such/scenario.json")]
fn assert_success_shows_the_output_of_a_failed_command() {
    harness::paracord(&["solve", "no/such/scenario.json", "--json"]).assert_success();
}

#[test]
fn a_dropped_daemon_is_killed_with_its_process_group() {
    let dir = TestDir::new("drop");
    let pidfile = dir.join("grandchild.pid");
    let script = format!("sleep 60 & echo $! > {}; echo up >&2; wait", pidfile.display());
    let daemon = TestCommand::new("sh")
        .args(["-c", &script])
        .spawn("sleeper", &dir.join("sleeper.log"));
    let (pid, grandchild) = (daemon.pid(), pid_in(&pidfile));
    assert!(alive(pid) && alive(grandchild));
    drop(daemon);
    assert!(!alive(pid), "the daemon outlived its handle");
    for _ in 0..100 {
        if !alive(grandchild) {
            return;
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    panic!("the daemon's child {grandchild} outlived its handle");
}

#[test]
fn a_daemon_past_its_deadline_is_killed_by_its_watchdog_and_its_log_is_kept() {
    let dir = TestDir::new("daemon-watchdog");
    let mut daemon = TestCommand::new("sh")
        .args(["-c", "echo logged >&2; sleep 60"])
        .deadline(Duration::from_millis(300))
        .spawn("sleeper", &dir.join("sleeper.log"));
    let status = daemon.wait_timeout(Duration::from_secs(10));
    assert!(status.is_some_and(|s| !s.success()), "{status:?}");
    assert!(daemon.killed_by_watchdog());
    assert_eq!(daemon.log(), "logged\n");
    assert!(
        daemon.report().contains("killed by its watchdog"),
        "{}",
        daemon.report()
    );
}

#[test]
fn fleet_names_never_repeat_and_name_the_test() {
    let one = harness::one_fleet_at_a_time();
    let (a, b) = (one.fleet_name("same"), one.fleet_name("same"));
    assert_ne!(a, b);
    assert!(a.starts_with(&format!("t-same-{}-", std::process::id())), "{a}");
}

#[test]
fn a_test_dir_is_removed_when_the_test_passes() {
    let dir = TestDir::new("removed");
    std::fs::write(dir.join("f"), "x").expect("write");
    let path = dir.path().to_path_buf();
    drop(dir);
    assert!(!path.exists());
}
