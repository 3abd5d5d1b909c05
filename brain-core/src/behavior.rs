//! Behaviors (MODEL.md §12): how each behavior turns into a [`MotorCommand`].
//!
//! - **Initial escape reaction**: a random run away from home for the first robot steps.
//! - **Exploration** ("rover", increase of the mean free path): straight runs with random
//!   turns between them, each run `run_increment` longer than the last up to `run_max`
//!   (`L_{k+1} = min(L_k + dL, L_max)`), reset to the first length on an encounter.
//! - **Approach**: turn towards the attractive object, drive up to `approach_stop` from it.
//! - **Escape** (MB or FB): turn away — from the object's bearing when the FB knows it; for an
//!   odor (MB), by 180° ± 45° if the odor grew since the last robot step, straight on if it
//!   faded (the robot is already moving away) — and run for `escape_steps` robot steps.
//! - **Homing**: head for `ν + 180°`, drive `min(step, r)`; stop inside the home radius. A
//!   danger met on the way home (an escape while homing) sends the next `detour_steps` homing
//!   steps `detour_angle` to one side of home (the side the sonar finds freer), so that the
//!   robot goes round it instead of running into it again.
//! - **Obstacle avoidance**: a bumper or stall backs the robot off; a sonar echo closer than
//!   `avoid` ahead turns it towards the freer side; every drive stops `clearance` short of the
//!   nearest echo in its direction.
//!
//! Priorities \[R\]: obstacle avoidance > escape (MB or FB) > the BSN's behavior (approach is
//! part of exploration).

use crate::io::{MotorCommand, SONARS};
use crate::trig;

/// Binary angle of 1°, rounded (65536 / 360).
pub const DEGREE: i32 = 182;

/// The nearest binary angle to `deg` whole degrees (`deg` < 360), the value a scenario file's
/// `deg` gives: `degrees(125)` is 22,756, where `125 * DEGREE` is 22,750.
pub const fn degrees(deg: u16) -> u16 {
    ((deg as u32 * 65536 + 180) / 360) as u16
}

/// Directions of the P3-AT sonars (ARIA's `p3at.p`), degrees, index = transducer.
pub const SONAR_DIRECTION_DEG: [i16; SONARS] = [
    90, 50, 30, 10, -10, -30, -50, -90, -90, -130, -150, -170, 170, 150, 130, 90,
];

/// What a drive of the behavior repertoire does.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum BehaviorKind {
    /// Rover exploration (with approach of attractive objects).
    Explore,
    /// Return home.
    Homing,
    /// Stand still (for hypothetical drives, as in the paper's BSN test).
    Rest,
}

/// Exploration parameters. The defaults were chosen over 1000-seed batches of every scenario
/// (docs/decisions/0011): longer runs mix the arena (rescue's targets), wider turns meet each
/// object from more directions (the learning outcomes).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(deny_unknown_fields)
)]
pub struct ExploreConfig {
    /// Length of the first run, mm [R: 3000].
    pub first_run_mm: u16,
    /// Growth of the run length per run, mm [R: 3000].
    pub run_increment_mm: u16,
    /// Longest run, mm [R: 16000].
    pub run_max_mm: u16,
    /// Largest turn between two runs, binary angle [R: 125°]; `turn_max_deg` in files.
    #[cfg_attr(
        feature = "serde",
        serde(rename = "turn_max_deg", with = "crate::config_serde::degrees")
    )]
    pub turn_max: u16,
}

impl ExploreConfig {
    /// The defaults: the values in the fields' documentation.
    pub const DEFAULT: ExploreConfig = ExploreConfig {
        first_run_mm: 3000,
        run_increment_mm: 3000,
        run_max_mm: 16000,
        turn_max: degrees(125),
    };
}

impl Default for ExploreConfig {
    fn default() -> Self {
        Self::DEFAULT
    }
}

/// Motion parameters of all behaviors. Speeds respect the P3-AT's 0.6 m/s.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(deny_unknown_fields)
)]
pub struct MotionConfig {
    /// Longest drive in one robot step, mm [R: 1000].
    pub step_max_mm: u16,
    /// Cruising speed, mm/s [R: 400].
    pub speed_mm_s: u16,
    /// Escape speed, mm/s [R: 600, the P3-AT's top speed].
    pub escape_speed_mm_s: u16,
    /// Robot steps of the initial escape reaction [R: 3].
    pub initial_escape_steps: u8,
    /// Exploration.
    pub explore: ExploreConfig,
    /// Robot steps an escape lasts [R: 2].
    pub escape_steps: u8,
    /// An approach ends this far from the object's centre, mm [R: 1200: farther than the
    /// sonar avoidance lets the robot come to a 0.5 m wide object].
    pub approach_stop_mm: u16,
    /// Robot steps before an object reached is approached again [R: 40].
    pub revisit_after: u16,
    /// Homing ends within this distance of home, mm [R: 500].
    pub home_radius_mm: u16,
    /// Robot steps of homing that go round a danger met on the way [R: 4].
    pub detour_steps: u8,
    /// How far off the home direction a detour heads, binary angle [R: 70°];
    /// `detour_angle_deg` in files.
    #[cfg_attr(
        feature = "serde",
        serde(rename = "detour_angle_deg", with = "crate::config_serde::degrees")
    )]
    pub detour_angle: u16,
    /// A front echo closer than this makes the robot avoid, mm [R: 600].
    pub avoid_mm: u16,
    /// Every drive stops this short of the nearest echo in its direction, mm [R: 400].
    pub clearance_mm: u16,
    /// Turn of one avoidance step, binary angle [R: 60°]; `avoid_turn_deg` in files.
    #[cfg_attr(
        feature = "serde",
        serde(rename = "avoid_turn_deg", with = "crate::config_serde::degrees")
    )]
    pub avoid_turn: u16,
    /// Half-width of the corridor a drive sweeps, mm [R: 320; the P3-AT is 505 mm wide].
    pub corridor_half_width_mm: u16,
    /// Back-off distance after a bump or stall, mm [R: 300].
    pub back_off_mm: u16,
}

impl MotionConfig {
    /// The defaults: the values in the fields' documentation.
    pub const DEFAULT: MotionConfig = MotionConfig {
        step_max_mm: 1000,
        speed_mm_s: 400,
        escape_speed_mm_s: 600,
        initial_escape_steps: 3,
        explore: ExploreConfig::DEFAULT,
        escape_steps: 2,
        approach_stop_mm: 1200,
        revisit_after: 40,
        home_radius_mm: 500,
        detour_steps: 4,
        detour_angle: (70 * DEGREE) as u16,
        avoid_mm: 600,
        clearance_mm: 400,
        avoid_turn: (60 * DEGREE) as u16,
        corridor_half_width_mm: 320,
        back_off_mm: 300,
    };
}

impl Default for MotionConfig {
    fn default() -> Self {
        Self::DEFAULT
    }
}

/// The sonar ring's view of the space around the robot.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct SonarView<'a> {
    ranges: &'a [u16; SONARS],
}

impl<'a> SonarView<'a> {
    /// Reads a frame's sonar ranges.
    pub fn new(ranges: &'a [u16; SONARS]) -> Self {
        SonarView { ranges }
    }

    /// How far the robot can drive in direction `dir` (binary angle, robot frame) before an
    /// echo enters the corridor of half-width `half_width_mm` it sweeps: the least
    /// along-track distance `d cos Δ` of the echoes with `|Δ| < 90°` and cross-track distance
    /// `d |sin Δ|` inside the corridor (Δ = the transducer's direction − `dir`). Transducer
    /// offsets from the robot's centre are neglected.
    pub fn free_distance(&self, dir: i16, half_width_mm: u16) -> u16 {
        let mut free = u16::MAX;
        for (&deg, &range) in SONAR_DIRECTION_DEG.iter().zip(self.ranges) {
            let sonar = (deg as i32 * 65536 / 360) as i16;
            let delta16 = sonar.wrapping_sub(dir);
            // |Δ| ≥ 90°: cos Δ ≤ 0 (exactly 0 at ±90°: `sin_cos_q30`'s axes are exact), an
            // echo behind the drive; known without the sine and cosine.
            if delta16.unsigned_abs() >= 1 << 14 {
                continue;
            }
            let (sin, cos) = trig::sin_cos_q30((delta16 as i32 as u32) << 16);
            if let Some(along) = along_in_corridor(range, sin, cos, half_width_mm) {
                free = free.min(along);
            }
        }
        free
    }

    /// Whether the left side (transducers 0–3) is freer than the right (4–7).
    pub fn left_is_freer(&self) -> bool {
        let left = self.ranges[0..4].iter().copied().min().unwrap_or(u16::MAX);
        let right = self.ranges[4..8].iter().copied().min().unwrap_or(u16::MAX);
        left >= right
    }
}

/// How far a drive goes before an echo at `range` mm stops it, the echo's direction Δ off the
/// drive given by its sine and cosine (Q30): `range · cos Δ` if the echo lies ahead (cos Δ >
/// 0) inside the corridor of half-width `half_width_mm` (`range · |sin Δ|` below it), else
/// `None`.
fn along_in_corridor(range: u16, sin: i32, cos: i32, half_width_mm: u16) -> Option<u16> {
    if cos <= 0 {
        return None;
    }
    let across = (range as i64 * (sin as i64).abs()) >> 30;
    (across < half_width_mm as i64).then(|| ((range as i64 * cos as i64) >> 30) as u16)
}

/// The direction a command drives in, robot frame, binary angle (after its turn; reversed
/// for a backward drive).
pub fn drive_direction(cmd: &MotorCommand) -> i16 {
    if cmd.forward_mm < 0 {
        cmd.turn.wrapping_add(i16::MIN)
    } else {
        cmd.turn
    }
}

/// Limits a command's drive so it stops `clearance` short of the nearest echo in the corridor
/// it will sweep.
pub fn clip_to_clearance(
    cmd: &mut MotorCommand,
    sonar: &SonarView<'_>,
    half_width_mm: u16,
    clearance_mm: u16,
) {
    let free = sonar.free_distance(drive_direction(cmd), half_width_mm);
    limit_to_clearance(cmd, free, clearance_mm);
}

/// [`clip_to_clearance`] with the free distance in the command's direction already known.
pub fn limit_to_clearance(cmd: &mut MotorCommand, free_mm: u16, clearance_mm: u16) {
    let limit = (free_mm as i32 - clearance_mm as i32).clamp(0, i16::MAX as i32) as i16;
    if cmd.forward_mm > limit {
        cmd.forward_mm = limit;
    } else if cmd.forward_mm < -limit {
        cmd.forward_mm = -limit;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `free_distance` as first written: the sine and cosine of every transducer's Δ, the
    /// ones behind the drive left to `along_in_corridor`'s cosine test.
    fn free_distance_everywhere(ranges: &[u16; SONARS], dir: i16, half_width_mm: u16) -> u16 {
        let mut free = u16::MAX;
        for (&deg, &range) in SONAR_DIRECTION_DEG.iter().zip(ranges) {
            let sonar = (deg as i32 * 65536 / 360) as i16;
            let delta = (sonar.wrapping_sub(dir) as i32 as u32) << 16;
            let (sin, cos) = trig::sin_cos_q30(delta);
            if let Some(along) = along_in_corridor(range, sin, cos, half_width_mm) {
                free = free.min(along);
            }
        }
        free
    }

    #[test]
    fn skipping_the_echoes_behind_gives_the_same_free_distance_in_every_direction() {
        let mut x = 0x2545_f491u32;
        let mut ranges = [0u16; SONARS];
        for round in 0..4 {
            for r in &mut ranges {
                x ^= x << 13;
                x ^= x >> 17;
                x ^= x << 5;
                *r = if round == 0 {
                    5000
                } else {
                    100 + (x % 4900) as u16
                };
            }
            let view = SonarView::new(&ranges);
            for dir in i16::MIN..=i16::MAX {
                assert_eq!(
                    view.free_distance(dir, 320),
                    free_distance_everywhere(&ranges, dir, 320),
                    "direction {dir}, ranges {ranges:?}"
                );
            }
        }
    }

    #[test]
    fn sonar_geometry() {
        let mut r = [5000u16; SONARS];
        r[3] = 700; // +10°: 689 mm ahead, 122 mm to the left
        r[12] = 900; // 170°: behind
        r[1] = 600; // +50°: 460 mm to the left, outside a 320 mm corridor
        let s = SonarView::new(&r);
        assert_eq!(s.free_distance(0, 320), 689);
        assert_eq!(s.free_distance(i16::MIN, 320), 886);
        // Turned 50° left, the +50° echo is straight ahead.
        assert_eq!(s.free_distance((50 * DEGREE) as i16, 320), 599);
        assert!(!s.left_is_freer());
        let mut cmd = MotorCommand {
            forward_mm: 1000,
            ..MotorCommand::default()
        };
        clip_to_clearance(&mut cmd, &s, 320, 400);
        assert_eq!(cmd.forward_mm, 289);
        let mut back = MotorCommand {
            turn: 0,
            forward_mm: -1000,
            ..MotorCommand::default()
        };
        clip_to_clearance(&mut back, &s, 320, 400);
        assert_eq!(back.forward_mm, -486);
    }
}
