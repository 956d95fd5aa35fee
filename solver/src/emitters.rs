//! Inlets and outflows: an emitter adds a layer of particles on the spacing's
//! lattice of its opening each time the inflow has travelled about one spacing
//! (exactly: so that it adds rho0 * area * speed per second), and a sink
//! removes the particles inside its box. The fluid arrays are reserved at start for every particle the
//! emitters can add, so growing never reallocates during the run.

use glam::{DVec3, Vec3};

use common::scene::{EmitterShape, Scene, plane_axes};

use crate::fluid::FluidSet;

struct Inlet {
    /// Lattice points of the opening, world coordinates.
    points: Vec<Vec3>,
    /// Unit inflow direction.
    n: Vec3,
    speed: f32,
    start: f64,
    stop: f64,
    /// Distance the inflow has travelled since the last layer, m.
    travelled: f64,
    /// Distance between layers: the one at which a layer's mass (its particles
    /// times the particle mass) over the opening's area is rho0 times it, so the
    /// mass rate is rho0 * area * speed whatever the lattice rounding.
    layer_distance: f64,
}

/// The scene's emitters and sinks.
pub struct Emitters {
    inlets: Vec<Inlet>,
    sinks: Vec<(Vec3, Vec3)>,
    /// Particles added and removed so far.
    pub emitted: u64,
    pub drained: u64,
}

impl Emitters {
    /// None when the scene has neither emitters nor sinks. `mass` is the
    /// particle mass, `rest_density` rho0.
    pub fn new(scene: &Scene, mass: f32, rest_density: f32) -> Option<Self> {
        if scene.emitter.is_empty() && scene.sink.is_empty() {
            return None;
        }
        let dx = scene.spacing;
        let inlets = scene
            .emitter
            .iter()
            .map(|e| {
                let n = DVec3::from(e.direction).normalize();
                let (u, w) = plane_axes(e.direction);
                let c = DVec3::from(e.center);
                let (a, b, area) = match e.shape {
                    EmitterShape::Rectangle => {
                        let s = e.size.unwrap_or([dx, dx]);
                        (s[0], s[1], s[0] * s[1])
                    }
                    EmitterShape::Circle => {
                        let r = e.radius.unwrap_or(dx);
                        (2.0 * r, 2.0 * r, std::f64::consts::PI * r * r)
                    }
                };
                let (na, nb) = (
                    (a / dx).round().max(1.0) as usize,
                    (b / dx).round().max(1.0) as usize,
                );
                let mut points = Vec::new();
                for i in 0..na {
                    for k in 0..nb {
                        let s = (i as f64 + 0.5) * dx - 0.5 * a;
                        let t = (k as f64 + 0.5) * dx - 0.5 * b;
                        if e.shape == EmitterShape::Circle {
                            let r = e.radius.unwrap_or(dx);
                            if s * s + t * t > r * r {
                                continue;
                            }
                        }
                        points.push((c + u * s + w * t).as_vec3());
                    }
                }
                let layer_distance =
                    mass as f64 * points.len().max(1) as f64 / (rest_density as f64 * area);
                Inlet {
                    points,
                    n: n.as_vec3(),
                    speed: e.speed as f32,
                    start: e.start,
                    stop: e.stop.unwrap_or(f64::INFINITY),
                    // The first layer enters at the start.
                    travelled: layer_distance,
                    layer_distance,
                }
            })
            .collect();
        let sinks = scene
            .sink
            .iter()
            .map(|s| (DVec3::from(s.min).as_vec3(), DVec3::from(s.max).as_vec3()))
            .collect();
        Some(Self {
            inlets,
            sinks,
            emitted: 0,
            drained: 0,
        })
    }

    /// What a checkpoint keeps: each inlet's travelled distance, the particles
    /// emitted and drained.
    pub fn state(&self) -> (Vec<f64>, u64, u64) {
        (
            self.inlets.iter().map(|i| i.travelled).collect(),
            self.emitted,
            self.drained,
        )
    }

    /// Restores [`Self::state`] (`travelled` has one entry per inlet).
    pub fn set_state(&mut self, travelled: &[f64], emitted: u64, drained: u64) {
        for (inlet, d) in self.inlets.iter_mut().zip(travelled) {
            inlet.travelled = *d;
        }
        self.emitted = emitted;
        self.drained = drained;
    }

    /// The most particles the emitters add over `duration` seconds.
    pub fn capacity_needed(&self, duration: f64) -> usize {
        self.inlets
            .iter()
            .map(|i| {
                let active = (i.stop.min(duration) - i.start).max(0.0);
                let layers = (active * i.speed as f64 / i.layer_distance).ceil() as usize + 1;
                layers * i.points.len()
            })
            .sum()
    }

    /// Adds the layers due after a step of `dt` ending at time `t`, and removes
    /// the particles in the sinks. Returns whether the particle count changed.
    pub fn update(&mut self, fluid: &mut FluidSet, t: f64, dt: f64, rest_density: f32) -> bool {
        let before = (self.emitted, self.drained);
        for inlet in &mut self.inlets {
            if t < inlet.start || t - dt >= inlet.stop {
                continue;
            }
            inlet.travelled += inlet.speed as f64 * dt;
            while inlet.travelled >= inlet.layer_distance {
                inlet.travelled -= inlet.layer_distance;
                // The layer entered `travelled` ago: it is that far in already.
                let shift = inlet.n * inlet.travelled as f32;
                let v = inlet.n * inlet.speed;
                for p in &inlet.points {
                    fluid.x.push(*p + shift);
                    fluid.v.push(v);
                    fluid.a.push(Vec3::ZERO);
                    fluid.rho.push(rest_density);
                    fluid.p_over_rho2.push(0.0);
                }
                self.emitted += inlet.points.len() as u64;
            }
        }
        if !self.sinks.is_empty() {
            let mut i = 0;
            while i < fluid.x.len() {
                let x = fluid.x[i];
                if self
                    .sinks
                    .iter()
                    .any(|(lo, hi)| x.cmpge(*lo).all() && x.cmple(*hi).all())
                {
                    // Order does not matter: the next step sorts the arrays again.
                    fluid.x.swap_remove(i);
                    fluid.v.swap_remove(i);
                    fluid.a.swap_remove(i);
                    fluid.rho.swap_remove(i);
                    fluid.p_over_rho2.swap_remove(i);
                    self.drained += 1;
                } else {
                    i += 1;
                }
            }
        }
        (self.emitted, self.drained) != before
    }
}
