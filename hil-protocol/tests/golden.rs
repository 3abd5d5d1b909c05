//! Golden byte vectors: one `testdata/<variant>.hex` per message variant holds its frame.
//!
//! A mismatch means the wire bytes changed. If that was intended (a message or a brain-core
//! type changed): update `LAYOUT`, bump `PROTOCOL_VERSION`, then rewrite the vectors with
//! `HIL_BLESS=1 cargo test -p hil-protocol --test golden` and commit them.

mod common;

use std::fmt::Write as _;
use std::path::PathBuf;

use common::*;
use hil_protocol::{CoreMsg, FrameDecoder, HostMsg, PROTOCOL_VERSION, SCHEMA};
use serde::Serialize;
use serde::de::DeserializeOwned;

fn path(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("testdata")
        .join(format!("{name}.hex"))
}

fn header() -> String {
    format!("# protocol {PROTOCOL_VERSION} schema {SCHEMA:#018x}")
}

fn render(name: &str, frame: &[u8]) -> String {
    let mut s = format!(
        "# {name}: COBS(postcard ‖ CRC-32C LE) ‖ 00, {} bytes\n{}\n",
        frame.len(),
        header()
    );
    for line in frame.chunks(32) {
        let hex: Vec<String> = line.iter().map(|b| format!("{b:02x}")).collect();
        writeln!(s, "{}", hex.join(" ")).unwrap();
    }
    s
}

fn parse(text: &str) -> (Option<String>, Vec<u8>) {
    let mut schema_line = None;
    let mut bytes = Vec::new();
    for line in text.lines() {
        let line = line.trim();
        if line.starts_with("# protocol") {
            schema_line = Some(line.to_string());
        } else if line.starts_with('#') || line.is_empty() {
            continue;
        } else {
            for h in line.split_whitespace() {
                bytes.push(u8::from_str_radix(h, 16).expect("hex byte"));
            }
        }
    }
    (schema_line, bytes)
}

fn blessing() -> bool {
    std::env::var("HIL_BLESS").is_ok_and(|v| v == "1")
}

fn check<M: Serialize + DeserializeOwned + PartialEq + std::fmt::Debug>(name: &str, msg: &M) {
    let frame = frame_of(msg);
    let p = path(name);
    if blessing() {
        std::fs::create_dir_all(p.parent().unwrap()).unwrap();
        std::fs::write(&p, render(name, &frame)).unwrap();
        return;
    }
    let text = std::fs::read_to_string(&p).unwrap_or_else(|e| {
        panic!(
            "{}: {e}; write the vectors with HIL_BLESS=1 cargo test -p hil-protocol --test golden",
            p.display()
        )
    });
    let (schema_line, golden) = parse(&text);
    let same_schema = schema_line.as_deref() == Some(header().as_str());
    assert!(
        golden == frame,
        "{name}: the frame differs from {}.\n  golden: {golden:02x?}\n  now:    {frame:02x?}\n{}",
        p.display(),
        if same_schema {
            "The wire bytes changed but SCHEMA did not: if a message or a brain-core type \
             changed, update LAYOUT and bump PROTOCOL_VERSION; then re-bless with HIL_BLESS=1."
        } else {
            "SCHEMA changed since the vectors were written: re-bless with HIL_BLESS=1."
        }
    );
    assert!(
        same_schema,
        "{name}: vectors were written for `{}`, this build is `{}`: re-bless with HIL_BLESS=1",
        schema_line.unwrap_or_default(),
        header()
    );
    // The golden bytes decode back to the sample.
    let mut dec = FrameDecoder::new();
    let out: Vec<Result<M, _>> = push_all(&mut dec, &golden);
    assert_eq!(out.len(), 1);
    assert_eq!(out[0].as_ref().unwrap(), msg);
}

#[test]
fn host_messages_match_their_golden_vectors() {
    for (name, msg) in host_samples() {
        check::<HostMsg>(name, &msg);
    }
}

#[test]
fn core_messages_match_their_golden_vectors() {
    for (name, msg) in core_samples() {
        check::<CoreMsg>(name, &msg);
    }
}

#[test]
fn there_is_one_vector_per_variant_and_no_stale_ones() {
    if blessing() {
        return; // the other tests are writing the files right now
    }
    let mut expected: Vec<String> = host_samples()
        .iter()
        .map(|(n, _)| n.to_string())
        .chain(core_samples().iter().map(|(n, _)| n.to_string()))
        .collect();
    expected.sort();
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("testdata");
    let mut found: Vec<String> = std::fs::read_dir(&dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .filter_map(|e| {
            let name = e.ok()?.file_name().into_string().ok()?;
            name.strip_suffix(".hex").map(str::to_string)
        })
        .collect();
    found.sort();
    assert_eq!(found, expected);
}
