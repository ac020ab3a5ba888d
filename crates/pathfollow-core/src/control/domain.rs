//! The valid domain: the quantities the margins bound ([`super::Margins`]) and the checks of
//! the path's ends and of every margin.

use crate::chained;
use crate::path::FrenetFrame;
use crate::{Vector3, math};

/// Domain quantities of a state, for the margin checks.
pub(super) struct Domain {
    pub(super) clearance: f64,
    pub(super) cos_direction: f64,
    pub(super) cos_inclination: f64,
    /// Norm of the axis's projection on the path's (T, N) plane (1 when `n . B = 0`).
    pub(super) cos_axis_inclination: f64,
    pub(super) cos_slip: f64,
    pub(super) rate_ratio: f64,
}

#[inline]
pub(super) fn domain(
    t: &chained::Trig,
    (_, ca, _, cb): chained::SlipTrig,
    axis: &Vector3,
    frame: &FrenetFrame,
) -> Domain {
    Domain {
        clearance: t.e,
        cos_direction: t.cde,
        cos_inclination: t.cie,
        // Unit vectors: the plain root cannot overflow.
        cos_axis_inclination: {
            let (along, normal) = (axis.dot(&frame.tangent), axis.dot(&frame.normal));
            math::sqrt(along * along + normal * normal)
        },
        // `cos(alpha) cos(beta)` with both cosines positive; a product of two negative ones
        // (both angles beyond pi/2) is outside the domain, not inside.
        cos_slip: (ca * cb).min(ca).min(cb),
        rate_ratio: t.cde * t.cie / t.e,
    }
}
