//! The ROS 2 adapter (`--features ros2`) against independent
//! implementations, with no ROS installation:
//!
//! - **Golden bytes.** Each message type's CDR encoding is checked against
//!   the `rosbags` Python package (a widely used ROS message serialiser) for
//!   the same values, both ways: rosbags' bytes equal ours, and each side
//!   decodes the other's bytes to the values it started from.
//! - **An independent DDS peer.** Eclipse Cyclone DDS (the `cyclonedds`
//!   Python package, one of ROS 2's standard middlewares) plays the robots
//!   (`tests/peers/ros2/robot.py`): it reads goal and hold, drives, and
//!   publishes odometry, while paracord's publisher, executors and
//!   ros-trackers run the fleet to its goals as separate processes.
//! - **Bad input from the robot**: odometry in another frame, NaN values, a
//!   robot far from its start cell, odometry that stops.
//! - **`paracord demo --ros`** (ros-tracker and paracord's own ros-sim) on a
//!   fixed-path and a roadmap fleet.
//!
//! DDS stays on loopback: every paracord process gets `--dds-network
//! 127.0.0.1`, and the Cyclone peers a configuration that uses only `lo`
//! (`tests/peers/ros2/cyclonedds-loopback.xml`). Each test has its own DDS
//! domain and fleet name; fleets run one at a time (the harness's lock).
//!
//! The Python peers live in a virtual environment that `scripts/test`
//! makes (`tests/peers/ros2/setup.sh`); `PARACORD_TEST_PYTHON` names
//! another interpreter that has them.

use crate::support::fleet;
use crate::support::harness;

use std::path::PathBuf;
use std::time::{Duration, Instant};

use fleet::{assert_arrivals_as_planned, Fleet, Observer, Table, EXIT_WATCHDOG};
use harness::{Daemon, TestCommand};
use paracord::ros::msg::{Bool, NavPath, Odometry, PoseStamped};
use serde::de::DeserializeOwned;
use serde::Serialize;
use serde_json::{json, Value};

/// The Python interpreter with the test peers' packages.
fn python() -> PathBuf {
    let p = std::env::var_os("PARACORD_TEST_PYTHON")
        .map(PathBuf::from)
        .unwrap_or_else(|| harness::root().join("target/test-peers/bin/python"));
    if !p.exists() {
        panic!(
            "the ROS 2 test peers are not installed ({} is missing): run scripts/test, which installs them \
             (tests/peers/ros2/setup.sh; cyclonedds and rosbags from PyPI), or set PARACORD_TEST_PYTHON",
            p.display()
        );
    }
    p
}

fn peer(script: &str) -> TestCommand {
    TestCommand::new(python()).arg(harness::root().join("tests/peers/ros2").join(script))
}

/// A DDS domain of this test's own (`k` tells the tests apart; the process
/// id, runs of the suite).
fn domain(k: u16) -> u16 {
    120 + (std::process::id() % 60) as u16 + k
}

// ---------------------------------------------------------------------------
// Golden bytes
// ---------------------------------------------------------------------------

fn samples() -> Vec<(&'static str, Value)> {
    let stamp = json!({"sec": 1_700_000_123, "nanosec": 456_789_012u32});
    let pose = |x: f64, y: f64, qz: f64, qw: f64| json!({"position": {"x": x, "y": y, "z": 0.0}, "orientation": {"x": 0.0, "y": 0.0, "z": qz, "w": qw}});
    let cov: Vec<f64> = (0..36).map(|k| k as f64 * 0.25 - 3.0).collect();
    vec![
        (
            "geometry_msgs/msg/PoseStamped",
            json!({"header": {"stamp": {"sec": 1, "nanosec": 2}, "frame_id": "map"},
                   "pose": pose(1.5, -2.0, 0.5, 0.8660254037844386)}),
        ),
        (
            // A frame name whose length leaves the pose unaligned unless padded.
            "geometry_msgs/msg/PoseStamped",
            json!({"header": {"stamp": stamp, "frame_id": "odom_x"}, "pose": pose(-0.125, 1e-9, 0.0, 1.0)}),
        ),
        ("std_msgs/msg/Bool", json!({"data": true})),
        ("std_msgs/msg/Bool", json!({"data": false})),
        (
            "nav_msgs/msg/Path",
            json!({"header": {"stamp": stamp, "frame_id": "map"}, "poses": [
                {"header": {"stamp": stamp, "frame_id": "map"}, "pose": pose(0.0, 0.0, 0.0, 1.0)},
                {"header": {"stamp": stamp, "frame_id": "a"}, "pose": pose(0.5, 0.25, std::f64::consts::FRAC_1_SQRT_2, std::f64::consts::FRAC_1_SQRT_2)}
            ]}),
        ),
        (
            "nav_msgs/msg/Path",
            json!({"header": {"stamp": stamp, "frame_id": ""}, "poses": []}),
        ),
        (
            "nav_msgs/msg/Odometry",
            json!({"header": {"stamp": stamp, "frame_id": "map"}, "child_frame_id": "base_link",
                   "pose": {"pose": pose(3.0, -4.0, -0.2, 0.9797958971132712), "covariance": cov},
                   "twist": {"twist": {"linear": {"x": 0.5, "y": 0.0, "z": 0.0}, "angular": {"x": 0.0, "y": 0.0, "z": -0.1}},
                             "covariance": cov}}),
        ),
    ]
}

/// Our CDR bytes of `value` read as message type `M`, and the value our
/// decoder makes of `bytes`, as JSON.
fn ours<M: Serialize + DeserializeOwned + 'static>(value: &Value, bytes: &[u8]) -> (Vec<u8>, Value) {
    let m: M = serde_json::from_value(value.clone()).expect("the sample fits the Rust type");
    let mine = paracord::ros::dds::cdr_bytes(&m).expect("encodes");
    let theirs: M = paracord::ros::dds::from_cdr(bytes).expect("decodes rosbags' bytes");
    (mine, serde_json::to_value(theirs).expect("to JSON"))
}

fn hex(b: &[u8]) -> String {
    b.iter().map(|x| format!("{x:02x}")).collect()
}

fn unhex(s: &str) -> Vec<u8> {
    (0..s.len())
        .step_by(2)
        .map(|k| u8::from_str_radix(&s[k..k + 2], 16).expect("hex"))
        .collect()
}

/// `golden.py FLAGS < input`.
fn golden(flags: &[&str], input: &std::path::Path) -> harness::Output {
    let script = harness::root().join("tests/peers/ros2/golden.py");
    let line = format!(
        "exec '{}' '{}' {} < '{}'",
        python().display(),
        script.display(),
        flags.join(" "),
        input.display()
    );
    TestCommand::new("sh")
        .args(["-c", &line])
        .deadline(Duration::from_secs(60))
        .run()
}

/// rosbags' CDR of the samples: bytes after the 4-byte little-endian
/// encapsulation header (`00 01 00 00`), which DDS carries separately.
fn rosbags_encode(samples: &[(&str, Value)]) -> Vec<Vec<u8>> {
    let dir = harness::TestDir::new("ros2-golden");
    let input: Vec<Value> = samples
        .iter()
        .map(|(t, v)| json!({"type": t, "value": v}))
        .collect();
    let file = dir.join("in.json");
    std::fs::write(&file, serde_json::to_string(&input).unwrap()).unwrap();
    let out = golden(&[], &file);
    out.assert_success();
    let hexes: Vec<String> = serde_json::from_str(&out.stdout).expect("golden.py prints a JSON list");
    assert_eq!(hexes.len(), samples.len());
    hexes
        .iter()
        .map(|h| {
            let b = unhex(h);
            assert_eq!(&b[..4], &[0, 1, 0, 0], "rosbags' little-endian CDR header: {h}");
            b[4..].to_vec()
        })
        .collect()
}

#[test]
fn cdr_bytes_equal_rosbags_for_every_message_type_and_decode_both_ways() {
    let samples = samples();
    let theirs = rosbags_encode(&samples);
    let mut mine_all = Vec::new();
    for ((ty, value), bytes) in samples.iter().zip(&theirs) {
        let (mine, decoded) = match *ty {
            "geometry_msgs/msg/PoseStamped" => ours::<PoseStamped>(value, bytes),
            "std_msgs/msg/Bool" => ours::<Bool>(value, bytes),
            "nav_msgs/msg/Path" => ours::<NavPath>(value, bytes),
            "nav_msgs/msg/Odometry" => ours::<Odometry>(value, bytes),
            other => panic!("no Rust type for {other}"),
        };
        assert_eq!(
            hex(&mine),
            hex(bytes),
            "{ty} {value}: our bytes differ from rosbags'"
        );
        assert_eq!(&decoded, value, "{ty}: rosbags' bytes decode to other values");
        mine_all.push(json!({"type": ty, "hex": format!("00010000{}", hex(&mine))}));
    }
    // rosbags decodes our bytes to the values they were made from.
    let dir = harness::TestDir::new("ros2-golden-decode");
    let file = dir.join("in.json");
    std::fs::write(&file, serde_json::to_string(&mine_all).unwrap()).unwrap();
    let out = golden(&["--decode"], &file);
    out.assert_success();
    let decoded: Vec<Value> = serde_json::from_str(&out.stdout).expect("a JSON list");
    for ((ty, value), back) in samples.iter().zip(&decoded) {
        assert_eq!(
            &back["value"], value,
            "{ty}: rosbags decodes our bytes to other values"
        );
    }
}

#[test]
fn a_damaged_message_is_an_error_not_a_panic() {
    let good = paracord::ros::dds::cdr_bytes(&PoseStamped::default()).unwrap();
    for cut in [0, 3, 8, good.len() - 1] {
        let r = paracord::ros::dds::from_cdr::<PoseStamped>(&good[..cut]);
        assert!(r.is_err(), "{cut} bytes of {} decoded", good.len());
    }
    // A string length far past the end.
    let mut bad = good.clone();
    bad[8..12].copy_from_slice(&u32::MAX.to_le_bytes());
    assert!(paracord::ros::dds::from_cdr::<PoseStamped>(&bad).is_err());
}

#[test]
fn random_and_cut_bytes_never_panic_the_decoders() {
    // Every prefix of every golden sample, and seeded random bytes: each
    // decodes or is refused, and never panics or hangs.
    fn all<M: DeserializeOwned + 'static>(bytes: &[u8]) {
        for cut in 0..=bytes.len() {
            let _ = paracord::ros::dds::from_cdr::<M>(&bytes[..cut]);
        }
    }
    fn encode<M: Serialize + DeserializeOwned>(value: Value) -> Vec<u8> {
        let m: M = serde_json::from_value(value).expect("the sample fits the Rust type");
        paracord::ros::dds::cdr_bytes(&m).expect("encodes")
    }
    for (ty, value) in samples() {
        match ty {
            "geometry_msgs/msg/PoseStamped" => all::<PoseStamped>(&encode::<PoseStamped>(value)),
            "std_msgs/msg/Bool" => all::<Bool>(&encode::<Bool>(value)),
            "nav_msgs/msg/Path" => all::<NavPath>(&encode::<NavPath>(value)),
            "nav_msgs/msg/Odometry" => all::<Odometry>(&encode::<Odometry>(value)),
            other => panic!("no Rust type for {other}"),
        }
    }
    let mut x: u64 = 0x9e37_79b9_7f4a_7c15;
    for _ in 0..2000 {
        let len = (x % 400) as usize;
        let bytes: Vec<u8> = (0..len)
            .map(|_| {
                x ^= x << 13;
                x ^= x >> 7;
                x ^= x << 17;
                x as u8
            })
            .collect();
        let _ = paracord::ros::dds::from_cdr::<PoseStamped>(&bytes);
        let _ = paracord::ros::dds::from_cdr::<NavPath>(&bytes);
        let _ = paracord::ros::dds::from_cdr::<Odometry>(&bytes);
        let _ = paracord::ros::dds::from_cdr::<Bool>(&bytes);
    }
}

// ---------------------------------------------------------------------------
// A fleet of Cyclone DDS robots
// ---------------------------------------------------------------------------

/// A robot's start pose and speed, from the table.
fn start_of(table: &Table, robot: &str) -> ([f64; 3], f64) {
    let buf = paracord::table::TableBuf::load(&table.path).expect("table loads");
    paracord::ros::sim::start_of(&buf, robot).expect("robot in the table")
}

struct RosFleet {
    fleet: Fleet,
    table: Table,
    domain: u16,
}

impl RosFleet {
    fn new(one: &harness::FleetLock, test: &str, k: u16) -> RosFleet {
        let mut fleet = Fleet::new(one, test);
        let table = fleet.build("ros-pair.json", "table.paracord");
        RosFleet {
            fleet,
            table,
            domain: domain(k),
        }
    }

    /// A Cyclone DDS robot at `offset` from its start, with `fault`.
    fn cyclone_robot(&mut self, robot: &str, offset: f64, fault: &str) {
        let (p, speed) = start_of(&self.table, robot);
        let role = format!("robot-{robot}");
        let log = self.fleet.log_path(&role);
        let d = peer("robot.py")
            .args(["--namespace", &format!("/{robot}")])
            .args(["--x", &(p[0] + offset).to_string(), "--y", &p[1].to_string()])
            .args(["--theta", &p[2].to_string(), "--speed", &speed.to_string()])
            .args([
                "--rate",
                "20",
                "--domain",
                &self.domain.to_string(),
                "--fault",
                fault,
            ])
            .deadline(fleet::FLEET_WATCHDOG)
            .spawn(&role, &log);
        self.fleet.procs.push(d);
    }

    fn ros_tracker(&mut self, robot: &str, extra: &[&str]) {
        let (f, d) = (self.fleet.name.clone(), self.domain.to_string());
        let mut args = vec![
            "ros-tracker",
            "--fleet",
            &f,
            "--robot",
            robot,
            "--domain",
            &d,
            "--dds-network",
            "127.0.0.1",
        ];
        args.extend_from_slice(extra);
        self.fleet.spawn(&format!("track-{robot}"), &args);
    }

    fn start(&mut self, faults: &[(&str, f64, &str)]) {
        self.fleet.publisher(&self.table.path.clone());
        for r in self.table.robots.clone() {
            let (offset, fault) = faults
                .iter()
                .find(|f| f.0 == r)
                .map_or((0.0, "none"), |f| (f.1, f.2));
            self.cyclone_robot(&r, offset, fault);
            self.ros_tracker(&r, &[]);
        }
        for r in self.table.robots.clone() {
            self.fleet.executor(&r);
        }
    }

    /// Stops the robots (which are not part of the fleet: they exit on
    /// SIGTERM), then the fleet; every process must exit 0.
    fn stop(&mut self) {
        for p in self.fleet.procs.iter().filter(|p| p.role().starts_with("robot-")) {
            p.signal("TERM");
        }
        // The simulated robots are not the fleet's processes: one still
        // starting (Python importing Cyclone DDS) when told to stop dies of
        // the signal before it has a handler, and that is no fault of the
        // fleet's. Every other daemon must exit 0 after `paracord stop`.
        let robots: Vec<String> = (self.fleet.procs.iter())
            .filter(|p| p.role().starts_with("robot-") && p.exited().is_none())
            .map(|p| p.role().to_string())
            .collect();
        for role in robots {
            use std::os::unix::process::ExitStatusExt;
            let s = self.fleet.wait_exit(&role, EXIT_WATCHDOG);
            assert!(
                s.success() || s.signal() == Some(15),
                "{role} exited with {s} after SIGTERM"
            );
        }
        self.fleet.stop();
    }

    fn log(&self, role: &str) -> String {
        std::fs::read_to_string(self.fleet.log_path(role)).unwrap_or_default()
    }

    /// Waits until `role`'s log contains `text`.
    fn wait_log(&mut self, role: &str, text: &str, limit: Duration) {
        let deadline = Instant::now() + limit;
        while !self.log(role).contains(text) {
            if Instant::now() > deadline {
                self.fleet
                    .fail(&format!("{role} did not log {text:?} within {limit:?}"));
            }
            std::thread::sleep(Duration::from_millis(50));
        }
    }
}

fn daemon_of<'a>(fleet: &'a mut Fleet, role: &str) -> &'a mut Daemon {
    let k = fleet.index(role);
    &mut fleet.procs[k]
}

#[test]
fn cyclone_dds_robots_are_driven_to_their_goals_with_the_planned_losses() {
    let one = harness::one_fleet_at_a_time();
    let mut rf = RosFleet::new(&one, "ros-cyclone", 0);
    let mut obs = Observer::new(&rf.fleet.name, &rf.table);
    rf.start(&[]);
    rf.fleet.wait_for(
        &mut obs,
        "every Cyclone robot at its goal",
        Duration::from_secs(60),
        |o| o.all_at_goal(),
    );
    assert_arrivals_as_planned(&rf.fleet, &obs, &rf.table);
    // The robots heard goals and holds from paracord over DDS.
    for r in rf.table.robots.clone() {
        let log = rf.log(&format!("robot-{r}"));
        assert!(
            log.contains("\"first_goal\""),
            "robot {r} never got a goal:\n{log}"
        );
        assert!(
            log.contains("\"hold\":false"),
            "robot {r} was never released:\n{log}"
        );
    }
    rf.stop();
}

#[test]
fn odometry_in_another_frame_is_ignored_and_named_and_the_fleet_does_not_start() {
    let one = harness::one_fleet_at_a_time();
    let mut rf = RosFleet::new(&one, "ros-frame", 1);
    let mut obs = Observer::new(&rf.fleet.name, &rf.table);
    rf.start(&[("r1", 0.0, "frame")]);
    rf.wait_log(
        "track-r1",
        "odometry in frame \"odom_wrong\", expected \"map\"",
        Duration::from_secs(30),
    );
    // r2 is placed; r1 never is, so no robot is ever commanded to move.
    rf.wait_log("track-r2", "stage 0 reported", Duration::from_secs(30));
    std::thread::sleep(Duration::from_secs(2));
    obs.pump();
    assert!(
        obs.commands_seen.is_empty(),
        "the fleet started without r1: {:?}",
        obs.commands_seen
    );
    let log = rf.log("track-r1");
    assert_eq!(
        log.matches("odometry in frame").count(),
        1,
        "logged once, not per sample:\n{log}"
    );
    rf.stop();
}

#[test]
fn odometry_with_nan_values_is_skipped_and_the_fleet_still_arrives() {
    let one = harness::one_fleet_at_a_time();
    let mut rf = RosFleet::new(&one, "ros-nan", 2);
    let mut obs = Observer::new(&rf.fleet.name, &rf.table);
    rf.start(&[("r2", 0.0, "nan")]);
    rf.fleet.wait_for(
        &mut obs,
        "every robot at its goal",
        Duration::from_secs(60),
        |o| o.all_at_goal(),
    );
    assert_arrivals_as_planned(&rf.fleet, &obs, &rf.table);
    let log = rf.log("track-r2");
    assert!(log.contains("odometry with a non-finite value (x NaN"), "{log}");
    // Nothing non-finite reached the fleet.
    assert!(
        obs.progress_seen
            .iter()
            .all(|p| p.x.is_finite() && p.y.is_finite()),
        "a non-finite pose was reported"
    );
    rf.stop();
}

#[test]
fn a_robot_far_from_its_start_cell_is_refused_naming_the_distance() {
    let one = harness::one_fleet_at_a_time();
    let mut rf = RosFleet::new(&one, "ros-far", 3);
    let mut obs = Observer::new(&rf.fleet.name, &rf.table);
    rf.start(&[("r1", 0.75, "none")]);
    let status = daemon_of(&mut rf.fleet, "track-r1")
        .wait_timeout(Duration::from_secs(30))
        .unwrap_or_else(|| panic!("ros-tracker r1 did not refuse within 30 s"));
    assert_eq!(status.code(), Some(1), "refused with exit 1");
    let log = rf.log("track-r1");
    assert!(
        log.contains("is 0.750 m from its start cell 0 at (-1.000, 0.000)")
            && log.contains("--start-tolerance 0.25"),
        "{log}"
    );
    assert!(log.contains("robot told to hold"), "{log}");
    obs.pump();
    assert!(
        obs.commands_seen.is_empty(),
        "the fleet started: {:?}",
        obs.commands_seen
    );
    rf.stop();
}

#[test]
fn odometry_that_stops_holds_the_fleet_at_the_barrier_and_the_run_resumes_when_it_is_back() {
    let one = harness::one_fleet_at_a_time();
    let mut rf = RosFleet::new(&one, "ros-silent", 4);
    let mut obs = Observer::new(&rf.fleet.name, &rf.table);
    // r1's odometry stops 1 s after it starts (a few stages into its 2 s
    // run) and comes back 6 s later.
    rf.start(&[("r1", 0.0, "silent-between:1:7")]);
    rf.wait_log("track-r1", "no usable odometry for", Duration::from_secs(40));
    rf.wait_log("exec-r1", "tracker silent for", Duration::from_secs(20));
    obs.pump();
    let stuck = obs.fleet_stage();
    std::thread::sleep(Duration::from_millis(1500));
    obs.pump();
    assert_eq!(
        obs.fleet_stage(),
        stuck,
        "the fleet went on without r1's odometry"
    );
    assert!(!obs.all_at_goal(), "arrived without odometry");
    // r2 is held at the barrier: it never got more than one stage ahead.
    let r2 = obs.latest[1].expect("r2 reported").stage_done;
    assert!(r2 <= stuck + 1, "r2 at stage {r2}, fleet at {stuck}");
    // The robot was told to hold, and stood still while it had to.
    let robot = rf.log("robot-r1");
    let held: Vec<Value> = robot
        .lines()
        .filter_map(|l| serde_json::from_str::<Value>(l).ok())
        .skip_while(|e| !(e["event"] == "hold" && e["hold"] == true && e["changed"] == true))
        .take_while(|e| !(e["event"] == "hold" && e["hold"] == false))
        .filter(|e| e["event"] == "hold")
        .collect();
    assert!(held.len() > 5, "the robot was not held through the gap:\n{robot}");
    assert!(
        held.iter()
            .all(|e| e["x"] == held[0]["x"] && e["y"] == held[0]["y"]),
        "it moved while held:\n{robot}"
    );
    // Odometry back: the stage is sent again, and the fleet arrives as planned.
    rf.fleet.wait_for(
        &mut obs,
        "every robot at its goal after the gap",
        Duration::from_secs(60),
        |o| o.all_at_goal(),
    );
    assert_arrivals_as_planned(&rf.fleet, &obs, &rf.table);
    assert!(
        rf.log("track-r1").contains("odometry is back"),
        "{}",
        rf.log("track-r1")
    );
    rf.stop();
}

/// The QoS paracord's writer offered, as the Cyclone reader discovered it.
fn assert_offered(events: &str, reliability: &str, durability: &str) {
    let offered = events
        .lines()
        .filter_map(|l| serde_json::from_str::<Value>(l).ok())
        .find(|e| e["event"] == "publication")
        .unwrap_or_else(|| panic!("no writer matched:\n{events}"));
    let qos = &offered["qos"];
    assert!(
        qos["reliability"] == reliability && qos["durability"] == durability,
        "offered {qos}, expected {reliability} and {durability}"
    );
}

#[test]
fn a_late_reader_gets_the_current_hold_and_the_plan() {
    let one = harness::one_fleet_at_a_time();
    let mut rf = RosFleet::new(&one, "ros-late", 5);
    let mut obs = Observer::new(&rf.fleet.name, &rf.table);
    rf.start(&[]);
    rf.fleet.wait_for(
        &mut obs,
        "every robot at its goal",
        Duration::from_secs(60),
        |o| o.all_at_goal(),
    );
    // Long after the last change: hold is republished, the plan is latched.
    let d = rf.domain.to_string();
    let hold = peer("listen.py")
        .args(["--topic", "/r1/paracord/hold", "--type", "Bool", "--count", "1"])
        .args(["--timeout", "10", "--domain", &d])
        .deadline(Duration::from_secs(30))
        .run();
    hold.assert_success();
    assert_offered(&hold.stderr, "reliable", "volatile");
    let plan = peer("listen.py")
        .args(["--topic", "/r1/paracord/plan", "--type", "Path", "--count", "1"])
        .args([
            "--durability",
            "transient-local",
            "--timeout",
            "10",
            "--domain",
            &d,
        ])
        .deadline(Duration::from_secs(30))
        .run();
    plan.assert_success();
    assert_offered(&plan.stderr, "reliable", "transient-local");
    let plan: Value = serde_json::from_str(plan.stdout.lines().next().unwrap_or("")).expect("one JSON line");
    let poses = plan["poses"].as_array().expect("poses");
    // r1's route from the start: -1.0 to 1.0 along x, in cells of 0.25 m.
    assert_eq!(poses.len(), 9, "{plan}");
    let x = |k: usize| poses[k]["pose"]["position"]["x"].as_f64().unwrap();
    assert!((x(0) + 1.0).abs() < 1e-9 && (x(8) - 1.0).abs() < 1e-9, "{plan}");
    assert_eq!(plan["header"]["frame_id"], "map");
    rf.stop();
}

#[test]
fn new_weights_publish_a_new_plan_while_the_fleet_runs() {
    let one = harness::one_fleet_at_a_time();
    let mut rf = RosFleet::new(&one, "ros-weights", 8);
    let mut obs = Observer::new(&rf.fleet.name, &rf.table);
    let d = rf.domain.to_string();
    // A late-joining, transient-local reader of r2's plan, waiting for two.
    let log = rf.fleet.log_path("listen-plan");
    let listen = peer("listen.py")
        .args(["--topic", "/r2/paracord/plan", "--type", "Path", "--count", "2"])
        .args([
            "--durability",
            "transient-local",
            "--timeout",
            "60",
            "--domain",
            &d,
        ])
        .capture_to(rf.fleet.dir.path(), "listen-plan")
        .deadline(Duration::from_secs(90));
    let reader = std::thread::spawn(move || listen.run());
    rf.start(&[]);
    rf.fleet
        .wait_for(&mut obs, "the fleet at stage 1", Duration::from_secs(60), |o| {
            o.fleet_stage() >= 1
        });
    let f = rf.fleet.name.clone();
    rf.fleet
        .run_ok("set-weights", &["set-weights", "--fleet", &f, "1,10"]);
    rf.fleet.wait_for(
        &mut obs,
        "every robot at its goal",
        Duration::from_secs(60),
        |o| o.all_at_goal(),
    );
    let out = reader.join().expect("listener thread");
    assert!(
        out.success(),
        "r2's plan was not published again after set-weights ({}):\n{}",
        log.display(),
        out.describe()
    );
    let plans: Vec<Value> = out
        .stdout
        .lines()
        .map(|l| serde_json::from_str(l).expect("JSON line"))
        .collect();
    assert_eq!(plans.len(), 2, "{}", out.stdout);
    for p in &plans {
        let poses = p["poses"].as_array().expect("poses");
        let y = poses.last().expect("a route")["pose"]["position"]["y"]
            .as_f64()
            .unwrap();
        assert!((y - 1.0).abs() < 1e-9, "r2's route ends at its goal (0, 1): {p}");
    }
    rf.stop();
}

#[test]
fn a_pose_topic_can_stand_for_odometry() {
    let one = harness::one_fleet_at_a_time();
    let mut fleet = Fleet::new(&one, "ros-pose-topic");
    let table = fleet.build("ros-pair.json", "table.paracord");
    let d = domain(9).to_string();
    fleet.publisher(&table.path);
    let f = fleet.name.clone();
    fleet.spawn(
        "track-r1",
        &[
            "ros-tracker",
            "--fleet",
            &f,
            "--robot",
            "r1",
            "--pose-topic",
            "/r1/amcl_pose_stamped",
        ]
        .into_iter()
        .chain(["--domain", &d, "--dds-network", "127.0.0.1"])
        .collect::<Vec<_>>(),
    );
    let value = json!({"header": {"stamp": {"sec": 1, "nanosec": 0}, "frame_id": "map"},
                       "pose": {"position": {"x": -1.0, "y": 0.02, "z": 0.0},
                                "orientation": {"x": 0.0, "y": 0.0, "z": 0.0, "w": 1.0}}});
    // A pose stream, as a localiser writes it (ten samples, 0.2 s apart):
    // the tracker reads odometry best-effort, and a lone sample written the
    // moment the writer has matched can reach the reader before the reader
    // has matched the writer, and be dropped (seen once in a full CI run).
    let value = value.to_string();
    let mut args = vec!["--topic", "/r1/amcl_pose_stamped", "--type", "PoseStamped"];
    for _ in 0..10 {
        args.extend(["--value", &value]);
    }
    let out = peer("publish.py")
        .args(args)
        .args([
            "--interval",
            "0.2",
            "--timeout",
            "30",
            "--linger",
            "1",
            "--domain",
            &d,
        ])
        .deadline(Duration::from_secs(60))
        .run();
    out.assert_success();
    let log_path = fleet.log_path("track-r1");
    let deadline = Instant::now() + Duration::from_secs(20);
    loop {
        let log = std::fs::read_to_string(&log_path).unwrap_or_default();
        if log.contains("odometry puts the robot 0.020 m from its start cell: stage 0 reported") {
            break;
        }
        if Instant::now() > deadline {
            fleet.fail(&format!("the PoseStamped did not place the robot:\n{log}"));
        }
        std::thread::sleep(Duration::from_millis(50));
    }
    fleet.stop();
}

// ---------------------------------------------------------------------------
// paracord demo --ros
// ---------------------------------------------------------------------------

fn assert_demo_arrived(fleet: &Fleet, status: std::process::ExitStatus, report: &Value, d: u16) {
    let robots = report["robots"].as_array().cloned().unwrap_or_default();
    let ok = status.code() == Some(0)
        && report["outcome"] == "arrived"
        && report["collisions"] == 0
        && report["trackers"] == format!("ros2 (DDS domain {d})")
        && !robots.is_empty()
        && robots.iter().all(|r| r["achieved"] == r["planned"]);
    if !ok {
        fleet.fail(&format!(
            "demo --ros did not arrive as planned (exit {status}):\n{report:#}"
        ));
    }
}

#[test]
fn demo_ros_runs_a_fixed_path_fleet_over_dds_with_no_collision() {
    let one = harness::one_fleet_at_a_time();
    let mut fleet = Fleet::new(&one, "ros-demo");
    let d = domain(6);
    let (status, report) = fleet.demo("three-robust.json", &["--ros", "--ros-domain", &d.to_string()]);
    assert_demo_arrived(&fleet, status, &report, d);
}

#[test]
fn demo_ros_runs_a_roadmap_fleet_over_dds_with_no_collision() {
    let one = harness::one_fleet_at_a_time();
    let mut fleet = Fleet::new(&one, "ros-demo-roadmap");
    let d = domain(7);
    let (status, report) = fleet.demo("bay-swap.json", &["--ros", "--ros-domain", &d.to_string()]);
    assert_demo_arrived(&fleet, status, &report, d);
}

#[test]
fn demo_ros_refuses_the_simulated_trackers_faults() {
    let out = harness::paracord(&["demo", "--ros", "--delay", "a:2:100"]);
    out.assert_failure();
    assert!(
        out.stderr
            .contains("--delay acts on paracord's simulated tracker"),
        "{}",
        out.stderr
    );
}
