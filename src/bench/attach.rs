//! From executor start to its first valid lookup, attaching to the table in
//! shared memory against loading the table file, in the same run.
//!
//! For each size (tables of `crossing_star` with 3 robots; about 1 MB, 10 MB,
//! 100 MB and 1 GB, the last two left out with `--quick`):
//!
//! 1. the table is built and written to a file in the temporary directory;
//! 2. the real publisher, `paracord publish FILE --fleet bench-PID-attachK`,
//!    loads it into one shared-memory sample (paracord's own table service,
//!    `ipc::table_service`);
//! 3. fresh processes, alternately, measure from the start of their work
//!    (before the iceoryx2 node exists) to the first valid decision at the
//!    start state ([`super::lookup::decide`]):
//!    - *attach*: node, fleet wake-up and table subscriber (as an executor
//!      opens them), then `ipc::TableReceiver::wait_for` as the executor
//!      calls it (hello to the publisher, receive the sample,
//!      `TableLayout::parse`), decide;
//!    - *load*: `TableBuf::load` (read the file and check every checksum,
//!      as the publisher and `paracord inspect` do), decide.
//!
//! The file is in the page cache (it was just written and read), which is
//! the baseline's best case. The ratio is load median / attach median.

use std::path::PathBuf;
use std::time::{Duration, Instant};

use serde::{Deserialize, Serialize};

use super::lookup::{bench_weights, decide};
use super::report::{self, fmt_bytes, fmt_ns, fmt_ratio, Series, Stats};
use super::{parse_peer, parse_spec, peer_output, BenchError, Peer, Pinning, Scratch};
use crate::build::{self, BuildOptions};
use crate::fleet::ipc::{self, TableReceiver, Wakeup};
use crate::model::scenario::CollisionModel;
use crate::progress::Silent;
use crate::table::{self, TableBuf};

/// What an attaching process is told.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub(crate) struct AttachSpec {
    /// Fleet whose table to attach to.
    pub fleet: String,
    /// Seconds to wait for the table before giving up.
    pub wait_s: u64,
}

/// What a loading process is told.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub(crate) struct LoadSpec {
    /// The table file.
    pub file: PathBuf,
}

/// One attaching process's times, ns from the start of its work.
#[derive(Clone, Copy, Debug, Serialize, Deserialize)]
pub(crate) struct AttachSample {
    /// The iceoryx2 node created (`ipc::node`).
    pub node_ns: u64,
    /// Then: the fleet's events service, listener and notifier opened.
    pub events_ns: u64,
    /// Then: the table service and its subscriber opened.
    pub subscriber_ns: u64,
    /// Node, wake-up service and table subscriber opened (the sum of the three).
    pub setup_ns: u64,
    /// Then: hello sent, sample received and parsed.
    pub receive_parse_ns: u64,
    /// Then: the first decision.
    pub lookup_ns: u64,
    /// Start to first valid decision.
    pub total_ns: u64,
    /// Table bytes seen.
    pub bytes: u64,
}

/// One loading process's times, ns from the start of its work.
#[derive(Clone, Copy, Debug, Serialize, Deserialize)]
pub(crate) struct LoadSample {
    /// File read and verified.
    pub load_ns: u64,
    /// Then: the first decision.
    pub lookup_ns: u64,
    /// Start to first valid decision.
    pub total_ns: u64,
    /// Table bytes read.
    pub bytes: u64,
}

/// One table size.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub(crate) struct AttachCase {
    /// `3x355`: robots × cells per robot.
    pub table: String,
    /// Joint states.
    pub states: u64,
    /// Table bytes.
    pub bytes: u64,
    /// Seconds to build and write the table (for orientation).
    pub build_s: f64,
    /// Attach: start to first valid decision.
    pub attach: Stats,
    /// Attach: opening the iceoryx2 node and ports.
    pub attach_setup: Stats,
    /// Attach setup, part 1: creating the node.
    pub attach_node: Stats,
    /// Attach setup, part 2: the events service and ports.
    pub attach_events: Stats,
    /// Attach setup, part 3: the table service and subscriber.
    pub attach_subscriber: Stats,
    /// Attach: hello, receive and parse.
    pub attach_receive_parse: Stats,
    /// Attach: the first decision.
    pub attach_lookup: Stats,
    /// Attach without the node and port setup: hello, receive, parse, first decision.
    pub attach_without_setup: Stats,
    /// Load: start to first valid decision.
    pub load: Stats,
    /// Load: reading and verifying the file.
    pub load_read_verify: Stats,
    /// Load: the first decision.
    pub load_lookup: Stats,
    /// Load median / attach median.
    pub speedup: f64,
    /// Load median / median of attach without the node and port setup.
    pub speedup_excluding_setup: f64,
    /// For the 1 GB table: whether the speed-up is at least 100.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub target_met: Option<bool>,
}

/// The attach suite's figures.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub(crate) struct AttachResults {
    /// The target.
    pub target: String,
    /// The shared-memory service used and what it costs.
    pub service: String,
    /// The state of the file baseline.
    pub baseline: String,
    /// Every size.
    pub cases: Vec<AttachCase>,
}

/// Cells per robot (3 robots) for about 1 MB, 10 MB, 100 MB and 1 GB.
const CELLS: [u32; 4] = [35, 76, 165, 355];

/// Runs the suite.
pub(crate) fn run(quick: bool) -> Result<AttachResults, BenchError> {
    let scratch = Scratch::new("attach")?;
    let sizes: &[u32] = if quick { &CELLS[..2] } else { &CELLS };
    let reps = if quick { 3 } else { 7 };
    let mut cases = Vec::new();
    for (k, &cells) in sizes.iter().enumerate() {
        let fleet = format!("bench-{}-attach{k}", std::process::id());
        let r = measure(&scratch, 3, cells, &fleet, reps);
        super::clean_up_dead_peers(&fleet);
        cases.push(r?);
    }
    Ok(AttachResults {
        target: "attaching to a 1 GB table at least 100× faster than loading it".into(),
        service: "paracord's table service as `paracord publish` opens it (src/ipc.rs table_service: \
                  max_subscribers 24, subscriber buffer 1, borrowed 2, history 1): its data segment is \
                  preallocated for 74 samples, so 74 × the table's bytes of sparse /dev/shm (74 GB for 1 GB; \
                  only the published sample's pages are resident)"
            .into(),
        baseline: "TableBuf::load (read + header, metadata and body CRC-32) of a file in the page cache"
            .into(),
        cases,
    })
}

fn measure(
    scratch: &Scratch,
    robots: usize,
    cells: u32,
    fleet: &str,
    reps: usize,
) -> Result<AttachCase, BenchError> {
    let label = format!("{robots}x{cells}");
    let path = scratch.dir.join(format!("star{label}.table"));
    let t = Instant::now();
    let (states, bytes) = {
        let file = crate::model::synthetic::crossing_star(robots, cells, 1, CollisionModel::Synchronous);
        let scenario =
            crate::model::synthetic::validated(&file).map_err(|e| BenchError::input(&file.name, e))?;
        let built = build::build(&scenario, BuildOptions { threads: 0 }, &Silent)
            .map_err(|e| BenchError::input(&file.name, e))?;
        let bytes = table::write_file(&path, built.parts())
            .map_err(BenchError::io(format!("writing {}", path.display())))?;
        (built.meta.states, bytes)
    };
    let build_s = t.elapsed().as_secs_f64();
    eprintln!(
        "paracord bench attach: {label}: {} table built in {build_s:.1} s",
        fmt_bytes(bytes)
    );
    let log = scratch.dir.join(format!("publish-{label}.log"));
    let path_text = path.display().to_string();
    let mut publisher = Peer::paracord(&["publish", &path_text, "--fleet", fleet], &log)?;
    let unpinned = Pinning { taskset: false };
    let attach_spec = AttachSpec {
        fleet: fleet.to_string(),
        wait_s: 600,
    };
    let publisher_failed = |what: &str| {
        let text = std::fs::read_to_string(&log).unwrap_or_default();
        BenchError::peer(
            format!("paracord publish {path_text}"),
            format!("{what}; its log: {}", text.trim()),
        )
    };
    // Warm-up, not recorded: waits until the publisher has the table out.
    let mut warm = Peer::bench("attach-shm", &attach_spec, &unpinned, None)?;
    loop {
        if warm.exited() {
            warm.finish(Duration::from_secs(1))?;
            break;
        }
        if publisher.exited() {
            return Err(publisher_failed("exited before publishing"));
        }
        std::thread::sleep(Duration::from_millis(10));
    }
    let mut attach = Vec::new();
    let mut load = Vec::new();
    for _ in 0..reps {
        let out =
            Peer::bench("attach-shm", &attach_spec, &unpinned, None)?.finish(Duration::from_secs(120))?;
        attach.push(parse_peer::<AttachSample>("bench peer attach-shm", &out)?);
        let out = Peer::bench("attach-file", &LoadSpec { file: path.clone() }, &unpinned, None)?
            .finish(Duration::from_secs(300))?;
        load.push(parse_peer::<LoadSample>("bench peer attach-file", &out)?);
    }
    if publisher.exited() {
        return Err(publisher_failed("exited during the measurement"));
    }
    crate::fleet::control::stop(fleet).map_err(|e| BenchError::peer(format!("stopping fleet {fleet}"), e))?;
    publisher.finish(Duration::from_secs(30))?;
    let _ = std::fs::remove_file(&path);

    let stats = |v: Vec<u64>| Stats::from_ns(&v).ok_or_else(|| BenchError::input(&label, "no repetitions"));
    let attach_total = stats(attach.iter().map(|a| a.total_ns).collect())?;
    let attach_no_setup = stats(attach.iter().map(|a| a.total_ns - a.setup_ns).collect())?;
    let load_total = stats(load.iter().map(|l| l.total_ns).collect())?;
    let speedup = load_total.median_ns as f64 / attach_total.median_ns.max(1) as f64;
    let case = AttachCase {
        table: label.clone(),
        states,
        bytes,
        build_s,
        attach: attach_total,
        attach_setup: stats(attach.iter().map(|a| a.setup_ns).collect())?,
        attach_node: stats(attach.iter().map(|a| a.node_ns).collect())?,
        attach_events: stats(attach.iter().map(|a| a.events_ns).collect())?,
        attach_subscriber: stats(attach.iter().map(|a| a.subscriber_ns).collect())?,
        attach_receive_parse: stats(attach.iter().map(|a| a.receive_parse_ns).collect())?,
        attach_lookup: stats(attach.iter().map(|a| a.lookup_ns).collect())?,
        attach_without_setup: attach_no_setup,
        load: load_total,
        load_read_verify: stats(load.iter().map(|l| l.load_ns).collect())?,
        load_lookup: stats(load.iter().map(|l| l.lookup_ns).collect())?,
        speedup,
        speedup_excluding_setup: load_total.median_ns as f64 / attach_no_setup.median_ns.max(1) as f64,
        target_met: (bytes >= 1_000_000_000).then_some(speedup >= 100.0),
    };
    eprintln!(
        "paracord bench attach: {label}: attach {} load {} ({})",
        fmt_ns(case.attach.median_ns as f64),
        fmt_ns(case.load.median_ns as f64),
        fmt_ratio(case.speedup)
    );
    Ok(case)
}

/// The attaching peer: prints an [`AttachSample`].
pub(crate) fn attach_main(spec: &str) -> Result<String, BenchError> {
    let t0 = Instant::now();
    let spec: AttachSpec = parse_spec("attach-shm", spec)?;
    let node = ipc::node(&spec.fleet, &format!("bench-attach.{}", std::process::id()))?;
    let t_node = t0.elapsed();
    let wake = Wakeup::new(&node, &spec.fleet)?;
    let t_events = t0.elapsed();
    let tables = TableReceiver::new(&node, &spec.fleet)?;
    let setup = t0.elapsed();
    // As the executor waits for its table.
    let limit = Duration::from_secs(spec.wait_s);
    let table = tables
        .wait_for(&wake, |waited, refused| match refused {
            Some(r) => Err(BenchError::peer("bench peer attach-shm", r)),
            None if waited > limit => Err(BenchError::peer(
                "bench peer attach-shm",
                format!("no table from fleet {} in {} s", spec.fleet, spec.wait_s),
            )),
            None => Ok(false),
        })?
        .ok_or_else(|| BenchError::peer("bench peer attach-shm", "termination signal"))?;
    let received = t0.elapsed();
    let n = table.layout().meta().robots.len();
    let first = decide(table.layout(), table.bytes(), &vec![0; n], &bench_weights(n), 0)
        .map_err(|e| BenchError::peer("bench peer attach-shm", e))?;
    let total = t0.elapsed();
    if first.is_none() {
        return Err(BenchError::peer(
            "bench peer attach-shm",
            "no strategy at the start state",
        ));
    }
    peer_output(&AttachSample {
        node_ns: t_node.as_nanos() as u64,
        events_ns: (t_events - t_node).as_nanos() as u64,
        subscriber_ns: (setup - t_events).as_nanos() as u64,
        setup_ns: setup.as_nanos() as u64,
        receive_parse_ns: (received - setup).as_nanos() as u64,
        lookup_ns: (total - received).as_nanos() as u64,
        total_ns: total.as_nanos() as u64,
        bytes: table.bytes().len() as u64,
    })
}

/// The loading peer: prints a [`LoadSample`].
pub(crate) fn load_main(spec: &str) -> Result<String, BenchError> {
    let t0 = Instant::now();
    let spec: LoadSpec = parse_spec("attach-file", spec)?;
    let buf = TableBuf::load(&spec.file).map_err(|e| BenchError::peer("bench peer attach-file", e))?;
    let loaded = t0.elapsed();
    let n = buf.layout().meta().robots.len();
    let first = decide(buf.layout(), buf.bytes(), &vec![0; n], &bench_weights(n), 0)
        .map_err(|e| BenchError::peer("bench peer attach-file", e))?;
    let total = t0.elapsed();
    if first.is_none() {
        return Err(BenchError::peer(
            "bench peer attach-file",
            "no strategy at the start state",
        ));
    }
    peer_output(&LoadSample {
        load_ns: loaded.as_nanos() as u64,
        lookup_ns: (total - loaded).as_nanos() as u64,
        total_ns: total.as_nanos() as u64,
        bytes: buf.bytes().len() as u64,
    })
}

impl AttachResults {
    /// The suite's Markdown section.
    pub(crate) fn to_markdown(&self) -> String {
        let mut s = String::from("## Attach: process start to first valid lookup\n\n");
        s.push_str(&format!(
            "Target: {}. Shared memory: {}. Baseline: {}. Medians (min–max) of fresh processes.\n\n",
            self.target, self.service, self.baseline
        ));
        s.push_str("| table | states | bytes | attach (shm) | of which: node | events | table subscriber | hello, receive + parse | first lookup | load file | load / attach | load / attach without setup | target |\n");
        s.push_str("|---|---|---|---|---|---|---|---|---|---|---|---|---|\n");
        let st = |x: &Stats| {
            format!(
                "{} ({}–{})",
                fmt_ns(x.median_ns as f64),
                fmt_ns(x.min_ns as f64),
                fmt_ns(x.max_ns as f64)
            )
        };
        for c in &self.cases {
            s.push_str(&format!(
                "| {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |\n",
                c.table,
                c.states,
                fmt_bytes(c.bytes),
                st(&c.attach),
                fmt_ns(c.attach_node.median_ns as f64),
                fmt_ns(c.attach_events.median_ns as f64),
                fmt_ns(c.attach_subscriber.median_ns as f64),
                fmt_ns(c.attach_receive_parse.median_ns as f64),
                fmt_ns(c.attach_lookup.median_ns as f64),
                st(&c.load),
                fmt_ratio(c.speedup),
                fmt_ratio(c.speedup_excluding_setup),
                match c.target_met {
                    Some(true) => "met",
                    Some(false) => "missed",
                    None => "–",
                }
            ));
        }
        s.push('\n');
        s
    }

    /// Median time to first lookup against table bytes, log-log.
    pub(crate) fn svg(&self) -> String {
        let pts = |f: &dyn Fn(&AttachCase) -> u64| -> Vec<(f64, f64)> {
            self.cases
                .iter()
                .map(|c| (c.bytes as f64, f(c) as f64 / 1e9))
                .collect()
        };
        report::loglog_svg(
            "Start to first lookup (median)",
            "table bytes",
            "B",
            "time",
            "s",
            &[
                Series {
                    name: "load file (TableBuf::load)".into(),
                    points: pts(&|c| c.load.median_ns),
                },
                Series {
                    name: "attach shm (total)".into(),
                    points: pts(&|c| c.attach.median_ns),
                },
                Series {
                    name: "attach shm, no setup".into(),
                    points: pts(&|c| c.attach_without_setup.median_ns),
                },
            ],
        )
    }
}
