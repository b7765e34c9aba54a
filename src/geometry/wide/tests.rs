// Lane loops index several arrays in step.
#![allow(clippy::needless_range_loop)]

use super::*;
use crate::cpu::Isa;
use crate::geometry::{Envelope, Primitive, TERM_CAP};
use nalgebra::{Translation3, UnitQuaternion};
use proptest::prelude::*;

/// What [`Batches::pseudo_distances`] gives.
#[derive(Debug, Default, PartialEq)]
struct Output {
    d_tilde: Vec<f64>,
    d_hat: Vec<f64>,
    closest: Vec<(usize, usize)>,
    best: Option<usize>,
}

impl Output {
    fn of(
        batches: &mut Batches,
        shapes: &[ObstacleShape],
        poses: &[Isometry3<f64>],
        points: &[Vector3<f64>],
    ) -> Output {
        let mut rows = Output::default();
        rows.best = batches.pseudo_distances(
            shapes,
            poses,
            points,
            &mut rows.d_tilde,
            &mut rows.d_hat,
            &mut rows.closest,
        );
        rows
    }
}

impl Output {
    /// [`Output::of`] on every instruction set the processor runs, which must agree to the
    /// bit; the portable one's.
    fn everywhere(
        batches: &mut Batches,
        shapes: &[ObstacleShape],
        poses: &[Isometry3<f64>],
        points: &[Vector3<f64>],
    ) -> Output {
        let mut first: Option<Output> = None;
        for isa in Isa::supported() {
            batches.isa = Some(isa);
            let rows = Output::of(batches, shapes, poses, points);
            batches.isa = None;
            match &first {
                Some(want) => assert!(rows.same_bits(want), "{} against portable", isa.name()),
                None => first = Some(rows),
            }
        }
        first.expect("portable is always supported")
    }

    /// Equal to the bit (NaN and signed zeros told apart).
    fn same_bits(&self, other: &Output) -> bool {
        let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        bits(&self.d_tilde) == bits(&other.d_tilde)
            && bits(&self.d_hat) == bits(&other.d_hat)
            && self.closest == other.closest
            && self.best == other.best
    }
}

/// The (min S, code) of `batch` on every instruction set the processor runs, to the bit.
fn assert_kernels_agree(batch: &Batch, poses: &[Isometry3<f64>], points: &[Vector3<f64>]) {
    struct BatchMin<'a>(&'a Batch, &'a [Isometry3<f64>], &'a [CodedPoint]);
    impl Simd for BatchMin<'_> {
        type Output = [u64; 2 * WIDTH];
        #[inline(always)]
        fn run<L: Lane>(self) -> [u64; 2 * WIDTH] {
            let frame = kernel::batch_frame::<L>(self.0, self.1);
            let (value, code) = kernel::batch_min::<L>(self.0, &frame, self.2);
            let (value, code) = (value.store(), code.store());
            std::array::from_fn(|k| if k < WIDTH { value[k] } else { code[k - WIDTH] }.to_bits())
        }
    }
    let mut coded = Vec::new();
    CodedPoint::fill(points, &mut coded);
    let portable = lane::run(Isa::Portable, BatchMin(batch, poses, &coded));
    for isa in Isa::supported() {
        let got = lane::run(isa, BatchMin(batch, poses, &coded));
        assert_eq!(got, portable, "{} against portable", isa.name());
    }
}

/// min S of one obstacle alone by the point-major kernel (on every instruction set, which
/// agree), checked against the scalar S (but for balls, equal to rounding only).
fn alone(shape: &ObstacleShape, pose: &Isometry3<f64>, points: &[Vector3<f64>]) -> MinValue {
    let m = point_major_everywhere(shape, pose, points).expect("a batch structure");
    if shape.ball().is_none() && !points.is_empty() {
        let want = scalar_min(shape, pose, points);
        assert_eq!(
            (m.value.to_bits(), m.point, m.primitive),
            (want.value.to_bits(), want.point, want.primitive)
        );
    }
    m
}

/// A cylinder with a truncated cone stacked off its axis, the cone tilted by `tilt` about x
/// (0: only translated, the cylinder + cone kernel; else the general one).
fn stack(r: f64, tilt: f64) -> ObstacleShape {
    let primitives = crate::geometry::tests::cylinder_and_cone(r, tilt);
    ObstacleShape::new(&primitives, 0.1, 1.0, Envelope::Enclosing).unwrap()
}

fn shapes() -> Vec<ObstacleShape> {
    // Weights of 1 (d̂ = d̃) and not (the division) in the same batches.
    let mut count = 0;
    let mut single = |p: Primitive| {
        count += 1;
        let weight = if count % 3 == 0 { 1.7 } else { 1.0 };
        ObstacleShape::single(p, 0.1, weight, Envelope::Paper).unwrap()
    };
    (0..29)
        .map(|i| match i % 5 {
            0 => single(Primitive::Sphere {
                radius: 0.2 + 0.01 * i as f64,
            }),
            1 => stack(0.2 + 0.005 * i as f64, 0.1),
            4 => stack(0.2 + 0.005 * i as f64, 0.0),
            2 => single(Primitive::Cuboid {
                half_extents: [0.3, 0.2, 0.1 + 0.01 * i as f64],
            }),
            // Non-integer exponents: `powf` lane by lane.
            _ => single(Primitive::Superquadric {
                semi_axes: [0.2, 0.3, 0.4],
                half_exponents: [1.5, 1.0, 2.0],
            }),
        })
        .collect()
}

#[test]
fn batches_agree_with_the_point_major_kernel_to_the_bit() {
    let shapes = shapes();
    let poses: Vec<Isometry3<f64>> = (0..shapes.len())
        .map(|i| {
            let f = i as f64;
            Isometry3::from_parts(
                Translation3::new((f * 0.37).sin(), (f * 0.91).cos(), 0.05 * f),
                UnitQuaternion::from_euler_angles(0.3 * f, -0.2 * f, 0.7 * f),
            )
        })
        .collect();
    let mut batches = Batches::default();
    for n in [0usize, 1, 4, 10, 16] {
        let points: Vec<Vector3<f64>> = (0..n)
            .map(|k| {
                let k = k as f64;
                Vector3::new((k * 0.7).sin(), (k * 1.3).cos(), 0.1 * k)
            })
            .collect();
        for count in [shapes.len(), 2, 12] {
            let got = Output::of(&mut batches, &shapes[..count], &poses[..count], &points);
            assert!(got.same_bits(&Output::everywhere(
                &mut batches,
                &shapes[..count],
                &poses[..count],
                &points
            )));
            let mut want = Output::default();
            for (i, shape) in shapes[..count].iter().enumerate() {
                let m = alone(shape, &poses[i], &points);
                let (d_tilde, d_hat) = shape.pseudo_distance(m.value);
                want.d_tilde.push(d_tilde);
                want.d_hat.push(d_hat);
                want.closest.push((m.point, m.primitive));
            }
            // The least d̂, the first of equals (obstacles 0 and 5 are the same sphere at
            // different poses, never tied; the order is checked by `ties_go_to_the_first`).
            want.best = want
                .d_hat
                .iter()
                .enumerate()
                .fold(None, |best: Option<(usize, f64)>, (i, &d)| match best {
                    Some((_, b)) if d >= b => best,
                    _ if d < f64::INFINITY => Some((i, d)),
                    _ => best,
                })
                .map(|(i, _)| i);
            assert_eq!(got, want, "{count} obstacles, {n} points");
            for batch in &batches.batches {
                assert_kernels_agree(batch, &poses[..count], &points);
            }
        }
    }
    // Every batched structure was used: spheres, stacks with a rotated and with a translated
    // cone, cuboids, non-integer superquadrics (6, 6, 6, 6, 5).
    Output::of(&mut batches, &shapes, &poses, &[]);
    let placements: Vec<Vec<Placement>> = batches
        .batches
        .iter()
        .map(|b| b.slots.iter().map(|(s, _)| s.placement).collect())
        .collect();
    use Placement::*;
    assert_eq!(
        placements,
        [
            vec![Origin],
            vec![Origin, Posed],
            vec![Origin],
            vec![Origin],
            vec![Origin, Translated]
        ]
    );
    assert_eq!(batches.single.len(), 0);
}

/// The general and point-major kernels skip a cone where its bound shows it cannot win (on
/// the instruction sets with a reciprocal estimate): around the cones (on the axis, at the surface, past the apex where r(z) ≤ 0, far
/// out), batched and one by one, every result is the portable kernel's and the scalar S's,
/// to the bit, and both primitives win somewhere.
#[test]
fn cones_are_skipped_only_where_they_cannot_win() {
    // Eight translated cones (the cylinder + cone kernel), four rotated (the general one);
    // one obstacle alone goes to the point-major kernel.
    let shapes: Vec<ObstacleShape> = (0..12)
        .map(|i| stack(0.25 + 0.01 * i as f64, if i < 8 { 0.0 } else { 0.2 }))
        .collect();
    let poses: Vec<Isometry3<f64>> = (0..shapes.len())
        .map(|i| {
            let f = i as f64;
            Isometry3::from_parts(
                Translation3::new(0.3 * (f * 0.37).sin(), 0.2 * (f * 0.91).cos(), 0.02 * f),
                UnitQuaternion::from_euler_angles(0.05 * f, -0.03 * f, 0.1 * f),
            )
        })
        .collect();
    // Points about the cone of obstacle 0 (cone frame: apex at z = 1): on the axis, near
    // the surface, beyond the apex, and far away.
    let mut points = Vec::new();
    for k in 0..120 {
        let f = k as f64;
        let a = [0.0, 0.05, 0.15, 0.3, 1.5][k % 5];
        let z = -1.0 + 3.0 * ((f * 0.618).fract());
        let local = Vector3::new(a * (f * 1.3).cos(), 0.1 + a * (f * 1.3).sin(), 0.7 + z);
        points.push(poses[0] * nalgebra::Point3::from(local));
    }
    let points: Vec<Vector3<f64>> = points.iter().map(|p| p.coords).collect();
    let mut batches = Batches::default();
    let mut winners = [0usize; 2];
    for set in points.chunks(10) {
        for count in [shapes.len(), 1] {
            let got = Output::everywhere(&mut batches, &shapes[..count], &poses[..count], set);
            for (i, shape) in shapes[..count].iter().enumerate() {
                let m = alone(shape, &poses[i], set);
                assert_eq!(got.d_tilde[i], shape.pseudo_distance(m.value).0);
                assert_eq!(got.closest[i], (m.point, m.primitive));
                winners[m.primitive] += 1;
            }
            for batch in &batches.batches {
                assert_kernels_agree(batch, &poses[..count], set);
            }
        }
    }
    assert!(winners[0] > 10 && winners[1] > 10, "{winners:?}");
}

/// The cone's bound without the division is below S in every lane (−∞ allowed where a
/// term is tiny) and within 2⁻¹¹ of it where it applies: on the axis, at tiny and huge
/// scales, past the apex, with either slope, with and without the apex cap.
#[test]
fn the_cone_bound_is_below_its_value_and_close_to_it() {
    struct Check;
    impl Simd for Check {
        type Output = ();
        #[inline(always)]
        fn run<L: Lane>(self) {
            check::<L>()
        }
    }
    fn check<L: Lane>() {
        use super::kernel::ConeTerms;
        let load = L::load;
        let mut state = 0x2545_f491_4f6c_dd1du64;
        let mut uniform = move || {
            state = state
                .wrapping_mul(6_364_136_223_846_793_005)
                .wrapping_add(1_442_695_040_888_963_407);
            (state >> 11) as f64 / (1u64 << 53) as f64
        };
        let (mut bounded, mut unbounded) = (0, 0);
        for round in 0..20_000 {
            let scale = [1.0, 1e-3, 1e-130, 1e-200, 1e100, 1e150][round % 6];
            let mut lanes = [[0.0; WIDTH]; 10];
            for l in 0..WIDTH {
                let axis = l == 0 || uniform() < 0.1;
                lanes[0][l] = if axis {
                    0.0
                } else {
                    scale * (2.0 * uniform() - 1.0)
                };
                lanes[1][l] = if axis {
                    0.0
                } else {
                    scale * (2.0 * uniform() - 1.0)
                };
                lanes[2][l] = 3.0 * (2.0 * uniform() - 1.0);
                lanes[3][l] = 0.05 + 0.3 * uniform();
                lanes[4][l] = 0.4 * (2.0 * uniform() - 1.0);
                lanes[5][l] = 0.8 + 0.4 * uniform();
                lanes[6][l] = 1.0 / (0.1 + uniform());
                // The apex cap: on (offset 0) or off (+∞).
                lanes[7][l] = 0.4 * (2.0 * uniform() - 1.0);
                lanes[8][l] = 1.0 / (0.01 + uniform()).powi(2);
                lanes[9][l] = if uniform() < 0.5 { 0.0 } else { f64::INFINITY };
            }
            let local = [load(&lanes[0]), load(&lanes[1]), load(&lanes[2])];
            let params = [
                load(&lanes[3]),
                load(&lanes[4]),
                load(&lanes[5]),
                load(&lanes[6]),
                load(&lanes[7]),
                load(&lanes[8]),
                load(&lanes[9]),
            ];
            let terms = ConeTerms::new(&local, &params);
            // Instruction sets without a reciprocal estimate always divide.
            let Some(bound) = terms.lower_bound() else {
                return;
            };
            let (exact, bound) = (terms.exact().store(), bound.store());
            for l in 0..WIDTH {
                let (s, b) = (exact[l], bound[l]);
                assert!(b <= s, "bound {b:e} above S {s:e}, lane {lanes:?} {l}");
                if b == f64::NEG_INFINITY {
                    unbounded += 1;
                } else {
                    assert!(s - b <= (s.abs() + 1.0) / 2048.0, "{b:e} far below {s:e}");
                    bounded += 1;
                }
            }
        }
        // The bound applies to most lanes (not on the axis nor at the two tiny scales).
        assert!(bounded > unbounded, "{bounded} {unbounded}");
    }
    for isa in Isa::supported() {
        lane::run(isa, Check);
    }
}

#[test]
fn shapes_and_poses_pair_up_whatever_their_lengths() {
    let shapes = shapes();
    let poses = vec![Isometry3::translation(0.0, 0.0, 2.0); 11];
    let points = [Vector3::zeros(), Vector3::x()];
    let mut batches = Batches::default();
    let rows = Output::of(&mut batches, &shapes, &poses, &points);
    assert_eq!(
        (rows.d_tilde.len(), rows.d_hat.len(), rows.closest.len()),
        (11, 11, 11)
    );
    assert_eq!(
        Output::of(&mut batches, &shapes[..4], &poses, &points)
            .d_hat
            .len(),
        4
    );
    let none = Output::of(&mut batches, &[], &poses, &points);
    assert!(none.d_hat.is_empty() && none.best.is_none());
    // No points: every obstacle infinitely far, none the least.
    let far = Output::of(&mut batches, &shapes, &poses, &[]);
    assert!(far.d_hat.iter().all(|d| *d == f64::INFINITY) && far.best.is_none());
}

#[test]
fn balls_skip_the_rotation_and_agree_with_the_scalar_value() {
    let sphere = |radius: f64, envelope| {
        ObstacleShape::single(Primitive::Sphere { radius }, 0.1, 1.0, envelope).unwrap()
    };
    assert!(sphere(0.4, Envelope::Paper).ball().is_some());
    assert!(sphere(0.4, Envelope::Enclosing).ball().is_some());
    let ellipsoid = Primitive::Ellipsoid {
        semi_axes: [0.4, 0.4, 0.5],
    };
    let offset_sphere = (
        Primitive::Sphere { radius: 0.4 },
        Isometry3::translation(0.1, 0.0, 0.0),
    );
    let not_balls = [
        ObstacleShape::single(ellipsoid, 0.1, 1.0, Envelope::Paper).unwrap(),
        ObstacleShape::new(&[offset_sphere], 0.1, 1.0, Envelope::Paper).unwrap(),
        ObstacleShape::new(
            &[
                (Primitive::Sphere { radius: 0.4 }, Isometry3::identity()),
                offset_sphere,
            ],
            0.1,
            1.0,
            Envelope::Paper,
        )
        .unwrap(),
    ];
    assert!(not_balls.iter().all(|s| s.ball().is_none()));
    // Ten balls (batched) and one alone, against S of the rotated point term by term.
    let shapes: Vec<ObstacleShape> = (0..11)
        .map(|i| sphere(0.2 + 0.05 * i as f64, Envelope::Paper))
        .collect();
    let poses: Vec<Isometry3<f64>> = (0..11)
        .map(|i| {
            let f = i as f64;
            Isometry3::from_parts(
                Translation3::new(f.sin(), 0.3 * f, f.cos()),
                UnitQuaternion::from_euler_angles(0.4 * f, 0.1, -0.3 * f),
            )
        })
        .collect();
    let points: Vec<Vector3<f64>> = (0..10)
        .map(|k| Vector3::new(0.3 * k as f64, (k as f64).cos(), 1.0))
        .collect();
    let mut batches = Batches::default();
    for count in [11, 1] {
        let got = Output::of(&mut batches, &shapes[..count], &poses[..count], &points);
        for (i, shape) in shapes[..count].iter().enumerate() {
            let r = poses[i].rotation.to_rotation_matrix().into_inner();
            let c = poses[i].translation.vector;
            let (want, point) = points
                .iter()
                .enumerate()
                .map(|(k, p)| (shape.value(&inverse_transform(&r, &c, p)).0, k))
                .fold((f64::INFINITY, 0), |a, b| if b.0 < a.0 { b } else { a });
            let d_tilde = want - shape.margin();
            assert!(
                (got.d_tilde[i] - d_tilde).abs() <= 1e-14 * d_tilde.abs().max(1.0),
                "ball {i} of {count}: {} vs {d_tilde}",
                got.d_tilde[i]
            );
            assert_eq!(got.closest[i], (point, 0), "ball {i} of {count}");
        }
    }
}

#[test]
fn ties_go_to_the_first_obstacle() {
    // Ten equal spheres at one pose, batched: every d̂ equal, the least is obstacle 0.
    let sphere =
        ObstacleShape::single(Primitive::Sphere { radius: 0.3 }, 0.1, 1.0, Envelope::Paper)
            .unwrap();
    let mut shapes = vec![sphere.clone(); 10];
    let poses = vec![Isometry3::translation(1.0, 0.0, 0.0); 10];
    let points = [Vector3::zeros(), Vector3::z()];
    let mut batches = Batches::default();
    assert_eq!(
        Output::of(&mut batches, &shapes, &poses, &points).best,
        Some(0)
    );
    // A different obstacle first (alone: the point-major path), equal to the rest.
    shapes[0] = ObstacleShape::single(
        Primitive::Sphere { radius: 0.3 },
        0.1,
        1.0,
        Envelope::Enclosing,
    )
    .unwrap();
    let rows = Output::of(&mut batches, &shapes, &poses, &points);
    assert!(rows.d_hat.iter().all(|d| *d == rows.d_hat[1]));
    assert_eq!(rows.best, Some(0));

    // Across batches, lanes and structures: a ball of radius 0.5 and an ellipsoid (0.5, 0.5,
    // 1) both give S = 3 exactly at a point 1 m along x. The ellipsoids' batch (obstacles 0,
    // 4, 5, 6) is evaluated before the balls' (1, 2, 3): obstacles 4 and 2 share a lane, 5
    // and 3 another, and all four tie for the least. The least index, 2, wins.
    let ellipsoid = Primitive::Ellipsoid {
        semi_axes: [0.5, 0.5, 1.0],
    };
    let ellipsoid = ObstacleShape::single(ellipsoid, 0.1, 1.0, Envelope::Paper).unwrap();
    let ball = ObstacleShape::single(Primitive::Sphere { radius: 0.5 }, 0.1, 1.0, Envelope::Paper)
        .unwrap();
    let mut shapes = vec![ellipsoid; 7];
    shapes[1..4].fill(ball);
    let poses: Vec<Isometry3<f64>> = (0..7)
        .map(|i| Isometry3::translation(if (2..6).contains(&i) { 1.0 } else { 50.0 }, 0.0, 0.0))
        .collect();
    let rows = Output::of(&mut batches, &shapes, &poses, &[Vector3::zeros()]);
    assert_eq!((batches.batches.len(), batches.single.len()), (2, 0));
    assert!((2..6).all(|i| rows.d_hat[i] == 3.0 - 0.1));
    assert_eq!(rows.best, Some(2));
}

/// Far out, where the terms overflow and S is clamped (or nearly), every kernel gives the
/// scalar S to the bit: batched (the dispatched kernel, and each against the portable one),
/// alone, and point by point (d̃ is S − 0.1).
#[test]
fn far_points_are_clamped_alike_in_every_kernel() {
    let shapes = shapes();
    let poses: Vec<Isometry3<f64>> = (0..shapes.len())
        .map(|i| Isometry3::rotation(Vector3::new(0.1 * i as f64, 0.3, -0.2)))
        .collect();
    let mut batches = Batches::default();
    let mut capped = 0;
    for scale in [
        1e3,
        1e18,
        1e37,
        1e38,
        1e75,
        1e76,
        1e150,
        1e151,
        1e300,
        f64::MAX / 4.0,
    ] {
        for direction in [
            Vector3::x(),
            Vector3::new(0.6, -0.8, 0.0),
            Vector3::new(0.1, 0.2, -1.0),
        ] {
            let point = direction * scale;
            for count in [shapes.len(), 1] {
                let got =
                    Output::everywhere(&mut batches, &shapes[..count], &poses[..count], &[point]);
                for (i, shape) in shapes[..count].iter().enumerate() {
                    let r = poses[i].rotation.to_rotation_matrix();
                    let t = poses[i].translation.vector;
                    let s = shape.value(&inverse_transform(r.matrix(), &t, &point)).0;
                    assert!(s.is_finite() && s <= TERM_CAP);
                    // Spheres: from the squared distance, equal to rounding only.
                    if shape.ball().is_none() {
                        assert_eq!(got.d_tilde[i], s - 0.1, "{i}: {scale:e} {direction:?}");
                    }
                    capped += usize::from(s == TERM_CAP);
                }
                for batch in &batches.batches {
                    assert_kernels_agree(batch, &poses[..count], &[point]);
                }
            }
        }
    }
    assert!(capped > 100, "{capped}");
}

/// An obstacle changed anywhere — batched, alone, the last, two swapped — rebuilds the
/// packing: the results are those of a fresh packing, to the bit.
#[test]
fn a_changed_obstacle_anywhere_rebuilds_the_packing() {
    let original = shapes();
    let mut shapes = original.clone();
    let poses: Vec<Isometry3<f64>> = (0..shapes.len())
        .map(|i| Isometry3::translation(0.1 * i as f64, 0.0, 2.0))
        .collect();
    let points = [Vector3::zeros(), Vector3::new(0.5, 0.2, 1.0)];
    let mut reused = Batches::default();
    let fresh =
        |shapes: &[ObstacleShape]| Output::of(&mut Batches::default(), shapes, &poses, &points);
    assert_eq!(
        Output::of(&mut reused, &shapes, &poses, &points),
        fresh(&shapes)
    );
    let ball = |r: f64| {
        ObstacleShape::single(Primitive::Sphere { radius: r }, 0.1, 1.0, Envelope::Paper).unwrap()
    };
    let last = shapes.len() - 1;
    // A sphere of a batch, a lone superquadric, a stack, the last obstacle, then a swap.
    for (k, r) in [(5, 0.9), (3, 0.7), (1, 0.6), (last, 1.1)] {
        shapes[k] = ball(r);
        let got = Output::of(&mut reused, &shapes, &poses, &points);
        assert_eq!(got, fresh(&shapes), "obstacle {k} changed");
    }
    shapes.swap(2, 3);
    assert_eq!(
        Output::of(&mut reused, &shapes, &poses, &points),
        fresh(&shapes)
    );
    // Fewer obstacles, then as many again.
    let fewer = &shapes[..7];
    assert_eq!(
        Output::of(&mut reused, fewer, &poses, &points),
        fresh(fewer)
    );
    assert_eq!(
        Output::of(&mut reused, &shapes, &poses, &points),
        fresh(&shapes)
    );
    // The paper's two: each obstacle alone, packed for the point-major kernel; the stack
    // replaced by a wider one, then the two swapped.
    let mut two = vec![original[0].clone(), original[1].clone()];
    assert_eq!(Output::of(&mut reused, &two, &poses, &points), fresh(&two));
    two[1] = original[6].clone();
    assert_eq!(Output::of(&mut reused, &two, &poses, &points), fresh(&two));
    two.swap(0, 1);
    assert_eq!(Output::of(&mut reused, &two, &poses, &points), fresh(&two));
}

#[test]
fn a_new_shape_in_the_same_place_rebuilds_the_packing() {
    let mut shapes = shapes();
    let poses = vec![Isometry3::translation(0.0, 0.0, 2.0); shapes.len()];
    let points = [Vector3::zeros()];
    let mut batches = Batches::default();
    let before = Output::of(&mut batches, &shapes, &poses, &points).d_tilde[0];
    shapes[0] = ObstacleShape::single(Primitive::Sphere { radius: 1.5 }, 0.1, 1.0, Envelope::Paper)
        .unwrap();
    let after = Output::of(&mut batches, &shapes, &poses, &points).d_tilde[0];
    assert!(after < before);
    // (0, 0, 2) from the centre, radius 1.5: S = (2/1.5)² − 1, less the margin.
    assert!((after - (4.0 / 2.25 - 1.0 - 0.1)).abs() < 1e-15);
}

/// One obstacle alone, point-major: every instruction set gives the scalar S at
/// `inverse_transform` of each point to the bit, with its point and primitive, for 1 to 13
/// points (full and padded lane groups), with a non-integer superquadric among the primitives.
#[test]
fn the_point_major_kernel_agrees_with_the_scalar_path_to_the_bit() {
    let [cylinder, cone] = crate::geometry::tests::cylinder_and_cone(0.3, 0.1);
    let superquadric = (
        Primitive::Superquadric {
            semi_axes: [0.2, 0.3, 0.1],
            half_exponents: [1.5, 1.25, 3.0],
        },
        Isometry3::translation(0.3, 0.0, 0.0),
    );
    let shape = ObstacleShape::new(
        &[cylinder, cone, superquadric],
        0.1,
        1.0,
        Envelope::Enclosing,
    )
    .unwrap();
    let pose = Isometry3::from_parts(
        Translation3::new(0.2, -0.1, 0.4),
        UnitQuaternion::from_euler_angles(0.3, -0.2, 0.9),
    );
    for n in 1..=13 {
        let points: Vec<Vector3<f64>> = (0..n)
            .map(|k| {
                let k = k as f64;
                Vector3::new((k * 0.7).sin(), (k * 1.3).cos(), 0.1 * k)
            })
            .collect();
        // `alone` checks the scalar's bits.
        alone(&shape, &pose, &points);
    }
    let none = point_major_everywhere(&shape, &pose, &[]).unwrap();
    assert_eq!(none.value, f64::INFINITY);
}

/// A primitive drawn from the kinds the kernels tell apart, for [`proptest`].
fn arbitrary_primitive() -> impl Strategy<Value = Primitive> {
    let size = 0.05..1.0f64;
    prop_oneof![
        size.clone().prop_map(|radius| Primitive::Sphere { radius }),
        [size.clone(), size.clone(), size.clone()]
            .prop_map(|semi_axes| Primitive::Ellipsoid { semi_axes }),
        (size.clone(), size.clone()).prop_map(|(radius, half_height)| Primitive::Cylinder {
            radius,
            half_height
        }),
        [size.clone(), size.clone(), size.clone()]
            .prop_map(|half_extents| Primitive::Cuboid { half_extents }),
        (
            [size.clone(), size.clone(), size.clone()],
            [1.0..4.0f64, 1.0..4.0, 1.0..4.0],
            any::<bool>()
        )
            .prop_map(|(semi_axes, m, integer)| Primitive::Superquadric {
                semi_axes,
                half_exponents: if integer { m.map(f64::round) } else { m },
            }),
        (size.clone(), -0.9..0.9f64, size).prop_map(|(half_height, slope, r_mid)| {
            Primitive::TruncatedCone {
                r_mid,
                slope,
                half_height,
            }
        }),
    ]
}

fn arbitrary_pose(reach: f64) -> impl Strategy<Value = Isometry3<f64>> {
    (
        [-reach..reach, -reach..reach, -reach..reach],
        [-3.2..3.2f64, -3.2..3.2, -3.2..3.2],
        0u8..3,
    )
        .prop_map(|(t, a, kind)| match kind {
            0 => Isometry3::identity(),
            1 => Isometry3::translation(t[0], t[1], t[2]),
            _ => Isometry3::from_parts(
                Translation3::new(t[0], t[1], t[2]),
                UnitQuaternion::from_euler_angles(a[0], a[1], a[2]),
            ),
        })
}

/// An obstacle of one to three primitives at random poses in its body.
fn arbitrary_shape() -> impl Strategy<Value = ObstacleShape> {
    (
        proptest::collection::vec((arbitrary_primitive(), arbitrary_pose(0.5)), 1..4),
        any::<bool>(),
        prop_oneof![Just(1.0), 0.5..2.0f64],
    )
        .prop_map(|(primitives, paper, weight)| {
            let envelope = if paper {
                Envelope::Paper
            } else {
                Envelope::Enclosing
            };
            ObstacleShape::new(&primitives, 0.1, weight, envelope).unwrap()
        })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    /// For random obstacles (every kind, placement and envelope), poses and points, the
    /// portable, AVX2 and AVX-512 kernels (those the processor runs) give the same bits,
    /// batched and alone, and alone the scalar S's (but for balls, from the squared distance).
    #[test]
    fn every_instruction_set_gives_the_same_bits(
        base in arbitrary_shape(),
        copies in 1usize..11,
        others in proptest::collection::vec(arbitrary_shape(), 0..4),
        poses in proptest::collection::vec(arbitrary_pose(2.0), 14),
        points in proptest::collection::vec([-3.0..3.0f64, -3.0..3.0, -3.0..3.0], 0..20),
    ) {
        // Copies of one shape fill batches of its structure; the others mostly go alone.
        let mut shapes = vec![base; copies];
        shapes.extend(others);
        let points: Vec<Vector3<f64>> = points.into_iter().map(Vector3::from).collect();
        let mut batches = Batches::default();
        let got = Output::everywhere(&mut batches, &shapes, &poses, &points);
        for batch in &batches.batches {
            assert_kernels_agree(batch, &poses, &points);
        }
        for (i, shape) in shapes.iter().enumerate() {
            let m = alone(shape, &poses[i], &points);
            if !points.is_empty() {
                prop_assert_eq!(got.closest[i], (m.point, m.primitive));
                prop_assert_eq!(got.d_tilde[i].to_bits(), shape.pseudo_distance(m.value).0.to_bits());
            }
        }
    }

    /// Superquadrics whose exponents are any of 2, 4, 6 and 8 per axis ([`EVEN`]) share
    /// batches whatever their exponents, and each gives the scalar S's bits and point; the
    /// triples with kernels of their own keep their batches.
    #[test]
    fn superquadrics_of_any_even_exponents_share_batches(
        obstacles in proptest::collection::vec(
            ([0.05..1.0f64, 0.05..1.0, 0.05..1.0], [1u8..5, 1..5, 1..5], arbitrary_pose(2.0)),
            8..30,
        ),
        points in proptest::collection::vec([-3.0..3.0f64, -3.0..3.0, -3.0..3.0], 1..20),
    ) {
        let (shapes, poses): (Vec<_>, Vec<_>) = obstacles
            .into_iter()
            .map(|(semi_axes, m, pose)| {
                let half_exponents = m.map(f64::from);
                let p = Primitive::Superquadric { semi_axes, half_exponents };
                (ObstacleShape::single(p, 0.1, 1.0, Envelope::Paper).unwrap(), pose)
            })
            .unzip();
        let points: Vec<Vector3<f64>> = points.into_iter().map(Vector3::from).collect();
        let mut batches = Batches::default();
        let got = Output::everywhere(&mut batches, &shapes, &poses, &points);
        for batch in &batches.batches {
            assert_kernels_agree(batch, &poses, &points);
            let kinds: Vec<Kind> = batch.slots.iter().map(|(slot, _)| slot.kind).collect();
            prop_assert!(
                kinds == [Kind::Superquadric([EVEN; 3])]
                    || SPECIALISED.iter().any(|&e| kinds == [Kind::Superquadric(e)])
            );
        }
        // At most one batch short of full per structure: the even ones all share one.
        let structures = 1 + SPECIALISED.len();
        prop_assert!(batches.batches.len() <= shapes.len() / WIDTH + structures);
        for (i, shape) in shapes.iter().enumerate() {
            let m = alone(shape, &poses[i], &points);
            prop_assert_eq!(got.closest[i], (m.point, m.primitive));
            prop_assert_eq!(got.d_tilde[i].to_bits(), shape.pseudo_distance(m.value).0.to_bits());
        }
    }

    /// Scenes of more batches than a group of frames ([`FRAME_GROUP`]), of every structure in
    /// turn: each obstacle's row is its own (as alone, to the bit) and the least d̂ is the
    /// first least, on every instruction set.
    #[test]
    fn rows_stay_with_their_obstacles_across_frame_groups(
        count in (WIDTH * FRAME_GROUP)..(3 * WIDTH * FRAME_GROUP),
        poses in proptest::collection::vec(arbitrary_pose(3.0), 3 * WIDTH * FRAME_GROUP),
        points in proptest::collection::vec([-3.0..3.0f64, -3.0..3.0, -3.0..3.0], 1..12),
    ) {
        let kinds = shapes();
        let shapes: Vec<ObstacleShape> = (0..count).map(|i| kinds[i % kinds.len()].clone()).collect();
        let points: Vec<Vector3<f64>> = points.into_iter().map(Vector3::from).collect();
        let mut batches = Batches::default();
        let got = Output::everywhere(&mut batches, &shapes, &poses, &points);
        prop_assert!(batches.batches.len() > FRAME_GROUP);
        for (i, shape) in shapes.iter().enumerate() {
            let m = alone(shape, &poses[i], &points);
            prop_assert_eq!(got.closest[i], (m.point, m.primitive));
            prop_assert_eq!(got.d_tilde[i].to_bits(), shape.pseudo_distance(m.value).0.to_bits());
        }
        let least = got.d_hat.iter().copied().fold(f64::INFINITY, f64::min);
        prop_assert_eq!(got.best, got.d_hat.iter().position(|&d| d == least));
    }
}
