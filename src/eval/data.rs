//! Trajectory files for evaluation: CSV with a header (`t,x,y,z`, extra columns ignored), the
//! seed's Gazebo `.txt` files (time in ms, trailing comma; read with [`TimeUnit::Ms`]),
//! multi-track CSV (`t,id,x,y,z`: split into one [`Track`] per id), and the thesis' projectile
//! formula.
//!
//! Columns: when the header names an `id` column the file is multi-track and the time column is
//! the one named `t`/`time`/`times`/`timestamp` (else the first) and the positions the ones named
//! `x`,`y`,`z` (else the three after `id`); otherwise time is column 0 and x, y, z are columns 1–3.
//! Blank lines are skipped. A row whose needed fields are missing or not numbers is an error
//! naming the file and line. Rows that parse but carry NaN/Inf, or whose time does not increase
//! within their track, are dropped and counted (as the thesis reference does), never used.
//!
//! (`crate::bag::csv` reads single-track files for `convert`; eval has its own reader because it
//! needs the `id` column and must drop NaN rows as the seed's scoring does, where `bag::csv`
//! rejects the file.)

use super::EvalError;
use crate::engine::Sample;
use crate::lines::{clip, LineError, MAX_ECHO_BYTES};
use std::io::BufRead;
use std::path::Path;

/// Longest line of a trajectory file, bytes: the file is read line by line and a longer line is
/// refused before it is held whole.
pub const MAX_LINE_BYTES: usize = 64 * 1024;
/// Longest track id of a multi-track file, bytes.
pub const MAX_ID_BYTES: usize = 256;

/// Unit of the time column.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum, serde::Serialize)]
pub enum TimeUnit {
    /// Seconds.
    S,
    /// Milliseconds (the seed's Gazebo files).
    Ms,
}

impl TimeUnit {
    /// Units per second (a divisor: `ms / 1e3` is the correctly rounded time in s).
    pub fn per_second(self) -> f64 {
        match self {
            TimeUnit::S => 1.0,
            TimeUnit::Ms => 1e3,
        }
    }
}

/// One obstacle's trajectory: cleaned samples (t in s, strictly increasing; p in m).
#[derive(Clone, Debug, PartialEq)]
pub struct Track {
    /// Name: the file's name, with `#id` for a track of a multi-track file.
    pub name: String,
    /// Clean samples, strictly increasing time.
    pub samples: Vec<Sample>,
    /// Rows dropped for non-finite values or non-increasing time.
    pub dropped: usize,
}

impl Track {
    /// Duration, s (0 for fewer than two samples).
    pub fn duration(&self) -> f64 {
        match (self.samples.first(), self.samples.last()) {
            (Some(a), Some(b)) => b.t - a.t,
            _ => 0.0,
        }
    }
}

/// The thesis' projectile (`src/generate_projectile_data.py`): dt = 0.05 s, t in [0, 15.5),
/// start (30, 40, 60) m, v0 = 40 m/s at 30°, g = 9.81 m/s² on y and z.
pub fn projectile() -> Track {
    let (dt, v0, th, g) = (0.05_f64, 40.0_f64, 30.0_f64.to_radians(), 9.81);
    let n = (15.5 / dt).ceil() as usize; // numpy.arange(0, 15.5, 0.05) has 310 points
    let samples = (0..n)
        .map(|i| {
            let t = i as f64 * dt;
            Sample::new(
                t,
                [
                    30.0 + v0 * th.cos() * t,
                    40.0 + v0 * th.sin() * t - 0.5 * g * t * t,
                    60.0 + v0 * th.cos() * t - 0.5 * g * t * t,
                ],
            )
        })
        .collect();
    Track {
        name: "projectile".into(),
        samples,
        dropped: 0,
    }
}

/// Loads `spec`: the word `projectile`, or a file path.
pub fn load(spec: &str, unit: TimeUnit) -> Result<Vec<Track>, EvalError> {
    if spec == "projectile" {
        return Ok(vec![projectile()]);
    }
    let path = Path::new(spec);
    let io = |e| EvalError::Io {
        path: spec.to_string(),
        source: e,
    };
    let file = std::fs::File::open(path).map_err(io)?;
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| spec.to_string());
    read_from(std::io::BufReader::new(file), spec, &name, unit)
}

/// Reads a trajectory file's bytes from `r`, line by line ([`MAX_LINE_BYTES`] at most each);
/// `path` is used in errors, `name` names the tracks.
pub fn read_from(
    r: impl BufRead,
    path: &str,
    name: &str,
    unit: TimeUnit,
) -> Result<Vec<Track>, EvalError> {
    parse_lines(read_lines(r, path), path, name, unit)
}

/// The lines of `r` without their line ends, each at most [`MAX_LINE_BYTES`] and UTF-8 (else an
/// error naming `path` and the line).
fn read_lines<'a>(
    r: impl BufRead + 'a,
    path: &'a str,
) -> impl Iterator<Item = Result<String, EvalError>> + 'a {
    crate::lines::bounded_lines(r, MAX_LINE_BYTES).map(move |l| {
        l.map(|(_, text)| text).map_err(|e| match e {
            LineError::Io(source) => EvalError::Io {
                path: path.to_string(),
                source,
            },
            LineError::TooLong { line, .. } => bad(path, line, format!("line {}", e.what())),
            LineError::NotUtf8 { line, .. } => bad(path, line, e.what()),
        })
    })
}

fn bad(path: &str, line: usize, msg: impl Into<String>) -> EvalError {
    EvalError::Parse {
        path: path.to_string(),
        line,
        msg: msg.into(),
    }
}

/// Parses the text of a trajectory file (`path` is used in errors, `name` names the tracks).
pub fn parse(text: &str, path: &str, name: &str, unit: TimeUnit) -> Result<Vec<Track>, EvalError> {
    parse_lines(text.lines().map(|l| Ok(l.to_string())), path, name, unit)
}

/// Parses the lines of a trajectory file (see [`parse`]).
fn parse_lines(
    lines: impl Iterator<Item = Result<String, EvalError>>,
    path: &str,
    name: &str,
    unit: TimeUnit,
) -> Result<Vec<Track>, EvalError> {
    let mut lines = lines
        .enumerate()
        .filter(|(_, l)| l.as_ref().map_or(true, |l| !l.trim().is_empty()));
    let Some((hline, header)) = lines.next() else {
        return Err(EvalError::Empty {
            path: path.to_string(),
        });
    };
    let cols = Columns::of_header(&header?, path, hline + 1)?;
    let mut tracks = Grouped::default();
    for (i, line) in lines {
        let (key, t, p) = cols.row(&line?, path, i + 1, unit)?;
        tracks.add(key, t, p);
    }
    tracks.finish(path, name, cols.id.is_some())
}

/// Where a file's columns are, from its header line.
struct Columns {
    /// The header's names (trimmed, unquoted, lower case), for messages.
    names: Vec<String>,
    /// Time column.
    t: usize,
    /// x, y, z columns.
    xyz: [usize; 3],
    /// Track id column (`id`, `track_id`, `ped_id` or `obstacle_id`), if any.
    id: Option<usize>,
    /// Fields a row needs.
    need: usize,
}

impl Columns {
    /// Reads the header at line `lineno`: with an id column, `t` / `x` / `y` / `z` by name (the
    /// three columns after the id without them); without, `t,x,y,z` first.
    fn of_header(header: &str, path: &str, lineno: usize) -> Result<Self, EvalError> {
        let names: Vec<String> = header
            .split(',')
            .map(|c| c.trim().trim_matches('"').to_ascii_lowercase())
            .collect();
        if names
            .iter()
            .all(|c| c.parse::<f64>().is_ok() || c.is_empty())
        {
            return Err(bad(
                path,
                lineno,
                "expected a header line (e.g. `t,x,y,z`), found numbers",
            ));
        }
        let find = |want: &[&str]| names.iter().position(|c| want.contains(&c.as_str()));
        let id = find(&["id", "track_id", "ped_id", "obstacle_id"]);
        let (t, xyz) = match id {
            Some(id) => {
                let t = find(&["t", "time", "times", "timestamp"]).unwrap_or(0);
                let xyz = match (find(&["x"]), find(&["y"]), find(&["z"])) {
                    (Some(x), Some(y), Some(z)) => [x, y, z],
                    _ => [id + 1, id + 2, id + 3],
                };
                (t, xyz)
            }
            None => (0, [1, 2, 3]),
        };
        let need = [t, xyz[0], xyz[1], xyz[2]]
            .into_iter()
            .chain(id)
            .max()
            .unwrap_or(0)
            + 1;
        if names.len() < need {
            return Err(bad(
                path,
                lineno,
                format!(
                    "header has {} columns, need at least {need} (t,x,y,z)",
                    names.len()
                ),
            ));
        }
        Ok(Self {
            names,
            t,
            xyz,
            id,
            need,
        })
    }

    /// One data row at line `lineno`: its track key (empty without an id column), time (s) and
    /// position (m).
    fn row(
        &self,
        line: &str,
        path: &str,
        lineno: usize,
        unit: TimeUnit,
    ) -> Result<(String, f64, [f64; 3]), EvalError> {
        let fields: Vec<&str> = line.split(',').map(|f| f.trim()).collect();
        if fields.len() < self.need {
            return Err(bad(
                path,
                lineno,
                format!("{} fields, need at least {}", fields.len(), self.need),
            ));
        }
        let num = |c: usize| -> Result<f64, EvalError> {
            fields[c].parse::<f64>().map_err(|_| {
                bad(
                    path,
                    lineno,
                    format!(
                        "column {} (`{}`): `{}` is not a number",
                        c + 1,
                        clip(&self.names[c], MAX_ECHO_BYTES),
                        clip(fields[c], MAX_ECHO_BYTES)
                    ),
                )
            })
        };
        let t = num(self.t)? / unit.per_second();
        let p = [num(self.xyz[0])?, num(self.xyz[1])?, num(self.xyz[2])?];
        let key = self.id.map(|c| fields[c].to_string()).unwrap_or_default();
        if key.len() > MAX_ID_BYTES {
            return Err(bad(
                path,
                lineno,
                format!("track id of {} bytes, at most {MAX_ID_BYTES}", key.len()),
            ));
        }
        Ok((key, t, p))
    }
}

/// Rows grouped by track key, in order of first appearance; `index` finds a key's entry in O(1).
#[derive(Default)]
struct Grouped {
    /// (key, kept rows, rows dropped: non-finite or not after the previous one).
    tracks: Vec<(String, Vec<Sample>, usize)>,
    index: std::collections::HashMap<String, usize>,
}

impl Grouped {
    /// Adds a row to its track, or counts it dropped.
    fn add(&mut self, key: String, t: f64, p: [f64; 3]) {
        let idx = match self.index.get(&key) {
            Some(&j) => j,
            None => {
                self.index.insert(key.clone(), self.tracks.len());
                self.tracks.push((key, Vec::new(), 0));
                self.tracks.len() - 1
            }
        };
        let (_, rows, dropped) = &mut self.tracks[idx];
        let ok = t.is_finite()
            && p.iter().all(|v| v.is_finite())
            && rows.last().map_or(true, |l: &Sample| t > l.t);
        if ok {
            rows.push(Sample::new(t, p));
        } else {
            *dropped += 1;
        }
    }

    /// The tracks, named `name` or `name#key` (`by_id`); an error when no row was kept.
    fn finish(self, path: &str, name: &str, by_id: bool) -> Result<Vec<Track>, EvalError> {
        if self.tracks.iter().all(|(_, r, _)| r.is_empty()) {
            return Err(EvalError::Empty {
                path: path.to_string(),
            });
        }
        Ok(self
            .tracks
            .into_iter()
            .map(|(k, samples, dropped)| Track {
                name: if by_id {
                    format!("{name}#{k}")
                } else {
                    name.to_string()
                },
                samples,
                dropped,
            })
            .collect())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gazebo_ms_trailing_comma_and_drops() {
        let txt = "t,x_0,x_1,x_2,\n1000,1,2,3,\n1020,1,2,4,\n1020,9,9,9,\n1010,9,9,9,\n1040,nan,0,0,\n\n1060,1,2,5,\n";
        let tr = parse(txt, "f.txt", "f.txt", TimeUnit::Ms).unwrap();
        assert_eq!(tr.len(), 1);
        assert_eq!(tr[0].samples.len(), 3);
        assert_eq!(tr[0].dropped, 3);
        assert!((tr[0].samples[1].t - 1.02).abs() < 1e-12);
    }

    #[test]
    fn multi_track_split() {
        let txt = "t,id,x,y,z\n0,1,0,0,0\n0,2,5,5,0\n0.4,1,1,0,0\n0.4,2,6,5,0\n0.8,1,2,0,0\n";
        let tr = parse(txt, "a.csv", "a.csv", TimeUnit::S).unwrap();
        assert_eq!(
            tr.iter()
                .map(|t| (t.name.as_str(), t.samples.len()))
                .collect::<Vec<_>>(),
            vec![("a.csv#1", 3), ("a.csv#2", 2)]
        );
    }

    #[test]
    fn errors_name_line() {
        let e = parse(
            "t,x,y,z\n0,1,2,3\n0.1,1,oops,3\n",
            "b.csv",
            "b.csv",
            TimeUnit::S,
        )
        .unwrap_err()
        .to_string();
        assert!(
            e.contains("b.csv") && e.contains("line 3") && e.contains("oops"),
            "{e}"
        );
        let e = parse("t,x,y,z\n0,1,2\n", "b.csv", "b.csv", TimeUnit::S)
            .unwrap_err()
            .to_string();
        assert!(e.contains("line 2"), "{e}");
        assert!(matches!(
            parse("\n\n", "c", "c", TimeUnit::S),
            Err(EvalError::Empty { .. })
        ));
    }

    #[test]
    fn long_lines_and_bad_bytes_name_the_line() {
        let mut text = b"t,x,y,z\n0,1,2,3\n".to_vec();
        text.extend(vec![b'1'; MAX_LINE_BYTES + 10]);
        text.extend(b"\n0.2,1,2,3\n");
        let e = parse_lines(
            read_lines(&text[..], "l.csv"),
            "l.csv",
            "l.csv",
            TimeUnit::S,
        )
        .unwrap_err()
        .to_string();
        assert!(
            e.contains("l.csv") && e.contains("line 3") && e.contains("longer"),
            "{e}"
        );
        let text = b"t,x,y,z\r\n0,1,2,3\r\n0.1,1,\xff,3\n";
        let e = parse_lines(
            read_lines(&text[..], "u.csv"),
            "u.csv",
            "u.csv",
            TimeUnit::S,
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains("line 3") && e.contains("UTF-8"), "{e}");
        let id = "i".repeat(MAX_ID_BYTES + 1);
        let e = parse(
            &format!("t,id,x,y,z\n0,{id},1,2,3\n"),
            "i.csv",
            "i",
            TimeUnit::S,
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains("line 2") && e.len() < 200, "{e}");
    }

    #[test]
    fn projectile_matches_numpy_arange() {
        let p = projectile();
        assert_eq!(p.samples.len(), 310);
        assert_eq!(p.samples[0].p, [30.0, 40.0, 60.0]);
    }
}
