// Depth smoothing that keeps silhouettes: a separable bilateral filter whose
// radius is the smoothing radius (in particle radii) projected at each pixel's
// depth, run on the water buffers (half the viewport's resolution by default)
// in inverse depth z = 1/d, which is affine in screen position over a plane.
// Its range kernel is a window, in the spirit of Truong and Yuksel's
// narrow-range filter (2018): samples within a few particle radii of the
// surface through the centre (the bumps of the spheres of one surface) count
// fully, samples beyond it (another surface: a silhouette) not at all. The
// window follows the surface's slope along the filter's direction: seen at a
// grazing angle a flat surface changes depth by more than the window across the
// filter, and a window around the centre's depth alone would keep only its
// nearest samples and leave the rows of particles standing as ridges.
// Background (z = 0) is never mixed in. The renderer runs the pair of
// directions twice.

@group(1) @binding(0) var depth_in: texture_2d<f32>;

const MAX_TAPS: i32 = 16;

fn z_at(q: vec2<i32>) -> f32 {
    let size = vec2<i32>(g.water_viewport.xy);
    return textureLoad(depth_in, clamp(q, vec2<i32>(0), size - 1), 0).r;
}

// Change of z per pixel of the surface through `pixel` along `dir`: from z `m`
// pixels either side, the side with the smaller change where they disagree (the
// other crosses a silhouette), and at most `max_slope`.
fn slope(pixel: vec2<i32>, dir: vec2<i32>, m: i32, z0: f32, range: f32, max_slope: f32) -> f32 {
    let za = z_at(pixel + dir * m);
    let zb = z_at(pixel - dir * m);
    let sa = (za - z0) / f32(m);
    let sb = (z0 - zb) / f32(m);
    var s = 0.0;
    if za > 0.0 && zb > 0.0 {
        if abs(sa - sb) * f32(m) < range {
            s = 0.5 * (sa + sb);
        } else {
            s = select(sb, sa, abs(sa) < abs(sb));
        }
    } else if za > 0.0 {
        s = sa;
    } else if zb > 0.0 {
        s = sb;
    }
    return clamp(s, -max_slope, max_slope);
}

fn blur(pixel: vec2<i32>, dir: vec2<i32>) -> f32 {
    let z0 = z_at(pixel);
    if z0 <= 0.0 {
        return 0.0;
    }
    let r = g.params.x;
    // Pixels per metre at depth d0 = 1/z0: proj[1][1] * height / 2 / d0.
    let px_per_m = g.proj[1][1] * 0.5 * g.water_viewport.y * z0;
    let radius_px = clamp(g.params.y * r * px_per_m, 1.0, 48.0);
    let stride = max(1, i32(ceil(radius_px / f32(MAX_TAPS))));
    let taps = i32(ceil(radius_px / f32(stride)));
    let sigma_s = max(radius_px * 0.5, 0.5);
    // Three particle radii of depth, in z: dz = z^2 dd.
    let range = 1.5 * r * z0 * z0;
    // A surface 10 degrees above grazing changes depth by 5.7 pixel widths per pixel.
    let max_slope = 5.7 / px_per_m * z0 * z0;
    let s = slope(pixel, dir, max(1, i32(radius_px * 0.5)), z0, range, max_slope);
    var sum = 0.0;
    var weight = 0.0;
    for (var k = -taps; k <= taps; k++) {
        let z = z_at(pixel + dir * (k * stride));
        let offset = f32(k * stride);
        if z <= 0.0 || abs(z - (z0 + s * offset)) > range {
            continue;
        }
        let w = exp(-offset * offset / (2.0 * sigma_s * sigma_s));
        sum += z * w;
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
