//! One `horizon up` per set name on this machine: an exclusive `flock` on
//! `/tmp/horizon/<set>.lock` (the holder's pid written inside), held for as
//! long as `horizon up` runs. The kernel releases the lock when the
//! process dies, however it dies, so a `kill -9` never blocks the next
//! `horizon up`. `/tmp` rather than `/run`: it needs no root and exists on
//! every Linux machine; the directory is created world-writable and sticky
//! like /tmp itself, so that two users can each run their own sets.

use std::fs::{File, OpenOptions};
use std::io::{Read, Seek, Write};
use std::os::unix::fs::PermissionsExt;
use std::os::unix::io::AsRawFd;
use std::path::PathBuf;

/// Where the lock files live.
pub const LOCK_DIR: &str = "/tmp/horizon";

/// The lock file of set `set`.
pub fn lock_path(set: &str) -> PathBuf {
    PathBuf::from(LOCK_DIR).join(format!("{set}.lock"))
}

/// The held lock of one set; released when dropped (or the process dies).
pub struct Instance {
    _file: File,
    /// The lock file.
    pub path: PathBuf,
}

fn flock(f: &File, op: libc::c_int) -> bool {
    // SAFETY: flock on a file descriptor we own.
    unsafe { libc::flock(f.as_raw_fd(), op | libc::LOCK_NB) == 0 }
}

fn holder_pid(f: &mut File) -> Option<u32> {
    let mut s = String::new();
    f.rewind().ok()?;
    f.read_to_string(&mut s).ok()?;
    s.trim().parse().ok()
}

/// Takes the lock of `set`, or says who holds it: `Err` names the pid of
/// the `horizon up` holding it and the file.
pub fn acquire(set: &str) -> Result<Instance, String> {
    let dir = PathBuf::from(LOCK_DIR);
    if !dir.is_dir() {
        std::fs::create_dir_all(&dir).map_err(|e| format!("{}: cannot create: {e}", dir.display()))?;
        let _ = std::fs::set_permissions(&dir, std::fs::Permissions::from_mode(0o1777));
    }
    let path = lock_path(set);
    let mut file = OpenOptions::new()
        .read(true)
        .write(true)
        .create(true)
        .truncate(false)
        .open(&path)
        .map_err(|e| format!("{}: cannot open the set's lock file: {e}", path.display()))?;
    if !flock(&file, libc::LOCK_EX) {
        let pid = holder_pid(&mut file).map_or("an unknown pid".to_string(), |p| format!("pid {p}"));
        return Err(format!(
            "set {set:?} is already up: `horizon up` {pid} holds {} (stop it, or choose another --set)",
            path.display()
        ));
    }
    file.set_len(0)
        .and_then(|_| file.rewind())
        .and_then(|_| writeln!(file, "{}", std::process::id()))
        .map_err(|e| format!("{}: cannot write the pid: {e}", path.display()))?;
    Ok(Instance { _file: file, path })
}

/// The pid of the `horizon up` holding set `set`, or `None` when no one does.
pub fn holder(set: &str) -> Option<u32> {
    let mut file = File::open(lock_path(set)).ok()?;
    if flock(&file, libc::LOCK_SH) {
        // SAFETY: as in `flock`.
        unsafe { libc::flock(file.as_raw_fd(), libc::LOCK_UN) };
        return None;
    }
    Some(holder_pid(&mut file).unwrap_or(0))
}
