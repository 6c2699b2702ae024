//! The executive of docs/design.md, "The executive" as separate OS processes over real iceoryx2
//! shared memory: `paracord demo` runs, fleets started by hand in any order,
//! executors and trackers killed and restarted, a weight change mid-run,
//! refused tables, and clean exits on SIGTERM.
//!
//! Processes start through the test harness (`tests/support/harness.rs`).
//! Every test has its own fleet name (`t-NAME-PID-N`), so no two tests share
//! a service, and takes the harness's fleet lock first, so only one fleet
//! runs at a time (the machines have two cores; timing is what the executive
//! is about). Every process runs under a watchdog: a deadline after which it
//! is killed and the test fails; a failing test shows the fleet's logs
//! (`$TMPDIR/paracord-FLEET/ROLE.log`, kept), and every process left is
//! killed when a test ends.
//!
//! The fixtures under `tests/data/fleet/` are short (1.5–4 m paths, 2–4 s
//! runs); `paracord solve FILE` shows their minimal strategies:
//! - `cross-sync.json`: two discs crossing, synchronous; losses [8, 11] or
//!   [11, 8].
//! - `three-robust.json`: three discs crossing, delay_robust; selected
//!   [10, 14, 18].
//! - `cross-weights.json`: two discs crossing after a long approach, so the
//!   choice of who yields is made late (stage 9): [14, 17] with weights 1,1,
//!   [17, 14] with 1,10.
//! - `bay-swap.json`: two discs on one corridor roadmap with a passing bay,
//!   delay_robust; one must step into the bay: [19, 22] with weights 1,1,
//!   [22, 19] with 1,10, decided at stage 7.
//! - `step-aside.json`: r0 starts at its goal, a junction r1 must cross, so
//!   it steps into a pocket and comes back: losses [4, 6] over 7 stages.

use crate::support::fleet;
use crate::support::harness;

use std::fs;
use std::path::PathBuf;
use std::process::ExitStatus;

use fleet::*;
use harness::json::u32s;
use paracord::fleet::ipc::{self, progress_status, Command};
use serde_json::Value;

// ---------------------------------------------------------------------------
// Demo reports
// ---------------------------------------------------------------------------

fn robots_of(report: &Value) -> &Vec<Value> {
    report["robots"].as_array().expect("report robots")
}

/// Exit 0, no collision, every robot arrived with the losses planned at the start.
fn assert_arrived_as_planned(fleet: &Fleet, status: ExitStatus, report: &Value) {
    let ok = status.code() == Some(0)
        && report["exit_code"] == 0
        && report["outcome"] == "arrived"
        && report["collisions"] == 0
        && robots_of(report)
            .iter()
            .all(|r| r["lost"] == false && r["achieved_loss"] == r["planned_loss"]);
    if !ok {
        fleet.fail(&format!(
            "expected exit 0, no collision and achieved == planned for every robot; exit {status}, report:\n{report:#}"
        ));
    }
}

fn names_of(report: &Value) -> Vec<String> {
    robots_of(report)
        .iter()
        .map(|r| r["name"].as_str().unwrap_or("").to_string())
        .collect()
}

// ---------------------------------------------------------------------------
// Normal runs
// ---------------------------------------------------------------------------

#[test]
fn synchronous_fleet_arrives_with_the_planned_losses_and_no_collision() {
    let one = harness::one_fleet_at_a_time();
    let mut fleet = Fleet::new(&one, "sync");
    let (status, report) = fleet.demo("cross-sync.json", &[]);
    assert_arrived_as_planned(&fleet, status, &report);
    assert_eq!(report["scenario"], "cross-sync");
    assert_eq!(names_of(&report), ["east", "north"]);
}

#[test]
fn delay_robust_fleet_arrives_with_the_planned_losses_and_no_collision() {
    let one = harness::one_fleet_at_a_time();
    let mut fleet = Fleet::new(&one, "robust");
    let (status, report) = fleet.demo("three-robust.json", &[]);
    assert_arrived_as_planned(&fleet, status, &report);
    assert_eq!(report["scenario"], "three-robust");
    assert_eq!(names_of(&report), ["a", "b", "c"]);
    assert!(report["min_clearance"].as_f64().unwrap() > 0.0, "{report:#}");
}

// ---------------------------------------------------------------------------
// The run report's collision detection
// ---------------------------------------------------------------------------

/// A trace's poses of one robot: `(t, x, y)` in time order.
fn trace_track(trace: &Value, robot: usize) -> Vec<(f64, f64, f64)> {
    trace["robots"][robot]["poses"]
        .as_array()
        .expect("trace poses")
        .iter()
        .map(|p| {
            let f = |k: &str| p[k].as_f64().unwrap_or_else(|| panic!("pose without {k}: {p}"));
            (f("t"), f("x"), f("y"))
        })
        .collect()
}

/// Negative control of the run report: a synchronous table under a delay
/// that really makes the robots collide must be reported as a collision,
/// with exit code 1, and the closest approach the report gives must be the
/// one recomputed here from the recorded poses. In cross-sync's selected
/// plan ([8, 11]) both robots move in stage 6, east from x = 0.3 to 0.6 and
/// north from y = -0.6 to -0.3: in one clock they stay 0.6 m (two radii)
/// apart, but with east 0.9 s late over that stage north reaches (0, -0.3)
/// while east is still near x = 0.35, 0.45 m away: the discs overlap by
/// about 0.15 m.
#[test]
fn synchronous_table_under_a_colliding_delay_is_reported_as_a_collision() {
    let one = harness::one_fleet_at_a_time();
    let mut fleet = Fleet::new(&one, "collide");
    let f = fixture("cross-sync.json").display().to_string();
    let plan = json(&fleet.run_ok("solve", &["solve", &f, "--json"]));
    let selected = plan["selected"].as_u64().expect("selected") as usize;
    let cells = &plan["strategies"][selected]["cells"];
    assert_eq!(
        (&cells[5], &cells[6]),
        (&serde_json::json!([5, 2]), &serde_json::json!([6, 3])),
        "cross-sync's selected plan changed; stage 6 no longer moves both robots near the crossing: {plan}"
    );
    let scenario: Value = json(&fs::read_to_string(fixture("cross-sync.json")).expect("fixture"));
    let radii: f64 = (0..2)
        .map(|i| {
            scenario["robots"][i]["shape"]["disc"]["radius"]
                .as_f64()
                .expect("disc radius")
        })
        .sum();
    let trace_file = fleet.dir.join("run.json");
    let t = trace_file.display().to_string();
    let (status, report) = fleet.demo("cross-sync.json", &["--delay", "east:6:900", "--trace", &t]);
    let collided = status.code() == Some(1)
        && report["exit_code"] == 1
        && report["outcome"] == "collision"
        && report["collisions"].as_u64().is_some_and(|c| c > 0)
        && report["closest_pair"] == serde_json::json!(["east", "north"]);
    if !collided {
        fleet.fail(&format!(
            "expected a collision of east and north (exit 1) with east 0.9 s late on stage 6; exit {status}:\n{report:#}"
        ));
    }
    let trace = json(&fs::read_to_string(&trace_file).expect("the trace"));
    let (east, north) = (trace_track(&trace, 0), trace_track(&trace, 1));
    let (min, episodes) = disc_clearance(&east, &north, radii, 1e-6);
    let reported = report["min_clearance"].as_f64().expect("min_clearance");
    // The report samples every 2 ms between reports, so it can only miss
    // a little of the exact minimum.
    if !(min < -0.1 && (reported - min).abs() < 2e-3 && report["collisions"] == episodes as u64) {
        fleet.fail(&format!(
            "recomputed from the trace: min clearance {min} m in {episodes} episode(s); the report: {reported} m \
             in {} episode(s):\n{report:#}",
            report["collisions"]
        ));
    }
}

// ---------------------------------------------------------------------------
// Random delays
// ---------------------------------------------------------------------------

/// A 64-bit linear congruential generator (Knuth's MMIX constants).
struct Lcg(u64);

impl Lcg {
    fn below(&mut self, n: u64) -> u64 {
        self.0 = self
            .0
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        (self.0 >> 33) % n
    }
}

/// `--delay R:S:MS` arguments for seed `seed`: one to three delays of 0–300 ms
/// per robot on stages 1..=`stages`.
fn random_delays(seed: u64, robots: &[&str], stages: u64) -> Vec<String> {
    let mut rng = Lcg(seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) ^ 0xD1CE);
    let mut out = Vec::new();
    for r in robots {
        for _ in 0..1 + rng.below(3) {
            let stage = 1 + rng.below(stages);
            let ms = rng.below(301);
            out.push(format!("{r}:{stage}:{ms}"));
        }
    }
    out
}

/// One `demo` run of the delay-robust fixture per seed, every robot delayed
/// at random; each must arrive as planned without collision.
fn delayed_runs(seeds: std::ops::Range<u64>) {
    for seed in seeds {
        let one = harness::one_fleet_at_a_time();
        let mut fleet = Fleet::new(&one, &format!("delay{seed}"));
        let delays = random_delays(seed, &["a", "b", "c"], 18);
        let mut extra: Vec<&str> = Vec::new();
        for d in &delays {
            extra.extend(["--delay", d.as_str()]);
        }
        let (status, report) = fleet.demo("three-robust.json", &extra);
        if report["collisions"] != 0 || status.code() != Some(0) {
            fleet.fail(&format!("seed {seed}, delays {delays:?}:\n{report:#}"));
        }
        assert_arrived_as_planned(&fleet, status, &report);
    }
}

#[test]
fn delay_robust_fleet_stays_collision_free_under_seeded_random_delays() {
    delayed_runs(1..4);
}

/// `PARACORD_SOAK_RUNS` runs (default 200) of the random-delay test.
#[test]
#[ignore = "soak: ~15 minutes; run with --ignored"]
fn delay_robust_fleet_stays_collision_free_under_many_seeded_random_delays() {
    let runs: u64 = std::env::var("PARACORD_SOAK_RUNS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(200);
    delayed_runs(1000..1000 + runs);
}

// ---------------------------------------------------------------------------
// A stalled tracker
// ---------------------------------------------------------------------------

#[test]
fn stalled_tracker_is_reported_silent_and_the_others_hold_without_collision() {
    let one = harness::one_fleet_at_a_time();
    let mut fleet = Fleet::new(&one, "stall");
    let (status, report) = fleet.demo("three-robust.json", &["--stall", "b:3", "--deadline", "4"]);
    // b's tracker takes the command for stage 3 and never reports again: its
    // last report is the end of stage 2. a and c finish stage 3 and wait at
    // the stage-3 boundary for b, which never comes.
    let robots = robots_of(&report);
    let ok = status.code() == Some(3)
        && report["exit_code"] == 3
        && report["outcome"] == "lost"
        && report["collisions"] == 0
        && robots.len() == 3
        && robots.iter().all(|r| {
            r["lost"] == true
                && if r["name"] == "b" {
                    r["silent"] == true && r["last_stage"] == 2
                } else {
                    r["silent"] == false && r["last_stage"] == 3
                }
        });
    if !ok {
        fleet.fail(&format!(
            "expected exit 3, b silent after stage 2, a and c held after stage 3, no collision; exit {status}:\n{report:#}"
        ));
    }
}

// ---------------------------------------------------------------------------
// Fleets started by hand
// ---------------------------------------------------------------------------

#[test]
fn fleet_started_in_reverse_order_completes_and_stops_cleanly() {
    let one = harness::one_fleet_at_a_time();
    let mut fleet = Fleet::new(&one, "reverse");
    let table = fleet.build("cross-sync.json", "table.paracord");
    let mut obs = Observer::new(&fleet.name.clone(), &table);
    for r in &table.robots {
        fleet.executor(r);
        wait_alive(&mut fleet, &format!("exec.{r}"));
    }
    for r in &table.robots {
        fleet.tracker(r);
        wait_alive(&mut fleet, &format!("track.{r}"));
    }
    fleet.publisher(&table.path);
    fleet.wait_for(
        &mut obs,
        "every robot at its goal",
        RUN_WATCHDOG,
        Observer::all_at_goal,
    );
    assert_arrivals_as_planned(&fleet, &obs, &table);
    drop(obs);
    fleet.stop();
    fleet.wait_nodes_gone("after every process exited", false);
}

#[test]
fn killed_and_restarted_executor_rejoins_the_plan() {
    let one = harness::one_fleet_at_a_time();
    let mut fleet = Fleet::new(&one, "killexec");
    let table = fleet.build("cross-sync.json", "table.paracord");
    let mut obs = Observer::new(&fleet.name.clone(), &table);
    fleet.start(&table);
    fleet.wait_for(&mut obs, "stage 2", RUN_WATCHDOG, |o| o.fleet_stage() >= 2);
    fleet.kill("exec-north");
    // The dead executor's resources are found and removed by the others.
    fleet.wait_nodes_gone("after SIGKILL of exec-north", true);
    fleet.restart("exec-north");
    fleet.wait_for(
        &mut obs,
        "every robot at its goal",
        RUN_WATCHDOG,
        Observer::all_at_goal,
    );
    assert_arrivals_as_planned(&fleet, &obs, &table);
    drop(obs);
    fleet.stop();
    fleet.wait_nodes_gone("after every process exited", false);
}

/// A tracker killed in the middle of a stage and started again finds its
/// robot where its journal says (the last progress it reported: stage 2
/// done, leaving the start cell of stage 3), reports that, and carries out
/// stage 3 again when the command history gives it the executor's last
/// command; the fleet arrives as planned. The kill lands mid-stage by
/// construction, not by timing: east's tracker is 3 s late on stage 3 and
/// is killed once it reports executing it. Nothing in the restart is timed.
#[test]
fn killed_and_restarted_tracker_resumes_its_stage() {
    let one = harness::one_fleet_at_a_time();
    let mut fleet = Fleet::new(&one, "killtrack");
    let table = fleet.build("cross-sync.json", "table.paracord");
    let mut obs = Observer::new(&fleet.name.clone(), &table);
    fleet.publisher(&table.path);
    fleet.tracker_with("east", &["--delay", "3:3000"]);
    fleet.tracker("north");
    for r in &table.robots {
        fleet.executor(r);
    }
    fleet.wait_for(&mut obs, "east executing stage 3", RUN_WATCHDOG, |o| {
        o.latest[0].is_some_and(|p| p.stage_done == 2 && p.status == progress_status::MOVING)
    });
    let stage3 = obs.stage_commands(0).into_iter().find(|c| c.stage == 3);
    let Some(stage3) = stage3 else {
        fleet.fail("east reports executing stage 3, but no command for it was seen")
    };
    fleet.kill("track-east");
    fleet.wait_nodes_gone("after SIGKILL of track-east", true);
    let log_before = fs::read_to_string(fleet.log_path("track-east")).unwrap_or_default();
    fleet.restart("track-east");
    fleet.wait_for(
        &mut obs,
        "every robot at its goal",
        RUN_WATCHDOG,
        Observer::all_at_goal,
    );
    let log = fs::read_to_string(fleet.log_path("track-east")).unwrap_or_default();
    let resumed = format!(
        "resuming at cell {}, stage 2 done (its journal)",
        stage3.from_cell
    );
    if !log[log_before.len().min(log.len())..].contains(&resumed) {
        fleet.fail(&format!("the restarted track-east did not say {resumed:?}"));
    }
    assert_arrivals_as_planned(&fleet, &obs, &table);
    drop(obs);
    fleet.stop();
    fleet.wait_nodes_gone("after every process exited", false);
}

// ---------------------------------------------------------------------------
// Nothing left behind
// ---------------------------------------------------------------------------

/// Every fleet test ends with the harness's leftover check (the fleet
/// lock's release, tests/support/harness.rs): nothing of its fleets may be
/// left under the iceoryx2 root. The check has teeth: a publisher SIGKILLed
/// with no other process of its fleet left to remove its resources leaves a
/// dead node, its services and files, and releasing the lock fails naming
/// them, and then removes the dead node's resources (as any live process of
/// the fleet would), which leaves nothing.
#[test]
fn a_fleet_killed_without_cleanup_fails_the_leftover_check() {
    let one = harness::one_fleet_at_a_time();
    let files_before = harness::iceoryx2_files();
    let mut fleet = Fleet::new(&one, "leak");
    let name = fleet.name.clone();
    let table = fleet.build("cross-sync.json", "table.paracord");
    fleet.publisher(&table.path);
    wait_alive(&mut fleet, "publisher");
    // The node comes up before the journal is written: kill only once the
    // journal is there, or the check rightly finds no journal to name.
    let deadline = std::time::Instant::now() + std::time::Duration::from_secs(10);
    while paracord::fleet::journal::journals_of(&name).is_empty() {
        fleet.check_running();
        if std::time::Instant::now() > deadline {
            fleet.fail("the publisher wrote no journal within 10 s");
        }
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    fleet.kill("publisher");
    drop(fleet);
    let released = std::panic::catch_unwind(std::panic::AssertUnwindSafe(move || drop(one)));
    let message = match released {
        Ok(()) => panic!("the leftover check passed with the SIGKILLed publisher's resources left"),
        Err(e) => e
            .downcast::<String>()
            .map(|s| *s)
            .unwrap_or_else(|_| "a panic without a message".into()),
    };
    let node = format!("node paracord.{name}.publisher (dead)");
    let service = format!("service paracord/{name}/table");
    let journal = format!("{name}.publisher.json");
    assert!(
        message.contains(&node) && message.contains(&service) && message.contains(&journal),
        "the leftover check did not name {node:?}, {service:?} and {journal:?}:\n{message}"
    );
    let journals = paracord::fleet::journal::journals_of(&name);
    assert!(
        journals.is_empty(),
        "the publisher's journal was not removed after the report"
    );
    let again = harness::one_fleet_at_a_time();
    let left: Vec<(String, bool)> = fleet_nodes(&name);
    assert!(left.is_empty(), "nodes left after the cleanup: {left:?}");
    if !harness::iceoryx2_nodes("").iter().any(|n| n.1) {
        let files = harness::iceoryx2_files();
        let new: Vec<&PathBuf> = files.difference(&files_before).collect();
        assert!(new.is_empty(), "files left after the cleanup: {new:?}");
    }
    drop(again);
}

// ---------------------------------------------------------------------------
// Two fleets
// ---------------------------------------------------------------------------

#[test]
fn two_fleets_run_at_once_without_crosstalk() {
    let one = harness::one_fleet_at_a_time();
    let mut first = Fleet::new(&one, "twoA");
    let mut second = Fleet::new(&one, "twoB");
    let (a, b) = std::thread::scope(|s| {
        let a = s.spawn(|| first.demo("cross-sync.json", &[]));
        let b = s.spawn(|| second.demo("three-robust.json", &[]));
        (a.join(), b.join())
    });
    let ((sa, ra), (sb, rb)) = (
        a.unwrap_or_else(|_| panic!("the first demo failed")),
        b.unwrap_or_else(|_| panic!("the second demo failed")),
    );
    assert_arrived_as_planned(&first, sa, &ra);
    assert_arrived_as_planned(&second, sb, &rb);
    assert_eq!(
        (&ra["scenario"], &ra["fleet"]),
        (&"cross-sync".into(), &first.name.clone().into())
    );
    assert_eq!(
        (&rb["scenario"], &rb["fleet"]),
        (&"three-robust".into(), &second.name.clone().into())
    );
    assert_eq!(names_of(&ra), ["east", "north"]);
    assert_eq!(names_of(&rb), ["a", "b", "c"]);
}

// ---------------------------------------------------------------------------
// Weights
// ---------------------------------------------------------------------------

/// The joint state at every stage boundary the fleet stood at, read from the
/// commands: each robot's command for stage k + 1 starts at its cell at
/// boundary k; the last boundary is the goal. Fails unless every robot was
/// commanded every stage 1, 2, .., once.
fn observed_schedule(fleet: &Fleet, obs: &Observer, table: &Table) -> Vec<Vec<u32>> {
    let per_robot: Vec<Vec<Command>> = (0..table.robots.len()).map(|r| obs.stage_commands(r)).collect();
    let stages = per_robot[0].len();
    let mut out = Vec::with_capacity(stages + 1);
    for k in 0..stages {
        let mut state = Vec::with_capacity(per_robot.len());
        for (r, cmds) in per_robot.iter().enumerate() {
            match cmds.get(k) {
                Some(c) if c.stage == k as u64 + 1 => state.push(c.from_cell),
                _ => fleet.fail(&format!(
                    "{}: no command for stage {} (commanded stages {:?})",
                    table.robots[r],
                    k + 1,
                    cmds.iter().map(|c| c.stage).collect::<Vec<_>>()
                )),
            }
        }
        out.push(state);
    }
    out.push(table.goal.clone());
    out
}

/// The first stage each robot was commanded with changed weights
/// (`weights_seq` != 0); fails unless every command from then on, and none
/// before, carries them.
fn switch_stages(fleet: &Fleet, obs: &Observer, table: &Table) -> Vec<Option<u64>> {
    let mut out = Vec::new();
    for (r, name) in table.robots.iter().enumerate() {
        let cmds = obs.stage_commands(r);
        let switch = cmds.iter().find(|c| c.weights_seq != 0).map(|c| c.stage);
        let consistent = cmds
            .iter()
            .all(|c| (c.weights_seq != 0) == switch.is_some_and(|s| c.stage >= s));
        if !consistent {
            fleet.fail(&format!(
                "{name}: weights_seq by stage {:?}",
                cmds.iter().map(|c| (c.stage, c.weights_seq)).collect::<Vec<_>>()
            ));
        }
        out.push(switch);
    }
    out
}

/// The selected strategy's joint states from `from` (the start when `None`)
/// with `weights` (the table's when `None`), as `paracord solve` walks it.
fn selected_walk(
    fleet: &mut Fleet,
    table: &Table,
    from: Option<&[u32]>,
    weights: Option<&str>,
) -> Vec<Vec<u32>> {
    let t = table.path.display().to_string();
    let mut args = vec!["solve".to_string(), t, "--json".into()];
    if let Some(cells) = from {
        let cells: Vec<String> = cells.iter().map(|c| c.to_string()).collect();
        args.extend(["--from".into(), cells.join(",")]);
    }
    if let Some(w) = weights {
        args.extend(["--weights".into(), w.to_string()]);
    }
    let args: Vec<&str> = args.iter().map(String::as_str).collect();
    let solved = json(&fleet.run_ok("solve-walk", &args));
    let k = solved["selected"]
        .as_u64()
        .unwrap_or_else(|| fleet.fail(&format!("no strategy: {solved}")));
    solved["strategies"][k as usize]["cells"]
        .as_array()
        .expect("cells")
        .iter()
        .map(u32s)
        .collect()
}

/// Sends `weights` with `set-weights` (no `--at-stage`) and returns the
/// stage K it says they apply from.
fn set_weights(fleet: &mut Fleet, weights: &str) -> u64 {
    let f = fleet.name.clone();
    let said = fleet.run_ok("set-weights", &["set-weights", "--fleet", &f, weights]);
    said.split("from stage ")
        .nth(1)
        .and_then(|rest| rest.split_whitespace().next())
        .and_then(|n| n.parse().ok())
        .unwrap_or_else(|| fleet.fail(&format!("set-weights said: {said}")))
}

/// Runs `table` with every tracker 2 s late on stage 1 (so the weight change
/// is made long before the fixture's choice of who yields, at stage
/// `choice`), sends `weights` with `set-weights` once every robot has its
/// first command (no `--at-stage`: it picks the stage K), and checks, with
/// no assumption on when anything happened: every executor switches at the
/// same stage S >= K; up to boundary S - 1 the fleet followed the strategy
/// the default weights select from the start, and from there the one
/// `weights` select from the state it stood in (the two differ when S <=
/// `choice`). Returns S and the arrival stages.
fn weights_change_mid_run(
    fleet: &mut Fleet,
    table: &Table,
    weights: &str,
    choice: u64,
) -> (u64, Vec<Option<u32>>) {
    let mut obs = Observer::new(&fleet.name.clone(), table);
    fleet.start_with(table, &["--delay", "1:2000"]);
    fleet.wait_for(&mut obs, "the first commands", RUN_WATCHDOG, |o| {
        (0..o.goal.len()).all(|r| !o.stage_commands(r).is_empty())
    });
    let k = set_weights(fleet, weights);
    fleet.wait_for(
        &mut obs,
        "every robot at its goal",
        RUN_WATCHDOG,
        Observer::all_at_goal,
    );
    let switched = switch_stages(fleet, &obs, table);
    let s = match switched[0] {
        Some(s) if s >= k && switched.iter().all(|x| *x == Some(s)) => s,
        _ => fleet.fail(&format!(
            "first stage decided with the new weights, per robot: {switched:?}; set-weights asked for stage {k}, \
             every executor must switch at the same stage, no earlier"
        )),
    };
    eprintln!(
        "{}: set-weights asked for stage {k}; every executor switched at stage {s}",
        fleet.name
    );
    let schedule = observed_schedule(fleet, &obs, table);
    let before = selected_walk(fleet, table, None, None);
    let at = (s - 1) as usize;
    let after = selected_walk(fleet, table, Some(&schedule[at]), Some(weights));
    let old_after = selected_walk(fleet, table, Some(&schedule[at]), None);
    if schedule[..=at] != before[..=at] || schedule[at..] != after[..] {
        fleet.fail(&format!(
            "switched at stage {s}: the fleet went through {schedule:?}; with the default weights from the start \
             {before:?}, with {weights} from boundary {at} {after:?}"
        ));
    }
    if s <= choice && after == old_after {
        fleet.fail(&format!(
            "weights {weights} from stage {s} select the same walk as the defaults ({after:?}): the fixture no \
             longer tests a change"
        ));
    }
    let arrived = obs.arrival_stages();
    drop(obs);
    fleet.stop();
    (s, arrived)
}

#[test]
fn weight_change_mid_run_switches_every_executor_at_the_same_stage() {
    // cross-weights: with weights 1,1 east goes first ([14, 17]); with 1,10
    // north does ([17, 14]). Who yields is decided at stage 9.
    let one = harness::one_fleet_at_a_time();
    let mut fleet = Fleet::new(&one, "weights");
    let table = fleet.build("cross-weights.json", "table.paracord");
    assert_eq!(table.planned, [14, 17], "the fixture's plan with weights 1,1");
    let (s, arrived) = weights_change_mid_run(&mut fleet, &table, "1,10", 9);
    if s <= 9 && arrived != [Some(17), Some(14)] {
        fleet.fail(&format!(
            "with weights 1,10 from stage {s} north should go first: arrivals {arrived:?}"
        ));
    }
}

// ---------------------------------------------------------------------------
// Refusals
// ---------------------------------------------------------------------------

#[test]
fn corrupted_table_is_refused_by_publish_with_a_checksum_error() {
    let one = harness::one_fleet_at_a_time();
    let mut fleet = Fleet::new(&one, "corrupt");
    let table = fleet.build("cross-sync.json", "table.paracord");
    let mut bytes = fs::read(&table.path).unwrap();
    let last = bytes.len() - 1;
    bytes[last] ^= 0x5a;
    let bad = fleet.dir.join("corrupted.paracord");
    fs::write(&bad, &bytes).unwrap();
    let (b, f) = (bad.display().to_string(), fleet.name.clone());
    let out = fleet.run(
        "publish-corrupted",
        &["publish", &b, "--fleet", &f],
        TOOL_WATCHDOG,
    );
    if out.status.success() || !out.stderr.contains(&b) || !out.stderr.contains("checksum") {
        fleet.fail(&format!(
            "expected a non-zero exit naming {b} and \"checksum\"; got {}:\n{}",
            out.status, out.stderr
        ));
    }
    assert!(fleet_nodes(&f).is_empty(), "a refused publish left nodes behind");
}

#[test]
fn foreign_replacement_table_is_refused_naming_both_scenarios() {
    let one = harness::one_fleet_at_a_time();
    let mut fleet = Fleet::new(&one, "foreign");
    let table = fleet.build("cross-sync.json", "table.paracord");
    let foreign = fleet.build("three-robust.json", "foreign.paracord");
    let mut obs = Observer::new(&fleet.name.clone(), &table);
    fleet.start(&table);
    fleet.wait_for(&mut obs, "stage 1", RUN_WATCHDOG, |o| o.fleet_stage() >= 1);
    let (p, f) = (foreign.path.display().to_string(), fleet.name.clone());
    let out = fleet.run(
        "publish-replace",
        &["publish", &p, "--fleet", &f, "--replace"],
        TOOL_WATCHDOG,
    );
    if out.status.success() || !out.stderr.contains("cross-sync") || !out.stderr.contains("three-robust") {
        fleet.fail(&format!(
            "expected a non-zero exit naming cross-sync and three-robust; got {}:\n{}",
            out.status, out.stderr
        ));
    }
    // The fleet carries on with its own table.
    fleet.wait_for(
        &mut obs,
        "every robot at its goal",
        RUN_WATCHDOG,
        Observer::all_at_goal,
    );
    assert_arrivals_as_planned(&fleet, &obs, &table);
    let versions: Vec<u64> = obs.commands_seen.iter().map(|c| c.table_version).collect();
    if versions.iter().any(|&v| v != 1) {
        fleet.fail(&format!("commands came from table versions {versions:?}"));
    }
    drop(obs);
    fleet.stop();
}

#[test]
fn executor_for_a_robot_not_in_the_table_exits_naming_the_robot() {
    let one = harness::one_fleet_at_a_time();
    let mut fleet = Fleet::new(&one, "norobot");
    let table = fleet.build("cross-sync.json", "table.paracord");
    fleet.publisher(&table.path);
    let f = fleet.name.clone();
    let out = fleet.run(
        "exec-nobody",
        &["exec", "--fleet", &f, "--robot", "nobody"],
        TOOL_WATCHDOG,
    );
    if out.status.success() || !out.stderr.contains("\"nobody\"") {
        fleet.fail(&format!(
            "expected a non-zero exit naming \"nobody\"; got {}:\n{}",
            out.status, out.stderr
        ));
    }
    fleet.check_running();
    fleet.stop();
    fleet.wait_nodes_gone("after every process exited", false);
}

// ---------------------------------------------------------------------------
// Signals
// ---------------------------------------------------------------------------

#[test]
fn sigterm_stops_executor_and_tracker_cleanly_and_the_fleet_name_is_reusable() {
    let one = harness::one_fleet_at_a_time();
    let mut fleet = Fleet::new(&one, "sigterm");
    let table = fleet.build("cross-sync.json", "table.paracord");
    let mut obs = Observer::new(&fleet.name.clone(), &table);
    fleet.start(&table);
    fleet.wait_for(&mut obs, "stage 2", RUN_WATCHDOG, |o| o.fleet_stage() >= 2);
    drop(obs);
    fleet.terminate("exec-east");
    fleet.terminate("track-north");
    for role in ["exec-east", "track-north"] {
        let s = fleet.wait_exit(role, EXIT_WATCHDOG);
        if s.code() != Some(0) {
            fleet.fail(&format!("{role} exited with {s} on SIGTERM"));
        }
    }
    for role in ["exec.east", "track.north"] {
        if ipc::node_alive(&fleet.name, role) {
            fleet.fail(&format!("node {role} is still alive after its process exited"));
        }
    }
    let dead: Vec<(String, bool)> = fleet_nodes(&fleet.name).into_iter().filter(|n| !n.1).collect();
    if !dead.is_empty() {
        fleet.fail(&format!("dead nodes left after SIGTERM: {dead:?}"));
    }
    fleet.stop();
    fleet.wait_nodes_gone("after every process exited", false);
    // The same fleet name runs a whole demo afterwards.
    let (status, report) = fleet.demo("cross-sync.json", &[]);
    assert_arrived_as_planned(&fleet, status, &report);
}

// ---------------------------------------------------------------------------
// Roadmap fleets
// ---------------------------------------------------------------------------

#[test]
fn roadmap_fleet_arrives_as_planned_under_seeded_random_delays() {
    for seed in 1..3 {
        let one = harness::one_fleet_at_a_time();
        let mut fleet = Fleet::new(&one, &format!("bay{seed}"));
        let delays = random_delays(seed, &["west", "east"], 22);
        let mut extra: Vec<&str> = Vec::new();
        for d in &delays {
            extra.extend(["--delay", d.as_str()]);
        }
        let (status, report) = fleet.demo("bay-swap.json", &extra);
        if report["collisions"] != 0 || status.code() != Some(0) {
            fleet.fail(&format!("seed {seed}, delays {delays:?}:\n{report:#}"));
        }
        assert_arrived_as_planned(&fleet, status, &report);
        assert_eq!(names_of(&report), ["west", "east"]);
        assert!(report["min_clearance"].as_f64().unwrap() > 0.0, "{report:#}");
    }
}

#[test]
fn roadmap_fleet_with_a_stalled_tracker_holds_without_collision() {
    let one = harness::one_fleet_at_a_time();
    let mut fleet = Fleet::new(&one, "baystall");
    let (status, report) = fleet.demo("bay-swap.json", &["--stall", "east:5", "--deadline", "4"]);
    let robots = robots_of(&report);
    let ok = status.code() == Some(3)
        && report["outcome"] == "lost"
        && report["collisions"] == 0
        && robots.len() == 2
        && robots.iter().all(|r| {
            r["lost"] == true
                && if r["name"] == "east" {
                    r["silent"] == true && r["last_stage"] == 4
                } else {
                    r["silent"] == false && r["last_stage"] == 5
                }
        });
    if !ok {
        fleet.fail(&format!(
            "expected exit 3, east silent after stage 4, west held after stage 5, no collision; exit {status}:\n{report:#}"
        ));
    }
}

#[test]
fn roadmap_weight_change_mid_run_sends_the_other_robot_into_the_bay() {
    // bay-swap: with weights 1,1 east steps into the bay ([19, 22]); with
    // 1,10 west does ([22, 19]). The choice is made at stage 7.
    let one = harness::one_fleet_at_a_time();
    let mut fleet = Fleet::new(&one, "bayweights");
    let table = fleet.build("bay-swap.json", "table.paracord");
    assert_eq!(table.planned, [19, 22], "the fixture's plan with weights 1,1");
    let (s, arrived) = weights_change_mid_run(&mut fleet, &table, "1,10", 7);
    if s <= 7 && arrived != [Some(22), Some(19)] {
        fleet.fail(&format!(
            "with weights 1,10 from stage {s} west should yield: arrivals {arrived:?}"
        ));
    }
}

#[test]
fn roadmap_robot_that_starts_at_its_goal_steps_aside_and_achieves_its_planned_loss() {
    let one = harness::one_fleet_at_a_time();
    let mut fleet = Fleet::new(&one, "stepaside");
    let (status, report) = fleet.demo("step-aside.json", &[]);
    assert_arrived_as_planned(&fleet, status, &report);
    let r0 = &robots_of(&report)[0];
    // Home for good only after stage 7, though its loss (time away) is 4.
    if r0["planned_loss"] != 4 || r0["arrival_seconds"].as_f64().unwrap_or(0.0) < 6.0 * 0.25 {
        fleet.fail(&format!(
            "r0 should lose 4 stages and be home after stage 7:\n{report:#}"
        ));
    }
}

// ---------------------------------------------------------------------------
// A fleet of independent groups: one table per group
// ---------------------------------------------------------------------------

#[test]
fn a_late_robot_holds_only_the_robots_of_its_own_group() {
    // clusters: groups a0, a1 | b0, b1, b2 | c0, far apart, run on a table
    // set. b1's tracker is 1.8 s late on stage 2 (less than the 2 s its
    // executor lets it be silent): b0 and b2 wait for it at the boundary,
    // the robots of the other groups do not (with one table for the whole
    // fleet every robot would wait the 1.8 s).
    let one = harness::one_fleet_at_a_time();
    let mut fleet = Fleet::new(&one, "groups");
    let (status, report) = fleet.demo("../groups/clusters.json", &["--delay", "b1:2:1800"]);
    assert_arrived_as_planned(&fleet, status, &report);
    assert_eq!(names_of(&report), ["a0", "b0", "c0", "a1", "b1", "b2"]);
    let waited = |name: &str| {
        robots_of(&report)
            .iter()
            .find(|r| r["name"] == name)
            .and_then(|r| r["barrier_wait_seconds"].as_f64())
            .unwrap_or_else(|| fleet.fail(&format!("no barrier wait for {name}:\n{report:#}")))
    };
    for name in ["b0", "b2"] {
        if waited(name) < 1.2 {
            fleet.fail(&format!(
                "{name} shares b1's group and should have waited about 1.8 s for it:\n{report:#}"
            ));
        }
    }
    for name in ["a0", "a1", "c0"] {
        if waited(name) > 0.9 {
            fleet.fail(&format!(
                "{name} is not in b1's group and should not have waited for it:\n{report:#}"
            ));
        }
    }
}

#[test]
fn twenty_four_robots_in_twelve_groups_run_with_real_processes_and_arrive_as_planned() {
    // tests/data/groups/twelve-crossings.json: twelve copies of the bundled
    // crossing, 100 m apart, so 24 robots in 12 groups (more than one table
    // holds): 48 daemons and the publisher share the fleet-wide services.
    // Every robot arrives at its planned loss with no collision, each group
    // as the crossing alone ([r0 first, r1 waits] under equal weights).
    let one = harness::one_fleet_at_a_time();
    let mut fleet = Fleet::new(&one, "groups24");
    let (status, report) = fleet.demo("../groups/twelve-crossings.json", &[]);
    assert_arrived_as_planned(&fleet, status, &report);
    let robots = robots_of(&report);
    if robots.len() != 24 {
        fleet.fail(&format!("24 robots expected in the report:\n{report:#}"));
    }
    let alone: Vec<Value> = robots[..2].iter().map(|r| r["planned_loss"].clone()).collect();
    for pair in robots.chunks(2) {
        let got: Vec<Value> = pair.iter().map(|r| r["planned_loss"].clone()).collect();
        if got != alone {
            fleet.fail(&format!(
                "every group plans as the crossing alone ({alone:?}):\n{report:#}"
            ));
        }
    }
}

/// The planned losses of `report`'s robots, in its order.
fn planned_of(report: &Value) -> Vec<Value> {
    robots_of(report)
        .iter()
        .map(|r| r["planned_loss"].clone())
        .collect()
}

#[test]
fn a_delay_robust_coordinated_fleet_with_late_robots_holds_them_and_arrives_as_planned() {
    // The same grid in the delay-robust model (crossing-grid-robust.json,
    // whose robots are crossing-grid.json's), three trackers late by 0.7 to
    // 2 s on stages 1, 5 and 12: the robots of the component hold at the
    // barrier for them, none collides, and every robot arrives at its
    // planned loss.
    let read = |f: &str| -> Value {
        serde_json::from_str(&fs::read_to_string(fixture(f)).expect("fixture")).expect("json")
    };
    assert_eq!(
        read("../groups/crossing-grid-robust.json")["robots"],
        read("../groups/crossing-grid.json")["robots"],
        "the robust fixture's robots are the grid's"
    );
    let one = harness::one_fleet_at_a_time();
    let mut fleet = Fleet::new(&one, "coord12r");
    let (status, report) = fleet.demo(
        "../groups/crossing-grid-robust.json",
        &[
            "--delay",
            "h0:1:700",
            "--delay",
            "h2:5:1500",
            "--delay",
            "v3:12:2000",
        ],
    );
    assert_arrived_as_planned(&fleet, status, &report);
    if report["collision_model"] != "delay_robust" {
        fleet.fail(&format!("a delay-robust table expected:\n{report:#}"));
    }
    let held = robots_of(&report)
        .iter()
        .filter(|r| r["stages_held"].as_u64().unwrap_or(0) > 0)
        .count();
    if held == 0 {
        fleet.fail(&format!("the late robots held no one:\n{report:#}"));
    }
}

#[test]
fn a_coordinated_component_beside_an_exact_group_runs_from_one_table_set_and_arrives_as_planned() {
    // tests/data/groups/grid-and-crossing.json: the crossing grid (six east
    // lanes crossing six north lanes: one component of 12 robots, more
    // than an exact table holds, so one coordinated table of four groups of
    // 3 run as super-robots) and the bundled crossing 1000 m away (an exact
    // table), published as one table set: 28 daemons with real processes,
    // every robot at its planned loss, no collision; the plan is the one
    // `solve` selects for the scenario, the crossing's as alone.
    let one = harness::one_fleet_at_a_time();
    let mut fleet = Fleet::new(&one, "coordmix");
    let (status, report) = fleet.demo("../groups/grid-and-crossing.json", &[]);
    assert_arrived_as_planned(&fleet, status, &report);
    let names = names_of(&report);
    if names.len() != 14 {
        fleet.fail(&format!("14 robots expected in the report:\n{report:#}"));
    }
    let mixed = fixture("../groups/grid-and-crossing.json").display().to_string();
    let solved: Value =
        serde_json::from_str(&fleet.run_ok("solve", &["solve", &mixed, "--json"])).expect("json");
    let joint = solved["strategies"][0]["losses"]
        .as_array()
        .cloned()
        .unwrap_or_default();
    if planned_of(&report) != joint {
        fleet.fail(&format!(
            "planned losses are not solve's selected joint plan {joint:?}:\n{report:#}"
        ));
    }
    let crossing = fixture("../../../scenarios/crossing.json").display().to_string();
    let alone: Value =
        serde_json::from_str(&fleet.run_ok("solve", &["solve", &crossing, "--json"])).expect("json");
    let far: Vec<Value> = robots_of(&report)
        .iter()
        .filter(|r| r["name"].as_str().is_some_and(|n| n.ends_with("-far")))
        .map(|r| r["planned_loss"].clone())
        .collect();
    let selected = alone["selected"].as_u64().unwrap_or(0) as usize;
    let expected = alone["strategies"][selected]["losses"]
        .as_array()
        .cloned()
        .unwrap_or_default();
    if far != expected {
        fleet.fail(&format!(
            "the far crossing plans as alone ({expected:?}), got {far:?}:\n{report:#}"
        ));
    }
}

#[test]
fn a_weight_change_for_the_whole_fleet_reaches_each_group_as_its_robots_weights() {
    // clusters on its table set. With weights 1 for every robot, group a0, a1
    // lets a0 go first ([12, 14]); a weight of 10 for a1 (robot 3 of the
    // fleet) makes a0 yield ([14, 12]); who yields is decided at stage 5.
    // Group b0, b1, b2 has one strategy and c0 is alone: they arrive as planned.
    let one = harness::one_fleet_at_a_time();
    let mut fleet = Fleet::new(&one, "groupweights");
    let table = fleet.build("../groups/clusters.json", "clusters.set");
    assert_eq!(table.robots, ["a0", "b0", "c0", "a1", "b1", "b2"]);
    assert_eq!(
        table.planned,
        [12, 12, 8, 14, 12, 14],
        "the fixture's joint plan with weights 1"
    );
    let mut obs = Observer::new(&fleet.name.clone(), &table);
    // Every tracker 2 s late on stage 1: the change is made long before stage 5.
    fleet.start_with(&table, &["--delay", "1:2000"]);
    fleet.wait_for(&mut obs, "the first commands", RUN_WATCHDOG, |o| {
        (0..o.goal.len()).all(|r| !o.stage_commands(r).is_empty())
    });
    let k = set_weights(&mut fleet, "1,1,1,10,1,1");
    fleet.wait_for(
        &mut obs,
        "every robot at its goal",
        RUN_WATCHDOG,
        Observer::all_at_goal,
    );
    let switched = switch_stages(&fleet, &obs, &table);
    // c0 may be done before stage K; every robot still commanded then switches at K.
    if switched.iter().any(|s| s.is_some_and(|s| s != k)) {
        fleet.fail(&format!(
            "set-weights asked for stage {k}; first stage decided with the new weights, per robot: {switched:?}"
        ));
    }
    let arrived = obs.arrival_stages();
    drop(obs);
    fleet.stop();
    let want = if k <= 5 {
        [14, 12, 8, 12, 12, 14]
    } else {
        [12, 12, 8, 14, 12, 14]
    };
    if arrived != want.map(Some) {
        fleet.fail(&format!(
            "weights 1,1,1,10,1,1 from stage {k}: arrivals {arrived:?}, expected {want:?}"
        ));
    }
}
