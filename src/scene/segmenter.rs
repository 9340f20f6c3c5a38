//! Where object and part masks come from: the `--segmenter` choice.
//!
//! `auto` takes a recording's label topic and segments geometrically
//! without one, `geometric` and `onnx:MODEL.onnx` ignore recorded labels,
//! `recorded` never segments. In a build without the `onnx` feature,
//! `onnx:…` is refused when parsed, with an error saying so.

use crate::scene::error::SceneError;
use crate::scene::learned::{self, LearnedOptions};
use crate::scene::observation::Observation;
use crate::scene::perception::{arm::Capsule, PerceptionOptions};
use crate::scene::segment::{self, SegmentOptions, Segmented};
use std::path::{Path, PathBuf};

/// Where object and part masks come from.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Segmenter {
    /// The recorded label topic; geometric segmentation without one.
    Auto,
    /// Geometric segmentation; recorded labels are ignored.
    Geometric,
    /// Only the recorded label topic; without one the scene has no objects.
    Recorded,
    /// The masks of this ONNX model (feature `onnx`); recorded labels are
    /// ignored.
    Onnx(PathBuf),
}

impl Segmenter {
    /// Parses `auto`, `geometric`, `recorded` or `onnx:MODEL.onnx`.
    pub fn parse(text: &str) -> Result<Segmenter, String> {
        match text {
            "auto" => Ok(Segmenter::Auto),
            "geometric" => Ok(Segmenter::Geometric),
            "recorded" => Ok(Segmenter::Recorded),
            _ => match text.strip_prefix("onnx:") {
                Some("") => Err("`onnx:` needs a model path: onnx:MODEL.onnx".into()),
                Some(path) if !learned::AVAILABLE => {
                    Err(learned::unavailable_text(Path::new(path)))
                }
                Some(path) => Ok(Segmenter::Onnx(PathBuf::from(path))),
                None => Err(format!(
                    "`{text}` is not a segmenter (auto, geometric, recorded, onnx:MODEL.onnx)"
                )),
            },
        }
    }

    /// True when recorded labels are ignored.
    pub fn ignores_recorded(&self) -> bool {
        matches!(self, Segmenter::Geometric | Segmenter::Onnx(_))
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
            Segmenter::Onnx(model) => (
                learned::segment(obs, capsules, model, learned_opts, geometric, perception)?,
                format!("segmented by the model {}", model.display()),
            ),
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
    fn the_four_segmenters_parse_and_others_are_refused() {
        assert_eq!(Segmenter::parse("auto"), Ok(Segmenter::Auto));
        assert_eq!(Segmenter::parse("geometric"), Ok(Segmenter::Geometric));
        assert_eq!(Segmenter::parse("recorded"), Ok(Segmenter::Recorded));
        assert!(Segmenter::parse("sam")
            .unwrap_err()
            .contains("onnx:MODEL.onnx"));
        assert!(Segmenter::parse("onnx:")
            .unwrap_err()
            .contains("model path"));
        let onnx = Segmenter::parse("onnx:dir/m.onnx");
        if learned::AVAILABLE {
            assert_eq!(onnx, Ok(Segmenter::Onnx(PathBuf::from("dir/m.onnx"))));
            assert!(onnx.is_ok_and(|s| s.ignores_recorded()));
        } else {
            let e = onnx.unwrap_err();
            assert!(
                e.contains("`onnx` feature") && e.contains("dir/m.onnx"),
                "{e}"
            );
        }
        assert!(!Segmenter::Auto.ignores_recorded() && Segmenter::Geometric.ignores_recorded());
    }
}
