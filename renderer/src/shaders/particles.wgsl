// Fluid particles as sphere impostors: camera-facing triangles whose fragments
// lie on the sphere of the particle radius (one triangle around the disk rather
// than a quad of two: a CPU rasteriser's cost follows the triangles). The
// vertex shaders read the centres from a storage buffer, vertex 3 i + k being
// corner k of particle i: one draw of 3 n vertices, not n instances of 3, which
// a CPU rasteriser runs as n small draws. The spray and foam are always drawn
// here, as small bright points; the water's depth (linear view depth, nearest
// sphere), its thickness (additive) and its disks in the shadow map are drawn
// here only on the reference path (RenderOptions::rasterise_particles), which
// the splat passes (splat.wgsl, shadow_splat.wgsl) are tested against.
//
// Spray and foam (after Ihmsen et al. 2012, who classify particles by their
// number of fluid neighbours): a particle whose density (the solver's kernel sum
// over its neighbours, thesis eq. 5) is below half the rest density
// (renderer.rs, DIFFUSE_DENSITY) has fewer than about half the neighbours of a
// particle inside the water. It is not water surface: the renderer uploads it
// after the water's particles, the depth, thickness and shadow passes leave it
// out, and the diffuse pass draws it as a point: spray where it is in front of
// the water or has none behind it, foam where it lies on the surface.

struct ImpostorOut {
    @builtin(position) clip: vec4<f32>,
    // Offset in the quad, in radii: the sphere is where |uv| <= 1.
    @location(0) uv: vec2<f32>,
    // Centre in the eye space of the pass, the same at every corner (flat: a
    // CPU rasteriser then sets up no interpolation for it).
    @location(1) @interpolate(flat) centre: vec3<f32>,
};

// The equilateral triangle around the unit disk.
const CORNERS: array<vec2<f32>, 3> = array<vec2<f32>, 3>(
    vec2<f32>(-1.7320508, -1.0), vec2<f32>(1.7320508, -1.0), vec2<f32>(0.0, 2.0)
);

// The centre of the particle whose corner vertex `v` is (centres.wgsl).
fn centre(v: u32) -> vec3<f32> {
    return particle_centre(v / 3u);
}

// Drawn radius of a spray or foam point, in particle radii.
const DIFFUSE_RADIUS: f32 = 0.3;

fn impostor(position: vec3<f32>, r: f32, corner: u32, view: mat4x4<f32>, proj: mat4x4<f32>) -> ImpostorOut {
    var out: ImpostorOut;
    let uv = CORNERS[corner];
    let centre = (view * vec4<f32>(position, 1.0)).xyz;
    // The quad sits at the sphere's front so that it is not clipped by what the
    // sphere's front surface is in front of.
    let corner_pos = centre + vec3<f32>(uv * r, r);
    out.clip = proj * vec4<f32>(corner_pos, 1.0);
    out.uv = uv;
    out.centre = centre;
    return out;
}

@vertex
fn vs_camera(@builtin(vertex_index) v: u32) -> ImpostorOut {
    return impostor(centre(v), g.params.x, v % 3u, g.view, g.proj);
}

@vertex
fn vs_light(@builtin(vertex_index) v: u32) -> ImpostorOut {
    return impostor(centre(v), g.params.x, v % 3u, g.light_view, g.light_proj);
}

@vertex
fn vs_diffuse(@builtin(vertex_index) v: u32) -> ImpostorOut {
    return impostor(centre(v), DIFFUSE_RADIUS * g.params.x, v % 3u, g.view, g.proj);
}

// Point on the sphere seen through this fragment (eye space of the pass), or
// discard outside the disk.
fn sphere_point(in: ImpostorOut) -> vec3<f32> {
    let r2 = dot(in.uv, in.uv);
    if r2 > 1.0 {
        discard;
    }
    let nz = sqrt(1.0 - r2);
    return in.centre + vec3<f32>(in.uv, nz) * g.params.x;
}

// The water buffers hold inverse linear depth, 1/d (0: no water): the nearest
// sphere is the largest, which the splat pass (shaders/splat.wgsl) finds with
// `atomicMax`, and over a plane 1/d is affine in screen position, which the
// smoothing's slope-following window relies on.

struct DepthOut {
    @location(0) inverse_depth: f32,
    @builtin(frag_depth) depth: f32,
};

// The water's depth, rasterised with a depth buffer (the path that does not
// splat; the thickness then has a pass of its own). The splat pass computes
// what this and fs_thickness compute, per pixel.
@fragment
fn fs_depth(in: ImpostorOut) -> DepthOut {
    let p = sphere_point(in);
    let clip = g.proj * vec4<f32>(p, 1.0);
    var out: DepthOut;
    out.inverse_depth = -1.0 / p.z;
    out.depth = clip.z / clip.w;
    return out;
}

// Chord of the view ray through the sphere at disk offset `uv`, scaled to the
// fluid's depth (one spacing^3 per particle).
fn chord(uv: vec2<f32>) -> f32 {
    return 2.0 * g.params.x * sqrt(max(1.0 - dot(uv, uv), 0.0)) * g.fluid.x;
}

@fragment
fn fs_thickness(in: ImpostorOut) -> @location(0) vec4<f32> {
    if dot(in.uv, in.uv) > 1.0 {
        discard;
    }
    return vec4<f32>(chord(in.uv), 0.0, 0.0, 0.0);
}

// Into the shadow map each particle is a disk at its sphere's front: the
// light's depth differs from the sphere's by less than a radius, and without
// a written depth the rasteriser keeps its early depth test.
@fragment
fn fs_shadow(in: ImpostorOut) {
    if dot(in.uv, in.uv) > 1.0 {
        discard;
    }
}

// The water's smoothed inverse depth (water resolution), to tell foam from spray.
@group(2) @binding(0) var water_depth: texture_2d<f32>;

@fragment
fn fs_diffuse(in: ImpostorOut) -> @location(0) vec4<f32> {
    let r2 = dot(in.uv, in.uv);
    if r2 > 1.0 {
        discard;
    }
    let r = g.params.x;
    let d = -in.centre.z;
    let size = vec2<i32>(g.water_viewport.xy);
    let q = clamp(vec2<i32>(in.clip.xy * g.water_viewport.xy * g.viewport.zw), vec2<i32>(0), size - 1);
    let z = textureLoad(water_depth, q, 0).r;
    let surface = select(0.0, 1.0 / z, z > 0.0);
    // Under the surface by more than two radii: hidden by the water.
    if surface > 0.0 && d > surface + 2.0 * r {
        discard;
    }
    let ambient = g.light_dir.w;
    let on_surface = surface > 0.0 && d > surface - 2.0 * r;
    // Foam: a dense white on the surface; spray: a lighter, softer white.
    let opacity = select(0.75, 0.9, on_surface) * (1.0 - r2 * r2);
    let white = select(vec3<f32>(0.92, 0.95, 1.0), vec3<f32>(1.0), on_surface);
    let lit = white * g.light_colour.rgb * (ambient + (1.0 - ambient) * 0.85);
    return vec4<f32>(lit, opacity);
}
