//! The simulated P3-AT: kinematics, sonar geometry, collisions, odometry error, and the
//! scenario files' error messages.

use brain_core::io::{Behavior, MotorCommand, Reason, contact};
use host_sim::scenario::{OdometryMode, Scenario};
use host_sim::world::{BODY_LENGTH_MM, Drive, Pose, Rot, SONAR_MAX_MM, SONAR_POSES, Trans, World};

const ARENA: &str = r#"
experiment = "eb-random"
reproduces = "test"
robot_steps = 10

[arena]
width_m = 10.0
height_m = 10.0

[home]
x_m = 5.0
y_m = 5.0
heading_deg = 0.0
"#;

fn world(extra: &str, mode: OdometryMode) -> World {
    let mut s = Scenario::parse(&format!("{ARENA}{extra}")).expect("valid scenario");
    s.robot.odometry = mode;
    World::new(&s, 7)
}

fn cmd(turn_deg: f64, forward_mm: i16) -> MotorCommand {
    MotorCommand {
        turn: (turn_deg / 360.0 * 65536.0).round() as i32 as i16,
        forward_mm,
        speed_mm_s: 400,
        behavior: Behavior::Explore,
        reason: Reason::Bsn,
    }
}

#[test]
fn a_straight_run_and_a_turn_end_where_kinematics_say() {
    let mut w = world("", OdometryMode::None);
    let out = w.execute(&cmd(0.0, 1000));
    let p = w.pose();
    assert!(
        (p.x - 6000.0).abs() < 1.0 && (p.y - 5000.0).abs() < 1e-6,
        "{p:?}"
    );
    assert!(!out.collided);
    // 1 m at 0.4 m/s with 0.3 m/s² up and 0.6 m/s² down: 2.5 s cruising plus the ramps,
    // 1/3 s longer than at constant speed up, 1/6 s down.
    let ideal = 1000.0 / 400.0 + 0.4 / (2.0 * 0.3) + 0.4 / (2.0 * 0.6);
    assert!(
        (out.seconds - ideal).abs() < 0.1,
        "{} s vs {ideal}",
        out.seconds
    );
    w.execute(&cmd(90.0, 500));
    let p = w.pose();
    assert!((p.th - std::f64::consts::FRAC_PI_2).abs() < 1e-3, "{p:?}");
    assert!(
        (p.x - 6000.0).abs() < 1.0 && (p.y - 5500.0).abs() < 1.0,
        "{p:?}"
    );
    // Exact odometry follows exactly, in its own frame (the start pose is the origin).
    let (ox, oy, oth) = w.odometry();
    assert!((ox - 1000.0).abs() < 1.0 && (oy - 500.0).abs() < 1.0);
    assert!((oth - std::f64::consts::FRAC_PI_2).abs() < 1e-3);
    // Backwards.
    w.execute(&cmd(0.0, -300));
    assert!((w.pose().y - 5200.0).abs() < 1.0);
}

#[test]
fn sonar_ranges_match_the_geometry() {
    let mut w = world("", OdometryMode::None);
    // At (5, 5) facing +x: sonar 3 (+10°) sits at (245, 27) mm on the body; the wall x = 10 m
    // is (10000 − 5245) / cos 10° away along its ray.
    let r = w.sonar();
    let (sx, sy, deg) = SONAR_POSES[3];
    let expected = (10_000.0 - (5000.0 + sx)) / deg.to_radians().cos();
    assert!(
        (r[3] as f64 - expected).abs() <= 1.0,
        "{} vs {expected}",
        r[3]
    );
    assert!(sy > 0.0);
    // The side sonars (±90°) see the walls y = 10 m and y = 0, 5 m minus their offset.
    assert_eq!(r[0], (5000.0 - 136.0) as u16);
    assert_eq!(r[7], (5000.0 - 136.0) as u16);
    // Beyond 5 m: no echo.
    w.set_pose(Pose {
        x: 1000.0,
        y: 5000.0,
        th: 0.0,
    });
    assert_eq!(w.sonar()[3], SONAR_MAX_MM as u16);
    // An object (disc of radius 0.25 m) centred on sonar 3's ray, 1.5 m from the transducer:
    // the echo comes from 1.25 m.
    let (cx, cy) = (
        5000.0 + sx + 1500.0 * deg.to_radians().cos(),
        5000.0 + sy + 1500.0 * deg.to_radians().sin(),
    );
    let mut w = world(
        &format!(
            "\n[[objects]]\nname = \"post\"\nx_m = {}\ny_m = {}\n",
            cx / 1000.0,
            cy / 1000.0
        ),
        OdometryMode::None,
    );
    assert!((w.sonar()[3] as f64 - 1250.0).abs() <= 1.0);
}

#[test]
fn the_battery_sensor_reads_above_the_reserve_and_an_empty_battery_moves_nothing() {
    let mut w = world(
        "\n[robot]\nodometry = \"none\"\nodometry_error = 0.0\nbattery_start = 1.0\n\
         battery_per_m = 0.0\nbattery_per_step = 0.0\nbattery_reserve = 0.3\ntick_ms = 10.0\n",
        OdometryMode::None,
    );
    // (charge − reserve) / (1 − reserve), 0 at and below the reserve.
    for (charge, reading) in [(1.0, 1.0), (0.65, 0.5), (0.3, 0.0), (0.1, 0.0)] {
        w.set_battery(charge);
        assert!((w.battery_reading() - reading).abs() < 1e-12, "{charge}");
        assert!(
            (w.sense(1).battery.fraction() - reading).abs() < 1e-4,
            "{charge}"
        );
    }
    // On the reserve the robot still drives; with no charge at all it stands.
    w.set_battery(0.1);
    assert!(w.execute(&cmd(0.0, 500)).driven_mm > 499.0);
    w.set_battery(0.0);
    let before = w.pose();
    let out = w.execute(&cmd(90.0, 1000));
    assert_eq!((out.driven_mm, out.collided), (0.0, false));
    assert_eq!(w.pose(), before);
    assert!(w.battery_empty());
}

#[test]
fn a_collision_stops_the_robot_and_sets_the_stall_bits() {
    let mut w = world(
        "\n[[arena.boxes]]\nx_m = 6.0\ny_m = 4.0\nwidth_m = 1.0\nheight_m = 2.0\n",
        OdometryMode::None,
    );
    let out = w.execute(&cmd(0.0, 1000));
    assert!(out.collided);
    // The front of the body (half its length ahead of the centre) stops at the box face.
    let front = w.pose().x + BODY_LENGTH_MM / 2.0;
    assert!(front <= 6000.0 && front > 5990.0, "front at {front}");
    let f = w.sense(1);
    assert_eq!(
        f.contact & (contact::STALL_LEFT | contact::STALL_RIGHT | contact::BUMP_FRONT),
        contact::STALL_LEFT | contact::STALL_RIGHT | contact::BUMP_FRONT
    );
    // Walls too.
    let mut w = world("", OdometryMode::None);
    w.execute(&cmd(180.0, 1000));
    for _ in 0..6 {
        w.execute(&cmd(0.0, 1000));
    }
    assert!(w.pose().x - BODY_LENGTH_MM / 2.0 >= 0.0);
    assert!(w.sense(2).contact != 0);
    // Pressed against the wall it cannot swing round (its corners reach 402 mm from the
    // centre); backing off clears the bits.
    assert!(w.execute(&cmd(90.0, 0)).collided);
    assert!(!w.execute(&cmd(0.0, -500)).collided);
    assert_eq!(w.sense(3).contact, 0);
}

/// Steps `d` on `w` for `seconds` of simulated time.
fn drive_for(w: &mut World, d: &mut Drive, seconds: f64) {
    let ticks = (seconds / w.tick_s()).round() as u32;
    for _ in 0..ticks {
        w.step_drive(d);
    }
}

#[test]
fn a_drive_in_position_mode_moves_as_a_whole_command_does() {
    // HEAD then MOVE at the command's speed end on the pose `execute` reaches, tick for tick
    // (exact odometry, so that the odometry heading HEAD steers by is the true one).
    for (turn, forward) in [(90.0, 1000), (-135.0, 400), (30.0, -700), (0.0, 1500)] {
        let mut whole = world("", OdometryMode::None);
        let c = cmd(turn, forward);
        whole.execute(&c);
        let mut stepped = world("", OdometryMode::None);
        let mut d = Drive::new();
        d.rot = Rot::Heading(c.turn as f64 / 65536.0 * std::f64::consts::TAU);
        drive_for(&mut stepped, &mut d, 10.0);
        d.rot = Rot::Velocity(0.0);
        d.trans_max = c.speed_mm_s as f64;
        d.trans = Trans::Move {
            left_mm: forward as f64,
        };
        drive_for(&mut stepped, &mut d, 10.0);
        let (a, b) = (whole.pose(), stepped.pose());
        assert!(
            (a.x - b.x).abs() < 1e-6 && (a.y - b.y).abs() < 1e-6 && (a.th - b.th).abs() < 1e-9,
            "turn {turn}, forward {forward}: {a:?} vs {b:?}"
        );
        assert_eq!(d.velocity(), (0.0, 0.0));
    }
}

#[test]
fn a_drive_in_velocity_mode_ramps_within_the_limits() {
    let mut w = world("", OdometryMode::None);
    let mut d = Drive::new();
    d.trans = Trans::Velocity(300.0);
    // 300 mm/s reached after 1 s at 0.3 m/s²: 150 mm, then 300 mm in the next second.
    drive_for(&mut w, &mut d, 2.0);
    assert!((d.velocity().0 - 300.0).abs() < 1e-9);
    assert!((w.pose().x - 5450.0).abs() < 2.0, "{:?}", w.pose());
    // Above the top speed: clamped to 600 mm/s.
    d.trans = Trans::Velocity(2000.0);
    drive_for(&mut w, &mut d, 2.0);
    assert!((d.velocity().0 - 600.0).abs() < 1e-9);
    // Stop: 0.6 m/s² down, 1 s.
    d.stop();
    drive_for(&mut w, &mut d, 1.05);
    assert_eq!(d.velocity().0, 0.0);
    // Turning on the spot at 0.5 rad/s for 2 s after the ramp (0.29 s at 1.74 rad/s²).
    let th0 = w.pose().th;
    d.rot = Rot::Velocity(0.5);
    drive_for(&mut w, &mut d, 2.0);
    let turned = w.pose().th - th0;
    let ideal = 0.5 * 2.0 - 0.5 * 0.5 / (2.0 * 1.74);
    assert!((turned - ideal).abs() < 0.01, "{turned} vs {ideal}");
    // The odometry resets to the origin and goes on from there.
    w.reset_odometry();
    assert_eq!(w.odometry(), (0.0, 0.0, 0.0));
    d.halt();
    assert_eq!(d.velocity(), (0.0, 0.0));
}

#[test]
fn a_drive_into_a_wall_stalls_and_stays_clear() {
    let mut w = world("", OdometryMode::None);
    let mut d = Drive::new();
    d.trans = Trans::Velocity(600.0);
    let mut blocked = 0;
    for _ in 0..2000 {
        if !w.step_drive(&mut d) {
            blocked += 1;
        }
    }
    assert!(d.stalled && blocked > 100, "{blocked}");
    let front = w.pose().x + BODY_LENGTH_MM / 2.0;
    assert!(front <= 10_000.0 && front > 9_990.0, "front at {front}");
    // Backing off is free.
    d.stalled = false;
    d.trans = Trans::Velocity(-200.0);
    drive_for(&mut w, &mut d, 1.0);
    assert!(!d.stalled);
    // A MOVE into the wall is given up at the first blocked tick, as a command is.
    d.trans = Trans::Move { left_mm: 2000.0 };
    drive_for(&mut w, &mut d, 5.0);
    assert!(d.stalled);
    assert_eq!(d.trans, Trans::Velocity(0.0));
    assert_eq!(d.velocity(), (0.0, 0.0));
}

/// Relative odometry error of a 1 m straight run, for many seeds.
fn run_errors(mode: OdometryMode) -> Vec<f64> {
    (0..200)
        .map(|seed| {
            let mut s = Scenario::parse(ARENA).unwrap();
            s.robot.odometry = mode;
            let mut w = World::new(&s, seed);
            w.execute(&cmd(0.0, 1000));
            let (ox, _, _) = w.odometry();
            ox / (w.pose().x - 5000.0) - 1.0
        })
        .collect()
}

#[test]
fn odometry_error_statistics_match_the_mode() {
    let stats = |e: &[f64]| {
        let mean = e.iter().sum::<f64>() / e.len() as f64;
        let sd = (e.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / e.len() as f64).sqrt();
        let max = e.iter().fold(0.0f64, |m, x| m.max(x.abs()));
        (mean, sd, max)
    };
    // None: exact.
    assert!(stats(&run_errors(OdometryMode::None)).2 < 1e-9);
    // Constant: every increment scaled by 1 + 0.0075.
    let (mean, sd, _) = stats(&run_errors(OdometryMode::Constant));
    assert!((mean - 0.0075).abs() < 1e-6 && sd < 1e-9);
    // Random at init: one uniform error in ±0.0075 per run — sd 0.0075/√3 = 0.00433.
    let (mean, sd, max) = stats(&run_errors(OdometryMode::RandomInit));
    assert!(
        mean.abs() < 0.001 && (sd - 0.00433).abs() < 0.0006 && max <= 0.0075,
        "{mean} {sd}"
    );
    // Random each update (100 ms): the errors of the 30 or so updates of a run average out:
    // sd ≈ 0.00433 / √30 ≈ 0.0008.
    let (mean, sd, max) = stats(&run_errors(OdometryMode::RandomEachUpdate));
    assert!(
        mean.abs() < 0.0003 && sd < 0.0015 && sd > 0.0003 && max <= 0.0075,
        "{mean} {sd}"
    );
}

#[test]
fn scenario_errors_name_the_field_and_the_file() {
    let dir = std::env::temp_dir().join(format!("flybrain-scenario-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let cases = [
        (format!("{ARENA}\nwheels = 4\n"), "unknown field `wheels`"),
        (
            ARENA.replace("width_m = 10.0", "width_m = -1.0"),
            "arena.width_m",
        ),
        (
            format!("{ARENA}\n[[objects]]\nname = \"far\"\nx_m = 12.0\ny_m = 1.0\n"),
            "objects[0].x_m/y_m",
        ),
        (
            format!("{ARENA}\n[[objects]]\nname = \"x\"\nx_m = 1.0\ny_m = 1.0\nodor = 3\n"),
            "odor channel 3",
        ),
        (
            format!(
                "{ARENA}\n[[objects]]\nname = \"x\"\nx_m = 1.0\ny_m = 1.0\neffect = \"punishment\"\n"
            ),
            "effect_radius_m",
        ),
        (
            format!("{ARENA}\n[brain]\ntargets = [\"nobody\"]\n"),
            "brain.targets[0]",
        ),
        (ARENA.replace("\"eb-random\"", "\"eb-walk\""), "eb-walk"),
        (
            format!(
                "{ARENA}\n[robot]\nodometry = \"none\"\nodometry_error = 0.0\nbattery_start = 1.0\n\
                 battery_per_m = 0.0\nbattery_per_step = 0.0\nbattery_reserve = 1.0\ntick_ms = 10.0\n"
            ),
            "robot.battery_reserve",
        ),
        (
            format!(
                "{ARENA}\n[[arena.boxes]]\nx_m = 4.8\ny_m = 5.3\nwidth_m = 1.0\nheight_m = 1.0\n"
            ),
            "overlaps `arena.boxes[0]`",
        ),
        (
            format!(
                "{ARENA}\n[[arena.boxes]]\nx_m = 1.0\ny_m = 1.0\nwidth_m = 2.0\nheight_m = 2.0\n\
                 [[objects]]\nname = \"hidden\"\nx_m = 2.0\ny_m = 2.0\n"
            ),
            "lies inside `arena.boxes[0]`",
        ),
        // The model's parameters (host_sim::model).
        (
            format!("{ARENA}\n[brain.mb]\ng_inn = 60.0\n"),
            "field `brain.mb.g_inn`: unknown",
        ),
        (
            format!("{ARENA}\n[brain.mb.stdp]\ntau_plus = 0.0\n"),
            "field `brain.mb.stdp.tau_plus`",
        ),
        (
            format!(
                "{ARENA}\n[brain]\nhome_radius_m = 0.6\n[brain.motion]\nhome_radius_mm = 500\n"
            ),
            "disagrees with `brain.motion.home_radius_mm`",
        ),
        (
            format!("{ARENA}\n[brain]\nvision_range_m = 3.0\n[brain.pb]\nrange_mm = 4000\n"),
            "disagrees with `brain.pb.range_mm`",
        ),
    ];
    for (i, (text, needle)) in cases.iter().enumerate() {
        let path = dir.join(format!("case{i}.toml"));
        std::fs::write(&path, text).unwrap();
        let err = Scenario::load(&path).expect_err(needle).to_string();
        assert!(err.contains(needle), "{err}");
        assert!(err.contains(&path.display().to_string()), "{err}");
    }
    let missing = Scenario::load(&dir.join("nope.toml"))
        .unwrap_err()
        .to_string();
    assert!(missing.contains("nope.toml") && missing.contains("cannot read"));
}

#[test]
fn every_shipped_scenario_is_valid() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenarios");
    let mut n = 0;
    for e in std::fs::read_dir(&dir).unwrap() {
        let p = e.unwrap().path();
        if p.extension().is_some_and(|x| x == "toml") {
            Scenario::load(&p).unwrap_or_else(|e| panic!("{e}"));
            n += 1;
        }
    }
    assert_eq!(n, 7);
}

#[test]
fn a_robot_or_sensors_table_with_one_field_takes_the_defaults_for_the_rest() {
    let s = Scenario::parse(&format!(
        "{ARENA}\n[robot]\nbattery_per_step = 0.01\n[sensors]\nvision_range_m = 3.0\n"
    ))
    .unwrap_or_else(|e| panic!("{e}"));
    let (robot, sensors) = (
        host_sim::scenario::Robot::default(),
        host_sim::scenario::Sensors::default(),
    );
    assert_eq!(s.robot.battery_per_step, 0.01);
    assert_eq!(s.robot.odometry_error, robot.odometry_error);
    assert_eq!(s.robot.tick_ms, robot.tick_ms);
    assert_eq!(s.sensors.vision_range_m, 3.0);
    assert_eq!(s.sensors.odor, sensors.odor);
}
