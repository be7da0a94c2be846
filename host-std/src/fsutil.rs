//! Files that are never half written, and outputs that never destroy anything by surprise
//! ([`Outputs`]: the rule every command that writes follows).

use anyhow::{Context, Result, bail};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

/// Writes `bytes` to `path` atomically: a temporary file in the same folder (named after the
/// target, this process and a per-process counter, so concurrent writers never share one),
/// flushed to disk, then renamed over the target, and the folder flushed so the rename
/// lasts. A crash leaves either the old file or the new one; on an error the temporary file
/// is removed and the message names `path`.
///
/// Every file the CLI writes (figures, reports, checkpoints, CSV, JSON) goes through here.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    write_atomic_all(&[(path, bytes)])
}

/// Writes several files, each as [`write_atomic`] does, so that they change together as far
/// as a file system allows: every file is written in full and flushed under a temporary name
/// first, and only then are they renamed over their targets, in order. A failure while
/// writing leaves every target as it was (the temporary files are removed); a crash can
/// only fall between two renames, never in a file. For sets that belong together (a web
/// page's HTML, script and WebAssembly) where replacing the whole folder is not wanted.
pub fn write_atomic_all(files: &[(&Path, &[u8])]) -> Result<()> {
    static SEQ: AtomicU64 = AtomicU64::new(0);
    let mut temps: Vec<PathBuf> = Vec::with_capacity(files.len());
    let written = (|| -> Result<()> {
        for &(path, bytes) in files {
            let dir = parent_dir(path);
            let name = path
                .file_name()
                .with_context(|| format!("{} has no file name", path.display()))?;
            remove_stale_temporaries(dir, name);
            let mut tmp_name = name.to_os_string();
            tmp_name.push(format!(
                ".{}-{}.tmp",
                std::process::id(),
                SEQ.fetch_add(1, Ordering::Relaxed)
            ));
            let tmp = dir.join(tmp_name);
            temps.push(tmp.clone());
            (|| -> Result<()> {
                let mut f = std::fs::File::create(&tmp)
                    .with_context(|| format!("creating {}", tmp.display()))?;
                f.write_all(bytes)
                    .with_context(|| format!("writing {}", tmp.display()))?;
                f.sync_all()
                    .with_context(|| format!("flushing {}", tmp.display()))
            })()
            .with_context(|| format!("cannot write {}", path.display()))?;
        }
        Ok(())
    })();
    if let Err(e) = written {
        for t in &temps {
            let _ = std::fs::remove_file(t);
        }
        return Err(e);
    }
    for (k, (&(path, _), tmp)) in files.iter().zip(&temps).enumerate() {
        if let Err(e) = std::fs::rename(tmp, path) {
            for t in &temps[k..] {
                let _ = std::fs::remove_file(t);
            }
            return Err(anyhow::Error::from(e)
                .context(format!("renaming {} to {}", tmp.display(), path.display()))
                .context(format!("cannot write {}", path.display())));
        }
    }
    // Best effort: where a folder cannot be opened or flushed (not every platform allows
    // it), the renames have still happened.
    let mut synced: Vec<&Path> = Vec::new();
    for &(path, _) in files {
        let dir = parent_dir(path);
        if !synced.contains(&dir) {
            if let Ok(d) = std::fs::File::open(dir) {
                let _ = d.sync_all();
            }
            synced.push(dir);
        }
    }
    Ok(())
}

/// The folder a file is written in (`.` for a bare name).
fn parent_dir(path: &Path) -> &Path {
    path.parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."))
}

/// Writes a text file atomically.
pub fn write_text(path: &Path, text: &str) -> Result<()> {
    write_atomic(path, text.as_bytes())
}

/// Where a file or folder really is: the canonical path when it exists, else its parent's
/// canonical path joined with its name (else the path made absolute), so that `a/../b.gif`,
/// `./b.gif` and a symbolic link to `b.gif` all compare equal.
fn resolved(p: &Path) -> PathBuf {
    if let Ok(c) = p.canonicalize() {
        return c;
    }
    let abs = std::path::absolute(p).unwrap_or_else(|_| p.to_path_buf());
    match (abs.parent(), abs.file_name()) {
        (Some(dir), Some(name)) => dir
            .canonicalize()
            .map_or_else(|_| abs.clone(), |d| d.join(name)),
        _ => abs,
    }
}

/// The output rule every command that writes follows, checked before any work begins:
///
/// 1. an existing output file, or an existing folder that is not empty, is refused unless
///    the command was given `--force` (the message names the path and says `--force`);
/// 2. an output that is one of the command's inputs (compared canonically), or a run folder
///    that holds one, is refused even with `--force`: the input would be destroyed while it
///    is read;
/// 3. two outputs of one command naming the same path are refused;
/// 4. `--resume` and `--force` together are refused (one continues a run, the other
///    replaces it);
/// 5. a run folder this command created, or found empty, is removed again when the command
///    fails before the run became resumable ([`RunDir`]); a command that cannot resume
///    writes into a staging folder and renames it into place when complete
///    ([`Outputs::staged_dir`]): a failure or a kill leaves the previous folder as it was,
///    and `--force` replaces it whole;
/// 6. temporary files of a writer that died (`NAME.PID-N.tmp`, left by a kill during
///    [`write_atomic`]) are removed by the next write of the same file.
///
/// ```
/// # let d = std::env::temp_dir().join(format!("soccerlab-outputs-doc-{}", std::process::id()));
/// # std::fs::create_dir_all(&d).unwrap();
/// use soccerlab_std::fsutil::Outputs;
/// let (input, out) = (d.join("game.slpt"), d.join("game.gif"));
/// std::fs::write(&input, b"recorded").unwrap();
/// let mut o = Outputs::new(true); // --force
/// o.input(&input);
/// assert!(o.file("--out", &out).is_ok());
/// let err = o.file("--svg", &input).unwrap_err().to_string();
/// assert!(err.contains("is also an input"), "{err}");
/// # std::fs::remove_dir_all(&d).unwrap();
/// ```
#[derive(Debug, Default)]
pub struct Outputs {
    force: bool,
    /// The command's inputs: as given (for messages) and resolved (to compare).
    inputs: Vec<(PathBuf, PathBuf)>,
    /// Outputs claimed so far: flag, as given, resolved.
    claimed: Vec<(String, PathBuf, PathBuf)>,
}

impl Outputs {
    /// The rule for a command run with (`force`) or without `--force`.
    pub fn new(force: bool) -> Outputs {
        Outputs {
            force,
            ..Outputs::default()
        }
    }

    /// Whether `--force` was given.
    pub fn force(&self) -> bool {
        self.force
    }

    /// Declares a file or folder the command reads: no output may be it.
    pub fn input(&mut self, path: &Path) -> &mut Outputs {
        self.inputs.push((path.to_path_buf(), resolved(path)));
        self
    }

    fn claim(&mut self, flag: &str, path: &Path, is_dir: bool) -> Result<PathBuf> {
        let r = resolved(path);
        for (given, input) in &self.inputs {
            if *input == r {
                bail!(
                    "{flag} {}: the path is also an input ({}); writing it would destroy what is being read, even with --force; choose another path",
                    path.display(),
                    given.display()
                );
            }
            if is_dir && input.starts_with(&r) {
                bail!(
                    "{flag} {}: the folder holds an input of this command ({}); choose another folder, even with --force",
                    path.display(),
                    given.display()
                );
            }
        }
        for (other, given, c) in &self.claimed {
            if *c == r || (is_dir && c.starts_with(&r)) {
                bail!(
                    "{flag} {}: {other} already writes {}; give each output its own path",
                    path.display(),
                    given.display()
                );
            }
        }
        self.claimed
            .push((flag.to_string(), path.to_path_buf(), r.clone()));
        Ok(r)
    }

    /// Checks an output file (given with `flag`, e.g. `--out`): refused when it is an input,
    /// another output, a folder, or exists without `--force`.
    pub fn file(&mut self, flag: &str, path: &Path) -> Result<()> {
        if path.file_name().is_none() {
            bail!("{flag} {}: not a file name", path.display());
        }
        self.claim(flag, path, false)?;
        if path.is_dir() {
            bail!(
                "{flag} {}: is a folder; name a file to write",
                path.display()
            );
        }
        if path.exists() && !self.force {
            bail!(
                "{flag} {}: the file already exists; pass --force to replace it, or choose another path",
                path.display()
            );
        }
        Ok(())
    }

    /// Prepares a run folder given with `flag` (created when missing). `resume` is `None`
    /// for a command without `--resume`, else whether it was given: a folder that already
    /// holds files is only used with `--resume` (continue it, the caller checks it holds a
    /// run) or `--force` (start over: a command with `--resume` empties the folder first, so
    /// no file of the old run stays among the new run's; one without, such as the page of
    /// `pen web --out`, replaces its own files and leaves the rest). A command that writes
    /// its whole output at the end uses [`Outputs::staged_dir`] instead.
    pub fn run_dir(&mut self, flag: &str, dir: &Path, resume: Option<bool>) -> Result<RunDir> {
        let resuming = resume == Some(true);
        refuse_resume_with_force(resuming, self.force)?;
        if !resuming {
            self.claim(flag, dir, true)?;
        }
        if dir.exists() {
            if !dir.is_dir() {
                bail!("{flag} {}: exists and is not a folder", dir.display());
            }
            let mut names: Vec<String> = std::fs::read_dir(dir)
                .with_context(|| format!("reading {}", dir.display()))?
                .flatten()
                .map(|e| e.file_name().to_string_lossy().into_owned())
                .collect();
            let empty = names.is_empty();
            if !empty && !resuming && !self.force {
                names.sort();
                let shown = names.len().min(3);
                let more = if names.len() > shown { ", …" } else { "" };
                let hint = if resume.is_some() {
                    "pass --resume to continue the run in it, --force to start over"
                } else {
                    "pass --force to replace its contents"
                };
                let what = if names.iter().any(|n| n == "config.json") {
                    "a run"
                } else {
                    "files"
                };
                bail!(
                    "{flag} {}: the folder already holds {what} ({}{more}); {hint}, or choose another {flag}",
                    dir.display(),
                    names[..shown].join(", ")
                );
            }
            // A resumable run started over with --force: the old run's files go first, so
            // none the new run does not write (a longer run's saved policies, its figures)
            // is taken for the new run's. (Such a run writes into its folder as it goes, so
            // it cannot be staged the way `staged_dir` stages a finished output.)
            let start_over = !empty && self.force && resume == Some(false);
            if start_over {
                remove_contents(dir)?;
            }
            Ok(RunDir {
                path: dir.to_path_buf(),
                cleanup: if empty || start_over {
                    Cleanup::Contents
                } else {
                    Cleanup::None
                },
            })
        } else {
            if resuming {
                bail!("cannot resume: {} does not exist", dir.display());
            }
            // Remember the highest folder that does not exist yet: a failure removes it all.
            let mut top = dir.to_path_buf();
            while let Some(parent) = top.parent() {
                if parent.as_os_str().is_empty() || parent.exists() {
                    break;
                }
                top = parent.to_path_buf();
            }
            std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
            Ok(RunDir {
                path: dir.to_path_buf(),
                cleanup: Cleanup::Folder(top),
            })
        }
    }
}

impl Outputs {
    /// Prepares the output folder of a command that cannot resume (a paper set, a
    /// demonstration set, an Elo table, a page): the same checks as
    /// [`Outputs::run_dir`] without `--resume`, but the command writes into a staging folder
    /// beside the target (`.NAME.PID-N.staging`, [`Staged::path`]) and
    /// [`Staged::commit`] renames it into place once every file is written. Until then the
    /// target is untouched: a failure or a kill leaves the previous folder as it was (with
    /// `--force` too) and no half-written one, and a forced folder is replaced whole, so no
    /// file of the old output stays among the new ones.
    ///
    /// A staging folder of a process that is no longer running is removed here, and a
    /// folder such a process had moved aside to replace it (`.NAME.PID-N.replaced`, a kill
    /// between the two renames of [`Staged::commit`]) is put back first.
    ///
    /// ```
    /// # let d = std::env::temp_dir().join(format!("soccerlab-staged-doc-{}", std::process::id()));
    /// # std::fs::create_dir_all(&d).unwrap();
    /// use soccerlab_std::fsutil::{Outputs, write_text};
    /// let out = d.join("set");
    /// std::fs::create_dir_all(&out).unwrap();
    /// write_text(&out.join("old.csv"), "from the last run").unwrap();
    /// let staged = Outputs::new(true).staged_dir("--out", &out).unwrap(); // --force
    /// write_text(&staged.path().join("new.csv"), "1").unwrap();
    /// assert!(out.join("old.csv").exists(), "the old set stays until the new one is whole");
    /// staged.commit().unwrap();
    /// assert!(out.join("new.csv").exists() && !out.join("old.csv").exists());
    /// # std::fs::remove_dir_all(&d).unwrap();
    /// ```
    pub fn staged_dir(&mut self, flag: &str, dir: &Path) -> Result<Staged> {
        if dir.file_name().is_none() {
            bail!("{flag} {}: not a folder name", dir.display());
        }
        let target = resolved(dir);
        let parent = target.parent().unwrap_or(Path::new("/")).to_path_buf();
        let name = target
            .file_name()
            .with_context(|| format!("{flag} {}: not a folder name", dir.display()))?
            .to_string_lossy()
            .into_owned();
        recover_dead_stagings(&parent, &name, &target);
        self.claim(flag, dir, true)?;
        if target.exists() {
            if !target.is_dir() {
                bail!("{flag} {}: exists and is not a folder", dir.display());
            }
            let mut names: Vec<String> = std::fs::read_dir(&target)
                .with_context(|| format!("reading {}", dir.display()))?
                .flatten()
                .map(|e| e.file_name().to_string_lossy().into_owned())
                .collect();
            if !names.is_empty() && !self.force {
                names.sort();
                let shown = names.len().min(3);
                let more = if names.len() > shown { ", …" } else { "" };
                let what = if names.iter().any(|n| n == "config.json") {
                    "a run"
                } else {
                    "files"
                };
                bail!(
                    "{flag} {}: the folder already holds {what} ({}{more}); pass --force to replace its contents, or choose another {flag}",
                    dir.display(),
                    names[..shown].join(", ")
                );
            }
        }
        // Remember the highest folder that does not exist yet: a failure removes it all.
        let mut created = None;
        if !parent.exists() {
            let mut top = parent.clone();
            while let Some(p) = top.parent() {
                if p.as_os_str().is_empty() || p.exists() {
                    break;
                }
                top = p.to_path_buf();
            }
            std::fs::create_dir_all(&parent)
                .with_context(|| format!("creating {}", parent.display()))?;
            created = Some(top);
        }
        let staging = parent.join(format!(".{name}.{}.staging", unique_suffix()));
        if let Err(e) = std::fs::create_dir(&staging) {
            if let Some(top) = &created {
                let _ = std::fs::remove_dir_all(top);
            }
            return Err(e).with_context(|| format!("creating {}", staging.display()));
        }
        Ok(Staged {
            shown: dir.to_path_buf(),
            target,
            staging,
            created,
            committed: false,
        })
    }
}

/// `PID-N`: this process and a per-process counter, for names no other writer uses.
fn unique_suffix() -> String {
    static SEQ: AtomicU64 = AtomicU64::new(0);
    format!(
        "{}-{}",
        std::process::id(),
        SEQ.fetch_add(1, Ordering::Relaxed)
    )
}

/// The process id in `.NAME.PID-N.SUFFIX` when `file` is such a name for `name`.
fn leftover_pid(file: &str, name: &str, suffix: &str) -> Option<u32> {
    let rest = file
        .strip_prefix('.')?
        .strip_prefix(name)?
        .strip_prefix('.')?
        .strip_suffix(suffix)?
        .strip_suffix('.')?;
    let (pid, seq) = rest.split_once('-')?;
    (!seq.is_empty() && seq.bytes().all(|b| b.is_ascii_digit()))
        .then(|| pid.parse().ok())
        .flatten()
}

/// Cleans up after a staged writer of `name` in `parent` that died: its staging folder is
/// removed; a folder it had moved aside (`.replaced`) goes back to `target` when `target`
/// is missing (the kill came between the two renames), else it is removed.
fn recover_dead_stagings(parent: &Path, name: &str, target: &Path) {
    let Ok(entries) = std::fs::read_dir(parent) else {
        return;
    };
    let me = std::process::id();
    let dead = |pid: u32| pid != me && process_alive(pid) == Some(false);
    for e in entries.flatten() {
        let file = e.file_name();
        let Some(file) = file.to_str() else { continue };
        if leftover_pid(file, name, "staging").is_some_and(dead) {
            let _ = std::fs::remove_dir_all(e.path());
        } else if leftover_pid(file, name, "replaced").is_some_and(dead) {
            if target.exists() {
                let _ = std::fs::remove_dir_all(e.path());
            } else {
                let _ = std::fs::rename(e.path(), target);
            }
        }
    }
}

/// An output folder being written by a command that cannot resume
/// ([`Outputs::staged_dir`]). Dropping it without [`Staged::commit`] (the command failed)
/// removes the staging folder and any parent folder made for it; the target is untouched.
#[derive(Debug)]
pub struct Staged {
    /// The folder as the user named it (for messages).
    shown: PathBuf,
    /// Where it goes (resolved: a symbolic link to a folder is followed).
    target: PathBuf,
    staging: PathBuf,
    created: Option<PathBuf>,
    committed: bool,
}

impl Staged {
    /// The staging folder: write every file of the output here.
    pub fn path(&self) -> &Path {
        &self.staging
    }

    /// Every file is written: the staging folder becomes the target. An empty or missing
    /// target is replaced in one rename; a forced one is first moved aside
    /// (`.NAME.PID-N.replaced`), then removed once the new folder is in place.
    pub fn commit(mut self) -> Result<()> {
        let parent = self.target.parent().unwrap_or(Path::new("/"));
        let empty = |p: &Path| std::fs::read_dir(p).is_ok_and(|mut d| d.next().is_none());
        let aside = if self.target.is_dir() && !empty(&self.target) {
            let name = self
                .target
                .file_name()
                .unwrap_or_default()
                .to_string_lossy();
            let aside = parent.join(format!(".{name}.{}.replaced", unique_suffix()));
            std::fs::rename(&self.target, &aside).with_context(|| {
                format!(
                    "cannot replace {}: moving it aside to {}",
                    self.shown.display(),
                    aside.display()
                )
            })?;
            Some(aside)
        } else {
            None
        };
        if let Err(e) = std::fs::rename(&self.staging, &self.target) {
            if let Some(a) = &aside {
                let _ = std::fs::rename(a, &self.target);
            }
            return Err(e).with_context(|| {
                format!(
                    "cannot write {}: renaming {} into place",
                    self.shown.display(),
                    self.staging.display()
                )
            });
        }
        self.committed = true;
        if let Ok(d) = std::fs::File::open(parent) {
            let _ = d.sync_all();
        }
        if let Some(a) = aside {
            std::fs::remove_dir_all(&a).with_context(|| {
                format!(
                    "{} is written; removing the old one ({}) failed",
                    self.shown.display(),
                    a.display()
                )
            })?;
        }
        Ok(())
    }
}

impl Drop for Staged {
    fn drop(&mut self) {
        if self.committed {
            return;
        }
        let _ = std::fs::remove_dir_all(&self.staging);
        if let Some(top) = &self.created {
            let _ = std::fs::remove_dir_all(top);
        }
    }
}

/// `--resume` and `--force` together: refused (one continues a run, the other replaces it).
pub fn refuse_resume_with_force(resume: bool, force: bool) -> Result<()> {
    if resume && force {
        bail!(
            "--resume and --force contradict each other (continue the run, or replace it); pass one"
        );
    }
    Ok(())
}

#[derive(Debug)]
enum Cleanup {
    None,
    Contents,
    Folder(PathBuf),
}

/// A run folder prepared by [`Outputs::run_dir`]. Until [`RunDir::keep`] is called, dropping
/// it (the command failed) removes what the command put there when the folder was new or
/// empty: the command leaves the state it found. A folder that held files (`--force`,
/// `--resume`) is left as it is.
#[derive(Debug)]
pub struct RunDir {
    path: PathBuf,
    cleanup: Cleanup,
}

impl RunDir {
    /// The folder.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// The run is complete, or resumable from here: a later failure leaves the folder.
    pub fn keep(&mut self) {
        self.cleanup = Cleanup::None;
    }
}

impl Drop for RunDir {
    fn drop(&mut self) {
        match std::mem::replace(&mut self.cleanup, Cleanup::None) {
            Cleanup::None => {}
            Cleanup::Folder(top) => {
                let _ = std::fs::remove_dir_all(top);
            }
            Cleanup::Contents => {
                let _ = remove_contents(&self.path);
            }
        }
    }
}

/// Removes everything inside `dir` (a symbolic link is removed, not followed).
fn remove_contents(dir: &Path) -> Result<()> {
    for e in std::fs::read_dir(dir).with_context(|| format!("reading {}", dir.display()))? {
        let p = e
            .with_context(|| format!("reading {}", dir.display()))?
            .path();
        if p.is_dir() && !p.is_symlink() {
            std::fs::remove_dir_all(&p)
        } else {
            std::fs::remove_file(&p)
        }
        .with_context(|| format!("removing {} to start over", p.display()))?;
    }
    Ok(())
}

/// Whether process `pid` is alive, where the platform says (Linux's `/proc`); `None` where
/// it cannot tell, and then a temporary file is never taken for a dead writer's.
fn process_alive(pid: u32) -> Option<bool> {
    let proc = Path::new("/proc");
    proc.join("self")
        .exists()
        .then(|| proc.join(pid.to_string()).exists())
}

/// Removes `NAME.PID-N.tmp` files in `dir` left by a writer of `name` that is no longer
/// running (a process killed during [`write_atomic`]).
fn remove_stale_temporaries(dir: &Path, name: &std::ffi::OsStr) {
    let Some(name) = name.to_str() else { return };
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    let me = std::process::id();
    for e in entries.flatten() {
        let file = e.file_name();
        let Some(rest) = file
            .to_str()
            .and_then(|f| f.strip_prefix(name))
            .and_then(|r| r.strip_prefix('.'))
            .and_then(|r| r.strip_suffix(".tmp"))
        else {
            continue;
        };
        let Some((pid, seq)) = rest.split_once('-') else {
            continue;
        };
        let (Ok(pid), true) = (
            pid.parse::<u32>(),
            !seq.is_empty() && seq.bytes().all(|b| b.is_ascii_digit()),
        ) else {
            continue;
        };
        if pid != me && process_alive(pid) == Some(false) {
            let _ = std::fs::remove_file(e.path());
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_set_written_together_changes_all_or_nothing() {
        let d = std::env::temp_dir().join(format!("soccerlab-fsutil-all-{}", std::process::id()));
        std::fs::create_dir_all(&d).unwrap();
        let (a, b) = (d.join("a.html"), d.join("b.wasm"));
        write_atomic_all(&[(&a, b"old a"), (&b, b"old b")]).unwrap();
        // The second file cannot be written (its folder is missing): neither changes.
        let missing = d.join("no-such-folder").join("c.js");
        let e = write_atomic_all(&[(&a, b"new a"), (&missing, b"c")]).unwrap_err();
        assert!(format!("{e:#}").contains("cannot write"), "{e:#}");
        assert_eq!(std::fs::read(&a).unwrap(), b"old a");
        let names: Vec<_> = std::fs::read_dir(&d)
            .unwrap()
            .flatten()
            .map(|e| e.file_name())
            .collect();
        assert_eq!(names.len(), 2, "no temporary file is left: {names:?}");
        write_atomic_all(&[(&a, b"new a"), (&b, b"new b")]).unwrap();
        assert_eq!(std::fs::read(&b).unwrap(), b"new b");
        std::fs::remove_dir_all(&d).unwrap();
    }

    fn scratch(tag: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!(
            "soccerlab-fsutil-{tag}-{}-{}",
            std::process::id(),
            std::time::SystemTime::now()
                .duration_since(std::time::UNIX_EPOCH)
                .map_or(0, |d| d.as_nanos())
        ));
        std::fs::create_dir_all(&d).unwrap();
        d
    }

    fn leftovers(dir: &Path) -> Vec<String> {
        std::fs::read_dir(dir)
            .unwrap()
            .flatten()
            .map(|e| e.file_name().to_string_lossy().into_owned())
            .filter(|n| n.ends_with(".tmp"))
            .collect()
    }

    #[test]
    fn writes_and_replaces_leaving_no_temporary_file() {
        let d = scratch("replace");
        let p = d.join("a.txt");
        write_text(&p, "old").unwrap();
        write_text(&p, "new").unwrap();
        assert_eq!(std::fs::read_to_string(&p).unwrap(), "new");
        assert!(leftovers(&d).is_empty());
        std::fs::remove_dir_all(&d).unwrap();
    }

    #[test]
    fn a_failed_rename_removes_the_temporary_file_and_names_the_path() {
        let d = scratch("fail");
        // A non-empty folder where the file should go: the temporary file is written, the
        // rename over the folder fails.
        let p = d.join("taken");
        std::fs::create_dir_all(p.join("inside")).unwrap();
        let err = write_atomic(&p, b"x").unwrap_err();
        assert!(
            format!("{err:#}").contains(&p.display().to_string()),
            "{err:#}"
        );
        assert!(leftovers(&d).is_empty(), "{:?}", leftovers(&d));
        let missing = d.join("no-such-dir").join("f.png");
        let err = write_atomic(&missing, b"x").unwrap_err();
        assert!(
            err.to_string().contains(&missing.display().to_string()),
            "{err}"
        );
        assert!(!d.join("no-such-dir").exists());
        std::fs::remove_dir_all(&d).unwrap();
    }

    #[test]
    fn concurrent_writers_do_not_share_a_temporary_file() {
        let d = scratch("threads");
        let p = d.join("same.bin");
        std::thread::scope(|s| {
            for k in 0..8u8 {
                let p = &p;
                s.spawn(move || write_atomic(p, &[k; 4096]).unwrap());
            }
        });
        let got = std::fs::read(&p).unwrap();
        assert_eq!(got.len(), 4096);
        assert!(
            got.iter().all(|&b| b == got[0]),
            "one writer's bytes, whole"
        );
        assert!(leftovers(&d).is_empty());
        std::fs::remove_dir_all(&d).unwrap();
    }
    #[test]
    fn existing_outputs_are_refused_without_force_and_inputs_even_with_it() {
        let d = scratch("outputs");
        let (a, b) = (d.join("a.gif"), d.join("b.slpt"));
        std::fs::write(&a, "old").unwrap();
        std::fs::write(&b, "input").unwrap();
        let err = Outputs::new(false)
            .file("--out", &a)
            .unwrap_err()
            .to_string();
        assert!(
            err.contains("--out") && err.contains("a.gif") && err.contains("--force"),
            "{err}"
        );
        assert!(Outputs::new(true).file("--out", &a).is_ok());
        assert!(
            Outputs::new(false)
                .file("--out", &d.join("new.gif"))
                .is_ok()
        );
        // The same file under another spelling is still the input.
        let other = d.join(".").join("x").join("..").join("b.slpt");
        std::fs::create_dir_all(d.join("x")).unwrap();
        let mut o = Outputs::new(true);
        o.input(&b);
        let err = o.file("--out", &other).unwrap_err().to_string();
        assert!(
            err.contains("also an input") && err.contains("even with --force"),
            "{err}"
        );
        // Two outputs on one path.
        let mut o = Outputs::new(true);
        o.file("--out", &a).unwrap();
        let err = o
            .file("--svg", &d.join("x/../a.gif"))
            .unwrap_err()
            .to_string();
        assert!(err.contains("--out already writes"), "{err}");
        // A folder is not a file.
        let err = Outputs::new(true)
            .file("--out", &d.join("x"))
            .unwrap_err()
            .to_string();
        assert!(err.contains("is a folder"), "{err}");
        std::fs::remove_dir_all(&d).unwrap();
    }

    #[test]
    fn run_folders_with_files_need_force_or_resume_and_not_both() {
        let d = scratch("rundir");
        let run = d.join("run");
        std::fs::create_dir_all(&run).unwrap();
        std::fs::write(run.join("report.md"), "x").unwrap();
        let err = Outputs::new(false)
            .run_dir("--out", &run, None)
            .unwrap_err()
            .to_string();
        assert!(
            err.contains("already holds files (report.md)") && err.contains("--force"),
            "{err}"
        );
        assert!(!err.contains("--resume"), "no --resume offered: {err}");
        let err = Outputs::new(false)
            .run_dir("--out", &run, Some(false))
            .unwrap_err()
            .to_string();
        assert!(err.contains("--resume") && err.contains("--force"), "{err}");
        let err = Outputs::new(true)
            .run_dir("--out", &run, Some(true))
            .unwrap_err()
            .to_string();
        assert!(err.contains("--resume and --force"), "{err}");
        assert!(
            Outputs::new(false)
                .run_dir("--out", &run, Some(true))
                .is_ok()
        );
        assert!(Outputs::new(true).run_dir("--out", &run, None).is_ok());
        assert!(
            run.join("report.md").exists(),
            "a forced folder is not emptied on failure"
        );
        // An input inside the folder: refused even with --force.
        let mut o = Outputs::new(true);
        o.input(&run.join("report.md"));
        let err = o.run_dir("--out", &run, None).unwrap_err().to_string();
        assert!(err.contains("holds an input"), "{err}");
        let err = Outputs::new(false)
            .run_dir("--out", &run.join("report.md"), None)
            .unwrap_err()
            .to_string();
        assert!(err.contains("not a folder"), "{err}");
        // A resumable run started over: the old run's files go, none stays among the new.
        std::fs::create_dir_all(run.join("policies")).unwrap();
        write_text(&run.join("policies/step-9.slpol"), "old").unwrap();
        {
            let mut r = Outputs::new(true)
                .run_dir("--out", &run, Some(false))
                .unwrap();
            assert_eq!(std::fs::read_dir(&run).unwrap().count(), 0);
            write_text(&r.path().join("config.json"), "{}").unwrap();
            r.keep();
        }
        assert_eq!(names(&run), ["config.json"]);
        std::fs::remove_dir_all(&d).unwrap();
    }

    #[test]
    fn a_failed_run_removes_the_folders_it_created_or_the_files_it_put_in_an_empty_one() {
        let d = scratch("cleanup");
        let deep = d.join("a").join("b");
        {
            let r = Outputs::new(false).run_dir("--out", &deep, None).unwrap();
            write_text(&r.path().join("config.json"), "{}").unwrap();
        }
        assert!(!d.join("a").exists(), "the created folders are gone");
        {
            let mut r = Outputs::new(false).run_dir("--out", &deep, None).unwrap();
            r.keep();
        }
        assert!(deep.is_dir(), "a kept folder stays");
        {
            let r = Outputs::new(false).run_dir("--out", &deep, None).unwrap();
            std::fs::create_dir_all(r.path().join("sub")).unwrap();
            write_text(&r.path().join("sub/x.csv"), "1").unwrap();
            write_text(&r.path().join("y.csv"), "1").unwrap();
        }
        assert!(deep.is_dir(), "an empty folder found is left");
        assert_eq!(
            std::fs::read_dir(&deep).unwrap().count(),
            0,
            "and empty again"
        );
        std::fs::remove_dir_all(&d).unwrap();
    }

    fn names(dir: &Path) -> Vec<String> {
        let mut v: Vec<String> = std::fs::read_dir(dir)
            .unwrap()
            .flatten()
            .map(|e| e.file_name().to_string_lossy().into_owned())
            .collect();
        v.sort();
        v
    }

    #[test]
    fn a_staged_folder_replaces_the_old_one_whole_and_only_when_complete() {
        let d = scratch("staged");
        let out = d.join("set");
        // New: nothing at the target until the commit; a failure leaves nothing at all.
        {
            let s = Outputs::new(false)
                .staged_dir("--out", &d.join("a").join("set"))
                .unwrap();
            write_text(&s.path().join("x.csv"), "1").unwrap();
            assert!(!d.join("a").join("set").exists());
        }
        assert!(!d.join("a").exists(), "the parents it made are gone too");
        let s = Outputs::new(false).staged_dir("--out", &out).unwrap();
        write_text(&s.path().join("old.csv"), "old").unwrap();
        write_text(&s.path().join("keep.csv"), "old").unwrap();
        s.commit().unwrap();
        assert_eq!(names(&out), ["keep.csv", "old.csv"]);
        assert_eq!(names(&d), ["set"], "no staging folder left");
        // Without --force: refused, as a run folder would be.
        let err = Outputs::new(false)
            .staged_dir("--out", &out)
            .unwrap_err()
            .to_string();
        assert!(
            err.contains("already holds files") && err.contains("--force"),
            "{err}"
        );
        assert!(!err.contains("--resume"), "{err}");
        // --force, then a failure: the old folder is as it was.
        {
            let s = Outputs::new(true).staged_dir("--out", &out).unwrap();
            write_text(&s.path().join("keep.csv"), "new").unwrap();
        }
        assert_eq!(names(&out), ["keep.csv", "old.csv"]);
        assert_eq!(
            std::fs::read_to_string(out.join("keep.csv")).unwrap(),
            "old"
        );
        assert_eq!(names(&d), ["set"]);
        // --force, complete: the new folder whole, no stale file of the old one.
        let s = Outputs::new(true).staged_dir("--out", &out).unwrap();
        write_text(&s.path().join("keep.csv"), "new").unwrap();
        s.commit().unwrap();
        assert_eq!(names(&out), ["keep.csv"]);
        assert_eq!(
            std::fs::read_to_string(out.join("keep.csv")).unwrap(),
            "new"
        );
        assert_eq!(names(&d), ["set"]);
        // An empty folder found is replaced by the staged one.
        let empty = d.join("empty");
        std::fs::create_dir_all(&empty).unwrap();
        let s = Outputs::new(false).staged_dir("--out", &empty).unwrap();
        write_text(&s.path().join("y.csv"), "1").unwrap();
        s.commit().unwrap();
        assert_eq!(names(&empty), ["y.csv"]);
        std::fs::remove_dir_all(&d).unwrap();
    }

    #[test]
    fn a_dead_staged_writers_leftovers_are_cleaned_up_or_put_back() {
        let d = scratch("staged-dead");
        let mut child = std::process::Command::new("true").spawn().unwrap();
        let dead = child.id();
        child.wait().unwrap();
        // Killed while writing: its staging folder goes with the next run.
        let out = d.join("set");
        std::fs::create_dir_all(&out).unwrap();
        write_text(&out.join("a.csv"), "old").unwrap();
        let staging = d.join(format!(".set.{dead}-0.staging"));
        std::fs::create_dir_all(&staging).unwrap();
        let s = Outputs::new(true).staged_dir("--out", &out).unwrap();
        assert!(!staging.exists());
        drop(s);
        // Killed between the two renames of a commit: the old folder is put back.
        std::fs::rename(&out, d.join(format!(".set.{dead}-1.replaced"))).unwrap();
        let err = Outputs::new(false)
            .staged_dir("--out", &out)
            .unwrap_err()
            .to_string();
        assert!(err.contains("already holds files (a.csv)"), "{err}");
        assert_eq!(names(&d), ["set"]);
        std::fs::remove_dir_all(&d).unwrap();
    }

    #[test]
    fn a_dead_writers_temporary_files_go_with_the_next_write() {
        let d = scratch("stale");
        let p = d.join("qtable.slq");
        // A process id that is not running: a child that has exited and been waited for.
        let mut child = std::process::Command::new("true").spawn().unwrap();
        let dead = child.id();
        child.wait().unwrap();
        let stale = d.join(format!("qtable.slq.{dead}-0.tmp"));
        let live = d.join(format!("qtable.slq.{}-999.tmp", std::process::id()));
        let other = d.join(format!("other.slq.{dead}-0.tmp"));
        for f in [&stale, &live, &other] {
            std::fs::write(f, "partial").unwrap();
        }
        write_atomic(&p, b"whole").unwrap();
        assert!(!stale.exists(), "the dead writer's file is removed");
        assert!(live.exists(), "a running writer's file is left");
        assert!(other.exists(), "another target's file is left");
        std::fs::remove_dir_all(&d).unwrap();
    }
}
