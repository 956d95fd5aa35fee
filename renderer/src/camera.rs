//! The camera (orbit, zoom and pan for the window) and the light's frame for
//! the shadow map.

use glam::{Mat4, Vec3};

use common::view::SceneDescription;

/// A perspective camera looking at `target`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CameraState {
    pub eye: Vec3,
    pub target: Vec3,
    /// Vertical field of view, degrees.
    pub fov: f32,
    /// Near and far clipping distances, m.
    pub near: f32,
    pub far: f32,
}

impl CameraState {
    /// The description's camera, with clipping planes fitted to the domain.
    pub fn from_description(desc: &SceneDescription) -> Self {
        let extent = (Vec3::from(desc.domain_max) - Vec3::from(desc.domain_min)).length();
        Self {
            eye: desc.camera.eye.into(),
            target: desc.camera.target.into(),
            fov: desc.camera.fov,
            near: 0.002 * extent.max(1e-3),
            far: 50.0 * extent.max(1e-3),
        }
    }

    pub fn view(&self) -> Mat4 {
        let forward = (self.target - self.eye).normalize_or(Vec3::NEG_Z);
        let up = if forward.y.abs() > 0.999 {
            Vec3::Z
        } else {
            Vec3::Y
        };
        Mat4::look_at_rh(self.eye, self.target, up)
    }

    /// Projection with depth in [0, 1] (wgpu's clip space).
    pub fn proj(&self, aspect: f32) -> Mat4 {
        Mat4::perspective_rh(self.fov.to_radians(), aspect, self.near, self.far)
    }

    /// Turns the eye about the target: `yaw` about y, `pitch` towards the zenith, radians.
    pub fn orbit(&mut self, yaw: f32, pitch: f32) {
        let offset = self.eye - self.target;
        let r = offset.length();
        let mut theta = offset.z.atan2(offset.x) + yaw;
        let mut phi = (offset.y / r).clamp(-1.0, 1.0).asin() + pitch;
        phi = phi.clamp(-1.5, 1.5);
        theta %= std::f32::consts::TAU;
        self.eye = self.target
            + r * Vec3::new(phi.cos() * theta.cos(), phi.sin(), phi.cos() * theta.sin());
    }

    /// Moves the eye towards the target by `factor` of the distance (< 1 zooms in).
    pub fn zoom(&mut self, factor: f32) {
        let offset = (self.eye - self.target) * factor.clamp(0.05, 20.0);
        if offset.length() > self.near * 2.0 {
            self.eye = self.target + offset;
        }
    }

    /// Shifts eye and target in the view plane by (dx, dy) times the distance.
    pub fn pan(&mut self, dx: f32, dy: f32) {
        let forward = (self.target - self.eye).normalize_or(Vec3::NEG_Z);
        let right = forward.cross(Vec3::Y).normalize_or(Vec3::X);
        let up = right.cross(forward);
        let d = (self.target - self.eye).length();
        let shift = (right * dx + up * dy) * d;
        self.eye += shift;
        self.target += shift;
    }
}

/// The light's view and orthographic projection, covering the domain's bounding sphere.
#[derive(Debug, Clone, Copy)]
pub struct LightFrame {
    pub view: Mat4,
    pub proj: Mat4,
}

impl LightFrame {
    pub fn new(desc: &SceneDescription) -> Self {
        let lo = Vec3::from(desc.domain_min);
        let hi = Vec3::from(desc.domain_max);
        let centre = 0.5 * (lo + hi);
        let radius = 0.5 * (hi - lo).length().max(1e-3) * 1.05;
        let dir = Vec3::from(desc.light.direction).normalize_or(Vec3::NEG_Y);
        let up = if dir.y.abs() > 0.99 { Vec3::Z } else { Vec3::Y };
        let eye = centre - dir * 2.0 * radius;
        Self {
            view: Mat4::look_at_rh(eye, centre, up),
            proj: Mat4::orthographic_rh(
                -radius,
                radius,
                -radius,
                radius,
                radius * 0.5,
                radius * 3.5,
            ),
        }
    }
}
