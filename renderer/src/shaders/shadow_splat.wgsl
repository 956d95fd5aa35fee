// The water's particles splatted into the shadow map by a compute pass, as
// shaders/splat.wgsl splats them into the water buffers (the reasons are
// there): each particle is the disk at its sphere's front, facing the light,
// that particles.wgsl's fs_shadow rasterises. The light's projection is
// orthographic, so the disk has one depth.
//
// The buffer holds 1 - depth (0: nothing, the far plane), nearest by
// `atomicMax` on its bits; a full-screen pass then writes it into the shadow
// map's depth, tested against the solids drawn there.

// Per shadow map texel, row by row.
@group(2) @binding(0) var<storage, read_write> shadow_bits: array<atomic<u32>>;

@compute @workgroup_size(64)
fn cs_shadow(@builtin(global_invocation_id) id: vec3<u32>) {
    let i = id.x;
    if i >= g.flags.w {
        return;
    }
    let r = g.params.x;
    let c = (g.light_view * vec4<f32>(particle_centre(i), 1.0)).xyz;
    let clip = g.light_proj * vec4<f32>(c.xy, c.z + r, 1.0);
    let depth = clip.z / clip.w;
    if depth < 0.0 || depth > 1.0 {
        return;
    }
    let size = g.params.w;
    // Texel coordinates of the centre, and of a radius (orthographic: the same
    // everywhere).
    let centre = vec2<f32>(clip.x * 0.5 + 0.5, 0.5 - clip.y * 0.5) * size;
    let radius = vec2<f32>(g.light_proj[0][0], g.light_proj[1][1]) * 0.5 * size * r;
    let first = vec2<i32>(clamp(ceil(centre - radius - 0.5), vec2<f32>(0.0), vec2<f32>(size)));
    let last = vec2<i32>(clamp(floor(centre + radius - 0.5), vec2<f32>(-1.0), vec2<f32>(size - 1.0)));
    let bits = bitcast<u32>(1.0 - depth);
    let width = i32(size);
    for (var y = first.y; y <= last.y; y++) {
        let v = (f32(y) + 0.5 - centre.y) / radius.y;
        for (var x = first.x; x <= last.x; x++) {
            let u = (f32(x) + 0.5 - centre.x) / radius.x;
            if u * u + v * v <= 1.0 {
                atomicMax(&shadow_bits[y * width + x], bits);
            }
        }
    }
}

// The splatted depths into the shadow map (drawn with the depth test, after
// the solids); texels no particle covers are left as they are.
@fragment
fn fs_merge(in: FullscreenOut) -> @builtin(frag_depth) f32 {
    let q = vec2<i32>(in.clip.xy);
    let bits = atomicLoad(&shadow_bits[q.y * i32(g.params.w) + q.x]);
    if bits == 0u {
        discard;
    }
    return 1.0 - bitcast<f32>(bits);
}
