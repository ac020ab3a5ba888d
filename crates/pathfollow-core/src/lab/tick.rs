//! One coil-loop tick's arithmetic, pure and allocation-free: the field command sampled at the
//! tick's time and turned into currents, for the three pairs or an N-coil rig.

use crate::coils::{
    ActuationMatrix, Allocation, Channel, CoilSystem, DriverLimits, GradientDemand, RigModel,
    allocation::allocate_valid,
};
use crate::field::FieldCommand;
use crate::swimmer::Matrix3;
use crate::{Error, Vector3};

/// A rig's field-per-ampere columns (T/A) and offset field (T) at `point` (m).
pub(super) fn rig_matrix(
    rig: &RigModel,
    point: &Vector3,
) -> Result<(ActuationMatrix, Vector3), Error> {
    let matrix = rig_field_matrix(rig, point)?;
    let offset = rig.offset(point)?;
    Ok((matrix, Vector3::new(offset[0], offset[1], offset[2])))
}

/// A rig's field-per-ampere columns (T/A) at `point` (m), without the gradient.
pub(super) fn rig_field_matrix(rig: &RigModel, point: &Vector3) -> Result<ActuationMatrix, Error> {
    match rig {
        RigModel::Windings(r) => r.field_matrix(point),
        RigModel::Multipole(m, _) => m.field_matrix(point),
    }
}

/// The inverse field-per-ampere matrix (A/T) of the coil model `coils` at `position` (m), the
/// centre's when that is singular or the position not finite: the coil loop's without a
/// fitted calibration ([`CoilLoop::command`](super::CoilLoop::command)).
pub fn coil_inverse(coils: &CoilSystem, position: &Vector3) -> Matrix3 {
    coils
        .field_per_ampere_matrix(position)
        .ok()
        .and_then(|m| m.try_inverse())
        .unwrap_or_else(|| {
            Matrix3::from_diagonal(&coils.centre_field_per_ampere().map(|k| 1.0 / k))
        })
}

/// One tick's work: the field `command` sampled at `time` (s), turned into currents with
/// `inverse` (A/T) after subtracting the field at zero current `offset` (T), within the
/// drivers' `limits` (the whole current vector scaled down when one is exceeded). Pure and
/// allocation-free; `benches/lab.rs` measures it.
pub fn tick_currents(
    command: &FieldCommand,
    inverse: &Matrix3,
    offset: &Vector3,
    limits: &DriverLimits,
    time: f64,
) -> crate::coils::CoilCommand {
    let field = command.sample(time);
    limits.command(&field, &(inverse * (field - offset)))
}

/// One tick's work on an N-coil rig: the field `command` sampled at `time` (s), less the
/// rig's field at zero current `offset` (T), allocated over `channels` with the rig's field
/// per ampere `matrix` (T/A) at the target ([`crate::coils::allocate`]: least power when
/// feasible, the field scaled down along its direction otherwise; free gradient, no power
/// limit). Pure and allocation-free.
pub fn tick_channels(
    command: &FieldCommand,
    matrix: &ActuationMatrix,
    offset: &Vector3,
    channels: &[Channel],
    time: f64,
) -> Allocation {
    let field = command.sample(time);
    allocate_valid(
        matrix,
        channels,
        &(field - offset),
        GradientDemand::Free,
        f64::INFINITY,
    )
}

/// Per-axis slew limit (A/s): the driver's voltage over the pair's inductance.
pub(super) fn slew_limits(coils: &CoilSystem) -> [f64; 3] {
    coils.pairs.map(|p| {
        if p.inductance > 0.0 {
            p.max_voltage / p.inductance
        } else {
            f64::INFINITY
        }
    })
}
