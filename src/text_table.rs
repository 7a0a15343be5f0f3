//! Text tables as people write them (a measured record, a surveyed profile): a header line
//! and rows, CSV with `,` `;` or tab (guessed from the header; quoted cells through the `csv`
//! crate) or columns separated by blanks; `#` starts a comment line, blank lines are skipped;
//! every row keeps its line number for messages.

/// Rows of a table: (line number, cells), the header first.
pub type Rows = Vec<(u64, Vec<String>)>;

/// The separator of a record, guessed from its header line: `,` `;` or tab for CSV, else
/// runs of blanks.
pub fn separator(header: &str) -> Option<u8> {
    [b',', b';', b'\t']
        .into_iter()
        .find(|&c| header.as_bytes().contains(&c))
}

/// The rows of a record as (line number, cells); `#` starts a comment line, blank lines are
/// skipped. CSV goes through the `csv` crate (quoted cells), whitespace text is split.
pub fn rows(text: &str) -> Result<Option<Rows>, String> {
    let Some(first) = text
        .lines()
        .map(str::trim)
        .find(|l| !l.is_empty() && !l.starts_with('#'))
    else {
        return Ok(None);
    };
    match separator(first) {
        Some(sep) => {
            let mut r = csv::ReaderBuilder::new()
                .delimiter(sep)
                .has_headers(false)
                .flexible(true)
                .comment(Some(b'#'))
                .trim(csv::Trim::All)
                .from_reader(text.as_bytes());
            let mut out = Vec::new();
            for rec in r.records() {
                let rec = rec.map_err(|e| {
                    let line = e.position().map(|p| p.line()).unwrap_or(0);
                    format!("line {line}: not readable as CSV: {e}")
                })?;
                let line = rec.position().map(|p| p.line()).unwrap_or(0);
                if rec.iter().all(str::is_empty) {
                    continue;
                }
                out.push((line, rec.iter().map(str::to_string).collect()));
            }
            Ok(Some(out))
        }
        None => Ok(Some(
            text.lines()
                .enumerate()
                .filter(|(_, l)| !l.trim().is_empty() && !l.trim_start().starts_with('#'))
                .map(|(i, l)| {
                    (
                        i as u64 + 1,
                        l.split_whitespace().map(str::to_string).collect(),
                    )
                })
                .collect(),
        )),
    }
}
