//! What a log's own world allows its messages to hold. A chunk's size is
//! capped, but one decoded message can still be far larger than its bytes
//! (an empty `Agent` is 2 bytes on the wire and over 100 in memory; an
//! empty message record 31 bytes and a kept header more), and zstd packs
//! gigabytes of such repeats in kilobytes. So before any message is kept or
//! decoded, its count on its topic, its size and the number of entries of
//! each repeated field are checked against the world the log embeds: a
//! message beyond them is damage, never an allocation.

use std::collections::HashMap;

use mcap::records::Record;

use super::*;

/// Bytes one agent may take in an `/agents` message or a summary: the
/// largest real one is about 300 (a summary's, every optional field set);
/// the bound leaves room for writers we do not know.
const AGENT_BYTES: u64 = 4096;
/// Bytes of a message besides its per-agent part (`/metrics`, the summary's head).
const FIXED_BYTES: u64 = 64 << 10;
/// `/events` lines a tick may bring per agent and obstacle (switches,
/// saturation, contacts), and besides them (phases, the run's end).
const EVENTS_PER_ENTITY: u64 = 4;
const EVENTS_PER_TICK: u64 = 16;

/// The limits of one world, as messages see them.
#[derive(Debug, Clone, Copy)]
struct Bounds {
    agents: u64,
    obstacles: u64,
    /// Messages of one per-tick topic: every tick, the first and one spare.
    messages: u64,
    phases: u64,
}

impl Bounds {
    fn of(world: &crate::world::World) -> Bounds {
        Bounds {
            agents: world.agents.len() as u64,
            obstacles: world.obstacles.len() as u64,
            messages: world.ticks().saturating_add(2),
            phases: world.formation.phases.len() as u64 + 1,
        }
    }

    /// Contacts a summary may list: each pair (agent–agent, agent–obstacle)
    /// can start one a tick at most.
    fn contacts(&self) -> u64 {
        let pairs = self.agents.saturating_mul(self.agents + self.obstacles);
        pairs.saturating_mul(self.messages)
    }

    /// Most messages a channel of `topic` may hold.
    fn count(&self, topic: &str) -> u64 {
        match topic {
            SUMMARY_TOPIC => 1,
            EVENTS_TOPIC => {
                let per_tick = (self.agents + self.obstacles) * EVENTS_PER_ENTITY + EVENTS_PER_TICK;
                self.messages.saturating_mul(per_tick)
            }
            _ => self.messages,
        }
    }
}

/// How many times field `tag` occurs at the top level of protobuf `payload`;
/// `None` when it is not protobuf (its decoder then says why).
fn occurrences(mut payload: &[u8], tag: u32) -> Option<u64> {
    let mut n = 0;
    while !payload.is_empty() {
        let (t, wire) = prost::encoding::decode_key(&mut payload).ok()?;
        prost::encoding::skip_field(wire, t, &mut payload, Default::default()).ok()?;
        n += (t == tag) as u64;
    }
    Some(n)
}

/// A message beyond its world: which one, and why.
pub(crate) struct Breach {
    pub message: String,
    pub why: String,
}

impl Breach {
    /// As damage is named: the message, where it lies, what is wrong.
    pub(crate) fn at(&self, place: &str) -> String {
        format!("{} ({place}): {}", self.message, self.why)
    }
}

/// Watches a walk's records in file order: learns the channels and the
/// world (its attachments and metadata, which nsbsim writes before any
/// message), and checks each message against that world.
#[derive(Default)]
pub(crate) struct Limits {
    topics: HashMap<u16, String>,
    counts: HashMap<u16, u64>,
    world: LogData,
    bounds: Option<Result<Bounds, String>>,
}

impl Limits {
    /// `Err` names the message and says why it exceeds what the log's world allows.
    pub(crate) fn check(&mut self, record: &Record) -> Result<(), Breach> {
        match record {
            Record::Channel(c) => {
                self.topics.entry(c.id).or_insert_with(|| c.topic.clone());
            }
            Record::Attachment { header, data, .. } => {
                let text = Some(String::from_utf8_lossy(data).into_owned());
                match header.name.as_str() {
                    WORLD_ATTACHMENT => self.world.world_text = text,
                    RESOLVED_ATTACHMENT => self.world.resolved_text = text,
                    _ => return Ok(()),
                }
                self.bounds = None;
            }
            Record::Metadata(m) if m.name == METADATA_NAME => {
                self.world.metadata = m.metadata.clone();
                self.bounds = None;
            }
            Record::Message { header, data } => return self.message(header, data),
            _ => {}
        }
        Ok(())
    }

    fn bounds(&mut self) -> Result<Bounds, String> {
        let world = &self.world;
        self.bounds
            .get_or_insert_with(|| {
                world_of(world, std::path::Path::new("the log"))
                    .map(|(w, _)| Bounds::of(&w))
                    .map_err(|e| {
                        let why = e.lines().next().unwrap_or_default().to_string();
                        format!("no world comes before it to bound it by ({why})")
                    })
            })
            .clone()
    }

    fn message(
        &mut self,
        header: &mcap::records::MessageHeader,
        data: &[u8],
    ) -> Result<(), Breach> {
        let topic = self
            .topics
            .get(&header.channel_id)
            .cloned()
            .unwrap_or_else(|| format!("channel {}", header.channel_id));
        let name = format!(
            "the {topic} message at log time {:.3} s",
            header.log_time as f64 * 1e-9
        );
        let breach = |why: String| Breach {
            message: name.clone(),
            why,
        };
        let bounds = self.bounds().map_err(breach)?;
        let count = self.counts.entry(header.channel_id).or_default();
        *count += 1;
        if *count > bounds.count(&topic) {
            return Err(breach(format!(
                "it is message {count} of its topic; the log's world allows {} ({} ticks)",
                bounds.count(&topic),
                bounds.messages - 2
            )));
        }
        content(&topic, data, &bounds).map_err(breach)
    }
}

/// Checks a message's size and its repeated fields against the world.
fn content(topic: &str, data: &[u8], b: &Bounds) -> Result<(), String> {
    let (max_bytes, fields): (u64, &[(u32, &str, u64)]) = match topic {
        AGENTS_TOPIC => (
            FIXED_BYTES + b.agents * AGENT_BYTES,
            &[(2, "agents", b.agents)],
        ),
        METRICS_TOPIC => (FIXED_BYTES, &[]),
        // Packed edges: at most n·(n − 1) of them, two varints of ≤ 5 bytes each.
        NETWORK_TOPIC => (
            FIXED_BYTES.saturating_add(b.agents.saturating_mul(b.agents).saturating_mul(10)),
            &[],
        ),
        SUMMARY_TOPIC => (
            u64::MAX,
            &[
                (9, "agents", b.agents),
                (10, "contacts", b.contacts()),
                (11, "phases", b.phases),
            ],
        ),
        _ => return Ok(()),
    };
    let size = data.len() as u64;
    if size > max_bytes {
        return Err(format!(
            "it is {size} bytes; the log's world ({} agents) allows {max_bytes}",
            b.agents
        ));
    }
    for &(tag, what, most) in fields {
        match occurrences(data, tag) {
            Some(n) if n > most => {
                return Err(format!(
                    "it holds {n} {what}; the log's world allows {most}"
                ))
            }
            _ => {}
        }
    }
    Ok(())
}
