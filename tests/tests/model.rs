//! The model's parameters set in a scenario file (`[brain.mb]`, `[brain.motion]`, …) reach
//! the brain, a run's config.toml lists them and runs again to the same episode, and the
//! firmware links refuse a brain that is not one of the firmware's presets.

use flybrain_tests::scenario;
use host_sim::scenario::Scenario;
use host_sim::sim::{Arith, RunOptions, checked_preset, run};

/// `name`'s scenario file with `extra` appended, parsed.
fn with(name: &str, extra: &str) -> Scenario {
    let path = format!("{}/../scenarios/{name}.toml", env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(path).expect("a shipped scenario");
    Scenario::parse(&format!("{text}\n{extra}")).unwrap_or_else(|e| panic!("{e}"))
}

const OPTS: RunOptions = RunOptions {
    seed: 3,
    arith: Arith::Fixed,
    neurons: false,
};

#[test]
fn a_shorter_longest_drive_bounds_every_robot_step() {
    let longest = |s: &Scenario| {
        run(s, OPTS)
            .recording
            .steps
            .iter()
            .map(|r| r.forward_mm.abs())
            .max()
            .unwrap_or(0)
    };
    assert_eq!(longest(&scenario("rescue")), 1000);
    let short = with("rescue", "[brain.motion]\nstep_max_mm = 400\n");
    let l = longest(&short);
    assert!(l > 0 && l <= 400, "longest drive {l} mm");
}

#[test]
fn fewer_network_steps_per_robot_step_are_recorded_as_such() {
    let s = with(
        "mb",
        "[brain.mb]\nsteps_per_robot_step = 40\n[brain.bsn]\nsteps_per_robot_step = 40\n",
    );
    let ep = run(
        &s,
        RunOptions {
            neurons: true,
            ..OPTS
        },
    );
    let robot_steps = ep.recording.steps.len();
    assert_eq!(ep.recording.neurons.len(), 40 * robot_steps);
    assert!(ep.recording.neurons.iter().all(|n| n.bsn_wta_v.len() == 2));
    // Each robot step's MB spike counts come from its 40 network steps.
    for r in &ep.recording.steps {
        assert!(r.mb_spikes.iter().all(|&c| c <= 40), "{:?}", r.mb_spikes);
    }
}

#[test]
fn the_plain_stdp_rule_is_one_line_away_and_changes_the_odor2_outcome() {
    // docs/decisions/0003: potentiation is gated by the reinforcement; `ltp_gate = "always"`
    // is plain pair STDP. Over the same 20 mb episodes the plain rule keeps Odor2 from
    // becoming a clean escape trigger in some of them (6 of seeds 1..20), the gated rule in
    // none (the outcome's 1 % over 100 seeds).
    let held = |s: &Scenario| {
        (1..=20)
            .filter(|&seed| run(s, RunOptions { seed, ..OPTS }).summary.outcomes["odor2_no_escape"])
            .count()
    };
    let gated = held(&scenario("mb"));
    let plain = held(&with("mb", "[brain.mb]\nltp_gate = \"always\"\n"));
    assert!(
        plain > gated,
        "odor2_no_escape: plain STDP {plain}, gated {gated} of 20"
    );
}

#[test]
fn a_runs_config_toml_lists_the_model_and_runs_again_to_the_same_episode() {
    let s = with("rescue", "[brain.motion.explore]\nturn_max_deg = 90.0\n");
    let ep = run(&s, OPTS);
    let dir = std::env::temp_dir().join(format!("flybrain-model-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    host_sim::output::write_run(&dir, &s, &OPTS, &ep).expect("written");
    let text = std::fs::read_to_string(dir.join("config.toml")).expect("config.toml");
    for line in [
        "[brain.mb.stdp]",
        "a_plus = 0.8",
        "[brain.bsn]",
        "g_drive = 40.0",
        "[brain.motion.explore]",
        "turn_max_deg = 90.0",
    ] {
        assert!(text.contains(line), "{line} not in config.toml");
    }
    let again = Scenario::load(&dir.join("config.toml")).unwrap_or_else(|e| panic!("{e}"));
    let ep2 = run(&again, OPTS);
    assert_eq!(ep.recording, ep2.recording);
    let _ = std::fs::remove_dir_all(&dir);
    // The resolved file of an unchanged scenario is still the firmware's preset.
    let plain = scenario("rescue");
    let ep = run(&plain, OPTS);
    host_sim::output::write_run(&dir, &plain, &OPTS, &ep).expect("written");
    let listed = Scenario::load(&dir.join("config.toml")).unwrap_or_else(|e| panic!("{e}"));
    assert!(checked_preset(&listed).is_ok());
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_changed_model_is_refused_by_the_firmware_links() {
    let s = with("rescue", "[brain.mb.stdp]\na_plus = 1.0\n");
    let e = checked_preset(&s).expect_err("not a preset").to_string();
    assert!(e.contains("firmware knows only the presets"), "{e}");
}
