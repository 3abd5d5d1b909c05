//! Protocerebral bridge: object detection and distance estimation (MODEL.md §9).
//!
//! Of the camera's detections, those closer than the visual range are *detected*; an object in
//! front (|bearing| < 90° \[R\]) is attractive, one behind is repulsive \[P\]. The bridge reports
//! the nearest detected object and, separately, the nearest attractive one.

use crate::io::{Detection, SensorFrame};

/// Protocerebral-bridge parameters.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(deny_unknown_fields)
)]
pub struct PbConfig {
    /// Visual range, mm [P: 4 m in the FB test, 2.5 m in the rescue run].
    pub range_mm: u16,
    /// Half-width of the attractive frontal sector, binary angle [R: 90° = 16384];
    /// `front_half_angle_deg` in files.
    #[cfg_attr(
        feature = "serde",
        serde(rename = "front_half_angle_deg", with = "crate::config_serde::degrees")
    )]
    pub front_half_angle: u16,
}

impl PbConfig {
    /// The defaults: the values in the fields' documentation.
    pub const DEFAULT: PbConfig = PbConfig {
        range_mm: 4000,
        front_half_angle: 16_384,
    };
}

impl Default for PbConfig {
    fn default() -> Self {
        Self::DEFAULT
    }
}

/// One detected object, as the bridge passes it on.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Sighting {
    /// Index in the frame's detection list.
    pub index: usize,
    /// Distance, mm.
    pub distance_mm: u16,
    /// Bearing, binary angle (+ = left).
    pub bearing: i16,
    /// In front (attractive) or behind (repulsive).
    pub attractive: bool,
}

/// What the bridge reports for one frame.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct PbOutput {
    /// The nearest object within range.
    pub nearest: Option<Sighting>,
    /// The nearest object within range and in front.
    pub nearest_attractive: Option<Sighting>,
    /// How many objects are within range.
    pub detected: u8,
}

/// The protocerebral bridge (stateless).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ProtocerebralBridge {
    cfg: PbConfig,
}

impl ProtocerebralBridge {
    /// A bridge with the given parameters.
    pub fn new(cfg: &PbConfig) -> Self {
        ProtocerebralBridge { cfg: *cfg }
    }

    /// Whether a detection is within the visual range.
    pub fn in_range(&self, d: &Detection) -> bool {
        d.distance_mm < self.cfg.range_mm
    }

    /// Whether a bearing lies in the attractive frontal sector.
    pub fn in_front(&self, bearing: i16) -> bool {
        bearing.unsigned_abs() < self.cfg.front_half_angle
    }

    /// Classifies the frame's detections.
    pub fn sense(&self, frame: &SensorFrame) -> PbOutput {
        let mut out = PbOutput::default();
        for (index, d) in frame.detections.iter().enumerate() {
            if !self.in_range(d) {
                continue;
            }
            out.detected = out.detected.saturating_add(1);
            let s = Sighting {
                index,
                distance_mm: d.distance_mm,
                bearing: d.bearing,
                attractive: self.in_front(d.bearing),
            };
            if out.nearest.is_none_or(|n| s.distance_mm < n.distance_mm) {
                out.nearest = Some(s);
            }
            if s.attractive
                && out
                    .nearest_attractive
                    .is_none_or(|n| s.distance_mm < n.distance_mm)
            {
                out.nearest_attractive = Some(s);
            }
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::io::Detection;

    fn det(distance_mm: u16, bearing_deg: i32) -> Detection {
        Detection {
            distance_mm,
            bearing: (bearing_deg * 65536 / 360) as i16,
            ..Detection::default()
        }
    }

    #[test]
    fn front_attracts_back_repels_out_of_range_is_unseen() {
        let pb = ProtocerebralBridge::new(&PbConfig::default());
        let mut f = SensorFrame::default();
        for d in [det(3000, 10), det(1500, 170), det(4500, 0), det(2500, -89)] {
            f.detections.push(d).unwrap();
        }
        let out = pb.sense(&f);
        assert_eq!(out.detected, 3);
        let nearest = out.nearest.unwrap();
        assert_eq!((nearest.index, nearest.attractive), (1, false));
        let attractive = out.nearest_attractive.unwrap();
        assert_eq!((attractive.index, attractive.attractive), (3, true));
        assert!(!pb.in_front(i16::MIN));
        assert!(pb.in_front(0));
    }
}
