//! Compensation on the ZU18 (paper Table 2) with seeded simulated errors (+-0.5 mm, +-0.1 deg on
//! all 32 parameters): one corrected command per call, the target being the nominal model's tool
//! position or pose at `q_nom` (its forward kinematics is included in the time).
//!
//! Run with `cargo bench -p calib --bench compensate`.
//!
//! Medians measured on the development machine (2-core "Intel Xeon Processor" VM, shared: load
//! average about 7 during the run, so these are several times slower than on an idle core;
//! `-- --warm-up-time 1 --measurement-time 3`):
//!
//! | bench | median | callgrind instructions per call |
//! |---|---|---|
//! | `newton_position` | 2.3 us | 7 800 |
//! | `newton_pose` | 4.6 us | 13 300 |
//! | `newton_pose_any_64_random` (near-singular ones included) | 6.1 us | |
//! | `first_order_position` | 1.3 us | 3 800 |
//! | `first_order_pose` | 2.1 us | 6 100 |
//! | `joint_jacobian_6x6` | 0.28 us | 1 450 |
//!
//! The target is 1 us per compensation; it was not shown here (see the report of the
//! change). A pose compensation is one nominal forward kinematics (the target), two joint
//! Jacobians, two calibrated forward kinematics and two 6 x 6 factorisations.

use calib::{
    CompensateOptions, Compensator, FirstOrder, JointVector, Kinematics, MdhChain, TargetKind,
};
use core::hint::black_box;
use criterion::{criterion_group, criterion_main, Criterion};

#[path = "support/zu18.rs"]
#[allow(dead_code)]
mod zu18;

/// The nominal ZU18 (the support module's chain is the perturbed, "real" one).
fn nominal() -> MdhChain<6, 32> {
    MdhChain::new(zu18::model()).expect("32 parameters")
}

fn compensate(c: &mut Criterion) {
    let calibrated = zu18::chain();
    let nominal = nominal();
    let opts = CompensateOptions::default();
    // Typical commands: configurations where the pose compensation converges undamped
    // (near-singular ones take up to `max_iter` damped steps and are timed separately).
    let pose = Compensator::new(&nominal, &calibrated, TargetKind::Pose, opts).expect("valid");
    let all = zu18::configurations(256);
    let regular: Vec<JointVector<6>> = all
        .iter()
        .filter(|q| pose.compensate(q).is_ok_and(|c| c.converged && !c.damped()))
        .copied()
        .take(64)
        .collect();
    assert_eq!(regular.len(), 64);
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

criterion_group!(benches, compensate);
criterion_main!(benches);
