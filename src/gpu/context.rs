//! Getting a GPU: instance, adapter, device, queue. Kept apart from GPU work so tests and
//! players pass their own.

use std::sync::{Arc, Mutex};

/// A device and its queue, with what the adapter said about itself.
pub struct Gpu {
    pub instance: wgpu::Instance,
    pub adapter: wgpu::Adapter,
    pub device: wgpu::Device,
    pub queue: wgpu::Queue,
    faults: Arc<Faults>,
}

/// What the device reported on its own: a loss, or an error no error scope caught. wgpu's
/// default for the latter is a panic; here it is kept and [`Gpu::check`] turns it into a
/// [`GpuError`] at the next wait, so a fault ends the run with a message and an exit code.
#[derive(Default)]
struct Faults {
    lost: Mutex<Option<String>>,
    /// The first uncaptured error (later ones follow from it), and whether it was memory.
    uncaptured: Mutex<Option<(String, bool)>>,
}

#[derive(Debug, thiserror::Error)]
pub enum GpuError {
    #[error(
        "no GPU adapter found ({0}). Without a GPU, install Mesa's CPU Vulkan driver: \
         `sudo apt-get install -y --no-install-recommends mesa-vulkan-drivers libvulkan1` \
         (or run scripts/setup)"
    )]
    NoAdapter(String),
    #[error("the GPU refused a device: {0}")]
    Device(String),
    #[error("{what} needs {bytes} bytes in one storage binding; this GPU allows {limit}")]
    TooLarge {
        what: String,
        bytes: u64,
        limit: u64,
    },
    #[error("{what} needs a buffer of {bytes} bytes; this GPU allows {limit} (max_buffer_size)")]
    BufferTooLarge {
        what: String,
        bytes: u64,
        limit: u64,
    },
    #[error(
        "{what} is {size} pixels on a side; this GPU allows {limit} (max_texture_dimension_2d)"
    )]
    TextureTooLarge { what: String, size: u32, limit: u32 },
    #[error(
        "the GPU ran out of memory for {what}: try a smaller head or --size, or another adapter \
         (WGPU_ADAPTER_NAME)"
    )]
    OutOfMemory { what: String },
    #[error(
        "the GPU device was lost ({0}): the driver reset or the GPU went away; nothing more can \
         be drawn in this run"
    )]
    DeviceLost(String),
    #[error("GPU error: {0}")]
    Wgpu(String),
    #[error("reading back from the GPU failed: {0}")]
    Readback(String),
}

impl crate::exit::ExitCode for GpuError {
    fn exit_code(&self) -> i32 {
        match self {
            GpuError::NoAdapter(_) => crate::exit::NO_ADAPTER,
            _ => crate::exit::GPU,
        }
    }
}

impl Gpu {
    /// A headless device on the best adapter (`WGPU_BACKEND`, `WGPU_ADAPTER_NAME` and
    /// `WGPU_POWER_PREF` respected), on an instance that touches no window system.
    ///
    /// wgpu's own Vulkan instance enables every surface extension the loader offers (Xlib, XCB,
    /// Wayland). Mesa's implicit `VK_LAYER_MESA_device_select` layer sees those and, in
    /// `vkEnumeratePhysicalDevices`, connects to the Wayland and X displays to find the GPU
    /// behind them: without a display that is libwayland's `error: XDG_RUNTIME_DIR is invalid
    /// or not set in the environment.` on stderr (twice, one per call), and with one it is a
    /// needless connection to the X server. Offscreen work needs no surface, so the Vulkan
    /// instance here is made without the window-system extensions; the other backends (GL) get
    /// no display handle, which puts EGL on its surfaceless platform.
    pub fn headless() -> Result<Gpu, GpuError> {
        let desc = wgpu::InstanceDescriptor {
            backends: wgpu::Backends::from_env()
                .unwrap_or(wgpu::Backends::PRIMARY | wgpu::Backends::GL),
            ..wgpu::InstanceDescriptor::new_without_display_handle()
        };
        let by_name = std::env::var_os("WGPU_ADAPTER_NAME").is_some();
        // Vulkan first (it is what wgpu prefers when both have an adapter), the rest only when
        // Vulkan has none (or not the named one), made lazily.
        let mut instances: Vec<wgpu::Instance> = Vec::new();
        if desc.backends.contains(wgpu::Backends::VULKAN) {
            instances.extend(headless_vulkan_instance(&desc));
        }
        let mut others = Some(desc.backends - wgpu::Backends::VULKAN).filter(|b| !b.is_empty());
        let mut last_error = String::from("no backend enabled");
        // The named adapter on any instance before the default adapter of the first.
        let passes: &[bool] = if by_name { &[true, false] } else { &[false] };
        for &named in passes {
            let mut i = 0;
            loop {
                if i == instances.len() {
                    let Some(backends) = others.take() else { break };
                    instances.push(wgpu::Instance::new(wgpu::InstanceDescriptor {
                        backends,
                        ..wgpu::InstanceDescriptor::new_without_display_handle()
                    }));
                }
                match pick_adapter(&instances[i], named) {
                    Ok(adapter) => return Self::from_adapter(instances.swap_remove(i), adapter),
                    Err(e) => last_error = e,
                }
                i += 1;
            }
        }
        Err(GpuError::NoAdapter(last_error))
    }

    /// A device on `adapter` with the adapter's own limits (wgpu's defaults cap buffers at
    /// 256 MiB and bindings at 128 MiB regardless of the hardware).
    pub fn from_adapter(instance: wgpu::Instance, adapter: wgpu::Adapter) -> Result<Gpu, GpuError> {
        let limits = adapter.limits();
        Self::with_limits(instance, adapter, limits)
    }

    /// A device on `adapter` with `limits` (at most the adapter's; tests ask for less to see
    /// a head that does not fit).
    pub fn with_limits(
        instance: wgpu::Instance,
        adapter: wgpu::Adapter,
        limits: wgpu::Limits,
    ) -> Result<Gpu, GpuError> {
        let wanted = wgpu::Features::TIMESTAMP_QUERY;
        let (device, queue) = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
            label: Some("Gpu::device"),
            required_features: adapter.features() & wanted,
            required_limits: limits,
            ..Default::default()
        }))
        .map_err(|e| GpuError::Device(e.to_string()))?;
        let faults = Arc::new(Faults::default());
        let f = faults.clone();
        device.set_device_lost_callback(move |reason, message| {
            if let Ok(mut lost) = f.lost.lock() {
                lost.get_or_insert(format!("{reason:?}: {message}"));
            }
        });
        let f = faults.clone();
        device.on_uncaptured_error(Arc::new(move |e: wgpu::Error| {
            if let Ok(mut slot) = f.uncaptured.lock() {
                let oom = matches!(e, wgpu::Error::OutOfMemory { .. });
                slot.get_or_insert((e.to_string(), oom));
            }
        }));
        Ok(Gpu {
            instance,
            adapter,
            device,
            queue,
            faults,
        })
    }

    /// The device's loss or first uncaptured error since it was made, if any. Sticky: after a
    /// fault every later check fails too.
    pub fn check(&self) -> Result<(), GpuError> {
        if let Some(reason) = self.faults.lost.lock().ok().and_then(|l| l.clone()) {
            return Err(GpuError::DeviceLost(reason));
        }
        match self.faults.uncaptured.lock().ok().and_then(|u| u.clone()) {
            Some((_, true)) => Err(GpuError::OutOfMemory {
                what: "a GPU resource".into(),
            }),
            Some((message, false)) => Err(GpuError::Wgpu(message)),
            None => Ok(()),
        }
    }

    /// Runs `make` (resource creation) inside out-of-memory and validation error scopes, so
    /// a failed allocation is an error naming `what` instead of a panic or a silent invalid
    /// resource.
    pub fn scoped<T>(&self, what: &str, make: impl FnOnce() -> T) -> Result<T, GpuError> {
        let oom = self.device.push_error_scope(wgpu::ErrorFilter::OutOfMemory);
        let validation = self.device.push_error_scope(wgpu::ErrorFilter::Validation);
        let made = make();
        // Scopes pop innermost first; on native the futures are ready at once.
        let invalid = pollster::block_on(validation.pop());
        let out_of_memory = pollster::block_on(oom.pop());
        self.check()?;
        if out_of_memory.is_some() {
            return Err(GpuError::OutOfMemory { what: what.into() });
        }
        if let Some(e) = invalid {
            return Err(GpuError::Wgpu(format!("{what}: {e}")));
        }
        Ok(made)
    }

    /// `Err` when one buffer of `bytes` is more than this device allows.
    pub fn check_buffer_size(&self, what: &str, bytes: u64) -> Result<(), GpuError> {
        let limit = self.device.limits().max_buffer_size;
        if bytes > limit {
            return Err(GpuError::BufferTooLarge {
                what: what.into(),
                bytes,
                limit,
            });
        }
        Ok(())
    }

    /// "llvmpipe (LLVM 15.0.6, 256 bits) (Vulkan, Cpu)".
    pub fn adapter_name(&self) -> String {
        let i = self.adapter.get_info();
        format!("{} ({:?}, {:?})", i.name, i.backend, i.device_type)
    }

    /// Blocks until the queue is idle; then reports a fault the device had meanwhile.
    pub fn wait(&self) -> Result<(), GpuError> {
        self.wait_for(None)
    }

    /// Blocks until `submission` is done (all of the queue's work when `None`); work
    /// submitted after it may still run, which is what keeps frames in flight.
    pub fn wait_for(&self, submission: Option<wgpu::SubmissionIndex>) -> Result<(), GpuError> {
        self.check()?;
        let polled = match self.device.poll(wgpu::PollType::Wait {
            submission_index: submission,
            timeout: None,
        }) {
            // A submission on a lost device returns an index no poll accepts; a poll of the
            // whole queue is what notices the loss, so the check below reports it as such.
            Err(wgpu::PollError::WrongSubmissionIndex(..)) => {
                self.device.poll(wgpu::PollType::wait_indefinitely())
            }
            other => other,
        };
        self.check()?;
        polled
            .map(|_| ())
            .map_err(|e| GpuError::Wgpu(e.to_string()))
    }
}

/// `WGPU_ADAPTER_NAME`'s adapter on `instance` when `named`, else its default adapter.
fn pick_adapter(instance: &wgpu::Instance, named: bool) -> Result<wgpu::Adapter, String> {
    let found = if named {
        pollster::block_on(wgpu::util::initialize_adapter_from_env(instance, None))
    } else {
        pollster::block_on(instance.request_adapter(&wgpu::RequestAdapterOptions {
            power_preference: wgpu::PowerPreference::from_env().unwrap_or_default(),
            ..Default::default()
        }))
    };
    found.map_err(|e| e.to_string())
}

/// Instance extensions for presenting to a window system: surfaces (`VK_KHR_surface`,
/// `VK_KHR_xlib_surface`, `…_xcb_…`, `…_wayland_…`), displays (`VK_KHR_display`, DRM leases)
/// and swapchain colour spaces, which need `VK_KHR_surface`.
fn is_window_system_extension(name: &std::ffi::CStr) -> bool {
    let name = name.to_bytes();
    let has = |part: &[u8]| name.windows(part.len()).any(|w| w == part);
    has(b"_surface") || has(b"_display") || has(b"_swapchain")
}

/// A Vulkan-only instance without window-system extensions (see [`Gpu::headless`]); `None`
/// when there is no Vulkan (no loader or no driver), left to the other backends.
fn headless_vulkan_instance(desc: &wgpu::InstanceDescriptor) -> Option<wgpu::Instance> {
    let hal_desc = wgpu::hal::InstanceDescriptor {
        name: "faplay headless",
        flags: desc.flags,
        memory_budget_thresholds: desc.memory_budget_thresholds,
        backend_options: desc.backend_options.clone(),
        telemetry: None,
        display: None,
    };
    let drop_window_system: Box<wgpu::hal::vulkan::CreateInstanceCallback> =
        Box::new(|args| args.extensions.retain(|e| !is_window_system_extension(e)));
    // SAFETY: the callback removes only window-system extensions. wgpu-hal checks each of
    // them (`shared.extensions.contains`) before the surface calls that need it, and this
    // instance never makes a surface; nothing else it does depends on them.
    let hal = unsafe {
        wgpu::hal::vulkan::Instance::init_with_callback(&hal_desc, Some(drop_window_system))
    }
    .ok()?;
    // The flags match: wgpu-core gives a hal instance `InstanceFlags::default()`, as `desc`.
    // SAFETY: `hal` is a valid Vulkan instance just made, and wgpu owns it from here.
    Some(unsafe { wgpu::Instance::from_hal::<wgpu::hal::api::Vulkan>(hal) })
}

#[cfg(test)]
mod tests {
    use super::is_window_system_extension as ws;

    #[test]
    fn window_system_extensions_are_told_from_the_rest() {
        for e in [
            c"VK_KHR_surface",
            c"VK_KHR_xlib_surface",
            c"VK_KHR_xcb_surface",
            c"VK_KHR_wayland_surface",
            c"VK_KHR_display",
            c"VK_EXT_acquire_drm_display",
            c"VK_KHR_get_display_properties2",
            c"VK_EXT_swapchain_colorspace",
        ] {
            assert!(ws(e), "{e:?}");
        }
        for e in [
            c"VK_KHR_get_physical_device_properties2",
            c"VK_EXT_debug_utils",
            c"VK_KHR_portability_enumeration",
        ] {
            assert!(!ws(e), "{e:?}");
        }
    }
}
