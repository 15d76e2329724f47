//! Obstacle shapes as plain data, their validation, and their conversion to parry shapes.
//!
//! This file and [`super::query`] are the only places that name parry types: moving to a later
//! parry touches these two files.

use alloc::vec::Vec;

use parry2d_f64::math::{Isometry, Point, Vector};
use parry2d_f64::shape::{Ball, Capsule, ConvexPolygon, Cuboid, SharedShape};

use crate::error::{check_magnitude, check_positive, Error, Result};

/// The geometry of an obstacle, in its own frame (centred at the origin, angle 0).
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields))]
pub enum Shape {
    /// A disc of `radius` \[m\].
    Circle {
        /// Radius \[m\], > 0.
        radius: f64,
    },
    /// A box with half extents `[hx, hy]` \[m\] along its own axes (oriented by the pose angle).
    Box {
        /// Half extents \[m\], each > 0.
        half_extents: [f64; 2],
    },
    /// A convex polygon; vertices in either orientation (stored counter-clockwise).
    /// Non-convex outlines are refused: decompose them into convex parts.
    #[cfg_attr(feature = "serde", serde(rename = "polygon"))]
    ConvexPolygon {
        /// Vertices \[m\], at least 3, convex, no three consecutive collinear.
        vertices: Vec<[f64; 2]>,
    },
    /// A segment of length `2·half_length` along the local x axis, inflated by `radius`.
    Capsule {
        /// Half the segment length \[m\], ≥ 0.
        half_length: f64,
        /// Radius \[m\], > 0.
        radius: f64,
    },
}

impl Shape {
    /// Validates the shape and returns it in canonical form (polygon counter-clockwise).
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] / [`Error::NonFinite`] naming the field: radius ≤ 0,
    /// half extents ≤ 0, fewer than 3 polygon points, collinear, self-intersecting or
    /// non-convex polygons.
    pub fn validated(self) -> Result<Self> {
        match self {
            Shape::Circle { radius } => {
                check_positive("radius", radius)?;
                check_magnitude("radius", radius)?;
                Ok(self)
            }
            Shape::Box { half_extents } => {
                for h in half_extents {
                    check_positive("half_extents", h)?;
                    check_magnitude("half_extents", h)?;
                }
                Ok(self)
            }
            Shape::Capsule { half_length, radius } => {
                check_magnitude("half_length", half_length)?;
                if half_length < 0.0 {
                    return Err(Error::InvalidParameter { field: "half_length", reason: "must be >= 0" });
                }
                check_positive("radius", radius)?;
                check_magnitude("radius", radius)?;
                Ok(self)
            }
            Shape::ConvexPolygon { vertices } => {
                Ok(Shape::ConvexPolygon { vertices: canonical_polygon(vertices)? })
            }
        }
    }

    /// Radius of the smallest origin-centred disc containing the shape (for broad phases).
    pub fn bounding_radius(&self) -> f64 {
        match self {
            Shape::Circle { radius } => *radius,
            Shape::Box { half_extents } => libm_hypot(half_extents[0], half_extents[1]),
            Shape::Capsule { half_length, radius } => half_length + radius,
            Shape::ConvexPolygon { vertices } => {
                vertices.iter().map(|v| libm_hypot(v[0], v[1])).fold(0.0, f64::max)
            }
        }
    }

    /// The outline in the obstacle frame, as a closed polygon (circles and capsule caps with
    /// `segments` points per full turn, at least 8), appended to `out`. For drawing.
    pub fn outline(&self, segments: usize, out: &mut Vec<[f64; 2]>) {
        let segments = segments.max(8);
        let arc = |out: &mut Vec<[f64; 2]>, c: [f64; 2], r: f64, from: f64, span: f64, n: usize| {
            for k in 0..=n {
                let a = from + span * k as f64 / n as f64;
                let (s, co) = crate::math::sin_cos_f64(a);
                out.push([c[0] + r * co, c[1] + r * s]);
            }
        };
        match self {
            Shape::Circle { radius } => arc(out, [0.0, 0.0], *radius, 0.0, core::f64::consts::TAU, segments),
            Shape::Box { half_extents: [hx, hy] } => {
                out.extend_from_slice(&[[*hx, -*hy], [*hx, *hy], [-*hx, *hy], [-*hx, -*hy]])
            }
            Shape::ConvexPolygon { vertices } => out.extend_from_slice(vertices),
            Shape::Capsule { half_length, radius } => {
                let half = segments / 2;
                let pi = core::f64::consts::PI;
                arc(out, [*half_length, 0.0], *radius, -pi / 2.0, pi, half);
                arc(out, [-*half_length, 0.0], *radius, pi / 2.0, pi, half);
            }
        }
    }

    /// The parry shape (built once, at field construction).
    pub(crate) fn to_parry(&self) -> SharedShape {
        match self {
            Shape::Circle { radius } => SharedShape::new(Ball::new(*radius)),
            Shape::Box { half_extents } => {
                SharedShape::new(Cuboid::new(Vector::new(half_extents[0], half_extents[1])))
            }
            Shape::Capsule { half_length, radius } => SharedShape::new(Capsule::new(
                Point::new(-half_length, 0.0),
                Point::new(*half_length, 0.0),
                *radius,
            )),
            Shape::ConvexPolygon { vertices } => {
                let pts = vertices.iter().map(|v| Point::new(v[0], v[1])).collect();
                // Validated convex and counter-clockwise: keep the vertices as given.
                let poly = ConvexPolygon::from_convex_polyline_unmodified(pts)
                    .expect("validated convex polygon has at least 3 vertices");
                SharedShape::new(poly)
            }
        }
    }
}

/// `√(a² + b²)` (no std needed).
fn libm_hypot(a: f64, b: f64) -> f64 {
    super::sqrt(a * a + b * b)
}

/// An isometry for a pose `(position, angle)`.
pub(crate) fn isometry(position: [f64; 2], angle: f64) -> Isometry<f64> {
    Isometry::new(Vector::new(position[0], position[1]), angle)
}

/// Checks a polygon and returns it counter-clockwise.
fn canonical_polygon(mut v: Vec<[f64; 2]>) -> Result<Vec<[f64; 2]>> {
    const FIELD: &str = "vertices";
    if v.len() < 3 {
        return Err(Error::InvalidParameter { field: FIELD, reason: "a polygon needs at least 3 points" });
    }
    for p in &v {
        check_magnitude(FIELD, p[0])?;
        check_magnitude(FIELD, p[1])?;
    }
    let n = v.len();
    let scale = v.iter().map(|p| p[0].abs().max(p[1].abs())).fold(0.0, f64::max).max(1e-300);
    let cross =
        |a: [f64; 2], b: [f64; 2], c: [f64; 2]| (b[0] - a[0]) * (c[1] - b[1]) - (b[1] - a[1]) * (c[0] - b[0]);
    let area2: f64 = (0..n).map(|i| v[i][0] * v[(i + 1) % n][1] - v[(i + 1) % n][0] * v[i][1]).sum();
    let tol = 1e-12 * scale * scale;
    if has_self_intersection(&v) {
        return Err(Error::InvalidParameter { field: FIELD, reason: "the polygon is self-intersecting" });
    }
    if area2.abs() <= tol {
        return Err(Error::InvalidParameter { field: FIELD, reason: "the points are collinear (zero area)" });
    }
    if area2 < 0.0 {
        v.reverse();
    }
    for i in 0..n {
        let c = cross(v[i], v[(i + 1) % n], v[(i + 2) % n]);
        if c.abs() <= tol {
            return Err(Error::InvalidParameter {
                field: FIELD,
                reason: "three consecutive points are collinear",
            });
        }
        if c < 0.0 {
            return Err(Error::InvalidParameter {
                field: FIELD,
                reason: "the polygon is not convex (decompose it into convex polygons)",
            });
        }
    }
    Ok(v)
}

/// True when two non-adjacent edges of the closed polyline intersect (O(n²), construction only).
fn has_self_intersection(v: &[[f64; 2]]) -> bool {
    let n = v.len();
    let orient = |a: [f64; 2], b: [f64; 2], c: [f64; 2]| {
        let o = (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]);
        if o > 0.0 {
            1
        } else if o < 0.0 {
            -1
        } else {
            0
        }
    };
    let on_segment = |a: [f64; 2], b: [f64; 2], p: [f64; 2]| {
        p[0] >= a[0].min(b[0]) && p[0] <= a[0].max(b[0]) && p[1] >= a[1].min(b[1]) && p[1] <= a[1].max(b[1])
    };
    let intersects = |a: [f64; 2], b: [f64; 2], c: [f64; 2], d: [f64; 2]| {
        let (o1, o2, o3, o4) = (orient(a, b, c), orient(a, b, d), orient(c, d, a), orient(c, d, b));
        (o1 != o2 && o3 != o4)
            || (o1 == 0 && on_segment(a, b, c))
            || (o2 == 0 && on_segment(a, b, d))
            || (o3 == 0 && on_segment(c, d, a))
            || (o4 == 0 && on_segment(c, d, b))
    };
    for i in 0..n {
        for j in i + 1..n {
            let adjacent = j == i + 1 || (i == 0 && j == n - 1);
            if !adjacent && intersects(v[i], v[(i + 1) % n], v[j], v[(j + 1) % n]) {
                return true;
            }
        }
    }
    false
}

#[cfg(test)]
mod tests {
    use super::*;
    use alloc::vec;

    fn poly(v: &[[f64; 2]]) -> Result<Shape> {
        Shape::ConvexPolygon { vertices: v.to_vec() }.validated()
    }

    #[test]
    fn polygons_are_validated_and_made_counter_clockwise() {
        let cw = poly(&[[0.0, 0.0], [0.0, 1.0], [1.0, 1.0], [1.0, 0.0]]).unwrap();
        let Shape::ConvexPolygon { vertices } = cw else { unreachable!() };
        assert_eq!(vertices, vec![[1.0, 0.0], [1.0, 1.0], [0.0, 1.0], [0.0, 0.0]]);
        let err = |v: &[[f64; 2]]| match poly(v) {
            Err(Error::InvalidParameter { field: "vertices", reason }) => reason,
            other => panic!("{other:?}"),
        };
        assert!(err(&[[0.0, 0.0], [1.0, 0.0]]).contains("at least 3"));
        assert!(err(&[[0.0, 0.0], [1.0, 1.0], [2.0, 2.0]]).contains("collinear"));
        assert!(err(&[[0.0, 0.0], [1.0, 1.0], [1.0, 0.0], [0.0, 1.0]]).contains("self-intersecting"));
        assert!(err(&[[0.0, 0.0], [2.0, 0.0], [1.0, 0.5], [2.0, 2.0], [0.0, 2.0]]).contains("not convex"));
        assert!(err(&[[0.0, 0.0], [1.0, 0.0], [2.0, 0.0], [1.0, 1.0]]).contains("collinear"));
        assert!(matches!(
            poly(&[[0.0, f64::NAN], [1.0, 0.0], [1.0, 1.0]]),
            Err(Error::NonFinite { field: "vertices" })
        ));
    }

    #[test]
    fn other_shapes_refuse_bad_sizes() {
        assert!(matches!(
            Shape::Circle { radius: 0.0 }.validated(),
            Err(Error::InvalidParameter { field: "radius", .. })
        ));
        assert!(matches!(
            Shape::Circle { radius: -1.0 }.validated(),
            Err(Error::InvalidParameter { field: "radius", .. })
        ));
        assert!(matches!(
            Shape::Circle { radius: f64::INFINITY }.validated(),
            Err(Error::NonFinite { field: "radius" })
        ));
        assert!(Shape::Box { half_extents: [1.0, 0.0] }.validated().is_err());
        assert!(Shape::Capsule { half_length: -0.1, radius: 1.0 }.validated().is_err());
        assert!(Shape::Capsule { half_length: 0.0, radius: 1.0 }.validated().is_ok());
    }
}
