//! Ellipsoid-body path integration on synthetic odometry (MODEL.md §11): the f64 estimate
//! against exact geometry, the fixed-point estimate against the f64 one.

use brain_core::eb::{UNIT_MM, to_mm};
use brain_core::{EllipsoidBody, Fixed, Odometry, Scalar};

mod common;
use common::{Splitmix, heading_u16};

/// Odometry poses along a path given as (heading in degrees, length in mm) legs, the pose
/// rounded to whole mm as encoders report it. The first pose is home.
fn poses(legs: &[(f64, f64)]) -> Vec<Odometry> {
    let (mut x, mut y) = (0.0f64, 0.0f64);
    let mut out = vec![Odometry::default()];
    for &(deg, len) in legs {
        let rad = deg.to_radians();
        x += len * rad.cos();
        y += len * rad.sin();
        out.push(Odometry {
            x_mm: x.round() as i32,
            y_mm: y.round() as i32,
            heading: heading_u16(rad),
        });
    }
    out
}

fn xy_mm<S: Scalar>(eb: &EllipsoidBody<S>) -> (f64, f64) {
    let (x, y) = eb.position();
    (x.to_f64() * UNIT_MM as f64, y.to_f64() * UNIT_MM as f64)
}

/// Runs both arithmetics over the poses; returns the worst errors (f64 vs exact, fixed vs
/// f64), mm, over every step.
fn run(path: &[Odometry]) -> (f64, f64) {
    let mut reference = EllipsoidBody::<f64>::new();
    let mut fixed = EllipsoidBody::<Fixed>::new();
    let (mut worst_f64, mut worst_fixed) = (0.0f64, 0.0f64);
    for p in path {
        reference.update(p);
        fixed.update(p);
        let exact = (p.x_mm as f64, p.y_mm as f64);
        let (rx, ry) = xy_mm(&reference);
        let (fx, fy) = xy_mm(&fixed);
        worst_f64 = worst_f64.max((rx - exact.0).hypot(ry - exact.1));
        worst_fixed = worst_fixed.max((fx - rx).hypot(fy - ry));
        // The distance reported in mm is the same estimate.
        assert!((reference.r_mm() as f64 - exact.0.hypot(exact.1)).abs() <= 0.6);
    }
    (worst_f64, worst_fixed)
}

fn check(name: &str, path: &[Odometry]) {
    let (f64_err, fixed_err) = run(path);
    println!("{name}: f64 vs exact {f64_err:.2e} mm, fixed vs f64 {fixed_err:.3} mm");
    assert!(f64_err < 0.1, "{name}: f64 off by {f64_err} mm");
    assert!(fixed_err < 1.0, "{name}: fixed off by {fixed_err} mm");
}

#[test]
fn straight_lines() {
    for deg in [0.0, 37.0, 90.0, 135.0, 180.0, 222.0, 270.0, 333.3] {
        // 1000 short steps (33.3 m in all), then 200 long ones (66.6 m: past the far wall of
        // any arena; the integration must not care).
        let legs = vec![(deg, 33.3); 1000];
        check(&format!("line {deg}°, 1000 × 33.3 mm"), &poses(&legs));
        let legs = vec![(deg, 333.0); 200];
        check(&format!("line {deg}°, 200 × 333 mm"), &poses(&legs));
    }
}

#[test]
fn squares() {
    // 10 m squares, 250 steps of 40 mm a side, both senses, from home at a corner.
    for sense in [1.0, -1.0] {
        let legs: Vec<_> = (0..1000)
            .map(|i| (sense * 90.0 * (i / 250) as f64, 40.0))
            .collect();
        let path = poses(&legs);
        check(&format!("square, sense {sense}"), &path);
        let last = path.last().unwrap();
        assert!(last.x_mm.abs() <= 1 && last.y_mm.abs() <= 1);
    }
}

#[test]
fn random_walks_of_1000_steps() {
    let mut rng = Splitmix(7);
    for walk in 0..20 {
        let mut heading = rng.below(360) as f64;
        let legs: Vec<_> = (0..1000)
            .map(|_| {
                heading += rng.below(121) as f64 - 60.0;
                (heading, rng.below(1001) as f64)
            })
            .collect();
        check(&format!("random walk {walk}"), &poses(&legs));
    }
}

#[test]
fn angular_position_is_right_in_every_quadrant_and_across_the_seam() {
    // A circle of radius 5 m around home, 720 steps: ν passes every quadrant and ±180°.
    let mut legs = vec![(0.0, 5000.0)];
    for i in 0..720 {
        let deg = 90.0 + i as f64 * 0.5;
        legs.push((deg, 2.0 * std::f64::consts::PI * 5000.0 / 720.0));
    }
    let path = poses(&legs);
    let mut reference = EllipsoidBody::<f64>::new();
    let mut fixed = EllipsoidBody::<Fixed>::new();
    let mut quadrants = [false; 4];
    for p in &path[..] {
        reference.update(p);
        fixed.update(p);
        if p.x_mm == 0 && p.y_mm == 0 {
            continue;
        }
        let exact = (p.y_mm as f64).atan2(p.x_mm as f64);
        for nu in [reference.nu(), fixed.nu()] {
            let nu_rad = nu as f64 / 4_294_967_296.0 * std::f64::consts::TAU;
            let diff = (nu_rad - exact).rem_euclid(std::f64::consts::TAU);
            let diff = diff.min(std::f64::consts::TAU - diff);
            assert!(diff < 1e-5, "ν off by {diff} rad at {p:?}");
        }
        quadrants[(reference.nu() >> 30) as usize] = true;
        // Home lies opposite ν.
        assert_eq!(
            reference.home_direction(),
            reference.nu().wrapping_add(1 << 31)
        );
    }
    assert_eq!(quadrants, [true; 4]);
    assert!((to_mm(reference.r()) - 5000).abs() <= 2);
}

#[test]
fn targets_are_reported_from_home() {
    let mut eb = EllipsoidBody::<Fixed>::new();
    eb.update(&Odometry::default());
    eb.update(&Odometry {
        x_mm: 3000,
        y_mm: 4000,
        heading: 16384,
    });
    // Heading 90°, the target 1 m away at 90° to the left: it lies at (2000, 4000).
    assert!(eb.store_target(0, 1 << 30, 1000, 1 << 30));
    assert!(!eb.store_target(0, 0, 500, 0), "a target is stored once");
    let t = eb.targets()[0];
    assert!(
        (t.x_mm - 2000).abs() <= 1 && (t.y_mm - 4000).abs() <= 1,
        "{t:?}"
    );
}
