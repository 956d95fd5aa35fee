//! Publishes fluid frames over iceoryx2 (service `<prefix>/fluid/frames`,
//! payload `[FluidParticle]`, header `FrameHeader`). Publishing never blocks:
//! a slow subscriber loses old frames, not the solver's time.

use iceoryx2::port::update_connections::UpdateConnections;
use iceoryx2::prelude::*;

use common::messages::{DescriptionHeader, FluidParticle, FrameHeader, PROTOCOL_VERSION};
use common::services::{self, ServicePrefix};
use common::view::{DESCRIPTION_VERSION, SceneDescription};

pub struct FramePublisher {
    publisher: iceoryx2::port::publisher::Publisher<ipc::Service, [FluidParticle], FrameHeader>,
    // Keeps the service and node alive as long as the publisher.
    _service: services::FluidFrames,
    _node: Node<ipc::Service>,
    description: Option<DescriptionPublisher>,
}

impl FramePublisher {
    /// Opens (or creates) the run's frame service and a publisher for up to
    /// `max_particles` particles per frame (it grows if needed).
    pub fn new(prefix: &ServicePrefix, max_particles: usize) -> Result<Self, String> {
        let node = services::node()?;
        // Resources of crashed runs would otherwise linger.
        let _ = node.try_cleanup_dead_nodes();
        let service = services::open_fluid_frames(&node, prefix)?;
        let publisher = service
            .publisher_builder()
            .initial_max_slice_len(max_particles.max(1))
            .allocation_strategy(AllocationStrategy::PowerOfTwo)
            .backpressure_strategy(BackpressureStrategy::DiscardData)
            .create()
            .map_err(|e| {
                format!(
                    "iceoryx2: cannot create the publisher for {}: {e:?}",
                    prefix.fluid_frames()
                )
            })?;
        Ok(Self {
            publisher,
            _service: service,
            _node: node,
            description: None,
        })
    }

    /// Keeps the run's scene description published alongside the frames.
    pub fn with_description(mut self, description: DescriptionPublisher) -> Self {
        self.description = Some(description);
        self
    }

    /// Hands the history (the description, the latest frame) to subscribers
    /// that connected since the last call; called between steps, so that a
    /// renderer attached late need not wait for the next output frame.
    pub fn refresh(&self) {
        if let Some(d) = &self.description {
            d.refresh();
        }
        let _ = self.publisher.update_connections();
    }

    /// Sends one frame.
    pub fn publish(&self, header: FrameHeader, particles: &[FluidParticle]) -> Result<(), String> {
        let mut sample = self
            .publisher
            .loan_slice_uninit(particles.len())
            .map_err(|e| {
                format!(
                    "iceoryx2: cannot loan a frame of {} particles: {e:?}",
                    particles.len()
                )
            })?;
        if let Some(d) = &self.description {
            d.refresh();
        }
        *sample.user_header_mut() = header;
        let sample = sample.write_from_slice(particles);
        sample
            .send()
            .map_err(|e| format!("iceoryx2: cannot send a frame: {e:?}"))?;
        Ok(())
    }
}

/// Publishes the run's scene description once (service `<prefix>/scene/description`);
/// iceoryx2 keeps it for renderers that subscribe later, while this lives.
pub struct DescriptionPublisher {
    publisher: iceoryx2::port::publisher::Publisher<ipc::Service, [u8], DescriptionHeader>,
    _service: services::SceneDescriptions,
    _node: Node<ipc::Service>,
}

impl DescriptionPublisher {
    pub fn publish(prefix: &ServicePrefix, description: &SceneDescription) -> Result<Self, String> {
        let text = description.to_toml()?;
        let node = services::node()?;
        let service = services::open_scene_description(&node, prefix)?;
        let publisher = service
            .publisher_builder()
            .initial_max_slice_len(text.len().max(1))
            .create()
            .map_err(|e| {
                format!(
                    "iceoryx2: cannot create the publisher for {}: {e:?}",
                    prefix.scene_description()
                )
            })?;
        let mut sample = publisher
            .loan_slice_uninit(text.len())
            .map_err(|e| format!("iceoryx2: cannot loan the scene description: {e:?}"))?;
        *sample.user_header_mut() = DescriptionHeader {
            protocol: PROTOCOL_VERSION,
            version: DESCRIPTION_VERSION,
            bytes: text.len() as u64,
        };
        sample
            .write_from_slice(text.as_bytes())
            .send()
            .map_err(|e| format!("iceoryx2: cannot send the scene description: {e:?}"))?;
        Ok(Self {
            publisher,
            _service: service,
            _node: node,
        })
    }

    /// Hands the description to subscribers that connected since the last call
    /// (iceoryx2 delivers history when the publisher updates its connections).
    pub fn refresh(&self) {
        let _ = self.publisher.update_connections();
    }
}
