//! The speed and slip estimators: a fading-memory filter of the path-frame coordinates and of
//! the slip angles (see [`Controller`]).

use core::ops::{Add, Mul, Sub};

use crate::chained;
use crate::frenet::Slip;
use crate::math;

/// Fading-memory (critically damped g-h) filter of a value and its rate: with
/// `theta = exp(-dt / T)`, `g = 1 - theta^2`, `h = (1 - theta)^2`, the prediction
/// `value + rate dt` is corrected by `g` times the residual and the rate by `h / dt` times it
/// (Morrison's fading-memory polynomial filter of degree 1, as presented by Brookner, *Tracking
/// and Kalman filtering made easy*, ch. 1). It has no steady-state lag on a value that changes
/// linearly in time, and a memory of about `T`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct FadingMemory<T> {
    pub(super) value: T,
    pub(super) rate: T,
    /// The last `(dt / T, theta)`: a camera's period repeats, and so does the `exp` (bit for
    /// bit the value it would compute). Starts at `(0, 1)`, itself exact.
    pub(super) decay: (f64, f64),
}

impl<T> FadingMemory<T>
where
    T: Copy + Add<Output = T> + Sub<Output = T> + Mul<f64, Output = T>,
{
    /// A filter at `value` moving at `rate` (per s).
    pub(super) fn new(value: T, rate: T) -> Self {
        Self {
            value,
            rate,
            decay: (0.0, 1.0),
        }
    }

    pub(super) fn update(&mut self, measurement: T, dt: f64, time_constant: f64) {
        let ratio = dt / time_constant;
        let theta = if ratio == self.decay.0 {
            self.decay.1
        } else {
            let theta = math::exp(-ratio);
            self.decay = (ratio, theta);
            theta
        };
        let g = 1.0 - theta * theta;
        let h = (1.0 - theta) * (1.0 - theta);
        let predicted = self.value + self.rate * dt;
        let residual = measurement - predicted;
        self.value = predicted + residual * g;
        self.rate = self.rate + residual * (h / dt);
    }
}

pub(super) type Vector2 = nalgebra::Vector2<f64>;

/// A feedforward or an estimator moves the slip angles a little at every step: their sines
/// and cosines then follow from the last exactly computed ones by [`math::sin_cos_offset`]
/// (`sin_cos` without its reduction and table lookup), and angles within `MAX_SIN_COS_OFFSET`
/// of zero (the usual sideslip) from its series about zero, which is exact to an ulp relative.
/// An angle farther than that from its anchor is computed by `sin_cos` and becomes the new
/// anchor, so errors never accumulate.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct SlipAnchors {
    /// `(angle, sin, cos)` for `alpha`, then `beta`; zero (exactly) before the first (no NaN
    /// sentinel: the controller's state compares equal to itself).
    pub(super) anchors: [(f64, f64, f64); 2],
}

impl Default for SlipAnchors {
    fn default() -> Self {
        Self {
            anchors: [(0.0, 0.0, 1.0); 2],
        }
    }
}

impl SlipAnchors {
    /// `(sin alpha, cos alpha, sin beta, cos beta)` of `slip`.
    pub(super) fn trig(&mut self, slip: &Slip) -> chained::SlipTrig {
        let (sa, ca) = Self::near(&mut self.anchors[0], slip.alpha);
        let (sb, cb) = Self::near(&mut self.anchors[1], slip.beta);
        (sa, ca, sb, cb)
    }

    #[inline]
    pub(super) fn near(anchor: &mut (f64, f64, f64), angle: f64) -> (f64, f64) {
        if math::abs(angle) <= math::MAX_SIN_COS_OFFSET {
            return math::sin_cos_offset(angle, (0.0, 1.0));
        }
        let delta = angle - anchor.0;
        if math::abs(delta) <= math::MAX_SIN_COS_OFFSET {
            return math::sin_cos_offset(delta, (anchor.1, anchor.2));
        }
        let (sine, cosine) = math::sin_cos(angle);
        *anchor = (angle, sine, cosine);
        (sine, cosine)
    }
}

pub(super) fn sines_and_cosines(slip: &Slip) -> chained::SlipTrig {
    let (sa, ca) = math::sin_cos(slip.alpha);
    let (sb, cb) = math::sin_cos(slip.beta);
    (sa, ca, sb, cb)
}
