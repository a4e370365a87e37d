//! The trace's writer thread: it takes what the recorder queues (messages serialised already,
//! batches of per-tick states, flushes, sources), formats the states (`json.rs`), and writes
//! everything in order with the mcap crate, in zstd chunks, finishing the file with its
//! summary when the recorder hangs up.

use super::json::{Layout, StateJson};
use super::{Channel, Schema};
use mcap::records::MessageHeader;
use std::collections::BTreeMap;
use std::fs::File;
use std::io::BufWriter;
use std::path::Path;
use std::sync::mpsc::{Receiver, SyncSender};
use std::thread::JoinHandle;

/// The MCAP writer of a trace.
pub(super) type McapWriter = mcap::Writer<BufWriter<File>>;

/// The storage of one batch of states: each state's time and whether it starts afresh, and
/// their values, a stride each.
pub(super) type Batch = (Vec<(u64, bool)>, Vec<f64>);

/// What the writer thread is given.
pub(super) enum Event {
    /// A message serialised already.
    Message { channel: Channel, ns: u64, data: Vec<u8> },
    /// The states at the end of some ticks, each its time, whether it starts afresh (no
    /// velocity from the one before), and a stride of values: joint positions, sensor
    /// readings, then each moving frame's pose (x, y, z, qx, qy, qz, qw). The writer formats
    /// them.
    States { ticks: Vec<(u64, bool)>, values: Vec<f64> },
    /// Finish the chunk and flush the file.
    Flush,
    /// A source that arrived during the run (a REPL entry, a loaded file), as an attachment.
    Attach { name: String, text: String, ns: u64 },
}

/// The id the file gave each channel.
#[derive(Clone, Copy)]
pub(super) struct ChannelIds([u16; Channel::ALL.len()]);

impl ChannelIds {
    pub(super) fn id(self, channel: Channel) -> u16 {
        self.0[channel.index()]
    }
}

/// Creates the file with the writer's options.
pub(super) fn create(path: &Path, library: String) -> Result<McapWriter, String> {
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
    let options = mcap::WriteOptions::new()
        .compression(Some(mcap::Compression::Zstd))
        .compression_level(1)
        .compression_threads(0)
        // Each chunk is written whole when it is finished: no seeking back to patch its
        // length, and a killed run never leaves a chunk with a placeholder length.
        .disable_seeking(true)
        // Chunks are 500 ms of the run (or 1 MiB) and indexed by their time range in the
        // summary; a message index per chunk would add little for seeking and cost memory
        // (the writer keeps every chunk's index until the summary) and a quarter of the file.
        .emit_message_indexes(false)
        .chunk_size(Some(1 << 20))
        .profile("")
        .library(library);
    options.create(BufWriter::new(file)).map_err(|e| e.to_string())
}

/// Adds every schema and channel, in the order of [`Schema::ALL`] and [`Channel::ALL`].
pub(super) fn register(writer: &mut McapWriter) -> mcap::McapResult<ChannelIds> {
    let mut schema_ids = [0u16; Schema::ALL.len()];
    for schema in Schema::ALL {
        schema_ids[schema.index()] = writer.add_schema(schema.name(), schema.encoding(), schema.text().as_bytes())?;
    }
    let mut ids = [0u16; Channel::ALL.len()];
    for channel in Channel::ALL {
        let schema = schema_ids[channel.schema().index()];
        ids[channel.index()] =
            writer.add_channel(schema, channel.topic(), channel.message_encoding(), &BTreeMap::new())?;
    }
    Ok(ChannelIds(ids))
}

/// Starts the writer thread. `sequence` is the next message's sequence number (the recorder
/// wrote the first messages itself); the thread returns how many messages the file has.
pub(super) fn spawn(
    writer: McapWriter,
    channels: ChannelIds,
    layout: Layout,
    sequence: u32,
    events: Receiver<Event>,
    give_back: SyncSender<Batch>,
) -> std::io::Result<JoinHandle<Result<u64, String>>> {
    std::thread::Builder::new()
        .name("aml-trace".to_string())
        .spawn(move || write_loop(writer, channels, layout, sequence, &events, &give_back))
}

/// When the queue is empty the writer naps this long and looks again, up to [`NAPS`] times
/// before it blocks. Waking a blocked thread costs the simulation's thread a system call of
/// several microseconds, more than a tick, and a spinning writer slows the simulation's
/// core too (shared caches, and on a VM perhaps a shared physical core); a nap costs neither,
/// and a 256-batch queue outlasts it many times over.
const NAP: std::time::Duration = std::time::Duration::from_micros(500);
/// Naps before the writer blocks: an idle recorder (the REPL at its prompt) sleeps for good
/// after 10 ms.
const NAPS: u32 = 20;

/// The next event, or `None` when the recorder has hung up.
fn next_event(events: &Receiver<Event>) -> Option<Event> {
    use std::sync::mpsc::TryRecvError;
    for _ in 0..NAPS {
        match events.try_recv() {
            Ok(event) => return Some(event),
            Err(TryRecvError::Disconnected) => return None,
            Err(TryRecvError::Empty) => std::thread::sleep(NAP),
        }
    }
    events.recv().ok()
}

/// The writer thread: formats the states, writes every message in the order given, flushes
/// when told, and finishes the file when the recorder hangs up. Returns the message count.
fn write_loop(
    mut writer: McapWriter,
    channels: ChannelIds,
    layout: Layout,
    mut sequence: u32,
    events: &Receiver<Event>,
    give_back: &SyncSender<Batch>,
) -> Result<u64, String> {
    let mut messages = u64::from(sequence);
    let mut states = StateJson::new(layout);
    let mut put = |writer: &mut McapWriter, channel: u16, ns: u64, data: &[u8]| {
        let header = MessageHeader { channel_id: channel, sequence, log_time: ns, publish_time: ns };
        sequence = sequence.wrapping_add(1);
        messages += 1;
        writer.write_to_known_channel(&header, data).map_err(|e| e.to_string())
    };
    while let Some(event) = next_event(events) {
        match event {
            Event::Message { channel, ns, data } => put(&mut writer, channels.id(channel), ns, &data)?,
            Event::Flush => writer.flush().map_err(|e| e.to_string())?,
            Event::Attach { name, text, ns } => writer
                .attach(&mcap::Attachment {
                    log_time: ns,
                    create_time: ns,
                    name: format!("program/{name}"),
                    media_type: "text/x-aml".to_string(),
                    data: std::borrow::Cow::Borrowed(text.as_bytes()),
                })
                .map_err(|e| e.to_string())?,
            Event::States { ticks, values } => {
                let stride = states.stride();
                for (&(ns, fresh), state) in ticks.iter().zip(values.chunks_exact(stride)) {
                    states
                        .format(ns, fresh, state, |channel, data| put(&mut writer, channels.id(channel), ns, data))?;
                }
                // Back to the recorder for its next batch (dropped if it has enough).
                let _ = give_back.try_send((ticks, values));
            }
        }
    }
    writer.finish().map_err(|e| e.to_string())?;
    Ok(messages)
}
