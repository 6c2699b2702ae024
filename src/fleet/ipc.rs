//! Shared-memory plumbing of the executive: the message types every process
//! exchanges, the fleet's service names, and one function per service that
//! opens it with the same settings from every process (iceoryx2 checks them).
//!
//! Services of fleet `F` (all names start with `paracord/F/`):
//!
//! | service | pattern | payload | who writes | who reads |
//! |---|---|---|---|---|
//! | `table` | pub/sub, history 1, a port per version | `[u8]` + [`TableHeader`] | publisher | executors, trackers, demo |
//! | `control` | pub/sub, history 8 | [`Control`] | set-weights, demo | executors, trackers, publisher |
//! | `robot/R/command` | pub/sub, history 1 | [`Command`] | executor of R | tracker of R, demo |
//! | `robot/R/progress` | pub/sub, history 1 | [`Progress`] | tracker of R | executors, demo |
//! | `robot/R/pose` | pub/sub | [`PoseReport`] | tracker of R | demo |
//! | `events` | event | ids below | everyone | everyone |
//!
//! A table version's port holds just its one sample ([`TablePublisher`]);
//! every process checks `/dev/shm` has room before it writes there
//! ([`check_shm_room`]), since writing into a full tmpfs is a SIGBUS.
//!
//! Every process waits on one listener of the fleet's `events` service;
//! whoever sends anything notifies it, and every wake-up drains every
//! subscriber, so no wake-up can be lost to a race.

use std::fmt::Debug;
use std::time::Duration;

use iceoryx2::port::listener::Listener;
use iceoryx2::port::notifier::Notifier;
use iceoryx2::port::publisher::Publisher;
use iceoryx2::port::subscriber::Subscriber;
use iceoryx2::prelude::*;
use iceoryx2::service::port_factory::{event, publish_subscribe};

/// The iceoryx2 service flavour used by every paracord process.
pub type Svc = ipc::Service;

/// Most robots one table decides for (the executor's fixed-size arrays
/// hold one entry per robot): an exact table holds at most
/// `MAX_TABLE_ROBOTS`, a coordinated one a whole component of the fleet.
pub(crate) const MAX_FLEET_ROBOTS: usize = crate::model::scenario::MAX_ROBOTS;

/// Most weights a control message carries: one per robot of the largest fleet.
pub(crate) const MAX_WEIGHTS: usize = crate::model::scenario::MAX_ROBOTS;

/// A new table version was published.
pub const EV_TABLE: EventId = EventId::new(1);
/// A process just opened its subscribers and wants the services' history.
pub const EV_HELLO: EventId = EventId::new(2);
/// A control message was sent.
pub const EV_CONTROL: EventId = EventId::new(3);
/// A tracker sent progress.
pub const EV_PROGRESS: EventId = EventId::new(4);
/// An executor sent a command.
pub(crate) const EV_COMMAND: EventId = EventId::new(5);
/// A notifier's process died and its resources were cleaned up.
pub(crate) const EV_PEER_DEAD: EventId = EventId::new(12);

/// Why an iceoryx2 operation failed, with what was being done.
#[derive(Debug, thiserror::Error)]
#[error("{what}: {detail}")]
pub struct IpcError {
    /// What paracord was doing.
    pub what: String,
    /// iceoryx2's error.
    pub detail: String,
}

/// Wraps an iceoryx2 error with a description of the operation. The
/// description is turned into a `String` only when there is an error, so a
/// `&'static str` costs nothing on the success path.
pub(crate) fn iox<W: Into<String>, E: Debug>(what: W) -> impl FnOnce(E) -> IpcError {
    move |e| IpcError {
        what: what.into(),
        detail: format!("{e:?}"),
    }
}

/// Like [`iox`] for "`action` `what`" (`sending command`), formatted only on error.
fn iox2<E: Debug>(action: &'static str, what: &'static str) -> impl FnOnce(E) -> IpcError {
    move |e| IpcError {
        what: format!("{action} {what}"),
        detail: format!("{e:?}"),
    }
}

/// Header of the table sample.
#[derive(Debug, Default, Clone, Copy, ZeroCopySend)]
#[repr(C)]
#[type_name("paracord::TableHeader")]
pub struct TableHeader {
    /// Version, counting from 1; a replacement gets the next number.
    pub version: u64,
    /// Bytes of table in the payload.
    pub len: u64,
    /// Scenario hash of the table (also inside it).
    pub scenario_hash: u64,
    /// Wall-clock time of publication, ns since the Unix epoch.
    pub published_ns: u64,
}

/// Command kinds.
pub mod command_kind {
    /// Stay at the current cell for this stage.
    pub const HALT: u32 = 0;
    /// Move to `target_cell` during this stage.
    pub const MOVE: u32 = 1;
    /// Halt now, wherever the robot is (its executor is stopping or gave up on it).
    pub const HALT_NOW: u32 = 2;
}

/// What an executor tells its robot's tracker to do in one stage.
#[derive(Debug, Default, Clone, Copy, PartialEq, ZeroCopySend)]
#[repr(C)]
#[type_name("paracord::Command")]
pub struct Command {
    /// The stage this command is for (1 = the first stage).
    pub stage: u64,
    /// Joint state index the decision was made at.
    pub state: u64,
    /// Robot index in the table.
    pub robot: u32,
    /// One of [`command_kind`].
    pub kind: u32,
    /// Cell the robot is at when the stage begins.
    pub from_cell: u32,
    /// Cell the robot must be at when the stage ends.
    pub target_cell: u32,
    /// Pose at `target_cell`.
    pub x: f64,
    /// Pose at `target_cell`.
    pub y: f64,
    /// Pose at `target_cell`.
    pub theta: f64,
    /// Metres per second to move at.
    pub speed: f64,
    /// Stage length in seconds.
    pub dt: f64,
    /// Version of the table the decision came from.
    pub table_version: u64,
    /// Sequence number of the weights in force (0 = the table's defaults).
    pub weights_seq: u64,
    /// Nanoseconds from receiving the last progress report needed to sending this.
    pub decision_ns: u64,
    /// Wall-clock send time, ns since the Unix epoch.
    pub sent_ns: u64,
}

/// Progress status values.
pub mod progress_status {
    /// At a cell, the stage's command done.
    pub const DONE: u32 = 0;
    /// Executing a command.
    pub const MOVING: u32 = 1;
    /// Halted by a HALT_NOW command between cells.
    pub const HALTED: u32 = 2;
}

/// What a tracker reports when a stage ends (and when it starts up).
#[derive(Debug, Default, Clone, Copy, PartialEq, ZeroCopySend)]
#[repr(C)]
#[type_name("paracord::Progress")]
pub struct Progress {
    /// Last stage completed (0 = none yet).
    pub stage_done: u64,
    /// Robot index in the table.
    pub robot: u32,
    /// Cell reached at the end of `stage_done`.
    pub cell: u32,
    /// Cell the robot was at when `stage_done` began.
    pub prev_cell: u32,
    /// One of [`progress_status`].
    pub status: u32,
    /// Arc length along the path.
    pub arc: f64,
    /// Pose.
    pub x: f64,
    /// Pose.
    pub y: f64,
    /// Pose.
    pub theta: f64,
    /// Wall-clock send time, ns since the Unix epoch.
    pub sent_ns: u64,
}

/// A tracker's pose telemetry, sent while it moves.
#[derive(Debug, Default, Clone, Copy, PartialEq, ZeroCopySend)]
#[repr(C)]
#[type_name("paracord::PoseReport")]
pub struct PoseReport {
    /// Stage being executed.
    pub stage: u64,
    /// Robot index.
    pub robot: u32,
    /// Padding, always 0.
    pub reserved: u32,
    /// Arc length along the path.
    pub arc: f64,
    /// Pose.
    pub x: f64,
    /// Pose.
    pub y: f64,
    /// Pose.
    pub theta: f64,
    /// Wall-clock time of the pose, ns since the Unix epoch.
    pub t_ns: u64,
}

/// Control message kinds.
pub mod control_kind {
    /// New priorities, from stage `apply_at_stage` on.
    pub const WEIGHTS: u32 = 1;
    /// Halt every robot and exit.
    pub const STOP: u32 = 2;
    /// The publisher should load `path` and publish it as a new version.
    pub const REPLACE_TABLE: u32 = 3;
}

/// Largest stage number a message may carry: no run lasts 2^48 stages (at
/// dt = 1 ms, 8,900 years), and below it `stage + 1` never overflows.
/// Progress, commands and resumed commands past it are a foreign or buggy
/// peer's and are ignored.
pub const MAX_STAGE: u64 = 1 << 48;

/// Longest table path a REPLACE_TABLE message carries.
pub const MAX_PATH: usize = 512;

/// A fleet-wide control message.
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend)]
#[repr(C)]
#[type_name("paracord::Control")]
pub struct Control {
    /// Increases with every message from one sender; weights messages are
    /// ordered by (`apply_at_stage`, `seq`).
    pub seq: u64,
    /// First stage the new weights decide.
    pub apply_at_stage: u64,
    /// One of [`control_kind`].
    pub kind: u32,
    /// Number of weights used.
    pub count: u32,
    /// The weights, one per robot of the fleet, in scenario order.
    pub weights: [f64; MAX_WEIGHTS],
    /// Bytes of `path` used.
    pub path_len: u32,
    /// Padding, always 0.
    pub reserved: u32,
    /// UTF-8 path of a table file (REPLACE_TABLE).
    pub path: [u8; MAX_PATH],
}

impl Default for Control {
    fn default() -> Control {
        Control {
            seq: 0,
            apply_at_stage: 0,
            kind: 0,
            count: 0,
            weights: [0.0; MAX_WEIGHTS],
            path_len: 0,
            reserved: 0,
            path: [0; MAX_PATH],
        }
    }
}

/// Wall-clock nanoseconds since the Unix epoch (comparable across processes).
pub(crate) fn now_ns() -> u64 {
    std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map(|d| d.as_nanos() as u64)
        .unwrap_or(0)
}

/// Checks a fleet name: 1 to 48 of `A-Z a-z 0-9 _ -`.
pub(crate) fn check_fleet_name(fleet: &str) -> Result<(), FleetNameError> {
    if fleet.is_empty() || fleet.len() > 48 {
        return Err(FleetNameError::Length {
            fleet: fleet.to_string(),
        });
    }
    if let Some(c) = fleet
        .chars()
        .find(|c| !(c.is_ascii_alphanumeric() || *c == '_' || *c == '-'))
    {
        return Err(FleetNameError::Character {
            fleet: fleet.to_string(),
            c,
        });
    }
    Ok(())
}

/// Why a fleet name is unusable.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum FleetNameError {
    /// Empty, or longer than 48 characters.
    #[error("--fleet: must be 1 to 48 characters, got {fleet:?}")]
    Length {
        /// The name given.
        fleet: String,
    },
    /// A character outside `A-Z a-z 0-9 _ -`.
    #[error("--fleet: {fleet:?} has {c:?}; use letters, digits, '_' and '-'")]
    Character {
        /// The name given.
        fleet: String,
        /// The first character not allowed.
        c: char,
    },
}

/// Where iceoryx2 keeps its node and service files. On tmpfs, because the
/// default (`/tmp/iceoryx2`) may sit on a disk, and creating a node or
/// service there costs several fsyncs.
pub const ROOT_PATH: &[u8] = b"/dev/shm/paracord-iceoryx2/";

/// The environment variable that gives a process another iceoryx2 root
/// (`--ipc-root DIR` sets it, so the processes a command starts inherit it).
pub const IPC_ROOT_ENV: &str = "PARACORD_IPC_ROOT";

/// The longest iceoryx2 root accepted: iceoryx2 appends its own directories
/// and file names to it, within its 255-byte paths.
const MAX_IPC_ROOT: usize = 128;

/// An iceoryx2 root that cannot be used, named as it was given.
#[derive(Debug, thiserror::Error)]
#[error("{given} {dir:?}: {why}")]
pub struct IpcRootError {
    /// `--ipc-root` or `PARACORD_IPC_ROOT`.
    pub given: String,
    /// The directory given.
    pub dir: String,
    /// What is wrong with it.
    pub why: String,
}

/// Checks an iceoryx2 root given as `given` (`--ipc-root` or
/// [`IPC_ROOT_ENV`]) and creates the directory when it is missing; returns
/// it as [`config`] reads it (absolute, ending in `/`).
pub fn prepare_ipc_root(given: &str, dir: &std::path::Path) -> Result<String, IpcRootError> {
    let fail = |why: String| IpcRootError {
        given: given.to_string(),
        dir: dir.display().to_string(),
        why,
    };
    let Some(text) = dir.to_str() else {
        return Err(fail("must be valid UTF-8".into()));
    };
    if !dir.is_absolute() {
        return Err(fail(
            "must be an absolute path (e.g. /dev/shm/paracord-host-a)".into(),
        ));
    }
    let root = format!("{}/", text.trim_end_matches('/'));
    if root.len() > MAX_IPC_ROOT {
        return Err(fail(format!(
            "is {} bytes long; at most {MAX_IPC_ROOT} are supported",
            root.len()
        )));
    }
    if iceoryx2::prelude::Path::new(root.as_bytes()).is_err() {
        return Err(fail(
            "is not a path iceoryx2 accepts (letters, digits, '/', '.', '-', '_')".into(),
        ));
    }
    std::fs::create_dir_all(dir).map_err(|e| fail(format!("cannot create the directory: {e}")))?;
    Ok(root)
}

/// The iceoryx2 configuration every paracord process uses: the defaults with
/// [`ROOT_PATH`] as root, never a config file looked up from the working
/// directory. Under another root ([`IPC_ROOT_ENV`], checked by
/// [`prepare_ipc_root`] when the command starts) the shared-memory files
/// get a prefix of their own, derived from the root, so two roots never
/// share a segment even for services of the same name: each root is a
/// separate "host".
pub fn config() -> Config {
    config_for(std::env::var(IPC_ROOT_ENV).ok().as_deref())
}

/// The configuration of the processes under root `own` (as
/// [`prepare_ipc_root`] returns it; `None` or empty: the default root). A
/// process that watches several "hosts" on one machine (`demo --hosts`)
/// opens a node under each.
pub fn config_for(own: Option<&str>) -> Config {
    let mut config = Config::default();
    let own = own.filter(|r| !r.is_empty());
    let root = own.map_or(ROOT_PATH, str::as_bytes);
    if let Ok(path) = iceoryx2::prelude::Path::new(root) {
        config.global.set_root_path(&path);
    }
    if own.is_some() {
        let prefix = format!("pc{:08x}_", crate::model::scenario::fnv1a64(root) as u32);
        if let Ok(name) = iceoryx2::prelude::FileName::new(prefix.as_bytes()) {
            config.global.prefix = name;
        }
    }
    config
}

/// Creates this process's node, named `paracord.FLEET.ROLE`, with
/// termination signals handled from the start.
pub(crate) fn node(fleet: &str, role: &str) -> Result<Node<Svc>, IpcError> {
    node_with(fleet, role, &config())
}

/// Like [`node`], under the root of `config` ([`config_for`]).
pub(crate) fn node_with(fleet: &str, role: &str, config: &Config) -> Result<Node<Svc>, IpcError> {
    let name = format!("paracord.{fleet}.{role}");
    let node = NodeBuilder::new()
        .name(&NodeName::new(&name).map_err(iox(format!("node name {name:?}")))?)
        .config(config)
        .create::<Svc>()
        .map_err(iox(format!("creating node {name}")))?;
    // iceoryx2 installs its SIGINT/SIGTERM handler on the first wait; a zero
    // wait installs it now, so a signal during start-up exits cleanly too.
    node.wait(Duration::ZERO)
        .map_err(iox("termination requested during start-up"))?;
    Ok(node)
}

fn service_name(fleet: &str, rest: &str) -> Result<ServiceName, IpcError> {
    let name = format!("paracord/{fleet}/{rest}");
    ServiceName::new(&name).map_err(iox(format!("service name {name:?}")))
}

/// Processes that may open one of the fleet-wide services (events, table,
/// control) at once: an executor and a tracker for each robot of the
/// largest fleet ([`MAX_WEIGHTS`] robots), and room for the publisher, the
/// demo and the command-line tools beside them.
pub(crate) const FLEET_PORTS: usize = 2 * MAX_WEIGHTS + 16;

/// Subscribers of one robot's services (command, progress, pose): the
/// executors of its group ([`MAX_FLEET_ROBOTS`] at most: a coordinated
/// table's whole component), its tracker, and monitors.
const ROBOT_PORTS: usize = MAX_FLEET_ROBOTS + 8;

/// The fleet's wake-up service.
pub(crate) fn events(node: &Node<Svc>, fleet: &str) -> Result<event::PortFactory<Svc>, IpcError> {
    node.service_builder(&service_name(fleet, "events")?)
        .event()
        .max_listeners(FLEET_PORTS)
        .max_notifiers(FLEET_PORTS)
        .max_nodes(FLEET_PORTS)
        .notifier_dead_event(EV_PEER_DEAD)
        .open_or_create()
        .map_err(iox(format!("opening paracord/{fleet}/events")))
}

/// Table samples of one publisher a subscriber may hold at once: the table
/// an executor decides from and a newer version it is verifying (a third
/// waits in the subscriber's buffer until one of them is dropped).
const TABLE_BORROWS: usize = 2;

/// The table service.
pub type TableService = publish_subscribe::PortFactory<Svc, [u8], TableHeader>;

/// Opens (or creates) the fleet's table service.
pub fn table_service(node: &Node<Svc>, fleet: &str) -> Result<TableService, IpcError> {
    node.service_builder(&service_name(fleet, "table")?)
        .publish_subscribe::<[u8]>()
        .user_header::<TableHeader>()
        .history_size(1)
        .subscriber_max_buffer_size(1)
        .subscriber_max_borrowed_samples(TABLE_BORROWS)
        // Each version has its own port, and a swap briefly holds two: room
        // for a publisher daemon and one more (a test's foreign peer).
        .max_publishers(4)
        .max_subscribers(FLEET_PORTS)
        .max_nodes(FLEET_PORTS)
        .open_or_create()
        .map_err(iox(format!("opening paracord/{fleet}/table")))
}

/// A message service of up to `ports` subscribers and nodes.
fn message_service<T: Debug + ZeroCopySend + 'static>(
    node: &Node<Svc>,
    fleet: &str,
    rest: &str,
    history: usize,
    buffer: usize,
    ports: usize,
) -> Result<publish_subscribe::PortFactory<Svc, T, ()>, IpcError> {
    node.service_builder(&service_name(fleet, rest)?)
        .publish_subscribe::<T>()
        .history_size(history)
        .subscriber_max_buffer_size(buffer)
        .subscriber_max_borrowed_samples(2)
        .max_publishers(4)
        .max_subscribers(ports)
        .max_nodes(ports.max(64))
        .open_or_create()
        .map_err(iox(format!("opening paracord/{fleet}/{rest}")))
}

/// Opens the fleet's control service.
pub fn control_service(
    node: &Node<Svc>,
    fleet: &str,
) -> Result<publish_subscribe::PortFactory<Svc, Control, ()>, IpcError> {
    message_service(node, fleet, "control", 8, 16, FLEET_PORTS)
}

/// Opens robot `robot`'s command service.
pub fn command_service(
    node: &Node<Svc>,
    fleet: &str,
    robot: &str,
) -> Result<publish_subscribe::PortFactory<Svc, Command, ()>, IpcError> {
    message_service(node, fleet, &format!("robot/{robot}/command"), 1, 16, ROBOT_PORTS)
}

/// Opens robot `robot`'s progress service.
pub fn progress_service(
    node: &Node<Svc>,
    fleet: &str,
    robot: &str,
) -> Result<publish_subscribe::PortFactory<Svc, Progress, ()>, IpcError> {
    message_service(
        node,
        fleet,
        &format!("robot/{robot}/progress"),
        1,
        16,
        ROBOT_PORTS,
    )
}

/// Opens robot `robot`'s pose telemetry service.
pub fn pose_service(
    node: &Node<Svc>,
    fleet: &str,
    robot: &str,
) -> Result<publish_subscribe::PortFactory<Svc, PoseReport, ()>, IpcError> {
    message_service(node, fleet, &format!("robot/{robot}/pose"), 0, 256, ROBOT_PORTS)
}

/// A publisher of one message type with the fleet notifier beside it.
pub struct Sender<T: Debug + ZeroCopySend + Copy + 'static> {
    _service: publish_subscribe::PortFactory<Svc, T, ()>,
    publisher: Publisher<Svc, T, ()>,
    what: &'static str,
}

impl<T: Debug + ZeroCopySend + Copy + 'static> Sender<T> {
    /// A publisher on `service`.
    pub fn new(
        service: publish_subscribe::PortFactory<Svc, T, ()>,
        what: &'static str,
    ) -> Result<Self, IpcError> {
        // A port's data segment is sparse: iceoryx2 sizes it for a sample
        // in every place one can be (each subscriber's buffer), but
        // only samples in flight touch pages, well under SHM_SMALL for these
        // messages. Without that room the process would die of SIGBUS at
        // some later send instead of being told now.
        check_shm_room(&format!("creating the {what} publisher in {SHM_DIR}"), SHM_SMALL)?;
        let publisher = service
            .publisher_builder()
            .create()
            .map_err(iox(format!("creating the {what} publisher")))?;
        Ok(Sender {
            _service: service,
            publisher,
            what,
        })
    }

    /// Sends one message (copied into shared memory).
    pub fn send(&self, msg: T) -> Result<(), IpcError> {
        self.publisher
            .send_copy(msg)
            .map(|_| ())
            .map_err(iox2("sending", self.what))
    }

    /// The publisher's id, as [`Receiver::drain_with_origin`] reports it.
    #[cfg_attr(not(feature = "zenoh"), allow(dead_code))]
    pub(crate) fn id(&self) -> iceoryx2::identifiers::UniquePublisherId {
        self.publisher.id()
    }

    /// Delivers history to subscribers that joined since the last send.
    pub fn update_connections(&self) -> Result<(), IpcError> {
        use iceoryx2::port::update_connections::UpdateConnections;
        self.publisher
            .update_connections()
            .map_err(iox2("updating the connections of", self.what))
    }
}

/// A subscriber of one message type.
pub struct Receiver<T: Debug + ZeroCopySend + Copy + 'static> {
    _service: publish_subscribe::PortFactory<Svc, T, ()>,
    subscriber: Subscriber<Svc, T, ()>,
    what: &'static str,
}

impl<T: Debug + ZeroCopySend + Copy + 'static> Receiver<T> {
    /// A subscriber on `service`.
    pub fn new(
        service: publish_subscribe::PortFactory<Svc, T, ()>,
        what: &'static str,
    ) -> Result<Self, IpcError> {
        let subscriber = service
            .subscriber_builder()
            .create()
            .map_err(iox(format!("creating the {what} subscriber")))?;
        Ok(Receiver {
            _service: service,
            subscriber,
            what,
        })
    }

    /// Hands every waiting message to `f`, oldest first.
    pub fn drain(&self, mut f: impl FnMut(T)) -> Result<(), IpcError> {
        loop {
            match self.subscriber.receive() {
                Ok(Some(s)) => f(*s.payload()),
                Ok(None) => return Ok(()),
                Err(e) => return Err(iox2("receiving", self.what)(e)),
            }
        }
    }

    /// Like [`drain`](Self::drain), with the id of the publisher each
    /// message came from (a bridge tells its own messages from others' so).
    #[cfg_attr(not(feature = "zenoh"), allow(dead_code))]
    pub(crate) fn drain_with_origin(
        &self,
        mut f: impl FnMut(iceoryx2::identifiers::UniquePublisherId, T),
    ) -> Result<(), IpcError> {
        loop {
            match self.subscriber.receive() {
                Ok(Some(s)) => f(s.origin(), *s.payload()),
                Ok(None) => return Ok(()),
                Err(e) => return Err(iox2("receiving", self.what)(e)),
            }
        }
    }
}

/// The fleet's wake-up service: one listener to wait on, one notifier to wake others.
pub struct Wakeup {
    _service: event::PortFactory<Svc>,
    /// What this process waits on.
    pub listener: Listener<Svc>,
    notifier: Notifier<Svc>,
}

impl Wakeup {
    /// Opens the fleet's events service with a listener and a notifier.
    pub fn new(node: &Node<Svc>, fleet: &str) -> Result<Wakeup, IpcError> {
        let service = events(node, fleet)?;
        let listener = service
            .listener_builder()
            .create()
            .map_err(iox("creating the event listener"))?;
        let notifier = service
            .notifier_builder()
            .create()
            .map_err(iox("creating the event notifier"))?;
        Ok(Wakeup {
            _service: service,
            listener,
            notifier,
        })
    }

    /// Wakes every process of the fleet with `id`.
    pub fn notify(&self, id: EventId) -> Result<(), IpcError> {
        self.notifier
            .notify_with_custom_event_id(id)
            .map(|_| ())
            .map_err(iox("notifying the fleet"))
    }

    /// Consumes pending wake-ups; returns whether one of them was `id`.
    pub(crate) fn drain(&self, id: EventId) -> Result<bool, IpcError> {
        let mut seen = false;
        self.listener
            .try_wait(|a| seen |= a.id == id)
            .map_err(iox("reading fleet events"))?;
        Ok(seen)
    }
}

/// Removes the resources of dead paracord processes (any node iceoryx2 sees
/// as dead); returns how many were cleaned.
pub(crate) fn clean_dead_nodes(node: &Node<Svc>) -> usize {
    node.try_cleanup_dead_nodes().cleanups as usize
}

/// The roles (`exec.east`, `track.east`, ...) of the live nodes of `fleet`.
pub fn live_roles(fleet: &str) -> Vec<String> {
    let prefix = format!("paracord.{fleet}.");
    let mut roles = Vec::new();
    let _ = Node::<Svc>::list(&config(), |state| {
        if let NodeState::Alive(view) = state {
            if let Some(d) = iceoryx2::node::NodeView::details(&view) {
                if let Some(role) = d.name().as_str().strip_prefix(&prefix) {
                    roles.push(role.to_string());
                }
            }
        }
        CallbackProgression::Continue
    });
    roles
}

/// Whether a node named `paracord.FLEET.ROLE` is alive.
pub fn node_alive(fleet: &str, role: &str) -> bool {
    live_roles(fleet).iter().any(|r| r == role)
}

/// Where POSIX shared memory lives on Linux, and so every iceoryx2 segment.
pub const SHM_DIR: &str = "/dev/shm";

/// Room the small services of one process may take in `/dev/shm` beside
/// what it publishes: its node and service files and connection queues.
const SHM_SMALL: u64 = 256 * 1024;

/// What a table of `len` bytes costs in `/dev/shm` when published: its
/// sample's pages (the table and iceoryx2's sample header) plus
/// [`SHM_SMALL`].
pub fn table_shm_bytes(len: usize) -> u64 {
    (len as u64 + 4096).div_ceil(4096) * 4096 + SHM_SMALL
}

/// Refuses to start a daemon (`what`) on a `/dev/shm` without the room its
/// own ports take ([`SHM_SMALL`]), before it waits for anything.
pub fn check_room_to_start(what: &str) -> Result<(), IpcError> {
    check_shm_room(what, SHM_SMALL)
}

/// Free bytes in `/dev/shm`, or `None` when they cannot be read.
fn shm_free() -> Option<u64> {
    let fs = rustix::fs::statvfs(SHM_DIR).ok()?;
    Some(fs.f_bavail.saturating_mul(fs.f_frsize))
}

/// Refuses `what` when it needs more than the free space of `/dev/shm`
/// (writing into a full tmpfs kills the writer with SIGBUS mid-copy), naming
/// both figures and how to give it more. When the free space cannot be
/// read, it goes ahead.
pub fn check_shm_room(what: &str, needed: u64) -> Result<(), IpcError> {
    let Some(available) = shm_free() else {
        return Ok(());
    };
    if available < needed {
        return Err(IpcError {
            what: what.to_string(),
            detail: format!(
                "it needs about {needed} bytes of shared memory and {SHM_DIR} has {available} free; give it more room \
                 (in a container: docker run --shm-size=SIZE, or mount a larger tmpfs on {SHM_DIR})"
            ),
        });
    }
    Ok(())
}

/// Publishes the fleet's table. Each version gets its own publisher port
/// whose shared-memory segment holds exactly that one sample, kept as the
/// port's history for subscribers that come later; the previous version's
/// port is dropped once the new version is sent. So a published table costs
/// one table of `/dev/shm` (two while executors still hold the previous
/// version during a swap), never the worst case iceoryx2 would preallocate
/// for every subscriber's buffer (74 samples of the table's size with this
/// service's settings). Subscribers that still hold the previous version
/// keep it mapped until they drop it; the pages are freed then.
pub struct TablePublisher {
    service: TableService,
    node_name: String,
    current: std::cell::RefCell<Option<Publisher<Svc, [u8], TableHeader>>>,
}

impl TablePublisher {
    /// A table publisher for `fleet`. No shared memory is taken until the
    /// first [`publish`](Self::publish).
    pub fn new(node: &Node<Svc>, fleet: &str) -> Result<TablePublisher, IpcError> {
        Ok(TablePublisher {
            service: table_service(node, fleet)?,
            node_name: node.name().as_str().to_string(),
            current: std::cell::RefCell::new(None),
        })
    }

    /// Copies `bytes` into a sample of a new port sized for exactly them and
    /// sends it as table `version` of the scenario with hash
    /// `scenario_hash`; the previous version's port is dropped after. The
    /// bytes are sent as given: the subscribers check them. The caller
    /// wakes the fleet ([`EV_TABLE`]). Refused, with nothing sent and the
    /// previous version still served, when `/dev/shm` lacks the room.
    pub fn publish(&self, bytes: &[u8], version: u64, scenario_hash: u64) -> Result<(), IpcError> {
        // Writing a sample into a full tmpfs kills the writer with SIGBUS:
        // say so first, naming the bytes.
        check_shm_room(
            &format!("publishing a {}-byte table into {SHM_DIR}", bytes.len()),
            table_shm_bytes(bytes.len()),
        )?;
        let publisher = self
            .service
            .publisher_builder()
            .initial_max_slice_len(bytes.len().max(1))
            .allocation_strategy(AllocationStrategy::Static)
            .max_loaned_samples(1)
            // One version is one sample: every subscriber's buffer and
            // borrow refer to it, and the next version comes from a new port.
            .override_sample_preallocation(|_| 1)
            .create()
            .map_err(iox(format!("creating the table publisher of {}", self.node_name)))?;
        let sample = publisher
            .loan_slice_uninit(bytes.len())
            .map_err(iox("loaning shared memory for the table"))?;
        let mut sample = sample.write_from_slice(bytes);
        *sample.user_header_mut() = TableHeader {
            version,
            len: bytes.len() as u64,
            scenario_hash,
            published_ns: now_ns(),
        };
        sample.send().map_err(iox("sending the table"))?;
        // The previous version's port goes only now: a subscriber never
        // finds the service without a table while a publisher runs.
        *self.current.borrow_mut() = Some(publisher);
        Ok(())
    }

    /// Delivers the history (the newest table) to subscribers that joined
    /// since the last call.
    pub fn update_connections(&self) -> Result<(), IpcError> {
        use iceoryx2::port::update_connections::UpdateConnections;
        match &*self.current.borrow() {
            Some(p) => p.update_connections().map_err(iox("updating table connections")),
            None => Ok(()),
        }
    }
}

/// A table received over shared memory and held in place: the sample keeps
/// the bytes mapped, the layout describes them. The sample holds one table
/// or a table set; the attached table is the one of the group of the robot
/// the receiver was made for (the first group for any other receiver). Its
/// header and metadata checksums (every group's) were verified when it was
/// received; its body checksum is verified by [`AttachedTable::check_body`].
pub(crate) struct AttachedTable {
    sample: iceoryx2::sample::Sample<Svc, [u8], TableHeader>,
    fleet: crate::table::FleetLayout,
    group: usize,
}

impl AttachedTable {
    /// The version number the publisher gave it.
    pub(crate) fn version(&self) -> u64 {
        self.sample.user_header().version
    }

    /// The parsed header and metadata of the group's table.
    pub(crate) fn layout(&self) -> &crate::table::TableLayout {
        &self.fleet.groups()[self.group].layout
    }

    /// The whole sample's layout: one table or a table set.
    pub(crate) fn fleet(&self) -> &crate::table::FleetLayout {
        &self.fleet
    }

    /// Which of the fleet's groups this table is.
    pub(crate) fn group(&self) -> usize {
        self.group
    }

    /// A lookup view of the group's table in shared memory. Allocates nothing.
    pub(crate) fn view(&self) -> Result<crate::table::TableView<'_>, crate::table::TableLoadError> {
        self.fleet.view(self.sample.payload(), self.group)
    }

    /// The raw bytes in shared memory (the whole sample).
    pub(crate) fn bytes(&self) -> &[u8] {
        self.sample.payload()
    }

    /// Starts verifying the group's body checksum, to be advanced by
    /// [`check_body`](Self::check_body).
    pub(crate) fn body_check(&self) -> BodyCheck {
        // Where the group's table lies and its body starts were checked
        // when the sample was parsed.
        let range = self.fleet.groups()[self.group].range.clone();
        let (body, stored) = self.layout().body();
        BodyCheck {
            hasher: crc32fast::Hasher::new(),
            next: range.start + body,
            end: range.end,
            stored,
            started: std::time::Instant::now(),
        }
    }

    /// Checksums up to `budget` more bytes of the body. `None` while bytes
    /// remain; then `Ok` with the time the whole check took, or the refusal
    /// naming this version and the checksum that failed.
    pub(crate) fn check_body(
        &self,
        check: &mut BodyCheck,
        budget: usize,
    ) -> Option<Result<Duration, RefusedTable>> {
        let version = self.version();
        let bytes = self.bytes();
        let end = check.next.saturating_add(budget.max(1)).min(check.end);
        check.hasher.update(&bytes[check.next.min(end)..end]);
        check.next = end;
        if end < check.end {
            return None;
        }
        let computed = std::mem::take(&mut check.hasher).finalize();
        Some(if computed == check.stored {
            Ok(check.started.elapsed())
        } else {
            Err(RefusedTable {
                version,
                source: crate::table::TableLoadError::Checksum {
                    part: "body",
                    stored: check.stored,
                    computed,
                },
            })
        })
    }
}

/// The body checksum of an [`AttachedTable`] being computed a slice at a
/// time, so that the executor keeps draining its messages (and deciding from
/// the table it already has) meanwhile.
pub(crate) struct BodyCheck {
    hasher: crc32fast::Hasher,
    /// Next byte of the sample to hash.
    next: usize,
    /// End of the group's table in the sample.
    end: usize,
    /// The body checksum stored in the group's table header.
    stored: u32,
    started: std::time::Instant,
}

/// Why a received table sample was refused.
#[derive(Debug, thiserror::Error)]
#[error("table version {version} refused: {source}")]
pub(crate) struct RefusedTable {
    /// Version in the sample header.
    pub version: u64,
    /// What was wrong with it.
    pub source: crate::table::TableLoadError,
}

/// A subscriber to the fleet's table.
pub(crate) struct TableReceiver {
    _service: TableService,
    subscriber: Subscriber<Svc, [u8], TableHeader>,
    /// The robot whose group's table is attached from a table set.
    robot: Option<String>,
}

impl TableReceiver {
    /// Subscribes to the table of `fleet`, for robot `robot`: from a table
    /// set, the table of its group is attached.
    pub(crate) fn for_robot(node: &Node<Svc>, fleet: &str, robot: &str) -> Result<TableReceiver, IpcError> {
        let mut r = TableReceiver::new(node, fleet)?;
        r.robot = Some(robot.to_string());
        Ok(r)
    }

    /// Subscribes to the table of `fleet`.
    pub(crate) fn new(node: &Node<Svc>, fleet: &str) -> Result<TableReceiver, IpcError> {
        let service = table_service(node, fleet)?;
        let subscriber = service
            .subscriber_builder()
            .buffer_size(1)
            .create()
            .map_err(iox("creating the table subscriber"))?;
        Ok(TableReceiver {
            _service: service,
            subscriber,
            robot: None,
        })
    }

    /// Waits until a usable table arrives, asking publishers for their
    /// history now and then. After every wake-up without one, `idle` is
    /// told how long it has waited and which sample (if any) was refused;
    /// it returns true to give up. `None` when `idle` gave up or a
    /// termination signal arrived.
    pub(crate) fn wait_for<E: From<IpcError>>(
        &self,
        wake: &Wakeup,
        mut idle: impl FnMut(Duration, Option<&RefusedTable>) -> Result<bool, E>,
    ) -> Result<Option<AttachedTable>, E> {
        wake.notify(EV_HELLO)?;
        let start = std::time::Instant::now();
        let mut asked = start;
        loop {
            let refused = match self.poll()? {
                Some(Ok(t)) => return Ok(Some(t)),
                Some(Err(r)) => Some(r),
                None => None,
            };
            if idle(start.elapsed(), refused.as_ref())? {
                return Ok(None);
            }
            if wake.wait(Duration::from_millis(100))?.signal {
                return Ok(None);
            }
            if asked.elapsed() > Duration::from_secs(1) {
                // A publisher that started after us answers a new hello.
                wake.notify(EV_HELLO)?;
                asked = std::time::Instant::now();
            }
        }
    }

    /// A table sample that arrived since the last call (each publisher's
    /// newest: the subscriber buffers one per publisher), checked in time
    /// independent of its size: the header and metadata (with their
    /// checksums) and the section bounds, and that the sample header agrees
    /// with them. The body checksum is left to [`AttachedTable::check_body`].
    ///
    /// One sample per call: holding one while receiving the next could
    /// exceed the samples of one publisher a subscriber may hold
    /// ([`TABLE_BORROWS`]; the caller may hold some already). While it holds
    /// as many as that of every publisher that sent one, nothing is received:
    /// the newest sample waits in the buffer until the caller drops one.
    pub(crate) fn poll(&self) -> Result<Option<Result<AttachedTable, RefusedTable>>, IpcError> {
        let received = match self.subscriber.receive() {
            Ok(s) => s,
            Err(iceoryx2::port::ReceiveError::ExceedsMaxBorrows) => None,
            Err(e) => return Err(iox("receiving the table")(e)),
        };
        Ok(received.map(|sample| {
            let header = *sample.user_header();
            let refuse = |source| RefusedTable {
                version: header.version,
                source,
            };
            let fleet = crate::table::FleetLayout::parse(sample.payload()).map_err(refuse)?;
            let inconsistent = |what: String| refuse(crate::table::TableLoadError::Inconsistent(what));
            if header.len != sample.payload().len() as u64 {
                return Err(inconsistent(format!(
                    "the sample header says {} bytes, the sample has {}",
                    header.len,
                    sample.payload().len()
                )));
            }
            if header.scenario_hash != fleet.scenario_hash() {
                return Err(inconsistent(format!(
                    "the sample header names scenario hash {:016x}, the table's is {:016x}",
                    header.scenario_hash,
                    fleet.scenario_hash()
                )));
            }
            // A robot in no group is told so by the executor, which names
            // the robots of the table it has.
            let group = self.robot.as_deref().and_then(|r| fleet.group_of(r)).unwrap_or(0);
            Ok(AttachedTable { sample, fleet, group })
        }))
    }
}

/// What ended a [`Wakeup::wait`].
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Woke {
    /// SIGINT or SIGTERM arrived.
    pub signal: bool,
    /// Someone announced new subscribers ([`EV_HELLO`]): publishers should
    /// deliver their history.
    pub hello: bool,
}

impl Wakeup {
    /// Waits on the fleet listener for up to `timeout` (zero: does not wait)
    /// and consumes the wake-ups that arrived. Waiting on the listener itself rather than a
    /// wait set allocates nothing, so it can sit on a per-stage path.
    pub fn wait(&self, timeout: Duration) -> Result<Woke, IpcError> {
        let mut woke = Woke::default();
        let r = if timeout.is_zero() {
            self.listener.try_wait(|a| woke.hello |= a.id == EV_HELLO)
        } else {
            self.listener
                .timed_wait(|a| woke.hello |= a.id == EV_HELLO, timeout)
        };
        woke.signal = iceoryx2_bb_posix::signal::SignalHandler::termination_requested();
        if woke.signal {
            return Ok(woke);
        }
        r.map(|_| woke).map_err(iox("waiting for fleet events"))
    }

    /// Consumes every pending wake-up.
    pub fn drain_all(&self) -> Result<(), IpcError> {
        self.listener
            .try_wait(|_| {})
            .map(|_| ())
            .map_err(iox("reading fleet events"))
    }
}
