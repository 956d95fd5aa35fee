//! Where a renderer's frames come from: a running simulation's iceoryx2
//! services ([`Live`]) or a finished run's export folder ([`Replay`], played by
//! a [`Playback`] clock). Both give the same things, the scene description and
//! each frame's particles, body poses and time, so the same renderer code
//! draws live and replayed frames.

mod live;
pub mod playback;
pub mod replay;

use std::sync::Arc;
use std::time::Instant;

use common::messages::{BodyState, FluidParticle};
use common::view::SceneDescription;

pub use live::Live;
pub use playback::Playback;
pub use replay::Replay;

use crate::renderer::FrameInput;

/// The frame being shown.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Shown {
    /// Output frame number (as in the export's file names).
    pub frame: u64,
    /// Simulated time, s.
    pub t: f64,
}

/// A replay with its clock and the frame it shows.
pub struct Player {
    pub replay: Replay,
    pub playback: Playback,
    /// The position in the index the clock reached, and the last one read
    /// whole, whose particles and poses are shown.
    position: Option<usize>,
    good: Option<usize>,
    particles: Arc<Vec<FluidParticle>>,
    bodies: Vec<BodyState>,
    /// The frames that could not be read, named once each.
    pub skipped: Vec<String>,
}

impl Player {
    pub fn new(replay: Replay) -> Self {
        let playback = Playback::new(replay.index.iter().map(|r| r.t).collect());
        Self {
            replay,
            playback,
            position: None,
            good: None,
            particles: Arc::new(Vec::new()),
            bodies: Vec::new(),
            skipped: Vec::new(),
        }
    }

    /// Moves the clock on and takes the frame it reaches; whether the picture
    /// changed. A frame that cannot be read is named (once) and the last good
    /// one stays shown.
    fn poll(&mut self, now: Instant) -> bool {
        self.playback.advance(now);
        let k = self.playback.position();
        if self.position == Some(k) {
            return false;
        }
        self.position = Some(k);
        match self.replay.frame(k) {
            Ok((particles, bodies)) => {
                self.particles = particles;
                self.bodies = bodies;
                self.good = Some(k);
            }
            Err(e) => {
                if !self.skipped.contains(&e) {
                    eprintln!("warning: {e}; skipped");
                    self.skipped.push(e);
                }
            }
        }
        true
    }

    pub fn position(&self) -> Option<usize> {
        self.position
    }
}

pub enum Feed {
    Live(Box<Live>),
    Replay(Box<Player>),
}

impl Feed {
    pub fn description(&self) -> &SceneDescription {
        match self {
            Feed::Live(l) => &l.description,
            Feed::Replay(p) => &p.replay.description,
        }
    }

    /// Takes the newest frame (live) or the one the clock reached (replay);
    /// whether the frame to draw changed.
    pub fn poll(&mut self) -> Result<bool, String> {
        match self {
            Feed::Live(l) => l.poll(),
            Feed::Replay(p) => Ok(p.poll(Instant::now())),
        }
    }

    /// The frame to draw.
    pub fn input(&self) -> FrameInput<'_> {
        match self {
            Feed::Live(l) => FrameInput {
                particles: &l.particles,
                bodies: &l.bodies,
                t: l.frame.map(|h| h.t).unwrap_or(0.0),
            },
            Feed::Replay(p) => FrameInput {
                particles: &p.particles,
                bodies: &p.bodies,
                t: p.shown().map(|s| s.t).unwrap_or(0.0),
            },
        }
    }

    pub fn shown(&self) -> Option<Shown> {
        match self {
            Feed::Live(l) => l.frame.map(|h| Shown {
                frame: h.frame,
                t: h.t,
            }),
            Feed::Replay(p) => p.shown(),
        }
    }

    /// The replay's clock, for the player's keys; `None` for a live run.
    pub fn player_mut(&mut self) -> Option<&mut Player> {
        match self {
            Feed::Live(_) => None,
            Feed::Replay(p) => Some(p),
        }
    }

    pub fn player(&self) -> Option<&Player> {
        match self {
            Feed::Live(_) => None,
            Feed::Replay(p) => Some(p),
        }
    }
}

impl Player {
    fn shown(&self) -> Option<Shown> {
        self.good.map(|k| {
            let r = self.replay.index[k];
            Shown {
                frame: r.frame,
                t: r.t,
            }
        })
    }
}
