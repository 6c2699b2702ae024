//! What a fleet costs in `/dev/shm` (docs/reference.md, "Shared memory"):
//! a published table takes about one table of it, a replacement about one
//! more while executors still hold the old version, a whole fleet runs on a
//! `/dev/shm` that holds its table and little more, and what does not fit
//! is refused before it starts, naming the bytes, never a SIGBUS.
//!
//! Every test runs its processes in a private mount namespace with a small
//! tmpfs on `/dev/shm` (the tests run as root), so the iceoryx2 root
//! (`/dev/shm/paracord-iceoryx2`) and every segment are its own and vanish
//! with it; a shell script inside the namespace runs the real binary and
//! prints what it measured (`du` of `/dev/shm`, apparent and resident) as
//! `KEY VALUE` lines for the test to check. Each test takes the fleet lock
//! (one fleet at a time on two cores) and runs under a watchdog.

use crate::support::harness;

use std::collections::BTreeMap;
use std::time::Duration;

use harness::{Output, TestCommand, TestDir};

/// A watchdog against hangs, not a performance assertion.
const WATCHDOG: Duration = Duration::from_secs(120);

/// Room of the bundled four-robot crossing's table: built once per test.
fn four_crossing_table(dir: &TestDir) -> (String, u64) {
    let table = dir.arg("four.table");
    let scenario = harness::root().join("scenarios").join("four-crossing.json");
    harness::paracord(&["build", &scenario.display().to_string(), "-o", &table]).assert_success();
    let size = std::fs::metadata(&table).expect("built table").len();
    (table, size)
}

/// Shell helpers every script starts with: `$B` is the binary, `fits`
/// prints the apparent and resident bytes of `/dev/shm` under a key, and
/// `published F LOG N` waits (up to 20 s) until the publisher's log says
/// version N.
fn prelude(tmpfs_bytes: u64) -> String {
    format!(
        r#"set -u
B='{bin}'
mount -t tmpfs -o size={tmpfs_bytes} tmpfs /dev/shm || exit 90
fits() {{ echo "$1_apparent $(du -sb --apparent-size /dev/shm | cut -f1)"; echo "$1_resident $(du -s -B1 /dev/shm | cut -f1)"; }}
published() {{ i=0; until grep -q "table version $2" "$1"; do i=$((i+1)); [ $i -gt 200 ] && {{ echo "no table version $2:"; cat "$1"; exit 91; }}; sleep 0.1; done; }}
"#,
        bin = harness::BIN
    )
}

/// Runs `script` in a private mount namespace under the watchdog.
fn in_namespace(script: &str) -> Output {
    TestCommand::new("unshare")
        .args(["-m", "sh", "-c", script])
        .env("RUST_BACKTRACE", "1")
        .deadline(WATCHDOG)
        .run()
}

/// The `KEY VALUE` lines of a script's stdout with a numeric value.
fn figures(out: &Output) -> BTreeMap<String, u64> {
    out.stdout
        .lines()
        .filter_map(|l| {
            let (k, v) = l.split_once(' ')?;
            Some((k.to_string(), v.trim().parse().ok()?))
        })
        .collect()
}

fn figure(out: &Output, key: &str) -> u64 {
    *figures(out)
        .get(key)
        .unwrap_or_else(|| panic!("the script printed no {key}:\n{}", out.describe()))
}

/// Small fixed overhead a publisher, an executor and their services may
/// add to `/dev/shm` beside the table, in pages written (what a tmpfs
/// counts against its size): node files, connection queues, the small
/// ports' segments (measured about 0.35 MB; the old preallocation was 74
/// tables).
const OVERHEAD: u64 = 1 << 20;

/// The same in apparent size (sparse segments counted whole): about 3.0 MB
/// since the fleet-wide services hold ports for fleets of 64 robots (144
/// processes; the control publisher's segment has room for 16 messages in
/// each subscriber's buffer), 0.35 MB when they held 24.
const APPARENT_OVERHEAD: u64 = 4 << 20;

#[test]
fn a_published_table_takes_about_one_table_of_dev_shm_and_a_replacement_one_more_at_most() {
    let lock = harness::one_fleet_at_a_time();
    let fleet = lock.fleet_name("shm-one");
    let dir = TestDir::new("shm-one");
    let (table, size) = four_crossing_table(&dir);
    let log = dir.arg("publisher.log");
    let script = format!(
        r#"{prelude}
fits empty
"$B" publish '{table}' --fleet {fleet} 2>'{log}' &
P=$!
published '{log}' 1
fits published
"$B" exec --fleet {fleet} --robot a 2>'{log}.exec' &
E=$!
sleep 1
fits attached
"$B" publish --replace '{table}' --fleet {fleet} || exit 92
fits replaced
"$B" publish --replace '{table}' --fleet {fleet} || exit 93
fits replaced_again
kill -0 $P && echo publisher_alive 1
"$B" stop --fleet {fleet} >/dev/null
wait $P; echo publisher_exit $?
wait $E
"#,
        prelude = prelude(64 << 20),
    );
    let out = in_namespace(&script);
    assert_eq!(out.code(), Some(0), "the script failed:\n{}", out.describe());
    for (how, overhead) in [("apparent", APPARENT_OVERHEAD), ("resident", OVERHEAD)] {
        let published = figure(&out, &format!("published_{how}"));
        assert!(
            published >= size && published <= size + overhead,
            "a published {size}-byte table takes {published} bytes of /dev/shm ({how}), not about one table:\n{}",
            out.describe()
        );
        let attached = figure(&out, &format!("attached_{how}"));
        assert!(
            attached <= size + overhead,
            "with an executor attached /dev/shm holds {attached} bytes ({how}) for a {size}-byte table:\n{}",
            out.describe()
        );
        for key in ["replaced", "replaced_again"] {
            let v = figure(&out, &format!("{key}_{how}"));
            assert!(
                v <= 2 * size + overhead,
                "{key}: {v} bytes ({how}) of /dev/shm after a replacement of a {size}-byte table (more than two tables):\n{}",
                out.describe()
            );
        }
    }
    assert_eq!(figure(&out, "publisher_alive"), 1, "{}", out.describe());
    assert_eq!(figure(&out, "publisher_exit"), 0, "{}", out.describe());
}

#[test]
fn a_four_robot_fleet_runs_on_a_dev_shm_that_holds_its_table_and_little_more() {
    let lock = harness::one_fleet_at_a_time();
    let fleet = lock.fleet_name("shm-fleet");
    let dir = TestDir::new("shm-fleet");
    let (_, size) = four_crossing_table(&dir);
    let scenario = harness::root().join("scenarios").join("four-crossing.json");
    // The table, then 1.5 MiB for nine processes (publisher, four executors,
    // four trackers) and the demo's own ports.
    let room = size + (3 << 19);
    let script = format!(
        r#"{prelude}
"$B" demo '{scenario}' --fleet {fleet} --json
"#,
        prelude = prelude(room),
        scenario = scenario.display(),
    );
    let out = in_namespace(&script);
    assert_eq!(
        out.code(),
        Some(0),
        "a fleet whose {size}-byte table fits a {room}-byte /dev/shm did not run:\n{}",
        out.describe()
    );
    let report = out.stdout_json();
    assert_eq!(report["outcome"], "arrived", "{}", out.describe());
    assert_eq!(report["collisions"], 0, "{}", out.describe());
    for r in report["robots"].as_array().expect("robots") {
        assert!(
            r["lost"] == false && r["achieved_loss"] == r["planned_loss"],
            "robot {} did not arrive as planned:\n{}",
            r["name"],
            out.describe()
        );
    }
}

#[test]
fn a_replacement_that_does_not_fit_is_refused_naming_the_bytes_and_the_running_table_stays_served() {
    let lock = harness::one_fleet_at_a_time();
    let fleet = lock.fleet_name("shm-full");
    let dir = TestDir::new("shm-full");
    let (table, size) = four_crossing_table(&dir);
    let log = dir.arg("publisher.log");
    // Room for one table, not two.
    let room = size + OVERHEAD;
    let script = format!(
        r#"{prelude}
"$B" publish '{table}' --fleet {fleet} 2>'{log}' &
P=$!
published '{log}' 1
"$B" publish --replace '{table}' --fleet {fleet}
echo replace_exit $?
sleep 0.5
kill -0 $P && echo publisher_alive 1
"$B" exec --fleet {fleet} --robot a 2>'{log}.exec' &
E=$!
i=0; until grep -q "verified table version 1" '{log}.exec'; do i=$((i+1)); [ $i -gt 200 ] && {{ cat '{log}.exec'; exit 94; }}; sleep 0.1; done
echo exec_attached 1
"$B" stop --fleet {fleet} >/dev/null
wait $P; echo publisher_exit $?
wait $E
"#,
        prelude = prelude(room),
    );
    let out = in_namespace(&script);
    assert_eq!(out.code(), Some(0), "the script failed:\n{}", out.describe());
    assert_eq!(figure(&out, "replace_exit"), 1, "{}", out.describe());
    for part in [
        format!("replacing the table of fleet \"{fleet}\" with "),
        format!("({size} bytes)"),
        "bytes of shared memory and /dev/shm has".to_string(),
        "--shm-size".to_string(),
    ] {
        assert!(
            out.stderr.contains(&part),
            "the refusal does not say {part:?}:\n{}",
            out.describe()
        );
    }
    assert!(!out.stderr.contains("panicked"), "{}", out.describe());
    assert_eq!(figure(&out, "publisher_alive"), 1, "{}", out.describe());
    assert_eq!(figure(&out, "exec_attached"), 1, "{}", out.describe());
    assert_eq!(figure(&out, "publisher_exit"), 0, "{}", out.describe());
}

#[test]
fn an_executor_on_a_full_dev_shm_is_refused_before_it_starts_naming_the_bytes() {
    let lock = harness::one_fleet_at_a_time();
    let fleet = lock.fleet_name("shm-exec");
    // A 1 MiB /dev/shm with 900 KiB taken by someone else.
    let script = format!(
        r#"{prelude}
head -c 921600 /dev/zero > /dev/shm/someone-else
"$B" exec --fleet {fleet} --robot a
echo exec_exit $?
"#,
        prelude = prelude(1 << 20),
    );
    let out = in_namespace(&script);
    assert_eq!(out.code(), Some(0), "the script failed:\n{}", out.describe());
    assert_eq!(
        figure(&out, "exec_exit"),
        1,
        "refused with exit 1, not a wait or a SIGBUS:\n{}",
        out.describe()
    );
    for part in [
        "starting the executor of robot \"a\": it needs about 262144 bytes of shared memory and /dev/shm has",
        "--shm-size",
    ] {
        assert!(
            out.stderr.contains(part),
            "the refusal does not say {part:?}:\n{}",
            out.describe()
        );
    }
    assert!(!out.stderr.contains("panicked"), "{}", out.describe());
}
