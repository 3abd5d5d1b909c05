//! Extreme inputs and configurations never panic or overflow, and the state stays inside its
//! bounds (run in debug, where `fixed` and integer overflow checks are on, and in release).

use brain_core::mb::{APPROACH, ESCAPE};
use brain_core::{
    Bsn, BsnConfig, Fixed, Izhikevich, MbConfig, MbInput, MbNeuron, MushroomBody, NeuronConfig,
    NeuronParams, Scalar, StdpConfig, SynapseConfig,
};
use proptest::prelude::*;

/// Any `f64` at all, with the special values well represented.
fn any_level() -> impl Strategy<Value = f64> {
    prop_oneof![
        Just(0.0),
        Just(1.0),
        Just(f64::NAN),
        Just(f64::INFINITY),
        Just(f64::NEG_INFINITY),
        Just(f64::MAX),
        Just(-1e9),
        -2.0..2.0f64,
        any::<f64>(),
    ]
}

fn check_mb<S: Scalar>(cfg: &MbConfig, levels: &[[f64; 4]]) {
    let mut mb = MushroomBody::<S>::new(cfg);
    for l in levels {
        let input = MbInput {
            odor: [S::from_f64(l[0]), S::from_f64(l[1])],
            punishment: S::from_f64(l[2]),
            reward: S::from_f64(l[3]),
        };
        let out = mb.robot_step(&input, &mut ());
        let steps = cfg.steps_per_robot_step.min(u16::MAX as u32) as u16;
        assert!(out.escape_spikes <= steps && out.approach_spikes <= steps);
        for o in 0..2 {
            for m in [ESCAPE, APPROACH] {
                let w = mb.weight(o, m).to_f64();
                assert!((0.0..=cfg.stdp.w_max.max(0.0)).contains(&w), "weight {w}");
            }
        }
        for n in [MbNeuron::Odor(0), MbNeuron::Punishment, MbNeuron::Escape] {
            let v = mb.potential(n).to_f64();
            assert!(
                v >= cfg.neuron.v_min - 1e-3 && v < cfg.neuron.v_peak,
                "v = {v}"
            );
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]

    #[test]
    fn mb_takes_any_sensor_levels(levels in prop::collection::vec(
        [any_level(), any_level(), any_level(), any_level()], 1..6)) {
        check_mb::<Fixed>(&MbConfig::default(), &levels);
        check_mb::<f64>(&MbConfig::default(), &levels);
    }

    #[test]
    fn bsn_takes_any_drives_and_bias(
        drives in prop::collection::vec([any_level(), any_level()], 1..6),
        bias in [any_level(), any_level()],
        seed in any::<u64>(),
    ) {
        let cfg = BsnConfig::<2>::diagonal();
        let mut bsn = Bsn::<Fixed, 2>::new(&cfg, seed);
        bsn.set_bias(bias.map(Fixed::from_f64));
        for d in &drives {
            let out = bsn.robot_step(&d.map(Fixed::from_f64), &mut ());
            prop_assert!(out.winner.is_none_or(|w| w < 2));
            for j in 0..2 {
                let v = bsn.wta_potential(j).to_f64();
                prop_assert!((-90.0..30.0).contains(&v), "v = {}", v);
            }
        }
    }

    #[test]
    fn neuron_survives_any_current_from_any_state(
        v in any_level(), u in any_level(), i in any_level(), steps in 1usize..50) {
        let p = NeuronParams::<Fixed>::new(&NeuronConfig::CLASS_1);
        let mut n = Izhikevich::new(&p);
        n.v = Fixed::from_f64(v);
        n.u = Fixed::from_f64(u);
        for _ in 0..steps {
            n.step(&p, Fixed::from_f64(i));
            // After any step v is in [v_min, v_peak) — or was an out-of-range start that the
            // first step already brought back.
            prop_assert!(n.v >= Fixed::from_f64(-90.0) && n.v < Fixed::from_f64(30.0));
        }
    }
}

#[test]
fn all_levels_at_max_and_at_zero_for_many_robot_steps() {
    let cfg = MbConfig::default();
    check_mb::<Fixed>(&cfg, &[[1.0; 4]; 50]);
    check_mb::<f64>(&cfg, &[[1.0; 4]; 50]);
    check_mb::<Fixed>(&cfg, &[[0.0; 4]; 50]);
    check_mb::<Fixed>(&cfg, &[[f64::MAX; 4]; 5]);
}

#[test]
fn huge_drives_saturate_instead_of_overflowing() {
    // Huge gains, weights and noise: every current saturates at the end of the 16.16 range.
    let mut cfg = BsnConfig::paper();
    cfg.g_drive = 1e9;
    cfg.noise_sigma = 1e6;
    cfg.w = [[1e6; 4]; 4];
    cfg.y = [[-1e6; 4]; 4];
    let mut bsn = Bsn::<Fixed, 4>::new(&cfg, 1);
    bsn.set_bias([Fixed::MAX, Fixed::MIN, Fixed::MAX, Fixed::MIN]);
    for _ in 0..20 {
        let out = bsn.robot_step(&[Fixed::MAX; 4], &mut ());
        assert!(out.wta_spikes.iter().all(|&s| s <= 100));
    }
    // And the f64 reference does not panic either.
    let mut bsn = Bsn::<f64, 4>::new(&cfg, 1);
    bsn.robot_step(&[1e300; 4], &mut ());
}

#[test]
fn degenerate_configurations_do_not_panic() {
    let cfg = MbConfig {
        neuron: NeuronConfig {
            h: 100.0,
            substeps: 0,
            ..NeuronConfig::CLASS_1
        },
        synapse: SynapseConfig { tau: 0.0 },
        stdp: StdpConfig {
            tau_plus: 0.0,
            tau_minus: -5.0,
            decay: 2.0,
            decay_period: 0,
            w_max: -1.0,
            ..StdpConfig::default()
        },
        g_in: 1e12,
        w_excitatory: f64::INFINITY,
        w_inhibitory: f64::NEG_INFINITY,
        steps_per_robot_step: 70_000,
        ..MbConfig::default()
    };
    let mut mb = MushroomBody::<Fixed>::new(&cfg);
    let out = mb.robot_step(
        &MbInput {
            odor: [Fixed::ONE; 2],
            punishment: Fixed::ONE,
            reward: Fixed::ONE,
        },
        &mut (),
    );
    // 70,000 network steps with a saturated input current: a spike every step, and the
    // count saturates instead of wrapping; w_max < 0 clips every weight to 0.
    assert_eq!(out.odor_spikes[0], u16::MAX);
    assert_eq!(mb.weight(0, ESCAPE), Fixed::ZERO);
    let mut mb = MushroomBody::<f64>::new(&cfg);
    mb.robot_step(&MbInput::default(), &mut ());
}
