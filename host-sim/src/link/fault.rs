//! A transport that spoils frames on purpose, seeded: the link's robustness test.
//!
//! [`FaultyTransport`] wraps the byte stream of a link and, frame by frame, corrupts, drops,
//! duplicates or truncates robot-step frames (`Sensors` on the way to the core, `Command` on
//! the way back), or puts a burst of garbage before one. Handshake, configuration and query
//! frames pass untouched, so that every fault has one known effect that a counter must show:
//!
//! | fault | to the core | to the host |
//! |---|---|---|
//! | corrupt (one byte changed, never to 0x00) | `Error(BadFrame)` answer, then a retry | a decoder error, then a retry |
//! | truncate (the frame cut, delimiter kept) | the same | the same |
//! | drop | a retry | a retry |
//! | duplicate | the answer comes twice: one stale answer | one stale answer |
//! | garbage (1–64 non-zero bytes and a delimiter, before the frame) | `Error(BadFrame)` answer | a decoder error |
//!
//! A corrupted or truncated frame is never accepted: CRC-32C catches every error burst of up
//! to 32 bits, and a truncated or garbage frame passes only with probability 2⁻³².

use std::collections::VecDeque;
use std::io::{self, Read, Write};

use hil_protocol::{CoreMsg, DELIMITER, FrameDecoder, HostMsg};
use rand_core::{Rng, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;
use serde::Serialize;

/// What can happen to a frame.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize)]
pub enum FaultKind {
    /// One byte changed.
    Corrupt,
    /// The frame never arrives.
    Drop,
    /// The frame arrives twice.
    Duplicate,
    /// Only a prefix of the frame arrives (then the delimiter).
    Truncate,
    /// A burst of garbage and a delimiter arrive before the frame.
    Garbage,
}

impl FaultKind {
    /// Every kind.
    pub const ALL: [FaultKind; 5] = [
        FaultKind::Corrupt,
        FaultKind::Drop,
        FaultKind::Duplicate,
        FaultKind::Truncate,
        FaultKind::Garbage,
    ];
}

/// Which faults, how often, from which seed.
#[derive(Clone, Debug, PartialEq)]
pub struct FaultConfig {
    /// Seed of the fault sequence.
    pub seed: u64,
    /// Probability that a `Sensors` frame to the core gets a fault.
    pub to_core: f64,
    /// Probability that a `Command` frame to the host gets a fault.
    pub to_host: f64,
    /// The kinds drawn from, uniformly (empty: no faults).
    pub kinds: Vec<FaultKind>,
}

/// Faults injected, per direction and kind.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize)]
pub struct FaultCounts {
    /// Into frames to the core, in [`FaultKind::ALL`] order.
    pub to_core: [u32; 5],
    /// Into frames to the host, in [`FaultKind::ALL`] order.
    pub to_host: [u32; 5],
}

impl FaultCounts {
    /// Faults of `kind` towards the core (`to_core`) or the host.
    pub fn get(&self, to_core: bool, kind: FaultKind) -> u32 {
        let i = FaultKind::ALL.iter().position(|&k| k == kind).unwrap_or(0);
        if to_core {
            self.to_core[i]
        } else {
            self.to_host[i]
        }
    }

    /// Every fault injected.
    pub fn total(&self) -> u32 {
        self.to_core.iter().chain(&self.to_host).sum()
    }
}

/// The longest garbage burst.
const MAX_GARBAGE: u64 = 64;

/// A byte stream with seeded faults in its robot-step frames (see the module docs).
pub struct FaultyTransport<T> {
    inner: T,
    cfg: FaultConfig,
    rng: Xoshiro256PlusPlus,
    /// Bytes written, up to the next delimiter.
    outgoing: Vec<u8>,
    /// Bytes read, up to the next delimiter.
    incoming: Vec<u8>,
    /// Frames read, after faults, waiting to be delivered.
    ready: VecDeque<u8>,
    counts: FaultCounts,
}

impl<T> FaultyTransport<T> {
    /// Wraps `inner`.
    pub fn new(inner: T, cfg: FaultConfig) -> Self {
        FaultyTransport {
            inner,
            rng: Xoshiro256PlusPlus::seed_from_u64(cfg.seed),
            cfg,
            outgoing: Vec::new(),
            incoming: Vec::new(),
            ready: VecDeque::new(),
            counts: FaultCounts::default(),
        }
    }

    /// The faults injected so far.
    pub fn counts(&self) -> FaultCounts {
        self.counts
    }

    fn uniform(&mut self) -> f64 {
        (self.rng.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }

    fn below(&mut self, n: u64) -> u64 {
        self.rng.next_u64() % n.max(1)
    }

    /// `frame` (its bytes without the delimiter) as it comes out of the line, delimiters
    /// included, given the direction.
    fn spoil(&mut self, frame: &[u8], to_core: bool) -> Vec<u8> {
        let mut whole = frame.to_vec();
        whole.push(DELIMITER);
        let eligible = !frame.is_empty()
            && if to_core {
                matches!(decode::<HostMsg>(&whole), Some(HostMsg::Sensors(_)))
            } else {
                matches!(decode::<CoreMsg>(&whole), Some(CoreMsg::Command(..)))
            };
        let rate = if to_core {
            self.cfg.to_core
        } else {
            self.cfg.to_host
        };
        if !eligible || self.cfg.kinds.is_empty() || self.uniform() >= rate {
            return whole;
        }
        let pick = self.below(self.cfg.kinds.len() as u64) as usize;
        let kind = self.cfg.kinds[pick];
        let i = FaultKind::ALL.iter().position(|&k| k == kind).unwrap_or(0);
        if to_core {
            self.counts.to_core[i] += 1;
        } else {
            self.counts.to_host[i] += 1;
        }
        match kind {
            FaultKind::Corrupt => {
                let at = self.below(frame.len() as u64) as usize;
                let old = whole[at];
                let mut new = old;
                while new == old || new == DELIMITER {
                    new = old ^ (self.below(255) as u8 + 1);
                }
                whole[at] = new;
                whole
            }
            FaultKind::Drop => Vec::new(),
            FaultKind::Duplicate => {
                let mut twice = whole.clone();
                twice.extend_from_slice(&whole);
                twice
            }
            FaultKind::Truncate => {
                // Keep 1..len-1 bytes: an empty frame would be ignored, not rejected.
                let keep = 1 + self.below(frame.len().saturating_sub(1) as u64) as usize;
                let mut cut = frame[..keep.min(frame.len())].to_vec();
                cut.push(DELIMITER);
                cut
            }
            FaultKind::Garbage => {
                let n = 1 + self.below(MAX_GARBAGE) as usize;
                let mut out: Vec<u8> = (0..n).map(|_| self.below(255) as u8 + 1).collect();
                out.push(DELIMITER);
                out.extend_from_slice(&whole);
                out
            }
        }
    }
}

/// The message in one whole frame, if it is one.
fn decode<M: serde::de::DeserializeOwned>(frame: &[u8]) -> Option<M> {
    let mut d = FrameDecoder::new();
    frame
        .iter()
        .find_map(|&b| d.push::<M>(b))
        .and_then(Result::ok)
}

impl<T: Write> Write for FaultyTransport<T> {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        for &b in buf {
            if b == DELIMITER {
                let frame = std::mem::take(&mut self.outgoing);
                let bytes = self.spoil(&frame, true);
                self.inner.write_all(&bytes)?;
            } else {
                self.outgoing.push(b);
            }
        }
        Ok(buf.len())
    }

    fn flush(&mut self) -> io::Result<()> {
        self.inner.flush()
    }
}

impl<T: Read> Read for FaultyTransport<T> {
    /// Delivers whole frames only; a read that brings no complete frame fails like a read
    /// timeout of the inner stream does.
    fn read(&mut self, buf: &mut [u8]) -> io::Result<usize> {
        let mut chunk = [0u8; 1024];
        while self.ready.is_empty() {
            let n = self.inner.read(&mut chunk)?;
            if n == 0 {
                return Ok(0);
            }
            for &b in &chunk[..n] {
                if b == DELIMITER {
                    let frame = std::mem::take(&mut self.incoming);
                    let bytes = self.spoil(&frame, false);
                    self.ready.extend(bytes);
                } else {
                    self.incoming.push(b);
                }
            }
        }
        let n = buf.len().min(self.ready.len());
        for (slot, b) in buf.iter_mut().zip(self.ready.drain(..n)) {
            *slot = b;
        }
        Ok(n)
    }
}
