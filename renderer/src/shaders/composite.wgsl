// The water's surface composited over the opaque scene, as the thesis's
// Algorithm 3.2: normals from the smoothed depth, the Fresnel-Schlick term
// (eq. 10) mixing refraction (the scene behind, attenuated towards the water's
// colour by Beer-Lambert over the thickness) with reflection (the sky plus Phong
// specular), shadowed where the light does not reach the surface.

@group(2) @binding(0) var scene_colour: texture_2d<f32>;
@group(2) @binding(1) var raw_depth: texture_2d<f32>;
@group(2) @binding(2) var surface_map: texture_2d<f32>;
@group(2) @binding(3) var thickness_map: texture_2d<f32>;
@group(2) @binding(4) var linear_sampler: sampler;
@group(2) @binding(6) var scene_depth: texture_depth_2d;

struct FullscreenOut {
    @builtin(position) clip: vec4<f32>,
};

@vertex
fn vs_fullscreen(@builtin(vertex_index) i: u32) -> FullscreenOut {
    var out: FullscreenOut;
    out.clip = fullscreen_position(i);
    return out;
}

// Eye-space position of pixel `q` at linear depth `d`.
fn eye_position(q: vec2<f32>, d: f32) -> vec3<f32> {
    return eye_position_in(q, d, g.viewport);
}

// The water's surface seen through a pixel of the viewport.
struct Surface {
    // Unit eye-space normal.
    n: vec3<f32>,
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
    out.n = vec3<f32>(0.0);
    out.d = 0.0;
    out.cover = 0.0;
    // Three particle radii, plus the depth two texels span on a surface seen
    // 10 degrees above grazing (5.7 texel widths per texel, as the smoothing allows).
    let texel = nearest / (g.proj[1][1] * 0.5 * g.water_viewport.y);
    let range = 3.0 * g.params.x + 2.0 * 5.7 * texel;
    for (var k = 0; k < 4; k++) {
        if t[k].w > 0.0 && t[k].w < nearest + range {
            out.n += bilinear[k] * t[k].xyz;
            out.d += bilinear[k] * t[k].w;
            out.cover += bilinear[k];
        }
    }
    if out.cover > 0.0 {
        out.n = normalize(out.n);
        out.d /= out.cover;
    }
    return out;
}

// Whether the opaque scene at `pixel` lies in front of eye-space point `p`.
fn behind_scene(pixel: vec2<i32>, p: vec3<f32>) -> bool {
    let clip = g.proj * vec4<f32>(p, 1.0);
    return clip.z / clip.w > textureLoad(scene_depth, pixel, 0);
}

fn show_depth(d: f32) -> vec3<f32> {
    if d <= 0.0 {
        return vec3<f32>(0.0);
    }
    let far = g.params.x * 4000.0;
    return vec3<f32>(1.0 - clamp(d / far, 0.0, 1.0));
}

@fragment
fn fs_main(in: FullscreenOut) -> @location(0) vec4<f32> {
    let pixel = vec2<i32>(in.clip.xy);
    let uv = in.clip.xy * g.viewport.zw;
    let behind_here = textureLoad(scene_colour, pixel, 0).rgb;
    let surface = surface_at(in.clip.xy);
    let water = surface.cover >= 0.5 && !behind_scene(pixel, eye_position(in.clip.xy, surface.d));
    let debug = g.flags.z;
    if debug == 1u {
        let size = vec2<i32>(g.water_viewport.xy);
        let q = clamp(vec2<i32>(in.clip.xy * g.water_viewport.xy * g.viewport.zw), vec2<i32>(0), size - 1);
        let z = textureLoad(raw_depth, q, 0).r;
        return vec4<f32>(show_depth(select(0.0, 1.0 / z, z > 0.0)), 1.0);
    }
    if debug == 2u {
        return vec4<f32>(show_depth(select(0.0, surface.d, water)), 1.0);
    }
    if !water && debug != 4u {
        if debug == 3u {
            return vec4<f32>(0.0, 0.0, 0.0, 1.0);
        }
        return vec4<f32>(behind_here, 1.0);
    }
    var t = 4.0 * g.params.x;
    if g.flags.y != 0u {
        t = textureSampleLevel(thickness_map, linear_sampler, uv, 0.0).r;
    }
    if debug == 4u {
        // Thickness: 1 - exp(-t / (10 r)) maps a few particles to mid grey.
        return vec4<f32>(vec3<f32>(1.0 - exp(-t / (10.0 * g.params.x))), 1.0);
    }
    let p = eye_position(in.clip.xy, surface.d);
    let n_eye = surface.n;
    if debug == 3u {
        return vec4<f32>(n_eye * 0.5 + 0.5, 1.0);
    }
    let n = normalize((g.inv_view * vec4<f32>(n_eye, 0.0)).xyz);
    let world = (g.inv_view * vec4<f32>(p, 1.0)).xyz;
    let v = normalize(g.eye.xyz - world);
    let l = -g.light_dir.xyz;
    let visibility = light_visibility(world + n * g.params.x);

    // Refraction: the scene behind, displaced along the normal, attenuated
    // towards the water colour by Beer-Lambert, T = exp(-absorption * thickness).
    let offset = n_eye.xy * vec2<f32>(1.0, -1.0) * min(t, 0.3) * 0.08;
    let behind = textureSampleLevel(scene_colour, linear_sampler, uv + offset, 0.0).rgb;
    let transmitted = exp(-g.absorption.rgb * t);
    let ambient = g.light_dir.w;
    let water_lit = g.water_colour.rgb * g.light_colour.rgb
        * (ambient + (1.0 - ambient) * max(dot(n, l), 0.0) * visibility);
    let refraction = mix(water_lit, behind, transmitted);

    // Reflection: the sky along the mirrored view ray, plus Phong specular.
    let r = reflect(-v, n);
    let specular = pow(max(dot(r, l), 0.0), g.absorption.w) * visibility;
    let reflection = sky(r);

    // Fresnel-Schlick (thesis eq. 10).
    let f0 = g.water_colour.w;
    let fresnel = f0 + (1.0 - f0) * pow(1.0 - max(dot(n, v), 0.0), 5.0);
    let colour = mix(refraction, reflection, fresnel) + specular * g.light_colour.rgb;
    return vec4<f32>(colour, 1.0);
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
