//! Where results are written, and the rules that keep them safe.
//!
//! A designer must never lose a result to a typo in `--out`, and must never find half a result
//! that looks whole. So every command follows the same four rules:
//!
//! 1. **A result folder is written whole or not at all.** The files are rendered in memory, written
//!    into a temporary sibling folder (`.NAME.bpm-tmp-PID`) and moved into place with a rename. An
//!    earlier result in the folder is moved aside first and deleted only once the new one is in
//!    place, so a failure leaves the old result (or nothing); stale files of an earlier run with
//!    other settings (`muscles/rank-15.toml` after `top = 3`) do not survive.
//! 2. **A result folder says what wrote it.** It holds a small marker, [`MARKER`], naming the
//!    command and the result (for `bpm design`, the spec file and shard). A command writes into a
//!    folder only if the folder is new, empty, or holds its own earlier result (the same command
//!    for the same spec); another command's or another spec's result is refused
//!    ([`OutputError::Occupied`], exit 2) unless `--force` is given. A non-empty folder that bpm
//!    did not write is refused too ([`OutputError::Foreign`]); with `--force` the files are written
//!    into it one by one (each atomically) and nothing else in it is touched.
//! 3. **An output is never one of the command's inputs.** Paths are compared canonically (after
//!    resolving `.`, `..` and links); a result folder that is, or contains, an input is refused
//!    ([`OutputError::IsInput`]), and so is a single output file that is an input.
//! 4. **Every I/O error names the path** ([`OutputError::Io`]).
//!
//! This module knows files and folders only; what goes into them is rendered elsewhere.

use serde::{Deserialize, Serialize};
use std::io::Write;
use std::path::{Path, PathBuf};
use thiserror::Error;

/// The marker file every result folder holds.
pub const MARKER: &str = ".bpm-result.json";

/// What wrote a result folder: the command and which result of it.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Owner {
    /// The subcommand, e.g. `design`.
    pub command: String,
    /// Which result, e.g. `spec /home/me/specs/elbow.toml, shard 2/8`. Two runs with the same
    /// command and result may replace each other; nothing else may without `--force`.
    pub result: String,
}

impl Owner {
    /// An owner from its two parts.
    pub fn new(command: &str, result: impl Into<String>) -> Owner {
        Owner {
            command: command.into(),
            result: result.into(),
        }
    }

    /// The marker of a result of `files` (paths relative to the folder). The list says what in
    /// the folder is the result's own: a re-run replaces those and keeps anything else (a user's
    /// `notes.txt`, another result in a subfolder).
    fn marker_bytes(&self, files: &[(String, Vec<u8>)]) -> Vec<u8> {
        #[derive(Serialize)]
        struct Marker<'a> {
            written_by: String,
            command: &'a str,
            result: &'a str,
            files: Vec<&'a str>,
        }
        let m = Marker {
            written_by: format!("bpm-design {}", env!("CARGO_PKG_VERSION")),
            command: &self.command,
            result: &self.result,
            files: files.iter().map(|(rel, _)| rel.as_str()).collect(),
        };
        (serde_json::to_string_pretty(&m).expect("marker serialises") + "\n").into_bytes()
    }
}

/// Why a result was not written. Nothing was written when one of these is returned.
#[derive(Debug, Error)]
pub enum OutputError {
    /// A file-system operation failed.
    #[error("{path}: {action}: {source}")]
    Io {
        /// The path it failed on.
        path: PathBuf,
        /// What was being done (`creating the folder`, `writing`, …).
        action: &'static str,
        /// The system's reason.
        source: std::io::Error,
    },
    /// The folder holds another command's or another spec's result.
    #[error(
        "{dir}: holds the result of `bpm {by_command}` ({by_result}); this is `bpm {command}` \
         ({result}). Choose another --out, or give --force to replace that result"
    )]
    Occupied {
        /// The folder.
        dir: PathBuf,
        /// The command that wrote it.
        by_command: String,
        /// Its result.
        by_result: String,
        /// This command.
        command: String,
        /// This result.
        result: String,
    },
    /// The folder is not empty and bpm did not write it.
    #[error(
        "{dir}: the folder is not empty and holds no bpm result (no {MARKER}); choose a new or \
         empty folder for --out, e.g. --out bpm-out/run-2, or give --force to write into it"
    )]
    Foreign {
        /// The folder.
        dir: PathBuf,
    },
    /// The output is (or contains) one of the command's inputs.
    #[error(
        "{output}: is {relation} the input {input} ({flag}); writing there would replace it. \
         Choose another output path"
    )]
    IsInput {
        /// The output path as given.
        output: PathBuf,
        /// The input path as given.
        input: PathBuf,
        /// Where the input came from (`--data`, `a spec`, …).
        flag: String,
        /// `the same file as`, `a folder holding`.
        relation: &'static str,
    },
    /// Two outputs of one command name the same path: one would replace the other.
    #[error(
        "{path}: is named for two outputs of this command, {first} and {second}; one would \
         replace the other. Give each output its own path, e.g. --residuals fit-residuals.csv"
    )]
    SamePath {
        /// The path, as given the second time.
        path: PathBuf,
        /// What the first output is (`--out`, `the page beside --out`, …).
        first: String,
        /// What the second output is.
        second: String,
    },
    /// The result folder would lie inside another result folder, which deletes what it holds
    /// when its command runs again.
    #[error(
        "{dir}: lies inside {outer}, the result of `bpm {by_command}` ({by_result}); results are \
         not nested, so that re-running one never touches another. Choose an --out outside it, \
         e.g. --out bpm-out/{name}"
    )]
    Nested {
        /// The folder asked for.
        dir: PathBuf,
        /// The result folder above it.
        outer: PathBuf,
        /// The command that wrote the outer folder.
        by_command: String,
        /// Its result.
        by_result: String,
        /// The last part of `dir`, for the example.
        name: String,
    },
    /// A user's file in a result folder is where the new result puts one of its files.
    #[error(
        "{path}: bpm did not write this file (it is not in {MARKER}), and the new result has a \
         file of that name; move it away, or choose another --out"
    )]
    NotOurs {
        /// The file.
        path: PathBuf,
    },
    /// The output path is a file where a folder is needed, or the reverse.
    #[error("{path}: {message}")]
    Kind {
        /// The path.
        path: PathBuf,
        /// What is wrong, with an example of right.
        message: String,
    },
}

impl OutputError {
    /// True when the user's choice of paths is at fault (exit code 2), false for a failure of the
    /// file system (exit code 1).
    pub fn is_input(&self) -> bool {
        !matches!(self, OutputError::Io { .. })
    }
}

fn io<'a>(path: &'a Path, action: &'static str) -> impl FnOnce(std::io::Error) -> OutputError + 'a {
    move |source| OutputError::Io {
        path: path.to_path_buf(),
        action,
        source,
    }
}

/// The canonical form of `p`, resolving what exists and appending the rest, so that a path not
/// yet created still compares correctly with the inputs.
pub fn canonical(p: &Path) -> PathBuf {
    let abs = if p.is_absolute() {
        p.to_path_buf()
    } else {
        std::env::current_dir().unwrap_or_default().join(p)
    };
    let mut rest = Vec::new();
    let mut cur = abs.as_path();
    loop {
        if let Ok(c) = cur.canonicalize() {
            let mut out = c;
            for part in rest.iter().rev() {
                out.push(part);
            }
            return out;
        }
        match (cur.parent(), cur.file_name()) {
            (Some(parent), Some(name)) => {
                rest.push(name.to_os_string());
                cur = parent;
            }
            _ => return abs,
        }
    }
}

/// An input of a command: its path and where it came from (`--data`, `the spec`, …).
#[derive(Clone, Copy, Debug)]
pub struct Input<'a> {
    /// The path as given.
    pub path: &'a Path,
    /// The flag or role that named it.
    pub flag: &'a str,
}

/// Refuse an output file that is one of the inputs.
pub fn check_file_not_input(out: &Path, inputs: &[Input]) -> Result<(), OutputError> {
    let o = canonical(out);
    for i in inputs {
        if canonical(i.path) == o {
            return Err(OutputError::IsInput {
                output: out.to_path_buf(),
                input: i.path.to_path_buf(),
                flag: i.flag.to_string(),
                relation: "the same file as",
            });
        }
    }
    Ok(())
}

/// Refuse a result folder that is, or lies above, one of the inputs (replacing it would delete
/// the input).
pub fn check_dir_not_input(dir: &Path, inputs: &[Input]) -> Result<(), OutputError> {
    let d = canonical(dir);
    for i in inputs {
        let c = canonical(i.path);
        if c.starts_with(&d) {
            return Err(OutputError::IsInput {
                output: dir.to_path_buf(),
                input: i.path.to_path_buf(),
                flag: i.flag.to_string(),
                relation: if c == d {
                    "the same folder as"
                } else {
                    "a folder holding"
                },
            });
        }
    }
    Ok(())
}

/// What is at a result folder's path now.
#[derive(Debug)]
enum Existing {
    /// Nothing, or an empty folder.
    Free,
    /// A result of bpm, with its owner.
    Result(Owner),
    /// A non-empty folder without a marker.
    Foreign,
}

fn existing(dir: &Path) -> Result<Existing, OutputError> {
    match std::fs::symlink_metadata(dir) {
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(Existing::Free),
        Err(e) => return Err(io(dir, "reading")(e)),
        Ok(m) if !m.is_dir() => {
            return Err(OutputError::Kind {
                path: dir.to_path_buf(),
                message: "is a file, not a folder; --out names the folder the result goes into, \
                          e.g. --out bpm-out/run-2"
                    .into(),
            });
        }
        Ok(_) => {}
    }
    let marker = dir.join(MARKER);
    if let Ok(text) = std::fs::read_to_string(&marker)
        && let Ok(owner) = serde_json::from_str::<Owner>(&text)
    {
        return Ok(Existing::Result(owner));
    }
    let mut entries = std::fs::read_dir(dir).map_err(io(dir, "reading the folder"))?;
    Ok(if entries.next().is_none() {
        Existing::Free
    } else {
        Existing::Foreign
    })
}

/// Refuse a result folder inside another result folder (`bpm simulate --out ra/mysim` into the
/// design folder `ra`).
fn check_not_nested(dir: &Path) -> Result<(), OutputError> {
    let d = canonical(dir);
    for outer in d.ancestors().skip(1) {
        if let Ok(text) = std::fs::read_to_string(outer.join(MARKER))
            && let Ok(by) = serde_json::from_str::<Owner>(&text)
        {
            return Err(OutputError::Nested {
                dir: dir.to_path_buf(),
                outer: outer.to_path_buf(),
                by_command: by.command,
                by_result: by.result,
                name: d
                    .file_name()
                    .map_or("run-2".into(), |n| n.to_string_lossy().to_string()),
            });
        }
    }
    Ok(())
}

/// The files a result folder's marker lists as its own, or `None` for a marker written before
/// markers listed them (then everything in the folder counts as the result's).
fn own_files(dir: &Path) -> Option<std::collections::BTreeSet<String>> {
    #[derive(Deserialize)]
    struct Listed {
        files: Option<Vec<String>>,
    }
    let text = std::fs::read_to_string(dir.join(MARKER)).ok()?;
    let listed: Listed = serde_json::from_str(&text).ok()?;
    Some(listed.files?.into_iter().collect())
}

/// What in the earlier result folder `old` is not its own (per `own`): (path relative to the
/// folder), top-most first. A folder holding none of the result's files counts as one entry.
fn not_own(old: &Path, own: &std::collections::BTreeSet<String>) -> Vec<String> {
    fn walk(
        root: &Path,
        rel: &str,
        own: &std::collections::BTreeSet<String>,
        out: &mut Vec<String>,
    ) {
        let Ok(entries) = std::fs::read_dir(root.join(rel)) else {
            return;
        };
        let mut names: Vec<String> = entries
            .flatten()
            .map(|e| e.file_name().to_string_lossy().to_string())
            .collect();
        names.sort();
        for n in names {
            let r = if rel.is_empty() {
                n
            } else {
                format!("{rel}/{n}")
            };
            if r == MARKER || own.contains(&r) {
                continue;
            }
            let under = format!("{r}/");
            let holds_own = own.iter().any(|f| f.starts_with(&under));
            if holds_own && root.join(&r).is_dir() {
                walk(root, &r, own, out);
            } else {
                out.push(r);
            }
        }
    }
    let mut out = Vec::new();
    walk(old, "", own, &mut out);
    out
}

/// Write a command's result folder: `files` are (path relative to `dir`, bytes), written whole
/// or not at all under the rules of this module.
pub fn write_result(
    dir: &Path,
    owner: &Owner,
    files: &[(String, Vec<u8>)],
    inputs: &[Input],
    force: bool,
) -> Result<(), OutputError> {
    check_dir_not_input(dir, inputs)?;
    check_not_nested(dir)?;
    if dir.file_name().is_some() {
        tidy_dir(dir);
    }
    match existing(dir)? {
        Existing::Free => replace(dir, owner, files, false),
        Existing::Result(by) if by == *owner || force => replace(dir, owner, files, true),
        Existing::Result(by) => Err(OutputError::Occupied {
            dir: dir.to_path_buf(),
            by_command: by.command,
            by_result: by.result,
            command: owner.command.clone(),
            result: owner.result.clone(),
        }),
        Existing::Foreign if force => write_each(dir, files),
        Existing::Foreign => Err(OutputError::Foreign {
            dir: dir.to_path_buf(),
        }),
    }
}

/// The longest file name most file systems allow (ext4, XFS, APFS, NTFS), in bytes.
const NAME_MAX: usize = 255;

/// The longest name part a temporary sibling keeps of its output's name. A file name may be 255
/// bytes long; the temporary adds a dot, a tag and a process id (up to `.bpm-tmp-4294967295`, 20
/// bytes), so a longer name is shortened to this many bytes and a hash of the whole name.
const TEMP_NAME_BYTES: usize = 160;

/// The name part of the temporaries beside `name`: `name` itself, or when that is long its first
/// [`TEMP_NAME_BYTES`] bytes and a hash of it, so that the temporary's name stays within the
/// 255 bytes a file system allows and two long names still differ.
fn temp_stem(name: &str) -> String {
    if name.len() <= TEMP_NAME_BYTES {
        return name.to_string();
    }
    let mut cut = TEMP_NAME_BYTES - 17;
    while !name.is_char_boundary(cut) {
        cut -= 1;
    }
    // FNV-1a, 64 bits: stable across runs and builds (a stale temporary is found by its name).
    let hash = name.bytes().fold(0xcbf2_9ce4_8422_2325_u64, |h, b| {
        (h ^ u64::from(b)).wrapping_mul(0x0000_0100_0000_01b3)
    });
    format!("{}~{hash:016x}", &name[..cut])
}

/// The hidden temporary beside `path`: `.NAME.TAG-PID`, NAME shortened by [`temp_stem`].
fn temp_beside(path: &Path, tag: &str, pid: u32) -> PathBuf {
    let name = path
        .file_name()
        .map_or("out".into(), |n| n.to_string_lossy().to_string());
    let parent = path.parent().filter(|p| !p.as_os_str().is_empty());
    parent
        .unwrap_or(Path::new("."))
        .join(format!(".{}.{tag}-{pid}", temp_stem(&name)))
}

/// The folder `dir` with `tag` and the process id in a hidden sibling name.
fn sibling(dir: &Path, tag: &str) -> PathBuf {
    temp_beside(dir, &format!("bpm-{tag}"), std::process::id())
}

/// Whether process `pid` is running. Only where the system lists its processes in `/proc`; where
/// it does not, every process counts as running, so nothing of another run is ever removed.
fn alive(pid: u32) -> bool {
    if !Path::new("/proc/self").exists() {
        return true;
    }
    pid == std::process::id() || Path::new(&format!("/proc/{pid}")).exists()
}

/// The process ids of the temporaries `.NAME.TAG-PID` beside `path` (for `tag`) whose process is
/// no longer running: what a run stopped by Ctrl-C, SIGTERM or a crash left behind.
fn stale(path: &Path, tag: &str) -> Vec<u32> {
    let name = path
        .file_name()
        .map_or("out".into(), |n| n.to_string_lossy().to_string());
    let prefix = format!(".{}.{tag}-", temp_stem(&name));
    let parent = path
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    let Ok(entries) = std::fs::read_dir(parent) else {
        return Vec::new();
    };
    entries
        .flatten()
        .filter_map(|e| {
            let n = e.file_name().to_string_lossy().to_string();
            n.strip_prefix(&prefix)?.parse::<u32>().ok()
        })
        .filter(|pid| !alive(*pid))
        .collect()
}

/// Tidy what an interrupted earlier run left beside the result folder `dir`: its temporary
/// folders are removed; an earlier result it had moved aside is moved back when `dir` is gone
/// (the run stopped between the two renames), and removed when `dir` holds the newer result.
fn tidy_dir(dir: &Path) {
    for pid in stale(dir, "bpm-tmp") {
        let _ = std::fs::remove_dir_all(temp_beside(dir, "bpm-tmp", pid));
    }
    for pid in stale(dir, "bpm-old") {
        let old = temp_beside(dir, "bpm-old", pid);
        if std::fs::symlink_metadata(dir).is_err() {
            let _ = std::fs::rename(&old, dir);
        } else {
            let _ = std::fs::remove_dir_all(&old);
        }
    }
}

/// Remove the temporary files an interrupted earlier run left beside the output file `path`.
fn tidy_file(path: &Path) {
    for pid in stale(path, "tmp") {
        let t = temp_beside(path, "tmp", pid);
        if std::fs::symlink_metadata(&t).is_ok_and(|m| m.is_file()) {
            let _ = std::fs::remove_file(t);
        }
    }
}

/// Write everything into a temporary sibling, then swap it in.
fn replace(
    dir: &Path,
    owner: &Owner,
    files: &[(String, Vec<u8>)],
    exists: bool,
) -> Result<(), OutputError> {
    let dir = if dir.file_name().is_none() {
        // `--out .` or `--out ..`: name the folder by its canonical path.
        canonical(dir)
    } else {
        dir.to_path_buf()
    };
    let dir = dir.as_path();
    if let Some(parent) = dir.parent().filter(|p| !p.as_os_str().is_empty()) {
        std::fs::create_dir_all(parent).map_err(io(parent, "creating the folder"))?;
    }
    // What the folder holds that is not the earlier result's own is kept: it moves into the new
    // result once that is in place. A name the new result uses too is refused up front.
    let keep = match exists.then(|| own_files(dir)).flatten() {
        Some(own) => not_own(dir, &own),
        None => Vec::new(),
    };
    let new_names: std::collections::BTreeSet<&str> = files
        .iter()
        .map(|(rel, _)| rel.as_str())
        .chain(std::iter::once(MARKER))
        .collect();
    for k in &keep {
        let prefix = format!("{k}/");
        if new_names.contains(k.as_str()) || new_names.iter().any(|n| n.starts_with(&prefix)) {
            return Err(OutputError::NotOurs { path: dir.join(k) });
        }
    }
    let tmp = sibling(dir, "tmp");
    let _ = std::fs::remove_dir_all(&tmp);
    let result = (|| {
        std::fs::create_dir(&tmp).map_err(io(&tmp, "creating the folder"))?;
        write_fresh(&tmp, files)?;
        write_file_atomic(&tmp.join(MARKER), &owner.marker_bytes(files))?;
        let old = sibling(dir, "old");
        if exists {
            let _ = std::fs::remove_dir_all(&old);
            std::fs::rename(dir, &old).map_err(io(dir, "moving the earlier result aside"))?;
        }
        if let Err(e) = std::fs::rename(&tmp, dir) {
            if exists {
                let _ = std::fs::rename(&old, dir);
            }
            return Err(io(dir, "moving the new result into place")(e));
        }
        if exists {
            for k in &keep {
                let to = dir.join(k);
                if let Some(parent) = to.parent() {
                    std::fs::create_dir_all(parent).map_err(io(parent, "creating the folder"))?;
                }
                // On failure the earlier folder stays, with what could not be moved.
                std::fs::rename(old.join(k), &to).map_err(io(&to, "keeping the file"))?;
            }
            std::fs::remove_dir_all(&old).map_err(io(&old, "removing the earlier result"))?;
        }
        Ok(())
    })();
    if result.is_err() {
        let _ = std::fs::remove_dir_all(&tmp);
    }
    result
}

/// Write the files of a result into its new, empty temporary folder `dir`, and sync them to disk
/// before the folder is moved into place.
///
/// Each file is written straight to its name: the folder is new and moves into place whole, so a
/// per-file temporary name and rename (as [`write_file_atomic`] does for a file that may replace
/// another) would buy nothing. The syncs, one per file, wait on the disk; they are issued from a
/// few threads at once, so the filesystem can commit them together (on the 37 files of
/// `benches/specs/full-stroke-6.6m.toml`, 10–13 ms against 15–25 ms one after another, on this
/// project's 2-core test machine).
fn write_fresh(dir: &Path, files: &[(String, Vec<u8>)]) -> Result<(), OutputError> {
    const SYNC_THREADS: usize = 8;
    let mut written = Vec::with_capacity(files.len());
    for (rel, bytes) in files {
        let path = dir.join(rel);
        if let Some(parent) = path.parent().filter(|p| *p != dir) {
            std::fs::create_dir_all(parent).map_err(io(parent, "creating the folder"))?;
        }
        let mut f = std::fs::File::create(&path).map_err(io(&path, "creating"))?;
        f.write_all(bytes).map_err(io(&path, "writing"))?;
        written.push((path, f));
    }
    let threads = SYNC_THREADS.min(written.len()).max(1);
    std::thread::scope(|scope| {
        let workers: Vec<_> = (0..threads)
            .map(|t| {
                let written = &written;
                scope.spawn(move || {
                    for (path, f) in written.iter().skip(t).step_by(threads) {
                        f.sync_all().map_err(io(path, "writing"))?;
                    }
                    Ok(())
                })
            })
            .collect();
        workers
            .into_iter()
            .try_for_each(|w| w.join().expect("a sync thread does not panic"))
    })
}

/// Write each file under `dir` atomically (temporary file, then rename), creating folders.
fn write_each(dir: &Path, files: &[(String, Vec<u8>)]) -> Result<(), OutputError> {
    for (rel, bytes) in files {
        write_file_atomic(&dir.join(rel), bytes)?;
    }
    Ok(())
}

/// Write one file atomically: a temporary file beside it, synced, then renamed over it.
pub fn write_file_atomic(path: &Path, bytes: &[u8]) -> Result<(), OutputError> {
    let parent = path
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    std::fs::create_dir_all(parent).map_err(io(parent, "creating the folder"))?;
    if path.is_dir() {
        return Err(OutputError::Kind {
            path: path.to_path_buf(),
            message: "is a folder; name a file to write, e.g. muscle.toml".into(),
        });
    }
    tidy_file(path);
    let tmp = temp_beside(path, "tmp", std::process::id());
    let result = (|| {
        let mut f = std::fs::File::create(&tmp).map_err(io(&tmp, "creating"))?;
        f.write_all(bytes).map_err(io(&tmp, "writing"))?;
        f.sync_all().map_err(io(&tmp, "writing"))?;
        std::fs::rename(&tmp, path).map_err(io(path, "writing"))
    })();
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result
}

/// Refuse two outputs of one command that name the same path; `outputs` are (path, what it is:
/// `--out`, `--residuals`, `the page beside --out`, …).
pub fn check_distinct(outputs: &[(&Path, &str)]) -> Result<(), OutputError> {
    let canon: Vec<PathBuf> = outputs.iter().map(|(p, _)| canonical(p)).collect();
    for (j, (p, what)) in outputs.iter().enumerate() {
        if let Some(i) = canon[..j].iter().position(|c| *c == canon[j]) {
            return Err(OutputError::SamePath {
                path: p.to_path_buf(),
                first: outputs[i].1.to_string(),
                second: what.to_string(),
            });
        }
    }
    Ok(())
}

/// Refuse an output file path that cannot be written: a folder is there, or something on the way
/// to it is a file.
pub fn check_file_writable(path: &Path) -> Result<(), OutputError> {
    if let Some(n) = path.file_name()
        && n.len() > NAME_MAX
    {
        return Err(OutputError::Kind {
            path: path.to_path_buf(),
            message: format!(
                "the file name is {} bytes, over the {NAME_MAX} bytes a file system allows; \
                 choose a shorter name",
                n.len()
            ),
        });
    }
    if std::fs::metadata(path).is_ok_and(|m| m.is_dir()) {
        return Err(OutputError::Kind {
            path: path.to_path_buf(),
            message: "is a folder, where this command writes a file; move the folder away or \
                      choose another output path"
                .into(),
        });
    }
    let mut up = path.parent();
    while let Some(p) = up.filter(|p| !p.as_os_str().is_empty()) {
        if let Ok(m) = std::fs::metadata(p) {
            if !m.is_dir() {
                return Err(OutputError::Kind {
                    path: path.to_path_buf(),
                    message: format!(
                        "{} is a file, so nothing can be written under it; choose another \
                         folder, e.g. bpm-out/",
                        p.display()
                    ),
                });
            }
            break;
        }
        up = p.parent();
    }
    Ok(())
}

/// Write a set of single output files (e.g. a calibrated muscle and its residual charts), none of
/// which may be an input: all are checked (none an input, no two the same, each writable) before
/// any is written, and each is written atomically.
pub fn write_files(files: &[(PathBuf, Vec<u8>)], inputs: &[Input]) -> Result<(), OutputError> {
    for (p, _) in files {
        check_file_not_input(p, inputs)?;
        check_file_writable(p)?;
    }
    let names: Vec<String> = files
        .iter()
        .map(|(p, _)| format!("the output {}", p.display()))
        .collect();
    let outputs: Vec<(&Path, &str)> = files
        .iter()
        .zip(&names)
        .map(|((p, _), n)| (p.as_path(), n.as_str()))
        .collect();
    check_distinct(&outputs)?;
    for (p, bytes) in files {
        write_file_atomic(p, bytes)?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tmp(tag: &str) -> PathBuf {
        let p = std::env::temp_dir().join(format!("bpm-output-{tag}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&p);
        std::fs::create_dir_all(&p).unwrap();
        p
    }

    fn files(names: &[&str]) -> Vec<(String, Vec<u8>)> {
        names
            .iter()
            .map(|n| (n.to_string(), n.as_bytes().to_vec()))
            .collect()
    }

    #[test]
    fn a_rerun_replaces_its_own_result_whole() {
        let root = tmp("rerun");
        let dir = root.join("out");
        let me = Owner::new("design", "spec a");
        write_result(&dir, &me, &files(&["a", "sub/b"]), &[], false).unwrap();
        write_result(&dir, &me, &files(&["a"]), &[], false).unwrap();
        assert!(dir.join("a").exists());
        assert!(!dir.join("sub/b").exists(), "stale file survived");
        let left: Vec<_> = std::fs::read_dir(&root).unwrap().collect();
        assert_eq!(left.len(), 1, "temporary folders left behind");
        std::fs::remove_dir_all(root).unwrap();
    }

    #[test]
    fn another_result_is_refused_unless_forced() {
        let root = tmp("other");
        let dir = root.join("out");
        write_result(
            &dir,
            &Owner::new("design", "spec a"),
            &files(&["a"]),
            &[],
            false,
        )
        .unwrap();
        let sim = Owner::new("simulate", "x");
        let e = write_result(&dir, &sim, &files(&["b"]), &[], false).unwrap_err();
        assert!(matches!(e, OutputError::Occupied { .. }), "{e}");
        assert!(dir.join("a").exists());
        write_result(&dir, &sim, &files(&["b"]), &[], true).unwrap();
        assert!(dir.join("b").exists() && !dir.join("a").exists());
        std::fs::remove_dir_all(root).unwrap();
    }

    #[test]
    fn a_foreign_folder_is_refused_and_forced_writes_touch_nothing_else() {
        let root = tmp("foreign");
        std::fs::write(root.join("mine.txt"), "keep").unwrap();
        let me = Owner::new("chart", "thesis");
        let e = write_result(&root, &me, &files(&["a"]), &[], false).unwrap_err();
        assert!(matches!(e, OutputError::Foreign { .. }), "{e}");
        write_result(&root, &me, &files(&["a"]), &[], true).unwrap();
        assert_eq!(
            std::fs::read_to_string(root.join("mine.txt")).unwrap(),
            "keep"
        );
        assert!(root.join("a").exists());
        std::fs::remove_dir_all(root).unwrap();
    }

    #[test]
    fn inputs_are_never_outputs() {
        let root = tmp("inputs");
        let data = root.join("meas.csv");
        std::fs::write(&data, "x").unwrap();
        let input = [Input {
            path: &data,
            flag: "--data",
        }];
        // The same file by another spelling.
        let other = root.join(".").join("meas.csv");
        assert!(check_file_not_input(&other, &input).is_err());
        assert!(check_dir_not_input(&root, &input).is_err());
        assert!(check_file_not_input(&root.join("out.toml"), &input).is_ok());
        std::fs::remove_dir_all(root).unwrap();
    }
}
