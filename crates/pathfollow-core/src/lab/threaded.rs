//! A coil driver in a thread of its own, so that the coil loop's deadlines never wait for it.

use super::device_error;
use super::devices::{CoilDriver, Currents, Request};
use crate::{Error, Vector3};
use std::sync::{Arc, Condvar, Mutex, MutexGuard};
use std::time::{Duration, Instant};

/// Runs a [`CoilDriver`] in its own thread: the coil loop hands it the newest request and
/// never waits for it, so the loop keeps its deadlines and its watchdog runs whatever the
/// driver does (a Python driver waiting for the GIL, a driver stuck in a call).
///
/// - [`CoilDriver::apply`] posts the currents (replacing any request not yet served) and
///   returns at once; it is an error when the driver has not completed a call for longer than
///   `stall` while one was waiting: the coil loop then stops (a [`Cause::DriverError`]).
/// - [`CoilDriver::zero`] posts a zero, which replaces whatever is waiting, and waits at most
///   `stall` for the driver to have done it (not at all when the driver is already stuck);
///   else it is an error saying that the coils may still be energised. The driver's thread serves the zero as soon as its current call
///   returns (or, for a driver that overrides [`CoilDriver::serve`], as soon as it holds what
///   it was waiting for): after a stall the first thing a driver does is zero.
///
/// Dropped, it tells the thread to end once it has served what is waiting; a thread stuck in
/// the driver is left behind (it ends when the call returns).
///
/// [`Cause::DriverError`]: super::Cause::DriverError
pub struct ThreadedDriver {
    shared: Arc<Shared>,
    stall: Duration,
    /// The number of a zero whose wait timed out: until it is served, another `zero` fails at
    /// once instead of waiting again.
    unserved_zero: Option<u64>,
}

#[derive(Debug)]
struct Slot {
    /// The newest request, with its number.
    request: Request,
    posted: u64,
    /// The number of the newest request served (the driver's call returned).
    served: u64,
    /// Since when a request has waited for the driver without one being completed.
    waiting_since: Option<Instant>,
    /// The longest such wait so far (s).
    longest_wait: f64,
    /// The driver's error not yet reported, with the number of the request it answered.
    error: Option<(u64, Error)>,
    exit: bool,
}

#[derive(Debug)]
struct Shared {
    slot: Mutex<Slot>,
    posted: Condvar,
    served: Condvar,
}

fn lock(mutex: &Mutex<Slot>) -> MutexGuard<'_, Slot> {
    mutex
        .lock()
        .unwrap_or_else(std::sync::PoisonError::into_inner)
}

impl ThreadedDriver {
    /// Starts the driver's thread; `stall` (s, `> 0`) is the longest the driver may take to
    /// complete a call before the coil loop stops.
    pub fn start<D: CoilDriver + 'static>(driver: D, stall: f64) -> Result<Self, Error> {
        Self::start_at_priority(driver, stall, 0)
    }

    /// As [`Self::start`], the driver's thread asking for `SCHED_FIFO` at `priority` (1-99; 0:
    /// none; refused, nice -10) as the coil thread does ([`super::Realtime`]): it is the thread
    /// that talks to the amplifiers.
    pub fn start_at_priority<D: CoilDriver + 'static>(
        driver: D,
        stall: f64,
        priority: u8,
    ) -> Result<Self, Error> {
        crate::error::positive("coil driver stall bound (s)", stall)?;
        let shared = Arc::new(Shared {
            slot: Mutex::new(Slot {
                request: Request::Zero,
                posted: 0,
                served: 0,
                waiting_since: None,
                longest_wait: 0.0,
                error: None,
                exit: false,
            }),
            posted: Condvar::new(),
            served: Condvar::new(),
        });
        let thread_shared = Arc::clone(&shared);
        std::thread::Builder::new()
            .name("pathfollow-driver".into())
            .spawn(move || {
                if priority > 0 {
                    // The scheduling class ends with the thread; no memory lock of its own.
                    let _ = super::realtime::promote(&super::Realtime {
                        priority,
                        lock_memory: false,
                        spin: 0.0,
                    });
                }
                serve(driver, &thread_shared);
            })
            .map_err(|e| device_error(std::format!("cannot start the driver thread: {e}")))?;
        Ok(Self {
            shared,
            stall: Duration::from_secs_f64(stall.min(1e6)),
            unserved_zero: None,
        })
    }

    /// The longest time (s) a request has waited for the driver so far.
    pub fn longest_wait(&self) -> f64 {
        let slot = lock(&self.shared.slot);
        let now = slot
            .waiting_since
            .map_or(0.0, |t| t.elapsed().as_secs_f64());
        slot.longest_wait.max(now)
    }

    fn post(&self, request: Request) -> Result<(), Error> {
        let mut slot = lock(&self.shared.slot);
        if let Some((_, e)) = slot.error.take() {
            return Err(e);
        }
        let now = Instant::now();
        if let Some(since) = slot.waiting_since {
            let waited = now.saturating_duration_since(since);
            if waited > self.stall {
                return Err(device_error(std::format!(
                    "the coil driver has completed no call for {:.3} s (bound {:.3} s): it is \
                     stuck, or (a Python driver) another thread holds the GIL",
                    waited.as_secs_f64(),
                    self.stall.as_secs_f64()
                )));
            }
        }
        slot.request = request;
        slot.posted += 1;
        slot.waiting_since.get_or_insert(now);
        drop(slot);
        self.shared.posted.notify_one();
        Ok(())
    }
}

impl CoilDriver for ThreadedDriver {
    fn apply(&mut self, currents: &Vector3) -> Result<(), Error> {
        self.post(Request::Apply(*currents))
    }

    /// As [`CoilDriver::apply`], one current per channel of a rig.
    fn apply_channels(&mut self, currents: &Currents) -> Result<(), Error> {
        self.post(Request::ApplyChannels(*currents))
    }

    /// Posts a zero (it replaces whatever waits, so it is what the driver serves next, stuck
    /// or not) and waits at most the stall bound for the driver to have done it. An earlier
    /// `apply`'s error not yet reported is dropped: this reports the zero alone.
    fn zero(&mut self) -> Result<(), Error> {
        let (number, stuck_for) = {
            let mut slot = lock(&self.shared.slot);
            if let Some(waited_for) = self.unserved_zero
                && slot.served < waited_for
            {
                return Err(device_error(std::format!(
                    "the coil driver has not completed the zero() asked {:.3} s ago: the coils \
                     may still be energised (the zero is served as soon as the driver returns)",
                    slot.waiting_since
                        .map_or(0.0, |t| t.elapsed().as_secs_f64())
                )));
            }
            slot.error = None;
            let stuck_for = slot.waiting_since.map(|since| since.elapsed());
            slot.request = Request::Zero;
            slot.posted += 1;
            slot.waiting_since.get_or_insert_with(Instant::now);
            (slot.posted, stuck_for.filter(|waited| *waited > self.stall))
        };
        self.shared.posted.notify_one();
        if let Some(waited) = stuck_for {
            return Err(device_error(std::format!(
                "the coil driver's zero() cannot be done: it has completed no call for {:.3} s (it is \
                 stuck, or another thread holds the GIL); the coils may still be energised \
                 (the zero is served as soon as the driver returns)",
                waited.as_secs_f64()
            )));
        }
        let deadline = Instant::now() + self.stall;
        let mut slot = lock(&self.shared.slot);
        while slot.served < number {
            let now = Instant::now();
            if now >= deadline {
                self.unserved_zero = Some(number);
                return Err(device_error(std::format!(
                    "the coil driver did not complete zero() within {:.3} s (it is stuck, or \
                     another thread holds the GIL): the coils may still be energised (the zero \
                     is served as soon as the driver returns)",
                    self.stall.as_secs_f64()
                )));
            }
            slot = self
                .shared
                .served
                .wait_timeout(slot, deadline - now)
                .map_or_else(|e| e.into_inner().0, |(guard, _)| guard);
        }
        // Only the zero's own error: one of an earlier `apply` that ended meanwhile is not it.
        match slot.error.take() {
            Some((answered, e)) if answered >= number => Err(e),
            _ => Ok(()),
        }
    }
}

impl Drop for ThreadedDriver {
    fn drop(&mut self) {
        lock(&self.shared.slot).exit = true;
        self.shared.posted.notify_one();
    }
}

/// The driver's thread: serves the newest request whenever one is posted.
fn serve<D: CoilDriver>(mut driver: D, shared: &Shared) {
    let mut served: u64 = 0;
    loop {
        {
            let mut slot = lock(&shared.slot);
            while slot.posted == served && !slot.exit {
                slot = shared
                    .posted
                    .wait(slot)
                    .unwrap_or_else(std::sync::PoisonError::into_inner);
            }
            if slot.posted == served && slot.exit {
                return;
            }
        }
        let mut taken = served;
        let result = driver.serve(&mut || {
            let slot = lock(&shared.slot);
            taken = slot.posted;
            slot.request
        });
        let mut slot = lock(&shared.slot);
        // A `serve` that never asked for the request has answered the newest one.
        served = if taken == served { slot.posted } else { taken };
        slot.served = served;
        let now = Instant::now();
        if let Some(since) = slot.waiting_since {
            let waited = now.saturating_duration_since(since).as_secs_f64();
            slot.longest_wait = slot.longest_wait.max(waited);
        }
        // A request posted meanwhile waits from now: the driver is free again.
        slot.waiting_since = (slot.posted > served).then_some(now);
        if let Err(e) = result {
            slot.error = Some((served, e));
        }
        drop(slot);
        shared.served.notify_all();
    }
}
