//! The span records of a pose, built on the CPU: for every curve and sample interval of its
//! posed table the `GpuSpan` the GPU's spans pass writes (`wgsl/frames_spans.wgsl`), from the
//! same f64 interpolants (`crate::frames::spans::Span`), narrowed to f32 once per pose.

use crate::frames::spans::Span;
use crate::frames::{FrameMethod, FrameTable};
use crate::gpu::types::GpuSpan;

fn v4(v: glam::DVec3, w: f64) -> [f32; 4] {
    [v.x as f32, v.y as f32, v.z as f32, w as f32]
}

/// Every curve's spans, K a curve (span curve·K + k covers samples k, k + 1; the last of each
/// curve is unused, as on the GPU).
#[must_use]
pub fn span_records(tables: &[FrameTable]) -> Vec<GpuSpan> {
    let k = tables.first().map_or(0, |t| t.samples.len());
    let mut out = vec![bytemuck::Zeroable::zeroed(); tables.len() * k];
    for (ci, t) in tables.iter().enumerate() {
        let h = 1.0 / (k - 1) as f64;
        for j in 0..k - 1 {
            let (a, b, ka, kb) = (&t.samples[j], &t.samples[j + 1], &t.keyed[j], &t.keyed[j + 1]);
            let sp = Span::between(a, ka, b, kb, h);
            let axis = match t.settings.method {
                FrameMethod::NormalProjection => t.settings.up,
                _ => a.frame.x,
            };
            out[ci * k + j] = GpuSpan {
                c0: v4(sp.origin[0], sp.theta[0]),
                c1: v4(sp.origin[1], sp.theta[1]),
                c2: v4(sp.origin[2], sp.theta[2]),
                c3: v4(sp.origin[3], sp.theta[3]),
                d1: v4(sp.tangent[1], sp.scale[0]),
                d2: v4(sp.tangent[2], sp.scale[1]),
                more: [sp.scale[2] as f32, sp.scale[3] as f32, ka.theta.cos() as f32, ka.theta.sin() as f32],
                axis: v4(axis, 0.0),
                frame_z: v4(a.frame.z, 0.0),
                normal_a: v4(a.normal, a.curvature),
                normal_b: v4(b.normal, b.curvature),
                kind: [t.settings.method.gpu_id(), ci as u32, 0, 0],
            };
        }
    }
    out
}
