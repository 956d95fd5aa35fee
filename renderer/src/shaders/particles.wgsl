// Fluid particles as sphere impostors: camera-facing quads whose fragments lie
// on the sphere of the particle radius. Three uses: the water's depth (linear
// view depth, nearest sphere), its thickness (additive), and the shadow map.

struct ImpostorOut {
    @builtin(position) clip: vec4<f32>,
    // Offset in the quad, in radii: the sphere is where |uv| <= 1.
    @location(0) uv: vec2<f32>,
    // Centre in the eye space of the pass.
    @location(1) centre: vec3<f32>,
};

const CORNERS: array<vec2<f32>, 6> = array<vec2<f32>, 6>(
    vec2<f32>(-1.0, -1.0), vec2<f32>(1.0, -1.0), vec2<f32>(1.0, 1.0),
    vec2<f32>(-1.0, -1.0), vec2<f32>(1.0, 1.0), vec2<f32>(-1.0, 1.0)
);

fn impostor(position: vec3<f32>, corner: u32, view: mat4x4<f32>, proj: mat4x4<f32>) -> ImpostorOut {
    var out: ImpostorOut;
    let r = g.params.x;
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
fn vs_camera(@location(0) position: vec3<f32>, @builtin(vertex_index) i: u32) -> ImpostorOut {
    return impostor(position, i, g.view, g.proj);
}

@vertex
fn vs_light(@location(0) position: vec3<f32>, @builtin(vertex_index) i: u32) -> ImpostorOut {
    return impostor(position, i, g.light_view, g.light_proj);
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

struct DepthOut {
    @location(0) linear_depth: f32,
    @builtin(frag_depth) depth: f32,
};

@fragment
fn fs_depth(in: ImpostorOut) -> DepthOut {
    let p = sphere_point(in);
    let clip = g.proj * vec4<f32>(p, 1.0);
    var out: DepthOut;
    out.linear_depth = -p.z;
    out.depth = clip.z / clip.w;
    return out;
}

@fragment
fn fs_thickness(in: ImpostorOut) -> @location(0) vec4<f32> {
    let r2 = dot(in.uv, in.uv);
    if r2 > 1.0 {
        discard;
    }
    // Length of the view ray's chord through the sphere.
    return vec4<f32>(2.0 * g.params.x * sqrt(1.0 - r2) * g.fluid.x, 0.0, 0.0, 0.0);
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
