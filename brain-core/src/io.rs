//! What goes in and out of the brain, in integer engineering units that serialize exactly and
//! mean the same on the host and on the microcontroller.
//!
//! Units: lengths in millimetres; angles as **binary angles** (`u16`/`i16`: the full turn is
//! 65536, so 16384 is 90°, counter-clockwise positive, wrapping); sensor levels as [`Level`]
//! (ten-thousandths, 10000 = 1.0).
//!
//! # The motor command
//! A [`MotorCommand`] says: *turn in place by `turn`, then drive `forward_mm` straight at up to
//! `speed_mm_s`*. The robot carries it out within its own speed and acceleration limits and
//! answers with the next [`SensorFrame`] when done (or when a collision stopped it). Turn and
//! distance keep the brain free of the robot's timing and make the paper's robot steps ("the
//! robot turns and moves") literal; the limits of a P3-AT (0.6 m/s) bound `speed_mm_s`, and
//! the behavior config bounds the distance per robot step.

use heapless::Vec;

/// The most visual detections one frame carries (the protocerebral bridge's input).
pub const MAX_DETECTIONS: usize = 8;
/// Sonar transducers of a P3-AT: 0–7 the front ring (0 at +90°, left, to 7 at −90°), 8–15 the
/// rear ring (8 at −90° to 15 at +90°), as ARIA numbers them.
pub const SONARS: usize = 16;
/// Odor channels of the paper's mushroom bodies (Odor1, Odor2).
pub const ODORS: usize = 2;

/// A sensor level in ten-thousandths: 0 = nothing, 10000 = full scale (1.0). Values above
/// 10000 are read as 10000.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, PartialOrd, Ord, Hash)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Level(pub u16);

impl Level {
    /// Full scale, 1.0.
    pub const FULL: Level = Level(10_000);
    /// No signal.
    pub const ZERO: Level = Level(0);

    /// The level of a fraction in [0, 1] (clamped; NaN → 0), rounded to nearest.
    pub fn from_fraction(x: f64) -> Level {
        if x.is_nan() || x <= 0.0 {
            Level::ZERO
        } else if x >= 1.0 {
            Level::FULL
        } else {
            Level(libm::round(x * 10_000.0) as u16)
        }
    }

    /// The level as a fraction in [0, 1].
    pub fn fraction(self) -> f64 {
        self.0.min(10_000) as f64 / 10_000.0
    }

    /// The level as a number of the working arithmetic, via the exact `q · 2⁻¹⁶` path, so
    /// that every arithmetic starts from the same value.
    pub fn to_scalar<S: crate::Scalar>(self) -> S {
        let raw = self.0.min(10_000) as i32;
        S::from_q16((raw * 65_536 + 5_000) / 10_000)
    }
}

/// The robot's pose as its encoders report it (odometry, error included): the brain
/// differences consecutive poses to get each increment.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Odometry {
    /// x in mm, in the odometry frame (x ahead of the robot at start).
    pub x_mm: i32,
    /// y in mm, to the left.
    pub y_mm: i32,
    /// Heading, binary angle (0 = the x axis, counter-clockwise).
    pub heading: u16,
}

/// The six visual features of an object (paper §IV.B, Fig. 6).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct VisualFeatures {
    /// Hue of the HSB colour, degrees 0–359.
    pub hue_deg: u16,
    /// Orientation of the object's main axis, degrees 0–179.
    pub orientation_deg: u16,
    /// Size (visible area), cm².
    pub size_cm2: u16,
    /// Height of the centre of gravity above the object's base, mm.
    pub cog_height_mm: u16,
    /// Wideness (width), mm.
    pub wideness_mm: u16,
    /// Height, mm.
    pub height_mm: u16,
}

/// Number of visual features.
pub const FEATURES: usize = 6;

impl VisualFeatures {
    /// The features in the fixed order hue, orientation, size, centre of gravity, wideness,
    /// height.
    pub fn to_array(&self) -> [i32; FEATURES] {
        [
            self.hue_deg as i32,
            self.orientation_deg as i32,
            self.size_cm2 as i32,
            self.cog_height_mm as i32,
            self.wideness_mm as i32,
            self.height_mm as i32,
        ]
    }
}

/// One object seen by the panoramic camera.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Detection {
    /// Distance from the robot's centre, mm.
    pub distance_mm: u16,
    /// Bearing relative to the robot's heading, binary angle (+ = left).
    pub bearing: i16,
    /// The object's features.
    pub features: VisualFeatures,
}

/// Contact bits of a [`SensorFrame`].
pub mod contact {
    /// The left wheels stalled.
    pub const STALL_LEFT: u8 = 1;
    /// The right wheels stalled.
    pub const STALL_RIGHT: u8 = 2;
    /// A front bumper is pressed.
    pub const BUMP_FRONT: u8 = 4;
    /// A rear bumper is pressed.
    pub const BUMP_REAR: u8 = 8;
}

/// Everything the robot senses in one robot step.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct SensorFrame {
    /// Sequence number, +1 per robot step.
    pub seq: u32,
    /// The encoders' pose.
    pub odometry: Odometry,
    /// Odor level per odor channel.
    pub odor: [Level; ODORS],
    /// Punishment level.
    pub punishment: Level,
    /// Reward level.
    pub reward: Level,
    /// Battery charge (10000 = full).
    pub battery: Level,
    /// Objects in view.
    pub detections: Vec<Detection, MAX_DETECTIONS>,
    /// Sonar ranges in mm (5000 or more = no echo).
    pub sonar_mm: [u16; SONARS],
    /// [`contact`] bits.
    pub contact: u8,
}

/// What the robot does, at the highest level.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum Behavior {
    /// The random run away from home of a fly newly put in an arena.
    InitialEscape,
    /// Rover exploration with increasing mean free path.
    #[default]
    Explore,
    /// Heading for an attractive object.
    Approach,
    /// Turning away from a danger and running.
    Escape,
    /// Returning to the home position.
    Homing,
    /// Keeping off an obstacle the sonar or a bumper reports.
    AvoidObstacle,
    /// Standing still.
    Rest,
}

/// Which structure decided the command.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum Reason {
    /// The first robot steps (initial escape reaction).
    Startup,
    /// The Behavior Selection Network's choice.
    #[default]
    Bsn,
    /// The mushroom bodies (odor learning: escape or approach).
    Mb,
    /// The fan-shaped body (a dangerous visual feature).
    Fb,
    /// The protocerebral bridge (an attractive object in front).
    Pb,
    /// The ellipsoid body (home reached).
    Eb,
    /// The sonar ring.
    Sonar,
    /// A bumper or a stall.
    Contact,
}

/// One robot step's action.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct MotorCommand {
    /// Turn in place first, binary angle (+ = left).
    pub turn: i16,
    /// Then drive this far straight, mm (negative: backwards).
    pub forward_mm: i16,
    /// Top speed for the drive, mm/s.
    pub speed_mm_s: u16,
    /// What the robot is doing.
    pub behavior: Behavior,
    /// Which structure decided it.
    pub reason: Reason,
}
