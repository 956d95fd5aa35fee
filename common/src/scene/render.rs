//! The scene's `[render]` section: what the renderer draws and how. The solver
//! ignores it; it reaches renderers through the scene description service
//! (see [`crate::view`]).

use serde::{Deserialize, Serialize};

/// `[render]`: camera, light, water appearance and the effects of the renderer.
/// Every key is optional; the camera defaults to a view of the whole domain.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RenderSettings {
    /// Camera position, m (default: in front of the domain, above it).
    pub camera_eye: Option<[f64; 3]>,
    /// Point the camera looks at, m (default: the domain's centre).
    pub camera_target: Option<[f64; 3]>,
    /// Vertical field of view, degrees.
    pub fov: f64,
    /// Direction the sunlight travels (need not be normalised).
    pub light_direction: [f64; 3],
    /// Shadow map pass with percentage-closer filtering; `false` skips the pass.
    pub shadows: bool,
    /// Radius of the shadow filter (softness), in texels of a 2048-texel shadow map.
    pub shadow_softness: f64,
    /// Thickness pass (additive blending) for Beer-Lambert attenuation; `false`
    /// skips it and uses a constant thickness of two particle diameters.
    pub thickness: bool,
    /// Depth smoothing strength: the filter radius in particle radii; 0 skips the pass.
    pub smoothing: f64,
    /// Colour the water tends to as it gets thicker (linear RGB in [0, 1]).
    pub water_colour: [f64; 3],
    /// Beer-Lambert absorption coefficients per channel, 1/m.
    pub absorption: [f64; 3],
    /// Colour of the sky at the zenith and at the horizon (linear RGB).
    pub sky_colour: [f64; 3],
    pub horizon_colour: [f64; 3],
}

impl Default for RenderSettings {
    fn default() -> Self {
        Self {
            camera_eye: None,
            camera_target: None,
            fov: 40.0,
            light_direction: [0.35, -1.0, -0.45],
            shadows: true,
            shadow_softness: 2.5,
            thickness: true,
            smoothing: 3.0,
            water_colour: [0.02, 0.18, 0.35],
            absorption: [6.0, 2.2, 1.2],
            sky_colour: [0.32, 0.52, 0.85],
            horizon_colour: [0.85, 0.9, 0.96],
        }
    }
}
