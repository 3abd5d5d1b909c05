//! The Behavior Selection Network of the paper (§IV.D, Figs. 11–12; MODEL.md §6–7).
//!
//! The paper's test: four drives as input currents with Gaussian noise (σ = 2), its W and Y
//! weights, 10,000 network steps. Drive levels are not given; here the larger drive is 1.0
//! and the others 0.8 (input currents 40 and 32 with `g_drive = 40`, inside the 33–42 band
//! MODEL.md §6 names).

use brain_core::{BehaviorEvaluation, Bsn, BsnConfig, EvalConfig, Fixed, Observer, Scalar};

const ROBOT_STEPS: usize = 100; // × 100 network steps = the paper's 10,000 steps

/// Records, per network step, which WTA neurons spiked.
#[derive(Default)]
struct WtaRaster {
    spikes: Vec<Vec<bool>>,
}

impl<S: Scalar> Observer<S> for WtaRaster {
    fn bsn_step<const N: usize>(&mut self, bsn: &Bsn<S, N>) {
        self.spikes.push(bsn.wta_spiked().to_vec());
    }
}

struct Run {
    /// Winner after each robot step (= read-out window).
    winners: Vec<Option<usize>>,
    raster: WtaRaster,
}

fn run<S: Scalar, const N: usize>(cfg: &BsnConfig<N>, drives: [f64; N], seed: u64) -> Run {
    let mut bsn = Bsn::<S, N>::new(cfg, seed);
    let drives = drives.map(S::from_f64);
    let mut raster = WtaRaster::default();
    let winners = (0..ROBOT_STEPS)
        .map(|_| bsn.robot_step(&drives, &mut raster).winner)
        .collect();
    Run { winners, raster }
}

fn switches(winners: &[Option<usize>]) -> usize {
    winners.windows(2).filter(|w| w[0] != w[1]).count()
}

/// The last network step at which a WTA neuron other than `winner` fired (+1), i.e. the
/// length of the transient; 0 if only the winner ever fired.
fn transient(raster: &WtaRaster, winner: usize) -> usize {
    raster
        .spikes
        .iter()
        .rposition(|s| s.iter().enumerate().any(|(j, &x)| x && j != winner))
        .map_or(0, |t| t + 1)
}

struct PaperTest {
    correct: usize,
    runs: usize,
    /// Runs in which every WTA neuron fired in the first window.
    all_fired: usize,
    transients: Vec<usize>,
}

fn paper_test<S: Scalar>(seeds: u64, high: f64, low: f64, bigs: &[usize]) -> PaperTest {
    let cfg = BsnConfig::paper();
    let (mut correct, mut runs, mut all_fired, mut transients) = (0, 0, 0, Vec::new());
    for &big in bigs {
        let mut drives = [low; 4];
        drives[big] = high;
        for seed in 0..seeds {
            let r = run::<S, 4>(&cfg, drives, seed);
            runs += 1;
            // The short transient of Fig. 12: all WTA neurons fire at first.
            let first_window = &r.raster.spikes[..100];
            if (0..4).all(|j| first_window.iter().any(|s| s[j])) {
                all_fired += 1;
            }
            // Then one winner, that keeps winning to the end.
            let settled = r.winners[5..].iter().all(|&w| w == Some(big));
            if settled {
                correct += 1;
                transients.push(transient(&r.raster, big));
            }
        }
    }
    PaperTest {
        correct,
        runs,
        all_fired,
        transients,
    }
}

#[test]
fn the_largest_drive_wins_after_a_short_transient() {
    for (name, t) in [
        ("f64", paper_test::<f64>(25, 1.0, 0.8, &[0, 1, 2, 3])),
        ("fixed", paper_test::<Fixed>(25, 1.0, 0.8, &[0, 1, 2, 3])),
    ] {
        let PaperTest {
            correct,
            runs,
            all_fired,
            transients,
        } = t;
        let mean = transients.iter().sum::<usize>() as f64 / transients.len() as f64;
        let max = transients.iter().copied().max().unwrap_or(0);
        let median = {
            let mut t = transients.clone();
            t.sort_unstable();
            t[t.len() / 2]
        };
        println!(
            "{name}: correct, settled winner in {correct} of {runs} runs; all WTA neurons fired \
             in the first window in {all_fired}; transient (last spike of a losing WTA neuron) \
             median {median}, mean {mean:.0}, max {max} network steps"
        );
        assert!(correct * 100 >= runs * 95, "{name}: {correct} of {runs}");
        assert!(median <= 100, "{name}: median transient {median}");
    }
}

#[test]
fn close_drives_show_the_transient_of_fig_12() {
    // With the drives closer (1.0 against 0.9) every WTA neuron fires before one wins, as in
    // the paper's Fig. 12. (Drives 1 and 2 are chosen: the paper's cross weights W31, W32 make
    // drive 3 also excite behaviors 1 and 2, so with drives this close behavior 1 or 2 is the
    // most excited one even when drive 3 or 4 is the largest.)
    for (name, t) in [
        ("f64", paper_test::<f64>(25, 1.0, 0.9, &[0, 1])),
        ("fixed", paper_test::<Fixed>(25, 1.0, 0.9, &[0, 1])),
    ] {
        println!(
            "{name}: all WTA neurons fired first in {} of {} runs; correct winner in {}",
            t.all_fired, t.runs, t.correct
        );
        assert!(t.all_fired * 10 >= t.runs * 6, "{name}: {}", t.all_fired);
        assert!(t.correct * 100 >= t.runs * 95, "{name}: {}", t.correct);
    }
}

fn switching<S: Scalar>(y_self: f64, drives: [f64; 4], seeds: u64) -> usize {
    let cfg = BsnConfig::paper().with_self_excitation(y_self);
    (0..seeds)
        .map(|seed| switches(&run::<S, 4>(&cfg, drives, seed).winners[5..]))
        .sum()
}

#[test]
fn too_little_self_excitation_makes_the_selection_switch() {
    // The paper's remark on Fig. 12. Drives close together (0.9 against 0.8).
    let drives = [0.9, 0.8, 0.8, 0.8];
    for (name, stable, weak, none) in [
        (
            "f64",
            switching::<f64>(3.0, drives, 20),
            switching::<f64>(1.0, drives, 20),
            switching::<f64>(0.0, drives, 20),
        ),
        (
            "fixed",
            switching::<Fixed>(3.0, drives, 20),
            switching::<Fixed>(1.0, drives, 20),
            switching::<Fixed>(0.0, drives, 20),
        ),
    ] {
        println!(
            "{name}: winner switches in 20 × 95 windows: Y_jj = 3: {stable}, 1: {weak}, 0: {none}"
        );
        assert!(stable <= 5, "{name}: {stable}");
        assert!(weak >= 40 && none >= 40, "{name}: {weak} {none}");
    }
}

/// Windows until the selection follows a drive that takes over after 20 robot steps.
fn follow_latency<S: Scalar>(y_self: f64, seed: u64) -> usize {
    let cfg = BsnConfig::paper().with_self_excitation(y_self);
    let mut bsn = Bsn::<S, 4>::new(&cfg, seed);
    let first = [1.0, 0.8, 0.8, 0.8].map(S::from_f64);
    let then = [0.8, 0.95, 0.8, 0.8].map(S::from_f64);
    for _ in 0..20 {
        bsn.robot_step(&first, &mut ());
    }
    assert_eq!(bsn.winner(), Some(0));
    (1..=80)
        .find(|_| bsn.robot_step(&then, &mut ()).winner == Some(1))
        .unwrap_or(81)
}

#[test]
fn too_much_self_excitation_makes_the_selection_conservative() {
    let mean = |y: f64| (0..10).map(|s| follow_latency::<f64>(y, s)).sum::<usize>() as f64 / 10.0;
    let (normal, high) = (mean(3.0), mean(12.0));
    println!(
        "robot steps until a new strongest drive wins: Y_jj = 3: {normal:.1}, 12: {high:.1} (81 = never)"
    );
    assert!(normal <= 3.0, "{normal}");
    assert!(high >= 3.0 * normal, "{high} vs {normal}");
}

/// Two equal drives (the rescue BSN is 2×2): the behavior evaluation decides.
fn evaluation_run<S: Scalar>(verdict_success: bool, seed: u64) -> usize {
    let cfg = BsnConfig::<2>::diagonal();
    let eval = BehaviorEvaluation::<S, 2>::new(&EvalConfig::default());
    let mut bsn = Bsn::<S, 2>::new(&cfg, seed);
    let drives = [S::from_f64(0.9); 2];
    let mut winners = Vec::new();
    for _ in 0..ROBOT_STEPS {
        let before = drives;
        let w = bsn.robot_step(&drives, &mut ()).winner;
        // The selected behavior's drive fell (success) or rose (failure).
        let mut after = drives;
        if let Some(j) = w {
            let delta = S::from_f64(0.01);
            after[j] = if verdict_success {
                after[j] - delta
            } else {
                after[j] + delta
            };
        }
        let (bias, _) = eval.evaluate(w, &before, &after);
        bsn.set_bias(bias);
        winners.push(w);
    }
    switches(&winners[5..])
}

#[test]
fn behavior_evaluation_keeps_a_successful_behavior_and_drops_a_failing_one() {
    for (name, kept, dropped) in [
        (
            "f64",
            (0..10)
                .map(|s| evaluation_run::<f64>(true, s))
                .sum::<usize>(),
            (0..10)
                .map(|s| evaluation_run::<f64>(false, s))
                .sum::<usize>(),
        ),
        (
            "fixed",
            (0..10)
                .map(|s| evaluation_run::<Fixed>(true, s))
                .sum::<usize>(),
            (0..10)
                .map(|s| evaluation_run::<Fixed>(false, s))
                .sum::<usize>(),
        ),
    ] {
        println!("{name}: switches in 10 × 95 windows: success {kept}, failure {dropped}");
        assert!(kept <= 5, "{name}: {kept}");
        assert!(dropped >= 100, "{name}: {dropped}");
    }
}

#[test]
fn same_seed_same_selection_different_seed_different_noise() {
    let cfg = BsnConfig::paper();
    let drives = [0.85, 0.85, 0.8, 0.8];
    let a = run::<Fixed, 4>(&cfg, drives, 42);
    let b = run::<Fixed, 4>(&cfg, drives, 42);
    let c = run::<Fixed, 4>(&cfg, drives, 43);
    assert_eq!(a.winners, b.winners);
    assert_eq!(a.raster.spikes, b.raster.spikes);
    assert_ne!(a.raster.spikes, c.raster.spikes);
}

/// Battery falling 0.5 % per robot step under the rescue drives (curiosity 0.8, constant;
/// sleep = 1 − battery): the battery level at which homing first wins, and the number of
/// selection switches, per seed.
fn battery_ramp(cfg: &BsnConfig<2>, seed: u64) -> (f64, usize) {
    let mut bsn = Bsn::<Fixed, 2>::new(cfg, seed);
    let (mut at, mut switches, mut last) = (None, 0, None);
    for k in 0..200 {
        let battery = 1.0 - 0.005 * k as f64;
        let drives = [Fixed::from_f64(0.8), Fixed::from_f64(1.0 - battery)];
        let winner = bsn.robot_step(&drives, &mut ()).winner;
        if k < 100 {
            // While the battery is above half, exploration always wins.
            assert_eq!(winner, Some(0), "seed {seed}, battery {battery}");
        }
        if winner == Some(1) && at.is_none() {
            at = Some(battery);
        }
        switches += usize::from(k > 0 && winner != last);
        last = winner;
    }
    let at = at.expect("homing never won");
    ((at * 1000.0).round() / 1000.0, switches)
}

#[test]
fn the_rescue_bsn_turns_to_homing_when_the_battery_runs_low() {
    // (At a curiosity of 0.7 its current of 28 would leave the WTA layer nearly silent: the
    // BSN works with currents of about 32–42.)
    let rescue = brain_core::BrainConfig::rescue().bsn;
    let plain = BsnConfig {
        switch_margin: 0,
        ..rescue
    };
    let runs: Vec<_> = (0..10).map(|seed| battery_ramp(&rescue, seed)).collect();
    let plain_runs: Vec<_> = (0..10).map(|seed| battery_ramp(&plain, seed)).collect();
    let switches: usize = runs.iter().map(|r| r.1).sum();
    let plain_switches: usize = plain_runs.iter().map(|r| r.1).sum();
    println!(
        "homing takes over at battery levels {:?}; {switches} switches in 10 runs (without \
         the switch margin: {plain_switches}, first homing at {:?})",
        runs.iter().map(|r| r.0).collect::<Vec<_>>(),
        plain_runs.iter().map(|r| r.0).collect::<Vec<_>>()
    );
    for &(at, _) in &runs {
        assert!((0.1..=0.35).contains(&at), "homing from battery {at}");
    }
    // One decisive switch per run with the margin; dithering without it.
    assert!(switches <= 15, "{switches}");
    assert!(
        plain_switches >= 2 * switches,
        "{plain_switches} vs {switches}"
    );
}
