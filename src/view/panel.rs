//! Painting the side panel: egui's tessellated meshes and textures on the viewer's device, with
//! `wgsl/view_panel.wgsl`.
//!
//! The viewer paints egui itself rather than through egui-wgpu: that renderer's fragment shader
//! carries optional dithering and a software-filtering path behind uniform flags, and on
//! lavapipe it cost more than everything else in a frame (BENCHMARKS.md, *The viewer's frame*).
//! What egui hands over per frame is small — a few thousand vertices in points, sRGB-gamma
//! premultiplied colours, a font atlas updated by patches — so painting it is: one vertex and one
//! index buffer for all meshes, one draw per clipped mesh under its scissor rectangle.

use std::collections::HashMap;
use std::ops::Range;

use crate::gpu::{GpuContext, shaders};

/// A panel vertex as uploaded: egui's `Vertex` field by field (20 bytes).
#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
struct PanelVertex {
    points: [f32; 2],
    uv: [f32; 2],
    color: [u8; 4],
}

/// One egui texture on the GPU.
struct PanelTexture {
    texture: wgpu::Texture,
    group: wgpu::BindGroup,
}

/// One clipped mesh of this frame: its scissor rectangle in pixels, its texture, its indices.
struct PanelDraw {
    scissor: [u32; 4],
    texture: egui::TextureId,
    indices: Range<u32>,
    base_vertex: i32,
}

/// The panel's pipeline, textures and this frame's meshes.
pub struct PanelPainter {
    ctx: GpuContext,
    pipeline: wgpu::RenderPipeline,
    screen: wgpu::Buffer,
    screen_group: wgpu::BindGroup,
    texture_layout: wgpu::BindGroupLayout,
    textures: HashMap<egui::TextureId, PanelTexture>,
    samplers: HashMap<egui::TextureOptions, wgpu::Sampler>,
    vertices: wgpu::Buffer,
    indices: wgpu::Buffer,
    draws: Vec<PanelDraw>,
}

/// The surface format the viewer asks for: a gamma (non-sRGB) 8-bit format where offered —
/// egui's colours are gamma-encoded, so they go out as they are — else the first offered.
#[must_use]
pub fn surface_format(offered: &[wgpu::TextureFormat]) -> Option<wgpu::TextureFormat> {
    [wgpu::TextureFormat::Bgra8Unorm, wgpu::TextureFormat::Rgba8Unorm]
        .into_iter()
        .find(|f| offered.contains(f))
        .or_else(|| offered.first().copied())
}

fn empty_buffer(ctx: &GpuContext, label: &str, size: u64, usage: wgpu::BufferUsages) -> wgpu::Buffer {
    ctx.device.create_buffer(&wgpu::BufferDescriptor {
        label: Some(label),
        size,
        usage: usage | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    })
}

fn filter(f: egui::TextureFilter) -> wgpu::FilterMode {
    match f {
        egui::TextureFilter::Nearest => wgpu::FilterMode::Nearest,
        egui::TextureFilter::Linear => wgpu::FilterMode::Linear,
    }
}

/// The scissor rectangle of a clip rectangle (points) in a `size`-pixel target, or None where
/// nothing of it is on the target.
fn scissor(clip: egui::Rect, pixels_per_point: f32, size: [u32; 2]) -> Option<[u32; 4]> {
    let to_pixels = |v: f32, limit: u32| ((v * pixels_per_point).round().max(0.0) as u32).min(limit);
    let (x0, y0) = (to_pixels(clip.min.x, size[0]), to_pixels(clip.min.y, size[1]));
    let (x1, y1) = (to_pixels(clip.max.x, size[0]), to_pixels(clip.max.y, size[1]));
    (x1 > x0 && y1 > y0).then(|| [x0, y0, x1 - x0, y1 - y0])
}

impl PanelPainter {
    /// The pipeline for targets of `format`.
    #[must_use]
    pub fn new(ctx: &GpuContext, format: wgpu::TextureFormat) -> Self {
        let device = &ctx.device;
        let screen_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("axdeform.view.panel.screen"),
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
        let texture_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("axdeform.view.panel.texture"),
            entries: &[
                wgpu::BindGroupLayoutEntry {
                    binding: 0,
                    visibility: wgpu::ShaderStages::FRAGMENT,
                    ty: wgpu::BindingType::Texture {
                        sample_type: wgpu::TextureSampleType::Float { filterable: true },
                        view_dimension: wgpu::TextureViewDimension::D2,
                        multisampled: false,
                    },
                    count: None,
                },
                wgpu::BindGroupLayoutEntry {
                    binding: 1,
                    visibility: wgpu::ShaderStages::FRAGMENT,
                    ty: wgpu::BindingType::Sampler(wgpu::SamplerBindingType::Filtering),
                    count: None,
                },
            ],
        });
        let screen = empty_buffer(ctx, "axdeform.view.panel.screen", 16, wgpu::BufferUsages::UNIFORM);
        let screen_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("axdeform.view.panel.screen"),
            layout: &screen_layout,
            entries: &[wgpu::BindGroupEntry { binding: 0, resource: screen.as_entire_binding() }],
        });
        let layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("axdeform.view.panel"),
            bind_group_layouts: &[Some(&screen_layout), Some(&texture_layout)],
            immediate_size: 0,
        });
        let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("axdeform.view.panel"),
            source: wgpu::ShaderSource::Wgsl(shaders::VIEW_PANEL.into()),
        });
        let attributes = wgpu::vertex_attr_array![0 => Float32x2, 1 => Float32x2, 2 => Unorm8x4];
        // egui's colours are premultiplied: source over, premultiplied; the target's alpha
        // becomes the panel's coverage (as egui's own backends write it).
        let blend = wgpu::BlendState {
            color: wgpu::BlendComponent {
                src_factor: wgpu::BlendFactor::One,
                dst_factor: wgpu::BlendFactor::OneMinusSrcAlpha,
                operation: wgpu::BlendOperation::Add,
            },
            alpha: wgpu::BlendComponent {
                src_factor: wgpu::BlendFactor::OneMinusDstAlpha,
                dst_factor: wgpu::BlendFactor::One,
                operation: wgpu::BlendOperation::Add,
            },
        };
        // A target that stores linear values (sRGB-encoding or float) gets linearised colours.
        let linear =
            format.is_srgb() || matches!(format, wgpu::TextureFormat::Rgba16Float | wgpu::TextureFormat::Rgba32Float);
        let fragment_entry = if linear { "fs_panel_linear" } else { "fs_panel_gamma" };
        let pipeline = device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
            label: Some("axdeform.view.panel"),
            layout: Some(&layout),
            vertex: wgpu::VertexState {
                module: &module,
                entry_point: Some("vs_panel"),
                compilation_options: Default::default(),
                buffers: &[Some(wgpu::VertexBufferLayout {
                    array_stride: std::mem::size_of::<PanelVertex>() as u64,
                    step_mode: wgpu::VertexStepMode::Vertex,
                    attributes: &attributes,
                })],
            },
            primitive: wgpu::PrimitiveState::default(),
            // Painted in the 3D view's pass, over everything, touching no depth.
            depth_stencil: Some(wgpu::DepthStencilState {
                format: crate::view::draw::DEPTH,
                depth_write_enabled: Some(false),
                depth_compare: Some(wgpu::CompareFunction::Always),
                stencil: Default::default(),
                bias: Default::default(),
            }),
            multisample: Default::default(),
            fragment: Some(wgpu::FragmentState {
                module: &module,
                entry_point: Some(fragment_entry),
                compilation_options: Default::default(),
                targets: &[Some(wgpu::ColorTargetState {
                    format,
                    blend: Some(blend),
                    write_mask: wgpu::ColorWrites::ALL,
                })],
            }),
            multiview_mask: None,
            cache: None,
        });
        Self {
            ctx: ctx.clone(),
            pipeline,
            screen,
            screen_group,
            texture_layout,
            textures: HashMap::new(),
            samplers: HashMap::new(),
            vertices: empty_buffer(ctx, "axdeform.view.panel.vertices", 1 << 16, wgpu::BufferUsages::VERTEX),
            indices: empty_buffer(ctx, "axdeform.view.panel.indices", 1 << 16, wgpu::BufferUsages::INDEX),
            draws: Vec::new(),
        }
    }

    fn sampler(&mut self, options: egui::TextureOptions) -> &wgpu::Sampler {
        let device = &self.ctx.device;
        self.samplers.entry(options).or_insert_with(|| {
            let address = match options.wrap_mode {
                egui::TextureWrapMode::ClampToEdge => wgpu::AddressMode::ClampToEdge,
                egui::TextureWrapMode::Repeat => wgpu::AddressMode::Repeat,
                egui::TextureWrapMode::MirroredRepeat => wgpu::AddressMode::MirrorRepeat,
            };
            device.create_sampler(&wgpu::SamplerDescriptor {
                label: Some("axdeform.view.panel"),
                address_mode_u: address,
                address_mode_v: address,
                mag_filter: filter(options.magnification),
                min_filter: filter(options.minification),
                ..Default::default()
            })
        })
    }

    /// Applies one of egui's texture changes: a whole new texture, or a patch of one.
    pub fn set_texture(&mut self, id: egui::TextureId, delta: &egui::epaint::ImageDelta) {
        let egui::ImageData::Color(image) = &delta.image;
        let [width, height] = image.resolution().map(|s| s as u32);
        if width == 0 || height == 0 {
            return;
        }
        let texels: Vec<u8> = image.pixels().iter().flat_map(|c| c.to_array()).collect();
        let size = wgpu::Extent3d { width, height, depth_or_array_layers: 1 };
        let origin = match delta.pos {
            Some([x, y]) => wgpu::Origin3d { x: x as u32, y: y as u32, z: 0 },
            None => {
                let texture = self.ctx.device.create_texture(&wgpu::TextureDescriptor {
                    label: Some("axdeform.view.panel"),
                    size,
                    mip_level_count: 1,
                    sample_count: 1,
                    dimension: wgpu::TextureDimension::D2,
                    format: wgpu::TextureFormat::Rgba8Unorm,
                    usage: wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_DST,
                    view_formats: &[],
                });
                let view = texture.create_view(&Default::default());
                let sampler = self.sampler(delta.options).clone();
                let group = self.ctx.device.create_bind_group(&wgpu::BindGroupDescriptor {
                    label: Some("axdeform.view.panel"),
                    layout: &self.texture_layout,
                    entries: &[
                        wgpu::BindGroupEntry { binding: 0, resource: wgpu::BindingResource::TextureView(&view) },
                        wgpu::BindGroupEntry { binding: 1, resource: wgpu::BindingResource::Sampler(&sampler) },
                    ],
                });
                self.textures.insert(id, PanelTexture { texture, group });
                wgpu::Origin3d::ZERO
            }
        };
        // A patch of a texture egui never sent whole is nothing to paint on.
        let Some(target) = self.textures.get(&id) else { return };
        self.ctx.queue.write_texture(
            wgpu::TexelCopyTextureInfo {
                texture: &target.texture,
                mip_level: 0,
                origin,
                aspect: wgpu::TextureAspect::All,
            },
            &texels,
            wgpu::TexelCopyBufferLayout { offset: 0, bytes_per_row: Some(4 * width), rows_per_image: Some(height) },
            size,
        );
    }

    /// Forgets a texture egui freed.
    pub fn free_texture(&mut self, id: egui::TextureId) {
        self.textures.remove(&id);
    }

    /// Uploads this frame's meshes for a target of `size` pixels at `pixels_per_point`.
    /// Callbacks and clears are not painted: the viewer's panel emits none.
    pub fn prepare(&mut self, primitives: &[egui::ClippedPrimitive], size: [u32; 2], pixels_per_point: f32) {
        let points = [size[0] as f32 / pixels_per_point, size[1] as f32 / pixels_per_point, 0.0, 0.0];
        self.ctx.queue.write_buffer(&self.screen, 0, bytemuck::cast_slice(&points));
        let (mut vertices, mut indices) = (Vec::<PanelVertex>::new(), Vec::<u32>::new());
        self.draws.clear();
        for p in primitives {
            let egui::epaint::Primitive::Mesh(mesh) = &p.primitive else { continue };
            let Some(rect) = scissor(p.clip_rect, pixels_per_point, size) else { continue };
            if mesh.indices.is_empty() {
                continue;
            }
            let first = indices.len() as u32;
            self.draws.push(PanelDraw {
                scissor: rect,
                texture: mesh.texture_id,
                indices: first..first + mesh.indices.len() as u32,
                base_vertex: vertices.len() as i32,
            });
            vertices.extend(mesh.vertices.iter().map(|v| PanelVertex {
                points: [v.pos.x, v.pos.y],
                uv: [v.uv.x, v.uv.y],
                color: v.color.to_array(),
            }));
            indices.extend_from_slice(&mesh.indices);
        }
        let upload = |buffer: &mut wgpu::Buffer, bytes: &[u8], label: &str, usage: wgpu::BufferUsages| {
            if bytes.len() as u64 > buffer.size() {
                *buffer = empty_buffer(&self.ctx, label, (bytes.len() as u64).next_power_of_two(), usage);
            }
            if !bytes.is_empty() {
                self.ctx.queue.write_buffer(buffer, 0, bytes);
            }
        };
        let vertex_bytes = bytemuck::cast_slice(&vertices);
        upload(&mut self.vertices, vertex_bytes, "axdeform.view.panel.vertices", wgpu::BufferUsages::VERTEX);
        // Index data is written in whole 4-byte words; a copy must be a multiple of 4: it is.
        upload(
            &mut self.indices,
            bytemuck::cast_slice(&indices),
            "axdeform.view.panel.indices",
            wgpu::BufferUsages::INDEX,
        );
    }

    /// Records the prepared meshes into `pass` (over what is already drawn there; the pass has a
    /// [`crate::view::draw::DEPTH`] attachment, which the panel neither tests nor writes, and
    /// its viewport is the whole target).
    pub fn encode(&self, pass: &mut wgpu::RenderPass<'_>) {
        if self.draws.is_empty() {
            return;
        }
        pass.set_pipeline(&self.pipeline);
        pass.set_bind_group(0, &self.screen_group, &[]);
        pass.set_vertex_buffer(0, self.vertices.slice(..));
        pass.set_index_buffer(self.indices.slice(..), wgpu::IndexFormat::Uint32);
        for d in &self.draws {
            let Some(texture) = self.textures.get(&d.texture) else { continue };
            let [x, y, w, h] = d.scissor;
            pass.set_scissor_rect(x, y, w, h);
            pass.set_bind_group(1, &texture.group, &[]);
            pass.draw_indexed(d.indices.clone(), d.base_vertex, 0..1);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn scissors_are_the_clip_rectangle_in_pixels_clamped_to_the_target() {
        let r = |x0, y0, x1, y1| egui::Rect::from_min_max(egui::pos2(x0, y0), egui::pos2(x1, y1));
        assert_eq!(scissor(r(10.0, 20.0, 110.0, 70.0), 1.0, [800, 600]), Some([10, 20, 100, 50]));
        // Points are scaled to pixels.
        assert_eq!(scissor(r(10.0, 20.0, 110.0, 70.0), 2.0, [800, 600]), Some([20, 40, 200, 100]));
        // Clamped to the target; off it or empty: nothing.
        assert_eq!(scissor(r(-50.0, -5.0, 900.0, 700.0), 1.0, [800, 600]), Some([0, 0, 800, 600]));
        assert_eq!(scissor(r(810.0, 0.0, 900.0, 10.0), 1.0, [800, 600]), None);
        assert_eq!(scissor(r(10.0, 10.0, 10.0, 50.0), 1.0, [800, 600]), None);
    }

    #[test]
    fn the_gamma_format_is_chosen_where_offered() {
        use wgpu::TextureFormat as F;
        assert_eq!(surface_format(&[F::Bgra8UnormSrgb, F::Bgra8Unorm]), Some(F::Bgra8Unorm));
        assert_eq!(surface_format(&[F::Rgba8UnormSrgb, F::Rgba8Unorm]), Some(F::Rgba8Unorm));
        assert_eq!(surface_format(&[F::Rgba16Float]), Some(F::Rgba16Float));
        assert_eq!(surface_format(&[]), None);
    }
}
