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
//! | [`model`] | the model's parameters in scenario files (`[brain.mb]`, `[brain.motion]`, …) |
//! | [`sim`] | one episode: sense, step the brain, act, record |
//! | [`robot`] | the robot an episode drives: the internal world or one over ARCOS |
//! | [`arcos_server`] | the world served over ARCOS (`host-sim serve`), as MobileSim does |
//! | [`arcos_client`] | a robot over ARCOS (`--robot arcos:…`): MobileSim, AMRISim, a P3-AT |
//! | [`link`] | the brain behind a link (QEMU, TCP, serial), over `hil-protocol` |
//! | [`firmware_log`] | the firmware's defmt log (QEMU's stdout), decoded with the image |
//! | [`throughput`] | robot steps per second through each link |
//! | [`outcomes`] | the paper's expected results, judged per episode |
//! | [`record`] | the recorded data |
//! | [`output`] | config.toml, steps.csv, neurons.csv, summary.json |
//! | [`figures`] | the paper's figures (SVG and PNG) |
//! | [`batch`] | many seeds in parallel, success rates with confidence intervals |
//! | [`accuracy`] | fixed point against `f64`, the same brain code |
//! | [`neuron_trace`] | one neuron under a current protocol, for comparison with other simulators |

pub mod accuracy;
pub mod arcos_client;
pub mod arcos_server;
pub mod batch;
pub mod figures;
pub mod firmware_log;
pub mod link;
pub mod model;
pub mod neuron_trace;
pub mod outcomes;
pub mod output;
pub mod record;
pub mod robot;
pub mod scenario;
pub mod sim;
pub mod throughput;
pub mod world;

pub use brain_core as brain;
