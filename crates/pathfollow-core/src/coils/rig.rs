//! Any electromagnetic rig: `N` driver channels feeding circular windings of finite
//! cross-section placed anywhere, with the 8 x N actuation matrix of field and gradient per
//! ampere at any point.
//!
//! A **channel** is one driver (its current limit and the resistance it drives); a **winding**
//! is a circular coil of rectangular cross-section (mean radius, radial build, axial length,
//! turns) fed by one channel. Windings on the same channel are in series: the paper's Helmholtz
//! pair is one channel and two windings ([`CoilRig::helmholtz`]), an eight-coil rig is eight
//! channels of one winding each ([`CoilRig::eight_coil`]).
//!
//! The field of a winding is its cross-section's integral of the closed-form loop field
//! ([`super::loop_field_exact`]) by Gauss-Legendre quadrature over the radial build and the
//! axial length (a filament when both are zero); the gradient the same integral of the
//! differentiated Biot-Savart integrand ([`super::loop_field_gradient`]).
//!
//! The actuation matrix packs field and gradient as mag_manip does (Petruska's
//! `ElectromagnetCalibration::fieldAndGradientCurrentJacobian`, ETH MSRL Tesla framework,
//! `mpem/electromagnet_calibration.h`): rows `[Bx, By, Bz, dBx/dx, dBx/dy, dBx/dz, dBy/dy,
//! dBy/dz]`, the five independent entries of the symmetric traceless gradient of a current-free
//! field (`div B = 0`, `curl B = 0`). Everything is fixed-size: no heap.

use super::{CoilSystem, loop_field_exact, loop_field_gradient};
use crate::error::{finite, finite_vector, non_negative, positive, unit_vector};
use crate::math::Matrix3;
use crate::{Error, Vector3, math};

/// Most driver channels of a [`CoilRig`].
pub const MAX_CHANNELS: usize = 16;
/// Most windings of a [`CoilRig`].
pub const MAX_WINDINGS: usize = 32;
/// Rows of an [`ActuationMatrix`]: field (3) and the gradient's five independent entries.
pub const ACTUATION_ROWS: usize = 8;

/// One driver channel.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Channel {
    /// Largest current magnitude the driver delivers (A); 0 for a failed or disabled channel.
    pub max_current: f64,
    /// Resistance of the windings it drives in series (ohm), `> 0`: the allocation's weight
    /// (its dissipated power is `R I^2`).
    pub resistance: f64,
}

impl Channel {
    /// Checks the parameters.
    pub fn validate(&self) -> Result<(), Error> {
        non_negative("channel maximum current (A)", self.max_current)?;
        positive("channel resistance (ohm)", self.resistance)?;
        Ok(())
    }
}

/// A circular winding of rectangular cross-section.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Winding {
    /// Centre of the winding's mid-plane (m, world).
    pub centre: Vector3,
    /// Unit axis (world); a positive current circulates right-handedly about it.
    pub axis: Vector3,
    /// Mean radius (m), `> 0`.
    pub radius: f64,
    /// Turns, `> 0`.
    pub turns: f64,
    /// Radial build of the cross-section (m), `0 <= build < 2 radius`; 0: a thin shell.
    pub radial_build: f64,
    /// Axial length of the cross-section (m), `>= 0`; 0: a flat winding.
    pub axial_length: f64,
    /// Index of the channel that drives it.
    pub channel: usize,
}

impl Winding {
    /// A filament: `turns` turns of radius `radius` (m) at `centre` (m) about `axis`.
    pub fn filament(
        centre: Vector3,
        axis: Vector3,
        radius: f64,
        turns: f64,
        channel: usize,
    ) -> Self {
        Self {
            centre,
            axis,
            radius,
            turns,
            radial_build: 0.0,
            axial_length: 0.0,
            channel,
        }
    }

    /// Checks the parameters.
    pub fn validate(&self) -> Result<(), Error> {
        finite_vector("winding centre (m)", &self.centre)?;
        unit_vector("winding axis", &self.axis)?;
        positive("winding radius (m)", self.radius)?;
        positive("winding turns", self.turns)?;
        non_negative("winding radial build (m)", self.radial_build)?;
        if !(self.radial_build < 2.0 * self.radius) {
            return Err(Error::OutOfRange {
                name: "winding radial build (m)",
                value: self.radial_build,
                expected: "< twice the mean radius",
            });
        }
        non_negative("winding axial length (m)", self.axial_length)?;
        Ok(())
    }

    /// The filaments of the cross-section's Gauss-Legendre rule of `nodes` points per
    /// direction (one in a direction of zero extent): `(centre (m), radius (m), turns)`.
    fn filaments(
        &self,
        nodes: usize,
        mut each: impl FnMut(Vector3, f64, f64) -> Result<(), Error>,
    ) -> Result<(), Error> {
        let axis = self.axis / math::norm(&self.axis);
        let rule = |extent: f64| {
            if extent > 0.0 {
                gauss_legendre(nodes)
            } else {
                gauss_legendre(1)
            }
        };
        let (radial_nodes, radial_weights) = rule(self.radial_build);
        let (axial_nodes, axial_weights) = rule(self.axial_length);
        for (x, wx) in radial_nodes.iter().zip(radial_weights) {
            for (z, wz) in axial_nodes.iter().zip(axial_weights) {
                // The rule is on [-1, 1] (weights summing to 2): a quarter of the product of
                // weights is each filament's share of the turns.
                each(
                    self.centre + axis * (0.5 * z * self.axial_length),
                    self.radius + 0.5 * x * self.radial_build,
                    self.turns * 0.25 * wx * wz,
                )?;
            }
        }
        Ok(())
    }

    /// Fails when `point` (m) is inside the winding's cross-section (or on a filament's wire),
    /// where the model of filaments does not apply.
    fn outside(&self, point: &Vector3) -> Result<Vector3, Error> {
        let axis = self.axis / math::norm(&self.axis);
        let offset = point - self.centre;
        let z = offset.dot(&axis);
        let rho = math::norm(&(offset - axis * z));
        let radial = math::abs(rho - self.radius);
        if radial <= 0.5 * self.radial_build && math::abs(z) <= 0.5 * self.axial_length {
            return Err(Error::OutOfRange {
                name: "distance from the winding's cross-section (m)",
                value: 0.0,
                expected: "> 0 (the point is inside the winding)",
            });
        }
        Ok(axis)
    }

    /// Field per ampere (T/A) at `point` (m): the cross-section's integral of the loop field.
    pub fn field_per_ampere(
        &self,
        point: &Vector3,
        section_nodes: usize,
    ) -> Result<Vector3, Error> {
        let axis = self.outside(point)?;
        let mut field = Vector3::zeros();
        self.filaments(section_nodes, |centre, radius, turns| {
            field += loop_field_exact(&centre, &axis, radius, turns, point)?;
            Ok(())
        })?;
        Ok(field)
    }

    /// Gradient per ampere `dB_i/dp_j` (T/(A m)) at `point` (m), `gradient_nodes` trapezoid
    /// nodes per filament.
    pub fn gradient_per_ampere(
        &self,
        point: &Vector3,
        section_nodes: usize,
        gradient_nodes: u32,
    ) -> Result<Matrix3, Error> {
        let axis = self.outside(point)?;
        let mut gradient = Matrix3::zeros();
        self.filaments(section_nodes, |centre, radius, turns| {
            gradient += loop_field_gradient(&centre, &axis, radius, turns, point, gradient_nodes)?;
            Ok(())
        })?;
        Ok(gradient)
    }
}

/// Gauss-Legendre nodes and weights on `[-1, 1]` for 1-6 and 8 points (Abramowitz & Stegun,
/// Table 25.4); other counts take the next larger rule, at most 8.
fn gauss_legendre(points: usize) -> (&'static [f64], &'static [f64]) {
    const N1: ([f64; 1], [f64; 1]) = ([0.0], [2.0]);
    const N2: ([f64; 2], [f64; 2]) = (
        [-0.577_350_269_189_625_8, 0.577_350_269_189_625_8],
        [1.0, 1.0],
    );
    const N3: ([f64; 3], [f64; 3]) = (
        [-0.774_596_669_241_483_4, 0.0, 0.774_596_669_241_483_4],
        [0.555_555_555_555_555_6, 8.0 / 9.0, 0.555_555_555_555_555_6],
    );
    const N4: ([f64; 4], [f64; 4]) = (
        [
            -0.861_136_311_594_052_6,
            -0.339_981_043_584_856_3,
            0.339_981_043_584_856_3,
            0.861_136_311_594_052_6,
        ],
        [
            0.347_854_845_137_453_9,
            0.652_145_154_862_546_1,
            0.652_145_154_862_546_1,
            0.347_854_845_137_453_9,
        ],
    );
    const N5: ([f64; 5], [f64; 5]) = (
        [
            -0.906_179_845_938_664,
            -0.538_469_310_105_683_1,
            0.0,
            0.538_469_310_105_683_1,
            0.906_179_845_938_664,
        ],
        [
            0.236_926_885_056_189_1,
            0.478_628_670_499_366_5,
            0.568_888_888_888_888_9,
            0.478_628_670_499_366_5,
            0.236_926_885_056_189_1,
        ],
    );
    const N6: ([f64; 6], [f64; 6]) = (
        [
            -0.932_469_514_203_152,
            -0.661_209_386_466_264_5,
            -0.238_619_186_083_196_9,
            0.238_619_186_083_196_9,
            0.661_209_386_466_264_5,
            0.932_469_514_203_152,
        ],
        [
            0.171_324_492_379_170_3,
            0.360_761_573_048_138_6,
            0.467_913_934_572_691,
            0.467_913_934_572_691,
            0.360_761_573_048_138_6,
            0.171_324_492_379_170_3,
        ],
    );
    const N8: ([f64; 8], [f64; 8]) = (
        [
            -0.960_289_856_497_536_2,
            -0.796_666_477_413_626_7,
            -0.525_532_409_916_329,
            -0.183_434_642_495_649_8,
            0.183_434_642_495_649_8,
            0.525_532_409_916_329,
            0.796_666_477_413_626_7,
            0.960_289_856_497_536_2,
        ],
        [
            0.101_228_536_290_376_3,
            0.222_381_034_453_374_5,
            0.313_706_645_877_887_3,
            0.362_683_783_378_362,
            0.362_683_783_378_362,
            0.313_706_645_877_887_3,
            0.222_381_034_453_374_5,
            0.101_228_536_290_376_3,
        ],
    );
    match points {
        0 | 1 => (&N1.0, &N1.1),
        2 => (&N2.0, &N2.1),
        3 => (&N3.0, &N3.1),
        4 => (&N4.0, &N4.1),
        5 => (&N5.0, &N5.1),
        6 => (&N6.0, &N6.1),
        _ => (&N8.0, &N8.1),
    }
}

/// The gradient's five independent entries `[dBx/dx, dBx/dy, dBx/dz, dBy/dy, dBy/dz]` of
/// `gradient[(i, j)] = dB_i/dp_j` (T/m).
pub fn pack_gradient(gradient: &Matrix3) -> [f64; 5] {
    [
        gradient[(0, 0)],
        gradient[(0, 1)],
        gradient[(0, 2)],
        gradient[(1, 1)],
        gradient[(1, 2)],
    ]
}

/// The symmetric traceless gradient (T/m) of its five entries ([`pack_gradient`]).
pub fn unpack_gradient(packed: &[f64; 5]) -> Matrix3 {
    let [xx, xy, xz, yy, yz] = *packed;
    Matrix3::new(xx, xy, xz, xy, yy, yz, xz, yz, -(xx + yy))
}

/// The 8 x N actuation matrix at one point: column `k` is channel `k`'s field (T/A, rows 0-2)
/// and packed gradient (T/(A m), rows 3-7) per ampere.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ActuationMatrix {
    /// Column `k` for `k < channels`; the rest zero.
    pub columns: [[f64; ACTUATION_ROWS]; MAX_CHANNELS],
    /// Number of channels.
    pub channels: usize,
}

impl ActuationMatrix {
    /// A matrix of `channels` zero columns.
    pub fn zeros(channels: usize) -> Self {
        Self {
            columns: [[0.0; ACTUATION_ROWS]; MAX_CHANNELS],
            channels: channels.min(MAX_CHANNELS),
        }
    }

    /// Field and packed gradient (T, T/m) of `currents` (A, one per channel; extra ignored,
    /// missing zero).
    pub fn apply(&self, currents: &[f64]) -> [f64; ACTUATION_ROWS] {
        let mut out = [0.0; ACTUATION_ROWS];
        for (column, current) in self.columns[..self.channels].iter().zip(currents) {
            for (o, a) in out.iter_mut().zip(column) {
                *o += a * current;
            }
        }
        out
    }

    /// The field part (T) of [`ActuationMatrix::apply`].
    pub fn field(&self, currents: &[f64]) -> Vector3 {
        let out = self.apply(currents);
        Vector3::new(out[0], out[1], out[2])
    }

    /// The gradient part (T/m) of [`ActuationMatrix::apply`], as the full 3x3 matrix.
    pub fn gradient(&self, currents: &[f64]) -> Matrix3 {
        let out = self.apply(currents);
        unpack_gradient(&[out[3], out[4], out[5], out[6], out[7]])
    }
}

/// N channels and their windings.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CoilRig {
    windings: [Winding; MAX_WINDINGS],
    winding_count: usize,
    channels: [Channel; MAX_CHANNELS],
    channel_count: usize,
    /// Gauss-Legendre points per direction of a winding's cross-section (1-6, 8; default 4).
    pub section_nodes: usize,
    /// Trapezoid nodes per filament for the gradient (>= 3; default 64; see
    /// [`super::GRADIENT_NODES`]).
    pub gradient_nodes: u32,
}

const NO_WINDING: Winding = Winding {
    centre: Vector3::new(0.0, 0.0, 0.0),
    axis: Vector3::new(0.0, 0.0, 1.0),
    radius: 1.0,
    turns: 1.0,
    radial_build: 0.0,
    axial_length: 0.0,
    channel: 0,
};
const NO_CHANNEL: Channel = Channel {
    max_current: 0.0,
    resistance: 1.0,
};

impl CoilRig {
    /// A rig of `channels` and the `windings` they drive; fails on bad parameters, too many
    /// of either, a winding on a channel that does not exist or a channel without winding.
    pub fn new(channels: &[Channel], windings: &[Winding]) -> Result<Self, Error> {
        if channels.is_empty() || channels.len() > MAX_CHANNELS {
            return Err(Error::OutOfRange {
                name: "number of coil channels",
                value: channels.len() as f64,
                expected: "1 to 16",
            });
        }
        if windings.is_empty() || windings.len() > MAX_WINDINGS {
            return Err(Error::OutOfRange {
                name: "number of windings",
                value: windings.len() as f64,
                expected: "1 to 32",
            });
        }
        let mut rig = Self {
            windings: [NO_WINDING; MAX_WINDINGS],
            winding_count: windings.len(),
            channels: [NO_CHANNEL; MAX_CHANNELS],
            channel_count: channels.len(),
            section_nodes: 4,
            gradient_nodes: super::GRADIENT_NODES,
        };
        for (slot, channel) in rig.channels.iter_mut().zip(channels) {
            channel.validate()?;
            *slot = *channel;
        }
        for (slot, winding) in rig.windings.iter_mut().zip(windings) {
            winding.validate()?;
            if winding.channel >= channels.len() {
                return Err(Error::OutOfRange {
                    name: "winding channel",
                    value: winding.channel as f64,
                    expected: "an index below the number of channels",
                });
            }
            *slot = Winding {
                axis: winding.axis / math::norm(&winding.axis),
                ..*winding
            };
        }
        for k in 0..channels.len() {
            if !windings.iter().any(|w| w.channel == k) {
                return Err(Error::OutOfRange {
                    name: "windings on a channel",
                    value: 0.0,
                    expected: "at least one winding on every channel",
                });
            }
        }
        Ok(rig)
    }

    /// The paper's three Helmholtz pairs as a rig: channel `k` drives the two filament windings
    /// of pair `k` at `centre +- R/2` along world axis `k` (the same loops as
    /// [`CoilSystem::field_per_ampere_matrix`]), with the pair's current limit and resistance.
    pub fn helmholtz(system: &CoilSystem) -> Result<Self, Error> {
        system.validate()?;
        let mut channels = [NO_CHANNEL; 3];
        let mut windings = [NO_WINDING; 6];
        for (k, pair) in system.pairs.iter().enumerate() {
            channels[k] = Channel {
                max_current: pair.max_current,
                resistance: pair.resistance,
            };
            let mut axis = Vector3::zeros();
            axis[k] = 1.0;
            for (j, side) in [1.0, -1.0].into_iter().enumerate() {
                windings[2 * k + j] = Winding::filament(
                    system.centre + axis * (0.5 * side * pair.radius),
                    axis,
                    pair.radius,
                    pair.turns,
                    k,
                );
            }
        }
        Self::new(&channels, &windings)
    }

    /// An eight-coil rig in the OctoMag arrangement (Kummer et al., "OctoMag: an
    /// electromagnetic system for 5-DOF wireless micromanipulation", IEEE T-RO 26(6),
    /// 1006-1017, 2010, Fig. 2): four coils in the horizontal plane through the workspace
    /// centre at azimuths 0, 90, 180, 270 deg and four below it, tilted 45 deg up towards the
    /// centre, at azimuths 45, 135, 225, 315 deg, every axis through the centre (the world
    /// origin). The arrangement is recalled from that paper, not checked against its text or
    /// figures (neither could be read here; the public calibrations of ETH's `mag_manip` carry
    /// fitted multipole sources, not coil geometry, so they do not settle it either): treat it
    /// as an eight-coil rig *in the manner of* OctoMag, not as its drawing. OctoMag's
    /// electromagnets have soft-iron cores that this air-core model does not have; the windings
    /// are assumed: mean radius 40 mm, 20 mm radial build, 60 mm long, 500
    /// turns, the winding's centre 110 mm from the workspace centre (its face at 80 mm),
    /// 2.2 ohm (500 turns of 1 mm^2 copper), 8 A drivers. One coil gives 0.35 mT/A at the
    /// centre; the eight together any 3 mT field with under 4 A per coil.
    pub fn eight_coil() -> Self {
        const DISTANCE: f64 = 0.110;
        let mut windings = [NO_WINDING; MAX_WINDINGS];
        let mut channels = [NO_CHANNEL; MAX_CHANNELS];
        let tilt = core::f64::consts::FRAC_PI_4;
        for (k, (winding, channel)) in windings.iter_mut().zip(&mut channels).take(8).enumerate() {
            *channel = Channel {
                max_current: 8.0,
                resistance: 2.2,
            };
            let lower = k >= 4;
            let azimuth = core::f64::consts::FRAC_PI_2 * (k % 4) as f64
                + if lower {
                    core::f64::consts::FRAC_PI_4
                } else {
                    0.0
                };
            let elevation = if lower { -tilt } else { 0.0 };
            let (sa, ca) = math::sin_cos(azimuth);
            let (se, ce) = math::sin_cos(elevation);
            let outward = Vector3::new(ce * ca, ce * sa, se);
            *winding = Winding {
                centre: outward * DISTANCE,
                // The axis points from the coil to the centre: a positive current pushes
                // field into the workspace.
                axis: -outward,
                radius: 0.040,
                turns: 500.0,
                radial_build: 0.020,
                axial_length: 0.060,
                channel: k,
            };
        }
        // Valid by construction (a test passes it through `CoilRig::new`).
        Self {
            windings,
            winding_count: 8,
            channels,
            channel_count: 8,
            section_nodes: 4,
            gradient_nodes: super::GRADIENT_NODES,
        }
    }

    /// The channels.
    pub fn channels(&self) -> &[Channel] {
        &self.channels[..self.channel_count]
    }

    /// A rig exactly as [`CoilRig::channels`], [`CoilRig::windings`] and the quadrature fields
    /// of another describe it (a saved or pickled rig): checked as by [`CoilRig::new`], but
    /// the axes kept bit for bit (each must be unit within `1e-12`) instead of normalised.
    pub fn from_parts(
        channels: &[Channel],
        windings: &[Winding],
        section_nodes: usize,
        gradient_nodes: u32,
    ) -> Result<Self, Error> {
        let mut rig = Self::new(channels, windings)?;
        for (slot, w) in rig.windings.iter_mut().zip(windings) {
            let norm = math::norm(&w.axis);
            if !((norm - 1.0).abs() <= 1e-12) {
                return Err(Error::OutOfRange {
                    name: "norm of a restored winding's axis",
                    value: norm,
                    expected: "1 within 1e-12",
                });
            }
            slot.axis = w.axis;
        }
        rig.section_nodes = section_nodes;
        rig.gradient_nodes = gradient_nodes;
        rig.check_quadrature()?;
        Ok(rig)
    }

    /// The windings.
    pub fn windings(&self) -> &[Winding] {
        &self.windings[..self.winding_count]
    }

    /// This rig with channel `channel`'s limit set to `max_current` (A; 0: the channel failed).
    pub fn with_channel_limit(&self, channel: usize, max_current: f64) -> Result<Self, Error> {
        if channel >= self.channel_count {
            return Err(Error::OutOfRange {
                name: "channel",
                value: channel as f64,
                expected: "an index below the number of channels",
            });
        }
        non_negative("channel maximum current (A)", max_current)?;
        let mut rig = *self;
        rig.channels[channel].max_current = max_current;
        Ok(rig)
    }

    fn check_quadrature(&self) -> Result<(), Error> {
        if self.section_nodes == 0 || self.section_nodes > 8 {
            return Err(Error::OutOfRange {
                name: "cross-section quadrature nodes",
                value: self.section_nodes as f64,
                expected: "1 to 8",
            });
        }
        if self.gradient_nodes < 3 {
            return Err(Error::OutOfRange {
                name: "gradient quadrature nodes",
                value: f64::from(self.gradient_nodes),
                expected: ">= 3",
            });
        }
        Ok(())
    }

    /// The field-per-ampere columns (T/A) at `point` (m, world), without the gradient (the
    /// closed form only: ~10 times cheaper than [`CoilRig::actuation_matrix`]).
    pub fn field_matrix(&self, point: &Vector3) -> Result<ActuationMatrix, Error> {
        finite_vector("field point (m)", point)?;
        self.check_quadrature()?;
        let mut matrix = ActuationMatrix::zeros(self.channel_count);
        for winding in self.windings() {
            let b = winding.field_per_ampere(point, self.section_nodes)?;
            let column = &mut matrix.columns[winding.channel];
            for i in 0..3 {
                column[i] += b[i];
            }
        }
        Ok(matrix)
    }

    /// The 8 x N actuation matrix (T/A, T/(A m)) at `point` (m, world).
    pub fn actuation_matrix(&self, point: &Vector3) -> Result<ActuationMatrix, Error> {
        let mut matrix = self.field_matrix(point)?;
        for winding in self.windings() {
            let g = pack_gradient(&winding.gradient_per_ampere(
                point,
                self.section_nodes,
                self.gradient_nodes,
            )?);
            let column = &mut matrix.columns[winding.channel];
            for i in 0..5 {
                column[3 + i] += g[i];
            }
        }
        Ok(matrix)
    }

    /// The field (T) at `point` (m) for `currents` (A, one per channel).
    pub fn field(&self, point: &Vector3, currents: &[f64]) -> Result<Vector3, Error> {
        self.check_currents(currents)?;
        Ok(self.field_matrix(point)?.field(currents))
    }

    /// The gradient `dB_i/dp_j` (T/m) at `point` (m) for `currents` (A, one per channel).
    pub fn gradient(&self, point: &Vector3, currents: &[f64]) -> Result<Matrix3, Error> {
        self.check_currents(currents)?;
        Ok(self.actuation_matrix(point)?.gradient(currents))
    }

    fn check_currents(&self, currents: &[f64]) -> Result<(), Error> {
        check_currents(currents, self.channel_count)
    }
}

/// One finite current (A) per channel of a rig with `channel_count` channels.
pub(crate) fn check_currents(currents: &[f64], channel_count: usize) -> Result<(), Error> {
    if currents.len() != channel_count {
        return Err(Error::OutOfRange {
            name: "number of currents",
            value: currents.len() as f64,
            expected: "one per channel",
        });
    }
    for &c in currents {
        finite("coil current (A)", c)?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gauss_legendre_rules_integrate_their_polynomials_exactly() {
        for points in [1, 2, 3, 4, 5, 6, 8] {
            let (x, w) = gauss_legendre(points);
            assert_eq!(x.len(), points);
            // Exact for degree 2n - 1: int_{-1}^{1} t^d dt = 2/(d+1) for even d, 0 for odd.
            for degree in 0..(2 * points) {
                let sum: f64 = x
                    .iter()
                    .zip(w)
                    .map(|(x, w)| w * x.powi(degree as i32))
                    .sum();
                let exact = if degree % 2 == 0 {
                    2.0 / (degree as f64 + 1.0)
                } else {
                    0.0
                };
                assert!(
                    (sum - exact).abs() < 1e-15,
                    "{points} points, degree {degree}: {sum}"
                );
            }
        }
    }
}
