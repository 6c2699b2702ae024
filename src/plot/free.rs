//! Free motion in the figures (docs/reference.md, "Free motion"): the
//! workspace's bounds and obstacles, each robot's lattice drawn faint, the
//! goal regions and the goal sets of cells.
//!
//! A free-motion table is a roadmap table whose cell graphs are the
//! lattices, with the goal sets beside them; the workspace and the goal
//! regions are only in the scenario. So a scene is drawn as free motion
//! when its table has goal sets or its cell graphs are lattices
//! ([`is_lattice`], a test on the recorded names and places of the cells),
//! and the bounds, obstacles and goal regions are drawn when the scenario is
//! at hand: the input itself, or `--scenario FILE` beside a table (checked
//! against the table's scenario hash). From a table alone the figure says
//! that it has none (`data-workspace="none"` and a line in the legend).
//!
//! Groups in the SVG, inside `workspace`, before the robots: `free-motion`
//! (`data-workspace`: `scenario` or `none`), holding `bounds`
//! (`data-bounds="xmin,ymin,xmax,ymax"`: one `rect`), one `obstacle` per
//! obstacle (`data-obstacle`: its index, `data-vertices="x,y x,y .."`: one
//! filled `polygon`), one `lattice` per distinct lattice (`data-robots`,
//! `data-cells`, `data-steps`, `data-drawn`: `steps points`, `points` or
//! `none`, see [`MAX_DRAWN_STEPS`] and [`MAX_DRAWN_POINTS`]) holding `steps`
//! (one two-point `polyline` per step) and `points` (one `circle` per cell,
//! in cell order), and per robot a `goal-region` (`data-robot`,
//! `data-shape`: `disc` with `data-center="x,y"` and `data-radius`, a
//! `circle`; or `polygon` with `data-vertices`, a closed `polyline`) when the
//! scenario is known, and a `goal-set` (`data-robot`, `data-cells`: the goal
//! set ascending; one `rect` per cell, in that order, centred on the cell).

use std::path::Path;

use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;

use super::svg::Groups;
use super::{draw_err, roadmap, robot_colour, PlotError, Scene};
use crate::model::cells::RoadmapGeometry;
use crate::model::free::{self, GoalRegion, Workspace};
use crate::model::scenario::{self, GoalFile, ScenarioError, ScenarioFile};
use crate::table::TableMeta;

/// A lattice's steps are drawn when it has at most this many (each is one
/// `polyline` of about 110 bytes); above, only its points.
pub const MAX_DRAWN_STEPS: usize = 5_000;

/// A lattice's points are drawn when it has at most this many cells (each
/// is one `circle` of about 80 bytes); above, neither points nor steps.
pub const MAX_DRAWN_POINTS: usize = 20_000;

/// What a free-motion scene draws beyond the robots' cell graphs.
#[derive(Clone, Debug)]
pub struct FreeMotion {
    /// The workspace (bounds, obstacles), when the scenario is known.
    pub workspace: Option<Workspace>,
    /// Each robot's goal region, when the scenario is known (else empty).
    pub goal_regions: Vec<GoalRegion>,
    /// Each robot's goal set of cells, ascending (from the table).
    pub goal_sets: Vec<Vec<u32>>,
}

impl FreeMotion {
    /// Whether the workspace and goal regions are known.
    pub(crate) fn has_scenario(&self) -> bool {
        self.workspace.is_some()
    }
}

/// What a free-motion scenario file says that its table does not record.
#[derive(Clone, Debug)]
pub(crate) struct ScenarioExtras {
    /// Bounds and obstacles.
    pub workspace: Workspace,
    /// One goal region per robot, in file order.
    pub goal_regions: Vec<GoalRegion>,
    /// The scenario's hash, as tables record it.
    pub hash: u64,
}

/// Reads the workspace and goal regions of scenario `file`: `None` when it
/// is not a free-motion scenario. The file is validated as `build` does.
pub(crate) fn read_extras(file: &Path) -> Result<Option<ScenarioExtras>, ScenarioError> {
    let label = file.display().to_string();
    let text = std::fs::read_to_string(file).map_err(|error| ScenarioError::Read {
        file: label.clone(),
        error,
    })?;
    let sc = scenario::parse(&label, &text)?;
    // Valid, so it parses as a scenario file again.
    let raw: ScenarioFile = serde_json::from_str(&text).map_err(|e| ScenarioError::Parse {
        file: label.clone(),
        path: String::new(),
        message: e.to_string(),
    })?;
    let Some(ws) = &raw.workspace else {
        return Ok(None);
    };
    let mut problems = Vec::new();
    let workspace = free::check_workspace("workspace", ws, &mut problems);
    let mut goal_regions = Vec::new();
    for (i, r) in raw.robots.iter().enumerate() {
        if let Some(GoalFile::Region(g)) = &r.goal {
            if let Some(region) = free::check_goal(&format!("robots[{i}].goal"), g, &mut problems) {
                goal_regions.push(region);
            }
        }
    }
    match workspace {
        Some(workspace) if problems.is_empty() && goal_regions.len() == raw.robots.len() => {
            Ok(Some(ScenarioExtras {
                workspace,
                goal_regions,
                hash: sc.hash,
            }))
        }
        _ => Err(ScenarioError::Invalid {
            file: label,
            problems,
        }),
    }
}

/// Whether every cell graph is a free-motion lattice: one node per cell,
/// every edge one straight step, the robot's start named `0,0`, and every
/// node named `a,b` where the lattice puts point (a, b): at
/// `start + h * (a, b)` (`grid4`) or `start + h * (a + b / 2, b * sqrt(3) / 2)`
/// (`hex`), `h` the robot's speed times `dt`. (A roadmap drawn by hand on
/// integer coordinates has its robots start elsewhere than `0,0`.)
pub(crate) fn is_lattice(maps: &[RoadmapGeometry], meta: &TableMeta) -> bool {
    let lattice = |g: &RoadmapGeometry, h: f64, hex: bool| {
        let Some(origin) = g.node_at.get(g.start as usize) else {
            return false;
        };
        g.nodes.iter().zip(&g.node_at).all(|(n, at)| {
            let Some((a, b)) = n
                .split_once(',')
                .and_then(|(a, b)| Some((a.parse::<i64>().ok()? as f64, b.parse::<i64>().ok()? as f64)))
            else {
                return false;
            };
            let want = match hex {
                false => [origin[0] + h * a, origin[1] + h * b],
                true => [
                    origin[0] + h * (a + b / 2.0),
                    origin[1] + h * b * 3f64.sqrt() / 2.0,
                ],
            };
            (want[0] - at[0]).abs() <= 1e-6 * h.max(1.0) && (want[1] - at[1]).abs() <= 1e-6 * h.max(1.0)
        })
    };
    !maps.is_empty()
        && maps.len() == meta.robots.len()
        && maps.iter().zip(&meta.robots).all(|(g, r)| {
            let h = r.speed * meta.dt;
            g.nodes.len() as u32 == g.cells()
                && g.nodes.get(g.start as usize).is_some_and(|n| n == "0,0")
                && g.edges.iter().all(|e| e.len() == 2)
                && (lattice(g, h, false) || lattice(g, h, true))
        })
}

/// `x,y x,y ..`.
pub(crate) fn vertex_list(v: &[[f64; 2]]) -> String {
    v.iter()
        .map(|p| format!("{},{}", p[0], p[1]))
        .collect::<Vec<_>>()
        .join(" ")
}

/// The chart the workspace figures draw on: metres on both axes.
pub(crate) type World<'a, DB> = ChartContext<'a, DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

/// Which parts of the free-motion background a figure draws.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Parts {
    /// The lattices (faint).
    pub lattices: bool,
    /// Goal regions and goal sets of this robot only (`None`: every robot).
    pub goals_of: Option<usize>,
    /// The goal sets (a figure that covers the cells draws them later, with [`draw_goal_set`]).
    pub goal_sets: bool,
}

/// Draws the `free-motion` group: bounds, obstacles, lattices, goal regions
/// and goal sets; `scale` is pixels per metre.
pub(crate) fn draw_background<DB: DrawingBackend>(
    root: &DrawingArea<DB, plotters::coord::Shift>,
    chart: &mut World<'_, DB>,
    groups: &mut Groups,
    scene: &Scene,
    free: &FreeMotion,
    scale: f64,
    parts: Parts,
) -> Result<(), PlotError> {
    let e = draw_err("free-motion workspace");
    let source = if free.has_scenario() { "scenario" } else { "none" };
    groups.open(root, "free-motion", &[("workspace", source.to_string())])?;
    if let Some(ws) = &free.workspace {
        let [lo, hi] = ws.bounds;
        groups.open(
            root,
            "bounds",
            &[("bounds", format!("{},{},{},{}", lo[0], lo[1], hi[0], hi[1]))],
        )?;
        chart
            .draw_series(std::iter::once(Rectangle::new(
                [(lo[0], lo[1]), (hi[0], hi[1])],
                BLACK.stroke_width(2),
            )))
            .map_err(&e)?;
        groups.close(root)?;
        for (k, o) in ws.obstacles.iter().enumerate() {
            groups.open(
                root,
                "obstacle",
                &[
                    ("obstacle", k.to_string()),
                    ("vertices", vertex_list(&o.vertices)),
                ],
            )?;
            chart
                .draw_series(std::iter::once(Polygon::new(
                    o.vertices.iter().map(|p| (p[0], p[1])).collect::<Vec<_>>(),
                    RGBColor(90, 90, 90).mix(0.75).filled(),
                )))
                .map_err(&e)?;
            groups.close(root)?;
        }
    }
    let maps = scene.roadmaps.as_deref().unwrap_or(&[]);
    if parts.lattices {
        for fleet in roadmap::shared(maps) {
            let g = &maps[fleet[0]];
            let colour = match fleet.as_slice() {
                [only] => robot_colour(*only).mix(0.3),
                _ => super::workspace::SHARED.mix(0.3),
            };
            let (cells, steps) = (g.nodes.len(), g.edges.len());
            let (points_drawn, steps_drawn) = (
                cells <= MAX_DRAWN_POINTS,
                steps <= MAX_DRAWN_STEPS && cells <= MAX_DRAWN_POINTS,
            );
            let drawn = match (steps_drawn, points_drawn) {
                (true, _) => "steps points",
                (false, true) => "points",
                (false, false) => "none",
            };
            let on: Vec<String> = fleet.iter().map(|i| i.to_string()).collect();
            groups.open(
                root,
                "lattice",
                &[
                    ("robots", on.join(",")),
                    ("cells", cells.to_string()),
                    ("steps", steps.to_string()),
                    ("drawn", drawn.to_string()),
                ],
            )?;
            groups.open(root, "steps", &[])?;
            if steps_drawn {
                chart
                    .draw_series(g.edges.iter().map(|edge| {
                        PathElement::new(
                            edge.iter().map(|p| (p[0], p[1])).collect::<Vec<_>>(),
                            colour.stroke_width(1),
                        )
                    }))
                    .map_err(&e)?;
            }
            groups.close(root)?;
            groups.open(root, "points", &[])?;
            if points_drawn {
                chart
                    .draw_series(
                        g.node_at
                            .iter()
                            .map(|p| Circle::new((p[0], p[1]), 2, colour.filled())),
                    )
                    .map_err(&e)?;
            }
            groups.close(root)?;
            groups.close(root)?;
        }
    }
    for i in 0..scene.robots() {
        if parts.goals_of.is_some_and(|r| r != i) {
            continue;
        }
        let colour = robot_colour(i);
        if let Some(region) = free.goal_regions.get(i) {
            match region {
                GoalRegion::Disc { center, radius } => {
                    groups.open(
                        root,
                        "goal-region",
                        &[
                            ("robot", i.to_string()),
                            ("shape", "disc".to_string()),
                            ("center", format!("{},{}", center[0], center[1])),
                            ("radius", radius.to_string()),
                        ],
                    )?;
                    chart
                        .draw_series(std::iter::once(Circle::new(
                            (center[0], center[1]),
                            (radius * scale).round() as u32,
                            colour.mix(0.8).stroke_width(2),
                        )))
                        .map_err(&e)?;
                }
                GoalRegion::Polygon(v) => {
                    groups.open(
                        root,
                        "goal-region",
                        &[
                            ("robot", i.to_string()),
                            ("shape", "polygon".to_string()),
                            ("vertices", vertex_list(v)),
                        ],
                    )?;
                    let mut ring: Vec<(f64, f64)> = v.iter().map(|p| (p[0], p[1])).collect();
                    ring.push(ring[0]);
                    chart
                        .draw_series(std::iter::once(PathElement::new(
                            ring,
                            colour.mix(0.8).stroke_width(2),
                        )))
                        .map_err(&e)?;
                }
            }
            groups.close(root)?;
        }
        if parts.goal_sets {
            draw_goal_set(root, chart, groups, scene, free, i)?;
        }
    }
    groups.close(root)
}

/// Draws robot `i`'s `goal-set` group: one small square per cell of its goal set.
pub(crate) fn draw_goal_set<DB: DrawingBackend>(
    root: &DrawingArea<DB, plotters::coord::Shift>,
    chart: &mut World<'_, DB>,
    groups: &mut Groups,
    scene: &Scene,
    free: &FreeMotion,
    i: usize,
) -> Result<(), PlotError> {
    let colour = robot_colour(i);
    let set = free.goal_sets.get(i).map(Vec::as_slice).unwrap_or(&[]);
    let listed: Vec<String> = set.iter().map(|c| c.to_string()).collect();
    groups.open(
        root,
        "goal-set",
        &[("robot", i.to_string()), ("cells", listed.join(","))],
    )?;
    chart
        .draw_series(
            set.iter()
                .filter_map(|&c| scene.poses[i].get(c as usize))
                .map(|p| {
                    EmptyElement::at((p[0], p[1]))
                        + Rectangle::new([(-3, -3), (3, 3)], colour.mix(0.8).filled())
                }),
        )
        .map_err(draw_err("goal set"))?;
    groups.close(root)
}

/// The legend's lines about the free-motion background.
pub(crate) fn legend_lines(scene: &Scene, free: &FreeMotion, lattices: bool) -> Vec<String> {
    let mut lines = Vec::new();
    if free.has_scenario() {
        lines.push("black frame: the bounds; grey: obstacles;".to_string());
        lines.push("rings: goal regions, small squares: goal sets".to_string());
    } else {
        lines.push("from a table alone: no bounds, obstacles or".to_string());
        lines.push("goal regions (not in the table; give the".to_string());
        lines.push("scenario, or --scenario FILE); small squares:".to_string());
        lines.push("the goal sets".to_string());
    }
    if lattices {
        let maps = scene.roadmaps.as_deref().unwrap_or(&[]);
        let most = maps.iter().map(|g| g.nodes.len()).max().unwrap_or(0);
        lines.push(format!(
            "faint: each robot's lattice (steps up to {MAX_DRAWN_STEPS},"
        ));
        lines.push(format!(
            "points up to {MAX_DRAWN_POINTS} cells; largest: {most} cells)"
        ));
        lines.push("thick line: each robot's route in the strategy".to_string());
    }
    lines
}
