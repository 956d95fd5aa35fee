//! Windowed front end (winit): draws the newest frame of a run at the display's
//! pace, or plays an export folder back at real time. Left drag orbits, right
//! drag pans, the wheel zooms; Space pauses (keeps the frame shown); 1-6 pick
//! the view (final, depth, smoothed depth, normals, thickness, shadow map); R
//! resets the camera; Esc or closing the window quits. Played back, also:
//! Left/Right one frame, Home/End, `[`/`]` halve/double the speed, L loops;
//! the title shows frame, time and speed. Closing the window leaves a
//! simulation running. A frame is drawn only when something changed (a new
//! fluid frame, the camera, the view, the size), so an idle window costs a
//! CPU-only machine nothing the solver could use.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

use winit::application::ApplicationHandler;
use winit::event::{ElementState, MouseButton, MouseScrollDelta, WindowEvent};
use winit::event_loop::{ActiveEventLoop, ControlFlow, EventLoop};
use winit::keyboard::{Key, NamedKey};
use winit::window::{Window, WindowId};

use common::services::ServicePrefix;

use crate::camera::CameraState;
use crate::feed::{Feed, Live, Player, Replay};
use crate::globals::DebugView;
use crate::gpu::Gpu;
use crate::renderer::Renderer;

pub struct WindowOptions {
    pub size: (u32, u32),
    /// Close after presenting this many frames (for tests).
    pub frames: Option<u64>,
    pub view: DebugView,
    pub connect_timeout: Duration,
}

struct Open {
    window: Arc<Window>,
    surface: wgpu::Surface<'static>,
    config: wgpu::SurfaceConfiguration,
    gpu: Gpu,
    renderer: Renderer,
}

struct App<'a> {
    feed: Feed,
    opts: &'a WindowOptions,
    stop: &'a AtomicBool,
    open: Option<Open>,
    paused: bool,
    presented: u64,
    error: Option<String>,
    cursor: Option<(f64, f64)>,
    dragging: Option<MouseButton>,
    home: Option<CameraState>,
    /// Whether the picture must be drawn again.
    dirty: bool,
}

/// How often an idle window looks for a new frame.
const IDLE_POLL: Duration = Duration::from_millis(10);
/// How often a playing replay looks at its clock.
const PLAY_POLL: Duration = Duration::from_millis(4);

/// A speed as players show it: 2, 0.5, 0.125.
fn speed_text(speed: f64) -> String {
    let s = format!("{speed:.4}");
    s.trim_end_matches('0').trim_end_matches('.').to_string()
}

/// Runs the window until it is closed. Returns the number of frames presented.
pub fn run_window(
    prefix: &ServicePrefix,
    opts: &WindowOptions,
    stop: &AtomicBool,
) -> Result<u64, String> {
    let feed = Feed::Live(Box::new(Live::connect(prefix, opts.connect_timeout, stop)?));
    show(feed, opts, stop)
}

/// Plays the export folder `dir` in a window until it is closed (looping when
/// `looping`, at `speed` simulated seconds per second). Returns the number of
/// frames presented.
pub fn play_window(
    dir: &std::path::Path,
    opts: &WindowOptions,
    looping: bool,
    speed: f64,
    stop: &AtomicBool,
) -> Result<u64, String> {
    let replay = Replay::open(dir)?;
    for p in replay.problems() {
        eprintln!("warning: {p}; that row is ignored");
    }
    if let Some(note) = replay.incomplete() {
        eprintln!("note: {note}");
    }
    let mut player = Player::new(replay);
    player.playback.looping = looping;
    player.playback.speed = speed;
    show(Feed::Replay(Box::new(player)), opts, stop)
}

fn show(feed: Feed, opts: &WindowOptions, stop: &AtomicBool) -> Result<u64, String> {
    let event_loop = EventLoop::new()
        .map_err(|e| format!("cannot open a window ({e}); without a display, use --headless"))?;
    let mut app = App {
        feed,
        opts,
        stop,
        open: None,
        paused: false,
        presented: 0,
        error: None,
        cursor: None,
        dragging: None,
        home: None,
        dirty: true,
    };
    event_loop
        .run_app(&mut app)
        .map_err(|e| format!("window event loop: {e}"))?;
    match app.error {
        Some(e) => Err(e),
        None => Ok(app.presented),
    }
}

impl App<'_> {
    fn open(&mut self, event_loop: &ActiveEventLoop) -> Result<Open, String> {
        let attrs = Window::default_attributes()
            .with_title(format!("wcsph: {}", self.feed.description().name))
            .with_inner_size(winit::dpi::PhysicalSize::new(
                self.opts.size.0,
                self.opts.size.1,
            ));
        let window = Arc::new(
            event_loop
                .create_window(attrs)
                .map_err(|e| format!("cannot create the window: {e}"))?,
        );
        let instance = wgpu::Instance::new(Gpu::instance_descriptor());
        let surface = instance
            .create_surface(window.clone())
            .map_err(|e| format!("cannot create a surface for the window: {e}"))?;
        let gpu = Gpu::with_instance(instance, Some(&surface)).map_err(|e| e.to_string())?;
        let size = window.inner_size();
        let mut config = surface
            .get_default_config(&gpu.adapter, size.width.max(1), size.height.max(1))
            .ok_or("the window's surface is not supported by the adapter")?;
        // The composite writes linear colour: present through an sRGB format.
        let caps = surface.get_capabilities(&gpu.adapter);
        if let Some(f) = caps.formats.iter().find(|f| f.is_srgb()) {
            config.format = *f;
        }
        config.present_mode = wgpu::PresentMode::AutoVsync;
        surface.configure(&gpu.device, &config);
        let mut renderer = Renderer::new(
            &gpu,
            self.feed.description().clone(),
            config.format,
            (config.width, config.height),
        );
        renderer.debug = self.opts.view;
        self.home = Some(renderer.camera);
        Ok(Open {
            window,
            surface,
            config,
            gpu,
            renderer,
        })
    }

    /// Takes a new fluid frame, if one arrived (not while paused).
    fn take_frame(&mut self) -> Result<(), String> {
        let Some(o) = self.open.as_mut() else {
            return Ok(());
        };
        // A replay pauses its own clock; a live run is paused by not taking frames.
        let paused = self.paused && self.feed.player().is_none();
        if !paused && self.feed.poll()? {
            o.renderer.update(&o.gpu, &self.feed.input());
            self.dirty = true;
        }
        Ok(())
    }

    fn redraw(&mut self) -> Result<(), String> {
        let Some(o) = self.open.as_mut() else {
            return Ok(());
        };
        let frame = match o.surface.get_current_texture() {
            wgpu::CurrentSurfaceTexture::Success(t)
            | wgpu::CurrentSurfaceTexture::Suboptimal(t) => t,
            wgpu::CurrentSurfaceTexture::Outdated | wgpu::CurrentSurfaceTexture::Lost => {
                o.surface.configure(&o.gpu.device, &o.config);
                return Ok(());
            }
            _ => return Ok(()),
        };
        let view = frame.texture.create_view(&Default::default());
        o.renderer.render(&o.gpu, &view);
        o.window.pre_present_notify();
        o.gpu.queue.present(frame);
        self.presented += 1;
        self.dirty = false;
        let view = if o.renderer.debug == DebugView::Final {
            String::new()
        } else {
            format!(" [{}]", o.renderer.debug.name())
        };
        let name = &self.feed.description().name;
        let title = match (self.feed.player(), self.feed.shown()) {
            (Some(p), Some(s)) => format!(
                "wcsph play: {name} - frame {} of {}, t = {:.3} s, {}x{}{}{view}",
                p.position().unwrap_or(0) + 1,
                p.replay.len(),
                s.t,
                speed_text(p.playback.speed),
                if p.playback.playing { "" } else { " (paused)" },
                if p.playback.looping { ", loop" } else { "" },
            ),
            (None, Some(s)) => format!(
                "wcsph: {name} - t = {:.3} s, frame {}{}{view}",
                s.t,
                s.frame,
                if self.paused { " (paused)" } else { "" },
            ),
            (_, None) => format!("wcsph: {name} - waiting for the first frame"),
        };
        o.window.set_title(&title);
        Ok(())
    }
}

impl ApplicationHandler for App<'_> {
    fn about_to_wait(&mut self, event_loop: &ActiveEventLoop) {
        if self.stop.load(Ordering::Relaxed) {
            event_loop.exit();
            return;
        }
        if let Err(e) = self.take_frame() {
            self.error = Some(e);
            event_loop.exit();
            return;
        }
        if self.dirty
            && let Some(o) = &self.open
        {
            o.window.request_redraw();
        }
        // A playing replay looks at its clock at about the display's pace.
        let playing = self.feed.player().is_some_and(|p| p.playback.playing);
        let poll = if playing { PLAY_POLL } else { IDLE_POLL };
        event_loop.set_control_flow(ControlFlow::WaitUntil(std::time::Instant::now() + poll));
    }

    fn resumed(&mut self, event_loop: &ActiveEventLoop) {
        if self.open.is_none() {
            match self.open(event_loop) {
                Ok(o) => {
                    o.window.request_redraw();
                    self.open = Some(o);
                }
                Err(e) => {
                    self.error = Some(e);
                    event_loop.exit();
                }
            }
        }
    }

    fn window_event(&mut self, event_loop: &ActiveEventLoop, _id: WindowId, event: WindowEvent) {
        if self.stop.load(Ordering::Relaxed) {
            event_loop.exit();
            return;
        }
        match event {
            WindowEvent::CloseRequested => event_loop.exit(),
            WindowEvent::Resized(size) => {
                self.dirty = true;
                if let Some(o) = self.open.as_mut()
                    && size.width > 0
                    && size.height > 0
                {
                    o.config.width = size.width;
                    o.config.height = size.height;
                    o.surface.configure(&o.gpu.device, &o.config);
                    o.renderer.resize(&o.gpu, (size.width, size.height));
                }
            }
            WindowEvent::RedrawRequested => {
                if let Err(e) = self.redraw() {
                    self.error = Some(e);
                    event_loop.exit();
                    return;
                }
                if self.opts.frames.is_some_and(|n| self.presented >= n) {
                    event_loop.exit();
                }
            }
            WindowEvent::KeyboardInput { event, .. } if event.state == ElementState::Pressed => {
                self.dirty = true;
                let Some(o) = self.open.as_mut() else { return };
                if let Some(p) = self.feed.player_mut() {
                    let b = &mut p.playback;
                    let mut handled = true;
                    match event.logical_key.as_ref() {
                        Key::Named(NamedKey::Space) => b.toggle(),
                        Key::Named(NamedKey::ArrowRight) => b.step(1),
                        Key::Named(NamedKey::ArrowLeft) => b.step(-1),
                        Key::Named(NamedKey::Home) => b.home(),
                        Key::Named(NamedKey::End) => b.to_end(),
                        Key::Character("]") => b.scale_speed(2.0),
                        Key::Character("[") => b.scale_speed(0.5),
                        Key::Character("l") | Key::Character("L") => b.looping = !b.looping,
                        _ => handled = false,
                    }
                    if handled {
                        return;
                    }
                }
                match event.logical_key.as_ref() {
                    Key::Named(NamedKey::Escape) => event_loop.exit(),
                    Key::Named(NamedKey::Space) => self.paused = !self.paused,
                    Key::Character("r") | Key::Character("R") => {
                        if let Some(home) = self.home {
                            o.renderer.camera = home;
                        }
                    }
                    Key::Character(c) => {
                        if let Some(v) = c
                            .parse::<usize>()
                            .ok()
                            .and_then(|k| DebugView::ALL.get(k.wrapping_sub(1)))
                        {
                            o.renderer.debug = *v;
                        }
                    }
                    _ => {}
                }
            }
            WindowEvent::MouseInput { state, button, .. } => {
                self.dragging = (state == ElementState::Pressed).then_some(button);
            }
            WindowEvent::CursorMoved { position, .. } => {
                if let (Some(o), Some((x0, y0)), Some(button)) =
                    (self.open.as_mut(), self.cursor, self.dragging)
                {
                    let h = o.config.height.max(1) as f32;
                    let dx = (position.x - x0) as f32 / h;
                    let dy = (position.y - y0) as f32 / h;
                    match button {
                        MouseButton::Left => o.renderer.camera.orbit(dx * 3.0, dy * 3.0),
                        _ => o.renderer.camera.pan(-dx, dy),
                    }
                    self.dirty = true;
                }
                self.cursor = Some((position.x, position.y));
            }
            WindowEvent::MouseWheel { delta, .. } => {
                if let Some(o) = self.open.as_mut() {
                    let lines = match delta {
                        MouseScrollDelta::LineDelta(_, y) => y,
                        MouseScrollDelta::PixelDelta(p) => p.y as f32 / 40.0,
                    };
                    o.renderer.camera.zoom(0.9f32.powf(lines));
                    self.dirty = true;
                }
            }
            _ => {}
        }
    }
}
