//! Kinect v2 sensor noise: axial σ(z, θ), dropouts, outliers, multipath and flying pixels.

use super::config::Material;

/// Axial noise σ in millimetres of a Kinect v2 at depth `z` metres and incidence angle `theta`
/// radians (0 = facing the camera), after Fankhauser, Bloesch, Rodriguez, Kaestner, Hutter and
/// Siegwart, "Kinect v2 for Mobile Robot Navigation: Evaluation and Modeling", ICAR 2015, eq. (1):
/// σ_z = 1.5 − 0.5·z + 0.3·z² + 0.1·z^{3/2}·θ²/(π/2 − θ)² [mm]. The angle term is clamped at 85°
/// where the model diverges.
pub fn axial_sigma_mm(z: f64, theta: f64) -> f64 {
    let th = theta.clamp(0.0, 85f64.to_radians());
    let g = th * th / ((std::f64::consts::FRAC_PI_2 - th).powi(2));
    1.5 - 0.5 * z + 0.3 * z * z + 0.1 * z * z.sqrt() * g
}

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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sigma_grows_with_distance_and_angle() {
        assert!((axial_sigma_mm(1.0, 0.0) - 1.3).abs() < 1e-12);
        assert!(axial_sigma_mm(3.0, 0.0) > axial_sigma_mm(1.0, 0.0));
        assert!(axial_sigma_mm(1.0, 1.2) > axial_sigma_mm(1.0, 0.3));
        assert!(axial_sigma_mm(1.0, 1.6).is_finite());
    }
}
