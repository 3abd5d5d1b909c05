//! The whole brain (`Brain::step`): homing, obstacle avoidance, escapes, targets,
//! determinism, size, and fixed point against f64 on one scripted frame sequence.

use brain_core::behavior::DEGREE;
use brain_core::io::{SONARS, contact};
use brain_core::objects::{BLUE_T, GREEN_T};
use brain_core::{
    Behavior, Brain, BrainConfig, BrainDerived, Detection, Fixed, Level, Odometry, PreparedConfig,
    Reason, Scalar, SensorFrame,
};

mod common;
use common::{Splitmix, heading_u16};

/// The robot's true pose in a test world without walls; odometry is exact.
#[derive(Clone, Copy, Debug)]
struct Pose {
    x: f64,
    y: f64,
    /// Radians.
    th: f64,
}

impl Pose {
    const HOME: Pose = Pose {
        x: 0.0,
        y: 0.0,
        th: 0.0,
    };

    fn odometry(&self) -> Odometry {
        Odometry {
            x_mm: self.x.round() as i32,
            y_mm: self.y.round() as i32,
            heading: heading_u16(self.th),
        }
    }

    /// Carries out a command exactly: turn in place, then drive.
    fn apply(&mut self, turn: i16, forward_mm: i16) {
        self.th += turn as f64 / 65536.0 * std::f64::consts::TAU;
        self.x += forward_mm as f64 * self.th.cos();
        self.y += forward_mm as f64 * self.th.sin();
    }
}

fn frame(seq: u32, pose: &Pose, battery: f64) -> SensorFrame {
    SensorFrame {
        seq,
        odometry: pose.odometry(),
        battery: Level::from_fraction(battery),
        sonar_mm: [5000; SONARS],
        ..SensorFrame::default()
    }
}

/// Drives the robot (ignoring the brain) to `target` in a few legs, then lets the brain act
/// with an empty battery; returns the final distance from home and the robot steps taken.
fn home_from<S: Scalar>(target: Pose, seed: u64) -> (f64, usize) {
    let mut brain = Brain::<S, 2>::new(&BrainConfig::ellipsoid(), seed);
    let mut pose = Pose::HOME;
    let mut seq = 0;
    brain.step(&frame(seq, &pose, 0.0));
    // Scripted legs out: 10 equal steps to the target, then its heading.
    let (dx, dy) = (target.x / 10.0, target.y / 10.0);
    for _ in 0..10 {
        pose.x += dx;
        pose.y += dy;
        seq += 1;
        brain.step(&frame(seq, &pose, 0.0));
    }
    pose.th = target.th;
    for steps in 0..300 {
        seq += 1;
        let out = brain.step(&frame(seq, &pose, 0.0));
        let c = out.command;
        if c.behavior == Behavior::Rest && c.reason == Reason::Eb {
            return (pose.x.hypot(pose.y), steps);
        }
        assert!(
            matches!(c.behavior, Behavior::Homing | Behavior::Rest),
            "{c:?} at step {steps}"
        );
        pose.apply(c.turn, c.forward_mm);
    }
    panic!("never reached home from {target:?}");
}

#[test]
fn homing_from_50_random_poses_ends_within_the_home_radius() {
    let radius = BrainConfig::ellipsoid().motion.home_radius_mm as f64;
    let mut rng = Splitmix(11);
    let mut worst: f64 = 0.0;
    for k in 0..50 {
        let r = 1000.0 + 19_000.0 * rng.unit();
        let a = std::f64::consts::TAU * rng.unit();
        let target = Pose {
            x: r * a.cos(),
            y: r * a.sin(),
            th: std::f64::consts::TAU * rng.unit(),
        };
        for (d, steps) in [home_from::<Fixed>(target, k), home_from::<f64>(target, k)] {
            assert!(d <= radius, "ended {d:.0} mm from home, from {target:?}");
            assert!(steps <= 30, "{steps} robot steps from {r:.0} mm");
            worst = worst.max(d);
        }
    }
    println!("homing from 50 poses 1–20 m out: worst final distance {worst:.0} mm");
}

/// A brain past its initial escape reaction, exploring at the origin.
fn exploring_brain() -> (Brain<Fixed, 2>, Pose, u32) {
    let mut brain = Brain::<Fixed, 2>::new(&BrainConfig::olfactory(), 3);
    let pose = Pose::HOME;
    let mut seq = 0;
    for _ in 0..5 {
        brain.step(&frame(seq, &pose, 1.0));
        seq += 1;
    }
    (brain, pose, seq)
}

/// A brain homing on an empty battery, 5 m out, facing home.
fn homing_brain() -> (Brain<Fixed, 2>, Pose, u32) {
    let mut brain = Brain::<Fixed, 2>::new(&BrainConfig::ellipsoid(), 3);
    let mut pose = Pose::HOME;
    let mut seq = 0;
    for _ in 0..6 {
        brain.step(&frame(seq, &pose, 0.0));
        pose.x += 1000.0;
        seq += 1;
    }
    pose.th = std::f64::consts::PI;
    let c = brain.step(&frame(seq, &pose, 0.0)).command;
    assert_eq!(c.behavior, Behavior::Homing);
    assert!(c.turn.unsigned_abs() < 2, "faces home: {c:?}");
    (brain, pose, seq + 1)
}

#[test]
fn obstacle_avoidance_turns_away_from_a_close_front_echo() {
    // An echo 450 mm out at ±10° or ±30° lies in the robot's path home (within its 320 mm
    // half-corridor): the robot turns to the freer side instead.
    for (sonar, expect_left) in [(2usize, false), (3, false), (4, true), (5, true)] {
        let (mut brain, pose, seq) = homing_brain();
        let mut f = frame(seq, &pose, 0.0);
        f.sonar_mm[sonar] = 450;
        let c = brain.step(&f).command;
        assert_eq!(
            (c.behavior, c.reason),
            (Behavior::AvoidObstacle, Reason::Sonar),
            "sonar {sonar}: {c:?}"
        );
        assert_eq!(c.turn > 0, expect_left, "sonar {sonar}: {c:?}");
        assert!(c.turn.unsigned_abs() as i32 >= 45 * DEGREE, "{c:?}");
    }
    // An echo off the path (±50°, 450 mm: 345 mm to the side) does not deflect homing.
    let (mut brain, pose, seq) = homing_brain();
    let mut f = frame(seq, &pose, 0.0);
    f.sonar_mm[1] = 450;
    assert_eq!(brain.step(&f).command.behavior, Behavior::Homing);
    // A bump backs the robot off.
    let (mut brain, pose, seq) = homing_brain();
    let mut f = frame(seq, &pose, 0.0);
    f.contact = contact::BUMP_FRONT | contact::STALL_LEFT;
    let c = brain.step(&f).command;
    assert_eq!(
        (c.behavior, c.reason),
        (Behavior::AvoidObstacle, Reason::Contact)
    );
    assert!(c.forward_mm < 0);
}

#[test]
fn no_drive_runs_into_an_echo() {
    let (mut brain, pose, mut seq) = exploring_brain();
    for _ in 0..50 {
        let mut f = frame(seq, &pose, 1.0);
        f.sonar_mm = [900; SONARS];
        let c = brain.step(&f).command;
        // 900 mm of room everywhere, 400 mm clearance: never more than 500 mm.
        assert!(c.forward_mm.unsigned_abs() <= 500, "{c:?}");
        seq += 1;
    }
}

fn sighting(features: brain_core::VisualFeatures, distance_mm: u16, bearing_deg: f64) -> Detection {
    Detection {
        distance_mm,
        bearing: (bearing_deg / 360.0 * 65536.0).round() as i32 as i16,
        features,
    }
}

#[test]
fn a_punished_odor_or_a_dangerous_sight_makes_the_robot_escape() {
    // The MB's reflex: punishment drives the Escape neuron.
    let (mut brain, pose, seq) = exploring_brain();
    let mut f = frame(seq, &pose, 1.0);
    f.punishment = Level::FULL;
    let c = brain.step(&f).command;
    assert_eq!(
        (c.behavior, c.reason),
        (Behavior::Escape, Reason::Mb),
        "{c:?}"
    );
    assert!(
        c.turn.unsigned_abs() as i32 >= 135 * DEGREE,
        "turns round: {c:?}"
    );

    // The FB: a green T punished three times is dangerous; seen at +30°, the robot turns to
    // put it behind.
    let (mut brain, pose, mut seq) = exploring_brain();
    for _ in 0..3 {
        let mut f = frame(seq, &pose, 1.0);
        f.detections.push(sighting(GREEN_T, 1500, 0.0)).unwrap();
        f.punishment = Level::FULL;
        brain.step(&f);
        seq += 1;
        for _ in 0..4 {
            brain.step(&frame(seq, &pose, 1.0));
            seq += 1;
        }
    }
    assert!(brain.fb().is_dangerous(&GREEN_T));
    let mut f = frame(seq, &pose, 1.0);
    f.detections.push(sighting(GREEN_T, 3000, 30.0)).unwrap();
    let c = brain.step(&f).command;
    assert_eq!(
        (c.behavior, c.reason),
        (Behavior::Escape, Reason::Fb),
        "{c:?}"
    );
    let away = -150 * 65536 / 360;
    assert!((c.turn as i32 - away).abs() <= DEGREE, "{c:?}");
}

#[test]
fn a_target_is_approached_recognised_and_reported() {
    let mut brain = Brain::<Fixed, 2>::new(&BrainConfig::rescue(), 5);
    let mut pose = Pose::HOME;
    let target = (6000.0, 2000.0);
    let mut approached = false;
    for seq in 0..60 {
        let (dx, dy) = (target.0 - pose.x, target.1 - pose.y);
        let mut f = frame(seq, &pose, 1.0);
        let d = dx.hypot(dy);
        let bearing = (dy.atan2(dx) - pose.th).to_degrees();
        if d < 2500.0 {
            f.detections
                .push(sighting(BLUE_T, d.round() as u16, bearing))
                .unwrap();
        }
        let c = brain.step(&f).command;
        approached |= c.behavior == Behavior::Approach && c.reason == Reason::Pb;
        if !brain.report().is_empty() {
            break;
        }
        // Head for the target after the initial escape, so that it comes into view.
        if seq == 4 {
            pose = Pose {
                x: 4500.0,
                y: 1500.0,
                th: 0.3,
            };
            // Odometry jumps: the brain integrates it like any move.
        } else {
            pose.apply(c.turn, c.forward_mm);
        }
    }
    assert!(approached, "never approached the blue T");
    let report = brain.report();
    assert_eq!(report.len(), 1);
    let t = report[0];
    assert_eq!(t.template, 0, "the blue T is the first template");
    let err = ((t.x_mm as f64 - target.0).hypot(t.y_mm as f64 - target.1)).round();
    assert!(err <= 5.0, "reported {t:?}, {err} mm off");
}

/// A scripted, open-loop frame sequence that exercises every structure: odor and punishment
/// bursts, rewards, T objects in view, sonar echoes, the odd bump, and the battery. It is made
/// of episodes of 100 robot steps shaped like the paper's rescue run (low battery after about
/// 65 robot steps): the path wanders out for 70 steps and then heads home (as a homing robot
/// would, so that the behavior evaluation sees homing succeed); the battery falls 1.2 % per
/// robot step and is full again at the start of the next episode.
fn scripted_frames(n: u32) -> Vec<SensorFrame> {
    let mut rng = Splitmix(2024);
    let mut pose = Pose::HOME;
    (0..n)
        .map(|seq| {
            let t = seq % 100;
            let wander = ((rng.unit() - 0.5) * 16384.0) as i16;
            let turn = if t < 70 {
                wander
            } else {
                let home = (-pose.y).atan2(-pose.x) - pose.th;
                let home = (home / std::f64::consts::TAU * 65536.0).round() as i64 as i16;
                home.wrapping_add(wander / 4)
            };
            pose.apply(turn, (rng.unit() * 800.0) as i16);
            let battery = (1.0 - 0.012 * t as f64).max(0.0);
            let mut f = frame(seq, &pose, battery);
            let phase = seq % 40;
            if (5..12).contains(&phase) {
                f.odor[0] = Level::from_fraction(0.6 + 0.05 * (phase - 5) as f64);
            }
            if (10..12).contains(&phase) {
                f.punishment = Level::from_fraction(0.8);
            }
            if (20..26).contains(&phase) {
                f.odor[1] = Level::from_fraction(0.9);
                if seq % 80 < 40 {
                    f.reward = Level::from_fraction(0.7);
                }
            }
            if (28..34).contains(&phase) {
                let object = if seq % 120 < 40 { GREEN_T } else { BLUE_T };
                f.detections
                    .push(sighting(object, 3000 - 300 * (phase - 28) as u16, 20.0))
                    .unwrap();
                if object == GREEN_T && phase >= 32 {
                    f.punishment = Level::from_fraction(0.6);
                }
            }
            if rng.unit() < 0.1 {
                f.sonar_mm[(rng.next() % 16) as usize] = 300 + (rng.next() % 600) as u16;
            }
            if rng.unit() < 0.01 {
                f.contact = contact::BUMP_FRONT;
            }
            f
        })
        .collect()
}

#[test]
fn same_seed_same_digests_different_seed_different_digests() {
    let frames = scripted_frames(300);
    let run = |seed| {
        let mut b = Brain::<Fixed, 2>::new(&BrainConfig::rescue(), seed);
        frames
            .iter()
            .map(|f| b.step(f).telemetry.digest)
            .collect::<Vec<_>>()
    };
    let (a, b, c) = (run(1), run(1), run(2));
    assert_eq!(a, b);
    assert_ne!(a, c);
    assert!(a.iter().zip(&c).filter(|(x, y)| x == y).count() < 5);
    // The digest follows the state: after one differing frame the digests differ exactly
    // when the states do (the fixed-point networks may fall back into the same state).
    let mut original = Brain::<Fixed, 2>::new(&BrainConfig::rescue(), 1);
    let mut brain = Brain::<Fixed, 2>::new(&BrainConfig::rescue(), 1);
    let mut changed = frames.clone();
    changed[100].odor[1] = Level::from_fraction(0.61);
    let mut differ = 0;
    for (k, (f, g)) in frames.iter().zip(&changed).enumerate() {
        let (x, y) = (
            original.step(f).telemetry.digest,
            brain.step(g).telemetry.digest,
        );
        assert_eq!(x == y, original == brain, "robot step {k}");
        if k == 100 {
            assert_ne!(x, y, "the changed frame changes the state");
        }
        differ += usize::from(x != y);
    }
    println!(
        "one changed odor level at step 100: {differ} of 200 later states (and digests) differ"
    );
}

#[test]
fn the_olfactory_visual_and_ellipsoid_presets_are_the_explorer() {
    // The firmware keeps the three as one prepared configuration.
    let explorer = BrainConfig::explorer();
    assert_eq!(BrainConfig::olfactory(), explorer);
    assert_eq!(BrainConfig::visual(), explorer);
    assert_eq!(BrainConfig::ellipsoid(), explorer);
    assert_ne!(BrainConfig::rescue(), explorer);
}

/// A preset prepared at compile time, as the firmware keeps it.
static RESCUE: PreparedConfig<2> = PreparedConfig::new(BrainConfig::rescue());
static BSN_TEST: PreparedConfig<4> = PreparedConfig::new(BrainConfig::<4>::bsn_test());

#[test]
fn a_brain_from_a_prepared_configuration_is_the_brain_new_builds() {
    // The values derived at compile time (the static's initializer) are those derived at
    // run time, bit for bit ...
    let derived: &BrainDerived = RESCUE.derived();
    assert_eq!(derived, &BrainConfig::rescue().derive());
    assert_eq!(RESCUE.config(), &BrainConfig::rescue());
    // ... and so are the brains and every robot step after, in both arithmetics.
    fn same<S: Scalar, const N: usize>(p: &PreparedConfig<N>, frames: &[SensorFrame]) {
        for seed in [1, 7] {
            let mut a = Brain::<S, N>::from_prepared(p, seed);
            let mut b = Brain::<S, N>::new(p.config(), seed);
            assert_eq!(a, b);
            for f in frames {
                assert_eq!(a.step(f), b.step(f));
            }
        }
    }
    let frames = scripted_frames(120);
    same::<Fixed, 2>(&RESCUE, &frames);
    same::<f64, 2>(&RESCUE, &frames);
    same::<Fixed, 4>(&BSN_TEST, &frames);
    // The trace decay exp(−1/20), from the constant exp: libm's value.
    assert_eq!(
        derived.mb.stdp.pre_decay.to_bits(),
        libm::exp(-1.0 / 20.0).to_bits()
    );
}

/// Agreement of two arithmetics with f64 on the scripted frames, 5 seeds: (same behavior,
/// same behavior and reason, robot steps).
fn agreement<S: Scalar>(frames: &[SensorFrame]) -> (usize, usize, usize) {
    let cfg = BrainConfig::rescue();
    let (mut behavior, mut both, mut total) = (0, 0, 0);
    for seed in 0..5 {
        let mut other = Brain::<S, 2>::new(&cfg, seed);
        let mut reference = Brain::<f64, 2>::new(&cfg, seed);
        for f in frames {
            let a = other.step(f).command;
            let b = reference.step(f).command;
            total += 1;
            behavior += usize::from(a.behavior == b.behavior);
            both += usize::from((a.behavior, a.reason) == (b.behavior, b.reason));
        }
    }
    (behavior, both, total)
}

#[test]
fn fixed_and_f64_choose_the_same_behavior_in_at_least_99_percent_of_robot_steps() {
    let frames = scripted_frames(1000);
    let (same, both, total) = agreement::<Fixed>(&frames);
    // Single precision as a yardstick: where it parts from f64 too, the model is at a
    // threshold (a marginal spike), not the fixed-point arithmetic at fault.
    let (same32, both32, _) = agreement::<f32>(&frames);
    let pct = |n: usize| 100.0 * n as f64 / total as f64;
    println!(
        "vs f64 over {total} robot steps: fixed same behavior {same} ({:.2} %), same behavior \
         and reason {both} ({:.2} %); f32 same behavior {same32} ({:.2} %), and reason {both32} \
         ({:.2} %)",
        pct(same),
        pct(both),
        pct(same32),
        pct(both32)
    );
    assert!(same as f64 >= 0.99 * total as f64);
}

#[test]
fn the_rescue_brain_is_small() {
    let size = std::mem::size_of::<Brain<Fixed, 2>>();
    println!("size_of::<Brain<Fixed, 2>>() = {size} bytes");
    assert!(size < 4096, "{size} bytes");
}

#[test]
fn telemetry_reports_the_state() {
    let frames = scripted_frames(60);
    let mut brain = Brain::<Fixed, 2>::new(&BrainConfig::rescue(), 9);
    let mut last = None;
    for f in &frames {
        last = Some(brain.step(f));
    }
    let t = last.unwrap().telemetry;
    assert_eq!(t.seq, 59);
    assert_eq!(t.robot_step, 60);
    assert_eq!(t.bsn_spikes.len(), 2);
    assert_eq!(t.drives.len(), 2);
    assert_eq!(t.mb_weights[0][0], brain.mb().weight(0, 0).to_q16());
    assert_eq!(t.eb_r_mm, brain.eb().r_mm());
    assert!(
        t.fb_values[0]
            .iter()
            .any(|&(v, _)| v == GREEN_T.hue_deg as i32)
    );
    assert_eq!(t.digest, brain.digest());
}

/// Records the parts of a robot step as the observer sees them.
#[derive(Default)]
struct Phases(Vec<brain_core::Phase>);

impl<S: Scalar> brain_core::Observer<S> for Phases {
    fn phase(&mut self, p: brain_core::Phase) {
        self.0.push(p);
    }
}

#[test]
fn an_observer_sees_every_part_of_a_robot_step_in_order_and_changes_nothing() {
    use brain_core::Phase;
    let frames = scripted_frames(50);
    let mut plain = Brain::<Fixed, 2>::new(&BrainConfig::rescue(), 7);
    let mut observed = Brain::<Fixed, 2>::new(&BrainConfig::rescue(), 7);
    for f in &frames {
        let mut phases = Phases::default();
        let a = plain.step(f);
        let b = observed.step_observed(f, &mut phases);
        assert_eq!(a, b);
        let mut expected = Phase::PARTS.to_vec();
        expected.push(Phase::Done);
        assert_eq!(phases.0, expected);
    }
}
