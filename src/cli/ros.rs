//! `paracord ros-tracker` and `paracord ros-sim`: their flags, checked,
//! turned into the options of [`crate::ros`].

use std::net::IpAddr;
use std::path::PathBuf;
use std::time::Duration;

use anyhow::{bail, Result};
use clap::Args;

use crate::ros::adapter::AdapterSettings;
use crate::ros::tracker::{RosTopics, RosTrackerOptions};
use crate::ros::{self, check_name, default_namespace};

/// Where the DDS participant lives.
#[derive(Debug, Args)]
pub(crate) struct DdsArgs {
    /// DDS domain (default: $ROS_DOMAIN_ID, else 0).
    #[arg(long)]
    domain: Option<u16>,
    /// Use only this local address for DDS discovery and traffic (repeatable; default: every interface).
    #[arg(long = "dds-network", value_name = "IP")]
    networks: Vec<IpAddr>,
}

impl DdsArgs {
    fn domain(&self) -> Result<u16> {
        let d = match self.domain {
            Some(d) => d,
            None => match std::env::var("ROS_DOMAIN_ID") {
                Ok(v) if !v.trim().is_empty() => v
                    .trim()
                    .parse()
                    .map_err(|_| anyhow::anyhow!("ROS_DOMAIN_ID={v:?}: not a whole number"))?,
                _ => 0,
            },
        };
        // DDS maps domains to UDP ports; 232 is the last that fits.
        if d > 232 {
            bail!("--domain: a DDS domain is 0..=232, got {d}");
        }
        Ok(d)
    }
}

/// The flags of `paracord ros-tracker`.
#[derive(Debug, Args)]
pub(crate) struct RosTrackerArgs {
    /// Fleet name.
    #[arg(long)]
    fleet: String,
    /// Robot name.
    #[arg(long)]
    robot: String,
    /// Namespace of the robot's topics (default: / and the robot's name).
    #[arg(long)]
    namespace: Option<String>,
    /// Frame the goals are sent in and odometry must be in.
    #[arg(long, default_value = "map")]
    frame: String,
    /// Metres from a stage's target that count as reached.
    #[arg(long, default_value_t = 0.05)]
    tolerance: f64,
    /// Metres from its start cell the robot may be when the fleet starts.
    #[arg(long, default_value_t = 0.25)]
    start_tolerance: f64,
    /// Seconds without odometry before it is reported as stopped.
    #[arg(long, default_value_t = 1.0)]
    odom_timeout: f64,
    /// Hold and goal are published again this many times a second.
    #[arg(long, default_value_t = ros::tracker::REPUBLISH_HZ)]
    republish_hz: f64,
    /// Goal topic (default <ns>/paracord/goal).
    #[arg(long)]
    goal_topic: Option<String>,
    /// Hold topic (default <ns>/paracord/hold).
    #[arg(long)]
    hold_topic: Option<String>,
    /// Plan topic (default <ns>/paracord/plan).
    #[arg(long)]
    plan_topic: Option<String>,
    /// Odometry topic, nav_msgs/msg/Odometry (default <ns>/odom).
    #[arg(long, conflicts_with = "pose_topic")]
    odom_topic: Option<String>,
    /// Read the robot's pose from this geometry_msgs/msg/PoseStamped topic instead of odometry.
    #[arg(long)]
    pose_topic: Option<String>,
    #[command(flatten)]
    dds: DdsArgs,
}

/// The flags of `paracord ros-sim`.
#[derive(Debug, Args)]
pub(crate) struct RosSimArgs {
    /// Table file (the robot's start and speed).
    #[arg(long)]
    table: PathBuf,
    /// Robot name.
    #[arg(long)]
    robot: String,
    /// Namespace of the robot's topics (default: / and the robot's name).
    #[arg(long)]
    namespace: Option<String>,
    /// Frame of the odometry.
    #[arg(long, default_value = "map")]
    frame: String,
    /// Odometry messages per second.
    #[arg(long, default_value_t = 20.0)]
    rate: f64,
    /// `X,Y,THETA`: start here instead of the robot's start cell.
    #[arg(long, value_name = "X,Y,THETA")]
    start: Option<String>,
    #[command(flatten)]
    dds: DdsArgs,
}

fn positive(flag: &str, v: f64) -> Result<f64> {
    if !(v.is_finite() && v > 0.0) {
        bail!("{flag}: must be a number > 0, got {v}");
    }
    Ok(v)
}

fn namespace(given: &Option<String>, robot: &str) -> Result<String> {
    let ns = given.clone().unwrap_or_else(|| default_namespace(robot));
    check_name("namespace", &ns).map_err(|e| anyhow::anyhow!("--namespace: {e}"))?;
    Ok(ns)
}

fn topic(flag: &str, given: &Option<String>, default: String) -> Result<String> {
    let t = given.clone().unwrap_or(default);
    check_name("topic", &t).map_err(|e| anyhow::anyhow!("{flag}: {e}"))?;
    Ok(t)
}

/// Checks the flags of `ros-tracker`.
pub(crate) fn tracker_options(a: RosTrackerArgs) -> Result<RosTrackerOptions> {
    let ns = namespace(&a.namespace, &a.robot)?;
    let d = RosTopics::under(&ns);
    let (odom, pose_stamped) = match &a.pose_topic {
        Some(_) => (topic("--pose-topic", &a.pose_topic, d.odom.clone())?, true),
        None => (topic("--odom-topic", &a.odom_topic, d.odom.clone())?, false),
    };
    let topics = RosTopics {
        goal: topic("--goal-topic", &a.goal_topic, d.goal)?,
        hold: topic("--hold-topic", &a.hold_topic, d.hold)?,
        plan: topic("--plan-topic", &a.plan_topic, d.plan)?,
        odom,
        pose_stamped,
    };
    if a.frame.trim().is_empty() {
        bail!("--frame: must name a frame, got {:?}", a.frame);
    }
    let tolerance = positive("--tolerance", a.tolerance)?;
    let start_tolerance = positive("--start-tolerance", a.start_tolerance)?;
    let republish_hz = positive("--republish-hz", a.republish_hz)?;
    if republish_hz > 1000.0 {
        bail!("--republish-hz: at most 1000, got {republish_hz}");
    }
    let odom_timeout = positive("--odom-timeout", a.odom_timeout)?;
    Ok(RosTrackerOptions {
        fleet: a.fleet,
        robot: a.robot,
        topics,
        settings: AdapterSettings {
            frame: a.frame,
            tolerance,
            start_tolerance,
            odom_timeout: Duration::from_secs_f64(odom_timeout.min(3600.0)),
        },
        republish_hz,
        domain: a.dds.domain()?,
        networks: a.dds.networks,
    })
}

/// Checks the flags of `ros-sim`.
pub(crate) fn sim_options(a: RosSimArgs) -> Result<ros::sim::SimOptions> {
    let ns = namespace(&a.namespace, &a.robot)?;
    let rate = positive("--rate", a.rate)?;
    if rate > 1000.0 {
        bail!("--rate: at most 1000, got {rate}");
    }
    let start = match &a.start {
        None => None,
        Some(s) => {
            let v: Vec<f64> = s
                .split(',')
                .map(|t| t.trim().parse::<f64>())
                .collect::<std::result::Result<_, _>>()
                .map_err(|_| anyhow::anyhow!("--start {s}: expected X,Y,THETA, e.g. 1.5,0,0"))?;
            if v.len() != 3 || v.iter().any(|x| !x.is_finite()) {
                bail!("--start {s}: expected three finite numbers X,Y,THETA");
            }
            Some([v[0], v[1], v[2]])
        }
    };
    Ok(ros::sim::SimOptions {
        table: a.table,
        robot: a.robot,
        namespace: ns,
        frame: a.frame,
        rate,
        domain: a.dds.domain()?,
        networks: a.dds.networks,
        start,
    })
}
