//! The smallest change of a curve's control points that meets linear constraints (DESIGN.md §2
//! "LCF handles"): with A the constraint rows (basis or basis-derivative weights at the handles'
//! t) and b their targets, per coordinate
//!
//! ```text
//! ΔP = Aᵀ (A Aᵀ)⁻¹ (b − A·P)
//! ```
//!
//! is the change of least Σ|ΔPⱼ|² with A·(P + ΔP) = b. The same A serves x, y and z, so the
//! k × k Gram matrix A·Aᵀ (k constraints, a few dozen at most) is decomposed once. Each row is
//! scaled to unit length first: that changes neither the constraint set nor its minimal-norm
//! solution, and keeps derivative rows (weights ~ number of spans) from inflating the condition
//! number that decides whether the constraints are independent.

use glam::DVec3;

/// Above this condition number of the (row-normalized) Gram matrix the constraints are treated
/// as dependent (DESIGN.md §2: two positions at one t, more constraints than control points).
pub const MAX_CONDITION: f64 = 1e12;

/// One linear constraint `Σ weight·P[index] = target`.
#[derive(Clone, Debug, PartialEq)]
pub struct Constraint {
    pub row: Vec<(usize, f64)>,
    pub target: DVec3,
}

/// The constraints do not determine a change: the Gram matrix is singular or nearly so.
#[derive(Clone, Debug, PartialEq)]
pub struct Dependent {
    /// Condition number of the row-normalized Gram matrix (infinite when singular).
    pub condition: f64,
    /// The constraints that take part in the dependence (indices into the list given), most
    /// involved first: the entries of the weakest eigenvector above a tenth of its largest.
    pub involved: Vec<usize>,
}

/// The constrained points P + ΔP (same length as `points`), or why no unique change exists.
pub fn minimal_norm_change(points: &[DVec3], constraints: &[Constraint]) -> Result<Vec<DVec3>, Dependent> {
    let k = constraints.len();
    if k == 0 {
        return Ok(points.to_vec());
    }
    // Normalized rows and targets.
    let rows: Vec<(Vec<(usize, f64)>, DVec3)> = constraints
        .iter()
        .map(|c| {
            let norm = c.row.iter().map(|e| e.1 * e.1).sum::<f64>().sqrt();
            let s = if norm > 0.0 { 1.0 / norm } else { 0.0 };
            (c.row.iter().map(|&(j, w)| (j, w * s)).collect(), c.target * s)
        })
        .collect();
    let mut gram = vec![vec![0.0; k]; k];
    for a in 0..k {
        for b in a..k {
            let dot: f64 = rows[a].0.iter().map(|&(j, w)| w * weight_of(&rows[b].0, j)).sum();
            gram[a][b] = dot;
            gram[b][a] = dot;
        }
    }
    let (values, vectors) = symmetric_eigen(gram);
    let (low, high) = values
        .iter()
        .enumerate()
        .fold((0, 0), |(lo, hi), (i, v)| (if *v < values[lo] { i } else { lo }, if *v > values[hi] { i } else { hi }));
    let condition = if values[low] > 0.0 { values[high] / values[low] } else { f64::INFINITY };
    if !condition.is_finite() || condition > MAX_CONDITION {
        let weakest: Vec<f64> = (0..k).map(|i| vectors[i][low].abs()).collect();
        let top = weakest.iter().copied().fold(0.0, f64::max);
        let mut involved: Vec<usize> = (0..k).filter(|&i| weakest[i] >= 0.1 * top).collect();
        involved.sort_by(|&a, &b| weakest[b].total_cmp(&weakest[a]));
        return Err(Dependent { condition, involved });
    }
    // (A Aᵀ)⁻¹ r = V Λ⁻¹ Vᵀ r.
    let solve = |r: &[DVec3]| -> Vec<DVec3> {
        let mut y = vec![DVec3::ZERO; k];
        for e in 0..k {
            let proj: DVec3 = (0..k).map(|i| r[i] * vectors[i][e]).sum::<DVec3>() / values[e];
            for i in 0..k {
                y[i] += proj * vectors[i][e];
            }
        }
        y
    };
    let mut out = points.to_vec();
    // One solve, then one refinement step on the remaining residual: the constraints are met to
    // rounding even when the Gram matrix is only moderately conditioned.
    for _ in 0..2 {
        let residual: Vec<DVec3> =
            rows.iter().map(|(row, target)| *target - row.iter().map(|&(j, w)| out[j] * w).sum::<DVec3>()).collect();
        let y = solve(&residual);
        for (i, (row, _)) in rows.iter().enumerate() {
            for &(j, w) in row {
                out[j] += y[i] * w;
            }
        }
    }
    Ok(out)
}

fn weight_of(row: &[(usize, f64)], index: usize) -> f64 {
    row.iter().find(|e| e.0 == index).map_or(0.0, |e| e.1)
}

/// Eigenvalues and eigenvectors (columns: `vectors[i][e]` is component i of vector e) of a
/// symmetric matrix by cyclic Jacobi rotations: plain, accurate to rounding relative to the
/// largest eigenvalue, and fast at the sizes handles give (k ≤ a few dozen).
fn symmetric_eigen(mut a: Vec<Vec<f64>>) -> (Vec<f64>, Vec<Vec<f64>>) {
    let n = a.len();
    let mut v: Vec<Vec<f64>> = (0..n).map(|i| (0..n).map(|j| if i == j { 1.0 } else { 0.0 }).collect()).collect();
    for _sweep in 0..64 {
        let off: f64 = (0..n)
            .flat_map(|i| (0..n).filter(move |&j| j != i).map(move |j| (i, j)))
            .map(|(i, j)| a[i][j] * a[i][j])
            .sum();
        let diag: f64 = (0..n).map(|i| a[i][i] * a[i][i]).sum();
        if off <= 1e-32 * diag || off == 0.0 {
            break;
        }
        for p in 0..n {
            for q in p + 1..n {
                if a[p][q] == 0.0 {
                    continue;
                }
                let theta = (a[q][q] - a[p][p]) / (2.0 * a[p][q]);
                let sign = if theta >= 0.0 { 1.0 } else { -1.0 };
                let t = sign / (theta.abs() + (theta * theta + 1.0).sqrt());
                let c = 1.0 / (t * t + 1.0).sqrt();
                let s = t * c;
                for k in 0..n {
                    let (akp, akq) = (a[k][p], a[k][q]);
                    a[k][p] = c * akp - s * akq;
                    a[k][q] = s * akp + c * akq;
                }
                for k in 0..n {
                    let (apk, aqk) = (a[p][k], a[q][k]);
                    a[p][k] = c * apk - s * aqk;
                    a[q][k] = s * apk + c * aqk;
                }
                for k in 0..n {
                    let (vkp, vkq) = (v[k][p], v[k][q]);
                    v[k][p] = c * vkp - s * vkq;
                    v[k][q] = s * vkp + c * vkq;
                }
            }
        }
    }
    ((0..n).map(|i| a[i][i]).collect(), v)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn apply(points: &[DVec3], c: &Constraint) -> DVec3 {
        c.row.iter().map(|&(j, w)| points[j] * w).sum()
    }

    #[test]
    fn jacobi_diagonalizes_a_known_matrix() {
        // [[2,1],[1,2]] has eigenvalues 1 and 3.
        let (mut values, _) = symmetric_eigen(vec![vec![2.0, 1.0], vec![1.0, 2.0]]);
        values.sort_by(f64::total_cmp);
        assert!((values[0] - 1.0).abs() < 1e-15 && (values[1] - 3.0).abs() < 1e-15, "{values:?}");
    }

    #[test]
    fn one_point_constraint_moves_one_point_by_the_gap() {
        let p = vec![DVec3::ZERO, DVec3::X, DVec3::X * 2.0];
        let c = Constraint { row: vec![(1, 1.0)], target: DVec3::new(1.0, 2.0, 0.0) };
        let out = minimal_norm_change(&p, &[c]).unwrap();
        assert_eq!(out[0], p[0]);
        assert_eq!(out[2], p[2]);
        assert!((out[1] - DVec3::new(1.0, 2.0, 0.0)).length() < 1e-15);
    }

    #[test]
    fn an_averaging_row_spreads_the_change_evenly() {
        // (P0 + P1)/2 = target: the least-norm change moves both points by the same amount.
        let p = vec![DVec3::ZERO, DVec3::ZERO];
        let c = Constraint { row: vec![(0, 0.5), (1, 0.5)], target: DVec3::Y };
        let out = minimal_norm_change(&p, &[c]).unwrap();
        assert!((out[0] - DVec3::Y).length() < 1e-15 && (out[1] - DVec3::Y).length() < 1e-15, "{out:?}");
    }

    #[test]
    fn met_and_minimal_against_null_space_steps() {
        let p: Vec<DVec3> = (0..6).map(|i| DVec3::new(i as f64, (i * i) as f64 * 0.1, 0.0)).collect();
        let cs = vec![
            Constraint { row: vec![(1, 0.2), (2, 0.5), (3, 0.3)], target: DVec3::new(2.0, 1.0, 0.5) },
            Constraint { row: vec![(3, -1.0), (4, 1.0)], target: DVec3::new(1.0, 0.0, 0.0) },
        ];
        let out = minimal_norm_change(&p, &cs).unwrap();
        for c in &cs {
            assert!((apply(&out, c) - c.target).length() < 1e-14);
        }
        let norm = |q: &[DVec3]| q.iter().zip(&p).map(|(a, b)| (*a - *b).length_squared()).sum::<f64>();
        // A step that keeps both constraints: moves P0 and P5 only (no row touches them), or the
        // combination (P1, P2) that keeps row 0: 0.2·2.5 − 0.5·1 = 0.
        for step in [[1.0, 0.0, 0.0, 0.0, 0.0, 0.0], [0.0, 2.5, -1.0, 0.0, 0.0, 0.0], [0.0, 0.0, 0.0, 0.0, 0.0, 1.0]] {
            let moved: Vec<DVec3> = out.iter().zip(step).map(|(q, s)| *q + DVec3::new(0.0, 0.01 * s, 0.0)).collect();
            for c in &cs {
                assert!((apply(&moved, c) - c.target).length() < 1e-12, "the step is in the null space");
            }
            assert!(norm(&moved) > norm(&out), "a null-space step grows the change");
        }
    }

    #[test]
    fn dependent_constraints_are_refused_and_named() {
        let p = vec![DVec3::ZERO; 4];
        let a = Constraint { row: vec![(0, 0.5), (1, 0.5)], target: DVec3::X };
        let other = Constraint { row: vec![(2, 1.0)], target: DVec3::Y };
        let err = minimal_norm_change(&p, &[other, a.clone(), a]).unwrap_err();
        assert!(err.condition > MAX_CONDITION);
        let mut involved = err.involved.clone();
        involved.sort_unstable();
        assert_eq!(involved, vec![1, 2]);
        // More constraints than points.
        let rows: Vec<Constraint> =
            (0..3).map(|i| Constraint { row: vec![(0, 1.0), (1, i as f64)], target: DVec3::Z }).collect();
        assert!(minimal_norm_change(&[DVec3::ZERO; 2], &rows).is_err());
    }
}
