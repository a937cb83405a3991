//! The paper's §4.2 "normal frame" (filtered depth, vertex map, normals of one view) and its
//! vector type: the leaf that the preprocessing, both plane growers and the edge finder share.

use crate::frame::Intrinsics;

/// A vertex or normal as the shaders store it: x, y, z and w (w > 0: valid).
pub type Vec4 = [f32; 4];

/// The paper's §4.2 "normal frame": filtered depth, vertex map and normals of one view.
#[derive(Clone, Debug)]
pub struct NormalFrame {
    pub k: Intrinsics,
    /// Filtered depth, mm (0 = invalid).
    pub depth_mm: Vec<f32>,
    /// Vertices, metres, w = validity.
    pub vertices: Vec<Vec4>,
    /// Unit normals facing the camera, w = validity.
    pub normals: Vec<Vec4>,
}

impl NormalFrame {
    /// Pixel index of (u, v).
    pub fn idx(&self, u: u32, v: u32) -> usize {
        v as usize * self.k.width as usize + u as usize
    }
    /// True when pixel `i` has a normal.
    pub fn has_normal(&self, i: usize) -> bool {
        self.normals[i][3] > 0.0
    }
}
