//! Reading recordings: a ROS 2 bag written by an independent
//! implementation (Python `mcap-ros2-support`, tests/scene/data), a
//! Foxglove JSON recording, and every bad-input case: a clear error
//! naming what and where, no panic, no output file.

use copac::perception::recording::load_mcap;
use copac::scene::model::PartGeometry;
use copac::sensor::mcap::ros2;
use copac::synth::{bag::Flavor, generate};
use std::borrow::Cow;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

fn data(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/scene/data")
        .join(name)
}

#[test]
fn independent_ros2_bag_reads_correctly() {
    let s = load_mcap(
        &data("python_ros2.mcap"),
        &copac::robot::panda_sensor_options(),
    )
    .unwrap();
    let obs = &s.observation;
    assert_eq!(obs.views.len(), 2);
    let cam = obs
        .views
        .iter()
        .find(|v| v.camera.name.starts_with("/camera/camera"))
        .unwrap();
    let eye = cam.camera.base_from_camera.translation.vector;
    assert!(
        (eye - nalgebra::Vector3::new(0.5, 0.0, 0.6)).norm() < 1e-9,
        "camera via camera_link chain: {eye}"
    );
    let ahead = cam.camera.base_from_camera.rotation * nalgebra::Vector3::z();
    assert!((ahead.z + 1.0).abs() < 1e-9, "optical axis points down");
    // 16UC1 mm: the table is 0.6 m below camera 1 at an image corner.
    let d = cam.depth.as_ref().unwrap().get(0, 0).unwrap();
    assert!((d - 0.6).abs() < 1e-6, "{d}");
    // 32FC1 m and bgr8 on camera 2.
    let cam2 = obs
        .views
        .iter()
        .find(|v| v.camera.name.starts_with("/cam2"))
        .unwrap();
    assert!((cam2.depth.as_ref().unwrap().get(0, 0).unwrap() - 0.65).abs() < 1e-6);
    let rgb2 = cam2.rgb.as_ref().unwrap();
    assert_eq!(&rgb2.data[..3], &[150, 130, 100], "bgr8 swapped to rgb");
    assert_eq!(obs.joints.as_ref().map(Vec::len), Some(7));
    assert!((obs.joints.as_ref().unwrap()[3] + 2.356194).abs() < 1e-9);
    // Table by RANSAC: z = 0 exactly (no noise).
    assert!(s.scene.table.point.z.abs() < 1e-6 && s.scene.table.normal.z > 0.999_999);
    let top = s.scene.part("box", "top").unwrap().part.geometry.clone();
    let PartGeometry::Surface { center, normal } = top else {
        panic!("box.top must be a surface: {top:?}")
    };
    assert!(
        (center - nalgebra::Point3::new(0.5, 0.06, 0.04)).norm() < 0.004,
        "{center}"
    );
    assert!(normal.z > 0.9999);
    let shaft = s
        .scene
        .part("stick", "shaft")
        .unwrap()
        .part
        .geometry
        .clone();
    let PartGeometry::Vector { tail, head } = shaft else {
        panic!("stick.shaft must be a vector: {shaft:?}")
    };
    assert!(head.x > tail.x, "head is the end farther from the robot");
    assert!((head - tail).normalize().x > 0.9999);
    assert!(((tail + head.coords) / 2.0 - nalgebra::Point3::new(0.5, -0.12, 0.01)).norm() < 0.005);
    // The bar is 20 cm; ends pulled in 5% each leaves 18 cm.
    assert!(
        ((head - tail).norm() - 0.18).abs() < 0.01,
        "{}",
        (head - tail).norm()
    );
}

#[test]
fn foxglove_json_recording_reads_like_the_ros2_bag() {
    let synth = generate("spoon_cup", 3).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let (ros, fox) = (dir.path().join("r.mcap"), dir.path().join("f.mcap"));
    std::fs::write(&ros, synth.to_mcap(Flavor::Ros2).unwrap()).unwrap();
    std::fs::write(&fox, synth.to_mcap(Flavor::Foxglove).unwrap()).unwrap();
    let (a, b) = (
        load_mcap(&ros, &copac::robot::panda_sensor_options()).unwrap(),
        load_mcap(&fox, &copac::robot::panda_sensor_options()).unwrap(),
    );
    for (va, vb) in a.observation.views.iter().zip(&b.observation.views) {
        assert_eq!(va.camera, vb.camera);
        assert!(
            va.rgb == vb.rgb && va.labels == vb.labels,
            "colour and labels agree"
        );
        let bits = |v: &copac::sensor::observation::CameraView| {
            v.depth
                .as_ref()
                .map(|d| d.data.iter().map(|z| z.to_bits()).collect::<Vec<_>>())
        };
        assert!(bits(va) == bits(vb), "depth agrees (NaN = missing)");
    }
    assert_eq!(a.observation.views.len(), b.observation.views.len());
    assert_eq!(a.observation.labels, b.observation.labels);
    assert_eq!(a.scene.objects, b.scene.objects);
}

/// Rewrites a recording message by message: `edit(topic, data)` returns
/// the new payload, or None to drop the message.
fn rewrite(src: &Path, dst: &Path, edit: impl Fn(&str, &[u8]) -> Option<Vec<u8>>) {
    let bytes = std::fs::read(src).unwrap();
    let mut w = mcap::WriteOptions::new()
        .profile("ros2")
        .create(std::io::Cursor::new(Vec::new()))
        .unwrap();
    let mut channels: BTreeMap<String, u16> = BTreeMap::new();
    for m in mcap::MessageStream::new(&bytes).unwrap() {
        let m = m.unwrap();
        let Some(data) = edit(&m.channel.topic, &m.data) else {
            continue;
        };
        let id = *channels.entry(m.channel.topic.clone()).or_insert_with(|| {
            let s = m.channel.schema.as_ref().unwrap();
            let sid = w.add_schema(&s.name, &s.encoding, &s.data).unwrap();
            w.add_channel(
                sid,
                &m.channel.topic,
                &m.channel.message_encoding,
                &BTreeMap::new(),
            )
            .unwrap()
        });
        let header = mcap::records::MessageHeader {
            channel_id: id,
            sequence: m.sequence,
            log_time: m.log_time,
            publish_time: m.publish_time,
        };
        w.write_to_known_channel(&header, &Cow::from(data)).unwrap();
    }
    w.finish().unwrap();
    std::fs::write(dst, w.into_inner().into_inner()).unwrap();
}

/// Runs `copac annotate` on `mcap`; asserts failure with exit code 4, no
/// output file, and returns stderr.
fn annotate_fails(mcap: &Path) -> String {
    let out = mcap.with_extension("png");
    let run = std::process::Command::new(env!("CARGO_BIN_EXE_copac"))
        .args([
            "annotate",
            mcap.to_str().unwrap(),
            "--stage",
            "objects",
            "-o",
            out.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    assert_eq!(
        run.status.code(),
        Some(4),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    assert!(!out.exists(), "no partial output");
    let stderr = String::from_utf8_lossy(&run.stderr).to_string();
    assert!(!stderr.contains("panicked"), "{stderr}");
    stderr.replace(mcap.to_str().unwrap(), "<file>")
}

fn error_of(name: &str, edit: impl Fn(&str, &[u8]) -> Option<Vec<u8>>) -> String {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join(format!("{name}.mcap"));
    rewrite(&data("python_ros2.mcap"), &path, edit);
    let direct = load_mcap(&path, &copac::robot::panda_sensor_options())
        .unwrap_err()
        .to_string();
    let cli = annotate_fails(&path);
    assert!(
        cli.contains(&direct.replace(path.to_str().unwrap(), "<file>")),
        "{cli} vs {direct}"
    );
    cli
}

fn labels_with(table: &str) -> impl Fn(&str, &[u8]) -> Option<Vec<u8>> + '_ {
    move |topic, d| {
        Some(if topic == "/segmentation/labels" {
            ros2::encode_string(table)
        } else {
            d.to_vec()
        })
    }
}

#[test]
fn bad_inputs_give_clear_errors() {
    let mut report = String::new();
    let mut case =
        |name: &str, text: String| report.push_str(&format!("{name}:\n  {}\n", text.trim()));

    let dir = tempfile::tempdir().unwrap();
    let bytes = std::fs::read(data("python_ros2.mcap")).unwrap();
    let truncated = dir.path().join("truncated.mcap");
    std::fs::write(&truncated, &bytes[..bytes.len() / 2]).unwrap();
    case("truncated", annotate_fails(&truncated));
    let corrupt = dir.path().join("corrupt.mcap");
    let mut c = bytes.clone();
    for b in &mut c[200..260] {
        *b ^= 0x5A;
    }
    std::fs::write(&corrupt, &c).unwrap();
    case("corrupt", annotate_fails(&corrupt));
    let empty = dir.path().join("empty.mcap");
    std::fs::write(&empty, b"").unwrap();
    case("empty file", annotate_fails(&empty));

    case(
        "missing calibration",
        error_of("nocal", |t, d| {
            (!t.ends_with("/color/camera_info")).then(|| d.to_vec())
        }),
    );
    case(
        "missing transform",
        error_of("notf", |t, d| (t != "/tf_static").then(|| d.to_vec())),
    );
    case(
        "all-zero depth",
        error_of("zero", |t, d| {
            if t == "/camera/camera/aligned_depth_to_color/image_raw" {
                let mut img = ros2::decode_image(d).unwrap();
                img.data.iter_mut().for_each(|b| *b = 0);
                Some(ros2::encode_image(&img, 0))
            } else {
                Some(d.to_vec())
            }
        }),
    );
    case(
        "truncated message",
        error_of("cut", |t, d| {
            Some(if t == "/camera/camera/color/camera_info" {
                d[..d.len() / 2].to_vec()
            } else {
                d.to_vec()
            })
        }),
    );
    case(
        "empty mask",
        error_of(
            "ghost",
            labels_with(
                r#"{"objects":[{"name":"box","label":1,"parts":[{"name":"top","label":2}]},{"name":"stick","parts":[{"name":"shaft","label":3}]},{"name":"ghost","label":9}]}"#,
            ),
        ),
    );
    case(
        "label with no name",
        error_of(
            "noname",
            labels_with(
                r#"{"objects":[{"name":"box","label":1,"parts":[{"name":"","label":2}]},{"name":"stick","parts":[{"name":"shaft","label":3}]}]}"#,
            ),
        ),
    );
    case(
        "label table missing",
        error_of("nolabels", |t, d| {
            (t != "/segmentation/labels").then(|| d.to_vec())
        }),
    );
    insta::with_settings!({snapshot_path => "scene/snapshots", prepend_module_to_snapshot => false}, {
        insta::assert_snapshot!("bad_inputs", report);
    });
}
