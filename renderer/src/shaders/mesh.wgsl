// Opaque solids (floor, tank, obstacles, bodies): Phong lighting (thesis eqs. 2-4)
// with percentage-closer soft shadows; and the same meshes into the shadow map.

struct VertexIn {
    @location(0) position: vec3<f32>,
    @location(1) normal: vec3<f32>,
    @location(2) colour: vec3<f32>,
    @location(3) checker: f32,
};

struct VertexOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) world: vec3<f32>,
    @location(1) normal: vec3<f32>,
    @location(2) colour: vec3<f32>,
    @location(3) checker: f32,
};

@vertex
fn vs_main(v: VertexIn) -> VertexOut {
    var out: VertexOut;
    out.clip = g.proj * g.view * vec4<f32>(v.position, 1.0);
    out.world = v.position;
    out.normal = v.normal;
    out.colour = v.colour;
    out.checker = v.checker;
    return out;
}

@vertex
fn vs_shadow(v: VertexIn) -> @builtin(position) vec4<f32> {
    return g.light_proj * g.light_view * vec4<f32>(v.position, 1.0);
}

// A checkerboard in the plane the surface mostly lies in.
fn checker_factor(p: vec3<f32>, n: vec3<f32>, size: f32) -> f32 {
    if size <= 0.0 {
        return 1.0;
    }
    let a = abs(n);
    var uv = p.xz;
    if a.x > a.y && a.x > a.z {
        uv = p.yz;
    } else if a.z > a.y {
        uv = p.xy;
    }
    let c = floor(uv / size);
    let odd = (i32(c.x) + i32(c.y)) & 1;
    return select(1.0, 0.72, odd == 1);
}

@fragment
fn fs_main(in: VertexOut) -> @location(0) vec4<f32> {
    let n = normalize(in.normal);
    let l = -g.light_dir.xyz;
    let v = normalize(g.eye.xyz - in.world);
    let albedo = in.colour * checker_factor(in.world, n, in.checker);
    let visibility = light_visibility(in.world + n * g.params.x * 0.5);
    // Phong: ambient + diffuse (Lambert) + specular (thesis eqs. 2-4).
    let ambient = g.light_dir.w;
    let diffuse = max(dot(n, l), 0.0);
    let r = reflect(-l, n);
    let specular = pow(max(dot(r, v), 0.0), 32.0) * 0.2;
    let lit = albedo * (ambient + (1.0 - ambient) * diffuse * visibility) + specular * visibility;
    return vec4<f32>(lit * g.light_colour.rgb, 1.0);
}

// The sky behind everything, drawn after the solids on the far plane: the depth
// test leaves it only the pixels they do not cover.
struct SkyOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) ndc: vec2<f32>,
};

@vertex
fn vs_sky(@builtin(vertex_index) i: u32) -> SkyOut {
    var out: SkyOut;
    out.clip = vec4<f32>(fullscreen_position(i).xy, 1.0, 1.0);
    out.ndc = out.clip.xy;
    return out;
}

@fragment
fn fs_sky(in: SkyOut) -> @location(0) vec4<f32> {
    let view_dir = g.inv_proj * vec4<f32>(in.ndc, 1.0, 1.0);
    let world_dir = (g.inv_view * vec4<f32>(view_dir.xyz / view_dir.w, 0.0)).xyz;
    return vec4<f32>(sky(normalize(world_dir)), 1.0);
}
