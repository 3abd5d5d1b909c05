//! One episode, software in the loop: the world senses, the brain steps, the world carries out
//! the command; everything is recorded, and the experiment's outcomes are judged at the end.

use std::collections::BTreeMap;

use brain_core::io::{Behavior, Reason};
use brain_core::mb::{APPROACH, ESCAPE, MbNeuron};
use brain_core::{
    Brain, BrainConfig, Bsn, Fixed, MbInput, MushroomBody, Observer, Reaction, Scalar,
};
use serde::Serialize;

use std::path::Path;

use hil_protocol::Preset;

use crate::link::{Link, LinkError, LinkSpec};
use crate::record::{ArenaSketch, NeuronSample, ObjectSketch, Recording, StepRecord};
use crate::robot::{Robot, RobotError};
use crate::scenario::{Effect, Experiment, Scenario, Shape};
use crate::world::{World, wrap};

/// The arithmetic the brain computes in.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, clap::ValueEnum)]
#[serde(rename_all = "lowercase")]
pub enum Arith {
    /// 16.16 fixed point (the product).
    Fixed,
    /// `f64` (the reference).
    F64,
}

impl Arith {
    /// Its name in files.
    pub fn name(self) -> &'static str {
        match self {
            Arith::Fixed => "fixed",
            Arith::F64 => "f64",
        }
    }
}

/// How to run an episode.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct RunOptions {
    /// Seed of the brain's noise, the odometry error and the sensor noise.
    pub seed: u64,
    /// The brain's arithmetic.
    pub arith: Arith,
    /// Record every network step (neurons.csv and the potential figures).
    pub neurons: bool,
}

/// What summary.json holds.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct Summary {
    /// Scenario (experiment) name.
    pub scenario: String,
    /// Seed.
    pub seed: u64,
    /// Arithmetic.
    pub arith: String,
    /// Robot steps run.
    pub robot_steps: u32,
    /// The paper's expected results, each true or false.
    pub outcomes: BTreeMap<String, bool>,
    /// Numbers behind them.
    pub metrics: BTreeMap<String, f64>,
}

/// A finished episode.
#[derive(Clone, Debug)]
pub struct Episode {
    /// Everything recorded.
    pub recording: Recording,
    /// The judged outcomes.
    pub summary: Summary,
}

/// Why an episode on a robot outside this process stopped.
#[derive(Debug, thiserror::Error)]
pub enum RunError {
    /// The brain's link failed.
    #[error(transparent)]
    Link(#[from] LinkError),
    /// The robot failed.
    #[error(transparent)]
    Robot(#[from] RobotError),
}

/// A [`RunError`] of an episode on the internal world, which cannot fail, as a [`LinkError`].
fn link_only(e: RunError) -> LinkError {
    match e {
        RunError::Link(e) => e,
        RunError::Robot(e) => LinkError::Unexpected(e.to_string()),
    }
}

/// The brain configuration a scenario asks for (preset plus overrides).
///
/// [`Scenario::parse`] refuses a scenario whose `[brain]` tables do not fit the model
/// ([`try_brain_config`]); given one built otherwise, this panics with the reason.
pub fn brain_config_2(s: &Scenario) -> BrainConfig<2> {
    try_brain_config_2(s).unwrap_or_else(|e| panic!("{e} (a scenario file gets this error)"))
}

/// [`brain_config_2`], or why the scenario's `[brain]` tables do not fit the model.
pub fn try_brain_config_2(s: &Scenario) -> Result<BrainConfig<2>, String> {
    let mut cfg = match s.experiment {
        Experiment::Mb => BrainConfig::olfactory(),
        Experiment::FbColor | Experiment::FbShape => BrainConfig::visual(),
        Experiment::EbRandom | Experiment::EbHoming => BrainConfig::ellipsoid(),
        Experiment::Rescue | Experiment::Bsn => BrainConfig::rescue(),
    };
    crate::model::apply(&mut cfg, &s.brain)?;
    if let Some(c) = s.brain.curiosity {
        cfg.drives[0] = brain_core::DriveSource::Constant(c);
    }
    apply_common(s, &mut cfg.pb, &mut cfg.motion, &mut cfg.targets)?;
    Ok(cfg)
}

/// Checks that the scenario's brain can be built: the brain configuration of its experiment
/// ([`try_bsn_config`] or [`try_brain_config_2`]), discarded.
pub fn try_brain_config(s: &Scenario) -> Result<(), String> {
    match s.experiment {
        Experiment::Bsn => try_bsn_config(s).map(drop),
        _ => try_brain_config_2(s).map(drop),
    }
}

/// The scenario's `[brain]` with every model parameter listed at the value its brain uses
/// (for a resolved config.toml; see [`crate::model::listed`]).
pub fn listed_brain(s: &Scenario) -> Result<crate::scenario::BrainOverrides, String> {
    Ok(match s.experiment {
        Experiment::Bsn => crate::model::listed(&s.brain, &try_bsn_config(s)?),
        _ => crate::model::listed(&s.brain, &try_brain_config_2(s)?),
    })
}

fn apply_common(
    s: &Scenario,
    pb: &mut brain_core::PbConfig,
    motion: &mut brain_core::MotionConfig,
    targets: &mut brain_core::brain::TargetConfig,
) -> Result<(), String> {
    // `[brain.pb] range_mm` and `[brain.motion] home_radius_mm` say what these say: both
    // may be given if they agree (a resolved config.toml lists both).
    let agreed = |field: &str, m: f64, table: &Option<toml::Table>, key: &str| {
        let mm = (m * 1000.0).round().min(u16::MAX as f64) as u16;
        match table.as_ref().and_then(|t| t.get(key)) {
            Some(v) if v.as_integer() != Some(i64::from(mm)) => {
                let section = if key == "range_mm" { "pb" } else { "motion" };
                Err(format!(
                    "field `brain.{field}`: {m} m disagrees with `brain.{section}.{key}` ({v}); \
                     set one of them"
                ))
            }
            _ => Ok(mm),
        }
    };
    if let Some(v) = s.brain.vision_range_m {
        pb.range_mm = agreed("vision_range_m", v, &s.brain.pb, "range_mm")?;
    }
    if let Some(h) = s.brain.home_radius_m {
        motion.home_radius_mm = agreed("home_radius_m", h, &s.brain.motion, "home_radius_mm")?;
    }
    if !s.brain.targets.is_empty() {
        targets.templates.clear();
        for name in &s.brain.targets {
            if let Some(sh) = s
                .objects
                .iter()
                .find(|o| &o.name == name)
                .and_then(|o| o.shape)
            {
                // Validation bounds the list to the capacity.
                let _ = targets.templates.push(sh.features());
            }
        }
    }
    Ok(())
}

/// Runs one episode of a scenario, the brain in-process.
pub fn run(s: &Scenario, opts: RunOptions) -> Episode {
    let episode = match (s.experiment, opts.arith) {
        (Experiment::Bsn, Arith::Fixed) => run_with::<Fixed, 4>(s, opts, bsn_config(s), None, None),
        (Experiment::Bsn, Arith::F64) => run_with::<f64, 4>(s, opts, bsn_config(s), None, None),
        (_, Arith::Fixed) => run_with::<Fixed, 2>(s, opts, brain_config_2(s), None, None),
        (_, Arith::F64) => run_with::<f64, 2>(s, opts, brain_config_2(s), None, None),
    };
    // Without a link nothing can fail.
    episode.unwrap_or_else(|e| unreachable!("in-process episode: {e}"))
}

/// The firmware preset a scenario's brain is.
pub fn preset(s: &Scenario) -> Preset {
    match s.experiment {
        Experiment::Mb => Preset::Olfactory,
        Experiment::FbColor | Experiment::FbShape => Preset::Visual,
        Experiment::EbRandom | Experiment::EbHoming => Preset::Ellipsoid,
        Experiment::Rescue => Preset::Rescue,
        Experiment::Bsn => Preset::BsnTest,
    }
}

/// Runs one episode with the brain behind `spec` (in-process: [`run`] in fixed point): the
/// remote brain's commands drive the robot, and an in-process twin (fixed point, same seed)
/// checks every robot step's state digest — the metric `firmware_digest_mismatches` and the
/// outcome `firmware_bit_identical`; the metric `firmware_stops` counts the core's fail-safe
/// stops (0 in a healthy run).
pub fn run_on_link(s: &Scenario, seed: u64, spec: &LinkSpec) -> Result<Episode, LinkError> {
    run_on_link_logged(s, seed, spec, None)
}

/// [`run_on_link`]; for `qemu`, the firmware's raw defmt log (QEMU's stdout) is written to
/// `firmware_log` (see [`crate::firmware_log`]).
pub fn run_on_link_logged(
    s: &Scenario,
    seed: u64,
    spec: &LinkSpec,
    firmware_log: Option<&Path>,
) -> Result<Episode, LinkError> {
    if *spec == LinkSpec::InProcess {
        let opts = RunOptions {
            seed,
            arith: Arith::Fixed,
            neurons: false,
        };
        return Ok(run(s, opts));
    }
    let p = checked_preset(s)?;
    // Checked above: in-process returned.
    let mut link = spec
        .open_logged(p, seed, firmware_log)?
        .ok_or_else(|| LinkError::Spec("no link to open".into()))?;
    run_linked(s, seed, link.as_mut())
}

/// Runs one episode on the firmware image under QEMU (see [`run_on_link`]), with the
/// firmware's raw defmt log written to `firmware_log`.
pub fn run_on_firmware_logged(
    s: &Scenario,
    seed: u64,
    image: &Path,
    firmware_log: Option<&Path>,
) -> Result<Episode, LinkError> {
    run_on_link_logged(s, seed, &LinkSpec::Qemu(image.to_path_buf()), firmware_log)
}

/// The scenario's firmware preset, if its brain is that preset exactly (the firmware knows
/// only the presets, not a scenario's `[brain]` overrides).
pub fn checked_preset(s: &Scenario) -> Result<Preset, LinkError> {
    let p = preset(s);
    let same_as_preset = match p {
        Preset::BsnTest => bsn_config(s) == BrainConfig::<4>::bsn_test(),
        Preset::Olfactory => brain_config_2(s) == BrainConfig::olfactory(),
        Preset::Visual => brain_config_2(s) == BrainConfig::visual(),
        Preset::Ellipsoid => brain_config_2(s) == BrainConfig::ellipsoid(),
        Preset::Rescue => brain_config_2(s) == BrainConfig::rescue(),
    };
    if same_as_preset {
        Ok(p)
    } else {
        Err(LinkError::NotAPreset(p))
    }
}

/// Runs one episode through an open `link`, configured with the scenario's
/// [`checked_preset`] and `seed` (see [`run_on_link`]).
pub fn run_linked(s: &Scenario, seed: u64, link: &mut dyn Link) -> Result<Episode, LinkError> {
    let opts = RunOptions {
        seed,
        arith: Arith::Fixed,
        neurons: false,
    };
    match preset(s) {
        Preset::BsnTest => run_with::<Fixed, 4>(s, opts, bsn_config(s), Some(link), None),
        _ => run_with::<Fixed, 2>(s, opts, brain_config_2(s), Some(link), None),
    }
    .map_err(link_only)
}

/// Runs one episode on `robot` (a robot outside this process, e.g. over ARCOS) with the brain
/// behind `spec`: in-process in `opts.arith`, or behind a link in fixed point with its
/// in-process twin checking every robot step (see [`run_on_link`]).
pub fn run_on_robot(
    s: &Scenario,
    opts: RunOptions,
    spec: &LinkSpec,
    robot: &mut dyn Robot,
) -> Result<Episode, RunError> {
    let bsn = s.experiment == Experiment::Bsn;
    if *spec == LinkSpec::InProcess {
        return match (bsn, opts.arith) {
            (true, Arith::Fixed) => run_with::<Fixed, 4>(s, opts, bsn_config(s), None, Some(robot)),
            (true, Arith::F64) => run_with::<f64, 4>(s, opts, bsn_config(s), None, Some(robot)),
            (false, Arith::Fixed) => {
                run_with::<Fixed, 2>(s, opts, brain_config_2(s), None, Some(robot))
            }
            (false, Arith::F64) => {
                run_with::<f64, 2>(s, opts, brain_config_2(s), None, Some(robot))
            }
        };
    }
    let p = checked_preset(s)?;
    let mut link = spec
        .open(p, opts.seed)?
        .ok_or_else(|| LinkError::Spec("no link to open".into()))?;
    let opts = RunOptions {
        arith: Arith::Fixed,
        neurons: false,
        ..opts
    };
    if bsn {
        run_with::<Fixed, 4>(s, opts, bsn_config(s), Some(link.as_mut()), Some(robot))
    } else {
        run_with::<Fixed, 2>(s, opts, brain_config_2(s), Some(link.as_mut()), Some(robot))
    }
}

/// The four-drive test brain with the scenario's overrides.
///
/// Like [`brain_config_2`], this panics on a scenario that [`Scenario::parse`] refuses.
pub fn bsn_config(s: &Scenario) -> BrainConfig<4> {
    try_bsn_config(s).unwrap_or_else(|e| panic!("{e} (a scenario file gets this error)"))
}

/// [`bsn_config`], or why the scenario's `[brain]` tables do not fit the model.
pub fn try_bsn_config(s: &Scenario) -> Result<BrainConfig<4>, String> {
    let mut cfg = BrainConfig::bsn_test();
    crate::model::apply(&mut cfg, &s.brain)?;
    apply_common(s, &mut cfg.pb, &mut cfg.motion, &mut cfg.targets)?;
    Ok(cfg)
}

/// Records network steps through the brain's observer hook.
struct NeuronRecorder {
    on: bool,
    robot_step: u32,
    samples: Vec<NeuronSample>,
    /// Index of this robot step's first sample.
    first: usize,
    bsn_index: usize,
}

impl<S: Scalar> Observer<S> for NeuronRecorder {
    fn mb_step<const O: usize>(&mut self, mb: &MushroomBody<S, O>) {
        if !self.on {
            return;
        }
        let neurons = MbNeuron::PAPER;
        self.samples.push(NeuronSample {
            robot_step: self.robot_step,
            network_step: self.samples.len() as u32 + 1,
            mb_v: neurons.map(|n| mb.potential(n).to_f64()),
            mb_spiked: neurons.map(|n| mb.spiked(n)),
            bsn_input_v: Vec::new(),
            bsn_wta_v: Vec::new(),
            bsn_wta_spiked: Vec::new(),
        });
    }

    fn bsn_step<const N: usize>(&mut self, bsn: &Bsn<S, N>) {
        if !self.on {
            return;
        }
        if let Some(sample) = self.samples.get_mut(self.first + self.bsn_index) {
            sample.bsn_input_v = (0..N).map(|i| bsn.input_potential(i).to_f64()).collect();
            sample.bsn_wta_v = (0..N).map(|j| bsn.wta_potential(j).to_f64()).collect();
            sample.bsn_wta_spiked = bsn.wta_spiked().to_vec();
        }
        self.bsn_index += 1;
    }
}

fn sketch(s: &Scenario, world: &World, cfg_home_radius_mm: f64, vision_mm: f64) -> ArenaSketch {
    let objects = s
        .objects
        .iter()
        .map(|o| {
            let (rgb, shape) = match o.shape {
                Some(Shape::BlueT) => ([40, 80, 220], "T"),
                Some(Shape::BlueInvertedT) => ([40, 80, 220], "inverted-T"),
                Some(Shape::GreenT) => ([30, 160, 60], "T"),
                Some(Shape::GreenInvertedT) => ([30, 160, 60], "inverted-T"),
                None => ([120, 120, 120], "disc"),
            };
            ObjectSketch {
                name: o.name.clone(),
                x_mm: o.x_m * 1000.0,
                y_mm: o.y_m * 1000.0,
                rgb,
                shape: shape.into(),
                odor: o.odor,
                odor_range_mm: o.odor.map(|_| o.odor_range_m * 1000.0),
                effect: match o.effect {
                    Effect::Punishment => "punishment",
                    Effect::Reward => "reward",
                    Effect::Neutral => "neutral",
                }
                .into(),
                effect_radius_mm: o.effect_radius_m * 1000.0,
                visible: o.shape.is_some(),
                target: s.brain.targets.contains(&o.name),
            }
        })
        .collect();
    let (w, h) = world.size();
    ArenaSketch {
        scenario: s.experiment.name().into(),
        width_mm: w,
        height_mm: h,
        boxes: world.boxes().to_vec(),
        objects,
        home_mm: [world.home().x, world.home().y],
        home_radius_mm: cfg_home_radius_mm,
        vision_range_mm: vision_mm,
    }
}

fn deg(a: f64) -> f64 {
    wrap(a).to_degrees()
}

/// What the MB does with one odor alone, asked of a rested copy (learning in the copy is
/// thrown away).
pub fn mb_probe<S: Scalar>(mb: &MushroomBody<S>, odor: usize) -> brain_core::MbOutput {
    let mut copy = mb.clone();
    for _ in 0..3 {
        copy.robot_step(&MbInput::default(), &mut ());
    }
    let mut input = MbInput::<S>::default();
    input.odor[odor] = S::ONE;
    copy.robot_step(&input, &mut ())
}

fn run_with<S: Scalar, const N: usize>(
    s: &Scenario,
    opts: RunOptions,
    cfg: BrainConfig<N>,
    mut link: Option<&mut dyn Link>,
    robot: Option<&mut dyn Robot>,
) -> Result<Episode, RunError> {
    let mut mismatches = 0u32;
    let mut internal;
    let robot: &mut dyn Robot = match robot {
        Some(r) => r,
        None => {
            internal = World::new(s, opts.seed);
            &mut internal
        }
    };
    let mut brain = Brain::<S, N>::new(&cfg, opts.seed);
    let mut rec = NeuronRecorder {
        on: opts.neurons,
        robot_step: 0,
        samples: Vec::new(),
        first: 0,
        bsn_index: 0,
    };
    let mut steps = Vec::new();
    let mut at_home_steps = 0;
    let mut stranded_at = None;
    for step in 1..=s.robot_steps {
        let frame = robot.sense(step)?;
        let pose = robot.world().pose();
        rec.robot_step = step;
        rec.first = rec.samples.len();
        rec.bsn_index = 0;
        let out = brain.step_observed(&frame, &mut rec);
        let t = &out.telemetry;
        let cmd = match link.as_mut() {
            Some(l) => {
                let (remote, telemetry) = l.step(&frame)?;
                mismatches += u32::from(telemetry.digest != t.digest || remote != out.command);
                remote
            }
            None => out.command,
        };
        let (tx, ty) = robot.world().true_in_odometry_frame();
        let eb = brain.eb();
        let (ex, ey) = eb.position();
        let unit = brain_core::eb::UNIT_MM as f64;
        let (ewx, ewy) = robot
            .world()
            .odometry_to_world(ex.to_f64() * unit, ey.to_f64() * unit);
        let exec = robot.execute(&cmd)?;
        let q16 = |v: i32| v as f64 / 65536.0;
        steps.push(StepRecord {
            step,
            true_x_mm: pose.x,
            true_y_mm: pose.y,
            true_heading_deg: deg(pose.th),
            odom_x_mm: frame.odometry.x_mm,
            odom_y_mm: frame.odometry.y_mm,
            odom_heading_deg: deg(frame.odometry.heading as f64 / 65536.0 * core::f64::consts::TAU),
            true_r_mm: tx.hypot(ty),
            true_nu_deg: deg(libm::atan2(ty, tx)),
            eb_r_mm: t.eb_r_mm as f64,
            eb_nu_deg: deg(t.eb_nu as f64 / 4_294_967_296.0 * core::f64::consts::TAU),
            eb_world_x_mm: ewx,
            eb_world_y_mm: ewy,
            odor: frame.odor.map(|l| l.fraction()),
            punishment: frame.punishment.fraction(),
            reward: frame.reward.fraction(),
            battery: frame.battery.fraction(),
            detections: frame.detections.len() as u8,
            behavior: format!("{:?}", cmd.behavior),
            reason: format!("{:?}", cmd.reason),
            turn_deg: cmd.turn as f64 * 360.0 / 65536.0,
            forward_mm: cmd.forward_mm as i32,
            collided: exec.collided,
            mb_spikes: t.mb_spikes,
            mb_reaction: format!("{:?}", t.mb_reaction),
            weights: t.mb_weights.map(|row| row.map(q16)),
            fb_values: t
                .fb_values
                .iter()
                .map(|v| v.iter().map(|&(value, pv)| (value, q16(pv))).collect())
                .collect(),
            drives: t.drives.iter().map(|&d| q16(d)).collect(),
            selected: t.selected,
            bsn_spikes: t.bsn_spikes.to_vec(),
            digest: t.digest,
        });
        // At home: the rest homing gives there (the only rest for the EB's reason).
        let at_home = cmd.behavior == Behavior::Rest && cmd.reason == Reason::Eb;
        // Stranded: the battery is empty and the motors did not move the robot the brain
        // wanted to move. Nothing will change any more: the mission is over.
        let wants_to_move = cmd.forward_mm != 0 || cmd.turn != 0;
        if robot.world().battery_empty() && wants_to_move && exec.driven_mm == 0.0 {
            stranded_at = Some(step);
            break;
        }
        if at_home {
            at_home_steps += 1;
            // Home, and the report given: the mission is over.
            if at_home_steps >= 2 {
                break;
            }
        }
    }

    let world = robot.world();
    let reported_targets = brain
        .report()
        .iter()
        .map(|r| {
            let (x, y) = world.odometry_to_world(r.x_mm as f64, r.y_mm as f64);
            let name = cfg
                .targets
                .templates
                .get(r.template as usize)
                .and_then(|f| {
                    s.objects
                        .iter()
                        .find(|o| o.shape.map(|sh| sh.features()) == Some(*f))
                })
                .map_or_else(|| format!("target {}", r.template), |o| o.name.clone());
            (name, x, y)
        })
        .collect();
    let watched_pvs = s
        .figures
        .watch_pv
        .iter()
        .filter_map(|w| Scenario::feature_index(&w.feature).map(|k| (w.label.clone(), k, w.value)))
        .collect();
    let home_radius = cfg.motion.home_radius_mm as f64;
    let recording = Recording {
        arena: sketch(s, world, home_radius, cfg.pb.range_mm as f64),
        steps,
        neurons: rec.samples,
        reported_targets,
        watched_pvs,
    };
    let (mut outcomes, mut metrics) =
        crate::outcomes::judge(s, &recording, &brain, world, home_radius);
    if let Some(l) = link {
        let remote = l.report()?;
        outcomes.insert(
            "firmware_bit_identical".into(),
            mismatches == 0 && remote.as_slice() == brain.report(),
        );
        metrics.insert("firmware_digest_mismatches".into(), mismatches as f64);
        let st = l.stats();
        // Fail-safe stops the core sent during the episode (0 when the host kept pace).
        metrics.insert("firmware_stops".into(), st.stops as f64);
        metrics.insert("link_retries".into(), st.retries as f64);
        metrics.insert(
            "link_frames_dropped".into(),
            (u64::from(st.decoded.errors()) + st.rejected_by_core + st.stale) as f64,
        );
    }
    metrics.extend(robot.metrics());
    if let Some(step) = stranded_at {
        // The robot step at which the empty battery left the robot standing.
        metrics.insert("stranded_at_step".into(), f64::from(step));
    }
    let summary = Summary {
        scenario: s.experiment.name().into(),
        seed: opts.seed,
        arith: opts.arith.name().into(),
        robot_steps: recording.steps.len() as u32,
        outcomes,
        metrics,
    };
    Ok(Episode { recording, summary })
}

/// Whether a probe says the MB escapes on that odor alone.
pub fn escapes_on<S: Scalar>(mb: &MushroomBody<S>, odor: usize) -> bool {
    mb_probe(mb, odor).reaction == Reaction::Escape
}

/// The plastic weights as f64: [odor][escape, approach].
pub fn weights<S: Scalar>(mb: &MushroomBody<S>) -> [[f64; 2]; 2] {
    [0, 1].map(|o| {
        [
            mb.weight(o, ESCAPE).to_f64(),
            mb.weight(o, APPROACH).to_f64(),
        ]
    })
}
