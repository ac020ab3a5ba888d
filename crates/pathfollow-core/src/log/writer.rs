//! The MCAP writer: [`Logger`].

use super::descriptor;
use super::proto::*;
use super::records::{ControlRecord, Pose, RunInfo, SampleRecord};
use super::{CONFIG_ATTACHMENT, RUN_METADATA, SCHEMA_ENCODING, Topic, frames};
use crate::error::{finite, finite_vector, positive, unit_vector};
use crate::{Error, Vector3, math};
use mcap::records::MessageHeader;
use prost_types::{Duration, Timestamp};
use std::borrow::Cow;
use std::collections::BTreeMap;
use std::fs::File;
use std::io::{self, BufWriter, Seek, SeekFrom, Write};
use std::path::Path;
use std::string::{String, ToString};
use std::vec::Vec;
use std::{format, vec};

/// Chunk compression.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Compression {
    /// zstd (the default): about half the uncompressed size on these logs (noisy doubles).
    #[default]
    Zstd,
    /// lz4: faster, about 20% larger than zstd.
    Lz4,
    /// Uncompressed chunks.
    None,
}

/// Settings of a [`Logger`]. All intervals are in data time (the timestamps passed in).
#[derive(Clone, Debug, PartialEq)]
pub struct LoggerOptions {
    /// Chunk compression.
    pub compression: Compression,
    /// Flush interval (s) of data time: the current chunk is closed and written to the file as
    /// soon as a record's time is at least this much after the previous flush. This bounds the
    /// loss on a crash (see the module docs). Default 1 s.
    pub flush_interval: f64,
    /// Sample logging period (s): of the samples offered to [`Logger::log_sample`], the first
    /// one in each interval `[k P, (k + 1) P)` of data time is logged. `0` logs every sample.
    /// Default 0.01 s (100 Hz; see the module docs for why).
    pub sample_period: f64,
    /// Interval (s) of data time between two messages of the travelled path. Default 0.5 s.
    pub trail_interval: f64,
    /// Spacing (m) of the travelled path's drawn points: a measured position is kept when it
    /// is at least this far from the last kept one (the latest is always drawn). Default
    /// 0.5 mm: a chord of 0.5 mm departs from a 10 mm bend by 3 um, far below the line width.
    pub trail_spacing: f64,
    /// Target uncompressed chunk size (bytes, at most 256 MiB); a chunk is also closed at every
    /// flush, so with the default 1 MiB this only matters for very fast logging.
    pub chunk_size: u64,
    /// Also `fsync` the file at every flush, so that the flushed data survives a power loss,
    /// not only a killed process. Default off (one `fsync` per second costs little, but on
    /// a laptop disk it can stall the loop for milliseconds).
    pub sync_on_flush: bool,
    /// Drawn length (m) of the desired-axis arrow (and the width scale of both arrows).
    /// Default 20 mm, a little more than the 14 mm swimmer.
    pub axis_arrow_length: f64,
    /// Drawn length per tesla (m/T) of the field arrow. Default 2 m/T: 10 mT draws 20 mm.
    pub field_arrow_scale: f64,
    /// Names of the controller's status codes, written as metadata (`status.<code>` = name) of
    /// the `/control` channel.
    pub status_names: BTreeMap<u32, String>,
}

impl Default for LoggerOptions {
    fn default() -> Self {
        Self {
            compression: Compression::Zstd,
            flush_interval: 1.0,
            sample_period: 0.01,
            trail_interval: 0.5,
            trail_spacing: 0.5e-3,
            chunk_size: 1 << 20,
            sync_on_flush: false,
            axis_arrow_length: 0.02,
            field_arrow_scale: 2.0,
            status_names: BTreeMap::new(),
        }
    }
}

/// Largest [`LoggerOptions::chunk_size`] (bytes).
const MAX_CHUNK_SIZE: u64 = 256 << 20;

/// Nanoseconds (rounded to the nearest) from seconds: the timestamps the logger takes.
///
/// Fails for a negative or non-finite time, or one beyond `u64` nanoseconds (~584 years).
pub fn time_ns(seconds: f64) -> Result<u64, Error> {
    finite("time (s)", seconds)?;
    // 1.8e10 s keeps seconds * 1e9 below u64::MAX (1.8447e19 ns).
    if !(0.0..=1.8e10).contains(&seconds) {
        return Err(Error::OutOfRange {
            name: "time (s)",
            value: seconds,
            expected: "in [0, 1.8e10] s",
        });
    }
    Ok(math::floor(seconds * 1e9 + 0.5) as u64)
}

fn seconds_to_ns(name: &'static str, seconds: f64, allow_zero: bool) -> Result<u64, Error> {
    let seconds = if allow_zero {
        finite(name, seconds)?
    } else {
        positive(name, seconds)?
    };
    if !(0.0..=1.8e10).contains(&seconds) {
        return Err(Error::OutOfRange {
            name,
            value: seconds,
            expected: "in [0, 1.8e10] s",
        });
    }
    Ok(math::floor(seconds * 1e9 + 0.5) as u64)
}

fn log_error(context: &str, error: impl core::fmt::Display) -> Error {
    Error::Log {
        message: format!("{context}: {error}"),
    }
}

/// The file a [`Logger`] made by [`Logger::create`] writes: buffered, with its position kept in
/// memory (the MCAP writer asks for it at every chunk; asking the OS would flush the buffer)
/// and an optional `fsync` on flush.
#[derive(Debug)]
pub struct LogFile {
    file: BufWriter<File>,
    position: u64,
    sync: bool,
}

impl Write for LogFile {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        let written = self.file.write(buf)?;
        self.position += written as u64;
        Ok(written)
    }

    fn flush(&mut self) -> io::Result<()> {
        self.file.flush()?;
        if self.sync {
            self.file.get_ref().sync_data()?;
        }
        Ok(())
    }
}

impl Seek for LogFile {
    fn seek(&mut self, pos: SeekFrom) -> io::Result<u64> {
        self.position = self.file.seek(pos)?;
        Ok(self.position)
    }

    fn stream_position(&mut self) -> io::Result<u64> {
        Ok(self.position)
    }
}

/// Options converted to nanoseconds, validated.
#[derive(Clone, Debug)]
struct Settings {
    flush_interval_ns: u64,
    sample_period_ns: u64,
    trail_interval_ns: u64,
    trail_spacing: f64,
    axis_arrow_length: f64,
    field_arrow_scale: f64,
}

/// Most points drawn for the travelled path: past this, every other kept point is dropped and
/// the spacing doubled, so that a message stays under ~55 kB however long the run.
const MAX_TRAIL_POINTS: usize = 2000;

/// The travelled path, drawn whole in every message: Foxglove shows only the latest message of
/// a topic after a seek (its "lookback"), so a message of the path since the previous one would
/// leave a seek showing half a second of path. Each message is the entity `travelled_path`,
/// replacing the previous one, with the measured positions thinned to
/// [`LoggerOptions::trail_spacing`] apart and the latest position at its end.
#[derive(Debug, Default)]
struct Trail {
    /// Kept positions (m), each at least `spacing` from the previous one.
    kept: Vec<Vector3>,
    /// The latest position, drawn at the end of the strip.
    latest: Option<Vector3>,
    /// Current spacing (m): the option's, doubled each time the path outgrows
    /// [`MAX_TRAIL_POINTS`].
    spacing: f64,
    /// Time (ns) of the previous message, or of the first point.
    since_ns: Option<u64>,
    /// Time (ns) of the latest position.
    latest_ns: u64,
    /// A position arrived since the previous message.
    pending: bool,
}

impl Trail {
    fn push(&mut self, position: Vector3, time_ns: u64, spacing: f64) {
        if self.spacing == 0.0 {
            self.spacing = spacing;
        }
        let far = self
            .kept
            .last()
            .is_none_or(|last| math::norm(&(position - last)) >= self.spacing);
        if far {
            self.kept.push(position);
            if self.kept.len() > MAX_TRAIL_POINTS {
                let mut index = 0;
                self.kept.retain(|_| {
                    index += 1;
                    index % 2 == 1
                });
                self.spacing *= 2.0;
            }
        }
        self.latest = Some(position);
        self.latest_ns = time_ns;
        self.pending = true;
    }

    /// The drawn points: the kept ones and the latest one.
    fn points(&self) -> Vec<Vector3> {
        let mut points = Vec::with_capacity(self.kept.len() + 1);
        points.extend_from_slice(&self.kept);
        if let Some(latest) = self.latest
            && self.kept.last() != Some(&latest)
        {
            points.push(latest);
        }
        points
    }
}

/// Writes a run to an MCAP file: per control step, per (decimated) simulation sample, the
/// reference path, and the run's configuration. See the module docs for the topics.
///
/// Call [`Logger::finish`] at the end: it writes the summary and index and reports errors.
/// Dropping an unfinished logger finishes it too but ignores errors.
pub struct Logger<W: Write + Seek = LogFile> {
    writer: Option<mcap::Writer<W>>,
    channels: [u16; Topic::COUNT],
    sequences: [u32; Topic::COUNT],
    settings: Settings,
    last_control_ns: Option<u64>,
    last_sample_ns: Option<u64>,
    last_sample_bin: Option<u64>,
    last_reference_ns: Option<u64>,
    next_flush_ns: Option<u64>,
    trail: Trail,
    buffer: Vec<u8>,
    /// JSON channels added by [`Logger::log_json`]: topic, channel id, next sequence, last time.
    json_channels: Vec<(String, u16, u32, u64)>,
    json_schema: Option<u16>,
    /// The `/sample/channels` channel, once a rig's sample added it: id, next sequence, the
    /// number of channels.
    channel_samples: Option<(u16, u32, usize)>,
    /// A copy of every message written since the last [`Logger::drain_tap`], when tapping.
    tap: Option<Vec<Tapped>>,
}

/// A message as written to the log, copied for a live view ([`Logger::set_tap`]).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Tapped {
    /// Its topic.
    pub topic: String,
    /// Its log time (ns).
    pub log_time: u64,
    /// Its bytes, exactly as in the log.
    pub data: Vec<u8>,
}

/// What a viewer needs to decode a topic's messages: the log's channel and schema.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ChannelInfo {
    /// The topic.
    pub topic: String,
    /// The messages' encoding (`protobuf`, `json`).
    pub message_encoding: String,
    /// The schema's name (`foxglove.PoseInFrame`, ...).
    pub schema_name: String,
    /// The schema's encoding (`protobuf`, `jsonschema`).
    pub schema_encoding: String,
    /// The schema (a serialized `FileDescriptorSet`, or a JSON schema).
    pub schema_data: Vec<u8>,
}

/// The schema name, encoding and data of the JSON channels ([`Logger::log_json`]).
const JSON_SCHEMA: (&str, &str, &[u8]) = ("object", "jsonschema", br#"{"type":"object"}"#);

/// The channels every log has (the protobuf topics of the module docs), with their schemas,
/// in the order they are added to a file.
pub fn channels() -> Vec<ChannelInfo> {
    Topic::ALL
        .iter()
        .map(|topic| ChannelInfo {
            topic: topic.name().to_string(),
            message_encoding: SCHEMA_ENCODING.to_string(),
            schema_name: topic.schema().to_string(),
            schema_encoding: SCHEMA_ENCODING.to_string(),
            schema_data: descriptor::file_of(topic.schema())
                .map(descriptor::schema_data)
                .unwrap_or_default(),
        })
        .collect()
}

/// The channel of an N-coil rig's channel currents (`/sample/channels`,
/// [`Logger::log_channel_sample`]), which a log has only when a rig's sample added it.
pub fn channel_samples_channel() -> ChannelInfo {
    ChannelInfo {
        topic: super::topics::SAMPLE_CHANNELS.to_string(),
        message_encoding: SCHEMA_ENCODING.to_string(),
        schema_name: "pathfollow.ChannelSample".to_string(),
        schema_encoding: SCHEMA_ENCODING.to_string(),
        schema_data: descriptor::schema_data(descriptor::CHANNELS_FILE),
    }
}

/// The channel of a JSON topic ([`Logger::log_json`]).
pub fn json_channel(topic: &str) -> ChannelInfo {
    ChannelInfo {
        topic: topic.to_string(),
        message_encoding: "json".to_string(),
        schema_name: JSON_SCHEMA.0.to_string(),
        schema_encoding: JSON_SCHEMA.1.to_string(),
        schema_data: JSON_SCHEMA.2.to_vec(),
    }
}

impl<W: Write + Seek> core::fmt::Debug for Logger<W> {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.debug_struct("Logger")
            .field("finished", &self.writer.is_none())
            .field("last_control_ns", &self.last_control_ns)
            .field("last_sample_ns", &self.last_sample_ns)
            .finish_non_exhaustive()
    }
}

impl Logger<LogFile> {
    /// Creates (or truncates) the file at `path` and writes the header, schemas, channels and
    /// the run's configuration, flushed to the file before returning.
    pub fn create(
        path: impl AsRef<Path>,
        options: &LoggerOptions,
        run: &RunInfo,
    ) -> Result<Self, Error> {
        let path = path.as_ref();
        let file = File::create(path)
            .map_err(|e| log_error(&format!("cannot create {}", path.display()), e))?;
        let sink = LogFile {
            file: BufWriter::new(file),
            position: 0,
            sync: options.sync_on_flush,
        };
        Self::new(sink, options, run)
    }
}

impl<W: Write + Seek> Logger<W> {
    /// A logger writing to any seekable writer (e.g. an in-memory `Cursor<Vec<u8>>`); the file
    /// header, schemas, channels and configuration are written and flushed.
    pub fn new(writer: W, options: &LoggerOptions, run: &RunInfo) -> Result<Self, Error> {
        let settings = Settings {
            flush_interval_ns: seconds_to_ns("flush_interval (s)", options.flush_interval, false)?,
            sample_period_ns: seconds_to_ns("sample_period (s)", options.sample_period, true)?,
            trail_interval_ns: seconds_to_ns("trail_interval (s)", options.trail_interval, false)?,
            trail_spacing: positive("trail_spacing (m)", options.trail_spacing)?,
            axis_arrow_length: positive("axis_arrow_length (m)", options.axis_arrow_length)?,
            field_arrow_scale: positive("field_arrow_scale (m/T)", options.field_arrow_scale)?,
        };
        // The writer reserves a buffer of this size up front, and `read` refuses chunks above
        // 1 GiB as damage.
        if !(1..=MAX_CHUNK_SIZE).contains(&options.chunk_size) {
            return Err(Error::OutOfRange {
                name: "chunk_size (bytes)",
                value: options.chunk_size as f64,
                expected: "in [1, 256 MiB]",
            });
        }
        if let Some(json) = &run.config_json {
            serde_json::from_str::<serde_json::Value>(json)
                .map_err(|e| log_error("the run's config_json is not valid JSON", e))?;
        }
        let compression = match options.compression {
            Compression::Zstd => Some(mcap::Compression::Zstd),
            Compression::Lz4 => Some(mcap::Compression::Lz4),
            Compression::None => None,
        };
        // `disable_seeking` makes the writer build each chunk in memory and write it whole when
        // it closes: the file never holds a chunk with a placeholder header, so a crash leaves
        // at most one partially written record at the end. One compression thread: chunks are
        // small and the machine is shared with the control loop.
        let mut writer = mcap::WriteOptions::new()
            .compression(compression)
            .chunk_size(Some(options.chunk_size))
            .disable_seeking(true)
            .compression_threads(0)
            .library(format!(
                "pathfollow-core/{}; {}",
                env!("CARGO_PKG_VERSION"),
                mcap::LIBRARY_IDENTIFIER
            ))
            .create(writer)
            .map_err(|e| log_error("cannot start the MCAP file", e))?;

        let mut schema_ids: Vec<(&str, u16)> = Vec::new();
        let mut channels = [0u16; Topic::COUNT];
        for topic in Topic::ALL {
            let schema = topic.schema();
            let schema_id = match schema_ids.iter().find(|(name, _)| *name == schema) {
                Some(&(_, id)) => id,
                None => {
                    let file = descriptor::file_of(schema).ok_or_else(|| Error::Log {
                        message: format!("no descriptor for schema {schema}"),
                    })?;
                    let id = writer
                        .add_schema(schema, SCHEMA_ENCODING, &descriptor::schema_data(file))
                        .map_err(|e| log_error("cannot add a schema", e))?;
                    schema_ids.push((schema, id));
                    id
                }
            };
            let mut metadata = BTreeMap::new();
            if topic == Topic::Control {
                for (code, name) in &options.status_names {
                    metadata.insert(format!("status.{code}"), name.clone());
                }
            }
            channels[topic as usize] = writer
                .add_channel(schema_id, topic.name(), SCHEMA_ENCODING, &metadata)
                .map_err(|e| log_error("cannot add a channel", e))?;
        }

        let mut metadata = run.metadata.clone();
        metadata.insert(
            "pathfollow_version".to_string(),
            env!("CARGO_PKG_VERSION").to_string(),
        );
        writer
            .write_metadata(&mcap::records::Metadata {
                name: RUN_METADATA.to_string(),
                metadata,
            })
            .map_err(|e| log_error("cannot write the run metadata", e))?;
        if let Some(json) = &run.config_json {
            writer
                .attach(&mcap::Attachment {
                    log_time: 0,
                    create_time: 0,
                    name: CONFIG_ATTACHMENT.to_string(),
                    media_type: "application/json".to_string(),
                    data: Cow::Borrowed(json.as_bytes()),
                })
                .map_err(|e| log_error("cannot attach the configuration", e))?;
        }
        writer
            .flush()
            .map_err(|e| log_error("cannot flush the log", e))?;

        Ok(Self {
            writer: Some(writer),
            channels,
            sequences: [0; Topic::COUNT],
            settings,
            last_control_ns: None,
            last_sample_ns: None,
            last_sample_bin: None,
            last_reference_ns: None,
            next_flush_ns: None,
            trail: Trail::default(),
            buffer: Vec::with_capacity(512),
            json_channels: Vec::new(),
            json_schema: None,
            channel_samples: None,
            tap: None,
        })
    }

    /// Starts (`true`) or stops keeping a copy of every message written, for
    /// [`Logger::drain_tap`] (a live view streaming the log's channels as the run goes on).
    pub fn set_tap(&mut self, on: bool) {
        self.tap = on.then(|| self.tap.take().unwrap_or_default());
    }

    /// The messages written since the last call, in order (none when not tapping).
    pub fn drain_tap(&mut self) -> Vec<Tapped> {
        self.tap.as_mut().map(core::mem::take).unwrap_or_default()
    }

    fn tapped(&mut self, topic: &str, log_time: u64, data: &[u8]) {
        if let Some(tap) = &mut self.tap {
            tap.push(Tapped {
                topic: topic.to_string(),
                log_time,
                data: data.to_vec(),
            });
        }
    }

    /// Records one control step at `time_ns` (ns, simulation or wall time): `/control`,
    /// `/measured/pose`, `/measured/transform`, `/scene/arrows`, `/true/pose` and
    /// `/true/transform` when the true pose is given, and now and then a segment of
    /// `/scene/travelled_path`.
    ///
    /// Fails, writing nothing, when `time_ns` is not after the previous control step's
    /// ([`Error::OutOfRange`]), when a geometric field is not finite or an axis has zero
    /// length, or when writing fails ([`Error::Log`]).
    pub fn log_control(&mut self, time_ns: u64, record: &ControlRecord) -> Result<(), Error> {
        after("control step time (s)", time_ns, self.last_control_ns)?;
        check_pose("measured pose", &record.measured)?;
        if let Some(truth) = &record.truth {
            check_pose("true pose", truth)?;
        }
        finite_vector("desired_axis", &record.desired_axis)?;
        finite_vector("field (T)", &record.field)?;

        let stamp = timestamp(time_ns);
        let step = PfControlStep {
            measured: Some(pf_pose(&record.measured)),
            truth: record.truth.as_ref().map(pf_pose),
            error: Some(PfErrorState {
                s: record.error.s,
                d_y: record.error.d_y,
                theta_de: record.error.theta_de,
                d_z: record.error.d_z,
                theta_ie: record.error.theta_ie,
            }),
            chained: Some(PfChainedState {
                x1: record.chained.x1,
                x2: record.chained.x2,
                x3: record.chained.x3,
                x4: record.chained.x4,
                x5: record.chained.x5,
            }),
            inputs: Some(PfChainedInputs {
                u1: record.inputs.u1,
                u2: record.inputs.u2,
                u3: record.inputs.u3,
            }),
            omega_y: record.omega_y,
            omega_z: record.omega_z,
            desired_axis: Some(pf_vector(&record.desired_axis)),
            field: Some(pf_vector(&record.field)),
            status: record.status,
        };
        self.write(Topic::Control, time_ns, &step)?;
        let pose = fg_pose(&record.measured);
        self.write(
            Topic::MeasuredPose,
            time_ns,
            &FgPoseInFrame {
                timestamp: Some(stamp),
                frame_id: frames::WORLD.to_string(),
                pose: Some(pose),
            },
        )?;
        self.write(
            Topic::MeasuredTransform,
            time_ns,
            &transform(stamp, frames::SWIMMER, &pose),
        )?;
        if let Some(truth) = &record.truth {
            let pose = fg_pose(truth);
            self.write(
                Topic::TruePose,
                time_ns,
                &FgPoseInFrame {
                    timestamp: Some(stamp),
                    frame_id: frames::WORLD.to_string(),
                    pose: Some(pose),
                },
            )?;
            self.write(
                Topic::TrueTransform,
                time_ns,
                &transform(stamp, frames::SWIMMER_TRUE, &pose),
            )?;
        }
        let arrows = self.arrows(time_ns, record);
        self.write(Topic::Arrows, time_ns, &arrows)?;
        self.last_control_ns = Some(time_ns);

        self.trail.push(
            record.measured.position,
            time_ns,
            self.settings.trail_spacing,
        );
        match self.trail.since_ns {
            None => self.trail.since_ns = Some(time_ns),
            Some(since) if time_ns - since >= self.settings.trail_interval_ns => {
                self.write_trail_segment()?;
            }
            Some(_) => {}
        }
        self.after_record(time_ns)
    }

    /// Offers one sample of the fast loop at `time_ns` (ns); it is logged (`/sample`) if it is
    /// the first offered in its [`LoggerOptions::sample_period`] interval. Returns whether it
    /// was logged.
    ///
    /// Every offered sample is checked: its time must be after the previous offered sample's
    /// ([`Error::OutOfRange`]) and its vectors finite.
    pub fn log_sample(&mut self, time_ns: u64, record: &SampleRecord) -> Result<bool, Error> {
        self.offer_sample(time_ns, record, false)
    }

    /// Logs one sample of the fast loop at `time_ns` (ns) whatever its
    /// [`LoggerOptions::sample_period`] interval: the last of a run (the coils' final zero),
    /// which a log must end with. Checked as [`Self::log_sample`] checks.
    pub fn log_last_sample(&mut self, time_ns: u64, record: &SampleRecord) -> Result<(), Error> {
        self.offer_sample(time_ns, record, true).map(drop)
    }

    /// Logs one sample of an N-coil rig's loop: `record` on `/sample` (its pair currents
    /// should be zero) and, when that is written (the same decimation), the rig's `currents`
    /// (A, one per channel, 1 to 16, finite) and what the allocation gave up on
    /// `/sample/channels` at the same time. The channel is added at the first call; every
    /// later call must have the same number of channels. `last`: as [`Self::log_last_sample`].
    /// Returns whether the sample was written.
    pub fn log_channel_sample(
        &mut self,
        time_ns: u64,
        record: &SampleRecord,
        currents: &[f64],
        given_up: crate::coils::GivenUp,
        last: bool,
    ) -> Result<bool, Error> {
        if currents.is_empty() || currents.len() > crate::coils::rig::MAX_CHANNELS {
            return Err(Error::OutOfRange {
                name: "number of channel currents",
                value: currents.len() as f64,
                expected: "1 to 16",
            });
        }
        if let Some((_, _, n)) = self.channel_samples
            && n != currents.len()
        {
            return Err(Error::OutOfRange {
                name: "number of channel currents",
                value: currents.len() as f64,
                expected: "the number of the log's first channel sample",
            });
        }
        for &c in currents {
            finite("channel current (A)", c)?;
        }
        if !self.offer_sample(time_ns, record, last)? {
            return Ok(false);
        }
        let (channel, sequence) = match self.channel_samples {
            Some((id, sequence, _)) => (id, sequence),
            None => {
                let writer = self.writer.as_mut().ok_or_else(finished)?;
                let name = "pathfollow.ChannelSample";
                let schema = writer
                    .add_schema(
                        name,
                        SCHEMA_ENCODING,
                        &descriptor::schema_data(descriptor::CHANNELS_FILE),
                    )
                    .map_err(|e| log_error("cannot add a schema", e))?;
                let id = writer
                    .add_channel(
                        schema,
                        super::topics::SAMPLE_CHANNELS,
                        SCHEMA_ENCODING,
                        &BTreeMap::new(),
                    )
                    .map_err(|e| log_error("cannot add a channel", e))?;
                (id, 0)
            }
        };
        let message = PfChannelSample {
            currents: currents.to_vec(),
            given_up_magnitude: given_up.magnitude,
            given_up_gradient: given_up.gradient,
        };
        self.write_message(
            channel,
            sequence,
            super::topics::SAMPLE_CHANNELS,
            time_ns,
            &message,
        )?;
        self.channel_samples = Some((channel, sequence.wrapping_add(1), currents.len()));
        Ok(true)
    }

    fn offer_sample(
        &mut self,
        time_ns: u64,
        record: &SampleRecord,
        always: bool,
    ) -> Result<bool, Error> {
        after("sample time (s)", time_ns, self.last_sample_ns)?;
        if let Some(truth) = &record.truth {
            check_pose("true pose", truth)?;
        }
        finite_vector("sampled field (T)", &record.field)?;
        finite_vector("coil currents (A)", &record.currents)?;
        self.last_sample_ns = Some(time_ns);
        let bin = time_ns
            .checked_div(self.settings.sample_period_ns)
            .unwrap_or(time_ns);
        if self.last_sample_bin == Some(bin) && !always {
            return Ok(false);
        }
        self.last_sample_bin = Some(bin);

        let [sx, sy, sz] = record.saturated;
        let sample = PfSample {
            truth: record.truth.as_ref().map(pf_pose),
            field: Some(pf_vector(&record.field)),
            currents: Some(pf_vector(&record.currents)),
            saturated: Some(PfSaturation {
                x: sx,
                y: sy,
                z: sz,
            }),
        };
        self.write(Topic::Sample, time_ns, &sample)?;
        self.after_record(time_ns)?;
        Ok(true)
    }

    /// Records the reference path (`/scene/reference_path`) as a line strip through `points`
    /// (m, world frame), usually once at the start. A later call replaces the drawn path from
    /// its time on. Needs at least two points, all finite, and a time after the previous call's.
    pub fn log_reference_path(&mut self, time_ns: u64, points: &[Vector3]) -> Result<(), Error> {
        after("reference path time (s)", time_ns, self.last_reference_ns)?;
        if points.len() < 2 {
            return Err(Error::DegeneratePath {
                reason: "a reference path to log needs at least two points",
            });
        }
        for point in points {
            finite_vector("reference path point (m)", point)?;
        }
        let update = FgSceneUpdate {
            entities: vec![FgSceneEntity {
                timestamp: Some(timestamp(time_ns)),
                frame_id: frames::WORLD.to_string(),
                id: "reference_path".to_string(),
                lifetime: Some(Duration::default()),
                frame_locked: false,
                metadata: Vec::new(),
                arrows: Vec::new(),
                lines: vec![line_strip(points, REFERENCE_COLOR)],
            }],
        };
        self.write(Topic::ReferencePath, time_ns, &update)?;
        self.last_reference_ns = Some(time_ns);
        self.after_record(time_ns)
    }

    /// Records a JSON object `json` (text) on `topic` (a channel with message encoding `json`
    /// and a `jsonschema` schema of an object, added at its first message): events and
    /// statistics that have no protobuf schema here, e.g. the lab loop's `/lab/watchdog`
    /// and `/lab/timing`. Times must increase per topic; the text must be a JSON object.
    pub fn log_json(&mut self, topic: &str, time_ns: u64, json: &str) -> Result<(), Error> {
        let value: serde_json::Value = serde_json::from_str(json)
            .map_err(|e| log_error(&format!("the message for {topic} is not valid JSON"), e))?;
        if !value.is_object() {
            return Err(log_error(topic, "a JSON message must be an object"));
        }
        if !topic.starts_with('/')
            || Topic::ALL.iter().any(|t| t.name() == topic)
            || topic == super::topics::SAMPLE_CHANNELS
        {
            return Err(log_error(
                topic,
                "a JSON topic must start with '/' and not be one of the protobuf topics",
            ));
        }
        let index = match self.json_channels.iter().position(|c| c.0 == topic) {
            Some(index) => index,
            None => {
                let writer = self.writer.as_mut().ok_or_else(finished)?;
                let schema = match self.json_schema {
                    Some(id) => id,
                    None => {
                        let (name, encoding, data) = JSON_SCHEMA;
                        let id = writer
                            .add_schema(name, encoding, data)
                            .map_err(|e| log_error("cannot add a schema", e))?;
                        self.json_schema = Some(id);
                        id
                    }
                };
                let channel = writer
                    .add_channel(schema, topic, "json", &BTreeMap::new())
                    .map_err(|e| log_error("cannot add a channel", e))?;
                self.json_channels.push((topic.to_string(), channel, 0, 0));
                self.json_channels.len() - 1
            }
        };
        let (_, channel, sequence, last) = self.json_channels[index].clone();
        if sequence > 0 && time_ns <= last {
            return Err(Error::OutOfRange {
                name: "JSON message time (s)",
                value: time_ns as f64 * 1e-9,
                expected: "after the previous message of its topic",
            });
        }
        let header = MessageHeader {
            channel_id: channel,
            sequence,
            log_time: time_ns,
            publish_time: time_ns,
        };
        let writer = self.writer.as_mut().ok_or_else(finished)?;
        writer
            .write_to_known_channel(&header, json.as_bytes())
            .map_err(|e| log_error(&format!("cannot write to {topic}"), e))?;
        let entry = &mut self.json_channels[index];
        entry.2 = sequence.wrapping_add(1);
        entry.3 = time_ns;
        self.tapped(topic, time_ns, json.as_bytes());
        self.after_record(time_ns)
    }

    /// Closes the current chunk and writes it (and with [`LoggerOptions::sync_on_flush`],
    /// `fsync`s): everything logged so far is then readable by a streaming reader even if the
    /// process dies. The logger does this by itself every [`LoggerOptions::flush_interval`].
    pub fn flush(&mut self) -> Result<(), Error> {
        self.writer_mut()?
            .flush()
            .map_err(|e| log_error("cannot flush the log", e))
    }

    /// Writes the last travelled-path segment, the summary and the index, and flushes. Returns
    /// the underlying writer (for [`Logger::create`]: the [`LogFile`], which can be dropped).
    pub fn finish(mut self) -> Result<W, Error> {
        self.finish_inner()
    }

    /// Writes the travelled path's last segment now if one is pending ([`Logger::finish`]
    /// does it otherwise): before draining the tap a last time.
    pub fn finish_trail(&mut self) -> Result<(), Error> {
        if self.trail.pending {
            self.write_trail_segment()?;
        }
        Ok(())
    }

    fn finish_inner(&mut self) -> Result<W, Error> {
        self.finish_trail()?;
        let mut writer = self.writer.take().ok_or_else(finished)?;
        writer
            .finish()
            .map_err(|e| log_error("cannot write the summary", e))?;
        let mut inner = writer.into_inner();
        inner
            .flush()
            .map_err(|e| log_error("cannot flush the log", e))?;
        Ok(inner)
    }

    fn writer_mut(&mut self) -> Result<&mut mcap::Writer<W>, Error> {
        self.writer.as_mut().ok_or_else(finished)
    }

    fn write(
        &mut self,
        topic: Topic,
        time_ns: u64,
        message: &impl prost::Message,
    ) -> Result<(), Error> {
        let index = topic as usize;
        let (channel, sequence) = (self.channels[index], self.sequences[index]);
        self.write_message(channel, sequence, topic.name(), time_ns, message)?;
        self.sequences[index] = sequence.wrapping_add(1);
        Ok(())
    }

    /// Encodes `message` and writes it on the channel `channel` (of `topic`) as its `sequence`th
    /// message at `time_ns` (ns), a copy to the tap.
    fn write_message(
        &mut self,
        channel: u16,
        sequence: u32,
        topic: &str,
        time_ns: u64,
        message: &impl prost::Message,
    ) -> Result<(), Error> {
        self.buffer.clear();
        message
            .encode(&mut self.buffer)
            .map_err(|e| log_error("cannot encode a message", e))?;
        let header = MessageHeader {
            channel_id: channel,
            sequence,
            log_time: time_ns,
            publish_time: time_ns,
        };
        let writer = self.writer.as_mut().ok_or_else(finished)?;
        writer
            .write_to_known_channel(&header, &self.buffer)
            .map_err(|e| log_error(&format!("cannot write to {topic}"), e))?;
        if let Some(tap) = &mut self.tap {
            tap.push(Tapped {
                topic: topic.to_string(),
                log_time: time_ns,
                data: self.buffer.clone(),
            });
        }
        Ok(())
    }

    fn after_record(&mut self, time_ns: u64) -> Result<(), Error> {
        let interval = self.settings.flush_interval_ns;
        match self.next_flush_ns {
            None => self.next_flush_ns = Some(time_ns.saturating_add(interval)),
            Some(due) if time_ns >= due => {
                self.flush()?;
                self.next_flush_ns = Some(time_ns.saturating_add(interval));
            }
            Some(_) => {}
        }
        Ok(())
    }

    fn write_trail_segment(&mut self) -> Result<(), Error> {
        let time_ns = self.trail.latest_ns;
        self.trail.since_ns = Some(time_ns);
        self.trail.pending = false;
        let points = self.trail.points();
        if points.len() < 2 {
            return Ok(());
        }
        let update = FgSceneUpdate {
            entities: vec![FgSceneEntity {
                timestamp: Some(timestamp(time_ns)),
                frame_id: frames::WORLD.to_string(),
                id: "travelled_path".to_string(),
                lifetime: Some(Duration::default()),
                frame_locked: false,
                metadata: Vec::new(),
                arrows: Vec::new(),
                lines: vec![line_strip(&points, TRAIL_COLOR)],
            }],
        };
        self.write(Topic::TravelledPath, time_ns, &update)
    }

    fn arrows(&self, time_ns: u64, record: &ControlRecord) -> FgSceneUpdate {
        let length = self.settings.axis_arrow_length;
        let position = &record.measured.position;
        // The body axis is not drawn: the `swimmer` frame of `/measured/transform` shows it.
        let mut arrows = Vec::with_capacity(2);
        let mut names = Vec::with_capacity(2);
        for (name, direction, drawn, color) in [
            ("desired_axis", record.desired_axis, length, DESIRED_COLOR),
            (
                "field",
                record.field,
                math::norm(&record.field) * self.settings.field_arrow_scale,
                FIELD_COLOR,
            ),
        ] {
            // A zero vector has no direction to draw (e.g. a zero field before the first step).
            if let Ok(unit) = unit_vector("arrow", &direction) {
                arrows.push(arrow(position, &unit, drawn, length, color));
                names.push(name);
            }
        }
        FgSceneUpdate {
            entities: vec![FgSceneEntity {
                timestamp: Some(timestamp(time_ns)),
                frame_id: frames::WORLD.to_string(),
                id: "arrows".to_string(),
                lifetime: Some(Duration::default()),
                frame_locked: false,
                metadata: vec![FgKeyValuePair {
                    key: "arrows".to_string(),
                    value: names.join(","),
                }],
                arrows,
                lines: Vec::new(),
            }],
        }
    }
}

impl<W: Write + Seek> Drop for Logger<W> {
    fn drop(&mut self) {
        if self.writer.is_some() {
            // Errors cannot be reported from `drop`; `finish` is the way to see them.
            let _ = self.finish_inner();
        }
    }
}

fn finished() -> Error {
    Error::Log {
        message: "the logger is already finished".to_string(),
    }
}

fn after(name: &'static str, time_ns: u64, previous: Option<u64>) -> Result<(), Error> {
    match previous {
        Some(previous) if time_ns <= previous => Err(Error::OutOfRange {
            name,
            value: time_ns as f64 * 1e-9,
            expected: "after the previous record's time on the same stream",
        }),
        _ => Ok(()),
    }
}

fn check_pose(name: &'static str, pose: &Pose) -> Result<(), Error> {
    finite_vector(name, &pose.position)?;
    unit_vector(name, &pose.axis)?;
    Ok(())
}

pub(crate) fn timestamp(time_ns: u64) -> Timestamp {
    // u64 nanoseconds / 1e9 < 1.9e10 fits i64; the remainder < 1e9 fits i32.
    Timestamp {
        seconds: (time_ns / 1_000_000_000) as i64,
        nanos: (time_ns % 1_000_000_000) as i32,
    }
}

fn pf_vector(v: &Vector3) -> PfVector3 {
    PfVector3 {
        x: v.x,
        y: v.y,
        z: v.z,
    }
}

fn pf_pose(pose: &Pose) -> PfPose {
    PfPose {
        position: Some(pf_vector(&pose.position)),
        axis: Some(pf_vector(&pose.axis)),
    }
}

fn fg_vector(v: &Vector3) -> FgVector3 {
    FgVector3 {
        x: v.x,
        y: v.y,
        z: v.z,
    }
}

/// The shortest rotation taking world `x` onto `direction` (any non-zero length), as the
/// quaternion `(1 + x.n, x cross n)` normalised; half a turn about `z` when `n = -x`.
/// The orientation (`x, y, z, w`) the viewers' messages give a pose with body axis
/// `direction` (non-zero): the shortest rotation taking world `x` onto it (the roll is not
/// measured). The live view uses it too, so that its messages equal the log's.
pub fn axis_orientation(direction: &Vector3) -> [f64; 4] {
    let q = orientation(direction);
    [q.x, q.y, q.z, q.w]
}

pub(crate) fn orientation(direction: &Vector3) -> FgQuaternion {
    let norm = math::norm(direction);
    let n = direction / norm;
    let w = 1.0 + n.x;
    // 1 + n.x below 1e-12 means n within ~1.4e-6 rad of -x: the cross product has lost its
    // direction there, and half a turn about z is within that angle of the exact rotation.
    if w < 1e-12 {
        return FgQuaternion {
            x: 0.0,
            y: 0.0,
            z: 1.0,
            w: 0.0,
        };
    }
    let (x, y, z) = (0.0, -n.z, n.y);
    let q_norm = math::sqrt(w * w + y * y + z * z);
    FgQuaternion {
        x: x / q_norm,
        y: y / q_norm,
        z: z / q_norm,
        w: w / q_norm,
    }
}

fn fg_pose(pose: &Pose) -> FgPose {
    FgPose {
        position: Some(fg_vector(&pose.position)),
        orientation: Some(orientation(&pose.axis)),
    }
}

fn transform(stamp: Timestamp, child: &str, pose: &FgPose) -> FgFrameTransform {
    FgFrameTransform {
        timestamp: Some(stamp),
        parent_frame_id: frames::WORLD.to_string(),
        child_frame_id: child.to_string(),
        translation: pose.position,
        rotation: pose.orientation,
    }
}

const IDENTITY: FgPose = FgPose {
    position: Some(FgVector3 {
        x: 0.0,
        y: 0.0,
        z: 0.0,
    }),
    orientation: Some(FgQuaternion {
        x: 0.0,
        y: 0.0,
        z: 0.0,
        w: 1.0,
    }),
};

const fn rgba(r: f64, g: f64, b: f64, a: f64) -> FgColor {
    FgColor { r, g, b, a }
}

const fn rgb8(r: u8, g: u8, b: u8) -> FgColor {
    rgba(r as f64 / 255.0, g as f64 / 255.0, b as f64 / 255.0, 1.0)
}

// The colours of the plots and of the Rerun scene (`pathfollow.viewers.COLORS`, checked by
// `tests/test_viewers.py`), so that every viewer draws a run alike.
const REFERENCE_COLOR: FgColor = rgb8(214, 39, 40);
const TRAIL_COLOR: FgColor = rgb8(31, 119, 180);
const DESIRED_COLOR: FgColor = rgb8(44, 160, 44);
const FIELD_COLOR: FgColor = rgb8(255, 127, 14);

fn line_strip(points: &[Vector3], color: FgColor) -> FgLinePrimitive {
    FgLinePrimitive {
        r#type: FgLineType::Strip as i32,
        pose: Some(IDENTITY),
        // Pixels (scale invariant), so the line shows at any zoom on a centimetre-sized path.
        thickness: 2.0,
        scale_invariant: true,
        points: points.iter().map(fg_vector).collect(),
        color: Some(color),
    }
}

/// An arrow of total length `length` (m) from `origin` along `unit`, with a head a quarter of
/// its length and diameters proportional to `width_scale` (m) so all arrows look alike.
fn arrow(
    origin: &Vector3,
    unit: &Vector3,
    length: f64,
    width_scale: f64,
    color: FgColor,
) -> FgArrowPrimitive {
    FgArrowPrimitive {
        pose: Some(FgPose {
            position: Some(fg_vector(origin)),
            orientation: Some(orientation(unit)),
        }),
        shaft_length: 0.75 * length,
        shaft_diameter: 0.05 * width_scale,
        head_length: 0.25 * length,
        head_diameter: 0.12 * width_scale,
        color: Some(color),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Rotates world x by the quaternion (v' = q v q*), independently of `orientation`.
    fn rotate_x(q: &FgQuaternion) -> Vector3 {
        let quat = nalgebra::UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(
            q.w, q.x, q.y, q.z,
        ));
        quat * Vector3::x()
    }

    #[test]
    fn orientation_maps_x_onto_the_direction() {
        for direction in [
            Vector3::new(1.0, 0.0, 0.0),
            Vector3::new(0.0, 1.0, 0.0),
            Vector3::new(0.0, 0.0, -2.0),
            Vector3::new(0.3, -0.4, 0.5),
            Vector3::new(-1.0, 1e-3, 0.0),
            Vector3::new(-1.0, 0.0, 0.0),
        ] {
            let q = orientation(&direction);
            let unit = direction / direction.norm();
            // A unit quaternion from a normalised formula: 1e-14 is a few ulps of the result.
            assert!((q.w * q.w + q.x * q.x + q.y * q.y + q.z * q.z - 1.0).abs() < 1e-14);
            assert!((rotate_x(&q) - unit).norm() < 1e-12, "{direction:?}");
        }
    }

    #[test]
    fn a_long_trail_stays_bounded_and_spaced() {
        let mut trail = Trail::default();
        // 10 m of straight path in 0.1 mm steps: 100,000 positions.
        for k in 0..100_000u64 {
            trail.push(Vector3::new(k as f64 * 1e-4, 0.0, 0.0), k, 0.5e-3);
        }
        let points = trail.points();
        assert!(points.len() <= MAX_TRAIL_POINTS + 1, "{}", points.len());
        assert_eq!(points.first(), Some(&Vector3::zeros()));
        assert_eq!(
            points.last(),
            Some(&Vector3::new(99_999.0 * 1e-4, 0.0, 0.0))
        );
        // Kept points are at least the current spacing apart (it doubled as the path grew).
        assert!(trail.spacing > 0.5e-3);
        for pair in points[..points.len() - 1].windows(2) {
            assert!((pair[1] - pair[0]).norm() >= 0.5e-3 - 1e-12);
        }
    }

    #[test]
    fn time_ns_rounds_and_rejects() {
        assert_eq!(time_ns(0.0), Ok(0));
        assert_eq!(time_ns(0.001), Ok(1_000_000));
        assert_eq!(time_ns(1.5e-9), Ok(2));
        assert!(time_ns(-1e-3).is_err());
        assert!(time_ns(f64::NAN).is_err());
        assert!(time_ns(2e10).is_err());
    }

    #[test]
    fn timestamp_splits_seconds() {
        let t = timestamp(12_345_678_901);
        assert_eq!((t.seconds, t.nanos), (12, 345_678_901));
    }
}
