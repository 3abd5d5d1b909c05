//! Scenario files (TOML): arena, objects, robot, sensors, brain overrides, run length. The
//! reference for users is docs/scenarios.md (a test keeps it naming every field).
//!
//! Unknown fields are errors (`deny_unknown_fields`), and so are impossible values; every
//! error names the file and the field. The model's parameters (`[brain.mb]`, `[brain.bsn]`,
//! `[brain.eval]`, `[brain.pb]`, `[brain.fb]`, `[brain.motion]`) are laid over the
//! experiment's preset by [`crate::model`].

use std::fmt;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

/// Which paper experiment a scenario reproduces: it selects the brain preset's shape and the
/// outcomes that are judged.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Experiment {
    /// §IV.A, Table I: olfactory learning in the mushroom bodies.
    Mb,
    /// §IV.B: green is the bad feature.
    FbColor,
    /// §IV.B, second experiment: the upright T is bad, colour neutral.
    FbShape,
    /// §IV.C, Fig. 9: path integration while moving randomly.
    EbRandom,
    /// §IV.C, Fig. 10: exploration, low battery, homing.
    EbHoming,
    /// §IV.D, Figs. 11–12: the four-drive behavior selection test.
    Bsn,
    /// §V, Figs. 13–16: the rescue run.
    Rescue,
}

impl Experiment {
    /// The name used in files and on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Experiment::Mb => "mb",
            Experiment::FbColor => "fb-color",
            Experiment::FbShape => "fb-shape",
            Experiment::EbRandom => "eb-random",
            Experiment::EbHoming => "eb-homing",
            Experiment::Bsn => "bsn",
            Experiment::Rescue => "rescue",
        }
    }
}

/// A scenario as written in its file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    /// The experiment reproduced.
    pub experiment: Experiment,
    /// One line: what it reproduces.
    pub reproduces: String,
    /// Longest episode, robot steps.
    pub robot_steps: u32,
    /// Default seed.
    #[serde(default = "default_seed")]
    pub seed: u64,
    /// The arena.
    pub arena: Arena,
    /// Home (the start pose).
    pub home: Home,
    /// The robot.
    #[serde(default)]
    pub robot: Robot,
    /// Virtual sensors.
    #[serde(default)]
    pub sensors: Sensors,
    /// Overrides of the brain preset.
    #[serde(default)]
    pub brain: BrainOverrides,
    /// Objects.
    #[serde(default)]
    pub objects: Vec<Object>,
    /// What the figures show.
    #[serde(default)]
    pub figures: Figures,
}

fn default_seed() -> u64 {
    1
}

/// A rectangular arena `[0, width] × [0, height]` with walls all round.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Arena {
    /// Extent along x, m.
    pub width_m: f64,
    /// Extent along y, m.
    pub height_m: f64,
    /// Box obstacles.
    #[serde(default)]
    pub boxes: Vec<BoxObstacle>,
}

/// An axis-aligned box obstacle.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BoxObstacle {
    /// Lower-left corner x, m.
    pub x_m: f64,
    /// Lower-left corner y, m.
    pub y_m: f64,
    /// Width, m.
    pub width_m: f64,
    /// Height, m.
    pub height_m: f64,
}

impl BoxObstacle {
    /// Distance from (x, y) m to the box, m (0 on or inside it).
    pub fn distance_m(&self, x: f64, y: f64) -> f64 {
        let dx = (self.x_m - x).max(x - (self.x_m + self.width_m)).max(0.0);
        let dy = (self.y_m - y).max(y - (self.y_m + self.height_m)).max(0.0);
        dx.hypot(dy)
    }
}

/// Home: where the robot starts and where it returns.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Home {
    /// x, m.
    pub x_m: f64,
    /// y, m.
    pub y_m: f64,
    /// Initial heading, degrees.
    #[serde(default)]
    pub heading_deg: f64,
}

/// MobileSim's odometry error modes.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum OdometryMode {
    /// Exact odometry.
    None,
    /// A new error for every update (MobileSim's default).
    #[default]
    RandomEachUpdate,
    /// One error drawn at the start.
    RandomInit,
    /// The maximum error, always.
    Constant,
}

/// The robot. A field left out has its default (`Robot::default`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Robot {
    /// Odometry error mode.
    pub odometry: OdometryMode,
    /// Largest relative error of each odometry increment (MobileSim: 0.0075).
    pub odometry_error: f64,
    /// Battery at the start (fraction).
    pub battery_start: f64,
    /// Battery used per metre driven.
    pub battery_per_m: f64,
    /// Battery used per robot step.
    pub battery_per_step: f64,
    /// Charge the battery sensor holds back (fraction, default 0): it reads
    /// `(charge − reserve) / (1 − reserve)`, so it reads 0 while the motors still have the
    /// reserve to run on; they stop when the charge itself is 0 (docs/decisions/0005).
    pub battery_reserve: f64,
    /// Physics tick, ms.
    pub tick_ms: f64,
}

impl Default for Robot {
    fn default() -> Self {
        Robot {
            odometry: OdometryMode::RandomEachUpdate,
            odometry_error: 0.0075,
            battery_start: 1.0,
            battery_per_m: 0.0,
            battery_per_step: 0.0,
            battery_reserve: 0.0,
            tick_ms: 10.0,
        }
    }
}

/// A `K exp(−d/τ)` sensor.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ExpSensor {
    /// Gain K (level at distance 0).
    pub k: f64,
    /// Decay length τ, m.
    pub tau_m: f64,
    /// Gaussian noise on the level (standard deviation).
    #[serde(default)]
    pub noise: f64,
}

/// The virtual sensors. A sensor or field left out has its default (`Sensors::default`); a
/// sensor given needs its `k` and `tau_m`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Sensors {
    /// Odor (every channel), zero beyond each object's odor range.
    pub odor: ExpSensor,
    /// Punishment, zero beyond each object's effect radius.
    pub punishment: ExpSensor,
    /// Reward, zero beyond each object's effect radius.
    pub reward: ExpSensor,
    /// Range of the panoramic camera, m.
    pub vision_range_m: f64,
    /// Gaussian noise on the sonar ranges, mm.
    pub sonar_noise_mm: f64,
}

impl Default for Sensors {
    fn default() -> Self {
        Sensors {
            odor: ExpSensor {
                k: 1.0,
                tau_m: 5.9,
                noise: 0.0,
            },
            punishment: ExpSensor {
                k: 1.0,
                tau_m: 2.0,
                noise: 0.0,
            },
            reward: ExpSensor {
                k: 1.0,
                tau_m: 2.0,
                noise: 0.0,
            },
            vision_range_m: 4.0,
            sonar_noise_mm: 0.0,
        }
    }
}

/// One field of a scenario given on the command line: `--set FIELD=VALUE`, where FIELD is the
/// field's dotted path in the file (`robot.battery_per_step`, `brain.mb.stdp.a_plus`; a
/// number picks an entry of a list: `objects.0.x_m`) and VALUE a TOML value (`0.9`, `[1, 2]`,
/// `"always"`; a word that is not a TOML value is taken as a string: `always`).
#[derive(Clone, Debug, PartialEq)]
pub struct Setting {
    /// The field's path, one name (or list index) per part.
    pub path: Vec<String>,
    /// The value.
    pub value: toml::Value,
    /// As given, for messages.
    text: String,
}

impl std::str::FromStr for Setting {
    type Err = String;

    fn from_str(s: &str) -> Result<Setting, String> {
        let (field, value) = s
            .split_once('=')
            .ok_or_else(|| format!("{s:?} is not FIELD=VALUE (e.g. brain.mb.stdp.a_plus=1.0)"))?;
        let path: Vec<String> = field
            .trim()
            .split('.')
            .map(|p| p.trim().to_string())
            .collect();
        if path.iter().any(String::is_empty) {
            return Err(format!(
                "{field:?} is not a field path (names joined by dots)"
            ));
        }
        let value = value.trim();
        let value = toml::from_str::<toml::Table>(&format!("v = {value}"))
            .ok()
            .and_then(|mut t| t.remove("v"))
            .unwrap_or_else(|| toml::Value::String(value.to_string()));
        Ok(Setting {
            path,
            value,
            text: s.to_string(),
        })
    }
}

impl fmt::Display for Setting {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.text)
    }
}

impl Setting {
    /// Puts the value at the path into a scenario's document: tables on the way are made if
    /// missing, list entries must exist.
    fn apply(&self, doc: &mut toml::Value) -> Result<(), String> {
        put(doc, &self.path, &self.value, "")
    }
}

/// Puts `value` at `path` below `here`, which lies at `walked` in the document: a name
/// enters a table (made if missing), a number an existing entry of a list.
fn put(
    here: &mut toml::Value,
    path: &[String],
    value: &toml::Value,
    walked: &str,
) -> Result<(), String> {
    let Some((part, rest)) = path.split_first() else {
        *here = value.clone();
        return Ok(());
    };
    let next = match here {
        toml::Value::Table(t) => t
            .entry(part.clone())
            .or_insert_with(|| toml::Value::Table(toml::Table::new())),
        toml::Value::Array(list) => {
            let n = list.len();
            let i: usize = part.parse().map_err(|_| {
                format!("`{walked}` is a list: the next part is an index, not `{part}`")
            })?;
            list.get_mut(i).ok_or_else(|| match n {
                0 => format!("`{walked}` is an empty list, it has no entry {i}"),
                _ => format!("`{walked}` has {n} entries, 0 to {}: not {i}", n - 1),
            })?
        }
        _ => return Err(format!("`{walked}` is a value, not a table")),
    };
    let walked = if walked.is_empty() {
        part.clone()
    } else {
        format!("{walked}.{part}")
    };
    put(next, rest, value, &walked)
}

/// Overrides of the brain preset (absent = the preset's value).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct BrainOverrides {
    /// Visual range of the protocerebral bridge, m.
    pub vision_range_m: Option<f64>,
    /// Constant curiosity drive.
    pub curiosity: Option<f64>,
    /// Home radius, m.
    pub home_radius_m: Option<f64>,
    /// Names of the scenario objects the robot knows as targets (their features become the
    /// target templates).
    #[serde(default)]
    pub targets: Vec<String>,
    /// Fields of the mushroom bodies' `MbConfig` (see [`crate::model`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mb: Option<toml::Table>,
    /// Fields of the Behavior Selection Network's `BsnConfig`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub bsn: Option<toml::Table>,
    /// Fields of the behavior evaluation's `EvalConfig`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub eval: Option<toml::Table>,
    /// Fields of the protocerebral bridge's `PbConfig`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub pb: Option<toml::Table>,
    /// Fields of the fan-shaped body's `FbConfig`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub fb: Option<toml::Table>,
    /// Fields of the behaviors' `MotionConfig` (exploration under `explore`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub motion: Option<toml::Table>,
}

/// What an object does when the robot comes near.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum Effect {
    /// Punishes inside the effect radius.
    Punishment,
    /// Rewards inside the effect radius.
    Reward,
    /// Nothing.
    #[default]
    Neutral,
}

/// The paper's T objects (Fig. 6).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Shape {
    /// (c) blue upright T.
    BlueT,
    /// (a) blue inverted T.
    BlueInvertedT,
    /// (b) green upright T.
    GreenT,
    /// (d) green inverted T.
    GreenInvertedT,
}

impl Shape {
    /// The object's visual features.
    pub fn features(self) -> brain_core::VisualFeatures {
        use brain_core::objects::*;
        match self {
            Shape::BlueT => BLUE_T,
            Shape::BlueInvertedT => BLUE_INVERTED_T,
            Shape::GreenT => GREEN_T,
            Shape::GreenInvertedT => GREEN_INVERTED_T,
        }
    }
}

/// An object in the arena.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Object {
    /// Name (for figures and reports).
    pub name: String,
    /// Centre x, m.
    pub x_m: f64,
    /// Centre y, m.
    pub y_m: f64,
    /// Radius of its solid body (collisions, sonar), m.
    #[serde(default = "default_object_radius")]
    pub radius_m: f64,
    /// Odor channel (1 or 2), if it smells.
    pub odor: Option<u8>,
    /// How far its odor reaches, m.
    #[serde(default = "default_odor_range")]
    pub odor_range_m: f64,
    /// Its effect.
    #[serde(default)]
    pub effect: Effect,
    /// Radius of the effect, m.
    #[serde(default)]
    pub effect_radius_m: f64,
    /// Its look, if the camera can see it.
    pub shape: Option<Shape>,
}

fn default_object_radius() -> f64 {
    0.25
}

fn default_odor_range() -> f64 {
    3.0
}

/// What the figures follow.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Figures {
    /// Feature values whose punishment values are plotted (paper Fig. 8).
    #[serde(default)]
    pub watch_pv: Vec<WatchedPv>,
    /// Record every network step of the MB and BSN (neurons.csv, potential figures).
    #[serde(default = "yes")]
    pub neurons: bool,
}

fn yes() -> bool {
    true
}

impl Default for Figures {
    fn default() -> Self {
        Figures {
            watch_pv: Vec::new(),
            neurons: true,
        }
    }
}

/// A feature value to follow.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WatchedPv {
    /// Legend label.
    pub label: String,
    /// "hue", "orientation", "size", "cog", "wideness" or "height".
    pub feature: String,
    /// The value.
    pub value: i32,
}

/// The feature names, in the brain's order.
pub const FEATURE_NAMES: [&str; 6] = ["hue", "orientation", "size", "cog", "wideness", "height"];

/// A scenario that cannot be used, with the file and the field.
#[derive(Debug)]
pub struct ScenarioError {
    /// The file.
    pub file: PathBuf,
    /// What is wrong (with the field's name).
    pub message: String,
}

impl fmt::Display for ScenarioError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}: {}", self.file.display(), self.message)
    }
}

impl std::error::Error for ScenarioError {}

impl Scenario {
    /// Reads and checks a scenario file.
    pub fn load(path: &Path) -> Result<Scenario, ScenarioError> {
        Scenario::load_with(path, &[])
    }

    /// Parses and checks a scenario's text; the error names the field.
    pub fn parse(text: &str) -> Result<Scenario, String> {
        let s: Scenario = toml::from_str(text).map_err(|e| e.to_string().trim_end().to_string())?;
        s.validate()?;
        Ok(s)
    }

    /// [`load`](Self::load) with fields replaced from the command line (`--set FIELD=VALUE`,
    /// applied in order). The file is checked as it is first, so that its own errors point
    /// into it; then with the settings, whose errors name the setting.
    pub fn load_with(path: &Path, settings: &[Setting]) -> Result<Scenario, ScenarioError> {
        let err = |message: String| ScenarioError {
            file: path.to_path_buf(),
            message,
        };
        let text = std::fs::read_to_string(path).map_err(|e| err(format!("cannot read: {e}")))?;
        let s = Scenario::parse(&text).map_err(err)?;
        if settings.is_empty() {
            return Ok(s);
        }
        let mut doc = toml::Value::Table(text.parse().map_err(|e| err(format!("{e}")))?);
        for set in settings {
            set.apply(&mut doc)
                .map_err(|e| err(format!("--set {set}: {e}")))?;
        }
        let given = settings
            .iter()
            .map(|s| format!("--set {s}"))
            .collect::<Vec<_>>()
            .join(" ");
        let s: Scenario = doc.try_into().map_err(|e: toml::de::Error| {
            err(format!("with {given}: {}", e.message().trim_end()))
        })?;
        s.validate()
            .map_err(|e| err(format!("with {given}: {e}")))?;
        Ok(s)
    }

    /// The object index of a feature name.
    pub fn feature_index(name: &str) -> Option<usize> {
        FEATURE_NAMES.iter().position(|&n| n == name)
    }

    fn validate(&self) -> Result<(), String> {
        let positive = |field: &str, v: f64| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(format!(
                    "field `{field}`: must be a positive number, not {v}"
                ))
            }
        };
        let non_negative = |field: &str, v: f64| {
            if v.is_finite() && v >= 0.0 {
                Ok(())
            } else {
                Err(format!(
                    "field `{field}`: must be zero or positive, not {v}"
                ))
            }
        };
        let fraction = |field: &str, v: f64| {
            if (0.0..=1.0).contains(&v) {
                Ok(())
            } else {
                Err(format!("field `{field}`: must lie in [0, 1], not {v}"))
            }
        };
        if self.robot_steps == 0 || self.robot_steps > 100_000 {
            return Err(format!(
                "field `robot_steps`: must be 1 to 100000, not {}",
                self.robot_steps
            ));
        }
        let a = &self.arena;
        positive("arena.width_m", a.width_m)?;
        positive("arena.height_m", a.height_m)?;
        if a.width_m > 250.0 || a.height_m > 250.0 {
            return Err("field `arena`: at most 250 m on a side (the brain's range)".into());
        }
        let inside = |field: &str, x: f64, y: f64| {
            if (0.0..=a.width_m).contains(&x) && (0.0..=a.height_m).contains(&y) {
                Ok(())
            } else {
                Err(format!(
                    "field `{field}`: ({x}, {y}) m is outside the {} × {} m arena",
                    a.width_m, a.height_m
                ))
            }
        };
        for (i, b) in a.boxes.iter().enumerate() {
            positive(&format!("arena.boxes[{i}].width_m"), b.width_m)?;
            positive(&format!("arena.boxes[{i}].height_m"), b.height_m)?;
            inside(&format!("arena.boxes[{i}]"), b.x_m, b.y_m)?;
            inside(
                &format!("arena.boxes[{i}]"),
                b.x_m + b.width_m,
                b.y_m + b.height_m,
            )?;
        }
        inside("home", self.home.x_m, self.home.y_m)?;
        // The robot starts at home: its body must clear every box (its bounding circle, the
        // half-diagonal of the P3-AT's footprint).
        let body_radius_m =
            (crate::world::BODY_LENGTH_MM.hypot(crate::world::BODY_WIDTH_MM) / 2.0) / 1000.0;
        for (i, b) in a.boxes.iter().enumerate() {
            if b.distance_m(self.home.x_m, self.home.y_m) < body_radius_m {
                return Err(format!(
                    "field `home`: the robot's body ({body_radius_m:.2} m round its centre) at \
                     ({}, {}) m overlaps `arena.boxes[{i}]`",
                    self.home.x_m, self.home.y_m
                ));
            }
        }
        let r = &self.robot;
        non_negative("robot.odometry_error", r.odometry_error)?;
        if r.odometry_error > 0.5 {
            return Err(format!(
                "field `robot.odometry_error`: {} is not a plausible relative error (at most 0.5)",
                r.odometry_error
            ));
        }
        fraction("robot.battery_start", r.battery_start)?;
        non_negative("robot.battery_per_m", r.battery_per_m)?;
        non_negative("robot.battery_per_step", r.battery_per_step)?;
        fraction("robot.battery_reserve", r.battery_reserve)?;
        if r.battery_reserve >= 1.0 {
            return Err(format!(
                "field `robot.battery_reserve`: {} leaves the battery sensor no range (below 1)",
                r.battery_reserve
            ));
        }
        if !(0.1..=100.0).contains(&r.tick_ms) {
            return Err(format!(
                "field `robot.tick_ms`: must be 0.1 to 100 ms, not {}",
                r.tick_ms
            ));
        }
        let s = &self.sensors;
        for (name, e) in [
            ("odor", &s.odor),
            ("punishment", &s.punishment),
            ("reward", &s.reward),
        ] {
            fraction(&format!("sensors.{name}.k"), e.k)?;
            positive(&format!("sensors.{name}.tau_m"), e.tau_m)?;
            non_negative(&format!("sensors.{name}.noise"), e.noise)?;
        }
        positive("sensors.vision_range_m", s.vision_range_m)?;
        non_negative("sensors.sonar_noise_mm", s.sonar_noise_mm)?;
        if let Some(v) = self.brain.vision_range_m {
            positive("brain.vision_range_m", v)?;
        }
        if let Some(c) = self.brain.curiosity {
            fraction("brain.curiosity", c)?;
        }
        if let Some(h) = self.brain.home_radius_m {
            positive("brain.home_radius_m", h)?;
        }
        let mut names = std::collections::HashSet::new();
        for (i, o) in self.objects.iter().enumerate() {
            let f = |field: &str| format!("objects[{i}].{field} (\"{}\")", o.name);
            if !names.insert(o.name.as_str()) {
                return Err(format!("field `{}`: the name is used twice", f("name")));
            }
            inside(&f("x_m/y_m"), o.x_m, o.y_m)?;
            if let Some(j) = a
                .boxes
                .iter()
                .position(|b| b.distance_m(o.x_m, o.y_m) == 0.0)
            {
                return Err(format!(
                    "field `{}`: ({}, {}) m lies inside `arena.boxes[{j}]`, where the robot \
                     can neither see nor reach it",
                    f("x_m/y_m"),
                    o.x_m,
                    o.y_m
                ));
            }
            positive(&f("radius_m"), o.radius_m)?;
            non_negative(&f("odor_range_m"), o.odor_range_m)?;
            non_negative(&f("effect_radius_m"), o.effect_radius_m)?;
            if let Some(ch) = o.odor
                && !(1..=2).contains(&ch)
            {
                return Err(format!(
                    "field `{}`: odor channel {ch} does not exist (1 or 2)",
                    f("odor")
                ));
            }
            if o.effect != Effect::Neutral && o.effect_radius_m <= 0.0 {
                return Err(format!(
                    "field `{}`: a {:?} needs an effect radius above 0",
                    f("effect_radius_m"),
                    o.effect
                ));
            }
        }
        for (i, t) in self.brain.targets.iter().enumerate() {
            match self.objects.iter().find(|o| &o.name == t) {
                None => {
                    return Err(format!(
                        "field `brain.targets[{i}]`: no object is named \"{t}\""
                    ));
                }
                Some(o) if o.shape.is_none() => {
                    return Err(format!(
                        "field `brain.targets[{i}]`: \"{t}\" has no shape, the camera cannot recognise it"
                    ));
                }
                Some(_) => {}
            }
        }
        if self.brain.targets.len() > 4 {
            return Err("field `brain.targets`: the brain remembers at most 4 targets".into());
        }
        // The model's parameters, laid over the preset (after the targets: the brain
        // configuration uses them).
        crate::sim::try_brain_config(self)?;
        for (i, w) in self.figures.watch_pv.iter().enumerate() {
            if Scenario::feature_index(&w.feature).is_none() {
                return Err(format!(
                    "field `figures.watch_pv[{i}].feature`: \"{}\" is not one of {FEATURE_NAMES:?}",
                    w.feature
                ));
            }
        }
        Ok(())
    }
}
