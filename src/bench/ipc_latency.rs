//! One-way latency of paracord's two message paths between two processes:
//! the command (executor → tracker, [`Command`]) and the progress report
//! (tracker → executors, [`Progress`]).
//!
//! Method (iceoryx2's own): a sender process and an echo process, pinned to
//! different CPUs, play ping-pong; one-way latency is the round trip / 2,
//! recorded per message in an HdrHistogram. Each case runs over iceoryx2 and
//! over a Unix domain socket (`SOCK_STREAM`) in alternating rounds (fresh
//! process pairs, histograms merged), the socket carrying
//! the same bytes (the message's fields, little-endian, as a socket user
//! would serialise them), with the same pinning:
//!
//! - iceoryx2: paracord's own services and helpers (`ipc::command_service` /
//!   `ipc::progress_service` with [`Sender`] / [`Receiver`]; with event
//!   wake-ups, a notification on the fleet's [`Wakeup`] after each send and
//!   [`Wakeup::wait`] on the receiving side, exactly as the executive
//!   waits: one events service per fleet, so a sender's own notification
//!   wakes it too), on a fleet named `bench-PID-CASE`;
//! - iceoryx2 raw: the crate's own benchmark pattern, the reference the
//!   command path is held to: a publish-subscribe service per direction
//!   with default settings, `send_copy` and `receive`, and with event
//!   wake-ups an event service per direction (the sender notifies its
//!   peer's, waits on its own), so nothing wakes the sender but the echo;
//! - Unix socket: `std::os::unix::net`, a socket file in the temporary
//!   directory; event wake-ups are a blocking `read`, busy-polling a
//!   non-blocking one.
//!
//! Rates: one message every 10 ms (100 Hz), every 1 ms (1 kHz), or the next
//! as soon as the echo is back (flat-out). Busy-polling spins on the
//! subscriber (or socket) on both sides; event wake-ups sleep until notified.

use std::io::{Read, Write};
use std::os::unix::net::{UnixListener, UnixStream};
use std::path::PathBuf;
use std::time::{Duration, Instant};

use iceoryx2::prelude::*;
use iceoryx2::service::port_factory::publish_subscribe;
use serde::{Deserialize, Serialize};

use super::report::{self, fmt_ns, fmt_ratio, Latency};
use super::{parse_peer, parse_spec, peer_output, BenchError, Peer, Pinning};
use crate::fleet::ipc::{self, Command, IpcError, Progress, Receiver, Sender, Svc, Wakeup};

/// How the bytes travel.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub(crate) enum Transport {
    /// iceoryx2 shared memory, as the executive uses it.
    Iceoryx2,
    /// A Unix domain stream socket.
    UnixSocket,
    /// iceoryx2 used as its own ping-pong benchmark uses it: plain
    /// publish-subscribe of the same message, and with event wake-ups one
    /// event service per direction, so a notification wakes only the peer
    /// (the physical reference for paracord's services).
    Iceoryx2Raw,
}

/// Which message is sent.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub(crate) enum MsgPath {
    /// [`Command`], executor → tracker.
    Command,
    /// [`Progress`], tracker → executors.
    Progress,
}

/// How often a message is sent.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub(crate) enum Rate {
    /// Every 10 ms.
    #[serde(rename = "100Hz")]
    Hz100,
    /// Every 1 ms.
    #[serde(rename = "1kHz")]
    Khz1,
    /// The next as soon as the echo is back.
    #[serde(rename = "flat-out")]
    FlatOut,
}

impl Rate {
    fn period(self) -> Option<Duration> {
        match self {
            Rate::Hz100 => Some(Duration::from_millis(10)),
            Rate::Khz1 => Some(Duration::from_millis(1)),
            Rate::FlatOut => None,
        }
    }

    fn label(self) -> &'static str {
        match self {
            Rate::Hz100 => "100 Hz",
            Rate::Khz1 => "1 kHz",
            Rate::FlatOut => "flat-out",
        }
    }
}

/// How a receiver learns that a message is there.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub(crate) enum WaitMode {
    /// Spinning on the subscriber or a non-blocking socket.
    BusyPoll,
    /// Sleeping until woken: iceoryx2 event + wait set, or a blocking `read`.
    Event,
}

impl WaitMode {
    fn label(self) -> &'static str {
        match self {
            WaitMode::BusyPoll => "busy-poll",
            WaitMode::Event => "event",
        }
    }
}

/// What the two peers of one case are told.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub(crate) struct CaseSpec {
    /// Transport.
    pub transport: Transport,
    /// Message.
    pub path: MsgPath,
    /// Send rate.
    pub rate: Rate,
    /// Wait mode.
    pub wait: WaitMode,
    /// Round trips recorded.
    pub samples: u64,
    /// Round trips before those, not recorded.
    pub warmup: u64,
    /// iceoryx2 fleet name.
    pub fleet: String,
    /// Unix socket path.
    pub socket: PathBuf,
}

/// One case's figures.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub(crate) struct CaseResult {
    /// Transport.
    pub transport: Transport,
    /// Message.
    pub path: MsgPath,
    /// Send rate.
    pub rate: Rate,
    /// Wait mode.
    pub wait: WaitMode,
    /// Bytes of one message.
    pub message_bytes: usize,
    /// One-way latency (round trip / 2), all rounds merged.
    pub one_way: Latency,
}

/// iceoryx2 against the Unix socket for one (path, rate, wait).
#[derive(Clone, Debug, Serialize, Deserialize)]
pub(crate) struct Comparison {
    /// Message.
    pub path: MsgPath,
    /// Send rate.
    pub rate: Rate,
    /// Wait mode.
    pub wait: WaitMode,
    /// iceoryx2 one-way p99.
    pub iceoryx2_p99_ns: u64,
    /// Unix socket one-way p99.
    pub unix_socket_p99_ns: u64,
    /// Unix socket p99 / iceoryx2 p99 (the target asks for at least 5).
    pub p99_speedup: f64,
    /// iceoryx2 one-way p50.
    pub iceoryx2_p50_ns: u64,
    /// Unix socket one-way p50.
    pub unix_socket_p50_ns: u64,
    /// Whether iceoryx2's p99 is at most a fifth of the socket's.
    pub target_met: bool,
    /// The socket p99 / iceoryx2 p99 that the performance issue asks for:
    /// 1 with event wake-ups, 20 busy-polling.
    pub p99_target: f64,
    /// Whether `p99_speedup` reaches `p99_target`.
    pub p99_target_met: bool,
    /// iceoryx2 raw (its own ping-pong pattern) one-way p50.
    pub raw_p50_ns: u64,
    /// iceoryx2 raw one-way p99.
    pub raw_p99_ns: u64,
    /// paracord's services p50 / raw p50.
    pub vs_raw_p50: f64,
    /// paracord's services p99 / raw p99.
    pub vs_raw_p99: f64,
    /// Whether paracord's services are within 1.5× of raw at p50 and p99.
    pub within_1_5x_of_raw: bool,
}

/// The IPC suite's figures.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub(crate) struct IpcResults {
    /// How the peers were placed.
    pub pinning: String,
    /// The target.
    pub target: String,
    /// Rounds per case: each transport's samples are split into this many
    /// runs, alternating with the other transport's.
    pub rounds: u64,
    /// Every case.
    pub cases: Vec<CaseResult>,
    /// iceoryx2 against the socket, case by case.
    pub comparisons: Vec<Comparison>,
}

/// The transports of every case, in the order their rounds rotate.
const TRANSPORTS: [Transport; 3] = [Transport::Iceoryx2, Transport::UnixSocket, Transport::Iceoryx2Raw];

/// Rounds per case in a full run.
const ROUNDS: u64 = 4;
/// Sequence number that tells the echo process to exit.
const STOP: u64 = u64::MAX;
/// Sequence number of the connection handshake.
const HELLO: u64 = 0;
/// A peer that hears nothing for this long gives up.
const SILENCE: Duration = Duration::from_secs(10);

/// A message both transports can carry: fixed size, the same bytes.
pub(crate) trait Wire: Copy + std::fmt::Debug + ZeroCopySend + 'static {
    /// Bytes on the socket (equal to the in-memory size: the types have no padding).
    const BYTES: usize;
    /// A realistic message carrying sequence number `seq`.
    fn with_seq(seq: u64) -> Self;
    /// Its sequence number.
    fn seq(&self) -> u64;
    /// Writes the fields, little-endian, into `out[..BYTES]`.
    fn encode(&self, out: &mut [u8]);
    /// Reads a message written by [`encode`](Wire::encode).
    fn decode(b: &[u8]) -> Self;
    /// paracord's service for this message, for robot `robot` of `fleet`.
    fn service(
        node: &Node<Svc>,
        fleet: &str,
        robot: &str,
    ) -> Result<publish_subscribe::PortFactory<Svc, Self, ()>, IpcError>;
}

struct Put<'a>(&'a mut [u8], usize);

impl Put<'_> {
    fn u64(&mut self, v: u64) {
        self.0[self.1..self.1 + 8].copy_from_slice(&v.to_le_bytes());
        self.1 += 8;
    }
    fn u32(&mut self, v: u32) {
        self.0[self.1..self.1 + 4].copy_from_slice(&v.to_le_bytes());
        self.1 += 4;
    }
    fn f64(&mut self, v: f64) {
        self.u64(v.to_bits());
    }
}

struct Get<'a>(&'a [u8], usize);

impl Get<'_> {
    fn u64(&mut self) -> u64 {
        let mut w = [0u8; 8];
        w.copy_from_slice(&self.0[self.1..self.1 + 8]);
        self.1 += 8;
        u64::from_le_bytes(w)
    }
    fn u32(&mut self) -> u32 {
        let mut w = [0u8; 4];
        w.copy_from_slice(&self.0[self.1..self.1 + 4]);
        self.1 += 4;
        u32::from_le_bytes(w)
    }
    fn f64(&mut self) -> f64 {
        f64::from_bits(self.u64())
    }
}

impl Wire for Command {
    const BYTES: usize = 104;
    fn with_seq(seq: u64) -> Command {
        Command {
            stage: seq,
            state: 123_456,
            robot: 1,
            kind: ipc::command_kind::MOVE,
            from_cell: 17,
            target_cell: 18,
            x: 1.25,
            y: -0.5,
            theta: 0.75,
            speed: 1.0,
            dt: 0.5,
            table_version: 1,
            weights_seq: 0,
            decision_ns: 900,
            sent_ns: 0,
        }
    }
    fn seq(&self) -> u64 {
        self.stage
    }
    fn encode(&self, out: &mut [u8]) {
        let mut p = Put(out, 0);
        p.u64(self.stage);
        p.u64(self.state);
        p.u32(self.robot);
        p.u32(self.kind);
        p.u32(self.from_cell);
        p.u32(self.target_cell);
        p.f64(self.x);
        p.f64(self.y);
        p.f64(self.theta);
        p.f64(self.speed);
        p.f64(self.dt);
        p.u64(self.table_version);
        p.u64(self.weights_seq);
        p.u64(self.decision_ns);
        p.u64(self.sent_ns);
    }
    fn decode(b: &[u8]) -> Command {
        let mut g = Get(b, 0);
        Command {
            stage: g.u64(),
            state: g.u64(),
            robot: g.u32(),
            kind: g.u32(),
            from_cell: g.u32(),
            target_cell: g.u32(),
            x: g.f64(),
            y: g.f64(),
            theta: g.f64(),
            speed: g.f64(),
            dt: g.f64(),
            table_version: g.u64(),
            weights_seq: g.u64(),
            decision_ns: g.u64(),
            sent_ns: g.u64(),
        }
    }
    fn service(
        node: &Node<Svc>,
        fleet: &str,
        robot: &str,
    ) -> Result<publish_subscribe::PortFactory<Svc, Command, ()>, IpcError> {
        ipc::command_service(node, fleet, robot)
    }
}

impl Wire for Progress {
    const BYTES: usize = 64;
    fn with_seq(seq: u64) -> Progress {
        Progress {
            stage_done: seq,
            robot: 1,
            cell: 18,
            prev_cell: 17,
            status: ipc::progress_status::DONE,
            arc: 9.0,
            x: 1.25,
            y: -0.5,
            theta: 0.75,
            sent_ns: 0,
        }
    }
    fn seq(&self) -> u64 {
        self.stage_done
    }
    fn encode(&self, out: &mut [u8]) {
        let mut p = Put(out, 0);
        p.u64(self.stage_done);
        p.u32(self.robot);
        p.u32(self.cell);
        p.u32(self.prev_cell);
        p.u32(self.status);
        p.f64(self.arc);
        p.f64(self.x);
        p.f64(self.y);
        p.f64(self.theta);
        p.u64(self.sent_ns);
    }
    fn decode(b: &[u8]) -> Progress {
        let mut g = Get(b, 0);
        Progress {
            stage_done: g.u64(),
            robot: g.u32(),
            cell: g.u32(),
            prev_cell: g.u32(),
            status: g.u32(),
            arc: g.f64(),
            x: g.f64(),
            y: g.f64(),
            theta: g.f64(),
            sent_ns: g.u64(),
        }
    }
    fn service(
        node: &Node<Svc>,
        fleet: &str,
        robot: &str,
    ) -> Result<publish_subscribe::PortFactory<Svc, Progress, ()>, IpcError> {
        ipc::progress_service(node, fleet, robot)
    }
}

/// Round trips per rate: (recorded, warm-up).
fn samples(rate: Rate, quick: bool) -> (u64, u64) {
    match (rate, quick) {
        (Rate::Hz100, false) => (1_000, 20),
        (Rate::Khz1, false) => (10_000, 100),
        (Rate::FlatOut, false) => (100_000, 1_000),
        (Rate::Hz100, true) => (30, 5),
        (Rate::Khz1, true) => (300, 20),
        (Rate::FlatOut, true) => (3_000, 100),
    }
}

/// Runs every case, iceoryx2 and the socket back to back, and compares them.
pub(crate) fn run(quick: bool, pin: &Pinning) -> Result<IpcResults, BenchError> {
    let mut cases = Vec::new();
    let mut comparisons = Vec::new();
    let mut k = 0;
    let rounds = if quick { 2 } else { ROUNDS };
    let result = (|| {
        for path in [MsgPath::Command, MsgPath::Progress] {
            for rate in [Rate::Hz100, Rate::Khz1, Rate::FlatOut] {
                for wait in [WaitMode::BusyPoll, WaitMode::Event] {
                    let (n, warmup) = samples(rate, quick);
                    let mut hist = [report::histogram(), report::histogram(), report::histogram()];
                    let mut bytes = 0;
                    // Rounds alternate the transports (and which goes first),
                    // so both see the same machine over the same minutes.
                    for round in 0..rounds {
                        for t in 0..3 {
                            let which = ((t + round) % 3) as usize;
                            let transport = TRANSPORTS[which];
                            k += 1;
                            let spec = CaseSpec {
                                transport,
                                path,
                                rate,
                                wait,
                                samples: n.div_ceil(rounds),
                                warmup,
                                fleet: format!("bench-{}-ipc{k}", std::process::id()),
                                socket: std::env::temp_dir()
                                    .join(format!("paracord-bench-{}-{k}.sock", std::process::id())),
                            };
                            let r = run_case(&spec, pin);
                            let _ = std::fs::remove_file(&spec.socket);
                            let r = r?;
                            bytes = r.message_bytes;
                            for &[v, c] in &r.one_way_ns {
                                hist[which].saturating_record_n(v, c);
                            }
                        }
                    }
                    let mut pair = Vec::new();
                    for (which, transport) in TRANSPORTS.into_iter().enumerate() {
                        let one_way = Latency::from_histogram(&hist[which])
                            .ok_or_else(|| BenchError::peer("bench peer ipc-ping", "no samples"))?;
                        eprintln!(
                            "paracord bench ipc: {transport:?} {path:?} {} {}: p50 {} p99 {}",
                            rate.label(),
                            wait.label(),
                            fmt_ns(one_way.p50_ns as f64),
                            fmt_ns(one_way.p99_ns as f64)
                        );
                        pair.push(one_way);
                        cases.push(CaseResult {
                            transport,
                            path,
                            rate,
                            wait,
                            message_bytes: bytes,
                            one_way,
                        });
                    }
                    let (iox, uds, raw) = (&pair[0], &pair[1], &pair[2]);
                    let speedup = uds.p99_ns as f64 / iox.p99_ns.max(1) as f64;
                    let p99_target = match wait {
                        WaitMode::Event => 1.0,
                        WaitMode::BusyPoll => 20.0,
                    };
                    let vs_raw_p50 = iox.p50_ns as f64 / raw.p50_ns.max(1) as f64;
                    let vs_raw_p99 = iox.p99_ns as f64 / raw.p99_ns.max(1) as f64;
                    comparisons.push(Comparison {
                        path,
                        rate,
                        wait,
                        iceoryx2_p99_ns: iox.p99_ns,
                        unix_socket_p99_ns: uds.p99_ns,
                        p99_speedup: speedup,
                        iceoryx2_p50_ns: iox.p50_ns,
                        unix_socket_p50_ns: uds.p50_ns,
                        target_met: speedup >= 5.0,
                        p99_target,
                        p99_target_met: speedup >= p99_target,
                        raw_p50_ns: raw.p50_ns,
                        raw_p99_ns: raw.p99_ns,
                        vs_raw_p50,
                        vs_raw_p99,
                        within_1_5x_of_raw: vs_raw_p50 <= 1.5 && vs_raw_p99 <= 1.5,
                    });
                }
            }
        }
        Ok::<(), BenchError>(())
    })();
    super::clean_up_dead_peers(&format!("bench-{}-ipc", std::process::id()));
    result?;
    Ok(IpcResults {
        pinning: pin.describe(),
        target: "iceoryx2 one-way p99 at most the Unix socket's with event wake-ups and at most 1/20 of it busy-polling, and within 1.5x of raw iceoryx2 at p50 and p99; same case, same run (target_met keeps the first round's 1/5)".into(),
        rounds,
        cases,
        comparisons,
    })
}

/// What the sender peer reports: the message size and its histogram.
#[derive(Clone, Debug, Serialize, Deserialize)]
struct PingOutput {
    message_bytes: usize,
    /// `[value, count]` of every recorded histogram bucket, one-way ns.
    one_way_ns: Vec<[u64; 2]>,
}

fn run_case(spec: &CaseSpec, pin: &Pinning) -> Result<PingOutput, BenchError> {
    let pong = Peer::bench("ipc-pong", spec, pin, Some(1))?;
    let ping = Peer::bench("ipc-ping", spec, pin, Some(0))?;
    let expected =
        spec.rate.period().unwrap_or(Duration::from_micros(200)) * (spec.samples + spec.warmup) as u32;
    let out = ping.finish(expected * 3 + Duration::from_secs(60))?;
    let result: PingOutput = parse_peer("bench peer ipc-ping", &out)?;
    pong.finish(Duration::from_secs(15))?;
    Ok(result)
}

/// The sender peer: prints its histogram of one-way latencies as JSON.
pub(crate) fn ping_main(spec: &str) -> Result<String, BenchError> {
    let spec: CaseSpec = parse_spec("ipc-ping", spec)?;
    let mut h = report::histogram();
    let bytes = match (spec.transport, spec.path) {
        (Transport::Iceoryx2, MsgPath::Command) => ping::<IoxEnd<Command>>(&spec, &mut h)?,
        (Transport::Iceoryx2, MsgPath::Progress) => ping::<IoxEnd<Progress>>(&spec, &mut h)?,
        (Transport::UnixSocket, MsgPath::Command) => uds_ping::<Command>(&spec, &mut h)?,
        (Transport::UnixSocket, MsgPath::Progress) => uds_ping::<Progress>(&spec, &mut h)?,
        (Transport::Iceoryx2Raw, MsgPath::Command) => ping::<RawEnd<Command>>(&spec, &mut h)?,
        (Transport::Iceoryx2Raw, MsgPath::Progress) => ping::<RawEnd<Progress>>(&spec, &mut h)?,
    };
    peer_output(&PingOutput {
        message_bytes: bytes,
        one_way_ns: h
            .iter_recorded()
            .map(|v| [v.value_iterated_to(), v.count_at_value()])
            .collect(),
    })
}

/// The echo peer: sends every message straight back until told to stop.
pub(crate) fn pong_main(spec: &str) -> Result<String, BenchError> {
    let spec: CaseSpec = parse_spec("ipc-pong", spec)?;
    match (spec.transport, spec.path) {
        (Transport::Iceoryx2, MsgPath::Command) => pong::<IoxEnd<Command>>(&spec)?,
        (Transport::Iceoryx2, MsgPath::Progress) => pong::<IoxEnd<Progress>>(&spec)?,
        (Transport::UnixSocket, MsgPath::Command) => uds_pong::<Command>(&spec)?,
        (Transport::UnixSocket, MsgPath::Progress) => uds_pong::<Progress>(&spec)?,
        (Transport::Iceoryx2Raw, MsgPath::Command) => pong::<RawEnd<Command>>(&spec)?,
        (Transport::Iceoryx2Raw, MsgPath::Progress) => pong::<RawEnd<Progress>>(&spec)?,
    }
    Ok("{}".into())
}

/// Waits until the `i`-th message is due (from `start`), spinning or sleeping.
fn pace(spec: &CaseSpec, start: Instant, i: u64) {
    if let Some(p) = spec.rate.period() {
        let at = start + p * i as u32;
        match spec.wait {
            WaitMode::BusyPoll => {
                while Instant::now() < at {
                    std::hint::spin_loop();
                }
            }
            WaitMode::Event => {
                let now = Instant::now();
                if at > now {
                    std::thread::sleep(at - now);
                }
            }
        }
    }
}

fn record(h: &mut hdrhistogram::Histogram<u64>, rtt: Duration) {
    h.saturating_record((rtt.as_nanos() as u64 / 2).max(1));
}

struct IoxEnd<M: Wire> {
    _node: Node<Svc>,
    tx: Sender<M>,
    rx: Receiver<M>,
    wake: Wakeup,
    event: bool,
}

/// One side of an iceoryx2 ping-pong: paracord's services or raw iceoryx2.
trait End: Sized {
    type Msg: Wire;
    fn open(spec: &CaseSpec, me: &str, peer: &str) -> Result<Self, BenchError>;
    fn send(&self, m: Self::Msg) -> Result<(), BenchError>;
    /// The newest message that arrived (after waiting for a wake-up when
    /// there is none, with event wake-ups), or None.
    fn poll(&self, wait_for: Duration) -> Result<Option<Self::Msg>, BenchError>;
}

impl<M: Wire> End for IoxEnd<M> {
    type Msg = M;

    fn open(spec: &CaseSpec, me: &str, peer: &str) -> Result<IoxEnd<M>, BenchError> {
        let node = ipc::node(&spec.fleet, &format!("bench-{me}"))?;
        let tx = Sender::new(M::service(&node, &spec.fleet, me)?, "bench message")?;
        let rx = Receiver::new(M::service(&node, &spec.fleet, peer)?, "bench message")?;
        let wake = Wakeup::new(&node, &spec.fleet)?;
        Ok(IoxEnd {
            _node: node,
            tx,
            rx,
            wake,
            event: spec.wait == WaitMode::Event,
        })
    }

    fn send(&self, m: M) -> Result<(), BenchError> {
        self.tx.send(m)?;
        if self.event {
            self.wake.notify(ipc::EV_COMMAND)?;
        }
        Ok(())
    }

    fn poll(&self, wait_for: Duration) -> Result<Option<M>, BenchError> {
        let mut got = None;
        self.rx.drain(|m| got = Some(m))?;
        if got.is_none() && self.event {
            if self.wake.wait(wait_for)?.signal {
                return Err(BenchError::peer("bench peer", "termination signal"));
            }
            self.rx.drain(|m| got = Some(m))?;
        }
        Ok(got)
    }
}

fn ping<E: End>(spec: &CaseSpec, h: &mut hdrhistogram::Histogram<u64>) -> Result<usize, BenchError> {
    let end = E::open(spec, "ping", "pong")?;
    // Handshake: say hello until the echo answers.
    let t = Instant::now();
    'hello: loop {
        end.send(E::Msg::with_seq(HELLO))?;
        let sent = Instant::now();
        while sent.elapsed() < Duration::from_millis(5) {
            if end
                .poll(Duration::from_millis(5))?
                .is_some_and(|m| m.seq() == HELLO)
            {
                break 'hello;
            }
        }
        if t.elapsed() > SILENCE {
            return Err(BenchError::peer(
                "bench peer ipc-ping",
                "the echo process never answered",
            ));
        }
    }
    let start = Instant::now();
    for i in 1..=spec.warmup + spec.samples {
        pace(spec, start, i);
        let t0 = Instant::now();
        end.send(E::Msg::with_seq(i))?;
        loop {
            if end
                .poll(Duration::from_millis(100))?
                .is_some_and(|m| m.seq() == i)
            {
                break;
            }
            if t0.elapsed() > SILENCE {
                return Err(BenchError::peer(
                    "bench peer ipc-ping",
                    format!("no echo of message {i}"),
                ));
            }
        }
        if i > spec.warmup {
            record(h, t0.elapsed());
        }
    }
    end.send(E::Msg::with_seq(STOP))?;
    // Let the echo see the stop before this node (and its publisher) goes away.
    std::thread::sleep(Duration::from_millis(20));
    Ok(E::Msg::BYTES)
}

fn pong<E: End>(spec: &CaseSpec) -> Result<(), BenchError> {
    let end = E::open(spec, "pong", "ping")?;
    let mut heard = Instant::now();
    loop {
        match end.poll(Duration::from_millis(100))? {
            Some(m) if m.seq() == STOP => return Ok(()),
            Some(m) => {
                end.send(m)?;
                heard = Instant::now();
            }
            None if heard.elapsed() > SILENCE => {
                return Err(BenchError::peer("bench peer ipc-pong", "the sender went silent"))
            }
            None => {}
        }
    }
}

/// Raw iceoryx2, as its own ping-pong benchmark: a publish-subscribe
/// service per direction with default settings and, with event wake-ups,
/// an event service per direction.
struct RawEnd<M: Wire> {
    _node: Node<Svc>,
    _services: (
        publish_subscribe::PortFactory<Svc, M, ()>,
        publish_subscribe::PortFactory<Svc, M, ()>,
    ),
    publisher: iceoryx2::port::publisher::Publisher<Svc, M, ()>,
    subscriber: iceoryx2::port::subscriber::Subscriber<Svc, M, ()>,
    /// With event wake-ups: the peer's event service's notifier and this
    /// side's own listener (and the services they belong to).
    events: Option<RawEvents>,
}

struct RawEvents {
    _services: (
        iceoryx2::service::port_factory::event::PortFactory<Svc>,
        iceoryx2::service::port_factory::event::PortFactory<Svc>,
    ),
    notifier: iceoryx2::port::notifier::Notifier<Svc>,
    listener: iceoryx2::port::listener::Listener<Svc>,
}

fn raw_err<E: std::fmt::Debug>(what: &'static str) -> impl FnOnce(E) -> BenchError {
    move |e| BenchError::peer("bench peer (iceoryx2 raw)", format!("{what}: {e:?}"))
}

fn raw_name(spec: &CaseSpec, rest: &str) -> Result<ServiceName, BenchError> {
    ServiceName::new(&format!("paracord/{}/raw/{rest}", spec.fleet)).map_err(raw_err("service name"))
}

impl<M: Wire> End for RawEnd<M> {
    type Msg = M;

    fn open(spec: &CaseSpec, me: &str, peer: &str) -> Result<Self, BenchError> {
        let node = ipc::node(&spec.fleet, &format!("bench-raw-{me}"))?;
        let pubsub = |side: &str| -> Result<publish_subscribe::PortFactory<Svc, M, ()>, BenchError> {
            node.service_builder(&raw_name(spec, side)?)
                .publish_subscribe::<M>()
                .open_or_create()
                .map_err(raw_err("opening a publish-subscribe service"))
        };
        let (mine, theirs) = (pubsub(me)?, pubsub(peer)?);
        let publisher = mine
            .publisher_builder()
            .create()
            .map_err(raw_err("creating the publisher"))?;
        let subscriber = theirs
            .subscriber_builder()
            .create()
            .map_err(raw_err("creating the subscriber"))?;
        let events = if spec.wait == WaitMode::Event {
            let event = |side: &str| {
                node.service_builder(&raw_name(spec, &format!("{side}/event"))?)
                    .event()
                    .open_or_create()
                    .map_err(raw_err("opening an event service"))
            };
            let (my_event, their_event) = (event(me)?, event(peer)?);
            let listener = my_event
                .listener_builder()
                .create()
                .map_err(raw_err("creating the listener"))?;
            let notifier = their_event
                .notifier_builder()
                .create()
                .map_err(raw_err("creating the notifier"))?;
            Some(RawEvents {
                _services: (my_event, their_event),
                notifier,
                listener,
            })
        } else {
            None
        };
        Ok(RawEnd {
            _node: node,
            _services: (mine, theirs),
            publisher,
            subscriber,
            events,
        })
    }

    fn send(&self, m: M) -> Result<(), BenchError> {
        self.publisher.send_copy(m).map_err(raw_err("sending"))?;
        if let Some(ev) = &self.events {
            ev.notifier.notify().map_err(raw_err("notifying"))?;
        }
        Ok(())
    }

    fn poll(&self, wait_for: Duration) -> Result<Option<M>, BenchError> {
        let mut got = None;
        while let Some(sample) = self.subscriber.receive().map_err(raw_err("receiving"))? {
            got = Some(*sample.payload());
        }
        if got.is_none() {
            if let Some(ev) = &self.events {
                ev.listener
                    .timed_wait(|_| {}, wait_for)
                    .map_err(raw_err("waiting"))?;
                if iceoryx2_bb_posix::signal::SignalHandler::termination_requested() {
                    return Err(BenchError::peer("bench peer", "termination signal"));
                }
                while let Some(sample) = self.subscriber.receive().map_err(raw_err("receiving"))? {
                    got = Some(*sample.payload());
                }
            }
        }
        Ok(got)
    }
}

/// Reads exactly `buf.len()` bytes, spinning on a non-blocking socket when `busy`.
fn read_full(s: &mut UnixStream, buf: &mut [u8], busy: bool) -> std::io::Result<()> {
    if !busy {
        return s.read_exact(buf);
    }
    let t = Instant::now();
    let mut n = 0;
    while n < buf.len() {
        match s.read(&mut buf[n..]) {
            Ok(0) => return Err(std::io::ErrorKind::UnexpectedEof.into()),
            Ok(k) => n += k,
            Err(e) if e.kind() == std::io::ErrorKind::WouldBlock => {
                if t.elapsed() > SILENCE {
                    return Err(std::io::ErrorKind::TimedOut.into());
                }
                std::hint::spin_loop();
            }
            Err(e) if e.kind() == std::io::ErrorKind::Interrupted => {}
            Err(e) => return Err(e),
        }
    }
    Ok(())
}

/// Writes all of `buf` (retrying on a full non-blocking socket).
fn write_full(s: &mut UnixStream, buf: &[u8]) -> std::io::Result<()> {
    let mut n = 0;
    while n < buf.len() {
        match s.write(&buf[n..]) {
            Ok(k) => n += k,
            Err(e)
                if matches!(
                    e.kind(),
                    std::io::ErrorKind::WouldBlock | std::io::ErrorKind::Interrupted
                ) =>
            {
                std::hint::spin_loop()
            }
            Err(e) => return Err(e),
        }
    }
    Ok(())
}

fn sock_err(what: &'static str) -> impl FnOnce(std::io::Error) -> BenchError {
    move |e| BenchError::peer("bench unix socket", format!("{what}: {e}"))
}

fn uds_ping<M: Wire>(spec: &CaseSpec, h: &mut hdrhistogram::Histogram<u64>) -> Result<usize, BenchError> {
    let t = Instant::now();
    let mut s = loop {
        match UnixStream::connect(&spec.socket) {
            Ok(s) => break s,
            Err(e) if t.elapsed() > SILENCE => return Err(sock_err("connecting")(e)),
            Err(_) => std::thread::sleep(Duration::from_millis(2)),
        }
    };
    let busy = spec.wait == WaitMode::BusyPoll;
    s.set_nonblocking(busy).map_err(sock_err("setting the mode"))?;
    s.set_read_timeout(Some(SILENCE))
        .map_err(sock_err("setting the timeout"))?;
    let mut out = vec![0u8; M::BYTES];
    let mut back = vec![0u8; M::BYTES];
    let start = Instant::now();
    for i in 1..=spec.warmup + spec.samples {
        pace(spec, start, i);
        let t0 = Instant::now();
        M::with_seq(i).encode(&mut out);
        write_full(&mut s, &out).map_err(sock_err("sending"))?;
        read_full(&mut s, &mut back, busy).map_err(sock_err("receiving the echo"))?;
        let m = M::decode(&back);
        if m.seq() != i {
            return Err(BenchError::peer(
                "bench peer ipc-ping",
                format!("echo of message {} when {i} was sent", m.seq()),
            ));
        }
        if i > spec.warmup {
            record(h, t0.elapsed());
        }
    }
    M::with_seq(STOP).encode(&mut out);
    write_full(&mut s, &out).map_err(sock_err("sending stop"))?;
    Ok(M::BYTES)
}

fn uds_pong<M: Wire>(spec: &CaseSpec) -> Result<(), BenchError> {
    let _ = std::fs::remove_file(&spec.socket);
    let listener = UnixListener::bind(&spec.socket).map_err(sock_err("binding"))?;
    listener
        .set_nonblocking(true)
        .map_err(sock_err("setting the mode"))?;
    let t = Instant::now();
    let mut s = loop {
        match listener.accept() {
            Ok((s, _)) => break s,
            Err(e) if e.kind() == std::io::ErrorKind::WouldBlock && t.elapsed() < SILENCE => {
                std::thread::sleep(Duration::from_millis(1))
            }
            Err(e) => return Err(sock_err("accepting")(e)),
        }
    };
    let _ = std::fs::remove_file(&spec.socket);
    let busy = spec.wait == WaitMode::BusyPoll;
    s.set_nonblocking(busy).map_err(sock_err("setting the mode"))?;
    s.set_read_timeout(Some(SILENCE))
        .map_err(sock_err("setting the timeout"))?;
    let mut buf = vec![0u8; M::BYTES];
    loop {
        read_full(&mut s, &mut buf, busy).map_err(sock_err("receiving"))?;
        let m = M::decode(&buf);
        if m.seq() == STOP {
            return Ok(());
        }
        m.encode(&mut buf);
        write_full(&mut s, &buf).map_err(sock_err("echoing"))?;
    }
}

impl IpcResults {
    /// The suite's Markdown section.
    pub(crate) fn to_markdown(&self) -> String {
        let mut s = String::from("## IPC: one-way latency between two processes (round trip / 2)\n\n");
        s.push_str(&format!(
            "{}; {} alternating rounds per case. Target: {}.\n\n",
            self.pinning, self.rounds, self.target
        ));
        s.push_str("| message | rate | wait | iceoryx2 p50 | p99 | p99.9 | max | Unix socket p50 | p99 | p99.9 | max | iceoryx2 raw p50 | p99 | socket p99 / iceoryx2 p99 | target | iceoryx2 / raw, p50 and p99 (target ≤ 1.5) |\n");
        s.push_str("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n");
        for c in &self.comparisons {
            let find = |t: Transport| {
                self.cases
                    .iter()
                    .find(|x| x.transport == t && x.path == c.path && x.rate == c.rate && x.wait == c.wait)
            };
            let (Some(i), Some(u)) = (find(Transport::Iceoryx2), find(Transport::UnixSocket)) else {
                continue;
            };
            let f = |l: &Latency| {
                format!(
                    "{} | {} | {} | {}",
                    fmt_ns(l.p50_ns as f64),
                    fmt_ns(l.p99_ns as f64),
                    fmt_ns(l.p99_9_ns as f64),
                    fmt_ns(l.max_ns as f64)
                )
            };
            s.push_str(&format!(
                "| {} ({} B) | {} | {} | {} | {} | {} | {} | {} | ≥ {}: {} | {}, {} |\n",
                match c.path {
                    MsgPath::Command => "command",
                    MsgPath::Progress => "progress",
                },
                i.message_bytes,
                c.rate.label(),
                c.wait.label(),
                f(&i.one_way),
                f(&u.one_way),
                fmt_ns(c.raw_p50_ns as f64),
                fmt_ns(c.raw_p99_ns as f64),
                fmt_ratio(c.p99_speedup),
                c.p99_target,
                if c.p99_target_met { "met" } else { "missed" },
                fmt_ratio(c.vs_raw_p50),
                fmt_ratio(c.vs_raw_p99),
            ));
        }
        s.push('\n');
        s
    }

    /// p50 and p99 of every case, iceoryx2 beside the socket.
    pub(crate) fn svg(&self) -> String {
        let groups: Vec<(String, Vec<(String, f64)>)> = self
            .comparisons
            .iter()
            .map(|c| {
                (
                    format!(
                        "{} {} {}",
                        match c.path {
                            MsgPath::Command => "cmd",
                            MsgPath::Progress => "prog",
                        },
                        c.rate.label(),
                        c.wait.label()
                    ),
                    vec![
                        ("iceoryx2 p50".to_string(), c.iceoryx2_p50_ns as f64),
                        ("iceoryx2 p99".to_string(), c.iceoryx2_p99_ns as f64),
                        ("Unix socket p50".to_string(), c.unix_socket_p50_ns as f64),
                        ("Unix socket p99".to_string(), c.unix_socket_p99_ns as f64),
                        ("iceoryx2 raw p50".to_string(), c.raw_p50_ns as f64),
                        ("iceoryx2 raw p99".to_string(), c.raw_p99_ns as f64),
                    ],
                )
            })
            .collect();
        report::bars_svg(
            "One-way latency: paracord's iceoryx2 services, a Unix socket, raw iceoryx2 (same run)",
            "one-way latency",
            &groups,
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn socket_bytes_are_the_whole_message_and_decode_to_it() {
        assert_eq!(Command::BYTES, std::mem::size_of::<Command>());
        assert_eq!(Progress::BYTES, std::mem::size_of::<Progress>());
        let c = Command::with_seq(7);
        let mut b = vec![0u8; Command::BYTES];
        c.encode(&mut b);
        let d = Command::decode(&b);
        assert_eq!(
            (d.stage, d.x, d.sent_ns, d.target_cell),
            (7, c.x, c.sent_ns, c.target_cell)
        );
        let p = Progress::with_seq(9);
        let mut b = vec![0u8; Progress::BYTES];
        p.encode(&mut b);
        let q = Progress::decode(&b);
        assert_eq!((q.stage_done, q.theta, q.status), (9, p.theta, p.status));
    }
}
