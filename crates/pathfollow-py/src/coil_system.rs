//! The `CoilSystem` class's Rust side: the three Helmholtz pairs or a rig of N coils, and the
//! coil command's dict. Below `physics` (its methods) and `calibration` (which takes and gives
//! coil systems), so that neither imports the other's module for it.

use pathfollow_core::coils::{CoilRig, CoilSystem, RigModel};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::convert::array3;
use crate::errors::{IntoPyResult, input_error};

/// Three orthogonal Helmholtz coil pairs along world x, y, z with their drivers: field per
/// ampere from the geometry (closed form at the centre, Biot-Savart on circular loops off it),
/// currents and voltages of a field command with the drivers' limits. Per-pair keywords take a
/// float (all pairs) or three (x, y, z): `radius` (m; the two coils are a radius apart),
/// `turns` (per coil), `resistance` (ohm) and `inductance` (H) of the pair in series,
/// `max_current` (A) and `max_voltage` (V) of its driver. `centre` (m) is the workspace centre,
/// `quadrature_nodes` the Biot-Savart nodes per loop (0: the closed form). Defaults: the core's assumed coils
/// (`CoilSystem.default_parameters()`).
///
/// Or any rig of N coils (`CoilSystem.eight_coil()`, `CoilSystem.from_mpem(path)`): its 8 x N
/// actuation matrix of field and gradient per ampere at any point (`actuation_matrix`), the
/// field and gradient of N currents, and the currents of a desired field within each coil's
/// limit (`allocate`). The Helmholtz pairs' own methods (`parameters`, `command`,
/// `impedance`, ...) are for the three pairs only.
#[pyclass(frozen, eq, module = "pathfollow", name = "CoilSystem")]
#[derive(Clone, PartialEq)]
pub struct PyCoilSystem(pub CoilSystem, pub Option<RigModel>);

impl PyCoilSystem {
    /// The three Helmholtz pairs `system`.
    pub fn pairs(system: CoilSystem) -> Self {
        Self(system, None)
    }

    /// The three pairs, or an `InputError` naming `what` for a rig.
    pub fn helmholtz(&self, what: &str) -> PyResult<&CoilSystem> {
        match &self.1 {
            None => Ok(&self.0),
            Some(rig) => Err(input_error(
                "coil system",
                format!(
                    "{what} is for the three Helmholtz pairs; this CoilSystem is a rig of {} \
                     coils (use actuation_matrix, field, gradient or allocate)",
                    rig.channels().len()
                ),
            )),
        }
    }

    /// The N-coil model: the rig, or the pairs as one (each pair a channel of two windings).
    pub fn rig(&self) -> PyResult<RigModel> {
        match &self.1 {
            Some(rig) => Ok(rig.clone()),
            None => Ok(RigModel::Windings(CoilRig::helmholtz(&self.0).py()?)),
        }
    }
}

/// A coil command as a dict (see `CoilSystem.command`).
pub fn command_dict<'py>(
    py: Python<'py>,
    c: &pathfollow_core::coils::CoilCommand,
) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("currents", array3(py, &c.currents))?;
    d.set_item("voltages", array3(py, &c.voltages))?;
    d.set_item("field", array3(py, &c.field))?;
    d.set_item("scale", c.scale)?;
    d.set_item("current_saturated", c.saturation.current)?;
    d.set_item("voltage_saturated", c.saturation.voltage)?;
    Ok(d)
}
