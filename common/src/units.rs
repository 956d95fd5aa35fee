//! Units and conventions shared by every process.
//!
//! - All quantities are SI: metres, seconds, kilograms, pascals, newtons.
//! - The world is right-handed with **y up**; gravity defaults to `-y`.
//! - Positions and velocities on the wire are `f32`; scene files use `f64`.
//! - The particle spacing `spacing` is the edge of the cube each particle fills
//!   initially; the kernel's support radius is `support_factor * spacing`.

/// Standard gravity, m/s^2.
pub const STANDARD_GRAVITY: f64 = 9.81;

/// Default gravity vector: y is up.
pub const DEFAULT_GRAVITY: [f64; 3] = [0.0, -STANDARD_GRAVITY, 0.0];

/// Rest density of water, kg/m^3.
pub const WATER_DENSITY: f64 = 1000.0;
