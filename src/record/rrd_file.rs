//! A saved recording read whole and checked (an `.rrd` with its footer, or an `.rbl`
//! layout), and what pantocat reads back from it: its contact losses (the event log's exact
//! columns) and its own description ([`RecordingInfo`]). Used by `pantocat serve` and
//! `pantocat events`.

use std::io::BufRead as _;
use std::path::{Path, PathBuf};

use rerun::external::arrow::array::{Array, BooleanArray, Float64Array, StringArray, UInt32Array};
use rerun::external::re_log_encoding::DecoderApp;
use rerun::external::re_log_types::{LogMsg, StoreId, StoreKind};
use rerun::log::Chunk;

use super::info::{INFO_COMPONENT, INFO_PATH, RecordingInfo};
use crate::report::EventSummary;
use crate::{Error, Result};

/// The messages of a checked `.rrd` or `.rbl` file, in file order.
pub struct RrdFile {
    pub(super) path: PathBuf,
    pub(super) messages: Vec<LogMsg>,
}

const INCOMPLETE: &str = "incomplete: no RRD footer at the end (the file was cut short, or its writer was killed before closing it)";

/// Whether the file ends with an RRD stream footer (written when a recording is closed): the
/// 32 bytes `[footer start u64][footer length u64][crc u32]"RRF2""FOOT"[1 u32]`, pointing at
/// the footer message that ends just before them. A truncated file does not.
fn ends_with_stream_footer(path: &Path, len: u64) -> std::io::Result<bool> {
    use std::io::{Read as _, Seek as _};
    const N: u64 = 32;
    if len < N + 12 {
        return Ok(false);
    }
    let mut f = std::fs::File::open(path)?;
    f.seek(std::io::SeekFrom::Start(len - N))?;
    let mut t = [0u8; N as usize];
    f.read_exact(&mut t)?;
    let u64_at = |i: usize| u64::from_le_bytes(t[i..i + 8].try_into().expect("8 bytes"));
    let (start, footer_len) = (u64_at(0), u64_at(8));
    Ok(&t[20..24] == b"RRF2"
        && &t[24..28] == b"FOOT"
        && t[28..32] == 1u32.to_le_bytes()
        && start.checked_add(footer_len) == Some(len - N))
}

/// Largest file `serve` reads into memory (the decoded messages stay in memory while serving).
pub const MAX_FILE_BYTES: u64 = 4 << 30;

impl RrdFile {
    /// Reads and decodes the whole file. Errors are input errors (exit 2), prefixed with
    /// `field` (e.g. `--blueprint`) unless it is empty: not a
    /// regular file, unreadable, not an RRD stream, a decoding error, no closing footer (a
    /// truncated file, or one whose writer was killed), or no messages.
    pub fn load(path: &Path, field: &str) -> Result<RrdFile> {
        let bad = |message: String| Error::File {
            path: path.to_path_buf(),
            message: if field.is_empty() {
                message
            } else {
                format!("{field}: {message}")
            },
            input: true,
        };
        let meta = std::fs::metadata(path).map_err(|e| bad(format!("cannot read it: {e}")))?;
        if !meta.is_file() {
            return Err(bad("not a regular file".into()));
        }
        if meta.len() > MAX_FILE_BYTES {
            return Err(bad(format!(
                "{} bytes is more than the {} GiB this command serves",
                meta.len(),
                MAX_FILE_BYTES >> 30
            )));
        }
        let file = std::fs::File::open(path).map_err(|e| bad(format!("cannot open it: {e}")))?;
        let mut reader = std::io::BufReader::with_capacity(1 << 20, file);
        let looks_rrd = reader
            .fill_buf()
            .map(|b| b.len() >= 4 && &b[..4] == b"RRF2")
            .unwrap_or(false);
        if !looks_rrd {
            return Err(bad(
                "not a Rerun recording (an .rrd file starts with the bytes \"RRF2\"; write one with `pantocat run --save F.rrd`)".into(),
            ));
        }
        if !ends_with_stream_footer(path, meta.len())
            .map_err(|e| bad(format!("cannot read it: {e}")))?
        {
            return Err(bad(INCOMPLETE.into()));
        }
        let mut decoder = DecoderApp::decode_lazy(reader);
        let mut messages = Vec::new();
        for m in decoder.by_ref() {
            messages.push(m.map_err(|e| bad(format!("not a valid Rerun recording: {e}")))?);
        }
        // The footer read by the decoder, too (a cut inside the data decodes silently up to the
        // last whole message).
        let manifests = decoder
            .rrd_manifests()
            .map_err(|e| bad(format!("its footer cannot be read: {e}")))?;
        if manifests.is_empty() {
            return Err(bad(INCOMPLETE.into()));
        }
        if messages.is_empty() {
            return Err(bad("no messages".into()));
        }
        Ok(RrdFile {
            path: path.to_path_buf(),
            messages,
        })
    }

    pub(super) fn stores(&self, kind: StoreKind) -> Vec<&StoreId> {
        let mut ids: Vec<&StoreId> = Vec::new();
        for m in &self.messages {
            let id = m.store_id();
            if id.kind() == kind && !ids.contains(&id) {
                ids.push(id);
            }
        }
        ids
    }

    /// Number of messages in the file.
    pub fn len(&self) -> usize {
        self.messages.len()
    }

    /// Whether the file has no messages (never, once loaded).
    pub fn is_empty(&self) -> bool {
        self.messages.is_empty()
    }
}

/// One contact loss read back from a recording: its pantograph (from 0) and the event.
pub type LossRow = (usize, EventSummary);

impl RrdFile {
    fn bad(&self, message: String) -> Error {
        Error::File {
            path: self.path.clone(),
            message,
            input: true,
        }
    }

    /// The recording's chunks at `entity` (e.g. `/events/contact_loss`), in file order.
    fn chunks_at(&self, entity: &str) -> Result<Vec<Chunk>> {
        let mut out = Vec::new();
        for m in &self.messages {
            let LogMsg::ArrowMsg(store, msg) = m else {
                continue;
            };
            if store.kind() != StoreKind::Recording {
                continue;
            }
            let chunk = Chunk::from_arrow_msg(msg)
                .map_err(|e| self.bad(format!("a chunk cannot be decoded: {e}")))?;
            if chunk.entity_path().to_string() == entity {
                out.push(chunk);
            }
        }
        Ok(out)
    }

    /// The recording's description, as last logged (None in a recording without one, e.g.
    /// from `compare --save` or an older pantocat).
    pub fn info(&self) -> Result<Option<RecordingInfo>> {
        let mut last = None;
        for chunk in self.chunks_at(&format!("/{INFO_PATH}"))? {
            if let Some(rows) = column(&chunk, INFO_COMPONENT, str_at) {
                last = rows.into_iter().flatten().last().or(last);
            }
        }
        last.map(|t| {
            serde_json::from_str(&t)
                .map_err(|e| self.bad(format!("its description ({INFO_PATH}) cannot be read: {e}")))
        })
        .transpose()
    }

    /// Every contact loss in the recording's event log (`events/contact_loss`, one row per
    /// loss with its exact numbers), in the order they were logged.
    pub fn contact_losses(&self) -> Result<Vec<LossRow>> {
        let mut out = Vec::new();
        for chunk in self.chunks_at("/events/contact_loss")? {
            let missing = |name: &str| self.bad(format!("its event log has no column {name:?}"));
            let f = |name: &str| column(&chunk, name, f64_at).ok_or_else(|| missing(name));
            let u = |name: &str| column(&chunk, name, u32_at).ok_or_else(|| missing(name));
            let (start_s, end_s) = (f("start_s")?, f("end_s")?);
            let (start_m, end_m) = (f("start_m")?, f("end_m")?);
            let (offset, gap) = (f("dropper_offset_m")?, f("max_gap_mm")?);
            let (pantograph, span, dropper) = (u("pantograph")?, u("span")?, u("dropper")?);
            let overlap = column(&chunk, "overlap", u32_at);
            let in_window =
                column(&chunk, "in_window", bool_at).ok_or_else(|| missing("in_window"))?;
            for row in 0..chunk.num_rows() {
                let (Some(s), Some(e)) = (start_s[row], end_s[row]) else {
                    continue;
                };
                out.push((
                    pantograph[row].unwrap_or(1).saturating_sub(1) as usize,
                    EventSummary {
                        start_s: s,
                        end_s: e,
                        start_m: start_m[row].unwrap_or(f64::NAN),
                        end_m: end_m[row].unwrap_or(f64::NAN),
                        duration_s: e - s,
                        in_window: in_window[row].unwrap_or(false),
                        span: span[row].unwrap_or(0) as usize,
                        dropper: dropper[row].unwrap_or(0) as usize,
                        dropper_offset_m: offset[row].unwrap_or(0.0),
                        max_gap_mm: gap[row].unwrap_or(0.0),
                        // a column of lines of several sections only (from 1)
                        overlap: overlap.as_ref().and_then(|o| o[row]).map(|k| k as usize),
                    },
                ));
            }
        }
        Ok(out)
    }
}

/// One component of a chunk, row by row: the first value of each row (None where a row has
/// none), read by `first` from the row's array; None if the chunk has no such component.
fn column<T>(
    chunk: &Chunk,
    name: &str,
    first: impl Fn(&dyn Array) -> Option<T>,
) -> Option<Vec<Option<T>>> {
    let list = &chunk
        .components()
        .0
        .values()
        .find(|c| c.descriptor.component.as_str() == name)?
        .list_array;
    Some(
        (0..list.len())
            .map(|row| {
                if list.is_null(row) {
                    return None;
                }
                let values = list.value(row);
                (!values.is_empty() && !values.is_null(0))
                    .then(|| first(values.as_ref()))
                    .flatten()
            })
            .collect(),
    )
}

fn f64_at(a: &dyn Array) -> Option<f64> {
    Some(a.as_any().downcast_ref::<Float64Array>()?.value(0))
}

fn u32_at(a: &dyn Array) -> Option<u32> {
    Some(a.as_any().downcast_ref::<UInt32Array>()?.value(0))
}

fn bool_at(a: &dyn Array) -> Option<bool> {
    Some(a.as_any().downcast_ref::<BooleanArray>()?.value(0))
}

fn str_at(a: &dyn Array) -> Option<String> {
    Some(
        a.as_any()
            .downcast_ref::<StringArray>()?
            .value(0)
            .to_owned(),
    )
}
