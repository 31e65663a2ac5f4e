//! A log's records as they are, for `nsbsim recover` (rewrite a cut-off file
//! whole) and `nsbsim run --replay` (compare two logs message by message).

use std::collections::BTreeMap;
use std::fs::File;
use std::io::BufWriter;
use std::path::Path;

use enumset::EnumSet;
use foxglove::Encode;
use mcap::read::{ChunkFlattener, Options};
use mcap::records::{Channel, MessageHeader, Metadata, Record};
use mcap::{Attachment, Compression, WriteOptions};

use super::writer::CHUNK_BYTES;
use super::{LogError, LogReadError, EVENTS_TOPIC, SUMMARY_TOPIC};

#[derive(Debug, Clone)]
pub struct RawSchema {
    pub id: u16,
    pub name: String,
    pub encoding: String,
    pub data: Vec<u8>,
}

#[derive(Debug, Clone)]
pub struct RawAttachment {
    pub log_time: u64,
    pub create_time: u64,
    pub name: String,
    pub media_type: String,
    pub data: Vec<u8>,
}

/// Every record of a log that carries data, in file order.
#[derive(Debug, Clone, Default)]
pub struct RawLog {
    pub library: String,
    pub profile: String,
    pub schemas: Vec<RawSchema>,
    pub channels: Vec<Channel>,
    pub attachments: Vec<RawAttachment>,
    pub metadata: Vec<Metadata>,
    pub messages: Vec<(MessageHeader, Vec<u8>)>,
    /// Set when the file ends early (it was cut off): what went wrong where.
    pub truncated: Option<String>,
}

impl RawLog {
    pub fn topic(&self, channel: u16) -> &str {
        self.channels
            .iter()
            .find(|c| c.id == channel)
            .map_or("", |c| c.topic.as_str())
    }

    /// Log time of the last message, ns.
    pub fn last_log_time(&self) -> u64 {
        self.messages
            .iter()
            .map(|(h, _)| h.log_time)
            .max()
            .unwrap_or(0)
    }
}

/// Reads every record up to the first one that is cut off or damaged.
pub fn read_raw(path: &Path) -> Result<RawLog, LogReadError> {
    let bytes = std::fs::read(path).map_err(|source| LogReadError::Io {
        path: path.into(),
        source,
    })?;
    if !bytes.starts_with(mcap::MAGIC) {
        return Err(LogReadError::NotMcap { path: path.into() });
    }
    let complete = bytes.len() >= 2 * mcap::MAGIC.len() && bytes.ends_with(mcap::MAGIC);
    let records = ChunkFlattener::new_with_options(&bytes, EnumSet::only(Options::IgnoreEndMagic))
        .map_err(|e| LogReadError::Corrupt {
            path: path.into(),
            message: e.to_string(),
        })?;
    let mut log = RawLog::default();
    let mut saw_footer = false;
    for record in records {
        let record = match record {
            Ok(r) => r,
            Err(e) if !complete => {
                log.truncated = Some(format!("the file ends early ({e})"));
                break;
            }
            Err(e) => {
                return Err(LogReadError::Corrupt {
                    path: path.into(),
                    message: e.to_string(),
                })
            }
        };
        match record {
            Record::Header(h) => {
                log.library = h.library;
                log.profile = h.profile;
            }
            Record::Schema { header, data } if !log.schemas.iter().any(|s| s.id == header.id) => {
                log.schemas.push(RawSchema {
                    id: header.id,
                    name: header.name,
                    encoding: header.encoding,
                    data: data.into_owned(),
                });
            }
            Record::Channel(c) if !log.channels.iter().any(|k| k.id == c.id) => {
                log.channels.push(c);
            }
            Record::Message { header, data } => log.messages.push((header, data.into_owned())),
            Record::Attachment { header, data, .. } => log.attachments.push(RawAttachment {
                log_time: header.log_time,
                create_time: header.create_time,
                name: header.name,
                media_type: header.media_type,
                data: data.into_owned(),
            }),
            Record::Metadata(m) => log.metadata.push(m),
            Record::Footer(_) => saw_footer = true,
            _ => {}
        }
    }
    if log.truncated.is_none() && !(complete && saw_footer) {
        log.truncated = Some("the file has no footer: the run that wrote it did not finish".into());
    }
    Ok(log)
}

/// What `recover` wrote.
#[derive(Debug, Clone)]
pub struct Recovered {
    pub messages: usize,
    /// Simulated time of the last message kept, s.
    pub t: f64,
    /// Why the input was incomplete, or `None` when it was a finished log.
    pub truncated: Option<String>,
}

/// Writes everything readable in `input` to `output` as a finished MCAP file:
/// the same schemas, channels, attachments, metadata and messages, plus an
/// `/events` line saying it was recovered and how far the run got.
pub fn recover(input: &Path, output: &Path) -> Result<Recovered, RecoverError> {
    let log = read_raw(input)?;
    let io = |source| LogError::Io {
        path: output.to_path_buf(),
        source,
    };
    let m = |source| LogError::Mcap {
        path: output.to_path_buf(),
        source,
    };
    if let Some(dir) = output.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(io)?;
    }
    let file = File::create(output).map_err(io)?;
    let mut w = WriteOptions::new()
        .compression(Some(Compression::Zstd))
        .chunk_size(Some(CHUNK_BYTES))
        .profile(log.profile.clone())
        .library(log.library.clone())
        .create(BufWriter::new(file))
        .map_err(m)?;
    for s in &log.schemas {
        w.add_schema_with_id(s.id, &s.name, &s.encoding, &s.data)
            .map_err(m)?;
    }
    for c in &log.channels {
        w.add_channel_with_id(
            c.id,
            c.schema_id,
            &c.topic,
            &c.message_encoding,
            &c.metadata,
        )
        .map_err(m)?;
    }
    for a in &log.attachments {
        w.attach(&Attachment {
            log_time: a.log_time,
            create_time: a.create_time,
            name: a.name.clone(),
            media_type: a.media_type.clone(),
            data: a.data.clone().into(),
        })
        .map_err(m)?;
    }
    for md in &log.metadata {
        w.write_metadata(md).map_err(m)?;
    }
    let mut sequence = 0;
    for (header, data) in &log.messages {
        w.write_to_known_channel(header, data).map_err(m)?;
        sequence = sequence.max(header.sequence + 1);
    }
    let last = log.last_log_time();
    let t = last as f64 * 1e-9;
    let has_summary = log
        .messages
        .iter()
        .any(|(h, _)| log.topic(h.channel_id) == SUMMARY_TOPIC);
    if let Some(why) = &log.truncated {
        if let Some(events) = log.channels.iter().find(|c| c.topic == EVENTS_TOPIC) {
            let event = crate::events::Event::new(
                t,
                foxglove::messages::log::Level::Warning,
                "run",
                format!(
                    "log recovered by `nsbsim recover` from {}: {why}; it holds the run up to t = {t:.3} s{}",
                    input.display(),
                    if has_summary { "" } else { " and has no summary" }
                ),
            );
            let mut buf = Vec::new();
            event
                .to_foxglove()
                .encode(&mut buf)
                .expect("a Vec grows to fit");
            let header = MessageHeader {
                channel_id: events.id,
                sequence,
                log_time: last,
                publish_time: last,
            };
            w.write_to_known_channel(&header, &buf).map_err(m)?;
        }
    }
    if log.truncated.is_some() && !has_summary {
        // A summary rebuilt from the logged ticks (marked incomplete), so the
        // tools that read `/summary` work on the recovered file too.
        let summary_channel = log.channels.iter().find(|c| c.topic == SUMMARY_TOPIC);
        let data = super::read_log(input).ok();
        let world = data.as_ref().and_then(|d| {
            let text = d.resolved_text.as_deref().or(d.world_text.as_deref())?;
            crate::world::World::parse(text, "resolved.toml").ok()
        });
        if let (Some(c), Some(data), Some(world)) = (summary_channel, data, world) {
            let summary = super::summary_of(&data, &world);
            let header = MessageHeader {
                channel_id: c.id,
                sequence: sequence + 1,
                log_time: last,
                publish_time: last,
            };
            let json = serde_json::to_vec(&summary).expect("summaries serialise");
            w.write_to_known_channel(&header, &json).map_err(m)?;
        }
    }
    w.finish().map_err(m)?;
    Ok(Recovered {
        messages: log.messages.len(),
        t,
        truncated: log.truncated,
    })
}

#[derive(Debug, thiserror::Error)]
pub enum RecoverError {
    #[error(transparent)]
    Read(#[from] LogReadError),
    #[error(transparent)]
    Write(#[from] LogError),
}

/// The first difference between two logs' messages (topic, log time, payload
/// bytes, in file order), or `None` when they are the same.
pub fn first_difference(a: &RawLog, b: &RawLog) -> Option<String> {
    let key = |log: &RawLog, i: usize| {
        log.messages
            .get(i)
            .map(|(h, d)| (log.topic(h.channel_id).to_string(), h.log_time, d.clone()))
    };
    let n = a.messages.len().max(b.messages.len());
    for i in 0..n {
        match (key(a, i), key(b, i)) {
            (Some(x), Some(y)) if x == y => continue,
            (Some((ta, la, da)), Some((tb, lb, db))) => {
                let what = if ta != tb {
                    format!("topic {ta} vs {tb}")
                } else if la != lb {
                    format!("log time {la} ns vs {lb} ns")
                } else {
                    let at = da.iter().zip(&db).position(|(p, q)| p != q);
                    format!(
                        "payload differs ({} vs {} bytes{})",
                        da.len(),
                        db.len(),
                        at.map_or(String::new(), |k| format!(", first at byte {k}"))
                    )
                };
                return Some(format!(
                    "message {i} ({ta} at t = {:.3} s): {what}",
                    la as f64 * 1e-9
                ));
            }
            (Some((t, l, _)), None) => {
                return Some(format!(
                    "the original has more messages: message {i} ({t} at t = {:.3} s) is missing from the replay",
                    l as f64 * 1e-9
                ))
            }
            (None, Some((t, l, _))) => {
                return Some(format!(
                    "the replay has more messages: message {i} ({t} at t = {:.3} s) is not in the original",
                    l as f64 * 1e-9
                ))
            }
            (None, None) => unreachable!("i < the longer length"),
        }
    }
    None
}

/// Metadata of the `nsbsim` record, for the tools.
pub fn nsbsim_metadata(log: &RawLog) -> BTreeMap<String, String> {
    log.metadata
        .iter()
        .find(|m| m.name == super::METADATA_NAME)
        .map(|m| m.metadata.clone())
        .unwrap_or_default()
}
