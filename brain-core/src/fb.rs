//! Fan-shaped body: visual feature learning (MODEL.md §10, the paper's §IV.B).
//!
//! Six features per object (hue, orientation, size, centre-of-gravity height, wideness,
//! height). The body remembers, per feature, the *values* it has met (tolerance matching), and
//! each remembered value carries a **punishment value** PV:
//!
//! - a punishment while an object is the nearest one in view adds `increment` (1) to the PV of
//!   each of its features — **once per punishment event** \[R\], an event being a run of
//!   consecutive punished robot steps;
//! - an object in view while the robot is not punished lowers the PV of each of its features
//!   by `decrement` (0.25) \[R\], not below 0 — once per value per robot step; a PV on the
//!   plateau (above 2) is lowered by `plateau_decrement` (0.05) \[R\] only, so that the
//!   hysteresis is the long memory the paper describes ("the robot will remember this bad
//!   feature association for a long time, even if the learning is not reinforced"): 100
//!   sightings instead of 20 before a dangerous feature is forgotten;
//! - features of objects not in view keep their PV \[P\];
//! - a PV that exceeds 2 is raised to 7 \[P\] (hysteresis: a long memory);
//! - the robot escapes an object whose largest feature PV exceeds θ = 2 \[R\].
//!
//! Why per event (docs/decisions/0004): a feature shared by every object (the paper's
//! wideness) is raised by every punishment and lowered by every safe sighting. Counting each
//! punished robot step would lift it by 2–3 per encounter, past 2 and onto the plateau of 7
//! after one burst, and the robot would then flee everything; counted once per event, the
//! safe sightings of the other objects keep it low, as in the paper's Fig. 8.
//!
//! **Credit by punished share** [R, default]: the increment of a feature value is scaled by the
//! share of the remembered objects with that value that have punished. A value every object
//! has (the wideness) gains in proportion to how few of them punish; a value only the
//! punishing objects have (the green hue) gains the full increment; before other objects have
//! been met the share is 1 and the credit is the paper's plain +1. This is the "error-driven"
//! choice MODEL.md §10 offers for the wideness pitfall; `FbCredit::Uniform` is the plain rule.
//!
//! The body also keeps the feature vectors of the objects met (bounded), so that the rest of
//! the brain can tell objects apart (visits, targets).

use crate::io::{FEATURES, VisualFeatures};
use crate::scalar::{Coef, Scalar};

/// Remembered values per feature.
pub const FB_VALUES: usize = 8;
/// Remembered objects.
pub const FB_OBJECTS: usize = 8;

/// How one feature is compared.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(deny_unknown_fields)
)]
pub struct FeatureSpec {
    /// Two values within this distance are the same value \[R\].
    pub tolerance: u16,
    /// The period of a circular feature (360 for hue), 0 for a linear one.
    pub period: u16,
}

/// How a punishment event's increment is shared among the punished object's features.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(deny_unknown_fields, rename_all = "snake_case")
)]
pub enum FbCredit {
    /// Every feature gets the full increment.
    Uniform,
    /// Each feature value gets the increment times the share of the remembered objects with
    /// that value that have punished (default).
    PunishedShare,
}

/// Fan-shaped-body parameters.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(deny_unknown_fields)
)]
pub struct FbConfig {
    /// Matching of each feature, in [`VisualFeatures::to_array`] order [R: hue ±20°,
    /// orientation ±15°, size ±25 cm², centre of gravity ±60 mm, wideness ±60 mm, height
    /// ±60 mm].
    pub features: [FeatureSpec; FEATURES],
    /// PV added to each feature of the nearest object per punishment event [R: 1].
    pub increment: f64,
    /// PV removed from each feature of an object in view per unpunished robot step [R: 0.25].
    pub decrement: f64,
    /// The same for a PV on the plateau (above `jump_above`) [R: 0.05].
    pub plateau_decrement: f64,
    /// A PV above this jumps to `jump_to` [P: 2].
    pub jump_above: f64,
    /// The plateau of the hysteresis [P: 7].
    pub jump_to: f64,
    /// Escape an object whose largest PV exceeds this [R: 2].
    pub escape_threshold: f64,
    /// Fraction of every PV lost per robot step [P: "could be introduced"; default 0, off].
    pub decay: f64,
    /// Punishment level (ten-thousandths) from which a robot step counts as punished [R: 0.05].
    pub punished_from: u16,
    /// How the increment is shared among the features [R: by punished share].
    pub credit: FbCredit,
}

impl FbConfig {
    /// The defaults: the values in the fields' documentation.
    pub const DEFAULT: FbConfig = {
        const fn spec(tolerance: u16, period: u16) -> FeatureSpec {
            FeatureSpec { tolerance, period }
        }
        FbConfig {
            features: [
                spec(20, 360),
                spec(15, 180),
                spec(25, 0),
                spec(60, 0),
                spec(60, 0),
                spec(60, 0),
            ],
            increment: 1.0,
            decrement: 0.25,
            plateau_decrement: 0.05,
            jump_above: 2.0,
            jump_to: 7.0,
            escape_threshold: 2.0,
            decay: 0.0,
            punished_from: 500,
            credit: FbCredit::PunishedShare,
        }
    };
}

impl Default for FbConfig {
    fn default() -> Self {
        Self::DEFAULT
    }
}

impl FbConfig {
    /// Whether two feature vectors are the same object: every feature within tolerance.
    pub fn same_object(&self, a: &[i32; FEATURES], b: &[i32; FEATURES]) -> bool {
        (0..FEATURES)
            .all(|k| self.feature_distance(k, a[k], b[k]) <= self.features[k].tolerance as i32)
    }

    /// Distance between two values of feature `k` (circular features wrap).
    pub fn feature_distance(&self, k: usize, a: i32, b: i32) -> i32 {
        let d = (a - b).abs();
        match self.features.get(k).map_or(0, |f| f.period as i32) {
            0 => d,
            p => {
                let d = d % p;
                d.min(p - d)
            }
        }
    }
}

/// A remembered feature value and its punishment value.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ValueMemory<S> {
    /// The feature value.
    pub value: i32,
    /// Its punishment value.
    pub pv: S,
}

/// What one robot step did to the memory.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct FbUpdate {
    /// A punishment event began this step (and was credited to the nearest object).
    pub punishment_event: bool,
    /// Objects stored for the first time this step.
    pub new_objects: u8,
}

/// The fan-shaped body.
#[derive(Clone, Debug, PartialEq)]
pub struct FanShapedBody<S: Scalar> {
    cfg: FbConfig,
    increment: S,
    decrement: S,
    plateau_decrement: S,
    jump_above: S,
    jump_to: S,
    escape_threshold: S,
    keep: Coef<S>,
    /// Whether the punishment values decay (`decay ≠ 0`).
    decays: bool,
    values: [[Option<ValueMemory<S>>; FB_VALUES]; FEATURES],
    objects: [Option<[i32; FEATURES]>; FB_OBJECTS],
    /// Which remembered objects have punished.
    punishers: [bool; FB_OBJECTS],
    /// `1/n` for n = 0..=FB_OBJECTS (0 for n = 0).
    reciprocal: [Coef<S>; FB_OBJECTS + 1],
    punished_before: bool,
}

/// `1/n` for n = 0..=FB_OBJECTS (0 for n = 0), the shares of a punishment.
const RECIPROCALS: [f64; FB_OBJECTS + 1] = {
    let mut r = [0.0; FB_OBJECTS + 1];
    let mut n = 1;
    while n <= FB_OBJECTS {
        r[n] = 1.0 / n as f64;
        n += 1;
    }
    r
};

/// The values an [`FbConfig`] derives, computed once in `f64`
/// (at compile time for a [`PreparedConfig`](crate::brain::PreparedConfig)).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FbDerived {
    /// `1 − decay`.
    pub keep: f64,
    /// `decay ≠ 0`.
    pub decays: bool,
}

impl FbConfig {
    /// The derived values.
    pub const fn derive(&self) -> FbDerived {
        FbDerived {
            keep: 1.0 - self.decay,
            decays: self.decay != 0.0,
        }
    }
}

impl<S: Scalar> FanShapedBody<S> {
    /// An empty memory.
    pub fn new(cfg: &FbConfig) -> Self {
        Self::with(cfg, &cfg.derive())
    }

    /// [`new`](Self::new) with `derived = cfg.derive()` computed beforehand.
    pub(crate) fn with(cfg: &FbConfig, derived: &FbDerived) -> Self {
        FanShapedBody {
            cfg: *cfg,
            increment: S::from_f64(cfg.increment),
            decrement: S::from_f64(cfg.decrement),
            plateau_decrement: S::from_f64(cfg.plateau_decrement),
            jump_above: S::from_f64(cfg.jump_above),
            jump_to: S::from_f64(cfg.jump_to),
            escape_threshold: S::from_f64(cfg.escape_threshold),
            keep: Coef::new(derived.keep),
            decays: derived.decays,
            values: [[None; FB_VALUES]; FEATURES],
            objects: [None; FB_OBJECTS],
            punishers: [false; FB_OBJECTS],
            reciprocal: RECIPROCALS.map(Coef::new),
            punished_before: false,
        }
    }

    /// The configuration.
    pub fn config(&self) -> &FbConfig {
        &self.cfg
    }

    /// The slot of feature `k` that matches `value`, the closest if several do.
    fn find(&self, k: usize, value: i32) -> Option<usize> {
        let tol = self.cfg.features[k].tolerance as i32;
        self.values[k]
            .iter()
            .enumerate()
            .filter_map(|(i, m)| m.map(|m| (i, self.cfg.feature_distance(k, m.value, value))))
            .filter(|&(_, d)| d <= tol)
            .min_by_key(|&(_, d)| d)
            .map(|(i, _)| i)
    }

    /// The slot of feature `k` for `value`, stored if new (a free slot, else the one with the
    /// lowest PV is forgotten).
    fn find_or_store(&mut self, k: usize, value: i32) -> usize {
        if let Some(i) = self.find(k, value) {
            return i;
        }
        let slot = self.values[k]
            .iter()
            .position(Option::is_none)
            .unwrap_or_else(|| {
                let mut lowest = 0;
                for (i, m) in self.values[k].iter().enumerate() {
                    if let (Some(m), Some(l)) = (m, self.values[k][lowest]) {
                        if m.pv < l.pv {
                            lowest = i;
                        }
                    }
                }
                lowest
            });
        self.values[k][slot] = Some(ValueMemory { value, pv: S::ZERO });
        slot
    }

    /// The index of a remembered object with these features.
    pub fn object_index(&self, f: &VisualFeatures) -> Option<usize> {
        let a = f.to_array();
        self.objects
            .iter()
            .position(|o| o.is_some_and(|o| self.cfg.same_object(&o, &a)))
    }

    /// Remembers an object (if there is room); returns its index and whether it is new.
    fn remember(&mut self, f: &VisualFeatures) -> (Option<usize>, bool) {
        if let Some(i) = self.object_index(f) {
            return (Some(i), false);
        }
        match self.objects.iter().position(Option::is_none) {
            Some(i) => {
                self.objects[i] = Some(f.to_array());
                (Some(i), true)
            }
            None => (None, false),
        }
    }

    /// One robot step: `in_view` are the objects the bridge detected, `nearest` the index of
    /// the nearest among them, `punishment` the punishment level (ten-thousandths).
    pub fn observe(
        &mut self,
        in_view: &[VisualFeatures],
        nearest: Option<usize>,
        punishment: u16,
    ) -> FbUpdate {
        let mut update = FbUpdate::default();
        let punished = punishment >= self.cfg.punished_from;
        let mut touched = [[false; FB_VALUES]; FEATURES];
        for (n, f) in in_view.iter().enumerate() {
            let (index, new) = self.remember(f);
            if new {
                update.new_objects += 1;
            }
            let blamed = punished && !self.punished_before && Some(n) == nearest;
            if blamed && let Some(i) = index {
                self.punishers[i] = true;
            }
            for (k, &value) in f.to_array().iter().enumerate() {
                let slot = self.find_or_store(k, value);
                if punished {
                    if blamed {
                        let inc = self.credit(k, value);
                        self.raise(k, slot, inc);
                        update.punishment_event = true;
                    }
                } else if !touched[k][slot] {
                    touched[k][slot] = true;
                    if let Some(m) = &mut self.values[k][slot] {
                        let step = if m.pv > self.jump_above {
                            self.plateau_decrement
                        } else {
                            self.decrement
                        };
                        m.pv = (m.pv - step).max_of(S::ZERO);
                    }
                }
            }
        }
        // An event begins only when a punished step has an object to blame.
        self.punished_before = punished && (self.punished_before || update.punishment_event);
        if self.decays {
            for m in self.values.iter_mut().flatten().flatten() {
                m.pv = self.keep * m.pv;
            }
        }
        update
    }

    /// The increment a punishment event gives value `value` of feature `k`.
    fn credit(&self, k: usize, value: i32) -> S {
        if self.cfg.credit == FbCredit::Uniform {
            return self.increment;
        }
        let tol = self.cfg.features[k].tolerance as i32;
        let (mut with, mut punishing) = (0usize, 0usize);
        for (o, &p) in self.objects.iter().zip(&self.punishers) {
            if let Some(o) = o
                && self.cfg.feature_distance(k, o[k], value) <= tol
            {
                with += 1;
                punishing += usize::from(p);
            }
        }
        if with == 0 {
            return self.increment;
        }
        let mut sum = S::ZERO;
        for _ in 0..punishing {
            sum += self.increment;
        }
        self.reciprocal[with] * sum
    }

    fn raise(&mut self, k: usize, slot: usize, increment: S) {
        if let Some(m) = &mut self.values[k][slot] {
            m.pv += increment;
            if m.pv > self.jump_above {
                m.pv = self.jump_to;
            }
        }
    }

    /// The punishment value of a feature value (zero if not remembered).
    pub fn pv(&self, k: usize, value: i32) -> S {
        if k >= FEATURES {
            return S::ZERO;
        }
        self.find(k, value)
            .and_then(|i| self.values[k][i])
            .map_or(S::ZERO, |m| m.pv)
    }

    /// The largest PV among an object's features.
    pub fn danger(&self, f: &VisualFeatures) -> S {
        f.to_array()
            .iter()
            .enumerate()
            .map(|(k, &v)| self.pv(k, v))
            .fold(S::ZERO, S::max_of)
    }

    /// Whether the robot should escape this object.
    pub fn is_dangerous(&self, f: &VisualFeatures) -> bool {
        self.danger(f) > self.escape_threshold
    }

    /// The remembered values of feature `k` with their PVs.
    pub fn values(&self, k: usize) -> impl Iterator<Item = ValueMemory<S>> + '_ {
        self.values
            .get(k)
            .into_iter()
            .flat_map(|v| v.iter().flatten().copied())
    }

    /// Feeds every state value to `f` and every integer to `g` (for state digests).
    pub fn for_each_state(&self, mut f: impl FnMut(S), mut g: impl FnMut(u64)) {
        for m in self.values.iter().flatten() {
            match m {
                Some(m) => {
                    g(m.value as u32 as u64);
                    f(m.pv);
                }
                None => g(u64::MAX),
            }
        }
        for o in &self.objects {
            match o {
                Some(o) => o.iter().for_each(|&v| g(v as u32 as u64)),
                None => g(u64::MAX),
            }
        }
        self.punishers.iter().for_each(|&p| g(u64::from(p)));
        g(u64::from(self.punished_before));
    }
}
