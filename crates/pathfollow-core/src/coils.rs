//! Three orthogonal Helmholtz coil pairs (paper section IV, Fig. 2; `docs/equations.md`,
//! section 7): field per ampere at the centre from the geometry, the off-centre field by
//! Biot-Savart on circular loops, currents for a desired field, and the drivers' current and
//! voltage limits at the rotating frequency.
//!
//! Pair `k` (`k = 0, 1, 2` for world `x, y, z`) is two coaxial circular coils of radius `R`,
//! `N` turns each, on the axis through [`CoilSystem::centre`] along world axis `k`, at `+-R/2`
//! (the Helmholtz spacing), in series. A driver delivers current up to `max_current` and voltage
//! up to `max_voltage`; at angular frequency `omega` a sinusoidal current of amplitude `I` needs
//! `V = sqrt(R^2 + (omega L)^2) I`.
//!
//! **Saturation is reported, not hidden.** When the demanded field needs more than a limit
//! allows on any axis, [`CoilSystem::command`] scales the *whole* field vector by the largest
//! factor `s < 1` that satisfies every limit, so the field keeps its direction (what matters
//! for steering) and loses magnitude, and it flags each axis and limit that was exceeded.

pub mod allocation;
#[cfg(feature = "std")]
pub mod calibration;
#[cfg(feature = "std")]
pub mod calibration_grid;
#[cfg(feature = "std")]
pub mod fit;
mod gradient;
#[cfg(feature = "alloc")]
pub mod mpem;
pub mod rig;
pub use allocation::{Allocation, GivenUp, GradientDemand, allocate, field_inverse};
#[cfg(feature = "std")]
pub use calibration::CoilCalibration;
#[cfg(feature = "std")]
pub use calibration_grid::CalibrationGrid;
#[cfg(feature = "std")]
pub use fit::{
    ChannelFit, Expansion, FitOptions, FitReport, MpemFit, SourceSpec, fit_mpem, harmonic_sources,
    rig_sources,
};
pub use gradient::{CoilErrors, GRADIENT_NODES, loop_field_gradient};
#[cfg(feature = "alloc")]
pub use mpem::{MpemModel, MultipoleSource, RigModel};
pub use rig::{ActuationMatrix, Channel, CoilRig, Winding};

use crate::error::{finite, finite_vector, positive};
use crate::math::Matrix3;
use crate::{Error, Vector3, math};
use core::f64::consts::PI;

pub use crate::math::MU0;

/// `(4/5)^(3/2)`: the Helmholtz pair's centre field is `(4/5)^(3/2) mu0 N I / R`.
pub const HELMHOLTZ_FACTOR: f64 = 0.715_541_752_799_933_2;

/// One Helmholtz pair and its driver.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CoilPair {
    /// Coil radius `R` (m); the two coils are `R` apart.
    pub radius: f64,
    /// Turns per coil `N`.
    pub turns: f64,
    /// Resistance of the pair in series (ohm).
    pub resistance: f64,
    /// Inductance of the pair in series (H).
    pub inductance: f64,
    /// Largest current the driver delivers (A, amplitude).
    pub max_current: f64,
    /// Largest voltage the driver applies (V, amplitude).
    pub max_voltage: f64,
}

impl CoilPair {
    /// Checks every parameter.
    pub fn validate(&self) -> Result<(), Error> {
        positive("coil radius (m)", self.radius)?;
        positive("coil turns", self.turns)?;
        positive("coil resistance (ohm)", self.resistance)?;
        finite("coil inductance (H)", self.inductance)?;
        if !(self.inductance >= 0.0) {
            return Err(Error::OutOfRange {
                name: "coil inductance (H)",
                value: self.inductance,
                expected: ">= 0",
            });
        }
        positive("coil maximum current (A)", self.max_current)?;
        positive("coil maximum voltage (V)", self.max_voltage)?;
        Ok(())
    }

    /// Field per ampere at the pair's centre (T/A): `(4/5)^(3/2) mu0 N / R`.
    pub fn field_per_ampere(&self) -> f64 {
        HELMHOLTZ_FACTOR * MU0 * self.turns / self.radius
    }

    /// Impedance magnitude `sqrt(R^2 + (2 pi f L)^2)` (ohm) at frequency `frequency` (Hz).
    pub fn impedance(&self, frequency: f64) -> f64 {
        math::hypot(self.resistance, 2.0 * PI * frequency * self.inductance)
    }

    /// Largest current amplitude (A) at `frequency` (Hz): the current limit, or the voltage
    /// limit over the impedance when that is lower.
    pub fn available_current(&self, frequency: f64) -> f64 {
        self.max_current
            .min(self.max_voltage / self.impedance(frequency))
    }
}

/// Which limits the demanded field exceeded, per axis (`x, y, z`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Saturation {
    /// The demanded current exceeded `max_current` on that axis.
    pub current: [bool; 3],
    /// The demanded voltage exceeded `max_voltage` on that axis.
    pub voltage: [bool; 3],
}

impl Saturation {
    /// Whether any limit was exceeded.
    pub fn any(&self) -> bool {
        self.current.iter().chain(self.voltage.iter()).any(|&x| x)
    }
}

/// The coils' answer to a field demand.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CoilCommand {
    /// Currents (A) per pair, after scaling.
    pub currents: Vector3,
    /// Voltage amplitudes (V) per pair for those currents at the frequency given,
    /// `sqrt(R^2 + (omega L)^2) |I|`.
    pub voltages: Vector3,
    /// The field delivered at the target point (T, world): `scale` times the demand.
    pub field: Vector3,
    /// The factor (in `(0, 1]`) applied to the demanded field; 1 when no limit is hit.
    pub scale: f64,
    /// Which limits the unscaled demand exceeded.
    pub saturation: Saturation,
}

/// Three orthogonal Helmholtz pairs.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CoilSystem {
    /// The pairs along world `x`, `y`, `z`.
    pub pairs: [CoilPair; 3],
    /// Common centre of the pairs (m, world): the workspace centre.
    pub centre: Vector3,
    /// Quadrature nodes per loop for the Biot-Savart field, or 0 (the default) for the closed
    /// form of [`loop_field_exact`] (complete elliptic integrals, exact to rounding anywhere off
    /// the wire, ~15 times cheaper than 64 nodes). The trapezoid rule on a circle converges
    /// geometrically, as `exp(-N acosh(chi))` with `chi = (R^2 + rho^2 + z^2) / (2 R rho)` for
    /// a point at `(rho, z)` from a loop: 64 nodes give ~1e-19 relative error at half the
    /// smallest radius from the centre and ~1e-6 within 20 % of a winding.
    pub quadrature_nodes: u32,
}

impl Default for CoilSystem {
    /// Assumed nested pairs (the paper gives no coil data): radii 70, 85 and 100 mm with 140,
    /// 170 and 200 turns, so each gives the notes' ~1.8 mT/A at the centre (1.798 mT/A);
    /// wound with 1 mm copper wire: resistances 2.6, 3.9, 5.4 ohm (21 mohm/m over
    /// `2 N 2 pi R` of wire); inductances 10.6, 19.6, 32.7 mH of each pair in series, from
    /// [`helmholtz_pair_inductance`] with the winding's cross-section `N` mm^2 (1 mm wire in
    /// square packing, radius `sqrt(N / pi)` = 6.7, 7.4, 8.0 mm): the mutual term between the
    /// two coils of a pair adds 14-15 % to their self-inductances; drivers of 3 A and 24 V
    /// (current-limited up to ~20 Hz: at 3 Hz the largest `omega L` is 0.6 ohm against 5.4 ohm
    /// of resistance). The workspace centre is the world origin.
    fn default() -> Self {
        let pair = |radius: f64, turns: f64, resistance: f64| CoilPair {
            radius,
            turns,
            resistance,
            inductance: helmholtz_pair_inductance(
                radius,
                turns,
                math::sqrt(turns / PI) * WIRE_DIAMETER,
            ),
            max_current: 3.0,
            max_voltage: 24.0,
        };
        Self {
            pairs: [
                pair(0.070, 140.0, 2.6),
                pair(0.085, 170.0, 3.9),
                pair(0.100, 200.0, 5.4),
            ],
            centre: Vector3::zeros(),
            quadrature_nodes: 0,
        }
    }
}

/// Wire diameter (m) of the default coils.
const WIRE_DIAMETER: f64 = 1e-3;

/// Complete elliptic integrals of the first and second kind `(K(m), E(m))` of parameter
/// `m = k^2` in `[0, 1)`, by the arithmetic-geometric mean (`agm_elliptic`, the one
/// implementation behind this and [`loop_field_exact`]).
pub fn elliptic_integrals(m: f64) -> Result<(f64, f64), Error> {
    finite("elliptic parameter m", m)?;
    if !(0.0..1.0).contains(&m) {
        return Err(Error::OutOfRange {
            name: "elliptic parameter m",
            value: m,
            expected: "in [0, 1)",
        });
    }
    let (k, k_minus_e) = agm_elliptic(m, math::sqrt(1.0 - m));
    Ok((k, k - k_minus_e))
}

/// `(K(m), K(m) - E(m))` for `m = k^2` in `[0, 1)` given with its complement's root
/// `k' = sqrt(1 - m)` (the caller passes both so that neither loses digits: near a winding `k'`
/// is a ratio of distances, not `sqrt(1 - m)`). The arithmetic-geometric mean with `a0 = 1`,
/// `b0 = k'`, `c0 = k` (Abramowitz & Stegun 17.6): `K = pi / (2 a_N)`,
/// `K - E = K sum 2^(n-1) c_n^2`, with `c_(n+1) = c_n^2 / (4 a_(n+1))` so that the sum has no
/// cancellation. Converges quadratically: at most 12 iterations reach rounding for
/// `k' >= 1e-9`. The one implementation behind [`elliptic_integrals`] (the mutual
/// inductance) and [`loop_field_exact`].
fn agm_elliptic(m: f64, k_prime: f64) -> (f64, f64) {
    let (mut a, mut b) = (1.0, k_prime);
    let mut c2 = m;
    let mut sum = 0.5 * c2;
    let mut power = 0.5;
    for _ in 0..12 {
        let next = 0.5 * (a + b);
        b = math::sqrt(a * b);
        c2 = c2 * c2 / (16.0 * next * next);
        power *= 2.0;
        sum += power * c2;
        a = next;
        if c2 < 1e-34 {
            break;
        }
    }
    let k = PI / (2.0 * a);
    (k, k * sum)
}

/// Mutual inductance (H) of two coaxial circular loops of radii `radius_1`, `radius_2` (m) whose
/// planes are `distance` (m) apart: Maxwell's closed form of Neumann's integral,
/// `M = mu0 sqrt(r1 r2) ((2/k - k) K(k^2) - (2/k) E(k^2))`,
/// `k^2 = 4 r1 r2 / ((r1 + r2)^2 + d^2)`.
pub fn coaxial_mutual_inductance(
    radius_1: f64,
    radius_2: f64,
    distance: f64,
) -> Result<f64, Error> {
    positive("loop radius (m)", radius_1)?;
    positive("loop radius (m)", radius_2)?;
    finite("loop distance (m)", distance)?;
    let sum = radius_1 + radius_2;
    let m = 4.0 * radius_1 * radius_2 / (sum * sum + distance * distance);
    let (k_integral, e_integral) = elliptic_integrals(m)?;
    let k = math::sqrt(m);
    Ok(MU0 * math::sqrt(radius_1 * radius_2) * ((2.0 / k - k) * k_integral - 2.0 / k * e_integral))
}

/// Inductance (H) of a Helmholtz pair in series: two coils of `turns` turns and mean radius
/// `radius` (m), a radius apart, each wound in a bundle of circular cross-section of radius
/// `winding_radius` (m): `2 (L_self + M)` with the self-inductance of a circular coil of
/// circular section and uniform current density, `mu0 N^2 R (ln(8 R / a) - 7/4)` (Maxwell;
/// Rosa & Grover, Bull. Bur. Stand. 8 (1912), valid for `a << R`), and the mutual inductance of
/// the two mean loops, `N^2` [`coaxial_mutual_inductance`]`(R, R, R)` (the bundles' finite
/// section changes it by `O(a^2 / R^2)`). Non-physical input gives 0 (validated by the caller).
pub fn helmholtz_pair_inductance(radius: f64, turns: f64, winding_radius: f64) -> f64 {
    let self_inductance =
        MU0 * turns * turns * radius * (math::ln(8.0 * radius / winding_radius) - 1.75);
    let mutual = coaxial_mutual_inductance(radius, radius, radius).unwrap_or(0.0) * turns * turns;
    2.0 * (self_inductance + mutual)
}

/// Checks the input of a loop's quadrature and returns two unit vectors spanning the loop's
/// plane (`u`, `v = n x u`) and the angle step (rad) of `nodes` nodes.
pub(crate) fn loop_quadrature(
    centre: &Vector3,
    normal: &Vector3,
    radius: f64,
    ampere_turns: f64,
    point: &Vector3,
    nodes: u32,
) -> Result<(Vector3, Vector3, f64), Error> {
    finite_vector("loop centre (m)", centre)?;
    let n = crate::error::unit_vector("loop normal", normal)?;
    positive("loop radius (m)", radius)?;
    finite("loop current (A)", ampere_turns)?;
    finite_vector("field point (m)", point)?;
    if nodes < 3 {
        return Err(Error::OutOfRange {
            name: "quadrature nodes",
            value: f64::from(nodes),
            expected: ">= 3",
        });
    }
    let u = math::orthogonal_unit(&n);
    Ok((u, n.cross(&u), 2.0 * PI / f64::from(nodes)))
}

/// The offset (m) of `point` from the winding node at `centre + radial * radius` and its
/// squared length (m^2); fails on the wire, where the Biot-Savart integrand is singular.
pub(crate) fn from_winding(
    point: &Vector3,
    centre: &Vector3,
    radial: &Vector3,
    radius: f64,
) -> Result<(Vector3, f64), Error> {
    let r = point - (centre + radial * radius);
    let d2 = r.dot(&r);
    if !(d2 > (1e-9 * radius) * (1e-9 * radius)) {
        return Err(Error::OutOfRange {
            name: "distance from the winding (m)",
            value: math::sqrt(d2),
            expected: "> 0 (the field is singular on the wire)",
        });
    }
    Ok((r, d2))
}

/// Field (T) at `point` of a circular loop of `radius` (m) centred at `centre` with unit normal
/// `normal` (current right-handed about it) carrying `ampere_turns` (A), by Biot-Savart
/// `B = mu0 I / (4 pi) oint dl x (p - l) / |p - l|^3`, trapezoid rule on `nodes` equally spaced
/// angles. Fails on bad input or a point on the winding.
pub fn loop_field(
    centre: &Vector3,
    normal: &Vector3,
    radius: f64,
    ampere_turns: f64,
    point: &Vector3,
    nodes: u32,
) -> Result<Vector3, Error> {
    let (u, v, step) = loop_quadrature(centre, normal, radius, ampere_turns, point, nodes)?;
    let (step_sin, step_cos) = math::sin_cos(step);
    let mut sum = Vector3::zeros();
    let (mut s, mut c) = (0.0, 1.0);
    for j in 0..nodes {
        // The node angles by rotation from the previous node, re-seeded exactly every 16 nodes:
        // the rounding stays below ~4e-15, and a matrix of six loops costs a few `sin_cos`
        // instead of 384 (the simulation recomputes two matrices per camera frame).
        // (Not `is_multiple_of`: the core's no_std subset builds with Rust 1.85, for the firmware.)
        if j.checked_rem(16) == Some(0) {
            (s, c) = math::sin_cos(step * f64::from(j));
        } else {
            (s, c) = (s * step_cos + c * step_sin, c * step_cos - s * step_sin);
        }
        let radial = u * c + v * s;
        let tangent = v * c - u * s;
        let (r, d2) = from_winding(point, centre, &radial, radius)?;
        sum += tangent.cross(&r) / (d2 * math::sqrt(d2));
    }
    Ok(sum * (MU0 * ampere_turns / (4.0 * PI) * radius * step))
}

/// Field (T) at `point` of a circular loop of `radius` (m) centred at `centre` with unit normal
/// `normal` (current right-handed about it) carrying `ampere_turns` (A), in closed form: with
/// `(rho, z)` the point's cylindrical coordinates about the loop, `alpha^2 = (R - rho)^2 + z^2`,
/// `beta^2 = (R + rho)^2 + z^2`, `k^2 = 1 - alpha^2 / beta^2` and `C = mu0 I / pi` (Simpson et
/// al., "Simple analytic expressions for the magnetic field of a circular current loop", 2001):
/// `B_z = C / (2 alpha^2 beta) ((R^2 - r^2) E + alpha^2 K)` and
/// `B_rho = C z / (2 alpha^2 beta rho) ((R^2 + r^2) E - alpha^2 K)`, `r^2 = rho^2 + z^2`.
/// `K(k)` and `E(k)` come from the arithmetic-geometric mean (`agm_elliptic`), which also
/// gives `K - E` as a sum of positive terms; `B_rho` is evaluated as `2 R rho E - alpha^2 (K - E)` so that it keeps its
/// absolute accuracy as `rho -> 0` (on the axis it is 0). Fails on bad input or a point on the
/// winding.
pub fn loop_field_exact(
    centre: &Vector3,
    normal: &Vector3,
    radius: f64,
    ampere_turns: f64,
    point: &Vector3,
) -> Result<Vector3, Error> {
    finite_vector("loop centre (m)", centre)?;
    let n = crate::error::unit_vector("loop normal", normal)?;
    positive("loop radius (m)", radius)?;
    finite("loop current (A)", ampere_turns)?;
    finite_vector("field point (m)", point)?;
    let offset = point - centre;
    let z = offset.dot(&n);
    let radial = offset - n * z;
    let rho = math::norm(&radial);
    let a = radius;
    let alpha2 = (a - rho) * (a - rho) + z * z;
    if !(alpha2 > (1e-9 * radius) * (1e-9 * radius)) {
        return Err(Error::OutOfRange {
            name: "distance from the winding (m)",
            value: math::sqrt(alpha2),
            expected: "> 0 (the field is singular on the wire)",
        });
    }
    let beta2 = (a + rho) * (a + rho) + z * z;
    let beta = math::sqrt(beta2);
    let (k, k_minus_e) = agm_elliptic(4.0 * a * rho / beta2, math::sqrt(alpha2) / beta);
    let e = k - k_minus_e;
    let r2 = rho * rho + z * z;
    let c = MU0 * ampere_turns / PI;
    let b_z = c / (2.0 * alpha2 * beta) * ((a * a - r2) * e + alpha2 * k);
    // (R^2 + r^2) E - alpha^2 K = 2 R rho E - alpha^2 (K - E): both terms O(rho).
    let b_radial = if rho > 0.0 {
        radial
            * (c * z / (2.0 * alpha2 * beta * rho * rho) * (2.0 * a * rho * e - alpha2 * k_minus_e))
    } else {
        Vector3::zeros()
    };
    Ok(n * b_z + b_radial)
}

impl CoilSystem {
    /// Checks every pair and the quadrature.
    pub fn validate(&self) -> Result<(), Error> {
        for pair in &self.pairs {
            pair.validate()?;
        }
        finite_vector("coil system centre (m)", &self.centre)?;
        if self.quadrature_nodes != 0 && self.quadrature_nodes < 3 {
            return Err(Error::OutOfRange {
                name: "quadrature nodes",
                value: f64::from(self.quadrature_nodes),
                expected: ">= 3",
            });
        }
        Ok(())
    }

    /// Field per ampere of each pair at the centre (T/A), the closed form.
    pub fn centre_field_per_ampere(&self) -> Vector3 {
        Vector3::new(
            self.pairs[0].field_per_ampere(),
            self.pairs[1].field_per_ampere(),
            self.pairs[2].field_per_ampere(),
        )
    }

    /// Field (T) at `point` (m, world) of pair `axis` (0, 1, 2) carrying 1 A, by Biot-Savart.
    pub fn pair_field_per_ampere(&self, axis: usize, point: &Vector3) -> Result<Vector3, Error> {
        let pair = self.pairs.get(axis).ok_or(Error::OutOfRange {
            name: "coil axis",
            value: axis as f64,
            expected: "0, 1 or 2",
        })?;
        let mut normal = Vector3::zeros();
        normal[axis] = 1.0;
        let offset = normal * (0.5 * pair.radius);
        let field = |centre: Vector3| match self.quadrature_nodes {
            0 => loop_field_exact(&centre, &normal, pair.radius, pair.turns, point),
            nodes => loop_field(&centre, &normal, pair.radius, pair.turns, point, nodes),
        };
        let near = field(self.centre + offset)?;
        let far = field(self.centre - offset)?;
        Ok(near + far)
    }

    /// The 3x3 field-per-ampere matrix at `point` (T/A): column `k` is the field of pair `k`
    /// at 1 A, by Biot-Savart. At the centre it is diagonal with the closed-form entries.
    pub fn field_per_ampere_matrix(&self, point: &Vector3) -> Result<Matrix3, Error> {
        self.validate()?;
        Ok(Matrix3::from_columns(&[
            self.pair_field_per_ampere(0, point)?,
            self.pair_field_per_ampere(1, point)?,
            self.pair_field_per_ampere(2, point)?,
        ]))
    }

    /// The field (T, world) at `point` (m) for `currents` (A) in the three pairs.
    pub fn field(&self, point: &Vector3, currents: &Vector3) -> Result<Vector3, Error> {
        finite_vector("coil currents (A)", currents)?;
        Ok(self.field_per_ampere_matrix(point)? * currents)
    }

    /// Largest rotating-field amplitude (T) available in every plane at `frequency` (Hz): a field
    /// rotating in an arbitrary plane needs every axis at full amplitude at some instant, so the
    /// weakest axis sets it (centre field per ampere times available current).
    pub fn max_rotating_field(&self, frequency: f64) -> f64 {
        self.pairs
            .iter()
            .map(|p| p.field_per_ampere() * p.available_current(frequency))
            .fold(f64::INFINITY, f64::min)
    }

    /// Currents for the field `desired` (T, world) at the centre (`at = None`, closed-form
    /// diagonal field per ampere) or at a point (`Some(point)`, solving the Biot-Savart 3x3
    /// field-per-ampere matrix there), with the voltage estimated at `frequency` (Hz) as if each
    /// instantaneous current were the amplitude of a sinusoid at that frequency (exact for the
    /// rotating part of the field, conservative for its slowly varying steering part).
    /// Saturation scales the whole field and is reported (see the module doc).
    pub fn command(
        &self,
        desired: &Vector3,
        frequency: f64,
        at: Option<&Vector3>,
    ) -> Result<CoilCommand, Error> {
        finite_vector("desired field (T)", desired)?;
        finite("field frequency (Hz)", frequency)?;
        self.validate()?;
        let demand = match at {
            None => desired.component_div(&self.centre_field_per_ampere()),
            Some(point) => {
                let matrix = self.field_per_ampere_matrix(point)?;
                matrix.try_inverse().ok_or(Error::OutOfRange {
                    name: "field-per-ampere matrix determinant",
                    value: matrix.determinant(),
                    expected: "non-zero (the pairs cannot reach every field direction there)",
                })? * desired
            }
        };
        Ok(self.limits(frequency).command(desired, &demand))
    }

    /// Currents for the field `desired` (T) from a fitted [`CoilCalibration`] (`I = G^-1 (B -
    /// b0)`) within these drivers' limits at `frequency` (Hz), saturation scaled and reported
    /// as in [`CoilSystem::command`].
    #[cfg(feature = "std")]
    pub fn command_calibrated(
        &self,
        calibration: &CoilCalibration,
        desired: &Vector3,
        frequency: f64,
    ) -> Result<CoilCommand, Error> {
        finite("field frequency (Hz)", frequency)?;
        self.validate()?;
        calibration.command(&self.limits(frequency), desired)
    }

    /// [`CoilSystem::command`] with a position-dependent calibration at `position` (m): the
    /// currents from [`CalibrationGrid::command`], these drivers' limits at `frequency` (Hz).
    #[cfg(feature = "std")]
    pub fn command_calibrated_at(
        &self,
        grid: &CalibrationGrid,
        desired: &Vector3,
        frequency: f64,
        position: &Vector3,
    ) -> Result<CoilCommand, Error> {
        finite("field frequency (Hz)", frequency)?;
        self.validate()?;
        grid.command(&self.limits(frequency), desired, position)
    }

    /// The drivers' limits at `frequency` (Hz), precomputed for [`DriverLimits::command`]: a
    /// fast loop that commands the coils thousands of times per second at one frequency then
    /// skips the validation and the impedances of [`CoilSystem::command`]. Call
    /// [`CoilSystem::validate`] once before.
    pub fn limits(&self, frequency: f64) -> DriverLimits {
        let impedance = [
            self.pairs[0].impedance(frequency),
            self.pairs[1].impedance(frequency),
            self.pairs[2].impedance(frequency),
        ];
        DriverLimits {
            impedance,
            max_current: [
                self.pairs[0].max_current,
                self.pairs[1].max_current,
                self.pairs[2].max_current,
            ],
            max_voltage: [
                self.pairs[0].max_voltage,
                self.pairs[1].max_voltage,
                self.pairs[2].max_voltage,
            ],
        }
    }
}

/// Current and voltage limits of the three drivers at one frequency, with the pairs'
/// impedances there ([`CoilSystem::limits`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DriverLimits {
    /// Impedance magnitude `sqrt(R^2 + (omega L)^2)` (ohm) of each pair.
    pub impedance: [f64; 3],
    /// Largest current (A) of each driver.
    pub max_current: [f64; 3],
    /// Largest voltage (V) of each driver.
    pub max_voltage: [f64; 3],
}

impl DriverLimits {
    /// The coils' answer when the field `desired` (T) needs the currents `demand` (A): the whole
    /// demand scaled by the largest factor `<= 1` that keeps every current and voltage within its
    /// limit, each exceeded limit flagged (see the module doc). Inputs must be finite.
    pub fn command(&self, desired: &Vector3, demand: &Vector3) -> CoilCommand {
        let mut saturation = Saturation::default();
        let mut scale: f64 = 1.0;
        for k in 0..3 {
            let current = math::abs(demand[k]);
            let voltage = current * self.impedance[k];
            if current > self.max_current[k] {
                saturation.current[k] = true;
                scale = scale.min(self.max_current[k] / current);
            }
            if voltage > self.max_voltage[k] {
                saturation.voltage[k] = true;
                scale = scale.min(self.max_voltage[k] / voltage);
            }
        }
        let currents = demand * scale;
        let voltages = Vector3::new(
            math::abs(currents.x) * self.impedance[0],
            math::abs(currents.y) * self.impedance[1],
            math::abs(currents.z) * self.impedance[2],
        );
        CoilCommand {
            currents,
            voltages,
            field: desired * scale,
            scale,
            saturation,
        }
    }
}
