//! The multipole fit to field-per-ampere maps: a known MPEM model's maps give its coefficients
//! back; the eight-coil rig's maps fit with a small residual, held out as well, and the fitted
//! gradient follows the rig's; bad maps are typed errors; `CoilRig::from_parts` restores a rig
//! exactly.
#![allow(clippy::unwrap_used, clippy::needless_range_loop)]

use nalgebra::Vector3;
use pathfollow_core::Error;
use pathfollow_core::coils::{
    CoilRig, Expansion, FitOptions, MpemModel, MultipoleSource, SourceSpec, fit_mpem,
    harmonic_sources, rig_sources,
};

/// A `n^3` grid over the cube of half-width `half` (m) about the origin.
fn grid(n: usize, half: f64) -> Vec<Vector3<f64>> {
    let at = |i: usize| -half + 2.0 * half * i as f64 / (n - 1) as f64;
    let mut points = Vec::new();
    for i in 0..n {
        for j in 0..n {
            for k in 0..n {
                points.push(Vector3::new(at(i), at(j), at(k)));
            }
        }
    }
    points
}

fn maps(
    points: &[Vector3<f64>],
    matrix: impl Fn(&Vector3<f64>) -> Vec<Vector3<f64>>,
) -> Vec<Vec<Vector3<f64>>> {
    points.iter().map(matrix).collect()
}

fn known_model() -> MpemModel {
    let source = |p: [f64; 3], d: [f64; 3], a: Vec<f64>, b: Vec<f64>| MultipoleSource {
        position: Vector3::from(p),
        direction: Vector3::from(d).normalize(),
        a,
        b,
    };
    MpemModel {
        name: "known".into(),
        coils: vec![
            vec![
                source(
                    [0.12, 0.0, 0.0],
                    [-1.0, 0.0, 0.0],
                    vec![],
                    vec![3e-6, 2e-7, -1e-8],
                ),
                source(
                    [0.0, 0.0, 0.0],
                    [0.0, 0.3, 1.0],
                    vec![4e-4, -2e-3, 5e-2],
                    vec![],
                ),
            ],
            vec![source(
                [0.0, -0.1, 0.08],
                [0.0, 1.0, -0.8],
                vec![],
                vec![-2e-6, 4e-8],
            )],
        ],
        offset: vec![],
        workspace: [[-0.03, 0.03]; 3],
    }
}

fn specs_of(model: &MpemModel) -> Vec<Vec<SourceSpec>> {
    model
        .coils
        .iter()
        .map(|coil| {
            coil.iter()
                .map(|s| SourceSpec {
                    position: s.position,
                    direction: s.direction,
                    expansion: if s.a.is_empty() {
                        Expansion::Exterior
                    } else {
                        Expansion::Interior
                    },
                    first_order: 1,
                    last_order: s.a.len().max(s.b.len()),
                })
                .collect()
        })
        .collect()
}

fn field_columns(model: &MpemModel, p: &Vector3<f64>) -> Vec<Vector3<f64>> {
    let m = model.field_matrix(p).unwrap();
    (0..m.channels)
        .map(|k| Vector3::new(m.columns[k][0], m.columns[k][1], m.columns[k][2]))
        .collect()
}

#[test]
fn the_maps_of_a_known_model_give_its_coefficients_back() {
    let truth = known_model();
    let points = grid(5, 0.03);
    let field = maps(&points, |p| field_columns(&truth, p));
    let fit = fit_mpem(
        "fitted",
        &points,
        &field,
        &specs_of(&truth),
        FitOptions::default(),
    )
    .unwrap();
    for (coil, fitted) in truth.coils.iter().zip(&fit.model.coils) {
        for (s, f) in coil.iter().zip(fitted) {
            assert_eq!(s.position, f.position);
            for (x, y) in s.a.iter().zip(&f.a).chain(s.b.iter().zip(&f.b)) {
                assert!((x - y).abs() <= 1e-9 * x.abs(), "{x} vs {y}");
            }
        }
    }
    for c in &fit.report.channels {
        assert!(c.relative_rms() < 1e-11, "{c:?}");
        assert!(c.relative_held_out().unwrap() < 1e-10, "{c:?}");
    }
    assert_eq!(fit.model.workspace, [[-0.03, 0.03]; 3]);
    // The harmonic expansion needs no geometry: it spans the interior source exactly and the
    // exterior ones (outside the points' ball) to the series' truncation.
    // exterior ones (outside the points' ball) to the series' truncation, which falls with
    // the degree.
    let harmonic = |degree| {
        let sources = vec![harmonic_sources(&Vector3::zeros(), degree); 2];
        fit_mpem("harmonic", &points, &field, &sources, FitOptions::default()).unwrap()
    };
    let (low, high) = (harmonic(3), harmonic(6));
    assert_eq!(high.report.channels[0].coefficients, 6 * 8);
    println!("{}{}", low.report.to_text(), high.report.to_text());
    assert!(
        high.report.worst_relative_rms() < 1e-2,
        "{}",
        high.report.to_text()
    );
    assert!(high.report.worst_relative_rms() < 0.2 * low.report.worst_relative_rms());
}

#[test]
fn the_eight_coil_rig_fits_within_its_reported_residual_and_keeps_its_gradient() {
    let rig = CoilRig::eight_coil();
    let points = grid(7, 0.03);
    let columns = |p: &Vector3<f64>| {
        let m = rig.field_matrix(p).unwrap();
        (0..8)
            .map(|k| Vector3::new(m.columns[k][0], m.columns[k][1], m.columns[k][2]))
            .collect::<Vec<_>>()
    };
    let field = maps(&points, columns);
    let sources = rig_sources(&rig, &Vector3::zeros(), 16, Expansion::Interior);
    let fit = fit_mpem("eight", &points, &field, &sources, FitOptions::default()).unwrap();
    let report = &fit.report;
    println!("{}", report.to_text());
    for c in &report.channels {
        assert!(c.relative_rms() < 1e-5, "{}", report.to_text());
        assert!(c.relative_held_out().unwrap() < 3.0 * c.relative_rms().max(1e-6));
    }
    // Between the grid's points and for the gradient (not fitted), relative to the channel's
    // RMS field and to the largest gradient entry at the probe.
    let between = |model: &MpemModel| {
        let mut worst_field: f64 = 0.0;
        let mut worst_gradient: f64 = 0.0;
        let probes = [
            Vector3::new(0.0, 0.0, 0.0),
            Vector3::new(0.013, -0.007, 0.021),
            Vector3::new(-0.025, 0.018, -0.011),
            Vector3::new(0.029, 0.029, 0.029),
        ];
        for p in &probes {
            let ours = model.actuation_matrix(p).unwrap();
            let theirs = rig.actuation_matrix(p).unwrap();
            for k in 0..8 {
                let scale_b = report.channels[k].rms_field;
                let scale_g = (3..8)
                    .map(|i| theirs.columns[k][i].abs())
                    .fold(0.0, f64::max);
                for i in 0..8 {
                    let error = (ours.columns[k][i] - theirs.columns[k][i]).abs();
                    if i < 3 {
                        worst_field = worst_field.max(error / scale_b);
                    } else {
                        worst_gradient = worst_gradient.max(error / scale_g);
                    }
                }
            }
        }
        (worst_field, worst_gradient)
    };
    let (field_error, gradient_error) = between(&fit.model);
    println!("interior: between points field {field_error:.3e}, gradient {gradient_error:.3e}");
    assert!(
        field_error < 2e-5 && gradient_error < 1e-3,
        "{field_error} {gradient_error}"
    );
    // The exterior series (a dipole and higher orders at each winding's centre) comes close
    // with 6 coefficients a coil instead of 16.
    let dipoles = rig_sources(&rig, &Vector3::zeros(), 6, Expansion::Exterior);
    let exterior = fit_mpem("dipoles", &points, &field, &dipoles, FitOptions::default()).unwrap();
    println!("{}", exterior.report.to_text());
    let (field_error, gradient_error) = between(&exterior.model);
    println!("exterior: between points field {field_error:.3e}, gradient {gradient_error:.3e}");
    assert!(exterior.report.worst_relative_rms() < 1e-4);
    assert!(
        field_error < 2e-4 && gradient_error < 2e-3,
        "{field_error} {gradient_error}"
    );
}

#[test]
fn bad_maps_are_typed_errors() {
    let truth = known_model();
    let points = grid(3, 0.03);
    let field = maps(&points, |p| field_columns(&truth, p));
    let specs = specs_of(&truth);
    let fit = |points: &[Vector3<f64>], field: &[Vec<Vector3<f64>>], specs: &[Vec<SourceSpec>]| {
        fit_mpem("bad", points, field, specs, FitOptions::default())
    };
    let mut nan = field.clone();
    nan[4][1].y = f64::NAN;
    assert!(matches!(
        fit(&points, &nan, &specs),
        Err(Error::NonFinite { .. })
    ));
    // Too few samples for the order: two points, 6 components, 12 coefficients.
    let high = vec![
        vec![SourceSpec {
            last_order: 12,
            ..specs[1][0].clone()
        }];
        2
    ];
    let options = FitOptions {
        regularisation: 0.0,
        folds: 0,
    };
    let err = fit_mpem("bad", &points[..2], &field[..2], &high, options).unwrap_err();
    assert!(err.to_string().contains("field components"), "{err}");
    // A point at a source.
    let mut at_source = points.clone();
    at_source[0] = truth.coils[0][0].position;
    let err = fit(&at_source, &field, &specs).unwrap_err();
    assert!(err.to_string().contains("multipole source"), "{err}");
    // Degenerate: the same source twice.
    let twice = vec![vec![specs[1][0].clone(), specs[1][0].clone()]; 2];
    let err = fit(&points, &field, &twice).unwrap_err();
    assert!(err.to_string().contains("degenerate"), "{err}");
    // ... which regularisation resolves.
    let options = FitOptions {
        regularisation: 1e-12,
        folds: 0,
    };
    assert!(
        fit_mpem(
            "bad",
            &points,
            &field,
            &specs,
            FitOptions {
                folds: 28,
                ..options
            }
        )
        .is_err()
    );
    assert!(fit_mpem("reg", &points, &field, &twice, options).is_ok());
    assert!(matches!(
        fit_mpem(
            "bad",
            &points,
            &field,
            &specs,
            FitOptions {
                regularisation: -1.0,
                folds: 0
            }
        ),
        Err(Error::OutOfRange { .. })
    ));
    assert!(fit(&points, &field[..3], &specs).is_err());
    assert!(fit(&points, &field, &specs[..1]).is_err());
}

#[test]
fn a_rig_from_its_parts_is_the_same_rig() {
    let rig = CoilRig::eight_coil().with_channel_limit(3, 0.0).unwrap();
    let back = CoilRig::from_parts(
        rig.channels(),
        rig.windings(),
        rig.section_nodes,
        rig.gradient_nodes,
    )
    .unwrap();
    assert_eq!(back, rig);
    let mut windings = rig.windings().to_vec();
    windings[0].axis *= 1.001;
    assert!(CoilRig::from_parts(rig.channels(), &windings, 4, 64).is_err());
    assert!(CoilRig::from_parts(rig.channels(), rig.windings(), 0, 64).is_err());
}
