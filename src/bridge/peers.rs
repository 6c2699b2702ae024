//! What a bridge knows of the other hosts, and which of their messages it
//! lets into its own host: a pure state machine (no clock read, no I/O), so
//! its rules are tested on their own.
//!
//! - **Same table.** A message is let in only when its envelope names this
//!   host's table (scenario hash and CRC-32 of the table bytes). A host with
//!   another table is refused, named with both tables, once per change; its
//!   messages are dropped, so this host's executors never see its robots'
//!   progress and hold at the barrier rather than move with them.
//! - **Idempotent.** A progress report identical to the last one let in for
//!   its robot, and a control message already let in, are dropped: bridges
//!   re-send their state every second (a host that was cut off or joined
//!   late catches up), and the repeats must not reach the executors as new
//!   messages. Anything else is let in; the executors' own checks order
//!   reports by stage and ignore stale ones.

use std::collections::{BTreeMap, VecDeque};
use std::time::Duration;

use crate::bridge::wire::{Body, Envelope, Hello};
use crate::fleet::ipc::{Control, Progress, MAX_STAGE};

/// The table this host runs, as bridges compare them.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct TableId {
    /// Scenario name (for messages).
    pub scenario: String,
    /// Scenario hash.
    pub scenario_hash: u64,
    /// CRC-32 of the whole table (or table set) bytes.
    pub crc: u32,
    /// Publisher's version number.
    pub version: u64,
    /// Bytes.
    pub len: u64,
}

impl std::fmt::Display for TableId {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "scenario {:?} (hash {:016x}), table CRC-32 {:08x}, {} bytes",
            self.scenario, self.scenario_hash, self.crc, self.len
        )
    }
}

/// What the bridge should do with a received envelope.
#[derive(Debug, PartialEq)]
pub enum Verdict {
    /// Publish it on this host.
    Publish,
    /// A repeat of what was already published.
    Repeat,
    /// From a host whose table is not this host's.
    ForeignTable,
    /// Names a robot the table does not have, or a stage past [`MAX_STAGE`].
    Invalid,
    /// A hello: bookkeeping only.
    Hello,
}

/// A line worth logging, returned when something about a host changed.
#[derive(Debug, PartialEq)]
pub enum PeerNote {
    /// A host with this host's table was heard for the first time (or again, after silence).
    Joined {
        /// Its name.
        host: String,
        /// Robots it reports for.
        robots: Vec<String>,
    },
    /// A host with another table.
    Refused {
        /// Its name.
        host: String,
        /// Its table.
        theirs: String,
        /// Ours.
        ours: String,
    },
    /// A host not heard from for [`Peers::SILENT`].
    Silent {
        /// Its name.
        host: String,
    },
}

impl std::fmt::Display for PeerNote {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            PeerNote::Joined { host, robots } => write!(
                f,
                "host {host} joined with the same table (robots: {})",
                if robots.is_empty() {
                    "none yet".to_string()
                } else {
                    robots.join(", ")
                }
            ),
            PeerNote::Refused { host, theirs, ours } => write!(
                f,
                "host {host} refused: it runs {theirs}, this host runs {ours}; its messages are dropped (its robots' progress never reaches this host's executors, which hold) until both run the same table"
            ),
            PeerNote::Silent { host } => write!(
                f,
                "host {host} silent for {} s (link lost?); robots here hold at the next stage boundary that needs its robots",
                Peers::SILENT.as_secs()
            ),
        }
    }
}

struct Peer {
    /// Whether it runs this host's table; `None` until first judged.
    agreed: Option<bool>,
    last_heard: Duration,
    silent: bool,
    robots: Vec<String>,
}

/// Recently let-in control messages remembered, to drop their repeats.
const CONTROLS_KEPT: usize = 64;

/// The bridge's view of the other hosts.
pub struct Peers {
    ours: TableId,
    names: Vec<String>,
    peers: BTreeMap<String, Peer>,
    last_progress: Vec<Option<Progress>>,
    controls: VecDeque<Control>,
}

impl Peers {
    /// A host silent this long is reported (once) as silent.
    pub const SILENT: Duration = Duration::from_secs(3);

    /// For a host running `ours`, whose table lists `names` (fleet order).
    pub fn new(ours: TableId, names: Vec<String>) -> Peers {
        Peers {
            last_progress: vec![None; names.len()],
            ours,
            names,
            peers: BTreeMap::new(),
            controls: VecDeque::new(),
        }
    }

    /// This host's table.
    pub fn ours(&self) -> &TableId {
        &self.ours
    }

    /// A new table on this host (a replacement version): hosts are judged
    /// against it from now on.
    pub fn set_ours(&mut self, ours: TableId) {
        self.ours = ours;
        for p in self.peers.values_mut() {
            p.agreed = None;
        }
    }

    /// Hosts heard, with whether they run this host's table.
    pub fn hosts(&self) -> Vec<(String, bool, Vec<String>)> {
        self.peers
            .iter()
            .map(|(h, p)| (h.clone(), p.agreed == Some(true), p.robots.clone()))
            .collect()
    }

    /// The fleet index of robot `name`.
    pub fn robot_index(&self, name: &str) -> Option<usize> {
        self.names.iter().position(|n| n == name)
    }

    /// Judges envelope `e` about robot `robot` (the name in its key; `None`
    /// for control and hello) received at `now`; notes go to `note`.
    pub fn judge(
        &mut self,
        e: &Envelope,
        robot: Option<&str>,
        now: Duration,
        note: &mut impl FnMut(PeerNote),
    ) -> Verdict {
        let same = e.scenario_hash == self.ours.scenario_hash && e.table_crc == self.ours.crc;
        let peer = self.peers.entry(e.host.clone()).or_insert(Peer {
            agreed: None,
            last_heard: now,
            silent: false,
            robots: Vec::new(),
        });
        let back = peer.silent;
        peer.last_heard = now;
        peer.silent = false;
        if let Body::Hello(Hello { robots, .. }) = &e.body {
            peer.robots = robots.clone();
        }
        if peer.agreed != Some(same) || (same && back) {
            peer.agreed = Some(same);
            if same {
                note(PeerNote::Joined {
                    host: e.host.clone(),
                    robots: peer.robots.clone(),
                });
            } else {
                let theirs = match &e.body {
                    Body::Hello(h) => TableId {
                        scenario: h.scenario.clone(),
                        scenario_hash: e.scenario_hash,
                        crc: e.table_crc,
                        version: h.table_version,
                        len: h.table_len,
                    }
                    .to_string(),
                    _ => format!(
                        "the table of scenario hash {:016x}, CRC-32 {:08x}",
                        e.scenario_hash, e.table_crc
                    ),
                };
                note(PeerNote::Refused {
                    host: e.host.clone(),
                    theirs,
                    ours: self.ours.to_string(),
                });
            }
        }
        if !same {
            return Verdict::ForeignTable;
        }
        match &e.body {
            Body::Hello(_) => Verdict::Hello,
            Body::Progress(p) => {
                let Some(i) = robot.and_then(|r| self.robot_index(r)) else {
                    return Verdict::Invalid;
                };
                if p.stage_done > MAX_STAGE {
                    return Verdict::Invalid;
                }
                if self.last_progress[i].as_ref() == Some(p) {
                    return Verdict::Repeat;
                }
                self.last_progress[i] = Some(*p);
                Verdict::Publish
            }
            Body::Pose(p) => {
                if robot.and_then(|r| self.robot_index(r)).is_none() || p.stage > MAX_STAGE {
                    return Verdict::Invalid;
                }
                Verdict::Publish
            }
            Body::Control(c) => {
                if self.controls.contains(c) {
                    return Verdict::Repeat;
                }
                if self.controls.len() >= CONTROLS_KEPT {
                    self.controls.pop_front();
                }
                self.controls.push_back(**c);
                Verdict::Publish
            }
        }
    }

    /// Marks `robot`'s progress `p` as already on this host (it came from
    /// this host's own tracker), so a peer's echo of it is a repeat.
    pub fn seen_here(&mut self, robot: usize, p: &Progress) {
        if let Some(slot) = self.last_progress.get_mut(robot) {
            *slot = Some(*p);
        }
    }

    /// Marks control message `c` as already on this host.
    pub fn control_here(&mut self, c: &Control) {
        if !self.controls.contains(c) {
            if self.controls.len() >= CONTROLS_KEPT {
                self.controls.pop_front();
            }
            self.controls.push_back(*c);
        }
    }

    /// Hosts silent since [`Self::SILENT`] before `now`, reported once each.
    pub fn tick(&mut self, now: Duration, note: &mut impl FnMut(PeerNote)) {
        for (host, p) in &mut self.peers {
            if p.agreed == Some(true) && !p.silent && now.saturating_sub(p.last_heard) >= Self::SILENT {
                p.silent = true;
                note(PeerNote::Silent { host: host.clone() });
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ours() -> TableId {
        TableId {
            scenario: "crossing".into(),
            scenario_hash: 0xabc,
            crc: 0x1234,
            version: 1,
            len: 4096,
        }
    }

    fn env(host: &str, crc: u32, body: Body) -> Envelope {
        Envelope {
            host: host.into(),
            scenario_hash: 0xabc,
            table_crc: crc,
            body,
        }
    }

    fn progress(stage: u64) -> Body {
        Body::Progress(Progress {
            stage_done: stage,
            robot: 1,
            cell: stage as u32,
            ..Progress::default()
        })
    }

    #[test]
    fn a_host_with_the_same_table_is_let_in_and_its_repeats_are_dropped() {
        let mut p = Peers::new(ours(), vec!["east".into(), "north".into()]);
        let mut notes = Vec::new();
        let t = Duration::from_secs(1);
        assert_eq!(
            p.judge(&env("b", 0x1234, progress(3)), Some("north"), t, &mut |n| notes
                .push(n)),
            Verdict::Publish
        );
        assert!(matches!(&notes[..], [PeerNote::Joined { host, .. }] if host == "b"));
        assert_eq!(
            p.judge(&env("c", 0x1234, progress(3)), Some("north"), t, &mut |n| notes
                .push(n)),
            Verdict::Repeat,
            "the same report relayed by another host"
        );
        assert_eq!(
            p.judge(&env("b", 0x1234, progress(4)), Some("north"), t, &mut |_| {}),
            Verdict::Publish
        );
        assert_eq!(
            p.judge(&env("b", 0x1234, progress(4)), Some("west"), t, &mut |_| {}),
            Verdict::Invalid
        );
        let stop = Body::Control(Box::new(Control {
            seq: 9,
            kind: 2,
            ..Control::default()
        }));
        assert_eq!(
            p.judge(&env("b", 0x1234, stop.clone()), None, t, &mut |_| {}),
            Verdict::Publish
        );
        assert_eq!(
            p.judge(&env("c", 0x1234, stop), None, t, &mut |_| {}),
            Verdict::Repeat
        );
    }

    #[test]
    fn a_host_with_another_table_is_refused_naming_both_and_never_let_in() {
        let mut p = Peers::new(ours(), vec!["east".into(), "north".into()]);
        let mut notes = Vec::new();
        let t = Duration::from_secs(1);
        let hello = Body::Hello(Hello {
            table_version: 1,
            table_len: 999,
            scenario: "other".into(),
            robots: vec!["north".into()],
        });
        assert_eq!(
            p.judge(&env("b", 0x9999, hello), None, t, &mut |n| notes.push(n)),
            Verdict::ForeignTable
        );
        assert_eq!(
            p.judge(&env("b", 0x9999, progress(1)), Some("north"), t, &mut |n| notes
                .push(n)),
            Verdict::ForeignTable
        );
        assert_eq!(notes.len(), 1, "refused once, not per message: {notes:?}");
        let line = notes[0].to_string();
        assert!(line.contains("host b refused"), "{line}");
        assert!(
            line.contains("\"other\"") && line.contains("00009999"),
            "theirs: {line}"
        );
        assert!(
            line.contains("\"crossing\"") && line.contains("00001234"),
            "ours: {line}"
        );
        // The same host with our table is let in from then on.
        assert_eq!(
            p.judge(&env("b", 0x1234, progress(1)), Some("north"), t, &mut |n| notes
                .push(n)),
            Verdict::Publish
        );
        assert!(matches!(notes.last(), Some(PeerNote::Joined { .. })));
    }

    #[test]
    fn our_own_reports_are_repeats_when_echoed_and_silence_is_reported_once() {
        let mut p = Peers::new(ours(), vec!["east".into(), "north".into()]);
        let Body::Progress(mine) = progress(2) else {
            unreachable!()
        };
        p.seen_here(1, &mine);
        let t = Duration::from_secs(1);
        assert_eq!(
            p.judge(&env("b", 0x1234, progress(2)), Some("north"), t, &mut |_| {}),
            Verdict::Repeat
        );
        let mut notes = Vec::new();
        p.tick(t + Duration::from_secs(1), &mut |n| notes.push(n));
        assert!(notes.is_empty());
        p.tick(t + Peers::SILENT, &mut |n| notes.push(n));
        p.tick(t + Peers::SILENT * 2, &mut |n| notes.push(n));
        assert!(
            matches!(&notes[..], [PeerNote::Silent { host }] if host == "b"),
            "{notes:?}"
        );
        // Heard again: joined again.
        p.judge(&env("b", 0x1234, progress(5)), Some("north"), t * 9, &mut |n| {
            notes.push(n)
        });
        assert!(matches!(notes.last(), Some(PeerNote::Joined { .. })));
    }
}
