//! Ellipsoid body: polar path integration, the home vector and a long-term memory of targets
//! (MODEL.md §11, the paper's §IV.C and §V).
//!
//! Home is the origin; `r` is the robot's distance from home and `ν` its angular position.
//! For an odometry increment of length `s` along heading `φ`, with `δ = φ − ν`:
//!
//! ```text
//! r' = sqrt(r² + s² + 2 r s cos δ)
//! ν' = ν + atan2(s sin δ, r + s cos δ)
//! ```
//! computed as the polar form of `(r + s cos δ, s sin δ)` ([`Scalar::polar`]), the same
//! equations without the cancellation of `r² + s² + …` near home. Angles are 32-bit binary
//! angles (wrapping: every quadrant and the ±180° seam need no special case). The home
//! direction is `ν + 180°`.
//!
//! Lengths are counted in units of [`UNIT_MM`] = 8 mm: a power-of-two fraction of the
//! millimetre makes every odometry increment exact in 16.16 fixed point (metres would round
//! 333 mm to the nearest 15 µm on *every* step, a bias that grows linearly along a straight
//! line), with a range of ±262 m and a resolution of 0.12 µm.
//!
//! Long-term memory [P: the paper's extension]: on recognising a target the body stores the
//! target's estimated position — the robot's own estimate plus the sighting's distance along
//! its bearing — and at the end reports every stored target as x, y from home.

use heapless::Vec;

use crate::io::Odometry;
use crate::scalar::Scalar;
use crate::trig::BinAngle;

/// Targets the long-term memory holds.
pub const EB_TARGETS: usize = 4;

/// The ellipsoid body's unit of length, mm.
pub const UNIT_MM: i64 = 8;

/// A length in mm in EB units (exact for |mm| < 262,144; saturates beyond).
#[inline]
pub fn from_mm<S: Scalar>(mm: i32) -> S {
    let q = (mm as i64 * (1 << 16) / UNIT_MM).clamp(i32::MIN as i64, i32::MAX as i64);
    S::from_q16(q as i32)
}

/// A length in EB units in mm, rounded to nearest (saturating).
#[inline]
pub fn to_mm<S: Scalar>(x: S) -> i32 {
    let q = x.to_q16() as i64 * UNIT_MM;
    ((q + (1 << 15)) >> 16) as i32
}

/// The x, y estimate of a target from home, mm.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct TargetReport {
    /// Which configured target template it matched.
    pub template: u8,
    /// x from home, mm (the odometry frame's axes).
    pub x_mm: i32,
    /// y from home, mm.
    pub y_mm: i32,
}

/// The ellipsoid body's estimate of where the robot is.
#[derive(Clone, Debug, PartialEq)]
pub struct EllipsoidBody<S: Scalar> {
    r: S,
    nu: BinAngle,
    last: Option<Odometry>,
    targets: Vec<TargetReport, EB_TARGETS>,
}

/// A `u16` binary angle as a 32-bit one.
#[inline]
pub fn widen(a: u16) -> BinAngle {
    (a as u32) << 16
}

impl<S: Scalar> Default for EllipsoidBody<S> {
    fn default() -> Self {
        Self::new()
    }
}

impl<S: Scalar> EllipsoidBody<S> {
    /// At home (r = 0), before the first odometry reading.
    pub fn new() -> Self {
        EllipsoidBody {
            r: S::ZERO,
            nu: 0,
            last: None,
            targets: Vec::new(),
        }
    }

    /// Distance from home, in EB units ([`UNIT_MM`]).
    pub fn r(&self) -> S {
        self.r
    }

    /// Distance from home, mm.
    pub fn r_mm(&self) -> i32 {
        to_mm(self.r)
    }

    /// Angular position, binary angle.
    pub fn nu(&self) -> BinAngle {
        self.nu
    }

    /// Direction of home from the robot, binary angle (ν + 180°).
    pub fn home_direction(&self) -> BinAngle {
        self.nu.wrapping_add(1 << 31)
    }

    /// The estimated position as x, y from home, in EB units.
    pub fn position(&self) -> (S, S) {
        S::from_polar(self.r, self.nu)
    }

    /// One path-integration step: an increment of `s` (EB units) along heading `phi`.
    pub fn integrate(&mut self, s: S, phi: BinAngle) {
        let (along, across) = S::from_polar(s, phi.wrapping_sub(self.nu));
        let (d_nu, r) = S::polar(self.r + along, across);
        self.nu = self.nu.wrapping_add(d_nu);
        self.r = r;
    }

    /// Integrates the increment from the previous odometry pose to `pose` (the first pose
    /// only sets the reference). The increment's direction is that of the motion.
    pub fn update(&mut self, pose: &Odometry) {
        if let Some(last) = self.last {
            let dx = from_mm(pose.x_mm.wrapping_sub(last.x_mm));
            let dy = from_mm(pose.y_mm.wrapping_sub(last.y_mm));
            let (phi, s) = S::polar(dx, dy);
            if s > S::ZERO {
                self.integrate(s, phi);
            }
        }
        self.last = Some(*pose);
    }

    /// Stores a recognised target seen `distance_mm` away at `bearing` while the robot heads
    /// `heading`; a target already stored for the same template keeps its first estimate.
    /// Returns whether it was stored.
    pub fn store_target(
        &mut self,
        template: u8,
        heading: BinAngle,
        distance_mm: u16,
        bearing: BinAngle,
    ) -> bool {
        if self.targets.iter().any(|t| t.template == template) {
            return false;
        }
        let (x, y) = self.position();
        let (dx, dy) = S::from_polar(from_mm(distance_mm as i32), heading.wrapping_add(bearing));
        let report = TargetReport {
            template,
            x_mm: to_mm(x + dx),
            y_mm: to_mm(y + dy),
        };
        self.targets.push(report).is_ok()
    }

    /// The stored targets.
    pub fn targets(&self) -> &[TargetReport] {
        &self.targets
    }

    /// Feeds the state to `f` and `g` (for state digests).
    pub fn for_each_state(&self, mut f: impl FnMut(S), mut g: impl FnMut(u64)) {
        f(self.r);
        g(self.nu as u64);
        match self.last {
            Some(p) => {
                g(p.x_mm as u32 as u64);
                g(p.y_mm as u32 as u64);
                g(p.heading as u64);
            }
            None => g(u64::MAX),
        }
        for t in &self.targets {
            g(t.template as u64);
            g(t.x_mm as u32 as u64);
            g(t.y_mm as u32 as u64);
        }
    }
}
