//! `paracord build`: the offline table build, writing one table, or a
//! table set with one table per independent group of robots
//! (docs/reference.md, "build").

use std::path::Path;

use anyhow::{bail, Context, Result};
use serde::Serialize;

use super::{progress_for, weights_flag};
use crate::build::coordinate::{Coordinated, MAX_GROUP_SIZE};
use crate::build::groups::Coordination;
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
    /// An independent group solved exactly (else a component of robots
    /// that meet, cut into coordinated groups).
    exact: bool,
    /// For a coordinated component: its super-robots at each level, by
    /// their robots' names (level 0: the groups solved exactly).
    #[serde(skip_serializing_if = "Option::is_none")]
    levels: Option<Vec<Vec<Vec<String>>>>,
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
    group_size: Option<usize>,
) -> Result<i32> {
    if let Some(g) = group_size {
        if !(1..=MAX_GROUP_SIZE).contains(&g) {
            bail!("--group-size {g}: must be 1 to {MAX_GROUP_SIZE}");
        }
    }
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
        // Robots that meet but that one table cannot hold (or more than
        // --group-size of them) are cut into coordinated groups.
        let weights = scenario.weights.clone();
        let coordination = Coordination {
            group_size,
            weights: &weights,
            tables: true,
        };
        let (mut groups, coordinated) = build::groups::build_fleet(
            &scenario,
            BuildOptions { threads },
            Some(coordination),
            progress.as_ref(),
        )
        .map_err(|e| anyhow::anyhow!("{}: {e}", scenario_file.display()))?;
        drop(progress);
        if groups.groups.len() > 1 || !coordinated.is_empty() {
            return write_fleet(&scenario, &groups, &coordinated, output, json);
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

/// Writes the tables of a fleet built group by group (a table set, or one
/// coordinated table when the fleet is one coordinated component) and says
/// what they hold.
fn write_fleet(
    scenario: &Scenario,
    groups: &build::groups::Groups,
    coordinated: &[Coordinated],
    output: &Path,
    json: bool,
) -> Result<i32> {
    let t = std::time::Instant::now();
    let bytes = build::groups::fleet_tables(scenario, &groups.groups, coordinated);
    table::write_bytes_file(output, &bytes)
        .with_context(|| format!("{}: cannot write the table set", output.display()))?;
    let write_seconds = t.elapsed().as_secs_f64();
    let layout = table::FleetLayout::parse(&bytes).context("the tables just built do not parse")?;
    let mut group_tables = Vec::new();
    let mut cells = vec![0; scenario.robots.len()];
    let mut max_entries = 0;
    let names = |robots: &[usize]| -> Vec<String> {
        robots.iter().map(|&r| scenario.robots[r].name.clone()).collect()
    };
    for (k, written) in layout.groups().iter().enumerate() {
        let view = layout.view(&bytes, k)?;
        let meta = view.meta();
        for (local, &r) in written.robots.iter().enumerate() {
            cells[r] = meta.robots[local].cells;
        }
        max_entries = max_entries.max(meta.max_entries);
        let coordination = coordinated.iter().find(|c| c.robots == written.robots);
        group_tables.push(GroupTable {
            robots: names(&written.robots),
            exact: coordination.is_none(),
            levels: coordination.map(|c| {
                c.levels
                    .iter()
                    .map(|level| level.iter().map(|u| names(u)).collect())
                    .collect()
            }),
            states: meta.states,
            valid_states: meta.valid_states,
            entries: meta.entries,
            bytes: written.range.len() as u64,
            dp_seconds: match coordination {
                Some(c) => c.seconds,
                None => groups
                    .groups
                    .iter()
                    .find(|g| g.robots == written.robots)
                    .map_or(0.0, |g| g.built.solve_seconds),
            },
            start_strategies: view.entry_count(view.start_state())?,
        });
    }
    let states: u64 = group_tables.iter().map(|g| g.states).sum();
    let total = bytes.len() as u64;
    let summary = BuildSummary {
        scenario: &scenario.name,
        table: output.display().to_string(),
        robots: scenario.robots.iter().map(|r| r.name.as_str()).collect(),
        cells,
        states,
        valid_states: group_tables.iter().map(|g| g.valid_states).sum(),
        entries: group_tables.iter().map(|g| g.entries).sum(),
        max_entries_per_state: max_entries,
        bytes: total,
        bytes_per_state: total as f64 / states as f64,
        collision_checks: groups.cspace_stats.collision_checks,
        distance_queries: groups.cspace_stats.geometry.distance_queries,
        cspace_seconds: groups.cspace_seconds,
        dp_seconds: group_tables.iter().map(|g| g.dp_seconds).sum(),
        write_seconds,
        start_strategies: group_tables
            .iter()
            .fold(1u64, |p, g| p.saturating_mul(g.start_strategies)),
        groups: Some(group_tables.iter().map(|g| g.robots.clone()).collect()),
        table_set: layout.is_set(),
        group_tables: Some(group_tables),
    };
    if json {
        println!("{}", serde_json::to_string_pretty(&summary)?);
        return Ok(0);
    }
    let tables = summary.group_tables.as_deref().unwrap_or_default();
    let coordinated_count = tables.iter().filter(|g| !g.exact).count();
    let what = match (summary.table_set, coordinated_count) {
        (true, 0) => format!("a table set of {} independent groups", tables.len()),
        (true, c) => format!(
            "a table set of {} independent groups ({c} of them coordinated)",
            tables.len()
        ),
        (false, _) => "one coordinated table".to_string(),
    };
    println!(
        "{}: {what}, {} robots, cells {:?}, {} joint states in all ({} valid), {} entries, {} bytes ({:.1} per state)",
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
        "  {} collision checks ({} distance queries) in {:.3} s, DP {:.3} s, write {:.3} s; {} minimal strategies from the start{}",
        summary.collision_checks,
        summary.distance_queries,
        summary.cspace_seconds,
        summary.dp_seconds,
        summary.write_seconds,
        summary.start_strategies,
        if summary.table_set { " (the product of the groups')" } else { "" }
    );
    for g in tables {
        let how = match &g.levels {
            None => String::new(),
            Some(levels) => format!(
                " (coordinated: groups {}; the table's strategies are over its {} super-robots, each group's plan fixed at build time)",
                levels[0]
                    .iter()
                    .map(|u| u.join("+"))
                    .collect::<Vec<_>>()
                    .join(", "),
                levels.last().map_or(0, |l| l.len())
            ),
        };
        println!(
            "  group {}: {} joint states ({} valid), {} entries, {} bytes, DP {:.3} s; {} minimal strategies from the start{how}",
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
