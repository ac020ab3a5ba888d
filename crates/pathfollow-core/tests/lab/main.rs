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
use pathfollow_core::experiments;
use pathfollow_core::field::{FieldCommand, RotatingBasis};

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
