//! Timing diagrams (the paper's Fig. 8): one panel per minimal strategy from
//! the start, one row per robot, one column per stage. A stage in which the
//! robot moves (changes cell: advances on a fixed path, takes a step along
//! an edge on a roadmap) is a filled cell, a stage in which it waits (halts
//! before reaching its goal) an outlined one; a stage that costs it nothing
//! (at its goal, staying) is blank, so a row holds as many cells as the
//! robot's loss ([`super::Strategy::costs`]).
//!
//! Groups in the SVG: `timing` (`data-strategy`, `data-losses`,
//! `data-chosen`, one per panel, with `data-world="0,stages,0,robots"` and
//! `data-px` mapping stages to pixels as in the other figures: stage k's
//! cell spans x from k − 1 to k), inside it `row` (`data-robot`), whose
//! `rect`s are the robot's costly stages in order: `fill="none"` for a wait,
//! the robot's colour for a move; and `legend`.

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use super::svg::{render, Groups};
use super::{draw_err, list, robot_colour, PlotError, Scene};

/// Pixels per stage column, at most.
const MAX_CELL_W: u32 = 28;
/// Pixels per stage column, at least.
const MIN_CELL_W: u32 = 6;

/// Draws the timing diagrams of every minimal strategy of a scene.
pub(crate) fn svg(scene: &Scene) -> Result<String, PlotError> {
    if scene.strategies.is_empty() {
        return Err(PlotError::NoPlan {
            scenario: scene.meta.scenario.clone(),
            what: "timing diagram to draw",
        });
    }
    let n = scene.robots();
    let stages = scene
        .strategies
        .iter()
        .map(|s| s.stages())
        .max()
        .unwrap_or(1)
        .max(1);
    let cell_w = (900 / stages as u32).clamp(MIN_CELL_W, MAX_CELL_W);
    let label_w = 110;
    let width = label_w + stages as u32 * cell_w + 90;
    let panel_h = 64 + 26 * n as u32;
    let head_h = 70;
    let height = head_h + panel_h * scene.strategies.len() as u32;
    render((width.max(520), height), |root, groups| {
        groups.open(root, "paracord-figure", &super::figure_data(scene, "timing"))?;
        let (head, body) = root.split_vertically(head_h);
        header(root, &head, groups, scene)?;
        let panels = body.split_evenly((scene.strategies.len(), 1));
        for (k, panel) in panels.iter().enumerate() {
            draw_panel(root, panel, groups, scene, k, stages, label_w)?;
        }
        groups.close(root)
    })
}

fn header<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    area: &DrawingArea<DB, Shift>,
    groups: &mut Groups,
    scene: &Scene,
) -> Result<(), PlotError> {
    let e = draw_err("timing legend");
    area.draw(&Text::new(
        format!(
            "{}: who moves and who waits, {} minimal strategies from the start (dt {} s)",
            scene.meta.scenario,
            scene.strategies.len(),
            scene.meta.dt
        ),
        (12, 8),
        ("sans-serif", 17).into_font(),
    ))
    .map_err(&e)?;
    groups.open(root, "legend", &[])?;
    let font = ("sans-serif", 13).into_font();
    let c = RGBColor(90, 90, 90);
    area.draw(&Rectangle::new([(14, 38), (34, 56)], c.filled()))
        .map_err(&e)?;
    area.draw(&Text::new("moving", (40, 40), font.clone()))
        .map_err(&e)?;
    area.draw(&Rectangle::new([(114, 38), (134, 56)], c.stroke_width(1)))
        .map_err(&e)?;
    area.draw(&Text::new(
        "waiting (held before its goal)",
        (140, 40),
        font.clone(),
    ))
    .map_err(&e)?;
    area.draw(&Text::new(
        "blank: at its goal; L = loss in stages",
        (370, 40),
        font,
    ))
    .map_err(&e)?;
    groups.close(root)
}

fn draw_panel<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    area: &DrawingArea<DB, Shift>,
    groups: &mut Groups,
    scene: &Scene,
    k: usize,
    stages: usize,
    label_w: u32,
) -> Result<(), PlotError> {
    let s = &scene.strategies[k];
    let n = scene.robots();
    let chosen = scene.chosen == Some(k);
    let caption = format!(
        "strategy {k}: losses {}{}",
        list(&s.losses),
        if chosen { "  (chosen)" } else { "" }
    );
    let mut chart = ChartBuilder::on(area)
        .caption(caption, ("sans-serif", 15))
        .margin_left(8)
        .margin_right(80)
        .margin_top(4)
        .margin_bottom(4)
        .x_label_area_size(24)
        .y_label_area_size(label_w - 8)
        .build_cartesian_2d(0.0..stages as f64, 0.0..n as f64)
        .map_err(draw_err("timing panel"))?;
    chart
        .configure_mesh()
        .disable_y_mesh()
        .disable_y_axis()
        .x_labels(stages.min(20))
        .x_label_formatter(&|v| format!("{v:.0}"))
        .light_line_style(TRANSPARENT)
        .bold_line_style(BLACK.mix(0.08))
        .label_style(("sans-serif", 11))
        .draw()
        .map_err(draw_err("timing axes"))?;
    let losses: Vec<String> = s.losses.iter().map(|l| l.to_string()).collect();
    let (lo, hi) = ((0.0, 0.0), (stages as f64, n as f64));
    let (a, b) = (chart.backend_coord(&lo), chart.backend_coord(&hi));
    groups.open(
        root,
        "timing",
        &[
            ("strategy", k.to_string()),
            ("losses", losses.join(",")),
            ("stages", s.stages().to_string()),
            ("chosen", chosen.to_string()),
            ("world", format!("{},{},{},{}", lo.0, hi.0, lo.1, hi.1)),
            ("px", format!("{},{},{},{}", a.0, b.0, a.1, b.1)),
        ],
    )?;
    let e = draw_err("timing cells");
    for i in 0..n {
        let colour = robot_colour(i);
        let y0 = (n - 1 - i) as f64;
        let name = &scene.meta.robots[i].name;
        let label_at = chart.backend_coord(&(0.0, y0 + 0.5));
        root.draw(&Text::new(
            name.clone(),
            (label_at.0 - 8, label_at.1),
            TextStyle::from(("sans-serif", 13).into_font()).pos(Pos::new(HPos::Right, VPos::Center)),
        ))
        .map_err(&e)?;
        groups.open(root, "row", &[("robot", i.to_string()), ("name", name.clone())])?;
        let goal = scene.goal_cell(i);
        let costly: Vec<usize> = (1..=s.stages())
            .filter(|&st| s.costs(i, st, goal, scene.meta.loss))
            .collect();
        let cells = costly.iter().map(|&st| {
            let corners = [(st as f64 - 0.92, y0 + 0.18), (st as f64 - 0.08, y0 + 0.82)];
            if s.moves(i, st) {
                Rectangle::new(corners, colour.filled())
            } else {
                Rectangle::new(corners, colour.stroke_width(1))
            }
        });
        chart.draw_series(cells).map_err(&e)?;
        groups.close(root)?;
        let last = costly.last().copied().unwrap_or(0);
        let end = chart.backend_coord(&(last as f64, y0 + 0.5));
        root.draw(&Text::new(
            format!("L={}", s.losses[i]),
            (end.0 + 4, end.1),
            TextStyle::from(("sans-serif", 11).into_font()).pos(Pos::new(HPos::Left, VPos::Center)),
        ))
        .map_err(&e)?;
    }
    groups.close(root)
}
