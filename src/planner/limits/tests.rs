use super::*;
use crate::kinematics::Arm;
use approx::assert_relative_eq;
use proptest::prelude::*;

fn limits7() -> JointLimits<7> {
    JointLimits {
        lower: SVector::from([-2.0, -1.0, f64::NEG_INFINITY, -2.5, -1.5, -2.0, -3.0]),
        upper: SVector::from([2.0, 1.5, f64::INFINITY, 0.5, 1.5, 2.0, 3.0]),
    }
}

/// A q inside `limits7` (joint 2 is continuous).
fn inside() -> impl Strategy<Value = SVector<f64, 7>> {
    let l = limits7();
    proptest::array::uniform7(0.0..=1.0f64).prop_map(move |u| {
        SVector::from_fn(|i, _| {
            if l.upper[i].is_finite() {
                l.lower[i] + u[i] * (l.upper[i] - l.lower[i])
            } else {
                6.0 * u[i] - 3.0
            }
        })
    })
}

#[test]
fn far_from_the_stops_the_term_is_exactly_zero() {
    let q = SVector::from([0.0, 0.25, 10.0, -1.0, 0.0, 0.0, 0.0]);
    let (drive, any) = limit_drive(&q, &limits7(), &LimitSettings::default());
    assert!(!any);
    assert_eq!(drive, SVector::<f64, 7>::zeros());
    assert_eq!(
        limit_potential(&q, &limits7(), &LimitSettings::default()),
        0.0
    );
}

#[test]
fn the_term_pushes_away_from_the_nearer_stop() {
    let s = LimitSettings::default();
    let mut q = SVector::from([0.0, 0.25, 0.0, -1.0, 0.0, 0.0, 0.0]);
    q[3] = 0.45; // 0.05 rad below q⁺ = 0.5, band 0.3
    let (drive, any) = limit_drive(&q, &limits7(), &s);
    assert!(any);
    assert!(drive[3] < 0.0);
    assert_relative_eq!(drive[3], -0.1 * (0.25f64 / 0.3).powi(2), epsilon = 1e-15);
    q[3] = 0.6; // past the stop: the full gain
    assert_eq!(limit_drive(&q, &limits7(), &s).0[3], -0.1);
}

proptest! {
    /// ∂W/∂q against central differences of W, everywhere (in the bands and beyond the stops).
    #[test]
    fn drive_is_the_gradient_of_the_potential(
        u in proptest::array::uniform7(-0.2..1.2f64),
    ) {
        let l = limits7();
        let s = LimitSettings { gain: 0.3, band: 0.15 };
        let q = SVector::<f64, 7>::from_fn(|i, _| {
            if l.upper[i].is_finite() { l.lower[i] + u[i] * (l.upper[i] - l.lower[i]) } else { u[i] }
        });
        let (drive, _) = limit_drive(&q, &l, &s);
        let h = 1e-6;
        for i in 0..7 {
            let mut e = SVector::<f64, 7>::zeros();
            e[i] = h;
            let fd = (limit_potential(&(q + e), &l, &s) - limit_potential(&(q - e), &l, &s)) / (2.0 * h);
            prop_assert!((fd - drive[i]).abs() < 1e-7, "joint {i}: fd {fd}, analytic {}", drive[i]);
        }
    }

    /// The hard stop: q + Θ̇·Δt never leaves [q⁻, q⁺], whatever Θ̇, Δt and acceleration bound,
    /// in floating point.
    #[test]
    fn the_hard_stop_never_crosses_a_limit(
        q in inside(),
        qdot in proptest::array::uniform7(-1e3..1e3f64),
        dt in 1e-5..10.0f64,
        accel in proptest::option::of(1e-6..1e3f64),
    ) {
        let l = limits7();
        let bounds = stop_bounds(&q, &l, accel, dt);
        prop_assert!((0..7).all(|i| bounds.0[i] <= 0.0 && bounds.1[i] >= 0.0));
        let (out, _) = hard_stop(&SVector::from(qdot), (&bounds.0, &bounds.1));
        let next = q + out * dt;
        prop_assert!(l.contains(&next), "q {q:?} + {out:?}·{dt} = {next:?}");
    }

    /// Right at a stop: not even an ulp past it.
    #[test]
    fn at_the_stop_the_joint_stays(v in -10.0..10.0f64, dt in 1e-5..1.0f64) {
        let l = limits7();
        let mut q = SVector::from([0.0, 0.25, 0.0, -1.0, 0.0, 0.0, 0.0]);
        q[3] = 0.5;
        q[0] = -2.0;
        let bounds = stop_bounds(&q, &l, Some(0.5), dt);
        let (out, _) = hard_stop(&SVector::from_element(v), (&bounds.0, &bounds.1));
        prop_assert!(l.contains(&(q + out * dt)));
    }

    /// The braking curve can be followed without braking harder than a: v ≤ v_b(d) ⇒
    /// v − a·Δt ≤ v_b(d − v·Δt).
    #[test]
    fn the_braking_curve_is_consistent(
        d in 1e-6..10.0f64,
        frac in 0.0..=1.0f64,
        a in 1e-3..10.0f64,
        dt in 1e-3..0.5f64,
    ) {
        let vb = braking_speed(d, Some(a), dt);
        prop_assert!(vb <= d / dt * (1.0 + 1e-12));
        let v = frac * vb;
        let next = braking_speed(d - v * dt, Some(a), dt);
        prop_assert!(v - a * dt <= next + 1e-9 * (1.0 + vb), "v {v}, δ {}, next {next}", a * dt);
    }

    /// Saturating one joint of a 7-joint arm keeps the task velocity J·Θ̇ (six free joints).
    #[test]
    fn saturation_keeps_the_task(
        q in inside(),
        plan in proptest::array::uniform7(-0.2..0.2f64),
        joint in 0usize..7,
    ) {
        let arm = Arm::paper();
        let at = arm.posed(&q);
        let mut j = SMatrix::<f64, 6, 7>::zeros();
        arm.jacobian_into(at.frames(), &mut j);
        // The other six joints must be able to make up the task (J without the column regular).
        let mut free = j;
        free.column_mut(joint).fill(0.0);
        prop_assume!((free * free.transpose()).determinant().abs() > 1e-3);
        let plan = SVector::from(plan);
        let mut hi = SVector::<f64, 7>::from_element(f64::INFINITY);
        let lo = SVector::<f64, 7>::from_element(f64::NEG_INFINITY);
        hi[joint] = plan[joint] - 0.05;
        let (out, held) = saturate(&plan, &j, (&lo, &hi), 1e-3);
        prop_assert!(held >= 1);
        prop_assert!(out[joint] <= hi[joint]);
        let e = (j * (out - plan)).norm();
        // Unless the others had to be held too, the task is kept exactly.
        if held == 1 {
            prop_assert!(e < 1e-9 * (1.0 + (j * plan).norm()), "task error {e}");
        }
    }
}

#[test]
fn braking_from_full_speed_stops_at_the_limit() {
    // A joint racing toward q⁺ = 0.5 at 1 rad/s with a = 0.5 rad/s², Δt = 0.05 s: following the
    // stop intervals and the acceleration bound it comes to rest inside, never braking harder.
    let l = limits7();
    let (a, dt) = (0.5, 0.05);
    let mut q = SVector::from([0.0, 0.25, 0.0, -1.0, 0.0, 0.0, 0.0]);
    let mut prev = SVector::<f64, 7>::zeros();
    let want = SVector::from([0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0]);
    for _ in 0..2000 {
        let change = (want - prev).map(|c| c.clamp(-a * dt, a * dt));
        let (lo, hi) = stop_bounds(&q, &l, Some(a), dt);
        let (qdot, _) = hard_stop(&(prev + change), (&lo, &hi));
        assert!((qdot - prev).amax() <= a * dt * (1.0 + 1e-9) + 1e-12);
        q += qdot * dt;
        assert!(l.contains(&q));
        prev = qdot;
    }
    assert!(q[3] > 0.5 - 1e-3, "reaches the stop: {}", q[3]);
    assert!(prev[3].abs() < 1e-9);
}

#[test]
fn closest_names_the_joint_nearest_a_stop() {
    let q = SVector::from([0.0, 0.25, 50.0, 0.4, 0.0, 0.0, 0.0]);
    let c = limits7().closest(&q).unwrap();
    assert_eq!(c.joint, 3);
    assert_relative_eq!(c.margin, 0.1, epsilon = 1e-15);
    assert_eq!(JointLimits::<7>::default().closest(&q), None);
}
