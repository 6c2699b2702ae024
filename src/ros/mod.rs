//! ROS 2 robots (docs/reference.md, "On a ROS 2 robot"): a tracker that
//! drives a robot's own ROS 2 stack, and a simulated ROS 2 robot.
//!
//! [`msg`] holds the ROS 2 message types and [`adapter`] the tracker's rules
//! as a pure state machine; [`sim`] is the simulated robot's motion. These
//! need no DDS stack. With the `ros2` cargo feature, [`tracker`] and
//! [`sim`] run them as processes over DDS (`ros2-client`, pure Rust, no
//! ROS installation); without it, those processes say how to build them.
//!
//! This layer sits above [`crate::fleet`]: on the fleet side a ROS tracker
//! is a tracker like any other (commands in, progress and poses out over
//! shared memory).

pub mod adapter;
#[cfg(feature = "ros2")]
pub mod dds;
pub mod msg;
pub mod sim;
pub mod tracker;

use crate::fleet::ipc::{FleetNameError, IpcError};
use crate::fleet::motion::GroundError;

/// Why a ROS 2 process could not run.
#[derive(Debug, thiserror::Error)]
pub enum RosError {
    /// This binary was built without the `ros2` feature.
    #[error(
        "this paracord was built without ROS 2 support; build it with `cargo build --release --features ros2` (or run `cargo run --release --features ros2 -- {command} ...`)"
    )]
    NotBuilt {
        /// The command asked for.
        command: &'static str,
    },
    /// Shared-memory failure.
    #[error(transparent)]
    Ipc(#[from] IpcError),
    /// The fleet name is unusable.
    #[error(transparent)]
    BadFleet(#[from] FleetNameError),
    /// The robot is not in the table.
    #[error("robot {robot:?} is not in the fleet's table (robots: {known})")]
    UnknownRobot {
        /// Name asked for.
        robot: String,
        /// Names in the table.
        known: String,
    },
    /// The robot's path or roadmap in the table is unusable.
    #[error("robot {robot:?}: {source}")]
    Ground {
        /// The robot.
        robot: String,
        /// What is wrong.
        source: GroundError,
    },
    /// The robot is not where the plan starts it.
    #[error("robot {robot:?}: {source}")]
    Refused {
        /// The robot.
        robot: String,
        /// Why.
        source: adapter::AdapterRefusal,
    },
    /// A ROS name (namespace, topic, node) that ROS 2 does not accept.
    #[error("{what} {name:?} is not a valid ROS 2 name: {problem}")]
    BadName {
        /// What the name is for.
        what: String,
        /// The name.
        name: String,
        /// Why.
        problem: String,
    },
    /// The DDS stack failed.
    #[error("{what}: {problem}")]
    Dds {
        /// What was being done.
        what: String,
        /// What DDS said.
        problem: String,
    },
    /// A table file could not be used.
    #[error(transparent)]
    Table(#[from] crate::table::TableFileError),
    /// Waiting or threading failed.
    #[error("{0}")]
    Runtime(String),
}

/// The index of robot `robot` in a table's metadata, or an error naming
/// the robots it has.
pub fn robot_index(meta: &crate::table::TableMeta, robot: &str) -> Result<usize, RosError> {
    meta.robots
        .iter()
        .position(|r| r.name == robot)
        .ok_or_else(|| RosError::UnknownRobot {
            robot: robot.into(),
            known: meta
                .robots
                .iter()
                .map(|r| r.name.as_str())
                .collect::<Vec<_>>()
                .join(", "),
        })
}

/// The namespace a robot's topics live under when none is given: `/` and
/// the robot's name, with every character ROS names do not allow made `_`
/// (and a leading `_` when the name starts with a digit).
pub fn default_namespace(robot: &str) -> String {
    let mut token: String = robot
        .chars()
        .map(|c| if c.is_ascii_alphanumeric() { c } else { '_' })
        .collect();
    while token.contains("__") {
        token = token.replace("__", "_");
    }
    if token.is_empty() || token.starts_with(|c: char| c.is_ascii_digit()) {
        token.insert(0, 'r');
    }
    format!("/{token}")
}

/// Checks a full ROS 2 name (`/r1/paracord/goal`, or a namespace `/r1`):
/// it starts with `/`, and each token between slashes is letters, digits
/// and single underscores, not starting with a digit.
pub fn check_name(what: &str, name: &str) -> Result<(), RosError> {
    let bad = |problem: &str| RosError::BadName {
        what: what.into(),
        name: name.into(),
        problem: problem.into(),
    };
    let Some(rest) = name.strip_prefix('/') else {
        return Err(bad("it must start with '/'"));
    };
    if rest.is_empty() {
        return if what == "namespace" {
            Ok(())
        } else {
            Err(bad("it has no name after '/'"))
        };
    }
    for token in rest.split('/') {
        if token.is_empty() {
            return Err(bad("it has an empty part between slashes (or ends with '/')"));
        }
        if let Some(c) = token.chars().find(|c| !(c.is_ascii_alphanumeric() || *c == '_')) {
            return Err(bad(&format!(
                "{c:?} is not allowed (letters, digits and '_' only)"
            )));
        }
        if token.starts_with(|c: char| c.is_ascii_digit()) {
            return Err(bad(&format!("part {token:?} starts with a digit")));
        }
        if token.contains("__") {
            return Err(bad(&format!("part {token:?} has a double underscore")));
        }
    }
    Ok(())
}

/// `namespace` + `/` + `rest`, with one slash between.
pub fn topic_name(namespace: &str, rest: &str) -> String {
    let ns = namespace.trim_end_matches('/');
    format!("{ns}/{}", rest.trim_start_matches('/'))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn default_namespaces_are_ros_names() {
        assert_eq!(default_namespace("east"), "/east");
        assert_eq!(default_namespace("robot-7"), "/robot_7");
        assert_eq!(default_namespace("7up"), "/r7up");
        assert_eq!(default_namespace("a--b"), "/a_b");
        assert_eq!(topic_name("/r1", "paracord/goal"), "/r1/paracord/goal");
        assert_eq!(topic_name("/", "odom"), "/odom");
    }

    #[test]
    fn names_are_checked_as_ros2_does() {
        assert!(check_name("topic", "/r1/paracord/goal").is_ok());
        assert!(check_name("namespace", "/").is_ok());
        for (bad, why) in [
            ("r1/odom", "start with '/'"),
            ("/r1//odom", "empty part"),
            ("/r1/odom/", "empty part"),
            ("/r-1/odom", "'-' is not allowed"),
            ("/1r/odom", "starts with a digit"),
            ("/r__1", "double underscore"),
        ] {
            let e = check_name("topic", bad).unwrap_err().to_string();
            assert!(e.contains(why) && e.contains(bad), "{bad}: {e}");
        }
    }
}
