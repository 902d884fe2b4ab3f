//! The hot paths allocate nothing: a counting global allocator watches this thread.

use crate::common::*;
use calib::rng::Rng;
use calib::{Kinematics, MdhChain};
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

struct Counting;

thread_local! {
    static ALLOCATIONS: Cell<usize> = const { Cell::new(0) };
}

#[allow(unsafe_code)]
// SAFETY: forwards to the system allocator; only counts calls made on this thread.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCATIONS.with(|c| c.set(c.get() + 1));
        // SAFETY: same contract as the caller's.
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: same contract as the caller's.
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        ALLOCATIONS.with(|c| c.set(c.get() + 1));
        // SAFETY: same contract as the caller's.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

/// Allocations made on this thread while running `f`.
pub(crate) fn allocations_in<R>(f: impl FnOnce() -> R) -> (usize, R) {
    let before = ALLOCATIONS.with(Cell::get);
    let r = f();
    (ALLOCATIONS.with(Cell::get) - before, r)
}

#[test]
fn counter_sees_allocations() {
    let (n, v) = allocations_in(|| vec![1u8; 64]);
    assert!(n >= 1 && v.len() == 64);
}

#[test]
fn kinematics_and_jacobians_allocate_nothing() {
    let mut chain = MdhChain::<6, 38>::new(zu18().with_base(some_base())).unwrap();
    let x = perturbed(&chain, 5, 1.0);
    let mut rng = Rng::seed_from_u64(5);
    let limits = chain.joint_limits();
    let qs: Vec<_> = (0..100).map(|_| random_q(&mut rng, &limits)).collect();
    let (n, acc) = allocations_in(|| {
        chain.set_params(&x).unwrap();
        let mut acc = 0.0;
        let mut j3 = calib::PositionJacobian::<38>::zeros();
        let mut j6 = calib::PoseJacobian::<38>::zeros();
        for q in &qs {
            acc += chain.position_jacobian_into(q, &mut j3).x + j3[(1, 4)];
            acc += chain.pose_jacobian_into(q, &mut j6).translation.x + j6[(5, 4)];
            acc += chain.position(q).x;
            acc += chain.pose(q).translation.x;
            acc += chain.pose_quat(q).translation.x;
            acc += chain.frames(q).1.translation.x;
            acc += chain.position_jacobian(q).1[(0, 3)];
            acc += chain.pose_jacobian(q).1[(4, 3)];
        }
        acc
    });
    assert!(acc.is_finite());
    assert_eq!(n, 0, "hot paths allocated {n} times");
}

/// Allocations of every compensation path from `nominal` to `calibrated` at 100 seeded
/// configurations.
fn compensation_allocations<const P: usize>(
    nominal: &MdhChain<6, P>,
    calibrated: &MdhChain<6, P>,
) -> usize {
    use calib::{compensate, CompensateOptions, Compensator, FirstOrder, Target, TargetKind};
    let x = calibrated.params();
    let mut rng = Rng::seed_from_u64(6);
    let limits = nominal.joint_limits();
    let qs: Vec<_> = (0..100).map(|_| random_q(&mut rng, &limits)).collect();
    let opts = CompensateOptions::default();
    let (n, acc) = allocations_in(|| {
        let mut acc = 0.0;
        for kind in [TargetKind::Position, TargetKind::Pose] {
            let comp = Compensator::new(nominal, calibrated, kind, opts).unwrap();
            let fo = FirstOrder::new(nominal, &x, kind, opts).unwrap();
            for q in &qs {
                // Limit errors near the joint limits are fine here: no allocation either way.
                if let Ok(c) = comp.compensate(q) {
                    acc += c.q[0] + c.residual_mm;
                }
                if let Ok(c) = fo.compensate(q) {
                    acc += c.q[0];
                }
                let t = Target::reached_by(nominal, q, kind);
                if let Ok(c) = compensate(calibrated, &t, q, &opts) {
                    acc += c.q[1];
                }
                acc += calibrated.joint_jacobian(q).1[(0, 0)];
            }
        }
        acc
    });
    assert!(acc.is_finite());
    n
}

#[test]
fn compensation_allocates_nothing() {
    let nominal = MdhChain::<6, 32>::new(zu18()).unwrap();
    let mut calibrated = nominal;
    calibrated.set_params(&perturbed(&nominal, 6, 1.0)).unwrap();
    let n = compensation_allocations(&nominal, &calibrated);
    assert_eq!(n, 0, "compensation allocated {n} times");
    // With joint compliance (the gravity torques) on the run-time instance.
    let mut model = crate::compliance::zu18_with_masses();
    model.joints[1].compliance = Some(0.0);
    model.joints[2].compliance = Some(0.0);
    let nominal = MdhChain::<6, { calib::dims::capacity(6) }>::new(model).unwrap();
    let mut x = perturbed(&nominal, 6, 1.0);
    (x[32], x[33]) = (2e-5, 3e-5);
    let mut calibrated = nominal;
    calibrated.set_params(&x).unwrap();
    let n = compensation_allocations(&nominal, &calibrated);
    assert_eq!(n, 0, "compensation with compliance allocated {n} times");
}

#[test]
fn planning_allocates_nothing() {
    use calib::plan::{indices, predict, select, Candidate, Design, PlanOptions};
    use calib::redundancy::{analyze_at, RedundancyOptions};
    let chain = MdhChain::<6, 32>::new(zu18()).unwrap();
    let mut rng = Rng::seed_from_u64(8);
    let limits = chain.joint_limits();
    let candidates: Vec<_> = (0..200).map(|_| random_q(&mut rng, &limits)).collect();
    let r = analyze_at::<6, 32>(&zu18(), &candidates, &RedundancyOptions::default()).unwrap();
    let design = Design::new(&r);
    let mut work = vec![Candidate::<32>::EMPTY; candidates.len()];
    let mut chosen = [0; 20];
    let mut curve = [0.0; 40];
    let (n, acc) = allocations_in(|| {
        let s = select(
            &chain,
            &design,
            &candidates,
            &mut work,
            &mut chosen,
            &mut curve,
            &PlanOptions::default(),
        )
        .unwrap();
        let i = indices(&chain, &design, &candidates[..20]).unwrap();
        let p = predict(&chain, &design, &candidates[..30], &candidates, 0.02).unwrap();
        s.log_det + i.o1 + p.model_rms_mm + curve[39]
    });
    assert!(acc.is_finite());
    assert_eq!(n, 0, "planning allocated {n} times");
}
