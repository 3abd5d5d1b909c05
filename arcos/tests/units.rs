//! Unit conversions.

use arcos::units::{
    self, ANGLE_UNITS_PER_REVOLUTION, P3AT, angle_units_to_degrees, decivolts_to_volts,
    deg_s_to_sip_rot_vel, degrees_to_angle_units, normalize_angle_units, position_delta,
    sip_rot_vel_to_deg_s, volts_to_decivolts, wrap_position,
};
use proptest::prelude::*;

fn close(a: f32, b: f32, tolerance: f32) -> bool {
    (a - b).abs() <= tolerance
}

#[test]
fn angles() {
    assert_eq!(degrees_to_angle_units(0.0), 0);
    assert_eq!(degrees_to_angle_units(90.0), 1024);
    assert_eq!(degrees_to_angle_units(-90.0), -1024);
    assert_eq!(degrees_to_angle_units(180.0), -2048);
    assert_eq!(degrees_to_angle_units(360.0), 0);
    assert_eq!(degrees_to_angle_units(450.0), 1024);
    assert_eq!(degrees_to_angle_units(f32::NAN), 0);
    assert_eq!(normalize_angle_units(ANGLE_UNITS_PER_REVOLUTION + 5), 5);
    assert_eq!(normalize_angle_units(2047), 2047);
    assert_eq!(normalize_angle_units(2048), -2048);
    assert!(close(angle_units_to_degrees(1024), 90.0, 1e-4));
    assert!(close(angle_units_to_degrees(-2048), -180.0, 1e-4));
    // ARIA's factor is 2π/4096 rounded: a quarter turn is within 0.01° of 90°.
    assert!(close(
        units::radians_to_degrees(P3AT.angle_units_to_radians(1024)),
        90.0,
        0.01
    ));
    assert!(close(
        units::degrees_to_radians(180.0),
        core::f32::consts::PI,
        1e-6
    ));
}

#[test]
fn positions_wrap_at_15_bits() {
    assert_eq!(wrap_position(0), 0);
    assert_eq!(wrap_position(0x7fff), 0x7fff);
    assert_eq!(wrap_position(0x8000), 0);
    assert_eq!(wrap_position(-1), 0x7fff);
    // Only the low 15 bits count, and a jump past 0x1000 ticks is a wrap.
    assert_eq!(position_delta(0x7ff0, 0x0010), 0x20);
    assert_eq!(position_delta(0x0010, 0x7ff0), -0x20);
    assert_eq!(position_delta(0x8005, 0x0007), 2);
    assert_eq!(position_delta(100, 100 + 0x1000), 0x1000);
    assert_eq!(position_delta(100, 100 + 0x1001), 0x1001 - 0x8000);
    // 1 m on a P3-AT is 2150.5 ticks of 0.465 mm, rounded away from zero.
    assert_eq!(P3AT.mm_to_position(1000.0), 2151);
    assert_eq!(P3AT.mm_to_position(-1000.0), 0x8000 - 2151);
    assert!(close(P3AT.position_to_mm(2151), 1000.215, 1e-3));
    assert!(close(P3AT.position_delta_mm(0x7fff, 1), 0.93, 1e-4));
    // Positions ten wraps away come out wrapped.
    let far = (10.0 * 0x8000 as f32 + 7.0) * 0.465;
    assert_eq!(P3AT.mm_to_position(far), 7);
}

#[test]
fn velocities_ranges_battery() {
    assert_eq!(P3AT.mm_s_to_wheel_vel(250.4), 250);
    assert_eq!(P3AT.mm_s_to_wheel_vel(1e9), i16::MAX);
    assert!(close(P3AT.wheel_vel_to_mm_s(-120), -120.0, 0.0));
    assert_eq!(P3AT.mm_to_range(5000.0), 5000);
    assert_eq!(P3AT.mm_to_range(-3.0), 0);
    assert!(close(P3AT.range_to_mm(1500), 1500.0, 0.0));
    assert_eq!(P3AT.mm_s_to_vel2(200.0), 10);
    assert_eq!(P3AT.mm_s_to_vel2(-5000.0), i8::MIN);
    assert!(close(P3AT.vel2_to_mm_s(-5), -100.0, 0.0));
    assert_eq!(deg_s_to_sip_rot_vel(-7.5), -75);
    assert!(close(sip_rot_vel_to_deg_s(-75), -7.5, 1e-6));
    assert_eq!(volts_to_decivolts(12.9), 129);
    assert!(close(decivolts_to_volts(126), 12.6, 1e-5));
    // Equal and opposite wheels of 100 mm/s turn a P3-AT at 0.34 rad/s, about 19.5°/s.
    assert!(close(
        P3AT.wheels_to_rot_vel_deg_s(-100.0, 100.0),
        19.48,
        0.01
    ));
    assert_eq!(units::COMPASS_DEGREES_PER_UNIT, 2);
}

proptest! {
    #[test]
    fn angle_round_trip(units in -2048i16..=2047) {
        prop_assert_eq!(degrees_to_angle_units(angle_units_to_degrees(units)), units);
    }

    #[test]
    fn position_round_trip(ticks in 0u16..=0x7fff) {
        let mm = P3AT.position_to_mm(ticks);
        prop_assert_eq!(P3AT.mm_to_position(mm), ticks);
    }

    /// ARIA recovers any movement up to the wrap threshold per SIP, across the wrap.
    #[test]
    fn delta_recovers_small_moves(start in any::<i32>(), step in -0x1000i32..=0x1000) {
        let a = wrap_position(start);
        let b = wrap_position(start.wrapping_add(step));
        prop_assert_eq!(position_delta(a, b), step);
    }

    #[test]
    fn conversions_never_panic(x in any::<f32>()) {
        let _ = degrees_to_angle_units(x);
        let _ = P3AT.mm_to_position(x);
        let _ = P3AT.mm_s_to_wheel_vel(x);
        let _ = P3AT.mm_to_range(x);
        let _ = P3AT.mm_s_to_vel2(x);
        let _ = deg_s_to_sip_rot_vel(x);
        let _ = volts_to_decivolts(x);
    }
}
