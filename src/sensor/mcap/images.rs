//! Recorded images to pixels: a [`RawImage`] message decoded into colour,
//! depth in metres, or label ids, checked against its camera's size, with
//! errors that name the topic, the message index and the field.

use super::messages::RawImage;
use crate::scene::error::SceneError;
use crate::sensor::camera::{LabelImage, PinholeCamera};
use crate::sensor::observation::{DepthImage, RgbImage};

fn image_error(topic: &str, index: usize, field: &str, detail: String) -> SceneError {
    SceneError::Message {
        topic: topic.into(),
        index,
        type_name: "image".into(),
        field: field.into(),
        detail,
    }
}

/// Rows of `bpp`-byte pixels, checking step and data length.
fn rows<'a>(
    img: &'a RawImage,
    bpp: usize,
    topic: &str,
    index: usize,
) -> Result<Vec<&'a [u8]>, SceneError> {
    let (w, h, step) = (img.width as usize, img.height as usize, img.step as usize);
    if w == 0 || h == 0 {
        return Err(image_error(
            topic,
            index,
            "width",
            format!("image is {w}×{h}"),
        ));
    }
    if step < w * bpp {
        return Err(image_error(
            topic,
            index,
            "step",
            format!(
                "step {step} is less than width {w} × {bpp} bytes ({})",
                img.encoding
            ),
        ));
    }
    if img.data.len() < step * (h - 1) + w * bpp {
        return Err(image_error(
            topic,
            index,
            "data",
            format!(
                "{} bytes, need {} for {w}×{h} {} with step {step}",
                img.data.len(),
                step * h,
                img.encoding
            ),
        ));
    }
    Ok((0..h)
        .map(|y| &img.data[y * step..y * step + w * bpp])
        .collect())
}

pub fn decode_rgb(img: &RawImage, topic: &str, index: usize) -> Result<RgbImage, SceneError> {
    let (bpp, order): (usize, [usize; 3]) = match img.encoding.as_str() {
        "rgb8" => (3, [0, 1, 2]),
        "bgr8" => (3, [2, 1, 0]),
        "rgba8" => (4, [0, 1, 2]),
        "bgra8" => (4, [2, 1, 0]),
        "mono8" | "8UC1" => (1, [0, 0, 0]),
        other => {
            return Err(image_error(
                topic,
                index,
                "encoding",
                format!(
                    "colour encoding `{other}` is not supported (rgb8, bgr8, rgba8, bgra8, mono8)"
                ),
            ))
        }
    };
    let mut data = Vec::with_capacity(img.width as usize * img.height as usize * 3);
    for row in rows(img, bpp, topic, index)? {
        for px in row.chunks_exact(bpp) {
            data.extend(order.iter().map(|&k| px[k]));
        }
    }
    Ok(RgbImage {
        width: img.width,
        height: img.height,
        data,
    })
}

fn same_size(
    img: &RawImage,
    camera: &PinholeCamera,
    topic: &str,
    index: usize,
) -> Result<(), SceneError> {
    if img.width != camera.width || img.height != camera.height {
        return Err(image_error(
            topic,
            index,
            "width",
            format!(
                "image is {}×{} but the colour camera is {}×{}; depth and labels must be aligned to colour",
                img.width, img.height, camera.width, camera.height
            ),
        ));
    }
    Ok(())
}

fn u16_at(px: &[u8], big_endian: bool) -> u16 {
    if big_endian {
        u16::from_be_bytes([px[0], px[1]])
    } else {
        u16::from_le_bytes([px[0], px[1]])
    }
}

pub fn decode_depth(
    img: &RawImage,
    topic: &str,
    index: usize,
    camera: &PinholeCamera,
) -> Result<DepthImage, SceneError> {
    same_size(img, camera, topic, index)?;
    let mut data = Vec::with_capacity(img.width as usize * img.height as usize);
    match img.encoding.as_str() {
        "16UC1" | "mono16" => {
            for row in rows(img, 2, topic, index)? {
                data.extend(
                    row.chunks_exact(2)
                        .map(|px| match u16_at(px, img.big_endian) {
                            0 => f32::NAN,
                            mm => mm as f32 / 1000.0,
                        }),
                );
            }
        }
        "32FC1" => {
            for row in rows(img, 4, topic, index)? {
                data.extend(row.chunks_exact(4).map(|px| {
                    let b = [px[0], px[1], px[2], px[3]];
                    let v = if img.big_endian {
                        f32::from_be_bytes(b)
                    } else {
                        f32::from_le_bytes(b)
                    };
                    if v.is_finite() && v > 0.0 {
                        v
                    } else {
                        f32::NAN
                    }
                }));
            }
        }
        other => {
            return Err(image_error(
                topic,
                index,
                "encoding",
                format!("depth encoding `{other}` is not supported (16UC1 in mm, 32FC1 in m)"),
            ))
        }
    }
    if data.iter().all(|d| d.is_nan()) {
        return Err(SceneError::AllZeroDepth {
            topic: topic.into(),
            index,
        });
    }
    Ok(DepthImage {
        width: img.width,
        height: img.height,
        data,
    })
}

pub fn decode_labels(
    img: &RawImage,
    topic: &str,
    index: usize,
    camera: &PinholeCamera,
) -> Result<LabelImage, SceneError> {
    same_size(img, camera, topic, index)?;
    if img.encoding != "mono16" && img.encoding != "16UC1" {
        return Err(image_error(
            topic,
            index,
            "encoding",
            format!(
                "label image encoding `{}` must be mono16 or 16UC1",
                img.encoding
            ),
        ));
    }
    let mut data = Vec::with_capacity(img.width as usize * img.height as usize);
    for row in rows(img, 2, topic, index)? {
        data.extend(row.chunks_exact(2).map(|px| u16_at(px, img.big_endian)));
    }
    Ok(LabelImage {
        width: img.width,
        height: img.height,
        data,
    })
}
