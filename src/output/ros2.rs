//! The trajectory as a ROS 2 `trajectory_msgs/msg/JointTrajectory` in an
//! MCAP file (profile `ros2`, schema encoding `ros2msg`, CDR little-endian
//! messages), so `ros2 bag play` or Foxglove can replay it.
//!
//! One message on [`TOPIC`] with the waypoints and, when the trajectory has
//! them, one on [`SAMPLES_TOPIC`] with every 1 kHz sample; header stamp 0,
//! `frame_id` as given; `effort` empty; `time_from_start` split into whole
//! seconds and nanoseconds.

use super::trajectory::JointTrajectory;
use std::collections::BTreeMap;

/// Topic of the trajectory message.
pub const TOPIC: &str = "/copac/joint_trajectory";

/// Topic of the 1 kHz samples, as the same message type.
pub const SAMPLES_TOPIC: &str = "/copac/joint_trajectory/samples";

/// The .msg text with its dependencies, as `ros2msg` schemas carry it.
pub const SCHEMA: &str = "std_msgs/Header header
string[] joint_names
JointTrajectoryPoint[] points
================================================================================
MSG: std_msgs/Header
builtin_interfaces/Time stamp
string frame_id
================================================================================
MSG: builtin_interfaces/Time
int32 sec
uint32 nanosec
================================================================================
MSG: trajectory_msgs/JointTrajectoryPoint
float64[] positions
float64[] velocities
float64[] accelerations
float64[] effort
builtin_interfaces/Duration time_from_start
================================================================================
MSG: builtin_interfaces/Duration
int32 sec
uint32 nanosec
";

/// Little-endian CDR with alignment relative to the payload start.
struct Cdr {
    bytes: Vec<u8>,
}

impl Cdr {
    fn new() -> Cdr {
        Cdr {
            bytes: vec![0x00, 0x01, 0x00, 0x00],
        }
    }
    fn align(&mut self, n: usize) {
        while (self.bytes.len() - 4) % n != 0 {
            self.bytes.push(0);
        }
    }
    fn u32(&mut self, v: u32) {
        self.align(4);
        self.bytes.extend_from_slice(&v.to_le_bytes());
    }
    fn i32(&mut self, v: i32) {
        self.align(4);
        self.bytes.extend_from_slice(&v.to_le_bytes());
    }
    fn string(&mut self, s: &str) {
        self.u32(s.len() as u32 + 1);
        self.bytes.extend_from_slice(s.as_bytes());
        self.bytes.push(0);
    }
    fn f64s(&mut self, v: &[f64]) {
        self.u32(v.len() as u32);
        if !v.is_empty() {
            self.align(8);
        }
        for x in v {
            self.bytes.extend_from_slice(&x.to_le_bytes());
        }
    }
}

/// The CDR payload of one JointTrajectory message.
pub fn joint_trajectory_cdr(trajectory: &JointTrajectory, frame_id: &str) -> Vec<u8> {
    let mut c = Cdr::new();
    c.i32(0);
    c.u32(0);
    c.string(frame_id);
    c.u32(trajectory.joint_names.len() as u32);
    for n in &trajectory.joint_names {
        c.string(n);
    }
    c.u32(trajectory.points.len() as u32);
    for p in &trajectory.points {
        c.f64s(&p.positions);
        c.f64s(&p.velocities);
        c.f64s(&p.accelerations);
        c.f64s(&[]);
        let t = p.time.max(0.0);
        let sec = t.floor();
        c.i32(sec as i32);
        c.u32((((t - sec) * 1e9).round() as u32).min(999_999_999));
    }
    c.bytes
}

/// An MCAP file holding the trajectory as one message.
pub fn trajectory_mcap(trajectory: &JointTrajectory, frame_id: &str) -> Result<Vec<u8>, String> {
    let run = || -> mcap::McapResult<Vec<u8>> {
        let mut writer = mcap::WriteOptions::new()
            .profile("ros2")
            .create(std::io::Cursor::new(Vec::new()))?;
        let schema = writer.add_schema(
            "trajectory_msgs/msg/JointTrajectory",
            "ros2msg",
            SCHEMA.as_bytes(),
        )?;
        let channel = writer.add_channel(schema, TOPIC, "cdr", &BTreeMap::new())?;
        let header = mcap::records::MessageHeader {
            channel_id: channel,
            sequence: 0,
            log_time: 0,
            publish_time: 0,
        };
        writer.write_to_known_channel(&header, &joint_trajectory_cdr(trajectory, frame_id))?;
        if !trajectory.samples.is_empty() {
            let dense = JointTrajectory {
                points: trajectory.samples.clone(),
                samples: Vec::new(),
                ..trajectory.clone()
            };
            let channel = writer.add_channel(schema, SAMPLES_TOPIC, "cdr", &BTreeMap::new())?;
            let header = mcap::records::MessageHeader {
                channel_id: channel,
                sequence: 0,
                log_time: 0,
                publish_time: 0,
            };
            writer.write_to_known_channel(&header, &joint_trajectory_cdr(&dense, frame_id))?;
        }
        writer.finish()?;
        Ok(writer.into_inner().into_inner())
    };
    run().map_err(|e| format!("cannot encode the trajectory MCAP: {e}"))
}
