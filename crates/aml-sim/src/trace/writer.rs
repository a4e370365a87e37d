//! The trace's writer thread: it takes what the recorder queues (messages serialised already,
//! batches of per-tick states, flushes, sources), formats the states (`state.rs`), and puts
//! everything in order to its [`Output`]: the [`McapFile`], in zstd chunks, finished with its
//! summary when the recorder hangs up, or the live view's server (`live.rs`). After each
//! flush it tells the recorder the simulated time the output now holds, which the recorder of
//! a file does not let the run get more than [`MAX_LOSS_NS`](super::MAX_LOSS_NS) ahead of.

use super::mcap_file::{ChannelIds, McapFile};
use super::state::StateFormat;
use super::{Channel, Encoding, proto};
use mcap::records::MessageHeader;

/// Where the writer thread puts a trace's messages.
pub(super) trait Output: Send + 'static {
    /// One message of `channel` at simulated time `ns`.
    fn put(&mut self, channel: Channel, ns: u64, data: &[u8]) -> Result<(), String>;
    /// Everything put so far survives the process being killed.
    fn flush(&mut self) -> Result<(), String>;
    /// A program source met during the run.
    fn attach(&mut self, name: &str, text: &str, ns: u64) -> Result<(), String>;
    /// The run is over.
    fn finish(self) -> Result<(), String>;
}

/// The trace file, with the channel ids it registered.
pub(super) struct FileOutput {
    pub(super) file: McapFile,
    pub(super) channels: ChannelIds,
}

impl Output for FileOutput {
    /// The message's sequence number is 0, MCAP's "not numbered": a trace drops no message,
    /// so a counter would say nothing, and its four changing bytes a message were 3.6 % of job
    /// B's compressed trace.
    fn put(&mut self, channel: Channel, ns: u64, data: &[u8]) -> Result<(), String> {
        let header =
            MessageHeader { channel_id: self.channels.id(channel), sequence: 0, log_time: ns, publish_time: ns };
        self.file.write(&header, data)
    }

    fn flush(&mut self) -> Result<(), String> {
        self.file.flush()
    }

    fn attach(&mut self, name: &str, text: &str, ns: u64) -> Result<(), String> {
        self.file.attach(&mcap::Attachment {
            log_time: ns,
            create_time: ns,
            name: format!("program/{name}"),
            media_type: "text/x-aml".to_string(),
            data: std::borrow::Cow::Borrowed(text.as_bytes()),
        })
    }

    fn finish(self) -> Result<(), String> {
        self.file.finish()
    }
}
use std::sync::mpsc::{Receiver, Sender, SyncSender};
use std::thread::JoinHandle;

/// One entry of a batch of states.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Entry {
    /// The state at the end of a tick, at `ns` (`fresh` when there is no state before it to
    /// take velocities from): its values are the joint positions and sensor readings, then,
    /// when `/tf` is `due` at it, every moving frame's pose (x, y, z, qx, qy, qz, qw).
    State { ns: u64, fresh: bool, due: bool },
    /// Every moving frame's pose at the last state, which came without them: sent before an
    /// event's message and at the end, when the writer settles.
    Poses,
}

/// The storage of one batch of states: its entries, and their values one after another.
pub(super) type Batch = (Vec<Entry>, Vec<f64>);

/// What the writer thread is given.
pub(super) enum Event {
    /// A message, serialised: in its channel's encoding already when `encoded` (the ones the
    /// run sends at every statement), else in its JSON shape, which the writer encodes for
    /// its channel.
    Message { channel: Channel, ns: u64, data: Vec<u8>, encoded: bool },
    /// The states at the end of some ticks ([`Entry`]), and their values. The writer formats
    /// them.
    States { ticks: Vec<Entry>, values: Vec<f64> },
    /// Finish the chunk and flush the file: everything before it, up to the simulated time
    /// `ns`, survives the process being killed. The writer then says so (`written`).
    Flush { ns: u64 },
    /// A source that arrived during the run (a REPL entry, a loaded file), as an attachment.
    Attach { name: String, text: String, ns: u64 },
}

/// How many values a state has without its poses (joint positions and sensor readings), and
/// how many its poses are.
#[derive(Clone, Copy, Debug)]
pub(super) struct Lengths {
    pub(super) state: usize,
    pub(super) poses: usize,
}

/// Starts the writer thread; it returns how many messages the file has.
#[allow(clippy::too_many_arguments)]
pub(super) fn spawn<O: Output>(
    output: O,
    states: StateFormat,
    encoding: Encoding,
    lengths: Lengths,
    events: Receiver<Event>,
    give_back: SyncSender<Batch>,
    written: Sender<u64>,
) -> std::io::Result<JoinHandle<Result<u64, String>>> {
    std::thread::Builder::new()
        .name("aml-trace".to_string())
        .spawn(move || write_loop(output, states, encoding, lengths, &events, &give_back, &written))
}

/// When the queue is empty the writer naps this long and looks again, up to [`NAPS`] times
/// before it blocks. Waking a blocked thread costs the simulation's thread a system call of
/// several microseconds, more than a tick, and a spinning writer slows the simulation's
/// core too (shared caches, and on a VM perhaps a shared physical core); a nap costs neither.
/// The run waits for the writer whenever it is [`MAX_LOSS_NS`](super::MAX_LOSS_NS) ahead, so
/// a nap's length is also how late the writer may start on what the run waits for: 100 µs
/// naps made the traced palletizing task 2 % quicker than 500 µs ones.
const NAP: std::time::Duration = std::time::Duration::from_micros(100);
/// How long the writer spins (the CPU's pause instruction, no system call), looking again,
/// before it naps: at its fastest the simulation runs 100 ms in under 200 µs, so a nap as
/// soon as the queue was empty left the run waiting for the writer to wake (job A waited
/// about 160 times a run, 19 ms in all).
const SPIN: std::time::Duration = std::time::Duration::from_micros(200);
/// Naps before the writer blocks: an idle recorder (the REPL at its prompt) sleeps for good
/// after 10 ms.
const NAPS: u32 = 100;

/// The next event, or `None` when the recorder has hung up.
fn next_event(events: &Receiver<Event>) -> Option<Event> {
    use std::sync::mpsc::TryRecvError;
    let idle = std::time::Instant::now();
    loop {
        match events.try_recv() {
            Ok(event) => return Some(event),
            Err(TryRecvError::Disconnected) => return None,
            Err(TryRecvError::Empty) if idle.elapsed() < SPIN => (0..64).for_each(|_| std::hint::spin_loop()),
            Err(TryRecvError::Empty) => break,
        }
    }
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
#[allow(clippy::too_many_arguments)]
fn write_loop<O: Output>(
    mut output: O,
    mut states: StateFormat,
    encoding: Encoding,
    lengths: Lengths,
    events: &Receiver<Event>,
    give_back: &SyncSender<Batch>,
    written: &Sender<u64>,
) -> Result<u64, String> {
    let mut messages = 0u64;
    let mut put = |output: &mut O, channel: Channel, ns: u64, data: &[u8]| {
        messages += 1;
        output.put(channel, ns, data)
    };
    while let Some(event) = next_event(events) {
        match event {
            Event::Message { channel, ns, data, encoded } => {
                // The poses as they are when it happened, before what happened.
                states.settle(|channel, at, data| put(&mut output, channel, at, data))?;
                let data = if encoded { data } else { proto::from_json_text(encoding, channel, data)? };
                put(&mut output, channel, ns, &data)?;
            }
            Event::Flush { ns } => {
                output.flush()?;
                // The recorder may have finished: nobody to tell.
                let _ = written.send(ns);
            }
            Event::Attach { name, text, ns } => output.attach(&name, &text, ns)?,
            Event::States { ticks, values } => {
                let mut rest = values.as_slice();
                for &entry in &ticks {
                    let length = match entry {
                        Entry::State { due, .. } => lengths.state + if due { lengths.poses } else { 0 },
                        Entry::Poses => lengths.poses,
                    };
                    let Some((these, after)) = rest.split_at_checked(length) else {
                        return Err("the trace's recorder sent a batch of states cut short".to_string());
                    };
                    rest = after;
                    match entry {
                        Entry::State { ns, fresh, due } => {
                            states
                                .format(ns, fresh, due, these, |channel, data| put(&mut output, channel, ns, data))?;
                        }
                        Entry::Poses => states.poses(these),
                    }
                }
                // Back to the recorder for its next batch (dropped if it has enough).
                let _ = give_back.try_send((ticks, values));
            }
        }
    }
    // The poses at the end.
    states.settle(|channel, at, data| put(&mut output, channel, at, data))?;
    output.finish()?;
    Ok(messages)
}
