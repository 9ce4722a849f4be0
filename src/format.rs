//! Numbers for people: floats in messages rounded to a few significant
//! digits, so that a computed 3σ reads "0.6 m", not "0.6000000000000001 m".
//! Machine outputs (CSV, JSON, the summary) keep full precision and do not
//! use this module.

/// `x` rounded to `digits` (≥ 1) significant digits, trailing zeros
/// dropped; integer digits are never rounded away (1234.7 at 3 digits is
/// "1235"). Zero and non-finite values print as `{x}`.
pub fn significant(x: f64, digits: usize) -> String {
    if x == 0.0 || !x.is_finite() {
        return format!("{x}");
    }
    let decimals = (digits.max(1) as i32 - 1 - x.abs().log10().floor() as i32).max(0) as usize;
    let s = format!("{x:.decimals$}");
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    }
}

/// A number rounded to 3 significant digits, for messages.
pub fn round3(x: f64) -> String {
    significant(x, 3)
}

/// Two numbers a message compares (say, a value and its bound), each with
/// the fewest significant digits (at least 3) that tell them apart; equal
/// numbers print in full (`{x}`).
pub fn distinct(a: f64, b: f64) -> (String, String) {
    for digits in 3..=16 {
        let (sa, sb) = (significant(a, digits), significant(b, digits));
        if sa != sb {
            return (sa, sb);
        }
    }
    (format!("{a}"), format!("{b}"))
}

#[cfg(test)]
mod tests {
    use super::{distinct, round3, significant};

    #[test]
    fn rounds_to_significant_digits() {
        assert_eq!(round3(0.6000000000000001), "0.6");
        assert_eq!(round3(0.016_987), "0.017");
        assert_eq!(round3(1234.7), "1235");
        assert_eq!(significant(0.1499999999999999, 4), "0.15");
        assert_eq!(significant(-2.5e-7, 2), "-0.00000025");
        assert_eq!(significant(f64::NAN, 3), "NaN");
    }

    #[test]
    fn a_value_and_its_bound_stay_apart() {
        assert_eq!(
            distinct(0.5, 0.6000000000000001),
            ("0.5".into(), "0.6".into())
        );
        assert_eq!(distinct(0.59999, 0.6), ("0.59999".into(), "0.6".into()));
        assert_eq!(distinct(0.2, 0.2), ("0.2".into(), "0.2".into()));
    }
}
