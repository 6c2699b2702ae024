//! `paracord build`: the offline table build, writing one table, or a
//! table set with one table per independent group of robots
//! (docs/reference.md, "build").

use std::path::Path;

use anyhow::{bail, Context, Result};
use serde::Serialize;

use super::{progress_for, weights_flag};
use crate::build::{self, BuildOptions, Built};
use crate::model::scenario::{self, Scenario};
use crate::solver::SolveError;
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
    /// For a fleet of several independent groups: each group's robots.
    #[serde(skip_serializing_if = "Option::is_none")]
    groups: Option<Vec<Vec<String>>>,
    /// Whether the file is a table set (one table per group; the counts
    /// above are summed over them), else one table (with `groups`, it holds
    /// the product of their strategies).
    table_set: bool,
    /// For a table set: each group's table.
    #[serde(skip_serializing_if = "Option::is_none")]
    group_tables: Option<Vec<GroupTable>>,
}

/// One group's table in a table set.
#[derive(Serialize)]
struct GroupTable {
    robots: Vec<String>,
    states: u64,
    valid_states: u64,
    entries: u64,
    bytes: u64,
    dp_seconds: f64,
    start_strategies: u64,
}

pub(super) fn cmd_build(
    scenario_file: &Path,
    output: &Path,
    threads: usize,
    json: bool,
    weights: Option<&str>,
    joint: bool,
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
    // A fleet of one group gets the table `build::build` would make, so the
    // group build's is kept rather than built again.
    let built = if !joint && scenario.objective.is_none() {
        let progress = progress_for(json);
        let mut groups = build::groups::build_groups(&scenario, BuildOptions { threads }, progress.as_ref())
            .map_err(|e| {
                // Robots that meet but that one table cannot hold: `solve`
                // can answer as coordinated groups; no table holds them yet.
                let large = matches!(
                    e,
                    SolveError::TooManyStates { .. } | SolveError::GroupTooLarge { .. } | SolveError::GroupTooManyRobots { .. }
                );
                let hint = if large && !scenario.is_roadmap() {
                    "; `paracord solve` answers such robots as coordinated groups (docs/reference.md, \"Coordinated groups\"), but no table holds coordinated groups yet"
                } else {
                    ""
                };
                anyhow::anyhow!("{}: {e}{hint}", scenario_file.display())
            })?;
        drop(progress);
        if groups.groups.len() > 1 {
            return write_set(&scenario, &groups, output, json);
        }
        groups.groups.remove(0).built
    } else {
        build_scenario(&scenario, threads, json).with_context(|| scenario_file.display().to_string())?
    };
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
        table_set: false,
        group_tables: None,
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
                "  the fleet splits into {} independent groups ({}): this one table (--joint) holds the product of their strategies; `paracord solve {}` lists them group by group",
                groups.len(),
                crate::solver::list_groups(groups),
                scenario_file.display()
            );
        }
    }
    Ok(0)
}

/// Writes the table set of a fleet built group by group and says what it holds.
fn write_set(scenario: &Scenario, groups: &build::groups::Groups, output: &Path, json: bool) -> Result<i32> {
    let t = std::time::Instant::now();
    let set = build::groups::table_set(scenario, &groups.groups);
    table::write_bytes_file(output, &set)
        .with_context(|| format!("{}: cannot write the table set", output.display()))?;
    let write_seconds = t.elapsed().as_secs_f64();
    let names = |g: &build::groups::Group| -> Vec<String> {
        g.robots
            .iter()
            .map(|&r| scenario.robots[r].name.clone())
            .collect()
    };
    let layout = table::FleetLayout::parse(&set).context("the table set just built does not parse")?;
    let group_tables: Vec<GroupTable> = groups
        .groups
        .iter()
        .zip(layout.groups())
        .map(|(g, written)| {
            let sol = &g.built.solution;
            GroupTable {
                robots: names(g),
                states: g.built.meta.states,
                valid_states: sol.valid_states(),
                entries: sol.entries(),
                bytes: written.range.len() as u64,
                dp_seconds: g.built.solve_seconds,
                start_strategies: sol.strategies_at(g.built.start_state() as usize),
            }
        })
        .collect();
    let mut cells = vec![0; scenario.robots.len()];
    for g in &groups.groups {
        for (local, &r) in g.robots.iter().enumerate() {
            cells[r] = g.built.solution.cells()[local];
        }
    }
    let states: u64 = group_tables.iter().map(|g| g.states).sum();
    let bytes = set.len() as u64;
    let summary = BuildSummary {
        scenario: &scenario.name,
        table: output.display().to_string(),
        robots: scenario.robots.iter().map(|r| r.name.as_str()).collect(),
        cells,
        states,
        valid_states: group_tables.iter().map(|g| g.valid_states).sum(),
        entries: group_tables.iter().map(|g| g.entries).sum(),
        max_entries_per_state: groups
            .groups
            .iter()
            .map(|g| g.built.solution.max_entries())
            .max()
            .unwrap_or(0),
        bytes,
        bytes_per_state: bytes as f64 / states as f64,
        collision_checks: groups.cspace_stats.collision_checks,
        distance_queries: groups.cspace_stats.geometry.distance_queries,
        cspace_seconds: groups.cspace_seconds,
        dp_seconds: group_tables.iter().map(|g| g.dp_seconds).sum(),
        write_seconds,
        start_strategies: group_tables
            .iter()
            .fold(1u64, |p, g| p.saturating_mul(g.start_strategies)),
        groups: Some(group_tables.iter().map(|g| g.robots.clone()).collect()),
        table_set: true,
        group_tables: Some(group_tables),
    };
    if json {
        println!("{}", serde_json::to_string_pretty(&summary)?);
        return Ok(0);
    }
    let tables = summary.group_tables.as_deref().unwrap_or_default();
    println!(
        "{}: a table set of {} independent groups, {} robots, cells {:?}, {} joint states in all ({} valid), {} entries, {} bytes ({:.1} per state)",
        summary.table,
        tables.len(),
        summary.robots.len(),
        summary.cells,
        summary.states,
        summary.valid_states,
        summary.entries,
        summary.bytes,
        summary.bytes_per_state
    );
    println!(
        "  {} collision checks ({} distance queries) in {:.3} s, DP {:.3} s, write {:.3} s; {} minimal strategies from the start (the product of the groups')",
        summary.collision_checks,
        summary.distance_queries,
        summary.cspace_seconds,
        summary.dp_seconds,
        summary.write_seconds,
        summary.start_strategies
    );
    for g in tables {
        println!(
            "  group {}: {} joint states ({} valid), {} entries, {} bytes, DP {:.3} s; {} minimal strategies from the start",
            g.robots.join(", "),
            g.states,
            g.valid_states,
            g.entries,
            g.bytes,
            g.dp_seconds,
            g.start_strategies
        );
    }
    Ok(0)
}
