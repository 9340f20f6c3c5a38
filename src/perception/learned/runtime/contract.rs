//! copac's own mask-model contract ([`crate::perception::learned`]): one input
//! f32 `[1, 3, H, W]`, outputs `masks` and optionally `scores`.
//!
//! A model with a symbolic H×W is optimised once per camera resolution
//! (usually once); a fixed-size model once.

use super::{error_at, f32_output, guarded, Graph, Plan, FORMATS};
use crate::perception::learned::{resample, ViewMasks};
use crate::scene::error::SceneError;
use crate::sensor::observation::CameraView;
use std::collections::HashMap;
use std::path::{Path, PathBuf};
use tract_onnx::prelude::*;
use tract_onnx::tract_hir::infer::Factoid;

/// What the contract says, for error messages.
const CONTRACT: &str = "the contract is one input f32 [1, 3, H, W] (RGB, 0-1) and outputs masks [1, N, h, w] (logits) and optionally scores [1, N]";

/// A loaded model and its plans per input size.
pub struct Model {
    path: PathBuf,
    graph: InferenceModel,
    input: String,
    /// The model's fixed input (width, height), if not symbolic.
    fixed: Option<(usize, usize)>,
    /// Output index of the masks and of the scores.
    masks: usize,
    scores: Option<usize>,
    output_names: Vec<String>,
    plans: HashMap<(usize, usize), Plan>,
}

impl Model {
    fn error(&self, detail: String) -> SceneError {
        error_at(&self.path, detail)
    }

    /// The model of `g` (one input, checked: `fixed` is its size).
    pub fn new(path: &Path, g: Graph, fixed: Option<(usize, usize)>) -> Result<Model, SceneError> {
        let err = |d: String| error_at(path, d);
        let output_names = g.outputs.clone();
        if output_names.is_empty() || output_names.len() > 2 {
            return Err(err(format!(
                "has {} outputs ({}); {FORMATS}",
                output_names.len(),
                g.describe()
            )));
        }
        let named = |n: &[&str]| output_names.iter().position(|o| n.contains(&o.as_str()));
        let masks = named(&["masks"]).unwrap_or(0);
        let scores = named(&["scores", "iou_predictions"])
            .filter(|&s| s != masks)
            .or_else(|| (output_names.len() == 2).then_some(1 - masks));
        let mut model = Model {
            path: path.to_path_buf(),
            graph: g.graph,
            input: g.inputs[0].clone(),
            fixed,
            masks,
            scores,
            output_names,
            plans: HashMap::new(),
        };
        if let Some((w, h)) = fixed {
            model.plan(w, h)?;
        }
        Ok(model)
    }

    /// The runnable model for a `w`×`h` input, optimised on first use.
    fn plan(&mut self, w: usize, h: usize) -> Result<&Plan, SceneError> {
        if !self.plans.contains_key(&(w, h)) {
            let fact: InferenceFact = f32::fact([1, 3, h, w]).into();
            let typed = guarded(|| {
                self.graph
                    .clone()
                    .with_input_fact(0, fact)?
                    .into_optimized()
            })
            .map_err(|e| {
                self.error(format!(
                    "cannot be run on input `{}` of [1, 3, {h}, {w}]: {e}",
                    self.input
                ))
            })?;
            let rank = |i: usize| typed.output_fact(i).map(|f| f.rank()).unwrap_or(0);
            let (mr, sr) = (rank(self.masks), self.scores.map(rank));
            if !(mr == 3 || mr == 4) || sr.is_some_and(|r| !(r == 1 || r == 2)) {
                return Err(self.error(format!(
                    "output `{}` has rank {mr}{}: it fits no format; {FORMATS}",
                    self.output_names[self.masks],
                    match (self.scores, sr) {
                        (Some(s), Some(r)) =>
                            format!(", output `{}` rank {r}", self.output_names[s]),
                        _ => String::new(),
                    }
                )));
            }
            let plan = guarded(|| typed.into_runnable())
                .map_err(|e| self.error(format!("cannot be prepared: {e}")))?;
            self.plans.insert((w, h), plan);
        }
        self.plans
            .get(&(w, h))
            .ok_or_else(|| self.error("no plan".into()))
    }

    /// The model's masks for one camera, at the camera's resolution.
    pub fn masks(&mut self, view: &CameraView) -> Result<ViewMasks, SceneError> {
        let cam = &view.camera;
        let (cw, ch) = (cam.width as usize, cam.height as usize);
        let rgb = view.rgb.as_ref().ok_or_else(|| {
            self.error(format!(
                "camera `{}` has no colour image to run on",
                cam.name
            ))
        })?;
        let (w, h) = self.fixed.unwrap_or((cw, ch));
        let planes = resample::rgb_planes(rgb, w, h);
        let input = Tensor::from_shape(&[1, 3, h, w], &planes)
            .map_err(|e| self.error(format!("input tensor: {e}")))?;
        let outputs = {
            let plan = self.plan(w, h)?;
            guarded(|| plan.run(tvec!(input.into_tvalue())))
        }
        .map_err(|e| self.error(format!("failed on camera `{}`: {e}", cam.name)))?;
        let f32s = |i: usize| f32_output(&outputs, i);
        let name = |i: usize| self.output_names[i].clone();
        let (shape, data) = f32s(self.masks).map_err(|e| self.error(e))?;
        let (n, mh, mw) = match shape.as_slice() {
            [1, n, mh, mw] | [n, mh, mw] => (*n, *mh, *mw),
            _ => {
                return Err(self.error(format!(
                    "output `{}` is {shape:?} on camera `{}`; {CONTRACT}",
                    name(self.masks),
                    cam.name
                )))
            }
        };
        let scores = match self.scores {
            None => None,
            Some(s) => {
                let (sshape, sdata) = f32s(s).map_err(|e| self.error(e))?;
                let fits = matches!(sshape.as_slice(), [1, k] | [k] if *k == n);
                if !fits {
                    return Err(self.error(format!(
                        "output `{}` is {sshape:?} for {n} masks (`{}` {shape:?}); {CONTRACT}",
                        name(s),
                        name(self.masks)
                    )));
                }
                Some(sdata)
            }
        };
        let plane = mh * mw;
        let masks = (0..n)
            .map(|k| {
                resample::bilinear(&data[k * plane..(k + 1) * plane], mw, mh, cw, ch)
                    .into_iter()
                    .map(|v| v > 0.0)
                    .collect()
            })
            .collect();
        Ok(ViewMasks {
            width: cam.width,
            height: cam.height,
            masks,
            scores,
        })
    }
}

/// The fixed (width, height) of the input, if any; an error if the input
/// cannot be an f32 [1, 3, H, W] image.
pub fn check_input(graph: &InferenceModel, name: &str) -> Result<Option<(usize, usize)>, String> {
    let fact = graph.input_fact(0).map_err(|e| e.to_string())?;
    if let Some(dt) = fact.datum_type.concretize() {
        if dt != f32::datum_type() {
            return Err(format!("input `{name}` is {dt:?}, not f32"));
        }
    }
    let rank = fact.shape.rank().concretize();
    if rank.is_some_and(|r| r != 4) {
        return Err(format!(
            "input `{name}` has rank {}, not 4",
            rank.unwrap_or(0)
        ));
    }
    let dims: Vec<Option<i64>> = fact
        .shape
        .dims()
        .map(|d| d.concretize().and_then(|d| d.to_i64().ok()))
        .collect();
    let dim = |i: usize| dims.get(i).copied().flatten();
    if dim(0).is_some_and(|b| b != 1) || dim(1).is_some_and(|c| c != 3) {
        let show = |d: Option<i64>| d.map_or("?".into(), |d| d.to_string());
        return Err(format!(
            "input `{name}` is [{}, {}, …]: batch 1 and 3 channels (RGB) expected",
            show(dim(0)),
            show(dim(1))
        ));
    }
    match (dim(2), dim(3)) {
        (Some(h), Some(w)) if h > 0 && w > 0 => Ok(Some((w as usize, h as usize))),
        (None, None) => Ok(None),
        (h, w) => Err(format!(
            "input `{name}` has H = {h:?}, W = {w:?}: both fixed (> 0) or both symbolic"
        )),
    }
}
