//! The per-frame uniform block every pass reads (`shaders/globals.wgsl` has the
//! same layout), filled from the scene description and the camera.

use bytemuck::{Pod, Zeroable};
use glam::{Mat4, Vec3};

use common::view::SceneDescription;

use crate::camera::{CameraState, LightFrame};

/// Which intermediate buffer the composite shows instead of the water.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum DebugView {
    #[default]
    Final,
    Depth,
    SmoothedDepth,
    Normals,
    Thickness,
    ShadowMap,
}

impl DebugView {
    pub const ALL: [DebugView; 6] = [
        DebugView::Final,
        DebugView::Depth,
        DebugView::SmoothedDepth,
        DebugView::Normals,
        DebugView::Thickness,
        DebugView::ShadowMap,
    ];

    pub fn name(self) -> &'static str {
        match self {
            DebugView::Final => "final",
            DebugView::Depth => "depth",
            DebugView::SmoothedDepth => "smoothed-depth",
            DebugView::Normals => "normals",
            DebugView::Thickness => "thickness",
            DebugView::ShadowMap => "shadow-map",
        }
    }

    pub fn parse(name: &str) -> Result<Self, String> {
        Self::ALL
            .into_iter()
            .find(|v| v.name() == name)
            .ok_or_else(|| {
                let names: Vec<_> = Self::ALL.iter().map(|v| v.name()).collect();
                format!("unknown view `{name}`: use one of {}", names.join(", "))
            })
    }

    fn code(self) -> u32 {
        self as u32
    }
}

#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable)]
pub struct Globals {
    view: [[f32; 4]; 4],
    proj: [[f32; 4]; 4],
    inv_view: [[f32; 4]; 4],
    inv_proj: [[f32; 4]; 4],
    light_view: [[f32; 4]; 4],
    light_proj: [[f32; 4]; 4],
    eye: [f32; 4],
    light_dir: [f32; 4],
    light_colour: [f32; 4],
    water_colour: [f32; 4],
    absorption: [f32; 4],
    sky_zenith: [f32; 4],
    sky_horizon: [f32; 4],
    viewport: [f32; 4],
    params: [f32; 4],
    flags: [u32; 4],
    fluid: [f32; 4],
    water_viewport: [f32; 4],
}

fn v4(v: [f32; 3], w: f32) -> [f32; 4] {
    [v[0], v[1], v[2], w]
}

/// What the passes switched on tell the shaders.
pub struct PassSwitches {
    pub shadows: bool,
    pub thickness: bool,
    pub shadow_map_size: u32,
    /// Size of the water buffers.
    pub water_size: (u32, u32),
    /// The water's particles (the splat pass's invocations).
    pub water_count: u32,
}

impl Globals {
    pub fn new(
        desc: &SceneDescription,
        camera: &CameraState,
        light: &LightFrame,
        size: (u32, u32),
        switches: &PassSwitches,
        debug: DebugView,
    ) -> Self {
        let aspect = size.0 as f32 / size.1.max(1) as f32;
        let view = camera.view();
        let proj = camera.proj(aspect);
        let m = |m: Mat4| m.to_cols_array_2d();
        let w = &desc.water;
        let l = Vec3::from(desc.light.direction).normalize_or(Vec3::NEG_Y);
        Self {
            view: m(view),
            proj: m(proj),
            inv_view: m(view.inverse()),
            inv_proj: m(proj.inverse()),
            light_view: m(light.view),
            light_proj: m(light.proj),
            eye: v4(camera.eye.to_array(), 1.0),
            light_dir: v4(l.to_array(), desc.light.ambient),
            light_colour: v4(desc.light.colour, 1.0),
            water_colour: v4(w.colour, w.f0),
            absorption: v4(w.absorption, w.shininess),
            sky_zenith: v4(desc.sky.zenith, 1.0),
            sky_horizon: v4(desc.sky.horizon, 1.0),
            viewport: [
                size.0 as f32,
                size.1 as f32,
                1.0 / size.0 as f32,
                1.0 / size.1 as f32,
            ],
            params: [
                desc.particle_radius,
                w.smoothing,
                // Stated in texels of a 2048-texel map (docs/protocol.md).
                desc.shadow_softness * switches.shadow_map_size as f32 / 2048.0,
                switches.shadow_map_size as f32,
            ],
            flags: [
                switches.shadows as u32,
                switches.thickness as u32,
                debug.code(),
                switches.water_count,
            ],
            // The drawn spheres overlap: scale the summed chords so that the
            // thickness is the depth of fluid (one spacing^3 per particle).
            fluid: [
                desc.spacing.powi(3)
                    / (4.0 / 3.0 * std::f32::consts::PI * desc.particle_radius.powi(3)),
                desc.spacing,
                0.0,
                0.0,
            ],
            water_viewport: [
                switches.water_size.0 as f32,
                switches.water_size.1 as f32,
                1.0 / switches.water_size.0.max(1) as f32,
                1.0 / switches.water_size.1.max(1) as f32,
            ],
        }
    }
}
