//! Fleet-wide control from outside the fleet: priority changes while running
//! and stopping every process.

use std::time::{Duration, Instant};

use crate::fleet::ipc::{
    self, control_kind, Control, IpcError, Progress, Receiver, Sender, TableReceiver, Wakeup,
};
use crate::table::select::{check_weights, WeightsError};

/// Why a control request failed.
#[derive(Debug, thiserror::Error)]
pub enum ControlError {
    /// Shared-memory failure.
    #[error(transparent)]
    Ipc(#[from] IpcError),
    /// Weights that do not fit the fleet.
    #[error("weights: {0}")]
    Weights(#[from] WeightsError),
    /// No table is being published for the fleet.
    #[error("fleet {0:?} has no table published (is `paracord publish` running?)")]
    NoFleet(String),
    /// The fleet runs a navigation function, which has one strategy per state.
    #[error("fleet {fleet:?} runs a navigation function built for weights {weights:?}: its strategies cannot be re-weighted while it runs; rebuild with `paracord build --weights` (or build the Pareto table) and publish that")]
    FixedWeights {
        /// Fleet name.
        fleet: String,
        /// The weights its table was built for.
        weights: Vec<u32>,
    },
    /// The fleet name is unusable.
    #[error(transparent)]
    BadFleet(#[from] crate::fleet::ipc::FleetNameError),
    /// Daemons of the fleet did not exit after STOP.
    #[error("fleet {fleet:?}: still running {secs} s after STOP: {roles}")]
    StillRunning {
        /// Fleet name.
        fleet: String,
        /// Their roles (`exec.ROBOT`, `track.ROBOT`, `publisher`).
        roles: String,
        /// Seconds waited.
        secs: u64,
    },
}

/// Where the weight change takes effect.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct WeightsChange {
    /// Highest stage any robot had finished when the change was sent.
    pub fleet_stage: u64,
    /// First stage decided with the new weights.
    pub apply_at_stage: u64,
}

/// Stages between the fleet's current stage and the first stage the new
/// weights decide, so every executor has the message before that boundary.
pub(crate) const WEIGHTS_MARGIN: u64 = 2;

/// Sends new weights to a running fleet; every executor switches at the same
/// stage boundary (`apply_at`, default two stages after the current one).
pub fn set_weights(
    fleet: &str,
    weights: &[f64],
    apply_at: Option<u64>,
) -> Result<WeightsChange, ControlError> {
    ipc::check_fleet_name(fleet)?;
    let node = ipc::node(fleet, &format!("set-weights.{}", std::process::id()))?;
    let wake = Wakeup::new(&node, fleet)?;
    let tables = TableReceiver::new(&node, fleet)?;
    let table = tables
        .wait_for(&wake, |waited, _| {
            Ok::<_, IpcError>(waited > Duration::from_secs(5))
        })?
        .ok_or_else(|| ControlError::NoFleet(fleet.into()))?;
    if let Some(w) = table.layout().navigation() {
        return Err(ControlError::FixedWeights {
            fleet: fleet.into(),
            weights: w.to_vec(),
        });
    }
    // Every robot of the fleet (of every group, for a table set).
    let names: Vec<String> = table
        .fleet()
        .robot_names()
        .iter()
        .map(|r| r.to_string())
        .collect();
    drop(table);
    check_weights(weights, names.len())?;
    let mut progress = Vec::new();
    for n in &names {
        progress.push(Receiver::<Progress>::new(
            ipc::progress_service(&node, fleet, n)?,
            "progress",
        )?);
    }
    wake.notify(ipc::EV_HELLO)?;
    // Give trackers a moment to deliver their latest progress.
    let mut stage = 0u64;
    let settle = Instant::now() + Duration::from_millis(200);
    while Instant::now() < settle {
        for rx in &progress {
            rx.drain(|p| stage = stage.max(p.stage_done))?;
        }
        if wake.wait(Duration::from_millis(20))?.signal {
            break;
        }
    }
    let apply = apply_at.unwrap_or(stage + WEIGHTS_MARGIN);
    let mut msg = Control {
        seq: ipc::now_ns(),
        apply_at_stage: apply,
        kind: control_kind::WEIGHTS,
        count: weights.len() as u32,
        ..Control::default()
    };
    msg.weights[..weights.len()].copy_from_slice(weights);
    let rx = Receiver::<Control>::new(ipc::control_service(&node, fleet)?, "control")?;
    let tx = Sender::new(ipc::control_service(&node, fleet)?, "control")?;
    tx.send(msg)?;
    wake.notify(ipc::EV_CONTROL)?;
    // Wait until the publisher has relayed it (our own copy arrives too), so
    // the change outlives this process in the fleet's control history.
    let deadline = Instant::now() + Duration::from_secs(2);
    let mut copies = 0;
    while copies < 2 && Instant::now() < deadline {
        rx.drain(|c| copies += (c.seq == msg.seq) as usize)?;
        if copies >= 2 || wake.wait(Duration::from_millis(50))?.signal {
            break;
        }
    }
    Ok(WeightsChange {
        fleet_stage: stage,
        apply_at_stage: apply,
    })
}

/// How long `stop` waits for the fleet's daemons to exit.
const STOP_PATIENCE: Duration = Duration::from_secs(10);

/// Tells every process of the fleet to halt its robot and exit, and waits
/// until its daemons (publisher, executors, trackers) have: STOP stays on
/// offer meanwhile, so a daemon that was still starting when it was sent
/// gets it too. Fails naming the daemons still running after 10 s.
pub fn stop(fleet: &str) -> Result<(), ControlError> {
    ipc::check_fleet_name(fleet)?;
    let node = ipc::node(fleet, &format!("stop.{}", std::process::id()))?;
    let wake = Wakeup::new(&node, fleet)?;
    let tx = Sender::new(ipc::control_service(&node, fleet)?, "control")?;
    tx.send(Control {
        seq: ipc::now_ns(),
        kind: control_kind::STOP,
        ..Control::default()
    })?;
    wake.notify(ipc::EV_CONTROL)?;
    let daemon = |r: &String| {
        r == "publisher" || r.starts_with("exec.") || r.starts_with("track.") || r.starts_with("bridge.")
    };
    let deadline = Instant::now() + STOP_PATIENCE;
    let mut running: Vec<String>;
    loop {
        // Keep the message available a moment for subscribers that drain late.
        if wake.wait(Duration::from_millis(100))?.signal {
            break;
        }
        running = ipc::live_roles(fleet).into_iter().filter(daemon).collect();
        if running.is_empty() {
            break;
        }
        if Instant::now() > deadline {
            running.sort();
            return Err(ControlError::StillRunning {
                fleet: fleet.into(),
                roles: running.join(", "),
                secs: STOP_PATIENCE.as_secs(),
            });
        }
        // A daemon that subscribed after the send gets the history now.
        tx.update_connections()?;
        wake.notify(ipc::EV_CONTROL)?;
    }
    ipc::clean_dead_nodes(&node);
    // A publisher or tracker that was killed and not restarted left its
    // journal; the fleet is over, so are they (a running process removes
    // its own when it exits).
    let alive = ipc::live_roles(fleet);
    for (role, journal) in crate::fleet::journal::journals_of(fleet) {
        if !alive.contains(&role) {
            if let Err(e) = journal.remove() {
                eprintln!("paracord stop: fleet {fleet:?}: {e}");
            }
        }
    }
    Ok(())
}
