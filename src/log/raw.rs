//! A log's records as they are, for `nsbsim recover` (rewrite a cut-off file
//! whole) and `nsbsim run --replay` (compare two logs message by message).

use std::collections::HashMap;
use std::path::Path;

use mcap::records::{Channel, MessageHeader, Metadata, Record};

use super::walk::{walk_records, OnDamage};
use super::LogReadError;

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
    /// When read to recover it: the damaged chunks and records left out.
    pub damaged: Vec<String>,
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

/// Reads every record up to the first one that is cut off; damage is an error.
pub fn read_raw(path: &Path) -> Result<RawLog, LogReadError> {
    parse_raw(&super::reader::read_log_bytes(path)?, path)
}

/// The records of a log in memory; damage is an error.
pub fn parse_raw(bytes: &[u8], path: &Path) -> Result<RawLog, LogReadError> {
    parse_raw_with(bytes, path, OnDamage::Fail)
}

pub(crate) fn parse_raw_with(
    bytes: &[u8],
    path: &Path,
    on_damage: OnDamage,
) -> Result<RawLog, LogReadError> {
    let mut log = RawLog::default();
    let walk = walk_records(bytes, path, on_damage, |record| {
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
            _ => {}
        }
        Ok(())
    })?;
    log.truncated = walk.truncated;
    log.damaged = walk.damaged;
    Ok(log)
}

/// The first difference between two logs' messages (topic, log time, payload
/// bytes, in file order), or `None` when they are the same.
pub fn first_difference(a: &RawLog, b: &RawLog) -> Option<String> {
    let topics = |log: &RawLog| -> HashMap<u16, String> {
        log.channels
            .iter()
            .map(|c| (c.id, c.topic.clone()))
            .collect()
    };
    let (topics_a, topics_b) = (topics(a), topics(b));
    fn key<'a>(
        log: &'a RawLog,
        topics: &'a HashMap<u16, String>,
        i: usize,
    ) -> Option<(&'a str, u64, &'a [u8])> {
        log.messages.get(i).map(|(h, d)| {
            (
                topics.get(&h.channel_id).map_or("", String::as_str),
                h.log_time,
                d.as_slice(),
            )
        })
    }
    let seconds = |ns: u64| ns as f64 * 1e-9;
    for i in 0..a.messages.len().max(b.messages.len()) {
        match (key(a, &topics_a, i), key(b, &topics_b, i)) {
            (Some(x), Some(y)) if x == y => continue,
            (Some((ta, la, da)), Some((tb, lb, db))) => {
                let what = if ta != tb {
                    format!("topic {ta} vs {tb}")
                } else if la != lb {
                    format!("log time {la} ns vs {lb} ns")
                } else {
                    let at = da.iter().zip(db).position(|(p, q)| p != q);
                    format!(
                        "payload differs ({} vs {} bytes{})",
                        da.len(),
                        db.len(),
                        at.map_or(String::new(), |k| format!(", first at byte {k}"))
                    )
                };
                return Some(format!("message {i} ({ta} at t = {:.3} s): {what}", seconds(la)));
            }
            (Some((t, l, _)), None) => {
                return Some(format!(
                    "the original has more messages: message {i} ({t} at t = {:.3} s) is missing from the replay",
                    seconds(l)
                ))
            }
            (None, Some((t, l, _))) => {
                return Some(format!(
                    "the replay has more messages: message {i} ({t} at t = {:.3} s) is not in the original",
                    seconds(l)
                ))
            }
            (None, None) => unreachable!("i < the longer length"),
        }
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;

    fn log(messages: &[(u16, u64, &[u8])]) -> RawLog {
        let channel = |id: u16, topic: &str| Channel {
            id,
            schema_id: 0,
            topic: topic.into(),
            message_encoding: "protobuf".into(),
            metadata: Default::default(),
        };
        RawLog {
            channels: vec![channel(1, "/agents"), channel(2, "/metrics")],
            messages: messages
                .iter()
                .enumerate()
                .map(|(k, &(channel_id, log_time, data))| {
                    let header = MessageHeader {
                        channel_id,
                        sequence: k as u32,
                        log_time,
                        publish_time: log_time,
                    };
                    (header, data.to_vec())
                })
                .collect(),
            ..RawLog::default()
        }
    }

    #[test]
    fn identical_logs_have_no_difference() {
        let a = log(&[(1, 0, b"{}"), (2, 5, b"[1]")]);
        assert_eq!(first_difference(&a, &a.clone()), None);
    }

    #[test]
    fn each_kind_of_difference_is_named() {
        let a = log(&[(1, 0, b"{}"), (2, 5_000_000, b"abcd")]);
        let payload = log(&[(1, 0, b"{}"), (2, 5_000_000, b"abXd")]);
        assert_eq!(
            first_difference(&a, &payload).unwrap(),
            "message 1 (/metrics at t = 0.005 s): payload differs (4 vs 4 bytes, first at byte 2)"
        );
        let time = log(&[(1, 0, b"{}"), (2, 6_000_000, b"abcd")]);
        assert!(first_difference(&a, &time)
            .unwrap()
            .ends_with("log time 5000000 ns vs 6000000 ns"));
        let topic = log(&[(2, 0, b"{}")]);
        assert!(first_difference(&a, &topic)
            .unwrap()
            .ends_with("topic /agents vs /metrics"));
        let shorter = log(&[(1, 0, b"{}")]);
        assert!(first_difference(&a, &shorter)
            .unwrap()
            .starts_with("the original has more messages: message 1"));
        assert!(first_difference(&shorter, &a)
            .unwrap()
            .starts_with("the replay has more messages: message 1"));
    }
}
