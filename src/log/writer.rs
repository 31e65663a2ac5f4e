//! Writes one run's MCAP file.

use std::collections::BTreeMap;
use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use foxglove::messages::SceneUpdate;
use foxglove::Encode;
use mcap::records::{MessageHeader, Metadata};
use mcap::{Attachment, Compression, WriteOptions, Writer};

use super::scene::SceneLayer;
use super::*;
use crate::world::World;

#[derive(Debug, thiserror::Error)]
pub enum LogError {
    #[error("cannot write the log {path}: {source}")]
    Io {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error(
        "cannot write the log {path}: a /scene/… message at t = {t} s would be {bytes} bytes, over the cap of {cap} bytes per message (log::scene::MAX_MESSAGE_BYTES); the message was not written"
    )]
    SceneTooLarge {
        path: PathBuf,
        t: f64,
        bytes: usize,
        cap: usize,
    },
    #[error("cannot write the log {path}: {source}")]
    Mcap {
        path: PathBuf,
        source: mcap::McapError,
    },
    #[error("cannot write the log {path}: controller `{law}`: {source}")]
    LoggedNames {
        path: PathBuf,
        law: String,
        source: crate::control::LoggedNameError,
    },
}

impl LogError {
    /// An MCAP writer's error; an I/O error (a full disk) is shown as the
    /// system says it (`No space left on device`), not as mcap's generic
    /// "I/O error from writing, or reading a compression stream".
    pub(crate) fn mcap(path: &Path, source: mcap::McapError) -> LogError {
        match source {
            mcap::McapError::Io(source) => LogError::Io {
                path: path.to_path_buf(),
                source,
            },
            source => LogError::Mcap {
                path: path.to_path_buf(),
                source,
            },
        }
    }
}

/// What the `nsbsim` metadata record says about a run.
#[derive(Debug, Clone, PartialEq)]
pub struct RunMeta {
    pub controller: String,
    pub command_line: String,
    /// The names of the values the law logs per agent (`/controller`'s
    /// fields; none: no `/controller` channel).
    pub logged_names: Vec<String>,
}

/// Chunks close at least this often in simulated time, so a killed run loses at most this much.
pub(crate) const CHUNK_SIM_SECONDS: f64 = 1.0;
/// …and once they hold this many (uncompressed) bytes. Both triggers depend
/// only on the run, never on the clock, so one world writes the same bytes
/// every time; the byte bound also bounds the loss of a world so large that a
/// simulated second takes long to compute (its messages are large too).
pub const CHUNK_BYTES: u64 = 256 * 1024;
/// The zstd level of every chunk (see [`write_options`]).
pub(crate) const ZSTD_LEVEL: u32 = 3;

struct Channels {
    agents: u16,
    metrics: u16,
    /// By [`super::scene::SceneLayer`].
    scene: [u16; SCENE_TOPICS.len()],
    events: u16,
    summary: u16,
    /// `/network` and `/scene/network`, when the world [`logs_network`].
    network: Option<(u16, u16)>,
    /// `/controller` and its schema, when the law logs values.
    controller: Option<(u16, ControllerSchema)>,
}

pub struct LogWriter {
    path: PathBuf,
    /// Where the log is written until [`LogWriter::finish`] renames it to `path`.
    partial: PathBuf,
    mcap: Writer<BufWriter<File>>,
    channels: Channels,
    sequence: u32,
    log_every: u64,
    scene_every: u64,
    last_chunk_t: f64,
    last_chunk_wall: Instant,
    /// Also close chunks on wall time: bounds the loss in seconds, at the cost of byte-identical logs.
    chunk_wall: Option<Duration>,
    window_min_clearance: Option<f64>,
    window_max_force: f64,
    scene: super::scene::SceneBuilder,
    buf: Vec<u8>,
    /// Reused for every logged tick, so logging allocates nothing per tick.
    agents_msg: AgentsMsg,
    /// The live view's channels: every message written goes there too.
    live: Option<super::live::LiveChannels>,
    /// With a live view: the fixed obstacles' and rings' messages (channel,
    /// bytes), sent to the file once and to the live view again whenever a
    /// client subscribes to their topics later, so that client sees them.
    live_statics: Vec<(u16, Vec<u8>)>,
}

/// `/agents` and `/metrics` without a `log_rate`: at most this often, Hz. At
/// the paper's dt = 5 ms that is every tick (its figures stay exact); at
/// dt = 1 ms every 5th tick, not 100 MB for 90 s of 5 agents. The `window_`
/// fields of `/metrics` and `/summary` still cover every tick.
pub(crate) const DEFAULT_LOG_RATE: f64 = 200.0;

/// "Every k-th tick" for a rate: k = round(1 / (rate·dt)) ≥ 1.
fn every(rate: Option<f64>, dt: f64) -> u64 {
    let r = rate.unwrap_or(DEFAULT_LOG_RATE);
    ((1.0 / (r * dt)).round() as u64).max(1)
}

/// The ticks between two logged ones in a run of `world` (`/agents`, `/metrics`, `/network`).
pub(crate) fn log_every(world: &World) -> u64 {
    every(world.simulation.log_rate, world.simulation.dt)
}

/// nsbsim's chunking and compression: what every log is written with. zstd at
/// its default level (3) in the calling thread: mcap's default hands each
/// chunk to a worker pool of one thread per physical core and waits for it,
/// which costs the hand-over and makes the bytes depend on zstd's threaded
/// mode; level 3 is what brings 10,000 agents under 64 B per agent-tick
/// (README, "Log size").
pub(crate) fn write_options(profile: String, library: String) -> WriteOptions {
    WriteOptions::new()
        .compression(Some(Compression::Zstd))
        .compression_level(ZSTD_LEVEL)
        .compression_threads(0)
        .chunk_size(Some(CHUNK_BYTES))
        .profile(profile)
        .library(library)
}

/// Where a log is written until it is finished: `NAME.partial` beside `NAME`
/// (`NAME.partial-2`, `-3`, … when that is taken, by another run writing the
/// same output or one that was killed), created exclusively so no two
/// writers share it. [`finish_file`] renames it into place.
fn create_partial(path: &Path) -> Result<(File, PathBuf), LogError> {
    let io = |path: &Path, source| LogError::Io {
        path: path.to_path_buf(),
        source,
    };
    // Never open a FIFO or a device (opening a FIFO blocks until a reader
    // comes), nor rename over one: a log is a regular file.
    if let Some(kind) = std::fs::metadata(path)
        .ok()
        .and_then(|m| crate::world::not_regular(&m))
    {
        return Err(io(
            path,
            std::io::Error::new(
                std::io::ErrorKind::InvalidInput,
                format!("it is {kind}, not a regular file (a log is written to a regular file)"),
            ),
        ));
    }
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        // A folder on the way that is a file: say so (create_dir_all says "File exists").
        if let Some(file) = dir
            .ancestors()
            .find(|a| std::fs::metadata(a).is_ok_and(|m| !m.is_dir()))
        {
            return Err(io(
                path,
                std::io::Error::other(format!("{} is a file, not a folder", file.display())),
            ));
        }
        std::fs::create_dir_all(dir).map_err(|e| io(path, e))?;
    }
    for k in 1..=1000 {
        let mut name = path.as_os_str().to_owned();
        name.push(if k == 1 {
            ".partial".to_string()
        } else {
            format!(".partial-{k}")
        });
        let partial = PathBuf::from(name);
        match File::options().write(true).create_new(true).open(&partial) {
            Ok(file) => return Ok((file, partial)),
            Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => continue,
            Err(e) => return Err(io(&partial, e)),
        }
    }
    Err(io(
        path,
        std::io::Error::other("1000 .partial files beside it are taken"),
    ))
}

/// An MCAP file being written: the writer, the `.partial` it writes and
/// where the finished file goes.
pub(crate) struct McapFile {
    pub(crate) mcap: Writer<BufWriter<File>>,
    pub(crate) partial: PathBuf,
    pub(crate) path: PathBuf,
}

/// Creates the `.partial` of `path` (and its folder) as an MCAP file with
/// nsbsim's chunking and compression: the one writer setup of the run's log
/// and of `recover`.
pub(crate) fn mcap_writer(
    path: &Path,
    profile: String,
    library: String,
) -> Result<McapFile, LogError> {
    let (file, partial) = create_partial(path)?;
    let mcap = write_options(profile, library)
        .create(BufWriter::new(file))
        .map_err(|source| LogError::mcap(&partial, source))?;
    Ok(McapFile {
        mcap,
        partial,
        path: path.to_path_buf(),
    })
}

/// Writes the MCAP summary section, flushes and syncs the `.partial`, and
/// renames it into place: the finished file appears whole or not at all.
pub(crate) fn finish_file(file: McapFile) -> Result<(), LogError> {
    let McapFile {
        mut mcap,
        partial,
        path,
    } = file;
    let io = |source| LogError::Io {
        path: partial.clone(),
        source,
    };
    mcap.finish()
        .map_err(|source| LogError::mcap(&partial, source))?;
    let file = mcap
        .into_inner()
        .into_inner()
        .map_err(|e| io(e.into_error()))?;
    file.sync_all().map_err(io)?;
    std::fs::rename(&partial, &path).map_err(io)
}

impl LogWriter {
    /// Creates the file (and its folder) before anything runs, so an unwritable
    /// path is reported at once; writes the world and run metadata.
    pub fn create(path: &Path, world: &World, meta: &RunMeta) -> Result<LogWriter, LogError> {
        let McapFile {
            mut mcap, partial, ..
        } = mcap_writer(
            path,
            String::new(),
            format!("nsbsim {}", env!("CARGO_PKG_VERSION")),
        )?;
        let m = |source| LogError::mcap(&partial, source);
        let no_meta = BTreeMap::new();
        let names: Vec<&str> = meta.logged_names.iter().map(String::as_str).collect();
        let controller_schema = (!names.is_empty())
            .then(|| ControllerSchema::new(&meta.controller, &names))
            .transpose()
            .map_err(|source| LogError::LoggedNames {
                path: path.to_path_buf(),
                law: meta.controller.clone(),
                source,
            })?;
        let descriptors = super::proto::DESCRIPTOR_SET;
        let agents_schema = mcap
            .add_schema(AGENTS_SCHEMA, "protobuf", descriptors)
            .map_err(m)?;
        let metrics_schema = mcap
            .add_schema(METRICS_SCHEMA, "protobuf", descriptors)
            .map_err(m)?;
        let summary_schema = mcap
            .add_schema(SUMMARY_SCHEMA, "protobuf", descriptors)
            .map_err(m)?;
        let network_schema = logs_network(world)
            .then(|| mcap.add_schema(NETWORK_SCHEMA, "protobuf", descriptors))
            .transpose()
            .map_err(m)?;
        let proto = |mcap: &mut Writer<_>, s: foxglove::Schema| {
            mcap.add_schema(&s.name, &s.encoding, &s.data)
        };
        let scene_schema = proto(
            &mut mcap,
            foxglove::messages::SceneUpdate::get_schema().expect("foxglove schemas exist"),
        )
        .map_err(m)?;
        let log_schema = proto(
            &mut mcap,
            foxglove::messages::Log::get_schema().expect("foxglove schemas exist"),
        )
        .map_err(m)?;
        let channels = Channels {
            agents: mcap
                .add_channel(agents_schema, AGENTS_TOPIC, "protobuf", &no_meta)
                .map_err(m)?,
            metrics: mcap
                .add_channel(metrics_schema, METRICS_TOPIC, "protobuf", &no_meta)
                .map_err(m)?,
            scene: {
                let mut ids = [0; SCENE_TOPICS.len()];
                for (id, topic) in ids.iter_mut().zip(SCENE_TOPICS) {
                    *id = mcap
                        .add_channel(scene_schema, topic, "protobuf", &no_meta)
                        .map_err(m)?;
                }
                ids
            },
            events: mcap
                .add_channel(log_schema, EVENTS_TOPIC, "protobuf", &no_meta)
                .map_err(m)?,
            summary: mcap
                .add_channel(summary_schema, SUMMARY_TOPIC, "protobuf", &no_meta)
                .map_err(m)?,
            network: match network_schema {
                Some(schema) => Some((
                    mcap.add_channel(schema, NETWORK_TOPIC, "protobuf", &no_meta)
                        .map_err(m)?,
                    mcap.add_channel(scene_schema, NETWORK_SCENE_TOPIC, "protobuf", &no_meta)
                        .map_err(m)?,
                )),
                None => None,
            },
            // Last, so every other channel keeps its id.
            controller: match controller_schema {
                Some(schema) => {
                    let data = schema.descriptor_set();
                    let id = mcap
                        .add_schema(&schema.schema_name(), "protobuf", &data)
                        .map_err(m)?;
                    let channel_meta = BTreeMap::from([
                        ("law".to_string(), schema.law().to_string()),
                        ("names".to_string(), schema.names().join(",")),
                    ]);
                    let channel = mcap
                        .add_channel(id, CONTROLLER_TOPIC, "protobuf", &channel_meta)
                        .map_err(m)?;
                    Some((channel, schema))
                }
                None => None,
            },
        };
        for (name, text) in [
            (WORLD_ATTACHMENT, world.source.clone()),
            (RESOLVED_ATTACHMENT, world.to_toml()),
        ] {
            mcap.attach(&Attachment {
                log_time: 0,
                create_time: 0,
                name: name.to_string(),
                media_type: "application/toml".to_string(),
                data: text.into_bytes().into(),
            })
            .map_err(m)?;
        }
        let metadata = BTreeMap::from([
            ("version".to_string(), env!("CARGO_PKG_VERSION").to_string()),
            ("world".to_string(), world.name.clone()),
            ("world_file".to_string(), world.file.clone()),
            ("controller".to_string(), meta.controller.clone()),
            ("seed".to_string(), world.simulation.seed.to_string()),
            ("dt".to_string(), world.simulation.dt.to_string()),
            (
                "duration".to_string(),
                world.simulation.duration.to_string(),
            ),
            ("command_line".to_string(), meta.command_line.clone()),
        ]);
        mcap.write_metadata(&Metadata {
            name: METADATA_NAME.to_string(),
            metadata,
        })
        .map_err(m)?;
        // Header, schemas, attachments and metadata reach the disk at once, so even
        // a run killed in its first second leaves a file that names its world.
        mcap.flush().map_err(m)?;
        let dt = world.simulation.dt;
        Ok(LogWriter {
            path: path.to_path_buf(),
            partial,
            mcap,
            channels,
            sequence: 0,
            log_every: every(world.simulation.log_rate, dt),
            scene_every: every(Some(world.simulation.scene_rate), dt),
            last_chunk_t: 0.0,
            last_chunk_wall: Instant::now(),
            chunk_wall: None,
            window_min_clearance: None,
            window_max_force: 0.0,
            scene: super::scene::SceneBuilder::new(world),
            buf: Vec::new(),
            agents_msg: AgentsMsg::default(),
            live: None,
            live_statics: Vec::new(),
        })
    }

    /// Closes chunks at least this often in wall time too (off by default: it makes
    /// the bytes of a log depend on how fast the machine was).
    pub fn set_chunk_wall(&mut self, every: Option<Duration>) {
        self.chunk_wall = every;
    }

    /// Whether messages also go to a live view ([`LogWriter::set_live`]).
    pub(crate) fn is_live(&self) -> bool {
        self.live.is_some()
    }

    /// Publishes every message from now on to `server` too: the same topics,
    /// schemas, bytes and log times as the file (the file's bytes do not change).
    #[cfg(feature = "live")]
    pub fn set_live(&mut self, server: &super::live::LiveServer) {
        let descriptors = super::proto::DESCRIPTOR_SET;
        let nsbsim = |name: &str| foxglove::Schema::new(name, "protobuf", descriptors);
        let foxglove_schema = |s: Option<foxglove::Schema>| s.expect("foxglove schemas exist");
        let c = &self.channels;
        let scene = c.scene.into_iter().zip(SCENE_TOPICS).map(|(id, topic)| {
            let schema = foxglove_schema(foxglove::messages::SceneUpdate::get_schema());
            (id, topic, schema)
        });
        let network = c.network.into_iter().flat_map(|(data, scene)| {
            let schema = foxglove_schema(foxglove::messages::SceneUpdate::get_schema());
            [
                (data, NETWORK_TOPIC, nsbsim(NETWORK_SCHEMA)),
                (scene, NETWORK_SCENE_TOPIC, schema),
            ]
        });
        let controller = c.controller.iter().map(|(id, schema)| {
            let data = schema.descriptor_set();
            let s = foxglove::Schema::new(schema.schema_name(), "protobuf", data);
            (*id, CONTROLLER_TOPIC, s)
        });
        self.live = Some(super::live::LiveChannels::new(
            server,
            [
                (c.agents, AGENTS_TOPIC, nsbsim(AGENTS_SCHEMA)),
                (c.metrics, METRICS_TOPIC, nsbsim(METRICS_SCHEMA)),
                (
                    c.events,
                    EVENTS_TOPIC,
                    foxglove_schema(foxglove::messages::Log::get_schema()),
                ),
                (c.summary, SUMMARY_TOPIC, nsbsim(SUMMARY_SCHEMA)),
            ]
            .into_iter()
            .chain(scene)
            .chain(network)
            .chain(controller),
        ));
    }

    /// The live view only (the file has them once): the fixed obstacles and
    /// rings again, to each client that subscribed to them since they went
    /// out; and the live view's warnings (clients refused or cut) as events.
    fn live_tick(&mut self, t: f64) -> Result<(), LogError> {
        let Some(live) = &self.live else {
            return Ok(());
        };
        if !self.live_statics.is_empty() {
            live.resend_statics(nanos(t), &self.live_statics);
        }
        for message in live.take_notices() {
            let level = foxglove::messages::log::Level::Warning;
            self.event(&super::Event::new(t, level, "live", message))?;
        }
        Ok(())
    }

    fn err(&self, source: mcap::McapError) -> LogError {
        LogError::mcap(&self.partial, source)
    }

    fn write(&mut self, channel: u16, t: f64) -> Result<(), LogError> {
        let header = MessageHeader {
            channel_id: channel,
            sequence: self.sequence,
            log_time: nanos(t),
            publish_time: nanos(t),
        };
        self.sequence += 1;
        let buf = std::mem::take(&mut self.buf);
        let r = self.mcap.write_to_known_channel(&header, &buf);
        if let Some(live) = &self.live {
            live.publish(channel, header.log_time, &buf);
        }
        self.buf = buf;
        r.map_err(|e| self.err(e))
    }

    fn write_prost<T: prost::Message>(
        &mut self,
        channel: u16,
        t: f64,
        msg: &T,
    ) -> Result<(), LogError> {
        self.buf.clear();
        msg.encode(&mut self.buf).expect("a Vec grows to fit");
        self.write(channel, t)
    }

    fn write_proto<T: Encode>(&mut self, channel: u16, t: f64, msg: &T) -> Result<(), LogError> {
        self.buf.clear();
        msg.encode(&mut self.buf).expect("a Vec grows to fit");
        self.write(channel, t)
    }

    /// Step 11: logs a tick at the world's rates (`last` forces the final tick out).
    pub(crate) fn tick(&mut self, tick: &impl TickRecord, last: bool) -> Result<(), LogError> {
        let (k, t) = (tick.k(), tick.t());
        let mut metrics = tick.metrics();
        if let Some(c) = metrics.min_clearance {
            self.window_min_clearance = Some(self.window_min_clearance.map_or(c, |w| w.min(c)));
        }
        self.window_max_force = self.window_max_force.max(metrics.max_force);
        let logged = k.is_multiple_of(self.log_every) || last;
        let drawn = k.is_multiple_of(self.scene_every) || last;
        let network = match self.channels.network {
            Some(channels) if logged || drawn => tick.network().map(|n| (channels, n)),
            _ => None,
        };
        if logged {
            if let Some(live) = &self.live {
                live.broadcast_time(nanos(t));
            }
            self.agents_msg.t = t;
            self.agents_msg.agents.clear();
            self.agents_msg
                .agents
                .extend((0..tick.agent_count()).map(|i| tick.agent(i)));
            self.buf.clear();
            prost::Message::encode(&self.agents_msg, &mut self.buf).expect("a Vec grows to fit");
            self.write(self.channels.agents, t)?;
            let values = tick.logged();
            if let Some((channel, schema)) = self.channels.controller.as_ref() {
                // A tick no law ran (forces given from outside) has nothing to show.
                if !values.is_empty() {
                    let channel = *channel;
                    schema.encode(t, values, &mut self.buf);
                    self.write(channel, t)?;
                }
            }
            metrics.window_min_clearance = self.window_min_clearance.take();
            metrics.window_max_force = std::mem::take(&mut self.window_max_force);
            self.write_prost(self.channels.metrics, t, &metrics)?;
            if let Some(((channel, _), msg)) = &network {
                self.write_prost(*channel, t, msg)?;
            }
        }
        self.scene.observe(tick);
        self.live_tick(t)?;
        if drawn {
            for (layer, update) in self.scene.update(tick) {
                self.check_scene_size(t, &update)?;
                let channel = self.channels.scene[layer as usize];
                self.write_proto(channel, t, &update)?;
                let fixed = matches!(layer, SceneLayer::Obstacles | SceneLayer::Rings);
                if let Some(live) = self.live.as_ref().filter(|_| fixed) {
                    if self.live_statics.is_empty() {
                        // Going out live now: earlier subscribers need no copy.
                        live.statics_sent();
                    }
                    self.live_statics.push((channel, self.buf.clone()));
                }
            }
            if let Some(((_, channel), msg)) = &network {
                let update = super::scene::network_update(tick, msg);
                self.check_scene_size(t, &update)?;
                self.write_proto(*channel, t, &update)?;
            }
        }
        self.close_chunk_if_due(t)
    }

    /// A `/scene/…` message over [`super::scene::MAX_MESSAGE_BYTES`] is an error, not written.
    fn check_scene_size(&self, t: f64, update: &SceneUpdate) -> Result<(), LogError> {
        let bytes = prost::Message::encoded_len(update);
        if bytes > super::scene::MAX_MESSAGE_BYTES {
            return Err(LogError::SceneTooLarge {
                path: self.partial.clone(),
                t,
                bytes,
                cap: super::scene::MAX_MESSAGE_BYTES,
            });
        }
        Ok(())
    }

    /// Which ticks [`LogWriter::tick`] reads the agents of, for a copy that
    /// runs ahead of it (the background log).
    pub(crate) fn schedule(&self) -> Schedule {
        Schedule {
            log_every: self.log_every,
            scene_every: self.scene_every,
            trail: super::scene::TrailClock::default(),
        }
    }

    fn close_chunk_if_due(&mut self, t: f64) -> Result<(), LogError> {
        if t - self.last_chunk_t >= CHUNK_SIM_SECONDS
            || self
                .chunk_wall
                .is_some_and(|w| self.last_chunk_wall.elapsed() >= w)
        {
            self.mcap.flush().map_err(|e| self.err(e))?;
            self.last_chunk_t = t;
            self.last_chunk_wall = Instant::now();
        }
        Ok(())
    }

    pub fn event(&mut self, event: &Event) -> Result<(), LogError> {
        let msg = event.to_foxglove();
        self.write_proto(self.channels.events, event.t, &msg)
    }

    /// Writes the summary record, stamped at the run's end (`summary.t_end`:
    /// the last message in log time), then the MCAP summary section, and closes the file.
    /// The file is written as `NAME.partial` until then (what a killed run leaves).
    pub fn finish(mut self, summary: &RunSummary) -> Result<(), LogError> {
        self.write_prost(self.channels.summary, summary.t_end, summary)?;
        finish_file(McapFile {
            mcap: self.mcap,
            partial: self.partial,
            path: self.path,
        })
    }

    /// Where the log is being written until it is finished.
    pub fn partial_path(&self) -> &Path {
        &self.partial
    }
}

/// The ticks whose agents the writer reads: logged ones, scene updates and
/// trail points. Fed every tick in order, it decides as the writer will.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Schedule {
    log_every: u64,
    scene_every: u64,
    trail: super::scene::TrailClock,
}

impl Schedule {
    /// Whether the writer reads the agents of tick `k` at `t` (call once per tick).
    pub(crate) fn reads_agents(&mut self, k: u64, t: f64, last: bool) -> bool {
        // The trail clock must see every tick, as the scene's own does.
        let trail = self.trail.due(t);
        trail || last || k.is_multiple_of(self.log_every) || k.is_multiple_of(self.scene_every)
    }

    /// Whether the writer logs tick `k` (`/agents`, `/metrics`, `/controller`).
    pub(crate) fn logs(&self, k: u64, last: bool) -> bool {
        last || k.is_multiple_of(self.log_every)
    }

    /// Whether the writer reads the network of tick `k` (logged or drawn).
    pub(crate) fn reads_network(&self, k: u64, last: bool) -> bool {
        last || k.is_multiple_of(self.log_every) || k.is_multiple_of(self.scene_every)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_full_disk_is_named_as_such_with_the_path() {
        let full = std::io::Error::from_raw_os_error(libc::ENOSPC);
        let e = LogError::mcap(Path::new("logs/a.mcap.partial"), mcap::McapError::Io(full));
        assert_eq!(
            e.to_string(),
            "cannot write the log logs/a.mcap.partial: No space left on device (os error 28)"
        );
    }

    #[test]
    fn the_default_log_rate_logs_every_paper_tick_and_thins_small_steps() {
        assert_eq!(every(None, 0.005), 1);
        assert_eq!(every(None, 0.001), 5);
        assert_eq!(every(None, 0.05), 1);
        assert_eq!(every(Some(30.0), 0.005), 7);
    }
}
