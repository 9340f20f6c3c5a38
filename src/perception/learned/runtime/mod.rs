//! The ONNX runtime side (feature `onnx`): models loaded with tract,
//! recognised by their tensors' names and shapes, run on each camera's
//! colour image.
//!
//! `onnx:MODEL` is a YOLOv8-seg export ([`yolo`]) when its outputs are a
//! `[1, 4 + classes + k, anchors]` head and `[1, k, h, w]` prototypes,
//! otherwise a mask model of copac's contract ([`contract`]); `sam:E,D` is
//! SAM's encoder and prompt decoder ([`sam`]). tract's own failures, and
//! a panic inside it on a malformed model, become errors naming the file,
//! the tensors found and the formats expected.

pub mod contract;
pub mod sam;
pub mod yolo;

use super::{LearnedOptions, ViewMasks};
use crate::scene::error::SceneError;
use crate::sensor::observation::CameraView;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::Path;
use tract_onnx::prelude::*;
use tract_onnx::tract_hir::infer::Factoid;

pub type Plan = TypedRunnableModel<TypedModel>;

/// The formats copac runs, for error messages.
pub const FORMATS: &str = "copac runs YOLOv8-seg / FastSAM exports (one input f32 [1, 3, H, W]; outputs [1, 4 + classes + k, anchors] and prototypes [1, k, h, w]), mask models (one input f32 [1, 3, H, W], RGB 0-1; outputs masks [1, N, h, w] logits and optionally scores [1, N]), and SAM's two files with --segmenter sam:ENCODER.onnx,DECODER.onnx (encoder: input [1, 3, S, S] normalised, output image embeddings [1, C, h, w]; decoder inputs image_embeddings, point_coords, point_labels, mask_input, has_mask_input, orig_im_size, outputs masks, iou_predictions, low_res_masks)";

/// A loaded model of one of the formats.
pub enum Loaded {
    Contract(contract::Model),
    Yolo(yolo::Model),
    Sam(sam::Model),
}

impl Loaded {
    /// The format's name, for messages.
    pub fn format(&self) -> &'static str {
        match self {
            Loaded::Contract(_) => "mask model",
            Loaded::Yolo(_) => "YOLOv8-seg",
            Loaded::Sam(_) => "SAM",
        }
    }

    /// The masks of one camera; `progress` hears about long runs.
    pub fn masks(
        &mut self,
        view: &CameraView,
        opts: &LearnedOptions,
        progress: &dyn Fn(&str),
    ) -> Result<ViewMasks, SceneError> {
        match self {
            Loaded::Contract(m) => m.masks(view),
            Loaded::Yolo(m) => m.masks(view, opts),
            Loaded::Sam(m) => m.masks(view, opts, progress),
        }
    }
}

/// Runs `f`, turning a tract error or a panic inside tract into text.
pub fn guarded<T>(f: impl FnOnce() -> TractResult<T>) -> Result<T, String> {
    match catch_unwind(AssertUnwindSafe(f)) {
        Ok(Ok(v)) => Ok(v),
        Ok(Err(e)) => Err(format!("{e:#}")),
        Err(panic) => Err(match panic.downcast_ref::<&str>() {
            Some(s) => format!("the runtime failed: {s}"),
            None => match panic.downcast_ref::<String>() {
                Some(s) => format!("the runtime failed: {s}"),
                None => "the runtime failed".into(),
            },
        }),
    }
}

pub fn error_at(path: &Path, detail: String) -> SceneError {
    SceneError::Segmentation {
        detail: format!("model {}: {detail}", path.display()),
    }
}

/// A graph's tensors, as read from the file.
pub struct Graph {
    pub graph: InferenceModel,
    pub inputs: Vec<String>,
    pub outputs: Vec<String>,
}

impl Graph {
    /// Reads the ONNX file at `path`.
    pub fn read(path: &Path) -> Result<Graph, SceneError> {
        std::fs::metadata(path).map_err(|source| SceneError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        let err = |d: String| error_at(path, d);
        let graph = guarded(|| tract_onnx::onnx().model_for_path(path))
            .map_err(|e| err(format!("is not a model tract can read: {e}")))?;
        let inputs = graph
            .input_outlets()
            .map_err(|e| err(e.to_string()))?
            .iter()
            .map(|o| graph.node(o.node).name.clone())
            .collect();
        let outputs = graph
            .output_outlets()
            .map_err(|e| err(e.to_string()))?
            .iter()
            .map(|o| {
                graph
                    .outlet_label(*o)
                    .unwrap_or(&graph.node(o.node).name)
                    .to_string()
            })
            .collect();
        Ok(Graph {
            graph,
            inputs,
            outputs,
        })
    }

    /// The declared dims of input `i` (None where symbolic or unknown).
    pub fn input_dims(&self, i: usize) -> Option<Vec<Option<i64>>> {
        let fact = self.graph.input_fact(i).ok()?;
        let rank = fact.shape.rank().concretize()?;
        let dims: Vec<Option<i64>> = fact
            .shape
            .dims()
            .map(|d| d.concretize().and_then(|d| d.to_i64().ok()))
            .collect();
        (dims.len() == rank as usize).then_some(dims)
    }

    /// The tensors found, for errors: inputs with declared shapes, outputs.
    pub fn describe(&self) -> String {
        let show = |d: &Option<i64>| d.map_or("?".to_string(), |d| d.to_string());
        let inputs: Vec<String> = (0..self.inputs.len())
            .map(|i| match self.input_dims(i) {
                Some(dims) => format!(
                    "`{}` [{}]",
                    self.inputs[i],
                    dims.iter().map(show).collect::<Vec<_>>().join(", ")
                ),
                None => format!("`{}`", self.inputs[i]),
            })
            .collect();
        let outputs: Vec<String> = self.outputs.iter().map(|o| format!("`{o}`")).collect();
        format!(
            "inputs {}; outputs {}",
            inputs.join(", "),
            outputs.join(", ")
        )
    }

    /// Index of the input named `name`.
    pub fn input(&self, name: &str) -> Option<usize> {
        self.inputs.iter().position(|n| n == name)
    }
}

/// The concrete shape of a typed fact, if it has one.
pub fn shape_of(fact: &TypedFact) -> Option<Vec<usize>> {
    fact.shape.as_concrete().map(|s| s.to_vec())
}

/// Output `i` of `outputs` as f32 values and its shape.
pub fn f32_output(outputs: &TVec<TValue>, i: usize) -> Result<(Vec<usize>, Vec<f32>), String> {
    let t = outputs
        .get(i)
        .ok_or_else(|| format!("output {i} missing"))?
        .cast_to::<f32>()
        .map_err(|e| format!("{e:#}"))?;
    let data = t.as_slice::<f32>().map_err(|e| format!("{e:#}"))?;
    Ok((t.shape().to_vec(), data.to_vec()))
}

/// Loads `onnx:MODEL`: a YOLOv8-seg export or a mask model.
pub fn load_onnx(path: &Path, opts: &LearnedOptions) -> Result<Loaded, SceneError> {
    let g = Graph::read(path)?;
    let err = |d: String| error_at(path, d);
    if g.input("image_embeddings").is_some() || g.outputs.iter().any(|o| o == "low_res_masks") {
        return Err(err(format!(
            "is a SAM prompt decoder ({}); run it with its encoder: --segmenter sam:ENCODER.onnx,{}",
            g.describe(),
            path.display()
        )));
    }
    if g.inputs.len() != 1 {
        return Err(err(format!(
            "has {} inputs ({}); {FORMATS}",
            g.inputs.len(),
            g.describe()
        )));
    }
    let fixed = contract::check_input(&g.graph, &g.inputs[0])
        .map_err(|e| err(format!("{e} ({}); {FORMATS}", g.describe())))?;
    if let Some(model) = yolo::Model::recognise(path, &g, fixed, opts)? {
        return Ok(Loaded::Yolo(model));
    }
    contract::Model::new(path, g, fixed).map(Loaded::Contract)
}

/// Loads `sam:ENCODER,DECODER`.
pub fn load_sam(
    encoder: &Path,
    decoder: &Path,
    opts: &LearnedOptions,
) -> Result<Loaded, SceneError> {
    sam::Model::load(encoder, decoder, opts).map(Loaded::Sam)
}
