//! Loss vectors and the Pareto order on them (DESIGN.md §1): one loss per
//! robot, in whole stages; `a` is no worse than `b` when it is no larger in
//! every component, better when also smaller in one.

/// Whether `a` is no worse than `b`: `a[i] <= b[i]` for every robot.
#[inline]
pub fn no_worse(a: &[u32], b: &[u32]) -> bool {
    a.iter().zip(b).all(|(x, y)| x <= y)
}

/// Whether `a` is better than `b`: no worse, and different.
#[inline]
pub fn better(a: &[u32], b: &[u32]) -> bool {
    no_worse(a, b) && a != b
}

/// The minimal elements of `vectors` with duplicates removed, in ascending
/// lexicographic order: the loss vectors of the minimal quotient strategies.
pub fn minimal(vectors: &[Vec<u32>]) -> Vec<Vec<u32>> {
    let mut sorted: Vec<&Vec<u32>> = vectors.iter().collect();
    sorted.sort();
    let mut kept: Vec<Vec<u32>> = Vec::new();
    for v in sorted {
        if !kept.iter().any(|k| no_worse(k, v)) {
            kept.push(v.clone());
        }
    }
    kept
}

/// Weighted sum Σ βᵢ·Lᵢ of a loss vector.
#[inline]
pub fn weighted(losses: &[u32], weights: &[f64]) -> f64 {
    losses.iter().zip(weights).map(|(l, w)| *l as f64 * w).sum()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn minimal_drops_dominated_and_duplicate_vectors() {
        let v = vec![
            vec![3, 5],
            vec![4, 4],
            vec![3, 6],
            vec![4, 4],
            vec![5, 3],
            vec![6, 6],
        ];
        assert_eq!(minimal(&v), vec![vec![3, 5], vec![4, 4], vec![5, 3]]);
    }
}
