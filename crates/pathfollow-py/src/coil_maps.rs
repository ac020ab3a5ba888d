//! `CoilSystem`'s field-per-ampere maps and its state as plain data: conversions for the
//! core's `coils::fit` (the fit and its report), for `pathfollow.coil_maps` (reading and
//! writing maps) and `pathfollow.mpem` (writing MPEM files), and for pickling every kind.

use numpy::{PyArray2, PyArray3, PyReadonlyArray2, PyReadonlyArray3};
use pathfollow_core::Vector3;
use pathfollow_core::coils::{
    Channel, CoilRig, Expansion, FitOptions, FitReport, MpemModel, MultipoleSource, RigModel,
    SourceSpec, Winding, fit_mpem, harmonic_sources, rig_sources,
};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

use crate::convert::vector3;
use crate::errors::{IntoPyResult, input_error};

fn source_dict<'py>(py: Python<'py>, s: &MultipoleSource) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("position", (s.position.x, s.position.y, s.position.z))?;
    d.set_item("direction", (s.direction.x, s.direction.y, s.direction.z))?;
    d.set_item("a", s.a.clone())?;
    d.set_item("b", s.b.clone())?;
    Ok(d)
}

pub(crate) fn mpem_source(value: &Bound<'_, PyAny>) -> PyResult<MultipoleSource> {
    Ok(MultipoleSource {
        position: vector3(&value.get_item("position")?, "MPEM source position")?,
        direction: vector3(&value.get_item("direction")?, "MPEM source direction")?,
        a: value.get_item("a")?.extract()?,
        b: value.get_item("b")?.extract()?,
    })
}

fn sources_of(value: &Bound<'_, PyAny>) -> PyResult<Vec<MultipoleSource>> {
    value
        .try_iter()?
        .map(|s| mpem_source(&s?))
        .collect::<PyResult<Vec<_>>>()
}

/// The MPEM model of `data` (`pathfollow.mpem.read_mpem`'s dict: `name`, `workspace`,
/// `coils`, `offset`).
pub(crate) fn mpem_model(data: &Bound<'_, PyAny>) -> PyResult<MpemModel> {
    let coils = data
        .get_item("coils")?
        .try_iter()?
        .map(|coil| sources_of(&coil?))
        .collect::<PyResult<Vec<_>>>()?;
    let bounds: Vec<[f64; 2]> = data.get_item("workspace")?.extract()?;
    let mut workspace = [[0.0; 2]; 3];
    for (slot, b) in workspace.iter_mut().zip(bounds) {
        *slot = b;
    }
    Ok(MpemModel {
        name: data.get_item("name")?.extract()?,
        coils,
        offset: sources_of(&data.get_item("offset")?)?,
        workspace,
    })
}

fn channels_of(max_current: Vec<f64>, resistance: Vec<f64>) -> Vec<Channel> {
    max_current
        .into_iter()
        .zip(resistance)
        .map(|(max_current, resistance)| Channel {
            max_current,
            resistance,
        })
        .collect()
}

/// The state of a rig as plain data (`CoilSystem.rig_parameters`).
pub(crate) fn rig_parameters<'py>(py: Python<'py>, rig: &RigModel) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    let channels = |d: &Bound<'py, PyDict>, channels: &[Channel]| -> PyResult<()> {
        d.set_item(
            "max_current",
            channels.iter().map(|c| c.max_current).collect::<Vec<_>>(),
        )?;
        d.set_item(
            "resistance",
            channels.iter().map(|c| c.resistance).collect::<Vec<_>>(),
        )
    };
    match rig {
        RigModel::Windings(rig) => {
            d.set_item("kind", "windings")?;
            channels(&d, rig.channels())?;
            let windings = PyList::empty(py);
            for w in rig.windings() {
                let wd = PyDict::new(py);
                wd.set_item("centre", (w.centre.x, w.centre.y, w.centre.z))?;
                wd.set_item("axis", (w.axis.x, w.axis.y, w.axis.z))?;
                wd.set_item("radius", w.radius)?;
                wd.set_item("turns", w.turns)?;
                wd.set_item("radial_build", w.radial_build)?;
                wd.set_item("axial_length", w.axial_length)?;
                wd.set_item("channel", w.channel)?;
                windings.append(wd)?;
            }
            d.set_item("windings", windings)?;
            d.set_item("section_nodes", rig.section_nodes)?;
            d.set_item("gradient_nodes", rig.gradient_nodes)?;
        }
        RigModel::Multipole(model, ch) => {
            d.set_item("kind", "mpem")?;
            channels(&d, ch)?;
            d.set_item("name", &model.name)?;
            d.set_item("workspace", model.workspace.to_vec())?;
            let coils = PyList::empty(py);
            for coil in &model.coils {
                let sources = PyList::empty(py);
                for s in coil {
                    sources.append(source_dict(py, s)?)?;
                }
                coils.append(sources)?;
            }
            d.set_item("coils", coils)?;
            let offset = PyList::empty(py);
            for s in &model.offset {
                offset.append(source_dict(py, s)?)?;
            }
            d.set_item("offset", offset)?;
        }
    }
    Ok(d)
}

/// The rig of `rig_parameters`' dict of kind `kind` (`windings` or `mpem`), exactly.
pub(crate) fn from_rig_parameters(d: &Bound<'_, PyAny>, kind: &str) -> PyResult<RigModel> {
    let channels = || -> PyResult<Vec<Channel>> {
        Ok(channels_of(
            d.get_item("max_current")?.extract()?,
            d.get_item("resistance")?.extract()?,
        ))
    };
    match kind {
        "windings" => {
            let windings = d
                .get_item("windings")?
                .try_iter()?
                .map(|w| {
                    let w = w?;
                    Ok(Winding {
                        centre: vector3(&w.get_item("centre")?, "winding centre")?,
                        axis: vector3(&w.get_item("axis")?, "winding axis")?,
                        radius: w.get_item("radius")?.extract()?,
                        turns: w.get_item("turns")?.extract()?,
                        radial_build: w.get_item("radial_build")?.extract()?,
                        axial_length: w.get_item("axial_length")?.extract()?,
                        channel: w.get_item("channel")?.extract()?,
                    })
                })
                .collect::<PyResult<Vec<_>>>()?;
            let rig = CoilRig::from_parts(
                &channels()?,
                &windings,
                d.get_item("section_nodes")?.extract()?,
                d.get_item("gradient_nodes")?.extract()?,
            )
            .py()?;
            Ok(RigModel::Windings(rig))
        }
        "mpem" => RigModel::multipole(mpem_model(d)?, channels()?).py(),
        other => Err(input_error(
            "coil system kind",
            format!("unknown coil system kind '{other}' (helmholtz, windings or mpem)"),
        )),
    }
}

fn expansion_of(text: &str) -> PyResult<Expansion> {
    match text {
        "interior" => Ok(Expansion::Interior),
        "exterior" => Ok(Expansion::Exterior),
        other => Err(input_error(
            "source expansion",
            format!("a source's expansion is 'interior' or 'exterior', not '{other}'"),
        )),
    }
}

/// Each channel's sources from `sources` (`"harmonic"`, `"rig"`, `"dipoles"` or a list per
/// channel of dicts).
fn source_specs(
    sources: &Bound<'_, PyAny>,
    order: Option<usize>,
    centre: Vector3,
    rig: Option<&RigModel>,
    channels: usize,
) -> PyResult<Vec<Vec<SourceSpec>>> {
    if let Ok(text) = sources.extract::<String>() {
        let windings = || -> PyResult<CoilRig> {
            match rig {
                Some(RigModel::Windings(rig)) => Ok(*rig),
                _ => Err(input_error(
                    "rig",
                    format!(
                        "sources='{text}' places the sources from the windings of rig= (a \
                         CoilSystem of windings, e.g. CoilSystem.eight_coil())"
                    ),
                )),
            }
        };
        let specs = match text.as_str() {
            "harmonic" => vec![harmonic_sources(&centre, order.unwrap_or(6)); channels],
            "rig" => rig_sources(
                &windings()?,
                &centre,
                order.unwrap_or(12),
                Expansion::Interior,
            ),
            "dipoles" => rig_sources(
                &windings()?,
                &centre,
                order.unwrap_or(6),
                Expansion::Exterior,
            ),
            other => {
                return Err(input_error(
                    "sources",
                    format!(
                        "sources is 'harmonic', 'rig', 'dipoles' or a list of sources per \
                         channel, not '{other}'"
                    ),
                ));
            }
        };
        if specs.len() != channels {
            return Err(input_error(
                "rig",
                format!(
                    "the rig has {} channels and the maps {channels}",
                    specs.len()
                ),
            ));
        }
        return Ok(specs);
    }
    sources
        .try_iter()?
        .map(|channel| {
            channel?
                .try_iter()?
                .map(|s| {
                    let s = s?;
                    let last: usize = s.get_item("order")?.extract()?;
                    let first: usize = match s.get_item("first_order") {
                        Ok(v) => v.extract()?,
                        Err(_) => 1,
                    };
                    Ok(SourceSpec {
                        position: vector3(&s.get_item("position")?, "source position")?,
                        direction: vector3(&s.get_item("direction")?, "source direction")?,
                        expansion: expansion_of(&s.get_item("expansion")?.extract::<String>()?)?,
                        first_order: first,
                        last_order: last,
                    })
                })
                .collect::<PyResult<Vec<_>>>()
        })
        .collect()
}

fn report_dict<'py>(py: Python<'py>, r: &FitReport) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("points", r.points)?;
    d.set_item("folds", r.folds)?;
    d.set_item("regularisation", r.regularisation)?;
    d.set_item("worst_relative_rms", r.worst_relative_rms())?;
    let channels = PyList::empty(py);
    for c in &r.channels {
        let cd = PyDict::new(py);
        cd.set_item("coefficients", c.coefficients)?;
        cd.set_item("condition", c.condition)?;
        cd.set_item("rms_field", c.rms_field)?;
        cd.set_item("rms_residual", c.rms_residual)?;
        cd.set_item("max_residual", c.max_residual)?;
        cd.set_item("held_out_rms", c.held_out_rms)?;
        cd.set_item("relative_rms", c.relative_rms())?;
        cd.set_item("relative_max", c.relative_max())?;
        cd.set_item("relative_held_out", c.relative_held_out())?;
        channels.append(cd)?;
    }
    d.set_item("channels", channels)?;
    d.set_item("text", r.to_text())?;
    Ok(d)
}

/// Keywords of `CoilSystem.fit_maps` and `from_maps` after the maps.
pub(crate) struct FitArgs<'a, 'py> {
    pub sources: &'a Bound<'py, PyAny>,
    pub order: Option<usize>,
    pub centre: Option<&'a Bound<'py, PyAny>>,
    pub rig: Option<RigModel>,
    pub regularisation: f64,
    pub folds: usize,
    pub max_current: Option<Vec<f64>>,
    pub resistance: Option<Vec<f64>>,
    pub name: String,
}

/// The fitted rig and its report of the maps `points` (P, 3) and `field` (P, N, 3).
pub(crate) fn fit_maps<'py>(
    py: Python<'py>,
    points: &Bound<'py, PyAny>,
    field: &Bound<'py, PyAny>,
    args: FitArgs<'_, 'py>,
) -> PyResult<(RigModel, Bound<'py, PyDict>)> {
    let np = py.import("numpy")?;
    let as_float = |a: &Bound<'py, PyAny>| np.call_method1("asarray", (a, "float64"));
    let points = as_float(points)?;
    let field = as_float(field)?;
    let points: PyReadonlyArray2<'py, f64> = points.extract().map_err(|_| {
        input_error(
            "points",
            "points must be an array of shape (P, 3) (m)".to_owned(),
        )
    })?;
    let field: PyReadonlyArray3<'py, f64> = field.extract().map_err(|_| {
        input_error(
            "field_per_ampere",
            "field_per_ampere must be an array of shape (P, N, 3) (T/A)".to_owned(),
        )
    })?;
    let (p, f) = (points.as_array(), field.as_array());
    if p.ncols() != 3 || f.shape()[2] != 3 || f.shape()[0] != p.nrows() {
        return Err(input_error(
            "field_per_ampere",
            format!(
                "the maps need points (P, 3) and field_per_ampere (P, N, 3) with the same P, \
                 got {:?} and {:?}",
                p.shape(),
                f.shape()
            ),
        ));
    }
    let channels = f.shape()[1];
    let pts: Vec<Vector3> = p
        .rows()
        .into_iter()
        .map(|r| Vector3::new(r[0], r[1], r[2]))
        .collect();
    let maps: Vec<Vec<Vector3>> = (0..pts.len())
        .map(|i| {
            (0..channels)
                .map(|k| Vector3::new(f[[i, k, 0]], f[[i, k, 1]], f[[i, k, 2]]))
                .collect()
        })
        .collect();
    let centre = match args.centre.filter(|c| !c.is_none()) {
        Some(c) => vector3(c, "centre")?,
        None if !pts.is_empty() => {
            let mut lo = pts[0];
            let mut hi = pts[0];
            for q in &pts {
                lo = lo.inf(q);
                hi = hi.sup(q);
            }
            (lo + hi) * 0.5
        }
        None => Vector3::zeros(),
    };
    let specs = source_specs(
        args.sources,
        args.order,
        centre,
        args.rig.as_ref(),
        channels,
    )?;
    let fit = fit_mpem(
        &args.name,
        &pts,
        &maps,
        &specs,
        FitOptions {
            regularisation: args.regularisation,
            folds: args.folds,
        },
    )
    .py()?;
    let n = fit.model.coils.len();
    let rig_channels = match &args.rig {
        Some(r) if r.channels().len() == n => Some(r.channels().to_vec()),
        _ => None,
    };
    let pick = |given: Option<Vec<f64>>, from_rig: Option<Vec<f64>>, default: f64| {
        given.or(from_rig).unwrap_or_else(|| vec![default; n])
    };
    let max_current = pick(
        args.max_current,
        rig_channels
            .as_ref()
            .map(|c| c.iter().map(|c| c.max_current).collect()),
        8.0,
    );
    let resistance = pick(
        args.resistance,
        rig_channels
            .as_ref()
            .map(|c| c.iter().map(|c| c.resistance).collect()),
        1.0,
    );
    if max_current.len() != n || resistance.len() != n {
        return Err(input_error(
            "max_current",
            format!("max_current and resistance need one value per channel ({n})"),
        ));
    }
    let rig = RigModel::multipole(fit.model, channels_of(max_current, resistance)).py()?;
    Ok((rig, report_dict(py, &fit.report)?))
}

/// Points (m, (P, 3)) and the field per ampere (T/A, (P, N, 3)) there.
pub(crate) type Maps<'py> = (Bound<'py, PyArray2<f64>>, Bound<'py, PyArray3<f64>>);

/// The field per ampere (T/A), shape (P, N, 3), of `rig` at `points` (m, shape (P, 3)).
pub(crate) fn field_maps<'py>(
    py: Python<'py>,
    rig: &RigModel,
    points: &Bound<'py, PyAny>,
) -> PyResult<Maps<'py>> {
    let np = py.import("numpy")?;
    let array = np.call_method1("asarray", (points, "float64"))?;
    let points: PyReadonlyArray2<'py, f64> = array.extract().map_err(|_| {
        input_error(
            "points",
            "points must be an array of shape (P, 3) (m)".to_owned(),
        )
    })?;
    let p = points.as_array();
    if p.ncols() != 3 {
        return Err(input_error(
            "points",
            format!("points must have shape (P, 3), got {:?}", p.shape()),
        ));
    }
    let n = rig.channels().len();
    let mut out = numpy::ndarray::Array3::<f64>::zeros((p.nrows(), n, 3));
    for (i, r) in p.rows().into_iter().enumerate() {
        let m = rig.actuation_matrix(&Vector3::new(r[0], r[1], r[2])).py()?;
        for k in 0..n {
            for a in 0..3 {
                out[[i, k, a]] = m.columns[k][a];
            }
        }
    }
    Ok((
        PyArray2::from_array(py, &p.to_owned()),
        PyArray3::from_owned_array(py, out),
    ))
}
