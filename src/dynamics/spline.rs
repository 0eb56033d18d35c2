//! Interpolation of timed samples: a C² cubic spline through values alone, and a quintic
//! Hermite interpolant through values with their first and second derivatives.

/// The end conditions of a [`CubicSpline`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum EndCondition {
    /// Zero second derivative at both ends.
    Natural,
    /// The first derivative given at both ends (`start`, `end`); zero for a motion that
    /// starts and ends at rest.
    Clamped { start: f64, end: f64 },
}

/// The C² cubic spline through (t_i, y_i), t strictly increasing, at least two points.
#[derive(Debug, Clone, PartialEq)]
pub struct CubicSpline {
    t: Vec<f64>,
    y: Vec<f64>,
    /// Second derivative at each knot.
    m: Vec<f64>,
}

impl CubicSpline {
    /// `None` unless `t` and `y` have the same length ≥ 2 and `t` increases strictly.
    pub fn new(t: &[f64], y: &[f64], end: EndCondition) -> Option<Self> {
        let n = t.len();
        if n < 2 || y.len() != n || !increasing(t) {
            return None;
        }
        let h: Vec<f64> = t.windows(2).map(|w| w[1] - w[0]).collect();
        let slope: Vec<f64> = (0..n - 1).map(|i| (y[i + 1] - y[i]) / h[i]).collect();
        // Tridiagonal system a_i m_{i−1} + b_i m_i + c_i m_{i+1} = d_i.
        let (mut a, mut b, mut c, mut d) = (vec![0.0; n], vec![1.0; n], vec![0.0; n], vec![0.0; n]);
        for i in 1..n - 1 {
            a[i] = h[i - 1];
            b[i] = 2.0 * (h[i - 1] + h[i]);
            c[i] = h[i];
            d[i] = 6.0 * (slope[i] - slope[i - 1]);
        }
        if let EndCondition::Clamped { start, end } = end {
            b[0] = 2.0 * h[0];
            c[0] = h[0];
            d[0] = 6.0 * (slope[0] - start);
            a[n - 1] = h[n - 2];
            b[n - 1] = 2.0 * h[n - 2];
            d[n - 1] = 6.0 * (end - slope[n - 2]);
        }
        // Thomas algorithm: the matrix is diagonally dominant, no pivoting needed.
        for i in 1..n {
            let w = a[i] / b[i - 1];
            b[i] -= w * c[i - 1];
            d[i] -= w * d[i - 1];
        }
        let mut m = vec![0.0; n];
        m[n - 1] = d[n - 1] / b[n - 1];
        for i in (0..n - 1).rev() {
            m[i] = (d[i] - c[i] * m[i + 1]) / b[i];
        }
        Some(CubicSpline {
            t: t.to_vec(),
            y: y.to_vec(),
            m,
        })
    }

    /// Value, first and second derivative at `x`, clamped to [t_0, t_n].
    pub fn eval(&self, x: f64) -> (f64, f64, f64) {
        let (t, y, m) = (&self.t, &self.y, &self.m);
        let x = x.clamp(t[0], t[t.len() - 1]);
        let i = interval(t, x);
        let h = t[i + 1] - t[i];
        let (a, b) = (t[i + 1] - x, x - t[i]);
        let (p, q) = (y[i] / h - m[i] * h / 6.0, y[i + 1] / h - m[i + 1] * h / 6.0);
        (
            (m[i] * a * a * a + m[i + 1] * b * b * b) / (6.0 * h) + p * a + q * b,
            (m[i + 1] * b * b - m[i] * a * a) / (2.0 * h) + q - p,
            (m[i] * a + m[i + 1] * b) / h,
        )
    }
}

/// The index i of the interval [t_i, t_{i+1}] holding x (the last one at the end).
fn interval(t: &[f64], x: f64) -> usize {
    t.partition_point(|&k| k <= x).clamp(1, t.len() - 1) - 1
}

/// The piecewise quintic through (t_i, y_i) with first derivatives v_i and second
/// derivatives a_i at every knot: C² and exact at the knots.
#[derive(Debug, Clone, PartialEq)]
pub struct QuinticHermite {
    t: Vec<f64>,
    /// Per knot: value, first and second derivative.
    knots: Vec<[f64; 3]>,
}

impl QuinticHermite {
    /// `None` unless the lengths match, there are at least two knots and `t` increases
    /// strictly.
    pub fn new(t: &[f64], knots: &[[f64; 3]]) -> Option<Self> {
        if t.len() < 2 || knots.len() != t.len() || !increasing(t) {
            return None;
        }
        Some(QuinticHermite {
            t: t.to_vec(),
            knots: knots.to_vec(),
        })
    }

    /// Value, first and second derivative at `x`, clamped to [t_0, t_n].
    pub fn eval(&self, x: f64) -> (f64, f64, f64) {
        let t = &self.t;
        let x = x.clamp(t[0], t[t.len() - 1]);
        let i = interval(t, x);
        let h = t[i + 1] - t[i];
        let ([p0, v0, a0], [p1, v1, a1]) = (self.knots[i], self.knots[i + 1]);
        // p(s) = Σ c_k s^k, s = (x − t_i)/h, matching value, slope and curvature at both ends.
        let (c0, c1, c2) = (p0, h * v0, h * h * a0 / 2.0);
        let big_a = p1 - c0 - c1 - c2;
        let big_b = h * v1 - c1 - 2.0 * c2;
        let big_c = h * h * a1 - 2.0 * c2;
        let c3 = 10.0 * big_a - 4.0 * big_b + big_c / 2.0;
        let c4 = -15.0 * big_a + 7.0 * big_b - big_c;
        let c5 = 6.0 * big_a - 3.0 * big_b + big_c / 2.0;
        let s = (x - t[i]) / h;
        let value = c0 + s * (c1 + s * (c2 + s * (c3 + s * (c4 + s * c5))));
        let slope = c1 + s * (2.0 * c2 + s * (3.0 * c3 + s * (4.0 * c4 + s * 5.0 * c5)));
        let curvature = 2.0 * c2 + s * (6.0 * c3 + s * (12.0 * c4 + s * 20.0 * c5));
        (value, slope / h, curvature / (h * h))
    }
}

/// Whether `t` increases strictly (NaN fails).
fn increasing(t: &[f64]) -> bool {
    t.windows(2).all(|w| w[1] > w[0])
}
