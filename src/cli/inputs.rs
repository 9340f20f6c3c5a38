//! Scene input shared by every command that takes `--scene`: the loader of
//! [`crate::perception::load`] with the Panda's sensor options (or the command's
//! own sensor flags), its error turned into an input failure (exit code 4).

use super::CliError;
pub use crate::perception::load::{extension, LoadedScene};
use crate::perception::recording::SensorOptions;
use std::path::Path;

/// Loads a scene of any supported format; the error is rendered.
pub fn load_scene_file(path: &Path) -> Result<LoadedScene, CliError> {
    load_scene_file_with(path, &crate::robot::panda_sensor_options())
}

/// [`load_scene_file`] with these options for a recording.
pub fn load_scene_file_with(path: &Path, sensors: &SensorOptions) -> Result<LoadedScene, CliError> {
    crate::perception::load::load_scene_file(path, sensors)
        .map_err(|e| CliError::input(e.to_string()))
}
