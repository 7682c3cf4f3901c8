//! Session configuration, layered: embedded default → file → environment → command line.
//!
//! The embedded default is what `handsync demo` uses: every service in **peer** mode on
//! loopback only, multicast scouting off, each peer listening on an ephemeral loopback port and
//! connecting to the launcher's rendezvous endpoint [`DEFAULT_RENDEZVOUS`]; gossip over that
//! connection lets the peers find each other and mesh directly.
//!
//! A deployment instead points services at a router (`mode = "client"`,
//! `connect = ["tcp/router-host:7447"]`) or gives a full zenoh JSON5 config file
//! (`zenoh_config`), on top of which only the fields set explicitly in a layer are applied.

use crate::error::{BusError, BusResult};
use serde::Deserialize;
use std::path::{Path, PathBuf};

/// The loopback endpoint that the launcher listens on and every default peer connects to.
pub const DEFAULT_RENDEZVOUS: &str = "tcp/127.0.0.1:7447";
/// Where a default peer listens itself (an ephemeral loopback port).
pub const DEFAULT_LISTEN: &str = "tcp/127.0.0.1:0";
/// The hand a service serves unless told otherwise.
pub const DEFAULT_HAND: &str = "left";

/// zenoh's roles.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Mode {
    /// Meshes with other peers directly.
    Peer,
    /// Talks to the system through one router.
    Client,
    /// Routes for others (what `zenohd` is).
    Router,
}

impl Mode {
    fn as_str(self) -> &'static str {
        match self {
            Mode::Peer => "peer",
            Mode::Client => "client",
            Mode::Router => "router",
        }
    }
}

impl std::str::FromStr for Mode {
    type Err = BusError;
    fn from_str(s: &str) -> BusResult<Self> {
        match s.trim().to_ascii_lowercase().as_str() {
            "peer" => Ok(Mode::Peer),
            "client" => Ok(Mode::Client),
            "router" => Ok(Mode::Router),
            other => Err(BusError::Config(format!(
                "mode {other:?}: expected peer, client or router"
            ))),
        }
    }
}

/// One configuration layer; `None` means "not set here, keep what the layer below says".
#[derive(Debug, Clone, Default, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BusLayer {
    /// Hand this service serves (`handsync/<hand>/...`).
    pub hand: Option<String>,
    /// zenoh mode.
    pub mode: Option<Mode>,
    /// Endpoints to connect to, e.g. `tcp/10.0.0.2:7447`.
    pub connect: Option<Vec<String>>,
    /// Endpoints to listen on.
    pub listen: Option<Vec<String>>,
    /// Multicast scouting (off by default: loopback-only and explicit endpoints).
    pub multicast_scouting: Option<bool>,
    /// A zenoh JSON5 config file used as the base (TLS, authentication, access control...).
    pub zenoh_config: Option<PathBuf>,
    /// Largest message this session accepts, bytes (zenoh's
    /// `transport/link/rx/max_message_size`; default [`DEFAULT_MAX_MESSAGE_SIZE`]). A larger
    /// one is dropped by zenoh's defragmentation before any handsync code sees it.
    pub max_message_size: Option<usize>,
}

impl BusLayer {
    /// Fields set in `over` replace those of `self`.
    pub fn merge(mut self, over: BusLayer) -> BusLayer {
        macro_rules! take {
            ($($f:ident),*) => { $( if over.$f.is_some() { self.$f = over.$f; } )* };
        }
        take!(
            hand,
            mode,
            connect,
            listen,
            multicast_scouting,
            zenoh_config,
            max_message_size
        );
        self
    }

    /// Reads a handsync TOML file: top-level `hand` and a `[bus]` table with the other fields.
    pub fn from_toml_file(path: &Path) -> BusResult<BusLayer> {
        let text = std::fs::read_to_string(path)
            .map_err(|e| BusError::Config(format!("reading {}: {e}", path.display())))?;
        Self::from_toml_str(&text).map_err(|e| BusError::Config(format!("{}: {e}", path.display())))
    }

    /// Parses the TOML form (see [`BusLayer::from_toml_file`]).
    pub fn from_toml_str(text: &str) -> BusResult<BusLayer> {
        #[derive(Deserialize)]
        struct File {
            hand: Option<String>,
            #[serde(default)]
            bus: BusLayer,
        }
        let f: File = toml::from_str(text).map_err(|e| BusError::Config(e.to_string()))?;
        let mut layer = f.bus;
        if f.hand.is_some() {
            layer.hand = f.hand;
        }
        Ok(layer)
    }

    /// The environment layer: `HANDSYNC_HAND`, `HANDSYNC_ZENOH_MODE`,
    /// `HANDSYNC_ZENOH_CONNECT` / `HANDSYNC_ZENOH_LISTEN` (comma-separated endpoints),
    /// `HANDSYNC_ZENOH_MULTICAST` (true/false), `HANDSYNC_ZENOH_CONFIG` (path),
    /// `HANDSYNC_ZENOH_MAX_MESSAGE_SIZE` (bytes).
    pub fn from_env_with(get: impl Fn(&str) -> Option<String>) -> BusResult<BusLayer> {
        let list = |v: String| -> Vec<String> {
            v.split(',')
                .map(str::trim)
                .filter(|s| !s.is_empty())
                .map(String::from)
                .collect()
        };
        Ok(BusLayer {
            hand: get("HANDSYNC_HAND"),
            mode: get("HANDSYNC_ZENOH_MODE").map(|m| m.parse()).transpose()?,
            connect: get("HANDSYNC_ZENOH_CONNECT").map(list),
            listen: get("HANDSYNC_ZENOH_LISTEN").map(list),
            multicast_scouting: get("HANDSYNC_ZENOH_MULTICAST")
                .map(|v| match v.trim() {
                    "1" | "true" | "on" => Ok(true),
                    "0" | "false" | "off" => Ok(false),
                    o => Err(BusError::Config(format!(
                        "HANDSYNC_ZENOH_MULTICAST={o:?}: expected true/false"
                    ))),
                })
                .transpose()?,
            zenoh_config: get("HANDSYNC_ZENOH_CONFIG").map(PathBuf::from),
            max_message_size: get("HANDSYNC_ZENOH_MAX_MESSAGE_SIZE")
                .map(|v| {
                    v.trim().parse::<usize>().map_err(|_| {
                        BusError::Config(format!(
                            "HANDSYNC_ZENOH_MAX_MESSAGE_SIZE={v:?}: expected a number of bytes"
                        ))
                    })
                })
                .transpose()?,
        })
    }

    /// The process environment as a layer.
    pub fn from_env() -> BusResult<BusLayer> {
        Self::from_env_with(|k| std::env::var(k).ok())
    }
}

/// A resolved configuration: what a service opens its session with.
#[derive(Debug, Clone, PartialEq)]
pub struct BusConfig {
    /// Hand served.
    pub hand: String,
    /// The merged layers (embedded default not yet applied).
    pub layer: BusLayer,
}

impl BusConfig {
    /// The embedded default alone (peer, loopback, multicast off).
    pub fn embedded_default() -> BusConfig {
        BusConfig {
            hand: DEFAULT_HAND.into(),
            layer: BusLayer::default(),
        }
    }

    /// Layers: embedded default → `file` (if any, else `HANDSYNC_CONFIG` if set) → environment
    /// → `cli`.
    pub fn load(file: Option<&Path>, cli: BusLayer) -> BusResult<BusConfig> {
        let env_file = std::env::var_os("HANDSYNC_CONFIG").map(PathBuf::from);
        let file_layer = match file.map(Path::to_path_buf).or(env_file) {
            Some(p) => BusLayer::from_toml_file(&p)?,
            None => BusLayer::default(),
        };
        Self::from_layers(file_layer, BusLayer::from_env()?, cli)
    }

    /// Merges explicit layers (lowest first); used by [`BusConfig::load`] and by tests.
    pub fn from_layers(file: BusLayer, env: BusLayer, cli: BusLayer) -> BusResult<BusConfig> {
        let layer = file.merge(env).merge(cli);
        let hand = layer.hand.clone().unwrap_or_else(|| DEFAULT_HAND.into());
        crate::keys::check_part(&hand)?;
        Ok(BusConfig { hand, layer })
    }

    /// Builds the zenoh configuration. Without a zenoh config file, unset fields take the
    /// embedded default; with one, only the fields set in some layer override the file.
    pub fn to_zenoh(&self) -> BusResult<zenoh::Config> {
        let l = &self.layer;
        let (mut cfg, defaults) = match &l.zenoh_config {
            Some(p) => (
                zenoh::Config::from_file(p)
                    .map_err(|e| BusError::Config(format!("zenoh config {}: {e}", p.display())))?,
                false,
            ),
            None => (zenoh::Config::default(), true),
        };
        let mode = l.mode.or(defaults.then_some(Mode::Peer));
        let connect = l
            .connect
            .clone()
            .or(defaults.then(|| vec![DEFAULT_RENDEZVOUS.to_string()]));
        let listen = l.listen.clone().or(defaults.then(|| match mode {
            Some(Mode::Client) => vec![],
            _ => vec![DEFAULT_LISTEN.to_string()],
        }));
        let multicast = l.multicast_scouting.or(defaults.then_some(false));
        let set = |cfg: &mut zenoh::Config, key: &str, json: String| {
            cfg.insert_json5(key, &json)
                .map_err(|e| BusError::Config(format!("{key} = {json}: {e}")))
        };
        if let Some(m) = mode {
            set(&mut cfg, "mode", format!("\"{}\"", m.as_str()))?;
        }
        if let Some(c) = connect {
            set(&mut cfg, "connect/endpoints", json_list(&c))?;
        }
        if let Some(ls) = listen {
            set(&mut cfg, "listen/endpoints", json_list(&ls))?;
        }
        if let Some(m) = multicast {
            set(&mut cfg, "scouting/multicast/enabled", m.to_string())?;
        }
        // zenoh's own default (1 GiB) is never used: a peer could make every session buffer
        // that much per message. A zenoh config file's own lower or higher value stands.
        let max = match l.max_message_size {
            Some(n) => Some(n),
            None if cfg
                .get_json("transport/link/rx/max_message_size")
                .ok()
                .and_then(|v| v.trim().parse::<usize>().ok())
                .is_none_or(|v| v == ZENOH_MAX_MESSAGE_SIZE) =>
            {
                Some(DEFAULT_MAX_MESSAGE_SIZE)
            }
            None => None,
        };
        if let Some(n) = max {
            check_max_message_size(n)?;
            set(
                &mut cfg,
                "transport/link/rx/max_message_size",
                n.to_string(),
            )?;
        }
        Ok(cfg)
    }
}

/// The largest message a session accepts unless configured otherwise: 32 MiB, room for the
/// largest segmentation job the segmenter takes (its samples × dim cap) with its framing.
pub const DEFAULT_MAX_MESSAGE_SIZE: usize = 32 << 20;
/// zenoh's own default, 1 GiB.
const ZENOH_MAX_MESSAGE_SIZE: usize = 1 << 30;
/// The smallest configurable maximum: below it the joint states' neighbours (tactile frames,
/// telemetry, plans) would not fit.
pub const MIN_MAX_MESSAGE_SIZE: usize = 64 << 10;

fn check_max_message_size(n: usize) -> BusResult<()> {
    if !(MIN_MAX_MESSAGE_SIZE..=ZENOH_MAX_MESSAGE_SIZE).contains(&n) {
        return Err(BusError::Config(format!(
            "max_message_size {n} bytes: must be within {MIN_MAX_MESSAGE_SIZE}..={ZENOH_MAX_MESSAGE_SIZE}"
        )));
    }
    Ok(())
}

fn json_list(items: &[String]) -> String {
    serde_json::to_string(items).unwrap_or_else(|_| "[]".into())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn layers_override_in_order() {
        let file = BusLayer::from_toml_str(
            "hand = \"right\"\n[bus]\nmode = \"client\"\nconnect = [\"tcp/10.0.0.1:7447\"]\n",
        )
        .unwrap();
        let env = BusLayer::from_env_with(|k| {
            (k == "HANDSYNC_ZENOH_CONNECT").then(|| "tcp/10.0.0.2:7447, tcp/10.0.0.3:7447".into())
        })
        .unwrap();
        let cli = BusLayer {
            hand: Some("left".into()),
            ..Default::default()
        };
        let c = BusConfig::from_layers(file, env, cli).unwrap();
        assert_eq!(c.hand, "left");
        assert_eq!(c.layer.mode, Some(Mode::Client));
        assert_eq!(
            c.layer.connect.as_deref(),
            Some(
                &[
                    "tcp/10.0.0.2:7447".to_string(),
                    "tcp/10.0.0.3:7447".to_string()
                ][..]
            )
        );
    }

    #[test]
    fn embedded_default_is_loopback_peer_without_multicast() {
        let z = BusConfig::embedded_default().to_zenoh().unwrap();
        assert_eq!(z.get_json("mode").unwrap(), "\"peer\"");
        assert_eq!(z.get_json("scouting/multicast/enabled").unwrap(), "false");
        assert!(
            z.get_json("connect/endpoints")
                .unwrap()
                .contains("127.0.0.1:7447")
        );
        assert!(
            z.get_json("listen/endpoints")
                .unwrap()
                .contains("127.0.0.1:0")
        );
    }

    #[test]
    fn bad_values_are_clear_errors() {
        assert!(BusLayer::from_toml_str("[bus]\nmode = \"hub\"\n").is_err());
        assert!(BusLayer::from_toml_str("[bus]\nbogus = 1\n").is_err());
        assert!(
            BusLayer::from_env_with(|k| (k == "HANDSYNC_ZENOH_MODE").then(|| "x".into())).is_err()
        );
        let bad_hand = BusLayer {
            hand: Some("a/b".into()),
            ..Default::default()
        };
        assert!(
            BusConfig::from_layers(BusLayer::default(), BusLayer::default(), bad_hand).is_err()
        );
    }
}
