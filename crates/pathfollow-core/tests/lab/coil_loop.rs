//! The coil loop and its watchdog against a recording driver and the virtual lab.
//!
//! Timing here is wall-clock on a possibly loaded machine: the assertions bound what the
//! watchdog must do (zero within its timeout plus the ramp plus a generous scheduling margin),
//! never how fast the loop is.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use super::{MARGIN, command};
use pathfollow_core::coils::CoilSystem;
use pathfollow_core::experiments;
use pathfollow_core::lab::{
    Action, Cause, Clock, CoilDriver, CoilLoop, Faults, LoopSettings, PoseSource, Realtime,
    Scheduling, VirtualLab, VirtualLabSettings, Watchdog,
};
use pathfollow_core::sim::{Actuation, ControlSample, Observer, SimConfig, Simulation};
use pathfollow_core::{Controller, Error, Vector3};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

#[derive(Clone, Default)]
struct Recording {
    applied: Arc<Mutex<Vec<(Instant, Vector3)>>>,
    zeroed: Arc<Mutex<u32>>,
    fail_after: Option<usize>,
}

impl CoilDriver for Recording {
    fn apply(&mut self, currents: &Vector3) -> Result<(), Error> {
        let mut applied = self.applied.lock().unwrap();
        if self.fail_after.is_some_and(|n| applied.len() >= n) {
            return Err(Error::Device {
                message: "test driver failure".into(),
            });
        }
        applied.push((Instant::now(), *currents));
        Ok(())
    }
    fn zero(&mut self) -> Result<(), Error> {
        *self.zeroed.lock().unwrap() += 1;
        self.applied
            .lock()
            .unwrap()
            .push((Instant::now(), Vector3::zeros()));
        Ok(())
    }
}

fn settings() -> LoopSettings {
    LoopSettings::new(CoilSystem::default(), 2.6)
}

#[test]
fn pose_timeout_ramps_to_zero_within_the_slew_limits_and_resumes() {
    let driver = Recording::default();
    let applied = Arc::clone(&driver.applied);
    let clock = Clock::starting_now(0.0);
    let mut lp = CoilLoop::start(driver, settings(), clock.clone()).unwrap();
    let feed = |lp: &CoilLoop| {
        super::pose_now(lp);
    };
    for _ in 0..5 {
        feed(&lp);
        std::thread::sleep(Duration::from_millis(40));
    }
    let last_pose = Instant::now();
    feed(&lp);
    std::thread::sleep(Duration::from_millis(400));
    // Poses come back: the field is on again.
    for _ in 0..5 {
        feed(&lp);
        std::thread::sleep(Duration::from_millis(40));
    }
    let report = lp.stop().unwrap();
    assert_eq!(report.cause, Some(Cause::Stopped));
    assert!(report.zeroed);
    let applied = applied.lock().unwrap().clone();
    // Zero from pose_timeout + ramp (+ margin) after the last pose until the poses resumed.
    let watchdog = Watchdog::default();
    let slew = CoilSystem::default()
        .pairs
        .map(|p| p.max_voltage / p.inductance);
    let zero_by = last_pose
        + Duration::from_secs_f64(watchdog.pose_timeout + watchdog.ramp_time + 0.01 + MARGIN);
    let resumed = last_pose + Duration::from_millis(400);
    let off: Vec<_> = applied
        .iter()
        .filter(|(t, _)| *t > zero_by && *t < resumed)
        .collect();
    assert!(!off.is_empty());
    assert!(off.iter().all(|(_, c)| *c == Vector3::zeros()));
    let on_before = applied
        .iter()
        .filter(|(t, c)| *t < last_pose && c.amax() > 0.0)
        .count();
    let on_after = applied
        .iter()
        .filter(|(t, c)| *t > resumed && c.amax() > 0.0)
        .count();
    assert!(on_before > 50 && on_after > 50, "{on_before} {on_after}");
    // The ramp: no step larger than the slew limit allows over its interval (plus the
    // rotating field's own change at 1 kHz, which the command makes anyway).
    let ramp = report
        .events
        .iter()
        .find(|e| e.action == Action::Ramp)
        .unwrap();
    assert_eq!(ramp.cause, Cause::PoseTimeout);
    assert!(report.events.iter().any(|e| e.action == Action::Resumed));
    let start = applied
        .iter()
        .position(|(t, _)| clock.at(*t) >= ramp.time)
        .unwrap();
    let mut ramp_steps = 0;
    for pair in applied[start..].windows(2) {
        let dt = pair[1].0.duration_since(pair[0].0).as_secs_f64();
        let change = pair[1].1 - pair[0].1;
        for (step, limit) in change.iter().zip(slew) {
            assert!(step.abs() <= limit * dt * 1.01 + 1e-9, "{step} A in {dt} s");
        }
        ramp_steps += 1;
        if pair[1].1 == Vector3::zeros() {
            break;
        }
    }
    assert!(ramp_steps >= 5, "the ramp took {ramp_steps} ticks");
}

#[test]
fn a_reported_fault_zeroes_and_ends_the_loop() {
    let driver = Recording::default();
    let applied = Arc::clone(&driver.applied);
    let zeroed = Arc::clone(&driver.zeroed);
    let clock = Clock::starting_now(0.0);
    let mut lp = CoilLoop::start(driver, settings(), clock.clone()).unwrap();
    let now = Instant::now();
    lp.pose_arrived(now);
    lp.command(&command(0.0), &Vector3::zeros(), 0.0, now);
    std::thread::sleep(Duration::from_millis(30));
    lp.fault(Cause::Exception);
    let faulted = Instant::now();
    let deadline = faulted + Duration::from_secs(2);
    while lp.running() && Instant::now() < deadline {
        std::thread::sleep(Duration::from_millis(1));
    }
    assert!(!lp.running());
    let report = lp.stop().unwrap();
    assert_eq!(report.cause, Some(Cause::Exception));
    assert!(*zeroed.lock().unwrap() >= 1);
    let applied = applied.lock().unwrap();
    assert_eq!(applied.last().unwrap().1, Vector3::zeros());
    let zero_at = applied.last().unwrap().0;
    assert!(zero_at.duration_since(faulted).as_secs_f64() < 0.02 + MARGIN);
    assert!(report.command_latency.count >= 1);
}

#[test]
fn dropping_the_loop_zeroes_the_driver() {
    let driver = Recording::default();
    let applied = Arc::clone(&driver.applied);
    {
        let lp = CoilLoop::start(driver, settings(), Clock::starting_now(0.0)).unwrap();
        let now = Instant::now();
        lp.pose_arrived(now);
        lp.command(&command(0.0), &Vector3::zeros(), 0.0, now);
        std::thread::sleep(Duration::from_millis(20));
    }
    let applied = applied.lock().unwrap();
    assert!(applied.iter().any(|(_, c)| c.amax() > 0.0));
    assert_eq!(applied.last().unwrap().1, Vector3::zeros());
}

#[test]
fn a_driver_error_ends_the_loop_and_is_reported() {
    let driver = Recording {
        fail_after: Some(20),
        ..Recording::default()
    };
    let zeroed = Arc::clone(&driver.zeroed);
    let mut lp = CoilLoop::start(driver, settings(), Clock::starting_now(0.0)).unwrap();
    let now = Instant::now();
    lp.pose_arrived(now);
    lp.command(&command(0.0), &Vector3::zeros(), 0.0, now);
    let deadline = Instant::now() + Duration::from_secs(2);
    while lp.running() && Instant::now() < deadline {
        std::thread::sleep(Duration::from_millis(1));
    }
    let report = lp.stop().unwrap();
    assert_eq!(report.cause, Some(Cause::DriverError));
    assert!(report.driver_error.is_some());
    assert!(*zeroed.lock().unwrap() >= 1, "the loop tries zero()");
}

#[test]
fn bad_settings_are_typed_errors() {
    let mut s = settings();
    s.rate = 0.0;
    assert!(CoilLoop::start(Recording::default(), s, Clock::default()).is_err());
    let mut s = settings();
    s.watchdog.lost_after = 0.01;
    assert!(CoilLoop::start(Recording::default(), s, Clock::default()).is_err());
    let mut s = settings();
    s.realtime.spin = 2e-3; // longer than the 1 ms period
    assert!(CoilLoop::start(Recording::default(), s, Clock::default()).is_err());
    let config = experiments::helix().unwrap().config;
    let bad = VirtualLabSettings {
        faults: Faults {
            drop_fraction: 1.5,
            ..Faults::default()
        },
        ..VirtualLabSettings::default()
    };
    assert!(VirtualLab::new(&config, bad).is_err());
}

/// A driver slower than the loop's period: every tick starts late, and after `max_missed` in a
/// row the loop stops, zeroed, with `DeadlineMisses`.
#[test]
fn persistent_deadline_misses_stop_the_loop_zeroed() {
    struct Slow(Recording);
    impl CoilDriver for Slow {
        fn apply(&mut self, currents: &Vector3) -> Result<(), Error> {
            std::thread::sleep(Duration::from_millis(3));
            self.0.apply(currents)
        }
        fn zero(&mut self) -> Result<(), Error> {
            self.0.zero()
        }
    }
    let driver = Recording::default();
    let zeroed = Arc::clone(&driver.zeroed);
    let mut s = settings();
    s.watchdog.max_missed = 5;
    let mut lp = CoilLoop::start(Slow(driver), s, Clock::starting_now(0.0)).unwrap();
    let now = Instant::now();
    lp.pose_arrived(now);
    lp.command(&command(0.0), &Vector3::zeros(), 0.0, now);
    let deadline = Instant::now() + Duration::from_secs(5);
    while lp.running() && Instant::now() < deadline {
        lp.pose_arrived(Instant::now());
        std::thread::sleep(Duration::from_millis(2));
    }
    let report = lp.stop().unwrap();
    assert_eq!(report.cause, Some(Cause::DeadlineMisses));
    assert!(report.missed >= 5, "{}", report.missed);
    assert!(report.zeroed && *zeroed.lock().unwrap() >= 1);
}

/// What the OS granted the coil thread is reported, never assumed: a refusal says why; asking
/// for nothing gets the normal class without notes. The ticks keep their deadlines either way
/// (they never start before one: the absolute sleep plus spin).
#[test]
fn the_coil_thread_reports_its_scheduling() {
    for realtime in [Realtime::default(), Realtime::none()] {
        let driver = Recording::default();
        let applied = Arc::clone(&driver.applied);
        let mut s = settings();
        s.realtime = realtime;
        let start = Instant::now();
        let mut lp = CoilLoop::start(driver, s, Clock::starting_now(0.0)).unwrap();
        // Wait for ticks rather than for a fixed time: a loaded machine may run the thread late
        // (the deadline only bounds a hung loop).
        let deadline = Instant::now() + Duration::from_secs(20);
        while applied.lock().unwrap().len() <= 20 && Instant::now() < deadline {
            std::thread::sleep(Duration::from_millis(10));
        }
        let granted = lp.realtime().expect("the thread has started");
        let report = lp.stop().unwrap();
        assert_eq!(report.realtime, granted);
        match granted.scheduling {
            Scheduling::Fifo(p) => assert_eq!(p, realtime.priority),
            _ if realtime.priority > 0 => assert!(!granted.notes.is_empty(), "{granted:?}"),
            _ => assert!(
                granted.notes.is_empty() && !granted.memory_locked,
                "{granted:?}"
            ),
        }
        // Tick k starts at or after start + k ms.
        let applied = applied.lock().unwrap();
        assert!(applied.len() > 20);
        assert!(report.jitter.count > 20 && report.jitter.mean >= 0.0);
        assert!(applied[10].0.duration_since(start) >= Duration::from_millis(10));
    }
}

/// The user's camera loop, as `pathfollow.lab.run` runs it, for `seconds` (s).
fn closed_loop(lab: &VirtualLab, seconds: f64) -> (Controller<pathfollow_core::path::Helix>, f64) {
    let config = plain_loop_config(seconds);
    let mut controller = Controller::new(config.path, config.gains, config.controller).unwrap();
    let lp = CoilLoop::start(
        lab.coils(),
        LoopSettings::new(lab.coil_system(), config.controller.field.frequency),
        lab.clock().clone(),
    )
    .unwrap();
    let worst = super::follow(lab, lp, &mut controller, seconds, |_| {});
    (controller, worst)
}

/// What a plain camera loop (no feedforward but the controller's own) does in the simulation:
/// the largest measured offset and the final arc length.
#[derive(Default)]
struct Worst {
    offset: f64,
    arc_length: f64,
}

impl Observer for Worst {
    fn on_control(&mut self, sample: &ControlSample) -> Result<(), Error> {
        if let Ok(out) = &sample.control {
            self.arc_length = out.frame.arc_length;
            if let Some(e) = out.error {
                self.offset = self.offset.max(e.d_y.abs().max(e.d_z.abs()));
            }
        }
        Ok(())
    }
}

/// The helix preset as a plain camera loop runs it: the controller's step only (the
/// simulation's actuation feedforwards and slip schedule are not part of `Controller.step`).
fn plain_loop_config(seconds: f64) -> SimConfig<pathfollow_core::path::Helix> {
    let mut config = experiments::helix().unwrap().config;
    config.actuation = Actuation::default();
    config.slip_feedforward = false;
    config.duration = seconds;
    config
}

#[test]
fn the_swimmer_follows_the_helix_in_the_virtual_lab_as_in_simulation() {
    let seconds = 4.0;
    let config = plain_loop_config(seconds);
    let mut reference = Worst::default();
    Simulation::new(config.clone())
        .unwrap()
        .run(&mut reference)
        .unwrap();
    let lab = VirtualLab::new(&config, VirtualLabSettings::default()).unwrap();
    let (controller, worst) = closed_loop(&lab, seconds);
    let s = controller.state().arc_length().unwrap();
    // The lab starts in zero field (the simulation with the field already turning) and its
    // command reaches the coils within a tick instead of at the next 1 ms step.
    let advance = (s - 0.5e-3) / (reference.arc_length - 0.5e-3);
    eprintln!(
        "virtual lab: s = {s:.5} m, worst offset {worst:.2e} m; simulation: s = {:.5} m, worst \
         offset {:.2e} m",
        reference.arc_length, reference.offset
    );
    assert!(
        (0.7..1.3).contains(&advance),
        "s = {s} m, simulation {} m",
        reference.arc_length
    );
    assert!(
        worst < 1.5 * reference.offset + 0.3e-3,
        "largest measured offset {worst} m, simulation {} m",
        reference.offset
    );
    assert!(!lab.left_workspace());
    let counters = lab.counters();
    assert!(counters.delivered >= 80, "{counters:?}");
}

#[test]
fn a_frozen_camera_zeroes_the_field_within_two_periods_and_the_ramp() {
    let config = experiments::helix().unwrap().config;
    let freeze = 1.0;
    let lab = VirtualLab::new(
        &config,
        VirtualLabSettings {
            faults: Faults {
                freeze_at: Some(freeze),
                ..Faults::default()
            },
            ..VirtualLabSettings::default()
        },
    )
    .unwrap();
    let mut controller = Controller::new(config.path, config.gains, config.controller).unwrap();
    let mut camera = lab.camera();
    let mut lp = CoilLoop::start(
        lab.coils(),
        LoopSettings::new(lab.coil_system(), 2.6),
        lab.clock().clone(),
    )
    .unwrap();
    let mut last_time = f64::NEG_INFINITY;
    let mut zero_seen = None;
    while lab.clock().now() < freeze + 0.6 {
        if let Some(pose) = camera.read(Duration::from_millis(10)).unwrap()
            && pose.time > last_time
        {
            // A frozen frame repeats its capture time: not a valid new pose.
            last_time = pose.time;
            let arrival = Instant::now();
            lp.pose_arrived(arrival);
            let out = controller.step(&pose).unwrap();
            lp.command(&out.field, &pose.position, pose.time, arrival);
        }
        if zero_seen.is_none() && lab.clock().now() > freeze && lab.currents() == Vector3::zeros() {
            zero_seen = Some(lab.clock().now());
        }
    }
    let report = lp.stop().unwrap();
    let period = 0.04;
    // The last valid frame was captured before `freeze` and arrived a latency later.
    let latest = freeze + config.camera.latency + 2.0 * period + 0.011 + MARGIN;
    let zero = zero_seen.expect("the field was never zero");
    assert!(zero <= latest, "zero at {zero} s, allowed {latest} s");
    assert!(
        report
            .events
            .iter()
            .any(|e| e.cause == Cause::PoseTimeout && e.action == Action::Zeroed)
    );
}

#[test]
fn the_driver_times_out_by_itself_when_the_loop_dies() {
    let config = experiments::helix().unwrap().config;
    let lab = VirtualLab::new(&config, VirtualLabSettings::default()).unwrap();
    let mut coils = lab.coils();
    coils.apply(&Vector3::new(1.0, 0.5, 0.2)).unwrap();
    assert_eq!(lab.currents(), Vector3::new(1.0, 0.5, 0.2));
    std::thread::sleep(Duration::from_millis(80));
    lab.advance().unwrap();
    assert_eq!(lab.currents(), Vector3::zeros());
    assert_eq!(lab.counters().driver_timeouts, 1);
}
