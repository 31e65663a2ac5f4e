//! Reading an input file, boundedly: only a regular file (never a device, a
//! FIFO or a folder, which could block or never end), and at most a cap.

use std::io::{Error, ErrorKind, Read};
use std::path::Path;

/// The largest world (or sweep) file read, bytes: 64 MiB.
pub const MAX_WORLD_BYTES: u64 = 64 << 20;

/// What a file that is not a regular file is ("a FIFO", "a folder", …), or
/// `None` for a regular file.
pub(crate) fn not_regular(meta: &std::fs::Metadata) -> Option<&'static str> {
    use std::os::unix::fs::FileTypeExt;
    let t = meta.file_type();
    Some(if t.is_file() {
        return None;
    } else if t.is_dir() {
        "a folder"
    } else if t.is_fifo() {
        "a FIFO"
    } else if t.is_char_device() {
        "a character device"
    } else if t.is_block_device() {
        "a block device"
    } else if t.is_socket() {
        "a socket"
    } else {
        "not a file"
    })
}

/// The bytes of the regular file at `path` (symlinks followed), or an error
/// saying what it is instead; larger than `max_bytes` is an error too.
pub(crate) fn read_regular_file(path: &Path, max_bytes: Option<u64>) -> Result<Vec<u8>, Error> {
    // stat before open: opening a FIFO for reading blocks until a writer comes.
    let meta = std::fs::metadata(path)?;
    if let Some(kind) = not_regular(&meta) {
        return Err(Error::new(
            ErrorKind::InvalidInput,
            format!("it is {kind}, not a regular file"),
        ));
    }
    let too_big = |n: u64| {
        Error::new(
            ErrorKind::InvalidInput,
            format!("it is larger than the limit of {n} bytes"),
        )
    };
    if let Some(max) = max_bytes.filter(|&m| meta.len() > m) {
        return Err(too_big(max));
    }
    let file = std::fs::File::open(path)?;
    let mut bytes = Vec::new();
    // Bounded even if the file grows while it is read.
    let limit = max_bytes.map_or(u64::MAX, |m| m + 1);
    file.take(limit).read_to_end(&mut bytes)?;
    match max_bytes {
        Some(max) if bytes.len() as u64 > max => Err(too_big(max)),
        _ => Ok(bytes),
    }
}

/// [`read_regular_file`] as UTF-8 text, capped at [`MAX_WORLD_BYTES`].
pub(crate) fn read_world_text(path: &Path) -> Result<String, Error> {
    let bytes = read_regular_file(path, Some(MAX_WORLD_BYTES))?;
    String::from_utf8(bytes).map_err(|e| Error::new(ErrorKind::InvalidData, e))
}
