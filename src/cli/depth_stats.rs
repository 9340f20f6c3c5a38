//! `copac scene depth-stats`: the table statistics of every camera of
//! recordings ([`crate::synth::depth_stats`] defines them), to compare a
//! real camera with the synthetic depth model.

use super::{CliError, CliResult};
use crate::perception::recording::{read_observation, Segmenter, SensorOptions};
use crate::sensor::mcap::reader::Recording;
use crate::synth::depth_stats::{table_stats, LAGS, OFF_PLANE};
use std::path::PathBuf;

/// Prints the statistics of every camera of `mcaps`, read with `options`
/// (recorded labels play no part).
pub fn run(mcaps: &[PathBuf], mut options: SensorOptions) -> CliResult {
    options.segmenter = Segmenter::Geometric;
    let lags: Vec<String> = LAGS.iter().map(|k| k.to_string()).collect();
    println!(
        "per camera: table depth, table pixels, residual std, table pixels > {:.1} mm off the plane, residual correlation at {} px (along rows), no depth",
        OFF_PLANE * 1e3,
        lags.join(" / ")
    );
    let mut lines = Vec::new();
    let mut failed = 0;
    for path in mcaps {
        // The reader's errors name the file.
        let rec = Recording::read(path).map_err(|e| CliError::input(format!("error: {e}")))?;
        let (obs, _, _) = read_observation(&rec, &options)
            .map_err(|e| CliError::input(format!("error: {}: {e}", path.display())))?;
        for view in &obs.views {
            let Some(depth) = &view.depth else {
                lines.push(format!(
                    "{} {}: no depth image",
                    path.display(),
                    view.camera.name
                ));
                failed += 1;
                continue;
            };
            let line = match table_stats(&view.camera, depth) {
                Ok(s) => format!(
                    "{} {}: table {:.2} m, {:.1}% of pixels; residual std {:.2} mm, {:.1}% > {:.1} mm; correlation {}; no depth {:.1}%",
                    path.display(),
                    view.camera.name,
                    s.table_depth,
                    100.0 * s.table_share,
                    s.residual_std * 1e3,
                    100.0 * s.off_plane,
                    OFF_PLANE * 1e3,
                    s.correlation
                        .iter()
                        .map(|c| format!("{c:.2}"))
                        .collect::<Vec<_>>()
                        .join(" / "),
                    100.0 * s.no_depth
                ),
                Err(e) => {
                    failed += 1;
                    format!("{} {}: {e}", path.display(), view.camera.name)
                }
            };
            lines.push(line);
        }
    }
    for l in lines {
        println!("{l}");
    }
    if failed > 0 {
        return Err(CliError::input(format!(
            "error: {failed} camera(s) without table statistics"
        )));
    }
    Ok(())
}
