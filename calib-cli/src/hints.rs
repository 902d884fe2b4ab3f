//! Hints on unit mistakes: joint values in degrees read as radians, positions in metres read
//! as millimetres (or the reverse). Each hint is a sentence naming the option that fixes it.

use calib::JointKind;

use crate::model::RobotModel;

/// A revolute value read as radians counts as a likely degree when it is outside the limits
/// but its value in degrees (`v * pi / 180`) is inside them.
fn deg_would_fit(v: f64, limits: [f64; 2]) -> bool {
    let r = v.to_radians();
    (v < limits[0] || v > limits[1]) && r >= limits[0] && r <= limits[1]
}

/// "did you mean `OPTION`?" when the revolute joint values (`q`, in rad as read) break their
/// limits the way degrees read as radians do: every value outside the limits would be inside
/// them in degrees, and at least one is outside. `option` is the flag that reads degrees
/// (`--joint-unit deg`, or `--deg` for `fk`).
pub(crate) fn joint_unit(model: &RobotModel, q: &[Vec<f64>], option: &str) -> Option<String> {
    let mut outside = 0usize;
    for row in q {
        for (v, j) in row.iter().zip(&model.joints) {
            if j.kind != JointKind::Revolute || (*v >= j.limits[0] && *v <= j.limits[1]) {
                continue;
            }
            if !deg_would_fit(*v, j.limits) {
                return None;
            }
            outside += 1;
        }
    }
    (outside > 0).then(|| {
        format!("the values fit the limits in degrees: did you mean `{option}`? (they were read as radians)")
    })
}

/// The robot's size (mm): the sum of its link lengths and tool offsets.
fn reach(model: &RobotModel) -> f64 {
    let links: f64 = model.joints.iter().map(|j| j.a.abs() + j.d.abs()).sum();
    links + model.tool.xyz.iter().map(|v| v.abs()).sum::<f64>()
}

/// RMS distance of the points from their centroid (mm).
fn spread(p: &[[f64; 3]]) -> f64 {
    if p.is_empty() {
        return 0.0;
    }
    let n = p.len() as f64;
    let c: [f64; 3] = core::array::from_fn(|k| p.iter().map(|x| x[k]).sum::<f64>() / n);
    let ss: f64 = p
        .iter()
        .map(|x| (0..3).map(|k| (x[k] - c[k]).powi(2)).sum::<f64>())
        .sum();
    (ss / n).sqrt()
}

/// "did you mean `--length-unit m`?" when the measured positions (in mm as read) spread over
/// a thousandth of what the robot's size makes plausible, and "`--length-unit mm`" when they
/// spread a thousand times too far. A measurement campaign spreads its points over a good part
/// of the reach: between 1/30 and 3 times it (the UR10 and ZU18 sets: about 1/4).
pub(crate) fn length_unit(model: &RobotModel, p: &[[f64; 3]]) -> Option<String> {
    let (s, r) = (spread(p), reach(model));
    if p.len() < 2 || s.is_nan() || s <= 0.0 || r.is_nan() || r <= 0.0 {
        return None;
    }
    let plausible = |s: f64| s >= r / 30.0 && s <= 3.0 * r;
    if !plausible(s) && plausible(s * 1000.0) {
        return Some(format!(
            "the measured positions spread over {s:.3} mm for a robot of {r:.0} mm: did you mean `--length-unit m`?"
        ));
    }
    if !plausible(s) && plausible(s / 1000.0) {
        return Some(format!(
            "the measured positions spread over {s:.0} mm for a robot of {r:.0} mm: did you mean `--length-unit mm`?"
        ));
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;
    use calib::{MdhJoint, MdhModel, Pose6};

    fn arm() -> RobotModel {
        let r = |a, d, lo, hi| MdhJoint::revolute_deg(a, d, 0.0, 0.0, None, [lo, hi]);
        let m = MdhModel::new(
            [r(0.0, 150.0, -360.0, 360.0), r(500.0, 0.0, -85.0, 265.0)],
            Pose6::translation(0.0, 0.0, 15.0),
        );
        RobotModel::from_fixed(None, &m)
    }

    #[test]
    fn degrees_read_as_radians_get_the_hint_and_radians_do_not() {
        let m = arm();
        let deg = vec![vec![120.0, -40.0], vec![-300.0, 250.0]];
        assert!(joint_unit(&m, &deg, "--joint-unit deg")
            .unwrap()
            .contains("`--joint-unit deg`"));
        let rad = vec![vec![2.0, -1.0], vec![-5.0, 4.0]];
        assert_eq!(joint_unit(&m, &rad, "--deg"), None);
        // A value outside the limits in degrees too: no hint, the data are wrong otherwise.
        let bad = vec![vec![120.0, -400.0]];
        assert_eq!(joint_unit(&m, &bad, "--deg"), None);
    }

    #[test]
    fn metres_read_as_mm_get_the_hint() {
        let m = arm(); // 665 mm
        let mm = [
            [300.0, 0.0, 100.0],
            [-200.0, 150.0, 400.0],
            [0.0, -250.0, 50.0],
        ];
        assert_eq!(length_unit(&m, &mm), None);
        let metres = mm.map(|p| p.map(|v| v / 1000.0));
        assert!(length_unit(&m, &metres)
            .unwrap()
            .contains("`--length-unit m`"));
        let micro = mm.map(|p| p.map(|v| v * 1000.0));
        assert!(length_unit(&m, &micro)
            .unwrap()
            .contains("`--length-unit mm`"));
    }
}
