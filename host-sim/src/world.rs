//! The simulated world: arena, objects, the P3-AT and its sensors (MODEL.md §13–§14).
//!
//! - Kinematics: the P3-AT turns in place and drives straight (skid steer), integrated at a
//!   fixed tick (10 ms by default) with its speed and acceleration limits: 0.6 m/s,
//!   0.3 m/s² up, 0.6 m/s² down; 0.75 rad/s and 1.74 rad/s².
//! - Body: a 626 × 505 mm rectangle. A tick that would overlap a wall, a box or an object
//!   is not taken: the robot stops and the stall bits are set, as MobileSim does.
//! - Sonar: 16 transducers at ARIA's `p3at.p` poses, one ray each, 0.1–5 m.
//! - Odometry: MobileSim's error model — each update (every 100 ms) scales the x, y and
//!   heading increments by (1 + e), e uniform in ±`odometry_error` — in its four modes.
//! - Virtual sensors: odor, punishment, reward `K exp(−d/τ)` within their radii, and a
//!   panoramic camera that reports objects within range and in line of sight with their
//!   six features.
//! - Battery: drains per metre driven and per robot step.

use brain_core::io::{Detection, Level, MotorCommand, Odometry, SONARS, SensorFrame, contact};
use core::f64::consts::{PI, TAU};
use rand_core::{Rng, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;

use crate::scenario::{Effect, OdometryMode, Scenario};

/// P3-AT body length, mm.
pub const BODY_LENGTH_MM: f64 = 626.0;
/// P3-AT body width, mm.
pub const BODY_WIDTH_MM: f64 = 505.0;
/// Top speed, mm/s.
pub const MAX_SPEED: f64 = 600.0;
/// Acceleration, mm/s².
pub const ACCEL: f64 = 300.0;
/// Deceleration, mm/s².
pub const DECEL: f64 = 600.0;
/// Top rotational speed, rad/s.
pub const MAX_ROT_SPEED: f64 = 0.75;
/// Rotational acceleration, rad/s².
pub const ROT_ACCEL: f64 = 1.74;
/// Shortest sonar range, mm.
pub const SONAR_MIN_MM: f64 = 100.0;
/// Longest sonar range, mm (and the reading for "no echo").
pub const SONAR_MAX_MM: f64 = 5000.0;
/// Odometry update period (MobileSim's SIP cycle), s.
pub const ODOMETRY_UPDATE_S: f64 = 0.1;
/// Longest a command may take, s (a drive of 1 m at 0.1 m/s, plus the turn).
pub const COMMAND_TIMEOUT_S: f64 = 30.0;

/// Sonar poses (x mm, y mm, direction deg) of ARIA's `p3at.p`.
pub const SONAR_POSES: [(f64, f64, f64); SONARS] = [
    (147.0, 136.0, 90.0),
    (193.0, 119.0, 50.0),
    (227.0, 79.0, 30.0),
    (245.0, 27.0, 10.0),
    (245.0, -27.0, -10.0),
    (227.0, -79.0, -30.0),
    (193.0, -119.0, -50.0),
    (147.0, -136.0, -90.0),
    (-144.0, -136.0, -90.0),
    (-189.0, -119.0, -130.0),
    (-223.0, -79.0, -150.0),
    (-241.0, -27.0, -170.0),
    (-241.0, 27.0, 170.0),
    (-223.0, 79.0, 150.0),
    (-189.0, 119.0, 130.0),
    (-144.0, 136.0, 90.0),
];

/// A pose in the world frame: mm and radians.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Pose {
    /// x, mm.
    pub x: f64,
    /// y, mm.
    pub y: f64,
    /// Heading, rad.
    pub th: f64,
}

/// An object of the world (the scenario's, in mm).
#[derive(Clone, Debug, PartialEq)]
pub struct WorldObject {
    /// Name.
    pub name: String,
    /// Centre, mm.
    pub x: f64,
    /// Centre, mm.
    pub y: f64,
    /// Body radius, mm.
    pub radius: f64,
    /// Odor channel index (0-based).
    pub odor: Option<usize>,
    /// Odor range, mm.
    pub odor_range: f64,
    /// Effect.
    pub effect: Effect,
    /// Effect radius, mm.
    pub effect_radius: f64,
    /// Features, if visible.
    pub features: Option<brain_core::VisualFeatures>,
}

/// What a command did.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Executed {
    /// The robot hit something and stopped.
    pub collided: bool,
    /// Distance driven, mm.
    pub driven_mm: f64,
    /// Simulated time, s.
    pub seconds: f64,
}

/// The translational channel of a [`Drive`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Trans {
    /// Drive at this velocity, mm/s (ARCOS `VEL`), clamped to the top speed.
    Velocity(f64),
    /// Drive this much farther, mm (ARCOS `MOVE`), at [`Drive::trans_max`], stopping on it.
    Move {
        /// Distance still to go, mm (negative: backwards).
        left_mm: f64,
    },
}

/// The rotational channel of a [`Drive`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Rot {
    /// Turn at this velocity, rad/s (ARCOS `RVEL`), clamped to the top rotational speed.
    Velocity(f64),
    /// Turn to this heading of the odometry frame, rad (ARCOS `HEAD`), at
    /// [`Drive::rot_max`], the shortest way, and hold it.
    Heading(f64),
}

/// Motion the way a Pioneer's controller drives: a translational and a rotational channel,
/// each a velocity or a position target, reached within acceleration limits at every physics
/// tick ([`World::step_drive`]). The brain's own commands do not use it: they are carried out
/// whole by [`World::execute`]; a drive is for a client that steers the robot over time
/// (the ARCOS server).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Drive {
    /// The translational target.
    pub trans: Trans,
    /// The rotational target.
    pub rot: Rot,
    /// Top speed of a [`Trans::Move`], mm/s (ARCOS `SETV`).
    pub trans_max: f64,
    /// Translational acceleration, mm/s².
    pub trans_accel: f64,
    /// Translational deceleration, mm/s².
    pub trans_decel: f64,
    /// Top rotational speed of a [`Rot::Heading`], rad/s (ARCOS `SETRV`).
    pub rot_max: f64,
    /// Rotational acceleration, rad/s².
    pub rot_accel: f64,
    /// Rotational deceleration, rad/s².
    pub rot_decel: f64,
    /// Set when a tick was blocked (the robot pushed against something); the owner clears it.
    pub stalled: bool,
    v: f64,
    w: f64,
}

impl Default for Drive {
    fn default() -> Self {
        Drive::new()
    }
}

impl Drive {
    /// Standing, both channels at velocity 0, the P3-AT's limits.
    pub const fn new() -> Drive {
        Drive {
            trans: Trans::Velocity(0.0),
            rot: Rot::Velocity(0.0),
            trans_max: MAX_SPEED,
            trans_accel: ACCEL,
            trans_decel: DECEL,
            rot_max: MAX_ROT_SPEED,
            rot_accel: ROT_ACCEL,
            rot_decel: ROT_ACCEL,
            stalled: false,
            v: 0.0,
            w: 0.0,
        }
    }

    /// The current velocities: mm/s, rad/s.
    pub fn velocity(&self) -> (f64, f64) {
        (self.v, self.w)
    }

    /// Both channels to velocity 0: the robot decelerates to a stop.
    pub fn stop(&mut self) {
        self.trans = Trans::Velocity(0.0);
        self.rot = Rot::Velocity(0.0);
    }

    /// Stands at once (both velocities 0 now) with both channels at velocity 0.
    pub fn halt(&mut self) {
        self.stop();
        self.v = 0.0;
        self.w = 0.0;
    }
}

/// The change of a velocity `v` toward `want` in one tick of `dt`: at most `accel · dt` while
/// speeding up, `decel · dt` while slowing down (the rule of [`World::execute`]).
fn ramp(v: f64, want: f64, accel: f64, decel: f64, dt: f64) -> f64 {
    let limit = (if want.abs() > v.abs() { accel } else { decel }) * dt;
    (want - v).clamp(-limit, limit)
}

/// Whether a move of `ds` along a heading leaves the position `(x, y)` as it is, bit for bit,
/// so that the heading's sine and cosine need not be computed (turning in place): `ds` is
/// zero, so every term it multiplies by the (finite) sine or cosine is ±0, and `x + ±0` is
/// `x` for `x` not zero (`0 + −0` would be `+0`).
fn stays_put(ds: f64, x: f64, y: f64) -> bool {
    ds == 0.0 && x != 0.0 && y != 0.0
}

/// `top.min(sqrt(2 · decel · |left|))`: the speed of a trapezoidal profile `left` short of
/// its target, the top speed until braking at `decel` must begin. Bit for bit that formula,
/// without the square root while the profile cruises (most ticks of a drive): where
/// `x = 2 · decel · |left|` exceeds `top² · CRUISE_MARGIN` as computed, it exceeds the
/// exact `top²` (two roundings take away less than the margin adds), so the exact root of
/// `x` exceeds `top`, and its correctly rounded root is at least `top`, which is then the
/// minimum. Everything else (NaN, infinities, a `top` too small for its square to be a
/// normal number, `x` near `top²`) takes the root.
fn profile_speed(top: f64, decel: f64, left: f64) -> f64 {
    /// `1 + 2⁻²⁰`: far more than the two roundings of `top · top · CRUISE_MARGIN` (2⁻⁵² at
    /// most).
    const CRUISE_MARGIN: f64 = 1.0 + 1.0 / 1_048_576.0;
    /// Above this a square is a normal number (`f64::MIN_POSITIVE` is 2.2·10⁻³⁰⁸).
    const SMALLEST_TOP: f64 = 1e-150;
    let x = 2.0 * decel * left.abs();
    if top >= SMALLEST_TOP && x > top * top * CRUISE_MARGIN {
        top
    } else {
        top.min(libm::sqrt(x))
    }
}

/// The world.
#[derive(Clone, Debug)]
pub struct World {
    width: f64,
    height: f64,
    boxes: Vec<[f64; 4]>,
    /// The objects.
    pub objects: Vec<WorldObject>,
    home: Pose,
    pose: Pose,
    odom: (f64, f64, f64),
    odom_error: (f64, f64, f64),
    mode: OdometryMode,
    max_error: f64,
    since_update: f64,
    battery: f64,
    battery_per_mm: f64,
    battery_per_step: f64,
    battery_reserve: f64,
    tick: f64,
    sensors: crate::scenario::Sensors,
    contact: u8,
    rng: Xoshiro256PlusPlus,
    /// Distance the robot may still move before its bounding circle can touch anything: no
    /// collision test is needed until it is used up.
    free_mm: f64,
    /// The true heading's cosine and sine at the last tick of motion.
    heading_trig: Memo,
    /// The odometry heading's sine and cosine at the last tick.
    odom_trig: Memo,
}

/// The last value of a function of an angle, kept for the next call with the same angle
/// (compared bit for bit, so the value is the function's, exactly): a drive holds the
/// robot's heading for hundreds of physics ticks, and a sine and a cosine cost more than
/// the rest of a tick.
#[derive(Clone, Copy, Debug)]
struct Memo {
    angle: u64,
    value: (f64, f64),
}

impl Memo {
    /// Nothing kept yet (a NaN angle would find the NaN values every function gives it).
    const EMPTY: Memo = Memo {
        angle: f64::NAN.to_bits(),
        value: (f64::NAN, f64::NAN),
    };

    /// `f(angle)`, computed only if the angle differs from the last one.
    fn get(&mut self, angle: f64, f: impl FnOnce(f64) -> (f64, f64)) -> (f64, f64) {
        if angle.to_bits() != self.angle {
            *self = Memo {
                angle: angle.to_bits(),
                value: f(angle),
            };
        }
        self.value
    }
}

fn uniform(rng: &mut Xoshiro256PlusPlus) -> f64 {
    (rng.next_u64() >> 11) as f64 / (1u64 << 53) as f64
}

fn gaussian(rng: &mut Xoshiro256PlusPlus) -> f64 {
    // Box–Muller with libm, so that traces are the same on every host.
    let u1 = uniform(rng).max(f64::MIN_POSITIVE);
    let u2 = uniform(rng);
    libm::sqrt(-2.0 * libm::log(u1)) * libm::cos(core::f64::consts::TAU * u2)
}

/// Wraps an angle to (−π, π].
pub fn wrap(a: f64) -> f64 {
    if a > -PI && a <= PI {
        // What the remainder gives such an angle (|a| < 2π, so a % 2π is a), without the
        // division: most angles are in range already.
        return a;
    }
    wrap_by_remainder(a)
}

/// [`wrap`] by the remainder of a division by 2π, for every angle.
fn wrap_by_remainder(a: f64) -> f64 {
    let mut r = a % TAU;
    if r > PI {
        r -= TAU;
    } else if r <= -PI {
        r += TAU;
    }
    r
}

impl World {
    /// The world of a scenario; `seed` drives the odometry error and the sensor noise.
    pub fn new(s: &Scenario, seed: u64) -> World {
        let mm = |m: f64| m * 1000.0;
        let objects = s
            .objects
            .iter()
            .map(|o| WorldObject {
                name: o.name.clone(),
                x: mm(o.x_m),
                y: mm(o.y_m),
                radius: mm(o.radius_m),
                odor: o.odor.map(|c| c as usize - 1),
                odor_range: mm(o.odor_range_m),
                effect: o.effect,
                effect_radius: mm(o.effect_radius_m),
                features: o.shape.map(|sh| sh.features()),
            })
            .collect();
        let home = Pose {
            x: mm(s.home.x_m),
            y: mm(s.home.y_m),
            th: s.home.heading_deg.to_radians(),
        };
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed ^ 0x5157_0d1e_7a11_b0a7);
        let draw =
            |rng: &mut Xoshiro256PlusPlus| (uniform(rng) * 2.0 - 1.0) * s.robot.odometry_error;
        let odom_error = match s.robot.odometry {
            OdometryMode::None => (0.0, 0.0, 0.0),
            OdometryMode::Constant => (
                s.robot.odometry_error,
                s.robot.odometry_error,
                s.robot.odometry_error,
            ),
            OdometryMode::RandomInit | OdometryMode::RandomEachUpdate => {
                (draw(&mut rng), draw(&mut rng), draw(&mut rng))
            }
        };
        World {
            width: mm(s.arena.width_m),
            height: mm(s.arena.height_m),
            boxes: s
                .arena
                .boxes
                .iter()
                .map(|b| {
                    [
                        mm(b.x_m),
                        mm(b.y_m),
                        mm(b.x_m + b.width_m),
                        mm(b.y_m + b.height_m),
                    ]
                })
                .collect(),
            objects,
            home,
            pose: home,
            odom: (0.0, 0.0, 0.0),
            odom_error,
            mode: s.robot.odometry,
            max_error: s.robot.odometry_error,
            since_update: 0.0,
            battery: s.robot.battery_start,
            battery_per_mm: s.robot.battery_per_m / 1000.0,
            battery_per_step: s.robot.battery_per_step,
            battery_reserve: s.robot.battery_reserve,
            tick: s.robot.tick_ms / 1000.0,
            sensors: s.sensors.clone(),
            contact: 0,
            rng,
            free_mm: 0.0,
            heading_trig: Memo::EMPTY,
            odom_trig: Memo::EMPTY,
        }
    }

    /// The true pose.
    pub fn pose(&self) -> Pose {
        self.pose
    }

    /// Moves the robot (tests and scripted starts); no collision check.
    pub fn set_pose(&mut self, p: Pose) {
        self.pose = p;
        self.free_mm = 0.0;
    }

    /// Home.
    pub fn home(&self) -> Pose {
        self.home
    }

    /// The battery level.
    pub fn battery(&self) -> f64 {
        self.battery
    }

    /// What the battery sensor reads: the charge above the reserve, as a fraction of the
    /// charge above it (0 at and below the reserve).
    pub fn battery_reading(&self) -> f64 {
        ((self.battery - self.battery_reserve) / (1.0 - self.battery_reserve)).clamp(0.0, 1.0)
    }

    /// Whether the battery is empty. Then the motors have no power: [`World::execute`] and
    /// [`World::step_drive`] move nothing, and an episode ends once the robot is stranded away
    /// from home (docs/decisions/0005-simulator.md).
    pub fn battery_empty(&self) -> bool {
        self.battery <= 0.0
    }

    /// The odometry pose (odometry frame: the start pose is the origin, x along its
    /// heading), mm and rad.
    pub fn odometry(&self) -> (f64, f64, f64) {
        self.odom
    }

    /// The arena extent, mm.
    pub fn size(&self) -> (f64, f64) {
        (self.width, self.height)
    }

    /// The box obstacles, mm.
    pub fn boxes(&self) -> &[[f64; 4]] {
        &self.boxes
    }

    /// The four corners of the body at `p`, given the sine and cosine of its heading.
    fn corners(p: &Pose, (s, c): (f64, f64)) -> [(f64, f64); 4] {
        let (hl, hw) = (BODY_LENGTH_MM / 2.0, BODY_WIDTH_MM / 2.0);
        [(hl, hw), (hl, -hw), (-hl, -hw), (-hl, hw)]
            .map(|(a, b)| (p.x + a * c - b * s, p.y + a * s + b * c))
    }

    /// Whether the body at `p` overlaps a wall, a box or an object.
    pub fn collides(&self, p: &Pose) -> bool {
        let (s, c) = libm::sincos(p.th);
        let corners = Self::corners(p, (s, c));
        if corners
            .iter()
            .any(|&(x, y)| x < 0.0 || y < 0.0 || x > self.width || y > self.height)
        {
            return true;
        }
        if self.boxes.iter().any(|b| rect_overlaps_box(p, &corners, b)) {
            return true;
        }
        self.objects.iter().any(|o| {
            // The object's centre in the body frame, clamped to the body.
            let (dx, dy) = (o.x - p.x, o.y - p.y);
            let (lx, ly) = (dx * c + dy * s, -dx * s + dy * c);
            let qx = lx.clamp(-BODY_LENGTH_MM / 2.0, BODY_LENGTH_MM / 2.0);
            let qy = ly.clamp(-BODY_WIDTH_MM / 2.0, BODY_WIDTH_MM / 2.0);
            (lx - qx).hypot(ly - qy) < o.radius
        })
    }

    /// Advances the odometry by a true increment (`ds` along the heading, `dth`).
    fn odometry_step(&mut self, ds: f64, dth: f64) {
        self.since_update += self.tick;
        if self.mode == OdometryMode::RandomEachUpdate && self.since_update >= ODOMETRY_UPDATE_S {
            self.since_update = 0.0;
            let e = self.max_error;
            let mut draw = || (uniform(&mut self.rng) * 2.0 - 1.0) * e;
            self.odom_error = (draw(), draw(), draw());
        }
        let (ex, ey, eth) = self.odom_error;
        let (x, y, th) = self.odom;
        let th = th + dth * (1.0 + eth);
        self.odom = if stays_put(ds, x, y) {
            (x, y, th)
        } else {
            let (s, c) = self.odom_trig.get(th, libm::sincos);
            (x + ds * c * (1.0 + ex), y + ds * s * (1.0 + ey), th)
        };
    }

    /// One tick of motion at (v mm/s, ω rad/s); false if it would collide (not taken).
    /// The radius of the circle round the robot's centre that holds its body.
    fn body_radius() -> f64 {
        (BODY_LENGTH_MM / 2.0).hypot(BODY_WIDTH_MM / 2.0)
    }

    /// The distance from `p` to the nearest wall, box or object surface, less the body
    /// radius: how far the robot can move in any way (turns included) without touching.
    fn clearance(&self, p: &Pose) -> f64 {
        let mut d = p.x.min(p.y).min(self.width - p.x).min(self.height - p.y);
        for b in &self.boxes {
            let dx = (b[0] - p.x).max(p.x - b[2]).max(0.0);
            let dy = (b[1] - p.y).max(p.y - b[3]).max(0.0);
            d = d.min(dx.hypot(dy));
        }
        for o in &self.objects {
            d = d.min((o.x - p.x).hypot(o.y - p.y) - o.radius);
        }
        d - Self::body_radius()
    }

    fn tick_motion(&mut self, v: f64, w: f64) -> bool {
        let dt = self.tick;
        let (step, turn) = (v * dt, w * dt);
        let th = self.pose.th + turn;
        let mid = self.pose.th + turn / 2.0;
        let (x, y) = (self.pose.x, self.pose.y);
        let (x, y) = if stays_put(step, x, y) {
            (x, y)
        } else {
            let (c, s) = self.heading_trig.get(mid, |a| (libm::cos(a), libm::sin(a)));
            (x + step * c, y + step * s)
        };
        let next = Pose { x, y, th: wrap(th) };
        // The exact test only where the bounding circle may touch something; elsewhere no
        // tick can collide (same trajectory, fewer tests).
        self.free_mm -= step.abs();
        if self.free_mm <= 0.0 {
            if self.collides(&next) {
                return false;
            }
            self.free_mm = self.clearance(&next);
        }
        self.pose = next;
        self.odometry_step(step, turn);
        true
    }

    /// Carries out a motor command: turn in place, then drive, within the P3-AT's limits.
    /// With an empty battery the motors have no power: nothing moves (see
    /// [`World::battery_empty`]).
    pub fn execute(&mut self, cmd: &MotorCommand) -> Executed {
        self.contact = 0;
        let mut out = Executed {
            collided: false,
            driven_mm: 0.0,
            seconds: 0.0,
        };
        if self.battery_empty() {
            return out;
        }
        let dt = self.tick;
        // Turn: trapezoidal profile, stopping on the target angle.
        let target = cmd.turn as f64 / 65536.0 * core::f64::consts::TAU;
        let (mut turned, mut w) = (0.0f64, 0.0f64);
        while out.seconds < COMMAND_TIMEOUT_S {
            let left = target - turned;
            if left.abs() < 1e-4 && w.abs() < ROT_ACCEL * dt {
                break;
            }
            let want = left.signum() * profile_speed(MAX_ROT_SPEED, ROT_ACCEL, left);
            w += (want - w).clamp(-ROT_ACCEL * dt, ROT_ACCEL * dt);
            // Never overshoot the last bit.
            if (w * dt).abs() > left.abs() {
                w = left / dt;
            }
            out.seconds += dt;
            if !self.tick_motion(0.0, w) {
                // The body cannot swing round here: the turn stops, the drive is still tried.
                out.collided = true;
                break;
            }
            turned += w * dt;
        }
        let turn_blocked = out.collided;
        out.collided = false;
        // Drive.
        let distance = cmd.forward_mm as f64;
        let top = (cmd.speed_mm_s as f64).clamp(0.0, MAX_SPEED);
        let (mut driven, mut v) = (0.0f64, 0.0f64);
        while !out.collided && out.seconds < COMMAND_TIMEOUT_S && top > 0.0 {
            let left = distance - driven;
            if left.abs() < 0.5 && v.abs() < DECEL * dt {
                break;
            }
            let want = left.signum() * profile_speed(top, DECEL, left);
            let limit = if want.abs() > v.abs() {
                ACCEL * dt
            } else {
                DECEL * dt
            };
            v += (want - v).clamp(-limit, limit);
            if (v * dt).abs() > left.abs() {
                v = left / dt;
            }
            out.seconds += dt;
            if !self.tick_motion(v, 0.0) {
                out.collided = true;
                break;
            }
            driven += v * dt;
        }
        out.driven_mm = driven.abs();
        out.collided |= turn_blocked;
        if out.collided {
            self.contact = contact::STALL_LEFT
                | contact::STALL_RIGHT
                | if distance < 0.0 {
                    contact::BUMP_REAR
                } else {
                    contact::BUMP_FRONT
                };
        }
        self.battery = (self.battery - out.driven_mm * self.battery_per_mm - self.battery_per_step)
            .clamp(0.0, 1.0);
        out
    }

    /// The physics tick, s.
    pub fn tick_s(&self) -> f64 {
        self.tick
    }

    /// Sets the battery level (fraction, clamped to [0, 1]).
    pub fn set_battery(&mut self, level: f64) {
        self.battery = level.clamp(0.0, 1.0);
    }

    /// Resets the odometry to 0, 0, 0 at the current pose (ARCOS `SETO`). The odometry error
    /// model carries on.
    pub fn reset_odometry(&mut self) {
        self.odom = (0.0, 0.0, 0.0);
    }

    /// One physics tick of a [`Drive`]: its channels' next velocities within its limits, then
    /// the motion. Returns false when the tick would collide: it is not taken, the robot stands
    /// (both velocities 0) and [`Drive::stalled`] is set; a position target ([`Trans::Move`],
    /// [`Rot::Heading`]) is given up (velocity 0), as a blocked command ends in
    /// [`World::execute`], while a velocity target is kept: the robot goes on pushing. The
    /// battery drains per millimetre driven (not per robot step: that is the episode's).
    ///
    /// The position modes follow [`World::execute`]'s profiles tick for tick: a
    /// [`Trans::Move`] at [`Drive::trans_max`] drives as `execute` drives at that speed, a
    /// [`Rot::Heading`] turns as `execute` turns, but to a heading of the odometry frame (the
    /// one a Pioneer's controller steers by), not by an angle of the true pose.
    pub fn step_drive(&mut self, d: &mut Drive) -> bool {
        let dt = self.tick;
        if self.battery_empty() {
            d.v = 0.0;
            d.w = 0.0;
            return true;
        }
        // Translation.
        match &mut d.trans {
            Trans::Velocity(target) => {
                let want = target.clamp(-MAX_SPEED, MAX_SPEED);
                d.v += ramp(d.v, want, d.trans_accel, d.trans_decel, dt);
            }
            Trans::Move { left_mm } => {
                let left = *left_mm;
                if left.abs() < 0.5 && d.v.abs() < d.trans_decel * dt {
                    d.v = 0.0;
                } else {
                    let top = d.trans_max.clamp(0.0, MAX_SPEED);
                    let want = left.signum() * profile_speed(top, d.trans_decel, left);
                    d.v += ramp(d.v, want, d.trans_accel, d.trans_decel, dt);
                    if (d.v * dt).abs() > left.abs() {
                        d.v = left / dt;
                    }
                }
            }
        }
        // Rotation.
        match d.rot {
            Rot::Velocity(target) => {
                let want = target.clamp(-MAX_ROT_SPEED, MAX_ROT_SPEED);
                d.w += ramp(d.w, want, d.rot_accel, d.rot_decel, dt);
            }
            Rot::Heading(target) => {
                let left = wrap(target - self.odom.2);
                if left.abs() < 1e-4 && d.w.abs() < d.rot_accel * dt {
                    d.w = 0.0;
                } else {
                    let top = d.rot_max.clamp(0.0, MAX_ROT_SPEED);
                    let want = left.signum() * profile_speed(top, d.rot_decel, left);
                    d.w += ramp(d.w, want, d.rot_accel, d.rot_decel, dt);
                    if (d.w * dt).abs() > left.abs() {
                        d.w = left / dt;
                    }
                }
            }
        }
        if d.v == 0.0 && d.w == 0.0 {
            return true;
        }
        if !self.tick_motion(d.v, d.w) {
            d.v = 0.0;
            d.w = 0.0;
            d.stalled = true;
            // A position target is given up, as a blocked command ends in `execute`; a
            // velocity target is kept (the robot goes on pushing).
            if matches!(d.trans, Trans::Move { .. }) {
                d.trans = Trans::Velocity(0.0);
            }
            if matches!(d.rot, Rot::Heading(_)) {
                d.rot = Rot::Velocity(0.0);
            }
            return false;
        }
        if let Trans::Move { left_mm } = &mut d.trans {
            *left_mm -= d.v * dt;
        }
        self.battery = (self.battery - (d.v * dt).abs() * self.battery_per_mm).clamp(0.0, 1.0);
        true
    }

    /// Distance along a ray from (x, y) in direction `dir` to the first wall, box or object
    /// (mm; infinity if none).
    pub fn ray(&self, x: f64, y: f64, dir: f64) -> f64 {
        let (dy, dx) = libm::sincos(dir);
        let mut best = f64::INFINITY;
        // Walls.
        if dx > 0.0 {
            best = best.min((self.width - x) / dx);
        } else if dx < 0.0 {
            best = best.min(-x / dx);
        }
        if dy > 0.0 {
            best = best.min((self.height - y) / dy);
        } else if dy < 0.0 {
            best = best.min(-y / dy);
        }
        for b in &self.boxes {
            if let Some(t) = ray_box(x, y, dx, dy, b) {
                best = best.min(t);
            }
        }
        for o in &self.objects {
            if let Some(t) = ray_circle(x, y, dx, dy, o.x, o.y, o.radius) {
                best = best.min(t);
            }
        }
        best.max(0.0)
    }

    fn line_of_sight(&self, x: f64, y: f64, tx: f64, ty: f64) -> bool {
        let d = (tx - x).hypot(ty - y);
        let (dx, dy) = ((tx - x) / d, (ty - y) / d);
        !self
            .boxes
            .iter()
            .any(|b| ray_box(x, y, dx, dy, b).is_some_and(|t| t < d))
    }

    /// The 16 sonar ranges at the current pose, mm.
    pub fn sonar(&mut self) -> [u16; SONARS] {
        let p = self.pose;
        let (s, c) = libm::sincos(p.th);
        let noise = self.sensors.sonar_noise_mm;
        let mut out = [0u16; SONARS];
        for (r, &(sx, sy, deg)) in out.iter_mut().zip(&SONAR_POSES) {
            let (x, y) = (p.x + sx * c - sy * s, p.y + sx * s + sy * c);
            let mut d = self.ray(x, y, p.th + deg.to_radians());
            if noise > 0.0 && d < SONAR_MAX_MM {
                d += noise * gaussian(&mut self.rng);
            }
            *r = d.clamp(SONAR_MIN_MM, SONAR_MAX_MM).round() as u16;
        }
        out
    }

    fn level(&mut self, k: f64, tau_mm: f64, d: f64, noise: f64) -> f64 {
        let mut l = k * libm::exp(-d / tau_mm);
        if noise > 0.0 {
            l += noise * gaussian(&mut self.rng);
        }
        l.clamp(0.0, 1.0)
    }

    /// What the robot senses now.
    pub fn sense(&mut self, seq: u32) -> SensorFrame {
        let mut f = self.sense_virtual(self.pose, seq);
        f.battery = Level::from_fraction(self.battery_reading());
        f.contact = self.contact;
        f.sonar_mm = self.sonar();
        f.odometry = odometry_reading(self.odom);
        f
    }

    /// The virtual sensors of a robot at `p` (world frame): odor, punishment, reward and the
    /// camera's detections, with the scenario's noise; the other fields of the frame are left
    /// at their defaults. [`World::sense`] is this at the true pose plus sonar, odometry,
    /// battery and contact; a host driving a real or remote robot calls it with the pose the
    /// robot reports.
    pub fn sense_virtual(&mut self, p: Pose, seq: u32) -> SensorFrame {
        let mut f = SensorFrame {
            seq,
            ..SensorFrame::default()
        };
        let s = self.sensors.clone();
        let (mut odor, mut pun, mut rew) = ([0.0f64; 2], 0.0f64, 0.0f64);
        for i in 0..self.objects.len() {
            let o = self.objects[i].clone();
            let d = (o.x - p.x).hypot(o.y - p.y);
            if let Some(ch) = o.odor
                && d < o.odor_range
            {
                let l = self.level(s.odor.k, s.odor.tau_m * 1000.0, d, s.odor.noise);
                odor[ch] = odor[ch].max(l);
            }
            if d < o.effect_radius {
                match o.effect {
                    Effect::Punishment => {
                        let l = self.level(
                            s.punishment.k,
                            s.punishment.tau_m * 1000.0,
                            d,
                            s.punishment.noise,
                        );
                        pun = pun.max(l);
                    }
                    Effect::Reward => {
                        let l = self.level(s.reward.k, s.reward.tau_m * 1000.0, d, s.reward.noise);
                        rew = rew.max(l);
                    }
                    Effect::Neutral => {}
                }
            }
            if let Some(features) = o.features
                && d < s.vision_range_m * 1000.0
                && self.line_of_sight(p.x, p.y, o.x, o.y)
            {
                let bearing = wrap(libm::atan2(o.y - p.y, o.x - p.x) - p.th);
                let det = Detection {
                    distance_mm: d.round().min(u16::MAX as f64) as u16,
                    bearing: (bearing / core::f64::consts::TAU * 65536.0).round() as i32 as i16,
                    features,
                };
                // More objects than the frame holds: the nearest are kept (sorted below).
                if f.detections.push(det).is_err() {
                    let far = f
                        .detections
                        .iter()
                        .enumerate()
                        .max_by_key(|(_, x)| x.distance_mm)
                        .map(|(j, x)| (j, x.distance_mm));
                    if let Some((j, dmax)) = far
                        && det.distance_mm < dmax
                    {
                        f.detections[j] = det;
                    }
                }
            }
        }
        f.odor = odor.map(Level::from_fraction);
        f.punishment = Level::from_fraction(pun);
        f.reward = Level::from_fraction(rew);
        f
    }

    /// The true pose in the odometry frame (the frame the brain's estimates are in).
    pub fn true_in_odometry_frame(&self) -> (f64, f64) {
        let (dx, dy) = (self.pose.x - self.home.x, self.pose.y - self.home.y);
        let (s, c) = libm::sincos(self.home.th);
        (dx * c + dy * s, -dx * s + dy * c)
    }

    /// An odometry-frame point in the world frame.
    pub fn odometry_to_world(&self, x: f64, y: f64) -> (f64, f64) {
        let (s, c) = libm::sincos(self.home.th);
        (self.home.x + x * c - y * s, self.home.y + x * s + y * c)
    }
}

/// An odometry pose (mm, mm, rad) as the brain reads it.
fn odometry_reading((x, y, th): (f64, f64, f64)) -> Odometry {
    Odometry {
        x_mm: x.round() as i32,
        y_mm: y.round() as i32,
        heading: ((th.rem_euclid(core::f64::consts::TAU) / core::f64::consts::TAU * 65536.0).round()
            as u32
            & 0xFFFF) as u16,
    }
}

/// Whether the body (corners of an oriented rectangle) overlaps an axis-aligned box
/// (separating axis test).
fn rect_overlaps_box(p: &Pose, corners: &[(f64, f64); 4], b: &[f64; 4]) -> bool {
    // Box axes.
    let (minx, maxx) = corners
        .iter()
        .fold((f64::MAX, f64::MIN), |(a, z), c| (a.min(c.0), z.max(c.0)));
    let (miny, maxy) = corners
        .iter()
        .fold((f64::MAX, f64::MIN), |(a, z), c| (a.min(c.1), z.max(c.1)));
    if maxx < b[0] || minx > b[2] || maxy < b[1] || miny > b[3] {
        return false;
    }
    // Body axes.
    let (s, c) = libm::sincos(p.th);
    let box_corners = [(b[0], b[1]), (b[2], b[1]), (b[2], b[3]), (b[0], b[3])];
    for (ax, ay, half) in [(c, s, BODY_LENGTH_MM / 2.0), (-s, c, BODY_WIDTH_MM / 2.0)] {
        let centre = p.x * ax + p.y * ay;
        let (lo, hi) = box_corners
            .iter()
            .fold((f64::MAX, f64::MIN), |(l, h), &(x, y)| {
                let v = x * ax + y * ay;
                (l.min(v), h.max(v))
            });
        if hi < centre - half || lo > centre + half {
            return false;
        }
    }
    true
}

/// Ray–box intersection distance (slab method), if ahead.
fn ray_box(x: f64, y: f64, dx: f64, dy: f64, b: &[f64; 4]) -> Option<f64> {
    let (mut t0, mut t1) = (0.0f64, f64::INFINITY);
    for (o, d, lo, hi) in [(x, dx, b[0], b[2]), (y, dy, b[1], b[3])] {
        if d.abs() < 1e-12 {
            if o < lo || o > hi {
                return None;
            }
        } else {
            let (a, z) = ((lo - o) / d, (hi - o) / d);
            t0 = t0.max(a.min(z));
            t1 = t1.min(a.max(z));
        }
    }
    (t0 <= t1).then_some(t0)
}

/// Ray–circle intersection distance, if ahead.
fn ray_circle(x: f64, y: f64, dx: f64, dy: f64, cx: f64, cy: f64, r: f64) -> Option<f64> {
    let (fx, fy) = (x - cx, y - cy);
    let b = fx * dx + fy * dy;
    let c = fx * fx + fy * fy - r * r;
    let disc = b * b - c;
    if disc < 0.0 {
        return None;
    }
    let t = -b - libm::sqrt(disc);
    if t >= 0.0 {
        Some(t)
    } else if c < 0.0 {
        Some(0.0)
    } else {
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `x` and the two numbers next to it (by their bits: 0's lower neighbour is a NaN).
    fn neighbours(x: f64) -> [f64; 3] {
        let bits = x.to_bits();
        [
            f64::from_bits(bits.wrapping_sub(1)),
            x,
            f64::from_bits(bits.wrapping_add(1)),
        ]
    }

    #[test]
    fn wrap_gives_the_remainders_bits_for_every_angle() {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(3);
        let mut angles: Vec<f64> = [PI, -PI, TAU, -TAU, 3.0 * PI, 1e-300, 1e300]
            .into_iter()
            .flat_map(neighbours)
            .collect();
        angles.extend([0.0, -0.0, f64::NAN, f64::INFINITY, f64::NEG_INFINITY]);
        angles.extend((0..100_000).map(|_| (uniform(&mut rng) - 0.5) * 8.0 * PI));
        for a in angles {
            assert_eq!(wrap(a).to_bits(), wrap_by_remainder(a).to_bits(), "{a:e}");
        }
    }

    #[test]
    fn the_profile_speed_gives_the_square_roots_bits() {
        let plain = |top: f64, decel: f64, left: f64| top.min(libm::sqrt(2.0 * decel * left.abs()));
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(5);
        let mut cases = Vec::new();
        for top in [
            MAX_SPEED,
            300.0,
            MAX_ROT_SPEED,
            1.0,
            1e-150,
            1e-160,
            1e-320,
            1e200,
        ] {
            for decel in [DECEL, ROT_ACCEL, 1.0, -1.0] {
                // Where the root crosses `top`: |left| = top² / (2 decel), and its neighbours.
                let edge = top * top / (2.0 * decel);
                cases.extend(neighbours(edge).into_iter().map(|left| (top, decel, left)));
                cases.extend((0..20_000).map(|_| {
                    let left = (uniform(&mut rng) - 0.5) * 4.0 * edge.abs().max(1e-300);
                    (top, decel, left)
                }));
            }
        }
        for x in [0.0, -0.0, f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            cases.extend([
                (x, DECEL, 100.0),
                (MAX_SPEED, x, 100.0),
                (MAX_SPEED, DECEL, x),
            ]);
        }
        let cruising = cases
            .iter()
            .filter(|&&(t, d, l)| profile_speed(t, d, l) == t)
            .count();
        for (top, decel, left) in cases {
            assert_eq!(
                profile_speed(top, decel, left).to_bits(),
                plain(top, decel, left).to_bits(),
                "top {top:e}, decel {decel:e}, left {left:e}"
            );
        }
        assert!(cruising > 100_000, "{cruising} cases at the top speed");
    }

    #[test]
    fn a_memo_gives_the_functions_value_for_every_angle() {
        let mut memo = Memo::EMPTY;
        for a in [0.5, 0.5, -0.0, 0.0, 0.5, f64::NAN, 2.0, 2.0] {
            let (s, c) = memo.get(a, libm::sincos);
            let (ws, wc) = libm::sincos(a);
            assert_eq!(
                (s.to_bits(), c.to_bits()),
                (ws.to_bits(), wc.to_bits()),
                "{a}"
            );
        }
    }
}
