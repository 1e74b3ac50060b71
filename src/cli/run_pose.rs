//! `faplay pose`: the posed head as OBJ.

use super::error::CliError;
use crate::fat::{FapValues, pose_once};
use crate::head::write_obj;
use crate::rig::Rig;
use std::path::Path;

pub fn run_pose(rig: &Rig, values: &FapValues, output: &Path) -> Result<(), CliError> {
    let posed = pose_once(&rig.head, &rig.fat, values);
    crate::io_atomic::write_atomic_with(output, |w| write_obj(w, &rig.head, &posed)).map_err(
        |source| CliError::Write {
            file: output.display().to_string(),
            source,
        },
    )
}
