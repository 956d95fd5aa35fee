//! The renderer: the passes of a frame, read top to bottom as the thesis's
//! Algorithm 3.2 reads. Shadow map, opaque scene, thickness, water depth,
//! depth smoothing, water surface, composite, then spray and foam; a pass the
//! scene does not ask for is not built and not run.
//!
//! The water's buffers (depth, thickness, smoothing, surface) have half the
//! viewport's resolution ([`WATER_DOWNSAMPLE`]): the water is smooth over many
//! pixels, and on a CPU rasteriser these passes cost in proportion to their
//! pixels. The composite interpolates them back, depth-aware, and tests the
//! water against the opaque scene's depth at the full resolution.

use std::time::{Duration, Instant};

use wgpu::util::DeviceExt;

use common::messages::{BodyState, FluidParticle};
use common::view::SceneDescription;

use crate::camera::{CameraState, LightFrame};
use crate::coverage::{Rect, covered_rect};
use crate::geometry::Solids;
use crate::globals::{DebugView, Globals, PassSwitches};
use crate::gpu::Gpu;
use crate::pipelines::{
    COLOUR_FORMAT, DEPTH_FORMAT, Enabled, LINEAR_DEPTH_FORMAT, Layouts, Pipelines, SURFACE_FORMAT,
    THICKNESS_FORMAT,
};

/// Texels along a side of the shadow map.
pub const SHADOW_MAP_SIZE: u32 = 768;

/// The viewport's resolution over the water buffers', along each side.
pub const WATER_DOWNSAMPLE: u32 = 2;

/// Invocations per workgroup of the splat passes (shaders/splat.wgsl,
/// shaders/shadow_splat.wgsl).
const SPLAT_GROUP: u32 = 64;

/// Density below which a particle is drawn as spray or foam, over the rest
/// density: fewer than about half the neighbours of a particle inside the water
/// (a particle on a flat free surface reads 0.7-0.8, a lone one its own
/// kernel's share only). See shaders/particles.wgsl.
pub const DIFFUSE_DENSITY: f32 = 0.5;

/// How a renderer draws, beyond what the scene asks for.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct RenderOptions {
    /// The particles rasterised as impostor triangles (the water's depth and
    /// thickness in two passes, the depth with a depth buffer; the shadow map)
    /// instead of splatted by compute passes: the reference the splats are
    /// tested against.
    pub rasterise_particles: bool,
}

/// A pass of the frame, in the order they run.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Pass {
    Shadow,
    Opaque,
    Thickness,
    FluidDepth,
    /// Depth and thickness in one pass over the particles.
    Water,
    SmoothDepth,
    Surface,
    Composite,
    Diffuse,
}

impl Pass {
    pub fn name(self) -> &'static str {
        match self {
            Pass::Shadow => "shadow map",
            Pass::Opaque => "opaque scene",
            Pass::Thickness => "thickness",
            Pass::FluidDepth => "water depth",
            Pass::Water => "water depth+thickness",
            Pass::SmoothDepth => "depth smoothing",
            Pass::Surface => "water surface",
            Pass::Composite => "composite",
            Pass::Diffuse => "spray and foam",
        }
    }
}

/// The per-frame input: the latest particles and body poses.
pub struct FrameInput<'a> {
    pub particles: &'a [FluidParticle],
    pub bodies: &'a [BodyState],
    /// Simulated time of the frame, s (moving walls are drawn at their pose then).
    pub t: f64,
}

fn texture(
    device: &wgpu::Device,
    label: &str,
    size: (u32, u32),
    format: wgpu::TextureFormat,
    usage: wgpu::TextureUsages,
) -> wgpu::TextureView {
    device
        .create_texture(&wgpu::TextureDescriptor {
            label: Some(label),
            size: wgpu::Extent3d {
                width: size.0.max(1),
                height: size.1.max(1),
                depth_or_array_layers: 1,
            },
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format,
            usage,
            view_formats: &[],
        })
        .create_view(&Default::default())
}

const ATTACH_AND_READ: wgpu::TextureUsages =
    wgpu::TextureUsages::RENDER_ATTACHMENT.union(wgpu::TextureUsages::TEXTURE_BINDING);

/// The screen-sized buffers between passes.
struct Targets {
    size: (u32, u32),
    /// The water buffers' size.
    water_size: (u32, u32),
    scene_colour: wgpu::TextureView,
    scene_depth: wgpu::TextureView,
    raw_depth: wgpu::TextureView,
    /// The water depth pass's depth buffer (nearest sphere wins), where depth
    /// and thickness are two raster passes.
    water_depth_buffer: Option<wgpu::TextureView>,
    /// The splat pass's buffers (depth bits, fixed-point thickness) and their
    /// bind group, where the water is splatted.
    splat: Option<Splat>,
    surface: wgpu::TextureView,
    surface_group: wgpu::BindGroup,
    /// The water depth the spray and foam pass compares with.
    diffuse_group: wgpu::BindGroup,
    /// Between the two smoothing directions, and the result (with smoothing on).
    smooth_tmp: Option<(wgpu::TextureView, wgpu::TextureView)>,
    thickness: Option<wgpu::TextureView>,
    smooth_h_group: Option<wgpu::BindGroup>,
    smooth_v_group: Option<wgpu::BindGroup>,
    /// The second round's horizontal pass reads the first round's result.
    smooth_again_group: Option<wgpu::BindGroup>,
    composite_group: wgpu::BindGroup,
}

/// What the water's particles can cover this frame: the passes that change
/// only water texels draw inside these rectangles (crate::coverage).
struct Covered {
    water: Rect,
    shadow: Rect,
}

/// The storage buffers the water splat pass (shaders/splat.wgsl) writes.
struct Splat {
    depth_bits: wgpu::Buffer,
    thickness_fixed: wgpu::Buffer,
    group: wgpu::BindGroup,
}

impl Splat {
    fn new(device: &wgpu::Device, layouts: &Layouts, water_size: (u32, u32)) -> Self {
        let depth_bits = splat_buffer(device, "water splat: depth", water_size);
        let thickness_fixed = splat_buffer(device, "water splat: thickness", water_size);
        let group = buffer_group(
            device,
            "water splat",
            &layouts.splat,
            &[&depth_bits, &thickness_fixed],
        );
        Self {
            depth_bits,
            thickness_fixed,
            group,
        }
    }
}

pub struct Renderer {
    desc: SceneDescription,
    enabled: Enabled,
    layouts: Layouts,
    pipelines: Pipelines,
    globals: wgpu::Buffer,
    globals_group: wgpu::BindGroup,
    shadow_map: wgpu::TextureView,
    /// The shadow splat pass's buffer and its bind group, where particles are
    /// splatted into the shadow map.
    shadow_splat: Option<(wgpu::Buffer, wgpu::BindGroup)>,
    shadow_read_group: wgpu::BindGroup,
    linear_sampler: wgpu::Sampler,
    solids: Solids,
    vertex_buffer: wgpu::Buffer,
    index_buffer: wgpu::Buffer,
    static_indices: u32,
    /// Particle centres: the water's first, then the spray and foam.
    particles: wgpu::Buffer,
    particles_group: wgpu::BindGroup,
    /// The centres as uploaded (scratch, kept for its capacity).
    centres: Vec<[f32; 3]>,
    water_count: u32,
    diffuse_count: u32,
    targets: Targets,
    light: LightFrame,
    pub camera: CameraState,
    pub debug: DebugView,
}

impl Renderer {
    /// A renderer for `desc` drawing into targets of `output_format` and `size`.
    pub fn new(
        gpu: &Gpu,
        desc: SceneDescription,
        output_format: wgpu::TextureFormat,
        size: (u32, u32),
    ) -> Self {
        Self::with_options(gpu, desc, output_format, size, RenderOptions::default())
    }

    /// [`Renderer::new`] with `options`.
    pub fn with_options(
        gpu: &Gpu,
        desc: SceneDescription,
        output_format: wgpu::TextureFormat,
        size: (u32, u32),
        options: RenderOptions,
    ) -> Self {
        let device = &gpu.device;
        let enabled = Enabled {
            shadows: desc.shadows,
            thickness: desc.water.thickness,
            smoothing: desc.water.smoothing > 0.0,
            splat: !options.rasterise_particles,
        };
        let layouts = Layouts::new(device);
        let pipelines = Pipelines::new(device, &layouts, output_format, enabled);
        let globals = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("globals"),
            size: std::mem::size_of::<Globals>() as u64,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let globals_group = buffer_group(device, "globals", &layouts.globals, &[&globals]);
        // Without shadows, a 1x1 map stands in for the bindings.
        let shadow_size = if enabled.shadows { SHADOW_MAP_SIZE } else { 1 };
        let shadow_map = texture(
            device,
            "shadow map",
            (shadow_size, shadow_size),
            DEPTH_FORMAT,
            ATTACH_AND_READ,
        );
        let shadow_splat = pipelines.shadow_splat.as_ref().map(|_| {
            let buffer = splat_buffer(device, "shadow splat", (shadow_size, shadow_size));
            let group = buffer_group(device, "shadow splat", &layouts.shadow_splat, &[&buffer]);
            (buffer, group)
        });
        let shadow_sampler = device.create_sampler(&wgpu::SamplerDescriptor {
            label: Some("shadow"),
            mag_filter: wgpu::FilterMode::Linear,
            min_filter: wgpu::FilterMode::Linear,
            compare: Some(wgpu::CompareFunction::LessEqual),
            ..Default::default()
        });
        let shadow_read_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("shadow read"),
            layout: &layouts.shadow_read,
            entries: &[
                wgpu::BindGroupEntry {
                    binding: 0,
                    resource: wgpu::BindingResource::TextureView(&shadow_map),
                },
                wgpu::BindGroupEntry {
                    binding: 1,
                    resource: wgpu::BindingResource::Sampler(&shadow_sampler),
                },
            ],
        });
        let linear_sampler = device.create_sampler(&wgpu::SamplerDescriptor {
            label: Some("linear"),
            mag_filter: wgpu::FilterMode::Linear,
            min_filter: wgpu::FilterMode::Linear,
            address_mode_u: wgpu::AddressMode::ClampToEdge,
            address_mode_v: wgpu::AddressMode::ClampToEdge,
            ..Default::default()
        });
        let solids = Solids::new(&desc);
        let vertex_buffer = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("solids: vertices"),
            contents: bytemuck::cast_slice(&solids.vertices),
            usage: wgpu::BufferUsages::VERTEX | wgpu::BufferUsages::COPY_DST,
        });
        let index_buffer = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("solids: indices"),
            contents: bytemuck::cast_slice(&solids.indices),
            usage: wgpu::BufferUsages::INDEX,
        });
        let static_indices = solids.fixed_index_count();
        let particles = particle_buffer(device, 1024);
        let particles_group = particle_group(device, &layouts, &particles);
        let camera = CameraState::from_description(&desc);
        let light = LightFrame::new(&desc);
        let targets = Targets::new(
            device,
            &layouts,
            enabled,
            size,
            &linear_sampler,
            &shadow_map,
        );
        Self {
            desc,
            enabled,
            layouts,
            pipelines,
            globals,
            globals_group,
            shadow_map,
            shadow_splat,
            shadow_read_group,
            linear_sampler,
            solids,
            vertex_buffer,
            index_buffer,
            static_indices,
            particles,
            particles_group,
            centres: Vec::new(),
            water_count: 0,
            diffuse_count: 0,
            targets,
            light,
            camera,
            debug: DebugView::Final,
        }
    }

    pub fn description(&self) -> &SceneDescription {
        &self.desc
    }

    pub fn size(&self) -> (u32, u32) {
        self.targets.size
    }

    /// Re-creates the screen-sized buffers for a new output size.
    pub fn resize(&mut self, gpu: &Gpu, size: (u32, u32)) {
        if size != self.targets.size && size.0 > 0 && size.1 > 0 {
            self.targets = Targets::new(
                &gpu.device,
                &self.layouts,
                self.enabled,
                size,
                &self.linear_sampler,
                &self.shadow_map,
            );
        }
    }

    /// The passes a frame runs, in order.
    pub fn passes(&self) -> Vec<Pass> {
        let mut passes = Vec::new();
        if self.enabled.shadows {
            passes.push(Pass::Shadow);
        }
        passes.push(Pass::Opaque);
        if self.enabled.splat {
            passes.push(Pass::Water);
        } else {
            if self.enabled.thickness {
                passes.push(Pass::Thickness);
            }
            passes.push(Pass::FluidDepth);
        }
        if self.enabled.smoothing {
            passes.push(Pass::SmoothDepth);
        }
        passes.push(Pass::Surface);
        passes.push(Pass::Composite);
        if self.debug == DebugView::Final {
            passes.push(Pass::Diffuse);
        }
        passes
    }

    /// Uploads the frame's particles and body poses.
    pub fn update(&mut self, gpu: &Gpu, frame: &FrameInput<'_>) {
        // Spray and foam (shaders/particles.wgsl) are told from the water here,
        // once per frame: the water's passes then draw only the water.
        let diffuse_below = DIFFUSE_DENSITY * self.desc.rest_density;
        self.centres.clear();
        self.centres.extend(
            frame
                .particles
                .iter()
                .filter(|p| p.rho >= diffuse_below)
                .map(|p| p.x),
        );
        let water = self.centres.len();
        self.centres.extend(
            frame
                .particles
                .iter()
                .filter(|p| p.rho < diffuse_below)
                .map(|p| p.x),
        );
        let bytes: &[u8] = bytemuck::cast_slice(&self.centres);
        if bytes.len() as u64 > self.particles.size() {
            let capacity = self.centres.len().next_power_of_two();
            self.particles = particle_buffer(&gpu.device, capacity);
            self.particles_group = particle_group(&gpu.device, &self.layouts, &self.particles);
        }
        if !bytes.is_empty() {
            gpu.queue.write_buffer(&self.particles, 0, bytes);
        }
        self.water_count = water as u32;
        self.diffuse_count = (self.centres.len() - water) as u32;
        if self.solids.has_moving() {
            let (offset, vertices) = self.solids.place_moving(frame.t, frame.bodies);
            gpu.queue
                .write_buffer(&self.vertex_buffer, offset, vertices);
        }
    }

    fn write_globals(&self, gpu: &Gpu) {
        let globals = Globals::new(
            &self.desc,
            &self.camera,
            &self.light,
            self.targets.size,
            &PassSwitches {
                shadows: self.enabled.shadows,
                thickness: self.enabled.thickness,
                shadow_map_size: SHADOW_MAP_SIZE,
                water_size: self.targets.water_size,
                water_count: self.water_count,
            },
            self.debug,
        );
        gpu.queue
            .write_buffer(&self.globals, 0, bytemuck::bytes_of(&globals));
    }

    /// Draws the current frame into `output` (of the output format and size).
    pub fn render(&self, gpu: &Gpu, output: &wgpu::TextureView) {
        self.write_globals(gpu);
        let rects = self.covered();
        let mut encoder = gpu.device.create_command_encoder(&Default::default());
        for pass in self.passes() {
            self.encode(&mut encoder, pass, output, &rects);
        }
        gpu.queue.submit([encoder.finish()]);
    }

    /// Draws the frame one pass at a time, waiting for each: the time each pass
    /// takes (on lavapipe, CPU time; on a GPU, including submission overhead).
    pub fn render_timed(&self, gpu: &Gpu, output: &wgpu::TextureView) -> Vec<(Pass, Duration)> {
        self.write_globals(gpu);
        gpu.wait();
        let mut times = Vec::new();
        let mut rects = None;
        for pass in self.passes() {
            let start = Instant::now();
            // Found on the CPU, as part of the first pass's time.
            let rects = rects.get_or_insert_with(|| self.covered());
            let mut encoder = gpu.device.create_command_encoder(&Default::default());
            self.encode(&mut encoder, pass, output, rects);
            gpu.queue.submit([encoder.finish()]);
            gpu.wait();
            times.push((pass, start.elapsed()));
        }
        times
    }

    /// The texels of the water buffers and of the shadow map the water's
    /// particles can cover this frame (crate::coverage).
    fn covered(&self) -> Covered {
        let water = &self.centres[..self.water_count as usize];
        let r = self.desc.particle_radius;
        let (w, h) = self.targets.size;
        let proj = self.camera.proj(w as f32 / h.max(1) as f32);
        let shadow_size = (SHADOW_MAP_SIZE, SHADOW_MAP_SIZE);
        Covered {
            water: covered_rect(water, r, self.camera.view(), proj, self.targets.water_size),
            shadow: if self.enabled.shadows {
                covered_rect(water, r, self.light.view, self.light.proj, shadow_size)
            } else {
                Rect::whole(shadow_size)
            },
        }
    }

    fn draw_solids(&self, rp: &mut wgpu::RenderPass<'_>) {
        rp.set_vertex_buffer(0, self.vertex_buffer.slice(..));
        rp.set_index_buffer(self.index_buffer.slice(..), wgpu::IndexFormat::Uint32);
        let count = if self.solids.bodies_placed {
            self.solids.indices.len() as u32
        } else {
            self.static_indices
        };
        rp.draw_indexed(0..count, 0, 0..1);
    }

    /// The water's particles, one triangle each (shaders/particles.wgsl).
    fn draw_particles(&self, rp: &mut wgpu::RenderPass<'_>) {
        if self.water_count > 0 {
            rp.set_bind_group(1, &self.particles_group, &[]);
            rp.draw(0..3 * self.water_count, 0..1);
        }
    }

    fn draw_diffuse(&self, rp: &mut wgpu::RenderPass<'_>) {
        if self.diffuse_count > 0 {
            rp.set_bind_group(1, &self.particles_group, &[]);
            let first = 3 * self.water_count;
            rp.draw(first..first + 3 * self.diffuse_count, 0..1);
        }
    }

    /// A splat pass over the water's particles, one invocation each, writing
    /// into the buffers of `group` (cleared before).
    fn dispatch_splat(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        pass: Pass,
        pipeline: &wgpu::ComputePipeline,
        group: &wgpu::BindGroup,
    ) {
        if self.water_count == 0 {
            return;
        }
        let mut cp = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
            label: Some(pass.name()),
            timestamp_writes: None,
        });
        cp.set_pipeline(pipeline);
        cp.set_bind_group(0, &self.globals_group, &[]);
        cp.set_bind_group(1, &self.particles_group, &[]);
        cp.set_bind_group(2, group, &[]);
        cp.dispatch_workgroups(self.water_count.div_ceil(SPLAT_GROUP), 1, 1);
    }

    fn encode(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        pass: Pass,
        output: &wgpu::TextureView,
        covered: &Covered,
    ) {
        let t = &self.targets;
        let p = &self.pipelines;
        match pass {
            Pass::Shadow => {
                let splat = p.shadow_splat.as_ref().zip(self.shadow_splat.as_ref());
                if let Some(((pl, _), (buffer, group))) = splat {
                    encoder.clear_buffer(buffer, 0, None);
                    self.dispatch_splat(encoder, pass, pl, group);
                }
                let mut rp = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
                    label: Some(pass.name()),
                    color_attachments: &[],
                    depth_stencil_attachment: Some(depth_attachment(&self.shadow_map, true)),
                    ..Default::default()
                });
                rp.set_bind_group(0, &self.globals_group, &[]);
                if let Some(pl) = &p.shadow_mesh {
                    rp.set_pipeline(pl);
                    self.draw_solids(&mut rp);
                }
                if let Some(pl) = &p.shadow_particles {
                    rp.set_pipeline(pl);
                    self.draw_particles(&mut rp);
                }
                if let Some(((_, merge), (_, group))) = splat
                    && !covered.shadow.is_empty()
                {
                    covered.shadow.scissor(&mut rp);
                    rp.set_bind_group(1, &self.particles_group, &[]);
                    rp.set_bind_group(2, group, &[]);
                    rp.set_pipeline(merge);
                    rp.draw(0..3, 0..1);
                }
            }
            Pass::Opaque => {
                let mut rp = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
                    label: Some(pass.name()),
                    color_attachments: &[colour_attachment(&t.scene_colour)],
                    depth_stencil_attachment: Some(depth_attachment(&t.scene_depth, true)),
                    ..Default::default()
                });
                rp.set_bind_group(0, &self.globals_group, &[]);
                rp.set_bind_group(1, &self.shadow_read_group, &[]);
                rp.set_pipeline(&p.mesh);
                self.draw_solids(&mut rp);
                rp.set_pipeline(&p.sky);
                rp.draw(0..3, 0..1);
            }
            Pass::Thickness => {
                let (Some(pl), Some(view)) = (&p.thickness, &t.thickness) else {
                    return;
                };
                let mut rp = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
                    label: Some(pass.name()),
                    color_attachments: &[colour_attachment(view)],
                    ..Default::default()
                });
                rp.set_bind_group(0, &self.globals_group, &[]);
                rp.set_pipeline(pl);
                self.draw_particles(&mut rp);
            }
            Pass::Water => {
                let (Some((splat, resolve)), Some(buffers)) = (&p.splat_water, &t.splat) else {
                    return;
                };
                encoder.clear_buffer(&buffers.depth_bits, 0, None);
                if t.thickness.is_some() {
                    encoder.clear_buffer(&buffers.thickness_fixed, 0, None);
                }
                self.dispatch_splat(encoder, pass, splat, &buffers.group);
                let mut targets = vec![colour_attachment(&t.raw_depth)];
                if let Some(view) = &t.thickness {
                    targets.push(colour_attachment(view));
                }
                let mut rp = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
                    label: Some(pass.name()),
                    color_attachments: &targets,
                    ..Default::default()
                });
                if covered.water.is_empty() {
                    return;
                }
                covered.water.scissor(&mut rp);
                rp.set_bind_group(0, &self.globals_group, &[]);
                rp.set_bind_group(1, &self.particles_group, &[]);
                rp.set_bind_group(2, &buffers.group, &[]);
                rp.set_pipeline(resolve);
                rp.draw(0..3, 0..1);
            }
            Pass::FluidDepth => {
                let mut rp = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
                    label: Some(pass.name()),
                    color_attachments: &[colour_attachment(&t.raw_depth)],
                    depth_stencil_attachment: t
                        .water_depth_buffer
                        .as_ref()
                        .map(|view| depth_attachment(view, true)),
                    ..Default::default()
                });
                rp.set_bind_group(0, &self.globals_group, &[]);
                if let Some(pl) = &p.fluid_depth {
                    rp.set_pipeline(pl);
                    self.draw_particles(&mut rp);
                }
            }
            Pass::SmoothDepth => {
                let (Some(h), Some(v), Some((tmp, out)), Some(hg), Some(vg), Some(ho)) = (
                    &p.smooth_horizontal,
                    &p.smooth_vertical,
                    &t.smooth_tmp,
                    &t.smooth_h_group,
                    &t.smooth_v_group,
                    &t.smooth_again_group,
                ) else {
                    return;
                };
                // Two rounds: the second smooths what the first left of the
                // separable filter's axis-aligned streaks. The second round's
                // horizontal pass reads the first round's result.
                let rounds = [(h, hg, tmp), (v, vg, out), (h, ho, tmp), (v, vg, out)];
                for (pipeline, group, target) in rounds {
                    let mut rp = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
                        label: Some(pass.name()),
                        color_attachments: &[colour_attachment(target)],
                        ..Default::default()
                    });
                    if covered.water.is_empty() {
                        continue;
                    }
                    covered.water.scissor(&mut rp);
                    rp.set_bind_group(0, &self.globals_group, &[]);
                    rp.set_bind_group(1, group, &[]);
                    rp.set_pipeline(pipeline);
                    rp.draw(0..3, 0..1);
                }
            }
            Pass::Surface => {
                let mut rp = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
                    label: Some(pass.name()),
                    color_attachments: &[colour_attachment(&t.surface)],
                    ..Default::default()
                });
                if covered.water.is_empty() {
                    return;
                }
                covered.water.scissor(&mut rp);
                rp.set_bind_group(0, &self.globals_group, &[]);
                rp.set_bind_group(1, &self.shadow_read_group, &[]);
                rp.set_bind_group(2, &t.surface_group, &[]);
                rp.set_pipeline(&p.surface);
                rp.draw(0..3, 0..1);
            }
            Pass::Diffuse => {
                let mut rp = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
                    label: Some(pass.name()),
                    color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                        view: output,
                        depth_slice: None,
                        resolve_target: None,
                        ops: wgpu::Operations {
                            load: wgpu::LoadOp::Load,
                            store: wgpu::StoreOp::Store,
                        },
                    })],
                    depth_stencil_attachment: Some(depth_attachment(&t.scene_depth, false)),
                    ..Default::default()
                });
                rp.set_bind_group(0, &self.globals_group, &[]);
                rp.set_bind_group(2, &t.diffuse_group, &[]);
                rp.set_pipeline(&p.diffuse);
                self.draw_diffuse(&mut rp);
            }
            Pass::Composite => {
                let mut rp = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
                    label: Some(pass.name()),
                    color_attachments: &[colour_attachment(output)],
                    ..Default::default()
                });
                rp.set_bind_group(0, &self.globals_group, &[]);
                rp.set_bind_group(1, &self.shadow_read_group, &[]);
                rp.set_bind_group(2, &t.composite_group, &[]);
                rp.set_pipeline(if self.debug == DebugView::ShadowMap {
                    &p.shadow_map_view
                } else {
                    &p.composite
                });
                rp.draw(0..3, 0..1);
            }
        }
    }
}

fn colour_attachment(view: &wgpu::TextureView) -> Option<wgpu::RenderPassColorAttachment<'_>> {
    Some(wgpu::RenderPassColorAttachment {
        view,
        depth_slice: None,
        resolve_target: None,
        ops: wgpu::Operations {
            load: wgpu::LoadOp::Clear(wgpu::Color::TRANSPARENT),
            store: wgpu::StoreOp::Store,
        },
    })
}

/// A depth attachment, cleared to the far plane or kept from the pass before.
fn depth_attachment(
    view: &wgpu::TextureView,
    clear: bool,
) -> wgpu::RenderPassDepthStencilAttachment<'_> {
    wgpu::RenderPassDepthStencilAttachment {
        view,
        depth_ops: Some(wgpu::Operations {
            load: if clear {
                wgpu::LoadOp::Clear(1.0)
            } else {
                wgpu::LoadOp::Load
            },
            store: wgpu::StoreOp::Store,
        }),
        stencil_ops: None,
    }
}

/// A storage buffer of one `u32` per texel of a buffer of `size`, which a splat
/// pass writes (cleared each frame).
fn splat_buffer(device: &wgpu::Device, label: &str, size: (u32, u32)) -> wgpu::Buffer {
    device.create_buffer(&wgpu::BufferDescriptor {
        label: Some(label),
        size: size.0.max(1) as u64 * size.1.max(1) as u64 * 4,
        usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    })
}

/// A bind group of `buffers` at bindings 0, 1, ...
fn buffer_group(
    device: &wgpu::Device,
    label: &str,
    layout: &wgpu::BindGroupLayout,
    buffers: &[&wgpu::Buffer],
) -> wgpu::BindGroup {
    let entries: Vec<wgpu::BindGroupEntry<'_>> = buffers
        .iter()
        .enumerate()
        .map(|(k, b)| wgpu::BindGroupEntry {
            binding: k as u32,
            resource: b.as_entire_binding(),
        })
        .collect();
    device.create_bind_group(&wgpu::BindGroupDescriptor {
        label: Some(label),
        layout,
        entries: &entries,
    })
}

fn particle_buffer(device: &wgpu::Device, capacity: usize) -> wgpu::Buffer {
    device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("particles"),
        size: (capacity.max(1) * std::mem::size_of::<[f32; 3]>()) as u64,
        usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    })
}

fn particle_group(
    device: &wgpu::Device,
    layouts: &Layouts,
    buffer: &wgpu::Buffer,
) -> wgpu::BindGroup {
    buffer_group(device, "particles", &layouts.particles, &[buffer])
}

impl Targets {
    fn new(
        device: &wgpu::Device,
        layouts: &Layouts,
        enabled: Enabled,
        size: (u32, u32),
        linear_sampler: &wgpu::Sampler,
        shadow_map: &wgpu::TextureView,
    ) -> Self {
        let water_size = (
            size.0.div_ceil(WATER_DOWNSAMPLE),
            size.1.div_ceil(WATER_DOWNSAMPLE),
        );
        let scene_colour = texture(device, "scene colour", size, COLOUR_FORMAT, ATTACH_AND_READ);
        let scene_depth = texture(device, "scene depth", size, DEPTH_FORMAT, ATTACH_AND_READ);
        let water_texture =
            |label, format| texture(device, label, water_size, format, ATTACH_AND_READ);
        let raw_depth = water_texture("water depth", LINEAR_DEPTH_FORMAT);
        let splat = enabled
            .splat
            .then(|| Splat::new(device, layouts, water_size));
        let water_depth_buffer = (!enabled.splat).then(|| {
            texture(
                device,
                "water depth: depth buffer",
                water_size,
                DEPTH_FORMAT,
                wgpu::TextureUsages::RENDER_ATTACHMENT,
            )
        });
        let smooth_tmp = enabled.smoothing.then(|| {
            (
                water_texture("smoothing: half way", LINEAR_DEPTH_FORMAT),
                water_texture("smoothed depth", LINEAR_DEPTH_FORMAT),
            )
        });
        let surface = water_texture("water surface", SURFACE_FORMAT);
        // Without the thickness pass the composite reads a 1x1 stand-in.
        let thickness_view = texture(
            device,
            "thickness",
            if enabled.thickness {
                water_size
            } else {
                (1, 1)
            },
            THICKNESS_FORMAT,
            ATTACH_AND_READ,
        );
        let input = |view: &wgpu::TextureView| {
            device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some("depth input"),
                layout: &layouts.smooth_input,
                entries: &[wgpu::BindGroupEntry {
                    binding: 0,
                    resource: wgpu::BindingResource::TextureView(view),
                }],
            })
        };
        let smooth_h_group = smooth_tmp.as_ref().map(|_| input(&raw_depth));
        let smooth_v_group = smooth_tmp.as_ref().map(|(tmp, _)| input(tmp));
        let smooth_again_group = smooth_tmp.as_ref().map(|(_, out)| input(out));
        let smoothed = smooth_tmp
            .as_ref()
            .map(|(_, out)| out)
            .unwrap_or(&raw_depth);
        fn view(binding: u32, v: &wgpu::TextureView) -> wgpu::BindGroupEntry<'_> {
            wgpu::BindGroupEntry {
                binding,
                resource: wgpu::BindingResource::TextureView(v),
            }
        }
        let surface_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("surface inputs"),
            layout: &layouts.surface_inputs,
            entries: &[
                view(0, smoothed),
                view(1, &thickness_view),
                view(2, &scene_colour),
                wgpu::BindGroupEntry {
                    binding: 3,
                    resource: wgpu::BindingResource::Sampler(linear_sampler),
                },
            ],
        });
        let diffuse_group = input(smoothed);
        let composite_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("composite inputs"),
            layout: &layouts.composite_inputs,
            entries: &[
                view(0, &scene_colour),
                view(1, &raw_depth),
                view(2, &surface),
                view(3, &thickness_view),
                wgpu::BindGroupEntry {
                    binding: 4,
                    resource: wgpu::BindingResource::Sampler(linear_sampler),
                },
                view(5, shadow_map),
                view(6, &scene_depth),
            ],
        });
        Self {
            size,
            water_size,
            scene_colour,
            scene_depth,
            raw_depth,
            water_depth_buffer,
            splat,
            surface,
            surface_group,
            diffuse_group,
            smooth_tmp,
            thickness: enabled.thickness.then_some(thickness_view),
            smooth_h_group,
            smooth_v_group,
            smooth_again_group,
            composite_group,
        }
    }
}
