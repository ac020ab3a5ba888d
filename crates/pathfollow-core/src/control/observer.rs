//! The slip observer (the paper's strategy (iii)): the attack and sideslip angles and their
//! rates, estimated from the measured offsets through the error kinematics Eq. (8.b-c).
//!
//! With the velocity direction `x_W` given by the measured axis turned by the estimated slip
//! `sigma^ = (alpha^, beta^)`, Eq. (8.b-c) predicts the offsets' rates
//! `w(sigma^) = (v Sde Cie + tau d_z sdot, -v Sie - tau d_y sdot)`. Their integral is compared
//! with the measured offsets `y = (d_y, d_z)` (which do not depend on the slip), and the
//! innovation `eps = y - y^` corrects, in continuous form,
//!
//! ```text
//! y^'     = w(sigma^) + l1 eps
//! sigma^' = rho^ + l2 J^-1 eps          J = d w / d sigma (2 x 2, m/s/rad)
//! rho^'   = l3 J^-1 eps
//! ```
//!
//! with `(l1, l2, l3) = (3 w_o, 3 w_o^2, w_o^3)`: to first order in the slip error the
//! innovation obeys `eps''' + l1 eps'' + l2 eps' + l3 eps = J sigma''`, a triple pole at
//! `-w_o`, with no steady error for a slip that changes linearly in time
//! (`docs/equations.md`, section 8, gives the argument and its limits). The discrete form
//! below runs once per camera frame: the prediction integrates `w` by the trapezoid rule
//! between the last two frames, then the corrections are applied over the frame's `dt`.
//!
//! With a prior `p` ([`Controller::set_slip_prior`], a model's slip along the path) the
//! estimate is `sigma^ = p + delta^`: between frames it moves with the prior's change, the
//! correction and the rate state `rho^` are the difference's, and the law is fed
//! `p' + rho^`. The estimation error is the same as without the prior, driven by `delta''`
//! instead of `sigma''`: small where the model gets the slip's changes right.

use crate::Vector3;
use crate::frenet::{self, Slip};
use crate::path::FrenetFrame;

use super::OBSERVER_MAX_ANGLE;
use super::estimators::{Vector2, sines_and_cosines};

/// Largest `w_o dt` at which the discrete observer corrects the slip: beyond it (a dropped
/// frame, a long pause) the Euler form of the corrections loses its margin, and the step only
/// restarts the offsets from the measurement.
pub(super) const MAX_BANDWIDTH_STEP: f64 = 0.5;

/// Finite-difference step (rad) of the Jacobian `d w / d sigma`: its truncation error is
/// ~1e-5 relative, its rounding error ~1e-11 relative (`w` ~ 1e-3 m/s computed to 1e-19).
pub(super) const JACOBIAN_STEP: f64 = 1e-5;

/// Smallest `|det J| / v^2` accepted: `J / v` is close to a rotation (determinant of
/// magnitude `~cos(alpha)`) wherever the law is defined, and far smaller values mean the axis
/// is near the law's singularities (the slip's effect on the velocity is then unobservable).
pub(super) const MIN_NORMALISED_DETERMINANT: f64 = 1e-3;

/// The observer's state (`Copy`): the predicted offsets, the slip estimate and its rate, and
/// the offsets' rates at the last frame (for the trapezoid rule).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct ObserverState {
    /// Predicted `(d_y, d_z)` (m).
    pub(super) offsets: Vector2,
    /// Estimated `(alpha, beta)` (rad).
    pub(super) angles: Vector2,
    /// Estimated `(alpha_dot, beta_dot)` (rad/s).
    pub(super) rates: Vector2,
    /// Offsets' rates (m/s) of Eq. (8.b-c) at the last frame, with the estimate after it.
    pub(super) offset_rates: Vector2,
    /// The prior's `(alpha, beta)` (rad) at the last frame, if it had one.
    pub(super) prior: Option<Vector2>,
}

/// The measured offsets `(d_y, d_z)` (m) and their rates by Eq. (8.b-c) (m/s) for a pose whose
/// velocity direction is its axis turned by the slip of sines and cosines `trig`, at speed
/// `speed` (m/s); `None` where the wind frame or `sdot` is undefined.
pub(super) fn offsets_and_rates(
    frame: &FrenetFrame,
    position: &Vector3,
    axis: &Vector3,
    trig: (f64, f64, f64, f64),
    speed: f64,
) -> Option<(Vector2, Vector2)> {
    let (q, (sde, cde, sie, cie)) =
        frenet::error_and_trig_from_axis(frame, position, axis, trig).ok()?;
    let e = 1.0 - frame.curvature * q.d_y;
    if !(e > 0.0) {
        return None;
    }
    let sdot = speed * cde * cie / e;
    let rates = Vector2::new(
        speed * sde * cie + frame.torsion * q.d_z * sdot,
        -speed * sie - frame.torsion * q.d_y * sdot,
    );
    let offsets = Vector2::new(q.d_y, q.d_z);
    (offsets.iter().chain(rates.iter()).all(|x| x.is_finite())).then_some((offsets, rates))
}

/// `angles` with each within the observer's bound [`OBSERVER_MAX_ANGLE`].
pub(super) fn clamped(angles: Vector2) -> Vector2 {
    angles.map(|a| a.clamp(-OBSERVER_MAX_ANGLE, OBSERVER_MAX_ANGLE))
}

pub(super) fn trig_of(angles: &Vector2) -> (f64, f64, f64, f64) {
    sines_and_cosines(&Slip::constant(angles.x, angles.y))
}
