// Shared by every pass: the frame's uniforms (renderer/src/globals.rs has the
// same layout) and the helpers that more than one pass uses.

struct Globals {
    view: mat4x4<f32>,
    proj: mat4x4<f32>,
    inv_view: mat4x4<f32>,
    inv_proj: mat4x4<f32>,
    light_view: mat4x4<f32>,
    light_proj: mat4x4<f32>,
    eye: vec4<f32>,
    // xyz: direction the light travels; w: ambient fraction.
    light_dir: vec4<f32>,
    light_colour: vec4<f32>,
    // rgb: water colour; w: Fresnel F0.
    water_colour: vec4<f32>,
    // rgb: Beer-Lambert absorption, 1/m; w: specular exponent.
    absorption: vec4<f32>,
    sky_zenith: vec4<f32>,
    sky_horizon: vec4<f32>,
    // width, height, 1/width, 1/height.
    viewport: vec4<f32>,
    // particle radius (m), smoothing radius (particle radii), shadow filter radius
    // (texels), shadow map size (texels).
    params: vec4<f32>,
    // shadows on, thickness on, debug view, number of water particles.
    flags: vec4<u32>,
    // thickness scale (particle volume over drawn sphere volume), spacing (m), unused x2.
    fluid: vec4<f32>,
    // Size of the water buffers (depth, thickness, smoothing, surface): width,
    // height, 1/width, 1/height; half the viewport's by default.
    water_viewport: vec4<f32>,
};

@group(0) @binding(0) var<uniform> g: Globals;

// The sky seen along a world direction: horizon colour below, zenith above.
fn sky(dir: vec3<f32>) -> vec3<f32> {
    let t = smoothstep(0.0, 0.6, dir.y);
    return mix(g.sky_horizon.rgb, g.sky_zenith.rgb, t);
}

// A full-screen triangle: vertex 0, 1, 2 cover the viewport.
fn fullscreen_position(i: u32) -> vec4<f32> {
    let uv = vec2<f32>(f32((i << 1u) & 2u), f32(i & 2u));
    return vec4<f32>(uv * 2.0 - 1.0, 0.0, 1.0);
}

// The vertex stage of the full-screen passes (smoothing, surface, composite).
struct FullscreenOut {
    @builtin(position) clip: vec4<f32>,
};

@vertex
fn vs_fullscreen(@builtin(vertex_index) i: u32) -> FullscreenOut {
    var out: FullscreenOut;
    out.clip = fullscreen_position(i);
    return out;
}

// Eye-space position of the point at linear depth `d` seen through pixel
// position `q` (in pixels of a buffer with `viewport` = w, h, 1/w, 1/h).
fn eye_position_in(q: vec2<f32>, d: f32, viewport: vec4<f32>) -> vec3<f32> {
    let ndc = vec2<f32>(q.x * viewport.z * 2.0 - 1.0, 1.0 - q.y * viewport.w * 2.0);
    return vec3<f32>(ndc.x / g.proj[0][0] * d, ndc.y / g.proj[1][1] * d, -d);
}

// Debug view of a linear depth: near is bright, none is black.
fn show_depth(d: f32) -> vec3<f32> {
    if d <= 0.0 {
        return vec3<f32>(0.0);
    }
    let far = g.params.x * 4000.0;
    return vec3<f32>(1.0 - clamp(d / far, 0.0, 1.0));
}
