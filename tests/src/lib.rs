//! Integration tests across the flybrain crates live in `tests/tests/`.
