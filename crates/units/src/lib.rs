//! # units — conversions at the boundary
//!
//! Every quantity inside `wheelspeed` is an SI `f64` (rad, rad/s, Pa, m, kg m², N m);
//! units appear only in names at the boundary (`speed_rpm`, `pressure_pa`). This crate
//! holds the handful of conversions, so none of them is written twice.
//!
//! ```
//! assert!((units::rpm_to_rad_per_s(60.0) - 2.0 * std::f64::consts::PI).abs() < 1e-15);
//! assert_eq!(units::bar_to_pa(1.0), 1.0e5);
//! ```

use std::f64::consts::PI;

/// Revolutions per minute → rad/s.
pub fn rpm_to_rad_per_s(rpm: f64) -> f64 {
    rpm * 2.0 * PI / 60.0
}

/// rad/s → revolutions per minute.
pub fn rad_per_s_to_rpm(omega: f64) -> f64 {
    omega * 60.0 / (2.0 * PI)
}

/// Hz → rad/s.
pub fn hz_to_rad_per_s(f: f64) -> f64 {
    2.0 * PI * f
}

/// rad/s → Hz.
pub fn rad_per_s_to_hz(omega: f64) -> f64 {
    omega / (2.0 * PI)
}

/// bar → Pa.
pub fn bar_to_pa(p: f64) -> f64 {
    p * 1.0e5
}

/// Pa → bar.
pub fn pa_to_bar(p: f64) -> f64 {
    p * 1.0e-5
}

/// Degrees → radians.
pub fn deg_to_rad(a: f64) -> f64 {
    a.to_radians()
}

/// Radians → degrees.
pub fn rad_to_deg(a: f64) -> f64 {
    a.to_degrees()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trips_are_identities_to_rounding() {
        for x in [0.0, 1.0, 1750.0, -3.5, 1e6] {
            assert!((rad_per_s_to_rpm(rpm_to_rad_per_s(x)) - x).abs() <= 4.0 * f64::EPSILON * x.abs());
            assert!((rad_per_s_to_hz(hz_to_rad_per_s(x)) - x).abs() <= 4.0 * f64::EPSILON * x.abs());
            assert!((pa_to_bar(bar_to_pa(x)) - x).abs() <= 4.0 * f64::EPSILON * x.abs());
            assert!((rad_to_deg(deg_to_rad(x)) - x).abs() <= 4.0 * f64::EPSILON * x.abs());
        }
    }

    #[test]
    fn known_values() {
        // 1750 rpm crank speed is 29.1666… Hz (thesis Fig. 6.5 uses it with (2.1)).
        assert!((rad_per_s_to_hz(rpm_to_rad_per_s(1750.0)) - 1750.0 / 60.0).abs() < 1e-12);
        assert_eq!(deg_to_rad(180.0), PI);
    }
}
