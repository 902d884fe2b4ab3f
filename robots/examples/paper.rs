//! The paper's JAKA ZU18 experiment (Table 3, figs. 3-6) in one command:
//!
//! ```text
//! cargo run --release -p robots --example paper
//! ```
//!
//! ZU18 of Table 2 with tool z = 15 mm; preset errors uniform within +-0.5 mm / +-0.1 deg on all
//! 32 parameters (seeded); 40 random training configurations inside the joint ranges and 20
//! other ones for validation (validated against the true robot, without noise); least squares
//! and adaptive ridge, with all parameters and with the paper's redundant parameters removed;
//! noise-free and with sigma = 0.02 mm Gaussian noise per axis on the training measurements.

use calib::eval::{Evaluation, Table3};
use calib::nalgebra::Vector3;
use calib::sim::{preset_errors, ErrorSizes, Simulator};
use calib::{
    adaptive_ridge, least_squares, Identification, IterOptions, JointVector, Kinematics, MdhChain,
    ParamSet, RidgeOptions, Sample,
};

/// The paper's redundant parameters of the ZU18 (removed for the "redundancy removed" case).
const PAPER_REDUNDANT: [&str; 10] = [
    "rx_t", "ry_t", "rz_t", "z_t", "d3", "d4", "alpha5", "a5", "theta5", "theta6",
];

/// Table 2 of the paper, tool z = 15 mm, the paper's beta placement.
fn zu18() -> MdhChain<6, 32> {
    MdhChain::new(robots::jaka_zu18_paper()).expect("Table 2 has 32 parameters")
}

fn run(sigma: f64) -> Result<(), calib::Error> {
    let nominal = zu18();
    let truth = preset_errors(&nominal, &ErrorSizes::default(), 2024);
    let empty = Sample::new(JointVector::<6>::zeros(), Vector3::zeros());
    let mut train = [empty; 40];
    let mut valid = [empty; 20];
    Simulator::new(nominal, &truth, 1, sigma)?.fill(&mut train);
    Simulator::new(nominal, &truth, 1001, 0.0)?.fill(&mut valid);

    let reduced = ParamSet::excluding(nominal.layout(), &PAPER_REDUNDANT)?;
    let iter = IterOptions::default();
    let ridge = RidgeOptions::default();

    println!("==== sigma = {sigma} mm per axis, 40 training / 20 validation poses ====\n");
    match least_squares(&nominal, &train, &ParamSet::All, &iter) {
        Ok(id) => println!("least squares, all 32 parameters: unexpectedly returned\n{id}"),
        Err(e) => println!("least squares, all 32 parameters: refused: {e}\n"),
    }
    let ls = least_squares(&nominal, &train, &reduced, &iter)?;
    let ridge_all = adaptive_ridge(&nominal, &train, &ParamSet::All, &iter, &ridge)?;
    let ridge_red = adaptive_ridge(&nominal, &train, &reduced, &iter, &ridge)?;
    let eval = |id: &Identification<32>| -> Result<Evaluation, calib::Error> {
        Evaluation::new(&nominal, &id.calibrated(&nominal)?, &valid)
    };
    let (e_ls, e_all, e_red) = (eval(&ls)?, eval(&ridge_all)?, eval(&ridge_red)?);
    println!("Table 3 layout, validation poses (mm):");
    println!(
        "{}",
        Table3 {
            columns: &[
                ("adaptive ridge, all parameters", &e_all),
                ("adaptive ridge, redundancy removed", &e_red),
            ],
        }
    );
    println!(
        "{}",
        Table3 {
            columns: &[("least squares, redundancy removed", &e_ls)],
        }
    );
    println!("adaptive ridge, all parameters:\n{ridge_all}");
    println!("cross-validation curve of the last iteration (lambda, held-out RMS mm):");
    for (l, r) in ridge_all.cv.points() {
        print!("  {l:.0e}: {r:.4e}");
    }
    println!("\n\nadaptive ridge, redundancy removed:\n{ridge_red}");
    println!("least squares, redundancy removed:\n{ls}");
    Ok(())
}

fn main() {
    for sigma in [0.0, 0.02] {
        if let Err(e) = run(sigma) {
            eprintln!("error: {e}");
            std::process::exit(1);
        }
    }
}
