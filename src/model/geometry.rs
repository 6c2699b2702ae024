//! Robot bodies, poses along paths, and continuous collision checks of stage
//! motions in both collision models (docs/design.md, "The model").
//!
//! Every check is exact or conservative: a motion reported clear never lets two
//! interiors overlap by more than `2 * TOUCH_TOLERANCE` at any instant.
//! Translating bodies are checked exactly through the convex region they sweep;
//! rotating bodies by conservative advancement on a Lipschitz bound of their
//! signed distance (1-D over a shared clock, 2-D over independent clocks).
//! Advancement that would need more than a fixed budget of steps (sliding
//! contact of rotating bodies) reports a collision rather than guess.

use parry2d_f64::query;
use parry2d_f64::shape::{Ball, Capsule, ConvexPolygon, Shape as ParryShape};
use serde::{Deserialize, Serialize};

use crate::model::math::{isometry, Isometry, Point, Real, Vector, TOUCH_TOLERANCE};

/// Conservative advancement gives up (and reports a collision) after this many steps.
const MAX_ADVANCE_STEPS: usize = 20_000;
/// Two-clock branch and bound gives up (and reports a collision) after this many boxes.
const MAX_BOXES: usize = 200_000;

/// A robot body in its own frame.
#[derive(Clone, Debug)]
pub struct Shape {
    kind: ShapeKind,
    /// Largest distance of any body point from the reference point.
    reach: Real,
}

#[derive(Clone, Debug)]
enum ShapeKind {
    Disc(Ball),
    Polygon(ConvexPolygon),
}

impl Shape {
    /// A disc of the given radius centred on the reference point.
    pub(crate) fn disc(radius: Real) -> Shape {
        Shape {
            kind: ShapeKind::Disc(Ball::new(radius)),
            reach: radius,
        }
    }

    /// A convex polygon from counter-clockwise vertices, or why not.
    pub(crate) fn convex_polygon(vertices: &[[Real; 2]]) -> Result<Shape, PolygonError> {
        if vertices.len() < 3 {
            return Err(PolygonError::TooFewVertices {
                count: vertices.len(),
            });
        }
        if let Some(k) = vertices
            .iter()
            .position(|v| !(v[0].is_finite() && v[1].is_finite()))
        {
            return Err(PolygonError::NotFinite {
                vertex: k,
                at: vertices[k],
            });
        }
        let n = vertices.len();
        let mut area2 = 0.0;
        for k in 0..n {
            let a = vertices[k];
            let b = vertices[(k + 1) % n];
            area2 += a[0] * b[1] - b[0] * a[1];
        }
        let scale = vertices
            .iter()
            .map(|v| v[0].abs().max(v[1].abs()))
            .fold(0.0, Real::max);
        if area2.abs() <= 1e-12 * scale * scale {
            return Err(PolygonError::ZeroArea);
        }
        if area2 < 0.0 {
            return Err(PolygonError::Clockwise);
        }
        for k in 0..n {
            let a = vertices[(k + n - 1) % n];
            let b = vertices[k];
            let c = vertices[(k + 1) % n];
            let cross = (b[0] - a[0]) * (c[1] - b[1]) - (b[1] - a[1]) * (c[0] - b[0]);
            if cross < -1e-12 * scale * scale {
                return Err(PolygonError::NotConvex {
                    vertex: k,
                    at: vertices[k],
                });
            }
        }
        // Left turns everywhere are not enough: a star turns left at every
        // vertex too, but winds around more than once.
        let mut turning = 0.0;
        for k in 0..n {
            let a = vertices[(k + n - 1) % n];
            let b = vertices[k];
            let c = vertices[(k + 1) % n];
            let (e1, e2) = ((b[0] - a[0], b[1] - a[1]), (c[0] - b[0], c[1] - b[1]));
            turning += (e1.0 * e2.1 - e1.1 * e2.0).atan2(e1.0 * e2.0 + e1.1 * e2.1);
        }
        if turning > 2.0 * std::f64::consts::PI + 1e-6 {
            return Err(PolygonError::SelfIntersecting);
        }
        let points: Vec<Point> = vertices.iter().map(|v| Point::new(v[0], v[1])).collect();
        let poly = ConvexPolygon::from_convex_polyline(points).ok_or(PolygonError::Degenerate)?;
        let reach = poly.points().iter().map(|p| p.coords.norm()).fold(0.0, Real::max);
        Ok(Shape {
            kind: ShapeKind::Polygon(poly),
            reach,
        })
    }

    /// Largest distance of a body point from the reference point.
    pub(crate) fn reach(&self) -> Real {
        self.reach
    }

    /// The disc radius, if this is a disc.
    pub(crate) fn disc_radius(&self) -> Option<Real> {
        match &self.kind {
            ShapeKind::Disc(b) => Some(b.radius),
            ShapeKind::Polygon(_) => None,
        }
    }

    /// The polygon's vertices in the robot's frame (empty for a disc).
    pub(crate) fn polygon_vertices(&self) -> Vec<[Real; 2]> {
        match &self.kind {
            ShapeKind::Disc(_) => Vec::new(),
            ShapeKind::Polygon(p) => p.points().iter().map(|p| [p.x, p.y]).collect(),
        }
    }

    fn parry(&self) -> &dyn ParryShape {
        match &self.kind {
            ShapeKind::Disc(b) => b,
            ShapeKind::Polygon(p) => p,
        }
    }

    /// Whether the body's placement depends on its heading (discs do not).
    fn turns(&self) -> bool {
        matches!(self.kind, ShapeKind::Polygon(_))
    }

    /// The convex region the body sweeps translating by `delta` from `pose`,
    /// with the placement to use it at.
    fn swept(&self, pose: &Pose, delta: Vector) -> (Box<dyn ParryShape>, Isometry) {
        match &self.kind {
            ShapeKind::Disc(b) => {
                let a = Point::new(pose.x, pose.y);
                (
                    Box::new(Capsule::new(a, a + delta, b.radius)),
                    Isometry::identity(),
                )
            }
            ShapeKind::Polygon(p) => {
                let iso = pose.isometry();
                let mut pts: Vec<Point> = p.points().iter().map(|q| iso * q).collect();
                let moved: Vec<Point> = pts.iter().map(|q| q + delta).collect();
                pts.extend(moved);
                match ConvexPolygon::from_convex_hull(&pts) {
                    Some(hull) => (Box::new(hull), Isometry::identity()),
                    // A hull that degenerates cannot happen for a polygon of positive area;
                    // fall back to the body itself at its start, which the caller widens.
                    None => (Box::new(p.clone()), iso),
                }
            }
        }
    }
}

/// A robot placement: position and heading.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Pose {
    /// Metres.
    pub x: Real,
    /// Metres.
    pub y: Real,
    /// Radians.
    pub theta: Real,
}

impl Pose {
    /// The rigid placement of this pose.
    pub(crate) fn isometry(&self) -> Isometry {
        isometry(self.x, self.y, self.theta)
    }

    /// `[x, y, theta]`.
    pub fn to_array(&self) -> [Real; 3] {
        [self.x, self.y, self.theta]
    }
}

/// A fixed path: a polyline with a heading at every waypoint.
#[derive(Clone, Debug)]
pub struct Path {
    points: Vec<Point>,
    headings: Vec<Real>,
    /// Arc length at each waypoint.
    arc: Vec<Real>,
}

impl Path {
    /// Builds a path from `[x, y]` / `[x, y, theta]` waypoints, or says which
    /// waypoint (if any) is wrong and why.
    pub(crate) fn from_waypoints(waypoints: &[Vec<Real>]) -> Result<Path, (Option<usize>, String)> {
        if waypoints.len() < 2 {
            return Err((
                None,
                format!("needs at least two waypoints, got {}", waypoints.len()),
            ));
        }
        let mut points = Vec::with_capacity(waypoints.len());
        let mut headings = Vec::with_capacity(waypoints.len());
        let mut arc = Vec::with_capacity(waypoints.len());
        for (k, w) in waypoints.iter().enumerate() {
            if w.len() != 2 && w.len() != 3 {
                return Err((
                    Some(k),
                    format!("a waypoint is [x, y] or [x, y, theta], got {} numbers", w.len()),
                ));
            }
            if let Some(bad) = w.iter().find(|v| !v.is_finite()) {
                return Err((Some(k), format!("must be finite numbers, got {bad}")));
            }
            let p = Point::new(w[0], w[1]);
            let s = match points.last() {
                None => 0.0,
                Some(q) => {
                    let q: &Point = q;
                    let d: Real = (p - q).norm();
                    if d <= 1e-12 {
                        return Err((
                            Some(k),
                            format!("repeats waypoint {} (a zero-length segment)", k - 1),
                        ));
                    }
                    arc[k - 1] + d
                }
            };
            points.push(p);
            headings.push(w.get(2).copied().unwrap_or(0.0));
            arc.push(s);
        }
        let length = arc[arc.len() - 1];
        if !length.is_finite() {
            return Err((None, format!("its length is not a finite number ({length})")));
        }
        Ok(Path {
            points,
            headings,
            arc,
        })
    }

    /// Total arc length in metres.
    pub fn length(&self) -> Real {
        self.arc[self.arc.len() - 1]
    }

    /// The waypoints as `[x, y, theta]`.
    pub(crate) fn waypoints(&self) -> Vec<[Real; 3]> {
        self.points
            .iter()
            .zip(&self.headings)
            .map(|(p, h)| [p.x, p.y, *h])
            .collect()
    }

    fn segment_at(&self, s: Real) -> usize {
        // Last waypoint index k with arc[k] <= s, limited to a real segment.
        let k = self.arc.partition_point(|a| *a <= s);
        k.saturating_sub(1).min(self.points.len() - 2)
    }

    /// The pose at arc length `s` (clamped to the path).
    pub fn pose_at(&self, s: Real) -> Pose {
        let s = s.clamp(0.0, self.length());
        let k = self.segment_at(s);
        let len = self.arc[k + 1] - self.arc[k];
        let u = ((s - self.arc[k]) / len).clamp(0.0, 1.0);
        let p = self.points[k] + (self.points[k + 1] - self.points[k]) * u;
        let theta = self.headings[k] + (self.headings[k + 1] - self.headings[k]) * u;
        Pose {
            x: p.x,
            y: p.y,
            theta,
        }
    }

    /// The arc length in `[lo, hi]` of the point of the path nearest to
    /// `(x, y)`: where a robot seen there is along that stretch.
    pub fn nearest_arc(&self, x: Real, y: Real, lo: Real, hi: Real) -> Real {
        let (lo, hi) = (lo.clamp(0.0, self.length()), hi.clamp(0.0, self.length()));
        let q = Point::new(x, y);
        let mut best = (Real::INFINITY, lo);
        for k in self.segment_at(lo)..=self.segment_at(hi) {
            let (a, b) = (self.points[k], self.points[k + 1]);
            let len = self.arc[k + 1] - self.arc[k];
            let u = ((q - a).dot(&(b - a)) / (len * len)).clamp(0.0, 1.0);
            let s = (self.arc[k] + u * len).clamp(lo, hi);
            let p = self.pose_at(s);
            let d = (Point::new(p.x, p.y) - q).norm();
            if d < best.0 {
                best = (d, s);
            }
        }
        best.1
    }

    /// Pose at the start of the path.
    pub(crate) fn start_pose(&self) -> Pose {
        self.pose_at(0.0)
    }

    /// Pose at the end of the path.
    pub(crate) fn end_pose(&self) -> Pose {
        self.pose_at(self.length())
    }
}

/// One stretch of a stage motion over stage time `t0..t1` (stage time runs
/// 0..1 across the stage): the reference point moves at constant velocity
/// `v` and the heading turns at constant rate `w`, both per unit stage time.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Piece {
    /// Start, in stage time.
    pub t0: Real,
    /// End, in stage time.
    pub t1: Real,
    /// Pose at `t0`.
    pub start: Pose,
    /// Velocity of the reference point (metres per stage).
    pub v: Vector,
    /// Turn rate (radians per stage).
    pub w: Real,
}

impl Piece {
    /// Pose at stage time `t` (inside `t0..t1`).
    pub(crate) fn at(&self, t: Real) -> Pose {
        let dt = t - self.t0;
        Pose {
            x: self.start.x + self.v.x * dt,
            y: self.start.y + self.v.y * dt,
            theta: self.start.theta + self.w * dt,
        }
    }

    fn translates_only(&self, shape: &Shape) -> bool {
        self.w == 0.0 || !shape.turns()
    }

    /// Bound on the speed of any body point (metres per stage).
    fn point_speed(&self, shape: &Shape) -> Real {
        self.v.norm()
            + if shape.turns() {
                self.w.abs() * shape.reach
            } else {
                0.0
            }
    }

    /// A circle holding the reference point over the whole piece.
    fn circle(&self) -> (Point, Real) {
        let a = Point::new(self.start.x, self.start.y);
        let d = self.v * (self.t1 - self.t0);
        (a + d * 0.5, d.norm() * 0.5)
    }
}

/// What a robot does during one stage: a chain of pieces covering stage time 0..1.
#[derive(Clone, Debug)]
pub struct Motion {
    pieces: Vec<Piece>,
    center: Point,
    radius: Real,
}

impl Motion {
    /// A circle holding the reference point throughout the stage: its
    /// centre and radius (the body stays within radius + reach of the centre).
    pub(crate) fn bounds(&self) -> (Point, Real) {
        (self.center, self.radius)
    }

    /// Holding still at `pose` for the whole stage.
    pub(crate) fn stationary(pose: Pose) -> Motion {
        Motion {
            pieces: vec![Piece {
                t0: 0.0,
                t1: 1.0,
                start: pose,
                v: Vector::zeros(),
                w: 0.0,
            }],
            center: Point::new(pose.x, pose.y),
            radius: 0.0,
        }
    }

    /// Moving along `path` from arc length `s0` to `s1` covering `per_stage`
    /// metres of arc per stage (speed × dt), then waiting if it arrives early.
    /// Corners and heading changes inside the stage split it into pieces.
    pub(crate) fn along(path: &Path, s0: Real, s1: Real, per_stage: Real) -> Motion {
        let mut cuts = vec![s0];
        for &a in &path.arc {
            if a > s0 + 1e-12 && a < s1 - 1e-12 {
                cuts.push(a);
            }
        }
        cuts.push(s1);
        let mut pieces = Vec::with_capacity(cuts.len());
        let mut lo = Point::new(Real::INFINITY, Real::INFINITY);
        let mut hi = Point::new(Real::NEG_INFINITY, Real::NEG_INFINITY);
        for win in cuts.windows(2) {
            let (a, b) = (win[0], win[1]);
            let pa = path.pose_at(a);
            let k = path.segment_at(0.5 * (a + b));
            let seg = path.points[k + 1] - path.points[k];
            let seg_len = path.arc[k + 1] - path.arc[k];
            let dir = seg / seg_len;
            let turn = (path.headings[k + 1] - path.headings[k]) / seg_len;
            let t0 = (a - s0) / per_stage;
            let t1 = ((b - s0) / per_stage).min(1.0);
            pieces.push(Piece {
                t0,
                t1,
                start: pa,
                v: dir * per_stage,
                w: turn * per_stage,
            });
            for p in [pa, path.pose_at(b)] {
                lo = Point::new(lo.x.min(p.x), lo.y.min(p.y));
                hi = Point::new(hi.x.max(p.x), hi.y.max(p.y));
            }
        }
        let end = path.pose_at(s1);
        let last_t = pieces.last().map(|p| p.t1).unwrap_or(0.0);
        if last_t < 1.0 {
            pieces.push(Piece {
                t0: last_t,
                t1: 1.0,
                start: end,
                v: Vector::zeros(),
                w: 0.0,
            });
        }
        if lo.x > hi.x {
            lo = Point::new(end.x, end.y);
            hi = lo;
        }
        let center = Point::from((lo.coords + hi.coords) * 0.5);
        let mut radius: Real = 0.0;
        for p in &pieces {
            for q in [p.start, p.at(p.t1)] {
                radius = radius.max((Point::new(q.x, q.y) - center).norm());
            }
        }
        Motion {
            pieces,
            center,
            radius,
        }
    }

    fn piece_at(&self, t: Real) -> &Piece {
        self.pieces
            .iter()
            .find(|p| t <= p.t1)
            .unwrap_or(&self.pieces[self.pieces.len() - 1])
    }

    fn is_stationary(&self) -> bool {
        self.pieces.len() == 1 && self.pieces[0].v == Vector::zeros() && self.pieces[0].w == 0.0
    }
}

/// Counts of geometric work done by the checks.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct CheckStats {
    /// Signed-distance evaluations (narrow phase).
    pub distance_queries: u64,
    /// Checks settled by bounding circles alone.
    pub culled: u64,
}

impl CheckStats {
    /// Adds another tally into this one.
    pub(crate) fn add(&mut self, other: &CheckStats) {
        self.distance_queries += other.distance_queries;
        self.culled += other.culled;
    }
}

/// Signed distance between two placed bodies: positive when apart, negative
/// by the penetration depth when their interiors overlap.
pub fn signed_distance(a: &Shape, pa: &Pose, b: &Shape, pb: &Pose) -> Real {
    if let (Some(ra), Some(rb)) = (a.disc_radius(), b.disc_radius()) {
        return ((pa.x - pb.x).powi(2) + (pa.y - pb.y).powi(2)).sqrt() - ra - rb;
    }
    placed_distance(a.parry(), &pa.isometry(), b.parry(), &pb.isometry())
}

fn placed_distance(a: &dyn ParryShape, ia: &Isometry, b: &dyn ParryShape, ib: &Isometry) -> Real {
    match query::distance(ia, a, ib, b) {
        Ok(d) if d > 1e-12 => d,
        Ok(_) => match query::contact(ia, a, ib, b, 0.0) {
            Ok(Some(c)) => c.dist.min(0.0),
            Ok(None) => 0.0,
            Err(_) => Real::NEG_INFINITY,
        },
        Err(_) => Real::NEG_INFINITY,
    }
}

/// Whether two bodies at fixed poses are clear of each other (touching allowed).
pub fn static_clear(a: &Shape, pa: &Pose, b: &Shape, pb: &Pose) -> bool {
    signed_distance(a, pa, b, pb) >= -TOUCH_TOLERANCE
}

fn circles_apart(ca: Point, ra: Real, cb: Point, rb: Real) -> bool {
    (ca - cb).norm() > ra + rb + TOUCH_TOLERANCE
}

/// Whether two robots performing `ma` and `mb` in the same clock (the
/// `synchronous` model) stay clear at every instant of the stage.
pub(crate) fn sync_clear(a: &Shape, ma: &Motion, b: &Shape, mb: &Motion, stats: &mut CheckStats) -> bool {
    if circles_apart(ma.center, ma.radius + a.reach, mb.center, mb.radius + b.reach) {
        stats.culled += 1;
        return true;
    }
    let mut cuts: Vec<Real> = Vec::with_capacity(ma.pieces.len() + mb.pieces.len() + 1);
    cuts.push(0.0);
    cuts.extend(ma.pieces.iter().map(|p| p.t1));
    cuts.extend(mb.pieces.iter().map(|p| p.t1));
    cuts.sort_by(|x, y| x.total_cmp(y));
    cuts.dedup_by(|x, y| (*x - *y).abs() <= 1e-15);
    for win in cuts.windows(2) {
        let (t0, t1) = (win[0], win[1]);
        if t1 - t0 <= 1e-15 {
            continue;
        }
        let mid = 0.5 * (t0 + t1);
        let (pa, pb) = (ma.piece_at(mid), mb.piece_at(mid));
        if !sync_interval_clear(a, pa, b, pb, t0, t1, stats) {
            return false;
        }
    }
    true
}

fn sync_interval_clear(
    a: &Shape,
    pa: &Piece,
    b: &Shape,
    pb: &Piece,
    t0: Real,
    t1: Real,
    stats: &mut CheckStats,
) -> bool {
    let a0 = pa.at(t0);
    let b0 = pb.at(t0);
    let rel = (pa.v - pb.v) * (t1 - t0);
    // Reference points relative to each other move along a segment; cull on it.
    let r0 = Vector::new(a0.x - b0.x, a0.y - b0.y);
    let closest = segment_min_norm(r0, rel);
    if closest > a.reach + b.reach + TOUCH_TOLERANCE {
        stats.culled += 1;
        return true;
    }
    if pa.translates_only(a) && pb.translates_only(b) {
        stats.distance_queries += 1;
        if let (Some(ra), Some(rb)) = (a.disc_radius(), b.disc_radius()) {
            return closest - ra - rb >= -TOUCH_TOLERANCE;
        }
        // In B's frame of motion, A translates by `rel`: the region it sweeps is convex.
        let (swept, at) = a.swept(&a0, rel);
        return placed_distance(swept.as_ref(), &at, b.parry(), &b0.isometry()) >= -TOUCH_TOLERANCE;
    }
    let lip = (pa.v - pb.v).norm()
        + if a.turns() { pa.w.abs() * a.reach } else { 0.0 }
        + if b.turns() { pb.w.abs() * b.reach } else { 0.0 };
    advance_1d(
        |t| signed_distance(a, &pa.at(t), b, &pb.at(t)),
        t0,
        t1,
        lip,
        stats,
    )
}

/// Whether the regions two robots sweep during `ma` and `mb` are clear of
/// each other whatever their relative timing (the `delay_robust` model).
pub(crate) fn swept_clear(a: &Shape, ma: &Motion, b: &Shape, mb: &Motion, stats: &mut CheckStats) -> bool {
    if circles_apart(ma.center, ma.radius + a.reach, mb.center, mb.radius + b.reach) {
        stats.culled += 1;
        return true;
    }
    if ma.is_stationary() || mb.is_stationary() {
        // Timing does not matter when one of them holds still.
        return sync_clear(a, ma, b, mb, stats);
    }
    for pa in &ma.pieces {
        for pb in &mb.pieces {
            let (ca, ra) = pa.circle();
            let (cb, rb) = pb.circle();
            if circles_apart(ca, ra + a.reach, cb, rb + b.reach) {
                stats.culled += 1;
                continue;
            }
            if !swept_pieces_clear(a, pa, b, pb, stats) {
                return false;
            }
        }
    }
    true
}

fn swept_pieces_clear(a: &Shape, pa: &Piece, b: &Shape, pb: &Piece, stats: &mut CheckStats) -> bool {
    if pa.translates_only(a) && pb.translates_only(b) {
        stats.distance_queries += 1;
        let da = pa.v * (pa.t1 - pa.t0);
        let db = pb.v * (pb.t1 - pb.t0);
        if let (Some(ra), Some(rb)) = (a.disc_radius(), b.disc_radius()) {
            let d = segment_segment_distance(
                Point::new(pa.start.x, pa.start.y),
                da,
                Point::new(pb.start.x, pb.start.y),
                db,
            );
            return d - ra - rb >= -TOUCH_TOLERANCE;
        }
        let (sa, ia) = a.swept(&pa.start, da);
        let (sb, ib) = b.swept(&pb.start, db);
        return placed_distance(sa.as_ref(), &ia, sb.as_ref(), &ib) >= -TOUCH_TOLERANCE;
    }
    let la = pa.point_speed(a);
    let lb = pb.point_speed(b);
    let mut boxes = vec![(pa.t0, pa.t1, pb.t0, pb.t1)];
    let mut seen = 0usize;
    while let Some((a0, a1, b0, b1)) = boxes.pop() {
        seen += 1;
        if seen > MAX_BOXES {
            return false;
        }
        let (ac, bc) = (0.5 * (a0 + a1), 0.5 * (b0 + b1));
        stats.distance_queries += 1;
        let d = signed_distance(a, &pa.at(ac), b, &pb.at(bc));
        if d < -TOUCH_TOLERANCE {
            return false;
        }
        let (ea, eb) = (la * 0.5 * (a1 - a0), lb * 0.5 * (b1 - b0));
        if d - ea - eb >= -2.0 * TOUCH_TOLERANCE {
            continue;
        }
        if ea >= eb {
            boxes.push((a0, ac, b0, b1));
            boxes.push((ac, a1, b0, b1));
        } else {
            boxes.push((a0, a1, b0, bc));
            boxes.push((a0, a1, bc, b1));
        }
    }
    true
}

/// Conservative advancement of `f` over `t0..t1`, `lip` bounding |f'|:
/// true when `f` stays above `-2 * TOUCH_TOLERANCE` throughout.
fn advance_1d(f: impl Fn(Real) -> Real, t0: Real, t1: Real, lip: Real, stats: &mut CheckStats) -> bool {
    let mut t = t0;
    for _ in 0..MAX_ADVANCE_STEPS {
        stats.distance_queries += 1;
        let d = f(t);
        if d < -TOUCH_TOLERANCE {
            return false;
        }
        if lip <= 0.0 {
            return true;
        }
        t += (d + 2.0 * TOUCH_TOLERANCE) / lip;
        if t >= t1 {
            stats.distance_queries += 1;
            return f(t1) >= -TOUCH_TOLERANCE;
        }
    }
    false
}

/// Smallest |r0 + u·d| for u in 0..1.
fn segment_min_norm(r0: Vector, d: Vector) -> Real {
    let dd = d.norm_squared();
    let u = if dd > 0.0 {
        (-r0.dot(&d) / dd).clamp(0.0, 1.0)
    } else {
        0.0
    };
    (r0 + d * u).norm()
}

/// Distance between segments `p..p+d` and `q..q+e`.
pub(crate) fn segment_segment_distance(p: Point, d: Vector, q: Point, e: Vector) -> Real {
    // Minimum of |(p - q) + u d - v e| over the unit square: either interior
    // (segments cross) or on one of the four edges.
    let r = p - q;
    let cross = d.perp(&e);
    if cross.abs() > 1e-300 {
        let u = (e.perp(&r)) / cross;
        let v = (d.perp(&r)) / cross;
        if (0.0..=1.0).contains(&u) && (0.0..=1.0).contains(&v) {
            return 0.0;
        }
    }
    let a = segment_min_norm(r, -e); // u = 0
    let b = segment_min_norm(r + d, -e); // u = 1
    let c = segment_min_norm(r, d); // v = 0
    let g = segment_min_norm(r - e, d); // v = 1
    a.min(b).min(c).min(g)
}

/// Why vertices do not make a convex, counter-clockwise polygon.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum PolygonError {
    /// Fewer than three vertices.
    #[error("a polygon needs at least 3 vertices, got {count}")]
    TooFewVertices {
        /// Vertices given.
        count: usize,
    },
    /// A coordinate is NaN or infinite.
    #[error("vertex {vertex} is not a finite point: {at:?}")]
    NotFinite {
        /// Which vertex.
        vertex: usize,
        /// Its coordinates.
        at: [Real; 2],
    },
    /// The vertices enclose no area.
    #[error("the polygon has zero area")]
    ZeroArea,
    /// The vertices run clockwise.
    #[error("vertices run clockwise; they must be counter-clockwise")]
    Clockwise,
    /// A right turn at a vertex.
    #[error("the polygon is not convex at vertex {vertex} {at:?}")]
    NotConvex {
        /// Which vertex.
        vertex: usize,
        /// Its coordinates.
        at: [Real; 2],
    },
    /// The edges wind around more than once.
    #[error("the polygon crosses itself (its edges wind around more than once)")]
    SelfIntersecting,
    /// parry could not make a convex polygon of the points.
    #[error("the polygon is degenerate")]
    Degenerate,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn segment_distance_of_crossing_and_parallel_segments() {
        let d = segment_segment_distance(
            Point::new(0.0, 0.0),
            Vector::new(2.0, 0.0),
            Point::new(1.0, -1.0),
            Vector::new(0.0, 2.0),
        );
        assert_eq!(d, 0.0);
        let d = segment_segment_distance(
            Point::new(0.0, 0.0),
            Vector::new(2.0, 0.0),
            Point::new(0.0, 1.5),
            Vector::new(2.0, 0.0),
        );
        assert!((d - 1.5).abs() < 1e-12);
        let d = segment_segment_distance(
            Point::new(0.0, 0.0),
            Vector::new(1.0, 0.0),
            Point::new(3.0, 4.0),
            Vector::new(0.0, 1.0),
        );
        assert!((d - (4.0f64 + 16.0).sqrt()).abs() < 1e-12);
    }

    #[test]
    fn advancement_finds_a_dip_below_zero() {
        let mut s = CheckStats::default();
        // f(t) = |t - 0.5| - 0.01 dips below zero around t = 0.5.
        assert!(!advance_1d(|t| (t - 0.5).abs() - 0.01, 0.0, 1.0, 1.0, &mut s));
        assert!(advance_1d(|t| (t - 0.5).abs() + 0.01, 0.0, 1.0, 1.0, &mut s));
    }
}
