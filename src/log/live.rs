//! The live view: a Foxglove WebSocket server (protocol `foxglove.websocket.v1`)
//! that publishes every message the log writes, on the same topics, with the
//! same schemas, the same bytes and the same log times, while the run goes on.
//!
//! It is a second sink of [`super::LogWriter`]: the writer hands each encoded
//! message to the file and then to `LiveChannels::publish`. With no client
//! subscribed a publish is one atomic load, so an unwatched run pays nothing
//! measurable (README, Live view).

use std::fmt;
use std::net::SocketAddr;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Condvar, Mutex};
use std::time::{Duration, Instant};

use foxglove::websocket::{ChannelView, Client, ServerListener};
use foxglove::{
    ChannelBuilder, Context, PartialMetadata, RawChannel, Schema, WebSocketServer,
    WebSocketServerHandle,
};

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
/// fixed obstacles' topics, which the writer then sends again.
#[derive(Default)]
struct Subscriptions {
    /// How many, and when the last one arrived.
    state: Mutex<(u64, Option<Instant>)>,
    changed: Condvar,
    static_request: AtomicBool,
}

impl ServerListener for Subscriptions {
    fn on_subscribe(&self, _client: Client, channel: ChannelView) {
        if super::SCENE_TOPICS[..2].contains(&channel.topic()) {
            self.static_request.store(true, Ordering::SeqCst);
        }
        let mut s = self.state.lock().expect("not poisoned");
        s.0 += 1;
        s.1 = Some(Instant::now());
        self.changed.notify_all();
    }
}

/// A running server; its channels live in their own [`Context`], so it serves
/// nsbsim's topics and nothing else.
pub struct LiveServer {
    context: Arc<Context>,
    handle: Mutex<Option<WebSocketServerHandle>>,
    addr: SocketAddr,
    subscriptions: Arc<Subscriptions>,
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
    /// serving on a background runtime.
    pub fn start(addr: SocketAddr) -> Result<LiveServer, LiveError> {
        let context = Context::new();
        let subscriptions = Arc::new(Subscriptions::default());
        let host = match addr {
            SocketAddr::V4(a) => a.ip().to_string(),
            SocketAddr::V6(a) => format!("[{}]", a.ip()),
        };
        let handle = WebSocketServer::new()
            .name(format!("nsbsim {}", env!("CARGO_PKG_VERSION")))
            .bind(host, addr.port())
            .context(&context)
            .listener(subscriptions.clone())
            .start_blocking()
            .map_err(|e| LiveError {
                addr,
                message: e.to_string(),
            })?;
        let bound = SocketAddr::new(addr.ip(), handle.port());
        Ok(LiveServer {
            context,
            handle: Mutex::new(Some(handle)),
            addr: bound,
            subscriptions,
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
        self.handle
            .lock()
            .expect("not poisoned")
            .as_ref()
            .map_or(0, |h| h.client_count())
    }

    /// Blocks until a client has subscribed to a channel (and no further
    /// subscription came for `SUBSCRIBE_SETTLE`), or until `stop()` says to
    /// give up (polled every 50 ms). Returns whether a client subscribed.
    pub fn wait_for_subscriber(&self, stop: &dyn Fn() -> bool) -> bool {
        let mut state = self.subscriptions.state.lock().expect("not poisoned");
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
            state = self
                .subscriptions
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
        let Some(handle) = self.handle.lock().expect("not poisoned").take() else {
            return;
        };
        let shutdown = handle.stop();
        let (done, wait) = std::sync::mpsc::channel();
        std::thread::spawn(move || {
            shutdown.wait_blocking();
            let _ = done.send(());
        });
        let _ = wait.recv_timeout(Duration::from_secs(2));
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
    subscriptions: Arc<Subscriptions>,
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
            subscriptions: server.subscriptions.clone(),
        }
    }

    /// Whether a client subscribed to the fixed obstacles or their rings
    /// since the last call (`SCENE_TOPICS[..2]`, which the file has once).
    pub(crate) fn take_static_request(&self) -> bool {
        self.subscriptions
            .static_request
            .swap(false, Ordering::SeqCst)
    }

    /// Sends `payload` (the bytes the log wrote) at `log_time` to every
    /// client subscribed to the log channel `id`; nothing when none is.
    #[inline]
    pub(crate) fn publish(&self, id: u16, log_time: u64, payload: &[u8]) {
        if let Some(Some(c)) = self.by_id.get(usize::from(id)) {
            if c.has_sinks() {
                c.log_with_meta(payload, PartialMetadata::with_log_time(log_time));
            }
        }
    }
}
