//! Loss vectors and the Pareto order on them (DESIGN.md §1): one loss per
//! robot, in whole stages; `a` is no worse than `b` when it is no larger in
//! every component.
//!
//! This is the one place that compares and weighs loss vectors: the solvers'
//! dominance tests ([`no_worse`]) and the weighted selection ([`weighted`])
//! call these functions rather than copies of them. Both are `#[inline]` and
//! allocate nothing, so the DP kernels inline them into their loops;
//! [`no_worse`] takes the kernels' fixed-size arrays, so both vectors have
//! the same length by type.

use std::borrow::Borrow;

/// Whether `a` is no worse than `b`: `a[i] <= b[i]` for every robot.
///
/// `a` may be stored narrower than `b`, as the roadmap DP's compact `u8`
/// copy of a state's first final label is; it is widened losslessly.
///
/// A plain counted loop on purpose: it compiles into both DP kernels as
/// their former inline tests did (cachegrind instruction counts at most
/// 0.3 % above theirs), where `zip` or `(0..N).all` forms cost one kernel or
/// the other 3-6 % more instructions.
#[inline]
pub fn no_worse<A: Copy + Into<u32>, const N: usize>(a: &[A; N], b: &[u32; N]) -> bool {
    let mut i = 0;
    while i < N {
        if a[i].into() > b[i] {
            return false;
        }
        i += 1;
    }
    true
}

/// Weighted sum Σ βᵢ·Lᵢ of a loss vector, over the shorter of `losses` and
/// `weights`, added in robot order starting from `0.0` (the order fixes the
/// rounding, so every caller gets the same bits for the same vector).
#[inline]
pub fn weighted<L: Borrow<u32>>(losses: impl IntoIterator<Item = L>, weights: &[f64]) -> f64 {
    let mut sum = 0.0;
    for (l, w) in losses.into_iter().zip(weights) {
        sum += *l.borrow() as f64 * w;
    }
    sum
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn no_worse_is_componentwise_and_reflexive() {
        assert!(no_worse(&[3u32, 5], &[3, 5]));
        assert!(no_worse(&[3u32, 4], &[3, 5]));
        assert!(!no_worse(&[3u32, 6], &[4, 5]));
        assert!(!no_worse(&[4u32, 4], &[3, 5]));
        // A narrow copy compares as its widened values.
        assert!(no_worse(&[3u8, 5], &[3, 5]));
        assert!(!no_worse(&[255u8, 0], &[254, 0]));
    }

    #[test]
    fn weighted_adds_in_robot_order_from_zero() {
        let (l, w) = ([3u32, 0, 7], [0.1, 2.0, 0.3]);
        let expected: f64 = 0.0 + 3.0 * 0.1 + 0.0 * 2.0 + 7.0 * 0.3;
        // By reference (as the command line passes a `&Vec`), by value, or lazily.
        assert_eq!(weighted(&l[..], &w).to_bits(), expected.to_bits());
        assert_eq!(weighted(l, &w).to_bits(), expected.to_bits());
        assert_eq!(weighted((0..3).map(|i| l[i]), &w).to_bits(), expected.to_bits());
        // Over the shorter of the two.
        assert_eq!(weighted(&l[..], &w[..2]), 3.0 * 0.1);
    }
}
