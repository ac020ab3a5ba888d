//! The device interfaces of the lab loop.

use crate::coils::rig::MAX_CHANNELS;
use crate::control::Pose;
use crate::{Error, Vector3, math};
use std::boxed::Box;
use std::time::Duration;

/// The currents (A) of a rig's channels, one per channel: up to [`MAX_CHANNELS`] values and
/// their count, on the stack (`Copy`: the coil thread passes them without the heap). Three
/// channels are the Helmholtz pairs' x, y and z.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Currents {
    values: [f64; MAX_CHANNELS],
    len: usize,
}

impl Default for Currents {
    /// The three pairs' zero.
    fn default() -> Self {
        Self::zeros(3)
    }
}

impl Currents {
    /// `channels` zero currents (A); `channels` is capped at [`MAX_CHANNELS`].
    pub fn zeros(channels: usize) -> Self {
        Self {
            values: [0.0; MAX_CHANNELS],
            len: channels.min(MAX_CHANNELS),
        }
    }

    /// The currents (A) of `values`, one per channel; fails for none or more than
    /// [`MAX_CHANNELS`], or a current that is not finite.
    pub fn from_slice(values: &[f64]) -> Result<Self, Error> {
        if values.is_empty() || values.len() > MAX_CHANNELS {
            return Err(Error::OutOfRange {
                name: "number of coil currents",
                value: values.len() as f64,
                expected: "1 to 16",
            });
        }
        for &v in values {
            crate::error::finite("coil current (A)", v)?;
        }
        let mut out = Self::zeros(values.len());
        out.values[..values.len()].copy_from_slice(values);
        Ok(out)
    }

    /// The three Helmholtz pairs' currents (A, x, y, z).
    pub fn pairs(currents: &Vector3) -> Self {
        let mut out = Self::zeros(3);
        out.values[..3].copy_from_slice(currents.as_slice());
        out
    }

    /// An allocation's currents (A), one per channel.
    pub fn from_allocation(allocation: &crate::coils::Allocation) -> Self {
        Self {
            values: allocation.currents,
            len: allocation.channels.min(MAX_CHANNELS),
        }
    }

    /// The currents (A), one per channel.
    pub fn as_slice(&self) -> &[f64] {
        &self.values[..self.len]
    }

    /// The number of channels.
    pub fn len(&self) -> usize {
        self.len
    }

    /// Whether there are no channels.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// The first three currents (A) as a vector (the pairs' x, y, z; missing ones zero).
    pub fn to_vector3(&self) -> Vector3 {
        Vector3::new(self.values[0], self.values[1], self.values[2])
    }

    /// Every current times `factor`.
    pub fn scaled(&self, factor: f64) -> Self {
        let mut out = *self;
        for v in &mut out.values[..self.len] {
            *v *= factor;
        }
        out
    }

    /// The largest current magnitude (A).
    pub fn amax(&self) -> f64 {
        self.as_slice()
            .iter()
            .fold(0.0, |m: f64, v| m.max(math::abs(*v)))
    }

    /// Whether every current is zero.
    pub fn is_zero(&self) -> bool {
        self.as_slice().iter().all(|v| *v == 0.0)
    }
}

/// The coil amplifiers: currents in, nothing else assumed.
///
/// `apply` is called at the coil loop's rate from its thread; it should return quickly (a
/// write to a DAC, a packet to a driver board). An error stops the loop, which then tries
/// [`CoilDriver::zero`]. A loop driving an N-coil rig ([`super::LoopSettings::rig`]) calls
/// [`CoilDriver::apply_channels`] instead, with one current per channel.
pub trait CoilDriver: Send {
    /// Sets the currents (A) of the x, y and z coil pairs.
    fn apply(&mut self, currents: &Vector3) -> Result<(), Error>;

    /// Sets the currents (A) of every channel of a rig, one per channel. By default three
    /// channels go to [`CoilDriver::apply`] and any other count is an error: a driver of
    /// another rig overrides it.
    fn apply_channels(&mut self, currents: &Currents) -> Result<(), Error> {
        if currents.len() == 3 {
            self.apply(&currents.to_vector3())
        } else {
            Err(super::device_error(std::format!(
                "this coil driver drives the three Helmholtz pairs, not {} channels: it has no \
                 apply_channels()",
                currents.len()
            )))
        }
    }

    /// Sets every current to zero (by default `apply(0)`).
    fn zero(&mut self) -> Result<(), Error> {
        self.apply(&Vector3::zeros())
    }

    /// Carries out the request `latest()` returns when called (in a [`ThreadedDriver`]'s
    /// thread): `apply` or `zero`. A driver that must wait for a resource before it can act
    /// (a Python driver waits for the GIL) overrides it to call `latest` once it holds the
    /// resource, so that what it applies after the wait is the newest request, never a stale
    /// one.
    ///
    /// [`ThreadedDriver`]: super::ThreadedDriver
    fn serve(&mut self, latest: &mut dyn FnMut() -> Request) -> Result<(), Error> {
        match latest() {
            Request::Apply(currents) => self.apply(&currents),
            Request::ApplyChannels(currents) => self.apply_channels(&currents),
            Request::Zero => self.zero(),
        }
    }
}

/// What the coil loop asks of a driver.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Request {
    /// `apply` these currents (A).
    Apply(Vector3),
    /// `apply_channels` these currents (A), one per channel of a rig.
    ApplyChannels(Currents),
    /// `zero`.
    Zero,
}

impl<T: CoilDriver + ?Sized> CoilDriver for Box<T> {
    fn apply(&mut self, currents: &Vector3) -> Result<(), Error> {
        (**self).apply(currents)
    }
    fn apply_channels(&mut self, currents: &Currents) -> Result<(), Error> {
        (**self).apply_channels(currents)
    }
    fn zero(&mut self) -> Result<(), Error> {
        (**self).zero()
    }
    fn serve(&mut self, latest: &mut dyn FnMut() -> Request) -> Result<(), Error> {
        (**self).serve(latest)
    }
}

/// A camera, tracker or replay: poses stamped with their capture time (s, the source's
/// [`PoseSource::now`] time base).
pub trait PoseSource: Send {
    /// The next pose, waiting at most `timeout`; `None` when none came in time.
    fn read(&mut self, timeout: Duration) -> Result<Option<Pose>, Error>;

    /// The time (s) now in the time base of the poses' timestamps.
    fn now(&self) -> f64;
}
