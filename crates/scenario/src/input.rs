//! Reading an input file: regular files only, with a size cap, through a
//! bounded reader.
//!
//! The file's metadata is checked before it is opened, so a FIFO (which
//! would block the open or the read until a writer comes), a device
//! (`/dev/zero` never ends) or a directory is refused at once. The file is
//! then opened non-blocking (a FIFO swapped in between the check and the
//! open does not block either), checked again on the open handle, and read
//! through `take(cap + 1)`, so a file that grows, or a procfs-like file that
//! reports size 0, cannot make us read more than the cap.

use std::fs::File;
use std::io::{self, Read};
use std::path::Path;

use crate::limits::num;

/// Why an input file was not read; `Display` is the reason, without the path.
#[derive(Debug)]
pub enum InputError {
    /// Not found, no permission, …
    Io(io::Error),
    /// Not a regular file (FIFO, device, directory, socket).
    NotRegular(&'static str),
    /// Larger than the cap (bytes).
    TooLarge {
        /// The cap (bytes).
        cap: u64,
        /// The file's size, when known (bytes).
        size: Option<u64>,
    },
    /// Not UTF-8.
    NotText,
}

impl std::fmt::Display for InputError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            InputError::Io(e) => write!(f, "{e}"),
            InputError::NotRegular(what) => write!(f, "expected a regular file, got {what}"),
            InputError::TooLarge { cap, size } => {
                write!(f, "expected a file of at most {} ({cap} bytes)", mib(*cap))?;
                match size {
                    Some(s) => write!(f, ", got {s} bytes"),
                    None => write!(f, ", got more"),
                }
            }
            InputError::NotText => write!(f, "expected UTF-8 text, got other bytes"),
        }
    }
}

impl std::error::Error for InputError {}

impl From<InputError> for io::Error {
    fn from(e: InputError) -> io::Error {
        match e {
            InputError::Io(e) => e,
            other => io::Error::new(io::ErrorKind::InvalidInput, other.to_string()),
        }
    }
}

fn mib(bytes: u64) -> String {
    if bytes.is_multiple_of(1 << 20) {
        format!("{} MiB", bytes >> 20)
    } else {
        format!("{} MB", num(bytes as f64 / 1e6))
    }
}

fn kind(ft: std::fs::FileType) -> Option<&'static str> {
    if ft.is_file() {
        return None;
    }
    if ft.is_dir() {
        return Some("a directory");
    }
    #[cfg(unix)]
    {
        use std::os::unix::fs::FileTypeExt;
        if ft.is_fifo() {
            return Some("a FIFO (named pipe)");
        }
        if ft.is_char_device() {
            return Some("a character device");
        }
        if ft.is_block_device() {
            return Some("a block device");
        }
        if ft.is_socket() {
            return Some("a socket");
        }
    }
    Some("something other than a regular file")
}

/// `O_NONBLOCK` where its value is known (it has no effect on a regular file).
#[cfg(all(
    target_os = "linux",
    any(
        target_arch = "x86_64",
        target_arch = "x86",
        target_arch = "aarch64",
        target_arch = "arm",
        target_arch = "riscv64"
    )
))]
const O_NONBLOCK: i32 = 0o4000;

fn open(path: &Path) -> io::Result<File> {
    let mut o = std::fs::OpenOptions::new();
    o.read(true);
    #[cfg(all(
        target_os = "linux",
        any(
            target_arch = "x86_64",
            target_arch = "x86",
            target_arch = "aarch64",
            target_arch = "arm",
            target_arch = "riscv64"
        )
    ))]
    {
        use std::os::unix::fs::OpenOptionsExt;
        o.custom_flags(O_NONBLOCK);
    }
    o.open(path)
}

/// The bytes of the regular file `path`, at most `cap` of them.
pub fn read_bytes(path: &Path, cap: u64) -> Result<Vec<u8>, InputError> {
    let meta = std::fs::metadata(path).map_err(InputError::Io)?;
    if let Some(what) = kind(meta.file_type()) {
        return Err(InputError::NotRegular(what));
    }
    if meta.len() > cap {
        return Err(InputError::TooLarge { cap, size: Some(meta.len()) });
    }
    let file = open(path).map_err(InputError::Io)?;
    let meta = file.metadata().map_err(InputError::Io)?;
    if let Some(what) = kind(meta.file_type()) {
        return Err(InputError::NotRegular(what));
    }
    let mut out = Vec::with_capacity(meta.len().min(cap) as usize);
    file.take(cap + 1).read_to_end(&mut out).map_err(InputError::Io)?;
    if out.len() as u64 > cap {
        return Err(InputError::TooLarge { cap, size: None });
    }
    Ok(out)
}

/// The text of the regular file `path`, at most `cap` bytes of UTF-8.
pub fn read_text(path: &Path, cap: u64) -> Result<String, InputError> {
    String::from_utf8(read_bytes(path, cap)?).map_err(|_| InputError::NotText)
}
