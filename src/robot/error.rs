//! Errors of the robot model: loading (URDF, SRDF, limits sidecar, meshes)
//! and inverse kinematics.
//!
//! Every loading error names the file and what in it is wrong; an IK failure
//! says whether position or orientation could not be met and by how much.

use std::path::PathBuf;

/// A robot model could not be built.
#[derive(Debug, thiserror::Error)]
pub enum RobotError {
    /// A file could not be read.
    #[error("cannot read {path}: {source}")]
    Read {
        path: PathBuf,
        source: std::io::Error,
    },
    /// urdf-rs rejected the XML (its messages carry no line numbers).
    #[error("{file}: not a valid URDF: {message}")]
    Urdf { file: String, message: String },
    /// The URDF parsed but describes no usable robot.
    #[error("{file}: {message}")]
    Model { file: String, message: String },
    /// A sidecar (SRDF or limits YAML) is malformed.
    #[error("{file}: {message}")]
    Sidecar { file: String, message: String },
    /// A collision mesh could not be loaded.
    #[error("{file}: collision mesh {mesh}: {message}")]
    Mesh {
        file: String,
        mesh: String,
        message: String,
    },
}

/// Why an IK query failed.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum IkFailure {
    /// No configuration within the limits reaches the position.
    Position,
    /// The position is reached but not the orientation.
    Orientation,
}

/// Inverse kinematics found no solution within the joint limits.
///
/// The errors are those of the closest configuration found (within limits).
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error(
    "unreachable TCP pose: the closest configuration within the joint limits misses by {:.1} mm and {:.2}°",
    position_error * 1e3,
    orientation_error.to_degrees()
)]
pub struct IkError {
    pub failure: IkFailure,
    /// Position error of the best attempt, metres.
    pub position_error: f64,
    /// Orientation error of the best attempt, radians.
    pub orientation_error: f64,
    /// The best attempt (within limits).
    pub closest: Vec<f64>,
}
