//! Binary little-endian PLY with float32 vertex properties `x y z vx vy vz rho p`,
//! as ParaView, Blender and splashsurf read it.

use crate::messages::FluidParticle;

/// The vertex properties, in order.
pub const PROPERTIES: [&str; 8] = ["x", "y", "z", "vx", "vy", "vz", "rho", "p"];

/// Encodes `particles` into `out` (cleared first), with `comment` in the header.
pub fn encode(out: &mut Vec<u8>, particles: &[FluidParticle], comment: &str) {
    out.clear();
    out.extend_from_slice(b"ply\nformat binary_little_endian 1.0\n");
    out.extend_from_slice(
        format!("comment {comment}\nelement vertex {}\n", particles.len()).as_bytes(),
    );
    for p in PROPERTIES {
        out.extend_from_slice(format!("property float {p}\n").as_bytes());
    }
    out.extend_from_slice(b"end_header\n");
    out.reserve(particles.len() * 32);
    for p in particles {
        for v in p.x.iter().chain(p.v.iter()).chain([p.rho, p.p].iter()) {
            out.extend_from_slice(&v.to_le_bytes());
        }
    }
}

/// Encodes a triangle mesh (float32 `x y z` vertices, faces as `uchar int` lists).
pub fn encode_mesh(out: &mut Vec<u8>, vertices: &[[f32; 3]], faces: &[[u32; 3]], comment: &str) {
    out.clear();
    out.extend_from_slice(b"ply\nformat binary_little_endian 1.0\n");
    out.extend_from_slice(
        format!(
            "comment {comment}\nelement vertex {}\nproperty float x\nproperty float y\nproperty float z\nelement face {}\nproperty list uchar int vertex_indices\nend_header\n",
            vertices.len(),
            faces.len()
        )
        .as_bytes(),
    );
    for v in vertices {
        for c in v {
            out.extend_from_slice(&c.to_le_bytes());
        }
    }
    for f in faces {
        out.push(3);
        for i in f {
            out.extend_from_slice(&(*i as i32).to_le_bytes());
        }
    }
}

/// A decoded PLY file (for tests and tools that read frames back).
#[derive(Debug, Clone, PartialEq)]
pub struct Decoded {
    pub comment: String,
    pub particles: Vec<FluidParticle>,
}

/// Decodes a file written by [`encode`].
pub fn decode(bytes: &[u8]) -> Result<Decoded, String> {
    let end = bytes
        .windows(11)
        .position(|w| w == b"end_header\n")
        .ok_or("no end_header line")?;
    let header = std::str::from_utf8(&bytes[..end]).map_err(|_| "the header is not text")?;
    let mut lines = header.lines();
    if lines.next() != Some("ply") || lines.next() != Some("format binary_little_endian 1.0") {
        return Err("not a binary little-endian PLY".into());
    }
    let mut comment = String::new();
    let mut count = None;
    let mut props = Vec::new();
    for line in lines {
        if let Some(c) = line.strip_prefix("comment ") {
            comment = c.to_string();
        } else if let Some(n) = line.strip_prefix("element vertex ") {
            count = Some(n.trim().parse::<usize>().map_err(|_| "bad vertex count")?);
        } else if let Some(p) = line.strip_prefix("property float ") {
            props.push(p.to_string());
        }
    }
    if props != PROPERTIES {
        return Err(format!("unexpected properties {props:?}"));
    }
    let count = count.ok_or("no vertex element")?;
    let body = &bytes[end + 11..];
    if body.len() != count * 32 {
        return Err(format!(
            "the body holds {} bytes, expected {}",
            body.len(),
            count * 32
        ));
    }
    let f = |k: usize| f32::from_le_bytes(body[4 * k..4 * k + 4].try_into().unwrap());
    let particles = (0..count)
        .map(|i| {
            let b = 8 * i;
            FluidParticle {
                x: [f(b), f(b + 1), f(b + 2)],
                v: [f(b + 3), f(b + 4), f(b + 5)],
                rho: f(b + 6),
                p: f(b + 7),
            }
        })
        .collect();
    Ok(Decoded { comment, particles })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trip() {
        let ps = vec![
            FluidParticle {
                x: [1.0, 2.0, 3.0],
                v: [-1.0, 0.5, 0.0],
                rho: 1000.0,
                p: 12.5,
            },
            FluidParticle {
                x: [0.0, -2.0, 3.5],
                v: [0.0, 0.0, 9.0],
                rho: 998.0,
                p: 0.0,
            },
        ];
        let mut buf = Vec::new();
        encode(&mut buf, &ps, "t=0.5 step=10");
        let d = decode(&buf).unwrap();
        assert_eq!(d.comment, "t=0.5 step=10");
        assert_eq!(d.particles, ps);
        assert!(decode(&buf[..buf.len() - 1]).is_err());
    }
}
