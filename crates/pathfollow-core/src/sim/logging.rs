//! [`LogObserver`]: writes a run to an MCAP log through [`crate::log::Logger`] (feature
//! `mcap`).

use super::{
    ControlSample, DescribePath, Observer, Outcome, PhysicsSample, STATUS_NAMES, SimConfig, Summary,
};
use crate::Error;
use crate::chained::{ChainedInputs, ChainedState};
use crate::frenet::ErrorState;
use crate::log::{
    ControlRecord, LogFile, Logger, LoggerOptions, Pose, RunInfo, SampleRecord, time_ns,
};
use std::collections::BTreeMap;
use std::io::{Seek, Write};
use std::string::{String, ToString};

/// Writes the run to a [`Logger`]: at construction the run's configuration (key/values as the
/// run metadata, the JSON as the `config.json` attachment) and the reference path; then every
/// control step (`/control` with the measured and the true pose, the error state, chained state
/// and inputs, rates, the command's desired axis and field; NaN where the step failed) stamped
/// with its capture time, and every internal step (`/sample`, decimated by the logger to its
/// `sample_period`) with the true centre of mass and axis, the field produced at the swimmer,
/// the currents and the saturation flags. Call [`LogObserver::finish`] at the end.
pub struct LogObserver<W: Write + Seek = LogFile> {
    logger: Logger<W>,
}

impl<W: Write + Seek> core::fmt::Debug for LogObserver<W> {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.debug_struct("LogObserver")
            .field("logger", &self.logger)
            .finish()
    }
}

/// The run's description for the log: flat key/values plus the experiment name, and the JSON.
fn run_info<P: DescribePath>(config: &SimConfig<P>, name: &str) -> RunInfo {
    let mut metadata: BTreeMap<String, String> = config.key_values().into_iter().collect();
    metadata.insert("experiment".to_string(), name.to_string());
    RunInfo {
        metadata,
        config_json: Some(config.to_json()),
    }
}

fn options_with_status_names(options: &LoggerOptions) -> LoggerOptions {
    let mut options = options.clone();
    for (code, name) in STATUS_NAMES.iter().enumerate() {
        options
            .status_names
            .entry(code as u32)
            .or_insert_with(|| name.to_string());
    }
    options
}

impl LogObserver<LogFile> {
    /// Creates the log file at `file` for the run `config` named `name` (e.g. the experiment's),
    /// with `options` (the status names of [`STATUS_NAMES`] are added).
    pub fn create<P: DescribePath>(
        file: impl AsRef<std::path::Path>,
        options: &LoggerOptions,
        config: &SimConfig<P>,
        name: &str,
    ) -> Result<Self, Error> {
        let mut logger = Logger::create(
            file,
            &options_with_status_names(options),
            &run_info(config, name),
        )?;
        logger.log_reference_path(0, &crate::log::reference_points(&config.path)?)?;
        Ok(Self { logger })
    }
}

impl<W: Write + Seek> LogObserver<W> {
    /// As [`LogObserver::create`], on any seekable writer (e.g. `Cursor<Vec<u8>>`).
    pub fn new<P: DescribePath>(
        writer: W,
        options: &LoggerOptions,
        config: &SimConfig<P>,
        name: &str,
    ) -> Result<Self, Error> {
        let mut logger = Logger::new(
            writer,
            &options_with_status_names(options),
            &run_info(config, name),
        )?;
        logger.log_reference_path(0, &crate::log::reference_points(&config.path)?)?;
        Ok(Self { logger })
    }

    /// Writes the log's summary and index and returns the writer.
    pub fn finish(self) -> Result<W, Error> {
        self.logger.finish()
    }
}

impl<W: Write + Seek> Observer for LogObserver<W> {
    fn on_control(&mut self, sample: &ControlSample) -> Result<(), Error> {
        let nan = f64::NAN;
        let m = &sample.measurement;
        let out = sample.control.as_ref().ok();
        let undefined_error = ErrorState {
            s: nan,
            d_y: nan,
            theta_de: nan,
            d_z: nan,
            theta_ie: nan,
        };
        let law = out.and_then(|o| o.law);
        let record = ControlRecord {
            measured: Pose {
                position: m.position,
                axis: m.axis,
            },
            truth: Some(Pose {
                position: sample.truth.position,
                axis: sample.truth.axis,
            }),
            error: out.and_then(|o| o.error).unwrap_or(undefined_error),
            chained: law.map_or(
                ChainedState {
                    x1: nan,
                    x2: nan,
                    x3: nan,
                    x4: nan,
                    x5: nan,
                },
                |l| l.chained,
            ),
            inputs: law.map_or(
                ChainedInputs {
                    u1: nan,
                    u2: nan,
                    u3: nan,
                },
                |l| l.inputs,
            ),
            omega_y: out.map_or(nan, |o| o.omega_y),
            omega_z: out.map_or(nan, |o| o.omega_z),
            desired_axis: sample.command.desired_axis(),
            field: sample.command.sample(m.delivery_time),
            status: sample.status_code(),
        };
        self.logger.log_control(time_ns(m.capture_time)?, &record)
    }

    fn on_sample(&mut self, sample: &PhysicsSample) -> Result<(), Error> {
        let c = &sample.coils;
        let record = SampleRecord {
            truth: Some(Pose {
                position: sample.state.position,
                axis: sample.state.axis(),
            }),
            field: sample.field,
            currents: c.currents,
            saturated: [0, 1, 2].map(|k| c.saturation.current[k] || c.saturation.voltage[k]),
        };
        match &sample.allocation {
            // A rig's currents on `/sample/channels`; the pairs' (zero) on `/sample`.
            Some(a) => self.logger.log_channel_sample(
                time_ns(sample.time)?,
                &record,
                a.currents(),
                a.given_up,
                false,
            )?,
            None => self.logger.log_sample(time_ns(sample.time)?, &record)?,
        };
        Ok(())
    }

    fn on_finish(&mut self, _outcome: &Outcome, _summary: &Summary) -> Result<(), Error> {
        self.logger.flush()
    }
}
