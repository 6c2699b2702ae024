//! Several hosts (docs/reference.md, "Several hosts"): `paracord bridge`
//! joins the shared-memory services of the fleet on its own host to the
//! other hosts' bridges over Zenoh.
//!
//! One bridge runs per host. It forwards every robot's progress (the stage
//! barrier needs all of them), the fleet's control messages (weights,
//! stop, table replacement) and pose telemetry, and never the per-stage
//! commands, which stay between a robot's executor and its tracker on their
//! own host. Nothing the executor does per stage changes: a remote robot's
//! progress arrives on its usual service, published by the bridge.
//!
//! [`wire`] is the envelope bridges exchange and [`peers`] the rules for
//! letting a peer's messages in (same table, repeats dropped), both pure and
//! always built. The Zenoh side ([`link`]) is built with the `zenoh` cargo
//! feature; without it `paracord bridge` says how to get it.
//!
//! This layer sits on [`crate::fleet`], beside [`crate::ros`].

#[cfg(feature = "zenoh")]
mod link;
pub mod peers;
#[cfg(feature = "zenoh")]
pub mod table_share;
pub mod wire;

use std::path::PathBuf;

pub use crate::fleet::hosts::{BridgeReport, Counts, Dropped, PeerReport};
use crate::fleet::ipc::{FleetNameError, IpcError};

/// How a bridge is started.
#[derive(Clone, Debug, Default)]
pub struct BridgeOptions {
    /// Fleet name.
    pub fleet: String,
    /// This host's name, as the other hosts see it.
    pub host: String,
    /// Zenoh endpoints to listen on (`tcp/IP:PORT`).
    pub listen: Vec<String>,
    /// Zenoh endpoints of other hosts' bridges to connect to.
    pub connect: Vec<String>,
    /// A Zenoh configuration file (JSON5) to start from.
    pub zenoh_config: Option<PathBuf>,
    /// Write the bridge's counts here as JSON when it exits.
    pub report: Option<PathBuf>,
    /// Fault injection: `(stage, ms)`, once a robot of this host has
    /// finished `stage`, drop everything sent and received for `ms`
    /// milliseconds, as if the host's link were cut.
    pub cut: Option<(u64, u64)>,
}

/// Why a bridge could not run.
#[derive(Debug, thiserror::Error)]
pub enum BridgeError {
    /// This binary was built without the `zenoh` feature.
    #[error(
        "this paracord was built without Zenoh; build it with `cargo build --release --features zenoh` (or run `cargo run --release --features zenoh -- {command} ...`)"
    )]
    NotBuilt {
        /// The command asked for.
        command: &'static str,
    },
    /// Shared-memory failure.
    #[error(transparent)]
    Ipc(#[from] IpcError),
    /// The fleet name is unusable.
    #[error(transparent)]
    BadFleet(#[from] FleetNameError),
    /// A flag's value is unusable.
    #[error("{flag} {value}: {why}")]
    Flag {
        /// The flag.
        flag: &'static str,
        /// Its value.
        value: String,
        /// What is wrong.
        why: String,
    },
    /// Zenoh failed.
    #[error("{what}: {detail}")]
    Zenoh {
        /// What the bridge was doing.
        what: String,
        /// Zenoh's error.
        detail: String,
    },
    /// A file could not be read or written.
    #[error("{file}: {error}")]
    File {
        /// The file.
        file: String,
        /// Why.
        error: std::io::Error,
    },
    /// The report file could not be written.
    #[error("writing the bridge report {file}: {error}")]
    Report {
        /// The file.
        file: String,
        /// Why.
        error: std::io::Error,
    },
}

/// Checks the options that need no Zenoh: fleet, host and endpoint forms.
pub fn check_options(opts: &BridgeOptions) -> Result<(), BridgeError> {
    crate::fleet::ipc::check_fleet_name(&opts.fleet)?;
    wire::check_host_name(&opts.host).map_err(|why| BridgeError::Flag {
        flag: "--host",
        value: opts.host.clone(),
        why: why.to_string(),
    })?;
    check_endpoints("--listen", &opts.listen)?;
    check_endpoints("--connect", &opts.connect)?;
    if opts.listen.is_empty() && opts.connect.is_empty() && opts.zenoh_config.is_none() {
        return Err(BridgeError::Flag {
            flag: "--listen/--connect",
            value: "(none)".into(),
            why: "give this host an endpoint to listen on (--listen tcp/0.0.0.0:7447), another host's to connect to (--connect tcp/10.0.0.2:7447), or a --zenoh-config".into(),
        });
    }
    Ok(())
}

/// Checks a `tcp/IP:PORT` endpoint (the one transport built in).
pub fn check_endpoint(e: &str) -> Result<(), EndpointError> {
    let Some(addr) = e.strip_prefix("tcp/") else {
        return Err(EndpointError::NotTcp);
    };
    addr.parse::<std::net::SocketAddr>()
        .map(|_| ())
        .map_err(|_| EndpointError::NotIpPort(addr.to_string()))
}

/// Checks the endpoints given with `flag`; the error names the first bad one.
pub fn check_endpoints(flag: &'static str, list: &[String]) -> Result<(), BridgeError> {
    for e in list {
        check_endpoint(e).map_err(|why| BridgeError::Flag {
            flag,
            value: e.clone(),
            why: why.to_string(),
        })?;
    }
    Ok(())
}

/// Why an endpoint is unusable.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum EndpointError {
    /// Another transport than TCP.
    #[error("expected tcp/IP:PORT (the TCP transport is the one built in), e.g. tcp/127.0.0.1:7447")]
    NotTcp,
    /// After `tcp/`, not an IP address and port.
    #[error("{0:?} is not IP:PORT, e.g. tcp/127.0.0.1:7447 or tcp/[::1]:7447")]
    NotIpPort(String),
}

/// Runs the bridge until STOP or a termination signal; returns its counts.
#[cfg(feature = "zenoh")]
pub fn run(opts: &BridgeOptions) -> Result<BridgeReport, BridgeError> {
    check_options(opts)?;
    let report = link::run(opts)?;
    if let Some(path) = &opts.report {
        let text = serde_json::to_string_pretty(&report).unwrap_or_default();
        std::fs::write(path, text + "\n").map_err(|error| BridgeError::Report {
            file: path.display().to_string(),
            error,
        })?;
    }
    Ok(report)
}

/// How `publish --fetch` fetches a table.
#[derive(Clone, Debug)]
pub struct FetchOptions {
    /// Fleet name.
    pub fleet: String,
    /// Where the table goes (`FILE.part` while it is fetched).
    pub file: PathBuf,
    /// Bridges to ask (`tcp/IP:PORT`).
    pub connect: Vec<String>,
    /// Give up after this long without a host that offers the table.
    pub patience: std::time::Duration,
}

/// Fetches the fleet's table over Zenoh from a host whose bridge serves it
/// (chunked, CRC-checked, resumable from `FILE.part`).
#[cfg(feature = "zenoh")]
pub fn fetch(opts: &FetchOptions) -> Result<(), BridgeError> {
    table_share::fetch(opts).map(|_| ())
}

/// Without the `zenoh` feature: says how to get it.
#[cfg(not(feature = "zenoh"))]
pub fn fetch(_opts: &FetchOptions) -> Result<(), BridgeError> {
    Err(BridgeError::NotBuilt {
        command: "publish --fetch",
    })
}

/// Without the `zenoh` feature: says how to get it.
#[cfg(not(feature = "zenoh"))]
pub fn run(opts: &BridgeOptions) -> Result<BridgeReport, BridgeError> {
    check_options(opts)?;
    Err(BridgeError::NotBuilt { command: "bridge" })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn endpoints_must_be_tcp_ip_port() {
        assert!(check_endpoint("tcp/127.0.0.1:7447").is_ok());
        assert!(check_endpoint("tcp/[::1]:7447").is_ok());
        assert!(check_endpoint("udp/127.0.0.1:7447")
            .unwrap_err()
            .to_string()
            .contains("tcp/IP:PORT"));
        assert!(check_endpoint("tcp/localhost:7447")
            .unwrap_err()
            .to_string()
            .contains("not IP:PORT"));
        let none = BridgeOptions {
            fleet: "f".into(),
            host: "a".into(),
            ..BridgeOptions::default()
        };
        assert!(check_options(&none)
            .unwrap_err()
            .to_string()
            .contains("--listen/--connect"));
        let bad = BridgeOptions {
            host: "a/b".into(),
            listen: vec!["tcp/127.0.0.1:1".into()],
            ..none
        };
        assert!(check_options(&bad)
            .unwrap_err()
            .to_string()
            .starts_with("--host a/b"));
    }
}
