//! A fleet over several hosts: what a host's bridge reports when it exits
//! (`paracord bridge --report`) and what
//! `demo --hosts` makes of it. Defined here, below the bridge, so the demo
//! reads what the bridge writes without depending on Zenoh.

use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

pub use crate::fleet::report::Latency;

/// Messages of each kind.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
pub struct Counts {
    /// Progress reports.
    pub progress: u64,
    /// Pose telemetry.
    pub pose: u64,
    /// Control messages.
    pub control: u64,
    /// Host announcements.
    pub hello: u64,
}

impl Counts {
    /// Every message counted.
    pub fn total(&self) -> u64 {
        self.progress + self.pose + self.control + self.hello
    }
}

/// Received messages not published on this host, by reason.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
pub struct Dropped {
    /// From a host running another table.
    pub foreign_table: u64,
    /// Repeats of what this host already has (bridges re-send their state every second).
    pub repeats: u64,
    /// Naming a robot the table lacks, or a stage out of range.
    pub invalid: u64,
    /// Not a bridge message, or one that does not decode.
    pub malformed: u64,
    /// Sent or received while the link was cut by `--cut-link`.
    pub cut: u64,
}

/// A host a bridge heard from.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
pub struct PeerReport {
    /// Its name.
    pub host: String,
    /// Whether it ran this host's table when last heard.
    pub same_table: bool,
    /// The robots whose trackers run there, as it announced them.
    pub robots: Vec<String>,
}

/// What a bridge did, written by `--report` when it exits.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct BridgeReport {
    /// This host.
    pub host: String,
    /// The fleet.
    pub fleet: String,
    /// Sent to the other hosts.
    pub sent: Counts,
    /// Received from them and published on this host.
    pub received: Counts,
    /// Received and not published.
    pub dropped: Dropped,
    /// Hosts heard.
    pub peers: Vec<PeerReport>,
    /// A robot's progress report from its tracker's send (the report's
    /// `sent_ns`, on the sending host's clock) to its publication on this
    /// host (this host's clock): the one-way latency through both bridges
    /// when the hosts' clocks agree (one machine), meaningless otherwise.
    /// Re-sent reports are not counted.
    pub progress_latency: Latency,
}

/// One simulated host of `demo --hosts`, in the run report.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct HostReport {
    /// Its name (`h1`, `h2`, ...).
    pub name: String,
    /// The robots whose tracker and executor ran there.
    pub robots: Vec<String>,
    /// Messages its bridge sent to the other hosts.
    pub sent: Counts,
    /// Messages its bridge received and published there.
    pub received: Counts,
    /// Messages its bridge received and did not publish.
    pub dropped: Dropped,
    /// Tracker's send → published on this host, for the other hosts' progress
    /// reports (all hosts share the machine's clock in a demo).
    pub progress_latency: Latency,
}
