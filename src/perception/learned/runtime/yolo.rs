//! A YOLOv8-seg / FastSAM export through tract: recognised by its two
//! outputs (a `[1, 4 + classes + k, anchors]` head and `[1, k, h, w]`
//! prototypes, in either order), optimised once for its input size, run
//! on each camera's letterboxed image, decoded by
//! [`crate::perception::learned::yolo`].

use super::{error_at, f32_output, guarded, shape_of, Graph, Plan};
use crate::perception::learned::yolo::{self as layout, Letterbox};
use crate::perception::learned::{LearnedOptions, ViewMasks};
use crate::scene::error::SceneError;
use crate::sensor::observation::CameraView;
use std::path::{Path, PathBuf};
use tract_onnx::prelude::*;

/// The input side of a YOLO export with a symbolic size, px.
pub const DEFAULT_SIZE: usize = 640;

pub struct Model {
    path: PathBuf,
    plan: Plan,
    /// The input's (width, height).
    size: (usize, usize),
    /// Output indices of the head and the prototypes.
    head: usize,
    protos: usize,
    /// Head channels (4 + classes + k) and anchors.
    channels: usize,
    anchors: usize,
    /// Prototypes: k planes of pw×ph.
    k: usize,
    pw: usize,
    ph: usize,
}

impl Model {
    /// The model of `g` if its outputs have the YOLOv8-seg layout.
    pub fn recognise(
        path: &Path,
        g: &Graph,
        fixed: Option<(usize, usize)>,
        opts: &LearnedOptions,
    ) -> Result<Option<Model>, SceneError> {
        if g.outputs.len() != 2 {
            return Ok(None);
        }
        let side = opts.image_size.unwrap_or(DEFAULT_SIZE);
        let (w, h) = fixed.unwrap_or((side, side));
        let fact: InferenceFact = f32::fact([1, 3, h, w]).into();
        let err = |d: String| error_at(path, d);
        let typed = guarded(|| {
            g.graph
                .clone()
                .with_input_fact(0, fact.clone())?
                .into_typed()
        })
        .map_err(|e| {
            err(format!(
                "cannot be run on input `{}` of [1, 3, {h}, {w}]: {e}",
                g.inputs[0]
            ))
        })?;
        let shapes: Vec<Option<Vec<usize>>> = (0..2)
            .map(|i| typed.output_fact(i).ok().and_then(shape_of))
            .collect();
        let (head, protos) = match (&shapes[0], &shapes[1]) {
            (Some(a), Some(b)) if a.len() == 3 && b.len() == 4 => (0, 1),
            (Some(a), Some(b)) if a.len() == 4 && b.len() == 3 => (1, 0),
            _ => return Ok(None),
        };
        let (hs, ps) = (
            shapes[head].clone().unwrap_or_default(),
            shapes[protos].clone().unwrap_or_default(),
        );
        let (channels, anchors, k) = (hs[1], hs[2], ps[1]);
        if hs[0] != 1 || ps[0] != 1 || k == 0 || channels <= 4 + k {
            return Ok(None);
        }
        let plan = guarded(|| {
            g.graph
                .clone()
                .with_input_fact(0, fact)?
                .into_optimized()?
                .into_runnable()
        })
        .map_err(|e| err(format!("cannot be prepared: {e}")))?;
        Ok(Some(Model {
            path: path.to_path_buf(),
            plan,
            size: (w, h),
            head,
            protos,
            channels,
            anchors,
            k,
            pw: ps[3],
            ph: ps[2],
        }))
    }

    /// The classes of the head.
    pub fn classes(&self) -> usize {
        self.channels - 4 - self.k
    }

    /// The masks of one camera, at its resolution (scores already applied:
    /// none are passed on).
    pub fn masks(
        &mut self,
        view: &CameraView,
        opts: &LearnedOptions,
    ) -> Result<ViewMasks, SceneError> {
        let cam = &view.camera;
        let err = |d: String| error_at(&self.path, d);
        let (cw, ch) = (cam.width as usize, cam.height as usize);
        let rgb = view.rgb.as_ref().ok_or_else(|| {
            err(format!(
                "camera `{}` has no colour image to run on",
                cam.name
            ))
        })?;
        let (w, h) = self.size;
        let lb = Letterbox::new(cw, ch, w, h);
        let input = Tensor::from_shape(&[1, 3, h, w], &lb.input(rgb))
            .map_err(|e| err(format!("input tensor: {e}")))?;
        let outputs = guarded(|| self.plan.run(tvec!(input.into_tvalue())))
            .map_err(|e| err(format!("failed on camera `{}`: {e}", cam.name)))?;
        let (hs, head) = f32_output(&outputs, self.head).map_err(err)?;
        let (ps, protos) = f32_output(&outputs, self.protos).map_err(err)?;
        if hs != [1, self.channels, self.anchors] || ps != [1, self.k, self.ph, self.pw] {
            return Err(err(format!(
                "outputs are {hs:?} and {ps:?} on camera `{}`, not [1, {}, {}] and [1, {}, {}, {}]",
                cam.name, self.channels, self.anchors, self.k, self.ph, self.pw
            )));
        }
        let dets = layout::detections(&head, self.channels, self.anchors, self.k, opts);
        let masks = layout::masks(&dets, &protos, self.pw, self.ph, &lb, cw, ch);
        Ok(ViewMasks {
            width: cam.width,
            height: cam.height,
            masks,
            scores: None,
        })
    }
}
