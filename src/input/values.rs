//! Values a study file and the command line both give, each checked by one rule: the
//! band on the eigenvalues of J_nᵀJ_n and the characteristic length. Callers say where
//! the value came from (`metrics.band`, `--band`); the error says what is wrong.

use crate::metrics::Band;
use crate::units::mm;

/// A band or length that breaks its rule. The text completes a sentence that starts with
/// the value's name.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum ValueError {
    #[error("needs 0 < low < high")]
    Band,
    #[error("must be a positive length in mm")]
    Length,
}

/// The band `[low, high]`: both finite, 0 < low < high.
pub fn band(low: f64, high: f64) -> Result<Band, ValueError> {
    // Written so that NaN fails too.
    if low > 0.0 && low < high && high.is_finite() {
        Ok(Band { low, high })
    } else {
        Err(ValueError::Band)
    }
}

/// The characteristic length L of the normalisation, given in mm: finite and positive.
/// Returns it in m.
pub fn length(millimetres: f64) -> Result<f64, ValueError> {
    if millimetres > 0.0 && millimetres.is_finite() {
        Ok(mm(millimetres))
    } else {
        Err(ValueError::Length)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_band_needs_finite_ordered_positive_bounds() {
        assert_eq!(
            band(1.0 / 9.0, 9.0),
            Ok(Band {
                low: 1.0 / 9.0,
                high: 9.0
            })
        );
        for (low, high) in [
            (0.0, 9.0),
            (-1.0, 9.0),
            (2.0, 2.0),
            (9.0, 0.5),
            (f64::NAN, 9.0),
            (0.5, f64::NAN),
            (0.5, f64::INFINITY),
        ] {
            assert_eq!(band(low, high), Err(ValueError::Band), "[{low}, {high}]");
        }
    }

    #[test]
    fn a_length_is_finite_and_positive_and_comes_back_in_metres() {
        assert_eq!(length(250.0), Ok(mm(250.0)));
        for bad in [0.0, -3.0, f64::NAN, f64::INFINITY] {
            assert_eq!(length(bad), Err(ValueError::Length), "{bad}");
        }
    }
}
