//! The static scene description a renderer needs besides the per-frame
//! particles and body poses: camera, light, water appearance, and every solid as
//! a triangle mesh (static solids in world coordinates, bodies in their own
//! frame, placed by the poses of `<prefix>/coupling/poses`).
//!
//! The solver publishes it once per run on `<prefix>/scene/description` as TOML
//! text (see docs/protocol.md), so a renderer needs neither the scene file nor
//! its meshes and images.

mod describe;
mod meshes;

pub use describe::describe;
pub use meshes::{box_mesh, capsule_mesh, cylinder_mesh, sphere_mesh};

use serde::{Deserialize, Serialize};

/// Version of the description's fields; bumped on any change.
pub const DESCRIPTION_VERSION: u32 = 4;

/// The oldest description version renderers still read (exports written by
/// earlier builds): fields added since take their defaults.
pub const OLDEST_DESCRIPTION_VERSION: u32 = 3;

/// Drawn particle radius over the particle spacing: just over half the face
/// diagonal of a lattice cell, so that a lattice of spheres is closed.
pub const DRAW_RADIUS: f32 = 0.72;

/// Everything static about a run that a renderer draws.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SceneDescription {
    pub version: u32,
    /// Scene name.
    pub name: String,
    /// The simulated region, m.
    pub domain_min: [f32; 3],
    pub domain_max: [f32; 3],
    /// Particle spacing, m: each fluid particle stands for a cube of this edge.
    pub spacing: f32,
    /// What the run will send (version 3): frames per simulated second, the
    /// simulated time it ends at, s, and the number of frames, frame 0 (the
    /// initial state) included. A run stopped early sends fewer.
    pub fps: f64,
    pub duration: f64,
    pub frames: u64,
    /// Radius a fluid particle is drawn with, m ([`DRAW_RADIUS`] spacings: spheres
    /// on the spacing's lattice then leave no holes in the surface).
    pub particle_radius: f32,
    /// Rest density of the fluid, kg/m^3 (version 4; 1000 when absent): with the
    /// particles' densities it tells a renderer which particles have few
    /// neighbours (spray and foam, docs/protocol.md).
    #[serde(default = "water_rest_density")]
    pub rest_density: f32,
    pub camera: Camera,
    pub light: Light,
    pub water: Water,
    pub sky: Sky,
    /// Whether renderers run a shadow pass, and its filter radius in texels of a
    /// 2048-texel shadow map.
    pub shadows: bool,
    pub shadow_softness: f32,
    /// Static solids (tank, floor, obstacles, terrain) in world coordinates.
    pub statics: Vec<Mesh>,
    /// Walls with a prescribed motion (version 2): each mesh where the scene places
    /// it, moved at time t by its motion's pose (`common::scene::motion::Trajectory`).
    #[serde(default)]
    pub moving: Vec<MovingMesh>,
    /// Dynamic bodies in their own frame, in the order of the pose messages.
    pub bodies: Vec<Mesh>,
}

fn water_rest_density() -> f32 {
    1000.0
}

/// A perspective camera.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Camera {
    pub eye: [f32; 3],
    pub target: [f32; 3],
    /// Vertical field of view, degrees.
    pub fov: f32,
}

/// A directional light (the sun).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Light {
    /// Unit direction the light travels.
    pub direction: [f32; 3],
    /// Linear RGB intensity.
    pub colour: [f32; 3],
    /// Ambient fraction of the light (Phong's ambient term, thesis eq. 2).
    pub ambient: f32,
}

/// How the water looks.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Water {
    /// Colour the water tends to as it thickens (linear RGB).
    pub colour: [f32; 3],
    /// Beer-Lambert absorption per channel, 1/m.
    pub absorption: [f32; 3],
    /// Fresnel reflectance at normal incidence (Schlick's F0; 0.02 for water).
    pub f0: f32,
    /// Phong specular exponent of the surface.
    pub shininess: f32,
    /// Depth filter radius in particle radii; 0: no smoothing pass.
    pub smoothing: f32,
    /// Whether renderers run a thickness pass.
    pub thickness: bool,
}

/// A two-colour sky.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Sky {
    pub zenith: [f32; 3],
    pub horizon: [f32; 3],
}

/// A moving wall: its mesh at t = 0 and its motion.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MovingMesh {
    pub mesh: Mesh,
    pub motion: crate::scene::Motion,
}

/// A triangle mesh, counter-clockwise seen from outside (renderers cull back faces).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Mesh {
    pub name: String,
    /// Linear RGB albedo.
    pub colour: [f32; 3],
    /// Whether the surface carries a checkerboard (floors), with this square size, m; 0: none.
    pub checker: f32,
    pub positions: Vec<[f32; 3]>,
    /// Unit normals, one per position.
    pub normals: Vec<[f32; 3]>,
    /// Three indices per triangle.
    pub indices: Vec<u32>,
}

impl Mesh {
    pub fn new(name: &str, colour: [f32; 3]) -> Self {
        Self {
            name: name.to_string(),
            colour,
            checker: 0.0,
            positions: Vec::new(),
            normals: Vec::new(),
            indices: Vec::new(),
        }
    }

    /// Appends a flat quad (a, b, c, d counter-clockwise seen from the side `normal` points to).
    pub fn quad(&mut self, corners: [[f32; 3]; 4], normal: [f32; 3]) {
        let base = self.positions.len() as u32;
        self.positions.extend_from_slice(&corners);
        self.normals.extend_from_slice(&[normal; 4]);
        self.indices
            .extend_from_slice(&[base, base + 1, base + 2, base, base + 2, base + 3]);
    }

    /// Appends one triangle with its face normal (a, b, c counter-clockwise from outside).
    pub fn triangle(&mut self, t: [[f32; 3]; 3]) {
        let n = glam::Vec3::from(t[1]) - glam::Vec3::from(t[0]);
        let n = n
            .cross(glam::Vec3::from(t[2]) - glam::Vec3::from(t[0]))
            .normalize_or_zero();
        let base = self.positions.len() as u32;
        self.positions.extend_from_slice(&t);
        self.normals.extend_from_slice(&[n.to_array(); 3]);
        self.indices.extend_from_slice(&[base, base + 1, base + 2]);
    }

    /// Adds every triangle again, reversed, so that the mesh shows from both sides.
    pub fn make_two_sided(&mut self) {
        let n = self.positions.len() as u32;
        let flipped: Vec<[f32; 3]> = self.normals.iter().map(|v| v.map(|c| -c)).collect();
        self.positions.extend_from_within(..);
        self.normals.extend(flipped);
        let reversed: Vec<u32> = self
            .indices
            .chunks_exact(3)
            .flat_map(|t| [t[0] + n, t[2] + n, t[1] + n])
            .collect();
        self.indices.extend(reversed);
    }

    /// Checks what a renderer relies on: as many normals as positions, whole
    /// triangles, indices in range, finite numbers.
    pub fn check(&self) -> Result<(), String> {
        let what = &self.name;
        if self.normals.len() != self.positions.len() {
            return Err(format!(
                "mesh `{what}`: {} normals for {} positions",
                self.normals.len(),
                self.positions.len()
            ));
        }
        if !self.indices.len().is_multiple_of(3) {
            return Err(format!(
                "mesh `{what}`: {} indices is not a whole number of triangles",
                self.indices.len()
            ));
        }
        if let Some(i) = self
            .indices
            .iter()
            .find(|&&i| i as usize >= self.positions.len())
        {
            return Err(format!(
                "mesh `{what}`: index {i} out of range ({} positions)",
                self.positions.len()
            ));
        }
        if self
            .positions
            .iter()
            .chain(&self.normals)
            .flatten()
            .any(|v| !v.is_finite())
        {
            return Err(format!("mesh `{what}`: a position or normal is not finite"));
        }
        Ok(())
    }
}

impl SceneDescription {
    /// The TOML text published on the description service.
    pub fn to_toml(&self) -> Result<String, String> {
        toml::to_string(self).map_err(|e| format!("cannot write the scene description: {e}"))
    }

    /// Parses and checks a published description.
    pub fn from_toml(text: &str) -> Result<Self, String> {
        let d: Self =
            toml::from_str(text).map_err(|e| format!("malformed scene description: {e}"))?;
        if !(OLDEST_DESCRIPTION_VERSION..=DESCRIPTION_VERSION).contains(&d.version) {
            return Err(format!(
                "scene description version {} (this renderer reads versions \
                 {OLDEST_DESCRIPTION_VERSION} to {DESCRIPTION_VERSION}): \
                 run a renderer built from the same wcsph version",
                d.version
            ));
        }
        for m in d.statics.iter().chain(&d.bodies) {
            m.check()?;
        }
        Ok(d)
    }
}
