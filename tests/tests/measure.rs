//! Richer measurement set-ups: several targets per pose and full-pose samples
//! (`calib::measure`), from the rows of the Jacobian to identification round trips.

use crate::common::*;
use calib::measure::{pose_count, row_count};
use calib::sim::{preset_errors, ErrorSizes, Simulator};
use calib::{
    adaptive_ridge, CompensateOptions, Compensator, Error, Identification, IterOptions, Kinematics,
    MdhChain, ParamSet, RidgeOptions, Sample, TargetKind,
};
use nalgebra::{Rotation3, Vector3};

/// Three reflectors on a tool plate (mm, tool frame): an equilateral triangle of 60 mm radius
/// around the tool point.
pub(crate) fn plate() -> [Vector3<f64>; 3] {
    [
        Vector3::new(60.0, 0.0, 0.0),
        Vector3::new(-30.0, 51.961_524_227_066_32, 0.0),
        Vector3::new(-30.0, -51.961_524_227_066_32, 5.0),
    ]
}

type Zu18 = MdhChain<6, 32>;

fn zu18_truth(seed: u64) -> (Zu18, Simulator<Zu18, 6, 32>) {
    let nominal = Zu18::new(zu18()).unwrap();
    let truth = preset_errors(&nominal, &ErrorSizes::default(), seed);
    let sim = Simulator::new(nominal, &truth, seed + 1, 0.0).unwrap();
    (nominal, sim)
}

/// `poses` random configurations, each measured at every target of `targets` (with an
/// orientation of weight `mm_per_rad` when given).
fn measured(
    sim: &mut Simulator<Zu18, 6, 32>,
    poses: usize,
    targets: &[Vector3<f64>],
    orientation: Option<f64>,
) -> Vec<Sample<6>> {
    let mut out = Vec::new();
    for _ in 0..poses {
        let q = sim.configuration();
        for t in targets {
            out.push(match orientation {
                None => sim.measure_target(&q, t),
                Some(k) => sim.measure_pose(&q, t, 0.0, k),
            });
        }
    }
    out
}

/// The rows of a target sample and of a full-pose sample are the finite differences of its
/// error (central, step 1e-6 mm or rad), on every parameter of the ZU18. The full-pose sample
/// is measured at the predicted orientation: the rows are the derivative of the predicted
/// rotation, which the error's derivative equals where the error is zero (elsewhere they differ
/// by the log map's `e x d / 2` term, which leaves the fit's gradient `J^T e` unchanged).
#[test]
fn rows_are_the_derivatives_of_the_error() {
    let (nominal, mut sim) = zu18_truth(3);
    let q = sim.configuration();
    let t = plate()[1];
    let pose = nominal.pose(&q);
    let samples = [
        Sample::new(q, Vector3::new(100.0, 200.0, 300.0)).with_target(t),
        Sample::new(q, Vector3::new(100.0, 200.0, 300.0))
            .with_target(t)
            .with_orientation(pose.rotation, 700.0),
    ];
    for s in samples {
        let jac = calib::measure::jacobian(&nominal, &s);
        let x0 = nominal.params();
        let mut worst = 0.0f64;
        for c in 0..32 {
            let h = 1e-6;
            let at = |d: f64| {
                let mut x = x0;
                x[c] += d;
                let mut k = nominal;
                k.set_params(&x).unwrap();
                let e = s.error(&k);
                let r = e.rotation.unwrap_or_default() * e.mm_per_rad;
                [e.position.x, e.position.y, e.position.z, r.x, r.y, r.z]
            };
            let (ep, em) = (at(h), at(-h));
            for row in 0..s.rows() {
                // d error / d x = -J.
                let fd = -(ep[row] - em[row]) / (2.0 * h);
                let err = (fd - jac[(row, c)]).abs() / (1.0 + jac[(row, c)].abs());
                worst = worst.max(err);
            }
        }
        assert!(
            worst < 1e-6,
            "{} rows: worst relative error {worst:e}",
            s.rows()
        );
    }
}

/// The targets of one pose are consecutive samples with the same joint values; the folds are by
/// pose, so 4 poses of 3 targets are too few for 5 folds.
#[test]
fn targets_of_a_pose_count_once() {
    let (nominal, mut sim) = zu18_truth(4);
    let samples = measured(&mut sim, 4, &plate(), None);
    assert_eq!((samples.len(), pose_count(&samples)), (12, 4));
    assert_eq!(row_count(&samples), 36);
    let full = measured(&mut sim, 2, &plate()[..1], Some(500.0));
    assert_eq!((pose_count(&full), row_count(&full)), (2, 12));
    let err = adaptive_ridge(
        &nominal,
        &samples,
        &ParamSet::All,
        &IterOptions::default(),
        &RidgeOptions::default(),
    )
    .unwrap_err();
    assert!(
        matches!(err, Error::TooFewSamples { got: 4, need: 5 }),
        "{err}"
    );
}

/// A bad target or orientation is an error naming the sample and the field.
#[test]
fn invalid_targets_and_orientations_are_named() {
    let (nominal, mut sim) = zu18_truth(5);
    let mut samples = measured(&mut sim, 10, &plate(), Some(300.0));
    samples[7].target.y = f64::NAN;
    let run = |s: &[Sample<6>]| {
        adaptive_ridge(
            &nominal,
            s,
            &ParamSet::All,
            &IterOptions::default(),
            &RidgeOptions::default(),
        )
        .unwrap_err()
        .to_string()
    };
    assert_eq!(
        run(&samples),
        "samples[7]: target y is NaN; target points must be finite"
    );
    samples[7].target.y = 0.0;
    if let Some(o) = samples[9].orientation.as_mut() {
        o.mm_per_rad = 0.0;
    }
    assert!(run(&samples).starts_with("samples[9]: rotation weight (mm per rad) is 0"));
}

/// What the identification of a noise-free round trip got right: the worst position error of
/// any target on validation poses (mm) and the worst orientation error of the tool frame (rad).
fn validation_errors(
    id: &Identification<32>,
    nominal: &Zu18,
    sim: &mut Simulator<Zu18, 6, 32>,
) -> (f64, f64) {
    let calibrated = id.calibrated(nominal).unwrap();
    let (mut mm, mut rad) = (0.0f64, 0.0f64);
    for _ in 0..200 {
        let q = sim.configuration();
        for t in plate() {
            let s = sim.measure_pose(&q, &t, 0.0, 1.0);
            let e = s.error(&calibrated);
            mm = mm.max(e.position.norm());
            rad = rad.max(e.angle().unwrap());
        }
    }
    (mm, rad)
}

/// The angle of a small rotation from its antisymmetric part (`Rotation3::angle` takes an
/// `acos`, which cannot resolve angles below about 2e-8 rad).
fn small_angle(r: &Rotation3<f64>) -> f64 {
    let m = r.matrix();
    Vector3::new(
        m[(2, 1)] - m[(1, 2)],
        m[(0, 2)] - m[(2, 0)],
        m[(1, 0)] - m[(0, 1)],
    )
    .norm()
        / 2.0
}

/// Pose compensation with `calibrated` brings the true robot within `(mm, rad)` of the nominal
/// poses of 200 random configurations.
fn compensation_errors(
    calibrated: &Zu18,
    nominal: &Zu18,
    sim: &mut Simulator<Zu18, 6, 32>,
) -> (f64, f64) {
    let comp = Compensator::new(
        nominal,
        calibrated,
        TargetKind::Pose,
        CompensateOptions::default(),
    )
    .unwrap();
    let (mut mm, mut rad) = (0.0f64, 0.0f64);
    let mut done = 0;
    while done < 200 {
        let q = sim.configuration();
        let Ok(c) = comp.compensate(&q) else { continue };
        if !c.converged {
            continue; // near a singularity of the arm: not what this test is about
        }
        done += 1;
        let (want, got) = (nominal.pose(&q), sim.truth().pose(&c.q));
        mm = mm.max((want.translation.vector - got.translation.vector).norm());
        rad = rad.max(small_angle(&(want.rotation.inverse() * got.rotation)));
    }
    (mm, rad)
}

/// Issue target: ZU18 with preset errors, 3 simulated targets, noise-free. Every target is
/// fitted at the 1e-10 mm level, the tool frame's orientation to 1e-9 rad, and pose
/// compensation brings the true robot within 1e-6 mm and 1e-8 rad of the nominal pose.
#[test]
fn three_targets_identify_the_tool_orientation() {
    let (nominal, mut sim) = zu18_truth(1);
    let train = measured(&mut sim, 40, &plate(), None);
    let id = adaptive_ridge(
        &nominal,
        &train,
        &ParamSet::All,
        &IterOptions::default(),
        &RidgeOptions::default(),
    )
    .unwrap();
    let (mm, rad) = validation_errors(&id, &nominal, &mut sim);
    println!(
        "3 targets, 40 poses: {} iterations, training RMS {:.3e} mm; validation: worst target \
         {mm:.3e} mm, worst tool orientation {rad:.3e} rad",
        id.iterations, id.rms
    );
    assert!(mm < 1e-9, "worst target error {mm:e} mm");
    assert!(rad < 1e-9, "worst tool orientation error {rad:e} rad");
    // The tool rotations are identified, not kept at the prior; `theta6` and `d6` stay
    // redundant with the tool frame (a turn about, or a shift along, the last axis is one of
    // the tool frame's), and so do the tool parameters they combine with.
    let layout = nominal.layout();
    let redundant: Vec<String> = (0..32)
        .filter(|&k| id.redundant[k])
        .map(|k| layout[k].to_string())
        .collect();
    println!("redundant with 3 targets: {redundant:?}");
    for name in ["rx_t", "ry_t", "rz_t"] {
        let k = layout.iter().position(|p| p.to_string() == name).unwrap();
        assert!(id.deviation()[k] != 0.0, "{name} stayed nominal");
    }
    assert!(redundant.iter().any(|n| n == "theta6"), "{redundant:?}");
    let calibrated = id.calibrated(&nominal).unwrap();
    let (cmm, crad) = compensation_errors(&calibrated, &nominal, &mut sim);
    println!("pose compensation: within {cmm:.3e} mm and {crad:.3e} rad of the nominal poses");
    assert!(cmm < 1e-6 && crad < 1e-8, "{cmm:e} mm, {crad:e} rad");
}

/// The same round trip with full-pose samples of the tool point (one target, orientation
/// weighted by 1000 mm per rad).
#[test]
fn full_poses_identify_the_tool_orientation() {
    let (nominal, mut sim) = zu18_truth(1);
    let train = measured(&mut sim, 40, &[Vector3::zeros()], Some(1000.0));
    let id = adaptive_ridge(
        &nominal,
        &train,
        &ParamSet::All,
        &IterOptions::default(),
        &RidgeOptions::default(),
    )
    .unwrap();
    let (mm, rad) = validation_errors(&id, &nominal, &mut sim);
    println!(
        "full poses, 40 poses: {} iterations, training RMS {:.3e} mm; validation: worst target \
         {mm:.3e} mm, worst tool orientation {rad:.3e} rad",
        id.iterations, id.rms
    );
    assert!(mm < 1e-9, "worst target error {mm:e} mm");
    assert!(rad < 1e-9, "worst tool orientation error {rad:e} rad");
    let calibrated = id.calibrated(&nominal).unwrap();
    let (cmm, crad) = compensation_errors(&calibrated, &nominal, &mut sim);
    println!("pose compensation: within {cmm:.3e} mm and {crad:.3e} rad of the nominal poses");
    assert!(cmm < 1e-6 && crad < 1e-8, "{cmm:e} mm, {crad:e} rad");
}

/// Identification, the sample errors and rows, the evaluation and the outlier list allocate
/// nothing with targets and full poses either (with and without a robust loss).
#[test]
fn targets_and_full_poses_allocate_nothing() {
    use crate::alloc_free::allocations_in;
    let (nominal, sim) = zu18_truth(8);
    let mut noisy = Simulator::new(nominal, &sim.truth().params(), 9, 0.02).unwrap();
    let mut train = measured(&mut noisy, 30, &plate(), None);
    train.extend(measured(&mut noisy, 10, &[Vector3::zeros()], Some(200.0)));
    let huber = IterOptions {
        loss: calib::Loss::HUBER,
        ..IterOptions::default()
    };
    for opts in [IterOptions::default(), huber] {
        let (n, id) = allocations_in(|| {
            adaptive_ridge(
                &nominal,
                &train,
                &ParamSet::All,
                &opts,
                &RidgeOptions::default(),
            )
        });
        let id = id.unwrap();
        assert_eq!(n, 0, "identification allocated {n} times");
        let cal = id.calibrated(&nominal).unwrap();
        let (n, sum) = allocations_in(|| {
            let mut sum = 0.0;
            for s in &train {
                sum += s.error(&cal).norm_squared() + calib::measure::jacobian(&cal, s)[(4, 7)];
            }
            let e = calib::eval::Evaluation::new(&nominal, &cal, &train).unwrap();
            sum + e.after.rms
                + e.after.rotation.unwrap().rms
                + id.outliers(&cal, &train, 2.0).count() as f64
        });
        assert!(sum.is_finite());
        assert_eq!(n, 0, "errors and evaluation allocated {n} times");
    }
}
