//! How the suites report: latency percentiles from an HdrHistogram, small
//! sample summaries, human-readable durations, and hand-written SVG plots.

use std::fmt::Write as _;

use hdrhistogram::Histogram;
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

/// Percentiles of a latency distribution, in nanoseconds. Promises
/// `p50_ns <= p99_ns <= p99_9_ns <= max_ns` and `count > 0`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[schemars(rename = "LatencyNs")]
pub struct Latency {
    /// Values recorded.
    pub count: u64,
    /// Median.
    pub p50_ns: u64,
    /// 99th percentile.
    pub p99_ns: u64,
    /// 99.9th percentile.
    pub p99_9_ns: u64,
    /// Largest value.
    pub max_ns: u64,
    /// Arithmetic mean.
    pub mean_ns: f64,
}

/// A histogram for nanosecond latencies: 1 ns to 100 s, 3 significant
/// digits (`saturating_record` clamps anything beyond).
pub(crate) fn histogram() -> Histogram<u64> {
    Histogram::new_with_bounds(1, 100_000_000_000, 3).expect("constant bounds: 1 <= 2 * 1 <= 1e11, 3 digits")
}

impl Latency {
    /// The percentiles of `h`, or `None` when it is empty.
    pub(crate) fn from_histogram(h: &Histogram<u64>) -> Option<Latency> {
        if h.is_empty() {
            return None;
        }
        let max = h.max();
        let q = |x: f64| h.value_at_quantile(x).min(max);
        Some(Latency {
            count: h.len(),
            p50_ns: q(0.5),
            p99_ns: q(0.99),
            p99_9_ns: q(0.999),
            max_ns: max,
            mean_ns: h.mean(),
        })
    }
}

/// A summary of a few timed repetitions, in nanoseconds. Promises
/// `min_ns <= median_ns <= max_ns` and `count > 0`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[schemars(rename = "StatsNs")]
pub struct Stats {
    /// Repetitions.
    pub count: u64,
    /// Fastest.
    pub min_ns: u64,
    /// Median (the lower middle value for an even count).
    pub median_ns: u64,
    /// Slowest.
    pub max_ns: u64,
}

impl Stats {
    /// The summary of `samples`, or `None` when there are none.
    pub(crate) fn from_ns(samples: &[u64]) -> Option<Stats> {
        let mut v = samples.to_vec();
        v.sort_unstable();
        Some(Stats {
            count: v.len() as u64,
            min_ns: *v.first()?,
            median_ns: v[(v.len() - 1) / 2],
            max_ns: *v.last()?,
        })
    }
}

/// `850 ns`, `12.3 µs`, `4.56 ms`, `1.2 s`: three significant digits, trailing zeros dropped.
pub(crate) fn fmt_ns(ns: f64) -> String {
    let (v, unit) = if ns < 1e3 {
        (ns, "ns")
    } else if ns < 1e6 {
        (ns / 1e3, "µs")
    } else if ns < 1e9 {
        (ns / 1e6, "ms")
    } else {
        (ns / 1e9, "s")
    };
    format!("{} {unit}", sig3(v))
}

/// `0.14×`, `2.9×`, `98×`, `1840×`: a ratio to three significant digits.
pub(crate) fn fmt_ratio(r: f64) -> String {
    format!("{}×", sig3(r))
}

/// `v` to three significant digits (no exponent), trailing zeros dropped.
fn sig3(v: f64) -> String {
    let decimals = if v >= 100.0 {
        0
    } else if v >= 10.0 {
        1
    } else {
        2
    };
    let s = format!("{v:.decimals$}");
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    }
}

/// `1 MB`, `176 MB`, `1.07 GB` (decimal units, three significant digits).
pub(crate) fn fmt_bytes(b: u64) -> String {
    let b = b as f64;
    if b < 1e6 {
        format!("{} kB", sig3(b / 1e3))
    } else if b < 1e9 {
        format!("{} MB", sig3(b / 1e6))
    } else {
        format!("{} GB", sig3(b / 1e9))
    }
}

/// One line of a plot: a name and its points.
#[derive(Clone, Debug)]
pub(crate) struct Series {
    /// Legend text.
    pub name: String,
    /// `(x, y)` points, both positive.
    pub points: Vec<(f64, f64)>,
}

const COLOURS: [&str; 8] = [
    "#1f77b4", "#d62728", "#2ca02c", "#ff7f0e", "#9467bd", "#8c564b", "#e377c2", "#17becf",
];
const W: f64 = 720.0;
const H: f64 = 440.0;
const LEFT: f64 = 80.0;
const RIGHT: f64 = 200.0;
const TOP: f64 = 40.0;
const BOTTOM: f64 = 60.0;

fn esc(s: &str) -> String {
    s.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;")
}

/// Decades `[lo, hi]` (powers of ten) covering the positive values given.
fn decades(values: impl Iterator<Item = f64>) -> (i32, i32) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in values.filter(|v| v.is_finite() && *v > 0.0) {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    if !lo.is_finite() {
        return (0, 1);
    }
    let (a, b) = (lo.log10().floor() as i32, hi.log10().ceil() as i32);
    (a, b.max(a + 1))
}

fn tick_label(e: i32, unit: &str) -> String {
    match unit {
        "s" => fmt_ns(10f64.powi(e) * 1e9),
        "ns" => fmt_ns(10f64.powi(e)),
        "B" => fmt_bytes(10f64.powi(e) as u64),
        _ => format!("1e{e}"),
    }
}

fn svg_open(out: &mut String, title: &str) {
    let _ = writeln!(
        out,
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{W}" height="{H}" viewBox="0 0 {W} {H}" font-family="sans-serif" font-size="12">"#
    );
    let _ = writeln!(out, r#"<rect width="{W}" height="{H}" fill="white"/>"#);
    let _ = writeln!(
        out,
        r#"<text x="{}" y="22" text-anchor="middle" font-size="15">{}</text>"#,
        (LEFT + W - RIGHT) / 2.0,
        esc(title)
    );
}

/// A log-log line plot; `x_unit`/`y_unit` are `s`, `ns`, `B` or anything
/// else (plain powers of ten) and pick the tick labels.
pub(crate) fn loglog_svg(
    title: &str,
    x_label: &str,
    x_unit: &str,
    y_label: &str,
    y_unit: &str,
    series: &[Series],
) -> String {
    let (x0, x1) = decades(series.iter().flat_map(|s| s.points.iter().map(|p| p.0)));
    let (y0, y1) = decades(series.iter().flat_map(|s| s.points.iter().map(|p| p.1)));
    let pw = W - LEFT - RIGHT;
    let ph = H - TOP - BOTTOM;
    let px = |x: f64| LEFT + (x.log10() - x0 as f64) / (x1 - x0) as f64 * pw;
    let py = |y: f64| TOP + ph - (y.log10() - y0 as f64) / (y1 - y0) as f64 * ph;
    let mut out = String::new();
    svg_open(&mut out, title);
    for e in x0..=x1 {
        let x = px(10f64.powi(e));
        let _ = writeln!(
            out,
            r##"<line x1="{x:.1}" y1="{TOP}" x2="{x:.1}" y2="{:.1}" stroke="#ddd"/><text x="{x:.1}" y="{:.1}" text-anchor="middle">{}</text>"##,
            TOP + ph,
            TOP + ph + 16.0,
            esc(&tick_label(e, x_unit))
        );
    }
    for e in y0..=y1 {
        let y = py(10f64.powi(e));
        let _ = writeln!(
            out,
            r##"<line x1="{LEFT}" y1="{y:.1}" x2="{:.1}" y2="{y:.1}" stroke="#ddd"/><text x="{:.1}" y="{:.1}" text-anchor="end">{}</text>"##,
            LEFT + pw,
            LEFT - 6.0,
            y + 4.0,
            esc(&tick_label(e, y_unit))
        );
    }
    let _ = writeln!(
        out,
        r#"<rect x="{LEFT}" y="{TOP}" width="{pw}" height="{ph}" fill="none" stroke="black"/>"#
    );
    let _ = writeln!(
        out,
        r#"<text x="{:.1}" y="{:.1}" text-anchor="middle">{}</text>"#,
        LEFT + pw / 2.0,
        H - 18.0,
        esc(x_label)
    );
    let _ = writeln!(
        out,
        r#"<text x="18" y="{:.1}" text-anchor="middle" transform="rotate(-90 18 {:.1})">{}</text>"#,
        TOP + ph / 2.0,
        TOP + ph / 2.0,
        esc(y_label)
    );
    for (k, s) in series.iter().enumerate() {
        let c = COLOURS[k % COLOURS.len()];
        let pts: Vec<String> = s
            .points
            .iter()
            .filter(|p| p.0 > 0.0 && p.1 > 0.0)
            .map(|p| format!("{:.1},{:.1}", px(p.0), py(p.1)))
            .collect();
        let _ = writeln!(
            out,
            r#"<polyline points="{}" fill="none" stroke="{c}" stroke-width="2"/>"#,
            pts.join(" ")
        );
        for p in &pts {
            let (x, y) = p.split_once(',').unwrap_or(("0", "0"));
            let _ = writeln!(out, r#"<circle cx="{x}" cy="{y}" r="3" fill="{c}"/>"#);
        }
        let ly = TOP + 10.0 + 18.0 * k as f64;
        let _ = writeln!(
            out,
            r#"<line x1="{:.1}" y1="{ly:.1}" x2="{:.1}" y2="{ly:.1}" stroke="{c}" stroke-width="2"/><text x="{:.1}" y="{:.1}">{}</text>"#,
            W - RIGHT + 12.0,
            W - RIGHT + 32.0,
            W - RIGHT + 38.0,
            ly + 4.0,
            esc(&s.name)
        );
    }
    out.push_str("</svg>\n");
    out
}

/// Grouped bars on a logarithmic nanosecond axis: one group per label, one
/// bar per `(legend, value)` in it, the same legends in every group.
pub(crate) fn bars_svg(title: &str, y_label: &str, groups: &[(String, Vec<(String, f64)>)]) -> String {
    let (y0, y1) = decades(groups.iter().flat_map(|g| g.1.iter().map(|b| b.1)));
    let legends: Vec<&str> = groups
        .first()
        .map(|g| g.1.iter().map(|b| b.0.as_str()).collect())
        .unwrap_or_default();
    let pw = W - LEFT - RIGHT;
    let ph = H - TOP - BOTTOM - 40.0;
    let py = |y: f64| TOP + ph - (y.max(10f64.powi(y0)).log10() - y0 as f64) / (y1 - y0) as f64 * ph;
    let mut out = String::new();
    svg_open(&mut out, title);
    for e in y0..=y1 {
        let y = py(10f64.powi(e));
        let _ = writeln!(
            out,
            r##"<line x1="{LEFT}" y1="{y:.1}" x2="{:.1}" y2="{y:.1}" stroke="#ddd"/><text x="{:.1}" y="{:.1}" text-anchor="end">{}</text>"##,
            LEFT + pw,
            LEFT - 6.0,
            y + 4.0,
            esc(&fmt_ns(10f64.powi(e)))
        );
    }
    let gw = pw / groups.len().max(1) as f64;
    let bw = (gw * 0.8) / legends.len().max(1) as f64;
    for (gi, (label, bars)) in groups.iter().enumerate() {
        let gx = LEFT + gi as f64 * gw + gw * 0.1;
        for (bi, (_, v)) in bars.iter().enumerate() {
            let c = COLOURS[bi % COLOURS.len()];
            let y = py(*v);
            let _ = writeln!(
                out,
                r#"<rect x="{:.1}" y="{y:.1}" width="{:.1}" height="{:.1}" fill="{c}"/>"#,
                gx + bi as f64 * bw,
                bw * 0.9,
                (TOP + ph - y).max(0.0)
            );
        }
        let lx = gx + gw * 0.4;
        let ly = TOP + ph + 12.0;
        let _ = writeln!(
            out,
            r#"<text x="{lx:.1}" y="{ly:.1}" text-anchor="end" font-size="10" transform="rotate(-40 {lx:.1} {ly:.1})">{}</text>"#,
            esc(label)
        );
    }
    let _ = writeln!(
        out,
        r#"<rect x="{LEFT}" y="{TOP}" width="{pw}" height="{ph}" fill="none" stroke="black"/>"#
    );
    let _ = writeln!(
        out,
        r#"<text x="18" y="{:.1}" text-anchor="middle" transform="rotate(-90 18 {:.1})">{}</text>"#,
        TOP + ph / 2.0,
        TOP + ph / 2.0,
        esc(y_label)
    );
    for (k, name) in legends.iter().enumerate() {
        let c = COLOURS[k % COLOURS.len()];
        let ly = TOP + 10.0 + 18.0 * k as f64;
        let _ = writeln!(
            out,
            r#"<rect x="{:.1}" y="{:.1}" width="14" height="10" fill="{c}"/><text x="{:.1}" y="{:.1}">{}</text>"#,
            W - RIGHT + 12.0,
            ly - 5.0,
            W - RIGHT + 32.0,
            ly + 4.0,
            esc(name)
        );
    }
    out.push_str("</svg>\n");
    out
}

/// The JSON Schema side of the suites' result types (`bench --json`).
///
/// The result types of the suite modules (`ipc_latency`, `lookup`, `attach`,
/// `solver`, `fleet`, `roadmap`, `free`) do not derive [`JsonSchema`]; these types
/// mirror them field for field, with the same serde names, and
/// [`super::super::BenchResults`] takes its schema from them. Every mirror is
/// built from the real type by an exhaustive destructuring (the `From`
/// impls), so a field added, removed, renamed or retyped in a suite fails to
/// compile here until the mirror follows; `tests/offline/schema.rs` checks a real
/// `bench --quick --json` file against the generated schema. (Once the suite
/// types derive `JsonSchema` themselves, their mirrors can go.)
#[allow(dead_code)] // the mirrors' fields are described, never read
pub(crate) mod schema {
    use schemars::JsonSchema;

    use super::{Latency, Stats};
    use crate::bench::{attach, fleet, free, ipc_latency, lookup, roadmap, scale, solver};

    /// How the bytes travel.
    #[derive(JsonSchema)]
    #[serde(rename_all = "kebab-case")]
    pub(crate) enum Transport {
        /// iceoryx2 shared memory, as the executive uses it.
        Iceoryx2,
        /// A Unix domain stream socket.
        UnixSocket,
        /// iceoryx2 used as its own ping-pong benchmark uses it (plain
        /// publish-subscribe, an event service per direction): the reference.
        Iceoryx2Raw,
    }

    impl From<&ipc_latency::Transport> for Transport {
        fn from(t: &ipc_latency::Transport) -> Transport {
            match t {
                ipc_latency::Transport::Iceoryx2 => Transport::Iceoryx2,
                ipc_latency::Transport::UnixSocket => Transport::UnixSocket,
                ipc_latency::Transport::Iceoryx2Raw => Transport::Iceoryx2Raw,
            }
        }
    }

    /// Which message is sent.
    #[derive(JsonSchema)]
    #[serde(rename_all = "kebab-case")]
    pub(crate) enum MsgPath {
        /// `Command`, executor → tracker.
        Command,
        /// `Progress`, tracker → executors.
        Progress,
    }

    impl From<&ipc_latency::MsgPath> for MsgPath {
        fn from(p: &ipc_latency::MsgPath) -> MsgPath {
            match p {
                ipc_latency::MsgPath::Command => MsgPath::Command,
                ipc_latency::MsgPath::Progress => MsgPath::Progress,
            }
        }
    }

    /// How often a message is sent.
    #[derive(JsonSchema)]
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

    impl From<&ipc_latency::Rate> for Rate {
        fn from(r: &ipc_latency::Rate) -> Rate {
            match r {
                ipc_latency::Rate::Hz100 => Rate::Hz100,
                ipc_latency::Rate::Khz1 => Rate::Khz1,
                ipc_latency::Rate::FlatOut => Rate::FlatOut,
            }
        }
    }

    /// How a receiver learns that a message is there.
    #[derive(JsonSchema)]
    #[serde(rename_all = "kebab-case")]
    pub(crate) enum WaitMode {
        /// Spinning on the subscriber or a non-blocking socket.
        BusyPoll,
        /// Sleeping until woken: iceoryx2 event + wait set, or a blocking `read`.
        Event,
    }

    impl From<&ipc_latency::WaitMode> for WaitMode {
        fn from(w: &ipc_latency::WaitMode) -> WaitMode {
            match w {
                ipc_latency::WaitMode::BusyPoll => WaitMode::BusyPoll,
                ipc_latency::WaitMode::Event => WaitMode::Event,
            }
        }
    }

    /// One case's figures.
    #[derive(JsonSchema)]
    pub(crate) struct CaseResult {
        /// Transport.
        transport: Transport,
        /// Message.
        path: MsgPath,
        /// Send rate.
        rate: Rate,
        /// Wait mode.
        wait: WaitMode,
        /// Bytes of one message.
        message_bytes: usize,
        /// One-way latency (round trip / 2), all rounds merged.
        one_way: Latency,
    }

    impl From<&ipc_latency::CaseResult> for CaseResult {
        fn from(c: &ipc_latency::CaseResult) -> CaseResult {
            let ipc_latency::CaseResult {
                transport,
                path,
                rate,
                wait,
                message_bytes,
                one_way,
            } = c;
            CaseResult {
                transport: transport.into(),
                path: path.into(),
                rate: rate.into(),
                wait: wait.into(),
                message_bytes: *message_bytes,
                one_way: *one_way,
            }
        }
    }

    /// iceoryx2 against the Unix socket for one (path, rate, wait).
    #[derive(JsonSchema)]
    pub(crate) struct Comparison {
        /// Message.
        path: MsgPath,
        /// Send rate.
        rate: Rate,
        /// Wait mode.
        wait: WaitMode,
        /// iceoryx2 one-way p99.
        iceoryx2_p99_ns: u64,
        /// Unix socket one-way p99.
        unix_socket_p99_ns: u64,
        /// Unix socket p99 / iceoryx2 p99 (the target asks for at least 5).
        p99_speedup: f64,
        /// iceoryx2 one-way p50.
        iceoryx2_p50_ns: u64,
        /// Unix socket one-way p50.
        unix_socket_p50_ns: u64,
        /// Whether iceoryx2's p99 is at most a fifth of the socket's.
        target_met: bool,
        /// The socket p99 / iceoryx2 p99 that the performance issue asks for:
        /// 1 with event wake-ups, 20 busy-polling.
        p99_target: f64,
        /// Whether `p99_speedup` reaches `p99_target`.
        p99_target_met: bool,
        /// iceoryx2 raw (its own ping-pong pattern) one-way p50.
        raw_p50_ns: u64,
        /// iceoryx2 raw one-way p99.
        raw_p99_ns: u64,
        /// paracord's services p50 / raw p50.
        vs_raw_p50: f64,
        /// paracord's services p99 / raw p99.
        vs_raw_p99: f64,
        /// Whether paracord's services are within 1.5× of raw at p50 and p99.
        within_1_5x_of_raw: bool,
    }

    impl From<&ipc_latency::Comparison> for Comparison {
        fn from(c: &ipc_latency::Comparison) -> Comparison {
            let ipc_latency::Comparison {
                path,
                rate,
                wait,
                iceoryx2_p99_ns,
                unix_socket_p99_ns,
                p99_speedup,
                iceoryx2_p50_ns,
                unix_socket_p50_ns,
                target_met,
                p99_target,
                p99_target_met,
                raw_p50_ns,
                raw_p99_ns,
                vs_raw_p50,
                vs_raw_p99,
                within_1_5x_of_raw,
            } = c;
            Comparison {
                path: path.into(),
                rate: rate.into(),
                wait: wait.into(),
                iceoryx2_p99_ns: *iceoryx2_p99_ns,
                unix_socket_p99_ns: *unix_socket_p99_ns,
                p99_speedup: *p99_speedup,
                iceoryx2_p50_ns: *iceoryx2_p50_ns,
                unix_socket_p50_ns: *unix_socket_p50_ns,
                target_met: *target_met,
                p99_target: *p99_target,
                p99_target_met: *p99_target_met,
                raw_p50_ns: *raw_p50_ns,
                raw_p99_ns: *raw_p99_ns,
                vs_raw_p50: *vs_raw_p50,
                vs_raw_p99: *vs_raw_p99,
                within_1_5x_of_raw: *within_1_5x_of_raw,
            }
        }
    }

    /// The IPC suite's figures.
    #[derive(JsonSchema)]
    pub(crate) struct IpcResults {
        /// How the peers were placed.
        pinning: String,
        /// The target.
        target: String,
        /// Rounds per case: each transport's samples are split into this many
        /// runs, alternating with the other transport's.
        rounds: u64,
        /// Every case.
        cases: Vec<CaseResult>,
        /// iceoryx2 against the socket, case by case.
        comparisons: Vec<Comparison>,
    }

    impl From<&ipc_latency::IpcResults> for IpcResults {
        fn from(r: &ipc_latency::IpcResults) -> IpcResults {
            let ipc_latency::IpcResults {
                pinning,
                target,
                rounds,
                cases,
                comparisons,
            } = r;
            IpcResults {
                pinning: pinning.clone(),
                target: target.clone(),
                rounds: *rounds,
                cases: cases.iter().map(Into::into).collect(),
                comparisons: comparisons.iter().map(Into::into).collect(),
            }
        }
    }

    /// One table's decision latency.
    #[derive(JsonSchema)]
    pub(crate) struct LookupCase {
        /// `3x200`: robots × cells per robot.
        table: String,
        /// Joint states.
        states: u64,
        /// Table bytes.
        bytes: u64,
        /// How states were drawn and how warm the caches were.
        access: String,
        /// Decisions at states with a strategy.
        decision: Latency,
        /// Sampled states without a strategy (timed, not counted).
        skipped_no_strategy: u64,
        /// Whether p99 < 1 µs.
        target_met: bool,
    }

    impl From<&lookup::LookupCase> for LookupCase {
        fn from(c: &lookup::LookupCase) -> LookupCase {
            let lookup::LookupCase {
                table,
                states,
                bytes,
                access,
                decision,
                skipped_no_strategy,
                target_met,
            } = c;
            LookupCase {
                table: table.clone(),
                states: *states,
                bytes: *bytes,
                access: access.clone(),
                decision: *decision,
                skipped_no_strategy: *skipped_no_strategy,
                target_met: *target_met,
            }
        }
    }

    /// The lookup suite's figures.
    #[derive(JsonSchema)]
    pub(crate) struct LookupResults {
        /// The target.
        target: String,
        /// Cost of the two clock reads around each decision (included in the figures).
        timer_overhead: Latency,
        /// Every table.
        cases: Vec<LookupCase>,
    }

    impl From<&lookup::LookupResults> for LookupResults {
        fn from(r: &lookup::LookupResults) -> LookupResults {
            let lookup::LookupResults {
                target,
                timer_overhead,
                cases,
            } = r;
            LookupResults {
                target: target.clone(),
                timer_overhead: *timer_overhead,
                cases: cases.iter().map(Into::into).collect(),
            }
        }
    }

    /// One table size.
    #[derive(JsonSchema)]
    pub(crate) struct AttachCase {
        /// `3x355`: robots × cells per robot.
        table: String,
        /// Joint states.
        states: u64,
        /// Table bytes.
        bytes: u64,
        /// Seconds to build and write the table (for orientation).
        build_s: f64,
        /// Attach: start to first valid decision.
        attach: Stats,
        /// Attach: opening the iceoryx2 node and ports.
        attach_setup: Stats,
        /// Attach setup, part 1: creating the node.
        attach_node: Stats,
        /// Attach setup, part 2: the events service and ports.
        attach_events: Stats,
        /// Attach setup, part 3: the table service and subscriber.
        attach_subscriber: Stats,
        /// Attach: hello, receive and parse.
        attach_receive_parse: Stats,
        /// Attach: the first decision.
        attach_lookup: Stats,
        /// Attach without the node and port setup: hello, receive, parse, first decision.
        attach_without_setup: Stats,
        /// Load: start to first valid decision.
        load: Stats,
        /// Load: reading and verifying the file.
        load_read_verify: Stats,
        /// Load: the first decision.
        load_lookup: Stats,
        /// Load median / attach median.
        speedup: f64,
        /// Load median / median of attach without the node and port setup.
        speedup_excluding_setup: f64,
        /// For the 1 GB table: whether the speed-up is at least 100.
        #[serde(skip_serializing_if = "Option::is_none")]
        #[schemars(with = "bool")]
        target_met: Option<bool>,
    }

    impl From<&attach::AttachCase> for AttachCase {
        fn from(c: &attach::AttachCase) -> AttachCase {
            let attach::AttachCase {
                table,
                states,
                bytes,
                build_s,
                attach,
                attach_setup,
                attach_node,
                attach_events,
                attach_subscriber,
                attach_receive_parse,
                attach_lookup,
                attach_without_setup,
                load,
                load_read_verify,
                load_lookup,
                speedup,
                speedup_excluding_setup,
                target_met,
            } = c;
            AttachCase {
                table: table.clone(),
                states: *states,
                bytes: *bytes,
                build_s: *build_s,
                attach: *attach,
                attach_setup: *attach_setup,
                attach_node: *attach_node,
                attach_events: *attach_events,
                attach_subscriber: *attach_subscriber,
                attach_receive_parse: *attach_receive_parse,
                attach_lookup: *attach_lookup,
                attach_without_setup: *attach_without_setup,
                load: *load,
                load_read_verify: *load_read_verify,
                load_lookup: *load_lookup,
                speedup: *speedup,
                speedup_excluding_setup: *speedup_excluding_setup,
                target_met: *target_met,
            }
        }
    }

    /// The attach suite's figures.
    #[derive(JsonSchema)]
    pub(crate) struct AttachResults {
        /// The target.
        target: String,
        /// The shared-memory service used and what it costs.
        service: String,
        /// The state of the file baseline.
        baseline: String,
        /// Every size.
        cases: Vec<AttachCase>,
    }

    impl From<&attach::AttachResults> for AttachResults {
        fn from(r: &attach::AttachResults) -> AttachResults {
            let attach::AttachResults {
                target,
                service,
                baseline,
                cases,
            } = r;
            AttachResults {
                target: target.clone(),
                service: service.clone(),
                baseline: baseline.clone(),
                cases: cases.iter().map(Into::into).collect(),
            }
        }
    }

    /// One size.
    #[derive(JsonSchema)]
    pub(crate) struct SolverCase {
        /// Robots.
        robots: usize,
        /// Cells per robot (steps of the synthetic generator).
        cells_per_robot: u32,
        /// Joint states.
        states: u64,
        /// Entries (minimal strategies summed over states).
        entries: u64,
        /// Bytes of the written table.
        table_bytes: u64,
        /// Table bytes per joint state.
        bytes_per_state: f64,
        /// Pairwise tables on one thread, seconds.
        cspace_1_thread_s: f64,
        /// Pairwise tables on all cores, seconds.
        cspace_all_cores_s: f64,
        /// The DP on one thread, seconds.
        dp_s: f64,
        /// Joint states per second of the DP on one thread.
        dp_states_per_s: f64,
        /// The DP on all cores (the wavefront), seconds.
        dp_all_cores_s: f64,
        /// Writing the table file (checksums, write, fsync), seconds.
        write_s: f64,
        /// Pairwise tables and DP on all cores plus the write: `paracord build`
        /// without its start-up and scenario parsing, seconds.
        end_to_end_s: f64,
        /// Joint states per second of pairwise tables + DP, both on all cores.
        build_states_per_s: f64,
    }

    impl From<&solver::SolverCase> for SolverCase {
        fn from(c: &solver::SolverCase) -> SolverCase {
            let solver::SolverCase {
                robots,
                cells_per_robot,
                states,
                entries,
                table_bytes,
                bytes_per_state,
                cspace_1_thread_s,
                cspace_all_cores_s,
                dp_s,
                dp_states_per_s,
                dp_all_cores_s,
                write_s,
                end_to_end_s,
                build_states_per_s,
            } = c;
            SolverCase {
                robots: *robots,
                cells_per_robot: *cells_per_robot,
                states: *states,
                entries: *entries,
                table_bytes: *table_bytes,
                bytes_per_state: *bytes_per_state,
                cspace_1_thread_s: *cspace_1_thread_s,
                cspace_all_cores_s: *cspace_all_cores_s,
                dp_s: *dp_s,
                dp_states_per_s: *dp_states_per_s,
                dp_all_cores_s: *dp_all_cores_s,
                write_s: *write_s,
                end_to_end_s: *end_to_end_s,
                build_states_per_s: *build_states_per_s,
            }
        }
    }

    /// The solver suite's figures.
    #[derive(JsonSchema)]
    pub(crate) struct SolverResults {
        /// Threads used for "all cores".
        cores: usize,
        /// Runs per figure (the median is reported).
        runs: usize,
        /// Every size.
        cases: Vec<SolverCase>,
    }

    impl From<&solver::SolverResults> for SolverResults {
        fn from(r: &solver::SolverResults) -> SolverResults {
            let solver::SolverResults { cores, runs, cases } = r;
            SolverResults {
                cores: *cores,
                runs: *runs,
                cases: cases.iter().map(Into::into).collect(),
            }
        }
    }

    /// What the fleet suite measured.
    #[derive(JsonSchema)]
    pub(crate) struct FleetResults {
        /// Scenario name.
        scenario: String,
        /// Robots in the fleet.
        robots: usize,
        /// How the run ended.
        #[schemars(with = "crate::fleet::report::Outcome")]
        outcome: String,
        /// Wall-clock seconds of the run.
        wall_seconds: f64,
        /// Stage boundary (the completing report sent) → command sent, across processes.
        boundary_to_command: crate::fleet::report::Latency,
        /// Last progress report received → command sent, inside the executor.
        progress_to_command: crate::fleet::report::Latency,
    }

    impl From<&fleet::FleetResults> for FleetResults {
        fn from(r: &fleet::FleetResults) -> FleetResults {
            let fleet::FleetResults {
                scenario,
                robots,
                outcome,
                wall_seconds,
                boundary_to_command,
                progress_to_command,
            } = r;
            FleetResults {
                scenario: scenario.clone(),
                robots: *robots,
                outcome: outcome.clone(),
                wall_seconds: *wall_seconds,
                boundary_to_command: boundary_to_command.clone(),
                progress_to_command: progress_to_command.clone(),
            }
        }
    }

    /// One input.
    #[derive(JsonSchema)]
    pub(crate) struct RoadmapCase {
        /// Scenario file.
        file: String,
        /// Robots.
        robots: usize,
        /// Cells per robot.
        cells: Vec<u32>,
        /// Joint states.
        states: u64,
        /// Entries.
        entries: u64,
        /// Table bytes.
        table_bytes: u64,
        /// Builds timed (the median is reported).
        runs: usize,
        /// Pairwise motion tables, seconds (median).
        pairwise_s: f64,
        /// The DP, seconds (median).
        dp_s: f64,
        /// Peak resident memory of this process during the build (the
        /// pairwise tables, the DP and the table's bytes), bytes (Linux
        /// VmHWM, reset before).
        peak_rss_bytes: Option<u64>,
        /// The label-setting alone on the same space, seconds (one run), where measured.
        plain_dp_s: Option<f64>,
        /// Start states answered in the comparison.
        queries: usize,
        /// Median seconds of one A* query.
        astar_median_s: f64,
        /// Median search nodes A* expanded.
        astar_median_expanded: u64,
        /// Median seconds of one table answer (select + walk to the goal).
        table_answer_median_s: f64,
        /// Queries after which build + table answers cost less than A* queries.
        break_even_queries: Option<u64>,
        /// Whether every A* optimum equalled the table's minimal equal-weight sum.
        sums_agree: bool,
    }

    impl From<&roadmap::RoadmapCase> for RoadmapCase {
        fn from(c: &roadmap::RoadmapCase) -> RoadmapCase {
            let roadmap::RoadmapCase {
                file,
                robots,
                cells,
                states,
                entries,
                table_bytes,
                runs,
                pairwise_s,
                dp_s,
                peak_rss_bytes,
                plain_dp_s,
                queries,
                astar_median_s,
                astar_median_expanded,
                table_answer_median_s,
                break_even_queries,
                sums_agree,
            } = c;
            RoadmapCase {
                file: file.clone(),
                robots: *robots,
                cells: cells.clone(),
                states: *states,
                entries: *entries,
                table_bytes: *table_bytes,
                runs: *runs,
                pairwise_s: *pairwise_s,
                dp_s: *dp_s,
                peak_rss_bytes: *peak_rss_bytes,
                plain_dp_s: *plain_dp_s,
                queries: *queries,
                astar_median_s: *astar_median_s,
                astar_median_expanded: *astar_median_expanded,
                table_answer_median_s: *table_answer_median_s,
                break_even_queries: *break_even_queries,
                sums_agree: *sums_agree,
            }
        }
    }

    /// The roadmap suite's figures.
    #[derive(JsonSchema)]
    pub(crate) struct RoadmapResults {
        /// Every input.
        cases: Vec<RoadmapCase>,
    }

    impl From<&roadmap::RoadmapResults> for RoadmapResults {
        fn from(r: &roadmap::RoadmapResults) -> RoadmapResults {
            let roadmap::RoadmapResults { cases } = r;
            RoadmapResults {
                cases: cases.iter().map(Into::into).collect(),
            }
        }
    }

    /// How one method did on one fleet of the scale suite.
    #[derive(JsonSchema)]
    pub(crate) struct ScaleRun {
        /// `coordinated`, `prioritised` or `exact`.
        method: String,
        /// Seconds from the scenario to the joint plan (pairwise tables included).
        seconds: f64,
        /// Peak resident memory of the bench process during it (Linux VmHWM, reset before).
        peak_rss_bytes: Option<u64>,
        /// Sum over the robots of the stages before each is at its goal for good.
        sum_of_losses: u64,
        /// The largest loss: stages until the last robot arrives.
        makespan: u32,
        /// Joint states of every dynamic program run (0 for prioritised planning).
        dp_states: u64,
        /// Bytes of the tables the method builds (0 for prioritised planning).
        table_bytes: u64,
        /// Levels of coordination (coordinated only).
        levels: Option<usize>,
    }

    impl From<&scale::ScaleRun> for ScaleRun {
        fn from(r: &scale::ScaleRun) -> ScaleRun {
            let scale::ScaleRun {
                method,
                seconds,
                peak_rss_bytes,
                sum_of_losses,
                makespan,
                dp_states,
                table_bytes,
                levels,
            } = r;
            ScaleRun {
                method: method.clone(),
                seconds: *seconds,
                peak_rss_bytes: *peak_rss_bytes,
                sum_of_losses: *sum_of_losses,
                makespan: *makespan,
                dp_states: *dp_states,
                table_bytes: *table_bytes,
                levels: *levels,
            }
        }
    }

    /// One fleet size of the scale suite.
    #[derive(JsonSchema)]
    pub(crate) struct ScaleCase {
        /// The generated scenario's name.
        scenario: String,
        /// Robots.
        robots: usize,
        /// Cells of the longest path.
        max_cells: u32,
        /// Every robot's own shortest time, summed: a lower bound on the sum of losses.
        lower_bound: u64,
        /// The methods, in the order coordinated, prioritised, exact (where run).
        runs: Vec<ScaleRun>,
    }

    impl From<&scale::ScaleCase> for ScaleCase {
        fn from(c: &scale::ScaleCase) -> ScaleCase {
            let scale::ScaleCase {
                scenario,
                robots,
                max_cells,
                lower_bound,
                runs,
            } = c;
            ScaleCase {
                scenario: scenario.clone(),
                robots: *robots,
                max_cells: *max_cells,
                lower_bound: *lower_bound,
                runs: runs.iter().map(Into::into).collect(),
            }
        }
    }

    /// The scale suite's figures.
    #[derive(JsonSchema)]
    pub(crate) struct ScaleResults {
        /// Every fleet size.
        cases: Vec<ScaleCase>,
    }

    impl From<&scale::ScaleResults> for ScaleResults {
        fn from(r: &scale::ScaleResults) -> ScaleResults {
            let scale::ScaleResults { cases } = r;
            ScaleResults {
                cases: cases.iter().map(Into::into).collect(),
            }
        }
    }

    /// Which table a free-motion case builds.
    #[derive(JsonSchema)]
    #[serde(rename_all = "lowercase")]
    pub(crate) enum FreeKind {
        /// The complete sets of minimal strategies (label-setting DP).
        Pareto,
        /// The weighted navigation function (Dial's algorithm), 6 bytes per state.
        Navigation,
    }

    impl From<&free::FreeKind> for FreeKind {
        fn from(k: &free::FreeKind) -> FreeKind {
            match k {
                free::FreeKind::Pareto => FreeKind::Pareto,
                free::FreeKind::Navigation => FreeKind::Navigation,
            }
        }
    }

    /// One free-motion build.
    #[derive(JsonSchema)]
    pub(crate) struct FreeCase {
        /// Which table.
        kind: FreeKind,
        /// Side of the square workspace, metres (= cells along a side).
        side: u32,
        /// Robots.
        robots: usize,
        /// Cells per robot.
        cells: Vec<u32>,
        /// Joint states (the product of the cells).
        states: u64,
        /// Joint states whose robots are clear of each other.
        valid_states: u64,
        /// Entries (minimal strategies summed over states; navigation function:
        /// states with a strategy).
        entries: u64,
        /// Weights of the navigation function (empty for the Pareto table).
        weights: Vec<u32>,
        /// Builds timed (the median is reported).
        runs: usize,
        /// Pairwise motion tables (all cores), seconds (median).
        pairwise_s: f64,
        /// The DP (one thread), seconds (median).
        dp_s: f64,
        /// Joint states per second of the DP.
        dp_states_per_s: f64,
        /// Joint states per second of pairwise tables + DP.
        build_states_per_s: f64,
        /// Bytes of the table as written.
        table_bytes: u64,
        /// Table bytes per joint state.
        bytes_per_state: f64,
        /// Peak resident memory of this process over one build, bytes (Linux
        /// VmHWM, reset before each build; the largest of the runs).
        peak_rss_bytes: Option<u64>,
        /// The issue's target for pairwise + DP, seconds.
        target_s: Option<f64>,
        /// The issue's memory target for the peak, bytes.
        target_bytes: Option<u64>,
        /// Whether the median build (and the peak, if targeted) met the targets.
        target_met: Option<bool>,
    }

    impl From<&free::FreeCase> for FreeCase {
        fn from(c: &free::FreeCase) -> FreeCase {
            let free::FreeCase {
                kind,
                side,
                robots,
                cells,
                states,
                valid_states,
                entries,
                weights,
                runs,
                pairwise_s,
                dp_s,
                dp_states_per_s,
                build_states_per_s,
                table_bytes,
                bytes_per_state,
                peak_rss_bytes,
                target_s,
                target_bytes,
                target_met,
            } = c;
            FreeCase {
                kind: kind.into(),
                side: *side,
                robots: *robots,
                cells: cells.clone(),
                states: *states,
                valid_states: *valid_states,
                entries: *entries,
                weights: weights.clone(),
                runs: *runs,
                pairwise_s: *pairwise_s,
                dp_s: *dp_s,
                dp_states_per_s: *dp_states_per_s,
                build_states_per_s: *build_states_per_s,
                table_bytes: *table_bytes,
                bytes_per_state: *bytes_per_state,
                peak_rss_bytes: *peak_rss_bytes,
                target_s: *target_s,
                target_bytes: *target_bytes,
                target_met: *target_met,
            }
        }
    }

    /// A free-motion case not run, and why.
    #[derive(JsonSchema)]
    pub(crate) struct FreeSkipped {
        /// Which table.
        kind: FreeKind,
        /// Side of the square workspace.
        side: u32,
        /// Robots.
        robots: usize,
        /// Joint states.
        states: u64,
        /// Why it did not run (and how to run it, if it can).
        reason: String,
    }

    impl From<&free::FreeSkipped> for FreeSkipped {
        fn from(k: &free::FreeSkipped) -> FreeSkipped {
            let free::FreeSkipped {
                kind,
                side,
                robots,
                states,
                reason,
            } = k;
            FreeSkipped {
                kind: kind.into(),
                side: *side,
                robots: *robots,
                states: *states,
                reason: reason.clone(),
            }
        }
    }

    /// The free-motion suite's figures.
    #[derive(JsonSchema)]
    pub(crate) struct FreeResults {
        /// The collision model of every case.
        collision_model: String,
        /// Every build.
        cases: Vec<FreeCase>,
        /// Cases not run.
        skipped: Vec<FreeSkipped>,
    }

    impl From<&free::FreeResults> for FreeResults {
        fn from(r: &free::FreeResults) -> FreeResults {
            let free::FreeResults {
                collision_model,
                cases,
                skipped,
            } = r;
            FreeResults {
                collision_model: collision_model.clone(),
                cases: cases.iter().map(Into::into).collect(),
                skipped: skipped.iter().map(Into::into).collect(),
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn percentiles_are_ordered_and_counted() {
        let mut h = histogram();
        for v in 1..=10_000u64 {
            h.saturating_record(v * 37 % 9973 + 1);
        }
        let l = Latency::from_histogram(&h).unwrap();
        assert_eq!(l.count, 10_000);
        assert!(l.p50_ns > 4_000 && l.p50_ns < 6_000, "{l:?}");
        h.saturating_record(3_000_000_000);
        assert!(Latency::from_histogram(&h).unwrap().max_ns > 2_990_000_000);
        assert!(l.p50_ns <= l.p99_ns && l.p99_ns <= l.p99_9_ns && l.p99_9_ns <= l.max_ns);
    }

    #[test]
    fn stats_of_an_odd_count_take_the_middle_value() {
        let s = Stats::from_ns(&[5, 1, 3]).unwrap();
        assert_eq!((s.min_ns, s.median_ns, s.max_ns, s.count), (1, 3, 5, 3));
        assert!(Stats::from_ns(&[]).is_none());
    }

    #[test]
    fn durations_print_in_the_unit_that_fits() {
        assert_eq!(fmt_ns(850.0), "850 ns");
        assert_eq!(fmt_ns(12_300.0), "12.3 µs");
        assert_eq!(fmt_ns(1_000.0), "1 µs");
        assert_eq!(fmt_ns(4_560_000.0), "4.56 ms");
    }

    #[test]
    fn plots_are_closed_svg_documents() {
        let s = loglog_svg(
            "t",
            "x",
            "B",
            "y",
            "s",
            &[Series {
                name: "a<b".into(),
                points: vec![(1e3, 1e-3), (1e6, 1.0)],
            }],
        );
        assert!(s.starts_with("<svg") && s.ends_with("</svg>\n") && s.contains("a&lt;b"));
        let b = bars_svg(
            "t",
            "y",
            &[("g".into(), vec![("p50".into(), 100.0), ("p99".into(), 1e4)])],
        );
        assert!(b.starts_with("<svg") && b.ends_with("</svg>\n"));
    }
}
