//! Link-time help for MuJoCo: mujoco-rs links `libmujoco.so` from `MUJOCO_DYNAMIC_LINK_DIR`
//! (see scripts/install-mujoco.sh); here we add that folder as an rpath so tests, benches and
//! binaries of this crate find the library at run time without LD_LIBRARY_PATH.
fn main() {
    println!("cargo::rerun-if-env-changed=MUJOCO_DYNAMIC_LINK_DIR");
    if let Ok(dir) = std::env::var("MUJOCO_DYNAMIC_LINK_DIR") {
        println!("cargo::rustc-link-arg=-Wl,-rpath,{dir}");
    }
}
