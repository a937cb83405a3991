//! Kinect v2 sensor noise: axial σ(z, θ), dropouts, outliers, multipath and flying pixels.

use super::config::Material;

pub use crate::sensor::axial_sigma_mm;

/// Probability that a pixel of this material returns no measurement at incidence `theta`
/// (`cos` = cos θ, passed in because the caller has it).
pub fn dropout_prob(m: &Material, theta: f64, cos: f64) -> f64 {
    let s2 = 1.0 - cos * cos;
    let mut p = m.dropout + m.dropout_grazing * s2 * s2;
    if theta.to_degrees() < m.specular_deg {
        p += m.saturation;
    }
    p.clamp(0.0, 1.0)
}

/// Multipath bias (mm, positive = measured farther) at distance `dist` metres from a concave crease.
pub fn multipath_mm(m: &Material, dist: f64) -> f64 {
    if m.multipath_mm <= 0.0 || m.multipath_range_m <= 0.0 {
        return 0.0;
    }
    m.multipath_mm * (-dist / m.multipath_range_m).exp()
}
