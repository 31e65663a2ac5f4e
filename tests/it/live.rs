//! `nsbsim run --live`: a real WebSocket client (tungstenite) watches a run and
//! gets the log's messages. Loopback only.
//!
//! The `foxglove` crate's server (0.30) negotiates `foxglove.sdk.v1` (and
//! `v1.1`), the renamed `foxglove.websocket.v1`: the same JSON control
//! messages and binary Message Data frames, schemas inline in `advertise`. It
//! answers a client offering only `foxglove.websocket.v1` with 400.

use std::collections::HashMap;
use std::io::{BufRead, BufReader};
use std::net::TcpStream;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use nsbsim::log::raw::read_raw;
use nsbsim::log::read_log;
use prost_reflect::{DescriptorPool, DynamicMessage};
use serde_json::{json, Value};
use tungstenite::client::IntoClientRequest;
use tungstenite::stream::MaybeTlsStream;
use tungstenite::{Message, WebSocket};

/// Schemas inline in `advertise` (v1.1 would send them once in a schema table).
const SUBPROTOCOL: &str = "foxglove.sdk.v1";
const BIN: &str = env!("CARGO_BIN_EXE_nsbsim");

fn world() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("worlds/paper-formation.toml")
}

/// A run that is killed if the test fails before it ends.
struct Run(Child);

impl Drop for Run {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

/// Starts `nsbsim run --live 127.0.0.1:0 …` and returns it with the address it serves.
fn start(log: &Path, extra: &[&str]) -> (Run, String) {
    start_world(&world(), log, extra)
}

/// [`start`] on another world.
fn start_world(world: &Path, log: &Path, extra: &[&str]) -> (Run, String) {
    let mut child = Command::new(BIN)
        .args([
            "run",
            world.to_str().unwrap(),
            "--live",
            "127.0.0.1:0",
            "-o",
        ])
        .arg(log)
        .args(extra)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut stderr = BufReader::new(child.stderr.take().unwrap());
    let mut line = String::new();
    let url = loop {
        line.clear();
        assert!(stderr.read_line(&mut line).unwrap() > 0, "no live: line");
        if let Some(rest) = line.strip_prefix("live: ") {
            break rest.split_whitespace().next().unwrap().to_string();
        }
    };
    assert!(url.starts_with("ws://127.0.0.1:"), "{url}");
    // Keep draining stderr so the run never blocks on it.
    std::thread::spawn(move || std::io::copy(&mut stderr, &mut std::io::sink()));
    (Run(child), url)
}

type Ws = WebSocket<MaybeTlsStream<TcpStream>>;

struct Channel {
    topic: String,
    schema_name: String,
    schema: Vec<u8>,
}

struct LiveClient {
    ws: Ws,
    channels: HashMap<u64, Channel>,
    /// Subscription id → channel id.
    subscriptions: HashMap<u32, u64>,
    subscribe_msg: Option<String>,
    /// The server's Time messages (simulated time, ns), in arrival order.
    times: Vec<u64>,
}

/// One data message: topic, log time, payload.
type Received = (String, u64, Vec<u8>);

impl LiveClient {
    fn connect(url: &str) -> LiveClient {
        let mut request = url.into_client_request().unwrap();
        request
            .headers_mut()
            .insert("Sec-WebSocket-Protocol", SUBPROTOCOL.parse().unwrap());
        let (ws, response) = tungstenite::connect(request).expect("connects");
        assert_eq!(response.headers()["Sec-WebSocket-Protocol"], SUBPROTOCOL);
        if let MaybeTlsStream::Plain(s) = ws.get_ref() {
            s.set_read_timeout(Some(Duration::from_secs(20))).unwrap();
        }
        LiveClient {
            ws,
            channels: HashMap::new(),
            subscriptions: HashMap::new(),
            subscribe_msg: None,
            times: Vec::new(),
        }
    }

    /// Reads `serverInfo`, then `advertise` messages until every topic is known.
    fn handshake(&mut self, topics: &[&str]) -> Value {
        let info = self.next_text();
        assert_eq!(info["op"], "serverInfo", "{info}");
        while !topics
            .iter()
            .all(|t| self.channels.values().any(|c| c.topic == *t))
        {
            let msg = self.next_text();
            if msg["op"] != "advertise" {
                continue;
            }
            for c in msg["channels"].as_array().unwrap() {
                assert_eq!(c["encoding"], "protobuf");
                assert_eq!(c["schemaEncoding"], "protobuf");
                self.channels.insert(
                    c["id"].as_u64().unwrap(),
                    Channel {
                        topic: c["topic"].as_str().unwrap().to_string(),
                        schema_name: c["schemaName"].as_str().unwrap().to_string(),
                        schema: base64(c["schema"].as_str().unwrap()),
                    },
                );
            }
        }
        info
    }

    fn next_text(&mut self) -> Value {
        loop {
            match self.ws.read().expect("the server talks") {
                Message::Text(t) => return serde_json::from_str(&t).unwrap(),
                Message::Binary(_) | Message::Ping(_) | Message::Pong(_) => {}
                m => panic!("unexpected {m:?}"),
            }
        }
    }

    fn subscribe(&mut self, topics: &[&str]) {
        let mut subs = Vec::new();
        for (i, topic) in topics.iter().enumerate() {
            let (&id, _) = self
                .channels
                .iter()
                .find(|(_, c)| c.topic == *topic)
                .unwrap();
            let sub = i as u32 + 1;
            self.subscriptions.insert(sub, id);
            subs.push(json!({"id": sub, "channelId": id}));
        }
        let msg = json!({"op": "subscribe", "subscriptions": subs}).to_string();
        self.subscribe_msg = Some(msg.clone());
        self.ws.send(Message::text(msg)).unwrap();
    }

    /// The next data message, or `None` once the server closed the connection.
    fn next_data(&mut self) -> Option<Received> {
        loop {
            match self.ws.read() {
                Ok(Message::Binary(b)) if b[0] == 0x02 => {
                    // Time: opcode, then the server's time (u64 ns).
                    assert_eq!(b.len(), 9, "a Time message");
                    self.times
                        .push(u64::from_le_bytes(b[1..9].try_into().unwrap()));
                }
                Ok(Message::Binary(b)) => {
                    assert_eq!(b[0], 0x01, "opcode Message Data");
                    let sub = u32::from_le_bytes(b[1..5].try_into().unwrap());
                    let log_time = u64::from_le_bytes(b[5..13].try_into().unwrap());
                    let topic = self.channels[&self.subscriptions[&sub]].topic.clone();
                    return Some((topic, log_time, b[13..].to_vec()));
                }
                Ok(Message::Close(_)) | Err(_) => return None,
                Ok(Message::Text(t)) => {
                    // The SDK (0.30) sends `advertise` before it records the
                    // channel for the client, so a subscribe that answers it
                    // very fast can be refused; a client subscribes again.
                    if t.contains("Unknown channel ID") {
                        let again = self.subscribe_msg.clone().unwrap();
                        self.ws.send(Message::text(again)).unwrap();
                    } else {
                        eprintln!("server says: {}", &t[..t.len().min(200)]);
                    }
                }
                Ok(_) => {}
            }
        }
    }

    fn schema_of(&self, topic: &str) -> &Channel {
        self.channels.values().find(|c| c.topic == topic).unwrap()
    }
}

fn base64(s: &str) -> Vec<u8> {
    const A: &[u8] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    let mut out = Vec::new();
    let (mut acc, mut bits) = (0u32, 0);
    for c in s.bytes().filter(|&c| c != b'=') {
        let v = A.iter().position(|&a| a == c).expect("base64") as u32;
        acc = (acc << 6) | v;
        bits += 6;
        if bits >= 8 {
            bits -= 8;
            out.push((acc >> bits) as u8);
            acc &= (1 << bits) - 1;
        }
    }
    out
}

/// The log's messages on `topic`, in order: (log time, payload).
fn logged(log: &Path, topic: &str) -> Vec<(u64, Vec<u8>)> {
    let raw = read_raw(log).unwrap();
    raw.messages
        .iter()
        .filter(|(h, _)| raw.topic(h.channel_id) == topic)
        .map(|(h, d)| (h.log_time, d.clone()))
        .collect()
}

/// What a client received on `topic` is the log's stream from t = 0 on, byte
/// for byte and with the same log times, without a gap (the tail may be cut
/// by the server closing): returns how many arrived.
fn same_as_log(received: &[Received], log: &Path, topic: &str) -> usize {
    same_as_log_from(received, log, topic, true)
}

/// The same, for a client that may have subscribed after t = 0 (`from_start`
/// false): its stream is a gap-free run of the log's from its first message.
fn same_as_log_from(received: &[Received], log: &Path, topic: &str, from_start: bool) -> usize {
    let want = logged(log, topic);
    let got: Vec<(u64, Vec<u8>)> = received
        .iter()
        .filter(|(t, ..)| t == topic)
        .map(|(_, lt, d)| (*lt, d.clone()))
        .collect();
    assert!(!got.is_empty(), "nothing on {topic}");
    let skip = if from_start {
        0
    } else {
        want.iter()
            .position(|w| w.0 == got[0].0)
            .expect("the first message received is in the log")
    };
    let want = &want[skip..];
    assert!(got.len() <= want.len());
    for (i, (g, w)) in got.iter().zip(want).enumerate() {
        assert_eq!(g.0, w.0, "{topic} message {i}: log time");
        assert!(g.1 == w.1, "{topic} message {i} (t = {} ns): bytes", g.0);
    }
    got.len()
}

#[test]
fn a_client_gets_the_logs_messages_with_the_advertised_schemas() {
    let dir = tempfile::tempdir().unwrap();
    let log = dir.path().join("live.mcap");
    let (mut child, url) = start(
        &log,
        &["--duration", "1", "--realtime", "2", "--wait-for-client"],
    );
    let mut client = LiveClient::connect(&url);
    let scene_topics = nsbsim::log::SCENE_TOPICS;
    let mut topics = vec!["/agents", "/controller", "/metrics", "/events", "/summary"];
    topics.extend(scene_topics);
    let info = client.handshake(&topics);
    assert!(
        info["name"].as_str().unwrap().starts_with("nsbsim"),
        "{info}"
    );
    // The law's own values, with the schema the log built from its names.
    let mut subscribed = vec!["/agents", "/controller"];
    subscribed.extend(scene_topics);
    client.subscribe(&subscribed);
    let mut received = Vec::new();
    while let Some(m) = client.next_data() {
        received.push(m);
    }
    let status = child.0.wait().unwrap();
    assert_eq!(status.code(), Some(0));

    // The advertised schemas are the log's.
    let raw = read_raw(&log).unwrap();
    for topic in subscribed.iter().copied() {
        let c = client.schema_of(topic);
        let channel = raw.channels.iter().find(|ch| ch.topic == topic).unwrap();
        let schema = raw
            .schemas
            .iter()
            .find(|s| s.id == channel.schema_id)
            .unwrap();
        assert_eq!(c.schema_name, schema.name);
        assert!(c.schema == schema.data, "{topic}: schema bytes");
    }

    // Every message (from t = 0: the run waited) equals the log's at its log time.
    let agents = same_as_log(&received, &log, "/agents");
    let controller = same_as_log(&received, &log, "/controller");
    // (No moving obstacle in this world: nothing on that topic, in the log or live.)
    let scene: usize = scene_topics
        .iter()
        .filter(|topic| !logged(&log, topic).is_empty())
        .map(|topic| same_as_log(&received, &log, topic))
        .sum();
    let data = read_log(&log).unwrap();
    assert!(
        agents * 10 >= data.agents.len() * 9,
        "{agents} of {}",
        data.agents.len()
    );
    let law = data.controller.as_ref().expect("the NSB law logs values");
    assert!(
        controller * 10 >= law.ticks.len() * 9,
        "{controller} of {}",
        law.ticks.len()
    );
    assert!(
        scene * 10 >= data.scene.len() * 9,
        "{scene} of {}",
        data.scene.len()
    );

    // …and decodes with the advertised schema to what the log says.
    let c = client.schema_of("/agents");
    let pool = DescriptorPool::decode(c.schema.as_slice()).unwrap();
    let desc = pool.get_message_by_name(&c.schema_name).unwrap();
    for ((_, log_time, payload), logged) in received
        .iter()
        .filter(|(t, ..)| t == "/agents")
        .zip(&data.agents)
    {
        let msg = DynamicMessage::decode(desc.clone(), payload.as_slice()).unwrap();
        let t = msg.get_field_by_name("t").unwrap().as_f64().unwrap();
        assert_eq!(t, logged.t);
        assert_eq!(*log_time, nsbsim::log::nanos(t));
        let agents = msg.get_field_by_name("agents").unwrap();
        assert_eq!(agents.as_list().unwrap().len(), logged.agents.len());
    }
    let c = client.schema_of("/scene/agents");
    let pool = DescriptorPool::decode(c.schema.as_slice()).unwrap();
    let desc = pool.get_message_by_name(&c.schema_name).unwrap();
    let (_, _, first) = received
        .iter()
        .find(|(t, ..)| t == "/scene/agents")
        .unwrap();
    let scene = DynamicMessage::decode(desc, first.as_slice()).unwrap();
    assert!(!scene
        .get_field_by_name("entities")
        .unwrap()
        .as_list()
        .unwrap()
        .is_empty());
}

#[test]
fn two_clients_each_get_the_stream_and_one_leaving_does_not_stop_the_run() {
    let dir = tempfile::tempdir().unwrap();
    let log = dir.path().join("two.mcap");
    let (mut child, url) = start(
        &log,
        &["--duration", "1.5", "--realtime", "1", "--wait-for-client"],
    );
    let started = Instant::now();
    let mut clients: Vec<LiveClient> = (0..3).map(|_| LiveClient::connect(&url)).collect();
    for c in &mut clients {
        c.handshake(&["/agents"]);
        c.subscribe(&["/agents"]);
    }
    // The third leaves after a few messages, without a close handshake.
    let leaver = clients.pop().unwrap();
    let mut leaver = leaver;
    for _ in 0..5 {
        leaver.next_data().expect("data before leaving");
    }
    drop(leaver);
    let handles: Vec<_> = clients
        .into_iter()
        .map(|mut c| {
            std::thread::spawn(move || {
                let mut got = Vec::new();
                while let Some(m) = c.next_data() {
                    got.push(m);
                }
                got
            })
        })
        .collect();
    let status = child.0.wait().unwrap();
    let wall = started.elapsed().as_secs_f64();
    assert_eq!(status.code(), Some(0));
    assert!(wall < 6.0, "a 1.5 s run at real time took {wall} s");
    let total = read_log(&log).unwrap().agents.len();
    for (i, h) in handles.into_iter().enumerate() {
        let got = h.join().unwrap();
        // The run waited for the first client only; the second may join a little later.
        let n = same_as_log_from(&got, &log, "/agents", i == 0);
        assert!(n * 10 >= total * 8, "client {i}: {n} of {total}");
    }
}

#[test]
fn ctrl_c_with_a_client_connected_still_finishes_the_log() {
    let dir = tempfile::tempdir().unwrap();
    let log = dir.path().join("int.mcap");
    let (mut child, url) = start(&log, &["--duration", "1000", "--realtime", "1"]);
    let mut client = LiveClient::connect(&url);
    client.handshake(&["/agents"]);
    client.subscribe(&["/agents"]);
    for i in 0..20 {
        client
            .next_data()
            .unwrap_or_else(|| panic!("data message {i}"));
    }
    // SAFETY: signalling our own child.
    assert_eq!(
        unsafe { libc::kill(child.0.id() as libc::pid_t, libc::SIGINT) },
        0
    );
    assert_eq!(child.0.wait().unwrap().code(), Some(130));
    let data = read_log(&log).unwrap();
    assert!(data.truncated.is_none(), "{:?}", data.truncated);
    let summary = data.summary.unwrap();
    assert!(!summary.completed);
    assert!(summary.stop_reason.unwrap().contains("SIGINT received"));
}

#[test]
fn a_log_written_while_live_has_the_same_messages_as_a_plain_run() {
    let dir = tempfile::tempdir().unwrap();
    let plain = dir.path().join("plain.mcap");
    let out = Command::new(BIN)
        .args(["run", world().to_str().unwrap(), "--duration", "1", "-o"])
        .arg(&plain)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(0));
    let live = dir.path().join("live.mcap");
    let (mut child, _url) = start(&live, &["--duration", "1", "--realtime", "0"]);
    assert_eq!(child.0.wait().unwrap().code(), Some(0));
    let (a, b) = (read_raw(&plain).unwrap(), read_raw(&live).unwrap());
    assert_eq!(a.messages, b.messages);
}

#[test]
fn a_client_that_connects_late_still_gets_the_fixed_obstacles() {
    let dir = tempfile::tempdir().unwrap();
    let log = dir.path().join("late.mcap");
    let obstacles = Path::new(env!("CARGO_MANIFEST_DIR")).join("worlds/paper-obstacles.toml");
    let (mut child, url) = start_world(&obstacles, &log, &["--duration", "3", "--realtime", "1"]);
    // Connect after the first scene update (t = 0) has gone out, with half the run to go.
    std::thread::sleep(Duration::from_millis(1500));
    let mut client = LiveClient::connect(&url);
    client.handshake(&["/scene/obstacles", "/scene/rings", "/scene/agents"]);
    client.subscribe(&["/scene/obstacles", "/scene/rings"]);
    let mut got = Vec::new();
    while let Some(m) = client.next_data() {
        got.push(m);
    }
    assert_eq!(child.0.wait().unwrap().code(), Some(0));
    // The file has them once, at t = 0; the late client got the same bytes
    // again, at a later log time.
    for topic in ["/scene/obstacles", "/scene/rings"] {
        let logged = logged(&log, topic);
        assert_eq!(logged.len(), 1, "{topic} in the file");
        let resent: Vec<_> = got.iter().filter(|(t, ..)| t == topic).collect();
        assert!(!resent.is_empty(), "{topic}: nothing for a late client");
        // Once per subscription, not over and over.
        assert!(resent.len() <= 2, "{topic}: sent {} times", resent.len());
        for (_, log_time, bytes) in resent {
            assert!(*log_time > 0, "{topic}: {log_time}");
            assert!(*bytes == logged[0].1, "{topic}: not the file's message");
        }
    }
}

/// Connects with the SDK's subprotocol; the server's HTTP answer on refusal.
fn try_connect(url: &str) -> Result<LiveClient, u16> {
    let mut request = url.into_client_request().unwrap();
    request
        .headers_mut()
        .insert("Sec-WebSocket-Protocol", SUBPROTOCOL.parse().unwrap());
    match tungstenite::connect(request) {
        Ok((ws, _)) => {
            if let MaybeTlsStream::Plain(s) = ws.get_ref() {
                s.set_read_timeout(Some(Duration::from_secs(20))).unwrap();
            }
            Ok(LiveClient {
                ws,
                channels: HashMap::new(),
                subscriptions: HashMap::new(),
                subscribe_msg: None,
                times: Vec::new(),
            })
        }
        Err(tungstenite::Error::Http(response)) => Err(response.status().as_u16()),
        Err(e) => panic!("neither served nor refused: {e}"),
    }
}

/// [`start_world`], keeping stderr's lines (for the warnings).
fn start_keeping_stderr(
    world: &Path,
    log: &Path,
    extra: &[&str],
) -> (Run, String, std::sync::mpsc::Receiver<String>) {
    let mut child = Command::new(BIN)
        .args([
            "run",
            world.to_str().unwrap(),
            "--live",
            "127.0.0.1:0",
            "-o",
        ])
        .arg(log)
        .args(extra)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut stderr = BufReader::new(child.stderr.take().unwrap());
    let mut line = String::new();
    let url = loop {
        line.clear();
        assert!(stderr.read_line(&mut line).unwrap() > 0, "no live: line");
        if let Some(rest) = line.strip_prefix("live: ") {
            break rest.split_whitespace().next().unwrap().to_string();
        }
    };
    let (tx, rx) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        for l in stderr.lines().map_while(Result::ok) {
            let _ = tx.send(l);
        }
    });
    (Run(child), url, rx)
}

/// Resident memory of a process, bytes (Linux).
fn rss(pid: u32) -> Option<u64> {
    let status = std::fs::read_to_string(format!("/proc/{pid}/status")).ok()?;
    let line = status.lines().find(|l| l.starts_with("VmRSS:"))?;
    let kb: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb * 1024)
}

#[test]
fn clients_that_never_read_are_cut_at_the_backlog_and_one_past_the_cap_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let log = dir.path().join("slow.mcap");
    let swarm = Path::new(env!("CARGO_MANIFEST_DIR")).join("worlds/swarm-1k.toml");
    let (mut child, url, stderr) = start_keeping_stderr(
        &swarm,
        &log,
        &[
            "--duration",
            "20",
            "--realtime",
            "0",
            "--wait-for-client",
            "--live-max-clients",
            "3",
            "--live-backlog",
            "4",
        ],
    );
    let pid = child.0.id();
    let before = rss(pid).unwrap();
    // Three clients subscribe to everything and never read a byte.
    let mut topics = vec!["/agents", "/metrics", "/events"];
    topics.extend(nsbsim::log::SCENE_TOPICS);
    let mut idle: Vec<LiveClient> = (0..3)
        .map(|i| try_connect(&url).unwrap_or_else(|s| panic!("client {i}: HTTP {s}")))
        .collect();
    for c in &mut idle {
        c.handshake(&topics);
        c.subscribe(&topics);
    }
    // The fourth is refused while they are connected.
    match try_connect(&url) {
        Err(status) => assert_eq!(status, 503),
        Ok(_) => panic!("a fourth client was served with --live-max-clients 3"),
    }
    // Watch the server's memory while the idle clients fall behind.
    let mut peak = 0;
    let started = Instant::now();
    while child.0.try_wait().unwrap().is_none() && started.elapsed() < Duration::from_secs(120) {
        peak = peak.max(rss(pid).unwrap_or(0));
        std::thread::sleep(Duration::from_millis(20));
    }
    assert_eq!(child.0.wait().unwrap().code(), Some(0));
    let lines: Vec<String> = stderr.try_iter().collect();
    let cut: Vec<&String> = lines
        .iter()
        .filter(|l| l.contains("warning: live: disconnected the client"))
        .collect();
    assert_eq!(cut.len(), 3, "stderr:\n{}", lines.join("\n"));
    assert!(
        lines
            .iter()
            .any(|l| l.contains("warning: live: refused the client")),
        "stderr:\n{}",
        lines.join("\n")
    );
    // The log's /events says so too.
    let data = read_log(&log).unwrap();
    let events: Vec<String> = data
        .events
        .iter()
        .map(|r| foxglove::Decode::decode(r.data.as_slice()).unwrap())
        .filter(|e: &foxglove::messages::Log| e.name == "nsbsim.live")
        .map(|e| e.message)
        .collect();
    assert_eq!(events.len(), 4, "{events:?}");
    // Three clients' backlogs of 4 MiB (each at most twice the largest
    // message, ~0.2 MB here) are 12 MiB; without the bound each held 1024
    // messages (~100 MiB apiece on this world).
    let grown = peak.saturating_sub(before);
    eprintln!("server RSS: {before} B before, peak {peak} B (+{grown} B)");
    assert!(grown < 150 << 20, "the server grew by {grown} B");
    drop(idle);
}

#[test]
fn the_server_keeps_simulated_time_so_plots_follow_the_file_at_any_realtime() {
    let dir = tempfile::tempdir().unwrap();
    let log = dir.path().join("time.mcap");
    let (mut child, url) = start(
        &log,
        &["--duration", "4", "--realtime", "4", "--wait-for-client"],
    );
    let mut client = LiveClient::connect(&url);
    let info = client.handshake(&["/agents"]);
    let caps: Vec<&str> = info["capabilities"]
        .as_array()
        .unwrap_or_else(|| panic!("no capabilities: {info}"))
        .iter()
        .map(|c| c.as_str().unwrap())
        .collect();
    assert!(caps.contains(&"time"), "capabilities {caps:?}");
    client.subscribe(&["/agents"]);
    let mut received = Vec::new();
    while let Some(m) = client.next_data() {
        received.push(m);
    }
    assert_eq!(child.0.wait().unwrap().code(), Some(0));
    let times = &client.times;
    // One per logged tick, in order, each a log time of the file's /agents:
    // simulated time (4 s), not the 1 s of wall time the run took.
    let logged: Vec<u64> = logged(&log, "/agents").iter().map(|m| m.0).collect();
    assert!(
        times.len() * 10 >= logged.len() * 9,
        "{} of {}",
        times.len(),
        logged.len()
    );
    assert!(times.windows(2).all(|w| w[0] < w[1]), "time goes back");
    assert!(times.iter().all(|t| logged.binary_search(t).is_ok()));
    assert_eq!(*times.last().unwrap(), *logged.last().unwrap());
    assert!(*logged.last().unwrap() >= 3_990_000_000);
    same_as_log(&received, &log, "/agents");
}

#[test]
fn the_fixed_obstacles_go_once_to_each_subscriber_and_never_again() {
    let dir = tempfile::tempdir().unwrap();
    let log = dir.path().join("once.mcap");
    let obstacles = Path::new(env!("CARGO_MANIFEST_DIR")).join("worlds/paper-obstacles.toml");
    let (mut child, url) = start_world(
        &obstacles,
        &log,
        &["--duration", "3", "--realtime", "1", "--wait-for-client"],
    );
    let statics = ["/scene/obstacles", "/scene/rings"];
    let mut first = LiveClient::connect(&url);
    first.handshake(&statics);
    first.subscribe(&statics);
    let early = std::thread::spawn(move || {
        let mut got = Vec::new();
        while let Some(m) = first.next_data() {
            got.push(m);
        }
        got
    });
    // Two more subscribe during the run, one after the other.
    let late: Vec<_> = (0..2)
        .map(|_| {
            std::thread::sleep(Duration::from_millis(700));
            let mut c = LiveClient::connect(&url);
            c.handshake(&statics);
            c.subscribe(&statics);
            std::thread::spawn(move || {
                let mut got = Vec::new();
                while let Some(m) = c.next_data() {
                    got.push(m);
                }
                got
            })
        })
        .collect();
    assert_eq!(child.0.wait().unwrap().code(), Some(0));
    let mut all = vec![early.join().unwrap()];
    all.extend(late.into_iter().map(|h| h.join().unwrap()));
    for (i, got) in all.iter().enumerate() {
        for topic in statics {
            let file = logged(&log, topic);
            let sent: Vec<_> = got.iter().filter(|(t, ..)| t == topic).collect();
            assert_eq!(
                sent.len(),
                1,
                "client {i}, {topic}: sent {} times",
                sent.len()
            );
            assert!(
                sent[0].2 == file[0].1,
                "client {i}, {topic}: not the file's bytes"
            );
            // The first has it from t = 0; the late ones from when they came.
            assert_eq!(
                sent[0].1 == 0,
                i == 0,
                "client {i}, {topic}: at {} ns",
                sent[0].1
            );
        }
    }
}

#[test]
fn clients_offering_foxglove_sdk_v1_are_served_and_the_old_websocket_v1_alone_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let log = dir.path().join("proto.mcap");
    let (mut child, url) = start(&log, &["--duration", "1000", "--realtime", "1"]);
    let offer = |protocols: &str| {
        let mut request = url.as_str().into_client_request().unwrap();
        request
            .headers_mut()
            .insert("Sec-WebSocket-Protocol", protocols.parse().unwrap());
        match tungstenite::connect(request) {
            Ok((_, response)) => Ok(response.headers()["Sec-WebSocket-Protocol"]
                .to_str()
                .unwrap()
                .to_string()),
            Err(tungstenite::Error::Http(r)) => Err(r.status().as_u16()),
            Err(e) => panic!("{protocols}: {e}"),
        }
    };
    // Lichtblick (from 1.22) and current Foxglove offer the SDK's names.
    assert_eq!(offer("foxglove.sdk.v1").as_deref(), Ok("foxglove.sdk.v1"));
    assert_eq!(
        offer("foxglove.sdk.v1, foxglove.sdk.v1.1").as_deref(),
        Ok("foxglove.sdk.v1.1")
    );
    assert_eq!(
        offer("foxglove.websocket.v1, foxglove.sdk.v1").as_deref(),
        Ok("foxglove.sdk.v1")
    );
    assert_eq!(offer("foxglove.websocket.v1"), Err(400));
    // SAFETY: signalling our own child.
    unsafe { libc::kill(child.0.id() as libc::pid_t, libc::SIGINT) };
    assert_eq!(child.0.wait().unwrap().code(), Some(130));
}
