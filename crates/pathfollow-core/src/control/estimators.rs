//! The speed and slip estimators: a fading-memory filter of the path-frame coordinates and of
//! the slip angles (see [`Controller`]).

use core::ops::{Add, Mul, Sub};

use crate::chained;
use crate::frenet::{self, Slip};
use crate::path::{FrenetFrame, Path};
use crate::{Vector3, math};

use super::{Controller, Pose, SlipSource, SpeedSource};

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
    decay: (f64, f64),
}

impl<T> FadingMemory<T>
where
    T: Copy + Add<Output = T> + Sub<Output = T> + Mul<f64, Output = T>,
{
    /// A filter at `value` moving at `rate` (per s).
    fn new(value: T, rate: T) -> Self {
        Self {
            value,
            rate,
            decay: (0.0, 1.0),
        }
    }

    fn update(&mut self, measurement: T, dt: f64, time_constant: f64) {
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

impl<P: Path> Controller<P> {
    /// The speed and slip estimates from a pose whose closest point is interior (`dt`: time
    /// (s) since the last update): the fading-memory filters, then the slip observer (which
    /// uses the speed estimate).
    pub(super) fn update_estimates(&mut self, pose: &Pose, frame: &FrenetFrame, dt: Option<f64>) {
        self.update_filters(pose, frame, dt);
        if let SlipSource::Observer(observer) = self.settings.slip {
            self.update_observer(&observer, pose, frame, dt);
        }
    }

    fn update_filters(&mut self, pose: &Pose, frame: &FrenetFrame, dt: Option<f64>) {
        let speed_filter = match self.settings.speed {
            SpeedSource::Known(_) => None,
            SpeedSource::Estimated { time_constant, .. } => Some(time_constant),
        };
        let slip_filter = match self.settings.slip {
            SlipSource::Fixed(_) | SlipSource::Observer(_) => None,
            SlipSource::Estimated {
                time_constant,
                estimate_rates,
                ..
            } => Some((time_constant, estimate_rates)),
        };
        if speed_filter.is_none() && slip_filter.is_none() {
            return;
        }
        let offset = pose.position - frame.position;
        let coordinates = Vector3::new(
            frame.arc_length,
            offset.dot(&frame.normal),
            offset.dot(&frame.binormal),
        );
        let (c, tau) = (frame.curvature, frame.torsion);
        let memory = speed_filter.or(slip_filter.map(|(t, _)| t)).unwrap_or(1.0);
        // Velocity (m/s, world) from the filtered path-frame coordinates, Eq. (8.a-c) inverted.
        let tracked = match (dt, self.state.tracker.as_mut()) {
            (Some(dt), Some(tracker)) => {
                tracker.update(coordinates, dt, memory);
                let (value, rate) = (tracker.value, tracker.rate);
                let along = (1.0 - c * value.y) * rate.x;
                let normal = rate.y - tau * value.z * rate.x;
                let binormal = rate.z + tau * value.y * rate.x;
                Some(frame.tangent * along + frame.normal * normal + frame.binormal * binormal)
            }
            _ => None,
        };
        let velocity = pose.velocity.or(tracked);
        if self.state.tracker.is_none() {
            // Start the filter from the best guess of the velocity: measured, else the current
            // speed along the axis.
            let guess = velocity.unwrap_or(pose.axis * self.state.speed);
            let e = 1.0 - c * coordinates.y;
            let s_dot = if e > 0.0 {
                guess.dot(&frame.tangent) / e
            } else {
                0.0
            };
            self.state.tracker = Some(FadingMemory::new(
                coordinates,
                Vector3::new(
                    s_dot,
                    guess.dot(&frame.normal) + tau * coordinates.z * s_dot,
                    guess.dot(&frame.binormal) - tau * coordinates.y * s_dot,
                ),
            ));
        }
        let Some(velocity) = velocity else {
            return;
        };
        let speed = math::norm(&velocity);
        if speed_filter.is_some() && speed.is_finite() {
            self.state.speed = speed;
        }
        if let Some((time_constant, estimate_rates)) = slip_filter {
            if !(speed > 0.0) || !speed.is_finite() {
                return;
            }
            let (alpha, beta) =
                frenet::slip_from_axis_and_velocity(frame, &pose.axis, &(velocity / speed));
            let measured = Vector2::new(alpha, beta);
            let filter = self.state.slip_filter.get_or_insert(FadingMemory::new(
                Vector2::new(self.state.slip.alpha, self.state.slip.beta),
                Vector2::new(self.state.slip.alpha_dot, self.state.slip.beta_dot),
            ));
            match dt {
                Some(dt) => filter.update(measured, dt, time_constant),
                None => filter.value = measured,
            }
            let (value, rate) = (filter.value, filter.rate);
            if value.iter().all(|x| x.is_finite()) && rate.iter().all(|x| x.is_finite()) {
                // From positions alone the velocity estimate lags the axis, so the apparent slip
                // rate contains the controller's own turn; fed forward it is a positive feedback
                // (the loop oscillates in simulation). Rates are used only with a measured velocity.
                let use_rates = estimate_rates && pose.velocity.is_some();
                self.state.slip = Slip {
                    alpha: value.x,
                    beta: value.y,
                    alpha_dot: if use_rates { rate.x } else { 0.0 },
                    beta_dot: if use_rates { rate.y } else { 0.0 },
                };
                self.state.slip_trig = self.state.slip_anchors.trig(&self.state.slip);
            }
        }
    }
}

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
    anchors: [(f64, f64, f64); 2],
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
    fn near(anchor: &mut (f64, f64, f64), angle: f64) -> (f64, f64) {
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
