//! Where a log's bytes go: each channel alone, compressed the way the writer
//! compresses it, and each `/agents` field's share of that (what the channel
//! saves without it). `nsbsim bench --log-size` prints this.

use std::io::Cursor;

use mcap::records::MessageHeader;

use super::raw::RawLog;
use super::writer::{write_options, CHUNK_SIM_SECONDS};
use super::{proto, AGENTS_TOPIC};

/// One channel of a log: how many messages and bytes.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct ChannelSize {
    pub topic: String,
    pub messages: usize,
    /// Sum of the payloads, B.
    pub raw: u64,
    /// The channel alone in an MCAP file with the writer's chunking and
    /// compression, minus the same file without messages, B.
    pub compressed: u64,
}

/// What one `/agents` field costs: the channel's compressed bytes with it
/// minus without it (every agent's occurrence of the field dropped).
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct FieldSize {
    pub field: String,
    /// B per agent per logged tick, raw.
    pub raw: f64,
    /// B per agent per logged tick, after compression.
    pub compressed: f64,
}

/// `messages` (log time, payload) as one channel of an MCAP file written
/// with the writer's options and its simulated-time chunking; the file's size, B.
fn mcap_size<'a>(messages: impl Iterator<Item = (u64, &'a [u8])>) -> u64 {
    let mut w = write_options(String::new(), String::new())
        .create(Cursor::new(Vec::new()))
        .expect("writing to memory cannot fail");
    let channel = w
        .add_channel(0, "c", "protobuf", &Default::default())
        .expect("writing to memory cannot fail");
    let mut last_chunk = 0u64;
    for (sequence, (log_time, data)) in messages.enumerate() {
        let header = MessageHeader {
            channel_id: channel,
            sequence: sequence as u32,
            log_time,
            publish_time: log_time,
        };
        w.write_to_known_channel(&header, data)
            .expect("writing to memory cannot fail");
        if log_time - last_chunk >= (CHUNK_SIM_SECONDS * 1e9) as u64 {
            w.flush().expect("writing to memory cannot fail");
            last_chunk = log_time;
        }
    }
    w.finish().expect("writing to memory cannot fail");
    w.into_inner().into_inner().len() as u64
}

/// The compressed bytes of `messages` as one channel, without the file's fixed overhead.
pub fn compressed_size<'a>(messages: impl Iterator<Item = (u64, &'a [u8])> + Clone) -> u64 {
    mcap_size(messages).saturating_sub(mcap_size(std::iter::empty()))
}

/// Every channel of `log`, in channel order.
pub fn channel_sizes(log: &RawLog) -> Vec<ChannelSize> {
    log.channels
        .iter()
        .map(|c| {
            let of = || {
                log.messages
                    .iter()
                    .filter(|(h, _)| h.channel_id == c.id)
                    .map(|(h, d)| (h.log_time, d.as_slice()))
            };
            ChannelSize {
                topic: c.topic.clone(),
                messages: of().count(),
                raw: of().map(|(_, d)| d.len() as u64).sum(),
                compressed: compressed_size(of()),
            }
        })
        .collect()
}

/// Copies the next field of `buf` (key and value) to `out` unless its tag is
/// `drop`; `None` when `buf` is not protobuf.
fn copy_field(
    buf: &mut &[u8],
    drop: u32,
    out: &mut Vec<u8>,
) -> Option<(u32, std::ops::Range<usize>)> {
    let start = *buf;
    let (tag, wire) = prost::encoding::decode_key(buf).ok()?;
    let value_start = start.len() - buf.len();
    prost::encoding::skip_field(wire, tag, buf, Default::default()).ok()?;
    let end = start.len() - buf.len();
    if tag != drop {
        out.extend_from_slice(&start[..end]);
    }
    Some((tag, value_start..end))
}

/// An `nsbsim.Agents` payload with field `tag` of every agent dropped, at the wire level.
fn without_agent_field(payload: &[u8], tag: u32) -> Option<Vec<u8>> {
    let mut out = Vec::with_capacity(payload.len());
    let mut buf = payload;
    while !buf.is_empty() {
        let start = payload.len() - buf.len();
        let mut field = Vec::new();
        let (t, range) = copy_field(&mut buf, 0, &mut field)?;
        if t != 2 {
            out.extend_from_slice(&field);
            continue;
        }
        // `agents` (tag 2): key, length, the agent; rebuilt without the field.
        let value = &payload[start + range.start..start + range.end];
        let mut inner = value;
        let len = prost::encoding::decode_varint(&mut inner).ok()? as usize;
        let mut agent = &inner[..len];
        let mut kept = Vec::with_capacity(len);
        while !agent.is_empty() {
            copy_field(&mut agent, tag, &mut kept)?;
        }
        prost::encoding::encode_key(2, prost::encoding::WireType::LengthDelimited, &mut out);
        prost::encoding::encode_varint(kept.len() as u64, &mut out);
        out.extend_from_slice(&kept);
    }
    Some(out)
}

/// Each field of `nsbsim.Agent` with its raw and compressed bytes per agent
/// per logged tick in `log`'s `/agents`, and the whole channel's (field `"all"`).
pub fn agent_field_sizes(log: &RawLog, agents: usize) -> Vec<FieldSize> {
    let Some(channel) = log.channels.iter().find(|c| c.topic == AGENTS_TOPIC) else {
        return Vec::new();
    };
    let messages: Vec<(u64, &[u8])> = log
        .messages
        .iter()
        .filter(|(h, _)| h.channel_id == channel.id)
        .map(|(h, d)| (h.log_time, d.as_slice()))
        .collect();
    let per = (messages.len() * agents.max(1)) as f64;
    let raw: u64 = messages.iter().map(|(_, d)| d.len() as u64).sum();
    let all = compressed_size(messages.iter().copied());
    let mut out = vec![FieldSize {
        field: "all".into(),
        raw: raw as f64 / per,
        compressed: all as f64 / per,
    }];
    let fields = proto::fields("Agent").expect("nsbsim.proto has Agent");
    for (name, tag) in fields {
        let stripped: Vec<(u64, Vec<u8>)> = messages
            .iter()
            .map(|&(t, d)| (t, without_agent_field(d, tag).unwrap_or_else(|| d.to_vec())))
            .collect();
        let raw_without: u64 = stripped.iter().map(|(_, d)| d.len() as u64).sum();
        let without = compressed_size(stripped.iter().map(|(t, d)| (*t, d.as_slice())));
        out.push(FieldSize {
            field: name,
            raw: (raw - raw_without) as f64 / per,
            compressed: (all as f64 - without as f64) / per,
        });
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use prost::Message;

    #[test]
    fn dropping_a_field_removes_exactly_its_bytes() {
        let v = Some(proto::Vec2 { x: 1.5, y: -2.0 });
        let agent = proto::Agent {
            q: v,
            v,
            clearance: Some(0.25),
            ..Default::default()
        };
        let msg = proto::Agents {
            t: 1.0,
            agents: vec![agent, agent],
        };
        let stripped = without_agent_field(&msg.encode_to_vec(), 10).unwrap();
        let back = proto::Agents::decode(&*stripped).unwrap();
        let want = proto::Agent {
            clearance: None,
            ..agent
        };
        assert_eq!(back.agents, vec![want, want]);
        assert_eq!(back.t, 1.0);
        // Each agent loses one key byte and 4 value bytes (its length prefix stays 1 byte).
        assert_eq!(msg.encode_to_vec().len() - stripped.len(), 2 * 5);
    }

    #[test]
    fn repeated_bytes_compress_and_random_ones_do_not() {
        let same = vec![7u8; 100_000];
        let c = compressed_size([(0, same.as_slice())].into_iter());
        assert!(c < 1_000, "{c}");
        let mut x = 1u64;
        let noise: Vec<u8> = (0..100_000)
            .map(|_| {
                x = x
                    .wrapping_mul(6364136223846793005)
                    .wrapping_add(1442695040888963407);
                (x >> 56) as u8
            })
            .collect();
        let c = compressed_size([(0, noise.as_slice())].into_iter());
        assert!(c > 99_000, "{c}");
    }
}
