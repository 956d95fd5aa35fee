//! wcsph-rigid: the rapier3d rigid-body process (issue 3).
//!
//! It will build a rapier world from the scene's dynamic bodies, exchange
//! boundary forces and body poses with the fluid process every step over
//! iceoryx2, and is started by the launcher only for scenes with bodies.
//! Until then the crate holds nothing; scenes have no dynamic bodies yet.
