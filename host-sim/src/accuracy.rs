//! Fixed point against `f64`: the same brain code in both arithmetics.
//!
//! Two comparisons per scenario and seed:
//! - **Lockstep.** The fixed-point brain drives the robot; an `f64` brain built from the same
//!   configuration and seed is stepped with the very same sensor frames. Every network step's
//!   spikes of both are recorded, and per robot step the plastic weights, the EB estimate and
//!   the chosen behavior are compared. The two brains share their noise bit for bit (integer
//!   generator), so every difference is arithmetic.
//! - **Closed loop.** The episode run in each arithmetic on its own (as `host-sim run
//!   --arith`): whether each of the scenario's outcomes comes out the same.
//!
//! Three yardsticks are measured the same way, in lockstep ([`Comparison`]): `f32` against
//! `f64` (a float port), and `f64` at a 16× finer step (the equations, nearly) against `f64`
//! and against fixed point at the model's step, the fine-step brain driving the robot in
//! both, so that the last two say whether the fixed side or the step size is at fault.
//!
//! Spike matching: per neuron, the two spike trains are matched greedily in time order, a
//! fixed-point spike pairing with an `f64` spike at most one network step away; the matched
//! fraction is `matched / max(spikes_fixed, spikes_f64)` (an extra spike on either side counts
//! against it).

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use brain_core::io::{Behavior, Reason};
use brain_core::mb::MbNeuron;
use brain_core::{Brain, BrainConfig, Bsn, Fixed, MushroomBody, Observer, Scalar};
use rayon::prelude::*;
use serde::Serialize;

use crate::batch::{SeedRangeError, seed_count};
use crate::output::OutputError;
use crate::scenario::{Experiment, Scenario};
use crate::sim::{Arith, RunOptions, brain_config_2, bsn_config, run};
use crate::world::World;

/// Spike trains of one brain: per network, per neuron, the network steps it spiked at.
#[derive(Clone, Debug, Default)]
struct SpikeLog {
    mb_step: u32,
    bsn_step: u32,
    mb: Vec<Vec<u32>>,
    bsn: Vec<Vec<u32>>,
}

impl<S: Scalar> Observer<S> for SpikeLog {
    fn mb_step<const O: usize>(&mut self, mb: &MushroomBody<S, O>) {
        self.mb_step += 1;
        self.mb.resize(MbNeuron::PAPER.len(), Vec::new());
        for (k, &n) in MbNeuron::PAPER.iter().enumerate() {
            if mb.spiked(n) {
                self.mb[k].push(self.mb_step);
            }
        }
    }

    fn bsn_step<const N: usize>(&mut self, bsn: &Bsn<S, N>) {
        self.bsn_step += 1;
        self.bsn.resize(2 * N, Vec::new());
        let spiked = bsn.input_spiked().iter().chain(bsn.wta_spiked().iter());
        for (k, &s) in spiked.enumerate() {
            if s {
                self.bsn[k].push(self.bsn_step);
            }
        }
    }
}

/// Spikes of one network in both arithmetics and how many matched within ±1 network step.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize)]
pub struct SpikeMatch {
    /// Spikes of the fixed-point brain.
    pub fixed: u64,
    /// Spikes of the `f64` brain.
    pub f64: u64,
    /// Pairs within ±1 network step.
    pub matched: u64,
}

impl SpikeMatch {
    /// The spikes of the side that spiked more: what the matched fraction is of.
    pub fn spikes(&self) -> u64 {
        self.fixed.max(self.f64)
    }

    /// `matched / max(fixed, f64)`, 1 when neither spiked.
    pub fn fraction(&self) -> f64 {
        let n = self.spikes();
        if n == 0 {
            1.0
        } else {
            self.matched as f64 / n as f64
        }
    }

    fn add(&mut self, o: SpikeMatch) {
        self.fixed += o.fixed;
        self.f64 += o.f64;
        self.matched += o.matched;
    }
}

/// Greedy matching of two sorted spike-time lists within ±`tol` steps.
fn match_trains(a: &[u32], b: &[u32], tol: u32) -> u64 {
    let (mut i, mut j, mut m) = (0, 0, 0);
    while i < a.len() && j < b.len() {
        if a[i].abs_diff(b[j]) <= tol {
            m += 1;
            i += 1;
            j += 1;
        } else if a[i] < b[j] {
            i += 1;
        } else {
            j += 1;
        }
    }
    m
}

fn compare_trains(fixed: &[Vec<u32>], reference: &[Vec<u32>]) -> SpikeMatch {
    let empty = Vec::new();
    let n = fixed.len().max(reference.len());
    let mut out = SpikeMatch::default();
    for k in 0..n {
        let a = fixed.get(k).unwrap_or(&empty);
        let b = reference.get(k).unwrap_or(&empty);
        out.add(SpikeMatch {
            fixed: a.len() as u64,
            f64: b.len() as u64,
            matched: match_trains(a, b, 1),
        });
    }
    out
}

/// One scenario and seed, fixed point against `f64`.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct SeedAccuracy {
    /// Scenario.
    pub scenario: String,
    /// Seed.
    pub seed: u64,
    /// Robot steps compared in lockstep.
    pub robot_steps: u32,
    /// MB spikes.
    pub mb_spikes: SpikeMatch,
    /// BSN spikes (input and WTA neurons).
    pub bsn_spikes: SpikeMatch,
    /// Largest difference of an MB plastic weight over the episode.
    pub max_weight_diff: f64,
    /// Largest distance between the two EB position estimates, in mm.
    pub max_eb_diff_mm: f64,
    /// The distance at the last robot step, in mm.
    pub final_eb_diff_mm: f64,
    /// Robot steps in which both chose the same behavior.
    pub same_behavior: u32,
    /// Robot steps in which both chose the same behavior for the same reason.
    pub same_behavior_and_reason: u32,
    /// Per outcome of the closed-loop episodes: whether both arithmetics agree.
    pub outcomes_agree: BTreeMap<String, bool>,
}

impl SeedAccuracy {
    /// Nothing compared yet.
    fn none(scenario: &str, seed: u64) -> Self {
        SeedAccuracy {
            scenario: scenario.into(),
            seed,
            robot_steps: 0,
            mb_spikes: SpikeMatch::default(),
            bsn_spikes: SpikeMatch::default(),
            max_weight_diff: 0.0,
            max_eb_diff_mm: 0.0,
            final_eb_diff_mm: 0.0,
            same_behavior: 0,
            same_behavior_and_reason: 0,
            outcomes_agree: BTreeMap::new(),
        }
    }
}

/// `Brain<S>` built from `cfg` against `Brain<R>` built from `reference_cfg`, in lockstep on
/// the frames of the world `Brain<S>` drives.
fn lockstep<S: Scalar, R: Scalar, const N: usize>(
    s: &Scenario,
    seed: u64,
    cfg: &BrainConfig<N>,
    reference_cfg: &BrainConfig<N>,
) -> SeedAccuracy {
    let mut world = World::new(s, seed);
    let mut fixed = Brain::<S, N>::new(cfg, seed);
    let mut reference = Brain::<R, N>::new(reference_cfg, seed);
    let (mut log_fixed, mut log_ref) = (SpikeLog::default(), SpikeLog::default());
    let mut acc = SeedAccuracy::none(s.experiment.name(), seed);
    let unit = brain_core::eb::UNIT_MM as f64;
    let (mut homing_seen, mut at_home) = (false, 0);
    for step in 1..=s.robot_steps {
        let frame = world.sense(step);
        let a = fixed.step_observed(&frame, &mut log_fixed);
        let b = reference.step_observed(&frame, &mut log_ref);
        acc.robot_steps = step;
        for o in 0..brain_core::io::ODORS {
            for p in 0..2 {
                let d =
                    (fixed.mb().weight(o, p).to_f64() - reference.mb().weight(o, p).to_f64()).abs();
                acc.max_weight_diff = acc.max_weight_diff.max(d);
            }
        }
        let (fx, fy) = fixed.eb().position();
        let (rx, ry) = reference.eb().position();
        let d = (fx.to_f64() - rx.to_f64()).hypot(fy.to_f64() - ry.to_f64()) * unit;
        acc.max_eb_diff_mm = acc.max_eb_diff_mm.max(d);
        acc.final_eb_diff_mm = d;
        let (ca, cb) = (&a.command, &b.command);
        acc.same_behavior += u32::from(ca.behavior == cb.behavior);
        acc.same_behavior_and_reason +=
            u32::from((ca.behavior, ca.reason) == (cb.behavior, cb.reason));
        world.execute(ca);
        // The episode ends where `run` ends it: home, and the report given.
        homing_seen |= ca.behavior == Behavior::Homing;
        if ca.behavior == Behavior::Rest && ca.reason == Reason::Eb && homing_seen {
            at_home += 1;
            if at_home >= 2 {
                break;
            }
        }
    }
    acc.mb_spikes = compare_trains(&log_fixed.mb, &log_ref.mb);
    acc.bsn_spikes = compare_trains(&log_fixed.bsn, &log_ref.bsn);
    acc
}

/// Compares `f32` with `f64` in lockstep on one scenario and seed, the yardstick of what a
/// float port would give (no closed-loop outcomes: `host-sim run` has no `f32`).
pub fn compare_f32(s: &Scenario, seed: u64) -> SeedAccuracy {
    match s.experiment {
        Experiment::Bsn => lockstep::<f32, f64, 4>(s, seed, &bsn_config(s), &bsn_config(s)),
        _ => lockstep::<f32, f64, 2>(s, seed, &brain_config_2(s), &brain_config_2(s)),
    }
}

/// Euler sub-steps of the fine-step reference, per network step.
pub const FINE_SUBSTEPS: u16 = 16;

fn fine<const N: usize>(mut cfg: BrainConfig<N>) -> BrainConfig<N> {
    cfg.mb.neuron.substeps = cfg.mb.neuron.substeps.saturating_mul(FINE_SUBSTEPS);
    cfg.bsn.neuron.substeps = cfg.bsn.neuron.substeps.saturating_mul(FINE_SUBSTEPS);
    cfg
}

/// Compares `f64` at `h / FINE_SUBSTEPS` (every neuron integrated in [`FINE_SUBSTEPS`] Euler
/// steps per network step) with `f64` at the model's `h`, in lockstep: how far the model's
/// own step size is from the equations it integrates — the yardstick of which disagreement
/// between the arithmetics is the arithmetic's fault.
pub fn compare_fine_step(s: &Scenario, seed: u64) -> SeedAccuracy {
    match s.experiment {
        Experiment::Bsn => lockstep::<f64, f64, 4>(s, seed, &fine(bsn_config(s)), &bsn_config(s)),
        _ => lockstep::<f64, f64, 2>(s, seed, &fine(brain_config_2(s)), &brain_config_2(s)),
    }
}

/// Compares fixed point at the model's `h` with `f64` at `h / FINE_SUBSTEPS`, the fine-step
/// brain driving the robot as in [`compare_fine_step`], so that the two yardsticks share
/// their episodes: beside [`compare_fine_step`] (`f64` at `h` against the same reference), it
/// says whether fixed point is farther from the equations than `f64` is, i.e. whether a
/// disagreement between the arithmetics is the fixed side's fault or the step size's.
pub fn compare_fine_step_fixed(s: &Scenario, seed: u64) -> SeedAccuracy {
    match s.experiment {
        Experiment::Bsn => lockstep::<f64, Fixed, 4>(s, seed, &fine(bsn_config(s)), &bsn_config(s)),
        _ => lockstep::<f64, Fixed, 2>(s, seed, &fine(brain_config_2(s)), &brain_config_2(s)),
    }
}

/// Compares the two arithmetics on one scenario and seed.
pub fn compare(s: &Scenario, seed: u64) -> SeedAccuracy {
    let mut acc = match s.experiment {
        Experiment::Bsn => lockstep::<Fixed, f64, 4>(s, seed, &bsn_config(s), &bsn_config(s)),
        _ => lockstep::<Fixed, f64, 2>(s, seed, &brain_config_2(s), &brain_config_2(s)),
    };
    let opts = |arith| RunOptions {
        seed,
        arith,
        neurons: false,
    };
    let a = run(s, opts(Arith::Fixed)).summary.outcomes;
    let b = run(s, opts(Arith::F64)).summary.outcomes;
    acc.outcomes_agree = a
        .iter()
        .map(|(k, v)| (k.clone(), b.get(k) == Some(v)))
        .collect();
    acc
}

/// One scenario over its seeds.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ScenarioAccuracy {
    /// Scenario.
    pub scenario: String,
    /// Seeds compared.
    pub seeds: u64,
    /// Robot steps compared in lockstep, over all seeds.
    pub robot_steps: u64,
    /// MB spikes, over all seeds.
    pub mb_spikes: SpikeMatch,
    /// MB spikes matched within ±1 network step.
    pub mb_matched: f64,
    /// BSN spikes, over all seeds.
    pub bsn_spikes: SpikeMatch,
    /// BSN spikes matched within ±1 network step.
    pub bsn_matched: f64,
    /// Largest plastic-weight difference of any seed.
    pub max_weight_diff: f64,
    /// Largest EB difference of any seed at any step, in mm.
    pub max_eb_diff_mm: f64,
    /// Largest EB difference of any seed at its last step, in mm.
    pub max_final_eb_diff_mm: f64,
    /// Fraction of robot steps with the same behavior.
    pub same_behavior: f64,
    /// Fraction of robot steps with the same behavior and reason.
    pub same_behavior_and_reason: f64,
    /// Per outcome, the fraction of seeds in which both arithmetics agree.
    pub outcomes_agree: BTreeMap<String, f64>,
}

/// Aggregates the seeds of one scenario.
pub fn aggregate(rows: &[SeedAccuracy]) -> ScenarioAccuracy {
    let mut mb = SpikeMatch::default();
    let mut bsn = SpikeMatch::default();
    let mut agree: BTreeMap<String, (u64, u64)> = BTreeMap::new();
    let (mut steps, mut same, mut same_r) = (0u64, 0u64, 0u64);
    for r in rows {
        mb.add(r.mb_spikes);
        bsn.add(r.bsn_spikes);
        steps += u64::from(r.robot_steps);
        same += u64::from(r.same_behavior);
        same_r += u64::from(r.same_behavior_and_reason);
        for (k, &v) in &r.outcomes_agree {
            let e = agree.entry(k.clone()).or_default();
            e.0 += u64::from(v);
            e.1 += 1;
        }
    }
    let frac = |a: u64, b: u64| if b == 0 { 1.0 } else { a as f64 / b as f64 };
    let max = |f: fn(&SeedAccuracy) -> f64| rows.iter().map(f).fold(0.0, f64::max);
    ScenarioAccuracy {
        scenario: rows.first().map_or(String::new(), |r| r.scenario.clone()),
        seeds: rows.len() as u64,
        robot_steps: steps,
        mb_spikes: mb,
        mb_matched: mb.fraction(),
        bsn_spikes: bsn,
        bsn_matched: bsn.fraction(),
        max_weight_diff: max(|r| r.max_weight_diff),
        max_eb_diff_mm: max(|r| r.max_eb_diff_mm),
        max_final_eb_diff_mm: max(|r| r.final_eb_diff_mm),
        same_behavior: frac(same, steps),
        same_behavior_and_reason: frac(same_r, steps),
        outcomes_agree: agree
            .into_iter()
            .map(|(k, (a, n))| (k, frac(a, n)))
            .collect(),
    }
}

/// What is compared with what.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Comparison {
    /// The product against the reference ([`compare`]).
    FixedVsF64,
    /// A float port against the reference ([`compare_f32`]).
    F32VsF64,
    /// The reference at a 16× finer step against the reference ([`compare_fine_step`]).
    FineStepVsF64,
    /// The reference at a 16× finer step against the product ([`compare_fine_step_fixed`]).
    FineStepVsFixed,
}

impl Comparison {
    /// Every comparison, in report order.
    pub const ALL: [Comparison; 4] = [
        Comparison::FixedVsF64,
        Comparison::F32VsF64,
        Comparison::FineStepVsF64,
        Comparison::FineStepVsFixed,
    ];

    /// A heading for it.
    pub fn title(self) -> &'static str {
        match self {
            Comparison::FixedVsF64 => "fixed point vs f64 (the product against the reference)",
            Comparison::F32VsF64 => "f32 vs f64 (what a float port would give)",
            Comparison::FineStepVsF64 => {
                "f64 at h/16 vs f64 at h (the model's own step size against the equations)"
            }
            Comparison::FineStepVsFixed => {
                "f64 at h/16 vs fixed point at h (the product against the equations: beside the \
                 table above, whether fixed point is farther from them than f64)"
            }
        }
    }

    fn run(self, s: &Scenario, seed: u64) -> SeedAccuracy {
        match self {
            Comparison::FixedVsF64 => compare(s, seed),
            Comparison::F32VsF64 => compare_f32(s, seed),
            Comparison::FineStepVsF64 => compare_fine_step(s, seed),
            Comparison::FineStepVsFixed => compare_fine_step_fixed(s, seed),
        }
    }
}

/// Runs comparison `c` on seeds `first..=last` of `s`, in parallel (at most
/// [`MAX_SEEDS`](crate::batch::MAX_SEEDS) seeds).
pub fn compare_seeds(
    s: &Scenario,
    first: u64,
    last: u64,
    c: Comparison,
) -> Result<Vec<SeedAccuracy>, SeedRangeError> {
    seed_count(first, last)?;
    Ok((first..=last)
        .collect::<Vec<_>>()
        .par_iter()
        .map(|&seed| c.run(s, seed))
        .collect())
}

/// A table cell for a fraction of spikes matched: `–` when neither arithmetic spiked (a
/// network the scenario never drives), where a percentage of nothing would read as a result.
fn matched_cell(fraction: f64, spikes: u64) -> String {
    if spikes == 0 {
        "– (no spikes)".into()
    } else {
        format!("{:.2} % of {spikes}", 100.0 * fraction)
    }
}

/// The Markdown table of `rows` (one line per scenario).
pub fn table(rows: &[ScenarioAccuracy]) -> String {
    let mut t = String::from(
        "| scenario | seeds | robot steps | MB spikes ±1 step | BSN spikes ±1 step | max weight diff | max EB diff (mm) | same behavior | outcomes agree |\n\
         |---|---|---|---|---|---|---|---|---|\n",
    );
    for r in rows {
        let mut agree = r
            .outcomes_agree
            .iter()
            .map(|(k, v)| format!("`{k}` {:.0} %", 100.0 * v))
            .collect::<Vec<_>>()
            .join(", ");
        if agree.is_empty() {
            // Only fixed point vs f64 runs closed-loop episodes in both.
            agree.push('–');
        }
        t.push_str(&format!(
            "| {} | {} | {} | {} | {} | {:.4} | {:.2} | {:.2} % | {} |\n",
            r.scenario,
            r.seeds,
            r.robot_steps,
            matched_cell(r.mb_matched, r.mb_spikes.spikes()),
            matched_cell(r.bsn_matched, r.bsn_spikes.spikes()),
            r.max_weight_diff,
            r.max_eb_diff_mm,
            100.0 * r.same_behavior,
            agree
        ));
    }
    t
}

/// The goal for spikes matched within ±1 network step, per network and scenario.
pub const SPIKE_GOAL: f64 = 0.99;
/// The goal for robot steps with the same behavior, per scenario.
pub const BEHAVIOR_GOAL: f64 = 0.99;
/// The goal for the EB estimates' difference, in mm…
pub const EB_GOAL_MM: f64 = 1.0;
/// …after this many robot steps.
pub const EB_GOAL_ROBOT_STEPS: u32 = 1000;

/// The heading of [`goals`]' list.
pub const GOALS_TITLE: &str = "Goals, fixed point vs f64";

/// Where each scenario stands against the accuracy goals, from the rows of fixed point vs
/// `f64` (`rows`, and its `seeds` for the episodes' lengths): one Markdown line per goal,
/// naming the scenarios that meet it and those that miss it with their figure. A network a
/// scenario never drives (no spikes in either arithmetic) is neither.
pub fn goals(rows: &[ScenarioAccuracy], seeds: &[SeedAccuracy]) -> String {
    let pct = |x: f64| format!("{:.1} %", 100.0 * x);
    // A figure below its goal is shown rounded down, so that it never reads as the goal.
    let pct_below = |x: f64| format!("{:.1} %", (1000.0 * x).floor() / 10.0);
    let verdict = |what: String, cells: Vec<(&str, f64)>, goal: f64| {
        let (mut met, mut missed) = (Vec::new(), Vec::new());
        for (name, x) in cells {
            if x >= goal {
                met.push(name.to_string());
            } else {
                missed.push(format!("{name} {}", pct_below(x)));
            }
        }
        let list = |v: Vec<String>| {
            if v.is_empty() {
                "none".to_string()
            } else {
                v.join(", ")
            }
        };
        format!(
            "- {what}: met in {}; not met in {}.\n",
            list(met),
            list(missed)
        )
    };
    type Network = fn(&ScenarioAccuracy) -> SpikeMatch;
    let networks: [(&str, Network); 2] = [("MB", |r| r.mb_spikes), ("BSN", |r| r.bsn_spikes)];
    let mut out = String::new();
    for (network, spikes) in networks {
        let cells = rows
            .iter()
            .filter(|r| spikes(r).spikes() > 0)
            .map(|r| (r.scenario.as_str(), spikes(r).fraction()))
            .collect();
        let what = format!(
            "{network} spikes matched within ±1 network step ≥ {}",
            pct(SPIKE_GOAL)
        );
        out += &verdict(what, cells, SPIKE_GOAL);
    }
    out += &verdict(
        format!(
            "the same behavior in ≥ {} of robot steps",
            pct(BEHAVIOR_GOAL)
        ),
        rows.iter()
            .map(|r| (r.scenario.as_str(), r.same_behavior))
            .collect(),
        BEHAVIOR_GOAL,
    );
    let eb = rows.iter().map(|r| r.max_eb_diff_mm).fold(0.0, f64::max);
    let longest = seeds.iter().map(|r| r.robot_steps).max().unwrap_or(0);
    let verdict = if longest < EB_GOAL_ROBOT_STEPS {
        format!(
            "not measured: the longest episode compared is {longest} robot steps \
             (`--robot-steps {EB_GOAL_ROBOT_STEPS}` measures it)"
        )
    } else if eb < EB_GOAL_MM {
        format!("met, over episodes of up to {longest} robot steps")
    } else {
        format!("not met, over episodes of up to {longest} robot steps")
    };
    let last = rows
        .iter()
        .map(|r| r.max_final_eb_diff_mm)
        .fold(0.0, f64::max);
    out += &format!(
        "- EB estimates within {EB_GOAL_MM} mm after {EB_GOAL_ROBOT_STEPS} robot steps: \
         {verdict}; the largest difference is {eb:.4} mm at any robot step, {last:.4} mm at \
         an episode's last.\n"
    );
    out
}

/// Writes `accuracy.csv` (a row per scenario and seed, fixed point vs f64), `accuracy.json`
/// (per comparison, per scenario) and `accuracy.md` (a table per comparison, then where fixed
/// point vs f64 stands against the [`goals`]) into `dir`.
pub fn write_accuracy(
    dir: &Path,
    seeds: &[SeedAccuracy],
    sections: &[(Comparison, Vec<ScenarioAccuracy>)],
) -> Result<Vec<PathBuf>, OutputError> {
    let fail = |p: &Path, e: &dyn std::fmt::Display| OutputError {
        path: p.to_path_buf(),
        message: e.to_string(),
    };
    crate::output::create_output_dir(dir)?;
    let csv_path = dir.join("accuracy.csv");
    let write_csv = || -> Result<(), Box<dyn std::error::Error>> {
        let mut w = csv::Writer::from_path(&csv_path)?;
        w.write_record([
            "scenario",
            "seed",
            "robot_steps",
            "mb_spikes_fixed",
            "mb_spikes_f64",
            "mb_matched",
            "bsn_spikes_fixed",
            "bsn_spikes_f64",
            "bsn_matched",
            "max_weight_diff",
            "max_eb_diff_mm",
            "final_eb_diff_mm",
            "same_behavior",
            "same_behavior_and_reason",
            "outcomes_disagreeing",
        ])?;
        for r in seeds {
            let disagree = r
                .outcomes_agree
                .iter()
                .filter(|(_, v)| !**v)
                .map(|(k, _)| k.as_str())
                .collect::<Vec<_>>()
                .join(" ");
            w.write_record([
                r.scenario.clone(),
                r.seed.to_string(),
                r.robot_steps.to_string(),
                r.mb_spikes.fixed.to_string(),
                r.mb_spikes.f64.to_string(),
                r.mb_spikes.matched.to_string(),
                r.bsn_spikes.fixed.to_string(),
                r.bsn_spikes.f64.to_string(),
                r.bsn_spikes.matched.to_string(),
                r.max_weight_diff.to_string(),
                r.max_eb_diff_mm.to_string(),
                r.final_eb_diff_mm.to_string(),
                r.same_behavior.to_string(),
                r.same_behavior_and_reason.to_string(),
                disagree,
            ])?;
        }
        w.flush()?;
        Ok(())
    };
    write_csv().map_err(|e| fail(&csv_path, &e))?;
    let json_path = dir.join("accuracy.json");
    let by_name: BTreeMap<String, &Vec<ScenarioAccuracy>> = sections
        .iter()
        .map(|(c, rows)| {
            let name = serde_json::to_value(c)
                .ok()
                .and_then(|v| v.as_str().map(String::from))
                .unwrap_or_default();
            (name, rows)
        })
        .collect();
    let json = serde_json::to_string_pretty(&by_name).map_err(|e| fail(&json_path, &e))?;
    std::fs::write(&json_path, json + "\n").map_err(|e| fail(&json_path, &e))?;
    let md_path = dir.join("accuracy.md");
    let mut md: String = sections
        .iter()
        .map(|(c, rows)| format!("## {}\n\n{}\n", c.title(), table(rows)))
        .collect();
    if let Some((_, rows)) = sections.iter().find(|(c, _)| *c == Comparison::FixedVsF64) {
        md += &format!("## {GOALS_TITLE}\n\n{}", goals(rows, seeds));
    }
    std::fs::write(&md_path, md).map_err(|e| fail(&md_path, &e))?;
    Ok(vec![csv_path, json_path, md_path])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn spike_trains_match_within_one_step_one_to_one() {
        assert_eq!(match_trains(&[10, 20, 30], &[11, 20, 32], 1), 2);
        assert_eq!(match_trains(&[10, 11], &[10], 1), 1);
        assert_eq!(match_trains(&[], &[5], 1), 0);
        let m = compare_trains(&[vec![10, 20], vec![]], &[vec![10, 21], vec![7]]);
        assert_eq!(
            m,
            SpikeMatch {
                fixed: 2,
                f64: 3,
                matched: 2
            }
        );
        assert!((m.fraction() - 2.0 / 3.0).abs() < 1e-12);
    }

    #[test]
    fn a_network_without_spikes_reads_as_none_not_as_a_percentage() {
        assert_eq!(matched_cell(1.0, 0), "– (no spikes)");
        assert_eq!(matched_cell(0.5, 10), "50.00 % of 10");
    }

    fn row(name: &str, mb: SpikeMatch, same_behavior: f64, eb: f64) -> ScenarioAccuracy {
        ScenarioAccuracy {
            scenario: name.into(),
            seeds: 1,
            robot_steps: 100,
            mb_spikes: mb,
            mb_matched: mb.fraction(),
            bsn_spikes: SpikeMatch::default(),
            bsn_matched: 1.0,
            max_weight_diff: 0.0,
            max_eb_diff_mm: eb,
            max_final_eb_diff_mm: eb / 2.0,
            same_behavior,
            same_behavior_and_reason: same_behavior,
            outcomes_agree: BTreeMap::new(),
        }
    }

    fn seed_of(robot_steps: u32) -> SeedAccuracy {
        SeedAccuracy {
            robot_steps,
            ..SeedAccuracy::none("a", 1)
        }
    }

    #[test]
    fn goals_name_who_meets_and_who_misses_each() {
        let spikes = |matched| SpikeMatch {
            fixed: 1000,
            f64: 1000,
            matched,
        };
        let rows = [
            row("a", spikes(990), 0.995, 0.002),
            row("b", spikes(989), 0.99, 0.004),
            row("c", SpikeMatch::default(), 0.5, 0.001),
            row("d", spikes(1000), 0.989_99, 0.0),
        ];
        let g = goals(&rows, &[seed_of(1000)]);
        let lines: Vec<&str> = g.lines().collect();
        assert_eq!(lines.len(), 4, "{g}");
        // 99.0 % meets the goal, 98.9 % does not; c's MB never spiked: neither.
        assert!(
            lines[0].ends_with("met in a, d; not met in b 98.9 %."),
            "{g}"
        );
        // No network spiked in any: no verdict either way.
        assert!(lines[1].ends_with("met in none; not met in none."), "{g}");
        // 98.999 % is shown as 98.9 %, never as the goal it misses.
        assert!(
            lines[2].ends_with("met in a, b; not met in c 50.0 %, d 98.9 %."),
            "{g}"
        );
        assert!(
            lines[3].contains(": met, over episodes of up to 1000"),
            "{g}"
        );
        assert!(
            lines[3].contains("0.0040 mm at any robot step, 0.0020 mm"),
            "{g}"
        );
        // Too short to speak of the goal's horizon, and over the bound.
        let short = goals(&[row("a", spikes(990), 1.0, 0.002)], &[seed_of(999)]);
        assert!(
            short.contains("not measured: the longest episode compared is 999"),
            "{short}"
        );
        let far = goals(&[row("a", spikes(990), 1.0, 1.0)], &[seed_of(1000)]);
        assert!(far.contains(": not met, over episodes"), "{far}");
    }

    #[test]
    fn fixed_point_departs_from_f64_less_than_the_step_size_does() {
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenarios/mb.toml");
        let s = Scenario::load(&path).unwrap();
        let fixed = aggregate(&[compare(&s, 1)]);
        let fine = aggregate(&[compare_fine_step(&s, 1)]);
        assert!(
            fixed.robot_steps > 100 && fixed.mb_spikes.f64 > 100,
            "{fixed:?}"
        );
        // The rates agree (within 3 % in one episode), the timing mostly (within one network
        // step), and much better than f64 agrees with itself at a finer step. One episode's
        // counts part by a few spikes in a hundred (seed 1: 1,062 against 1,039; seeds 1–5:
        // 0–3.6 %): a spike a step earlier or later moves the plastic weights, and the
        // weights the later spikes. Over 20 seeds they agree within 0.1 % (`host-sim
        // accuracy`); at h/16 the count moves by 6.5 % (seed 1).
        let (a, b) = (fixed.mb_spikes.fixed as f64, fixed.mb_spikes.f64 as f64);
        assert!((a - b).abs() / b < 0.03, "{fixed:?}");
        assert!(fixed.mb_matched > 0.8, "{fixed:?}");
        assert!(
            fixed.mb_matched > fine.mb_matched + 0.3,
            "{fixed:?} {fine:?}"
        );
        assert!(
            fixed.same_behavior > fine.same_behavior,
            "{fixed:?} {fine:?}"
        );
        // Path integration does not drift apart.
        assert!(fixed.max_eb_diff_mm < 1.0, "{fixed:?}");
        // Against the equations (f64 at h/16, in the same episode), fixed point at h is as
        // far as f64 at h is: the step size, not the arithmetic, sets how well the spikes
        // follow the model (seed 1: 31.7 % and 32.6 % of MB spikes within a step, the same
        // behavior in 86.9 % and 86.7 % of robot steps).
        let fine_fixed = aggregate(&[compare_fine_step_fixed(&s, 1)]);
        assert_eq!(fine_fixed.robot_steps, fine.robot_steps);
        assert!(
            (fine_fixed.mb_matched - fine.mb_matched).abs() < 0.05,
            "{fine_fixed:?} {fine:?}"
        );
        assert!(
            (fine_fixed.same_behavior - fine.same_behavior).abs() < 0.02,
            "{fine_fixed:?} {fine:?}"
        );
        assert!(fixed.mb_matched > fine_fixed.mb_matched + 0.3);
    }
}
