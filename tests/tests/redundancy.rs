//! Redundancy analysis: the paper's list on the ZU18, rules against numbers on several
//! robots, the null-space relations, bad input and allocation.

use crate::alloc_free::allocations_in;
use crate::common::*;
use calib::redundancy::{analyze, analyze_at, rules, Reason, Redundancy, RedundancyOptions, Rule};
use calib::rng::Rng;
use calib::{
    BetaPlacement, Error, JointVector, Kinematics, MdhChain, MdhJoint, MdhModel, ParamId,
    ParamKind, Pose6,
};
use nalgebra::{SMatrix, SymmetricEigen};

const PAPER_LIST: [&str; 10] = [
    "rx_t", "ry_t", "rz_t", "z_t", "d3", "d4", "alpha5", "a5", "theta5", "theta6",
];

fn id(name: &str) -> ParamId {
    ParamId::parse(name).unwrap()
}

fn sorted(mut v: Vec<String>) -> Vec<String> {
    v.sort();
    v
}

fn redundant_names<const P: usize>(r: &Redundancy<P>) -> Vec<String> {
    sorted(r.redundant_params().map(|(id, _)| id.to_string()).collect())
}

fn rule_names<const P: usize>(r: &Redundancy<P>) -> Vec<String> {
    sorted(
        r.layout
            .iter()
            .zip(&r.rules)
            .filter(|(_, h)| h.is_some())
            .map(|(id, _)| id.to_string())
            .collect(),
    )
}

fn analyse<const N: usize, const P: usize>(model: &MdhModel<N>) -> Redundancy<P> {
    analyze::<N, P>(model, &RedundancyOptions::default()).unwrap()
}

/// Independent check for the ZU18 sizes: the unit-scaled Gram matrix of the `mask`ed columns
/// over 60 fresh configurations, decomposed by nalgebra's `SymmetricEigen`; returns the
/// singular values (square roots of the eigenvalues), descending.
fn gram_singular_values(model: &MdhModel<6>, mask: &[bool; 32], seed: u64) -> [f64; 32] {
    let chain = MdhChain::<6, 32>::new(*model).unwrap();
    let mut rng = Rng::seed_from_u64(seed);
    let limits = chain.joint_limits();
    let mut g = SMatrix::<f64, 32, 32>::zeros();
    for _ in 0..60 {
        let (_, mut j) = chain.position_jacobian(&random_q(&mut rng, &limits));
        for (k, keep) in mask.iter().enumerate() {
            if !keep {
                j.column_mut(k).fill(0.0);
            }
        }
        g += j.transpose() * j;
    }
    let scale = SMatrix::<f64, 32, 1>::from_fn(|k, _| {
        let d = g[(k, k)];
        if d > 1e-20 {
            1.0 / d.sqrt()
        } else {
            0.0
        }
    });
    let gs = SMatrix::<f64, 32, 32>::from_fn(|i, k| g[(i, k)] * scale[i] * scale[k]);
    let e = SymmetricEigen::new(gs);
    let mut sv: [f64; 32] = core::array::from_fn(|k| e.eigenvalues[k].max(0.0).sqrt());
    sv.sort_by(|a, b| b.total_cmp(a));
    sv
}

#[test]
fn zu18_paper_placement_rank_22_and_the_papers_list() {
    let r = analyse::<6, 32>(&zu18());
    println!("{r}");
    assert_eq!(r.rank, 22);
    assert!(r.rules_agree());
    assert!(r.preference_honoured);
    let paper = sorted(PAPER_LIST.iter().map(|s| s.to_string()).collect());
    assert_eq!(rule_names(&r), paper, "the rules give the paper's list");
    assert_eq!(redundant_names(&r), paper, "the numbers confirm it");
    assert_eq!(r.kept.iter().filter(|k| **k).count(), 22);
    for name in PAPER_LIST {
        assert!(
            matches!(r.reason(id(name)), Some(Reason::Rule(_))),
            "{name}"
        );
    }
    // Singular values of the unit-column stack: 22 of order 0.1..2, then rounding level.
    println!("singular values: {:?}", r.singular_values);
    assert!(r.singular_values[21] > 0.1, "{:?}", r.singular_values);
    assert!(r.singular_values[22] < 1e-13, "{:?}", r.singular_values);
    assert!(r.gap > 1e10, "gap {}", r.gap);
    assert!(r.condition_number < 20.0, "{}", r.condition_number);

    // Removing the paper's list leaves a full-rank 22 (independent: nalgebra on the Gram of
    // fresh configurations; the Gram squares the condition number, still a clean gap).
    let mut mask = [true; 32];
    for name in PAPER_LIST {
        mask[r.index_of(id(name)).unwrap()] = false;
    }
    let sv = gram_singular_values(&zu18(), &mask, 77);
    println!("kept-set singular values (Gram): {sv:?}");
    assert!(sv[21] > 1e-2 * sv[0], "{sv:?}");
    assert!(sv[22] < 1e-7 * sv[0], "{sv:?}");
    // And all 32 columns also have rank 22: the list removes only redundant directions.
    let sv_all = gram_singular_values(&zu18(), &[true; 32], 78);
    assert!(
        sv_all[21] > 1e-2 * sv_all[0] && sv_all[22] < 1e-7 * sv_all[0],
        "{sv_all:?}"
    );
    // Our own singular values agree with nalgebra's on the kept block (same set, other
    // configurations: compare the conditioning, not the values).
    let ours = r.singular_values[0] / r.singular_values[21];
    let theirs = sv[0] / sv[21];
    assert!(ours < 20.0 && theirs < 20.0, "{ours} {theirs}");
}

#[test]
fn zu18_hayati_placement_rank_23_theta5_becomes_identifiable() {
    let r = analyse::<6, 32>(&zu18().with_beta_placement(BetaPlacement::Hayati));
    println!("{r}");
    assert_eq!(r.rank, 23);
    assert!(r.rules_agree());
    let now_kept: Vec<&str> = PAPER_LIST
        .iter()
        .copied()
        .filter(|n| r.is_kept(id(n)))
        .collect();
    assert_eq!(now_kept, ["theta5"]);
    // beta4 is identifiable in both placements; with the paper's it stands in for theta5.
    assert!(r.is_kept(id("beta4")) && r.is_kept(id("beta3")));
    let paper = analyse::<6, 32>(&zu18());
    assert!(matches!(
        paper.reason(id("theta5")),
        Some(Reason::Rule(Rule::BetaOnNextAxis { joint: 4, .. }))
    ));
    // Independent: the Hayati model's 32 columns have rank 23.
    let sv = gram_singular_values(
        &zu18().with_beta_placement(BetaPlacement::Hayati),
        &[true; 32],
        79,
    );
    assert!(sv[22] > 1e-2 * sv[0] && sv[23] < 1e-7 * sv[0], "{sv:?}");
}

/// Rules and numbers agree, the rank is what the structure predicts, and the gap is clean.
fn check_agreement<const N: usize, const P: usize>(
    model: &MdhModel<N>,
    rank: usize,
) -> Redundancy<P> {
    let r = analyse::<N, P>(model);
    assert!(r.rules_agree(), "rules and numbers disagree:\n{r}");
    assert_eq!(r.rank, rank, "{r}");
    assert!(r.preference_honoured, "{r}");
    assert!(r.gap > 1e9, "gap {}:\n{r}", r.gap);
    assert_eq!(r.numerical_only().count(), 0);
    assert_eq!(r.rules_not_confirmed().count(), 0);
    for (_, red) in r.redundant_params() {
        assert!(red.residual < 1e-12, "{r}");
    }
    r
}

#[test]
fn rules_and_numbers_agree_on_every_robot() {
    let hay = BetaPlacement::Hayati;
    check_agreement::<6, 38>(&zu18().with_base(some_base()), 24);
    check_agreement::<6, 38>(&zu18().with_base(some_base()).with_beta_placement(hay), 25);
    // UR5e (MDH from the published DH table): 30 - 9.
    let ur = check_agreement::<6, 30>(&ur5e(), 21);
    assert!(!ur.is_kept(id("d4")) && !ur.is_kept(id("a5")) && !ur.is_kept(id("alpha5")));
    check_agreement::<6, 36>(&ur5e().with_base(some_base()), 23);
    // Panda: a6 = 88 mm, so theta6 depends on a6 and d7 together (three-column relation).
    let panda_r = check_agreement::<7, 34>(&panda(), 27);
    assert!(matches!(
        panda_r.reason(id("a6")),
        Some(Reason::Rule(Rule::WristTwist { offset, .. })) if offset == 88.0
    ));
    check_agreement::<7, 40>(&panda().with_base(some_base()), 29);
    // Prismatic joint 2: a2 and d3 lie in the span of the other fixed translations.
    let pr = check_agreement::<4, 23>(&with_prismatic(), 14);
    assert!(matches!(
        pr.reason(id("a2")),
        Some(Reason::Rule(Rule::PrismaticTranslations { joint: 2, .. }))
    ));
    check_agreement::<4, 23>(&with_prismatic().with_beta_placement(hay), 15);
    check_agreement::<4, 29>(&with_prismatic().with_base(some_base()), 16);
    check_agreement::<4, 29>(
        &with_prismatic()
            .with_base(some_base())
            .with_beta_placement(hay),
        17,
    );
    // A gantry: three prismatic joints then a wrist.
    let g = check_agreement::<5, 26>(&gantry(), 15);
    assert!(matches!(
        g.reason(id("theta4")),
        Some(Reason::Rule(Rule::PrismaticParallelRotation {
            joint: 3,
            ..
        }))
    ));
    check_agreement::<5, 32>(&gantry().with_base(some_base()), 16);
}

#[test]
fn tool_off_the_last_axis_makes_theta6_identifiable() {
    let r = check_agreement::<6, 32>(&zu18_offset_tool(), 24);
    assert!(r.is_kept(id("theta6")));
    assert!(r.is_kept(id("alpha5")) && r.is_kept(id("a5")));
    // theta6 takes the angle of the tool offset: y_t goes instead.
    assert!(matches!(
        r.reason(id("y_t")),
        Some(Reason::Rule(Rule::ToolOffAxis { last: 6, .. }))
    ));
    let h = check_agreement::<6, 32>(
        &zu18_offset_tool().with_beta_placement(BetaPlacement::Hayati),
        25,
    );
    assert!(h.is_kept(id("theta6")) && h.is_kept(id("theta5")));
    // With only y_t off the axis, x_t is the one that goes.
    let mut m = zu18();
    m.tool = Pose6::translation(0.0, 30.0, 15.0);
    let r = check_agreement::<6, 32>(&m, 24);
    assert!(!r.is_kept(id("x_t")) && r.is_kept(id("y_t")) && r.is_kept(id("theta6")));
}

#[test]
fn rule_conditions_use_tolerances() {
    // alpha2 off by 1e-7 rad: still parallel within the default 1e-6 rad.
    let mut m = zu18();
    m.joints[2].alpha = 1e-7;
    let hits = rules::<6, 32>(&m, &RedundancyOptions::default()).unwrap();
    assert!(matches!(hits[9], Some(Rule::ParallelAxes { joint: 3, .. })));
    // One degree: not parallel any more; d3 becomes (weakly) identifiable and the numbers
    // agree with the rules that rank is 23.
    m.joints[2].alpha = 1f64.to_radians();
    let r = check_agreement::<6, 32>(&m, 23);
    assert!(r.is_kept(id("d3")));
    println!(
        "alpha2 = 1 deg: smallest kept singular value {:.3e}",
        r.singular_values[22]
    );
    // alpha3 = 180 deg: antiparallel axes, d4 = -d3.
    let mut m = zu18();
    m.joints[3].alpha = core::f64::consts::PI;
    let r = check_agreement::<6, 32>(&m, 22);
    let d4 = r.redundant[r.index_of(id("d4")).unwrap()].unwrap();
    assert!(matches!(
        d4.reason,
        Reason::Rule(Rule::ParallelAxes {
            antiparallel: true,
            ..
        })
    ));
    assert!((d4.compensation[r.index_of(id("d2")).unwrap()] - 1.0).abs() < 1e-9);
    assert!(d4.reason.to_string().contains("alpha3 = 180 deg"));
}

#[test]
fn where_no_rule_applies_the_numbers_decide_and_say_so() {
    // alpha2 = 1e-9 rad with a rule tolerance of 1e-12 rad: the parallel-axes rule does not
    // fire, but d3's column is within 1e-9 of d2's, far below the genuine directions (~0.3).
    let mut m = zu18();
    m.joints[2].alpha = 1e-9;
    let tight = RedundancyOptions {
        angle_tol: 1e-12,
        ..RedundancyOptions::default()
    };
    let r = analyze::<6, 32>(&m, &tight).unwrap();
    assert_eq!(r.rank, 22);
    assert!(!r.rules_agree());
    assert_eq!(r.numerical_only().collect::<Vec<_>>(), [id("d3")]);
    assert_eq!(r.reason(id("d3")), Some(Reason::Numerical));
    let text = r.to_string();
    assert!(
        text.contains("DISAGREE") && text.contains("no rule covers it"),
        "{text}"
    );
    // A rule tolerance so loose that the rule fires on alpha2 = 1 deg: the numbers keep d3
    // (its singular value ~1e-4 is a genuine direction) and the report says so.
    m.joints[2].alpha = 1f64.to_radians();
    let loose = RedundancyOptions {
        angle_tol: 0.1,
        ..RedundancyOptions::default()
    };
    let r = analyze::<6, 32>(&m, &loose).unwrap();
    assert_eq!(r.rank, 23);
    assert!(r.is_kept(id("d3")));
    assert_eq!(
        r.rules_not_confirmed().map(|(p, _)| p).collect::<Vec<_>>(),
        [id("d3")]
    );
    assert!(r.to_string().contains("rule NOT confirmed"));
}

/// Moving a redundant parameter by `h` and the kept ones by `compensation * h` leaves every
/// position unchanged to first order, at configurations and step sizes the analysis never saw:
/// the change is small against the first-order size of the move, and shrinks like `h^2`.
fn check_null_space<const N: usize, const P: usize>(model: &MdhModel<N>, seed: u64) {
    let r = analyse::<N, P>(model);
    let chain = MdhChain::<N, P>::new(*model).unwrap();
    let x0 = chain.params();
    let limits = chain.joint_limits();
    let mut rng = Rng::seed_from_u64(seed);
    let mut probe = chain;
    let mut worst = 0.0f64;
    let mut checked = 0;
    for (k, red) in r.redundant.iter().enumerate() {
        let Some(red) = red else { continue };
        for _ in 0..5 {
            let unit = if r.layout[k].kind.is_angle() {
                1e-5
            } else {
                1e-2
            };
            let h = unit * rng.uniform(0.5, 1.0) * if rng.below(2) == 0 { 1.0 } else { -1.0 };
            // First-order size of the move: what the parameters would do one by one (mm).
            let mut size = h.abs() * r.column_scale[k];
            for (kk, c) in red.compensation.iter().enumerate() {
                size += (c * h).abs() * r.column_scale[kk];
            }
            let qs: Vec<JointVector<N>> = (0..10).map(|_| random_q(&mut rng, &limits)).collect();
            let mut moved = |step: f64| -> f64 {
                let mut x = x0;
                x[k] += step;
                for (kk, c) in red.compensation.iter().enumerate() {
                    x[kk] += c * step;
                }
                probe.set_params(&x).unwrap();
                qs.iter()
                    .map(|q| (probe.position(q) - chain.position(q)).norm())
                    .fold(0.0, f64::max)
            };
            let (big, small) = (moved(h), moved(h / 10.0));
            let name = r.layout[k];
            assert!(
                big <= 1e-3 * size + 1e-11,
                "{name}: moved {big:e} mm, first-order size {size:e} mm"
            );
            assert!(
                small <= big / 50.0 + 1e-11,
                "{name}: not second order: {big:e} mm at h, {small:e} mm at h/10"
            );
            if size > 0.0 {
                worst = worst.max(big / size);
            }
            checked += 1;
        }
    }
    assert_eq!(checked, 5 * r.redundant_count());
    println!("worst |dp| / first-order size: {worst:e}");
}

#[test]
fn null_space_moves_leave_positions_unchanged_to_first_order() {
    let hay = BetaPlacement::Hayati;
    check_null_space::<6, 32>(&zu18(), 1);
    check_null_space::<6, 32>(&zu18().with_beta_placement(hay), 2);
    check_null_space::<6, 38>(&zu18().with_base(some_base()), 3);
    check_null_space::<6, 32>(&zu18_offset_tool(), 4);
    check_null_space::<6, 30>(&ur5e(), 5);
    check_null_space::<7, 34>(&panda(), 6);
    check_null_space::<4, 23>(&with_prismatic(), 7);
    check_null_space::<4, 29>(
        &with_prismatic()
            .with_base(some_base())
            .with_beta_placement(hay),
        8,
    );
    check_null_space::<5, 26>(&gantry(), 9);
}

#[test]
fn the_dependencies_read_as_the_rules_say() {
    let r = analyse::<6, 32>(&zu18());
    let red = |n: &str| r.redundant[r.index_of(id(n)).unwrap()].unwrap();
    let at = |n: &str| r.index_of(id(n)).unwrap();
    // d3 and d4 are compensated by d2 (all along the parallel axes), -1 mm/mm.
    for n in ["d3", "d4"] {
        assert!((red(n).compensation[at("d2")] + 1.0).abs() < 1e-9);
    }
    // z_t by d6; alpha5 by d5 with the lever d6 + z_t = 118.5 mm.
    assert!((red("z_t").compensation[at("d6")] + 1.0).abs() < 1e-9);
    assert!((red("alpha5").compensation[at("d5")].abs() - 118.5).abs() < 1e-6);
    // theta5 by beta4 (1 rad/rad), a5 by beta4 (1 / 118.5 rad/mm).
    assert!((red("theta5").compensation[at("beta4")].abs() - 1.0).abs() < 1e-9);
    assert!((red("a5").compensation[at("beta4")].abs() - 1.0 / 118.5).abs() < 1e-9);
    // Zero columns depend on nothing.
    for n in ["theta6", "rx_t", "ry_t", "rz_t"] {
        assert!(red(n).compensation.iter().all(|c| *c == 0.0), "{n}");
    }
    let text = r.to_string();
    for needle in [
        "rank 22",
        "rules and numerical check: agree",
        "d4 duplicates d3: axes 3 and 4 are parallel (alpha3 = 0 deg)",
        "theta5 duplicates beta4",
        "compensate with: d2 -1.000000 mm/mm",
    ] {
        assert!(text.contains(needle), "missing {needle:?} in\n{text}");
    }
}

#[test]
fn user_configurations_and_seeds() {
    // The paper's 40 random training configurations are enough for rank 22.
    let chain = MdhChain::<6, 32>::new(zu18()).unwrap();
    let mut rng = Rng::seed_from_u64(2024);
    let qs: Vec<JointVector<6>> = (0..40)
        .map(|_| random_q(&mut rng, &chain.joint_limits()))
        .collect();
    let r = analyze_at::<6, 32>(&zu18(), &qs, &RedundancyOptions::default()).unwrap();
    assert_eq!(r.rank, 22);
    assert!(r.rules_agree());
    assert_eq!(r.configurations, 40);
    // Other seeds and sample counts: same rank and set.
    let base = analyse::<6, 32>(&zu18());
    for (seed, n) in [(1u64, 11usize), (2, 50), (3, 1000)] {
        let o = RedundancyOptions {
            seed,
            configurations: n,
            ..RedundancyOptions::default()
        };
        let r = analyze::<6, 32>(&zu18(), &o).unwrap();
        assert_eq!(r.rank, 22, "seed {seed}, {n} configurations");
        assert_eq!(r.kept, base.kept);
    }
}

#[test]
fn bad_input_is_an_error_not_a_panic() {
    let few = RedundancyOptions {
        configurations: 10,
        ..RedundancyOptions::default()
    };
    let e = analyze::<6, 32>(&zu18(), &few).unwrap_err();
    assert_eq!(e, Error::TooFewConfigurations { got: 10, need: 11 });
    assert!(e.to_string().contains("11"), "{e}");
    let q = JointVector::<6>::from([0.1, 0.2, 0.3, 0.4, 0.5, 0.6]);
    let e = analyze_at::<6, 32>(&zu18(), &[q; 5], &RedundancyOptions::default()).unwrap_err();
    assert_eq!(e, Error::TooFewConfigurations { got: 5, need: 11 });
    // All configurations equal.
    let e = analyze_at::<6, 32>(&zu18(), &[q; 200], &RedundancyOptions::default()).unwrap_err();
    assert_eq!(
        e,
        Error::DegenerateConfigurations {
            distinct: 1,
            need: 11
        }
    );
    assert!(e.to_string().contains("all configurations equal"), "{e}");
    // Every joint range a single value: the sampler cannot vary anything.
    let mut m = zu18();
    for j in &mut m.joints {
        j.limits = [0.3, 0.3];
    }
    let e = analyze::<6, 32>(&m, &RedundancyOptions::default()).unwrap_err();
    assert_eq!(
        e,
        Error::DegenerateConfigurations {
            distinct: 1,
            need: 11
        }
    );
    // An infinite limit cannot be sampled.
    let mut m = zu18();
    m.joints[3].limits[1] = f64::INFINITY;
    let e = analyze::<6, 32>(&m, &RedundancyOptions::default()).unwrap_err();
    assert_eq!(e, Error::UnboundedJointLimits { joint: 4 });
    // A NaN configuration.
    let mut qs = vec![q; 20];
    for (k, qk) in qs.iter_mut().enumerate() {
        qk[0] = k as f64 * 0.1;
    }
    qs[7][2] = f64::NAN;
    let e = analyze_at::<6, 32>(&zu18(), &qs, &RedundancyOptions::default()).unwrap_err();
    assert_eq!(e, Error::NonFiniteConfiguration { index: 7 });
    // Wrong P.
    let e = analyze::<6, 33>(&zu18(), &RedundancyOptions::default()).unwrap_err();
    assert_eq!(
        e,
        Error::ParamCountMismatch {
            expected: 32,
            got: 33
        }
    );
    // Only joint 1 moves: many directions unexcited, still a clean answer (no panic).
    let mut m = zu18();
    for j in m.joints.iter_mut().skip(1) {
        j.limits = [0.4, 0.4];
    }
    match analyze::<6, 32>(&m, &RedundancyOptions::default()) {
        Ok(r) => assert!(r.rank < 22, "rank {}", r.rank),
        Err(e) => assert!(matches!(e, Error::AmbiguousRank { .. }), "{e}"),
    }
}

#[test]
fn the_analysis_allocates_nothing() {
    let m = zu18().with_base(some_base());
    let chain = MdhChain::<6, 38>::new(m).unwrap();
    let mut rng = Rng::seed_from_u64(9);
    let qs: Vec<JointVector<6>> = (0..100)
        .map(|_| random_q(&mut rng, &chain.joint_limits()))
        .collect();
    let opts = RedundancyOptions::default();
    let (n, out) = allocations_in(|| {
        let a = analyze::<6, 38>(&m, &opts).map(|r| r.rank);
        let b = analyze_at::<6, 38>(&m, &qs, &opts).map(|r| r.rank);
        let c = rules::<6, 38>(&m, &opts).map(|h| h.iter().filter(|x| x.is_some()).count());
        let d = analyze::<6, 32>(
            &zu18(),
            &RedundancyOptions {
                configurations: 3,
                ..opts
            },
        );
        (a, b, c, d.is_err())
    });
    assert_eq!(n, 0, "the analysis allocated {n} times");
    assert_eq!(out, (Ok(24), Ok(24), Ok(14), true));
}

fn gantry() -> MdhModel<5> {
    MdhModel::new(
        [
            MdhJoint::prismatic_deg(0.0, 0.0, 0.0, 0.0, None, [0.0, 1000.0]),
            MdhJoint::prismatic_deg(0.0, 0.0, -90.0, -90.0, None, [0.0, 800.0]),
            MdhJoint::prismatic_deg(0.0, 0.0, -90.0, 0.0, None, [0.0, 500.0]),
            MdhJoint::revolute_deg(0.0, 100.0, 0.0, 0.0, None, [-180.0, 180.0]),
            MdhJoint::revolute_deg(30.0, 0.0, 90.0, 0.0, None, [-120.0, 120.0]),
        ],
        Pose6::translation(10.0, 0.0, 80.0),
    )
}

#[test]
fn tool_rotations_and_kinds() {
    // Table 1 row 1 on a tool with a rotation: still zero columns.
    let r = analyse::<4, 23>(&with_prismatic());
    for k in [ParamKind::ToolRx, ParamKind::ToolRy, ParamKind::ToolRz] {
        assert!(matches!(
            r.reason(ParamId::global(k)),
            Some(Reason::Rule(Rule::ToolRotation { .. }))
        ));
    }
}

#[test]
fn hayati_beta_on_a_perpendicular_axis_and_base_gimbal_lock() {
    // A Hayati beta on joint 5 of the ZU18: alpha4 = 90 deg, a4 = 0, so it turns about axis 4.
    let mut m = zu18().with_beta_placement(BetaPlacement::Hayati);
    m.joints[4].beta = Some(0.0);
    let r = check_agreement::<6, 33>(&m, 23);
    assert!(matches!(
        r.reason(id("beta5")),
        Some(Reason::Rule(Rule::BetaOnPreviousAxis { joint: 5 }))
    ));
    // Base pitch 90 deg: base roll and yaw coincide; alpha0 (along the yaw axis here) is
    // still absorbed, theta1 supplies the missing rotation and is kept.
    let mut b = some_base();
    b.rpy[1] = core::f64::consts::FRAC_PI_2;
    let r = check_agreement::<6, 38>(&zu18().with_base(b), 24);
    assert!(matches!(
        r.reason(id("base_rz")),
        Some(Reason::Rule(Rule::BaseGimbalLock))
    ));
    assert!(r.is_kept(id("theta1")) && !r.is_kept(id("alpha0")));
    check_null_space::<6, 38>(&zu18().with_base(b), 10);
}
