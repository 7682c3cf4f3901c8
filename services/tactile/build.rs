//! Writes an rpath to libtorch's lib directory into every binary of this crate (service, tests,
//! benches), so running them needs no LD_LIBRARY_PATH. torch-sys itself finds libtorch through
//! the same `LIBTORCH` variable (set in the workspace's .cargo/config.toml [env], pointing at
//! `.deps/torch/torch` from services/tactile/scripts/install-libtorch.sh).
fn main() {
    println!("cargo:rerun-if-env-changed=LIBTORCH");
    if let Ok(libtorch) = std::env::var("LIBTORCH") {
        let lib = std::path::Path::new(&libtorch).join("lib");
        println!("cargo:rustc-link-arg=-Wl,-rpath,{}", lib.display());
        // libtorch_cuda.so (pulled in by libtorch.so) needs the CUDA runtime and CUPTI from the
        // nvidia-* wheels installed next to torch; point the rpath at them too.
        if let Some(site) = std::path::Path::new(&libtorch).parent() {
            for sub in [
                "nvidia/cu13/lib",
                "nvidia/cuda_runtime/lib",
                "nvidia/cuda_cupti/lib",
            ] {
                let dir = site.join(sub);
                if dir.is_dir() {
                    println!("cargo:rustc-link-arg=-Wl,-rpath,{}", dir.display());
                }
            }
        }
    }
}
