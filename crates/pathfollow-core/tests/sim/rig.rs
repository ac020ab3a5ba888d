//! The helix preset closed-loop on the eight-coil rig: it completes with true errors within
//! 20 % of the Helmholtz run's, also with one coil failed (its current held at zero, the others
//! keeping the field); the Helmholtz run is unchanged by the rig option's existence (its
//! configuration has no rig and its seeded table is the one without the option).
#![allow(clippy::unwrap_used)]

use pathfollow_core::Error;
use pathfollow_core::coils::CoilRig;
use pathfollow_core::experiments;
use pathfollow_core::sim::{Observer, Outcome, PhysicsSample, Report};

/// The largest |current| (A) of each channel over the run, and the rows seen.
#[derive(Default)]
struct Currents {
    max: [f64; 16],
    channels: usize,
    samples: u64,
    limited: u64,
}

impl Observer for Currents {
    fn wants_samples(&self) -> bool {
        true
    }
    fn on_sample(&mut self, sample: &PhysicsSample) -> Result<(), Error> {
        let a = sample.allocation.as_ref().unwrap();
        self.channels = a.channels;
        self.samples += 1;
        if a.given_up.magnitude {
            self.limited += 1;
        }
        for (m, c) in self.max.iter_mut().zip(a.currents()) {
            *m = m.max(c.abs());
        }
        Ok(())
    }
}

fn run(rig: Option<CoilRig>) -> (Report, Currents) {
    let mut e = experiments::helix().unwrap();
    e.config.rig = rig;
    let mut currents = Currents::default();
    let report = match rig {
        Some(_) => e.run_with(&mut currents).unwrap(),
        None => e.run().unwrap(),
    };
    (report, currents)
}

#[test]
fn the_helix_follows_on_the_eight_coil_rig_as_on_the_pairs_also_with_a_failed_coil() {
    let (pairs, _) = run(None);
    let (eight, eight_currents) = run(Some(CoilRig::eight_coil()));
    let failed_rig = CoilRig::eight_coil().with_channel_limit(2, 0.0).unwrap();
    let (failed, failed_currents) = run(Some(failed_rig));
    let reference = [pairs.table.truth.d_y.rms, pairs.table.truth.d_z.rms];
    for (name, report) in [("eight_coil", &eight), ("failed", &failed)] {
        assert_eq!(report.outcome, Outcome::Completed, "{name}");
        let ours = [report.table.truth.d_y.rms, report.table.truth.d_z.rms];
        eprintln!(
            "{name}: true RMS d_y {:.2} um, d_z {:.2} um (Helmholtz {:.2}, {:.2})",
            ours[0] * 1e6,
            ours[1] * 1e6,
            reference[0] * 1e6,
            reference[1] * 1e6
        );
        for (o, r) in ours.iter().zip(reference) {
            assert!((o - r).abs() <= 0.2 * r, "{name}: {o} vs {r}");
        }
    }
    assert_eq!(eight_currents.channels, 8);
    assert!(eight_currents.samples > 1000);
    assert_eq!(failed_currents.max[2], 0.0);
    for c in [&eight_currents, &failed_currents] {
        assert!(c.max[..8].iter().all(|&m| m <= 8.0 * (1.0 + 1e-12)));
    }
    eprintln!(
        "largest currents (A): eight {:?}, failed {:?}; limited samples {} / {}",
        &eight_currents.max[..8],
        &failed_currents.max[..8],
        eight_currents.limited,
        failed_currents.limited
    );
}

#[test]
fn the_rig_conflicts_with_the_disturbances_it_does_not_model() {
    let mut e = experiments::helix().unwrap();
    e.config.rig = Some(CoilRig::eight_coil());
    e.config.disturbances.field_gradient = true;
    assert!(matches!(e.simulation(), Err(Error::Conflict { .. })));
    // And a configuration without a rig describes no rig (the pairs' bytes as before).
    let helix = experiments::helix().unwrap();
    assert!(!helix.config.to_json().contains("\"rig\""));
    let mut eight = experiments::helix().unwrap();
    eight.config.rig = Some(CoilRig::eight_coil());
    assert!(eight.config.to_json().contains("\"rig\""));
}

#[test]
fn a_rigs_run_is_logged_with_its_channel_currents() {
    use pathfollow_core::log::{LoggerOptions, read_bytes};
    use pathfollow_core::sim::{LogObserver, Simulation};
    /// Every physics sample's allocation, to compare the log's rows with.
    #[derive(Default)]
    struct Allocations(Vec<(f64, Vec<f64>)>);
    impl Observer for Allocations {
        fn on_sample(&mut self, sample: &PhysicsSample) -> Result<(), Error> {
            let a = sample.allocation.as_ref().unwrap();
            self.0.push((sample.time, a.currents().to_vec()));
            Ok(())
        }
    }
    let mut e = experiments::helix().unwrap();
    e.config.rig = Some(CoilRig::eight_coil().with_channel_limit(3, 0.0).unwrap());
    e.config.duration = 0.3;
    let log = LogObserver::new(
        std::io::Cursor::new(Vec::new()),
        &LoggerOptions::default(),
        &e.config,
        e.name,
    )
    .unwrap();
    let mut observers = (log, Allocations::default());
    Simulation::new(e.config.clone())
        .unwrap()
        .run(&mut observers)
        .unwrap();
    let (log, allocations) = observers;
    let bytes = log.finish().unwrap().into_inner();
    let data = read_bytes(&bytes).unwrap();
    assert!(data.warnings.is_empty(), "{:?}", data.warnings);
    let channels = data.topic("/sample/channels").unwrap();
    let samples = data.topic("/sample").unwrap();
    assert_eq!(channels.schema, "pathfollow.ChannelSample");
    assert!(channels.len() > 20);
    assert_eq!(channels.log_time_ns, samples.log_time_ns);
    // The pairs' currents are zero, the rig's eight come back bit for bit at their times.
    assert!(
        samples
            .column("currents.x")
            .unwrap()
            .iter()
            .all(|c| *c == 0.0)
    );
    assert!(channels.column("currents.8").is_none());
    let times = channels.column("time").unwrap();
    for (row, t) in times.iter().enumerate() {
        let (_, expected) = allocations
            .0
            .iter()
            .find(|(time, _)| (time - t).abs() < 1e-9)
            .unwrap();
        for (k, value) in expected.iter().enumerate() {
            let column = channels.column(&format!("currents.{k}")).unwrap();
            assert_eq!(
                column[row].to_bits(),
                value.to_bits(),
                "channel {k} at {t} s"
            );
        }
    }
    assert!(
        channels
            .column("currents.3")
            .unwrap()
            .iter()
            .all(|c| *c == 0.0)
    );
    assert!(
        channels
            .column("currents.0")
            .unwrap()
            .iter()
            .any(|c| *c != 0.0)
    );
    // A log of the pairs has no channel currents.
    e.config.rig = None;
    let pairs = LogObserver::new(
        std::io::Cursor::new(Vec::new()),
        &LoggerOptions::default(),
        &e.config,
        e.name,
    )
    .unwrap();
    let bytes = pairs.finish().unwrap().into_inner();
    assert!(
        read_bytes(&bytes)
            .unwrap()
            .topic("/sample/channels")
            .is_none()
    );
}
