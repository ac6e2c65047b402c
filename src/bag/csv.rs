//! Trajectory CSV files: `t,x,y,z` and the seed data's variants.
//!
//! Reading accepts a header line (any first line that is not numeric, e.g. `t,x,y,z`,
//! `times,x,y,z`, `Time,X,Y,Z`, `t,x_0,x_1,x_2,`), then rows whose first column is the time and
//! the next three the position in m; a fourth position column missing means z = 0 (2-D data);
//! further columns (e.g. orientations) and a trailing comma are ignored; blank lines are
//! skipped. Times are seconds, or milliseconds with [`TimeUnit::Milliseconds`] (the Gazebo `.txt`
//! files). Rows are returned in file order, unsorted.
//!
//! Writing produces the header `t,x,y,z` and one row per sample, each number printed so that it
//! reads back bit-exactly.

use crate::engine::Sample;
use crate::lines::LineError;
use std::io::Write;
use std::path::{Path, PathBuf};

/// Unit of the time column.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum TimeUnit {
    /// Seconds.
    #[default]
    Seconds,
    /// Milliseconds (converted to seconds on reading).
    Milliseconds,
}

impl std::str::FromStr for TimeUnit {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "s" => Ok(TimeUnit::Seconds),
            "ms" => Ok(TimeUnit::Milliseconds),
            other => Err(format!("unknown time unit {other:?} (use s or ms)")),
        }
    }
}

/// What is wrong with a CSV file; every variant names the file, and the line where one applies
/// (1-based).
#[derive(Debug, thiserror::Error)]
pub enum CsvError {
    /// The file could not be read or written.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The OS error.
        source: std::io::Error,
    },
    /// A row has fewer than 3 columns (t, x, y).
    #[error("{}:{line}: expected at least 3 columns (t,x,y[,z]), found {found}", path.display())]
    TooFewColumns {
        /// The file.
        path: PathBuf,
        /// Line number.
        line: usize,
        /// Columns found.
        found: usize,
    },
    /// A field is not a number.
    #[error("{}:{line}: column {column}: {text} is not a number", path.display())]
    BadNumber {
        /// The file.
        path: PathBuf,
        /// Line number.
        line: usize,
        /// 1-based column.
        column: usize,
        /// The field, quoted, escaped and cut to 128 bytes ([`crate::lines::quoted`]).
        text: String,
    },
    /// A field is NaN or infinite.
    #[error("{}:{line}: column {column} is not finite", path.display())]
    NonFinite {
        /// The file.
        path: PathBuf,
        /// Line number.
        line: usize,
        /// 1-based column.
        column: usize,
    },
    /// A line too long or not UTF-8.
    #[error("{}:{line}: {what}", path.display())]
    Line {
        /// The file.
        path: PathBuf,
        /// Line number.
        line: usize,
        /// What is wrong.
        what: String,
    },
    /// No data rows.
    #[error("{}: no data rows", path.display())]
    Empty {
        /// The file.
        path: PathBuf,
    },
}

/// Longest line read, bytes: the file is read line by line and a longer line is refused before
/// it is held whole.
pub const MAX_LINE_BYTES: usize = 64 * 1024;

/// Reads a trajectory CSV file (see the module docs for the accepted layouts), line by line.
pub fn read_csv(path: impl AsRef<Path>, unit: TimeUnit) -> Result<Vec<Sample>, CsvError> {
    let path = path.as_ref();
    let file = std::fs::File::open(path).map_err(|source| CsvError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    read_csv_from(std::io::BufReader::new(file), path, unit)
}

/// Reads CSV text from `r` line by line (at most [`MAX_LINE_BYTES`] a line); `path` is only
/// used in errors.
pub fn read_csv_from(
    r: impl std::io::BufRead,
    path: &Path,
    unit: TimeUnit,
) -> Result<Vec<Sample>, CsvError> {
    let mut rows = Rows::new(path, unit);
    for l in crate::lines::bounded_lines(r, MAX_LINE_BYTES) {
        match l {
            Ok((line, text)) => rows.push(line, &text)?,
            Err(LineError::Io(source)) => {
                return Err(CsvError::Io {
                    path: path.to_path_buf(),
                    source,
                })
            }
            Err(e) => {
                return Err(CsvError::Line {
                    path: path.to_path_buf(),
                    line: e.line().unwrap_or(0),
                    what: e.what(),
                })
            }
        }
    }
    rows.finish()
}

/// Parses CSV text; `path` is only used in errors.
pub fn parse_csv(text: &str, path: &Path, unit: TimeUnit) -> Result<Vec<Sample>, CsvError> {
    let mut rows = Rows::new(path, unit);
    for (i, raw) in text.lines().enumerate() {
        rows.push(i + 1, raw)?;
    }
    rows.finish()
}

/// The rows parsed so far.
struct Rows<'a> {
    path: &'a Path,
    /// A divisor, not a factor: `ms / 1e3` is the correctly rounded time in s.
    divisor: f64,
    first_content: bool,
    out: Vec<Sample>,
}

impl<'a> Rows<'a> {
    fn new(path: &'a Path, unit: TimeUnit) -> Self {
        let divisor = match unit {
            TimeUnit::Seconds => 1.0,
            TimeUnit::Milliseconds => 1e3,
        };
        Self {
            path,
            divisor,
            first_content: true,
            out: Vec::new(),
        }
    }

    /// Parses line `line` (1-based) of text `raw`.
    fn push(&mut self, line: usize, raw: &str) -> Result<(), CsvError> {
        let path = self.path;
        let row = raw.trim().trim_start_matches('\u{feff}');
        if row.is_empty() {
            return Ok(());
        }
        let mut fields: Vec<&str> = row.split(',').map(str::trim).collect();
        if fields.last() == Some(&"") {
            fields.pop();
        }
        if self.first_content {
            self.first_content = false;
            if fields.first().is_some_and(|f| f.parse::<f64>().is_err()) {
                return Ok(()); // header line
            }
        }
        if fields.len() < 3 {
            return Err(CsvError::TooFewColumns {
                path: path.to_path_buf(),
                line,
                found: fields.len(),
            });
        }
        let mut v = [0.0f64; 4];
        for (c, slot) in v.iter_mut().enumerate().take(fields.len().min(4)) {
            let f = fields[c];
            let x: f64 = f.parse().map_err(|_| CsvError::BadNumber {
                path: path.to_path_buf(),
                line,
                column: c + 1,
                text: crate::lines::quoted(f),
            })?;
            if !x.is_finite() {
                return Err(CsvError::NonFinite {
                    path: path.to_path_buf(),
                    line,
                    column: c + 1,
                });
            }
            *slot = x;
        }
        self.out
            .push(Sample::new(v[0] / self.divisor, [v[1], v[2], v[3]]));
        Ok(())
    }

    fn finish(self) -> Result<Vec<Sample>, CsvError> {
        if self.out.is_empty() {
            return Err(CsvError::Empty {
                path: self.path.to_path_buf(),
            });
        }
        Ok(self.out)
    }
}

/// Writes samples as `t,x,y,z` (t in s, positions in m), numbers in shortest round-trip form.
pub fn write_csv(path: impl AsRef<Path>, samples: &[Sample]) -> Result<(), CsvError> {
    let path = path.as_ref();
    let io = |source| CsvError::Io {
        path: path.to_path_buf(),
        source,
    };
    let file = std::fs::File::create(path).map_err(io)?;
    let mut w = std::io::BufWriter::new(file);
    writeln!(w, "t,x,y,z").map_err(io)?;
    for s in samples {
        writeln!(w, "{},{},{},{}", s.t, s.p[0], s.p[1], s.p[2]).map_err(io)?;
    }
    w.flush().map_err(io)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn p(text: &str, unit: TimeUnit) -> Result<Vec<Sample>, CsvError> {
        parse_csv(text, Path::new("x.csv"), unit)
    }

    #[test]
    fn seed_layouts() {
        let g = p(
            "t,x_0,x_1,x_2,\n7808,-0.02,-0.01,-0.19,\n7836,1,2,3,\n",
            TimeUnit::Milliseconds,
        )
        .unwrap();
        assert_eq!(
            g,
            vec![
                Sample::new(7.808, [-0.02, -0.01, -0.19]),
                Sample::new(7.836, [1.0, 2.0, 3.0])
            ]
        );
        let d = p(
            "time,position_x,position_y,position_z,orientation_x\n0.5,1,2,3,0.1\n",
            TimeUnit::Seconds,
        )
        .unwrap();
        assert_eq!(d, vec![Sample::new(0.5, [1.0, 2.0, 3.0])]);
        let flat = p("Time,X,Y\n\n0.1,1,2\n", TimeUnit::Seconds).unwrap();
        assert_eq!(flat, vec![Sample::new(0.1, [1.0, 2.0, 0.0])]);
        let nohdr = p("0,1,2,3\n", TimeUnit::Seconds).unwrap();
        assert_eq!(nohdr.len(), 1);
    }

    #[test]
    fn errors_name_file_and_line() {
        let e = p("t,x,y,z\n0,1,2,3\n1,a,2,3\n", TimeUnit::Seconds).unwrap_err();
        assert_eq!(e.to_string(), "x.csv:3: column 2: \"a\" is not a number");
        let e = p("t,x,y,z\n0,1\n", TimeUnit::Seconds).unwrap_err();
        assert!(
            matches!(
                e,
                CsvError::TooFewColumns {
                    line: 2,
                    found: 2,
                    ..
                }
            ),
            "{e}"
        );
        let e = p("t,x,y,z\n0,1,nan,3\n", TimeUnit::Seconds).unwrap_err();
        assert!(
            matches!(
                e,
                CsvError::NonFinite {
                    line: 2,
                    column: 3,
                    ..
                }
            ),
            "{e}"
        );
        assert!(matches!(
            p("t,x,y,z\n", TimeUnit::Seconds),
            Err(CsvError::Empty { .. })
        ));
    }

    #[test]
    fn lines_are_bounded_and_streamed() {
        let path = Path::new("x.csv");
        // An endless line is refused after reading a bounded prefix of it.
        let endless = std::io::Read::chain(
            &b"t,x,y,z\n0,"[..],
            std::io::BufReader::new(std::io::repeat(b'1')),
        );
        let e =
            read_csv_from(std::io::BufReader::new(endless), path, TimeUnit::Seconds).unwrap_err();
        assert_eq!(
            e.to_string(),
            format!("x.csv:2: longer than {MAX_LINE_BYTES} bytes")
        );
        let e = read_csv_from(&b"t,x,y,z\n0,1,\xfe,3\n"[..], path, TimeUnit::Seconds).unwrap_err();
        assert_eq!(
            e.to_string(),
            "x.csv:2: not UTF-8 text (invalid byte at column 5)"
        );
        let text = "t,x,y,z\n0,1,2,3\n\n0.5,4,5\n";
        assert_eq!(
            read_csv_from(text.as_bytes(), path, TimeUnit::Seconds).unwrap(),
            p(text, TimeUnit::Seconds).unwrap()
        );
    }

    #[test]
    fn write_then_read_is_exact() {
        let dir = tempfile::tempdir().unwrap();
        let f = dir.path().join("a.csv");
        let s = vec![
            Sample::new(0.1, [1.0 / 3.0, -2e-300, 5.0]),
            Sample::new(1e9 + 0.123456789, [0.0, 0.0, 0.0]),
        ];
        write_csv(&f, &s).unwrap();
        assert!(std::fs::read_to_string(&f)
            .unwrap()
            .starts_with("t,x,y,z\n"));
        assert_eq!(read_csv(&f, TimeUnit::Seconds).unwrap(), s);
    }
}
