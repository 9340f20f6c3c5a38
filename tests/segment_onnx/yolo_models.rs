//! Tiny YOLOv8-seg exports ([`super::tiny_models`]) through tract
//! (feature `onnx`): decoding, per-class NMS, the confidence option, one
//! load per run, and errors.

use super::models::{check, error_with, run};
use super::onnx_proto::{model, node, value, Attr, Dim};
use super::score_of;
use super::tiny_models::{write_yolo, YoloExport, YOLO_STANDARD};
use copac::perception::learned::ModelSpec;
use copac::perception::recording::{from_recording, Segmenter, SensorOptions};
use std::path::Path;

#[test]
fn a_yolo_seg_export_finds_the_objects_and_the_button_top() {
    let dir = tempfile::tempdir().expect("tempdir");
    let path = write_yolo(dir.path(), "yolov8n-seg.onnx", YOLO_STANDARD);
    for seed in [1, 2] {
        check(&path, seed, 0.7, 0.4);
    }
    let (_, sensed) = run(&path, 1);
    assert!(
        sensed
            .warnings
            .iter()
            .any(|w| w.contains("YOLOv8-seg") && w.contains("s per image")),
        "{:?}",
        sensed.warnings
    );
}

#[test]
fn nms_is_per_class() {
    // The duplicate in a class of its own survives NMS: its all-objects
    // mask makes the stick and the button one object.
    let dir = tempfile::tempdir().expect("tempdir");
    let other = YoloExport {
        duplicate_same_class: false,
        ..YOLO_STANDARD
    };
    let path = write_yolo(dir.path(), "other_class.onnx", other);
    let (synth, sensed) = run(&path, 1);
    let images: Vec<_> = sensed
        .observation
        .views
        .iter()
        .map(|v| v.labels.clone().expect("labels"))
        .collect();
    let s = score_of(&synth, &images, &sensed.observation.labels);
    let stick = s.objects.iter().find(|m| m.name == "stick").expect("stick");
    assert!(stick.iou < 0.7, "{stick:?}");
    // … and a confidence threshold above it drops it again.
    let mut sensors = SensorOptions {
        segmenter: Segmenter::onnx(&path),
        ..copac::robot::panda_sensor_options()
    };
    sensors.learned.set("conf_thresh=0.86").expect("option");
    let synth = copac::synth::generate("press_button", 1).expect("synth");
    let rec = copac::sensor::mcap::reader::Recording::from_bytes(
        &synth.to_ros2_bag().expect("bag"),
        Path::new("synth.mcap"),
    )
    .expect("read");
    let sensed = from_recording(&rec, &sensors).expect("perceive");
    let images: Vec<_> = sensed
        .observation
        .views
        .iter()
        .map(|v| v.labels.clone().expect("labels"))
        .collect();
    let s = score_of(&synth, &images, &sensed.observation.labels);
    let stick = s.objects.iter().find(|m| m.name == "stick").expect("stick");
    assert!(stick.iou >= 0.7, "{stick:?}");
}

#[test]
fn the_model_is_loaded_once_for_every_camera_and_every_perception() {
    let dir = tempfile::tempdir().expect("tempdir");
    let path = write_yolo(dir.path(), "once.onnx", YOLO_STANDARD);
    let sensors = SensorOptions {
        segmenter: Segmenter::onnx(&path),
        ..copac::robot::panda_sensor_options()
    };
    let Segmenter::Learned(handle) = &sensors.segmenter else {
        panic!("learned")
    };
    let synth = copac::synth::generate("press_button", 3).expect("synth");
    let rec = copac::sensor::mcap::reader::Recording::from_bytes(
        &synth.to_ros2_bag().expect("bag"),
        Path::new("synth.mcap"),
    )
    .expect("read");
    let first = from_recording(&rec, &sensors).expect("first");
    // A clone of the options (what each round of a run holds) shares it.
    let again = from_recording(&rec, &sensors.clone()).expect("again");
    assert_eq!(handle.loads(), 1);
    assert_eq!(first.observation.labels, again.observation.labels);
    assert!(
        again.warnings.iter().all(|w| !w.contains("loaded in")),
        "{:?}",
        again.warnings
    );
    assert!(
        first.warnings.iter().any(|w| w.contains("loaded in")),
        "{:?}",
        first.warnings
    );
    // Another image size is another preparation of the model.
    let mut resized = sensors.clone();
    resized.learned.image_size = Some(320);
    from_recording(&rec, &resized).expect("resized");
    assert_eq!(handle.loads(), 2);
}

#[test]
fn an_export_that_fits_no_format_names_its_tensors_and_the_formats() {
    let dir = tempfile::tempdir().expect("tempdir");
    // The coefficient count comes from the prototypes: 8 prototypes and a
    // head of 4 + 8 + 8 rows decode the same objects.
    let short = YoloExport {
        coefficients: 8,
        ..YOLO_STANDARD
    };
    check(&write_yolo(dir.path(), "short.onnx", short), 1, 0.7, 0.4);
    // A rank-3 second output that is no YOLO head (3 rows for 3
    // prototypes) fits neither YOLO nor the mask contract.
    let bytes = model(
        vec![
            node("Identity", &["images"], &["output0"], vec![]),
            node(
                "ReduceMean",
                &["images"],
                &["output1"],
                vec![Attr::Ints("axes", &[3]), Attr::Int("keepdims", 0)],
            ),
        ],
        vec![],
        vec![value(
            "images",
            Some(&[Dim::Value(1), Dim::Value(3), Dim::Value(64), Dim::Value(64)]),
        )],
        vec![value("output0", None), value("output1", None)],
    );
    let odd = dir.path().join("odd.onnx");
    std::fs::write(&odd, bytes).expect("write");
    let e = error_with(ModelSpec::Onnx(odd));
    assert!(
        e.contains("odd.onnx")
            && e.contains("`output1`")
            && e.contains("YOLOv8-seg")
            && e.contains("sam:ENCODER.onnx,DECODER.onnx"),
        "{e}"
    );
}
