//! The coordination-space figure (the paper's Fig. 5): the invalid set
//! shaded, every minimal strategy from the start drawn through it in its own
//! colour, and a legend of loss vectors.
//!
//! - 2 robots: the coordination rectangle (s₀, s₁).
//! - 3 robots: an isometric view of the cube with the three pairwise
//!   cylinders (each pair's 2-D invalid set extruded along the third axis).
//! - 4 or more: a grid of the N(N−1)/2 pairwise planes, each strategy drawn
//!   as its projection onto the pair's two cells.
//! - Roadmaps (any N ≥ 2: one plane, or a grid of the pairwise planes): a
//!   robot's cells form a graph, not a line, so each plane's axes are the
//!   cells the two robots visit in the chosen strategy, in order of first
//!   visit ([`Scene::axes`]: the route through its cell graph, the paper's
//!   "combination of edges"); the shading is where the two bodies standing
//!   at those cells overlap; the chosen strategy is drawn through it with
//!   one vertex per stage boundary, and another strategy only when all its
//!   cells lie on both axes. A caption (`<g class="caption">`) says so.
//!
//! Cell c of a robot is the point s = c; the invalid set is drawn as the
//! union of unit squares centred on the cells where the pair overlaps,
//! simplified to a few rectangles ([`simplify`]) rather than one per cell, so
//! a 3-robot table of 200 cells per robot stays a small SVG.
//!
//! Groups in the SVG: `pair` (`data-pair="i,j"`, one per plane, with
//! `data-world="x0,x1,y0,y1"` and `data-px="px(x0),px(x1),py(y0),py(y1)"`,
//! the linear map from cells to pixels; on roadmaps the map is from axis
//! positions, and `data-cells-i` / `data-cells-j` list the cell at each
//! position, `data-axes` says how they were chosen), `invalid`
//! (its rectangles), `cylinder` (3 robots), `strategy` (`data-strategy`,
//! `data-losses`, `data-chosen`; one polyline with one vertex per stage
//! boundary), `markers` (start and goal) and `legend`.

use plotters::coord::Shift;
use plotters::prelude::*;

use std::collections::HashMap;

use super::svg::{render, Groups};
use super::{draw_err, list, roadmap, strategy_colour, PairGrid, PlotError, Scene};

/// A pair's invalid set is drawn with at most this many rectangles; beyond
/// it, cells are grouped into blocks (a block is shaded when any of its cells
/// is invalid), doubling the block side until the rectangles fit.
pub const MAX_RECTS_PER_PAIR: usize = 4000;

const INVALID: RGBColor = RGBColor(110, 110, 120);
const CYLINDERS: [RGBColor; 3] = [
    RGBColor(90, 90, 160),
    RGBColor(90, 150, 90),
    RGBColor(160, 90, 90),
];
const LEGEND_W: u32 = 300;

/// A pair's invalid set as axis-aligned rectangles in coordination-space
/// coordinates (cell c of robot i spans s_i ∈ [c − ½, c + ½]).
#[derive(Clone, Debug, PartialEq)]
pub struct Simplified {
    /// `[x0, x1, y0, y1]`: s_i from x0 to x1, s_j from y0 to y1.
    pub rects: Vec<[f64; 4]>,
    /// The edges of the outline, `[(x0, y0), (x1, y1)]`, collinear runs merged.
    pub outline: Vec<[(f64, f64); 2]>,
    /// Side of the blocks cells were grouped into (1 = exact).
    pub block: usize,
    /// Invalid cells of the pair.
    pub invalid_cells: usize,
}

/// Merges each row's runs of invalid cells and stacks identical runs of
/// consecutive rows into one rectangle; coarsens to blocks while that still
/// needs more than [`MAX_RECTS_PER_PAIR`] rectangles.
pub fn simplify(grid: &PairGrid) -> Simplified {
    let invalid_cells = grid.invalid.iter().filter(|b| **b).count();
    let mut block = 1;
    loop {
        let rects = rects_at(grid, block);
        if rects.len() <= MAX_RECTS_PER_PAIR || block >= grid.rows.max(grid.cols) {
            let outline = outline_at(grid, block);
            return Simplified {
                rects,
                outline,
                block,
                invalid_cells,
            };
        }
        block *= 2;
    }
}

/// Whether block (a, b) of side `k` holds an invalid cell.
fn block_invalid(grid: &PairGrid, k: usize, a: usize, b: usize) -> bool {
    let (i1, j1) = (((a + 1) * k).min(grid.rows), ((b + 1) * k).min(grid.cols));
    (a * k..i1).any(|ci| (b * k..j1).any(|cj| grid.get(ci, cj)))
}

/// Coordinate of the edge before block `a` of side `k` on an axis of `n` cells.
fn edge(a: usize, k: usize, n: usize) -> f64 {
    (a * k).min(n) as f64 - 0.5
}

fn rects_at(grid: &PairGrid, k: usize) -> Vec<[f64; 4]> {
    let (na, nb) = (grid.rows.div_ceil(k), grid.cols.div_ceil(k));
    let mut rects: Vec<[f64; 4]> = Vec::new();
    // Runs of the previous row: (b0, b1, rect index).
    let mut prev: Vec<(usize, usize, usize)> = Vec::new();
    for a in 0..na {
        let mut cur = Vec::new();
        let mut b = 0;
        while b < nb {
            if !block_invalid(grid, k, a, b) {
                b += 1;
                continue;
            }
            let b0 = b;
            while b < nb && block_invalid(grid, k, a, b) {
                b += 1;
            }
            let b1 = b;
            let x1 = edge(a + 1, k, grid.rows);
            match prev.iter().find(|(p0, p1, _)| *p0 == b0 && *p1 == b1) {
                Some(&(_, _, r)) => {
                    rects[r][1] = x1;
                    cur.push((b0, b1, r));
                }
                None => {
                    rects.push([
                        edge(a, k, grid.rows),
                        x1,
                        edge(b0, k, grid.cols),
                        edge(b1, k, grid.cols),
                    ]);
                    cur.push((b0, b1, rects.len() - 1));
                }
            }
        }
        prev = cur;
    }
    rects
}

fn outline_at(grid: &PairGrid, k: usize) -> Vec<[(f64, f64); 2]> {
    let (na, nb) = (grid.rows.div_ceil(k), grid.cols.div_ceil(k));
    let inv = |a: isize, b: isize| {
        a >= 0
            && b >= 0
            && (a as usize) < na
            && (b as usize) < nb
            && block_invalid(grid, k, a as usize, b as usize)
    };
    let mut segs = Vec::new();
    // Edges x = const between blocks a-1 and a, merged along b.
    for a in 0..=na as isize {
        let x = edge(a as usize, k, grid.rows);
        let mut run: Option<usize> = None;
        for b in 0..=nb {
            let on = b < nb && inv(a - 1, b as isize) != inv(a, b as isize);
            match (on, run) {
                (true, None) => run = Some(b),
                (false, Some(b0)) => {
                    segs.push([(x, edge(b0, k, grid.cols)), (x, edge(b, k, grid.cols))]);
                    run = None;
                }
                _ => {}
            }
        }
    }
    // Edges y = const between blocks b-1 and b, merged along a.
    for b in 0..=nb as isize {
        let y = edge(b as usize, k, grid.cols);
        let mut run: Option<usize> = None;
        for a in 0..=na {
            let on = a < na && inv(a as isize, b - 1) != inv(a as isize, b);
            match (on, run) {
                (true, None) => run = Some(a),
                (false, Some(a0)) => {
                    segs.push([(edge(a0, k, grid.rows), y), (edge(a, k, grid.rows), y)]);
                    run = None;
                }
                _ => {}
            }
        }
    }
    segs
}

/// Draws the coordination-space figure of a scene.
pub(crate) fn svg(scene: &Scene) -> Result<String, PlotError> {
    let grids = scene.pair_grids()?;
    let simplified: Vec<Simplified> = grids.iter().map(simplify).collect();
    match (scene.robots(), scene.is_roadmap()) {
        // A one-robot table has no pairs; its "coordination space" is a line.
        (0..=2, _) => square(scene, &grids, &simplified),
        (3, false) => cube(scene, &grids, &simplified),
        _ => plane_grid(scene, &grids, &simplified),
    }
}

/// What the planes of a roadmap figure show, in one or two sentences
/// (none for fixed paths, where every axis holds every cell).
pub(crate) fn roadmap_caption(scene: &Scene) -> Option<Vec<String>> {
    if !scene.is_roadmap() {
        return None;
    }
    let names: Vec<&str> = scene.meta.robots.iter().map(|r| r.name.as_str()).collect();
    let who = match names.as_slice() {
        [a, b] => format!("{a} and {b}"),
        _ => "the two robots".to_string(),
    };
    Some(match scene.chosen {
        Some(k) => vec![
            format!(
                "roadmap: axes are the cells {who} visit in strategy {k}, in order of first visit; \
                 shaded = bodies overlap there"
            ),
            format!(
                "lines: strategy {k} (one vertex per stage) and any other strategy whose cells all lie on both axes"
            ),
        ],
        None => vec![format!(
            "roadmap, no minimal strategy: axes are every cell of {who} in cell-number order; \
             shaded = bodies overlap there"
        )],
    })
}

/// Whether every cell strategy `k` puts robots i and j in lies on their axes.
fn on_axes(scene: &Scene, k: usize, index: &[HashMap<u32, usize>; 2], i: usize, j: usize) -> bool {
    scene.strategies[k]
        .cells
        .iter()
        .all(|c| index[0].contains_key(&c[i]) && index[1].contains_key(&c[j]))
}

/// The strategies a plane of robots i and j draws, with each one's points:
/// fixed paths, all, at their cells; roadmaps, the chosen one and those
/// that fit the axes, at their axis positions (the chosen one last).
fn plane_strategies(scene: &Scene, axes: &[Vec<u32>], i: usize, j: usize) -> Vec<(usize, Vec<(f64, f64)>)> {
    if !scene.is_roadmap() {
        return scene
            .strategies
            .iter()
            .enumerate()
            .map(|(k, s)| (k, s.cells.iter().map(|c| (c[i] as f64, c[j] as f64)).collect()))
            .collect();
    }
    let index = [i, j].map(|r| {
        axes[r]
            .iter()
            .enumerate()
            .map(|(a, c)| (*c, a))
            .collect::<HashMap<u32, usize>>()
    });
    // The chosen strategy lies on the axes by their construction; it is
    // drawn last, on top of the others.
    let mut ks: Vec<usize> = (0..scene.strategies.len())
        .filter(|&k| scene.chosen != Some(k) && on_axes(scene, k, &index, i, j))
        .collect();
    ks.extend(scene.chosen);
    ks.into_iter()
        .map(|k| {
            let pts = scene.strategies[k]
                .cells
                .iter()
                .map(|c| (index[0][&c[i]] as f64, index[1][&c[j]] as f64))
                .collect();
            (k, pts)
        })
        .collect()
}

fn legend_height(scene: &Scene) -> u32 {
    140 + 22 * scene.strategies.len() as u32
}

fn title(scene: &Scene) -> String {
    format!(
        "{}: coordination space, {} minimal strategies from the start",
        scene.meta.scenario,
        scene.strategies.len()
    )
}

fn cell_label(scene: &Scene, i: usize, axis: &[u32]) -> String {
    let name = &scene.meta.robots[i].name;
    match (scene.is_roadmap(), scene.chosen) {
        (false, _) => format!("s{i}: cell of robot {name} (0..={})", scene.last_cell(i)),
        (true, Some(k)) => format!(
            "{name}: the {} cells it visits in strategy {k}, in order",
            axis.len()
        ),
        (true, None) => format!("{name}: cells 0..={}", scene.last_cell(i)),
    }
}

/// Draws the caption lines of a roadmap figure in their own group.
fn caption<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    area: &DrawingArea<DB, Shift>,
    groups: &mut Groups,
    lines: &[String],
) -> Result<(), PlotError> {
    groups.open(root, "caption", &[("text", lines.join(" "))])?;
    for (k, l) in lines.iter().enumerate() {
        area.draw(&Text::new(
            l.clone(),
            (14, 4 + 18 * k as i32),
            ("sans-serif", 13).into_font(),
        ))
        .map_err(draw_err("caption"))?;
    }
    groups.close(root)
}

/// Caption height in pixels.
fn caption_h(lines: &Option<Vec<String>>) -> u32 {
    lines.as_ref().map_or(0, |l| 18 * l.len() as u32 + 10)
}

fn square(scene: &Scene, grids: &[PairGrid], simplified: &[Simplified]) -> Result<String, PlotError> {
    let lines = roadmap_caption(scene);
    let size = (
        700 + LEGEND_W,
        (700 + caption_h(&lines)).max(legend_height(scene)),
    );
    let axes = scene.axes();
    render(size, |root, groups| {
        groups.open(root, "paracord-figure", &super::figure_data(scene, "cspace"))?;
        let (left, right) = root.split_horizontally(700);
        let mut top = left
            .titled(&title(scene), ("sans-serif", 18))
            .map_err(draw_err("title"))?;
        if let Some(l) = &lines {
            let (head, rest) = top.split_vertically(caption_h(&lines));
            caption(root, &head, groups, l)?;
            top = rest;
        }
        if let (Some(grid), Some(simple)) = (grids.first(), simplified.first()) {
            pair_panel(root, &top, groups, scene, &axes, grid, simple, 15)?;
        }
        legend(root, &right, groups, scene, simplified)?;
        groups.close(root)
    })
}

/// The tick label at axis position `v` of robot `i`: the cell number on a
/// fixed path, the cell's name ([`roadmap::cell_name`]) on a roadmap.
fn tick(scene: &Scene, i: usize, axis: &[u32], v: f64) -> String {
    let k = v.round();
    if (v - k).abs() > 1e-6 || k < 0.0 {
        return String::new();
    }
    match (&scene.roadmaps, axis.get(k as usize)) {
        (Some(g), Some(c)) => roadmap::cell_name(&g[i], *c),
        (Some(_), None) => String::new(),
        (None, _) => format!("{v:.0}"),
    }
}

fn joined(cells: &[u32]) -> String {
    cells.iter().map(|c| c.to_string()).collect::<Vec<_>>().join(",")
}

/// One pairwise plane: axes, the invalid set, every strategy's projection,
/// start and goal.
#[allow(clippy::too_many_arguments)]
fn pair_panel<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    area: &DrawingArea<DB, Shift>,
    groups: &mut Groups,
    scene: &Scene,
    axes: &[Vec<u32>],
    grid: &PairGrid,
    simple: &Simplified,
    font: u32,
) -> Result<(), PlotError> {
    let (i, j) = (grid.i, grid.j);
    let (lo, hi) = ((-0.5, -0.5), (grid.rows as f64 - 0.5, grid.cols as f64 - 0.5));
    let (xr, yr) = (lo.0..hi.0, lo.1..hi.1);
    let roadmap = scene.is_roadmap();
    let mut chart = ChartBuilder::on(area)
        .margin(12)
        .x_label_area_size(2 * font + 12)
        .y_label_area_size(2 * font + if roadmap { 44 } else { 24 })
        .build_cartesian_2d(xr, yr)
        .map_err(draw_err("pair plane"))?;
    let e = draw_err("pair plane axes");
    let (xt, yt) = (
        |v: &f64| tick(scene, i, &axes[i], *v),
        |v: &f64| tick(scene, j, &axes[j], *v),
    );
    let mut mesh = chart.configure_mesh();
    mesh.disable_mesh()
        .x_label_formatter(&xt)
        .y_label_formatter(&yt)
        .x_desc(cell_label(scene, i, &axes[i]))
        .y_desc(cell_label(scene, j, &axes[j]))
        .label_style(("sans-serif", font - 3))
        .axis_desc_style(("sans-serif", font));
    if roadmap {
        mesh.x_labels(grid.rows.clamp(2, 12))
            .y_labels(grid.cols.clamp(2, 24));
    }
    mesh.draw().map_err(e)?;
    // The linear map from cells to pixels, for readers of the SVG.
    let (a, b) = (chart.backend_coord(&lo), chart.backend_coord(&hi));
    let mut data = vec![
        ("pair", format!("{i},{j}")),
        (
            "robots",
            format!("{},{}", scene.meta.robots[i].name, scene.meta.robots[j].name),
        ),
        ("world", format!("{},{},{},{}", lo.0, hi.0, lo.1, hi.1)),
        ("px", format!("{},{},{},{}", a.0, b.0, a.1, b.1)),
    ];
    if roadmap {
        let how = match scene.chosen {
            Some(k) => format!("cells visited in strategy {k}, in order of first visit"),
            None => "every cell, in cell-number order".to_string(),
        };
        data.extend([
            ("axes", how),
            ("cells-i", joined(&axes[i])),
            ("cells-j", joined(&axes[j])),
        ]);
    }
    groups.open(root, "pair", &data)?;
    groups.open(
        root,
        "invalid",
        &[
            ("rects", simple.rects.len().to_string()),
            ("cells", simple.invalid_cells.to_string()),
            ("block", simple.block.to_string()),
        ],
    )?;
    chart
        .draw_series(
            simple
                .rects
                .iter()
                .map(|r| Rectangle::new([(r[0], r[2]), (r[1], r[3])], INVALID.mix(0.55).filled())),
        )
        .map_err(draw_err("invalid set"))?;
    groups.close(root)?;
    for (k, points) in plane_strategies(scene, axes, i, j) {
        let chosen = scene.chosen == Some(k);
        groups.open(root, "strategy", &strategy_data(scene, k))?;
        let width = if chosen { 4 } else { 2 };
        chart
            .draw_series(std::iter::once(PathElement::new(
                points,
                strategy_colour(k).stroke_width(width),
            )))
            .map_err(draw_err("strategy"))?;
        groups.close(root)?;
    }
    groups.open(root, "markers", &[])?;
    let at = |r: usize, c: u32| axes[r].iter().position(|x| *x == c).map(|a| a as f64);
    let marks = [
        (at(i, scene.start_cell(i)), at(j, scene.start_cell(j)), true),
        (at(i, scene.goal_cell(i)), at(j, scene.goal_cell(j)), false),
    ];
    chart
        .draw_series(marks.into_iter().filter_map(|(x, y, start)| {
            let p = (x?, y?);
            Some(if start {
                Circle::new(p, 6, BLACK.filled())
            } else {
                Circle::new(p, 7, BLACK.stroke_width(2))
            })
        }))
        .map_err(draw_err("start and goal"))?;
    groups.close(root)?;
    groups.close(root)
}

fn strategy_data(scene: &Scene, k: usize) -> Vec<(&'static str, String)> {
    let s = &scene.strategies[k];
    let losses: Vec<String> = s.losses.iter().map(|l| l.to_string()).collect();
    vec![
        ("strategy", k.to_string()),
        ("losses", losses.join(",")),
        ("stages", s.stages().to_string()),
        ("chosen", (scene.chosen == Some(k)).to_string()),
        ("colour", super::hex(strategy_colour(k))),
    ]
}

/// On roadmaps, on how many of the pairwise planes strategy `k` is drawn,
/// and how many planes there are.
fn grids_drawing(scene: &Scene, k: usize) -> Option<(usize, usize)> {
    if !scene.is_roadmap() {
        return None;
    }
    let axes = scene.axes();
    let n = scene.robots();
    let pairs: Vec<(usize, usize)> = (0..n).flat_map(|i| (i + 1..n).map(move |j| (i, j))).collect();
    let drawn = pairs
        .iter()
        .filter(|&&(i, j)| plane_strategies(scene, &axes, i, j).iter().any(|(m, _)| *m == k))
        .count();
    Some((drawn, pairs.len()))
}

/// The legend: one line per strategy with its loss vector, the chosen one
/// marked, and what the shading means.
fn legend<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    area: &DrawingArea<DB, Shift>,
    groups: &mut Groups,
    scene: &Scene,
    simplified: &[Simplified],
) -> Result<(), PlotError> {
    groups.open(root, "legend", &[])?;
    let e = draw_err("legend");
    let font = ("sans-serif", 14).into_font();
    let small = ("sans-serif", 12).into_font();
    let mut y = 50;
    area.draw(&Text::new(
        "minimal strategies (losses in stages)",
        (10, y),
        font.clone(),
    ))
    .map_err(&e)?;
    y += 26;
    if scene.strategies.is_empty() {
        area.draw(&Text::new("none: no collision-free plan", (10, y), small.clone()))
            .map_err(&e)?;
        y += 22;
    }
    for (k, s) in scene.strategies.iter().enumerate() {
        let chosen = scene.chosen == Some(k);
        let colour = strategy_colour(k);
        area.draw(&PathElement::new(
            vec![(10, y + 7), (40, y + 7)],
            colour.stroke_width(if chosen { 4 } else { 2 }),
        ))
        .map_err(&e)?;
        let planes = grids_drawing(scene, k);
        let mark = match (chosen, planes) {
            (true, _) => "  < chosen".to_string(),
            (false, Some((0, _))) => "  (leaves the axes: not drawn)".to_string(),
            (false, Some((m, all))) if m < all => format!("  (on {m} of {all} planes)"),
            _ => String::new(),
        };
        area.draw(&Text::new(
            format!("{k}: {}{mark}", list(&s.losses)),
            (48, y),
            font.clone(),
        ))
        .map_err(&e)?;
        y += 22;
    }
    y += 10;
    if scene.robots() == 3 && !scene.is_roadmap() {
        for (p, (i, j)) in [(0, 1), (0, 2), (1, 2)].into_iter().enumerate() {
            let names = (&scene.meta.robots[i].name, &scene.meta.robots[j].name);
            area.draw(&Rectangle::new(
                [(10, y), (40, y + 14)],
                CYLINDERS[p].mix(0.45).filled(),
            ))
            .map_err(&e)?;
            area.draw(&Text::new(
                format!("{} and {} overlap (a cylinder)", names.0, names.1),
                (48, y),
                small.clone(),
            ))
            .map_err(&e)?;
            y += 22;
        }
    } else {
        area.draw(&Rectangle::new(
            [(10, y), (40, y + 14)],
            INVALID.mix(0.55).filled(),
        ))
        .map_err(&e)?;
        area.draw(&Text::new("robots overlap (invalid set)", (48, y), small.clone()))
            .map_err(&e)?;
        y += 22;
    }
    area.draw(&Circle::new((25, y + 7), 5, BLACK.filled()))
        .map_err(&e)?;
    area.draw(&Text::new("start", (48, y), small.clone()))
        .map_err(&e)?;
    y += 20;
    area.draw(&Circle::new((25, y + 7), 6, BLACK.stroke_width(2)))
        .map_err(&e)?;
    area.draw(&Text::new("goal", (48, y), small.clone()))
        .map_err(&e)?;
    y += 22;
    if let Some(b) = simplified.iter().map(|s| s.block).max().filter(|b| *b > 1) {
        area.draw(&Text::new(
            format!("invalid set drawn in blocks of up to {b}x{b} cells"),
            (10, y),
            small.clone(),
        ))
        .map_err(&e)?;
        y += 20;
    }
    area.draw(&Text::new(scene.choice_text(), (10, y), small))
        .map_err(&e)?;
    groups.close(root)
}

fn plane_grid(scene: &Scene, grids: &[PairGrid], simplified: &[Simplified]) -> Result<String, PlotError> {
    let p = grids.len();
    let cols = (p as f64).sqrt().ceil().max(1.0) as usize;
    let rows = p.div_ceil(cols);
    let lines = roadmap_caption(scene);
    let (pw, ph) = if lines.is_some() {
        (400u32, 380u32)
    } else {
        (340u32, 320u32)
    };
    let width = (cols as u32 * pw).max(if lines.is_some() { 820 } else { 0 }) + LEGEND_W;
    let height = (rows as u32 * ph + 40 + caption_h(&lines)).max(legend_height(scene));
    let axes = scene.axes();
    render((width, height), |root, groups| {
        groups.open(root, "paracord-figure", &super::figure_data(scene, "cspace"))?;
        let (left, right) = root.split_horizontally(width - LEGEND_W);
        let mut top = left
            .titled(&format!("{} (pairwise planes)", title(scene)), ("sans-serif", 18))
            .map_err(draw_err("title"))?;
        if let Some(l) = &lines {
            let (head, rest) = top.split_vertically(caption_h(&lines));
            caption(root, &head, groups, l)?;
            top = rest;
        }
        let top = top.margin(0, 0, 0, (width - LEGEND_W - cols as u32 * pw) as i32);
        let panels = top.split_evenly((rows, cols));
        for ((grid, simple), panel) in grids.iter().zip(simplified).zip(&panels) {
            pair_panel(root, panel, groups, scene, &axes, grid, simple, 12)?;
        }
        legend(root, &right, groups, scene, simplified)?;
        groups.close(root)
    })
}

/// Plotters' 3-D axes are (x, y up, z); in the view of [`cube`] z runs
/// along the front edge and x into the depth, so s₀ goes on z, s₁ on x and
/// s₂ up.
fn xyz(s: [f64; 3]) -> (f64, f64, f64) {
    (s[1], s[2], s[0])
}

fn cube(scene: &Scene, grids: &[PairGrid], simplified: &[Simplified]) -> Result<String, PlotError> {
    let size = (800 + LEGEND_W, 760.max(legend_height(scene)));
    let n: Vec<f64> = (0..3).map(|i| scene.meta.robots[i].cells as f64).collect();
    render(size, |root, groups| {
        groups.open(root, "paracord-figure", &super::figure_data(scene, "cspace"))?;
        let (left, right) = root.split_horizontally(800);
        let top = left
            .titled(&format!("{} (cube)", title(scene)), ("sans-serif", 18))
            .map_err(draw_err("title"))?;
        let (x, y, z) = xyz([n[0], n[1], n[2]]);
        let mut chart = ChartBuilder::on(&top)
            .margin(30)
            .build_cartesian_3d(-0.5..x - 0.5, -0.5..y - 0.5, -0.5..z - 0.5)
            .map_err(draw_err("cube"))?;
        chart.with_projection(|mut p| {
            // Start at the front bottom left, goal at the back top right:
            // the strategies, which run roughly along the diagonal, spread out.
            p.yaw = -0.6;
            p.pitch = 0.3;
            p.scale = 0.78;
            p.into_matrix()
        });
        let whole = |v: &f64| format!("{v:.0}");
        chart
            .configure_axes()
            .max_light_lines(0)
            .x_formatter(&whole)
            .y_formatter(&whole)
            .z_formatter(&whole)
            .label_style(("sans-serif", 12))
            .bold_grid_style(BLACK.mix(0.08))
            .axis_panel_style(RGBColor(240, 240, 245).mix(0.5))
            .draw()
            .map_err(draw_err("cube axes"))?;
        groups.open(root, "cube", &[])?;
        for ((p, grid), simple) in grids.iter().enumerate().zip(simplified) {
            let k = 3 - grid.i - grid.j;
            let colour = CYLINDERS[p % CYLINDERS.len()];
            let at = |a: f64, b: f64, c: f64| {
                let mut s = [0.0; 3];
                s[grid.i] = a;
                s[grid.j] = b;
                s[k] = c;
                xyz(s)
            };
            let (k0, k1) = (-0.5, n[k] - 0.5);
            groups.open(
                root,
                "cylinder",
                &[
                    ("pair", format!("{},{}", grid.i, grid.j)),
                    ("axis", k.to_string()),
                    ("rects", simple.rects.len().to_string()),
                    ("sides", simple.outline.len().to_string()),
                    ("block", simple.block.to_string()),
                ],
            )?;
            let e = draw_err("cylinder");
            chart
                .draw_series(simple.outline.iter().map(|[(a0, b0), (a1, b1)]| {
                    Polygon::new(
                        vec![
                            at(*a0, *b0, k0),
                            at(*a1, *b1, k0),
                            at(*a1, *b1, k1),
                            at(*a0, *b0, k1),
                        ],
                        colour.mix(0.22).filled(),
                    )
                }))
                .map_err(&e)?;
            for c in [k0, k1] {
                chart
                    .draw_series(simple.rects.iter().map(|r| {
                        Polygon::new(
                            vec![
                                at(r[0], r[2], c),
                                at(r[1], r[2], c),
                                at(r[1], r[3], c),
                                at(r[0], r[3], c),
                            ],
                            colour.mix(0.35).filled(),
                        )
                    }))
                    .map_err(&e)?;
            }
            groups.close(root)?;
        }
        for (k, s) in scene.strategies.iter().enumerate() {
            let chosen = scene.chosen == Some(k);
            groups.open(root, "strategy", &strategy_data(scene, k))?;
            let points: Vec<(f64, f64, f64)> = s
                .cells
                .iter()
                .map(|c| xyz([c[0] as f64, c[1] as f64, c[2] as f64]))
                .collect();
            chart
                .draw_series(std::iter::once(PathElement::new(
                    points,
                    strategy_colour(k).stroke_width(if chosen { 4 } else { 2 }),
                )))
                .map_err(draw_err("strategy"))?;
            groups.close(root)?;
        }
        groups.open(root, "markers", &[])?;
        let goal = xyz([n[0] - 1.0, n[1] - 1.0, n[2] - 1.0]);
        chart
            .draw_series([
                Circle::new((0.0, 0.0, 0.0), 6, BLACK.filled()),
                Circle::new(goal, 7, BLACK.stroke_width(2)),
            ])
            .map_err(draw_err("start and goal"))?;
        groups.close(root)?;
        // Each axis as an arrow from the start corner, named at its end.
        let e = draw_err("axis names");
        let corner = [-0.5; 3];
        for i in 0..3 {
            let mut end = corner;
            end[i] = n[i] - 0.5 + 0.08 * n[i];
            chart
                .draw_series(std::iter::once(PathElement::new(
                    vec![xyz(corner), xyz(end)],
                    BLACK.mix(0.7).stroke_width(2),
                )))
                .map_err(&e)?;
            // Backend pixels; the root area starts at (0, 0).
            let (px, py) = chart.as_coord_spec().translate(&xyz(end));
            root.draw(&Text::new(
                format!("s{i} ({})", scene.meta.robots[i].name),
                (px + 4, py - 16),
                ("sans-serif", 15).into_font(),
            ))
            .map_err(&e)?;
        }
        groups.close(root)?;
        legend(root, &right, groups, scene, simplified)?;
        groups.close(root)
    })
}
