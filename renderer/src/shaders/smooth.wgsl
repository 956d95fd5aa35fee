// Depth smoothing that keeps silhouettes: a separable bilateral filter whose
// radius is the smoothing radius (in particle radii) projected at each pixel's
// depth. Its range kernel is a window, in the spirit of Truong and Yuksel's
// narrow-range filter (2018): samples within a few particle radii of the
// centre's depth (the bumps of the spheres of one surface) count fully, samples
// beyond it (another surface: a silhouette) not at all. Background (depth 0) is
// never mixed in. The renderer runs the pair of directions twice.

@group(1) @binding(0) var depth_in: texture_2d<f32>;

struct FullscreenOut {
    @builtin(position) clip: vec4<f32>,
};

@vertex
fn vs_fullscreen(@builtin(vertex_index) i: u32) -> FullscreenOut {
    var out: FullscreenOut;
    out.clip = fullscreen_position(i);
    return out;
}

const MAX_TAPS: i32 = 12;

fn blur(pixel: vec2<i32>, dir: vec2<i32>) -> f32 {
    let d0 = textureLoad(depth_in, pixel, 0).r;
    if d0 <= 0.0 {
        return 0.0;
    }
    let size = vec2<i32>(g.viewport.xy);
    let r = g.params.x;
    // Pixels per metre at depth d0: proj[1][1] * height / 2 / d0.
    let radius_px = clamp(g.params.y * r * g.proj[1][1] * 0.5 * g.viewport.y / d0, 1.0, 48.0);
    let stride = max(1, i32(ceil(radius_px / f32(MAX_TAPS))));
    let taps = i32(ceil(radius_px / f32(stride)));
    let sigma_s = max(radius_px * 0.5, 0.5);
    let range = 3.0 * r;
    var sum = 0.0;
    var weight = 0.0;
    for (var k = -taps; k <= taps; k++) {
        let q = clamp(pixel + dir * (k * stride), vec2<i32>(0), size - 1);
        let d = textureLoad(depth_in, q, 0).r;
        if d <= 0.0 {
            continue;
        }
        if abs(d - d0) > range {
            continue;
        }
        let s = f32(k * stride);
        let w = exp(-s * s / (2.0 * sigma_s * sigma_s));
        sum += d * w;
        weight += w;
    }
    return sum / weight;
}

@fragment
fn fs_horizontal(in: FullscreenOut) -> @location(0) f32 {
    return blur(vec2<i32>(in.clip.xy), vec2<i32>(1, 0));
}

@fragment
fn fs_vertical(in: FullscreenOut) -> @location(0) f32 {
    return blur(vec2<i32>(in.clip.xy), vec2<i32>(0, 1));
}
