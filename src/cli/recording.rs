//! The Rerun recording of `pantocat run`: which sink the flags ask for, and how the recording
//! ends (finished, or failed with the run's message). Feature `record` only.

use super::args::RecordArgs;
use super::signals;
use pantocat::case;
use pantocat::record::{RecordOptions, Recorder, Sink};
use pantocat::simulation::Model;
use pantocat::{Error, Result};
use std::path::Path;

/// Opens the sink the flags ask for; `save` is the checked `.rrd` path (the target of a
/// symbolic link), None for `--no-save` or a live sink.
pub fn open(
    args: &RecordArgs,
    save: Option<&Path>,
    model: &Model,
    source: &str,
) -> Result<Option<Recorder>> {
    let sink = if args.spawn {
        Sink::Spawn
    } else if let Some(url) = &args.connect {
        Sink::Connect(url.clone())
    } else if args.serve {
        #[cfg(feature = "web")]
        {
            Sink::Serve {
                web_port: 9090,
                grpc_port: 9876,
            }
        }
        #[cfg(not(feature = "web"))]
        {
            return Err(Error::input(
                "--serve",
                "needs the web viewer: build with `cargo build --release --features web`",
            ));
        }
    } else {
        match save {
            Some(p) => Sink::Save(p.to_path_buf()),
            None => return Ok(None),
        }
    };
    let case_markdown = format!(
        "# {}\n\n{}\n\nVertical deformation shown ×{} (exaggerated).\n\n```text\n{}```\n\n## Case file\n\n```toml\n{}\n```\n",
        model.case.name,
        model.case.description,
        args.exaggerate,
        case::describe(&model.case, source),
        source
    );
    let options = RecordOptions {
        sink,
        recording_name: format!("{} at {} km/h", model.case.name, model.case.run.speed_kmh),
        exaggerate: args.exaggerate,
        case_markdown,
    };
    Recorder::start(model.geometry(), options).map(Some)
}

/// Ends the recording: `failure` is the run's message if it stopped early. With `--serve`
/// after a complete run, keeps the servers up until Ctrl-C first.
pub fn end(rec: Recorder, failure: Option<&str>, serve: bool) -> Result<()> {
    if serve && failure.is_none() {
        eprintln!(
            "serving the web viewer at http://127.0.0.1:9090 (gRPC rerun+http://127.0.0.1:9876/proxy); Ctrl-C to stop"
        );
        while !signals::stopped() {
            std::thread::sleep(std::time::Duration::from_millis(100));
        }
    }
    let stats = match failure {
        Some(msg) => rec.fail(msg),
        None => rec.finish(),
    }?;
    if let Some(p) = stats.path {
        eprintln!(
            "recording: {} ({} frames, {} snapshots); open it with `rerun {}`",
            p.display(),
            stats.frames,
            stats.snapshots,
            p.display()
        );
    }
    Ok(())
}
