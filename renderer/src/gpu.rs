//! The wgpu device: a hardware adapter where there is one, else lavapipe (Mesa's
//! CPU Vulkan driver), which is what CI renders with.

/// Why no device could be opened.
#[derive(Debug)]
pub enum GpuError {
    /// No Vulkan adapter at all.
    NoAdapter(String),
    Device(String),
}

impl std::fmt::Display for GpuError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            GpuError::NoAdapter(e) => write!(
                f,
                "no GPU adapter found ({e}); install Mesa's CPU Vulkan driver: \
                 `apt-get install mesa-vulkan-drivers` (Debian/Ubuntu)"
            ),
            GpuError::Device(e) => write!(f, "cannot open the GPU device: {e}"),
        }
    }
}

impl std::error::Error for GpuError {}

/// An open device and its queue.
pub struct Gpu {
    pub instance: wgpu::Instance,
    pub adapter: wgpu::Adapter,
    pub device: wgpu::Device,
    pub queue: wgpu::Queue,
}

impl Gpu {
    /// A device for offscreen rendering.
    pub fn headless() -> Result<Self, GpuError> {
        let instance = wgpu::Instance::new(Self::instance_descriptor());
        Self::with_instance(instance, None)
    }

    pub(crate) fn instance_descriptor() -> wgpu::InstanceDescriptor {
        let mut desc = wgpu::InstanceDescriptor::new_without_display_handle();
        desc.backends = wgpu::Backends::VULKAN;
        desc.flags = wgpu::InstanceFlags::empty();
        desc
    }

    /// A device that can present to `surface` (when given).
    pub fn with_instance(
        instance: wgpu::Instance,
        surface: Option<&wgpu::Surface<'_>>,
    ) -> Result<Self, GpuError> {
        let adapter = pollster::block_on(instance.request_adapter(&wgpu::RequestAdapterOptions {
            power_preference: wgpu::PowerPreference::HighPerformance,
            force_fallback_adapter: false,
            compatible_surface: surface,
            apply_limit_buckets: false,
        }))
        .map_err(|e| GpuError::NoAdapter(e.to_string()))?;
        let (device, queue) = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
            label: Some("wcsph renderer"),
            // Nothing beyond WebGPU's core: the water is splatted by a compute
            // pass (shaders/splat.wgsl), not blended into 32-bit float targets.
            required_features: wgpu::Features::empty(),
            required_limits: wgpu::Limits::downlevel_defaults().using_resolution(adapter.limits()),
            ..Default::default()
        }))
        .map_err(|e| GpuError::Device(e.to_string()))?;
        Ok(Self {
            instance,
            adapter,
            device,
            queue,
        })
    }

    /// "name (backend, device type)".
    pub fn describe(&self) -> String {
        let info = self.adapter.get_info();
        format!("{} ({:?}, {:?})", info.name, info.backend, info.device_type)
    }

    /// Waits until the queue is idle.
    pub fn wait(&self) {
        let _ = self.device.poll(wgpu::PollType::wait_indefinitely());
    }
}
