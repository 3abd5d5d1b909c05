//! What an episode records: one [`StepRecord`] per robot step, one [`NeuronSample`] per network
//! step, and an [`ArenaSketch`] to draw them on. Plain data, in world units (mm, degrees), so
//! that the CSV writers and the figures need nothing else.

use serde::Serialize;

/// A visual or olfactory object as drawn on the arena.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct ObjectSketch {
    /// Name from the scenario (e.g. "A", "S1", "green T").
    pub name: String,
    /// Centre, mm (world frame).
    pub x_mm: f64,
    /// Centre, mm.
    pub y_mm: f64,
    /// Fill colour as RGB (derived from the hue for visual objects; grey otherwise).
    pub rgb: [u8; 3],
    /// "T" (upright), "inverted-T" or "disc" (no visual shape).
    pub shape: String,
    /// Odor channel (1-based) or None.
    pub odor: Option<u8>,
    /// Range of the odor, mm (None without odor).
    pub odor_range_mm: Option<f64>,
    /// "punishment", "reward" or "neutral".
    pub effect: String,
    /// Radius inside which the effect acts, mm (0 for neutral).
    pub effect_radius_mm: f64,
    /// Whether the robot's camera can see it.
    pub visible: bool,
    /// Whether it is a target the robot must find and report.
    pub target: bool,
}

/// The arena of an episode.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct ArenaSketch {
    /// Scenario name.
    pub scenario: String,
    /// Arena width (x extent), mm; the arena spans [0, width] × [0, height].
    pub width_mm: f64,
    /// Arena height (y extent), mm.
    pub height_mm: f64,
    /// Box obstacles as (x_min, y_min, x_max, y_max), mm.
    pub boxes: Vec<[f64; 4]>,
    /// Objects.
    pub objects: Vec<ObjectSketch>,
    /// Home position, mm.
    pub home_mm: [f64; 2],
    /// Home radius, mm.
    pub home_radius_mm: f64,
    /// Visual range of the robot, mm.
    pub vision_range_mm: f64,
}

/// One robot step.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct StepRecord {
    /// Robot step, 1-based.
    pub step: u32,
    /// True pose at the start of the step (what the sensors saw), mm and degrees.
    pub true_x_mm: f64,
    /// True y, mm.
    pub true_y_mm: f64,
    /// True heading, degrees.
    pub true_heading_deg: f64,
    /// Odometry pose reported to the brain (odometry frame: origin and x axis at the start pose).
    pub odom_x_mm: i32,
    /// Odometry y, mm.
    pub odom_y_mm: i32,
    /// Odometry heading, degrees.
    pub odom_heading_deg: f64,
    /// True distance from home, mm.
    pub true_r_mm: f64,
    /// True angular position around home in the odometry frame, degrees (−180, 180].
    pub true_nu_deg: f64,
    /// EB estimate of the distance from home, mm.
    pub eb_r_mm: f64,
    /// EB estimate of the angular position, degrees (−180, 180].
    pub eb_nu_deg: f64,
    /// EB estimate of the position, world frame, mm.
    pub eb_world_x_mm: f64,
    /// EB estimate, world y, mm.
    pub eb_world_y_mm: f64,
    /// Odor levels (fractions).
    pub odor: [f64; 2],
    /// Punishment level.
    pub punishment: f64,
    /// Reward level.
    pub reward: f64,
    /// Battery level.
    pub battery: f64,
    /// Objects the camera reported.
    pub detections: u8,
    /// The brain's behavior ("Explore", "Escape", ...).
    pub behavior: String,
    /// Which structure decided ("Bsn", "Mb", ...).
    pub reason: String,
    /// Commanded turn, degrees.
    pub turn_deg: f64,
    /// Commanded drive, mm.
    pub forward_mm: i32,
    /// Whether the drive ended in a collision.
    pub collided: bool,
    /// MB spikes in this step: Odor1, Odor2, punishment, reward, escape, approach.
    pub mb_spikes: [u16; 6],
    /// The MB's proposal ("Escape", "Approach", "None").
    pub mb_reaction: String,
    /// Plastic weights after the step: [odor][escape, approach].
    pub weights: [[f64; 2]; 2],
    /// Remembered FB feature values and their punishment values, per feature
    /// (hue, orientation, size, centre of gravity, wideness, height).
    pub fb_values: Vec<Vec<(i32, f64)>>,
    /// Drive levels.
    pub drives: Vec<f64>,
    /// Selected behavior index (BSN winner).
    pub selected: Option<u8>,
    /// WTA spikes per behavior in this step.
    pub bsn_spikes: Vec<u16>,
    /// State digest after the step.
    pub digest: u64,
}

impl StepRecord {
    /// Whether the robot rested at home: the rest that homing gives there, the only rest for
    /// the EB's reason.
    pub fn rested_at_home(&self) -> bool {
        self.behavior == "Rest" && self.reason == "Eb"
    }
}

/// One network step of the MB and the BSN (membrane potentials in mV, spikes).
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct NeuronSample {
    /// Robot step it belongs to, 1-based.
    pub robot_step: u32,
    /// Network step since the start, 1-based.
    pub network_step: u32,
    /// MB potentials: Odor1, Odor2, punishment, reward, escape, approach.
    pub mb_v: [f64; 6],
    /// MB spikes, same order.
    pub mb_spiked: [bool; 6],
    /// BSN input-layer potentials.
    pub bsn_input_v: Vec<f64>,
    /// BSN WTA-layer potentials.
    pub bsn_wta_v: Vec<f64>,
    /// BSN WTA spikes.
    pub bsn_wta_spiked: Vec<bool>,
}

/// A whole episode.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct Recording {
    /// The arena.
    pub arena: ArenaSketch,
    /// Robot steps.
    pub steps: Vec<StepRecord>,
    /// Network steps (empty when not recorded).
    pub neurons: Vec<NeuronSample>,
    /// Targets as the robot reported them at the end, world frame, mm, with the name of the
    /// object each matched.
    pub reported_targets: Vec<(String, f64, f64)>,
    /// Feature values whose punishment values the figures follow: (label, feature index,
    /// value).
    pub watched_pvs: Vec<(String, usize, i32)>,
}
