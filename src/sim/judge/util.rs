//! Geometry shared by the predicates: where a part ended, angles, tubes.

use crate::scene::model::PartGeometry;
use crate::sim::outcome::{part_moved, ObjectRecord, SimOutcome};
use crate::synth::SynthBody;
use nalgebra::{Point3, Vector3};

/// A body at rest moves slower than this at the end, m/s.
pub const REST_SPEED: f64 = 0.02;

/// The record of an object, or why there is none.
pub fn record<'a>(outcome: &'a SimOutcome, name: &str) -> Result<&'a ObjectRecord, String> {
    outcome
        .object(name)
        .ok_or_else(|| format!("the scene has no `{name}`"))
}

/// A part's geometry at the end of the simulation.
pub fn part_last(
    bodies: &[SynthBody],
    outcome: &SimOutcome,
    object: &str,
    part: &str,
) -> Result<PartGeometry, String> {
    let r = record(outcome, object)?;
    part_moved(bodies, object, part, r).ok_or_else(|| format!("`{object}` has no part `{part}`"))
}

/// Center (surface) or head (vector) of a part.
pub fn point_of(g: &PartGeometry) -> Point3<f64> {
    match g {
        PartGeometry::Vector { head, .. } => *head,
        PartGeometry::Surface { center, .. } => *center,
    }
}

/// Angle between two vectors, degrees.
pub fn angle_deg(a: &Vector3<f64>, b: &Vector3<f64>) -> f64 {
    a.angle(b).to_degrees()
}

/// Horizontal distance between two points, metres.
pub fn horizontal(a: &Point3<f64>, b: &Point3<f64>) -> f64 {
    (a.xy() - b.xy()).norm()
}

/// At rest, or why not.
pub fn at_rest(r: &ObjectRecord) -> Result<(), String> {
    if r.speed > REST_SPEED {
        return Err(format!(
            "`{}` is still moving at {:.1} cm/s at the end",
            r.name,
            r.speed * 100.0
        ));
    }
    Ok(())
}

/// The object is not still in the hand at the end.
pub fn released(outcome: &SimOutcome, name: &str) -> Result<(), String> {
    if outcome.held_at_end.as_deref() == Some(name) {
        return Err(format!("`{name}` is still in the hand at the end"));
    }
    Ok(())
}

/// Whether `p` is inside an open tube whose rim is `rim` (center, +z up),
/// `inner` wide and `depth` deep: returns a description of the miss.
pub fn inside_tube(
    p: &Point3<f64>,
    rim: &Point3<f64>,
    inner: f64,
    depth: f64,
) -> Result<(), String> {
    let off = horizontal(p, rim);
    if off > inner {
        return Err(format!(
            "{:.1} cm off the opening's axis (inside is within {:.1} cm)",
            off * 100.0,
            inner * 100.0
        ));
    }
    if p.z > rim.z {
        return Err(format!("{:.1} cm above the rim", (p.z - rim.z) * 100.0));
    }
    if p.z < rim.z - depth - 0.01 {
        return Err(format!(
            "{:.1} cm below the rim, under the bottom",
            (rim.z - p.z) * 100.0
        ));
    }
    Ok(())
}

/// A part's point ([`point_of`]) at the start.
pub fn part_initial_point(
    bodies: &[SynthBody],
    object: &str,
    part: &str,
) -> Result<Point3<f64>, String> {
    crate::sim::outcome::part_initial(bodies, object, part)
        .map(|g| point_of(&g))
        .ok_or_else(|| format!("`{object}` has no part `{part}`"))
}
