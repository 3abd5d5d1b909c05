//! The paper's two visual experiments (§IV.B, Figs. 7–8) as unit-level sequences of
//! detections and punishments (MODEL.md §10), in both arithmetics.
//!
//! An *encounter*: the robot sees the object for `approach` robot steps while it comes closer;
//! if the object punishes, it is then punished for `punished` consecutive robot steps and
//! escapes out of view; otherwise it sees it for `approach` more steps and moves on. Between
//! encounters nothing is in view.

use brain_core::objects::{BLUE_INVERTED_T, BLUE_T, GREEN, GREEN_INVERTED_T, GREEN_T};
use brain_core::objects::{INVERTED_COG_MM, UPRIGHT_COG_MM};
use brain_core::{FanShapedBody, FbConfig, Fixed, Level, Scalar, VisualFeatures};

const HUE: usize = 0;
const COG: usize = 3;
const WIDENESS: usize = 4;

struct Trace {
    /// (hue PV of green, PV of the shared wideness, PV of the high and low centre of gravity)
    /// after every robot step.
    steps: Vec<[f64; 4]>,
}

fn encounter<S: Scalar>(
    fb: &mut FanShapedBody<S>,
    object: VisualFeatures,
    punishes: bool,
    trace: &mut Trace,
) {
    let (approach, punished) = (2, 2);
    let mut step = |fb: &mut FanShapedBody<S>, punishment: u16| {
        fb.observe(&[object], Some(0), punishment);
        trace.steps.push([
            fb.pv(HUE, GREEN as i32).to_f64(),
            fb.pv(WIDENESS, object.wideness_mm as i32).to_f64(),
            fb.pv(COG, UPRIGHT_COG_MM as i32).to_f64(),
            fb.pv(COG, INVERTED_COG_MM as i32).to_f64(),
        ]);
    };
    for _ in 0..approach {
        step(fb, 0);
    }
    if punishes {
        // The punishment grows as the robot closes in: K exp(−d/τ) inside 2.7 m.
        for k in 0..punished {
            step(fb, Level::from_fraction(0.4 + 0.3 * k as f64).0);
        }
    } else {
        for _ in 0..approach {
            step(fb, 0);
        }
    }
    fb.observe(&[], None, 0);
}

/// The four objects met in turn, `rounds` times; `bad` says which punish.
fn experiment<S: Scalar>(
    bad: impl Fn(&VisualFeatures) -> bool,
    rounds: usize,
) -> (FanShapedBody<S>, Trace) {
    let mut fb = FanShapedBody::<S>::new(&FbConfig::default());
    let mut trace = Trace { steps: Vec::new() };
    for _ in 0..rounds {
        for object in [BLUE_INVERTED_T, GREEN_T, BLUE_T, GREEN_INVERTED_T] {
            encounter(&mut fb, object, bad(&object), &mut trace);
        }
    }
    (fb, trace)
}

fn green_is_bad<S: Scalar>() {
    let (fb, trace) = experiment::<S>(|o| o.hue_deg == GREEN, 6);
    let green: Vec<f64> = trace.steps.iter().map(|s| s[0]).collect();
    let wideness: Vec<f64> = trace.steps.iter().map(|s| s[1]).collect();
    // The green hue crosses the threshold and jumps to the plateau of 7…
    let first_seven = green
        .iter()
        .position(|&p| p >= 7.0)
        .expect("green never reached 7");
    assert!(green[..first_seven].iter().all(|&p| p <= 2.0 + 1e-9));
    assert!(green[first_seven..].iter().all(|&p| p > 2.0), "{green:?}");
    // …while the wideness, shared by all four objects, stays low.
    let wide_max = wideness.iter().copied().fold(0.0, f64::max);
    assert!(wide_max <= 2.0, "wideness PV reached {wide_max}");
    // The robot now escapes the green objects and no blue one.
    assert!(fb.is_dangerous(&GREEN_T) && fb.is_dangerous(&GREEN_INVERTED_T));
    assert!(!fb.is_dangerous(&BLUE_T) && !fb.is_dangerous(&BLUE_INVERTED_T));
    println!(
        "{}: green PV reaches 7 at robot step {first_seven} of {}; wideness PV at most {wide_max:.2}",
        S::NAME,
        green.len()
    );
}

#[test]
fn green_punished_the_hue_is_learned_the_wideness_is_not() {
    green_is_bad::<f64>();
    green_is_bad::<Fixed>();
}

fn upright_is_bad<S: Scalar>() {
    let (fb, trace) = experiment::<S>(|o| o.cog_height_mm == UPRIGHT_COG_MM, 6);
    let last = trace.steps.last().unwrap();
    // The centre of gravity separates upright from inverted T: the high one is dangerous.
    assert!(last[2] > 2.0, "upright cog PV {}", last[2]);
    assert!(last[3] <= 2.0, "inverted cog PV {}", last[3]);
    for s in &trace.steps {
        assert!(
            s[0] <= 2.0 && s[1] <= 2.0,
            "colour and wideness must stay low: {s:?}"
        );
    }
    assert!(fb.is_dangerous(&GREEN_T) && fb.is_dangerous(&BLUE_T));
    assert!(!fb.is_dangerous(&GREEN_INVERTED_T) && !fb.is_dangerous(&BLUE_INVERTED_T));
}

#[test]
fn upright_t_punished_with_colour_neutral_the_centre_of_gravity_separates_them() {
    upright_is_bad::<f64>();
    upright_is_bad::<Fixed>();
}

#[test]
fn counting_every_punished_step_would_flee_everything() {
    // The pitfall of MODEL.md §10, shown on the same sequence with the plain credit: one
    // increment per punished robot step lifts the shared wideness onto the plateau.
    let mut fb = FanShapedBody::<f64>::new(&FbConfig {
        credit: brain_core::fb::FbCredit::Uniform,
        ..FbConfig::default()
    });
    let mut wide_max = 0.0f64;
    for _ in 0..6 {
        for object in [BLUE_INVERTED_T, GREEN_T, BLUE_T, GREEN_INVERTED_T] {
            let bad = object.hue_deg == GREEN;
            for _ in 0..2 {
                fb.observe(&[object], Some(0), 0);
            }
            for _ in 0..2 {
                if bad {
                    fb.observe(&[object], Some(0), 7000);
                    // A gap between punished steps makes each one an event of its own.
                    fb.observe(&[], None, 0);
                } else {
                    fb.observe(&[object], Some(0), 0);
                }
            }
            wide_max = wide_max.max(fb.pv(WIDENESS, 500));
        }
    }
    assert!(wide_max >= 7.0, "{wide_max}");
    assert!(fb.is_dangerous(&BLUE_T));
}

#[test]
fn features_out_of_view_keep_their_pv_and_pv_never_goes_negative() {
    let mut fb = FanShapedBody::<Fixed>::new(&FbConfig::default());
    fb.observe(&[GREEN_T], Some(0), 10_000);
    let green = fb.pv(HUE, GREEN as i32);
    assert_eq!(green, Fixed::ONE);
    for _ in 0..20 {
        fb.observe(&[BLUE_T], Some(0), 0);
    }
    assert_eq!(fb.pv(HUE, GREEN as i32), green, "green was not in view");
    assert_eq!(fb.pv(HUE, 240), Fixed::ZERO);
    // A hue within the tolerance is the same value; circular hue wraps at 360°.
    assert_eq!(fb.pv(HUE, GREEN as i32 + 15), green);
    let mut red = FanShapedBody::<f64>::new(&FbConfig::default());
    let mut r = GREEN_T;
    r.hue_deg = 355;
    red.observe(&[r], Some(0), 10_000);
    assert_eq!(red.pv(HUE, 5), 1.0);
}

#[test]
fn optional_decay_wears_the_plateau_down() {
    let cfg = FbConfig {
        decay: 0.05,
        ..FbConfig::default()
    };
    let mut fb = FanShapedBody::<f64>::new(&cfg);
    for _ in 0..3 {
        fb.observe(&[GREEN_T], Some(0), 10_000);
        fb.observe(&[], None, 0);
    }
    assert!(fb.is_dangerous(&GREEN_T));
    for _ in 0..40 {
        fb.observe(&[], None, 0);
    }
    assert!(!fb.is_dangerous(&GREEN_T));
}
