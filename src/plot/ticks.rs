//! "Nice" axis ticks: steps of 1, 2 or 5 × 10^k (Heckbert, "Nice numbers for graph labels",
//! Graphics Gems, 1990), and the labels that go with them.

/// Ticks of one axis.
#[derive(Debug, Clone, PartialEq)]
pub struct Ticks {
    /// Tick values, ascending.
    pub values: Vec<f64>,
    /// The step between ticks: 1, 2 or 5 × 10^k.
    pub step: f64,
    /// Decimals that show the step exactly (0 for steps of 1 and more).
    pub decimals: usize,
}

impl Ticks {
    /// The label of `value` with this axis's decimals (no "-0").
    pub fn label(&self, value: f64) -> String {
        let s = format!("{value:.*}", self.decimals);
        match s.strip_prefix('-') {
            Some(rest) if rest.chars().all(|c| c == '0' || c == '.') => rest.to_string(),
            _ => s,
        }
    }

    /// The lowest tick (the axis start when the ticks were extended).
    pub fn first(&self) -> f64 {
        self.values.first().copied().unwrap_or(0.0)
    }

    /// The highest tick.
    pub fn last(&self) -> f64 {
        self.values.last().copied().unwrap_or(0.0)
    }
}

/// The mantissa (1, 2 or 5, or 10 when rounding up) and exponent of a nice number near `x > 0`:
/// the nearest (`round`) or the next one up.
fn nice(x: f64, round: bool) -> (i64, i32) {
    let e = x.log10().floor() as i32;
    let f = x / 10f64.powi(e);
    let m = if round {
        if f < 1.5 {
            1
        } else if f < 3.0 {
            2
        } else if f < 7.0 {
            5
        } else {
            10
        }
    } else if f <= 1.0 {
        1
    } else if f <= 2.0 {
        2
    } else if f <= 5.0 {
        5
    } else {
        10
    };
    if m == 10 { (1, e + 1) } else { (m, e) }
}

/// `i × m × 10^e` computed with one rounding (so that 3 × 0.1 is 0.3, not 0.30000000000000004).
fn value(i: i64, m: i64, e: i32) -> f64 {
    let n = (i * m) as f64;
    if e >= 0 { n * 10f64.powi(e) } else { n / 10f64.powi(-e) }
}

/// About `target` ticks (at least 2) over [lo, hi] with a step of 1, 2 or 5 × 10^k. With
/// `extend` the ticks enclose the range (the first at or below `lo`, the last at or above
/// `hi`: a value axis then runs from tick to tick); without, they lie inside it (a time axis
/// that must end at the data). `lo < hi`, both finite.
pub fn nice_ticks(lo: f64, hi: f64, target: usize, extend: bool) -> Ticks {
    debug_assert!(lo.is_finite() && hi.is_finite() && lo < hi);
    let target = target.max(2);
    let (rm, re) = nice(hi - lo, false);
    let range = value(1, rm, re);
    let (m, e) = nice(range / (target - 1) as f64, true);
    let step = value(1, m, e);
    // A relative slack so that a bound that is a multiple of the step, up to rounding, counts as one.
    let slack = 1e-9;
    let (i0, i1) = if extend {
        ((lo / step + slack).floor() as i64, (hi / step - slack).ceil() as i64)
    } else {
        ((lo / step - slack).ceil() as i64, (hi / step + slack).floor() as i64)
    };
    let values = (i0..=i1).map(|i| value(i, m, e)).collect();
    Ticks { values, step, decimals: (-e).max(0) as usize }
}
