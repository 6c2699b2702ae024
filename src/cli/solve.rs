//! `paracord solve`: the minimal strategies from one joint state, of one
//! table, or of each independent group of a fleet (docs/reference.md,
//! "Fleets of several groups").

use std::io::Write;
use std::path::Path;

use anyhow::{bail, Context, Result};

use super::output::{CoordinationOutput, GroupOutput, SolveOutput, StrategyOutput};
use super::{progress_for, weights_flag};
use crate::build::coordinate::{Coordinated, MAX_GROUP_SIZE};
use crate::build::groups::{build_fleet, table_set, Coordination, Group};
use crate::build::{self, BuildOptions, Built};
use crate::model::scenario;
use crate::plot::InputKind;
use crate::solver::prioritised;
use crate::table::select::{self, Walk};
use crate::table::{self, FleetBuf, TableBuf, TableFileError, TableView};

pub(super) fn parse_cells(text: &str) -> Result<Vec<u32>> {
    text.split(',')
        .map(|t| {
            t.trim()
                .parse::<u32>()
                .map_err(|_| anyhow::anyhow!("--from: not a cell index: {:?} (expected e.g. 3,0,5)", t))
        })
        .collect()
}

/// `paracord solve`: a scenario is built here, group by group when it
/// splits into independent groups; a table file is read as it is (one
/// table, one group).
pub(super) fn cmd_solve(
    input: &Path,
    json: bool,
    from: Option<&str>,
    weights: Option<&str>,
    threads: usize,
    group_size: Option<usize>,
    prioritised: bool,
) -> Result<i32> {
    if prioritised {
        return solve_prioritised(input, json, from, weights, threads);
    }
    if let Some(g) = group_size {
        if !(1..=MAX_GROUP_SIZE).contains(&g) {
            bail!("--group-size {g}: must be 1 to {MAX_GROUP_SIZE}");
        }
    }
    let progress = progress_for(json);
    let table = match InputKind::of(input)? {
        InputKind::Table if group_size.is_some() => bail!(
            "--group-size: {} is a table; groups are cut when a scenario is solved (give the scenario file)",
            input.display()
        ),
        InputKind::Table => match FleetBuf::load(input)? {
            set if set.layout().is_set() => return solve_groups(input, &set, json, from, weights, &[]),
            one => TableBuf::from_bytes(one.bytes().to_vec()).map_err(|error| TableFileError::Invalid {
                file: input.display().to_string(),
                error,
            })?,
        },
        InputKind::Scenario => {
            let sc = scenario::load(input)?;
            let chosen = match weights {
                Some(t) => weights_flag(t, sc.robots.len())?,
                None => sc.weights.clone(),
            };
            let coordination = Coordination {
                group_size,
                weights: &chosen,
                tables: false,
            };
            let (groups, coordinated) = build_fleet(
                &sc,
                BuildOptions { threads },
                Some(coordination),
                progress.as_ref(),
            )
            .map_err(|e| anyhow::anyhow!("{}: {e}", input.display()))?;
            let mut groups = groups.groups;
            if groups.len() > 1 || !coordinated.is_empty() {
                // Every group's table, exact or coordinated, as one table set
                // (the one `build` writes when there is no coordination),
                // verified as its file would be.
                let mut all: Vec<&Group> = groups
                    .iter()
                    .chain(
                        coordinated
                            .iter()
                            .flat_map(|c| c.members.iter().map(|m| &m.group)),
                    )
                    .collect();
                all.sort_by_key(|g| g.robots[0]);
                let set =
                    FleetBuf::from_bytes(table_set(&sc, all)).map_err(|error| TableFileError::Invalid {
                        file: input.display().to_string(),
                        error,
                    })?;
                return solve_groups(input, &set, json, from, weights, &coordinated);
            }
            let built = groups.remove(0).built;
            table_of(input, &built)?
        }
    };
    solve_table(input, &table, json, from, weights)
}

/// A freshly built table, verified as a file's would be.
fn table_of(input: &Path, built: &Built) -> Result<TableBuf> {
    TableBuf::from_bytes(table::to_bytes(built.parts())).map_err(|error| {
        TableFileError::Invalid {
            file: input.display().to_string(),
            error,
        }
        .into()
    })
}

/// The minimal strategies of one table.
fn solve_table(
    input: &Path,
    table: &TableBuf,
    json: bool,
    from: Option<&str>,
    weights: Option<&str>,
) -> Result<i32> {
    let view = table.view();
    let meta = view.meta();

    let weights = match weights {
        Some(t) => {
            let w = weights_flag(t, view.robots())?;
            if let Some(built) = view.navigation() {
                if w != meta.weights {
                    bail!(
                        "--weights {t}: {} is a navigation function built for weights {built:?}; rebuild it with `paracord build --weights {t}`, or build the Pareto table to choose by any weights",
                        input.display()
                    );
                }
            }
            w
        }
        None => meta.weights.clone(),
    };
    let from_cells = match from {
        Some(t) => parse_cells(t)?,
        None => view.cells(view.start_state()),
    };
    let state = view.state_index(&from_cells).context("--from")?;
    let walks = select::all_from(&view, state)?;
    if walks.is_empty() {
        if let Some((a, b)) = colliding_pair(&view, &from_cells) {
            bail!(
                "--from {}: robots {} and {} overlap in that joint state",
                from.unwrap_or("start"),
                meta.robots[a].name,
                meta.robots[b].name
            );
        }
    }
    let selected = select::select(&view, state, &weights)?.map(|e| e as usize);
    let out = SolveOutput {
        scenario: meta.scenario.clone(),
        robots: meta.robots.iter().map(|r| r.name.clone()).collect(),
        dt: meta.dt,
        collision_model: meta.collision_model,
        from: from_cells.clone(),
        weights: weights.clone(),
        selected,
        strategies: walks.iter().map(|w| strategy_output(&view, w)).collect(),
        groups: None,
        coordinations: None,
        prioritised: None,
    };
    if out.strategies.is_empty() {
        eprintln!(
            "{}: no collision-free plan takes every robot to its goal from joint state {:?}",
            input.display(),
            from_cells
        );
    }
    if json {
        return print_json(&out);
    }
    let stdout = std::io::stdout();
    let mut lock = stdout.lock();
    writeln!(
        lock,
        "{}: {} robots ({}), dt {} s, {}; {} minimal strategies from {:?}",
        out.scenario,
        out.robots.len(),
        out.robots.join(", "),
        out.dt,
        out.collision_model,
        out.strategies.len(),
        out.from
    )?;
    list_strategies(&mut lock, "  ", &out.strategies, selected, &weights)?;
    Ok(0)
}

/// The first pair of robots whose bodies overlap at these cells, from the
/// shapes and poses the table records.
fn colliding_pair(view: &TableView<'_>, cells: &[u32]) -> Option<(usize, usize)> {
    let robots = &view.meta().robots;
    let shapes: Vec<_> = robots.iter().map(|r| r.shape.shape().ok()).collect();
    let pose = |i: usize| {
        let [x, y, theta] = view.pose(i, cells[i]);
        crate::model::geometry::Pose { x, y, theta }
    };
    for a in 0..robots.len() {
        for b in a + 1..robots.len() {
            if let (Some(sa), Some(sb)) = (&shapes[a], &shapes[b]) {
                if !crate::model::geometry::static_clear(sa, &pose(a), sb, &pose(b)) {
                    return Some((a, b));
                }
            }
        }
    }
    None
}

fn strategy_output(view: &TableView<'_>, w: &Walk) -> StrategyOutput {
    let cells: Vec<Vec<u32>> = w.states.iter().map(|s| view.cells(*s)).collect();
    let poses = cells
        .iter()
        .map(|c| {
            c.iter()
                .enumerate()
                .map(|(i, &cell)| view.pose(i, cell))
                .collect()
        })
        .collect();
    StrategyOutput {
        losses: w.losses.clone(),
        cells,
        poses,
    }
}

/// The text listing of strategies, one line each, marking the selected one.
fn list_strategies(
    out: &mut impl Write,
    indent: &str,
    strategies: &[StrategyOutput],
    selected: Option<usize>,
    weights: &[f64],
) -> std::io::Result<()> {
    for (k, s) in strategies.iter().enumerate() {
        let mark = if Some(k) == selected {
            format!("  <- selected by weights {weights:?}")
        } else {
            String::new()
        };
        writeln!(
            out,
            "{indent}{k:>3}  losses {:?}  weighted {}  stages {}{mark}",
            s.losses,
            crate::model::pareto::weighted(&s.losses, weights),
            s.cells.len().saturating_sub(1)
        )?;
    }
    Ok(())
}

/// The minimal strategies of a fleet of several independent groups, group by
/// group, and the joint plan their selected strategies make.
fn solve_groups(
    input: &Path,
    set: &FleetBuf,
    json: bool,
    from: Option<&str>,
    weights: Option<&str>,
    coordinated: &[Coordinated],
) -> Result<i32> {
    let fleet = set.layout();
    let meta = fleet.fleet_meta();
    let names: Vec<String> = meta.robots.iter().map(|r| r.name.clone()).collect();
    let n = names.len();
    let weights = match weights {
        Some(t) => weights_flag(t, n)?,
        None => meta.weights.clone(),
    };
    let from_cells = match from {
        Some(t) => {
            let cells = parse_cells(t)?;
            if cells.len() != n {
                bail!(
                    "--from {t}: gives {} cells, the fleet has {n} robots (one cell per robot)",
                    cells.len()
                );
            }
            Some(cells)
        }
        None => None,
    };
    // Which coordination and member each group of the set is, if any.
    let member_of = |robots: &[usize]| {
        coordinated.iter().enumerate().find_map(|(c, co)| {
            co.members
                .iter()
                .position(|m| m.group.robots == robots)
                .map(|m| (c, m))
        })
    };
    if let (Some(t), Some(c)) = (from, coordinated.first()) {
        let robots: Vec<String> = c
            .members
            .iter()
            .flat_map(|m| m.group.robots.iter().map(|&r| names[r].clone()))
            .collect();
        bail!(
            "--from {t}: robots {} are solved as coordinated groups, which are planned from the start only",
            robots.join(", ")
        );
    }
    let groups = fleet.groups();
    let mut answers = Vec::with_capacity(groups.len());
    // The fleet's joint state: each robot's cell, from its group.
    let mut start = vec![0u32; n];
    for (k, g) in groups.iter().enumerate() {
        let view = fleet.view(set.bytes(), k)?;
        let cells: Vec<u32> = match &from_cells {
            Some(all) => g.robots.iter().map(|&r| all[r]).collect(),
            None => view.cells(view.start_state()),
        };
        for (&r, &c) in g.robots.iter().zip(&cells) {
            start[r] = c;
        }
        let state = view.state_index(&cells).context("--from")?;
        let walks = select::all_from(&view, state)?;
        if walks.is_empty() {
            if let Some((a, b)) = colliding_pair(&view, &cells) {
                bail!(
                    "--from {}: robots {} and {} overlap in that joint state",
                    from.unwrap_or("start"),
                    names[g.robots[a]],
                    names[g.robots[b]]
                );
            }
        }
        let group_weights: Vec<f64> = g.robots.iter().map(|&r| weights[r]).collect();
        let selected = select::select(&view, state, &group_weights)?.map(|e| e as usize);
        let strategies: Vec<StrategyOutput> = walks.iter().map(|w| strategy_output(&view, w)).collect();
        answers.push(GroupOutput {
            robots: g.robots.iter().map(|&r| names[r].clone()).collect(),
            exact: member_of(&g.robots).is_none(),
            selected,
            strategies,
        });
    }
    let joint = joint_plan(set, &answers, coordinated, n)?;
    let coordinations = (!coordinated.is_empty()).then(|| {
        coordinated
            .iter()
            .map(|c| CoordinationOutput {
                groups: c
                    .members
                    .iter()
                    .map(|m| m.group.robots.iter().map(|&r| names[r].clone()).collect())
                    .collect(),
                levels: c
                    .levels
                    .iter()
                    .map(|level| {
                        level
                            .iter()
                            .map(|u| u.iter().map(|&r| names[r].clone()).collect())
                            .collect()
                    })
                    .collect(),
                losses: c.schedules.iter().map(|s| s.losses.clone()).collect(),
                selected: c.selected,
            })
            .collect()
    });
    let out = SolveOutput {
        scenario: meta.scenario.clone(),
        robots: names.clone(),
        dt: meta.dt,
        collision_model: meta.collision_model,
        from: start.clone(),
        weights: weights.clone(),
        selected: joint.as_ref().map(|_| 0),
        strategies: joint.into_iter().collect(),
        groups: Some(answers),
        coordinations,
        prioritised: None,
    };
    let groups_out = out.groups.as_deref().unwrap_or_default();
    for g in groups_out.iter().filter(|g| g.strategies.is_empty()) {
        eprintln!(
            "{}: no collision-free plan takes robots {} to their goals from their cells in joint state {:?}",
            input.display(),
            g.robots.join(", "),
            start
        );
    }
    if json {
        return print_json(&out);
    }
    let stdout = std::io::stdout();
    let mut lock = stdout.lock();
    writeln!(
        lock,
        "{}: {} robots in {} {}groups, dt {} s, {}; from {:?}",
        out.scenario,
        out.robots.len(),
        groups_out.len(),
        if coordinated.is_empty() {
            "independent "
        } else {
            ""
        },
        out.dt,
        out.collision_model,
        out.from
    )?;
    for (group, g) in groups.iter().zip(groups_out) {
        writeln!(
            lock,
            "  group {}: {} minimal strategies{}",
            g.robots.join(", "),
            g.strategies.len(),
            if g.exact { "" } else { " (coordinated)" }
        )?;
        let w: Vec<f64> = group.robots.iter().map(|&r| weights[r]).collect();
        list_strategies(&mut lock, "    ", &g.strategies, g.selected, &w)?;
    }
    for c in out.coordinations.iter().flatten() {
        for (k, level) in c.levels.iter().enumerate().skip(1) {
            let listed: Vec<String> = level.iter().map(|g| g.join(", ")).collect();
            writeln!(
                lock,
                "  level {k}: super-robots {}, each coordinated alone",
                listed.join(" | ")
            )?;
        }
        let top = c.levels.last().unwrap_or(&c.groups);
        let listed: Vec<String> = top.iter().map(|g| g.join(", ")).collect();
        writeln!(
            lock,
            "  coordinated {} {}: {} minimal schedules of their selected strategies",
            if c.levels.len() > 1 {
                "super-robots"
            } else {
                "groups"
            },
            listed.join(" | "),
            c.losses.len()
        )?;
        for (k, l) in c.losses.iter().enumerate() {
            let mark = if k == c.selected { "  <- selected" } else { "" };
            writeln!(lock, "    {k:>3}  group losses {l:?}{mark}")?;
        }
    }
    if let Some(s) = out.strategies.first() {
        writeln!(
            lock,
            "  the selected joint plan: losses {:?}  stages {}",
            s.losses,
            s.cells.len().saturating_sub(1)
        )?;
    }
    Ok(0)
}

/// The fleet's joint plan from each group's selected strategy: each robot's
/// losses from its group, and at stage boundary k each robot's cell and pose
/// in its group's plan (its last once that plan has ended); the robots of
/// coordinated groups follow their component's selected schedule instead.
/// None when some group has no plan.
fn joint_plan(
    set: &FleetBuf,
    answers: &[GroupOutput],
    coordinated: &[Coordinated],
    n: usize,
) -> Result<Option<StrategyOutput>> {
    let fleet = set.layout();
    // Per robot: its loss, and its cell and pose at every boundary of its plan.
    let mut losses = vec![0u32; n];
    let mut track: Vec<Vec<(u32, [f64; 3])>> = vec![Vec::new(); n];
    for (g, a) in fleet.groups().iter().zip(answers) {
        if !a.exact {
            continue;
        }
        let Some(s) = a.selected.map(|k| &a.strategies[k]) else {
            return Ok(None);
        };
        for (i, &r) in g.robots.iter().enumerate() {
            losses[r] = s.losses[i];
            track[r] = s.cells.iter().zip(&s.poses).map(|(c, p)| (c[i], p[i])).collect();
        }
    }
    for c in coordinated {
        let cells = c.joint_cells(n);
        let mut goals = vec![0u32; n];
        for m in &c.members {
            let k = fleet
                .groups()
                .iter()
                .position(|g| g.robots == m.group.robots)
                .context("a coordinated group is missing from the table set")?;
            let view = fleet.view(set.bytes(), k)?;
            for (i, &r) in m.group.robots.iter().enumerate() {
                goals[r] = view.goal_cell(i);
                track[r] = cells.iter().map(|b| (b[r], view.pose(i, b[r]))).collect();
            }
        }
        let arrived = crate::solver::arrivals(&cells, &goals);
        for r in c.members.iter().flat_map(|m| &m.group.robots) {
            losses[*r] = arrived[*r];
        }
    }
    let stages = track.iter().map(Vec::len).max().unwrap_or(1);
    let at = |r: usize, k: usize| track[r][k.min(track[r].len() - 1)];
    Ok(Some(StrategyOutput {
        losses,
        cells: (0..stages)
            .map(|k| (0..n).map(|r| at(r, k).0).collect())
            .collect(),
        poses: (0..stages)
            .map(|k| (0..n).map(|r| at(r, k).1).collect())
            .collect(),
    }))
}

/// `solve --prioritised`: the prioritised-planning baseline on fixed paths,
/// robots planned by descending weight (ties in scenario order).
fn solve_prioritised(
    input: &Path,
    json: bool,
    from: Option<&str>,
    weights: Option<&str>,
    threads: usize,
) -> Result<i32> {
    if from.is_some() {
        bail!("--from: --prioritised plans from the start only");
    }
    if InputKind::of(input)? == InputKind::Table {
        bail!(
            "--prioritised: {} is a table; prioritised planning needs the scenario file",
            input.display()
        );
    }
    let sc = scenario::load(input)?;
    let weights = match weights {
        Some(t) => weights_flag(t, sc.robots.len())?,
        None => sc.weights.clone(),
    };
    let progress = progress_for(json);
    let space = build::space_of(&sc, BuildOptions { threads }, progress.as_ref())
        .map_err(|e| anyhow::anyhow!("{}: {e}", input.display()))?;
    drop(progress);
    let build::Space::FixedPaths(cs) = &space else {
        bail!(
            "--prioritised: {}: prioritised planning is built for robots on fixed paths; these move on roadmaps",
            input.display()
        );
    };
    let mut order: Vec<usize> = (0..sc.robots.len()).collect();
    order.sort_by(|&a, &b| weights[b].total_cmp(&weights[a]).then(a.cmp(&b)));
    let names: Vec<String> = sc.robots.iter().map(|r| r.name.clone()).collect();
    let cells = prioritised::plan(cs, &order)
        .map_err(|e| anyhow::anyhow!("{}: robots: {}: {e}", input.display(), names[e.robot]))?;
    let poses = cells
        .iter()
        .map(|c| {
            c.iter()
                .enumerate()
                .map(|(r, &cell)| cs.robots[r].poses[cell as usize].to_array())
                .collect()
        })
        .collect();
    let goals: Vec<u32> = cs.robots.iter().map(|r| r.last).collect();
    let losses = crate::solver::arrivals(&cells, &goals);
    let out = SolveOutput {
        scenario: sc.name.clone(),
        robots: names.clone(),
        dt: sc.dt,
        collision_model: sc.collision_model,
        from: vec![0; names.len()],
        weights: weights.clone(),
        selected: Some(0),
        strategies: vec![StrategyOutput { losses, cells, poses }],
        groups: None,
        coordinations: None,
        prioritised: Some(order.iter().map(|&r| names[r].clone()).collect()),
    };
    if json {
        return print_json(&out);
    }
    let stdout = std::io::stdout();
    let mut lock = stdout.lock();
    let s = &out.strategies[0];
    writeln!(
        lock,
        "{}: {} robots, prioritised planning in the order {}: losses {:?}  sum {}  stages {}",
        out.scenario,
        out.robots.len(),
        out.prioritised.as_deref().unwrap_or_default().join(", "),
        s.losses,
        s.losses.iter().map(|&l| l as u64).sum::<u64>(),
        s.cells.len().saturating_sub(1)
    )?;
    Ok(0)
}

/// Prints `out` as pretty JSON and a newline on stdout; exit code 0.
fn print_json(out: &SolveOutput) -> Result<i32> {
    let mut lock = std::io::stdout().lock();
    serde_json::to_writer_pretty(&mut lock, out)?;
    writeln!(lock)?;
    Ok(0)
}
