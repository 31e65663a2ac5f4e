//! Reads a run's MCAP log back: the world, every channel, and how far a cut-off file got.

use std::collections::{BTreeMap, HashMap};
use std::path::{Path, PathBuf};

use mcap::records::Record;

use super::walk::{walk_records, OnDamage};
use super::*;

#[derive(Debug, thiserror::Error)]
pub enum LogReadError {
    #[error("cannot read {path}: {source}")]
    Io {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("{path} is not an MCAP file (it does not start with the MCAP magic bytes)")]
    NotMcap { path: PathBuf },
    #[error("{path} is corrupt: {message}")]
    Corrupt { path: PathBuf, message: String },
    /// A chunk or record whose CRC, size or framing does not check out.
    #[error("{path}: {message}; `nsbsim recover` keeps the rest")]
    Damaged { path: PathBuf, message: String },
}

/// A message of a channel we do not decode (the scene, events), kept raw.
#[derive(Debug, Clone, PartialEq)]
pub struct RawMessage {
    /// Its channel's topic (one of the scene's topics, `/scene/network`, or `/events`).
    pub topic: String,
    pub log_time: u64,
    pub data: Vec<u8>,
}

/// Everything in a log that nsbsim's tools use.
#[derive(Debug, Clone, Default)]
pub struct LogData {
    /// The world file as written (`world.toml`).
    pub world_text: Option<String>,
    /// The world as it ran (`resolved.toml`).
    pub resolved_text: Option<String>,
    pub metadata: BTreeMap<String, String>,
    pub agents: Vec<AgentsMsg>,
    pub metrics: Vec<MetricsMsg>,
    /// `/network`, one per logged tick (empty unless the world [`logs_network`]).
    pub network: Vec<NetworkMsg>,
    /// `/controller`: the law's own values by name; `None` for a law that
    /// logs none (or a log from before the channel).
    pub controller: Option<ControllerLog>,
    pub summary: Option<RunSummary>,
    pub scene: Vec<RawMessage>,
    pub events: Vec<RawMessage>,
    /// Set when the file ends early: what went wrong where.
    pub truncated: Option<String>,
    /// What was damaged and skipped (only when read to recover it; every
    /// other reader fails on damage).
    pub damaged: Vec<String>,
}

impl LogData {
    /// Simulated time of the last logged tick.
    pub fn last_time(&self) -> f64 {
        self.agents.last().map_or(0.0, |a| a.t)
    }
}

/// Reads a log. A file cut off mid-way still gives what was in its finished
/// chunks, with `truncated` saying so; a file that is not MCAP, or whose data
/// is damaged, is an error.
pub fn read_log(path: &Path) -> Result<LogData, LogReadError> {
    parse_log(&read_log_bytes(path)?, path)
}

/// A log file's bytes: a regular file only (a FIFO or a device could block
/// or never end), and no more than its size when it was opened (a file
/// `/proc` calls empty but reads without end, a log still being written).
pub(crate) fn read_log_bytes(path: &Path) -> Result<Vec<u8>, LogReadError> {
    use std::io::Read;
    let io = |source: std::io::Error| LogReadError::Io {
        path: path.into(),
        source,
    };
    let refuse = |meta: &std::fs::Metadata| match crate::world::not_regular(meta) {
        Some(kind) => Err(io(std::io::Error::new(
            std::io::ErrorKind::InvalidInput,
            format!("it is {kind}, not a regular file"),
        ))),
        None => Ok(()),
    };
    // stat before open: opening a FIFO for reading blocks until a writer comes.
    refuse(&std::fs::metadata(path).map_err(io)?)?;
    let file = std::fs::File::open(path).map_err(io)?;
    // And the file opened, in case the path changed in between.
    let meta = file.metadata().map_err(io)?;
    refuse(&meta)?;
    let mut bytes = Vec::new();
    file.take(meta.len()).read_to_end(&mut bytes).map_err(io)?;
    Ok(bytes)
}

/// One nsbsim message, as `P` decodes it.
fn decode<P: prost::Message + Default>(payload: &[u8]) -> Result<P, String> {
    P::decode(payload).map_err(|e| e.to_string())
}

pub fn parse_log(bytes: &[u8], path: &Path) -> Result<LogData, LogReadError> {
    parse_log_with(bytes, path, OnDamage::Fail)
}

/// [`parse_log`], skipping damaged chunks instead of failing on them (what
/// `recover` reads).
pub(crate) fn parse_log_with(
    bytes: &[u8],
    path: &Path,
    on_damage: OnDamage,
) -> Result<LogData, LogReadError> {
    let (mut agents, mut ticks) = (Vec::new(), Vec::new());
    let mut data = visit_log_with(bytes, path, on_damage, |visited| match visited {
        Visited::Agents(msg) => agents.push(msg),
        Visited::Controller(tick, _) => ticks.push(tick),
    })?;
    data.agents = agents;
    if let Some(c) = &mut data.controller {
        c.ticks = ticks;
    }
    Ok(data)
}

/// A per-tick message a visitor of a log is handed.
// The names are read by the report layer only.
#[cfg_attr(not(feature = "report"), allow(dead_code))]
pub(crate) enum Visited<'a> {
    Agents(AgentsMsg),
    /// A `/controller` message and the names of its values.
    Controller(ControllerTick, &'a [String]),
}

/// Reads a log like [`parse_log`], but hands each `/agents` and
/// `/controller` message to `on_tick` as it is decoded instead of keeping it
/// (`agents` and `controller.ticks` stay empty): what a reader of a long log
/// that keeps only what it needs uses.
#[cfg(feature = "report")] // the report reads long logs with it
pub(crate) fn visit_log(
    bytes: &[u8],
    path: &Path,
    on_tick: impl FnMut(Visited),
) -> Result<LogData, LogReadError> {
    visit_log_with(bytes, path, OnDamage::Fail, on_tick)
}

fn visit_log_with(
    bytes: &[u8],
    path: &Path,
    on_damage: OnDamage,
    mut on_tick: impl FnMut(Visited),
) -> Result<LogData, LogReadError> {
    let corrupt = |message: String| LogReadError::Corrupt {
        path: path.into(),
        message,
    };
    let mut data = LogData::default();
    // Channel id → topic; schema id → (name, data), for `/controller`'s own.
    let mut topics: HashMap<u16, String> = HashMap::new();
    let mut schemas: HashMap<u16, (String, Vec<u8>)> = HashMap::new();
    let mut decoder: Option<ControllerDecoder> = None;
    let walk = walk_records(bytes, path, on_damage, |record| {
        match record {
            Record::Schema { header, data } => {
                schemas.insert(header.id, (header.name, data.into_owned()));
            }
            Record::Channel(c) => {
                if c.topic == CONTROLLER_TOPIC {
                    let (name, schema) = schemas.get(&c.schema_id).ok_or_else(|| {
                        corrupt(format!(
                            "{CONTROLLER_TOPIC}'s schema {} is missing",
                            c.schema_id
                        ))
                    })?;
                    let d = ControllerDecoder::new(name, schema).map_err(|e| {
                        corrupt(format!(
                            "{CONTROLLER_TOPIC}'s schema {name} does not decode: {e}"
                        ))
                    })?;
                    data.controller = Some(ControllerLog {
                        law: c.metadata.get("law").cloned().unwrap_or_default(),
                        names: d.names.clone(),
                        ticks: Vec::new(),
                    });
                    decoder = Some(d);
                }
                topics.insert(c.id, c.topic);
            }
            Record::Message {
                header,
                data: payload,
            } => {
                let topic = topics.get(&header.channel_id).map_or("", String::as_str);
                let bad = |e: String| {
                    corrupt(format!(
                        "a {topic} message at {} ns does not decode: {e}",
                        header.log_time
                    ))
                };
                match topic {
                    AGENTS_TOPIC => on_tick(Visited::Agents(decode(&payload).map_err(bad)?)),
                    CONTROLLER_TOPIC => {
                        if let Some(d) = &decoder {
                            let (t, values) = d.decode(&payload).map_err(bad)?;
                            on_tick(Visited::Controller(ControllerTick { t, values }, &d.names));
                        }
                    }
                    METRICS_TOPIC => data.metrics.push(decode(&payload).map_err(bad)?),
                    NETWORK_TOPIC => data.network.push(decode(&payload).map_err(bad)?),
                    SUMMARY_TOPIC => data.summary = Some(decode(&payload).map_err(bad)?),
                    t if SCENE_TOPICS.contains(&t) || t == NETWORK_SCENE_TOPIC => {
                        data.scene.push(RawMessage {
                            topic: t.to_string(),
                            log_time: header.log_time,
                            data: payload.into_owned(),
                        })
                    }
                    EVENTS_TOPIC => data.events.push(RawMessage {
                        topic: EVENTS_TOPIC.to_string(),
                        log_time: header.log_time,
                        data: payload.into_owned(),
                    }),
                    _ => {}
                }
            }
            Record::Attachment {
                header,
                data: payload,
                ..
            } => {
                let text = String::from_utf8_lossy(&payload).into_owned();
                match header.name.as_str() {
                    WORLD_ATTACHMENT => data.world_text = Some(text),
                    RESOLVED_ATTACHMENT => data.resolved_text = Some(text),
                    _ => {}
                }
            }
            Record::Metadata(m) if m.name == METADATA_NAME => data.metadata = m.metadata,
            _ => {}
        }
        Ok(())
    })?;
    data.truncated = walk.truncated;
    data.damaged = walk.damaged;
    Ok(data)
}
