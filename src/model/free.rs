//! Free motion (paper §V, docs/reference.md "Free-motion scenarios"): a
//! bounded workspace with convex polygonal obstacles, robots on lattices
//! anchored at their starts, and goal regions.
//!
//! Each free-motion robot's lattice is generated here as a roadmap whose
//! nodes are the robot's cells and whose edges are its steps (one straight
//! edge of length `h = speed * dt` per pair of neighbouring cells joined by a
//! clear step), so the roadmap cell graphs, pairwise motion tables and
//! label-setting DP serve free motion unchanged; the goal region becomes the
//! robot's goal *set* of cells.
//!
//! - Lattice points: `grid4`, `start + h * (a, b)`; `hex`,
//!   `start + h * (a + b / 2, b * sqrt(3) / 2)`, for integers a, b.
//! - A point is a cell when the body placed there (heading 0) lies inside
//!   the bounds and is clear of every obstacle; a step joins neighbouring
//!   cells (4 neighbours on `grid4`, 6 on `hex`) when the body swept along
//!   the segment is clear of every obstacle. Clear means the continuous
//!   checks of [`crate::model::geometry`]: touching allowed, interiors may
//!   overlap by at most [`TOUCH_TOLERANCE`] at rest (1e-7 in motion), as
//!   between robots; inside the bounds likewise within [`TOUCH_TOLERANCE`].
//! - Cells are numbered row by row: by `b`, then by `a`, ascending.
//! - The goal set: the cells whose lattice point lies in the goal region (a
//!   disc: distance to the centre <= radius; a convex polygon: inside or on
//!   its boundary), both within [`GOAL_TOLERANCE`].

use std::collections::{HashMap, VecDeque};

use crate::model::geometry::{self, CheckStats, Motion, Path, Pose, Shape};
use crate::model::math::{Real, TOUCH_TOLERANCE};
use crate::model::roadmap::{Edge, Node, Roadmap};
use crate::model::scenario::{GoalRegionFile, LatticeKind, Problem, WorkspaceFile};

/// The most lattice points one robot's lattice may span over the workspace
/// (points looked at, cells or not).
pub const MAX_LATTICE_POINTS: u64 = 1 << 21;

/// The most cells the lattices of one scenario may hold in all: a table
/// records every cell and step of each lattice (about 220 bytes a cell), in
/// a section readers accept up to 16 MiB.
pub const MAX_FREE_CELLS: u64 = 1 << 16;

/// A lattice point on the boundary of a goal region (within this many
/// metres) is inside it.
pub const GOAL_TOLERANCE: Real = 1e-9;

/// A validated workspace: bounds and convex, counter-clockwise obstacles.
#[derive(Clone, Debug)]
pub struct Workspace {
    /// `[[xmin, ymin], [xmax, ymax]]`.
    pub bounds: [[Real; 2]; 2],
    /// The obstacles, in file order.
    pub obstacles: Vec<Obstacle>,
}

/// One obstacle: a convex polygon in world coordinates.
#[derive(Clone, Debug)]
pub struct Obstacle {
    /// Vertices, counter-clockwise, as in the file.
    pub vertices: Vec<[Real; 2]>,
    /// The polygon in a frame at its vertex mean (tight bounding circles).
    shape: Shape,
    pose: Pose,
    lo: [Real; 2],
    hi: [Real; 2],
}

/// A validated goal region.
#[derive(Clone, Debug)]
pub enum GoalRegion {
    /// Lattice points at distance <= `radius` from `center`.
    Disc {
        /// Centre.
        center: [Real; 2],
        /// Radius (> 0).
        radius: Real,
    },
    /// Lattice points inside or on a convex, counter-clockwise polygon.
    Polygon(Vec<[Real; 2]>),
}

impl GoalRegion {
    /// Distance from `p` to the region (0 inside, negative deeper inside a polygon).
    fn distance(&self, p: [Real; 2]) -> Real {
        match self {
            GoalRegion::Disc { center, radius } => (p[0] - center[0]).hypot(p[1] - center[1]) - radius,
            GoalRegion::Polygon(v) => point_polygon_distance(p, v),
        }
    }

    /// Whether lattice point `p` lies in the region.
    pub fn contains(&self, p: [Real; 2]) -> bool {
        self.distance(p) <= GOAL_TOLERANCE
    }

    /// The point the designated goal cell is chosen nearest to: the disc's
    /// centre, the mean of the polygon's vertices.
    fn anchor(&self) -> [Real; 2] {
        match self {
            GoalRegion::Disc { center, .. } => *center,
            GoalRegion::Polygon(v) => mean(v),
        }
    }

    fn describe(&self) -> String {
        match self {
            GoalRegion::Disc { center, radius } => format!("disc centre {center:?} radius {radius}"),
            GoalRegion::Polygon(v) => format!("polygon {v:?}"),
        }
    }
}

fn mean(v: &[[Real; 2]]) -> [Real; 2] {
    let n = v.len().max(1) as Real;
    [
        v.iter().map(|p| p[0]).sum::<Real>() / n,
        v.iter().map(|p| p[1]).sum::<Real>() / n,
    ]
}

/// Signed distance of a point to a convex counter-clockwise polygon
/// (negative inside, by the distance to the nearest edge line).
fn point_polygon_distance(p: [Real; 2], v: &[[Real; 2]]) -> Real {
    let n = v.len();
    let mut inside = Real::NEG_INFINITY;
    let mut edge = Real::INFINITY;
    for k in 0..n {
        let (a, b) = (v[k], v[(k + 1) % n]);
        let (ex, ey) = (b[0] - a[0], b[1] - a[1]);
        let len = ex.hypot(ey);
        inside = inside.max(((p[0] - a[0]) * ey - (p[1] - a[1]) * ex) / len);
        let u = (((p[0] - a[0]) * ex + (p[1] - a[1]) * ey) / (len * len)).clamp(0.0, 1.0);
        edge = edge.min((p[0] - a[0] - u * ex).hypot(p[1] - a[1] - u * ey));
    }
    if inside <= 0.0 {
        inside
    } else {
        edge
    }
}

/// Validates a workspace declared at `label`, adding every problem found.
pub(crate) fn check_workspace(
    label: &str,
    file: &WorkspaceFile,
    problems: &mut Vec<Problem>,
) -> Option<Workspace> {
    let before = problems.len();
    let mut bad = |field: String, message: String| problems.push(Problem { field, message });
    let [lo, hi] = file.bounds;
    if lo.iter().chain(&hi).any(|v| !v.is_finite()) {
        bad(
            format!("{label}.bounds"),
            format!("must be finite numbers, got {:?}", file.bounds),
        );
    } else if !(lo[0] < hi[0] && lo[1] < hi[1]) {
        bad(
            format!("{label}.bounds"),
            format!(
                "is [[xmin, ymin], [xmax, ymax]] with xmin < xmax and ymin < ymax, got {:?}",
                file.bounds
            ),
        );
    }
    let mut obstacles = Vec::with_capacity(file.obstacles.len());
    for (k, v) in file.obstacles.iter().enumerate() {
        let at = format!("{label}.obstacles[{k}]");
        // Validate in world coordinates (the messages then name the file's vertices).
        if let Err(e) = Shape::convex_polygon(v) {
            let hint = match e {
                geometry::PolygonError::NotConvex { .. } | geometry::PolygonError::SelfIntersecting => {
                    "; give a non-convex obstacle as several convex ones"
                }
                _ => "",
            };
            bad(at, format!("{e}{hint}"));
            continue;
        }
        let c = mean(v);
        let local: Vec<[Real; 2]> = v.iter().map(|p| [p[0] - c[0], p[1] - c[1]]).collect();
        match Shape::convex_polygon(&local) {
            Ok(shape) => {
                let lo = [
                    v.iter().map(|p| p[0]).fold(Real::INFINITY, Real::min),
                    v.iter().map(|p| p[1]).fold(Real::INFINITY, Real::min),
                ];
                let hi = [
                    v.iter().map(|p| p[0]).fold(Real::NEG_INFINITY, Real::max),
                    v.iter().map(|p| p[1]).fold(Real::NEG_INFINITY, Real::max),
                ];
                obstacles.push(Obstacle {
                    vertices: v.clone(),
                    shape,
                    pose: Pose {
                        x: c[0],
                        y: c[1],
                        theta: 0.0,
                    },
                    lo,
                    hi,
                });
            }
            Err(e) => bad(at, e.to_string()),
        }
    }
    if problems.len() > before {
        return None;
    }
    Some(Workspace {
        bounds: file.bounds,
        obstacles,
    })
}

/// Validates a goal region given at `at`, adding every problem found.
pub(crate) fn check_goal(at: &str, file: &GoalRegionFile, problems: &mut Vec<Problem>) -> Option<GoalRegion> {
    let mut bad = |field: String, message: String| problems.push(Problem { field, message });
    match (&file.center, &file.radius, &file.polygon) {
        (Some(center), Some(radius), None) => {
            if center.iter().any(|v| !v.is_finite()) {
                bad(
                    format!("{at}.center"),
                    format!("must be finite numbers, got {center:?}"),
                );
                return None;
            }
            if !(radius.is_finite() && *radius > 0.0) {
                bad(format!("{at}.radius"), format!("must be > 0, got {radius}"));
                return None;
            }
            Some(GoalRegion::Disc {
                center: *center,
                radius: *radius,
            })
        }
        (None, None, Some(v)) => match Shape::convex_polygon(v) {
            Ok(_) => Some(GoalRegion::Polygon(v.clone())),
            Err(e) => {
                bad(format!("{at}.polygon"), e.to_string());
                None
            }
        },
        _ => {
            bad(
                at.to_string(),
                "a goal region is a disc { \"center\": [x, y], \"radius\": r } or a convex polygon { \"polygon\": [[x, y], ...] }".into(),
            );
            None
        }
    }
}

/// A free-motion robot's lattice as a roadmap: nodes are its cells, edges its steps.
#[derive(Clone, Debug)]
pub(crate) struct LatticeGraph {
    /// Cells as nodes (named `"a,b"` by lattice coordinates), steps as straight edges.
    pub map: Roadmap,
    /// The start cell.
    pub start: usize,
    /// The goal set, nearest the region's centre (or the polygon's vertex
    /// mean) first, ties by cell number.
    pub goals: Vec<usize>,
}

/// Why a lattice point is not a cell.
enum Blocked {
    Bounds,
    Obstacle(usize),
}

/// Whether the body at `p` (heading 0) is a cell: inside the bounds and clear of every obstacle.
fn blocked(shape: &Shape, r: Real, p: [Real; 2], ws: &Workspace) -> Option<Blocked> {
    let [lo, hi] = ws.bounds;
    let inside = match shape.disc_radius() {
        Some(rad) => {
            p[0] - rad >= lo[0] - TOUCH_TOLERANCE
                && p[1] - rad >= lo[1] - TOUCH_TOLERANCE
                && p[0] + rad <= hi[0] + TOUCH_TOLERANCE
                && p[1] + rad <= hi[1] + TOUCH_TOLERANCE
        }
        None => shape.polygon_vertices().iter().all(|v| {
            let (x, y) = (p[0] + v[0], p[1] + v[1]);
            x >= lo[0] - TOUCH_TOLERANCE
                && y >= lo[1] - TOUCH_TOLERANCE
                && x <= hi[0] + TOUCH_TOLERANCE
                && y <= hi[1] + TOUCH_TOLERANCE
        }),
    };
    if !inside {
        return Some(Blocked::Bounds);
    }
    let pose = Pose {
        x: p[0],
        y: p[1],
        theta: 0.0,
    };
    for (k, o) in ws.obstacles.iter().enumerate() {
        let near = p[0] + r >= o.lo[0] && p[0] - r <= o.hi[0] && p[1] + r >= o.lo[1] && p[1] - r <= o.hi[1];
        if near && !geometry::static_clear(shape, &pose, &o.shape, &o.pose) {
            return Some(Blocked::Obstacle(k));
        }
    }
    None
}

/// Whether the body swept from `a` to `b` (two cells) is clear of every obstacle.
fn step_clear(
    shape: &Shape,
    r: Real,
    a: [Real; 2],
    b: [Real; 2],
    ws: &Workspace,
    stats: &mut CheckStats,
) -> bool {
    let lo = [a[0].min(b[0]) - r, a[1].min(b[1]) - r];
    let hi = [a[0].max(b[0]) + r, a[1].max(b[1]) + r];
    let mut motion: Option<Motion> = None;
    for o in &ws.obstacles {
        if hi[0] < o.lo[0] || lo[0] > o.hi[0] || hi[1] < o.lo[1] || lo[1] > o.hi[1] {
            continue;
        }
        let m = match &motion {
            Some(m) => m,
            None => {
                let Ok(path) = Path::from_waypoints(&[a.to_vec(), b.to_vec()]) else {
                    return false;
                };
                let len = path.length();
                motion.insert(Motion::along(&path, 0.0, len, len))
            }
        };
        if !geometry::sync_clear(shape, m, &o.shape, &Motion::stationary(o.pose), stats) {
            return false;
        }
    }
    true
}

/// Lattice coordinates of the neighbours a cell's step may lead to, each
/// pair of neighbours once (the others are these, negated).
fn forward(kind: LatticeKind) -> &'static [(i64, i64)] {
    match kind {
        LatticeKind::Grid4 => &[(1, 0), (0, 1)],
        LatticeKind::Hex => &[(1, 0), (0, 1), (-1, 1)],
    }
}

fn point(kind: LatticeKind, start: [Real; 2], h: Real, a: i64, b: i64) -> [Real; 2] {
    match kind {
        LatticeKind::Grid4 => [start[0] + h * a as Real, start[1] + h * b as Real],
        LatticeKind::Hex => [
            start[0] + h * (a as Real + b as Real / 2.0),
            start[1] + h * (b as Real * Real::sqrt(3.0) / 2.0),
        ],
    }
}

/// Everything needed to lay out one free-motion robot's lattice.
pub(crate) struct LatticeInput<'a> {
    /// Field path of the robot, `robots[i]`.
    pub at: &'a str,
    /// Its name.
    pub name: &'a str,
    /// Its body.
    pub shape: &'a Shape,
    /// Its start `[x, y]` (the lattice's anchor).
    pub start: [Real; 2],
    /// Lattice spacing `speed * dt`.
    pub h: Real,
    /// Which lattice.
    pub kind: LatticeKind,
    /// Its goal region.
    pub goal: &'a GoalRegion,
}

/// Lays out one robot's lattice over `ws`, or adds its problems: a start
/// that is not a cell, a goal region with no cell, a goal set that cannot
/// be reached, a lattice too large to look at.
pub(crate) fn lattice(
    input: &LatticeInput<'_>,
    ws: &Workspace,
    problems: &mut Vec<Problem>,
) -> Option<LatticeGraph> {
    let LatticeInput {
        at,
        name,
        shape,
        start,
        h,
        kind,
        goal,
    } = *input;
    let mut bad = |field: String, message: String| problems.push(Problem { field, message });
    if start.iter().any(|v| !v.is_finite()) {
        bad(
            format!("{at}.start"),
            format!("must be finite numbers, got {start:?}"),
        );
        return None;
    }
    let r = shape.reach();
    let [lo, hi] = ws.bounds;
    // A start whose body cannot be inside the bounds is no cell; saying so
    // first also keeps every lattice coordinate below within the span of
    // the bounds (checked against MAX_LATTICE_POINTS next).
    if !(start[0] >= lo[0] - r && start[0] <= hi[0] + r && start[1] >= lo[1] - r && start[1] <= hi[1] + r) {
        bad(
            format!("{at}.start"),
            format!(
                "{start:?} is not a cell: the body placed there is not inside the workspace bounds {:?}",
                ws.bounds
            ),
        );
        return None;
    }
    let row = match kind {
        LatticeKind::Grid4 => h,
        LatticeKind::Hex => h * Real::sqrt(3.0) / 2.0,
    };
    let b_lo = ((lo[1] - r - start[1]) / row).floor() - 1.0;
    let b_hi = ((hi[1] + r - start[1]) / row).ceil() + 1.0;
    let a_span = ((hi[0] - lo[0] + 2.0 * r) / h).ceil() + 3.0;
    let points = (b_hi - b_lo + 1.0) * (a_span + 1.0);
    if !(points.is_finite() && points <= MAX_LATTICE_POINTS as Real) {
        bad(
            at.to_string(),
            format!(
                "{name}'s lattice (spacing speed * dt = {h}) spans about {points:.0} points over the workspace; at most {MAX_LATTICE_POINTS} are supported (raise speed or dt, or shrink the workspace)"
            ),
        );
        return None;
    }
    let (b_lo, b_hi) = (b_lo as i64, b_hi as i64);
    let mut index: HashMap<(i64, i64), usize> = HashMap::new();
    let mut nodes: Vec<Node> = Vec::new();
    let mut coords: Vec<(i64, i64)> = Vec::new();
    for b in b_lo..=b_hi {
        let shift = match kind {
            LatticeKind::Grid4 => 0.0,
            LatticeKind::Hex => b as Real / 2.0,
        };
        let a_lo = ((lo[0] - r - start[0]) / h - shift).floor() as i64 - 1;
        let a_hi = ((hi[0] + r - start[0]) / h - shift).ceil() as i64 + 1;
        for a in a_lo..=a_hi {
            let p = point(kind, start, h, a, b);
            if blocked(shape, r, p, ws).is_none() {
                index.insert((a, b), nodes.len());
                coords.push((a, b));
                nodes.push(Node {
                    name: format!("{a},{b}"),
                    at: p,
                });
            }
        }
    }
    let start_cell = index.get(&(0, 0)).copied();
    if start_cell.is_none() {
        let why = match blocked(shape, r, start, ws) {
            Some(Blocked::Obstacle(k)) => format!(
                "the body placed there overlaps workspace.obstacles[{k}] {:?}",
                ws.obstacles[k].vertices
            ),
            _ => format!(
                "the body placed there is not inside the workspace bounds {:?}",
                ws.bounds
            ),
        };
        bad(format!("{at}.start"), format!("{start:?} is not a cell: {why}"));
    }
    let mut goals: Vec<usize> = (0..nodes.len()).filter(|&c| goal.contains(nodes[c].at)).collect();
    if goals.is_empty() {
        let nearest = nodes
            .iter()
            .map(|n| (goal.distance(n.at), n.at))
            .min_by(|x, y| x.0.total_cmp(&y.0));
        bad(
            format!("{at}.goal"),
            match nearest {
                Some((d, p)) => format!(
                    "no cell of {name}'s lattice lies in the goal region ({}); the nearest cell, at {p:?}, is {d:.3} m away (spacing speed * dt = {h})",
                    goal.describe()
                ),
                None => format!("no cell of {name}'s lattice lies in the goal region ({}): the lattice has no cell at all", goal.describe()),
            },
        );
    }
    let start = start_cell?;
    if goals.is_empty() {
        return None;
    }
    let mut stats = CheckStats::default();
    let mut edges = Vec::new();
    for (c, &(a, b)) in coords.iter().enumerate() {
        for (da, db) in forward(kind) {
            let Some(&d) = index.get(&(a + da, b + db)) else {
                continue;
            };
            // Cells are numbered row by row, so `d > c`: edges run from the lower number.
            let (from, to) = (c.min(d), c.max(d));
            let (pa, pb) = (nodes[from].at, nodes[to].at);
            if !step_clear(shape, r, pa, pb, ws, &mut stats) {
                continue;
            }
            let Ok(path) = Path::from_waypoints(&[pa.to_vec(), pb.to_vec()]) else {
                continue;
            };
            edges.push(Edge { from, to, path });
        }
    }
    // The cells the start can reach.
    let mut adj = vec![Vec::new(); nodes.len()];
    for e in &edges {
        adj[e.from].push(e.to);
        adj[e.to].push(e.from);
    }
    let mut seen = vec![false; nodes.len()];
    seen[start] = true;
    let mut queue = VecDeque::from([start]);
    let mut reached = 0usize;
    while let Some(c) = queue.pop_front() {
        reached += 1;
        for &d in &adj[c] {
            if !seen[d] {
                seen[d] = true;
                queue.push_back(d);
            }
        }
    }
    if !goals.iter().any(|g| seen[*g]) {
        bad(
            format!("{at}.goal"),
            format!(
                "none of the {} cells of the goal region ({}) can be reached from the start {:?} on {name}'s lattice ({reached} of its {} cells can)",
                goals.len(),
                goal.describe(),
                nodes[start].at,
                nodes.len()
            ),
        );
        return None;
    }
    let anchor = goal.anchor();
    goals.sort_by(|x, y| {
        let d = |c: usize| (nodes[c].at[0] - anchor[0]).hypot(nodes[c].at[1] - anchor[1]);
        d(*x).total_cmp(&d(*y)).then(x.cmp(y))
    });
    Some(LatticeGraph {
        map: Roadmap {
            label: format!("{at}.lattice"),
            nodes,
            edges,
        },
        start,
        goals,
    })
}
