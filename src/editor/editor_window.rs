//! The feature-point editor's window (`faplay fp`): the head drawn by the GPU renderer, its
//! points labelled and a panel drawn by egui over it, and the head re-cloned from the points
//! after every edit while it plays a stream or one FAP.
//!
//! Mouse: a left click on the head places the selected point where the ray under the cursor
//! meets the surface (a press near a drawn point selects it first); dragging moves it. Right
//! drag orbits, the wheel zooms. Keys: N / Down and P / Up step through the MPEG-4 list,
//! Delete removes the selected point, [ and ] choose the FAP, - and = change its value,
//! Space plays or pauses the stream, S saves (Y confirms replacing a file, N cancels), Q or
//! Escape quits.

use super::edit_points::PointEditor;
use super::pick_ray::{head_to_pixel, pixel_ray};
use crate::clone::{CloneOptions, CloneSource, Recloner};
use crate::fat::{FapValues, Fat, FatCsr, pose, pose_vertex};
use crate::gpu::{Camera, DeformerOptions, Gpu, HeadPipeline};
use crate::head::{
    FeaturePoints, Head, Label, RayCaster, SidecarNotes, SurfacePoint, surface_points_json_with,
};
use crate::mpeg4::{FAPS, FEATURE_POINTS, NUM_FAPS};
use crate::player::{
    FrameSource, ORBIT_DEG_PER_PX, PITCH_LIMIT_DEG, PlayError, WindowSurface, ZOOM_RANGE,
    ZOOM_STEP, attachments, open_window_surface,
};
use std::path::PathBuf;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;
use winit::application::ApplicationHandler;
use winit::dpi::{PhysicalPosition, PhysicalSize};
use winit::event::{ElementState, MouseButton, MouseScrollDelta, WindowEvent};
use winit::event_loop::ActiveEventLoop;
use winit::keyboard::{Key, NamedKey};
use winit::window::{Window, WindowId};

/// A press this close (physical pixels) to a drawn point picks that point up.
const PICK_RADIUS_PX: f32 = 10.0;
/// FAP value change per key press.
const FAP_STEP: f32 = 100.0;
/// Width of the panel, logical points.
const PANEL_WIDTH: f32 = 300.0;

/// Everything the editor needs, already loaded and validated.
pub struct EditJob {
    /// The head being edited.
    pub head: Head,
    /// Its points as loaded (may be empty).
    pub points: FeaturePoints,
    /// What the loaded sidecar said beside them (`fp --auto`'s method and confidence, the
    /// labels not placed): kept on saving for every point the user did not move.
    pub notes: SidecarNotes,
    /// What the head is re-cloned from, and how.
    pub source: CloneSourceOwned,
    pub clone: CloneOptions,
    /// `--stream`: played while editing.
    pub stream: Option<FrameSource>,
    /// Where saving writes.
    pub output: PathBuf,
    /// Saving may replace `output` without asking (`--force`).
    pub replace: bool,
    pub camera: Camera,
    /// sRGB, like `--background`.
    pub background: [f32; 3],
    pub width: u32,
    pub height: u32,
    /// Set from outside (Ctrl-C) to close the window.
    pub stop: Arc<AtomicBool>,
}

/// A clone source that owns its parts.
pub struct CloneSourceOwned {
    pub head: Head,
    pub fat: Fat,
    pub feature_points: FeaturePoints,
}

/// What the editor tells its caller as it goes (the program prints them).
#[derive(Debug, Clone, PartialEq)]
pub enum EditEvent {
    /// The first frame is on screen.
    Ready,
    /// A point was put at a surface location.
    Placed { label: Label, at: SurfacePoint },
    /// The points were written.
    Saved { path: PathBuf, points: usize },
    /// A save wants confirmation to replace a file.
    AskOverwrite { path: PathBuf },
    /// A re-clone finished, in this many milliseconds (`first`: nothing kept from before).
    Recloned { ms: f64, first: bool },
    /// A note for the user (a failed clone, a failed save).
    Note(String),
}

/// How the editor ended.
#[derive(Debug, Clone, PartialEq)]
pub struct EditOutcome {
    /// The points at the end.
    pub points: FeaturePoints,
    /// Edits not saved.
    pub unsaved: bool,
}

/// Opens the editor and runs until it is closed. One per process (winit's event loop).
pub fn run_editor(
    job: EditJob,
    report: &mut dyn FnMut(&EditEvent),
) -> Result<EditOutcome, PlayError> {
    crate::player::require_display()?;
    let event_loop = crate::player::build_event_loop()?;
    let source = CloneSource {
        head: &job.source.head,
        fat: &job.source.fat,
        feature_points: &job.source.feature_points,
    };
    let mut app = App {
        recloner: Recloner::new(source, &job.head, job.clone),
        editor: PointEditor::new(job.points.clone()),
        job: &job,
        report,
        camera: job.camera,
        window: None,
        screen: None,
        egui: None,
        error: None,
        fat: Fat {
            fapu: job.source.fat.fapu,
            meshes: Vec::new(),
            transforms: Vec::new(),
        },
        csr: None,
        cloned_revision: None,
        status: String::new(),
        clone_error: None,
        doubts: Vec::new(),
        cursor: None,
        dragging_point: false,
        orbiting: false,
        fap: 3,
        fap_value: 0.0,
        playing: job.stream.is_some(),
        clock_start: Instant::now(),
        paused_at: 0.0,
        ask_overwrite: false,
        overwrite_ok: job.replace,
        ask_quit: false,
        ready: false,
        values: [0.0; crate::mpeg4::NUM_CHANNELS],
    };
    let ran = event_loop
        .run_app(&mut app)
        .map_err(|e| PlayError::Window(e.to_string()));
    let window = app.window.take();
    app.egui = None;
    app.screen = None;
    drop(window);
    if let Some(e) = app.error.take() {
        return Err(e);
    }
    ran?;
    Ok(EditOutcome {
        unsaved: app.editor.unsaved(),
        points: app.editor.points.clone(),
    })
}

struct Screen {
    gpu: Gpu,
    surface: wgpu::Surface<'static>,
    config: wgpu::SurfaceConfiguration,
    /// The plain (UNORM) view format of the surface, for the head and egui alike: the face
    /// shader encodes sRGB itself (gpu::OFFSCREEN_FORMAT's NOTE), egui blends in gamma space.
    format: wgpu::TextureFormat,
    pipeline: HeadPipeline,
    msaa: wgpu::TextureView,
    depth: wgpu::TextureView,
}

struct Egui {
    ctx: egui::Context,
    state: egui_winit::State,
    renderer: egui_wgpu::Renderer,
}

struct App<'a, 'r> {
    job: &'a EditJob,
    recloner: Recloner<'a>,
    editor: PointEditor,
    report: &'r mut dyn FnMut(&EditEvent),
    camera: Camera,
    window: Option<Arc<Window>>,
    screen: Option<Screen>,
    egui: Option<Egui>,
    error: Option<PlayError>,
    /// The tables shown, from the points at `cloned_revision`.
    fat: Fat,
    csr: Option<FatCsr>,
    cloned_revision: Option<u64>,
    status: String,
    clone_error: Option<String>,
    /// Points the last clone doubted and dropped, with the reasons.
    doubts: Vec<String>,
    cursor: Option<PhysicalPosition<f64>>,
    dragging_point: bool,
    orbiting: bool,
    /// The FAP the slider sets (1-based) and its value (in its FAPU).
    fap: u8,
    fap_value: f32,
    playing: bool,
    clock_start: Instant,
    paused_at: f64,
    ask_overwrite: bool,
    /// The user agreed to replace the output file this session.
    overwrite_ok: bool,
    ask_quit: bool,
    ready: bool,
    /// FAP values drawn this frame.
    values: FapValues,
}

impl App<'_, '_> {
    fn open(&mut self, event_loop: &ActiveEventLoop) -> Result<(), PlayError> {
        let opened =
            open_window_surface(event_loop, self.title(), (self.job.width, self.job.height))?;
        let format = opened.base.remove_srgb_suffix();
        let config = opened.configuration(wgpu::TextureUsages::empty(), &[format]);
        let WindowSurface {
            window,
            instance,
            surface,
            adapter,
            ..
        } = opened;
        self.window = Some(window.clone());
        let gpu = Gpu::from_adapter(instance, adapter)?;
        surface.configure(&gpu.device, &config);
        let pipeline = HeadPipeline::new(
            &gpu,
            &self.job.head,
            &self.fat,
            format,
            DeformerOptions::default(),
            // The editor re-clones after each edit: the backs found for the first tables
            // would not hold for the next.
            None,
        )?;
        let (msaa, depth) = attachments(&gpu, format, config.width, config.height);
        let ctx = egui::Context::default();
        ctx.set_fonts(fonts());
        let max_texture = gpu.device.limits().max_texture_dimension_2d as usize;
        let state = egui_winit::State::new(
            ctx.clone(),
            egui::ViewportId::ROOT,
            &window,
            Some(window.scale_factor() as f32),
            None,
            Some(max_texture),
        );
        let renderer =
            egui_wgpu::Renderer::new(&gpu.device, format, egui_wgpu::RendererOptions::default());
        self.egui = Some(Egui {
            ctx,
            state,
            renderer,
        });
        self.screen = Some(Screen {
            gpu,
            surface,
            config,
            format,
            pipeline,
            msaa,
            depth,
        });
        window.request_redraw();
        Ok(())
    }

    fn title(&self) -> String {
        let name = std::path::Path::new(&self.job.head.source)
            .file_name()
            .map_or_else(
                || self.job.head.source.clone(),
                |n| n.to_string_lossy().into_owned(),
            );
        format!("faplay fp — {name}")
    }

    fn say(&mut self, event: EditEvent) {
        (self.report)(&event);
    }

    /// Re-clones when the points changed since the tables shown, and puts the new tables on
    /// the GPU.
    fn reclone_if_stale(&mut self) -> Result<(), PlayError> {
        if self.cloned_revision == Some(self.editor.revision) {
            return Ok(());
        }
        self.cloned_revision = Some(self.editor.revision);
        let start = Instant::now();
        match self.recloner.reclone(&self.editor.points) {
            Ok((fat, r)) => {
                let ms = start.elapsed().as_secs_f64() * 1e3;
                self.clone_error = None;
                self.doubts = r.clone.dropped.clone();
                self.status = format!("re-cloned in {ms:.0} ms");
                self.fat = fat;
                self.csr = Some(FatCsr::build(&self.job.head, &self.fat));
                if let Some(s) = self.screen.as_mut() {
                    s.pipeline.set_tables(
                        &s.gpu,
                        &self.job.head,
                        &self.fat,
                        DeformerOptions::default(),
                    )?;
                }
                self.say(EditEvent::Recloned { ms, first: r.first });
            }
            Err(e) => {
                let note = format!("not cloned (the head stays as it was): {e}");
                self.clone_error = Some(note.clone());
                self.say(EditEvent::Note(note));
            }
        }
        Ok(())
    }

    /// The FAP values to show now: the stream at the clock's time, else the slider's FAP.
    fn current_values(&self) -> FapValues {
        if let Some(stream) = self
            .job
            .stream
            .as_ref()
            .filter(|_| self.playing || self.paused_at > 0.0)
        {
            let d = stream.duration().max(1e-6);
            let t = if self.playing {
                (self.clock_start.elapsed().as_secs_f64() + self.paused_at) % d
            } else {
                self.paused_at
            };
            return stream.values(t);
        }
        let mut v = [0.0; crate::mpeg4::NUM_CHANNELS];
        v[self.fap as usize - 1] = self.fap_value;
        v
    }

    /// Where each point is drawn now (head frame), following the pose shown.
    fn posed_points(&self) -> Vec<(Label, glam::Vec3)> {
        let transforms =
            crate::fat::mesh_transforms(&self.fat, self.job.head.meshes.len(), &self.values);
        self.editor
            .points
            .points
            .iter()
            .map(|(l, sp)| {
                let p = match &self.csr {
                    Some(csr) => {
                        let tri = self.job.head.meshes[sp.mesh].triangles[sp.triangle as usize];
                        (0..3)
                            .map(|k| {
                                sp.barycentric[k]
                                    * pose_vertex(
                                        &self.job.head,
                                        csr,
                                        &self.values,
                                        sp.mesh,
                                        tri[k] as usize,
                                        &transforms[sp.mesh],
                                    )
                            })
                            .sum()
                    }
                    None => sp.position(&self.job.head),
                };
                (*l, p)
            })
            .collect()
    }

    /// The surface point under `pixel` on the head as drawn now.
    fn hit(&self, pixel: PhysicalPosition<f64>) -> Option<SurfacePoint> {
        let s = self.screen.as_ref()?;
        let size = (s.config.width, s.config.height);
        let (origin, dir) = pixel_ray(&self.camera, size, (pixel.x as f32, pixel.y as f32));
        let caster = match (&self.csr, self.values.iter().any(|v| *v != 0.0)) {
            (Some(csr), true) => RayCaster::posed(
                &self.job.head,
                pose(&self.job.head, &self.fat, csr, &self.values),
            ),
            _ => RayCaster::new(&self.job.head),
        };
        caster.cast(origin, dir).map(|(sp, _)| sp)
    }

    fn press(&mut self, pixel: PhysicalPosition<f64>) {
        let Some(s) = self.screen.as_ref() else {
            return;
        };
        let size = (s.config.width, s.config.height);
        let near = self
            .posed_points()
            .into_iter()
            .filter_map(|(l, p)| {
                let (x, y) = head_to_pixel(&self.camera, size, p)?;
                let d = ((x - pixel.x as f32).powi(2) + (y - pixel.y as f32).powi(2)).sqrt();
                (d <= PICK_RADIUS_PX).then_some((l, d))
            })
            .min_by(|a, b| a.1.total_cmp(&b.1));
        if let Some((label, _)) = near {
            self.editor.select(label);
        }
        self.dragging_point = true;
        if !self.place_at(pixel) {
            let note = format!(
                "nothing of the head under the cursor at ({:.0}, {:.0})",
                pixel.x, pixel.y
            );
            self.status = note.clone();
            self.say(EditEvent::Note(note));
        }
    }

    /// Puts the selected point under `pixel`; false when the ray there misses the head.
    fn place_at(&mut self, pixel: PhysicalPosition<f64>) -> bool {
        let Some(at) = self.hit(pixel) else {
            return false;
        };
        let before = self.editor.revision;
        self.editor.place(at);
        if self.editor.revision != before {
            let label = self.editor.selected_label();
            self.say(EditEvent::Placed { label, at });
        }
        true
    }

    /// Writes the points (asks first when that would replace a file not written this session).
    fn save(&mut self, confirmed: bool) {
        let path = self.job.output.clone();
        if path.exists() && !(self.overwrite_ok || confirmed) {
            self.ask_overwrite = true;
            self.say(EditEvent::AskOverwrite { path });
            return;
        }
        self.ask_overwrite = false;
        // A point the user moved or placed was placed by hand: its old notes no longer hold.
        let kept = |l: &Label| self.job.points.points.get(l) == self.editor.points.points.get(l);
        let notes = SidecarNotes {
            method: self
                .job
                .notes
                .method
                .clone()
                .into_iter()
                .filter(|(l, _)| kept(l))
                .collect(),
            confidence: self
                .job
                .notes
                .confidence
                .clone()
                .into_iter()
                .filter(|(l, _)| kept(l))
                .collect(),
            not_placed: self.job.notes.not_placed.clone(),
        };
        let text = surface_points_json_with(&self.editor.points, &self.job.head, &notes);
        match crate::io_atomic::write_atomic(&path, text.as_bytes()) {
            Ok(()) => {
                self.overwrite_ok = true;
                self.editor.saved_revision = self.editor.revision;
                self.status = format!(
                    "saved {} points to {}",
                    self.editor.points.points.len(),
                    path.display()
                );
                self.say(EditEvent::Saved {
                    path,
                    points: self.editor.points.points.len(),
                });
            }
            Err(e) => {
                let note = format!("could not save {}: {e}", path.display());
                self.status = note.clone();
                self.say(EditEvent::Note(note));
            }
        }
    }

    fn quit(&mut self, event_loop: &ActiveEventLoop, confirmed: bool) {
        if self.editor.unsaved() && !confirmed {
            self.ask_quit = true;
            return;
        }
        event_loop.exit();
    }

    fn toggle_play(&mut self) {
        if self.job.stream.is_none() {
            return;
        }
        if self.playing {
            let d = self
                .job
                .stream
                .as_ref()
                .map_or(1.0, |s| s.duration().max(1e-6));
            self.paused_at = (self.clock_start.elapsed().as_secs_f64() + self.paused_at) % d;
        } else {
            self.clock_start = Instant::now();
        }
        self.playing = !self.playing;
    }

    fn step_fap(&mut self, by: i32) {
        // FAPs 1 and 2 are high-level (visemes, expressions); the slider sets 3..=68.
        let n = NUM_FAPS as i32 - 2;
        self.fap = ((self.fap as i32 - 3 + by).rem_euclid(n) + 3) as u8;
    }

    fn key(&mut self, event_loop: &ActiveEventLoop, key: &Key) {
        if self.ask_overwrite {
            match key {
                Key::Character(c) if c.eq_ignore_ascii_case("y") => self.save(true),
                Key::Character(c) if c.eq_ignore_ascii_case("n") => self.ask_overwrite = false,
                Key::Named(NamedKey::Escape) => self.ask_overwrite = false,
                _ => {}
            }
            return;
        }
        if self.ask_quit {
            match key {
                Key::Character(c) if c.eq_ignore_ascii_case("y") => event_loop.exit(),
                Key::Character(c) if c.eq_ignore_ascii_case("n") => self.ask_quit = false,
                Key::Named(NamedKey::Escape) => self.ask_quit = false,
                _ => {}
            }
            return;
        }
        match key {
            Key::Named(NamedKey::Escape) => self.quit(event_loop, false),
            Key::Named(NamedKey::ArrowDown) => self.editor.step(1),
            Key::Named(NamedKey::ArrowUp) => self.editor.step(-1),
            Key::Named(NamedKey::Delete) | Key::Named(NamedKey::Backspace) => {
                self.editor.remove_selected();
            }
            Key::Named(NamedKey::Space) => self.toggle_play(),
            Key::Character(c) => match c.to_ascii_lowercase().as_str() {
                "q" => self.quit(event_loop, false),
                "n" => self.editor.step(1),
                "p" => self.editor.step(-1),
                "s" => self.save(false),
                "[" => self.step_fap(-1),
                "]" => self.step_fap(1),
                "-" => self.fap_value -= FAP_STEP,
                "=" | "+" => self.fap_value += FAP_STEP,
                "0" => self.fap_value = 0.0,
                _ => {}
            },
            _ => {}
        }
    }

    /// The panel and the labels, for one frame.
    fn ui(&mut self, ui: &mut egui::Ui, labels: &[(Label, (f32, f32))], ppp: f32) -> UiActions {
        let mut act = UiActions::default();
        let selected = self.editor.selected_label();
        let painter = ui.ctx().layer_painter(egui::LayerId::background());
        for (l, (x, y)) in labels {
            let at = egui::pos2(x / ppp, y / ppp);
            let on = *l == selected;
            let colour = if on {
                egui::Color32::from_rgb(255, 210, 60)
            } else {
                egui::Color32::from_rgb(80, 220, 255)
            };
            painter.circle_filled(at, if on { 5.0 } else { 3.5 }, colour);
            painter.text(
                at + egui::vec2(6.0, -6.0),
                egui::Align2::LEFT_BOTTOM,
                l.to_string(),
                egui::FontId::proportional(if on { 15.0 } else { 12.0 }),
                colour,
            );
        }
        egui::Panel::right("points")
            .exact_size(PANEL_WIDTH)
            .resizable(false)
            .show(ui, |ui| {
                let info = self.editor.selected_info();
                ui.heading(format!("Feature point {}", info.label));
                ui.label(info.description);
                if !info.moved_by.is_empty() {
                    let faps: Vec<String> = info
                        .moved_by
                        .iter()
                        .filter_map(|&f| crate::mpeg4::Channel::of(f))
                        .map(|c| format!("{} {}", c.number(), c.name()))
                        .collect();
                    ui.small(format!("FAPs defined here: {}", faps.join(", ")));
                }
                match self.editor.points.points.get(&selected) {
                    Some(sp) => ui.label(format!(
                        "placed: mesh {:?}, triangle {}",
                        self.job.head.meshes[sp.mesh].name, sp.triangle
                    )),
                    None => ui.label("not placed: click the head to place it"),
                };
                ui.horizontal(|ui| {
                    act.previous |= ui.button("< previous (P)").clicked();
                    act.next |= ui.button("next (N) >").clicked();
                });
                act.remove |= ui.button("remove this point (Delete)").clicked();
                ui.separator();
                ui.label(format!(
                    "{} of {} MPEG-4 points placed",
                    self.editor.points.points.len(),
                    FEATURE_POINTS.len()
                ));
                egui::ScrollArea::vertical()
                    .max_height(220.0)
                    .show(ui, |ui| {
                        for (i, p) in FEATURE_POINTS.iter().enumerate() {
                            let label = Label {
                                group: p.group,
                                index: p.index,
                            };
                            let placed = self.editor.points.points.contains_key(&label);
                            let text = format!(
                                "{} {} {}",
                                if placed { "*" } else { " " },
                                p.label,
                                p.description
                            );
                            if ui
                                .selectable_label(i == self.editor.selected, text)
                                .clicked()
                            {
                                act.select = Some(label);
                            }
                        }
                    });
                ui.separator();
                ui.heading("Preview");
                if self.job.stream.is_some() {
                    let mut playing = self.playing;
                    if ui
                        .checkbox(&mut playing, "play the stream (Space)")
                        .changed()
                    {
                        act.toggle_play = true;
                    }
                }
                let fap = &FAPS[self.fap as usize - 1];
                ui.horizontal(|ui| {
                    act.fap_down |= ui.button("< [").clicked();
                    ui.label(format!("FAP {} {}", fap.number, fap.name));
                    act.fap_up |= ui.button("] >").clicked();
                });
                ui.add(egui::Slider::new(&mut self.fap_value, -1000.0..=1000.0).text("value"));
                ui.separator();
                ui.label(&self.status);
                if let Some(e) = &self.clone_error {
                    ui.colored_label(egui::Color32::from_rgb(255, 120, 100), e);
                }
                for d in &self.doubts {
                    ui.colored_label(egui::Color32::from_rgb(255, 170, 90), d);
                }
                ui.separator();
                act.save |= ui
                    .button(format!("save (S) to {}", self.job.output.display()))
                    .clicked();
                if self.editor.unsaved() {
                    ui.label("unsaved edits");
                }
                if self.ask_overwrite {
                    ui.colored_label(
                        egui::Color32::from_rgb(255, 210, 60),
                        format!("{} exists. Replace it?", self.job.output.display()),
                    );
                    ui.horizontal(|ui| {
                        act.confirm_save |= ui.button("replace (Y)").clicked();
                        act.cancel |= ui.button("cancel (N)").clicked();
                    });
                }
                if self.ask_quit {
                    ui.colored_label(
                        egui::Color32::from_rgb(255, 210, 60),
                        "Quit without saving the edits?",
                    );
                    ui.horizontal(|ui| {
                        act.confirm_quit |= ui.button("quit (Y)").clicked();
                        act.cancel |= ui.button("keep editing (N)").clicked();
                    });
                }
            });
        act
    }

    fn apply(&mut self, event_loop: &ActiveEventLoop, act: UiActions) {
        if act.previous {
            self.editor.step(-1);
        }
        if act.next {
            self.editor.step(1);
        }
        if let Some(l) = act.select {
            self.editor.select(l);
        }
        if act.remove {
            self.editor.remove_selected();
        }
        if act.toggle_play {
            self.toggle_play();
        }
        if act.fap_down {
            self.step_fap(-1);
        }
        if act.fap_up {
            self.step_fap(1);
        }
        if act.save {
            self.save(false);
        }
        if act.confirm_save {
            self.save(true);
        }
        if act.confirm_quit {
            event_loop.exit();
        }
        if act.cancel {
            self.ask_overwrite = false;
            self.ask_quit = false;
        }
    }

    fn redraw(&mut self, event_loop: &ActiveEventLoop) -> Result<(), PlayError> {
        self.reclone_if_stale()?;
        self.values = self.current_values();
        let Some(window) = self.window.clone() else {
            return Ok(());
        };
        let (size, ppp) = match self.screen.as_ref() {
            Some(s) => (
                (s.config.width, s.config.height),
                window.scale_factor() as f32,
            ),
            None => return Ok(()),
        };
        let labels: Vec<(Label, (f32, f32))> = self
            .posed_points()
            .into_iter()
            .filter_map(|(l, p)| Some((l, head_to_pixel(&self.camera, size, p)?)))
            .collect();
        let mut egui = self.egui.take().expect("opened with the screen");
        let input = egui.state.take_egui_input(&window);
        let mut act = UiActions::default();
        let output = egui.ctx.run_ui(input, |ui| act = self.ui(ui, &labels, ppp));
        egui.state
            .handle_platform_output(&window, output.platform_output);
        let jobs = egui.ctx.tessellate(output.shapes, output.pixels_per_point);
        let mut textures = output.textures_delta;
        let result = self.present(&mut egui, &jobs, &textures, output.pixels_per_point);
        // Applied in `present` (epaint insists a delta is marked handled).
        textures.clear();
        self.egui = Some(egui);
        self.apply(event_loop, act);
        result?;
        if !self.ready {
            self.ready = true;
            self.say(EditEvent::Ready);
        }
        Ok(())
    }

    fn present(
        &mut self,
        egui: &mut Egui,
        jobs: &[egui::ClippedPrimitive],
        textures: &egui::TexturesDelta,
        ppp: f32,
    ) -> Result<(), PlayError> {
        let Some(s) = self.screen.as_mut() else {
            return Ok(());
        };
        // Textures first: a frame skipped below must not lose the font atlas's update.
        for (id, deltas) in &textures.set {
            for delta in deltas {
                egui.renderer
                    .update_texture(&s.gpu.device, &s.gpu.queue, *id, delta);
            }
        }
        let frame = match s.surface.get_current_texture() {
            wgpu::CurrentSurfaceTexture::Success(f)
            | wgpu::CurrentSurfaceTexture::Suboptimal(f) => f,
            wgpu::CurrentSurfaceTexture::Outdated | wgpu::CurrentSurfaceTexture::Lost => {
                s.surface.configure(&s.gpu.device, &s.config);
                return Ok(());
            }
            wgpu::CurrentSurfaceTexture::Validation => {
                return Err(PlayError::Surface(
                    "wgpu rejected the surface configuration".into(),
                ));
            }
            _ => return Ok(()),
        };
        let view = frame.texture.create_view(&wgpu::TextureViewDescriptor {
            format: Some(s.format),
            ..Default::default()
        });
        let mut encoder = s
            .gpu
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("fp_editor::frame"),
            });
        let aspect = s.config.width as f32 / s.config.height as f32;
        s.pipeline.encode_frame(
            &s.gpu,
            &mut encoder,
            &self.fat,
            &self.values,
            &self.camera,
            aspect,
            (&s.msaa, &view, &s.depth),
            self.job.background,
        );
        let screen = egui_wgpu::ScreenDescriptor {
            size_in_pixels: [s.config.width, s.config.height],
            pixels_per_point: ppp,
        };
        let extra =
            egui.renderer
                .update_buffers(&s.gpu.device, &s.gpu.queue, &mut encoder, jobs, &screen);
        {
            let pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
                label: Some("fp_editor::ui"),
                color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                    view: &view,
                    depth_slice: None,
                    resolve_target: None,
                    ops: wgpu::Operations {
                        load: wgpu::LoadOp::Load,
                        store: wgpu::StoreOp::Store,
                    },
                })],
                depth_stencil_attachment: None,
                timestamp_writes: None,
                occlusion_query_set: None,
                multiview_mask: None,
            });
            egui.renderer
                .render(&mut pass.forget_lifetime(), jobs, &screen);
        }
        s.gpu
            .queue
            .submit(extra.into_iter().chain([encoder.finish()]));
        if let Some(w) = &self.window {
            w.pre_present_notify();
        }
        s.gpu.queue.present(frame);
        for id in &textures.free {
            egui.renderer.free_texture(id);
        }
        Ok(())
    }

    fn resize(&mut self, size: PhysicalSize<u32>) {
        let Some(s) = self.screen.as_mut() else {
            return;
        };
        if size.width == 0 || size.height == 0 {
            return;
        }
        s.config.width = size.width;
        s.config.height = size.height;
        s.surface.configure(&s.gpu.device, &s.config);
        (s.msaa, s.depth) = attachments(&s.gpu, s.format, size.width, size.height);
    }
}

/// What the panel's widgets asked for this frame.
#[derive(Default)]
struct UiActions {
    previous: bool,
    next: bool,
    select: Option<Label>,
    remove: bool,
    toggle_play: bool,
    fap_down: bool,
    fap_up: bool,
    save: bool,
    confirm_save: bool,
    confirm_quit: bool,
    cancel: bool,
}

impl ApplicationHandler for App<'_, '_> {
    fn resumed(&mut self, event_loop: &ActiveEventLoop) {
        if self.window.is_some() {
            return;
        }
        if let Err(e) = self.open(event_loop) {
            self.error = Some(e);
            event_loop.exit();
        }
    }

    fn window_event(&mut self, event_loop: &ActiveEventLoop, _id: WindowId, event: WindowEvent) {
        let consumed = match (&mut self.egui, &self.window) {
            (Some(egui), Some(w)) => egui.state.on_window_event(w, &event).consumed,
            _ => false,
        };
        let over_ui = self
            .egui
            .as_ref()
            .is_some_and(|e| e.ctx.egui_wants_pointer_input() || e.ctx.is_pointer_over_egui());
        match event {
            WindowEvent::CloseRequested | WindowEvent::Destroyed => event_loop.exit(),
            WindowEvent::Resized(size) => self.resize(size),
            WindowEvent::KeyboardInput { event, .. }
                if event.state == ElementState::Pressed && !consumed =>
            {
                self.key(event_loop, &event.logical_key)
            }
            WindowEvent::MouseInput { state, button, .. } => match (button, state) {
                (MouseButton::Left, ElementState::Pressed) if !over_ui => {
                    if let Some(p) = self.cursor {
                        self.press(p);
                    }
                }
                (MouseButton::Left, ElementState::Released) => self.dragging_point = false,
                (MouseButton::Right, s) => self.orbiting = s == ElementState::Pressed,
                _ => {}
            },
            WindowEvent::CursorMoved { position, .. } => {
                if let (true, Some(last)) = (self.orbiting, self.cursor) {
                    let (dx, dy) = ((position.x - last.x) as f32, (position.y - last.y) as f32);
                    self.camera.yaw_deg = (self.camera.yaw_deg - dx * ORBIT_DEG_PER_PX) % 360.0;
                    self.camera.pitch_deg = (self.camera.pitch_deg + dy * ORBIT_DEG_PER_PX)
                        .clamp(-PITCH_LIMIT_DEG, PITCH_LIMIT_DEG);
                }
                self.cursor = Some(position);
                if self.dragging_point {
                    self.place_at(position);
                }
            }
            WindowEvent::MouseWheel { delta, .. } if !over_ui => {
                let lines = match delta {
                    MouseScrollDelta::LineDelta(_, y) => y,
                    MouseScrollDelta::PixelDelta(p) => p.y as f32 / 40.0,
                };
                self.camera.zoom =
                    (self.camera.zoom * ZOOM_STEP.powf(-lines)).clamp(ZOOM_RANGE.0, ZOOM_RANGE.1);
            }
            WindowEvent::RedrawRequested => {
                if self.job.stop.load(Ordering::SeqCst) {
                    return event_loop.exit();
                }
                if let Err(e) = self.redraw(event_loop) {
                    self.error = Some(e);
                    return event_loop.exit();
                }
                if let Some(w) = &self.window {
                    w.request_redraw();
                }
            }
            _ => {}
        }
    }
}

/// egui's own fonts (`epaint_default_fonts`, see Cargo.toml): Ubuntu Light for text, Hack for
/// monospace, egui's icons last.
fn fonts() -> egui::FontDefinitions {
    use egui::{FontData, FontFamily};
    let mut fonts = egui::FontDefinitions::empty();
    for (name, bytes) in [
        ("Ubuntu-Light", epaint_default_fonts::UBUNTU_LIGHT),
        ("Hack", epaint_default_fonts::HACK_REGULAR),
        ("egui-icons", epaint_default_fonts::EGUI_ICONS),
    ] {
        fonts
            .font_data
            .insert(name.into(), Arc::new(FontData::from_static(bytes)));
    }
    fonts.families.insert(
        FontFamily::Proportional,
        vec!["Ubuntu-Light".into(), "Hack".into(), "egui-icons".into()],
    );
    fonts.families.insert(
        FontFamily::Monospace,
        vec!["Hack".into(), "Ubuntu-Light".into(), "egui-icons".into()],
    );
    fonts
}
