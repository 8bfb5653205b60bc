//! Links the system OpenBLAS, which provides the BLAS and LAPACK symbols of Clarabel's SDP
//! cones (clarabel is built with `sdp` and no `blas-src` provider). Debian: libopenblas-dev.

fn main() {
    println!("cargo:rustc-link-lib=dylib=openblas");
    println!("cargo:rerun-if-changed=build.rs");
}
