//! The live view: a Foxglove WebSocket server (subprotocols `foxglove.sdk.v1`
//! and `v1.1`, the renamed `foxglove.websocket.v1`) that publishes every
//! message the log writes, on the same topics, with the same schemas, the same
//! bytes and the same log times, while the run goes on. It advertises the
//! `time` capability and sends the simulated time with every logged tick, so a
//! client's plots run on simulated time whatever `--realtime` is.
//!
//! It is a second sink of [`super::LogWriter`]: the writer hands each encoded
//! message to the file and then to `LiveChannels::publish`. With no client
//! subscribed a publish is one atomic load, so an unwatched run pays nothing
//! measurable (README, Live view). Clients reach the crate's server through
//! `front`, which caps their number and bounds each one's backlog in bytes.

mod front;

use std::fmt;
use std::net::SocketAddr;
use std::sync::atomic::Ordering;
use std::sync::{Arc, Condvar, Mutex};
use std::time::{Duration, Instant};

use foxglove::websocket::{Capability, ChannelView, Client, ServerListener};
use foxglove::{
    ChannelBuilder, ChannelId, Context, PartialMetadata, RawChannel, Schema, SinkId,
    WebSocketServer, WebSocketServerHandle,
};

pub use front::{LiveLimits, DEFAULT_BACKLOG_MIB, DEFAULT_MAX_CLIENTS};

/// Where `--live` serves without an address: loopback only.
pub const DEFAULT_LIVE_ADDR: &str = "127.0.0.1:8765";

/// After the first subscription, `wait_for_subscriber` waits this long without a
/// new one before it returns: a client subscribes to its topics one after the
/// other (Foxglove sends them in one message, handled one by one), and the
/// run should not start between `/agents` and `/scene`.
const SUBSCRIBE_SETTLE: Duration = Duration::from_millis(100);

#[derive(Debug, thiserror::Error)]
#[error("--live {addr}: cannot serve there: {message}")]
pub struct LiveError {
    addr: SocketAddr,
    message: String,
}

/// Counts subscriptions, for `--wait-for-client`, and notes those to the
/// fixed obstacles' topics, which the writer then sends to that client only.
#[derive(Default)]
struct Subscriptions {
    /// How many, and when the last one arrived.
    state: Mutex<(u64, Option<Instant>)>,
    changed: Condvar,
    /// Subscribers (sink, channel) to a fixed topic not yet sent its message.
    static_requests: Mutex<Vec<(SinkId, ChannelId)>>,
}

impl ServerListener for Subscriptions {
    fn on_subscribe(&self, client: Client, channel: ChannelView) {
        if super::SCENE_TOPICS[..2].contains(&channel.topic()) {
            if let Some(sink) = client.sink_id() {
                let mut r = self.static_requests.lock().expect("not poisoned");
                r.push((sink, channel.id()));
            }
        }
        let mut s = self.state.lock().expect("not poisoned");
        s.0 += 1;
        s.1 = Some(Instant::now());
        self.changed.notify_all();
    }
}

/// What the server and one run's channels share.
struct Shared {
    handle: Mutex<Option<WebSocketServerHandle>>,
    subscriptions: Arc<Subscriptions>,
    notices: Arc<front::Notices>,
}

/// A running server; its channels live in their own [`Context`], so it serves
/// nsbsim's topics and nothing else.
pub struct LiveServer {
    context: Arc<Context>,
    shared: Arc<Shared>,
    front: Mutex<front::Front>,
    addr: SocketAddr,
}

impl fmt::Debug for LiveServer {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("LiveServer")
            .field("addr", &self.addr)
            .finish()
    }
}

impl LiveServer {
    /// Binds `addr` (port 0: any free port, see [`LiveServer::addr`]) and starts
    /// serving on a background runtime, with at most `limits.max_clients`
    /// clients, each at most `limits.backlog_bytes` behind.
    pub fn start(addr: SocketAddr, limits: LiveLimits) -> Result<LiveServer, LiveError> {
        let context = Context::new();
        let subscriptions = Arc::new(Subscriptions::default());
        let fail = |message: String| LiveError { addr, message };
        // Loopback, any port: clients come in through the front only.
        let handle = WebSocketServer::new()
            .name(format!("nsbsim {}", env!("CARGO_PKG_VERSION")))
            .bind("127.0.0.1", 0)
            .capabilities([Capability::Time])
            .context(&context)
            .listener(subscriptions.clone())
            .start_blocking()
            .map_err(|e| fail(e.to_string()))?;
        let upstream = SocketAddr::from(([127, 0, 0, 1], handle.port()));
        let notices = Arc::new(front::Notices::default());
        let front = front::Front::start(addr, upstream, limits, notices.clone())
            .map_err(|e| fail(e.to_string()))?;
        Ok(LiveServer {
            context,
            addr: front.addr(),
            front: Mutex::new(front),
            shared: Arc::new(Shared {
                handle: Mutex::new(Some(handle)),
                subscriptions,
                notices,
            }),
        })
    }

    /// The address served, with the port actually bound.
    pub fn addr(&self) -> SocketAddr {
        self.addr
    }

    /// `ws://ADDR`, what a Foxglove client opens.
    pub fn url(&self) -> String {
        format!("ws://{}", self.addr)
    }

    /// Clients connected now.
    pub fn client_count(&self) -> usize {
        self.front.lock().expect("not poisoned").active()
    }

    /// Blocks until a client has subscribed to a channel (and no further
    /// subscription came for `SUBSCRIBE_SETTLE`), or until `stop()` says to
    /// give up (polled every 50 ms). Returns whether a client subscribed.
    pub fn wait_for_subscriber(&self, stop: &dyn Fn() -> bool) -> bool {
        let subscriptions = &self.shared.subscriptions;
        let mut state = subscriptions.state.lock().expect("not poisoned");
        loop {
            if let (n, Some(last)) = *state {
                let quiet = last.elapsed();
                if n > 0 && quiet >= SUBSCRIBE_SETTLE {
                    return true;
                }
            }
            if stop() {
                return false;
            }
            let wait = match state.1 {
                Some(last) => SUBSCRIBE_SETTLE.saturating_sub(last.elapsed()),
                None => Duration::from_millis(50),
            };
            state = subscriptions
                .changed
                .wait_timeout(state, wait.max(Duration::from_millis(1)))
                .expect("not poisoned")
                .0;
        }
    }

    /// A channel on `topic` with `schema` (protobuf messages).
    fn channel(&self, topic: &str, schema: Schema) -> Arc<RawChannel> {
        ChannelBuilder::new(topic)
            .message_encoding("protobuf")
            .schema(schema)
            .context(&self.context)
            .build_raw()
            .expect("one run's topics are distinct")
    }

    /// Stops serving: clients are disconnected. Waits at most 2 s for the
    /// server's tasks, so a stuck client cannot hold the process.
    pub fn stop(&self) {
        let Some(handle) = self.shared.handle.lock().expect("not poisoned").take() else {
            return;
        };
        let shutdown = handle.stop();
        let (done, wait) = std::sync::mpsc::channel();
        std::thread::spawn(move || {
            shutdown.wait_blocking();
            let _ = done.send(());
        });
        let _ = wait.recv_timeout(Duration::from_secs(2));
        self.front.lock().expect("not poisoned").stop();
    }
}

impl Drop for LiveServer {
    fn drop(&mut self) {
        self.stop();
    }
}

/// One run's channels on a [`LiveServer`], indexed by the log's channel ids.
pub(crate) struct LiveChannels {
    by_id: Vec<Option<Arc<RawChannel>>>,
    shared: Arc<Shared>,
}

impl LiveChannels {
    /// Advertises `channels` (log channel id, topic, schema) on `server`.
    pub(crate) fn new(
        server: &LiveServer,
        channels: impl IntoIterator<Item = (u16, &'static str, Schema)>,
    ) -> LiveChannels {
        let mut by_id: Vec<Option<Arc<RawChannel>>> = Vec::new();
        for (id, topic, schema) in channels {
            let i = usize::from(id);
            if by_id.len() <= i {
                by_id.resize(i + 1, None);
            }
            by_id[i] = Some(server.channel(topic, schema));
        }
        LiveChannels {
            by_id,
            shared: server.shared.clone(),
        }
    }

    /// The fixed obstacles and rings (`SCENE_TOPICS[..2]`, which the file
    /// has once) just went out to every subscriber: none is owed a copy.
    pub(crate) fn statics_sent(&self) {
        let subscriptions = &self.shared.subscriptions;
        subscriptions
            .static_requests
            .lock()
            .expect("not poisoned")
            .clear();
    }

    /// Sends `statics` (log channel, bytes, as written at t = 0) at
    /// `log_time` to each client that subscribed to their topic since they
    /// went out, and to that client only: the others have them.
    pub(crate) fn resend_statics(&self, log_time: u64, statics: &[(u16, Vec<u8>)]) {
        let subscriptions = &self.shared.subscriptions;
        let requests =
            std::mem::take(&mut *subscriptions.static_requests.lock().expect("not poisoned"));
        for (sink, wanted) in requests {
            for (id, bytes) in statics {
                let Some(Some(c)) = self.by_id.get(usize::from(*id)) else {
                    continue;
                };
                if c.id() == wanted {
                    let meta = PartialMetadata::with_log_time(log_time);
                    c.log_with_meta_to_sink(bytes, meta, Some(sink));
                }
            }
        }
    }

    /// The simulated time, to every client (the `time` capability): their
    /// plots and seeks then follow the simulation, not the wall clock.
    pub(crate) fn broadcast_time(&self, log_time: u64) {
        if let Some(h) = self.shared.handle.lock().expect("not poisoned").as_ref() {
            h.broadcast_time(log_time);
        }
    }

    /// The front's warnings since the last call (refused or disconnected
    /// clients), for `/events`.
    pub(crate) fn take_notices(&self) -> Vec<String> {
        self.shared.notices.take()
    }

    /// Sends `payload` (the bytes the log wrote) at `log_time` to every
    /// client subscribed to the log channel `id`; nothing when none is.
    #[inline]
    pub(crate) fn publish(&self, id: u16, log_time: u64, payload: &[u8]) {
        if let Some(Some(c)) = self.by_id.get(usize::from(id)) {
            if c.has_sinks() {
                self.shared
                    .notices
                    .largest_message
                    .fetch_max(payload.len(), Ordering::Relaxed);
                c.log_with_meta(payload, PartialMetadata::with_log_time(log_time));
            }
        }
    }
}
