//! When does the adaptive ridge beat least squares? The paper's ZU18 setup (preset errors
//! +-0.5 mm / +-0.1 deg), over training pose counts and noise levels: for each cell, the paired
//! difference of the mean validation error (20 noise-free poses) of the adaptive ridge on all
//! 32 parameters minus least squares on the paper's 22, over seeded experiments.
//!
//! `cargo run --release -p calib-tests --example ridge_sweep [SEEDS]` (default 50 seeds per
//! cell). Negative: the ridge generalises better. The `+-` is the standard error of the mean.

use calib::eval::Evaluation;
use calib::nalgebra::Vector3;
use calib::sim::{preset_errors, ErrorSizes, Simulator};
use calib::{
    adaptive_ridge, least_squares, IterOptions, JointVector, Kinematics, MdhChain, ParamSet,
    RidgeOptions, Sample,
};

/// The paper's redundant parameters of the ZU18: the others are its 22-parameter set.
const PAPER_REDUNDANT: [&str; 10] = [
    "rx_t", "ry_t", "rz_t", "z_t", "d3", "d4", "alpha5", "a5", "theta5", "theta6",
];

/// `ridge - ls` validation error (mm) of one seeded experiment, `None` when a fit fails.
fn difference(seed: u64, poses: usize, sigma: f64) -> Option<f64> {
    let nominal = MdhChain::<6, 32>::new(robots::jaka_zu18_paper()).ok()?;
    let truth = preset_errors(&nominal, &ErrorSizes::default(), seed);
    let empty = Sample::new(JointVector::<6>::zeros(), Vector3::zeros());
    let (mut train, mut valid) = (vec![empty; poses], vec![empty; 20]);
    Simulator::new(nominal, &truth, 1000 + seed, sigma)
        .ok()?
        .fill(&mut train);
    Simulator::new(nominal, &truth, 2000 + seed, 0.0)
        .ok()?
        .fill(&mut valid);
    let reduced = ParamSet::excluding(nominal.layout(), &PAPER_REDUNDANT).ok()?;
    let it = IterOptions::default();
    let ridge = adaptive_ridge(
        &nominal,
        &train,
        &ParamSet::All,
        &it,
        &RidgeOptions::default(),
    );
    let ls = least_squares(&nominal, &train, &reduced, &it);
    let error = |id: calib::Identification<32>| -> Option<f64> {
        let cal = id.calibrated(&nominal).ok()?;
        Some(Evaluation::new(&nominal, &cal, &valid).ok()?.after.mean_abs[3])
    };
    Some(error(ridge.ok()?)? - error(ls.ok()?)?)
}

fn main() {
    let seeds: u64 = std::env::args()
        .nth(1)
        .map_or(50, |s| s.parse().expect("SEEDS: a number"));
    let sigmas = [0.02, 0.05, 0.1, 0.2];
    println!("ridge-all minus LS-reduced, mean validation error (mm), {seeds} seeds per cell");
    print!("{:>6}", "poses");
    for s in sigmas {
        print!(" {:>22}", format!("sigma {s} mm"));
    }
    println!();
    for poses in [8, 12, 20, 40] {
        print!("{poses:>6}");
        for sigma in sigmas {
            let d: Vec<f64> = (0..seeds)
                .filter_map(|seed| difference(seed, poses, sigma))
                .collect();
            let n = d.len() as f64;
            let mean = d.iter().sum::<f64>() / n;
            let se = (d.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1.0) / n).sqrt();
            print!(" {:>22}", format!("{mean:+.4} +- {se:.4} ({})", d.len()));
        }
        println!();
    }
}
