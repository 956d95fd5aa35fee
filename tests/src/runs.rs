//! Runs of the real `wcsph` binary with export, and reading back what they wrote.

use std::path::{Path, PathBuf};
use std::process::Command;

use crate::{root, temp_dir, wcsph_bin};

/// Writes `text` as `NAME-<pid>/scene.toml`, runs `wcsph run SCENE --renderer none
/// --quiet --export DIR` (plus `extra`) and returns DIR; panics with the run's
/// output if it fails.
pub fn run_scene(name: &str, text: &str, extra: &[&str]) -> PathBuf {
    let dir = temp_dir(name);
    let path = dir.join("scene.toml");
    std::fs::write(&path, text).unwrap();
    let out = dir.join("out");
    let result = Command::new(wcsph_bin())
        .current_dir(root())
        .args([
            "run",
            "--renderer",
            "none",
            path.to_str().unwrap(),
            "--quiet",
        ])
        .args(["--export", out.to_str().unwrap()])
        .args(extra)
        .output()
        .unwrap();
    assert!(
        result.status.success(),
        "wcsph run failed: {}\n{}",
        String::from_utf8_lossy(&result.stdout),
        String::from_utf8_lossy(&result.stderr)
    );
    out
}

/// One body's state at one output frame, as bodies.csv holds it.
#[derive(Debug, Clone, Copy)]
pub struct Pose {
    pub frame: usize,
    pub t: f64,
    /// The body frame's origin, m.
    pub x: [f64; 3],
    /// Orientation (x, y, z, w).
    pub q: [f64; 4],
    /// Velocity of the centre of mass, m/s.
    pub v: [f64; 3],
    /// Angular velocity, rad/s.
    pub w: [f64; 3],
}

/// Every frame's state of body `body` from `DIR/bodies.csv`.
pub fn read_bodies(dir: &Path, body: usize) -> Vec<Pose> {
    let text = std::fs::read_to_string(dir.join("bodies.csv")).expect("bodies.csv");
    let mut lines = text.lines();
    assert_eq!(
        lines.next(),
        Some("frame,t,body,x,y,z,qx,qy,qz,qw,vx,vy,vz,wx,wy,wz")
    );
    lines
        .map(|l| {
            l.split(',')
                .map(|v| v.parse::<f64>().unwrap())
                .collect::<Vec<_>>()
        })
        .filter(|v| v[2] as usize == body)
        .map(|v| Pose {
            frame: v[0] as usize,
            t: v[1],
            x: [v[3], v[4], v[5]],
            q: [v[6], v[7], v[8], v[9]],
            v: [v[10], v[11], v[12]],
            w: [v[13], v[14], v[15]],
        })
        .collect()
}

/// The fluid particles of frame `frame` in DIR.
pub fn read_frame(dir: &Path, frame: usize) -> Vec<common::messages::FluidParticle> {
    let path = dir.join(format!("fluid_{frame:05}.ply"));
    let bytes = std::fs::read(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    solver::export::ply::decode(&bytes)
        .unwrap_or_else(|e| panic!("{}: {e}", path.display()))
        .particles
}

/// How many frames `DIR/frames.csv` lists.
pub fn frame_count(dir: &Path) -> usize {
    let text = std::fs::read_to_string(dir.join("frames.csv")).expect("frames.csv");
    text.lines().skip(1).filter(|l| !l.is_empty()).count()
}
