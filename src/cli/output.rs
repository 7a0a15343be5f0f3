//! Output files that are never clobbered and never broken.
//!
//! Every output path of a command (`--csv`, `--json`, `--plot`, the `.rrd` of `--save`) is resolved and
//! checked by [`plan`] before any work starts, so a bad path costs nothing and leaves nothing
//! (exit 2):
//! - its directory must exist and be writable (probed with a temporary file, removed at once);
//! - an existing target must be a regular, writable file: a directory, a device node
//!   (`/dev/null`), a fifo or a socket is refused, never replaced;
//! - a **symbolic link is followed**: the file it points to is replaced and the link is kept
//!   (a dangling link is refused); the note on stderr says so;
//! - no output may be an input (the case file; compared by canonical path and by device and
//!   inode, so a hard link is caught too), and no two outputs may share a path (canonical paths;
//!   a file not yet created is compared through its canonical directory).
//!
//! [`write`] then writes through a uniquely named temporary file in the target's directory
//! (`tempfile::NamedTempFile`), synced, and renamed over the target: a failed write (disk full)
//! is reported with the system's reason and leaves no partial file, and concurrent runs never
//! share a temporary name. While it exists the temporary file is registered with
//! [`super::signals`], so a second Ctrl-C (which quits at once) removes it too.
//!
//! The outputs of one command are written as a [`Batch`]: each is staged (written to its
//! temporary file and synced), and they are renamed into place only when every one was
//! staged, so a failure (disk full) leaves none of them (no `force.svg` without
//! `force.png`, no CSV without its JSON), and every failure is reported, not only the first.

use pantocat::{Error, Result};
use std::io::Write;
use std::path::{Path, PathBuf};

/// An output path, resolved and checked.
#[derive(Debug, Clone)]
pub struct Target {
    /// The flag that named it (`--csv`), for messages.
    pub flag: String,
    /// The path as given.
    pub given: PathBuf,
    /// The canonical path written: the target of a symbolic link, in a canonical directory.
    pub path: PathBuf,
    /// Permissions of the file being replaced, kept on the new one.
    permissions: Option<std::fs::Permissions>,
}

/// Identity of an existing file: (device, inode).
#[cfg(unix)]
fn file_id(m: &std::fs::Metadata) -> Option<(u64, u64)> {
    use std::os::unix::fs::MetadataExt;
    Some((m.dev(), m.ino()))
}

#[cfg(not(unix))]
fn file_id(_: &std::fs::Metadata) -> Option<(u64, u64)> {
    None
}

fn refuse(flag: &str, path: &Path, message: impl Into<String>) -> Error {
    Error::File {
        path: path.to_path_buf(),
        message: format!("{flag}: {}", message.into()),
        input: true,
    }
}

/// Resolves one output path and checks that it may be written (see the module docs).
pub fn resolve(flag: &str, given: &Path) -> Result<Target> {
    let no_name = || refuse(flag, given, "is not a file path (no file name)");
    let path = match std::fs::symlink_metadata(given) {
        Ok(_) => std::fs::canonicalize(given).map_err(|e| {
            refuse(
                flag,
                given,
                format!(
                    "is a symbolic link that leads nowhere ({e}): pantocat writes through links to existing files only"
                ),
            )
        })?,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
            let name = given.file_name().ok_or_else(no_name)?;
            let parent = match given.parent() {
                Some(p) if !p.as_os_str().is_empty() => p,
                _ => Path::new("."),
            };
            let dir = std::fs::canonicalize(parent).map_err(|e| {
                refuse(
                    flag,
                    given,
                    format!("directory {} does not exist ({e})", parent.display()),
                )
            })?;
            if !dir.is_dir() {
                return Err(refuse(
                    flag,
                    given,
                    format!("{} is not a directory", parent.display()),
                ));
            }
            dir.join(name)
        }
        Err(e) => return Err(refuse(flag, given, format!("cannot be examined: {e}"))),
    };
    let mut permissions = None;
    match std::fs::metadata(&path) {
        Ok(m) if m.is_dir() => return Err(refuse(flag, given, "is a directory")),
        Ok(m) if !m.is_file() => {
            return Err(refuse(
                flag,
                given,
                "is not a regular file (a device, fifo or socket): refused, pantocat writes regular files only",
            ));
        }
        Ok(m) if m.permissions().readonly() => {
            return Err(refuse(flag, given, "is read-only"));
        }
        Ok(m) => permissions = Some(m.permissions()),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {}
        Err(e) => return Err(refuse(flag, given, format!("cannot be examined: {e}"))),
    }
    let dir = path.parent().ok_or_else(no_name)?;
    tempfile::Builder::new()
        .prefix(".pantocat-probe-")
        .tempfile_in(dir)
        .map_err(|e| {
            refuse(
                flag,
                given,
                format!("cannot write in directory {}: {e}", dir.display()),
            )
        })?;
    Ok(Target {
        flag: flag.to_string(),
        given: given.to_path_buf(),
        path,
        permissions,
    })
}

/// Resolves and checks every output of a command before it runs: each path on its own
/// ([`resolve`]), none equal to an input, no two equal. `outputs` are (flag, path); `inputs`
/// are files the command reads. `reserved` are extra paths an output may not take (the
/// recorder's temporary file).
pub fn plan(
    inputs: &[PathBuf],
    outputs: &[(&str, &Path)],
    reserved: impl Fn(&Target) -> Vec<PathBuf>,
) -> Result<Vec<Target>> {
    let inputs: Vec<(PathBuf, Option<(u64, u64)>)> = inputs
        .iter()
        .filter_map(|p| {
            let canon = std::fs::canonicalize(p).ok()?;
            let id = std::fs::metadata(&canon).ok().and_then(|m| file_id(&m));
            Some((canon, id))
        })
        .collect();
    let mut targets: Vec<Target> = Vec::new();
    for (flag, given) in outputs {
        let t = resolve(flag, given)?;
        let id = std::fs::metadata(&t.path).ok().and_then(|m| file_id(&m));
        for (input, input_id) in &inputs {
            if *input == t.path || (id.is_some() && id == *input_id) {
                return Err(refuse(
                    flag,
                    given,
                    format!(
                        "is the input file {}: refused, it would be overwritten",
                        input.display()
                    ),
                ));
            }
        }
        for other in &targets {
            if other.path == t.path || reserved(other).contains(&t.path) {
                return Err(refuse(
                    flag,
                    given,
                    format!(
                        "is also the path of {} ({}): give each output its own file",
                        other.flag,
                        other.given.display()
                    ),
                ));
            }
            if reserved(&t).contains(&other.path) {
                return Err(refuse(
                    flag,
                    given,
                    format!(
                        "its temporary file would be {} ({}): give each output its own file",
                        other.flag,
                        other.given.display()
                    ),
                ));
            }
        }
        if t.given != t.path && std::fs::symlink_metadata(given).is_ok_and(|m| m.is_symlink()) {
            eprintln!(
                "pantocat: {flag} {} is a symbolic link: writing its target {}",
                given.display(),
                t.path.display()
            );
        }
        targets.push(t);
    }
    Ok(targets)
}

/// The checked outputs of one command, each taken out by the flag that named it.
#[derive(Debug, Default)]
pub struct Plan(Vec<Target>);

impl Plan {
    /// The target of `flag`, if that output was given (each is taken once).
    pub fn take(&mut self, flag: &str) -> Option<Target> {
        let i = self.0.iter().position(|t| t.flag == flag)?;
        Some(self.0.remove(i))
    }
}

/// [`plan`] over the outputs a command was given: `(flag, path)` pairs, an absent path
/// skipped; `inputs` are the files the command reads (absent ones skipped too).
pub fn plan_given(
    inputs: &[Option<&Path>],
    outputs: &[(&str, Option<&Path>)],
    reserved: impl Fn(&Target) -> Vec<PathBuf>,
) -> Result<Plan> {
    let inputs: Vec<PathBuf> = inputs.iter().flatten().map(|p| p.to_path_buf()).collect();
    let outputs: Vec<(&str, &Path)> = outputs
        .iter()
        .filter_map(|(flag, p)| p.map(|p| (*flag, p)))
        .collect();
    if outputs.is_empty() {
        return Ok(Plan::default());
    }
    plan(&inputs, &outputs, reserved).map(Plan)
}

/// Writes `text` to the target atomically: a unique temporary file in the same directory,
/// synced, then renamed over the target. On failure the temporary file is removed and the
/// A CSV document from its records, header first, through the `csv` crate: a field with a
/// comma, a quote or a line break is quoted (a parameter path, a case name), `\n` ends a line.
pub fn csv_text<R, F>(records: impl IntoIterator<Item = R>) -> Result<String>
where
    R: IntoIterator<Item = F>,
    F: AsRef<[u8]>,
{
    let mut w = csv::WriterBuilder::new()
        .flexible(false)
        .from_writer(Vec::new());
    let failed = |e: &dyn std::fmt::Display| Error::Run(format!("the CSV cannot be made: {e}"));
    for r in records {
        w.write_record(r).map_err(|e| failed(&e))?;
    }
    let bytes = w.into_inner().map_err(|e| failed(&e))?;
    String::from_utf8(bytes).map_err(|e| failed(&e))
}

/// error carries the system's reason (exit 1: the path was checked, the system failed).
pub fn write(target: &Target, text: &str) -> Result<()> {
    write_bytes(target, text.as_bytes())
}

/// [`write`] for bytes (a PNG figure, a recording made in memory).
pub fn write_bytes(target: &Target, bytes: &[u8]) -> Result<()> {
    stage(target, bytes)?.publish()
}

/// An output written to its temporary file and synced, not yet in place; dropped, the
/// temporary file is removed.
pub struct Staged {
    target: Target,
    /// Some until published.
    tmp: Option<tempfile::NamedTempFile>,
}

impl Staged {
    /// Renames the temporary file over the target.
    pub fn publish(mut self) -> Result<()> {
        let Some(tmp) = self.tmp.take() else {
            return Ok(());
        };
        let tmp_path = tmp.path().to_path_buf();
        let result = tmp
            .persist(&self.target.path)
            .map(|_| ())
            .map_err(|e| Error::File {
                path: self.target.given.clone(),
                message: format!(
                    "cannot write {}: cannot rename the temporary file: {}",
                    self.target.flag, e.error
                ),
                input: false,
            });
        super::signals::forget_temporary(&tmp_path);
        result
    }

    /// The path as given, for messages.
    pub fn given(&self) -> &Path {
        &self.target.given
    }
}

impl Drop for Staged {
    fn drop(&mut self) {
        if let Some(tmp) = self.tmp.take() {
            let path = tmp.path().to_path_buf();
            drop(tmp); // removes the file
            super::signals::forget_temporary(&path);
        }
    }
}

/// Writes `bytes` to a new temporary file beside the target and syncs it (see [`write`]).
pub fn stage(target: &Target, bytes: &[u8]) -> Result<Staged> {
    let fail = |what: &str, e: &dyn std::fmt::Display| Error::File {
        path: target.given.clone(),
        message: format!("cannot write {}: {what}: {e}", target.flag),
        input: false,
    };
    // the check made before the run, again: the path may have changed meanwhile
    if let Ok(m) = std::fs::metadata(&target.path)
        && !m.is_file()
    {
        return Err(fail("refused", &"it is no longer a regular file"));
    }
    let dir = target
        .path
        .parent()
        .ok_or_else(|| fail("refused", &"no directory"))?;
    let name = target
        .path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let prefix = format!(".{name}.");
    let mut builder = tempfile::Builder::new();
    builder.prefix(&prefix).suffix(".tmp");
    #[cfg(unix)]
    let default_mode = {
        use std::os::unix::fs::PermissionsExt;
        // as `File::create`: 0o666 less the umask (applied by open(2))
        std::fs::Permissions::from_mode(0o666)
    };
    #[cfg(unix)]
    builder.permissions(target.permissions.clone().unwrap_or(default_mode));
    let tmp = builder
        .tempfile_in(dir)
        .map_err(|e| fail("cannot create a temporary file", &e))?;
    super::signals::remove_on_quit(tmp.path());
    let mut staged = Staged {
        target: target.clone(),
        tmp: Some(tmp),
    };
    if let Some(f) = staged.tmp.as_mut() {
        f.write_all(bytes)
            .and_then(|_| f.as_file().sync_all())
            .map_err(|e| fail("write failed", &e))?;
    }
    Ok(staged)
}

/// The outputs of one command, written together (see the module docs): [`Batch::add`] each
/// (or its failure), then [`Batch::commit`].
#[derive(Default)]
pub struct Batch {
    staged: Vec<Staged>,
    failed: Vec<Error>,
    /// Directories made for these outputs (`run --plot DIR`), removed again if they fail.
    made_dirs: Vec<PathBuf>,
}

impl Batch {
    /// Stages one output, or records why its content could not be made.
    pub fn add(&mut self, target: &Target, bytes: Result<Vec<u8>>) {
        match bytes.and_then(|b| stage(target, &b)) {
            Ok(s) => self.staged.push(s),
            Err(e) => self.failed.push(e),
        }
    }

    /// [`Batch::add`] for text.
    pub fn add_text(&mut self, target: &Target, text: Result<String>) {
        self.add(target, text.map(String::into_bytes));
    }

    /// Records the failure of an output written otherwise (the recording).
    pub fn fail(&mut self, e: Error) {
        self.failed.push(e);
    }

    /// Takes in the outputs of another batch (staged apart, e.g. the figures, so that an
    /// interruption can drop them all).
    pub fn absorb(&mut self, mut other: Batch) {
        self.staged.append(&mut other.staged);
        self.failed.append(&mut other.failed);
        self.made_dirs.append(&mut other.made_dirs);
    }

    /// Records a directory made for these outputs: if they fail, it is removed again (when
    /// empty).
    pub fn made_dir(&mut self, dir: &Path) {
        self.made_dirs.push(dir.to_path_buf());
    }

    /// Puts every staged output in place if none failed. Otherwise removes them all, prints
    /// every failure but the first (`error: …`) and which outputs are not written, and
    /// returns the first failure. A rename that fails midway reports the outputs already in
    /// place.
    pub fn commit(self) -> Result<()> {
        self.commit_named().map(|_| ())
    }

    /// [`Batch::commit`], returning the paths (as given) of the outputs put in place.
    pub fn commit_named(mut self) -> Result<Vec<String>> {
        let staged = std::mem::take(&mut self.staged);
        let mut failed = std::mem::take(&mut self.failed).into_iter();
        if let Some(first) = failed.next() {
            for e in failed {
                eprintln!("error: {e}");
            }
            if !staged.is_empty() {
                let names: Vec<String> = staged
                    .iter()
                    .map(|s| s.given().display().to_string())
                    .collect();
                eprintln!(
                    "pantocat: not written, as another output failed: {}",
                    names.join(", ")
                );
            }
            // dropped: the staged files and (by Drop) the directories made are removed
            return Err(first);
        }
        self.made_dirs.clear();
        let mut done: Vec<String> = Vec::new();
        for s in staged {
            let name = s.given().display().to_string();
            if let Err(e) = s.publish() {
                if !done.is_empty() {
                    eprintln!("pantocat: written before the failure: {}", done.join(", "));
                }
                return Err(e);
            }
            done.push(name);
        }
        Ok(done)
    }
}

impl Drop for Batch {
    /// Not committed (or failed): the staged files go (their own drop), then the directories
    /// made for them, if empty.
    fn drop(&mut self) {
        self.staged.clear();
        for d in self.made_dirs.iter().rev() {
            let _ = std::fs::remove_dir(d);
        }
    }
}
