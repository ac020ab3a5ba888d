//! A multipole (MPEM) model fitted to measured field-per-ampere maps (feature `std`).
//!
//! A map is the field per ampere `b_k(p_i)` (T/A) of each channel `k` at points `p_i` (m): a
//! gaussmeter on a stage with one coil driven at a time, or the maps another model exports.
//! Each channel is given its sources ([`SourceSpec`]: position, axis, exterior or interior
//! expansion, orders); the MPEM field of [`super::mpem`] is linear in their coefficients,
//! `b_k(p) = sum_j c_j phi_j(p)` with `phi_j` the field of a unit coefficient, so the fit is,
//! per channel, the least-squares solution of the `3P` equations `Phi c = b`. It is solved by
//! Householder QR of `Phi` with unit-norm columns (the orders' scales differ by decades),
//! optionally Tikhonov-regularised: `min |Phi c - b|^2 + lambda s_max^2 |c|^2` in those scaled
//! coefficients, `lambda` relative to the largest singular value `s_max` squared (QR of `Phi`
//! stacked on `sqrt(lambda) s_max I`). Without regularisation a design whose singular values
//! span more than `1e12` is refused (degenerate geometry: sources that coincide or axes that
//! repeat, too few distinct points).
//!
//! Source sets:
//! - [`harmonic_sources`]: no geometry needed. The field inside a ball free of currents is the
//!   gradient of a regular solid harmonic series `sum_n r^n Y_n`; each degree `n` is spanned by
//!   the zonal harmonics `r^n P_n(u . r_hat)` about `2n + 1` axes `u` in general position, so
//!   `2n + 1` interior sources (mag_manip's `A_Coeff`) per degree at one centre give the whole
//!   expansion up to a degree, `L (L + 2)` coefficients per channel. It converges inside the
//!   largest ball about the centre without current.
//! - [`rig_sources`]: from a rig's windings. A circular winding's field is axisymmetric about
//!   its axis: an interior source on the axis (at the point nearest the maps' centre) with
//!   orders `1..=L` ([`Expansion::Interior`]), or an exterior one at the winding's centre, its
//!   dipole and higher orders ([`Expansion::Exterior`], `B_Coeff`), per winding.
//!
//! The report ([`FitReport`]) gives per channel the RMS and the largest residual (T/A), the RMS
//! field, and the RMS residual at points held out of the fit (`k`-fold cross-validation: fold
//! `f` is every point whose index is `f` modulo `k`, fitted from the others).

use super::mpem::{MpemModel, MultipoleSource};
use super::rig::CoilRig;
use crate::error::{finite, finite_vector, unit_vector};
use crate::{Error, Vector3, math};
use nalgebra::{DMatrix, DVector};
use std::string::String;
use std::vec::Vec;

/// Highest order a fitted source may have.
pub const MAX_ORDER: usize = 24;

/// Which series a source's potential is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Expansion {
    /// `B_n r^-(n+1) P_n`: outside the currents (a dipole and higher orders), mag_manip's
    /// `B_Coeff`.
    Exterior,
    /// `A_n r^n P_n`: inside a ball free of currents, mag_manip's `A_Coeff`.
    Interior,
}

/// One source to fit: where, about which axis, which series and which orders.
#[derive(Clone, Debug, PartialEq)]
pub struct SourceSpec {
    /// Position (m, world).
    pub position: Vector3,
    /// Axis (normalised by the fit).
    pub direction: Vector3,
    /// Exterior or interior series.
    pub expansion: Expansion,
    /// The lowest order fitted (`>= 1`); the coefficients below it are held at zero.
    pub first_order: usize,
    /// The highest order fitted (`first_order..=MAX_ORDER`).
    pub last_order: usize,
}

impl SourceSpec {
    fn validate(&self) -> Result<Vector3, Error> {
        finite_vector("fitted source position (m)", &self.position)?;
        let direction = unit_vector("fitted source direction", &self.direction)?;
        if self.first_order < 1 || self.first_order > self.last_order {
            return Err(Error::OutOfRange {
                name: "first order of a fitted source",
                value: self.first_order as f64,
                expected: "1 to the source's last order",
            });
        }
        if self.last_order > MAX_ORDER {
            return Err(Error::OutOfRange {
                name: "order of a fitted source",
                value: self.last_order as f64,
                expected: "at most 24",
            });
        }
        Ok(direction)
    }

    fn coefficients(&self) -> usize {
        self.last_order + 1 - self.first_order
    }
}

/// `count` axes spread over the upper hemisphere (a Fibonacci spiral; no two antipodal, so
/// their zonal harmonics of one degree are independent in general).
fn hemisphere_axes(count: usize) -> impl Iterator<Item = Vector3> {
    let golden = core::f64::consts::PI * (3.0 - math::sqrt(5.0));
    (0..count).map(move |i| {
        let z = 1.0 - (i as f64 + 0.5) / count as f64;
        let rho = math::sqrt((1.0 - z * z).max(0.0));
        let (s, c) = math::sin_cos(golden * i as f64);
        Vector3::new(rho * c, rho * s, z)
    })
}

/// The solid-harmonic expansion about `centre` (m) to degree `degree` (1 to [`MAX_ORDER`]):
/// for each degree `n`, `2n + 1` interior sources at `centre` of that order only, their axes
/// spread over a hemisphere. `degree (degree + 2)` coefficients.
pub fn harmonic_sources(centre: &Vector3, degree: usize) -> Vec<SourceSpec> {
    let mut sources = Vec::new();
    for n in 1..=degree {
        for axis in hemisphere_axes(2 * n + 1) {
            sources.push(SourceSpec {
                position: *centre,
                direction: axis,
                expansion: Expansion::Interior,
                first_order: n,
                last_order: n,
            });
        }
    }
    sources
}

/// Per channel of `rig`, one source per winding with orders `1..=order`: interior at the
/// point of the winding's axis nearest `centre` (m), or exterior at the winding's centre.
pub fn rig_sources(
    rig: &CoilRig,
    centre: &Vector3,
    order: usize,
    expansion: Expansion,
) -> Vec<Vec<SourceSpec>> {
    let mut channels = std::vec![Vec::new(); rig.channels().len()];
    for w in rig.windings() {
        let position = match expansion {
            Expansion::Exterior => w.centre,
            Expansion::Interior => w.centre + w.axis * (centre - w.centre).dot(&w.axis),
        };
        if let Some(sources) = channels.get_mut(w.channel) {
            sources.push(SourceSpec {
                position,
                direction: w.axis,
                expansion,
                first_order: 1,
                last_order: order,
            });
        }
    }
    channels
}

/// What the fit achieved on one channel.
#[derive(Clone, Debug, PartialEq)]
pub struct ChannelFit {
    /// Coefficients fitted.
    pub coefficients: usize,
    /// RMS over the points of the residual's magnitude `|b - b_fit|` (T/A).
    pub rms_residual: f64,
    /// Largest residual magnitude (T/A).
    pub max_residual: f64,
    /// RMS of the measured field's magnitude (T/A).
    pub rms_field: f64,
    /// RMS residual magnitude (T/A) at the points held out of each fold's fit; `None` without
    /// cross-validation.
    pub held_out_rms: Option<f64>,
    /// Ratio of the largest to the smallest singular value of the scaled design.
    pub condition: f64,
}

impl ChannelFit {
    /// `rms_residual / rms_field`.
    pub fn relative_rms(&self) -> f64 {
        self.rms_residual / self.rms_field
    }

    /// `max_residual / rms_field`.
    pub fn relative_max(&self) -> f64 {
        self.max_residual / self.rms_field
    }

    /// `held_out_rms / rms_field`.
    pub fn relative_held_out(&self) -> Option<f64> {
        self.held_out_rms.map(|r| r / self.rms_field)
    }
}

/// The residuals of a fit.
#[derive(Clone, Debug, PartialEq)]
pub struct FitReport {
    /// Points of the maps.
    pub points: usize,
    /// Folds of the cross-validation (0: none).
    pub folds: usize,
    /// The regularisation `lambda` (relative to the largest singular value squared).
    pub regularisation: f64,
    /// Per channel.
    pub channels: Vec<ChannelFit>,
}

impl FitReport {
    /// The largest relative RMS residual of any channel.
    pub fn worst_relative_rms(&self) -> f64 {
        self.channels
            .iter()
            .map(ChannelFit::relative_rms)
            .fold(0.0, f64::max)
    }

    /// A table: per channel the coefficients, condition number, RMS field, RMS and largest
    /// residual (uT/A and % of the RMS field), held-out RMS residual.
    pub fn to_text(&self) -> String {
        let mut out = std::format!(
            "multipole fit to {} points x {} channels (regularisation {:.3e}, {})\n\
             channel  coefficients  condition  rms field (uT/A)  rms residual (uT/A, %)  \
             max residual (uT/A, %)  held-out rms (uT/A, %)\n",
            self.points,
            self.channels.len(),
            self.regularisation,
            if self.folds > 1 {
                std::format!("{}-fold cross-validation", self.folds)
            } else {
                String::from("no cross-validation")
            }
        );
        for (k, c) in self.channels.iter().enumerate() {
            let held_out = match (c.held_out_rms, c.relative_held_out()) {
                (Some(r), Some(rel)) => std::format!("{:.4} ({:.3e} %)", 1e6 * r, 100.0 * rel),
                _ => String::from("-"),
            };
            out += &std::format!(
                "{k:>7}  {:>12}  {:>9.3e}  {:>16.4}  {:.4} ({:.3e} %)  {:.4} ({:.3e} %)  {}\n",
                c.coefficients,
                c.condition,
                1e6 * c.rms_field,
                1e6 * c.rms_residual,
                100.0 * c.relative_rms(),
                1e6 * c.max_residual,
                100.0 * c.relative_max(),
                held_out
            );
        }
        out
    }
}

/// Options of [`fit_mpem`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FitOptions {
    /// Tikhonov `lambda` (>= 0), relative to the largest singular value squared; 0: none.
    pub regularisation: f64,
    /// Folds of the cross-validation (0 or 1: none; else 2 to the number of points).
    pub folds: usize,
}

impl Default for FitOptions {
    fn default() -> Self {
        Self {
            regularisation: 0.0,
            folds: 5,
        }
    }
}

/// A fitted model and its report.
#[derive(Clone, Debug, PartialEq)]
pub struct MpemFit {
    /// The model (no offset; the workspace is the points' bounding box).
    pub model: MpemModel,
    /// The residuals.
    pub report: FitReport,
}

/// The design of one channel: `3P x u`, row `3 i + a` the component `a` at point `i` of each
/// unit coefficient's field (T/A).
fn design(points: &[Vector3], sources: &[(SourceSpec, Vector3)]) -> Result<DMatrix<f64>, Error> {
    let unknowns: usize = sources.iter().map(|(s, _)| s.coefficients()).sum();
    let mut phi = DMatrix::zeros(3 * points.len(), unknowns);
    let mut column = 0;
    for (spec, direction) in sources {
        for n in spec.first_order..=spec.last_order {
            let mut coefficients = std::vec![0.0; n];
            coefficients[n - 1] = 1.0;
            let (a, b) = match spec.expansion {
                Expansion::Interior => (coefficients, Vec::new()),
                Expansion::Exterior => (Vec::new(), coefficients),
            };
            let unit = MultipoleSource {
                position: spec.position,
                direction: *direction,
                a,
                b,
            };
            for (i, p) in points.iter().enumerate() {
                let field = unit.field(p)?;
                for axis in 0..3 {
                    phi[(3 * i + axis, column)] = field[axis];
                }
            }
            column += 1;
        }
    }
    Ok(phi)
}

/// The least-squares coefficients of `phi c = b` (columns scaled to unit norm, Tikhonov
/// `lambda`, Householder QR), and the scaled design's condition number.
fn solve(phi: &DMatrix<f64>, b: &DVector<f64>, lambda: f64) -> Result<(DVector<f64>, f64), Error> {
    let norms: Vec<f64> = phi.column_iter().map(|c| c.norm()).collect();
    if norms.iter().any(|&n| !(n > 0.0)) {
        return Err(Error::OutOfRange {
            name: "field of a fitted coefficient over the points (T/A)",
            value: 0.0,
            expected: "> 0 somewhere (an order that no point sees cannot be fitted)",
        });
    }
    let mut scaled = phi.clone();
    for (mut column, n) in scaled.column_iter_mut().zip(&norms) {
        column /= *n;
    }
    let s = scaled.singular_values();
    let largest = s.max();
    let smallest = s.min();
    let condition = largest / smallest;
    if lambda == 0.0 && !(smallest > 1e-12 * largest) {
        return Err(Error::OutOfRange {
            name: "smallest / largest singular value of the multipole fit",
            value: smallest / largest,
            expected: "> 1e-12 (degenerate geometry: coinciding sources or axes, too few \
                       distinct points, or too high an order; move them, lower the order or \
                       regularise)",
        });
    }
    // The solution by Householder QR (backward stable) of the design stacked on
    // `sqrt(mu) I` (Tikhonov); the singular values only judge the conditioning.
    let (rows, columns) = scaled.shape();
    let root_mu = math::sqrt(lambda) * largest;
    let (design, rhs) = if root_mu > 0.0 {
        let mut stacked = DMatrix::zeros(rows + columns, columns);
        stacked.rows_mut(0, rows).copy_from(&scaled);
        for j in 0..columns {
            stacked[(rows + j, j)] = root_mu;
        }
        let mut rhs = DVector::zeros(rows + columns);
        rhs.rows_mut(0, rows).copy_from(b);
        (stacked, rhs)
    } else {
        (scaled, b.clone())
    };
    let qr = design.qr();
    let projected = qr.q().transpose() * rhs;
    let mut c = qr
        .r()
        .solve_upper_triangular(&projected)
        .ok_or(Error::OutOfRange {
            name: "smallest / largest singular value of the multipole fit",
            value: 0.0,
            expected: "> 0 (a singular design: regularise)",
        })?;
    for (ci, n) in c.iter_mut().zip(&norms) {
        *ci /= *n;
    }
    Ok((c, condition))
}

fn residual_norms(phi: &DMatrix<f64>, c: &DVector<f64>, b: &DVector<f64>) -> Vec<f64> {
    let r = b - phi * c;
    (0..r.len() / 3)
        .map(|i| math::sqrt(r[3 * i].powi(2) + r[3 * i + 1].powi(2) + r[3 * i + 2].powi(2)))
        .collect()
}

fn rms(values: impl Iterator<Item = f64>) -> f64 {
    let (mut sum, mut n) = (0.0, 0usize);
    for v in values {
        sum += v * v;
        n += 1;
    }
    math::sqrt(sum / n.max(1) as f64)
}

fn rows_of(points: &[usize]) -> Vec<usize> {
    points
        .iter()
        .flat_map(|&i| [3 * i, 3 * i + 1, 3 * i + 2])
        .collect()
}

/// Fits an MPEM model named `name` to the maps: `field[i][k]` is channel `k`'s field per
/// ampere (T/A) at `points[i]` (m); `sources[k]` are channel `k`'s sources. Fails on a
/// non-finite number, fewer field components (`3P`) than a channel's coefficients (or than a
/// fold's fit needs), a point at a source, and a degenerate design (see the module's doc).
pub fn fit_mpem(
    name: &str,
    points: &[Vector3],
    field: &[Vec<Vector3>],
    sources: &[Vec<SourceSpec>],
    options: FitOptions,
) -> Result<MpemFit, Error> {
    let channels = sources.len();
    if channels == 0 || channels > super::rig::MAX_CHANNELS {
        return Err(Error::OutOfRange {
            name: "channels of the maps",
            value: channels as f64,
            expected: "1 to 16",
        });
    }
    if field.len() != points.len() {
        return Err(Error::OutOfRange {
            name: "points of the field maps",
            value: field.len() as f64,
            expected: "one row of fields per point",
        });
    }
    for p in points {
        finite_vector("map point (m)", p)?;
    }
    for row in field {
        if row.len() != channels {
            return Err(Error::OutOfRange {
                name: "channels of a map point",
                value: row.len() as f64,
                expected: "one field per channel (as many as the channels' source lists)",
            });
        }
        for b in row {
            finite_vector("map field per ampere (T/A)", b)?;
        }
    }
    finite("fit regularisation", options.regularisation)?;
    if options.regularisation < 0.0 {
        return Err(Error::OutOfRange {
            name: "fit regularisation",
            value: options.regularisation,
            expected: ">= 0",
        });
    }
    let folds = if options.folds <= 1 { 0 } else { options.folds };
    if folds > points.len() {
        return Err(Error::OutOfRange {
            name: "cross-validation folds",
            value: folds as f64,
            expected: "at most the number of points (0 or 1: none)",
        });
    }
    let mut workspace = [[f64::INFINITY, f64::NEG_INFINITY]; 3];
    for p in points {
        for (axis, bounds) in workspace.iter_mut().enumerate() {
            bounds[0] = bounds[0].min(p[axis]);
            bounds[1] = bounds[1].max(p[axis]);
        }
    }
    let mut coils = Vec::with_capacity(channels);
    let mut fits = Vec::with_capacity(channels);
    for (k, specs) in sources.iter().enumerate() {
        if specs.is_empty() {
            return Err(Error::OutOfRange {
                name: "sources of a fitted channel",
                value: 0.0,
                expected: "at least one",
            });
        }
        let checked = specs
            .iter()
            .map(|s| Ok((s.clone(), s.validate()?)))
            .collect::<Result<Vec<_>, Error>>()?;
        let unknowns: usize = specs.iter().map(SourceSpec::coefficients).sum();
        // The smallest fit: all points, or a fold's training points (the largest fold out).
        let fitted = if folds > 0 {
            points.len() - points.len().div_ceil(folds)
        } else {
            points.len()
        };
        if 3 * fitted < unknowns {
            return Err(Error::OutOfRange {
                name: "field components of the maps (3 per point, per fold's fit)",
                value: (3 * fitted) as f64,
                expected: "at least the number of a channel's coefficients (add points, lower \
                           the order or the folds)",
            });
        }
        let phi = design(points, &checked)?;
        let b = DVector::from_iterator(
            3 * points.len(),
            field.iter().flat_map(|row| [row[k].x, row[k].y, row[k].z]),
        );
        let (c, condition) = solve(&phi, &b, options.regularisation)?;
        let residuals = residual_norms(&phi, &c, &b);
        let held_out_rms = if folds > 0 {
            let mut held = Vec::with_capacity(points.len());
            for f in 0..folds {
                let (out, kept): (Vec<usize>, Vec<usize>) =
                    (0..points.len()).partition(|i| i % folds == f);
                let kept_rows = rows_of(&kept);
                let out_rows = rows_of(&out);
                let phi_kept = phi.select_rows(kept_rows.iter());
                let b_kept = b.select_rows(kept_rows.iter());
                let (c_fold, _) = solve(&phi_kept, &b_kept, options.regularisation)?;
                held.extend(residual_norms(
                    &phi.select_rows(out_rows.iter()),
                    &c_fold,
                    &b.select_rows(out_rows.iter()),
                ));
            }
            Some(rms(held.into_iter()))
        } else {
            None
        };
        fits.push(ChannelFit {
            coefficients: unknowns,
            rms_residual: rms(residuals.iter().copied()),
            max_residual: residuals.iter().copied().fold(0.0, f64::max),
            rms_field: rms(field.iter().map(|row| math::norm(&row[k]))),
            held_out_rms,
            condition,
        });
        let mut next = c.iter().copied();
        let coil = checked
            .iter()
            .map(|(spec, direction)| {
                let mut coefficients = std::vec![0.0; spec.last_order];
                for slot in &mut coefficients[spec.first_order - 1..] {
                    *slot = next.next().unwrap_or(0.0);
                }
                let (a, b) = match spec.expansion {
                    Expansion::Interior => (coefficients, Vec::new()),
                    Expansion::Exterior => (Vec::new(), coefficients),
                };
                MultipoleSource {
                    position: spec.position,
                    direction: *direction,
                    a,
                    b,
                }
            })
            .collect();
        coils.push(coil);
    }
    let model = MpemModel {
        name: String::from(name),
        coils,
        offset: Vec::new(),
        workspace,
    };
    model.validate()?;
    Ok(MpemFit {
        model,
        report: FitReport {
            points: points.len(),
            folds,
            regularisation: options.regularisation,
            channels: fits,
        },
    })
}
