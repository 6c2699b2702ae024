//! The table over Zenoh (`--features zenoh`): every bridge serves its host's
//! table, and `paracord publish TABLE --fleet F --fetch --connect ...` on a
//! host that lacks the file fetches it from one that has it, chunked,
//! CRC-checked and resumable, then publishes it as usual.
//!
//! Queries (all under `paracord/F/table/`):
//! - `info/any`: every bridge answers with its host's table ([`TableInfo`], JSON);
//! - `chunk/HOST/CRC/OFFSET/LEN`: bridge HOST answers with `LEN` bytes of its
//!   table from `OFFSET`, preceded by their CRC-32 (u32, little-endian), if
//!   its table's CRC-32 is `CRC`; otherwise it does not answer.
//!
//! The server is a thread of the bridge with its own iceoryx2 node: it
//! attaches the table sample itself and answers from shared memory, so
//! serving costs no copy of the table.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::atomic::Ordering;
use std::time::{Duration, Instant};

use serde::{Deserialize, Serialize};
use zenoh::query::QueryTarget;
use zenoh::Wait;

use super::link::{zenoh_config, zerr, Shared};
use super::{BridgeError, BridgeOptions, FetchOptions};
use crate::fleet::ipc::{self, TableReceiver, Wakeup};

/// Bytes per chunk.
pub const CHUNK: u64 = 1 << 20;

/// What a bridge says of its host's table.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct TableInfo {
    /// The host.
    pub host: String,
    /// CRC-32 of the whole table bytes.
    pub crc: u32,
    /// Bytes.
    pub len: u64,
    /// Scenario name.
    pub scenario: String,
    /// Publisher's version.
    pub version: u64,
}

/// Serves this host's table until the bridge quits (run on its own thread).
pub(super) fn serve(
    session: zenoh::Session,
    fleet: String,
    host: String,
    shared: &Shared,
) -> Result<(), BridgeError> {
    let node = ipc::node(&fleet, &format!("bridge.{host}.table"))?;
    let wake = Wakeup::new(&node, &fleet)?;
    let tables = TableReceiver::new(&node, &fleet)?;
    let queryable = session
        .declare_queryable(format!("paracord/{fleet}/table/**"))
        .wait()
        .map_err(zerr("offering the table"))?;
    wake.notify(ipc::EV_HELLO)?;
    let mut table: Option<ipc::AttachedTable> = None;
    while !shared.quit.load(Ordering::Relaxed) {
        if let Some(Ok(t)) = tables.poll()? {
            if table.as_ref().is_none_or(|old| t.version() > old.version()) {
                table = Some(t);
            }
        }
        let query = match queryable.recv_timeout(Duration::from_millis(200)) {
            Ok(Some(q)) => q,
            Ok(None) => continue,
            Err(_) => break,
        };
        let Some(t) = &table else { continue };
        // The out thread computed the table's id (the CRC-32 of all its
        // bytes) when it attached this version; until it has, the query
        // goes unanswered and the fetcher asks again.
        let ours = shared.peers.lock().ok().map(|p| p.ours().clone());
        let Some(ours) = ours.filter(|o| o.version == t.version()) else {
            continue;
        };
        let info = &TableInfo {
            host: host.clone(),
            crc: ours.crc,
            len: ours.len,
            scenario: ours.scenario,
            version: ours.version,
        };
        let key = query.key_expr().as_str().to_string();
        let parts: Vec<&str> = key.split('/').collect();
        let reply: Option<Vec<u8>> = match parts.as_slice() {
            ["paracord", _, "table", "info", "any"] => serde_json::to_vec(info).ok(),
            ["paracord", _, "table", "chunk", h, crc, off, len] if *h == host => {
                let want = u32::from_str_radix(crc, 16).ok();
                let (off, len) = (off.parse::<u64>().ok(), len.parse::<u64>().ok());
                match (want, off, len) {
                    (Some(c), Some(off), Some(len)) if c == info.crc && off < info.len && len <= CHUNK => {
                        let end = (off + len).min(info.len) as usize;
                        let bytes = &t.bytes()[off as usize..end];
                        let mut out = Vec::with_capacity(bytes.len() + 4);
                        out.extend_from_slice(&crc32fast::hash(bytes).to_le_bytes());
                        out.extend_from_slice(bytes);
                        Some(out)
                    }
                    _ => None,
                }
            }
            _ => None,
        };
        if let Some(bytes) = reply {
            query
                .reply(query.key_expr().clone(), bytes)
                .wait()
                .map_err(zerr(format!("answering {key}")))?;
        }
    }
    Ok(())
}

fn part_paths(file: &Path) -> (PathBuf, PathBuf) {
    let name = file
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    (
        file.with_file_name(format!("{name}.part")),
        file.with_file_name(format!("{name}.part.crc")),
    )
}

/// Fetches the fleet's table from a host that has it into `opts.file`;
/// returns where it came from. A fetch cut short resumes from `FILE.part`
/// when it is restarted (for the same table).
pub fn fetch(opts: &FetchOptions) -> Result<TableInfo, BridgeError> {
    super::check_endpoints("--connect", &opts.connect)?;
    if opts.connect.is_empty() {
        return Err(BridgeError::Flag {
            flag: "--fetch",
            value: opts.file.display().to_string(),
            why: "needs --connect tcp/IP:PORT, the bridge of a host that has the table".into(),
        });
    }
    // A bridge's configuration, listening nowhere.
    let config = zenoh_config(&BridgeOptions {
        connect: opts.connect.clone(),
        ..BridgeOptions::default()
    })?;
    zenoh::try_init_log_from_env();
    let session = zenoh::open(config)
        .wait()
        .map_err(zerr("opening the Zenoh session"))?;
    let fleet = &opts.fleet;
    let say = |m: std::fmt::Arguments<'_>| eprintln!("paracord publish --fetch: {m}");

    // 1. Who has the table: every bridge answers; they must agree.
    let started = Instant::now();
    let info = loop {
        let replies = session
            .get(format!("paracord/{fleet}/table/info/any"))
            .target(QueryTarget::All)
            .timeout(Duration::from_secs(2))
            .wait()
            .map_err(zerr("asking for the table"))?;
        let mut infos: Vec<TableInfo> = Vec::new();
        while let Ok(reply) = replies.recv() {
            if let Ok(sample) = reply.result() {
                if let Ok(i) = serde_json::from_slice::<TableInfo>(&sample.payload().to_bytes()) {
                    infos.push(i);
                }
            }
        }
        infos.sort_by(|a, b| a.host.cmp(&b.host));
        if let Some(first) = infos.first() {
            if let Some(other) = infos.iter().find(|i| i.crc != first.crc) {
                return Err(BridgeError::Flag {
                    flag: "--fetch",
                    value: opts.file.display().to_string(),
                    why: format!(
                        "the hosts offer different tables: {} runs {:?} (CRC-32 {:08x}), {} runs {:?} (CRC-32 {:08x}); make them agree first",
                        first.host, first.scenario, first.crc, other.host, other.scenario, other.crc
                    ),
                });
            }
            break first.clone();
        }
        if started.elapsed() > opts.patience {
            return Err(BridgeError::Flag {
                flag: "--fetch",
                value: opts.file.display().to_string(),
                why: format!(
                    "no host of fleet {fleet:?} offered its table within {} s through {} (is its bridge running?)",
                    opts.patience.as_secs(),
                    opts.connect.join(", ")
                ),
            });
        }
        std::thread::sleep(Duration::from_millis(500));
    };
    say(format_args!(
        "host {} offers scenario {:?}, {} bytes, CRC-32 {:08x}",
        info.host, info.scenario, info.len, info.crc
    ));

    // 2. The chunks, appended to FILE.part; a part of another table starts over.
    let (part, part_crc) = part_paths(&opts.file);
    let io = |file: String| move |error: std::io::Error| BridgeError::File { file, error };
    let same_table =
        std::fs::read_to_string(&part_crc).is_ok_and(|t| t.trim() == format!("{:08x}", info.crc));
    let mut have = if same_table {
        std::fs::metadata(&part).map(|m| m.len()).unwrap_or(0)
    } else {
        0
    };
    if have > info.len {
        have = 0;
    }
    if have > 0 {
        say(format_args!("resuming at byte {have} of {}", info.len));
    }
    std::fs::write(&part_crc, format!("{:08x}\n", info.crc)).map_err(io(part_crc.display().to_string()))?;
    let mut out = std::fs::OpenOptions::new()
        .create(true)
        .write(true)
        .truncate(have == 0)
        .open(&part)
        .map_err(io(part.display().to_string()))?;
    out.set_len(have).map_err(io(part.display().to_string()))?;
    use std::io::Seek;
    out.seek(std::io::SeekFrom::Start(have))
        .map_err(io(part.display().to_string()))?;
    let mut failures = 0;
    while have < info.len {
        let len = CHUNK.min(info.len - have);
        let key = format!(
            "paracord/{fleet}/table/chunk/{}/{:08x}/{have}/{len}",
            info.host, info.crc
        );
        let replies = session
            .get(&key)
            .target(QueryTarget::All)
            .timeout(Duration::from_secs(5))
            .wait()
            .map_err(zerr(format!("asking for {key}")))?;
        let chunk = replies
            .recv()
            .ok()
            .and_then(|r| r.into_result().ok())
            .and_then(|s| {
                let b = s.payload().to_bytes();
                let (crc, bytes) = (b.get(..4)?, b.get(4..)?);
                let crc = u32::from_le_bytes([crc[0], crc[1], crc[2], crc[3]]);
                (bytes.len() as u64 == len && crc32fast::hash(bytes) == crc).then(|| bytes.to_vec())
            });
        match chunk {
            Some(bytes) => {
                out.write_all(&bytes).map_err(io(part.display().to_string()))?;
                have += len;
                failures = 0;
            }
            None => {
                failures += 1;
                if failures >= 5 {
                    return Err(BridgeError::Zenoh {
                        what: format!("fetching byte {have} of the table from host {}", info.host),
                        detail: "no valid answer 5 times in a row (the host left, or changed its table); run the same command again to resume".into(),
                    });
                }
            }
        }
    }
    out.flush().map_err(io(part.display().to_string()))?;
    drop(out);
    let bytes = std::fs::read(&part).map_err(io(part.display().to_string()))?;
    let crc = crc32fast::hash(&bytes);
    if crc != info.crc {
        let _ = std::fs::remove_file(&part);
        return Err(BridgeError::Zenoh {
            what: format!("fetching the table from host {}", info.host),
            detail: format!(
                "the whole table's CRC-32 is {crc:08x}, the host said {:08x}; the part was removed, run again",
                info.crc
            ),
        });
    }
    std::fs::rename(&part, &opts.file).map_err(io(opts.file.display().to_string()))?;
    let _ = std::fs::remove_file(&part_crc);
    let _ = session.close().wait();
    say(format_args!(
        "fetched {} bytes from host {} into {} (CRC-32 {:08x} checked)",
        info.len,
        info.host,
        opts.file.display(),
        info.crc
    ));
    Ok(info)
}
