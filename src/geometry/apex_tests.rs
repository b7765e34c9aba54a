//! The apex cap ([`ApexCap`]): under the enclosing envelope S is continuous across a cone's apex
//! plane and grows past it, the envelope still contains the true solid, the cap stays near the
//! solid, every kernel agrees with the scalar to the bit, and the paper's envelope keeps its
//! sentinel.

use super::wide::{Batches, point_major_everywhere};
use super::*;
use nalgebra::{Translation3, UnitQuaternion};
use proptest::prelude::*;

/// Three cones in one body, far apart, each offset and rotated: the paper's pointed cone (apex
/// inside its height, at z = −0.1), the paper's hybrid frustum narrowing toward +z (apex outside,
/// at z = 0.6) and a frustum narrowing toward −z (apex at z = −0.4, its end at −0.3).
fn cones() -> [(Primitive, Isometry3<f64>); 3] {
    let pose = |t: [f64; 3], r: [f64; 3]| {
        Isometry3::from_parts(
            Translation3::new(t[0], t[1], t[2]),
            UnitQuaternion::from_euler_angles(r[0], r[1], r[2]),
        )
    };
    [
        (
            Primitive::ConePaper { d: 0.1, c: 0.4 },
            pose([1.5, 0.0, 0.0], [0.4, -0.7, 1.1]),
        ),
        (
            Primitive::TruncatedCone {
                r_mid: 0.225,
                slope: -0.375,
                half_height: 0.2,
            },
            pose([-1.5, 0.0, 0.2], [-0.3, 0.5, 0.2]),
        ),
        (
            Primitive::TruncatedCone {
                r_mid: 0.2,
                slope: 0.5,
                half_height: 0.3,
            },
            pose([0.0, 1.5, -0.1], [2.0, 0.1, -0.6]),
        ),
    ]
}

/// All three in one body (the kernels' test, the solid's).
fn body(envelope: Envelope) -> ObstacleShape {
    ObstacleShape::new(&cones(), 0.1, 1.0, envelope).unwrap()
}

/// One cone alone in a body, at its pose (S far from a small cap is larger than near another,
/// larger primitive: where S grows, one primitive is asked).
fn alone(cone: &(Primitive, Isometry3<f64>), envelope: Envelope) -> ObstacleShape {
    ObstacleShape::new(std::slice::from_ref(cone), 0.1, 1.0, envelope).unwrap()
}

/// The cone's parameters (r_mid, slope, c).
fn parameters(shape: &Primitive) -> (f64, f64, f64) {
    match *shape {
        Primitive::ConePaper { d, c } => (d, 1.0, c),
        Primitive::TruncatedCone {
            r_mid,
            slope,
            half_height,
        } => (r_mid, slope, half_height),
        _ => unreachable!("a cone"),
    }
}

/// In the body frame: the apex, the unit axis pointing past it (away from the solid), and two
/// unit vectors spanning the apex plane.
fn apex_frame(shape: &Primitive, pose: &Isometry3<f64>) -> [Vector3<f64>; 4] {
    let (r_mid, slope, _) = parameters(shape);
    let apex = pose * nalgebra::Point3::new(0.0, 0.0, -r_mid / slope);
    let out = pose.rotation * Vector3::new(0.0, 0.0, -slope.signum());
    [
        apex.coords,
        out,
        pose.rotation * Vector3::x(),
        pose.rotation * Vector3::y(),
    ]
}

/// max S − min S over a grid of 9³ points in the cube of half-width `half` about `centre`
/// (body frame).
fn oscillation(shape: &ObstacleShape, centre: &Vector3<f64>, half: f64) -> f64 {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for i in -4..=4 {
        for j in -4..=4 {
            for k in -4..=4 {
                let step = Vector3::new(i as f64, j as f64, k as f64) * (half / 4.0);
                let s = shape.value(&(centre + step)).0;
                lo = lo.min(s);
                hi = hi.max(s);
            }
        }
    }
    hi - lo
}

#[test]
fn the_enclosing_envelope_is_continuous_across_a_cone_apex() {
    for cone in cones() {
        let (prim, pose) = cone;
        let shape = alone(&cone, Envelope::Enclosing);
        let [apex, _, e1, e2] = apex_frame(&prim, &pose);
        // The apex itself, and points of the apex plane off the axis (where the cone's S goes to
        // +∞ on one side and the sentinel held on the other).
        for centre in [apex, apex + 0.05 * e1, apex + 0.2 * (e1 + e2).normalize()] {
            let s = shape.value(&centre).0;
            assert!(s < 1e4, "{prim:?} at {centre:?}: S = {s:e}");
            let mut previous = f64::INFINITY;
            for half in [1e-2, 1e-3, 1e-4, 1e-5] {
                let osc = oscillation(&shape, &centre, half);
                assert!(
                    osc <= 0.3 * previous + 1e-9,
                    "{prim:?} at {centre:?}: S varies by {osc:e} within {half:e} m \
                     (by {previous:e} within ten times that)"
                );
                previous = osc;
            }
            assert!(
                previous <= 1e-3 * (1.0 + s.abs()),
                "{prim:?} at {centre:?}: S = {s:e} varies by {previous:e} within 1e-5 m"
            );
        }
    }
}

#[test]
fn s_grows_with_distance_past_a_cone_apex() {
    for cone in cones() {
        let (prim, pose) = cone;
        let shape = alone(&cone, Envelope::Enclosing);
        let [apex, out, e1, e2] = apex_frame(&prim, &pose);
        for tilt in [0.0f64, 30.0, 60.0, 89.0] {
            for turn in [0.0f64, 2.0, 4.0] {
                let across = e1 * turn.cos() + e2 * turn.sin();
                let ray = out * tilt.to_radians().cos() + across * tilt.to_radians().sin();
                let mut previous = shape.value(&apex).0;
                let mut t = 1e-4;
                while t < 0.6 {
                    let s = shape.value(&(apex + ray * t)).0;
                    assert!(
                        s > previous && s < 1e4,
                        "{prim:?}, {tilt}° off the axis: S = {s:e} at {t} m past the apex, \
                         {previous:e} before"
                    );
                    previous = s;
                    t *= 1.5;
                }
            }
        }
    }
}

#[test]
fn the_enclosing_cone_with_its_cap_contains_the_true_solid() {
    let shape = body(Envelope::Enclosing);
    let mut sampled = 0;
    for (prim, pose) in cones() {
        let (solid, offset) = prim.true_solid();
        let Solid::TruncatedCone {
            r_bottom,
            r_top,
            half_height,
        } = solid
        else {
            unreachable!("a cone's solid is a frustum")
        };
        let radius =
            |z: f64| r_bottom + (r_top - r_bottom) * (z + half_height) / (2.0 * half_height);
        for i in 0..=40 {
            // The side (denser near either end, the apex among them), then both end discs.
            let u = i as f64 / 40.0;
            let z =
                -half_height + 2.0 * half_height * (0.5 - 0.5 * (std::f64::consts::PI * u).cos());
            for k in 0..24 {
                let phi = k as f64 * std::f64::consts::TAU / 24.0;
                let (c, s) = (phi.cos(), phi.sin());
                let side = Vector3::new(radius(z) * c, radius(z) * s, z + offset);
                let bottom = Vector3::new(u * r_bottom * c, u * r_bottom * s, offset - half_height);
                let top = Vector3::new(u * r_top * c, u * r_top * s, offset + half_height);
                for p in [side, bottom, top] {
                    let s = shape.value(&(pose * nalgebra::Point3::from(p)).coords).0;
                    assert!(s <= 1e-9, "{prim:?}: S = {s:e} at {p:?} of the solid");
                    sampled += 1;
                }
            }
        }
    }
    assert!(sampled > 8000);
}

#[test]
fn the_paper_envelope_keeps_the_sentinel_past_the_apex_in_every_kernel() {
    for cone in cones() {
        let (prim, pose) = cone;
        let paper = alone(&cone, Envelope::Paper);
        let enclosing = alone(&cone, Envelope::Enclosing);
        let [apex, out, e1, _] = apex_frame(&prim, &pose);
        for t in [1e-3, 0.01, 0.1, 0.3] {
            let p = apex + (out + 0.5 * e1).normalize() * t;
            let (s, j) = paper.value(&p);
            assert_eq!(s, CONE_APEX_SENTINEL, "{prim:?}, {t} m past the apex");
            assert_eq!(paper.gradient_body(j, &p), Vector3::zeros());
            // The kernels, one point at a time at the body's pose (identity).
            let m = point_major_everywhere(&paper, &Isometry3::identity(), &[p]).unwrap();
            assert_eq!(m.value, CONE_APEX_SENTINEL);
            let batched = [paper.clone(), paper.clone(), paper.clone()];
            let poses = [Isometry3::identity(); 3];
            let (mut d_tilde, mut d_hat, mut closest) = (Vec::new(), Vec::new(), Vec::new());
            Batches::default().pseudo_distances(
                &batched,
                &poses,
                &[p],
                &mut d_tilde,
                &mut d_hat,
                &mut closest,
            );
            assert_eq!(d_tilde, vec![CONE_APEX_SENTINEL - 0.1; 3]);
            // The enclosing envelope sees the point.
            assert!(enclosing.value(&p).0 < 1e4, "{prim:?}, {t} m past the apex");
        }
    }
}

#[test]
fn every_kernel_agrees_with_the_scalar_around_the_apex_to_the_bit() {
    for envelope in [Envelope::Enclosing, Envelope::Paper] {
        let shape = body(envelope);
        // Four obstacles of the same structure (a batch of the wide kernel), posed apart.
        let shapes = vec![shape.clone(); 4];
        let poses: Vec<Isometry3<f64>> = (0..4)
            .map(|i| {
                let f = i as f64;
                Isometry3::from_parts(
                    Translation3::new(0.3 * f, -0.2 * f, 0.1 * f),
                    UnitQuaternion::from_euler_angles(0.2 * f, -0.1 * f, 0.3 * f),
                )
            })
            .collect();
        let mut batches = Batches::default();
        let (mut d_tilde, mut d_hat, mut closest) = (Vec::new(), Vec::new(), Vec::new());
        for (prim, pose) in cones() {
            let [apex, out, e1, e2] = apex_frame(&prim, &pose);
            for i in -3..=3 {
                for j in -3..=3 {
                    for k in -3..=3 {
                        let along = [0.0, 1e-12, 1e-6, 1e-3, 0.01, 0.1, 0.4][(i + 3) as usize];
                        let sign = if k < 0 { -1.0 } else { 1.0 };
                        let p_body = apex
                            + out * (sign * along)
                            + e1 * (0.02 * j as f64)
                            + e2 * (1e-4 * (k * k) as f64);
                        for (o, pose_base_body) in poses.iter().enumerate() {
                            let p = pose_base_body * nalgebra::Point3::from(p_body);
                            let (r, c) = (
                                pose_base_body.rotation.to_rotation_matrix().into_inner(),
                                pose_base_body.translation.vector,
                            );
                            let (want, primitive) =
                                shape.value(&inverse_transform(&r, &c, &p.coords));
                            let m = point_major_everywhere(&shape, pose_base_body, &[p.coords])
                                .unwrap();
                            assert_eq!(
                                (m.value.to_bits(), m.primitive),
                                (want.to_bits(), primitive),
                                "{envelope:?} {prim:?}: point-major kernel at {p_body:?}"
                            );
                            batches.pseudo_distances(
                                &shapes,
                                &poses,
                                &[p.coords],
                                &mut d_tilde,
                                &mut d_hat,
                                &mut closest,
                            );
                            assert_eq!(
                                (d_tilde[o].to_bits(), closest[o].1),
                                (shape.pseudo_distance(want).0.to_bits(), primitive),
                                "{envelope:?} {prim:?}: wide kernel at {p_body:?}"
                            );
                        }
                    }
                }
            }
        }
    }
}

#[test]
fn the_cap_gradient_matches_central_differences_past_the_apex() {
    for cone in cones() {
        let (prim, pose) = cone;
        let shape = alone(&cone, Envelope::Enclosing);
        let [apex, out, e1, _] = apex_frame(&prim, &pose);
        for t in [0.01, 0.1, 0.3] {
            let p = apex + (out + 0.3 * e1).normalize() * t;
            let (_, j) = shape.value(&p);
            let g = shape.gradient_body(j, &p);
            let h = 1e-6;
            let fd = Vector3::from_fn(|i, _| {
                let mut a = p;
                let mut b = p;
                a[i] += h;
                b[i] -= h;
                (shape.value(&a).0 - shape.value(&b).0) / (2.0 * h)
            });
            assert!(
                g.norm() > 0.0 && (g - fd).norm() <= 1e-5 * g.norm().max(1.0),
                "{prim:?}, {t} m past the apex: ∇S {g:?} vs differences {fd:?}"
            );
        }
    }
}

proptest! {
    #[test]
    fn the_cap_sits_on_the_solid_within_a_third_of_c_and_wins_at_the_apex(
        r_mid in -2.0..2.0f64, slope in -3.0..3.0f64, c in 0.02..2.0f64,
    ) {
        let cone = Primitive::TruncatedCone { r_mid, slope, half_height: c };
        prop_assume!(cone.validate().is_ok() && slope.abs() > 1e-3);
        let Implicit::Cone { inv_c, cap, .. } = cone.implicit(Envelope::Enclosing) else {
            unreachable!()
        };
        prop_assert_eq!(cap.offset, 0.0);
        // On the solid's axis: within the height, where r ≥ 0.
        prop_assert!(cap.z.abs() <= c && r_mid + slope * cap.z >= -1e-12 * r_mid.abs().max(1.0));
        // Near it: no farther than the envelope's own overshoot c′ − c along the axis (0.3164·c
        // where the apex rule asks for more).
        prop_assert!(cap.radius() <= 0.3165 * c, "ρ = {} for c = {c}", cap.radius());
        // At the apex the cap's S is at most the least the cone's S comes to nearby, strictly
        // for a frustum (for a pointed cone the cap's centre is the apex).
        let z_apex = -r_mid / slope;
        let cap_s = (z_apex - cap.z).powi(2) * cap.inv_r2 - 1.0;
        let cone_s = (z_apex * inv_c).powi(8) - 1.0;
        if z_apex.abs() > c {
            prop_assert!(cap_s < cone_s, "cap {cap_s} vs cone {cone_s}");
        } else {
            prop_assert_eq!(cap.z, z_apex);
        }
    }
}

#[test]
fn paper_cones_and_cones_without_an_apex_have_no_cap() {
    for (prim, _) in cones() {
        let Implicit::Cone { cap, .. } = prim.implicit(Envelope::Paper) else {
            unreachable!()
        };
        assert_eq!(cap, ApexCap::OFF);
    }
    let cylinder_like = Primitive::TruncatedCone {
        r_mid: 0.2,
        slope: 0.0,
        half_height: 0.3,
    };
    let Implicit::Cone { cap, .. } = cylinder_like.implicit(Envelope::Enclosing) else {
        unreachable!()
    };
    assert_eq!(cap, ApexCap::OFF);
}
