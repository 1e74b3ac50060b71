//! The window sink (`faplay play`): a winit event loop drives one wgpu surface and the player.
//! Every redraw shows the source at the display clock's stream time (monotonic, looping,
//! pausable) or the newest live state, and hands the frames the player's schedule makes due
//! to the other sinks (a video of what the window shows), rendered offscreen at the window's
//! first size.
//!
//! Keys: Space pauses, Left/Right step one stream frame (pausing), Up/Down or +/− zoom,
//! Escape or Q quit. Left-drag orbits, the wheel zooms.

use super::clock::{Clock, RateMeter};
use super::frame_schedule::Schedule;
use super::frame_sink::{FrameSink, SinkError};
use super::frame_source::FrameSource;
use super::run_player::{Next, Player};
use super::sound_playhead::SoundClock;
use crate::fat::FapValues;
use crate::gpu::{
    Camera, DeformerOptions, Gpu, GpuError, HeadPipeline, OffscreenTarget, read_buffer,
};
use crate::rig::Rig;
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};
use winit::application::ApplicationHandler;
use winit::dpi::{PhysicalPosition, PhysicalSize};
use winit::event::{ElementState, KeyEvent, MouseButton, MouseScrollDelta, WindowEvent};
use winit::event_loop::{ActiveEventLoop, EventLoop};
use winit::keyboard::{Key, NamedKey};
use winit::window::{Window, WindowId};

use crate::gpu::{DEPTH_FORMAT, SAMPLE_COUNT};
pub(crate) const PITCH_LIMIT_DEG: f32 = 80.0;
pub(crate) const ZOOM_RANGE: (f32, f32) = (0.2, 5.0);
/// Degrees of orbit per pixel of drag.
pub(crate) const ORBIT_DEG_PER_PX: f32 = 0.3;
/// Zoom factor per key press or wheel line.
pub(crate) const ZOOM_STEP: f32 = 1.1;
/// Consecutive frames without a surface texture before giving up instead of spinning.
const MAX_SURFACE_FAILURES: u32 = 200;

/// Everything the window needs, already validated.
pub struct PlayJob {
    pub rig: Rig,
    /// What the window shows, and when the other sinks take a frame (a wall-clock schedule).
    pub player: Player,
    /// Sinks fed while the window plays (a video of what it shows); finished when it closes.
    pub sinks: Vec<Box<dyn FrameSink>>,
    /// Set from outside (Ctrl-C) to close the window as if asked to.
    pub stop: Arc<AtomicBool>,
    pub camera: Camera,
    /// sRGB, like `--background`.
    pub background: [f32; 3],
    /// Initial window size in physical pixels.
    pub width: u32,
    pub height: u32,
    /// Close by itself after presenting this many frames (tests, smoke checks).
    pub exit_after_frames: Option<u32>,
    /// On closing, save the last presented frame here (PNG).
    pub screenshot: Option<PathBuf>,
    /// A sound played with the stream: the window's stream time is the time heard from it
    /// (picture follows sound), and pausing or stepping moves both.
    pub sound: Option<Box<dyn SoundClock>>,
}

impl PlayJob {
    /// A job showing `source`, with no sinks, no automatic exit and no screenshot.
    pub fn new(rig: Rig, source: FrameSource, camera: Camera) -> PlayJob {
        let fps = source.fps().unwrap_or(25.0);
        PlayJob {
            rig,
            player: Player::new(source, Schedule::Wall { fps }),
            sinks: Vec::new(),
            stop: Arc::default(),
            camera,
            background: [0.19, 0.2, 0.23],
            width: 800,
            height: 800,
            exit_after_frames: None,
            screenshot: None,
            sound: None,
        }
    }
}

/// What a finished session measured.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct PlayStats {
    /// Frames presented.
    pub frames: u64,
    /// Seconds from the first to the last presented frame.
    pub seconds: f64,
    /// Every title shown, in order (the frame rate is measured once a second).
    pub titles: Vec<String>,
    /// Name of the adapter that drew.
    pub adapter: String,
    /// Format of the window surface's views.
    pub surface_format: String,
    /// Frames handed to the other sinks.
    pub recorded: usize,
}

#[derive(Debug, thiserror::Error)]
pub enum PlayError {
    #[error("no display: set DISPLAY or run under xvfb-run; for images use `faplay render` ({0})")]
    NoDisplay(String),
    #[error("could not open a window: {0}")]
    Window(String),
    #[error(
        "no GPU adapter can draw into this window ({0}). Without a GPU, install Mesa's CPU \
         Vulkan driver: `sudo apt-get install -y --no-install-recommends mesa-vulkan-drivers \
         libvulkan1`; for images without a window use `faplay render`"
    )]
    NoAdapter(String),
    #[error("the window surface: {0}")]
    Surface(String),
    #[error("the GPU device was lost: {0}")]
    DeviceLost(String),
    #[error(transparent)]
    Gpu(#[from] GpuError),
    #[error("--screenshot {path}: {message}")]
    Screenshot { path: String, message: String },
    #[error(transparent)]
    Sink(#[from] SinkError),
}

impl crate::exit::ExitCode for PlayError {
    fn exit_code(&self) -> i32 {
        match self {
            PlayError::NoDisplay(_) => crate::exit::USAGE,
            PlayError::NoAdapter(_) => crate::exit::NO_ADAPTER,
            PlayError::Gpu(e) => e.exit_code(),
            PlayError::Screenshot { .. } => crate::exit::OUTPUT,
            PlayError::Sink(e) => e.exit_code(),
            PlayError::Window(_) | PlayError::Surface(_) | PlayError::DeviceLost(_) => {
                crate::exit::GPU
            }
        }
    }
}

/// Opens the window and plays until it is closed (or `exit_after_frames`). One per process:
/// winit allows a single event loop.
pub fn play_window(job: PlayJob) -> Result<(), PlayError> {
    play_window_stats(job).map(|_| ())
}

/// [`play_window`], returning what it measured.
pub fn play_window_stats(job: PlayJob) -> Result<PlayStats, PlayError> {
    require_display()?;
    let event_loop = build_event_loop()?;
    let mut app = App::new(job);
    let ran = event_loop
        .run_app(&mut app)
        .map_err(|e| PlayError::Window(e.to_string()));
    // Drop the GPU objects before the window they draw into.
    let window = app.window.take();
    app.screen = None;
    drop(window);
    let error = app.error.take().or(ran.err());
    let mut finished = Ok(());
    for sink in app.job.sinks.drain(..) {
        let r = sink.finish(error.is_none());
        if finished.is_ok() {
            finished = r;
        }
    }
    match error {
        Some(e) => Err(e),
        None => finished.map(|()| app.stats).map_err(PlayError::from),
    }
}

/// A window, its surface and an adapter that can draw to it, with the surface's preferred
/// format (sRGB when offered).
pub(crate) struct WindowSurface {
    pub window: Arc<Window>,
    pub instance: wgpu::Instance,
    pub surface: wgpu::Surface<'static>,
    pub adapter: wgpu::Adapter,
    pub caps: wgpu::SurfaceCapabilities,
    pub base: wgpu::TextureFormat,
}

impl WindowSurface {
    /// The surface's configuration at the window's size: `base` format, vsync, two frames of
    /// latency, the first alpha mode offered; `usage` beyond RENDER_ATTACHMENT and the other
    /// view formats (those equal to `base` are dropped) are the caller's.
    pub fn configuration(
        &self,
        usage: wgpu::TextureUsages,
        view_formats: &[wgpu::TextureFormat],
    ) -> wgpu::SurfaceConfiguration {
        let size = self.window.inner_size();
        wgpu::SurfaceConfiguration {
            usage: wgpu::TextureUsages::RENDER_ATTACHMENT | usage,
            format: self.base,
            width: size.width.max(1),
            height: size.height.max(1),
            present_mode: wgpu::PresentMode::AutoVsync,
            desired_maximum_frame_latency: 2,
            color_space: wgpu::SurfaceColorSpace::Auto,
            alpha_mode: self
                .caps
                .alpha_modes
                .first()
                .copied()
                .unwrap_or(wgpu::CompositeAlphaMode::Auto),
            view_formats: view_formats
                .iter()
                .copied()
                .filter(|f| *f != self.base)
                .collect(),
        }
    }
}

/// Opens a window titled `title` of `size` (physical pixels) and finds its adapter
/// (`WGPU_BACKEND` / `WGPU_ADAPTER_NAME` choose, as everywhere).
pub(crate) fn open_window_surface(
    event_loop: &ActiveEventLoop,
    title: String,
    size: (u32, u32),
) -> Result<WindowSurface, PlayError> {
    let attributes = Window::default_attributes()
        .with_title(title)
        .with_inner_size(PhysicalSize::new(size.0.max(1), size.1.max(1)));
    let window = Arc::new(
        event_loop
            .create_window(attributes)
            .map_err(|e| PlayError::Window(e.to_string()))?,
    );
    let instance = wgpu::Instance::new(wgpu::InstanceDescriptor {
        backends: wgpu::Backends::from_env()
            .unwrap_or(wgpu::Backends::PRIMARY | wgpu::Backends::GL),
        ..wgpu::InstanceDescriptor::new_with_display_handle(Box::new(
            event_loop.owned_display_handle(),
        ))
    });
    let surface = instance
        .create_surface(window.clone())
        .map_err(|e| PlayError::Surface(e.to_string()))?;
    let adapter = pollster::block_on(wgpu::util::initialize_adapter_from_env_or_default(
        &instance,
        Some(&surface),
    ))
    .map_err(|e| PlayError::NoAdapter(e.to_string()))?;
    let caps = surface.get_capabilities(&adapter);
    // A format with an sRGB twin first, as that makes it 8-bit RGBA or BGRA: the window and
    // the editor draw into its UNORM twin (the face shader encodes sRGB itself).
    let Some(&base) = caps
        .formats
        .iter()
        .find(|f| f.is_srgb())
        .or(caps.formats.first())
    else {
        return Err(PlayError::Surface(format!(
            "{} offers no format for this window",
            adapter.get_info().name
        )));
    };
    Ok(WindowSurface {
        window,
        instance,
        surface,
        adapter,
        caps,
        base,
    })
}

/// An error unless DISPLAY or WAYLAND_DISPLAY names a display: checked before any loading, so
/// a command that would open a window fails at once without one.
pub fn require_display() -> Result<(), PlayError> {
    if std::env::var_os("DISPLAY").is_none_or(|d| d.is_empty())
        && std::env::var_os("WAYLAND_DISPLAY").is_none_or(|d| d.is_empty())
    {
        return Err(PlayError::NoDisplay("DISPLAY is not set".into()));
    }
    Ok(())
}

/// winit's event loop, from any thread on X11; one per process.
pub(crate) fn build_event_loop() -> Result<EventLoop<()>, PlayError> {
    let mut builder = EventLoop::builder();
    // Tests and callers may run the player off the main thread; X11 allows it.
    #[cfg(target_os = "linux")]
    {
        use winit::platform::x11::EventLoopBuilderExtX11;
        builder.with_any_thread(true);
    }
    builder.build().map_err(|e| match e {
        winit::error::EventLoopError::RecreationAttempt => {
            PlayError::Window("the window was already opened once in this process".into())
        }
        other => PlayError::NoDisplay(other.to_string()),
    })
}

/// The surface and everything drawn into it.
struct Screen {
    gpu: Gpu,
    surface: wgpu::Surface<'static>,
    config: wgpu::SurfaceConfiguration,
    /// The sRGB format the views and the pipeline use (the surface's own or its sRGB view).
    view_format: wgpu::TextureFormat,
    pipeline: HeadPipeline,
    msaa: wgpu::TextureView,
    depth: wgpu::TextureView,
    /// Set from wgpu's callbacks; read every frame.
    gpu_failure: Arc<Mutex<Option<PlayError>>>,
    copy_src: bool,
    /// Draws the frames for the other sinks, at the window's first size.
    recorder: Option<(HeadPipeline, OffscreenTarget)>,
}

#[derive(Default)]
struct Drag {
    active: bool,
    last: Option<PhysicalPosition<f64>>,
}

struct App {
    job: PlayJob,
    name: String,
    clock: Clock,
    camera: Camera,
    window: Option<Arc<Window>>,
    screen: Option<Screen>,
    error: Option<PlayError>,
    stats: PlayStats,
    meter: RateMeter,
    first_frame: Option<Instant>,
    drag: Drag,
    surface_failures: u32,
    last_values: FapValues,
    /// Last measured frame rate, for the title.
    rate: Option<f64>,
    /// The screenshot is written.
    saved: bool,
}

impl App {
    fn new(job: PlayJob) -> App {
        let now = Instant::now();
        // With a sound, picture and sound loop together over the longer of the two.
        let period = match &job.sound {
            Some(sound) => sound.period(),
            None => job.player.source.duration(),
        };
        let name = std::path::Path::new(&job.rig.head.source)
            .file_name()
            .map_or_else(
                || job.rig.head.source.clone(),
                |n| n.to_string_lossy().into_owned(),
            );
        if let Some(sound) = &job.sound {
            sound.set_playing(true, now);
        }
        App {
            camera: job.camera,
            job,
            name,
            clock: Clock::playing(period, now),
            window: None,
            screen: None,
            error: None,
            stats: PlayStats::default(),
            meter: RateMeter::new(now),
            first_frame: None,
            drag: Drag::default(),
            surface_failures: 0,
            last_values: [0.0; crate::mpeg4::NUM_CHANNELS],
            rate: None,
            saved: false,
        }
    }

    fn fail(&mut self, event_loop: &ActiveEventLoop, error: PlayError) {
        if self.error.is_none() {
            self.error = Some(error);
        }
        event_loop.exit();
    }

    /// The stream time shown at `now`: the sound's when one plays, else the monotonic clock's.
    fn stream_time(&self, now: Instant) -> f64 {
        match &self.job.sound {
            Some(sound) => sound.time(now),
            None => self.clock.time(now),
        }
    }

    /// Runs a pause or a step on the clock from where the sound is, then moves the sound to
    /// the clock's new state.
    fn control(&mut self, now: Instant, change: impl FnOnce(&mut Clock)) {
        if let Some(sound) = &self.job.sound {
            let heard = sound.time(now);
            self.clock.seek(heard, now);
        }
        change(&mut self.clock);
        if let Some(sound) = &self.job.sound {
            sound.seek(self.clock.time(now));
            sound.set_playing(self.clock.is_playing(), now);
        }
        self.set_title();
    }

    fn fps(&self) -> f32 {
        self.job.player.source.fps().unwrap_or(25.0)
    }

    fn set_title(&mut self) {
        let mut title = format!("faplay — {}", self.name);
        if let Some(r) = self.rate {
            title.push_str(&format!(" — {r:.1} fps"));
        }
        if !self.clock.is_playing() {
            title.push_str(" — paused");
        }
        if let Some(w) = &self.window {
            w.set_title(&title);
        }
        self.stats.titles.push(title);
    }

    fn open(&mut self, event_loop: &ActiveEventLoop) -> Result<(), PlayError> {
        let opened = open_window_surface(
            event_loop,
            format!("faplay — {}", self.name),
            (self.job.width, self.job.height),
        )?;
        let base = opened.base;
        // The UNORM view, whatever the surface's own format: the face shader encodes sRGB
        // itself, as into the offscreen target (gpu::OFFSCREEN_FORMAT's NOTE), so the window
        // shows the same pixels as `render` writes, at lavapipe's cheaper store.
        let view_format = base.remove_srgb_suffix();
        let copy_src = self.job.screenshot.is_some()
            && opened.caps.usages.contains(wgpu::TextureUsages::COPY_SRC)
            && matches!(
                base.remove_srgb_suffix(),
                wgpu::TextureFormat::Rgba8Unorm | wgpu::TextureFormat::Bgra8Unorm
            );
        let config = opened.configuration(
            if copy_src {
                wgpu::TextureUsages::COPY_SRC
            } else {
                wgpu::TextureUsages::empty()
            },
            &[view_format],
        );
        let WindowSurface {
            window,
            instance,
            surface,
            adapter,
            ..
        } = opened;
        self.window = Some(window.clone());
        let gpu = Gpu::from_adapter(instance, adapter)?;
        let gpu_failure: Arc<Mutex<Option<PlayError>>> = Arc::default();
        {
            let slot = gpu_failure.clone();
            gpu.device.set_device_lost_callback(move |reason, message| {
                if let Ok(mut s) = slot.lock() {
                    s.get_or_insert(PlayError::DeviceLost(format!("{reason:?}: {message}")));
                }
            });
            let slot = gpu_failure.clone();
            gpu.device
                .on_uncaptured_error(Arc::new(move |e: wgpu::Error| {
                    if let Ok(mut s) = slot.lock() {
                        s.get_or_insert(PlayError::Gpu(GpuError::Wgpu(e.to_string())));
                    }
                }));
        }
        surface.configure(&gpu.device, &config);
        let pipeline = HeadPipeline::new(
            &gpu,
            &self.job.rig.head,
            &self.job.rig.fat,
            view_format,
            DeformerOptions::default(),
            self.job.rig.hidden_backs.as_deref(),
        )?;
        let (msaa, depth) = attachments(&gpu, view_format, config.width, config.height);
        let recorder = if self.job.sinks.is_empty() {
            None
        } else {
            let rig = &self.job.rig;
            let backs = rig.hidden_backs.as_deref();
            let pipeline = HeadPipeline::offscreen_culling(&gpu, &rig.head, &rig.fat, backs)?;
            let target = OffscreenTarget::try_new(&gpu, self.job.width, self.job.height)?;
            Some((pipeline, target))
        };
        self.stats.adapter = gpu.adapter_name();
        self.stats.surface_format = format!("{view_format:?}");
        self.screen = Some(Screen {
            gpu,
            surface,
            config,
            view_format,
            pipeline,
            msaa,
            depth,
            gpu_failure,
            copy_src,
            recorder,
        });
        self.set_title();
        window.request_redraw();
        Ok(())
    }

    fn resize(&mut self, size: PhysicalSize<u32>) {
        let Some(s) = self.screen.as_mut() else {
            return;
        };
        if size.width == 0 || size.height == 0 {
            return; // minimised: keep the old configuration until it comes back
        }
        s.config.width = size.width;
        s.config.height = size.height;
        s.surface.configure(&s.gpu.device, &s.config);
        (s.msaa, s.depth) = attachments(&s.gpu, s.view_format, size.width, size.height);
    }

    /// Draws and presents one frame, or none when the surface has no texture to give yet.
    fn redraw(&mut self) -> Result<(), PlayError> {
        let now = Instant::now();
        let t = self.stream_time(now);
        let values = match self.job.player.source.live_mut() {
            Some(live) => {
                // Never waits: takes what has arrived, so a frame is on screen by the next present.
                live.drain();
                live.values()
            }
            None => self.job.player.source.values(t),
        };
        let last = self
            .job
            .exit_after_frames
            .is_some_and(|n| self.stats.frames + 1 >= n as u64);
        let window = self.window.clone();
        let Some(s) = self.screen.as_mut() else {
            return Ok(());
        };
        if let Some(e) = s.gpu_failure.lock().ok().and_then(|mut f| f.take()) {
            return Err(e);
        }
        let (frame, suboptimal) = match s.surface.get_current_texture() {
            wgpu::CurrentSurfaceTexture::Success(f) => (f, false),
            wgpu::CurrentSurfaceTexture::Suboptimal(f) => (f, true),
            wgpu::CurrentSurfaceTexture::Timeout => return Ok(()), // try again next frame
            wgpu::CurrentSurfaceTexture::Occluded => {
                // Hidden: nothing to show, so do not spin a core until it comes back.
                std::thread::sleep(std::time::Duration::from_millis(20));
                return Ok(());
            }
            other => {
                self.surface_failures += 1;
                if self.surface_failures > MAX_SURFACE_FAILURES {
                    return Err(PlayError::Surface(format!(
                        "no texture to draw into after {MAX_SURFACE_FAILURES} tries (last: {})",
                        surface_state(&other)
                    )));
                }
                match other {
                    wgpu::CurrentSurfaceTexture::Outdated => {
                        s.surface.configure(&s.gpu.device, &s.config)
                    }
                    wgpu::CurrentSurfaceTexture::Lost => {
                        if let Some(w) = window {
                            s.surface = s
                                .gpu
                                .instance
                                .create_surface(w)
                                .map_err(|e| PlayError::Surface(e.to_string()))?;
                            s.surface.configure(&s.gpu.device, &s.config);
                        }
                    }
                    wgpu::CurrentSurfaceTexture::Validation => {
                        return Err(PlayError::Surface(
                            "wgpu rejected the surface configuration".into(),
                        ));
                    }
                    _ => {}
                }
                return Ok(());
            }
        };
        self.surface_failures = 0;
        let view = frame.texture.create_view(&wgpu::TextureViewDescriptor {
            format: Some(s.view_format),
            ..Default::default()
        });
        let mut encoder = s
            .gpu
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("play_window::frame"),
            });
        let aspect = s.config.width as f32 / s.config.height as f32;
        s.pipeline.encode_frame(
            &s.gpu,
            &mut encoder,
            &self.job.rig.fat,
            &values,
            &self.camera,
            aspect,
            (&s.msaa, &view, &s.depth),
            self.job.background,
        );
        let capture = (last && s.copy_src && self.job.screenshot.is_some())
            .then(|| SurfaceCapture::encode(&s.gpu, &mut encoder, &frame.texture));
        s.gpu.queue.submit([encoder.finish()]);
        if let Some(w) = &self.window {
            w.pre_present_notify();
        }
        s.gpu.queue.present(frame);
        if suboptimal {
            s.surface.configure(&s.gpu.device, &s.config);
        }
        if let (Some(c), Some(path)) = (capture, &self.job.screenshot) {
            let image = c.read(&s.gpu)?;
            save_png(&image, path)?;
            self.saved = true;
        }
        self.record(now, &values)?;
        self.last_values = values;
        self.stats.frames += 1;
        let first = *self.first_frame.get_or_insert(now);
        self.stats.seconds = (now - first).as_secs_f64();
        if let Some(rate) = self.meter.frame(now) {
            self.rate = Some(rate);
            self.set_title();
        }
        Ok(())
    }

    /// Hands the frames the player's schedule makes due by `now` to the other sinks, each
    /// showing what the window shows now.
    fn record(&mut self, now: Instant, values: &FapValues) -> Result<(), PlayError> {
        let Some((pipeline, target)) = self.screen.as_ref().and_then(|s| s.recorder.as_ref())
        else {
            return Ok(());
        };
        let gpu = &self.screen.as_ref().expect("recorder implies a screen").gpu;
        let never = AtomicBool::new(false);
        while let Next::Frame(due) = self.job.player.next(now, Duration::ZERO, &never) {
            let image = Arc::new(pipeline.render_image(
                gpu,
                target,
                &self.job.rig.fat,
                values,
                &self.camera,
                self.job.background,
            )?);
            for sink in self.job.sinks.iter_mut() {
                sink.push(due.index, &image)?;
            }
            self.stats.recorded += 1;
        }
        Ok(())
    }

    /// The screenshot when it was not copied from the surface (no COPY_SRC there, or closed
    /// before `exit_after_frames`): the last presented state drawn offscreen, which gives the
    /// same pixels.
    fn screenshot_offscreen(&mut self) -> Result<(), PlayError> {
        let (Some(path), Some(s)) = (&self.job.screenshot, &self.screen) else {
            return Ok(());
        };
        if self.saved || self.stats.frames == 0 {
            return Ok(());
        }
        let rig = &self.job.rig;
        let backs = rig.hidden_backs.as_deref();
        let pipeline = HeadPipeline::offscreen_culling(&s.gpu, &rig.head, &rig.fat, backs)?;
        let target = OffscreenTarget::new(&s.gpu, s.config.width, s.config.height);
        let image = pipeline.render_image(
            &s.gpu,
            &target,
            &self.job.rig.fat,
            &self.last_values,
            &self.camera,
            self.job.background,
        )?;
        save_png(&image, path)?;
        self.saved = true;
        Ok(())
    }

    fn key(&mut self, event_loop: &ActiveEventLoop, event: &KeyEvent) {
        if event.state != ElementState::Pressed {
            return;
        }
        let now = Instant::now();
        let fps = self.fps();
        match &event.logical_key {
            Key::Named(NamedKey::Escape) => event_loop.exit(),
            Key::Named(NamedKey::Space) if !event.repeat => self.control(now, |c| c.toggle(now)),
            Key::Named(NamedKey::ArrowLeft) => self.control(now, |c| c.step(-1, fps, now)),
            Key::Named(NamedKey::ArrowRight) => self.control(now, |c| c.step(1, fps, now)),
            Key::Named(NamedKey::ArrowUp) => self.zoom_by(1.0 / ZOOM_STEP),
            Key::Named(NamedKey::ArrowDown) => self.zoom_by(ZOOM_STEP),
            Key::Character(c) => match c.as_str() {
                "q" | "Q" => event_loop.exit(),
                "+" | "=" => self.zoom_by(1.0 / ZOOM_STEP),
                "-" | "_" => self.zoom_by(ZOOM_STEP),
                _ => {}
            },
            _ => {}
        }
    }

    fn zoom_by(&mut self, factor: f32) {
        self.camera.zoom = (self.camera.zoom * factor).clamp(ZOOM_RANGE.0, ZOOM_RANGE.1);
    }

    fn cursor(&mut self, position: PhysicalPosition<f64>) {
        if let (true, Some(last)) = (self.drag.active, self.drag.last) {
            let (dx, dy) = ((position.x - last.x) as f32, (position.y - last.y) as f32);
            // Dragging right turns the face to its left, like turning the head by hand.
            self.camera.yaw_deg = (self.camera.yaw_deg - dx * ORBIT_DEG_PER_PX) % 360.0;
            self.camera.pitch_deg = (self.camera.pitch_deg + dy * ORBIT_DEG_PER_PX)
                .clamp(-PITCH_LIMIT_DEG, PITCH_LIMIT_DEG);
        }
        self.drag.last = Some(position);
    }
}

impl ApplicationHandler for App {
    fn exiting(&mut self, _event_loop: &ActiveEventLoop) {
        if self.error.is_some() {
            return;
        }
        if let Err(e) = self.screenshot_offscreen() {
            self.error = Some(e);
        }
    }

    fn resumed(&mut self, event_loop: &ActiveEventLoop) {
        if self.window.is_some() {
            return;
        }
        if let Err(e) = self.open(event_loop) {
            self.fail(event_loop, e);
        }
    }

    fn window_event(&mut self, event_loop: &ActiveEventLoop, _id: WindowId, event: WindowEvent) {
        match event {
            WindowEvent::CloseRequested | WindowEvent::Destroyed => event_loop.exit(),
            WindowEvent::Resized(size) => self.resize(size),
            WindowEvent::KeyboardInput { event, .. } => self.key(event_loop, &event),
            WindowEvent::MouseInput {
                state,
                button: MouseButton::Left,
                ..
            } => self.drag.active = state == ElementState::Pressed,
            WindowEvent::CursorMoved { position, .. } => self.cursor(position),
            WindowEvent::CursorLeft { .. } => self.drag.last = None,
            WindowEvent::MouseWheel { delta, .. } => {
                let lines = match delta {
                    MouseScrollDelta::LineDelta(_, y) => y,
                    MouseScrollDelta::PixelDelta(p) => p.y as f32 / 40.0,
                };
                self.zoom_by(ZOOM_STEP.powf(-lines));
            }
            WindowEvent::RedrawRequested => {
                if self.job.stop.load(Ordering::SeqCst) {
                    return event_loop.exit();
                }
                if let Err(e) = self.redraw() {
                    return self.fail(event_loop, e);
                }
                let done = self
                    .job
                    .exit_after_frames
                    .is_some_and(|n| self.stats.frames >= n as u64);
                if done {
                    event_loop.exit();
                } else if let Some(w) = &self.window {
                    w.request_redraw();
                }
            }
            _ => {}
        }
    }
}

/// MSAA colour and depth attachments of one size (also the feature-point editor's).
pub fn attachments(
    gpu: &Gpu,
    format: wgpu::TextureFormat,
    width: u32,
    height: u32,
) -> (wgpu::TextureView, wgpu::TextureView) {
    let texture = |label, format| {
        gpu.device
            .create_texture(&wgpu::TextureDescriptor {
                label: Some(label),
                size: wgpu::Extent3d {
                    width,
                    height,
                    depth_or_array_layers: 1,
                },
                mip_level_count: 1,
                sample_count: SAMPLE_COUNT,
                dimension: wgpu::TextureDimension::D2,
                format,
                usage: wgpu::TextureUsages::RENDER_ATTACHMENT,
                view_formats: &[],
            })
            .create_view(&Default::default())
    };
    (
        texture("play_window::msaa", format),
        texture("play_window::depth", DEPTH_FORMAT),
    )
}

fn surface_state(s: &wgpu::CurrentSurfaceTexture) -> &'static str {
    match s {
        wgpu::CurrentSurfaceTexture::Success(_) => "success",
        wgpu::CurrentSurfaceTexture::Suboptimal(_) => "suboptimal",
        wgpu::CurrentSurfaceTexture::Timeout => "timeout",
        wgpu::CurrentSurfaceTexture::Occluded => "occluded",
        wgpu::CurrentSurfaceTexture::Outdated => "outdated",
        wgpu::CurrentSurfaceTexture::Lost => "lost",
        wgpu::CurrentSurfaceTexture::Validation => "validation error",
    }
}

/// A copy of a presented surface texture (RGBA8 or BGRA8) on its way to the CPU.
struct SurfaceCapture {
    buffer: wgpu::Buffer,
    width: u32,
    height: u32,
    padded_row: u32,
    bgra: bool,
}

impl SurfaceCapture {
    fn encode(
        gpu: &Gpu,
        encoder: &mut wgpu::CommandEncoder,
        texture: &wgpu::Texture,
    ) -> SurfaceCapture {
        let (width, height) = (texture.width(), texture.height());
        let padded_row = (4 * width).div_ceil(wgpu::COPY_BYTES_PER_ROW_ALIGNMENT)
            * wgpu::COPY_BYTES_PER_ROW_ALIGNMENT;
        let buffer = gpu.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("play_window::capture"),
            size: padded_row as u64 * height as u64,
            usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        encoder.copy_texture_to_buffer(
            texture.as_image_copy(),
            wgpu::TexelCopyBufferInfo {
                buffer: &buffer,
                layout: wgpu::TexelCopyBufferLayout {
                    offset: 0,
                    bytes_per_row: Some(padded_row),
                    rows_per_image: Some(height),
                },
            },
            texture.size(),
        );
        SurfaceCapture {
            buffer,
            width,
            height,
            padded_row,
            bgra: texture.format().remove_srgb_suffix() == wgpu::TextureFormat::Bgra8Unorm,
        }
    }

    fn read(&self, gpu: &Gpu) -> Result<image::RgbaImage, PlayError> {
        let data = read_buffer(gpu, &self.buffer)?;
        let row = 4 * self.width as usize;
        let mut pixels = Vec::with_capacity(row * self.height as usize);
        for y in 0..self.height as usize {
            let start = y * self.padded_row as usize;
            pixels.extend_from_slice(&data[start..start + row]);
        }
        for p in pixels.chunks_exact_mut(4) {
            if self.bgra {
                p.swap(0, 2);
            }
            p[3] = 255; // the window is opaque whatever the compositor's alpha mode
        }
        image::RgbaImage::from_raw(self.width, self.height, pixels)
            .ok_or_else(|| GpuError::Readback("image size".into()).into())
    }
}

fn save_png(image: &image::RgbaImage, path: &std::path::Path) -> Result<(), PlayError> {
    let err = |message: String| PlayError::Screenshot {
        path: path.display().to_string(),
        message,
    };
    let mut bytes = std::io::Cursor::new(Vec::new());
    image
        .write_to(&mut bytes, image::ImageFormat::Png)
        .map_err(|e| err(e.to_string()))?;
    crate::io_atomic::write_atomic(path, bytes.get_ref()).map_err(|e| err(e.to_string()))
}
