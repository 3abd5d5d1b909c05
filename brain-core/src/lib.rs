//! # brain-core
//!
//! The insect brain model of *An insect brain computational model inspired by Drosophila
//! melanogaster: simulation results* as a `no_std`, allocation-free state machine, generic
//! over its arithmetic: [`Fixed`] (16.16 fixed point, the product) or `f64` (the reference).
//! The same code runs on a Cortex-M coprocessor and inside the host simulator.
//!
//! Equations and default parameters follow `docs/MODEL.md` (section numbers are cited in each
//! module); every parameter lives in a config struct tagged **\[P\]** (given by the paper) or
//! **\[R\]** (reconstructed).
//!
//! | module | structure |
//! |---|---|
//! | [`neuron`] | Izhikevich class-I neuron (§2) |
//! | [`synapse`] | alpha synapse (§3) |
//! | [`stdp`] | pair-based STDP with traces and the periodic decay (§4) |
//! | [`mb`] | mushroom bodies: olfactory learning, the paper's Fig. 2 (§5) |
//! | [`bsn`] | Behavior Selection Network, Fig. 11 (§6) |
//! | [`eval`] | behavior evaluation (§7) |
//! | [`pb`] | protocerebral bridge: detection, attractive / repulsive (§9) |
//! | [`fb`] | fan-shaped body: visual feature learning (§10) |
//! | [`eb`] | ellipsoid body: polar path integration, target memory (§11) |
//! | [`behavior`] | behaviors and their priorities (§12) |
//! | [`brain`] | the whole brain, `Brain::step` (Fig. 1) |
//! | [`io`] | sensor frame, motor command (integer units) |
//! | [`trig`] | integer trigonometry for fixed point |
//! | [`digest`] | state digests |
//! | [`noise`] | seeded, platform-independent Gaussian noise |
//! | [`observer`] | the hook that records every network step |
//!
//! The time base: one *network step* is the paper's 20 ms Euler step; neurons advance `h = 0.5`
//! of Izhikevich's units per network step; one *robot step* is 100 network steps.
#![no_std]
#![forbid(unsafe_code)]

pub mod behavior;
pub mod brain;
pub mod bsn;
#[cfg(feature = "serde")]
pub mod config_serde;
pub mod const_math;
pub mod digest;
pub mod eb;
pub mod eval;
pub mod fb;
pub mod io;
pub mod mb;
pub mod neuron;
pub mod noise;
pub mod objects;
pub mod observer;
pub mod pb;
pub mod scalar;
pub mod stdp;
pub mod synapse;
pub mod trig;

/// The version of this crate.
pub const VERSION: &str = env!("CARGO_PKG_VERSION");

pub use behavior::{BehaviorKind, MotionConfig};
pub use brain::{
    Brain, BrainConfig, BrainDerived, DriveSource, PreparedConfig, StepOutput, Telemetry,
};
pub use bsn::{Bsn, BsnConfig, BsnOutput};
pub use eb::{EllipsoidBody, TargetReport};
pub use eval::{BehaviorEvaluation, EvalConfig, Verdict};
pub use fb::{FanShapedBody, FbConfig};
pub use io::{
    Behavior, Detection, Level, MotorCommand, Odometry, Reason, SensorFrame, VisualFeatures,
};
pub use mb::{LtpGate, MbConfig, MbInput, MbNeuron, MbOutput, MushroomBody, Reaction};
pub use neuron::{Izhikevich, NeuronConfig, NeuronParams, Rest};
pub use observer::{Observer, Phase};
pub use pb::{PbConfig, ProtocerebralBridge};
pub use scalar::{Fixed, Scalar};
pub use stdp::StdpConfig;
pub use synapse::SynapseConfig;
