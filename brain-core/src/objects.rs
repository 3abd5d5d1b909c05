//! The paper's visual objects (Fig. 6): T shapes in blue and green, upright and inverted.
//!
//! The paper gives their kinds, not their measures \[R\]: each T is 500 mm wide and 600 mm high,
//! made of two 150 mm bars (area 1425 cm²). Both stand vertical (orientation 90°); an upright
//! T carries its bar on top, so its centre of gravity is high (383 mm), an inverted T low
//! (218 mm). Hue: blue 240°, green 120°. These are the defaults the presets and the simulator's
//! scenarios share; a scenario may describe other objects.

use crate::io::VisualFeatures;

const fn t_shape(hue_deg: u16, cog_height_mm: u16) -> VisualFeatures {
    VisualFeatures {
        hue_deg,
        orientation_deg: 90,
        size_cm2: 1425,
        cog_height_mm,
        wideness_mm: 500,
        height_mm: 600,
    }
}

/// Hue of the blue objects, degrees.
pub const BLUE: u16 = 240;
/// Hue of the green objects, degrees.
pub const GREEN: u16 = 120;
/// Centre-of-gravity height of an upright T, mm.
pub const UPRIGHT_COG_MM: u16 = 383;
/// Centre-of-gravity height of an inverted T, mm.
pub const INVERTED_COG_MM: u16 = 218;

/// Fig. 6(a): blue inverted T.
pub const BLUE_INVERTED_T: VisualFeatures = t_shape(BLUE, INVERTED_COG_MM);
/// Fig. 6(b): green upright T.
pub const GREEN_T: VisualFeatures = t_shape(GREEN, UPRIGHT_COG_MM);
/// Fig. 6(c): blue upright T.
pub const BLUE_T: VisualFeatures = t_shape(BLUE, UPRIGHT_COG_MM);
/// Fig. 6(d): green inverted T.
pub const GREEN_INVERTED_T: VisualFeatures = t_shape(GREEN, INVERTED_COG_MM);
