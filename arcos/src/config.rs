//! The CONFIG packet (id [`CONFIG_PACKET_ID`]) a server sends in reply to
//! [`Command::Config`](crate::Command::Config).
//!
//! Fields and order are those ARIA reads in `ArRobotConfigPacketReader::packetHandler`
//! (AriaCoda `src/ArRobotConfigPacketReader.cpp`). The fields through
//! [`Config::powerbot_charge_threshold`] are what AMRISim writes (`EmulatePioneer.cc`,
//! `case ArCommands::CONFIG`) and are required here; ARIA reads more after them, kept in
//! [`ConfigExtension`] and read as ARIA reads them — a field past the end of the data is
//! zero (or empty, or −128 for the temperature).

use crate::error::{EncodeError, ParseError};
use crate::frame::{Packet, PacketWriter, Reader};

/// Packet id of the CONFIG reply.
pub const CONFIG_PACKET_ID: u8 = 0x20;
/// Sonar transducers per array on a Pioneer 3 (front and rear rings of eight).
pub const SONARS_PER_ARRAY: u8 = 8;
/// The "reset baud" byte's value meaning the robot resets to its default baud rate (ARIA:
/// `myResetBaud = (byte == 2)`).
pub const RESET_BAUD_AUTOBAUD: u8 = 2;
/// The gyro type meaning an analog gyro is fitted (ARIA: `myHasGyro = (type == 1)`).
pub const GYRO_TYPE_ANALOG: u8 = 1;
/// High-temperature shutdown ARIA assumes when the packet does not carry one.
pub const NO_HIGH_TEMPERATURE_SHUTDOWN: i8 = -128;

/// The robot's configuration and current motion settings. Velocities in mm/s and deg/s,
/// accelerations in mm/s² and deg/s², voltages in decivolts.
///
/// Fields and order are those ARIA reads in `ArRobotConfigPacketReader::packetHandler`
/// (AriaCoda `src/ArRobotConfigPacketReader.cpp`). The fields through
/// [`Config::powerbot_charge_threshold`] are what AMRISim writes (`EmulatePioneer.cc`,
/// `case ArCommands::CONFIG`) and are required here; ARIA reads more after them, kept in
/// [`ConfigExtension`] and read as ARIA reads them — a field past the end of the data is
/// zero (or empty, or −128 for the temperature).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Config<'a> {
    /// Robot type, e.g. "Pioneer".
    pub robot_type: &'a str,
    /// Robot subtype, e.g. "p3at".
    pub subtype: &'a str,
    /// Serial number.
    pub serial_number: &'a str,
    /// Four-motor flag (AMRISim: "used to indicate that robot is an AT with P2OS"; ARIA
    /// skips it).
    pub four_motors: u8,
    /// Maximum rotational velocity the robot allows.
    pub rot_vel_top: u16,
    /// Maximum translational velocity the robot allows.
    pub trans_vel_top: u16,
    /// Maximum rotational acceleration the robot allows.
    pub rot_accel_top: u16,
    /// Maximum translational acceleration the robot allows.
    pub trans_accel_top: u16,
    /// Maximum motor PWM.
    pub pwm_max: u16,
    /// Robot name.
    pub name: &'a str,
    /// SIP cycle, ms.
    pub sip_cycle_ms: u8,
    /// Host serial port baud code (0 = 9600 … 4 = 115200).
    pub host_baud: u8,
    /// AUX1 serial port baud code.
    pub aux1_baud: u8,
    /// Gripper fitted (nonzero).
    pub has_gripper: u16,
    /// Front sonar array fitted (nonzero).
    pub front_sonar: u16,
    /// Rear sonar array fitted (nonzero).
    pub rear_sonar: u8,
    /// Low battery alarm, decivolts.
    pub low_battery_dv: u16,
    /// Encoder ticks per revolution setting.
    pub rev_count: u16,
    /// Watchdog time, ms.
    pub watchdog_ms: u16,
    /// Normal motor packets (nonzero).
    pub normal_motor_packets: u8,
    /// Stall PWM limit.
    pub stall_val: u16,
    /// Post-stall idle time, ms.
    pub stall_count: u16,
    /// Joystick translational velocity.
    pub joy_vel: u16,
    /// Joystick rotational velocity.
    pub joy_rot_vel: u16,
    /// Current maximum rotational velocity.
    pub rot_vel_max: u16,
    /// Current maximum translational velocity.
    pub trans_vel_max: u16,
    /// Current rotational acceleration.
    pub rot_accel: u16,
    /// Current rotational deceleration.
    pub rot_decel: u16,
    /// Rotational PID proportional gain.
    pub rot_kp: u16,
    /// Rotational PID derivative gain.
    pub rot_kv: u16,
    /// Rotational PID integral gain.
    pub rot_ki: u16,
    /// Current translational acceleration.
    pub trans_accel: u16,
    /// Current translational deceleration.
    pub trans_decel: u16,
    /// Translational PID proportional gain.
    pub trans_kp: u16,
    /// Translational PID derivative gain.
    pub trans_kv: u16,
    /// Translational PID integral gain.
    pub trans_ki: u16,
    /// Front bumper segments.
    pub front_bumps: u8,
    /// Rear bumper segments.
    pub rear_bumps: u8,
    /// Charger type.
    pub charger: u8,
    /// Sonar cycle, ms.
    pub sonar_cycle_ms: u8,
    /// Baud reset byte ([`RESET_BAUD_AUTOBAUD`] means reset).
    pub reset_baud: u8,
    /// Gyro type ([`GYRO_TYPE_ANALOG`] means fitted).
    pub gyro_type: u8,
    /// Encoder drift factor.
    pub drift_factor: i16,
    /// AUX2 serial port baud code.
    pub aux2_baud: u8,
    /// AUX3 serial port baud code.
    pub aux3_baud: u8,
    /// Encoder ticks per mm.
    pub ticks_mm: u16,
    /// Voltage below which the robot shuts down, decivolts.
    pub shutdown_voltage_dv: u16,
    /// Firmware version string.
    pub firmware_version: &'a str,
    /// Gyro clockwise correction.
    pub gyro_cw: u16,
    /// Gyro counter-clockwise correction.
    pub gyro_ccw: u16,
    /// Kinematics delay, ms.
    pub kinematics_delay: u8,
    /// Maximum lateral velocity the robot allows.
    pub lat_vel_top: u16,
    /// Maximum lateral acceleration the robot allows.
    pub lat_accel_top: u16,
    /// Current maximum lateral velocity.
    pub lat_vel_max: u16,
    /// Current lateral acceleration.
    pub lat_accel: u16,
    /// Current lateral deceleration.
    pub lat_decel: u16,
    /// PowerBot charge threshold.
    pub powerbot_charge_threshold: u16,
    /// The fields newer firmware sends after these; `None` when the packet ends here.
    pub extension: Option<ConfigExtension<'a>>,
}

/// CONFIG fields after [`Config::powerbot_charge_threshold`], in ARIA's reading order.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ConfigExtension<'a> {
    /// Power distribution board port.
    pub pdb_port: u8,
    /// Gyro rate limit, deg/s.
    pub gyro_rate_limit: u16,
    /// High-temperature shutdown, °C.
    pub high_temperature_shutdown: i8,
    /// Power control bits.
    pub power_bits: u16,
    /// Battery type.
    pub battery_type: u8,
    /// Low state-of-charge warning, percent.
    pub state_of_charge_low: u16,
    /// State of charge at which the robot shuts down, percent.
    pub state_of_charge_shutdown: u16,
    /// Firmware bootloader version string.
    pub bootloader_version: &'a str,
    /// Configuration flags.
    pub config_flags: u32,
    /// Gyro firmware version.
    pub gyro_fw_version: i16,
}

impl Default for ConfigExtension<'_> {
    fn default() -> Self {
        Self {
            pdb_port: 0,
            gyro_rate_limit: 0,
            high_temperature_shutdown: NO_HIGH_TEMPERATURE_SHUTDOWN,
            power_bits: 0,
            battery_type: 0,
            state_of_charge_low: 0,
            state_of_charge_shutdown: 0,
            bootloader_version: "",
            config_flags: 0,
            gyro_fw_version: 0,
        }
    }
}

impl<'a> Config<'a> {
    /// Number of sonar transducers the fitted arrays hold.
    #[must_use]
    pub const fn sonar_count(&self) -> u8 {
        let front = if self.front_sonar != 0 {
            SONARS_PER_ARRAY
        } else {
            0
        };
        let rear = if self.rear_sonar != 0 {
            SONARS_PER_ARRAY
        } else {
            0
        };
        front.saturating_add(rear)
    }

    /// Whether the robot resets its baud rate ([`Self::reset_baud`] is
    /// [`RESET_BAUD_AUTOBAUD`]).
    #[must_use]
    pub const fn resets_baud(&self) -> bool {
        self.reset_baud == RESET_BAUD_AUTOBAUD
    }

    /// Whether a gyro is fitted.
    #[must_use]
    pub const fn has_gyro(&self) -> bool {
        self.gyro_type == GYRO_TYPE_ANALOG
    }

    /// Frames this CONFIG packet into `buf` and returns the frame.
    ///
    /// # Errors
    /// [`EncodeError::InvalidString`] for a string with a NUL, [`EncodeError::TooLong`] when
    /// the strings make the packet exceed the limit, [`EncodeError::BufferTooSmall`].
    pub fn encode<'b>(&self, buf: &'b mut [u8]) -> Result<&'b [u8], EncodeError> {
        let mut w = PacketWriter::new(buf, CONFIG_PACKET_ID)?;
        w.cstr(self.robot_type)?;
        w.cstr(self.subtype)?;
        w.cstr(self.serial_number)?;
        w.u8(self.four_motors)?;
        for v in [
            self.rot_vel_top,
            self.trans_vel_top,
            self.rot_accel_top,
            self.trans_accel_top,
            self.pwm_max,
        ] {
            w.u16(v)?;
        }
        w.cstr(self.name)?;
        w.u8(self.sip_cycle_ms)?;
        w.u8(self.host_baud)?;
        w.u8(self.aux1_baud)?;
        w.u16(self.has_gripper)?;
        w.u16(self.front_sonar)?;
        w.u8(self.rear_sonar)?;
        w.u16(self.low_battery_dv)?;
        w.u16(self.rev_count)?;
        w.u16(self.watchdog_ms)?;
        w.u8(self.normal_motor_packets)?;
        for v in [
            self.stall_val,
            self.stall_count,
            self.joy_vel,
            self.joy_rot_vel,
            self.rot_vel_max,
            self.trans_vel_max,
            self.rot_accel,
            self.rot_decel,
            self.rot_kp,
            self.rot_kv,
            self.rot_ki,
            self.trans_accel,
            self.trans_decel,
            self.trans_kp,
            self.trans_kv,
            self.trans_ki,
        ] {
            w.u16(v)?;
        }
        for v in [
            self.front_bumps,
            self.rear_bumps,
            self.charger,
            self.sonar_cycle_ms,
            self.reset_baud,
            self.gyro_type,
        ] {
            w.u8(v)?;
        }
        w.i16(self.drift_factor)?;
        w.u8(self.aux2_baud)?;
        w.u8(self.aux3_baud)?;
        w.u16(self.ticks_mm)?;
        w.u16(self.shutdown_voltage_dv)?;
        w.cstr(self.firmware_version)?;
        w.u16(self.gyro_cw)?;
        w.u16(self.gyro_ccw)?;
        w.u8(self.kinematics_delay)?;
        for v in [
            self.lat_vel_top,
            self.lat_accel_top,
            self.lat_vel_max,
            self.lat_accel,
            self.lat_decel,
            self.powerbot_charge_threshold,
        ] {
            w.u16(v)?;
        }
        if let Some(ext) = &self.extension {
            w.u8(ext.pdb_port)?;
            w.u16(ext.gyro_rate_limit)?;
            w.i8(ext.high_temperature_shutdown)?;
            w.u16(ext.power_bits)?;
            w.u8(ext.battery_type)?;
            w.u16(ext.state_of_charge_low)?;
            w.u16(ext.state_of_charge_shutdown)?;
            w.cstr(ext.bootloader_version)?;
            w.u32(ext.config_flags)?;
            w.i16(ext.gyro_fw_version)?;
        }
        w.finish()
    }

    /// Decodes a CONFIG packet.
    ///
    /// # Errors
    /// [`ParseError::WrongId`], [`ParseError::Truncated`] or
    /// [`ParseError::UnterminatedString`] when a required field is missing,
    /// [`ParseError::InvalidUtf8`].
    pub fn decode(packet: Packet<'a>) -> Result<Self, ParseError> {
        if packet.id != CONFIG_PACKET_ID {
            return Err(ParseError::WrongId { id: packet.id });
        }
        let mut r = Reader::new(packet.data);
        let config = Self {
            robot_type: r.cstr()?,
            subtype: r.cstr()?,
            serial_number: r.cstr()?,
            four_motors: r.u8()?,
            rot_vel_top: r.u16()?,
            trans_vel_top: r.u16()?,
            rot_accel_top: r.u16()?,
            trans_accel_top: r.u16()?,
            pwm_max: r.u16()?,
            name: r.cstr()?,
            sip_cycle_ms: r.u8()?,
            host_baud: r.u8()?,
            aux1_baud: r.u8()?,
            has_gripper: r.u16()?,
            front_sonar: r.u16()?,
            rear_sonar: r.u8()?,
            low_battery_dv: r.u16()?,
            rev_count: r.u16()?,
            watchdog_ms: r.u16()?,
            normal_motor_packets: r.u8()?,
            stall_val: r.u16()?,
            stall_count: r.u16()?,
            joy_vel: r.u16()?,
            joy_rot_vel: r.u16()?,
            rot_vel_max: r.u16()?,
            trans_vel_max: r.u16()?,
            rot_accel: r.u16()?,
            rot_decel: r.u16()?,
            rot_kp: r.u16()?,
            rot_kv: r.u16()?,
            rot_ki: r.u16()?,
            trans_accel: r.u16()?,
            trans_decel: r.u16()?,
            trans_kp: r.u16()?,
            trans_kv: r.u16()?,
            trans_ki: r.u16()?,
            front_bumps: r.u8()?,
            rear_bumps: r.u8()?,
            charger: r.u8()?,
            sonar_cycle_ms: r.u8()?,
            reset_baud: r.u8()?,
            gyro_type: r.u8()?,
            drift_factor: r.i16()?,
            aux2_baud: r.u8()?,
            aux3_baud: r.u8()?,
            ticks_mm: r.u16()?,
            shutdown_voltage_dv: r.u16()?,
            firmware_version: r.cstr()?,
            gyro_cw: r.u16()?,
            gyro_ccw: r.u16()?,
            kinematics_delay: r.u8()?,
            lat_vel_top: r.u16()?,
            lat_accel_top: r.u16()?,
            lat_vel_max: r.u16()?,
            lat_accel: r.u16()?,
            lat_decel: r.u16()?,
            powerbot_charge_threshold: r.u16()?,
            extension: None,
        };
        if r.is_empty() {
            return Ok(config);
        }
        let extension = ConfigExtension {
            pdb_port: r.u8_or_zero(),
            gyro_rate_limit: r.u16_or_zero(),
            high_temperature_shutdown: r.i8_or(NO_HIGH_TEMPERATURE_SHUTDOWN),
            power_bits: r.u16_or_zero(),
            battery_type: r.u8_or_zero(),
            state_of_charge_low: r.u16_or_zero(),
            state_of_charge_shutdown: r.u16_or_zero(),
            bootloader_version: r.cstr_lenient()?,
            config_flags: r.u32_or_zero(),
            gyro_fw_version: r.i16_or_zero(),
        };
        Ok(Self {
            extension: Some(extension),
            ..config
        })
    }
}
