//! The table publisher daemon: loads a verified table file into one
//! shared-memory sample, keeps it available to executors that start later,
//! publishes replacement versions on request, and keeps the fleet's control
//! history alive (it relays weight changes, so a restarted executor still
//! learns them).

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use iceoryx2::prelude::Node;

use crate::fleet::ipc::{
    self, control_kind, Control, IpcError, Receiver, Sender, Svc, TablePublisher, Wakeup,
};
use crate::fleet::journal::{Journal, JournalError, PublisherState, RelayedWeights};
use crate::table::select::check_weights;
use crate::table::FleetLayout;
use crate::table::{FleetBuf, TableFileError, HEADER_LEN};

/// Why publishing failed.
#[derive(Debug, thiserror::Error)]
pub enum PublishError {
    /// Shared-memory failure.
    #[error(transparent)]
    Ipc(#[from] IpcError),
    /// The table file is unusable.
    #[error(transparent)]
    Table(#[from] TableFileError),
    /// The journal could not be written.
    #[error(transparent)]
    Journal(#[from] JournalError),
    /// A restart for another scenario while the fleet still runs.
    #[error("fleet {fleet:?} still runs scenario {running:?} (hash {running_hash:016x}; live: {others}), and its killed publisher served that; this table is {found:?} (hash {found_hash:016x}). Restart the publisher with the fleet's table, or stop the fleet first")]
    ForeignRestart {
        /// Fleet name.
        fleet: String,
        /// Scenario of the file given.
        found: String,
        /// Its hash.
        found_hash: u64,
        /// Scenario the fleet runs.
        running: String,
        /// Its hash.
        running_hash: u64,
        /// The fleet's live processes.
        others: String,
    },
    /// The fleet name is unusable.
    #[error(transparent)]
    BadFleet(#[from] crate::fleet::ipc::FleetNameError),
    /// Another publisher already serves the fleet.
    #[error("fleet {fleet:?} already has a table publisher; use --replace to publish a new version to it")]
    AlreadyPublished {
        /// Fleet name.
        fleet: String,
    },
    /// `--replace` with no publisher running.
    #[error("fleet {fleet:?} has no running table publisher to replace the table of")]
    NothingToReplace {
        /// Fleet name.
        fleet: String,
    },
    /// A replacement from another scenario.
    #[error("{file}: built from scenario {found:?} (hash {found_hash:016x}), but fleet {fleet:?} runs {running:?} (hash {running_hash:016x})")]
    ForeignTable {
        /// The file.
        file: String,
        /// Fleet name.
        fleet: String,
        /// Scenario of the file.
        found: String,
        /// Its hash.
        found_hash: u64,
        /// Scenario of the running table.
        running: String,
        /// Its hash.
        running_hash: u64,
    },
    /// A path the control message cannot carry.
    #[error("{file}: path too long to send ({len} bytes, at most {max})")]
    PathTooLong {
        /// The file.
        file: String,
        /// Its length.
        len: usize,
        /// The limit.
        max: usize,
    },
    /// The running publisher did not publish the replacement.
    #[error("the running publisher of fleet {fleet:?} did not publish {file} within {secs} s (see its log)")]
    ReplaceTimedOut {
        /// Fleet name.
        fleet: String,
        /// The file.
        file: String,
        /// Seconds waited.
        secs: u64,
    },
}

const ROLE: &str = "publisher";

/// Publishes `table` for `fleet` until STOP or a termination signal.
///
/// A publisher started while processes of its fleet still run after its
/// predecessor was killed takes over from the predecessor's journal
/// ([`crate::fleet::journal`]): it serves the table as the version the
/// fleet knows (the same file keeps its version number, another build of
/// the same scenario gets the next one) and puts the weight changes relayed
/// before back into the control history.
pub fn run(table: &Path, fleet: &str) -> Result<(), PublishError> {
    ipc::check_fleet_name(fleet)?;
    if ipc::node_alive(fleet, ROLE) {
        return Err(PublishError::AlreadyPublished { fleet: fleet.into() });
    }
    // The node first, so `paracord stop` sees this publisher while it loads.
    let node = ipc::node(fleet, ROLE)?;
    let buf = FleetBuf::load(table)?;
    // A predecessor killed with SIGKILL leaves its node and ports behind.
    let cleaned = ipc::clean_dead_nodes(&node);
    if cleaned > 0 {
        eprintln!("paracord publish: fleet {fleet:?}: removed the resources of {cleaned} dead process(es)");
    }
    let ports = Ports {
        wake: Wakeup::new(&node, fleet)?,
        publisher: TablePublisher::new(&node, fleet)?,
        control_rx: Receiver::new(ipc::control_service(&node, fleet)?, "control")?,
        control_tx: Sender::new(ipc::control_service(&node, fleet)?, "control")?,
        node,
    };
    let running = buf.layout().clone();
    let journal = Journal::of_fleet(fleet);
    let header_crc = crc32fast::hash(&buf.bytes()[..HEADER_LEN]);
    let abs = |p: &Path| {
        std::fs::canonicalize(p)
            .unwrap_or_else(|_| p.to_path_buf())
            .display()
            .to_string()
    };
    let mut state = PublisherState {
        fleet: fleet.into(),
        scenario: running.scenario().to_string(),
        scenario_hash: running.scenario_hash(),
        version: 1,
        header_crc,
        table_path: abs(table),
        pid: std::process::id(),
        weights: Vec::new(),
    };
    if let Some(prior) = take_over(&journal, fleet, running.scenario(), running.scenario_hash())? {
        state.version = if prior.header_crc == header_crc {
            prior.version
        } else {
            prior.version.saturating_add(1)
        };
        state.weights = prior.weights;
        eprintln!(
            "paracord publish: fleet {fleet:?}: taking over from publisher pid {} (killed): table version {} was {}, {} weight change(s) to serve again",
            prior.pid,
            prior.version,
            prior.table_path,
            state.weights.len()
        );
    }
    journal.save(&state)?;
    ports.publish(buf.bytes(), state.version, running.scenario_hash())?;
    eprintln!(
        "paracord publish: fleet {fleet:?}: table version {} of scenario {:?} ({} bytes) from {}",
        state.version,
        running.scenario(),
        buf.bytes().len(),
        table.display()
    );
    drop(buf);
    for w in &state.weights {
        ports.control_tx.send(w.control())?;
    }
    if !state.weights.is_empty() {
        ports.wake.notify(ipc::EV_CONTROL)?;
    }
    let result = serve(fleet, &ports, &running, &journal, &mut state);
    // A clean exit (STOP, a signal, or an error we report): the fleet's
    // history ends with this process, and so does its journal.
    if let Err(e) = journal.remove() {
        eprintln!("paracord publish: fleet {fleet:?}: {e}");
    }
    result
}

/// The journal of a killed predecessor to take over from: only while other
/// processes of the fleet still run, and only for the same scenario. A
/// journal with nobody left is an earlier run's and is discarded.
fn take_over(
    journal: &Journal,
    fleet: &str,
    scenario: &str,
    scenario_hash: u64,
) -> Result<Option<PublisherState>, PublishError> {
    let prior = match journal.load::<PublisherState>() {
        Ok(p) => p,
        Err(e) => {
            eprintln!("paracord publish: fleet {fleet:?}: ignoring the previous publisher's journal: {e}");
            None
        }
    };
    let Some(prior) = prior else { return Ok(None) };
    let others: Vec<String> = ipc::live_roles(fleet).into_iter().filter(|r| r != ROLE).collect();
    if others.is_empty() {
        eprintln!(
            "paracord publish: fleet {fleet:?}: discarding the journal of an earlier run (publisher pid {}, table version {}): no process of the fleet is running",
            prior.pid, prior.version
        );
        return Ok(None);
    }
    if prior.scenario_hash != scenario_hash {
        return Err(PublishError::ForeignRestart {
            fleet: fleet.into(),
            found: scenario.into(),
            found_hash: scenario_hash,
            running: prior.scenario,
            running_hash: prior.scenario_hash,
            others: others.join(", "),
        });
    }
    Ok(Some(prior))
}

/// The publisher's shared-memory ports.
struct Ports {
    wake: Wakeup,
    publisher: TablePublisher,
    control_rx: Receiver<Control>,
    control_tx: Sender<Control>,
    node: Node<Svc>,
}

impl Ports {
    /// Sends a table version and wakes the fleet.
    fn publish(&self, bytes: &[u8], version: u64, hash: u64) -> Result<(), IpcError> {
        self.publisher.publish(bytes, version, hash)?;
        self.wake.notify(ipc::EV_TABLE)
    }
}

/// The publisher's loop: relays weight changes, publishes replacements,
/// keeps late subscribers served and the journal current.
fn serve(
    fleet: &str,
    ports: &Ports,
    running: &FleetLayout,
    journal: &Journal,
    state: &mut PublisherState,
) -> Result<(), PublishError> {
    let Ports {
        wake,
        publisher,
        control_rx,
        control_tx,
        node,
    } = ports;
    let publish = |bytes: &[u8], version: u64, hash: u64| ports.publish(bytes, version, hash);
    let robots = running.robot_names().len();
    let mut relayed: Vec<u64> = state.weights.iter().map(|w| w.seq).collect();
    let mut unknown_said: Option<Instant> = None;
    let mut last_tick = Instant::now();
    loop {
        let woke = wake.wait(Duration::from_millis(200))?;
        if woke.signal {
            eprintln!("paracord publish: fleet {fleet:?}: signal received, exiting");
            return Ok(());
        }
        let hello = woke.hello;
        let mut stop = false;
        let mut requests: Vec<Control> = Vec::new();
        control_rx.drain(|c| match c.kind {
            control_kind::STOP => stop = true,
            control_kind::WEIGHTS | control_kind::REPLACE_TABLE => requests.push(c),
            kind => {
                // A foreign or newer peer; said at most every 5 s.
                if unknown_said.is_none_or(|t| t.elapsed() > Duration::from_secs(5)) {
                    eprintln!(
                        "paracord publish: fleet {fleet:?}: ignored a control message of unknown kind {kind} (seq {})",
                        c.seq
                    );
                    unknown_said = Some(Instant::now());
                }
            }
        })?;
        if stop {
            eprintln!("paracord publish: fleet {fleet:?}: stop requested, exiting");
            return Ok(());
        }
        for c in requests {
            if relayed.contains(&c.seq) {
                continue;
            }
            relayed.push(c.seq);
            if c.kind == control_kind::WEIGHTS {
                // Weights for another fleet size, or not positive: a foreign
                // or buggy peer's; the executors ignore them too.
                let count = (c.count as usize).min(c.weights.len());
                if let Err(e) = check_weights(&c.weights[..count], robots) {
                    eprintln!(
                        "paracord publish: fleet {fleet:?}: weight change (seq {}) not relayed: {e}",
                        c.seq
                    );
                    continue;
                }
                // Republished from this long-lived process, it stays in the
                // control history for executors that start later.
                // Journaled first: set-weights returns once it sees the
                // relayed copy, and the change must outlive this process
                // from then on.
                state.weights.push(RelayedWeights::of(&c));
                journal.save(state)?;
                control_tx.send(c)?;
                wake.notify(ipc::EV_CONTROL)?;
                continue;
            }
            let path =
                String::from_utf8_lossy(&c.path[..(c.path_len as usize).min(ipc::MAX_PATH)]).to_string();
            match FleetBuf::load(Path::new(&path)) {
                Err(e) => eprintln!("paracord publish: fleet {fleet:?}: replacement refused: {e}"),
                Ok(new) => {
                    let m = new.layout();
                    if m.scenario_hash() != running.scenario_hash() {
                        eprintln!(
                            "paracord publish: fleet {fleet:?}: replacement {path} refused: scenario {:?} (hash {:016x}) is not the fleet's {:?} (hash {:016x})",
                            m.scenario(), m.scenario_hash(), running.scenario(), running.scenario_hash()
                        );
                        continue;
                    }
                    let version = state.version.saturating_add(1);
                    // Refused here (no room in /dev/shm), the running
                    // version stays served: the fleet must not lose its
                    // table because a replacement did not fit.
                    if let Err(e) = publish(new.bytes(), version, m.scenario_hash()) {
                        eprintln!(
                            "paracord publish: fleet {fleet:?}: replacement {path} refused, version {} still served: {e}",
                            state.version
                        );
                        continue;
                    }
                    state.version = version;
                    state.header_crc = crc32fast::hash(&new.bytes()[..HEADER_LEN]);
                    state.table_path = path.clone();
                    journal.save(state)?;
                    eprintln!(
                        "paracord publish: fleet {fleet:?}: table version {} from {path}",
                        state.version
                    );
                }
            }
        }
        if hello || last_tick.elapsed() > Duration::from_millis(500) {
            publisher.update_connections()?;
            control_tx.update_connections()?;
            if hello {
                wake.notify(ipc::EV_TABLE)?;
            }
        }
        if last_tick.elapsed() > Duration::from_secs(1) {
            let cleaned = ipc::clean_dead_nodes(node);
            if cleaned > 0 {
                eprintln!(
                    "paracord publish: fleet {fleet:?}: removed the resources of {cleaned} dead process(es)"
                );
            }
            last_tick = Instant::now();
        }
    }
}

/// Asks the running publisher of `fleet` to publish `table` as a new
/// version, after checking the file here; waits until it is published.
pub fn replace(table: &Path, fleet: &str) -> Result<u64, PublishError> {
    ipc::check_fleet_name(fleet)?;
    if !ipc::node_alive(fleet, ROLE) {
        return Err(PublishError::NothingToReplace { fleet: fleet.into() });
    }
    let buf = FleetBuf::load(table)?;
    let abs: PathBuf = std::fs::canonicalize(table).unwrap_or_else(|_| table.to_path_buf());
    let text = abs.display().to_string();
    if text.len() > ipc::MAX_PATH {
        return Err(PublishError::PathTooLong {
            file: text.clone(),
            len: text.len(),
            max: ipc::MAX_PATH,
        });
    }
    let node = ipc::node(fleet, &format!("replace.{}", std::process::id()))?;
    let wake = Wakeup::new(&node, fleet)?;
    let tables = ipc::TableReceiver::new(&node, fleet)?;
    // The running table, to compare scenarios and learn its version.
    let running = tables
        .wait_for(&wake, |waited, _| {
            Ok::<_, IpcError>(waited > Duration::from_secs(5))
        })?
        .ok_or_else(|| PublishError::NothingToReplace { fleet: fleet.into() })?;
    let (rm, nm) = (running.fleet(), buf.layout());
    if rm.scenario_hash() != nm.scenario_hash() {
        return Err(PublishError::ForeignTable {
            file: table.display().to_string(),
            fleet: fleet.into(),
            found: nm.scenario().to_string(),
            found_hash: nm.scenario_hash(),
            running: rm.scenario().to_string(),
            running_hash: rm.scenario_hash(),
        });
    }
    let old = running.version();
    drop(running);
    // The publisher would refuse it too, but here the user hears why at
    // once instead of waiting for the version that never comes.
    ipc::check_shm_room(
        &format!(
            "replacing the table of fleet {fleet:?} with {} ({} bytes)",
            text,
            buf.bytes().len()
        ),
        ipc::table_shm_bytes(buf.bytes().len()),
    )?;
    let mut msg = Control {
        seq: ipc::now_ns(),
        kind: control_kind::REPLACE_TABLE,
        path_len: text.len() as u32,
        ..Control::default()
    };
    msg.path[..text.len()].copy_from_slice(text.as_bytes());
    let tx = Sender::new(ipc::control_service(&node, fleet)?, "control")?;
    tx.send(msg)?;
    wake.notify(ipc::EV_CONTROL)?;
    let deadline = Instant::now() + Duration::from_secs(30);
    loop {
        if let Some(Ok(t)) = tables.poll()? {
            if t.version() > old {
                return Ok(t.version());
            }
        }
        if Instant::now() > deadline {
            return Err(PublishError::ReplaceTimedOut {
                fleet: fleet.into(),
                file: text,
                secs: 30,
            });
        }
        if wake.wait(Duration::from_millis(100))?.signal {
            return Ok(0);
        }
    }
}
