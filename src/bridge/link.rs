//! The bridge daemon over Zenoh (`--features zenoh`).
//!
//! Two threads, each with its own iceoryx2 node:
//! - **out** (the calling thread) waits on the fleet's events, drains this
//!   host's progress, pose and control services and puts every message that
//!   did not come from the bridge itself on Zenoh, under
//!   `paracord/FLEET/KIND/HOST[/ROBOT]` (ROBOT is the robot's index in the
//!   fleet: both hosts run the same table). Every second it also announces
//!   the host ([`Hello`]) and re-sends each of its own robots' latest
//!   progress and the newest weights it knows, so a host that was cut off
//!   or joined late catches up.
//! - **in** receives the other hosts' messages, judges them ([`Peers`]) and
//!   publishes those let in on this host's services, waking the fleet.
//!
//! A message keeps its stage numbers end to end, so a late, repeated or
//! reordered one is harmless: the executors order reports by stage.

use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{mpsc, Arc, Mutex};
use std::time::{Duration, Instant};

use iceoryx2::identifiers::UniquePublisherId;
use zenoh::qos::CongestionControl;
use zenoh::sample::Locality;
use zenoh::Wait;

use super::peers::{PeerNote, Peers, TableId, Verdict};
use super::wire::{self, Body, Envelope, Hello};
use super::{BridgeError, BridgeOptions, BridgeReport, Counts, Dropped, PeerReport};
use crate::fleet::ipc::{
    self, control_kind, Control, PoseReport, Progress, Receiver, Sender, TableReceiver, Wakeup,
};

fn say(host: &str, msg: std::fmt::Arguments<'_>) {
    eprintln!("paracord bridge {host}: {msg}");
}

pub(super) fn zerr<E: std::fmt::Display>(what: impl Into<String>) -> impl FnOnce(E) -> BridgeError {
    move |e| BridgeError::Zenoh {
        what: what.into(),
        detail: e.to_string(),
    }
}

/// How often a bridge announces itself and re-sends its state.
const RESEND: Duration = Duration::from_secs(1);

/// Weight changes re-sent (the newest, by stage and sequence).
const WEIGHTS_KEPT: usize = 8;

/// Counters both threads add to.
#[derive(Default)]
struct Stats {
    sent: [AtomicU64; 4],
    received: [AtomicU64; 4],
    foreign_table: AtomicU64,
    repeats: AtomicU64,
    invalid: AtomicU64,
    malformed: AtomicU64,
    cut: AtomicU64,
    /// Send → publication here of first-time progress reports, ns (bounded).
    latency_ns: Mutex<Vec<u64>>,
}

/// Latency samples kept (a day of a 20-robot fleet at 10 stages a second is more; the first ones are kept).
const LATENCY_SAMPLES: usize = 1 << 20;

fn slot(kind: u8) -> usize {
    (kind as usize).saturating_sub(1).min(3)
}

fn counts(a: &[AtomicU64; 4]) -> Counts {
    let g = |i: usize| a[i].load(Ordering::Relaxed);
    Counts {
        progress: g(0),
        pose: g(1),
        control: g(2),
        hello: g(3),
    }
}

/// What the bridge's threads share.
pub(super) struct Shared {
    /// Who the other hosts are, and this host's table (set by the out thread only).
    pub(super) peers: Mutex<Peers>,
    stats: Stats,
    /// Set when the bridge exits: the other threads end.
    pub(super) quit: AtomicBool,
    /// The `--cut-link` plan: (stage, length).
    cut_plan: Option<(u64, Duration)>,
    /// The cut, once it has begun.
    cut_window: Mutex<Option<(Instant, Instant)>>,
    /// Set by the in thread when a host joins (or comes back): the out
    /// thread then re-sends this host's state at once instead of within
    /// [`RESEND`].
    resend_now: AtomicBool,
    /// The one time origin of the peers' bookkeeping (heard, silent).
    started: Instant,
}

impl Shared {
    fn cut_active(&self) -> bool {
        let now = Instant::now();
        self.cut_window
            .lock()
            .map(|w| w.is_some_and(|(a, b)| a <= now && now < b))
            .unwrap_or(false)
    }
}

/// The Zenoh configuration of a bridge (and of `publish --fetch`): peer
/// mode, the given endpoints (listening on none when none are given), and
/// without a file no multicast scouting.
pub(super) fn zenoh_config(opts: &BridgeOptions) -> Result<zenoh::Config, BridgeError> {
    let mut config = match &opts.zenoh_config {
        Some(p) => zenoh::Config::from_file(p).map_err(|e| BridgeError::Flag {
            flag: "--zenoh-config",
            value: p.display().to_string(),
            why: e.to_string(),
        })?,
        None => {
            let mut c = zenoh::Config::default();
            // Peers meet only where they are told to: no multicast scouting.
            c.insert_json5("scouting/multicast/enabled", "false")
                .map_err(zerr("configuring Zenoh"))?;
            c
        }
    };
    config
        .insert_json5("mode", "\"peer\"")
        .map_err(zerr("configuring Zenoh"))?;
    let list = |v: &[String]| serde_json::to_string(v).unwrap_or_else(|_| "[]".into());
    if !opts.listen.is_empty() || opts.zenoh_config.is_none() {
        config
            .insert_json5("listen/endpoints", &list(&opts.listen))
            .map_err(zerr("configuring Zenoh (--listen)"))?;
    }
    if !opts.connect.is_empty() {
        config
            .insert_json5("connect/endpoints", &list(&opts.connect))
            .map_err(zerr("configuring Zenoh (--connect)"))?;
    }
    Ok(config)
}

fn table_id(table: &ipc::AttachedTable) -> TableId {
    let meta = table.fleet().fleet_meta();
    TableId {
        scenario: meta.scenario.clone(),
        scenario_hash: table.fleet().scenario_hash(),
        crc: crc32fast::hash(table.bytes()),
        version: table.version(),
        len: table.bytes().len() as u64,
    }
}

/// Waits for this host's table and verifies its body; `None` on STOP or a signal.
fn local_table(
    opts: &BridgeOptions,
    wake: &Wakeup,
    tables: &TableReceiver,
    control: &Receiver<Control>,
) -> Result<Option<ipc::AttachedTable>, BridgeError> {
    let mut told = Duration::from_secs(2);
    loop {
        let mut stopped = false;
        let table = tables.wait_for(wake, |waited, refused| {
            if let Some(r) = refused {
                say(&opts.host, format_args!("{r}; waiting for a valid table"));
            }
            if waited >= told {
                say(
                    &opts.host,
                    format_args!(
                        "waiting for this host's table of fleet {:?} (is `paracord publish TABLE --fleet {}` running here?)",
                        opts.fleet, opts.fleet
                    ),
                );
                told = waited + Duration::from_secs(10);
            }
            control.drain(|c| stopped |= c.kind == control_kind::STOP)?;
            Ok::<_, BridgeError>(stopped)
        })?;
        let Some(table) = table else { return Ok(None) };
        let mut check = table.body_check();
        match table.check_body(&mut check, usize::MAX) {
            Some(Ok(_)) => return Ok(Some(table)),
            Some(Err(r)) => say(&opts.host, format_args!("{r}; waiting for a valid table")),
            None => unreachable!("an unlimited budget checks the whole body"),
        }
    }
}

pub(super) fn run(opts: &BridgeOptions) -> Result<BridgeReport, BridgeError> {
    let host = opts.host.clone();
    let fleet = opts.fleet.clone();
    ipc::check_room_to_start(&format!("starting the bridge of host {host}"))?;
    let node = ipc::node(&fleet, &format!("bridge.{host}"))?;
    let wake = Wakeup::new(&node, &fleet)?;
    let tables = TableReceiver::new(&node, &fleet)?;
    let control = Receiver::<Control>::new(ipc::control_service(&node, &fleet)?, "control")?;
    let mut report = BridgeReport {
        host: host.clone(),
        fleet: fleet.clone(),
        ..BridgeReport::default()
    };

    // 1. This host's table: what the other hosts must agree with.
    let Some(mut table) = local_table(opts, &wake, &tables, &control)? else {
        return Ok(report);
    };
    let ours = table_id(&table);
    let names: Vec<String> = table
        .fleet()
        .robot_names()
        .iter()
        .map(|s| s.to_string())
        .collect();
    say(
        &host,
        format_args!("this host runs {ours} ({} robots)", names.len()),
    );

    // 2. Zenoh (its own log lines on stderr when RUST_LOG asks for them,
    // e.g. RUST_LOG=zenoh=info).
    zenoh::try_init_log_from_env();
    let session = zenoh::open(zenoh_config(opts)?)
        .wait()
        .map_err(zerr("opening the Zenoh session"))?;
    let subscriber = session
        .declare_subscriber(format!("paracord/{fleet}/**"))
        .allowed_origin(Locality::Remote)
        .wait()
        .map_err(zerr("subscribing to the other hosts"))?;
    say(
        &host,
        format_args!(
            "Zenoh peer {} listening on [{}], connecting to [{}]",
            session.zid(),
            opts.listen.join(", "),
            opts.connect.join(", ")
        ),
    );

    // The out thread keeps its own copy of this host's table id (it alone
    // changes it) and hands each new one to the peers.
    let mut id = ours.clone();
    let shared = Arc::new(Shared {
        peers: Mutex::new(Peers::new(ours, names.clone())),
        stats: Stats::default(),
        quit: AtomicBool::new(false),
        cut_plan: opts.cut.map(|(s, ms)| (s, Duration::from_millis(ms))),
        cut_window: Mutex::new(None),
        resend_now: AtomicBool::new(false),
        started: Instant::now(),
    });
    let (peers, stats) = (&shared.peers, &shared.stats);

    // 3. The in thread, with its own node and publishers.
    let (ids_tx, ids_rx) = mpsc::channel();
    let inbound = {
        let shared = shared.clone();
        let (host, fleet, names) = (host.clone(), fleet.clone(), names.clone());
        std::thread::Builder::new()
            .name("bridge-in".into())
            .spawn(move || inbound(&host, &fleet, &names, subscriber, &shared, ids_tx))
            .map_err(|e| BridgeError::Zenoh {
                what: "starting the receiving thread".into(),
                detail: e.to_string(),
            })?
    };
    let own: Vec<UniquePublisherId> = match ids_rx.recv() {
        Ok(Ok(ids)) => ids,
        Ok(Err(e)) => return Err(e),
        Err(_) => {
            return Err(inbound
                .join()
                .ok()
                .and_then(Result::err)
                .unwrap_or(BridgeError::Zenoh {
                    what: "starting the receiving thread".into(),
                    detail: "it ended at once".into(),
                }))
        }
    };

    // The table, to hosts that lack its file (`publish --fetch`).
    let server = {
        let (session, fleet, host, shared) = (session.clone(), fleet.clone(), host.clone(), shared.clone());
        std::thread::Builder::new()
            .name("bridge-table".into())
            .spawn(move || super::table_share::serve(session, fleet, host, &shared))
            .map_err(|e| BridgeError::Zenoh {
                what: "starting the table server thread".into(),
                detail: e.to_string(),
            })?
    };

    // 4. The out loop.
    let mut progress = Vec::with_capacity(names.len());
    let mut poses = Vec::with_capacity(names.len());
    for n in &names {
        progress.push(Receiver::<Progress>::new(
            ipc::progress_service(&node, &fleet, n)?,
            "progress",
        )?);
        poses.push(Receiver::<PoseReport>::new(
            ipc::pose_service(&node, &fleet, n)?,
            "pose",
        )?);
    }
    wake.notify(ipc::EV_HELLO)?;
    let out = Out {
        session: &session,
        host: &host,
        fleet: &fleet,
        shared: &shared,
    };
    let mut latest: Vec<Option<Progress>> = vec![None; names.len()];
    let mut weights: Vec<Control> = Vec::new();
    let mut last_resend: Option<Instant> = None;
    let mut stop = false;
    let mut failed: Option<BridgeError> = None;
    let mut was_cut = false;
    while !stop {
        let woke = wake.wait(Duration::from_millis(100))?;
        if woke.signal {
            break;
        }
        // The receiving thread ends only on quit or on an error: without it
        // this host would hear no other, so the bridge stops and says why.
        if inbound.is_finished() {
            break;
        }
        control.drain_with_origin(|origin, c| {
            stop |= c.kind == control_kind::STOP;
            if c.kind == control_kind::WEIGHTS && !weights.contains(&c) {
                weights.push(c);
                weights.sort_by_key(|w| (w.apply_at_stage, w.seq));
                if weights.len() > WEIGHTS_KEPT {
                    weights.remove(0);
                }
            }
            if !own.contains(&origin) {
                if let Ok(mut p) = peers.lock() {
                    p.control_here(&c);
                }
                out.put("control", None, &id, Body::Control(Box::new(c)), &mut failed);
            }
        })?;
        for (i, rx) in progress.iter().enumerate() {
            rx.drain_with_origin(|origin, p| {
                if own.contains(&origin) {
                    return;
                }
                if let Ok(mut peers) = peers.lock() {
                    peers.seen_here(i, &p);
                }
                if let Some((stage, ms)) = shared.cut_plan {
                    if p.stage_done >= stage {
                        if let Ok(mut w) = shared.cut_window.lock() {
                            if w.is_none() {
                                let now = Instant::now();
                                *w = Some((now, now + ms));
                                say(
                                    &host,
                                    format_args!(
                                        "--cut-link: dropping everything sent and received for {} ms (robot {} finished stage {})",
                                        ms.as_millis(),
                                        names[i],
                                        p.stage_done
                                    ),
                                );
                            }
                        }
                    }
                }
                latest[i] = Some(p);
                out.put("progress", Some(i), &id, Body::Progress(p), &mut failed);
            })?;
        }
        for (i, rx) in poses.iter().enumerate() {
            rx.drain_with_origin(|origin, p| {
                if !own.contains(&origin) {
                    out.put("pose", Some(i), &id, Body::Pose(p), &mut failed);
                }
            })?;
        }
        if let Some(new) = tables.poll()? {
            match new {
                Ok(t) if t.version() > table.version() => {
                    let mut check = t.body_check();
                    if let Some(Ok(_)) = t.check_body(&mut check, usize::MAX) {
                        id = table_id(&t);
                        say(
                            &host,
                            format_args!("this host now runs table version {}: {id}", id.version),
                        );
                        if let Ok(mut p) = peers.lock() {
                            p.set_ours(id.clone());
                        }
                        table = t;
                    }
                }
                Ok(_) => {}
                Err(r) => say(
                    &host,
                    format_args!("{r}; keeping table version {}", table.version()),
                ),
            }
        }
        // A link back from a cut, or a host new or back: they need this
        // host's state now.
        let is_cut = shared.cut_active();
        if (was_cut && !is_cut) || shared.resend_now.swap(false, Ordering::Relaxed) {
            last_resend = None;
        }
        was_cut = is_cut;
        if last_resend.is_none_or(|t| t.elapsed() >= RESEND) {
            last_resend = Some(Instant::now());
            let robots: Vec<String> = (0..names.len())
                .filter(|&i| latest[i].is_some())
                .map(|i| names[i].clone())
                .collect();
            let hello = Hello {
                table_version: id.version,
                table_len: id.len,
                scenario: id.scenario.clone(),
                robots,
            };
            out.put("hello", None, &id, Body::Hello(hello), &mut failed);
            for (i, p) in latest.iter().enumerate() {
                if let Some(p) = p {
                    out.put("progress", Some(i), &id, Body::Progress(*p), &mut failed);
                }
            }
            for w in &weights {
                out.put("control", None, &id, Body::Control(Box::new(*w)), &mut failed);
            }
            if let Ok(mut p) = peers.lock() {
                p.tick(shared.started.elapsed(), &mut |n| say(&host, format_args!("{n}")));
            }
        }
        if let Some(e) = failed.take() {
            say(&host, format_args!("{e}"));
        }
    }
    if stop {
        say(&host, format_args!("STOP: forwarded; exiting"));
    }
    // Let the last puts (a STOP among them) leave before the session closes.
    std::thread::sleep(Duration::from_millis(200));
    shared.quit.store(true, Ordering::Relaxed);
    let inbound_result = inbound.join();
    if let Ok(Err(e)) = server.join() {
        say(&host, format_args!("serving the table: {e}"));
    }
    let _ = session.close().wait();
    match inbound_result {
        Ok(Err(e)) => return Err(e),
        Err(_) => {
            return Err(BridgeError::Zenoh {
                what: "receiving from the other hosts".into(),
                detail: "the receiving thread panicked".into(),
            })
        }
        Ok(Ok(())) => {}
    }
    report.sent = counts(&stats.sent);
    report.received = counts(&stats.received);
    let g = |a: &AtomicU64| a.load(Ordering::Relaxed);
    report.dropped = Dropped {
        foreign_table: g(&stats.foreign_table),
        repeats: g(&stats.repeats),
        invalid: g(&stats.invalid),
        malformed: g(&stats.malformed),
        cut: g(&stats.cut),
    };
    report.progress_latency =
        crate::fleet::report::latency_of(stats.latency_ns.lock().map(|v| v.clone()).unwrap_or_default());
    if let Ok(p) = peers.lock() {
        report.peers = p
            .hosts()
            .into_iter()
            .map(|(host, same_table, robots)| PeerReport {
                host,
                same_table,
                robots,
            })
            .collect();
    }
    say(
        &host,
        format_args!(
            "sent {} messages, received {} (dropped: {} of another table, {} repeats, {} invalid, {} malformed, {} while cut)",
            report.sent.total(),
            report.received.total(),
            report.dropped.foreign_table,
            report.dropped.repeats,
            report.dropped.invalid,
            report.dropped.malformed,
            report.dropped.cut
        ),
    );
    Ok(report)
}

/// Puts envelopes on Zenoh.
struct Out<'a> {
    session: &'a zenoh::Session,
    host: &'a str,
    fleet: &'a str,
    shared: &'a Shared,
}

impl Out<'_> {
    fn put(
        &self,
        kind: &str,
        robot: Option<usize>,
        id: &TableId,
        body: Body,
        failed: &mut Option<BridgeError>,
    ) {
        let stats = &self.shared.stats;
        if self.shared.cut_active() {
            stats.cut.fetch_add(1, Ordering::Relaxed);
            return;
        }
        let k = body.kind().0;
        let bytes = wire::encode(&Envelope {
            host: self.host.to_string(),
            scenario_hash: id.scenario_hash,
            table_crc: id.crc,
            body,
        });
        let key = match robot {
            Some(i) => format!("paracord/{}/{kind}/{}/{i}", self.fleet, self.host),
            None => format!("paracord/{}/{kind}/{}", self.fleet, self.host),
        };
        // Progress and control are what the barrier waits on: sent at once
        // (not batched) and never dropped for congestion. Poses are
        // telemetry, batched and dropped when the link is congested.
        let urgent = k != 2;
        let put = self
            .session
            .put(&key, bytes)
            .express(urgent)
            .congestion_control(if urgent {
                CongestionControl::Block
            } else {
                CongestionControl::Drop
            });
        match put.wait() {
            Ok(()) => {
                stats.sent[slot(k)].fetch_add(1, Ordering::Relaxed);
            }
            Err(e) => {
                failed.get_or_insert(BridgeError::Zenoh {
                    what: format!("sending {key}"),
                    detail: e.to_string(),
                });
            }
        }
    }
}

/// This host's publishers of what other hosts send.
struct Local {
    wake: Wakeup,
    progress: Vec<Sender<Progress>>,
    poses: Vec<Sender<PoseReport>>,
    control: Sender<Control>,
}

fn open_local(
    fleet: &str,
    host: &str,
    names: &[String],
) -> Result<(iceoryx2::prelude::Node<ipc::Svc>, Local), BridgeError> {
    let node = ipc::node(fleet, &format!("bridge.{host}.in"))?;
    let wake = Wakeup::new(&node, fleet)?;
    let mut progress = Vec::with_capacity(names.len());
    let mut poses = Vec::with_capacity(names.len());
    for n in names {
        progress.push(Sender::new(ipc::progress_service(&node, fleet, n)?, "progress")?);
        poses.push(Sender::new(ipc::pose_service(&node, fleet, n)?, "pose")?);
    }
    let control = Sender::new(ipc::control_service(&node, fleet)?, "control")?;
    Ok((
        node,
        Local {
            wake,
            progress,
            poses,
            control,
        },
    ))
}

/// The in thread: hands the out thread its publisher ids (or why it could
/// not open its services, and ends), then publishes what other hosts send.
fn inbound(
    host: &str,
    fleet: &str,
    names: &[String],
    subscriber: zenoh::pubsub::Subscriber<zenoh::handlers::FifoChannelHandler<zenoh::sample::Sample>>,
    shared: &Shared,
    ids: mpsc::Sender<Result<Vec<UniquePublisherId>, BridgeError>>,
) -> Result<(), BridgeError> {
    let (peers, stats) = (&shared.peers, &shared.stats);
    let (_node, local) = match open_local(fleet, host, names) {
        Ok(l) => l,
        Err(e) => {
            let _ = ids.send(Err(e));
            return Ok(());
        }
    };
    let mut own: Vec<UniquePublisherId> = local.progress.iter().map(Sender::id).collect();
    own.extend(local.poses.iter().map(Sender::id));
    own.push(local.control.id());
    let _ = ids.send(Ok(own));
    let mut last_update = Instant::now();
    let mut complained = 0u64;
    while !shared.quit.load(Ordering::Relaxed) {
        let sample = match subscriber.recv_timeout(Duration::from_millis(100)) {
            Ok(Some(s)) => s,
            Ok(None) => {
                update_connections(&local, &mut last_update)?;
                continue;
            }
            Err(_) => break,
        };
        if shared.cut_active() {
            stats.cut.fetch_add(1, Ordering::Relaxed);
            continue;
        }
        let key = sample.key_expr().as_str().to_string();
        let bytes = sample.payload().to_bytes();
        let parsed = wire::decode(&bytes).map_err(|e| e.to_string()).and_then(|e| {
            let parts: Vec<&str> = key.split('/').collect();
            let kind = e.body.kind().1;
            match parts.as_slice() {
                ["paracord", _, k, h, rest @ ..] if *k == kind && *h == e.host && rest.len() <= 1 => {
                    let robot = rest
                        .first()
                        .map(|r| r.parse::<usize>().map_err(|_| format!("robot index {r:?}")));
                    Ok((e, robot.transpose()?))
                }
                _ => Err(format!(
                    "key {key} does not match a {kind} message of host {}",
                    e.host
                )),
            }
        });
        let (e, robot) = match parsed {
            Ok(x) => x,
            Err(why) => {
                stats.malformed.fetch_add(1, Ordering::Relaxed);
                complained += 1;
                if complained.is_power_of_two() {
                    say(
                        host,
                        format_args!("dropped a malformed message on {key}: {why} ({complained} so far)"),
                    );
                }
                continue;
            }
        };
        let name = robot.and_then(|i| names.get(i)).map(String::as_str);
        let verdict = match peers.lock() {
            Ok(mut p) => p.judge(&e, name, shared.started.elapsed(), &mut |n| {
                if matches!(n, PeerNote::Joined { .. }) {
                    shared.resend_now.store(true, Ordering::Relaxed);
                }
                say(host, format_args!("{n}"))
            }),
            Err(_) => break,
        };
        let k = e.body.kind().0;
        match verdict {
            Verdict::Publish => {
                let i = robot.unwrap_or(0);
                let sent = match e.body {
                    Body::Progress(p) => {
                        let r = local.progress[i]
                            .send(p)
                            .and_then(|()| local.wake.notify(ipc::EV_PROGRESS));
                        if let Ok(mut v) = stats.latency_ns.lock() {
                            if v.len() < LATENCY_SAMPLES {
                                v.push(ipc::now_ns().saturating_sub(p.sent_ns));
                            }
                        }
                        r
                    }
                    Body::Pose(p) => local.poses[i].send(p),
                    Body::Control(c) => local
                        .control
                        .send(*c)
                        .and_then(|()| local.wake.notify(ipc::EV_CONTROL)),
                    Body::Hello(_) => Ok(()),
                };
                sent?;
                stats.received[slot(k)].fetch_add(1, Ordering::Relaxed);
            }
            Verdict::Hello => {
                stats.received[slot(k)].fetch_add(1, Ordering::Relaxed);
            }
            Verdict::Repeat => {
                stats.repeats.fetch_add(1, Ordering::Relaxed);
            }
            Verdict::ForeignTable => {
                stats.foreign_table.fetch_add(1, Ordering::Relaxed);
            }
            Verdict::Invalid => {
                stats.invalid.fetch_add(1, Ordering::Relaxed);
            }
        }
        update_connections(&local, &mut last_update)?;
    }
    Ok(())
}

/// Hands the history of this host's bridged services to subscribers that
/// joined since (an executor that starts after a remote robot's last
/// report still needs it), a few times a second.
fn update_connections(local: &Local, last: &mut Instant) -> Result<(), BridgeError> {
    if last.elapsed() < Duration::from_millis(200) {
        return Ok(());
    }
    *last = Instant::now();
    for s in &local.progress {
        s.update_connections()?;
    }
    local.control.update_connections()?;
    Ok(())
}
