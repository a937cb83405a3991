//! `pointpath eval seams`: the seam scenes' corners, Hausdorff distance and closure.

use super::{progress, CliError};
use crate::gpu::Backend;
use std::path::Path;

/// The scenes with a seam and truth.
pub const SEAM_SCENES: [&str; 5] = [
    "tray",
    "tray_aluminium",
    "box_corner",
    "box_lid",
    "l_bracket",
];

/// The scene specs (`NAME[/MATERIAL][@SENSOR]`, see [`crate::eval::seams::scene_variant`]) for
/// `eval seams`: each scene (default: every seam scene) in each material and under each sensor
/// model named (none named: the scene's own); `all` names every preset or model.
pub fn variants(scenes: &[String], materials: &[String], sensors: &[String]) -> Vec<String> {
    // No list: the scene's own; a list (or `all`): each named one instead.
    let expand = |v: &[String], all: Vec<String>| -> Vec<Option<String>> {
        if v.is_empty() {
            return vec![None];
        }
        let names = if v.iter().any(|m| m == "all") {
            all
        } else {
            v.to_vec()
        };
        names.into_iter().map(Some).collect()
    };
    let scenes: Vec<String> = if scenes.is_empty() {
        SEAM_SCENES.iter().map(|s| s.to_string()).collect()
    } else {
        scenes.to_vec()
    };
    let mats = expand(
        materials,
        crate::scene::config::Material::presets()
            .into_keys()
            .collect(),
    );
    let sens = expand(
        sensors,
        crate::scene::config::SensorModel::ALL
            .iter()
            .map(|m| m.name().to_string())
            .collect(),
    );
    let mut out = Vec::new();
    for s in &scenes {
        for m in &mats {
            for x in &sens {
                let mut spec = s.clone();
                if let Some(m) = m {
                    spec += &format!("/{m}");
                }
                if let Some(x) = x {
                    spec += &format!("@{x}");
                }
                out.push(spec);
            }
        }
    }
    out
}

/// `pointpath eval seams`.
pub fn eval_seams(
    attempts: usize,
    scenes: &[String],
    backend: Backend,
    json: Option<&Path>,
    show: bool,
) -> Result<String, CliError> {
    use crate::eval::seams;
    if let Some(j) = json {
        crate::io::output::check_file(j)?;
    }
    let scenes: Vec<&str> = scenes.iter().map(|s| s.as_str()).collect();
    let ctx = crate::gpu::select(backend)?;
    let bar = progress((attempts * scenes.len()) as u64, show, "attempts");
    let t0 = std::time::Instant::now();
    let rows = seams::run(&scenes, attempts.max(1), ctx.as_ref(), &bar).map_err(CliError::Usage)?;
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
