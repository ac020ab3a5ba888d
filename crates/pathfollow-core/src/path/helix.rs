//! Circular helix, in closed form.

use super::{FrenetFrame, Path, bounded, bounded_vector, check_arc_length, check_length};
use crate::error::{finite, positive, unit_vector};
use crate::{Error, Vector3, math};

/// A circular helix of constant curvature and torsion.
///
/// `S(s) = origin + R (cos phi e1 + sin phi e2) + h phi a`, with `phi = s / l`,
/// `h = pitch / (2 pi)` and `l = sqrt(R^2 + h^2)`; `a` is the unit axis, and `e1` is the world
/// x axis projected perpendicular to `a` (world y when `a` is within ~55 deg of x), `e2 = a x e1`.
/// The helix thus starts at `origin + R e1`, `origin` being the centre of its first turn's base.
///
/// Closed forms: `c = R / l^2`, `tau = h / l^2`, `c' = tau' = 0`; the normal points at the axis.
/// A positive pitch climbs along `a` turning anticlockwise about it (right-handed, `tau > 0`);
/// a negative pitch gives the left-handed helix (`tau < 0`); zero pitch a circle.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Helix {
    radius: f64,
    pitch: f64,
    turns: f64,
    origin: Vector3,
    axis: Vector3,
    e1: Vector3,
    e2: Vector3,
    rise_per_radian: f64,
    length_per_radian: f64,
    // Derived once (by the same expressions as before, so bit for bit the same values): every
    // frame of every control step needs them.
    curvature: f64,
    torsion: f64,
    length: f64,
}

impl Helix {
    /// A helix of `radius` (m, > 0), `pitch` (m per turn, any sign), `turns` (> 0) about the unit
    /// `axis` (normalised here) from `origin` (m); its length must lie in `[1 nm, 1e150 m]`, its
    /// radius and coordinates within `1e150` m.
    pub fn new(
        radius: f64,
        pitch: f64,
        turns: f64,
        origin: Vector3,
        axis: Vector3,
    ) -> Result<Self, Error> {
        positive("helix radius", bounded("helix radius", radius)?)?;
        finite("helix pitch", pitch)?;
        positive("helix turns", turns)?;
        bounded_vector("helix origin", &origin)?;
        // Scaled first so that a huge (finite) axis does not overflow its norm.
        let scale = axis.amax();
        let axis = if scale > 1.0 && scale.is_finite() {
            axis / scale
        } else {
            axis
        };
        let axis = unit_vector("helix axis", &axis)?;
        let e1 = math::orthogonal_unit(&axis);
        let e2 = axis.cross(&e1);
        let rise_per_radian = pitch / core::f64::consts::TAU;
        let length_per_radian = math::hypot(radius, rise_per_radian);
        let squared = length_per_radian * length_per_radian;
        let helix = Self {
            radius,
            pitch,
            turns,
            origin,
            axis,
            e1,
            e2,
            rise_per_radian,
            length_per_radian,
            curvature: radius / squared,
            torsion: rise_per_radian / squared,
            length: core::f64::consts::TAU * turns * length_per_radian,
        };
        check_length(helix.length())?;
        Ok(helix)
    }

    /// Radius (m).
    pub fn radius(&self) -> f64 {
        self.radius
    }
    /// Pitch (m per turn; negative for a left-handed helix).
    pub fn pitch(&self) -> f64 {
        self.pitch
    }
    /// Number of turns.
    pub fn turns(&self) -> f64 {
        self.turns
    }
    /// Centre of the first turn's base (m).
    pub fn origin(&self) -> Vector3 {
        self.origin
    }
    /// Unit axis.
    pub fn axis(&self) -> Vector3 {
        self.axis
    }
    /// Curvature `R / (R^2 + h^2)` (1/m).
    pub fn curvature(&self) -> f64 {
        self.curvature
    }
    /// Torsion `h / (R^2 + h^2)` (1/m).
    pub fn torsion(&self) -> f64 {
        self.torsion
    }
}

impl Path for Helix {
    fn length(&self) -> f64 {
        self.length
    }

    #[inline(always)]
    fn frame(&self, arc_length: f64) -> Result<FrenetFrame, Error> {
        let s = check_arc_length(arc_length, self.length())?;
        let l = self.length_per_radian;
        let (sin, cos) = math::sin_cos(s / l);
        let radial = self.e1 * cos + self.e2 * sin;
        let along = self.e2 * cos - self.e1 * sin;
        let h = self.rise_per_radian;
        let tangent = (along * self.radius + self.axis * h) / l;
        let normal = -radial;
        Ok(FrenetFrame {
            arc_length: s,
            position: self.origin + radial * self.radius + self.axis * (h * (s / l)),
            tangent,
            normal,
            binormal: tangent.cross(&normal),
            curvature: self.curvature,
            torsion: self.torsion,
            dcurvature_ds: 0.0,
            dtorsion_ds: 0.0,
        })
    }

    fn position(&self, arc_length: f64) -> Result<Vector3, Error> {
        let s = check_arc_length(arc_length, self.length())?;
        let (sin, cos) = math::sin_cos(s / self.length_per_radian);
        Ok(self.origin
            + (self.e1 * cos + self.e2 * sin) * self.radius
            + self.axis * (self.rise_per_radian * (s / self.length_per_radian)))
    }

    fn max_curvature(&self) -> f64 {
        self.curvature()
    }

    /// A quarter turn, `(pi/2) sqrt(R^2 + h^2)` (m), capped by the length: the window then spans
    /// half a turn, so a warm start can never reach the next turn. (The default `pi / (2 c)`
    /// would exceed a turn for a steep helix.)
    fn search_window(&self) -> f64 {
        (core::f64::consts::FRAC_PI_2 * self.length_per_radian).min(self.length())
    }
}
