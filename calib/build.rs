//! Sets `cfg(calib_fused)` when the target is x86-64 with AVX2 and FMA enabled (for example
//! `-C target-cpu=x86-64-v3`, or `native` on a current x86-64): the one switch of calib's fused
//! kernels (`lanes.rs`, `trig.rs`), instead of the same three-feature `cfg` written at every
//! place that needs it.

fn main() {
    println!("cargo::rustc-check-cfg=cfg(calib_fused)");
    println!("cargo::rerun-if-changed=build.rs");
    let arch = std::env::var("CARGO_CFG_TARGET_ARCH").unwrap_or_default();
    let features = std::env::var("CARGO_CFG_TARGET_FEATURE").unwrap_or_default();
    let has = |f: &str| features.split(',').any(|x| x == f);
    if arch == "x86_64" && has("avx2") && has("fma") {
        println!("cargo::rustc-cfg=calib_fused");
    }
}
