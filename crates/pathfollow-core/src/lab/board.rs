//! The coil driver board emulated by QEMU: the firmware of `embedded/` (built by
//! `make embedded`) on an MPS2 board, its UART0 on a Unix socket. The host sends its camera
//! poses as wire packets ([`super::wire`], the bytes of the UDP/TCP links); the board runs the
//! helix preset's controller and coil loop and answers each pose with the currents at its
//! capture time, and (its `telemetry` build) streams the coils' currents every 4 ms. Every
//! valid currents packet drives a local [`CoilDriver`] (the virtual lab's coils), zeroed by the
//! host after its own timeout as a coil receiver does. When the poses stop, the board's
//! watchdog zeroes its coils and, a second later, the firmware ends.
//!
//! [`QemuBoard::finish`] replays the poses sent through the host's controller and the lab
//! runtime's coil command ([`coil_inverse`], [`tick_currents`]) and counts the answers that
//! are bit-identical with it.

use super::device_error;
use super::devices::CoilDriver;
use super::link::{BoardSide, Numbering, Record, Worker, io_error, latest};
use super::tcp::{BoardSink, read_packets};
use super::tick::{coil_inverse, tick_currents};
use super::wire::{self, Counters};
use crate::control::{Controller, Pose};
use crate::{Error, Vector3, experiments};
use std::collections::BTreeMap;
use std::io::{BufRead, Write};
use std::os::unix::net::UnixStream;
use std::path::PathBuf;
use std::process::{Child, Command, Stdio};
use std::sync::atomic::AtomicBool;
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

/// How long QEMU may take to open the UART's socket and the firmware to start serving.
const CONNECT_TIMEOUT: Duration = Duration::from_secs(30);

/// How the board is started.
#[derive(Clone, Debug, PartialEq)]
pub struct BoardSettings {
    /// The firmware ELF: `embedded/target/ship/thumbv7em-none-eabihf/release/pathfollow-firmware`
    /// (the `telemetry` build; without it only the answers drive the coils).
    pub firmware: PathBuf,
    /// QEMU's machine: `mps2-an386` (Cortex-M4F, default) or `mps2-an500` (Cortex-M7).
    pub machine: String,
    /// QEMU's CPU: `cortex-m4` (default) or `cortex-m7`.
    pub cpu: String,
    /// Time (s, `> 0`) without a valid currents packet after which the host zeroes its coils
    /// (the coil receivers' default, 0.05 s).
    pub timeout: f64,
    /// Largest age (s, `> 0`) of a currents packet's timestamp against the UNIX clock.
    pub max_age: f64,
}

impl BoardSettings {
    /// The M4F board for `firmware`, with the coil receivers' timeout and age.
    pub fn new(firmware: impl Into<PathBuf>) -> Self {
        Self {
            firmware: firmware.into(),
            machine: "mps2-an386".into(),
            cpu: "cortex-m4".into(),
            timeout: 0.05,
            max_age: 0.5,
        }
    }
}

/// A currents packet from the board: its timestamp (s, the pose clock) and currents (A).
type Answer = (f64, Vector3);

/// A run on the emulated board (see the module documentation).
pub struct QemuBoard {
    child: Child,
    uart: UnixStream,
    numbering: Numbering,
    worker: Worker,
    counters: Arc<Mutex<(Counters, u64)>>,
    seen: Record,
    reports: Option<JoinHandle<String>>,
    sent: Vec<Pose>,
}

impl core::fmt::Debug for QemuBoard {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.debug_struct("QemuBoard")
            .field("session", &self.numbering.session)
            .field("sent", &self.sent.len())
            .finish_non_exhaustive()
    }
}

/// The end of a run on the board.
#[derive(Clone, Debug, PartialEq)]
pub struct BoardReport {
    /// Poses sent.
    pub poses: usize,
    /// Answers (currents at a pose's capture time) received.
    pub answers: usize,
    /// Answers bit-identical with the host's controller and coil command on the same pose.
    pub identical: usize,
    /// Telemetry packets received (currents between the poses).
    pub telemetry: usize,
    /// Time (s) after the last pose at which the board's watchdog zeroed its coils, from its
    /// report (`None`: it did not, or the report is missing).
    pub watchdog_after: Option<f64>,
    /// The board's coil register read zero at the end.
    pub register_zero: bool,
    /// The host receiver's counters and how often its own timeout zeroed the coils.
    pub counters: Counters,
    /// Zeroings by the host receiver's timeout.
    pub timeouts: u64,
    /// The board's exit: `true` for the firmware's success.
    pub success: bool,
}

impl QemuBoard {
    /// Starts QEMU on `settings.firmware` with the UART on a fresh Unix socket and connects to
    /// it; the currents that come back drive `driver`. [`Error::Device`] when
    /// `qemu-system-arm` or the firmware is missing, or the board does not open its UART.
    pub fn start<D: CoilDriver + Send + 'static>(
        settings: &BoardSettings,
        driver: D,
    ) -> Result<Self, Error> {
        if !settings.firmware.is_file() {
            return Err(device_error(std::format!(
                "no firmware at {} (build it with `make embedded`)",
                settings.firmware.display()
            )));
        }
        let numbering = Numbering::new(None);
        let socket = std::env::temp_dir().join(std::format!(
            "pathfollow-board-{}-{}.sock",
            std::process::id(),
            numbering.session
        ));
        let _ = std::fs::remove_file(&socket);
        let mut child = Command::new("qemu-system-arm")
            .args(["-M", &settings.machine, "-cpu", &settings.cpu])
            .args(["-display", "none", "-monitor", "none"])
            .args(["-semihosting-config", "enable=on,target=native"])
            .arg("-chardev")
            .arg(std::format!(
                "socket,id=uart,path={},server=on,wait=on",
                socket.display()
            ))
            .args(["-serial", "chardev:uart", "-kernel"])
            .arg(&settings.firmware)
            .stdin(Stdio::null())
            .stdout(Stdio::piped())
            .stderr(Stdio::null())
            .spawn()
            .map_err(|e| {
                io_error(
                    "cannot start qemu-system-arm (apt-get install qemu-system-arm)",
                    e,
                )
            })?;
        let mut stdout = child
            .stdout
            .take()
            .ok_or_else(|| device_error("qemu's output is not readable"))?;
        // The board's reports, line by line: the first line of its coil driver says it serves.
        let (ready_tx, ready_rx) = std::sync::mpsc::channel();
        let reports = std::thread::spawn(move || {
            let mut text = std::string::String::new();
            for line in std::io::BufReader::new(&mut stdout).lines() {
                let Ok(line) = line else { break };
                if line.starts_with("watchdog pose_timeout_ticks") {
                    let _ = ready_tx.send(());
                }
                text.push_str(&line);
                text.push('\n');
            }
            text
        });
        let start = Instant::now();
        let uart = loop {
            match UnixStream::connect(&socket) {
                Ok(stream) => break stream,
                Err(_)
                    if start.elapsed() < CONNECT_TIMEOUT
                        && child.try_wait().ok().flatten().is_none() =>
                {
                    std::thread::sleep(Duration::from_millis(20));
                }
                Err(e) => {
                    let _ = child.kill();
                    let _ = child.wait();
                    return Err(io_error("the board did not open its UART", e));
                }
            }
        };
        let _ = std::fs::remove_file(&socket);
        // Poses sent while the board boots would be answered late (stale for the receiver).
        if ready_rx
            .recv_timeout(CONNECT_TIMEOUT.saturating_sub(start.elapsed()))
            .is_err()
        {
            let _ = child.kill();
            let _ = child.wait();
            return Err(device_error(
                "the board did not start its coil driver (is the firmware the ship build?)",
            ));
        }
        let seen = Arc::new(Mutex::new(Vec::new()));
        let counters = Arc::new(Mutex::new((Counters::default(), 0)));
        let board = BoardSide::new(
            driver,
            Some(numbering.session),
            settings.max_age,
            settings.timeout,
        )?
        .recording(Arc::clone(&seen));
        let sink = Arc::new(Mutex::new(BoardSink {
            board,
            counters: Arc::clone(&counters),
        }));
        let reader = uart
            .try_clone()
            .map_err(|e| io_error("cannot share the UART's socket", e))?;
        reader
            .set_read_timeout(Some(Duration::from_millis(2)))
            .map_err(|e| io_error("cannot time the UART's reads", e))?;
        let worker = Worker::spawn("pathfollow-board-uart", move |stop: &AtomicBool| {
            let close = AtomicBool::new(false);
            read_packets(reader, stop, &sink, &close, &|| {});
            if let Ok(mut s) = sink.lock() {
                s.board.finish();
            }
        })?;
        Ok(Self {
            child,
            uart,
            numbering,
            worker,
            counters,
            seen,
            reports: Some(reports),
            sent: Vec::new(),
        })
    }

    /// Sends a pose (its time the capture time on the UNIX clock, as on the network links).
    pub fn send(&mut self, pose: &Pose) -> Result<(), Error> {
        let bytes = self.numbering.pose(pose);
        self.uart
            .write_all(&bytes)
            .map_err(|e| io_error("the board's UART closed", e))?;
        // What the board's receiver hands its controller: the packet decoded (the axis
        // normalised, as every lab receiver does).
        if let Ok(wire::Packet {
            payload: wire::Payload::Pose { position, axis },
            timestamp,
            ..
        }) = wire::decode(&bytes)
        {
            self.sent.push(Pose::new(position, axis, timestamp));
        }
        Ok(())
    }

    /// The host receiver's counters and timeouts so far.
    pub fn counters(&self) -> (Counters, u64) {
        latest(&self.counters)
    }

    /// Stops sending, waits at most `wait` for the firmware to end (its watchdog zeroes the
    /// coils after two camera periods, the run ends a second later), and compares the answers
    /// with the host's controller and coil command on the poses sent.
    pub fn finish(mut self, wait: Duration) -> Result<BoardReport, Error> {
        let start = Instant::now();
        let status = loop {
            match self.child.try_wait() {
                Ok(Some(status)) => break Some(status),
                Ok(None) if start.elapsed() < wait => std::thread::sleep(Duration::from_millis(20)),
                _ => {
                    let _ = self.child.kill();
                    let _ = self.child.wait();
                    break None;
                }
            }
        };
        self.worker.stop();
        let text = self
            .reports
            .take()
            .and_then(|r| r.join().ok())
            .unwrap_or_default();
        let (counters, timeouts) = latest(&self.counters);
        let packets = core::mem::take(
            &mut *self
                .seen
                .lock()
                .map_err(|_| device_error("the UART's reader failed"))?,
        );
        let (answers, identical) = compare(&self.sent, &packets)?;
        let watchdog = text
            .lines()
            .find_map(|l| l.strip_prefix("watchdog tripped_after_ticks "))
            .unwrap_or("");
        let mut words = watchdog.split_whitespace();
        let ticks = words.next().and_then(|w| w.parse::<u32>().ok());
        let register_zero = watchdog.ends_with("register_zero true");
        Ok(BoardReport {
            poses: self.sent.len(),
            answers,
            identical,
            telemetry: packets.len() - answers,
            // The firmware's coil ticks are 1 ms.
            watchdog_after: ticks.filter(|&t| t > 0).map(|t| f64::from(t) * 1e-3),
            register_zero,
            counters,
            timeouts,
            success: status.is_some_and(|s| s.success()),
        })
    }
}

impl Drop for QemuBoard {
    fn drop(&mut self) {
        if self.child.try_wait().ok().flatten().is_none() {
            let _ = self.child.kill();
            let _ = self.child.wait();
        }
    }
}

/// The answers among `packets` (the first packet stamped with a sent pose's capture time) and
/// how many of them equal, bit for bit, the host's currents for that pose: the helix preset's
/// controller stepped on the poses in order, its field command turned into currents as the lab
/// runtime does (inverse field per ampere at the measured position, the drivers' limits).
fn compare(sent: &[Pose], packets: &[Answer]) -> Result<(usize, usize), Error> {
    let mut answers: BTreeMap<u64, Vector3> = BTreeMap::new();
    for (time, currents) in packets {
        answers.entry(time.to_bits()).or_insert(*currents);
    }
    let config = experiments::helix()?.config;
    let limits = config.coils.limits(config.controller.field.frequency);
    let mut controller = Controller::new(config.path, config.gains, config.controller)?;
    let (mut found, mut identical) = (0, 0);
    for pose in sent {
        let host = controller.step(pose).ok().map(|output| {
            let inverse = coil_inverse(&config.coils, &pose.position);
            tick_currents(
                &output.field,
                &inverse,
                &Vector3::zeros(),
                &limits,
                pose.time,
            )
            .currents
        });
        if let Some(board) = answers.get(&pose.time.to_bits()) {
            found += 1;
            let same = |a: &Vector3, b: &Vector3| (0..3).all(|k| a[k].to_bits() == b[k].to_bits());
            if host.is_some_and(|h| same(&h, board)) {
                identical += 1;
            }
        }
    }
    Ok((found, identical))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_missing_firmware_is_a_device_error() {
        let settings = BoardSettings::new("/nonexistent/pathfollow-firmware");
        struct Null;
        impl CoilDriver for Null {
            fn apply(&mut self, _: &Vector3) -> Result<(), Error> {
                Ok(())
            }
        }
        let error = QemuBoard::start(&settings, Null).unwrap_err();
        assert!(error.to_string().contains("make embedded"), "{error}");
    }

    #[test]
    fn answers_are_matched_by_capture_time_and_compared_bit_for_bit() {
        let config = experiments::helix().unwrap().config;
        let frame = crate::path::Path::frame(&config.path, 1e-3).unwrap();
        let poses: std::vec::Vec<Pose> = (0..3)
            .map(|k| Pose::new(frame.position, frame.tangent, 0.04 * f64::from(k)))
            .collect();
        // The host's own answers, one of them off by one ulp, and a telemetry packet.
        let limits = config.coils.limits(config.controller.field.frequency);
        let mut controller = Controller::new(config.path, config.gains, config.controller).unwrap();
        let mut packets: std::vec::Vec<Answer> = std::vec::Vec::new();
        for (k, pose) in poses.iter().enumerate() {
            let output = controller.step(pose).unwrap();
            let inverse = coil_inverse(&config.coils, &pose.position);
            let mut currents = tick_currents(
                &output.field,
                &inverse,
                &Vector3::zeros(),
                &limits,
                pose.time,
            )
            .currents;
            if k == 1 {
                currents.x = f64::from_bits(currents.x.to_bits() + 1);
            }
            packets.push((pose.time, currents));
            packets.push((pose.time + 0.004, currents));
        }
        assert_eq!(compare(&poses, &packets).unwrap(), (3, 2));
    }
}
