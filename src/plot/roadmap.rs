//! What the figures need of a robot's cell graph
//! ([`RoadmapGeometry`]): its edges as paths, the polyline and poses of a
//! stage's move between two cells, the route a strategy takes, the roadmaps
//! the robots share, and short names for cells.

use crate::model::cells::{RoadmapGeometry, RoadmapGeometryError, StepMeta};
use crate::model::geometry::Path;

use super::Strategy;

/// Each edge of a cell graph as a path from its `from` node to its `to` node.
pub(crate) fn edge_paths(g: &RoadmapGeometry) -> Result<Vec<Path>, RoadmapGeometryError> {
    g.edges
        .iter()
        .enumerate()
        .map(|(edge, e)| {
            let w: Vec<Vec<f64>> = e.iter().map(|p| p.to_vec()).collect();
            Path::from_waypoints(&w).map_err(|(_, problem)| RoadmapGeometryError::EdgePath { edge, problem })
        })
        .collect()
}

/// The step of a stage's move from cell `a` to cell `b`, if they are neighbours.
pub(crate) fn step(g: &RoadmapGeometry, a: u32, b: u32) -> Option<&StepMeta> {
    g.steps_from(a).iter().find(|s| s.to == b)
}

/// The pose after covering `covered` metres of step `s` (clamped to the step).
pub(crate) fn pose_along(paths: &[Path], s: &StepMeta, covered: f64) -> [f64; 3] {
    let span = s.to_arc - s.from_arc;
    let d = covered.clamp(0.0, span.abs());
    paths[s.edge as usize]
        .pose_at(s.from_arc + d * span.signum())
        .to_array()
}

/// `[x, y]` of step `s` from its start to its end, through every waypoint of
/// its edge in between.
pub(crate) fn step_polyline(g: &RoadmapGeometry, paths: &[Path], s: &StepMeta) -> Vec<(f64, f64)> {
    let e = s.edge as usize;
    let path = &paths[e];
    let at = |arc: f64| {
        let p = path.pose_at(arc);
        (p.x, p.y)
    };
    // Arc length of every waypoint of the edge.
    let w = &g.edges[e];
    let mut arcs = Vec::with_capacity(w.len());
    let mut total = 0.0;
    for (k, p) in w.iter().enumerate() {
        if k > 0 {
            total += (p[0] - w[k - 1][0]).hypot(p[1] - w[k - 1][1]);
        }
        arcs.push(total);
    }
    let (lo, hi) = (s.from_arc.min(s.to_arc), s.from_arc.max(s.to_arc));
    let mut pts = vec![at(lo)];
    for (k, a) in arcs.iter().enumerate() {
        if *a > lo + 1e-9 && *a < hi - 1e-9 {
            pts.push((w[k][0], w[k][1]));
        }
    }
    pts.push(at(hi));
    if s.from_arc > s.to_arc {
        pts.reverse();
    }
    pts
}

/// The cells robot `robot` visits in strategy `s`, in order of first visit.
pub(crate) fn first_visits(s: &Strategy, robot: usize) -> Vec<u32> {
    let mut out: Vec<u32> = Vec::new();
    for c in &s.cells {
        if !out.contains(&c[robot]) {
            out.push(c[robot]);
        }
    }
    out
}

/// The route of robot `robot` in strategy `s` as one polyline along its
/// edges (`[x, y]`), from its start to its goal; a move between cells that
/// are not neighbours (a corrupted table) is drawn straight.
pub(crate) fn route(
    g: &RoadmapGeometry,
    paths: &[Path],
    poses: &[[f64; 3]],
    s: &Strategy,
    robot: usize,
) -> Vec<(f64, f64)> {
    let mut pts: Vec<(f64, f64)> = Vec::new();
    let mut push = |p: (f64, f64)| {
        if pts.last().is_none_or(|q| (q.0 - p.0).hypot(q.1 - p.1) > 1e-9) {
            pts.push(p);
        }
    };
    if let Some(c) = s.cells.first() {
        let p = poses[c[robot] as usize];
        push((p[0], p[1]));
    }
    for w in s.cells.windows(2) {
        let (a, b) = (w[0][robot], w[1][robot]);
        if a == b {
            continue;
        }
        match step(g, a, b) {
            Some(st) => step_polyline(g, paths, st).into_iter().for_each(&mut push),
            None => {
                let p = poses[b as usize];
                push((p[0], p[1]));
            }
        }
    }
    pts
}

/// The `from` and `to` node (cell) of every edge, read from the steps out of
/// the node cells (a step leaving a node at arc 0 starts at its edge's `from`).
pub(crate) fn edge_ends(g: &RoadmapGeometry) -> Vec<(Option<u32>, Option<u32>)> {
    let mut ends = vec![(None, None); g.edges.len()];
    for c in 0..g.nodes.len() as u32 {
        for s in g.steps_from(c) {
            if let Some(e) = ends.get_mut(s.edge as usize) {
                if s.from_arc == 0.0 {
                    e.0 = Some(c);
                } else {
                    e.1 = Some(c);
                }
            }
        }
    }
    ends
}

/// A short name of cell `c`: the node's name, or `name>name.k` for the
/// k-th cell inside the edge between those nodes.
pub(crate) fn cell_name(g: &RoadmapGeometry, c: u32) -> String {
    if let Some(n) = g.nodes.get(c as usize) {
        return n.clone();
    }
    let Some(s) = g.steps_from(c).first() else {
        return format!("#{c}");
    };
    let ends = edge_ends(g);
    let name = |n: Option<u32>| {
        n.and_then(|n| g.nodes.get(n as usize))
            .cloned()
            .unwrap_or_else(|| "?".into())
    };
    let (from, to) = ends.get(s.edge as usize).copied().unwrap_or((None, None));
    // Interior cells of an edge follow one another from its `from` node.
    let first = (g.nodes.len() as u32..c)
        .rev()
        .take_while(|&d| g.steps_from(d).first().map(|t| t.edge) == Some(s.edge))
        .count();
    format!("{}>{}.{}", name(from), name(to), first + 1)
}

/// The distinct roadmaps of a fleet: robots whose graphs have the same
/// nodes, positions and edges share one. Each entry lists its robots, the
/// first of them the one whose graph is drawn.
pub(crate) fn shared(roadmaps: &[RoadmapGeometry]) -> Vec<Vec<usize>> {
    let mut groups: Vec<Vec<usize>> = Vec::new();
    for (i, g) in roadmaps.iter().enumerate() {
        let same = |h: &RoadmapGeometry| h.nodes == g.nodes && h.node_at == g.node_at && h.edges == g.edges;
        match groups.iter_mut().find(|v| same(&roadmaps[v[0]])) {
            Some(v) => v.push(i),
            None => groups.push(vec![i]),
        }
    }
    groups
}
