//! The trajectory as ROS 2 `trajectory_msgs/msg/JointTrajectory` messages
//! (CDR little-endian, schema encoding `ros2msg`), so `ros2 bag play` or
//! Foxglove can replay it.
//!
//! [`write_trajectory`] adds one message with the waypoints and, when the
//! trajectory has them, one with every 1 kHz sample, to any MCAP being
//! written; [`trajectory_mcap`] is a file holding only those two
//! (`copac robot plan --mcap`). `effort` is empty; `time_from_start` is split
//! into whole seconds and nanoseconds.

use crate::plan::trajectory::JointTrajectory;
use crate::scene::SceneError;
use crate::sensor::mcap::cdr::CdrWriter;
use crate::sensor::mcap::ros2::write_header;
use crate::sensor::mcap::writer::McapOut;

/// Topic of the trajectory message in a [`trajectory_mcap`] file.
pub const TOPIC: &str = "/copac/joint_trajectory";

/// Topic of the 1 kHz samples in a [`trajectory_mcap`] file.
pub const SAMPLES_TOPIC: &str = "/copac/joint_trajectory/samples";

const TYPE_NAME: &str = "trajectory_msgs/msg/JointTrajectory";

/// `trajectory_msgs/msg/JointTrajectory`; `frame_id` is the base frame.
pub fn encode_joint_trajectory(t: &JointTrajectory, frame_id: &str, stamp_ns: u64) -> Vec<u8> {
    let mut w = CdrWriter::new();
    write_header(&mut w, stamp_ns, frame_id);
    w.string_seq(&t.joint_names);
    w.u32(t.points.len() as u32);
    for p in &t.points {
        w.f64_seq(&p.positions);
        w.f64_seq(&p.velocities);
        w.f64_seq(&p.accelerations);
        w.f64_seq(&[]);
        let time = p.time.max(0.0);
        w.i32(time.floor() as i32);
        w.u32(((time - time.floor()) * 1e9).round().min(999_999_999.0) as u32);
    }
    w.finish()
}

/// Writes the waypoints on `topic` and, if there are any, the 1 kHz samples
/// on `samples_topic`, both stamped `stamp_ns`.
pub fn write_trajectory(
    out: &mut McapOut,
    topics: (&str, &str),
    trajectory: &JointTrajectory,
    frame_id: &str,
    stamp_ns: u64,
) -> Result<(), SceneError> {
    let (topic, samples_topic) = topics;
    let ch = out.ros2_channel(topic, TYPE_NAME)?;
    out.write(
        ch,
        stamp_ns,
        &encode_joint_trajectory(trajectory, frame_id, stamp_ns),
    )?;
    if !trajectory.samples.is_empty() {
        let dense = JointTrajectory {
            points: trajectory.samples.clone(),
            samples: Vec::new(),
            ..trajectory.clone()
        };
        let ch = out.ros2_channel(samples_topic, TYPE_NAME)?;
        out.write(
            ch,
            stamp_ns,
            &encode_joint_trajectory(&dense, frame_id, stamp_ns),
        )?;
    }
    Ok(())
}

/// An MCAP file (profile `ros2`) holding only the trajectory, stamped 0.
pub fn trajectory_mcap(trajectory: &JointTrajectory, frame_id: &str) -> Result<Vec<u8>, String> {
    let run = || -> Result<Vec<u8>, SceneError> {
        let mut out = McapOut::new("ros2")?;
        write_trajectory(&mut out, (TOPIC, SAMPLES_TOPIC), trajectory, frame_id, 0)?;
        out.finish()
    };
    run().map_err(|e| format!("cannot encode the trajectory MCAP: {e}"))
}
