//! Reading a trace back, for `aml replay` and `aml plot`: everything needed is in the file.
//!
//! The file is read from the start record by record (chunks decompressed as they come), so a
//! trace cut short (a killed process, a truncated copy) gives everything before the damage,
//! and says so.

use super::{Channel, Encoding, FORMAT_VERSION, proto};
use mcap::records::Record;
use serde::Deserialize;
use std::collections::{BTreeMap, HashMap};
use std::path::Path;

/// Why a trace cannot be read.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum TraceError {
    /// The file could not be read.
    #[error("cannot read {path}: {reason}")]
    Io {
        /// The file.
        path: String,
        /// What the system said.
        reason: String,
    },
    /// Not an MCAP file at all.
    #[error("{path} is not an MCAP file (it does not start with the MCAP magic bytes)")]
    NotMcap {
        /// The file.
        path: String,
    },
    /// An MCAP file, but not one `aml` wrote.
    #[error("{path} is an MCAP file but not an aml trace (it has no 'aml' metadata)")]
    NotATrace {
        /// The file.
        path: String,
    },
    /// A trace from a newer `aml`.
    #[error("{path} is a trace of format {found}, newer than this aml reads ({FORMAT_VERSION}); use a newer aml")]
    Newer {
        /// The file.
        path: String,
        /// Its format version.
        found: String,
    },
    /// Damaged before anything useful.
    #[error("{path} is damaged: {reason}")]
    Damaged {
        /// The file.
        path: String,
        /// What is wrong.
        reason: String,
    },
}

/// Joint positions at one tick.
#[derive(Clone, Debug, PartialEq)]
pub struct JointSample {
    /// Simulated time (ns).
    pub t_ns: u64,
    /// Positions in [`TraceFile::joint_names`] order.
    pub position: Vec<f64>,
    /// Velocities, likewise.
    pub velocity: Vec<f64>,
}

/// Sensor readings at one tick.
#[derive(Clone, Debug, PartialEq)]
pub struct SensorSample {
    /// Simulated time (ns).
    pub t_ns: u64,
    /// Readings in [`TraceFile::sensor_names`] order.
    pub values: Vec<f64>,
}

/// One `/program` event.
#[derive(Clone, Debug, PartialEq, Deserialize)]
pub struct ProgramStep {
    /// Simulated time (ns).
    #[serde(skip)]
    pub t_ns: u64,
    /// `statement_start`, `statement_end`, `call` or `return`.
    pub event: String,
    /// The source's name.
    pub file: String,
    /// Line (1-based).
    pub line: u32,
    /// Column (1-based).
    pub column: u32,
    /// The source text.
    pub text: String,
    /// Call depth.
    pub depth: usize,
    /// The subroutine (see `aml.ProgramEvent`).
    pub subr: String,
    /// The `COBEGIN` branch that ran it (1, 2, ...), or 0 outside one.
    #[serde(default)]
    pub branch: u32,
    /// For an `error` event: its kind.
    #[serde(default)]
    pub kind: Option<String>,
    /// For an `error` event: what went wrong.
    #[serde(default)]
    pub message: Option<String>,
    /// For an `error` event: the calls it unwound, innermost first.
    #[serde(default)]
    pub stack: Vec<StackFrame>,
}

/// One call an error unwound (an `error` event's `stack`).
#[derive(Clone, Debug, PartialEq, Deserialize)]
pub struct StackFrame {
    /// The subroutine.
    pub subr: String,
    /// The source's name.
    pub file: String,
    /// Line (1-based).
    pub line: u32,
    /// Column (1-based).
    pub column: u32,
}

/// One `/motion` event.
#[derive(Clone, Debug, PartialEq, Deserialize)]
pub struct Motion {
    /// Simulated time (ns).
    #[serde(skip)]
    pub t_ns: u64,
    /// `start`, `end` or `refused`.
    pub event: String,
    /// The move's number (0 for a refused one).
    #[serde(rename = "move")]
    pub number: u32,
    /// The joints moved.
    pub joints: Vec<String>,
    /// Targets (start), or the goals as given (refused).
    #[serde(default)]
    pub goals: Vec<f64>,
    /// Why it ended (end, refused).
    #[serde(default)]
    pub reason: Option<String>,
    /// What was said (collision, refusal).
    #[serde(default)]
    pub message: Option<String>,
    /// Its length (end).
    #[serde(default)]
    pub duration_s: Option<f64>,
}

/// One `/monitor` event.
#[derive(Clone, Debug, PartialEq, Deserialize)]
pub struct MonitorTrip {
    /// Simulated time (ns).
    #[serde(skip)]
    pub t_ns: u64,
    /// The move it guarded.
    #[serde(rename = "move")]
    pub number: u32,
    /// Its position among the move's monitors (1-based).
    pub monitor: usize,
    /// The sensor that tripped it.
    pub sensor: String,
    /// Its reading.
    pub value: f64,
    /// `inside` or `outside`.
    pub test: String,
    /// Lower limit.
    pub low: f64,
    /// Upper limit.
    pub high: f64,
    /// Every joint's position at the trip.
    pub positions: Vec<f64>,
}

/// One `/log` line.
#[derive(Clone, Debug, PartialEq)]
pub struct LogLine {
    /// Simulated time (ns).
    pub t_ns: u64,
    /// Foxglove level: 2 INFO, 3 WARNING, 4 ERROR.
    pub level: u8,
    /// The text.
    pub message: String,
    /// The statement's file.
    pub file: String,
    /// The statement's line.
    pub line: u32,
}

/// A message of a trace as the file holds it.
#[derive(Clone, Debug, PartialEq)]
pub struct RawMessage {
    /// Its channel.
    pub channel: Channel,
    /// Its log time (simulated ns).
    pub ns: u64,
    /// Its bytes, in the trace's [`TraceFile::encoding`].
    pub data: Vec<u8>,
}

/// A trace read into memory.
#[derive(Clone, Debug, Default)]
pub struct TraceFile {
    /// The `aml` metadata (format, version, seed, command line, ...).
    pub metadata: BTreeMap<String, String>,
    /// How its messages are encoded (`/robot_description` is JSON in either).
    pub encoding: Encoding,
    /// Attachments by name: `program/NAME`, `robot.urdf`, `robot.toml`, `world.toml`.
    pub attachments: BTreeMap<String, Vec<u8>>,
    /// Why the file stops early, when it does (a killed run, a truncated copy).
    pub cut_short: Option<String>,
    /// How many messages each topic has.
    pub counts: BTreeMap<String, u64>,
    /// AML joint names, in AML order.
    pub joint_names: Vec<String>,
    /// Each joint's unit.
    pub joint_units: Vec<String>,
    /// Sensor names, in the robot's order.
    pub sensor_names: Vec<String>,
    /// `/joints`, in time order.
    pub joints: Vec<JointSample>,
    /// `/sensors`, in time order.
    pub sensors: Vec<SensorSample>,
    /// `/program`, in time order.
    pub program: Vec<ProgramStep>,
    /// `/motion`, in time order.
    pub motions: Vec<Motion>,
    /// `/monitor`, in time order.
    pub trips: Vec<MonitorTrip>,
    /// `/log`, in time order.
    pub log: Vec<LogLine>,
    /// The last message's time (ns).
    pub end_ns: u64,
}

#[derive(Deserialize, prost::Message)]
struct JointJson {
    #[prost(string, repeated, tag = "1")]
    names: Vec<String>,
    #[prost(string, repeated, tag = "2")]
    units: Vec<String>,
    #[prost(double, repeated, tag = "3")]
    position: Vec<f64>,
    #[prost(double, repeated, tag = "4")]
    velocity: Vec<f64>,
}

#[derive(Deserialize)]
struct SensorsJson {
    /// A reading JSON cannot hold (not finite) is null there.
    values: BTreeMap<String, Option<f64>>,
}

#[derive(prost::Message)]
struct SensorsProto {
    #[prost(btree_map = "string, double", tag = "1")]
    values: BTreeMap<String, f64>,
}

#[derive(Deserialize)]
struct LogJson {
    level: u8,
    message: String,
    file: String,
    line: u32,
}

/// The largest record a trace is read with (bytes): far above what `aml` writes (a chunk
/// is about 1 MiB, the scene with meshes a few), far below what a damaged length could claim.
const MAX_RECORD_BYTES: usize = 256 << 20;

/// The little-endian number of `N` bytes at `at`, if the bytes reach that far.
fn le<const N: usize>(bytes: &[u8], at: usize) -> Option<u64> {
    let field: [u8; N] = bytes.get(at..at.checked_add(N)?)?.try_into().ok()?;
    Some(field.iter().rev().fold(0u64, |n, &b| n << 8 | u64::from(b)))
}

/// A length field (a u64 at `at`, or a u32 with `N` = 4) as a size in memory.
fn le_len<const N: usize>(bytes: &[u8], at: usize) -> Option<usize> {
    usize::try_from(le::<N>(bytes, at)?).ok()
}

/// Where the first chunk that cannot be read safely starts, and what is wrong with it: a scan
/// of the top-level records' headers that decompresses nothing. A chunk that claims more than
/// [`MAX_RECORD_BYTES`] uncompressed is damage (or a zstd bomb: `aml` writes chunks of about
/// 1 MiB, and decompressing one that claimed a gigabyte took 12.5 s before finding out). An
/// uncompressed chunk whose records run past its end made the mcap crate's reader subtract
/// past zero (a panic in a debug build; found by `scripts/fuzz`, kept in
/// `crates/aml-fuzz/found/trace_file/`). Where the file ends first, the scan stops: the
/// reader says the file was cut short there.
fn bad_chunk(bytes: &[u8]) -> Option<(usize, String)> {
    const CHUNK: u8 = 0x06;
    let mut at = mcap::MAGIC.len();
    // `at` may be anywhere a damaged length sends it, up to the largest usize.
    while bytes.len().saturating_sub(at) >= 9 {
        let opcode = bytes[at];
        let end = at.checked_add(9)?.checked_add(le_len::<8>(bytes, at + 1)?)?;
        if opcode == CHUNK {
            // Start time, end time, then the uncompressed size.
            let claimed = le::<8>(bytes, at + 9 + 16)?;
            if claimed > MAX_RECORD_BYTES as u64 {
                return Some((
                    at,
                    format!("a chunk claims {claimed} bytes uncompressed, more than any aml chunk holds"),
                ));
            }
            // Then the checksum (4), the compression's name, the records' length, the records.
            let name_len = le_len::<4>(bytes, at + 9 + 28)?;
            let name_at = at + 9 + 32;
            let records_at = name_at + name_len + 8;
            let records_end = records_at.checked_add(le_len::<8>(bytes, name_at + name_len)?)?;
            if records_end > end {
                return Some((at, "a chunk's records run past its end".to_string()));
            }
            let mut record = records_at;
            while name_len == 0 && record < records_end {
                let room = records_end - record;
                let len = if room < 9 { usize::MAX } else { le_len::<8>(bytes, record + 1)? };
                if len > room.saturating_sub(9) {
                    return Some((at, "a record in a chunk runs past the chunk's end".to_string()));
                }
                record += 9 + len;
            }
        }
        at = end;
    }
    None
}

/// Whether an attachment record's body holds the parts its header claims (two times, a name,
/// a media type, the data's length, the data, a checksum). The mcap crate's parser sliced
/// past the end of a body shorter than its header and checksum (a panic; found by
/// `scripts/fuzz`, kept in `crates/aml-fuzz/found/trace_file/`).
fn attachment_fits(body: &[u8]) -> bool {
    let fits = || -> Option<bool> {
        let media_at = 20 + le_len::<4>(body, 16)?;
        let data_len_at = media_at + 4 + le_len::<4>(body, media_at)?;
        let end = (data_len_at + 8).checked_add(le_len::<8>(body, data_len_at)?)?.checked_add(4)?;
        Some(end <= body.len())
    };
    fits().unwrap_or(false)
}

impl TraceFile {
    /// Reads a trace file.
    pub fn open(path: &Path) -> Result<TraceFile, TraceError> {
        let bytes = crate::files::read_bytes(path, crate::files::FileKind::Trace)
            .map_err(|reason| TraceError::Io { path: path.display().to_string(), reason })?;
        TraceFile::from_bytes(&bytes, &path.display().to_string())
    }

    /// Reads a trace from its bytes (`name` is for messages).
    pub fn from_bytes(bytes: &[u8], name: &str) -> Result<TraceFile, TraceError> {
        TraceFile::read(bytes, name, None)
    }

    /// Reads a trace file and also every message of one of our channels as it is, in the
    /// file's order (for serving the trace again: `aml replay --live`).
    pub fn open_with_messages(path: &Path) -> Result<(TraceFile, Vec<RawMessage>), TraceError> {
        let bytes = crate::files::read_bytes(path, crate::files::FileKind::Trace)
            .map_err(|reason| TraceError::Io { path: path.display().to_string(), reason })?;
        let mut messages = Vec::new();
        let trace = TraceFile::read(&bytes, &path.display().to_string(), Some(&mut messages))?;
        Ok((trace, messages))
    }

    fn read(bytes: &[u8], name: &str, mut raw: Option<&mut Vec<RawMessage>>) -> Result<TraceFile, TraceError> {
        if !bytes.starts_with(mcap::MAGIC) {
            return Err(TraceError::NotMcap { path: name.to_string() });
        }
        let damaged = |reason: String| TraceError::Damaged { path: name.to_string(), reason };
        // Read up to a chunk that cannot be read safely, and no further.
        let bad = bad_chunk(bytes);
        let bytes = bad.as_ref().map_or(bytes, |(at, _)| &bytes[..*at]);
        // Read with a bound on any one record, and chunk checksums checked: a damaged length
        // must not make the reader allocate what the file does not have.
        let options = mcap::sans_io::linear_reader::LinearReaderOptions::default()
            .with_record_length_limit(MAX_RECORD_BYTES)
            .with_validate_chunk_crcs(true);
        let mut reader = mcap::sans_io::linear_reader::LinearReader::new_with_options(options);
        let mut trace = TraceFile::default();
        // Each channel's topic and whether its messages are protobuf.
        let mut topics: HashMap<u16, (String, bool)> = HashMap::new();
        let mut finished = false;
        let mut seen_aml = false;
        let mut offset = 0;
        while let Some(event) = reader.next_event() {
            let record = match event {
                Ok(mcap::sans_io::linear_reader::LinearReadEvent::ReadRequest(need)) => {
                    let n = need.min(bytes.len() - offset);
                    reader.insert(n).copy_from_slice(&bytes[offset..offset + n]);
                    reader.notify_read(n);
                    offset += n;
                    continue;
                }
                Ok(mcap::sans_io::linear_reader::LinearReadEvent::Record { data, opcode }) => {
                    if opcode == mcap::records::op::ATTACHMENT && !attachment_fits(data) {
                        Err(mcap::McapError::UnexpectedEoc)
                    } else {
                        mcap::parse_record(opcode, data)
                    }
                }
                Err(e) => Err(e),
            };
            let record = match record {
                Ok(record) => record,
                Err(e) => {
                    trace.cut_short = Some(if offset >= bytes.len() {
                        format!("the file ends in the middle of a record ({e}): the run was cut short")
                    } else {
                        format!("the file is damaged after {offset} bytes ({e}); what comes before is shown")
                    });
                    break;
                }
            };
            match record {
                Record::Channel(channel) => {
                    topics.insert(channel.id, (channel.topic, channel.message_encoding == "protobuf"));
                }
                Record::Metadata(metadata) if metadata.name == "aml" => {
                    let Some(version) = metadata.metadata.get("trace_format").cloned() else {
                        return Err(damaged("its aml metadata has no trace_format".to_string()));
                    };
                    match version.parse::<u32>() {
                        Err(_) => {
                            return Err(damaged(format!("its trace_format '{version}' is not a version number")));
                        }
                        Ok(v) if v > FORMAT_VERSION => {
                            return Err(TraceError::Newer { path: name.to_string(), found: version });
                        }
                        Ok(_) => {}
                    }
                    trace.encoding = match metadata.metadata.get("message_encoding") {
                        // Format 1 had JSON only.
                        None => Encoding::Json,
                        Some(name) => Encoding::from_name(name)
                            .ok_or_else(|| damaged(format!("its message encoding '{name}' is not one aml writes")))?,
                    };
                    trace.metadata = metadata.metadata;
                    seen_aml = true;
                }
                Record::Attachment { header, data, .. } => {
                    trace.attachments.insert(header.name, data.into_owned());
                }
                Record::Message { header, data } => {
                    let Some((topic, protobuf)) = topics.get(&header.channel_id) else {
                        return Err(damaged(format!(
                            "a message on channel {} that was never declared",
                            header.channel_id
                        )));
                    };
                    trace.end_ns = trace.end_ns.max(header.log_time);
                    if let (Some(raw), Some(channel)) = (raw.as_deref_mut(), Channel::from_topic(topic)) {
                        raw.push(RawMessage { channel, ns: header.log_time, data: data.to_vec() });
                    }
                    *trace.counts.entry(topic.clone()).or_insert(0) += 1;
                    trace
                        .take(topic, *protobuf, header.log_time, &data)
                        .map_err(|reason| damaged(format!("a {topic} message: {reason}")))?;
                }
                Record::Footer(_) => finished = true,
                _ => {}
            }
        }
        if let Some((at, why)) = bad {
            trace.cut_short = Some(format!("the file is damaged after {at} bytes ({why}); what comes before is shown"));
        }
        if !seen_aml {
            // Damaged before its metadata: say so, not that it is some other MCAP file.
            if let Some(why) = trace.cut_short {
                return Err(damaged(format!("{why}, before its aml metadata")));
            }
            return Err(TraceError::NotATrace { path: name.to_string() });
        }
        if !finished && trace.cut_short.is_none() {
            trace.cut_short = Some("the file ends before its summary: the run was cut short".to_string());
        }
        Ok(trace)
    }

    /// Reads one message of `topic` (`protobuf` or JSON).
    fn take(&mut self, topic: &str, protobuf: bool, t_ns: u64, data: &[u8]) -> Result<(), String> {
        let Some(channel) = Channel::from_topic(topic) else { return Ok(()) };
        // A message in its JSON shape, from either encoding.
        fn shaped<T: serde::de::DeserializeOwned>(channel: Channel, protobuf: bool, data: &[u8]) -> Result<T, String> {
            if protobuf {
                serde_json::from_value(proto::to_json(channel.schema(), data)?).map_err(|e| e.to_string())
            } else {
                serde_json::from_slice(data).map_err(|e| e.to_string())
            }
        }
        match channel {
            Channel::Joints => {
                let message: JointJson = if protobuf {
                    prost::Message::decode(data).map_err(|e| e.to_string())?
                } else {
                    serde_json::from_slice(data).map_err(|e| e.to_string())?
                };
                if self.joint_names.is_empty() {
                    self.joint_names = message.names;
                    self.joint_units = message.units;
                }
                self.joints.push(JointSample { t_ns, position: message.position, velocity: message.velocity });
            }
            Channel::Sensors => {
                let values: BTreeMap<String, f64> = if protobuf {
                    let message: SensorsProto = prost::Message::decode(data).map_err(|e| e.to_string())?;
                    message.values
                } else {
                    let message: SensorsJson = serde_json::from_slice(data).map_err(|e| e.to_string())?;
                    message.values.into_iter().map(|(name, value)| (name, value.unwrap_or(f64::NAN))).collect()
                };
                if self.sensor_names.is_empty() {
                    self.sensor_names = self.sensor_order(&values);
                }
                let values = self.sensor_names.iter().map(|n| values.get(n).copied().unwrap_or(f64::NAN)).collect();
                self.sensors.push(SensorSample { t_ns, values });
            }
            Channel::Program => {
                let mut step: ProgramStep = shaped(channel, protobuf, data)?;
                step.t_ns = t_ns;
                self.program.push(step);
            }
            Channel::Motion => {
                let mut motion: Motion = shaped(channel, protobuf, data)?;
                motion.t_ns = t_ns;
                self.motions.push(motion);
            }
            Channel::Monitor => {
                let mut trip: MonitorTrip = shaped(channel, protobuf, data)?;
                trip.t_ns = t_ns;
                self.trips.push(trip);
            }
            Channel::Log => {
                let line: LogJson = shaped(channel, protobuf, data)?;
                self.log.push(LogLine {
                    t_ns,
                    level: line.level,
                    message: line.message,
                    file: line.file,
                    line: line.line,
                });
            }
            // Read whole by replay through the attachments and metadata, or not needed.
            Channel::Tf | Channel::TfStatic | Channel::RobotDescription | Channel::Scene => {}
        }
        Ok(())
    }

    /// The sensors' names in the robot's order (the metadata's `sensor_names`), those the
    /// metadata does not list after them in alphabetical order.
    fn sensor_order(&self, values: &BTreeMap<String, f64>) -> Vec<String> {
        let listed = self.metadata.get("sensor_names").map(String::as_str).unwrap_or("");
        let mut names: Vec<String> = listed.lines().filter(|n| values.contains_key(*n)).map(str::to_string).collect();
        for name in values.keys() {
            if !names.contains(name) {
                names.push(name.clone());
            }
        }
        names
    }

    /// The program's source files as recorded: (name, text).
    pub fn sources(&self) -> Vec<(String, String)> {
        self.attachments
            .iter()
            .filter_map(|(name, data)| {
                Some((name.strip_prefix("program/")?.to_string(), String::from_utf8_lossy(data).into_owned()))
            })
            .collect()
    }

    /// The index of the last sample at or before `t_ns` (the first if none is).
    pub fn sample_at<T>(samples: &[T], t_ns: u64, time: impl Fn(&T) -> u64) -> Option<usize> {
        if samples.is_empty() {
            return None;
        }
        let after = samples.partition_point(|s| time(s) <= t_ns);
        Some(after.saturating_sub(1))
    }
}
