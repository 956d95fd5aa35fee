// The water composited over the opaque scene: the surface pass's colour
// (shaders/surface.wgsl, at the water buffers' resolution) interpolated to the
// viewport's, where the water lies in front of the opaque scene.

@group(2) @binding(0) var scene_colour: texture_2d<f32>;
@group(2) @binding(1) var raw_depth: texture_2d<f32>;
@group(2) @binding(2) var surface_map: texture_2d<f32>;
@group(2) @binding(3) var thickness_map: texture_2d<f32>;
@group(2) @binding(4) var linear_sampler: sampler;
@group(2) @binding(6) var scene_depth: texture_depth_2d;

// Eye-space position of pixel `q` at linear depth `d`.
fn eye_position(q: vec2<f32>, d: f32) -> vec3<f32> {
    return eye_position_in(q, d, g.viewport);
}

// The water's surface seen through a pixel of the viewport.
struct Surface {
    // The surface pass's colour.
    colour: vec3<f32>,
    // Linear depth.
    d: f32,
    // Share of the interpolation's weight on water texels: water where >= 1/2.
    cover: f32,
};

fn surface_texel(q: vec2<i32>) -> vec4<f32> {
    let size = vec2<i32>(g.water_viewport.xy);
    return textureLoad(surface_map, clamp(q, vec2<i32>(0), size - 1), 0);
}

// Depth-aware upsampling of the water buffers: the bilinear interpolation of the
// four nearest surface texels, over those that are water and lie within a few
// particle radii of the nearest (a texel of a surface behind, across a
// silhouette, is not mixed in).
fn surface_at(frag: vec2<f32>) -> Surface {
    let s = frag * g.water_viewport.xy * g.viewport.zw - 0.5;
    let base = vec2<i32>(floor(s));
    let f = s - floor(s);
    let t = array<vec4<f32>, 4>(
        surface_texel(base),
        surface_texel(base + vec2<i32>(1, 0)),
        surface_texel(base + vec2<i32>(0, 1)),
        surface_texel(base + vec2<i32>(1, 1)),
    );
    let bilinear = array<f32, 4>((1.0 - f.x) * (1.0 - f.y), f.x * (1.0 - f.y), (1.0 - f.x) * f.y, f.x * f.y);
    var nearest = 1e30;
    for (var k = 0; k < 4; k++) {
        if t[k].w > 0.0 {
            nearest = min(nearest, t[k].w);
        }
    }
    var out: Surface;
    out.colour = vec3<f32>(0.0);
    out.d = 0.0;
    out.cover = 0.0;
    // Three particle radii, plus the depth two texels span on a surface seen
    // 10 degrees above grazing (5.7 texel widths per texel, as the smoothing allows).
    let texel = nearest / (g.proj[1][1] * 0.5 * g.water_viewport.y);
    let range = 3.0 * g.params.x + 2.0 * 5.7 * texel;
    for (var k = 0; k < 4; k++) {
        if t[k].w > 0.0 && t[k].w < nearest + range {
            out.colour += bilinear[k] * t[k].rgb;
            out.d += bilinear[k] * t[k].w;
            out.cover += bilinear[k];
        }
    }
    if out.cover > 0.0 {
        out.colour /= out.cover;
        out.d /= out.cover;
    }
    return out;
}

// Whether the opaque scene at `pixel` lies in front of eye-space point `p`.
fn behind_scene(pixel: vec2<i32>, p: vec3<f32>) -> bool {
    let clip = g.proj * vec4<f32>(p, 1.0);
    return clip.z / clip.w > textureLoad(scene_depth, pixel, 0);
}

@fragment
fn fs_main(in: FullscreenOut) -> @location(0) vec4<f32> {
    let pixel = vec2<i32>(in.clip.xy);
    let debug = g.flags.z;
    if debug == 1u {
        let size = vec2<i32>(g.water_viewport.xy);
        let q = clamp(vec2<i32>(in.clip.xy * g.water_viewport.xy * g.viewport.zw), vec2<i32>(0), size - 1);
        let z = textureLoad(raw_depth, q, 0).r;
        return vec4<f32>(show_depth(select(0.0, 1.0 / z, z > 0.0)), 1.0);
    }
    if debug == 4u {
        var t = 4.0 * g.params.x;
        if g.flags.y != 0u {
            t = textureSampleLevel(thickness_map, linear_sampler, in.clip.xy * g.viewport.zw, 0.0).r;
        }
        // Thickness: 1 - exp(-t / (10 r)) maps a few particles to mid grey.
        return vec4<f32>(vec3<f32>(1.0 - exp(-t / (10.0 * g.params.x))), 1.0);
    }
    let surface = surface_at(in.clip.xy);
    let water = surface.cover >= 0.5 && !behind_scene(pixel, eye_position(in.clip.xy, surface.d));
    if water {
        return vec4<f32>(surface.colour, 1.0);
    }
    if debug == 2u || debug == 3u {
        return vec4<f32>(0.0, 0.0, 0.0, 1.0);
    }
    return vec4<f32>(textureLoad(scene_colour, pixel, 0).rgb, 1.0);
}

@group(2) @binding(5) var shadow_view: texture_depth_2d;

// Debug view of the shadow map: near the light is bright.
@fragment
fn fs_shadow_map(in: FullscreenOut) -> @location(0) vec4<f32> {
    let size = vec2<f32>(textureDimensions(shadow_view));
    let q = vec2<i32>(in.clip.xy * g.viewport.zw * size);
    let d = textureLoad(shadow_view, q, 0);
    // The domain spans light depths of about 0.17 to 0.83 (camera.rs's LightFrame).
    return vec4<f32>(vec3<f32>(clamp((0.85 - d) / 0.7, 0.0, 1.0)), 1.0);
}
