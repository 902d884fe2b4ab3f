//! `urdf: "file.urdf";` input: the file is read at expansion time, relative to the crate's
//! manifest directory, and converted by calib's URDF import.

use calib::{BetaPlacement, Pose6};
use syn::LitStr;

use crate::check::{Errors, Robot};

/// Loads and converts the URDF named by `path`.
pub(crate) fn load(
    path: &LitStr,
    _manifest_dir: Option<&str>,
    _base_link: Option<&str>,
    _tip_link: Option<&str>,
    _placement: BetaPlacement,
    _tool: Option<Pose6>,
    errors: &mut Errors,
) -> Option<Robot> {
    errors.push(
        path.span(),
        "URDF input is not available in this version of calib-macros",
    );
    None
}
