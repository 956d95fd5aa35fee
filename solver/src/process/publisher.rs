//! Publishes fluid frames over iceoryx2 (service `<prefix>/fluid/frames`,
//! payload `[FluidParticle]`, header `FrameHeader`). Publishing never blocks:
//! a slow subscriber loses old frames, not the solver's time.

use iceoryx2::prelude::*;

use common::messages::{FluidParticle, FrameHeader};
use common::services::{self, ServicePrefix};

pub struct FramePublisher {
    publisher: iceoryx2::port::publisher::Publisher<ipc::Service, [FluidParticle], FrameHeader>,
    // Keeps the service and node alive as long as the publisher.
    _service: services::FluidFrames,
    _node: Node<ipc::Service>,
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
        })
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
        *sample.user_header_mut() = header;
        let sample = sample.write_from_slice(particles);
        sample
            .send()
            .map_err(|e| format!("iceoryx2: cannot send a frame: {e:?}"))?;
        Ok(())
    }
}
