//! Integration tests across the flybrain crates live in `tests/tests/`; this library holds
//! what they share.

use std::path::PathBuf;

use host_sim::scenario::Scenario;

/// A scenario shipped in `scenarios/`, by name (`"rescue"` for `scenarios/rescue.toml`).
pub fn scenario(name: &str) -> Scenario {
    let path: PathBuf = [
        env!("CARGO_MANIFEST_DIR"),
        "..",
        "scenarios",
        &format!("{name}.toml"),
    ]
    .iter()
    .collect();
    Scenario::load(&path).unwrap_or_else(|e| panic!("{e}"))
}
