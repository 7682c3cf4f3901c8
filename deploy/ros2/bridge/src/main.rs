//! `zenoh-bridge-ros2dds` as handsync builds it: a zenoh runtime (router mode unless the
//! config says otherwise) with the ROS 2 / DDS plugin statically linked and required.
//!
//! Usage: `zenoh-bridge-ros2dds [-c CONFIG.json5]`. Everything else (listen/connect endpoints,
//! `plugins/ros2dds/namespace`, `domain`, allow/deny lists) is zenoh's JSON5 config; see the
//! plugin's DEFAULT_CONFIG.json5. Stops on SIGINT/SIGTERM.

use zenoh::config::Config;
use zenoh::internal::plugins::PluginsManager;
use zenoh::internal::runtime::RuntimeBuilder;

fn config() -> Result<Config, String> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let mut config = match args.as_slice() {
        [] => Config::default(),
        [flag, path] if flag == "-c" || flag == "--config" => {
            Config::from_file(path).map_err(|e| format!("{path}: {e}"))?
        }
        [v] if v == "--version" || v == "-V" => {
            println!("zenoh-bridge-ros2dds (handsync build) v1.10.2");
            std::process::exit(0);
        }
        _ => return Err("usage: zenoh-bridge-ros2dds [-c CONFIG.json5]".into()),
    };
    let set = |config: &mut Config, key: &str, value: &str| {
        config
            .insert_json5(key, value)
            .map_err(|e| format!("{key}: {e}"))
    };
    if config.get_json("plugins/ros2dds").is_err() {
        set(&mut config, "plugins/ros2dds", "{}")?;
    }
    // The plugin's publication caches (TRANSIENT_LOCAL topics) need timestamps.
    set(&mut config, "timestamping/enabled", "true")?;
    set(&mut config, "adminspace/enabled", "true")?;
    set(&mut config, "plugins_loading/enabled", "true")?;
    Ok(config)
}

#[tokio::main]
async fn main() {
    zenoh::init_log_from_env_or("info");
    let config = match config() {
        Ok(c) => c,
        Err(e) => {
            eprintln!("zenoh-bridge-ros2dds: {e}");
            std::process::exit(2);
        }
    };
    let mut plugins = PluginsManager::static_plugins_only();
    plugins.declare_static_plugin::<zenoh_plugin_ros2dds::ROS2Plugin, &str>("ros2dds", true);
    let mut runtime = match RuntimeBuilder::new(config)
        .plugins_manager(plugins)
        .build()
        .await
    {
        Ok(r) => r,
        Err(e) => {
            eprintln!("zenoh-bridge-ros2dds: cannot build the zenoh runtime: {e}");
            std::process::exit(1);
        }
    };
    if let Err(e) = runtime.start().await {
        eprintln!("zenoh-bridge-ros2dds: cannot start the zenoh runtime: {e}");
        std::process::exit(1);
    }
    println!("zenoh-bridge-ros2dds: running (zid {})", runtime.zid());
    let mut term = tokio::signal::unix::signal(tokio::signal::unix::SignalKind::terminate()).ok();
    tokio::select! {
        _ = tokio::signal::ctrl_c() => {}
        _ = async { match term.as_mut() { Some(t) => { t.recv().await; } None => std::future::pending().await } } => {}
    }
}
