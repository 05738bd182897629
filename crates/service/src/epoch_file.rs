//! The epoch file (`--epoch-file PATH`): run time 0 of a set, shared by
//! services that are started, or restarted, one by one (systemd units)
//! rather than together by `horizon run` with one `--epoch-ns`.
//!
//! The file holds one decimal CLOCK_MONOTONIC time in ns and a newline. It
//! is written once per start of the set, atomically (a temporary file in
//! the same folder, then a rename: a reader sees the old file or the whole
//! new one, never a part), by `horizon deploy epoch` (the set's oneshot
//! epoch unit, a few seconds ahead so that every service is set up by
//! then), and read by each service when it starts. A service restarted
//! later reads the same epoch, now in the past, and joins the set's clock
//! as a restarted one does under `horizon run`. CLOCK_MONOTONIC starts
//! again at boot, so the file belongs in a folder a reboot empties
//! (`/run/horizon-NAME/`, the unit's `RuntimeDirectory=`).

use std::io::{Read, Write};
use std::path::Path;

/// The largest epoch file (bytes): 20 digits and a newline, with room.
pub const MAX_EPOCH_FILE_BYTES: u64 = 64;

/// Reads the epoch (ns) from `path`; the error names the file and what was
/// expected.
pub fn read_epoch_file(path: &Path) -> Result<u64, String> {
    let bad = |why: String| format!("--epoch-file {}: {why}", path.display());
    let meta = std::fs::metadata(path).map_err(|e| bad(e.to_string()))?;
    if !meta.is_file() {
        return Err(bad("expected a regular file (not a directory, FIFO or device)".into()));
    }
    let mut bytes = Vec::new();
    std::fs::File::open(path)
        .and_then(|f| f.take(MAX_EPOCH_FILE_BYTES + 1).read_to_end(&mut bytes))
        .map_err(|e| bad(e.to_string()))?;
    let text = std::str::from_utf8(&bytes).unwrap_or("");
    let expected = || {
        bad(format!(
            "expected one CLOCK_MONOTONIC time in ns (decimal digits and a newline, at most {MAX_EPOCH_FILE_BYTES} bytes), got {:?}",
            String::from_utf8_lossy(&bytes[..bytes.len().min(MAX_EPOCH_FILE_BYTES as usize)])
        ))
    };
    if bytes.len() as u64 > MAX_EPOCH_FILE_BYTES {
        return Err(expected());
    }
    text.trim().parse::<u64>().map_err(|_| expected())
}

/// Writes `epoch_ns` to `path` atomically (temporary file beside it, synced,
/// then renamed over it).
pub fn write_epoch_file(path: &Path, epoch_ns: u64) -> Result<(), String> {
    let name = path.file_name().ok_or_else(|| format!("{}: expected a file path", path.display()))?;
    let tmp = path.with_file_name(format!(".{}.tmp-{}", name.to_string_lossy(), std::process::id()));
    let written = std::fs::File::create(&tmp)
        .and_then(|mut f| f.write_all(format!("{epoch_ns}\n").as_bytes()).and_then(|_| f.sync_all()))
        .and_then(|_| std::fs::rename(&tmp, path));
    written.map_err(|e| {
        let _ = std::fs::remove_file(&tmp);
        format!("{}: cannot write the epoch file: {e}", path.display())
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trip_and_refusals() {
        let dir = std::env::temp_dir().join(format!("horizon-epoch-file-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let f = dir.join("epoch");
        write_epoch_file(&f, 123_456_789_000).unwrap();
        assert_eq!(read_epoch_file(&f).unwrap(), 123_456_789_000);
        std::fs::write(&f, "soon\n").unwrap();
        let e = read_epoch_file(&f).unwrap_err();
        assert!(e.contains("--epoch-file") && e.contains("expected one CLOCK_MONOTONIC time"), "{e}");
        std::fs::write(&f, "1".repeat(100)).unwrap();
        assert!(read_epoch_file(&f).is_err());
        let e = read_epoch_file(&dir).unwrap_err();
        assert!(e.contains("regular file"), "{e}");
        assert!(read_epoch_file(&dir.join("missing")).is_err());
        let _ = std::fs::remove_dir_all(&dir);
    }
}
