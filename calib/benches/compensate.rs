//! Compensation on the ZU18 (paper Table 2) with seeded simulated errors (+-0.5 mm, +-0.1 deg on
//! all 32 parameters): one corrected command per call, the target being the nominal model's tool
//! position or pose at `q_nom` (its forward kinematics is included in the time, except in the
//! `_given_target` benches, which time the solver `compensate()` alone).
//!
//! Run with `cargo bench -p calib --bench compensate` (one bench at a time on a quiet machine,
//! e.g. `-- --warm-up-time 1 --measurement-time 4`). Results in `calib/RESULTS.md`; the issue's
//! target is 1 us per compensation.
//!
//! Group `zu18_compensate`, the generic runtime chain `MdhChain<6, 32>`:
//!
//! - `newton_position`, `newton_pose`: [`Compensator`] (the nominal forward kinematics of the
//!   target, then the Newton solve); `_estimated_sigma`: the same with the power-iteration
//!   estimate of `sigma_min` reported at every call (`CompensateOptions::estimate_sigma_min`);
//!   `_given_target`: [`calib::compensate`] alone, the targets made beforehand, as a controller
//!   has them;
//! - `first_order_position`, `first_order_pose`: [`FirstOrder`] (no calibrated model);
//! - `newton_pose_any_64_random`: the first 64 of the 256 configurations, near-singular ones
//!   included;
//! - `joint_jacobian_6x6`: the kinematics alone. Its code does not change with the solver's,
//!   so it is the control when two builds are compared on a shared machine.
//!
//! The group `zu18_compensate_compliance` times Newton compensation with joint compliance
//! against the same robot rigid; `COMPENSATE_COMPLIANCE=<rounds>` prints that pair's ratio
//! from one interleaved run.
//!
//! Inputs (`support/zu18.rs`): the ZU18 perturbed with seed 2024 is the calibrated robot;
//! 256 configurations uniform within the joint limits (seed 7). The benches other than
//! `newton_pose_any_64_random` cycle over the first 64 where the pose compensation converges
//! undamped: near-singular ones take up to `max_iter` damped steps, and are timed separately.
//!
//! Instructions per call: `COMPENSATE_CALLS=<kind>:<calls>` (kind `position`, `pose` or
//! `pose_given_target`, optionally `+estimate`; see `count_calls`) runs that many calls over
//! the same 64 configurations without criterion and prints a checksum of the results (a change
//! that keeps them keeps it). Under callgrind, the count per call is
//! `(Ir(6400 calls) - Ir(0 calls)) / 6400`, the setup cancelling out:
//!
//! ```text
//! cargo bench -p calib --bench compensate --no-run   # prints the bench executable
//! COMPENSATE_CALLS=pose:6400 valgrind --tool=callgrind <executable>
//! COMPENSATE_CALLS=pose:0 valgrind --tool=callgrind <executable>
//! ```
//!
//! The first-order benches have no count mode: callgrind over the criterion loop
//! (`-- --profile-time 1`) gives their count per criterion iteration.
//!
//! Two builds of the same code (the x86-64 baseline and `-C target-cpu=x86-64-v3`):
//! `bash calib/benches/support/compare_builds.sh [ROUNDS] [CALLS]` runs their
//! `COMPENSATE_TIME=<calls>` modes (see `time_calls`: 1024 configurations of the same seed)
//! in alternation, so that both see the same load.

use calib::{
    CompensateOptions, Compensator, FirstOrder, JointVector, Kinematics, MdhChain, Target,
    TargetKind,
};
use core::hint::black_box;
use criterion::{criterion_group, Criterion};

#[path = "support/zu18.rs"]
#[allow(dead_code)]
mod zu18;

/// The nominal ZU18 (the support module's chain is the perturbed, "real" one).
fn nominal() -> MdhChain<6, 32> {
    MdhChain::new(zu18::model()).expect("32 parameters")
}

/// Typical commands: the first 64 of `all` where the pose compensation converges undamped
/// (near-singular ones take up to `max_iter` damped steps and are timed separately).
fn regular(
    pose: &Compensator<'_, MdhChain<6, 32>, MdhChain<6, 32>>,
    all: &[JointVector<6>],
) -> Vec<JointVector<6>> {
    let regular: Vec<JointVector<6>> = all
        .iter()
        .filter(|q| pose.compensate(q).is_ok_and(|c| c.converged && !c.damped()))
        .copied()
        .take(64)
        .collect();
    assert_eq!(regular.len(), 64);
    regular
}

fn compensate(c: &mut Criterion) {
    let calibrated = zu18::chain();
    let nominal = nominal();
    let opts = CompensateOptions::default();
    let pose = Compensator::new(&nominal, &calibrated, TargetKind::Pose, opts).expect("valid");
    let all = zu18::configurations(256);
    let regular = regular(&pose, &all);
    let qs = &regular;
    let mut g = c.benchmark_group("zu18_compensate");
    for (name, kind) in [
        ("position", TargetKind::Position),
        ("pose", TargetKind::Pose),
    ] {
        let comp = Compensator::new(&nominal, &calibrated, kind, opts).expect("valid options");
        g.bench_function(format!("newton_{name}"), |b| {
            let mut i = 0;
            b.iter(|| {
                i = (i + 1) & 63;
                black_box(&comp).compensate(black_box(&qs[i]))
            })
        });
        // With the power-iteration estimate of `sigma_min` reported at every call.
        let estimating =
            Compensator::new(&nominal, &calibrated, kind, estimated(opts)).expect("valid options");
        g.bench_function(format!("newton_{name}_estimated_sigma"), |b| {
            let mut i = 0;
            b.iter(|| {
                i = (i + 1) & 63;
                black_box(&estimating).compensate(black_box(&qs[i]))
            })
        });
        // The solver alone: the target (the nominal model's forward kinematics) given.
        let targets: Vec<Target> = qs.iter().map(|q| comp.target(q)).collect();
        g.bench_function(format!("newton_{name}_given_target"), |b| {
            let mut i = 0;
            b.iter(|| {
                i = (i + 1) & 63;
                calib::compensate(
                    black_box(&calibrated),
                    black_box(&targets[i]),
                    black_box(&qs[i]),
                    &opts,
                )
            })
        });
        let fo = FirstOrder::new(&nominal, &calibrated.params(), kind, opts).expect("finite");
        g.bench_function(format!("first_order_{name}"), |b| {
            let mut i = 0;
            b.iter(|| {
                i = (i + 1) & 63;
                black_box(&fo).compensate(black_box(&qs[i]))
            })
        });
    }
    g.bench_function("newton_pose_any_64_random", |b| {
        let mut i = 0;
        b.iter(|| {
            i = (i + 1) & 63;
            black_box(&pose).compensate(black_box(&all[i]))
        })
    });
    g.bench_function("joint_jacobian_6x6", |b| {
        let mut i = 0;
        b.iter(|| {
            i = (i + 1) & 63;
            black_box(&calibrated).joint_jacobian(black_box(&qs[i]))
        })
    });
    g.finish();
}

/// Width of the run-time instance of a 6-joint robot.
const WIDE: usize = calib::dims::capacity(6);

/// The rigid nominal ZU18 on the run-time instance, and the calibrated one twice: rigid (the
/// support module's perturbed geometry) and with compliance on joints 2 and 3 as well
/// (c2 = 15, c3 = 12 urad/Nm, the masses of [`zu18::compliant_model`]).
fn compliance_chains() -> [MdhChain<6, WIDE>; 3] {
    let geometry = zu18::chain().params();
    let calibrated = |model| {
        let mut chain = MdhChain::<6, WIDE>::new(model).expect("6 joints");
        let mut x = chain.params();
        x.rows_mut(0, 32).copy_from(&geometry);
        if chain.param_count() > 32 {
            (x[32], x[33]) = (15e-6, 12e-6);
        }
        chain.set_params(&x).expect("finite");
        chain
    };
    [
        MdhChain::new(zu18::model()).expect("6 joints"),
        calibrated(zu18::model()),
        calibrated(zu18::compliant_model()),
    ]
}

/// Newton compensation (position and pose) with and without joint compliance, on the same
/// run-time instance and the same 64 regular configurations.
fn compensate_compliance(c: &mut Criterion) {
    let [nominal, rigid, compliant] = compliance_chains();
    let opts = CompensateOptions::default();
    let narrow = nominal_and_regular();
    let qs = &narrow;
    let mut g = c.benchmark_group("zu18_compensate_compliance");
    for (name, kind) in [
        ("position", TargetKind::Position),
        ("pose", TargetKind::Pose),
    ] {
        for (which, calibrated) in [("rigid", &rigid), ("compliant", &compliant)] {
            let comp = Compensator::new(&nominal, calibrated, kind, opts).expect("valid");
            g.bench_function(format!("newton_{name}_{which}"), |b| {
                let mut i = 0;
                b.iter(|| {
                    i = (i + 1) & 63;
                    black_box(&comp).compensate(black_box(&qs[i]))
                })
            });
        }
    }
    g.finish();
}

/// The 64 regular configurations of the main benches.
fn nominal_and_regular() -> Vec<JointVector<6>> {
    let (calibrated, nominal) = (zu18::chain(), nominal());
    let pose = Compensator::new(
        &nominal,
        &calibrated,
        TargetKind::Pose,
        CompensateOptions::default(),
    )
    .expect("valid");
    regular(&pose, &zu18::configurations(256))
}

/// `COMPENSATE_COMPLIANCE=<rounds>`: the compliance benches without criterion, rigid and
/// compliant interleaved (64 calls each, that many rounds), printing the median ns per call
/// of each and the median of the per-round ratios: a ratio measured in one run, which the
/// machine's drift between two criterion benches does not bias.
fn time_compliance(rounds: &str) {
    let rounds: usize = rounds.parse().expect("COMPENSATE_COMPLIANCE=<rounds>");
    let [nominal, rigid, compliant] = compliance_chains();
    let opts = CompensateOptions::default();
    let qs = nominal_and_regular();
    let median = |v: &mut Vec<f64>| {
        v.sort_by(f64::total_cmp);
        v[v.len() / 2]
    };
    for (name, kind) in [
        ("position", TargetKind::Position),
        ("pose", TargetKind::Pose),
    ] {
        let with = Compensator::new(&nominal, &compliant, kind, opts).expect("valid");
        let without = Compensator::new(&nominal, &rigid, kind, opts).expect("valid");
        let (mut a, mut b, mut r) = (Vec::new(), Vec::new(), Vec::new());
        for _ in 0..rounds {
            let mut ns = [0.0; 2];
            for (k, comp) in [&without, &with].into_iter().enumerate() {
                let start = std::time::Instant::now();
                for q in &qs {
                    let _ = black_box(black_box(comp).compensate(black_box(q)));
                }
                ns[k] = start.elapsed().as_nanos() as f64 / qs.len() as f64;
            }
            a.push(ns[0]);
            b.push(ns[1]);
            r.push(ns[1] / ns[0]);
        }
        println!(
            "newton_{name}: rigid {:.1} ns, compliant {:.1} ns, ratio {:.3} (medians of {rounds} rounds)",
            median(&mut a),
            median(&mut b),
            median(&mut r)
        );
    }
}

criterion_group!(benches, compensate, compensate_compliance);

/// `opts` with the `sigma_min` estimate reported at every call.
fn estimated(opts: CompensateOptions) -> CompensateOptions {
    CompensateOptions {
        estimate_sigma_min: true,
        ..opts
    }
}

/// `COMPENSATE_CALLS=<kind>:<calls>` (kind `position`, `pose` or `pose_given_target`, each
/// optionally followed by `+estimate` for [`estimated`] options) runs that many calls over the
/// 64 regular configurations and exits, without criterion: for instruction counts, the
/// difference between two call counts divided by the difference in calls.
fn count_calls(spec: &str) {
    let (kind, calls) = spec
        .split_once(':')
        .expect("COMPENSATE_CALLS=<kind>:<calls>");
    let calls: usize = calls.parse().expect("a call count");
    let (kind, opts) = match kind.strip_suffix("+estimate") {
        Some(kind) => (kind, estimated(CompensateOptions::default())),
        None => (kind, CompensateOptions::default()),
    };
    let calibrated = zu18::chain();
    let nominal = nominal();
    let pose = Compensator::new(&nominal, &calibrated, TargetKind::Pose, opts).expect("valid");
    let regular = regular(&pose, &zu18::configurations(256));
    let target_kind = if kind == "position" {
        TargetKind::Position
    } else {
        TargetKind::Pose
    };
    let comp = Compensator::new(&nominal, &calibrated, target_kind, opts).expect("valid");
    let targets: Vec<Target> = regular.iter().map(|q| comp.target(q)).collect();
    let mut acc = 0.0;
    for i in 0..calls {
        let k = i & 63;
        let c = if kind == "pose_given_target" {
            calib::compensate(
                black_box(&calibrated),
                black_box(&targets[k]),
                black_box(&regular[k]),
                &opts,
            )
        } else {
            black_box(&comp).compensate(black_box(&regular[k]))
        };
        acc += c.expect("compensates").q[0];
    }
    println!("{kind}: {calls} calls, checksum {acc}");
}

/// `COMPENSATE_TIME=<calls>` times that many calls of each compensation (position and pose,
/// through [`Compensator`] and through [`calib::compensate`] given the target), cycling over
/// 1024 random configurations inside the limits, and prints one `<name> <ns per call>` line
/// each, without criterion: one round of `benches/support/compare_builds.sh`, which runs two
/// builds of this binary in turn.
fn time_calls(calls: &str) {
    let calls: usize = calls.parse().expect("COMPENSATE_TIME=<calls>");
    let calibrated = zu18::chain();
    let nominal = nominal();
    let opts = CompensateOptions::default();
    let qs = zu18::configurations(1024);
    for (name, kind) in [
        ("position", TargetKind::Position),
        ("pose", TargetKind::Pose),
    ] {
        let comp = Compensator::new(&nominal, &calibrated, kind, opts).expect("valid");
        let targets: Vec<Target> = qs.iter().map(|q| comp.target(q)).collect();
        let start = std::time::Instant::now();
        for i in 0..calls {
            let _ = black_box(black_box(&comp).compensate(black_box(&qs[i & 1023])));
        }
        let ns = start.elapsed().as_nanos() as f64 / calls as f64;
        println!("compensator_{name} {ns:.1}");
        let start = std::time::Instant::now();
        for i in 0..calls {
            let k = i & 1023;
            let c = calib::compensate(black_box(&calibrated), &targets[k], &qs[k], &opts);
            let _ = black_box(c);
        }
        let ns = start.elapsed().as_nanos() as f64 / calls as f64;
        println!("compensate_{name}_given_target {ns:.1}");
    }
}

fn main() {
    if let Ok(spec) = std::env::var("COMPENSATE_CALLS") {
        count_calls(&spec);
        return;
    }
    if let Ok(calls) = std::env::var("COMPENSATE_TIME") {
        time_calls(&calls);
        return;
    }
    if let Ok(rounds) = std::env::var("COMPENSATE_COMPLIANCE") {
        time_compliance(&rounds);
        return;
    }
    benches();
    Criterion::default().configure_from_args().final_summary();
}
