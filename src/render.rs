//! Headless pictures through wgpu's render pipeline (works on lavapipe): a mesh shaded from a
//! camera that frames its bounding box, optional per-vertex colours (flagged regions), and lines
//! for the axial curves and a few LCF axes. Written as PNG.

use std::path::Path;

use glam::{DVec3, Vec3};

use crate::error::Error;
use crate::frames::FrameTable;
use crate::gpu::{GpuContext, shaders};
use crate::mesh::Mesh;

pub use crate::detect::{FLAGGED, FOLD, SURFACE};
/// Background.
pub const BACKGROUND: [u8; 3] = [250, 250, 250];

/// A line segment with a colour.
#[derive(Clone, Copy, Debug)]
pub struct Line {
    /// One end.
    pub a: DVec3,
    /// The other end.
    pub b: DVec3,
    /// Linear RGB.
    pub color: [f32; 3],
}

/// An LCF handle's glyph, unlike the plain LCF axes of [`curve_lines`]: a twist ring in the
/// normal plane (amber), a small square at the origin, and the axes twice as long in magenta
/// (lx), green (ly) and blue (lz), so a picture shows which frames the user placed. (Red is kept
/// for flagged vertices.)
#[must_use]
pub fn handle_lines(table: &FrameTable, t: f64, size: f64) -> Vec<Line> {
    let l = table.lcf_at(t);
    let (x, y, z) = (l.frame.x, l.frame.y, l.frame.z);
    let ring = 32;
    let on_ring = |i: usize| {
        let a = std::f64::consts::TAU * i as f64 / ring as f64;
        l.origin + (x * a.cos() + y * a.sin()) * (0.6 * size)
    };
    let mut lines: Vec<Line> =
        (0..ring).map(|i| Line { a: on_ring(i), b: on_ring(i + 1), color: [0.95, 0.6, 0.05] }).collect();
    lines.extend(square_lines(l.origin, x, y, 0.12 * size, [0.05, 0.05, 0.05]));
    for (dir, color) in [(x, [0.85, 0.1, 0.6]), (y, [0.1, 0.7, 0.2]), (z, [0.1, 0.3, 1.0])] {
        lines.push(Line { a: l.origin, b: l.origin + dir * size, color });
    }
    lines
}

/// A square about `origin` in the plane of the unit directions `x` and `y`, `half` from its
/// centre to each side: a handle's origin mark and its highlights.
#[must_use]
pub fn square_lines(origin: DVec3, x: DVec3, y: DVec3, half: f64, color: [f32; 3]) -> Vec<Line> {
    let corner = |sx: f64, sy: f64| origin + (x * sx + y * sy) * half;
    let square = [corner(1.0, 1.0), corner(-1.0, 1.0), corner(-1.0, -1.0), corner(1.0, -1.0)];
    (0..4).map(|i| Line { a: square[i], b: square[(i + 1) % 4], color }).collect()
}

/// The axial curve as a black polyline and lx (red), ly (green), lz (blue) at `axes` points.
#[must_use]
pub fn curve_lines(table: &FrameTable, axes: usize, axis_length: f64) -> Vec<Line> {
    let n = 256;
    let mut lines: Vec<Line> = (0..n)
        .map(|i| Line {
            a: table.lcf_at(i as f64 / n as f64).origin,
            b: table.lcf_at((i + 1) as f64 / n as f64).origin,
            color: [0.05, 0.05, 0.05],
        })
        .collect();
    for i in 0..axes {
        let t = (i as f64 + 0.5) / axes as f64;
        let l = table.lcf_at(t);
        for (dir, color) in
            [(l.frame.x, [0.75, 0.15, 0.8]), (l.frame.y, [0.1, 0.65, 0.1]), (l.frame.z, [0.1, 0.2, 0.9])]
        {
            lines.push(Line { a: l.origin, b: l.origin + dir * axis_length, color });
        }
    }
    lines
}

#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
struct Vertex {
    position: [f32; 3],
    normal: [f32; 3],
    color: [f32; 3],
}

#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
struct Camera {
    view_proj: [f32; 16],
    light: [f32; 4],
}

/// The camera every picture takes: looking at the box's centre from above and to the side, far
/// enough that its bounding sphere fits the narrower field of view; a light with it.
fn framing_camera(framing: (DVec3, DVec3), width: u32, height: u32) -> Camera {
    let (lo, hi) = framing;
    let centre = ((lo + hi) * 0.5).as_vec3();
    let radius = (((hi - lo).length() * 0.5) as f32).max(1e-6);
    let fov = 40f32.to_radians();
    let aspect = width as f32 / height as f32;
    let fit = (fov * 0.5).tan().min((fov * 0.5).tan() * aspect);
    let distance = radius / fit * 1.05;
    let dir = Vec3::new(0.55, 0.45, 1.0).normalize();
    let view = glam::camera::rh::view::look_at_mat4(centre + dir * distance, centre, Vec3::Y);
    // WebGPU's clip space: z in [0, 1], y up.
    let proj = glam::camera::rh::proj::directx::perspective(fov, aspect, distance * 0.05, distance * 4.0);
    Camera {
        view_proj: (proj * view).to_cols_array(),
        light: Vec3::new(0.4, 0.8, 0.6).normalize().extend(0.0).to_array(),
    }
}

/// The camera as a uniform: its buffer, the bind-group layout of group 0 and the group.
fn camera_binding(
    ctx: &GpuContext,
    label: &str,
    camera: &Camera,
) -> (wgpu::Buffer, wgpu::BindGroupLayout, wgpu::BindGroup) {
    let buffer = ctx.buffer_with(label, bytemuck::bytes_of(camera), wgpu::BufferUsages::UNIFORM);
    let layout = ctx.device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
        label: Some(label),
        entries: &[wgpu::BindGroupLayoutEntry {
            binding: 0,
            visibility: wgpu::ShaderStages::VERTEX | wgpu::ShaderStages::FRAGMENT,
            ty: wgpu::BindingType::Buffer {
                ty: wgpu::BufferBindingType::Uniform,
                has_dynamic_offset: false,
                min_binding_size: None,
            },
            count: None,
        }],
    });
    let group = ctx.device.create_bind_group(&wgpu::BindGroupDescriptor {
        label: Some(label),
        layout: &layout,
        entries: &[wgpu::BindGroupEntry { binding: 0, resource: buffer.as_entire_binding() }],
    });
    (buffer, layout, group)
}

/// Colour (sRGB, copyable) and depth textures of one picture, with their views.
struct Targets {
    color: wgpu::Texture,
    color_view: wgpu::TextureView,
    _depth: wgpu::Texture,
    depth_view: wgpu::TextureView,
}

const COLOR_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba8UnormSrgb;
const DEPTH_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Depth32Float;

fn targets(device: &wgpu::Device, width: u32, height: u32) -> Targets {
    let target = |format, usage| {
        device.create_texture(&wgpu::TextureDescriptor {
            label: Some("axdeform.render.target"),
            size: wgpu::Extent3d { width, height, depth_or_array_layers: 1 },
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format,
            usage,
            view_formats: &[],
        })
    };
    let color = target(COLOR_FORMAT, wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::COPY_SRC);
    let depth = target(DEPTH_FORMAT, wgpu::TextureUsages::RENDER_ATTACHMENT);
    let (color_view, depth_view) = (color.create_view(&Default::default()), depth.create_view(&Default::default()));
    Targets { color, color_view, _depth: depth, depth_view }
}

fn v3(p: DVec3) -> [f32; 3] {
    [p.x as f32, p.y as f32, p.z as f32]
}

/// The box a picture of `mesh` and `lines` frames: their bounding box.
#[must_use]
pub fn bounds(mesh: &Mesh, lines: &[Line]) -> (DVec3, DVec3) {
    crate::mesh::bbox(mesh.positions.iter().chain(lines.iter().flat_map(|l| [&l.a, &l.b])))
        .unwrap_or((DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY)))
}

/// Renders `mesh` (with `colors` per vertex, or the plain surface colour) and `lines` to RGBA8,
/// the camera framing `framing` (a box: lo, hi) or, without one, the picture's own bounds. A
/// sequence of pictures passes one box so the camera stays put.
pub fn render_rgba(
    ctx: &GpuContext,
    mesh: &Mesh,
    colors: Option<&[[f32; 3]]>,
    lines: &[Line],
    framing: Option<(DVec3, DVec3)>,
    width: u32,
    height: u32,
) -> Result<Vec<u8>, Error> {
    ctx.alive()?;
    ctx.checked("rendering", || {
        let device = &ctx.device;
        let normals = mesh.vertex_normals();
        let vertices: Vec<Vertex> = mesh
            .positions
            .iter()
            .enumerate()
            .map(|(i, p)| Vertex { position: v3(*p), normal: v3(normals[i]), color: colors.map_or(SURFACE, |c| c[i]) })
            .collect();
        let indices: Vec<u32> = mesh.triangles.iter().flatten().copied().collect();
        let line_vertices: Vec<Vertex> = lines
            .iter()
            .flat_map(|l| [l.a, l.b].map(|p| Vertex { position: v3(p), normal: [0.0, 0.0, 1.0], color: l.color }))
            .collect();
        let camera = framing_camera(framing.unwrap_or_else(|| bounds(mesh, lines)), width, height);
        let (_camera_buf, layout, bind_group) = camera_binding(ctx, "axdeform.render.camera", &camera);
        let vbuf = |label, data: &[Vertex]| {
            ctx.buffer_with(
                label,
                if data.is_empty() { &[0u8; 36] } else { bytemuck::cast_slice(data) },
                wgpu::BufferUsages::VERTEX,
            )
        };
        let mesh_vb = vbuf("axdeform.render.mesh", &vertices);
        let line_vb = vbuf("axdeform.render.lines", &line_vertices);
        let ibuf = ctx.buffer_with(
            "axdeform.render.indices",
            if indices.is_empty() { &[0u8; 12] } else { bytemuck::cast_slice(&indices) },
            wgpu::BufferUsages::INDEX,
        );
        let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("axdeform.render"),
            bind_group_layouts: &[Some(&layout)],
            immediate_size: 0,
        });
        let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("axdeform.render"),
            source: wgpu::ShaderSource::Wgsl(shaders::RENDER.into()),
        });
        let (color_format, depth_format) = (COLOR_FORMAT, DEPTH_FORMAT);
        let attributes = wgpu::vertex_attr_array![0 => Float32x3, 1 => Float32x3, 2 => Float32x3];
        // Lines are drawn over the surface (depth test off) so curves inside closed bodies show.
        let pipeline = |topology, fragment: &str, depth_compare| {
            device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
                label: Some("axdeform.render"),
                layout: Some(&pipeline_layout),
                vertex: wgpu::VertexState {
                    module: &module,
                    entry_point: Some("vs_main"),
                    compilation_options: Default::default(),
                    buffers: &[Some(wgpu::VertexBufferLayout {
                        array_stride: size_of::<Vertex>() as u64,
                        step_mode: wgpu::VertexStepMode::Vertex,
                        attributes: &attributes,
                    })],
                },
                primitive: wgpu::PrimitiveState { topology, ..Default::default() },
                depth_stencil: Some(wgpu::DepthStencilState {
                    format: depth_format,
                    depth_write_enabled: Some(depth_compare == wgpu::CompareFunction::LessEqual),
                    depth_compare: Some(depth_compare),
                    stencil: Default::default(),
                    bias: Default::default(),
                }),
                multisample: Default::default(),
                fragment: Some(wgpu::FragmentState {
                    module: &module,
                    entry_point: Some(fragment),
                    compilation_options: Default::default(),
                    targets: &[Some(color_format.into())],
                }),
                multiview_mask: None,
                cache: None,
            })
        };
        let surface = pipeline(wgpu::PrimitiveTopology::TriangleList, "fs_surface", wgpu::CompareFunction::LessEqual);
        let line_pipe = pipeline(wgpu::PrimitiveTopology::LineList, "fs_line", wgpu::CompareFunction::Always);
        let Targets { color, color_view, depth_view, .. } = targets(device, width, height);
        let mut encoder = device.create_command_encoder(&Default::default());
        {
            let bg = BACKGROUND.map(|c| (c as f64 / 255.0).powf(2.2));
            let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
                label: Some("axdeform.render"),
                color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                    view: &color_view,
                    depth_slice: None,
                    resolve_target: None,
                    ops: wgpu::Operations {
                        load: wgpu::LoadOp::Clear(wgpu::Color { r: bg[0], g: bg[1], b: bg[2], a: 1.0 }),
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
            pass.set_bind_group(0, &bind_group, &[]);
            if !indices.is_empty() {
                pass.set_pipeline(&surface);
                pass.set_vertex_buffer(0, mesh_vb.slice(..));
                pass.set_index_buffer(ibuf.slice(..), wgpu::IndexFormat::Uint32);
                pass.draw_indexed(0..indices.len() as u32, 0, 0..1);
            }
            if !line_vertices.is_empty() {
                pass.set_pipeline(&line_pipe);
                pass.set_vertex_buffer(0, line_vb.slice(..));
                pass.draw(0..line_vertices.len() as u32, 0..1);
            }
        }
        ctx.queue.submit([encoder.finish()]);
        read_texture(ctx, &color)
    })
}

/// Reads a 4-byte-per-texel texture (RGBA8 or BGRA8) back, rows top to bottom without padding,
/// in the texture's own byte order (waits for the GPU).
pub fn read_texture(ctx: &GpuContext, texture: &wgpu::Texture) -> Result<Vec<u8>, Error> {
    let (width, height) = (texture.width(), texture.height());
    let row = (width * 4).next_multiple_of(wgpu::COPY_BYTES_PER_ROW_ALIGNMENT);
    let readback = ctx.device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("axdeform.render.readback"),
        size: u64::from(row * height),
        usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    });
    let mut encoder = ctx.device.create_command_encoder(&Default::default());
    encoder.copy_texture_to_buffer(
        texture.as_image_copy(),
        wgpu::TexelCopyBufferInfo {
            buffer: &readback,
            layout: wgpu::TexelCopyBufferLayout { offset: 0, bytes_per_row: Some(row), rows_per_image: Some(height) },
        },
        wgpu::Extent3d { width, height, depth_or_array_layers: 1 },
    );
    ctx.queue.submit([encoder.finish()]);
    let (tx, rx) = std::sync::mpsc::channel();
    readback.map_async(wgpu::MapMode::Read, .., move |r| {
        let _ = tx.send(r);
    });
    ctx.wait()?;
    rx.recv()
        .map_err(|_| ctx.failure("picture readback never completed".into()))?
        .map_err(|e| ctx.failure(format!("mapping the picture: {e}")))?;
    let mapped = readback.get_mapped_range(..).map_err(|e| ctx.failure(format!("mapping: {e}")))?;
    let mut texels = Vec::with_capacity((width * height * 4) as usize);
    for y in 0..height as usize {
        texels.extend_from_slice(&mapped[y * row as usize..y * row as usize + width as usize * 4]);
    }
    drop(mapped);
    readback.unmap();
    Ok(texels)
}

/// Renders and writes a PNG (atomically).
pub fn render_png(
    ctx: &GpuContext,
    mesh: &Mesh,
    colors: Option<&[[f32; 3]]>,
    lines: &[Line],
    path: &Path,
) -> Result<(), Error> {
    let mut outputs = crate::output::Outputs::new();
    stage_png(&mut outputs, ctx, mesh, colors, lines, None, path)?;
    outputs.commit()
}

/// [`render_png`] as one output of a run that writes several, all or none.
pub fn stage_png(
    outputs: &mut crate::output::Outputs,
    ctx: &GpuContext,
    mesh: &Mesh,
    colors: Option<&[[f32; 3]]>,
    lines: &[Line],
    framing: Option<(DVec3, DVec3)>,
    path: &Path,
) -> Result<(), Error> {
    let (width, height) = (800, 600);
    let rgba = render_rgba(ctx, mesh, colors, lines, framing, width, height)?;
    outputs.stage(path, |w| encode_png(w, width, height, &rgba))
}

/// Encodes 8-bit RGBA pixels (rows top to bottom) as a PNG into `w`.
pub fn encode_png(w: impl std::io::Write, width: u32, height: u32, rgba: &[u8]) -> std::io::Result<()> {
    let mut enc = png::Encoder::new(w, width, height);
    enc.set_color(png::ColorType::Rgba);
    enc.set_depth(png::BitDepth::Eight);
    let mut writer = enc.write_header().map_err(std::io::Error::other)?;
    writer.write_image_data(rgba).map_err(std::io::Error::other)?;
    writer.finish().map_err(std::io::Error::other)
}

/// Draws a mesh straight from GPU buffers — an engine's positions and normals (3 × f32 a vertex,
/// `GpuEngine::positions`, `GpuEngine::normals`) — into an offscreen colour and depth target,
/// with the mesh's own triangles as the index buffer: what an app's frame does, and the `draw`
/// stage `axdeform bench` times. Nothing is read back.
pub struct BufferDraw {
    pipeline: wgpu::RenderPipeline,
    bind_group: wgpu::BindGroup,
    _camera: wgpu::Buffer,
    indices: wgpu::Buffer,
    index_count: u32,
    targets: Targets,
}

impl BufferDraw {
    /// A target of `width` × `height` framing the box `framing` (lo, hi) as [`render_rgba`] does.
    #[must_use]
    pub fn new(ctx: &GpuContext, triangles: &[[u32; 3]], framing: (DVec3, DVec3), width: u32, height: u32) -> Self {
        let device = &ctx.device;
        let (camera_buf, layout, bind_group) =
            camera_binding(ctx, "axdeform.draw.camera", &framing_camera(framing, width, height));
        let flat: Vec<u32> = triangles.iter().flatten().copied().collect();
        let indices = ctx.buffer_with(
            "axdeform.draw.indices",
            if flat.is_empty() { &[0u8; 12] } else { bytemuck::cast_slice(&flat) },
            wgpu::BufferUsages::INDEX,
        );
        let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("axdeform.draw"),
            source: wgpu::ShaderSource::Wgsl(shaders::DRAW.into()),
        });
        let (color_format, depth_format) = (COLOR_FORMAT, DEPTH_FORMAT);
        let position = wgpu::vertex_attr_array![0 => Float32x3];
        let normal = wgpu::vertex_attr_array![1 => Float32x3];
        let pipeline = device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
            label: Some("axdeform.draw"),
            layout: Some(&device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
                label: Some("axdeform.draw"),
                bind_group_layouts: &[Some(&layout)],
                immediate_size: 0,
            })),
            vertex: wgpu::VertexState {
                module: &module,
                entry_point: Some("vs_main"),
                compilation_options: Default::default(),
                buffers: &[
                    Some(wgpu::VertexBufferLayout {
                        array_stride: 12,
                        step_mode: wgpu::VertexStepMode::Vertex,
                        attributes: &position,
                    }),
                    Some(wgpu::VertexBufferLayout {
                        array_stride: 12,
                        step_mode: wgpu::VertexStepMode::Vertex,
                        attributes: &normal,
                    }),
                ],
            },
            primitive: wgpu::PrimitiveState::default(),
            depth_stencil: Some(wgpu::DepthStencilState {
                format: depth_format,
                depth_write_enabled: Some(true),
                depth_compare: Some(wgpu::CompareFunction::LessEqual),
                stencil: Default::default(),
                bias: Default::default(),
            }),
            multisample: Default::default(),
            fragment: Some(wgpu::FragmentState {
                module: &module,
                entry_point: Some("fs_main"),
                compilation_options: Default::default(),
                targets: &[Some(color_format.into())],
            }),
            multiview_mask: None,
            cache: None,
        });
        let targets = targets(device, width, height);
        Self { pipeline, bind_group, _camera: camera_buf, indices, index_count: flat.len() as u32, targets }
    }

    /// Records the draw of the mesh whose positions and normals are in these buffers.
    pub fn encode(&self, encoder: &mut wgpu::CommandEncoder, positions: &wgpu::Buffer, normals: &wgpu::Buffer) {
        let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some("axdeform.draw"),
            color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                view: &self.targets.color_view,
                depth_slice: None,
                resolve_target: None,
                ops: wgpu::Operations { load: wgpu::LoadOp::Clear(wgpu::Color::WHITE), store: wgpu::StoreOp::Store },
            })],
            depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                view: &self.targets.depth_view,
                depth_ops: Some(wgpu::Operations { load: wgpu::LoadOp::Clear(1.0), store: wgpu::StoreOp::Store }),
                stencil_ops: None,
            }),
            timestamp_writes: None,
            occlusion_query_set: None,
            multiview_mask: None,
        });
        pass.set_pipeline(&self.pipeline);
        pass.set_bind_group(0, &self.bind_group, &[]);
        pass.set_vertex_buffer(0, positions.slice(..));
        pass.set_vertex_buffer(1, normals.slice(..));
        pass.set_index_buffer(self.indices.slice(..), wgpu::IndexFormat::Uint32);
        pass.draw_indexed(0..self.index_count, 0, 0..1);
    }
}

/// What a picture of `scene` posed by `rig` (its own rig, or one at an animation time) draws
/// besides the mesh: the posed axial curves, a few LCF axes and a glyph at every LCF handle.
pub fn scene_lines(scene: &crate::scene::BoundScene, rig: &crate::rig::Rig, posed: &Mesh) -> Result<Vec<Line>, Error> {
    let (_, tables) = scene.pose(rig)?;
    let axis = 0.08 * posed.bbox_diagonal();
    let mut lines: Vec<_> = tables.iter().flat_map(|t| curve_lines(t, 5, axis)).collect();
    for (c, table) in rig.curves.iter().zip(&tables) {
        for h in &c.handles {
            lines.extend(handle_lines(table, h.t, 2.0 * axis));
        }
    }
    Ok(lines)
}

/// One picture of a series ([`tiles_rgba`]): a posed mesh, its colours (`None`: the plain
/// surface), and what else to draw.
pub struct Shot {
    /// The posed mesh.
    pub posed: Mesh,
    /// Colours per vertex, or the plain surface.
    pub colors: Option<Vec<[f32; 3]>>,
    /// Curves, axes and handles.
    pub lines: Vec<Line>,
}

impl Shot {
    /// A posed scene as `deform --png` draws it: the mesh with `colors` and [`scene_lines`].
    pub fn of_scene(
        scene: &crate::scene::BoundScene,
        rig: &crate::rig::Rig,
        posed: Mesh,
        colors: Option<Vec<[f32; 3]>>,
    ) -> Result<Self, Error> {
        let lines = scene_lines(scene, rig, &posed)?;
        Ok(Self { posed, colors, lines })
    }
}

/// Rows of shots as tiles of `w` × `h` pixels in one RGBA8 picture ((width, height, pixels)),
/// every tile framed on `framing` or on the box holding all of them, so they compare at one
/// scale.
pub fn tiles_rgba(
    ctx: &GpuContext,
    rows: &[Vec<&Shot>],
    w: u32,
    h: u32,
    framing: Option<(DVec3, DVec3)>,
) -> Result<(u32, u32, Vec<u8>), Error> {
    let frame = framing.unwrap_or_else(|| {
        rows.iter()
            .flatten()
            .map(|s| bounds(&s.posed, &s.lines))
            .fold((DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY)), |a, b| (a.0.min(b.0), a.1.max(b.1)))
    });
    let cols = rows.iter().map(Vec::len).max().unwrap_or(0) as u32;
    let (width, height) = (w * cols, h * rows.len() as u32);
    let mut rgba = vec![255u8; (width * height * 4) as usize];
    for (r, row) in rows.iter().enumerate() {
        for (c, s) in row.iter().enumerate() {
            let tile = render_rgba(ctx, &s.posed, s.colors.as_deref(), &s.lines, Some(frame), w, h)?;
            for y in 0..h {
                let from = (y * w * 4) as usize;
                let to = (((r as u32 * h + y) * width + c as u32 * w) * 4) as usize;
                rgba[to..to + (w * 4) as usize].copy_from_slice(&tile[from..from + (w * 4) as usize]);
            }
        }
    }
    Ok((width, height, rgba))
}

/// [`tiles_rgba`] written to a PNG at `path`.
pub fn tiles_png(ctx: &GpuContext, rows: &[Vec<&Shot>], w: u32, h: u32, path: &Path) -> Result<(), Error> {
    let (width, height, rgba) = tiles_rgba(ctx, rows, w, h, None)?;
    let file = std::fs::File::create(path).map_err(|e| Error::io(path, e))?;
    encode_png(std::io::BufWriter::new(file), width, height, &rgba).map_err(|e| Error::io(path, e))
}

/// Stages a picture of a posed scene (mesh, [`scene_lines`]) as one of a run's outputs, framed
/// on `framing` or on the picture's own bounds.
pub fn stage_scene_png(
    outputs: &mut crate::output::Outputs,
    ctx: &GpuContext,
    scene: &crate::scene::BoundScene,
    rig: &crate::rig::Rig,
    posed: &Mesh,
    colors: Option<&[[f32; 3]]>,
    framing: Option<(DVec3, DVec3)>,
    path: &Path,
) -> Result<(), Error> {
    let lines = scene_lines(scene, rig, posed)?;
    stage_png(outputs, ctx, posed, colors, &lines, framing, path)
}
