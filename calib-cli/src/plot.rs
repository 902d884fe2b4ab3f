//! The figures of every command (`demo`, `plan`, the HTML report): one chart type, drawn as SVG
//! with plotters.
//!
//! A [`Chart`] is a titled panel with its series and marks; [`svg`] stacks panels into one SVG
//! document. Each panel's legend is a row above its plot area, so that it never covers points.

use plotters::coord::Shift;
use plotters::prelude::*;

use crate::error::{CliError, Result};

/// The colour of "before" (nominal model) data.
pub(crate) const BEFORE: RGBColor = RGBColor(214, 39, 40);
/// The colour of "after" (calibrated model) data.
pub(crate) const AFTER: RGBColor = RGBColor(31, 119, 180);
/// A third colour (selections, chosen values).
pub(crate) const ACCENT: RGBColor = RGBColor(44, 160, 44);
/// Grey, for reference lines.
pub(crate) const GREY: RGBColor = RGBColor(120, 120, 120);

/// How a series is drawn.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum Style {
    /// Points joined by a line.
    Line,
    /// Points only.
    Points,
    /// Points joined by a line, each point marked.
    LinePoints,
    /// Bars from 0 (linear y axes), each `width` wide on the x axis, centred on the point.
    Bars {
        /// Bar width in x units.
        width: f64,
    },
}

/// One series of a chart.
#[derive(Clone, Debug)]
pub(crate) struct Series {
    pub(crate) label: String,
    pub(crate) points: Vec<(f64, f64)>,
    pub(crate) color: RGBColor,
    pub(crate) style: Style,
}

impl Series {
    pub(crate) fn new(
        label: impl Into<String>,
        points: Vec<(f64, f64)>,
        color: RGBColor,
        style: Style,
    ) -> Self {
        Series {
            label: label.into(),
            points,
            color,
            style,
        }
    }
}

/// A reference line across the plot, labelled in the legend.
#[derive(Clone, Debug)]
pub(crate) enum Mark {
    /// At this x.
    Vertical(f64, String),
    /// At this y.
    Horizontal(f64, String),
}

/// One panel.
#[derive(Clone, Debug, Default)]
pub(crate) struct Chart {
    pub(crate) title: String,
    pub(crate) x_label: String,
    pub(crate) y_label: String,
    pub(crate) x_log: bool,
    pub(crate) y_log: bool,
    /// Whole numbers on the x axis (pose numbers): labels without decimals.
    pub(crate) x_integer: bool,
    pub(crate) series: Vec<Series>,
    pub(crate) marks: Vec<Mark>,
}

/// Smallest value shown on a log axis (data at or below it are drawn at it).
const LOG_FLOOR: f64 = 1e-16;

/// The axis range of `values`: padded by 5 % (linear) or a factor 1.5 (log).
fn range(values: impl Iterator<Item = f64>, log: bool, from_zero: bool) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in values.filter(|v| v.is_finite()) {
        let v = if log { v.max(LOG_FLOOR) } else { v };
        lo = lo.min(v);
        hi = hi.max(v);
    }
    if from_zero && !log {
        lo = lo.min(0.0);
    }
    if lo > hi {
        return if log { (0.1, 10.0) } else { (0.0, 1.0) };
    }
    if log {
        if hi / lo < 10.0 {
            let mid = (hi * lo).sqrt();
            (mid / 4.0, mid * 4.0)
        } else {
            (lo / 1.5, hi * 1.5)
        }
    } else {
        let pad = if hi > lo {
            0.05 * (hi - lo)
        } else {
            0.5 * hi.abs().max(1.0)
        };
        let lo = if from_zero && lo >= 0.0 { lo } else { lo - pad };
        (lo, hi + pad)
    }
}

fn plot_err(title: &str, e: impl core::fmt::Display) -> CliError {
    CliError::new(format!("figure `{title}`: {e}"))
}

/// Panels stacked vertically in one SVG document of `size` pixels, under an optional title.
pub(crate) fn svg(size: (u32, u32), title: Option<&str>, charts: &[Chart]) -> Result<String> {
    let mut out = String::new();
    {
        let name = title.unwrap_or("chart");
        let root = SVGBackend::with_string(&mut out, size).into_drawing_area();
        root.fill(&WHITE).map_err(|e| plot_err(name, e))?;
        let body = match title {
            Some(t) => {
                let (top, rest) = root.split_vertically(36);
                top.titled(t, ("sans-serif", 20))
                    .map_err(|e| plot_err(name, e))?;
                rest
            }
            None => root.clone(),
        };
        let count = charts.len().max(1);
        for (chart, area) in charts.iter().zip(body.split_evenly((count, 1))) {
            draw(&area, chart)?;
        }
        root.present().map_err(|e| plot_err(name, e))?;
    }
    Ok(out)
}

/// The legend row: a swatch and the label of every series and mark, left to right.
fn legend(area: &DrawingArea<SVGBackend<'_>, Shift>, chart: &Chart) -> Result<()> {
    let mut x = 80i32;
    let y = 10i32;
    let font = ("sans-serif", 14).into_font();
    let mut entries: Vec<(String, RGBColor, bool)> = chart
        .series
        .iter()
        .map(|s| (s.label.clone(), s.color, matches!(s.style, Style::Points)))
        .collect();
    for m in &chart.marks {
        let (Mark::Vertical(_, l) | Mark::Horizontal(_, l)) = m;
        entries.push((l.clone(), GREY, false));
    }
    for (label, color, dot) in entries.iter().filter(|e| !e.0.is_empty()) {
        let swatch: Result<()> = if *dot {
            area.draw(&Circle::new((x + 8, y), 4, color.filled()))
                .map_err(|e| plot_err(&chart.title, e))
        } else {
            area.draw(&PathElement::new(
                vec![(x, y), (x + 18, y)],
                color.stroke_width(2),
            ))
            .map_err(|e| plot_err(&chart.title, e))
        };
        swatch?;
        area.draw(&Text::new(label.clone(), (x + 24, y - 7), font.clone()))
            .map_err(|e| plot_err(&chart.title, e))?;
        let width = area
            .estimate_text_size(label, &TextStyle::from(font.clone()))
            .map_or(8 * label.len() as u32, |s| s.0);
        x += 24 + width as i32 + 24;
    }
    Ok(())
}

/// Draws one chart on `area`.
fn draw(area: &DrawingArea<SVGBackend<'_>, Shift>, chart: &Chart) -> Result<()> {
    let title = chart.title.as_str();
    let (head, plot) = area.split_vertically(if title.is_empty() { 20 } else { 44 });
    let (caption, legend_row) = head.split_vertically(if title.is_empty() { 0 } else { 24 });
    if !title.is_empty() {
        caption
            .titled(title, ("sans-serif", 16))
            .map_err(|e| plot_err(title, e))?;
    }
    legend(&legend_row, chart)?;
    let bars = chart
        .series
        .iter()
        .any(|s| matches!(s.style, Style::Bars { .. }));
    let half_bar = chart
        .series
        .iter()
        .filter_map(|s| match s.style {
            Style::Bars { width } => Some(width / 2.0),
            _ => None,
        })
        .fold(0.0, f64::max);
    let xs = chart
        .series
        .iter()
        .flat_map(|s| s.points.iter().map(|p| p.0));
    let xs = xs.chain(chart.marks.iter().filter_map(|m| match m {
        Mark::Vertical(x, _) => Some(*x),
        Mark::Horizontal(..) => None,
    }));
    let (mut x0, mut x1) = if chart.x_integer {
        let (lo, hi) = xs
            .filter(|x| x.is_finite())
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), x| {
                (l.min(x), h.max(x))
            });
        if lo <= hi {
            (lo.floor() - 0.5, hi.ceil() + 0.5)
        } else {
            (0.5, 1.5)
        }
    } else {
        range(xs, chart.x_log, false)
    };
    if bars {
        let (lo, hi) = range(
            chart
                .series
                .iter()
                .flat_map(|s| s.points.iter().map(|p| p.0)),
            false,
            false,
        );
        x0 = x0.min(lo - half_bar);
        x1 = x1.max(hi + half_bar);
    }
    let ys = chart
        .series
        .iter()
        .flat_map(|s| s.points.iter().map(|p| p.1));
    let ys = ys.chain(chart.marks.iter().filter_map(|m| match m {
        Mark::Horizontal(y, _) => Some(*y),
        Mark::Vertical(..) => None,
    }));
    let (y0, y1) = range(ys, chart.y_log, bars);
    let mut builder = ChartBuilder::on(&plot);
    builder
        .margin_left(8)
        .margin_right(20)
        .margin_bottom(6)
        .x_label_area_size(40)
        .y_label_area_size(76);
    macro_rules! finish {
        ($c:expr) => {{
            let mut c = $c.map_err(|e| plot_err(title, e))?;
            let int_fmt = |v: &f64| format!("{v:.0}");
            let log_fmt = |v: &f64| format!("{v:.0e}");
            let plain = |v: &f64| {
                let a = v.abs();
                if a != 0.0 && !(1e-3..1e5).contains(&a) {
                    format!("{v:.1e}")
                } else {
                    format!("{}", (v * 1e6).round() / 1e6)
                }
            };
            let mut mesh = c.configure_mesh();
            mesh.x_desc(chart.x_label.as_str())
                .y_desc(chart.y_label.as_str())
                .light_line_style(WHITE.mix(0.0));
            if chart.x_integer {
                mesh.x_label_formatter(&int_fmt);
            } else if chart.x_log {
                mesh.x_label_formatter(&log_fmt);
            } else {
                mesh.x_label_formatter(&plain);
            }
            if chart.y_log {
                mesh.y_label_formatter(&log_fmt);
            } else {
                mesh.y_label_formatter(&plain);
            }
            mesh.draw().map_err(|e| plot_err(title, e))?;
            let floor = |y: f64| if chart.y_log { y.max(LOG_FLOOR) } else { y };
            for m in &chart.marks {
                let line = match *m {
                    Mark::Vertical(x, _) => vec![(x, y0), (x, y1)],
                    Mark::Horizontal(y, _) => vec![(x0, y), (x1, y)],
                };
                c.draw_series(LineSeries::new(line, GREY.stroke_width(1)))
                    .map_err(|e| plot_err(title, e))?;
            }
            for s in &chart.series {
                let pts: Vec<(f64, f64)> = s
                    .points
                    .iter()
                    .filter(|p| p.0.is_finite() && p.1.is_finite())
                    .map(|&(x, y)| (x, floor(y)))
                    .collect();
                match s.style {
                    Style::Bars { width } => {
                        c.draw_series(pts.iter().map(|&(x, y)| {
                            Rectangle::new(
                                [(x - width / 2.0, 0.0), (x + width / 2.0, y)],
                                s.color.mix(0.45).filled(),
                            )
                        }))
                        .map_err(|e| plot_err(title, e))?;
                    }
                    style => {
                        if matches!(style, Style::Line | Style::LinePoints) {
                            c.draw_series(LineSeries::new(pts.clone(), s.color.stroke_width(1)))
                                .map_err(|e| plot_err(title, e))?;
                        }
                        if matches!(style, Style::Points | Style::LinePoints) {
                            c.draw_series(pts.iter().map(|&p| Circle::new(p, 3, s.color.filled())))
                                .map_err(|e| plot_err(title, e))?;
                        }
                    }
                }
            }
        }};
    }
    match (chart.x_log, chart.y_log) {
        (false, false) => finish!(builder.build_cartesian_2d(x0..x1, y0..y1)),
        (true, false) => finish!(builder.build_cartesian_2d((x0..x1).log_scale(), y0..y1)),
        (false, true) => finish!(builder.build_cartesian_2d(x0..x1, (y0..y1).log_scale())),
        (true, true) => {
            finish!(builder.build_cartesian_2d((x0..x1).log_scale(), (y0..y1).log_scale()))
        }
    }
    Ok(())
}

/// Bins of a histogram of `values` over `[0, hi]`: `bins` centres and counts, and the width.
pub(crate) fn histogram(values: &[f64], hi: f64, bins: usize) -> (Vec<(f64, f64)>, f64) {
    let bins = bins.max(1);
    let width = if hi > 0.0 { hi / bins as f64 } else { 1.0 };
    let mut counts = vec![0usize; bins];
    for &v in values.iter().filter(|v| v.is_finite()) {
        let k = ((v / width) as usize).min(bins - 1);
        counts[k] += 1;
    }
    (
        counts
            .iter()
            .enumerate()
            .map(|(k, &c)| ((k as f64 + 0.5) * width, c as f64))
            .collect(),
        width,
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn histogram_counts_every_value_once() {
        let (bins, w) = histogram(&[0.0, 0.1, 0.5, 0.99, 1.0, 2.0, f64::NAN], 1.0, 4);
        assert_eq!(w, 0.25);
        let counts: Vec<f64> = bins.iter().map(|b| b.1).collect();
        assert_eq!(counts, [2.0, 0.0, 1.0, 3.0]);
    }

    #[test]
    fn ranges_pad_and_survive_empty_data() {
        assert_eq!(range([].into_iter(), false, false), (0.0, 1.0));
        assert_eq!(range([].into_iter(), true, false), (0.1, 10.0));
        let (lo, hi) = range([1.0, 3.0].into_iter(), false, true);
        assert_eq!(lo, 0.0);
        assert!(hi > 3.0);
        let (lo, hi) = range([1e-3, 1.0].into_iter(), true, false);
        assert!(lo < 1e-3 && hi > 1.0);
    }

    #[test]
    fn a_chart_is_an_svg_with_its_labels() {
        let c = Chart {
            title: "t".into(),
            x_label: "pose".into(),
            y_label: "error [mm]".into(),
            y_log: true,
            x_integer: true,
            series: vec![Series::new(
                "before",
                vec![(1.0, 0.5), (2.0, 0.25)],
                BEFORE,
                Style::LinePoints,
            )],
            marks: vec![Mark::Horizontal(0.3, "target".into())],
            ..Chart::default()
        };
        let s = svg((600, 300), Some("title"), &[c]).unwrap();
        assert!(s.starts_with("<svg") && s.contains("before") && s.contains("target"));
        assert!(s.contains("<circle"));
        // Integer x labels: no `2.0`.
        assert!(!s.contains(">2.0<"), "{s}");
    }
}
