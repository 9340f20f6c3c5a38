//! A learned segmenter's model: which files, loaded on first use and kept
//! for the whole run. The handle is part of the [`Segmenter`] value the
//! caller passes down (clones share the loaded model), so every camera of
//! a recording and every later perception of the same run (the rounds of
//! `copac run`, several recordings of a bench) reuse one load.
//!
//! [`Segmenter`]: crate::perception::segmenter::Segmenter

#[cfg(feature = "onnx")]
use super::runtime;
use super::{LearnedOptions, ViewMasks};
use crate::scene::error::SceneError;
use crate::sensor::observation::Observation;
use std::path::PathBuf;
use std::sync::{Arc, Mutex};
#[cfg(feature = "onnx")]
use std::time::Instant;

/// The model files.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum ModelSpec {
    /// `onnx:MODEL`: a YOLOv8-seg export or a mask model.
    Onnx(PathBuf),
    /// `sam:ENCODER,DECODER`.
    Sam { encoder: PathBuf, decoder: PathBuf },
}

impl std::fmt::Display for ModelSpec {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            ModelSpec::Onnx(p) => write!(f, "onnx:{}", p.display()),
            ModelSpec::Sam { encoder, decoder } => {
                write!(f, "sam:{},{}", encoder.display(), decoder.display())
            }
        }
    }
}

/// Where progress lines of a long model run go (the CLI prints them).
pub type Progress = Arc<dyn Fn(&str) + Send + Sync>;

#[derive(Default)]
struct Slot {
    /// The model and the `image_size` it was prepared for.
    #[cfg(feature = "onnx")]
    loaded: Option<(Option<usize>, runtime::Loaded)>,
    loads: usize,
}

/// A model, loaded once and shared by its clones.
#[derive(Clone)]
pub struct ModelHandle {
    pub spec: ModelSpec,
    slot: Arc<Mutex<Slot>>,
    progress: Option<Progress>,
}

impl PartialEq for ModelHandle {
    fn eq(&self, other: &Self) -> bool {
        self.spec == other.spec
    }
}

impl Eq for ModelHandle {}

impl std::fmt::Debug for ModelHandle {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "ModelHandle({})", self.spec)
    }
}

/// What one run of the model did, for the report.
#[derive(Clone, Debug, PartialEq)]
pub struct RunInfo {
    /// The format recognised (YOLOv8-seg, SAM, mask model).
    pub format: String,
    /// Seconds spent loading (0 when already loaded).
    pub load_seconds: f64,
    /// Seconds per camera image, mean over the cameras.
    pub seconds_per_image: f64,
}

impl ModelHandle {
    pub fn new(spec: ModelSpec) -> ModelHandle {
        ModelHandle {
            spec,
            slot: Arc::default(),
            progress: None,
        }
    }

    /// This handle with a sink for progress lines.
    pub fn with_progress(mut self, progress: Progress) -> ModelHandle {
        self.progress = Some(progress);
        self
    }

    /// How many times the model was loaded (once per run).
    pub fn loads(&self) -> usize {
        self.slot
            .lock()
            .map_or_else(|e| e.into_inner().loads, |s| s.loads)
    }

    #[cfg_attr(not(feature = "onnx"), allow(dead_code))]
    fn say(&self, line: &str) {
        if let Some(p) = &self.progress {
            p(line);
        }
    }

    /// The model's masks for every view of `obs`, loading it first if this
    /// run has not yet.
    #[cfg(feature = "onnx")]
    pub fn run(
        &self,
        obs: &Observation,
        opts: &LearnedOptions,
    ) -> Result<(Vec<ViewMasks>, RunInfo), SceneError> {
        let mut slot = self.slot.lock().unwrap_or_else(|e| e.into_inner());
        let clock = Instant::now();
        let fresh = !matches!(&slot.loaded, Some((size, _)) if *size == opts.image_size);
        if fresh {
            slot.loaded = None;
            let loaded = match &self.spec {
                ModelSpec::Onnx(path) => runtime::load_onnx(path, opts)?,
                ModelSpec::Sam { encoder, decoder } => runtime::load_sam(encoder, decoder, opts)?,
            };
            slot.loads += 1;
            slot.loaded = Some((opts.image_size, loaded));
        }
        let load_seconds = if fresh {
            clock.elapsed().as_secs_f64()
        } else {
            0.0
        };
        let Some((_, model)) = slot.loaded.as_mut() else {
            return Err(super::unavailable(&self.spec));
        };
        let format = model.format().to_string();
        let say = |line: &str| self.say(line);
        let clock = Instant::now();
        let mut masks = Vec::with_capacity(obs.views.len());
        for v in &obs.views {
            let t = Instant::now();
            masks.push(model.masks(v, opts, &say)?);
            let s = t.elapsed().as_secs_f64();
            if s > 1.0 {
                say(&format!(
                    "{format} {}: camera `{}` in {s:.1} s",
                    self.spec, v.camera.name
                ));
            }
        }
        let seconds_per_image = clock.elapsed().as_secs_f64() / obs.views.len().max(1) as f64;
        Ok((
            masks,
            RunInfo {
                format,
                load_seconds,
                seconds_per_image,
            },
        ))
    }

    /// Without the `onnx` feature: the error saying so.
    #[cfg(not(feature = "onnx"))]
    pub fn run(
        &self,
        _: &Observation,
        _: &LearnedOptions,
    ) -> Result<(Vec<ViewMasks>, RunInfo), SceneError> {
        Err(super::unavailable(&self.spec))
    }
}
