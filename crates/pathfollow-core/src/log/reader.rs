//! Reading a log back into columns: [`read`], [`read_bytes`].

use super::proto::*;
use super::{SCHEMA_ENCODING, Topic};
use crate::Error;
use mcap::records::{Record, op};
use mcap::sans_io::{LinearReadEvent, LinearReader, LinearReaderOptions};
use prost::Message as _;
use std::borrow::Cow;
use std::collections::{BTreeMap, HashMap};
use std::path::Path;
use std::string::{String, ToString};
use std::vec::Vec;
use std::{format, vec};

/// One topic's messages as columns of `f64`.
///
/// Every table starts with the column `time` (s, the MCAP log time; exact nanoseconds in
/// [`Table::log_time_ns`]). The other columns are the numeric fields by their dotted protobuf
/// path, e.g. `error.d_y` on `/control` (Foxglove's plot path `/control.error.d_y`); booleans
/// are 0 or 1; a sub-message absent from a message (e.g. `truth` when no true pose was given)
/// reads as NaN. Timestamp fields inside the Foxglove messages equal the log time and are left
/// out. A `foxglove.SceneUpdate` topic has one row per point of its line primitives (columns
/// `x`, `y`, `z`, in m; consecutive travelled-path segments share their joining point); its
/// arrows are not decoded (their values are the `/control` fields).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Table {
    /// The schema's name, e.g. `pathfollow.ControlStep`.
    pub schema: String,
    /// Number of messages read (for a scene topic, not the number of rows).
    pub message_count: usize,
    /// Log time (ns) of each row.
    pub log_time_ns: Vec<u64>,
    /// Column names and values, in schema order; all of the same length.
    pub columns: Vec<(String, Vec<f64>)>,
    /// The channel's metadata (e.g. `status.<code>` = name on `/control`).
    pub metadata: BTreeMap<String, String>,
}

impl Table {
    /// The column `name`, if there is one.
    pub fn column(&self, name: &str) -> Option<&[f64]> {
        self.columns
            .iter()
            .find(|(n, _)| n == name)
            .map(|(_, values)| values.as_slice())
    }

    /// Number of rows.
    pub fn len(&self) -> usize {
        self.log_time_ns.len()
    }

    /// Whether there are no rows.
    pub fn is_empty(&self) -> bool {
        self.log_time_ns.is_empty()
    }

    fn new(schema: &str) -> Self {
        let mut columns = vec![("time".to_string(), Vec::new())];
        columns.extend(
            columns_of(schema)
                .iter()
                .map(|n| (n.to_string(), Vec::new())),
        );
        Self {
            schema: schema.to_string(),
            message_count: 0,
            log_time_ns: Vec::new(),
            columns,
            metadata: BTreeMap::new(),
        }
    }

    fn truncate(&mut self, rows: usize, messages: usize) {
        self.log_time_ns.truncate(rows);
        for (_, values) in &mut self.columns {
            values.truncate(rows);
        }
        self.message_count = messages;
    }
}

/// An attachment of the log (e.g. the run's JSON configuration).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Attachment {
    /// Its name, e.g. [`super::CONFIG_ATTACHMENT`].
    pub name: String,
    /// Its media type, e.g. `application/json`.
    pub media_type: String,
    /// Its log time (ns).
    pub log_time_ns: u64,
    /// Its content.
    pub data: Vec<u8>,
}

/// Something wrong with a file: a gap of damaged bytes skipped (with the time range of the
/// messages lost in it), or damage that cost nothing (a message index, the data section's CRC).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ReadWarning {
    /// Byte offset in the file: the start of the record that could not be read.
    pub offset: u64,
    /// Where reading resumed after the damage (the file's length when it did not); equal to
    /// `offset` when nothing was skipped.
    pub end_offset: u64,
    /// Log time (ns) from which messages were lost in the gap (the damaged chunk's first
    /// message time, or the last message read before the gap), when known.
    pub lost_from_ns: Option<u64>,
    /// Log time (ns) up to which messages were lost (the damaged chunk's last message time, or
    /// the first message read after the gap), when known.
    pub lost_to_ns: Option<u64>,
    /// What was wrong.
    pub message: String,
}

impl ReadWarning {
    fn note(offset: u64, message: String) -> Self {
        Self {
            offset,
            end_offset: offset,
            lost_from_ns: None,
            lost_to_ns: None,
            message,
        }
    }
}

impl core::fmt::Display for ReadWarning {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        write!(f, "at byte {}: {}", self.offset, self.message)?;
        if self.end_offset > self.offset {
            write!(f, "; bytes {}..{} skipped", self.offset, self.end_offset)?;
        }
        let seconds = |ns: u64| ns as f64 * 1e-9;
        match (self.lost_from_ns, self.lost_to_ns) {
            (Some(a), Some(b)) => write!(
                f,
                ", messages from t = {:.3} s to {:.3} s lost",
                seconds(a),
                seconds(b)
            ),
            (Some(a), None) => write!(f, ", messages after t = {:.3} s lost", seconds(a)),
            (None, Some(b)) => write!(f, ", messages before t = {:.3} s lost", seconds(b)),
            (None, None) => Ok(()),
        }
    }
}

/// What [`read`] recovered from a log.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct LogData {
    /// One table per channel topic (also for topics without messages).
    pub topics: BTreeMap<String, Table>,
    /// Metadata records by name (the run's is [`super::RUN_METADATA`]).
    pub metadata: BTreeMap<String, BTreeMap<String, String>>,
    /// Attachments, in file order.
    pub attachments: Vec<Attachment>,
    /// Empty for a complete, undamaged file. Otherwise one warning per gap of damaged bytes
    /// skipped (where, and the time range of the messages lost), per damaged record that cost
    /// no message, and, for a truncated file, where it ends.
    pub warnings: Vec<ReadWarning>,
    /// The data section ended properly and the file has a footer: the writer finished.
    pub complete: bool,
    /// The end of the last record read as valid: the file's length when it is complete, the
    /// end of the last whole chunk (or its message indexes) of a truncated file.
    pub valid_bytes: u64,
}

impl LogData {
    /// The table of `topic`, if the log has that channel.
    pub fn topic(&self, topic: &str) -> Option<&Table> {
        self.topics.get(topic)
    }
}

/// A chunk's declared uncompressed size above this is taken as corruption rather than
/// allocated (this logger's chunks are about 1 MiB at most).
const MAX_CHUNK_BYTES: u64 = 1 << 30;

/// Reads the log at `path`, skipping what is damaged.
///
/// With an intact summary (footer, summary CRC) the chunks are read through its chunk index:
/// a damaged chunk (CRC failure, bad header) is skipped and the others are read, so with `k`
/// damaged chunks exactly their messages are lost; damaged message indexes cost nothing.
/// Without one (a truncated file, a damaged summary) the data section is read record by record
/// and reading resynchronises after damage on the next valid chunk (one whose CRC checks). Every
/// gap is a [`ReadWarning`] with its offsets and the time range lost. A file that is not MCAP
/// (or is empty) is an [`Error::Log`], as is a file that cannot be read.
pub fn read(path: impl AsRef<Path>) -> Result<LogData, Error> {
    let path = path.as_ref();
    let bytes = std::fs::read(path).map_err(|e| Error::Log {
        message: format!("cannot read {}: {e}", path.display()),
    })?;
    read_bytes(&bytes).map_err(|e| match e {
        Error::Log { message } => Error::Log {
            message: format!("{}: {message}", path.display()),
        },
        other => other,
    })
}

#[derive(Clone)]
struct ChannelInfo {
    topic: String,
    schema: String,
}

#[derive(Default)]
struct State {
    /// Schema id to (name, encoding).
    schemas: HashMap<u16, (String, String)>,
    channels: HashMap<u16, ChannelInfo>,
    data: LogData,
    /// Log times per channel of the chunk just read, while only its message indexes follow.
    last_chunk: Option<HashMap<u16, Vec<u64>>>,
    /// Whether a chunk with messages was read (run info comes before any).
    seen_messages: bool,
    /// Log time (ns) of the last message read.
    last_time: Option<u64>,
}

impl State {
    fn add_attachment(&mut self, header: mcap::records::AttachmentHeader, data: Cow<'_, [u8]>) {
        self.data.attachments.push(Attachment {
            name: header.name,
            media_type: header.media_type,
            log_time_ns: header.log_time,
            data: data.into_owned(),
        });
    }

    fn add_schema(&mut self, id: u16, name: &str, encoding: &str) {
        self.schemas
            .insert(id, (name.to_string(), encoding.to_string()));
    }

    fn add_channel(&mut self, channel: &mcap::records::Channel) -> Result<(), String> {
        let schema = if channel.schema_id == 0 {
            String::new()
        } else {
            let (name, encoding) = self.schemas.get(&channel.schema_id).ok_or_else(|| {
                format!(
                    "channel {} refers to the unknown schema {}",
                    channel.topic, channel.schema_id
                )
            })?;
            if encoding != SCHEMA_ENCODING || channel.message_encoding != SCHEMA_ENCODING {
                // Not one of this logger's channels: keep only its times.
                String::new()
            } else {
                name.clone()
            }
        };
        self.data
            .topics
            .entry(channel.topic.clone())
            .or_insert_with(|| Table::new(&schema))
            .metadata
            .extend(channel.metadata.clone());
        self.channels.insert(
            channel.id,
            ChannelInfo {
                topic: channel.topic.clone(),
                schema,
            },
        );
        Ok(())
    }

    fn add_message(&mut self, channel_id: u16, log_time: u64, data: &[u8]) -> Result<(), String> {
        let channel = self
            .channels
            .get(&channel_id)
            .ok_or_else(|| format!("a message on the unknown channel {channel_id}"))?;
        let rows = if channel.schema == CHANNEL_SAMPLE {
            let (mut row, given_up) = decode_channel_sample(data)
                .map_err(|e| format!("a message on {}: {e}", channel.topic))?;
            row.extend_from_slice(&[bit(given_up.magnitude), bit(given_up.gradient)]);
            vec![row]
        } else {
            decode_rows(&channel.schema, data)
                .map_err(|e| format!("a message on {} does not decode: {e}", channel.topic))?
        };
        let table = self
            .data
            .topics
            .get_mut(&channel.topic)
            .ok_or_else(|| format!("no table for {}", channel.topic))?;
        // A rig's channel table takes its columns from its first message.
        if channel.schema == CHANNEL_SAMPLE
            && table.columns.len() == 1
            && let Some(row) = rows.first()
        {
            let channels = row.len().saturating_sub(2);
            table.columns.extend(
                (0..channels)
                    .map(|k| format!("currents.{k}"))
                    .chain([
                        "given_up_magnitude".to_string(),
                        "given_up_gradient".to_string(),
                    ])
                    .map(|name| (name, Vec::new())),
            );
        }
        table.message_count += 1;
        for row in rows {
            if row.len() + 1 != table.columns.len() {
                return Err(format!(
                    "a message on {} has the wrong shape",
                    channel.topic
                ));
            }
            table.log_time_ns.push(log_time);
            table.columns[0].1.push(log_time as f64 * 1e-9);
            for ((_, column), value) in table.columns[1..].iter_mut().zip(row) {
                column.push(value);
            }
        }
        Ok(())
    }

    /// Reads one chunk whole, or leaves the state as it was. `record` is the whole chunk
    /// record (opcode, length, body). Returns the log times (ns) of its first and last
    /// messages, if it has any.
    fn add_chunk(
        &mut self,
        header: &mcap::records::ChunkHeader,
        record: &[u8],
    ) -> Result<Option<(u64, u64)>, String> {
        // The chunk header is outside the chunk's CRC: a damaged size must not make the reader
        // allocate without bound. This logger's chunks compress about 3:1 and hold at most
        // ~1 MiB; 256:1 (or 16 MiB) leaves a wide margin for any genuine chunk.
        let limit = header
            .compressed_size
            .saturating_mul(256)
            .clamp(16 << 20, MAX_CHUNK_BYTES);
        if header.uncompressed_size > limit {
            return Err(format!(
                "the chunk claims {} uncompressed bytes from {} compressed",
                header.uncompressed_size, header.compressed_size
            ));
        }
        let saved_schemas = self.schemas.clone();
        let saved_channels = self.channels.clone();
        let saved_topics: Vec<(String, usize, usize)> = self
            .data
            .topics
            .iter()
            .map(|(name, t)| (name.clone(), t.len(), t.message_count))
            .collect();
        let mut times = HashMap::new();
        let result = self.add_chunk_records(record, limit as usize, &mut times);
        let mut span = None;
        if result.is_ok() {
            self.seen_messages |= !times.is_empty();
            let all = times.values().flatten();
            if let (Some(&first), Some(&last)) = (all.clone().min(), all.max()) {
                span = Some((first, last));
                self.last_time = Some(self.last_time.map_or(last, |t| t.max(last)));
            }
            self.last_chunk = Some(times);
        } else {
            self.schemas = saved_schemas;
            self.channels = saved_channels;
            self.data
                .topics
                .retain(|name, _| saved_topics.iter().any(|(n, _, _)| n == name));
            for (name, rows, messages) in saved_topics {
                if let Some(table) = self.data.topics.get_mut(&name) {
                    table.truncate(rows, messages);
                }
            }
        }
        result.map(|()| span)
    }

    fn add_chunk_records(
        &mut self,
        mut record: &[u8],
        limit: usize,
        times: &mut HashMap<u16, Vec<u64>>,
    ) -> Result<(), String> {
        // The sans-io reader decompresses the whole chunk and checks its CRC before it yields
        // the first record inside (prevalidation), and refuses any length above `limit`, so
        // damaged compressed data never reaches the record parser.
        let mut reader = LinearReader::new_with_options(
            LinearReaderOptions::default()
                .with_skip_start_magic(true)
                .with_skip_end_magic(true)
                .with_prevalidate_chunk_crcs(true)
                .with_record_length_limit(limit),
        );
        while let Some(event) = reader.next_event() {
            match event.map_err(|e| e.to_string())? {
                LinearReadEvent::ReadRequest(need) => {
                    let n = need.min(record.len());
                    reader.insert(n).copy_from_slice(&record[..n]);
                    reader.notify_read(n);
                    record = &record[n..];
                }
                LinearReadEvent::Record { data, opcode } => {
                    match mcap::parse_record(opcode, data).map_err(|e| e.to_string())? {
                        Record::Schema { header, .. } => {
                            self.add_schema(header.id, &header.name, &header.encoding)
                        }
                        Record::Channel(channel) => self.add_channel(&channel)?,
                        Record::Message { header, data } => {
                            self.add_message(header.channel_id, header.log_time, &data)?;
                            times
                                .entry(header.channel_id)
                                .or_default()
                                .push(header.log_time);
                        }
                        other => {
                            return Err(format!(
                                "unexpected {} inside a chunk",
                                record_name(other.opcode())
                            ));
                        }
                    }
                }
            }
        }
        Ok(())
    }
}

fn not_mcap(what: &str) -> Error {
    Error::Log {
        message: format!(
            "not an MCAP file: {what} (an MCAP file starts with the bytes 89 4D 43 41 50 30 0D 0A)"
        ),
    }
}

fn record_name(opcode: u8) -> String {
    let name = match opcode {
        op::HEADER => "header",
        op::FOOTER => "footer",
        op::SCHEMA => "schema",
        op::CHANNEL => "channel",
        op::MESSAGE => "message",
        op::CHUNK => "chunk",
        op::MESSAGE_INDEX => "message index",
        op::CHUNK_INDEX => "chunk index",
        op::ATTACHMENT => "attachment",
        op::ATTACHMENT_INDEX => "attachment index",
        op::STATISTICS => "statistics",
        op::METADATA => "metadata",
        op::METADATA_INDEX => "metadata index",
        op::SUMMARY_OFFSET => "summary offset",
        op::DATA_END => "data end",
        _ => return format!("record with opcode 0x{opcode:02x}"),
    };
    format!("{name} record")
}

/// Whether an attachment record's body holds its header, data length and CRC: `mcap` 0.26's
/// parser slices up to `len - 4` after the header without checking, and would panic on a
/// damaged length.
fn attachment_fits(body: &[u8]) -> bool {
    let u32_at = |at: usize| -> Option<usize> {
        let bytes = body.get(at..at.checked_add(4)?)?;
        Some(u32::from_le_bytes(bytes.try_into().ok()?) as usize)
    };
    // log_time, create_time (8 each), then name and media type (u32 length + bytes each),
    // then the data length (u64); the CRC (u32) ends the record.
    let fits = || -> Option<bool> {
        let after_name = 20usize.checked_add(u32_at(16)?)?;
        let after_media = after_name
            .checked_add(4)?
            .checked_add(u32_at(after_name)?)?;
        Some(body.len() >= after_media.checked_add(8 + 4)?)
    };
    fits().unwrap_or(false)
}

/// Reads a log held in memory; see [`read`].
pub fn read_bytes(bytes: &[u8]) -> Result<LogData, Error> {
    let magic = mcap::MAGIC;
    if bytes.is_empty() {
        return Err(not_mcap("the file is empty"));
    }
    if bytes.len() < magic.len() {
        if magic.starts_with(bytes) {
            let mut data = LogData::default();
            data.warnings.push(ReadWarning::note(
                0,
                format!(
                    "the file ends after {} bytes, inside the MCAP magic: nothing to read",
                    bytes.len()
                ),
            ));
            return Ok(data);
        }
        return Err(not_mcap("it does not start with the MCAP magic"));
    }
    if !bytes.starts_with(magic) {
        return Err(not_mcap("it does not start with the MCAP magic"));
    }
    let mut state = State::default();
    match Summary::of(bytes) {
        Ok(summary) => read_indexed(bytes, &summary, &mut state),
        Err(damage) => {
            if let Some((offset, message)) = damage {
                state.data.warnings.push(ReadWarning::note(
                    offset,
                    format!("{message}; the data section is read record by record instead"),
                ));
            }
            // The schemas and channels are written once, in the first chunk that uses them: a
            // damaged first chunk would make every later message undecodable. A summary that
            // only moved (bytes inserted or removed before it) still has them.
            if let Some(relocated) = RelocatedSummary::find(bytes) {
                for (id, name, encoding) in &relocated.schemas {
                    state.add_schema(*id, name, encoding);
                }
                for channel in &relocated.channels {
                    if let Err(message) = state.add_channel(channel) {
                        state.data.warnings.push(ReadWarning::note(
                            relocated.start as u64,
                            format!("summary: {message}"),
                        ));
                    }
                }
            }
            read_linear(bytes, &mut state);
        }
    }
    Ok(state.data)
}

/// One record of the file: its opcode, body and the offset just after it.
struct RawRecord<'a> {
    opcode: u8,
    body: &'a [u8],
    end: usize,
}

/// The record at `position`, if its 9-byte opcode and length and its body fit in the file.
fn record_at(bytes: &[u8], position: usize) -> Result<RawRecord<'_>, String> {
    let len = bytes.len();
    if len - position < 9 {
        return Err(format!(
            "the file ends {} bytes into a record's 9-byte opcode and length (truncated)",
            len - position
        ));
    }
    let opcode = bytes[position];
    let mut length_bytes = [0u8; 8];
    length_bytes.copy_from_slice(&bytes[position + 1..position + 9]);
    let length = u64::from_le_bytes(length_bytes);
    let available = (len - position - 9) as u64;
    if length > available {
        return Err(format!(
            "a {} of {length} bytes starts here but the file ends {available} bytes later \
             (truncated)",
            record_name(opcode)
        ));
    }
    // length <= available <= usize::MAX.
    let end = position + 9 + length as usize;
    Ok(RawRecord {
        opcode,
        body: &bytes[position + 9..end],
        end,
    })
}

/// Parses a record's body; attachments are checked first (`mcap` 0.26 would panic on a
/// damaged length).
fn parse(record: &RawRecord<'_>) -> Result<Record<'static>, String> {
    if record.opcode == op::ATTACHMENT && !attachment_fits(record.body) {
        return Err("invalid attachment record: too short for its header and CRC".to_string());
    }
    mcap::parse_record(record.opcode, record.body)
        .map(Record::into_owned)
        .map_err(|e| format!("invalid {}: {e}", record_name(record.opcode)))
}

/// Length (bytes) of a chunk record's body for its header: the header's fixed fields, the
/// compression name and the compressed data. A damaged length field that is longer passes
/// `mcap`'s parser (it reads only `compressed_size` bytes), and would skip the next records.
fn chunk_body_length(header: &mcap::records::ChunkHeader) -> u64 {
    40 + header.compression.len() as u64 + header.compressed_size
}

/// The chunk record at `position`, parsed and read into `state`, or why not. On success, the
/// offset after it and the log times (ns) of its first and last messages.
fn read_chunk_at(
    bytes: &[u8],
    position: usize,
    state: &mut State,
) -> Result<(usize, Option<(u64, u64)>), ChunkFailure> {
    let fail = |message: String, times: Option<(u64, u64)>| ChunkFailure {
        message,
        times,
        plausible: false,
    };
    let record = record_at(bytes, position).map_err(|m| fail(m, None))?;
    if record.opcode != op::CHUNK {
        return Err(fail(
            format!(
                "expected a chunk record, found a {}",
                record_name(record.opcode)
            ),
            None,
        ));
    }
    let Record::Chunk { header, .. } = parse(&record).map_err(|m| fail(m, None))? else {
        return Err(fail("invalid chunk record".to_string(), None));
    };
    let times = (header.message_start_time <= header.message_end_time)
        .then_some((header.message_start_time, header.message_end_time));
    if chunk_body_length(&header) != record.body.len() as u64 {
        return Err(fail(
            format!(
                "chunk record: its length ({} bytes) does not match its header ({} bytes)",
                record.body.len(),
                chunk_body_length(&header)
            ),
            times,
        ));
    }
    let read = state
        .add_chunk(&header, &bytes[position..record.end])
        .map_err(|m| ChunkFailure {
            plausible: true,
            ..fail(format!("chunk record: {m}"), times)
        })?;
    Ok((record.end, read))
}

/// Why a chunk could not be read, with the time range its header claims (outside its CRC, so
/// only a best guess) when the header parses.
struct ChunkFailure {
    message: String,
    times: Option<(u64, u64)>,
    /// The record looked like a chunk (header parsed, length consistent with it): its content
    /// is damaged, and `times` is what the chunk held.
    plausible: bool,
}

/// What the summary section says, once its CRC checked.
struct Summary {
    /// Where the summary starts (the data end record ends there).
    start: usize,
    schemas: Vec<(u16, String, String)>,
    channels: Vec<mcap::records::Channel>,
    /// In file order.
    chunks: Vec<mcap::records::ChunkIndex>,
    /// Offsets of the metadata and attachment records, in file order.
    others: Vec<u64>,
}

impl Summary {
    /// The summary of a finished file whose footer, summary CRC and every summary record are
    /// intact. `Err(None)` when the file has no footer (unfinished or truncated: the record by
    /// record reading says where it ends), `Err(Some((offset, why)))` when the footer is there
    /// but the summary is damaged.
    fn of(bytes: &[u8]) -> Result<Self, Option<(u64, String)>> {
        let footer = mcap::read::footer(bytes).map_err(|_| None)?;
        let len = bytes.len();
        // The footer record (9 + 20 bytes) and the closing magic end the file; the summary CRC
        // covers everything from the summary's start through the footer's second field.
        let footer_start = len - mcap::MAGIC.len() - 29;
        let damaged = |offset: usize, why: &str| Some((offset as u64, format!("summary: {why}")));
        let start = usize::try_from(footer.summary_start)
            .ok()
            .filter(|&s| s > mcap::MAGIC.len() && s <= footer_start)
            .ok_or_else(|| {
                damaged(
                    footer_start,
                    "the footer's summary offset is outside the file",
                )
            })?;
        let crc_end = len - mcap::MAGIC.len() - 4;
        if footer.summary_crc != 0 && crc32fast::hash(&bytes[start..crc_end]) != footer.summary_crc
        {
            return Err(damaged(start, "its CRC does not match (damaged)"));
        }
        let mut summary = Self {
            start,
            schemas: Vec::new(),
            channels: Vec::new(),
            chunks: Vec::new(),
            others: Vec::new(),
        };
        let mut position = start;
        while position < footer_start {
            let record = record_at(bytes, position).map_err(|m| damaged(position, &m))?;
            match parse(&record).map_err(|m| damaged(position, &m))? {
                Record::Schema { header, .. } => {
                    summary
                        .schemas
                        .push((header.id, header.name, header.encoding));
                }
                Record::Channel(channel) => summary.channels.push(channel),
                Record::ChunkIndex(index) => summary.chunks.push(index),
                Record::AttachmentIndex(index) => summary.others.push(index.offset),
                Record::MetadataIndex(index) => summary.others.push(index.offset),
                _ => {}
            }
            position = record.end;
        }
        if position != footer_start {
            return Err(damaged(position, "its last record runs into the footer"));
        }
        if summary.chunks.is_empty() {
            // No chunk index (or no chunks): nothing to go by; read record by record.
            return Err(None);
        }
        summary.chunks.sort_by_key(|c| c.chunk_start_offset);
        summary.others.sort_unstable();
        Ok(summary)
    }
}

/// The schemas and channels of a summary that is intact (its CRC checks) but not where the
/// footer says: bytes were inserted into or removed from the data section before it, which
/// shifts every offset the summary and footer record.
struct RelocatedSummary {
    /// Where the summary was found (the data end record ends there).
    start: usize,
    schemas: Vec<(u16, String, String)>,
    channels: Vec<mcap::records::Channel>,
}

impl RelocatedSummary {
    /// Searches backwards from the footer for a data end record (opcode, length 4, CRC: 13
    /// bytes) after which the bytes up to the footer's CRC field have the footer's summary CRC.
    /// `None` without a footer, without a summary CRC (nothing to check the candidate by), or
    /// when no candidate checks.
    fn find(bytes: &[u8]) -> Option<Self> {
        let footer = mcap::read::footer(bytes).ok()?;
        if footer.summary_crc == 0 {
            return None;
        }
        let len = bytes.len();
        let footer_start = len.checked_sub(mcap::MAGIC.len() + 29)?;
        let crc_end = len - mcap::MAGIC.len() - 4;
        let data_end = [op::DATA_END, 4, 0, 0, 0, 0, 0, 0, 0];
        let first = mcap::MAGIC.len() + 13;
        let start = (first..=footer_start).rev().find(|&start| {
            bytes[start - 13..start - 4] == data_end
                && crc32fast::hash(&bytes[start..crc_end]) == footer.summary_crc
        })?;
        let mut relocated = Self {
            start,
            schemas: Vec::new(),
            channels: Vec::new(),
        };
        let mut position = start;
        while position < footer_start {
            let record = record_at(bytes, position).ok()?;
            match parse(&record).ok()? {
                Record::Schema { header, .. } => {
                    relocated
                        .schemas
                        .push((header.id, header.name, header.encoding));
                }
                Record::Channel(channel) => relocated.channels.push(channel),
                _ => {}
            }
            position = record.end;
        }
        Some(relocated)
    }
}

/// Reads a finished file through its summary: schemas and channels first, then every indexed
/// chunk; a damaged chunk is skipped with a warning naming its offset and time range.
fn read_indexed(bytes: &[u8], summary: &Summary, state: &mut State) {
    for (id, name, encoding) in &summary.schemas {
        state.add_schema(*id, name, encoding);
    }
    for channel in &summary.channels {
        if let Err(message) = state.add_channel(channel) {
            state.data.warnings.push(ReadWarning::note(
                summary.start as u64,
                format!("summary: {message}"),
            ));
        }
    }
    for &offset in &summary.others {
        let outcome = usize::try_from(offset)
            .ok()
            .filter(|&o| o < summary.start)
            .ok_or_else(|| "an index points outside the data section".to_string())
            .and_then(|o| record_at(bytes, o))
            .and_then(|record| parse(&record));
        match outcome {
            Ok(Record::Metadata(metadata)) => {
                state.data.metadata.insert(metadata.name, metadata.metadata);
            }
            Ok(Record::Attachment { header, data, .. }) => state.add_attachment(header, data),
            Ok(other) => state.data.warnings.push(ReadWarning::note(
                offset,
                format!(
                    "the summary indexes a {} here, not a metadata or attachment record",
                    record_name(other.opcode())
                ),
            )),
            Err(message) => state.data.warnings.push(ReadWarning::note(offset, message)),
        }
    }
    for index in &summary.chunks {
        let offset = index.chunk_start_offset;
        let end = offset.saturating_add(index.chunk_length);
        let outcome = usize::try_from(offset)
            .ok()
            .filter(|_| end <= summary.start as u64)
            .ok_or(ChunkFailure {
                message: "the chunk index points outside the data section".to_string(),
                times: None,
                plausible: false,
            })
            .and_then(|o| read_chunk_at(bytes, o, state));
        match outcome {
            Ok((next, _)) if next as u64 == end => {}
            Ok(_) => state.data.warnings.push(ReadWarning::note(
                offset,
                "the chunk's length differs from its index (read it anyway)".to_string(),
            )),
            Err(failure) => state.data.warnings.push(ReadWarning {
                offset,
                end_offset: end,
                lost_from_ns: Some(index.message_start_time),
                lost_to_ns: Some(index.message_end_time),
                message: format!("{}; the chunk is skipped", failure.message),
            }),
        }
    }
    // The data end record ends where the summary starts; its CRC covers everything before it,
    // message indexes included, which the chunk index makes unnecessary.
    let data_end = summary.start.saturating_sub(13);
    match record_at(bytes, data_end).map(|r| (r.opcode, parse(&r))) {
        Ok((op::DATA_END, Ok(Record::DataEnd(end)))) => {
            check_data_crc(bytes, data_end, end.data_section_crc, state);
        }
        _ => state.data.warnings.push(ReadWarning::note(
            data_end as u64,
            "no data end record before the summary".to_string(),
        )),
    }
    state.data.complete = true;
    state.data.valid_bytes = bytes.len() as u64;
}

fn check_data_crc(bytes: &[u8], data_end: usize, recorded: u32, state: &mut State) {
    let calculated = crc32fast::hash(&bytes[..data_end]);
    if recorded != 0 && recorded != calculated {
        // Gaps (warnings that skipped bytes) are the damaged chunks and records already
        // reported; only without any is the damage outside the chunks.
        let gaps = state
            .data
            .warnings
            .iter()
            .filter(|w| w.end_offset > w.offset)
            .count();
        let cause = if gaps == 0 {
            "a record outside the chunks (message index, metadata) is damaged; the chunks \
             themselves passed their own CRCs"
                .to_string()
        } else {
            format!(
                "the damage is the {gaps} skipped stretch{} reported above, and possibly records \
                 outside the chunks (message indexes, metadata)",
                if gaps == 1 { "" } else { "es" }
            )
        };
        state.data.warnings.push(ReadWarning::note(
            data_end as u64,
            format!(
                "the data section's CRC is 0x{calculated:08x}, not the recorded \
                 0x{recorded:08x}: {cause}"
            ),
        ));
    }
}

/// A chunk read: its start and end offsets and the log times (ns) of its first and last
/// messages.
type ChunkRead = (usize, usize, Option<(u64, u64)>);

/// Where reading resumed after damage: the valid chunk found, and the time range of the
/// damaged chunks passed on the way.
struct Resumed {
    chunk: Option<ChunkRead>,
    damaged_times: Option<(u64, u64)>,
}

/// The next offset after `from` where a valid chunk record starts (its CRC set and matching,
/// its length consistent with its header), for resynchronising after damage. The chunk is read
/// into `state` on the way. Chunks passed on the way whose header and length are consistent
/// but whose content is damaged lend their time ranges to the gap.
fn resynchronise(bytes: &[u8], from: usize, state: &mut State) -> Resumed {
    let mut damaged_times: Option<(u64, u64)> = None;
    let mut position = from;
    while position < bytes.len() {
        let Some(found) = bytes[position..].iter().position(|&b| b == op::CHUNK) else {
            break;
        };
        position += found;
        // Cheap filters before any parsing: the length fits, and the header's CRC is set (a
        // CRC of 0 means unchecked, and random bytes must not pass for a chunk).
        if let Ok(record) = record_at(bytes, position)
            && record.body.len() >= 40
            && record.body[24..28] != [0, 0, 0, 0]
        {
            match read_chunk_at(bytes, position, state) {
                Ok((end, times)) => {
                    return Resumed {
                        chunk: Some((position, end, times)),
                        damaged_times,
                    };
                }
                Err(ChunkFailure {
                    times: Some((a, b)),
                    plausible: true,
                    ..
                }) => {
                    damaged_times =
                        Some(damaged_times.map_or((a, b), |(x, y)| (x.min(a), y.max(b))));
                }
                Err(_) => {}
            }
        }
        position += 1;
    }
    Resumed {
        chunk: None,
        damaged_times,
    }
}

/// Reads the data section record by record (no usable summary): header, then chunks with
/// their message indexes, the run's metadata and attachment before any message, and the data
/// end. After damage, reading resumes at the next valid chunk.
fn read_linear(bytes: &[u8], state: &mut State) {
    let len = bytes.len();
    let mut position = mcap::MAGIC.len();
    let mut first = true;
    // Warnings whose lost time range ends at the next message read.
    let mut open_gaps: Vec<usize> = Vec::new();
    loop {
        if position == len {
            state.data.warnings.push(ReadWarning {
                lost_from_ns: state.last_time,
                ..ReadWarning::note(
                    position as u64,
                    "the file ends without a data end record: the writer did not finish \
                     (killed or crashed?); everything up to here was read"
                        .to_string(),
                )
            });
            break;
        }
        let offset = position;
        let step = linear_step(bytes, position, first, state);
        first = false;
        match step {
            Ok(Linear::Next { end, times }) => {
                if let Some((from, _)) = times {
                    for &w in &open_gaps {
                        state.data.warnings[w].lost_to_ns.get_or_insert(from);
                    }
                    open_gaps.clear();
                }
                state.data.valid_bytes = end as u64;
                position = end;
            }
            Ok(Linear::Damaged { end, message }) => {
                // A damaged record that holds no messages: note it and go on.
                state
                    .data
                    .warnings
                    .push(ReadWarning::note(offset as u64, message));
                state.data.valid_bytes = end as u64;
                position = end;
            }
            Ok(Linear::DataEnd { end, crc }) => {
                check_data_crc(bytes, offset, crc, state);
                state.data.valid_bytes = end as u64;
                match mcap::read::footer(bytes) {
                    Ok(_) => {
                        state.data.complete = true;
                        state.data.valid_bytes = len as u64;
                    }
                    Err(e) => state.data.warnings.push(ReadWarning::note(
                        end as u64,
                        format!(
                            "the data section is complete but the summary or footer is missing \
                             or damaged ({e}); all messages were read"
                        ),
                    )),
                }
                break;
            }
            Err(failure) => {
                let resumed = resynchronise(bytes, offset + 1, state);
                let own = failure.times.filter(|_| failure.plausible);
                let damaged = match (own, resumed.damaged_times) {
                    (Some((a, b)), Some((x, y))) => Some((a.min(x), b.max(y))),
                    (one, other) => one.or(other),
                };
                let (lost_from, lost_to) = match damaged {
                    Some((a, b)) => (Some(a), Some(b)),
                    None => (
                        state.last_time,
                        resumed
                            .chunk
                            .and_then(|(_, _, times)| times.map(|(a, _)| a)),
                    ),
                };
                let index = state.data.warnings.len();
                state.data.warnings.push(ReadWarning {
                    offset: offset as u64,
                    end_offset: resumed.chunk.map_or(len, |(start, _, _)| start) as u64,
                    lost_from_ns: lost_from,
                    lost_to_ns: lost_to,
                    message: format!(
                        "{}; {}",
                        failure.message,
                        if resumed.chunk.is_some() {
                            "reading resumed at the next valid chunk"
                        } else {
                            "no valid chunk follows"
                        }
                    ),
                });
                match resumed.chunk {
                    Some((_, end, times)) => {
                        if lost_to.is_none() && times.is_none() {
                            open_gaps.push(index);
                        }
                        state.data.valid_bytes = end as u64;
                        position = end;
                    }
                    None => break,
                }
            }
        }
    }
}

/// One step of [`read_linear`].
enum Linear {
    /// A record read; `times` of the messages of a chunk.
    Next {
        end: usize,
        times: Option<(u64, u64)>,
    },
    /// A damaged record that holds no messages (a message index): skipped.
    Damaged { end: usize, message: String },
    /// The data end record, with its data-section CRC.
    DataEnd { end: usize, crc: u32 },
}

fn linear_step(
    bytes: &[u8],
    position: usize,
    first: bool,
    state: &mut State,
) -> Result<Linear, ChunkFailure> {
    let fail = |message: String| ChunkFailure {
        message,
        times: None,
        plausible: false,
    };
    let record = record_at(bytes, position).map_err(fail)?;
    if record.opcode == op::CHUNK {
        state.last_chunk = None;
        let (end, times) = read_chunk_at(bytes, position, state)?;
        return Ok(Linear::Next { end, times });
    }
    let end = record.end;
    let after_chunk = state.last_chunk.take();
    if record.opcode == op::MESSAGE_INDEX {
        // The chunk before it passed its CRC and was read: a damaged index loses nothing.
        let matches = match (parse(&record), &after_chunk) {
            (Ok(Record::MessageIndex(index)), Some(times)) => {
                let listed: Vec<u64> = index.records.iter().map(|e| e.log_time).collect();
                times.get(&index.channel_id) == Some(&listed)
            }
            _ => false,
        };
        state.last_chunk = after_chunk;
        return Ok(if matches {
            Linear::Next { end, times: None }
        } else {
            Linear::Damaged {
                end,
                message: "message index record: damaged or not matching the chunk before it \
                          (skipped; that chunk passed its CRC and was read)"
                    .to_string(),
            }
        });
    }
    let parsed = parse(&record).map_err(fail)?;
    if first && record.opcode != op::HEADER {
        return Err(fail(format!(
            "the first record is a {}, not a header",
            record_name(record.opcode)
        )));
    }
    match parsed {
        Record::Header(_) if first => Ok(Linear::Next { end, times: None }),
        Record::Metadata(metadata) if !state.seen_messages => {
            state.data.metadata.insert(metadata.name, metadata.metadata);
            Ok(Linear::Next { end, times: None })
        }
        Record::Attachment { header, data, .. } if !state.seen_messages => {
            state.add_attachment(header, data);
            Ok(Linear::Next { end, times: None })
        }
        Record::DataEnd(data_end) => Ok(Linear::DataEnd {
            end,
            crc: data_end.data_section_crc,
        }),
        // Anything else is damage (e.g. a flipped opcode turning a chunk into another record):
        // reading past it could silently skip data.
        other => Err(fail(format!(
            "{}: unexpected here",
            record_name(other.opcode())
        ))),
    }
}

/// Column names (after `time`) of the schemas this logger writes.
fn columns_of(schema: &str) -> &'static [&'static str] {
    match schema {
        "pathfollow.ControlStep" => CONTROL_COLUMNS,
        "pathfollow.Sample" => SAMPLE_COLUMNS,
        "foxglove.PoseInFrame" => POSE_IN_FRAME_COLUMNS,
        "foxglove.FrameTransform" => TRANSFORM_COLUMNS,
        "foxglove.SceneUpdate" => &["x", "y", "z"],
        _ => &[],
    }
}

pub(crate) const CONTROL_COLUMNS: &[&str] = &[
    "measured.position.x",
    "measured.position.y",
    "measured.position.z",
    "measured.axis.x",
    "measured.axis.y",
    "measured.axis.z",
    "truth.position.x",
    "truth.position.y",
    "truth.position.z",
    "truth.axis.x",
    "truth.axis.y",
    "truth.axis.z",
    "error.s",
    "error.d_y",
    "error.theta_de",
    "error.d_z",
    "error.theta_ie",
    "chained.x1",
    "chained.x2",
    "chained.x3",
    "chained.x4",
    "chained.x5",
    "inputs.u1",
    "inputs.u2",
    "inputs.u3",
    "omega_y",
    "omega_z",
    "desired_axis.x",
    "desired_axis.y",
    "desired_axis.z",
    "field.x",
    "field.y",
    "field.z",
    "status",
];

pub(crate) const SAMPLE_COLUMNS: &[&str] = &[
    "truth.position.x",
    "truth.position.y",
    "truth.position.z",
    "truth.axis.x",
    "truth.axis.y",
    "truth.axis.z",
    "field.x",
    "field.y",
    "field.z",
    "currents.x",
    "currents.y",
    "currents.z",
    "saturated.x",
    "saturated.y",
    "saturated.z",
];

const POSE_IN_FRAME_COLUMNS: &[&str] = &[
    "pose.position.x",
    "pose.position.y",
    "pose.position.z",
    "pose.orientation.x",
    "pose.orientation.y",
    "pose.orientation.z",
    "pose.orientation.w",
];

const TRANSFORM_COLUMNS: &[&str] = &[
    "translation.x",
    "translation.y",
    "translation.z",
    "rotation.x",
    "rotation.y",
    "rotation.z",
    "rotation.w",
];

fn pf3(v: Option<PfVector3>) -> [f64; 3] {
    v.map_or([f64::NAN; 3], |v| [v.x, v.y, v.z])
}

fn fg3(v: Option<FgVector3>) -> [f64; 3] {
    v.map_or([f64::NAN; 3], |v| [v.x, v.y, v.z])
}

fn quaternion(q: Option<FgQuaternion>) -> [f64; 4] {
    q.map_or([f64::NAN; 4], |q| [q.x, q.y, q.z, q.w])
}

fn pf_pose(pose: Option<PfPose>) -> [[f64; 3]; 2] {
    pose.map_or([[f64::NAN; 3]; 2], |p| [pf3(p.position), pf3(p.axis)])
}

fn bit(flag: bool) -> f64 {
    if flag { 1.0 } else { 0.0 }
}

/// The rows (without time) of one message of `schema`.
fn decode_rows(schema: &str, data: &[u8]) -> Result<Vec<Vec<f64>>, prost::DecodeError> {
    let row = match schema {
        "pathfollow.ControlStep" => {
            let m = PfControlStep::decode(data)?;
            let mut row = Vec::with_capacity(CONTROL_COLUMNS.len());
            for part in pf_pose(m.measured).iter().chain(&pf_pose(m.truth)) {
                row.extend_from_slice(part);
            }
            let e = m.error.map_or([f64::NAN; 5], |e| {
                [e.s, e.d_y, e.theta_de, e.d_z, e.theta_ie]
            });
            let c = m
                .chained
                .map_or([f64::NAN; 5], |c| [c.x1, c.x2, c.x3, c.x4, c.x5]);
            let u = m.inputs.map_or([f64::NAN; 3], |u| [u.u1, u.u2, u.u3]);
            row.extend_from_slice(&e);
            row.extend_from_slice(&c);
            row.extend_from_slice(&u);
            row.extend_from_slice(&[m.omega_y, m.omega_z]);
            row.extend_from_slice(&pf3(m.desired_axis));
            row.extend_from_slice(&pf3(m.field));
            row.push(f64::from(m.status));
            row
        }
        "pathfollow.Sample" => {
            let m = PfSample::decode(data)?;
            let mut row = Vec::with_capacity(SAMPLE_COLUMNS.len());
            for part in pf_pose(m.truth) {
                row.extend_from_slice(&part);
            }
            row.extend_from_slice(&pf3(m.field));
            row.extend_from_slice(&pf3(m.currents));
            row.extend_from_slice(
                &m.saturated
                    .map_or([f64::NAN; 3], |s| [bit(s.x), bit(s.y), bit(s.z)]),
            );
            row
        }
        "foxglove.PoseInFrame" => {
            let m = FgPoseInFrame::decode(data)?;
            let pose = m.pose.unwrap_or_default();
            let mut row = fg3(pose.position).to_vec();
            row.extend_from_slice(&quaternion(pose.orientation));
            row
        }
        "foxglove.FrameTransform" => {
            let m = FgFrameTransform::decode(data)?;
            let mut row = fg3(m.translation).to_vec();
            row.extend_from_slice(&quaternion(m.rotation));
            row
        }
        "foxglove.SceneUpdate" => {
            let m = FgSceneUpdate::decode(data)?;
            return Ok(m
                .entities
                .iter()
                .flat_map(|e| e.lines.iter())
                .flat_map(|l| l.points.iter())
                .map(|p| vec![p.x, p.y, p.z])
                .collect());
        }
        _ => Vec::new(),
    };
    Ok(vec![row])
}

/// The schema of an N-coil rig's channel currents (`/sample/channels`).
const CHANNEL_SAMPLE: &str = "pathfollow.ChannelSample";

/// Decodes a `pathfollow.ChannelSample` message (`/sample/channels`): the rig's currents (A),
/// one per channel, and what the allocation gave up. A message that does not decode, or holds
/// no current, more than 16 or one that is not finite, is an [`Error::Log`].
pub fn decode_channel_sample(data: &[u8]) -> Result<(Vec<f64>, crate::coils::GivenUp), Error> {
    let m = PfChannelSample::decode(data).map_err(|e| Error::Log {
        message: format!("a channel sample does not decode: {e}"),
    })?;
    let n = m.currents.len();
    if n == 0 || n > crate::coils::rig::MAX_CHANNELS {
        return Err(Error::Log {
            message: format!("a channel sample holds {n} currents, not 1 to 16"),
        });
    }
    if let Some(bad) = m.currents.iter().find(|c| !c.is_finite()) {
        return Err(Error::Log {
            message: format!("a channel sample holds a current that is not finite ({bad})"),
        });
    }
    Ok((
        m.currents,
        crate::coils::GivenUp {
            magnitude: m.given_up_magnitude,
            gradient: m.given_up_gradient,
        },
    ))
}

/// The topics this logger writes with their schemas, for callers that check a file (a run on
/// an N-coil rig adds `/sample/channels`, `pathfollow.ChannelSample`).
pub fn expected_topics() -> Vec<(&'static str, &'static str)> {
    Topic::ALL.iter().map(|t| (t.name(), t.schema())).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn column_lists_match_the_decoders() {
        // A message with every sub-message present must fill exactly the named columns.
        let control = PfControlStep {
            measured: Some(PfPose::default()),
            truth: Some(PfPose::default()),
            error: Some(PfErrorState::default()),
            chained: Some(PfChainedState::default()),
            inputs: Some(PfChainedInputs::default()),
            desired_axis: Some(PfVector3::default()),
            field: Some(PfVector3::default()),
            ..Default::default()
        };
        let rows = decode_rows("pathfollow.ControlStep", &control.encode_to_vec()).unwrap();
        assert_eq!(rows[0].len(), CONTROL_COLUMNS.len());
        let rows = decode_rows("pathfollow.Sample", &PfSample::default().encode_to_vec()).unwrap();
        assert_eq!(rows[0].len(), SAMPLE_COLUMNS.len());
    }
}
