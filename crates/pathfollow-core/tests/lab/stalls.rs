//! The coil loop against drivers that stall or never return: a stall longer than the
//! watchdog's bound stops the run and zeroes at once; `stop` has a deadline whatever the
//! driver does; a [`ThreadedDriver`] keeps the loop's deadlines while its driver is stuck and
//! zeroes first when it comes back.
//!
//! Wall-clock timing on a possibly loaded machine: the assertions bound what must happen with
//! a scheduling margin, never how fast it happens.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use super::MARGIN;
use pathfollow_core::coils::CoilSystem;
use pathfollow_core::lab::{
    Cause, Clock, CoilDriver, CoilLoop, LoopSettings, Request, ThreadedDriver,
};
use pathfollow_core::{Error, Vector3};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

/// What a driver was asked, stamped with its own clock when each call began and ended.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Call {
    Apply(Vector3),
    Zero,
}

#[derive(Clone, Default)]
struct Log(Arc<Mutex<Vec<(Instant, Instant, Call)>>>);

impl Log {
    fn calls(&self) -> Vec<(Instant, Instant, Call)> {
        self.0.lock().unwrap().clone()
    }
}

/// A driver whose `apply` blocks for `stall` once, at its `stall_at`-th call, or (with
/// `gate`) until the gate opens; `zero` blocks likewise when `zero_gate` is given.
#[derive(Clone, Default)]
struct Stalling {
    log: Log,
    stall_at: Option<usize>,
    stall: Duration,
    gate: Option<Arc<AtomicBool>>,
    zero_gate: Option<Arc<AtomicBool>>,
}

fn wait_open(gate: &AtomicBool) {
    while !gate.load(Ordering::Acquire) {
        std::thread::sleep(Duration::from_millis(1));
    }
}

impl CoilDriver for Stalling {
    fn apply(&mut self, currents: &Vector3) -> Result<(), Error> {
        let began = Instant::now();
        let count = self.log.0.lock().unwrap().len();
        if self.stall_at == Some(count) {
            match &self.gate {
                Some(gate) => wait_open(gate),
                None => std::thread::sleep(self.stall),
            }
        }
        self.log
            .0
            .lock()
            .unwrap()
            .push((began, Instant::now(), Call::Apply(*currents)));
        Ok(())
    }
    fn zero(&mut self) -> Result<(), Error> {
        let began = Instant::now();
        if let Some(gate) = &self.zero_gate {
            wait_open(gate);
        }
        self.log
            .0
            .lock()
            .unwrap()
            .push((began, Instant::now(), Call::Zero));
        Ok(())
    }
}

fn settings() -> LoopSettings {
    let mut s = LoopSettings::new(CoilSystem::default(), 2.6);
    // Short bounds keep the tests fast: 20 ms of missed deadlines, 0.3 s to stop.
    s.watchdog.max_missed = 20;
    s.stop_timeout = 0.3;
    s
}

/// Feeds a fresh pose and command every 10 ms until `until`, or until the loop ends.
fn feed(lp: &CoilLoop, until: Instant) {
    let _clock = lp.clock().clone();
    while Instant::now() < until && lp.running() {
        super::pose_now(lp);
        std::thread::sleep(Duration::from_millis(10));
    }
}

fn wait_ended(lp: &CoilLoop, within: Duration) {
    let deadline = Instant::now() + within;
    while lp.running() && Instant::now() < deadline {
        std::thread::sleep(Duration::from_millis(1));
    }
}

/// A single 400 ms stall of `apply` (20 times the 20 ms bound) stops the run with
/// `DeadlineMisses`, and the driver's next call, as soon as the stall ends, is `zero`: no tick
/// reapplies the stale currents, no ramp starts from them.
#[test]
fn one_long_stall_of_apply_stops_the_run_and_zeroes_at_once() {
    let driver = Stalling {
        stall_at: Some(100),
        stall: Duration::from_millis(400),
        ..Stalling::default()
    };
    let log = driver.log.clone();
    let mut lp = CoilLoop::start(driver, settings(), Clock::starting_now(0.0)).unwrap();
    feed(&lp, Instant::now() + Duration::from_secs(2));
    wait_ended(&lp, Duration::from_secs(1));
    let report = lp.stop().unwrap();
    assert_eq!(report.cause, Some(Cause::DeadlineMisses), "{report:?}");
    assert!(report.zeroed);
    assert!(report.missed >= 20, "{}", report.missed);
    let calls = log.calls();
    let stalled = calls
        .iter()
        .position(|(began, ended, _)| ended.duration_since(*began) >= Duration::from_millis(390))
        .expect("the stalled apply");
    let (_, stall_end, _) = calls[stalled];
    let after = &calls[stalled + 1..];
    assert_eq!(after.first().map(|c| c.2), Some(Call::Zero), "{after:?}");
    let zero_at = after[0].0.duration_since(stall_end).as_secs_f64();
    assert!(zero_at < 0.002 + MARGIN, "zero {zero_at} s after the stall");
    // Nothing else: the stale currents are never applied again.
    assert_eq!(after.len(), 1, "{after:?}");
}

/// A driver whose `apply` never returns: `stop` returns within its bound with an error saying
/// that the coils may still be energised, and the thread left behind zeroes the driver when the
/// call comes back.
#[test]
fn stop_has_a_deadline_when_apply_never_returns() {
    let gate = Arc::new(AtomicBool::new(false));
    let driver = Stalling {
        stall_at: Some(50),
        gate: Some(Arc::clone(&gate)),
        ..Stalling::default()
    };
    let log = driver.log.clone();
    let s = settings();
    let bound = s.stop_bound();
    let mut lp = CoilLoop::start(driver, s, Clock::starting_now(0.0)).unwrap();
    feed(&lp, Instant::now() + Duration::from_millis(200));
    let asked = Instant::now();
    let error = lp.stop().unwrap_err().to_string();
    let took = asked.elapsed().as_secs_f64();
    assert!(
        took >= bound - 0.01 && took < bound + MARGIN,
        "{took} s, bound {bound} s"
    );
    assert!(error.contains("may still be energised"), "{error}");
    // Later calls say the same without waiting again.
    let again = Instant::now();
    assert!(lp.stop().is_err());
    assert!(again.elapsed() < Duration::from_millis(10));
    gate.store(true, Ordering::Release);
    std::thread::sleep(Duration::from_millis(100));
    let calls = log.calls();
    assert_eq!(calls.last().map(|c| c.2), Some(Call::Zero), "{calls:?}");
}

/// A driver in a [`ThreadedDriver`] whose `apply` blocks: the coil loop keeps ticking (its
/// deadlines do not wait for the driver), stops with `DriverError` once the driver has
/// completed no call for the stall bound, and the driver's first call when it comes back is
/// `zero`.
#[test]
fn a_threaded_driver_stuck_in_apply_stops_the_run_and_zeroes_first_when_it_returns() {
    let gate = Arc::new(AtomicBool::new(false));
    let driver = Stalling {
        stall_at: Some(50),
        gate: Some(Arc::clone(&gate)),
        ..Stalling::default()
    };
    let log = driver.log.clone();
    let s = settings();
    let max_missed = s.watchdog.max_missed;
    let stall = f64::from(max_missed) / s.rate;
    let threaded = ThreadedDriver::start(driver, stall).unwrap();
    let mut lp = CoilLoop::start(threaded, s, Clock::starting_now(0.0)).unwrap();
    let started = Instant::now();
    feed(&lp, Instant::now() + Duration::from_secs(2));
    wait_ended(&lp, Duration::from_secs(1));
    let ended = started.elapsed().as_secs_f64();
    let report = lp.stop().unwrap();
    assert_eq!(report.cause, Some(Cause::DriverError));
    let message = report.driver_error.clone().unwrap().to_string();
    assert!(message.contains("completed no call"), "{message}");
    // The coil thread did not wait for the driver: waiting through the stall would have missed
    // `max_missed` deadlines (a loaded machine's scheduler may make it miss a few on its own).
    assert!(report.missed < u64::from(max_missed / 2), "{report:?}");
    assert!(!report.zeroed);
    let zero_error = report.zero_error.unwrap().to_string();
    assert!(
        zero_error.contains("may still be energised"),
        "{zero_error}"
    );
    // The stall began after ~50 ms of applies; the run ended within the bound after that.
    assert!(ended < 0.05 + 2.0 * stall + MARGIN, "ended after {ended} s");
    gate.store(true, Ordering::Release);
    std::thread::sleep(Duration::from_millis(100));
    let calls = log.calls();
    let stalled = calls.len() - 2;
    assert!(matches!(calls[stalled].2, Call::Apply(_)));
    assert_eq!(calls[stalled + 1].2, Call::Zero, "{:?}", &calls[stalled..]);
    let delay = calls[stalled + 1].0.duration_since(calls[stalled].1);
    assert!(delay < Duration::from_millis(20), "{delay:?}");
}

/// A threaded driver whose `zero` never returns: `zero` is an error within the stall bound,
/// and the loop's `stop` returns at once with it in the report.
#[test]
fn a_threaded_driver_stuck_in_zero_is_reported_within_the_bound() {
    let gate = Arc::new(AtomicBool::new(false));
    let driver = Stalling {
        zero_gate: Some(Arc::clone(&gate)),
        ..Stalling::default()
    };
    let threaded = ThreadedDriver::start(driver, 0.02).unwrap();
    let mut lp = CoilLoop::start(threaded, settings(), Clock::starting_now(0.0)).unwrap();
    feed(&lp, Instant::now() + Duration::from_millis(100));
    let asked = Instant::now();
    let report = lp.stop().unwrap();
    let took = asked.elapsed().as_secs_f64();
    assert!(took < 0.02 + 0.01 + MARGIN, "{took} s");
    assert!(!report.zeroed);
    let error = report.zero_error.unwrap().to_string();
    assert!(
        error.contains("zero()") && error.contains("may still be energised"),
        "{error}"
    );
    gate.store(true, Ordering::Release);
}

/// A driver that serves requests one by one: after a wait it applies the newest request, never
/// the ones posted meanwhile.
#[test]
fn a_threaded_driver_applies_the_newest_request_after_a_wait() {
    struct Counting(Arc<Mutex<Vec<Request>>>, Arc<AtomicBool>);
    impl CoilDriver for Counting {
        fn apply(&mut self, currents: &Vector3) -> Result<(), Error> {
            wait_open(&self.1);
            self.0.lock().unwrap().push(Request::Apply(*currents));
            Ok(())
        }
        fn serve(&mut self, latest: &mut dyn FnMut() -> Request) -> Result<(), Error> {
            // Waits for its resource first (as a Python driver waits for the GIL).
            wait_open(&self.1);
            let request = latest();
            self.0.lock().unwrap().push(request);
            Ok(())
        }
    }
    let seen = Arc::new(Mutex::new(Vec::new()));
    let gate = Arc::new(AtomicBool::new(false));
    let mut threaded =
        ThreadedDriver::start(Counting(Arc::clone(&seen), Arc::clone(&gate)), 1.0).unwrap();
    for k in 0..10 {
        threaded
            .apply(&Vector3::new(f64::from(k), 0.0, 0.0))
            .unwrap();
    }
    gate.store(true, Ordering::Release);
    threaded.zero().unwrap();
    let seen = seen.lock().unwrap().clone();
    // The first request it saw was taken after the wait: the newest then (the zero, or the
    // last apply if the zero came later).
    assert!(
        seen == [Request::Zero]
            || seen == [Request::Apply(Vector3::new(9.0, 0.0, 0.0)), Request::Zero],
        "{seen:?}"
    );
    assert!(ThreadedDriver::start(Stalling::default(), f64::NAN).is_err());
    assert!(ThreadedDriver::start(Stalling::default(), -1.0).is_err());
}

/// A zero that timed out is not waited for again: a second `zero` fails at once (the coil
/// loop's final zero after a ramp's), and once the driver returns the zero has been served.
#[test]
fn a_zero_that_timed_out_is_not_waited_for_twice() {
    let gate = Arc::new(AtomicBool::new(false));
    let driver = Stalling {
        zero_gate: Some(Arc::clone(&gate)),
        ..Stalling::default()
    };
    let log = driver.log.clone();
    let mut threaded = ThreadedDriver::start(driver, 0.05).unwrap();
    let asked = Instant::now();
    assert!(threaded.zero().is_err());
    assert!(asked.elapsed() >= Duration::from_millis(50));
    let again = Instant::now();
    let error = threaded.zero().unwrap_err().to_string();
    assert!(
        again.elapsed() < Duration::from_millis(5),
        "{:?}",
        again.elapsed()
    );
    assert!(error.contains("may still be energised"), "{error}");
    gate.store(true, Ordering::Release);
    std::thread::sleep(Duration::from_millis(50));
    assert_eq!(log.calls().last().map(|c| c.2), Some(Call::Zero));
    threaded.zero().unwrap();
}
