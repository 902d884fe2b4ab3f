//! Shared bench inputs: the ZU18 of the paper's Table 2 at seeded perturbed parameters.

use calib::rng::Rng;
use calib::{JointVector, Kinematics, MdhChain, MdhJoint, MdhModel, Pose6};

/// The nominal ZU18 of Table 2 with the paper's tool (z = 15 mm).
pub(crate) fn model() -> MdhModel<6> {
    let r = |a, d, alpha, beta, lo, hi| MdhJoint::revolute_deg(a, d, alpha, 0.0, beta, [lo, hi]);
    MdhModel::new(
        [
            r(0.0, 142.65, 0.0, None, -360.0, 360.0),
            r(0.0, -181.65, 90.0, None, -85.0, 265.0),
            r(510.0, 0.0, 0.0, Some(0.0), -175.0, 175.0),
            r(400.0, 27.65, 0.0, Some(0.0), -85.0, 265.0),
            r(0.0, 115.0, 90.0, None, -360.0, 360.0),
            r(0.0, 103.5, -90.0, None, -360.0, 360.0),
        ],
        Pose6::translation(0.0, 0.0, 15.0),
    )
}

/// The nominal ZU18 with link masses (JAKA's URDF inertials, as the `robots` crate's
/// `JakaZu18Paper`) and compliance terms on joints 2 and 3 (nominal 0).
pub(crate) fn compliant_model() -> MdhModel<6> {
    let masses = [
        (3.78, [0.0, 3.9698, -3.3275]),
        (9.68, [206.86, 0.001, 1.61]),
        (3.1, [211.4, 0.0, 135.598]),
        (0.88, [0.0005, -3.3874, 3.2625]),
        (1.0, [0.0004, 1.3456, -3.1558]),
        (0.22, [0.0223, 0.116, -21.5574]),
    ];
    let mut m = model();
    for (j, (kg, com)) in m.joints.iter_mut().zip(masses) {
        j.mass = Some(calib::MassPoint::new(kg, com));
    }
    m.joints[1].compliance = Some(0.0);
    m.joints[2].compliance = Some(0.0);
    m
}

/// The ZU18 at seeded perturbed ("calibrated") parameters.
pub(crate) fn chain() -> MdhChain<6, 32> {
    let mut chain = MdhChain::<6, 32>::new(model()).expect("32 parameters");
    // Perturbed ("calibrated") parameters: +-0.5 mm, +-0.1 deg, seeded.
    let mut rng = Rng::seed_from_u64(2024);
    let mut x = chain.params();
    for (k, id) in chain.layout().iter().enumerate() {
        let size = if id.kind.is_angle() {
            0.1f64.to_radians()
        } else {
            0.5
        };
        x[k] += rng.uniform(-size, size);
    }
    chain.set_params(&x).expect("finite");
    chain
}

pub(crate) fn configurations(n: usize) -> Vec<JointVector<6>> {
    let mut rng = Rng::seed_from_u64(7);
    let limits = chain().joint_limits();
    (0..n)
        .map(|_| JointVector::<6>::from_fn(|i, _| rng.uniform(limits[i][0], limits[i][1])))
        .collect()
}
