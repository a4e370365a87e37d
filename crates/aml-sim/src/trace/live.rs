//! The live view: the run's trace served as it happens over Foxglove's WebSocket protocol
//! (the `foxglove` crate's server), so the Foxglove app shows the arm moving.
//!
//! It is a [`Recorder`] like a trace file's, with the same channels, schemas and messages,
//! whose writer thread puts each message on a channel of the server instead of in a file.
//! Unlike a file's, it never holds the run back: what its writer cannot take is dropped and
//! counted, and each client has its own bounded queue in the server that drops its oldest
//! messages when the client falls behind, so a client that comes, goes or stalls changes
//! nothing in the run. What is written once at the start (`/tf_static`, `/robot_description`,
//! `/scene`) is sent again to each client as it subscribes.

use super::record::Recorder;
use super::writer::Output;
use super::{Channel, Encoding, Format};
use crate::observe::{SimEvent, SimObserver, SimState};
use crate::sim::Sim;
use foxglove::websocket::{
    Capability, ChannelView, Client, PlaybackCommand, PlaybackControlRequest, PlaybackState, PlaybackStatus,
    ServerListener,
};
use foxglove::{ChannelBuilder, Context, PartialMetadata, RawChannel, Schema, WebSocketServer, WebSocketServerHandle};
use std::net::SocketAddr;
use std::path::PathBuf;
use std::sync::{Arc, Mutex};

/// Where the live view listens unless told otherwise (Foxglove's own default).
pub const DEFAULT_ADDRESS: &str = "127.0.0.1:8765";

/// How many messages the server queues for one client before it drops the oldest: about a
/// second of the run at real time (each tick is three messages), more at a faster pace.
const CLIENT_BACKLOG: usize = 4096;

/// Why the live view could not start.
#[derive(Debug, thiserror::Error)]
pub enum LiveError {
    /// Not `HOST:PORT`.
    #[error("'{0}' is not an address to listen on (expected HOST:PORT, such as 127.0.0.1:8765)")]
    Address(String),
    /// The server could not listen there (a port in use, say).
    #[error("the live view cannot listen on {address}: {reason}")]
    Listen {
        /// Where.
        address: String,
        /// What the system said.
        reason: String,
    },
    /// The channels or the recorder could not be made.
    #[error("the live view could not start: {0}")]
    Start(String),
}

/// `HOST:PORT` (an IPv6 host may be in brackets).
fn parse_address(address: &str) -> Result<(&str, u16), LiveError> {
    address
        .rsplit_once(':')
        .and_then(|(host, port)| Some((host.trim_start_matches('[').trim_end_matches(']'), port.parse::<u16>().ok()?)))
        .filter(|(host, _)| !host.is_empty())
        .ok_or_else(|| LiveError::Address(address.to_string()))
}

/// The trace's channels, with their schemas, in `context`, in [`Channel::ALL`]'s order, for
/// messages of `encoding`.
fn make_channels(context: &Arc<Context>, encoding: Encoding) -> Result<Vec<Arc<RawChannel>>, LiveError> {
    Channel::ALL
        .iter()
        .map(|c| {
            let schema = c.schema();
            ChannelBuilder::new(c.topic())
                .context(context)
                .message_encoding(c.message_encoding(encoding))
                .schema(Schema::new(schema.name(), schema.encoding(encoding), schema.data(encoding)))
                .build_raw()
        })
        .collect::<Result<Vec<_>, _>>()
        .map_err(|e| LiveError::Start(e.to_string()))
}

/// A server on `host:port` for `context`'s channels.
fn server(host: &str, port: u16, context: &Arc<Context>, listener: Arc<Listener>) -> WebSocketServer {
    WebSocketServer::new()
        .name(format!("aml {}", env!("CARGO_PKG_VERSION")))
        .bind(host, port)
        .context(context)
        .listener(listener)
        .message_backlog_size(CLIENT_BACKLOG)
}

/// How long stopping a server waits for its clients' connections to close: a client that
/// stopped reading would otherwise hold the process up until its socket gives in.
const SHUTDOWN_WAIT: std::time::Duration = std::time::Duration::from_millis(500);

/// Stops a server, waiting at most [`SHUTDOWN_WAIT`] (the rest closes in the background).
fn shut_down(server: WebSocketServerHandle) {
    let shutdown = server.stop();
    let (done, finished) = std::sync::mpsc::channel();
    let waiter = std::thread::Builder::new().name("aml-live-stop".to_string()).spawn(move || {
        shutdown.wait_blocking();
        let _ = done.send(());
    });
    if waiter.is_ok() {
        let _ = finished.recv_timeout(SHUTDOWN_WAIT);
    }
}

fn bound_address(host: &str, server: &WebSocketServerHandle) -> SocketAddr {
    SocketAddr::new(host.parse().unwrap_or(std::net::IpAddr::V4(std::net::Ipv4Addr::LOCALHOST)), server.port())
}

/// The messages a client is sent again when it subscribes: every `/tf_static` message so
/// far, the latest `/robot_description` and `/scene`.
#[derive(Default)]
struct Latched {
    statics: Vec<(u64, Vec<u8>)>,
    robot: Option<Vec<u8>>,
    scene: Option<Vec<u8>>,
}

/// The writer thread's output for the live view.
struct LiveOutput {
    channels: Vec<Arc<RawChannel>>,
    latched: Arc<Mutex<Latched>>,
}

impl Output for LiveOutput {
    fn put(&mut self, channel: Channel, ns: u64, data: &[u8]) -> Result<(), String> {
        if written_once(channel) {
            let mut latched = self.latched.lock().unwrap_or_else(|p| p.into_inner());
            match channel {
                Channel::TfStatic => latched.statics.push((ns, data.to_vec())),
                Channel::RobotDescription => latched.robot = Some(data.to_vec()),
                Channel::Scene => latched.scene = Some(data.to_vec()),
                _ => {}
            }
        }
        self.channels[channel.index()].log_with_meta(data, PartialMetadata { log_time: Some(ns) });
        Ok(())
    }

    fn flush(&mut self) -> Result<(), String> {
        Ok(())
    }

    fn attach(&mut self, _name: &str, _text: &str, _ns: u64) -> Result<(), String> {
        Ok(())
    }

    fn finish(self) -> Result<(), String> {
        Ok(())
    }
}

/// Sends a subscribing client what was written once; for a replay, takes the app's
/// playback commands.
struct Listener {
    channels: Vec<Arc<RawChannel>>,
    latched: Arc<Mutex<Latched>>,
    playback: Option<Arc<Mutex<Player>>>,
}

impl ServerListener for Listener {
    fn on_playback_control_request(&self, request: PlaybackControlRequest) -> Option<PlaybackState> {
        let player = self.playback.as_ref()?;
        let mut player = player.lock().unwrap_or_else(|p| p.into_inner());
        player.playing = request.playback_command == PlaybackCommand::Play;
        if request.playback_speed.is_finite() && request.playback_speed > 0.0 {
            player.speed = f64::from(request.playback_speed);
        }
        if let Some(seek) = request.seek_time {
            let to = seek.clamp(player.start_ns, player.end_ns);
            player.seek = Some(to);
            player.position_ns = to;
        }
        Some(PlaybackState {
            status: if player.playing { PlaybackStatus::Playing } else { PlaybackStatus::Paused },
            current_time: player.position_ns,
            playback_speed: player.speed as f32,
            did_seek: request.seek_time.is_some(),
            request_id: Some(request.request_id),
        })
    }

    fn on_subscribe(&self, client: Client, channel: ChannelView) {
        let Some(which) = Channel::from_topic(channel.topic()) else { return };
        let latched = self.latched.lock().unwrap_or_else(|p| p.into_inner());
        let raw = &self.channels[which.index()];
        let send = |ns: u64, data: &[u8]| {
            raw.log_with_meta_to_sink(data, PartialMetadata { log_time: Some(ns) }, client.sink_id())
        };
        match which {
            Channel::TfStatic => latched.statics.iter().for_each(|(ns, data)| send(*ns, data)),
            Channel::RobotDescription => latched.robot.iter().for_each(|data| send(0, data)),
            Channel::Scene => latched.scene.iter().for_each(|data| send(0, data)),
            _ => {}
        }
    }
}

/// A live view of a simulation: a [`SimObserver`] serving its trace's channels.
pub struct LiveView {
    recorder: Recorder,
    /// The server and the channels hold it weakly: it lives as long as the view.
    _context: Arc<Context>,
    server: Option<WebSocketServerHandle>,
    address: SocketAddr,
}

impl std::fmt::Debug for LiveView {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("LiveView").field("address", &self.address).finish_non_exhaustive()
    }
}

impl LiveView {
    /// Starts a server on `address` (`HOST:PORT`; port 0 picks a free one) serving `sim`'s run
    /// from its state now on, in messages of `format`.
    pub fn start(sim: &Sim, address: &str, format: Format) -> Result<LiveView, LiveError> {
        let (host, port) = parse_address(address)?;
        let context = Context::new();
        let channels = make_channels(&context, format.encoding)?;
        let latched = Arc::new(Mutex::new(Latched::default()));
        let listener = Arc::new(Listener { channels: channels.clone(), latched: latched.clone(), playback: None });
        let server = server(host, port, &context, listener)
            .start_blocking()
            .map_err(|e| LiveError::Listen { address: address.to_string(), reason: e.to_string() })?;
        let bound = bound_address(host, &server);
        let output = LiveOutput { channels, latched };
        let label = PathBuf::from(format!("live view at {bound}"));
        let recorder = Recorder::begin(output, sim, Vec::new(), label, true, format).map_err(LiveError::Start)?;
        Ok(LiveView { recorder, _context: context, server: Some(server), address: bound })
    }

    /// Where it listens.
    pub fn address(&self) -> SocketAddr {
        self.address
    }

    /// How many clients are connected.
    pub fn clients(&self) -> usize {
        self.server.as_ref().map_or(0, WebSocketServerHandle::client_count)
    }

    /// What its writer could not keep up with and dropped (events; a batch of ten ticks is
    /// one).
    pub fn dropped(&self) -> u64 {
        self.recorder.dropped()
    }

    /// Sends what is queued and stops the server (clients are disconnected).
    pub fn stop(&mut self) {
        let _ = self.recorder.finish();
        if let Some(server) = self.server.take() {
            shut_down(server);
        }
    }
}

impl Drop for LiveView {
    fn drop(&mut self) {
        self.stop();
    }
}

impl SimObserver for LiveView {
    fn tick(&mut self, state: &SimState<'_>) {
        self.recorder.tick(state);
    }

    fn event(&mut self, state: &SimState<'_>, event: &SimEvent<'_>) {
        self.recorder.event(state, event);
    }
}

/// Starts a live view of `sim` on `address` in messages of `format` (replacing one it had);
/// where it listens.
pub fn start(sim: &mut Sim, address: &str, format: Format) -> Result<SocketAddr, LiveError> {
    if let Some(mut previous) = sim.remove_observer::<LiveView>() {
        previous.recorder.settle(&sim.state());
        previous.stop();
    }
    let live = LiveView::start(sim, address, format)?;
    let bound = live.address();
    sim.add_observer(Box::new(live));
    Ok(bound)
}

/// Stops `sim`'s live view, if it has one; what it dropped.
pub fn stop(sim: &mut Sim) -> Option<u64> {
    let mut live = sim.remove_observer::<LiveView>()?;
    // The poses at the end.
    live.recorder.settle(&sim.state());
    let dropped = live.dropped();
    live.stop();
    Some(dropped)
}

/// Where a replay stands: the app's commands change it, the serving loop follows it.
#[derive(Debug)]
struct Player {
    playing: bool,
    speed: f64,
    position_ns: u64,
    /// A seek not yet carried out.
    seek: Option<u64>,
    start_ns: u64,
    end_ns: u64,
}

/// How often the replay loop wakes (wall time).
const REPLAY_STEP: std::time::Duration = std::time::Duration::from_millis(5);

/// Whether a channel's messages are written once (sent again after a seek, not as time passes).
fn written_once(channel: Channel) -> bool {
    channel.once() || channel == Channel::TfStatic
}

/// Serves the trace at `path` on `address` to the Foxglove app with its playback controls
/// (play, pause, speed, seek), paused at the start, until `stopped` says so; `ready` is told
/// where it listens. A message is sent when the playback time passes its log time, as the
/// trace has it (in its encoding); after a seek the static frames, the URDF and the scene are
/// sent again.
pub fn replay(
    path: &std::path::Path,
    address: &str,
    ready: impl FnOnce(SocketAddr),
    stopped: impl Fn() -> bool,
) -> Result<(), LiveError> {
    let (host, port) = parse_address(address)?;
    let (trace, mut messages) =
        super::TraceFile::open_with_messages(path).map_err(|e| LiveError::Start(e.to_string()))?;
    messages.sort_by_key(|m| m.ns);
    let start_ns = messages.first().map_or(0, |m| m.ns);
    let end_ns = messages.last().map_or(0, |m| m.ns);
    let context = Context::new();
    let channels = make_channels(&context, trace.encoding)?;
    let latched = Arc::new(Mutex::new(Latched::default()));
    let player = Arc::new(Mutex::new(Player {
        playing: false,
        speed: 1.0,
        position_ns: start_ns,
        seek: None,
        start_ns,
        end_ns,
    }));
    let listener =
        Arc::new(Listener { channels: channels.clone(), latched: latched.clone(), playback: Some(player.clone()) });
    let handle = server(host, port, &context, listener)
        .capabilities([Capability::PlaybackControl, Capability::Time])
        .playback_time_range(start_ns, end_ns)
        .start_blocking()
        .map_err(|e| LiveError::Listen { address: address.to_string(), reason: e.to_string() })?;
    ready(bound_address(host, &handle));
    let mut output = LiveOutput { channels, latched: latched.clone() };
    let send_statics = |output: &mut LiveOutput, until: u64| {
        for m in messages.iter().filter(|m| written_once(m.channel) && m.ns <= until) {
            let _ = output.put(m.channel, m.ns, &m.data);
        }
    };
    send_statics(&mut output, start_ns);
    let mut cursor = 0;
    let mut last = std::time::Instant::now();
    while !stopped() {
        std::thread::sleep(REPLAY_STEP);
        let now = std::time::Instant::now();
        let elapsed = now - last;
        last = now;
        let (position, playing, seeked) = {
            let mut p = player.lock().unwrap_or_else(|e| e.into_inner());
            let seeked = p.seek.take();
            if p.playing && seeked.is_none() {
                p.position_ns = (p.position_ns + (elapsed.as_secs_f64() * p.speed * 1e9) as u64).min(p.end_ns);
            }
            (p.position_ns, p.playing, seeked)
        };
        if let Some(to) = seeked {
            cursor = messages.partition_point(|m| m.ns < to);
            latched.lock().unwrap_or_else(|e| e.into_inner()).statics.clear();
            send_statics(&mut output, to);
            handle.broadcast_time(to);
        }
        if !playing {
            continue;
        }
        while cursor < messages.len() && messages[cursor].ns <= position {
            let m = &messages[cursor];
            if !written_once(m.channel) {
                let _ = output.put(m.channel, m.ns, &m.data);
            }
            cursor += 1;
        }
        handle.broadcast_time(position);
        if position >= end_ns {
            let mut p = player.lock().unwrap_or_else(|e| e.into_inner());
            p.playing = false;
            handle.broadcast_playback_state(PlaybackState {
                status: PlaybackStatus::Ended,
                current_time: position,
                playback_speed: p.speed as f32,
                did_seek: false,
                request_id: None,
            });
        }
    }
    shut_down(handle);
    Ok(())
}
