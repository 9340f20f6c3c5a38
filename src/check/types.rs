//! Type rules of copa's operators and primitive functions.
//!
//! Each rule takes operand types and returns the result type, or a message
//! saying why the combination has no meaning (`2 cm + 3 deg`,
//! `dot(point, point)`). Units are part of the type: a length is metres, an
//! angle radians, a scalar has no unit. A `vec3` is a dimensionless 3-vector
//! that is not known to be unit length (a cross product, a sum of directions).

use super::hir::{BinaryOp, Ty};

/// How a type is written in messages and in parameter lists.
pub fn ty_name(ty: Ty) -> &'static str {
    match ty {
        Ty::Scalar => "scalar",
        Ty::Length => "length",
        Ty::Angle => "angle",
        Ty::Point => "point",
        Ty::Vector => "vector",
        Ty::Direction => "direction",
        Ty::Vec3 => "vec3",
    }
}

/// "a length", "an angle".
pub fn a(word: &str) -> String {
    let article = if word.starts_with(['a', 'e', 'i', 'o', 'u']) {
        "an"
    } else {
        "a"
    };
    format!("{article} {word}")
}

/// "a length", "an angle" for a type.
fn an(ty: Ty) -> String {
    a(ty_name(ty))
}

/// Scalar-like: one number (scalar, length or angle).
pub fn is_number(ty: Ty) -> bool {
    matches!(ty, Ty::Scalar | Ty::Length | Ty::Angle)
}

/// Dimensionless 3-vectors: directions and vec3.
fn is_unitless_vec(ty: Ty) -> bool {
    matches!(ty, Ty::Direction | Ty::Vec3)
}

fn is_vec(ty: Ty) -> bool {
    matches!(ty, Ty::Vector | Ty::Direction | Ty::Vec3)
}

/// `a + b`, `a - b`.
pub fn add_sub(op: BinaryOp, a: Ty, b: Ty) -> Result<Ty, String> {
    use Ty::*;
    let sub = op == BinaryOp::Sub;
    match (a, b) {
        (x, y) if x == y && is_number(x) => Ok(x),
        (Point, Point) if sub => Ok(Vector),
        (Point, Point) => {
            Err("two points cannot be added; subtract them to get a vector (`a - b`)".into())
        }
        (Point, Vector) => Ok(Point),
        (Vector, Point) if !sub => Ok(Point),
        (Vector, Vector) => Ok(Vector),
        (x, y) if is_unitless_vec(x) && is_unitless_vec(y) => Ok(Vec3),
        (Point | Vector, Direction | Vec3) | (Direction | Vec3, Point | Vector) => Err(format!(
            "{} and {} have different units; scale the direction by a length first (`5 cm * d`)",
            an(a),
            an(b)
        )),
        _ => Err(format!(
            "cannot {} {} and {}",
            if sub { "subtract" } else { "add" },
            an(a),
            an(b)
        )),
    }
}

/// `a * b`.
pub fn mul(a: Ty, b: Ty) -> Result<Ty, String> {
    use Ty::*;
    match (a, b) {
        (Scalar, x) | (x, Scalar) if is_number(x) => Ok(x),
        (Scalar, Vector) | (Vector, Scalar) => Ok(Vector),
        (Scalar, Direction | Vec3) | (Direction | Vec3, Scalar) => Ok(Vec3),
        (Length, Direction | Vec3) | (Direction | Vec3, Length) => Ok(Vector),
        (Length, Length) => Err("length × length is an area, which copa has no type for".into()),
        _ => Err(format!(
            "cannot multiply a {} by a {}",
            ty_name(a),
            ty_name(b)
        )),
    }
}

/// `a / b`.
pub fn div(a: Ty, b: Ty) -> Result<Ty, String> {
    use Ty::*;
    match (a, b) {
        (x, Scalar) if is_number(x) => Ok(x),
        (x, y) if x == y && is_number(x) => Ok(Scalar),
        (Vector, Scalar) => Ok(Vector),
        (Direction | Vec3, Scalar) => Ok(Vec3),
        (Vector, Length) => Ok(Vec3),
        _ => Err(format!(
            "cannot divide a {} by a {}",
            ty_name(a),
            ty_name(b)
        )),
    }
}

/// `-a`.
pub fn neg(a: Ty) -> Result<Ty, String> {
    match a {
        Ty::Point => Err("a point cannot be negated; negate a vector or direction".into()),
        other => Ok(other),
    }
}

/// `dot(a, b)`.
pub fn dot(a: Ty, b: Ty) -> Result<Ty, String> {
    use Ty::*;
    match (a, b) {
        (Point, _) | (_, Point) => Err(
            "dot() of a point has no meaning; use the vector between two points: `dot(p - q, d)`"
                .into(),
        ),
        (x, y) if is_unitless_vec(x) && is_unitless_vec(y) => Ok(Scalar),
        (Vector, y) | (y, Vector) if is_unitless_vec(y) => Ok(Length),
        (Vector, Vector) => {
            Err("dot() of two vectors is an area; normalize one: `dot(v, normalize(w))`".into())
        }
        _ => Err(format!(
            "dot() takes two vectors or directions, not a {} and a {}",
            ty_name(a),
            ty_name(b)
        )),
    }
}

/// `cross(a, b)`.
pub fn cross(a: Ty, b: Ty) -> Result<Ty, String> {
    use Ty::*;
    match (a, b) {
        (Point, _) | (_, Point) => Err(
            "cross() of a point has no meaning; use the vector between two points: `cross(p - q, d)`"
                .into(),
        ),
        (x, y) if is_unitless_vec(x) && is_unitless_vec(y) => Ok(Vec3),
        (Vector, y) | (y, Vector) if is_unitless_vec(y) => Ok(Vector),
        _ => Err(format!("cross() takes two vectors or directions, not {} and {}", an(a), an(b))),
    }
}

/// `norm(a)`.
pub fn norm(a: Ty) -> Result<Ty, String> {
    match a {
        Ty::Vector => Ok(Ty::Length),
        Ty::Direction | Ty::Vec3 => Ok(Ty::Scalar),
        Ty::Point => {
            Err("norm() of a point has no meaning; use `distance(p, q)` or `norm(p - q)`".into())
        }
        other => Err(format!(
            "norm() takes a vector, not a {}; use abs() for a number",
            ty_name(other)
        )),
    }
}

/// `normalize(a)`.
pub fn normalize(a: Ty) -> Result<Ty, String> {
    if is_vec(a) {
        Ok(Ty::Direction)
    } else {
        Err(format!("normalize() takes a vector, not {}", an(a)))
    }
}

/// `abs(a)`.
pub fn abs(a: Ty) -> Result<Ty, String> {
    if is_number(a) {
        Ok(a)
    } else {
        Err(format!(
            "abs() takes a number, not a {}; use norm() for a vector",
            ty_name(a)
        ))
    }
}

/// `angle(a, b)`.
pub fn angle(a: Ty, b: Ty) -> Result<Ty, String> {
    if is_vec(a) && is_vec(b) {
        Ok(Ty::Angle)
    } else {
        Err(format!(
            "angle() takes two directions or vectors, not {} and {}",
            an(a),
            an(b)
        ))
    }
}

/// `project(v, d)`: the part of `v` along direction `d`.
pub fn project(a: Ty, b: Ty) -> Result<Ty, String> {
    match (a, b) {
        (Ty::Vector, Ty::Direction) => Ok(Ty::Vector),
        (Ty::Direction | Ty::Vec3, Ty::Direction) => Ok(Ty::Vec3),
        _ => Err(format!(
            "project() takes a vector and a direction, not {} and {}",
            an(a),
            an(b)
        )),
    }
}

/// `min(a, b)`, `max(a, b)`.
pub fn min_max(a: Ty, b: Ty) -> Result<Ty, String> {
    if a == b && is_number(a) {
        Ok(a)
    } else {
        Err(format!(
            "min()/max() take two numbers of one unit, not a {} and a {}",
            ty_name(a),
            ty_name(b)
        ))
    }
}

/// Types that `==` can compare.
pub fn eq_compatible(a: Ty, b: Ty) -> bool {
    a == b || (is_unitless_vec(a) && is_unitless_vec(b))
}

#[cfg(test)]
mod tests {
    use super::*;
    use Ty::*;

    #[test]
    fn units_do_not_mix() {
        assert!(add_sub(BinaryOp::Add, Length, Angle).is_err());
        assert_eq!(add_sub(BinaryOp::Sub, Point, Point), Ok(Vector));
        assert!(dot(Point, Point).is_err());
        assert_eq!(dot(Vector, Direction), Ok(Length));
        assert_eq!(mul(Length, Direction), Ok(Vector));
        assert!(mul(Length, Length).is_err());
        assert_eq!(div(Length, Length), Ok(Scalar));
    }
}
