//! Passes cortex-m-rt's linker script to the linker of this crate's binary only (as RTIC
//! does), instead of global rustflags, and defmt's (the `.defmt` section of the log strings)
//! with the `defmt` feature. `memory.x` comes from the `lm3s6965` crate.

fn main() {
    println!("cargo:rustc-link-arg-bins=-Tlink.x");
    if std::env::var_os("CARGO_FEATURE_DEFMT").is_some() {
        println!("cargo:rustc-link-arg-bins=-Tdefmt.x");
    }
    println!("cargo:rerun-if-changed=build.rs");
}
