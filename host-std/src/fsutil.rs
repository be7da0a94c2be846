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
    static SEQ: AtomicU64 = AtomicU64::new(0);
    let dir = path
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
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
    let written = (|| -> Result<()> {
        let mut f =
            std::fs::File::create(&tmp).with_context(|| format!("creating {}", tmp.display()))?;
        f.write_all(bytes)
            .with_context(|| format!("writing {}", tmp.display()))?;
        f.sync_all()
            .with_context(|| format!("flushing {}", tmp.display()))?;
        drop(f);
        std::fs::rename(&tmp, path)
            .with_context(|| format!("renaming {} to {}", tmp.display(), path.display()))
    })();
    if let Err(e) = written {
        let _ = std::fs::remove_file(&tmp);
        return Err(e.context(format!("cannot write {}", path.display())));
    }
    // Best effort: where a folder cannot be opened or flushed (not every platform allows
    // it), the rename has still happened.
    if let Ok(d) = std::fs::File::open(dir) {
        let _ = d.sync_all();
    }
    Ok(())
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
///    fails before the run became resumable ([`RunDir`]);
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
    /// run) or `--force` (start over; files of the old run the new one does not write stay).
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
            Ok(RunDir {
                path: dir.to_path_buf(),
                cleanup: if empty {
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
                if let Ok(entries) = std::fs::read_dir(&self.path) {
                    for e in entries.flatten() {
                        let p = e.path();
                        let _ = if p.is_dir() && !p.is_symlink() {
                            std::fs::remove_dir_all(&p)
                        } else {
                            std::fs::remove_file(&p)
                        };
                    }
                }
            }
        }
    }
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
