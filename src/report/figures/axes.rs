//! Axes: ranges, ticks and tick labels.

use std::ops::Range;

use plotters::coord::ranged1d::{KeyPointHint, NoDefaultFormatting, Ranged, ValueFormatter};

/// One axis: range, tick positions and how to print them. For a log axis all
/// values are log10 of the data.
///
/// It is its own plotters coordinate (instead of `WithKeyPoints<RangedCoordf64>`,
/// which loses the value formatter plotters needs for the mesh).
#[derive(Clone)]
pub(super) struct Axis {
    pub(super) range: Range<f64>,
    pub(super) bold: Vec<f64>,
    pub(super) light: Vec<f64>,
    pub(super) step: f64,
    pub(super) log: bool,
}

impl Ranged for Axis {
    type FormatOption = NoDefaultFormatting;
    type ValueType = f64;

    fn map(&self, v: &f64, limit: (i32, i32)) -> i32 {
        let span = self.range.end - self.range.start;
        let t = if span > 0.0 {
            (v - self.range.start) / span
        } else {
            0.5
        };
        // Clamp far-away values so the integer conversion stays sane.
        let t = if t.is_finite() {
            t.clamp(-10.0, 11.0)
        } else {
            0.5
        };
        let len = f64::from(limit.1 - limit.0);
        limit.0 + (len * t + 1e-3).floor() as i32
    }

    fn key_points<H: KeyPointHint>(&self, hint: H) -> Vec<f64> {
        if hint.weight().allow_light_points() {
            self.light.clone()
        } else {
            self.bold.clone()
        }
    }

    fn range(&self) -> Range<f64> {
        self.range.clone()
    }
}

impl ValueFormatter<f64> for Axis {
    fn format_ext(&self, value: &f64) -> String {
        self.format(*value)
    }
}

impl Axis {
    pub(super) fn coord(&self) -> Axis {
        self.clone()
    }

    pub(super) fn format(&self, v: f64) -> String {
        if self.log {
            format_power_of_ten(v.round() as i32)
        } else {
            let max_abs = self.range.start.abs().max(self.range.end.abs());
            format_linear(v, self.step, max_abs)
        }
    }
}

/// Largest |value| accepted; beyond this, arithmetic on ranges overflows.
pub(super) const MAX_ABS: f64 = 1e250;

pub(super) fn usable(v: f64) -> bool {
    v.is_finite() && v.abs() < MAX_ABS
}

/// `lo..hi` widened by `frac` of its span on each side; degenerate or
/// non-finite ranges become a sensible non-empty range.
pub(super) fn padded(lo: f64, hi: f64, frac: f64) -> (f64, f64) {
    if !(usable(lo) && usable(hi)) || lo > hi {
        return (0.0, 1.0);
    }
    let span = hi - lo;
    let mag = lo.abs().max(hi.abs());
    if span <= mag * 1e-9 || span < 1e-200 {
        let pad = if mag > 1e-200 { mag * 0.1 } else { 0.5 };
        return (lo - pad, hi + pad);
    }
    (lo - span * frac, hi + span * frac)
}

/// Step 1, 2 or 5 × 10^k giving at most `max_ticks` intervals over `span`.
pub(crate) fn nice_step(span: f64, max_ticks: u32) -> f64 {
    let raw = span / f64::from(max_ticks.max(1));
    let mag = 10f64.powf((raw.log10() + 1e-9).floor());
    [1.0, 2.0, 5.0, 10.0]
        .into_iter()
        .map(|m| m * mag)
        .find(|s| *s >= raw * (1.0 - 1e-9))
        .unwrap_or(10.0 * mag)
}

pub(super) fn linear_axis(lo: f64, hi: f64, max_ticks: u32) -> Axis {
    let step = nice_step(hi - lo, max_ticks);
    let mantissa = (step / 10f64.powf((step.log10() + 1e-9).floor())).round();
    let sub = if mantissa == 2.0 { 4.0 } else { 5.0 };
    let minor = step / sub;
    let ticks = |s: f64| {
        let first = (lo / s - 1e-9).ceil() as i64;
        let last = (hi / s + 1e-9).floor() as i64;
        (first..=last).map(move |k| (k, k as f64 * s))
    };
    let bold: Vec<f64> = ticks(step).map(|(_, v)| v).collect();
    let light = ticks(minor)
        .filter(|(k, _)| k.rem_euclid(sub as i64) != 0)
        .map(|(_, v)| v)
        .collect();
    Axis {
        range: lo..hi,
        bold,
        light,
        step,
        log: false,
    }
}

/// Log axis over `lo..hi` (log10 units): ticks at powers of ten, minor ticks
/// at 2..9 × 10^k when few decades are shown.
pub(super) fn log_axis(lo: f64, hi: f64, max_ticks: u32) -> Axis {
    let (mut lo, mut hi) = (lo, hi);
    if hi.floor() - lo.ceil() < 1.0 {
        // Fewer than two decades inside: snap out so at least two are labelled.
        lo = (lo + 1e-9).floor();
        hi = (hi - 1e-9).ceil();
        if hi - lo < 1.0 {
            hi = lo + 1.0;
        }
    }
    let first = (lo - 1e-9).ceil() as i64;
    let last = (hi + 1e-9).floor() as i64;
    let decades = (last - first).max(1);
    let every = ((decades as f64) / f64::from(max_ticks.max(1)))
        .ceil()
        .max(1.0) as i64;
    let bold = (first..=last)
        .filter(|n| n.rem_euclid(every) == 0)
        .map(|n| n as f64)
        .collect();
    let mut light = Vec::new();
    if every == 1 && decades <= 12 {
        for n in (first - 1)..=last {
            for m in 2..=9 {
                let v = n as f64 + f64::from(m).log10();
                if v > lo && v < hi {
                    light.push(v);
                }
            }
        }
    }
    Axis {
        range: lo..hi,
        bold,
        light,
        step: 1.0,
        log: true,
    }
}

/// `10` followed by the exponent in superscript digits, e.g. `10⁻³`.
pub(super) fn format_power_of_ten(exp: i32) -> String {
    const SUP: [char; 10] = ['⁰', '¹', '²', '³', '⁴', '⁵', '⁶', '⁷', '⁸', '⁹'];
    let mut s = String::from("10");
    if exp < 0 {
        s.push('⁻');
    }
    for c in exp.unsigned_abs().to_string().chars() {
        s.push(SUP[c.to_digit(10).unwrap_or(0) as usize]);
    }
    s
}

/// Tick label with as many decimals as the step needs; scientific notation
/// for very large or very small magnitudes.
pub(super) fn format_linear(v: f64, step: f64, max_abs: f64) -> String {
    if v.abs() < step * 1e-6 {
        return "0".to_string();
    }
    let step_exp = (step.log10() + 1e-9).floor();
    if !(1e-3..1e5).contains(&max_abs) {
        let v_exp = (v.abs().log10() + 1e-9).floor();
        let decimals = (v_exp - step_exp).clamp(0.0, 6.0) as usize;
        format!("{v:.decimals$e}")
    } else {
        let decimals = (-step_exp).clamp(0.0, 12.0) as usize;
        format!("{v:.decimals$}")
    }
}
