use super::*;
use nalgebra::{Translation3, UnitQuaternion};

/// SplitMix64: deterministic pseudo-random numbers without a dependency.
struct Rng(u64);

impl Rng {
    fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    /// Uniform in [lo, hi).
    fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        let unit = (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64;
        lo + (hi - lo) * unit
    }
    fn vector(&mut self, half_width: f64) -> Vector3<f64> {
        Vector3::new(
            self.uniform(-half_width, half_width),
            self.uniform(-half_width, half_width),
            self.uniform(-half_width, half_width),
        )
    }
    fn point(&mut self, half_width: f64) -> Point3<f64> {
        Point3::from(self.vector(half_width))
    }
    fn pose(&mut self, half_width: f64) -> Isometry3<f64> {
        let axis_angle = self.vector(std::f64::consts::PI);
        Isometry3::from_parts(
            Translation3::from(self.vector(half_width)),
            UnitQuaternion::from_scaled_axis(axis_angle),
        )
    }
    fn solid(&mut self) -> Solid {
        match self.next_u64() % 8 {
            0 => Solid::Ball {
                radius: self.uniform(0.05, 1.0),
            },
            1 => Solid::Ellipsoid {
                semi_axes: self.positive_vector(0.05, 1.0),
            },
            2 => Solid::Cylinder {
                radius: self.uniform(0.05, 1.0),
                half_height: self.uniform(0.05, 1.0),
            },
            3 => Solid::Cuboid {
                half_extents: self.positive_vector(0.05, 1.0),
            },
            4 => Solid::TruncatedCone {
                r_bottom: self.uniform(0.05, 1.0),
                r_top: self.uniform(0.05, 1.0),
                half_height: self.uniform(0.05, 1.0),
            },
            5 => Solid::TruncatedCone {
                r_bottom: self.uniform(0.05, 1.0),
                r_top: 0.0,
                half_height: self.uniform(0.05, 1.0),
            },
            6 => Solid::TruncatedCone {
                r_bottom: 0.0,
                r_top: self.uniform(0.05, 1.0),
                half_height: self.uniform(0.05, 1.0),
            },
            _ => Solid::Superquadric {
                semi_axes: self.positive_vector(0.05, 1.0),
                exponents: self.positive_vector(2.0, 12.0),
            },
        }
    }
    fn positive_vector(&mut self, lo: f64, hi: f64) -> Vector3<f64> {
        Vector3::new(
            self.uniform(lo, hi),
            self.uniform(lo, hi),
            self.uniform(lo, hi),
        )
    }
}

const TOL: f64 = 1e-9;

fn identity() -> Isometry3<f64> {
    Isometry3::identity()
}

fn clearance_point(p: &Point3<f64>, radius: f64, solid: &Solid) -> Clearance {
    clearance_capsule_solid(p, p, radius, solid, &identity())
}

fn assert_close(actual: f64, expected: f64, tol: f64, what: &str) {
    assert!(
        (actual - expected).abs() <= tol,
        "{what}: got {actual:.15e}, expected {expected:.15e}, diff {:.3e}",
        (actual - expected).abs()
    );
}

/// Point–segment distance, nalgebra.
fn point_segment_distance(p: &Point3<f64>, a: &Point3<f64>, b: &Point3<f64>) -> f64 {
    let ab = b - a;
    let t = if ab.norm_squared() > 0.0 {
        ((p - a).dot(&ab) / ab.norm_squared()).clamp(0.0, 1.0)
    } else {
        0.0
    };
    (p - (a + ab * t)).norm()
}

/// Unsigned distance from a point (solid frame) to the solid's boundary, for the solids with
/// a closed form; for the ellipsoid and superquadric, |gauge − 1| times the point's radius
/// (zero exactly on the surface).
fn distance_to_boundary(p: &Point3<f64>, solid: &Solid) -> f64 {
    match *solid {
        Solid::Ball { radius } => (p.coords.norm() - radius).abs(),
        Solid::Cuboid { half_extents } => {
            let q = p.coords.abs() - half_extents;
            let outside = q.map(|x| x.max(0.0)).norm();
            let inside = q.max().min(0.0);
            (outside + inside).abs()
        }
        Solid::Cylinder {
            radius,
            half_height,
        } => rect_boundary_distance(p.x.hypot(p.y), p.z, radius, radius, half_height),
        Solid::TruncatedCone {
            r_bottom,
            r_top,
            half_height,
        } => rect_boundary_distance(p.x.hypot(p.y), p.z, r_bottom, r_top, half_height),
        Solid::Ellipsoid { semi_axes } => {
            let gauge = p.coords.component_div(&semi_axes).norm();
            (gauge - 1.0).abs() * p.coords.norm()
        }
        Solid::Superquadric {
            semi_axes,
            exponents,
        } => {
            // Gauge g: Σ |x_i/(g h_i)|^{e_i} = 1, by bisection on g.
            let f = |g: f64| -> f64 {
                (0..3)
                    .map(|i| (p[i] / (g * semi_axes[i])).abs().powf(exponents[i]))
                    .sum()
            };
            let (mut lo, mut hi) = (1e-12, 1e6);
            for _ in 0..200 {
                let mid = 0.5 * (lo + hi);
                if f(mid) > 1.0 { lo = mid } else { hi = mid }
            }
            (0.5 * (lo + hi) - 1.0).abs() * p.coords.norm()
        }
    }
}

/// Distance to the boundary of the meridian trapezoid {0 <= ρ <= r(z), |z| <= H} in (ρ, z),
/// r linear from r_b at −H to r_t at +H.
fn rect_boundary_distance(rho: f64, z: f64, r_b: f64, r_t: f64, h: f64) -> f64 {
    let seg = |p: (f64, f64), a: (f64, f64), b: (f64, f64)| -> f64 {
        let ab = (b.0 - a.0, b.1 - a.1);
        let ap = (p.0 - a.0, p.1 - a.1);
        let l2 = ab.0 * ab.0 + ab.1 * ab.1;
        let t = if l2 > 0.0 {
            ((ap.0 * ab.0 + ap.1 * ab.1) / l2).clamp(0.0, 1.0)
        } else {
            0.0
        };
        (ap.0 - ab.0 * t).hypot(ap.1 - ab.1 * t)
    };
    let p = (rho, z);
    let top = seg(p, (0.0, h), (r_t, h));
    let bottom = seg(p, (0.0, -h), (r_b, -h));
    let side = seg(p, (r_b, -h), (r_t, h));
    top.min(bottom).min(side)
}

#[test]
fn segment_vs_ball_is_point_line_distance_minus_radius() {
    let mut rng = Rng(1);
    for _ in 0..500 {
        let radius = rng.uniform(0.1, 1.0);
        let link_radius = rng.uniform(0.0, 0.2);
        let pose = rng.pose(2.0);
        let (a, b) = (rng.point(3.0), rng.point(3.0));
        let c = clearance_capsule_solid(&a, &b, link_radius, &Solid::Ball { radius }, &pose);
        let centre = Point3::from(pose.translation.vector);
        let expected = point_segment_distance(&centre, &a, &b) - radius - link_radius;
        assert_close(c.distance, expected, 1e-12, "segment vs ball");
    }
}

#[test]
fn segment_parallel_to_cylinder_axis() {
    let solid = Solid::Cylinder {
        radius: 0.4,
        half_height: 0.6,
    };
    let mut rng = Rng(2);
    for _ in 0..200 {
        let pose = rng.pose(1.0);
        let angle = rng.uniform(0.0, std::f64::consts::TAU);
        let rho = rng.uniform(0.41, 2.0);
        let link_radius = rng.uniform(0.0, 0.01);
        let (cx, cy) = (rho * angle.cos(), rho * angle.sin());
        // Beside the side: axial overlap, distance ρ − R − r.
        let (z0, z1) = (rng.uniform(-1.0, 0.5), rng.uniform(0.0, 1.5));
        let a = pose * Point3::new(cx, cy, z0);
        let b = pose * Point3::new(cx, cy, z1);
        let c = clearance_capsule_solid(&a, &b, link_radius, &solid, &pose);
        assert_close(c.distance, rho - 0.4 - link_radius, TOL, "beside the side");
        // Above the top: distance to the rim, hypot(ρ − R, gap) − r.
        let gap = rng.uniform(0.01, 1.0);
        let a = pose * Point3::new(cx, cy, 0.6 + gap);
        let b = pose * Point3::new(cx, cy, 0.6 + gap + 0.5);
        let c = clearance_capsule_solid(&a, &b, link_radius, &solid, &pose);
        let expected = (rho - 0.4).hypot(gap) - link_radius;
        assert_close(c.distance, expected, TOL, "above the rim");
    }
}

#[test]
fn point_vs_cuboid_face_edge_corner() {
    let h = Vector3::new(0.3, 0.5, 0.7);
    let solid = Solid::Cuboid { half_extents: h };
    let r = 0.05;
    // Face region.
    let c = clearance_point(&Point3::new(0.1, -0.2, 1.0), r, &solid);
    assert_close(c.distance, 0.3 - r, TOL, "face");
    // Edge region (x and y outside, z inside).
    let c = clearance_point(&Point3::new(0.6, -0.9, 0.1), r, &solid);
    assert_close(c.distance, (0.3_f64).hypot(0.4) - r, TOL, "edge");
    // Corner region.
    let c = clearance_point(&Point3::new(-0.5, 0.8, -1.1), r, &solid);
    let expected = Vector3::new(0.2, 0.3, 0.4).norm() - r;
    assert_close(c.distance, expected, TOL, "corner");
    // Same, under arbitrary poses, and with random points.
    let mut rng = Rng(3);
    for _ in 0..300 {
        let pose = rng.pose(1.0);
        let p_solid = rng.point(1.5);
        let q = p_solid.coords.abs() - h;
        if q.max() <= 0.0 {
            continue;
        }
        let expected = q.map(|x| x.max(0.0)).norm();
        let p_world = pose * p_solid;
        let c = clearance_capsule_solid(&p_world, &p_world, 0.0, &solid, &pose);
        assert_close(c.distance, expected, TOL, "random point vs cuboid");
    }
}

#[test]
fn point_on_axis_beyond_truncated_cone_discs() {
    for (r_bottom, r_top) in [(0.8, 0.3), (0.3, 0.8), (0.8, 0.0), (0.0, 0.8), (0.5, 0.5)] {
        let solid = Solid::TruncatedCone {
            r_bottom,
            r_top,
            half_height: 0.4,
        };
        for gap in [1e-3, 0.1, 2.0] {
            let c = clearance_point(&Point3::new(0.0, 0.0, 0.4 + gap), 0.0, &solid);
            assert_close(c.distance, gap, TOL, "above the top");
            let c = clearance_point(&Point3::new(0.0, 0.0, -0.4 - gap), 0.0, &solid);
            assert_close(c.distance, gap, TOL, "below the bottom");
        }
    }
}

#[test]
fn point_beside_frustum_slanted_side() {
    // Generator from (ρ, z) = (1, −1) to (0.5, 1); point (1.5, 0.2) projects inside it.
    // Distance to the line: |(P − A) × u| = |0.5·2 − 1.2·(−0.5)| / √4.25 = 1.6 / √4.25.
    let solid = Solid::TruncatedCone {
        r_bottom: 1.0,
        r_top: 0.5,
        half_height: 1.0,
    };
    let expected = 1.6 / 4.25_f64.sqrt();
    let mut rng = Rng(4);
    for _ in 0..100 {
        let pose = rng.pose(1.0);
        let angle = rng.uniform(0.0, std::f64::consts::TAU);
        let link_radius = rng.uniform(0.0, 0.3);
        let p = pose * Point3::new(1.5 * angle.cos(), 1.5 * angle.sin(), 0.2);
        let c = clearance_capsule_solid(&p, &p, link_radius, &solid, &pose);
        assert_close(c.distance, expected - link_radius, TOL, "slanted side");
    }
    // A segment along the circle direction through that point is closest at its midpoint.
    let tangent = Vector3::new(0.0, 1.0, 0.0);
    let p = Point3::new(1.5, 0.0, 0.2);
    let c = clearance_capsule_solid(&(p - tangent), &(p + tangent), 0.0, &solid, &identity());
    assert_close(c.distance, expected, TOL, "segment beside the slanted side");
    assert!((c.point_on_link - p).norm() < 1e-6);
}

#[test]
fn ellipsoid_with_equal_axes_is_a_ball() {
    let mut rng = Rng(5);
    for _ in 0..300 {
        let radius = rng.uniform(0.05, 1.0);
        let pose = rng.pose(1.0);
        let (a, b) = (rng.point(2.5), rng.point(2.5));
        let link_radius = rng.uniform(0.0, 0.1);
        let ball = clearance_capsule_solid(&a, &b, link_radius, &Solid::Ball { radius }, &pose);
        if ball.distance <= 0.0 {
            continue;
        }
        let ellipsoid = Solid::Ellipsoid {
            semi_axes: Vector3::repeat(radius),
        };
        let c = clearance_capsule_solid(&a, &b, link_radius, &ellipsoid, &pose);
        assert_close(c.distance, ball.distance, TOL, "ellipsoid = ball");
    }
}

#[test]
fn superquadric_with_exponents_two_is_the_ellipsoid() {
    let mut rng = Rng(6);
    for _ in 0..300 {
        let semi_axes = rng.positive_vector(0.05, 1.0);
        let pose = rng.pose(1.0);
        let (a, b) = (rng.point(2.5), rng.point(2.5));
        let ellipsoid =
            clearance_capsule_solid(&a, &b, 0.0, &Solid::Ellipsoid { semi_axes }, &pose);
        if ellipsoid.distance <= 0.0 {
            continue;
        }
        let superquadric = Solid::Superquadric {
            semi_axes,
            exponents: Vector3::repeat(2.0),
        };
        let c = clearance_capsule_solid(&a, &b, 0.0, &superquadric, &pose);
        assert_close(c.distance, ellipsoid.distance, TOL, "superquadric(2,2,2)");
    }
}

#[test]
fn superquadric_with_large_exponents_approaches_the_cuboid() {
    let h = Vector3::new(0.3, 0.5, 0.7);
    let e = 1000.0;
    let superquadric = Solid::Superquadric {
        semi_axes: h,
        exponents: Vector3::repeat(e),
    };
    let cuboid = Solid::Cuboid { half_extents: h };
    // Box scaled by 3^{-1/e} ⊂ superquadric ⊂ box, so the distances differ by at most:
    let bound = (1.0 - 3f64.powf(-1.0 / e)) * h.norm();
    let mut rng = Rng(7);
    for _ in 0..300 {
        let pose = rng.pose(1.0);
        let (a, b) = (rng.point(2.5), rng.point(2.5));
        let to_box = clearance_capsule_solid(&a, &b, 0.0, &cuboid, &pose);
        if to_box.distance <= 0.0 {
            continue;
        }
        let to_sq = clearance_capsule_solid(&a, &b, 0.0, &superquadric, &pose);
        assert!(to_sq.distance >= to_box.distance - TOL);
        assert!(to_sq.distance <= to_box.distance + bound + TOL);
    }
    // On an axis the two surfaces touch: identical distances.
    let c = clearance_point(&Point3::new(0.0, 0.0, 1.0), 0.0, &superquadric);
    assert_close(c.distance, 0.3, TOL, "superquadric on axis");
}

#[test]
fn rigid_motion_leaves_the_distance_unchanged() {
    let mut rng = Rng(8);
    for _ in 0..500 {
        let solid = rng.solid();
        let pose = rng.pose(1.0);
        let (a, b) = (rng.point(2.5), rng.point(2.5));
        let link_radius = rng.uniform(0.0, 0.2);
        let motion = rng.pose(5.0);
        let before = clearance_capsule_solid(&a, &b, link_radius, &solid, &pose);
        let after = clearance_capsule_solid(
            &(motion * a),
            &(motion * b),
            link_radius,
            &solid,
            &(motion * pose),
        );
        if before.distance <= 0.0 {
            // Under penetration EPA's depth is only required to keep its sign.
            assert!(after.distance <= TOL);
            continue;
        }
        assert_close(after.distance, before.distance, TOL, "rigid motion");
    }
}

#[test]
fn contact_gives_a_non_positive_distance() {
    let mut rng = Rng(9);
    for _ in 0..300 {
        let solid = rng.solid();
        let pose = rng.pose(1.0);
        let centre = Point3::from(pose.translation.vector);
        // Through the centre.
        let dir = rng.vector(1.0);
        let c = clearance_capsule_solid(
            &(centre - dir),
            &(centre + dir),
            rng.uniform(0.0, 0.1),
            &solid,
            &pose,
        );
        assert!(c.distance <= 0.0, "{solid:?}: {}", c.distance);
        assert_close(
            (c.point_on_link - c.point_on_solid).norm(),
            -c.distance,
            1e-9,
            "points vs depth",
        );
    }
    // A capsule whose core is 0.1 away with radius 0.25 penetrates by exactly 0.15.
    let solid = Solid::Cuboid {
        half_extents: Vector3::new(0.5, 0.5, 0.5),
    };
    let (a, b) = (Point3::new(0.6, -0.2, 0.0), Point3::new(0.6, 0.2, 0.1));
    let c = clearance_capsule_solid(&a, &b, 0.25, &solid, &identity());
    assert_close(c.distance, -0.15, TOL, "capsule penetration");
    // A point inside the box: EPA's depth is the distance to the nearest face.
    let c = clearance_point(&Point3::new(0.35, 0.1, -0.2), 0.0, &solid);
    assert_close(c.distance, -0.15, 1e-9, "point inside a box");
    // A point inside a ball: exact.
    let c = clearance_point(
        &Point3::new(0.1, 0.2, 0.0),
        0.1,
        &Solid::Ball { radius: 1.0 },
    );
    assert_close(
        c.distance,
        -(1.0 - 5f64.sqrt() * 0.1) - 0.1,
        1e-12,
        "in a ball",
    );
}

#[test]
fn penetration_depth_is_the_distance_to_the_boundary() {
    let mut rng = Rng(16);
    let ball_like = Solid::Ellipsoid {
        semi_axes: Vector3::repeat(0.4),
    };
    let solids = [
        ball_like,
        Solid::Cuboid {
            half_extents: Vector3::new(0.3, 0.4, 0.5),
        },
        Solid::Cylinder {
            radius: 0.3,
            half_height: 0.5,
        },
        Solid::TruncatedCone {
            r_bottom: 0.4,
            r_top: 0.2,
            half_height: 0.5,
        },
        Solid::TruncatedCone {
            r_bottom: 0.4,
            r_top: 0.0,
            half_height: 0.5,
        },
    ];
    for solid in solids {
        let mut checked = 0;
        for _ in 0..400 {
            let pose = rng.pose(1.0);
            let p_solid = rng.point(0.5);
            // For a point, the penetration depth is the distance to the boundary.
            let inside = clearance_point(&p_solid, 0.0, &solid).distance < 0.0;
            if !inside {
                continue;
            }
            checked += 1;
            let link_radius = rng.uniform(0.0, 0.1);
            let p_world = pose * p_solid;
            let c = clearance_capsule_solid(&p_world, &p_world, link_radius, &solid, &pose);
            let depth = match solid {
                Solid::Ellipsoid { semi_axes } => semi_axes.x - p_solid.coords.norm(),
                _ => distance_to_boundary(&p_solid, &solid),
            };
            assert_close(
                c.distance,
                -depth - link_radius,
                TOL,
                &format!("depth of a point {solid:?} {p_solid}"),
            );
            assert_close(
                (c.point_on_link - c.point_on_solid).norm(),
                -c.distance,
                TOL,
                "points vs depth",
            );
        }
        assert!(checked > 20, "{solid:?}");
    }
    // A segment skewering a ball-like ellipsoid: depth R − distance(centre, segment).
    for _ in 0..200 {
        let pose = rng.pose(1.0);
        let (a, b) = (rng.point(1.0), rng.point(1.0));
        let centre = Point3::from(pose.translation.vector);
        let core = point_segment_distance(&centre, &a, &b);
        if core >= 0.4 {
            continue;
        }
        let c = clearance_capsule_solid(&a, &b, 0.05, &ball_like, &pose);
        assert_close(c.distance, core - 0.4 - 0.05, TOL, "segment through a ball");
    }
}

#[test]
fn projections_are_the_nearest_surface_points() {
    fn check<S: SupportMap + Projector>(shape: &S, solid: &Solid, rng: &mut Rng) {
        for _ in 0..100 {
            let p = to_parry(&rng.vector(2.0));
            let Some(q) = shape.project_outside(p) else {
                continue;
            };
            let nearest = (p - q).length();
            let q_na = Point3::from(from_parry(q));
            assert!(
                distance_to_boundary(&q_na, solid) < 1e-12,
                "{solid:?}: projection off the surface"
            );
            // Support points are surface points; none may be nearer.
            for _ in 0..300 {
                let y = shape.local_support_point(to_parry(&rng.vector(1.0)));
                assert!(
                    (p - y).length() >= nearest - 1e-12,
                    "{solid:?}: not nearest"
                );
            }
        }
    }
    let mut rng = Rng(17);
    for _ in 0..10 {
        let (r, h) = (rng.uniform(0.1, 1.0), rng.uniform(0.1, 1.0));
        let (r_b, r_t) = (rng.uniform(0.1, 1.0), rng.uniform(0.1, 1.0));
        let semi_axes = rng.positive_vector(0.1, 1.0);
        let exponents = rng.positive_vector(2.0, 12.0);
        check(
            &AxisZ::up(Cylinder::new(h, r)),
            &Solid::Cylinder {
                radius: r,
                half_height: h,
            },
            &mut rng,
        );
        check(
            &AxisZ::up(Cone::new(h, r)),
            &Solid::TruncatedCone {
                r_bottom: r,
                r_top: 0.0,
                half_height: h,
            },
            &mut rng,
        );
        check(
            &AxisZ::down(Cone::new(h, r)),
            &Solid::TruncatedCone {
                r_bottom: 0.0,
                r_top: r,
                half_height: h,
            },
            &mut rng,
        );
        check(
            &FrustumShape {
                r_bottom: r_b,
                r_top: r_t,
                half_height: h,
            },
            &Solid::TruncatedCone {
                r_bottom: r_b,
                r_top: r_t,
                half_height: h,
            },
            &mut rng,
        );
        check(
            &Cuboid::new(to_parry(&semi_axes)),
            &Solid::Cuboid {
                half_extents: semi_axes,
            },
            &mut rng,
        );
        check(
            &EllipsoidShape {
                semi_axes: to_parry(&semi_axes),
            },
            &Solid::Ellipsoid { semi_axes },
            &mut rng,
        );
        check(
            &SuperquadricShape::new(to_parry(&semi_axes), to_parry(&exponents)),
            &Solid::Superquadric {
                semi_axes,
                exponents,
            },
            &mut rng,
        );
    }
}

#[test]
fn closest_points_lie_on_the_surfaces() {
    let mut rng = Rng(10);
    let mut checked = 0;
    for _ in 0..800 {
        let solid = rng.solid();
        let pose = rng.pose(1.0);
        let (a, b) = (rng.point(2.5), rng.point(2.5));
        let link_radius = rng.uniform(0.0, 0.2);
        let c = clearance_capsule_solid(&a, &b, link_radius, &solid, &pose);
        if c.distance <= 0.0 {
            continue;
        }
        checked += 1;
        assert_close(
            (c.point_on_link - c.point_on_solid).norm(),
            c.distance,
            TOL,
            "witness distance",
        );
        assert_close(
            point_segment_distance(&c.point_on_link, &a, &b),
            link_radius,
            TOL,
            "point on the capsule",
        );
        let p_solid = pose.inverse_transform_point(&c.point_on_solid);
        assert!(
            distance_to_boundary(&p_solid, &solid) < TOL,
            "{solid:?}: off the surface by {:e}",
            distance_to_boundary(&p_solid, &solid)
        );
    }
    assert!(checked > 300);
}

/// Support point of a (sanitised) solid in its frame, through the shapes the query uses.
fn support(solid: &Solid, dir: Vector) -> Vector {
    to_parry(&solid.support_point(&from_parry(dir)))
}

#[test]
fn separating_plane_certifies_the_distance() {
    // With u the unit direction solid → link at the witnesses, every point of the capsule is
    // at least min(u·a, u·b) − r and every point of the solid at most h_S(u) along u, so
    // L = min(u·a, u·b) − r − h_S(u) <= true distance <= reported distance.
    let mut rng = Rng(18);
    let mut checked = 0;
    for i in 0..3000 {
        let mut solid = rng.solid();
        if i % 4 == 0 {
            // Flat and needle-like solids too.
            solid = match solid {
                Solid::Cuboid { half_extents } => Solid::Cuboid {
                    half_extents: Vector3::new(half_extents.x, 0.0, half_extents.z),
                },
                Solid::Ellipsoid { semi_axes } => Solid::Ellipsoid {
                    semi_axes: Vector3::new(0.0, semi_axes.y, semi_axes.z),
                },
                Solid::Superquadric {
                    semi_axes,
                    exponents,
                } => Solid::Superquadric {
                    semi_axes: Vector3::new(semi_axes.x, 0.0, semi_axes.z),
                    exponents,
                },
                Solid::Cylinder { half_height, .. } => Solid::Cylinder {
                    radius: 0.0,
                    half_height,
                },
                other => other,
            };
        }
        let pose = rng.pose(1.0);
        let (a, b) = if i % 5 == 0 {
            let p = rng.point(2.0);
            (p, p)
        } else {
            (rng.point(2.0), rng.point(2.0))
        };
        let link_radius = rng.uniform(0.0, 0.2);
        let c = clearance_capsule_solid(&a, &b, link_radius, &solid, &pose);
        if c.distance <= 1e-6 {
            continue;
        }
        checked += 1;
        let u_world = (c.point_on_link - c.point_on_solid).normalize();
        let u = to_parry(&pose.inverse_transform_vector(&u_world));
        let (a_solid, b_solid) = (
            to_parry(&pose.inverse_transform_point(&a).coords),
            to_parry(&pose.inverse_transform_point(&b).coords),
        );
        let lower = a_solid.dot(u).min(b_solid.dot(u)) - link_radius - support(&solid, u).dot(u);
        assert!(
            lower <= c.distance + 1e-12,
            "{solid:?}: {lower} > {}",
            c.distance
        );
        assert!(
            c.distance - lower <= TOL,
            "{solid:?}: not certified, gap {:e}",
            c.distance - lower
        );
    }
    assert!(checked > 1500);
}

#[test]
fn lower_bound_never_exceeds_the_distance() {
    let mut rng = Rng(11);
    for _ in 0..1000 {
        let solid = rng.solid();
        let pose = rng.pose(2.0);
        let (a, b) = (rng.point(3.0), rng.point(3.0));
        let link_radius = rng.uniform(0.0, 0.3);
        let exact = clearance_capsule_solid(&a, &b, link_radius, &solid, &pose).distance;
        let bound = clearance_lower_bound(&a, &b, link_radius, &solid, &pose);
        assert!(bound <= exact + 1e-12, "{solid:?}: {bound} > {exact}");
    }
}

#[test]
fn frustum_support_agrees_with_parry_cone_and_cylinder() {
    // Nearly-degenerate frusta go through our support map; the limits through parry's shapes.
    let mut rng = Rng(12);
    for _ in 0..200 {
        let pose = rng.pose(1.0);
        let (a, b) = (rng.point(2.5), rng.point(2.5));
        let (r, h) = (rng.uniform(0.1, 1.0), rng.uniform(0.1, 1.0));
        let pairs = [
            ((r, 0.0), (r, 1e-13)),
            ((0.0, r), (1e-13, r)),
            ((r, r), (r, r * (1.0 + 1e-13))),
        ];
        for ((rb0, rt0), (rb1, rt1)) in pairs {
            let exact = Solid::TruncatedCone {
                r_bottom: rb0,
                r_top: rt0,
                half_height: h,
            };
            let near = Solid::TruncatedCone {
                r_bottom: rb1,
                r_top: rt1,
                half_height: h,
            };
            let d0 = clearance_capsule_solid(&a, &b, 0.0, &exact, &pose).distance;
            let d1 = clearance_capsule_solid(&a, &b, 0.0, &near, &pose).distance;
            if d0 > 0.0 {
                assert_close(d1, d0, TOL, "frustum vs parry shape");
            }
        }
    }
}

#[test]
fn superquadric_support_is_on_the_surface_and_maximal() {
    let mut rng = Rng(13);
    for _ in 0..200 {
        let h = rng.positive_vector(0.1, 1.0);
        let e = rng.positive_vector(2.0, 20.0);
        let support = SuperquadricShape::new(to_parry(&h), to_parry(&e));
        let dir = to_parry(&rng.vector(1.0));
        let x = support.local_support_point(dir);
        let level: f64 = (0..3).map(|i| (x[i] / h[i]).abs().powf(e[i])).sum();
        assert_close(level, 1.0, 1e-13, "support on the surface");
        // No other surface point (pushed radially onto the surface) does better.
        for _ in 0..50 {
            let y = rng.vector(1.0);
            let level_y: f64 = (0..3).map(|i| (y[i] / h[i]).abs().powf(e[i])).sum();
            let gauge_guess = level_y.powf(1.0 / e.min());
            let y_on = y / gauge_guess;
            let level_on: f64 = (0..3).map(|i| (y_on[i] / h[i]).abs().powf(e[i])).sum();
            if level_on <= 1.0 {
                assert!(to_parry(&y_on).dot(dir) <= x.dot(dir) + 1e-12);
            }
        }
    }
    // Zero direction components give zero coordinates.
    let support = SuperquadricShape::new(Vector::new(0.3, 0.5, 0.7), Vector::new(2.5, 4.0, 7.0));
    let x = support.local_support_point(Vector::new(0.0, -2.0, 0.0));
    assert_eq!(x, Vector::new(0.0, -0.5, 0.0));
}

#[test]
fn bounding_radius_values() {
    assert_close(
        Solid::Ball { radius: 0.5 }.bounding_radius(),
        0.5,
        1e-15,
        "ball",
    );
    let cyl = Solid::Cylinder {
        radius: 0.3,
        half_height: 0.4,
    };
    assert_close(cyl.bounding_radius(), 0.5, 1e-15, "cylinder");
    let cone = Solid::TruncatedCone {
        r_bottom: 0.3,
        r_top: 0.1,
        half_height: 0.4,
    };
    assert_close(cone.bounding_radius(), 0.5, 1e-15, "frustum");
    let sq = Solid::Superquadric {
        semi_axes: Vector3::repeat(1.0),
        exponents: Vector3::repeat(4.0),
    };
    // Equal axes and exponents: the farthest point is on the diagonal, |x| = √3 · 3^{-1/4}.
    assert_close(
        sq.bounding_radius(),
        3f64.sqrt() * 3f64.powf(-0.25),
        1e-12,
        "sq",
    );
    let ellipsoid_like = Solid::Superquadric {
        semi_axes: Vector3::new(0.2, 0.9, 0.4),
        exponents: Vector3::repeat(2.0),
    };
    assert_close(ellipsoid_like.bounding_radius(), 0.9, 1e-15, "sq(2,2,2)");
    // Mixed exponents: compare with the farthest of many support points.
    let mut rng = Rng(14);
    for _ in 0..30 {
        let h = rng.positive_vector(0.1, 1.0);
        let e = Vector3::new(2.0, rng.uniform(2.0, 8.0), rng.uniform(2.0, 30.0));
        let radius = Solid::Superquadric {
            semi_axes: h,
            exponents: e,
        }
        .bounding_radius();
        let support = SuperquadricShape::new(to_parry(&h), to_parry(&e));
        let mut farthest = 0.0_f64;
        for _ in 0..20000 {
            let d = to_parry(&rng.vector(1.0));
            farthest = farthest.max(support.local_support_point(d).length());
        }
        assert!(farthest <= radius + 1e-12, "{farthest} > {radius}");
        assert!(farthest >= radius * (1.0 - 1e-3), "{farthest} << {radius}");
    }
}

#[test]
fn degenerate_inputs_stay_finite() {
    let solids = [
        Solid::Ball { radius: 0.0 },
        Solid::Ellipsoid {
            semi_axes: Vector3::new(0.5, 0.0, 0.2),
        },
        Solid::Cylinder {
            radius: 0.0,
            half_height: 0.5,
        },
        Solid::Cylinder {
            radius: 0.5,
            half_height: 0.0,
        },
        Solid::Cuboid {
            half_extents: Vector3::new(0.5, 0.5, 0.0),
        },
        Solid::Cuboid {
            half_extents: Vector3::zeros(),
        },
        Solid::TruncatedCone {
            r_bottom: 0.0,
            r_top: 0.0,
            half_height: 0.5,
        },
        Solid::TruncatedCone {
            r_bottom: -1.0,
            r_top: 0.3,
            half_height: -0.5,
        },
        Solid::Superquadric {
            semi_axes: Vector3::new(0.5, 0.0, 0.3),
            exponents: Vector3::new(1.0, 2.0, 1e300),
        },
        Solid::Superquadric {
            semi_axes: Vector3::new(0.5, 0.4, 0.3),
            exponents: Vector3::new(2.0, 2.0 + 1e-12, 1e6),
        },
    ];
    let mut rng = Rng(15);
    let segments = [
        (Point3::origin(), Point3::origin()),
        (Point3::new(0.0, 0.0, -1.0), Point3::new(0.0, 0.0, 1.0)),
        (Point3::new(-1.0, 0.0, 0.0), Point3::new(1.0, 0.0, 0.0)),
        (Point3::new(0.2, 0.1, 0.0), Point3::new(0.2, 0.1, 0.0)),
        (Point3::new(3.0, 0.0, 0.0), Point3::new(3.0, 0.0, 0.0)),
    ];
    for solid in solids {
        for (a, b) in segments {
            for radius in [0.0, 0.1] {
                for scale in [1.0, 1e-200, 1e200, 1e300] {
                    let solid = solid.scaled(scale);
                    let (a, b) = (a * scale, b * scale);
                    let c = clearance_capsule_solid(&a, &b, radius * scale, &solid, &identity());
                    assert!(c.distance.is_finite(), "{solid:?} {a} {b}");
                    assert!(c.point_on_link.iter().all(|x| x.is_finite()));
                    assert!(c.point_on_solid.iter().all(|x| x.is_finite()));
                    let lb = clearance_lower_bound(&a, &b, radius * scale, &solid, &identity());
                    assert!(lb.is_finite());
                }
            }
        }
        for _ in 0..50 {
            let pose = rng.pose(1.0);
            let (a, b) = (rng.point(1.5), rng.point(1.5));
            let c = clearance_capsule_solid(&a, &b, 0.05, &solid, &pose);
            assert!(c.distance.is_finite(), "{solid:?}");
        }
    }
    // Non-finite input: NaN out, no panic.
    let c = clearance_capsule_solid(
        &Point3::new(f64::NAN, 0.0, 0.0),
        &Point3::origin(),
        0.1,
        &Solid::Ball { radius: 1.0 },
        &identity(),
    );
    assert!(c.distance.is_nan());
}
