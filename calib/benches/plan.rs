//! Measurement planning: selecting 40 of 1000 seeded candidate configurations for a UR10 with
//! its base (the set-up of a laser-tracker calibration: 6 joints, base and tool point,
//! identifiable set from the redundancy analysis of the candidates), greedy D-optimal plus
//! exchange passes. Target: under 50 ms.
//!
//! Run with `cargo bench -p calib --bench plan`; results in `calib/RESULTS.md`.

use calib::plan::{select, Candidate, Design, PlanOptions};
use calib::redundancy::{analyze_at, RedundancyOptions};
use calib::rng::Rng;
use calib::sim::random_configuration;
use calib::{JointVector, Kinematics, MdhChain, MdhJoint, MdhModel, Pose6};
use core::hint::black_box;
use criterion::{criterion_group, criterion_main, Criterion};

/// P of a 6-joint robot with two betas, tool and base.
const P: usize = 38;

/// UR10 (UR's published DH regrouped as Craig MDH, mm and deg), a tool point 109 mm along the
/// flange axis and off it by 10 mm, and a base transform (a tracker some metres away).
fn ur10() -> MdhModel<6> {
    let r = |a, d, alpha, theta, beta, lim: f64| {
        MdhJoint::revolute_deg(a, d, alpha, theta, beta, [-lim, lim])
    };
    MdhModel::new(
        [
            r(0.0, 127.3, 0.0, 180.0, None, 360.0),
            r(0.0, 0.0, 90.0, 0.0, None, 360.0),
            r(-612.0, 0.0, 0.0, 0.0, Some(0.0), 180.0),
            r(-572.3, 163.941, 0.0, 0.0, Some(0.0), 360.0),
            r(0.0, 115.7, 90.0, 0.0, None, 360.0),
            r(0.0, 92.2, -90.0, 0.0, None, 360.0),
        ],
        Pose6::translation(10.0, 0.0, 109.0),
    )
    .with_beta_placement(calib::BetaPlacement::Hayati)
    .with_base(Pose6 {
        xyz: [2500.0, -800.0, 300.0],
        rpy: [0.01, -0.02, 1.2],
    })
}

fn plan(c: &mut Criterion) {
    let model = ur10();
    let chain = MdhChain::<6, P>::new(model).expect("38 parameters");
    let mut rng = Rng::seed_from_u64(27);
    let limits = chain.joint_limits();
    let candidates: Vec<JointVector<6>> = (0..1000)
        .map(|_| random_configuration(&mut rng, &limits))
        .collect();
    let r =
        analyze_at::<6, P>(&model, &candidates, &RedundancyOptions::default()).expect("analysis");
    let design = Design::new(&r);
    let mut work = vec![Candidate::<P>::EMPTY; candidates.len()];
    let mut chosen = vec![0; 40];
    let opts = PlanOptions::default();
    let mut g = c.benchmark_group("ur10_plan");
    g.sample_size(20);
    g.bench_function(format!("select_40_of_1000_{}params", design.len()), |b| {
        b.iter(|| {
            select(
                &chain,
                &design,
                black_box(&candidates),
                &mut work,
                &mut chosen,
                &mut [],
                &opts,
            )
            .expect("selects")
        })
    });
    g.finish();
}

criterion_group!(benches, plan);
criterion_main!(benches);
