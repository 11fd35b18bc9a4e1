//! Everything that touches wgpu: the unit meshes on the GPU, the scene pipelines and per-view
//! targets, the blit into egui's pass, the egui paint callback, and a headless device with
//! read-back for PNGs and tests.

pub mod blit;
pub mod callback;
pub mod headless;
pub mod meshes;
pub mod renderer;

pub use callback::{SceneCallback, ViewerGpu};
pub use headless::{Gpu, GpuError};
pub use renderer::{SKY_RGB, SceneFrame, ScenePipelines, SceneView};
