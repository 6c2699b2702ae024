//! How the suites report: latency percentiles from an HdrHistogram, small
//! sample summaries, human-readable durations, and hand-written SVG plots.

use std::fmt::Write as _;

use hdrhistogram::Histogram;
use serde::{Deserialize, Serialize};

/// Percentiles of a latency distribution, in nanoseconds. Promises
/// `p50_ns <= p99_ns <= p99_9_ns <= max_ns` and `count > 0`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Latency {
    /// Values recorded.
    pub count: u64,
    /// Median.
    pub p50_ns: u64,
    /// 99th percentile.
    pub p99_ns: u64,
    /// 99.9th percentile.
    pub p99_9_ns: u64,
    /// Largest value.
    pub max_ns: u64,
    /// Arithmetic mean.
    pub mean_ns: f64,
}

/// A histogram for nanosecond latencies: 1 ns to 100 s, 3 significant
/// digits (`saturating_record` clamps anything beyond).
pub fn histogram() -> Histogram<u64> {
    Histogram::new_with_bounds(1, 100_000_000_000, 3).expect("constant bounds: 1 <= 2 * 1 <= 1e11, 3 digits")
}

impl Latency {
    /// The percentiles of `h`, or `None` when it is empty.
    pub fn from_histogram(h: &Histogram<u64>) -> Option<Latency> {
        if h.is_empty() {
            return None;
        }
        let max = h.max();
        let q = |x: f64| h.value_at_quantile(x).min(max);
        Some(Latency {
            count: h.len(),
            p50_ns: q(0.5),
            p99_ns: q(0.99),
            p99_9_ns: q(0.999),
            max_ns: max,
            mean_ns: h.mean(),
        })
    }
}

/// A summary of a few timed repetitions, in nanoseconds. Promises
/// `min_ns <= median_ns <= max_ns` and `count > 0`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Stats {
    /// Repetitions.
    pub count: u64,
    /// Fastest.
    pub min_ns: u64,
    /// Median (the lower middle value for an even count).
    pub median_ns: u64,
    /// Slowest.
    pub max_ns: u64,
}

impl Stats {
    /// The summary of `samples`, or `None` when there are none.
    pub fn from_ns(samples: &[u64]) -> Option<Stats> {
        let mut v = samples.to_vec();
        v.sort_unstable();
        Some(Stats {
            count: v.len() as u64,
            min_ns: *v.first()?,
            median_ns: v[(v.len() - 1) / 2],
            max_ns: *v.last()?,
        })
    }
}

/// `850 ns`, `12.3 µs`, `4.56 ms`, `1.2 s`: three significant digits, trailing zeros dropped.
pub fn fmt_ns(ns: f64) -> String {
    let (v, unit) = if ns < 1e3 {
        (ns, "ns")
    } else if ns < 1e6 {
        (ns / 1e3, "µs")
    } else if ns < 1e9 {
        (ns / 1e6, "ms")
    } else {
        (ns / 1e9, "s")
    };
    format!("{} {unit}", sig3(v))
}

/// `0.14×`, `2.9×`, `98×`, `1840×`: a ratio to three significant digits.
pub fn fmt_ratio(r: f64) -> String {
    format!("{}×", sig3(r))
}

/// `v` to three significant digits (no exponent), trailing zeros dropped.
fn sig3(v: f64) -> String {
    let decimals = if v >= 100.0 {
        0
    } else if v >= 10.0 {
        1
    } else {
        2
    };
    let s = format!("{v:.decimals$}");
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    }
}

/// `1 MB`, `176 MB`, `1.07 GB` (decimal units, three significant digits).
pub fn fmt_bytes(b: u64) -> String {
    let b = b as f64;
    if b < 1e6 {
        format!("{} kB", sig3(b / 1e3))
    } else if b < 1e9 {
        format!("{} MB", sig3(b / 1e6))
    } else {
        format!("{} GB", sig3(b / 1e9))
    }
}

/// One line of a plot: a name and its points.
#[derive(Clone, Debug)]
pub struct Series {
    /// Legend text.
    pub name: String,
    /// `(x, y)` points, both positive.
    pub points: Vec<(f64, f64)>,
}

const COLOURS: [&str; 8] = [
    "#1f77b4", "#d62728", "#2ca02c", "#ff7f0e", "#9467bd", "#8c564b", "#e377c2", "#17becf",
];
const W: f64 = 720.0;
const H: f64 = 440.0;
const LEFT: f64 = 80.0;
const RIGHT: f64 = 200.0;
const TOP: f64 = 40.0;
const BOTTOM: f64 = 60.0;

fn esc(s: &str) -> String {
    s.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;")
}

/// Decades `[lo, hi]` (powers of ten) covering the positive values given.
fn decades(values: impl Iterator<Item = f64>) -> (i32, i32) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in values.filter(|v| v.is_finite() && *v > 0.0) {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    if !lo.is_finite() {
        return (0, 1);
    }
    let (a, b) = (lo.log10().floor() as i32, hi.log10().ceil() as i32);
    (a, b.max(a + 1))
}

fn tick_label(e: i32, unit: &str) -> String {
    match unit {
        "s" => fmt_ns(10f64.powi(e) * 1e9),
        "ns" => fmt_ns(10f64.powi(e)),
        "B" => fmt_bytes(10f64.powi(e) as u64),
        _ => format!("1e{e}"),
    }
}

fn svg_open(out: &mut String, title: &str) {
    let _ = writeln!(
        out,
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{W}" height="{H}" viewBox="0 0 {W} {H}" font-family="sans-serif" font-size="12">"#
    );
    let _ = writeln!(out, r#"<rect width="{W}" height="{H}" fill="white"/>"#);
    let _ = writeln!(
        out,
        r#"<text x="{}" y="22" text-anchor="middle" font-size="15">{}</text>"#,
        (LEFT + W - RIGHT) / 2.0,
        esc(title)
    );
}

/// A log-log line plot; `x_unit`/`y_unit` are `s`, `ns`, `B` or anything
/// else (plain powers of ten) and pick the tick labels.
pub fn loglog_svg(
    title: &str,
    x_label: &str,
    x_unit: &str,
    y_label: &str,
    y_unit: &str,
    series: &[Series],
) -> String {
    let (x0, x1) = decades(series.iter().flat_map(|s| s.points.iter().map(|p| p.0)));
    let (y0, y1) = decades(series.iter().flat_map(|s| s.points.iter().map(|p| p.1)));
    let pw = W - LEFT - RIGHT;
    let ph = H - TOP - BOTTOM;
    let px = |x: f64| LEFT + (x.log10() - x0 as f64) / (x1 - x0) as f64 * pw;
    let py = |y: f64| TOP + ph - (y.log10() - y0 as f64) / (y1 - y0) as f64 * ph;
    let mut out = String::new();
    svg_open(&mut out, title);
    for e in x0..=x1 {
        let x = px(10f64.powi(e));
        let _ = writeln!(
            out,
            r##"<line x1="{x:.1}" y1="{TOP}" x2="{x:.1}" y2="{:.1}" stroke="#ddd"/><text x="{x:.1}" y="{:.1}" text-anchor="middle">{}</text>"##,
            TOP + ph,
            TOP + ph + 16.0,
            esc(&tick_label(e, x_unit))
        );
    }
    for e in y0..=y1 {
        let y = py(10f64.powi(e));
        let _ = writeln!(
            out,
            r##"<line x1="{LEFT}" y1="{y:.1}" x2="{:.1}" y2="{y:.1}" stroke="#ddd"/><text x="{:.1}" y="{:.1}" text-anchor="end">{}</text>"##,
            LEFT + pw,
            LEFT - 6.0,
            y + 4.0,
            esc(&tick_label(e, y_unit))
        );
    }
    let _ = writeln!(
        out,
        r#"<rect x="{LEFT}" y="{TOP}" width="{pw}" height="{ph}" fill="none" stroke="black"/>"#
    );
    let _ = writeln!(
        out,
        r#"<text x="{:.1}" y="{:.1}" text-anchor="middle">{}</text>"#,
        LEFT + pw / 2.0,
        H - 18.0,
        esc(x_label)
    );
    let _ = writeln!(
        out,
        r#"<text x="18" y="{:.1}" text-anchor="middle" transform="rotate(-90 18 {:.1})">{}</text>"#,
        TOP + ph / 2.0,
        TOP + ph / 2.0,
        esc(y_label)
    );
    for (k, s) in series.iter().enumerate() {
        let c = COLOURS[k % COLOURS.len()];
        let pts: Vec<String> = s
            .points
            .iter()
            .filter(|p| p.0 > 0.0 && p.1 > 0.0)
            .map(|p| format!("{:.1},{:.1}", px(p.0), py(p.1)))
            .collect();
        let _ = writeln!(
            out,
            r#"<polyline points="{}" fill="none" stroke="{c}" stroke-width="2"/>"#,
            pts.join(" ")
        );
        for p in &pts {
            let (x, y) = p.split_once(',').unwrap_or(("0", "0"));
            let _ = writeln!(out, r#"<circle cx="{x}" cy="{y}" r="3" fill="{c}"/>"#);
        }
        let ly = TOP + 10.0 + 18.0 * k as f64;
        let _ = writeln!(
            out,
            r#"<line x1="{:.1}" y1="{ly:.1}" x2="{:.1}" y2="{ly:.1}" stroke="{c}" stroke-width="2"/><text x="{:.1}" y="{:.1}">{}</text>"#,
            W - RIGHT + 12.0,
            W - RIGHT + 32.0,
            W - RIGHT + 38.0,
            ly + 4.0,
            esc(&s.name)
        );
    }
    out.push_str("</svg>\n");
    out
}

/// Grouped bars on a logarithmic nanosecond axis: one group per label, one
/// bar per `(legend, value)` in it, the same legends in every group.
pub fn bars_svg(title: &str, y_label: &str, groups: &[(String, Vec<(String, f64)>)]) -> String {
    let (y0, y1) = decades(groups.iter().flat_map(|g| g.1.iter().map(|b| b.1)));
    let legends: Vec<&str> = groups
        .first()
        .map(|g| g.1.iter().map(|b| b.0.as_str()).collect())
        .unwrap_or_default();
    let pw = W - LEFT - RIGHT;
    let ph = H - TOP - BOTTOM - 40.0;
    let py = |y: f64| TOP + ph - (y.max(10f64.powi(y0)).log10() - y0 as f64) / (y1 - y0) as f64 * ph;
    let mut out = String::new();
    svg_open(&mut out, title);
    for e in y0..=y1 {
        let y = py(10f64.powi(e));
        let _ = writeln!(
            out,
            r##"<line x1="{LEFT}" y1="{y:.1}" x2="{:.1}" y2="{y:.1}" stroke="#ddd"/><text x="{:.1}" y="{:.1}" text-anchor="end">{}</text>"##,
            LEFT + pw,
            LEFT - 6.0,
            y + 4.0,
            esc(&fmt_ns(10f64.powi(e)))
        );
    }
    let gw = pw / groups.len().max(1) as f64;
    let bw = (gw * 0.8) / legends.len().max(1) as f64;
    for (gi, (label, bars)) in groups.iter().enumerate() {
        let gx = LEFT + gi as f64 * gw + gw * 0.1;
        for (bi, (_, v)) in bars.iter().enumerate() {
            let c = COLOURS[bi % COLOURS.len()];
            let y = py(*v);
            let _ = writeln!(
                out,
                r#"<rect x="{:.1}" y="{y:.1}" width="{:.1}" height="{:.1}" fill="{c}"/>"#,
                gx + bi as f64 * bw,
                bw * 0.9,
                (TOP + ph - y).max(0.0)
            );
        }
        let lx = gx + gw * 0.4;
        let ly = TOP + ph + 12.0;
        let _ = writeln!(
            out,
            r#"<text x="{lx:.1}" y="{ly:.1}" text-anchor="end" font-size="10" transform="rotate(-40 {lx:.1} {ly:.1})">{}</text>"#,
            esc(label)
        );
    }
    let _ = writeln!(
        out,
        r#"<rect x="{LEFT}" y="{TOP}" width="{pw}" height="{ph}" fill="none" stroke="black"/>"#
    );
    let _ = writeln!(
        out,
        r#"<text x="18" y="{:.1}" text-anchor="middle" transform="rotate(-90 18 {:.1})">{}</text>"#,
        TOP + ph / 2.0,
        TOP + ph / 2.0,
        esc(y_label)
    );
    for (k, name) in legends.iter().enumerate() {
        let c = COLOURS[k % COLOURS.len()];
        let ly = TOP + 10.0 + 18.0 * k as f64;
        let _ = writeln!(
            out,
            r#"<rect x="{:.1}" y="{:.1}" width="14" height="10" fill="{c}"/><text x="{:.1}" y="{:.1}">{}</text>"#,
            W - RIGHT + 12.0,
            ly - 5.0,
            W - RIGHT + 32.0,
            ly + 4.0,
            esc(name)
        );
    }
    out.push_str("</svg>\n");
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn percentiles_are_ordered_and_counted() {
        let mut h = histogram();
        for v in 1..=10_000u64 {
            h.saturating_record(v * 37 % 9973 + 1);
        }
        let l = Latency::from_histogram(&h).unwrap();
        assert_eq!(l.count, 10_000);
        assert!(l.p50_ns > 4_000 && l.p50_ns < 6_000, "{l:?}");
        h.saturating_record(3_000_000_000);
        assert!(Latency::from_histogram(&h).unwrap().max_ns > 2_990_000_000);
        assert!(l.p50_ns <= l.p99_ns && l.p99_ns <= l.p99_9_ns && l.p99_9_ns <= l.max_ns);
    }

    #[test]
    fn stats_of_an_odd_count_take_the_middle_value() {
        let s = Stats::from_ns(&[5, 1, 3]).unwrap();
        assert_eq!((s.min_ns, s.median_ns, s.max_ns, s.count), (1, 3, 5, 3));
        assert!(Stats::from_ns(&[]).is_none());
    }

    #[test]
    fn durations_print_in_the_unit_that_fits() {
        assert_eq!(fmt_ns(850.0), "850 ns");
        assert_eq!(fmt_ns(12_300.0), "12.3 µs");
        assert_eq!(fmt_ns(1_000.0), "1 µs");
        assert_eq!(fmt_ns(4_560_000.0), "4.56 ms");
    }

    #[test]
    fn plots_are_closed_svg_documents() {
        let s = loglog_svg(
            "t",
            "x",
            "B",
            "y",
            "s",
            &[Series {
                name: "a<b".into(),
                points: vec![(1e3, 1e-3), (1e6, 1.0)],
            }],
        );
        assert!(s.starts_with("<svg") && s.ends_with("</svg>\n") && s.contains("a&lt;b"));
        let b = bars_svg(
            "t",
            "y",
            &[("g".into(), vec![("p50".into(), 100.0), ("p99".into(), 1e4)])],
        );
        assert!(b.starts_with("<svg") && b.ends_with("</svg>\n"));
    }
}
