// Shadow lookup with percentage-closer filtering over a disk of taps.

@group(1) @binding(0) var shadow_map: texture_depth_2d;
@group(1) @binding(1) var shadow_sampler: sampler_comparison;

// Four taps on a rotated square, each a bilinear comparison of four texels:
// sixteen texels in all, a disk of `radius` about the point.
const TAPS: array<vec2<f32>, 4> = array<vec2<f32>, 4>(
    vec2<f32>(-0.7, -0.3), vec2<f32>(0.3, -0.7), vec2<f32>(0.7, 0.3), vec2<f32>(-0.3, 0.7)
);

// Fraction of the light reaching world point `p` (1: lit, 0: in shadow).
fn light_visibility(p: vec3<f32>) -> f32 {
    if g.flags.x == 0u {
        return 1.0;
    }
    let clip = g.light_proj * g.light_view * vec4<f32>(p, 1.0);
    let ndc = clip.xyz / clip.w;
    let uv = vec2<f32>(ndc.x * 0.5 + 0.5, 0.5 - ndc.y * 0.5);
    if any(uv < vec2<f32>(0.0)) || any(uv > vec2<f32>(1.0)) || ndc.z > 1.0 {
        return 1.0;
    }
    let texel = 1.0 / g.params.w;
    let radius = g.params.z * texel;
    // Bias against self-shadowing, a little over a texel's depth.
    let depth = ndc.z - 0.0015;
    var lit = 0.0;
    for (var i = 0; i < 4; i++) {
        lit += textureSampleCompareLevel(shadow_map, shadow_sampler, uv + TAPS[i] * radius, depth);
    }
    return lit / 4.0;
}
