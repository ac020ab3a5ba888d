//! The fixed-rate coil loop: its thread, its samples and its report (the watchdog is in
//! `watchdog`, the settings in `loop_settings`, one tick's arithmetic in `tick`).

use super::clock::Clock;
use super::device_error;
use super::devices::{CoilDriver, Currents};
use super::realtime::{self, Granted, Sleeper};
use super::timing::{Ring, Samples, TimingSummary};
use crate::coils::rig::MAX_CHANNELS;
use crate::coils::{
    ActuationMatrix, CalibrationGrid, Channel, CoilCalibration, CoilSystem, DriverLimits, GivenUp,
    RigModel,
};
use crate::field::FieldCommand;
use crate::lab::loop_settings::LoopSettings;
use crate::lab::tick::{coil_inverse, rig_matrix, slew_limits, tick_channels, tick_currents};
use crate::lab::watchdog::{Action, Cause, Event, Watchdog};
use crate::swimmer::Matrix3;
use crate::{Error, Vector3, math};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex, MutexGuard, TryLockError};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};
use std::vec::Vec;

/// What the coil thread did at one logged tick.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CoilSample {
    /// Time (s, the loop's clock).
    pub time: f64,
    /// The field (T, world) asked of the coils: the command sampled at `time`, or zero.
    pub field: Vector3,
    /// The currents (A) sent to the three pairs' driver (zero with a rig: see
    /// [`CoilSample::channel_currents`]).
    pub currents: Vector3,
    /// Which driver hit a limit (current or voltage); with a rig, all three when the
    /// allocation scaled the field down.
    pub saturated: [bool; 3],
    /// The currents (A) sent to the driver, one per channel (the pairs' three, or the rig's).
    pub channel_currents: Currents,
    /// What the rig's allocation gave up (nothing for the pairs: see `saturated`).
    pub given_up: GivenUp,
}

/// The loop's state now, for a status line.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct LoopStatus {
    /// Whether the coil thread runs.
    pub running: bool,
    /// Whether the field is on (a command is applied, no watchdog ramp or zero).
    pub active: bool,
    /// Ticks so far.
    pub ticks: u64,
    /// Deadlines missed: a tick that started `k` periods late missed `k`.
    pub missed: u64,
    /// The cause of the latest trip, if the field is off because of one.
    pub tripped: Option<Cause>,
    /// The largest lateness (s) of a tick behind its deadline so far.
    pub max_jitter: f64,
}

/// Everything the loop measured, when it ends.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct LoopReport {
    /// Ticks run.
    pub ticks: u64,
    /// Deadlines missed: a tick that started `k` periods late missed `k`.
    pub missed: u64,
    /// Ticks at which a driver limit scaled the field (with a rig: the allocation gave up
    /// magnitude).
    pub saturated: u64,
    /// With a rig, the largest angle (rad) between the field the allocated currents make at
    /// the measured position and the one sampled from the command, over the run.
    pub max_direction_error: f64,
    /// Commands received.
    pub commands: u64,
    /// Lateness (s) of each tick behind its deadline: the jitter.
    pub jitter: TimingSummary,
    /// Time (s) between consecutive ticks.
    pub period: TimingSummary,
    /// From a pose's arrival ([`CoilLoop::command`]'s `arrival`) to the first tick that applied
    /// its command (s): the loop's own latency, above the camera's.
    pub command_latency: TimingSummary,
    /// From a pose's capture to the first tick that applied its command (s): the camera's
    /// latency plus the loop's.
    pub capture_latency: TimingSummary,
    /// Every watchdog event, in order.
    pub events: Vec<Event>,
    /// Why the loop ended.
    pub cause: Option<Cause>,
    /// The driver's error, if one ended the loop.
    pub driver_error: Option<Error>,
    /// Whether the driver accepted the final `zero()`.
    pub zeroed: bool,
    /// The final `zero()`'s error, if it failed: the coils may still be energised.
    pub zero_error: Option<Error>,
    /// What the OS granted the coil thread (scheduling class, memory lock).
    pub realtime: Granted,
    /// Samples for the log lost because nobody drained them ([`CoilLoop::drain_samples`]).
    pub samples_lost: u64,
}

#[derive(Clone, Copy, Debug)]
struct Held {
    command: FieldCommand,
    inverse: Matrix3,
    offset: Vector3,
    /// With a rig: its field per ampere at the measured position (the offset is `offset`).
    rig: Option<ActuationMatrix>,
    capture: f64,
    arrival: Instant,
    applied: bool,
}

#[derive(Clone, Copy, Debug, Default)]
struct Inputs {
    command: Option<Held>,
    last_pose: Option<Instant>,
    first_pose: Option<Instant>,
    fault: Option<Cause>,
    commands: u64,
}

#[derive(Debug)]
struct Shared {
    inputs: Mutex<Inputs>,
    samples: Mutex<Ring<CoilSample>>,
    events: Mutex<Vec<Event>>,
    status: Mutex<LoopStatus>,
    running: AtomicBool,
    granted: Mutex<Option<Granted>>,
}

/// Samples kept between two drains: 100 s at the default 100 Hz, 10 s of every tick at 1 kHz
/// (a caller that never drains keeps the latest).
const MAX_PENDING_SAMPLES: usize = 10_000;
/// Samples and events the coil thread holds while the shared buffers are locked by a reader.
const LOCAL_PENDING: usize = 256;
/// Ticks whose timing is kept for the summaries: the latest 10 minutes at 1 kHz.
const TIMING_CAPACITY: usize = 600_000;

fn lock<T>(mutex: &Mutex<T>) -> MutexGuard<'_, T> {
    // A panic while holding the lock cannot leave these plain values inconsistent.
    mutex
        .lock()
        .unwrap_or_else(std::sync::PoisonError::into_inner)
}

/// The lock if it is free now: the coil thread never waits for a reader (a reader preempted
/// while holding a lock would otherwise stall a real-time thread behind a normal one).
fn try_lock<T>(mutex: &Mutex<T>) -> Option<MutexGuard<'_, T>> {
    match mutex.try_lock() {
        Ok(guard) => Some(guard),
        Err(TryLockError::Poisoned(e)) => Some(e.into_inner()),
        Err(TryLockError::WouldBlock) => None,
    }
}

/// The coil loop: a thread that updates the coil currents at a fixed rate from the latest field
/// command, with the watchdog (see the module docs of [`crate::lab`]).
///
/// Dropping it stops it as [`CoilLoop::stop`] does: the currents ramp to zero and the driver is
/// zeroed before the thread ends.
#[derive(Debug)]
pub struct CoilLoop {
    shared: Arc<Shared>,
    thread: Option<JoinHandle<LoopReport>>,
    clock: Clock,
    coils: CoilSystem,
    calibration: Option<CoilCalibration>,
    calibration_grid: Option<Arc<CalibrationGrid>>,
    watchdog: Watchdog,
    stop_bound: Duration,
    report: Option<Result<LoopReport, Error>>,
    /// The rig and its field per ampere and offset (T) at the workspace centre (the world
    /// origin), for a position that is not finite or where the model fails.
    rig: Option<(RigModel, ActuationMatrix, Vector3)>,
}

impl CoilLoop {
    /// Validates the settings and starts the coil thread on `driver`, currents zero until the
    /// first command. `clock` is the poses' time base.
    pub fn start<D: CoilDriver + 'static>(
        driver: D,
        settings: LoopSettings,
        clock: Clock,
    ) -> Result<Self, Error> {
        settings.validate()?;
        let rig = match &settings.rig {
            Some(r) => {
                let (matrix, offset) = rig_matrix(r, &Vector3::zeros())?;
                Some((r.clone(), matrix, offset))
            }
            None => None,
        };
        let stop_bound = Duration::from_secs_f64(settings.stop_bound().min(1e6));
        let shared = Arc::new(Shared {
            inputs: Mutex::new(Inputs::default()),
            samples: Mutex::new(Ring::new(MAX_PENDING_SAMPLES)),
            events: Mutex::new(Vec::with_capacity(LOCAL_PENDING)),
            status: Mutex::new(LoopStatus {
                running: true,
                ..LoopStatus::default()
            }),
            running: AtomicBool::new(true),
            granted: Mutex::new(None),
        });
        let thread_shared = Arc::clone(&shared);
        let thread_clock = clock.clone();
        let (coils, calibration, watchdog) =
            (settings.coils, settings.calibration, settings.watchdog);
        let calibration_grid = settings.calibration_grid.clone();
        // Every buffer of the loop is allocated and touched here, before the first tick; the
        // thread then asks for its scheduling class and says so before it starts ticking.
        let timing = Timing {
            jitter: Samples::preallocated(TIMING_CAPACITY),
            period: Samples::preallocated(TIMING_CAPACITY),
            command_latency: Samples::preallocated(TIMING_CAPACITY / 10),
            capture_latency: Samples::preallocated(TIMING_CAPACITY / 10),
        };
        let (ready, started) = std::sync::mpsc::sync_channel(1);
        let thread = std::thread::Builder::new()
            .name("pathfollow-coils".into())
            .spawn(move || {
                run(
                    driver,
                    &thread_shared,
                    &settings,
                    &thread_clock,
                    timing,
                    &ready,
                )
            })
            .map_err(|e| device_error(std::format!("cannot start the coil thread: {e}")))?;
        // The thread sends once it has its scheduling (or drops the sender if it panicked).
        let _ = started.recv();
        Ok(Self {
            shared,
            thread: Some(thread),
            clock,
            coils,
            calibration,
            calibration_grid,
            watchdog,
            stop_bound,
            report: None,
            rig,
        })
    }

    /// The loop's clock.
    pub fn clock(&self) -> &Clock {
        &self.clock
    }

    /// The watchdog settings.
    pub fn watchdog(&self) -> &Watchdog {
        &self.watchdog
    }

    /// A valid pose arrived at `arrival`: resets the pose timeout.
    pub fn pose_arrived(&self, arrival: Instant) {
        let mut inputs = lock(&self.shared.inputs);
        inputs.last_pose = Some(arrival);
        inputs.first_pose.get_or_insert(arrival);
    }

    /// A new field command from the pose captured at `capture` (s) at `position` (m, world),
    /// which arrived at `arrival`: the coil thread applies it from its next tick. The currents
    /// are computed with the calibration when the settings have one, else with the grid
    /// calibration interpolated at `position`, else with the inverse field-per-ampere matrix
    /// of the coil model at `position` (the centre's when that is singular or the position is
    /// not finite). With a rig ([`LoopSettings::rig`]), its field per ampere and offset at
    /// `position` (the centre's when the position is not finite or the model fails there).
    pub fn command(
        &self,
        command: &FieldCommand,
        position: &Vector3,
        capture: f64,
        arrival: Instant,
    ) {
        let centre =
            || Matrix3::from_diagonal(&self.coils.centre_field_per_ampere().map(|k| 1.0 / k));
        let rig = self.rig.as_ref().map(|(model, matrix, offset)| {
            position
                .iter()
                .all(|v| v.is_finite())
                .then(|| rig_matrix(model, position).ok())
                .flatten()
                .unwrap_or((*matrix, *offset))
        });
        let (inverse, offset) = match (&self.calibration, &self.calibration_grid) {
            _ if rig.is_some() => (Matrix3::identity(), rig.map_or(Vector3::zeros(), |r| r.1)),
            (Some(c), _) => (c.inverse_gain().unwrap_or_else(|_| centre()), c.offset),
            (None, Some(grid)) if position.iter().all(|v| v.is_finite()) => {
                let (gain, offset) = grid.at(position);
                (gain.try_inverse().unwrap_or_else(centre), offset)
            }
            _ => (coil_inverse(&self.coils, position), Vector3::zeros()),
        };
        let mut inputs = lock(&self.shared.inputs);
        inputs.command = Some(Held {
            command: *command,
            inverse,
            offset,
            rig: rig.map(|r| r.0),
            capture,
            arrival,
            applied: false,
        });
        inputs.commands += 1;
    }

    /// Reports a fault: the field ramps to zero and the loop ends. The first fault reported is
    /// the one kept.
    pub fn fault(&self, cause: Cause) {
        lock(&self.shared.inputs).fault.get_or_insert(cause);
    }

    /// Whether the coil thread still runs (it ends by itself on a terminal watchdog cause).
    pub fn running(&self) -> bool {
        self.shared.running.load(Ordering::Acquire)
    }

    /// The loop's state now.
    pub fn status(&self) -> LoopStatus {
        *lock(&self.shared.status)
    }

    /// The samples kept since the last drain, in time order.
    pub fn drain_samples(&self) -> Vec<CoilSample> {
        lock(&self.shared.samples).drain()
    }

    /// What the OS granted the coil thread, once it has started.
    pub fn realtime(&self) -> Option<Granted> {
        lock(&self.shared.granted).clone()
    }

    /// The watchdog events since the last drain, in time order.
    pub fn drain_events(&self) -> Vec<Event> {
        core::mem::take(&mut *lock(&self.shared.events))
    }

    /// Stops the loop: the currents ramp to zero, the driver is zeroed, the thread joined.
    /// Returns the report (also on later calls). The report's events are every event of the
    /// run, drained or not.
    ///
    /// Waits at most [`LoopSettings::stop_bound`]: a coil thread still inside the driver's
    /// `apply` or `zero` then is left behind (it zeroes the driver if the call ever returns)
    /// and the result is an error saying that the coils may still be energised.
    pub fn stop(&mut self) -> Result<LoopReport, Error> {
        if let Some(report) = &self.report {
            return report.clone();
        }
        self.fault(Cause::Stopped);
        let report = match self.thread.take() {
            Some(thread) => {
                let deadline = Instant::now() + self.stop_bound;
                while !thread.is_finished() && Instant::now() < deadline {
                    std::thread::sleep(Duration::from_micros(500));
                }
                if thread.is_finished() {
                    thread
                        .join()
                        .map_err(|_| device_error("the coil thread panicked"))
                } else {
                    Err(device_error(std::format!(
                        "the coil thread did not end within {:.3} s of the stop: the coil \
                         driver's apply() or zero() does not return, the coils may still be \
                         energised",
                        self.stop_bound.as_secs_f64()
                    )))
                }
            }
            None => Ok(LoopReport::default()),
        };
        self.report = Some(report.clone());
        report
    }
}

impl Drop for CoilLoop {
    fn drop(&mut self) {
        let _ = self.stop();
    }
}

/// What the coil thread is doing.
#[derive(Clone, Copy, Debug)]
enum Mode {
    /// No command yet: zero currents.
    Idle,
    /// Applying the held command.
    Active,
    /// Ramping from `from` (A) over `duration` (s) from `start`.
    Ramping {
        from: Currents,
        start: Instant,
        duration: f64,
        cause: Cause,
    },
    /// Zero after a ramp.
    Zero { cause: Cause },
}

/// Zeroes the driver when the coil thread ends, however it ends.
struct ZeroOnExit<D: CoilDriver> {
    driver: D,
    zeroed: bool,
}

impl<D: CoilDriver> Drop for ZeroOnExit<D> {
    fn drop(&mut self) {
        if !self.zeroed {
            let _ = self.driver.zero();
        }
    }
}

struct Timing {
    jitter: Samples,
    period: Samples,
    command_latency: Samples,
    capture_latency: Samples,
}

/// What the coil thread holds between ticks besides the report: copies of the shared state
/// for the ticks whose lock is taken by a reader, and what waits to be handed over.
struct Local {
    inputs: Inputs,
    samples: Ring<CoilSample>,
    events: Vec<Event>,
    max_jitter: f64,
}

impl Local {
    fn new() -> Self {
        Self {
            inputs: Inputs::default(),
            samples: Ring::new(LOCAL_PENDING),
            events: Vec::with_capacity(LOCAL_PENDING),
            max_jitter: 0.0,
        }
    }

    /// Hands the pending samples and events over when their locks are free (always when
    /// `wait`).
    fn hand_over(&mut self, shared: &Shared, wait: bool) {
        fn take<T>(mutex: &Mutex<T>, wait: bool) -> Option<MutexGuard<'_, T>> {
            if wait {
                Some(lock(mutex))
            } else {
                try_lock(mutex)
            }
        }
        if !self.samples.is_empty()
            && let Some(mut samples) = take(&shared.samples, wait)
        {
            self.samples.move_into(&mut samples);
        }
        if !self.events.is_empty()
            && let Some(mut events) = take(&shared.events, wait)
        {
            events.append(&mut self.events);
        }
    }
}

fn run<D: CoilDriver>(
    driver: D,
    shared: &Shared,
    settings: &LoopSettings,
    clock: &Clock,
    mut timing: Timing,
    ready: &std::sync::mpsc::SyncSender<()>,
) -> LoopReport {
    let mut guard = ZeroOnExit {
        driver,
        zeroed: false,
    };
    let mut report = LoopReport {
        events: Vec::with_capacity(LOCAL_PENDING),
        ..LoopReport::default()
    };
    let mut local = Local::new();
    let granted = realtime::promote(&settings.realtime);
    *lock(&shared.granted) = Some(granted.clone());
    let _ = ready.send(());
    let cause = tick_loop(
        &mut guard.driver,
        shared,
        settings,
        clock,
        &mut report,
        &mut timing,
        &mut local,
    );
    report.cause = Some(cause);
    match guard.driver.zero() {
        Ok(()) => report.zeroed = true,
        Err(e) => report.zero_error = Some(e),
    }
    guard.zeroed = true;
    // The log's last sample is what the coils were left with.
    local.samples.push(CoilSample {
        time: clock.now(),
        field: Vector3::zeros(),
        currents: Vector3::zeros(),
        saturated: [false; 3],
        channel_currents: Currents::zeros(settings.channels()),
        given_up: GivenUp::default(),
    });
    if report.zeroed
        && !report
            .events
            .last()
            .is_some_and(|e| e.action == Action::Zeroed)
    {
        let event = Event {
            time: clock.now(),
            cause,
            action: Action::Zeroed,
            current: 0.0,
        };
        report.events.push(event);
        local.events.push(event);
    }
    local.hand_over(shared, true);
    realtime::release(&granted);
    report.realtime = granted;
    report.samples_lost = lock(&shared.samples).lost() + local.samples.lost();
    report.jitter = timing.jitter.summary();
    report.period = timing.period.summary();
    report.command_latency = timing.command_latency.summary();
    report.capture_latency = timing.capture_latency.summary();
    report.commands = lock(&shared.inputs).commands;
    shared.running.store(false, Ordering::Release);
    let mut status = lock(&shared.status);
    status.running = false;
    status.active = false;
    status.tripped = Some(cause);
    report
}

/// The ramp's duration (s) from `from` (A): the longest `|I_k| / slew_k` (A/s; infinite for a
/// channel without a slew limit), at least `minimum` (s).
fn ramp_duration(from: &Currents, slew: &[f64; MAX_CHANNELS], minimum: f64) -> f64 {
    from.as_slice()
        .iter()
        .zip(slew)
        .map(|(i, s)| math::abs(*i) / s)
        .fold(minimum, f64::max)
}

/// What one tick asks of the coils.
#[derive(Clone, Copy, Debug)]
struct Tick {
    /// The field (T) the currents make at the target (the command's, scaled by the limits).
    field: Vector3,
    currents: Currents,
    saturated: [bool; 3],
    limited: bool,
    given_up: GivenUp,
    direction_error: f64,
}

fn record(local: &mut Local, report: &mut LoopReport, event: Event) {
    report.events.push(event);
    local.events.push(event);
}

/// The shared inputs now, or (their lock taken by a reader) the last copy; whether the held
/// command is used for the first time.
fn read_inputs(shared: &Shared, local: &mut Local) -> bool {
    let Some(mut inputs) = try_lock(&shared.inputs) else {
        return false;
    };
    let first_use = match &mut inputs.command {
        Some(h) if !h.applied => {
            h.applied = true;
            true
        }
        _ => false,
    };
    local.inputs = *inputs;
    first_use
}

/// The ticks, until a terminal cause; returns it. The driver is zeroed by the caller.
///
/// Nothing here allocates or waits for a lock: the buffers are preallocated (the report's
/// events grow only past [`LOCAL_PENDING`] watchdog events), the shared state is read and
/// written only when its lock is free ([`try_lock`]).
fn tick_loop<D: CoilDriver>(
    driver: &mut D,
    shared: &Shared,
    settings: &LoopSettings,
    clock: &Clock,
    report: &mut LoopReport,
    timing: &mut Timing,
    local: &mut Local,
) -> Cause {
    let period = Duration::from_secs_f64(1.0 / settings.rate);
    let period_ns = period.as_nanos().max(1) as u64;
    let watchdog = settings.watchdog;
    let pose_timeout = Duration::from_secs_f64(watchdog.pose_timeout);
    let lost_after = Duration::from_secs_f64(watchdog.lost_after);
    let limits: DriverLimits = settings.coils.limits(settings.frequency);
    let channels = settings.channels();
    let mut slew = [f64::INFINITY; MAX_CHANNELS];
    if settings.rig.is_none() {
        slew[..3].copy_from_slice(&slew_limits(&settings.coils));
    }
    let mut rig_channels = [Channel {
        max_current: 0.0,
        resistance: 1.0,
    }; MAX_CHANNELS];
    if let Some(rig) = &settings.rig {
        rig_channels[..channels].copy_from_slice(rig.channels());
    }
    let rig_channels = &rig_channels[..channels];
    let drives_rig = settings.rig.is_some();
    let sleeper = Sleeper::new(settings.realtime.spin);
    let start = Instant::now();
    let mut tick: u64 = 0;
    let mut epoch = start;
    let mut mode = Mode::Idle;
    let zeros = Currents::zeros(channels);
    let mut currents = zeros;
    let mut previous: Option<Instant> = None;
    let mut late_streak: u32 = 0;
    let mut next_sample = clock.at(start);
    loop {
        tick += 1;
        let deadline = epoch + Duration::from_nanos(period_ns.saturating_mul(tick));
        sleeper.sleep_until(deadline);
        let now = Instant::now();
        let late = now.saturating_duration_since(deadline);
        report.ticks += 1;
        if late > period {
            // Every deadline already past is missed: a stall of k periods misses k of them.
            let missed = (late.as_nanos() / u128::from(period_ns)).max(1);
            let missed = u32::try_from(missed).unwrap_or(u32::MAX);
            report.missed += u64::from(missed);
            late_streak = late_streak.saturating_add(missed);
            // Skip the ticks already past instead of bursting to catch up.
            epoch = now;
            tick = 0;
        } else {
            late_streak = 0;
        }
        timing.jitter.push(late.as_secs_f64());
        local.max_jitter = local.max_jitter.max(late.as_secs_f64());
        if let Some(p) = previous {
            timing
                .period
                .push(now.saturating_duration_since(p).as_secs_f64());
        }
        previous = Some(now);
        let t = clock.at(now);

        let first_use = read_inputs(shared, local);
        let Inputs {
            command: held,
            last_pose,
            first_pose,
            fault,
            ..
        } = local.inputs;

        let since_pose = last_pose.map(|p| now.saturating_duration_since(p));
        let wanted = if let Some(cause) = fault {
            Some(cause)
        } else if late_streak >= watchdog.max_missed {
            Some(Cause::DeadlineMisses)
        } else if first_pose.is_some() && since_pose.is_none_or(|d| d > lost_after) {
            Some(Cause::Lost)
        } else if since_pose.is_some_and(|d| d > pose_timeout) {
            Some(Cause::PoseTimeout)
        } else {
            None
        };

        mode = match (mode, wanted) {
            // A loop this far behind cannot time a ramp, and its currents are already stale:
            // the caller zeroes the driver at once.
            (_, Some(Cause::DeadlineMisses)) => return Cause::DeadlineMisses,
            (Mode::Idle, Some(cause)) if cause.is_terminal() => return cause,
            (Mode::Idle, _) if held.is_some() && wanted.is_none() => Mode::Active,
            (Mode::Active, Some(cause)) => {
                let duration = ramp_duration(&currents, &slew, watchdog.ramp_time);
                record(local, report, event(t, cause, Action::Ramp, &currents));
                Mode::Ramping {
                    from: currents,
                    start: now,
                    duration,
                    cause,
                }
            }
            (
                Mode::Ramping {
                    from,
                    start,
                    duration,
                    cause,
                },
                wanted,
            ) => match wanted {
                None if held.is_some() => {
                    record(local, report, event(t, cause, Action::Resumed, &currents));
                    Mode::Active
                }
                Some(new) if new.is_terminal() && !cause.is_terminal() => Mode::Ramping {
                    from,
                    start,
                    duration,
                    cause: new,
                },
                _ => mode,
            },
            (Mode::Zero { cause }, None) if held.is_some() => {
                record(local, report, event(t, cause, Action::Resumed, &currents));
                Mode::Active
            }
            (Mode::Zero { .. }, Some(new)) if new.is_terminal() => return new,
            (m, _) => m,
        };

        let command = match (mode, held) {
            (Mode::Active, Some(h)) => {
                let command = match &h.rig {
                    Some(matrix) => {
                        let a = tick_channels(&h.command, matrix, &h.offset, rig_channels, t);
                        let limited = a.given_up.magnitude;
                        Tick {
                            field: a.field + h.offset,
                            currents: Currents::from_allocation(&a),
                            saturated: [limited; 3],
                            limited: a.given_up.any(),
                            given_up: a.given_up,
                            direction_error: a.field_direction_error,
                        }
                    }
                    None => {
                        let c = tick_currents(&h.command, &h.inverse, &h.offset, &limits, t);
                        Tick {
                            field: c.field,
                            currents: Currents::pairs(&c.currents),
                            saturated: [0, 1, 2]
                                .map(|k| c.saturation.current[k] || c.saturation.voltage[k]),
                            limited: c.saturation.any(),
                            given_up: GivenUp::default(),
                            direction_error: 0.0,
                        }
                    }
                };
                if first_use {
                    timing
                        .command_latency
                        .push(now.saturating_duration_since(h.arrival).as_secs_f64());
                    timing.capture_latency.push(t - h.capture);
                }
                if command.limited {
                    report.saturated += 1;
                }
                report.max_direction_error =
                    report.max_direction_error.max(command.direction_error);
                Some(command)
            }
            _ => None,
        };
        currents = match (mode, command) {
            (Mode::Active, Some(c)) => c.currents,
            (
                Mode::Ramping {
                    from,
                    start,
                    duration,
                    ..
                },
                _,
            ) => {
                let elapsed = now.saturating_duration_since(start).as_secs_f64();
                let remaining = if duration > 0.0 {
                    (1.0 - elapsed / duration).max(0.0)
                } else {
                    0.0
                };
                from.scaled(remaining)
            }
            _ => zeros,
        };
        let applied = if drives_rig {
            driver.apply_channels(&currents)
        } else {
            driver.apply(&currents.to_vector3())
        };
        if let Err(e) = applied {
            report.driver_error = Some(e);
            record(
                local,
                report,
                event(t, Cause::DriverError, Action::Ramp, &currents),
            );
            return Cause::DriverError;
        }
        if let Mode::Ramping { cause, .. } = mode
            && currents.is_zero()
        {
            let zeroed = driver.zero();
            if let Err(e) = zeroed {
                report.driver_error = Some(e);
                return Cause::DriverError;
            }
            record(local, report, event(t, cause, Action::Zeroed, &zeros));
            if cause.is_terminal() {
                return cause;
            }
            mode = Mode::Zero { cause };
        }

        if t >= next_sample {
            next_sample = if settings.sample_period > 0.0 {
                (next_sample + settings.sample_period).max(t)
            } else {
                t
            };
            local.samples.push(CoilSample {
                time: t,
                field: command.map_or_else(Vector3::zeros, |c| c.field),
                currents: if drives_rig {
                    Vector3::zeros()
                } else {
                    currents.to_vector3()
                },
                saturated: command.map_or([false; 3], |c| c.saturated),
                channel_currents: currents,
                given_up: command.map_or_else(GivenUp::default, |c| c.given_up),
            });
        }
        local.hand_over(shared, false);
        if let Some(mut status) = try_lock(&shared.status) {
            *status = LoopStatus {
                running: true,
                active: matches!(mode, Mode::Active),
                ticks: report.ticks,
                missed: report.missed,
                tripped: match mode {
                    Mode::Ramping { cause, .. } | Mode::Zero { cause } => Some(cause),
                    _ => None,
                },
                max_jitter: local.max_jitter,
            };
        }
    }
}

fn event(time: f64, cause: Cause, action: Action, currents: &Currents) -> Event {
    Event {
        time,
        cause,
        action,
        current: currents.amax(),
    }
}
