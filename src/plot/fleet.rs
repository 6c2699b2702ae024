//! Whole fleets: a table set (`build` of a fleet of independent groups, or
//! such a scenario built on the spot) drawn as one scene with every robot, in scenario order, and one
//! strategy: the joint plan of each group's strategy that the weights
//! select (a robot's weight applies in its group), as `solve` of the set
//! prints it. A robot whose group's plan ends first holds at its goal.

use std::path::Path;

use super::{free, Choice, PlotError, Scene, Strategy};
use crate::table::select;
use crate::table::{FleetBuf, ProblemKind, TableFileError, TableLookupError};

/// The scene of the table set `set`, read from `file` (a table set file, or
/// a scenario built here into several groups); `weights` (text, one per
/// robot of the fleet) or the set's default weights select each group's
/// strategy. `--strategy` and `--scenario` do not apply to a fleet of
/// several tables; their errors say the file `is` what it is.
pub(super) fn scene(
    set: &FleetBuf,
    file: &str,
    is: &str,
    strategy: Option<usize>,
    weights: Option<&str>,
    scenario: Option<&Path>,
) -> Result<Scene, PlotError> {
    let file = file.to_string();
    if let Some(k) = strategy {
        return Err(PlotError::Flag {
            flag: format!("--strategy {k}"),
            what: format!(
                "{file} {is}: each group has its own strategies, so the fleet is drawn along the joint plan the weights select (give --weights instead)"
            ),
        });
    }
    if let Some(s) = scenario {
        return Err(PlotError::Flag {
            flag: format!("--scenario {}", s.display()),
            what: format!("{file} {is}; --scenario goes with a free-motion table file"),
        });
    }
    let fleet = set.layout();
    let meta = fleet.fleet_meta();
    let n = meta.robots.len();
    let weights = match weights {
        Some(text) => {
            let bad = |error| PlotError::Weights {
                text: text.to_string(),
                error,
            };
            let w = select::parse_weights(text).map_err(bad)?;
            select::check_weights(&w, n).map_err(bad)?;
            w
        }
        None => meta.weights.clone(),
    };
    let invalid = |error| {
        PlotError::TableFile(TableFileError::Invalid {
            file: file.clone(),
            error,
        })
    };
    let lookup = |error: TableLookupError| PlotError::Lookup {
        file: file.clone(),
        error,
    };
    let mut poses = vec![Vec::new(); n];
    let mut roadmaps = vec![None; n];
    let mut goal_sets = vec![None; n];
    let mut losses = vec![0u32; n];
    // Per robot: its cell at every boundary of its group's plan.
    let mut tracks: Vec<Vec<u32>> = vec![Vec::new(); n];
    let mut planned = true;
    for (k, g) in fleet.groups().iter().enumerate() {
        let view = fleet.view(set.bytes(), k).map_err(invalid)?;
        for (local, &r) in g.robots.iter().enumerate() {
            poses[r] = (0..view.meta().robots[local].cells)
                .map(|c| view.pose(local, c))
                .collect();
            roadmaps[r] = view.roadmaps().and_then(|maps| maps.get(local).cloned());
            goal_sets[r] = view.goal_sets().and_then(|sets| sets.get(local).cloned());
        }
        let start = view.start_state();
        let w: Vec<f64> = g.robots.iter().map(|&r| weights[r]).collect();
        let Some(entry) = select::select(&view, start, &w).map_err(lookup)? else {
            planned = false;
            continue;
        };
        let walk = select::walk(&view, start, entry).map_err(lookup)?;
        let cells: Vec<Vec<u32>> = walk.states.iter().map(|&s| view.cells(s)).collect();
        for (local, &r) in g.robots.iter().enumerate() {
            losses[r] = walk.losses[local];
            tracks[r] = cells.iter().map(|c| c[local]).collect();
        }
    }
    let roadmaps = match meta.problem {
        ProblemKind::FixedPaths => None,
        ProblemKind::Roadmaps => match roadmaps.into_iter().collect::<Option<Vec<_>>>() {
            Some(maps) => Some(maps),
            None => {
                return Err(PlotError::Unsupported {
                    file,
                    what: "a roadmap table set without one cell graph per robot".into(),
                })
            }
        },
    };
    let strategies = match planned {
        true => {
            let stages = tracks.iter().map(Vec::len).max().unwrap_or(1);
            let at = |r: usize, k: usize| tracks[r][k.min(tracks[r].len() - 1)];
            vec![Strategy {
                losses,
                cells: (0..stages).map(|k| (0..n).map(|r| at(r, k)).collect()).collect(),
            }]
        }
        false => Vec::new(),
    };
    let free = match &roadmaps {
        Some(maps) if goal_sets.iter().any(Option::is_some) || free::is_lattice(maps, &meta) => {
            Some(free::FreeMotion {
                workspace: None,
                goal_regions: Vec::new(),
                goal_sets: goal_sets
                    .into_iter()
                    .zip(maps)
                    .map(|(set, map)| set.unwrap_or_else(|| vec![map.goal]))
                    .collect(),
            })
        }
        _ => None,
    };
    Ok(Scene {
        chosen: (!strategies.is_empty()).then_some(0),
        strategies,
        meta,
        roadmaps,
        poses,
        choice: Choice::Weights(weights),
        source: file,
        free,
        space: None,
    })
}
