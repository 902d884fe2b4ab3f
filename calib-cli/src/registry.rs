//! The predefined robots `--robot NAME` can name: one table, extended by adding rows.

use crate::model::RobotModel;

/// One predefined robot.
pub(crate) struct RobotEntry {
    /// Name given to `--robot`.
    pub(crate) name: &'static str,
    /// One line: what it is and where its numbers come from.
    pub(crate) description: &'static str,
    /// Builds the nominal model.
    pub(crate) build: fn() -> RobotModel,
}

/// Every predefined robot. To add one, add a row (the model itself lives in the `robots` crate).
pub(crate) const ROBOTS: &[RobotEntry] = &[RobotEntry {
    name: "jaka-zu18-paper",
    description:
        "JAKA ZU18, Table 2 of the adaptive-ridge paper, tool z = 15 mm, paper beta placement",
    build: || RobotModel::from_fixed(Some("jaka-zu18-paper"), &robots::jaka_zu18_paper()),
}];

/// The robot called `name`, or an error listing the known names.
pub(crate) fn find(name: &str) -> crate::error::Result<RobotModel> {
    ROBOTS
        .iter()
        .find(|r| r.name == name)
        .map(|r| (r.build)())
        .ok_or_else(|| {
            let names: Vec<&str> = ROBOTS.iter().map(|r| r.name).collect();
            crate::error::CliError::new(format!(
                "--robot {name}: unknown robot; known: {} (see `calib robots`)",
                names.join(", ")
            ))
        })
}
