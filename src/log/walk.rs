//! Every record of an MCAP file in order, read so that no byte of the file can
//! make a reader allocate more than the file holds or believe damaged data:
//! every length is bounded by the bytes present before anything is allocated,
//! every chunk is decompressed (its output bounded by the size it declares,
//! itself capped at [`MAX_CHUNK_BYTES`]) and its CRC checked before any of its
//! records is used, and the data-section, summary and attachment CRCs are
//! checked where the file has them.

use std::borrow::Cow;
use std::io::Read;
use std::path::Path;

use mcap::records::{op, ChunkHeader, Record};
use mcap::sans_io::{LinearReadEvent, LinearReader, LinearReaderOptions};

use super::bounds::Limits;
use super::LogReadError;

/// The most a chunk's records may hold uncompressed: 1 GiB. nsbsim closes its
/// chunks at [`super::CHUNK_BYTES`]; other writers use a few MiB. A chunk that
/// declares more is treated as damaged instead of being allocated.
pub const MAX_CHUNK_BYTES: u64 = 1 << 30;

/// What a walk does with a damaged chunk or record.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum OnDamage {
    /// An error naming it (`check`, `report`, `compare`, `--replay`).
    Fail,
    /// Skip it, note it, and keep the rest (`recover`).
    Skip,
}

/// How a walk went, when it did not fail.
#[derive(Debug, Clone, Default)]
pub(crate) struct Walk {
    /// Why the file is incomplete: cut off mid-record, or without a footer.
    pub truncated: Option<String>,
    /// With [`OnDamage::Skip`]: what was damaged and skipped, one line each.
    pub damaged: Vec<String>,
}

fn seconds(ns: u64) -> f64 {
    ns as f64 * 1e-9
}

/// How a chunk is named in messages: its number in the file (from 1), its
/// log-time range as its header states it, and where it starts.
fn chunk_name(index: usize, header: &ChunkHeader, offset: u64) -> String {
    format!(
        "chunk {index} (log time {:.3}–{:.3} s, at byte {offset})",
        seconds(header.message_start_time),
        seconds(header.message_end_time)
    )
}

/// A chunk's records, uncompressed, once their size and CRC check out.
fn chunk_records<'a>(header: &ChunkHeader, data: &'a [u8]) -> Result<Cow<'a, [u8]>, String> {
    let declared = header.uncompressed_size;
    if declared > MAX_CHUNK_BYTES {
        return Err(format!(
            "it declares {declared} bytes uncompressed, more than the {MAX_CHUNK_BYTES} a chunk may hold"
        ));
    }
    let records: Cow<[u8]> = match header.compression.as_str() {
        "" => Cow::Borrowed(data),
        "zstd" => {
            let mut out = Vec::with_capacity(declared.min(16 * data.len() as u64 + 64) as usize);
            zstd::stream::read::Decoder::with_buffer(data)
                .and_then(|d| d.take(declared + 1).read_to_end(&mut out))
                .map_err(|e| format!("it does not decompress ({e})"))?;
            Cow::Owned(out)
        }
        other => return Err(format!("its compression {other:?} is not supported")),
    };
    if records.len() as u64 != declared {
        return Err(format!(
            "its records are {} bytes uncompressed, its header says {declared}",
            records.len()
        ));
    }
    if header.uncompressed_crc != 0 {
        let computed = crc32fast::hash(&records);
        if computed != header.uncompressed_crc {
            return Err(format!(
                "its CRC does not match (stored {:#010x}, computed {computed:#010x})",
                header.uncompressed_crc
            ));
        }
    }
    Ok(records)
}

/// The records framed in a chunk's uncompressed bytes, each with where it
/// starts in them, every length checked against what is left.
fn split_records(mut bytes: &[u8]) -> Result<Vec<(usize, Record<'_>)>, String> {
    let (mut out, total) = (Vec::new(), bytes.len());
    while !bytes.is_empty() {
        let at = total - bytes.len();
        if bytes.len() < 9 {
            return Err(format!("{} stray bytes after its last record", bytes.len()));
        }
        let opcode = bytes[0];
        let len = u64::from_le_bytes(bytes[1..9].try_into().expect("8 bytes"));
        let rest = &bytes[9..];
        if len > rest.len() as u64 {
            return Err(format!(
                "a record (opcode {opcode:#04x}) claims {len} bytes, {} are left",
                rest.len()
            ));
        }
        let (body, tail) = rest.split_at(len as usize);
        if opcode == op::CHUNK {
            return Err("it holds a chunk inside a chunk".into());
        }
        out.push((
            at,
            mcap::parse_record(opcode, body)
                .map_err(|e| format!("a record (opcode {opcode:#04x}) does not parse: {e}"))?,
        ));
        bytes = tail;
    }
    Ok(out)
}

/// Walks every record of an MCAP file in order (chunks checked, then
/// unpacked), calling `visit` on each, and says whether the file is
/// incomplete. Damage in the file is an error with [`OnDamage::Fail`], and is
/// skipped (and listed in [`Walk::damaged`]) with [`OnDamage::Skip`].
pub(crate) fn walk_records(
    bytes: &[u8],
    path: &Path,
    on_damage: OnDamage,
    mut visit: impl FnMut(Record) -> Result<(), LogReadError>,
) -> Result<Walk, LogReadError> {
    if !bytes.starts_with(mcap::MAGIC) {
        return Err(LogReadError::NotMcap { path: path.into() });
    }
    let damaged = |message: String| LogReadError::Damaged {
        path: path.into(),
        message,
    };
    let complete = bytes.len() >= 2 * mcap::MAGIC.len() && bytes.ends_with(mcap::MAGIC);
    let mut reader = LinearReader::new_with_options(
        LinearReaderOptions::default()
            .with_skip_end_magic(true)
            .with_emit_chunks(true)
            .with_record_length_limit(bytes.len())
            .with_validate_data_section_crc(true)
            .with_validate_summary_section_crc(true),
    );
    let mut walk = Walk::default();
    let mut rest = bytes;
    let mut chunks = 0;
    let mut saw_footer = false;
    let mut record_start = mcap::MAGIC.len() as u64;
    let mut limits = Limits::default();
    let note = |walk: &mut Walk, message: String| match on_damage {
        OnDamage::Fail => Err(damaged(message)),
        OnDamage::Skip => {
            walk.damaged.push(message);
            Ok(())
        }
    };
    while let Some(event) = reader.next_event() {
        let (at, record) = match event {
            Ok(LinearReadEvent::ReadRequest(need)) => {
                let n = need.min(rest.len());
                reader.insert(n).copy_from_slice(&rest[..n]);
                reader.notify_read(n);
                rest = &rest[n..];
                continue;
            }
            Ok(LinearReadEvent::Record { data, opcode }) => {
                let at = record_start;
                record_start += 9 + data.len() as u64;
                match mcap::parse_record(opcode, data) {
                    Ok(Record::Chunk { header, data }) => {
                        chunks += 1;
                        let name = chunk_name(chunks, &header, at);
                        match chunk_records(&header, &data) {
                            Ok(r) => match split_records(&r) {
                                Ok(records) => {
                                    for (k, record) in records {
                                        match limits.check(&record) {
                                            Ok(()) => visit(record)?,
                                            Err(why) => note(
                                                &mut walk,
                                                why.at(&format!("{name}, byte {k} of its records")),
                                            )?,
                                        }
                                    }
                                }
                                Err(why) => note(&mut walk, format!("{name} is damaged: {why}"))?,
                            },
                            Err(why) => note(&mut walk, format!("{name} is damaged: {why}"))?,
                        }
                        continue;
                    }
                    Ok(r) => (at, r),
                    Err(e) => {
                        note(
                            &mut walk,
                            format!(
                                "the record at byte {at} (opcode {opcode:#04x}) is damaged: {e}"
                            ),
                        )?;
                        continue;
                    }
                }
            }
            // The reader's own words for this ("length exceeds limit") are
            // its internals: a cut file simply stops inside its last record.
            Err(_) if !complete => {
                walk.truncated = Some(format!(
                    "the file ends inside the record at byte {record_start} (the run that wrote it was cut off)"
                ));
                return Ok(walk);
            }
            // The damage already noted explains the data section's CRC.
            Err(mcap::McapError::BadDataCrc { .. }) if !walk.damaged.is_empty() => return Ok(walk),
            Err(e) => {
                let message = match e {
                    mcap::McapError::BadDataCrc { saved, calculated } => format!(
                        "the data section's CRC does not match (stored {saved:#010x}, computed {calculated:#010x}): a record outside the chunks is damaged"
                    ),
                    mcap::McapError::BadSummaryCrc { saved, calculated } => format!(
                        "the summary section's CRC does not match (stored {saved:#010x}, computed {calculated:#010x})"
                    ),
                    e => format!(
                        "the records after byte {} cannot be read ({e})",
                        record_start
                    ),
                };
                note(&mut walk, message)?;
                return Ok(walk);
            }
        };
        saw_footer |= matches!(record, Record::Footer(_));
        match limits.check(&record) {
            Ok(()) => visit(record)?,
            Err(why) => note(&mut walk, why.at(&format!("the record at byte {at}")))?,
        }
    }
    if !(complete && saw_footer) {
        walk.truncated =
            Some("the file has no footer: the run that wrote it did not finish".into());
    }
    Ok(walk)
}
