//! The macro-generated ZU18 (`robots::JakaZu18Paper`) against calib's generic runtime kernels
//! and against the `k` crate on the same robot (`robots/urdf/jaka_zu18_paper.urdf`), at
//! perturbed ("calibrated") parameters for calib.
//!
//! Run with `cargo bench -p robots --bench kinematics` (one bench at a time on a quiet machine,
//! e.g. `-- --warm-up-time 1 --measurement-time 4`); the AVX2/FMA build of the same code with
//! `RUSTFLAGS="-C target-cpu=x86-64-v3"` (in a target directory of its own, e.g.
//! `CARGO_TARGET_DIR=target/x86-64-v3`, so that the main one is not rebuilt). Results in
//! `robots/RESULTS.md`, the current figures in the README's Performance section. Targets: tool
//! position 40 ns, 3 x 32 Jacobian 60 ns, compensation 1 us.
//!
//! Groups:
//!
//! - `zu18_fk_position`: the tool position, generated, generic and `k`;
//! - `zu18_jacobian`: the 3 x 32 identification Jacobian, generated (by value, and
//!   `_in_place` into the caller's matrix kept from call to call, `position_jacobian_into`)
//!   and generic; for scale, `k`'s 6 x 6 geometric Jacobian. A by-value result is kept where
//!   it is (a reference goes to `black_box`), so that the harness adds no copy of the 800-byte
//!   matrix per call;
//! - `zu18_compensate_generated`: compensation with the generated robot as both models,
//!   `pose` and `position` through `calib::Compensator`, and `_given_target` (the solve alone,
//!   `calib::compensate` with the targets made beforehand, as a controller has them).
//!
//! Inputs: the nominal parameters perturbed with seed 2024 (+-0.5 mm, +-0.1 deg), as in calib's
//! benches; 64 configurations uniform within the joint limits (seed 7). Compensation cycles
//! over the first 64 of 1000 configurations (seed 11) where the pose compensation converges
//! undamped: calib's `compensate` bench uses the same rule on its own configurations, so the
//! figures of the two benches are not for the same points.
//!
//! Instructions per call: `KINEMATICS_CALLS=<kernel>:<calls>` (the kernels are listed at
//! `count_calls`) runs that many calls without criterion and prints a checksum of the results
//! (a change that keeps them keeps it); under callgrind, the count per call is the difference
//! between two runs' counts divided by the difference in calls. The kinematics go through
//! `&dyn Kinematics`, so each count includes a call. Valgrind 3.19 runs the x86-64-v3 build;
//! code with the register form of VEX `vmovq` (seen in a `-C target-cpu=native` build) needs
//! Valgrind 3.24.
//!
//! `COMPENSATE_TIME=<calls>` (see `time_calls`, 1024 configurations of seed 13) is one round
//! of calib's `benches/support/compare_builds.sh`, which times the baseline and the x86-64-v3
//! build in alternation.

#![allow(clippy::std_instead_of_core)]

use calib::compensate::Target;
use calib::rng::Rng;
use calib::{
    compensate, CompensateOptions, Compensator, JointVector, Kinematics, MdhChain, TargetKind,
};
use core::hint::black_box;
use criterion::{criterion_group, Criterion};
use robots::JakaZu18Paper;

fn perturbed() -> calib::ParamVector<32> {
    let mut rng = Rng::seed_from_u64(2024);
    let mut x = calib::ParamVector::<32>::from(JakaZu18Paper::NOMINAL);
    for (k, name) in JakaZu18Paper::PARAM_NAMES.iter().enumerate() {
        let angle = calib::ParamId::parse(name).is_some_and(|id| id.kind.is_angle());
        let size = if angle { 0.1f64.to_radians() } else { 0.5 };
        x[k] += rng.uniform(-size, size);
    }
    x
}

fn configurations() -> Vec<JointVector<6>> {
    let mut rng = Rng::seed_from_u64(7);
    let limits = JakaZu18Paper::JOINT_LIMITS;
    (0..64)
        .map(|_| JointVector::<6>::from_fn(|i, _| rng.uniform(limits[i][0], limits[i][1])))
        .collect()
}

/// The generated and the generic robot at the same perturbed parameters.
fn robots() -> (JakaZu18Paper, MdhChain<6, 32>) {
    let x = perturbed();
    let generated = JakaZu18Paper::with_params(&x).expect("finite parameters");
    let mut generic = MdhChain::<6, 32>::new(JakaZu18Paper::MODEL).expect("32 parameters");
    generic.set_params(&x).expect("finite parameters");
    (generated, generic)
}

/// Pose and position compensators from the nominal to `calibrated`, and the first 64
/// configurations where the pose compensation converges undamped.
fn compensators<'a>(
    nominal: &'a JakaZu18Paper,
    calibrated: &'a JakaZu18Paper,
) -> (
    [Compensator<'a, JakaZu18Paper, JakaZu18Paper>; 2],
    Vec<JointVector<6>>,
) {
    let opts = CompensateOptions::default();
    let pose = Compensator::new(nominal, calibrated, TargetKind::Pose, opts).expect("valid");
    let position =
        Compensator::new(nominal, calibrated, TargetKind::Position, opts).expect("valid");
    let mut rng = Rng::seed_from_u64(11);
    let limits = JakaZu18Paper::JOINT_LIMITS;
    let regular: Vec<JointVector<6>> = (0..1000)
        .map(|_| JointVector::<6>::from_fn(|i, _| rng.uniform(limits[i][0], limits[i][1])))
        .filter(|q| pose.compensate(q).is_ok_and(|c| c.converged && !c.damped()))
        .take(64)
        .collect();
    assert_eq!(regular.len(), 64);
    ([pose, position], regular)
}

fn kinematics(c: &mut Criterion) {
    let (generated, generic) = robots();
    let qs = configurations();
    let urdf = concat!(env!("CARGO_MANIFEST_DIR"), "/urdf/jaka_zu18_paper.urdf");
    let chain = k::Chain::<f64>::from_urdf_file(urdf).expect("the project's ZU18 URDF");
    let serial = k::SerialChain::from_end(chain.find("tool_joint").expect("tool joint"));
    let kq: Vec<Vec<f64>> = qs.iter().map(|q| q.iter().copied().collect()).collect();

    let mut g = c.benchmark_group("zu18_fk_position");
    g.bench_function("generated", |b| {
        let mut i = 0;
        b.iter(|| {
            i = (i + 1) & 63;
            black_box(&generated).position(black_box(&qs[i]))
        })
    });
    g.bench_function("generic", |b| {
        let mut i = 0;
        b.iter(|| {
            i = (i + 1) & 63;
            black_box(&generic).position(black_box(&qs[i]))
        })
    });
    g.bench_function("k", |b| {
        let mut i = 0;
        b.iter(|| {
            i = (i + 1) & 63;
            serial.set_joint_positions_unchecked(black_box(&kq[i]));
            black_box(serial.end_transform().translation.vector)
        })
    });
    g.finish();

    let mut g = c.benchmark_group("zu18_jacobian");
    g.bench_function("generated_3x32", |b| {
        let mut i = 0;
        b.iter(|| {
            i = (i + 1) & 63;
            // Kept in place (a reference to the result), so that the harness does not add a
            // copy of the 800-byte result per call.
            let out = black_box(&generated).position_jacobian(black_box(&qs[i]));
            black_box(&out);
        })
    });
    g.bench_function("generated_3x32_in_place", |b| {
        let mut i = 0;
        // The caller's matrix, kept from call to call (`position_jacobian_into`).
        let mut jac = calib::PositionJacobian::<32>::zeros();
        b.iter(|| {
            i = (i + 1) & 63;
            let p = black_box(&generated).position_jacobian_into(black_box(&qs[i]), &mut jac);
            black_box(&jac);
            black_box(p);
        })
    });
    g.bench_function("generic_3x32", |b| {
        let mut i = 0;
        b.iter(|| {
            i = (i + 1) & 63;
            // Kept in place (a reference to the result), so that the harness does not add a
            // copy of the 800-byte result per call.
            let out = black_box(&generic).position_jacobian(black_box(&qs[i]));
            black_box(&out);
        })
    });
    g.bench_function("k_6x6_geometric", |b| {
        let mut i = 0;
        b.iter(|| {
            i = (i + 1) & 63;
            serial.set_joint_positions_unchecked(black_box(&kq[i]));
            serial.update_transforms();
            black_box(k::jacobian(&serial))
        })
    });
    g.finish();
}

/// Compensation (`calib::Compensator`, default options) with the macro-generated robot as both
/// the nominal and the calibrated model, at the first 64 of 1000 seeded configurations where the
/// pose compensation converges undamped (the selection rule of calib's own `compensate` bench,
/// which uses the generic runtime chain and its own configurations, so the figures of the two
/// benches are not for the same points).
fn compensation(c: &mut Criterion) {
    let nominal = JakaZu18Paper::new();
    let calibrated = robots().0;
    let ([pose, position], regular) = compensators(&nominal, &calibrated);

    let opts = CompensateOptions::default();
    let mut g = c.benchmark_group("zu18_compensate_generated");
    for (name, comp) in [("pose", &pose), ("position", &position)] {
        g.bench_function(name, |b| {
            let mut i = 0;
            b.iter(|| {
                i = (i + 1) & 63;
                black_box(comp).compensate(black_box(&regular[i]))
            })
        });
        // The solve alone (`calib::compensate`): the target as the controller has it, not
        // recomputed from `q_nom` by the nominal model on every call.
        let targets: Vec<Target> = regular.iter().map(|q| comp.target(q)).collect();
        g.bench_function(format!("{name}_given_target"), |b| {
            let mut i = 0;
            b.iter(|| {
                i = (i + 1) & 63;
                compensate(
                    black_box(&calibrated),
                    black_box(&targets[i]),
                    black_box(&regular[i]),
                    &opts,
                )
            })
        });
    }
    g.finish();
}

/// `KINEMATICS_CALLS=<kernel>:<calls>` runs that many calls of one kernel over the 64
/// configurations and exits, without criterion: for instruction counts under callgrind, the
/// difference between the instruction counts of two runs divided by the difference in calls.
/// Kernels `fk`, `pose`, `jacobian_3x32`, `jacobian_3x32_in_place` (`position_jacobian_into`),
/// `joint_jacobian` (the generated robot; `generic_` in front for the runtime chain),
/// `compensate_pose` and `compensate_position`, and the same two with `_given_target`
/// (`calib::compensate` with the targets made beforehand).
fn count_calls(spec: &str) {
    let (kernel, calls) = spec
        .split_once(':')
        .expect("KINEMATICS_CALLS=<kernel>:<calls>");
    let calls: usize = calls.parse().expect("a call count");
    let (generated, generic) = robots();
    let nominal = JakaZu18Paper::new();
    let ([pose, position], regular) = compensators(&nominal, &generated);
    let (model, name): (&dyn Kinematics<6, 32>, &str) = match kernel.strip_prefix("generic_") {
        Some(name) => (&generic, name),
        None => (&generated, kernel),
    };
    let qs = configurations();
    // The targets of the kernel's kind (pose or position), made before the counted calls.
    let opts = CompensateOptions::default();
    let comp = if kernel.contains("pose") {
        &pose
    } else {
        &position
    };
    let targets: Vec<Target> = regular.iter().map(|q| comp.target(q)).collect();
    let mut acc = 0.0;
    let mut jac = calib::PositionJacobian::<32>::zeros();
    for i in 0..calls {
        let q = black_box(&qs[i & 63]);
        acc += match (kernel, name) {
            (_, "fk") => model.position(q).x,
            (_, "pose") => model.pose(q).translation.vector.x,
            (_, "jacobian_3x32") => model.position_jacobian(q).1[(0, 0)],
            (_, "jacobian_3x32_in_place") => {
                model.position_jacobian_into(q, &mut jac).x + black_box(&jac)[(0, 1)]
            }
            (_, "joint_jacobian") => model.joint_jacobian(q).1[(0, 0)],
            ("compensate_pose", _) => {
                black_box(&pose).compensate(&regular[i & 63]).expect("ok").q[0]
            }
            ("compensate_position", _) => {
                black_box(&position)
                    .compensate(&regular[i & 63])
                    .expect("ok")
                    .q[0]
            }
            ("compensate_pose_given_target" | "compensate_position_given_target", _) => {
                let k = i & 63;
                compensate(&generated, &targets[k], &regular[k], &opts)
                    .expect("ok")
                    .q[0]
            }
            _ => panic!("unknown kernel {kernel}"),
        };
    }
    println!("{kernel}: {calls} calls, checksum {acc}");
}

/// `COMPENSATE_TIME=<calls>` times that many calls of each compensation of the generated robot
/// (position and pose, through `Compensator` and through `calib::compensate` given the
/// target), cycling over 1024 seeded random configurations inside the limits, and prints one
/// `generated_<name> <ns per call>` line each, without criterion: one round of calib's
/// `benches/support/compare_builds.sh`.
fn time_calls(calls: &str) {
    let calls: usize = calls.parse().expect("COMPENSATE_TIME=<calls>");
    let nominal = JakaZu18Paper::new();
    let calibrated = robots().0;
    let ([pose, position], _) = compensators(&nominal, &calibrated);
    let opts = CompensateOptions::default();
    let mut rng = Rng::seed_from_u64(13);
    let limits = JakaZu18Paper::JOINT_LIMITS;
    let qs: Vec<JointVector<6>> = (0..1024)
        .map(|_| JointVector::<6>::from_fn(|i, _| rng.uniform(limits[i][0], limits[i][1])))
        .collect();
    for (name, comp) in [("position", &position), ("pose", &pose)] {
        let targets: Vec<Target> = qs.iter().map(|q| comp.target(q)).collect();
        let start = std::time::Instant::now();
        for i in 0..calls {
            let _ = black_box(black_box(comp).compensate(black_box(&qs[i & 1023])));
        }
        let ns = start.elapsed().as_nanos() as f64 / calls as f64;
        println!("generated_compensator_{name} {ns:.1}");
        let start = std::time::Instant::now();
        for i in 0..calls {
            let k = i & 1023;
            let _ = black_box(compensate(
                black_box(&calibrated),
                &targets[k],
                &qs[k],
                &opts,
            ));
        }
        let ns = start.elapsed().as_nanos() as f64 / calls as f64;
        println!("generated_compensate_{name}_given_target {ns:.1}");
    }
}

criterion_group!(benches, kinematics, compensation);

fn main() {
    if let Ok(spec) = std::env::var("KINEMATICS_CALLS") {
        count_calls(&spec);
        return;
    }
    if let Ok(calls) = std::env::var("COMPENSATE_TIME") {
        time_calls(&calls);
        return;
    }
    benches();
    Criterion::default().configure_from_args().final_summary();
}
