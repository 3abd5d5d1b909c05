//! The mushroom-body olfactory learning of the paper (§IV.A, Table I; MODEL.md §5), in both
//! arithmetics.
//!
//! An *encounter* is what a robot meeting an object lives through: one robot step smelling the
//! odor, one robot step smelling it while the object's effect (punishment, reward or nothing)
//! acts, then three robot steps away from it. The levels are those of the simulator's virtual
//! sensors near an object: odor 0.8, punishment or reward 0.85. A *probe* asks a copy of the network, after a
//! rest, whether the odor alone makes it escape; the copy is thrown away, so probing does not
//! teach.

use brain_core::mb::{APPROACH, ESCAPE};
use brain_core::{Fixed, MbConfig, MbInput, MbOutput, MushroomBody, Reaction, Scalar};

#[derive(Clone, Copy, Debug, PartialEq)]
enum Effect {
    Punishment,
    Reward,
    Neutral,
}

/// Odor level near an object.
const ODOR: f64 = 0.8;
/// Punishment or reward level inside an object's effect radius.
const EFFECT: f64 = 0.85;

fn levels<S: Scalar>(odor: Option<usize>, effect: Option<Effect>) -> MbInput<S> {
    let mut input = MbInput::<S>::default();
    if let Some(o) = odor {
        input.odor[o] = S::from_f64(ODOR);
    }
    match effect {
        Some(Effect::Punishment) => input.punishment = S::from_f64(EFFECT),
        Some(Effect::Reward) => input.reward = S::from_f64(EFFECT),
        Some(Effect::Neutral) | None => {}
    }
    input
}

fn rest<S: Scalar>(mb: &mut MushroomBody<S>, robot_steps: usize) {
    for _ in 0..robot_steps {
        mb.robot_step(&levels(None, None), &mut ());
    }
}

fn encounter<S: Scalar>(mb: &mut MushroomBody<S>, odor: usize, effect: Effect) {
    mb.robot_step(&levels(Some(odor), None), &mut ());
    mb.robot_step(&levels(Some(odor), Some(effect)), &mut ());
    rest(mb, 3);
}

fn probe<S: Scalar>(mb: &MushroomBody<S>, odor: usize) -> MbOutput {
    let mut copy = mb.clone();
    rest(&mut copy, 3);
    copy.robot_step(&levels(Some(odor), None), &mut ())
}

fn w<S: Scalar>(mb: &MushroomBody<S>, odor: usize, premotor: usize) -> f64 {
    mb.weight(odor, premotor).to_f64()
}

/// Pairings of Odor1 with punishment until the odor alone makes Escape win.
fn pairings_until_learned<S: Scalar>() -> (usize, Vec<f64>) {
    let mut mb = MushroomBody::<S>::new(&MbConfig::default());
    let mut weights = vec![w(&mb, 0, ESCAPE)];
    for k in 1..=10 {
        encounter(&mut mb, 0, Effect::Punishment);
        weights.push(w(&mb, 0, ESCAPE));
        let out = probe(&mb, 0);
        if out.reaction == Reaction::Escape {
            assert_eq!(out.punishment_spikes, 0);
            return (k, weights);
        }
    }
    panic!("{}: Odor1 never learned: {weights:?}", S::NAME);
}

#[test]
fn odor_punishment_pairing_makes_the_odor_alone_trigger_escape() {
    // MODEL.md §4: two or three punished encounters make the association strong enough.
    for (name, (k, weights)) in [
        ("f64", pairings_until_learned::<f64>()),
        ("fixed", pairings_until_learned::<Fixed>()),
    ] {
        println!("{name}: learned after {k} pairings, Odor1→Escape {weights:?}");
        assert!((2..=3).contains(&k), "{name}: learned after {k} pairings");
        assert!(
            weights.windows(2).all(|p| p[1] > p[0]),
            "{name}: {weights:?}"
        );
    }
}

fn unreinforced_odor<S: Scalar>() {
    let mut mb = MushroomBody::<S>::new(&MbConfig::default());
    encounter(&mut mb, 0, Effect::Punishment);
    assert_ne!(probe(&mb, 0).reaction, Reaction::Escape);
    // The odor comes back, without punishment, for ten robot steps.
    let first = mb.robot_step(&levels(Some(0), None), &mut ());
    assert_eq!(first.escape_spikes, 0);
    let after_first = w(&mb, 0, ESCAPE);
    let mut previous = after_first;
    for _ in 0..9 {
        let out = mb.robot_step(&levels(Some(0), None), &mut ());
        assert_eq!(out.reaction, Reaction::None, "{}", S::NAME);
        let now = w(&mb, 0, ESCAPE);
        assert!(now < previous, "{}: {now} after {previous}", S::NAME);
        previous = now;
    }
    assert!(previous < 0.95 * after_first);
    assert_ne!(probe(&mb, 0).reaction, Reaction::Escape);
}

#[test]
fn odor_without_punishment_weakens_a_young_association() {
    // The paper's rescue run, steps 20–21: Odor1 sensed again without punishment weakens the
    // association that one punishment made.
    unreinforced_odor::<f64>();
    unreinforced_odor::<Fixed>();
}

fn forgetting<S: Scalar>() -> usize {
    let mut mb = MushroomBody::<S>::new(&MbConfig::default());
    for _ in 0..3 {
        encounter(&mut mb, 0, Effect::Punishment);
    }
    assert_eq!(probe(&mb, 0).reaction, Reaction::Escape);
    let w0 = w(&mb, 0, ESCAPE);
    for k in 1..=300 {
        rest(&mut mb, 1);
        // 1 % of the plastic weights every 100 network steps = every robot step.
        let expected = w0 * 0.99f64.powi(k as i32);
        assert!((w(&mb, 0, ESCAPE) - expected).abs() < 1e-3 * w0 + 1e-3);
        if probe(&mb, 0).reaction != Reaction::Escape {
            return k;
        }
    }
    panic!("{}: never forgot", S::NAME);
}

#[test]
fn a_learned_association_wears_off_over_tens_of_robot_steps() {
    for (name, k) in [
        ("f64", forgetting::<f64>()),
        ("fixed", forgetting::<Fixed>()),
    ] {
        println!("{name}: Odor1 alone stops triggering escape after {k} unreinforced robot steps");
        assert!((20..=150).contains(&k), "{name}: {k}");
    }
}

/// The Table I arena as a sequence of encounters: A (Odor1, punishment), B (Odor2, reward),
/// C (Odor2, punishment), D (Odor2, neutral), in the given order, `rounds` times.
fn table_one<S: Scalar>(order: &[(usize, Effect)], rounds: usize) -> MushroomBody<S> {
    let mut mb = MushroomBody::<S>::new(&MbConfig::default());
    for _ in 0..rounds {
        for &(odor, effect) in order {
            encounter(&mut mb, odor, effect);
        }
    }
    mb
}

/// Every order of the four encounters (the robot meets the objects as its exploration takes
/// it), three rounds each.
fn check_table_one<S: Scalar>() {
    let objects = [
        (0, Effect::Punishment), // A
        (1, Effect::Reward),     // B
        (1, Effect::Punishment), // C
        (1, Effect::Neutral),    // D
    ];
    let mut orders = Vec::new();
    for a in 0..4 {
        for b in 0..4 {
            for c in 0..4 {
                for d in 0..4 {
                    let idx = [a, b, c, d];
                    if (0..4).all(|k| idx.contains(&k)) {
                        orders.push(idx.map(|k| objects[k]));
                    }
                }
            }
        }
    }
    assert_eq!(orders.len(), 24);
    let mut odor2_escapes = 0;
    for order in &orders {
        let mb = table_one::<S>(order, 3);
        let odor1 = probe(&mb, 0);
        let odor2 = probe(&mb, 1);
        assert_eq!(odor1.reaction, Reaction::Escape, "{order:?}");
        assert_eq!(odor1.approach_spikes, 0, "{order:?}");
        // Odor2's escape association (from C) competes with its approach association (B):
        // never the clean escape that Odor1 gives, with Approach silent.
        assert!(odor2.approach_spikes > 0, "{order:?}: {odor2:?}");
        assert!(w(&mb, 1, APPROACH) > 0.5 * w(&mb, 1, ESCAPE), "{order:?}");
        assert!(w(&mb, 0, APPROACH) < 0.05 * w(&mb, 0, ESCAPE), "{order:?}");
        if odor2.reaction == Reaction::Escape {
            odor2_escapes += 1;
        }
    }
    println!(
        "{}: Odor1 alone escapes in 24 of 24 orders, Odor2 alone in {odor2_escapes} of 24",
        S::NAME
    );
    // A reliable trigger escapes in every order, as Odor1 does. Odor2 tips weakly towards
    // escape in some orders, mostly where the punishing C came after the rewarding B
    // (recency); at most in half of them.
    assert!(odor2_escapes <= 12, "{}: {odor2_escapes} of 24", S::NAME);
}

#[test]
fn table_one_odor1_is_learned_odor2_is_not() {
    check_table_one::<f64>();
    check_table_one::<Fixed>();
}

fn reward_teaches_approach<S: Scalar>() {
    let mut mb = MushroomBody::<S>::new(&MbConfig::default());
    for _ in 0..3 {
        encounter(&mut mb, 1, Effect::Reward);
    }
    assert_eq!(probe(&mb, 1).reaction, Reaction::Approach, "{}", S::NAME);
    let (escape, approach) = (w(&mb, 1, ESCAPE), w(&mb, 1, APPROACH));
    assert!(
        approach > 5.0 && escape < 0.1,
        "{}: {escape} {approach}",
        S::NAME
    );
}

#[test]
fn reward_alone_teaches_approach_not_escape() {
    reward_teaches_approach::<f64>();
    reward_teaches_approach::<Fixed>();
}

#[test]
fn observer_sees_every_network_step() {
    #[derive(Default)]
    struct Trace {
        steps: Vec<u32>,
        escape_spikes: u16,
        v_min: f64,
        v_max: f64,
    }
    impl brain_core::Observer<f64> for Trace {
        fn mb_step<const O: usize>(&mut self, mb: &MushroomBody<f64, O>) {
            use brain_core::MbNeuron;
            self.steps.push(mb.network_steps());
            self.escape_spikes += u16::from(mb.spiked(MbNeuron::Escape));
            let v = mb.potential(MbNeuron::Escape);
            self.v_min = self.v_min.min(v);
            self.v_max = self.v_max.max(v);
        }
    }
    let mut mb = MushroomBody::<f64>::new(&MbConfig::default());
    let mut trace = Trace::default();
    let out = mb.robot_step(&levels(Some(0), Some(Effect::Punishment)), &mut trace);
    assert_eq!(trace.steps, (1..=100).collect::<Vec<u32>>());
    assert_eq!(trace.escape_spikes, out.escape_spikes);
    assert!(trace.v_min >= -90.0 && trace.v_max < 30.0);
}

#[test]
fn without_the_reinforcement_gate_the_first_valence_wins_for_good() {
    // The evidence for `LtpGate::Reinforcement` (docs/decisions/0003): with plain pair STDP,
    // Odor2 punished (C) before it is rewarded (B) becomes an escape trigger, because an odor
    // that alone drives Escape keeps potentiating itself even while it is rewarded.
    let cfg = MbConfig {
        ltp_gate: brain_core::LtpGate::Always,
        ..MbConfig::default()
    };
    let mut mb = MushroomBody::<f64>::new(&cfg);
    for _ in 0..3 {
        for (odor, effect) in [
            (0, Effect::Punishment),
            (1, Effect::Punishment),
            (1, Effect::Reward),
            (1, Effect::Neutral),
        ] {
            encounter(&mut mb, odor, effect);
        }
    }
    let odor2 = probe(&mb, 1);
    assert_eq!(odor2.reaction, Reaction::Escape);
    assert_eq!(odor2.approach_spikes, 0);
}
