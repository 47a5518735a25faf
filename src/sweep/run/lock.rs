//! `DIR/sweep.lock`: one writer per output directory. The file names its holder (pid, host,
//! the process's start time, the wall-clock start) so a second sweep is refused with a
//! message saying who holds it, and a lock left by a killed process (its pid gone, or reused
//! by a process that started later) is taken over with a note.

use crate::sweep::error::SweepError;
use crate::sweep::store::results::unix_now;
use serde::{Deserialize, Serialize};
use std::io::Write;
use std::path::{Path, PathBuf};

pub const LOCK_FILE: &str = "sweep.lock";

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Holder {
    pub pid: u32,
    pub host: String,
    /// The process's start, in clock ticks since boot (`/proc/PID/stat` field 22): tells a
    /// live holder from a later process that reuses its pid.
    pub proc_start_ticks: Option<u64>,
    pub started_unix_s: f64,
    /// What holds it: "sweep", "merge".
    pub command: String,
}

/// A held lock; removed when dropped (on every return path, error or not).
#[derive(Debug)]
pub struct Lock {
    path: PathBuf,
}

pub fn host_name() -> String {
    std::fs::read_to_string("/proc/sys/kernel/hostname")
        .or_else(|_| std::fs::read_to_string("/etc/hostname"))
        .map(|s| s.trim().to_string())
        .ok()
        .filter(|s| !s.is_empty())
        .or_else(|| std::env::var("HOSTNAME").ok())
        .unwrap_or_else(|| "unknown".into())
}

fn proc_start_ticks(pid: u32) -> Option<u64> {
    let stat = std::fs::read_to_string(format!("/proc/{pid}/stat")).ok()?;
    // The command name (field 2) may hold spaces and parentheses: fields after the last ')'.
    let rest = &stat[stat.rfind(')')? + 1..];
    rest.split_whitespace().nth(19)?.parse().ok()
}

/// Whether the holder is certainly gone: on this host, its pid is not running, or runs a
/// process that started at another time. A holder on another host is assumed alive.
fn is_stale(h: &Holder) -> bool {
    if h.host != host_name() || !Path::new("/proc/self/stat").exists() {
        return false;
    }
    match proc_start_ticks(h.pid) {
        None => true,
        Some(t) => h.proc_start_ticks.is_some_and(|s| s != t),
    }
}

/// Whether the lock text `text` names a holder that is certainly gone (or is unreadable).
pub fn holder_gone(text: &str) -> bool {
    serde_json::from_str::<Holder>(text).map_or(true, |h| is_stale(&h))
}

fn describe(h: &Holder) -> String {
    let age = (unix_now() - h.started_unix_s).max(0.0);
    format!(
        "a `{}` by pid {} on host {} started {age:.0} s ago",
        h.command, h.pid, h.host
    )
}

/// What [`Lock::claim`] found.
#[derive(Debug)]
pub enum Claim {
    /// Taken (or taken over from a holder that is certainly gone).
    Taken(Lock),
    /// Held by a process that may be alive, and the file's text (its identity for a
    /// caller that watches it for a heartbeat).
    Held(Holder, String),
}

impl Lock {
    /// Takes the lock of `dir` (which must exist). Held by a live process: a usage error
    /// (exit 2) naming it; left by a dead one: taken over, with a note on stderr.
    pub fn acquire(dir: &Path, command: &str) -> Result<Lock, SweepError> {
        let path = dir.join(LOCK_FILE);
        match Self::take(&path, command, true)? {
            Claim::Taken(l) => Ok(l),
            Claim::Held(h, _) => Err(SweepError::spec(
                "--out",
                format!(
                    "{} is in use by {} (lock {}); wait for it, or delete the lock if that process is gone",
                    dir.display(),
                    describe(&h),
                    path.display()
                ),
            )),
        }
    }

    /// Takes the lock file `path` (its directory must exist) unless a live process holds
    /// it; one left by a dead process is taken over with a note on stderr. Not synced to
    /// disk: a claim lost to a machine's crash only has its work done again.
    pub fn claim(path: &Path, command: &str) -> Result<Claim, SweepError> {
        Self::take(path, command, false)
    }

    fn take(path: &Path, command: &str, durable: bool) -> Result<Claim, SweepError> {
        let me = Holder {
            pid: std::process::id(),
            host: host_name(),
            proc_start_ticks: proc_start_ticks(std::process::id()),
            started_unix_s: unix_now(),
            command: command.into(),
        };
        let text = serde_json::to_string(&me).expect("holder serialises") + "\n";
        // Written whole to a private file and linked into place: the lock never exists
        // half-written, and link(2) fails if it exists (one winner among racing takers).
        let name = path.file_name().and_then(|n| n.to_str()).unwrap_or("lock");
        let tmp = path.with_file_name(format!("{name}.{}.{}.tmp", me.host, me.pid));
        std::fs::File::create(&tmp)
            .and_then(|mut f| {
                f.write_all(text.as_bytes())?;
                if durable {
                    f.sync_all()?;
                }
                Ok(())
            })
            .map_err(|e| {
                let _ = std::fs::remove_file(&tmp);
                SweepError::io(&tmp, e)
            })?;
        let result = Self::link(&tmp, path, durable);
        let _ = std::fs::remove_file(&tmp);
        result
    }

    fn link(tmp: &Path, path: &Path, durable: bool) -> Result<Claim, SweepError> {
        for _ in 0..3 {
            match std::fs::hard_link(tmp, path) {
                Ok(()) => {
                    return Ok(Claim::Taken(Lock {
                        path: path.to_path_buf(),
                    }))
                }
                Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => {
                    let held = match std::fs::read_to_string(path) {
                        Ok(t) => t,
                        // Released between link and read: try again.
                        Err(e) if e.kind() == std::io::ErrorKind::NotFound => continue,
                        Err(e) => return Err(SweepError::io(path, e)),
                    };
                    match serde_json::from_str::<Holder>(&held) {
                        Ok(h) if !is_stale(&h) => return Ok(Claim::Held(h, held)),
                        Ok(h) => eprintln!(
                            "note: {}: taking over the lock left by {} (no longer running)",
                            path.display(),
                            describe(&h)
                        ),
                        // An unsynced claim emptied by a machine's crash: its holder is gone.
                        Err(_) if !durable => {
                            eprintln!("note: {}: taking over an unreadable claim", path.display())
                        }
                        Err(_) => {
                            return Err(SweepError::spec(
                                "--out",
                                format!(
                                    "{}: not a lock file this version reads; delete it",
                                    path.display()
                                ),
                            ))
                        }
                    }
                    // Another process may take it over at the same time: link(2) decides.
                    let _ = std::fs::remove_file(path);
                }
                Err(e) => return Err(SweepError::io(path, e)),
            }
        }
        Err(SweepError::other(format!(
            "{}: could not take the lock (another process keeps taking it)",
            path.display()
        )))
    }

    /// Marks the lock as alive (its modification time set to now): a holder on another host
    /// cannot be checked by pid, so watchers take an unchanging lock for a dead one.
    pub fn heartbeat(&self) {
        if let Ok(f) = std::fs::OpenOptions::new().write(true).open(&self.path) {
            let _ = f.set_modified(std::time::SystemTime::now());
        }
    }
}

impl Drop for Lock {
    fn drop(&mut self) {
        let _ = std::fs::remove_file(&self.path);
    }
}
