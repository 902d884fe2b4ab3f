//! Simulated calibration experiments: preset parameter errors, random configurations inside the
//! joint limits, and measured positions with optional Gaussian noise. Everything is seeded.

// `!(x > 0.0)` rejects NaN as well, on purpose; index loops mirror the matrix formulas.
#![allow(clippy::neg_cmp_op_on_partial_ord, clippy::needless_range_loop)]

use nalgebra::Vector3;

use crate::measure::Sample;
use crate::rng::Rng;
use crate::{Error, JointVector, Kinematics, ParamVector};

/// Half-widths of the uniform preset errors.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ErrorSizes {
    /// Lengths (mm): errors uniform in `[-length, length]`. Default 0.5 mm.
    pub length: f64,
    /// Angles (rad): errors uniform in `[-angle, angle]`. Default 0.1 deg.
    pub angle: f64,
    /// Compliance terms (rad per N m): uniform in `[0, compliance]` on top of the nominal value,
    /// as a real joint gives way to its load. Default 2e-5 rad/Nm (a collaborative arm's
    /// order of magnitude).
    pub compliance: f64,
}

impl Default for ErrorSizes {
    /// The paper's experiment: +-0.5 mm on lengths, +-0.1 deg on angles.
    fn default() -> Self {
        ErrorSizes {
            length: 0.5,
            angle: 0.1f64.to_radians(),
            compliance: 2e-5,
        }
    }
}

impl ErrorSizes {
    /// The sizes multiplied by `factor`.
    pub fn scaled(self, factor: f64) -> Self {
        ErrorSizes {
            length: self.length * factor,
            angle: self.angle * factor,
            compliance: self.compliance * factor,
        }
    }
}

/// The "true" parameter vector of a simulated robot: `robot`'s parameters plus an error on
/// **every** one of the robot's own entries (unused entries stay zero), uniform within `sizes`
/// (lengths and angles by [`ParamKind::is_angle`]; compliance terms positive, drawn last in
/// layout order, so the other entries are those of the same robot without them),
/// seeded by `seed`.
///
/// [`ParamKind::is_angle`]: crate::ParamKind::is_angle
pub fn preset_errors<K: Kinematics<N, P>, const N: usize, const P: usize>(
    robot: &K,
    sizes: &ErrorSizes,
    seed: u64,
) -> ParamVector<P> {
    let mut rng = Rng::seed_from_u64(seed);
    let mut x = robot.params();
    for (k, id) in robot.layout().iter().enumerate().take(robot.param_count()) {
        if id.kind.is_compliance() {
            x[k] += rng.uniform(0.0, sizes.compliance);
            continue;
        }
        let h = if id.kind.is_angle() {
            sizes.angle
        } else {
            sizes.length
        };
        x[k] += rng.uniform(-h, h);
    }
    x
}

/// A configuration uniform inside the joint limits.
pub fn random_configuration<const N: usize>(
    rng: &mut Rng,
    limits: &[[f64; 2]; N],
) -> JointVector<N> {
    JointVector::<N>::from_fn(|i, _| rng.uniform(limits[i][0], limits[i][1]))
}

/// A simulated robot that answers measurements: random configurations within its joint limits
/// and its tool position, with Gaussian noise of standard deviation `sigma` (mm) on each axis.
///
/// Configurations and noise come from two generators derived from one seed, so the same seed
/// gives the same configurations with or without noise.
#[derive(Clone, Debug)]
pub struct Simulator<K, const N: usize, const P: usize> {
    truth: K,
    configs: Rng,
    noise: Rng,
    sigma: f64,
}

impl<K: Kinematics<N, P>, const N: usize, const P: usize> Simulator<K, N, P> {
    /// The robot `robot` moved to the true parameters `truth`, sampling with `seed`, noise
    /// `sigma` mm per axis (0 for exact measurements).
    ///
    /// Fails with [`Error::InvalidOption`] for a negative or non-finite `sigma`, and with
    /// [`Error::NonFiniteParam`] for a non-finite entry of `truth`.
    pub fn new(mut robot: K, truth: &ParamVector<P>, seed: u64, sigma: f64) -> Result<Self, Error> {
        if !(sigma >= 0.0 && sigma.is_finite()) {
            return Err(Error::InvalidOption {
                option: "noise sigma (>= 0 mm)",
                value: sigma,
            });
        }
        robot.set_params(truth)?;
        Ok(Simulator {
            truth: robot,
            configs: Rng::seed_from_u64(seed),
            noise: Rng::seed_from_u64(seed ^ 0x6e6f_6973_6500_0000),
            sigma,
        })
    }

    /// The simulated (true) robot.
    pub fn truth(&self) -> &K {
        &self.truth
    }

    /// A measurement at configuration `q`.
    pub fn measure(&mut self, q: &JointVector<N>) -> Sample<N> {
        let mut p = self.truth.position(q);
        if self.sigma > 0.0 {
            let s = self.sigma;
            p += Vector3::new(
                s * self.noise.normal(),
                s * self.noise.normal(),
                s * self.noise.normal(),
            );
        }
        Sample::new(*q, p)
    }

    /// A measurement of the point `target` of the tool frame (mm) at configuration `q`, with
    /// the position noise. Several targets of one pose: call it once per target with the same
    /// `q` (see [`crate::measure`]).
    pub fn measure_target(&mut self, q: &JointVector<N>, target: &Vector3<f64>) -> Sample<N> {
        let pose = self.truth.pose(q);
        let p = pose.translation.vector + pose.rotation * target;
        let noise = self.position_noise();
        Sample::new(*q, p + noise).with_target(*target)
    }

    /// A full-pose measurement at `q`: the position of `target` (with the position noise) and
    /// the tool frame's orientation, turned by a random small rotation whose rotation vector
    /// has `sigma_rad` per axis, weighted by `mm_per_rad` ([`crate::Orientation`]).
    pub fn measure_pose(
        &mut self,
        q: &JointVector<N>,
        target: &Vector3<f64>,
        sigma_rad: f64,
        mm_per_rad: f64,
    ) -> Sample<N> {
        let mut s = self.measure_target(q, target);
        let mut rotation = self.truth.pose(q).rotation;
        if sigma_rad > 0.0 {
            let v = Vector3::new(
                sigma_rad * self.noise.normal(),
                sigma_rad * self.noise.normal(),
                sigma_rad * self.noise.normal(),
            );
            rotation = nalgebra::Rotation3::new(v) * rotation;
        }
        s.orientation = Some(crate::Orientation {
            rotation,
            mm_per_rad,
        });
        s
    }

    fn position_noise(&mut self) -> Vector3<f64> {
        let s = self.sigma;
        if s > 0.0 {
            Vector3::new(
                s * self.noise.normal(),
                s * self.noise.normal(),
                s * self.noise.normal(),
            )
        } else {
            Vector3::zeros()
        }
    }

    /// A random configuration inside the joint limits, from the simulator's configuration
    /// stream (the one [`sample`](Self::sample) uses).
    pub fn configuration(&mut self) -> JointVector<N> {
        random_configuration(&mut self.configs, &self.truth.joint_limits())
    }

    /// A measurement at a new random configuration inside the joint limits.
    pub fn sample(&mut self) -> Sample<N> {
        let q = random_configuration(&mut self.configs, &self.truth.joint_limits());
        self.measure(&q)
    }

    /// Fills `out` with new random measurements.
    pub fn fill(&mut self, out: &mut [Sample<N>]) {
        for s in out {
            *s = self.sample();
        }
    }
}
