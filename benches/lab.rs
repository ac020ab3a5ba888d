//! One tick of the lab's coil loop (`lab::tick_currents`): the held field command sampled at
//! the tick's time, the currents through the inverse field-per-ampere matrix at the measured
//! position, the drivers' limits. At 1 kHz the loop has 1 ms per tick; this is its compute,
//! the rest is sleeping and the driver's I/O. `lab/coil_tick_eight_coil` is the same tick on
//! the eight-coil rig (`lab::tick_channels`: the field allocated over eight channels within
//! their limits).
use criterion::{Criterion, criterion_group, criterion_main};
use pathfollow_core::Vector3;
use pathfollow_core::coils::{CoilRig, CoilSystem};
use pathfollow_core::experiments;
use pathfollow_core::field::{FieldCommand, RotatingBasis};
use pathfollow_core::lab::{tick_channels, tick_currents};
use std::hint::black_box;

/// The helix preset's rotating field turning its axis towards a nearby one: what a tick samples.
fn rotating_command() -> FieldCommand {
    let settings = match experiments::helix() {
        Ok(e) => e.config.controller.field,
        Err(e) => panic!("{e}"),
    };
    let axis = Vector3::new(1.0, 0.2, 0.1).normalize();
    let desired = Vector3::new(1.0, 0.25, 0.05).normalize();
    match RotatingBasis::new(&axis)
        .and_then(|basis| FieldCommand::new(&settings, basis, &desired, 0.0, 0.04))
    {
        Ok(c) => c,
        Err(e) => panic!("{e}"),
    }
}

fn coil_tick(c: &mut Criterion) {
    let command = rotating_command();
    let coils = CoilSystem::default();
    let inverse = match coils.field_per_ampere_matrix(&Vector3::new(0.01, 0.0, -0.01)) {
        Ok(m) => match m.try_inverse() {
            Some(i) => i,
            None => panic!("singular"),
        },
        Err(e) => panic!("{e}"),
    };
    let limits = coils.limits(2.6);
    let offset = Vector3::zeros();
    let mut time = 0.0;
    c.bench_function("lab/coil_tick", |b| {
        b.iter(|| {
            time += 1e-3;
            tick_currents(
                black_box(&command),
                black_box(&inverse),
                &offset,
                &limits,
                black_box(time),
            )
        })
    });
}

fn coil_tick_eight_coil(c: &mut Criterion) {
    let command = rotating_command();
    let rig = CoilRig::eight_coil();
    let matrix = match rig.field_matrix(&Vector3::new(0.01, 0.0, -0.01)) {
        Ok(m) => m,
        Err(e) => panic!("{e}"),
    };
    let offset = Vector3::zeros();
    let mut time = 0.0;
    c.bench_function("lab/coil_tick_eight_coil", |b| {
        b.iter(|| {
            time += 1e-3;
            tick_channels(
                black_box(&command),
                black_box(&matrix),
                &offset,
                rig.channels(),
                black_box(time),
            )
        })
    });
}

criterion_group!(benches, coil_tick, coil_tick_eight_coil);
criterion_main!(benches);
