//! The solids as one vertex buffer: static meshes once, then the bodies, whose
//! vertices are moved to their poses on the CPU each frame (a few hundred per
//! body), so that one pipeline draws every solid in world coordinates.

use bytemuck::{Pod, Zeroable};
use glam::{Quat, Vec3};

use common::messages::BodyState;
use common::view::{Mesh, SceneDescription};

#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable)]
pub struct Vertex {
    pub position: [f32; 3],
    pub normal: [f32; 3],
    pub colour: [f32; 3],
    pub checker: f32,
}

impl Vertex {
    pub const LAYOUT: wgpu::VertexBufferLayout<'static> = wgpu::VertexBufferLayout {
        array_stride: std::mem::size_of::<Vertex>() as u64,
        step_mode: wgpu::VertexStepMode::Vertex,
        attributes: &wgpu::vertex_attr_array![0 => Float32x3, 1 => Float32x3, 2 => Float32x3, 3 => Float32],
    };
}

fn vertices(m: &Mesh) -> impl Iterator<Item = Vertex> + '_ {
    m.positions.iter().zip(&m.normals).map(|(p, n)| Vertex {
        position: *p,
        normal: *n,
        colour: m.colour,
        checker: m.checker,
    })
}

/// All solids' vertices and indices; bodies after the statics.
pub struct Solids {
    pub vertices: Vec<Vertex>,
    pub indices: Vec<u32>,
    /// First vertex of the bodies' part.
    body_start: usize,
    /// Each body's vertices in its own frame, as (first vertex, count).
    body_ranges: Vec<(usize, usize)>,
    body_local: Vec<Vertex>,
    /// Whether bodies are drawn: not before their first pose.
    pub bodies_placed: bool,
}

impl Solids {
    pub fn new(desc: &SceneDescription) -> Self {
        let mut vertices = Vec::new();
        let mut indices = Vec::new();
        for m in &desc.statics {
            let base = vertices.len() as u32;
            vertices.extend(vertices_of(m));
            indices.extend(m.indices.iter().map(|i| i + base));
        }
        let body_start = vertices.len();
        let mut body_ranges = Vec::new();
        for m in &desc.bodies {
            let base = vertices.len();
            vertices.extend(vertices_of(m));
            indices.extend(m.indices.iter().map(|i| i + base as u32));
            body_ranges.push((base, m.positions.len()));
        }
        let body_local = vertices[body_start..].to_vec();
        Self {
            vertices,
            indices,
            body_start,
            body_ranges,
            body_local,
            bodies_placed: false,
        }
    }

    /// Index count of the static part (drawn alone until bodies have poses).
    pub fn static_index_count(&self, desc: &SceneDescription) -> u32 {
        desc.statics.iter().map(|m| m.indices.len() as u32).sum()
    }

    pub fn has_bodies(&self) -> bool {
        !self.body_ranges.is_empty()
    }

    /// Moves the bodies' vertices to `poses` (one per body, scene order; extra or
    /// missing poses are ignored). Returns the bodies' vertex bytes and their offset.
    pub fn place_bodies(&mut self, poses: &[BodyState]) -> (u64, &[u8]) {
        for (&(start, count), pose) in self.body_ranges.iter().zip(poses) {
            let q = Quat::from_array(pose.rotation).normalize();
            let t = Vec3::from(pose.position);
            let local = start - self.body_start;
            for k in 0..count {
                let src = &self.body_local[local + k];
                let dst = &mut self.vertices[start + k];
                dst.position = (q * Vec3::from(src.position) + t).to_array();
                dst.normal = (q * Vec3::from(src.normal)).to_array();
            }
        }
        self.bodies_placed = poses.len() >= self.body_ranges.len();
        let offset = (self.body_start * std::mem::size_of::<Vertex>()) as u64;
        (
            offset,
            bytemuck::cast_slice(&self.vertices[self.body_start..]),
        )
    }
}

fn vertices_of(m: &Mesh) -> Vec<Vertex> {
    vertices(m).collect()
}
