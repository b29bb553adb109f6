//! A static 3-d tree over curve samples: the O(log K) seed of the binding (thesis §3.5, "nearest
//! neighbour search"). Built once per rest state; queries are read-only and run in parallel.

use glam::DVec3;

/// A balanced k-d tree stored implicitly: the median of each range is its node.
pub struct KdTree {
    points: Vec<DVec3>,
    /// Caller's id of each point, in tree order.
    ids: Vec<u32>,
    /// Split axis of each node (in tree order).
    axes: Vec<u8>,
}

impl KdTree {
    /// Builds the tree; `ids[i]` is returned for `points[i]`.
    #[must_use]
    pub fn new(points: &[DVec3], ids: &[u32]) -> Self {
        let mut order: Vec<usize> = (0..points.len()).collect();
        let mut axes = vec![0u8; points.len()];
        build(points, &mut order, &mut axes, 0);
        Self { points: order.iter().map(|&i| points[i]).collect(), ids: order.iter().map(|&i| ids[i]).collect(), axes }
    }

    /// The id and squared distance of the point nearest to `q`; ties go to the smaller id so the
    /// answer does not depend on tree layout.
    #[must_use]
    pub fn nearest(&self, q: DVec3) -> (u32, f64) {
        let mut best = (u32::MAX, f64::INFINITY);
        self.nearest_in(0, self.points.len(), q, &mut best);
        best
    }

    fn nearest_in(&self, lo: usize, hi: usize, q: DVec3, best: &mut (u32, f64)) {
        if lo >= hi {
            return;
        }
        let mid = (lo + hi) / 2;
        let p = self.points[mid];
        let d2 = (p - q).length_squared();
        if d2 < best.1 || (d2 == best.1 && self.ids[mid] < best.0) {
            *best = (self.ids[mid], d2);
        }
        let axis = self.axes[mid] as usize;
        let diff = q[axis] - p[axis];
        let (near, far) = if diff < 0.0 { ((lo, mid), (mid + 1, hi)) } else { ((mid + 1, hi), (lo, mid)) };
        self.nearest_in(near.0, near.1, q, best);
        if diff * diff <= best.1 {
            self.nearest_in(far.0, far.1, q, best);
        }
    }

    /// Calls `f(id, squared distance)` for every point within `radius` of `q`.
    pub fn within(&self, q: DVec3, radius: f64, f: &mut impl FnMut(u32, f64)) {
        self.within_in(0, self.points.len(), q, radius * radius, f);
    }

    fn within_in(&self, lo: usize, hi: usize, q: DVec3, r2: f64, f: &mut impl FnMut(u32, f64)) {
        if lo >= hi {
            return;
        }
        let mid = (lo + hi) / 2;
        let p = self.points[mid];
        let d2 = (p - q).length_squared();
        if d2 <= r2 {
            f(self.ids[mid], d2);
        }
        let axis = self.axes[mid] as usize;
        let diff = q[axis] - p[axis];
        if diff < 0.0 || diff * diff <= r2 {
            self.within_in(lo, mid, q, r2, f);
        }
        if diff >= 0.0 || diff * diff <= r2 {
            self.within_in(mid + 1, hi, q, r2, f);
        }
    }
}

fn build(points: &[DVec3], order: &mut [usize], axes: &mut [u8], offset: usize) {
    if order.is_empty() {
        return;
    }
    // Split on the widest axis of this range.
    let (mut lo, mut hi) = (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY));
    for &i in order.iter() {
        lo = lo.min(points[i]);
        hi = hi.max(points[i]);
    }
    let ext = hi - lo;
    let axis = if ext.x >= ext.y && ext.x >= ext.z {
        0
    } else if ext.y >= ext.z {
        1
    } else {
        2
    };
    let mid = order.len() / 2;
    order.select_nth_unstable_by(mid, |&a, &b| points[a][axis].total_cmp(&points[b][axis]));
    axes[offset + mid] = axis as u8;
    let (left, right) = order.split_at_mut(mid);
    build(points, left, axes, offset);
    build(points, &mut right[1..], axes, offset + mid + 1);
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nearest_and_within_agree_with_a_linear_scan() {
        let mut state = 12345u64;
        let mut rnd = || {
            state = state.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            (state >> 11) as f64 / (1u64 << 53) as f64
        };
        let pts: Vec<DVec3> = (0..500).map(|_| DVec3::new(rnd(), rnd(), rnd())).collect();
        let ids: Vec<u32> = (0..500).collect();
        let tree = KdTree::new(&pts, &ids);
        for _ in 0..200 {
            let q = DVec3::new(rnd() * 1.4 - 0.2, rnd(), rnd());
            let want = (0..500)
                .min_by(|&a, &b| (pts[a] - q).length_squared().total_cmp(&(pts[b] - q).length_squared()))
                .unwrap();
            assert_eq!(tree.nearest(q).0, want as u32);
            let mut got = Vec::new();
            tree.within(q, 0.2, &mut |id, _| got.push(id));
            got.sort();
            let want: Vec<u32> = (0..500).filter(|&i| (pts[i as usize] - q).length() <= 0.2).collect();
            assert_eq!(got, want);
        }
    }
}
