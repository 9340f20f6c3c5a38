//! Foxglove JSON message codecs: `foxglove.RawImage`,
//! `foxglove.CameraCalibration`, `foxglove.FrameTransform` and
//! `foxglove.FrameTransforms` (channel message encoding `json`, bytes in
//! base64, timestamps `{sec, nsec}`).

use super::cdr::CdrError as FieldError;
use super::messages::{Calibration, FrameTransform, RawImage};
use base64::Engine;
use serde_json::{json, Value};

/// Top-level fields of `foxglove.RawImage` (for its schema text).
pub const RAW_IMAGE_FIELDS: &[&str] = &[
    "timestamp",
    "frame_id",
    "width",
    "height",
    "encoding",
    "step",
    "data",
];

fn err(field: &str, detail: impl Into<String>) -> FieldError {
    FieldError {
        field: field.into(),
        detail: detail.into(),
    }
}

fn parse(buf: &[u8]) -> Result<Value, FieldError> {
    serde_json::from_slice(buf).map_err(|e| err("(message)", format!("invalid JSON: {e}")))
}

fn get<'a>(v: &'a Value, field: &str) -> Result<&'a Value, FieldError> {
    v.get(field).ok_or_else(|| err(field, "missing field"))
}

fn string(v: &Value, field: &str) -> Result<String, FieldError> {
    get(v, field)?
        .as_str()
        .map(str::to_string)
        .ok_or_else(|| err(field, "expected a string"))
}

fn uint(v: &Value, field: &str) -> Result<u32, FieldError> {
    get(v, field)?
        .as_u64()
        .and_then(|n| u32::try_from(n).ok())
        .ok_or_else(|| err(field, "expected an unsigned 32-bit integer"))
}

fn float(v: &Value, path: &str) -> Result<f64, FieldError> {
    v.as_f64().ok_or_else(|| err(path, "expected a number"))
}

fn floats<const N: usize>(v: &Value, field: &str) -> Result<[f64; N], FieldError> {
    let a = get(v, field)?
        .as_array()
        .ok_or_else(|| err(field, "expected an array"))?;
    if a.len() != N {
        return Err(err(
            field,
            format!("expected {N} numbers, found {}", a.len()),
        ));
    }
    let mut out = [0.0; N];
    for (i, x) in a.iter().enumerate() {
        out[i] = float(x, &format!("{field}[{i}]"))?;
    }
    Ok(out)
}

fn xyz(v: &Value, field: &str, names: &[&str]) -> Result<Vec<f64>, FieldError> {
    let o = get(v, field)?;
    names
        .iter()
        .map(|n| float(get(o, n)?, &format!("{field}.{n}")))
        .collect()
}

fn stamp(ns: u64) -> Value {
    json!({"sec": ns / 1_000_000_000, "nsec": ns % 1_000_000_000})
}

pub fn decode_raw_image(buf: &[u8]) -> Result<RawImage, FieldError> {
    let v = parse(buf)?;
    let data = base64::engine::general_purpose::STANDARD
        .decode(string(&v, "data")?)
        .map_err(|e| err("data", format!("invalid base64: {e}")))?;
    Ok(RawImage {
        frame_id: string(&v, "frame_id")?,
        width: uint(&v, "width")?,
        height: uint(&v, "height")?,
        encoding: string(&v, "encoding")?,
        big_endian: false,
        step: uint(&v, "step")?,
        data,
    })
}

pub fn encode_raw_image(img: &RawImage, stamp_ns: u64) -> Vec<u8> {
    json!({
        "timestamp": stamp(stamp_ns),
        "frame_id": img.frame_id,
        "width": img.width,
        "height": img.height,
        "encoding": img.encoding,
        "step": img.step,
        "data": base64::engine::general_purpose::STANDARD.encode(&img.data),
    })
    .to_string()
    .into_bytes()
}

pub fn decode_calibration(buf: &[u8]) -> Result<Calibration, FieldError> {
    let v = parse(buf)?;
    let d = match v.get("D").and_then(Value::as_array) {
        Some(a) => a
            .iter()
            .enumerate()
            .map(|(i, x)| float(x, &format!("D[{i}]")))
            .collect::<Result<_, _>>()?,
        None => Vec::new(),
    };
    Ok(Calibration {
        frame_id: string(&v, "frame_id")?,
        width: uint(&v, "width")?,
        height: uint(&v, "height")?,
        distortion_model: v
            .get("distortion_model")
            .and_then(Value::as_str)
            .unwrap_or("")
            .to_string(),
        d,
        k: floats::<9>(&v, "K")?,
        p: floats::<12>(&v, "P")?,
    })
}

pub fn encode_calibration(c: &Calibration, stamp_ns: u64) -> Vec<u8> {
    json!({
        "timestamp": stamp(stamp_ns),
        "frame_id": c.frame_id,
        "width": c.width,
        "height": c.height,
        "distortion_model": c.distortion_model,
        "D": c.d,
        "K": c.k,
        "R": [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0],
        "P": c.p,
    })
    .to_string()
    .into_bytes()
}

fn transform_from(v: &Value) -> Result<FrameTransform, FieldError> {
    let t = xyz(v, "translation", &["x", "y", "z"])?;
    let r = xyz(v, "rotation", &["x", "y", "z", "w"])?;
    Ok(FrameTransform {
        parent: string(v, "parent_frame_id")?,
        child: string(v, "child_frame_id")?,
        translation: [t[0], t[1], t[2]],
        rotation: [r[0], r[1], r[2], r[3]],
    })
}

/// `foxglove.FrameTransform`.
pub fn decode_frame_transform(buf: &[u8]) -> Result<FrameTransform, FieldError> {
    transform_from(&parse(buf)?)
}

/// `foxglove.FrameTransforms`.
pub fn decode_frame_transforms(buf: &[u8]) -> Result<Vec<FrameTransform>, FieldError> {
    let v = parse(buf)?;
    let list = get(&v, "transforms")?
        .as_array()
        .ok_or_else(|| err("transforms", "expected an array"))?;
    list.iter()
        .enumerate()
        .map(|(i, t)| {
            transform_from(t).map_err(|e| err(&format!("transforms[{i}].{}", e.field), e.detail))
        })
        .collect()
}

/// A `foxglove.FrameTransform` JSON value.
pub fn frame_transform_value(t: &FrameTransform, stamp_ns: u64) -> Value {
    json!({
        "timestamp": stamp(stamp_ns),
        "parent_frame_id": t.parent,
        "child_frame_id": t.child,
        "translation": {"x": t.translation[0], "y": t.translation[1], "z": t.translation[2]},
        "rotation": {"x": t.rotation[0], "y": t.rotation[1], "z": t.rotation[2], "w": t.rotation[3]},
    })
}

/// A `foxglove.FrameTransforms` message.
pub fn encode_frame_transforms(ts: &[FrameTransform], stamp_ns: u64) -> Vec<u8> {
    let list: Vec<Value> = ts
        .iter()
        .map(|t| frame_transform_value(t, stamp_ns))
        .collect();
    json!({ "transforms": list }).to_string().into_bytes()
}

/// A minimal JSON Schema naming the type (Foxglove keys on the schema
/// name; the text documents the top-level fields).
pub fn schema_text(type_name: &str, fields: &[&str]) -> String {
    let props: serde_json::Map<String, Value> =
        fields.iter().map(|f| (f.to_string(), json!({}))).collect();
    json!({"title": type_name, "type": "object", "properties": props}).to_string()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn calibration_round_trip_and_errors() {
        let c = Calibration {
            frame_id: "cam".into(),
            width: 4,
            height: 3,
            distortion_model: "plumb_bob".into(),
            d: vec![],
            k: [1.0, 0.0, 2.0, 0.0, 1.0, 1.5, 0.0, 0.0, 1.0],
            p: [1.0, 0.0, 2.0, 0.0, 0.0, 1.0, 1.5, 0.0, 0.0, 0.0, 1.0, 0.0],
        };
        assert_eq!(decode_calibration(&encode_calibration(&c, 0)).unwrap(), c);
        let e =
            decode_calibration(br#"{"frame_id":"c","width":4,"height":3,"K":[1,2]}"#).unwrap_err();
        assert_eq!(e.field, "K");
    }

    #[test]
    fn frame_transforms_name_the_bad_entry() {
        let e =
            decode_frame_transforms(br#"{"transforms":[{"parent_frame_id":"a"}]}"#).unwrap_err();
        assert!(e.field.starts_with("transforms[0]."), "{e:?}");
    }
}
