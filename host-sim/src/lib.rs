//! # host-sim
//!
//! The simulated Pioneer P3-AT world (arena, objects, kinematics, odometry error, sonar and
//! virtual sensors), scenarios, links to the brain (in-process or firmware), recorder, figures
//! and the `host-sim` command line. The world model comes next; today this crate re-exports the
//! brain so that downstream code has one import path.

pub use brain_core as brain;
