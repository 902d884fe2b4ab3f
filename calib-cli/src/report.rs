//! The HTML report of `identify --report DIR` and `evaluate --report DIR`: one self-contained
//! page, `DIR/report.html` (inline SVG figures and CSS; no script, no network resource).
//!
//! It holds the summary of the run, the accuracy before and after, the figures (error per
//! pose in measurement order and sorted, a histogram of the error norms, the error against the
//! distance from the robot base, the cross-validation curve and the convergence history when
//! the model file records them), the parameter table, the worst poses with their CSV lines, and
//! the run's warnings.

use core::fmt::Write as _;
use std::path::{Path, PathBuf};

use calib::eval::ErrorStats;
use calib::Kinematics;
use nalgebra::Vector3;

use crate::analysis::pose_errors;
use crate::dispatch::with_robot;
use crate::error::{CliError, Result};
use crate::model::RobotModel;
use crate::plot::{self, Chart, Mark, Series, Style};
use crate::xml::escape as esc;

/// The file written in the report folder.
pub(crate) const FILE: &str = "report.html";

/// How many of the worst poses the report lists.
const WORST: usize = 15;

/// Per-pose errors of the poses a report shows.
pub(crate) struct PoseErrors {
    /// What the poses are ("held-out poses", "measurements").
    pub(crate) set: String,
    /// 1-based CSV line of each pose (0 when unknown).
    pub(crate) lines: Vec<usize>,
    /// Error norm (mm) of the nominal model, when there is one.
    pub(crate) before: Option<Vec<f64>>,
    /// Error norm (mm) of the calibrated model.
    pub(crate) after: Vec<f64>,
    /// Distance (mm) of each measured point from the robot base origin.
    pub(crate) distance: Vec<f64>,
}

impl PoseErrors {
    /// The errors of `after` (and `before`) at the rows `q`, `p`, on CSV lines `lines`.
    pub(crate) fn new(
        set: &str,
        lines: Vec<usize>,
        before: Option<&RobotModel>,
        after: &RobotModel,
        q: &[Vec<f64>],
        p: &[[f64; 3]],
    ) -> Result<Self> {
        let origin = Vector3::from(after.base.map_or([0.0; 3], |b| b.xyz));
        Ok(PoseErrors {
            set: set.to_owned(),
            lines,
            before: before.map(|m| pose_errors(m, q, p)).transpose()?,
            after: pose_errors(after, q, p)?,
            distance: p
                .iter()
                .map(|v| (Vector3::from(*v) - origin).norm())
                .collect(),
        })
    }
}

/// One row of the accuracy table.
pub(crate) struct Accuracy {
    pub(crate) set: String,
    pub(crate) before: Option<ErrorStats>,
    pub(crate) after: ErrorStats,
}

/// Everything a report shows.
pub(crate) struct Report<'a> {
    /// `identify` or `evaluate`.
    pub(crate) command: &'static str,
    /// Key / value lines of the summary.
    pub(crate) summary: Vec<(String, String)>,
    pub(crate) accuracy: Vec<Accuracy>,
    pub(crate) poses: PoseErrors,
    /// The calibrated model (its `[identification]` and `[nominal]` sections give the CV curve,
    /// the convergence history and the parameter table).
    pub(crate) model: &'a RobotModel,
    /// The run's warnings.
    pub(crate) warnings: Vec<String>,
}

/// Points of a series: `(x, y)`.
type Points = Vec<(f64, f64)>;

/// One parameter of the table, in display units (mm, deg).
struct ParamRow {
    name: String,
    unit: &'static str,
    nominal: f64,
    value: f64,
    std_error: Option<f64>,
    status: &'static str,
}

fn param_rows_n<const N: usize, const P: usize>(model: &RobotModel) -> Result<Vec<ParamRow>> {
    let cal = model.chain::<N, P>()?;
    let nom = match model.nominal.as_deref() {
        Some(n) if n.same_structure(model) && n.base.is_some() == model.base.is_some() => {
            n.chain::<N, P>()?
        }
        _ => cal,
    };
    let (pc, pn) = (cal.params(), nom.params());
    let section = model.identification.as_ref();
    Ok(cal
        .layout()
        .iter()
        .take(cal.param_count())
        .enumerate()
        .map(|(k, id)| {
            let name = id.to_string();
            let in_list = |l: Option<&Vec<String>>| l.is_some_and(|l| l.contains(&name));
            let std_error = section.and_then(|s| s.standard_errors.get(&name).copied());
            let status = if in_list(section.map(|s| &s.redundant)) {
                "redundant"
            } else if in_list(section.map(|s| &s.undetermined)) {
                "undetermined"
            } else if std_error.is_some() {
                "estimated"
            } else if section.is_some() {
                "fixed"
            } else {
                ""
            };
            ParamRow {
                name,
                unit: id.display_unit(),
                nominal: id.to_display_unit(pn[k]),
                value: id.to_display_unit(pc[k]),
                std_error,
                status,
            }
        })
        .collect())
}

/// The figures of the report, each an SVG document.
fn figures(r: &Report<'_>) -> Result<Vec<(String, String)>> {
    let e = &r.poses;
    let mut out = Vec::new();
    let pair = |f: &dyn Fn(&[f64]) -> Points, style: Style| {
        let mut s = Vec::new();
        if let Some(b) = &e.before {
            s.push(Series::new("before (nominal)", f(b), plot::BEFORE, style));
        }
        s.push(Series::new(
            "after (calibrated)",
            f(&e.after),
            plot::AFTER,
            style,
        ));
        s
    };
    let by_order = |v: &[f64]| -> Vec<(f64, f64)> {
        v.iter()
            .enumerate()
            .map(|(i, &y)| ((i + 1) as f64, y))
            .collect()
    };
    let sorted = |v: &[f64]| -> Vec<(f64, f64)> {
        let mut s = v.to_vec();
        s.sort_by(|a, b| b.total_cmp(a));
        by_order(&s)
    };
    let title = format!("Position error of the {}", e.set);
    let order = Chart {
        title: format!("in measurement order ({} poses)", e.after.len()),
        x_label: "pose (measurement order)".into(),
        y_label: "|error| [mm]".into(),
        y_log: true,
        x_integer: true,
        series: pair(&by_order, Style::Points),
        ..Chart::default()
    };
    let sorted_chart = Chart {
        title: "sorted, largest first".into(),
        x_label: "rank".into(),
        y_label: "|error| [mm]".into(),
        y_log: true,
        x_integer: true,
        series: pair(&sorted, Style::Line),
        ..Chart::default()
    };
    out.push((
        title.clone(),
        plot::svg((960, 720), None, &[order, sorted_chart])?,
    ));
    let hi = e
        .after
        .iter()
        .chain(e.before.iter().flatten())
        .copied()
        .filter(|v| v.is_finite())
        .fold(0.0, f64::max);
    let bins = 30;
    let hist = |v: &[f64]| plot::histogram(v, hi, bins).0;
    let width = plot::histogram(&[], hi, bins).1;
    let histogram = Chart {
        x_label: "|error| [mm]".into(),
        y_label: "poses".into(),
        series: pair(&hist, Style::Bars { width }),
        ..Chart::default()
    };
    out.push((
        "Histogram of the error norms".into(),
        plot::svg((960, 380), None, &[histogram])?,
    ));
    let dist = |v: &[f64]| -> Vec<(f64, f64)> {
        e.distance.iter().copied().zip(v.iter().copied()).collect()
    };
    let distance = Chart {
        x_label: "distance of the measured point from the robot base origin [mm]".into(),
        y_label: "|error| [mm]".into(),
        series: pair(&dist, Style::Points),
        ..Chart::default()
    };
    out.push((
        "Error against the distance from the base".into(),
        plot::svg((960, 380), None, &[distance])?,
    ));
    let section = r.model.identification.as_ref();
    if let Some(cv) = section.and_then(|s| s.cv.as_ref()) {
        let pts: Vec<(f64, f64)> = cv
            .lambdas
            .iter()
            .copied()
            .zip(cv.cv_rms_mm.iter().copied())
            .filter(|p| p.0 > 0.0)
            .collect();
        let chosen = cv.lambda_per_iteration.last().copied().unwrap_or(f64::NAN);
        let chart = Chart {
            x_label: "lambda (unit-scaled)".into(),
            y_label: "cross-validated RMS [mm]".into(),
            x_log: true,
            series: vec![Series::new(
                format!("{}-fold CV, last iteration", cv.folds),
                pts,
                plot::AFTER,
                Style::LinePoints,
            )],
            marks: if chosen > 0.0 {
                vec![Mark::Vertical(
                    chosen,
                    format!("chosen lambda {chosen:.3e}"),
                )]
            } else {
                Vec::new()
            },
            ..Chart::default()
        };
        out.push((
            "Cross-validation curve".into(),
            plot::svg((960, 380), None, &[chart])?,
        ));
    }
    if let Some(h) = section
        .map(|s| &s.rms_per_iteration_mm)
        .filter(|h| !h.is_empty())
    {
        let chart = Chart {
            x_label: "iteration (the last point: the result)".into(),
            y_label: "training RMS [mm]".into(),
            y_log: true,
            x_integer: true,
            series: vec![Series::new(
                "training RMS",
                h.iter().enumerate().map(|(i, &v)| (i as f64, v)).collect(),
                plot::AFTER,
                Style::LinePoints,
            )],
            ..Chart::default()
        };
        out.push(("Convergence".into(), plot::svg((960, 340), None, &[chart])?));
    }
    Ok(out)
}

const STYLE: &str = "body{font-family:sans-serif;margin:2em auto;max-width:1000px;color:#222}\
h1{font-size:1.6em}h2{font-size:1.25em;margin-top:1.6em;border-bottom:1px solid #ccc}\
table{border-collapse:collapse;margin:.5em 0}td,th{padding:.2em .7em;border-bottom:1px solid #eee;\
text-align:right}th{background:#f4f4f4}td.l,th.l{text-align:left}figure{margin:1em 0}\
figcaption{font-weight:bold;margin-bottom:.3em}.warn{color:#a40}.muted{color:#777}svg{max-width:100%;height:auto}";

fn num(v: f64) -> String {
    if !v.is_finite() {
        return "-".into();
    }
    let a = v.abs();
    if a != 0.0 && !(1e-3..1e5).contains(&a) {
        format!("{v:.4e}")
    } else {
        format!("{v:.4}")
    }
}

/// The page of `r`.
pub(crate) fn render(r: &Report<'_>) -> Result<String> {
    let mut s = String::new();
    let robot = r.model.robot.as_deref().unwrap_or("robot");
    let _ = write!(
        s,
        "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n<title>calib {} report: {}</title>\n<style>{STYLE}</style>\n</head>\n<body>\n<h1>calib {}: {}</h1>\n",
        r.command,
        esc(robot),
        r.command,
        esc(robot)
    );
    s.push_str("<h2>Summary</h2>\n<table>\n");
    for (k, v) in &r.summary {
        let _ = writeln!(
            s,
            "<tr><th class=\"l\">{}</th><td class=\"l\">{}</td></tr>",
            esc(k),
            esc(v)
        );
    }
    // Full-pose data: the orientation error's RMS and maximum (deg) as two more columns.
    let rotation = r.accuracy.iter().any(|a| a.after.rotation.is_some());
    s.push_str("</table>\n<h2>Accuracy (mm)</h2>\n<table>\n<tr><th class=\"l\">poses</th><th class=\"l\">model</th><th>n</th><th>RMS</th><th>mean</th><th>max</th>");
    s.push_str(if rotation {
        "<th>orientation RMS [deg]</th><th>orientation max [deg]</th></tr>\n"
    } else {
        "</tr>\n"
    });
    for a in &r.accuracy {
        let mut row = |label: &str, st: &ErrorStats| {
            let angles = match (rotation, &st.rotation) {
                (true, Some(t)) => format!(
                    "<td>{}</td><td>{}</td>",
                    num(t.rms.to_degrees()),
                    num(t.max.to_degrees())
                ),
                (true, None) => "<td></td><td></td>".to_owned(),
                (false, _) => String::new(),
            };
            let _ = writeln!(
                s,
                "<tr><td class=\"l\">{}</td><td class=\"l\">{label}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td>{angles}</tr>",
                esc(&a.set),
                st.poses,
                num(st.rms),
                num(st.mean_abs[3]),
                num(st.max[3])
            );
        };
        if let Some(b) = &a.before {
            row("before (nominal)", b);
        }
        row("after (calibrated)", &a.after);
    }
    s.push_str("</table>\n<h2>Figures</h2>\n");
    for (caption, svg) in figures(r)? {
        // The SVG's own XML declaration, if any, is not allowed inside HTML.
        let body = svg.find("<svg").map_or(svg.as_str(), |k| &svg[k..]);
        let _ = writeln!(
            s,
            "<figure>\n<figcaption>{}</figcaption>\n{body}\n</figure>",
            esc(&caption)
        );
    }
    let rows = with_robot!(r.model, param_rows_n(r.model))?;
    s.push_str("<h2>Parameters</h2>\n<p class=\"muted\">Lengths in mm, angles in deg. Redundant parameters are shares of a combination that positions determine only as a whole: they have no standard error.</p>\n<table>\n<tr><th class=\"l\">parameter</th><th class=\"l\">unit</th><th>nominal</th><th>identified</th><th>deviation</th><th>std error</th><th class=\"l\">status</th></tr>\n");
    for p in &rows {
        let _ = writeln!(
            s,
            "<tr><td class=\"l\">{}</td><td class=\"l\">{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td class=\"l\">{}</td></tr>",
            esc(&p.name),
            p.unit,
            num(p.nominal),
            num(p.value),
            num(p.value - p.nominal),
            p.std_error.map_or_else(|| "-".into(), num),
            p.status
        );
    }
    s.push_str("</table>\n");
    let e = &r.poses;
    let mut worst: Vec<usize> = (0..e.after.len()).collect();
    worst.sort_by(|&a, &b| e.after[b].total_cmp(&e.after[a]));
    let _ = writeln!(
        s,
        "<h2>Worst poses</h2>\n<p class=\"muted\">The {} largest calibrated errors of the {} (their statistics: the accuracy table).</p>\n<table>\n<tr><th>CSV line</th><th>after [mm]</th><th>before [mm]</th><th>distance from base [mm]</th></tr>",
        WORST.min(worst.len()),
        esc(&e.set)
    );
    for &k in worst.iter().take(WORST) {
        let _ = writeln!(
            s,
            "<tr><td>{}</td><td>{}</td><td>{}</td><td>{}</td></tr>",
            e.lines
                .get(k)
                .copied()
                .filter(|&l| l > 0)
                .map_or_else(|| "-".into(), |l| l.to_string()),
            num(e.after[k]),
            e.before.as_ref().map_or_else(|| "-".into(), |b| num(b[k])),
            num(e.distance[k])
        );
    }
    s.push_str("</table>\n<h2>Warnings</h2>\n");
    if r.warnings.is_empty() {
        s.push_str("<p class=\"muted\">None.</p>\n");
    } else {
        s.push_str("<ul>\n");
        for w in &r.warnings {
            let _ = writeln!(s, "<li class=\"warn\">{}</li>", esc(w));
        }
        s.push_str("</ul>\n");
    }
    let _ = writeln!(
        s,
        "<p class=\"muted\">Written by calib {}.</p>\n</body>\n</html>",
        env!("CARGO_PKG_VERSION")
    );
    Ok(s)
}

/// The page's path in the report folder `dir`, which is created if missing.
pub(crate) fn page_path(dir: &Path) -> Result<PathBuf> {
    std::fs::create_dir_all(dir)
        .map_err(|e| CliError::new(format!("{}: cannot create: {e}", dir.display())))?;
    Ok(dir.join(FILE))
}
