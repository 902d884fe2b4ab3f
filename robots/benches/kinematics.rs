//! The macro-generated ZU18 (`robots::JakaZu18Paper`) against calib's generic runtime kernels
//! and against the `k` crate on the same robot (`robots/urdf/jaka_zu18_paper.urdf`), at
//! perturbed ("calibrated") parameters for calib.
//!
//! Run with `cargo bench -p robots --bench kinematics`. Medians are reported in the closing notes
//! of the change that added this bench, with the machine.
//!
//! Last measured (2-core shared VM, Intel Xeon 2.6 GHz, SSE2 baseline target, other builds
//! running: load 7, which doubles every figure, `k` included): generated FK 78 ns, generic
//! 74 ns, `k` 691 ns; 3 x 32 Jacobian generated 210 ns, generic 249 ns. Same-condition
//! minimum of 30 runs: generated FK 39-40 ns (was 55), 3 x 32 Jacobian 105 ns (was 154-181).
//! Quiet re-run on main (one bench at a time, `--warm-up-time 1 --measurement-time 4`): generated
//! FK 41.1 ns, generic 45.6 ns, `k` 355 ns; 3 x 32 Jacobian generated 103 ns, generic 124 ns,
//! `k` 6 x 6 geometric Jacobian 1.47 us.
//! Instructions per call (callgrind): generated FK 548, 3 x 32 Jacobian 1380 (was 1751).
//!
//! Rotation columns from the stored axis point (`w x (p - o)`, one cross product per column
//! instead of two) and the Jacobian kept in place by the bench (the harness had copied the
//! 800-byte result on every call, about 100 instructions): 3 x 32 Jacobian 1379 + 100 (harness
//! copy) -> 1286 instructions per call, everything included. Quiet medians on the machine the
//! project now runs on (2-core shared "AMD EPYC" VM, 2.45 GHz, x86-64 baseline target, one bench
//! at a time, two runs): generated FK 52.9-53.4 ns, generic 62.3-64.3 ns, `k` 318-332 ns (6.0-6.2x
//! the generated one); 3 x 32 Jacobian generated 113-129 ns, generic 127-131 ns, `k` 6 x 6
//! geometric Jacobian 1.08-1.14 us. The same code built with `-C target-cpu=native` (AVX2, FMA)
//! was not measurably faster under load (1057 instead of 1334 instructions in the generated
//! Jacobian kernel, no fused multiply-adds: Rust does not contract them), so the project keeps
//! the baseline target. Targets (FK <= 40 ns, Jacobian <= 60 ns): not met on this machine.
//!
//! Why, by a pipeline model (`llvm-mca -mcpu=znver3` on the generated FK's fast path, 540
//! instructions; callgrind for the counts): 130 cycles per call back to back, which is the
//! measured 53 ns at 2.45 GHz; the floating-point pipes alone would need 90, so the data
//! dependencies set the pace. They are the six `sin_cos` (about 50 cycles: reduction,
//! polynomials, quadrant selection), then the tip term and five rigid transforms of a vector in
//! one chain (about 9 cycles each). The 40 ns budget is 98 cycles. Tried, none faster in the
//! model: the chain split in two halves joined by one frame product (630 instructions, 132
//! cycles); the vector rotated instead of the segment frames (509 instructions, 154 cycles: the
//! rotation joins the chain); a `-C target-cpu=znver3` build (408 instructions, 137 cycles);
//! fused multiply-adds in `sin_cos` (the six alone: 61 -> 52-55 cycles, and only in such a
//! build). The frame kernels (pose, Jacobians) left more on the table: a six-joint frame
//! propagation modelled alone takes 464 instructions and 101 cycles as the compiler vectorises
//! the 3-vectors, 335 and 70 with SSE2 intrinsics holding each vector as an (x, y) pair and a
//! scalar z, 353 and 76 with the intrinsics only in the operations on plain vectors; the `wide`
//! crate's `f64x2` gave 458 and 118.
//!
//! So calib's frame operations (elementary rotations, translations along an axis, frame
//! products) now go through its `lanes` module: the last form, the one module that allows
//! `unsafe` (SSE2 intrinsics on values, enabled at compile time on x86-64), with the same
//! operations in the same order as before, so every result is the same to the bit (a hash of
//! the position, pose and the three Jacobians of both robots at 2 000 configurations is
//! unchanged). Instructions per call, callgrind, before -> after (the same bench built on both):
//!
//! | kernel | generated | generic |
//! |---|---|---|
//! | pose | 1 074 -> 858 | 1 086 -> 1 061 |
//! | 6 x 6 joint Jacobian (what compensation calls) | 1 284 -> 1 068 | 1 342 -> 1 317 |
//! | 3 x 32 identification Jacobian | 1 326 -> 1 286 | 1 610 -> 1 521 |
//! | position FK | 582 -> 589 | 741 -> 751 |
//! | pose compensation (`zu18_compensate_generated`) | 11 068 -> 10 177 | |
//! | position compensation | 6 119 -> 5 701 | |
//!
//! (`KINEMATICS_CALLS`, see `count_calls`; the kinematics through `&dyn Kinematics`, so each
//! count includes a call.)
//!
//! The position kernel keeps the compiler's code for its chain of `Frame::apply` (with the
//! vector split into its pair and z, each link waits for a shuffle: 154 instead of 126 model
//! cycles); its segment rotations and tip term do use `lanes`, 7-10 instructions more per call,
//! and in the model 126 cycles against 130 before. The generic chain decides its structure at
//! run time, and there the compiler's code was already close. Wall clock, before and after
//! alternately on a contended host (every figure 1.5-2x the quiet ones), six runs each:
//! generated pose compensation 1.57-2.53 us before, 1.29-2.39 us after; position 0.83-1.20 us
//! before, 0.69-1.16 us after; the FK and the Jacobians within the noise. The counts, not
//! these, are the evidence; the 1 us pose target stays unmet (about 10 200 instructions at 3.5
//! per cycle would be 1.2 us).
//!
//! A later quiet run confirmed it (same code, same counts; two runs, `--warm-up-time 1
//! --measurement-time 4`, in which the generated FK took 53.9-54.9 ns as in the quiet runs
//! above): generated pose compensation 1.19-1.24 us, position 0.64-0.66 us; generic FK
//! 63.3-68.2 ns, `k` 324-386 ns; 3 x 32 Jacobian generated 134-136 ns, generic 132-141 ns.
//!
//! The group now also times the solve alone, `pose_given_target` and `position_given_target`
//! (`calib::compensate` with the targets made beforehand, as a controller has them: no nominal
//! FK per call). Then calib's Cholesky factor had its column loop written out (`unrolled!`):
//! for the 6 x 6 Gram matrix LLVM had kept it as a loop, testing the inner loops' lengths at
//! run time. The same operations in the same order (the count mode's checksums are unchanged).
//! Instructions per call, this bench built on the old and the new code:
//!
//! | kernel | before | after |
//! |---|---|---|
//! | `compensate_pose` | 10 183 | 9 391 |
//! | `compensate_pose_given_target` | 9 464 | 8 672 |
//! | `compensate_position` | 5 710 | 5 714 |
//! | `compensate_position_given_target` | 5 262 | 5 266 |
//!
//! (The 3 x 3 factor of a position target was already straight-line code.) Medians on the new
//! code, three runs in a quiet window (`--warm-up-time 1 --measurement-time 3`, the generated
//! FK 52.2-55.1 ns in the same runs): `pose` 1.13-1.16 us (1.19-1.24 us before, the quiet run
//! above), `pose_given_target` 1.06-1.10 us, `position` 0.62-0.64 us, `position_given_target`
//! 0.60-0.61 us. The 1 us target is still missed, by 6-10 % for the solve alone. Old and new
//! alternately, three rounds, in a busier window (FK 54-68 ns): `pose_given_target`
//! 1.14-1.25 us before, 1.09-1.30 us after; `pose` 1.27-1.42 us before, 1.17-1.77 us after.
//!
//! Then compensation lost its per-call overheads, with the same results (the count mode's
//! checksums are unchanged): the options check, the target's finiteness test, the start's
//! limit check and each step's joint-limit test as straight-line code; the factor slots filled
//! with NaN stores instead of `memset` calls; joint kinds read once per call; `W dq` taken from
//! the second-order sums; and the joint Jacobian written in place
//! (`Kinematics::joint_jacobian_into`, which the by-value `joint_jacobian` now calls).
//! Instructions per call, this bench built on the old and the new code:
//!
//! | kernel | before | after |
//! |---|---|---|
//! | `compensate_pose` | 9 391 | 8 985 |
//! | `compensate_pose_given_target` | 8 672 | 8 099 |
//! | `compensate_position` | 5 714 | 5 423 |
//! | `compensate_position_given_target` | 5 266 | 4 808 |
//! | `joint_jacobian` (by value) | 1 068 | 1 166 |
//!
//! Four rounds alternating with the old code, on a host contended all session (the generated FK
//! 64-74 ns in these runs, against 52-55 ns quietly): `pose_given_target` 1.34-1.67 us after,
//! 1.73-1.91 us before; `pose` 1.65-2.09 us after, 1.21-1.92 us before; `position_given_target`
//! 0.71-0.82 us after, 0.70-1.10 us before. No quiet window, so no claim on the 1 us target: at
//! the rate of the last quiet runs (8 672 instructions in 1.06-1.10 us), 8 099 would take about
//! 0.99-1.03 us.
//!
//! A `-C target-cpu=native` build (AVX2 on this machine). Valgrind 3.19 cannot run it (it lacks
//! the register form of VEX `vmovq`); 3.24 can. Instructions per call, the same code (of the
//! time after the options check, before the other changes of the last paragraph), baseline and
//! native build:
//!
//! | kernel | x86-64 baseline | `target-cpu=native` |
//! |---|---|---|
//! | `fk` | 589 | 451 |
//! | `pose` | 858 | 635 |
//! | `joint_jacobian` | 1 068 | 776 |
//! | `jacobian_3x32` | 1 286 | 925 |
//! | `compensate_pose` | 9 348 | 7 505 |
//! | `compensate_pose_given_target` | 8 462 | 6 844 |
//! | `compensate_position_given_target` | 5 101 | 4 037 |
//!
//! The three-operand AVX encoding removes most register copies; Rust does not contract
//! multiply-adds, so there are no FMAs. Until calib's square root went through `lanes::sqrt`,
//! libm's inline-assembly `sqrtsd` kept its legacy SSE encoding in such a build, and the
//! native build's `position` compensation took 1.7-2.0 us against 0.63-0.72 us for the
//! baseline build in the same runs. Since then, five rounds alternating the two builds on the
//! contended host (medians of each run, min / median / max over the five): FK 58.7 / 60.0 /
//! 67.2 ns native against 55.7 / 57.8 / 69.9 baseline; 3 x 32 Jacobian 104 / 107 / 125 against
//! 115 / 126 / 135 ns; `pose_given_target` 1.13 / 1.13 / 1.39 against 1.06 / 1.59 / 1.85 us;
//! `position_given_target` 0.57 / 0.59 / 0.78 against 0.62 / 0.78 / 1.16 us. A fifth fewer
//! instructions, but no clear gain in time on this host: the FK is bound by its dependency
//! chain, and the best compensation runs are no faster. The figures above stay those of the
//! baseline build.
//!
//! Then compensation's scratch matrices (the joint and task Jacobians of the Newton loop) were
//! filled with NaN stores instead of zeros (a `memset` call; every entry is written before it
//! is read), and its Gram matrix started from the first column's products instead of adding
//! them to zeros; the by-value `joint_jacobian` fills with NaN too. Same results (the count
//! mode's checksums are unchanged). Instructions per call, before -> after:
//!
//! | kernel | before | after |
//! |---|---|---|
//! | `compensate_pose` | 8 985 | 8 802 |
//! | `compensate_pose_given_target` | 8 099 | 7 916 |
//! | `compensate_position` | 5 423 | 5 410 |
//! | `compensate_position_given_target` | 4 808 | 4 795 |
//! | `joint_jacobian` (by value) | 1 178 | 1 149 |
//!
//! (1 178 is the count of the previous code in this session's build; 1 166 above was another
//! build of it.) Timed in the quietest window yet (the generated FK 51.5-52.2 ns), three rounds
//! alternating with the previous code, medians: `pose_given_target` 0.989-0.995 us after,
//! 1.001-1.004 us before, so the solve alone meets the 1 us target, by about 1 %; `pose`
//! (through `Compensator`, with the nominal FK of the target) 1.052-1.058 us after,
//! 1.063-1.066 us before: not met; `position` 0.595-0.599 us, `position_given_target`
//! 0.557-0.560 us after (0.597-0.601 and 0.563-0.567 before).
//!
//! Then builds with AVX2 and FMA got kernels of their own in calib's `lanes` module (built
//! with `RUSTFLAGS="-C target-cpu=x86-64-v3"`, or `native` on such a machine; the baseline
//! build's code and checksums are unchanged): `sin_cos` four lanes at a time with fused
//! multiply-adds, the 3-vector operations fused, and the identification Jacobians holding each
//! 3-vector in one 4-lane register (`lanes::Fast3`). Instructions per call, the same code built
//! both ways (Valgrind 3.19 runs this build, unlike the older native build above):
//!
//! | kernel | x86-64 baseline | x86-64-v3 |
//! |---|---|---|
//! | `fk` | 589 | 349 |
//! | `pose` | 858 | 482 |
//! | `jacobian_3x32` | 1 286 | 563 |
//! | `joint_jacobian` | 1 149 | 716 |
//! | `compensate_pose` | 8 802 | 6 439 |
//! | `compensate_pose_given_target` | 7 916 | 5 931 |
//! | `compensate_position` | 5 410 | 3 710 |
//! | `compensate_position_given_target` | 4 795 | 3 336 |
//! | `generic_fk` | 751 | 506 |
//! | `generic_jacobian_3x32` | 1 525 | 1 011 |
//!
//! Medians, the two builds alternately (`--warm-up-time 1 --measurement-time 3`), in the
//! quietest of this session's windows (the baseline FK 51.8-52.7 ns, as in the quiet runs
//! above): generated FK 33.8-34.4 ns in the x86-64-v3 build, which meets the 40 ns target;
//! 3 x 32 Jacobian 67.9-70.1 ns, against 106.6-107.6 ns for the baseline build: the 60 ns
//! target is not met. In busier windows (baseline FK 55-61 ns): FK 36-44 ns, Jacobian
//! 75-83 ns, generic FK 62-69 ns, generic Jacobian 115-129 ns, `k` 323-390 ns. On the final
//! code, three rounds (baseline FK 51.9-53.3 ns): FK 34.0-38.9 ns, Jacobian 68.2-72.2 ns;
//! compensation in the x86-64-v3 build against the baseline one: `pose` 1.00-1.04 us
//! (1.07-1.33), `pose_given_target` 0.92-0.99 us (1.01-1.03), `position` 0.525-0.529 us
//! (0.62-0.63), `position_given_target` 0.47-0.54 us (0.55-0.61).
//!
//! Two timing experiments on that code (wrong results, for timing only) showed where the
//! Jacobian's time goes in the x86-64-v3 build: without the six `sin_cos` (the angles taken as
//! their own sines and cosines) it took 49 ns instead of 68-70, so their latency at the start
//! of each call overlaps nothing; with the frame chain cut after every other link, 61 ns. Then
//! the chain went through `Frame::turn`: each new axis of a rotation is a product of the axis
//! that comes out of the previous step first and one multiply-add of the other, so that in the
//! AVX2 build a rotation adds one multiply-add (4 cycles) to the chain instead of a product and
//! a multiply-add (7). The baseline build computes the same two products and sum, in another
//! order of the sum, so its results are the same to the bit (the count mode's checksums are
//! unchanged). With it: the AVX2 `sin_cos` kernel sums its polynomials in the scalar kernel's
//! order, each step fused (one step less on its chain), and selects its quadrant by a blend
//! and a sign flip (worst difference from libm unchanged, 1.00 ulp); a chain without a base
//! starts from the identity as a constant; the constant thetas sit side by side; and the
//! identification Jacobian gives `alpha` the joint's point, the same column rounded otherwise
//! (`alpha` and `theta` then share `p - o` and its permutation), keeping its rotation axes and
//! points in arrays instead of reading them back from the matrix. Instructions per call, the
//! old and the new code, each built both ways:
//!
//! | kernel | baseline before | after | x86-64-v3 before | after |
//! |---|---|---|---|---|
//! | `fk` | 589 | 589 | 349 | 347 |
//! | `pose` | 858 | 854 | 482 | 471 |
//! | `jacobian_3x32` | 1 286 | 1 213 | 563 | 502 |
//! | `joint_jacobian` | 1 137 | 1 137 | 716 | 705 |
//! | `compensate_pose` | 8 802 | 8 769 | 6 439 | 6 392 |
//! | `compensate_pose_given_target` | 7 916 | 7 887 | 5 931 | 5 896 |
//! | `compensate_position` | 5 410 | 5 386 | 3 710 | 3 684 |
//! | `compensate_position_given_target` | 4 795 | 4 771 | 3 336 | 3 312 |
//! | `generic_fk` | 751 | 751 | 506 | 512 |
//! | `generic_jacobian_3x32` | 1 525 | 1 630 | 999 | 922 |
//!
//! The generic chain's Jacobian in the baseline build takes 7 % more: its structure is known
//! only at run time, and there the arrays cost more than the read-back did (in time it did
//! not stand out of the noise: 124-150 ns after, 122-240 ns before, in the rounds below).
//! Medians, old and new code alternately, eight rounds on a contended host (the old code's
//! x86-64-v3 FK 34.6-48.8 ns in them, against 33.8-34.4 ns quietly): x86-64-v3 generated FK
//! 32.7-44.7 ns, 3 x 32 Jacobian 61.5-95.8 ns (old 69.6-93.4), baseline generated Jacobian
//! 105-151 ns (old 109-160); in the x86-64-v3 build's best
//! rounds 61.5 and 61.8 ns against 73.7 and 69.6 ns; six more pairs of short runs of the
//! Jacobian alone: 62.3-76.4 ns against 68.8-79.3 ns. The 60 ns target is not met in any run
//! (a median of 0.9 of the old code's time in the same rounds; at the old code's quietest
//! 67.9 ns that would be about 61 ns). Tried and dropped: every link's frame turned by its segment as one
//! 3 x 3 product (fewer steps on the chain, but 674 instructions and 97 ns); `Rx Rz` of each
//! link as one step of three-term sums (616 instructions, no faster); the columns written by
//! overlapping 4-lane stores in ascending order (the compiler then built the matrix on the
//! stack and copied it out: 570 instructions, 80 ns); the `sin_cos` constants loaded as
//! 4-lane vectors instead of broadcast (529 instructions, no faster).
//!
//! That copy comes from the by-value result, which the compiler keeps in registers only while
//! every write is a whole entry. So the identification Jacobians got in-place forms,
//! `Kinematics::position_jacobian_into` and `pose_jacobian_into` (the caller's matrix, kept
//! from call to call: `generated_3x32_in_place` here, kernel `jacobian_3x32_in_place` in the
//! count mode). In the AVX2 build each column of the caller's matrix goes out as one 4-lane
//! store whose fourth lane the next column overwrites, all columns in ascending order after
//! the forward pass. The baseline build writes a matrix of its own entry by entry and copies
//! it (writing the caller's entry by entry spilled more registers). Same results to the bit
//! as the by-value forms (tested). Instructions per call, old code (by value only) and new:
//!
//! | kernel | baseline before | after | x86-64-v3 before | after |
//! |---|---|---|---|---|
//! | `jacobian_3x32` (by value) | 1 213 | 1 183 | 502 | 506 |
//! | `jacobian_3x32_in_place` | | 1 224 | | 466 |
//! | `generic_jacobian_3x32` (by value) | 1 630 | 1 624 | 922 | 917 |
//! | `generic_jacobian_3x32_in_place` | | 1 626 | | 709 |
//! | `fk` | 589 | 588 | 347 | 346 |
//! | `pose` | 854 | 858 | 471 | 470 |
//! | `joint_jacobian` | 1 137 | 1 124 | 705 | 704 |
//! | `compensate_pose_given_target` | 7 887 | 7 892 | 5 896 | 5 896 |
//!
//! Medians, old and new code alternately, four rounds of the two groups in the x86-64-v3 build
//! (load 1.0-1.5 from other tenants): generated FK 32.6-33.8 ns (old 32.5-33.3), `k` 301-322
//! ns (8.9-9.7 times the generated FK), generic FK 57.8-61.5 ns; 3 x 32 Jacobian in place
//! **54.9-59.7 ns**, which meets the 60 ns target in every round, by value 60.7-64.7 ns (old
//! 60.3-63.5), generic 88.5-112 ns (old 89.1-90.2). Baseline build, five rounds: by value
//! 100.4-103.7 ns (old 98.5-100.5), in place 106-110 ns: there the in-place form is slower,
//! by its copy.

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
