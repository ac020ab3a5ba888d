//! The coil loop and the virtual lab driving an N-coil rig (the eight-coil preset): one
//! allocated current per channel at every tick, within each channel's limit, the field the
//! rig's model makes of them the commanded one; a failed channel held at zero; the watchdog's
//! ramp over every channel.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use super::{MARGIN, command};
use pathfollow_core::coils::{CoilRig, RigModel};
use pathfollow_core::experiments;
use pathfollow_core::lab::{
    Action, Cause, Clock, CoilDriver, CoilLoop, Currents, LoopSettings, PoseSource, VirtualLab,
    VirtualLabSettings,
};
use pathfollow_core::sim::{Actuation, ControlSample, Observer, SimConfig, Simulation};
use pathfollow_core::{Controller, Error, Vector3};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

/// A driver of a rig: records what it is handed; `apply` (the pairs') fails the test.
#[derive(Clone, Default)]
struct Channels {
    applied: Arc<Mutex<Vec<(Instant, Currents)>>>,
    pairs_calls: Arc<Mutex<u32>>,
}

impl CoilDriver for Channels {
    fn apply(&mut self, _: &Vector3) -> Result<(), Error> {
        *self.pairs_calls.lock().unwrap() += 1;
        Ok(())
    }
    fn apply_channels(&mut self, currents: &Currents) -> Result<(), Error> {
        self.applied
            .lock()
            .unwrap()
            .push((Instant::now(), *currents));
        Ok(())
    }
    fn zero(&mut self) -> Result<(), Error> {
        self.apply_channels(&Currents::zeros(8))
    }
}

fn rig_settings(rig: CoilRig) -> LoopSettings {
    LoopSettings {
        sample_period: 0.0,
        ..LoopSettings::for_rig(RigModel::Windings(rig), 2.6)
    }
}

/// Runs a rig's loop for `seconds` on commands at `position` (m); its samples and what the
/// driver got.
fn run_rig(
    rig: CoilRig,
    position: Vector3,
    seconds: f64,
) -> (
    Vec<pathfollow_core::lab::CoilSample>,
    Vec<(Instant, Currents)>,
    pathfollow_core::lab::LoopReport,
    u32,
) {
    let driver = Channels::default();
    let (applied, pairs_calls) = (Arc::clone(&driver.applied), Arc::clone(&driver.pairs_calls));
    let clock = Clock::starting_now(0.0);
    let mut lp = CoilLoop::start(driver, rig_settings(rig), clock.clone()).unwrap();
    let mut samples = Vec::new();
    let end = Instant::now() + Duration::from_secs_f64(seconds);
    while Instant::now() < end {
        let now = Instant::now();
        lp.pose_arrived(now);
        lp.command(&command(clock.at(now)), &position, clock.at(now), now);
        std::thread::sleep(Duration::from_millis(20));
        samples.extend(lp.drain_samples());
    }
    let report = lp.stop().unwrap();
    samples.extend(lp.drain_samples());
    let applied = applied.lock().unwrap().clone();
    let pairs_calls = *pairs_calls.lock().unwrap();
    (samples, applied, report, pairs_calls)
}

/// Checks every active sample of a rig's run: 8 currents within the limits, the rig's field of
/// them at `position` the command's field (within 1e-9 relative) when nothing was given up.
fn check_samples(rig: &CoilRig, position: &Vector3, samples: &[pathfollow_core::lab::CoilSample]) {
    let mut feasible = 0;
    for s in samples.iter().filter(|s| s.field != Vector3::zeros()) {
        let currents = s.channel_currents.as_slice();
        assert_eq!(currents.len(), 8);
        for (i, c) in currents.iter().zip(rig.channels()) {
            assert!(
                i.abs() <= c.max_current * (1.0 + 1e-12),
                "{i} A > {} A",
                c.max_current
            );
        }
        assert_eq!(
            s.currents,
            Vector3::zeros(),
            "the pairs' currents stay zero with a rig"
        );
        if !s.given_up.any() {
            feasible += 1;
            // The model evaluated independently of the loop's matrix: the rig's field of the
            // currents at the commanded position against the command sampled at the tick.
            let produced = rig.field(position, currents).unwrap();
            let commanded = command(s.time).sample(s.time);
            assert!(
                (produced - commanded).norm() <= 1e-9 * commanded.norm(),
                "produced {produced:?} T, commanded {commanded:?} T"
            );
        }
    }
    assert!(
        feasible > 50,
        "{feasible} feasible samples of {}",
        samples.len()
    );
}

#[test]
fn a_rig_loop_hands_the_driver_one_allocated_current_per_channel() {
    let rig = CoilRig::eight_coil();
    let position = Vector3::new(2e-3, -1e-3, 0.5e-3);
    let (samples, applied, report, pairs_calls) = run_rig(rig, position, 0.3);
    assert_eq!(report.cause, Some(Cause::Stopped));
    assert!(report.zeroed);
    assert_eq!(pairs_calls, 0, "a rig's loop never calls the pairs' apply");
    assert!(applied.iter().all(|(_, c)| c.len() == 8));
    assert!(applied.last().unwrap().1.is_zero());
    check_samples(&rig, &position, &samples);
    // The helix preset's field is well within the rig's reach: nothing given up.
    assert_eq!(report.saturated, 0, "{report:?}");
    assert!(report.max_direction_error < 1e-9);
}

#[test]
fn a_failed_channel_stays_at_zero_and_the_field_is_kept() {
    let rig = CoilRig::eight_coil().with_channel_limit(2, 0.0).unwrap();
    let position = Vector3::new(-1e-3, 1.5e-3, 0.0);
    let (samples, applied, report, _) = run_rig(rig, position, 0.3);
    assert_eq!(report.cause, Some(Cause::Stopped));
    assert!(applied.iter().all(|(_, c)| c.as_slice()[2] == 0.0));
    check_samples(&rig, &position, &samples);
}

#[test]
fn a_three_pair_driver_refuses_a_rigs_currents() {
    #[derive(Default)]
    struct Pairs;
    impl CoilDriver for Pairs {
        fn apply(&mut self, _: &Vector3) -> Result<(), Error> {
            Ok(())
        }
    }
    let clock = Clock::starting_now(0.0);
    let mut lp =
        CoilLoop::start(Pairs, rig_settings(CoilRig::eight_coil()), clock.clone()).unwrap();
    super::pose_now(&lp);
    std::thread::sleep(Duration::from_millis(100));
    let report = lp.stop().unwrap();
    assert_eq!(report.cause, Some(Cause::DriverError));
    let message = report.driver_error.unwrap().to_string();
    assert!(message.contains("8 channels"), "{message}");
}

#[test]
fn a_fault_ramps_every_channel_to_zero_within_the_ramp_time() {
    let driver = Channels::default();
    let applied = Arc::clone(&driver.applied);
    let clock = Clock::starting_now(0.0);
    let settings = rig_settings(CoilRig::eight_coil());
    let ramp_time = settings.watchdog.ramp_time;
    let mut lp = CoilLoop::start(driver, settings, clock.clone()).unwrap();
    for _ in 0..5 {
        super::pose_now(&lp);
        std::thread::sleep(Duration::from_millis(20));
    }
    let fault = Instant::now();
    lp.fault(Cause::Exception);
    while lp.running() && fault.elapsed() < Duration::from_secs(2) {
        std::thread::sleep(Duration::from_millis(5));
    }
    let report = lp.stop().unwrap();
    assert_eq!(report.cause, Some(Cause::Exception));
    let ramp = report
        .events
        .iter()
        .find(|e| e.action == Action::Ramp)
        .unwrap();
    let zeroed = report
        .events
        .iter()
        .find(|e| e.action == Action::Zeroed)
        .unwrap();
    assert!(ramp.current > 0.0);
    assert!(zeroed.time - ramp.time <= ramp_time + MARGIN);
    let applied = applied.lock().unwrap().clone();
    let start = applied
        .iter()
        .position(|(t, _)| clock.at(*t) >= ramp.time)
        .unwrap();
    // Every channel shrinks by the same factor towards zero: each current a fraction of the
    // ramp's first, of the same sign, never larger.
    let from = applied[start].1;
    let mut ticks = 0;
    for (_, c) in &applied[start..] {
        for (i, f) in c.as_slice().iter().zip(from.as_slice()) {
            assert!(
                i.abs() <= f.abs() * (1.0 + 1e-12) && i * f >= 0.0,
                "{i} A from {f} A"
            );
        }
        ticks += 1;
        if c.is_zero() {
            break;
        }
    }
    assert!(ticks >= 3, "the ramp took {ticks} ticks");
    assert!(applied.last().unwrap().1.is_zero());
}

#[test]
fn a_rig_and_a_pairs_calibration_are_refused() {
    let settings = LoopSettings {
        calibration: Some(pathfollow_core::coils::CoilCalibration {
            gain: pathfollow_core::swimmer::Matrix3::identity() * 1e-3,
            offset: Vector3::zeros(),
            samples: 0,
            residual_rms: Vector3::zeros(),
            residual_max: 0.0,
            condition: 1.0,
            gain_error: pathfollow_core::swimmer::Matrix3::zeros(),
            offset_error: Vector3::zeros(),
        }),
        ..rig_settings(CoilRig::eight_coil())
    };
    let error = CoilLoop::start(Channels::default(), settings, Clock::starting_now(0.0))
        .err()
        .unwrap();
    assert!(matches!(error, Error::Conflict { .. }), "{error}");
}

/// The helix preset on a rig as a plain camera loop runs it (the controller's step only).
fn rig_config(rig: CoilRig, seconds: f64) -> SimConfig<pathfollow_core::path::Helix> {
    let mut config = experiments::helix().unwrap().config;
    config.actuation = Actuation::default();
    config.slip_feedforward = false;
    config.duration = seconds;
    config.rig = Some(rig);
    config
}

/// The camera loop against the virtual lab of a rig for `seconds` (s): the arc length reached,
/// the largest measured offset (m), the largest current (A) per channel.
fn rig_closed_loop(lab: &VirtualLab, rig: &CoilRig, seconds: f64) -> (f64, f64, Vec<f64>) {
    let config = rig_config(*rig, seconds);
    let mut controller = Controller::new(config.path, config.gains, config.controller).unwrap();
    let lp = CoilLoop::start(
        lab.coils(),
        LoopSettings::for_rig(lab.rig().unwrap(), config.controller.field.frequency),
        lab.clock().clone(),
    )
    .unwrap();
    let mut largest = vec![0.0_f64; 8];
    let worst = super::follow(lab, lp, &mut controller, seconds, |samples| {
        for s in samples {
            for (m, i) in largest.iter_mut().zip(s.channel_currents.as_slice()) {
                *m = m.max(i.abs());
            }
        }
    });
    (controller.state().arc_length().unwrap(), worst, largest)
}

#[test]
fn the_virtual_lab_runs_the_helix_on_the_eight_coil_rig_as_the_simulation_does() {
    let seconds = 3.0;
    let rig = CoilRig::eight_coil();
    let config = rig_config(rig, seconds);
    #[derive(Default)]
    struct Arc(f64);
    impl Observer for Arc {
        fn on_control(&mut self, sample: &ControlSample) -> Result<(), Error> {
            if let Ok(out) = &sample.control {
                self.0 = out.frame.arc_length;
            }
            Ok(())
        }
    }
    let mut arc = Arc::default();
    Simulation::new(config).unwrap().run(&mut arc).unwrap();
    let reference = arc.0;
    for rig in [rig, rig.with_channel_limit(5, 0.0).unwrap()] {
        let lab =
            VirtualLab::new(&rig_config(rig, seconds), VirtualLabSettings::default()).unwrap();
        assert_eq!(lab.channels(), 8);
        let (s, worst, largest) = rig_closed_loop(&lab, &rig, seconds);
        eprintln!(
            "virtual lab on {:?}: s = {s:.5} m (simulation {reference:.5} m), worst offset \
             {worst:.2e} m, largest currents {largest:.3?} A",
            rig.channels()
                .iter()
                .map(|c| c.max_current)
                .collect::<Vec<_>>()
        );
        let advance = (s - 0.5e-3) / (reference - 0.5e-3);
        assert!(
            (0.7..1.3).contains(&advance),
            "s = {s} m, simulation {reference} m"
        );
        assert!(worst < 1e-3, "largest measured offset {worst} m");
        for (i, c) in largest.iter().zip(rig.channels()) {
            assert!(*i <= c.max_current * (1.0 + 1e-12));
        }
        assert!(largest.iter().any(|i| *i > 0.0));
        assert!(!lab.left_workspace());
        // The camera went on.
        assert!(lab.camera().now() >= seconds);
    }
}
