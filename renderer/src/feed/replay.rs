//! A finished run's export folder as a source of frames (`wcsph play DIR`): the
//! scene description from `description.toml`, the frame times from
//! `frames.csv`, the particles from `fluid_NNNNN.ply` and the body poses from
//! `bodies.csv` (layouts in `common::export`).
//!
//! The PLY files are read ahead on a background thread, so playback does not
//! wait on the disk: [`Replay::frame`] tells the reader where playback is, and
//! the reader keeps the next [`AHEAD`] frames (wrapping to the start, for
//! looped playback) and the last [`BEHIND`] in memory. A frame that cannot be
//! read (truncated, missing, without poses) is an error that names it; the
//! others stay readable.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::{Arc, Condvar, Mutex};
use std::thread::JoinHandle;

use common::export::{self, BodyPoses, FrameRow, ply};
use common::messages::{BodyState, FluidParticle};
use common::view::SceneDescription;

/// Frames read ahead of the one shown.
pub const AHEAD: usize = 8;
/// Frames kept behind it (stepping back is then instant).
pub const BEHIND: usize = 2;

/// One frame's particles, or why they could not be read.
type Loaded = Result<Arc<Vec<FluidParticle>>, String>;

pub struct Replay {
    pub dir: PathBuf,
    pub description: SceneDescription,
    /// The frames in the order written (`frames.csv`).
    pub index: Vec<FrameRow>,
    /// Frames per second the run was exported at.
    fps: f64,
    bodies: BodyPoses,
    loader: Loader,
}

impl Replay {
    /// Opens an export folder. Fails, naming the file and what to do, when the
    /// folder lacks its description or index or has no frame; damage to single
    /// frames shows only when they are read.
    pub fn open(dir: &Path) -> Result<Self, String> {
        if !dir.is_dir() {
            return Err(format!(
                "{} is not a folder: give the folder a run exported into (`wcsph run SCENE --export DIR`)",
                dir.display()
            ));
        }
        let path = dir.join(export::DESCRIPTION_FILE);
        let text = std::fs::read_to_string(&path).map_err(|e| {
            format!(
                "cannot read {}: {e}; an export folder holds it from this version on: \
                 run the scene again with --export {}",
                path.display(),
                dir.display()
            )
        })?;
        let description =
            SceneDescription::from_toml(&text).map_err(|e| format!("{}: {e}", path.display()))?;
        let index = export::read_index(dir)?;
        if index.is_empty() {
            return Err(format!(
                "{} lists no frame",
                dir.join(export::FRAMES_INDEX).display()
            ));
        }
        let bodies = export::read_bodies(dir, description.bodies.len())?;
        let paths = index
            .iter()
            .map(|r| export::frame_path(dir, r.frame))
            .collect();
        Ok(Self {
            dir: dir.to_path_buf(),
            description,
            fps: export_fps(&index),
            index,
            bodies,
            loader: Loader::start(paths),
        })
    }

    pub fn len(&self) -> usize {
        self.index.len()
    }

    pub fn is_empty(&self) -> bool {
        self.index.is_empty()
    }

    /// A note when the export holds fewer frames than the run was to write (it
    /// stopped early, or is still being written).
    pub fn incomplete(&self) -> Option<String> {
        let want = self.description.frames as usize;
        (self.len() < want).then(|| {
            format!(
                "{} lists {} of the run's {want} frames: it stopped early or is still running",
                self.dir.join(export::FRAMES_INDEX).display(),
                self.len()
            )
        })
    }

    /// Lines of `bodies.csv` that could not be read.
    pub fn problems(&self) -> &[String] {
        &self.bodies.problems
    }

    /// Frames per second the run was exported at.
    pub fn fps(&self) -> f64 {
        self.fps
    }

    /// The position in the index of the last frame at or before `t` (the first
    /// frame before the first time).
    pub fn at_time(&self, t: f64) -> usize {
        // A frame counts as reached within a thousandth of the frame interval,
        // as the solver lands on frame times only to rounding.
        let eps = 1e-3 / self.fps();
        self.index
            .partition_point(|r| r.t <= t + eps)
            .saturating_sub(1)
    }

    /// Frame `i` of the index: its particles and body poses, waiting for the
    /// reader if it has not got there yet; an error names the frame and file.
    pub fn frame(&self, i: usize) -> Result<(Arc<Vec<FluidParticle>>, Vec<BodyState>), String> {
        let row = self.index[i];
        let particles = self.loader.get(i).map_err(|e| {
            format!(
                "frame {} ({}): {e}",
                row.frame,
                export::frame_path(&self.dir, row.frame).display()
            )
        })?;
        let bodies = self
            .bodies
            .at(row.frame, self.description.bodies.len())
            .map_err(|e| format!("frame {}: {e}", row.frame))?;
        Ok((particles, bodies))
    }
}

/// The frame rate of an index: one over its median interval, rounded to a
/// thousandth (frame times are written to nine decimals); 1 for one frame.
fn export_fps(index: &[FrameRow]) -> f64 {
    let mut dts: Vec<f64> = index.windows(2).map(|w| w[1].t - w[0].t).collect();
    dts.retain(|d| *d > 0.0);
    if dts.is_empty() {
        return 1.0;
    }
    dts.sort_by(f64::total_cmp);
    (1e3 / dts[dts.len() / 2]).round() / 1e3
}

/// What the reader thread and its consumer share.
struct Shared {
    /// The position playback asks for.
    want: usize,
    cache: BTreeMap<usize, Loaded>,
    closed: bool,
}

/// The background reader of PLY files.
struct Loader {
    shared: Arc<(Mutex<Shared>, Condvar)>,
    thread: Option<JoinHandle<()>>,
}

/// How far `k` lies ahead of `want` in a looped sequence of `n`.
fn ahead(k: usize, want: usize, n: usize) -> usize {
    (k + n - want) % n
}

impl Loader {
    fn start(paths: Vec<PathBuf>) -> Self {
        let shared = Arc::new((
            Mutex::new(Shared {
                want: 0,
                cache: BTreeMap::new(),
                closed: false,
            }),
            Condvar::new(),
        ));
        let s = shared.clone();
        let thread = std::thread::Builder::new()
            .name("frame reader".into())
            .spawn(move || read_ahead(&paths, &s))
            .ok();
        Self { shared, thread }
    }

    fn get(&self, i: usize) -> Loaded {
        let (lock, cv) = &*self.shared;
        let mut g = lock.lock().unwrap_or_else(|e| e.into_inner());
        g.want = i;
        cv.notify_all();
        if self.thread.is_none() {
            return Err("no thread could be started to read frames".into());
        }
        loop {
            if let Some(r) = g.cache.get(&i) {
                return r.clone();
            }
            g = cv.wait(g).unwrap_or_else(|e| e.into_inner());
        }
    }
}

impl Drop for Loader {
    fn drop(&mut self) {
        let (lock, cv) = &*self.shared;
        lock.lock().unwrap_or_else(|e| e.into_inner()).closed = true;
        cv.notify_all();
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

fn read_ahead(paths: &[PathBuf], shared: &(Mutex<Shared>, Condvar)) {
    let n = paths.len();
    let (lock, cv) = shared;
    let mut g = lock.lock().unwrap_or_else(|e| e.into_inner());
    while !g.closed {
        let want = g.want;
        g.cache
            .retain(|&k, _| ahead(k, want, n) < AHEAD || ahead(want, k, n) <= BEHIND);
        let next = (0..AHEAD.min(n))
            .map(|d| (want + d) % n)
            .find(|k| !g.cache.contains_key(k));
        match next {
            None => g = cv.wait(g).unwrap_or_else(|e| e.into_inner()),
            Some(k) => {
                drop(g);
                let loaded = read_frame(&paths[k]);
                g = lock.lock().unwrap_or_else(|e| e.into_inner());
                g.cache.insert(k, loaded);
                cv.notify_all();
            }
        }
    }
}

fn read_frame(path: &Path) -> Loaded {
    let bytes = std::fs::read(path).map_err(|e| format!("cannot read it: {e}"))?;
    ply::decode(&bytes)
        .map(|d| Arc::new(d.particles))
        .map_err(|e| format!("damaged: {e}"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn looped_distances() {
        assert_eq!(ahead(3, 1, 10), 2);
        assert_eq!(ahead(0, 9, 10), 1);
        assert_eq!(ahead(9, 0, 10), 9);
    }

    #[test]
    fn frames_are_read_ahead_and_damage_is_named() {
        let dir = std::env::temp_dir().join(format!("wcsph-replay-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let mut buf = Vec::new();
        let mut paths = Vec::new();
        for k in 0..20u64 {
            let ps = vec![
                FluidParticle {
                    x: [k as f32, 0.0, 0.0],
                    ..Default::default()
                };
                3
            ];
            ply::encode(&mut buf, &ps, "test");
            if k == 7 {
                buf.truncate(buf.len() - 5);
            }
            let path = dir.join(format!("{k}.ply"));
            std::fs::write(&path, &buf).unwrap();
            paths.push(path);
        }
        paths[11] = dir.join("missing.ply");
        let loader = Loader::start(paths);
        for k in (0..20).chain([3, 2, 19, 0]) {
            match k {
                7 => assert!(loader.get(k).unwrap_err().contains("damaged")),
                11 => assert!(loader.get(k).unwrap_err().contains("cannot read")),
                _ => assert_eq!(loader.get(k).unwrap()[0].x[0], k as f32),
            }
        }
        // Nothing beyond the window stays in memory.
        let cached = loader.shared.0.lock().unwrap().cache.len();
        assert!(cached <= AHEAD + BEHIND + 1, "{cached} frames cached");
        drop(loader);
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
