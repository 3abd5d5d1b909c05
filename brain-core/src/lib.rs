//! # brain-core
//!
//! The insect brain model of *An insect brain computational model inspired by Drosophila
//! melanogaster: simulation results* as a `no_std`, allocation-free state machine, generic
//! over its arithmetic: [`Fixed`] (16.16 fixed point, the product) or `f64` (the reference).
//! The same code runs on a Cortex-M coprocessor and inside the host simulator.
//!
//! Equations and default parameters follow `docs/MODEL.md` (section numbers are cited in each
//! module); every parameter lives in a config struct tagged **[P]** (given by the paper) or
//! **[R]** (reconstructed).
//!
//! | module | structure |
//! |---|---|
//! | [`neuron`] | Izhikevich class-I neuron (§2) |
//! | [`synapse`] | alpha synapse (§3) |
//! | [`stdp`] | pair-based STDP with traces and the periodic decay (§4) |
//! | [`mb`] | mushroom bodies: olfactory learning, the paper's Fig. 2 (§5) |
//! | [`bsn`] | Behavior Selection Network, Fig. 11 (§6) |
//! | [`eval`] | behavior evaluation (§7) |
//! | [`noise`] | seeded, platform-independent Gaussian noise |
//! | [`observer`] | the hook that records every network step |
//!
//! The time base: one *network step* is the paper's 20 ms Euler step; neurons advance `h = 0.5`
//! of Izhikevich's units per network step; one *robot step* is 100 network steps.
#![no_std]
#![forbid(unsafe_code)]

pub mod bsn;
pub mod eval;
pub mod mb;
pub mod neuron;
pub mod noise;
pub mod observer;
pub mod scalar;
pub mod stdp;
pub mod synapse;

/// The version of this crate.
pub const VERSION: &str = env!("CARGO_PKG_VERSION");

pub use bsn::{Bsn, BsnConfig, BsnOutput};
pub use eval::{BehaviorEvaluation, EvalConfig, Verdict};
pub use mb::{LtpGate, MbConfig, MbInput, MbNeuron, MbOutput, MushroomBody, Reaction};
pub use neuron::{Izhikevich, NeuronConfig, NeuronParams};
pub use observer::Observer;
pub use scalar::{Fixed, Scalar};
pub use stdp::StdpConfig;
pub use synapse::SynapseConfig;
