//! The lab loop (feature `std`): camera to coils in real time, safe when anything fails.
//!
//! ```text
//!  PoseSource::read ──pose──> Controller::step ──FieldCommand──> CoilLoop::command
//!   (camera rate)                (caller's thread)                  │ latest command, held
//!                                                                   v
//!            CoilDriver::apply <── DriverLimits <── inverse field per ampere <── sample(t)
//!              (coil thread, fixed rate, e.g. 1 kHz; the watchdog decides every tick)
//! ```
//!
//! - [`PoseSource`] and [`CoilDriver`] are the devices: a camera (or tracker, replay, the
//!   [`VirtualLab`]) and the coil amplifiers.
//! - [`CoilLoop`] runs the coil update at a fixed rate in its own thread: at every tick it
//!   samples the latest [`FieldCommand`](crate::FieldCommand) at the tick's time, turns the
//!   field into currents with the inverse field-per-ampere matrix at the last measured position
//!   and the drivers' current and voltage limits ([`crate::coils::DriverLimits`]), and applies
//!   them. Its [`Watchdog`] ramps the currents to zero, within the drivers' slew limits, when no
//!   valid pose has arrived for [`Watchdog::pose_timeout`] (and resumes when poses come back),
//!   and stops the run, zeroed, on a fault the caller reports ([`Cause`]: controller failures,
//!   an exception, a signal), on persistent deadline misses, on a driver error, or when no pose
//!   has come for [`Watchdog::lost_after`]. The coil thread zeroes the driver whenever it ends,
//!   also when the loop is dropped without [`CoilLoop::stop`].
//! - Timing: every tick's lateness behind its deadline (the jitter), the period between ticks,
//!   the camera-to-command latency; [`LoopReport`] has their mean, p99 and maximum.
//! - [`VirtualLab`] is the simulated swimmer, coils and camera in wall-clock time, with fault
//!   injection ([`Faults`]): the same loop runs against it as against the hardware.
//! - [`wire`] is the versioned format between machines (or processes), over UDP or TCP: a
//!   camera PC sending poses to [`UdpPoseReceiver`] / [`TcpPoseReceiver`], the loop's
//!   [`UdpCurrentSender`] / [`TcpCurrentSender`] sending currents to a driver board's
//!   [`UdpCoilReceiver`] / [`TcpCoilReceiver`], which zeroes its coils by itself when the
//!   packets stop.
//! - [`QemuBoard`] is the coil driver board emulated by QEMU: the firmware of `embedded/` runs
//!   the controller and the coil loop, the host sends it the camera's poses over its serial
//!   line and applies the currents that come back.
//! - [`ThreadedDriver`] runs a driver in a thread of its own (the Python binding runs a Python
//!   driver so): the coil thread then never waits for the driver (nor for the GIL), and a
//!   driver that completes no call for a bound stops the run.
//! - The coil thread sleeps to absolute deadlines and asks for real-time scheduling
//!   ([`Realtime`]); what it got is in the report ([`Granted`]).
//!
//! Times are seconds of a [`Clock`]: the pose timestamps' time base.

mod board;
mod clock;
mod coil_loop;
mod devices;
mod link;
mod loop_settings;
mod realtime;
mod tcp;
mod threaded;
mod tick;
mod timing;
mod udp;
mod virtual_lab;
mod watchdog;
/// The wire format, shared with `no_std` receivers (e.g. a coil-driver board's UART): [`crate::wire`].
pub use crate::wire;

pub use board::{BoardReport, BoardSettings, QemuBoard};
pub use clock::Clock;
pub use coil_loop::{CoilLoop, CoilSample, LoopReport, LoopStatus};
pub use devices::{CoilDriver, Currents, PoseSource, Request};
pub use link::{CoilReceiver, session_token, unix_time};
pub use loop_settings::LoopSettings;
pub use realtime::{Granted, Realtime, Scheduling};
pub use tcp::{Tcp, TcpCoilReceiver, TcpCurrentSender, TcpPoseReceiver, TcpPoseSender};
pub use threaded::ThreadedDriver;
pub use tick::{coil_inverse, tick_channels, tick_currents};
pub use timing::TimingSummary;
pub use udp::{Udp, UdpCoilReceiver, UdpCurrentSender, UdpPoseReceiver, UdpPoseSender};
pub use virtual_lab::{
    Faults, LabCounters, VirtualCamera, VirtualCoils, VirtualLab, VirtualLabSettings,
};
pub use watchdog::{Action, Cause, Event, Watchdog};

use crate::Error;

/// An [`Error::Device`] with this message.
pub(crate) fn device_error(message: impl Into<std::string::String>) -> Error {
    Error::Device {
        message: message.into(),
    }
}
