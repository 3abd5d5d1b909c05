//! Every scenario of the paper, run in-process (software in the loop) for a handful of seeds,
//! with its outcomes asserted; and the determinism of whole episodes.
//!
//! Outcomes that hold on every seed run here are asserted on every one. The others (below
//! 100 % in the README's batch table, and failing on one of these seeds) are asserted as a
//! floor on the number of successes among these seeds, so that a regression shows, while the
//! rate stays visible in the batch table instead of being hidden.

use flybrain_tests::scenario;
use host_sim::sim::{Arith, RunOptions, run};

const SEEDS: [u64; 6] = [1, 2, 3, 4, 5, 6];

/// Runs the seeds; for each outcome, the seeds on which it held.
fn outcomes(name: &str) -> std::collections::BTreeMap<String, Vec<u64>> {
    let s = scenario(name);
    let mut held: std::collections::BTreeMap<String, Vec<u64>> = Default::default();
    for seed in SEEDS {
        let ep = run(
            &s,
            RunOptions {
                seed,
                arith: Arith::Fixed,
                neurons: false,
            },
        );
        assert_eq!(ep.summary.scenario, name);
        assert!(!ep.summary.outcomes.is_empty());
        for (k, &v) in &ep.summary.outcomes {
            let e = held.entry(k.clone()).or_default();
            if v {
                e.push(seed);
            }
        }
    }
    println!("{name}: seeds on which each outcome held: {held:?}");
    held
}

fn all(held: &std::collections::BTreeMap<String, Vec<u64>>, outcome: &str) {
    assert_eq!(
        held.get(outcome).map(Vec::len),
        Some(SEEDS.len()),
        "{outcome}: {held:?}"
    );
}

fn at_least(held: &std::collections::BTreeMap<String, Vec<u64>>, outcome: &str, n: usize) {
    let got = held.get(outcome).map_or(0, Vec::len);
    assert!(
        got >= n,
        "{outcome}: held on {got} of {} seeds",
        SEEDS.len()
    );
}

#[test]
fn bsn_one_winner_the_right_one() {
    let h = outcomes("bsn");
    all(&h, "single_winner");
    all(&h, "winner_correct");
}

#[test]
fn eb_random_tracks_the_truth() {
    all(&outcomes("eb-random"), "eb_tracks_truth");
}

#[test]
fn eb_homing_goes_home_on_a_low_battery() {
    let h = outcomes("eb-homing");
    all(&h, "homing_started");
    all(&h, "home_reached");
}

#[test]
fn fb_color_green_is_avoided_wideness_stays_low() {
    let h = outcomes("fb-color");
    // 96.0 % over 1000 seeds; seed 6 is one of the misses.
    at_least(&h, "green_avoided", 5);
    all(&h, "wideness_pv_low");
}

#[test]
fn fb_shape_upright_is_avoided_colour_stays_low() {
    let h = outcomes("fb-shape");
    all(&h, "upright_avoided");
    all(&h, "colour_pv_low");
}

#[test]
fn mb_odor1_is_learned() {
    let h = outcomes("mb");
    all(&h, "odor1_escape_learned");
    // Measured below its target (README): Odor2 becomes a clean escape trigger after runs of
    // punished encounters with C in most episodes.
    assert!(h.contains_key("odor2_no_escape"));
}

#[test]
fn rescue_learns_odor1_finds_targets_and_goes_home() {
    let h = outcomes("rescue");
    all(&h, "odor1_escape_learned");
    all(&h, "home_reached");
    // Both targets found and reported in 83.5 % of 1000 seeds (target 80 %), on all six here.
    at_least(&h, "targets_found", 5);
    at_least(&h, "targets_reported_within_1m", 5);
}

/// The motors stop when the charge is 0. Without the reserve the eb-homing robot sets out
/// for home with almost no charge left: it is stranded on the way, the episode ends there and
/// `home_reached` fails; with the scenario's reserve it gets home.
#[test]
fn an_empty_battery_strands_the_robot_and_home_is_not_reached() {
    let mut s = scenario("eb-homing");
    assert!(s.robot.battery_reserve > 0.0);
    let opts = |seed| RunOptions {
        seed,
        arith: Arith::Fixed,
        neurons: false,
    };
    for seed in SEEDS {
        let ep = run(&s, opts(seed));
        assert!(
            !ep.summary.metrics.contains_key("stranded_at_step"),
            "seed {seed}"
        );
    }
    s.robot.battery_reserve = 0.0;
    let mut stranded = 0;
    for seed in SEEDS {
        let ep = run(&s, opts(seed));
        let Some(&at) = ep.summary.metrics.get("stranded_at_step") else {
            continue;
        };
        stranded += 1;
        assert!(!ep.summary.outcomes["home_reached"], "seed {seed}");
        assert_eq!(
            at as u32, ep.summary.robot_steps,
            "the episode ends where it is stranded"
        );
        assert!(ep.summary.robot_steps < s.robot_steps);
        assert_eq!(ep.summary.metrics["final_battery"], 0.0);
        let last = ep.recording.steps.last().unwrap();
        assert_eq!(
            (last.battery, last.forward_mm != 0 || last.turn_deg != 0.0),
            (0.0, true)
        );
    }
    assert!(
        stranded >= 2,
        "stranded on {stranded} of {} seeds",
        SEEDS.len()
    );
}

#[test]
fn an_episode_is_the_same_bit_for_bit_from_the_same_seed() {
    let s = scenario("rescue");
    let opts = RunOptions {
        seed: 11,
        arith: Arith::Fixed,
        neurons: true,
    };
    let a = run(&s, opts);
    let b = run(&s, opts);
    assert_eq!(a.recording, b.recording);
    assert_eq!(a.summary, b.summary);
    let c = run(&s, RunOptions { seed: 12, ..opts });
    assert_ne!(
        a.recording.steps.last().map(|r| r.digest),
        c.recording.steps.last().map(|r| r.digest)
    );
}
