//! The cost-to-go figure (the paper's Fig. 15 in spirit), for two robots:
//! one robot is held at a cell (`--fix ROBOT=CELL`; default robot 0 at its
//! start cell) and every cell of the other is drawn where it lies in the
//! workspace, coloured by the cost of that joint state: Σ βᵢ·Lᵢ of the
//! minimal strategy the weights select there ([`select::select`], the
//! executors' rule), i.e. the smallest weighted sum over M(state). Joint
//! states where the bodies overlap, and clear ones from which no plan takes
//! both robots home, are drawn apart from the colour scale.
//!
//! It reads only [`select::select`], [`TableView::entry_index`] and
//! [`TableView::losses`], so every table that answers those (Pareto tables,
//! and weighted navigation-function tables) draws the same way.
//!
//! Groups in the SVG: `workspace` (the metres-to-pixels map of
//! [`super::workspace`]); in free motion the `free-motion` group of
//! [`super::free`] with the coloured robot's goal region (no lattice), else
//! `graph` (the coloured robot's path or roadmap edges, one
//! `polyline` each); `cost-to-go` (`data-robot`: the coloured robot,
//! `data-fixed-robot`, `data-fixed-cell`, `data-weights`, `data-min`,
//! `data-max`: the smallest and largest cost drawn, `data-cells`) holding
//! one `cell` group per cell of the coloured robot in cell order
//! (`data-cell`, `data-state`: the joint state's index, `data-status`:
//! `cost`, `collides` or `no-strategy`; with `cost` also `data-cost`,
//! `data-losses` and `data-entry`, the entry of M(state) selected), each one
//! `rect` centred on the cell; in free motion the coloured robot's
//! `goal-set` (as in [`super::free`], drawn over the cells); `fixed` (`data-robot`, `data-cell`: the held
//! robot's body, filled); `start` (the coloured robot's start cell); and
//! `legend` with `scale` (`data-min`, `data-max`: one `rect` per colour
//! step, lowest cost at the bottom).

use plotters::prelude::*;

use super::free::{self, World};
use super::svg::{render, Groups};
use super::workspace::{outline, Frame};
use super::{draw_err, list, robot_colour, Choice, PlotError, Scene};
use crate::model::geometry::{self, Pose};
use crate::model::pareto::weighted;
use crate::table::select;
use crate::table::{ShapeMeta, TableView};

const TITLE_H: u32 = 44;
const LEGEND_W: u32 = 300;
/// Colour steps in the legend's scale.
const SCALE_STEPS: usize = 48;
/// A cell whose joint state overlaps.
const COLLIDES: RGBColor = RGBColor(200, 200, 200);
/// Outline of a cell with no strategy (its fill is white).
const NO_PLAN: RGBColor = RGBColor(120, 120, 120);

/// Which robot is held, and where.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct Fix {
    /// The held robot.
    pub robot: usize,
    /// Its cell.
    pub cell: u32,
}

/// What one cell of the coloured robot holds.
#[derive(Clone, Debug, PartialEq)]
pub(crate) enum CellCost {
    /// Σ βᵢ·Lᵢ of the entry the weights select, with that entry and its losses.
    Cost {
        /// Entry of M(state).
        entry: u64,
        /// Its loss vector.
        losses: Vec<u32>,
        /// Σ βᵢ·Lᵢ.
        cost: f64,
    },
    /// The two bodies overlap there.
    Collides,
    /// Clear, but no collision-free plan takes both robots home from there.
    NoStrategy,
}

/// The cost of every cell of one robot with the other held.
#[derive(Clone, Debug)]
pub(crate) struct CostToGo {
    /// Where the other robot is held.
    pub fix: Fix,
    /// The coloured robot.
    pub robot: usize,
    /// The weights β.
    pub weights: Vec<f64>,
    /// Joint state index and cost of each of its cells, in cell order.
    pub cells: Vec<(u64, CellCost)>,
}

impl CostToGo {
    /// The smallest and largest cost (none when no cell has one).
    fn range(&self) -> Option<(f64, f64)> {
        self.cells
            .iter()
            .filter_map(|(_, c)| match c {
                CellCost::Cost { cost, .. } => Some(*cost),
                _ => None,
            })
            .fold(None, |r, c| match r {
                None => Some((c, c)),
                Some((lo, hi)) => Some((f64::min(lo, c), f64::max(hi, c))),
            })
    }
}

/// Refuses scenes of other than two robots, naming them.
pub(crate) fn check_robots(scene: &Scene) -> Result<(), PlotError> {
    let n = scene.robots();
    if n == 2 {
        return Ok(());
    }
    let names: Vec<&str> = scene.meta.robots.iter().map(|r| r.name.as_str()).collect();
    Err(PlotError::Unsupported {
        file: scene.source.clone(),
        what: format!(
            "the cost-to-go figure is drawn for two robots (one held, one coloured); {} has {n} ({})",
            scene.meta.scenario,
            names.join(", ")
        ),
    })
}

/// Parses `--fix ROBOT=CELL`: a robot's name or number, and a cell number
/// or (roadmaps, free motion) a node name such as `3,2`. `None`: robot 0 at
/// its start cell.
pub(crate) fn parse_fix(text: Option<&str>, scene: &Scene) -> Result<Fix, PlotError> {
    let Some(text) = text else {
        return Ok(Fix {
            robot: 0,
            cell: scene.start_cell(0),
        });
    };
    let bad = |what: String| PlotError::Flag {
        flag: format!("--fix {text}"),
        what,
    };
    let robots = &scene.meta.robots;
    let Some((r, c)) = text.split_once('=') else {
        return Err(bad(format!(
            "give ROBOT=CELL (a robot's name or number, then a cell number), e.g. --fix {}=0",
            robots[0].name
        )));
    };
    let (r, c) = (r.trim(), c.trim());
    let robot = robots
        .iter()
        .position(|x| x.name == r)
        .or_else(|| r.parse::<usize>().ok().filter(|&i| i < robots.len()))
        .ok_or_else(|| {
            let known: Vec<String> = robots
                .iter()
                .enumerate()
                .map(|(i, x)| format!("{i} ({})", x.name))
                .collect();
            bad(format!("no robot {r:?}; the robots are {}", known.join(", ")))
        })?;
    let (name, cells) = (&robots[robot].name, robots[robot].cells);
    let nodes = scene.roadmaps.as_ref().map(|g| &g[robot].nodes);
    let cell = match c.parse::<u32>() {
        Ok(cell) if cell < cells => cell,
        Ok(cell) => {
            return Err(bad(format!(
                "robot {name} has cells 0 to {}, got {cell}",
                cells - 1
            )))
        }
        Err(_) => match nodes.and_then(|n| n.iter().position(|x| x == c)) {
            Some(cell) => cell as u32,
            None => {
                return Err(bad(format!(
                    "robot {name} has no cell {c:?}: give a cell number, 0 to {}{}",
                    cells - 1,
                    if nodes.is_some() { ", or a node name" } else { "" }
                )))
            }
        },
    };
    Ok(Fix { robot, cell })
}

/// The cost of every cell of the robot that is not held, with the weights
/// the scene's choice names (`--weights`, or the table's defaults).
pub(crate) fn compute(view: &TableView<'_>, scene: &Scene, fix: Fix) -> Result<CostToGo, PlotError> {
    let weights = match &scene.choice {
        Choice::Weights(w) => w.clone(),
        Choice::Strategy(_) => scene.meta.weights.clone(),
    };
    let robot = 1 - fix.robot;
    let lookup = |error| PlotError::Lookup {
        file: scene.source.clone(),
        error,
    };
    let shape = |i: usize| {
        let r = &scene.meta.robots[i];
        r.shape.shape().map_err(|error| PlotError::Shape {
            file: scene.source.clone(),
            robot: r.name.clone(),
            error: error.into(),
        })
    };
    let (held_shape, shape) = (shape(fix.robot)?, shape(robot)?);
    let pose = |i: usize, c: u32| {
        let [x, y, theta] = scene.poses[i][c as usize];
        Pose { x, y, theta }
    };
    let held = pose(fix.robot, fix.cell);
    let mut cells = Vec::with_capacity(scene.meta.robots[robot].cells as usize);
    let mut joint = [0u32; 2];
    joint[fix.robot] = fix.cell;
    for c in 0..scene.meta.robots[robot].cells {
        joint[robot] = c;
        let state = view.state_index(&joint).map_err(lookup)?;
        let cost = match select::select(view, state, &weights).map_err(lookup)? {
            Some(entry) => {
                let losses = view.losses(view.entry_index(state, entry).map_err(lookup)?);
                let cost = weighted(&losses, &weights);
                CellCost::Cost { entry, losses, cost }
            }
            None if !geometry::static_clear(&held_shape, &held, &shape, &pose(robot, c)) => {
                CellCost::Collides
            }
            None => CellCost::NoStrategy,
        };
        cells.push((state, cost));
    }
    Ok(CostToGo {
        fix,
        robot,
        weights,
        cells,
    })
}

/// Viridis: dark blue-violet (0) through green to yellow (1).
fn colour(t: f64) -> RGBColor {
    const STOPS: [(u8, u8, u8); 9] = [
        (68, 1, 84),
        (71, 44, 122),
        (59, 81, 139),
        (44, 113, 142),
        (33, 144, 141),
        (39, 173, 129),
        (92, 200, 99),
        (170, 220, 50),
        (253, 231, 37),
    ];
    let t = if t.is_finite() { t.clamp(0.0, 1.0) } else { 0.0 };
    let x = t * (STOPS.len() - 1) as f64;
    let k = (x.floor() as usize).min(STOPS.len() - 2);
    let u = x - k as f64;
    let mix = |a: u8, b: u8| (a as f64 + (b as f64 - a as f64) * u).round() as u8;
    let (a, b) = (STOPS[k], STOPS[k + 1]);
    RGBColor(mix(a.0, b.0), mix(a.1, b.1), mix(a.2, b.2))
}

/// Where `cost` falls on the scale from `lo` to `hi`.
fn position(cost: f64, lo: f64, hi: f64) -> f64 {
    if hi > lo {
        (cost - lo) / (hi - lo)
    } else {
        0.0
    }
}

/// `1.5` or `12`, without trailing zeros.
fn short(x: f64) -> String {
    let s = format!("{x:.3}");
    s.trim_end_matches('0').trim_end_matches('.').to_string()
}

/// Draws the cost-to-go figure of a two-robot scene.
pub(crate) fn svg(scene: &Scene, costs: &CostToGo) -> Result<String, PlotError> {
    let frame = Frame::of(scene);
    let (chart_w, chart_h) = frame.chart_size();
    let size = (chart_w + LEGEND_W, TITLE_H + chart_h.max(480));
    let (robot, fix) = (costs.robot, costs.fix);
    let meta = &scene.meta;
    let range = costs.range();
    let (lo, hi) = range.unwrap_or((0.0, 0.0));
    let fixed_name = &meta.robots[fix.robot].name;
    let name = &meta.robots[robot].name;
    render(size, |root, groups| {
        let mut data = super::figure_data(scene, "cost-to-go");
        data.push((
            "weights",
            costs
                .weights
                .iter()
                .map(|w| w.to_string())
                .collect::<Vec<_>>()
                .join(","),
        ));
        groups.open(root, "paracord-figure", &data)?;
        let (head, body) = root.split_vertically(TITLE_H);
        head.draw(&Text::new(
            format!(
                "{}: cost-to-go of {name} with {fixed_name} held at cell {}, weights {}",
                meta.scenario,
                fix.cell,
                list(&costs.weights)
            ),
            (12, 12),
            ("sans-serif", 17).into_font(),
        ))
        .map_err(draw_err("title"))?;
        let (left, right) = body.split_horizontally(chart_w);
        let mut chart = frame.chart(root, &left, groups)?;
        match &scene.free {
            Some(f) => {
                let parts = free::Parts {
                    lattices: false,
                    goals_of: Some(robot),
                    goal_sets: false,
                };
                free::draw_background(root, &mut chart, groups, scene, f, frame.scale, parts)?;
            }
            None => graph(root, &mut chart, groups, scene, robot)?,
        }
        let e = draw_err("cost-to-go cells");
        groups.open(
            root,
            "cost-to-go",
            &[
                ("robot", robot.to_string()),
                ("fixed-robot", fix.robot.to_string()),
                ("fixed-cell", fix.cell.to_string()),
                (
                    "weights",
                    costs
                        .weights
                        .iter()
                        .map(|w| w.to_string())
                        .collect::<Vec<_>>()
                        .join(","),
                ),
                ("min", range.map(|r| r.0.to_string()).unwrap_or_default()),
                ("max", range.map(|r| r.1.to_string()).unwrap_or_default()),
                ("cells", costs.cells.len().to_string()),
            ],
        )?;
        let half = 0.4 * meta.robots[robot].speed * meta.dt;
        for (c, (state, cost)) in costs.cells.iter().enumerate() {
            let mut data = vec![("cell", c.to_string()), ("state", state.to_string())];
            let style = match cost {
                CellCost::Cost { entry, losses, cost } => {
                    data.push(("status", "cost".to_string()));
                    data.push(("cost", cost.to_string()));
                    data.push((
                        "losses",
                        losses.iter().map(|l| l.to_string()).collect::<Vec<_>>().join(","),
                    ));
                    data.push(("entry", entry.to_string()));
                    colour(position(*cost, lo, hi)).filled()
                }
                CellCost::Collides => {
                    data.push(("status", "collides".to_string()));
                    COLLIDES.filled()
                }
                CellCost::NoStrategy => {
                    data.push(("status", "no-strategy".to_string()));
                    NO_PLAN.stroke_width(1)
                }
            };
            groups.open(root, "cell", &data)?;
            let [x, y, _] = scene.poses[robot][c];
            chart
                .draw_series(std::iter::once(Rectangle::new(
                    [(x - half, y - half), (x + half, y + half)],
                    style,
                )))
                .map_err(&e)?;
            groups.close(root)?;
        }
        groups.close(root)?;
        if let Some(f) = &scene.free {
            free::draw_goal_set(root, &mut chart, groups, scene, f, robot)?;
        }
        let held = scene.poses[fix.robot][fix.cell as usize];
        groups.open(
            root,
            "fixed",
            &[("robot", fix.robot.to_string()), ("cell", fix.cell.to_string())],
        )?;
        let fill = robot_colour(fix.robot).mix(0.7).filled();
        let shape = &meta.robots[fix.robot].shape;
        match shape {
            ShapeMeta::Disc(radius) => chart
                .draw_series(std::iter::once(Circle::new(
                    (held[0], held[1]),
                    (radius * frame.scale).round() as u32,
                    fill,
                )))
                .map(|_| ()),
            ShapeMeta::Polygon(_) => chart
                .draw_series(std::iter::once(Polygon::new(outline(shape, held), fill)))
                .map(|_| ()),
        }
        .map_err(&e)?;
        chart
            .draw_series(std::iter::once(Text::new(
                fixed_name.clone(),
                (held[0], held[1]),
                ("sans-serif", 14).into_font(),
            )))
            .map_err(&e)?;
        groups.close(root)?;
        let start = scene.poses[robot][scene.start_cell(robot) as usize];
        groups.open(root, "start", &[("robot", robot.to_string())])?;
        chart
            .draw_series(std::iter::once(
                EmptyElement::at((start[0], start[1]))
                    + Circle::new((0, 0), 5, robot_colour(robot).stroke_width(2))
                    + Text::new(name.clone(), (8, -18), ("sans-serif", 14).into_font()),
            ))
            .map_err(&e)?;
        groups.close(root)?;
        groups.close(root)?;
        legend(root, &right, groups, scene, costs, range)?;
        groups.close(root)
    })
}

/// The coloured robot's path or roadmap edges, faint, when not in free motion.
fn graph<DB: DrawingBackend>(
    root: &DrawingArea<DB, plotters::coord::Shift>,
    chart: &mut World<'_, DB>,
    groups: &mut Groups,
    scene: &Scene,
    robot: usize,
) -> Result<(), PlotError> {
    let e = draw_err("graph");
    let style = robot_colour(robot).mix(0.35).stroke_width(1);
    groups.open(root, "graph", &[("robot", robot.to_string())])?;
    let lines: Vec<Vec<(f64, f64)>> = match &scene.roadmaps {
        Some(g) => g[robot]
            .edges
            .iter()
            .map(|e| e.iter().map(|p| (p[0], p[1])).collect())
            .collect(),
        None => vec![scene.meta.robots[robot]
            .path
            .iter()
            .map(|p| (p[0], p[1]))
            .collect()],
    };
    chart
        .draw_series(lines.into_iter().map(|l| PathElement::new(l, style)))
        .map_err(&e)?;
    groups.close(root)
}

fn legend<DB: DrawingBackend>(
    root: &DrawingArea<DB, plotters::coord::Shift>,
    area: &DrawingArea<DB, plotters::coord::Shift>,
    groups: &mut Groups,
    scene: &Scene,
    costs: &CostToGo,
    range: Option<(f64, f64)>,
) -> Result<(), PlotError> {
    let e = draw_err("legend");
    groups.open(root, "legend", &[])?;
    let font = ("sans-serif", 14).into_font();
    let small = ("sans-serif", 12).into_font();
    let meta = &scene.meta;
    let (name, fixed) = (&meta.robots[costs.robot].name, &meta.robots[costs.fix.robot].name);
    let mut y = 20;
    area.draw(&Text::new(
        format!("cost of {name}'s cells: Σ βi·Li"),
        (10, y),
        font.clone(),
    ))
    .map_err(&e)?;
    y += 26;
    let (top, height) = (y, 240);
    match range {
        Some((lo, hi)) => {
            groups.open(root, "scale", &[("min", lo.to_string()), ("max", hi.to_string())])?;
            let step = height as f64 / SCALE_STEPS as f64;
            for k in 0..SCALE_STEPS {
                let t = k as f64 / (SCALE_STEPS - 1) as f64;
                let y1 = top + height - (k as f64 * step) as i32;
                let y0 = top + height - ((k + 1) as f64 * step).ceil() as i32;
                area.draw(&Rectangle::new([(12, y0), (40, y1)], colour(t).filled()))
                    .map_err(&e)?;
            }
            groups.close(root)?;
            for k in 0..=4 {
                let v = lo + (hi - lo) * k as f64 / 4.0;
                let ty = top + height - (height as f64 * k as f64 / 4.0) as i32 - 6;
                area.draw(&Text::new(short(v), (48, ty), small.clone()))
                    .map_err(&e)?;
            }
            y = top + height + 20;
        }
        None => {
            area.draw(&Text::new("no cell has a strategy", (10, y), small.clone()))
                .map_err(&e)?;
            y += 24;
        }
    }
    area.draw(&Rectangle::new([(12, y), (26, y + 14)], COLLIDES.filled()))
        .map_err(&e)?;
    area.draw(&Text::new("bodies overlap", (34, y), small.clone()))
        .map_err(&e)?;
    y += 20;
    area.draw(&Rectangle::new([(12, y), (26, y + 14)], NO_PLAN.stroke_width(1)))
        .map_err(&e)?;
    area.draw(&Text::new("clear, but no strategy", (34, y), small.clone()))
        .map_err(&e)?;
    y += 26;
    let count = |want: fn(&CellCost) -> bool| costs.cells.iter().filter(|(_, c)| want(c)).count();
    let lines = [
        format!("{fixed} held at cell {} (filled body);", costs.fix.cell),
        format!("each square: {name} at that cell, coloured by"),
        format!("the strategy weights {} select there", list(&costs.weights)),
        format!(
            "{} cells: {} with a cost, {} overlap, {} none",
            costs.cells.len(),
            count(|c| matches!(c, CellCost::Cost { .. })),
            count(|c| matches!(c, CellCost::Collides)),
            count(|c| matches!(c, CellCost::NoStrategy)),
        ),
    ];
    for l in lines {
        area.draw(&Text::new(l, (10, y), small.clone())).map_err(&e)?;
        y += 18;
    }
    if let Some(f) = &scene.free {
        for l in free::legend_lines(scene, f, false) {
            area.draw(&Text::new(l, (10, y), small.clone())).map_err(&e)?;
            y += 18;
        }
    }
    groups.close(root)
}
