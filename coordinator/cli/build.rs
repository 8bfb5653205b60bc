//! Prefers Debian's serial OpenBLAS at run time (`libopenblas0-serial`, installed by
//! `deploy/setup.sh`): the binary links `libopenblas.so.0`, and a run path to the serial
//! build's directory makes the loader take that one where it exists (elsewhere the default
//! `libopenblas.so.0`, the threaded build). Every process of ours solves on one thread; the
//! threaded build's start-up costs some 2.5 ms more per process (its thread pool and locking),
//! paid by the coordinator and by every worker, and its BLAS calls carry locking the serial
//! build has not (1.7 % of a fixed room's instructions).

fn main() {
    let arch = std::env::var("CARGO_CFG_TARGET_ARCH").unwrap_or_default();
    let os = std::env::var("CARGO_CFG_TARGET_OS").unwrap_or_default();
    if os == "linux" && !arch.is_empty() {
        let dir = format!("/usr/lib/{arch}-linux-gnu/openblas-serial");
        println!("cargo:rustc-link-arg-bins=-Wl,-rpath,{dir}");
    }
    println!("cargo:rerun-if-changed=build.rs");
}
