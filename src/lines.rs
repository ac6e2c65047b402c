//! Bounded text: files read line by line with a bound on the length of a line (a longer line is
//! refused after reading at most `max + 2` of its bytes, so no line is ever held whole when it is
//! unbounded; used by the trajectory CSV readers, `eval`'s and `convert`'s), and input echoed in
//! messages cut to a bound ([`clip`]).

use std::io::BufRead;

/// Longest piece of input (a name, a field) echoed in an error, warning or note, bytes.
pub const MAX_ECHO_BYTES: usize = 128;

/// `s` cut to at most `max` bytes at a character boundary, marked `…` when cut.
pub fn clip(s: &str, max: usize) -> String {
    match s
        .char_indices()
        .map(|(i, _)| i)
        .take_while(|&i| i <= max)
        .last()
    {
        _ if s.len() <= max => s.to_string(),
        Some(cut) => format!("{}…", &s[..cut]),
        None => "…".to_string(),
    }
}

/// `s` quoted and escaped as Rust's `{:?}` writes it (control characters become `\u{…}`), then
/// cut to [`MAX_ECHO_BYTES`]: safe to print, and short.
pub fn quoted(s: &str) -> String {
    // Escape at most the bytes that can survive the cut (an escape is at most 10 bytes).
    let head = clip(s, MAX_ECHO_BYTES);
    clip(&format!("{head:?}"), MAX_ECHO_BYTES)
}

/// Why a line could not be read.
#[derive(Debug, thiserror::Error)]
pub enum LineError {
    /// The reader failed.
    #[error("{0}")]
    Io(#[from] std::io::Error),
    /// A line longer than the limit (1-based line number).
    #[error("line {line}: longer than {max} bytes")]
    TooLong {
        /// Line number.
        line: usize,
        /// The limit, bytes.
        max: usize,
    },
    /// A line that is not UTF-8 (1-based line and byte column of the first bad byte).
    #[error("line {line}: not UTF-8 text (invalid byte at column {column})")]
    NotUtf8 {
        /// Line number.
        line: usize,
        /// 1-based byte column.
        column: usize,
    },
}

impl LineError {
    /// What is wrong, without the line number (for messages that give it their own way).
    pub fn what(&self) -> String {
        match self {
            LineError::Io(e) => e.to_string(),
            LineError::TooLong { max, .. } => format!("longer than {max} bytes"),
            LineError::NotUtf8 { column, .. } => {
                format!("not UTF-8 text (invalid byte at column {column})")
            }
        }
    }

    /// The 1-based line the error is on (`None` for I/O errors).
    pub fn line(&self) -> Option<usize> {
        match self {
            LineError::Io(_) => None,
            LineError::TooLong { line, .. } | LineError::NotUtf8 { line, .. } => Some(*line),
        }
    }
}

/// The lines of `r` as `(1-based line number, text)`, without their line ends (`\n`, `\r\n`),
/// each at most `max` bytes and UTF-8. The iterator ends after the first error.
pub fn bounded_lines<'a>(
    r: impl BufRead + 'a,
    max: usize,
) -> impl Iterator<Item = Result<(usize, String), LineError>> + 'a {
    let mut r = r.take(0);
    let mut line = 0usize;
    let mut done = false;
    std::iter::from_fn(move || {
        if done {
            return None;
        }
        line += 1;
        let mut buf = Vec::new();
        r.set_limit(max as u64 + 2);
        let n = match r.read_until(b'\n', &mut buf) {
            Ok(n) => n,
            Err(e) => {
                done = true;
                return Some(Err(LineError::Io(e)));
            }
        };
        if n == 0 {
            return None;
        }
        while buf.last().is_some_and(|&b| b == b'\n' || b == b'\r') {
            buf.pop();
        }
        if buf.len() > max {
            done = true;
            return Some(Err(LineError::TooLong { line, max }));
        }
        match String::from_utf8(buf) {
            Ok(s) => Some(Ok((line, s))),
            Err(e) => {
                done = true;
                Some(Err(LineError::NotUtf8 {
                    line,
                    column: e.utf8_error().valid_up_to() + 1,
                }))
            }
        }
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn all(text: &[u8], max: usize) -> Vec<Result<(usize, String), String>> {
        bounded_lines(text, max)
            .map(|r| r.map_err(|e| e.to_string()))
            .collect()
    }

    #[test]
    fn splits_and_bounds_lines() {
        assert_eq!(
            all(b"a\r\nbc\n\nd", 4),
            vec![
                Ok((1, "a".into())),
                Ok((2, "bc".into())),
                Ok((3, String::new())),
                Ok((4, "d".into()))
            ]
        );
        assert_eq!(
            all(b"abcd\nabcde\nx\n", 4),
            vec![
                Ok((1, "abcd".into())),
                Err("line 2: longer than 4 bytes".into())
            ]
        );
        // A line of exactly `max` bytes with a CRLF end is accepted.
        assert_eq!(all(b"abcd\r\n", 4), vec![Ok((1, "abcd".into()))]);
        assert_eq!(
            all(b"ok\n\xffx\n", 4),
            vec![
                Ok((1, "ok".into())),
                Err("line 2: not UTF-8 text (invalid byte at column 1)".into())
            ]
        );
    }

    #[test]
    fn clip_cuts_at_a_character_boundary() {
        assert_eq!(clip("abc", 3), "abc");
        assert_eq!(clip("abcd", 3), "abc…");
        assert_eq!(clip("aéb", 2), "a…");
        assert_eq!(clip("", 0), "");
        assert_eq!(clip("é", 0), "…");
        assert_eq!(quoted("a\u{7f}"), "\"a\\u{7f}\"");
        let q = quoted(&"\u{7f}".repeat(1000));
        assert!(
            q.len() <= MAX_ECHO_BYTES + "…".len() && q.starts_with("\"\\u{7f}"),
            "{q}"
        );
    }

    #[test]
    fn an_unbounded_line_is_not_read_whole() {
        // An endless line: the reader stops after max + 2 bytes.
        let endless = std::io::BufReader::new(std::io::repeat(b'1'));
        let mut it = bounded_lines(endless, 1000);
        assert!(matches!(
            it.next(),
            Some(Err(LineError::TooLong { line: 1, .. }))
        ));
        assert!(it.next().is_none());
    }
}
