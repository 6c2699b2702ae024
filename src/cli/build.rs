//! `paracord build`: the offline table build, writing one table, or a
//! table set with one table per independent group of robots
//! (docs/reference.md, "build").

use std::path::Path;

use anyhow::{bail, Context, Result};
use serde::Serialize;

use super::{progress_for, weights_flag};
use crate::build::{self, BuildOptions, Built};
use crate::model::scenario::{self, Scenario};
use crate::table;

fn build_scenario(scenario: &Scenario, threads: usize, quiet: bool) -> Result<Built> {
    let progress = progress_for(quiet);
    Ok(build::build(
        scenario,
        BuildOptions { threads },
        progress.as_ref(),
    )?)
}

#[derive(Serialize)]
struct BuildSummary<'a> {
    scenario: &'a str,
    table: String,
    robots: Vec<&'a str>,
    cells: Vec<u32>,
    states: u64,
    valid_states: u64,
    entries: u64,
    max_entries_per_state: u32,
    bytes: u64,
    bytes_per_state: f64,
    collision_checks: u64,
    distance_queries: u64,
    cspace_seconds: f64,
    dp_seconds: f64,
    write_seconds: f64,
    start_strategies: u64,
    /// For a fleet of several independent groups: each group's robots (the
    /// table holds the product of their strategies).
    #[serde(skip_serializing_if = "Option::is_none")]
    groups: Option<Vec<Vec<String>>>,
}

pub(super) fn cmd_build(
    scenario_file: &Path,
    output: &Path,
    threads: usize,
    json: bool,
    weights: Option<&str>,
) -> Result<i32> {
    let mut scenario = scenario::load(scenario_file)?;
    if let Some(text) = weights {
        let w = weights_flag(text, scenario.robots.len())?;
        if !scenario.is_roadmap() {
            bail!(
                "--weights {text}: {}: a navigation function needs robots on roadmaps or in free motion; these are on fixed paths (build without --weights)",
                scenario_file.display()
            );
        }
        if scenario.loss == scenario::LossConvention::Arrival {
            bail!(
                "--weights {text}: {}: a navigation function needs loss \"time_away\", the scenario has \"arrival\" (build without --weights for the Pareto table)",
                scenario_file.display()
            );
        }
        let mut problems = Vec::new();
        let whole = scenario::objective_weights(&w, &mut problems);
        match (whole, problems.first()) {
            (Some(w), _) => scenario.objective = Some(w),
            (None, Some(p)) => anyhow::bail!(
                "--weights {text}: {}",
                p.message.replace("must be", "each weight must be")
            ),
            (None, None) => anyhow::bail!("--weights {text}: not whole weights"),
        }
    }
    let built =
        build_scenario(&scenario, threads, json).with_context(|| scenario_file.display().to_string())?;
    let t = std::time::Instant::now();
    let bytes = table::write_file(output, built.parts())
        .with_context(|| format!("{}: cannot write the table", output.display()))?;
    let write_seconds = t.elapsed().as_secs_f64();
    let sol = &built.solution;
    let start_strategies = sol.strategies_at(built.start_state() as usize);
    let groups = build::groups::components(&built.space);
    let summary = BuildSummary {
        scenario: &scenario.name,
        table: output.display().to_string(),
        robots: scenario.robots.iter().map(|r| r.name.as_str()).collect(),
        cells: sol.cells().to_vec(),
        states: built.meta.states,
        valid_states: sol.valid_states(),
        entries: sol.entries(),
        max_entries_per_state: sol.max_entries(),
        bytes,
        bytes_per_state: bytes as f64 / built.meta.states as f64,
        collision_checks: built.cspace_stats().collision_checks,
        distance_queries: built.cspace_stats().geometry.distance_queries,
        cspace_seconds: built.cspace_seconds,
        dp_seconds: built.solve_seconds,
        write_seconds,
        start_strategies,
        groups: (groups.len() > 1).then(|| build::groups::names(&scenario, &groups)),
    };
    if json {
        println!("{}", serde_json::to_string_pretty(&summary)?);
    } else {
        println!(
            "{}: {} robots, cells {:?}, {} joint states ({} valid), {} entries, {} bytes ({:.1} per state)",
            summary.table,
            summary.robots.len(),
            summary.cells,
            summary.states,
            summary.valid_states,
            summary.entries,
            summary.bytes,
            summary.bytes_per_state
        );
        println!(
            "  {} collision checks ({} distance queries) in {:.3} s, DP {:.3} s, write {:.3} s; {} minimal strategies from the start",
            summary.collision_checks,
            summary.distance_queries,
            summary.cspace_seconds,
            summary.dp_seconds,
            summary.write_seconds,
            summary.start_strategies
        );
        if let Some(groups) = &summary.groups {
            println!(
                "  the fleet splits into {} independent groups ({}): the table holds the product of their strategies; `paracord solve {}` lists them group by group",
                groups.len(),
                crate::solver::list_groups(groups),
                scenario_file.display()
            );
        }
    }
    Ok(0)
}
