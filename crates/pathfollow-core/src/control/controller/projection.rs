//! The controller's projection and domain checks: the closest point warm-started from the last
//! one, the path's ends, and every margin of the valid domain ([`crate::control::Margins`],
//! the quantities of `control::domain`).

use super::Controller;
use crate::control::domain::Domain;
use crate::error::DomainLimit;
use crate::path::{Location, Path, Projection};
use crate::{Error, Vector3};

impl<P: Path> Controller<P> {
    /// The projection warm-started from the last closest point (global before the first pose).
    pub(in crate::control) fn project(&self, position: &Vector3) -> Result<Projection, Error> {
        match &self.state.closest {
            Some(previous) => self.path.project_from(position, previous),
            None => self.path.project(position, None),
        }
    }

    pub(in crate::control) fn check_ends(&self, projection: &Projection) -> Result<(), Error> {
        let length = self.path.length();
        match projection.location {
            Location::AfterEnd => Err(Error::BeyondPathEnd {
                arc_length: length,
                overshoot: projection.overshoot,
            }),
            Location::BeforeStart => Err(Error::BeyondPathEnd {
                arc_length: 0.0,
                overshoot: projection.overshoot,
            }),
            Location::Interior => {
                let usable = length - self.settings.margins.end;
                if self.settings.margins.end > 0.0 && projection.arc_length > usable {
                    Err(Error::BeyondPathEnd {
                        arc_length: usable,
                        overshoot: projection.arc_length - usable,
                    })
                } else {
                    Ok(())
                }
            }
        }
    }

    pub(in crate::control) fn check_margins(
        &self,
        d: &Domain,
        speed: f64,
        extra: f64,
    ) -> Result<(), Error> {
        let m = &self.settings.margins;
        let fail = |limit, value, margin| {
            Err(Error::OutsideDomain {
                limit,
                value,
                margin,
            })
        };
        if !(d.clearance > m.clearance + extra) {
            return fail(DomainLimit::Clearance, d.clearance, m.clearance + extra);
        }
        if !(d.cos_direction > m.cos_direction + extra) {
            return fail(
                DomainLimit::DirectionAngle,
                d.cos_direction,
                m.cos_direction + extra,
            );
        }
        if !(d.cos_inclination > m.cos_inclination + extra) {
            return fail(
                DomainLimit::InclinationAngle,
                d.cos_inclination,
                m.cos_inclination + extra,
            );
        }
        // No hysteresis on the slip: recovery does not steer it, so a slip between the margin
        // and margin + re-entry would otherwise keep the controller in recovery for ever.
        if !(d.cos_slip > m.cos_slip) {
            return fail(DomainLimit::SlipAngle, d.cos_slip, m.cos_slip);
        }
        // The axis itself must not pitch towards the binormal: at `n || B` the error state is
        // singular (`frenet::error_from_axis`), and beyond, the axis alone no longer tells the
        // heading. No hysteresis: at equilibrium this is `cos(alpha)`, which recovery cannot steer.
        if !(d.cos_axis_inclination > m.cos_inclination) {
            return fail(
                DomainLimit::InclinationAngle,
                d.cos_axis_inclination,
                m.cos_inclination,
            );
        }
        let ratio_margin = m.arc_length_rate + extra;
        if !(speed > 0.0) || !(d.rate_ratio > ratio_margin) {
            return fail(
                DomainLimit::ArcLengthRate,
                speed * d.rate_ratio,
                speed * ratio_margin,
            );
        }
        Ok(())
    }
}
