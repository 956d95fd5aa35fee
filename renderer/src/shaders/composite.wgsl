// The water's surface composited over the opaque scene, as the thesis's
// Algorithm 3.2: normals from the smoothed depth, the Fresnel-Schlick term
// (eq. 10) mixing refraction (the scene behind, attenuated towards the water's
// colour by Beer-Lambert over the thickness) with reflection (the sky plus Phong
// specular), shadowed where the light does not reach the surface.

@group(2) @binding(0) var scene_colour: texture_2d<f32>;
@group(2) @binding(1) var raw_depth: texture_2d<f32>;
@group(2) @binding(2) var smooth_depth: texture_2d<f32>;
@group(2) @binding(3) var thickness_map: texture_2d<f32>;
@group(2) @binding(4) var linear_sampler: sampler;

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
    let ndc = vec2<f32>(q.x * g.viewport.z * 2.0 - 1.0, 1.0 - q.y * g.viewport.w * 2.0);
    return vec3<f32>(ndc.x / g.proj[0][0] * d, ndc.y / g.proj[1][1] * d, -d);
}

fn depth_at(q: vec2<i32>) -> f32 {
    let size = vec2<i32>(g.viewport.xy);
    return textureLoad(smooth_depth, clamp(q, vec2<i32>(0), size - 1), 0).r;
}

// Normal from the smoothed depth: on each axis the one-sided difference with the
// smaller depth step, so that silhouettes do not bend the normal.
fn eye_normal(pixel: vec2<i32>, p: vec3<f32>) -> vec3<f32> {
    let c = vec2<f32>(pixel) + 0.5;
    var dx = vec3<f32>(0.0);
    var dy = vec3<f32>(0.0);
    let xr = depth_at(pixel + vec2<i32>(1, 0));
    let xl = depth_at(pixel - vec2<i32>(1, 0));
    let yd = depth_at(pixel + vec2<i32>(0, 1));
    let yu = depth_at(pixel - vec2<i32>(0, 1));
    let pr = eye_position(c + vec2<f32>(1.0, 0.0), xr) - p;
    let pl = p - eye_position(c - vec2<f32>(1.0, 0.0), xl);
    let pd = eye_position(c + vec2<f32>(0.0, 1.0), yd) - p;
    let pu = p - eye_position(c - vec2<f32>(0.0, 1.0), yu);
    dx = select(pl, pr, xl <= 0.0 || (xr > 0.0 && abs(pr.z) < abs(pl.z)));
    dy = select(pu, pd, yu <= 0.0 || (yd > 0.0 && abs(pd.z) < abs(pu.z)));
    // Screen y grows downwards, so dx x dy points away from the camera.
    var n = normalize(cross(dy, dx));
    if n.z < 0.0 {
        n = -n;
    }
    return n;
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
    let d = textureLoad(smooth_depth, pixel, 0).r;
    let behind_here = textureLoad(scene_colour, pixel, 0).rgb;
    var t = 4.0 * g.params.x;
    if g.flags.y != 0u {
        t = textureLoad(thickness_map, pixel, 0).r;
    }
    let debug = g.flags.z;
    if debug == 1u {
        return vec4<f32>(show_depth(textureLoad(raw_depth, pixel, 0).r), 1.0);
    }
    if debug == 2u {
        return vec4<f32>(show_depth(d), 1.0);
    }
    if debug == 4u {
        // Thickness: 1 - exp(-t / (10 r)) maps a few particles to mid grey.
        return vec4<f32>(vec3<f32>(1.0 - exp(-t / (10.0 * g.params.x))), 1.0);
    }
    if d <= 0.0 {
        if debug == 3u {
            return vec4<f32>(0.0, 0.0, 0.0, 1.0);
        }
        return vec4<f32>(behind_here, 1.0);
    }
    let p = eye_position(in.clip.xy, d);
    let n_eye = eye_normal(pixel, p);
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
