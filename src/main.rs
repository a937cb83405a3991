//! `pointpath` command line: a thin layer over the library (see `pointpath --help`).

use clap::{Parser, Subcommand};
use pointpath::cli::{self, CliError, RenderOptions};
use pointpath::edge::Method;
use pointpath::gpu::Backend;
use pointpath::io::InputOptions;
use pointpath::plane::Grower;
use pointpath::robot::Workspace;
use std::io::IsTerminal;
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Parser)]
#[command(
    name = "pointpath",
    version,
    about = "Teach a robot a glue or weld path by pointing at a depth camera"
)]
struct Cli {
    #[command(subcommand)]
    cmd: Cmd,
}

#[derive(clap::Args, Clone, Debug)]
struct InputArgs {
    /// Intrinsics for PNG inputs: fx,fy,cx,cy (pixels).
    #[arg(long, value_parser = parse_intrinsics, allow_hyphen_values = true)]
    intrinsics: Option<[f64; 4]>,
    /// Millimetres per PNG depth unit: 1 (Kinect, PCL), 0.2 (TUM), 0.125 (RealSense SR305).
    #[arg(long)]
    depth_unit: Option<f64>,
    /// The depth topic of a ROS recording (.mcap), when it has several (`info` lists them).
    #[arg(long)]
    topic: Option<String>,
}

#[derive(Subcommand)]
enum Cmd {
    /// The main job: teach a path by pointing. INPUT is a session directory or a scene file/name;
    /// none runs the built-in cardboard_box scene end to end.
    Teach {
        input: Option<String>,
        #[command(flatten)]
        args: InputArgs,
        /// Where the robot programs and pictures go.
        #[arg(long, default_value = "out/teach")]
        out: PathBuf,
        /// Also write the whole result as one JSON document here.
        #[arg(long)]
        json: Option<PathBuf>,
        #[arg(long, value_enum, default_value = "auto")]
        backend: Backend,
        /// Camera → base calibration (JSON or TOML).
        #[arg(long)]
        calib: Option<PathBuf>,
        /// Send the URScript program to a UR controller once the teach-in is done and its files
        /// are written (needs --calib).
        #[arg(long)]
        send_ur: Option<String>,
        /// The box the path must stay in: H (±H m) or XMIN,YMIN,ZMIN,XMAX,YMAX,ZMAX (m).
        #[arg(long, default_value = "2", value_parser = parse_workspace, allow_hyphen_values = true)]
        workspace: Workspace,
        /// Noise seed for a scene input.
        #[arg(long)]
        seed: Option<u64>,
        /// Ignore the skeleton, as with a plain depth camera (RealSense, Orbbec): the hand is the
        /// nearest compact blob and there is NO safety gate (every event says so).
        #[arg(long)]
        no_skeleton: bool,
        /// The hand that gives the gestures: auto follows whichever hand shows intent (point,
        /// open, pistol, rock), so a left-handed operator needs no setting.
        #[arg(long, value_enum, default_value = "auto")]
        hand: pointpath::teach::hands::HandChoice,
        /// Teach live from a `pointpath-stream/1` stream (see `pointpath stream`): HOST:PORT to
        /// listen on for one sender, or `-` for standard input. Not with INPUT.
        #[arg(long)]
        listen: Option<String>,
        /// Write the operator display (depth, hand, gesture, menu tiles, paused banner, planes,
        /// edge) as PNGs into this folder: every --view-every-th frame and every frame with an
        /// event.
        #[arg(long)]
        view_png: Option<PathBuf>,
        #[arg(long, default_value = "10")]
        view_every: usize,
        /// Also record the teach-in as a ROS 2 MCAP file for Foxglove: depth, display pictures,
        /// hand, events, gate, planes, edge or seam, path (and with --calib the path in the
        /// base frame and the camera's tf).
        #[arg(long)]
        mcap: Option<PathBuf>,
        /// Play the input at its timestamps (as a camera would deliver it): a frame read more
        /// than four frame periods (133 ms) late is dropped and counted (a live stream is not
        /// paced: its reader keeps the four newest frames).
        #[arg(long)]
        realtime: bool,
        /// Show the operator display in a window (needs a screen): the depth with the hand,
        /// gesture, menu tiles, pause banner, planes, edge, jog arrow, link and rates. Keys:
        /// space pauses, u undoes the last plane, q quits (what was taught is written).
        #[arg(long)]
        view: bool,
        /// A seam: each face confirmed after the second adds an edge with the face before it
        /// (chain) or with the first face (reference: a tray's floor, a lid); `pistol` ends it,
        /// and it closes itself when its last edge meets its first. Default: the scene's own
        /// mode (`seam` in its file), else chain.
        #[arg(long, value_enum)]
        seam: Option<pointpath::seam::SeamMode>,
        /// Blend radius at a seam's corners, mm (URScript r, KRL C_DIS, RAPID zone).
        #[arg(long, default_value_t = 5.0)]
        blend_mm: f64,
    },
    /// Send a recording or scene as a `pointpath-stream/1` live stream (to `teach --listen`).
    Stream {
        /// A session directory, folder of depth PNGs, or a scene file/name.
        input: String,
        #[command(flatten)]
        args: InputArgs,
        /// HOST:PORT of a `pointpath teach --listen`, or `-` for standard output.
        #[arg(long)]
        to: String,
        /// Send each frame at its timestamp (else as fast as the receiver takes them).
        #[arg(long)]
        realtime: bool,
    },
    /// Render a scene file (or built-in scene name) into a session directory with ground truth.
    Render {
        /// A scene file or built-in name (not with --randomize).
        scene: Option<String>,
        /// Render the randomized teach-in scene of this seed instead (see `scene::random`).
        #[arg(long)]
        randomize: Option<u64>,
        #[arg(long)]
        out: PathBuf,
        #[arg(long)]
        seed: Option<u64>,
        #[arg(long)]
        frames: Option<usize>,
        /// Also write preview/NNNNNN.png: colourised depth with the skeleton and true fingertips.
        #[arg(long)]
        preview: bool,
    },
    /// Print the GPU adapter that would be used, its driver and limits.
    GpuInfo,
    /// Time every stage on the CPU and the GPU (median ms) and print a table.
    Bench {
        #[arg(long, value_enum, default_value = "auto")]
        backend: Backend,
        /// Timed iterations per row.
        #[arg(long, default_value_t = 30)]
        iters: usize,
        /// Also write the rows as JSON.
        #[arg(long)]
        json: Option<PathBuf>,
    },
    /// Average, filter and compute normals for an input; write the normal frame as pictures.
    Preprocess {
        input: PathBuf,
        #[arg(long)]
        out: PathBuf,
        #[arg(long, value_enum, default_value = "auto")]
        backend: Backend,
        /// First frame to use (the chain averages this and the next N−1).
        #[arg(long, default_value_t = 0)]
        start: usize,
        #[command(flatten)]
        args: InputArgs,
    },
    /// Grow the two planes at the seeds, find their edge, print (or write) it as JSON.
    Edge {
        input: PathBuf,
        /// Seed pixel U,V on each face (give it twice).
        #[arg(long = "seed", value_parser = parse_seed, num_args = 1, allow_hyphen_values = true)]
        seeds: Vec<(i64, i64)>,
        #[command(flatten)]
        args: InputArgs,
        #[arg(long, value_enum, default_value = "accurate")]
        method: Method,
        #[arg(long, value_enum, default_value = "parallel")]
        grower: Grower,
        #[arg(long, value_enum, default_value = "auto")]
        backend: Backend,
        /// Write the edge JSON here (default: print it).
        #[arg(long)]
        json: Option<PathBuf>,
        /// Write a picture like the paper's Fig. 5: regions, edge points, seeds, the segment.
        #[arg(long)]
        overlay: Option<PathBuf>,
        /// Also write a ROS 2 MCAP file for Foxglove: the frames averaged, the overlay picture,
        /// the planes, the edge.
        #[arg(long)]
        mcap: Option<PathBuf>,
    },
    /// Find the hands in every frame: palm, fingertips, gestures (raw and debounced), pointed pixel.
    Hand {
        input: PathBuf,
        #[command(flatten)]
        args: InputArgs,
        /// Write the per-frame detections as JSON here (default: a summary line per frame).
        #[arg(long)]
        json: Option<PathBuf>,
        /// Write one picture per frame like the paper's Fig. 3 into this folder.
        #[arg(long)]
        overlay: Option<PathBuf>,
        /// Hand detection runs on the CPU (its stages are sequential per hand); accepted for
        /// uniformity with the other commands.
        #[arg(long, value_enum, default_value = "auto")]
        backend: Backend,
        /// Learn the background as the teach loop does (every surface a hand has left, the
        /// detected hands kept out): only what stands in front of it is a hand.
        #[arg(long)]
        background: bool,
        /// Ignore the skeleton (find the hand as the nearest compact blob), as with a plain
        /// depth camera.
        #[arg(long)]
        no_skeleton: bool,
        /// Also write a ROS 2 MCAP file for Foxglove: depth, overlay pictures, the first hand's
        /// contour, palm and fingertip, and its debounced gesture changes as log lines.
        #[arg(long)]
        mcap: Option<PathBuf>,
    },
    /// Solve the camera → robot-base transform from point pairs (CSV: cam x,y,z, base x,y,z).
    Calibrate {
        pairs: PathBuf,
        /// Write the transform as a calibration JSON ({"matrix": [...]}) here.
        #[arg(long)]
        out: Option<PathBuf>,
    },
    /// Turn an edge JSON (from `pointpath edge --json`) into a robot program.
    Program {
        edge: PathBuf,
        /// Camera → base calibration (JSON or TOML: 4×4 "matrix", or "translation" + "quaternion").
        #[arg(long)]
        calib: Option<PathBuf>,
        #[arg(long, value_enum, default_value = "urscript")]
        format: pointpath::robot::writers::Format,
        /// Approach/retreat distance back along the tool axis, metres (0 to 1).
        #[arg(long, default_value_t = 0.05, allow_negative_numbers = true)]
        offset: f64,
        /// Process speed along the edge, m/s (above 0, at most 1).
        #[arg(long, default_value_t = 0.05, allow_negative_numbers = true)]
        speed: f64,
        /// Write the program here (default: print it).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Send the URScript program to a UR controller (HOST[:PORT], port 30002 by default;
        /// needs --calib).
        #[arg(long)]
        send_ur: Option<String>,
        /// The box the path must stay in: H (±H m) or XMIN,YMIN,ZMIN,XMAX,YMAX,ZMAX (m).
        #[arg(long, default_value = "2", value_parser = parse_workspace, allow_hyphen_values = true)]
        workspace: Workspace,
    },
    /// Evaluations against rendered truth.
    Eval {
        #[command(subcommand)]
        what: EvalCmd,
    },
    /// Summarise an input: a session directory, a folder of depth PNGs, a PNG, a PCD, a ROS 2
    /// .mcap or a ROS 1 .bag (with its topics).
    Info {
        input: PathBuf,
        #[command(flatten)]
        args: InputArgs,
    },
    /// Convert a recording: any input (session, .mcap, .bag, PNGs) to a session directory, a
    /// ROS 2 .mcap or a ROS 1 .bag (depth, CameraInfo, skeleton as the Azure Kinect ROS
    /// driver's MarkerArray).
    Convert {
        input: PathBuf,
        out: PathBuf,
        #[command(flatten)]
        args: InputArgs,
    },
}

#[derive(Subcommand)]
enum EvalCmd {
    /// Fingertips and gestures on rendered sequences (default: the built-in gestures scene).
    Hand {
        scenes: Vec<String>,
        /// Instead, this many randomized teach-in scenes (seeds from --seed).
        #[arg(long)]
        randomize: Option<usize>,
        /// First seed of --randomize (tuning used 0–999; quote held-out figures from 10000 on).
        #[arg(long, default_value_t = 10_000)]
        seed: u64,
        /// Only the first N frames of each scene.
        #[arg(long)]
        frames: Option<usize>,
        #[arg(long)]
        json: Option<PathBuf>,
    },
    /// Randomized teach-ins end to end: success rate, corner errors, failures by cause.
    Teach {
        /// Number of scenes.
        #[arg(long, default_value_t = 50)]
        scenes: usize,
        /// First seed (tuning used 0–999; quote held-out figures from 10000 on).
        #[arg(long, default_value_t = 10_000)]
        seed: u64,
        #[arg(long, value_enum, default_value = "auto")]
        backend: Backend,
        /// Write every case as JSON here.
        #[arg(long)]
        json: Option<PathBuf>,
        /// A PNG plot of the corner errors per sensor model and pointing style.
        #[arg(long)]
        plot: Option<PathBuf>,
    },
    /// Both edge variants against a `pointpath-edge-reference/1` set of real frames.
    Edges {
        reference: PathBuf,
        #[arg(long, value_enum, default_value = "parallel")]
        grower: Grower,
        #[arg(long, value_enum, default_value = "auto")]
        backend: Backend,
        /// Write every case's figures as JSON here.
        #[arg(long)]
        json: Option<PathBuf>,
    },
    /// Live input measured: a recording streamed at its frame rate over loopback into
    /// `teach --listen --realtime`; arrival → event latency, drops and (with --view) the
    /// window's rate.
    Live {
        /// A recording or scene, played over and over (default: menu_jog).
        input: Option<String>,
        #[arg(long, default_value_t = 120.0)]
        seconds: f64,
        /// With the operator display window (needs a screen, e.g. Xvfb).
        #[arg(long)]
        view: bool,
        #[arg(long, value_enum, default_value = "auto")]
        backend: Backend,
        #[arg(long)]
        json: Option<PathBuf>,
    },
    /// Seams of several edges on the scenes with truth (tray): every corner's error, the
    /// polyline's Hausdorff distance, closure; independent noise per attempt.
    Seams {
        #[arg(long, default_value_t = 20)]
        attempts: usize,
        /// The scenes (comma-separated; default: every seam scene).
        #[arg(long, value_delimiter = ',')]
        scenes: Vec<String>,
        /// Also run each scene with its workpiece in these material presets (comma-separated,
        /// or `all`: cardboard, aluminium_treated, aluminium_raw, painted).
        #[arg(long, value_delimiter = ',')]
        materials: Vec<String>,
        /// Also run each scene (and material) under these sensor models (comma-separated, or
        /// `all`: footprint, random_flying, flying_removed, contact_holes, structured_light).
        #[arg(long, value_delimiter = ',')]
        sensors: Vec<String>,
        #[arg(long, value_enum, default_value = "auto")]
        backend: Backend,
        #[arg(long)]
        json: Option<PathBuf>,
        /// Teach each attempt end to end through the scene's operator timeline (gestures, gate,
        /// pointing ray) instead of from seeds inside the true faces; default scenes: those
        /// with an operator.
        #[arg(long)]
        pointing: bool,
    },
    /// The paper's Table 1: corner-point errors over repeated attempts on the material scenes.
    Corners {
        #[arg(long, default_value_t = 20)]
        attempts: usize,
        #[arg(long, value_enum, default_value = "parallel")]
        grower: Grower,
        #[arg(long, value_enum, default_value = "auto")]
        backend: Backend,
        #[arg(long)]
        json: Option<PathBuf>,
        /// A PNG plot of the error distributions.
        #[arg(long)]
        plot: Option<PathBuf>,
    },
}

impl InputArgs {
    fn options(&self) -> InputOptions {
        InputOptions {
            intrinsics: self.intrinsics,
            depth_unit_mm: self.depth_unit,
            topic: self.topic.clone(),
        }
    }
}

fn parse_seed(s: &str) -> Result<(i64, i64), String> {
    let v: Vec<i64> = s
        .split(',')
        .map(|x| {
            x.trim()
                .parse::<i64>()
                .map_err(|_| format!("'{x}' is not a whole number"))
        })
        .collect::<Result<_, _>>()?;
    if v.len() != 2 {
        return Err("expected U,V".into());
    }
    Ok((v[0], v[1]))
}

fn parse_workspace(s: &str) -> Result<Workspace, String> {
    Workspace::parse(s)
}

fn parse_intrinsics(s: &str) -> Result<[f64; 4], String> {
    let v: Vec<f64> = s
        .split(',')
        .map(|x| {
            x.trim()
                .parse::<f64>()
                .map_err(|_| format!("'{x}' is not a number"))
        })
        .collect::<Result<_, _>>()?;
    if v.len() != 4 || v.iter().any(|x| !x.is_finite()) {
        return Err("expected four finite numbers fx,fy,cx,cy".into());
    }
    Ok([v[0], v[1], v[2], v[3]])
}

fn run() -> Result<Option<CliError>, CliError> {
    let cli = Cli::parse();
    let tty = std::io::stderr().is_terminal();
    match cli.cmd {
        Cmd::Render {
            scene,
            randomize,
            out,
            seed,
            frames,
            preview,
        } => {
            let mut sc = match (scene, randomize) {
                (Some(s), None) => cli::open_scene(&s)?,
                (None, Some(r)) => cli::random_scene(r)?,
                _ => {
                    return Err(CliError::Usage(
                        "give a scene (file or built-in name) or --randomize SEED".into(),
                    ))
                }
            };
            let t0 = std::time::Instant::now();
            let opts = RenderOptions {
                seed,
                frames,
                preview,
            };
            for p in sc.pose_problems() {
                eprintln!("warning: {}: {p}", sc.cfg.name);
            }
            let n = cli::render(&mut sc, &out, &opts, tty)?;
            println!(
                "rendered {n} frames of '{}' to {} in {:.1} s",
                sc.cfg.name,
                out.display(),
                t0.elapsed().as_secs_f64()
            );
        }
        Cmd::GpuInfo => {
            let ctx =
                pointpath::gpu::GpuContext::new().map_err(|e| CliError::Usage(e.to_string()))?;
            print!("{}", ctx.report());
        }
        Cmd::Bench {
            backend,
            iters,
            json,
        } => print!("{}", cli::bench(backend, iters, json.as_deref(), tty)?),
        Cmd::Preprocess {
            input,
            out,
            backend,
            start,
            args,
        } => print!(
            "{}",
            cli::preprocess(&input, args.options(), &out, backend, start)?
        ),
        Cmd::Edge {
            input,
            seeds,
            args,
            method,
            grower,
            backend,
            json,
            overlay,
            mcap,
        } => {
            if seeds.len() != 2 {
                return Err(CliError::Usage(format!(
                    "give exactly two --seed U,V (got {})",
                    seeds.len()
                )));
            }
            print!(
                "{}",
                cli::edge(
                    &input,
                    args.options(),
                    [seeds[0], seeds[1]],
                    method,
                    grower,
                    backend,
                    json.as_deref(),
                    overlay.as_deref(),
                    mcap.as_deref(),
                )?
            );
        }
        Cmd::Teach {
            input,
            args,
            out,
            json,
            backend,
            calib,
            send_ur,
            workspace,
            seed,
            no_skeleton,
            hand,
            listen,
            view_png,
            view_every,
            mcap,
            realtime,
            view,
            seam,
            blend_mm,
        } => {
            let opts = cli::TeachCli {
                input,
                input_opts: args.options(),
                out,
                json,
                backend,
                calib,
                send_ur,
                workspace,
                seed,
                no_skeleton,
                hand,
                listen,
                view_png,
                view_every,
                mcap,
                realtime,
                view,
                seam,
                blend_m: blend_mm / 1000.0,
                progress: tty,
            };
            let r = cli::teach(&opts)?;
            print!("{}", r.text);
            return Ok(r.failure);
        }
        Cmd::Stream {
            input,
            args,
            to,
            realtime,
        } => {
            eprint!("{}", cli::stream(&input, args.options(), &to, realtime)?);
        }
        Cmd::Calibrate { pairs, out } => {
            print!("{}", cli::calibrate(&pairs, out.as_deref())?);
        }
        Cmd::Program {
            edge,
            calib,
            format,
            offset,
            speed,
            out,
            send_ur,
            workspace,
        } => {
            let r = cli::program(&cli::ProgramCli {
                edge,
                calib,
                format,
                offset,
                speed,
                out,
                send_ur,
                workspace,
            })?;
            print!("{}", r.text);
            return Ok(r.failure);
        }
        Cmd::Hand {
            input,
            args,
            json,
            overlay,
            backend: _,
            background,
            no_skeleton,
            mcap,
        } => {
            let mut stdout = std::io::stdout().lock();
            let s = cli::hand(
                &input,
                args.options(),
                json.as_deref(),
                overlay.as_deref(),
                mcap.as_deref(),
                background,
                no_skeleton,
                tty,
                &mut stdout,
            )?;
            print!("{s}");
        }
        Cmd::Eval {
            what:
                EvalCmd::Hand {
                    scenes,
                    randomize,
                    seed,
                    frames,
                    json,
                },
        } => print!(
            "{}",
            cli::eval_hand(
                &scenes,
                randomize.map(|n| (seed, n)),
                frames,
                json.as_deref(),
                tty
            )?
        ),
        Cmd::Eval {
            what:
                EvalCmd::Corners {
                    attempts,
                    grower,
                    backend,
                    json,
                    plot,
                },
        } => print!(
            "{}",
            cli::eval_corners(
                attempts,
                grower,
                backend,
                json.as_deref(),
                plot.as_deref(),
                tty
            )?
        ),
        Cmd::Eval {
            what:
                EvalCmd::Edges {
                    reference,
                    grower,
                    backend,
                    json,
                },
        } => print!(
            "{}",
            cli::eval_edges(&reference, grower, backend, json.as_deref(), tty)?
        ),
        Cmd::Eval {
            what:
                EvalCmd::Teach {
                    scenes,
                    seed,
                    backend,
                    json,
                    plot,
                },
        } => print!(
            "{}",
            cli::eval_teach(scenes, seed, backend, json.as_deref(), plot.as_deref(), tty)?
        ),
        Cmd::Eval {
            what:
                EvalCmd::Live {
                    input,
                    seconds,
                    view,
                    backend,
                    json,
                },
        } => print!(
            "{}",
            cli::eval_live(&cli::LiveCli {
                input,
                seconds,
                view,
                backend,
                json,
                progress: tty,
            })?
        ),
        Cmd::Eval {
            what:
                EvalCmd::Seams {
                    attempts,
                    scenes,
                    materials,
                    sensors,
                    backend,
                    json,
                    pointing,
                },
        } => print!(
            "{}",
            cli::eval_seams(
                attempts,
                &cli::seam_variants(&scenes, &materials, &sensors, pointing),
                backend,
                json.as_deref(),
                pointing,
                tty
            )?
        ),
        Cmd::Info { input, args } => print!("{}", cli::info(&input, args.options())?),
        Cmd::Convert { input, out, args } => {
            print!("{}", cli::convert(&input, &out, args.options(), tty)?)
        }
    }
    Ok(None)
}

/// Mesa's Vulkan drivers probe the window system when an instance is created and print
/// "error: XDG_RUNTIME_DIR is invalid or not set" on a headless machine, although nothing is
/// wrong for a compute tool. Give them a private runtime folder before any thread starts.
fn quiet_window_system_probe() {
    let ok = std::env::var_os("XDG_RUNTIME_DIR")
        .map(PathBuf::from)
        .is_some_and(|p| p.is_dir());
    if ok {
        return;
    }
    let dir = std::env::temp_dir().join(format!("pointpath-runtime-{}", whoami()));
    if std::fs::create_dir_all(&dir).is_ok() {
        #[cfg(unix)]
        {
            use std::os::unix::fs::PermissionsExt;
            let _ = std::fs::set_permissions(&dir, std::fs::Permissions::from_mode(0o700));
        }
        // SAFETY: called first thing in main, before any other thread exists.
        std::env::set_var("XDG_RUNTIME_DIR", &dir);
    }
}

fn whoami() -> String {
    std::env::var("USER")
        .or_else(|_| std::env::var("LOGNAME"))
        .unwrap_or_else(|_| "user".into())
}

fn main() -> ExitCode {
    quiet_window_system_probe();
    pointpath::interrupt::install();
    match run() {
        Ok(None) => ExitCode::SUCCESS,
        Ok(Some(e)) | Err(e) => {
            eprintln!("pointpath: error: {e}");
            ExitCode::FAILURE
        }
    }
}
