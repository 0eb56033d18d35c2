//! Units at the edges. Everything inside hexamap is SI (m, rad, kg, N, N·m, s);
//! study files, CSV columns and printed reports use mm and degrees.

/// Metres per millimetre.
pub const M_PER_MM: f64 = 1e-3;

/// Millimetres to metres.
pub fn mm(value_mm: f64) -> f64 {
    value_mm * M_PER_MM
}

/// Metres to millimetres.
pub fn to_mm(value_m: f64) -> f64 {
    value_m / M_PER_MM
}

/// Degrees to radians.
pub fn deg(value_deg: f64) -> f64 {
    value_deg.to_radians()
}

/// Radians to degrees.
pub fn to_deg(value_rad: f64) -> f64 {
    value_rad.to_degrees()
}

/// Decimals kept by [`written_mm`] and [`written_deg`]: 1 nm, 1e-9°.
const MM_RESOLUTION: f64 = 1e6;
const DEG_RESOLUTION: f64 = 1e9;

/// The edge value (mm or deg) to write for an SI value: the round one when it loads back
/// to the same bits, the plain conversion otherwise. −0.33 m is `-330`, not the
/// `-330.00000000000006` that m → mm rounding can give, and what is written always loads
/// back to the value evaluated.
fn written(si: f64, to_edge: fn(f64) -> f64, from_edge: fn(f64) -> f64, resolution: f64) -> f64 {
    let plain = to_edge(si);
    let round = nearest_round(plain, resolution);
    if round != plain && round.is_finite() && from_edge(round) == si {
        round
    } else {
        plain
    }
}

/// The multiple of 1/`resolution` nearest to `value` (correctly rounded: an integer over
/// an exact power of ten).
fn nearest_round(value: f64, resolution: f64) -> f64 {
    (value * resolution).round() / resolution
}

/// An SI value in edge units: millimetres (positions) or degrees (angles).
pub fn edge(si: f64, millimetres: bool) -> f64 {
    if millimetres { to_mm(si) } else { to_deg(si) }
}

/// Metres to the millimetres written in maps and reports ([`written`]).
pub fn written_mm(value_m: f64) -> f64 {
    written(value_m, to_mm, mm, MM_RESOLUTION)
}

/// Radians to the degrees written in maps and reports ([`written`]).
pub fn written_deg(value_rad: f64) -> f64 {
    written(value_rad, to_deg, deg, DEG_RESOLUTION)
}

/// Floating-point noise of `from + k·step` and of the unit conversion, relative to the
/// largest magnitude involved: a few rounding errors. An arbitrary value lies this close
/// to a round one (1 nm, 1e-9°) about once in a million.
const NOISE: f64 = 8.0 * f64::EPSILON;

/// A computed SI value (a grid point, `from + k·step`) moved to the SI image of the round
/// edge value it stands for, when it is off that only by floating-point noise ([`NOISE`]
/// of `scale`, the axis' largest magnitude in edge units). Then −860 mm + 53·10 mm
/// is exactly `mm(-330.0)`, and written as `-330`.
pub fn snapped(si: f64, millimetres: bool, scale: f64) -> f64 {
    let resolution = if millimetres {
        MM_RESOLUTION
    } else {
        DEG_RESOLUTION
    };
    let plain = edge(si, millimetres);
    let round = nearest_round(plain, resolution);
    if !round.is_finite() || (round - plain).abs() > NOISE * scale.abs().max(1.0) {
        si
    } else if millimetres {
        mm(round)
    } else {
        deg(round)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_values_are_written_round_and_load_back() {
        // Every whole and tenth of a millimetre from -2000 to 2000, and tenths of a degree.
        for k in -20_000i32..=20_000 {
            let v = k as f64 / 10.0;
            assert_eq!(written_mm(mm(v)), v, "{v} mm");
            if k.abs() <= 3600 {
                assert_eq!(written_deg(deg(v)), v, "{v} deg");
            }
        }
        // Some of them would not come back round by the plain conversion.
        assert!((-2000..=2000).any(|v| to_mm(mm(v as f64)) != v as f64));
        // A value that is not round is written as it converts, and loads back.
        for si in [0.123456789012345, -1.0e-7 / 3.0, std::f64::consts::PI] {
            assert_eq!(written_mm(si), to_mm(si));
            assert_eq!(written_deg(si), to_deg(si));
        }
    }

    #[test]
    fn grid_noise_snaps_to_the_round_value_and_nothing_else_moves() {
        let noisy = mm(-860.0) + 53.0 * mm(10.0);
        assert_ne!(noisy, mm(-330.0));
        assert_eq!(snapped(noisy, true, 860.0), mm(-330.0));
        assert_eq!(written_mm(snapped(noisy, true, 860.0)), -330.0);
        // Near zero, the noise is relative to the axis, not to the value.
        let near_zero = mm(-250.0) + 25.0 * mm(10.0);
        assert_eq!(written_mm(snapped(near_zero, true, 250.0)), 0.0);
        let tilt = deg(-24.0) + 20.0 * deg(1.2);
        assert_eq!(written_deg(snapped(tilt, false, 24.0)), 0.0);
        // A point between round values stays where it is.
        let third = mm(100.0 / 3.0);
        assert_eq!(snapped(third, true, 500.0), third);
    }
}
