//! The frames of a curve whose handles all have reaches (`docs/editing.md`): the key measure and the twist and scale corrections of
//! [`crate::frames::LocalKeys`], built per pose from the curve before handles and the solved one.
//! `crate::frames::local` says what they are; here is how each frame method is kept outside the
//! reaches:
//!
//! - **Normal projection**: the frame at t depends on the tangent at t alone, which is unchanged
//!   outside the reaches: the gap corrections measure zero.
//! - **Rotation-minimizing**: the frame is carried from t = 0, so past a reach it is the
//!   pre-handle frame turned by a constant angle about the (unchanged) tangent. Each gap's
//!   correction is that angle, measured at a sample of the gap, and inside the reach the
//!   correction blends from one gap's to the next: the reach absorbs the turn.
//! - **Frenet**: defined by the curve's own derivatives, so unchanged where it is defined; a
//!   straight part carries the last defined frame, which the measured gap angle restores as for
//!   RMF as long as the straight part does not end inside the gap (there the carried frame meets
//!   a defined one again, and the gap's two halves differ: the one case not kept).
//! - **Closed curves**: the closing angle of carried frames is the pre-handle curve's, spread
//!   over μ (which keeps the pre-handle arc length outside the reaches); where a reach crosses
//!   the seam its correction is cut there, with the seam's jump of the posed frames
//!   (posed closing angle − pre-handle one) added to the part after the seam.
//!
//! Twist and scale handles inside a reach become correction keys (their value minus the curve's
//! own twist or scale there), so the LCFs between handles blend as between keys, and the
//! corrections return to the gaps' values at the reach's ends. Per curve and per sample of two
//! key-free tables; nothing per vertex.

use std::f64::consts::{PI, TAU};

use super::handles::{HandleError, X_ALONG_TANGENT};
use crate::curve::BSpline;
use crate::frames::{FrameSettings, FrameTable, Interpolation, KeyCurve, Keys, LocalKeys, Measure};
use crate::limits::MAX_KEYS;
use crate::rig::{Handle, Turn};

/// Most key-measure records a curve may have (two a stretch of a reach; the GPU engine keeps
/// this many slots a curve).
pub const MAX_RECORDS: usize = 4 * MAX_KEYS;

/// Whether the curve's frames are kept outside its handles' reaches: every handle that
/// constrains something has a reach (and at least one does). A handle without one may change
/// the whole curve, so nothing outside the others' reaches is promised.
#[must_use]
pub fn is_local(handles: &[Handle]) -> bool {
    let constraining: Vec<&Handle> = handles.iter().filter(|h| constrains(h)).collect();
    !constraining.is_empty() && constraining.iter().all(|h| h.reach.is_some())
}

fn constrains(h: &Handle) -> bool {
    h.moves_curve() || h.turn.is_some() || h.scale.is_some()
}

/// One piece of the reaches' union: [a, b] with a in [0, 1) and b ≥ a (b > 1 crosses a closed
/// curve's seam).
#[derive(Clone, Copy, Debug)]
struct Piece {
    a: f64,
    b: f64,
}

/// The union of the constraining handles' reaches, in t order (a closed curve's union starting
/// with the piece that crosses the seam, if one does). `None` when it covers the whole curve.
fn union(handles: &[Handle], closed: bool) -> Option<Vec<Piece>> {
    let mut pieces: Vec<Piece> = handles
        .iter()
        .filter(|h| constrains(h))
        .filter_map(|h| h.reach)
        .map(|(a, b)| Piece { a, b: if closed && b < a { b + 1.0 } else { b } })
        .collect();
    pieces.sort_by(|p, q| p.a.total_cmp(&q.a));
    let mut merged: Vec<Piece> = Vec::new();
    for p in pieces {
        match merged.last_mut() {
            Some(last) if p.a <= last.b => last.b = last.b.max(p.b),
            _ => merged.push(p),
        }
    }
    if closed && merged.len() > 1 {
        // The last piece may run past the seam into the first.
        let first = merged[0];
        let last = merged.last_mut().expect("two pieces");
        if last.b >= first.a + 1.0 {
            last.b = last.b.max(first.b + 1.0);
            merged.remove(0);
        }
    }
    let whole = if closed {
        merged.iter().any(|p| p.b - p.a >= 1.0)
    } else {
        merged.len() == 1 && merged[0].a <= 0.0 && merged[0].b >= 1.0
    };
    if whole {
        return None;
    }
    if let Some(w) = merged.iter().position(|p| p.b > 1.0) {
        merged.rotate_left(w);
    }
    Some(merged)
}

/// `v` plus the whole turns that bring it nearest `target`.
fn near(v: f64, target: f64) -> f64 {
    v + ((target - v) / TAU).round() * TAU
}

fn wrap(a: f64) -> f64 {
    let w = a.rem_euclid(TAU);
    if w > PI { w - TAU } else { w }
}

/// The angle that turns the posed table's untwisted frame at sample k onto the pre-handle
/// table's (both share the tangent there).
fn offset_at(pre: &FrameTable, posed: &FrameTable, k: usize) -> f64 {
    let (p, q) = (pre.samples[k].frame, posed.samples[k].frame);
    p.x.dot(q.y).atan2(p.x.dot(q.x))
}

/// What a handle keys in a piece: (t, its key value before the correction is formed, handle).
struct HandleKey {
    t: f64,
    handle: usize,
    value: KeyValue,
}

enum KeyValue {
    /// A twist θ (radians, exact) or a scale: the correction is value − own.
    Exact(f64),
    /// An `x`: the angle of x in the posed frame there, known up to whole turns.
    Turn(f64),
}

/// The key measure and corrections of a curve whose handles all have reaches, or `None` where
/// the curve is not local ([`is_local`]) or the reaches cover it. `pre` is the curve before
/// handles, `solved` after ([`super::handles::solve_curve`]).
pub fn local_keys(
    pre: &BSpline,
    solved: &BSpline,
    settings: FrameSettings,
    samples: usize,
    twist: &Keys,
    scale: &Keys,
    handles: &[Handle],
) -> Result<Option<LocalKeys>, HandleError> {
    if !is_local(handles) {
        return Ok(None);
    }
    let closed = solved.closed();
    let Some(pieces) = union(handles, closed) else { return Ok(None) };
    let pre_table = FrameTable::rest(pre, samples, settings);
    let posed = FrameTable::rest(solved, samples, settings);
    let (pre_len, posed_len) = (pre_table.length, posed.length);
    let arc_pre = |t: f64| if t >= 1.0 { pre_len } else { pre_table.arc_length_at(t) };
    let arc = |t: f64| if t >= 1.0 { posed_len } else { posed.arc_length_at(t) };

    // The measure: each piece maps its posed length linearly onto its pre-handle length,
    // broken at the curve's own keys inside it, so that those keep their pre-handle place in μ
    // (the blend between a key inside a reach and one outside is then unchanged outside).
    // Unwrapped u runs past 1 on a piece that crosses the seam.
    let pre_u = |u: f64| if u > 1.0 { arc_pre(u - 1.0) + pre_len } else { arc_pre(u) };
    let posed_u = |u: f64| if u > 1.0 { arc(u - 1.0) + posed_len } else { arc(u) };
    let own_ts: Vec<f64> = twist.keys.iter().chain(&scale.keys).map(|k| k.0).collect();
    let mut records: Vec<(f64, f64)> = Vec::new();
    for p in &pieces {
        let mut breaks: Vec<f64> = vec![p.a];
        for &t in &own_ts {
            for u in [t, t + 1.0] {
                if u > p.a && u < p.b && !breaks.contains(&u) {
                    breaks.push(u);
                }
            }
        }
        breaks.push(p.b);
        breaks.sort_by(f64::total_cmp);
        for w in breaks.windows(2) {
            let (u0, u1) = (w[0], w[1]);
            let (m0, m1) = (pre_u(u0), pre_u(u1));
            if u0 < 1.0 && u1 > 1.0 {
                // Cut at the seam: μ there by this stretch's linear map, one period back after it.
                let (s0, s1) = (posed_u(u0), posed_u(u1));
                let seam = m0 + (posed_len - s0) * if s1 > s0 { (m1 - m0) / (s1 - s0) } else { 1.0 };
                records.extend([(u0, m0), (1.0, seam), (0.0, seam - pre_len), (u1 - 1.0, m1 - pre_len)]);
            } else if u0 >= 1.0 {
                records.extend([(u0 - 1.0, m0 - pre_len), (u1 - 1.0, m1 - pre_len)]);
            } else {
                records.extend([(u0, m0), (u1, m1)]);
            }
        }
    }
    // In t order, keeping each stretch's two records together.
    let mut pairs: Vec<[(f64, f64); 2]> = records.chunks(2).map(|c| [c[0], c[1]]).collect();
    pairs.sort_by(|x, y| x[0].0.total_cmp(&y[0].0));
    let mut records: Vec<(f64, f64)> = pairs.into_iter().flatten().collect();
    let measure_of = |records: &[(f64, f64)]| Measure { records: records.iter().map(|&(t, m)| (arc(t), m)).collect() };
    let shift = measure_of(&records).at(0.0).0;
    for r in &mut records {
        r.1 -= shift;
    }
    let measure = measure_of(&records);
    let mu = |t: f64| measure.at(arc(t)).0;
    let key_length = measure.at(posed_len).0;
    let own_twist = KeyCurve::resolve(twist, twist.keys.iter().map(|k| mu(k.0)).collect(), key_length, closed, 0.0);
    let own_scale = KeyCurve::resolve(scale, scale.keys.iter().map(|k| mu(k.0)).collect(), key_length, closed, 1.0);
    let closing = pre_table.closing;
    let spread = |m: f64| if key_length > 0.0 { -closing * m / key_length } else { 0.0 };
    // The seam's jump of the posed untwisted frames against the pre-handle ones.
    let jump = wrap(posed.closing - closing);

    // Each handle's keys, checked against the curve's own keys and each other.
    let mut twist_keys: Vec<HandleKey> = Vec::new();
    let mut scale_keys: Vec<HandleKey> = Vec::new();
    for (i, h) in handles.iter().enumerate() {
        match h.turn {
            Some(Turn::Twist(theta)) => twist_keys.push(HandleKey { t: h.t, handle: i, value: KeyValue::Exact(theta) }),
            Some(Turn::X(x)) => {
                let lcf = posed.lcf_at(h.t);
                let frame = lcf.frame.twisted(-lcf.theta);
                let z = frame.z;
                let across = x - z * x.dot(z);
                if across.length() <= X_ALONG_TANGENT * x.length() {
                    return Err(HandleError {
                        handle: i,
                        field: Some("x"),
                        message: format!(
                            "x runs along the tangent (the solved curve's lz at t = {} is [{:.4}, {:.4}, {:.4}]): it names no direction in the normal plane",
                            h.t, z.x, z.y, z.z
                        ),
                    });
                }
                let target = across.normalize();
                twist_keys.push(HandleKey {
                    t: h.t,
                    handle: i,
                    value: KeyValue::Turn(target.dot(frame.y).atan2(target.dot(frame.x))),
                });
            }
            None => {}
        }
        if let Some(s) = h.scale {
            scale_keys.push(HandleKey { t: h.t, handle: i, value: KeyValue::Exact(s) });
        }
    }
    let field_of = |i: usize| match handles[i].turn {
        Some(Turn::X(_)) => "x",
        _ => "twist_degrees",
    };
    clashes(&twist_keys, twist, "twist", &field_of)?;
    clashes(&scale_keys, scale, "scale", &|_| "scale")?;

    let k = samples - 1;
    let sample_below = |t: f64| ((t * k as f64 + 1e-9).floor() as usize).min(k);
    let gap_before = |p: &Piece| offset_at(&pre_table, &posed, sample_below(p.a));
    let open_start = |p: &Piece| !closed && p.a <= 0.0;
    let open_end = |p: &Piece| !closed && p.b >= 1.0;

    // Δθ: walk the pieces in order, each blending from the gap before it, through its handles,
    // to the gap after, with whole turns chosen to twist least. Values of keys past the seam
    // are handled in the walk's continuous frame (less the seam's jump) and put back after.
    let mut dtwist: Vec<(f64, f64)> = Vec::new();
    let first_gap = pieces.first().filter(|p| !open_start(p)).map(gap_before);
    let mut prev = first_gap.unwrap_or(0.0);
    let start_value = prev;
    for (n, p) in pieces.iter().enumerate() {
        let crosses = p.b > 1.0;
        // (u, value in the walk's frame): u = t, or t + 1 past the seam of a crossing piece.
        let mut keys: Vec<(f64, f64)> = Vec::new();
        if !open_start(p) {
            keys.push((p.a, prev));
        }
        for (u, hk) in keys_in(p, &twist_keys) {
            let past = if u > 1.0 { jump } else { 0.0 };
            let m = mu(hk.t);
            let base = own_twist.value(m) + spread(m);
            let at_end = (u == p.a && !open_start(p)) || (u == p.b && !open_end(p));
            if at_end {
                return Err(HandleError {
                    handle: hk.handle,
                    field: Some("reach"),
                    message: format!(
                        "the handle's twist sits at its reach's end (t = {}), where the curve's frames must be as before: give a reach that holds t inside",
                        hk.t
                    ),
                });
            }
            let value = match hk.value {
                KeyValue::Exact(theta) => theta - own_twist.value(m) - past,
                KeyValue::Turn(delta) => near(delta - base - past, prev),
            };
            keys.push((u, value));
            prev = value;
        }
        if !open_end(p) {
            let last = n + 1 == pieces.len();
            let value = if closed && last && pieces[0].b > 1.0 && n > 0 {
                // Back at the gap the walk began in (absolute values again, past the seam).
                start_value
            } else if closed && last && crosses {
                // The one piece crosses the seam: its end is its own start's gap, in the
                // walk's frame.
                start_value - jump
            } else {
                let next_gap = if last {
                    // Open curves: the gap up to t = 1; closed (seam in this gap): its part
                    // before the seam.
                    offset_at(&pre_table, &posed, k)
                } else {
                    gap_before(&pieces[n + 1])
                };
                near(next_gap - if crosses { jump } else { 0.0 }, prev)
            };
            keys.push((p.b, value));
            prev = value;
        }
        emit(&mut dtwist, &keys, crosses, jump, &mu, twist_interp(twist.interpolation));
        if crosses {
            // The pieces after a crossing one lie past the seam: back to absolute values.
            prev += jump;
        }
    }

    // Δs: only pieces with scale handles, from 0 at their ends.
    let mut dscale: Vec<(f64, f64)> = Vec::new();
    for p in &pieces {
        let crosses = p.b > 1.0;
        let inside = keys_in(p, &scale_keys);
        if inside.is_empty() {
            continue;
        }
        let mut keys: Vec<(f64, f64)> = Vec::new();
        if !open_start(p) {
            keys.push((p.a, 0.0));
        }
        for (u, hk) in inside {
            if (u == p.a && !open_start(p)) || (u == p.b && !open_end(p)) {
                return Err(HandleError {
                    handle: hk.handle,
                    field: Some("reach"),
                    message: format!(
                        "the handle's scale sits at its reach's end (t = {}), where the curve's frames must be as before: give a reach that holds t inside",
                        hk.t
                    ),
                });
            }
            let KeyValue::Exact(s) = hk.value else { unreachable!("scale keys are exact") };
            keys.push((u, s - own_scale.value(mu(hk.t))));
        }
        if !open_end(p) {
            keys.push((p.b, 0.0));
        }
        emit(&mut dscale, &keys, crosses, 0.0, &mu, twist_interp(scale.interpolation));
    }
    dtwist.sort_by(|x, y| x.0.total_cmp(&y.0));
    dscale.sort_by(|x, y| x.0.total_cmp(&y.0));
    if records.len() > MAX_RECORDS {
        let handle = handles.iter().position(constrains).unwrap_or(0);
        return Err(HandleError {
            handle,
            field: Some("reach"),
            message: format!(
                "the reaches of this curve are cut into {} stretches by its keys; at most {}",
                records.len() / 2,
                MAX_RECORDS / 2
            ),
        });
    }
    for (set, what) in [(&dtwist, "twist"), (&dscale, "scale")] {
        if set.len() > MAX_KEYS {
            let handle = handles.iter().position(constrains).unwrap_or(0);
            return Err(HandleError {
                handle,
                field: Some("reach"),
                message: format!(
                    "the reaches and handles of this curve need {} {what} keys; at most {MAX_KEYS}",
                    set.len()
                ),
            });
        }
    }
    Ok(Some(LocalKeys {
        measure: records,
        twist: Keys { interpolation: twist_interp(twist.interpolation), keys: dtwist },
        scale: Keys { interpolation: twist_interp(scale.interpolation), keys: dscale },
        closing,
    }))
}

/// The handle keys inside piece `p`, with their u (t, or t + 1 past the seam of a piece that
/// crosses it), in u order.
fn keys_in<'a>(p: &Piece, keys: &'a [HandleKey]) -> Vec<(f64, &'a HandleKey)> {
    let mut inside: Vec<(f64, &HandleKey)> = keys
        .iter()
        .filter_map(|hk| {
            let u = if p.b > 1.0 && hk.t < p.a { hk.t + 1.0 } else { hk.t };
            (u >= p.a && u <= p.b).then_some((u, hk))
        })
        .collect();
    inside.sort_by(|x, y| x.0.total_cmp(&y.0));
    inside
}

/// Corrections blend linearly where the curve's keys do, else by eq 16 (never the global
/// cubic: a correction must stay put outside its reach).
fn twist_interp(own: Interpolation) -> Interpolation {
    match own {
        Interpolation::Linear => Interpolation::Linear,
        _ => Interpolation::Cosine,
    }
}

/// Appends a piece's keys (u, value) as (t, value) keys: a piece that crosses the seam is cut
/// there, the blend's value at u = 1 ending the part before it and starting (with the seam's
/// jump) the part after it.
fn emit(
    out: &mut Vec<(f64, f64)>,
    keys: &[(f64, f64)],
    crosses: bool,
    jump: f64,
    mu: &dyn Fn(f64) -> f64,
    interpolation: Interpolation,
) {
    if !crosses {
        out.extend_from_slice(keys);
        return;
    }
    // μ in the walk's continuous frame: past the seam one period on.
    let period = mu(1.0) - mu(0.0);
    let mu_u = |u: f64| if u > 1.0 { mu(u - 1.0) + period } else { mu(u) };
    let cut = keys.iter().position(|k| k.0 > 1.0).unwrap_or(keys.len());
    let seam = if cut == 0 {
        keys[0].1
    } else if cut == keys.len() {
        keys[cut - 1].1
    } else {
        let ((u0, v0), (u1, v1)) = (keys[cut - 1], keys[cut]);
        let (m0, m1, m) = (mu_u(u0), mu_u(u1), mu_u(1.0));
        let sigma = if m1 > m0 { ((m - m0) / (m1 - m0)).clamp(0.0, 1.0) } else { 0.0 };
        let w = match interpolation {
            Interpolation::Linear => sigma,
            _ => (1.0 - (sigma * PI).cos()) * 0.5,
        };
        v0 + (v1 - v0) * w
    };
    for &(u, v) in &keys[..cut] {
        if u < 1.0 {
            out.push((u, v));
        }
    }
    out.push((1.0, seam));
    out.push((0.0, seam + jump));
    for &(u, v) in &keys[cut..] {
        if u > 1.0 {
            out.push((u - 1.0, v + jump));
        }
    }
}

/// A handle key at the t of another handle's key of the same set, or of the curve's own key, is
/// an error (one key per t, as without reaches).
fn clashes(
    keys: &[HandleKey],
    own: &Keys,
    what: &str,
    field: &dyn Fn(usize) -> &'static str,
) -> Result<(), HandleError> {
    for (n, hk) in keys.iter().enumerate() {
        let other = if let Some(o) = keys[..n].iter().find(|o| o.t == hk.t) {
            Some(format!("handles[{}]", o.handle))
        } else if own.keys.iter().any(|k| k.0 == hk.t) {
            Some(format!("a {what} key of the curve"))
        } else {
            None
        };
        if let Some(other) = other {
            return Err(HandleError {
                handle: hk.handle,
                field: Some(field(hk.handle)),
                message: format!("{other} already sets the {what} at t = {} (one {what} key per t)", hk.t),
            });
        }
    }
    Ok(())
}
