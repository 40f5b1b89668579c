//! Writing results: CSV and JSON files, and the output folder.
//!
//! The output folder is staged ([`Staging`]) and moved into place only when
//! a run has completed, so a failed or interrupted run never leaves a
//! half-written result, and never touches what it did not write:
//!
//! - `--out` may name a folder that does not exist, or one that an earlier
//!   run made. Such a folder holds the marker file [`MARKER`], which lists
//!   every file the run wrote; it is replaced whole. Anything else (a folder
//!   with other files in it, an empty folder isoloci did not make, a file, a
//!   device, a symbolic link, a marked folder holding a symbolic link, a
//!   read-only one) is refused before any work is done.
//! - Beside the target the run uses three names, all carrying its PID:
//!   `.NAME.partial-PID` (the staging folder), `.NAME.old-PID` (the previous
//!   results while they change places with the new ones) and
//!   `.NAME.trash-PID` (what is being deleted). They must not exist when the
//!   run starts (after the stale ones of killed runs are cleaned up), and
//!   nothing is ever renamed onto an existing path.
//! - The staging folder is removed on every exit path: errors and panics
//!   (its `Drop`), and the terminating signals ([`remove_staging_on_signals`],
//!   installed by the binary). The final replace is a critical section: a
//!   signal arriving during it waits until the results have changed places,
//!   so it either removes the unfinished results (the previous ones kept) or
//!   finds the new ones in place ([`late_signal`]: the run then finishes and
//!   says so).
//! - Every folder isoloci deletes is deleted with its marker last, so a
//!   deletion cut short (SIGKILL, a permission) leaves a folder that still
//!   holds the marker. The next run into the same target removes such
//!   folders of processes no longer running (restoring `.NAME.old-PID` when
//!   the target is missing), and says so; what it cannot remove it reports
//!   and leaves, without failing.
//! - Parent folders the run had to create are removed again if it fails.

use serde::Serialize;
use std::path::{Path, PathBuf};

/// An I/O failure, with the path it concerns.
#[derive(Debug, thiserror::Error)]
#[error("{}: {error}", path.display())]
pub struct IoError {
    /// The file or folder.
    pub path: PathBuf,
    /// The underlying error. It is part of the message, so it is not also
    /// chained as a source (the message would say it twice).
    pub error: std::io::Error,
}

pub(crate) fn io(path: &Path) -> impl FnOnce(std::io::Error) -> IoError + '_ {
    move |error| IoError {
        path: path.to_path_buf(),
        error,
    }
}

pub use crate::app::csv::{Csv, flag, num, push_num};

/// Writes `value` as pretty JSON to `path` with the keys of every object in
/// alphabetical order (non-finite numbers become null): the form of the
/// files whose records are built field by field in the studies.
pub fn write_json_sorted<T: Serialize + ?Sized>(path: &Path, value: &T) -> Result<(), IoError> {
    let value = serde_json::to_value(value).map_err(|e| IoError {
        path: path.to_path_buf(),
        error: e.into(),
    })?;
    write_json(path, &value)
}

/// Writes `value` as pretty JSON to `path` (non-finite numbers become null).
pub fn write_json<T: Serialize + ?Sized>(path: &Path, value: &T) -> Result<(), IoError> {
    let text = serde_json::to_string_pretty(value).map_err(|e| IoError {
        path: path.to_path_buf(),
        error: e.into(),
    })?;
    std::fs::write(path, text + "\n").map_err(io(path))
}

/// The marker file of a results folder: it says the folder was made by
/// `isoloci run` and lists every file the run wrote, one relative path per
/// line after the header.
pub const MARKER: &str = ".isoloci-results";

const MARKER_HEADER: &str = "# isoloci results folder. Every file listed below was written by `isoloci run`;\n# a later run into this folder replaces it whole. Do not add files here: a folder\n# holding files isoloci did not write is refused.";

/// Why a results folder cannot be written where asked.
#[derive(Debug, thiserror::Error)]
#[error("{}: {why}; {hint}", path.display())]
pub struct Refused {
    /// The target folder.
    pub path: PathBuf,
    /// What is there.
    pub why: String,
    /// What to do.
    pub hint: &'static str,
}

const HINT: &str = "name a folder that does not exist yet, or one an earlier `isoloci run` made (nothing was written)";

/// Writing a results folder failed: refused before starting, or an I/O error.
#[derive(Debug, thiserror::Error)]
pub enum OutputError {
    /// The target cannot receive results (an input error).
    #[error(transparent)]
    Refused(#[from] Refused),
    /// Reading or writing failed.
    #[error(transparent)]
    Io(#[from] IoError),
}

fn refuse(path: &Path, why: impl Into<String>) -> Refused {
    Refused {
        path: path.to_path_buf(),
        why: why.into(),
        hint: HINT,
    }
}

/// What an entry of a folder is.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Kind {
    /// A regular file.
    File,
    /// A folder (listed with a trailing `/`).
    Dir,
    /// Something isoloci never writes: a symbolic link, a device, a socket,
    /// a pipe (what it is, for the message).
    Other(&'static str),
}

/// Every entry below `dir`, as relative paths with `/` separators, sorted,
/// with what each is; folders are listed with a trailing `/`. Symbolic
/// links are not followed.
fn entries(dir: &Path) -> Result<Vec<(String, Kind)>, IoError> {
    fn walk(dir: &Path, prefix: &str, out: &mut Vec<(String, Kind)>) -> Result<(), IoError> {
        for e in std::fs::read_dir(dir).map_err(io(dir))? {
            let e = e.map_err(io(dir))?;
            let name = format!("{prefix}{}", e.file_name().to_string_lossy());
            let ty = e.file_type().map_err(io(&e.path()))?;
            if ty.is_dir() {
                out.push((format!("{name}/"), Kind::Dir));
                walk(&e.path(), &format!("{name}/"), out)?;
            } else if ty.is_file() {
                out.push((name, Kind::File));
            } else if ty.is_symlink() {
                out.push((name, Kind::Other("a symbolic link")));
            } else {
                out.push((name, Kind::Other("a device, socket or pipe")));
            }
        }
        Ok(())
    }
    let mut out = Vec::new();
    walk(dir, "", &mut out)?;
    out.sort_by(|a, b| a.0.cmp(&b.0));
    Ok(out)
}

/// What the marker of a folder says.
#[derive(Debug, Clone, PartialEq)]
enum Marker {
    /// There is none.
    Missing,
    /// There is one, but isoloci did not write it (why).
    Foreign(String),
    /// The files it lists.
    Lists(Vec<String>),
}

/// The marker of `dir` (a symbolic link or a folder named like the marker
/// is not one; neither is a file without its header).
fn marker_of(dir: &Path) -> Marker {
    let path = dir.join(MARKER);
    match std::fs::symlink_metadata(&path) {
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Marker::Missing,
        Err(e) => return Marker::Foreign(format!("it cannot be inspected: {e}")),
        Ok(m) if !m.file_type().is_file() => return Marker::Foreign("not a regular file".into()),
        Ok(_) => {}
    }
    let text = match std::fs::read_to_string(&path) {
        Ok(t) => t,
        Err(e) => return Marker::Foreign(format!("it cannot be read: {e}")),
    };
    let mut lines = text.lines();
    if lines.next() != MARKER_HEADER.lines().next() {
        return Marker::Foreign("bad header".into());
    }
    Marker::Lists(
        lines
            .filter(|l| !l.starts_with('#') && !l.is_empty())
            .map(str::to_string)
            .collect(),
    )
}

/// The files a marker lists, or None if `dir` holds no marker isoloci wrote.
#[cfg(test)]
fn marked_files(dir: &Path) -> Option<Vec<String>> {
    match marker_of(dir) {
        Marker::Lists(l) => Some(l),
        _ => None,
    }
}

/// Whether `dir` holds a marker file (the sign of a folder isoloci made;
/// its content is not read: a deletion cut short may have rewritten it).
fn holds_marker(dir: &Path) -> bool {
    std::fs::symlink_metadata(dir).is_ok_and(|m| m.file_type().is_dir())
        && std::fs::symlink_metadata(dir.join(MARKER)).is_ok_and(|m| m.file_type().is_file())
}

/// What is at the target path now.
#[derive(Debug, Clone, PartialEq)]
enum Target {
    /// Nothing: the results folder will be created.
    Absent,
    /// A results folder of an earlier run, holding only what it lists.
    Previous,
}

/// Checks that `path` may receive a run's results: it does not exist, or it
/// is a writable folder an earlier run made, holding nothing but the files
/// and folders its marker lists.
fn inspect(path: &Path) -> Result<Target, Refused> {
    let meta = match std::fs::symlink_metadata(path) {
        Ok(m) => m,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(Target::Absent),
        Err(e) => return Err(refuse(path, format!("cannot be inspected ({e})"))),
    };
    let ty = meta.file_type();
    if ty.is_symlink() {
        return Err(refuse(path, "is a symbolic link, which isoloci did not make"));
    }
    if ty.is_file() {
        return Err(refuse(path, "is a file, not a results folder"));
    }
    if !ty.is_dir() {
        return Err(refuse(path, "is a device, socket or pipe, not a results folder"));
    }
    let found = entries(path).map_err(|e| refuse(path, format!("cannot be read ({})", e.error)))?;
    let listed = match marker_of(path) {
        Marker::Lists(l) => l,
        Marker::Foreign(why) => {
            return Err(refuse(
                path,
                format!("holds a {MARKER} that is not a marker isoloci wrote ({why})"),
            ));
        }
        Marker::Missing if found.is_empty() => {
            return Err(refuse(path, "is an existing empty folder that isoloci did not make"));
        }
        Marker::Missing => {
            return Err(refuse(
                path,
                format!(
                    "holds files that isoloci did not write (no {MARKER} marker; first: {})",
                    found[0].0
                ),
            ));
        }
    };
    if let Some((f, Kind::Other(what))) = found.iter().find(|(_, k)| matches!(k, Kind::Other(_))) {
        return Err(refuse(
            path,
            format!("holds {f}, {what}, which the earlier run did not make"),
        ));
    }
    let foreign = found.iter().map(|(e, _)| e.as_str()).find(|&e| {
        e != MARKER && !listed.iter().any(|l| l == e) && !(e.ends_with('/') && listed.iter().any(|l| l.starts_with(e)))
    });
    if let Some(f) = foreign {
        return Err(refuse(
            path,
            format!("holds {f}, which the earlier run did not write (it is not in {MARKER})"),
        ));
    }
    // Replacing the folder deletes what is in it: every folder in it must
    // be writable, or the deletion would fail once the new results are in.
    let dirs = std::iter::once(path.to_path_buf()).chain(
        found
            .iter()
            .filter(|(_, k)| *k == Kind::Dir)
            .map(|(e, _)| path.join(e.trim_end_matches('/'))),
    );
    for d in dirs {
        if std::fs::symlink_metadata(&d).is_ok_and(|m| m.permissions().readonly()) {
            return Err(refuse(
                path,
                format!(
                    "is read-only ({} has no write permission), so the earlier results in it cannot be replaced (make it writable, chmod -R u+w)",
                    d.display()
                ),
            ));
        }
    }
    Ok(Target::Previous)
}

/// Whether process `pid` is still running (None: cannot tell here).
fn alive(pid: u32) -> Option<bool> {
    if cfg!(target_os = "linux") {
        Some(Path::new("/proc").join(pid.to_string()).exists())
    } else {
        None
    }
}

/// The names a run uses beside its target, with what each holds.
const TAGS: [(&str, Stale); 3] = [
    (".partial-", Stale::Partial),
    (".old-", Stale::Old),
    (".trash-", Stale::Trash),
];

/// What a folder a run leaves beside its target held.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
enum Stale {
    /// Unfinished results (`.NAME.partial-PID`).
    Partial,
    /// The previous results, moved aside while the new ones took their
    /// place (`.NAME.old-PID`).
    Old,
    /// Results being deleted (`.NAME.trash-PID`).
    Trash,
}

/// `parent/.NAME{tag}PID`.
fn sibling(parent: &Path, name: &str, tag: &str, pid: u32) -> PathBuf {
    parent.join(format!(".{name}{tag}{pid}"))
}

/// Removes the folders a killed run into `target` left beside it (those of
/// [`TAGS`] that hold isoloci's marker, of processes no longer running),
/// restoring the previous results (`.NAME.old-PID`) when the target is
/// missing. Returns what it did, for people; what it cannot remove or
/// restore is said and left (a later run tries again).
fn clean_stale(parent: &Path, name: &str, target: &Path) -> Vec<String> {
    let mut notes = Vec::new();
    let Ok(rd) = std::fs::read_dir(parent) else {
        return notes;
    };
    let mut stale: Vec<(Stale, PathBuf, u32)> = Vec::new();
    for e in rd.flatten() {
        let file = e.file_name().to_string_lossy().into_owned();
        for (tag, what) in TAGS {
            let Some(pid) = file
                .strip_prefix(&format!(".{name}{tag}"))
                .and_then(|p| p.parse::<u32>().ok())
            else {
                continue;
            };
            if !holds_marker(&e.path()) {
                continue;
            }
            // A folder with this process's own PID that it is not using is
            // a killed run's whose PID has been reused.
            let own = pid == std::process::id();
            if own && live().iter().any(|l| l.uses(&e.path())) {
                continue;
            }
            match if own { Some(false) } else { alive(pid) } {
                Some(false) => stale.push((what, e.path(), pid)),
                Some(true) => {}
                None => notes.push(format!(
                    "left {} alone: cannot tell whether process {pid} still runs",
                    e.path().display()
                )),
            }
        }
    }
    stale.sort();
    for (what, path, pid) in stale {
        let missing = std::fs::symlink_metadata(target).is_err();
        if what == Stale::Old && missing {
            match std::fs::rename(&path, target) {
                Ok(()) => notes.push(format!(
                    "restored the previous results to {} from {} (process {pid} was killed while replacing them)",
                    target.display(),
                    path.display()
                )),
                Err(e) => notes.push(format!(
                    "could not restore the previous results from {} to {} ({e}); left them there",
                    path.display(),
                    target.display()
                )),
            }
            continue;
        }
        match remove_tree(&path) {
            Ok(()) => notes.push(format!(
                "removed {}, left by process {pid}, which was killed before it finished",
                path.display()
            )),
            Err(e) => notes.push(format!(
                "could not remove {}, left by process {pid} ({}); left it (remove it by hand)",
                path.display(),
                e.error
            )),
        }
    }
    notes
}

/// Deletes the folder `dir`, which isoloci made, with its marker last: a
/// deletion cut short leaves a folder that still holds the marker, which
/// the next run recognises. Files that appear meanwhile (workers still
/// writing when a signal came) are deleted on another pass.
fn remove_tree(dir: &Path) -> Result<(), IoError> {
    /// Deletes what is in `dir` (the top-level marker too unless `keep`).
    fn contents(dir: &Path, keep: Option<&str>) -> Result<(), IoError> {
        let rd = match std::fs::read_dir(dir) {
            Ok(rd) => rd,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(()),
            Err(e) => return Err(io(dir)(e)),
        };
        for e in rd {
            let e = e.map_err(io(dir))?;
            let path = e.path();
            if keep.is_some_and(|k| e.file_name() == k) {
                continue;
            }
            let gone = if e.file_type().map_err(io(&path))?.is_dir() {
                contents(&path, None)?;
                std::fs::remove_dir(&path)
            } else {
                std::fs::remove_file(&path)
            };
            match gone {
                Err(e) if e.kind() != std::io::ErrorKind::NotFound => return Err(io(&path)(e)),
                _ => {}
            }
        }
        Ok(())
    }
    let marker = dir.join(MARKER);
    for _ in 0..3 {
        contents(dir, Some(MARKER))?;
        match std::fs::remove_file(&marker) {
            Err(e) if e.kind() != std::io::ErrorKind::NotFound => return Err(io(&marker)(e)),
            _ => {}
        }
        match std::fs::remove_dir(dir) {
            Ok(()) => return Ok(()),
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(()),
            Err(e) if e.kind() == std::io::ErrorKind::DirectoryNotEmpty => {
                // Something was created after the marker went: mark the
                // folder again before deleting what appeared.
                std::fs::write(&marker, format!("{MARKER_HEADER}\n# (being removed)\n")).map_err(io(&marker))?;
            }
            Err(e) => return Err(io(dir)(e)),
        }
    }
    Err(IoError {
        path: dir.to_path_buf(),
        error: std::io::Error::new(
            std::io::ErrorKind::DirectoryNotEmpty,
            "files kept appearing in it while it was being deleted",
        ),
    })
}

/// A staging folder of this process, for the signal handler.
#[derive(Debug)]
struct Live {
    /// The staging folder.
    tmp: PathBuf,
    /// Where the results go.
    target: PathBuf,
    /// The previous results while they change places with the new ones.
    old: PathBuf,
    /// The name of what is being deleted.
    trash: PathBuf,
    /// The parent folders created for it (deepest last).
    created: Vec<PathBuf>,
    /// Whether the results are in place.
    committed: bool,
}

impl Live {
    /// Whether `path` is one of the names this run uses.
    fn uses(&self, path: &Path) -> bool {
        [&self.tmp, &self.old, &self.trash].iter().any(|p| p.as_path() == path)
    }
}

/// The staging folders of this process: those a signal must remove, and
/// those already committed (kept, so that a signal after the commit is told
/// apart from one before any run).
static LIVE: std::sync::Mutex<Vec<Live>> = std::sync::Mutex::new(Vec::new());

fn live() -> std::sync::MutexGuard<'static, Vec<Live>> {
    LIVE.lock().unwrap_or_else(|p| p.into_inner())
}

/// Set by the signal handler before it removes the unfinished results:
/// from then on, a write that fails is the interruption's doing.
static INTERRUPTED: std::sync::atomic::AtomicBool = std::sync::atomic::AtomicBool::new(false);

/// A terminating signal that arrived after the results were in place
/// (0: none).
static LATE_SIGNAL: std::sync::atomic::AtomicI32 = std::sync::atomic::AtomicI32::new(0);

/// Whether a signal is removing the unfinished results (the process is
/// about to exit): an error seen now is a consequence, not news.
pub fn interrupted() -> bool {
    INTERRUPTED.load(std::sync::atomic::Ordering::SeqCst)
}

/// The last terminating signal received, set by the signal itself (not by
/// the handler thread, which may not have run yet).
static RECEIVED: std::sync::OnceLock<std::sync::Arc<std::sync::atomic::AtomicUsize>> = std::sync::OnceLock::new();

/// The terminating signal that arrived after the results had been moved
/// into place, if one did: the run was not stopped, and its caller (which
/// asks once the commit is done) says so. A signal received by then is
/// such a one even if the handler thread has not yet looked at it: one
/// before the commit would have held the commit up and ended the process.
pub fn late_signal() -> Option<i32> {
    let received = RECEIVED
        .get()
        .map_or(0, |r| r.load(std::sync::atomic::Ordering::SeqCst) as i32);
    match LATE_SIGNAL.load(std::sync::atomic::Ordering::SeqCst) {
        0 if received == 0 => None,
        0 => Some(received),
        s => Some(s),
    }
}

/// Removes a staging folder even while other threads may still write into
/// it: it is first renamed away (a new file can then no longer be created
/// under its old path) to its trash name, unless something is there, then
/// deleted, its marker last; then the parents created for it, if empty.
fn discard(l: &Live) {
    let free = std::fs::symlink_metadata(&l.trash).is_err();
    let gone = if free && std::fs::rename(&l.tmp, &l.trash).is_ok() {
        &l.trash
    } else {
        &l.tmp
    };
    // What cannot be deleted keeps its marker: the next run removes it.
    let _ = remove_tree(gone);
    for p in l.created.iter().rev() {
        let _ = std::fs::remove_dir(p);
    }
}

/// The signals whose default action ends the process and that can be
/// caught (SIGPIPE is not among them: Rust programs ignore it, and a closed
/// pipe is an I/O error).
#[cfg(unix)]
fn terminating() -> Vec<i32> {
    use signal_hook::consts::signal::{
        SIGALRM, SIGHUP, SIGINT, SIGPROF, SIGQUIT, SIGTERM, SIGUSR1, SIGUSR2, SIGVTALRM, SIGXCPU, SIGXFSZ,
    };
    #[allow(unused_mut)]
    let mut v = vec![
        SIGHUP, SIGINT, SIGQUIT, SIGTERM, SIGUSR1, SIGUSR2, SIGALRM, SIGVTALRM, SIGPROF, SIGXCPU, SIGXFSZ,
    ];
    // SIGPOLL: terminating on Linux, ignored by default elsewhere.
    #[cfg(target_os = "linux")]
    v.push(signal_hook::consts::signal::SIGIO);
    v
}

/// Installs handlers for the terminating signals (SIGHUP, SIGINT, SIGQUIT,
/// SIGTERM, SIGUSR1, SIGUSR2, SIGALRM, SIGVTALRM, SIGPROF, SIGXCPU,
/// SIGXFSZ, and SIGIO on Linux). A signal before the results are in place
/// removes every unfinished staging folder and exits with status 128 + the
/// signal number; one after it lets the run finish ([`late_signal`]). The
/// binary calls it once; the library never installs handlers by itself.
#[cfg(unix)]
pub fn remove_staging_on_signals() -> std::io::Result<()> {
    let received = RECEIVED.get_or_init(Default::default);
    for sig in terminating() {
        signal_hook::flag::register_usize(sig, std::sync::Arc::clone(received), sig as usize)?;
    }
    let mut signals = signal_hook::iterator::Signals::new(terminating())?;
    std::thread::spawn(move || {
        for sig in signals.forever() {
            // Waits while the results change places (see `commit`).
            let live = live();
            if live.iter().any(|l| !l.committed) {
                INTERRUPTED.store(true, std::sync::atomic::Ordering::SeqCst);
                for l in live.iter().filter(|l| !l.committed) {
                    discard(l);
                    eprintln!(
                        "interrupted: removed the unfinished results {}; {} was left as it was",
                        l.tmp.display(),
                        l.target.display()
                    );
                }
                std::process::exit(128 + sig);
            }
            if live.iter().any(|l| l.committed) {
                LATE_SIGNAL.store(sig, std::sync::atomic::Ordering::SeqCst);
                continue;
            }
            std::process::exit(128 + sig);
        }
    });
    Ok(())
}

/// On platforms without POSIX signals nothing is installed.
#[cfg(not(unix))]
pub fn remove_staging_on_signals() -> std::io::Result<()> {
    Ok(())
}

/// Holds the final replace for `ISOLOCI_TEST_COMMIT_PAUSE_MS`
/// milliseconds, if set: the tests use it to send a signal at that moment
/// (tests/bad_input.rs); nothing else sets it.
fn pause_for_tests() {
    if let Some(ms) = std::env::var("ISOLOCI_TEST_COMMIT_PAUSE_MS")
        .ok()
        .and_then(|v| v.parse::<u64>().ok())
    {
        std::thread::sleep(std::time::Duration::from_millis(ms.min(10_000)));
    }
}

/// Whether an I/O error says that the user may not write there (an input
/// error: the `--out` argument), not that writing failed.
fn not_allowed(e: &std::io::Error) -> bool {
    matches!(
        e.kind(),
        std::io::ErrorKind::PermissionDenied | std::io::ErrorKind::ReadOnlyFilesystem
    )
}

/// A results folder being filled; [`Staging::commit`] moves it into place.
/// Dropped without commit, it removes itself and any parent folder it had
/// to create.
#[derive(Debug)]
pub struct Staging {
    tmp: PathBuf,
    target: PathBuf,
    old: PathBuf,
    trash: PathBuf,
    committed: bool,
    notes: Vec<String>,
}

/// What a commit did besides moving the results into place.
#[derive(Debug)]
pub struct Committed {
    /// Where the results are.
    pub path: PathBuf,
    /// What did not go as it should and is left for people (the previous
    /// results could not be deleted).
    pub warnings: Vec<String>,
}

impl Staging {
    /// Checks `target` (see the module docs), removes stale staging folders
    /// of killed runs into it and starts a staging folder beside it. Refused
    /// targets (the user may not write there) are an input error and nothing
    /// is written.
    pub fn new(target: &Path) -> Result<Staging, OutputError> {
        let name = match target.file_name() {
            Some(n)
                if target
                    .components()
                    .next_back()
                    .is_some_and(|c| matches!(c, std::path::Component::Normal(_))) =>
            {
                n.to_string_lossy().into_owned()
            }
            _ => return Err(refuse(target, "does not end in a folder name").into()),
        };
        let parent = match target.parent() {
            Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
            _ => PathBuf::from("."),
        };
        // The nearest existing ancestor must be a folder; the missing ones
        // are created (and removed again if the run fails).
        let mut missing = Vec::new();
        let mut up = parent.as_path();
        loop {
            match std::fs::metadata(up) {
                Ok(m) if m.is_dir() => break,
                Ok(_) => {
                    return Err(refuse(target, format!("cannot be made: {} is not a folder", up.display())).into());
                }
                Err(_) => {
                    missing.push(up.to_path_buf());
                    match up.parent() {
                        Some(p) if !p.as_os_str().is_empty() => up = p,
                        _ => break,
                    }
                }
            }
        }
        let notes = if missing.is_empty() {
            clean_stale(&parent, &name, target)
        } else {
            Vec::new()
        };
        inspect(target)?;
        let pid = std::process::id();
        let [tmp, old, trash] = [".partial-", ".old-", ".trash-"].map(|tag| sibling(&parent, &name, tag, pid));
        // Nothing is ever renamed onto an existing path.
        if let Some(p) = [&tmp, &old, &trash]
            .into_iter()
            .find(|p| std::fs::symlink_metadata(p).is_ok())
        {
            return Err(refuse(
                target,
                format!(
                    "cannot be staged: {} is in the way (isoloci uses that name while it writes the results; move it away)",
                    p.display()
                ),
            )
            .into());
        }
        let mut created = Vec::new();
        for p in missing.iter().rev() {
            match std::fs::create_dir(p) {
                Ok(()) => created.push(p.clone()),
                Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => {}
                Err(error) => {
                    for c in created.iter().rev() {
                        let _ = std::fs::remove_dir(c);
                    }
                    if not_allowed(&error) {
                        return Err(refuse(
                            target,
                            format!("cannot be made: creating {} failed ({error})", p.display()),
                        )
                        .into());
                    }
                    return Err(IoError { path: p.clone(), error }.into());
                }
            }
        }
        // Registered before it exists: a signal from now on removes it.
        live().push(Live {
            tmp: tmp.clone(),
            target: target.to_path_buf(),
            old: old.clone(),
            trash: trash.clone(),
            created,
            committed: false,
        });
        let staging = Staging {
            tmp,
            target: target.to_path_buf(),
            old,
            trash,
            committed: false,
            notes,
        };
        let made = std::fs::create_dir(&staging.tmp)
            .map_err(io(&staging.tmp))
            .and_then(|()| {
                let marker = staging.tmp.join(MARKER);
                std::fs::write(&marker, format!("{MARKER_HEADER}\n# (being written)\n")).map_err(io(&marker))
            });
        match made {
            Ok(()) => Ok(staging),
            // Dropping `staging` removes what was made.
            Err(e) if not_allowed(&e.error) => Err(refuse(
                target,
                format!(
                    "cannot be written: creating {} beside it failed ({})",
                    e.path.display(),
                    e.error
                ),
            )
            .into()),
            Err(e) => Err(e.into()),
        }
    }

    /// The folder to write into.
    pub fn dir(&self) -> &Path {
        &self.tmp
    }

    /// What the start-up did besides creating the staging folder (stale
    /// folders of killed runs removed or restored), for people.
    pub fn notes(&self) -> &[String] {
        &self.notes
    }

    /// Writes the marker listing every staged file and replaces `target`
    /// with the staged folder (the target is checked again first: it may
    /// have changed while the run was going). The previous results change
    /// places with the new ones while a signal waits; then they are
    /// deleted, and what cannot be deleted is a warning, not a failure: the
    /// new results are in place.
    pub fn commit(mut self) -> Result<Committed, OutputError> {
        let files: Vec<String> = entries(&self.tmp)?
            .into_iter()
            .filter(|(f, k)| f != MARKER && *k != Kind::Dir)
            .map(|(f, _)| f)
            .collect();
        let marker = self.tmp.join(MARKER);
        std::fs::write(&marker, format!("{MARKER_HEADER}\n{}\n", files.join("\n"))).map_err(io(&marker))?;
        let mut warnings = Vec::new();
        // A signal waits from here until the results have changed places.
        let mut live = live();
        pause_for_tests();
        let previous = inspect(&self.target)? == Target::Previous;
        if let Some(p) = [&self.old, &self.trash]
            .into_iter()
            .find(|p| std::fs::symlink_metadata(p).is_ok())
        {
            return Err(refuse(
                &self.target,
                format!(
                    "cannot be replaced: {} appeared while the run was going (isoloci uses that name to move the previous results aside)",
                    p.display()
                ),
            )
            .into());
        }
        if previous {
            std::fs::rename(&self.target, &self.old).map_err(io(&self.target))?;
            if let Err(error) = std::fs::rename(&self.tmp, &self.target) {
                // Put the previous result back before reporting.
                let _ = std::fs::rename(&self.old, &self.target);
                return Err(IoError {
                    path: self.target.clone(),
                    error,
                }
                .into());
            }
        } else {
            std::fs::rename(&self.tmp, &self.target).map_err(io(&self.target))?;
        }
        self.committed = true;
        if let Some(l) = live.iter_mut().find(|l| l.tmp == self.tmp) {
            l.committed = true;
        }
        let trash = if previous && std::fs::rename(&self.old, &self.trash).is_ok() {
            self.trash.clone()
        } else {
            self.old.clone()
        };
        drop(live);
        if previous && let Err(e) = remove_tree(&trash) {
            warnings.push(format!(
                "the new results are in {}, but the previous ones, moved to {}, could not be deleted ({e}); the next run into {} deletes them (they keep their {MARKER}), or delete them by hand",
                self.target.display(),
                trash.display(),
                self.target.display()
            ));
        }
        Ok(Committed {
            path: self.target.clone(),
            warnings,
        })
    }
}

impl Drop for Staging {
    fn drop(&mut self) {
        if !self.committed {
            let mut live = live();
            if let Some(i) = live.iter().position(|l| l.tmp == self.tmp) {
                let l = live.remove(i);
                discard(&l);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_run_folder_is_replaced_but_nothing_else_is_touched() {
        let d = tempfile::tempdir().unwrap();
        let out = d.path().join("a/b/out");
        let s = Staging::new(&out).unwrap();
        std::fs::write(s.dir().join("x.csv"), "1").unwrap();
        s.commit().unwrap();
        assert_eq!(marked_files(&out).unwrap(), vec!["x.csv".to_string()]);
        // A second run replaces it.
        let s = Staging::new(&out).unwrap();
        std::fs::write(s.dir().join("y.csv"), "2").unwrap();
        s.commit().unwrap();
        assert!(!out.join("x.csv").exists() && out.join("y.csv").exists());
        // A file that isoloci did not write makes the folder foreign.
        std::fs::write(out.join("NOTES"), "mine").unwrap();
        let e = Staging::new(&out).unwrap_err();
        assert!(e.to_string().contains("NOTES"), "{e}");
        assert_eq!(std::fs::read_to_string(out.join("NOTES")).unwrap(), "mine");
        // A failed run removes the parents it created.
        let fresh = d.path().join("p/q/r");
        drop(Staging::new(&fresh).unwrap());
        assert!(!d.path().join("p").exists());
    }
}
