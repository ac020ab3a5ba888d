//! The lab's network devices (`pathfollow.lab`): pose receivers and senders, current senders
//! and driver-board receivers over UDP and TCP, the core's `lab::wire` format (version 1).
//! One macro per role makes the UDP and the TCP class alike. Conversions only.

use std::net::{IpAddr, SocketAddr};
use std::sync::Mutex;

use pathfollow_core::Error;
use pathfollow_core::lab::wire::Counters;
use pathfollow_core::lab::{
    CoilDriver, PoseSource, TcpCoilReceiver, TcpCurrentSender, TcpPoseReceiver, TcpPoseSender,
    UdpCoilReceiver, UdpCurrentSender, UdpPoseReceiver, UdpPoseSender,
};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::coil_system::PyCoilSystem;
use crate::control::PyPose;
use crate::convert::vector3;
use crate::errors::{IntoPyResult, input_error, to_py};
use crate::virtual_lab::{PyVirtualLab, read_timeout};

fn socket_address(address: &str, port: u16) -> PyResult<SocketAddr> {
    let ip: IpAddr = address.parse().map_err(|_| {
        input_error(
            "address",
            format!("address must be an IP address such as '127.0.0.1', got {address:?}"),
        )
    })?;
    Ok(SocketAddr::new(ip, port))
}

fn poisoned<T>(_: T) -> PyErr {
    to_py(Error::Device {
        message: "the network device failed in another thread".to_owned(),
    })
}

pub(crate) fn wire_counters<'py>(py: Python<'py>, c: &Counters) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("received", c.received)?;
    d.set_item("accepted", c.accepted)?;
    d.set_item("truncated", c.truncated)?;
    d.set_item("malformed", c.malformed)?;
    d.set_item("wrong_session", c.wrong_session)?;
    d.set_item("replayed", c.replayed)?;
    d.set_item("out_of_order", c.out_of_order)?;
    d.set_item("stale", c.stale)?;
    Ok(d)
}

macro_rules! pose_receiver {
    ($class:ident, $name:literal, $inner:ty, $doc:literal) => {
        #[doc = $doc]
        #[pyclass(module = "pathfollow", name = $name)]
        pub struct $class {
            inner: Mutex<$inner>,
            address: SocketAddr,
        }

        #[pymethods]
        impl $class {
            #[new]
            #[pyo3(signature = (address="127.0.0.1", port=0, *, session=None, max_age=0.5))]
            fn new(address: &str, port: u16, session: Option<u64>, max_age: f64) -> PyResult<Self> {
                let receiver =
                    <$inner>::bind(socket_address(address, port)?, session, max_age).py()?;
                let address = receiver.local_addr().py()?;
                Ok(Self {
                    inner: Mutex::new(receiver),
                    address,
                })
            }

            /// The next valid pose, waiting at most `timeout` (s, the GIL released); `None` if
            /// none.
            #[pyo3(signature = (timeout=0.1))]
            fn read(&self, py: Python<'_>, timeout: f64) -> PyResult<Option<PyPose>> {
                let timeout = read_timeout(timeout)?;
                let pose = py
                    .detach(|| {
                        self.inner
                            .lock()
                            .map_err(|_| ())
                            .map(|mut r| r.read(timeout))
                    })
                    .map_err(poisoned)?
                    .py()?;
                Ok(pose.map(PyPose))
            }

            /// Seconds since the UNIX epoch now (the poses' clock).
            fn now(&self) -> f64 {
                pathfollow_core::lab::unix_time()
            }

            /// The bound port.
            #[getter]
            fn port(&self) -> u16 {
                self.address.port()
            }

            /// The bound address.
            #[getter]
            fn address(&self) -> String {
                self.address.ip().to_string()
            }

            /// `received`, `accepted`, and the drops: `truncated`, `malformed`,
            /// `wrong_session`, `replayed`, `out_of_order`, `stale`.
            fn counters<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
                let c = self.inner.lock().map_err(poisoned)?.counters();
                wire_counters(py, &c)
            }
        }
    };
}

pose_receiver!(
    PyUdpPoseReceiver,
    "UdpPoseReceiver",
    UdpPoseReceiver,
    "Receives poses over UDP (the wire format of `pathfollow.lab`, version 1): a pose source \
     whose clock (`now`) and pose times are seconds since the UNIX epoch. Binds `address` \
     (loopback unless you name another) and `port` (0: any free one, see `port`); accepts the \
     `session` token given (`None`: the first valid packet's) and poses at most `max_age` (s) \
     old; drops and counts malformed, truncated, replayed, out-of-order and stale packets."
);

pose_receiver!(
    PyTcpPoseReceiver,
    "TcpPoseReceiver",
    TcpPoseReceiver,
    "Receives poses over TCP (the wire format of `pathfollow.lab`, version 1, packets back to \
     back on the connection): as `UdpPoseReceiver`, listening on `address` (loopback unless \
     you name another) and `port` (0: any free one), up to 8 sender connections at once; a \
     connection whose framing breaks is counted malformed and closed, one cut mid-packet \
     counts it truncated."
);

macro_rules! pose_sender {
    ($class:ident, $name:literal, $inner:ty, $ctor:ident, $doc:literal) => {
        #[doc = $doc]
        #[pyclass(frozen, module = "pathfollow", name = $name)]
        pub struct $class($inner);

        #[pymethods]
        impl $class {
            #[new]
            #[pyo3(signature = (address, port, *, session=None))]
            fn new(address: &str, port: u16, session: Option<u64>) -> PyResult<Self> {
                <$inner>::$ctor(socket_address(address, port)?, session)
                    .py()
                    .map(Self)
            }

            /// Sends one pose.
            fn send(&self, pose: &Bound<'_, PyPose>) -> PyResult<()> {
                self.0.send(&pose.get().0).py()
            }

            /// The session token.
            #[getter]
            fn session(&self) -> u64 {
                self.0.session()
            }
        }
    };
}

pose_sender!(
    PyUdpPoseSender,
    "UdpPoseSender",
    UdpPoseSender,
    new,
    "Sends poses over UDP to `address`:`port` with a `session` token (`None`: a fresh random \
     one): a camera PC's side. `send(pose)`: the pose's time must be its capture time in \
     seconds since the UNIX epoch."
);

pose_sender!(
    PyTcpPoseSender,
    "TcpPoseSender",
    TcpPoseSender,
    connect,
    "Sends poses over TCP to `address`:`port` (connecting now, within 1 s; once more when a \
     send finds the connection broken) with a `session` token (`None`: a fresh random one): a \
     camera PC's side. `send(pose)`: the pose's time must be its capture time in seconds since \
     the UNIX epoch."
);

macro_rules! current_sender {
    ($class:ident, $name:literal, $inner:ty, $ctor:ident, $doc:literal) => {
        #[doc = $doc]
        #[pyclass(frozen, module = "pathfollow", name = $name)]
        pub struct $class {
            pub(crate) sender: $inner,
            system: PyCoilSystem,
        }

        #[pymethods]
        impl $class {
            #[new]
            #[pyo3(signature = (address, port, system, *, session=None))]
            fn new(
                address: &str,
                port: u16,
                system: &Bound<'_, PyCoilSystem>,
                session: Option<u64>,
            ) -> PyResult<Self> {
                Ok(Self {
                    sender: <$inner>::$ctor(socket_address(address, port)?, session).py()?,
                    system: system.get().clone(),
                })
            }

            /// Sends currents (A).
            fn apply(&self, currents: &Bound<'_, PyAny>) -> PyResult<()> {
                let currents = vector3(currents, "currents")?;
                self.sender.clone().apply(&currents).py()
            }

            /// Sends zero currents.
            fn zero(&self) -> PyResult<()> {
                self.sender.clone().zero().py()
            }

            /// The coils' model.
            #[getter]
            fn system(&self) -> PyCoilSystem {
                self.system.clone()
            }

            /// The session token.
            #[getter]
            fn session(&self) -> u64 {
                self.sender.session()
            }
        }
    };
}

current_sender!(
    PyUdpCurrentSender,
    "UdpCurrentSender",
    UdpCurrentSender,
    new,
    "Sends coil currents over UDP to a driver board at `address`:`port`: a coil driver (driven \
     natively by `pathfollow.lab.run`, the GIL never taken). `system` is the coils' model."
);

current_sender!(
    PyTcpCurrentSender,
    "TcpCurrentSender",
    TcpCurrentSender,
    connect,
    "Sends coil currents over TCP to a driver board at `address`:`port` (connecting now): a \
     coil driver (driven natively by `pathfollow.lab.run`, the GIL never taken). A write that \
     cannot finish within 20 ms or a broken connection that cannot be reopened is a \
     `DeviceError` (the run stops; the board's own timeout zeroes the coils). `system` is the \
     coils' model."
);

macro_rules! coil_receiver {
    ($class:ident, $name:literal, $inner:ty, $doc:literal) => {
        #[doc = $doc]
        #[pyclass(module = "pathfollow", name = $name)]
        pub struct $class {
            inner: Mutex<$inner>,
        }

        #[pymethods]
        impl $class {
            #[new]
            #[pyo3(signature = (
                driver, address="127.0.0.1", port=0, *, session=None, max_age=0.5, timeout=0.05
            ))]
            fn new(
                driver: &Bound<'_, PyVirtualLab>,
                address: &str,
                port: u16,
                session: Option<u64>,
                max_age: f64,
                timeout: f64,
            ) -> PyResult<Self> {
                let receiver = <$inner>::spawn(
                    socket_address(address, port)?,
                    driver.get().lab.coils(),
                    session,
                    max_age,
                    timeout,
                )
                .py()?;
                Ok(Self {
                    inner: Mutex::new(receiver),
                })
            }

            /// The bound port.
            #[getter]
            fn port(&self) -> PyResult<u16> {
                Ok(self.inner.lock().map_err(poisoned)?.local_addr().port())
            }

            /// The packet counters (as `UdpPoseReceiver.counters`) and `timeouts`, how often
            /// the receiver zeroed the driver by itself.
            fn counters<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
                let (c, timeouts) = self.inner.lock().map_err(poisoned)?.counters();
                let d = wire_counters(py, &c)?;
                d.set_item("timeouts", timeouts)?;
                Ok(d)
            }

            /// Stops the receiver (the driver is zeroed).
            fn stop(&self, py: Python<'_>) -> PyResult<()> {
                py.detach(|| self.inner.lock().map(|mut r| r.stop()).is_ok())
                    .then_some(())
                    .ok_or_else(|| poisoned(()))
            }
        }
    };
}

coil_receiver!(
    PyUdpCoilReceiver,
    "UdpCoilReceiver",
    UdpCoilReceiver,
    "The driver board's side of the link: receives currents packets on `address`:`port` (0: \
     any free port), applies the valid ones to `driver` (a `VirtualLab`), and zeroes it by \
     itself when no valid packet has come for `timeout` (s). Its thread runs until `stop()`."
);

coil_receiver!(
    PyTcpCoilReceiver,
    "TcpCoilReceiver",
    TcpCoilReceiver,
    "The driver board's side of a TCP link: as `UdpCoilReceiver`, listening on \
     `address`:`port` (loopback unless you name another; 0: any free port), up to 8 controller \
     connections at once."
);
