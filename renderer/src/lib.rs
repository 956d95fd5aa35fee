//! wcsph-renderer: the wgpu renderer process (issue 4).
//!
//! It will subscribe to the fluid frames of `docs/protocol.md` and draw
//! screen-space water (Fresnel, Phong, Beer-Lambert thickness, soft shadows).
//! Until then `wcsph run --renderer none` is the only choice.
