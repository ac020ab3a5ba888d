//! `Controller.step_many`: the core's batch loop over numpy columns, and its result `FieldBatch`.

use numpy::{PyArray1, PyArrayMethods};
use pathfollow_core::control::{Controller, Pose, Status, StepOutput};
use pathfollow_core::path::AnyPath;
use pathfollow_core::sim::STATUS_NAMES;
use pathfollow_core::{Error, Vector3};
use pyo3::prelude::*;
use pyo3::sync::PyOnceLock;
use pyo3::types::{PyDict, PySlice};

use crate::convert::{floats, points};
use crate::errors::{input_error, to_py};

/// The float columns of a batch, in the order of `docs/names.md` (and of `as_dict()`): `time`,
/// the scalars, then the (N, 3) vectors. They live in one buffer, allocated once at its final
/// length (`FLOATS_PER_ROW * N` numbers, see [`span`]), not one per column: with fourteen
/// smaller allocations glibc gave the pages back to the kernel after every call, and the next
/// call paid a page fault per 4 KiB written (~125 ns per pose at N = 20000, in the kernel,
/// unseen by callgrind); one large block is kept and reused from call to call.
const COLUMNS: [&str; 13] = [
    "time",
    "s",
    "d_y",
    "theta_de",
    "d_z",
    "theta_ie",
    "omega_y",
    "omega_z",
    "speed",
    "period",
    "vector",
    "desired_axis",
    "angular_velocity",
];
/// How many of [`COLUMNS`] hold one number per row (the others hold three).
const SCALAR_COLUMNS: usize = 10;
/// The numbers per row in all of [`COLUMNS`].
const FLOATS_PER_ROW: usize = SCALAR_COLUMNS + 3 * (COLUMNS.len() - SCALAR_COLUMNS);

/// Where column `k` of [`COLUMNS`] lies in the batch's buffer of `n` rows: its start and its
/// numbers per row (the columns one after the other, each contiguous).
fn span(k: usize, n: usize) -> (usize, usize) {
    match k.checked_sub(SCALAR_COLUMNS) {
        None => (k * n, 1),
        Some(v) => ((SCALAR_COLUMNS + 3 * v) * n, 3),
    }
}

/// The simulation's status codes (`STATUS_NAMES`, `docs/names.md`) of a step's result.
fn status_code(result: &Result<StepOutput, Error>) -> u8 {
    match result {
        Ok(out) => match out.status {
            Status::Tracking => 0,
            Status::TurnRateLimited => 1,
            Status::Recovering(_) => 2,
        },
        Err(Error::BeyondPathEnd { arc_length, .. }) if *arc_length > 0.0 => 3,
        Err(Error::BeyondPathEnd { .. }) => 4,
        Err(e) if e.kind() == pathfollow_core::error::ErrorKind::Domain => 5,
        Err(_) => 6,
    }
}

/// The output columns while the core's loop writes them, row by row in place (no per-element
/// length bookkeeping, no Python object touched): slices of the batch's buffers.
struct Rows<'a> {
    scalars: [&'a mut [f64]; SCALAR_COLUMNS - 1],
    vectors: [&'a mut [f64]; 3],
    codes: &'a mut [u8],
}

impl<'a> Rows<'a> {
    /// The columns of `floats` (`FLOATS_PER_ROW * n` numbers, laid out as [`span`] says;
    /// `time`, already written, is not one of them).
    fn new(floats: &'a mut [f64], codes: &'a mut [u8], n: usize) -> PyResult<Self> {
        let mut rest = floats;
        // The next column, of `width` numbers per row.
        let mut next = |width: usize| -> PyResult<&'a mut [f64]> {
            let (column, tail) = std::mem::take(&mut rest)
                .split_at_mut_checked(width * n)
                .ok_or_else(missing)?;
            rest = tail;
            Ok(column)
        };
        next(1)?; // `time`
        Ok(Self {
            scalars: each([(); SCALAR_COLUMNS - 1], |_| next(1))?,
            vectors: each([(); 3], |_| next(3))?,
            codes,
        })
    }

    /// Row `index` from a step's result (NaN numbers for a failed pose).
    fn write(&mut self, index: usize, result: &Result<StepOutput, Error>) {
        const NAN3: Vector3 = Vector3::new(f64::NAN, f64::NAN, f64::NAN);
        let nan = f64::NAN;
        let (scalars, vectors) = match result {
            Ok(out) => {
                let [s, d_y, theta_de, d_z, theta_ie] = match &out.error {
                    Some(q) => [q.s, q.d_y, q.theta_de, q.d_z, q.theta_ie],
                    None => [out.frame.arc_length, nan, nan, nan, nan],
                };
                (
                    [
                        s,
                        d_y,
                        theta_de,
                        d_z,
                        theta_ie,
                        out.omega_y,
                        out.omega_z,
                        out.speed,
                        out.period,
                    ],
                    [&out.field_vector, &out.desired_axis, &out.angular_velocity],
                )
            }
            Err(_) => ([nan; 9], [&NAN3; 3]),
        };
        if let Some(code) = self.codes.get_mut(index) {
            *code = status_code(result);
        }
        for (column, value) in self.scalars.iter_mut().zip(scalars) {
            if let Some(cell) = column.get_mut(index) {
                *cell = value;
            }
        }
        for (rows, v) in self.vectors.iter_mut().zip(vectors) {
            if let Some(row) = rows.get_mut(3 * index..3 * index + 3) {
                row.copy_from_slice(v.as_slice());
            }
        }
    }
}

/// A column beyond the batch's buffer (not expected: the buffer is sized by `FLOATS_PER_ROW`).
fn missing() -> PyErr {
    pyo3::exceptions::PyRuntimeError::new_err("a batch column is missing")
}

/// `f` on each of `values`, or its first error.
fn each<T, U, const K: usize>(
    values: [T; K],
    mut f: impl FnMut(T) -> PyResult<U>,
) -> PyResult<[U; K]> {
    let mut done = Vec::with_capacity(K);
    for value in values {
        done.push(f(value)?);
    }
    done.try_into().map_err(|_| missing())
}

/// `array` read-only (the numpy crate's borrow of the fresh array, consumed by clearing its
/// WRITEABLE flag); views taken from it afterwards are read-only too.
fn freeze<T: numpy::Element>(array: &Bound<'_, PyArray1<T>>) -> PyResult<()> {
    drop(array.try_readwrite()?.make_nonwriteable());
    Ok(())
}

/// The result of `Controller.step_many`: one row per pose, as read-only numpy columns (the
/// same arrays at every access), named as in `docs/names.md`: `time` (s), `s`, `d_y`,
/// `theta_de`, `d_z`, `theta_ie` (the error state, Eq. (2); m and rad), `omega_y`, `omega_z`
/// (applied body rates, rad/s), `vector` (the field at the pose time, T, (N, 3)),
/// `desired_axis` ((N, 3)), `angular_velocity` (rad/s, (N, 3)), `speed` (m/s), `period` (s),
/// `status` (the status name: `"tracking"`, `"turn_rate_limited"`, `"recovering"`, or with
/// `errors="record"` the failure: `"past_end"`, `"before_start"`, `"outside_domain"`,
/// `"failed"`; the row's numbers are then NaN) and `status_code` (its number). `as_dict()`
/// gives the flat columns of `Field.as_dict()`: `field_x`, `desired_axis_x`,
/// `angular_velocity_x`, ...
#[pyclass(frozen, module = "pathfollow", name = "FieldBatch")]
pub struct PyFieldBatch {
    /// The float columns, read-only, laid out as [`span`] says.
    floats: Py<PyArray1<f64>>,
    len: usize,
    /// The views of `floats` named [`COLUMNS`], each made at its first access (a view costs
    /// about as much as ten poses; most callers read a few columns), then the same array.
    columns: [PyOnceLock<Py<PyAny>>; COLUMNS.len()],
    status_code: Py<PyArray1<u8>>,
    /// The names of `status_code`, built at the first access (most callers read numbers only).
    status: PyOnceLock<Py<PyAny>>,
}

impl PyFieldBatch {
    /// Column `k` of [`COLUMNS`].
    fn column(&self, py: Python<'_>, k: usize) -> PyResult<Py<PyAny>> {
        let column = self.columns[k].get_or_try_init(py, || -> PyResult<_> {
            let (start, width) = span(k, self.len);
            let slice = PySlice::new(py, start as isize, (start + width * self.len) as isize, 1);
            let view = self.floats.bind(py).get_item(slice)?;
            Ok(match width {
                1 => view.unbind(),
                _ => view
                    .cast_into::<PyArray1<f64>>()?
                    .reshape([self.len, width])?
                    .into_any()
                    .unbind(),
            })
        })?;
        Ok(column.clone_ref(py))
    }

    fn status_names<'py>(&self, py: Python<'py>) -> PyResult<&Bound<'py, PyAny>> {
        /// `STATUS_NAMES` as a numpy array of str, made once per process.
        static NAMES: PyOnceLock<Py<PyAny>> = PyOnceLock::new();
        let names = self.status.get_or_try_init(py, || -> PyResult<_> {
            let names = NAMES.get_or_try_init(py, || -> PyResult<_> {
                let names = py
                    .import("numpy")?
                    .call_method1("array", (STATUS_NAMES.to_vec(), "U"))?;
                Ok(names.unbind())
            })?;
            // The names by numpy's indexing of the codes: no Python string per row.
            let status = names.bind(py).get_item(self.status_code.bind(py))?;
            status.getattr("flags")?.setattr("writeable", false)?;
            Ok(status.unbind())
        })?;
        Ok(names.bind(py))
    }
}

#[pymethods]
impl PyFieldBatch {
    fn __len__(&self) -> usize {
        self.len
    }
    /// Pose times (s), shape (N,).
    #[getter]
    fn time(&self, py: Python<'_>) -> PyResult<Py<PyAny>> {
        self.column(py, 0)
    }
    /// Arc length `s` (m) of the closest point, shape (N,).
    #[getter]
    fn s(&self, py: Python<'_>) -> PyResult<Py<PyAny>> {
        self.column(py, 1)
    }
    /// `d_y` (m), shape (N,).
    #[getter]
    fn d_y(&self, py: Python<'_>) -> PyResult<Py<PyAny>> {
        self.column(py, 2)
    }
    /// `theta_de` (rad), shape (N,).
    #[getter]
    fn theta_de(&self, py: Python<'_>) -> PyResult<Py<PyAny>> {
        self.column(py, 3)
    }
    /// `d_z` (m), shape (N,).
    #[getter]
    fn d_z(&self, py: Python<'_>) -> PyResult<Py<PyAny>> {
        self.column(py, 4)
    }
    /// `theta_ie` (rad), shape (N,).
    #[getter]
    fn theta_ie(&self, py: Python<'_>) -> PyResult<Py<PyAny>> {
        self.column(py, 5)
    }
    /// Applied `Omega_y` (rad/s), shape (N,).
    #[getter]
    fn omega_y(&self, py: Python<'_>) -> PyResult<Py<PyAny>> {
        self.column(py, 6)
    }
    /// Applied `Omega_z` (rad/s), shape (N,).
    #[getter]
    fn omega_z(&self, py: Python<'_>) -> PyResult<Py<PyAny>> {
        self.column(py, 7)
    }
    /// Speed `v` (m/s) used by the law, shape (N,).
    #[getter]
    fn speed(&self, py: Python<'_>) -> PyResult<Py<PyAny>> {
        self.column(py, 8)
    }
    /// Control period (s) used, shape (N,).
    #[getter]
    fn period(&self, py: Python<'_>) -> PyResult<Py<PyAny>> {
        self.column(py, 9)
    }
    /// The field `B` (T, world) at each pose time, shape (N, 3).
    #[getter]
    fn vector(&self, py: Python<'_>) -> PyResult<Py<PyAny>> {
        self.column(py, 10)
    }
    /// Desired axes `n*` (unit), shape (N, 3).
    #[getter]
    fn desired_axis(&self, py: Python<'_>) -> PyResult<Py<PyAny>> {
        self.column(py, 11)
    }
    /// World angular velocities (rad/s) applied to the axis, shape (N, 3).
    #[getter]
    fn angular_velocity(&self, py: Python<'_>) -> PyResult<Py<PyAny>> {
        self.column(py, 12)
    }
    /// Status names, a numpy array of str, shape (N,) (built at the first access, then the
    /// same array).
    #[getter]
    fn status(&self, py: Python<'_>) -> PyResult<Py<PyAny>> {
        Ok(self.status_names(py)?.clone().unbind())
    }
    /// Status codes (`docs/names.md`), uint8, shape (N,).
    #[getter]
    fn status_code(&self, py: Python<'_>) -> Py<PyArray1<u8>> {
        self.status_code.clone_ref(py)
    }
    /// The flat columns of `docs/names.md` in a dict (name -> 1-D array): the scalars above,
    /// `field_x`, `field_y`, `field_z`, `desired_axis_x` .., `angular_velocity_x` ..
    fn as_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        for (k, name) in COLUMNS.iter().enumerate() {
            let column = self.column(py, k)?;
            let flat = match *name {
                "vector" => "field",
                "desired_axis" | "angular_velocity" => name,
                _ => {
                    d.set_item(name, column)?;
                    continue;
                }
            };
            for (j, axis) in ["x", "y", "z"].iter().enumerate() {
                let component = column.bind(py).get_item((PySlice::full(py), j))?;
                d.set_item(format!("{flat}_{axis}"), component)?;
            }
        }
        d.set_item("status", self.status_names(py)?)?;
        d.set_item("status_code", self.status_code.bind(py))?;
        Ok(d)
    }
    fn __repr__(&self) -> String {
        format!("FieldBatch({} poses)", self.len)
    }
}

/// The columns of the poses, checked for shape (N, 3), (N, 3), (N,) and equal lengths, each
/// converted once (a C-contiguous float64 array is copied as one slice).
fn pose_columns(
    positions: &Bound<'_, PyAny>,
    axes: &Bound<'_, PyAny>,
    times: &Bound<'_, PyAny>,
) -> PyResult<(Vec<Vector3>, Vec<Vector3>, Vec<f64>)> {
    let positions = points(positions, "positions")?;
    let axes = points(axes, "axes")?;
    let times = floats(times, "times")?;
    if positions.len() != axes.len() || positions.len() != times.len() {
        return Err(input_error(
            "poses",
            format!(
                "positions, axes and times must have the same length, got {}, {} and {}",
                positions.len(),
                axes.len(),
                times.len()
            ),
        ));
    }
    Ok((positions, axes, times))
}

/// `Controller.step_many`: the core's `step_many` with the GIL released, then the columns.
/// `errors="raise"` stops at the first failed pose and raises its error (with `index`, the
/// pose's row, and a note), the controller's state as after that pose; `"record"` keeps going
/// and marks the row.
pub fn step_many(
    py: Python<'_>,
    controller: &mut Controller<AnyPath>,
    positions: &Bound<'_, PyAny>,
    axes: &Bound<'_, PyAny>,
    times: &Bound<'_, PyAny>,
    errors: &str,
) -> PyResult<PyFieldBatch> {
    let raise = match errors {
        "raise" => true,
        "record" => false,
        other => {
            return Err(input_error(
                "errors",
                format!("errors must be 'raise' or 'record', got {other:?}"),
            ));
        }
    };
    let (positions, axes, times) = pose_columns(positions, axes, times)?;
    let n = times.len();
    let mut floats = vec![0.0; FLOATS_PER_ROW * n];
    let mut codes = vec![0u8; n];
    floats[..n].copy_from_slice(&times);
    let mut rows = Rows::new(&mut floats, &mut codes, n)?;
    let failure = py.detach(|| {
        let mut failure = None;
        // The poses are built as the loop goes: no column of poses in memory.
        let poses = positions
            .iter()
            .zip(&axes)
            .zip(&times)
            .map(|((position, axis), time)| Pose::new(*position, *axis, *time));
        controller.step_many(poses, |index, result| {
            if let (true, Err(e)) = (raise, result) {
                failure = Some((index, e.clone()));
                return false;
            }
            rows.write(index, result);
            true
        });
        failure
    });
    if let Some((index, error)) = failure {
        let err = to_py(error);
        let value = err.value(py);
        value.setattr("index", index)?;
        value.call_method1(
            "add_note",
            (format!(
                "at pose {index} of the batch (step_many(..., errors='raise'))"
            ),),
        )?;
        return Err(err);
    }
    let floats = PyArray1::from_vec(py, floats);
    freeze(&floats)?;
    let status_code = PyArray1::from_vec(py, codes);
    freeze(&status_code)?;
    Ok(PyFieldBatch {
        floats: floats.unbind(),
        len: n,
        columns: std::array::from_fn(|_| PyOnceLock::new()),
        status_code: status_code.unbind(),
        status: PyOnceLock::new(),
    })
}
