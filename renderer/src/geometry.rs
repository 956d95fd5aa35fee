//! The solids as one vertex buffer: static meshes once, then the moving walls and
//! the bodies, whose vertices are moved to their poses on the CPU each frame (a
//! few hundred per body; walls by their scene trajectories at the frame's time),
//! so that one pipeline draws every solid in world coordinates.

use bytemuck::{Pod, Zeroable};
use glam::{Quat, Vec3};

use common::messages::BodyState;
use common::scene::motion::Trajectory;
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

/// All solids' vertices and indices: statics, moving walls, bodies.
pub struct Solids {
    pub vertices: Vec<Vertex>,
    pub indices: Vec<u32>,
    /// First vertex of the moving part (walls, then bodies).
    moving_start: usize,
    /// Each moving wall's vertices, as (first vertex, count), and its trajectory.
    wall_ranges: Vec<(usize, usize, Trajectory)>,
    /// Index count of the statics and the walls (drawn before bodies have poses).
    fixed_indices: u32,
    /// Each body's vertices in its own frame, as (first vertex, count).
    body_ranges: Vec<(usize, usize)>,
    /// The moving part's vertices where the scene places them (bodies in their frames).
    moving_local: Vec<Vertex>,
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
        let moving_start = vertices.len();
        let mut wall_ranges = Vec::new();
        for m in &desc.moving {
            // A motion that does not parse (the scene was validated) leaves the wall still.
            let Ok(tr) = Trajectory::new(&m.motion) else {
                continue;
            };
            let base = vertices.len();
            vertices.extend(vertices_of(&m.mesh));
            indices.extend(m.mesh.indices.iter().map(|i| i + base as u32));
            wall_ranges.push((base, m.mesh.positions.len(), tr));
        }
        let fixed_indices = indices.len() as u32;
        let mut body_ranges = Vec::new();
        for m in &desc.bodies {
            let base = vertices.len();
            vertices.extend(vertices_of(m));
            indices.extend(m.indices.iter().map(|i| i + base as u32));
            body_ranges.push((base, m.positions.len()));
        }
        let moving_local = vertices[moving_start..].to_vec();
        Self {
            vertices,
            indices,
            moving_start,
            wall_ranges,
            fixed_indices,
            body_ranges,
            moving_local,
            bodies_placed: false,
        }
    }

    /// Index count of the statics and moving walls (drawn alone until bodies have poses).
    pub fn fixed_index_count(&self) -> u32 {
        self.fixed_indices
    }

    /// Whether anything moves (walls or bodies).
    pub fn has_moving(&self) -> bool {
        !self.body_ranges.is_empty() || !self.wall_ranges.is_empty()
    }

    fn place(&mut self, start: usize, count: usize, q: Quat, t: Vec3) {
        let local = start - self.moving_start;
        for k in 0..count {
            let src = &self.moving_local[local + k];
            let dst = &mut self.vertices[start + k];
            dst.position = (q * Vec3::from(src.position) + t).to_array();
            dst.normal = (q * Vec3::from(src.normal)).to_array();
        }
    }

    /// Moves the walls to their poses at time `t` and the bodies' vertices to
    /// `poses` (one per body, scene order; extra or missing poses are ignored).
    /// Returns the moving part's vertex bytes and their offset.
    pub fn place_moving(&mut self, t: f64, poses: &[BodyState]) -> (u64, &[u8]) {
        for w in 0..self.wall_ranges.len() {
            let (start, count) = (self.wall_ranges[w].0, self.wall_ranges[w].1);
            if let Ok(p) = self.wall_ranges[w].2.pose(t) {
                self.place(start, count, p.rotation.as_quat(), p.translation.as_vec3());
            }
        }
        for (b, pose) in poses.iter().enumerate().take(self.body_ranges.len()) {
            let (start, count) = self.body_ranges[b];
            let q = Quat::from_array(pose.rotation).normalize();
            self.place(start, count, q, Vec3::from(pose.position));
        }
        self.bodies_placed = poses.len() >= self.body_ranges.len();
        let offset = (self.moving_start * std::mem::size_of::<Vertex>()) as u64;
        (
            offset,
            bytemuck::cast_slice(&self.vertices[self.moving_start..]),
        )
    }
}

fn vertices_of(m: &Mesh) -> Vec<Vertex> {
    vertices(m).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn moving_walls_are_drawn_at_their_pose_of_the_frame_time() {
        let text = r#"
spacing = 0.02
[domain]
min = [-1.0, -1.0, -1.0]
max = [1.0, 1.0, 1.0]
[[fluid]]
shape = "box"
min = [0.0, 0.0, 0.0]
max = [0.1, 0.1, 0.1]
[[boundary]]
shape = "tank"
min = [0.0, 0.0, 0.0]
max = [0.2, 0.2, 0.2]
motion = { translate = ["0.5 * t", "0", "0"] }
"#;
        let scene =
            common::scene::parse_scene(text, std::path::Path::new("moving.toml"), &[]).unwrap();
        let desc = common::view::describe(&scene).unwrap();
        assert_eq!(
            desc.moving.len(),
            1,
            "the tank moves; only the ground is static"
        );
        let mut solids = Solids::new(&desc);
        let at_rest = solids.vertices[solids.moving_start..].to_vec();
        assert!(solids.has_moving() && !at_rest.is_empty());
        solids.place_moving(0.4, &[]);
        for (a, b) in at_rest.iter().zip(&solids.vertices[solids.moving_start..]) {
            let d = Vec3::from(b.position) - Vec3::from(a.position);
            assert!(
                (d - Vec3::new(0.2, 0.0, 0.0)).length() < 1e-6,
                "moved by {d}"
            );
        }
        // The walls are drawn before any body pose arrives.
        assert_eq!(solids.fixed_index_count() as usize, solids.indices.len());
    }
}
