//! The trace's MCAP file, written by the mcap crate in segments so that a run of any length
//! keeps a bounded index in memory.
//!
//! A trace finishes a chunk every [`FLUSH_EVERY_NS`](super::FLUSH_EVERY_NS) of simulated time
//! (so a killed run loses little), 72,000 chunks an hour. The mcap crate's writer keeps an
//! index entry of about 150 bytes for every chunk until it writes the summary, so one writer
//! for the whole run would grow by 11 MB an hour. Here a writer writes one segment of
//! [`SEGMENT_FLUSHES`] chunks and is then finished: the file does not get its summary (the
//! sink drops what the writer writes then), the trace takes its chunk indexes and writes them
//! to an unnamed temporary file, and a new writer goes on where it stopped (its start, the
//! magic and header, dropped too; its first chunk repeats the schemas and channels, which MCAP
//! allows, a few kilobytes a minute). At the end the trace writes the summary itself: the
//! schemas, channels, statistics, the chunk indexes copied back from the temporary file, the
//! attachment and metadata indexes, the summary offsets and the footer, each record serialised
//! by the mcap crate's own record types.

use super::{Channel, Encoding, Schema};
use binrw::BinWrite;
use mcap::records::{self, MessageHeader, op};
use std::collections::BTreeMap;
use std::fs::File;
use std::io::{self, BufWriter, Cursor, Seek, SeekFrom, Write};
use std::path::Path;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

/// Chunks per segment: at one chunk every 50 ms, 51 s of the run, an index of about 150 kB.
const SEGMENT_FLUSHES: u32 = 1024;

/// The id the file gave each channel.
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
pub(super) struct ChannelIds([u16; Channel::ALL.len()]);

impl ChannelIds {
    pub(super) fn id(self, channel: Channel) -> u16 {
        self.0[channel.index()]
    }
}

/// Where the segments' writers write: the file, with the position they take offsets from,
/// and a switch that drops what a segment writes that the file must not hold (shared with
/// the [`McapFile`], which turns it while the writer holds the sink; one thread uses both,
/// the atomic only lets the file be made on another).
struct Sink {
    out: BufWriter<File>,
    at: u64,
    mute: Arc<AtomicBool>,
}

impl Write for Sink {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        if self.mute.load(Ordering::Relaxed) {
            return Ok(buf.len());
        }
        let written = self.out.write(buf)?;
        self.at += written as u64;
        Ok(written)
    }

    fn flush(&mut self) -> io::Result<()> {
        if self.mute.load(Ordering::Relaxed) { Ok(()) } else { self.out.flush() }
    }
}

impl Seek for Sink {
    /// Only the position: a trace is written front to back (the writers do not seek back).
    fn seek(&mut self, pos: SeekFrom) -> io::Result<u64> {
        match pos {
            SeekFrom::Current(0) => Ok(self.at),
            _ => Err(io::Error::new(io::ErrorKind::Unsupported, "a trace is written front to back")),
        }
    }
}

/// A trace's MCAP file being written.
pub(super) struct McapFile {
    /// This segment's writer (`None` only while one segment hands over to the next).
    writer: Option<mcap::Writer<Sink>>,
    mute: Arc<AtomicBool>,
    options: mcap::WriteOptions,
    ids: Ids,
    encoding: Encoding,
    /// Chunks finished in this segment.
    flushes: u32,
    /// The chunk index records of the segments before, serialised, in an unnamed file.
    chunk_indexes: BufWriter<File>,
    attachment_indexes: Vec<records::AttachmentIndex>,
    metadata_indexes: Vec<records::MetadataIndex>,
    /// The segments' statistics added up.
    stats: records::Statistics,
}

/// Creates the file, locked against a second run writing the same path.
fn open(path: &Path) -> Result<File, String> {
    // Opened without truncating, then locked: a second run asked to write the same path while
    // the first still does is refused, instead of both writing one file (and corrupting it).
    let file =
        std::fs::OpenOptions::new().write(true).create(true).truncate(false).open(path).map_err(|e| e.to_string())?;
    match file.try_lock() {
        Ok(()) => {}
        Err(std::fs::TryLockError::WouldBlock) => {
            return Err("another run is writing a trace to it now; give this one another path".to_string());
        }
        Err(std::fs::TryLockError::Error(e)) => return Err(e.to_string()),
    }
    file.set_len(0).map_err(|e| e.to_string())?;
    Ok(file)
}

/// The ids the file gave each schema and each channel.
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
struct Ids {
    schemas: [u16; Schema::ALL.len()],
    channels: ChannelIds,
}

/// Adds every schema and channel, in the order of [`Schema::ALL`] and [`Channel::ALL`].
fn register(writer: &mut mcap::Writer<Sink>, encoding: Encoding) -> mcap::McapResult<Ids> {
    let mut schema_ids = [0u16; Schema::ALL.len()];
    for schema in Schema::ALL {
        schema_ids[schema.index()] =
            writer.add_schema(schema.name(), schema.encoding(encoding), &schema.data(encoding))?;
    }
    let mut ids = [0u16; Channel::ALL.len()];
    for channel in Channel::ALL {
        let schema = schema_ids[channel.schema().index()];
        ids[channel.index()] =
            writer.add_channel(schema, channel.topic(), channel.message_encoding(encoding), &BTreeMap::new())?;
    }
    Ok(Ids { schemas: schema_ids, channels: ChannelIds(ids) })
}

/// Writes one record: its opcode, its length and the body the mcap crate serialises.
fn put_record<T>(out: &mut impl Write, opcode: u8, body: &T) -> io::Result<()>
where
    T: for<'a> BinWrite<Args<'a> = ()>,
{
    let mut bytes = Vec::new();
    body.write_le(&mut Cursor::new(&mut bytes)).map_err(io::Error::other)?;
    out.write_all(&[opcode])?;
    out.write_all(&(bytes.len() as u64).to_le_bytes())?;
    out.write_all(&bytes)
}

/// The summary section being written: the file, where it is, and the section's checksum.
struct Summary<'a> {
    sink: &'a mut Sink,
    crc: crc32fast::Hasher,
    offsets: Vec<records::SummaryOffset>,
    group_start: u64,
}

impl Write for Summary<'_> {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        let written = self.sink.write(buf)?;
        self.crc.update(&buf[..written]);
        Ok(written)
    }

    fn flush(&mut self) -> io::Result<()> {
        self.sink.flush()
    }
}

impl Summary<'_> {
    /// Ends a group of records of one opcode (none written: no group).
    fn end_group(&mut self, opcode: u8) {
        if self.sink.at > self.group_start {
            self.offsets.push(records::SummaryOffset {
                group_opcode: opcode,
                group_start: self.group_start,
                group_length: self.sink.at - self.group_start,
            });
        }
        self.group_start = self.sink.at;
    }
}

impl McapFile {
    /// Creates the file at `path` and registers the trace's schemas and channels, for
    /// messages of `encoding`.
    pub(super) fn create(path: &Path, library: String, encoding: Encoding) -> Result<McapFile, String> {
        let file = open(path)?;
        let chunk_indexes = path
            .parent()
            .filter(|dir| !dir.as_os_str().is_empty())
            .map_or_else(tempfile::tempfile, tempfile::tempfile_in)
            .or_else(|_| tempfile::tempfile())
            .map_err(|e| format!("cannot make a temporary file for the trace's index: {e}"))?;
        let options = mcap::WriteOptions::new()
            .compression(Some(mcap::Compression::Zstd))
            .compression_level(1)
            .compression_threads(0)
            // Each chunk is written whole when it is finished: no seeking back to patch its
            // length, and a killed run never leaves a chunk with a placeholder length.
            .disable_seeking(true)
            // Chunks are indexed by their time range in the summary; a message index per chunk
            // would add little for seeking and cost a quarter of the file.
            .emit_message_indexes(false)
            .chunk_size(Some(1 << 20))
            // A segment's writer writes its summary into the muted sink (the crate keeps the
            // attachment and metadata indexes only for it); its checksums are not worked out.
            .emit_summary_offsets(false)
            .calculate_data_section_crc(false)
            .calculate_summary_section_crc(false)
            .profile("")
            .library(library);
        let mute = Arc::new(AtomicBool::new(false));
        let sink = Sink { out: BufWriter::new(file), at: 0, mute: Arc::clone(&mute) };
        let mut writer = options.clone().create(sink).map_err(|e| e.to_string())?;
        let ids = register(&mut writer, encoding).map_err(|e| e.to_string())?;
        Ok(McapFile {
            writer: Some(writer),
            mute,
            options,
            ids,
            encoding,
            flushes: 0,
            chunk_indexes: BufWriter::new(chunk_indexes),
            attachment_indexes: Vec::new(),
            metadata_indexes: Vec::new(),
            stats: records::Statistics::default(),
        })
    }

    /// The ids of the trace's channels.
    pub(super) fn channels(&self) -> ChannelIds {
        self.ids.channels
    }

    fn writer(&mut self) -> Result<&mut mcap::Writer<Sink>, String> {
        self.writer.as_mut().ok_or_else(|| "the trace's writer failed earlier".to_string())
    }

    /// Writes a message on a channel of [`McapFile::channels`].
    pub(super) fn write(&mut self, header: &MessageHeader, data: &[u8]) -> Result<(), String> {
        self.writer()?.write_to_known_channel(header, data).map_err(|e| e.to_string())
    }

    /// Writes an attachment.
    pub(super) fn attach(&mut self, attachment: &mcap::Attachment<'_>) -> Result<(), String> {
        self.writer()?.attach(attachment).map_err(|e| e.to_string())
    }

    /// Writes a metadata record.
    pub(super) fn write_metadata(&mut self, metadata: &records::Metadata) -> Result<(), String> {
        self.writer()?.write_metadata(metadata).map_err(|e| e.to_string())
    }

    /// Finishes the chunk and hands what was written to the system, so that a process killed
    /// from now on leaves it readable. Every [`SEGMENT_FLUSHES`] chunks, starts a segment.
    pub(super) fn flush(&mut self) -> Result<(), String> {
        self.writer()?.flush().map_err(|e| e.to_string())?;
        self.flushes += 1;
        if self.flushes >= SEGMENT_FLUSHES {
            self.flushes = 0;
            let sink = self.end_segment()?;
            self.mute.store(true, Ordering::Relaxed);
            let writer = self.options.clone().create(sink);
            self.mute.store(false, Ordering::Relaxed);
            let mut writer = writer.map_err(|e| e.to_string())?;
            if register(&mut writer, self.encoding).map_err(|e| e.to_string())? != self.ids {
                return Err("a segment of the trace numbered its channels differently".to_string());
            }
            self.writer = Some(writer);
        }
        Ok(())
    }

    /// Ends the segment: its last chunk written, its summary dropped, its indexes and
    /// statistics taken. Returns the sink for the next segment or the summary.
    fn end_segment(&mut self) -> Result<Sink, String> {
        let mut writer = self.writer.take().ok_or_else(|| "the trace's writer failed earlier".to_string())?;
        writer.flush().map_err(|e| e.to_string())?;
        self.mute.store(true, Ordering::Relaxed);
        let summary = writer.finish();
        let sink = writer.into_inner();
        self.mute.store(false, Ordering::Relaxed);
        let summary = summary.map_err(|e| e.to_string())?;
        for index in &summary.chunk_indexes {
            put_record(&mut self.chunk_indexes, op::CHUNK_INDEX, index).map_err(|e| e.to_string())?;
        }
        self.attachment_indexes.extend(summary.attachment_indexes);
        self.metadata_indexes.extend(summary.metadata_indexes);
        if let Some(segment) = summary.stats {
            let stats = &mut self.stats;
            if segment.message_count > 0 {
                if stats.message_count == 0 {
                    stats.message_start_time = segment.message_start_time;
                }
                stats.message_start_time = stats.message_start_time.min(segment.message_start_time);
                stats.message_end_time = stats.message_end_time.max(segment.message_end_time);
            }
            stats.message_count += segment.message_count;
            stats.schema_count = segment.schema_count;
            stats.channel_count = segment.channel_count;
            stats.attachment_count += segment.attachment_count;
            stats.metadata_count += segment.metadata_count;
            stats.chunk_count += segment.chunk_count;
            for (channel, count) in segment.channel_message_counts {
                *stats.channel_message_counts.entry(channel).or_insert(0) += count;
            }
        }
        Ok(sink)
    }

    /// Ends the data section and writes the summary (see the module's comment) and the footer.
    pub(super) fn finish(mut self) -> Result<(), String> {
        let mut sink = self.end_segment()?;
        let io = |e: io::Error| e.to_string();
        put_record(&mut sink, op::DATA_END, &records::DataEnd { data_section_crc: 0 }).map_err(io)?;
        let summary_start = sink.at;
        let mut summary =
            Summary { sink: &mut sink, crc: crc32fast::Hasher::new(), offsets: Vec::new(), group_start: summary_start };
        for schema in Schema::ALL {
            let id = self.ids.schemas[schema.index()];
            let header = records::SchemaHeader {
                id,
                name: schema.name().to_string(),
                encoding: schema.encoding(self.encoding).to_string(),
            };
            let mut bytes = Vec::new();
            header.write_le(&mut Cursor::new(&mut bytes)).map_err(|e| e.to_string())?;
            let data = schema.data(self.encoding);
            let data = data.as_ref();
            summary.write_all(&[op::SCHEMA]).map_err(io)?;
            summary.write_all(&((bytes.len() + 4 + data.len()) as u64).to_le_bytes()).map_err(io)?;
            summary.write_all(&bytes).map_err(io)?;
            summary.write_all(&(data.len() as u32).to_le_bytes()).map_err(io)?;
            summary.write_all(data).map_err(io)?;
        }
        summary.end_group(op::SCHEMA);
        for channel in Channel::ALL {
            let record = records::Channel {
                id: self.ids.channels.id(channel),
                schema_id: self.ids.schemas[channel.schema().index()],
                topic: channel.topic().to_string(),
                message_encoding: channel.message_encoding(self.encoding).to_string(),
                metadata: BTreeMap::new(),
            };
            put_record(&mut summary, op::CHANNEL, &record).map_err(io)?;
        }
        summary.end_group(op::CHANNEL);
        put_record(&mut summary, op::STATISTICS, &self.stats).map_err(io)?;
        summary.end_group(op::STATISTICS);
        let mut chunk_indexes = self.chunk_indexes.into_inner().map_err(|e| e.error().to_string())?;
        chunk_indexes.seek(SeekFrom::Start(0)).map_err(io)?;
        io::copy(&mut chunk_indexes, &mut summary).map_err(io)?;
        summary.end_group(op::CHUNK_INDEX);
        for index in &self.attachment_indexes {
            put_record(&mut summary, op::ATTACHMENT_INDEX, index).map_err(io)?;
        }
        summary.end_group(op::ATTACHMENT_INDEX);
        for index in &self.metadata_indexes {
            put_record(&mut summary, op::METADATA_INDEX, index).map_err(io)?;
        }
        summary.end_group(op::METADATA_INDEX);
        let summary_offset_start = summary.sink.at;
        for offset in std::mem::take(&mut summary.offsets) {
            put_record(&mut summary, op::SUMMARY_OFFSET, &offset).map_err(io)?;
        }
        // The footer's checksum covers the summary section and the footer up to itself.
        summary.write_all(&[op::FOOTER]).map_err(io)?;
        summary.write_all(&20u64.to_le_bytes()).map_err(io)?;
        summary.write_all(&summary_start.to_le_bytes()).map_err(io)?;
        summary.write_all(&summary_offset_start.to_le_bytes()).map_err(io)?;
        let crc = summary.crc.clone().finalize();
        sink.write_all(&crc.to_le_bytes()).map_err(io)?;
        sink.write_all(mcap::MAGIC).map_err(io)?;
        sink.flush().map_err(io)
    }
}

#[cfg(test)]
mod tests {
    use super::{Channel, McapFile, SEGMENT_FLUSHES};
    use mcap::records::MessageHeader;

    /// A file of three segments (and a bit) reads back whole, through its summary and
    /// linearly, in the mcap crate's reader: every chunk indexed where it is, every message
    /// counted, the attachments and metadata of the first segment found.
    #[test]
    fn a_file_of_many_segments_has_one_true_summary() {
        let dir = tempfile::tempdir().unwrap_or_else(|e| panic!("{e}"));
        let path = dir.path().join("segments.mcap");
        let mut file =
            McapFile::create(&path, "test".to_string(), super::Encoding::Json).unwrap_or_else(|e| panic!("{e}"));
        let joints = file.channels().id(Channel::Joints);
        let log = file.channels().id(Channel::Log);
        let attachment = mcap::Attachment {
            log_time: 0,
            create_time: 0,
            name: "program/a.aml".to_string(),
            media_type: "text/x-aml".to_string(),
            data: std::borrow::Cow::Borrowed(b"DISPLAY(1);"),
        };
        file.attach(&attachment).unwrap_or_else(|e| panic!("{e}"));
        let metadata = mcap::records::Metadata { name: "aml".to_string(), metadata: Default::default() };
        file.write_metadata(&metadata).unwrap_or_else(|e| panic!("{e}"));
        let flushes = 3 * SEGMENT_FLUSHES as u64 + 17;
        let mut sequence = 0;
        for flush in 0..flushes {
            for tick in 0..3u64 {
                let ns = (flush * 3 + tick) * 1_000_000;
                let channel = if tick == 2 { log } else { joints };
                let header = MessageHeader { channel_id: channel, sequence, log_time: ns, publish_time: ns };
                sequence += 1;
                file.write(&header, format!("{{\"n\":{ns}}}").as_bytes()).unwrap_or_else(|e| panic!("{e}"));
            }
            file.flush().unwrap_or_else(|e| panic!("{e}"));
        }
        file.finish().unwrap_or_else(|e| panic!("{e}"));
        let bytes = std::fs::read(&path).unwrap_or_else(|e| panic!("{e}"));
        let total = flushes * 3;

        let summary = mcap::Summary::read(&bytes).unwrap_or_else(|e| panic!("{e}")).unwrap_or_else(|| panic!("none"));
        let stats = summary.stats.clone().unwrap_or_else(|| panic!("no statistics"));
        assert_eq!(stats.message_count, total);
        assert_eq!((stats.message_start_time, stats.message_end_time), (0, (total - 1) * 1_000_000));
        assert_eq!(stats.channel_message_counts.get(&joints), Some(&(flushes * 2)));
        assert_eq!(stats.chunk_count as usize, summary.chunk_indexes.len());
        // One chunk a flush, and the first, of the schemas and channels, that the attachment
        // (written outside chunks) closed.
        assert_eq!(summary.chunk_indexes.len() as u64, flushes + 1);
        assert_eq!((stats.attachment_count, summary.attachment_indexes.len()), (1, 1));
        assert_eq!((stats.metadata_count, summary.metadata_indexes.len()), (1, 1));
        assert_eq!(summary.channels.len(), Channel::ALL.len());
        let mut times = Vec::new();
        for index in &summary.chunk_indexes {
            for message in summary.stream_chunk(&bytes, index).unwrap_or_else(|e| panic!("{e}")) {
                times.push(message.unwrap_or_else(|e| panic!("{e}")).log_time);
            }
        }
        assert_eq!(times, (0..total).map(|t| t * 1_000_000).collect::<Vec<_>>());
        let found = mcap::read::attachment(&bytes, &summary.attachment_indexes[0]).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(&found.data[..], b"DISPLAY(1);");
        assert_eq!(mcap::read::metadata(&bytes, &summary.metadata_indexes[0]).map(|m| m.name).ok(), Some("aml".into()));

        let linear = mcap::MessageStream::new(&bytes).unwrap_or_else(|e| panic!("{e}"));
        let mut read = 0u64;
        for message in linear {
            message.unwrap_or_else(|e| panic!("{e}"));
            read += 1;
        }
        assert_eq!(read, total);
    }
}
