//! A device without a window (works on Mesa's lavapipe or llvmpipe where there is no GPU),
//! texture read-back, and an egui frame rendered off screen to an image: the headless figures
//! and the image tests use it.

use std::sync::mpsc;

use crate::gpu::callback::ViewerGpu;

/// The colour format of off-screen egui frames (gamma-space bytes, as a PNG wants them).
pub const UI_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba8Unorm;

/// What can fail on the GPU side.
#[derive(Debug, thiserror::Error)]
pub enum GpuError {
    /// No adapter at all.
    #[error(
        "no graphics adapter: {0}. On a machine without a GPU install Mesa's software \
         drivers (Debian: apt-get install mesa-vulkan-drivers libvulkan1, or libegl-mesa0 \
         libgl1-mesa-dri for GL), or set WGPU_BACKEND=gl"
    )]
    NoAdapter(String),
    /// The adapter refused a device.
    #[error("the graphics adapter gave no device: {0}")]
    Device(String),
    /// Reading an image back failed.
    #[error("reading the rendered image back failed: {0}")]
    Readback(String),
}

/// A headless device and queue.
pub struct Gpu {
    /// The device.
    pub device: wgpu::Device,
    /// Its queue.
    pub queue: wgpu::Queue,
    /// What the adapter is.
    pub info: wgpu::AdapterInfo,
}

impl Gpu {
    /// The first adapter wgpu offers (honouring `WGPU_BACKEND`), without a surface.
    pub fn new() -> Result<Self, GpuError> {
        let instance =
            wgpu::Instance::new(wgpu::InstanceDescriptor::new_without_display_handle_from_env());
        let adapter = pollster::block_on(instance.request_adapter(&wgpu::RequestAdapterOptions {
            power_preference: wgpu::PowerPreference::default(),
            force_fallback_adapter: false,
            compatible_surface: None,
            ..Default::default()
        }))
        .map_err(|e| GpuError::NoAdapter(e.to_string()))?;
        let (device, queue) = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
            label: Some("deepmimic-rs viewer (headless)"),
            required_limits: wgpu::Limits::downlevel_defaults().using_resolution(adapter.limits()),
            ..Default::default()
        }))
        .map_err(|e| GpuError::Device(e.to_string()))?;
        Ok(Self {
            device,
            queue,
            info: adapter.get_info(),
        })
    }

    /// Whether this is a software rasteriser (lavapipe, llvmpipe).
    pub fn is_software(&self) -> bool {
        self.info.device_type == wgpu::DeviceType::Cpu
    }

    /// 4x MSAA on hardware, 1 on software renderers (4x costs 2.4x per frame there).
    pub fn default_samples(&self) -> u32 {
        if self.is_software() { 1 } else { 4 }
    }

    /// Copies an RGBA8 texture of `size` into an image (rows un-padded).
    pub fn read_rgba(
        &self,
        texture: &wgpu::Texture,
        size: [u32; 2],
    ) -> Result<image::RgbaImage, GpuError> {
        let [w, h] = size;
        let unpadded = 4 * w;
        let align = wgpu::COPY_BYTES_PER_ROW_ALIGNMENT;
        let padded = unpadded.div_ceil(align) * align;
        let buffer = self.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("read-back"),
            size: u64::from(padded) * u64::from(h),
            usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let mut encoder = self
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor { label: None });
        encoder.copy_texture_to_buffer(
            wgpu::TexelCopyTextureInfo {
                texture,
                mip_level: 0,
                origin: wgpu::Origin3d::ZERO,
                aspect: wgpu::TextureAspect::All,
            },
            wgpu::TexelCopyBufferInfo {
                buffer: &buffer,
                layout: wgpu::TexelCopyBufferLayout {
                    offset: 0,
                    bytes_per_row: Some(padded),
                    rows_per_image: Some(h),
                },
            },
            wgpu::Extent3d {
                width: w,
                height: h,
                depth_or_array_layers: 1,
            },
        );
        self.queue.submit([encoder.finish()]);
        let (tx, rx) = mpsc::channel();
        buffer.map_async(wgpu::MapMode::Read, .., move |r| {
            let _ = tx.send(r);
        });
        self.device
            .poll(wgpu::PollType::wait_indefinitely())
            .map_err(|e| GpuError::Readback(e.to_string()))?;
        rx.recv()
            .map_err(|e| GpuError::Readback(e.to_string()))?
            .map_err(|e| GpuError::Readback(e.to_string()))?;
        let mut pixels = Vec::with_capacity((unpadded * h) as usize);
        {
            let data = buffer
                .get_mapped_range(..)
                .map_err(|e| GpuError::Readback(e.to_string()))?;
            for row in 0..h as usize {
                let start = row * padded as usize;
                pixels.extend_from_slice(&data[start..start + unpadded as usize]);
            }
        }
        buffer.unmap();
        image::RgbaImage::from_raw(w, h, pixels)
            .ok_or_else(|| GpuError::Readback("image size mismatch".into()))
    }
}

/// egui rendered off screen: the same UI code as the window, into an image.
pub struct OffscreenUi {
    gpu: Gpu,
    renderer: egui_wgpu::Renderer,
    ctx: egui::Context,
}

impl OffscreenUi {
    /// A renderer on `gpu` with the scene state installed (MSAA as
    /// [`Gpu::default_samples`]).
    pub fn new(gpu: Gpu) -> Self {
        let mut renderer = egui_wgpu::Renderer::new(
            &gpu.device,
            UI_FORMAT,
            egui_wgpu::RendererOptions {
                dithering: false,
                ..Default::default()
            },
        );
        let samples = gpu.default_samples();
        renderer
            .callback_resources
            .insert(ViewerGpu::new(&gpu.device, UI_FORMAT, samples));
        Self {
            gpu,
            renderer,
            ctx: egui::Context::default(),
        }
    }

    /// The device.
    pub fn gpu(&self) -> &Gpu {
        &self.gpu
    }

    /// The egui context (for fonts and style).
    pub fn ctx(&self) -> &egui::Context {
        &self.ctx
    }

    /// Lays out and renders one frame of `size_px` (1 pixel per point). The UI runs twice so
    /// that sizes measured in the first pass settle.
    pub fn render(
        &mut self,
        size_px: [u32; 2],
        mut ui_fn: impl FnMut(&mut egui::Ui),
    ) -> Result<image::RgbaImage, GpuError> {
        let [w, h] = [size_px[0].max(1), size_px[1].max(1)];
        let input = || egui::RawInput {
            screen_rect: Some(egui::Rect::from_min_size(
                egui::Pos2::ZERO,
                egui::vec2(w as f32, h as f32),
            )),
            ..Default::default()
        };
        let mut first = self.ctx.run_ui(input(), &mut ui_fn);
        let mut out = self.ctx.run_ui(input(), &mut ui_fn);
        // Texture uploads of the first pass still have to happen.
        let mut deltas = std::mem::take(&mut first.textures_delta);
        deltas.append(std::mem::take(&mut out.textures_delta));
        first.textures_delta.clear();
        let jobs = self
            .ctx
            .tessellate(std::mem::take(&mut out.shapes), out.pixels_per_point);
        let (device, queue) = (&self.gpu.device, &self.gpu.queue);
        for (id, list) in &deltas.set {
            for delta in list {
                self.renderer.update_texture(device, queue, *id, delta);
            }
        }
        let screen = egui_wgpu::ScreenDescriptor {
            size_in_pixels: [w, h],
            pixels_per_point: out.pixels_per_point,
        };
        let target = device.create_texture(&wgpu::TextureDescriptor {
            label: Some("offscreen ui"),
            size: wgpu::Extent3d {
                width: w,
                height: h,
                depth_or_array_layers: 1,
            },
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format: UI_FORMAT,
            usage: wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::COPY_SRC,
            view_formats: &[],
        });
        let view = target.create_view(&wgpu::TextureViewDescriptor::default());
        let mut encoder =
            device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: None });
        let mut commands =
            self.renderer
                .update_buffers(device, queue, &mut encoder, &jobs, &screen);
        {
            let mut pass = encoder
                .begin_render_pass(&wgpu::RenderPassDescriptor {
                    label: Some("offscreen ui"),
                    color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                        view: &view,
                        depth_slice: None,
                        resolve_target: None,
                        ops: wgpu::Operations {
                            load: wgpu::LoadOp::Clear(wgpu::Color::BLACK),
                            store: wgpu::StoreOp::Store,
                        },
                    })],
                    depth_stencil_attachment: None,
                    timestamp_writes: None,
                    occlusion_query_set: None,
                    multiview_mask: None,
                })
                .forget_lifetime();
            self.renderer.render(&mut pass, &jobs, &screen);
        }
        for id in &deltas.free {
            self.renderer.free_texture(id);
        }
        deltas.clear();
        out.textures_delta.clear();
        commands.push(encoder.finish());
        queue.submit(commands);
        self.gpu.read_rgba(&target, [w, h])
    }
}
