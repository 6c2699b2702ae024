//! Tests that run fleets of real processes over real iceoryx2 shared memory:
//! `paracord demo`, fleets started by hand, faults injected into them, foreign
//! peers, the ROS 2 adapter, the benchmark suites, and the replay page in a
//! real browser. Every test that starts a fleet holds
//! [`support::harness::one_fleet_at_a_time`], so fleets run one at a time on
//! these two cores.
//!
//! One test binary (not one per file) so the suite links once: run one file's
//! tests with `scripts/test --test fleet executive::`.

#[path = "../support/mod.rs"]
mod support;

mod bench_quick;
mod chaos;
mod executive;
mod free_motion_executive;
mod harness_self;
#[cfg(feature = "zenoh")]
mod hosts;
mod ipc_root;
mod peers;
mod replay_browser;
#[cfg(feature = "ros2")]
mod ros2;
mod shm_room;
