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
    let (values, vectors) = decompose(gram)?;
    let mut out = points.to_vec();
    // One solve, then one refinement step on the remaining residual: the constraints are met to
    // rounding even when the Gram matrix is only moderately conditioned.
    for _ in 0..2 {
        let residual: Vec<DVec3> =
            rows.iter().map(|(row, target)| *target - row.iter().map(|&(j, w)| out[j] * w).sum::<DVec3>()).collect();
        let y = apply_inverse(&values, &vectors, &residual);
        for (i, (row, _)) in rows.iter().enumerate() {
            for &(j, w) in row {
                out[j] += y[i] * w;
            }
        }
    }
    Ok(out)
}

/// The least-norm y with B·y = d for dense rows B (what [`minimal_norm_change`] does for sparse
/// ones, from y = 0): rows normalized, the Gram matrix decomposed, one refinement step.
fn minimal_norm_dense(rows: &[Vec<f64>], targets: &[DVec3]) -> Result<Vec<DVec3>, Dependent> {
    let k = rows.len();
    let n = rows.first().map_or(0, Vec::len);
    let scaled: Vec<(Vec<f64>, DVec3)> = rows
        .iter()
        .zip(targets)
        .map(|(r, &t)| {
            let norm = r.iter().map(|w| w * w).sum::<f64>().sqrt();
            let s = if norm > 0.0 { 1.0 / norm } else { 0.0 };
            (r.iter().map(|w| w * s).collect(), t * s)
        })
        .collect();
    let dot = |a: &[f64], b: &[f64]| a.iter().zip(b).map(|(x, y)| x * y).sum::<f64>();
    let mut gram = vec![vec![0.0; k]; k];
    for a in 0..k {
        for b in a..k {
            let d = dot(&scaled[a].0, &scaled[b].0);
            gram[a][b] = d;
            gram[b][a] = d;
        }
    }
    // Dense Gram matrices come from the smooth solve, whose every row reaches every point: a
    // Cholesky factor solves them in O(k³/6), with the condition estimated from the extreme
    // eigenvalues (power and inverse iteration). Only a matrix near the refusal bound, or one the
    // factor fails on, goes through the Jacobi decomposition, which decides and names the rows.
    let solver = match cholesky_checked(&gram) {
        Some(l) if estimated_condition(&gram, &l) < MAX_CONDITION * 1e-2 => GramSolver::Cholesky(l),
        _ => {
            let (values, vectors) = decompose(gram)?;
            GramSolver::Eigen(values, vectors)
        }
    };
    let mut out = vec![DVec3::ZERO; n];
    for _ in 0..2 {
        let residual: Vec<DVec3> = scaled
            .iter()
            .map(|(row, target)| *target - row.iter().zip(&out).map(|(w, p)| *p * *w).sum::<DVec3>())
            .collect();
        let y = match &solver {
            GramSolver::Cholesky(l) => backward(l, &forward_vec(l, &residual)),
            GramSolver::Eigen(values, vectors) => apply_inverse(values, vectors, &residual),
        };
        for (i, (row, _)) in scaled.iter().enumerate() {
            for (o, w) in out.iter_mut().zip(row) {
                *o += y[i] * *w;
            }
        }
    }
    Ok(out)
}

/// How a dense Gram system is solved (see [`minimal_norm_dense`]).
enum GramSolver {
    Cholesky(Vec<Vec<f64>>),
    Eigen(Vec<f64>, Vec<Vec<f64>>),
}

/// The Cholesky factor of a symmetric matrix, or `None` where a pivot is not positive.
fn cholesky_checked(q: &[Vec<f64>]) -> Option<Vec<Vec<f64>>> {
    let n = q.len();
    let mut l = vec![vec![0.0; n]; n];
    for i in 0..n {
        for j in 0..=i {
            let sum: f64 = (0..j).map(|k| l[i][k] * l[j][k]).sum();
            if i == j {
                let d = q[i][i] - sum;
                if d.is_nan() || d <= 0.0 {
                    return None;
                }
                l[i][j] = d.sqrt();
            } else {
                l[i][j] = (q[i][j] - sum) / l[j][j];
            }
        }
    }
    Some(l)
}

/// λmax/λmin of the SPD matrix `q` (factor `l`), from 40 steps of power and inverse iteration:
/// close enough to tell a matrix far from the refusal bound.
fn estimated_condition(q: &[Vec<f64>], l: &[Vec<f64>]) -> f64 {
    let n = q.len();
    let normalize = |v: &mut Vec<f64>| {
        let norm = v.iter().map(|x| x * x).sum::<f64>().sqrt();
        v.iter_mut().for_each(|x| *x /= norm.max(f64::MIN_POSITIVE));
    };
    let multiply =
        |v: &[f64]| -> Vec<f64> { q.iter().map(|row| row.iter().zip(v).map(|(a, b)| a * b).sum()).collect() };
    let rayleigh = |v: &[f64]| multiply(v).iter().zip(v).map(|(a, b)| a * b).sum::<f64>();
    let start: Vec<f64> = (0..n).map(|i| 1.0 + 0.1 * ((i * 7 + 3) % 11) as f64).collect();
    let (mut high, mut low) = (start.clone(), start);
    normalize(&mut high);
    normalize(&mut low);
    for _ in 0..40 {
        high = multiply(&high);
        normalize(&mut high);
        let as_vec3: Vec<DVec3> = low.iter().map(|&x| DVec3::new(x, 0.0, 0.0)).collect();
        low = backward(l, &forward_vec(l, &as_vec3)).iter().map(|v| v.x).collect();
        normalize(&mut low);
    }
    rayleigh(&high) / rayleigh(&low).max(f64::MIN_POSITIVE)
}

/// L⁻¹·r for 3-vector right-hand sides.
fn forward_vec(l: &[Vec<f64>], r: &[DVec3]) -> Vec<DVec3> {
    let mut x = r.to_vec();
    for i in 0..x.len() {
        let sum: DVec3 = (0..i).map(|k| x[k] * l[i][k]).sum();
        x[i] = (x[i] - sum) / l[i][i];
    }
    x
}

/// The eigen-decomposition of a (row-normalized) Gram matrix, or the dependence it shows:
/// refused above [`MAX_CONDITION`], naming the rows of the weakest direction.
fn decompose(gram: Vec<Vec<f64>>) -> Result<(Vec<f64>, Vec<Vec<f64>>), Dependent> {
    let k = gram.len();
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
    Ok((values, vectors))
}

/// (A Aᵀ)⁻¹ r = V Λ⁻¹ Vᵀ r.
fn apply_inverse(values: &[f64], vectors: &[Vec<f64>], r: &[DVec3]) -> Vec<DVec3> {
    let k = values.len();
    let mut y = vec![DVec3::ZERO; k];
    for e in 0..k {
        let proj: DVec3 = (0..k).map(|i| r[i] * vectors[i][e]).sum::<DVec3>() / values[e];
        for i in 0..k {
            y[i] += proj * vectors[i][e];
        }
    }
    y
}

/// How a change ΔP of the control points is measured when it is made as small as possible
/// (docs/editing.md).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Metric {
    /// Σ|ΔPⱼ|²: a position handle moves only the points whose basis is non-zero at its t.
    LeastChange,
    /// Σ|ΔPⱼ|² + λ·Σ|ΔPⱼ₋₁ − 2ΔPⱼ + ΔPⱼ₊₁|² over the curve's distinct points (cyclically when
    /// `closed`): the change spreads smoothly, one bump per lift.
    Smooth { lambda: f64, closed: bool },
}

/// Constraints that share one set of control points they may move (a handle's reach).
#[derive(Clone, Debug, PartialEq)]
pub struct Group {
    /// Indices of the points this group may move, ascending.
    pub movable: Vec<usize>,
    /// Indices (into the constraint list) of the constraints this group meets.
    pub own: Vec<usize>,
}

/// One group's constraints, together with the other groups' constraints it must hold, do not
/// determine a change.
#[derive(Clone, Debug, PartialEq)]
pub struct GroupDependent {
    /// Index of the group.
    pub group: usize,
    /// Condition number of the group's row-normalized Gram matrix.
    pub condition: f64,
    /// Constraint indices (into the list given) that take part, most involved first.
    pub involved: Vec<usize>,
}

/// The change made of one change per group, each within its group's movable points, each the
/// least under `metric` that meets the group's own constraints while holding every other
/// constraint where it stands (its row of the change is zero): so a group's change never moves
/// what another group's handles hold, whatever the order, and together they meet every
/// constraint. With one group over every point this is [`minimal_norm_change`] itself
/// (superposition: per-constraint changes of one shared metric sum to the joint solve).
pub fn grouped_change(
    points: &[DVec3],
    constraints: &[Constraint],
    groups: &[Group],
    metric: Metric,
) -> Result<Vec<DVec3>, GroupDependent> {
    let m = points.len();
    let residual: Vec<DVec3> =
        constraints.iter().map(|c| c.target - c.row.iter().map(|&(j, w)| points[j] * w).sum::<DVec3>()).collect();
    let energy = match metric {
        Metric::LeastChange => None,
        Metric::Smooth { lambda, closed } => Some(smoothness(m, lambda, closed)),
    };
    let mut out = points.to_vec();
    for (g, group) in groups.iter().enumerate() {
        let local: Vec<Option<usize>> = {
            let mut map = vec![None; m];
            for (l, &j) in group.movable.iter().enumerate() {
                map[j] = Some(l);
            }
            map
        };
        let n = group.movable.len();
        // The group's rows over its own points: its constraints at their residuals, then every
        // other constraint that reaches these points, held (a zero change).
        let mut rows: Vec<(usize, Vec<f64>, DVec3)> = Vec::new();
        for (i, c) in constraints.iter().enumerate() {
            let own = group.own.contains(&i);
            let mut dense = vec![0.0; n];
            for &(j, w) in &c.row {
                if let Some(l) = local[j] {
                    dense[l] += w;
                }
            }
            if own || dense.iter().any(|w| *w != 0.0) {
                rows.push((i, dense, if own { residual[i] } else { DVec3::ZERO }));
            }
        }
        if rows.is_empty() || n == 0 {
            continue;
        }
        // Smooth: with Q = L·Lᵀ the group's energy, y = Lᵀ·ΔP turns it into |y|², and the rows
        // become rows of L⁻¹·a; least change: L = I.
        let chol = energy.as_ref().map(|q| cholesky(&restrict(q, &group.movable)));
        let dense: Vec<Vec<f64>> = rows
            .iter()
            .map(|(_, dense, _)| match &chol {
                Some(l) => forward(l, dense),
                None => dense.clone(),
            })
            .collect();
        let targets: Vec<DVec3> = rows.iter().map(|r| r.2).collect();
        let y = minimal_norm_dense(&dense, &targets).map_err(|d| GroupDependent {
            group: g,
            condition: d.condition,
            involved: d.involved.iter().map(|&r| rows[r].0).collect(),
        })?;
        let change = match &chol {
            Some(l) => backward(l, &y),
            None => y,
        };
        for (l, &j) in group.movable.iter().enumerate() {
            out[j] += change[l];
        }
    }
    Ok(out)
}

/// I + λ·DᵀD for second differences D over m points (cyclic when closed), dense.
fn smoothness(m: usize, lambda: f64, closed: bool) -> Vec<Vec<f64>> {
    let mut q = vec![vec![0.0; m]; m];
    for (i, row) in q.iter_mut().enumerate() {
        row[i] = 1.0;
    }
    let centres: Vec<usize> = if closed && m >= 3 { (0..m).collect() } else { (1..m.saturating_sub(1)).collect() };
    for j in centres {
        let idx = [(j + m - 1) % m, j, (j + 1) % m];
        let w = [1.0, -2.0, 1.0];
        for a in 0..3 {
            for b in 0..3 {
                q[idx[a]][idx[b]] += lambda * w[a] * w[b];
            }
        }
    }
    q
}

fn restrict(q: &[Vec<f64>], keep: &[usize]) -> Vec<Vec<f64>> {
    keep.iter().map(|&a| keep.iter().map(|&b| q[a][b]).collect()).collect()
}

/// Lower-triangular L with L·Lᵀ = q, for the smooth metric I + λ·DᵀD (λ ≥ 0 finite: every
/// eigenvalue is at least 1, so every pivot is positive).
fn cholesky(q: &[Vec<f64>]) -> Vec<Vec<f64>> {
    cholesky_checked(q).expect("I + λ·DᵀD is positive definite")
}

/// L⁻¹·b.
fn forward(l: &[Vec<f64>], b: &[f64]) -> Vec<f64> {
    let mut x = b.to_vec();
    for i in 0..x.len() {
        let sum: f64 = (0..i).map(|k| l[i][k] * x[k]).sum();
        x[i] = (x[i] - sum) / l[i][i];
    }
    x
}

/// L⁻ᵀ·y, per coordinate.
fn backward(l: &[Vec<f64>], y: &[DVec3]) -> Vec<DVec3> {
    let n = y.len();
    let mut x = y.to_vec();
    for i in (0..n).rev() {
        let sum: DVec3 = (i + 1..n).map(|k| x[k] * l[k][i]).sum();
        x[i] = (x[i] - sum) / l[i][i];
    }
    x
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
                // An entry at rounding level of its diagonal is done (else dense matrices, whose
                // rounding never reaches zero, would sweep to the limit).
                if a[p][q].abs() <= 1e-15 * (a[p][p] * a[q][q]).abs().sqrt() {
                    a[p][q] = 0.0;
                    a[q][p] = 0.0;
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
    fn one_group_over_every_point_is_the_joint_solve_and_groups_hold_each_other() {
        let p: Vec<DVec3> = (0..8).map(|i| DVec3::new(i as f64, 0.0, 0.0)).collect();
        let cs = vec![
            Constraint { row: vec![(1, 0.2), (2, 0.6), (3, 0.2)], target: DVec3::new(2.0, 1.0, 0.0) },
            Constraint { row: vec![(4, 0.5), (5, 0.5)], target: DVec3::new(4.5, -1.0, 0.0) },
        ];
        let all: Vec<usize> = (0..8).collect();
        let joint = minimal_norm_change(&p, &cs).unwrap();
        let one =
            grouped_change(&p, &cs, &[Group { movable: all.clone(), own: vec![0, 1] }], Metric::LeastChange).unwrap();
        let split = grouped_change(
            &p,
            &cs,
            &[Group { movable: all.clone(), own: vec![0] }, Group { movable: all, own: vec![1] }],
            Metric::LeastChange,
        )
        .unwrap();
        for j in 0..8 {
            assert!((one[j] - joint[j]).length() < 1e-14 && (split[j] - joint[j]).length() < 1e-14, "{j}");
        }
        // A group confined to points 3..=6 meets its row and holds the other's (point 3 is in
        // both rows), and nothing outside its points moves for it.
        let local = grouped_change(
            &p,
            &cs,
            &[Group { movable: vec![0, 1, 2, 3], own: vec![0] }, Group { movable: vec![3, 4, 5, 6], own: vec![1] }],
            Metric::Smooth { lambda: 5.0, closed: false },
        )
        .unwrap();
        for c in &cs {
            assert!((apply(&local, c) - c.target).length() < 1e-12);
        }
        assert_eq!(local[7], p[7]);
    }

    #[test]
    fn the_smooth_metric_trades_norm_for_flatness() {
        // One point lifted in the middle of 9 with the ends held: the smooth change is lower in
        // second differences than the least change, and higher in plain norm.
        let p: Vec<DVec3> = (0..9).map(|i| DVec3::new(i as f64, 0.0, 0.0)).collect();
        let cs = vec![
            Constraint { row: vec![(4, 1.0)], target: DVec3::new(4.0, 1.0, 0.0) },
            Constraint { row: vec![(0, 1.0)], target: p[0] },
            Constraint { row: vec![(8, 1.0)], target: p[8] },
        ];
        let all: Vec<usize> = (0..9).collect();
        let group = [Group { movable: all, own: vec![0, 1, 2] }];
        let least = grouped_change(&p, &cs, &group, Metric::LeastChange).unwrap();
        let smooth = grouped_change(&p, &cs, &group, Metric::Smooth { lambda: 10.0, closed: false }).unwrap();
        let norm = |q: &[DVec3]| q.iter().zip(&p).map(|(a, b)| (*a - *b).length_squared()).sum::<f64>();
        let bend = |q: &[DVec3]| (1..8).map(|j| (q[j - 1] - q[j] * 2.0 + q[j + 1]).length_squared()).sum::<f64>();
        assert!(bend(&smooth) < 0.5 * bend(&least), "{} {}", bend(&smooth), bend(&least));
        assert!(norm(&smooth) > norm(&least));
        for c in &cs {
            assert!((apply(&smooth, c) - c.target).length() < 1e-12);
        }
        // Symmetric, one bump: y rises to the middle and falls after it.
        for j in 1..4 {
            assert!(smooth[j].y > smooth[j - 1].y && (smooth[j].y - smooth[8 - j].y).abs() < 1e-12);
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
