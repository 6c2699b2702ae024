//! The report of a run of the executive: what each robot planned and
//! achieved, how close robots came (computed geometrically from the poses the
//! trackers reported, between reports too), collisions, and decision latency.

use schemars::JsonSchema;
use serde::Serialize;

use crate::fleet::ipc::{Command, PoseReport, Progress};
use crate::model::geometry::{self, Path, Pose, Shape};
use crate::table::TableMeta;

/// Overlap deeper than this (metres) counts as a collision in a run report.
pub const COLLISION_DEPTH: f64 = 1e-6;

/// Everything recorded during a run.
#[derive(Clone, Debug, Default)]
pub struct Recording {
    /// Progress reports, in arrival order.
    pub progress: Vec<Progress>,
    /// Pose telemetry, in arrival order.
    pub poses: Vec<PoseReport>,
    /// Commands sent by executors, in arrival order.
    pub commands: Vec<Command>,
    /// Wall-clock start of the run, ns since the Unix epoch.
    pub start_ns: u64,
    /// Wall-clock end of the run.
    pub end_ns: u64,
}

/// One robot's part of the report.
#[derive(Clone, Debug, Serialize, JsonSchema)]
pub struct RobotReport {
    /// Name.
    pub name: String,
    /// Loss of the strategy selected at the start, in stages.
    pub planned_loss: u32,
    /// Its loss as the run achieved it (the stage it reached its goal for good,
    /// on fixed paths), if it did reach it.
    pub achieved_loss: Option<u32>,
    /// Seconds from the start of the run to its arrival.
    pub arrival_seconds: Option<f64>,
    /// Stages it was commanded to halt before arriving (planned waits).
    pub stages_held: u32,
    /// Seconds it stood at stage boundaries waiting for the rest of the fleet.
    pub barrier_wait_seconds: f64,
    /// Last stage it reported finished.
    pub last_stage: u64,
    /// Last cell it reported.
    pub last_cell: u32,
    /// Its goal cell.
    pub goal_cell: u32,
    /// Last reported position `[x, y, theta]`.
    pub last_pose: [f64; 3],
    /// Whether it failed to arrive.
    pub lost: bool,
    /// Whether it went silent: it was commanded a stage it never reported on.
    pub silent: bool,
    /// The host it ran on (`demo --hosts`; absent on one host).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub host: Option<String>,
}

/// Percentiles of a latency in microseconds.
#[derive(Clone, Debug, Default, PartialEq, Serialize, serde::Deserialize, JsonSchema)]
#[schemars(rename = "LatencyUs")]
pub struct Latency {
    /// Decisions measured.
    pub count: usize,
    /// Median.
    pub p50_us: f64,
    /// 99th percentile.
    pub p99_us: f64,
    /// Largest.
    pub max_us: f64,
}

/// How a run ended (the `outcome` of a [`RunReport`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, JsonSchema)]
#[serde(rename_all = "lowercase")]
pub(crate) enum Outcome {
    /// Every robot arrived; exit code 0.
    Arrived,
    /// A robot did not arrive and nothing collided; exit code 3.
    Lost,
    /// Robots collided; exit code 1.
    Collision,
}

impl Outcome {
    /// The name in the report.
    pub(crate) fn as_str(self) -> &'static str {
        match self {
            Outcome::Arrived => "arrived",
            Outcome::Lost => "lost",
            Outcome::Collision => "collision",
        }
    }

    /// The exit code of `paracord demo`.
    pub(crate) fn exit_code(self) -> i32 {
        match self {
            Outcome::Arrived => 0,
            Outcome::Collision => 1,
            Outcome::Lost => 3,
        }
    }
}

/// The whole report of a run (what `paracord demo --json` prints).
#[derive(Clone, Debug, Serialize, JsonSchema)]
pub struct RunReport {
    /// Scenario name.
    pub scenario: String,
    /// Fleet name.
    pub fleet: String,
    /// What drove the robots: `simulated` (paracord's own trackers) or
    /// `ros2 (DDS domain N)` (`demo --ros`: ros-tracker and ros-sim over DDS).
    pub trackers: String,
    /// Collision model of the table.
    #[schemars(with = "crate::model::scenario::CollisionModel")]
    pub collision_model: String,
    /// Seconds per stage.
    pub dt: f64,
    /// Per robot.
    pub robots: Vec<RobotReport>,
    /// Smallest signed distance between any two robots over the run (metres; negative = overlap).
    pub min_clearance: f64,
    /// The pair at the smallest clearance.
    pub closest_pair: [String; 2],
    /// Separate episodes of overlap deeper than [`COLLISION_DEPTH`].
    pub collisions: u64,
    /// Decision latency: last progress report received → command sent (inside the executor).
    pub decision_latency: Latency,
    /// Stage boundary → command: from the sending of the report that completed
    /// a stage boundary (the last robot's) to each executor's command for the
    /// next stage, across processes (the first stage, which waits for start-up, excluded).
    pub boundary_latency: Latency,
    /// Wall-clock seconds of the run.
    pub wall_seconds: f64,
    /// `arrived`, `lost` or `collision`.
    #[schemars(with = "Outcome")]
    pub outcome: String,
    /// 0 arrived, 3 lost without collision, 1 collision.
    #[schemars(range(min = 0, max = 3))]
    pub exit_code: i32,
    /// The simulated hosts of `demo --hosts`, with what their bridges
    /// carried (absent on one host).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub hosts: Option<Vec<crate::fleet::hosts::HostReport>>,
}

struct Track {
    t: Vec<u64>,
    arc: Vec<f64>,
    pose: Vec<[f64; 3]>,
}

impl Track {
    fn pose_at(&self, t: u64) -> Pose {
        let k = self.t.partition_point(|x| *x <= t);
        let p = if k == 0 {
            self.pose[0]
        } else if k >= self.t.len() {
            self.pose[self.pose.len() - 1]
        } else {
            let (t0, t1) = (self.t[k - 1], self.t[k]);
            let (a, b) = (self.pose[k - 1], self.pose[k]);
            let u = if t1 == t0 {
                1.0
            } else {
                (t - t0) as f64 / (t1 - t0) as f64
            };
            [
                a[0] + (b[0] - a[0]) * u,
                a[1] + (b[1] - a[1]) * u,
                a[2] + (b[2] - a[2]) * u,
            ]
        };
        Pose {
            x: p[0],
            y: p[1],
            theta: p[2],
        }
    }

    fn arc_at(&self, t: u64) -> f64 {
        let k = self.t.partition_point(|x| *x <= t);
        if k == 0 {
            return self.arc[0];
        }
        if k >= self.t.len() {
            return self.arc[self.arc.len() - 1];
        }
        let (t0, t1) = (self.t[k - 1], self.t[k]);
        let (a0, a1) = (self.arc[k - 1], self.arc[k]);
        if t1 == t0 {
            return a1;
        }
        a0 + (a1 - a0) * ((t - t0) as f64 / (t1 - t0) as f64)
    }
}

/// Builds the report of a recorded run of the fleet described by `meta`
/// (robot i's goal cell `goals[i]`, its goal set `goal_sets[i]`: the cells
/// where it is home, `[goals[i]]` but for free motion), whose selected
/// strategy at the start had losses `planned`.
pub(crate) fn build(
    meta: &TableMeta,
    goals: &[u32],
    goal_sets: &[Vec<u32>],
    fleet: &str,
    planned: &[u32],
    rec: &Recording,
) -> RunReport {
    let n = meta.robots.len();
    let shapes: Vec<Option<Shape>> = meta.robots.iter().map(|r| r.shape.shape().ok()).collect();
    let paths: Vec<Option<Path>> = meta
        .robots
        .iter()
        .map(|r| Path::from_waypoints(&r.path.iter().map(|w| w.to_vec()).collect::<Vec<_>>()).ok())
        .collect();

    let mut robots = Vec::with_capacity(n);
    for (i, rm) in meta.robots.iter().enumerate() {
        let goal = goals.get(i).copied().unwrap_or(rm.cells - 1);
        let home = |c: u32| goal_sets.get(i).map_or(c == goal, |set| set.contains(&c));
        let mine: Vec<&Progress> = rec.progress.iter().filter(|p| p.robot as usize == i).collect();
        // Where the robot was at the end of every stage it reported (stage 0: the start).
        let mut at_end: std::collections::BTreeMap<u64, &Progress> = std::collections::BTreeMap::new();
        for p in mine
            .iter()
            .filter(|p| p.status == crate::fleet::ipc::progress_status::DONE)
        {
            at_end.insert(p.stage_done, p);
        }
        // At its goal for good from this stage on (on a roadmap a robot may
        // pass its goal, or leave it to make way, and come back).
        let home_from = match at_end.iter().next_back() {
            Some((_, p)) if home(p.cell) => Some(
                at_end
                    .iter()
                    .rev()
                    .find(|(_, p)| !home(p.cell))
                    .map_or(0, |(k, _)| k + 1),
            ),
            _ => None,
        };
        let arrival = home_from.and_then(|k| at_end.range(k..).next().map(|(_, p)| *p));
        // The loss as the table counts it: `arrival` is the final arrival
        // stage; `time_away` counts the stages that did not begin at the goal
        // and stay there (the same on fixed paths).
        let achieved = home_from.map(|k| match meta.loss {
            crate::model::scenario::LossConvention::Arrival => k as u32,
            crate::model::scenario::LossConvention::TimeAway => (1..=k)
                .filter(|s| {
                    !(at_end.get(&(s - 1)).is_some_and(|p| home(p.cell))
                        && at_end.get(s).is_some_and(|p| home(p.cell)))
                })
                .count() as u32,
        });
        let last = mine.iter().max_by_key(|p| (p.stage_done, p.sent_ns));
        let mut cmds: Vec<&Command> = rec.commands.iter().filter(|c| c.robot as usize == i).collect();
        cmds.sort_by_key(|c| c.stage);
        cmds.dedup_by_key(|c| c.stage);
        let arrived_stage = arrival.map(|p| p.stage_done).unwrap_or(u64::MAX);
        let stages_held = cmds
            .iter()
            .filter(|c| {
                c.kind == crate::fleet::ipc::command_kind::HALT
                    && c.stage <= arrived_stage
                    && !home(c.from_cell)
            })
            .count() as u32;
        // Waiting at a boundary: from our report of stage k to our command for k+1.
        let mut wait_ns = 0u64;
        for c in &cmds {
            if let Some(p) = mine
                .iter()
                .filter(|p| {
                    p.stage_done.checked_add(1) == Some(c.stage)
                        && p.status == crate::fleet::ipc::progress_status::DONE
                })
                .min_by_key(|p| p.sent_ns)
            {
                let waited = c.sent_ns.saturating_sub(p.sent_ns);
                if c.stage <= arrived_stage {
                    wait_ns += waited;
                }
            }
        }
        robots.push(RobotReport {
            name: rm.name.clone(),
            planned_loss: planned.get(i).copied().unwrap_or(0),
            achieved_loss: achieved,
            arrival_seconds: arrival.map(|p| p.sent_ns.saturating_sub(rec.start_ns) as f64 * 1e-9),
            stages_held,
            barrier_wait_seconds: wait_ns as f64 * 1e-9,
            last_stage: last.map(|p| p.stage_done).unwrap_or(0),
            last_cell: last.map(|p| p.cell).unwrap_or(0),
            goal_cell: goal,
            last_pose: last.map(|p| [p.x, p.y, p.theta]).unwrap_or([0.0; 3]),
            lost: arrival.is_none(),
            // Silent: it was given a stage it never reported on.
            silent: arrival.is_none() && {
                let done = last.map(|p| p.stage_done).unwrap_or(0);
                cmds.iter().any(|c| c.stage > done)
            },
            host: None,
        });
    }

    // Clearance: every robot's arc length over time, from its pose and
    // progress reports, interpolated between reports. A robot that reported
    // nothing has no track: it never left its start (the barrier holds the
    // others there too), but where that is on a roadmap the table's metadata
    // does not say, so its pairs are not measured, and the report says so.
    let mut tracks: Vec<Track> = Vec::with_capacity(n);
    let mut silent_robots = Vec::new();
    for i in 0..n {
        let mut pts: Vec<(u64, f64, [f64; 3])> = rec
            .poses
            .iter()
            .filter(|p| p.robot as usize == i)
            .map(|p| (p.t_ns, p.arc, [p.x, p.y, p.theta]))
            .chain(
                rec.progress
                    .iter()
                    .filter(|p| p.robot as usize == i)
                    .map(|p| (p.sent_ns, p.arc, [p.x, p.y, p.theta])),
            )
            .collect();
        pts.sort_by_key(|p| p.0);
        if pts.is_empty() {
            silent_robots.push(meta.robots[i].name.clone());
        }
        tracks.push(Track {
            t: pts.iter().map(|p| p.0).collect(),
            arc: pts.iter().map(|p| p.1).collect(),
            pose: pts.iter().map(|p| p.2).collect(),
        });
    }
    if !silent_robots.is_empty() {
        eprintln!(
            "paracord demo: no pose or progress report from {}; the clearance to {} is not measured",
            silent_robots.join(", "),
            if silent_robots.len() == 1 { "it" } else { "them" }
        );
    }
    let mut times: Vec<u64> = tracks.iter().flat_map(|t| t.t.iter().copied()).collect();
    let (lo, hi) = (
        times.iter().copied().min().unwrap_or(rec.start_ns),
        times.iter().copied().max().unwrap_or(rec.start_ns),
    );
    let step = 2_000_000u64; // 2 ms between reports
    let mut t = lo;
    while t < hi && times.len() < 4_000_000 {
        times.push(t);
        t += step;
    }
    times.sort_unstable();
    times.dedup();

    let mut min_clearance = f64::INFINITY;
    let mut closest = [String::new(), String::new()];
    let mut collisions = 0u64;
    for a in 0..n {
        for b in a + 1..n {
            let (Some(sa), Some(sb)) = (&shapes[a], &shapes[b]) else {
                continue;
            };
            if tracks[a].t.is_empty() || tracks[b].t.is_empty() {
                continue; // said above
            }
            // Fixed paths: the arc length, interpolated, placed on the path;
            // roadmaps: the reported poses, interpolated between reports.
            let at = |k: usize, t: u64| match &paths[k] {
                Some(p) => p.pose_at(tracks[k].arc_at(t)),
                None => tracks[k].pose_at(t),
            };
            let mut inside = false;
            let (mut unknown, mut unknown_episodes) = (0usize, 0u64);
            for &t in &times {
                let d = geometry::signed_distance(sa, &at(a, t), sb, &at(b, t));
                // A distance that cannot be computed (a non-finite pose or arc
                // length was reported) cannot show the robots clear: it counts
                // as overlap, and is reported below.
                let now_inside = d.is_nan() || d < -COLLISION_DEPTH;
                if d.is_nan() {
                    unknown += 1;
                    unknown_episodes += (!inside) as u64;
                } else if d < min_clearance {
                    min_clearance = d;
                    closest = [meta.robots[a].name.clone(), meta.robots[b].name.clone()];
                }
                if now_inside && !inside {
                    collisions += 1;
                }
                inside = now_inside;
            }
            if unknown > 0 {
                eprintln!(
                    "paracord demo: the clearance of {} and {} is unknown at {unknown} of {} instants (a \
                     non-finite pose was reported); counted as overlap ({unknown_episodes} collision \
                     episode(s))",
                    meta.robots[a].name,
                    meta.robots[b].name,
                    times.len()
                );
            }
        }
    }

    let lat: Vec<u64> = {
        let mut seen = std::collections::BTreeMap::new();
        for c in &rec.commands {
            if c.kind != crate::fleet::ipc::command_kind::HALT_NOW {
                seen.entry((c.robot, c.stage)).or_insert(c.decision_ns);
            }
        }
        seen.into_values().collect()
    };
    let decision_latency = latency_of(lat);

    // Boundary k is complete when the last robot has reported finishing stage k.
    let mut boundary: Vec<u64> = Vec::new();
    {
        let mut first_done: std::collections::BTreeMap<(u32, u64), u64> = std::collections::BTreeMap::new();
        for p in &rec.progress {
            let e = first_done.entry((p.robot, p.stage_done)).or_insert(p.sent_ns);
            *e = (*e).min(p.sent_ns);
        }
        let mut seen = std::collections::BTreeSet::new();
        for c in &rec.commands {
            if c.kind == crate::fleet::ipc::command_kind::HALT_NOW
                || c.stage < 2
                || !seen.insert((c.robot, c.stage))
            {
                continue;
            }
            let k = c.stage - 1;
            let done: Option<u64> = (0..n as u32)
                .map(|r| first_done.get(&(r, k)).copied())
                .try_fold(0u64, |acc, t| t.map(|t| acc.max(t)));
            if let Some(t) = done {
                boundary.push(c.sent_ns.saturating_sub(t));
            }
        }
    }
    let boundary_latency = latency_of(boundary);

    let any_lost = robots.iter().any(|r| r.lost);
    let outcome = if collisions > 0 {
        Outcome::Collision
    } else if any_lost {
        Outcome::Lost
    } else {
        Outcome::Arrived
    };
    RunReport {
        scenario: meta.scenario.clone(),
        fleet: fleet.to_string(),
        trackers: "simulated".to_string(),
        collision_model: meta.collision_model.as_str().to_string(),
        dt: meta.dt,
        robots,
        min_clearance: if min_clearance.is_finite() {
            min_clearance
        } else {
            0.0
        },
        closest_pair: closest,
        collisions,
        decision_latency,
        boundary_latency,
        wall_seconds: rec.end_ns.saturating_sub(rec.start_ns) as f64 * 1e-9,
        outcome: outcome.as_str().to_string(),
        exit_code: outcome.exit_code(),
        hosts: None,
    }
}

/// Percentiles of nanosecond samples, in microseconds.
pub(crate) fn latency_of(mut ns: Vec<u64>) -> Latency {
    ns.sort_unstable();
    let pct = |q: f64| -> f64 {
        if ns.is_empty() {
            return 0.0;
        }
        let k = ((q * ns.len() as f64).ceil() as usize).clamp(1, ns.len()) - 1;
        ns[k] as f64 / 1e3
    };
    Latency {
        count: ns.len(),
        p50_us: pct(0.50),
        p99_us: pct(0.99),
        max_us: ns.last().map(|x| *x as f64 / 1e3).unwrap_or(0.0),
    }
}

impl RunReport {
    /// A short table for people.
    pub(crate) fn to_text(&self) -> String {
        use std::fmt::Write;
        let mut s = String::new();
        let _ = writeln!(
            s,
            "paracord demo: scenario {}, {} robots, {}, dt {} s, fleet {}",
            self.scenario,
            self.robots.len(),
            self.collision_model,
            self.dt,
            self.fleet
        );
        if self.trackers != "simulated" {
            let _ = writeln!(s, "  trackers: {}", self.trackers);
        }
        let _ = writeln!(
            s,
            "  {:<10} {:>8} {:>9} {:>9} {:>6} {:>10}  status",
            "robot", "planned", "achieved", "arrival", "held", "waited"
        );
        for r in &self.robots {
            let status = if r.lost && r.silent {
                format!(
                    "SILENT since stage {} at cell {}/{} ({:.2}, {:.2})",
                    r.last_stage, r.last_cell, r.goal_cell, r.last_pose[0], r.last_pose[1]
                )
            } else if r.lost {
                format!(
                    "HELD at cell {}/{} after stage {} ({:.2}, {:.2})",
                    r.last_cell, r.goal_cell, r.last_stage, r.last_pose[0], r.last_pose[1]
                )
            } else {
                "arrived".to_string()
            };
            let _ = writeln!(
                s,
                "  {:<10} {:>8} {:>9} {:>8} {:>6} {:>9.2}s  {}",
                r.name,
                r.planned_loss,
                r.achieved_loss
                    .map(|x| x.to_string())
                    .unwrap_or_else(|| "-".into()),
                r.arrival_seconds
                    .map(|x| format!("{x:.1}s"))
                    .unwrap_or_else(|| "-".into()),
                r.stages_held,
                r.barrier_wait_seconds,
                status
            );
        }
        let _ = writeln!(
            s,
            "  closest approach {:.3} m ({} and {}), collisions: {}",
            self.min_clearance, self.closest_pair[0], self.closest_pair[1], self.collisions
        );
        let _ = writeln!(
            s,
            "  decision latency (progress received -> command sent): p50 {:.0} us, p99 {:.0} us, max {:.0} us over {} decisions",
            self.decision_latency.p50_us,
            self.decision_latency.p99_us,
            self.decision_latency.max_us,
            self.decision_latency.count
        );
        let _ = writeln!(
            s,
            "  stage boundary (last report sent) -> command sent: p50 {:.0} us, p99 {:.0} us, max {:.0} us",
            self.boundary_latency.p50_us, self.boundary_latency.p99_us, self.boundary_latency.max_us
        );
        for h in self.hosts.iter().flatten() {
            let _ = writeln!(
                s,
                "  host {} ({}): bridge sent {} messages, received {} ({} repeats and {} while cut dropped); \
                 others' progress sent -> published here p50 {:.0} us, p99 {:.0} us",
                h.name,
                h.robots.join(", "),
                h.sent.total(),
                h.received.total(),
                h.dropped.repeats,
                h.dropped.cut,
                h.progress_latency.p50_us,
                h.progress_latency.p99_us
            );
        }
        let _ = writeln!(
            s,
            "  result: {} in {:.1} s (exit {})",
            match self.outcome.as_str() {
                "arrived" => "every robot arrived",
                "lost" => "a robot did not arrive; nothing collided",
                _ => "COLLISION",
            },
            self.wall_seconds,
            self.exit_code
        );
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fleet::ipc::progress_status;
    use crate::fleet::stage::tests::table_bytes;
    use crate::table::TableView;

    const MS: u64 = 1_000_000;
    const T0: u64 = 1_000_000_000;

    /// cross-sync: east along y = 0 and north along x = 0, 2.4 m each
    /// (cells 0..=8), both discs of radius 0.3; they meet at the origin.
    fn meta() -> TableMeta {
        let bytes = table_bytes("tests/data/fleet/cross-sync.json");
        TableView::parse(&bytes).expect("table").meta().clone()
    }

    fn done(robot: u32, stage: u64, cell: u32, arc: f64, ms: u64) -> Progress {
        Progress {
            stage_done: stage,
            robot,
            cell,
            prev_cell: cell.saturating_sub(1),
            status: progress_status::DONE,
            arc,
            sent_ns: T0 + ms * MS,
            ..Progress::default()
        }
    }

    fn pose(robot: u32, arc: f64, ms: u64) -> PoseReport {
        PoseReport {
            robot,
            arc,
            t_ns: T0 + ms * MS,
            ..PoseReport::default()
        }
    }

    /// Both robots cross in 1.6 s, north starting after `north_waits_ms`.
    fn run(north_waits_ms: u64) -> Recording {
        let w = north_waits_ms;
        Recording {
            progress: vec![
                done(0, 0, 0, 0.0, 0),
                done(1, 0, 0, 0.0, 0),
                done(0, 8, 8, 2.4, 1600),
                done(1, 0, 0, 0.0, w),
                done(1, 8, 8, 2.4, w + 1600),
            ],
            poses: Vec::new(),
            commands: Vec::new(),
            start_ns: T0,
            end_ns: T0 + (w + 1600) * MS,
        }
    }

    fn report(rec: &Recording) -> RunReport {
        build(&meta(), &[8, 8], &[vec![8], vec![8]], "unit", &[8, 8], rec)
    }

    #[test]
    fn robots_that_meet_are_a_collision_with_exit_code_1() {
        let r = report(&run(0));
        // Both at the origin at 0.8 s: centres together, overlap 0.6 m.
        assert_eq!(
            (r.collisions, r.outcome.as_str(), r.exit_code),
            (1, "collision", 1)
        );
        assert!((r.min_clearance + 0.6).abs() < 1e-9, "{}", r.min_clearance);
        assert_eq!(r.closest_pair, ["east".to_string(), "north".to_string()]);
    }

    #[test]
    fn robots_that_pass_in_turn_arrive_without_collision() {
        // North starts 1.2 s after east, when east is 0.6 m past the origin.
        let r = report(&run(1200));
        assert_eq!((r.collisions, r.outcome.as_str(), r.exit_code), (0, "arrived", 0));
        assert!(r.min_clearance >= -1e-9, "{}", r.min_clearance);
    }

    #[test]
    fn a_non_finite_pose_is_not_skipped_but_counted_as_overlap() {
        let mut rec = run(1200);
        rec.poses.push(pose(1, f64::NAN, 700));
        let r = report(&rec);
        assert!(r.collisions >= 1, "{r:?}");
        assert_eq!((r.outcome.as_str(), r.exit_code), ("collision", 1));
        // The distances that could be computed still give the clearance.
        assert!(r.min_clearance >= -1e-9, "{}", r.min_clearance);
    }

    #[test]
    fn a_robot_that_never_reported_is_lost_and_not_measured() {
        let mut rec = run(0);
        rec.progress.retain(|p| p.robot == 0);
        let r = report(&rec);
        assert_eq!((r.collisions, r.outcome.as_str(), r.exit_code), (0, "lost", 3));
        assert!(r.robots[1].lost && !r.robots[0].lost, "{r:?}");
    }
}
