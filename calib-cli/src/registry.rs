//! The predefined robots `--robot NAME` can name: the `robots` crate's registry
//! ([`robots::ROBOTS`]), turned into run-time models.
//!
//! Adding a robot to `robots::ROBOTS` makes it available to every command; its joint count
//! must have an instance in [`calib::with_joints!`] (1 to
//! [`calib::dims::MAX_DISPATCH_DOF`]), which every predefined robot does (checked by the
//! workspace test `robots::registry_models_are_the_robot_types`).

use robots::{AnyModel, RobotInfo};

use crate::model::RobotModel;

/// Every predefined robot, in the registry's order.
pub(crate) fn all() -> &'static [RobotInfo] {
    robots::ROBOTS
}

/// The run-time model of a predefined robot.
pub(crate) fn model_of(info: &RobotInfo) -> RobotModel {
    let mut model = match &info.model {
        AnyModel::Dof6(m) => RobotModel::from_fixed(Some(info.name), m),
        AnyModel::Dof7(m) => RobotModel::from_fixed(Some(info.name), m),
    };
    // An inline table without `joint_names` has `joint1`, `joint2`, ...: what `joint_label`
    // shows for an unnamed joint anyway, so only real names (a URDF's, or the vendor's names
    // that a table gives, as the JAKA ones do) are kept.
    model.joint_names = info
        .joint_names
        .iter()
        .enumerate()
        .map(|(i, n)| (*n != format!("joint{}", i + 1)).then(|| n.to_string()))
        .collect();
    model
}

/// The robot called `name`, or an error listing the known names.
pub(crate) fn find(name: &str) -> crate::error::Result<RobotModel> {
    robots::find(name).map(model_of).ok_or_else(|| {
        let names: Vec<&str> = all().iter().map(|r| r.name).collect();
        crate::error::CliError::new(format!(
            "--robot {name}: unknown robot; known: {} (see `calib robots`)",
            names.join(", ")
        ))
    })
}
