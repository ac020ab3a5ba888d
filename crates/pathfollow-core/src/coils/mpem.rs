//! The multipole electromagnet model (MPEM) of ETH Zurich's `mag_manip` / Tesla framework
//! (Petruska et al., "Model-based calibration for magnetic manipulation", IEEE Trans. Magn.
//! 53(7), 2017; the calibration files' layout is documented in `mpem/electromagnet_calibration.h`
//! of the MSRL Tesla framework): each coil is a sum of point sources, each a scalar potential
//! in spherical harmonics about the source's position `s` and axis `z`,
//! `psi(p) = sum_n A_n r^n P_n(cos t) + sum_n B_n r^-(n+1) P_n(cos t)`, `r = |p - s|`,
//! `cos t = (p - s) . z / r`, orders `n = 1, 2, ...` (the files list `A_Coeff` and `B_Coeff`
//! from order 1), per ampere; the field is `B = -grad psi` (T/A). A coil named with "Offset"
//! is the current-free field of the rig (remanence, the earth), added to every field.
//!
//! The field is the closed-form gradient of each term:
//! `-grad(B_n r^-(n+1) P_n) = B_n r^-(n+2) (((n+1) P_n + c P_n') r_hat - P_n' z)` and
//! `-grad(A_n r^n P_n) = -A_n r^(n-1) ((n P_n - c P_n') r_hat + P_n' z)`, `c = cos t`, with
//! the Legendre polynomials and their derivatives by Bonnet's recurrences. Its gradient (T/m)
//! is by five-point central differences of that field at a step of `1e-4` of the distance to
//! the nearest exterior source (1 um for a coil of interior series only, polynomials without
//! singularity): truncation ~1e-16 relative, rounding ~1e-12, far below a calibrated model's
//! own error (~1 %). An interior series is defined at its centre too (the first order's
//! uniform field), an exterior one is not.

use super::allocation::{Allocation, GradientDemand, allocate};
use super::rig::{
    ACTUATION_ROWS, ActuationMatrix, Channel, CoilRig, MAX_CHANNELS, check_currents, pack_gradient,
};
use crate::error::{finite, finite_vector, unit_vector};
use crate::math::Matrix3;
use crate::{Error, Vector3, math};
use alloc::string::String;
use alloc::vec::Vec;

/// The finite-difference step (m) of the gradient of a coil of interior series only.
const INTERIOR_STEP: f64 = 1e-6;

/// One point source of a coil.
#[derive(Clone, Debug, PartialEq)]
pub struct MultipoleSource {
    /// Position `s` (m, world).
    pub position: Vector3,
    /// Unit axis `z`.
    pub direction: Vector3,
    /// `A_n` for `n = 1, 2, ...` (T m^(1-n) / A).
    pub a: Vec<f64>,
    /// `B_n` for `n = 1, 2, ...` (T m^(n+2) / A).
    pub b: Vec<f64>,
}

impl MultipoleSource {
    fn validate(&self) -> Result<(), Error> {
        finite_vector("multipole source position (m)", &self.position)?;
        unit_vector("multipole source direction", &self.direction)?;
        for &x in self.a.iter().chain(&self.b) {
            finite("multipole coefficient", x)?;
        }
        Ok(())
    }

    /// `-grad psi` (T/A) at `point` (m). Fails at the source itself.
    pub(crate) fn field(&self, point: &Vector3) -> Result<Vector3, Error> {
        let offset = point - self.position;
        let r = math::norm(&offset);
        if r == 0.0 && self.b.is_empty() {
            // An interior series at its centre: only the first order's uniform field remains.
            let z = self.direction / math::norm(&self.direction);
            return Ok(z * -self.a.first().copied().unwrap_or(0.0));
        }
        if !(r > 0.0) {
            return Err(Error::OutOfRange {
                name: "distance from a multipole source (m)",
                value: r,
                expected: "> 0 (the model is singular at its sources)",
            });
        }
        let z = self.direction / math::norm(&self.direction);
        let r_hat = offset / r;
        let c = r_hat.dot(&z);
        let orders = self.a.len().max(self.b.len());
        // P_{n-1}, P_n and their derivatives, from n = 1.
        let (mut p_prev, mut p) = (1.0, c);
        let (mut dp_prev, mut dp) = (0.0, 1.0);
        let (mut along_r, mut along_z) = (0.0, 0.0);
        // r^(n-1) and r^-(n+2) at order n.
        let (mut r_a, mut r_b) = (1.0, 1.0 / (r * r * r));
        for n in 1..=orders {
            let nf = n as f64;
            if let Some(&a) = self.a.get(n - 1) {
                let scale = a * r_a;
                along_r -= scale * (nf * p - c * dp);
                along_z -= scale * dp;
            }
            if let Some(&b) = self.b.get(n - 1) {
                let scale = b * r_b;
                along_r += scale * ((nf + 1.0) * p + c * dp);
                along_z -= scale * dp;
            }
            // Bonnet: (n+1) P_{n+1} = (2n+1) c P_n - n P_{n-1}; P'_{n+1} = P'_{n-1} + (2n+1) P_n.
            let p_next = ((2.0 * nf + 1.0) * c * p - nf * p_prev) / (nf + 1.0);
            let dp_next = dp_prev + (2.0 * nf + 1.0) * p;
            (p_prev, p) = (p, p_next);
            (dp_prev, dp) = (dp, dp_next);
            r_a *= r;
            r_b /= r;
        }
        Ok(r_hat * along_r + z * along_z)
    }
}

/// An MPEM calibration: the coils' sources, the offset's, the calibrated workspace.
#[derive(Clone, Debug, PartialEq)]
pub struct MpemModel {
    /// The system's name (`System_Name`).
    pub name: String,
    /// The sources of each coil, in the file's `Coil_List` order.
    pub coils: Vec<Vec<MultipoleSource>>,
    /// The sources of the current-free offset field (empty: none).
    pub offset: Vec<MultipoleSource>,
    /// The calibrated workspace `[[x_min, x_max], [y_min, y_max], [z_min, z_max]]` (m).
    pub workspace: [[f64; 2]; 3],
}

impl MpemModel {
    /// Checks the model: 1 to 16 coils, each with a source, every number finite.
    pub fn validate(&self) -> Result<(), Error> {
        if self.coils.is_empty() || self.coils.len() > MAX_CHANNELS {
            return Err(Error::OutOfRange {
                name: "number of MPEM coils",
                value: self.coils.len() as f64,
                expected: "1 to 16",
            });
        }
        for coil in &self.coils {
            if coil.is_empty() {
                return Err(Error::OutOfRange {
                    name: "sources of an MPEM coil",
                    value: 0.0,
                    expected: "at least one",
                });
            }
            for s in coil {
                s.validate()?;
            }
        }
        for s in &self.offset {
            s.validate()?;
        }
        for bounds in &self.workspace {
            finite("MPEM workspace bound (m)", bounds[0])?;
            finite("MPEM workspace bound (m)", bounds[1])?;
        }
        Ok(())
    }

    fn sum_field(sources: &[MultipoleSource], point: &Vector3) -> Result<Vector3, Error> {
        let mut b = Vector3::zeros();
        for s in sources {
            b += s.field(point)?;
        }
        Ok(b)
    }

    fn field_and_gradient(
        sources: &[MultipoleSource],
        point: &Vector3,
    ) -> Result<(Vector3, [f64; 5]), Error> {
        let field = Self::sum_field(sources, point)?;
        if sources.is_empty() {
            return Ok((field, [0.0; 5]));
        }
        // The step scales with the distance to the nearest singularity: the exterior series'
        // centres. Interior series are polynomials, singular nowhere: 1 um steps.
        let nearest = sources
            .iter()
            .filter(|s| !s.b.is_empty())
            .map(|s| math::norm(&(point - s.position)))
            .fold(f64::INFINITY, f64::min);
        let h = if nearest.is_finite() {
            1e-4 * nearest
        } else {
            INTERIOR_STEP
        };
        let mut g = Matrix3::zeros();
        for j in 0..3 {
            let mut dp = Vector3::zeros();
            dp[j] = h;
            let at = |t: f64| Self::sum_field(sources, &(point + dp * t));
            let (m2, m1, p1, p2) = (at(-2.0)?, at(-1.0)?, at(1.0)?, at(2.0)?);
            g.set_column(j, &((m2 - m1 * 8.0 + p1 * 8.0 - p2) / (12.0 * h)));
        }
        Ok((field, pack_gradient(&g)))
    }

    /// The field (T) and packed gradient (T/m) of the offset at `point` (m); zero without one.
    pub fn offset_at(&self, point: &Vector3) -> Result<[f64; ACTUATION_ROWS], Error> {
        finite_vector("field point (m)", point)?;
        let (b, g) = Self::field_and_gradient(&self.offset, point)?;
        Ok([b.x, b.y, b.z, g[0], g[1], g[2], g[3], g[4]])
    }

    /// The 8 x N actuation matrix at `point` (m, world).
    pub fn actuation_matrix(&self, point: &Vector3) -> Result<ActuationMatrix, Error> {
        finite_vector("field point (m)", point)?;
        let mut matrix = ActuationMatrix::zeros(self.coils.len());
        for (k, coil) in self.coils.iter().enumerate() {
            let (b, g) = Self::field_and_gradient(coil, point)?;
            let column = &mut matrix.columns[k];
            column[..3].copy_from_slice(b.as_slice());
            column[3..].copy_from_slice(&g);
        }
        Ok(matrix)
    }

    /// The field-only actuation matrix (rows 0-2) at `point` (m, world).
    pub fn field_matrix(&self, point: &Vector3) -> Result<ActuationMatrix, Error> {
        finite_vector("field point (m)", point)?;
        let mut matrix = ActuationMatrix::zeros(self.coils.len());
        for (k, coil) in self.coils.iter().enumerate() {
            let b = Self::sum_field(coil, point)?;
            matrix.columns[k][..3].copy_from_slice(b.as_slice());
        }
        Ok(matrix)
    }
}

/// A rig's field model: windings (geometry) or a multipole calibration, with its channels.
// The windings are a fixed-size stack array (no heap, for the embedded path); a rig model is
// built once and not moved in a loop.
#[allow(clippy::large_enum_variant)]
#[derive(Clone, Debug, PartialEq)]
pub enum RigModel {
    /// Circular windings ([`CoilRig`]).
    Windings(CoilRig),
    /// An MPEM calibration and the drivers of its coils (the file has none).
    Multipole(MpemModel, Vec<Channel>),
}

impl RigModel {
    /// The channels.
    pub fn channels(&self) -> &[Channel] {
        match self {
            Self::Windings(rig) => rig.channels(),
            Self::Multipole(_, channels) => channels,
        }
    }

    /// This model with channel `channel`'s limit set to `max_current` (A; 0: the channel
    /// failed, its current held at zero by [`RigModel::allocate`]).
    pub fn with_channel_limit(&self, channel: usize, max_current: f64) -> Result<Self, Error> {
        match self {
            Self::Windings(rig) => Ok(Self::Windings(
                rig.with_channel_limit(channel, max_current)?,
            )),
            Self::Multipole(model, channels) => {
                let mut channels = channels.clone();
                let slot = channels.get_mut(channel).ok_or(Error::OutOfRange {
                    name: "channel",
                    value: channel as f64,
                    expected: "an index below the number of channels",
                })?;
                let updated = Channel {
                    max_current,
                    ..*slot
                };
                updated.validate()?;
                *slot = updated;
                Ok(Self::Multipole(model.clone(), channels))
            }
        }
    }

    /// An MPEM model driven by `channels` (one per coil of `model`), both checked.
    pub fn multipole(model: MpemModel, channels: Vec<Channel>) -> Result<Self, Error> {
        model.validate()?;
        if channels.len() != model.coils.len() {
            return Err(Error::OutOfRange {
                name: "number of MPEM channels",
                value: channels.len() as f64,
                expected: "one per coil of the calibration",
            });
        }
        for c in &channels {
            c.validate()?;
        }
        Ok(Self::Multipole(model, channels))
    }

    /// The 8 x N actuation matrix (T/A, T/(A m)) at `point` (m, world).
    pub fn actuation_matrix(&self, point: &Vector3) -> Result<ActuationMatrix, Error> {
        match self {
            Self::Windings(rig) => rig.actuation_matrix(point),
            Self::Multipole(model, _) => model.actuation_matrix(point),
        }
    }

    /// The field and packed gradient (T, T/m) at `point` (m) of no current: the offset.
    pub fn offset(&self, point: &Vector3) -> Result<[f64; ACTUATION_ROWS], Error> {
        match self {
            Self::Windings(_) => Ok([0.0; ACTUATION_ROWS]),
            Self::Multipole(model, _) => model.offset_at(point),
        }
    }

    /// Field and packed gradient (T, T/m) at `point` (m) for `currents` (A), offset included.
    pub fn field_and_gradient(
        &self,
        point: &Vector3,
        currents: &[f64],
    ) -> Result<[f64; ACTUATION_ROWS], Error> {
        check_currents(currents, self.channels().len())?;
        let mut out = self.actuation_matrix(point)?.apply(currents);
        for (o, b) in out.iter_mut().zip(self.offset(point)?) {
            *o += b;
        }
        Ok(out)
    }

    /// [`allocate`] at `point` (m): the demand less the offset's field and gradient, within the
    /// channels' limits and `max_power` (W). The allocation's `field` and `gradient` are the
    /// coils' part (the offset not included).
    pub fn allocate(
        &self,
        point: &Vector3,
        field: &Vector3,
        gradient: GradientDemand,
        max_power: f64,
    ) -> Result<Allocation, Error> {
        let offset = self.offset(point)?;
        let field = field - Vector3::new(offset[0], offset[1], offset[2]);
        let gradient = match gradient {
            GradientDemand::Free => GradientDemand::Free,
            GradientDemand::Zero => {
                GradientDemand::Given([-offset[3], -offset[4], -offset[5], -offset[6], -offset[7]])
            }
            GradientDemand::Given(g) => GradientDemand::Given([
                g[0] - offset[3],
                g[1] - offset[4],
                g[2] - offset[5],
                g[3] - offset[6],
                g[4] - offset[7],
            ]),
        };
        let matrix = match (self, gradient) {
            (Self::Windings(rig), GradientDemand::Free) => rig.field_matrix(point)?,
            (Self::Multipole(model, _), GradientDemand::Free) => model.field_matrix(point)?,
            _ => self.actuation_matrix(point)?,
        };
        allocate(&matrix, self.channels(), &field, gradient, max_power)
    }
}
