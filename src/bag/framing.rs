//! MCAP record framing and chunk decompression with strict bounds, for the reader.
//!
//! Every MCAP record is `opcode: u8, length: u64 LE, body`. We split records ourselves (every
//! length checked against the bytes actually present) and decompress chunks ourselves (output
//! grown as it is produced, capped), then hand each complete record body to
//! [`mcap::parse_record`]. This keeps damaged files from reaching the `mcap` crate's streaming
//! chunk reader, which can overflow or reserve a record's claimed length before reading it.

use std::io::Read;

/// MCAP magic at both ends of a file.
pub const MAGIC: &[u8] = b"\x89MCAP0\r\n";
/// Chunk record opcode.
pub const OP_CHUNK: u8 = 0x06;
/// Footer record opcode.
pub const OP_FOOTER: u8 = 0x02;

/// One record split out of a buffer.
#[derive(Debug, PartialEq, Eq)]
pub enum Framed<'a> {
    /// A complete record.
    Record {
        /// Opcode.
        opcode: u8,
        /// Body (without opcode and length).
        body: &'a [u8],
    },
    /// The buffer ends inside a record: its opcode (if present) and the bytes of its body that
    /// are there.
    Cut {
        /// Opcode, when at least one byte is left.
        opcode: Option<u8>,
        /// The partial body (empty when the length itself is cut).
        partial: &'a [u8],
    },
    /// The buffer ends exactly at a record boundary.
    End,
}

/// Splits the record starting at `*pos` and advances `*pos` past it.
pub fn next_record<'a>(buf: &'a [u8], pos: &mut usize) -> Framed<'a> {
    let rest = &buf[(*pos).min(buf.len())..];
    if rest.is_empty() {
        return Framed::End;
    }
    if rest.len() < 9 {
        *pos = buf.len();
        return Framed::Cut {
            opcode: Some(rest[0]),
            partial: &[],
        };
    }
    let opcode = rest[0];
    let len = u64::from_le_bytes(rest[1..9].try_into().expect("8 bytes"));
    let avail = (rest.len() - 9) as u64;
    if len > avail {
        *pos = buf.len();
        return Framed::Cut {
            opcode: Some(opcode),
            partial: &rest[9..],
        };
    }
    let len = len as usize;
    *pos += 9 + len;
    Framed::Record {
        opcode,
        body: &rest[9..9 + len],
    }
}

/// The parts of a Chunk record body.
#[derive(Debug, PartialEq, Eq)]
pub struct ChunkParts<'a> {
    /// Claimed uncompressed size, bytes.
    pub uncompressed_size: u64,
    /// Compression: `""`, `zstd`, `lz4` or something else.
    pub compression: String,
    /// The compressed records (possibly shorter than declared when `cut`).
    pub records: &'a [u8],
    /// True when the body ends before the declared records length.
    pub cut: bool,
}

/// Parses a (possibly partial) Chunk body: start time, end time, uncompressed size (u64 each),
/// uncompressed CRC (u32), compression (u32-length string), records (u64-length bytes).
pub fn chunk_parts(body: &[u8]) -> Option<ChunkParts<'_>> {
    let u64_at = |i: usize| {
        body.get(i..i + 8)
            .map(|b| u64::from_le_bytes(b.try_into().expect("8")))
    };
    let uncompressed_size = u64_at(16)?;
    let clen = u32::from_le_bytes(body.get(28..32)?.try_into().expect("4")) as usize;
    let cend = 32usize.checked_add(clen)?;
    let compression = String::from_utf8_lossy(body.get(32..cend)?).into_owned();
    let rlen = u64_at(cend)?;
    let start = cend + 8;
    let avail = (body.len() - start) as u64;
    let take = rlen.min(avail) as usize;
    Some(ChunkParts {
        uncompressed_size,
        compression,
        records: &body[start..start + take],
        cut: rlen > avail,
    })
}

/// Why a chunk could not be (fully) decompressed.
#[derive(Debug, PartialEq, Eq)]
pub enum ChunkTrouble {
    /// Unknown compression name.
    Unsupported(String),
    /// The claimed uncompressed size exceeds the cap.
    TooLarge(u64),
    /// The decoder failed (corrupt or cut data); the output before the failure is kept.
    Decode(String),
}

/// Decompresses a chunk's records into at most `cap` bytes (and at most the claimed size).
/// Returns what was produced and the trouble met, if any.
pub fn decompress(parts: &ChunkParts<'_>, cap: usize) -> (Vec<u8>, Option<ChunkTrouble>) {
    if parts.uncompressed_size > cap as u64 {
        return (
            Vec::new(),
            Some(ChunkTrouble::TooLarge(parts.uncompressed_size)),
        );
    }
    let limit = parts.uncompressed_size as usize;
    match parts.compression.as_str() {
        "" => {
            let n = parts.records.len().min(limit);
            (parts.records[..n].to_vec(), None)
        }
        "zstd" => match zstd::stream::read::Decoder::with_buffer(parts.records) {
            Ok(d) => read_capped(d, limit),
            Err(e) => (Vec::new(), Some(ChunkTrouble::Decode(e.to_string()))),
        },
        "lz4" => match lz4::Decoder::new(parts.records) {
            Ok(d) => read_capped(d, limit),
            Err(e) => (Vec::new(), Some(ChunkTrouble::Decode(e.to_string()))),
        },
        other => (
            Vec::new(),
            Some(ChunkTrouble::Unsupported(other.to_string())),
        ),
    }
}

/// Reads from `r` until EOF, an error, or `limit` bytes; the buffer grows only with real output.
fn read_capped(mut r: impl Read, limit: usize) -> (Vec<u8>, Option<ChunkTrouble>) {
    let mut out = Vec::new();
    let mut buf = vec![0u8; 64 * 1024];
    while out.len() < limit {
        let want = buf.len().min(limit - out.len());
        match r.read(&mut buf[..want]) {
            Ok(0) => break,
            Ok(n) => out.extend_from_slice(&buf[..n]),
            Err(e) if e.kind() == std::io::ErrorKind::Interrupted => continue,
            Err(e) => return (out, Some(ChunkTrouble::Decode(e.to_string()))),
        }
    }
    (out, None)
}

/// Record opcodes the reader parses; all others (indexes, attachments, summary offsets) are
/// skipped unparsed.
pub fn wanted(opcode: u8) -> bool {
    matches!(opcode, 0x01..=0x05 | 0x0B | 0x0C | 0x0F)
}

/// Checks that every length-prefixed field of a record body fits in the body, so that parsing
/// it never allocates more than the body holds (the `mcap` crate's parser allocates a string's
/// or byte field's claimed length up front). Only for the opcodes of [`wanted`].
pub fn lengths_fit(opcode: u8, body: &[u8]) -> bool {
    struct Cur<'a>(&'a [u8]);
    impl Cur<'_> {
        fn skip(&mut self, n: usize) -> Option<()> {
            self.0 = self.0.get(n..)?;
            Some(())
        }
        fn u32(&mut self) -> Option<usize> {
            let v = u32::from_le_bytes(self.0.get(..4)?.try_into().ok()?) as usize;
            self.0 = &self.0[4..];
            Some(v)
        }
        /// A u32-length-prefixed string or byte array.
        fn field(&mut self) -> Option<()> {
            let n = self.u32()?;
            self.skip(n)
        }
        /// A u32-byte-length map of strings to strings.
        fn str_map(&mut self) -> Option<()> {
            let n = self.u32()?;
            let mut inner = Cur(self.0.get(..n)?);
            while !inner.0.is_empty() {
                inner.field()?;
                inner.field()?;
            }
            self.skip(n)
        }
    }
    let mut c = Cur(body);
    let ok = match opcode {
        0x01 => c.field().and_then(|_| c.field()),
        0x03 => c
            .skip(2)
            .and_then(|_| c.field())
            .and_then(|_| c.field())
            .and_then(|_| c.field()),
        0x04 => c
            .skip(4)
            .and_then(|_| c.field())
            .and_then(|_| c.field())
            .and_then(|_| c.str_map()),
        0x0C => c.field().and_then(|_| c.str_map()),
        0x0B => c.skip(42).and_then(|_| {
            let n = c.u32()?;
            (n <= c.0.len() && n % 10 == 0).then_some(())
        }),
        0x02 | 0x05 | 0x0F => Some(()),
        _ => None,
    };
    ok.is_some()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn oversized_fields_are_caught_before_parsing() {
        let mut meta = Vec::new();
        meta.extend_from_slice(&3u32.to_le_bytes());
        meta.extend_from_slice(b"abc");
        meta.extend_from_slice(&0u32.to_le_bytes());
        assert!(lengths_fit(0x0C, &meta));
        let mut bad = meta.clone();
        bad[3] = 1; // name length 16 MiB + 3
        assert!(!lengths_fit(0x0C, &bad));
        let mut map_bad = meta.clone();
        map_bad[7] = 0x10; // map byte length beyond the body
        assert!(!lengths_fit(0x0C, &map_bad));
        assert!(
            !lengths_fit(0x07, &meta),
            "unwanted opcodes are never parsed"
        );
    }

    #[test]
    fn framing_checks_lengths() {
        let mut buf = vec![0x05u8];
        buf.extend_from_slice(&3u64.to_le_bytes());
        buf.extend_from_slice(b"abc");
        buf.push(0x07);
        buf.extend_from_slice(&u64::MAX.to_le_bytes());
        buf.extend_from_slice(b"xy");
        let mut pos = 0;
        assert_eq!(
            next_record(&buf, &mut pos),
            Framed::Record {
                opcode: 5,
                body: b"abc"
            }
        );
        assert_eq!(
            next_record(&buf, &mut pos),
            Framed::Cut {
                opcode: Some(7),
                partial: b"xy"
            }
        );
        assert_eq!(next_record(&buf, &mut pos), Framed::End);
    }

    #[test]
    fn chunk_parts_of_a_cut_body() {
        let mut b = Vec::new();
        b.extend_from_slice(&[0u8; 16]);
        b.extend_from_slice(&10u64.to_le_bytes());
        b.extend_from_slice(&0u32.to_le_bytes());
        b.extend_from_slice(&0u32.to_le_bytes());
        b.extend_from_slice(&10u64.to_le_bytes());
        b.extend_from_slice(b"0123");
        let p = chunk_parts(&b).unwrap();
        assert_eq!(
            (p.compression.as_str(), p.records, p.cut),
            ("", &b"0123"[..], true)
        );
        assert_eq!(decompress(&p, 100).0, b"0123");
        assert_eq!(decompress(&p, 5).1, Some(ChunkTrouble::TooLarge(10)));
        assert!(chunk_parts(&b[..20]).is_none());
    }
}
