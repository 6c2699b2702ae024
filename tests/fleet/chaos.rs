//! kill -9 of any process, with real processes over real iceoryx2 shared
//! memory (docs/reference.md, "publish, exec, track-sim"): a fleet at short
//! dt has a random one of its processes (the publisher, an executor, a
//! tracker) SIGKILLed at a random moment and started again after a random
//! delay, as a supervisor would. Every run must end with every robot at its
//! goal at the stage planned, no two robots closer than touching (recomputed
//! here from the pose telemetry and progress reports), and after
//! `paracord stop` no node, service or state file of the fleet left.
//!
//! `chaos_runs_end_home_without_collision` runs 10 seeded runs;
//! `many_chaos_runs_end_home_without_collision` runs 300 (`--ignored`,
//! about 25 minutes). `PARACORD_CHAOS_SEED=S` starts the seeds at S and
//! `PARACORD_CHAOS_RUNS=N` makes it N runs (to replay one: the seed in its
//! failure message, N = 1).
//!
//! The fixture is `tests/data/fleet/three-robust.json` (three discs of
//! radius 0.3 crossing, delay_robust, dt 0.15 s, 18 stages selected).

use crate::support::fleet;
use crate::support::harness;
use crate::support::rng;

use std::time::{Duration, Instant};

use fleet::*;
use harness::{state_files, FleetLock};
use iceoryx2::prelude::*;
use paracord::fleet::ipc::{self, PoseReport, Receiver};
use paracord::fleet::journal::STATE_DIR;
type Rng = rng::SplitMix<0x0063_6861_6f73>;

/// Sum of two robots' radii in the fixture.
const RADII: f64 = 0.6;
/// Overlap deeper than this is a collision (docs/design.md, "Collision models").
const TOUCHING: f64 = 1e-7;

/// Every robot's track, `(t, x, y)` with t in seconds since the Unix
/// epoch, from its pose telemetry and its progress reports.
struct Poses {
    rx: Vec<Receiver<PoseReport>>,
    tracks: Vec<Vec<(f64, f64, f64)>>,
    _node: Node<ipc::Svc>,
}

impl Poses {
    fn new(fleet: &str, table: &Table) -> Poses {
        let name = format!("paracord.{fleet}.poses");
        let node = NodeBuilder::new()
            .name(&NodeName::new(&name).expect("node name"))
            .config(&ipc::config())
            .signal_handling_mode(SignalHandlingMode::Disabled)
            .create::<ipc::Svc>()
            .expect("creating the pose recorder's node");
        let rx = table
            .robots
            .iter()
            .map(|r| {
                Receiver::new(ipc::pose_service(&node, fleet, r).expect("pose service"), "pose")
                    .expect("pose")
            })
            .collect();
        Poses {
            rx,
            tracks: vec![Vec::new(); table.robots.len()],
            _node: node,
        }
    }

    fn pump(&mut self) {
        for (rx, track) in self.rx.iter().zip(&mut self.tracks) {
            rx.drain(|p| track.push((p.t_ns as f64 * 1e-9, p.x, p.y)))
                .expect("receiving poses");
        }
    }

    /// Tracks with the progress reports' poses merged in, in time order.
    fn tracks(&self, obs: &Observer) -> Vec<Vec<(f64, f64, f64)>> {
        let mut out = self.tracks.clone();
        for p in &obs.progress_seen {
            if let Some(t) = out.get_mut(p.robot as usize) {
                t.push((p.sent_ns as f64 * 1e-9, p.x, p.y));
            }
        }
        for t in &mut out {
            t.sort_by(|a, b| a.0.total_cmp(&b.0));
        }
        out
    }
}

/// Polls until `cond` holds, recording poses; fails after `limit`.
fn wait(
    fleet: &mut Fleet,
    obs: &mut Observer,
    poses: &mut Poses,
    what: &str,
    limit: Duration,
    cond: impl Fn(&Observer) -> bool,
) {
    fleet.wait_for_pumping(obs, || poses.pump(), what, limit, cond);
}

/// One seeded run: which process was killed, when, for how long.
fn chaos_run(one: &FleetLock, seed: u64) -> String {
    let mut rng = Rng::new(seed);
    let mut fleet = Fleet::new(one, "chaos");
    let table = fleet.build("three-robust.json", "table.paracord");
    let mut obs = Observer::new(&fleet.name.clone(), &table);
    let mut poses = Poses::new(&fleet.name.clone(), &table);
    let mut roles = vec!["publisher".to_string()];
    for r in &table.robots {
        roles.push(format!("exec-{r}"));
        roles.push(format!("track-{r}"));
    }
    let victim = roles[rng.below(roles.len())].clone();
    let kill_at = Duration::from_secs_f64(rng.range(0.1, 2.5));
    let down = Duration::from_secs_f64(rng.range(0.0, 0.8));
    let what = format!(
        "seed {seed}: {victim} killed {:.2} s after the start, restarted {:.2} s later",
        kill_at.as_secs_f64(),
        down.as_secs_f64()
    );
    fleet.start(&table);
    let started = Instant::now();
    wait(
        &mut fleet,
        &mut obs,
        &mut poses,
        "the kill moment",
        RUN_WATCHDOG,
        |_| started.elapsed() >= kill_at,
    );
    let stage = obs.fleet_stage();
    fleet.kill(&victim);
    let killed = Instant::now();
    wait(
        &mut fleet,
        &mut obs,
        &mut poses,
        "the restart moment",
        RUN_WATCHDOG,
        |_| killed.elapsed() >= down,
    );
    fleet.restart(&victim);
    wait(
        &mut fleet,
        &mut obs,
        &mut poses,
        &format!("every robot at its goal ({what})"),
        RUN_WATCHDOG,
        Observer::all_at_goal,
    );
    let arrived = obs.arrival_stages();
    let planned: Vec<Option<u32>> = table.planned.iter().map(|&l| Some(l)).collect();
    if arrived != planned {
        fleet.fail(&format!(
            "{what}: arrived at stages {arrived:?}, planned {planned:?}"
        ));
    }
    let tracks = poses.tracks(&obs);
    let mut closest = f64::INFINITY;
    for a in 0..tracks.len() {
        if tracks[a].is_empty() {
            fleet.fail(&format!("{what}: no pose of {} was recorded", table.robots[a]));
        }
        for b in a + 1..tracks.len() {
            let (min, episodes) = disc_clearance(&tracks[a], &tracks[b], RADII, TOUCHING);
            closest = closest.min(min);
            if episodes > 0 {
                fleet.fail(&format!(
                    "{what}: {} and {} overlap {:.4} m deep ({episodes} episode(s))",
                    table.robots[a], table.robots[b], -min
                ));
            }
        }
    }
    drop(obs);
    drop(poses);
    fleet.stop();
    fleet.wait_nodes_gone(&format!("{what}: after `paracord stop`"), false);
    let left = state_files(&fleet.name);
    if !left.is_empty() {
        fleet.fail(&format!("{what}: state files left under {STATE_DIR}: {left:?}"));
    }
    format!("{what} (fleet at stage {stage}): home as planned, closest approach {closest:.4} m")
}

fn chaos_runs(runs: u64) {
    let env = |name: &str| std::env::var(name).ok().and_then(|s| s.parse::<u64>().ok());
    let base = env("PARACORD_CHAOS_SEED").unwrap_or(1);
    let runs = env("PARACORD_CHAOS_RUNS").unwrap_or(runs);
    let mut by_victim = std::collections::BTreeMap::<String, u64>::new();
    for seed in base..base + runs {
        // One fleet at a time, and a fresh leftover check after every run.
        let one = harness::one_fleet_at_a_time();
        let line = chaos_run(&one, seed);
        eprintln!("{line}");
        let victim = line
            .split(": ")
            .nth(1)
            .and_then(|s| s.split(' ').next())
            .unwrap_or("?");
        let kind = victim.split('-').next().unwrap_or("?").to_string();
        *by_victim.entry(kind).or_default() += 1;
    }
    eprintln!("{runs} chaos runs, every one home as planned without collision; killed: {by_victim:?}");
}

#[test]
fn chaos_runs_end_home_without_collision() {
    chaos_runs(10);
}

#[test]
#[ignore = "chaos soak: 300 runs, about 25 minutes; run with --ignored"]
fn many_chaos_runs_end_home_without_collision() {
    chaos_runs(300);
}

/// The publisher is killed after it relayed a weight change, and started
/// again; then an executor is killed and started again, so the only place
/// it can learn the change from is the restarted publisher's control
/// history (set-weights has exited, the first publisher is dead). Both
/// executors must switch at the stage asked for, and the robots arrive at
/// the stages the new weights give. The fleet is held at stage 1 by a late
/// stage on every tracker while this happens, so the change is in the
/// future for everyone, whatever the machine's speed.
#[test]
fn a_restarted_publisher_gives_a_restarted_executor_the_weight_change_it_relayed() {
    let one = harness::one_fleet_at_a_time();
    let mut fleet = Fleet::new(&one, "pubkill");
    let table = fleet.build("cross-weights.json", "table.paracord");
    let mut obs = Observer::new(&fleet.name.clone(), &table);
    fleet.start_with(&table, &["--delay", "1:6000"]);
    fleet.wait_for(&mut obs, "the first commands", RUN_WATCHDOG, |o| {
        (0..o.goal.len()).all(|r| !o.stage_commands(r).is_empty())
    });
    let f = fleet.name.clone();
    fleet.run_ok(
        "set-weights",
        &["set-weights", "--fleet", &f, "1,10", "--at-stage", "9"],
    );
    fleet.kill("publisher");
    fleet.restart("publisher");
    fleet.wait_for(&mut obs, "the publisher back", RUN_WATCHDOG, |_| {
        ipc::node_alive(&f, "publisher")
    });
    fleet.kill("exec-north");
    fleet.restart("exec-north");
    fleet.wait_for(
        &mut obs,
        "every robot at its goal",
        RUN_WATCHDOG,
        Observer::all_at_goal,
    );
    let log = std::fs::read_to_string(fleet.log_path("publisher")).unwrap_or_default();
    if !log.contains("1 weight change(s) to serve again") {
        fleet.fail("the restarted publisher did not say it serves the weight change again");
    }
    // cross-weights: [14, 17] with 1,1; [17, 14] with 1,10 from stage 9.
    let arrived = obs.arrival_stages();
    if arrived != [Some(17), Some(14)] {
        fleet.fail(&format!(
            "arrived at stages {arrived:?}; with 1,10 from stage 9, [17, 14]"
        ));
    }
    let switched: Vec<Option<u64>> = (0..table.robots.len())
        .map(|r| {
            obs.stage_commands(r)
                .iter()
                .find(|c| c.weights_seq != 0)
                .map(|c| c.stage)
        })
        .collect();
    if switched != [Some(9), Some(9)] {
        fleet.fail(&format!(
            "first stage decided with the new weights, per robot: {switched:?}; asked for 9"
        ));
    }
    drop(obs);
    fleet.stop();
    fleet.wait_nodes_gone("after every process exited", false);
    let left = state_files(&fleet.name);
    if !left.is_empty() {
        fleet.fail(&format!("state files left under {STATE_DIR}: {left:?}"));
    }
}

/// The publisher is killed mid-run and not started again: the executors
/// keep the table sample they hold and the fleet arrives as planned; the
/// dead publisher's resources are removed by the fleet's live processes,
/// and `paracord stop` removes the journal it left.
#[test]
fn a_fleet_whose_publisher_is_killed_and_never_restarted_arrives_as_planned() {
    let one = harness::one_fleet_at_a_time();
    let mut fleet = Fleet::new(&one, "pubgone");
    let table = fleet.build("three-robust.json", "table.paracord");
    let mut obs = Observer::new(&fleet.name.clone(), &table);
    fleet.start(&table);
    fleet.wait_for(&mut obs, "stage 3", RUN_WATCHDOG, |o| o.fleet_stage() >= 3);
    fleet.kill("publisher");
    // Watching the fleet meanwhile (the observer must keep draining).
    let name = fleet.name.clone();
    fleet.wait_for(
        &mut obs,
        "the dead publisher's node removed",
        RUN_WATCHDOG,
        |_| fleet_nodes(&name).iter().all(|(_, alive)| *alive),
    );
    if state_files(&fleet.name).is_empty() {
        fleet.fail("the killed publisher left no journal (nothing for a restarted one to take over)");
    }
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
    let left = state_files(&fleet.name);
    if !left.is_empty() {
        fleet.fail(&format!(
            "state files left under {STATE_DIR} after stop: {left:?}"
        ));
    }
}
