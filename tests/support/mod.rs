//! What the cross-service tests share: where the service binaries are, a free loopback
//! endpoint and a service's command linked to its peers.

use std::path::{Path, PathBuf};

/// `handsync-<name>` beside `handsync` (`cargo test --workspace` builds them all), or in
/// `HANDSYNC_BIN_DIR` (e.g. target/release) as for the launcher; `None` when it is not built.
pub fn service(name: &str) -> Option<PathBuf> {
    let dir = std::env::var_os("HANDSYNC_BIN_DIR").map_or_else(
        || {
            Path::new(env!("CARGO_BIN_EXE_handsync"))
                .parent()
                .unwrap()
                .to_path_buf()
        },
        PathBuf::from,
    );
    let p = dir.join(format!("handsync-{name}"));
    p.exists().then_some(p)
}

/// `tcp/127.0.0.1:<a free port>`.
pub fn endpoint() -> String {
    format!(
        "tcp/127.0.0.1:{}",
        handsync_bus::testing::free_port().unwrap()
    )
}

/// `bin` for hand `left` as a [`ServiceProcess`](handsync_bus::testing::ServiceProcess)
/// command, listening on `listen` and linked to every endpoint in `connect` (peers do not
/// route for each other, so each links to every peer it exchanges data with), then `args`.
pub fn linked(
    bin: &Path,
    listen: &str,
    connect: &[&str],
    args: &[&str],
) -> tokio::process::Command {
    let mut c = handsync_bus::testing::ServiceProcess::command(bin);
    c.args(["--hand", "left", "--listen", listen]);
    for e in connect {
        c.args(["--connect", e]);
    }
    c.args(args);
    c
}
