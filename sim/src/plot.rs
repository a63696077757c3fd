//! SVG line charts written by hand, so that every coordinate is sub-pixel, every curve
//! has a line style as well as a colour, and the legend sits beside the data.
//!
//! The output is deterministic: coordinates are printed to 0.1 px, and every sample
//! becomes one point, so that the number of points never depends on the data; the
//! drift check of the report (`paper::drift`) relies on that.

use anyhow::{Result, bail};
use std::fmt::Write as _;

/// One named curve of (x, y) points.
#[derive(Debug, Clone)]
pub struct Series {
    /// The legend label; `_x` marks a subscript, as in `S_sin`.
    pub label: String,
    /// The points, in increasing x.
    pub points: Vec<(f64, f64)>,
}

/// One panel: a title, axis labels and its curves.
#[derive(Debug, Clone)]
pub struct Panel {
    /// The caption above the panel.
    pub title: String,
    /// The x-axis label with its symbol and unit, e.g. `N (orbits)`.
    pub x_label: String,
    /// The y-axis label with its symbol and unit, e.g. `θ (rad)`; a common power of ten
    /// of the tick labels is put into the unit.
    pub y_label: String,
    /// The curves.
    pub series: Vec<Series>,
}

/// A colour and a dash pattern per curve, so that curves stay apart in grey print.
const STYLES: [(&str, &str); 5] = [
    ("#000000", ""),
    ("#c0392b", "7 3"),
    ("#1f5fbf", "2 2.5"),
    ("#1e8449", "9 3 2 3"),
    ("#8e44ad", "4 4"),
];

/// Margins around a panel's plot area, px: left (tick labels and y label), right
/// (the legend), top (the title) and bottom (tick labels and x label).
const LEFT: f64 = 78.0;
const RIGHT: f64 = 150.0;
const TOP: f64 = 30.0;
const BOTTOM: f64 = 46.0;
const FONT: &str = "DejaVu Sans, Helvetica, Arial, sans-serif";

/// Renders panels stacked vertically into one SVG document.
pub fn render(panels: &[Panel], width: u32, panel_height: u32) -> Result<String> {
    let (w, ph) = (f64::from(width), f64::from(panel_height));
    let h = ph * panels.len() as f64;
    let mut svg = String::new();
    writeln!(
        svg,
        "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{width}\" height=\"{h}\" \
         viewBox=\"0 0 {width} {h}\" font-family=\"{FONT}\">"
    )?;
    writeln!(
        svg,
        "<rect width=\"{width}\" height=\"{h}\" fill=\"#ffffff\"/>"
    )?;
    for (i, panel) in panels.iter().enumerate() {
        let frame = Frame {
            x0: LEFT,
            x1: w - RIGHT,
            y0: ph * i as f64 + TOP,
            y1: ph * (i + 1) as f64 - BOTTOM,
        };
        draw_panel(&mut svg, panel, &frame, i)?;
    }
    svg.push_str("</svg>\n");
    Ok(svg)
}

/// The plot area of one panel, px.
#[derive(Debug, Clone, Copy)]
struct Frame {
    x0: f64,
    x1: f64,
    y0: f64,
    y1: f64,
}

/// An axis: its data range, ticks and how tick values are printed.
#[derive(Debug, Clone, PartialEq)]
struct Axis {
    lo: f64,
    hi: f64,
    ticks: Vec<f64>,
    /// Decimals of the tick labels after dividing by 10^`exponent`.
    decimals: usize,
    /// The common power of ten taken out of the tick labels.
    exponent: i32,
}

/// A "nice" tick step (1, 2 or 5 times a power of ten) giving about `target` intervals.
fn nice_step(span: f64, target: f64) -> f64 {
    let raw = span / target;
    let mag = 10f64.powf(raw.log10().floor());
    let m = raw / mag;
    let nice = if m < 1.5 {
        1.0
    } else if m < 3.0 {
        2.0
    } else if m < 7.0 {
        5.0
    } else {
        10.0
    };
    nice * mag
}

impl Axis {
    /// An axis over [lo, hi]; `extend` widens it outwards to whole ticks (the y axis),
    /// otherwise the data range is kept and ticks are placed inside it (the x axis).
    fn new(lo: f64, hi: f64, target: f64, extend: bool) -> Self {
        let (lo, hi) = if hi - lo > 1e-300 * hi.abs().max(1.0) {
            (lo, hi)
        } else {
            let pad = if lo == 0.0 { 1.0 } else { 0.05 * lo.abs() };
            (lo - pad, hi + pad)
        };
        let step = nice_step(hi - lo, target);
        // A relative slack keeps a data end that sits on a tick, up to rounding, on it.
        let eps = 1e-9 * step;
        let first = ((lo - eps) / step).ceil() as i64;
        let last = ((hi + eps) / step).floor() as i64;
        let (lo, hi, first, last) = if extend {
            let a = ((lo + eps) / step).floor() as i64;
            let b = ((hi - eps) / step).ceil() as i64;
            (a as f64 * step, b as f64 * step, a, b)
        } else {
            (lo, hi, first, last)
        };
        let ticks = (first..=last).map(|k| k as f64 * step).collect();
        let largest = lo.abs().max(hi.abs());
        let exponent = if !(1e-2..1e5).contains(&largest) {
            largest.log10().floor() as i32
        } else {
            0
        };
        let scaled = step / 10f64.powi(exponent);
        let decimals = (-(scaled.log10() + 1e-9).floor()).max(0.0) as usize;
        Self {
            lo,
            hi,
            ticks,
            decimals,
            exponent,
        }
    }

    /// The tick label of `v`: no trailing `.0`, no `-0`, and a true minus sign.
    fn label(&self, v: f64) -> String {
        let scaled = v / 10f64.powi(self.exponent);
        let s = format!("{:.*}", self.decimals, scaled);
        let zero = s
            .trim_start_matches('-')
            .chars()
            .all(|c| c == '0' || c == '.');
        if zero {
            "0".to_string()
        } else {
            s.replace('-', "−")
        }
    }

    /// The unit suffix for the common power of ten, e.g. `10⁻⁵`, or `None`.
    fn power(&self) -> Option<String> {
        (self.exponent != 0).then(|| format!("10{}", superscript(self.exponent)))
    }
}

/// An integer in Unicode superscript digits, with a superscript minus.
fn superscript(n: i32) -> String {
    const DIGITS: [char; 10] = ['⁰', '¹', '²', '³', '⁴', '⁵', '⁶', '⁷', '⁸', '⁹'];
    let mut s = String::new();
    if n < 0 {
        s.push('⁻');
    }
    for c in n.unsigned_abs().to_string().chars() {
        s.push(DIGITS[c as usize - '0' as usize]);
    }
    s
}

/// An axis label with the common power of ten of its ticks moved into the unit:
/// `Δθ (rad)` with 10⁻⁵ becomes `Δθ (10⁻⁵ rad)`; a label without a unit gains one.
fn with_power(label: &str, power: Option<String>) -> String {
    let Some(p) = power else {
        return label.to_string();
    };
    match label.rfind(" (") {
        Some(i) if label.ends_with(')') => {
            format!("{} ({p} {}", &label[..i], &label[i + 2..])
        }
        _ => format!("{label} (×{p})"),
    }
}

/// Text with `_x` subscripts as SVG `tspan`s, and `&`, `<`, `>` escaped.
fn markup(text: &str) -> String {
    let mut out = String::new();
    let mut chars = text.chars().peekable();
    while let Some(c) = chars.next() {
        match c {
            '_' if chars.peek().is_some_and(|n| n.is_alphanumeric()) => {
                out.push_str("<tspan baseline-shift=\"sub\" font-size=\"75%\">");
                while let Some(&n) = chars.peek() {
                    if !n.is_alphanumeric() {
                        break;
                    }
                    out.push(n);
                    chars.next();
                }
                out.push_str("</tspan>");
            }
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            _ => out.push(c),
        }
    }
    out
}

/// The smallest and largest x and y over all curves of a panel.
fn extent(panel: &Panel) -> Result<(f64, f64, f64, f64)> {
    let (mut x0, mut x1, mut y0, mut y1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
    for &(x, y) in panel.series.iter().flat_map(|s| s.points.iter()) {
        if !(x.is_finite() && y.is_finite()) {
            bail!("plot {}: a point ({x}, {y}) is not finite", panel.title);
        }
        x0 = x0.min(x);
        x1 = x1.max(x);
        y0 = y0.min(y);
        y1 = y1.max(y);
    }
    if x0 > x1 {
        bail!("plot {}: no points", panel.title);
    }
    Ok((x0, x1, y0, y1))
}

/// Draws one panel: frame, ticks, labels, curves clipped to the frame, and the legend
/// to the right of the frame.
fn draw_panel(svg: &mut String, panel: &Panel, f: &Frame, index: usize) -> Result<()> {
    let (x0, x1, y0, y1) = extent(panel)?;
    let xa = Axis::new(x0, x1, 8.0, false);
    let ya = Axis::new(y0, y1, 5.0, true);
    let sx = |x: f64| f.x0 + (x - xa.lo) / (xa.hi - xa.lo) * (f.x1 - f.x0);
    let sy = |y: f64| f.y1 - (y - ya.lo) / (ya.hi - ya.lo) * (f.y1 - f.y0);
    let (cx, cy) = (0.5 * (f.x0 + f.x1), 0.5 * (f.y0 + f.y1));
    writeln!(
        svg,
        "<text x=\"{cx:.1}\" y=\"{:.1}\" font-size=\"15\" text-anchor=\"middle\">{}</text>",
        f.y0 - 10.0,
        markup(&panel.title)
    )?;
    for &t in &ya.ticks {
        let y = sy(t);
        writeln!(
            svg,
            "<line x1=\"{:.1}\" y1=\"{y:.1}\" x2=\"{:.1}\" y2=\"{y:.1}\" stroke=\"#e3e3e3\"/>\
             <text x=\"{:.1}\" y=\"{:.1}\" font-size=\"12\" text-anchor=\"end\">{}</text>",
            f.x0,
            f.x1,
            f.x0 - 6.0,
            y + 4.0,
            ya.label(t)
        )?;
    }
    for &t in &xa.ticks {
        let x = sx(t);
        writeln!(
            svg,
            "<line x1=\"{x:.1}\" y1=\"{:.1}\" x2=\"{x:.1}\" y2=\"{:.1}\" stroke=\"#e3e3e3\"/>\
             <text x=\"{x:.1}\" y=\"{:.1}\" font-size=\"12\" text-anchor=\"middle\">{}</text>",
            f.y0,
            f.y1,
            f.y1 + 17.0,
            xa.label(t)
        )?;
    }
    writeln!(
        svg,
        "<rect x=\"{:.1}\" y=\"{:.1}\" width=\"{:.1}\" height=\"{:.1}\" fill=\"none\" stroke=\"#000000\"/>",
        f.x0,
        f.y0,
        f.x1 - f.x0,
        f.y1 - f.y0
    )?;
    writeln!(
        svg,
        "<text x=\"{cx:.1}\" y=\"{:.1}\" font-size=\"13\" text-anchor=\"middle\">{}</text>",
        f.y1 + 36.0,
        markup(&with_power(&panel.x_label, xa.power()))
    )?;
    writeln!(
        svg,
        "<text transform=\"translate({:.1} {cy:.1}) rotate(-90)\" font-size=\"13\" \
         text-anchor=\"middle\">{}</text>",
        f.x0 - 58.0,
        markup(&with_power(&panel.y_label, ya.power()))
    )?;
    writeln!(
        svg,
        "<clipPath id=\"c{index}\"><rect x=\"{:.1}\" y=\"{:.1}\" width=\"{:.1}\" height=\"{:.1}\"/></clipPath>",
        f.x0,
        f.y0,
        f.x1 - f.x0,
        f.y1 - f.y0
    )?;
    for (i, s) in panel.series.iter().enumerate() {
        let (colour, dash) = STYLES[i % STYLES.len()];
        write!(
            svg,
            "<polyline clip-path=\"url(#c{index})\" fill=\"none\" stroke=\"{colour}\" \
             stroke-width=\"1.3\" stroke-linejoin=\"round\"{} points=\"",
            dash_attr(dash)
        )?;
        for (j, &(x, y)) in s.points.iter().enumerate() {
            if j > 0 {
                svg.push(' ');
            }
            push_tenths(svg, sx(x));
            svg.push(',');
            push_tenths(svg, sy(y));
        }
        svg.push_str("\"/>\n");
        legend_entry(svg, f, i, &s.label, colour, dash)?;
    }
    Ok(())
}

/// Appends `v` rounded to 0.1 by integer arithmetic: exact, and several times faster
/// than formatting a float, which matters for the report's 150,000 points. Coordinates
/// lie within the document, so the integer cannot overflow.
fn push_tenths(out: &mut String, v: f64) {
    let t = round_half_away(v * 10.0);
    if t < 0 {
        out.push('-');
    }
    let a = t.unsigned_abs();
    if a < 10_000 {
        // The common case, below 1000 px: up to four digits without a loop.
        let (int, tenth) = ((a / 10) as u32, (a % 10) as u32);
        let digit = |d: u32| char::from_digit(d, 10).unwrap_or('0');
        if int >= 100 {
            out.push(digit(int / 100));
        }
        if int >= 10 {
            out.push(digit(int / 10 % 10));
        }
        out.push(digit(int % 10));
        out.push('.');
        out.push(digit(tenth));
        return;
    }
    push_uint(out, a / 10);
    out.push('.');
    out.push(char::from(b'0' + (a % 10) as u8));
}

/// `x.round() as i64` for |x| < 2⁵², without the call into libm that `round` is on
/// x86-64 without SSE4.1: x − trunc x is exact there, so comparing it with ±½ rounds
/// half away from zero exactly as `round` does.
fn round_half_away(x: f64) -> i64 {
    let t = x as i64;
    let frac = x - t as f64;
    if frac >= 0.5 {
        t + 1
    } else if frac <= -0.5 {
        t - 1
    } else {
        t
    }
}

/// The decimal digits of `v`, written into `buf`: integer printing without the
/// formatting machinery, which the report would otherwise enter some 400,000 times.
pub(crate) fn uint_digits(mut v: u64, buf: &mut [u8; 20]) -> &str {
    let mut i = buf.len();
    loop {
        i -= 1;
        buf[i] = b'0' + (v % 10) as u8;
        v /= 10;
        if v == 0 {
            break;
        }
    }
    // Only ASCII digits were written, so the slice is always valid UTF-8.
    std::str::from_utf8(&buf[i..]).unwrap_or_default()
}

/// Appends the decimal digits of `v` (see [`uint_digits`]).
pub(crate) fn push_uint(out: &mut String, v: u64) {
    out.push_str(uint_digits(v, &mut [0; 20]));
}

/// The `stroke-dasharray` attribute of a dash pattern, empty for a solid line.
fn dash_attr(dash: &str) -> String {
    if dash.is_empty() {
        String::new()
    } else {
        format!(" stroke-dasharray=\"{dash}\"")
    }
}

/// One legend line beside the frame, at the top right, outside the data.
fn legend_entry(
    svg: &mut String,
    f: &Frame,
    i: usize,
    label: &str,
    colour: &str,
    dash: &str,
) -> Result<()> {
    let y = f.y0 + 12.0 + 20.0 * i as f64;
    let x = f.x1 + 14.0;
    writeln!(
        svg,
        "<line x1=\"{x:.1}\" y1=\"{y:.1}\" x2=\"{:.1}\" y2=\"{y:.1}\" stroke=\"{colour}\" \
         stroke-width=\"1.6\"{}/><text x=\"{:.1}\" y=\"{:.1}\" font-size=\"13\">{}</text>",
        x + 34.0,
        dash_attr(dash),
        x + 42.0,
        y + 4.5,
        markup(label)
    )?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The hand-written rounding is `round` at ties, beside them and across zero.
    #[test]
    fn round_half_away_is_round() {
        for i in -40_000..40_000 {
            let x = f64::from(i) / 8.0;
            for v in [x, x.next_up(), x.next_down(), x * 1.000_000_1] {
                assert_eq!(round_half_away(v), v.round() as i64, "{v}");
            }
        }
        for v in [
            0.499_999_999_999_999_94,
            -0.499_999_999_999_999_94,
            2.5e15 + 0.5,
        ] {
            assert_eq!(round_half_away(v), v.round() as i64, "{v}");
        }
    }

    /// Tick labels have no trailing `.0` and no `-0`, and the x axis labels both ends.
    #[test]
    fn tick_labels_are_clean() {
        let x = Axis::new(0.0, 20.0, 8.0, false);
        let labels: Vec<String> = x.ticks.iter().map(|&t| x.label(t)).collect();
        assert_eq!(labels.first().map(String::as_str), Some("0"));
        assert_eq!(labels.last().map(String::as_str), Some("20"));
        let y = Axis::new(8.3, 151.0, 5.0, true);
        let labels: Vec<String> = y.ticks.iter().map(|&t| y.label(t)).collect();
        assert!(labels.contains(&"140".to_string()), "{labels:?}");
        assert!(labels.iter().all(|l| !l.ends_with(".0")), "{labels:?}");
        let z = Axis::new(-0.1, 0.1, 5.0, true);
        let labels: Vec<String> = z.ticks.iter().map(|&t| z.label(t)).collect();
        assert!(labels.contains(&"0".to_string()), "{labels:?}");
        assert!(
            labels.iter().all(|l| l != "-0" && l != "−0.0"),
            "{labels:?}"
        );
        // One number of decimals per axis, with a true minus sign.
        assert!(labels.contains(&"−0.10".to_string()), "{labels:?}");
    }

    /// Coordinates are rounded to 0.1 px, half away from zero, with no `-0.0`.
    #[test]
    fn tenths() {
        let mut s = String::new();
        for v in [
            12.34, 12.36, -0.04, -3.26, 0.0, 799.96, 5.0, 100.04, 1234.56, -20000.0,
        ] {
            push_tenths(&mut s, v);
            s.push(' ');
        }
        assert_eq!(s, "12.3 12.4 0.0 -3.3 0.0 800.0 5.0 100.0 1234.6 -20000.0 ");
    }

    /// Integers print as `Display` prints them, from 0 to u64::MAX.
    #[test]
    fn uints() {
        for v in [0, 7, 10, 99, 1234567, u64::MAX] {
            let mut s = String::from("x");
            push_uint(&mut s, v);
            assert_eq!(s, format!("x{v}"));
        }
    }

    /// A tiny range takes its power of ten into the axis unit.
    #[test]
    fn small_ranges_move_the_power_into_the_unit() {
        let y = Axis::new(-3.2e-5, 4.1e-5, 5.0, true);
        assert_eq!(y.exponent, -5);
        assert_eq!(
            with_power("Δθ (rad)", y.power()),
            "Δθ (10⁻⁵ rad)".to_string()
        );
        assert!(y.ticks.iter().any(|&t| y.label(t) == "2"), "{y:?}");
    }

    /// The SVG has a legend outside the frame, sub-pixel coordinates and dashed curves.
    #[test]
    fn svg_has_outside_legend_and_sub_pixel_points() {
        let panel = Panel {
            title: "t".into(),
            x_label: "N (orbits)".into(),
            y_label: "S (km)".into(),
            series: vec![
                Series {
                    label: "S_a".into(),
                    points: (0..50)
                        .map(|i| (i as f64 / 7.0, (i as f64).sqrt()))
                        .collect(),
                },
                Series {
                    label: "S_b".into(),
                    points: (0..50).map(|i| (i as f64 / 7.0, 0.5 * i as f64)).collect(),
                },
            ],
        };
        let svg = render(&[panel], 800, 400).unwrap();
        assert!(svg.contains("stroke-dasharray"), "{svg}");
        assert!(svg.contains("baseline-shift=\"sub\""));
        let points = svg.split("points=\"").nth(1).unwrap();
        assert!(points.split(' ').any(|p| !p.contains(".0,")), "{points}");
        // The legend's text starts right of the frame's right edge.
        let frame_right = 800.0 - RIGHT;
        let legend_x: f64 = svg
            .split("<text x=\"")
            .filter_map(|t| t.split('"').next()?.parse().ok())
            .fold(0.0, f64::max);
        assert!(legend_x > frame_right, "{legend_x}");
        assert!(render(&[], 800, 400).unwrap().starts_with("<svg"));
    }
}
