//! The controller's slip observer: one frame of the observer of `control::observer` (its
//! equations are documented there) and the Jacobian of the predicted offset rates.

use super::Controller;
use crate::control::estimators::Vector2;
use crate::control::observer::{
    JACOBIAN_STEP, MAX_BANDWIDTH_STEP, MIN_NORMALISED_DETERMINANT, ObserverState, clamped,
    offsets_and_rates, trig_of,
};
use crate::control::{OBSERVER_MAX_ANGLE, Pose, SlipObserver};
use crate::frenet::Slip;
use crate::math;
use crate::path::{FrenetFrame, Path};
use nalgebra::Matrix2;

impl<P: Path> Controller<P> {
    /// One frame of the slip observer (see the module documentation); `dt` (s) since the last
    /// update, `None` at the first. Sets the law's slip to the estimate.
    pub(in crate::control) fn update_observer(
        &mut self,
        settings: &SlipObserver,
        pose: &Pose,
        frame: &FrenetFrame,
        dt: Option<f64>,
    ) {
        let speed = self.state.speed;
        let previous = self.state.observer;
        let prior = self.state.slip_prior;
        let (prior_angles, prior_rates) = prior.map_or(Default::default(), |p| {
            (
                Vector2::new(p.alpha, p.beta),
                Vector2::new(p.alpha_dot, p.beta_dot),
            )
        });
        // The rates the law is fed: the estimate's, plus the prior's.
        let fed = |rates: Vector2| match prior {
            Some(_) => rates + prior_rates,
            None => rates,
        };
        let (mut angles, rates) = match &previous {
            Some(state) => (state.angles, state.rates),
            None => (
                Vector2::new(settings.initial.alpha, settings.initial.beta),
                Vector2::new(settings.initial.alpha_dot, settings.initial.beta_dot),
            ),
        };
        // With a prior, the estimate follows its change since the last frame: from zero at the
        // first frame (`initial` is then the difference the estimate starts from), none when
        // the prior first comes after an estimate without one. Without a prior the estimate is
        // kept bit for bit.
        if prior.is_some() {
            let since = match &previous {
                None => Vector2::zeros(),
                Some(state) => state.prior.unwrap_or(prior_angles),
            };
            angles = clamped(angles + (prior_angles - since));
        }
        let Some((measured, offset_rates)) =
            offsets_and_rates(frame, &pose.position, &pose.axis, trig_of(&angles), speed)
        else {
            return;
        };
        let w = settings.bandwidth;
        let (state, dt) = match (previous, dt) {
            (Some(state), Some(dt)) if dt > 0.0 && w * dt <= MAX_BANDWIDTH_STEP => (state, dt),
            _ => {
                // First frame, or too long since the last: restart the offsets from the
                // measurement, keep the slip estimate.
                self.state.observer = Some(ObserverState {
                    offsets: measured,
                    angles,
                    rates,
                    offset_rates,
                    prior: prior.map(|_| prior_angles),
                });
                self.set_observed_slip(&angles, &fed(rates), settings.estimate_rates);
                return;
            }
        };
        let predicted = state.offsets + (state.offset_rates + offset_rates) * (0.5 * dt);
        let innovation = measured - predicted;
        let (l1, l2, l3) = (3.0 * w, 3.0 * w * w, w * w * w);
        let jacobian = self.slip_jacobian(pose, frame, &angles, &offset_rates, speed);
        let mut next_angles = angles + rates * dt;
        let mut next_rates = rates;
        if let Some(inverse) = jacobian.and_then(|j| j.try_inverse()) {
            let correction = inverse * innovation;
            next_angles += correction * (l2 * dt);
            next_rates += correction * (l3 * dt);
        }
        // Keep the estimate where the law is defined; a clamped angle stops its rate (no
        // wind-up against the bound).
        for k in 0..2 {
            if math::abs(next_angles[k]) > OBSERVER_MAX_ANGLE {
                next_angles[k] = next_angles[k].clamp(-OBSERVER_MAX_ANGLE, OBSERVER_MAX_ANGLE);
                next_rates[k] = 0.0;
            }
        }
        if !next_angles
            .iter()
            .chain(next_rates.iter())
            .all(|x| x.is_finite())
        {
            return;
        }
        // The rates at this frame with the corrected estimate, to first order.
        let next_offset_rates = match jacobian {
            Some(j) => offset_rates + j * (next_angles - angles),
            None => offset_rates,
        };
        self.state.observer = Some(ObserverState {
            offsets: predicted + innovation * (l1 * dt),
            angles: next_angles,
            rates: next_rates,
            offset_rates: next_offset_rates,
            prior: prior.map(|_| prior_angles),
        });
        self.set_observed_slip(&next_angles, &fed(next_rates), settings.estimate_rates);
    }

    /// `d w / d sigma` (m/s/rad) at the estimate `angles` by forward differences; `None` where
    /// it is (near) singular or undefined.
    fn slip_jacobian(
        &self,
        pose: &Pose,
        frame: &FrenetFrame,
        angles: &Vector2,
        rates: &Vector2,
        speed: f64,
    ) -> Option<Matrix2<f64>> {
        let column = |k: usize| {
            let mut shifted = *angles;
            shifted[k] += JACOBIAN_STEP;
            offsets_and_rates(frame, &pose.position, &pose.axis, trig_of(&shifted), speed)
                .map(|(_, r)| (r - rates) / JACOBIAN_STEP)
        };
        let j = Matrix2::from_columns(&[column(0)?, column(1)?]);
        let determinant = j.determinant();
        (math::abs(determinant) > MIN_NORMALISED_DETERMINANT * speed * speed).then_some(j)
    }

    fn set_observed_slip(&mut self, angles: &Vector2, rates: &Vector2, feed_rates: bool) {
        let slip = Slip {
            alpha: angles.x,
            beta: angles.y,
            alpha_dot: if feed_rates { rates.x } else { 0.0 },
            beta_dot: if feed_rates { rates.y } else { 0.0 },
        };
        self.state.set_slip(slip);
    }
}
