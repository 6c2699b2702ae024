//! End to end inside a running fleet: the whole executive (`paracord demo`:
//! publisher, one tracker and one executor process per robot) on the bundled
//! four-robot delay-robust scenario, and the latency from each stage
//! boundary to each executor's command, as the run report measures it.

use std::path::PathBuf;

use serde::{Deserialize, Serialize};

use super::BenchError;
use crate::fleet::demo::{self, DemoOptions};
use crate::fleet::report::Latency;

/// The fleet the suite runs: `scenarios/four-crossing.json`.
pub(crate) const SCENARIO: &str = include_str!("../../scenarios/four-crossing.json");

/// What the fleet suite measured.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub(crate) struct FleetResults {
    /// Scenario name.
    pub scenario: String,
    /// Robots in the fleet.
    pub robots: usize,
    /// `arrived`, `lost` or `collision`.
    pub outcome: String,
    /// Wall-clock seconds of the run.
    pub wall_seconds: f64,
    /// Stage boundary (the completing report sent) → command sent, across processes.
    pub boundary_to_command: Latency,
    /// Last progress report received → command sent, inside the executor.
    pub progress_to_command: Latency,
}

impl FleetResults {
    /// The suite's Markdown table.
    pub(crate) fn to_markdown(&self) -> String {
        format!(
            "## Fleet: stage boundary to command inside a running fleet\n\n\
             `paracord demo` of `{}` ({} robots, {}, {:.1} s). Boundary = the last robot's \
             end-of-stage report as sent; command = each executor's command for the next stage.\n\n\
             | latency | decisions | p50 | p99 | max |\n|---|---|---|---|---|\n\
             | stage boundary → command (across processes) | {} | {:.1} µs | {:.1} µs | {:.1} µs |\n\
             | progress received → command (in the executor) | {} | {:.1} µs | {:.1} µs | {:.1} µs |\n\n",
            self.scenario,
            self.robots,
            self.outcome,
            self.wall_seconds,
            self.boundary_to_command.count,
            self.boundary_to_command.p50_us,
            self.boundary_to_command.p99_us,
            self.boundary_to_command.max_us,
            self.progress_to_command.count,
            self.progress_to_command.p50_us,
            self.progress_to_command.p99_us,
            self.progress_to_command.max_us,
        )
    }
}

/// Runs the fleet once (the same run in quick mode: it takes about 15 s).
pub(crate) fn run(_quick: bool) -> Result<FleetResults, BenchError> {
    let dir = std::env::temp_dir().join(format!("paracord-bench-fleet-{}", std::process::id()));
    std::fs::create_dir_all(&dir).map_err(BenchError::io(format!("creating {}", dir.display())))?;
    let file: PathBuf = dir.join("four-crossing.json");
    std::fs::write(&file, SCENARIO).map_err(BenchError::io(format!("writing {}", file.display())))?;
    let report = demo::run(&DemoOptions {
        scenario: Some(file.clone()),
        fleet: Some(format!("bench-fleet-{}", std::process::id())),
        ..DemoOptions::default()
    })
    .map_err(|e| BenchError::input("running the four-robot fleet", e))?;
    let _ = std::fs::remove_dir_all(&dir);
    eprintln!(
        "paracord bench fleet: {} robots, {} in {:.1} s",
        report.robots.len(),
        report.outcome,
        report.wall_seconds
    );
    Ok(FleetResults {
        scenario: report.scenario,
        robots: report.robots.len(),
        outcome: report.outcome,
        wall_seconds: report.wall_seconds,
        boundary_to_command: report.boundary_latency,
        progress_to_command: report.decision_latency,
    })
}
