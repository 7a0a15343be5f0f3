//! Input quoted in messages: every message of the library and the command line that shows
//! something the user gave (an argument, a cell of a file, a header name) shows it through
//! [`echo`], and every number through [`num`], so that no input can make a message long,
//! break a terminal or hide itself:
//! - at most [`ECHO_CHARS`] characters are shown, then `…` and how many were left out;
//! - control characters (NUL, ESC, newlines) and the invisible characters that reorder or hide
//!   text (bidirectional overrides, zero-width marks) are shown escaped (`\0`, `\u{1b}`), never
//!   sent raw to the terminal.
//!
//! A message never quotes more of a file than the short excerpt of the offending cell: a
//! header that is not a list of column names is described ([`names`]), not printed.

/// Most characters of an input shown in a message.
pub const ECHO_CHARS: usize = 60;

/// Most header names listed in a message.
const MAX_NAMES: usize = 12;

/// Whether `c` is shown escaped: a control character, or one that reorders or hides text.
fn hidden(c: char) -> bool {
    c.is_control()
        || matches!(c,
            '\u{200b}'..='\u{200f}' | '\u{202a}'..='\u{202e}' | '\u{2060}'..='\u{2069}' | '\u{feff}')
}

fn push_escaped(out: &mut String, c: char) {
    match c {
        '\0' => out.push_str("\\0"),
        '\n' => out.push_str("\\n"),
        '\r' => out.push_str("\\r"),
        '\t' => out.push_str("\\t"),
        c if hidden(c) => out.push_str(&format!("\\u{{{:x}}}", c as u32)),
        c => out.push(c),
    }
}

/// `s` as a message shows it: cut to [`ECHO_CHARS`] characters (with `…` and the count of
/// characters left out), control and invisible characters escaped.
pub fn echo(s: &str) -> String {
    let mut out = String::with_capacity(s.len().min(4 * ECHO_CHARS));
    let mut shown = 0;
    let mut chars = s.chars();
    for c in chars.by_ref() {
        push_escaped(&mut out, c);
        shown += 1;
        if shown == ECHO_CHARS {
            break;
        }
    }
    let rest = chars.count();
    if rest > 0 {
        out.push_str(&format!("… ({rest} more characters)"));
    }
    out
}

/// Whether a header cell looks like a column name (letters, digits, blanks and the marks
/// units are written with), so that a message may list it. A "header" that is the first line
/// of some other file (a password file, a process environment) is not a list of names, and
/// its content is not repeated.
fn is_name(s: &str) -> bool {
    !s.is_empty()
        && s.chars().count() <= 40
        && s.chars().all(|c| {
            c.is_alphanumeric()
                || matches!(
                    c,
                    ' ' | '_' | '-' | '.' | '(' | ')' | '[' | ']' | '/' | '%' | '°' | '²' | '³'
                )
        })
}

/// The names of a header as a message lists them: each in backquotes (at most
/// `MAX_NAMES`, then how many more), or, when a cell is no column name, only how many cells
/// the line has.
pub fn names(header: &[String]) -> String {
    if !header.iter().all(|h| is_name(h)) {
        return if header.len() == 1 {
            "1 cell that is not a column name (is this a table with a header line?)".to_string()
        } else {
            format!(
                "{} cells that are not all column names (is this a table with a header line?)",
                header.len()
            )
        };
    }
    let mut list: Vec<String> = header
        .iter()
        .take(MAX_NAMES)
        .map(|h| format!("`{h}`"))
        .collect();
    if header.len() > MAX_NAMES {
        list.push(format!("and {} more", header.len() - MAX_NAMES));
    }
    list.join(", ")
}

/// A number for a message, a table or a case file: as given (shortest round-trip) when
/// moderate, in scientific notation at or above 1e6 and below 1e-3 (`1e308`, not 309 digits;
/// `1.5e-4` for a cross-section in m², as a case file writes it). The one number formatter of
/// the crate (`case::fmt_num` is this function).
pub fn num(v: f64) -> String {
    if v == 0.0 || !v.is_finite() || (1e-3..1e6).contains(&v.abs()) {
        format!("{v}")
    } else {
        format!("{v:e}")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cuts_and_counts_what_it_leaves_out() {
        assert_eq!(echo("abc"), "abc");
        let long = "x".repeat(50_000_000);
        let e = echo(&long);
        assert!(e.starts_with(&"x".repeat(ECHO_CHARS)), "{e}");
        assert!(e.ends_with(&format!("({} more characters)", 50_000_000 - ECHO_CHARS)));
        assert!(e.len() < 120);
        // characters, not bytes: a cut never splits one
        let greek = "σ".repeat(100);
        assert_eq!(
            echo(&greek).chars().filter(|&c| c == 'σ').count(),
            ECHO_CHARS
        );
    }

    #[test]
    fn escapes_what_a_terminal_would_act_on() {
        assert_eq!(echo("a\0b"), "a\\0b");
        assert_eq!(echo("\u{1b}[2J"), "\\u{1b}[2J");
        assert_eq!(echo("l1\nl2\r\t"), "l1\\nl2\\r\\t");
        assert_eq!(echo("abc\u{202e}fed"), "abc\\u{202e}fed");
        assert_eq!(echo("a\u{200b}b"), "a\\u{200b}b");
        assert!(!echo(&"\0".repeat(1000)).contains('\0'));
    }

    #[test]
    fn lists_names_but_not_other_files() {
        let h = |v: &[&str]| v.iter().map(|s| s.to_string()).collect::<Vec<_>>();
        assert_eq!(names(&h(&["x_m", "F (N)"])), "`x_m`, `F (N)`");
        let passwd = names(&h(&["root:x:0:0:root:/root:/bin/bash"]));
        assert!(!passwd.contains("root"), "{passwd}");
        let environ = names(&h(&["PATH=/usr/bin\0HOME=/root\0SECRET=1"]));
        assert!(!environ.contains("SECRET"), "{environ}");
        let many: Vec<String> = (0..100).map(|i| format!("c{i}")).collect();
        let m = names(&many);
        assert!(m.contains("`c11`") && !m.contains("`c12`") && m.ends_with("and 88 more"));
    }

    #[test]
    fn numbers_stay_short() {
        assert_eq!(num(1e308), "1e308");
        // the threshold below: scientific under 1e-3 (a case file's 150e-6 m² reads 1.5e-4)
        assert_eq!(num(1.5e-4), "1.5e-4");
        assert_eq!(num(-9.99e-4), "-9.99e-4");
        assert_eq!(num(1e-3), "0.001");
        assert_eq!(num(999_999.5), "999999.5");
        assert_eq!(num(1e6), "1e6");
        assert_eq!(num(250.0), "250");
        assert_eq!(num(-1e-9), "-1e-9");
        assert_eq!(num(f64::NAN), "NaN");
    }
}
