//! A running simulation's services: the scene description once, then the
//! latest fluid frame and body poses. Reading never blocks the publishers: the
//! services overwrite a slow subscriber's oldest sample, and the feed keeps only
//! the newest.

use std::collections::VecDeque;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use iceoryx2::port::subscriber::Subscriber;
use iceoryx2::prelude::*;

use common::messages::{
    BodyState, DescriptionHeader, FluidParticle, FrameHeader, PROTOCOL_VERSION, PosesHeader,
};
use common::services::{self, ServicePrefix};
use common::view::SceneDescription;

type Sub<P, H> = Subscriber<ipc::Service, [P], H>;

pub struct Live {
    pub description: SceneDescription,
    /// The newest frame's header and particles.
    pub frame: Option<FrameHeader>,
    pub particles: Vec<FluidParticle>,
    /// The body states of the frame's step, one per body of the description.
    pub bodies: Vec<BodyState>,
    /// Poses received and not yet older than the frame shown, by step.
    recent: VecDeque<(u64, Vec<BodyState>)>,
    frames: Sub<FluidParticle, FrameHeader>,
    frames_service: services::FluidFrames,
    poses: Option<(Sub<BodyState, PosesHeader>, services::BodyPoses)>,
    _node: Node<ipc::Service>,
}

/// Poses kept to pair with frames (steps between two frames are fewer).
const RECENT_POSES: usize = 1024;

/// How often the feed looks for the description while waiting.
const POLL: Duration = Duration::from_millis(20);

impl Live {
    /// Subscribes to the run's services and waits up to `timeout` for the scene
    /// description (the run may not have started yet), or until `stop` is set.
    pub fn connect(
        prefix: &ServicePrefix,
        timeout: Duration,
        stop: &AtomicBool,
    ) -> Result<Self, String> {
        let node = services::node()?;
        let desc_service = services::open_scene_description(&node, prefix)?;
        let desc_sub = desc_service.subscriber_builder().create().map_err(|e| {
            format!(
                "iceoryx2: cannot subscribe to {}: {e:?}",
                prefix.scene_description()
            )
        })?;
        // Subscribe to frames now, so that none is missed while waiting.
        let frames_service = services::open_fluid_frames(&node, prefix)?;
        let frames = frames_service.subscriber_builder().create().map_err(|e| {
            format!(
                "iceoryx2: cannot subscribe to {}: {e:?}",
                prefix.fluid_frames()
            )
        })?;
        // And to poses: the rigid process publishes them from the first step,
        // before a renderer could read from the description that the run has
        // bodies. A run without bodies has no pose publisher; the subscription
        // is dropped once the description says so.
        let poses_service = services::open_body_poses(&node, prefix)?;
        let poses_sub = poses_service.subscriber_builder().create().map_err(|e| {
            format!(
                "iceoryx2: cannot subscribe to {}: {e:?}",
                prefix.body_poses()
            )
        })?;
        let start = Instant::now();
        let description = loop {
            if let Some(sample) = desc_sub
                .receive()
                .map_err(|e| format!("iceoryx2: cannot receive the scene description: {e:?}"))?
            {
                break parse_description(*sample.user_header(), sample.payload())?;
            }
            if stop.load(Ordering::Relaxed) {
                return Err("stopped before the run started".into());
            }
            if start.elapsed() > timeout {
                return Err(format!(
                    "no scene description on {} after {timeout:?}: is a run with this prefix going? \
                     (the launcher hands its prefix over in {})",
                    prefix.scene_description(),
                    services::PREFIX_ENV
                ));
            }
            std::thread::sleep(POLL);
        };
        let poses = (!description.bodies.is_empty()).then_some((poses_sub, poses_service));
        Ok(Self {
            description,
            frame: None,
            particles: Vec::new(),
            bodies: Vec::new(),
            recent: VecDeque::new(),
            frames,
            frames_service,
            poses,
            _node: node,
        })
    }

    /// Takes the newest frame and poses, if any arrived. Returns whether a new
    /// frame did; a malformed message is an error that names what is wrong.
    pub fn poll(&mut self) -> Result<bool, String> {
        let mut newest = None;
        while let Some(s) = self
            .frames
            .receive()
            .map_err(|e| format!("iceoryx2: cannot receive a frame: {e:?}"))?
        {
            newest = Some(s);
        }
        let fresh = if let Some(s) = newest {
            let h = *s.user_header();
            if h.count != s.payload().len() as u64 {
                return Err(format!(
                    "malformed fluid frame {}: header says {} particles, payload has {}",
                    h.frame,
                    h.count,
                    s.payload().len()
                ));
            }
            self.particles.clear();
            self.particles.extend_from_slice(s.payload());
            self.frame = Some(h);
            true
        } else {
            false
        };
        if let Some((sub, _)) = &self.poses {
            let n = self.description.bodies.len();
            while let Some(s) = sub
                .receive()
                .map_err(|e| format!("iceoryx2: cannot receive body poses: {e:?}"))?
            {
                if s.payload().len() != n || s.user_header().count != n as u64 {
                    return Err(format!(
                        "malformed pose message at step {}: {} poses (header: {}) for {n} bodies",
                        s.user_header().step,
                        s.payload().len(),
                        s.user_header().count
                    ));
                }
                if self.recent.len() == RECENT_POSES {
                    self.recent.pop_front();
                }
                self.recent
                    .push_back((s.user_header().step, s.payload().to_vec()));
            }
            // Poses that arrive after their frame change the picture too.
            return Ok(self.pair_poses() || fresh);
        }
        Ok(fresh)
    }

    /// Takes the poses of the shown frame's step (a frame after step n is drawn
    /// with the poses at step n, as the export pairs them), else the newest
    /// before it; drops the older ones.
    fn pair_poses(&mut self) -> bool {
        let step = match self.frame {
            Some(h) => h.step,
            None => u64::MAX,
        };
        let pick = self
            .recent
            .iter()
            .rposition(|(s, _)| *s == step)
            .or_else(|| self.recent.iter().rposition(|(s, _)| *s <= step))
            // Poses of earlier steps missed (before the subscription): the oldest kept.
            .or_else(|| (!self.recent.is_empty()).then_some(0));
        let Some(k) = pick else { return false };
        let changed = self.bodies != self.recent[k].1;
        if changed {
            self.bodies.clone_from(&self.recent[k].1);
        }
        self.recent.drain(..k);
        changed
    }

    /// Whether the solver's frame publisher is closed (the run is over).
    pub fn publisher_gone(&self) -> bool {
        services::frame_publishers(&self.frames_service) == 0
    }

    /// Whether the solver has gone (its frame publisher is closed) and every
    /// frame it sent has been taken.
    pub fn run_ended(&self) -> bool {
        self.publisher_gone() && self.frames.has_samples().map(|h| !h).unwrap_or(true)
    }
}

fn parse_description(
    header: DescriptionHeader,
    payload: &[u8],
) -> Result<SceneDescription, String> {
    if header.protocol != PROTOCOL_VERSION {
        return Err(format!(
            "the run speaks protocol version {} and this renderer {PROTOCOL_VERSION}: \
             use a renderer built from the same wcsph version",
            header.protocol
        ));
    }
    if header.bytes != payload.len() as u64 {
        return Err(format!(
            "malformed scene description: header says {} bytes, payload has {}",
            header.bytes,
            payload.len()
        ));
    }
    let text = std::str::from_utf8(payload)
        .map_err(|e| format!("malformed scene description: not UTF-8 ({e})"))?;
    SceneDescription::from_toml(text)
}
