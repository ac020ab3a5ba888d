//! An N-coil rig's channel currents (`/sample/channels`): written with their sample, read back
//! bit for bit; a damaged channel array is a typed error; a log without a rig has no channel.
#![allow(clippy::unwrap_used)]

use pathfollow_core::coils::GivenUp;
use pathfollow_core::log::{
    Logger, LoggerOptions, SampleRecord, decode_channel_sample, read_bytes,
};
use pathfollow_core::{Error, Vector3};
use prost::Message as _;

/// `pathfollow.ChannelSample` written by hand (field 1: packed doubles, 2 and 3: bools), so
/// that a damaged one can be made without the writer.
fn encoded(currents: &[f64], magnitude: bool) -> Vec<u8> {
    #[derive(Clone, PartialEq, prost::Message)]
    struct Raw {
        #[prost(double, repeated, tag = "1")]
        currents: Vec<f64>,
        #[prost(bool, tag = "2")]
        magnitude: bool,
    }
    Raw {
        currents: currents.to_vec(),
        magnitude,
    }
    .encode_to_vec()
}

fn currents_at(k: usize, channels: usize) -> Vec<f64> {
    (0..channels)
        .map(|c| ((k * channels + c) as f64 * 0.37).sin() * 7.5 + 1e-17 * c as f64)
        .collect()
}

#[test]
fn channel_currents_round_trip_bit_for_bit_with_their_samples() {
    let options = LoggerOptions {
        sample_period: 0.0,
        ..LoggerOptions::default()
    };
    let mut logger = Logger::new(
        std::io::Cursor::new(Vec::new()),
        &options,
        &Default::default(),
    )
    .unwrap();
    let channels = 8;
    let rows = 50;
    for k in 0..rows {
        let record = SampleRecord {
            field: Vector3::new(1e-3, 0.0, -2e-3) * k as f64,
            ..SampleRecord::default()
        };
        let given_up = GivenUp {
            magnitude: k % 7 == 0,
            gradient: k % 11 == 0,
        };
        let written = logger
            .log_channel_sample(
                1_000_000 * (k as u64 + 1),
                &record,
                &currents_at(k, channels),
                given_up,
                k + 1 == rows,
            )
            .unwrap();
        assert!(written);
    }
    // A different number of channels later in the run is refused, nothing written.
    let error = logger
        .log_channel_sample(
            1_000_000 * (rows as u64 + 1),
            &SampleRecord::default(),
            &[0.0; 3],
            GivenUp::default(),
            false,
        )
        .unwrap_err();
    assert!(matches!(error, Error::OutOfRange { .. }), "{error}");
    let bytes = logger.finish().unwrap().into_inner();
    let data = read_bytes(&bytes).unwrap();
    assert!(data.warnings.is_empty());
    let table = data.topic("/sample/channels").unwrap();
    assert_eq!(table.len(), rows);
    assert_eq!(data.topic("/sample").unwrap().len(), rows);
    for k in 0..rows {
        for (c, expected) in currents_at(k, channels).iter().enumerate() {
            let value = table.column(&format!("currents.{c}")).unwrap()[k];
            assert_eq!(value.to_bits(), expected.to_bits());
        }
        let magnitude = table.column("given_up_magnitude").unwrap()[k];
        let gradient = table.column("given_up_gradient").unwrap()[k];
        assert_eq!(magnitude, f64::from(u8::from(k % 7 == 0)));
        assert_eq!(gradient, f64::from(u8::from(k % 11 == 0)));
    }
    assert!(table.column(&format!("currents.{channels}")).is_none());
}

#[test]
fn bad_channel_arrays_are_typed_errors() {
    // Decoding: a valid message, an empty array, too many, a NaN, cut bytes.
    let (currents, given_up) = decode_channel_sample(&encoded(&[1.0, -2.5, 3.0], true)).unwrap();
    assert_eq!(currents, [1.0, -2.5, 3.0]);
    assert!(given_up.magnitude && !given_up.gradient);
    for bad in [
        encoded(&[], false),
        encoded(&[0.5; 17], false),
        encoded(&[1.0, f64::NAN], false),
    ] {
        let error = decode_channel_sample(&bad).unwrap_err();
        assert!(matches!(error, Error::Log { .. }), "{error}");
    }
    let mut cut = encoded(&[1.0, 2.0, 3.0, 4.0], false);
    cut.truncate(cut.len() - 5);
    let error = decode_channel_sample(&cut).unwrap_err();
    assert!(
        matches!(&error, Error::Log { message } if message.contains("does not decode")),
        "{error}"
    );
    // Writing: none, too many, not finite.
    let mut logger = Logger::new(
        std::io::Cursor::new(Vec::new()),
        &LoggerOptions::default(),
        &Default::default(),
    )
    .unwrap();
    for (t, bad) in [vec![], vec![0.0; 17], vec![1.0, f64::INFINITY]]
        .into_iter()
        .enumerate()
    {
        let error = logger
            .log_channel_sample(
                t as u64 + 1,
                &SampleRecord::default(),
                &bad,
                GivenUp::default(),
                false,
            )
            .unwrap_err();
        assert_eq!(
            error.kind(),
            pathfollow_core::error::ErrorKind::Input,
            "{error}"
        );
    }
    // Nothing was written: a log without channel samples has no such channel.
    let bytes = logger.finish().unwrap().into_inner();
    let data = read_bytes(&bytes).unwrap();
    assert!(data.topic("/sample/channels").is_none());
    assert_eq!(data.topic("/sample").unwrap().len(), 0);
}
