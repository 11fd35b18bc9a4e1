//! The scene renderer: pipelines and unit meshes shared by every view, and per-view targets
//! (MSAA colour, depth, resolved sRGB colour), globals and instances.
//!
//! A view renders into its own targets with any encoder (egui's in `prepare`, or a headless
//! one); [`super::blit::Blitter`] then draws the resolved colour into egui's pass, which has
//! neither depth nor MSAA. The same code serves the window, the headless PNGs and the UI
//! snapshot tests.

use glam::{Mat4, Vec3};
use wgpu::util::DeviceExt as _;

use crate::gpu::meshes::{self, MeshData, Vertex};
use crate::scene::{Instance, Item, Layer, Mesh, sort_for_drawing};

/// Colour format of a view's resolved image (linear shading, sRGB storage).
pub const SCENE_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba8UnormSrgb;
/// Depth format.
pub const DEPTH_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Depth32Float;

/// What one view shows in one frame.
#[derive(Clone, Debug, PartialEq)]
pub struct SceneFrame {
    /// Meshes to draw (any order).
    pub items: Vec<Item>,
    /// World → clip space.
    pub view_proj: Mat4,
    /// The eye (m), for specular light and the ground's placement.
    pub eye_m: Vec3,
    /// Background (linear RGB).
    pub clear_rgb: [f32; 3],
    /// Whether to draw the checkered ground plane.
    pub ground: bool,
}

/// The background: a pale sky blue.
pub const SKY_RGB: [f32; 3] = [0.75, 0.82, 0.9];

#[repr(C)]
#[derive(Clone, Copy, Debug, bytemuck::Pod, bytemuck::Zeroable)]
struct Globals {
    view_proj: [[f32; 4]; 4],
    eye: [f32; 4],
    light_dir: [f32; 4],
    ground: [f32; 4],
}

struct GpuMesh {
    vertices: wgpu::Buffer,
    indices: wgpu::Buffer,
    index_count: u32,
}

impl GpuMesh {
    fn new(device: &wgpu::Device, data: &MeshData, label: &str) -> Self {
        Self {
            vertices: device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some(label),
                contents: bytemuck::cast_slice(&data.vertices),
                usage: wgpu::BufferUsages::VERTEX,
            }),
            indices: device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some(label),
                contents: bytemuck::cast_slice(&data.indices),
                usage: wgpu::BufferUsages::INDEX,
            }),
            index_count: data.indices.len() as u32,
        }
    }
}

/// Pipelines and meshes, created once per device.
pub struct ScenePipelines {
    opaque: wgpu::RenderPipeline,
    translucent: wgpu::RenderPipeline,
    ground: wgpu::RenderPipeline,
    globals_layout: wgpu::BindGroupLayout,
    meshes: [GpuMesh; 3],
    samples: u32,
}

fn mesh_index(mesh: Mesh) -> usize {
    match mesh {
        Mesh::Sphere => 0,
        Mesh::Cylinder => 1,
        Mesh::Cube => 2,
    }
}

impl ScenePipelines {
    /// Pipelines for `samples` MSAA samples (1 or 4; use 1 on software renderers, where 4
    /// costs 2.4x per frame).
    pub fn new(device: &wgpu::Device, samples: u32) -> Self {
        let shader = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("scene.wgsl"),
            source: wgpu::ShaderSource::Wgsl(include_str!("scene.wgsl").into()),
        });
        let globals_layout = globals_layout(device);
        let layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("scene"),
            bind_group_layouts: &[Some(&globals_layout)],
            immediate_size: 0,
        });
        let vertex_attrs = wgpu::vertex_attr_array![0 => Float32x3, 1 => Float32x3];
        let instance_attrs = wgpu::vertex_attr_array![
            2 => Float32x4, 3 => Float32x4, 4 => Float32x4, 5 => Float32x4, 6 => Float32x4
        ];
        let buffers = [
            Some(wgpu::VertexBufferLayout {
                array_stride: std::mem::size_of::<Vertex>() as u64,
                step_mode: wgpu::VertexStepMode::Vertex,
                attributes: &vertex_attrs,
            }),
            Some(wgpu::VertexBufferLayout {
                array_stride: std::mem::size_of::<Instance>() as u64,
                step_mode: wgpu::VertexStepMode::Instance,
                attributes: &instance_attrs,
            }),
        ];
        // The characters' meshes: opaque, and translucent (the ghost) on the same shader.
        let opaque_spec = PipelineSpec {
            label: "scene opaque",
            vs: "vs_mesh",
            fs: "fs_mesh",
            buffers: &buffers,
            blend: None,
            depth_write: true,
            cull: Some(wgpu::Face::Back),
            samples,
        };
        let opaque = scene_pipeline(device, &layout, &shader, &opaque_spec);
        let translucent = scene_pipeline(
            device,
            &layout,
            &shader,
            &PipelineSpec {
                label: "scene translucent",
                blend: Some(wgpu::BlendState::ALPHA_BLENDING),
                depth_write: false,
                ..opaque_spec
            },
        );
        let ground = scene_pipeline(
            device,
            &layout,
            &shader,
            &PipelineSpec {
                label: "scene ground",
                vs: "vs_ground",
                fs: "fs_ground",
                buffers: &[],
                cull: None,
                ..opaque_spec
            },
        );
        Self {
            opaque,
            translucent,
            ground,
            globals_layout,
            meshes: [
                GpuMesh::new(device, &meshes::sphere(12, 24), "sphere"),
                GpuMesh::new(device, &meshes::cylinder(24), "cylinder"),
                GpuMesh::new(device, &meshes::cube(), "cube"),
            ],
            samples,
        }
    }

    /// MSAA samples of these pipelines.
    pub fn samples(&self) -> u32 {
        self.samples
    }
}

/// What differs between the scene's pipelines.
#[derive(Clone, Copy)]
struct PipelineSpec<'a> {
    label: &'a str,
    /// Vertex and fragment entry points in scene.wgsl.
    vs: &'a str,
    fs: &'a str,
    buffers: &'a [Option<wgpu::VertexBufferLayout<'a>>],
    blend: Option<wgpu::BlendState>,
    depth_write: bool,
    cull: Option<wgpu::Face>,
    /// MSAA samples.
    samples: u32,
}

/// A triangle-list pipeline of scene.wgsl into the scene and depth formats.
fn scene_pipeline(
    device: &wgpu::Device,
    layout: &wgpu::PipelineLayout,
    shader: &wgpu::ShaderModule,
    spec: &PipelineSpec<'_>,
) -> wgpu::RenderPipeline {
    device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
        label: Some(spec.label),
        layout: Some(layout),
        vertex: wgpu::VertexState {
            module: shader,
            entry_point: Some(spec.vs),
            compilation_options: wgpu::PipelineCompilationOptions::default(),
            buffers: spec.buffers,
        },
        primitive: wgpu::PrimitiveState {
            topology: wgpu::PrimitiveTopology::TriangleList,
            front_face: wgpu::FrontFace::Ccw,
            cull_mode: spec.cull,
            ..Default::default()
        },
        depth_stencil: Some(wgpu::DepthStencilState {
            format: DEPTH_FORMAT,
            depth_write_enabled: Some(spec.depth_write),
            depth_compare: Some(wgpu::CompareFunction::LessEqual),
            stencil: wgpu::StencilState::default(),
            bias: wgpu::DepthBiasState::default(),
        }),
        multisample: wgpu::MultisampleState {
            count: spec.samples,
            mask: !0,
            alpha_to_coverage_enabled: false,
        },
        fragment: Some(wgpu::FragmentState {
            module: shader,
            entry_point: Some(spec.fs),
            compilation_options: wgpu::PipelineCompilationOptions::default(),
            targets: &[Some(wgpu::ColorTargetState {
                format: SCENE_FORMAT,
                blend: spec.blend,
                write_mask: wgpu::ColorWrites::ALL,
            })],
        }),
        multiview_mask: None,
        cache: None,
    })
}

/// The layout of the scene's one uniform buffer (camera and light), seen by both stages.
fn globals_layout(device: &wgpu::Device) -> wgpu::BindGroupLayout {
    device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
        label: Some("scene globals"),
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
    })
}

/// One view's targets and buffers.
pub struct SceneView {
    size_px: [u32; 2],
    msaa: Option<wgpu::TextureView>,
    depth: wgpu::TextureView,
    resolved: wgpu::Texture,
    resolved_view: wgpu::TextureView,
    globals: wgpu::Buffer,
    globals_bind: wgpu::BindGroup,
    instances: wgpu::Buffer,
    instance_capacity: usize,
    draws: Vec<(Layer, Mesh, u32, u32)>,
}

fn target(
    device: &wgpu::Device,
    size: [u32; 2],
    format: wgpu::TextureFormat,
    samples: u32,
    usage: wgpu::TextureUsages,
    label: &str,
) -> wgpu::Texture {
    device.create_texture(&wgpu::TextureDescriptor {
        label: Some(label),
        size: wgpu::Extent3d {
            width: size[0].max(1),
            height: size[1].max(1),
            depth_or_array_layers: 1,
        },
        mip_level_count: 1,
        sample_count: samples,
        dimension: wgpu::TextureDimension::D2,
        format,
        usage,
        view_formats: &[],
    })
}

impl SceneView {
    /// Targets of `size_px` for `pipes`.
    pub fn new(device: &wgpu::Device, pipes: &ScenePipelines, size_px: [u32; 2]) -> Self {
        let samples = pipes.samples;
        let msaa = (samples > 1).then(|| {
            target(
                device,
                size_px,
                SCENE_FORMAT,
                samples,
                wgpu::TextureUsages::RENDER_ATTACHMENT,
                "scene msaa",
            )
            .create_view(&wgpu::TextureViewDescriptor::default())
        });
        let depth = target(
            device,
            size_px,
            DEPTH_FORMAT,
            samples,
            wgpu::TextureUsages::RENDER_ATTACHMENT,
            "scene depth",
        )
        .create_view(&wgpu::TextureViewDescriptor::default());
        let resolved = target(
            device,
            size_px,
            SCENE_FORMAT,
            1,
            wgpu::TextureUsages::RENDER_ATTACHMENT
                | wgpu::TextureUsages::TEXTURE_BINDING
                | wgpu::TextureUsages::COPY_SRC,
            "scene colour",
        );
        let resolved_view = resolved.create_view(&wgpu::TextureViewDescriptor::default());
        let globals = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("scene globals"),
            size: std::mem::size_of::<Globals>() as u64,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let globals_bind = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("scene globals"),
            layout: &pipes.globals_layout,
            entries: &[wgpu::BindGroupEntry {
                binding: 0,
                resource: globals.as_entire_binding(),
            }],
        });
        let instance_capacity = 256;
        Self {
            size_px,
            msaa,
            depth,
            resolved,
            resolved_view,
            globals,
            globals_bind,
            instances: Self::instance_buffer(device, instance_capacity),
            instance_capacity,
            draws: Vec::new(),
        }
    }

    fn instance_buffer(device: &wgpu::Device, capacity: usize) -> wgpu::Buffer {
        device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("scene instances"),
            size: (capacity * std::mem::size_of::<Instance>()) as u64,
            usage: wgpu::BufferUsages::VERTEX | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        })
    }

    /// Size in pixels.
    pub fn size_px(&self) -> [u32; 2] {
        self.size_px
    }

    /// The resolved colour (sRGB), for the blit or a read-back.
    pub fn color_view(&self) -> &wgpu::TextureView {
        &self.resolved_view
    }

    /// The resolved colour texture.
    pub fn color_texture(&self) -> &wgpu::Texture {
        &self.resolved
    }

    /// Uploads `frame` and records its render pass into `encoder`.
    pub fn render(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        encoder: &mut wgpu::CommandEncoder,
        pipes: &ScenePipelines,
        frame: &SceneFrame,
    ) {
        let globals = Globals {
            view_proj: frame.view_proj.to_cols_array_2d(),
            eye: frame.eye_m.extend(1.0).to_array(),
            // The shader normalises the light direction.
            light_dir: [0.4, 1.0, 0.6, 0.0],
            ground: [1.0, 60.0, 0.0, 0.0],
        };
        queue.write_buffer(&self.globals, 0, bytemuck::bytes_of(&globals));

        let mut items = frame.items.clone();
        sort_for_drawing(&mut items);
        if items.len() > self.instance_capacity {
            self.instance_capacity = items.len().next_power_of_two();
            self.instances = Self::instance_buffer(device, self.instance_capacity);
        }
        let instances: Vec<Instance> = items.iter().map(|i| i.instance).collect();
        if !instances.is_empty() {
            queue.write_buffer(&self.instances, 0, bytemuck::cast_slice(&instances));
        }
        self.draws.clear();
        for (k, item) in items.iter().enumerate() {
            match self.draws.last_mut() {
                Some((layer, mesh, _, end)) if *layer == item.layer && *mesh == item.mesh => {
                    *end = k as u32 + 1;
                }
                _ => self
                    .draws
                    .push((item.layer, item.mesh, k as u32, k as u32 + 1)),
            }
        }

        let [r, g, b] = frame.clear_rgb;
        let (view, resolve) = match &self.msaa {
            Some(msaa) => (msaa, Some(&self.resolved_view)),
            None => (&self.resolved_view, None),
        };
        let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some("scene"),
            color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                view,
                depth_slice: None,
                resolve_target: resolve,
                ops: wgpu::Operations {
                    load: wgpu::LoadOp::Clear(wgpu::Color {
                        r: f64::from(r),
                        g: f64::from(g),
                        b: f64::from(b),
                        a: 1.0,
                    }),
                    store: wgpu::StoreOp::Store,
                },
            })],
            depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                view: &self.depth,
                depth_ops: Some(wgpu::Operations {
                    load: wgpu::LoadOp::Clear(1.0),
                    store: wgpu::StoreOp::Discard,
                }),
                stencil_ops: None,
            }),
            timestamp_writes: None,
            occlusion_query_set: None,
            multiview_mask: None,
        });
        pass.set_bind_group(0, &self.globals_bind, &[]);
        if frame.ground {
            pass.set_pipeline(&pipes.ground);
            pass.draw(0..6, 0..1);
        }
        pass.set_vertex_buffer(1, self.instances.slice(..));
        for &(layer, mesh, start, end) in &self.draws {
            pass.set_pipeline(match layer {
                Layer::Opaque => &pipes.opaque,
                Layer::Translucent => &pipes.translucent,
            });
            let m = &pipes.meshes[mesh_index(mesh)];
            pass.set_vertex_buffer(0, m.vertices.slice(..));
            pass.set_index_buffer(m.indices.slice(..), wgpu::IndexFormat::Uint32);
            pass.draw_indexed(0..m.index_count, 0, start..end);
        }
    }
}
