//! Compiles `handsync/v1/*.proto` with the protoc shipped by `protoc-bin-vendored` (no system protoc).

use std::path::PathBuf;

fn main() {
    let root =
        PathBuf::from(std::env::var("CARGO_MANIFEST_DIR").expect("cargo sets CARGO_MANIFEST_DIR"));
    let dir = root.join("handsync/v1");
    let mut protos: Vec<PathBuf> = std::fs::read_dir(&dir)
        .expect("proto/handsync/v1 exists")
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "proto"))
        .collect();
    protos.sort();
    // The folder too: a new .proto file reruns the build.
    println!("cargo:rerun-if-changed={}", dir.display());
    for p in &protos {
        println!("cargo:rerun-if-changed={}", p.display());
    }
    let protoc = protoc_bin_vendored::protoc_bin_path().expect("vendored protoc for this platform");
    let mut config = prost_build::Config::new();
    config.protoc_executable(protoc);
    // Serialized descriptor set: the schema that MCAP recordings and `bus echo --json` carry.
    let out = PathBuf::from(std::env::var("OUT_DIR").expect("cargo sets OUT_DIR"));
    config.file_descriptor_set_path(out.join("handsync_descriptor.bin"));
    config
        .compile_protos(&protos, &[root])
        .expect("compiling the handsync protos");
}
