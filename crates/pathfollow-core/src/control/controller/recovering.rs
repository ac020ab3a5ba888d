//! The controller's recovery law outside the valid domain (`control::recovery`'s mode): head
//! for the carrot point ahead on the path.

use super::Controller;
use crate::control::recovery::{Recovery, RecoveryCause, axis_for_velocity, zero_roll_axes};
use crate::control::{Pose, Status, StepOutput};
use crate::frenet::{self, ErrorState};
use crate::path::{Path, Projection};
use crate::{Error, Vector3, math};

impl<P: Path> Controller<P> {
    pub(in crate::control) fn recover(
        &mut self,
        pose: &Pose,
        projection: &Projection,
        error: Option<ErrorState>,
        cause: RecoveryCause,
        recovery: Recovery,
        period: f64,
    ) -> Result<StepOutput, Error> {
        self.state.recovering = true;
        let frame = projection.frame;
        let slip = self.state.slip;
        let n = pose.axis;
        let length = self.path.length();
        let carrot_s = (projection.arc_length + recovery.carrot_distance).min(length);
        let carrot = self.path.frame(carrot_s)?;
        let to_carrot = carrot.position - pose.position;
        let distance = math::norm(&to_carrot);
        let heading = if distance > 1e-12 * (1.0 + math::norm(&pose.position)) {
            to_carrot / distance
        } else {
            carrot.tangent
        };
        let target = axis_for_velocity(&frame.binormal, &heading, &slip);
        let cross = n.cross(&target);
        let sine = math::norm(&cross);
        let angle = math::atan2(sine, n.dot(&target));
        let rotation_axis = if sine > 1e-12 {
            cross / sine
        } else if angle > 1.0 {
            math::orthogonal_unit(&n)
        } else {
            Vector3::zeros()
        };
        let rate = self.settings.max_turn_rate.min(angle / period);
        let omega = rotation_axis * rate;
        let desired_axis = math::rotate_by_vector(&n, &(omega * period));
        // Report the rates on the body axes: the zero-roll ones of the error state when it
        // exists, else the zero-roll frame of the axis itself about the path's binormal.
        let body = match &error {
            Some(q) => frenet::body_axes(
                &frenet::wind_axes(&frame, q.theta_de, q.theta_ie),
                slip.alpha,
                slip.beta,
            ),
            None => zero_roll_axes(&frame.binormal, &n),
        };
        self.finish(
            pose,
            &frame,
            error,
            None,
            (omega.dot(&body.y), omega.dot(&body.z)),
            omega,
            desired_axis,
            Status::Recovering(cause),
            period,
        )
    }
}
