use super::*;
use approx::assert_relative_eq;
use proptest::prelude::*;

fn all_kinds() -> Vec<Primitive> {
    vec![
        Primitive::Sphere { radius: 0.5 },
        Primitive::Ellipsoid {
            semi_axes: [0.3, 0.5, 0.7],
        },
        Primitive::Cylinder {
            radius: 0.3,
            half_height: 0.4,
        },
        Primitive::Cuboid {
            half_extents: [0.2, 0.3, 0.4],
        },
        Primitive::Superquadric {
            semi_axes: [0.3, 0.4, 0.5],
            half_exponents: [1.0, 1.5, 2.25],
        },
        Primitive::ConePaper { d: 0.3, c: 0.25 },
        Primitive::TruncatedCone {
            r_mid: 0.225,
            slope: -0.1875,
            half_height: 0.4,
        },
    ]
}

/// A cylinder (radius `r`, half-height 0.4) with a truncated cone stacked off its axis, the cone
/// tilted by `tilt` about x: the kernels' tests' stack (0: only translated, the cylinder + cone
/// kernel's structure).
pub(super) fn cylinder_and_cone(r: f64, tilt: f64) -> [(Primitive, Isometry3<f64>); 2] {
    [
        (
            Primitive::Cylinder {
                radius: r,
                half_height: 0.4,
            },
            Isometry3::identity(),
        ),
        (
            Primitive::TruncatedCone {
                r_mid: 0.2,
                slope: -0.2,
                half_height: 0.3,
            },
            Isometry3::new(Vector3::new(0.0, 0.1, 0.7), Vector3::new(tilt, 0.0, 0.0)),
        ),
    ]
}

fn central_gradient(implicit: &Implicit, p: &Vector3<f64>) -> Vector3<f64> {
    let h = 1e-6;
    Vector3::from_fn(|i, _| {
        let mut a = *p;
        let mut b = *p;
        a[i] += h;
        b[i] -= h;
        (implicit.value(&a) - implicit.value(&b)) / (2.0 * h)
    })
}

/// A point with S = 0 on a superquadric: |uᵢ| = wᵢ^(1/eᵢ) with Σwᵢ = 1.
fn superquadric_surface_point(implicit: &Implicit, w: [f64; 3], signs: [bool; 3]) -> Vector3<f64> {
    let Implicit::Superquadric { inv_h, exponents } = implicit else {
        unreachable!()
    };
    let total: f64 = w.iter().sum();
    Vector3::from_fn(|i, _| {
        let u = (w[i] / total).powf(1.0 / exponents[i].value());
        let s = if signs[i] { -1.0 } else { 1.0 };
        s * u / inv_h[i]
    })
}

proptest! {
    #[test]
    fn s_is_zero_on_superquadric_surfaces(
        kind in 0usize..5, w in proptest::array::uniform3(0.01..1.0f64),
        signs in proptest::array::uniform3(any::<bool>()), enclosing in any::<bool>(),
    ) {
        let envelope = if enclosing { Envelope::Enclosing } else { Envelope::Paper };
        let implicit = all_kinds()[kind].implicit(envelope);
        let p = superquadric_surface_point(&implicit, w, signs);
        prop_assert!(implicit.value(&p).abs() < 1e-12, "S = {}", implicit.value(&p));
    }

    #[test]
    fn s_is_zero_on_cone_surfaces(t in -0.99..0.99f64, phi in 0.0..std::f64::consts::TAU, kind in 5usize..7, enclosing in any::<bool>()) {
        let envelope = if enclosing { Envelope::Enclosing } else { Envelope::Paper };
        let implicit = all_kinds()[kind].implicit(envelope);
        let Implicit::Cone { r_mid, slope, radial_scale, inv_c, cap } = implicit else { unreachable!() };
        let z = t / inv_c;
        let r = radial_scale * (r_mid + slope * z);
        prop_assume!(r > 1e-3);
        let rho = r * (1.0 - (z * inv_c).powi(8)).sqrt();
        let p = Vector3::new(rho * phi.cos(), rho * phi.sin(), z);
        // The apex cap's ball, where it reaches the surface, can only lower S there.
        let s = implicit.value(&p);
        if (p - Vector3::new(0.0, 0.0, cap.z)).norm() > cap.radius() * (1.0 + 1e-9) {
            prop_assert!(s.abs() < 1e-12, "S = {s}");
        } else {
            prop_assert!(s < 1e-12, "S = {s}");
        }
    }

    #[test]
    fn gradient_matches_central_differences(
        kind in 0usize..7, x in -0.8..0.8f64, y in -0.8..0.8f64, z in -0.8..0.8f64, enclosing in any::<bool>(),
    ) {
        let envelope = if enclosing { Envelope::Enclosing } else { Envelope::Paper };
        let implicit = all_kinds()[kind].implicit(envelope);
        let p = Vector3::new(x, y, z);
        let (s, g) = implicit.value_gradient(&p);
        prop_assume!(s < CONE_APEX_SENTINEL);
        if let Implicit::Cone { r_mid, slope, radial_scale, .. } = implicit {
            // Keep away from the apex, where S is not differentiable.
            prop_assume!(radial_scale * (r_mid + slope * z) > 0.05);
        }
        let fd = central_gradient(&implicit, &p);
        let scale = g.norm().max(1.0);
        prop_assert!((g - fd).norm() <= 1e-5 * scale, "analytic {g:?} vs differences {fd:?}");
    }

    #[test]
    fn s_and_gradient_stay_finite_for_any_finite_point(
        kind in 0usize..7, x in -1e300..1e300f64, y in -1e300..1e300f64, z in -1e300..1e300f64,
    ) {
        for envelope in [Envelope::Paper, Envelope::Enclosing] {
            let (s, g) = all_kinds()[kind].implicit(envelope).value_gradient(&Vector3::new(x, y, z));
            prop_assert!(s.is_finite() && g.iter().all(|v| v.is_finite()), "S = {s}, ∇S = {g:?}");
        }
    }
}

#[test]
fn huge_points_are_far_outside_not_infinite() {
    let implicit = Primitive::Cuboid {
        half_extents: [0.1, 0.1, 0.1],
    }
    .implicit(Envelope::Paper);
    let (s, g) = implicit.value_gradient(&Vector3::new(1e200, -1e200, f64::MAX));
    assert!(s.is_finite() && s > 1e299);
    assert!(g.iter().all(|v| v.is_finite()));
}

#[test]
fn the_gradient_is_zero_exactly_where_the_sum_is_clamped() {
    // A unit sphere at (a, a, 0): Σ = 2a², clamped from 1e300 on.
    let sphere = Primitive::Sphere { radius: 1.0 }.implicit(Envelope::Paper);
    for (a2, clamped) in [
        (0.49e300, false),
        (0.4999e300, false),
        (0.5001e300, true),
        (0.6e300, true),
    ] {
        let a = f64::sqrt(a2);
        let (s, g) = sphere.value_gradient(&Vector3::new(a, a, 0.0));
        assert_eq!(s == TERM_CAP, clamped, "a² = {a2:e}: S = {s:e}");
        assert_eq!(g == Vector3::zeros(), clamped, "a² = {a2:e}: ∇S = {g:?}");
        assert!(g.iter().all(|c| c.is_finite()));
    }
}

#[test]
fn the_cone_gradient_is_finite_next_to_the_apex() {
    // r(z) = 0.225 − 0.1875·z: the apex at z = 1.2. Approaching it, 1/r overflows the radial
    // derivatives wherever S is still below the clamp; on the axis the ratio is 0 (not 0/0).
    let cone = Implicit::Cone {
        r_mid: 0.225,
        slope: -0.1875,
        radial_scale: 1.0,
        inv_c: 0.5,
        cap: ApexCap::OFF,
    };
    let mut below_the_clamp = 0;
    for gap in [1e-3, 1e-9, 1e-15, 1e-100, 1e-160, 1e-200, 1e-300, 1e-320] {
        let z = 1.2 - gap;
        let r = 0.225 - 0.1875 * z;
        for rho in [0.0, 1e-310, r * 1e-3, r, r * 1e100, r * 1e149, 1e-100, 1.0] {
            let (s, g) = cone.value_gradient(&Vector3::new(rho, 0.0, z));
            assert!(
                s.is_finite() && s <= TERM_CAP,
                "gap {gap:e}, ρ {rho:e}: S = {s:e}"
            );
            assert!(
                g.iter().all(|c| c.is_finite()),
                "gap {gap:e}, ρ {rho:e}: ∇S = {g:?}"
            );
            if s < CONE_APEX_SENTINEL && rho > 0.0 {
                below_the_clamp += 1;
                assert!(g.x > 0.0 && g.z > 0.0, "gap {gap:e}, ρ {rho:e}: ∇S = {g:?}");
            }
        }
    }
    assert!(below_the_clamp > 10, "{below_the_clamp}");
}

#[test]
fn beyond_a_cone_apex_is_outside_not_a_mirrored_cone() {
    // The paper's cone r(z) = z + d has its apex at z = −d; below it the formula would describe a
    // second, mirrored cone and call (0, 0, −d − 0.05) "inside".
    let cone = Primitive::ConePaper { d: 0.1, c: 0.4 }.implicit(Envelope::Paper);
    let p = Vector3::new(0.0, 0.0, -0.15);
    let raw = (0.0 / (p.z + 0.1f64).powi(2)) + (p.z / 0.4f64).powi(8) - 1.0;
    assert!(raw < 0.0, "the raw formula says inside");
    let (s, g) = cone.value_gradient(&p);
    assert_eq!(s, CONE_APEX_SENTINEL);
    assert_eq!(g, Vector3::zeros());
}

#[test]
fn paper_cylinder_does_not_contain_its_rim_and_holds_eight_ninths() {
    let cyl = Primitive::Cylinder {
        radius: 0.3,
        half_height: 0.4,
    };
    let paper = cyl.implicit(Envelope::Paper);
    // The rim: S = 1 + 1 − 1 = 1 > 0 (outside).
    assert_relative_eq!(
        paper.value(&Vector3::new(0.3, 0.0, 0.4)),
        1.0,
        epsilon = 1e-15
    );
    // The rim pokes out: along the rim's diagonal ray the surface is reached at a fraction f of the way
    // to the rim with f²·(1 + f⁶) = 1; the gap is the rest of the ray.
    let mut f: f64 = 0.9;
    for _ in 0..60 {
        let g = f * f + f.powi(8) - 1.0;
        let dg = 2.0 * f + 8.0 * f.powi(7);
        f -= g / dg;
    }
    let gap = (1.0 - f) * (0.3f64).hypot(0.4);
    assert!((gap - 0.074).abs() < 0.0015, "rim gap {gap} m");
    // Volume of the superquadric inside the cylinder, on a grid: 8/9 of it.
    let n = 120;
    let (mut inside_true, mut inside_both) = (0usize, 0usize);
    for i in 0..n {
        for j in 0..n {
            for k in 0..n {
                let p = Vector3::new(
                    (i as f64 + 0.5) / n as f64 * 0.3,
                    (j as f64 + 0.5) / n as f64 * 0.3,
                    (k as f64 + 0.5) / n as f64 * 0.4,
                );
                if p.x.hypot(p.y) <= 0.3 {
                    inside_true += 1;
                    if paper.value(&p) <= 0.0 {
                        inside_both += 1;
                    }
                }
            }
        }
    }
    let ratio = inside_both as f64 / inside_true as f64;
    assert!(
        (ratio - 8.0 / 9.0).abs() < 0.01,
        "holds {ratio} of the cylinder"
    );
}

/// Points densely covering the surface of a primitive's true solid (in the primitive frame).
fn true_surface(shape: &Primitive) -> Vec<Vector3<f64>> {
    let n = 60;
    let mut pts = Vec::new();
    let ring = |r: f64, z: f64, pts: &mut Vec<Vector3<f64>>| {
        for a in 0..4 * n {
            let phi = a as f64 / (4 * n) as f64 * std::f64::consts::TAU;
            pts.push(Vector3::new(r * phi.cos(), r * phi.sin(), z));
        }
    };
    match *shape {
        Primitive::Cylinder {
            radius,
            half_height,
        } => {
            for k in 0..=n {
                let z = -half_height + 2.0 * half_height * k as f64 / n as f64;
                ring(radius, z, &mut pts);
            }
            for k in 0..=n {
                ring(radius * k as f64 / n as f64, half_height, &mut pts);
                ring(radius * k as f64 / n as f64, -half_height, &mut pts);
            }
        }
        Primitive::Cuboid { half_extents: h } => {
            for a in 0..=n {
                for b in 0..=n {
                    let u = -1.0 + 2.0 * a as f64 / n as f64;
                    let v = -1.0 + 2.0 * b as f64 / n as f64;
                    for s in [-1.0, 1.0] {
                        pts.push(Vector3::new(s * h[0], u * h[1], v * h[2]));
                        pts.push(Vector3::new(u * h[0], s * h[1], v * h[2]));
                        pts.push(Vector3::new(u * h[0], v * h[1], s * h[2]));
                    }
                }
            }
        }
        Primitive::ConePaper { .. } | Primitive::TruncatedCone { .. } => {
            let (solid, offset) = shape.true_solid();
            let Solid::TruncatedCone {
                r_bottom,
                r_top,
                half_height,
            } = solid
            else {
                unreachable!()
            };
            for k in 0..=n {
                let t = k as f64 / n as f64;
                ring(
                    r_bottom + (r_top - r_bottom) * t,
                    offset - half_height + 2.0 * half_height * t,
                    &mut pts,
                );
                ring(r_bottom * t, offset - half_height, &mut pts);
                ring(r_top * t, offset + half_height, &mut pts);
            }
        }
        _ => unreachable!("only the shapes whose superquadric is not exact"),
    }
    pts
}

#[test]
fn enclosing_envelopes_contain_the_true_solids() {
    let shapes = [
        Primitive::Cylinder {
            radius: 0.3,
            half_height: 0.4,
        },
        Primitive::Cylinder {
            radius: 1.2,
            half_height: 0.05,
        },
        Primitive::Cuboid {
            half_extents: [0.2, 0.3, 0.4],
        },
        Primitive::Cuboid {
            half_extents: [1.0, 1.0, 1.0],
        },
        Primitive::ConePaper { d: 0.3, c: 0.25 },
        Primitive::ConePaper { d: 0.1, c: 0.4 }, // apex inside |z| ≤ c
        Primitive::TruncatedCone {
            r_mid: 0.225,
            slope: -0.1875,
            half_height: 0.4,
        },
        Primitive::TruncatedCone {
            r_mid: 0.2,
            slope: 0.9,
            half_height: 0.5,
        },
    ];
    for shape in shapes {
        let enclosing = shape.implicit(Envelope::Enclosing);
        let paper = shape.implicit(Envelope::Paper);
        let surface = true_surface(&shape);
        let worst = surface
            .iter()
            .map(|p| enclosing.value(p))
            .fold(f64::MIN, f64::max);
        assert!(
            worst <= 0.0,
            "{shape:?}: enclosing envelope leaves a surface point at S = {worst}"
        );
        let worst_paper = surface
            .iter()
            .map(|p| paper.value(p))
            .fold(f64::MIN, f64::max);
        assert!(
            worst_paper > 0.5,
            "{shape:?}: the paper's envelope should not contain the solid"
        );
    }
}

#[test]
fn cuboid_corners_stick_out_of_the_paper_envelope_by_0_22_a() {
    // Along the diagonal the paper's cube surface is at 3^(−1/8)·a per axis; the corner at a.
    let a = 1.0;
    let paper = Primitive::Cuboid {
        half_extents: [a; 3],
    }
    .implicit(Envelope::Paper);
    let t = 3f64.powf(-0.125);
    assert!(paper.value(&Vector3::new(t, t, t)).abs() < 1e-14);
    let gap = (1.0 - t) * 3f64.sqrt() * a;
    assert!((gap - 0.22 * a).abs() < 0.005, "corner gap {gap}");
}

#[test]
fn validation_names_the_field() {
    let cases = [
        (Primitive::Sphere { radius: 0.0 }, "radius"),
        (Primitive::Sphere { radius: f64::NAN }, "radius"),
        (
            Primitive::Cylinder {
                radius: 0.3,
                half_height: -1.0,
            },
            "half_height",
        ),
        (
            Primitive::Cuboid {
                half_extents: [0.1, f64::INFINITY, 0.1],
            },
            "half_extents[1]",
        ),
        (
            Primitive::Superquadric {
                semi_axes: [0.1; 3],
                half_exponents: [1.0, 0.5, 1.0],
            },
            "half_exponents[1]",
        ),
        (Primitive::ConePaper { d: -0.5, c: 0.2 }, "d"),
        (
            Primitive::TruncatedCone {
                r_mid: f64::NAN,
                slope: 0.0,
                half_height: 0.2,
            },
            "r_mid",
        ),
    ];
    for (shape, field) in cases {
        let err = shape.validate().unwrap_err();
        assert!(
            err.to_string().starts_with(&format!("{field}:")),
            "{err} should name {field}"
        );
    }
    let err = ObstacleShape::new(
        &[(Primitive::Sphere { radius: -1.0 }, Isometry3::identity())],
        0.1,
        1.0,
        Envelope::Paper,
    )
    .unwrap_err();
    assert!(err.to_string().starts_with("primitives[0].radius:"));
    let err = ObstacleShape::single(Primitive::Sphere { radius: 1.0 }, 0.1, 0.0, Envelope::Paper)
        .unwrap_err();
    assert!(err.to_string().starts_with("weight:"));
    assert!(ObstacleShape::new(&[], 0.1, 1.0, Envelope::Paper).is_err());
}

#[test]
fn integer_exponents_take_the_fast_path() {
    for shape in all_kinds()
        .into_iter()
        .filter(|s| !matches!(s, Primitive::Superquadric { .. }))
    {
        assert!(shape.implicit(Envelope::Paper).is_integer(), "{shape:?}");
    }
    let odd = Primitive::Superquadric {
        semi_axes: [0.3; 3],
        half_exponents: [1.0, 1.5, 2.0],
    };
    assert!(
        odd.implicit(Envelope::Paper).is_integer(),
        "2m = 3 is an integer exponent"
    );
    let general = Primitive::Superquadric {
        semi_axes: [0.3; 3],
        half_exponents: [1.3, 1.0, 2.0],
    };
    assert!(!general.implicit(Envelope::Paper).is_integer());
}

#[test]
fn obstacle_value_is_the_minimum_over_offset_primitives() {
    let sphere = Primitive::Sphere { radius: 0.5 };
    let offset = Isometry3::translation(0.0, 0.0, 2.0);
    let obstacle = ObstacleShape::new(
        &[(sphere, Isometry3::identity()), (sphere, offset)],
        0.0,
        1.0,
        Envelope::Paper,
    )
    .unwrap();
    let (s, j) = obstacle.value(&Vector3::new(0.0, 0.0, 1.9));
    assert_eq!(j, 1);
    assert_relative_eq!(s, (0.1f64 / 0.5).powi(2) - 1.0, epsilon = 1e-14);
    // Ties go to the first primitive.
    assert_eq!(obstacle.value(&Vector3::new(0.0, 0.0, 1.0)).1, 0);
}

#[test]
fn bounding_radius_contains_both_envelopes() {
    for shape in all_kinds() {
        for envelope in [Envelope::Paper, Envelope::Enclosing] {
            let r = shape.bounding_radius(envelope);
            let implicit = shape.implicit(envelope);
            for k in 0..500 {
                let dir = Vector3::new(
                    (k as f64 * 0.37).sin(),
                    (k as f64 * 0.91).cos(),
                    (k as f64 * 0.13).sin(),
                )
                .normalize();
                let p = dir * r * 1.000001;
                assert!(
                    implicit.value(&p) > 0.0,
                    "{shape:?} {envelope:?}: point at the bounding radius is inside"
                );
            }
        }
    }
}
