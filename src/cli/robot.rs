//! `pointpath calibrate` and `program`.

use super::{in_file, CliError, Report};
use crate::edge::json::EdgeJson;
use crate::io;
use crate::io::Outputs;
use crate::robot::Workspace;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// `pointpath calibrate`: the Kabsch fit and its residual; the transform JSON when asked.
pub fn calibrate(pairs: &Path, out: Option<&Path>) -> Result<String, CliError> {
    let (cam, base) = crate::robot::calib::read_pairs(pairs)?;
    let (t, rms) = crate::robot::calib::solve(&cam, &base).map_err(|e| in_file(pairs, e))?;
    let json = t.to_json();
    let mut s = format!(
        "{} point pairs, RMS residual {:.2} mm\n",
        cam.len(),
        rms * 1000.0
    );
    match out {
        Some(p) => {
            let mut o = Outputs::new();
            o.file(p, json.as_bytes())?;
            o.commit()?;
            s += &format!("wrote {}\n", p.display());
        }
        None => s += &(json + "\n"),
    }
    Ok(s)
}

/// Options of `pointpath program`.
#[derive(Clone, Debug)]
pub struct ProgramCli {
    pub edge: PathBuf,
    pub calib: Option<PathBuf>,
    pub format: crate::robot::writers::Format,
    pub offset: f64,
    pub speed: f64,
    pub out: Option<PathBuf>,
    pub send_ur: Option<String>,
    pub workspace: Workspace,
}

/// `pointpath program`: an edge JSON → a robot program. Everything is checked before anything
/// is written; the program file is written before it is sent, and the send reported apart.
pub fn program(o: &ProgramCli) -> Result<Report, CliError> {
    use crate::robot::writers::Format;
    if o.send_ur.is_some() && o.calib.is_none() {
        return Err(CliError::Usage(
            "--send-ur needs --calib: without a calibration the path is in the camera frame, not the robot's".into(),
        ));
    }
    if o.send_ur.is_some() && o.format != Format::Urscript {
        return Err(CliError::Usage(
            "--send-ur sends URScript: use --format urscript".into(),
        ));
    }
    if let Some(p) = &o.out {
        io::output::check_file(p)?;
    }
    let edge = EdgeJson::load(&o.edge)?;
    let calib = o
        .calib
        .as_deref()
        .map(crate::robot::Transform::load)
        .transpose()?;
    let prog = crate::robot::program::from_edge(
        &edge,
        calib.as_ref(),
        o.format,
        o.offset,
        o.speed,
        &o.workspace,
    )
    .map_err(|e| match e {
        crate::robot::program::ProgramError::Offset(_) => {
            CliError::Usage(format!("--offset {} m: {e}", o.offset))
        }
        crate::robot::program::ProgramError::Speed(_) => {
            CliError::Usage(format!("--speed {} m/s: {e}", o.speed))
        }
        _ => in_file(&o.edge, e),
    })?;
    let mut text = String::new();
    if !prog.calibrated() {
        text += "pointpath: not calibrated: the program is in the camera frame (pass --calib FILE for the robot base frame)\n";
    }
    match &o.out {
        Some(p) => {
            let mut out = Outputs::new();
            out.file(p, prog.text.as_bytes())?;
            out.commit()?;
            let _ = writeln!(text, "wrote {}", p.display());
        }
        None if o.send_ur.is_none() => text += &prog.text,
        None => {}
    }
    let failure = o.send_ur.as_ref().and_then(|host| {
        match crate::robot::send::send_ur(host, &prog.text, std::time::Duration::from_secs(3)) {
            Ok(d) => {
                let _ = writeln!(
                    text,
                    "sent {} bytes of URScript to {}; the controller went on sending state",
                    d.bytes, d.addr
                );
                None
            }
            Err(e) => Some(CliError::Send(format!("not sent: {e}"))),
        }
    });
    Ok(Report { text, failure })
}
