//! The controller's speed and slip estimates: the fading-memory filters of `control::estimators`
//! applied to each pose, then the slip observer.

use super::Controller;
use crate::control::estimators::{FadingMemory, Vector2};
use crate::control::{Pose, SlipSource, SpeedSource};
use crate::frenet::{self, Slip};
use crate::path::{FrenetFrame, Path};
use crate::{Vector3, math};

impl<P: Path> Controller<P> {
    /// The speed and slip estimates from a pose whose closest point is interior (`dt`: time
    /// (s) since the last update): the fading-memory filters, then the slip observer (which
    /// uses the speed estimate).
    pub(in crate::control) fn update_estimates(
        &mut self,
        pose: &Pose,
        frame: &FrenetFrame,
        dt: Option<f64>,
    ) {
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
