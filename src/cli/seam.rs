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

/// The seam scenes with an operator timeline, taught end to end by `eval seams --pointing`
/// (box_corner has no operator).
pub const POINTING_SEAM_SCENES: [&str; 4] = ["tray", "tray_aluminium", "box_lid", "l_bracket"];

/// The scene specs (`NAME[/MATERIAL][@SENSOR]`, see [`crate::scene::record::variant`]) for
/// `eval seams`: each scene (default: every seam scene) in each material and under each sensor
/// model named (none named: the scene's own); `all` names every preset or model. With
/// `pointing`, the default scenes are those with an operator.
pub fn variants(
    scenes: &[String],
    materials: &[String],
    sensors: &[String],
    pointing: bool,
) -> Vec<String> {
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
        let all: &[&str] = if pointing {
            &POINTING_SEAM_SCENES
        } else {
            &SEAM_SCENES
        };
        all.iter().map(|s| s.to_string()).collect()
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
    pointing: bool,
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
    let run = if pointing {
        seams::run_pointing
    } else {
        seams::run
    };
    let rows = run(&scenes, attempts.max(1), ctx.as_ref(), &bar).map_err(CliError::Usage)?;
    bar.finish_and_clear();
    let how = if pointing {
        "taught end to end by the operator's pointing, gestures and gate included; seam ms: the frame of the last confirm"
    } else {
        "seeds inside the true faces"
    };
    let mut out = format!(
        "Seams of several edges, {attempts} attempts per scene (independent noise; {how}), on {}, {:.1} s\n\n",
        ctx.as_ref().map(|c| c.info.name.clone()).unwrap_or_else(|| "cpu".into()),
        t0.elapsed().as_secs_f64()
    );
    out += &seams::table(&rows);
    let doc = json.map(|p| (p, serde_json::to_string_pretty(&rows)));
    super::eval::write_outputs(&mut out, doc, None)?;
    Ok(out)
}
