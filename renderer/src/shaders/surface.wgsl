// The water's surface shaded at the water buffers' resolution, as the thesis's
// Algorithm 3.2: normals from the smoothed (inverse) depth, the Fresnel-Schlick
// term (eq. 10) mixing refraction (the scene behind, attenuated towards the
// water's colour by Beer-Lambert over the thickness) with reflection (the sky
// plus Phong specular), shadowed where the light does not reach the surface.
// One texel each of colour and linear depth, for the composite to interpolate
// to the viewport's resolution.

@group(2) @binding(0) var smooth_depth: texture_2d<f32>;
@group(2) @binding(1) var thickness_map: texture_2d<f32>;
@group(2) @binding(2) var scene_colour: texture_2d<f32>;
@group(2) @binding(3) var linear_sampler: sampler;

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

// The water's colour at eye-space point `p` with eye-space normal `n_eye`,
// seen through texel `pixel` (at `uv` in the viewport).
fn shade(pixel: vec2<i32>, uv: vec2<f32>, p: vec3<f32>, n_eye: vec3<f32>) -> vec3<f32> {
    var t = 4.0 * g.params.x;
    if g.flags.y != 0u {
        t = textureLoad(thickness_map, pixel, 0).r;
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
    return mix(refraction, reflection, fresnel) + specular * g.light_colour.rgb;
}

// rgb: the water's colour (or the normals or depth view); a: linear depth (0:
// no water).
@fragment
fn fs_surface(in: FullscreenOut) -> @location(0) vec4<f32> {
    let pixel = vec2<i32>(in.clip.xy);
    let d = depth_at(pixel);
    if d <= 0.0 {
        return vec4<f32>(0.0);
    }
    let p = eye_at(in.clip.xy, d);
    let n_eye = eye_normal(pixel, p);
    let debug = g.flags.z;
    if debug == 2u {
        return vec4<f32>(show_depth(d), d);
    }
    if debug == 3u {
        return vec4<f32>(n_eye * 0.5 + 0.5, d);
    }
    let uv = in.clip.xy * g.water_viewport.zw;
    return vec4<f32>(shade(pixel, uv, p, n_eye), d);
}
