//! The smallest change of a curve's control points that meets linear constraints (docs/design.md §2
//! "LCF handles"): with A the constraint rows (basis or basis-derivative weights at the handles'
//! t) and b their targets, per coordinate
//!
//! ```text
//! ΔP = Aᵀ (A Aᵀ)⁻¹ (b − A·P)
//! ```
//!
//! is the change of least Σ|ΔPⱼ|² with A·(P + ΔP) = b. It is computed without forming A·Aᵀ
//! (which would square the condition number): Householder QR of the rows themselves,
//! Aᵀ = Q·R, gives ΔP = Q·R⁻ᵀ·(b − A·P), one triangular solve and Q applied, for x, y and z at
//! once. Each row is scaled to unit length first: that changes neither the constraint set nor
//! its minimal-norm solution, and keeps derivative rows (weights ~ number of spans) from
//! inflating the condition number that decides whether the constraints are independent — that
//! of the scaled A, from R (power and inverse iteration), refused above [`MAX_CONDITION`].

use glam::DVec3;

/// Above this condition number of the (row-normalized) constraint rows A the constraints are
/// treated as dependent (docs/design.md §2: two positions at one t, more constraints than control
/// points): the change would grow as its inverse allows, throwing the curve far for tiny gaps.
pub const MAX_CONDITION: f64 = 1e8;

/// One linear constraint `Σ weight·P[index] = target`.
#[derive(Clone, Debug, PartialEq)]
pub struct Constraint {
    /// (control point index, weight) pairs.
    pub row: Vec<(usize, f64)>,
    /// What the weighted sum must equal.
    pub target: DVec3,
}

/// The constraints do not determine a change: the rows are dependent or nearly so.
#[derive(Clone, Debug, PartialEq)]
pub struct Dependent {
    /// Condition number of the row-normalized rows (infinite when dependent).
    pub condition: f64,
    /// The constraints that take part in the dependence (indices into the list given), most
    /// involved first: the entries of the weakest direction above a tenth of its largest.
    pub involved: Vec<usize>,
}

/// The constrained points P + ΔP (same length as `points`), or why no unique change exists.
pub fn minimal_norm_change(points: &[DVec3], constraints: &[Constraint]) -> Result<Vec<DVec3>, Dependent> {
    if constraints.is_empty() {
        return Ok(points.to_vec());
    }
    let m = points.len();
    let rows: Vec<Vec<f64>> = constraints
        .iter()
        .map(|c| {
            let mut dense = vec![0.0; m];
            for &(j, w) in &c.row {
                dense[j] += w;
            }
            dense
        })
        .collect();
    let residual: Vec<DVec3> = constraints
        .iter()
        .zip(&rows)
        .map(|(c, row)| c.target - row.iter().zip(points).map(|(w, p)| *p * *w).sum::<DVec3>())
        .collect();
    let change = minimal_norm_dense(&rows, &residual)?;
    Ok(points.iter().zip(&change).map(|(p, d)| *p + *d).collect())
}

/// The least-norm y with B·y = d for dense rows B: rows normalized, Householder QR of Bᵀ, the
/// condition of B checked, then y = Q·R⁻ᵀ·d with one refinement step on the residual.
fn minimal_norm_dense(rows: &[Vec<f64>], targets: &[DVec3]) -> Result<Vec<DVec3>, Dependent> {
    // Only the columns some row reaches can take part: the least-norm change leaves the others
    // exactly where they are (the reflectors would otherwise leave rounding there).
    let width = rows.first().map_or(0, Vec::len);
    let used: Vec<usize> = (0..width).filter(|&j| rows.iter().any(|r| r[j] != 0.0)).collect();
    if used.len() < width {
        let compact: Vec<Vec<f64>> = rows.iter().map(|r| used.iter().map(|&j| r[j]).collect()).collect();
        let y = minimal_norm_used(&compact, targets)?;
        let mut out = vec![DVec3::ZERO; width];
        for (&j, v) in used.iter().zip(y) {
            out[j] = v;
        }
        return Ok(out);
    }
    minimal_norm_used(rows, targets)
}

/// [`minimal_norm_dense`] on rows that each column takes part in.
fn minimal_norm_used(rows: &[Vec<f64>], targets: &[DVec3]) -> Result<Vec<DVec3>, Dependent> {
    let k = rows.len();
    let n = rows.first().map_or(0, Vec::len);
    let mut scaled: Vec<Vec<f64>> = Vec::with_capacity(k);
    let mut d: Vec<DVec3> = Vec::with_capacity(k);
    for (r, &t) in rows.iter().zip(targets) {
        let norm = r.iter().map(|w| w * w).sum::<f64>().sqrt();
        let s = if norm > 0.0 { 1.0 / norm } else { 0.0 };
        scaled.push(r.iter().map(|w| w * s).collect());
        d.push(t * s);
    }
    if k > n {
        // More constraints than unknowns: dependent whatever they are; the weakest direction is
        // not needed to say so, but name them all.
        return Err(Dependent { condition: f64::INFINITY, involved: (0..k).collect() });
    }
    let qr = Qr::of_rows(&scaled);
    let (condition, weakest) = qr.condition();
    if !condition.is_finite() || condition > MAX_CONDITION {
        let top = weakest.iter().map(|v| v.abs()).fold(0.0, f64::max);
        let mut involved: Vec<usize> = (0..k).filter(|&i| weakest[i].abs() >= 0.1 * top).collect();
        involved.sort_by(|&a, &b| weakest[b].abs().total_cmp(&weakest[a].abs()));
        return Err(Dependent { condition, involved });
    }
    let mut y = vec![DVec3::ZERO; n];
    for _ in 0..2 {
        let residual: Vec<DVec3> = scaled
            .iter()
            .zip(&d)
            .map(|(row, t)| *t - row.iter().zip(&y).map(|(w, p)| *p * *w).sum::<DVec3>())
            .collect();
        for (yi, step) in y.iter_mut().zip(qr.least_norm(&residual)) {
            *yi += step;
        }
    }
    Ok(y)
}

/// Steps of power and inverse iteration for the condition estimate: each error shrinks by the
/// ratio of the two largest (smallest) singular values squared a step; the estimate only has to
/// tell a set of constraints from one near [`MAX_CONDITION`].
const CONDITION_STEPS: usize = 24;

/// Householder QR of Bᵀ (n × k, n ≥ k): reflectors below the diagonal, R on and above it.
struct Qr {
    /// Column i: the i-th reflector v (v[i..], unit-normalized) — stored as n × k, column-major.
    v: Vec<Vec<f64>>,
    /// R, k × k upper triangular.
    r: Vec<Vec<f64>>,
}

impl Qr {
    fn of_rows(rows: &[Vec<f64>]) -> Self {
        let k = rows.len();
        let n = rows[0].len();
        // Columns of Bᵀ are the rows of B.
        let mut a: Vec<Vec<f64>> = rows.to_vec();
        let mut v = vec![vec![0.0; n]; k];
        let mut r = vec![vec![0.0; k]; k];
        for i in 0..k {
            let norm = a[i][i..].iter().map(|x| x * x).sum::<f64>().sqrt();
            let alpha = if a[i][i] > 0.0 { -norm } else { norm };
            let mut vi = vec![0.0; n];
            vi[i..].copy_from_slice(&a[i][i..]);
            vi[i] -= alpha;
            let vnorm = vi[i..].iter().map(|x| x * x).sum::<f64>().sqrt();
            if vnorm > 0.0 {
                for x in &mut vi[i..] {
                    *x /= vnorm;
                }
                for col in a.iter_mut().skip(i) {
                    let dot: f64 = vi[i..].iter().zip(&col[i..]).map(|(p, q)| p * q).sum();
                    for (c, p) in col[i..].iter_mut().zip(&vi[i..]) {
                        *c -= 2.0 * dot * p;
                    }
                }
            }
            v[i] = vi;
            for (j, col) in a.iter().enumerate().skip(i) {
                r[i][j] = col[i];
            }
        }
        Self { v, r }
    }

    /// Rᵀ·z = d (forward substitution), per coordinate.
    fn solve_rt(&self, d: &[DVec3]) -> Vec<DVec3> {
        let k = d.len();
        let mut z = d.to_vec();
        for i in 0..k {
            let sum: DVec3 = (0..i).map(|j| z[j] * self.r[j][i]).sum();
            z[i] = (z[i] - sum) / self.r[i][i];
        }
        z
    }

    /// The least-norm y with B·y = d: y = Q·[R⁻ᵀ·d; 0].
    fn least_norm(&self, d: &[DVec3]) -> Vec<DVec3> {
        let n = self.v.first().map_or(0, Vec::len);
        let mut y = vec![DVec3::ZERO; n];
        y[..d.len()].copy_from_slice(&self.solve_rt(d));
        for vi in self.v.iter().rev() {
            let dot: DVec3 = vi.iter().zip(&y).map(|(p, q)| *q * *p).sum();
            for (yj, p) in y.iter_mut().zip(vi) {
                *yj -= dot * (2.0 * p);
            }
        }
        y
    }

    /// cond(B) = σmax/σmin of R (power iteration on RᵀR, inverse iteration through the two
    /// triangular solves, [`CONDITION_STEPS`] steps each), and the weakest direction in constraint space (the
    /// right singular vector of Rᵀ for σmin: which constraints depend on each other).
    fn condition(&self) -> (f64, Vec<f64>) {
        let k = self.r.len();
        let r = &self.r;
        if (0..k).any(|i| r[i][i] == 0.0 || !r[i][i].is_finite()) {
            let weak: Vec<f64> = (0..k).map(|i| if r[i][i] == 0.0 { 1.0 } else { 0.0 }).collect();
            return (f64::INFINITY, weak);
        }
        let normalize = |x: &mut Vec<f64>| {
            let n = x.iter().map(|v| v * v).sum::<f64>().sqrt().max(f64::MIN_POSITIVE);
            x.iter_mut().for_each(|v| *v /= n);
            n
        };
        // Rᵀ·R·x and (Rᵀ·R)⁻¹·x.
        let rx = |x: &[f64]| -> Vec<f64> { (0..k).map(|i| (i..k).map(|j| r[i][j] * x[j]).sum()).collect() };
        let rtx = |x: &[f64]| -> Vec<f64> { (0..k).map(|j| (0..=j).map(|i| r[i][j] * x[i]).sum()).collect() };
        let solve_r = |b: &[f64]| -> Vec<f64> {
            let mut x = b.to_vec();
            for i in (0..k).rev() {
                let s: f64 = (i + 1..k).map(|j| r[i][j] * x[j]).sum();
                x[i] = (x[i] - s) / r[i][i];
            }
            x
        };
        let solve_rt = |b: &[f64]| -> Vec<f64> {
            let mut x = b.to_vec();
            for i in 0..k {
                let s: f64 = (0..i).map(|j| r[j][i] * x[j]).sum();
                x[i] = (x[i] - s) / r[i][i];
            }
            x
        };
        let start: Vec<f64> = (0..k).map(|i| 1.0 + 0.37 * ((i * 7 + 3) % 11) as f64).collect();
        let (mut hi, mut lo) = (start.clone(), start);
        let (mut big, mut small) = (0.0, 0.0);
        normalize(&mut hi);
        normalize(&mut lo);
        for _ in 0..CONDITION_STEPS {
            hi = rtx(&rx(&hi));
            big = normalize(&mut hi);
            // (RᵀR)⁻¹ = R⁻¹·R⁻ᵀ, acting in the space R's rows live in (constraint space is
            // that of Rᵀ's columns: A = Rᵀ·Qᵀ, so A·Aᵀ = Rᵀ·R).
            lo = solve_r(&solve_rt(&lo));
            small = normalize(&mut lo);
        }
        // big ≈ σmax², small ≈ 1/σmin².
        ((big * small).sqrt(), lo)
    }
}

/// How a change ΔP of the control points is measured when it is made as small as possible
/// (docs/editing.md).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Metric {
    /// Σ|ΔPⱼ|²: a position handle moves only the points whose basis is non-zero at its t.
    LeastChange,
    /// Σ|ΔPⱼ|² + λ·Σ|ΔPⱼ₋₁ − 2ΔPⱼ + ΔPⱼ₊₁|² over the curve's distinct points (cyclically when
    /// `closed`): the change spreads smoothly, one bump per lift.
    Smooth {
        /// The weight λ of the second differences.
        lambda: f64,
        /// Whether the differences run round a closed curve.
        closed: bool,
    },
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
    let n = q.len();
    let mut l = vec![vec![0.0; n]; n];
    for i in 0..n {
        for j in 0..=i {
            let sum: f64 = (0..j).map(|k| l[i][k] * l[j][k]).sum();
            if i == j {
                l[i][j] = (q[i][i] - sum).max(f64::MIN_POSITIVE).sqrt();
            } else {
                l[i][j] = (q[i][j] - sum) / l[j][j];
            }
        }
    }
    l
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

#[cfg(test)]
mod tests {
    use super::*;

    fn apply(points: &[DVec3], c: &Constraint) -> DVec3 {
        c.row.iter().map(|&(j, w)| points[j] * w).sum()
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
