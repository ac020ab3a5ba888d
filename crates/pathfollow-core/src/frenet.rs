//! The 3D error model's state and frames: from a pose and the path's frame at the closest point,
//! the error state `q = [s, d_y, theta_de, d_z, theta_ie]` (Eq. (2)), exactly, in 3D.
//!
//! Frames (`docs/equations.md`, sections 1-2):
//! - world `U`: right-handed, z up (gravity along -z);
//! - path `F = {T, N, B}` at the closest point `S(s)`;
//! - wind `W`: `x_W` along the velocity, `F_R_W = Rz(theta_de) Ry(theta_ie)` (Eq. (5), its
//!   `C theta_dd` being a misprint of `C theta_de`), which fixes `y_W = -S_de T + C_de N`, the
//!   frame with **zero roll relative to F** (`y_W` parallel to `B x x_W`);
//! - body `B_r`: `x_B` is the robot's axis `n`, `B_R_W = Ry(-alpha) Rz(beta)` (Eq. (1)), with
//!   `alpha` the attack angle and `beta` the sideslip angle. In wind coordinates
//!   `n = [Ca Cb, -Ca Sb, -Sa]`: a positive `alpha` tilts the axis towards `-z_W`, a positive
//!   `beta` towards `-y_W`. Where `z_W` points up (`B` up, e.g. a [`crate::path::Line`] or a
//!   right-handed helix about world +z) a positive `alpha` points the axis *below* the velocity,
//!   so a swimmer that sinks relative to where it points has a **negative** `alpha`; a positive
//!   `beta` points the axis to the right of the velocity when `N` points left.
//!
//! The paper's additive forms `theta_de = theta_d - beta - theta_dc` of Eq. (2) hold only in
//! planar cases (and its sign of beta is misprinted); this module uses the exact rotations.

use crate::path::FrenetFrame;
use crate::{Error, Vector3, math};

/// The error state `q` of Eq. (2).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ErrorState {
    /// Arc length `s` (m) of the closest point `S`.
    pub s: f64,
    /// Offset `d_y` (m) of the robot from `S` along the normal `N`.
    pub d_y: f64,
    /// Direction-angle error `theta_de` (rad): rotation of `x_W` about `B`.
    pub theta_de: f64,
    /// Offset `d_z` (m) of the robot from `S` along the binormal `B`.
    pub d_z: f64,
    /// Inclination-angle error `theta_ie` (rad): a positive value tilts `x_W` towards `-B`.
    pub theta_ie: f64,
}

/// Attack and sideslip angles between the robot's axis and its velocity, with their rates.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Slip {
    /// Attack angle `alpha` (rad).
    pub alpha: f64,
    /// Sideslip angle `beta` (rad).
    pub beta: f64,
    /// `d alpha / dt` (rad/s).
    pub alpha_dot: f64,
    /// `d beta / dt` (rad/s).
    pub beta_dot: f64,
}

impl Slip {
    /// Constant angles (rates zero), as the paper assumes in its experiments.
    pub fn constant(alpha: f64, beta: f64) -> Self {
        Self {
            alpha,
            beta,
            alpha_dot: 0.0,
            beta_dot: 0.0,
        }
    }
}

/// An orthonormal frame given by its three axes in world coordinates.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Axes {
    /// First axis.
    pub x: Vector3,
    /// Second axis.
    pub y: Vector3,
    /// Third axis, `x cross y`.
    pub z: Vector3,
}

/// The wind frame `W` in world coordinates, from Eq. (5) and the zero-roll convention.
pub fn wind_axes(frame: &FrenetFrame, theta_de: f64, theta_ie: f64) -> Axes {
    let (sde, cde) = math::sin_cos(theta_de);
    let (sie, cie) = math::sin_cos(theta_ie);
    wind_axes_sc(frame, sde, cde, sie, cie)
}

/// [`wind_axes`] from the sines and cosines of `theta_de`, `theta_ie`.
#[inline]
pub(crate) fn wind_axes_sc(frame: &FrenetFrame, sde: f64, cde: f64, sie: f64, cie: f64) -> Axes {
    let (t, n, b) = (frame.tangent, frame.normal, frame.binormal);
    Axes {
        x: t * (cde * cie) + n * (sde * cie) - b * sie,
        y: n * cde - t * sde,
        z: t * (cde * sie) + n * (sde * sie) + b * cie,
    }
}

/// The body frame `B_r` in world coordinates from the wind frame and the slip angles (Eq. (1)):
/// the rows of `B_R_W` expressed through the wind axes.
pub fn body_axes(wind: &Axes, alpha: f64, beta: f64) -> Axes {
    let (sa, ca) = math::sin_cos(alpha);
    let (sb, cb) = math::sin_cos(beta);
    body_axes_sc(wind, sa, ca, sb, cb)
}

/// [`body_axes`] from the sines and cosines of `alpha`, `beta`.
pub(crate) fn body_axes_sc(wind: &Axes, sa: f64, ca: f64, sb: f64, cb: f64) -> Axes {
    Axes {
        x: wind.x * (ca * cb) - wind.y * (ca * sb) - wind.z * sa,
        y: body_y_sc(wind, sb, cb),
        z: wind.x * (sa * cb) - wind.y * (sa * sb) + wind.z * ca,
    }
}

/// The body's `y_B` alone (it does not depend on `alpha`), for the zero-roll update.
#[inline]
pub(crate) fn body_y_sc(wind: &Axes, sb: f64, cb: f64) -> Vector3 {
    wind.x * sb + wind.y * cb
}

fn offsets(frame: &FrenetFrame, position: &Vector3) -> (f64, f64) {
    let offset = position - frame.position;
    (offset.dot(&frame.normal), offset.dot(&frame.binormal))
}

/// Error state from the robot's position (m) and the unit direction of its velocity `x_W`.
pub fn error_from_velocity(
    frame: &FrenetFrame,
    position: &Vector3,
    velocity_direction: &Vector3,
) -> ErrorState {
    let (d_y, d_z) = offsets(frame, position);
    let x = velocity_direction;
    ErrorState {
        s: frame.arc_length,
        d_y,
        theta_de: math::atan2(x.dot(&frame.normal), x.dot(&frame.tangent)),
        d_z,
        theta_ie: -math::asin(x.dot(&frame.binormal)),
    }
}

/// Error state from the robot's position (m) and unit axis `n`, given the attack and sideslip
/// angles (rad): solves `n = Rz(theta_de) Ry(theta_ie) [Ca Cb, -Ca Sb, -Sa]` in `F`
/// coordinates, on the branch where the axis points forward (`n` has a non-negative component
/// along `x_W`'s horizontal part in `F`).
///
/// Fails with [`Error::OutsideDomain`] when no wind frame fits (`|n . B|` larger than the
/// slip angles allow).
///
/// The axis alone fixes the state only up to this choice of branch: the result is the true state
/// whenever the axis's projection on the path's `(T, N)` plane is non-zero and within 90 deg of
/// the velocity's (the axis has not pitched over the binormal), which holds for any attack
/// angle as long as the robot swims roughly along its axis. Where the axis is parallel to `B` the
/// two branches meet and `theta_de` is undefined (it is returned as the branch limit); with slip
/// that point lies at `|theta_ie| = pi/2 - |alpha|`, inside the domain of the law, so the
/// controller keeps a margin on `|n x B|` (`control::Margins`). Beyond it, a pose whose
/// axis has pitched over is read on the other branch.
pub fn error_from_axis(
    frame: &FrenetFrame,
    position: &Vector3,
    axis: &Vector3,
    alpha: f64,
    beta: f64,
) -> Result<ErrorState, Error> {
    let (sa, ca) = math::sin_cos(alpha);
    let (sb, cb) = math::sin_cos(beta);
    Ok(error_and_trig_from_axis(frame, position, axis, (sa, ca, sb, cb))?.0)
}

/// Sines and cosines of the error state's angles: `(sin theta_de, cos theta_de, sin theta_ie,
/// cos theta_ie)`.
pub(crate) type AngleTrig = (f64, f64, f64, f64);

/// [`error_from_axis`] from the slip's `(sin alpha, cos alpha, sin beta, cos beta)`, also
/// returning the sines and cosines of the angles, obtained by the angle-difference identities
/// (no further trigonometric calls: this runs in every control step).
#[inline(always)]
pub(crate) fn error_and_trig_from_axis(
    frame: &FrenetFrame,
    position: &Vector3,
    axis: &Vector3,
    (sa, ca, sb, cb): (f64, f64, f64, f64),
) -> Result<(ErrorState, AngleTrig), Error> {
    let (d_y, d_z) = offsets(frame, position);
    let (w1, w2, w3) = (ca * cb, -ca * sb, -sa);
    let (nx, ny, nz) = (
        axis.dot(&frame.tangent),
        axis.dot(&frame.normal),
        axis.dot(&frame.binormal),
    );
    // Third row: w3 cos(ie) - w1 sin(ie) = rho cos(ie + phi) = n . B, with
    // phi = atan2(w1, w3); the forward branch is ie = acos(n . B / rho) - phi.
    // Sines and cosines (`|w| <= 1`): no overflow, so the plain root (not `hypot`, several
    // times dearer) is exact to rounding.
    let rho = math::sqrt(w1 * w1 + w3 * w3);
    let ratio = nz / rho;
    if !(ratio.abs() <= 1.0 + 1e-12) {
        return Err(Error::OutsideDomain {
            limit: crate::error::DomainLimit::InclinationAngle,
            value: ratio,
            margin: 1.0,
        });
    }
    let cos_a = ratio.clamp(-1.0, 1.0);
    let sin_a = math::sqrt(1.0 - cos_a * cos_a);
    let (cos_phi, sin_phi) = (w3 / rho, w1 / rho);
    let cie = cos_a * cos_phi + sin_a * sin_phi;
    let sie = sin_a * cos_phi - cos_a * sin_phi;
    let theta_ie = math::atan2(sie, cie);
    // theta_de = atan2(ny, nx) - atan2(w2, horizontal), as one angle difference.
    let horizontal = cie * w1 + sie * w3;
    let y = ny * horizontal - nx * w2;
    let x = nx * horizontal + ny * w2;
    let theta_de = math::atan2(y, x);
    // `|x|, |y| <= 2` (unit vectors against sines and cosines).
    let norm = math::sqrt(x * x + y * y);
    let (sde, cde) = if norm > 0.0 {
        (y / norm, x / norm)
    } else {
        (0.0, 1.0)
    };
    Ok((
        ErrorState {
            s: frame.arc_length,
            d_y,
            theta_de,
            d_z,
            theta_ie,
        },
        (sde, cde, sie, cie),
    ))
}

/// The attack and sideslip angles (rad) between a unit axis `n` and a unit velocity direction,
/// with the wind frame's roll fixed by the path frame (zero roll relative to `F`).
pub fn slip_from_axis_and_velocity(
    frame: &FrenetFrame,
    axis: &Vector3,
    velocity_direction: &Vector3,
) -> (f64, f64) {
    let x = velocity_direction;
    let q = error_from_velocity(frame, &frame.position, x);
    let wind = wind_axes(frame, q.theta_de, q.theta_ie);
    let alpha = -math::asin(axis.dot(&wind.z));
    let beta = math::atan2(-axis.dot(&wind.y), axis.dot(&wind.x));
    (alpha, beta)
}

/// Wraps an angle (rad) into `(-pi, pi]`.
pub fn wrap_angle(angle: f64) -> f64 {
    use core::f64::consts::{PI, TAU};
    let wrapped = angle - TAU * math::floor((angle + PI) / TAU);
    if wrapped <= -PI {
        wrapped + TAU
    } else {
        wrapped
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The identities of `error_and_trig_from_axis` against the angles themselves, and the
    /// error state against its definition (the axis rebuilt from Eqs. (1), (5)).
    #[test]
    fn angle_identities_and_inverse() {
        let frame = FrenetFrame {
            arc_length: 0.3,
            position: Vector3::new(0.1, -0.2, 0.05),
            tangent: Vector3::new(0.6, 0.8, 0.0),
            normal: Vector3::new(-0.8, 0.6, 0.0),
            binormal: Vector3::z(),
            curvature: 50.0,
            torsion: 10.0,
            dcurvature_ds: 0.0,
            dtorsion_ds: 0.0,
        };
        for (de, ie, alpha, beta) in [
            (0.3, -0.2, 0.4, -0.1),
            (-1.2, 0.9, -0.5, 0.3),
            (2.5, -1.1, 0.2, 0.6),
            (0.0, 0.0, 0.0, 0.0),
        ] {
            let body = body_axes(&wind_axes(&frame, de, ie), alpha, beta);
            let position = frame.position + frame.normal * 1e-3 - frame.binormal * 2e-3;
            let (sa, ca) = math::sin_cos(alpha);
            let (sb, cb) = math::sin_cos(beta);
            let (q, (sde, cde, sie, cie)) =
                error_and_trig_from_axis(&frame, &position, &body.x, (sa, ca, sb, cb)).unwrap();
            assert!((q.theta_de - de).abs() < 1e-12 && (q.theta_ie - ie).abs() < 1e-12);
            assert!((q.d_y - 1e-3).abs() < 1e-15 && (q.d_z + 2e-3).abs() < 1e-15);
            let (s1, c1) = math::sin_cos(q.theta_de);
            let (s2, c2) = math::sin_cos(q.theta_ie);
            for (a, b) in [(sde, s1), (cde, c1), (sie, s2), (cie, c2)] {
                assert!((a - b).abs() < 1e-15, "{a} vs {b}");
            }
        }
    }
}
