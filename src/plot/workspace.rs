//! The workspace figure: every robot's path, start and goal, its body drawn
//! to scale (equal metres per pixel on both axes) at every stage boundary of
//! the chosen strategy as a trail that fades into the past, and the body
//! filled where the strategy ends.
//!
//! Groups in the SVG: `workspace` (`data-world="xmin,xmax,ymin,ymax"` and
//! `data-px="x(xmin),x(xmax),y(ymin),y(ymax)"`, the linear map from metres to
//! pixels), inside it one `robot` per robot (`data-robot`), holding `path`,
//! `start`, `goal`, `trail` (one outline per stage boundary, in order: a
//! `circle` for a disc, a closed `polyline` for a polygon) and `body`; and
//! `legend`.

use plotters::coord::Shift;
use plotters::prelude::*;

use super::svg::{render, Groups};
use super::{draw_err, list, robot_colour, PlotError, Scene};
use crate::table::ShapeMeta;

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
pub fn outline(shape: &ShapeMeta, pose: [f64; 3]) -> Vec<(f64, f64)> {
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

/// Draws the workspace figure of a scene.
pub fn svg(scene: &Scene) -> Result<String, PlotError> {
    let robots = &scene.meta.robots;
    let pad = robots.iter().map(|r| reach(&r.shape)).fold(0.0, f64::max) + 0.3;
    let (mut x0, mut x1, mut y0, mut y1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
    for p in robots.iter().flat_map(|r| &r.path) {
        x0 = x0.min(p[0]);
        x1 = x1.max(p[0]);
        y0 = y0.min(p[1]);
        y1 = y1.max(p[1]);
    }
    let (w, h) = (x1 - x0 + 2.0 * pad, y1 - y0 + 2.0 * pad);
    let scale = WORLD_PX / w.max(h);
    let (pw, ph) = (
        (w * scale).round().max(200.0) as u32,
        (h * scale).round().max(200.0) as u32,
    );
    // Widen the ranges to exactly the plot's aspect, so a metre is as many
    // pixels across as up.
    let (cx, cy) = ((x0 + x1) / 2.0, (y0 + y1) / 2.0);
    let scale = (pw as f64 / w).min(ph as f64 / h);
    let (hw, hh) = (pw as f64 / scale / 2.0, ph as f64 / scale / 2.0);
    let (xr, yr) = (cx - hw..cx + hw, cy - hh..cy + hh);
    let chart_w = pw + 2 * MARGIN + Y_LABELS;
    let chart_h = ph + 2 * MARGIN + X_LABELS;
    let legend_h = 150 + 22 * robots.len() as u32;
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
        let mut chart = ChartBuilder::on(&left)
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
        let chosen = scene.chosen_strategy();
        for (i, r) in robots.iter().enumerate() {
            let colour = robot_colour(i);
            let e = draw_err("robot");
            groups.open(
                root,
                "robot",
                &[("robot", i.to_string()), ("name", r.name.clone())],
            )?;
            groups.open(root, "path", &[])?;
            chart
                .draw_series(std::iter::once(PathElement::new(
                    r.path.iter().map(|p| (p[0], p[1])).collect::<Vec<_>>(),
                    colour.mix(0.6).stroke_width(2),
                )))
                .map_err(&e)?;
            groups.close(root)?;
            let start = scene.poses[i][0];
            let goal = scene.poses[i][scene.last_cell(i) as usize];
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
    let lines = match chosen {
        Some(s) => vec![
            format!("outlines: the body at each of the {} stage", s.stages() + 1),
            "boundaries, fainter the older; filled: where".to_string(),
            format!("the strategy ends. Losses {}", list(&s.losses)),
        ],
        None => vec!["no plan from the start: bodies at their starts".to_string()],
    };
    for l in lines {
        area.draw(&Text::new(l, (10, y), small.clone())).map_err(&e)?;
        y += 18;
    }
    groups.close(root)
}
