//! The coil loop's settings: the coils or rig, the rate, the calibration and the watchdog.

use crate::coils::rig::MAX_CHANNELS;
use crate::coils::{CalibrationGrid, CoilCalibration, CoilSystem, RigModel};
use crate::error::{non_negative, positive};
use crate::lab::realtime::Realtime;
use crate::lab::tick::{rig_matrix, slew_limits};
use crate::lab::watchdog::Watchdog;
use crate::{Error, Vector3};
use std::sync::Arc;

/// Settings of a [`CoilLoop`](super::CoilLoop).
#[derive(Clone, Debug, PartialEq)]
pub struct LoopSettings {
    /// Coil update rate (Hz, `> 0`). Default 1000.
    pub rate: f64,
    /// The coils: field per ampere (for the currents) and the drivers' limits.
    pub coils: CoilSystem,
    /// Frequency (Hz) at which the voltage limits are evaluated: the field's rotation frequency.
    pub frequency: f64,
    /// The watchdog.
    pub watchdog: Watchdog,
    /// A fitted calibration of the coils at the workspace: when given, the currents are
    /// `G^-1 (B - b0)` from it instead of the Biot-Savart model of `coils` at the measured
    /// position (whose limits still apply).
    pub calibration: Option<CoilCalibration>,
    /// A position-dependent calibration: when given (and no `calibration`), the currents are
    /// `G(p)^-1 (B - b0(p))` interpolated at the measured position `p`.
    pub calibration_grid: Option<Arc<CalibrationGrid>>,
    /// Period (s, `>= 0`) of the samples kept for the log ([`CoilLoop::drain_samples`](super::CoilLoop::drain_samples));
    /// 0 keeps every tick. Default 0.01 s (the logger's sample period).
    pub sample_period: f64,
    /// What the coil thread asks of the OS: `SCHED_FIFO`, locked memory, the spin before each
    /// deadline ([`Realtime::default`]); what it got is in [`LoopReport::realtime`](super::LoopReport::realtime).
    pub realtime: Realtime,
    /// Time (s, `> 0`) the coil thread has to end after [`CoilLoop::stop`](super::CoilLoop::stop) asks, beyond the
    /// longest ramp its drivers' slew limits allow ([`LoopSettings::stop_bound`]); a thread
    /// still in the driver's `apply` or `zero` then is left behind and `stop` is an error
    /// saying that the coils may be energised. Default 1 s.
    pub stop_timeout: f64,
    /// An N-coil rig driven in place of the three pairs of `coils` (`None`, the default: the
    /// pairs). Each tick then allocates the sampled field over the rig's channels within their
    /// current limits ([`crate::coils::allocate`], free gradient, no power limit) with the
    /// rig's field per ampere at the last measured position, hands the driver one current per
    /// channel ([`CoilDriver::apply_channels`](super::CoilDriver::apply_channels)) and reports what the allocation gave up
    /// ([`CoilSample::given_up`](super::CoilSample::given_up)). The rig's channels carry no inductance or voltage: the
    /// watchdog's ramp takes [`Watchdog::ramp_time`](super::Watchdog::ramp_time). Not with a `calibration`.
    pub rig: Option<RigModel>,
}

impl LoopSettings {
    /// 1 kHz, the default watchdog, samples every 10 ms.
    pub fn new(coils: CoilSystem, frequency: f64) -> Self {
        Self {
            rate: 1000.0,
            coils,
            frequency,
            watchdog: Watchdog::default(),
            calibration: None,
            calibration_grid: None,
            sample_period: 0.01,
            realtime: Realtime::default(),
            stop_timeout: 1.0,
            rig: None,
        }
    }

    /// [`LoopSettings::new`] for the N-coil rig `rig` (its channels' limits; `coils` keeps the
    /// default pairs, unused).
    pub fn for_rig(rig: RigModel, frequency: f64) -> Self {
        Self {
            rig: Some(rig),
            ..Self::new(CoilSystem::default(), frequency)
        }
    }

    /// The number of currents each tick hands the driver: the rig's channels, or 3.
    pub fn channels(&self) -> usize {
        self.rig.as_ref().map_or(3, |r| r.channels().len())
    }

    /// The longest time (s) [`CoilLoop::stop`](super::CoilLoop::stop) waits for the coil thread: the longest ramp
    /// (`ramp_time`, or a pair's `max_current` at its slew limit `max_voltage / inductance`)
    /// plus `stop_timeout`.
    pub fn stop_bound(&self) -> f64 {
        if self.rig.is_some() {
            return self.watchdog.ramp_time + self.stop_timeout;
        }
        let slew = slew_limits(&self.coils);
        let longest_ramp = (0..3)
            .map(|k| self.coils.pairs[k].max_current / slew[k])
            .filter(|t| t.is_finite())
            .fold(self.watchdog.ramp_time, f64::max);
        longest_ramp + self.stop_timeout
    }

    /// Checks every parameter.
    pub fn validate(&self) -> Result<(), Error> {
        positive("coil loop rate (Hz)", self.rate)?;
        if !(self.rate <= 1e5) {
            return Err(Error::OutOfRange {
                name: "coil loop rate (Hz)",
                value: self.rate,
                expected: "<= 100 kHz",
            });
        }
        self.coils.validate()?;
        crate::error::finite("field frequency (Hz)", self.frequency)?;
        self.watchdog.validate()?;
        if let Some(c) = &self.calibration {
            c.inverse_gain()?;
        }
        for node in self.calibration_grid.iter().flat_map(|g| &g.nodes) {
            node.inverse_gain()?;
        }
        if let Some(rig) = &self.rig {
            if self.calibration.is_some() || self.calibration_grid.is_some() {
                return Err(Error::Conflict {
                    setting: "a coil calibration (CoilCalibration, CoilCalibrationGrid)",
                    reason: "is a 3x3 model of the Helmholtz pairs, not of an N-coil rig: \
                             give the rig's own model (a fitted MPEM calibration) instead",
                });
            }
            let channels = rig.channels();
            if channels.is_empty() || channels.len() > MAX_CHANNELS {
                return Err(Error::OutOfRange {
                    name: "number of coil channels",
                    value: channels.len() as f64,
                    expected: "1 to 16",
                });
            }
            for c in channels {
                c.validate()?;
            }
            rig_matrix(rig, &Vector3::zeros())?;
        }
        non_negative("coil sample period (s)", self.sample_period)?;
        positive("coil loop stop timeout (s)", self.stop_timeout)?;
        non_negative("coil loop spin (s)", self.realtime.spin)?;
        if !(self.realtime.spin < 1.0 / self.rate) {
            return Err(Error::OutOfRange {
                name: "coil loop spin (s)",
                value: self.realtime.spin,
                expected: "below the coil loop's period",
            });
        }
        Ok(())
    }
}
