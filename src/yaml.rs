//! YAML documents typed as ROS 2's parameter parser (`rcl_yaml_param_parser`) types them.
//!
//! rcl reads parameter files and `-p NAME:=VALUE` values with libyaml and decides each
//! scalar's type itself, in this order:
//! - a quoted scalar (`'…'`, `"…"`) or one tagged `!!str` is a string;
//! - `Y y yes Yes YES true True TRUE on On ON` are `true`, `N n no No NO false False FALSE off
//!   Off OFF` are `false`;
//! - an integer as C's `strtoll(…, 0)` reads it (`0x1A` is hexadecimal, `010` octal);
//! - a floating-point number as `strtod` reads it, plus `.inf`, `.nan` and their variants;
//! - anything else is a string: `~` and `null` are the strings `"~"` and `"null"`.
//!
//! An empty plain scalar (`key:` with nothing after it) is [`Value::Null`]; rcl refuses it
//! ("No value"), and so do the parameter conversions built on this module. Aliases are refused
//! as rcl refuses them. Inputs are bounded before any deep work: [`read_file`] refuses a file
//! larger than its byte limit without reading past it, and the event loop stops at the first
//! collection nested deeper than [`MAX_DEPTH`].

use saphyr_parser::{Event, Parser, ScalarStyle, ScanError, Tag};
use std::io::Read;
use std::path::Path;
use thiserror::Error;

/// Deepest nesting of lists and maps accepted, counting the document's top-level map as 1.
/// A ROS 2 parameter file needs about 6 (namespace / node / `ros__parameters` / group / list).
pub const MAX_DEPTH: usize = 64;

/// A YAML value with rcl's scalar typing. Map entries keep file order; keys are the key
/// scalars' text.
#[derive(Clone, Debug, PartialEq)]
pub enum Value {
    /// An empty plain scalar.
    Null,
    /// `true`, `yes`, `on`, … (see the module doc).
    Bool(bool),
    /// A 64-bit integer.
    Int(i64),
    /// A double (may be infinite or NaN: `.inf`, `.nan`).
    Float(f64),
    /// Any other scalar.
    String(String),
    /// A list.
    Seq(Vec<Value>),
    /// A map, in file order.
    Map(Vec<(String, Value)>),
}

/// Why a YAML text or file was refused.
#[derive(Debug, Error)]
pub enum YamlError {
    /// The file could not be opened or read.
    #[error("cannot read: {0}")]
    Io(#[from] std::io::Error),
    /// The file is larger than the caller's limit (checked before parsing).
    #[error("larger than the limit of {limit} bytes")]
    TooLarge {
        /// The limit, bytes.
        limit: u64,
    },
    /// Lists or maps nested deeper than [`MAX_DEPTH`].
    #[error("line {line}: lists and maps nested deeper than {limit} levels")]
    TooDeep {
        /// 1-based line of the first collection past the limit.
        line: usize,
        /// The limit.
        limit: usize,
    },
    /// The text is not YAML.
    #[error("not valid YAML: {0}")]
    Syntax(#[from] ScanError),
    /// `*alias` (rcl does not support aliases either).
    #[error("line {line}: aliases are not supported (ROS 2 refuses them too)")]
    Alias {
        /// 1-based line.
        line: usize,
    },
    /// A list or map used as a map key.
    #[error("line {line}: a map key must be a scalar")]
    ComplexKey {
        /// 1-based line.
        line: usize,
    },
    /// More than one `---` document.
    #[error("line {line}: a second YAML document (only one is read)")]
    SecondDocument {
        /// 1-based line.
        line: usize,
    },
}

static NULL: Value = Value::Null;

impl Value {
    /// The boolean, if this is one.
    pub fn as_bool(&self) -> Option<bool> {
        match self {
            Value::Bool(b) => Some(*b),
            _ => None,
        }
    }
    /// The integer, if this is one.
    pub fn as_i64(&self) -> Option<i64> {
        match self {
            Value::Int(i) => Some(*i),
            _ => None,
        }
    }
    /// The integer, if this is a non-negative one.
    pub fn as_u64(&self) -> Option<u64> {
        self.as_i64().and_then(|i| u64::try_from(i).ok())
    }
    /// The number as a double (integers included).
    pub fn as_f64(&self) -> Option<f64> {
        match self {
            Value::Int(i) => Some(*i as f64),
            Value::Float(x) => Some(*x),
            _ => None,
        }
    }
    /// The string, if this is one.
    pub fn as_str(&self) -> Option<&str> {
        match self {
            Value::String(s) => Some(s),
            _ => None,
        }
    }
    /// The list, if this is one.
    pub fn as_seq(&self) -> Option<&[Value]> {
        match self {
            Value::Seq(s) => Some(s),
            _ => None,
        }
    }
    /// The map entries, if this is a map.
    pub fn as_map(&self) -> Option<&[(String, Value)]> {
        match self {
            Value::Map(m) => Some(m),
            _ => None,
        }
    }
    /// The value of `key` in a map (the last one if the key repeats).
    pub fn get(&self, key: &str) -> Option<&Value> {
        self.as_map()?
            .iter()
            .rev()
            .find(|(k, _)| k == key)
            .map(|(_, v)| v)
    }
    /// A short description for messages: `bool true`, `string "x"`, `a list`, …
    pub fn describe(&self) -> String {
        match self {
            Value::Null => "no value".into(),
            Value::Bool(b) => format!("bool {b}"),
            Value::Int(i) => format!("integer {i}"),
            Value::Float(x) => format!("double {x}"),
            Value::String(s) if s.len() > 64 => format!("a string of {} bytes", s.len()),
            Value::String(s) => format!("string {s:?}"),
            Value::Seq(_) => "a list".into(),
            Value::Map(_) => "a map".into(),
        }
    }
    /// The same tree as JSON, for deserializing with serde (non-finite doubles become
    /// strings, which a numeric field then refuses).
    pub fn to_json(&self) -> serde_json::Value {
        use serde_json::Value as J;
        match self {
            Value::Null => J::Null,
            Value::Bool(b) => J::Bool(*b),
            Value::Int(i) => J::from(*i),
            Value::Float(x) => serde_json::Number::from_f64(*x)
                .map(J::Number)
                .unwrap_or_else(|| J::String(x.to_string())),
            Value::String(s) => J::String(s.clone()),
            Value::Seq(s) => J::Array(s.iter().map(Value::to_json).collect()),
            Value::Map(m) => J::Object(m.iter().map(|(k, v)| (k.clone(), v.to_json())).collect()),
        }
    }
}

impl std::ops::Index<&str> for Value {
    type Output = Value;
    /// The value of `key`, or [`Value::Null`] when absent or not a map.
    fn index(&self, key: &str) -> &Value {
        self.get(key).unwrap_or(&NULL)
    }
}

impl std::ops::Index<usize> for Value {
    type Output = Value;
    /// Entry `i` of a list, or [`Value::Null`] when absent or not a list.
    fn index(&self, i: usize) -> &Value {
        self.as_seq().and_then(|s| s.get(i)).unwrap_or(&NULL)
    }
}

/// Reads and parses a file of at most `max_bytes` bytes; a larger one is refused before it is
/// read in full.
pub fn read_file(path: &Path, max_bytes: u64) -> Result<Value, YamlError> {
    let file = std::fs::File::open(path)?;
    let mut bytes = Vec::new();
    file.take(max_bytes + 1).read_to_end(&mut bytes)?;
    if bytes.len() as u64 > max_bytes {
        return Err(YamlError::TooLarge { limit: max_bytes });
    }
    let text = String::from_utf8(bytes)
        .map_err(|e| std::io::Error::new(std::io::ErrorKind::InvalidData, e))?;
    parse(&text)
}

/// One collection being built.
enum Frame {
    Seq(Vec<Value>),
    /// Entries so far and the key waiting for its value.
    Map(Vec<(String, Value)>, Option<String>),
}

/// Parses one YAML document (an empty text is [`Value::Null`]).
pub fn parse(text: &str) -> Result<Value, YamlError> {
    let mut stack: Vec<Frame> = Vec::new();
    let mut root: Option<Value> = None;
    let mut documents = 0;
    for event in Parser::new_from_str(text) {
        let (event, span) = event.map_err(|e| {
            // The scanner's own bound on flow nesting (`[[[…`, 255 levels) is the same refusal.
            if e.info() == "recursion limit exceeded" {
                YamlError::TooDeep {
                    line: e.marker().line(),
                    limit: MAX_DEPTH,
                }
            } else {
                YamlError::Syntax(e)
            }
        })?;
        let line = span.start.line();
        let awaiting_key = matches!(stack.last(), Some(Frame::Map(_, None)));
        let done = match event {
            Event::DocumentStart(_) => {
                documents += 1;
                if documents > 1 {
                    return Err(YamlError::SecondDocument { line });
                }
                None
            }
            Event::Alias(_) => return Err(YamlError::Alias { line }),
            Event::SequenceStart(..) | Event::MappingStart(..) => {
                if awaiting_key {
                    return Err(YamlError::ComplexKey { line });
                }
                if stack.len() >= MAX_DEPTH {
                    return Err(YamlError::TooDeep {
                        line,
                        limit: MAX_DEPTH,
                    });
                }
                stack.push(match event {
                    Event::SequenceStart(..) => Frame::Seq(Vec::new()),
                    _ => Frame::Map(Vec::new(), None),
                });
                None
            }
            Event::SequenceEnd | Event::MappingEnd => match stack.pop() {
                Some(Frame::Seq(s)) => Some(Value::Seq(s)),
                Some(Frame::Map(m, _)) => Some(Value::Map(m)),
                None => None,
            },
            Event::Scalar(text, style, _, tag) => {
                if let Some(Frame::Map(_, key @ None)) = stack.last_mut() {
                    *key = Some(text.into_owned());
                    None
                } else {
                    Some(scalar(&text, style, tag.as_deref()))
                }
            }
            _ => None,
        };
        if let Some(v) = done {
            place(&mut stack, &mut root, v);
        }
    }
    Ok(root.unwrap_or(Value::Null))
}

/// Puts a finished value into its parent (or makes it the document).
fn place(stack: &mut [Frame], root: &mut Option<Value>, v: Value) {
    match stack.last_mut() {
        Some(Frame::Seq(s)) => s.push(v),
        Some(Frame::Map(m, key)) => {
            if let Some(k) = key.take() {
                m.push((k, v));
            }
        }
        None => *root = Some(v),
    }
}

/// rcl's typing of one scalar (see the module doc).
pub fn scalar(text: &str, style: ScalarStyle, tag: Option<&Tag>) -> Value {
    let str_tag = tag.is_some_and(|t| t.is_yaml_core_schema() && t.suffix == "str");
    if str_tag || matches!(style, ScalarStyle::SingleQuoted | ScalarStyle::DoubleQuoted) {
        return Value::String(text.to_string());
    }
    if text.is_empty() && style == ScalarStyle::Plain {
        return Value::Null;
    }
    match text {
        "Y" | "y" | "yes" | "Yes" | "YES" | "true" | "True" | "TRUE" | "on" | "On" | "ON" => {
            return Value::Bool(true)
        }
        "N" | "n" | "no" | "No" | "NO" | "false" | "False" | "FALSE" | "off" | "Off" | "OFF" => {
            return Value::Bool(false)
        }
        _ => {}
    }
    if let Some(i) = c_integer(text) {
        return Value::Int(i);
    }
    if let Some(x) = c_double(text) {
        return Value::Float(x);
    }
    Value::String(text.to_string())
}

/// The whole of `s` read as C's `strtoll(s, …, 0)`: optional sign, then `0x` hexadecimal, a
/// leading `0` octal, or decimal; `None` if anything is left over or it overflows.
fn c_integer(s: &str) -> Option<i64> {
    let t = s.trim_start_matches([' ', '\t', '\n', '\r', '\x0b', '\x0c']);
    let (neg, body) = match t.as_bytes().first()? {
        b'-' => (true, &t[1..]),
        b'+' => (false, &t[1..]),
        _ => (false, t),
    };
    let (radix, digits) = if let Some(h) = body.strip_prefix("0x").or(body.strip_prefix("0X")) {
        (16, h)
    } else if body.len() > 1 && body.starts_with('0') {
        (8, &body[1..])
    } else {
        (10, body)
    };
    if digits.is_empty() || !digits.chars().all(|c| c.is_digit(radix)) {
        return None;
    }
    // Parse the magnitude as u64 so that i64::MIN is reachable, as in C.
    let m = u64::from_str_radix(digits, radix).ok()?;
    if neg {
        0i64.checked_sub_unsigned(m)
    } else {
        i64::try_from(m).ok()
    }
}

/// The whole of `s` read as a double as `strtod` reads it (decimal forms, `inf`, `infinity`,
/// `nan`, any case), plus YAML's `.inf` / `.nan` spellings that rcl lists. Hexadecimal
/// floating-point literals are not read.
fn c_double(s: &str) -> Option<f64> {
    let yaml_special = [
        (".nan", f64::NAN),
        (".NaN", f64::NAN),
        (".NAN", f64::NAN),
        (".inf", f64::INFINITY),
        (".Inf", f64::INFINITY),
        (".INF", f64::INFINITY),
        ("+.inf", f64::INFINITY),
        ("+.Inf", f64::INFINITY),
        ("+.INF", f64::INFINITY),
        ("-.inf", f64::NEG_INFINITY),
        ("-.Inf", f64::NEG_INFINITY),
        ("-.INF", f64::NEG_INFINITY),
    ];
    if let Some((_, x)) = yaml_special.iter().find(|(k, _)| *k == s) {
        return Some(*x);
    }
    let t = s.trim_start_matches([' ', '\t', '\n', '\r', '\x0b', '\x0c']);
    if t.is_empty() {
        return None;
    }
    t.parse::<f64>().ok()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn v(text: &str) -> Value {
        parse(text).unwrap()
    }

    #[test]
    fn booleans_as_rcl_reads_them() {
        for t in [
            "yes", "Yes", "YES", "on", "On", "ON", "True", "true", "TRUE", "y", "Y",
        ] {
            assert_eq!(v(t), Value::Bool(true), "{t}");
        }
        for t in ["no", "No", "off", "OFF", "False", "false", "n", "N"] {
            assert_eq!(v(t), Value::Bool(false), "{t}");
        }
        // Quoted, tagged or other spellings stay strings, as in rcl.
        assert_eq!(v("'yes'"), Value::String("yes".into()));
        assert_eq!(v("\"on\""), Value::String("on".into()));
        assert_eq!(v("!!str True"), Value::String("True".into()));
        assert_eq!(v("tRUE"), Value::String("tRUE".into()));
        assert_eq!(v("enabled"), Value::String("enabled".into()));
    }

    #[test]
    fn tilde_and_null_are_strings_empty_is_no_value() {
        assert_eq!(v("~"), Value::String("~".into()));
        assert_eq!(v("null"), Value::String("null".into()));
        assert_eq!(v("a:\n"), Value::Map(vec![("a".into(), Value::Null)]));
        assert_eq!(v(""), Value::Null);
        assert_eq!(v("''"), Value::String(String::new()));
    }

    #[test]
    fn numbers_as_strtoll_and_strtod_read_them() {
        assert_eq!(v("2"), Value::Int(2));
        assert_eq!(v("-7"), Value::Int(-7));
        assert_eq!(v("+7"), Value::Int(7));
        assert_eq!(v("0x1A"), Value::Int(26));
        assert_eq!(v("010"), Value::Int(8));
        assert_eq!(v("-9223372036854775808"), Value::Int(i64::MIN));
        // Past i64, or not octal after a leading 0: strtod reads it.
        assert_eq!(
            v("9223372036854775808"),
            Value::Float(9223372036854775808.0)
        );
        assert_eq!(v("08"), Value::Float(8.0));
        assert_eq!(v("2.5"), Value::Float(2.5));
        assert_eq!(v("1e3"), Value::Float(1000.0));
        assert_eq!(v(".5"), Value::Float(0.5));
        assert_eq!(v("-.inf"), Value::Float(f64::NEG_INFINITY));
        assert_eq!(v("inf"), Value::Float(f64::INFINITY));
        assert!(matches!(v(".nan"), Value::Float(x) if x.is_nan()));
        assert_eq!(v("'2'"), Value::String("2".into()));
        assert_eq!(v("2 m"), Value::String("2 m".into()));
        assert_eq!(v("0x"), Value::String("0x".into()));
    }

    #[test]
    fn collections_keep_file_order_and_index() {
        let d = v("b: [1, 'x']\na: {c: yes}\n");
        assert_eq!(d.as_map().unwrap()[0].0, "b");
        assert_eq!(d["b"][1].as_str(), Some("x"));
        assert_eq!(d["a"]["c"].as_bool(), Some(true));
        assert_eq!(d["missing"][3], Value::Null);
        assert_eq!(
            d.to_json(),
            serde_json::json!({"a": {"c": true}, "b": [1, "x"]})
        );
    }

    #[test]
    fn refusals_name_the_line() {
        let e = parse("a: &x 1\nb: *x\n").unwrap_err();
        assert!(matches!(e, YamlError::Alias { line: 2 }), "{e}");
        let e = parse("a: [1\n").unwrap_err();
        assert!(matches!(e, YamlError::Syntax(_)), "{e}");
        assert!(matches!(
            parse("? [1]\n: 2\n").unwrap_err(),
            YamlError::ComplexKey { .. }
        ));
        assert!(matches!(
            parse("a: 1\n---\nb: 2\n").unwrap_err(),
            YamlError::SecondDocument { line: 2 }
        ));
    }

    #[test]
    fn depth_is_bounded() {
        let ok = format!("{}{}", "[".repeat(MAX_DEPTH), "]".repeat(MAX_DEPTH));
        assert!(parse(&ok).is_ok());
        let deep = format!("{}{}", "[".repeat(MAX_DEPTH + 1), "]".repeat(MAX_DEPTH + 1));
        assert!(matches!(
            parse(&deep).unwrap_err(),
            YamlError::TooDeep {
                limit: MAX_DEPTH,
                ..
            }
        ));
        // 200k levels deep (unclosed), flow and block style: refused without parsing further.
        assert!(matches!(
            parse(&"[".repeat(200_000)).unwrap_err(),
            YamlError::TooDeep { .. }
        ));
        let block: String = (0..200).map(|i| format!("{}k:\n", " ".repeat(i))).collect();
        assert!(matches!(
            parse(&block).unwrap_err(),
            YamlError::TooDeep {
                limit: MAX_DEPTH,
                ..
            }
        ));
    }

    #[test]
    fn file_size_is_bounded_before_reading() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("big.yaml");
        std::fs::write(&p, "a: 1\n".repeat(100)).unwrap();
        assert!(matches!(
            read_file(&p, 100).unwrap_err(),
            YamlError::TooLarge { limit: 100 }
        ));
        assert_eq!(read_file(&p, 1000).unwrap()["a"], Value::Int(1));
    }
}
