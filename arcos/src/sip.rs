//! The standard motor status packet (SIP) the server sends every cycle.
//!
//! Field order and types are those ARIA reads in `ArRobot::processMotorPacket`
//! (AriaCoda `src/ArRobot.cpp`) and AMRISim writes in `SIPGenerator::getPacket`
//! (`EmulatePioneer.cc`):
//!
//! | field | type | unit |
//! |---|---|---|
//! | x, y | u16 | position ticks; ARIA uses the low 15 bits, wrapping |
//! | heading | i16 | angle units (4096 per revolution) |
//! | left, right wheel velocity | i16 each | mm/s × `VelConvFactor` |
//! | battery | u8 | decivolts |
//! | stall and bumpers | u16 | bits, see [`stall`] |
//! | control (heading setpoint) | i16 | angle units |
//! | flags | u16 | bits, see [`flags`] |
//! | compass | u8 | 2 degrees |
//! | sonar reading count, then per reading: index u8, range u16 | | mm × `RangeConvFactor` |
//!
//! ARIA then reads each of these only while data remains, so a server may stop after any of
//! them: gripper state u8 and analog port u8 (read together as one u16), analog u8, digital
//! in u8, digital out u8 (one group); battery u16 decivolts; charge state u8; rotational
//! velocity i16 tenths of deg/s; fault flags u16; lateral velocity i16; temperature i8 °C;
//! state of charge u8 %; controller time u32 µs; flags3 u32.

use core::fmt;

use crate::error::{EncodeError, ParseError};
use crate::frame::{CHECKSUM_LEN, ID_LEN, MAX_COUNT, Packet, PacketWriter, Reader};

/// SIP id a stopped robot sends.
pub const SIP_ID_STOPPED: u8 = 0x32;
/// SIP id a moving robot sends (ARIA accepts both).
pub const SIP_ID_MOVING: u8 = 0x33;

/// Bytes of a one-byte field.
const BYTE: usize = 1;
/// Bytes of a two-byte field.
const WORD: usize = 2;
/// Bytes of the SIP fields before the sonar readings, the reading count included: x, y,
/// heading, two wheel velocities, battery, stall, control, flags, compass, count.
pub const SIP_FIXED_LEN: usize = 5 * WORD + BYTE + 3 * WORD + BYTE + BYTE;
/// Bytes of one sonar reading (index u8, range u16).
pub const SONAR_READING_LEN: usize = BYTE + WORD;
/// Most sonar readings one SIP can carry within the protocol's packet size.
pub const MAX_SIP_SONAR_READINGS: usize =
    (MAX_COUNT as usize - ID_LEN - CHECKSUM_LEN - SIP_FIXED_LEN) / SONAR_READING_LEN;

/// Bits of the SIP stall-and-bumper word (ARIA `ArRobot::isLeftMotorStalled`,
/// `isRightMotorStalled`, `ArBumpers::processReadings`).
pub mod stall {
    /// Left motor stalled.
    pub const LEFT_MOTOR: u16 = 1 << 0;
    /// Rear bumper segments, one bit each from bit 1 (segment 1) upward.
    pub const REAR_BUMPERS: u16 = 0x00FE;
    /// Right motor stalled.
    pub const RIGHT_MOTOR: u16 = 1 << 8;
    /// Front bumper segments, one bit each from bit 9 (segment 1) upward.
    pub const FRONT_BUMPERS: u16 = 0xFE00;
    /// Shift that brings the rear segments to bit 0.
    pub const REAR_SHIFT: u32 = 1;
    /// Shift that brings the front segments to bit 0.
    pub const FRONT_SHIFT: u32 = 9;
}

/// Bits of the SIP flags word (ARIA `ArRobot::areMotorsEnabled`, `areSonarsEnabledLegacy`,
/// `isEStopPressed`; AMRISim sets all four sonar bits when sonar is on).
pub mod flags {
    /// Motors enabled.
    pub const MOTORS_ENABLED: u16 = 1 << 0;
    /// Sonar arrays enabled (any of bits 1–4).
    pub const SONAR_ENABLED: u16 = 0b1_1110;
    /// Emergency stop pressed or not yet relieved.
    pub const ESTOP: u16 = 1 << 5;
}

/// One sonar reading.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub struct SonarReading {
    /// Transducer number (0 = front left on a Pioneer 3).
    pub index: u8,
    /// Range, mm × `RangeConvFactor` (1.0 on a P3-AT).
    pub range: u16,
}

/// The sonar readings of one SIP: up to [`MAX_SIP_SONAR_READINGS`], stored inline.
#[derive(Clone, Copy)]
pub struct SonarReadings {
    len: u8,
    items: [SonarReading; MAX_SIP_SONAR_READINGS],
}

/// A [`SonarReadings`] is full.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct CapacityError;

impl fmt::Display for CapacityError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "more than {MAX_SIP_SONAR_READINGS} sonar readings for one SIP"
        )
    }
}

impl core::error::Error for CapacityError {}

impl SonarReadings {
    /// No readings.
    #[must_use]
    pub const fn new() -> Self {
        Self {
            len: 0,
            items: [SonarReading { index: 0, range: 0 }; MAX_SIP_SONAR_READINGS],
        }
    }

    /// The readings in `readings`.
    ///
    /// # Errors
    /// [`CapacityError`] when there are more than [`MAX_SIP_SONAR_READINGS`].
    pub fn from_slice(readings: &[SonarReading]) -> Result<Self, CapacityError> {
        let mut out = Self::new();
        for r in readings {
            out.push(*r)?;
        }
        Ok(out)
    }

    /// Appends a reading.
    ///
    /// # Errors
    /// [`CapacityError`] when full.
    pub fn push(&mut self, reading: SonarReading) -> Result<(), CapacityError> {
        let slot = self
            .items
            .get_mut(usize::from(self.len))
            .ok_or(CapacityError)?;
        *slot = reading;
        self.len = self.len.checked_add(1).ok_or(CapacityError)?;
        Ok(())
    }

    /// Removes every reading.
    pub fn clear(&mut self) {
        self.len = 0;
    }

    /// The readings.
    #[must_use]
    pub fn as_slice(&self) -> &[SonarReading] {
        self.items.get(..usize::from(self.len)).unwrap_or(&[])
    }

    /// Number of readings.
    #[must_use]
    pub const fn len(&self) -> usize {
        self.len as usize
    }

    /// Whether there are no readings.
    #[must_use]
    pub const fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// Iterates over the readings.
    pub fn iter(&self) -> core::slice::Iter<'_, SonarReading> {
        self.as_slice().iter()
    }
}

impl Default for SonarReadings {
    fn default() -> Self {
        Self::new()
    }
}

impl PartialEq for SonarReadings {
    fn eq(&self, other: &Self) -> bool {
        self.as_slice() == other.as_slice()
    }
}

impl Eq for SonarReadings {}

impl fmt::Debug for SonarReadings {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_list().entries(self.as_slice()).finish()
    }
}

impl<'a> IntoIterator for &'a SonarReadings {
    type Item = &'a SonarReading;
    type IntoIter = core::slice::Iter<'a, SonarReading>;
    fn into_iter(self) -> Self::IntoIter {
        self.iter()
    }
}

/// The SIP's optional I/O group: gripper, analog and digital ports.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub struct SipIo {
    /// Gripper state (the low byte of ARIA's `AnalogPortSelected` word).
    pub gripper_state: u8,
    /// Selected analog port (the high byte of that word).
    pub analog_port: u8,
    /// Analog reading of the selected port.
    pub analog: u8,
    /// Digital inputs.
    pub digital_in: u8,
    /// Digital outputs.
    pub digital_out: u8,
}

/// The standard motor status packet (SIP), sent every cycle.
///
/// Field order and types are those ARIA reads in `ArRobot::processMotorPacket`
/// (AriaCoda `src/ArRobot.cpp`) and AMRISim writes in `SIPGenerator::getPacket`
/// (`EmulatePioneer.cc`):
///
/// | field | type | unit |
/// |---|---|---|
/// | x, y | u16 | position ticks; ARIA uses the low 15 bits, wrapping |
/// | heading | i16 | angle units (4096 per revolution) |
/// | left, right wheel velocity | i16 each | mm/s × `VelConvFactor` |
/// | battery | u8 | decivolts |
/// | stall and bumpers | u16 | bits, see [`stall`] |
/// | control (heading setpoint) | i16 | angle units |
/// | flags | u16 | bits, see [`flags`] |
/// | compass | u8 | 2 degrees |
/// | sonar reading count, then per reading: index u8, range u16 | | mm × `RangeConvFactor` |
///
/// ARIA then reads each of these only while data remains, so a server may stop after any of
/// them: gripper state u8 and analog port u8 (read together as one u16), analog u8, digital
/// in u8, digital out u8 (one group); battery u16 decivolts; charge state u8; rotational
/// velocity i16 tenths of deg/s; fault flags u16; lateral velocity i16; temperature i8 °C;
/// state of charge u8 %; controller time u32 µs; flags3 u32.
///
/// The `Option` fields after `sonar` are positional: encoding writes them in order and stops
/// at the first `None` (a later `Some` is an [`EncodeError::TailGap`]); decoding fills them
/// while data remains. Bytes after the last known field are ignored, as ARIA does.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Sip {
    /// Sent as [`SIP_ID_MOVING`] when true, [`SIP_ID_STOPPED`] when false.
    pub moving: bool,
    /// x position, ticks (see [`units::wrap_position`](crate::units::wrap_position)).
    pub x: u16,
    /// y position, ticks.
    pub y: u16,
    /// Heading, angle units.
    pub heading: i16,
    /// Left wheel velocity, mm/s × `VelConvFactor`.
    pub left_vel: i16,
    /// Right wheel velocity, mm/s × `VelConvFactor`.
    pub right_vel: i16,
    /// Battery, decivolts (one byte).
    pub battery_dv: u8,
    /// Stall and bumper bits ([`stall`]).
    pub stall_bumpers: u16,
    /// Heading setpoint, angle units.
    pub control: i16,
    /// Status bits ([`flags`]).
    pub flags: u16,
    /// Compass heading, 2 degrees per unit.
    pub compass: u8,
    /// Sonar readings taken since the last SIP.
    pub sonar: SonarReadings,
    /// Gripper, analog and digital ports.
    pub io: Option<SipIo>,
    /// Battery, decivolts (two bytes).
    pub battery_dv_u16: Option<u16>,
    /// Charge state (0 not charging, 1 bulk, 2 overcharge, 3 float).
    pub charge_state: Option<u8>,
    /// Rotational velocity, tenths of deg/s.
    pub rot_vel: Option<i16>,
    /// Fault flags.
    pub fault_flags: Option<u16>,
    /// Lateral velocity, mm/s (0 on a differential-drive robot).
    pub lat_vel: Option<i16>,
    /// Temperature, °C (AMRISim sends −127 when it has none).
    pub temperature: Option<i8>,
    /// State of charge, percent.
    pub state_of_charge: Option<u8>,
    /// Controller time, µs.
    pub controller_time_us: Option<u32>,
    /// Third flags word.
    pub flags3: Option<u32>,
}

impl Sip {
    /// The packet id this SIP is sent with.
    #[must_use]
    pub const fn id(&self) -> u8 {
        if self.moving {
            SIP_ID_MOVING
        } else {
            SIP_ID_STOPPED
        }
    }

    /// Whether the left motor is stalled.
    #[must_use]
    pub const fn left_stalled(&self) -> bool {
        self.stall_bumpers & stall::LEFT_MOTOR != 0
    }

    /// Whether the right motor is stalled.
    #[must_use]
    pub const fn right_stalled(&self) -> bool {
        self.stall_bumpers & stall::RIGHT_MOTOR != 0
    }

    /// Front bumper segments pressed, segment 1 in bit 0.
    #[must_use]
    pub const fn front_bumpers(&self) -> u8 {
        ((self.stall_bumpers & stall::FRONT_BUMPERS) >> stall::FRONT_SHIFT) as u8
    }

    /// Rear bumper segments pressed, segment 1 in bit 0.
    #[must_use]
    pub const fn rear_bumpers(&self) -> u8 {
        ((self.stall_bumpers & stall::REAR_BUMPERS) >> stall::REAR_SHIFT) as u8
    }

    /// Whether the motors are enabled.
    #[must_use]
    pub const fn motors_enabled(&self) -> bool {
        self.flags & flags::MOTORS_ENABLED != 0
    }

    /// Whether the sonar is enabled.
    #[must_use]
    pub const fn sonar_enabled(&self) -> bool {
        self.flags & flags::SONAR_ENABLED != 0
    }

    /// Whether the emergency stop is engaged.
    #[must_use]
    pub const fn estop(&self) -> bool {
        self.flags & flags::ESTOP != 0
    }

    /// Frames this SIP into `buf` and returns the frame.
    ///
    /// # Errors
    /// [`EncodeError::TailGap`], [`EncodeError::TooLong`] when the sonar readings and trailing
    /// fields exceed the packet limit, [`EncodeError::BufferTooSmall`].
    pub fn encode<'b>(&self, buf: &'b mut [u8]) -> Result<&'b [u8], EncodeError> {
        let mut w = PacketWriter::new(buf, self.id())?;
        w.u16(self.x)?;
        w.u16(self.y)?;
        w.i16(self.heading)?;
        w.i16(self.left_vel)?;
        w.i16(self.right_vel)?;
        w.u8(self.battery_dv)?;
        w.u16(self.stall_bumpers)?;
        w.i16(self.control)?;
        w.u16(self.flags)?;
        w.u8(self.compass)?;
        let count = u8::try_from(self.sonar.len()).map_err(|_| EncodeError::TooLong)?;
        w.u8(count)?;
        for r in &self.sonar {
            w.u8(r.index)?;
            w.u16(r.range)?;
        }
        let mut tail = Tail::new(&mut w);
        tail.field(self.io, |w, io| {
            w.u8(io.gripper_state)?;
            w.u8(io.analog_port)?;
            w.u8(io.analog)?;
            w.u8(io.digital_in)?;
            w.u8(io.digital_out)
        })?;
        tail.field(self.battery_dv_u16, PacketWriter::u16)?;
        tail.field(self.charge_state, PacketWriter::u8)?;
        tail.field(self.rot_vel, PacketWriter::i16)?;
        tail.field(self.fault_flags, PacketWriter::u16)?;
        tail.field(self.lat_vel, PacketWriter::i16)?;
        tail.field(self.temperature, PacketWriter::i8)?;
        tail.field(self.state_of_charge, PacketWriter::u8)?;
        tail.field(self.controller_time_us, PacketWriter::u32)?;
        tail.field(self.flags3, PacketWriter::u32)?;
        w.finish()
    }

    /// Decodes a SIP (id [`SIP_ID_STOPPED`] or [`SIP_ID_MOVING`]).
    ///
    /// # Errors
    /// [`ParseError::WrongId`], [`ParseError::Truncated`] when a field is cut short,
    /// [`ParseError::TooManySonarReadings`].
    pub fn decode(packet: Packet<'_>) -> Result<Self, ParseError> {
        let moving = match packet.id {
            SIP_ID_STOPPED => false,
            SIP_ID_MOVING => true,
            id => return Err(ParseError::WrongId { id }),
        };
        let mut r = Reader::new(packet.data);
        let mut sip = Self {
            moving,
            x: r.u16()?,
            y: r.u16()?,
            heading: r.i16()?,
            left_vel: r.i16()?,
            right_vel: r.i16()?,
            battery_dv: r.u8()?,
            stall_bumpers: r.u16()?,
            control: r.i16()?,
            flags: r.u16()?,
            compass: r.u8()?,
            ..Self::default()
        };
        let count = r.u8()?;
        if usize::from(count) > MAX_SIP_SONAR_READINGS {
            return Err(ParseError::TooManySonarReadings { count });
        }
        for _ in 0..count {
            let reading = SonarReading {
                index: r.u8()?,
                range: r.u16()?,
            };
            sip.sonar
                .push(reading)
                .map_err(|_| ParseError::TooManySonarReadings { count })?;
        }
        sip.io = optional(&mut r, |r| {
            Ok(SipIo {
                gripper_state: r.u8()?,
                analog_port: r.u8()?,
                analog: r.u8()?,
                digital_in: r.u8()?,
                digital_out: r.u8()?,
            })
        })?;
        sip.battery_dv_u16 = optional(&mut r, Reader::u16)?;
        sip.charge_state = optional(&mut r, Reader::u8)?;
        sip.rot_vel = optional(&mut r, Reader::i16)?;
        sip.fault_flags = optional(&mut r, Reader::u16)?;
        sip.lat_vel = optional(&mut r, Reader::i16)?;
        sip.temperature = optional(&mut r, Reader::i8)?;
        sip.state_of_charge = optional(&mut r, Reader::u8)?;
        sip.controller_time_us = optional(&mut r, Reader::u32)?;
        sip.flags3 = optional(&mut r, Reader::u32)?;
        Ok(sip)
    }
}

/// Reads an optional trailing field: `None` when no data remains, else the whole field.
fn optional<'a, T>(
    r: &mut Reader<'a>,
    read: impl FnOnce(&mut Reader<'a>) -> Result<T, ParseError>,
) -> Result<Option<T>, ParseError> {
    if r.is_empty() {
        Ok(None)
    } else {
        read(r).map(Some)
    }
}

/// Writes the positional optional fields, refusing a `Some` after a `None`.
struct Tail<'w, 'b> {
    w: &'w mut PacketWriter<'b>,
    ended: bool,
}

impl<'w, 'b> Tail<'w, 'b> {
    fn new(w: &'w mut PacketWriter<'b>) -> Self {
        Self { w, ended: false }
    }

    fn field<T>(
        &mut self,
        value: Option<T>,
        write: impl FnOnce(&mut PacketWriter<'b>, T) -> Result<(), EncodeError>,
    ) -> Result<(), EncodeError> {
        match value {
            None => {
                self.ended = true;
                Ok(())
            }
            Some(_) if self.ended => Err(EncodeError::TailGap),
            Some(v) => write(self.w, v),
        }
    }
}
