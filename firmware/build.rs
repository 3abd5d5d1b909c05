//! Passes cortex-m-rt's linker script to the linker of this crate's binary only (as RTIC
//! does), instead of global rustflags. `memory.x` comes from the `lm3s6965` crate.

fn main() {
    println!("cargo:rustc-link-arg-bins=-Tlink.x");
    println!("cargo:rerun-if-changed=build.rs");
}
