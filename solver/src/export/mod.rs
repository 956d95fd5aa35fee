//! Frame export: one binary little-endian PLY per output frame and an index
//! `frames.csv`, each written atomically (a temporary file renamed into place),
//! so a reader never sees a partial file and an interrupted run keeps every
//! frame it finished.

pub mod atomic;
pub mod ply;

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use common::messages::FluidParticle;

/// Writes `DIR/fluid_00000.ply`, ... and `DIR/frames.csv`.
pub struct Exporter {
    dir: PathBuf,
    /// (frame, t, step) of every frame written.
    frames: Vec<(u64, f64, u64)>,
    buffer: Vec<u8>,
}

impl Exporter {
    /// Creates the folder (and its parents). Frames from an earlier run in it are
    /// overwritten as the new run reaches them.
    pub fn new(dir: &Path) -> Result<Self, String> {
        std::fs::create_dir_all(dir)
            .map_err(|e| format!("cannot create the export folder {}: {e}", dir.display()))?;
        Ok(Self {
            dir: dir.to_path_buf(),
            frames: Vec::new(),
            buffer: Vec::new(),
        })
    }

    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// Path of frame `frame`'s PLY file.
    pub fn frame_path(dir: &Path, frame: u64) -> PathBuf {
        dir.join(format!("fluid_{frame:05}.ply"))
    }

    /// Writes one frame and updates the index.
    pub fn write_frame(
        &mut self,
        frame: u64,
        t: f64,
        step: u64,
        particles: &[FluidParticle],
    ) -> Result<(), String> {
        ply::encode(
            &mut self.buffer,
            particles,
            &format!("t={t:.9} step={step}"),
        );
        let path = Self::frame_path(&self.dir, frame);
        atomic::write(&path, &self.buffer)
            .map_err(|e| format!("cannot write {}: {e}", path.display()))?;
        self.frames.push((frame, t, step));
        let mut csv = String::from("frame,t,step\n");
        for (f, t, s) in &self.frames {
            let _ = writeln!(csv, "{f},{t:.9},{s}");
        }
        let index = self.dir.join("frames.csv");
        atomic::write(&index, csv.as_bytes())
            .map_err(|e| format!("cannot write {}: {e}", index.display()))
    }

    pub fn frames_written(&self) -> usize {
        self.frames.len()
    }
}
