//! Drawing the viewer's frame on the engine's device: the posed mesh from the engine's position,
//! normal and flag buffers (no read-back), then the curves and gizmos as lines over it, into the
//! 3D view's part of the window; egui draws its panel after. A frame can also be copied out of
//! its target to a PNG (the script's screenshots).

use std::path::Path;

use glam::DVec3;

use super::camera::Camera;
use crate::error::Error;
use crate::gpu::{GpuContext, shaders};
use crate::render::Line;

/// Bytes per line instance: two ends, a colour, a width.
const LINE_BYTES: u64 = 40;

/// Line widths in logical pixels: curves and gizmos, and the part under the cursor.
pub const LINE_PIXELS: f32 = 1.5;
/// See [`LINE_PIXELS`].
pub const HOVER_LINE_PIXELS: f32 = 3.5;

/// The depth format of the 3D view (and of the pass the panel is painted in after it).
pub const DEPTH: wgpu::TextureFormat = wgpu::TextureFormat::Depth32Float;

/// Which per-vertex colours the mesh is drawn with (a u32 per vertex, bit 0 orange, bit 1 red).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Colours {
    /// Plain surface.
    Plain,
    /// The region the GPU wrote for this frame's pose (`GpuEngine::region`: the fold bit and
    /// the flagged bit, what the exact passes confirmed).
    Live,
    /// The finished detection of the pose on screen, uploaded once it settled: red = flagged,
    /// orange = fold only, as `deform --detect`.
    Settled,
}

impl Colours {
    /// The colours to draw the pose of `generation` with: plain with detection off, the
    /// finished ones once the detection of that very pose (`settled`: its generation) is in,
    /// else the live region.
    #[must_use]
    pub fn of(detect_on: bool, settled: Option<u64>, generation: u64) -> Self {
        match (detect_on, settled) {
            (false, _) => Self::Plain,
            (true, Some(g)) if g == generation => Self::Settled,
            _ => Self::Live,
        }
    }
}

/// The surface's next texture to draw into; None (drawing nothing this frame) when there is
/// none now, and a surface that went out of date or was lost is configured again for the next.
pub fn acquire(
    surface: &wgpu::Surface<'_>,
    device: &wgpu::Device,
    config: &wgpu::SurfaceConfiguration,
) -> Option<wgpu::SurfaceTexture> {
    match surface.get_current_texture() {
        wgpu::CurrentSurfaceTexture::Success(f) | wgpu::CurrentSurfaceTexture::Suboptimal(f) => Some(f),
        wgpu::CurrentSurfaceTexture::Outdated | wgpu::CurrentSurfaceTexture::Lost => {
            surface.configure(device, config);
            None
        }
        _ => None,
    }
}

/// The engine and the renderer a view of `scene` draws with, on one device: the mesh's faces
/// given to the engine for its normals, except where they are too large for its one storage
/// binding (then the mesh is drawn flat-shaded).
pub fn engine_and_renderer(
    ctx: &GpuContext,
    format: wgpu::TextureFormat,
    scene: &crate::scene::BoundScene,
    triangles: &[[u32; 3]],
) -> Result<(crate::gpu::GpuEngine, Renderer), Error> {
    let mut engine = crate::gpu::GpuEngine::new(ctx, scene)?;
    match engine.set_faces(triangles) {
        Ok(()) | Err(Error::Unsupported { .. }) => {}
        Err(e) => return Err(e),
    }
    let renderer = Renderer::new(ctx, format, scene.rest_positions.len(), triangles);
    Ok((engine, renderer))
}

/// The viewer's pipelines and per-frame buffers.
pub struct Renderer {
    ctx: GpuContext,
    format: wgpu::TextureFormat,
    /// The mesh with the engine's normals, lit per vertex.
    mesh: wgpu::RenderPipeline,
    /// The mesh without normals, each face lit flat.
    faceted: wgpu::RenderPipeline,
    lines: wgpu::RenderPipeline,
    camera: wgpu::Buffer,
    bind_group: wgpu::BindGroup,
    indices: wgpu::Buffer,
    index_count: u32,
    /// Zeros: the colours of a plain surface.
    zeros: wgpu::Buffer,
    /// The settled detection's colours.
    settled: wgpu::Buffer,
    line_buffer: wgpu::Buffer,
    line_count: u32,
    depth: Option<(wgpu::Texture, wgpu::TextureView)>,
}

impl Renderer {
    /// Pipelines for a target of `format`, for a mesh of `vertex_count` vertices and these faces.
    #[must_use]
    pub fn new(ctx: &GpuContext, format: wgpu::TextureFormat, vertex_count: usize, triangles: &[[u32; 3]]) -> Self {
        let device = &ctx.device;
        let camera = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("axdeform.view.camera"),
            size: 96,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("axdeform.view"),
            entries: &[wgpu::BindGroupLayoutEntry {
                binding: 0,
                visibility: wgpu::ShaderStages::VERTEX_FRAGMENT,
                ty: wgpu::BindingType::Buffer {
                    ty: wgpu::BufferBindingType::Uniform,
                    has_dynamic_offset: false,
                    min_binding_size: None,
                },
                count: None,
            }],
        });
        let bind_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("axdeform.view"),
            layout: &layout,
            entries: &[wgpu::BindGroupEntry { binding: 0, resource: camera.as_entire_binding() }],
        });
        let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("axdeform.view"),
            bind_group_layouts: &[Some(&layout)],
            immediate_size: 0,
        });
        let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("axdeform.view"),
            source: wgpu::ShaderSource::Wgsl(shaders::VIEW.into()),
        });
        let position = wgpu::vertex_attr_array![0 => Float32x3];
        let normal = wgpu::vertex_attr_array![1 => Float32x3];
        let flags = wgpu::vertex_attr_array![2 => Uint32];
        // A line per instance: its ends, its colour and its width in pixels.
        let line_attrs = wgpu::vertex_attr_array![0 => Float32x3, 1 => Float32x3, 2 => Float32x3, 3 => Float32];
        let buffer = |stride, attributes| {
            Some(wgpu::VertexBufferLayout { array_stride: stride, step_mode: wgpu::VertexStepMode::Vertex, attributes })
        };
        let pipeline = |label, vs, fs, buffers: &[Option<wgpu::VertexBufferLayout>], topology, depth_write, compare| {
            device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
                label: Some(label),
                layout: Some(&pipeline_layout),
                vertex: wgpu::VertexState {
                    module: &module,
                    entry_point: Some(vs),
                    compilation_options: Default::default(),
                    buffers,
                },
                primitive: wgpu::PrimitiveState { topology, ..Default::default() },
                depth_stencil: Some(wgpu::DepthStencilState {
                    format: DEPTH,
                    depth_write_enabled: Some(depth_write),
                    depth_compare: Some(compare),
                    stencil: Default::default(),
                    bias: Default::default(),
                }),
                multisample: Default::default(),
                fragment: Some(wgpu::FragmentState {
                    module: &module,
                    entry_point: Some(fs),
                    compilation_options: Default::default(),
                    targets: &[Some(format.into())],
                }),
                multiview_mask: None,
                cache: None,
            })
        };
        let mesh = pipeline(
            "axdeform.view.mesh",
            "vs_mesh",
            "fs_mesh",
            &[buffer(12, &position), buffer(12, &normal), buffer(4, &flags)],
            wgpu::PrimitiveTopology::TriangleList,
            true,
            wgpu::CompareFunction::Less,
        );
        let faceted = pipeline(
            "axdeform.view.faceted",
            "vs_faceted",
            "fs_faceted",
            &[buffer(12, &position), None, buffer(4, &flags)],
            wgpu::PrimitiveTopology::TriangleList,
            true,
            wgpu::CompareFunction::Less,
        );
        // Curves and gizmos are drawn over the mesh: a curve runs inside its mesh, and a
        // handle must stay grabbable wherever it is.
        let lines = pipeline(
            "axdeform.view.lines",
            "vs_line",
            "fs_line",
            &[Some(wgpu::VertexBufferLayout {
                array_stride: LINE_BYTES,
                step_mode: wgpu::VertexStepMode::Instance,
                attributes: &line_attrs,
            })],
            wgpu::PrimitiveTopology::TriangleList,
            false,
            wgpu::CompareFunction::Always,
        );
        let flat: Vec<u32> = triangles.iter().flatten().copied().collect();
        let indices = ctx.buffer_with(
            "axdeform.view.indices",
            if flat.is_empty() { &[0u8; 12] } else { bytemuck::cast_slice(&flat) },
            wgpu::BufferUsages::INDEX,
        );
        let colour_buffer = |label| {
            device.create_buffer(&wgpu::BufferDescriptor {
                label: Some(label),
                size: (vertex_count.max(1) * 4) as u64,
                usage: wgpu::BufferUsages::VERTEX | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            })
        };
        let line_buffer = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("axdeform.view.lines"),
            size: LINE_BYTES * 4096,
            usage: wgpu::BufferUsages::VERTEX | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        Self {
            ctx: ctx.clone(),
            format,
            mesh,
            faceted,
            lines,
            camera,
            bind_group,
            indices,
            index_count: flat.len() as u32,
            zeros: colour_buffer("axdeform.view.plain"),
            settled: colour_buffer("axdeform.view.settled"),
            line_buffer,
            line_count: 0,
            depth: None,
        }
    }

    /// The colour format frames are drawn in.
    #[must_use]
    pub fn format(&self) -> wgpu::TextureFormat {
        self.format
    }

    /// Uploads a finished detection's colours: `flagged` red, `folds` (not flagged) orange.
    pub fn set_settled(&self, vertex_count: usize, flagged: &[u32], folds: &[u32]) {
        let mut colours = vec![0u32; vertex_count];
        for &v in folds {
            colours[v as usize] = crate::constants::FLAG_FOLD;
        }
        for &v in flagged {
            colours[v as usize] = crate::constants::FLAG_OVERLAP;
        }
        if !colours.is_empty() {
            self.ctx.queue.write_buffer(&self.settled, 0, bytemuck::cast_slice(&colours));
        }
    }

    /// Uploads this frame's camera and lines, each with its width in pixels (per frame:
    /// O(curve samples + handles)).
    pub fn prepare(&mut self, camera: &Camera, lines: &[(Line, f32)]) {
        let vp = camera.view_proj().as_mat4();
        let eye = camera.eye().as_vec3();
        let mut uniform = vp.to_cols_array().to_vec();
        uniform.extend([eye.x, eye.y, eye.z, 1.0]);
        uniform.extend([camera.view.width as f32, camera.view.height as f32, camera.near_far().0 as f32, 0.0]);
        self.ctx.queue.write_buffer(&self.camera, 0, bytemuck::cast_slice(&uniform));
        let data: Vec<f32> = lines
            .iter()
            .flat_map(|(l, width)| {
                let (a, b) = (l.a.as_vec3(), l.b.as_vec3());
                [a.x, a.y, a.z, b.x, b.y, b.z, l.color[0], l.color[1], l.color[2], *width]
            })
            .collect();
        let bytes = (data.len() * 4) as u64;
        if bytes > self.line_buffer.size() {
            self.line_buffer = self.ctx.device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("axdeform.view.lines"),
                size: bytes.next_power_of_two(),
                usage: wgpu::BufferUsages::VERTEX | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            });
        }
        if !data.is_empty() {
            self.ctx.queue.write_buffer(&self.line_buffer, 0, bytemuck::cast_slice(&data));
        }
        self.line_count = lines.len() as u32;
    }

    fn depth_view(&mut self, width: u32, height: u32) -> wgpu::TextureView {
        let fits = self.depth.as_ref().is_some_and(|(t, _)| t.width() == width && t.height() == height);
        if !fits {
            let texture = self.ctx.device.create_texture(&wgpu::TextureDescriptor {
                label: Some("axdeform.view.depth"),
                size: wgpu::Extent3d { width, height, depth_or_array_layers: 1 },
                mip_level_count: 1,
                sample_count: 1,
                dimension: wgpu::TextureDimension::D2,
                format: DEPTH,
                usage: wgpu::TextureUsages::RENDER_ATTACHMENT,
                view_formats: &[],
            });
            let view = texture.create_view(&Default::default());
            self.depth = Some((texture, view));
        }
        self.depth.as_ref().expect("made above").1.clone()
    }

    /// Records the 3D view into `target` (`size` pixels): cleared, the mesh in the camera's view
    /// rectangle, then the lines. `normals` None: shaded from the faces' own screen derivatives.
    /// The pass is returned open, so the panel is painted in it too (on a tiled software
    /// rasterizer a second pass over the same target costs a second walk over every tile).
    #[must_use]
    pub fn encode(
        &mut self,
        encoder: &mut wgpu::CommandEncoder,
        target: &wgpu::TextureView,
        size: (u32, u32),
        camera: &Camera,
        positions: &wgpu::Buffer,
        normals: Option<&wgpu::Buffer>,
        flags: &wgpu::Buffer,
        colours: Colours,
    ) -> wgpu::RenderPass<'static> {
        let depth = self.depth_view(size.0, size.1);
        let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some("axdeform.view"),
            color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                view: target,
                depth_slice: None,
                resolve_target: None,
                ops: wgpu::Operations {
                    load: wgpu::LoadOp::Clear(wgpu::Color { r: 0.98, g: 0.98, b: 0.98, a: 1.0 }),
                    store: wgpu::StoreOp::Store,
                },
            })],
            depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                view: &depth,
                depth_ops: Some(wgpu::Operations { load: wgpu::LoadOp::Clear(1.0), store: wgpu::StoreOp::Store }),
                stencil_ops: None,
            }),
            timestamp_writes: None,
            occlusion_query_set: None,
            multiview_mask: None,
        });
        let v = camera.view;
        let (w, h) = (size.0 as f32, size.1 as f32);
        let x0 = (v.x as f32).clamp(0.0, w - 1.0);
        let y0 = (v.y as f32).clamp(0.0, h - 1.0);
        pass.set_viewport(x0, y0, (v.width as f32).clamp(1.0, w - x0), (v.height as f32).clamp(1.0, h - y0), 0.0, 1.0);
        pass.set_bind_group(0, &self.bind_group, &[]);
        if self.index_count > 0 {
            match normals {
                Some(normals) => {
                    pass.set_pipeline(&self.mesh);
                    pass.set_vertex_buffer(1, normals.slice(..));
                }
                None => pass.set_pipeline(&self.faceted),
            }
            pass.set_vertex_buffer(0, positions.slice(..));
            let colour_source = match colours {
                Colours::Plain => &self.zeros,
                Colours::Live => flags,
                Colours::Settled => &self.settled,
            };
            pass.set_vertex_buffer(2, colour_source.slice(..));
            pass.set_index_buffer(self.indices.slice(..), wgpu::IndexFormat::Uint32);
            pass.draw_indexed(0..self.index_count, 0, 0..1);
        }
        if self.line_count > 0 {
            pass.set_pipeline(&self.lines);
            pass.set_vertex_buffer(0, self.line_buffer.slice(..));
            pass.draw(0..6, 0..self.line_count);
        }
        pass.forget_lifetime()
    }
}

/// A `size`-pixel texture of `format` that [`Renderer::encode`] can draw into and
/// [`crate::render::read_texture`] (or [`write_png`]) can read back: the viewer's screenshots
/// drawn off the window, and drawing with no window at all.
#[must_use]
pub fn copyable_target(ctx: &GpuContext, label: &str, format: wgpu::TextureFormat, size: (u32, u32)) -> wgpu::Texture {
    ctx.device.create_texture(&wgpu::TextureDescriptor {
        label: Some(label),
        size: wgpu::Extent3d { width: size.0, height: size.1, depth_or_array_layers: 1 },
        mip_level_count: 1,
        sample_count: 1,
        dimension: wgpu::TextureDimension::D2,
        format,
        usage: wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::COPY_SRC,
        view_formats: &[],
    })
}

/// Reads a texture of the view's format back and writes it as an RGBA PNG (the script's
/// screenshots). Waits for the GPU.
pub fn write_png(ctx: &GpuContext, texture: &wgpu::Texture, path: &Path) -> Result<(), Error> {
    let (width, height) = (texture.width(), texture.height());
    let mut rgba = crate::render::read_texture(ctx, texture)?;
    let bgra = matches!(texture.format(), wgpu::TextureFormat::Bgra8Unorm | wgpu::TextureFormat::Bgra8UnormSrgb);
    for px in rgba.chunks_exact_mut(4) {
        if bgra {
            px.swap(0, 2);
        }
        px[3] = 255;
    }
    crate::mesh::write_atomically(path, |w| crate::render::encode_png(w, width, height, &rgba))
}

/// A handle's gizmo size for a scene of this diagonal (world units: axes this long).
#[must_use]
pub fn gizmo_size(diagonal: f64) -> f64 {
    0.12 * diagonal.max(1e-9)
}

/// The selected handle's highlight: a larger square at its origin, in yellow.
#[must_use]
pub fn highlight(origin: DVec3, x: DVec3, y: DVec3, size: f64) -> Vec<Line> {
    crate::render::square_lines(origin, x, y, 0.22 * size, [0.95, 0.85, 0.0])
}
