//! Planar distances the property tests' own geometry shares: point to
//! segment, point to convex polygon, convex polygon to convex polygon.

/// Distance from point `p` to the segment `a`–`b`.
pub fn point_segment_distance(p: [f64; 2], a: [f64; 2], b: [f64; 2]) -> f64 {
    let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
    let dd = dx * dx + dy * dy;
    let u = if dd > 0.0 {
        (((p[0] - a[0]) * dx + (p[1] - a[1]) * dy) / dd).clamp(0.0, 1.0)
    } else {
        0.0
    };
    (p[0] - a[0] - u * dx).hypot(p[1] - a[1] - u * dy)
}

/// Signed distance of a point to a convex CCW polygon: negative inside, by the
/// distance to the nearest edge line.
pub fn point_polygon_sd(p: [f64; 2], poly: &[[f64; 2]]) -> f64 {
    let n = poly.len();
    let mut worst = f64::NEG_INFINITY;
    for k in 0..n {
        let (a, b) = (poly[k], poly[(k + 1) % n]);
        let (ex, ey) = (b[0] - a[0], b[1] - a[1]);
        let len = ex.hypot(ey);
        // Outward normal of a CCW edge.
        let d = ((p[0] - a[0]) * ey - (p[1] - a[1]) * ex) / len;
        worst = worst.max(d);
    }
    if worst <= 0.0 {
        return worst;
    }
    (0..n)
        .map(|k| point_segment_distance(p, poly[k], poly[(k + 1) % n]))
        .fold(f64::INFINITY, f64::min)
}

/// Signed distance of two convex polygons: the separating-axis gap over every
/// edge normal when they overlap (minus the penetration depth), the exact
/// vertex-edge distance when apart.
pub fn polygon_polygon_sd(pa: &[[f64; 2]], pb: &[[f64; 2]]) -> f64 {
    let mut sep = f64::NEG_INFINITY;
    for poly in [pa, pb] {
        let n = poly.len();
        for k in 0..n {
            let (a, b) = (poly[k], poly[(k + 1) % n]);
            let (ex, ey) = (b[0] - a[0], b[1] - a[1]);
            let len = ex.hypot(ey);
            let (nx, ny) = (ey / len, -ex / len);
            let proj = |ps: &[[f64; 2]]| {
                ps.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), p| {
                    let x = p[0] * nx + p[1] * ny;
                    (lo.min(x), hi.max(x))
                })
            };
            let (alo, ahi) = proj(pa);
            let (blo, bhi) = proj(pb);
            sep = sep.max((blo - ahi).max(alo - bhi));
        }
    }
    if sep <= 0.0 {
        return sep;
    }
    let one_way = |p: &[[f64; 2]], q: &[[f64; 2]]| {
        let m = q.len();
        p.iter()
            .flat_map(|v| (0..m).map(move |k| point_segment_distance(*v, q[k], q[(k + 1) % m])))
            .fold(f64::INFINITY, f64::min)
    };
    one_way(pa, pb).min(one_way(pb, pa))
}
