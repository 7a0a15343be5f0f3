//! The Rerun recording of `pantocat run`: which sink the flags ask for, and how the recording
//! ends (finished, or failed with the run's message). Feature `record` only.

use super::args::RecordArgs;
use super::signals;
use pantocat::Result;
use pantocat::case;
use pantocat::dynamics::simulation::Model;
use pantocat::record::{About, RecordOptions, Recorder, Sink};
use std::path::Path;

/// Ports of `run --serve`: the web viewer (HTTP) and the gRPC data server.
#[cfg(feature = "web")]
const WEB_PORT: u16 = 9090;
#[cfg(feature = "web")]
const GRPC_PORT: u16 = 9876;

/// Opens the sinks the flags ask for: a live one (`--spawn`, `--connect`, `--serve`; with
/// `--best-effort` it may fail without failing the run), a file (`save`: the checked `.rrd`
/// path, the target of a symbolic link, None for `--no-save`), or both at once. The file's
/// temporary name is registered with [`signals::remove_on_quit`], so a second Ctrl-C leaves
/// no `.partial`.
pub fn open(
    args: &RecordArgs,
    save: Option<&Path>,
    model: &Model,
    source: &str,
    demo: bool,
) -> Result<Option<Recorder>> {
    let live = if args.spawn {
        Some(Sink::Spawn)
    } else if let Some(url) = &args.connect {
        Some(Sink::Connect(url.clone()))
    } else if args.serve {
        #[cfg(feature = "web")]
        {
            Some(Sink::Serve {
                web_port: WEB_PORT,
                grpc_port: GRPC_PORT,
            })
        }
        #[cfg(not(feature = "web"))]
        {
            return Err(pantocat::Error::input(
                "--serve",
                "needs the web viewer: this binary was built without the `web` feature (it is in the default features: `cargo build --release`)",
            ));
        }
    } else {
        None
    };
    let live = live.map(|l| {
        if args.best_effort {
            Sink::BestEffort(Box::new(l))
        } else {
            l
        }
    });
    let sink = match (live, save) {
        (Some(l), Some(p)) => Sink::Tee(Box::new(l), p.to_path_buf()),
        (Some(l), None) => l,
        (None, Some(p)) => Sink::Save(p.to_path_buf()),
        (None, None) => return Ok(None),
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
        demo,
        about: About {
            case: model.case.name.clone(),
            description: model.case.description.clone(),
            speed_kmh: model.case.run.speed_kmh,
            static_force_n: model
                .case
                .pantographs
                .first()
                .map_or(0.0, |p| p.static_force_n),
        },
    };
    let rec = Recorder::start(model.geometry(), options)?;
    if let Some(t) = rec.temporary_file() {
        signals::remove_on_quit(&t);
    }
    Ok(Some(rec))
}

/// Ends the recording: `failure` is the run's message if it stopped early. With `--serve`
/// after a complete run, keeps the servers up until Ctrl-C first.
pub fn end(rec: Recorder, failure: Option<&str>, serve: bool) -> Result<()> {
    if serve && failure.is_none() {
        signals::on_first_signal(
            "stopping the server; the recording and the outputs are being finished (signal again to quit at once)",
        );
        #[cfg(feature = "web")]
        eprintln!(
            "pantocat: the run is done; still serving it: open {} in a browser; Ctrl-C to stop",
            pantocat::record::viewer_url("127.0.0.1", WEB_PORT, GRPC_PORT)
        );
        while !signals::stopped() {
            std::thread::sleep(std::time::Duration::from_millis(100));
        }
    }
    let temporary = rec.temporary_file();
    let stats = match failure {
        Some(msg) => rec.fail(msg),
        None => rec.finish(),
    };
    if let Some(t) = temporary {
        signals::forget_temporary(&t);
    }
    let stats = stats?;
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
