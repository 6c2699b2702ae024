//! What the table publisher must not lose when it is killed: the version it
//! serves, which table that is, and the weight changes it relayed into the
//! fleet's control history. iceoryx2 keeps a service's history in the
//! publishing process, so a SIGKILLed publisher takes it along; a restarted
//! one reads this journal and serves the same table (same version) and the
//! same control history again, so executors that start later still learn
//! every weight change.
//!
//! One small JSON file per fleet under [`state_dir`] (tmpfs, like the
//! shared memory it complements), replaced atomically (written beside,
//! then renamed) whenever the version or the history changes, and removed
//! when the publisher exits cleanly (STOP, SIGTERM) or `paracord stop`
//! finds no publisher running. A journal left by a fleet of which no process
//! is alive any more is an earlier run's: the next publisher discards it.
//!
//! The simulated tracker keeps a journal too ([`TrackerState`]): where its
//! robot's body is. A killed `track-sim` cannot take its robot along (a
//! real robot stays where it stopped), so the restarted one reads where the
//! robot is instead of guessing it from the command history.

use std::path::{Path, PathBuf};

use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};

use crate::fleet::ipc::{control_kind, Control, MAX_WEIGHTS};

/// Where publisher journals live under the default iceoryx2 root.
pub const STATE_DIR: &str = "/dev/shm/paracord-state";

/// Where the journals of this process's host live: [`STATE_DIR`], or
/// `paracord-state/` inside another iceoryx2 root (`--ipc-root`), so two
/// "hosts" on one machine keep their journals apart as they keep their
/// shared memory apart.
pub fn state_dir() -> PathBuf {
    match std::env::var(crate::fleet::ipc::IPC_ROOT_ENV) {
        Ok(root) if !root.is_empty() => Path::new(&root).join("paracord-state"),
        _ => PathBuf::from(STATE_DIR),
    }
}

/// A weight change as relayed.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RelayedWeights {
    /// Its sender's sequence number.
    pub seq: u64,
    /// First stage it decides.
    pub apply_at_stage: u64,
    /// One weight per robot.
    pub weights: Vec<f64>,
}

impl RelayedWeights {
    /// The weight change a relayed control message carries.
    pub(crate) fn of(c: &Control) -> RelayedWeights {
        let count = (c.count as usize).min(MAX_WEIGHTS);
        RelayedWeights {
            seq: c.seq,
            apply_at_stage: c.apply_at_stage,
            weights: c.weights[..count].to_vec(),
        }
    }

    /// The control message that sends it again.
    pub(crate) fn control(&self) -> Control {
        let mut c = Control {
            seq: self.seq,
            apply_at_stage: self.apply_at_stage,
            kind: control_kind::WEIGHTS,
            count: self.weights.len().min(MAX_WEIGHTS) as u32,
            ..Control::default()
        };
        for (slot, w) in c.weights.iter_mut().zip(&self.weights) {
            *slot = *w;
        }
        c
    }
}

/// The publisher's state, as journaled.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PublisherState {
    /// Fleet name.
    pub fleet: String,
    /// Scenario of the table served.
    pub scenario: String,
    /// Its hash.
    pub scenario_hash: u64,
    /// Version number of the table served.
    pub version: u64,
    /// CRC-32 of that table's 64-byte header (which holds the metadata and
    /// body checksums): the same table file gives the same value.
    pub header_crc: u32,
    /// The file it was loaded from.
    pub table_path: String,
    /// Process id of the publisher that wrote this.
    pub pid: u32,
    /// Weight changes relayed, in relay order.
    pub weights: Vec<RelayedWeights>,
}

/// Where a simulated tracker's robot is, as journaled at every progress
/// report.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TrackerState {
    /// Fleet name.
    pub fleet: String,
    /// Hash of the scenario of the table it ran.
    pub scenario_hash: u64,
    /// Robot name.
    pub robot: String,
    /// Last stage finished.
    pub stage_done: u64,
    /// The cell it is at (or left, when halted between cells).
    pub cell: u32,
    /// The cell the last stage finished began from.
    pub prev_cell: u32,
    /// Process id of the tracker that wrote this.
    pub pid: u32,
}

/// Why a journal could not be read or written.
#[derive(Debug, thiserror::Error)]
pub enum JournalError {
    /// The file system refused.
    #[error("{path}: {source}")]
    Io {
        /// The journal file.
        path: String,
        /// What failed.
        source: std::io::Error,
    },
    /// The file is not a journal of this version of paracord.
    #[error("{path}: not a publisher journal ({why})")]
    Corrupt {
        /// The journal file.
        path: String,
        /// What is wrong.
        why: String,
    },
}

/// The journal file of one fleet.
pub struct Journal {
    path: PathBuf,
}

impl Journal {
    /// The journal of `fleet` (a checked fleet name) under [`state_dir`].
    pub fn of_fleet(fleet: &str) -> Journal {
        Journal::at(state_dir().join(format!("{fleet}.publisher.json")))
    }

    /// A journal at `path`.
    pub fn at(path: PathBuf) -> Journal {
        Journal { path }
    }

    /// Where it lives.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// The journal of `robot`'s simulated tracker in `fleet`: where the
    /// simulated robot's body is, so a restarted `track-sim` finds it
    /// where the killed one left it (as a real robot's tracker finds its
    /// robot where it is).
    pub fn of_tracker(fleet: &str, robot: &str) -> Journal {
        Journal::at(state_dir().join(format!("{fleet}.track.{robot}.json")))
    }

    /// The journaled state, or None when there is none.
    pub fn load<T: DeserializeOwned>(&self) -> Result<Option<T>, JournalError> {
        let text = match std::fs::read_to_string(&self.path) {
            Ok(t) => t,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
            Err(source) => return Err(self.io(source)),
        };
        serde_json::from_str(&text)
            .map(Some)
            .map_err(|e| JournalError::Corrupt {
                path: self.path.display().to_string(),
                why: e.to_string(),
            })
    }

    /// Replaces the journal with `state`, atomically: a reader (or a crash)
    /// sees the old state or the new one, never a part of either.
    pub fn save<T: Serialize>(&self, state: &T) -> Result<(), JournalError> {
        if let Some(dir) = self.path.parent() {
            std::fs::create_dir_all(dir).map_err(|e| self.io(e))?;
        }
        let text = serde_json::to_string_pretty(state).map_err(|e| JournalError::Corrupt {
            path: self.path.display().to_string(),
            why: e.to_string(),
        })?;
        let mut tmp = self.path.clone().into_os_string();
        tmp.push(format!(".{}.tmp", std::process::id()));
        let tmp = PathBuf::from(tmp);
        std::fs::write(&tmp, text).map_err(|e| self.io(e))?;
        std::fs::rename(&tmp, &self.path).map_err(|e| {
            let _ = std::fs::remove_file(&tmp);
            self.io(e)
        })
    }

    /// Removes the journal; true when there was one.
    pub fn remove(&self) -> Result<bool, JournalError> {
        match std::fs::remove_file(&self.path) {
            Ok(()) => Ok(true),
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(false),
            Err(e) => Err(self.io(e)),
        }
    }

    fn io(&self, source: std::io::Error) -> JournalError {
        JournalError::Io {
            path: self.path.display().to_string(),
            source,
        }
    }
}

/// The journals of `fleet` present under [`state_dir`], each with the role
/// of the process that keeps it (`publisher`, `track.ROBOT`).
pub fn journals_of(fleet: &str) -> Vec<(String, Journal)> {
    let Ok(dir) = std::fs::read_dir(state_dir()) else {
        return Vec::new();
    };
    let prefix = format!("{fleet}.");
    dir.flatten()
        .filter_map(|e| {
            let name = e.file_name().to_string_lossy().to_string();
            let role = name.strip_prefix(&prefix)?.strip_suffix(".json")?;
            let role = if role == "publisher" {
                role
            } else {
                role.strip_prefix("track.").map(|_| role)?
            };
            Some((role.to_string(), Journal::at(e.path())))
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn state() -> PublisherState {
        PublisherState {
            fleet: "f".into(),
            scenario: "crossing".into(),
            scenario_hash: 7,
            version: 3,
            header_crc: 0xdead_beef,
            table_path: "/tmp/t.paracord".into(),
            pid: 42,
            weights: vec![RelayedWeights {
                seq: 9,
                apply_at_stage: 5,
                weights: vec![1.0, 10.0],
            }],
        }
    }

    fn scratch(name: &str) -> Journal {
        let dir = std::env::temp_dir().join(format!("paracord-journal-{}-{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        Journal::at(dir.join("f.publisher.json"))
    }

    #[test]
    fn a_saved_state_loads_back_and_removal_is_reported_once() {
        let j = scratch("roundtrip");
        assert_eq!(j.load::<PublisherState>().unwrap(), None);
        j.save(&state()).unwrap();
        assert_eq!(j.load().unwrap(), Some(state()));
        let mut s = state();
        s.version = 4;
        j.save(&s).unwrap();
        assert_eq!(j.load::<PublisherState>().unwrap().map(|s| s.version), Some(4));
        assert!(j.remove().unwrap());
        assert!(!j.remove().unwrap());
        assert_eq!(j.load::<PublisherState>().unwrap(), None);
        let _ = std::fs::remove_dir_all(j.path().parent().unwrap());
    }

    #[test]
    fn a_damaged_journal_is_an_error_naming_the_file() {
        let j = scratch("damaged");
        j.save(&state()).unwrap();
        std::fs::write(j.path(), "{\"fleet\": \"f\", \"version\": ").unwrap();
        let e = j.load::<PublisherState>().unwrap_err().to_string();
        assert!(e.contains("f.publisher.json: not a publisher journal"), "{e}");
        let _ = std::fs::remove_dir_all(j.path().parent().unwrap());
    }

    #[test]
    fn a_relayed_weight_change_is_sent_again_as_it_came() {
        let mut c = Control {
            seq: 11,
            apply_at_stage: 6,
            kind: control_kind::WEIGHTS,
            count: 3,
            ..Control::default()
        };
        c.weights[..3].copy_from_slice(&[1.0, 2.0, 3.0]);
        let again = RelayedWeights::of(&c).control();
        assert_eq!(
            (again.seq, again.apply_at_stage, again.kind, again.count),
            (11, 6, control_kind::WEIGHTS, 3)
        );
        assert_eq!(again.weights, c.weights);
    }
}
