//! Message layouts sent over iceoryx2 shared memory.
//!
//! Every type is `#[repr(C)]`, has no pointers and derives `ZeroCopySend`, so a
//! subscriber in any language can read it from the layout in docs/protocol.md.

use iceoryx2::prelude::ZeroCopySend;

/// One fluid particle as published each frame and as written to PLY
/// (the PLY vertex `x y z vx vy vz rho p` has the same 32-byte layout).
#[derive(Debug, Clone, Copy, Default, PartialEq, ZeroCopySend)]
#[type_name("wcsph::FluidParticle")]
#[repr(C)]
pub struct FluidParticle {
    /// Position, m.
    pub x: [f32; 3],
    /// Velocity, m/s.
    pub v: [f32; 3],
    /// Density, kg/m^3.
    pub rho: f32,
    /// Pressure, Pa.
    pub p: f32,
}

/// User header of a fluid frame. The payload is a slice of `count` [`FluidParticle`]s.
#[derive(Debug, Clone, Copy, Default, PartialEq, ZeroCopySend)]
#[type_name("wcsph::FrameHeader")]
#[repr(C)]
pub struct FrameHeader {
    /// Output frame index, 0 for the initial state.
    pub frame: u64,
    /// Solver step after which this frame was taken.
    pub step: u64,
    /// Simulated time, s.
    pub t: f64,
    /// Number of particles in the payload.
    pub count: u64,
    /// Rest density of the fluid, kg/m^3 (lets a consumer colour by density error).
    pub rest_density: f32,
    /// Particle spacing, m (lets a renderer size its spheres).
    pub spacing: f32,
}

/// Protocol version, bumped on any change to a layout or a service name.
pub const PROTOCOL_VERSION: u32 = 1;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fluid_particle_matches_ply_vertex_layout() {
        // 8 float32 properties, no padding: the PLY body can be this slice's bytes.
        assert_eq!(std::mem::size_of::<FluidParticle>(), 8 * 4);
        assert_eq!(std::mem::align_of::<FluidParticle>(), 4);
    }

    #[test]
    fn frame_header_layout_matches_the_protocol_page() {
        // docs/protocol.md: 40 bytes, alignment 8, fields at these offsets.
        assert_eq!(std::mem::size_of::<FrameHeader>(), 40);
        assert_eq!(std::mem::align_of::<FrameHeader>(), 8);
        assert_eq!(std::mem::offset_of!(FrameHeader, t), 16);
        assert_eq!(std::mem::offset_of!(FrameHeader, count), 24);
        assert_eq!(std::mem::offset_of!(FrameHeader, rest_density), 32);
        assert_eq!(std::mem::offset_of!(FrameHeader, spacing), 36);
        assert_eq!(std::mem::offset_of!(FluidParticle, rho), 24);
    }
}
