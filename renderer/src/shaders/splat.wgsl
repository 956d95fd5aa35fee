// The water's particles splatted by a compute pass: the same spheres the
// impostor triangles of shaders/particles.wgsl draw, written into two storage
// buffers at the water buffers' resolution by one invocation per particle,
// which loops over the pixels its sphere covers. A CPU rasteriser sets up and
// bins every triangle and shades it in blocks of 4x4 pixels; a particle covers
// a few pixels, so that overhead, not the pixels, was the pass's cost. Compute
// rasterisation of points after Schuetz, Kerbl & Wimmer 2021 ("Rendering point
// clouds with compute shaders and vertex order optimization").
//
// - Depth: the nearest sphere's inverse linear depth, 1/d, with `atomicMax` on
//   its bits (a positive float's bits order as the float does; 0 is no water).
// - Thickness: the summed chords in fixed point (THICKNESS_UNITS per metre),
//   with `atomicAdd`: integer sums do not depend on the order of the adds.
//
// A pixel is covered where its centre's view ray meets the impostor's disk (the
// plane through the sphere's front, facing the camera, as in particles.wgsl):
// the coverage and values a rasteriser computes there.

// Per water pixel, row by row at the water buffers' width.
@group(2) @binding(0) var<storage, read_write> depth_bits: array<atomic<u32>>;
@group(2) @binding(1) var<storage, read_write> thickness_fixed: array<atomic<u32>>;

// Fixed-point units of the thickness per metre: 1 um resolution, and 4 km of
// water before a pixel's sum overflows.
const THICKNESS_UNITS: f32 = 1048576.0;

@compute @workgroup_size(64)
fn cs_water(@builtin(global_invocation_id) id: vec3<u32>) {
    // flags.w: the number of water particles (the spray and foam follow them).
    let i = id.x;
    if i >= g.flags.w {
        return;
    }
    let r = g.params.x;
    let c = (g.view * vec4<f32>(particle_centre(i), 1.0)).xyz;
    // The impostor's plane, at the sphere's front; nothing behind the eye.
    let front = -(c.z + r);
    if front <= 1e-4 {
        return;
    }
    let size = g.water_viewport.xy;
    // Eye-space x, y on the plane per pixel, and the pixel of eye-space x, y.
    let per_pixel = vec2<f32>(2.0 * front / (g.proj[0][0] * size.x), -2.0 * front / (g.proj[1][1] * size.y));
    let origin = vec2<f32>(-front / g.proj[0][0], front / g.proj[1][1]);
    let lo = (c.xy - vec2<f32>(r, -r) - origin) / per_pixel - 0.5;
    let hi = (c.xy + vec2<f32>(r, -r) - origin) / per_pixel - 0.5;
    let first = vec2<i32>(clamp(ceil(lo), vec2<f32>(0.0), size));
    let last = vec2<i32>(clamp(floor(hi), vec2<f32>(-1.0), size - 1.0));
    let width = i32(size.x);
    let scale = 2.0 * r * g.fluid.x * THICKNESS_UNITS;
    for (var y = first.y; y <= last.y; y++) {
        let v = (origin.y + (f32(y) + 0.5) * per_pixel.y - c.y) / r;
        for (var x = first.x; x <= last.x; x++) {
            let u = (origin.x + (f32(x) + 0.5) * per_pixel.x - c.x) / r;
            let r2 = u * u + v * v;
            if r2 > 1.0 {
                continue;
            }
            let nz = sqrt(1.0 - r2);
            let k = y * width + x;
            atomicMax(&depth_bits[k], bitcast<u32>(-1.0 / (c.z + nz * r)));
            if g.flags.y != 0u {
                atomicAdd(&thickness_fixed[k], u32(nz * scale + 0.5));
            }
        }
    }
}

// The splatted buffers into the water's depth and thickness textures, which
// the smoothing, surface and composite passes read.
struct ResolveOut {
    @location(0) inverse_depth: f32,
    @location(1) thickness: vec4<f32>,
};

fn splat_index(frag: vec4<f32>) -> i32 {
    let q = vec2<i32>(frag.xy);
    return q.y * i32(g.water_viewport.x) + q.x;
}

@fragment
fn fs_resolve(in: FullscreenOut) -> ResolveOut {
    let k = splat_index(in.clip);
    var out: ResolveOut;
    out.inverse_depth = bitcast<f32>(atomicLoad(&depth_bits[k]));
    out.thickness = vec4<f32>(f32(atomicLoad(&thickness_fixed[k])) / THICKNESS_UNITS, 0.0, 0.0, 0.0);
    return out;
}

@fragment
fn fs_resolve_depth(in: FullscreenOut) -> @location(0) f32 {
    return bitcast<f32>(atomicLoad(&depth_bits[splat_index(in.clip)]));
}
