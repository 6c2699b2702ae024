//! The `paracord` command-line program: argument definitions and the
//! commands behind them. `src/bin/paracord.rs` only calls [`main`].
//!
//! [`output`] holds the types `solve --json` and `inspect --json` print;
//! [`schema`] generates the JSON Schemas of those and of the run report and
//! the bench file (`paracord schema --output ...`).

mod build;
pub mod output;
mod ros;
pub mod schema;
mod solve;

use std::path::{Path, PathBuf};

use anyhow::{bail, Context, Result};
use clap::{Parser, Subcommand};

use crate::model::scenario::{self, CollisionModel};
use crate::progress::{Bar, Progress, Silent};
use crate::table::select;
use crate::table::{self, FleetBuf};
use output::{InspectGroup, InspectOutput, InspectRobot};

/// Exit code for errors (bad input, I/O). Usage errors exit with 2 (clap).
pub(crate) const EXIT_ERROR: i32 = 1;

/// paracord: Pareto-optimal coordination of robots with independent goals.
#[derive(Debug, Parser)]
#[command(name = "paracord", version, about, long_about = None)]
pub(crate) struct Cli {
    /// What to do.
    #[command(subcommand)]
    pub command: Command,
    /// This host's iceoryx2 root: where the fleet's node and service files
    /// live (default /dev/shm/paracord-iceoryx2/; also PARACORD_IPC_ROOT).
    /// Processes under different roots never meet, whatever their fleet names.
    #[arg(long, global = true, value_name = "DIR")]
    pub ipc_root: Option<PathBuf>,
}

/// The formats `paracord import` reads.
#[derive(Debug, Subcommand)]
pub(crate) enum ImportCommand {
    /// A movingai MAPF benchmark pair (`.map` + `.scen`): a roadmap scenario on
    /// the 4-connected grid of free cells, unit steps, `loss: arrival`.
    Movingai {
        /// The `.map` file.
        map: PathBuf,
        /// The `.scen` file.
        scen: PathBuf,
        /// How many agents to take, from the top of the `.scen` file (1 to 8).
        #[arg(long, value_name = "K")]
        agents: usize,
        /// Where to write the scenario (JSON).
        #[arg(short, long, value_name = "SCENARIO")]
        output: PathBuf,
        /// Scenario name (default: the `.scen` file's stem and the agent count).
        #[arg(long)]
        name: Option<String>,
        /// Keep free cells the agents cannot reach (larger tables).
        #[arg(long)]
        keep_unreachable: bool,
        /// Write a free-motion scenario instead: blocked cells as obstacles
        /// (one rectangle per row run), agents as discs on `grid4` lattices
        /// (the same problem).
        #[arg(long)]
        free: bool,
    },
}

/// The subcommands.
#[derive(Debug, Subcommand)]
pub(crate) enum Command {
    /// Build the table of minimal strategies from every joint state.
    Build {
        /// Scenario file (JSON).
        scenario: PathBuf,
        /// Where to write the table.
        #[arg(short, long)]
        output: PathBuf,
        /// Threads for the pairwise tables and the fixed-path DP (0 = all cores).
        #[arg(long, default_value_t = 0)]
        threads: usize,
        /// Print a JSON summary on stdout instead of text; no progress bar.
        #[arg(long)]
        json: bool,
        /// Build the weighted navigation function for these whole weights
        /// (`1,2`) instead of the Pareto table (overrides the scenario's `objective`).
        #[arg(long, value_name = "BETAS")]
        weights: Option<String>,
        /// For a fleet of several independent groups: write one table for
        /// the whole fleet (the product of the groups' strategies) instead
        /// of a table set with one table per group.
        #[arg(long, conflicts_with = "group_size")]
        joint: bool,
        /// Cut every component of more robots than G into coordinated groups
        /// of at most G (1 to 4; fixed paths), one coordinated table each.
        /// Default: only a component one table cannot hold, into groups of 3.
        #[arg(long, value_name = "G")]
        group_size: Option<usize>,
    },
    /// Print the minimal strategies from the start (or another) joint state.
    Solve {
        /// Scenario file (JSON), or a table file built from one.
        input: PathBuf,
        /// Print the JSON of docs/reference.md on stdout.
        #[arg(long)]
        json: bool,
        /// Answer from this joint state, one cell per robot: `3,0,5`.
        #[arg(long, value_name = "CELLS")]
        from: Option<String>,
        /// Priorities for the selected strategy: `1,2,1` (default: the scenario's).
        #[arg(long, value_name = "BETAS")]
        weights: Option<String>,
        /// Threads for the pairwise tables and the fixed-path DP (0 = all cores).
        #[arg(long, default_value_t = 0)]
        threads: usize,
        /// Cut every component of more robots than G into coordinated groups
        /// of at most G (1 to 4; fixed paths). Default: only a component one
        /// table cannot hold, into groups of 3.
        #[arg(long, value_name = "G")]
        group_size: Option<usize>,
        /// Print the prioritised-planning plan instead (a baseline: robots
        /// planned one at a time by descending weight, each against the
        /// plans before it; fixed paths).
        #[arg(long, conflicts_with = "group_size")]
        prioritised: bool,
    },
    /// Describe what a table holds.
    Inspect {
        /// Table file.
        table: PathBuf,
        /// Print JSON instead of text.
        #[arg(long)]
        json: bool,
    },
    /// Print the JSON Schema of scenario files, or of a JSON output.
    Schema {
        /// Print the schema of this output instead: `solve --json`, `inspect
        /// --json`, the `demo --json` run report or the `bench --json` file.
        #[arg(long, value_enum, value_name = "OUTPUT")]
        output: Option<schema::Output>,
    },
    /// Turn another tool's problem files into a paracord scenario.
    #[command(subcommand)]
    Import(ImportCommand),
    /// Draw a figure of a scenario or table as SVG.
    Plot {
        /// Scenario file (JSON), or a table file built from one.
        input: PathBuf,
        /// Which figure: the coordination space, a timing diagram, the workspace, or (two robots) the cost-to-go.
        #[arg(long, value_enum)]
        kind: crate::plot::PlotKind,
        /// Single out minimal strategy K from the start (as listed by `solve`).
        #[arg(long, value_name = "K", conflicts_with = "weights")]
        strategy: Option<usize>,
        /// Single out the strategy these priorities select: `1,2,1` (default: the scenario's).
        #[arg(long, value_name = "BETAS")]
        weights: Option<String>,
        /// Cost-to-go: hold this robot (name or number) at this cell (default: robot 0 at its start).
        #[arg(long, value_name = "ROBOT=CELL")]
        fix: Option<String>,
        /// The free-motion scenario a table input was built from, to draw its workspace and goal regions.
        #[arg(long, value_name = "FILE")]
        scenario: Option<PathBuf>,
        /// Where to write the SVG.
        #[arg(short, long, value_name = "FILE.svg")]
        output: PathBuf,
    },
    /// Write a self-contained HTML page animating the robots of a scenario or table (fixed paths or roadmaps).
    Replay {
        /// Scenario file (JSON), or a table file built from one.
        input: PathBuf,
        /// Animate this recorded run (trace JSON) instead of the strategy the default weights select.
        #[arg(long, value_name = "RUN")]
        trace: Option<PathBuf>,
        /// Where to write the page.
        #[arg(short, long, value_name = "FILE.html")]
        output: PathBuf,
    },
    /// Publish a table to a fleet over shared memory (daemon).
    Publish {
        /// Table file.
        table: PathBuf,
        /// Fleet name.
        #[arg(long)]
        fleet: String,
        /// Hand the table to the fleet's running publisher as a new version.
        #[arg(long)]
        replace: bool,
        /// TABLE is missing here: fetch it over Zenoh from a host whose
        /// bridge serves it (`--connect`; `--features zenoh`), then publish it.
        #[arg(long, requires = "connect", conflicts_with = "replace")]
        fetch: bool,
        /// With --fetch: the bridge of a host that has the table (repeatable), e.g. tcp/10.0.0.11:7447.
        #[arg(long = "connect", value_name = "tcp/IP:PORT", requires = "fetch")]
        connect: Vec<String>,
    },
    /// The executor daemon of one robot.
    Exec {
        /// Fleet name.
        #[arg(long)]
        fleet: String,
        /// Robot name.
        #[arg(long)]
        robot: String,
        /// Seconds the tracker may be silent on a command before the robot is halted.
        #[arg(long)]
        silence: Option<f64>,
    },
    /// A simulated tracker for one robot (daemon).
    TrackSim {
        /// Fleet name.
        #[arg(long)]
        fleet: String,
        /// Robot name.
        #[arg(long)]
        robot: String,
        /// `STAGE:MS`: take MS milliseconds longer over that stage (repeatable).
        #[arg(long = "delay", value_name = "STAGE:MS")]
        delays: Vec<String>,
        /// Stop moving and reporting from this stage on.
        #[arg(long, value_name = "STAGE")]
        stall: Option<u64>,
        /// Pose telemetry per second while moving.
        #[arg(long, default_value_t = 50.0)]
        pose_hz: f64,
    },
    /// The tracker of one robot driven by its own ROS 2 stack (daemon; `--features ros2`).
    RosTracker(ros::RosTrackerArgs),
    /// A simulated ROS 2 robot: reads goal and hold, publishes odometry (daemon; `--features ros2`).
    RosSim(ros::RosSimArgs),
    /// Join this host's part of a fleet to the other hosts' over Zenoh (daemon; `--features zenoh`).
    Bridge {
        /// Fleet name.
        #[arg(long)]
        fleet: String,
        /// This host's name, as the other hosts see it (default: the machine's host name).
        #[arg(long)]
        host: Option<String>,
        /// Listen for other hosts' bridges here (repeatable), e.g. tcp/0.0.0.0:7447.
        #[arg(long = "listen", value_name = "tcp/IP:PORT")]
        listen: Vec<String>,
        /// Connect to another host's bridge (repeatable), e.g. tcp/10.0.0.2:7447.
        #[arg(long = "connect", value_name = "tcp/IP:PORT")]
        connect: Vec<String>,
        /// Start from this Zenoh configuration file (JSON5; the flags above still apply).
        #[arg(long, value_name = "FILE")]
        zenoh_config: Option<PathBuf>,
        /// Write the bridge's message counts here as JSON when it exits.
        #[arg(long, value_name = "FILE")]
        report: Option<PathBuf>,
        /// Fault injection: once a robot of this host has finished STAGE,
        /// drop everything sent and received for MS milliseconds.
        #[arg(long, value_name = "STAGE:MS")]
        cut_link: Option<String>,
    },
    /// Change the priorities of a running fleet.
    SetWeights {
        /// Fleet name.
        #[arg(long)]
        fleet: String,
        /// New weights: `1,3,1`.
        weights: String,
        /// First stage to decide with them (default: two stages from now).
        #[arg(long)]
        at_stage: Option<u64>,
    },
    /// Halt every robot of a fleet and stop its processes.
    Stop {
        /// Fleet name.
        #[arg(long)]
        fleet: String,
    },
    /// Run the whole system on a scenario and report (the bundled one by default).
    Demo {
        /// Scenario file (default: the bundled three-robot crossing, delay-robust).
        scenario: Option<PathBuf>,
        /// Print the report as JSON.
        #[arg(long)]
        json: bool,
        /// `ROBOT:STAGE:MS`: that robot's tracker takes MS ms longer over that stage (repeatable).
        #[arg(long = "delay", value_name = "ROBOT:STAGE:MS")]
        delays: Vec<String>,
        /// `ROBOT:STAGE`: that robot's tracker stalls from that stage on (repeatable).
        #[arg(long = "stall", value_name = "ROBOT:STAGE")]
        stalls: Vec<String>,
        /// Fleet name (default demo-PID).
        #[arg(long)]
        fleet: Option<String>,
        /// Seconds after which a robot that has not arrived counts as lost.
        #[arg(long)]
        deadline: Option<f64>,
        /// Record the run (poses, decisions, held robots) for `paracord replay --trace`.
        #[arg(long, value_name = "RUN")]
        trace: Option<PathBuf>,
        /// Drive the robots through ROS 2: a ros-tracker and a ros-sim per robot over DDS on loopback (`--features ros2`).
        #[arg(long)]
        ros: bool,
        /// DDS domain for --ros (default: 100 + the process id mod 100, so demos do not meet).
        #[arg(long, requires = "ros")]
        ros_domain: Option<u16>,
        /// Cut every component of more robots than G into coordinated groups
        /// (as `build --group-size`; 1 to 4). Default: only a component one
        /// table cannot hold, into groups of 3.
        #[arg(long, value_name = "G")]
        group_size: Option<usize>,
        /// Spread the fleet over K simulated hosts (robots round-robin), each
        /// with its own iceoryx2 root, publisher and bridge over Zenoh on
        /// loopback (`--features zenoh`).
        #[arg(long, value_name = "K")]
        hosts: Option<usize>,
        /// `HOST:STAGE:MS`: cut host HOST (1 to K) off for MS ms once one of
        /// its robots has finished STAGE (repeatable, one per host).
        #[arg(long = "partition", value_name = "HOST:STAGE:MS", requires = "hosts")]
        partitions: Vec<String>,
    },
    /// Fault-injected fleet runs in virtual time through the real state machines.
    Soak {
        /// Number of runs, spread over the scenarios in turn.
        #[arg(long, default_value_t = 10_000)]
        runs: u64,
        /// Run k uses seed SEED + k (the replay command of a failed run gives its seed).
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// Scenario file (repeatable; default: the bundled delay-robust scenarios).
        #[arg(long = "scenario", value_name = "FILE")]
        scenarios: Vec<PathBuf>,
        /// Build the tables in this collision model instead of the scenarios' own
        /// (`synchronous` shows the collisions `delay_robust` prevents).
        #[arg(long, value_enum)]
        model: Option<SoakModel>,
        /// Also write the report as JSON to this file.
        #[arg(long, value_name = "FILE")]
        json: Option<PathBuf>,
        /// Threads (0 = all cores).
        #[arg(long, default_value_t = 0)]
        threads: usize,
    },
    /// Run the benchmark suites and print their figures (Markdown).
    Bench {
        /// Which suite.
        #[arg(value_enum, default_value_t = crate::bench::Suite::All)]
        suite: crate::bench::Suite,
        /// Small sizes and few samples: the whole run in well under a minute.
        #[arg(long)]
        quick: bool,
        /// Also write every result to this JSON file.
        #[arg(long, value_name = "FILE")]
        json: Option<PathBuf>,
        /// Write SVG plots into this directory.
        #[arg(long, value_name = "DIR")]
        svg: Option<PathBuf>,
        /// Also run the free suite's navigation function of 3 robots on 32×32
        /// (1.07 G joint states: about 10 GB of memory and tens of minutes).
        #[arg(long)]
        huge: bool,
    },
}

/// A collision model, as `soak --model` takes it.
#[derive(Clone, Copy, Debug, clap::ValueEnum)]
#[value(rename_all = "snake_case")]
pub(crate) enum SoakModel {
    /// The paper's model.
    Synchronous,
    /// Safe under any delays.
    DelayRobust,
}

/// Runs the program on the process's arguments; returns the exit code.
pub fn main() -> i32 {
    let cli = Cli::parse();
    if let Err(e) = use_ipc_root(cli.ipc_root.as_deref()) {
        eprintln!("{e}");
        return EXIT_ERROR;
    }
    match run(cli) {
        Ok(code) => code,
        Err(e) => {
            // A reader that closed the pipe (`paracord solve ... | head`) is not an error.
            let broken_pipe = e.chain().any(|c| {
                c.downcast_ref::<std::io::Error>()
                    .is_some_and(|io| io.kind() == std::io::ErrorKind::BrokenPipe)
            });
            if broken_pipe {
                return 0;
            }
            eprintln!("{e:#}");
            EXIT_ERROR
        }
    }
}

/// Checks the iceoryx2 root given by `--ipc-root` or `PARACORD_IPC_ROOT`
/// (the flag wins) and hands it to this process and the ones it starts
/// through the environment.
fn use_ipc_root(flag: Option<&Path>) -> Result<(), crate::fleet::ipc::IpcRootError> {
    use crate::fleet::ipc::{prepare_ipc_root, IPC_ROOT_ENV};
    let given = match (flag, std::env::var_os(IPC_ROOT_ENV)) {
        (Some(dir), _) => Some(("--ipc-root", PathBuf::from(dir))),
        (None, Some(v)) if !v.is_empty() => Some((IPC_ROOT_ENV, PathBuf::from(v))),
        _ => None,
    };
    if let Some((given, dir)) = given {
        let root = prepare_ipc_root(given, &dir)?;
        std::env::set_var(IPC_ROOT_ENV, root);
    }
    Ok(())
}

/// Runs one parsed command; returns the exit code.
pub(crate) fn run(cli: Cli) -> Result<i32> {
    match cli.command {
        Command::Build {
            scenario,
            output,
            threads,
            json,
            weights,
            joint,
            group_size,
        } => build::cmd_build(
            &scenario,
            &output,
            threads,
            json,
            weights.as_deref(),
            joint,
            group_size,
        ),
        Command::Solve {
            input,
            json,
            from,
            weights,
            threads,
            group_size,
            prioritised,
        } => solve::cmd_solve(
            &input,
            json,
            from.as_deref(),
            weights.as_deref(),
            threads,
            group_size,
            prioritised,
        ),
        Command::Inspect { table, json } => cmd_inspect(&table, json),
        Command::Schema { output } => {
            match output {
                None => print!("{}", scenario::json_schema_text()),
                Some(o) => print!("{}", schema::json_schema_text(o)),
            }
            Ok(0)
        }
        Command::Import(ImportCommand::Movingai {
            map,
            scen,
            agents,
            output,
            name,
            keep_unreachable,
            free,
        }) => cmd_import_movingai(&map, &scen, agents, &output, name, keep_unreachable, free),
        Command::Plot {
            input,
            kind,
            strategy,
            weights,
            fix,
            scenario,
            output,
        } => {
            let req = crate::plot::PlotRequest {
                kind,
                strategy,
                weights: weights.as_deref(),
                fix: fix.as_deref(),
                scenario: scenario.as_deref(),
            };
            println!("{}", crate::plot::plot_command(&input, req, &output)?);
            Ok(0)
        }
        Command::Replay { input, trace, output } => {
            println!(
                "{}",
                crate::plot::replay_command(&input, trace.as_deref(), &output)?
            );
            Ok(0)
        }
        Command::Publish {
            table,
            fleet,
            replace,
            fetch,
            connect,
        } => {
            if fetch {
                crate::fleet::ipc::check_fleet_name(&fleet)?;
                if table.exists() {
                    eprintln!(
                        "paracord publish --fetch: {} is here already; publishing it (remove it to fetch again)",
                        table.display()
                    );
                } else {
                    crate::bridge::fetch(&crate::bridge::FetchOptions {
                        fleet: fleet.clone(),
                        file: table.clone(),
                        connect,
                        patience: std::time::Duration::from_secs(60),
                    })?;
                }
            }
            if replace {
                let v = crate::fleet::publisher::replace(&table, &fleet)?;
                println!(
                    "fleet {fleet}: table version {v} published from {}",
                    table.display()
                );
            } else {
                crate::fleet::publisher::run(&table, &fleet)?;
            }
            Ok(0)
        }
        Command::Exec {
            fleet,
            robot,
            silence,
        } => {
            if let Some(s) = silence {
                if !(s.is_finite() && s > 0.0) {
                    bail!("--silence: must be > 0 seconds, got {s}");
                }
            }
            crate::fleet::executor::run(&crate::fleet::executor::ExecOptions {
                fleet,
                robot,
                silence: silence.map(std::time::Duration::from_secs_f64),
            })?;
            Ok(0)
        }
        Command::TrackSim {
            fleet,
            robot,
            delays,
            stall,
            pose_hz,
        } => {
            let delays = delays
                .iter()
                .map(|d| {
                    let (s, ms) = d
                        .split_once(':')
                        .ok_or_else(|| anyhow::anyhow!("--delay {d}: expected STAGE:MS, e.g. 3:400"))?;
                    Ok((
                        s.parse()
                            .map_err(|_| anyhow::anyhow!("--delay {d}: stage {s:?} is not a whole number"))?,
                        ms.parse().map_err(|_| {
                            anyhow::anyhow!("--delay {d}: milliseconds {ms:?} is not a whole number")
                        })?,
                    ))
                })
                .collect::<Result<Vec<(u64, u64)>>>()?;
            if !(pose_hz.is_finite() && pose_hz > 0.0) {
                bail!("--pose-hz: must be > 0, got {pose_hz}");
            }
            crate::fleet::tracker::run(&crate::fleet::tracker::TrackOptions {
                fleet,
                robot,
                delays,
                stall,
                pose_hz,
            })?;
            Ok(0)
        }
        Command::RosTracker(args) => {
            crate::ros::tracker::run(&ros::tracker_options(args)?)?;
            Ok(0)
        }
        Command::RosSim(args) => {
            crate::ros::sim::run(&ros::sim_options(args)?)?;
            Ok(0)
        }
        Command::SetWeights {
            fleet,
            weights,
            at_stage,
        } => {
            let w =
                select::parse_weights(&weights).map_err(|e| anyhow::anyhow!("--weights {weights}: {e}"))?;
            let change = crate::fleet::control::set_weights(&fleet, &w, at_stage)?;
            println!(
                "fleet {fleet}: weights {w:?} from stage {} (the fleet had finished stage {})",
                change.apply_at_stage, change.fleet_stage
            );
            Ok(0)
        }
        Command::Bridge {
            fleet,
            host,
            listen,
            connect,
            zenoh_config,
            report,
            cut_link,
        } => {
            let cut = cut_link
                .map(|text| crate::fleet::demo::parse_stage_ms("--cut-link", &text))
                .transpose()?;
            let host = match host {
                Some(h) => h,
                None => std::fs::read_to_string("/proc/sys/kernel/hostname")
                    .map(|h| h.trim().to_string())
                    .unwrap_or_else(|_| "host".into()),
            };
            crate::bridge::run(&crate::bridge::BridgeOptions {
                fleet,
                host,
                listen,
                connect,
                zenoh_config,
                report,
                cut,
            })?;
            Ok(0)
        }
        Command::Stop { fleet } => {
            crate::fleet::control::stop(&fleet)?;
            Ok(0)
        }
        Command::Demo {
            scenario,
            json,
            delays,
            stalls,
            fleet,
            deadline,
            trace,
            ros,
            ros_domain,
            group_size,
            hosts,
            partitions,
        } => {
            if hosts == Some(0) {
                bail!("--hosts 0: give 1 or more hosts");
            }
            let partitions = partitions
                .iter()
                .map(|p| crate::fleet::demo::parse_partition(p).map_err(anyhow::Error::msg))
                .collect::<Result<Vec<_>>>()?;
            if let Some(g) = group_size {
                if !(1..=crate::build::coordinate::MAX_GROUP_SIZE).contains(&g) {
                    bail!(
                        "--group-size {g}: must be 1 to {}",
                        crate::build::coordinate::MAX_GROUP_SIZE
                    );
                }
            }
            if ros_domain.is_some_and(|d| d > 232) {
                bail!(
                    "--ros-domain: a DDS domain is 0..=232, got {}",
                    ros_domain.unwrap_or_default()
                );
            }
            let ros_domain = ros.then(|| ros_domain.unwrap_or(100 + (std::process::id() % 100) as u16));
            let delays = delays
                .iter()
                .map(|d| crate::fleet::demo::parse_delay(d).map_err(anyhow::Error::msg))
                .collect::<Result<Vec<_>>>()?;
            let stalls = stalls
                .iter()
                .map(|d| crate::fleet::demo::parse_stall(d).map_err(anyhow::Error::msg))
                .collect::<Result<Vec<_>>>()?;
            if let Some(d) = deadline {
                if !(d.is_finite() && d > 0.0) {
                    bail!("--deadline: must be > 0 seconds, got {d}");
                }
            }
            let report = crate::fleet::demo::run(&crate::fleet::demo::DemoOptions {
                scenario,
                fleet,
                delays,
                stalls,
                deadline,
                verbose: !json,
                trace,
                ros_domain,
                group_size,
                hosts: hosts.unwrap_or(1),
                partitions,
            })?;
            if json {
                println!("{}", serde_json::to_string_pretty(&report)?);
            } else {
                print!("{}", report.to_text());
            }
            Ok(report.exit_code)
        }
        Command::Soak {
            runs,
            seed,
            scenarios,
            model,
            json,
            threads,
        } => {
            let report = crate::fleet::soak::run(&crate::fleet::soak::SoakOptions {
                runs,
                seed,
                scenarios,
                model: model.map(|m| match m {
                    SoakModel::Synchronous => CollisionModel::Synchronous,
                    SoakModel::DelayRobust => CollisionModel::DelayRobust,
                }),
                threads,
                verbose: true,
            })?;
            print!("{}", report.to_text());
            if let Some(file) = json {
                let text = serde_json::to_string_pretty(&report)? + "\n";
                std::fs::write(&file, text).with_context(|| format!("writing {}", file.display()))?;
            }
            Ok(report.exit_code())
        }
        Command::Bench {
            suite,
            quick,
            json,
            svg,
            huge,
        } => Ok(crate::bench::main(&crate::bench::BenchOptions {
            suite,
            quick,
            json,
            svg,
            huge,
        })?),
    }
}

fn progress_for(quiet: bool) -> Box<dyn Progress> {
    if quiet {
        Box::new(Silent)
    } else {
        Box::new(Bar::new(true))
    }
}

/// `--weights TEXT` for `robots` robots, parsed and checked; an error names
/// the flag and the value.
fn weights_flag(text: &str, robots: usize) -> Result<Vec<f64>> {
    let w = select::parse_weights(text).map_err(|e| anyhow::anyhow!("--weights {text}: {e}"))?;
    select::check_weights(&w, robots).map_err(|e| anyhow::anyhow!("--weights {text}: {e}"))?;
    Ok(w)
}

/// Runs `paracord import movingai`.
fn cmd_import_movingai(
    map: &Path,
    scen: &Path,
    agents: usize,
    output: &Path,
    name: Option<String>,
    keep_unreachable: bool,
    free_motion: bool,
) -> Result<i32> {
    use crate::import::movingai;
    let read = |p: &Path| std::fs::read_to_string(p).with_context(|| format!("{}: cannot read", p.display()));
    let grid = movingai::parse_map(&map.display().to_string(), &read(map)?)?;
    let entries = movingai::parse_scen(&scen.display().to_string(), &read(scen)?)?;
    let name = name.unwrap_or_else(|| {
        let stem = scen.file_stem().and_then(|s| s.to_str()).unwrap_or("movingai");
        format!("{stem}-{agents}")
    });
    let options = movingai::ImportOptions {
        prune: !keep_unreachable,
    };
    let file = if free_motion {
        movingai::to_free_scenario(&name, &grid, &entries, agents, &options)?
    } else {
        movingai::to_scenario(&name, &grid, &entries, agents, &options)?
    };
    let mut text = serde_json::to_string_pretty(&file)?;
    text.push('\n');
    // Whatever is written must load: validate it the way `build` will.
    let checked = scenario::parse(&output.display().to_string(), &text)?;
    // Cells of the first robot's roadmap: the shared grid, or its lattice.
    let free = match checked.robots.first().map(|r| &r.route) {
        Some(scenario::Route::Roadmap(m)) => m.map.nodes.len(),
        _ => 0,
    };
    std::fs::write(output, &text).with_context(|| format!("{}: cannot write", output.display()))?;
    let obstacles = file
        .workspace
        .as_ref()
        .map(|w| format!(", {} obstacles (rows of blocked cells)", w.obstacles.len()))
        .unwrap_or_default();
    eprintln!(
        "{}: {} {}agents on {free} free cells of {} ({}x{}{obstacles}): {} joint states",
        output.display(),
        checked.robots.len(),
        if free_motion { "free-motion " } else { "" },
        map.display(),
        grid.width(),
        grid.height(),
        (free as u64).saturating_pow(checked.robots.len() as u32)
    );
    Ok(0)
}

fn cmd_inspect(file: &Path, json: bool) -> Result<i32> {
    let buf = FleetBuf::load(file)?;
    let fleet = buf.layout();
    let views: Vec<table::TableView<'_>> = (0..fleet.groups().len())
        .map(|k| fleet.view(buf.bytes(), k))
        .collect::<Result<_, _>>()?;
    let m = fleet.fleet_meta();
    // Each robot's group and its index there.
    let mut at = vec![(0, 0); m.robots.len()];
    for (k, g) in fleet.groups().iter().enumerate() {
        for (local, &r) in g.robots.iter().enumerate() {
            at[r] = (k, local);
        }
    }
    let mut start_strategies = 1u64;
    let mut groups = Vec::with_capacity(views.len());
    for (g, view) in fleet.groups().iter().zip(&views) {
        let count = view.entry_count(view.start_state())?;
        start_strategies = start_strategies.saturating_mul(count);
        let gm = view.meta();
        groups.push(InspectGroup {
            robots: gm.robots.iter().map(|r| r.name.clone()).collect(),
            states: gm.states,
            valid_states: gm.valid_states,
            entries: gm.entries,
            bytes: g.range.len() as u64,
            start_strategies: count,
            super_robots: view.unit_plans().map(|units| {
                units
                    .iter()
                    .map(|u| {
                        u.robots
                            .iter()
                            .map(|&r| gm.robots[r as usize].name.clone())
                            .collect()
                    })
                    .collect()
            }),
        });
    }
    let coordinated = groups.iter().any(|g| g.super_robots.is_some());
    let out = InspectOutput {
        file: file.display().to_string(),
        format_version: table::FORMAT_VERSION,
        scenario: m.scenario.clone(),
        scenario_hash: format!("{:016x}", m.scenario_hash),
        problem: m.problem.into(),
        collision_model: m.collision_model,
        loss: m.loss.as_str().into(),
        dt: m.dt,
        robots: m
            .robots
            .iter()
            .zip(&at)
            .map(|(r, &(k, i))| {
                let view = &views[k];
                InspectRobot {
                    name: r.name.clone(),
                    cells: r.cells,
                    speed: r.speed,
                    start_cell: view.cell_of(view.start_state(), i),
                    goal_cell: view.goal_cell(i),
                    roadmap_nodes: view.roadmaps().map(|g| g[i].nodes.len()),
                    roadmap_edges: view.roadmaps().map(|g| g[i].edges.len()),
                    goal_set: view.goal_sets().map(|g| g[i].clone()),
                }
            })
            .collect(),
        weights: m.weights.clone(),
        states: m.states,
        valid_states: m.valid_states,
        entries: m.entries,
        max_entries_per_state: m.max_entries,
        bytes: buf.bytes().len() as u64,
        collision_checks: m.collision_checks,
        build_seconds: m.build_seconds,
        built_by: m.built_by.clone(),
        start_strategies,
        navigation_weights: views[0].navigation().map(|w| w.to_vec()),
        groups: (fleet.is_set() || coordinated).then_some(groups),
    };
    if json {
        println!("{}", serde_json::to_string_pretty(&out)?);
    } else {
        match &out.groups {
            Some(g) if !fleet.is_set() => println!(
                "{}: paracord coordinated table of {} super-robots, format version {}",
                out.file,
                g[0].super_robots.as_ref().map_or(0, |u| u.len()),
                out.format_version
            ),
            Some(g) => println!(
                "{}: paracord table set of {} independent groups, format version {}",
                out.file,
                g.len(),
                out.format_version
            ),
            None => println!(
                "{}: paracord table, format version {}",
                out.file, out.format_version
            ),
        }
        println!(
            "  scenario    {} (hash {}), {}, {}, loss {}, dt {} s",
            out.scenario, out.scenario_hash, out.problem, out.collision_model, out.loss, out.dt
        );
        for r in &out.robots {
            let goals = match &r.goal_set {
                Some(g) => format!(", goal set of {} cells", g.len()),
                None => String::new(),
            };
            println!(
                "  robot       {:<12} {:>6} cells  speed {} m/s{goals}",
                r.name, r.cells, r.speed
            );
        }
        match &out.navigation_weights {
            Some(w) => {
                println!("  objective   navigation function for weights {w:?}: one strategy per state")
            }
            None => println!("  weights     {:?}", out.weights),
        }
        println!(
            "  states      {} ({} valid), {} entries (at most {} per state)",
            out.states, out.valid_states, out.entries, out.max_entries_per_state
        );
        println!(
            "  bytes       {} ({:.1} per state)",
            out.bytes,
            out.bytes as f64 / out.states as f64
        );
        println!(
            "  built       in {:.3} s by {}, {} collision checks",
            out.build_seconds, out.built_by, out.collision_checks
        );
        println!("  from start  {} minimal strategies", out.start_strategies);
        for g in out.groups.iter().flatten() {
            println!(
                "  group       {}: {} states ({} valid), {} entries, {} bytes, {} minimal strategies from the start",
                g.robots.join(", "),
                g.states,
                g.valid_states,
                g.entries,
                g.bytes,
                g.start_strategies
            );
            if let Some(units) = &g.super_robots {
                println!(
                    "              coordinated: super-robots {} (each group's plan fixed at build time; weights choose among the super-robots' strategies)",
                    units.iter().map(|u| u.join("+")).collect::<Vec<_>>().join(", ")
                );
            }
        }
    }
    Ok(0)
}
