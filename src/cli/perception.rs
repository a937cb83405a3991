//! `pointpath preprocess`, `edge` and `hand`.

use super::{in_file, progress, CliError};
use crate::edge::json::EdgeJson;
use crate::edge::Method;
use crate::gpu::Backend;
use crate::io::{self, Input, InputOptions, Outputs};
use crate::plane::Grower;
use std::fmt::Write as _;
use std::path::Path;

/// The normal frame of an input's first frames from `start` on, on the chosen backend.
fn normal_frame_of(
    input: &Input,
    start: usize,
    backend: Backend,
) -> Result<(crate::plane::NormalFrame, String), CliError> {
    let ctx = crate::gpu::select(backend)?;
    let used = ctx
        .as_ref()
        .map(|c| c.info.name.clone())
        .unwrap_or_else(|| "cpu".into());
    let nf = crate::preprocess::from_input(input, start, ctx.as_ref())
        .map_err(|e| in_file(&input.path, e))?;
    Ok((nf, used))
}

/// `pointpath preprocess`: the normal frame of an input as pictures.
pub fn preprocess(
    path: &Path,
    opts: InputOptions,
    out: &Path,
    backend: Backend,
    start: usize,
) -> Result<String, CliError> {
    let input = Input::open(path, opts)?;
    let t0 = std::time::Instant::now();
    let (nf, used) = normal_frame_of(&input, start, backend)?;
    let ms = t0.elapsed().as_secs_f64() * 1000.0;
    let mut o = Outputs::new();
    let dir = o.stage_dir(out)?;
    crate::preprocess::write_pictures(&nf, &dir)?;
    o.commit()?;
    let valid = nf.normals.iter().filter(|n| n[3] > 0.0).count();
    Ok(format!(
        "{}: normal frame on {used} in {ms:.1} ms (including setup); {:.1} % of pixels have a normal\nwrote {}/filtered.png, filtered_preview.png, normals.png\n",
        path.display(),
        100.0 * valid as f64 / nf.k.len() as f64,
        out.display()
    ))
}

/// `pointpath edge`: normal frame of the input, two planes, their edge. Writes the edge JSON to
/// `json` (or returns it as the text) and the overlay, together. When no edge is found the
/// overlay still shows the regions that were grown, so the seeds can be corrected.
#[allow(clippy::too_many_arguments)]
pub fn edge(
    path: &Path,
    opts: InputOptions,
    seeds: [(i64, i64); 2],
    method: Method,
    grower: Grower,
    backend: Backend,
    json: Option<&Path>,
    overlay: Option<&Path>,
    mcap: Option<&Path>,
) -> Result<String, CliError> {
    for p in json.iter().chain(overlay.iter()).chain(mcap.iter()) {
        io::output::check_file(p)?;
    }
    let input = Input::open(path, opts)?;
    let (nf, _) = normal_frame_of(&input, 0, backend)?;
    let ctx = crate::gpu::select(backend)?;
    let mut gpu = match (&ctx, grower) {
        (Some(c), Grower::Parallel) => {
            let mut g = crate::gpu::grow::GpuGrower::new(c.clone(), nf.k.width, nf.k.height)?;
            g.upload(&nf)?;
            Some(g)
        }
        _ => None,
    };
    let ep = crate::edge::EdgeParams::default();
    let gp = crate::plane::GrowParams::default();
    let regions = crate::edge::grow_regions(&nf, seeds, grower, &gp, &ep, gpu.as_mut())
        .map_err(|e| in_file(path, e))?;
    let found = crate::edge::find_edge(&nf, &regions[0], &regions[1], &ep);
    let mut o = Outputs::new();
    if let Some(p) = overlay {
        let c =
            crate::viz::overlay::edge_overlay(&nf, &regions, found.as_ref().ok(), method, seeds);
        let tmp = o.stage_file(p)?;
        io::png::write_rgb(&tmp, c.width, c.height, &c.rgb)?;
    }
    let e = match found {
        Ok(e) => e,
        Err(err) => {
            if let Some(p) = overlay {
                o.commit()?;
                return Err(in_file(
                    path,
                    format!(
                        "{err} (the regions that were grown are drawn in {})",
                        p.display()
                    ),
                ));
            }
            return Err(in_file(path, err));
        }
    };
    let text = serde_json::to_string_pretty(&EdgeJson::from_result(&e, method))
        .map_err(|e| in_file(path, e))?;
    let mut note = String::new();
    if let Some(m) = mcap {
        // The frames the normal frame averaged, then the planes and the edge.
        let mut rec = io::mcap_out::Recorder::create(m, nf.k)?;
        let used = crate::params::PreprocessConfig::default().frames as usize;
        // The Fig. 5 picture (regions, edge points, seeds, segment) with the last of them.
        let pic = crate::viz::overlay::edge_overlay(&nf, &regions, Some(&e), method, seeds);
        let n = input.len().min(used);
        for i in 0..n {
            let shown = (i + 1 == n).then_some((pic.width, pic.height, &pic.rgb[..]));
            rec.frame(&input.load(i)?, shown, None)?;
        }
        let s = e.segment(method);
        let planes: Vec<(crate::plane::Plane, &[bool])> = e
            .planes
            .iter()
            .zip(&regions)
            .map(|(p, r)| (p.plane, &r.mask[..]))
            .collect();
        rec.planes_and_edge(Some(&nf), &planes, vec![s.start, s.end])?;
        note = format!("recorded {}\n", rec.finish()?.display());
    }
    match json {
        Some(p) => {
            o.file(p, text.as_bytes())?;
            o.commit()?;
            Ok(format!("wrote {}\n{note}", p.display()))
        }
        None => {
            o.commit()?;
            Ok(text + "\n" + &note)
        }
    }
}

/// `pointpath hand`: the hands of every frame. The summary lines go to `text` as each frame is
/// done, the JSON is streamed into its staged file, the overlays into their staged folder; all
/// appear together when every frame was read.
#[allow(clippy::too_many_arguments)]
pub fn hand(
    path: &Path,
    opts: InputOptions,
    json: Option<&Path>,
    overlay: Option<&Path>,
    mcap: Option<&Path>,
    background: bool,
    no_skeleton: bool,
    show: bool,
    text: &mut dyn std::io::Write,
) -> Result<String, CliError> {
    use crate::hand::track::HandTracker;
    for p in json.iter().chain(mcap.iter()) {
        io::output::check_file(p)?;
    }
    if let Some(d) = overlay {
        io::output::check_dir(d)?;
    }
    let input = Input::open(path, opts)?;
    let k = input.require_intrinsics()?;
    let p = crate::hand::HandParams::default();
    let mut tracker = HandTracker::new(k, p, background);
    let mut o = Outputs::new();
    let odir = overlay.map(|d| o.stage_dir(d)).transpose()?;
    let mut js = match json {
        Some(jp) => {
            let tmp = o.stage_file(jp)?;
            let f = std::fs::File::create(&tmp).map_err(|e| io::IoError::os(jp, e))?;
            let w = crate::hand::track::JsonStream::begin(std::io::BufWriter::new(f), &p)
                .map_err(|e| io::IoError::os(jp, e))?;
            Some((jp, w))
        }
        None => None,
    };
    let mut rec = mcap
        .map(|m| io::mcap_out::Recorder::create(m, k))
        .transpose()?;
    let mut last_gesture = None;
    let bar = progress(input.len() as u64, show, "frames");
    for i in 0..input.len() {
        crate::interrupt::check().map_err(|e| in_file(path, e))?;
        let mut f = input.load(i)?;
        if no_skeleton {
            f.bodies.clear();
        }
        let fh = tracker.push(&f);
        // The paper's Fig. 3 picture, for the overlays and the recording.
        let picture = (odir.is_some() || rec.is_some()).then(|| {
            let mut c = crate::viz::Canvas::from_depth(k.width, k.height, &f.depth);
            for h in &fh.hands {
                crate::viz::overlay::hand_overlay(
                    &mut c,
                    &h.detection,
                    tracker.params(),
                    &f.depth,
                    k.width as usize,
                );
            }
            c
        });
        if let (Some(r), Some(c)) = (rec.as_mut(), picture.as_ref()) {
            let first = fh.hands.first();
            r.frame(
                &f,
                Some((c.width, c.height, &c.rgb)),
                first.map(|h| &h.detection),
            )?;
            let g = first.and_then(|h| h.debounced);
            if g != last_gesture {
                r.log(f.t_ms, &format!("gesture {g:?}"))?;
                last_gesture = g;
            }
        }
        if let Some((jp, w)) = js.as_mut() {
            w.push(&fh).map_err(|e| io::IoError::os(jp, e))?;
        } else {
            bar.suspend(|| text.write_all(fh.summary().as_bytes()))
                .map_err(|e| in_file(Path::new("stdout"), e))?;
        }
        if let (Some(dir), Some(c)) = (&odir, picture.as_ref()) {
            io::png::write_rgb(
                &dir.join(format!("hand_{i:06}.png")),
                k.width,
                k.height,
                &c.rgb,
            )?;
        }
        bar.inc(1);
    }
    bar.finish_and_clear();
    if let Some((jp, w)) = js.take() {
        w.finish().map_err(|e| io::IoError::os(jp, e))?;
    }
    o.commit()?;
    let mut s = String::new();
    if let Some(p) = json {
        let _ = writeln!(s, "wrote {} frames to {}", input.len(), p.display());
    }
    if let Some(d) = overlay {
        let _ = writeln!(s, "wrote {} overlays to {}", input.len(), d.display());
    }
    if let Some(r) = rec {
        let _ = writeln!(s, "recorded {}", r.finish()?.display());
    }
    Ok(s)
}
