//! The render pipelines of the passes and the bind group layouts they share.

use crate::geometry::Vertex;

pub const COLOUR_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba8UnormSrgb;
pub const DEPTH_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Depth32Float;
pub const LINEAR_DEPTH_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::R32Float;
pub const THICKNESS_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::R16Float;
/// The surface pass's output: eye-space normal and linear depth.
pub const SURFACE_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba32Float;

const GLOBALS: &str = include_str!("shaders/globals.wgsl");
const SHADOW_LOOKUP: &str = include_str!("shaders/shadow_lookup.wgsl");
const MESH: &str = include_str!("shaders/mesh.wgsl");
const PARTICLES: &str = include_str!("shaders/particles.wgsl");
const SMOOTH: &str = include_str!("shaders/smooth.wgsl");
const SURFACE: &str = include_str!("shaders/surface.wgsl");
const COMPOSITE: &str = include_str!("shaders/composite.wgsl");
const CENTRES: &str = include_str!("shaders/centres.wgsl");
const SPLAT: &str = include_str!("shaders/splat.wgsl");
const SHADOW_SPLAT: &str = include_str!("shaders/shadow_splat.wgsl");

pub struct Layouts {
    pub globals: wgpu::BindGroupLayout,
    pub shadow_read: wgpu::BindGroupLayout,
    pub smooth_input: wgpu::BindGroupLayout,
    pub composite_inputs: wgpu::BindGroupLayout,
    pub surface_inputs: wgpu::BindGroupLayout,
    /// The particles' centres, read by the vertex shaders (shaders/particles.wgsl)
    /// and the splat pass (shaders/splat.wgsl).
    pub particles: wgpu::BindGroupLayout,
    /// The splat pass's depth and thickness buffers.
    pub splat: wgpu::BindGroupLayout,
    /// The shadow splat pass's buffer.
    pub shadow_splat: wgpu::BindGroupLayout,
}

fn texture_entry(binding: u32, sample_type: wgpu::TextureSampleType) -> wgpu::BindGroupLayoutEntry {
    wgpu::BindGroupLayoutEntry {
        binding,
        visibility: wgpu::ShaderStages::FRAGMENT,
        ty: wgpu::BindingType::Texture {
            sample_type,
            view_dimension: wgpu::TextureViewDimension::D2,
            multisampled: false,
        },
        count: None,
    }
}

fn sampler_entry(binding: u32, ty: wgpu::SamplerBindingType) -> wgpu::BindGroupLayoutEntry {
    wgpu::BindGroupLayoutEntry {
        binding,
        visibility: wgpu::ShaderStages::FRAGMENT,
        ty: wgpu::BindingType::Sampler(ty),
        count: None,
    }
}

/// A storage buffer the splat pass writes and the resolve pass reads.
fn splat_entry(binding: u32) -> wgpu::BindGroupLayoutEntry {
    wgpu::BindGroupLayoutEntry {
        binding,
        visibility: wgpu::ShaderStages::COMPUTE | wgpu::ShaderStages::FRAGMENT,
        ty: wgpu::BindingType::Buffer {
            ty: wgpu::BufferBindingType::Storage { read_only: false },
            has_dynamic_offset: false,
            min_binding_size: None,
        },
        count: None,
    }
}

const UNFILTERED: wgpu::TextureSampleType = wgpu::TextureSampleType::Float { filterable: false };

impl Layouts {
    pub fn new(device: &wgpu::Device) -> Self {
        let layout = |label, entries: &[wgpu::BindGroupLayoutEntry]| {
            device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
                label: Some(label),
                entries,
            })
        };
        Self {
            globals: layout(
                "globals",
                &[wgpu::BindGroupLayoutEntry {
                    binding: 0,
                    visibility: wgpu::ShaderStages::VERTEX
                        | wgpu::ShaderStages::FRAGMENT
                        | wgpu::ShaderStages::COMPUTE,
                    ty: wgpu::BindingType::Buffer {
                        ty: wgpu::BufferBindingType::Uniform,
                        has_dynamic_offset: false,
                        min_binding_size: None,
                    },
                    count: None,
                }],
            ),
            shadow_read: layout(
                "shadow read",
                &[
                    texture_entry(0, wgpu::TextureSampleType::Depth),
                    sampler_entry(1, wgpu::SamplerBindingType::Comparison),
                ],
            ),
            smooth_input: layout("smooth input", &[texture_entry(0, UNFILTERED)]),
            particles: layout(
                "particles",
                &[wgpu::BindGroupLayoutEntry {
                    binding: 0,
                    visibility: wgpu::ShaderStages::VERTEX | wgpu::ShaderStages::COMPUTE,
                    ty: wgpu::BindingType::Buffer {
                        ty: wgpu::BufferBindingType::Storage { read_only: true },
                        has_dynamic_offset: false,
                        min_binding_size: None,
                    },
                    count: None,
                }],
            ),
            splat: layout("splat", &[splat_entry(0), splat_entry(1)]),
            shadow_splat: layout("shadow splat", &[splat_entry(0)]),
            surface_inputs: layout(
                "surface inputs",
                &[
                    texture_entry(0, UNFILTERED),
                    texture_entry(1, UNFILTERED),
                    texture_entry(2, wgpu::TextureSampleType::Float { filterable: true }),
                    sampler_entry(3, wgpu::SamplerBindingType::Filtering),
                ],
            ),
            composite_inputs: layout(
                "composite inputs",
                &[
                    texture_entry(0, wgpu::TextureSampleType::Float { filterable: true }),
                    texture_entry(1, UNFILTERED),
                    texture_entry(2, UNFILTERED),
                    texture_entry(3, wgpu::TextureSampleType::Float { filterable: true }),
                    sampler_entry(4, wgpu::SamplerBindingType::Filtering),
                    texture_entry(5, wgpu::TextureSampleType::Depth),
                    texture_entry(6, wgpu::TextureSampleType::Depth),
                ],
            ),
        }
    }
}

/// Every pipeline; those of passes a scene does not ask for are `None`.
pub struct Pipelines {
    pub shadow_mesh: Option<wgpu::RenderPipeline>,
    /// The particles rasterised into the shadow map (where they are not splatted).
    pub shadow_particles: Option<wgpu::RenderPipeline>,
    /// The shadow splat pass and the pass that writes it into the shadow map.
    pub shadow_splat: Option<(wgpu::ComputePipeline, wgpu::RenderPipeline)>,
    pub sky: wgpu::RenderPipeline,
    pub mesh: wgpu::RenderPipeline,
    pub thickness: Option<wgpu::RenderPipeline>,
    /// The raster water depth (where the water is not splatted).
    pub fluid_depth: Option<wgpu::RenderPipeline>,
    /// The splat pass and the pass that resolves its buffers into textures.
    pub splat_water: Option<(wgpu::ComputePipeline, wgpu::RenderPipeline)>,
    pub smooth_horizontal: Option<wgpu::RenderPipeline>,
    pub smooth_vertical: Option<wgpu::RenderPipeline>,
    pub surface: wgpu::RenderPipeline,
    pub composite: wgpu::RenderPipeline,
    pub diffuse: wgpu::RenderPipeline,
    pub shadow_map_view: wgpu::RenderPipeline,
}

struct Builder<'a> {
    device: &'a wgpu::Device,
}

struct Spec<'a> {
    label: &'a str,
    layout: &'a wgpu::PipelineLayout,
    module: &'a wgpu::ShaderModule,
    vs: &'a str,
    fs: Option<&'a str>,
    buffers: &'a [Option<wgpu::VertexBufferLayout<'a>>],
    targets: &'a [Option<wgpu::ColorTargetState>],
    depth: Option<wgpu::DepthStencilState>,
    cull: Option<wgpu::Face>,
}

fn depth_state(write: bool, compare: wgpu::CompareFunction, bias: bool) -> wgpu::DepthStencilState {
    wgpu::DepthStencilState {
        format: DEPTH_FORMAT,
        depth_write_enabled: Some(write),
        depth_compare: Some(compare),
        stencil: Default::default(),
        bias: if bias {
            wgpu::DepthBiasState {
                constant: 2,
                slope_scale: 2.0,
                clamp: 0.0,
            }
        } else {
            Default::default()
        },
    }
}

fn target(
    format: wgpu::TextureFormat,
    blend: Option<wgpu::BlendState>,
) -> Option<wgpu::ColorTargetState> {
    Some(wgpu::ColorTargetState {
        format,
        blend,
        write_mask: wgpu::ColorWrites::ALL,
    })
}

impl Builder<'_> {
    fn module(&self, label: &str, parts: &[&str]) -> wgpu::ShaderModule {
        self.device
            .create_shader_module(wgpu::ShaderModuleDescriptor {
                label: Some(label),
                source: wgpu::ShaderSource::Wgsl(parts.concat().into()),
            })
    }

    fn layout(&self, groups: &[&wgpu::BindGroupLayout]) -> wgpu::PipelineLayout {
        let groups: Vec<Option<&wgpu::BindGroupLayout>> = groups.iter().map(|g| Some(*g)).collect();
        self.device
            .create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
                label: None,
                bind_group_layouts: &groups,
                immediate_size: 0,
            })
    }

    fn build(&self, s: Spec<'_>) -> wgpu::RenderPipeline {
        self.device
            .create_render_pipeline(&wgpu::RenderPipelineDescriptor {
                label: Some(s.label),
                layout: Some(s.layout),
                vertex: wgpu::VertexState {
                    module: s.module,
                    entry_point: Some(s.vs),
                    compilation_options: Default::default(),
                    buffers: s.buffers,
                },
                primitive: wgpu::PrimitiveState {
                    cull_mode: s.cull,
                    ..Default::default()
                },
                depth_stencil: s.depth,
                multisample: Default::default(),
                fragment: s.fs.map(|fs| wgpu::FragmentState {
                    module: s.module,
                    entry_point: Some(fs),
                    compilation_options: Default::default(),
                    targets: s.targets,
                }),
                multiview_mask: None,
                cache: None,
            })
    }
}

/// The passes a scene asks for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Enabled {
    pub shadows: bool,
    pub thickness: bool,
    pub smoothing: bool,
    /// Compute passes splat the particles into the water's depth and thickness
    /// (shaders/splat.wgsl) and into the shadow map (shaders/shadow_splat.wgsl);
    /// otherwise they are rasterised as impostor triangles, the water in two
    /// passes, a depth buffer finding the nearest sphere.
    pub splat: bool,
}

impl Pipelines {
    pub fn new(
        device: &wgpu::Device,
        layouts: &Layouts,
        output_format: wgpu::TextureFormat,
        enabled: Enabled,
    ) -> Self {
        let b = Builder { device };
        let mesh_module = b.module("mesh", &[GLOBALS, SHADOW_LOOKUP, MESH]);
        let particle_module = b.module("particles", &[GLOBALS, CENTRES, PARTICLES]);
        let composite_module = b.module("composite", &[GLOBALS, COMPOSITE]);
        let only_globals = b.layout(&[&layouts.globals]);
        let particle_layout = b.layout(&[&layouts.globals, &layouts.particles]);
        let lit = b.layout(&[&layouts.globals, &layouts.shadow_read]);
        let composite_layout = b.layout(&[
            &layouts.globals,
            &layouts.shadow_read,
            &layouts.composite_inputs,
        ]);
        let mesh_buffers = [Some(Vertex::LAYOUT)];
        let colour = [target(COLOUR_FORMAT, None)];
        let linear_depth = [target(LINEAR_DEPTH_FORMAT, None)];
        let cull = Some(wgpu::Face::Back);

        let shadow_mesh = enabled.shadows.then(|| {
            b.build(Spec {
                label: "shadow: solids",
                layout: &only_globals,
                module: &mesh_module,
                vs: "vs_shadow",
                fs: None,
                buffers: &mesh_buffers,
                targets: &[],
                depth: Some(depth_state(true, wgpu::CompareFunction::Less, true)),
                cull,
            })
        });
        let compute = |label, module: &wgpu::ShaderModule, entry, layout: &wgpu::PipelineLayout| {
            device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
                label: Some(label),
                layout: Some(layout),
                module,
                entry_point: Some(entry),
                compilation_options: Default::default(),
                cache: None,
            })
        };
        let shadow_splat = (enabled.shadows && enabled.splat).then(|| {
            let module = b.module("shadow splat", &[GLOBALS, CENTRES, SHADOW_SPLAT]);
            let layout = b.layout(&[&layouts.globals, &layouts.particles, &layouts.shadow_splat]);
            let merge = b.build(Spec {
                label: "shadow splat: merge",
                layout: &layout,
                module: &module,
                vs: "vs_fullscreen",
                fs: Some("fs_merge"),
                buffers: &[],
                targets: &[],
                depth: Some(depth_state(true, wgpu::CompareFunction::Less, false)),
                cull: None,
            });
            (
                compute("shadow splat", &module, "cs_shadow", &layout),
                merge,
            )
        });
        let shadow_particles = (enabled.shadows && !enabled.splat).then(|| {
            b.build(Spec {
                label: "shadow: particles",
                layout: &particle_layout,
                module: &particle_module,
                vs: "vs_light",
                fs: Some("fs_shadow"),
                buffers: &[],
                targets: &[],
                depth: Some(depth_state(true, wgpu::CompareFunction::Less, false)),
                cull: None,
            })
        });
        let sky = b.build(Spec {
            label: "sky",
            layout: &lit,
            module: &mesh_module,
            vs: "vs_sky",
            fs: Some("fs_sky"),
            buffers: &[],
            targets: &colour,
            depth: Some(depth_state(false, wgpu::CompareFunction::LessEqual, false)),
            cull: None,
        });
        let mesh = b.build(Spec {
            label: "solids",
            layout: &lit,
            module: &mesh_module,
            vs: "vs_main",
            fs: Some("fs_main"),
            buffers: &mesh_buffers,
            targets: &colour,
            depth: Some(depth_state(true, wgpu::CompareFunction::Less, false)),
            cull,
        });
        let additive = wgpu::BlendState {
            color: wgpu::BlendComponent {
                src_factor: wgpu::BlendFactor::One,
                dst_factor: wgpu::BlendFactor::One,
                operation: wgpu::BlendOperation::Add,
            },
            alpha: wgpu::BlendComponent::OVER,
        };
        let thickness = (enabled.thickness && !enabled.splat).then(|| {
            b.build(Spec {
                label: "thickness",
                layout: &particle_layout,
                module: &particle_module,
                vs: "vs_camera",
                fs: Some("fs_thickness"),
                buffers: &[],
                targets: &[target(THICKNESS_FORMAT, Some(additive))],
                depth: None,
                cull: None,
            })
        });
        let fluid_depth = (!enabled.splat).then(|| {
            b.build(Spec {
                label: "water depth",
                layout: &particle_layout,
                module: &particle_module,
                vs: "vs_camera",
                fs: Some("fs_depth"),
                buffers: &[],
                targets: &linear_depth,
                depth: Some(depth_state(true, wgpu::CompareFunction::Less, false)),
                cull: None,
            })
        });
        let splat_water = enabled.splat.then(|| {
            let module = b.module("splat", &[GLOBALS, CENTRES, SPLAT]);
            let layout = b.layout(&[&layouts.globals, &layouts.particles, &layouts.splat]);
            let splat = compute("water splat", &module, "cs_water", &layout);
            let with_thickness = [
                target(LINEAR_DEPTH_FORMAT, None),
                target(THICKNESS_FORMAT, None),
            ];
            let resolve = b.build(Spec {
                label: "water splat: resolve",
                layout: &layout,
                module: &module,
                vs: "vs_fullscreen",
                fs: Some(if enabled.thickness {
                    "fs_resolve"
                } else {
                    "fs_resolve_depth"
                }),
                buffers: &[],
                targets: if enabled.thickness {
                    &with_thickness
                } else {
                    &with_thickness[..1]
                },
                depth: None,
                cull: None,
            });
            (splat, resolve)
        });
        let (smooth_horizontal, smooth_vertical) = if enabled.smoothing {
            let module = b.module("smooth", &[GLOBALS, SMOOTH]);
            let layout = b.layout(&[&layouts.globals, &layouts.smooth_input]);
            let pass = |label, fs| {
                b.build(Spec {
                    label,
                    layout: &layout,
                    module: &module,
                    vs: "vs_fullscreen",
                    fs: Some(fs),
                    buffers: &[],
                    targets: &linear_depth,
                    depth: None,
                    cull: None,
                })
            };
            (
                Some(pass("smooth depth: horizontal", "fs_horizontal")),
                Some(pass("smooth depth: vertical", "fs_vertical")),
            )
        } else {
            (None, None)
        };
        let surface = {
            let module = b.module("surface", &[GLOBALS, SHADOW_LOOKUP, SURFACE]);
            let layout = b.layout(&[
                &layouts.globals,
                &layouts.shadow_read,
                &layouts.surface_inputs,
            ]);
            b.build(Spec {
                label: "water surface",
                layout: &layout,
                module: &module,
                vs: "vs_fullscreen",
                fs: Some("fs_surface"),
                buffers: &[],
                targets: &[target(SURFACE_FORMAT, None)],
                depth: None,
                cull: None,
            })
        };
        let diffuse = b.build(Spec {
            label: "spray and foam",
            layout: &b.layout(&[&layouts.globals, &layouts.particles, &layouts.smooth_input]),
            module: &particle_module,
            vs: "vs_diffuse",
            fs: Some("fs_diffuse"),
            buffers: &[],
            targets: &[target(
                output_format,
                Some(wgpu::BlendState::ALPHA_BLENDING),
            )],
            depth: Some(depth_state(false, wgpu::CompareFunction::Less, false)),
            cull: None,
        });
        let output = [target(output_format, None)];
        let composite = b.build(Spec {
            label: "composite",
            layout: &composite_layout,
            module: &composite_module,
            vs: "vs_fullscreen",
            fs: Some("fs_main"),
            buffers: &[],
            targets: &output,
            depth: None,
            cull: None,
        });
        let shadow_map_view = b.build(Spec {
            label: "shadow map view",
            layout: &composite_layout,
            module: &composite_module,
            vs: "vs_fullscreen",
            fs: Some("fs_shadow_map"),
            buffers: &[],
            targets: &output,
            depth: None,
            cull: None,
        });
        Self {
            shadow_mesh,
            shadow_particles,
            shadow_splat,
            sky,
            mesh,
            thickness,
            fluid_depth,
            splat_water,
            smooth_horizontal,
            smooth_vertical,
            surface,
            composite,
            diffuse,
            shadow_map_view,
        }
    }
}
