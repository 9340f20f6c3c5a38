//! Sensor input: what cameras recorded, in the formats it arrives in, up to
//! an [`observation::Observation`] (calibrated RGB-D views with label images).
//! Nothing here interprets the pixels; that is [`crate::perception`], one floor up.
//!
//! - [`camera`], [`observation`]: pinhole cameras, views, label images.
//! - [`mcap`]: ROS 2 / Foxglove MCAP codecs, reader, writer, transforms.
//! - [`rgbd`]: image-file frames (colour, depth, intrinsics, poses) as
//!   datasets ship them; [`npy`] reads `.npy` depth and grasp files.
//! - [`segmentation`]: the label-image + label-table format for masks, and
//!   [`label_writer`], which writes it into a recording.

pub mod camera;
pub mod label_writer;
pub mod mcap;
pub mod npy;
pub mod observation;
pub mod rgbd;
pub mod segmentation;
