//! How the configuration structs are written in files (feature `serde`): scenario files set
//! model parameters through these, and a run's resolved configuration lists them all.
//!
//! Most fields are written as they are. Three kinds need a rule of their own, used through
//! `#[serde(with = …)]`:
//! - [`array`](mod@array) and [`matrix`]: `[T; N]` and `[[f64; N]; N]` for any `N` (serde implements
//!   arrays only for fixed lengths), as a list and a list of rows; a wrong length is an error
//!   that says which length was expected;
//! - [`degrees`]: a binary angle (`u16`, a full turn is 65536) as degrees, the unit a reader
//!   writes; degrees convert to the nearest binary angle.

use core::fmt;

use serde::de::{Error, Expected};
use serde::{Deserialize, Deserializer, Serialize, Serializer};

/// "`N` values" (or "`N` rows of `N` values") for a length error.
struct Length {
    n: usize,
    rows: bool,
}

impl Expected for Length {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.rows {
            write!(f, "{0} rows of {0} values", self.n)
        } else {
            write!(f, "{} values", self.n)
        }
    }
}

/// `[T; N]` as a list of exactly `N` values.
pub mod array {
    use super::*;

    /// Writes the array as a list.
    pub fn serialize<S: Serializer, T: Serialize, const N: usize>(
        a: &[T; N],
        s: S,
    ) -> Result<S::Ok, S::Error> {
        s.collect_seq(a.iter())
    }

    /// Reads a list of exactly `N` values.
    pub fn deserialize<'de, D, T, const N: usize>(d: D) -> Result<[T; N], D::Error>
    where
        D: Deserializer<'de>,
        T: Deserialize<'de> + Copy + Default,
    {
        let v = heapless::Vec::<T, N>::deserialize(d)
            .map_err(|_| D::Error::custom(format_args!("expected a list of {N} values")))?;
        if v.len() != N {
            return Err(D::Error::invalid_length(
                v.len(),
                &Length { n: N, rows: false },
            ));
        }
        let mut a = [T::default(); N];
        a.copy_from_slice(&v);
        Ok(a)
    }
}

/// `[[f64; N]; N]` as a list of `N` rows of `N` values.
pub mod matrix {
    use super::*;

    /// Writes the matrix row by row.
    pub fn serialize<S: Serializer, const N: usize>(
        m: &[[f64; N]; N],
        s: S,
    ) -> Result<S::Ok, S::Error> {
        s.collect_seq(m.iter().map(|row| &row[..]))
    }

    /// Reads exactly `N` rows of exactly `N` values.
    pub fn deserialize<'de, D: Deserializer<'de>, const N: usize>(
        d: D,
    ) -> Result<[[f64; N]; N], D::Error> {
        let expected = Length { n: N, rows: true };
        let rows = heapless::Vec::<heapless::Vec<f64, N>, N>::deserialize(d).map_err(|_| {
            D::Error::custom(format_args!("expected a matrix of {N} rows of {N} numbers"))
        })?;
        if rows.len() != N {
            return Err(D::Error::invalid_length(rows.len(), &expected));
        }
        let mut m = [[0.0; N]; N];
        for (to, from) in m.iter_mut().zip(&rows) {
            if from.len() != N {
                return Err(D::Error::invalid_length(from.len(), &expected));
            }
            to.copy_from_slice(from);
        }
        Ok(m)
    }
}

/// A binary angle (`u16`: 65536 is a full turn) written in degrees, from 0 to just below 360.
pub mod degrees {
    use super::*;

    /// Binary-angle units per degree.
    const PER_DEGREE: f64 = 65536.0 / 360.0;

    /// The binary angle in degrees (exact: a binary angle is a multiple of 360 / 65536°).
    pub fn serialize<S: Serializer>(a: &u16, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_f64(f64::from(*a) / PER_DEGREE)
    }

    /// The nearest binary angle to a number of degrees in `[0, 360)`.
    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<u16, D::Error> {
        let deg = f64::deserialize(d)?;
        from_degrees(deg).ok_or_else(|| {
            D::Error::custom(format_args!(
                "{deg} is not an angle from 0 to 359.99 degrees"
            ))
        })
    }

    /// `deg` as the nearest binary angle, if `deg` lies in `[0, 360)` and does not round to a
    /// full turn.
    pub fn from_degrees(deg: f64) -> Option<u16> {
        let units = deg * PER_DEGREE;
        // `contains` is false for NaN too.
        if !(0.0..65535.5).contains(&units) {
            return None;
        }
        // Round half up (no `f64::round` without std); in range by the test above.
        Some((units + 0.5) as u16)
    }
}

#[cfg(test)]
mod tests {
    use super::degrees::from_degrees;

    #[test]
    fn degrees_convert_to_the_nearest_binary_angle() {
        assert_eq!(from_degrees(0.0), Some(0));
        assert_eq!(from_degrees(90.0), Some(16384));
        assert_eq!(from_degrees(120.0), Some(21845));
        assert_eq!(from_degrees(359.99), Some(65534));
        assert_eq!(from_degrees(360.0), None);
        assert_eq!(from_degrees(-1.0), None);
        assert_eq!(from_degrees(f64::NAN), None);
        // Every binary angle survives the way through degrees.
        for a in 0..=u16::MAX {
            assert_eq!(from_degrees(f64::from(a) * 360.0 / 65536.0), Some(a));
        }
    }

    #[test]
    fn whole_degrees_in_code_are_the_files_degrees() {
        // A default written `degrees(d)` is what a file's `d` reads as, bit for bit.
        for d in 0..360u16 {
            assert_eq!(
                Some(crate::behavior::degrees(d)),
                from_degrees(f64::from(d)),
                "{d}°"
            );
        }
    }
}
