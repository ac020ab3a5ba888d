//! The controller and its small `Copy` state: construction, accessors, the error state and the
//! pure law of a given state.

mod estimation;
mod observation;
mod projection;
mod recovering;

use crate::chained::{self, Gains, Steering};
use crate::error::{finite, slip_angle};
use crate::field::FieldCommand;
use crate::frenet::{self, ErrorState, Slip};
use crate::path::{FrenetFrame, Path};
use crate::{Error, Vector3};

#[cfg(doc)]
use super::SlipSource;
use super::domain::domain;
use super::estimators::{FadingMemory, SlipAnchors, Vector2, sines_and_cosines};
use super::observer::ObserverState;
use super::{Pose, Settings, SpeedSource};

/// The controller's small mutable state (`Copy`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ControllerState {
    pub(super) time: Option<f64>,
    /// Frame of the last closest point: the warm start of the next projection.
    pub(super) closest: Option<FrenetFrame>,
    pub(super) period: f64,
    pub(super) speed: f64,
    pub(super) slip: Slip,
    /// `(sin alpha, cos alpha, sin beta, cos beta)` of `slip`, kept with it.
    pub(super) slip_trig: chained::SlipTrig,
    /// For `alpha` and `beta`: the last angle (rad) whose sine and cosine were computed by
    /// `sin_cos`, with them (`SlipAnchors`).
    pub(super) slip_anchors: SlipAnchors,
    pub(super) recovering: bool,
    /// Time (s) of the last estimator update (poses beyond the path ends are skipped).
    pub(super) estimate_time: Option<f64>,
    /// Path-frame coordinates `(s, d_y, d_z)` (m) and their rates (m/s).
    pub(super) tracker: Option<FadingMemory<Vector3>>,
    /// `(alpha, beta)` (rad) and their rates (rad/s).
    pub(super) slip_filter: Option<FadingMemory<Vector2>>,
    /// The slip observer's state ([`SlipSource::Observer`]).
    pub(super) observer: Option<ObserverState>,
    /// The slip observer's prior ([`Controller::set_slip_prior`]): angles (rad) and rates
    /// (rad/s) a model predicts; the observer then estimates only the difference.
    pub(super) slip_prior: Option<Slip>,
    /// The integral action's offsets `[i_y, i_z]` (m; zero without it).
    pub(super) integral: [f64; 2],
    pub(super) last_command: Option<FieldCommand>,
}

impl ControllerState {
    pub(super) fn initial(settings: &Settings) -> Self {
        let slip = settings.slip.initial();
        Self {
            time: None,
            closest: None,
            period: settings.default_period,
            speed: match settings.speed {
                SpeedSource::Known(v) => v,
                SpeedSource::Estimated { initial, .. } => initial,
            },
            slip,
            slip_trig: sines_and_cosines(&slip),
            slip_anchors: SlipAnchors::default(),
            recovering: false,
            estimate_time: None,
            tracker: None,
            slip_filter: None,
            observer: None,
            slip_prior: None,
            integral: [0.0; 2],
            last_command: None,
        }
    }

    /// Sets the slip (a feedforward's or the observer's). A feedforward often repeats the
    /// angles (constant on a helix): their sines and cosines are kept then.
    pub(super) fn set_slip(&mut self, slip: Slip) {
        if slip.alpha != self.slip.alpha || slip.beta != self.slip.beta {
            self.slip_trig = self.slip_anchors.trig(&slip);
        }
        self.slip = slip;
    }

    /// Time (s) of the last accepted pose.
    pub fn time(&self) -> Option<f64> {
        self.time
    }
    /// Arc length (m) of the last closest point, the warm start of the next projection.
    pub fn arc_length(&self) -> Option<f64> {
        self.closest.map(|f| f.arc_length)
    }
    /// Current speed estimate or known speed (m/s).
    pub fn speed(&self) -> f64 {
        self.speed
    }
    /// Current slip estimate or fixed slip.
    pub fn slip(&self) -> Slip {
        self.slip
    }
    /// Whether the last step was in recovery.
    pub fn recovering(&self) -> bool {
        self.recovering
    }
    /// The integral action's offsets `[i_y, i_z]` (m) the law adds to `d_y`, `d_z` (zero
    /// without [`Settings::integral`]).
    pub fn integral(&self) -> [f64; 2] {
        self.integral
    }
    /// The last field command issued.
    pub fn last_command(&self) -> Option<FieldCommand> {
        self.last_command
    }
}

/// The path-following controller for a path `P`.
///
/// **Speed estimate** ([`SpeedSource::Estimated`]): when a pose carries a velocity, its norm is
/// used as is (the vision system owns that filtering). Otherwise the path-frame coordinates
/// `(s, d_y, d_z)` of successive positions are filtered by a fading-memory filter (see
/// [`SpeedSource::Estimated::time_constant`]) and Eq. (8.a-c) is inverted:
/// `v x_W = (1 - c d_y) sdot T + (d_y_dot - tau d_z sdot) N + (d_z_dot + tau d_y sdot) B`.
/// Filtering in the path frame rather than the world frame matters: while tracking, these
/// coordinates change linearly, so the filter has no lag, whereas a world-frame velocity turns
/// with the path and a filter of memory `T` would lag it by about `2 v c T` rad. With camera noise
/// `sigma` at period `dt`, the speed noise is about `4e-3 sigma / dt` for `T = 1 s`, `dt = 40 ms`.
///
/// **Slip estimate** ([`SlipSource::Estimated`]): `(alpha, beta)` between the measured axis and
/// that velocity direction (zero roll about the path frame), filtered by the same kind of filter;
/// its rates are used as `alpha_dot`, `beta_dot` only on request.
///
/// **Slip observer** ([`SlipSource::Observer`], the paper's strategy (iii)): the measured
/// offsets `(d_y, d_z)` against their prediction by Eq. (8.b-c) with the velocity direction
/// of the measured axis turned by the estimated slip; the innovation corrects the slip and its
/// rate ([`SlipObserver`](super::SlipObserver), `docs/equations.md` section 8).
#[derive(Clone, Debug)]
pub struct Controller<P: Path> {
    pub(super) path: P,
    pub(super) gains: Gains,
    pub(super) settings: Settings,
    pub(super) state: ControllerState,
}

impl<P: Path> Controller<P> {
    /// A controller for `path`; the gains and settings are validated.
    pub fn new(path: P, gains: Gains, settings: Settings) -> Result<Self, Error> {
        let gains = gains.validate()?;
        settings.validate()?;
        if let Some(integral) = settings.integral {
            integral.validate(&gains)?;
        }
        Ok(Self {
            path,
            gains,
            settings,
            state: ControllerState::initial(&settings),
        })
    }

    /// The path.
    pub fn path(&self) -> &P {
        &self.path
    }

    /// The gains.
    pub fn gains(&self) -> &Gains {
        &self.gains
    }

    /// The settings.
    pub fn settings(&self) -> &Settings {
        &self.settings
    }

    /// The mutable state.
    pub fn state(&self) -> &ControllerState {
        &self.state
    }

    /// Forgets every pose seen (warm start, estimators, field basis, recovery).
    pub fn reset(&mut self) {
        self.state = ControllerState::initial(&self.settings);
    }

    /// Replaces the slip the law uses from the next step on: a feedforward supplied by the
    /// caller (e.g. a model's prediction along the path, the paper's strategy (i)), for
    /// [`SlipSource::Fixed`] only — an estimator would overwrite it. Angles (rad) and rates
    /// (rad/s) must be finite; the margins still apply at the next step.
    pub fn set_slip(&mut self, slip: Slip) -> Result<(), Error> {
        if !self.settings.slip.accepts_feedforward() {
            return Err(Error::Conflict {
                setting: "setting the slip from outside (the feedforward strategy)",
                reason: "a controller that estimates its slip (the exteroceptive or observer \
                         strategy, SlipSource::Estimated or Observer), whose estimate would \
                         overwrite it; use SlipSource::Fixed (the constant or feedforward \
                         strategy)",
            });
        }
        slip_angle("alpha", slip.alpha)?;
        slip_angle("beta", slip.beta)?;
        finite("alpha_dot", slip.alpha_dot)?;
        finite("beta_dot", slip.beta_dot)?;
        self.state.set_slip(slip);
        Ok(())
    }

    /// Sets the slip observer's prior from the next step on: the angles (rad) and rates
    /// (rad/s) a model of the swimmer predicts along the path (e.g. its slip schedule). The
    /// observer then estimates the model's error instead of the whole slip: its estimate moves
    /// with the prior between frames, its innovation corrects only the difference, and the law
    /// is fed the prior's rates plus the estimated difference's (`docs/equations.md`, section 8).
    /// For [`SlipSource::Observer`] only ([`Error::Conflict`] otherwise: a fixed slip is set by
    /// [`Controller::set_slip`]); the values must be finite.
    pub fn set_slip_prior(&mut self, prior: Slip) -> Result<(), Error> {
        if !matches!(self.settings.slip, super::SlipSource::Observer(_)) {
            return Err(Error::Conflict {
                setting: "a slip prior (the observer's model of the slip)",
                reason: "a controller without the slip observer (SlipSource::Observer); a \
                         fixed slip source takes the model's slip as the slip itself \
                         (Controller::set_slip)",
            });
        }
        slip_angle("alpha", prior.alpha)?;
        slip_angle("beta", prior.beta)?;
        finite("alpha_dot", prior.alpha_dot)?;
        finite("beta_dot", prior.beta_dot)?;
        self.state.slip_prior = Some(prior);
        Ok(())
    }

    /// The error state of `pose` (Eq. (2)) with the current slip, warm-started from the last
    /// closest point; no state changes and no margins applied.
    pub fn error(&self, pose: &Pose) -> Result<ErrorState, Error> {
        let pose = pose.validated()?;
        let projection = self.project(&pose.position)?;
        self.check_ends(&projection)?;
        let slip = self.state.slip;
        frenet::error_from_axis(
            &projection.frame,
            &pose.position,
            &pose.axis,
            slip.alpha,
            slip.beta,
        )
    }

    /// The law (Eqs. (29), (33)) at an error state, for speed `v` (m/s) and slip, after the
    /// margin checks ([`Error::OutsideDomain`] when a quantity is at or below its margin). Pure:
    /// no turn-rate limit, no state.
    pub fn law(
        &self,
        error: &ErrorState,
        frame: &FrenetFrame,
        speed: f64,
        slip: &Slip,
    ) -> Result<Steering, Error> {
        let t = chained::trig(error, frame.curvature)?;
        let st = chained::slip_trig(slip)?;
        finite("speed", speed)?;
        let (sa, ca, sb, cb) = st;
        let wind = frenet::wind_axes_sc(frame, t.sde, t.cde, t.sie, t.cie);
        let axis = frenet::body_axes_sc(&wind, sa, ca, sb, cb).x;
        self.check_margins(&domain(&t, st, &axis, frame), speed, 0.0)?;
        chained::steering_with(
            error,
            &t,
            &self.gains,
            &frame.geometry(),
            speed,
            slip,
            st,
            [0.0; 2],
        )
    }
}
