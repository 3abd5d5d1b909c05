//! Units on the wire and conversions to the units people use.
//!
//! | quantity | on the wire | converted with |
//! |---|---|---|
//! | command distances, velocities, accelerations | mm, mm/s, mm/s² | none |
//! | command angles, rotational velocities, accelerations | degrees, deg/s, deg/s² | none |
//! | SIP x, y | encoder ticks, 15 bits, wrapping | [`Conversions::dist_mm_per_tick`], [`position_delta`] |
//! | SIP heading, control | angle units, [`ANGLE_UNITS_PER_REVOLUTION`] per turn | [`angle_units_to_degrees`] |
//! | SIP wheel velocities | [`Conversions::vel_mm_s_per_unit`] mm/s per unit | [`Conversions::wheel_vel_to_mm_s`] |
//! | SIP sonar ranges | [`Conversions::range_mm_per_unit`] mm per unit | [`Conversions::range_to_mm`] |
//! | SIP rotational velocity | [`SIP_ROT_VEL_PER_DEG_S`] units per deg/s | [`sip_rot_vel_to_deg_s`] |
//! | SIP / CONFIG battery | decivolts | [`decivolts_to_volts`] |
//! | SIP compass | [`COMPASS_DEGREES_PER_UNIT`] degrees per unit | none |
//! | VEL2 wheel velocities | [`Conversions::vel2_divisor_mm_s`] mm/s per unit | [`Conversions::mm_s_to_vel2`] |
//!
//! The conversion factors are per robot model; [`P3AT`] holds those of the Pioneer 3-AT (ARIA
//! `src/ArRobotTypes.cpp`, `ArRobotP3AT`, and AMRISim `PioneerRobotModels.world.inc`, model
//! `p3at`). How ARIA applies them is `ArRobot::processMotorPacket` in `src/ArRobot.cpp`.

use core::f32::consts::PI;

/// Angle units in one revolution (ARCOS's heading resolution; ARIA's `AngleConvFactor`
/// 0.001534 rad is 2π / 4096 rounded).
pub const ANGLE_UNITS_PER_REVOLUTION: i32 = 4096;
/// Degrees in one revolution.
pub const DEGREES_PER_REVOLUTION: f32 = 360.0;
/// Degrees in half a revolution (for radians ↔ degrees).
const DEGREES_PER_HALF_REVOLUTION: f32 = 180.0;
/// Angle units in half a revolution: normalized angles are −this ..= this − 1.
const HALF_REVOLUTION_UNITS: i32 = ANGLE_UNITS_PER_REVOLUTION / 2;

/// The bits of SIP x and y that ARIA uses (`& 0x7fff` in `processMotorPacket`).
pub const POSITION_MASK: u16 = 0x7FFF;
/// Positions wrap modulo this many ticks.
pub const POSITION_MODULUS: i32 = 0x8000;
/// ARIA takes a change in position larger than this (in ticks, either way) between two SIPs
/// as a wrap-around.
pub const POSITION_WRAP_THRESHOLD: i32 = 0x1000;

/// SIP rotational velocity units per deg/s (the field is tenths of a degree per second).
pub const SIP_ROT_VEL_PER_DEG_S: f32 = 10.0;
/// Decivolts per volt (battery fields).
pub const DECIVOLTS_PER_VOLT: f32 = 10.0;
/// Degrees per unit of the SIP compass byte.
pub const COMPASS_DEGREES_PER_UNIT: u16 = 2;

/// A robot model's protocol conversion factors, as ARIA's robot parameters name them.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Conversions {
    /// Millimetres per position tick (`DistConvFactor`).
    pub dist_mm_per_tick: f32,
    /// Radians per angle unit (`AngleConvFactor`).
    pub angle_rad_per_unit: f32,
    /// mm/s per wheel velocity unit (`VelConvFactor`).
    pub vel_mm_s_per_unit: f32,
    /// Millimetres per sonar range unit (`RangeConvFactor`).
    pub range_mm_per_unit: f32,
    /// Wheel-velocity difference to rotational velocity, rad/s per mm/s (`DiffConvFactor`).
    pub diff_conv: f32,
    /// mm/s per VEL2 unit (`Vel2Divisor`).
    pub vel2_divisor_mm_s: f32,
}

/// The Pioneer 3-AT (subtype `p3at`): 0.465 mm per tick, 0.001534 rad per angle unit,
/// velocities and ranges in mm/s and mm, `DiffConvFactor` 0.0034, VEL2 divisor 20 mm/s.
pub const P3AT: Conversions = Conversions {
    dist_mm_per_tick: 0.465,
    angle_rad_per_unit: 0.001_534,
    vel_mm_s_per_unit: 1.0,
    range_mm_per_unit: 1.0,
    diff_conv: 0.0034,
    vel2_divisor_mm_s: 20.0,
};

/// Rounds half away from zero (`core` has no `f32::round`).
fn round_half_away(x: f32) -> f32 {
    const HALF: f32 = 0.5;
    if x >= 0.0 { x + HALF } else { x - HALF }
}

/// `x` minus a whole multiple of `modulus`, so values far beyond `i32` wrap instead of
/// saturating when rounded (exact while `x / modulus` fits an `i32`).
fn reduce(x: f32, modulus: f32) -> f32 {
    x - modulus * ((x / modulus) as i32) as f32
}

/// Rounds to the nearest `i32`, saturating (NaN gives 0).
fn round_i32(x: f32) -> i32 {
    round_half_away(x) as i32
}

/// Rounds to the nearest `i16`, saturating (NaN gives 0).
fn round_i16(x: f32) -> i16 {
    round_half_away(x) as i16
}

/// Rounds to the nearest `u16`, saturating (negative and NaN give 0).
fn round_u16(x: f32) -> u16 {
    round_half_away(x) as u16
}

/// Rounds to the nearest `i8`, saturating (NaN gives 0).
fn round_i8(x: f32) -> i8 {
    round_half_away(x) as i8
}

/// Brings angle units into one revolution, −2048 ..= 2047.
#[must_use]
pub fn normalize_angle_units(units: i32) -> i16 {
    let turn = units.rem_euclid(ANGLE_UNITS_PER_REVOLUTION);
    let signed = if turn >= HALF_REVOLUTION_UNITS {
        turn.wrapping_sub(ANGLE_UNITS_PER_REVOLUTION)
    } else {
        turn
    };
    i16::try_from(signed).unwrap_or_default()
}

/// Degrees to angle units, rounded and normalized to −2048 ..= 2047.
#[must_use]
pub fn degrees_to_angle_units(degrees: f32) -> i16 {
    const REVOLUTION: f32 = ANGLE_UNITS_PER_REVOLUTION as f32;
    const UNITS_PER_DEGREE: f32 = REVOLUTION / DEGREES_PER_REVOLUTION;
    normalize_angle_units(round_i32(reduce(degrees * UNITS_PER_DEGREE, REVOLUTION)))
}

/// Angle units to degrees (not normalized: 4096 units is 360°).
#[must_use]
pub fn angle_units_to_degrees(units: i16) -> f32 {
    const DEGREES_PER_UNIT: f32 = DEGREES_PER_REVOLUTION / ANGLE_UNITS_PER_REVOLUTION as f32;
    f32::from(units) * DEGREES_PER_UNIT
}

/// Radians to degrees.
#[must_use]
pub fn radians_to_degrees(radians: f32) -> f32 {
    radians * DEGREES_PER_HALF_REVOLUTION / PI
}

/// Degrees to radians.
#[must_use]
pub fn degrees_to_radians(degrees: f32) -> f32 {
    degrees * PI / DEGREES_PER_HALF_REVOLUTION
}

/// A position in ticks as the SIP carries it: modulo [`POSITION_MODULUS`] (15 bits).
#[must_use]
pub fn wrap_position(ticks: i32) -> u16 {
    u16::try_from(ticks.rem_euclid(POSITION_MODULUS)).unwrap_or_default()
}

/// The change in ticks from `previous` to `current` SIP position, unwrapped the way ARIA does:
/// only the low 15 bits count, and a jump beyond ±[`POSITION_WRAP_THRESHOLD`] is taken to have
/// wrapped.
#[must_use]
pub fn position_delta(previous: u16, current: u16) -> i32 {
    // Both operands are 15-bit, so none of these can overflow an i32.
    let delta =
        i32::from(current & POSITION_MASK).wrapping_sub(i32::from(previous & POSITION_MASK));
    if delta > POSITION_WRAP_THRESHOLD {
        delta.wrapping_sub(POSITION_MODULUS)
    } else if delta < -POSITION_WRAP_THRESHOLD {
        delta.wrapping_add(POSITION_MODULUS)
    } else {
        delta
    }
}

/// SIP rotational velocity (tenths of deg/s) to deg/s.
#[must_use]
pub fn sip_rot_vel_to_deg_s(value: i16) -> f32 {
    f32::from(value) / SIP_ROT_VEL_PER_DEG_S
}

/// deg/s to SIP rotational velocity (tenths of deg/s), rounded and saturating.
#[must_use]
pub fn deg_s_to_sip_rot_vel(deg_s: f32) -> i16 {
    round_i16(deg_s * SIP_ROT_VEL_PER_DEG_S)
}

/// Decivolts to volts.
#[must_use]
pub fn decivolts_to_volts(decivolts: u16) -> f32 {
    f32::from(decivolts) / DECIVOLTS_PER_VOLT
}

/// Volts to decivolts, rounded and saturating.
#[must_use]
pub fn volts_to_decivolts(volts: f32) -> u16 {
    round_u16(volts * DECIVOLTS_PER_VOLT)
}

impl Conversions {
    /// Millimetres to a SIP position (ticks, wrapped to 15 bits).
    #[must_use]
    pub fn mm_to_position(&self, mm: f32) -> u16 {
        const MODULUS: f32 = POSITION_MODULUS as f32;
        wrap_position(round_i32(reduce(mm / self.dist_mm_per_tick, MODULUS)))
    }

    /// A SIP position (its low 15 bits) in millimetres, 0 ..= 32767 ticks.
    #[must_use]
    pub fn position_to_mm(&self, position: u16) -> f32 {
        f32::from(position & POSITION_MASK) * self.dist_mm_per_tick
    }

    /// The distance in millimetres from `previous` to `current` SIP position (see
    /// [`position_delta`]).
    #[must_use]
    pub fn position_delta_mm(&self, previous: u16, current: u16) -> f32 {
        position_delta(previous, current) as f32 * self.dist_mm_per_tick
    }

    /// SIP angle units to radians with this model's factor.
    #[must_use]
    pub fn angle_units_to_radians(&self, units: i16) -> f32 {
        f32::from(units) * self.angle_rad_per_unit
    }

    /// A SIP wheel velocity in mm/s.
    #[must_use]
    pub fn wheel_vel_to_mm_s(&self, value: i16) -> f32 {
        f32::from(value) * self.vel_mm_s_per_unit
    }

    /// mm/s to a SIP wheel velocity, rounded and saturating.
    #[must_use]
    pub fn mm_s_to_wheel_vel(&self, mm_s: f32) -> i16 {
        round_i16(mm_s / self.vel_mm_s_per_unit)
    }

    /// A SIP sonar range in millimetres.
    #[must_use]
    pub fn range_to_mm(&self, value: u16) -> f32 {
        f32::from(value) * self.range_mm_per_unit
    }

    /// Millimetres to a SIP sonar range, rounded and saturating.
    #[must_use]
    pub fn mm_to_range(&self, mm: f32) -> u16 {
        round_u16(mm / self.range_mm_per_unit)
    }

    /// mm/s to a VEL2 wheel value, rounded and saturating.
    #[must_use]
    pub fn mm_s_to_vel2(&self, mm_s: f32) -> i8 {
        round_i8(mm_s / self.vel2_divisor_mm_s)
    }

    /// A VEL2 wheel value in mm/s.
    #[must_use]
    pub fn vel2_to_mm_s(&self, value: i8) -> f32 {
        f32::from(value) * self.vel2_divisor_mm_s
    }

    /// Rotational velocity in deg/s from the two wheel velocities in mm/s, as ARIA derives it
    /// when a SIP has no rotational velocity field.
    #[must_use]
    pub fn wheels_to_rot_vel_deg_s(&self, left_mm_s: f32, right_mm_s: f32) -> f32 {
        const HALF: f32 = 0.5;
        radians_to_degrees((right_mm_s - left_mm_s) * HALF * self.diff_conv)
    }
}
