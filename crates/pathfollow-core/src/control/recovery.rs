//! The opt-in recovery mode outside the valid domain: its parameters, its causes and its law
//! (head for a carrot point ahead on the path).

use crate::error::DomainLimit;
use crate::frenet::{self, Axes, Slip};
use crate::{Vector3, math};

/// The opt-in recovery mode: what the controller does outside the valid domain.
///
/// Law: aim the velocity at the **carrot point** `S(min(s + carrot_distance, length))` on the
/// path ahead of the closest point. The target axis is the one whose velocity points at the
/// carrot with the current slip (wind frame of zero roll about the path's binormal); the axis
/// turns towards it about `n x n_target` at `min(max_turn_rate, angle / dt)`, so it never
/// overshoots within a period and never exceeds the turn-rate limit. Heading at a point of the
/// path ahead reduces the heading errors, moves the robot off the centre of curvature and makes
/// `sdot` positive, which is the way back into the domain. The law is resumed once every domain
/// quantity is above its margin plus `reentry` (hysteresis, so the two laws do not chatter at the
/// boundary; the slip margin, which recovery does not steer, has no hysteresis). Beyond the end of the path there is nothing to recover to: the step still returns
/// [`Error::BeyondPathEnd`](crate::Error::BeyondPathEnd); before the start it recovers towards the start.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Recovery {
    /// Arc length (m, `> 0`) of the carrot point ahead of the closest point.
    pub carrot_distance: f64,
    /// Hysteresis (dimensionless, `>= 0`) added to every dimensionless margin to leave recovery.
    pub reentry: f64,
}

impl Default for Recovery {
    /// 5 mm ahead (the convergence length of the paper's gains), re-entry hysteresis 0.05.
    fn default() -> Self {
        Self {
            carrot_distance: 5e-3,
            reentry: 0.05,
        }
    }
}

/// Why the controller is recovering.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum RecoveryCause {
    /// A domain quantity is at or below its margin.
    Domain(DomainLimit),
    /// The robot is behind the start of the path.
    BeforeStart,
}

/// The zero-roll frame of a unit axis `n` about a reference direction (the path's binormal):
/// `y = normalize(reference x n)`, `z = n x y`; any perpendicular when they are parallel.
pub(super) fn zero_roll_axes(reference: &Vector3, n: &Vector3) -> Axes {
    let y = reference.cross(n);
    let norm = math::norm(&y);
    let y = if norm > 1e-9 {
        y / norm
    } else {
        math::orthogonal_unit(n)
    };
    Axes {
        x: *n,
        y,
        z: n.cross(&y),
    }
}

/// The body axis whose velocity direction is the unit `heading` with the given slip: the body
/// frame (Eq. (1)) on the wind frame of zero roll about `reference`.
pub(super) fn axis_for_velocity(reference: &Vector3, heading: &Vector3, slip: &Slip) -> Vector3 {
    let wind = zero_roll_axes(reference, heading);
    let target = frenet::body_axes(&wind, slip.alpha, slip.beta).x;
    let norm = math::norm(&target);
    if norm > 0.5 && norm.is_finite() {
        target / norm
    } else {
        *heading
    }
}
