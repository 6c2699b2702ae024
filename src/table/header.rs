//! The fixed 64-byte header: one type that both the writer and the parser use.
//!
//! ```text
//! 0   magic "PARACORD"        8 bytes
//! 8   format version          u32
//! 12  header length (64)      u32
//! 16  metadata length         u64
//! 24  body offset             u64
//! 32  body length             u64
//! 40  metadata CRC-32         u32
//! 44  body CRC-32             u32
//! 48  reserved (zero)         12 bytes
//! 60  header CRC-32 of 0..60  u32
//! ```
//! All numbers little-endian.

use super::view::TableLoadError;

/// First eight bytes of every table.
pub const MAGIC: [u8; 8] = *b"PARACORD";
/// The magic bytes of a table set ([`crate::table::set`]), which frames its
/// groups' tables with the same header layout.
pub const SET_MAGIC: [u8; 8] = *b"PARACSET";
/// The format version this build reads and writes.
pub const FORMAT_VERSION: u32 = 1;
/// Bytes of the fixed header.
pub const HEADER_LEN: usize = 64;
/// Largest metadata block accepted (guards allocation from a hostile length).
pub(crate) const MAX_META: u64 = 16 << 20;

/// The header's fields (magic and version are implied by this build).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct Header {
    /// Header length as stored (always [`HEADER_LEN`] when valid).
    pub(crate) header_len: u32,
    /// Bytes of bincode metadata after the header.
    pub(crate) meta_len: u64,
    /// Where the body starts: the end of the metadata, rounded up to 8.
    pub(crate) body_offset: u64,
    /// Bytes of body.
    pub(crate) body_len: u64,
    /// CRC-32 of the metadata bytes.
    pub(crate) meta_crc: u32,
    /// CRC-32 of the body bytes.
    pub(crate) body_crc: u32,
}

pub(crate) fn u32_at(b: &[u8], at: usize) -> u32 {
    let mut w = [0u8; 4];
    w.copy_from_slice(&b[at..at + 4]);
    u32::from_le_bytes(w)
}

pub(crate) fn u16_at(b: &[u8], at: usize) -> u16 {
    u16::from_le_bytes([b[at], b[at + 1]])
}

pub(crate) fn u64_at(b: &[u8], at: usize) -> u64 {
    let mut w = [0u8; 8];
    w.copy_from_slice(&b[at..at + 8]);
    u64::from_le_bytes(w)
}

/// `x` rounded up to a multiple of 8 (sections and the body are 8-aligned).
pub(crate) fn pad8(x: u64) -> u64 {
    x.div_ceil(8) * 8
}

impl Header {
    /// The header of a table whose metadata is `meta_len` bytes and whose body
    /// is `body_len` bytes, with their checksums.
    pub(crate) fn new(meta_len: u64, body_len: u64, meta_crc: u32, body_crc: u32) -> Header {
        Header {
            header_len: HEADER_LEN as u32,
            meta_len,
            body_offset: pad8(HEADER_LEN as u64 + meta_len),
            body_len,
            meta_crc,
            body_crc,
        }
    }

    /// The 64 header bytes, with magic, version and the header checksum.
    pub(crate) fn encode(&self) -> [u8; HEADER_LEN] {
        self.encode_as(MAGIC)
    }

    /// Encodes the header under `magic` (a table's or a table set's).
    pub(crate) fn encode_as(&self, magic: [u8; 8]) -> [u8; HEADER_LEN] {
        let mut h = [0u8; HEADER_LEN];
        h[..8].copy_from_slice(&magic);
        h[8..12].copy_from_slice(&FORMAT_VERSION.to_le_bytes());
        h[12..16].copy_from_slice(&self.header_len.to_le_bytes());
        h[16..24].copy_from_slice(&self.meta_len.to_le_bytes());
        h[24..32].copy_from_slice(&self.body_offset.to_le_bytes());
        h[32..40].copy_from_slice(&self.body_len.to_le_bytes());
        h[40..44].copy_from_slice(&self.meta_crc.to_le_bytes());
        h[44..48].copy_from_slice(&self.body_crc.to_le_bytes());
        let crc = crc32fast::hash(&h[..60]);
        h[60..64].copy_from_slice(&crc.to_le_bytes());
        h
    }

    /// Reads the header at the start of `bytes`: checks the magic, that 64
    /// bytes are there, the format version and the header checksum. The
    /// fields themselves are checked against each other by the caller.
    /// Decodes a header framed under `magic`. A table set where a table is
    /// expected is refused as such, not as foreign bytes.
    pub(crate) fn decode_as(bytes: &[u8], magic: [u8; 8]) -> Result<Header, TableLoadError> {
        if magic == MAGIC && bytes.len() >= 8 && bytes[..8] == SET_MAGIC {
            return Err(TableLoadError::IsTableSet);
        }
        if bytes.len() < 8 || bytes[..8] != magic {
            return Err(TableLoadError::BadMagic {
                found: bytes[..bytes.len().min(8)].to_vec(),
            });
        }
        if bytes.len() < HEADER_LEN {
            return Err(TableLoadError::Truncated {
                len: bytes.len() as u64,
                need: HEADER_LEN as u64,
            });
        }
        let version = u32_at(bytes, 8);
        if version != FORMAT_VERSION {
            return Err(TableLoadError::UnsupportedVersion {
                found: version,
                supported: FORMAT_VERSION,
            });
        }
        let stored = u32_at(bytes, 60);
        let computed = crc32fast::hash(&bytes[..60]);
        if stored != computed {
            return Err(TableLoadError::Checksum {
                part: "header",
                stored,
                computed,
            });
        }
        Ok(Header {
            header_len: u32_at(bytes, 12),
            meta_len: u64_at(bytes, 16),
            body_offset: u64_at(bytes, 24),
            body_len: u64_at(bytes, 32),
            meta_crc: u32_at(bytes, 40),
            body_crc: u32_at(bytes, 44),
        })
    }
}

/// Checks the frame every table and table set shares, in time independent
/// of its size: the header (under `magic`), the metadata's bounds and
/// checksum, and that the body ends exactly where the bytes do. Returns the
/// header and the metadata bytes.
pub(crate) fn frame(bytes: &[u8], magic: [u8; 8]) -> Result<(Header, &[u8]), TableLoadError> {
    let len = bytes.len() as u64;
    let header = Header::decode_as(bytes, magic)?;
    let Header {
        header_len,
        meta_len,
        body_offset,
        body_len,
        meta_crc,
        ..
    } = header;
    if header_len as usize != HEADER_LEN {
        return Err(TableLoadError::Inconsistent(format!(
            "header length {header_len}, expected {HEADER_LEN}"
        )));
    }
    if meta_len > MAX_META {
        return Err(TableLoadError::Inconsistent(format!(
            "metadata of {meta_len} bytes is implausibly large"
        )));
    }
    if body_offset != pad8(HEADER_LEN as u64 + meta_len) {
        return Err(TableLoadError::Inconsistent(format!(
            "body offset {body_offset} does not follow {meta_len} bytes of metadata"
        )));
    }
    let need = body_offset
        .checked_add(body_len)
        .ok_or_else(|| TableLoadError::Inconsistent(format!("body length {body_len} overflows")))?;
    if len < need {
        return Err(TableLoadError::Truncated { len, need });
    }
    if len > need {
        return Err(TableLoadError::TrailingBytes { extra: len - need });
    }
    let meta_bytes = &bytes[HEADER_LEN..HEADER_LEN + meta_len as usize];
    let computed = crc32fast::hash(meta_bytes);
    if computed != meta_crc {
        return Err(TableLoadError::Checksum {
            part: "metadata",
            stored: meta_crc,
            computed,
        });
    }
    Ok((header, meta_bytes))
}

/// Decodes metadata bytes (bincode, standard configuration) that must be
/// used up exactly.
pub(crate) fn decode_meta<T: serde::de::DeserializeOwned>(meta_bytes: &[u8]) -> Result<T, TableLoadError> {
    let config = bincode::config::standard().with_limit::<{ 16 << 20 }>();
    let (meta, used): (T, usize) = bincode::serde::decode_from_slice(meta_bytes, config)
        .map_err(|e| TableLoadError::Inconsistent(format!("metadata does not decode: {e}")))?;
    if used != meta_bytes.len() {
        return Err(TableLoadError::Inconsistent(format!(
            "metadata decodes from {used} of its {} bytes",
            meta_bytes.len()
        )));
    }
    Ok(meta)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_header_decodes_to_what_was_encoded() {
        let h = Header::new(123, 4567, 0xdead_beef, 0x0bad_f00d);
        assert_eq!(h.body_offset, 192);
        assert_eq!(Header::decode_as(&h.encode(), MAGIC).expect("decodes"), h);
    }
}
