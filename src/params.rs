//! Parameter structs shared by the WGSL shaders and their CPU references (same field order).

use bytemuck::{Pod, Zeroable};

/// `shaders/average.wgsl` `AverageParams`.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct AverageParams {
    /// Image width in pixels.
    pub width: u32,
    /// Image height in pixels.
    pub height: u32,
    /// Ring slots holding a frame (≤ slots allocated).
    pub count: u32,
    /// Valid samples needed for a valid mean (the K of "K of N").
    pub min_valid: u32,
    /// u32 words per ring slot: ceil(width·height / 2).
    pub slot_words: u32,
    /// Padding to 16 bytes.
    pub _pad0: u32,
    /// Padding.
    pub _pad1: u32,
    /// Padding.
    pub _pad2: u32,
}

/// `shaders/bilateral.wgsl` `BilateralParams`.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct BilateralParams {
    /// Image width in pixels.
    pub width: u32,
    /// Image height in pixels.
    pub height: u32,
    /// Window radius in pixels (window is (2r+1)²).
    pub radius: i32,
    /// 1: range σ grows with depth like the sensor's axial noise; 0: fixed.
    pub adaptive: u32,
    /// Spatial coefficient log2(e) / (2σs²), σs in pixels.
    pub ks: f32,
    /// Range σ in mm (at 1 m when adaptive).
    pub sigma_r_mm: f32,
    /// Padding to 16 bytes.
    pub _pad0: f32,
    /// Padding.
    pub _pad1: f32,
}

/// `shaders/normals.wgsl` `NormalsParams`.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct NormalsParams {
    /// Image width in pixels.
    pub width: u32,
    /// Image height in pixels.
    pub height: u32,
    /// Focal length x, pixels.
    pub fx: f32,
    /// Focal length y, pixels.
    pub fy: f32,
    /// Principal point x, pixels.
    pub cx: f32,
    /// Principal point y, pixels.
    pub cy: f32,
    /// Depth jump between neighbours, as a fraction of the centre depth, beyond which they are
    /// not differenced (an object edge).
    pub jump: f32,
    /// Padding to 16 bytes.
    pub _pad0: f32,
}

/// User-facing settings of the preprocessing chain (the paper's §4.2 "normal frame").
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct PreprocessConfig {
    /// Frames averaged (the paper averages 5, §4.2).
    pub frames: u32,
    /// Valid samples a pixel needs among them (K of N).
    pub min_valid: u32,
    /// Bilateral window radius, pixels.
    pub radius: u32,
    /// Bilateral spatial σ, pixels.
    pub sigma_s_px: f32,
    /// Bilateral range σ, mm (at 1 m when `adaptive`).
    pub sigma_r_mm: f32,
    /// Range σ grows with depth like the Kinect v2 axial noise.
    pub adaptive: bool,
    /// Neighbour depth jump (fraction of depth) treated as an object edge by the normals.
    pub jump: f32,
}

impl Default for PreprocessConfig {
    fn default() -> Self {
        PreprocessConfig {
            frames: 5,
            min_valid: 3,
            radius: 2,
            sigma_s_px: 1.5,
            sigma_r_mm: 4.0,
            adaptive: true,
            jump: 0.03,
        }
    }
}

impl PreprocessConfig {
    /// Checks the numbers.
    pub fn validate(&self) -> Result<(), String> {
        if self.frames == 0 || self.frames > 64 {
            return Err(format!("frames must be 1..=64, got {}", self.frames));
        }
        if self.min_valid == 0 || self.min_valid > self.frames {
            return Err(format!(
                "min_valid must be 1..={}, got {}",
                self.frames, self.min_valid
            ));
        }
        if self.radius > 15 {
            return Err(format!(
                "bilateral radius must be ≤ 15, got {}",
                self.radius
            ));
        }
        if !(self.sigma_s_px > 0.0
            && self.sigma_s_px.is_finite()
            && self.sigma_r_mm > 0.0
            && self.sigma_r_mm.is_finite())
        {
            return Err("bilateral σ values must be positive".into());
        }
        if !(self.jump > 0.0 && self.jump.is_finite()) {
            return Err("normals jump must be positive".into());
        }
        Ok(())
    }

    /// The shaders' parameter blocks for an image of this size and camera.
    pub fn shader_params(
        &self,
        k: &crate::frame::Intrinsics,
        count: u32,
    ) -> (AverageParams, BilateralParams, NormalsParams) {
        let (w, h) = (k.width, k.height);
        let avg = AverageParams {
            width: w,
            height: h,
            count,
            min_valid: self.min_valid.min(count.max(1)),
            slot_words: (w * h).div_ceil(2),
            ..Default::default()
        };
        let bil = BilateralParams {
            width: w,
            height: h,
            radius: self.radius as i32,
            adaptive: self.adaptive as u32,
            ks: std::f32::consts::LOG2_E / (2.0 * self.sigma_s_px * self.sigma_s_px),
            sigma_r_mm: self.sigma_r_mm,
            ..Default::default()
        };
        let nrm = NormalsParams {
            width: w,
            height: h,
            fx: k.fx as f32,
            fy: k.fy as f32,
            cx: k.cx as f32,
            cy: k.cy as f32,
            jump: self.jump,
            ..Default::default()
        };
        (avg, bil, nrm)
    }
}

/// `shaders/grow_*.wgsl` `GrowParams`.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct GrowUniform {
    /// Image width in pixels.
    pub width: u32,
    /// Image height in pixels.
    pub height: u32,
    /// Seed pixel index (v·width + u).
    pub seed: u32,
    /// Most refit iterations (≤ 16).
    pub max_iters: u32,
    /// cos of the largest normal angle to the plane's normal.
    pub cos_max: f32,
    /// Largest distance from the plane, metres.
    pub max_dist: f32,
    /// GPU only: the reduce's 4096-pixel blocks `block0..block1` (those covering `rect`).
    pub block0: u32,
    pub block1: u32,
    /// GPU only: the rectangle (x0, y0, x1, y1; ends exclusive) this iteration examines; every
    /// label outside it is `NO_LABEL`.
    pub rect: [u32; 4],
    /// GPU only: the rectangle the mask writes (it holds `rect` and the previous iteration's, so
    /// labels left outside the new `rect` are cleared).
    pub outer: [u32; 4],
}

/// `shaders/grow_*.wgsl` `GrowState` (storage buffer, updated by grow_finalize.wgsl).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct GrowState {
    /// Current plane: unit normal (xyz) and d (w), `n·p + d = 0`.
    pub plane: [f32; 4],
    /// Pixels in the region of the last iteration.
    pub count: u32,
    /// 1 once converged (or empty, or out of iterations): later passes do nothing.
    pub done: u32,
    /// Iterations run.
    pub iter: u32,
    /// GPU only: 1 when the last iteration's region reached the border of its rectangle (it
    /// may continue outside): nothing was committed and the iteration must run on the whole
    /// image.
    pub retry: u32,
    /// Region size after each iteration.
    pub counts: [u32; 16],
    /// GPU only: the last iteration's region bounding box (x0, y0, x1, y1; ends inclusive).
    pub bbox: [u32; 4],
}

/// Label of a pixel that is not a candidate.
pub const NO_LABEL: u32 = u32::MAX;
