//! The trace's MCAP file: the mcap crate's writer for the file's start, its schemas and
//! channels, attachments and metadata, and the messages' chunks put together here.
//!
//! A trace finishes a chunk every [`FLUSH_EVERY_NS`](super::FLUSH_EVERY_NS) of simulated time
//! (so a killed run loses little). The crate's writer streams every record of a chunk into
//! zstd as it comes, field by field (seven small writes a message), which cost more than
//! compressing them did: the writer thread, not the simulation, set the pace of a traced run.
//! Here a chunk's messages are serialised into memory with the crate's record types and the
//! chunk is compressed in one call when it is finished, its Chunk record (the crate's
//! `ChunkHeader`) written to the file between the crate writer's records, through the one
//! sink they share. The crate's writer holds no chunk index then (it writes no messages), so
//! memory does not grow with a run's length: the chunks' indexes wait in an unnamed temporary
//! file until the summary. At the end the trace writes the summary itself: the schemas,
//! channels, statistics, the chunk indexes, the attachment and metadata indexes the crate's
//! writer kept, the summary offsets and the footer, each record serialised by the mcap
//! crate's own record types.

use super::{Channel, Encoding, Schema};
use binrw::BinWrite;
use mcap::records::{self, MessageHeader, op};
use std::collections::BTreeMap;
use std::fs::File;
use std::io::{self, BufWriter, Cursor, Seek, SeekFrom, Write};
use std::path::Path;
use std::sync::{Arc, Mutex, MutexGuard};

/// A chunk is finished when it holds this much (uncompressed), if no flush came first.
const CHUNK_SIZE: usize = 1 << 20;

/// zstd's level for the chunks: its fastest positive one, with a protobuf trace's literals
/// (the bytes no match covers: mostly the low bytes of changing doubles, nearly random) stored
/// as they are, not Huffman-coded. That coding took a sixth of zstd's instructions and saved
/// 1 % of job B's trace and 2.7 % of job A's (and 18 % of a JSON trace's, which keeps it).
/// Negative (faster) levels took the writer thread's instructions down by a tenth (-1) to a
/// quarter (-4) and made job A's trace 4 % to 30 % larger.
const ZSTD_LEVEL: i32 = 1;

/// The id the file gave each channel.
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
pub(super) struct ChannelIds([u16; Channel::ALL.len()]);

impl ChannelIds {
    pub(super) fn id(self, channel: Channel) -> u16 {
        self.0[channel.index()]
    }
}

/// The file, where it is, and whether what is written is dropped (the crate writer's own
/// summary, which the file must not hold).
struct Shared {
    out: BufWriter<File>,
    at: u64,
    mute: bool,
}

/// Where the crate's writer writes, and the chunks are written: the [`Shared`] file (one
/// thread uses it; the lock only lets the file be made on another).
#[derive(Clone)]
struct Sink(Arc<Mutex<Shared>>);

impl Sink {
    fn lock(&self) -> MutexGuard<'_, Shared> {
        self.0.lock().unwrap_or_else(std::sync::PoisonError::into_inner)
    }
}

impl Write for Sink {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        let mut shared = self.lock();
        if shared.mute {
            return Ok(buf.len());
        }
        let written = shared.out.write(buf)?;
        shared.at += written as u64;
        Ok(written)
    }

    fn flush(&mut self) -> io::Result<()> {
        let mut shared = self.lock();
        if shared.mute { Ok(()) } else { shared.out.flush() }
    }
}

impl Seek for Sink {
    /// Only the position: a trace is written front to back (the writer does not seek back).
    fn seek(&mut self, pos: SeekFrom) -> io::Result<u64> {
        match pos {
            SeekFrom::Current(0) => Ok(self.lock().at),
            _ => Err(io::Error::new(io::ErrorKind::Unsupported, "a trace is written front to back")),
        }
    }
}

/// The messages of the chunk being put together.
struct Chunk {
    /// Its records, serialised.
    records: Vec<u8>,
    /// The first and last message's times.
    times: Option<(u64, u64)>,
    compressor: zstd::bulk::Compressor<'static>,
    compressed: Vec<u8>,
}

/// The indexes the crate's writer kept: of its chunk, the attachments and the metadata.
struct Indexes {
    chunks: Vec<records::ChunkIndex>,
    attachments: Vec<records::AttachmentIndex>,
    metadata: Vec<records::MetadataIndex>,
}

/// A trace's MCAP file being written.
pub(super) struct McapFile {
    /// The crate's writer (`None` once it failed).
    writer: Option<mcap::Writer<Sink>>,
    sink: Sink,
    ids: Ids,
    encoding: Encoding,
    chunk: Chunk,
    /// The chunk index records, serialised, in an unnamed file.
    chunk_indexes: BufWriter<File>,
    /// Messages and chunks written here (the messages by channel id are `per_channel`'s).
    messages: records::Statistics,
    /// Messages written here, by channel id.
    per_channel: Vec<u64>,
    /// The thread closing the trace this one replaced, if it did.
    freeing: Option<std::thread::JoinHandle<()>>,
}

/// The refusal when another run holds the path.
const BUSY: &str = "another run is writing a trace to it now; give this one another path";

/// Creates the file, locked against a second run writing the same path. A trace written over
/// an earlier one (the usual case: the same command run again) replaces it with a new file,
/// and the old file is returned to be closed off the run's path: truncating or unlinking a
/// file whose blocks are on disk waits for the file system to free them (1.2 to 2 ms for a
/// 1.3 MB trace on this project's VMs, an ext4 with `discard`), while an unlinked file still
/// open is freed when it is closed. A symbolic link, a file with other hard links, or a
/// directory we may not change is truncated in place, as before: what a user's links see is
/// not changed.
fn open(path: &Path) -> Result<(File, Option<File>), String> {
    // Opened without truncating, then locked: a second run asked to write the same path while
    // the first still does is refused, instead of both writing one file (and corrupting it).
    let file =
        std::fs::OpenOptions::new().write(true).create(true).truncate(false).open(path).map_err(|e| e.to_string())?;
    lock(&file)?;
    let metadata = file.metadata().map_err(|e| e.to_string())?;
    if metadata.len() == 0 {
        return Ok((file, None));
    }
    if let Some(new) = replace(path, &metadata)? {
        return Ok((new, Some(file)));
    }
    file.set_len(0).map_err(|e| e.to_string())?;
    Ok((file, None))
}

fn lock(file: &File) -> Result<(), String> {
    match file.try_lock() {
        Ok(()) => Ok(()),
        Err(std::fs::TryLockError::WouldBlock) => Err(BUSY.to_string()),
        Err(std::fs::TryLockError::Error(e)) => Err(e.to_string()),
    }
}

/// A new, locked file in place of the old one at `path` (which this run holds locked), or
/// `None` when the old one is to be truncated in place instead.
#[cfg(unix)]
fn replace(path: &Path, old: &std::fs::Metadata) -> Result<Option<File>, String> {
    use std::os::unix::fs::MetadataExt;
    let plain = std::fs::symlink_metadata(path).is_ok_and(|m| m.file_type().is_file());
    if !plain || old.nlink() != 1 || std::fs::remove_file(path).is_err() {
        return Ok(None);
    }
    // Another process may make the path between the unlink and this (it could not have had
    // the old file: this run holds its lock): then that one is writing it.
    let new = std::fs::OpenOptions::new().write(true).create_new(true).open(path).map_err(|e| match e.kind() {
        io::ErrorKind::AlreadyExists => BUSY.to_string(),
        _ => e.to_string(),
    })?;
    lock(&new)?;
    // The old file's permissions, as truncating it kept them.
    let _ = new.set_permissions(old.permissions());
    Ok(Some(new))
}

#[cfg(not(unix))]
fn replace(_: &Path, _: &std::fs::Metadata) -> Result<Option<File>, String> {
    Ok(None)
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
        if self.sink.lock().at > self.group_start {
            self.offsets.push(records::SummaryOffset {
                group_opcode: opcode,
                group_start: self.group_start,
                group_length: self.sink.lock().at - self.group_start,
            });
        }
        self.group_start = self.sink.lock().at;
    }
}

impl McapFile {
    /// Creates the file at `path` and registers the trace's schemas and channels, for
    /// messages of `encoding`.
    pub(super) fn create(path: &Path, library: String, encoding: Encoding) -> Result<McapFile, String> {
        let (file, old) = open(path)?;
        // The old trace freed on a thread of its own (the file system's wait, not work); it
        // is joined when the trace finishes, long after it is done.
        let freeing = old.and_then(|old| {
            std::thread::Builder::new().name("aml-trace-old".to_string()).spawn(move || drop(old)).ok()
        });
        let chunk_indexes = path
            .parent()
            .filter(|dir| !dir.as_os_str().is_empty())
            .map_or_else(tempfile::tempfile, tempfile::tempfile_in)
            .or_else(|_| tempfile::tempfile())
            .map_err(|e| format!("cannot make a temporary file for the trace's index: {e}"))?;
        let options = mcap::WriteOptions::new()
            .compression(Some(mcap::Compression::Zstd))
            .compression_level(ZSTD_LEVEL.unsigned_abs())
            .compression_threads(0)
            // Each chunk is written whole when it is finished: no seeking back to patch its
            // length, and a killed run never leaves a chunk with a placeholder length.
            .disable_seeking(true)
            .emit_message_indexes(false)
            // The writer writes its summary into the muted sink (the crate keeps the
            // attachment and metadata indexes only for it); its checksums are not worked out.
            .emit_summary_offsets(false)
            .calculate_data_section_crc(false)
            .calculate_summary_section_crc(false)
            .profile("")
            .library(library);
        let sink = Sink(Arc::new(Mutex::new(Shared { out: BufWriter::new(file), at: 0, mute: false })));
        let mut writer = options.create(sink.clone()).map_err(|e| e.to_string())?;
        let ids = register(&mut writer, encoding).map_err(|e| e.to_string())?;
        // The schemas and channels (in the crate's first chunk) before any message.
        writer.flush().map_err(|e| e.to_string())?;
        let mut compressor = zstd::bulk::Compressor::new(ZSTD_LEVEL).map_err(|e| format!("cannot start zstd: {e}"))?;
        // JSON's literals are text (digits), which Huffman coding takes 18 % off.
        if encoding == Encoding::Protobuf {
            compressor
                .set_parameter(zstd::zstd_safe::CParameter::LiteralCompressionMode(
                    zstd::zstd_safe::ParamSwitch::Disable,
                ))
                .map_err(|e| format!("cannot set up zstd: {e}"))?;
        }
        Ok(McapFile {
            writer: Some(writer),
            sink,
            ids,
            encoding,
            chunk: Chunk {
                records: Vec::with_capacity(CHUNK_SIZE / 4),
                times: None,
                compressor,
                compressed: Vec::new(),
            },
            chunk_indexes: BufWriter::new(chunk_indexes),
            messages: records::Statistics::default(),
            per_channel: Vec::new(),
            freeing,
        })
    }

    /// The ids of the trace's channels.
    pub(super) fn channels(&self) -> ChannelIds {
        self.ids.channels
    }

    fn writer(&mut self) -> Result<&mut mcap::Writer<Sink>, String> {
        self.writer.as_mut().ok_or_else(|| "the trace's writer failed earlier".to_string())
    }

    /// Writes a message on a channel of [`McapFile::channels`] (into the chunk being put
    /// together; it goes to the file when the chunk is finished).
    pub(super) fn write(&mut self, header: &MessageHeader, data: &[u8]) -> Result<(), String> {
        // The Message record, its fields in their order, little-endian (as the crate's
        // `MessageHeader` writes them, without a cursor and a result a field).
        let records = &mut self.chunk.records;
        records.push(op::MESSAGE);
        records.extend_from_slice(&(22 + data.len() as u64).to_le_bytes());
        records.extend_from_slice(&header.channel_id.to_le_bytes());
        records.extend_from_slice(&header.sequence.to_le_bytes());
        records.extend_from_slice(&header.log_time.to_le_bytes());
        records.extend_from_slice(&header.publish_time.to_le_bytes());
        records.extend_from_slice(data);
        let ns = header.log_time;
        self.chunk.times = Some(self.chunk.times.map_or((ns, ns), |(first, last)| (first.min(ns), last.max(ns))));
        let stats = &mut self.messages;
        stats.message_start_time = if stats.message_count == 0 { ns } else { stats.message_start_time.min(ns) };
        stats.message_end_time = stats.message_end_time.max(ns);
        stats.message_count += 1;
        let channel = usize::from(header.channel_id);
        if channel >= self.per_channel.len() {
            self.per_channel.resize(channel + 1, 0);
        }
        self.per_channel[channel] += 1;
        if self.chunk.records.len() >= CHUNK_SIZE { self.write_chunk() } else { Ok(()) }
    }

    /// Compresses the chunk being put together, if it holds any message, and writes it to
    /// the file, its index to the temporary file.
    fn write_chunk(&mut self) -> Result<(), String> {
        let Some((start, end)) = self.chunk.times.take() else { return Ok(()) };
        let chunk = &mut self.chunk;
        chunk.compressed.clear();
        chunk.compressed.reserve(zstd::zstd_safe::compress_bound(chunk.records.len()));
        chunk
            .compressor
            .compress_to_buffer(&chunk.records, &mut chunk.compressed)
            .map_err(|e| format!("cannot compress a chunk: {e}"))?;
        let header = records::ChunkHeader {
            message_start_time: start,
            message_end_time: end,
            uncompressed_size: chunk.records.len() as u64,
            uncompressed_crc: crc32fast::hash(&chunk.records),
            compression: "zstd".to_string(),
            compressed_size: chunk.compressed.len() as u64,
        };
        let mut head = Vec::with_capacity(64);
        header.write_le(&mut Cursor::new(&mut head)).map_err(|e| e.to_string())?;
        let length = (head.len() + chunk.compressed.len()) as u64;
        let io = |e: io::Error| e.to_string();
        let chunk_start_offset = {
            let mut shared = self.sink.lock();
            let offset = shared.at;
            shared.out.write_all(&[op::CHUNK]).map_err(io)?;
            shared.out.write_all(&length.to_le_bytes()).map_err(io)?;
            shared.out.write_all(&head).map_err(io)?;
            shared.out.write_all(&chunk.compressed).map_err(io)?;
            shared.at += 9 + length;
            offset
        };
        let index = records::ChunkIndex {
            message_start_time: start,
            message_end_time: end,
            chunk_start_offset,
            chunk_length: 9 + length,
            message_index_offsets: BTreeMap::new(),
            message_index_length: 0,
            compression: "zstd".to_string(),
            compressed_size: chunk.compressed.len() as u64,
            uncompressed_size: chunk.records.len() as u64,
        };
        put_record(&mut self.chunk_indexes, op::CHUNK_INDEX, &index).map_err(io)?;
        self.messages.chunk_count += 1;
        chunk.records.clear();
        Ok(())
    }

    /// Writes an attachment (after the messages before it).
    pub(super) fn attach(&mut self, attachment: &mcap::Attachment<'_>) -> Result<(), String> {
        self.write_chunk()?;
        self.writer()?.attach(attachment).map_err(|e| e.to_string())
    }

    /// Writes a metadata record (after the messages before it).
    pub(super) fn write_metadata(&mut self, metadata: &records::Metadata) -> Result<(), String> {
        self.write_chunk()?;
        self.writer()?.write_metadata(metadata).map_err(|e| e.to_string())
    }

    /// Finishes the chunk and hands what was written to the system, so that a process killed
    /// from now on leaves it readable.
    pub(super) fn flush(&mut self) -> Result<(), String> {
        self.write_chunk()?;
        self.sink.lock().out.flush().map_err(|e| e.to_string())
    }

    /// Ends the data section and writes the summary (see the module's comment) and the footer.
    pub(super) fn finish(mut self) -> Result<(), String> {
        if let Some(freeing) = self.freeing.take() {
            let _ = freeing.join();
        }
        self.write_chunk()?;
        // The crate writer's summary, into the muted sink: the indexes and counts it kept.
        let mut writer = self.writer.take().ok_or_else(|| "the trace's writer failed earlier".to_string())?;
        writer.flush().map_err(|e| e.to_string())?;
        self.sink.lock().mute = true;
        let summary = writer.finish();
        drop(writer);
        self.sink.lock().mute = false;
        let summary = summary.map_err(|e| e.to_string())?;
        let mut stats = summary.stats.unwrap_or_default();
        let messages = &self.messages;
        if messages.message_count > 0 {
            stats.message_start_time = if stats.message_count == 0 {
                messages.message_start_time
            } else {
                stats.message_start_time.min(messages.message_start_time)
            };
            stats.message_end_time = stats.message_end_time.max(messages.message_end_time);
        }
        stats.message_count += messages.message_count;
        stats.chunk_count += messages.chunk_count;
        for (channel, &count) in (0u16..).zip(&self.per_channel).filter(|(_, count)| **count > 0) {
            *stats.channel_message_counts.entry(channel).or_insert(0) += count;
        }
        let summary_indexes = Indexes {
            chunks: summary.chunk_indexes,
            attachments: summary.attachment_indexes,
            metadata: summary.metadata_indexes,
        };
        let mut sink = self.sink.clone();
        let io = |e: io::Error| e.to_string();
        put_record(&mut sink, op::DATA_END, &records::DataEnd { data_section_crc: 0 }).map_err(io)?;
        let summary_start = sink.lock().at;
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
        put_record(&mut summary, op::STATISTICS, &stats).map_err(io)?;
        summary.end_group(op::STATISTICS);
        // The crate writer's chunk (the schemas and channels) first, then the messages'.
        for index in &summary_indexes.chunks {
            put_record(&mut summary, op::CHUNK_INDEX, index).map_err(io)?;
        }
        let mut chunk_indexes = self.chunk_indexes.into_inner().map_err(|e| e.error().to_string())?;
        chunk_indexes.seek(SeekFrom::Start(0)).map_err(io)?;
        io::copy(&mut chunk_indexes, &mut summary).map_err(io)?;
        summary.end_group(op::CHUNK_INDEX);
        for index in &summary_indexes.attachments {
            put_record(&mut summary, op::ATTACHMENT_INDEX, index).map_err(io)?;
        }
        summary.end_group(op::ATTACHMENT_INDEX);
        for index in &summary_indexes.metadata {
            put_record(&mut summary, op::METADATA_INDEX, index).map_err(io)?;
        }
        summary.end_group(op::METADATA_INDEX);
        let summary_offset_start = summary.sink.lock().at;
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
    use super::{CHUNK_SIZE, Channel, McapFile};
    use mcap::records::MessageHeader;

    /// A file of thousands of chunks reads back whole, through its summary and linearly, in
    /// the mcap crate's reader: every chunk indexed where it is, every message counted, the
    /// attachments and metadata found.
    #[test]
    fn a_file_of_many_chunks_has_one_true_summary() {
        let dir = tempfile::tempdir().unwrap_or_else(|e| panic!("{e}"));
        let path = dir.path().join("chunks.mcap");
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
        let flushes = 3089;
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
        // One chunk a flush, and the crate writer's first, of the schemas and channels.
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

    /// A trace written where one was: a plain file is replaced (its permissions kept, nothing
    /// of the old left, the path locked while written); through a symbolic link the target
    /// is written and the link stays; a file with a second hard link is truncated in place,
    /// so both names hold the new trace.
    #[cfg(unix)]
    #[test]
    fn a_trace_over_an_old_one() {
        use std::os::unix::fs::PermissionsExt;
        let dir = tempfile::tempdir().unwrap_or_else(|e| panic!("{e}"));
        let old = vec![0xabu8; 200_000];
        let write = |path: &std::path::Path| {
            let mut file = McapFile::create(path, "test".to_string(), super::Encoding::Json)
                .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
            let again = McapFile::create(path, "test".to_string(), super::Encoding::Json).err();
            assert!(again.is_some_and(|e| e.contains("another run is writing")), "{}", path.display());
            let joints = file.channels().id(Channel::Joints);
            let header = MessageHeader { channel_id: joints, sequence: 0, log_time: 5, publish_time: 5 };
            file.write(&header, b"{}").unwrap_or_else(|e| panic!("{e}"));
            file.finish().unwrap_or_else(|e| panic!("{e}"));
        };
        let whole = |path: &std::path::Path| {
            let bytes = std::fs::read(path).unwrap_or_else(|e| panic!("{e}"));
            assert!(bytes.len() < old.len() && !bytes.ends_with(&[0xab; 16]), "{}", path.display());
            let read = mcap::MessageStream::new(&bytes).unwrap_or_else(|e| panic!("{e}")).count();
            assert_eq!(read, 1, "{}", path.display());
            bytes
        };

        let plain = dir.path().join("plain.mcap");
        std::fs::write(&plain, &old).unwrap_or_else(|e| panic!("{e}"));
        std::fs::set_permissions(&plain, std::fs::Permissions::from_mode(0o640)).unwrap_or_else(|e| panic!("{e}"));
        write(&plain);
        whole(&plain);
        let mode = std::fs::metadata(&plain).map(|m| m.permissions().mode() & 0o777).ok();
        assert_eq!(mode, Some(0o640));

        let target = dir.path().join("target.mcap");
        let link = dir.path().join("link.mcap");
        std::fs::write(&target, &old).unwrap_or_else(|e| panic!("{e}"));
        std::os::unix::fs::symlink(&target, &link).unwrap_or_else(|e| panic!("{e}"));
        write(&link);
        assert!(std::fs::symlink_metadata(&link).is_ok_and(|m| m.file_type().is_symlink()));
        whole(&target);

        let first = dir.path().join("first.mcap");
        let second = dir.path().join("second.mcap");
        std::fs::write(&first, &old).unwrap_or_else(|e| panic!("{e}"));
        std::fs::hard_link(&first, &second).unwrap_or_else(|e| panic!("{e}"));
        write(&first);
        assert_eq!(whole(&first), whole(&second));
    }

    /// Without a flush, a chunk is finished when it holds [`CHUNK_SIZE`]: messages of 2.5
    /// chunks' worth make three chunks (and the crate writer's first), all read back.
    #[test]
    fn a_full_chunk_is_finished() {
        let dir = tempfile::tempdir().unwrap_or_else(|e| panic!("{e}"));
        let path = dir.path().join("full.mcap");
        let mut file =
            McapFile::create(&path, "test".to_string(), super::Encoding::Protobuf).unwrap_or_else(|e| panic!("{e}"));
        let joints = file.channels().id(Channel::Joints);
        let data = vec![7u8; 10_000];
        let count = (CHUNK_SIZE * 5 / 2 / data.len()) as u64;
        for n in 0..count {
            let header = MessageHeader { channel_id: joints, sequence: n as u32, log_time: n, publish_time: n };
            file.write(&header, &data).unwrap_or_else(|e| panic!("{e}"));
        }
        file.finish().unwrap_or_else(|e| panic!("{e}"));
        let bytes = std::fs::read(&path).unwrap_or_else(|e| panic!("{e}"));
        let summary = mcap::Summary::read(&bytes).unwrap_or_else(|e| panic!("{e}")).unwrap_or_else(|| panic!("none"));
        assert_eq!(summary.chunk_indexes.len(), 4);
        let read: Vec<u64> = mcap::MessageStream::new(&bytes)
            .unwrap_or_else(|e| panic!("{e}"))
            .map(|m| m.unwrap_or_else(|e| panic!("{e}")).log_time)
            .collect();
        assert_eq!(read, (0..count).collect::<Vec<_>>());
    }
}
