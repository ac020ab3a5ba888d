//! Scalar math through `libm`, so that std and no_std builds compute bit-identical results.
//!
//! `core` has no `f64::sqrt`, `sin`, ... ; these thin wrappers keep call sites readable.

use crate::Vector3;

/// Square root.
#[inline]
pub fn sqrt(x: f64) -> f64 {
    libm::sqrt(x)
}
/// Cube root.
#[inline]
pub fn cbrt(x: f64) -> f64 {
    libm::cbrt(x)
}
/// Sine (argument in rad).
#[inline]
pub fn sin(x: f64) -> f64 {
    libm::sin(x)
}
/// Cosine (argument in rad).
#[inline]
pub fn cos(x: f64) -> f64 {
    libm::cos(x)
}
/// `(sin x, cos x)` in one call.
#[inline]
pub fn sin_cos(x: f64) -> (f64, f64) {
    libm::sincos(x)
}
/// Tangent (argument in rad).
#[inline]
pub fn tan(x: f64) -> f64 {
    libm::tan(x)
}
/// Four-quadrant arc tangent of `y/x` (rad).
///
/// For a positive finite `x` (the error angles of every control step) this is `atan(y / x)`,
/// bit for bit what `libm::atan2` returns there: `libm::atan2` computes `atan(|y/x|)` and
/// restores the sign, `libm::atan` is exactly odd, and both give the same `pi/2` for
/// `|y/x| > 2^64` (overflow of the quotient included). Skipping `atan2`'s case analysis saves
/// ~40 instructions per call.
#[inline]
pub fn atan2(y: f64, x: f64) -> f64 {
    if x > 0.0 && x < f64::INFINITY {
        libm::atan(y / x)
    } else {
        libm::atan2(y, x)
    }
}
/// Arc sine (rad); the argument is clamped to `[-1, 1]` so rounding never yields NaN.
#[inline]
pub fn asin(x: f64) -> f64 {
    libm::asin(x.clamp(-1.0, 1.0))
}
/// Arc cosine (rad); the argument is clamped to `[-1, 1]`.
#[inline]
pub fn acos(x: f64) -> f64 {
    libm::acos(x.clamp(-1.0, 1.0))
}
/// Absolute value.
#[inline]
pub fn abs(x: f64) -> f64 {
    libm::fabs(x)
}
/// Exponential.
#[inline]
pub fn exp(x: f64) -> f64 {
    libm::exp(x)
}
/// Natural logarithm.
#[inline]
pub fn ln(x: f64) -> f64 {
    libm::log(x)
}
/// Largest integer not above `x`.
#[inline]
pub fn floor(x: f64) -> f64 {
    libm::floor(x)
}
/// Largest integer not above `x`.
#[inline]
pub fn ceil(x: f64) -> f64 {
    libm::ceil(x)
}
/// `sqrt(x^2 + y^2)` without undue overflow.
#[inline]
pub fn hypot(x: f64, y: f64) -> f64 {
    libm::hypot(x, y)
}
/// Euclidean norm of a 3-vector.
#[inline]
pub fn norm(v: &Vector3) -> f64 {
    sqrt(v.dot(v))
}

/// A unit vector orthogonal to the unit vector `axis`, chosen continuously from the world axis
/// least aligned with it: world x, unless `axis` is within ~55 deg of x, then world y.
pub fn orthogonal_unit(axis: &Vector3) -> Vector3 {
    let reference = if abs(axis.x) < 0.57 {
        Vector3::x()
    } else {
        Vector3::y()
    };
    let v = reference - axis * axis.dot(&reference);
    v / norm(&v)
}

/// Rotate `v` about the unit vector `axis` by `angle` (rad), Rodrigues' formula.
#[inline]
pub fn rotate(v: &Vector3, axis: &Vector3, angle: f64) -> Vector3 {
    let (s, c) = sin_cos(angle);
    v * c + axis.cross(v) * s + axis * (axis.dot(v) * (1.0 - c))
}

/// Largest `|delta|` (rad) for [`sin_cos_offset`]: there its series, to `delta^9`, drop terms
/// below `delta^11 / 11! < 1.3e-22`.
pub const MAX_SIN_COS_OFFSET: f64 = 0.05;

/// `(sin(a + delta), cos(a + delta))` from `(sin a, cos a)` by the angle-addition formulas, with
/// `sin delta` and `versine 1 - cos delta` as series (`|delta| <= MAX_SIN_COS_OFFSET`): within
/// an ulp and a half of `sin_cos(a + delta)` for an exact anchor, at a third of its cost. Written as
/// the anchor's value plus a small correction, so the rounding is that of the final sum.
#[inline]
pub fn sin_cos_offset(delta: f64, (sin_a, cos_a): (f64, f64)) -> (f64, f64) {
    let x = delta * delta;
    let sine = delta
        * (1.0 - x * (1.0 / 6.0 - x * (1.0 / 120.0 - x * (1.0 / 5_040.0 - x * (1.0 / 362_880.0)))));
    let versine = x
        * (1.0 / 2.0
            - x * (1.0 / 24.0
                - x * (1.0 / 720.0 - x * (1.0 / 40_320.0 - x * (1.0 / 3_628_800.0)))));
    (
        sin_a + (cos_a * sine - sin_a * versine),
        cos_a - (sin_a * sine + cos_a * versine),
    )
}

/// Below this squared angle (rad^2, an angle of 0.1 rad) [`rotate_by_vector`] uses the Taylor
/// series of Rodrigues' coefficients: the first dropped terms are `theta^12 / 12!` relative,
/// `< 3e-21` there, far below rounding.
const SMALL_ROTATION_SQUARED: f64 = 1e-2;

/// Rotate `v` by the rotation vector `rotation` (axis times angle, rad).
///
/// Rodrigues' formula in the rotation vector `r` itself,
/// `v cos(theta) + (r x v) sin(theta)/theta + r (r . v) (1 - cos(theta))/theta^2`, so that a
/// control step's small turn (`theta = |omega| T`, ~1e-3 rad) needs no root, division or
/// trigonometric call: the three coefficients are even series in `theta` (to `theta^10`).
#[inline(always)]
pub fn rotate_by_vector(v: &Vector3, rotation: &Vector3) -> Vector3 {
    let squared = rotation.dot(rotation);
    if squared < SMALL_ROTATION_SQUARED {
        // Horner in theta^2 with the reciprocal factorials as constants (no division).
        let x = squared;
        let cos = 1.0
            - x * (1.0 / 2.0
                - x * (1.0 / 24.0
                    - x * (1.0 / 720.0 - x * (1.0 / 40_320.0 - x * (1.0 / 3_628_800.0)))));
        let sinc = 1.0
            - x * (1.0 / 6.0
                - x * (1.0 / 120.0
                    - x * (1.0 / 5_040.0 - x * (1.0 / 362_880.0 - x * (1.0 / 39_916_800.0)))));
        let versine = 1.0 / 2.0
            - x * (1.0 / 24.0
                - x * (1.0 / 720.0
                    - x * (1.0 / 40_320.0 - x * (1.0 / 3_628_800.0 - x * (1.0 / 479_001_600.0)))));
        return v * cos + rotation.cross(v) * sinc + rotation * (rotation.dot(v) * versine);
    }
    // Here `angle >= 0.1` (or NaN, which propagates).
    let angle = sqrt(squared);
    rotate(v, &(rotation / angle), angle)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The fast path of [`atan2`] is `libm::atan2` bit for bit wherever it is taken: ordinary
    /// quotients, zeros of both signs, quotients beyond 2^64 and their overflow, subnormal and
    /// huge `x`, infinite and NaN `y`.
    #[test]
    fn atan2_is_libm_bit_for_bit() {
        let ys = [
            0.0,
            -0.0,
            1e-310,
            -3e-300,
            1e-20,
            0.3,
            -0.4375,
            0.7,
            -1.1875,
            2.0,
            -2.4375,
            5.0,
            1e19,
            -1e20,
            3e300,
            f64::MAX,
            f64::INFINITY,
            -f64::INFINITY,
            f64::NAN,
        ];
        let xs = [
            5e-324,
            1e-310,
            1e-200,
            1e-19,
            0.1,
            0.9999,
            1.0,
            1.5,
            2.0,
            1e18,
            1e300,
            f64::MAX,
        ];
        let mut count = 0;
        for &x in &xs {
            for &y in &ys {
                for (y, x) in [(y, x), (y * 0.987_654_321, x * 1.234_567_89)] {
                    let (ours, theirs) = (atan2(y, x), libm::atan2(y, x));
                    assert!(
                        ours.to_bits() == theirs.to_bits() || (ours.is_nan() && theirs.is_nan()),
                        "atan2({y:e}, {x:e}) = {ours:e}, libm {theirs:e}"
                    );
                    count += 1;
                }
            }
        }
        // A dense sweep of the angles of the control step (|angle| < pi/2).
        for k in 0..20_000 {
            let angle = 0.999 * core::f64::consts::PI * (k as f64 / 20_000.0 - 0.5);
            let (y, x) = (libm::sin(angle) * 1.7, libm::cos(angle) * 1.7);
            assert_eq!(
                atan2(y, x).to_bits(),
                libm::atan2(y, x).to_bits(),
                "angle {angle}"
            );
            count += 1;
        }
        assert!(count > 20_000);
    }

    /// [`sin_cos_offset`] against `sin_cos` of the sum, for anchors over a turn (`|a| >= 0.1`,
    /// so that `delta = b - a` is exact for `b = a + offset`) and offsets up to the limit:
    /// within 3.4e-16, an ulp and a half of values near 1 (libm's own error in the anchor and
    /// in the reference included).
    #[test]
    fn offset_sines_match_libm_to_an_ulp_and_a_half() {
        let mut worst: f64 = 0.0;
        for i in 0..400 {
            let a = 0.1 + 3.1 * i as f64 / 399.0;
            for a in [a, -a] {
                let anchor = sin_cos(a);
                for k in 0..=100 {
                    let b = a + MAX_SIN_COS_OFFSET * (k as f64 / 50.0 - 1.0);
                    let (s, c) = sin_cos_offset(b - a, anchor);
                    let (s_ref, c_ref) = sin_cos(b);
                    worst = worst.max((s - s_ref).abs()).max((c - c_ref).abs());
                }
            }
        }
        assert!(worst <= 3.4e-16, "largest difference {worst:e}");
    }

    /// The series form of [`rotate_by_vector`] against Rodrigues' formula with the angle's own
    /// sine and cosine (the form used above 0.1 rad), over angles from 1e-9 rad to the switch
    /// and on both sides of it: within 2.5e-16 per component of a unit vector (about one ulp
    /// of the terms), unit length kept to 3e-16.
    #[test]
    fn small_rotations_match_rodrigues_to_rounding() {
        let axes = [
            Vector3::new(0.267_261_24, 0.534_522_48, 0.801_783_73).normalize(),
            Vector3::new(-0.6, 0.0, 0.8),
            Vector3::z(),
        ];
        let vectors = [
            Vector3::new(0.48, -0.6, 0.64),
            Vector3::new(0.0, 1.0, 0.0),
            Vector3::new(-0.36, 0.48, -0.8),
        ];
        let mut worst: f64 = 0.0;
        for axis in &axes {
            for v in &vectors {
                for k in 0..=400 {
                    // Angles 1e-9 .. ~0.12 rad, log-spaced, then a fine sweep around 0.1.
                    let angle = if k < 300 {
                        1e-9 * libm::pow(1.2e8, k as f64 / 300.0)
                    } else {
                        0.099 + 0.002 * (k - 300) as f64 / 100.0
                    };
                    let reference = rotate(v, axis, angle);
                    let ours = rotate_by_vector(v, &(axis * angle));
                    worst = worst.max((ours - reference).amax());
                    assert!((norm(&ours) - 1.0).abs() <= 3e-16, "norm at {angle:e}");
                }
            }
        }
        assert!(worst <= 2.5e-16, "largest difference {worst:e}");
        let v = Vector3::new(0.48, -0.6, 0.64);
        assert_eq!(rotate_by_vector(&v, &Vector3::zeros()), v);
        assert!(
            rotate_by_vector(&v, &Vector3::new(f64::NAN, 0.0, 0.0))
                .x
                .is_nan()
        );
    }
}
