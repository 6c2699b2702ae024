//! The workspace figure: every robot's path (or roadmap), start and goal,
//! its body drawn to scale (equal metres per pixel on both axes) at every
//! stage boundary of the chosen strategy as a trail that fades into the
//! past, and the body filled where the strategy ends.
//!
//! Groups in the SVG: `workspace` (`data-world="xmin,xmax,ymin,ymax"` and
//! `data-px="x(xmin),x(xmax),y(ymin),y(ymax)"`, the linear map from metres to
//! pixels); on roadmaps, inside it first one `roadmap` per distinct roadmap
//! (`data-robots="0,2"`: the robots on it; `data-edges`, `data-nodes`),
//! holding one `edge` group per edge (`data-edge`, `data-from`, `data-to`:
//! one `polyline` through its waypoints) and `nodes` (one `circle` per node,
//! in node order, and their names); in free motion instead the
//! `free-motion` group of [`super::free`] (bounds, obstacles, the lattices
//! drawn faint, goal regions, goal sets); then one `robot` per robot
//! (`data-robot`), holding `path` (fixed paths: the path's polyline) or
//! `route` (roadmaps and free motion: the chosen strategy's way along the
//! edges or lattice steps, one `polyline`), `start`, `goal` (the designated
//! goal cell), `trail` (one outline per stage boundary, in
//! order: a `circle` for a disc, a closed `polyline` for a polygon) and
//! `body`; and `legend`.

use plotters::coord::Shift;
use plotters::prelude::*;

use std::ops::Range;

use super::free::{self, World};
use super::svg::{render, Groups};
use super::{draw_err, list, roadmap, robot_colour, PlotError, Scene};
use crate::table::ShapeMeta;

/// Node names are written beside the nodes of a roadmap of at most this many nodes.
const MAX_NODE_LABELS: usize = 60;
/// Colour of a roadmap several robots share.
pub(crate) const SHARED: RGBColor = RGBColor(120, 120, 120);

/// Pixels for the longer side of the world.
const WORLD_PX: f64 = 720.0;
const MARGIN: u32 = 16;
const X_LABELS: u32 = 44;
const Y_LABELS: u32 = 56;
const TITLE_H: u32 = 44;
const LEGEND_W: u32 = 300;

/// How far a body reaches from its reference point.
fn reach(shape: &ShapeMeta) -> f64 {
    match shape {
        ShapeMeta::Disc(r) => *r,
        ShapeMeta::Polygon(v) => v.iter().map(|p| p[0].hypot(p[1])).fold(0.0, f64::max),
    }
}

/// A body's outline at pose `[x, y, theta]`, in metres.
pub(crate) fn outline(shape: &ShapeMeta, pose: [f64; 3]) -> Vec<(f64, f64)> {
    let [x, y, t] = pose;
    let (sin, cos) = t.sin_cos();
    match shape {
        ShapeMeta::Disc(r) => (0..48)
            .map(|k| {
                let a = k as f64 * std::f64::consts::TAU / 48.0;
                (x + r * a.cos(), y + r * a.sin())
            })
            .collect(),
        ShapeMeta::Polygon(v) => v
            .iter()
            .map(|p| (x + cos * p[0] - sin * p[1], y + sin * p[0] + cos * p[1]))
            .collect(),
    }
}

/// The world a workspace figure shows, and the pixels it takes: the ranges
/// of metres on both axes (widened to the plot's aspect, so a metre is as
/// many pixels across as up) and the plot's size.
pub(crate) struct Frame {
    /// Metres along x.
    pub xr: Range<f64>,
    /// Metres along y.
    pub yr: Range<f64>,
    /// Plot width and height in pixels.
    pub px: (u32, u32),
    /// Pixels per metre.
    pub scale: f64,
}

impl Frame {
    /// The frame holding every path, roadmap, cell and (free motion) the
    /// workspace's bounds of a scene, padded by the largest body.
    pub(crate) fn of(scene: &Scene) -> Frame {
        let robots = &scene.meta.robots;
        let pad = robots.iter().map(|r| reach(&r.shape)).fold(0.0, f64::max) + 0.3;
        let (mut x0, mut x1, mut y0, mut y1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
        let mut grow = |x: f64, y: f64| {
            x0 = x0.min(x);
            x1 = x1.max(x);
            y0 = y0.min(y);
            y1 = y1.max(y);
        };
        for p in robots.iter().flat_map(|r| &r.path) {
            grow(p[0], p[1]);
        }
        for g in scene.roadmaps.as_deref().unwrap_or(&[]) {
            g.node_at.iter().for_each(|p| grow(p[0], p[1]));
            g.edges.iter().flatten().for_each(|p| grow(p[0], p[1]));
        }
        for p in scene.poses.iter().flatten() {
            grow(p[0], p[1]);
        }
        if let Some(ws) = scene.free.as_ref().and_then(|f| f.workspace.as_ref()) {
            ws.bounds.iter().for_each(|p| grow(p[0], p[1]));
        }
        let (w, h) = (x1 - x0 + 2.0 * pad, y1 - y0 + 2.0 * pad);
        let scale = WORLD_PX / w.max(h);
        let (pw, ph) = (
            (w * scale).round().max(200.0) as u32,
            (h * scale).round().max(200.0) as u32,
        );
        let (cx, cy) = ((x0 + x1) / 2.0, (y0 + y1) / 2.0);
        let scale = (pw as f64 / w).min(ph as f64 / h);
        let (hw, hh) = (pw as f64 / scale / 2.0, ph as f64 / scale / 2.0);
        Frame {
            xr: cx - hw..cx + hw,
            yr: cy - hh..cy + hh,
            px: (pw, ph),
            scale,
        }
    }

    /// Width and height of the chart (plot, margins and axis labels).
    pub(crate) fn chart_size(&self) -> (u32, u32) {
        (
            self.px.0 + 2 * MARGIN + Y_LABELS,
            self.px.1 + 2 * MARGIN + X_LABELS,
        )
    }

    /// The chart in metres on `area`, with its axes drawn, and the
    /// `workspace` group opened (`data-world`, `data-px`); the caller closes it.
    pub(crate) fn chart<'a, DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
        area: &'a DrawingArea<DB, Shift>,
        groups: &mut Groups,
    ) -> Result<World<'a, DB>, PlotError> {
        let (xr, yr) = (self.xr.clone(), self.yr.clone());
        let mut chart = ChartBuilder::on(area)
            .margin(MARGIN)
            .x_label_area_size(X_LABELS)
            .y_label_area_size(Y_LABELS)
            .build_cartesian_2d(xr.clone(), yr.clone())
            .map_err(draw_err("workspace"))?;
        chart
            .configure_mesh()
            .x_desc("x (m)")
            .y_desc("y (m)")
            .light_line_style(TRANSPARENT)
            .bold_line_style(BLACK.mix(0.07))
            .label_style(("sans-serif", 12))
            .axis_desc_style(("sans-serif", 14))
            .draw()
            .map_err(draw_err("workspace axes"))?;
        let a = chart.backend_coord(&(xr.start, yr.start));
        let b = chart.backend_coord(&(xr.end, yr.end));
        groups.open(
            root,
            "workspace",
            &[
                (
                    "world",
                    format!("{},{},{},{}", xr.start, xr.end, yr.start, yr.end),
                ),
                ("px", format!("{},{},{},{}", a.0, b.0, a.1, b.1)),
            ],
        )?;
        Ok(chart)
    }
}

/// Draws the workspace figure of a scene.
pub(crate) fn svg(scene: &Scene) -> Result<String, PlotError> {
    let robots = &scene.meta.robots;
    let maps = scene.roadmaps.as_deref().unwrap_or(&[]);
    let paths = maps
        .iter()
        .zip(robots)
        .map(|(g, r)| {
            roadmap::edge_paths(g).map_err(|error| PlotError::Shape {
                file: scene.source.clone(),
                robot: r.name.clone(),
                error: error.into(),
            })
        })
        .collect::<Result<Vec<_>, _>>()?;
    let frame = Frame::of(scene);
    let scale = frame.scale;
    let (chart_w, chart_h) = frame.chart_size();
    let legend_h = 210 + 22 * robots.len() as u32 + if scene.free.is_some() { 140 } else { 0 };
    let size = (chart_w + LEGEND_W, TITLE_H + chart_h.max(legend_h));
    render(size, |root, groups| {
        groups.open(root, "paracord-figure", &super::figure_data(scene, "workspace"))?;
        let (head, body) = root.split_vertically(TITLE_H);
        head.draw(&Text::new(
            format!("{}: workspace, {}", scene.meta.scenario, scene.choice_text()),
            (12, 12),
            ("sans-serif", 17).into_font(),
        ))
        .map_err(draw_err("title"))?;
        let (left, right) = body.split_horizontally(chart_w);
        let mut chart = frame.chart(root, &left, groups)?;
        if let Some(f) = &scene.free {
            let parts = free::Parts {
                lattices: true,
                goals_of: None,
                goal_sets: true,
            };
            free::draw_background(root, &mut chart, groups, scene, f, scale, parts)?;
        }
        // Free motion: the lattices are drawn above, not as roadmaps.
        let maps_drawn = if scene.free.is_some() { &[][..] } else { maps };
        let chosen = scene.chosen_strategy();
        for fleet in roadmap::shared(maps_drawn) {
            let g = &maps_drawn[fleet[0]];
            let colour = match fleet.as_slice() {
                [only] => robot_colour(*only).mix(0.45),
                _ => SHARED.mix(0.55),
            };
            let e = draw_err("roadmap");
            let on: Vec<String> = fleet.iter().map(|i| i.to_string()).collect();
            groups.open(
                root,
                "roadmap",
                &[
                    ("robots", on.join(",")),
                    ("edges", g.edges.len().to_string()),
                    ("nodes", g.nodes.len().to_string()),
                ],
            )?;
            let ends = roadmap::edge_ends(g);
            let name = |c: Option<u32>| {
                c.and_then(|c| g.nodes.get(c as usize))
                    .cloned()
                    .unwrap_or_default()
            };
            for (k, edge) in g.edges.iter().enumerate() {
                let (from, to) = ends[k];
                groups.open(
                    root,
                    "edge",
                    &[("edge", k.to_string()), ("from", name(from)), ("to", name(to))],
                )?;
                chart
                    .draw_series(std::iter::once(PathElement::new(
                        edge.iter().map(|p| (p[0], p[1])).collect::<Vec<_>>(),
                        colour.stroke_width(1),
                    )))
                    .map_err(&e)?;
                groups.close(root)?;
            }
            groups.open(root, "nodes", &[])?;
            chart
                .draw_series(
                    g.node_at
                        .iter()
                        .map(|p| Circle::new((p[0], p[1]), 3, colour.filled())),
                )
                .map_err(&e)?;
            if g.nodes.len() <= MAX_NODE_LABELS {
                chart
                    .draw_series(g.nodes.iter().zip(&g.node_at).map(|(n, p)| {
                        Text::new(
                            n.clone(),
                            (p[0], p[1]),
                            ("sans-serif", 10).into_font().color(&BLACK.mix(0.55)),
                        )
                    }))
                    .map_err(&e)?;
            }
            groups.close(root)?;
            groups.close(root)?;
        }
        for (i, r) in robots.iter().enumerate() {
            let colour = robot_colour(i);
            let e = draw_err("robot");
            groups.open(
                root,
                "robot",
                &[("robot", i.to_string()), ("name", r.name.clone())],
            )?;
            match (maps.get(i), chosen) {
                (None, _) => {
                    groups.open(root, "path", &[])?;
                    chart
                        .draw_series(std::iter::once(PathElement::new(
                            r.path.iter().map(|p| (p[0], p[1])).collect::<Vec<_>>(),
                            colour.mix(0.6).stroke_width(2),
                        )))
                        .map_err(&e)?;
                    groups.close(root)?;
                }
                (Some(g), Some(s)) => {
                    let strategy = scene.chosen.map(|k| k.to_string()).unwrap_or_default();
                    groups.open(root, "route", &[("strategy", strategy)])?;
                    chart
                        .draw_series(std::iter::once(PathElement::new(
                            roadmap::route(g, &paths[i], &scene.poses[i], s, i),
                            colour.mix(0.6).stroke_width(3),
                        )))
                        .map_err(&e)?;
                    groups.close(root)?;
                }
                (Some(_), None) => {}
            }
            let start = scene.poses[i][scene.start_cell(i) as usize];
            let goal = scene.poses[i][scene.goal_cell(i) as usize];
            groups.open(root, "start", &[])?;
            chart
                .draw_series(std::iter::once(
                    EmptyElement::at((start[0], start[1]))
                        + Circle::new((0, 0), 5, colour.filled())
                        + Text::new(r.name.clone(), (8, -18), ("sans-serif", 14).into_font()),
                ))
                .map_err(&e)?;
            groups.close(root)?;
            groups.open(root, "goal", &[])?;
            chart
                .draw_series(std::iter::once(
                    EmptyElement::at((goal[0], goal[1]))
                        + Rectangle::new([(-6, -6), (6, 6)], colour.stroke_width(2)),
                ))
                .map_err(&e)?;
            groups.close(root)?;
            let poses: Vec<[f64; 3]> = match chosen {
                Some(s) => s.cells.iter().map(|c| scene.poses[i][c[i] as usize]).collect(),
                None => Vec::new(),
            };
            let strategy = scene.chosen.map(|k| k.to_string()).unwrap_or_default();
            groups.open(
                root,
                "trail",
                &[("strategy", strategy), ("poses", poses.len().to_string())],
            )?;
            let last = poses.len().saturating_sub(1).max(1) as f64;
            for (k, p) in poses.iter().enumerate() {
                let style = colour.mix(0.12 + 0.88 * k as f64 / last).stroke_width(1);
                match &r.shape {
                    ShapeMeta::Disc(radius) => chart
                        .draw_series(std::iter::once(Circle::new(
                            (p[0], p[1]),
                            (radius * scale).round() as u32,
                            style,
                        )))
                        .map(|_| ()),
                    ShapeMeta::Polygon(_) => {
                        let mut ring = outline(&r.shape, *p);
                        ring.push(ring[0]);
                        chart
                            .draw_series(std::iter::once(PathElement::new(ring, style)))
                            .map(|_| ())
                    }
                }
                .map_err(&e)?;
            }
            groups.close(root)?;
            // The body where the strategy ends (or at the start without one).
            let end = poses.last().copied().unwrap_or(start);
            groups.open(root, "body", &[])?;
            let fill = colour.mix(0.35).filled();
            match &r.shape {
                ShapeMeta::Disc(radius) => chart
                    .draw_series(std::iter::once(Circle::new(
                        (end[0], end[1]),
                        (radius * scale).round() as u32,
                        fill,
                    )))
                    .map(|_| ()),
                ShapeMeta::Polygon(_) => chart
                    .draw_series(std::iter::once(Polygon::new(outline(&r.shape, end), fill)))
                    .map(|_| ()),
            }
            .map_err(&e)?;
            groups.close(root)?;
            groups.close(root)?;
        }
        groups.close(root)?;
        legend(root, &right, groups, scene)?;
        groups.close(root)
    })
}

fn legend<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    area: &DrawingArea<DB, Shift>,
    groups: &mut Groups,
    scene: &Scene,
) -> Result<(), PlotError> {
    let e = draw_err("legend");
    groups.open(root, "legend", &[])?;
    let font = ("sans-serif", 14).into_font();
    let small = ("sans-serif", 12).into_font();
    let mut y = 20;
    area.draw(&Text::new("robots", (10, y), font.clone()))
        .map_err(&e)?;
    y += 24;
    let chosen = scene.chosen_strategy();
    for (i, r) in scene.meta.robots.iter().enumerate() {
        area.draw(&Rectangle::new(
            [(10, y), (30, y + 14)],
            robot_colour(i).mix(0.6).filled(),
        ))
        .map_err(&e)?;
        let loss = chosen
            .map(|s| format!(", loss {}", s.losses[i]))
            .unwrap_or_default();
        area.draw(&Text::new(
            format!("{} ({} cells{loss})", r.name, r.cells),
            (38, y),
            font.clone(),
        ))
        .map_err(&e)?;
        y += 22;
    }
    y += 10;
    area.draw(&Circle::new((20, y + 7), 5, BLACK.filled()))
        .map_err(&e)?;
    area.draw(&Text::new("start", (38, y), small.clone()))
        .map_err(&e)?;
    y += 20;
    area.draw(&Rectangle::new(
        [(14, y + 1), (26, y + 13)],
        BLACK.stroke_width(2),
    ))
    .map_err(&e)?;
    area.draw(&Text::new("goal", (38, y), small.clone()))
        .map_err(&e)?;
    y += 24;
    let mut lines = match chosen {
        Some(s) => vec![
            format!("outlines: the body at each of the {} stage", s.stages() + 1),
            "boundaries, fainter the older; filled: where".to_string(),
            format!("the strategy ends. Losses {}", list(&s.losses)),
        ],
        None => vec!["no plan from the start: bodies at their starts".to_string()],
    };
    if let Some(f) = &scene.free {
        lines.extend(free::legend_lines(scene, f, true));
    } else if scene.is_roadmap() {
        lines.extend([
            "thin lines and dots: the roadmaps' edges".to_string(),
            "and nodes (grey: shared by several robots);".to_string(),
            "thick line: each robot's route in the strategy".to_string(),
        ]);
    }
    for l in lines {
        area.draw(&Text::new(l, (10, y), small.clone())).map_err(&e)?;
        y += 18;
    }
    groups.close(root)
}
