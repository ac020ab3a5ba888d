//! The virtual lab: the simulated swimmer, coils and stereo camera in wall-clock time.

use super::clock::Clock;
use super::device_error;
use super::devices::{CoilDriver, Currents, PoseSource};
use super::tick::rig_field_matrix;
use crate::coils::{ActuationMatrix, CoilSystem, RigModel};
use crate::control::Pose;
use crate::error::{finite_vector, non_negative, positive, unit_vector};
use crate::noise::{Rng, Stream};
use crate::path::Path;
use crate::sim::{SimConfig, Workspace};
use crate::swimmer::{Matrix3, Swimmer, SwimmerState};
use crate::vision::{Measurement, StereoCamera};
use crate::{Error, Vector3, math};
use std::collections::VecDeque;
use std::sync::{Arc, Mutex, MutexGuard};
use std::time::{Duration, Instant};

/// Faults the virtual lab injects.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Faults {
    /// Fraction (in `[0, 1]`) of camera frames dropped at random.
    pub drop_fraction: f64,
    /// Fraction (in `[0, 1]`) of the frames kept that arrive [`Faults::delay`] late.
    pub delay_fraction: f64,
    /// Extra delay (s, `>= 0`) of a delayed frame.
    pub delay: f64,
    /// From this time (s) on the camera is frozen: it keeps delivering its last frame before
    /// the freeze (same capture time, same pose) at its rate.
    pub freeze_at: Option<f64>,
    /// From this time (s) on the coil driver stops answering: `apply` and `zero` fail and the
    /// currents stay as they were until the driver's own timeout zeroes them.
    pub driver_stall_at: Option<f64>,
}

impl Faults {
    /// Checks every parameter.
    pub fn validate(&self) -> Result<(), Error> {
        for (name, value) in [
            ("drop_fraction", self.drop_fraction),
            ("delay_fraction", self.delay_fraction),
        ] {
            crate::error::finite(name, value)?;
            if !(0.0..=1.0).contains(&value) {
                return Err(Error::OutOfRange {
                    name,
                    value,
                    expected: "in [0, 1]",
                });
            }
        }
        non_negative("frame delay (s)", self.delay)?;
        if let Some(time) = self.freeze_at {
            non_negative("freeze_at (s)", time)?;
        }
        if let Some(time) = self.driver_stall_at {
            non_negative("driver_stall_at (s)", time)?;
        }
        Ok(())
    }
}

/// Settings of a [`VirtualLab`] beyond its experiment.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct VirtualLabSettings {
    /// The coil driver's own timeout (s, `> 0`): without an `apply` for this long it zeroes its
    /// currents, as a driver board should when its controller dies. Default 50 ms.
    pub driver_timeout: f64,
    /// Longest physics step (s, `> 0`) when advancing to the wall clock. Default 1 ms.
    pub max_step: f64,
    /// Injected faults. Default none.
    pub faults: Faults,
}

impl Default for VirtualLabSettings {
    fn default() -> Self {
        Self {
            driver_timeout: 0.05,
            max_step: 1e-3,
            faults: Faults::default(),
        }
    }
}

/// Counters of the virtual lab.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct LabCounters {
    /// Frames captured.
    pub captured: u64,
    /// Frames dropped by the fault injection.
    pub dropped: u64,
    /// Frames delayed by the fault injection.
    pub delayed: u64,
    /// Frames delivered to a reader.
    pub delivered: u64,
    /// Successful `apply` calls.
    pub applied: u64,
    /// Times the driver's own timeout zeroed the currents.
    pub driver_timeouts: u64,
}

#[derive(Debug)]
struct Plant {
    swimmer: Swimmer,
    state: SwimmerState,
    rng: Rng,
    fault_rng: Rng,
    camera: StereoCamera,
    coils: CoilSystem,
    /// The N-coil rig driven in place of the pairs, if any, and its field per ampere (T/A) at
    /// `field_point`.
    rig: Option<(RigModel, ActuationMatrix)>,
    workspace: Option<Workspace>,
    tracked_offset: f64,
    settings: VirtualLabSettings,
    time: f64,
    /// Currents (A) the driver was last told.
    currents: Currents,
    /// When (s) it was told, for its timeout.
    last_apply: f64,
    timed_out: bool,
    field_matrix: Matrix3,
    field_point: Vector3,
    next_frame: u64,
    queue: VecDeque<Measurement>,
    frozen: Option<Measurement>,
    left_workspace: bool,
    counters: LabCounters,
    /// Currents applied (time s, currents A) not yet reached by the physics.
    pending: VecDeque<(f64, Currents)>,
}

/// The coil driver's side, apart from the physics so that `apply` (the coil thread, every
/// tick) never waits for a physics step: the currents applied, in order, for the physics to
/// take up when it next advances.
#[derive(Debug)]
struct Drive {
    applies: VecDeque<(f64, Currents)>,
    applied: u64,
    /// Currents per apply: the rig's channels, or the pairs' 3.
    channels: usize,
    stall_at: Option<f64>,
}

/// Distance (m) the swimmer moves before the field-per-ampere matrix at its position is
/// recomputed (as the simulation's default `coil_matrix_refresh`).
const MATRIX_REFRESH: f64 = 1e-4;

impl Plant {
    fn effective_currents(&self) -> Currents {
        if self.timed_out {
            Currents::zeros(self.currents.len())
        } else {
            self.currents
        }
    }

    /// The field (T) at the swimmer of `currents` (A), by the field per ampere at
    /// `field_point`.
    fn field_of(&self, currents: &Currents) -> Vector3 {
        match &self.rig {
            Some((_, matrix)) => matrix.field(currents.as_slice()),
            None => self.field_matrix * currents.to_vector3(),
        }
    }

    fn tracked_position(&self) -> Vector3 {
        self.state.position + self.state.axis() * self.tracked_offset
    }

    /// Advances to `t` (s), taking the currents applied up to then from `drive` in order.
    fn advance_to(&mut self, t: f64, drive: &Mutex<Drive>) -> Result<(), Error> {
        {
            let mut drive = lock(drive);
            self.counters.applied = drive.applied;
            self.pending.extend(drive.applies.drain(..));
        }
        while let Some(&(time, currents)) = self.pending.front() {
            if time > t {
                break;
            }
            self.integrate_to(time)?;
            self.pending.pop_front();
            self.currents = currents;
            self.last_apply = time;
            self.timed_out = false;
        }
        self.integrate_to(t)
    }

    fn integrate_to(&mut self, t: f64) -> Result<(), Error> {
        let epsilon = 1e-9;
        self.capture_due()?;
        while self.time < t - epsilon {
            let timeout_at = self.last_apply + self.settings.driver_timeout;
            if !self.timed_out && self.time >= timeout_at - epsilon {
                self.timed_out = true;
                if !self.currents.is_zero() {
                    self.counters.driver_timeouts += 1;
                }
            }
            let mut end = t.min(self.time + self.settings.max_step);
            let capture = self.camera.capture_time(self.next_frame);
            if capture > self.time + epsilon && capture < end {
                end = capture;
            }
            if !self.timed_out && timeout_at > self.time + epsilon && timeout_at < end {
                end = timeout_at;
            }
            let field = self.field_of(&self.effective_currents());
            self.state = self.swimmer.step(
                &self.state,
                self.time,
                end - self.time,
                |_| field,
                &mut self.rng,
            )?;
            self.time = end;
            self.capture_due()?;
        }
        Ok(())
    }

    fn capture_due(&mut self) -> Result<(), Error> {
        while self.camera.capture_time(self.next_frame) <= self.time + 1e-9 {
            self.capture()?;
        }
        Ok(())
    }

    fn capture(&mut self) -> Result<(), Error> {
        let frame = self.next_frame;
        self.next_frame += 1;
        self.counters.captured += 1;
        let axis = self.state.axis();
        if let Some(w) = &self.workspace {
            let (tail, head) = self.swimmer.ends();
            let inside = [axis * tail, axis * head]
                .iter()
                .all(|end| w.contains(&(self.state.position + end), 0.0));
            self.left_workspace |= !inside;
        }
        if math::norm(&(self.state.position - self.field_point)) > MATRIX_REFRESH {
            match &mut self.rig {
                Some((rig, matrix)) => *matrix = rig_field_matrix(rig, &self.state.position)?,
                None => {
                    self.field_matrix = self.coils.field_per_ampere_matrix(&self.state.position)?
                }
            }
            self.field_point = self.state.position;
        }
        let mut measurement = self
            .camera
            .measure(frame, &self.tracked_position(), &axis)?;
        let faults = self.settings.faults;
        if let Some(freeze) = faults.freeze_at
            && measurement.capture_time >= freeze
        {
            match self.frozen {
                Some(old) => {
                    measurement = Measurement {
                        delivery_time: measurement.delivery_time,
                        ..old
                    }
                }
                None => self.frozen = Some(measurement),
            }
        } else {
            self.frozen = Some(measurement);
            if self.fault_rng.uniform() < faults.drop_fraction {
                self.counters.dropped += 1;
                return Ok(());
            }
            if self.fault_rng.uniform() < faults.delay_fraction {
                self.counters.delayed += 1;
                measurement.delivery_time += faults.delay;
            }
        }
        let at = self
            .queue
            .iter()
            .position(|m| m.delivery_time > measurement.delivery_time)
            .unwrap_or(self.queue.len());
        self.queue.insert(at, measurement);
        Ok(())
    }
}

/// The simulated lab: the experiment's swimmer (with its disturbances), coils and stereo camera
/// advancing in wall-clock time. [`VirtualLab::camera`] is its [`PoseSource`] (frames at the
/// camera's rate, with its noise and latency, and the injected [`Faults`]),
/// [`VirtualLab::coils`] its [`CoilDriver`] (currents in, the field at the swimmer from the
/// Biot-Savart field per ampere, held between calls, zeroed by the driver's own timeout). With
/// an N-coil rig ([`SimConfig::rig`]) the driver takes one current per channel
/// ([`CoilDriver::apply_channels`]) and the field is the rig's windings'.
///
/// The physics advances lazily, to the wall clock, whenever either is used (and by
/// [`VirtualLab::advance`]), in steps of at most [`VirtualLabSettings::max_step`], split at
/// frame captures and at the driver's timeout. Its clock starts at the first use.
#[derive(Clone, Debug)]
pub struct VirtualLab {
    plant: Arc<Mutex<Plant>>,
    drive: Arc<Mutex<Drive>>,
    clock: Clock,
}

fn lock<T>(mutex: &Mutex<T>) -> MutexGuard<'_, T> {
    mutex
        .lock()
        .unwrap_or_else(std::sync::PoisonError::into_inner)
}

impl VirtualLab {
    /// The lab of a simulation configuration: its swimmer and disturbances, coils, camera (with
    /// the configuration's seed), tracked point, initial pose and workspace. The swimmer starts
    /// at rest in zero field, its moment along an arbitrary direction across its axis (it
    /// synchronises with the first field).
    pub fn new<P: Path>(
        config: &SimConfig<P>,
        settings: VirtualLabSettings,
    ) -> Result<Self, Error> {
        if config.slip_truth {
            return Err(Error::Conflict {
                setting: "a lab's controller (the virtual lab, the lab runtime)",
                reason: "the oracle's true pose and slip (slip_truth; in Python slip='truth'), \
                         which only a simulation knows: use the experiment with \
                         pathfollow.simulate, or another slip strategy",
            });
        }
        settings.faults.validate()?;
        positive("driver timeout (s)", settings.driver_timeout)?;
        positive("virtual lab max step (s)", settings.max_step)?;
        let swimmer = Swimmer::new(&config.swimmer, &config.disturbances.swimmer)?;
        config.coils.validate()?;
        let camera = StereoCamera {
            seed: config.seed,
            ..config.camera
        };
        camera.validate()?;
        finite_vector("initial position (m)", &config.initial.position)?;
        let axis = unit_vector("initial axis", &config.initial.axis)?;
        let tracked_offset = config.tracked_point.offset(&swimmer);
        let state = SwimmerState::new(
            config.initial.position - axis * tracked_offset,
            &axis,
            &math::orthogonal_unit(&axis),
        )?;
        let field_matrix = config.coils.field_per_ampere_matrix(&state.position)?;
        let rig = match &config.rig {
            Some(r) => {
                let model = RigModel::Windings(*r);
                let matrix = rig_field_matrix(&model, &state.position)?;
                Some((model, matrix))
            }
            None => None,
        };
        let channels = rig.as_ref().map_or(3, |(r, _)| r.channels().len());
        let plant = Plant {
            swimmer,
            state,
            rng: Rng::stream(config.seed, Stream::SWIMMER),
            fault_rng: Rng::stream(config.seed, Stream::COILS),
            camera,
            coils: config.coils,
            rig,
            workspace: config.workspace,
            tracked_offset,
            settings,
            time: 0.0,
            currents: Currents::zeros(channels),
            last_apply: 0.0,
            timed_out: true,
            field_matrix,
            field_point: state.position,
            next_frame: camera.first_frame_at_or_after(0.0),
            queue: VecDeque::new(),
            frozen: None,
            left_workspace: false,
            counters: LabCounters::default(),
            pending: VecDeque::new(),
        };
        let drive = Drive {
            // A second of applies at 1 kHz before the deque grows.
            applies: VecDeque::with_capacity(1024),
            applied: 0,
            channels,
            stall_at: settings.faults.driver_stall_at,
        };
        Ok(Self {
            plant: Arc::new(Mutex::new(plant)),
            drive: Arc::new(Mutex::new(drive)),
            clock: Clock::new(0.0),
        })
    }

    /// The lab's clock (s since its first use): the time base of its poses.
    pub fn clock(&self) -> &Clock {
        &self.clock
    }

    /// The camera: a [`PoseSource`] sharing this lab.
    pub fn camera(&self) -> VirtualCamera {
        VirtualCamera { lab: self.clone() }
    }

    /// The coil driver: a [`CoilDriver`] sharing this lab.
    pub fn coils(&self) -> VirtualCoils {
        VirtualCoils { lab: self.clone() }
    }

    /// The coil system (field per ampere, drivers' limits): the pairs (with a rig, the
    /// experiment's pairs, not driven; see [`VirtualLab::rig`]).
    pub fn coil_system(&self) -> CoilSystem {
        lock(&self.plant).coils
    }

    /// The N-coil rig driven in place of the pairs, if the experiment has one.
    pub fn rig(&self) -> Option<RigModel> {
        lock(&self.plant).rig.as_ref().map(|(r, _)| r.clone())
    }

    /// The number of currents the driver takes: the rig's channels, or 3.
    pub fn channels(&self) -> usize {
        lock(&self.drive).channels
    }

    /// The camera's parameters (with the run's seed).
    pub fn camera_parameters(&self) -> StereoCamera {
        lock(&self.plant).camera
    }

    /// Replaces the injected faults (e.g. to freeze the camera now).
    pub fn set_faults(&self, faults: Faults) -> Result<(), Error> {
        faults.validate()?;
        lock(&self.plant).settings.faults = faults;
        lock(&self.drive).stall_at = faults.driver_stall_at;
        Ok(())
    }

    /// Advances the physics to the clock's time now.
    pub fn advance(&self) -> Result<(), Error> {
        let now = self.clock.now();
        lock(&self.plant).advance_to(now, &self.drive)
    }

    /// The lab's simulated time (s): how far the physics has advanced.
    pub fn time(&self) -> f64 {
        lock(&self.plant).time
    }

    /// The swimmer's true state (centre of mass, orientation) at [`VirtualLab::time`].
    pub fn true_state(&self) -> SwimmerState {
        lock(&self.plant).state
    }

    /// The true position (m, world) of the point the camera tracks, and the true axis.
    pub fn true_pose(&self) -> (Vector3, Vector3) {
        let plant = lock(&self.plant);
        (plant.tracked_position(), plant.state.axis())
    }

    /// The currents (A) flowing now: the last applied, or zero after the driver's timeout
    /// (the pairs'; with a rig its first three channels: see [`VirtualLab::channel_currents`]).
    pub fn currents(&self) -> Vector3 {
        self.channel_currents().to_vector3()
    }

    /// The currents (A) flowing now, one per channel: the last applied, or zero after the
    /// driver's timeout.
    pub fn channel_currents(&self) -> Currents {
        let now = self.clock.now();
        // The drive's lock is released before the plant's is taken (`advance_to` nests them
        // the other way).
        let queued = lock(&self.drive).applies.back().copied();
        let plant = lock(&self.plant);
        let latest = queued
            .or_else(|| plant.pending.back().copied())
            .or_else(|| (!plant.timed_out).then_some((plant.last_apply, plant.currents)));
        match latest {
            Some((time, currents)) if now - time <= plant.settings.driver_timeout => currents,
            _ => Currents::zeros(plant.currents.len()),
        }
    }

    /// The field (T, world) at the swimmer now.
    pub fn field(&self) -> Vector3 {
        let currents = self.channel_currents();
        lock(&self.plant).field_of(&currents)
    }

    /// Whether the swimmer's body has left the workspace at a capture.
    pub fn left_workspace(&self) -> bool {
        lock(&self.plant).left_workspace
    }

    /// The counters so far.
    pub fn counters(&self) -> LabCounters {
        let applied = lock(&self.drive).applied;
        LabCounters {
            applied,
            ..lock(&self.plant).counters
        }
    }

    /// Sets the currents (A) at the clock's time now (the [`CoilDriver`] side). The physics
    /// takes them up from that time when it next advances (a camera read, [`Self::advance`]),
    /// so that this call, made at the coil loop's rate, only queues them.
    pub fn apply(&self, currents: &Vector3) -> Result<(), Error> {
        finite_vector("coil currents (A)", currents)?;
        self.apply_channels(&Currents::pairs(currents))
    }

    /// [`VirtualLab::apply`] with one current (A) per channel: the rig's, or the pairs' 3.
    pub fn apply_channels(&self, currents: &Currents) -> Result<(), Error> {
        for &c in currents.as_slice() {
            crate::error::finite("coil current (A)", c)?;
        }
        let now = self.clock.now();
        let mut drive = lock(&self.drive);
        if currents.len() != drive.channels {
            return Err(Error::OutOfRange {
                name: "number of coil currents",
                value: currents.len() as f64,
                expected: if drive.channels == 3 {
                    "3 (the Helmholtz pairs' x, y, z)"
                } else {
                    "one per channel of the lab's rig"
                },
            });
        }
        if drive.stall_at.is_some_and(|t| now >= t) {
            return Err(device_error(
                "the virtual coil driver does not answer (injected fault)",
            ));
        }
        // Strictly after the previous apply: the physics takes them up in time order.
        let time = drive.applies.back().map_or(now, |&(last, _)| now.max(last));
        drive.applies.push_back((time, *currents));
        drive.applied += 1;
        Ok(())
    }

    /// The next frame, waiting at most `timeout` (the [`PoseSource`] side).
    pub fn read(&self, timeout: Duration) -> Result<Option<Pose>, Error> {
        let deadline = Instant::now() + timeout;
        loop {
            let now = self.clock.now();
            let wake = {
                let mut plant = lock(&self.plant);
                plant.advance_to(now, &self.drive)?;
                if let Some(m) = plant.queue.front()
                    && m.delivery_time <= now
                {
                    let m = *m;
                    plant.queue.pop_front();
                    plant.counters.delivered += 1;
                    return Ok(Some(Pose::new(m.position, m.axis, m.capture_time)));
                }
                let next_capture =
                    plant.camera.capture_time(plant.next_frame) + plant.camera.latency;
                let next = plant
                    .queue
                    .front()
                    .map_or(next_capture, |m| m.delivery_time.min(next_capture));
                self.clock.instant(next)
            };
            let instant = Instant::now();
            if instant >= deadline {
                return Ok(None);
            }
            let until = wake.min(deadline);
            // Wake at least every 5 ms to advance the physics when no coil loop does.
            let nap = until
                .saturating_duration_since(instant)
                .min(Duration::from_millis(5))
                .max(Duration::from_micros(50));
            std::thread::sleep(nap);
        }
    }
}

/// The virtual lab's camera.
#[derive(Clone, Debug)]
pub struct VirtualCamera {
    lab: VirtualLab,
}

impl PoseSource for VirtualCamera {
    fn read(&mut self, timeout: Duration) -> Result<Option<Pose>, Error> {
        self.lab.read(timeout)
    }
    fn now(&self) -> f64 {
        self.lab.clock.now()
    }
}

/// The virtual lab's coil driver.
#[derive(Clone, Debug)]
pub struct VirtualCoils {
    lab: VirtualLab,
}

impl CoilDriver for VirtualCoils {
    fn apply(&mut self, currents: &Vector3) -> Result<(), Error> {
        self.lab.apply(currents)
    }
    fn apply_channels(&mut self, currents: &Currents) -> Result<(), Error> {
        self.lab.apply_channels(currents)
    }
    fn zero(&mut self) -> Result<(), Error> {
        self.lab
            .apply_channels(&Currents::zeros(self.lab.channels()))
    }
}
