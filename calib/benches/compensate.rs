//! Compensation on the ZU18 (paper Table 2) with seeded simulated errors (+-0.5 mm, +-0.1 deg on
//! all 32 parameters): one corrected command per call, the target being the nominal model's tool
//! position or pose at `q_nom` (its forward kinematics is included in the time, except in the
//! `_given_target` benches, which time the solver `compensate()` alone).
//!
//! Run with `cargo bench -p calib --bench compensate`. The group `zu18_compensate_compliance`
//! times Newton compensation with joint compliance against the same robot rigid;
//! `COMPENSATE_COMPLIANCE=<rounds>` prints that pair's ratio from one interleaved run. Results
//! in `calib/RESULTS.md`.
//!
//! Medians measured on the development machine (2-core "Intel Xeon Processor" VM, shared: load
//! average 7-9 during these runs, so several times slower than on an idle core and noisy by
//! +-30 %; `-- --warm-up-time 1 --measurement-time 3`). "Before" is the previous version of the
//! solver (Newton and chord steps alternating, three joint Jacobians and a forward kinematics,
//! divisions in every triangular solve, inverse iteration for `sigma_min` at every Jacobian),
//! run back to back with "after" at the same load; instructions per call by callgrind on the
//! same 64 configurations (regular ones, every pose compensation undamped).
//!
//! | bench | before: median | after: median | after: instructions per call |
//! |---|---|---|---|
//! | `newton_position` | 2.16 us | 1.45-1.50 us | 7 360 |
//! | `newton_position_given_target` (no nominal FK) | | 1.38 us | |
//! | `newton_pose` | 3.87 us | 2.46 us | 13 370 |
//! | `newton_pose_given_target` (no nominal FK) | | 2.34 us | |
//! | `newton_pose_any_64_random` (near-singular ones included) | 4.89 us | 2.7-3.6 us | |
//! | `first_order_position` | 1.16 us | 0.73-0.75 us | 3 750 |
//! | `first_order_pose` | 1.81 us | 1.11-1.13 us | 6 170 |
//! | `joint_jacobian_6x6` | 0.18-0.25 us | | 1 255 |
//!
//! Quiet re-run after the kinematics work was merged (one bench at a time, nothing else running,
//! `--measurement-time 4`): `newton_position` 0.68 us, `newton_position_given_target` 0.65 us,
//! `newton_pose` 1.18 us, `newton_pose_given_target` 1.13 us, `newton_pose_any_64_random` 2.15 us,
//! `first_order_position` 0.36 us, `first_order_pose` 0.64 us, `joint_jacobian_6x6` 0.14 us.
//!
//! The target is 1 us per compensation: met for position targets, not for pose targets.
//! A pose compensation is now one nominal forward kinematics (the target, 1 140 instructions),
//! two joint Jacobians (1 255 each), one calibrated forward kinematics to check the result, two
//! 6 x 6 Gram factorisations and one `sigma_min` estimate; a position one the same with tool
//! points (577) instead of poses and 3 x 3 factorisations.
//!
//! Instructions per call, counted with `COMPENSATE_CALLS=<kind>:<calls>` (see `count_calls`:
//! the same 64 regular configurations, no criterion) under callgrind as
//! `(Ir(6400 calls) - Ir(0 calls)) / 6400`. Solver work since the table above: the inverse
//! Cholesky factor in one routine (no separate inversion pass and pivot check), the power
//! iteration for `sigma_min` started cold from the largest column of `(J J^T)^-1` (no warm-start
//! state), the task Jacobian scaled with one factor per entry, the pose residual and
//! `R_target R^T` built entry by entry:
//!
//! | count | before | after |
//! |---|---|---|
//! | `newton_pose` (with the nominal FK) | 12 934 | 12 346 |
//! | `newton_pose_given_target` | 12 003 | 11 416 |
//! | `newton_position` | 7 335 | 7 127 |
//!
//! Of the 12 346, the kinematics (not this module) are about 4 900: the nominal and the checking
//! forward kinematics (about 1 070 each) and two joint Jacobians (about 1 300 each, as called
//! here); the final `sigma_min` about 980. Wall clock, before and after back to back at a
//! load average of 3 (other builds running; CPU time of 640 000 calls, four alternations):
//! pose 1.65-1.77 us before, 1.55-1.67 us after (about 6 % less), position 0.92-0.95 us both.
//! Scaled to the quiet figure above, a pose compensation is about 1.1 us: the 1 us target is
//! still not met. Tried and dropped: four Lanczos steps with Laguerre's method on the
//! tridiagonal for `sigma_min` (exact for 3 x 3, five times as accurate for 6 x 6, but more
//! instructions and about 5 % more time: longer chains of divisions and square roots); the
//! first power step as one triangular product; `X v` as column updates; the task Jacobian by a
//! copy then a column scaling (all more instructions); `J J^T` as dot products of the columns
//! of `J^T` (no change).
//!
//! Quiet medians on main after this work, on the machine the project now runs on (2-core shared
//! "AMD EPYC" VM, 2.45 GHz, x86-64 baseline target; one bench at a time, nothing else running,
//! `--warm-up-time 1 --measurement-time 4`; this machine is slower on this bench than the Xeon
//! above, so compare instruction counts across machines): `newton_position` 0.95-0.98 us,
//! `newton_position_given_target` 0.86 us, `newton_pose` 1.59-1.86 us (two runs),
//! `newton_pose_given_target` 1.46 us, `newton_pose_any_64_random` 2.27 us,
//! `first_order_position` 0.43 us, `first_order_pose` 0.68 us, `joint_jacobian_6x6` 107 ns.
//! The 1 us target: met for position targets (barely, on this machine), not for pose targets.
//!
//! Then: the second step's corrected solve skipped when the second-order term is below a tenth
//! of the tolerance (the step from a point whose residual is already third order); the inverse
//! Cholesky factor written in place into one of two alternating slots (no copies of the factor
//! through return values; the previous one survives a failed factorisation, whose conditioning
//! report needs it); the first power-iteration vector as `X^T` times column `k` of `X` (one
//! triangular product less). Instructions per call, same 64 configurations:
//!
//! | count | before | skipped solve | + in place | + first power vector |
//! |---|---|---|---|---|
//! | `newton_pose` (with the nominal FK) | 12 319 | 12 202 | 12 047 | 12 006 |
//! | `newton_pose_given_target` | 11 388 | 11 271 | 11 116 | 11 075 |
//! | `newton_position` | 7 128 | 7 066 | 7 027 | 7 021 |
//!
//! Wall clock, before and after alternating twice at a load average of 4.7-4.9 (other builds
//! running; `--warm-up-time 1 --measurement-time 4`), too noisy for a 2.5 % difference:
//! `newton_pose` 3.28 and 1.66 us before, 1.58 and 1.64 us after; `newton_pose_given_target`
//! 1.70 and 1.55 us before, 1.49 and 1.61 us after; `newton_position` 1.24 and 0.98 us before,
//! 0.99 and 0.89 us after. The worst residuals of the workspace accuracy test are unchanged
//! by the skipped solve (3.4e-11 mm position, 7.3e-11 mm and 8.1e-14 rad pose, the same
//! iteration histograms).
//!
//! Per call before these, for a pose target (callgrind, with the solver's functions kept out
//! of line): the joint Jacobian 1 303 (twice), the pose 1 054 (twice), the final `sigma_min`
//! 970 to 1 140 (5.2 triangular products `X^T X v` of about 126 instructions each, the rest
//! norms, quotients and the diagonal), each factorisation about 1 550 with its Gram matrix (450)
//! and Cholesky factor (415), the second-order term 330 (twice).
//!
//! Tried for the square pose case and dropped: `J^-1` by Gauss-Jordan elimination with partial
//! pivoting instead of the Gram matrix and its inverse Cholesky factor, the Newton step as
//! `J^-1 e` and the same certified bound `1 / |J^-1|_F` (the Gram path kept for damping).
//! Forming `J^-1` is `6^3` = 216 multiply-adds, the same as `J J^T`, its factor, the factor's
//! inverse and the trace together (217), and the power iteration for `sigma_min` on
//! `J^-T J^-1` costs more per step than on `X^T X`: 13 280, then 12 351 (index loops instead of
//! iterators), then 12 746 (branch-free elimination rows, power steps as two products with
//! `J^-1`) instructions per pose compensation, against 12 319. An LU factor alone gives only the
//! looser bound `1 / (|U^-1|_F |L^-1|_F)`, which falls below the threshold at 220 of 2000
//! random configurations of the perturbed ZU18 whose `sigma_min` is above it (the Cholesky
//! bound at none), and still needs two triangular inverses (70 multiply-adds) for it. Also
//! tried: `g^-1 = X^T X` formed once for the power iteration (pose 12 493, position 7 058
//! against 12 253 and 7 104: it takes only about four steps); a task-Jacobian loop without the
//! per-row factor array (pose 12 405 against 12 319); `J J^T` by whole columns for `M = 6`
//! (vectorisable, pose 12 169 against 12 047).
//!
//! Where a pose compensation's 12 000 instructions go, roughly: kinematics 4 700 (two
//! Jacobians, two poses), the final `sigma_min` about 900, the two factorisations about 2 900
//! (out of line; their copies, removed since, were about 150 of it), the rest (solves,
//! second-order terms, residuals and rotation vectors, the task Jacobians, limits) spread over
//! many small pieces. The target needs about 7 300 per pose compensation, i.e. under
//! 2 600 outside the kinematics: not reached.
//!
//! Quiet medians on main after this work (one bench at a time, nothing else running,
//! `--warm-up-time 1 --measurement-time 4`, two runs): `newton_position` 0.86-0.91 us,
//! `newton_position_given_target` 0.84-0.87 us, `newton_pose` 1.48-1.51 us,
//! `newton_pose_given_target` 1.49-1.54 us, `newton_pose_any_64_random` 2.39-2.41 us,
//! `first_order_position` 0.43-0.45 us, `first_order_pose` 0.72-0.79 us,
//! `joint_jacobian_6x6` 111-118 ns. The 1 us target: met for position targets, not for pose
//! targets.
//!
//! Then, for latency rather than instructions (a pose compensation ran at about 3.3
//! instructions per cycle, the kinematics alone at 4.2: the solver's chains of square roots
//! and divisions were waiting): the inverse Cholesky factor through the square-root-free
//! `L1 D L1^T` (each pivot waits for one division instead of a square root and a division; the
//! square roots of the reciprocal pivots run beside the chain), and the power iteration for
//! `sigma_min` scaled by `1 / |u|^2`, computed beside the step's triangular products, instead of
//! dividing the vector by the Rayleigh quotient after them (no division on the step chain).
//! Instructions per call hardly change (`newton_pose` 12 006 -> 12 179, `newton_position`
//! 7 021 -> 7 069). Medians, old (main before) and new bench binaries alternately, three
//! rounds, load average about 1, `--warm-up-time 1 --measurement-time 3` (ranges over the
//! rounds; the unchanged joint Jacobian is the control):
//!
//! | bench | before | after |
//! |---|---|---|
//! | `newton_position` | 0.87-0.91 us | 0.77-0.78 us |
//! | `newton_position_given_target` | 0.85-0.94 us | 0.75-0.77 us |
//! | `newton_pose` | 1.48-1.81 us | 1.40-1.46 us |
//! | `newton_pose_given_target` | 1.41-1.49 us | 1.30-1.39 us |
//! | `newton_pose_any_64_random` | 2.18-2.27 us | 2.06-2.11 us |
//! | `first_order_position` | 0.42-0.54 us | 0.35-0.38 us |
//! | `first_order_pose` | 0.69-0.73 us | 0.63-0.67 us |
//! | `joint_jacobian_6x6` (unchanged code) | 108-118 ns | 108-116 ns |
//!
//! In the quietest round (control 107.7 ns in both) a pose compensation took 1.48 us before
//! and 1.40 us after. A build without the check for a subnormal pivot (12 084 instructions)
//! measured 1.35-1.40 us against 1.48-1.64 us in an earlier window; the check itself is
//! within the noise (three variants of it: 1.41-1.54 us). Tried in the same way and
//! dropped: two partial sums in the triangular products (shorter chains, more instructions:
//! pose 1.43-1.44 us against 1.35-1.42 us without), and the small-angle rotation vector without
//! its square root (no measurable change). The 1 us target: still met for position targets
//! only; a pose compensation now runs at about 3.5 instructions per cycle, so what is left is
//! instructions.
//!
//! Then, for instructions: the power-iteration estimate of `sigma_min` that every call made
//! once its iteration ended (for the report only: the damping decision had used the certified
//! bound `1 / |X|_F`) is now made only when `CompensateOptions::estimate_sigma_min` asks for
//! it; by default the report is that bound where it clears the threshold and the estimate
//! where it does not (the damping decision then needs it; `SigmaMinKind`). And the inverse
//! Cholesky factor keeps its scratch matrices (`w = L1 D` and `L1`) in the two triangles of
//! its output, instead of two zeroed 6 x 6 locals (two `memset` calls per factorisation).
//! Instructions per call, same 64 configurations (the `_estimated_sigma` benches and the
//! `+estimate` counts time the estimate):
//!
//! | count | before | bound reported | + factor in place | with `estimate_sigma_min` |
//! |---|---|---|---|---|
//! | `newton_pose` (with the nominal FK) | 12 179 | 11 260 | 11 091 | 12 047 |
//! | `newton_pose_given_target` | 11 248 | 10 329 | 10 160 | |
//! | `newton_position` | 7 069 | 6 627 | 6 589 | 7 050 |
//!
//! The final build (after review: the estimate, when asked for, is made beside the damping
//! decision instead of changing it) counts `newton_pose` 11 104, `newton_pose_given_target`
//! 10 172, `newton_position` 6 588, and with `estimate_sigma_min` 12 059 and 7 049.
//! `FirstOrder` reports the bound in the same way: per criterion iteration (callgrind over the
//! bench loop, `--profile-time 1`), `first_order_pose` 5 672 -> 4 792 and
//! `first_order_position` 3 277 -> 2 914 instructions, both changes together.
//!
//! Wall clock could not confirm it on the day: the host was busy (the unchanged joint Jacobian,
//! the control, had medians of 115-215 ns against 108-116 quiet). Alternating the previous
//! main and this build, 10 rounds of `--warm-up-time 0.5 --measurement-time 1`, the lowest and
//! the middle of the ten medians: `newton_pose` 1.52 / 2.40 us before, 1.43 / 2.14 us after
//! (with the estimate 1.68 / 2.50 us); `newton_position` 0.85 / 1.19 us before, 1.07 / 1.21 us
//! after; the control 115 / 187 ns and 123 / 197 ns. The quiet medians above are the last
//! reliable ones; by instruction count a pose compensation is now about 9 % cheaper, and the
//! 1 us target would still need about 2 500 fewer instructions at the same rate (3.5 per cycle).
//!
//! Where the 11 100 instructions of a pose compensation go (callgrind, line tables, 6 400
//! calls): the kinematics about 4 700 (two joint Jacobians of about 1 320 and two poses of
//! about 1 020: the nominal target and the final check), the solver about 6 400 (of which the
//! two Gram matrices about 760, the two factorisations about 880, the triangular products of
//! the solves about 650). A typical call linearises at `q_nom` and takes the step with its
//! second-order correction, linearises again, takes a Newton step, and checks with a pose.
//!
//! Frame arithmetic through calib's `lanes` module (each 3-vector operation on an SSE2 (x, y)
//! pair and a scalar z, results the same to the bit; see `robots/benches/kinematics.rs`):
//! this bench's generic runtime chain gains little, pose 11 100 -> 10 998 instructions, given
//! target 10 169 -> 10 092, position 6 586 -> 6 556 (with the estimate 12 056 -> 11 954 and
//! 7 047 -> 7 017; the "before" figures re-measured on the old code in the same session, a few
//! instructions from the table above); the macro-generated robot, whose pose loses a fifth of
//! its instructions and its joint Jacobian a sixth, more (`zu18_compensate_generated` in the
//! robots bench).
//!
//! The Cholesky factor's column loop written out (`unrolled!`; LLVM had kept it as a loop for
//! the 6 x 6 Gram matrix), the same operations in the same order (the count mode's checksums
//! are unchanged): pose 10 998 -> 10 229 instructions, given target 10 092 -> 9 323, position
//! 6 559 -> 6 548 (with the estimate 11 954 -> 11 185 and 7 020 -> 7 009). Not re-timed: the
//! host was contended (see `robots/benches/kinematics.rs` for the generated robot).
//!
//! The per-call overheads as straight-line code (the options check, the target's finiteness
//! test, the start's and each step's joint-limit tests), the factor slots filled with NaN
//! stores instead of `memset` calls, joint kinds read once per call, and the joint Jacobian
//! written in place (`Kinematics::joint_jacobian_into`); same results (the count mode's
//! checksums are unchanged): pose 10 229 -> 9 850 instructions, given target 9 323 -> 8 774
//! (`compensate()` checks its options on every call), position 6 548 -> 6 325.
//!
//! The Newton loop's scratch Jacobians filled with NaN stores instead of zeros (a `memset`
//! call), the Gram matrix started from the first column's products; same results: pose 9 850
//! -> 9 655, given target 8 774 -> 8 579, position 6 325 -> 6 282. Medians of two runs in a
//! quiet window (the `robots` bench's generated FK at 51.5-52.2 ns then): `newton_position`
//! 0.65 us, `newton_position_given_target` 0.61 us, `first_order_position` 0.30 us,
//! `newton_pose` 1.15-1.16 us, `newton_pose_given_target` 1.06 us, `first_order_pose` 0.45 us.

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
