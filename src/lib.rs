//! The `handsync` command: bus tools (`bus echo`, `bus ping`), the launcher (`demo`, `run`),
//! recording and replay in MCAP (`record`, `replay`), the paper's experiments (`lab`).
//!
//! Every subcommand takes the same bus options (`--hand`, `--mode`, `--connect`, `--listen`,
//! `--zenoh-config`, `--config`), layered over `HANDSYNC_*` environment variables and a TOML
//! file over the embedded default (peer mode on loopback, multicast scouting off).

pub mod dynamic;
pub mod echo;
pub mod lab;
pub mod launcher;
pub mod ping;
pub mod record;
