//! Kinect v2 scene renderer: ray-cast depth sequences with sensor noise, skeletons and ground truth.

mod build;
pub mod config;
pub mod geom;
pub mod noise;
pub mod operator;
pub mod random;
mod raycast;
pub mod record;
pub mod render;
pub mod sensor;
mod skeleton;
mod truth;

pub use crate::hand::gesture::Gesture;
pub use config::SceneConfig;
pub use operator::Side;
pub use render::{RenderedFrame, Scene};

use std::path::PathBuf;

/// Scene loading and rendering errors.
#[derive(Debug, thiserror::Error)]
pub enum SceneError {
    #[error("{path}: {source}")]
    Read {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("{path}: not a valid scene file: {msg}")]
    Parse { path: PathBuf, msg: String },
    #[error("{path}: {msg}")]
    Invalid { path: PathBuf, msg: String },
    #[error(transparent)]
    Io(#[from] crate::io::IoError),
}

/// The built-in scenes shipped in `scenes/`, compiled in so `pointpath teach` runs with no files.
pub const BUILTIN: [(&str, &str); 12] = [
    (
        "cardboard_box",
        include_str!("../../scenes/cardboard_box.toml"),
    ),
    (
        "aluminium_angle",
        include_str!("../../scenes/aluminium_angle.toml"),
    ),
    (
        "aluminium_treated",
        include_str!("../../scenes/aluminium_treated.toml"),
    ),
    ("gestures", include_str!("../../scenes/gestures.toml")),
    (
        "cardboard_undo",
        include_str!("../../scenes/cardboard_undo.toml"),
    ),
    (
        "cardboard_pause",
        include_str!("../../scenes/cardboard_pause.toml"),
    ),
    ("menu_jog", include_str!("../../scenes/menu_jog.toml")),
    ("tray", include_str!("../../scenes/tray.toml")),
    (
        "tray_aluminium",
        include_str!("../../scenes/tray_aluminium.toml"),
    ),
    ("box_corner", include_str!("../../scenes/box_corner.toml")),
    ("box_lid", include_str!("../../scenes/box_lid.toml")),
    ("l_bracket", include_str!("../../scenes/l_bracket.toml")),
];
