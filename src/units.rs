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

/// SI per edge unit: what [`mm`] and [`deg`] multiply by (`to_radians` multiplies by
/// the f64 `PI / 180`).
fn factor(millimetres: bool) -> f64 {
    if millimetres {
        M_PER_MM
    } else {
        std::f64::consts::PI / 180.0
    }
}

/// The f64 edge value (mm or deg) to write for an SI value when one loads back to the
/// same bits through `from_edge` (`x · factor`): the round one (1 nm, 1e-9°) when it
/// does, else the plain conversion when it does, else the neighbour of the plain
/// conversion (a few ulps away) with the shortest decimal that does. −0.33 m is `-330`,
/// not the `-330.00000000000006` that m → mm rounding can give. `None` when no f64 loads
/// back: a product by `factor` skips some f64 values (about 9 % of angles and 2 % of
/// lengths), which only a longer decimal reaches ([`edge_text`]).
fn exact_edge(si: f64, millimetres: bool) -> Option<f64> {
    let from_edge = |v: f64| v * factor(millimetres);
    let to_edge = if millimetres { to_mm } else { to_deg };
    let resolution = if millimetres {
        MM_RESOLUTION
    } else {
        DEG_RESOLUTION
    };
    let plain = to_edge(si);
    if !plain.is_finite() {
        return Some(plain);
    }
    let round = nearest_round(plain, resolution);
    if round != plain && round.is_finite() && from_edge(round) == si {
        return Some(round);
    }
    if from_edge(plain) == si {
        return Some(plain);
    }
    let mut best: Option<(usize, f64)> = None;
    let (mut up, mut down) = (plain, plain);
    for _ in 0..4 {
        up = up.next_up();
        down = down.next_down();
        for candidate in [down, up] {
            if from_edge(candidate) == si {
                let len = zmij::Buffer::new().format_finite(candidate).len();
                if best.is_none_or(|(shortest, _)| len < shortest) {
                    best = Some((len, candidate));
                }
            }
        }
    }
    best.map(|(_, v)| v)
}

/// The edge value (mm or deg) to write for an SI value, as an f64: the one whose
/// decimal ([`edge_text`]) a float parser reads, so CSV, HDF5 and JSON give the same
/// number.
fn written(si: f64, millimetres: bool) -> f64 {
    // A thread's last values, direct-mapped on the bits: writers ask for each pose's
    // coordinates, a grid repeats a few values, and a value with no exact short
    // decimal takes a long expansion.
    thread_local! {
        static LAST: std::cell::RefCell<Vec<(u64, bool, f64)>> =
            std::cell::RefCell::new(vec![(0, false, f64::NAN); WRITTEN_SLOTS]);
    }
    let bits = si.to_bits();
    let slot = slot_of(bits, millimetres, WRITTEN_SLOTS);
    let hit = LAST.with_borrow(|last| {
        let (b, mm, v) = last[slot];
        (b == bits && mm == millimetres && !v.is_nan()).then_some(v)
    });
    if let Some(v) = hit {
        return v;
    }
    let v = match exact_edge(si, millimetres) {
        Some(v) => v,
        None => edge_text(si, millimetres)
            .parse()
            .unwrap_or_else(|_| edge(si, millimetres)),
    };
    LAST.with_borrow_mut(|last| last[slot] = (bits, millimetres, v));
    v
}

const WRITTEN_SLOTS: usize = 256;

/// The slot of a value in a direct-mapped memo of `slots` (a power of two up to 4096)
/// entries: the top bits of a Fibonacci hash of its bits and unit.
fn slot_of(bits: u64, millimetres: bool, slots: usize) -> usize {
    let hash = (bits ^ u64::from(millimetres)).wrapping_mul(0x9E37_79B9_7F4A_7C15);
    (hash >> 52) as usize % slots
}

/// The decimal text of an SI value in edge units (mm or deg) that [`read_edge`] (the
/// list sampler's reader) loads back to exactly `si`: the shortest decimal of the f64 of
/// [`exact_edge`] when there is one (`-330`, `12.5`, `0.1`, written as `-330.0` …);
/// else the shortest decimal of 18 to 30 significant digits that does (a value between
/// two f64 edge values, which a float parser reads as the nearer one).
pub fn edge_text(si: f64, millimetres: bool) -> String {
    if let Some(v) = exact_edge(si, millimetres) {
        return zmij::Buffer::new().format(v).to_string();
    }
    long_edge_text(si, millimetres).unwrap_or_else(|| {
        zmij::Buffer::new()
            .format(edge(si, millimetres))
            .to_string()
    })
}

/// Appends [`edge_text`] of `si` to `out`, cheaply in the common case.
pub fn push_edge_text(out: &mut Vec<u8>, si: f64, millimetres: bool) {
    match exact_edge(si, millimetres) {
        Some(v) if v.is_finite() => {
            out.extend_from_slice(zmij::Buffer::new().format_finite(v).as_bytes())
        }
        _ => out.extend_from_slice(edge_text(si, millimetres).as_bytes()),
    }
}

/// [`push_edge_text`] with the last texts remembered: a grid repeats each coordinate's
/// few values row after row, and finding a value's exact text can take a long decimal
/// expansion. Direct-mapped on the value's bits; a text longer than a slot is not kept.
pub struct EdgeTexts {
    slots: Vec<EdgeSlot>,
}

#[derive(Clone, Copy)]
struct EdgeSlot {
    /// The SI value's bits, and whether it is a length; `None` when empty.
    key: Option<(u64, bool)>,
    len: u8,
    text: [u8; EDGE_SLOT_BYTES],
}

const EDGE_SLOTS: usize = 512;
const EDGE_SLOT_BYTES: usize = 40;

impl Default for EdgeTexts {
    fn default() -> Self {
        let empty = EdgeSlot {
            key: None,
            len: 0,
            text: [0; EDGE_SLOT_BYTES],
        };
        EdgeTexts {
            slots: vec![empty; EDGE_SLOTS],
        }
    }
}

impl EdgeTexts {
    /// Appends [`edge_text`] of `si` to `out` (the same bytes as [`push_edge_text`]).
    pub fn push(&mut self, out: &mut Vec<u8>, si: f64, millimetres: bool) {
        let bits = si.to_bits();
        let slot = &mut self.slots[slot_of(bits, millimetres, EDGE_SLOTS)];
        if slot.key == Some((bits, millimetres)) {
            out.extend_from_slice(&slot.text[..usize::from(slot.len)]);
            return;
        }
        let start = out.len();
        push_edge_text(out, si, millimetres);
        let text = &out[start..];
        if text.len() <= EDGE_SLOT_BYTES {
            slot.key = Some((bits, millimetres));
            slot.len = text.len() as u8;
            slot.text[..text.len()].copy_from_slice(text);
        }
    }
}

/// Significant digits up to which a decimal is read as an f64 then converted (as
/// every value of a study file is): the shortest decimal of any f64 has at most 17.
const PLAIN_DIGITS: u32 = 17;

/// Significant digits kept of a decimal read at high precision (more are cut).
const LONG_DIGITS: u32 = 30;

/// A decimal as `(negative, mantissa, exponent)`: the value is ±mantissa · 10^exponent,
/// the mantissa without trailing zeros and cut to [`LONG_DIGITS`] digits, and the count
/// of its significant digits before the cut. `None` if `text` is not a plain decimal
/// (`1.5`, `-2e-3`, `.5`).
fn decimal(text: &str) -> Option<(bool, i128, i32, u32)> {
    let text = text.trim();
    let (negative, rest) = match text.as_bytes().first()? {
        b'-' => (true, &text[1..]),
        b'+' => (false, &text[1..]),
        _ => (false, text),
    };
    let (number, exponent) = match rest.find(['e', 'E']) {
        Some(k) => (&rest[..k], rest[k + 1..].parse::<i32>().ok()?),
        None => (rest, 0),
    };
    let (whole, fraction) = number.split_once('.').unwrap_or((number, ""));
    if whole.is_empty() && fraction.is_empty() {
        return None;
    }
    let digits = whole.bytes().chain(fraction.bytes());
    let mut mantissa: i128 = 0;
    let mut exponent = exponent.checked_sub(i32::try_from(fraction.len()).ok()?)?;
    let (mut kept, mut significant, mut zeros) = (0u32, 0u32, 0u32);
    for b in digits {
        if !b.is_ascii_digit() {
            return None;
        }
        let d = i128::from(b - b'0');
        if significant == 0 && d == 0 {
            continue;
        }
        significant += 1;
        if kept < LONG_DIGITS {
            mantissa = mantissa * 10 + d;
            kept += 1;
        } else {
            exponent += 1;
        }
        zeros = if d == 0 { zeros + 1 } else { 0 };
    }
    while mantissa != 0 && mantissa % 10 == 0 {
        mantissa /= 10;
        exponent += 1;
    }
    Some((
        negative,
        mantissa,
        exponent,
        significant.saturating_sub(zeros),
    ))
}

/// `a` at exponent `to` (≤ its own): `a · 10^(from − to)`, `None` on overflow.
fn rescale(a: i128, from: i32, to: i32) -> Option<i128> {
    let shift = u32::try_from(from - to).ok()?;
    10i128.checked_pow(shift).and_then(|p| a.checked_mul(p))
}

/// The exact value of `text` minus `near` (an f64 close to it), as an f64.
fn residual(text: &str, near: f64) -> Option<f64> {
    let (neg_t, m_t, e_t, _) = decimal(text)?;
    let (neg_n, m_n, e_n, _) = decimal(&format!("{near:.29e}"))?;
    let to = e_t.min(e_n);
    let t = rescale(if neg_t { -m_t } else { m_t }, e_t, to)?;
    let n = rescale(if neg_n { -m_n } else { m_n }, e_n, to)?;
    format!("{}e{to}", t - n).parse().ok()
}

/// Reads a decimal in edge units (mm when `millimetres`, else degrees) to SI: as an
/// f64 converted by [`mm`] or [`deg`] when it has at most 17 significant digits (every
/// value a user types, and the shortest decimal of every f64); a longer one (written by
/// [`edge_text`] for a value between two f64 edge values) is converted from its exact
/// value, in double-double arithmetic. `None` if it is not a number.
pub fn read_edge(text: &str, millimetres: bool) -> Option<f64> {
    let value: f64 = text.trim().parse().ok()?;
    let c = factor(millimetres);
    match decimal(text) {
        Some((.., significant)) if significant > PLAIN_DIGITS && value.is_finite() => {
            let eps = residual(text, value).unwrap_or(0.0);
            let p = value * c;
            let err = value.mul_add(c, -p);
            Some(p + (err + eps * c))
        }
        _ => Some(value * c),
    }
}

/// A decimal of 18 to 30 significant digits that [`read_edge`] loads to exactly `si`,
/// the shortest there is.
fn long_edge_text(si: f64, millimetres: bool) -> Option<String> {
    let c = factor(millimetres);
    // si / c in double-double: hi + lo.
    let hi = si / c;
    let lo = (-hi).mul_add(c, si) / c;
    let (neg_h, m_h, e_h, _) = decimal(&format!("{hi:.23e}"))?;
    // Both at a common exponent, 32 digits below hi's first one: hi's 24 digits, and
    // lo's first 8 (lo is about 1e-16 of hi); the rest of lo is far below what matters.
    let to = e_h + m_h.to_string().len() as i32 - 32;
    let mut m = rescale(if neg_h { -m_h } else { m_h }, e_h, to)?;
    if lo != 0.0 && lo.is_finite() {
        let (neg_l, m_l, e_l, _) = decimal(&format!("{lo:.16e}"))?;
        let l = if neg_l { -m_l } else { m_l };
        m += if e_l >= to {
            rescale(l, e_l, to)?
        } else {
            l / 10i128
                .checked_pow(u32::try_from(to - e_l).ok()?)
                .unwrap_or(i128::MAX)
        };
    }
    let e = to;
    let digits = m.unsigned_abs().to_string().len() as u32;
    for k in PLAIN_DIGITS + 1..=digits {
        let cut = digits - k;
        let p = 10i128.pow(cut);
        let half = p / 2;
        let rounded = (m.abs() + half) / p * m.signum();
        let text = decimal_text(rounded, e + cut as i32);
        if read_edge(&text, millimetres) == Some(si) {
            return Some(text);
        }
    }
    None
}

/// `m · 10^e` as a plain decimal (`-23.346265631128567312`), or in exponent form when
/// it is very small or very large.
fn decimal_text(m: i128, e: i32) -> String {
    let sign = if m < 0 { "-" } else { "" };
    let digits = m.unsigned_abs().to_string();
    let n = digits.len() as i32;
    let point = n + e; // digits before the decimal point
    if !(-5..=21).contains(&point) {
        let (first, rest) = digits.split_at(1);
        return format!("{sign}{first}.{rest}e{}", point - 1);
    }
    if e >= 0 {
        format!("{sign}{digits}{}.0", "0".repeat(e as usize))
    } else if point > 0 {
        let (whole, fraction) = digits.split_at(point as usize);
        format!("{sign}{whole}.{fraction}")
    } else {
        format!("{sign}0.{}{digits}", "0".repeat((-point) as usize))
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
    written(value_m, true)
}

/// Radians to the degrees written in maps and reports ([`written`]).
pub fn written_deg(value_rad: f64) -> f64 {
    written(value_rad, false)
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

    /// The remembered texts (and written values) are the texts: values repeated in cycles
    /// (hits), more values than slots (collisions and replacements), -0, ±∞ and NaN, both
    /// units.
    #[test]
    fn remembered_edge_texts_are_the_edge_texts() {
        let mut values: Vec<f64> = (0..3000)
            .map(|k| {
                let v = mm(k as f64 * 0.37 - 500.0);
                if k % 3 == 0 { v.next_up() } else { v }
            })
            .collect();
        values.extend([
            0.0,
            -0.0,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NAN,
            deg(-23.4),
        ]);
        let mut texts = EdgeTexts::default();
        for round in 0..3 {
            for (k, &si) in values.iter().enumerate() {
                let si = if round == 1 {
                    values[values.len() - 1 - k]
                } else {
                    si
                };
                for millimetres in [true, false] {
                    let (mut want, mut got) = (Vec::new(), Vec::new());
                    push_edge_text(&mut want, si, millimetres);
                    // The second push finds the first's slot.
                    texts.push(&mut got, si, millimetres);
                    texts.push(&mut got, si, millimetres);
                    assert_eq!(got, [want.clone(), want].concat(), "{si:e}, round {round}");
                    // The thread's remembered written values, a miss then a hit.
                    if let Ok(value) = edge_text(si, millimetres).parse::<f64>() {
                        for _ in 0..2 {
                            let w = written(si, millimetres);
                            assert!(w.to_bits() == value.to_bits() || w.is_nan() && value.is_nan());
                        }
                    }
                }
            }
        }
    }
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

    /// A small deterministic generator for the property tests.
    struct Rng(u64);
    impl Rng {
        fn next(&mut self) -> u64 {
            self.0 ^= self.0 << 13;
            self.0 ^= self.0 >> 7;
            self.0 ^= self.0 << 17;
            self.0
        }
        fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
            lo + (hi - lo) * (self.next() >> 11) as f64 / (1u64 << 53) as f64
        }
    }

    /// The conversions read_edge and edge_text assume are those of mm() and deg().
    #[test]
    fn the_factors_are_those_of_the_conversions() {
        let mut rng = Rng(7);
        for _ in 0..10_000 {
            let v = rng.uniform(-1e4, 1e4);
            assert_eq!(deg(v).to_bits(), (v * factor(false)).to_bits());
            assert_eq!(mm(v).to_bits(), (v * factor(true)).to_bits());
        }
    }

    /// Every SI value written as text reads back to the same bits, and a float parser
    /// reads the text as the f64 that HDF5 and JSON hold (`written_*`): 10⁵ random
    /// angles and lengths, and adversarial ones (tiny, huge, next to round values, the
    /// values of no f64 edge value).
    #[test]
    fn written_text_loads_back_to_the_evaluated_value() {
        let mut rng = Rng(0x9e3779b97f4a7c15);
        let mut values: Vec<f64> = (0..100_000)
            .map(|k| match k % 4 {
                0 => rng.uniform(-std::f64::consts::PI, std::f64::consts::PI),
                1 => rng.uniform(-2.0, 2.0),
                2 => rng.uniform(-1e-3, 1e-3),
                _ => f64::from_bits(rng.next() >> 2) * if k % 8 == 3 { 1.0 } else { -1.0 },
            })
            .collect();
        for k in -3600..=3600 {
            let round = deg(k as f64 / 10.0);
            values.extend([round, round.next_up(), round.next_down()]);
            let round = mm(k as f64 / 3.0);
            values.extend([round, round.next_up(), round.next_down()]);
        }
        values.extend([0.0, -0.0, 1e-300, -4.9e-324, 1e300, f64::MIN_POSITIVE]);
        let (mut long, mut moved) = (0, 0);
        for &si in values.iter().filter(|v| v.is_finite()) {
            for millimetres in [false, true] {
                let text = edge_text(si, millimetres);
                let back = read_edge(&text, millimetres);
                // Values whose edge value overflows or underflows have no decimal to aim at.
                let edge_value = edge(si, millimetres);
                if !edge_value.is_finite() || edge_value.abs() < 1e-290 {
                    continue;
                }
                assert_eq!(
                    back.map(f64::to_bits),
                    Some(si.to_bits()),
                    "{si:e} ({}): {text} reads {back:?}",
                    if millimetres { "mm" } else { "deg" }
                );
                let written = if millimetres {
                    written_mm(si)
                } else {
                    written_deg(si)
                };
                assert_eq!(text.parse::<f64>().ok(), Some(written), "{text}");
                let mut pushed = Vec::new();
                push_edge_text(&mut pushed, si, millimetres);
                assert_eq!(String::from_utf8(pushed).unwrap(), text);
                long += usize::from(exact_edge(si, millimetres).is_none());
                moved += usize::from(written != edge_value);
            }
        }
        // Both cases were met: values no f64 edge value reaches, and values whose plain
        // conversion did not load back.
        assert!(long > 5_000, "{long} long decimals");
        assert!(moved > 5_000, "{moved} moved values");
        // A long decimal still parses as the nearest f64 edge value.
        let pitch = deg(-23.346265631128567).next_up();
        let text = edge_text(pitch, false);
        assert!(
            (text.parse::<f64>().unwrap() - -23.346265631128567).abs() < 1e-13,
            "{text}"
        );
    }

    /// Decimals of up to 17 significant digits (what a user types) read as before: an
    /// f64 converted by deg() or mm().
    #[test]
    fn short_decimals_read_as_converted_f64() {
        let mut rng = Rng(3);
        for _ in 0..20_000 {
            let v = rng.uniform(-400.0, 400.0);
            for text in [format!("{v}"), format!("{v:.3}"), format!("{v:e}")] {
                let f: f64 = text.parse().unwrap();
                assert_eq!(read_edge(&text, false), Some(deg(f)), "{text}");
                assert_eq!(read_edge(&text, true), Some(mm(f)), "{text}");
            }
        }
        assert_eq!(
            read_edge("0.1000000000000000055511151231257827", false),
            Some(deg(0.1))
        );
        assert_eq!(read_edge(" 12 ", true), Some(mm(12.0)));
        assert_eq!(read_edge("abc", true), None);
        assert_eq!(read_edge("", true), None);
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
