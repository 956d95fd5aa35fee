// The particles' centres, x y z each: the water's particles first, then the
// spray and foam (renderer.rs sorts them as it uploads them). Read by the
// impostor triangles (particles.wgsl) and the splat passes (splat.wgsl,
// shadow_splat.wgsl).

@group(1) @binding(0) var<storage, read> centres: array<f32>;

fn particle_centre(i: u32) -> vec3<f32> {
    return vec3<f32>(centres[3u * i], centres[3u * i + 1u], centres[3u * i + 2u]);
}
