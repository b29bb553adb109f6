//! An application embedding axdeform on its own device (docs/design.md §8): it opens the GPU itself,
//! hands axdeform a context built from that device, binds a generated tube once, then every
//! frame moves an LCF handle, records the pose into its own command encoder and draws the mesh
//! with its own render pipeline straight from the engine's position and normal buffers — no
//! read-back of positions — into an offscreen texture. The last frame is written as a PNG.
//!
//! Run: `cargo run --release --example embed -- OUT.png` (lavapipe works: no window needed).

use std::error::Error;

use axdeform::BoundScene;
use axdeform::glam::{DVec3, Vec3};
use axdeform::gpu::{GpuContext, GpuEngine};
use axdeform::pose::hierarchy;
use axdeform::rig::{CurveBuilder, Handle, RigBuilder};
// The wgpu axdeform is built on, re-exported: the app needs no guess at its version.
use axdeform::wgpu;

const WIDTH: u32 = 640;
const HEIGHT: u32 = 480;
const FRAMES: usize = 8;

/// The app's own shader: the engine's positions and normals as two vertex buffers.
const SHADER: &str = r#"
struct Camera { view_proj: mat4x4<f32> }
@group(0) @binding(0) var<uniform> camera: Camera;

struct Out {
    @builtin(position) clip: vec4<f32>,
    @location(0) normal: vec3<f32>,
}

@vertex
fn vs(@location(0) position: vec3<f32>, @location(1) normal: vec3<f32>) -> Out {
    return Out(camera.view_proj * vec4<f32>(position, 1.0), normal);
}

@fragment
fn fs(f: Out) -> @location(0) vec4<f32> {
    let light = normalize(vec3<f32>(0.4, 0.8, 0.6));
    let shade = 0.3 + 0.7 * abs(dot(normalize(f.normal), light));
    return vec4<f32>(vec3<f32>(0.25, 0.5, 0.85) * shade, 1.0);
}
"#;

fn main() -> Result<(), Box<dyn Error>> {
    let out = std::env::args().nth(1).unwrap_or_else(|| "embed.png".to_owned());

    // The application's device, opened the way a windowed app would.
    let instance = wgpu::Instance::new(wgpu::InstanceDescriptor::new_without_display_handle_from_env());
    let adapter = pollster::block_on(instance.request_adapter(&wgpu::RequestAdapterOptions::default()))?;
    let (device, queue) = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
        label: Some("embed"),
        required_limits: adapter.limits(),
        ..Default::default()
    }))?;
    let ctx = GpuContext::from_device(device.clone(), queue.clone(), adapter.get_info());
    println!("adapter: {}", ctx.adapter_name());

    // Bind once: a tube along +X on a straight curve, and the tube's faces for the normals pass.
    let mesh = axdeform::shapes::tube(0.0, 4.0, 0.3, 160, 32);
    // The rig, built in code (no JSON): one straight curve of nine control points along the tube.
    let points: Vec<DVec3> = (0..9).map(|i| DVec3::new(i as f64 * 0.5, 0.0, 0.0)).collect();
    let rig = RigBuilder::new().curve(CurveBuilder::control_points("rod", &points)).build()?;
    let mut scene = BoundScene::bind(rig, mesh.positions.clone())?;
    let mut engine = GpuEngine::new(&ctx, &scene)?;
    engine.set_faces(&mesh.triangles)?;

    // The app's drawing: its own pipeline, reading the engine's buffers as vertex buffers.
    let indices: Vec<u32> = mesh.triangles.iter().flatten().copied().collect();
    let index_buffer = device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("embed.indices"),
        size: (indices.len() * 4) as u64,
        usage: wgpu::BufferUsages::INDEX | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    });
    queue.write_buffer(&index_buffer, 0, bytemuck::cast_slice(&indices));
    let camera = device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("embed.camera"),
        size: 64,
        usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    });
    let view =
        axdeform::glam::camera::rh::view::look_at_mat4(Vec3::new(2.0, 2.5, 6.5), Vec3::new(2.0, 0.4, 0.0), Vec3::Y);
    let proj = axdeform::glam::camera::rh::proj::directx::perspective(
        40f32.to_radians(),
        WIDTH as f32 / HEIGHT as f32,
        0.1,
        50.0,
    );
    queue.write_buffer(&camera, 0, bytemuck::cast_slice(&(proj * view).to_cols_array()));
    let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
        label: Some("embed"),
        entries: &[wgpu::BindGroupLayoutEntry {
            binding: 0,
            visibility: wgpu::ShaderStages::VERTEX,
            ty: wgpu::BindingType::Buffer {
                ty: wgpu::BufferBindingType::Uniform,
                has_dynamic_offset: false,
                min_binding_size: None,
            },
            count: None,
        }],
    });
    let bind_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
        label: Some("embed"),
        layout: &layout,
        entries: &[wgpu::BindGroupEntry { binding: 0, resource: camera.as_entire_binding() }],
    });
    let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
        label: Some("embed"),
        source: wgpu::ShaderSource::Wgsl(SHADER.into()),
    });
    let format = wgpu::TextureFormat::Rgba8UnormSrgb;
    let depth_format = wgpu::TextureFormat::Depth32Float;
    // Both buffers: 3 × f32 a vertex, tightly packed, mesh order (GpuEngine::positions docs).
    let position_attr = wgpu::vertex_attr_array![0 => Float32x3];
    let normal_attr = wgpu::vertex_attr_array![1 => Float32x3];
    let pipeline = device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
        label: Some("embed"),
        layout: Some(&device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("embed"),
            bind_group_layouts: &[Some(&layout)],
            immediate_size: 0,
        })),
        vertex: wgpu::VertexState {
            module: &module,
            entry_point: Some("vs"),
            compilation_options: Default::default(),
            buffers: &[
                Some(wgpu::VertexBufferLayout {
                    array_stride: 12,
                    step_mode: wgpu::VertexStepMode::Vertex,
                    attributes: &position_attr,
                }),
                Some(wgpu::VertexBufferLayout {
                    array_stride: 12,
                    step_mode: wgpu::VertexStepMode::Vertex,
                    attributes: &normal_attr,
                }),
            ],
        },
        primitive: wgpu::PrimitiveState::default(),
        depth_stencil: Some(wgpu::DepthStencilState {
            format: depth_format,
            depth_write_enabled: Some(true),
            depth_compare: Some(wgpu::CompareFunction::Less),
            stencil: Default::default(),
            bias: Default::default(),
        }),
        multisample: Default::default(),
        fragment: Some(wgpu::FragmentState {
            module: &module,
            entry_point: Some("fs"),
            compilation_options: Default::default(),
            targets: &[Some(format.into())],
        }),
        multiview_mask: None,
        cache: None,
    });
    let extent = wgpu::Extent3d { width: WIDTH, height: HEIGHT, depth_or_array_layers: 1 };
    let texture = |format, usage| {
        device.create_texture(&wgpu::TextureDescriptor {
            label: Some("embed.target"),
            size: extent,
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format,
            usage,
            view_formats: &[],
        })
    };
    let color = texture(format, wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::COPY_SRC);
    let depth = texture(depth_format, wgpu::TextureUsages::RENDER_ATTACHMENT);
    let (color_view, depth_view) = (color.create_view(&Default::default()), depth.create_view(&Default::default()));
    let normals = engine.normals().expect("faces were given").clone();

    for frame in 0..FRAMES {
        // The user drags the frame at the rod's middle up and turns it; the tip follows a second
        // handle. Solved on the CPU per curve; nothing here walks the vertices.
        let phase = frame as f64 / (FRAMES - 1) as f64;
        scene.rig.curves[0].handles = vec![
            Handle::at(0.0).position(DVec3::ZERO).tangent(DVec3::X).twist_degrees(0.0),
            Handle::at(0.5).position(DVec3::new(2.0, 0.7 * phase, 0.0)).twist_degrees(90.0 * phase),
            Handle::at(1.0).position(DVec3::new(3.8, -0.3 * phase, 0.4 * phase)),
        ];
        let posed = hierarchy::resolve(&scene.rig, &scene.rest_tables)?;
        let mut encoder = device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("frame") });
        engine.encode_pose(&mut encoder, &posed)?;
        {
            let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
                label: Some("embed.draw"),
                color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                    view: &color_view,
                    depth_slice: None,
                    resolve_target: None,
                    ops: wgpu::Operations {
                        load: wgpu::LoadOp::Clear(wgpu::Color::WHITE),
                        store: wgpu::StoreOp::Store,
                    },
                })],
                depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                    view: &depth_view,
                    depth_ops: Some(wgpu::Operations { load: wgpu::LoadOp::Clear(1.0), store: wgpu::StoreOp::Store }),
                    stencil_ops: None,
                }),
                timestamp_writes: None,
                occlusion_query_set: None,
                multiview_mask: None,
            });
            pass.set_pipeline(&pipeline);
            pass.set_bind_group(0, &bind_group, &[]);
            pass.set_vertex_buffer(0, engine.positions().slice(..));
            pass.set_vertex_buffer(1, normals.slice(..));
            pass.set_index_buffer(index_buffer.slice(..), wgpu::IndexFormat::Uint32);
            pass.draw_indexed(0..indices.len() as u32, 0, 0..1);
        }
        // The frame is submitted and not waited for: the next one is recorded at once.
        queue.submit([encoder.finish()]);
    }

    // Only the picture of the last frame is read back, to write the PNG.
    let row = (WIDTH * 4).next_multiple_of(wgpu::COPY_BYTES_PER_ROW_ALIGNMENT);
    let staging = device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("embed.png"),
        size: u64::from(row * HEIGHT),
        usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    });
    let mut encoder = device.create_command_encoder(&Default::default());
    encoder.copy_texture_to_buffer(
        color.as_image_copy(),
        wgpu::TexelCopyBufferInfo {
            buffer: &staging,
            layout: wgpu::TexelCopyBufferLayout { offset: 0, bytes_per_row: Some(row), rows_per_image: None },
        },
        extent,
    );
    queue.submit([encoder.finish()]);
    let (tx, rx) = std::sync::mpsc::channel();
    staging.map_async(wgpu::MapMode::Read, .., move |r| {
        let _ = tx.send(r);
    });
    device.poll(wgpu::PollType::Wait { submission_index: None, timeout: Some(std::time::Duration::from_secs(120)) })?;
    rx.recv()??;
    let mapped = staging.get_mapped_range(..)?;
    let mut rgba = Vec::with_capacity((WIDTH * HEIGHT * 4) as usize);
    for y in 0..HEIGHT as usize {
        rgba.extend_from_slice(&mapped[y * row as usize..y * row as usize + WIDTH as usize * 4]);
    }
    let file = std::io::BufWriter::new(std::fs::File::create(&out)?);
    let mut png = png::Encoder::new(file, WIDTH, HEIGHT);
    png.set_color(png::ColorType::Rgba);
    png.set_depth(png::BitDepth::Eight);
    png.write_header()?.write_image_data(&rgba)?;
    println!("{FRAMES} frames posed and drawn from the engine's buffers; the last is {out}");
    Ok(())
}
