//! `pointpath eval seams`: the seam scenes' corners, Hausdorff distance and closure.

use super::{progress, CliError};
use crate::gpu::Backend;
use std::path::Path;

/// The scenes with a seam and truth.
pub const SEAM_SCENES: [&str; 3] = ["tray", "tray_aluminium", "box_corner"];

/// `pointpath eval seams`.
pub fn eval_seams(
    attempts: usize,
    backend: Backend,
    json: Option<&Path>,
    show: bool,
) -> Result<String, CliError> {
    use crate::eval::seams;
    if let Some(j) = json {
        crate::io::output::check_file(j)?;
    }
    let ctx = crate::gpu::select(backend)?;
    let bar = progress((attempts * SEAM_SCENES.len()) as u64, show, "attempts");
    let t0 = std::time::Instant::now();
    let rows =
        seams::run(&SEAM_SCENES, attempts.max(1), ctx.as_ref(), &bar).map_err(CliError::Usage)?;
    bar.finish_and_clear();
    let mut out = format!(
        "Seams of several edges, {attempts} attempts per scene (independent noise; seeds inside the true faces), on {}, {:.1} s\n\n",
        ctx.as_ref().map(|c| c.info.name.clone()).unwrap_or_else(|| "cpu".into()),
        t0.elapsed().as_secs_f64()
    );
    out += &seams::table(&rows);
    let doc = json.map(|p| (p, serde_json::to_string_pretty(&rows)));
    super::eval::write_outputs(&mut out, doc, None)?;
    Ok(out)
}
