//! The lab runtime: the coil loop, its watchdog, stalled drivers.
//!
//! One test binary per area of the core (one link instead of one per file); each module is
//! one topic.

#![allow(clippy::unwrap_used)]

mod board;
mod coil_loop;
mod rig;
mod stalls;

use pathfollow_core::Vector3;
use pathfollow_core::control::Controller;
use pathfollow_core::experiments;
use pathfollow_core::field::{FieldCommand, RotatingBasis};
use pathfollow_core::lab::{Cause, CoilLoop, CoilSample, PoseSource, VirtualLab};
use pathfollow_core::path::Helix;
use std::time::{Duration, Instant};

/// Scheduling margin (s) allowed on a loaded 2-core machine for a watchdog action: the tests
/// bound what must happen, never how fast it happens.
const MARGIN: f64 = 0.1;

/// The helix preset's field command at `time` (s) for a fixed, slightly oblique axis.
fn command(time: f64) -> FieldCommand {
    let experiment = experiments::helix().unwrap();
    let settings = experiment.config.controller.field;
    let axis = Vector3::new(1.0, 0.2, 0.1).normalize();
    FieldCommand::new(
        &settings,
        RotatingBasis::new(&axis).unwrap(),
        &axis,
        time,
        0.04,
    )
    .unwrap()
}

/// A pose arrives now (at the centre), with the field command of now.
fn pose_now(coil_loop: &CoilLoop) {
    let clock = coil_loop.clock();
    let now = Instant::now();
    coil_loop.pose_arrived(now);
    coil_loop.command(
        &command(clock.at(now)),
        &Vector3::zeros(),
        clock.at(now),
        now,
    );
}

/// The user's camera loop, as `pathfollow.lab.run` runs it, until `seconds` (s) on the lab's
/// clock: each pose through `controller`, its field to `coil_loop`, whose drained samples go to
/// `samples`; the loop is then stopped (and must have run to the end). The largest measured
/// offset (m).
fn follow(
    lab: &VirtualLab,
    mut coil_loop: CoilLoop,
    controller: &mut Controller<Helix>,
    seconds: f64,
    mut samples: impl FnMut(Vec<CoilSample>),
) -> f64 {
    let mut camera = lab.camera();
    let mut worst: f64 = 0.0;
    while lab.clock().now() < seconds && coil_loop.running() {
        samples(coil_loop.drain_samples());
        let Some(pose) = camera.read(Duration::from_millis(100)).unwrap() else {
            continue;
        };
        let arrival = Instant::now();
        coil_loop.pose_arrived(arrival);
        let out = controller.step(&pose).unwrap();
        coil_loop.command(&out.field, &pose.position, pose.time, arrival);
        if let Some(e) = out.error {
            worst = worst.max(e.d_y.abs().max(e.d_z.abs()));
        }
    }
    let report = coil_loop.stop().unwrap();
    assert_eq!(report.cause, Some(Cause::Stopped), "{report:?}");
    worst
}
