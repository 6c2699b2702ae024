//! What bridges send each other: one envelope per message, little-endian,
//! fields in a fixed order, decoded with every length checked (a peer's
//! bytes are untrusted input, and a bad one is dropped with the reason, never
//! a panic).
//!
//! ```text
//! magic "PCB1" | kind u8 | host len u8 | host (UTF-8) | scenario_hash u64 | table_crc u32 | body
//! ```
//!
//! The body is the shared-memory message's fields in declaration order
//! ([`Progress`], [`PoseReport`]; a [`Control`] carries only its `count`
//! weights and `path_len` path bytes) or a [`Hello`]. The scenario hash and
//! table checksum say which table the sender's host runs: a bridge drops
//! every message of a host whose table differs from its own.

use crate::fleet::ipc::{Control, PoseReport, Progress, MAX_PATH, MAX_WEIGHTS};

/// First bytes of every envelope (format version 1).
pub const MAGIC: [u8; 4] = *b"PCB1";

/// Longest host name: 1 to 48 of `A-Z a-z 0-9 _ - .`.
pub const MAX_HOST: usize = 48;

/// Longest scenario name a [`Hello`] carries (longer ones are cut).
pub const MAX_SCENARIO: usize = 200;

/// Most robot names a [`Hello`] lists.
pub const MAX_HELLO_ROBOTS: usize = MAX_WEIGHTS;

/// A host's announcement, sent when a bridge starts and then every second:
/// which table it runs and which robots it has trackers for.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Hello {
    /// Version of the host's table (its publisher's numbering).
    pub table_version: u64,
    /// Bytes of the host's table.
    pub table_len: u64,
    /// The scenario the table was built from.
    pub scenario: String,
    /// Robots whose progress this host's bridge has forwarded (their
    /// trackers run there).
    pub robots: Vec<String>,
}

/// One message between bridges.
#[derive(Clone, Debug, PartialEq)]
pub enum Body {
    /// A robot's progress report.
    Progress(Progress),
    /// A robot's pose telemetry.
    Pose(PoseReport),
    /// A fleet control message (weights, stop, table replacement), boxed:
    /// it is ten times the size of the others.
    Control(Box<Control>),
    /// A host's announcement.
    Hello(Hello),
}

impl Body {
    /// The kind byte on the wire, and the name used in logs and key expressions.
    pub fn kind(&self) -> (u8, &'static str) {
        match self {
            Body::Progress(_) => (1, "progress"),
            Body::Pose(_) => (2, "pose"),
            Body::Control(_) => (3, "control"),
            Body::Hello(_) => (4, "hello"),
        }
    }
}

/// A message with the host and table it comes from.
#[derive(Clone, Debug, PartialEq)]
pub struct Envelope {
    /// The sending host's name (`bridge --host`).
    pub host: String,
    /// Scenario hash of the sender's table.
    pub scenario_hash: u64,
    /// CRC-32 of the sender's whole table (or table set) bytes.
    pub table_crc: u32,
    /// The message.
    pub body: Body,
}

/// Why received bytes are not an envelope.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum WireError {
    /// Too short for the field being read.
    #[error("envelope of {len} bytes ends inside field {field}")]
    Short {
        /// The field.
        field: &'static str,
        /// Bytes received.
        len: usize,
    },
    /// Not starting with [`MAGIC`].
    #[error("not a paracord bridge message (starts {found:02x?}, expected \"PCB1\")")]
    Magic {
        /// The first bytes.
        found: Vec<u8>,
    },
    /// A kind byte that is not one of [`Body::kind`].
    #[error("unknown message kind {0}")]
    Kind(u8),
    /// A field out of its range.
    #[error("field {field} = {value}: {why}")]
    Field {
        /// The field.
        field: &'static str,
        /// Its value.
        value: String,
        /// What is wrong.
        why: &'static str,
    },
    /// Bytes left after the body.
    #[error("{0} bytes after the end of the message")]
    Trailing(usize),
}

/// Checks a host name: 1 to [`MAX_HOST`] of `A-Z a-z 0-9 _ - .`.
pub fn check_host_name(host: &str) -> Result<(), HostNameError> {
    if host.is_empty() || host.len() > MAX_HOST {
        return Err(HostNameError::Length(host.to_string()));
    }
    if let Some(c) = host
        .chars()
        .find(|c| !(c.is_ascii_alphanumeric() || matches!(c, '_' | '-' | '.')))
    {
        return Err(HostNameError::Character {
            host: host.to_string(),
            c,
        });
    }
    Ok(())
}

/// Why a host name is unusable.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum HostNameError {
    /// Empty, or longer than [`MAX_HOST`].
    #[error("must be 1 to {MAX_HOST} characters, got {0:?}")]
    Length(String),
    /// A character outside `A-Z a-z 0-9 _ - .`.
    #[error("{host:?} has {c:?}; use letters, digits, '_', '-' and '.'")]
    Character {
        /// The name given.
        host: String,
        /// The first character not allowed.
        c: char,
    },
}

struct Out(Vec<u8>);

impl Out {
    fn u8(&mut self, v: u8) {
        self.0.push(v);
    }
    fn u32(&mut self, v: u32) {
        self.0.extend_from_slice(&v.to_le_bytes());
    }
    fn u64(&mut self, v: u64) {
        self.0.extend_from_slice(&v.to_le_bytes());
    }
    fn f64(&mut self, v: f64) {
        self.0.extend_from_slice(&v.to_le_bytes());
    }
    fn text(&mut self, s: &str, max: usize) {
        let mut end = s.len().min(max);
        while !s.is_char_boundary(end) {
            end -= 1;
        }
        self.u32(end as u32);
        self.0.extend_from_slice(&s.as_bytes()[..end]);
    }
}

struct In<'a> {
    bytes: &'a [u8],
    at: usize,
}

impl<'a> In<'a> {
    fn take(&mut self, n: usize, field: &'static str) -> Result<&'a [u8], WireError> {
        let end = self.at.checked_add(n).filter(|&e| e <= self.bytes.len());
        let Some(end) = end else {
            return Err(WireError::Short {
                field,
                len: self.bytes.len(),
            });
        };
        let s = &self.bytes[self.at..end];
        self.at = end;
        Ok(s)
    }
    fn u8(&mut self, field: &'static str) -> Result<u8, WireError> {
        Ok(self.take(1, field)?[0])
    }
    fn u32(&mut self, field: &'static str) -> Result<u32, WireError> {
        let b = self.take(4, field)?;
        Ok(u32::from_le_bytes([b[0], b[1], b[2], b[3]]))
    }
    fn u64(&mut self, field: &'static str) -> Result<u64, WireError> {
        let mut a = [0u8; 8];
        a.copy_from_slice(self.take(8, field)?);
        Ok(u64::from_le_bytes(a))
    }
    fn f64(&mut self, field: &'static str) -> Result<f64, WireError> {
        Ok(f64::from_bits(self.u64(field)?))
    }
    fn text(&mut self, field: &'static str, max: usize) -> Result<String, WireError> {
        let len = self.u32(field)? as usize;
        if len > max {
            return Err(WireError::Field {
                field,
                value: format!("{len} bytes"),
                why: "too long",
            });
        }
        let b = self.take(len, field)?;
        String::from_utf8(b.to_vec()).map_err(|_| WireError::Field {
            field,
            value: format!("{b:02x?}"),
            why: "not UTF-8",
        })
    }
}

/// The envelope as bytes.
pub fn encode(e: &Envelope) -> Vec<u8> {
    let mut o = Out(Vec::with_capacity(128));
    o.0.extend_from_slice(&MAGIC);
    o.u8(e.body.kind().0);
    let host = &e.host.as_bytes()[..e.host.len().min(MAX_HOST)];
    o.u8(host.len() as u8);
    o.0.extend_from_slice(host);
    o.u64(e.scenario_hash);
    o.u32(e.table_crc);
    match &e.body {
        Body::Progress(p) => {
            o.u64(p.stage_done);
            o.u32(p.robot);
            o.u32(p.cell);
            o.u32(p.prev_cell);
            o.u32(p.status);
            for v in [p.arc, p.x, p.y, p.theta] {
                o.f64(v);
            }
            o.u64(p.sent_ns);
        }
        Body::Pose(p) => {
            o.u64(p.stage);
            o.u32(p.robot);
            o.u32(p.reserved);
            for v in [p.arc, p.x, p.y, p.theta] {
                o.f64(v);
            }
            o.u64(p.t_ns);
        }
        Body::Control(c) => {
            o.u64(c.seq);
            o.u64(c.apply_at_stage);
            o.u32(c.kind);
            let count = (c.count as usize).min(MAX_WEIGHTS);
            o.u32(count as u32);
            for &w in &c.weights[..count] {
                o.f64(w);
            }
            let len = (c.path_len as usize).min(MAX_PATH);
            o.u32(len as u32);
            o.0.extend_from_slice(&c.path[..len]);
        }
        Body::Hello(h) => {
            o.u64(h.table_version);
            o.u64(h.table_len);
            o.text(&h.scenario, MAX_SCENARIO);
            let n = h.robots.len().min(MAX_HELLO_ROBOTS);
            o.u32(n as u32);
            for r in &h.robots[..n] {
                o.text(r, 255);
            }
        }
    }
    o.0
}

/// Reads an envelope, refusing anything malformed (see [`WireError`]).
pub fn decode(bytes: &[u8]) -> Result<Envelope, WireError> {
    let mut i = In { bytes, at: 0 };
    let magic = i.take(4, "magic").map_err(|_| WireError::Magic {
        found: bytes[..bytes.len().min(4)].to_vec(),
    })?;
    if magic != MAGIC {
        return Err(WireError::Magic {
            found: magic.to_vec(),
        });
    }
    let kind = i.u8("kind")?;
    let host_len = i.u8("host")? as usize;
    let host_bytes = i.take(host_len, "host")?;
    let host = std::str::from_utf8(host_bytes)
        .ok()
        .filter(|h| check_host_name(h).is_ok())
        .ok_or_else(|| WireError::Field {
            field: "host",
            value: format!("{:?}", String::from_utf8_lossy(host_bytes)),
            why: "not a host name (1 to 48 of A-Z a-z 0-9 _ - .)",
        })?
        .to_string();
    let scenario_hash = i.u64("scenario_hash")?;
    let table_crc = i.u32("table_crc")?;
    let body = match kind {
        1 => Body::Progress(Progress {
            stage_done: i.u64("stage_done")?,
            robot: i.u32("robot")?,
            cell: i.u32("cell")?,
            prev_cell: i.u32("prev_cell")?,
            status: i.u32("status")?,
            arc: i.f64("arc")?,
            x: i.f64("x")?,
            y: i.f64("y")?,
            theta: i.f64("theta")?,
            sent_ns: i.u64("sent_ns")?,
        }),
        2 => Body::Pose(PoseReport {
            stage: i.u64("stage")?,
            robot: i.u32("robot")?,
            reserved: i.u32("reserved")?,
            arc: i.f64("arc")?,
            x: i.f64("x")?,
            y: i.f64("y")?,
            theta: i.f64("theta")?,
            t_ns: i.u64("t_ns")?,
        }),
        3 => {
            let mut c = Control {
                seq: i.u64("seq")?,
                apply_at_stage: i.u64("apply_at_stage")?,
                kind: i.u32("control kind")?,
                ..Control::default()
            };
            let count = i.u32("count")?;
            if count as usize > MAX_WEIGHTS {
                return Err(WireError::Field {
                    field: "count",
                    value: count.to_string(),
                    why: "more weights than robots a fleet may have",
                });
            }
            c.count = count;
            for w in &mut c.weights[..count as usize] {
                *w = i.f64("weights")?;
            }
            let len = i.u32("path_len")?;
            if len as usize > MAX_PATH {
                return Err(WireError::Field {
                    field: "path_len",
                    value: len.to_string(),
                    why: "longer than a control message's path",
                });
            }
            c.path_len = len;
            c.path[..len as usize].copy_from_slice(i.take(len as usize, "path")?);
            Body::Control(Box::new(c))
        }
        4 => {
            let table_version = i.u64("table_version")?;
            let table_len = i.u64("table_len")?;
            let scenario = i.text("scenario", MAX_SCENARIO)?;
            let n = i.u32("robots")?;
            if n as usize > MAX_HELLO_ROBOTS {
                return Err(WireError::Field {
                    field: "robots",
                    value: n.to_string(),
                    why: "more robots than a fleet may have",
                });
            }
            let mut robots = Vec::with_capacity(n as usize);
            for _ in 0..n {
                robots.push(i.text("robot name", 255)?);
            }
            Body::Hello(Hello {
                table_version,
                table_len,
                scenario,
                robots,
            })
        }
        k => return Err(WireError::Kind(k)),
    };
    if i.at != bytes.len() {
        return Err(WireError::Trailing(bytes.len() - i.at));
    }
    Ok(Envelope {
        host,
        scenario_hash,
        table_crc,
        body,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn samples() -> Vec<Envelope> {
        let mut c = Control {
            seq: 7,
            apply_at_stage: 4,
            kind: 1,
            count: 3,
            ..Control::default()
        };
        c.weights[..3].copy_from_slice(&[1.0, 3.5, 2.0]);
        c.path_len = 5;
        c.path[..5].copy_from_slice(b"a.tab");
        let bodies = [
            Body::Progress(Progress {
                stage_done: 12,
                robot: 2,
                cell: 9,
                prev_cell: 8,
                status: 1,
                arc: 1.5,
                x: -2.0,
                y: 3.25,
                theta: 0.5,
                sent_ns: 123_456_789,
            }),
            Body::Pose(PoseReport {
                stage: 3,
                robot: 1,
                reserved: 0,
                arc: 0.25,
                x: 1.0,
                y: 2.0,
                theta: -1.0,
                t_ns: 99,
            }),
            Body::Control(Box::new(c)),
            Body::Hello(Hello {
                table_version: 2,
                table_len: 4096,
                scenario: "crossing ü".into(),
                robots: vec!["east".into(), "north".into()],
            }),
        ];
        bodies
            .into_iter()
            .map(|body| Envelope {
                host: "robot-1.lan".into(),
                scenario_hash: 0xdead_beef_0bad_f00d,
                table_crc: 0x1234_5678,
                body,
            })
            .collect()
    }

    #[test]
    fn every_kind_of_message_reads_back_as_sent() {
        for e in samples() {
            assert_eq!(decode(&encode(&e)), Ok(e.clone()), "{:?}", e.body.kind());
        }
    }

    #[test]
    fn every_truncation_and_a_trailing_byte_are_refused() {
        for e in samples() {
            let bytes = encode(&e);
            for cut in 0..bytes.len() {
                assert!(decode(&bytes[..cut]).is_err(), "{:?} cut at {cut}", e.body.kind());
            }
            let mut long = bytes.clone();
            long.push(0);
            assert_eq!(decode(&long), Err(WireError::Trailing(1)));
        }
    }

    #[test]
    fn bad_fields_are_named() {
        let bytes = encode(&samples()[2]);
        let mut wrong = bytes.clone();
        wrong[0] = b'X';
        assert!(matches!(decode(&wrong), Err(WireError::Magic { .. })));
        let mut kind = bytes.clone();
        kind[4] = 9;
        assert_eq!(decode(&kind), Err(WireError::Kind(9)));
        // The control message's count: after magic, kind, host, hash, crc, seq, apply_at, kind.
        let at = 4 + 1 + 1 + "robot-1.lan".len() + 8 + 4 + 8 + 8 + 4;
        let mut count = bytes.clone();
        count[at..at + 4].copy_from_slice(&1000u32.to_le_bytes());
        let e = decode(&count).unwrap_err();
        assert!(e.to_string().contains("field count = 1000"), "{e}");
        let mut host = bytes;
        host[6] = b'/';
        let e = decode(&host).unwrap_err();
        assert!(e.to_string().starts_with("field host"), "{e}");
    }

    #[test]
    fn host_names_are_checked() {
        assert!(check_host_name("robot-7.lan_2").is_ok());
        assert!(check_host_name("").unwrap_err().to_string().contains("1 to 48"));
        assert!(check_host_name("a b").unwrap_err().to_string().contains("' '"));
        assert!(check_host_name(&"h".repeat(49)).is_err());
    }
}
