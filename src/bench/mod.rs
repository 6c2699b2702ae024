//! `paracord bench`: the figures paracord's users choose it for, measured in
//! one run next to the baseline they would otherwise use.
//!
//! | suite | what | baseline in the same run |
//! |---|---|---|
//! | [`ipc_latency`] | one-way latency of the command and progress messages between two processes | the same bytes over a Unix domain socket |
//! | [`lookup`] | the executor's per-stage decision | (target: p99 < 1 µs) |
//! | [`attach`] | process start to first valid lookup on the shared-memory table | loading and checksumming the table file |
//! | [`solver`] | pairwise tables and DP, swept over robots and cells | one thread against all cores |
//! | [`fleet`] | stage boundary to command inside a running four-robot fleet | (the executor's own decision time) |
//! | [`roadmap`] | whole roadmap table build (3 robots on 8×8, 4 robots on 8×8 with shelves) | single-query joint-space A* per start state |
//! | [`free`] | free-motion table builds on open lattices (2 robots on 32×32 and 64×64, 3 on 16×16) | the Pareto table and the navigation function on the same lattices |
//! | [`scale`] | coordinated groups on warehouse fleets of 4 to 32 robots | prioritised planning, the exact table (4 robots) and the sum of shortest times |
//!
//! Peers run as separate processes: the bench re-executes its own binary
//! (`paracord bench`) with [`PEER_ENV`] naming the role and [`SPEC_ENV`]
//! carrying its JSON instructions, and the peer prints one JSON line of
//! results. On a machine with two or more CPUs and `taskset`, the two sides
//! of every latency measurement are pinned to CPUs 0 and 1.

pub mod attach;
pub mod fleet;
pub mod free;
pub mod ipc_latency;
pub mod lookup;
pub mod report;
pub mod roadmap;
pub mod scale;
pub mod single_query;
pub mod solver;

use std::io::Read;
use std::path::{Path, PathBuf};
use std::process::{Child, Stdio};
use std::time::{Duration, Instant};

use serde::{Deserialize, Serialize};

use crate::fleet::ipc::IpcError;

/// Environment variable that turns `paracord bench` into a peer process (its role).
pub const PEER_ENV: &str = "PARACORD_BENCH_PEER";
/// Environment variable with a peer's instructions, as JSON.
pub const SPEC_ENV: &str = "PARACORD_BENCH_SPEC";

/// Which suites to run.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub(crate) enum Suite {
    /// Command and progress latency: paracord's iceoryx2 services against a Unix socket and raw iceoryx2.
    Ipc,
    /// The executor's decision on small and large tables.
    Lookup,
    /// Attaching to the shared-memory table against loading the file.
    Attach,
    /// Pairwise tables and DP over robots and cells.
    Solver,
    /// Stage boundary to command inside a running four-robot fleet.
    Fleet,
    /// Roadmap table builds against single-query A*.
    Roadmap,
    /// Free-motion builds: the Pareto table and the navigation function on open lattices.
    Free,
    /// Coordinated groups on warehouse fleets of 4 to 32 robots, against prioritised planning and the exact table.
    Scale,
    /// Every suite.
    All,
}

/// How `paracord bench` was asked to run.
#[derive(Clone, Debug)]
pub(crate) struct BenchOptions {
    /// The suites.
    pub suite: Suite,
    /// Smaller sizes and fewer samples (the whole run in well under a minute).
    pub quick: bool,
    /// Where to write every result as JSON.
    pub json: Option<PathBuf>,
    /// Directory for SVG plots.
    pub svg: Option<PathBuf>,
    /// Also run the free suite's 3-robot 32×32 navigation function (1.07 G
    /// joint states, about 10 GB of memory).
    pub huge: bool,
}

/// Why a benchmark could not run.
#[derive(Debug, thiserror::Error)]
pub enum BenchError {
    /// Shared-memory failure.
    #[error(transparent)]
    Ipc(#[from] IpcError),
    /// A file or process operation failed.
    #[error("{what}: {error}")]
    Io {
        /// What was being done.
        what: String,
        /// The error.
        error: std::io::Error,
    },
    /// A peer process failed or broke the protocol.
    #[error("{what}: {detail}")]
    Peer {
        /// Which peer, doing what.
        what: String,
        /// What went wrong.
        detail: String,
    },
    /// A benchmark input could not be built or used.
    #[error("{what}: {detail}")]
    Input {
        /// Which input.
        what: String,
        /// What went wrong.
        detail: String,
    },
}

impl BenchError {
    fn io(what: impl Into<String>) -> impl FnOnce(std::io::Error) -> BenchError {
        move |error| BenchError::Io {
            what: what.into(),
            error,
        }
    }

    fn peer(what: impl Into<String>, detail: impl std::fmt::Display) -> BenchError {
        BenchError::Peer {
            what: what.into(),
            detail: detail.to_string(),
        }
    }

    fn input(what: impl Into<String>, detail: impl std::fmt::Display) -> BenchError {
        BenchError::Input {
            what: what.into(),
            detail: detail.to_string(),
        }
    }
}

/// The machine the figures come from.
#[derive(Clone, Debug, Serialize, Deserialize, schemars::JsonSchema)]
pub(crate) struct Machine {
    /// CPUs available to this process.
    pub cpus: usize,
    /// How the two sides of a latency measurement were placed.
    pub pinning: String,
}

/// Everything one `paracord bench` run measured (the `--json` file). Its
/// schema takes the suites' parts from the mirrors in [`report`]'s `schema`
/// module.
#[derive(Clone, Debug, Serialize, Deserialize, schemars::JsonSchema)]
pub(crate) struct BenchResults {
    /// The command that produced these figures.
    pub command: String,
    /// paracord version.
    pub paracord_version: String,
    /// Whether this was a `--quick` run (figures from small sizes and few samples).
    pub quick: bool,
    /// Where it ran.
    pub machine: Machine,
    /// The IPC latency suite.
    #[serde(skip_serializing_if = "Option::is_none")]
    #[schemars(with = "report::schema::IpcResults")]
    pub ipc: Option<ipc_latency::IpcResults>,
    /// The lookup suite.
    #[serde(skip_serializing_if = "Option::is_none")]
    #[schemars(with = "report::schema::LookupResults")]
    pub lookup: Option<lookup::LookupResults>,
    /// The attach suite.
    #[serde(skip_serializing_if = "Option::is_none")]
    #[schemars(with = "report::schema::AttachResults")]
    pub attach: Option<attach::AttachResults>,
    /// The solver suite.
    #[serde(skip_serializing_if = "Option::is_none")]
    #[schemars(with = "report::schema::SolverResults")]
    pub solver: Option<solver::SolverResults>,
    /// The fleet suite.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schemars(with = "report::schema::FleetResults")]
    pub fleet: Option<fleet::FleetResults>,
    /// The roadmap suite.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schemars(with = "report::schema::RoadmapResults")]
    pub roadmap: Option<roadmap::RoadmapResults>,
    /// The free-motion suite.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schemars(with = "report::schema::FreeResults")]
    pub free: Option<free::FreeResults>,
    /// The scale suite.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schemars(with = "report::schema::ScaleResults")]
    pub scale: Option<scale::ScaleResults>,
}

/// Runs `paracord bench`: the suites asked for, printing a Markdown report
/// on stdout and writing JSON and SVG files when asked; or, when [`PEER_ENV`]
/// is set, one peer role. Returns the exit code.
pub(crate) fn main(opts: &BenchOptions) -> Result<i32, BenchError> {
    if let Ok(role) = std::env::var(PEER_ENV) {
        let spec = std::env::var(SPEC_ENV).unwrap_or_default();
        let out = match role.as_str() {
            "ipc-ping" => ipc_latency::ping_main(&spec)?,
            "ipc-pong" => ipc_latency::pong_main(&spec)?,
            "attach-shm" => attach::attach_main(&spec)?,
            "attach-file" => attach::load_main(&spec)?,
            other => {
                return Err(BenchError::input(
                    format!("{PEER_ENV}={other}"),
                    "unknown peer role (ipc-ping, ipc-pong, attach-shm, attach-file)",
                ))
            }
        };
        println!("{out}");
        return Ok(0);
    }
    let results = run(opts)?;
    if let Some(path) = &opts.json {
        let text = serde_json::to_string_pretty(&results)
            .map_err(|e| BenchError::input("encoding the results", e))?;
        std::fs::write(path, text + "\n").map_err(BenchError::io(format!("writing {}", path.display())))?;
        eprintln!("paracord bench: results written to {}", path.display());
    }
    if let Some(dir) = &opts.svg {
        for (name, svg) in plots(&results) {
            let path = dir.join(name);
            std::fs::create_dir_all(dir).map_err(BenchError::io(format!("creating {}", dir.display())))?;
            std::fs::write(&path, svg).map_err(BenchError::io(format!("writing {}", path.display())))?;
            eprintln!("paracord bench: plot written to {}", path.display());
        }
    }
    Ok(0)
}

/// Runs the suites `opts` asks for and prints their Markdown tables.
pub(crate) fn run(opts: &BenchOptions) -> Result<BenchResults, BenchError> {
    let want = |s: Suite| opts.suite == Suite::All || opts.suite == s;
    let pin = Pinning::detect();
    let command = std::iter::once("paracord".to_string())
        .chain(std::env::args().skip(1))
        .collect::<Vec<_>>()
        .join(" ");
    let mut results = BenchResults {
        command: command.clone(),
        paracord_version: env!("CARGO_PKG_VERSION").to_string(),
        quick: opts.quick,
        machine: Machine {
            cpus: std::thread::available_parallelism().map(|n| n.get()).unwrap_or(1),
            pinning: pin.describe(),
        },
        ipc: None,
        lookup: None,
        attach: None,
        solver: None,
        fleet: None,
        roadmap: None,
        free: None,
        scale: None,
    };
    println!("# `{command}`\n");
    println!(
        "{} CPUs; {}{}\n",
        results.machine.cpus,
        results.machine.pinning,
        if opts.quick {
            "; quick run: small sizes, few samples"
        } else {
            ""
        }
    );
    if want(Suite::Lookup) {
        let r = lookup::run(opts.quick)?;
        print!("{}", r.to_markdown());
        results.lookup = Some(r);
    }
    if want(Suite::Solver) {
        let r = solver::run(opts.quick)?;
        print!("{}", r.to_markdown());
        results.solver = Some(r);
    }
    if want(Suite::Ipc) {
        let r = ipc_latency::run(opts.quick, &pin)?;
        print!("{}", r.to_markdown());
        results.ipc = Some(r);
    }
    if want(Suite::Attach) {
        let r = attach::run(opts.quick)?;
        print!("{}", r.to_markdown());
        results.attach = Some(r);
    }
    if want(Suite::Fleet) {
        let r = fleet::run(opts.quick)?;
        print!("{}", r.to_markdown());
        results.fleet = Some(r);
    }
    if want(Suite::Roadmap) {
        let r = roadmap::run(opts.quick)?;
        print!("{}", r.to_markdown());
        results.roadmap = Some(r);
    }
    if want(Suite::Free) {
        let r = free::run(opts.quick, opts.huge)?;
        print!("{}", r.to_markdown());
        results.free = Some(r);
    }
    if want(Suite::Scale) {
        let r = scale::run(opts.quick)?;
        print!("{}", r.to_markdown());
        results.scale = Some(r);
    }
    Ok(results)
}

/// The SVG plots of `results`: file name and document.
pub(crate) fn plots(results: &BenchResults) -> Vec<(String, String)> {
    let mut out = Vec::new();
    if let Some(r) = &results.ipc {
        out.push(("ipc.svg".to_string(), r.svg()));
    }
    if let Some(r) = &results.attach {
        out.push(("attach.svg".to_string(), r.svg()));
    }
    if let Some(r) = &results.solver {
        out.push(("solver.svg".to_string(), r.svg()));
    }
    if let Some(r) = &results.lookup {
        out.push(("lookup.svg".to_string(), r.svg()));
    }
    if let Some(r) = &results.scale {
        out.push(("scale.svg".to_string(), r.svg()));
    }
    out
}

/// Where peer processes run: on CPUs 0 and 1 under `taskset` when the
/// machine has two CPUs and `taskset` works, else wherever the OS puts them.
#[derive(Clone, Debug)]
pub struct Pinning {
    taskset: bool,
}

impl Pinning {
    /// Checks for two CPUs and a working `taskset`.
    pub(crate) fn detect() -> Pinning {
        let cpus = std::thread::available_parallelism().map(|n| n.get()).unwrap_or(1);
        let works = cpus >= 2
            && std::process::Command::new("taskset")
                .args(["-c", "1", "true"])
                .stdout(Stdio::null())
                .stderr(Stdio::null())
                .status()
                .is_ok_and(|s| s.success());
        Pinning { taskset: works }
    }

    /// One line for the report.
    pub(crate) fn describe(&self) -> String {
        if self.taskset {
            "latency peers pinned with `taskset -c 0` (sender) and `taskset -c 1` (echo)".into()
        } else {
            "latency peers unpinned (no taskset or fewer than 2 CPUs)".into()
        }
    }

    fn command(&self, cpu: Option<u32>) -> Result<std::process::Command, BenchError> {
        let exe = std::env::current_exe().map_err(BenchError::io("finding the paracord binary"))?;
        Ok(match cpu {
            Some(c) if self.taskset => {
                let mut cmd = std::process::Command::new("taskset");
                cmd.arg("-c").arg(c.to_string()).arg(exe);
                cmd
            }
            _ => std::process::Command::new(exe),
        })
    }
}

/// A child process that is killed if it is still running when dropped.
struct Peer {
    child: Child,
    what: String,
}

impl Peer {
    /// Starts `paracord bench` as peer `role` with `spec` (on `cpu` when pinning).
    fn bench(role: &str, spec: &impl Serialize, pin: &Pinning, cpu: Option<u32>) -> Result<Peer, BenchError> {
        let spec = serde_json::to_string(spec).map_err(|e| BenchError::input("encoding a peer spec", e))?;
        let mut cmd = pin.command(cpu)?;
        cmd.arg("bench")
            .env(PEER_ENV, role)
            .env(SPEC_ENV, &spec)
            .stdin(Stdio::null())
            .stdout(Stdio::piped())
            .stderr(Stdio::inherit());
        let what = format!("bench peer {role}");
        let child = cmd.spawn().map_err(BenchError::io(format!("starting {what}")))?;
        Ok(Peer { child, what })
    }

    /// Starts `paracord ARGS...` (no pinning), its stderr appended to `log`.
    fn paracord(args: &[&str], log: &Path) -> Result<Peer, BenchError> {
        let exe = std::env::current_exe().map_err(BenchError::io("finding the paracord binary"))?;
        let log_file =
            std::fs::File::create(log).map_err(BenchError::io(format!("creating {}", log.display())))?;
        let what = format!("paracord {}", args.join(" "));
        let child = std::process::Command::new(exe)
            .args(args)
            .stdin(Stdio::null())
            .stdout(Stdio::null())
            .stderr(Stdio::from(log_file))
            .spawn()
            .map_err(BenchError::io(format!("starting {what}")))?;
        Ok(Peer { child, what })
    }

    /// Waits up to `limit` for the peer to exit successfully; returns its stdout.
    fn finish(mut self, limit: Duration) -> Result<String, BenchError> {
        let deadline = Instant::now() + limit;
        loop {
            match self.child.try_wait() {
                Ok(Some(status)) => {
                    let mut out = String::new();
                    if let Some(mut s) = self.child.stdout.take() {
                        s.read_to_string(&mut out)
                            .map_err(BenchError::io(format!("reading the output of {}", self.what)))?;
                    }
                    if !status.success() {
                        return Err(BenchError::peer(&self.what, format!("exited with {status}")));
                    }
                    return Ok(out);
                }
                Ok(None) if Instant::now() > deadline => {
                    let _ = self.child.kill();
                    let _ = self.child.wait();
                    return Err(BenchError::peer(
                        &self.what,
                        format!("still running after {:.0} s; killed", limit.as_secs_f64()),
                    ));
                }
                Ok(None) => std::thread::sleep(Duration::from_millis(5)),
                Err(e) => return Err(BenchError::io(format!("waiting for {}", self.what))(e)),
            }
        }
    }

    /// Whether the process has already exited.
    fn exited(&mut self) -> bool {
        !matches!(self.child.try_wait(), Ok(None))
    }
}

impl Drop for Peer {
    fn drop(&mut self) {
        if let Ok(None) = self.child.try_wait() {
            let _ = self.child.kill();
            let _ = self.child.wait();
        }
    }
}

/// Parses a peer's one line of JSON output.
fn parse_peer<T: for<'de> Deserialize<'de>>(what: &str, out: &str) -> Result<T, BenchError> {
    let line = out
        .lines()
        .rev()
        .find(|l| l.trim_start().starts_with('{'))
        .unwrap_or("");
    serde_json::from_str(line).map_err(|e| BenchError::peer(what, format!("unreadable result {line:?}: {e}")))
}

/// Parses a peer's spec.
fn parse_spec<T: for<'de> Deserialize<'de>>(role: &str, spec: &str) -> Result<T, BenchError> {
    serde_json::from_str(spec).map_err(|e| BenchError::input(format!("{SPEC_ENV} of {role}"), e))
}

/// Encodes a peer's result line.
fn peer_output(result: &impl Serialize) -> Result<String, BenchError> {
    serde_json::to_string(result).map_err(|e| BenchError::input("encoding a peer result", e))
}

/// Removes the iceoryx2 resources of bench processes that died (a killed
/// peer leaves its node behind), using a short-lived node of `fleet`.
fn clean_up_dead_peers(fleet: &str) {
    if let Ok(node) = crate::fleet::ipc::node(fleet, "bench-cleanup") {
        crate::fleet::ipc::clean_dead_nodes(&node);
    }
}

/// A scratch directory under the system temporary directory, removed when dropped.
struct Scratch {
    dir: PathBuf,
}

impl Scratch {
    fn new(label: &str) -> Result<Scratch, BenchError> {
        let dir = std::env::temp_dir().join(format!("paracord-bench-{label}-{}", std::process::id()));
        std::fs::create_dir_all(&dir).map_err(BenchError::io(format!("creating {}", dir.display())))?;
        Ok(Scratch { dir })
    }
}

impl Drop for Scratch {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.dir);
    }
}
