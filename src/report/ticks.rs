//! Tick values and tick labels for plot axes.
//!
//! Plotters' own key points give, on a narrow range, a single labelled tick
//! (a log axis inside one decade) or labels such as `0.6000000000000001`;
//! these functions choose round values ("nice numbers") and print them at
//! the precision their spacing needs.

/// Relative tolerance, in units of the step, for a value to sit on a tick.
const ON_TICK: f64 = 1e-9;

/// `10^e` as the double nearest to the decimal (exact for |e| ≤ 22).
fn pow10(e: i32) -> f64 {
    decimal(1, e)
}

/// `n × 10^e` as the double nearest to that decimal: `decimal(96, -2)` is
/// the double that prints as `0.96`, not `96.0 * 0.01`.
fn decimal(n: i64, e: i32) -> f64 {
    format!("{n}e{e}").parse().unwrap_or(f64::NAN)
}

/// A tick step `m × 10^e`, with `m` in {1, 2, 5} or 25 with one more negative
/// exponent (2.5 × 10^(e+1)).
#[derive(Clone, Copy, Debug)]
struct Step {
    m: i64,
    e: i32,
}

impl Step {
    fn value(self) -> f64 {
        decimal(self.m, self.e)
    }

    /// The integer range `i` of the ticks `i × step` inside `[lo, hi]`.
    fn span(self, lo: f64, hi: f64) -> (i64, i64) {
        let s = self.value();
        let first = (lo / s - ON_TICK).ceil();
        let last = (hi / s + ON_TICK).floor();
        (first as i64, last as i64)
    }

    fn count(self, lo: f64, hi: f64) -> i64 {
        let (first, last) = self.span(lo, hi);
        (last - first + 1).max(0)
    }
}

/// Round tick values covering `[lo, hi]` on a linear axis, about `target` of
/// them (`target` below 2 counts as 2).
///
/// The step is a "nice number" `1, 2, 2.5 or 5 × 10^k`: of the candidates
/// from a tenth to ten times `(hi − lo) / (target − 1)`, the one whose
/// number of ticks inside `[lo, hi]` is nearest `target`; on a tie a step
/// of 1, 2 or 5 × 10^k before 2.5 × 10^k, then the larger step. A step of
/// `2.5 × 10^k` is not used at all where the largest tick
/// magnitude reaches `40 × step`, since its labels would then need four
/// significant digits (1.025) where a step of 2 or 5 × 10^k gives three.
/// The ticks are the multiples of the step inside `[lo, hi]` (with a
/// tolerance of 1e-9 step), each the double nearest its decimal, so that
/// `0.96` is `0.96` and not `48.0 * 0.02`.
///
/// `lo > hi` is swapped; an empty range (`lo == hi`) gives `[lo]`; a
/// non-finite bound gives no ticks.
pub fn linear_ticks(lo: f64, hi: f64, target: usize) -> Vec<f64> {
    if !lo.is_finite() || !hi.is_finite() {
        return Vec::new();
    }
    let (lo, hi) = if lo <= hi { (lo, hi) } else { (hi, lo) };
    if hi - lo <= 0.0 {
        return vec![lo];
    }
    let target = target.max(2) as i64;
    let raw = (hi - lo) / (target - 1) as f64;
    let k = raw.log10().floor() as i32;
    let magnitude = lo.abs().max(hi.abs());
    // (step, miss, is 2.5): the best so far.
    let mut best: Option<(Step, i64, bool)> = None;
    for e in (k - 1)..=(k + 1) {
        // In increasing order of step.
        for step in [
            Step { m: 1, e },
            Step { m: 2, e },
            Step { m: 25, e: e - 1 },
            Step { m: 5, e },
        ] {
            if step.m == 25 && magnitude >= 40.0 * step.value() * (1.0 - ON_TICK) {
                continue;
            }
            let count = step.count(lo, hi);
            if !(1..=10_000).contains(&count) {
                continue;
            }
            let miss = (count - target).abs();
            let odd = step.m == 25;
            // Candidates come in increasing step, so `<=` keeps the larger.
            if best.is_none_or(|(_, b, b_odd)| (miss, odd) <= (b, b_odd)) {
                best = Some((step, miss, odd));
            }
        }
    }
    let Some((step, _, _)) = best else {
        return vec![lo, hi];
    };
    let (first, last) = step.span(lo, hi);
    (first..=last)
        .map(|i| {
            let v = decimal(i * step.m, step.e);
            if v == 0.0 { 0.0 } else { v }
        })
        .collect()
}

/// Tick values on a log axis covering `[lo, hi]` (both positive).
///
/// The decades `10^k` inside the range; where there are fewer than 3 of
/// them, also `2 × 10^k` and `5 × 10^k`; where that still gives fewer than
/// 3 (a range inside about half a decade), the [`linear_ticks`] of the
/// range (target 5), which are round and read well on a log axis that
/// narrow. A non-positive or non-finite bound gives no ticks; `lo > hi` is
/// swapped.
pub fn log_ticks(lo: f64, hi: f64) -> Vec<f64> {
    if !(lo > 0.0 && hi > 0.0 && lo.is_finite() && hi.is_finite()) {
        return Vec::new();
    }
    let (lo, hi) = if lo <= hi { (lo, hi) } else { (hi, lo) };
    let inside = |v: f64| v >= lo * (1.0 - ON_TICK) && v <= hi * (1.0 + ON_TICK);
    let e_lo = lo.log10().floor() as i32;
    let e_hi = hi.log10().floor() as i32 + 1;
    let decades: Vec<f64> = (e_lo..=e_hi).map(pow10).filter(|&v| inside(v)).collect();
    if decades.len() >= 3 {
        return decades;
    }
    let ticks: Vec<f64> = (e_lo..=e_hi)
        .flat_map(|e| [1, 2, 5].map(|m| decimal(m, e)))
        .filter(|&v| inside(v))
        .collect();
    if ticks.len() >= 3 {
        return ticks;
    }
    linear_ticks(lo, hi, 5)
}

/// The label of the tick `value` on an axis whose ticks are `step` apart:
/// the shortest decimal that names `value` to within a millionth of `step`
/// (`tick_label(0.6000000000000001, 0.1)` is `"0.6"`, neither
/// `"0.6000000000000001"` nor `"0.599"`).
///
/// Magnitudes below 1e-3 or above 1e5 are written in scientific notation
/// (`"2.5e-4"`, `"1e6"`); a value within that tolerance of zero is `"0"`.
/// A non-positive or non-finite `step` asks for the shortest decimal within
/// 1e-12 of the value's magnitude.
pub fn tick_label(value: f64, step: f64) -> String {
    if !value.is_finite() {
        return format!("{value}");
    }
    let tol = if step.is_finite() && step > 0.0 {
        step * 1e-6
    } else {
        value.abs() * 1e-12
    };
    if value.abs() <= tol {
        return "0".to_string();
    }
    let names = |s: &str| s.parse::<f64>().is_ok_and(|p| (p - value).abs() <= tol);
    let magnitude = value.abs();
    if !(1e-3..=1e5).contains(&magnitude) {
        for digits in 0..=16 {
            let s = format!("{value:.digits$e}");
            if names(&s) {
                return s;
            }
        }
        return format!("{value:e}");
    }
    for digits in 0..=17 {
        let s = format!("{value:.digits$}");
        if names(&s) {
            return s;
        }
    }
    format!("{value}")
}

/// The step between consecutive ticks of a sorted list, for
/// [`tick_label`]: the smallest non-zero gap (infinite where there are
/// fewer than 2 distinct ticks).
pub fn tick_step(ticks: &[f64]) -> f64 {
    ticks
        .windows(2)
        .map(|w| (w[1] - w[0]).abs())
        .filter(|d| *d > 0.0)
        .fold(f64::INFINITY, f64::min)
}

/// The label of the tick `value` of a log axis whose ticks are `ticks`
/// (from [`log_ticks`]): its own decade sets the precision (`20` on the
/// decade 10, `0.05` on 0.01), unless the ticks are a linear fallback finer
/// than that.
pub fn log_tick_label(value: f64, ticks: &[f64]) -> String {
    let decade = pow10(value.abs().log10().floor() as i32);
    tick_label(value, tick_step(ticks).min(decade))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn linear_ticks_of_a_ratio_panel() {
        // 0.95..1.05, target 5: raw step 0.1 / 4 = 0.025, so k = -2 and the
        // candidates run 0.001 .. 0.5. 0.025 is refused (1.05 >= 40 x 0.025
        // = 1, its labels would read 1.025); 0.02 gives 0.96, 0.98, 1,
        // 1.02, 1.04 (5 ticks, miss 0), 0.01 gives 11 and 0.05 gives 0.95,
        // 1, 1.05 (miss 2).
        assert_eq!(
            linear_ticks(0.95, 1.05, 5),
            vec![0.96, 0.98, 1.0, 1.02, 1.04]
        );
    }

    #[test]
    fn linear_ticks_of_a_narrow_zeta_panel() {
        // 0.268..0.304: raw 0.009, k = -3. Steps 0.005 -> 0.27..0.30 (7
        // ticks, miss 2), 0.01 -> 0.27, 0.28, 0.29, 0.30 (4, miss 1),
        // 0.0025 refused (0.304 >= 0.1), 0.02 -> 0.28, 0.30 (2, miss 3),
        // 0.025 -> 0.275, 0.3 (2).
        assert_eq!(linear_ticks(0.268, 0.304, 5), vec![0.27, 0.28, 0.29, 0.3]);
    }

    #[test]
    fn linear_ticks_of_the_unit_interval_and_negative_ranges() {
        // 0..1: raw 0.25; 0.25 is allowed (1 <= 40 x 0.25) and gives
        // exactly 5 ticks; 0.2 gives 6 (miss 1).
        assert_eq!(linear_ticks(0.0, 1.0, 5), vec![0.0, 0.25, 0.5, 0.75, 1.0]);
        // -1..3: raw 1, step 1 gives 5 ticks.
        assert_eq!(linear_ticks(-1.0, 3.0, 5), vec![-1.0, 0.0, 1.0, 2.0, 3.0]);
        // swapped bounds are the same range
        assert_eq!(linear_ticks(3.0, -1.0, 5), vec![-1.0, 0.0, 1.0, 2.0, 3.0]);
        // 2.7..3.3 (a cooling rate 3.0 +- 10 %): raw 0.15, k = -1; 0.1 gives
        // 2.7..3.3 (7, miss 2), 0.2 gives 2.8, 3, 3.2 (3, miss 2), 0.25
        // gives 2.75, 3, 3.25 (3, miss 2): of the three tied, 2.5 x 10^k
        // comes last and then the larger step, 0.2.
        assert_eq!(linear_ticks(2.7, 3.3, 5), vec![2.8, 3.0, 3.2]);
    }

    #[test]
    fn linear_ticks_of_degenerate_ranges() {
        assert_eq!(linear_ticks(2.0, 2.0, 5), vec![2.0]);
        assert!(linear_ticks(f64::NAN, 1.0, 5).is_empty());
        assert!(linear_ticks(0.0, f64::INFINITY, 5).is_empty());
    }

    #[test]
    fn log_ticks_of_decades_and_of_short_ranges() {
        assert_eq!(log_ticks(0.01, 1.0), vec![0.01, 0.1, 1.0]);
        assert_eq!(log_ticks(1.0, 1e4), vec![1.0, 10.0, 100.0, 1000.0, 10000.0]);
        // A grid of temperatures 15, 60, 240 J padded to 13.2..272: only the
        // decade 100 inside, so 2 and 5 x decade join: 20, 50, 100, 200.
        assert_eq!(log_ticks(13.2, 272.0), vec![20.0, 50.0, 100.0, 200.0]);
        // Inside half a decade (0.3..0.9): 0.5 alone, so linear ticks: raw
        // 0.15, step 0.1 gives 0.3..0.9 (7, miss 2), 0.2 gives 0.4, 0.6,
        // 0.8 (3, miss 2; the larger wins), 0.25 gives 0.5, 0.75 (2).
        assert_eq!(log_ticks(0.3, 0.9), vec![0.4, 0.6, 0.8]);
        assert!(log_ticks(0.0, 1.0).is_empty());
        assert!(log_ticks(-1.0, 1.0).is_empty());
    }

    #[test]
    fn tick_labels_are_the_shortest_exact_decimal() {
        assert_eq!(tick_label(0.6000000000000001, 0.1), "0.6");
        assert_eq!(tick_label(0.5999999999999999, 0.1), "0.6");
        assert_eq!(tick_label(0.599, 0.001), "0.599");
        assert_eq!(tick_label(1.0, 0.02), "1");
        assert_eq!(tick_label(0.975, 0.025), "0.975");
        assert_eq!(tick_label(-0.5, 0.5), "-0.5");
        assert_eq!(tick_label(1e-17, 0.1), "0");
        assert_eq!(tick_label(-1e-17, 0.1), "0");
        assert_eq!(tick_label(240.0, 20.0), "240");
        assert_eq!(tick_label(100000.0, 10000.0), "100000");
    }

    #[test]
    fn tick_labels_go_scientific_outside_1e_minus_3_to_1e5() {
        assert_eq!(tick_label(2.5e-4, 5e-5), "2.5e-4");
        assert_eq!(tick_label(1e6, 1e5), "1e6");
        assert_eq!(tick_label(-3e-5, 1e-5), "-3e-5");
        assert_eq!(tick_label(0.001, 0.001), "0.001");
    }

    #[test]
    fn ticks_from_linear_ticks_print_as_short_labels() {
        let ticks = linear_ticks(0.1, 0.7, 7);
        let step = tick_step(&ticks);
        let labels: Vec<String> = ticks.iter().map(|&v| tick_label(v, step)).collect();
        assert_eq!(labels, ["0.1", "0.2", "0.3", "0.4", "0.5", "0.6", "0.7"]);
    }

    #[test]
    fn log_tick_labels_take_their_decade() {
        let ticks = log_ticks(13.2, 272.0);
        let labels: Vec<String> = ticks.iter().map(|&v| log_tick_label(v, &ticks)).collect();
        assert_eq!(labels, ["20", "50", "100", "200"]);
        let ticks = log_ticks(0.01, 1.0);
        let labels: Vec<String> = ticks.iter().map(|&v| log_tick_label(v, &ticks)).collect();
        assert_eq!(labels, ["0.01", "0.1", "1"]);
    }
}
