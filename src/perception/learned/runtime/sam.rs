//! SAM's two-file ONNX export through tract: the image encoder once per
//! camera, the prompt decoder (segment-anything's `export_onnx_model.py`)
//! once per grid point, each optimised once for its shapes. Masks come
//! from the decoder's `low_res_masks` (upsampled by copac as SAM's
//! `postprocess_masks`), so its `masks` output, whose size depends on
//! `orig_im_size`, is never computed.

use super::{error_at, f32_output, guarded, shape_of, Graph, Plan};
use crate::perception::learned::sam::{self as amg, Upsampler};
use crate::perception::learned::{LearnedOptions, ViewMasks};
use crate::scene::error::SceneError;
use crate::sensor::observation::CameraView;
use std::path::{Path, PathBuf};
use std::time::Instant;
use tract_onnx::prelude::*;

/// The encoder side of SAM with a symbolic input size, px.
pub const DEFAULT_SIZE: usize = 1024;

/// The decoder's inputs, in the export's order.
const DECODER_INPUTS: [&str; 6] = [
    "image_embeddings",
    "point_coords",
    "point_labels",
    "mask_input",
    "has_mask_input",
    "orig_im_size",
];

pub struct Model {
    encoder_path: PathBuf,
    decoder_path: PathBuf,
    encoder: Plan,
    decoder: Plan,
    /// The encoder's input side, px.
    size: usize,
    /// The embeddings' shape [1, C, h, w].
    embeddings: [usize; 4],
    /// Per decoder input (graph order), its index in [`DECODER_INPUTS`].
    order: Vec<usize>,
    /// The decoder's mask count and low-res size.
    masks: usize,
    low_w: usize,
    low_h: usize,
}

fn expected_encoder() -> &'static str {
    "a SAM image encoder has one input f32 [1, 3, S, S] (RGB normalised by SAM's pixel mean and std) and one output, the image embeddings [1, C, h, w]"
}

impl Model {
    pub fn load(
        encoder: &Path,
        decoder: &Path,
        opts: &LearnedOptions,
    ) -> Result<Model, SceneError> {
        let eg = Graph::read(encoder)?;
        let dg = Graph::read(decoder)?;
        let eerr = |d: String| error_at(encoder, d);
        let derr = |d: String| error_at(decoder, d);
        if eg.input("image_embeddings").is_some() {
            return Err(eerr(format!(
                "is a prompt decoder ({}), given as the encoder: the order is sam:ENCODER.onnx,DECODER.onnx",
                eg.describe()
            )));
        }
        if eg.inputs.len() != 1 || eg.outputs.len() != 1 {
            return Err(eerr(format!(
                "has {} inputs and {} outputs ({}); {}",
                eg.inputs.len(),
                eg.outputs.len(),
                eg.describe(),
                expected_encoder()
            )));
        }
        let dims = eg.input_dims(0).unwrap_or_default();
        let dim = |i: usize| dims.get(i).copied().flatten();
        let side = match (dim(2), dim(3)) {
            (Some(h), Some(w)) if h == w && h > 0 => h as usize,
            (None, None) => opts.image_size.unwrap_or(DEFAULT_SIZE),
            _ => {
                return Err(eerr(format!(
                    "input is not square ({}); {}",
                    eg.describe(),
                    expected_encoder()
                )))
            }
        };
        if dims.len() != 4 || dim(0).is_some_and(|b| b != 1) || dim(1).is_some_and(|c| c != 3) {
            return Err(eerr(format!("{}; {}", eg.describe(), expected_encoder())));
        }
        let fact: InferenceFact = f32::fact([1, 3, side, side]).into();
        let typed = guarded(|| eg.graph.clone().with_input_fact(0, fact)?.into_optimized())
            .map_err(|e| eerr(format!("cannot be run on [1, 3, {side}, {side}]: {e}")))?;
        let embeddings = match typed.output_fact(0).ok().and_then(shape_of).as_deref() {
            Some(&[1, c, h, w]) => [1, c, h, w],
            other => {
                return Err(eerr(format!(
                    "output `{}` is {other:?}; {}",
                    eg.outputs[0],
                    expected_encoder()
                )))
            }
        };
        let encoder_plan = guarded(|| typed.into_runnable())
            .map_err(|e| eerr(format!("cannot be prepared: {e}")))?;

        let missing: Vec<&str> = DECODER_INPUTS
            .iter()
            .filter(|n| dg.input(n).is_none())
            .copied()
            .collect();
        let outputs_missing: Vec<&str> = ["iou_predictions", "low_res_masks"]
            .into_iter()
            .filter(|n| !dg.outputs.iter().any(|o| o == n))
            .collect();
        if !missing.is_empty() || !outputs_missing.is_empty() || dg.inputs.len() != 6 {
            return Err(derr(format!(
                "is not a SAM prompt decoder ({}; missing {}): segment-anything's export_onnx_model.py gives inputs {} and outputs masks, iou_predictions, low_res_masks",
                dg.describe(),
                missing
                    .iter()
                    .chain(&outputs_missing)
                    .map(|n| format!("`{n}`"))
                    .collect::<Vec<_>>()
                    .join(", "),
                DECODER_INPUTS.join(", ")
            )));
        }
        let [_, c, eh, ew] = embeddings;
        let facts: [Vec<usize>; 6] = [
            vec![1, c, eh, ew],
            vec![1, 2, 2],
            vec![1, 2],
            vec![1, 1, 4 * eh, 4 * ew],
            vec![1],
            vec![2],
        ];
        let order: Vec<usize> = dg
            .inputs
            .iter()
            .map(|n| DECODER_INPUTS.iter().position(|d| d == n).unwrap_or(0))
            .collect();
        let typed = guarded(|| {
            let mut m = dg.graph.clone();
            for (i, &k) in order.iter().enumerate() {
                m = m.with_input_fact(i, f32::fact(facts[k].clone()).into())?;
            }
            m.with_output_names(["iou_predictions", "low_res_masks"])?
                .into_optimized()
        })
        .map_err(|e| {
            derr(format!(
                "cannot be run with image embeddings [1, {c}, {eh}, {ew}] and one point prompt: {e}"
            ))
        })?;
        let iou = typed.output_fact(0).ok().and_then(shape_of);
        let low = typed.output_fact(1).ok().and_then(shape_of);
        let (masks, low_h, low_w) = match (iou.as_deref(), low.as_deref()) {
            (Some(&[1, m]), Some(&[1, n, lh, lw])) if m == n && m > 0 => (m, lh, lw),
            _ => {
                return Err(derr(format!(
                    "outputs iou_predictions {iou:?} and low_res_masks {low:?}: [1, M] and [1, M, h, w] expected"
                )))
            }
        };
        let decoder_plan = guarded(|| typed.into_runnable())
            .map_err(|e| derr(format!("cannot be prepared: {e}")))?;
        Ok(Model {
            encoder_path: encoder.to_path_buf(),
            decoder_path: decoder.to_path_buf(),
            encoder: encoder_plan,
            decoder: decoder_plan,
            size: side,
            embeddings,
            order,
            masks,
            low_w,
            low_h,
        })
    }

    /// The automatic masks of one camera, at its resolution.
    pub fn masks(
        &mut self,
        view: &CameraView,
        opts: &LearnedOptions,
        progress: &dyn Fn(&str),
    ) -> Result<ViewMasks, SceneError> {
        let cam = &view.camera;
        let (cw, ch) = (cam.width as usize, cam.height as usize);
        let eerr = |d: String| error_at(&self.encoder_path, d);
        let derr = |d: String| error_at(&self.decoder_path, d);
        let rgb = view.rgb.as_ref().ok_or_else(|| {
            eerr(format!(
                "camera `{}` has no colour image to run on",
                cam.name
            ))
        })?;
        let s = self.size;
        let input = Tensor::from_shape(&[1, 3, s, s], &amg::encoder_input(rgb, s))
            .map_err(|e| eerr(format!("input tensor: {e}")))?;
        let out = guarded(|| self.encoder.run(tvec!(input.into_tvalue())))
            .map_err(|e| eerr(format!("failed on camera `{}`: {e}", cam.name)))?;
        let embeddings = out
            .into_iter()
            .next()
            .ok_or_else(|| eerr("no output".into()))?;
        let [_, _, eh, ew] = self.embeddings;
        let constant = |shape: &[usize], data: &[f32]| -> Result<TValue, SceneError> {
            Tensor::from_shape(shape, data)
                .map(|t| t.into_tvalue())
                .map_err(|e| derr(format!("input tensor: {e}")))
        };
        let mask_input = constant(&[1, 1, 4 * eh, 4 * ew], &vec![0.0; 16 * eh * ew])?;
        let has_mask = constant(&[1], &[0.0])?;
        let orig = constant(&[2], &[ch as f32, cw as f32])?;
        let labels = constant(&[1, 2], &[1.0, -1.0])?;
        let up = Upsampler::new(self.low_w, self.low_h, s, cw, ch);
        let grid = amg::point_grid(opts.points_per_side);
        let clock = Instant::now();
        let mut reported = 0.0;
        let mut cands = Vec::new();
        for (n, p) in grid.iter().enumerate() {
            let [x, y] = amg::prompt(*p, cw, ch, s);
            let coords = constant(&[1, 2, 2], &[x, y, 0.0, 0.0])?;
            let by_name = [
                embeddings.clone(),
                coords,
                labels.clone(),
                mask_input.clone(),
                has_mask.clone(),
                orig.clone(),
            ];
            let inputs: TVec<TValue> = self.order.iter().map(|&k| by_name[k].clone()).collect();
            let out = guarded(|| self.decoder.run(inputs))
                .map_err(|e| derr(format!("failed on camera `{}`, point {n}: {e}", cam.name)))?;
            let (_, ious) = f32_output(&out, 0).map_err(derr)?;
            let (_, low) = f32_output(&out, 1).map_err(derr)?;
            if ious.len() != self.masks || low.len() != self.masks * self.low_w * self.low_h {
                return Err(derr(format!(
                    "gave {} scores and {} mask values for {} masks of {}×{}",
                    ious.len(),
                    low.len(),
                    self.masks,
                    self.low_w,
                    self.low_h
                )));
            }
            cands.extend(amg::candidates(&low, &ious, &up, cw, opts));
            let t = clock.elapsed().as_secs_f64();
            if t - reported >= 5.0 {
                reported = t;
                progress(&format!(
                    "SAM on camera `{}`: {}/{} prompts, {t:.1} s",
                    cam.name,
                    n + 1,
                    grid.len()
                ));
            }
        }
        Ok(ViewMasks {
            width: cam.width,
            height: cam.height,
            masks: amg::finish(cands, cw, ch, opts),
            scores: None,
        })
    }
}
