//! Whole identifications of the paper's ZU18 experiment (Table 2, tool z = 15 mm, preset
//! errors +-0.5 mm / +-0.1 deg on all 32 parameters): adaptive ridge with 5-fold CV on the
//! default grid to convergence, least squares on the paper's 22-parameter set, and a 1500-pose
//! least squares.
//!
//! Run with `cargo bench -p calib --bench ridge -- --warm-up-time 1 --measurement-time 3`.
//! The group `zu18_identification_compliance` times ridge-CV with joint compliance on joints 2
//! and 3 against the same robot rigid; `RIDGE_COMPLIANCE=<rounds>` prints that pair's ratio
//! from one interleaved run. The group `zu18_identification_robust` times ridge-CV with the
//! Huber and Cauchy losses against none, on clean poses and with two gross errors. The group
//! `zu18_identification_targets` times ridge-CV on the same 40 configurations measured at the
//! tool point, at three targets of a tool plate, and as full poses; `RIDGE_TARGETS=<rounds>`
//! prints their ratios to one target from one interleaved run. Results in
//! `calib/RESULTS.md`; the targets are 1 ms for the 40-pose ridge-CV and 20 ms for the
//! 1500-pose least squares.
//!
//! Group `zu18_identification`: ridge-CV on all 32 parameters with 40 poses, noisy
//! (sigma 0.02 mm) and noise-free (which takes the precise re-validation of the CV's low end),
//! least squares on the 22 parameters with 40 and with 1500 poses, and the 40-pose ones again
//! with `Guards::OFF` (`_guards_off`: what the guard rails' analysis costs). Group
//! `zu18_identification_run_time_instance`: the same robot in the run-time instance of 6
//! joints (`calib::dims::capacity(6)` slots), as the command line runs every 6-joint robot:
//! the cost of one compiled instance per joint count.
//!
//! Inputs: the ZU18 perturbed with seed 2024 (`support/zu18.rs`) is the true robot; the poses
//! are simulated from it with seed 3 (`calib::sim::Simulator`), the same configurations for
//! every noise level. Instruction counts in `calib/RESULTS.md` are callgrind's for one
//! identification on these inputs.

use calib::sim::Simulator;
use calib::{
    adaptive_ridge, least_squares, Guards, IterOptions, JointVector, Kinematics, Loss, MdhChain,
    ParamSet, RidgeOptions, Sample,
};
use core::hint::black_box;
use criterion::{criterion_group, Criterion};
use nalgebra::Vector3;

#[path = "support/zu18.rs"]
#[allow(dead_code)]
mod zu18;

/// The paper's redundant parameters of the ZU18: the others are its 22-parameter set.
const PAPER_REDUNDANT: [&str; 10] = [
    "rx_t", "ry_t", "rz_t", "z_t", "d3", "d4", "alpha5", "a5", "theta5", "theta6",
];

/// The nominal ZU18 of Table 2.
fn nominal() -> MdhChain<6, 32> {
    MdhChain::new(zu18::model()).expect("32 parameters")
}

fn samples(n: usize, sigma: f64) -> Vec<Sample<6>> {
    // zu18::chain() is the ZU18 at seeded preset errors (+-0.5 mm, +-0.1 deg).
    let truth = zu18::chain().params();
    let mut sim = Simulator::new(nominal(), &truth, 3, sigma).expect("valid");
    let mut out = vec![Sample::new(JointVector::<6>::zeros(), Vector3::zeros()); n];
    sim.fill(&mut out);
    out
}

fn identification(c: &mut Criterion) {
    let nom = nominal();
    let reduced = ParamSet::excluding(nom.layout(), &PAPER_REDUNDANT).expect("valid names");
    let it = IterOptions::default();
    let ro = RidgeOptions::default();
    let noisy = samples(40, 0.02);
    let clean = samples(40, 0.0);
    let big = samples(1500, 0.02);
    let mut g = c.benchmark_group("zu18_identification");
    g.bench_function("ridge_cv_all32_40poses_sigma0.02", |b| {
        b.iter(|| adaptive_ridge(&nom, black_box(&noisy), &ParamSet::All, &it, &ro).expect("ok"))
    });
    g.bench_function("ridge_cv_all32_40poses_noise_free", |b| {
        b.iter(|| adaptive_ridge(&nom, black_box(&clean), &ParamSet::All, &it, &ro).expect("ok"))
    });
    g.bench_function("ls_reduced22_40poses_sigma0.02", |b| {
        b.iter(|| least_squares(&nom, black_box(&noisy), &reduced, &it).expect("ok"))
    });
    // The same without the guard rails (`Guards::OFF`): what their analysis costs.
    let off = IterOptions {
        guards: Guards::OFF,
        ..it
    };
    g.bench_function("ridge_cv_all32_40poses_sigma0.02_guards_off", |b| {
        b.iter(|| adaptive_ridge(&nom, black_box(&noisy), &ParamSet::All, &off, &ro).expect("ok"))
    });
    g.bench_function("ls_reduced22_40poses_sigma0.02_guards_off", |b| {
        b.iter(|| least_squares(&nom, black_box(&noisy), &reduced, &off).expect("ok"))
    });
    g.sample_size(20);
    g.bench_function("ls_reduced22_1500poses_sigma0.02", |b| {
        b.iter(|| least_squares(&nom, black_box(&big), &reduced, &it).expect("ok"))
    });
    g.finish();

    // The same robot in the run-time instance of 6 joints (`calib::dims`, `capacity(6)`
    // slots), as the command line runs every 6-joint robot: the cost of one instance per joint
    // count.
    let wide = MdhChain::<6, { calib::dims::capacity(6) }>::new(zu18::model()).expect("6 joints");
    let wide_reduced = ParamSet::excluding(wide.layout(), &PAPER_REDUNDANT).expect("valid names");
    let mut g = c.benchmark_group("zu18_identification_run_time_instance");
    g.bench_function("ridge_cv_all32_40poses_sigma0.02", |b| {
        b.iter(|| adaptive_ridge(&wide, black_box(&noisy), &ParamSet::All, &it, &ro).expect("ok"))
    });
    g.bench_function("ls_reduced22_40poses_sigma0.02", |b| {
        b.iter(|| least_squares(&wide, black_box(&noisy), &wide_reduced, &it).expect("ok"))
    });
    g.sample_size(20);
    g.bench_function("ls_reduced22_1500poses_sigma0.02", |b| {
        b.iter(|| least_squares(&wide, black_box(&big), &wide_reduced, &it).expect("ok"))
    });
    g.finish();
}

/// The run-time instance (`capacity(6)` slots) of the ZU18 rigid (32 parameters) and with
/// compliance on joints 2 and 3 (34 parameters), with 40 poses each from the same
/// configurations and geometric errors (true c2 = 15, c3 = 12 urad/Nm), sigma 0.02 mm.
#[allow(clippy::type_complexity)]
fn compliance_inputs() -> [(MdhChain<6, WIDE>, Vec<Sample<6>>); 2] {
    let geometry = zu18::chain().params();
    let pair = |model, compliance: [f64; 2]| {
        let nominal = MdhChain::<6, WIDE>::new(model).expect("6 joints");
        let mut truth = nominal.params();
        truth.rows_mut(0, 32).copy_from(&geometry);
        if nominal.param_count() > 32 {
            (truth[32], truth[33]) = (compliance[0], compliance[1]);
        }
        let mut sim = Simulator::new(nominal, &truth, 3, 0.02).expect("valid");
        let mut out = vec![Sample::new(JointVector::<6>::zeros(), Vector3::zeros()); 40];
        sim.fill(&mut out);
        (nominal, out)
    };
    [
        pair(zu18::model(), [0.0; 2]),
        pair(zu18::compliant_model(), [15e-6, 12e-6]),
    ]
}

/// Width of the run-time instance of a 6-joint robot.
const WIDE: usize = calib::dims::capacity(6);

/// Ridge-CV, rigid against compliant (see [`compliance_inputs`]).
fn compliance(c: &mut Criterion) {
    let [(rigid, rigid_data), (compliant, compliant_data)] = compliance_inputs();
    let (it, ro) = (IterOptions::default(), RidgeOptions::default());
    let mut g = c.benchmark_group("zu18_identification_compliance");
    g.bench_function("ridge_cv_rigid32_40poses_sigma0.02", |b| {
        b.iter(|| {
            adaptive_ridge(&rigid, black_box(&rigid_data), &ParamSet::All, &it, &ro).expect("ok")
        })
    });
    g.bench_function("ridge_cv_compliant34_40poses_sigma0.02", |b| {
        b.iter(|| {
            adaptive_ridge(
                &compliant,
                black_box(&compliant_data),
                &ParamSet::All,
                &it,
                &ro,
            )
            .expect("ok")
        })
    });
    g.finish();
}

/// `RIDGE_COMPLIANCE=<rounds>`: the compliance pair without criterion, interleaved (the
/// median of 15 identifications of each per round), printing the median time of each and the
/// median of the per-round ratios: a ratio from one run, which the machine's drift between
/// two criterion benches does not bias.
fn time_compliance(rounds: &str) {
    let rounds: usize = rounds.parse().expect("RIDGE_COMPLIANCE=<rounds>");
    let inputs = compliance_inputs();
    let (it, ro) = (IterOptions::default(), RidgeOptions::default());
    let median = |v: &mut Vec<f64>| {
        v.sort_by(f64::total_cmp);
        v[v.len() / 2]
    };
    let mut ms = [Vec::new(), Vec::new()];
    let mut ratio = Vec::new();
    for _ in 0..rounds {
        let mut t = [0.0; 2];
        for (k, (chain, data)) in inputs.iter().enumerate() {
            let mut each: Vec<f64> = (0..15)
                .map(|_| {
                    let start = std::time::Instant::now();
                    let id = adaptive_ridge(chain, black_box(data), &ParamSet::All, &it, &ro);
                    black_box(id.expect("ok"));
                    start.elapsed().as_secs_f64() * 1e3
                })
                .collect();
            t[k] = median(&mut each);
            ms[k].push(t[k]);
        }
        ratio.push(t[1] / t[0]);
    }
    let [mut a, mut b] = ms;
    println!(
        "ridge_cv_40poses: rigid {:.3} ms, compliant {:.3} ms, ratio {:.3} (medians of {rounds} rounds)",
        median(&mut a),
        median(&mut b),
        median(&mut ratio)
    );
}

/// Ridge-CV on the 40 noisy poses with each loss, clean and with 2 gross errors (5 and 10 mm).
fn robust(c: &mut Criterion) {
    let nom = nominal();
    let clean = samples(40, 0.02);
    let mut gross = clean.clone();
    gross[5].position.x += 5.0;
    gross[23].position.z -= 10.0;
    let ro = RidgeOptions::default();
    let mut g = c.benchmark_group("zu18_identification_robust");
    for (name, loss) in [
        ("none", Loss::None),
        ("huber", Loss::HUBER),
        ("cauchy", Loss::CAUCHY),
    ] {
        let it = IterOptions {
            loss,
            ..IterOptions::default()
        };
        for (data, what) in [(&clean, "clean"), (&gross, "2_gross_errors")] {
            g.bench_function(format!("ridge_cv_all32_40poses_{what}_{name}"), |b| {
                b.iter(|| {
                    adaptive_ridge(&nom, black_box(data), &ParamSet::All, &it, &ro).expect("ok")
                })
            });
        }
    }
    g.finish();
}

/// Three reflectors on a tool plate (mm, tool frame), 60 mm from the tool point.
const PLATE: [[f64; 3]; 3] = [
    [60.0, 0.0, 0.0],
    [-30.0, 51.961_524_227_066_32, 0.0],
    [-30.0, -51.961_524_227_066_32, 5.0],
];

/// The 40 configurations of [`samples`], measured (sigma 0.02 mm) at the tool point, at the
/// three targets of [`PLATE`] (120 samples), and as full poses of the tool point (orientation
/// noise 0.1 mrad, weighted 200 mm per rad: the ratio of the two noise levels).
fn target_inputs() -> [(&'static str, Vec<Sample<6>>); 3] {
    let truth = zu18::chain().params();
    let mut sim = Simulator::new(nominal(), &truth, 3, 0.02).expect("valid");
    let configs: Vec<JointVector<6>> = (0..40).map(|_| sim.configuration()).collect();
    let one = configs.iter().map(|q| sim.measure(q)).collect();
    let three = configs
        .iter()
        .flat_map(|q| PLATE.map(|t| (*q, Vector3::from(t))))
        .map(|(q, t)| sim.measure_target(&q, &t))
        .collect();
    let full = configs
        .iter()
        .map(|q| sim.measure_pose(q, &Vector3::zeros(), 1e-4, 200.0))
        .collect();
    [("1_target", one), ("3_targets", three), ("full_pose", full)]
}

/// Ridge-CV on all 32 parameters with 40 poses: one target, three targets, full poses.
fn targets(c: &mut Criterion) {
    let nom = nominal();
    let (it, ro) = (IterOptions::default(), RidgeOptions::default());
    let mut g = c.benchmark_group("zu18_identification_targets");
    for (name, data) in target_inputs() {
        g.bench_function(format!("ridge_cv_all32_40poses_sigma0.02_{name}"), |b| {
            b.iter(|| adaptive_ridge(&nom, black_box(&data), &ParamSet::All, &it, &ro).expect("ok"))
        });
    }
    g.finish();
}

/// `RIDGE_TARGETS=<rounds>`: the inputs of [`targets`] without criterion, interleaved (the
/// median of 15 identifications of each per round), printing the median time of each and the
/// median per-round ratio to one target.
fn time_targets(rounds: &str) {
    let rounds: usize = rounds.parse().expect("RIDGE_TARGETS=<rounds>");
    let inputs = target_inputs();
    let nom = nominal();
    let (it, ro) = (IterOptions::default(), RidgeOptions::default());
    let median = |v: &mut Vec<f64>| {
        v.sort_by(f64::total_cmp);
        v[v.len() / 2]
    };
    let mut ms = vec![Vec::new(); inputs.len()];
    let mut ratios = vec![Vec::new(); inputs.len()];
    for _ in 0..rounds {
        let mut t = vec![0.0; inputs.len()];
        for (k, (_, data)) in inputs.iter().enumerate() {
            let mut each: Vec<f64> = (0..15)
                .map(|_| {
                    let start = std::time::Instant::now();
                    let id = adaptive_ridge(&nom, black_box(data), &ParamSet::All, &it, &ro);
                    black_box(id.expect("ok"));
                    start.elapsed().as_secs_f64() * 1e3
                })
                .collect();
            t[k] = median(&mut each);
            ms[k].push(t[k]);
        }
        for k in 0..inputs.len() {
            ratios[k].push(t[k] / t[0]);
        }
    }
    for (k, (name, data)) in inputs.iter().enumerate() {
        let id = adaptive_ridge(&nom, data, &ParamSet::All, &it, &ro).expect("ok");
        println!(
            "ridge_cv_40poses_{name}: {:.3} ms, ratio to 1 target {:.3}, {} iterations (medians of {rounds} rounds)",
            median(&mut ms[k]),
            median(&mut ratios[k]),
            id.iterations
        );
    }
}

criterion_group!(benches, identification, compliance, robust, targets);

fn main() {
    if let Ok(rounds) = std::env::var("RIDGE_COMPLIANCE") {
        time_compliance(&rounds);
        return;
    }
    if let Ok(rounds) = std::env::var("RIDGE_TARGETS") {
        time_targets(&rounds);
        return;
    }
    benches();
    Criterion::default().configure_from_args().final_summary();
}
