//! The primitive shapes of an obstacle as a scenario gives them, read strictly (a field of
//! another kind is refused, not dropped).

use super::*;

/// A primitive shape in its own frame (axis of symmetry z). Lengths in metres.
// Deserialize: see `impl Tagged` below (a field of another kind is refused, not dropped).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, JsonSchema)]
#[serde(tag = "type", rename_all = "snake_case", deny_unknown_fields)]
pub enum ShapeSpec {
    /// Ball.
    Sphere {
        /// Radius, m, in (0, 1e4].
        #[schemars(extend("exclusiveMinimum" = 0.0, "maximum" = crate::geometry::MAX_SIZE))]
        radius: f64,
    },
    /// Ellipsoid.
    Ellipsoid {
        /// Semi-axes along x, y, z, m, each in (0, 1e4].
        #[schemars(inner(range(min = 5e-324, max = crate::geometry::MAX_SIZE)))] // > 0
        semi_axes: [f64; 3],
    },
    /// Cylinder along z.
    Cylinder {
        /// Radius, m, in (0, 1e4].
        #[schemars(extend("exclusiveMinimum" = 0.0, "maximum" = crate::geometry::MAX_SIZE))]
        radius: f64,
        /// Half-height, m, in (0, 1e4].
        #[schemars(extend("exclusiveMinimum" = 0.0, "maximum" = crate::geometry::MAX_SIZE))]
        half_height: f64,
    },
    /// Box.
    Cuboid {
        /// Half-extents, m, each in (0, 1e4].
        #[schemars(inner(range(min = 5e-324, max = crate::geometry::MAX_SIZE)))] // > 0
        half_extents: [f64; 3],
    },
    /// |x/h₁|^(2m) + |y/h₂|^(2n) + |z/h₃|^(2p) ≤ 1.
    Superquadric {
        /// h₁ h₂ h₃, m, each in (0, 1e4].
        #[schemars(inner(range(min = 5e-324, max = crate::geometry::MAX_SIZE)))] // > 0
        semi_axes: [f64; 3],
        /// (m, n, p), each in [1, MAX_EXPONENT/2].
        #[schemars(inner(range(min = 1.0, max = crate::geometry::MAX_EXPONENT / 2.0)))]
        half_exponents: [f64; 3],
    },
    /// The paper's cone [10]: r(z) = z + d, |z| ≤ c.
    ConePaper {
        /// Radius at z = 0, m, in [-1e4, 1e4] (d + c > 0: a positive radius somewhere).
        #[schemars(range(min = -crate::geometry::MAX_SIZE, max = crate::geometry::MAX_SIZE))]
        d: f64,
        /// Half-height, m, in (0, 1e4].
        #[schemars(extend("exclusiveMinimum" = 0.0, "maximum" = crate::geometry::MAX_SIZE))]
        c: f64,
    },
    /// r(z) = r_mid + slope·z, |z| ≤ half_height.
    TruncatedCone {
        /// Radius at z = 0, m, in [-1e4, 1e4] (r_mid + |slope|·half_height > 0: a positive
        /// radius somewhere).
        #[schemars(range(min = -crate::geometry::MAX_SIZE, max = crate::geometry::MAX_SIZE))]
        r_mid: f64,
        /// dr/dz (negative narrows toward +z), in [-1e3, 1e3].
        #[schemars(range(min = -crate::geometry::MAX_SLOPE, max = crate::geometry::MAX_SLOPE))]
        slope: f64,
        /// Half-height, m, in (0, 1e4].
        #[schemars(extend("exclusiveMinimum" = 0.0, "maximum" = crate::geometry::MAX_SIZE))]
        half_height: f64,
    },
}

/// The `type` of a [`ShapeSpec`].
#[derive(Debug, Clone, Copy, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ShapeKind {
    /// [`ShapeSpec::Sphere`].
    Sphere,
    /// [`ShapeSpec::Ellipsoid`].
    Ellipsoid,
    /// [`ShapeSpec::Cylinder`].
    Cylinder,
    /// [`ShapeSpec::Cuboid`].
    Cuboid,
    /// [`ShapeSpec::Superquadric`].
    Superquadric,
    /// [`ShapeSpec::ConePaper`].
    ConePaper,
    /// [`ShapeSpec::TruncatedCone`].
    TruncatedCone,
}

/// Every field of every [`ShapeSpec`], as read (numbers in `FIELDS` order: radius, half_height,
/// d, c, r_mid, slope; triples: semi_axes, half_extents, half_exponents).
#[derive(Debug, Default)]
pub struct ShapeFields {
    numbers: [Option<f64>; 6],
    triples: [Option<[f64; 3]>; 3],
}

impl strict::Tagged for ShapeSpec {
    type Kind = ShapeKind;
    type Fields = ShapeFields;
    const FIELDS: &'static [&'static str] = &[
        "radius",
        "half_height",
        "d",
        "c",
        "r_mid",
        "slope",
        "semi_axes",
        "half_extents",
        "half_exponents",
    ];
    const EXPECTING: &'static str = "a shape";

    fn kind_name(kind: ShapeKind) -> &'static str {
        match kind {
            ShapeKind::Sphere => "sphere",
            ShapeKind::Ellipsoid => "ellipsoid",
            ShapeKind::Cylinder => "cylinder",
            ShapeKind::Cuboid => "cuboid",
            ShapeKind::Superquadric => "superquadric",
            ShapeKind::ConePaper => "cone_paper",
            ShapeKind::TruncatedCone => "truncated_cone",
        }
    }

    fn takes(kind: ShapeKind) -> &'static [&'static str] {
        match kind {
            ShapeKind::Sphere => &["radius"],
            ShapeKind::Ellipsoid => &["semi_axes"],
            ShapeKind::Cylinder => &["radius", "half_height"],
            ShapeKind::Cuboid => &["half_extents"],
            ShapeKind::Superquadric => &["semi_axes", "half_exponents"],
            ShapeKind::ConePaper => &["d", "c"],
            ShapeKind::TruncatedCone => &["r_mid", "slope", "half_height"],
        }
    }

    fn read<'de, A: serde::de::MapAccess<'de>>(
        f: &mut ShapeFields,
        i: usize,
        map: &mut A,
    ) -> Result<(), A::Error> {
        if i < 6 {
            f.numbers[i] = Some(map.next_value()?);
        } else {
            f.triples[i - 6] = Some(map.next_value()?);
        }
        Ok(())
    }

    fn build<E: serde::de::Error>(kind: ShapeKind, f: ShapeFields) -> Result<Self, E> {
        let [radius, half_height, d, c, r_mid, slope] = f.numbers;
        let [semi_axes, half_extents, half_exponents] = f.triples;
        use strict::required as req;
        Ok(match kind {
            ShapeKind::Sphere => ShapeSpec::Sphere {
                radius: req(radius, "radius")?,
            },
            ShapeKind::Ellipsoid => ShapeSpec::Ellipsoid {
                semi_axes: req(semi_axes, "semi_axes")?,
            },
            ShapeKind::Cylinder => ShapeSpec::Cylinder {
                radius: req(radius, "radius")?,
                half_height: req(half_height, "half_height")?,
            },
            ShapeKind::Cuboid => ShapeSpec::Cuboid {
                half_extents: req(half_extents, "half_extents")?,
            },
            ShapeKind::Superquadric => ShapeSpec::Superquadric {
                semi_axes: req(semi_axes, "semi_axes")?,
                half_exponents: req(half_exponents, "half_exponents")?,
            },
            ShapeKind::ConePaper => ShapeSpec::ConePaper {
                d: req(d, "d")?,
                c: req(c, "c")?,
            },
            ShapeKind::TruncatedCone => ShapeSpec::TruncatedCone {
                r_mid: req(r_mid, "r_mid")?,
                slope: req(slope, "slope")?,
                half_height: req(half_height, "half_height")?,
            },
        })
    }
}

impl<'de> Deserialize<'de> for ShapeSpec {
    fn deserialize<D: serde::Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        strict::deserialize_tagged(deserializer)
    }
}

impl ShapeSpec {
    /// The geometry form.
    pub fn to_primitive(&self) -> Primitive {
        match *self {
            ShapeSpec::Sphere { radius } => Primitive::Sphere { radius },
            ShapeSpec::Ellipsoid { semi_axes } => Primitive::Ellipsoid { semi_axes },
            ShapeSpec::Cylinder {
                radius,
                half_height,
            } => Primitive::Cylinder {
                radius,
                half_height,
            },
            ShapeSpec::Cuboid { half_extents } => Primitive::Cuboid { half_extents },
            ShapeSpec::Superquadric {
                semi_axes,
                half_exponents,
            } => Primitive::Superquadric {
                semi_axes,
                half_exponents,
            },
            ShapeSpec::ConePaper { d, c } => Primitive::ConePaper { d, c },
            ShapeSpec::TruncatedCone {
                r_mid,
                slope,
                half_height,
            } => Primitive::TruncatedCone {
                r_mid,
                slope,
                half_height,
            },
        }
    }
}

/// One primitive of an obstacle, at a fixed pose in the obstacle's body frame.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct PrimitiveSpec {
    /// The shape.
    pub shape: ShapeSpec,
    /// Pose of the primitive in the body frame, its position within 1e4 m of the body origin
    /// (Euclidean). Default identity.
    #[serde(default)]
    pub offset: PoseSpec,
}
