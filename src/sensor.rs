//! What the perception side knows of the depth sensor: the Kinect v2's axial noise model, used
//! to set tolerances (the edge walk's) and by the scene renderer to make noise.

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
