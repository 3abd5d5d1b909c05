//! The Izhikevich neuron against an independent fine-step RK4 integration of the same
//! equations (MODEL.md §2), and the fixed-point neuron against the `f64` one.
//!
//! Times are in Izhikevich's units; one network step is `h = 0.5` of them.

use brain_core::{Fixed, Izhikevich, NeuronConfig, NeuronParams, Scalar};

/// Network steps of the model that spiked, under input `current(t)` (t in Izhikevich units at
/// the start of the step), over `steps` network steps.
fn model_spikes<S: Scalar>(
    cfg: &NeuronConfig,
    steps: usize,
    current: impl Fn(f64) -> f64,
) -> Vec<usize> {
    perturbed_spikes::<S>(cfg, steps, 0.0, current)
}

/// As [`model_spikes`], with the initial `v` moved by `dv`.
fn perturbed_spikes<S: Scalar>(
    cfg: &NeuronConfig,
    steps: usize,
    dv: f64,
    current: impl Fn(f64) -> f64,
) -> Vec<usize> {
    let p = NeuronParams::<S>::new(cfg);
    let mut n = Izhikevich::new(&p);
    n.v += S::from_f64(dv);
    (0..steps)
        .filter(|&k| n.step(&p, S::from_f64(current(k as f64 * cfg.h))))
        .collect()
}

/// The model's spike steps as times (end of the step that crossed the peak).
fn as_times(cfg: &NeuronConfig, steps: &[usize]) -> Vec<f64> {
    steps.iter().map(|&k| (k + 1) as f64 * cfg.h).collect()
}

/// Spike times of a classical RK4 integration with step `dt` (written independently of the
/// crate's code), same reset rule.
fn rk4_spikes(cfg: &NeuronConfig, t_end: f64, dt: f64, current: impl Fn(f64) -> f64) -> Vec<f64> {
    let f = |v: f64, u: f64, i: f64| {
        (
            cfg.k2 * v * v + cfg.k1 * v + cfg.k0 - u + i,
            cfg.a * (cfg.b * v - u),
        )
    };
    let (mut v, mut u) = (cfg.v0, cfg.b * cfg.v0);
    let mut spikes = Vec::new();
    let n = (t_end / dt).round() as usize;
    for k in 0..n {
        let t = k as f64 * dt;
        let (i0, ih, i1) = (current(t), current(t + dt / 2.0), current(t + dt));
        let (a1, b1) = f(v, u, i0);
        let (a2, b2) = f(v + dt / 2.0 * a1, u + dt / 2.0 * b1, ih);
        let (a3, b3) = f(v + dt / 2.0 * a2, u + dt / 2.0 * b2, ih);
        let (a4, b4) = f(v + dt * a3, u + dt * b3, i1);
        v += dt / 6.0 * (a1 + 2.0 * a2 + 2.0 * a3 + a4);
        u += dt / 6.0 * (b1 + 2.0 * b2 + 2.0 * b3 + b4);
        if v >= cfg.v_peak {
            v = cfg.c;
            u += cfg.d;
            spikes.push((k + 1) as f64 * dt);
        }
    }
    spikes
}

/// Fraction of the spikes of `reference` that have a partner in `other` within `tol` steps
/// (each partner used once).
fn matched_fraction(reference: &[usize], other: &[usize], tol: usize) -> f64 {
    if reference.is_empty() {
        return if other.is_empty() { 1.0 } else { 0.0 };
    }
    let mut used = vec![false; other.len()];
    let mut matched = 0;
    for &r in reference {
        if let Some(j) = (0..other.len()).find(|&j| !used[j] && other[j].abs_diff(r) <= tol) {
            used[j] = true;
            matched += 1;
        }
    }
    matched as f64 / reference.len() as f64
}

const CONSTANT_CURRENTS: [f64; 6] = [23.0, 25.0, 30.0, 40.0, 60.0, 100.0];
const STEPS: usize = 2000;

fn fine(cfg: NeuronConfig) -> NeuronConfig {
    NeuronConfig {
        substeps: 500,
        ..cfg
    }
}

#[test]
fn fine_step_model_is_the_rk4_solution() {
    // With 500 Euler sub-steps per network step (dt = 0.001) the model integrates the same
    // equations as RK4: identical spike counts, every spike within two network steps (the
    // model reports a spike at the end of its network step; over 1000 time units the two
    // integrators drift apart by less than one more step).
    let cfg = NeuronConfig::CLASS_1;
    let t_end = STEPS as f64 * cfg.h;
    for i in CONSTANT_CURRENTS {
        let reference = rk4_spikes(&cfg, t_end, 1e-3, |_| i);
        let model = as_times(&cfg, &model_spikes::<f64>(&fine(cfg), STEPS, |_| i));
        assert_eq!(model.len(), reference.len(), "I = {i}");
        for (m, r) in model.iter().zip(&reference) {
            assert!(
                (m - r).abs() <= 2.0 * cfg.h,
                "I = {i}: spike at {m} vs RK4 {r}"
            );
        }
    }
}

#[test]
fn product_step_fires_as_the_equations_say() {
    // h = 0.5 (one Euler step per network step, the product setting): below I = 60 the spike
    // count equals RK4's within 3 %, and the first spike comes at most 2 network steps (or 3 %
    // of its time, near rheobase) late.
    // (At higher rates coarse Euler under-fires: −2.6 % at I = 100.)
    let cfg = NeuronConfig::CLASS_1;
    let t_end = STEPS as f64 * cfg.h;
    for i in CONSTANT_CURRENTS {
        let reference = rk4_spikes(&cfg, t_end, 1e-3, |_| i);
        let model = as_times(&cfg, &model_spikes::<f64>(&cfg, STEPS, |_| i));
        let (n_ref, n) = (reference.len() as f64, model.len() as f64);
        let tol = if i <= 60.0 { 0.03 } else { 0.05 };
        assert!(
            (n - n_ref).abs() <= (tol * n_ref).max(1.0),
            "I = {i}: {n} vs {n_ref}"
        );
        // Late relative to the end of the network step in which RK4 crosses the peak.
        let on_time = (reference[0] / cfg.h).ceil() * cfg.h;
        let late = model[0] - on_time;
        let allowed = (2.0 * cfg.h).max(0.03 * reference[0]);
        assert!(
            (0.0..=allowed).contains(&late),
            "I = {i}: first spike {late} late"
        );
    }
}

#[test]
fn silent_below_rheobase_firing_above() {
    let cfg = NeuronConfig::CLASS_1;
    let rheobase = cfg.rheobase();
    let (below, above) = (rheobase - 0.1, rheobase + 0.2);
    assert!(model_spikes::<f64>(&cfg, 20_000, |_| below).is_empty());
    assert!(model_spikes::<Fixed>(&cfg, 20_000, |_| below).is_empty());
    assert!(!model_spikes::<f64>(&cfg, 20_000, |_| above).is_empty());
    assert!(!model_spikes::<Fixed>(&cfg, 20_000, |_| above).is_empty());
}

/// Izhikevich's class-1 ramp (his 2004 figure code): `I = slope (t − 30)` after t = 30.
fn ramp(slope: f64) -> impl Fn(f64) -> f64 {
    move |t| if t > 30.0 { slope * (t - 30.0) } else { 0.0 }
}

#[test]
fn class_1_ramp_matches_rk4_and_fires_only_above_rheobase() {
    // Izhikevich's own variant with his slope 0.075 over 300 units: spike for spike.
    let cfg = NeuronConfig::CLASS_1_VARIANT;
    let steps = (300.0 / cfg.h) as usize;
    let reference = rk4_spikes(&cfg, 300.0, 1e-3, ramp(0.075));
    let model = as_times(&cfg, &model_spikes::<f64>(&cfg, steps, ramp(0.075)));
    assert!(reference.len() >= 10);
    assert_eq!(model.len(), reference.len());
    // Coarse Euler lengthens each ISI a little: the lag grows to at most 2 % of t.
    for (m, r) in model.iter().zip(&reference) {
        let allowed = (2.0 * cfg.h).max(0.02 * r);
        assert!((m - r).abs() <= allowed, "spike at {m} vs RK4 {r}");
    }
    // Class 1: the first spike needs the input above the rheobase, and the rate grows
    // smoothly with the input: every ISI is shorter than the one before.
    assert!(ramp(0.075)(model[0]) > cfg.rheobase());
    assert!(model.windows(3).all(|w| w[2] - w[1] < w[1] - w[0]));

    // The main form, slope scaled to its 10× larger rheobase: it fires doublets whose inner
    // timing is sensitive to the step size, so the count and the onset are compared.
    let cfg = NeuronConfig::CLASS_1;
    let reference = rk4_spikes(&cfg, 300.0, 1e-3, ramp(0.25));
    let model = as_times(&cfg, &model_spikes::<f64>(&cfg, steps, ramp(0.25)));
    assert!(reference.len() >= 10);
    assert_eq!(model.len(), reference.len());
    assert!(ramp(0.25)(model[0]) > cfg.rheobase());
    assert!((model[0] - reference[0]).abs() <= (2.0 * cfg.h).max(0.02 * reference[0]));
}

/// The bound on fixed point vs `f64`, over 2000 network steps of constant input, for 60
/// currents from just above rheobase to 7× rheobase in each of the two neuron forms:
/// - the spike counts differ by at most one, at every current;
/// - at least 99 % of the `f64` spikes have a fixed-point spike within ±1 network step, at every
///   current outside the band 33 ≤ I ≤ 72 of the main form (both forms, and the two ramps).
///
/// Why: with the parameters held at 30 significant bits ([`brain_core::scalar::Coef`]) the
/// only difference left is the rounding of each product to 2⁻¹⁶ (≤ 7.6·10⁻⁶ per operation,
/// unbiased), which moves a threshold crossing by one step only when the crossing is marginal.
/// Inside that band forward Euler at h = 0.5 of the main form fires irregular doublets whose
/// timing is sensitive to any rounding: single precision (`f32`, 24-bit mantissa) parts from
/// `f64` there just as fixed point does (measured: 8 of the 60 currents below 99 % for `f32`,
/// 10 for fixed, 7 in common, all in the band). There only the rate is meaningful, for any
/// arithmetic, and the rate is what the first bullet bounds.
#[test]
fn fixed_spikes_match_f64_within_one_step() {
    let mut outside_band = Vec::new();
    let mut in_band = Vec::new();
    for cfg in [NeuronConfig::CLASS_1, NeuronConfig::CLASS_1_VARIANT] {
        let offset = cfg.rheobase() - NeuronConfig::CLASS_1.rheobase();
        for k in 0..60 {
            let i = 23.0 + 2.5 * k as f64;
            let current = i + offset;
            let reference = model_spikes::<f64>(&cfg, STEPS, |_| current);
            let fixed = model_spikes::<Fixed>(&cfg, STEPS, |_| current);
            assert!(
                reference.len().abs_diff(fixed.len()) <= 1,
                "I = {current}: {} vs {} spikes",
                reference.len(),
                fixed.len()
            );
            let m = matched_fraction(&reference, &fixed, 1);
            let sensitive = cfg.k0 == NeuronConfig::CLASS_1.k0 && (33.0..=72.0).contains(&i);
            if sensitive {
                let single = model_spikes::<f32>(&cfg, STEPS, |_| current);
                in_band.push((i, m, matched_fraction(&reference, &single, 1)));
            } else {
                outside_band.push((cfg.k0, current, m));
            }
        }
        let steps = (300.0 / cfg.h) as usize;
        let slope = if cfg.k0 == 108.0 { 0.075 } else { 0.25 };
        let reference = model_spikes::<f64>(&cfg, steps, ramp(slope));
        let fixed = model_spikes::<Fixed>(&cfg, steps, ramp(slope));
        let m = matched_fraction(&reference, &fixed, 1);
        assert!(m >= 0.99, "ramp: {m}");
    }
    for &(k0, i, m) in &outside_band {
        assert!(
            m >= 0.99,
            "I = {i} (k0 = {k0}): only {m} of the spikes matched"
        );
    }
    println!("in the sensitive band (I, fixed matched, f32 matched): {in_band:?}");
    // The band is sensitive for f32 too: the exemption is not a free pass for fixed point.
    let f32_misses = in_band.iter().filter(|x| x.2 < 0.99).count();
    let fixed_misses = in_band.iter().filter(|x| x.1 < 0.99).count();
    assert!(f32_misses >= 5 && fixed_misses <= f32_misses + 3);
    assert!(outside_band.len() >= 100);
}
