//! # host-sim
//!
//! The simulated Pioneer P3-AT world (arena, objects, kinematics, odometry error, sonar and
//! virtual sensors), the paper's experiments as scenario files, episodes run with the brain
//! in-process (software in the loop), the recorder, the figures and batch statistics.
//!
//! | module | what |
//! |---|---|
//! | [`scenario`] | scenario files (TOML) and their validation |
//! | [`world`] | arena, P3-AT physics, sonar, odometry error, virtual sensors, battery |
//! | [`sim`] | one episode: sense, step the brain, act, record |
//! | [`link`] | the brain on the firmware under QEMU, over `hil-protocol` |
//! | [`firmware_log`] | the firmware's defmt log (QEMU's stdout), decoded with the image |
//! | [`outcomes`] | the paper's expected results, judged per episode |
//! | [`record`] | the recorded data |
//! | [`output`] | config.toml, steps.csv, neurons.csv, summary.json |
//! | [`figures`] | the paper's figures (SVG and PNG) |
//! | [`batch`] | many seeds in parallel, success rates with confidence intervals |

pub mod batch;
pub mod figures;
pub mod firmware_log;
pub mod link;
pub mod outcomes;
pub mod output;
pub mod record;
pub mod scenario;
pub mod sim;
pub mod world;

pub use brain_core as brain;
