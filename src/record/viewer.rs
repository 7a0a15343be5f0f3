//! Live sinks: a gRPC stream to a running viewer (that never blocks the simulation when no
//! viewer listens), a spawned `rerun` viewer, and (feature `web`) the gRPC and web-viewer
//! servers hosted by this process.

use std::path::PathBuf;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::time::{Duration, Instant};

use crossbeam_channel::{Receiver, Sender};
use rerun::{RecordingStream, RecordingStreamBuilder};

use super::{RecordError, err};

// ------------------------------------------------------------------------------------------
// gRPC: a sink that never blocks the simulation when no viewer is listening.

/// Builds a stream to a gRPC proxy URL through [`NonBlockingGrpcSink`].
pub(super) fn grpc_stream(
    builder: RecordingStreamBuilder,
    url: &str,
) -> Result<RecordingStream, RecordError> {
    use rerun::external::re_uri;
    let uri = match url.parse::<re_uri::RedapUri>() {
        Ok(re_uri::RedapUri::Proxy(uri)) => uri,
        Ok(_) => {
            return Err(RecordError(format!(
                "{url} is not a viewer proxy URL (expected e.g. rerun+http://127.0.0.1:9876/proxy)"
            )));
        }
        Err(e) => return Err(err(&format!("invalid viewer URL {url:?}"), e)),
    };
    let host = uri.origin.host.to_string();
    let host = host
        .trim_start_matches('[')
        .trim_end_matches(']')
        .to_owned();
    let port = uri.origin.port;
    let reachable = std::net::ToSocketAddrs::to_socket_addrs(&(host.as_str(), port))
        .ok()
        .and_then(|mut a| a.next())
        .is_some_and(|a| {
            std::net::TcpStream::connect_timeout(&a, Duration::from_millis(500)).is_ok()
        });
    if !reachable {
        eprintln!(
            "pantocat: warning: no Rerun viewer is listening at {url}; the run goes on, and the \
             recording is dropped unless a viewer starts there within a few seconds \
             (start one with `rerun`, or use --save FILE.rrd)"
        );
    }
    let sink = NonBlockingGrpcSink::new(rerun::sink::GrpcSink::new(uri), url.to_owned(), reachable);
    let (enabled, store_info, properties, batcher_config, hooks, blueprint) = builder.into_args();
    if !enabled {
        return Ok(RecordingStream::disabled());
    }
    let rec = RecordingStream::new(
        store_info,
        properties,
        batcher_config,
        hooks,
        Box::new(sink),
    )
    .map_err(|e| err("cannot create the recording stream", e))?;
    if let Some(bp) = blueprint {
        bp.send(&rec)
            .map_err(|e| err("cannot send the blueprint", e))?;
    }
    Ok(rec)
}

enum GrpcCmd {
    Msg(rerun::log::LogMsg),
    Flush(Duration, Sender<Result<(), rerun::sink::SinkFlushError>>),
}

/// Wraps a [`rerun::sink::GrpcSink`] behind a bounded queue drained by its own thread.
/// While connected, a full queue blocks (a live viewer's back-pressure); while connecting or
/// disconnected, messages that do not fit are dropped with one warning, so the recorder (and
/// through it the simulation) never hangs on a missing viewer.
struct NonBlockingGrpcSink {
    grpc: Arc<rerun::sink::GrpcSink>,
    queue: Option<Sender<GrpcCmd>>,
    done: Receiver<()>,
    dropped: AtomicU64,
    warned: AtomicBool,
    url: String,
    /// Whether the viewer's port accepted a TCP connection at start; if not, flushes don't
    /// wait for it.
    viewer_seen_at_start: bool,
}

const GRPC_QUEUE: usize = 2048;
/// How long a flush waits for a viewer that has not connected yet.
const GRPC_CONNECT_GRACE: Duration = Duration::from_secs(5);

impl NonBlockingGrpcSink {
    fn new(grpc: rerun::sink::GrpcSink, url: String, viewer_seen_at_start: bool) -> Self {
        let grpc = Arc::new(grpc);
        let (tx, rx) = crossbeam_channel::bounded::<GrpcCmd>(GRPC_QUEUE);
        let (done_tx, done) = crossbeam_channel::bounded::<()>(1);
        let g = Arc::clone(&grpc);
        let url2 = url.clone();
        let spawned = std::thread::Builder::new()
            .name("pantocat-grpc".into())
            .spawn(move || {
                use rerun::sink::LogSink as _;
                let mut warned = false;
                for cmd in rx {
                    match cmd {
                        GrpcCmd::Msg(m) => g.send(m),
                        GrpcCmd::Flush(timeout, reply) => {
                            reply.send(g.flush_blocking(timeout)).ok();
                        }
                    }
                    if !warned
                        && let rerun::sink::GrpcSinkConnectionState::Disconnected(Err(e)) =
                            g.status()
                    {
                        eprintln!("pantocat: warning: lost the viewer at {url2}: {e}");
                        warned = true;
                    }
                }
                drop(g);
                drop(done_tx);
            });
        if let Err(e) = spawned {
            eprintln!("pantocat: warning: cannot start the gRPC forwarding thread: {e}");
        }
        NonBlockingGrpcSink {
            grpc,
            queue: Some(tx),
            done,
            dropped: AtomicU64::new(0),
            warned: AtomicBool::new(false),
            url,
            viewer_seen_at_start,
        }
    }

    fn connected(&self) -> bool {
        matches!(
            self.grpc.status(),
            rerun::sink::GrpcSinkConnectionState::Connected
        )
    }
}

impl rerun::sink::LogSink for NonBlockingGrpcSink {
    fn send(&self, msg: rerun::log::LogMsg) {
        let Some(queue) = &self.queue else { return };
        if self.connected() {
            queue.send(GrpcCmd::Msg(msg)).ok();
        } else if queue.try_send(GrpcCmd::Msg(msg)).is_err() {
            self.dropped.fetch_add(1, Ordering::Relaxed);
            if !self.warned.swap(true, Ordering::Relaxed) {
                eprintln!(
                    "pantocat: warning: no Rerun viewer connected at {}; dropping recording data \
                     (the simulation continues)",
                    self.url
                );
            }
        }
    }

    fn flush_blocking(&self, timeout: Duration) -> Result<(), rerun::sink::SinkFlushError> {
        use rerun::sink::{GrpcSinkConnectionState as State, SinkFlushError};
        let Some(queue) = &self.queue else {
            return Ok(());
        };
        // No hope of progress: don't wait (the forwarding thread may be stuck in a full
        // client queue that nobody drains).
        let mut grace = Duration::ZERO;
        let connected = match self.grpc.status() {
            State::Connected => true,
            State::Connecting { started }
                if self.viewer_seen_at_start && started.elapsed() < GRPC_CONNECT_GRACE =>
            {
                grace = GRPC_CONNECT_GRACE - started.elapsed();
                false
            }
            State::Connecting { .. } => {
                return Err(SinkFlushError::failed(format!(
                    "no Rerun viewer connected at {}",
                    self.url
                )));
            }
            State::Disconnected(_) => {
                return Err(SinkFlushError::failed(format!(
                    "the Rerun viewer at {} disconnected",
                    self.url
                )));
            }
        };
        let (reply_tx, reply_rx) = crossbeam_channel::bounded(1);
        let cmd = GrpcCmd::Flush(timeout, reply_tx);
        let queued = if connected {
            queue.send_timeout(cmd, timeout).is_ok()
        } else {
            queue.try_send(cmd).is_ok()
        };
        if !queued {
            return Err(SinkFlushError::Timeout);
        }
        let wait = if connected {
            timeout.saturating_add(Duration::from_millis(200))
        } else {
            grace
        };
        match reply_rx.recv_timeout(wait) {
            Ok(r) => r,
            Err(_) => Err(SinkFlushError::Timeout),
        }
    }

    fn default_batcher_config(&self) -> rerun::log::ChunkBatcherConfig {
        rerun::log::ChunkBatcherConfig::LOW_LATENCY
    }
}

impl Drop for NonBlockingGrpcSink {
    fn drop(&mut self) {
        drop(self.queue.take());
        // Let a connected viewer receive the rest; don't wait long for a missing one.
        let wait = if self.connected() {
            Duration::from_secs(60)
        } else {
            Duration::from_secs(1)
        };
        let _ = self.done.recv_timeout(wait);
        let dropped = self.dropped.load(Ordering::Relaxed);
        if dropped > 0 {
            eprintln!(
                "pantocat: {dropped} recording messages were dropped (no viewer at {})",
                self.url
            );
        }
    }
}

// ------------------------------------------------------------------------------------------
// Serving and spawning a viewer.

/// Hosts the gRPC server and the web viewer (both bound to 127.0.0.1). Returns the stream and
/// the web viewer's HTTP server (`rerun::web_viewer::WebViewerServer`, which `rerun` does not
/// re-export), to keep alive as long as the page should be served.
#[cfg(feature = "web")]
pub(super) fn serve(
    builder: RecordingStreamBuilder,
    web_port: u16,
    grpc_port: u16,
) -> Result<(RecordingStream, Box<dyn std::any::Any + Send>), RecordError> {
    let rec = builder
        .serve_grpc_opts(
            "127.0.0.1",
            grpc_port,
            rerun::ServerOptions {
                memory_limit: rerun::MemoryLimit::from_fraction_of_total(0.25),
                ..Default::default()
            },
        )
        .map_err(|e| err(&format!("cannot serve gRPC on port {grpc_port}"), e))?;
    let server = rerun::serve_web_viewer(rerun::web_viewer::WebViewerConfig {
        bind_ip: "127.0.0.1".to_owned(),
        // `WebViewerServerPort` is not re-exported by `rerun`; it parses from a string.
        web_port: web_port
            .to_string()
            .parse()
            .map_err(|e| err("invalid web port", e))?,
        connect_to: vec![format!("rerun+http://127.0.0.1:{grpc_port}/proxy")],
        open_browser: false,
        ..Default::default()
    })
    .map_err(|e| {
        err(
            &format!("cannot serve the web viewer on port {web_port}"),
            e,
        )
    })?;
    eprintln!(
        "pantocat: web viewer at http://127.0.0.1:{web_port}/?url=rerun%2Bhttp%3A%2F%2F127.0.0.1%3A{grpc_port}%2Fproxy"
    );
    Ok((rec, Box::new(server)))
}

const VIEWER_PORT: u16 = 9876;

fn find_on_path(name: &str) -> Option<PathBuf> {
    let path = std::env::var_os("PATH")?;
    std::env::split_paths(&path).find_map(|dir| {
        let candidate = dir.join(name);
        #[cfg(unix)]
        {
            use std::os::unix::fs::PermissionsExt as _;
            let meta = std::fs::metadata(&candidate).ok()?;
            (meta.is_file() && meta.permissions().mode() & 0o111 != 0).then_some(candidate)
        }
        #[cfg(not(unix))]
        {
            let exe = candidate.with_extension(std::env::consts::EXE_EXTENSION);
            exe.is_file().then_some(exe)
        }
    })
}

fn port_open(port: u16) -> bool {
    let addr = std::net::SocketAddr::from(([127, 0, 0, 1], port));
    std::net::TcpStream::connect_timeout(&addr, Duration::from_millis(300)).is_ok()
}

/// Starts `rerun` from PATH (or reuses a viewer already on the port) and waits until it
/// listens. The viewer's output goes to a log file, not to our stdout/stderr (a child holding
/// our pipe would make `pantocat ... | tail` hang until the viewer closes).
pub(super) fn spawn_viewer() -> Result<u16, RecordError> {
    let port = VIEWER_PORT;
    if port_open(port) {
        eprintln!("pantocat: streaming to the viewer already listening on port {port}");
        return Ok(port);
    }
    let exe = find_on_path("rerun").ok_or_else(|| {
        RecordError(
            "cannot spawn the Rerun viewer: no `rerun` executable on PATH. Install it with \
             `pip install rerun-sdk==0.36.3` (the viewer must match this build's Rerun 0.36.3), \
             or record to a file with --save FILE.rrd and open it later"
                .into(),
        )
    })?;
    let log_path = std::env::temp_dir().join("pantocat-rerun-viewer.log");
    let log = std::fs::File::create(&log_path)
        .map_err(|e| err(&format!("cannot create {}", log_path.display()), e))?;
    let log2 = log
        .try_clone()
        .map_err(|e| err("cannot duplicate the viewer log handle", e))?;
    let mut cmd = std::process::Command::new(&exe);
    cmd.arg(format!("--port={port}"))
        .arg("--memory-limit=75%")
        .arg("--server-memory-limit=1GiB")
        .arg("--expect-data-soon")
        .arg("--hide-welcome-screen")
        .stdin(std::process::Stdio::null())
        .stdout(log)
        .stderr(log2);
    #[cfg(unix)]
    {
        // Own process group: Ctrl-C on the simulation does not close the viewer.
        use std::os::unix::process::CommandExt as _;
        cmd.process_group(0);
    }
    let mut child = cmd
        .spawn()
        .map_err(|e| err(&format!("cannot start {}", exe.display()), e))?;
    let deadline = Instant::now() + Duration::from_secs(20);
    while Instant::now() < deadline {
        if port_open(port) {
            return Ok(port);
        }
        if let Ok(Some(status)) = child.try_wait() {
            // The pip `rerun` is a wrapper that may exit after starting the real viewer.
            if !status.success() {
                return Err(RecordError(format!(
                    "the Rerun viewer ({}) exited with {status}; see {}",
                    exe.display(),
                    log_path.display()
                )));
            }
        }
        std::thread::sleep(Duration::from_millis(100));
    }
    Err(RecordError(format!(
        "the Rerun viewer ({}) did not listen on port {port} within 20 s; see {}",
        exe.display(),
        log_path.display()
    )))
}
