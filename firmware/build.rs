//! Passes cortex-m-rt's linker script to the linker of this crate's binary only (as RTIC
//! does), instead of global rustflags, and defmt's (the `.defmt` section of the log strings)
//! with the `defmt` feature. `memory.x` per board: the `lm3s6965` crate's, or for
//! `stm32f405` this crate's `memory-stm32f405.x`, copied as `memory.x` into OUT_DIR (the PAC
//! gives only `device.x`).

use std::path::PathBuf;

fn main() {
    println!("cargo:rustc-link-arg-bins=-Tlink.x");
    if std::env::var_os("CARGO_FEATURE_DEFMT").is_some() {
        println!("cargo:rustc-link-arg-bins=-Tdefmt.x");
    }
    if std::env::var_os("CARGO_FEATURE_STM32F405").is_some() {
        let out = PathBuf::from(std::env::var_os("OUT_DIR").expect("cargo sets OUT_DIR"));
        std::fs::copy("memory-stm32f405.x", out.join("memory.x"))
            .expect("copying memory-stm32f405.x");
        println!("cargo:rustc-link-search={}", out.display());
        println!("cargo:rerun-if-changed=memory-stm32f405.x");
    }
    println!("cargo:rerun-if-changed=build.rs");
}
