//! The operator display window under Xvfb: `teach menu_jog --view --realtime` draws a real
//! window; screenshots taken while it runs show the menu tiles and the paused banner where the
//! `--view-png` twin has them, and the window is never blank. Needs Xvfb and ImageMagick's
//! `import` (the test script installs both).

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

type Rgb = image::RgbImage;

/// An Xvfb server on a free display, stopped when dropped.
struct Xvfb {
    child: Child,
    display: String,
}

impl Drop for Xvfb {
    /// SIGTERM first, so that the server removes its lock file and socket; SIGKILL after 2 s.
    fn drop(&mut self) {
        let _ = Command::new("kill")
            .args(["-TERM", &self.child.id().to_string()])
            .status();
        let t0 = Instant::now();
        while t0.elapsed() < Duration::from_secs(2) {
            if let Ok(Some(_)) = self.child.try_wait() {
                return;
            }
            std::thread::sleep(Duration::from_millis(20));
        }
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

/// Starts Xvfb on a free display: a candidate whose server exits at once (the number is taken)
/// is skipped, and the server counts as up only once it answers (`xwininfo -root`), not when
/// its socket exists (a stale socket from an earlier server would race the window).
fn start_xvfb() -> Xvfb {
    for i in 0..40 {
        let n = 140 + (std::process::id() as usize + 7 * i) % 200;
        if Path::new(&format!("/tmp/.X{n}-lock")).exists() {
            continue;
        }
        let display = format!(":{n}");
        let mut child = Command::new("Xvfb")
            .args([
                display.as_str(),
                "-screen",
                "0",
                "800x600x24",
                "-nolisten",
                "tcp",
                // Without it the server resets whenever its last client leaves (each
                // `xwininfo` poll before the window connects), and a connection that comes
                // during a reset is refused: 11 of 300 `xwininfo -root` calls failed that way
                // beside a polling loop, none with -noreset. That was the window's
                // "Failed to open connection to X server".
                "-noreset",
            ])
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .expect("Xvfb runs (the test script installs the xvfb package)");
        let t0 = Instant::now();
        while t0.elapsed() < Duration::from_secs(20) {
            if child.try_wait().unwrap().is_some() {
                break;
            }
            let up = Command::new("xwininfo")
                .args(["-root", "-display", &display])
                .stdout(Stdio::null())
                .stderr(Stdio::null())
                .status()
                .is_ok_and(|s| s.success());
            if up {
                return Xvfb { child, display };
            }
            std::thread::sleep(Duration::from_millis(50));
        }
        let _ = child.kill();
        let _ = child.wait();
    }
    panic!("no Xvfb display could be started");
}

/// The window's geometry (x, y, width, height) on the root window, once it is mapped.
fn window_rect(display: &str) -> Option<(u32, u32, u32, u32)> {
    let out = Command::new("xwininfo")
        .args(["-display", display, "-name", "pointpath teach"])
        .output()
        .ok()?;
    let text = String::from_utf8_lossy(&out.stdout);
    let num = |key: &str| -> Option<u32> {
        text.lines()
            .find(|l| l.trim_start().starts_with(key))?
            .split(':')
            .nth(1)?
            .trim()
            .parse()
            .ok()
    };
    Some((
        num("Absolute upper-left X")?,
        num("Absolute upper-left Y")?,
        num("Width")?,
        num("Height")?,
    ))
}

fn near(a: [u8; 3], b: [u8; 3], tol: i32) -> bool {
    (0..3).all(|i| (a[i] as i32 - b[i] as i32).abs() <= tol)
}

fn px(im: &Rgb, x: u32, y: u32) -> [u8; 3] {
    im.get_pixel(x.min(im.width() - 1), y.min(im.height() - 1))
        .0
}

/// The first twin picture for which `pick` holds.
fn twin_where(dir: &Path, pick: impl Fn(&Rgb) -> bool) -> Rgb {
    let mut names: Vec<PathBuf> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    names.sort();
    names
        .iter()
        .map(|p| image::open(p).unwrap().to_rgb8())
        .find(|im| pick(im))
        .expect("the twin has such a picture")
}

/// Points of `twin` (image pixels) as the window shows them: the screenshot's pixel where the
/// window draws that image pixel (aspect kept, centred, as `viz::window::fit`).
fn to_window(shot: &Rgb, twin: &Rgb, x: u32, y: u32) -> [u8; 3] {
    let (w, h) = (twin.width() as f64, twin.height() as f64);
    let s = (shot.width() as f64 / w).min(shot.height() as f64 / h);
    let ox = (shot.width() as f64 - w * s) / 2.0;
    let oy = (shot.height() as f64 - h * s) / 2.0;
    px(
        shot,
        (ox + (x as f64 + 0.5) * s) as u32,
        (oy + (y as f64 + 0.5) * s) as u32,
    )
}

#[test]
fn the_window_shows_the_menu_and_the_pause_where_the_png_twin_has_them() {
    use pointpath::viz::display::{PAUSED_RGB, TILE_LIT_RGB, TILE_RGB};
    // One retry with a fresh server when the window could not reach it at all (the server
    // resets were the cause, and `-noreset` stops them; the retry stays for what else may
    // refuse a connection); any other failure is the test's.
    let mut attempt = 0;
    let (out, shots, twin_dir, _tmp) = loop {
        attempt += 1;
        let x = start_xvfb();
        let tmp = tempfile::tempdir().unwrap();
        let twin_dir = tmp.path().join("twin");
        let mut child = Command::new(env!("CARGO_BIN_EXE_pointpath"))
            .args([
                "teach",
                "menu_jog",
                "--view",
                "--realtime",
                "--backend",
                "cpu",
                "--view-every",
                "1",
            ])
            .arg("--view-png")
            .arg(&twin_dir)
            .arg("--out")
            .arg(tmp.path().join("out"))
            .env("DISPLAY", &x.display)
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        // Screenshots of the window while it runs.
        let mut shots = Vec::new();
        let t0 = Instant::now();
        while child.try_wait().unwrap().is_none() {
            assert!(
                t0.elapsed() < Duration::from_secs(240),
                "teach --view did not end"
            );
            if let Some((wx, wy, ww, wh)) = window_rect(&x.display) {
                let p = tmp.path().join(format!("shot{:03}.png", shots.len()));
                let ok = Command::new("import")
                    .args(["-display", &x.display, "-window", "root", "-crop"])
                    .arg(format!("{ww}x{wh}+{wx}+{wy}"))
                    .arg(&p)
                    .status()
                    .is_ok_and(|s| s.success());
                // A shot taken while the window was closing (the run ended, or the window went
                // away during the capture) shows the bare root window: not the window's.
                let still = child.try_wait().is_ok_and(|s| s.is_none())
                    && window_rect(&x.display).is_some();
                if ok && still {
                    if let Ok(im) = image::open(&p) {
                        shots.push(im.to_rgb8());
                    }
                }
            }
            std::thread::sleep(Duration::from_millis(100));
        }
        let out = child.wait_with_output().unwrap();
        let err = String::from_utf8_lossy(&out.stderr).to_string();
        if attempt < 2 && err.contains("Failed to open connection to X server") {
            eprintln!(
                "the window could not connect to Xvfb {}; once more with a new server",
                x.display
            );
            continue;
        }
        break (out, shots, twin_dir, tmp);
    };
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        stdout.contains("display:") && stdout.contains("menu_open") && stdout.contains("paused"),
        "{stdout}\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(shots.len() >= 10, "only {} screenshots", shots.len());

    // Where the twin has the banner and the tiles.
    let paused = twin_where(&twin_dir, |im| px(im, im.width() - 3, 2) == PAUSED_RGB);
    let (w, h) = (paused.width(), paused.height());
    let bar = (0..h)
        .take_while(|&y| px(&paused, w - 3, y) == PAUSED_RGB)
        .count() as u32;
    assert!(bar > 10 && bar < h / 3, "banner height {bar}");
    let menu = twin_where(&twin_dir, |im| px(im, 8, im.height() - 8) == TILE_RGB);
    assert_eq!(
        px(&menu, w - 8, h - 8),
        TILE_LIT_RGB,
        "the right tile is lit"
    );

    // A screenshot with the banner across the window's top, and depth below it.
    let banner_pts: Vec<(u32, u32)> = (0..5)
        .flat_map(|i| {
            [
                (w * 9 / 10 + i * w / 60, 2),
                (w * 9 / 10 + i * w / 60, bar - 3),
            ]
        })
        .collect();
    let has_banner = |s: &Rgb| {
        banner_pts
            .iter()
            .all(|&(x, y)| near(to_window(s, &paused, x, y), PAUSED_RGB, 8))
            && !near(to_window(s, &paused, w - 3, bar + bar / 2), PAUSED_RGB, 30)
    };
    assert!(
        shots.iter().any(has_banner),
        "no screenshot shows the paused banner"
    );
    // A screenshot with the tiles where the twin has them: the left one plain, the right lit.
    let tile_pts = [(8, h - 8), (w / 2 - 8, h - 8), (8, h - bar + 6)];
    let has_menu = |s: &Rgb| {
        tile_pts.iter().all(|&(x, y)| {
            near(to_window(s, &menu, x, y), px(&menu, x, y), 8)
                && near(
                    to_window(s, &menu, w - 1 - x, y),
                    px(&menu, w - 1 - x, y),
                    8,
                )
        })
    };
    let first_menu = shots
        .iter()
        .position(has_menu)
        .expect("no screenshot shows the menu tiles");
    // Never blank from the menu on: colours vary across the window.
    for (i, s) in shots.iter().enumerate().skip(first_menu) {
        let lum: Vec<f64> = s
            .pixels()
            .step_by(97)
            .map(|p| p.0.iter().map(|&c| c as f64).sum::<f64>() / 3.0)
            .collect();
        let mean = lum.iter().sum::<f64>() / lum.len() as f64;
        let var = lum.iter().map(|l| (l - mean).powi(2)).sum::<f64>() / lum.len() as f64;
        assert!(
            var.sqrt() > 20.0,
            "screenshot {i} is blank (σ {:.1})",
            var.sqrt()
        );
    }
}
