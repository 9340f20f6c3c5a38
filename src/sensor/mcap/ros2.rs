//! ROS 2 message codecs (CDR) and their `ros2msg` schema texts.
//!
//! Decoders for `sensor_msgs/msg/Image`, `sensor_msgs/msg/CameraInfo`,
//! `tf2_msgs/msg/TFMessage`, `sensor_msgs/msg/JointState` and
//! `std_msgs/msg/String`; encoders for the same (the trajectory's encoder is
//! results output and lives in the `output` module). Field names in errors are the
//! `.msg` field paths (e.g. `transforms[2].transform.rotation`).

use super::cdr::{CdrError, CdrReader, CdrWriter};
use super::messages::{Calibration, FrameTransform, JointStateMsg, RawImage};

/// Header stamp and frame id.
fn read_header(r: &mut CdrReader) -> Result<String, CdrError> {
    r.i32("header.stamp.sec")?;
    r.u32("header.stamp.nanosec")?;
    r.string("header.frame_id")
}

/// The `std_msgs/Header` fields, as every stamped message starts.
pub fn write_header(w: &mut CdrWriter, stamp_ns: u64, frame_id: &str) {
    w.i32((stamp_ns / 1_000_000_000) as i32);
    w.u32((stamp_ns % 1_000_000_000) as u32);
    w.string(frame_id);
}

pub fn decode_image(buf: &[u8]) -> Result<RawImage, CdrError> {
    let mut r = CdrReader::new(buf)?;
    let frame_id = read_header(&mut r)?;
    let height = r.u32("height")?;
    let width = r.u32("width")?;
    let encoding = r.string("encoding")?;
    let big_endian = r.u8("is_bigendian")? != 0;
    let step = r.u32("step")?;
    let data = r.byte_seq("data")?.to_vec();
    Ok(RawImage {
        frame_id,
        width,
        height,
        encoding,
        big_endian,
        step,
        data,
    })
}

pub fn encode_image(img: &RawImage, stamp_ns: u64) -> Vec<u8> {
    let mut w = CdrWriter::new();
    write_header(&mut w, stamp_ns, &img.frame_id);
    w.u32(img.height);
    w.u32(img.width);
    w.string(&img.encoding);
    w.u8(img.big_endian as u8);
    w.u32(img.step);
    w.byte_seq(&img.data);
    w.finish()
}

pub fn decode_camera_info(buf: &[u8]) -> Result<Calibration, CdrError> {
    let mut r = CdrReader::new(buf)?;
    let frame_id = read_header(&mut r)?;
    let height = r.u32("height")?;
    let width = r.u32("width")?;
    let distortion_model = r.string("distortion_model")?;
    let d = r.f64_seq("d")?;
    let k = r.f64_array::<9>("k")?;
    let _r = r.f64_array::<9>("r")?;
    let p = r.f64_array::<12>("p")?;
    // binning and roi follow; they do not change a rectified pinhole model.
    Ok(Calibration {
        frame_id,
        width,
        height,
        distortion_model,
        d,
        k,
        p,
    })
}

pub fn encode_camera_info(c: &Calibration, stamp_ns: u64) -> Vec<u8> {
    let mut w = CdrWriter::new();
    write_header(&mut w, stamp_ns, &c.frame_id);
    w.u32(c.height);
    w.u32(c.width);
    w.string(&c.distortion_model);
    w.f64_seq(&c.d);
    w.f64_array(&c.k);
    w.f64_array(&[1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0]);
    w.f64_array(&c.p);
    w.u32(0);
    w.u32(0);
    for _ in 0..4 {
        w.u32(0);
    }
    w.u8(0);
    w.finish()
}

pub fn decode_tf(buf: &[u8]) -> Result<Vec<FrameTransform>, CdrError> {
    let mut r = CdrReader::new(buf)?;
    let n = r.seq_len("transforms", 16)?;
    let mut out = Vec::with_capacity(n);
    for i in 0..n {
        let f = |s: &str| format!("transforms[{i}].{s}");
        r.i32(&f("header.stamp.sec"))?;
        r.u32(&f("header.stamp.nanosec"))?;
        let parent = r.string(&f("header.frame_id"))?;
        let child = r.string(&f("child_frame_id"))?;
        let translation = r.f64_array::<3>(&f("transform.translation"))?;
        let rotation = r.f64_array::<4>(&f("transform.rotation"))?;
        out.push(FrameTransform {
            parent,
            child,
            translation,
            rotation,
        });
    }
    Ok(out)
}

pub fn encode_tf(tfs: &[FrameTransform], stamp_ns: u64) -> Vec<u8> {
    let mut w = CdrWriter::new();
    w.u32(tfs.len() as u32);
    for t in tfs {
        write_header(&mut w, stamp_ns, &t.parent);
        w.string(&t.child);
        w.f64_array(&t.translation);
        w.f64_array(&t.rotation);
    }
    w.finish()
}

pub fn decode_joint_state(buf: &[u8]) -> Result<JointStateMsg, CdrError> {
    let mut r = CdrReader::new(buf)?;
    read_header(&mut r)?;
    let names = r.string_seq("name")?;
    let positions = r.f64_seq("position")?;
    Ok(JointStateMsg { names, positions })
}

pub fn encode_joint_state(js: &JointStateMsg, stamp_ns: u64) -> Vec<u8> {
    let mut w = CdrWriter::new();
    write_header(&mut w, stamp_ns, "");
    w.string_seq(&js.names);
    w.f64_seq(&js.positions);
    w.f64_seq(&[]);
    w.f64_seq(&[]);
    w.finish()
}

pub fn decode_string(buf: &[u8]) -> Result<String, CdrError> {
    CdrReader::new(buf)?.string("data")
}

pub fn encode_string(s: &str) -> Vec<u8> {
    let mut w = CdrWriter::new();
    w.string(s);
    w.finish()
}

const SEP: &str =
    "================================================================================";

const HEADER_MSG: &str = "builtin_interfaces/Time stamp\nstring frame_id\n";
const TIME_MSG: &str = "int32 sec\nuint32 nanosec\n";

fn with_deps(main: &str, deps: &[(&str, &str)]) -> String {
    let mut s = main.to_string();
    for (name, text) in deps {
        s.push_str(&format!("{SEP}\nMSG: {name}\n{text}"));
    }
    s
}

/// The `ros2msg` schema text of a supported type, with its dependencies.
pub fn schema_text(type_name: &str) -> Option<String> {
    let header = ("std_msgs/Header", HEADER_MSG);
    let time = ("builtin_interfaces/Time", TIME_MSG);
    Some(match type_name {
        "sensor_msgs/msg/Image" => with_deps(
            "std_msgs/Header header\nuint32 height\nuint32 width\nstring encoding\nuint8 is_bigendian\nuint32 step\nuint8[] data\n",
            &[header, time],
        ),
        "sensor_msgs/msg/CameraInfo" => with_deps(
            "std_msgs/Header header\nuint32 height\nuint32 width\nstring distortion_model\nfloat64[] d\nfloat64[9] k\nfloat64[9] r\nfloat64[12] p\nuint32 binning_x\nuint32 binning_y\nsensor_msgs/RegionOfInterest roi\n",
            &[header, time, ("sensor_msgs/RegionOfInterest", "uint32 x_offset\nuint32 y_offset\nuint32 height\nuint32 width\nbool do_rectify\n")],
        ),
        "tf2_msgs/msg/TFMessage" => with_deps(
            "geometry_msgs/TransformStamped[] transforms\n",
            &[
                ("geometry_msgs/TransformStamped", "std_msgs/Header header\nstring child_frame_id\nTransform transform\n"),
                header,
                time,
                ("geometry_msgs/Transform", "Vector3 translation\nQuaternion rotation\n"),
                ("geometry_msgs/Vector3", "float64 x\nfloat64 y\nfloat64 z\n"),
                ("geometry_msgs/Quaternion", "float64 x 0\nfloat64 y 0\nfloat64 z 0\nfloat64 w 1\n"),
            ],
        ),
        "sensor_msgs/msg/JointState" => with_deps(
            "std_msgs/Header header\nstring[] name\nfloat64[] position\nfloat64[] velocity\nfloat64[] effort\n",
            &[header, time],
        ),
        "std_msgs/msg/String" => "string data\n".to_string(),
        "trajectory_msgs/msg/JointTrajectory" => with_deps(
            "std_msgs/Header header\nstring[] joint_names\nJointTrajectoryPoint[] points\n",
            &[
                header,
                time,
                ("trajectory_msgs/JointTrajectoryPoint", "float64[] positions\nfloat64[] velocities\nfloat64[] accelerations\nfloat64[] effort\nbuiltin_interfaces/Duration time_from_start\n"),
                ("builtin_interfaces/Duration", TIME_MSG),
            ],
        ),
        _ => return None,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tf_round_trip() {
        let t = FrameTransform {
            parent: "a".into(),
            child: "b".into(),
            translation: [1.0, 2.0, 3.0],
            rotation: [0.0, 0.0, 0.0, 1.0],
        };
        let bytes = encode_tf(&[t.clone()], 5);
        assert_eq!(decode_tf(&bytes).unwrap(), vec![t]);
        let cut = &bytes[..bytes.len() - 3];
        let e = decode_tf(cut).unwrap_err();
        assert_eq!(e.field, "transforms[0].transform.rotation");
    }

    #[test]
    fn camera_info_round_trip() {
        let c = Calibration {
            frame_id: "cam".into(),
            width: 640,
            height: 480,
            distortion_model: "plumb_bob".into(),
            d: vec![0.0; 5],
            k: [600.0, 0.0, 320.0, 0.0, 600.0, 240.0, 0.0, 0.0, 1.0],
            p: [
                600.0, 0.0, 320.0, 0.0, 0.0, 600.0, 240.0, 0.0, 0.0, 0.0, 1.0, 0.0,
            ],
        };
        assert_eq!(decode_camera_info(&encode_camera_info(&c, 0)).unwrap(), c);
    }
}
