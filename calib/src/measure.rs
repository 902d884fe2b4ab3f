//! The measurement model of a [`Sample`]: what it measures, its error under a robot, and its
//! rows of the identification Jacobian. One implementation, used by the identification loop,
//! the guard rails, the robust scale, the outlier list and the evaluation.
//!
//! A sample measures one of:
//! - **the tool point** (`target` zero, no orientation): three rows, today's position model;
//! - **a target point** (`target` non-zero): the point `target` of the tool frame, for example
//!   one of several reflectors on a tool plate, three rows. The targets of one pose are
//!   consecutive samples with the same joint values and different targets ([`pose_count`]);
//!   each is its own sample, so each has its own weight and its own outlier test;
//! - **a full pose** ([`Sample::orientation`]): the point's position and the orientation of
//!   the tool frame, six rows. The rotation error is the rotation vector of
//!   `R_measured R_predicted^T` (rad, in the measurement frame), multiplied by
//!   [`Orientation::mm_per_rad`] so that all six rows are in millimetres.
//!
//! With `target` at the tool point the tool frame's rotation does not move the measured point:
//! the tool rotations are then not identifiable. Targets off the flange axis, or orientations,
//! make them so.
//!
//! The rows of a target point come from the pose Jacobian: a small motion of the tool frame,
//! translation `dp` of its origin and rotation `dphi` (measurement frame), moves the point
//! `p + r` (`r = R target`) by `dp + dphi x r`.

use nalgebra::{Rotation3, Vector3};

use crate::chain::{JointVector, Kinematics, PoseJacobian};
use crate::error::Error;
pub use crate::error::SampleField;
use crate::rotation::rotation_error;

/// One measurement: joint values, the measured position of a point of the tool (and, for a
/// full-pose measurement, the tool frame's orientation), and a weight. What it measures, and
/// how several targets of one pose are given, is described in [`crate::measure`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sample<const N: usize> {
    /// Joint values (rad, or mm for prismatic joints).
    pub q: JointVector<N>,
    /// Measured position (mm, measurement frame) of the point [`target`](Self::target).
    pub position: Vector3<f64>,
    /// Weight of the sample's rows (finite, > 0; 1 for equally trusted poses; the inverse
    /// of the measurement variance for a proper weighted fit).
    pub weight: f64,
    /// The measured point in the tool frame (mm): zero (the default) for the tool point itself,
    /// else for example one reflector of several on a tool plate ([`crate::measure`]).
    pub target: Vector3<f64>,
    /// The measured orientation of the tool frame, for a full-pose measurement (`None`, the
    /// default, for a position).
    pub orientation: Option<Orientation>,
}

impl<const N: usize> Sample<N> {
    /// A sample of the tool point's position, with weight 1.
    pub fn new(q: JointVector<N>, position: Vector3<f64>) -> Self {
        Sample {
            q,
            position,
            weight: 1.0,
            target: Vector3::zeros(),
            orientation: None,
        }
    }

    /// The same sample with another weight.
    pub fn with_weight(mut self, weight: f64) -> Self {
        self.weight = weight;
        self
    }

    /// The same sample measuring the point `target` of the tool frame (mm).
    pub fn with_target(mut self, target: Vector3<f64>) -> Self {
        self.target = target;
        self
    }

    /// The same sample with a measured orientation of the tool frame (see
    /// [`Orientation::mm_per_rad`] for the weight).
    pub fn with_orientation(mut self, rotation: Rotation3<f64>, mm_per_rad: f64) -> Self {
        self.orientation = Some(Orientation {
            rotation,
            mm_per_rad,
        });
        self
    }

    pub(crate) fn is_valid(&self) -> bool {
        self.invalid_field().is_none()
    }

    /// The first field that makes this sample invalid, and its value (`None` when valid).
    pub fn invalid_field(&self) -> Option<(SampleField, f64)> {
        if let Some((j, &v)) = self.q.iter().enumerate().find(|(_, v)| !v.is_finite()) {
            return Some((SampleField::Joint(j + 1), v));
        }
        if let Some((a, &v)) = self
            .position
            .iter()
            .enumerate()
            .find(|(_, v)| !v.is_finite())
        {
            return Some((SampleField::Position(a), v));
        }
        if let Some((a, &v)) = self.target.iter().enumerate().find(|(_, v)| !v.is_finite()) {
            return Some((SampleField::Target(a), v));
        }
        if let Some(o) = &self.orientation {
            if let Some(&v) = o.rotation.matrix().iter().find(|v| !v.is_finite()) {
                return Some((SampleField::Orientation, v));
            }
            if !(o.mm_per_rad.is_finite() && o.mm_per_rad > 0.0) {
                return Some((SampleField::RotationWeight, o.mm_per_rad));
            }
        }
        (!(self.weight.is_finite() && self.weight > 0.0))
            .then_some((SampleField::Weight, self.weight))
    }

    /// [`Error::InvalidSample`] for this invalid sample at `index` of the caller's slice,
    /// naming its first invalid field.
    pub(crate) fn invalid(&self, index: usize) -> Error {
        let (field, value) = self
            .invalid_field()
            .unwrap_or((SampleField::Weight, self.weight));
        Error::InvalidSample {
            index,
            field,
            value,
        }
    }
}

/// A measured orientation of the tool frame and its weight against positions.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Orientation {
    /// Rotation of the tool frame in the measurement frame.
    pub rotation: Rotation3<f64>,
    /// Millimetres per radian (finite, > 0): a rotation error of `a` rad counts as a position
    /// error of `mm_per_rad * a` mm. The ratio of the position noise to the orientation noise
    /// (`sigma_mm / sigma_rad`) weighs both kinds of rows by their noise; the reach of the
    /// robot makes an orientation error count like the position error it causes at that
    /// distance.
    pub mm_per_rad: f64,
}

/// The error `measured - predicted` of one sample under a robot.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SampleError {
    /// Position error of the measured point (mm, measurement frame).
    pub position: Vector3<f64>,
    /// Orientation error (rad, rotation vector of `R_measured R_predicted^T` in the measurement
    /// frame); `None` for a position sample.
    pub rotation: Option<Vector3<f64>>,
    /// The sample's [`Orientation::mm_per_rad`] (0 for a position sample).
    pub mm_per_rad: f64,
}

impl SampleError {
    /// `|position|^2 + (mm_per_rad |rotation|)^2` (mm^2): the squared norm of the sample's rows.
    pub fn norm_squared(&self) -> f64 {
        let p = self.position.norm_squared();
        match self.rotation {
            None => p,
            Some(r) => p + self.mm_per_rad * self.mm_per_rad * r.norm_squared(),
        }
    }

    /// The rotation error's angle (rad); `None` for a position sample.
    pub fn angle(&self) -> Option<f64> {
        self.rotation.map(|r| crate::float::norm(&r))
    }
}

impl<const N: usize> Sample<N> {
    /// Whether the sample measures the tool point's position only (three rows, no pose
    /// Jacobian needed).
    pub fn is_tool_point(&self) -> bool {
        self.orientation.is_none() && self.target == Vector3::zeros()
    }

    /// Rows of this sample in the identification: 3, or 6 with an orientation.
    pub fn rows(&self) -> usize {
        if self.orientation.is_some() {
            6
        } else {
            3
        }
    }

    /// The error of this sample under `robot` (one forward kinematics).
    pub fn error<K, const P: usize>(&self, robot: &K) -> SampleError
    where
        K: Kinematics<N, P> + ?Sized,
    {
        if self.is_tool_point() {
            return SampleError {
                position: self.position - robot.position(&self.q),
                rotation: None,
                mm_per_rad: 0.0,
            };
        }
        let pose = robot.pose(&self.q);
        let point = pose.translation.vector + pose.rotation * self.target;
        SampleError {
            position: self.position - point,
            rotation: self
                .orientation
                .map(|o| rotation_error(o.rotation.matrix(), pose.rotation.matrix())),
            mm_per_rad: self.orientation.map_or(0.0, |o| o.mm_per_rad),
        }
    }
}

/// The rows of `s` under `robot`: its Jacobian rows written into the first `n` rows of `jac`
/// (the position rows first, then the orientation rows times `mm_per_rad`), and its residual
/// rows `measured - predicted` in the same order (mm); `n` is 3 or 6.
#[inline]
pub(crate) fn rows<K, const N: usize, const P: usize>(
    robot: &K,
    s: &Sample<N>,
    jac: &mut PoseJacobian<P>,
) -> ([f64; 6], usize)
where
    K: Kinematics<N, P> + ?Sized,
{
    if s.is_tool_point() {
        let (p, j) = robot.position_jacobian(&s.q);
        jac.fixed_rows_mut::<3>(0).copy_from(&j);
        let e = s.position - p;
        return ([e.x, e.y, e.z, 0.0, 0.0, 0.0], 3);
    }
    let pose = robot.pose_jacobian_into(&s.q, jac);
    let r = pose.rotation * s.target;
    if s.target != Vector3::zeros() {
        for c in 0..P {
            let w = Vector3::new(jac[(3, c)], jac[(4, c)], jac[(5, c)]).cross(&r);
            jac[(0, c)] += w.x;
            jac[(1, c)] += w.y;
            jac[(2, c)] += w.z;
        }
    }
    let e = s.position - (pose.translation.vector + r);
    match s.orientation {
        None => ([e.x, e.y, e.z, 0.0, 0.0, 0.0], 3),
        Some(o) => {
            let k = o.mm_per_rad;
            let er = rotation_error(o.rotation.matrix(), pose.rotation.matrix()) * k;
            for c in 0..P {
                for row in 3..6 {
                    jac[(row, c)] *= k;
                }
            }
            ([e.x, e.y, e.z, er.x, er.y, er.z], 6)
        }
    }
}

/// The identification Jacobian rows of `s` under `robot` (`d predicted / d params`): rows 0-2
/// for the measured point's position (mm per unit), rows 3-5 for the orientation times
/// `mm_per_rad` (zero for a position sample). The error decreases by these rows times a
/// parameter change, to first order.
pub fn jacobian<K, const N: usize, const P: usize>(robot: &K, s: &Sample<N>) -> PoseJacobian<P>
where
    K: Kinematics<N, P> + ?Sized,
{
    let mut jac = PoseJacobian::<P>::zeros();
    let (_, n) = rows(robot, s, &mut jac);
    jac.rows_mut(n, 6 - n).fill(0.0);
    jac
}

/// Numbers the poses of a slice of samples in order: a sample starts a new pose unless it has
/// the joint values of the one before it and another target than the first target of the
/// current pose. So the targets of one pose are consecutive samples with the same joint
/// values, and a pose measured again (the same target again) is another pose.
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct PoseIndex {
    first: usize,
    pose: usize,
}

impl PoseIndex {
    /// The pose of `samples[i]`; call it for `i = 0, 1, 2, ...` in order.
    pub(crate) fn of<const N: usize>(&mut self, samples: &[Sample<N>], i: usize) -> usize {
        if i > 0 {
            let (prev, s) = (&samples[i - 1], &samples[i]);
            if !(s.q == prev.q && s.target != samples[self.first].target) {
                self.first = i;
                self.pose += 1;
            }
        }
        self.pose
    }
}

/// The number of poses in `samples` (see [`crate::measure`]: the targets of one pose are
/// consecutive samples with the same joint values and different targets). Cross-validation
/// folds by pose, never splitting one.
pub fn pose_count<const N: usize>(samples: &[Sample<N>]) -> usize {
    let mut index = PoseIndex::default();
    (0..samples.len())
        .map(|i| index.of(samples, i))
        .last()
        .map_or(0, |p| p + 1)
}

/// The number of rows of `samples` in the identification (3 per position, 6 per full pose).
pub fn row_count<const N: usize>(samples: &[Sample<N>]) -> usize {
    samples.iter().map(Sample::rows).sum()
}

/// What kinds of rows a set of samples holds, for the structural analysis of the guard rails:
/// up to four targets that span the affine hull of all the samples' targets (the rows of any
/// other target are combinations of theirs), and whether any sample has an orientation.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Shape {
    pub(crate) targets: [Vector3<f64>; 4],
    pub(crate) count: usize,
    pub(crate) orientation: bool,
}

impl Shape {
    /// The shape of a tool point position measurement.
    pub(crate) const TOOL_POINT: Shape = Shape {
        targets: [Vector3::new(0.0, 0.0, 0.0); 4],
        count: 1,
        orientation: false,
    };

    pub(crate) fn of<const N: usize>(samples: &[Sample<N>]) -> Shape {
        let mut shape = Shape {
            count: 0,
            ..Shape::TOOL_POINT
        };
        for s in samples {
            shape.orientation |= s.orientation.is_some();
            if shape.count < 4 && shape.extends(&s.target) {
                shape.targets[shape.count] = s.target;
                shape.count += 1;
            }
        }
        shape.count = shape.count.max(1);
        shape
    }

    /// Whether `t` is outside the affine hull of the targets so far (relative tolerance 1e-9
    /// of the plate's size).
    fn extends(&self, t: &Vector3<f64>) -> bool {
        let t0 = self.targets[0];
        let size = (t - t0).norm().max(1.0);
        let tol = 1e-9 * size;
        match self.count {
            0 => true,
            1 => (t - t0).norm() > tol,
            2 => {
                let u = (self.targets[1] - t0).normalize();
                (t - t0).cross(&u).norm() > tol
            }
            3 => {
                let n = (self.targets[1] - t0)
                    .cross(&(self.targets[2] - t0))
                    .normalize();
                libm::fabs((t - t0).dot(&n)) > tol
            }
            _ => false,
        }
    }

    /// The structural rows of this shape at `q`: one sample per target (with an orientation
    /// of weight 1 mm per rad on the first when the data have orientations), written through
    /// `push` row by row.
    pub(crate) fn for_each_row<K, const N: usize, const P: usize>(
        &self,
        robot: &K,
        q: &nalgebra::SVector<f64, N>,
        mut push: impl FnMut(&[f64; P]),
    ) where
        K: Kinematics<N, P> + ?Sized,
    {
        let mut jac = PoseJacobian::<P>::zeros();
        for (k, t) in self.targets[..self.count].iter().enumerate() {
            let mut s = Sample::new(*q, Vector3::zeros());
            s.target = *t;
            if self.orientation && k == 0 {
                s.orientation = Some(Orientation {
                    rotation: Rotation3::identity(),
                    mm_per_rad: 1.0,
                });
            }
            let (_, n) = rows(robot, &s, &mut jac);
            for row in 0..n {
                push(&core::array::from_fn(|c| jac[(row, c)]));
            }
        }
    }
}
