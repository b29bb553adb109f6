//! How fast the deform pass's bytes can move through each path WGSL offers, on whatever adapter
//! wgpu picks (`WGPU_ADAPTER_NAME` as for `axdeform`): the evidence behind "Against the
//! bandwidth ceiling" in BENCHMARKS.md. Each pass moves 1 M vertices' worth in quads (24 bytes
//! read and 12 written a vertex; `compact_reads`: a 12-byte binding, what a compact layout would
//! read) and does no math; the copy is a buffer-to-buffer copy of the
//! bindings (its rate counts the bytes read and written). Uniform buffers, which lavapipe gathers
//! from, are not a path here: a binding holds 64 KiB (`maxUniformBufferRange`), the bindings of
//! 2,730 vertices.
//!
//! Run: `cargo run --release --example access_paths`.

use std::time::Instant;

use axdeform::gpu::GpuContext;
use wgpu::util::DeviceExt;

const VERTICES: u32 = 1 << 20;
const WIDTH_LOG2: u32 = 14;
const ROUNDS: usize = 15;

fn texture(ctx: &GpuContext, texels: u32, format: wgpu::TextureFormat, usage: wgpu::TextureUsages) -> wgpu::Texture {
    let width = 1 << WIDTH_LOG2;
    ctx.device.create_texture(&wgpu::TextureDescriptor {
        label: None,
        size: wgpu::Extent3d { width, height: texels.div_ceil(width), depth_or_array_layers: 1 },
        mip_level_count: 1,
        sample_count: 1,
        dimension: wgpu::TextureDimension::D2,
        format,
        usage,
        view_formats: &[],
    })
}

/// The best wall time of `ROUNDS` submissions of what `record` encodes, in ms (the best, as
/// `axdeform bench` takes for its ceiling: the host's other load only adds).
fn best_ms(ctx: &GpuContext, record: impl Fn(&mut wgpu::CommandEncoder)) -> f64 {
    let times: Vec<f64> = (0..ROUNDS)
        .map(|_| {
            let mut encoder = ctx.device.create_command_encoder(&Default::default());
            record(&mut encoder);
            let start = Instant::now();
            ctx.queue.submit([encoder.finish()]);
            ctx.wait().expect("the pass completes");
            start.elapsed().as_secs_f64() * 1e3
        })
        .collect();
    times.into_iter().fold(f64::INFINITY, f64::min)
}

fn main() {
    let ctx = GpuContext::new().expect("an adapter");
    let quads = VERTICES / 4;
    let (read, written) = (u64::from(quads) * 96, u64::from(quads) * 48);
    let words: Vec<u32> = (0..quads * 24).map(|i| i.wrapping_mul(2_654_435_761)).collect();
    let storage = |contents: &[u8], usage| {
        ctx.device.create_buffer_init(&wgpu::util::BufferInitDescriptor { label: None, contents, usage })
    };
    let params = storage(bytemuck::cast_slice(&[quads, WIDTH_LOG2, 0, 0]), wgpu::BufferUsages::UNIFORM);
    let words_buf = storage(bytemuck::cast_slice(&words), wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC);
    let texels = texture(
        &ctx,
        quads * 6,
        wgpu::TextureFormat::Rgba32Uint,
        wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_DST,
    );
    let mut padded = words.clone();
    padded.resize((texels.width() * texels.height() * 4) as usize, 0);
    ctx.queue.write_texture(
        texels.as_image_copy(),
        bytemuck::cast_slice(&padded),
        wgpu::TexelCopyBufferLayout { offset: 0, bytes_per_row: Some(texels.width() * 16), rows_per_image: None },
        texels.size(),
    );
    let out = ctx.device.create_buffer(&wgpu::BufferDescriptor {
        label: None,
        size: written.max(read),
        usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    });
    let out_texels = texture(&ctx, quads * 3, wgpu::TextureFormat::Rgba32Float, wgpu::TextureUsages::STORAGE_BINDING);
    let module = ctx.device.create_shader_module(wgpu::ShaderModuleDescriptor {
        label: Some("access_paths"),
        source: wgpu::ShaderSource::Wgsl(include_str!("access_paths.wgsl").into()),
    });
    let texels_view = texels.create_view(&Default::default());
    let out_view = out_texels.create_view(&Default::default());

    println!("adapter: {}", ctx.adapter_name());
    println!("{} vertices: {} MB read, {} MB written a pass", VERTICES, read / 1_000_000, written / 1_000_000);
    let copy = best_ms(&ctx, |e| e.copy_buffer_to_buffer(&words_buf, 0, &out, 0, read));
    let copy_gbs = 2.0 * read as f64 / copy / 1e6;
    println!("{:<16} {:>8.2} ms  {:>6.1} GB/s (read + written: the ceiling)", "buffer copy", copy, copy_gbs);
    let groups = quads.div_ceil(64);
    for entry in ["storage_reads", "compact_reads", "texture_reads", "storage_writes", "texture_writes"] {
        let pipeline = ctx.device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
            label: Some(entry),
            layout: None,
            module: &module,
            entry_point: Some(entry),
            compilation_options: Default::default(),
            cache: None,
        });
        let mut entries = vec![wgpu::BindGroupEntry { binding: 0, resource: params.as_entire_binding() }];
        entries.push(match entry {
            "storage_reads" | "compact_reads" => {
                wgpu::BindGroupEntry { binding: 1, resource: words_buf.as_entire_binding() }
            }
            "texture_reads" => {
                wgpu::BindGroupEntry { binding: 2, resource: wgpu::BindingResource::TextureView(&texels_view) }
            }
            "texture_writes" => {
                wgpu::BindGroupEntry { binding: 4, resource: wgpu::BindingResource::TextureView(&out_view) }
            }
            _ => wgpu::BindGroupEntry { binding: 3, resource: out.as_entire_binding() },
        });
        if entry.ends_with("_reads") {
            entries.push(wgpu::BindGroupEntry { binding: 3, resource: out.as_entire_binding() });
        }
        let group = ctx.device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: None,
            layout: &pipeline.get_bind_group_layout(0),
            entries: &entries,
        });
        let ms = best_ms(&ctx, |e| {
            let mut pass = e.begin_compute_pass(&Default::default());
            pass.set_pipeline(&pipeline);
            pass.set_bind_group(0, &group, &[]);
            let x = groups.min(ctx.limits.max_compute_workgroups_per_dimension);
            pass.dispatch_workgroups(x, groups.div_ceil(x), 1);
        });
        let bytes = match entry {
            "compact_reads" => read / 2 + written,
            e if e.ends_with("_reads") => read + written,
            _ => written,
        };
        let gbs = bytes as f64 / ms / 1e6;
        println!("{entry:<16} {ms:>8.2} ms  {gbs:>6.1} GB/s ({:.0} % of the copy's rate)", 100.0 * gbs / copy_gbs);
    }
}
