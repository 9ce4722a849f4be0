//! The text of an SVG figure read back: its `<text>` elements, their tick
//! labels, and whether an axis's labels are round. The checks of every
//! figure edgas draws (this module's callers: the tests of
//! [`super::study_plot`] and [`super::restitution_plot`], and the
//! integration tests of `edgas table plot` and `tools/paper_figures.py`)
//! read the SVG with these functions rather than each with its own parser.
//!
//! A tick label is a `<text>` element that is not rotated and whose text is
//! a number; the figures anchor the x axis's labels at their middle and the
//! y axis's at their end (right-aligned left of the axis), which is how the
//! two are told apart.

use std::ops::Range;

/// One `<text>` element of an SVG.
#[derive(Clone, Debug, PartialEq)]
pub struct SvgText {
    /// Its `x` attribute, px (NaN if it has none).
    pub x: f64,
    /// Its `y` attribute, px (NaN if it has none).
    pub y: f64,
    /// Its `text-anchor` attribute (`"start"` if it has none).
    pub anchor: String,
    /// Whether it has a `transform` (the rotated axis descriptions).
    pub rotated: bool,
    /// Its text, trimmed, with the five XML entities unescaped.
    pub text: String,
}

/// The value of the attribute `name` in the opening tag `tag`.
pub fn attr<'a>(tag: &'a str, name: &str) -> Option<&'a str> {
    let key = format!(" {name}=\"");
    let start = tag.find(&key)? + key.len();
    let len = tag[start..].find('"')?;
    Some(&tag[start..start + len])
}

fn unescape(s: &str) -> String {
    s.replace("&lt;", "<")
        .replace("&gt;", ">")
        .replace("&quot;", "\"")
        .replace("&apos;", "'")
        .replace("&amp;", "&")
}

/// Every `<text ...>LABEL</text>` of `svg`, in document order (an element
/// left unclosed ends the list).
pub fn texts(svg: &str) -> Vec<SvgText> {
    let mut out = Vec::new();
    let mut rest = svg;
    while let Some(open) = rest.find("<text") {
        rest = &rest[open..];
        let (Some(close), Some(end)) = (rest.find('>'), rest.find("</text>")) else {
            break;
        };
        let tag = &rest[..close];
        let number = |name| attr(tag, name).and_then(|v| v.parse().ok());
        out.push(SvgText {
            x: number("x").unwrap_or(f64::NAN),
            y: number("y").unwrap_or(f64::NAN),
            anchor: attr(tag, "text-anchor").unwrap_or("start").to_string(),
            rotated: attr(tag, "transform").is_some(),
            text: unescape(rest[close + 1..end].trim()),
        });
        rest = &rest[end + "</text>".len()..];
    }
    out
}

/// The tick labels among `texts` that lie in the columns `xs` and rows
/// `ys` (px): (x axis, y axis), as printed, in document order.
pub fn tick_labels_in(
    texts: &[SvgText],
    xs: Range<f64>,
    ys: Range<f64>,
) -> (Vec<String>, Vec<String>) {
    let ticks = |anchor: &str| {
        texts
            .iter()
            .filter(|t| xs.contains(&t.x) && ys.contains(&t.y))
            .filter(|t| !t.rotated && t.anchor == anchor && t.text.parse::<f64>().is_ok())
            .map(|t| t.text.clone())
            .collect()
    };
    (ticks("middle"), ticks("end"))
}

/// The tick labels of the whole figure: (x axis, y axis).
pub fn tick_labels(svg: &str) -> (Vec<String>, Vec<String>) {
    let all = f64::NEG_INFINITY..f64::INFINITY;
    tick_labels_in(&texts(svg), all.clone(), all)
}

/// Significant digits of a printed number, leading and trailing zeros not
/// counted: "0.275" has 3, "100" has 1, "2.5e-4" has 2.
pub fn significant_digits(label: &str) -> usize {
    let mantissa = label.split(['e', 'E']).next().unwrap_or("");
    let digits: String = mantissa.chars().filter(|c| c.is_ascii_digit()).collect();
    digits.trim_start_matches('0').trim_end_matches('0').len()
}

/// Why the tick labels of one axis do not read at a glance, if they do
/// not: fewer than 3, one not a number or not round (more than 3
/// significant digits), two equal, or (on a `linear` axis) unevenly
/// spaced.
pub fn round_axis_problem(labels: &[String], linear: bool) -> Option<String> {
    if labels.len() < 3 {
        return Some(format!("fewer than 3 tick labels: {labels:?}"));
    }
    let mut values = Vec::new();
    for l in labels {
        let Ok(v) = l.parse::<f64>() else {
            return Some(format!("{l} is not a number"));
        };
        if significant_digits(l) > 3 {
            return Some(format!("{l} is not round"));
        }
        values.push(v);
    }
    values.sort_by(f64::total_cmp);
    let gaps: Vec<f64> = values.windows(2).map(|w| w[1] - w[0]).collect();
    if gaps.iter().any(|g| *g <= 0.0) {
        return Some(format!("repeated labels: {labels:?}"));
    }
    if linear && gaps.iter().any(|g| (g - gaps[0]).abs() > 1e-9 * gaps[0]) {
        return Some(format!("unevenly spaced: {labels:?}"));
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn texts_of_plotters_and_hand_written_svg() {
        let svg = r#"<svg><text x="10" y="20" dy="0.76em" text-anchor="middle" font-size="15">0.5</text>
<text x="4.5" y="30.0" text-anchor="end">-1</text>
<text x="16" y="240" text-anchor="middle" transform="rotate(-90 16 240)">ε_n^HS &amp; more</text>
<text x="1" y="2">legend</text></svg>"#;
        let t = texts(svg);
        assert_eq!(t.len(), 4);
        assert_eq!(
            (t[0].x, t[0].y, t[0].anchor.as_str()),
            (10.0, 20.0, "middle")
        );
        assert!(t[2].rotated && t[2].text == "ε_n^HS & more");
        assert_eq!(t[3].anchor, "start");
        assert_eq!(tick_labels(svg), (vec!["0.5".into()], vec!["-1".into()]));
    }

    #[test]
    fn round_axes_and_the_ways_they_are_not() {
        let s = |v: &[&str]| v.iter().map(|x| x.to_string()).collect::<Vec<_>>();
        assert_eq!(round_axis_problem(&s(&["0", "0.25", "0.5"]), true), None);
        assert_eq!(round_axis_problem(&s(&["10", "100", "1000"]), false), None);
        assert!(round_axis_problem(&s(&["0.599", "0.799"]), true).is_some());
        assert!(round_axis_problem(&s(&["0.5995", "0.6", "0.7"]), true).is_some());
        assert!(round_axis_problem(&s(&["1", "2", "4"]), true).is_some());
        assert!(round_axis_problem(&s(&["1", "1", "2"]), false).is_some());
        assert_eq!(significant_digits("2.5e-4"), 2);
        assert_eq!(significant_digits("0.275"), 3);
        assert_eq!(significant_digits("100"), 1);
    }
}
