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
    /// Bit 0, [`FRAME_LAST`]: no frame follows this one (protocol version 5).
    pub flags: u32,
    /// Zero.
    pub reserved: u32,
}

/// [`FrameHeader::flags`]: the run's last frame. A run that ends at its duration
/// sets it on frame `frames - 1`; one stopped early (Ctrl-C) sends its last frame
/// again with it set; one that fails sends none (its publisher goes away).
pub const FRAME_LAST: u32 = 1;

/// The force and torque the fluid exerts on one body during one fluid step
/// (Akinci 2012's boundary reaction, summed over the body's samples).
#[derive(Debug, Clone, Copy, Default, PartialEq, ZeroCopySend)]
#[type_name("wcsph::BodyForce")]
#[repr(C)]
pub struct BodyForce {
    /// Force, N.
    pub force: [f32; 3],
    /// Torque about the body's centre of mass, N m.
    pub torque: [f32; 3],
}

/// User header of a force message: the payload is `count` [`BodyForce`]s, one per
/// body in scene order, to apply during `dt` from `t`.
#[derive(Debug, Clone, Copy, Default, PartialEq, ZeroCopySend)]
#[type_name("wcsph::ForcesHeader")]
#[repr(C)]
pub struct ForcesHeader {
    /// Fluid step n these forces belong to; step 0 with `dt` = 0 asks for the initial poses.
    pub step: u64,
    /// Simulated time at the start of the step, s.
    pub t: f64,
    /// Length of the step, s.
    pub dt: f64,
    /// Number of bodies in the payload.
    pub count: u64,
    /// Requests, a set of `FORCES_*` bits; 0 for a plain step.
    pub flags: u64,
}

/// `ForcesHeader::step` of the message that ends a run: the rigid process exits.
pub const FORCES_END: u64 = u64::MAX;

/// `ForcesHeader::flags` bit: before stepping, write a snapshot of the rigid world
/// at `step` for the run's checkpoint (sent with `dt` = 0 when the fluid process
/// checkpoints; the answer's poses come after the snapshot is on disk).
pub const FORCES_SNAPSHOT: u64 = 1;

/// Every `ForcesHeader::flags` bit this protocol version defines.
pub const FORCES_KNOWN_FLAGS: u64 = FORCES_SNAPSHOT;

/// The state of one body, in world coordinates.
#[derive(Debug, Clone, Copy, Default, PartialEq, ZeroCopySend)]
#[type_name("wcsph::BodyState")]
#[repr(C)]
pub struct BodyState {
    /// Position of the body's origin (the frame its shape is given in), m.
    pub position: [f32; 3],
    /// Orientation as a unit quaternion (x, y, z, w).
    pub rotation: [f32; 4],
    /// Centre of mass, m.
    pub com: [f32; 3],
    /// Velocity of the centre of mass, m/s.
    pub linvel: [f32; 3],
    /// Angular velocity, rad/s.
    pub angvel: [f32; 3],
}

/// User header of a pose message: the payload is `count` [`BodyState`]s, one per
/// body in scene order, valid at the start of fluid step `step`.
#[derive(Debug, Clone, Copy, Default, PartialEq, ZeroCopySend)]
#[type_name("wcsph::PosesHeader")]
#[repr(C)]
pub struct PosesHeader {
    pub step: u64,
    /// Simulated time, s.
    pub t: f64,
    pub count: u64,
}

/// User header of the scene description: the payload is `bytes` bytes of UTF-8
/// TOML text in the layout of `common::view::SceneDescription`.
#[derive(Debug, Clone, Copy, Default, PartialEq, ZeroCopySend)]
#[type_name("wcsph::DescriptionHeader")]
#[repr(C)]
pub struct DescriptionHeader {
    /// [`PROTOCOL_VERSION`] of the publisher.
    pub protocol: u32,
    /// `common::view::DESCRIPTION_VERSION` of the text.
    pub version: u32,
    /// Length of the payload, bytes.
    pub bytes: u64,
}

/// Protocol version, bumped on any change to a layout or a service name.
pub const PROTOCOL_VERSION: u32 = 5;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn description_header_layout_matches_the_protocol_page() {
        // docs/protocol.md: 16 bytes, alignment 8.
        assert_eq!(std::mem::size_of::<DescriptionHeader>(), 16);
        assert_eq!(std::mem::align_of::<DescriptionHeader>(), 8);
        assert_eq!(std::mem::offset_of!(DescriptionHeader, bytes), 8);
    }

    #[test]
    fn fluid_particle_matches_ply_vertex_layout() {
        // 8 float32 properties, no padding: the PLY body can be this slice's bytes.
        assert_eq!(std::mem::size_of::<FluidParticle>(), 8 * 4);
        assert_eq!(std::mem::align_of::<FluidParticle>(), 4);
    }

    #[test]
    fn frame_header_layout_matches_the_protocol_page() {
        // docs/protocol.md: 48 bytes, alignment 8, fields at these offsets.
        assert_eq!(std::mem::size_of::<FrameHeader>(), 48);
        assert_eq!(std::mem::align_of::<FrameHeader>(), 8);
        assert_eq!(std::mem::offset_of!(FrameHeader, t), 16);
        assert_eq!(std::mem::offset_of!(FrameHeader, count), 24);
        assert_eq!(std::mem::offset_of!(FrameHeader, rest_density), 32);
        assert_eq!(std::mem::offset_of!(FrameHeader, spacing), 36);
        assert_eq!(std::mem::offset_of!(FrameHeader, flags), 40);
        assert_eq!(std::mem::offset_of!(FrameHeader, reserved), 44);
        assert_eq!(std::mem::offset_of!(FluidParticle, rho), 24);
    }

    #[test]
    fn coupling_layouts_match_the_protocol_page() {
        // docs/protocol.md: sizes, alignments and offsets of the coupling messages.
        assert_eq!(std::mem::size_of::<BodyForce>(), 24);
        assert_eq!(std::mem::offset_of!(BodyForce, torque), 12);
        assert_eq!(std::mem::size_of::<ForcesHeader>(), 40);
        assert_eq!(std::mem::offset_of!(ForcesHeader, dt), 16);
        assert_eq!(std::mem::offset_of!(ForcesHeader, count), 24);
        assert_eq!(std::mem::offset_of!(ForcesHeader, flags), 32);
        assert_eq!(std::mem::size_of::<BodyState>(), 64);
        assert_eq!(std::mem::align_of::<BodyState>(), 4);
        assert_eq!(std::mem::offset_of!(BodyState, rotation), 12);
        assert_eq!(std::mem::offset_of!(BodyState, com), 28);
        assert_eq!(std::mem::offset_of!(BodyState, linvel), 40);
        assert_eq!(std::mem::offset_of!(BodyState, angvel), 52);
        assert_eq!(std::mem::size_of::<PosesHeader>(), 24);
        assert_eq!(std::mem::offset_of!(PosesHeader, count), 16);
    }
}
