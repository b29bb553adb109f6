//! B-spline axial curves (thesis eq 3, closed curves eq 18; docs/design.md §2 "Curves").
//!
//! Open curves use the clamped uniform knot vector on [0, 1], so the curve meets its end control
//! points. Closed curves are uniform periodic B-splines: the user's m distinct points P0..Pm-1 are
//! extended with P0..Pp-1 and the knots are (j − p)/m, so the parameter domain is [0, 1) and t wraps.

use glam::DVec3;

/// Highest degree a curve may have (docs/design.md §2).
pub const MAX_DEGREE: usize = crate::constants::MAX_DEGREE as usize;

/// A B-spline curve in f64, with everything needed to evaluate it and its first two derivatives.
/// Its fields are private so that the cache evaluation reads (each span's Taylor coefficients)
/// always follows its points: read them by [`BSpline::degree`], [`BSpline::closed`],
/// [`BSpline::control_points`] and [`BSpline::knots`]; change the points by
/// [`BSpline::with_distinct_points`] or [`BSpline::map_points`], which rebuild it.
#[derive(Clone, Debug, PartialEq)]
pub struct BSpline {
    /// Degree p (1..=MAX_DEGREE).
    degree: usize,
    /// Whether the curve is periodic (t wraps modulo 1).
    closed: bool,
    /// The control points the basis runs over: for closed curves the user's points with the first
    /// `degree` repeated at the end.
    control_points: Vec<DVec3>,
    /// The knot vector, `control_points.len() + degree + 1` values; the domain is
    /// `[knots[degree], knots[n]]` = [0, 1].
    knots: Vec<f64>,
    /// Per knot span i (index i − degree), the curve as a polynomial in (t − knots[i]): its
    /// Taylor coefficients c⁽ᵏ⁾/k!. Derived from the fields above by every constructor, so that
    /// evaluation is a Horner step instead of a de Boor recursion (binding evaluates millions).
    taylor: Vec<[DVec3; MAX_DEGREE + 1]>,
}

/// Position and first two derivatives of a curve at one parameter.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CurvePoint {
    /// c(t).
    pub position: DVec3,
    /// c′(t).
    pub d1: DVec3,
    /// c″(t).
    pub d2: DVec3,
}

impl CurvePoint {
    /// Curvature κ = |c' × c''| / |c'|³ (0 where the speed vanishes).
    #[must_use]
    pub fn curvature(&self) -> f64 {
        let speed = self.d1.length();
        if speed < 1e-300 {
            return 0.0;
        }
        self.d1.cross(self.d2).length() / (speed * speed * speed)
    }
}

/// Why a set of points does not make a curve. The rig parser turns these into path-named errors.
#[derive(Clone, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum CurveDefectKind {
    /// The degree is outside 1–5.
    DegreeOutOfRange,
    /// Fewer points than the degree needs.
    TooFewPoints {
        /// How many it needs.
        needed: usize,
    },
    /// The points all coincide.
    ZeroLength,
    /// The interpolation system for `through_points` is singular.
    SingularInterpolation,
    /// A point is not finite (its index).
    NotFinite(usize),
    /// Another curve's points were given: not as many as its distinct control points.
    WrongPointCount {
        /// How many the curve has.
        expected: usize,
        /// How many were given.
        given: usize,
    },
}

impl std::fmt::Display for CurveDefectKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::DegreeOutOfRange => write!(f, "degree must be 1..={MAX_DEGREE}"),
            Self::TooFewPoints { needed } => write!(f, "needs at least {needed} points"),
            Self::ZeroLength => write!(f, "all points coincide: the curve has zero length"),
            Self::SingularInterpolation => {
                write!(f, "points repeat consecutively: no curve passes through them")
            }
            Self::NotFinite(i) => write!(f, "point {i} is not finite"),
            Self::WrongPointCount { expected, given } => {
                write!(f, "{given} points given for a curve of {expected} control points")
            }
        }
    }
}

impl BSpline {
    /// Builds a curve on control points (docs/design.md §2).
    pub fn from_control_points(points: &[DVec3], degree: usize, closed: bool) -> Result<Self, CurveDefectKind> {
        if degree == 0 || degree > MAX_DEGREE {
            return Err(CurveDefectKind::DegreeOutOfRange);
        }
        // An open curve needs p + 1 control points; a closed one p + 1 distinct points so that the
        // periodic extension is not a single repeated span.
        let needed = degree + 1;
        if points.len() < needed {
            return Err(CurveDefectKind::TooFewPoints { needed });
        }
        if let Some(i) = points.iter().position(|p| !p.is_finite()) {
            return Err(CurveDefectKind::NotFinite(i));
        }
        let first = points[0];
        if points.iter().all(|q| (*q - first).length() <= 1e-12 * (1.0 + first.length())) {
            return Err(CurveDefectKind::ZeroLength);
        }
        Ok(if closed {
            let m = points.len();
            let mut control_points = points.to_vec();
            control_points.extend_from_slice(&points[..degree]);
            let knots = (0..control_points.len() + degree + 1).map(|j| (j as f64 - degree as f64) / m as f64).collect();
            Self { degree, closed, control_points, knots, taylor: Vec::new() }.with_taylor()
        } else {
            let n = points.len();
            let spans = n - degree;
            let mut knots = vec![0.0; degree + 1];
            knots.extend((1..spans).map(|i| i as f64 / spans as f64));
            knots.extend(std::iter::repeat_n(1.0, degree + 1));
            Self { degree, closed, control_points: points.to_vec(), knots, taylor: Vec::new() }.with_taylor()
        })
    }

    /// Builds a curve passing through `points` (global interpolation). Open curves use chord-length
    /// parameters and knots by averaging (Piegl & Tiller eq 9.8); closed curves keep the uniform
    /// periodic knots of docs/design.md §2 and pass through the points at the parameters
    /// `(i + shift)/m` (shift ½ for even degrees, where the knot-sampled system is singular).
    pub fn through_points(points: &[DVec3], degree: usize, closed: bool) -> Result<Self, CurveDefectKind> {
        if degree == 0 || degree > MAX_DEGREE {
            return Err(CurveDefectKind::DegreeOutOfRange);
        }
        let n = points.len();
        if n < degree + 1 {
            return Err(CurveDefectKind::TooFewPoints { needed: degree + 1 });
        }
        for w in points.windows(2) {
            if (w[1] - w[0]).length() <= 1e-12 * (1.0 + w[0].length()) {
                return Err(CurveDefectKind::SingularInterpolation);
            }
        }
        if closed {
            let m = n;
            // Basis evaluated on a curve with dummy control points: only the knots matter.
            let shape = Self::from_control_points(points, degree, true)?;
            let shift = if degree.is_multiple_of(2) { 0.5 } else { 0.0 };
            let mut a = vec![vec![0.0; m]; m];
            for (i, row) in a.iter_mut().enumerate() {
                let t = (i as f64 + shift) / m as f64;
                let (span, basis) = shape.basis(t);
                for (j, b) in basis.iter().enumerate().take(degree + 1) {
                    let col = (span - degree + j) % m;
                    row[col] += b;
                }
            }
            let solved = solve_dense(a, points).ok_or(CurveDefectKind::SingularInterpolation)?;
            Self::from_control_points(&solved, degree, true)
        } else {
            let mut params = vec![0.0; n];
            let total: f64 = points.windows(2).map(|w| (w[1] - w[0]).length()).sum();
            for i in 1..n {
                params[i] = params[i - 1] + (points[i] - points[i - 1]).length() / total;
            }
            params[n - 1] = 1.0;
            let mut knots = vec![0.0; degree + 1];
            for j in 1..n - degree {
                let avg: f64 = params[j..j + degree].iter().sum::<f64>() / degree as f64;
                knots.push(avg);
            }
            knots.extend(std::iter::repeat_n(1.0, degree + 1));
            let mut shape = Self { degree, closed: false, control_points: points.to_vec(), knots, taylor: Vec::new() };
            let mut a = vec![vec![0.0; n]; n];
            for (i, row) in a.iter_mut().enumerate() {
                let (span, basis) = shape.basis(params[i]);
                for j in 0..=degree {
                    row[span - degree + j] = basis[j];
                }
            }
            shape.control_points = solve_dense(a, points).ok_or(CurveDefectKind::SingularInterpolation)?;
            Ok(shape.with_taylor())
        }
    }

    /// Degree p (1..=[`MAX_DEGREE`]).
    #[must_use]
    pub fn degree(&self) -> usize {
        self.degree
    }

    /// Whether the curve is periodic (t wraps modulo 1).
    #[must_use]
    pub fn closed(&self) -> bool {
        self.closed
    }

    /// The control points the basis runs over: for closed curves the user's points with the
    /// first `degree` repeated at the end ([`BSpline::distinct_points`]: the user's alone).
    #[must_use]
    pub fn control_points(&self) -> &[DVec3] {
        &self.control_points
    }

    /// The knot vector, `control_points().len() + degree + 1` values; the domain is
    /// `[knots[degree], knots[n]]` = [0, 1].
    #[must_use]
    pub fn knots(&self) -> &[f64] {
        &self.knots
    }

    /// Number of control points the basis runs over.
    #[must_use]
    pub fn len(&self) -> usize {
        self.control_points.len()
    }

    /// Whether there are no control points (never true for a constructed curve).
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.control_points.is_empty()
    }

    /// Maps any t into the domain: clamped to [0, 1] when open, wrapped into [0, 1) when closed.
    #[must_use]
    pub fn normalize_t(&self, t: f64) -> f64 {
        if self.closed {
            let w = t - t.floor();
            if w >= 1.0 { 0.0 } else { w }
        } else {
            t.clamp(0.0, 1.0)
        }
    }

    /// The knot span index i with knots[i] ≤ t < knots[i+1], inside [p, n-1].
    fn span(&self, t: f64) -> usize {
        let p = self.degree;
        let n = self.control_points.len();
        if t >= self.knots[n] {
            return n - 1;
        }
        if t <= self.knots[p] {
            return p;
        }
        // Binary search over the knots of the domain.
        let (mut lo, mut hi) = (p, n);
        while hi - lo > 1 {
            let mid = (lo + hi) / 2;
            if t < self.knots[mid] { hi = mid } else { lo = mid }
        }
        lo
    }

    /// Non-zero basis functions at t (Piegl & Tiller A2.2): (span, N[span-p..=span]).
    fn basis(&self, t: f64) -> (usize, [f64; MAX_DEGREE + 1]) {
        let ders = self.basis_derivatives(t, 0);
        (ders.0, ders.1[0])
    }

    /// Basis functions and derivatives up to `order` (≤ 2) at t (Piegl & Tiller A2.3).
    fn basis_derivatives(&self, t: f64, order: usize) -> (usize, [[f64; MAX_DEGREE + 1]; MAX_DEGREE + 1]) {
        let span = self.span(t);
        (span, self.basis_derivatives_in(span, t, order))
    }

    /// Basis functions and derivatives up to `order` (≤ degree) at t inside knot span `span`.
    fn basis_derivatives_in(&self, span: usize, t: f64, order: usize) -> [[f64; MAX_DEGREE + 1]; MAX_DEGREE + 1] {
        let p = self.degree;
        let u = &self.knots;
        let mut ndu = [[0.0f64; MAX_DEGREE + 1]; MAX_DEGREE + 1];
        let mut left = [0.0f64; MAX_DEGREE + 1];
        let mut right = [0.0f64; MAX_DEGREE + 1];
        ndu[0][0] = 1.0;
        for j in 1..=p {
            left[j] = t - u[span + 1 - j];
            right[j] = u[span + j] - t;
            let mut saved = 0.0;
            for r in 0..j {
                ndu[j][r] = right[r + 1] + left[j - r];
                let temp = ndu[r][j - 1] / ndu[j][r];
                ndu[r][j] = saved + right[r + 1] * temp;
                saved = left[j - r] * temp;
            }
            ndu[j][j] = saved;
        }
        let mut ders = [[0.0f64; MAX_DEGREE + 1]; MAX_DEGREE + 1];
        for j in 0..=p {
            ders[0][j] = ndu[j][p];
        }
        let order = order.min(p);
        let mut a = [[0.0f64; MAX_DEGREE + 1]; 2];
        for r in 0..=p {
            let (mut s1, mut s2) = (0usize, 1usize);
            a[0][0] = 1.0;
            for k in 1..=order {
                let mut d = 0.0;
                let rk = r as isize - k as isize;
                let pk = p - k;
                if r >= k {
                    a[s2][0] = a[s1][0] / ndu[pk + 1][rk as usize];
                    d = a[s2][0] * ndu[rk as usize][pk];
                }
                let j1 = if rk >= -1 { 1 } else { (-rk) as usize };
                let j2 = if (r as isize) - 1 <= pk as isize { k - 1 } else { p - r };
                for j in j1..=j2 {
                    let idx = (rk + j as isize) as usize;
                    a[s2][j] = (a[s1][j] - a[s1][j - 1]) / ndu[pk + 1][idx];
                    d += a[s2][j] * ndu[idx][pk];
                }
                if r <= pk {
                    a[s2][k] = -a[s1][k - 1] / ndu[pk + 1][r];
                    d += a[s2][k] * ndu[r][pk];
                }
                ders[k][r] = d;
                std::mem::swap(&mut s1, &mut s2);
            }
        }
        let mut factor = p as f64;
        for k in 1..=order {
            for j in 0..=p {
                ders[k][j] *= factor;
            }
            factor *= (p - k) as f64;
        }
        ders
    }

    /// Computes the per-span Taylor coefficients (every constructor ends here).
    fn with_taylor(mut self) -> Self {
        let p = self.degree;
        let n = self.control_points.len();
        self.taylor = (p..n)
            .map(|span| {
                let u = self.knots[span];
                let mut coeffs = [DVec3::ZERO; MAX_DEGREE + 1];
                if self.knots[span + 1] > u {
                    let ders = self.basis_derivatives_in(span, u, p);
                    let mut factorial = 1.0;
                    for (k, c) in coeffs.iter_mut().enumerate().take(p + 1) {
                        if k > 0 {
                            factorial *= k as f64;
                        }
                        for j in 0..=p {
                            *c += self.control_points[span - p + j] * (ders[k][j] / factorial);
                        }
                    }
                }
                coeffs
            })
            .collect();
        self
    }

    /// Position, first and second derivative at t (t is normalized first).
    #[must_use]
    pub fn evaluate(&self, t: f64) -> CurvePoint {
        let t = self.normalize_t(t);
        let span = self.span(t);
        let x = t - self.knots[span];
        let a = &self.taylor[span - self.degree];
        let (mut c, mut d1, mut d2) = (DVec3::ZERO, DVec3::ZERO, DVec3::ZERO);
        for k in (0..=self.degree).rev() {
            c = c * x + a[k];
            if k >= 1 {
                d1 = d1 * x + a[k] * k as f64;
            }
            if k >= 2 {
                d2 = d2 * x + a[k] * (k * (k - 1)) as f64;
            }
        }
        CurvePoint { position: c, d1, d2 }
    }

    /// Per knot span `degree + i` (the spans of the domain, empty ones included, which hold
    /// zeros), the curve as a polynomial in (t − knots[degree + i]): coefficients 0..=degree of
    /// its Taylor series, c⁽ᵏ⁾/k!. What [`BSpline::evaluate`] runs its Horner step over, and what
    /// the GPU's frames pass is given of a posed curve (`wgsl/shared/bspline.wgsl`).
    #[must_use]
    pub fn taylor_coefficients(&self) -> &[[DVec3; MAX_DEGREE + 1]] {
        &self.taylor
    }

    /// The same, by the de Boor recursion (Piegl & Tiller A2.3) instead of the Taylor cache:
    /// the reference the cache is tested against (and what the GPU evaluated before it was
    /// given the cache, session 15).
    #[must_use]
    pub fn evaluate_de_boor(&self, t: f64) -> CurvePoint {
        let t = self.normalize_t(t);
        let p = self.degree;
        let (span, ders) = self.basis_derivatives(t, 2);
        let mut out = [DVec3::ZERO; 3];
        for (k, o) in out.iter_mut().enumerate() {
            for j in 0..=p {
                *o += self.control_points[span - p + j] * ders[k][j];
            }
        }
        CurvePoint { position: out[0], d1: out[1], d2: out[2] }
    }

    /// The user's distinct control points: all of them on an open curve, the first m (without
    /// the periodic repeat of the first `degree`) on a closed one. What a handle solve changes.
    #[must_use]
    pub fn distinct_points(&self) -> &[DVec3] {
        let m = if self.closed { self.control_points.len() - self.degree } else { self.control_points.len() };
        &self.control_points[..m]
    }

    /// The row of the linear map from the distinct control points to c⁽ᵒʳᵈᵉʳ⁾(t) (order 0:
    /// position, 1: first derivative): `(point index, weight)` pairs, so that
    /// c⁽ᵒʳᵈᵉʳ⁾(t) = `Σ weight·P[index]`. On a closed curve the repeated points fold onto the
    /// ones they repeat (a row near the seam reaches both ends of the list); indices are distinct.
    #[must_use]
    pub fn basis_row(&self, t: f64, order: usize) -> Vec<(usize, f64)> {
        let t = self.normalize_t(t);
        let p = self.degree;
        let (span, ders) = self.basis_derivatives(t, order.min(p));
        let m = self.distinct_points().len();
        let mut row: Vec<(usize, f64)> = Vec::with_capacity(p + 1);
        for j in 0..=p {
            let index = (span - p + j) % m;
            let w = if order <= p { ders[order][j] } else { 0.0 };
            match row.iter_mut().find(|(i, _)| *i == index) {
                Some(entry) => entry.1 += w,
                None => row.push((index, w)),
            }
        }
        row
    }

    /// The same curve (degree, knots, closure) on other distinct control points (as many as
    /// [`Self::distinct_points`]); a closed curve repeats the first `degree` again. Keeping the
    /// knots matters for curves given by `through_points`, whose knots are not uniform.
    /// An error where the count differs or a point is not finite.
    pub fn with_distinct_points(&self, points: &[DVec3]) -> Result<Self, CurveDefectKind> {
        let expected = self.distinct_points().len();
        if points.len() != expected {
            return Err(CurveDefectKind::WrongPointCount { expected, given: points.len() });
        }
        if let Some(i) = points.iter().position(|p| !p.is_finite()) {
            return Err(CurveDefectKind::NotFinite(i));
        }
        let mut control_points = points.to_vec();
        if self.closed {
            control_points.extend_from_slice(&points[..self.degree]);
        }
        Ok(Self { control_points, ..self.clone() }.with_taylor())
    }

    /// Whether the fields make a curve the engine can evaluate (true of every curve the
    /// constructors build, the fields being private; the rig's validation keeps asking): a degree in range, one knot more than points plus degree, finite
    /// and non-decreasing knots over [0, 1], finite points, the per-span cache of the same
    /// length, and on closed curves the first `degree` points repeated at the end.
    #[must_use]
    pub fn is_consistent(&self) -> bool {
        let (p, n) = (self.degree, self.control_points.len());
        let knots_ok = self.knots.len() == n + p + 1
            && self.knots.iter().all(|k| k.is_finite())
            && self.knots.windows(2).all(|w| w[0] <= w[1])
            && self.knots.get(p) == Some(&0.0)
            && self.knots.get(n) == Some(&1.0);
        (1..=MAX_DEGREE).contains(&p)
            && n > p
            && knots_ok
            && self.control_points.iter().all(|q| q.is_finite())
            && self.taylor.len() == n - p
            && (!self.closed || (0..p).all(|j| self.control_points[j] == self.control_points[n - p + j]))
    }

    /// Where distinct control point `j` has a say: its basis support `[lo, hi]` in t. On a
    /// closed curve `lo` may be negative (the support crosses the seam: read it modulo 1), and
    /// `hi − lo ≥ 1` means every t.
    #[must_use]
    pub fn support(&self, j: usize) -> (f64, f64) {
        (self.knots[j], self.knots[j + self.degree + 1])
    }

    /// The same curve on twice as many knot spans: a knot inserted at the middle of every span
    /// of the domain (Boehm's algorithm on open curves, whatever their knots; on closed uniform
    /// curves the binomial subdivision mask, which keeps them uniform on 2m points). Exact in
    /// exact arithmetic: the result traces the same curve to rounding (~1e-16 of its size). The
    /// handle solve refines a curve when a handle's reach holds too few control points.
    #[must_use]
    pub fn refined(&self) -> Self {
        let p = self.degree;
        if self.closed {
            // N_i = 2^-p Σ_r C(p+1, r) M_{2i−p+r}: basis i of the m-point curve in the 2m-point
            // basis, so Q_k gathers the points whose basis contains M_k.
            let points = self.distinct_points();
            let m = points.len();
            let mut q = vec![DVec3::ZERO; 2 * m];
            let mut binomial = vec![1.0f64; p + 2];
            for r in 1..=p + 1 {
                binomial[r] = binomial[r - 1] * (p + 2 - r) as f64 / r as f64;
            }
            let scale = 0.5f64.powi(p as i32);
            for (i, &pi) in points.iter().enumerate() {
                for (r, &c) in binomial.iter().enumerate() {
                    let k = (2 * i + r + 2 * m - p) % (2 * m);
                    q[k] += pi * (c * scale);
                }
            }
            return Self::from_control_points(&q, p, true).expect("a refined closed curve is a curve");
        }
        let mut points = self.control_points.clone();
        let mut knots = self.knots.clone();
        let mids: Vec<f64> = self.knots.windows(2).filter(|w| w[1] > w[0]).map(|w| 0.5 * (w[0] + w[1])).collect();
        for u in mids {
            // Span k with knots[k] ≤ u < knots[k+1]; the p points k−p+1..=k become blends.
            let k = knots.partition_point(|&x| x <= u) - 1;
            let mut next = Vec::with_capacity(points.len() + 1);
            next.extend_from_slice(&points[..=k - p]);
            for i in k - p + 1..=k {
                let alpha = (u - knots[i]) / (knots[i + p] - knots[i]);
                next.push(points[i - 1] * (1.0 - alpha) + points[i] * alpha);
            }
            next.extend_from_slice(&points[k..]);
            points = next;
            knots.insert(k + 1, u);
        }
        Self { degree: p, closed: false, control_points: points, knots, taylor: Vec::new() }.with_taylor()
    }

    /// Position only.
    #[must_use]
    pub fn position(&self, t: f64) -> DVec3 {
        self.evaluate(t).position
    }

    /// The same curve with every control point mapped through `f` (used for rigid hierarchy motion:
    /// B-splines are affine invariant).
    #[must_use]
    pub fn map_points(&self, f: impl Fn(DVec3) -> DVec3) -> Self {
        Self { control_points: self.control_points.iter().map(|&q| f(q)).collect(), ..self.clone() }.with_taylor()
    }
}

/// Solves A·X = B for 3-vector right-hand sides by Gaussian elimination with partial pivoting.
fn solve_dense(mut a: Vec<Vec<f64>>, b: &[DVec3]) -> Option<Vec<DVec3>> {
    let n = b.len();
    let mut x = b.to_vec();
    for col in 0..n {
        let pivot = (col..n).max_by(|&i, &j| a[i][col].abs().total_cmp(&a[j][col].abs()))?;
        if a[pivot][col].abs() < 1e-12 {
            return None;
        }
        a.swap(col, pivot);
        x.swap(col, pivot);
        for row in col + 1..n {
            let f = a[row][col] / a[col][col];
            if f != 0.0 {
                for k in col..n {
                    a[row][k] -= f * a[col][k];
                }
                x[row] = x[row] - x[col] * f;
            }
        }
    }
    for col in (0..n).rev() {
        let mut acc = x[col];
        for k in col + 1..n {
            acc -= x[k] * a[col][k];
        }
        x[col] = acc / a[col][col];
    }
    Some(x)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn pts(v: &[[f64; 3]]) -> Vec<DVec3> {
        v.iter().map(|p| DVec3::from_array(*p)).collect()
    }

    #[test]
    fn clamped_cubic_bezier_matches_bernstein_form() {
        let q = pts(&[[0., 0., 0.], [1., 2., 0.], [3., 2., 1.], [4., 0., 0.]]);
        let c = BSpline::from_control_points(&q, 3, false).unwrap();
        for i in 0..=10 {
            let t = i as f64 / 10.0;
            let s = 1.0 - t;
            let want = q[0] * s * s * s + q[1] * 3.0 * t * s * s + q[2] * 3.0 * t * t * s + q[3] * t * t * t;
            let d1 = (q[1] - q[0]) * 3.0 * s * s + (q[2] - q[1]) * 6.0 * t * s + (q[3] - q[2]) * 3.0 * t * t;
            let d2 = (q[2] - q[1] * 2.0 + q[0]) * 6.0 * s + (q[3] - q[2] * 2.0 + q[1]) * 6.0 * t;
            let got = c.evaluate(t);
            assert!((got.position - want).length() < 1e-12, "t={t}");
            assert!((got.d1 - d1).length() < 1e-11, "d1 t={t}");
            assert!((got.d2 - d2).length() < 1e-10, "d2 t={t}");
        }
    }

    #[test]
    fn derivatives_match_finite_differences_for_every_degree() {
        let q =
            pts(&[[0., 0., 0.], [1., 2., 0.], [3., 2., 1.], [4., 0., 0.], [5., 1., 2.], [6., 3., 1.], [7., 0., 0.]]);
        for closed in [false, true] {
            for p in 1..=5 {
                let c = BSpline::from_control_points(&q, p, closed).unwrap();
                for i in 1..40 {
                    let t = i as f64 / 40.0 + 0.003;
                    let h = 1e-6;
                    let (a, b, m) = (c.evaluate(t - h), c.evaluate(t + h), c.evaluate(t));
                    let fd1 = (b.position - a.position) / (2.0 * h);
                    assert!((fd1 - m.d1).length() < 1e-5 * (1.0 + m.d1.length()), "p={p} closed={closed} t={t}");
                    if p >= 3 {
                        let fd2 = (b.d1 - a.d1) / (2.0 * h);
                        assert!((fd2 - m.d2).length() < 1e-4 * (1.0 + m.d2.length()), "d2 p={p} t={t}");
                    }
                }
            }
        }
    }

    #[test]
    fn taylor_cache_agrees_with_de_boor() {
        let q =
            pts(&[[0., 0., 0.], [1., 2., 0.], [3., 2., 1.], [4., 0., 0.], [5., 1., 2.], [6., 3., 1.], [7., 0., 0.]]);
        for closed in [false, true] {
            for p in 1..=5 {
                let c = BSpline::from_control_points(&q, p, closed).unwrap();
                for i in 0..=200 {
                    let t = i as f64 / 200.0;
                    let (a, b) = (c.evaluate(t), c.evaluate_de_boor(t));
                    assert!((a.position - b.position).length() < 1e-11, "p={p} t={t}");
                    assert!((a.d1 - b.d1).length() < 1e-9 * (1.0 + b.d1.length()));
                    assert!((a.d2 - b.d2).length() < 1e-8 * (1.0 + b.d2.length()));
                }
            }
        }
    }

    #[test]
    fn open_curve_meets_end_points_and_closed_cubic_starts_at_blend() {
        let q = pts(&[[0., 0., 0.], [1., 2., 0.], [3., 2., 1.], [4., 0., 0.], [5., 1., 2.]]);
        let open = BSpline::from_control_points(&q, 3, false).unwrap();
        assert!((open.position(0.0) - q[0]).length() < 1e-14);
        assert!((open.position(1.0) - q[4]).length() < 1e-14);
        let closed = BSpline::from_control_points(&q, 3, true).unwrap();
        let want = (q[0] + q[1] * 4.0 + q[2]) / 6.0;
        assert!((closed.position(0.0) - want).length() < 1e-14);
    }

    #[test]
    fn closed_curve_is_c2_across_the_seam() {
        let q = pts(&[[1., 0., 0.], [0., 1., 0.], [-1., 0., 0.5], [0., -1., 0.]]);
        let c = BSpline::from_control_points(&q, 3, true).unwrap();
        let (a, b) = (c.evaluate(1.0 - 1e-12), c.evaluate(0.0));
        assert!((a.position - b.position).length() < 1e-9);
        assert!((a.d1 - b.d1).length() < 1e-8);
        assert!((a.d2 - b.d2).length() < 1e-6);
        assert!((c.position(1.25) - c.position(0.25)).length() < 1e-14, "t wraps");
    }

    #[test]
    fn interpolation_passes_through_points() {
        let q = pts(&[[0., 0., 0.], [1., 2., 0.], [3., 2., 1.], [4., 0., 0.], [5., 1., 2.], [7., 1., 1.]]);
        for p in 1..=5 {
            let c = BSpline::through_points(&q, p, false).unwrap();
            // Parameters are chord length: recompute them and check each point is hit.
            let total: f64 = q.windows(2).map(|w| (w[1] - w[0]).length()).sum();
            let mut t = 0.0;
            for i in 0..q.len() {
                if i > 0 {
                    t += (q[i] - q[i - 1]).length() / total;
                }
                let t = if i == q.len() - 1 { 1.0 } else { t };
                assert!((c.position(t) - q[i]).length() < 1e-9, "open p={p} i={i}");
            }
            let cc = BSpline::through_points(&q, p, true).unwrap();
            let shift = if p.is_multiple_of(2) { 0.5 } else { 0.0 };
            for (i, qi) in q.iter().enumerate() {
                let t = (i as f64 + shift) / q.len() as f64;
                assert!((cc.position(t) - *qi).length() < 1e-9, "closed p={p} i={i}");
            }
        }
    }

    #[test]
    fn basis_rows_reproduce_position_and_derivative() {
        let q =
            pts(&[[0., 0., 0.], [1., 2., 0.], [3., 2., 1.], [4., 0., 0.], [5., 1., 2.], [6., 3., 1.], [7., 0., 0.]]);
        for closed in [false, true] {
            for p in 1..=5 {
                let c = BSpline::from_control_points(&q, p, closed).unwrap();
                for i in 0..=40 {
                    let t = if closed { i as f64 / 41.0 } else { i as f64 / 40.0 };
                    let at = c.evaluate(t);
                    for (order, want) in [(0, at.position), (1, at.d1)] {
                        let row = c.basis_row(t, order);
                        let mut seen: Vec<usize> = row.iter().map(|e| e.0).collect();
                        seen.sort_unstable();
                        seen.dedup();
                        assert_eq!(seen.len(), row.len(), "distinct indices");
                        let got: DVec3 = row.iter().map(|&(j, w)| c.distinct_points()[j] * w).sum();
                        assert!((got - want).length() < 1e-10 * (1.0 + want.length()), "p={p} closed={closed} t={t}");
                    }
                }
                let moved: Vec<DVec3> = c.distinct_points().iter().map(|v| *v * 2.0).collect();
                let d = c.with_distinct_points(&moved).unwrap();
                assert!((d.position(0.3) - c.position(0.3) * 2.0).length() < 1e-12, "linear in the points");
            }
        }
    }

    #[test]
    fn refinement_keeps_the_curve_and_doubles_its_spans() {
        let q =
            pts(&[[0., 0., 0.], [1., 2., 0.], [3., 2., 1.], [4., 0., 0.], [5., 1., 2.], [6., 3., 1.], [7., 0., 0.]]);
        for closed in [false, true] {
            for p in 1..=5 {
                for through in [false, true] {
                    let c = if through {
                        BSpline::through_points(&q, p, closed).unwrap()
                    } else {
                        BSpline::from_control_points(&q, p, closed).unwrap()
                    };
                    let r = c.refined().refined();
                    let spans =
                        |s: &BSpline| s.knots.windows(2).filter(|w| w[1] > w[0] && w[0] >= 0.0 && w[1] <= 1.0).count();
                    assert_eq!(spans(&r), 4 * spans(&c), "p={p} closed={closed}");
                    for i in 0..=300 {
                        let t = i as f64 / 300.0;
                        let (a, b) = (c.evaluate(t), r.evaluate(t));
                        assert!((a.position - b.position).length() < 1e-13, "p={p} closed={closed} t={t}");
                        assert!((a.d1 - b.d1).length() < 1e-11 * (1.0 + a.d1.length()), "p={p} closed={closed} t={t}");
                    }
                }
            }
        }
    }

    #[test]
    fn a_point_has_no_say_outside_its_support() {
        let q =
            pts(&[[0., 0., 0.], [1., 2., 0.], [3., 2., 1.], [4., 0., 0.], [5., 1., 2.], [6., 3., 1.], [7., 0., 0.]]);
        for closed in [false, true] {
            for p in 1..=4 {
                let c = BSpline::from_control_points(&q, p, closed).unwrap();
                for j in 0..c.distinct_points().len() {
                    let (lo, hi) = c.support(j);
                    for i in 0..=200 {
                        let t = i as f64 / 200.0;
                        let inside = (0..3).any(|n| {
                            let u = t + n as f64 - 1.0;
                            u >= lo && u <= hi
                        });
                        let weight = c.basis_row(t, 0).iter().find(|e| e.0 == j).map_or(0.0, |e| e.1);
                        if !inside {
                            assert!(weight.abs() < 1e-15, "p={p} closed={closed} j={j} t={t}: {weight}");
                        }
                    }
                }
            }
        }
    }

    #[test]
    fn rejects_bad_definitions() {
        let q = pts(&[[0., 0., 0.], [1., 0., 0.], [2., 0., 0.]]);
        assert_eq!(BSpline::from_control_points(&q, 0, false), Err(CurveDefectKind::DegreeOutOfRange));
        assert_eq!(BSpline::from_control_points(&q, 6, false), Err(CurveDefectKind::DegreeOutOfRange));
        assert_eq!(BSpline::from_control_points(&q, 3, false), Err(CurveDefectKind::TooFewPoints { needed: 4 }));
        let same = pts(&[[1., 1., 1.]; 4]);
        assert_eq!(BSpline::from_control_points(&same, 3, false), Err(CurveDefectKind::ZeroLength));
        let rep = pts(&[[0., 0., 0.], [1., 0., 0.], [1., 0., 0.], [2., 0., 0.]]);
        assert_eq!(BSpline::through_points(&rep, 3, false), Err(CurveDefectKind::SingularInterpolation));
    }
}
