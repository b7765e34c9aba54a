//! Obstacles as rigid bodies of superquadric primitives: [`PlacedPrimitive`] (a primitive at a
//! pose in the body frame, with the implicit form the kernels evaluate) and [`ObstacleShape`]
//! (the primitives, margin, weight and envelope of one obstacle, shared and identified by id).

use super::*;

/// A primitive placed in an obstacle's body frame.
#[derive(Debug, Clone, PartialEq)]
pub struct PlacedPrimitive {
    /// The shape.
    pub shape: Primitive,
    /// Pose of the primitive frame in the body frame.
    pub pose_body_primitive: Isometry3<f64>,
    pub(super) implicit: Implicit,
    /// Rotation of `pose_body_primitive` as a matrix (hot loop).
    pub(super) rotation_body_primitive: Matrix3<f64>,
    /// Whether `pose_body_primitive` is the identity (skip the transform).
    pub(super) identity: bool,
    /// Whether its rotation is the identity (the transform is x − p_off).
    pub(super) unrotated: bool,
}

impl PlacedPrimitive {
    /// The superquadric used for pseudo-distances.
    pub fn implicit(&self) -> &Implicit {
        &self.implicit
    }

    /// The point `p_body` (body frame) in this primitive's frame, as every kernel computes it:
    /// unchanged at the body origin, x − p_off when only offset (equal to [`inverse_transform`]
    /// with R_off = I up to the sign of zeros, which S never sees), [`inverse_transform`] otherwise.
    #[inline(always)]
    pub fn to_primitive(&self, p_body: &Vector3<f64>) -> Vector3<f64> {
        let offset = &self.pose_body_primitive.translation.vector;
        if self.identity {
            *p_body
        } else if self.unrotated {
            p_body - offset
        } else {
            inverse_transform(&self.rotation_body_primitive, offset, p_body)
        }
    }

    /// Whether the primitive is offset in its body without a rotation.
    pub fn is_unrotated(&self) -> bool {
        self.unrotated
    }

    /// Rotation of the primitive frame in the body frame.
    pub fn rotation_body_primitive(&self) -> &Matrix3<f64> {
        &self.rotation_body_primitive
    }
}

/// An obstacle's shape: a rigid body of one or more primitives [11], with its security margin and
/// normalising weight [31, 32]. Its pose lives elsewhere (it changes every tick).
///
/// The primitives, margin and weight are fixed once built; a process-unique `geometry_id` names
/// them, so that caches of their packed form ([`wide::Batches`]) see a change without comparing
/// every number. Clones share the id (and the contents: cloning is cheap); equality compares the
/// contents, not the id. The value is two words, so that the caches' check of every id reads a
/// quarter of a cache line per obstacle.
#[derive(Debug, Clone)]
pub struct ObstacleShape {
    geometry_id: u64,
    body: Arc<Body>,
}

const _: () = assert!(std::mem::size_of::<ObstacleShape>() == 16);

/// What an [`ObstacleShape`] holds.
#[derive(Debug, Clone)]
struct Body {
    primitives: Vec<PlacedPrimitive>,
    margin: f64,
    weight: f64,
    envelope: Envelope,
    bounding_radius: f64,
}

impl ObstacleShape {
    /// An obstacle from primitives at poses in its body frame. Checks every parameter; errors name
    /// the field (`primitives[1].radius`, `margin`, `weight`).
    pub fn new(
        primitives: &[(Primitive, Isometry3<f64>)],
        margin: f64,
        weight: f64,
        envelope: Envelope,
    ) -> Result<Self, GeometryError> {
        if primitives.is_empty() {
            return Err(GeometryError::Invalid {
                field: "primitives".into(),
                reason: "needs at least one primitive".into(),
            });
        }
        if !margin.is_finite() {
            return Err(GeometryError::NotFinite {
                field: "margin".into(),
            });
        }
        if !(0.0..=MAX_MARGIN).contains(&margin) {
            return Err(GeometryError::Invalid {
                field: "margin".into(),
                reason: format!("must be in [0, {MAX_MARGIN}]"),
            });
        }
        if !weight.is_finite() {
            return Err(GeometryError::NotFinite {
                field: "weight".into(),
            });
        }
        if weight <= 0.0 || weight > 1e6 {
            return Err(GeometryError::Invalid {
                field: "weight".into(),
                reason: "must be > 0 and <= 1e6".into(),
            });
        }
        let mut placed = Vec::with_capacity(primitives.len());
        let mut bounding_radius: f64 = 0.0;
        for (i, (shape, pose)) in primitives.iter().enumerate() {
            let prefix = |e: GeometryError| prefix_field(e, &format!("primitives[{i}]."));
            shape.validate().map_err(prefix)?;
            let t = pose.translation.vector;
            let q = pose.rotation.coords;
            if !(t.iter().chain(q.iter()).all(|x| x.is_finite())) {
                return Err(GeometryError::NotFinite {
                    field: format!("primitives[{i}].offset"),
                });
            }
            if t.norm() > MAX_SIZE {
                return Err(GeometryError::Invalid {
                    field: format!("primitives[{i}].offset"),
                    reason: format!("must be within {MAX_SIZE} m of the body origin"),
                });
            }
            let identity = *pose == Isometry3::identity();
            let rotation_body_primitive = pose.rotation.to_rotation_matrix().into_inner();
            bounding_radius = bounding_radius.max(t.norm() + shape.bounding_radius(envelope));
            placed.push(PlacedPrimitive {
                shape: *shape,
                pose_body_primitive: *pose,
                implicit: shape.implicit(envelope),
                rotation_body_primitive,
                identity,
                unrotated: rotation_body_primitive == Matrix3::identity(),
            });
        }
        Ok(Self {
            geometry_id: next_geometry_id(),
            body: Arc::new(Body {
                primitives: placed,
                margin,
                weight,
                envelope,
                bounding_radius,
            }),
        })
    }

    /// A single-primitive obstacle at the body origin.
    pub fn single(
        primitive: Primitive,
        margin: f64,
        weight: f64,
        envelope: Envelope,
    ) -> Result<Self, GeometryError> {
        Self::new(
            &[(primitive, Isometry3::identity())],
            margin,
            weight,
            envelope,
        )
    }

    /// The same obstacle with another envelope.
    pub fn with_envelope(&self, envelope: Envelope) -> Self {
        let mut body = Body::clone(&self.body);
        body.envelope = envelope;
        body.bounding_radius = 0.0;
        for p in &mut body.primitives {
            p.implicit = p.shape.implicit(envelope);
            body.bounding_radius = body.bounding_radius.max(
                p.pose_body_primitive.translation.vector.norm() + p.shape.bounding_radius(envelope),
            );
        }
        Self {
            geometry_id: next_geometry_id(),
            body: Arc::new(body),
        }
    }

    /// The envelope the primitives were built with.
    pub fn envelope(&self) -> Envelope {
        self.body.envelope
    }

    /// Names the primitives: equal ids mean equal primitives (see the type's doc).
    pub fn geometry_id(&self) -> u64 {
        self.geometry_id
    }

    /// 1/R when the obstacle is one sphere at its body origin (S of exponent 2 with equal axes):
    /// the kernels then evaluate [`ball_value`] of the squared distance to the centre, skipping
    /// the rotation, which cannot change it.
    pub fn ball(&self) -> Option<f64> {
        match self.body.primitives.as_slice() {
            [
                PlacedPrimitive {
                    implicit: Implicit::Superquadric { inv_h, exponents },
                    identity: true,
                    ..
                },
            ] if exponents.iter().all(|e| e.e == Exponent::Two)
                && inv_h[1] == inv_h[0]
                && inv_h[2] == inv_h[0] =>
            {
                Some(inv_h[0])
            }
            _ => None,
        }
    }

    /// Security margin d_s subtracted from S [31] (dimensionless, like S).
    pub fn margin(&self) -> f64 {
        self.body.margin
    }

    /// Normalising weight w > 0: d̂ = d̃ / w [32].
    pub fn weight(&self) -> f64 {
        self.body.weight
    }

    /// (d̃, d̂) for a value S of this obstacle's [`ObstacleShape::value`]: d̃ = S − d_s [31],
    /// d̂ = d̃ / w [32] (d̃ itself when w = 1, which is exact).
    #[inline]
    pub fn pseudo_distance(&self, s: f64) -> (f64, f64) {
        pseudo_distance(s, self.body.margin, self.body.weight)
    }

    /// The primitives.
    pub fn primitives(&self) -> &[PlacedPrimitive] {
        &self.body.primitives
    }

    /// Radius of a ball about the body origin containing every primitive (true solid and superquadric).
    pub fn bounding_radius(&self) -> f64 {
        self.body.bounding_radius
    }

    /// min over primitives of S at `p_body` (body frame), with the winning primitive's index;
    /// ties go to the first.
    #[inline]
    pub fn value(&self, p_body: &Vector3<f64>) -> (f64, usize) {
        let mut best = (f64::INFINITY, 0);
        for (j, prim) in self.body.primitives.iter().enumerate() {
            let s = prim.implicit.value(&prim.to_primitive(p_body));
            if s < best.0 {
                best = (s, j);
            }
        }
        best
    }

    /// ∇ of primitive `j`'s S with respect to the point in the body frame, at `p_body`.
    pub fn gradient_body(&self, j: usize, p_body: &Vector3<f64>) -> Vector3<f64> {
        let prim = &self.body.primitives[j];
        let (_, g) = prim.implicit.value_gradient(&prim.to_primitive(p_body));
        prim.rotation_body_primitive * g
    }
}

impl PartialEq for ObstacleShape {
    fn eq(&self, other: &Self) -> bool {
        self.body.primitives == other.body.primitives
            && self.body.margin == other.body.margin
            && self.body.weight == other.body.weight
            && self.body.envelope == other.body.envelope
    }
}

/// A fresh [`ObstacleShape::geometry_id`].
fn next_geometry_id() -> u64 {
    use std::sync::atomic::{AtomicU64, Ordering};
    static NEXT: AtomicU64 = AtomicU64::new(1);
    NEXT.fetch_add(1, Ordering::Relaxed)
}
