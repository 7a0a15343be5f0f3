//! The `.rrd` file sink: the recording is encoded into a private temporary file in the
//! destination's directory, and renamed to the final name only when it is complete.
//!
//! Rerun's own `FileSink` opens the file by path and, when a write fails (disk full), only logs
//! the error through `re_log` and stops: the flush then says "File-writer thread shut down
//! prematurely" and the truncated file would be renamed into place. Here the encoder writes
//! through [`Tracked`], which keeps the first I/O error and counts the bytes written, so
//! [`FileSink::finish`] can tell "no space left on device" and refuse to publish the file.
//! The temporary file has a unique name (`<name>.XXXXXX.partial`, created with `O_EXCL`), so
//! concurrent runs with the same `--save` path never write into each other's file.

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};
use std::time::Duration;

use rerun::external::re_build_info::CrateVersion;
use rerun::external::re_log_encoding::{Encoder, EncodingOptions};
use rerun::log::LogMsg;
use rerun::sink::{LogSink, SinkFlushError};

use crate::{Error, Result};

/// Buffer between the encoder and the file (bytes).
const WRITE_BUFFER: usize = 1 << 20;

/// What the writer saw, shared between the sink (inside the recording stream) and the
/// [`Recorder`](super::Recorder), which checks it after the stream is dropped.
#[derive(Default)]
pub(super) struct WriteState {
    /// Bytes accepted by the file (after the buffer).
    written: u64,
    /// The first write error; later writes are refused.
    error: Option<std::io::Error>,
    /// The encoder wrote its footer and the file was synced.
    finished: bool,
}

/// A writer that remembers its first error and counts what reached the file.
pub(super) struct Tracked<W: Write> {
    inner: W,
    state: Arc<Mutex<WriteState>>,
}

impl<W: Write> Tracked<W> {
    fn fail(&self, e: &std::io::Error) -> std::io::Error {
        let mut s = lock(&self.state);
        if s.error.is_none() {
            s.error = Some(std::io::Error::new(e.kind(), e.to_string()));
        }
        std::io::Error::new(e.kind(), e.to_string())
    }
}

impl<W: Write> Write for Tracked<W> {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        if let Some(e) = &lock(&self.state).error {
            return Err(std::io::Error::new(e.kind(), e.to_string()));
        }
        match self.inner.write(buf) {
            Ok(n) => {
                lock(&self.state).written += n as u64;
                Ok(n)
            }
            Err(e) if e.kind() == std::io::ErrorKind::Interrupted => Err(e),
            Err(e) => Err(self.fail(&e)),
        }
    }

    fn flush(&mut self) -> std::io::Result<()> {
        self.inner.flush().map_err(|e| self.fail(&e))
    }
}

fn lock(m: &Mutex<WriteState>) -> std::sync::MutexGuard<'_, WriteState> {
    // A panic while holding the lock cannot leave the counters inconsistent: keep going.
    m.lock().unwrap_or_else(std::sync::PoisonError::into_inner)
}

/// Something the sink can sync to disk when it finishes.
pub(super) trait Durable: Write + Send + 'static {
    fn sync(&mut self) -> std::io::Result<()>;
}

impl Durable for BufWriter<File> {
    fn sync(&mut self) -> std::io::Result<()> {
        self.flush()?;
        self.get_ref().sync_all()
    }
}

/// A [`LogSink`] that encodes to `W` (a buffered temporary file in production).
pub(super) struct FileSink<W: Durable> {
    encoder: Mutex<Option<Encoder<Tracked<W>>>>,
    state: Arc<Mutex<WriteState>>,
}

impl<W: Durable> FileSink<W> {
    pub(super) fn new(out: W) -> Result<(FileSink<W>, Arc<Mutex<WriteState>>)> {
        let state = Arc::new(Mutex::new(WriteState::default()));
        let w = Tracked {
            inner: out,
            state: Arc::clone(&state),
        };
        // Rerun's own file sink's version and framing, without its LZ4: compressing every
        // chunk was the largest single cost of a saved run (docs/performance.md) for a file
        // half the size; `rerun rrd optimize` recompresses a file that is kept.
        let encoder = Encoder::new_eager(
            CrateVersion::LOCAL,
            EncodingOptions::PROTOBUF_UNCOMPRESSED,
            w,
        )
        .map_err(|e| Error::Record(format!("cannot start the .rrd stream: {e}")))?;
        Ok((
            FileSink {
                encoder: Mutex::new(Some(encoder)),
                state: Arc::clone(&state),
            },
            state,
        ))
    }

    fn with_encoder(&self, f: impl FnOnce(&mut Encoder<Tracked<W>>)) {
        let mut guard = self
            .encoder
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner);
        if let Some(e) = guard.as_mut() {
            f(e);
        }
    }

    /// Writes the footer, flushes and syncs; the outcome lands in the shared state.
    fn finish(&self) {
        let mut guard = self
            .encoder
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner);
        let Some(mut encoder) = guard.take() else {
            return;
        };
        let ok = encoder.finish().is_ok();
        // `into_inner` hands the writer back without the encoder's own drop-time finish.
        if let Ok(mut w) = encoder.into_inner() {
            let synced = w.inner.sync().map_err(|e| w.fail(&e)).is_ok();
            let mut s = lock(&self.state);
            s.finished = ok && synced && s.error.is_none();
        }
    }
}

impl<W: Durable> LogSink for FileSink<W> {
    fn send(&self, msg: LogMsg) {
        // An error is kept by `Tracked` (I/O) or ignored here (encoding: a bug in Rerun, and
        // the message is dropped as Rerun's own sink does).
        self.with_encoder(|e| {
            let _ = e.append(&msg);
        });
    }

    fn flush_blocking(&self, _timeout: Duration) -> Result<(), SinkFlushError> {
        self.with_encoder(|e| {
            let _ = e.flush_blocking();
        });
        match &lock(&self.state).error {
            Some(e) => Err(SinkFlushError::failed(io_text(e))),
            None => Ok(()),
        }
    }

    fn defers_finalization_to_shutdown(&self) -> bool {
        true
    }
}

impl<W: Durable> Drop for FileSink<W> {
    fn drop(&mut self) {
        self.finish();
    }
}

/// An I/O error in words, saying "no space left on device" plainly when that is the cause.
pub(super) fn io_text(e: &std::io::Error) -> String {
    match e.kind() {
        std::io::ErrorKind::StorageFull => format!("no space left on device ({e})"),
        std::io::ErrorKind::QuotaExceeded => format!("disk quota exceeded ({e})"),
        _ => e.to_string(),
    }
}

/// The first write error, in words (for tests).
#[cfg(test)]
pub(super) fn state_error(state: &Mutex<WriteState>) -> Option<String> {
    lock(state).error.as_ref().map(io_text)
}

/// The destination of a `--save`: a private temporary file beside it, published by rename.
pub(super) struct SaveTarget {
    /// The final path (a symlink is resolved: the recording is written through it).
    pub(super) path: PathBuf,
    temp: tempfile::TempPath,
    state: Arc<Mutex<WriteState>>,
}

/// Checks the destination and creates the temporary file and its sink.
pub(super) fn open(path: &Path) -> Result<(SaveTarget, FileSink<BufWriter<File>>)> {
    let file_error = |message: String, input: bool| Error::File {
        path: path.to_owned(),
        message,
        input,
    };
    // Write through a symlink to its target (the link stays a link).
    let path = match std::fs::symlink_metadata(path) {
        Ok(m) if m.file_type().is_symlink() => match std::fs::canonicalize(path) {
            Ok(target) => target,
            Err(e) => {
                return Err(file_error(
                    format!("cannot save the recording through this symbolic link: {e}"),
                    true,
                ));
            }
        },
        _ => path.to_owned(),
    };
    if let Ok(m) = std::fs::metadata(&path)
        && !m.is_file()
    {
        return Err(file_error(
            "cannot save the recording here: it exists and is not a regular file".into(),
            true,
        ));
    }
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_owned(),
        _ => PathBuf::from("."),
    };
    if !dir.is_dir() {
        return Err(file_error(
            format!(
                "cannot save the recording: directory {} does not exist",
                dir.display()
            ),
            true,
        ));
    }
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "recording.rrd".into());
    let prefix = format!("{name}.");
    let mut builder = tempfile::Builder::new();
    builder.prefix(&prefix).suffix(".partial");
    #[cfg(unix)]
    {
        // Like a file created by `File::create`: 0o666 less the umask.
        use std::os::unix::fs::PermissionsExt as _;
        builder.permissions(std::fs::Permissions::from_mode(0o666));
    }
    let temp = builder.tempfile_in(&dir).map_err(|e| {
        let input = matches!(
            e.kind(),
            std::io::ErrorKind::PermissionDenied
                | std::io::ErrorKind::NotFound
                | std::io::ErrorKind::NotADirectory
                | std::io::ErrorKind::ReadOnlyFilesystem
        );
        file_error(
            format!(
                "cannot create a temporary file in {}: {}",
                dir.display(),
                io_text(&e)
            ),
            input,
        )
    })?;
    let (file, temp) = temp.into_parts();
    let (sink, state) = FileSink::new(BufWriter::with_capacity(WRITE_BUFFER, file))?;
    Ok((SaveTarget { path, temp, state }, sink))
}

impl SaveTarget {
    /// The temporary file being written.
    pub(super) fn temp_path(&self) -> &Path {
        &self.temp
    }

    /// After the stream is dropped: checks that every byte reached the file and renames it to
    /// the final name; on any failure the temporary file is removed and nothing is published.
    pub(super) fn publish(self) -> Result<PathBuf> {
        let fail = |message: String| Error::File {
            path: self.path.clone(),
            message,
            input: false,
        };
        {
            let s = lock(&self.state);
            if let Some(e) = &s.error {
                return Err(fail(format!(
                    "the recording could not be written: {}; no file was left",
                    io_text(e)
                )));
            }
            if !s.finished {
                return Err(fail(
                    "the recording was not finalised (no footer written); no file was left".into(),
                ));
            }
            let on_disk = std::fs::metadata(&self.temp).map(|m| m.len());
            if on_disk.as_ref().ok() != Some(&s.written) {
                return Err(fail(format!(
                    "the recording is incomplete on disk ({} of {} bytes); no file was left",
                    on_disk.map_or_else(|e| e.to_string(), |n| n.to_string()),
                    s.written
                )));
            }
        }
        let path = self.path.clone();
        self.temp.persist(&path).map_err(|e| Error::File {
            path: path.clone(),
            message: format!(
                "cannot rename the finished recording into place: {}",
                e.error
            ),
            input: false,
        })?;
        Ok(path)
    }

    /// Keeps the temporary file (finalised but incomplete: the run did not finish) and returns
    /// its path.
    pub(super) fn keep(self) -> Option<PathBuf> {
        self.temp.keep().ok()
    }
}
