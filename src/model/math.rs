//! The one place that fixes paracord's geometry types.
//!
//! Everything else names `Real`, `Point`, `Vector` and `Isometry` from here,
//! so moving to 3-D (parry3d) or to another precision touches this module only.

pub(crate) use parry2d_f64::math::Real;

/// A point in the plane (metres).
pub(crate) type Point = parry2d_f64::math::Point<Real>;
/// A displacement or velocity in the plane.
pub(crate) type Vector = parry2d_f64::math::Vector<Real>;
/// A rigid placement of a robot: translation and heading.
pub(crate) type Isometry = parry2d_f64::math::Isometry<Real>;

/// Interiors that overlap by less than this many metres count as touching,
/// not as a collision. Continuous checks guarantee that a transition they
/// call free never overlaps by more than `2 * TOUCH_TOLERANCE`.
pub(crate) const TOUCH_TOLERANCE: Real = 5e-8;

/// Builds the placement of a robot whose reference point is at `(x, y)` with heading `theta`.
pub(crate) fn isometry(x: Real, y: Real, theta: Real) -> Isometry {
    Isometry::new(Vector::new(x, y), theta)
}
