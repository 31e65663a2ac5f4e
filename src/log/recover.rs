//! `nsbsim recover`: a cut-off log (a killed run) rewritten as a finished file.

use std::fs::File;
use std::io::BufWriter;
use std::path::Path;

use foxglove::Encode;
use mcap::records::MessageHeader;
use mcap::{Attachment, Writer};

use super::raw::{parse_raw_with, RawLog};
use super::writer::{finish_file, mcap_writer};
use super::{
    Event, LogData, LogError, LogReadError, OnDamage, RunSummary, EVENTS_TOPIC, SUMMARY_TOPIC,
};
use crate::world::World;

/// What `recover` wrote.
#[derive(Debug, Clone)]
pub struct Recovered {
    pub messages: usize,
    /// Simulated time of the last message kept, s.
    pub t: f64,
    /// Why the input was incomplete, or `None` when it was a finished log.
    pub truncated: Option<String>,
    /// The damaged chunks and records left out, one line each.
    pub damaged: Vec<String>,
}

impl Recovered {
    /// The input was a finished, undamaged log (copied as it was).
    pub fn was_complete(&self) -> bool {
        self.truncated.is_none() && self.damaged.is_empty()
    }
}

#[derive(Debug, thiserror::Error)]
pub enum RecoverError {
    #[error("{path}: recover writes a new file; give an output path other than the input")]
    SameFile { path: std::path::PathBuf },
    #[error("{path}: nothing to recover: it holds no world (no world.toml or resolved.toml attachment){}", why.as_deref().map_or(String::new(), |w| format!("; {w}")))]
    Nothing {
        path: std::path::PathBuf,
        /// Why the file is incomplete, when it is.
        why: Option<String>,
    },
    #[error(transparent)]
    Read(#[from] LogReadError),
    #[error(transparent)]
    Write(#[from] LogError),
}

type Out = Writer<BufWriter<File>>;

/// Writes everything readable in `input` to `output` as a finished MCAP file:
/// the same schemas, channels, attachments, metadata and messages, plus an
/// `/events` line saying it was recovered and how far the run got, and, when
/// the input has no summary, the one `rebuild` makes from its logged ticks.
pub fn recover(
    input: &Path,
    output: &Path,
    rebuild: impl Fn(&LogData, &World) -> RunSummary,
) -> Result<Recovered, RecoverError> {
    if std::fs::canonicalize(input)
        .ok()
        .is_some_and(|a| std::fs::canonicalize(output).ok() == Some(a))
    {
        return Err(RecoverError::SameFile { path: input.into() });
    }
    let bytes = super::reader::read_log_bytes(input)?;
    let log = parse_raw_with(&bytes, input, OnDamage::Skip)?;
    // Without its world a log is no run to rebuild: no tool could read it.
    let worlds = [super::WORLD_ATTACHMENT, super::RESOLVED_ATTACHMENT];
    if !log
        .attachments
        .iter()
        .any(|a| worlds.contains(&a.name.as_str()))
    {
        return Err(RecoverError::Nothing {
            path: input.into(),
            why: log.truncated,
        });
    }
    // Read before the output is created, so nothing read depends on it.
    let data = super::parse_log_with(&bytes, input, OnDamage::Skip).ok();
    let mut file = mcap_writer(output, log.profile.clone(), log.library.clone())?;
    let partial = file.partial.clone();
    // Nothing half-written is left behind: a failed recover removes its file.
    let written = write_recovered(&mut file.mcap, &log, data, input, rebuild)
        .map_err(|source| LogError::mcap(&partial, source))
        .and_then(|t| finish_file(file).map(|()| t));
    let t = match written {
        Ok(t) => t,
        Err(e) => {
            let _ = std::fs::remove_file(&partial);
            return Err(e.into());
        }
    };
    Ok(Recovered {
        messages: log.messages.len(),
        t,
        truncated: log.truncated,
        damaged: log.damaged,
    })
}

/// Everything `recover` writes; returns the time of the last message kept, s.
fn write_recovered(
    w: &mut Out,
    log: &RawLog,
    data: Option<LogData>,
    input: &Path,
    rebuild: impl Fn(&LogData, &World) -> RunSummary,
) -> Result<f64, mcap::McapError> {
    let sequence = copy_records(w, log)?;
    let last = log.last_log_time();
    let t = last as f64 * 1e-9;
    let has_summary = log
        .messages
        .iter()
        .any(|(h, _)| log.topic(h.channel_id) == SUMMARY_TOPIC);
    let mut why: Vec<String> = log.truncated.iter().cloned().collect();
    if !log.damaged.is_empty() {
        why.push(format!("skipped as damaged: {}", log.damaged.join("; ")));
    }
    if !why.is_empty() {
        let why = why.join("; ");
        let note = format!(
            "log recovered by `nsbsim recover` from {}: {why}; it holds the run up to t = {t:.3} s{}",
            input.display(),
            if has_summary { "" } else { " and has no summary" }
        );
        write_recovered_event(w, log, sequence, last, note)?;
        if !has_summary {
            // A summary rebuilt from the logged ticks (marked incomplete), so the
            // tools that read `/summary` work on the recovered file too.
            let world = data
                .as_ref()
                .and_then(|d| super::world_of(d, input).ok())
                .map(|(w, _)| w);
            if let (Some(data), Some(world)) = (data, world) {
                let summary = rebuild(&data, &world);
                write_summary(w, log, sequence + 1, last, &summary)?;
            }
        }
    }
    Ok(t)
}

/// Schemas, channels, attachments, metadata and messages, with their ids;
/// returns the next free message sequence number.
fn copy_records(w: &mut Out, log: &RawLog) -> Result<u32, mcap::McapError> {
    for s in &log.schemas {
        w.add_schema_with_id(s.id, &s.name, &s.encoding, &s.data)?;
    }
    for c in &log.channels {
        w.add_channel_with_id(
            c.id,
            c.schema_id,
            &c.topic,
            &c.message_encoding,
            &c.metadata,
        )?;
    }
    for a in &log.attachments {
        w.attach(&Attachment {
            log_time: a.log_time,
            create_time: a.create_time,
            name: a.name.clone(),
            media_type: a.media_type.clone(),
            data: a.data.clone().into(),
        })?;
    }
    for md in &log.metadata {
        w.write_metadata(md)?;
    }
    let mut sequence = 0;
    for (header, data) in &log.messages {
        w.write_to_known_channel(header, data)?;
        sequence = sequence.max(header.sequence + 1);
    }
    Ok(sequence)
}

fn header(channel_id: u16, sequence: u32, log_time: u64) -> MessageHeader {
    MessageHeader {
        channel_id,
        sequence,
        log_time,
        publish_time: log_time,
    }
}

/// The `/events` line that says the file was recovered.
fn write_recovered_event(
    w: &mut Out,
    log: &RawLog,
    sequence: u32,
    last: u64,
    note: String,
) -> Result<(), mcap::McapError> {
    let Some(events) = log.channels.iter().find(|c| c.topic == EVENTS_TOPIC) else {
        return Ok(());
    };
    let event = Event::new(
        last as f64 * 1e-9,
        foxglove::messages::log::Level::Warning,
        "run",
        note,
    );
    let mut buf = Vec::new();
    event
        .to_foxglove()
        .encode(&mut buf)
        .expect("a Vec grows to fit");
    w.write_to_known_channel(&header(events.id, sequence, last), &buf)
}

fn write_summary(
    w: &mut Out,
    log: &RawLog,
    sequence: u32,
    last: u64,
    summary: &RunSummary,
) -> Result<(), mcap::McapError> {
    let Some(c) = log.channels.iter().find(|c| c.topic == SUMMARY_TOPIC) else {
        return Ok(());
    };
    let payload = super::proto::encode_summary(summary);
    w.write_to_known_channel(&header(c.id, sequence, last), &payload)
}
