// The water's surface at the water buffers' resolution: the eye-space normal
// from the smoothed (inverse) depth and the linear depth itself, one texel each, for the
// composite to interpolate to the viewport's resolution.

@group(1) @binding(0) var smooth_depth: texture_2d<f32>;

struct FullscreenOut {
    @builtin(position) clip: vec4<f32>,
};

@vertex
fn vs_fullscreen(@builtin(vertex_index) i: u32) -> FullscreenOut {
    var out: FullscreenOut;
    out.clip = fullscreen_position(i);
    return out;
}

// Linear depth from the smoothed inverse depth (0: no water).
fn depth_at(q: vec2<i32>) -> f32 {
    let size = vec2<i32>(g.water_viewport.xy);
    let z = textureLoad(smooth_depth, clamp(q, vec2<i32>(0), size - 1), 0).r;
    return select(0.0, 1.0 / z, z > 0.0);
}

fn eye_at(q: vec2<f32>, d: f32) -> vec3<f32> {
    return eye_position_in(q, d, g.water_viewport);
}

// Normal from the smoothed depth: on each axis the one-sided difference with the
// smaller depth step, so that silhouettes do not bend the normal.
fn eye_normal(pixel: vec2<i32>, p: vec3<f32>) -> vec3<f32> {
    let c = vec2<f32>(pixel) + 0.5;
    let xr = depth_at(pixel + vec2<i32>(1, 0));
    let xl = depth_at(pixel - vec2<i32>(1, 0));
    let yd = depth_at(pixel + vec2<i32>(0, 1));
    let yu = depth_at(pixel - vec2<i32>(0, 1));
    let pr = eye_at(c + vec2<f32>(1.0, 0.0), xr) - p;
    let pl = p - eye_at(c - vec2<f32>(1.0, 0.0), xl);
    let pd = eye_at(c + vec2<f32>(0.0, 1.0), yd) - p;
    let pu = p - eye_at(c - vec2<f32>(0.0, 1.0), yu);
    let dx = select(pl, pr, xl <= 0.0 || (xr > 0.0 && abs(pr.z) < abs(pl.z)));
    let dy = select(pu, pd, yu <= 0.0 || (yd > 0.0 && abs(pd.z) < abs(pu.z)));
    // Screen y grows downwards, so dx x dy points away from the camera.
    var n = normalize(cross(dy, dx));
    if n.z < 0.0 {
        n = -n;
    }
    return n;
}

// xyz: unit eye-space normal; w: linear depth (0: no water).
@fragment
fn fs_surface(in: FullscreenOut) -> @location(0) vec4<f32> {
    let pixel = vec2<i32>(in.clip.xy);
    let d = depth_at(pixel);
    if d <= 0.0 {
        return vec4<f32>(0.0);
    }
    let p = eye_at(in.clip.xy, d);
    return vec4<f32>(eye_normal(pixel, p), d);
}
