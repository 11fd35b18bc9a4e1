//! The egui paint callback: each 3D view renders its [`SceneFrame`] into its own targets in
//! `prepare` (with egui's encoder) and blits the result in `paint`.

use std::collections::HashMap;
use std::sync::Arc;

use crate::gpu::blit::Blitter;
use crate::gpu::renderer::{SceneFrame, ScenePipelines, SceneView};

struct ViewSlot {
    view: SceneView,
    bind: wgpu::BindGroup,
}

/// The GPU state kept in egui's `CallbackResources`: shared pipelines and one slot per view
/// id (views must not share buffers: every `prepare` lands before the frame's submit).
pub struct ViewerGpu {
    pipes: ScenePipelines,
    blitter: Blitter,
    views: HashMap<u64, ViewSlot>,
}

impl ViewerGpu {
    /// State for a device drawing into egui targets of `target_format` with `samples` MSAA.
    pub fn new(device: &wgpu::Device, target_format: wgpu::TextureFormat, samples: u32) -> Self {
        Self {
            pipes: ScenePipelines::new(device, samples),
            blitter: Blitter::new(device, target_format),
            views: HashMap::new(),
        }
    }

    /// MSAA samples of the scene.
    pub fn samples(&self) -> u32 {
        self.pipes.samples()
    }

    /// Registers the state in an egui-wgpu render state (once, at start-up).
    pub fn install(render_state: &egui_wgpu::RenderState, samples: u32) {
        let gpu = Self::new(&render_state.device, render_state.target_format, samples);
        render_state.renderer.write().callback_resources.insert(gpu);
    }
}

/// One 3D view in one frame.
pub struct SceneCallback {
    /// Which view (its targets persist across frames).
    pub view_id: u64,
    /// Size of the view in pixels.
    pub size_px: [u32; 2],
    /// What to draw.
    pub frame: Arc<SceneFrame>,
}

impl egui_wgpu::CallbackTrait for SceneCallback {
    fn prepare(
        &self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        _screen: &egui_wgpu::ScreenDescriptor,
        encoder: &mut wgpu::CommandEncoder,
        resources: &mut egui_wgpu::CallbackResources,
    ) -> Vec<wgpu::CommandBuffer> {
        let Some(gpu) = resources.get_mut::<ViewerGpu>() else {
            return Vec::new();
        };
        let size = [self.size_px[0].max(1), self.size_px[1].max(1)];
        let stale = gpu
            .views
            .get(&self.view_id)
            .is_none_or(|s| s.view.size_px() != size);
        if stale {
            let view = SceneView::new(device, &gpu.pipes, size);
            let bind = gpu.blitter.bind(device, view.color_view());
            gpu.views.insert(self.view_id, ViewSlot { view, bind });
        }
        let ViewerGpu { pipes, views, .. } = gpu;
        if let Some(slot) = views.get_mut(&self.view_id) {
            slot.view.render(device, queue, encoder, pipes, &self.frame);
        }
        Vec::new()
    }

    fn paint(
        &self,
        _info: egui::PaintCallbackInfo,
        pass: &mut wgpu::RenderPass<'static>,
        resources: &egui_wgpu::CallbackResources,
    ) {
        let Some(gpu) = resources.get::<ViewerGpu>() else {
            return;
        };
        if let Some(slot) = gpu.views.get(&self.view_id) {
            gpu.blitter.draw(pass, &slot.bind);
        }
    }
}
