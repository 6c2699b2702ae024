//! A simulated ROS 2 robot (`paracord ros-sim`), for demos and tests: it
//! reads its goal and hold topics, drives straight to the newest goal at
//! its speed while hold is false, stops at once when hold is true, and
//! publishes odometry. It knows nothing of paracord's shared memory; it
//! stands for a robot's own stack.
//!
//! [`SimRobot`] is the motion, pure; [`run`] is the process (feature `ros2`).

use std::net::IpAddr;
use std::path::PathBuf;

/// The simulated robot's motion.
#[derive(Clone, Debug, PartialEq)]
pub struct SimRobot {
    /// `[x, y, theta]`.
    pub pose: [f64; 3],
    /// Metres per second.
    pub speed: f64,
    /// Whether it must hold (true until told otherwise).
    pub hold: bool,
    /// The newest goal.
    pub goal: Option<[f64; 3]>,
}

impl SimRobot {
    /// A robot standing at `pose`, holding.
    pub fn new(pose: [f64; 3], speed: f64) -> SimRobot {
        SimRobot {
            pose,
            speed,
            hold: true,
            goal: None,
        }
    }

    /// Moves for `dt` seconds.
    pub fn step(&mut self, dt: f64) {
        let Some(goal) = self.goal.filter(|_| !self.hold) else {
            return;
        };
        let (dx, dy) = (goal[0] - self.pose[0], goal[1] - self.pose[1]);
        let dist = dx.hypot(dy);
        let reach = self.speed * dt.max(0.0);
        if dist <= reach {
            self.pose = goal;
        } else {
            self.pose[0] += dx / dist * reach;
            self.pose[1] += dy / dist * reach;
            self.pose[2] = dy.atan2(dx);
        }
    }
}

/// How `paracord ros-sim` is started.
#[derive(Clone, Debug)]
pub struct SimOptions {
    /// The table file the robot's start and speed come from.
    pub table: PathBuf,
    /// Robot name.
    pub robot: String,
    /// Topic namespace.
    pub namespace: String,
    /// Frame of the odometry.
    pub frame: String,
    /// Odometry messages per second.
    pub rate: f64,
    /// DDS domain.
    pub domain: u16,
    /// Local addresses DDS may use (none: all).
    pub networks: Vec<IpAddr>,
    /// Start here instead of the robot's start cell.
    pub start: Option<[f64; 3]>,
}

/// The robot's start pose and speed, from a table file.
pub fn start_of(table: &crate::table::TableBuf, robot: &str) -> Result<([f64; 3], f64), super::RosError> {
    let view = table.view();
    let meta = view.meta();
    let me = super::robot_index(meta, robot)?;
    let start = view.roadmaps().and_then(|g| g.get(me)).map_or(0, |g| g.start);
    Ok((view.pose(me, start), meta.robots[me].speed))
}

/// Runs the simulated robot until SIGINT or SIGTERM.
#[cfg(feature = "ros2")]
pub fn run(opts: &SimOptions) -> Result<(), super::RosError> {
    use std::time::{Duration, Instant};

    use ros2_client::dds::rustdds::mio1::{Events, Interest, Poll, Token};

    use super::dds::{self, types, DdsOptions, RosNode, TopicQos};
    use super::msg::{self, Header, Odometry, PoseStamped, PoseWithCovariance, Time};
    use super::{topic_name, RosError};

    let say = |m: std::fmt::Arguments<'_>| eprintln!("paracord ros-sim {}: {m}", opts.robot);
    let table = crate::table::TableBuf::load(&opts.table)?;
    let (start, speed) = start_of(&table, &opts.robot)?;
    drop(table);
    let mut robot = SimRobot::new(opts.start.unwrap_or(start), speed);
    // Installs the SIGINT/SIGTERM handler (reading it also clears it).
    let _ = iceoryx2_bb_posix::signal::SignalHandler::termination_requested();

    let mut node = RosNode::new(
        &format!(
            "paracord_sim_{}",
            super::default_namespace(&opts.robot).trim_start_matches('/')
        ),
        &DdsOptions {
            domain: opts.domain,
            networks: opts.networks.clone(),
        },
    )?;
    let goal_topic = topic_name(&opts.namespace, "paracord/goal");
    let hold_topic = topic_name(&opts.namespace, "paracord/hold");
    let odom_topic = topic_name(&opts.namespace, "odom");
    let mut goals = node.subscription::<PoseStamped>(&goal_topic, types::POSE_STAMPED, TopicQos::Latest)?;
    let mut holds = node.subscription::<msg::Bool>(&hold_topic, types::BOOL, TopicQos::Latest)?;
    let odom = node.publisher::<Odometry>(&odom_topic, types::ODOMETRY, TopicQos::Stream)?;

    let rt = |e: std::io::Error| RosError::Runtime(format!("waiting for DDS data: {e}"));
    let mut poll = Poll::new().map_err(rt)?;
    poll.registry()
        .register(&mut goals, Token(0), Interest::READABLE)
        .map_err(rt)?;
    poll.registry()
        .register(&mut holds, Token(1), Interest::READABLE)
        .map_err(rt)?;
    let mut events = Events::with_capacity(16);
    let period = Duration::from_secs_f64(1.0 / opts.rate);
    let mut next = Instant::now();
    let mut last = Instant::now();
    say(format_args!(
        "at ({:.3}, {:.3}), {speed} m/s, odometry on {odom_topic} at {} Hz; reading {goal_topic} and {hold_topic}",
        robot.pose[0], robot.pose[1], opts.rate
    ));
    loop {
        if iceoryx2_bb_posix::signal::SignalHandler::termination_requested() {
            say(format_args!("signal received; exiting"));
            return Ok(());
        }
        let now = Instant::now();
        if now >= next {
            robot.step((now - last).as_secs_f64());
            last = now;
            next += period;
            if next < now {
                next = now + period;
            }
            let stamp = Time::from_unix_ns(crate::fleet::ipc::now_ns());
            let sample = Odometry {
                header: Header {
                    stamp,
                    frame_id: opts.frame.clone(),
                },
                child_frame_id: "base_link".into(),
                pose: PoseWithCovariance {
                    pose: msg::Pose::planar(robot.pose[0], robot.pose[1], robot.pose[2]),
                    ..Default::default()
                },
                ..Default::default()
            };
            dds::publish(&odom, &odom_topic, sample)?;
        }
        let wait = next.saturating_duration_since(Instant::now());
        match poll.poll(&mut events, Some(wait)) {
            Ok(()) => {}
            Err(e) if e.kind() == std::io::ErrorKind::Interrupted => continue,
            Err(e) => return Err(rt(e)),
        }
        // Hold first: a goal and a hold that arrive together are acted on as
        // the tracker sent them (it lifts hold only after the goal).
        while let Some((h, _)) = holds.take().map_err(|e| RosError::Dds {
            what: format!("reading {hold_topic}"),
            problem: format!("{e:?}"),
        })? {
            if h.data != robot.hold {
                say(format_args!("hold {}", h.data));
            }
            // Move up to now under the old hold before switching.
            let now = Instant::now();
            robot.step((now - last).as_secs_f64());
            last = now;
            robot.hold = h.data;
        }
        while let Some((g, _)) = goals.take().map_err(|e| RosError::Dds {
            what: format!("reading {goal_topic}"),
            problem: format!("{e:?}"),
        })? {
            let p = g.pose;
            let goal = [p.position.x, p.position.y, p.orientation.yaw()];
            if goal.iter().all(|v| v.is_finite()) && g.header.frame_id == opts.frame {
                if robot.goal.is_none() {
                    say(format_args!("first goal ({:.3}, {:.3})", goal[0], goal[1]));
                }
                robot.goal = Some(goal);
            } else {
                say(format_args!(
                    "ignoring a goal in frame {:?} at {goal:?}",
                    g.header.frame_id
                ));
            }
        }
    }
}

/// Without the `ros2` feature: says how to get it.
#[cfg(not(feature = "ros2"))]
pub fn run(_opts: &SimOptions) -> Result<(), super::RosError> {
    Err(super::RosError::NotBuilt { command: "ros-sim" })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn moves_only_when_not_held_and_stops_at_the_goal() {
        let mut r = SimRobot::new([0.0, 0.0, 0.0], 1.0);
        r.goal = Some([2.0, 0.0, 1.0]);
        r.step(1.0);
        assert_eq!(r.pose, [0.0, 0.0, 0.0], "held");
        r.hold = false;
        r.step(0.5);
        assert!((r.pose[0] - 0.5).abs() < 1e-12);
        r.step(10.0);
        assert_eq!(r.pose, [2.0, 0.0, 1.0], "at the goal, facing its heading");
        r.goal = Some([2.0, 3.0, 0.0]);
        r.step(1.0);
        r.hold = true;
        r.step(1.0);
        assert!((r.pose[1] - 1.0).abs() < 1e-12, "held halfway: {:?}", r.pose);
    }
}
