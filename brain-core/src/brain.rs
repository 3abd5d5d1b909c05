//! The whole brain of the paper's Fig. 1: one robot step in, one motor command out.
//!
//! [`Brain::step`] runs, in this order:
//! 1. the ellipsoid body integrates the odometry increment (§11);
//! 2. the behavior evaluation judges the previous robot step's behavior and biases its WTA
//!    neuron (§7); the drives are read (§8);
//! 3. the mushroom bodies run 100 network steps on the odor, punishment and reward levels
//!    (§5); the Behavior Selection Network runs 100 network steps on the drives (§6);
//! 4. the protocerebral bridge classifies what the camera sees (§9), the fan-shaped body
//!    learns from it (§10), a target seen close up is recognised and stored by the ellipsoid
//!    body;
//! 5. the behavior is chosen by priority (§12) and parameterised into a [`MotorCommand`];
//!    an FB escape runs away from all dangerous objects in view at once;
//! 6. the [`Telemetry`] summarises the step, with a digest of the complete brain state.

use heapless::Vec;

use crate::behavior::{
    BehaviorKind, MotionConfig, SonarView, clip_to_clearance, drive_direction, limit_to_clearance,
};
use crate::bsn::{Bsn, BsnConfig, BsnDerived};
use crate::digest::Digest;
use crate::eb::{EB_TARGETS, EllipsoidBody, TargetReport, widen};
use crate::eval::{BehaviorEvaluation, EvalConfig, Verdict};
use crate::fb::{FB_OBJECTS, FB_VALUES, FanShapedBody, FbConfig, FbDerived};
use crate::io::{
    Behavior, FEATURES, MAX_DETECTIONS, MotorCommand, ODORS, Reason, SensorFrame, VisualFeatures,
    contact,
};
use crate::mb::{APPROACH, ESCAPE, MbConfig, MbDerived, MbInput, MbOutput, MushroomBody, Reaction};
use crate::noise::NoiseSource;
use crate::objects;
use crate::observer::{Observer, Phase};
use crate::pb::{PbConfig, PbOutput, ProtocerebralBridge};
use crate::scalar::Scalar;

/// The most behaviors (and drives) a brain has; the telemetry is sized for it.
pub const MAX_BEHAVIORS: usize = 4;

/// Where a drive's level comes from (MODEL.md §8).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum DriveSource {
    /// A constant level in [0, 1] (curiosity [R: 0.8]; the hypothetical drives of the BSN
    /// test).
    Constant(f64),
    /// Sleep: `1 − battery`, from the virtual battery sensor \[P\].
    Sleep,
}

/// The targets the robot knows a priori (the rescue run's blue T and blue inverted T).
#[derive(Clone, Debug, PartialEq)]
pub struct TargetConfig {
    /// Feature templates; a sighting within the fan-shaped body's tolerances matches.
    pub templates: Vec<VisualFeatures, EB_TARGETS>,
}

/// Everything a brain is made of. See the presets.
#[derive(Clone, Debug, PartialEq)]
pub struct BrainConfig<const N: usize> {
    /// Mushroom bodies.
    pub mb: MbConfig,
    /// Behavior Selection Network (drive `i` → behavior `i` of `behaviors`).
    pub bsn: BsnConfig<N>,
    /// Behavior evaluation.
    pub eval: EvalConfig<N>,
    /// Protocerebral bridge.
    pub pb: PbConfig,
    /// Fan-shaped body.
    pub fb: FbConfig,
    /// Known targets.
    pub targets: TargetConfig,
    /// The drives.
    pub drives: [DriveSource; N],
    /// The behavior each BSN output stands for.
    pub behaviors: [BehaviorKind; N],
    /// Motion parameters of the behaviors.
    pub motion: MotionConfig,
}

impl BrainConfig<2> {
    /// The rescue robot of §V: two drives (curiosity, sleep) for two behaviors (exploration,
    /// homing), visual range 2.5 m, the blue T and blue inverted T as targets.
    pub const fn rescue() -> Self {
        Self::explorer_with(
            PbConfig {
                range_mm: 2500,
                ..PbConfig::DEFAULT
            },
            TargetConfig {
                templates: Vec::from_array([objects::BLUE_T, objects::BLUE_INVERTED_T]),
            },
        )
    }

    /// The olfactory test of §IV.A (Table I): exploration and the mushroom bodies
    /// ([`explorer`](Self::explorer)).
    pub const fn olfactory() -> Self {
        Self::explorer()
    }

    /// The visual tests of §IV.B: visual range 4 m, the fan-shaped body learns
    /// ([`explorer`](Self::explorer)).
    pub const fn visual() -> Self {
        Self::explorer()
    }

    /// The ellipsoid-body tests of §IV.C: exploration, then homing on a low battery
    /// ([`explorer`](Self::explorer)).
    pub const fn ellipsoid() -> Self {
        Self::explorer()
    }

    /// Curiosity (constant 0.8) and sleep drive exploration and homing: the olfactory, visual
    /// and ellipsoid presets are this one configuration (a firmware keeps it once).
    pub const fn explorer() -> Self {
        Self::explorer_with(
            PbConfig::DEFAULT,
            TargetConfig {
                templates: Vec::new(),
            },
        )
    }

    /// [`explorer`](Self::explorer) with its own visual range and targets (built whole: a
    /// constant function cannot drop the fields it would replace).
    const fn explorer_with(pb: PbConfig, targets: TargetConfig) -> Self {
        BrainConfig {
            mb: MbConfig::DEFAULT,
            bsn: BsnConfig {
                // Without a margin the selection dithers between exploration and homing while
                // the battery drains through the crossover (docs/decisions/0004).
                switch_margin: 2,
                ..BsnConfig::diagonal()
            },
            eval: EvalConfig::DEFAULT,
            pb,
            fb: FbConfig::DEFAULT,
            targets,
            drives: [DriveSource::Constant(0.8), DriveSource::Sleep],
            behaviors: [BehaviorKind::Explore, BehaviorKind::Homing],
            motion: MotionConfig::DEFAULT,
        }
    }
}

impl BrainConfig<4> {
    /// The BSN test of §IV.D: four hypothetical constant drives (1.0, 0.8, 0.8, 0.8) with the
    /// paper's W and Y; behavior 1 explores, 2 homes, 3 and 4 rest.
    pub const fn bsn_test() -> Self {
        BrainConfig {
            mb: MbConfig::DEFAULT,
            bsn: BsnConfig::paper(),
            eval: EvalConfig::DEFAULT,
            pb: PbConfig::DEFAULT,
            fb: FbConfig::DEFAULT,
            targets: TargetConfig {
                templates: Vec::new(),
            },
            drives: [
                DriveSource::Constant(1.0),
                DriveSource::Constant(0.8),
                DriveSource::Constant(0.8),
                DriveSource::Constant(0.8),
            ],
            behaviors: [
                BehaviorKind::Explore,
                BehaviorKind::Homing,
                BehaviorKind::Rest,
                BehaviorKind::Rest,
            ],
            motion: MotionConfig::DEFAULT,
        }
    }
}

/// A per-robot-step summary; integers only (levels and weights as `q · 2⁻¹⁶`).
#[derive(Clone, Debug, Default, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Telemetry {
    /// The frame's sequence number.
    pub seq: u32,
    /// Robot steps since the brain started (this one included).
    pub robot_step: u32,
    /// MB spikes: Odor1, Odor2, punishment, reward, escape, approach.
    pub mb_spikes: [u16; 6],
    /// The MB's proposal.
    pub mb_reaction: Reaction,
    /// Plastic weights `[odor][escape, approach]`, Q16.
    pub mb_weights: [[i32; 2]; ODORS],
    /// WTA spikes per behavior.
    pub bsn_spikes: Vec<u16, MAX_BEHAVIORS>,
    /// The BSN's selected behavior.
    pub selected: Option<u8>,
    /// Drive levels, Q16.
    pub drives: Vec<i32, MAX_BEHAVIORS>,
    /// Every remembered feature value with its punishment value (Q16), per feature.
    pub fb_values: [Vec<(i32, i32), FB_VALUES>; FEATURES],
    /// Largest PV of the nearest object's features, Q16 (0 when nothing is in view).
    pub fb_danger: i32,
    /// EB distance from home, mm.
    pub eb_r_mm: i32,
    /// EB angular position, 32-bit binary angle.
    pub eb_nu: u32,
    /// Targets in long-term memory.
    pub targets: Vec<TargetReport, EB_TARGETS>,
    /// Digest of the complete brain state after this step.
    pub digest: u64,
}

/// The result of one robot step.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct StepOutput {
    /// What the robot does now.
    pub command: MotorCommand,
    /// What the brain did.
    pub telemetry: Telemetry,
}

/// The insect brain with `N` drives and behaviors.
#[derive(Clone, Debug, PartialEq)]
pub struct Brain<S: Scalar, const N: usize> {
    mb: MushroomBody<S>,
    bsn: Bsn<S, N>,
    eval: BehaviorEvaluation<S, N>,
    pb: ProtocerebralBridge,
    fb: FanShapedBody<S>,
    eb: EllipsoidBody<S>,
    templates: Vec<VisualFeatures, EB_TARGETS>,
    /// `Some(level)` for a constant drive, `None` for sleep.
    drive_levels: [Option<S>; N],
    behaviors: [BehaviorKind; N],
    motion: MotionConfig,
    rng: NoiseSource,

    robot_step: u32,
    run_len_mm: u16,
    run_left_mm: u16,
    escape_left: u8,
    /// Robot steps of homing left on a detour round a danger, and to which side.
    detour_left: u8,
    detour_left_side: bool,
    /// The strongest odor level of the last robot step.
    last_odor: u16,
    /// Robot step of the last visit of each remembered object (0: never).
    visited: [u32; FB_OBJECTS],
    last_drives: [S; N],
    last_selected: Option<usize>,
}

/// Seed offset of the behaviors' random stream (the BSN noise uses the seed itself).
const BEHAVIOR_STREAM: u64 = 0x9e37_79b9_7f4a_7c15;

/// The values a [`BrainConfig`] derives (trace decays `exp(−1/τ)`, `1/τ`, `h / substeps`,
/// ...), computed once in `f64`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BrainDerived {
    /// The mushroom bodies'.
    pub mb: MbDerived,
    /// The behavior selection network's.
    pub bsn: BsnDerived,
    /// The fan-shaped body's.
    pub fb: FbDerived,
}

impl<const N: usize> BrainConfig<N> {
    /// The derived values.
    pub const fn derive(&self) -> BrainDerived {
        BrainDerived {
            mb: self.mb.derive(),
            bsn: self.bsn.derive(),
            fb: self.fb.derive(),
        }
    }
}

/// A configuration together with the values it derives, computed by a constant function: a
/// `static PreparedConfig` is evaluated at compile time, so [`Brain::from_prepared`] builds
/// a brain from it with the arithmetic's conversions alone. In fixed point those are integer
/// operations on the bits of each `f64`: a firmware without a floating-point unit then links
/// no floating-point code at all. [`Brain::new`] derives the values itself, the same ones.
#[derive(Clone, Debug, PartialEq)]
pub struct PreparedConfig<const N: usize> {
    config: BrainConfig<N>,
    derived: BrainDerived,
}

impl<const N: usize> PreparedConfig<N> {
    /// Derives the values of `config`.
    pub const fn new(config: BrainConfig<N>) -> Self {
        let derived = config.derive();
        PreparedConfig { config, derived }
    }

    /// The configuration.
    pub fn config(&self) -> &BrainConfig<N> {
        &self.config
    }

    /// The values it derives.
    pub fn derived(&self) -> &BrainDerived {
        &self.derived
    }
}

impl<S: Scalar, const N: usize> Brain<S, N> {
    /// A brain at home, before its first robot step; all randomness comes from `seed`.
    pub fn new(cfg: &BrainConfig<N>, seed: u64) -> Self {
        Self::with(cfg, &cfg.derive(), seed)
    }

    /// [`new`](Self::new) from a configuration whose derived values are computed already
    /// (at compile time, for a `static`).
    pub fn from_prepared(prepared: &PreparedConfig<N>, seed: u64) -> Self {
        Self::with(&prepared.config, &prepared.derived, seed)
    }

    fn with(cfg: &BrainConfig<N>, derived: &BrainDerived, seed: u64) -> Self {
        let drive_levels = cfg.drives.map(|d| match d {
            DriveSource::Constant(x) => Some(S::from_f64(x).clamp_to(S::ZERO, S::ONE)),
            DriveSource::Sleep => None,
        });
        Brain {
            mb: MushroomBody::with(&cfg.mb, &derived.mb),
            bsn: Bsn::with(&cfg.bsn, &derived.bsn, seed),
            eval: BehaviorEvaluation::new(&cfg.eval),
            pb: ProtocerebralBridge::new(&cfg.pb),
            fb: FanShapedBody::with(&cfg.fb, &derived.fb),
            eb: EllipsoidBody::new(),
            templates: cfg.targets.templates.clone(),
            drive_levels,
            behaviors: cfg.behaviors,
            motion: cfg.motion,
            rng: NoiseSource::new(seed ^ BEHAVIOR_STREAM),
            robot_step: 0,
            run_len_mm: 0,
            run_left_mm: 0,
            escape_left: 0,
            detour_left: 0,
            detour_left_side: false,
            last_odor: 0,
            visited: [0; FB_OBJECTS],
            last_drives: [S::ZERO; N],
            last_selected: None,
        }
    }

    /// One robot step.
    pub fn step(&mut self, frame: &SensorFrame) -> StepOutput {
        self.step_observed(frame, &mut ())
    }

    /// One robot step; `observer` sees every network step of the MB and the BSN, and the
    /// start of each part of the step ([`Phase`]).
    pub fn step_observed(
        &mut self,
        frame: &SensorFrame,
        observer: &mut impl Observer<S>,
    ) -> StepOutput {
        self.robot_step = self.robot_step.wrapping_add(1);

        // 1. Path integration.
        observer.phase(Phase::Eb);
        let r_before = self.eb.r();
        self.eb.update(&frame.odometry);

        // 2. Drives and the evaluation of the last robot step's behavior.
        observer.phase(Phase::Evaluation);
        let drives = self.drives(frame);
        let verdict = match self.last_selected.and_then(|j| self.behaviors.get(j)) {
            Some(BehaviorKind::Homing) => {
                let r = self.eb.r();
                if r < r_before {
                    Verdict::Success
                } else if r > r_before {
                    Verdict::Failure
                } else {
                    Verdict::Neutral
                }
            }
            _ => self
                .eval
                .drive_verdict(self.last_selected, &self.last_drives, &drives),
        };
        self.bsn
            .set_bias(self.eval.bias(self.last_selected, verdict));

        // 3. The two spiking networks.
        observer.phase(Phase::Mb);
        let mb_out = self.mb.robot_step(
            &MbInput {
                odor: frame.odor.map(|l| l.to_scalar()),
                punishment: frame.punishment.to_scalar(),
                reward: frame.reward.to_scalar(),
            },
            observer,
        );
        observer.phase(Phase::Bsn);
        let bsn_out = self.bsn.robot_step(&drives, observer);

        // 4. Vision: the bridge, then the fan-shaped body on what is in range.
        observer.phase(Phase::Fb);
        let pb = self.pb.sense(frame);
        let mut in_view: Vec<VisualFeatures, MAX_DETECTIONS> = Vec::new();
        let mut nearest_in_view = None;
        for (i, d) in frame.detections.iter().enumerate() {
            if self.pb.in_range(d) {
                if pb.nearest.is_some_and(|n| n.index == i) {
                    nearest_in_view = Some(in_view.len());
                }
                // Both lists hold MAX_DETECTIONS: cannot fail.
                let _ = in_view.push(d.features);
            }
        }
        self.fb
            .observe(&in_view, nearest_in_view, frame.punishment.0);

        // 5. Behavior.
        observer.phase(Phase::Behavior);
        let command = self.decide(frame, &pb, &mb_out, bsn_out.winner);
        self.last_odor = frame.odor.iter().map(|l| l.0).max().unwrap_or(0);
        self.last_drives = drives;
        self.last_selected = bsn_out.winner;

        // 6. Telemetry.
        observer.phase(Phase::Telemetry);
        let telemetry = self.telemetry(frame, &mb_out, &bsn_out.wta_spikes, &drives, &pb);
        observer.phase(Phase::Done);
        StepOutput { command, telemetry }
    }

    fn drives(&self, frame: &SensorFrame) -> [S; N] {
        let sleep = S::ONE - frame.battery.to_scalar::<S>();
        self.drive_levels.map(|d| d.unwrap_or(sleep))
    }

    /// A uniform random binary angle in `[−max, max]`.
    fn random_turn(&mut self, max: u16) -> i16 {
        let span = 2 * max as u64 + 1;
        let pick = (self.rng.next_u32() as u64 * span) >> 32;
        (pick as i64 - max as i64) as i16
    }

    fn command(&self, turn: i16, forward: i32, fast: bool, b: Behavior, r: Reason) -> MotorCommand {
        let step = self.motion.step_max_mm as i32;
        MotorCommand {
            turn,
            forward_mm: forward.clamp(-step, step) as i16,
            speed_mm_s: if fast {
                self.motion.escape_speed_mm_s
            } else {
                self.motion.speed_mm_s
            },
            behavior: b,
            reason: r,
        }
    }

    /// Whether the FB's learned danger applies to an object: not to a known target, whose
    /// interest the robot knows a priori (its features may share values with a dangerous
    /// object's: an upright target T and a punishing upright green T share five of six).
    fn feared(&self, f: &VisualFeatures) -> bool {
        self.fb.is_dangerous(f) && self.template_of(f).is_none()
    }

    /// The direction (robot frame) away from every dangerous object in view, or `None` when
    /// none is: opposite the sum of the unit vectors towards them, each weighted by the inverse
    /// of its distance, so that a robot between two dangers does not run from one into the
    /// other.
    fn away_from_dangers(&self, frame: &SensorFrame) -> Option<i16> {
        let (mut x, mut y, mut any) = (0i64, 0i64, false);
        for d in frame
            .detections
            .iter()
            .filter(|d| self.pb.in_range(d) && self.feared(&d.features))
        {
            let (sin, cos) = crate::trig::sin_cos_q30(((d.bearing as i32) as u32) << 16);
            let w = (1i64 << 20) / (d.distance_mm as i64).max(1);
            x += cos as i64 * w;
            y += sin as i64 * w;
            any = true;
        }
        if !any {
            return None;
        }
        let (towards, _) = crate::trig::atan2_hypot(x >> 20, y >> 20);
        Some(((towards.wrapping_add(1 << 15) >> 16) as u16 as i16).wrapping_add(i16::MIN))
    }

    fn decide(
        &mut self,
        frame: &SensorFrame,
        pb: &PbOutput,
        mb: &MbOutput,
        winner: Option<usize>,
    ) -> MotorCommand {
        let sonar = SonarView::new(&frame.sonar_mm);
        let m = self.motion;

        // Obstacle contact first: back straight off (a turn could swing the body into what
        // it touches); the next robot step's sonar avoidance turns it away.
        if frame.contact != 0 {
            let back = if frame.contact & contact::BUMP_REAR != 0 {
                m.back_off_mm as i32
            } else {
                -(m.back_off_mm as i32)
            };
            self.run_left_mm = 0;
            let mut cmd = self.command(0, back, false, Behavior::AvoidObstacle, Reason::Contact);
            clip_to_clearance(
                &mut cmd,
                &sonar,
                m.corridor_half_width_mm,
                m.clearance_mm / 4,
            );
            return cmd;
        }

        // An encounter resets the growth of the exploration runs.
        let sensed = frame.odor.iter().any(|l| l.0 > 0) || frame.punishment.0 > 0;
        if pb.detected > 0 || sensed {
            self.run_len_mm = 0;
        }

        let desired = self.desired(frame, mb, winner);

        // Obstacle avoidance overrides the heading when the way is blocked.
        let mut cmd = desired;
        // The free distance ahead, while the command still drives that way.
        let mut free_ahead = None;
        if cmd.forward_mm > 0 {
            let free = sonar.free_distance(drive_direction(&cmd), m.corridor_half_width_mm);
            free_ahead = Some(free);
            if free < m.avoid_mm {
                let turn = if sonar.left_is_freer() {
                    m.avoid_turn as i16
                } else {
                    -(m.avoid_turn as i16)
                };
                // An obstacle on the way home: the next homing steps go round it, on the
                // side the robot turns to.
                if desired.behavior == Behavior::Homing {
                    self.detour_left = m.detour_steps;
                    self.detour_left_side = turn > 0;
                }
                cmd = self.command(
                    turn,
                    cmd.forward_mm as i32,
                    false,
                    Behavior::AvoidObstacle,
                    Reason::Sonar,
                );
                self.run_left_mm = 0;
                free_ahead = None;
            }
        }
        match free_ahead {
            Some(free) => limit_to_clearance(&mut cmd, free, m.clearance_mm),
            None => clip_to_clearance(&mut cmd, &sonar, m.corridor_half_width_mm, m.clearance_mm),
        }
        cmd
    }

    /// The command before obstacle avoidance: startup, escape, or the selected behavior.
    fn desired(
        &mut self,
        frame: &SensorFrame,
        mb: &MbOutput,
        winner: Option<usize>,
    ) -> MotorCommand {
        let m = self.motion;
        let step = m.step_max_mm as i32;

        // The initial escape reaction: a random heading, then straight runs.
        if self.robot_step <= m.initial_escape_steps as u32 {
            let turn = if self.robot_step == 1 {
                self.random_turn(i16::MAX as u16)
            } else {
                0
            };
            return self.command(turn, step, true, Behavior::InitialEscape, Reason::Startup);
        }

        // Escape: the FB knows where the danger is; the MB only that there is one.
        let visual = self.away_from_dangers(frame);
        let odor = mb.reaction == Reaction::Escape;
        if visual.is_some() || odor {
            let was_escaping = self.escape_left > 0;
            self.escape_left = m.escape_steps;
            // A danger met on the way home: go round it for a few robot steps.
            let homing = winner.and_then(|j| self.behaviors.get(j)) == Some(&BehaviorKind::Homing);
            if homing && self.detour_left == 0 {
                self.detour_left = m.detour_steps;
                self.detour_left_side = SonarView::new(&frame.sonar_mm).left_is_freer();
            }
            self.run_left_mm = 0;
            return match visual {
                Some(away) => self.command(away, step, true, Behavior::Escape, Reason::Fb),
                None => {
                    // The odor gives no direction, its change does: while it fades the robot
                    // is already running away; when it grows, it turns round.
                    let odor = frame.odor.iter().map(|l| l.0).max().unwrap_or(0);
                    let turn = if was_escaping || odor < self.last_odor {
                        0
                    } else {
                        i16::MIN.wrapping_add(self.random_turn(8192))
                    };
                    self.command(turn, step, true, Behavior::Escape, Reason::Mb)
                }
            };
        }
        if self.escape_left > 0 {
            self.escape_left -= 1;
            return self.command(0, step, true, Behavior::Escape, Reason::Mb);
        }

        let kind = winner
            .and_then(|j| self.behaviors.get(j).copied())
            .unwrap_or(BehaviorKind::Explore);
        match kind {
            BehaviorKind::Rest => self.command(0, 0, false, Behavior::Rest, Reason::Bsn),
            BehaviorKind::Homing => self.homing(frame),
            BehaviorKind::Explore => {
                if let Some(cmd) = self.approach(frame) {
                    return cmd;
                }
                if mb.reaction == Reaction::Approach {
                    // A rewarded odor and nothing in sight to approach: exploration goes on
                    // without its turn, the way the odor was met.
                    return self.command(0, step, false, Behavior::Explore, Reason::Mb);
                }
                self.explore()
            }
        }
    }

    fn homing(&mut self, frame: &SensorFrame) -> MotorCommand {
        let r_mm = self.eb.r_mm();
        if r_mm <= self.motion.home_radius_mm as i32 {
            return self.command(0, 0, false, Behavior::Rest, Reason::Eb);
        }
        let heading = widen(frame.odometry.heading);
        let mut target = self.eb.home_direction();
        if self.detour_left > 0 {
            self.detour_left -= 1;
            let side = widen(self.motion.detour_angle);
            target = if self.detour_left_side {
                target.wrapping_add(side)
            } else {
                target.wrapping_sub(side)
            };
        }
        let turn = target.wrapping_sub(heading);
        // 32-bit binary angle → 16-bit, rounded.
        let turn = (turn.wrapping_add(1 << 15) >> 16) as u16 as i16;
        self.command(turn, r_mm, false, Behavior::Homing, Reason::Bsn)
    }

    /// Approach the nearest attractive object that is neither dangerous nor visited lately.
    fn approach(&mut self, frame: &SensorFrame) -> Option<MotorCommand> {
        let m = self.motion;
        // A reference into the frame, not a copy: copying the `Option<Detection>` made the
        // firmware link a 1.6 KiB `memmove` for it (docs/decisions/0006-firmware-size.md).
        let candidate = frame
            .detections
            .iter()
            .filter(|d| self.pb.in_range(d) && self.pb.in_front(d.bearing))
            .filter(|d| !self.feared(&d.features))
            .filter(|d| !self.recently_visited(&d.features))
            .filter(|d| !self.is_stored_target(&d.features))
            .min_by_key(|d| d.distance_mm)?;
        let gap = candidate.distance_mm as i32 - m.approach_stop_mm as i32;
        if gap <= 0 {
            // Reached: remember the visit, recognise a target, go on exploring.
            if let Some(i) = self.fb.object_index(&candidate.features) {
                self.visited[i] = self.robot_step;
            }
            if let Some(t) = self.template_of(&candidate.features) {
                let heading = widen(frame.odometry.heading);
                let bearing = (candidate.bearing as i32 as u32) << 16;
                self.eb
                    .store_target(t, heading, candidate.distance_mm, bearing);
            }
            self.run_left_mm = 0;
            return None;
        }
        Some(self.command(
            candidate.bearing,
            gap,
            false,
            Behavior::Approach,
            Reason::Pb,
        ))
    }

    fn recently_visited(&self, f: &VisualFeatures) -> bool {
        self.fb.object_index(f).is_some_and(|i| {
            let v = self.visited[i];
            v != 0 && self.robot_step.wrapping_sub(v) < self.motion.revisit_after as u32
        })
    }

    fn template_of(&self, f: &VisualFeatures) -> Option<u8> {
        let a = f.to_array();
        self.templates
            .iter()
            .position(|t| self.fb.config().same_object(&t.to_array(), &a))
            .map(|i| i as u8)
    }

    fn is_stored_target(&self, f: &VisualFeatures) -> bool {
        self.template_of(f)
            .is_some_and(|t| self.eb.targets().iter().any(|r| r.template == t))
    }

    /// Rover exploration with increasing mean free path.
    fn explore(&mut self) -> MotorCommand {
        let e = self.motion.explore;
        let mut turn = 0;
        if self.run_left_mm == 0 {
            turn = self.random_turn(e.turn_max);
            self.run_len_mm = if self.run_len_mm == 0 {
                e.first_run_mm
            } else {
                self.run_len_mm
                    .saturating_add(e.run_increment_mm)
                    .min(e.run_max_mm)
            };
            self.run_left_mm = self.run_len_mm;
        }
        let forward = self.run_left_mm.min(self.motion.step_max_mm);
        self.run_left_mm -= forward;
        self.command(turn, forward as i32, false, Behavior::Explore, Reason::Bsn)
    }

    fn telemetry(
        &self,
        frame: &SensorFrame,
        mb: &MbOutput,
        wta: &[u16; N],
        drives: &[S; N],
        pb: &PbOutput,
    ) -> Telemetry {
        let mut t = Telemetry {
            seq: frame.seq,
            robot_step: self.robot_step,
            mb_spikes: [
                mb.odor_spikes[0],
                mb.odor_spikes[1],
                mb.punishment_spikes,
                mb.reward_spikes,
                mb.escape_spikes,
                mb.approach_spikes,
            ],
            mb_reaction: mb.reaction,
            selected: self.bsn.winner().map(|w| w as u8),
            eb_r_mm: self.eb.r_mm(),
            eb_nu: self.eb.nu(),
            digest: self.digest(),
            ..Telemetry::default()
        };
        for (o, row) in t.mb_weights.iter_mut().enumerate() {
            *row = [
                self.mb.weight(o, ESCAPE).to_q16(),
                self.mb.weight(o, APPROACH).to_q16(),
            ];
        }
        for j in 0..N.min(MAX_BEHAVIORS) {
            let _ = t.bsn_spikes.push(wta[j]);
            let _ = t.drives.push(drives[j].to_q16());
        }
        for (k, list) in t.fb_values.iter_mut().enumerate() {
            for v in self.fb.values(k) {
                let _ = list.push((v.value, v.pv.to_q16()));
            }
        }
        t.fb_danger = pb
            .nearest
            .and_then(|n| frame.detections.get(n.index))
            .map_or(0, |d| self.fb.danger(&d.features).to_q16());
        for r in self.eb.targets() {
            let _ = t.targets.push(*r);
        }
        t
    }

    /// The digest of the complete brain state.
    pub fn digest(&self) -> u64 {
        let mut d = Digest::new();
        let mut scalars = Digest::new();
        self.mb.for_each_state(|x| scalars.word(x.to_bits_u64()));
        self.bsn
            .for_each_state(|x| scalars.word(x.to_bits_u64()), |w| d.word(w));
        self.fb
            .for_each_state(|x| scalars.word(x.to_bits_u64()), |w| d.word(w));
        self.eb
            .for_each_state(|x| scalars.word(x.to_bits_u64()), |w| d.word(w));
        self.rng.for_each_state(|w| d.word(w));
        for x in self.last_drives {
            scalars.word(x.to_bits_u64());
        }
        d.word(scalars.value());
        for w in [
            self.robot_step as u64,
            self.run_len_mm as u64,
            self.run_left_mm as u64,
            self.escape_left as u64,
            self.detour_left as u64,
            self.detour_left_side as u64,
            self.last_odor as u64,
            self.last_selected.map_or(u64::MAX, |s| s as u64),
        ] {
            d.word(w);
        }
        for v in self.visited {
            d.word(v as u64);
        }
        d.value()
    }

    /// The mushroom bodies.
    pub fn mb(&self) -> &MushroomBody<S> {
        &self.mb
    }

    /// The Behavior Selection Network.
    pub fn bsn(&self) -> &Bsn<S, N> {
        &self.bsn
    }

    /// The fan-shaped body.
    pub fn fb(&self) -> &FanShapedBody<S> {
        &self.fb
    }

    /// The ellipsoid body.
    pub fn eb(&self) -> &EllipsoidBody<S> {
        &self.eb
    }

    /// The targets in long-term memory, as x, y from home (the end-of-mission report).
    pub fn report(&self) -> &[TargetReport] {
        self.eb.targets()
    }

    /// Robot steps run so far.
    pub fn robot_steps(&self) -> u32 {
        self.robot_step
    }
}
