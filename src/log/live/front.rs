//! The live view's front door: the address `--live` binds. The `foxglove`
//! crate's server (0.30) has no cap on clients and bounds each client's queue
//! by a count of messages (1024), not bytes, so a client that subscribes and
//! never reads holds 1024 of the run's largest messages (77 MB each on a
//! swarm). Its `on_client_connect` names no client, and nothing in its API
//! disconnects one. So the crate's server listens on a loopback port of its
//! own, and this front accepts the connections: it refuses the one past
//! `max_clients` (HTTP 503) and relays every other, byte for byte, with a
//! queue of its own bounded in bytes; a client whose unread bytes pass the
//! bound is disconnected. The relay reads the crate's socket as fast as it
//! writes, so the crate's own queue stays near empty.

use std::collections::{HashMap, VecDeque};
use std::io::{self, Read, Write};
use std::net::{Shutdown, SocketAddr, TcpListener, TcpStream};
use std::sync::atomic::{AtomicBool, AtomicU64, AtomicUsize, Ordering};
use std::sync::{Arc, Condvar, Mutex};
use std::thread;
use std::time::{Duration, Instant};

/// How much the relay reads from the crate's socket at once.
const READ_BYTES: usize = 64 << 10;
/// How long a refused client has to send its request (read first, so the
/// kernel does not answer the 503 with a reset over unread bytes).
const REFUSE_READ: Duration = Duration::from_secs(2);
/// At most this many refusals are answered at once; more are just closed.
const REFUSING_MAX: usize = 16;
/// On stop, clients have this long to take what is queued before they are cut.
const STOP_GRACE: Duration = Duration::from_millis(500);

/// What `--live-max-clients` and `--live-backlog` set.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct LiveLimits {
    /// Clients connected at once; the next one is refused.
    pub max_clients: usize,
    /// Bytes queued for one client and not yet taken by it; past this
    /// (or twice the largest message sent, if that is larger) it is disconnected.
    pub backlog_bytes: usize,
}

/// `--live-max-clients` by default.
pub const DEFAULT_MAX_CLIENTS: usize = 8;
/// `--live-backlog` by default, MiB.
pub const DEFAULT_BACKLOG_MIB: usize = 64;

impl Default for LiveLimits {
    fn default() -> Self {
        LiveLimits {
            max_clients: DEFAULT_MAX_CLIENTS,
            backlog_bytes: DEFAULT_BACKLOG_MIB << 20,
        }
    }
}

/// What the front tells the run: warnings (already on stderr) for `/events`,
/// and the largest message published, which widens the backlog bound.
#[derive(Default)]
pub(super) struct Notices {
    pending: Mutex<Vec<String>>,
    pub(super) largest_message: AtomicUsize,
}

impl Notices {
    fn warn(&self, message: String) {
        eprintln!("warning: live: {message}");
        self.pending.lock().expect("not poisoned").push(message);
    }

    pub(super) fn take(&self) -> Vec<String> {
        std::mem::take(&mut *self.pending.lock().expect("not poisoned"))
    }
}

/// The front's shared state.
struct State {
    upstream: SocketAddr,
    limits: LiveLimits,
    notices: Arc<Notices>,
    stop: AtomicBool,
    active: AtomicUsize,
    refusing: AtomicUsize,
    next_id: AtomicU64,
    /// Every relayed client's socket, to cut on stop.
    clients: Mutex<HashMap<u64, TcpStream>>,
    /// Refusals not yet warned about (one warning a second at most).
    refused_quiet: Mutex<(u64, Option<Instant>)>,
}

pub(super) struct Front {
    addr: SocketAddr,
    state: Arc<State>,
    accept: Option<thread::JoinHandle<()>>,
}

impl Front {
    /// Binds `addr` and relays to the crate's server at `upstream`.
    pub(super) fn start(
        addr: SocketAddr,
        upstream: SocketAddr,
        limits: LiveLimits,
        notices: Arc<Notices>,
    ) -> io::Result<Front> {
        let listener = TcpListener::bind(addr)?;
        listener.set_nonblocking(true)?;
        let bound = listener.local_addr()?;
        let state = Arc::new(State {
            upstream,
            limits,
            notices,
            stop: AtomicBool::new(false),
            active: AtomicUsize::new(0),
            refusing: AtomicUsize::new(0),
            next_id: AtomicU64::new(0),
            clients: Mutex::new(HashMap::new()),
            refused_quiet: Mutex::new((0, None)),
        });
        let s = state.clone();
        let accept = thread::Builder::new()
            .name("nsbsim-live-accept".into())
            .spawn(move || accept_loop(&listener, &s))?;
        Ok(Front {
            addr: bound,
            state,
            accept: Some(accept),
        })
    }

    pub(super) fn addr(&self) -> SocketAddr {
        self.addr
    }

    /// Clients relayed now.
    pub(super) fn active(&self) -> usize {
        self.state.active.load(Ordering::SeqCst)
    }

    /// Stops accepting, gives clients [`STOP_GRACE`] to take their queues
    /// (the crate's server, stopped first, sent them a Close), then cuts the rest.
    pub(super) fn stop(&mut self) {
        self.state.stop.store(true, Ordering::SeqCst);
        if let Some(t) = self.accept.take() {
            let _ = t.join();
        }
        let until = Instant::now() + STOP_GRACE;
        while self.active() > 0 && Instant::now() < until {
            thread::sleep(Duration::from_millis(10));
        }
        for s in self.state.clients.lock().expect("not poisoned").values() {
            let _ = s.shutdown(Shutdown::Both);
        }
    }
}

impl Drop for Front {
    fn drop(&mut self) {
        self.stop();
    }
}

fn accept_loop(listener: &TcpListener, state: &Arc<State>) {
    while !state.stop.load(Ordering::SeqCst) {
        match listener.accept() {
            Ok((client, peer)) => admit(client, peer, state),
            Err(e) if e.kind() == io::ErrorKind::WouldBlock => {
                thread::sleep(Duration::from_millis(10));
            }
            // Out of descriptors and the like: wait, do not spin.
            Err(_) => thread::sleep(Duration::from_millis(50)),
        }
    }
}

/// Relays `client`, or refuses it when `max_clients` are connected. Only
/// this thread adds clients, so the count cannot pass the cap.
fn admit(client: TcpStream, peer: SocketAddr, state: &Arc<State>) {
    if client.set_nonblocking(false).is_err() {
        return;
    }
    let max = state.limits.max_clients;
    if state.active.load(Ordering::SeqCst) >= max {
        warn_refused(state, peer);
        if state.refusing.fetch_add(1, Ordering::SeqCst) < REFUSING_MAX {
            let s = state.clone();
            let spawned = thread::Builder::new()
                .name("nsbsim-live-refuse".into())
                .spawn(move || {
                    refuse(client, max);
                    s.refusing.fetch_sub(1, Ordering::SeqCst);
                });
            if spawned.is_err() {
                state.refusing.fetch_sub(1, Ordering::SeqCst);
            }
        } else {
            state.refusing.fetch_sub(1, Ordering::SeqCst);
        }
        return;
    }
    let id = state.next_id.fetch_add(1, Ordering::SeqCst);
    let Ok(registered) = client.try_clone() else {
        return;
    };
    state
        .clients
        .lock()
        .expect("not poisoned")
        .insert(id, registered);
    state.active.fetch_add(1, Ordering::SeqCst);
    let s = state.clone();
    let spawned = thread::Builder::new()
        .name("nsbsim-live-relay".into())
        .spawn(move || {
            relay(client, peer, &s);
            s.clients.lock().expect("not poisoned").remove(&id);
            s.active.fetch_sub(1, Ordering::SeqCst);
        });
    if spawned.is_err() {
        state.clients.lock().expect("not poisoned").remove(&id);
        state.active.fetch_sub(1, Ordering::SeqCst);
    }
}

/// One warning a second at most, however many clients knock.
fn warn_refused(state: &State, peer: SocketAddr) {
    let mut quiet = state.refused_quiet.lock().expect("not poisoned");
    let max = state.limits.max_clients;
    if quiet
        .1
        .is_some_and(|last| last.elapsed() < Duration::from_secs(1))
    {
        quiet.0 += 1;
        return;
    }
    let more = match quiet.0 {
        0 => String::new(),
        n => format!(" ({n} more refused since the last warning)"),
    };
    *quiet = (0, Some(Instant::now()));
    state.notices.warn(format!(
        "refused the client at {peer}: {max} clients are watching already (--live-max-clients {max}){more}"
    ));
}

/// Reads the request (briefly), answers 503 and closes.
fn refuse(mut client: TcpStream, max: usize) {
    let _ = client.set_read_timeout(Some(REFUSE_READ));
    let mut request = Vec::new();
    let mut buf = [0u8; 1024];
    while request.len() < 16 << 10 && !request.windows(4).any(|w| w == b"\r\n\r\n") {
        match client.read(&mut buf) {
            Ok(0) | Err(_) => break,
            Ok(n) => request.extend_from_slice(&buf[..n]),
        }
    }
    let body = format!("nsbsim: {max} clients are watching already (--live-max-clients {max})\n");
    let response = format!(
        "HTTP/1.1 503 Service Unavailable\r\nContent-Type: text/plain\r\nContent-Length: {}\r\nConnection: close\r\n\r\n{body}",
        body.len()
    );
    let _ = client.write_all(response.as_bytes());
    let _ = client.shutdown(Shutdown::Write);
}

/// The bytes read from the crate's server and not yet written to the client.
#[derive(Default)]
struct Queue {
    state: Mutex<(VecDeque<Vec<u8>>, usize, bool)>,
    ready: Condvar,
}

/// Relays one client until either side closes or the client falls a whole
/// backlog behind. Three threads: client → server (requests), server →
/// queue, queue → client (this one).
fn relay(client: TcpStream, peer: SocketAddr, state: &Arc<State>) {
    let Ok(server) = TcpStream::connect(state.upstream) else {
        let _ = client.shutdown(Shutdown::Both);
        return;
    };
    let _ = server.set_nodelay(true);
    let _ = client.set_nodelay(true);
    let (Ok(client_in), Ok(server_out), Ok(server_in), Ok(client_cut)) = (
        client.try_clone(),
        server.try_clone(),
        server.try_clone(),
        client.try_clone(),
    ) else {
        let _ = client.shutdown(Shutdown::Both);
        return;
    };
    let cut = move || {
        let _ = client_cut.shutdown(Shutdown::Both);
        let _ = server.shutdown(Shutdown::Both);
    };
    let cut = Arc::new(cut);
    let queue = Arc::new(Queue::default());
    let requests = {
        let cut = cut.clone();
        thread::spawn(move || {
            let (mut from, mut to) = (client_in, server_out);
            let _ = io::copy(&mut from, &mut to);
            cut();
        })
    };
    let replies = {
        let (cut, queue, state) = (cut.clone(), queue.clone(), state.clone());
        thread::spawn(move || {
            // At the server's end, `drain` writes what is queued, then cuts.
            if fill(server_in, &queue, &state, peer) {
                cut();
            }
        })
    };
    drain(client, &queue);
    cut();
    let _ = requests.join();
    let _ = replies.join();
}

/// Server → queue; stops (and closes the queue) at the server's end or when
/// the client is a backlog behind (then returns true).
fn fill(mut server: TcpStream, queue: &Queue, state: &State, peer: SocketAddr) -> bool {
    let mut overflowed = false;
    let mut buf = vec![0u8; READ_BYTES];
    loop {
        let n = match server.read(&mut buf) {
            Ok(0) | Err(_) => break,
            Ok(n) => n,
        };
        let bound = state
            .limits
            .backlog_bytes
            .max(2 * state.notices.largest_message.load(Ordering::Relaxed));
        let mut q = queue.state.lock().expect("not poisoned");
        if q.2 {
            break;
        }
        q.0.push_back(buf[..n].to_vec());
        q.1 += n;
        queue.ready.notify_one();
        if q.1 > bound {
            let queued = q.1;
            drop(q);
            state.notices.warn(format!(
                "disconnected the client at {peer}: {:.1} MiB queued and not read (bound {:.1} MiB, --live-backlog)",
                queued as f64 / f64::from(1 << 20),
                bound as f64 / f64::from(1 << 20)
            ));
            overflowed = true;
            break;
        }
    }
    queue.state.lock().expect("not poisoned").2 = true;
    queue.ready.notify_all();
    overflowed
}

/// Queue → client, until the queue is closed and empty or a write fails.
fn drain(mut client: TcpStream, queue: &Queue) {
    loop {
        let chunk = {
            let mut q = queue.state.lock().expect("not poisoned");
            loop {
                if let Some(c) = q.0.pop_front() {
                    q.1 -= c.len();
                    break Some(c);
                }
                if q.2 {
                    break None;
                }
                q = queue.ready.wait(q).expect("not poisoned");
            }
        };
        let Some(chunk) = chunk else {
            return;
        };
        if client.write_all(&chunk).is_err() {
            queue.state.lock().expect("not poisoned").2 = true;
            return;
        }
    }
}
