//! The robot an episode drives: the internal P3-AT model ([`World`], the default) or a robot
//! behind the Pioneer's own protocol ([`crate::arcos_client::ArcosRobot`]: MobileSim,
//! AMRISim, `host-sim serve`, a real P3-AT).
//!
//! The episode loop (`sim.rs`) senses, steps the brain and has the robot carry out the
//! command through this trait, and reads the scenario's layout and the pose it records from
//! [`Robot::world`].

use brain_core::{MotorCommand, SensorFrame};

use crate::world::{Executed, World};

/// What can go wrong with a robot outside this process.
#[derive(Debug, thiserror::Error)]
pub enum RobotError {
    /// The robot's port could not be opened.
    #[error("cannot open the robot's port {place}: {message}")]
    Connect {
        /// The address or port.
        place: String,
        /// Why, and what to do.
        message: String,
    },
    /// Reading or writing the robot's port failed.
    #[error("robot I/O: {0}")]
    Io(#[from] std::io::Error),
    /// The robot did not complete the connection handshake.
    #[error("handshake with the robot at {place}: {message}")]
    Handshake {
        /// Where the robot is.
        place: String,
        /// What happened.
        message: String,
    },
    /// The robot stopped sending status packets.
    #[error(
        "the robot at {place} sent no status packet for {seconds:.1} s: is it running, and is --time-scale the server's?"
    )]
    Silent {
        /// Where the robot is.
        place: String,
        /// Wall-clock seconds waited.
        seconds: f64,
    },
    /// The option `--robot` is malformed.
    #[error("{0}")]
    Spec(String),
    /// Stopped by the user (Ctrl-C); the robot was told to stop and the connection closed.
    #[error("interrupted: the robot was stopped and the connection closed")]
    Interrupted,
}

/// A robot an episode drives.
pub trait Robot {
    /// What the robot senses now (robot step `seq`).
    fn sense(&mut self, seq: u32) -> Result<SensorFrame, RobotError>;
    /// Carries out a motor command: turn in place, then drive.
    fn execute(&mut self, cmd: &MotorCommand) -> Result<Executed, RobotError>;
    /// The world model: the scenario's layout and home, the robot's pose (the true one for
    /// the internal model, the one the robot reports otherwise) and its battery.
    fn world(&self) -> &World;
    /// Numbers about the robot's link for the summary (none for the internal model).
    fn metrics(&self) -> Vec<(String, f64)> {
        Vec::new()
    }
}

/// The internal model: senses and moves in-process, deterministically.
impl Robot for World {
    fn sense(&mut self, seq: u32) -> Result<SensorFrame, RobotError> {
        Ok(World::sense(self, seq))
    }

    fn execute(&mut self, cmd: &MotorCommand) -> Result<Executed, RobotError> {
        Ok(World::execute(self, cmd))
    }

    fn world(&self) -> &World {
        self
    }
}
