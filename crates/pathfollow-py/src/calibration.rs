//! `CoilCalibration`: the core's least-squares coil model `B = G I + b0` from a gaussmeter
//! sweep. Conversions only.

use std::path::PathBuf;
use std::sync::Arc;

use numpy::PyArray2;
use pathfollow_core::coils::{CalibrationGrid, CoilCalibration};
use pathfollow_core::swimmer::Matrix3;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::coil_system::{PyCoilSystem, command_dict};
use crate::convert::{array3, points, vector3};
use crate::errors::IntoPyResult;

fn matrix<'py>(py: Python<'py>, m: &Matrix3) -> Bound<'py, PyArray2<f64>> {
    let rows: Vec<Vec<f64>> = (0..3)
        .map(|r| (0..3).map(|c| m[(r, c)]).collect())
        .collect();
    // Three rows of three: never ragged.
    PyArray2::from_vec2(py, &rows).unwrap_or_else(|_| PyArray2::zeros(py, [3, 3], false))
}

/// A coil calibration: the field at the measurement point `B = gain @ I + offset` (T; `gain`
/// in T/A, column k the field of pair k at 1 A, its off-diagonal entries the cross-coupling),
/// fitted by least squares with `CoilCalibration.fit(currents, fields)` from a gaussmeter sweep
/// (currents in A and fields in T, shape (N, 3) each, N >= 5, every pair varied
/// independently). `condition` is the sweep's condition number (a singular sweep raises
/// `DeviceError`), `residual_rms` (T, per axis) and the standard errors `gain_error`,
/// `offset_error` say how well it fits. `save(path)` / `CoilCalibration.load(path)` keep it in
/// a text file (format `pathfollow-coil-calibration 1`). Use it with
/// `CoilSystem.command(field, frequency, calibration=...)` and `pathfollow.lab.run`.
#[pyclass(frozen, eq, module = "pathfollow", name = "CoilCalibration")]
#[derive(Clone, Copy, PartialEq)]
pub struct PyCoilCalibration(pub CoilCalibration);

#[pymethods]
impl PyCoilCalibration {
    /// Fits the calibration to `currents` (A, (N, 3)) and `fields` (T, (N, 3)).
    #[staticmethod]
    fn fit(currents: &Bound<'_, PyAny>, fields: &Bound<'_, PyAny>) -> PyResult<Self> {
        let currents = points(currents, "currents")?;
        let fields = points(fields, "fields")?;
        CoilCalibration::fit(&currents, &fields).py().map(Self)
    }

    /// Reads a calibration file written by `save`.
    #[staticmethod]
    fn load(path: PathBuf) -> PyResult<Self> {
        CoilCalibration::load(path).py().map(Self)
    }

    /// Writes the calibration to a text file.
    fn save(&self, path: PathBuf) -> PyResult<()> {
        self.0.save(path).py()
    }

    /// Field per ampere `G` (T/A), shape (3, 3).
    #[getter]
    fn gain<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        matrix(py, &self.0.gain)
    }
    /// Field at zero current `b0` (T), shape (3,).
    #[getter]
    fn offset<'py>(&self, py: Python<'py>) -> Bound<'py, numpy::PyArray1<f64>> {
        array3(py, &self.0.offset)
    }
    /// Standard errors (T/A) of `gain`, shape (3, 3).
    #[getter]
    fn gain_error<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        matrix(py, &self.0.gain_error)
    }
    /// Standard errors (T) of `offset`, shape (3,).
    #[getter]
    fn offset_error<'py>(&self, py: Python<'py>) -> Bound<'py, numpy::PyArray1<f64>> {
        array3(py, &self.0.offset_error)
    }
    /// Residual RMS (T) per field axis, shape (3,).
    #[getter]
    fn residual_rms<'py>(&self, py: Python<'py>) -> Bound<'py, numpy::PyArray1<f64>> {
        array3(py, &self.0.residual_rms)
    }
    /// Largest residual magnitude (T).
    #[getter]
    fn residual_max(&self) -> f64 {
        self.0.residual_max
    }
    /// Condition number of the (column-equilibrated) sweep.
    #[getter]
    fn condition(&self) -> f64 {
        self.0.condition
    }
    /// Number of samples fitted.
    #[getter]
    fn samples(&self) -> usize {
        self.0.samples
    }

    /// The field (T) the model predicts for `currents` (A).
    fn field<'py>(
        &self,
        py: Python<'py>,
        currents: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, numpy::PyArray1<f64>>> {
        Ok(array3(py, &self.0.field(&vector3(currents, "currents")?)))
    }

    /// The currents for `field` (T) within `system`'s driver limits at `frequency` (Hz): as
    /// `CoilSystem.command(field, frequency, calibration=self)`.
    fn command<'py>(
        &self,
        py: Python<'py>,
        field: &Bound<'py, PyAny>,
        frequency: f64,
        system: &Bound<'py, PyCoilSystem>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let c = system
            .get()
            .helmholtz("a calibration's command")?
            .command_calibrated(&self.0, &vector3(field, "field")?, frequency)
            .py()?;
        command_dict(py, &c)
    }

    /// A few lines: gain with standard errors, cross-coupling, offset, residuals, condition.
    fn report(&self) -> String {
        self.0.report()
    }

    fn __repr__(&self) -> String {
        format!(
            "CoilCalibration(samples={}, condition={:.3}, residual_max={:.3e})",
            self.0.samples, self.0.condition, self.0.residual_max
        )
    }
}

/// `G` (T/A, (3, 3)) and `b0` (T, (3,)).
type GainAndOffset<'py> = (Bound<'py, PyArray2<f64>>, Bound<'py, numpy::PyArray1<f64>>);

/// A position-dependent coil calibration: a `CoilCalibration` fitted at every node of a
/// rectilinear grid of gaussmeter positions, `G(p)` and `b0(p)` interpolated trilinearly in
/// between (clamped to the grid's box outside it). `CoilCalibrationGrid.fit(positions,
/// currents, fields)` takes the samples (m, A, T; shape (N, 3) each) of a sweep at every node
/// of the grid (each node at least 5 samples varying every pair independently; a missing node
/// or a singular node sweep raises `DeviceError` naming the node). `save(path)` /
/// `CoilCalibrationGrid.load(path)` keep it in a text file (format
/// `pathfollow-coil-calibration-grid 1`). A coil driver whose `calibration` attribute is one
/// has `pathfollow.lab.run` compute its currents at the measured position with it.
#[pyclass(frozen, eq, module = "pathfollow", name = "CoilCalibrationGrid")]
#[derive(Clone, PartialEq)]
pub struct PyCoilCalibrationGrid(pub Arc<CalibrationGrid>);

#[pymethods]
impl PyCoilCalibrationGrid {
    /// Fits a calibration at every node of the grid the `positions` (m, (N, 3)) lie on, from
    /// `currents` (A, (N, 3)) and `fields` (T, (N, 3)).
    #[staticmethod]
    fn fit(
        positions: &Bound<'_, PyAny>,
        currents: &Bound<'_, PyAny>,
        fields: &Bound<'_, PyAny>,
    ) -> PyResult<Self> {
        let positions = points(positions, "positions")?;
        let currents = points(currents, "currents")?;
        let fields = points(fields, "fields")?;
        CalibrationGrid::fit(&positions, &currents, &fields)
            .py()
            .map(|g| Self(Arc::new(g)))
    }

    /// Reads a grid calibration file written by `save`.
    #[staticmethod]
    fn load(path: PathBuf) -> PyResult<Self> {
        CalibrationGrid::load(path).py().map(|g| Self(Arc::new(g)))
    }

    /// Writes the grid calibration to a text file.
    fn save(&self, path: PathBuf) -> PyResult<()> {
        self.0.save(path).py()
    }

    /// Node coordinates (m) along x, y and z.
    #[getter]
    fn axes(&self) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
        let [x, y, z] = self.0.axes.clone();
        (x, y, z)
    }

    /// The calibration at each node (x fastest).
    #[getter]
    fn nodes(&self) -> Vec<PyCoilCalibration> {
        self.0.nodes.iter().map(|&n| PyCoilCalibration(n)).collect()
    }

    /// The interpolated field per ampere `G(p)` (T/A, (3, 3)) and offset `b0(p)` (T, (3,)) at
    /// `position` (m).
    fn at<'py>(
        &self,
        py: Python<'py>,
        position: &Bound<'py, PyAny>,
    ) -> PyResult<GainAndOffset<'py>> {
        let (gain, offset) = self.0.at(&vector3(position, "position")?);
        Ok((matrix(py, &gain), array3(py, &offset)))
    }

    /// The field (T) the model predicts at `position` (m) for `currents` (A).
    fn field<'py>(
        &self,
        py: Python<'py>,
        position: &Bound<'py, PyAny>,
        currents: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, numpy::PyArray1<f64>>> {
        let position = vector3(position, "position")?;
        Ok(array3(
            py,
            &self.0.field(&position, &vector3(currents, "currents")?),
        ))
    }

    /// The currents for `field` (T) at `position` (m) within `system`'s driver limits at
    /// `frequency` (Hz): as `CoilSystem.command`, with this model.
    fn command<'py>(
        &self,
        py: Python<'py>,
        field: &Bound<'py, PyAny>,
        frequency: f64,
        system: &Bound<'py, PyCoilSystem>,
        position: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let c = system
            .get()
            .helmholtz("a calibration's command")?
            .command_calibrated_at(
                &self.0,
                &vector3(field, "field")?,
                frequency,
                &vector3(position, "position")?,
            )
            .py()?;
        command_dict(py, &c)
    }

    /// A few lines: the grid, the worst node, how much the gain varies.
    fn report(&self) -> String {
        self.0.report()
    }

    fn __repr__(&self) -> String {
        let [nx, ny, nz] = self.0.shape();
        format!("CoilCalibrationGrid({nx} x {ny} x {nz} nodes)")
    }
}
