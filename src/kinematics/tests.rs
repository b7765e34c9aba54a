use super::*;
use approx::assert_relative_eq;
use proptest::prelude::*;

fn deg(v: [f64; 7]) -> SVector<f64, 7> {
    SVector::from(v.map(f64::to_radians))
}

/// The DH table's anchors are the paper's points for the paper's arm, and follow a link
/// with both d and a through its bend.
#[test]
fn dh_anchors_follow_the_links() {
    let paper = Arm::paper();
    let general = Arm::<7>::new(
        Arm::PAPER_DH,
        dh_anchors(&Arm::PAPER_DH),
        KeyPointSampling::Paper,
    )
    .unwrap();
    let names: Vec<_> = general.anchors().iter().map(|a| a.name.as_str()).collect();
    assert_eq!(names, ["O", "o1", "o3", "o4", "o5", "o7"]);
    let frames = paper.frames(&deg([10.0, 50.0, -20.0, -80.0, 30.0, -40.0, 70.0]));
    for i in 0..6 {
        assert_relative_eq!(
            paper.anchor_position(&frames, i),
            general.anchor_position(&frames, i),
            epsilon = 1e-12
        );
    }
    let row = |a, d| DhRow {
        a,
        alpha: 0.5,
        d,
        offset: 0.0,
    };
    let rows = [row(0.0, 0.3), row(0.4, 0.2), row(0.0, 0.0), row(0.5, 0.0)];
    let names: Vec<_> = dh_anchors(&rows).into_iter().map(|a| a.name).collect();
    assert_eq!(names, ["O", "o1", "e2", "o2", "o4"]);
    let bend = &dh_anchors(&rows)[2];
    assert_eq!((bend.frame, bend.offset.z), (1, 0.2));
}

#[test]
fn paper_arm_is_valid_and_has_ten_key_points() {
    let arm = Arm::paper();
    let names: Vec<_> = arm.key_points().iter().map(|k| k.name.as_str()).collect();
    assert_eq!(
        names,
        ["O", "S", "E1", "E2", "W", "T", "M0", "M1", "M2", "M3"]
    );
}

#[test]
fn fk_at_zero_pose_is_a_straight_stack() {
    let arm = Arm::paper();
    let f = arm.frames(&SVector::zeros());
    // All a = 0; at θ = 0 the offsets stack up along z: 1.177 + 2.93 + 2.93 + 1.177, and d4 = 0.55 sideways.
    let tip = f.tool_position();
    assert_relative_eq!(tip.z, 1.177 + 2.93 + 2.93 + 1.177, epsilon = 1e-12);
}

#[test]
fn fk_at_paper_theta0_reproduces_the_documented_pose() {
    // Paper [37]; the paper states p = (−0.3887, −0.2328, 4.1072) m, which its own table does not give.
    let arm = Arm::paper();
    let f = arm.frames(&deg([0.0, 66.0, 0.0, -84.0, 0.0, -50.0, 90.0]));
    let p = f.tool_position();
    assert_relative_eq!(p, Vector3::new(0.680, 0.550, 5.596), epsilon = 1e-3);
    let zyx = crate::frames::euler_zyx_from_rotation(&f.tool_rotation()).map(f64::to_degrees);
    assert_relative_eq!(zyx, Vector3::new(90.0, 0.0, -68.0), epsilon = 1e-9);
}

#[test]
fn short_chain_is_rejected() {
    let rows = [DhRow {
        a: 0.0,
        alpha: 0.0,
        d: 1.0,
        offset: 0.0,
    }; 5];
    let err = Arm::<5>::new(rows, frame_origin_anchors(5), KeyPointSampling::Paper).unwrap_err();
    assert_eq!(err, KinematicsError::TooShort { rows: 5 });
    let err =
        Arm::<7>::from_rows(&rows, frame_origin_anchors(7), KeyPointSampling::Paper).unwrap_err();
    assert!(matches!(
        err,
        KinematicsError::WrongLength {
            rows: 5,
            expected: 7
        }
    ));
}

#[test]
fn non_finite_dh_is_rejected_with_its_field() {
    let mut rows = Arm::PAPER_DH;
    rows[2].d = f64::NAN;
    let err = Arm::new(rows, paper_anchors(0.55), KeyPointSampling::Paper).unwrap_err();
    assert_eq!(err.to_string(), "dh[2].d: must be a finite number");
}

#[test]
fn six_and_eight_joint_chains_work() {
    let row = |alpha: f64, d: f64| DhRow {
        a: 0.1,
        alpha,
        d,
        offset: 0.2,
    };
    let rows6 = [
        row(1.0, 0.3),
        row(-1.0, 0.5),
        row(0.5, 0.4),
        row(1.2, 0.1),
        row(-0.3, 0.2),
        row(0.0, 0.3),
    ];
    let arm6 = Arm::<6>::new(
        rows6,
        frame_origin_anchors(6),
        KeyPointSampling::PerSegment(2),
    )
    .unwrap();
    check_jacobian_by_differences(&arm6, SVector::from([0.1, 0.2, -0.3, 0.4, 0.5, -0.6]));
    let mut rows8 = [row(0.7, 0.2); 8];
    rows8[3].alpha = -1.3;
    let arm8 = Arm::<8>::new(rows8, frame_origin_anchors(8), KeyPointSampling::Paper).unwrap();
    check_jacobian_by_differences(&arm8, SVector::from([0.3; 8]));
}

fn check_jacobian_by_differences<const N: usize>(arm: &Arm<N>, q: SVector<f64, N>) {
    let h = 1e-6;
    let f = arm.frames(&q);
    let j = arm.jacobian(&f);
    for c in 0..N {
        let mut qp = q;
        qp[c] += h;
        let mut qm = q;
        qm[c] -= h;
        let (fp, fm) = (arm.frames(&qp), arm.frames(&qm));
        let dp = (fp.tool_position() - fm.tool_position()) / (2.0 * h);
        assert_relative_eq!(j.fixed_view::<3, 1>(0, c).into_owned(), dp, epsilon = 1e-8);
        // ω column: (Ṙ Rᵀ)^∨
        let dr = (fp.tool_rotation() - fm.tool_rotation()) / (2.0 * h);
        let w = dr * f.tool_rotation().transpose();
        let omega = Vector3::new(w[(2, 1)], w[(0, 2)], w[(1, 0)]);
        assert_relative_eq!(
            j.fixed_view::<3, 1>(3, c).into_owned(),
            omega,
            epsilon = 1e-8
        );
        for k in 0..arm.key_points().len() {
            let jp = arm.key_point_jacobian(&f, k);
            let dk = (arm.key_point_position(&fp, k) - arm.key_point_position(&fm, k)) / (2.0 * h);
            assert_relative_eq!(jp.column(c).into_owned(), dk, epsilon = 1e-8);
        }
    }
}

impl DhRow {
    fn link(&self) -> Rigid {
        Rigid {
            rotation: *nalgebra::Rotation3::from_axis_angle(&Vector3::x_axis(), self.alpha)
                .matrix(),
            translation: Vector3::new(self.a, 0.0, self.d),
        }
    }
}

/// The paper's DH table as general links gives the same frames, Jacobian and key points.
#[test]
fn links_reproduce_the_dh_chain() {
    let dh = Arm::paper_with(KeyPointSampling::PerSegment(2));
    let general = Arm::<7>::from_links(
        Rigid::IDENTITY,
        Arm::PAPER_DH.map(|r| r.link()),
        paper_anchors(0.55),
        KeyPointSampling::PerSegment(2),
    )
    .unwrap();
    assert!(general.dh().is_none());
    let q = deg([10.0, 50.0, -20.0, -80.0, 30.0, -40.0, 70.0]);
    let (fa, fb) = (dh.frames(&q), general.frames(&q));
    for i in 0..=7 {
        assert_relative_eq!(fa.rotation(i), fb.rotation(i), epsilon = 1e-12);
        assert_relative_eq!(fa.origin(i), fb.origin(i), epsilon = 1e-12);
    }
    assert_relative_eq!(dh.jacobian(&fa), general.jacobian(&fb), epsilon = 1e-12);
    for k in 0..dh.key_points().len() {
        assert_relative_eq!(
            dh.key_point_jacobian(&fa, k),
            general.key_point_jacobian(&fb, k),
            epsilon = 1e-12
        );
    }
}

/// A general chain with a frame 0 off the base, skew links and anchors off z: the Jacobians
/// are the derivatives of the positions.
#[test]
fn general_links_match_central_differences() {
    let rot = |axis: Vector3<f64>, angle: f64| {
        *nalgebra::Rotation3::from_axis_angle(&nalgebra::Unit::new_normalize(axis), angle).matrix()
    };
    let link = |i: f64| Rigid {
        rotation: rot(Vector3::new(1.0, 0.3 * i, -0.2), 0.4 + 0.3 * i),
        translation: Vector3::new(0.1 * i, -0.2, 0.3 + 0.05 * i),
    };
    let base = Rigid {
        rotation: rot(Vector3::new(0.0, 1.0, 0.5), 1.1),
        translation: Vector3::new(0.2, 0.1, -0.3),
    };
    let anchors = vec![
        Anchor::on_z("O", 0, 0.1),
        Anchor {
            name: "p".into(),
            frame: 2,
            offset: Vector3::new(0.1, -0.2, 0.3),
        },
        Anchor {
            name: "t".into(),
            frame: 8,
            offset: Vector3::new(0.0, 0.05, 0.0),
        },
    ];
    let arm = Arm::<8>::from_links(
        base,
        std::array::from_fn(|i| link(i as f64)),
        anchors,
        KeyPointSampling::PerSegment(2),
    )
    .unwrap();
    check_jacobian_by_differences(
        &arm,
        SVector::from([0.3, -0.5, 1.0, 0.2, -1.2, 0.7, 0.4, -0.9]),
    );
    let bad = Rigid {
        rotation: Matrix3::identity() * 1.1,
        translation: Vector3::zeros(),
    };
    let err = Arm::<6>::from_links(
        bad,
        [Rigid::IDENTITY; 6],
        frame_origin_anchors(6),
        KeyPointSampling::Paper,
    )
    .unwrap_err();
    assert_eq!(
        err.to_string(),
        "base: the rotation is not a proper rotation matrix"
    );
}

proptest! {
    /// Jᵀ·v without forming J gives the bits of the formed J's transpose times v, for key points
    /// and points along segments.
    #[test]
    fn transposed_products_are_those_of_the_formed_jacobians(
        q in proptest::array::uniform7(-3.1..3.1f64),
        v in proptest::array::uniform3(-10.0..10.0f64),
        s in prop_oneof![Just(0.0), Just(1.0), 0.0..1.0f64],
        n in 0usize..4,
    ) {
        let sampling = if n == 0 { KeyPointSampling::Paper } else { KeyPointSampling::PerSegment(n) };
        let arm = Arm::paper_with(sampling);
        let f = arm.frames(&SVector::from(q));
        let v = Vector3::from(v);
        let bits = |x: SVector<f64, 7>| x.map(f64::to_bits);
        for k in 0..arm.key_points().len() {
            prop_assert_eq!(
                bits(arm.key_point_jacobian_tr_mul(&f, k, &v)),
                bits(arm.key_point_jacobian(&f, k).tr_mul(&v))
            );
        }
        for seg in 0..arm.segment_count() {
            prop_assert_eq!(
                bits(arm.segment_point_jacobian_tr_mul(&f, seg, s, &v)),
                bits(arm.segment_point_jacobian(&f, seg, s).tr_mul(&v))
            );
        }
    }

    #[test]
    fn jacobians_match_central_differences(q in proptest::array::uniform7(-3.1..3.1f64), n in 0usize..4) {
        let sampling = if n == 0 { KeyPointSampling::Paper } else { KeyPointSampling::PerSegment(n) };
        let arm = Arm::paper_with(sampling);
        check_jacobian_by_differences(&arm, SVector::from(q));
    }
}
