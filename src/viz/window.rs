//! The operator display window (`teach --view`): eframe/egui on its wgpu backend, showing the
//! newest snapshot from the teach loop as the same picture `--view-png` writes, with the
//! window's own frame rate in the status line. Keys: space pauses, `u` undoes, `q` quits.

use super::display::draw;
use super::live::{Command, DisplayEnd, Snapshot};
use eframe::egui;
use std::time::{Duration, Instant};

/// The window's size relative to the camera image.
pub const WINDOW_SCALE: f32 = 1.0;
/// How long the last picture stays up after the input ended.
pub const LINGER: Duration = Duration::from_millis(1500);

/// What the window did.
#[derive(Clone, Debug, Default)]
pub struct WindowStats {
    /// Snapshots shown.
    pub shown: usize,
    /// Seconds from the first to the last shown snapshot.
    pub seconds: f64,
}

impl WindowStats {
    /// New pictures per second while frames came in.
    pub fn fps(&self) -> f64 {
        if self.seconds > 0.0 && self.shown > 1 {
            (self.shown - 1) as f64 / self.seconds
        } else {
            0.0
        }
    }
}

/// True when a window can be opened here (an X11 display is named).
pub fn display_available() -> bool {
    std::env::var_os("DISPLAY").is_some_and(|d| !d.is_empty())
}

/// Where an image of `size` is drawn inside `avail`: as large as fits, aspect kept, centred.
pub fn fit(avail: egui::Rect, size: [usize; 2]) -> egui::Rect {
    let (w, h) = (size[0].max(1) as f32, size[1].max(1) as f32);
    let s = (avail.width() / w).min(avail.height() / h);
    egui::Rect::from_center_size(avail.center(), egui::vec2(w * s, h * s))
}

struct App {
    end: DisplayEnd,
    tex: Option<egui::TextureHandle>,
    size: [usize; 2],
    first: Option<Instant>,
    last: Option<Instant>,
    /// Show times of recent pictures (the window's frame rate over the last second).
    recent: std::collections::VecDeque<Instant>,
    shown: usize,
    ended: Option<Instant>,
    sized: bool,
    error: Option<String>,
}

impl App {
    fn show(&mut self, ctx: &egui::Context, mut s: Snapshot) {
        let now = Instant::now();
        while self
            .recent
            .front()
            .is_some_and(|t| now - *t > Duration::from_secs(1))
        {
            self.recent.pop_front();
        }
        self.recent.push_back(now);
        s.state.display_fps = Some(self.recent.len() as f64);
        let k = s.k;
        match draw(&s.frame, &k, &s.state) {
            Ok(c) => {
                let img = egui::ColorImage::from_rgb([c.width as usize, c.height as usize], &c.rgb);
                self.size = [c.width as usize, c.height as usize];
                match self.tex.as_mut() {
                    Some(t) => t.set(img, egui::TextureOptions::LINEAR),
                    None => {
                        self.tex = Some(ctx.load_texture(
                            "pointpath-view",
                            img,
                            egui::TextureOptions::LINEAR,
                        ))
                    }
                }
                if !self.sized {
                    self.sized = true;
                    let v = egui::vec2(c.width as f32, c.height as f32) * WINDOW_SCALE;
                    ctx.send_viewport_cmd(egui::ViewportCommand::InnerSize(v));
                }
            }
            Err(e) => self.error = Some(e),
        }
        self.first.get_or_insert(now);
        self.last = Some(now);
        self.shown += 1;
        self.end.give_back(s);
    }
}

impl eframe::App for App {
    fn ui(&mut self, ui: &mut egui::Ui, _frame: &mut eframe::Frame) {
        let ctx = ui.ctx().clone();
        // The newest snapshot only; older ones were already dropped by the loop.
        if self.end.ended() {
            self.ended.get_or_insert_with(Instant::now);
        }
        if let Some(s) = self.end.take() {
            self.show(&ctx, s);
        }
        let keys = ctx.input(|i| {
            [
                (i.key_pressed(egui::Key::Space), Command::TogglePause),
                (i.key_pressed(egui::Key::U), Command::Undo),
                (i.key_pressed(egui::Key::Q), Command::Quit),
            ]
        });
        for (pressed, c) in keys {
            if pressed {
                let _ = self.end.cmd.send(c);
                if c == Command::Quit {
                    ctx.send_viewport_cmd(egui::ViewportCommand::Close);
                }
            }
        }
        let rect = ui.max_rect();
        ui.painter().rect_filled(rect, 0.0, egui::Color32::BLACK);
        if let Some(t) = &self.tex {
            let uv = egui::Rect::from_min_max(egui::pos2(0.0, 0.0), egui::pos2(1.0, 1.0));
            ui.painter()
                .image(t.id(), fit(rect, self.size), uv, egui::Color32::WHITE);
        } else {
            ui.painter().text(
                rect.center(),
                egui::Align2::CENTER_CENTER,
                "waiting for the first frame",
                egui::FontId::proportional(18.0),
                egui::Color32::WHITE,
            );
        }
        match self.ended {
            Some(t) if t.elapsed() >= LINGER => ctx.send_viewport_cmd(egui::ViewportCommand::Close),
            Some(_) => ctx.request_repaint_after(Duration::from_millis(50)),
            // The loop wakes the window for every snapshot and when it ends; this is a backstop.
            None => ctx.request_repaint_after(Duration::from_millis(200)),
        }
    }
}

/// Opens the window and shows snapshots from `end` until the loop ends (plus [`LINGER`]) or
/// the operator quits. Must run on the thread that owns the window system's events (any thread
/// on X11).
pub fn run(end: DisplayEnd, title: &str) -> Result<WindowStats, String> {
    if !display_available() {
        return Err(
            "--view needs a screen, and DISPLAY is not set; --view-png DIR writes the same pictures without one"
                .into(),
        );
    }
    let stats = std::sync::Arc::new(std::sync::Mutex::new(WindowStats::default()));
    let out = stats.clone();
    let mut opts = eframe::NativeOptions {
        viewport: egui::ViewportBuilder::default()
            .with_title(title)
            .with_inner_size([512.0 * WINDOW_SCALE, 424.0 * WINDOW_SCALE]),
        renderer: eframe::Renderer::Wgpu,
        event_loop_builder: Some(Box::new(|b| {
            use winit::platform::x11::EventLoopBuilderExtX11;
            b.with_any_thread(true);
        })),
        ..Default::default()
    };
    // Never wait for the screen's refresh: a new picture replaces the old one at once (mailbox
    // where the driver has it), so the window keeps the camera's rate.
    opts.wgpu_options.surface.present_mode = wgpu::PresentMode::AutoNoVsync;
    let r = eframe::run_native(
        title,
        opts,
        Box::new(move |cc| {
            let c = cc.egui_ctx.clone();
            if let Ok(mut w) = end.waker.lock() {
                *w = Some(Box::new(move || c.request_repaint()));
            }
            Ok(Box::new(Recorder {
                app: App {
                    end,
                    tex: None,
                    size: [512, 424],
                    first: None,
                    last: None,
                    recent: Default::default(),
                    shown: 0,
                    ended: None,
                    sized: false,
                    error: None,
                },
                out,
            }))
        }),
    );
    r.map_err(|e| format!("the display window: {e}"))?;
    let s = stats.lock().map(|s| s.clone()).unwrap_or_default();
    Ok(s)
}

/// Copies the app's counts out on every frame (eframe owns the app until the window closes).
struct Recorder {
    app: App,
    out: std::sync::Arc<std::sync::Mutex<WindowStats>>,
}

impl eframe::App for Recorder {
    fn ui(&mut self, ui: &mut egui::Ui, frame: &mut eframe::Frame) {
        self.app.ui(ui, frame);
        if let Ok(mut o) = self.out.lock() {
            o.shown = self.app.shown;
            o.seconds = match (self.app.first, self.app.last) {
                (Some(a), Some(b)) => (b - a).as_secs_f64(),
                _ => 0.0,
            };
        }
        if let Some(e) = self.app.error.take() {
            eprintln!("pointpath: display: {e}");
        }
    }
}
