//! The firmware's log: the defmt frames the firmware writes over semihosting to QEMU's
//! stdout (never on the UART), decoded with the firmware image, which holds the format
//! strings (defmt sends only their indices and the arguments).
//!
//! [`QemuLink::start_logged`](crate::link::QemuLink::start_logged) captures the raw stream
//! to a file; [`decode`] or [`decode_files`] turns it into lines such as
//! `0.000 INFO  boot: flybrain firmware 0.1.0, protocol 2, build 0xe1ce1c38` (the firmware's
//! clock in seconds, the level, the message). `host-sim run --link qemu --out DIR` does both:
//! `DIR/firmware.defmt` (raw) and `DIR/firmware.log` (decoded).

use std::path::{Path, PathBuf};

use defmt_decoder::{DecodeError, Table};

/// Why a log could not be decoded.
#[derive(Debug, thiserror::Error)]
pub enum LogError {
    /// A file could not be read.
    #[error("{path}: {message}")]
    Read {
        /// The file.
        path: PathBuf,
        /// Why.
        message: String,
    },
    /// The image has no defmt table: it was built without the firmware's `defmt` feature.
    #[error("the firmware image has no defmt table (built without the `defmt` feature?)")]
    NoTable,
    /// The image's defmt table could not be read.
    #[error("the firmware image's defmt table: {0}")]
    Table(String),
}

/// A decoded firmware log.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct FirmwareLog {
    /// One line per log frame, in order: timestamp, level, message.
    pub lines: Vec<String>,
    /// Frames that did not decode (skipped; the decoder resynchronises on the next frame).
    pub malformed: usize,
    /// Bytes after the last complete frame (QEMU stopped while a frame was being written).
    pub trailing_bytes: usize,
}

impl FirmwareLog {
    /// The log as text, one line per frame, each ending in a newline.
    pub fn text(&self) -> String {
        self.lines.iter().map(|l| format!("{l}\n")).collect()
    }
}

/// Decodes the raw log `raw` with the firmware image `elf` (its bytes).
pub fn decode(elf: &[u8], raw: &[u8]) -> Result<FirmwareLog, LogError> {
    let table = Table::parse(elf)
        .map_err(|e| LogError::Table(e.to_string()))?
        .ok_or(LogError::NoTable)?;
    let mut log = FirmwareLog::default();
    let mut stream = table.new_stream_decoder();
    stream.received(raw);
    loop {
        match stream.decode() {
            Ok(frame) => log.lines.push(frame.display(false).to_string()),
            Err(DecodeError::Malformed) => log.malformed += 1,
            Err(DecodeError::UnexpectedEof) => break,
        }
    }
    // rzCOBS frames end in a zero byte: whatever follows the last one is incomplete.
    log.trailing_bytes = raw.iter().rev().take_while(|&&b| b != 0).count();
    Ok(log)
}

/// Decodes the raw log file `raw` with the firmware image file `elf`.
pub fn decode_files(elf: &Path, raw: &Path) -> Result<FirmwareLog, LogError> {
    let read = |path: &Path| {
        std::fs::read(path).map_err(|e| LogError::Read {
            path: path.to_path_buf(),
            message: e.to_string(),
        })
    };
    decode(&read(elf)?, &read(raw)?)
}
