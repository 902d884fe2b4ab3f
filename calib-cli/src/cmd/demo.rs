//! `calib demo`: the paper's JAKA ZU18 experiment (Table 3 and figures like its figs. 3-6).

use std::path::{Path, PathBuf};

use calib::eval::{ErrorStats, Evaluation, Table3};
use calib::redundancy::{analyze, RedundancyOptions};
use calib::sim::{preset_errors, Simulator};
use calib::{
    adaptive_ridge, least_squares, Error, IterOptions, JointVector, Kinematics, MdhChain, ParamSet,
    RidgeOptions, Sample,
};
use nalgebra::Vector3;
use serde_json::{json, Value};

use crate::error::{CliError, Result};
use crate::output::{outln, print_json, write_all_atomic};
use crate::plot::{self, Chart, Series, Style};

/// Arguments of `calib demo`.
#[derive(Clone, Debug, clap::Args)]
pub(crate) struct Args {
    /// Folder for the SVG figures (created if missing).
    #[arg(long, default_value = "calib-demo", value_name = "DIR")]
    pub(crate) out: PathBuf,
    /// Seed of the preset parameter errors.
    #[arg(long, default_value_t = 2024)]
    pub(crate) seed: u64,
    /// Training configurations.
    #[arg(long, default_value_t = 40)]
    pub(crate) train: usize,
    /// Validation configurations (measured without noise).
    #[arg(long, default_value_t = 20)]
    pub(crate) valid: usize,
    /// Seed of the training configurations and noise (validation uses seed + 1000).
    #[arg(long, default_value_t = 1)]
    pub(crate) pose_seed: u64,
    /// Noise of the noisy runs, standard deviation per axis (mm).
    #[arg(long, default_value_t = 0.02)]
    pub(crate) noise: f64,
    /// Preset errors on lengths: uniform within +-MM (0 to 1e6).
    #[arg(long, default_value_t = 0.5, value_name = "MM")]
    pub(crate) length_error: f64,
    /// Preset errors on angles: uniform within +-DEG (0 to 180).
    #[arg(long, default_value_t = 0.1, value_name = "DEG")]
    pub(crate) angle_error: f64,
    /// Print one JSON object: `runs` (see the crate docs) and `figures`.
    #[arg(long)]
    pub(crate) json: bool,
}

/// The error kind of a failed run, for JSON.
fn status(e: &Error) -> &'static str {
    match e {
        Error::RankDeficient { .. } => "rank_deficient",
        Error::NotConverged { .. } => "not_converged",
        Error::Diverged { .. } => "diverged",
        Error::TooFewSamples { .. } => "too_few_samples",
        Error::SingularNormalEquations { .. } => "singular_normal_equations",
        _ => "error",
    }
}

fn stats_obj(s: &ErrorStats) -> Value {
    json!({"mean_mm": s.mean_abs[3], "max_mm": s.max[3], "rms_mm": s.rms})
}

/// Evaluation and per-point errors before and after of a successful run.
type Outcome = (Evaluation, Vec<[f64; 4]>, Vec<[f64; 4]>);

struct Run {
    method: &'static str,
    params: &'static str,
    noise: f64,
    result: core::result::Result<Outcome, Error>,
}

/// Per-point absolute errors `[|dx|, |dy|, |dz|, |d|]` of `k` on `valid`.
fn per_point<K: Kinematics<6, 32>>(k: &K, valid: &[Sample<6>]) -> Vec<[f64; 4]> {
    valid
        .iter()
        .map(|s| {
            let e = s.position - k.position(&s.q);
            [e.x.abs(), e.y.abs(), e.z.abs(), e.norm()]
        })
        .collect()
}

/// One figure: four panels (x, y, z, norm), validation point on x, |error| (mm, log) on y.
fn figure(title: &str, before: &[[f64; 4]], after: &[[f64; 4]]) -> Result<String> {
    let panels: Vec<Chart> = ["|dx|", "|dy|", "|dz|", "|d|"]
        .iter()
        .enumerate()
        .map(|(k, name)| {
            let pts = |data: &[[f64; 4]]| -> Vec<(f64, f64)> {
                data.iter()
                    .enumerate()
                    .map(|(i, v)| ((i + 1) as f64, v[k]))
                    .collect()
            };
            Chart {
                x_label: "validation point".into(),
                y_label: format!("{name} [mm]"),
                y_log: true,
                x_integer: true,
                series: vec![
                    Series::new("before", pts(before), plot::BEFORE, Style::LinePoints),
                    Series::new("after", pts(after), plot::AFTER, Style::LinePoints),
                ],
                ..Chart::default()
            }
        })
        .collect();
    plot::svg((900, 1000), Some(title), &panels)
}

/// Runs `calib demo`.
pub(crate) fn run(args: &Args) -> Result<()> {
    if args.train == 0 || args.valid == 0 {
        return Err(CliError::new("--train and --valid must be at least 1"));
    }
    let nominal = MdhChain::<6, 32>::new(robots::jaka_zu18_paper())?;
    let sizes = crate::source::error_sizes(args.length_error, args.angle_error)?;
    let truth = preset_errors(&nominal, &sizes, args.seed);
    let red = analyze::<6, 32>(nominal.model(), &RedundancyOptions::default())?;
    let reduced = ParamSet::Mask(red.kept);
    let empty = Sample::new(JointVector::<6>::zeros(), Vector3::zeros());
    let mut valid = vec![empty; args.valid];
    Simulator::new(nominal, &truth, args.pose_seed + 1000, 0.0)?.fill(&mut valid);
    let iter = IterOptions::default();
    let ridge = RidgeOptions::default();
    let before = per_point(&nominal, &valid);
    let mut runs = Vec::new();
    for sigma in [0.0, args.noise] {
        let mut train = vec![empty; args.train];
        Simulator::new(nominal, &truth, args.pose_seed, sigma)?.fill(&mut train);
        for (method, params) in [
            ("ls", "all"),
            ("ls", "reduced"),
            ("ridge", "all"),
            ("ridge", "reduced"),
        ] {
            let set = if params == "all" {
                ParamSet::All
            } else {
                reduced
            };
            let id = if method == "ls" {
                least_squares(&nominal, &train, &set, &iter)
            } else {
                adaptive_ridge(&nominal, &train, &set, &iter, &ridge)
            };
            let result = id.and_then(|id| {
                let cal = id.calibrated(&nominal)?;
                Ok((
                    Evaluation::new(&nominal, &cal, &valid)?,
                    before.clone(),
                    per_point(&cal, &valid),
                ))
            });
            runs.push(Run {
                method,
                params,
                noise: sigma,
                result,
            });
        }
    }
    // Figures, all written or none.
    std::fs::create_dir_all(&args.out)
        .map_err(|e| CliError::new(format!("{}: cannot create: {e}", args.out.display())))?;
    let mut files: Vec<(PathBuf, String)> = Vec::new();
    for r in &runs {
        if let Ok((_, b, a)) = &r.result {
            let name = format!("{}-{}-noise{}.svg", r.method, r.params, r.noise);
            let title = format!(
                "ZU18 validation error, {} with {} parameters, noise {} mm",
                if r.method == "ls" {
                    "least squares"
                } else {
                    "adaptive ridge"
                },
                r.params,
                r.noise
            );
            files.push((args.out.join(name), figure(&title, b, a)?));
        }
    }
    let refs: Vec<(&Path, &[u8])> = files
        .iter()
        .map(|(p, t)| (p.as_path(), t.as_bytes()))
        .collect();
    write_all_atomic(&refs)?;
    let figures: Vec<String> = files.iter().map(|(p, _)| p.display().to_string()).collect();
    if args.json {
        let list: Vec<Value> = runs
            .iter()
            .map(|r| match &r.result {
                Ok((e, _, _)) => json!({
                    "method": r.method, "parameters": r.params, "noise_mm": r.noise,
                    "status": "ok", "before": stats_obj(&e.before), "after": stats_obj(&e.after),
                }),
                Err(err) => json!({
                    "method": r.method, "parameters": r.params, "noise_mm": r.noise,
                    "status": status(err), "message": err.to_string(), "after": Value::Null,
                }),
            })
            .collect();
        return print_json(&json!({ "runs": list, "figures": figures }));
    }
    outln!(
        "JAKA ZU18 (Table 2), preset errors +-{} mm / +-{} deg (seed {}), {} training and {} validation poses; reduced set: the {} identifiable parameters of the redundancy analysis",
        args.length_error, args.angle_error, args.seed, args.train, args.valid, red.rank
    );
    for sigma in [0.0, args.noise] {
        outln!("\n==== noise {sigma} mm per axis ====");
        let of = |m: &str, p: &str| {
            runs.iter()
                .find(|r| r.method == m && r.params == p && r.noise == sigma)
        };
        let mut cols: Vec<(String, Evaluation)> = Vec::new();
        for (m, p, label) in [
            ("ridge", "all", "adaptive ridge, all parameters"),
            ("ridge", "reduced", "adaptive ridge, redundancy removed"),
            ("ls", "reduced", "least squares, redundancy removed"),
            ("ls", "all", "least squares, all parameters"),
        ] {
            match of(m, p).map(|r| &r.result) {
                Some(Ok((e, _, _))) => cols.push((label.to_owned(), *e)),
                Some(Err(e)) => outln!("{label}: {}: {e}", status(e)),
                None => {}
            }
        }
        for pair in cols.chunks(2) {
            let c: Vec<(&str, &Evaluation)> = pair.iter().map(|(l, e)| (l.as_str(), e)).collect();
            outln!("{}", Table3 { columns: &c });
        }
    }
    outln!("figures: {}", figures.join(", "));
    Ok(())
}
