//! The wgpu renderer: screen-space water (sphere-impostor depth, bilateral depth
//! smoothing, normals from depth, additive thickness) composited with the
//! Fresnel-Schlick term over an opaque scene lit by Phong with soft shadows
//! (the thesis's Algorithm 3.2, eqs. 2-4 and 10).
//!
//! It reads only what `common` defines: the scene description, fluid frames and
//! body poses. [`Renderer`] draws one frame into any target; the headless and
//! windowed front ends feed it from the run's iceoryx2 services or, played
//! back, from an export folder ([`feed`]); [`play`] and [`video`] turn an
//! export into PNG frames, a GIF or (with ffmpeg) an MP4.

pub mod bench;
pub mod camera;
pub mod coverage;
pub mod feed;
pub mod geometry;
pub mod globals;
pub mod gpu;
pub mod headless;
pub mod image;
pub mod pipelines;
pub mod play;
pub mod renderer;
pub mod video;
pub mod window;

pub use camera::CameraState;
pub use globals::DebugView;
pub use gpu::{Gpu, GpuError};
pub use image::{Image, Offscreen};
pub use renderer::{DIFFUSE_DENSITY, FrameInput, Pass, RenderOptions, Renderer, WATER_DOWNSAMPLE};
