//! The deepmimic-rs viewer: watch, probe and compare trained characters (eframe + wgpu),
//! and render headless figures like the study's.
//!
//! It depends on `motion`, `sim` and `policy` (plain-Rust forward), never on libtorch. The
//! scene is built as plain data ([`scene`], [`view`]) and drawn through egui's wgpu paint
//! callback ([`gpu`]); the same drawing renders off screen for PNGs and tests.

pub mod app;
pub mod camera;
pub mod drag_push;
pub mod error;
pub mod figure;
pub mod file_browser;
pub mod gpu;
pub mod plots;
pub mod scene;
pub mod source;
pub mod stage;
pub mod video;
pub mod view;

pub use app::ViewerApp;
pub use error::{Error, Result};
pub use stage::Stage;
