//! Where object and part masks come from: the `--segmenter` choice.
//!
//! `auto` takes a recording's label topic and segments geometrically
//! without one, `geometric`, `onnx:MODEL.onnx` and `sam:ENCODER,DECODER`
//! ignore recorded labels, `recorded` never segments. In a build without
//! the `onnx` feature, `onnx:…` and `sam:…` are refused when parsed, with
//! an error saying so. A learned segmenter carries its model
//! ([`ModelHandle`]): loaded on first use, kept by every clone.

use crate::perception::learned::{self, LearnedOptions, ModelHandle, ModelSpec};
use crate::perception::segment::{self, SegmentOptions, Segmented};
use crate::perception::{arm::Capsule, PerceptionOptions};
use crate::scene::error::SceneError;
use crate::sensor::observation::Observation;
use std::path::PathBuf;

/// Where object and part masks come from.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Segmenter {
    /// The recorded label topic; geometric segmentation without one.
    Auto,
    /// Geometric segmentation; recorded labels are ignored.
    Geometric,
    /// Only the recorded label topic; without one the scene has no objects.
    Recorded,
    /// The masks of a model (feature `onnx`); recorded labels are ignored.
    Learned(ModelHandle),
}

const CHOICES: &str = "auto, geometric, recorded, onnx:MODEL.onnx, sam:ENCODER.onnx,DECODER.onnx";

impl Segmenter {
    /// Parses `auto`, `geometric`, `recorded`, `onnx:MODEL.onnx` or
    /// `sam:ENCODER.onnx,DECODER.onnx`.
    pub fn parse(text: &str) -> Result<Segmenter, String> {
        let spec = match text {
            "auto" => return Ok(Segmenter::Auto),
            "geometric" => return Ok(Segmenter::Geometric),
            "recorded" => return Ok(Segmenter::Recorded),
            _ => {
                if let Some(path) = text.strip_prefix("onnx:") {
                    if path.is_empty() {
                        return Err("`onnx:` needs a model path: onnx:MODEL.onnx".into());
                    }
                    ModelSpec::Onnx(PathBuf::from(path))
                } else if let Some(files) = text.strip_prefix("sam:") {
                    match files.split_once(',') {
                        Some((e, d)) if !e.trim().is_empty() && !d.trim().is_empty() => {
                            ModelSpec::Sam {
                                encoder: PathBuf::from(e.trim()),
                                decoder: PathBuf::from(d.trim()),
                            }
                        }
                        _ => {
                            return Err(format!(
                                "`{text}`: SAM needs its two files: sam:ENCODER.onnx,DECODER.onnx"
                            ))
                        }
                    }
                } else {
                    return Err(format!("`{text}` is not a segmenter ({CHOICES})"));
                }
            }
        };
        if !learned::AVAILABLE {
            return Err(learned::unavailable_text(&spec));
        }
        Ok(Segmenter::Learned(ModelHandle::new(spec)))
    }

    /// The segmenter of the ONNX model at `path`.
    pub fn onnx(path: impl Into<PathBuf>) -> Segmenter {
        Segmenter::Learned(ModelHandle::new(ModelSpec::Onnx(path.into())))
    }

    /// True when recorded labels are ignored.
    pub fn ignores_recorded(&self) -> bool {
        matches!(self, Segmenter::Geometric | Segmenter::Learned(_))
    }

    /// Segments `obs` this way (geometrically unless a model is given),
    /// with a few words on how, for the warning that reports it.
    pub fn segment(
        &self,
        obs: &Observation,
        capsules: &[Capsule],
        geometric: &SegmentOptions,
        learned_opts: &LearnedOptions,
        perception: &PerceptionOptions,
    ) -> Result<(Segmented, String), SceneError> {
        Ok(match self {
            Segmenter::Learned(model) => {
                let (seg, info) =
                    learned::segment(obs, capsules, model, learned_opts, geometric, perception)?;
                let load = if info.load_seconds > 0.0 {
                    format!(", loaded in {:.2} s", info.load_seconds)
                } else {
                    String::new()
                };
                (
                    seg,
                    format!(
                        "segmented by the {} {} ({:.3} s per image{load})",
                        info.format, model.spec, info.seconds_per_image
                    ),
                )
            }
            _ => (
                segment::segment(obs, capsules, geometric, perception)?,
                "segmented geometrically".into(),
            ),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_segmenters_parse_and_others_are_refused() {
        assert_eq!(Segmenter::parse("auto"), Ok(Segmenter::Auto));
        assert_eq!(Segmenter::parse("geometric"), Ok(Segmenter::Geometric));
        assert_eq!(Segmenter::parse("recorded"), Ok(Segmenter::Recorded));
        assert!(Segmenter::parse("sam")
            .unwrap_err()
            .contains("onnx:MODEL.onnx"));
        assert!(Segmenter::parse("onnx:")
            .unwrap_err()
            .contains("model path"));
        assert!(Segmenter::parse("sam:enc.onnx")
            .unwrap_err()
            .contains("sam:ENCODER.onnx,DECODER.onnx"));
        let onnx = Segmenter::parse("onnx:dir/m.onnx");
        let sam = Segmenter::parse("sam:e.onnx, d.onnx");
        if learned::AVAILABLE {
            assert_eq!(onnx, Ok(Segmenter::onnx("dir/m.onnx")));
            assert!(onnx.is_ok_and(|s| s.ignores_recorded()));
            let Ok(Segmenter::Learned(h)) = sam else {
                panic!("{sam:?}")
            };
            assert_eq!(
                h.spec,
                ModelSpec::Sam {
                    encoder: "e.onnx".into(),
                    decoder: "d.onnx".into()
                }
            );
        } else {
            let e = onnx.unwrap_err();
            assert!(
                e.contains("`onnx` feature") && e.contains("dir/m.onnx"),
                "{e}"
            );
            let e = sam.unwrap_err();
            assert!(
                e.contains("`onnx` feature") && e.contains("sam:e.onnx,d.onnx"),
                "{e}"
            );
        }
        assert!(!Segmenter::Auto.ignores_recorded() && Segmenter::Geometric.ignores_recorded());
    }
}
