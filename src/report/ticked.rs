//! A plotters coordinate whose grid lines and labelled ticks are exactly
//! the round values of [`super::ticks`], for any SVG figure of edgas.

use std::ops::Range;

use plotters::coord::ranged1d::{DefaultFormatting, KeyPointHint, Ranged};

use super::ticks::{linear_ticks, tick_label, tick_step};

/// A linear plotters coordinate over `lo..hi` (plot coordinates) whose key
/// points (grid lines and labelled ticks) are exactly `ticks`.
#[derive(Clone, Debug)]
pub struct Ticked {
    /// The low end of the axis (plot coordinates).
    pub lo: f64,
    /// The high end of the axis (plot coordinates).
    pub hi: f64,
    /// The tick values, inside `lo..=hi`.
    pub ticks: Vec<f64>,
}

impl Ticked {
    /// A linear axis over `lo..hi` with at least three round ticks (about
    /// `target` asked for, more up to `target + 4` until there are three),
    /// and their labels at the precision their spacing needs.
    pub fn linear(lo: f64, hi: f64, target: usize) -> (Ticked, Vec<(f64, String)>) {
        let mut values = Vec::new();
        for target in target..=target + 4 {
            values = linear_ticks(lo, hi, target);
            if values.len() >= 3 {
                break;
            }
        }
        let step = tick_step(&values);
        let labels = values.iter().map(|&v| (v, tick_label(v, step))).collect();
        (
            Ticked {
                lo,
                hi,
                ticks: values,
            },
            labels,
        )
    }
}

/// The label of the tick nearest the plot coordinate `c` among `labels`.
pub fn nearest_label(labels: &[(f64, String)], c: f64) -> String {
    labels
        .iter()
        .min_by(|a, b| (a.0 - c).abs().total_cmp(&(b.0 - c).abs()))
        .map(|t| t.1.clone())
        .unwrap_or_default()
}

impl Ranged for Ticked {
    type FormatOption = DefaultFormatting;
    type ValueType = f64;

    fn map(&self, value: &f64, limit: (i32, i32)) -> i32 {
        let f = (value - self.lo) / (self.hi - self.lo);
        let px = limit.0 as f64 + f * (limit.1 - limit.0) as f64;
        px.round().clamp(-1e6, 1e6) as i32
    }

    fn key_points<Hint: KeyPointHint>(&self, hint: Hint) -> Vec<f64> {
        if hint.weight().allow_light_points() {
            Vec::new()
        } else {
            self.ticks.clone()
        }
    }

    fn range(&self) -> Range<f64> {
        self.lo..self.hi
    }
}
