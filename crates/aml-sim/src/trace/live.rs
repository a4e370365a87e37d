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

use super::Channel;
use super::record::Recorder;
use super::writer::Output;
use crate::observe::{SimEvent, SimObserver, SimState};
use crate::sim::Sim;
use foxglove::websocket::{ChannelView, Client, ServerListener};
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
    fn put(&mut self, channel: Channel, _sequence: u32, ns: u64, data: &[u8]) -> Result<(), String> {
        if channel.once() || channel == Channel::TfStatic {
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

/// Sends a subscribing client what was written once.
struct Listener {
    channels: Vec<Arc<RawChannel>>,
    latched: Arc<Mutex<Latched>>,
}

impl ServerListener for Listener {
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
    /// from its state now on.
    pub fn start(sim: &Sim, address: &str) -> Result<LiveView, LiveError> {
        let (host, port) = address
            .rsplit_once(':')
            .and_then(|(host, port)| {
                Some((host.trim_start_matches('[').trim_end_matches(']'), port.parse::<u16>().ok()?))
            })
            .filter(|(host, _)| !host.is_empty())
            .ok_or_else(|| LiveError::Address(address.to_string()))?;
        let context = Context::new();
        let channels = Channel::ALL
            .iter()
            .map(|c| {
                let schema = c.schema();
                ChannelBuilder::new(c.topic())
                    .context(&context)
                    .message_encoding(c.message_encoding())
                    .schema(Schema::new(schema.name(), schema.encoding(), schema.text().as_bytes()))
                    .build_raw()
            })
            .collect::<Result<Vec<_>, _>>()
            .map_err(|e| LiveError::Start(e.to_string()))?;
        let latched = Arc::new(Mutex::new(Latched::default()));
        let listener = Arc::new(Listener { channels: channels.clone(), latched: latched.clone() });
        let server = WebSocketServer::new()
            .name(format!("aml {}", env!("CARGO_PKG_VERSION")))
            .bind(host, port)
            .context(&context)
            .listener(listener)
            .message_backlog_size(CLIENT_BACKLOG)
            .start_blocking()
            .map_err(|e| LiveError::Listen { address: address.to_string(), reason: e.to_string() })?;
        let bound =
            SocketAddr::new(host.parse().unwrap_or(std::net::IpAddr::V4(std::net::Ipv4Addr::LOCALHOST)), server.port());
        let output = LiveOutput { channels, latched };
        let label = PathBuf::from(format!("live view at {bound}"));
        let recorder = Recorder::begin(output, sim, Vec::new(), label, true).map_err(LiveError::Start)?;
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
            server.stop().wait_blocking();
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

/// Starts a live view of `sim` on `address` (replacing one it had); where it listens.
pub fn start(sim: &mut Sim, address: &str) -> Result<SocketAddr, LiveError> {
    if let Some(mut previous) = sim.remove_observer::<LiveView>() {
        previous.stop();
    }
    let live = LiveView::start(sim, address)?;
    let bound = live.address();
    sim.add_observer(Box::new(live));
    Ok(bound)
}

/// Stops `sim`'s live view, if it has one; what it dropped.
pub fn stop(sim: &mut Sim) -> Option<u64> {
    let mut live = sim.remove_observer::<LiveView>()?;
    let dropped = live.dropped();
    live.stop();
    Some(dropped)
}
