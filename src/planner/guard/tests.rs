use super::*;
use crate::kinematics::Arm;
use crate::planner::null_space_projection;
use nalgebra::{SMatrix, SVector, Vector3};

type V7 = SVector<f64, 7>;

fn jacobian_at(q: [f64; 7]) -> SMatrix<f64, 6, 7> {
    let arm = Arm::paper();
    arm.jacobian(&arm.frames(&V7::from(q)))
}

const Q0: [f64; 7] = [0.0, 1.1519, 0.0, -1.4661, 0.0, -0.8727, 1.3];

fn open_box(previous: V7) -> RateBox<7> {
    RateBox {
        previous,
        limits: Some(V7::from_element(0.1)),
        max_acceleration: None,
        dt: 0.01,
        stops: None,
    }
}

/// An approach whose row is gᵀΘ̇ ≥ h for the given g (as −J_pᵀn) and h.
fn approach(distance: f64, closing: f64) -> Approach {
    Approach {
        obstacle: 0,
        segment: 2,
        s: 0.5,
        point: Vector3::zeros(),
        normal: Vector3::x(),
        distance,
        obstacle_velocity: Vector3::new(-closing, 0.0, 0.0),
        velocity_holds_for: f64::INFINITY,
    }
}

fn solve(
    reference: V7,
    j: &SMatrix<f64, 6, 7>,
    rows: &[(V7, Approach)],
    rate_box: &RateBox<7>,
    settings: &GuardSettings,
) -> (V7, GuardReport) {
    let mut guard = Guard::<7>::default();
    let approaches: Vec<Approach> = rows.iter().map(|r| r.1).collect();
    let g_of = |a: &Approach, _: &Vector3<f64>| {
        let i = approaches.iter().position(|b| b == a).unwrap();
        -rows[i].0
    };
    guard.solve(
        &reference,
        j,
        &approaches,
        g_of,
        |v| null_space_projection(j, v),
        rate_box,
        settings,
    )
}

#[test]
fn a_reference_that_meets_every_row_is_returned_as_it_is() {
    let j = jacobian_at(Q0);
    let reference = V7::from([0.01, -0.02, 0.03, 0.0, 0.01, 0.0, -0.01]);
    let g = V7::from([1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]);
    // Far: h = −(d − d_s)/T is very negative.
    let rows = [(g, approach(3.0, 0.0))];
    let (qdot, report) = solve(
        reference,
        &j,
        &rows,
        &open_box(reference),
        &GuardSettings::default(),
    );
    assert_eq!(qdot, reference);
    assert!(!report.constrained && !report.task_yielded);
    assert!(report.unavoidable.is_none());
}

#[test]
fn the_null_space_holds_a_row_it_can_and_the_task_stays_exact() {
    let j = jacobian_at(Q0);
    let reference = V7::from([0.01, -0.02, 0.03, 0.0, 0.01, 0.0, -0.01]);
    // A row along the null-space direction itself: the null space can meet it alone.
    let n = null_space_projection(&j, &V7::from([0.3, -0.2, 0.5, 0.1, -0.4, 0.2, 0.1])).normalize();
    let settings = GuardSettings::default();
    // h = closing − (d − d_s)/T: with d = d_s and closing 0.02 m/s the row asks gᵀΘ̇ ≥ 0.02.
    let rows = [(n, approach(settings.margin, 0.02))];
    let (qdot, report) = solve(reference, &j, &rows, &open_box(reference), &settings);
    assert!(n.dot(&qdot) >= 0.02 - 1e-9, "{}", n.dot(&qdot));
    assert!((j * (qdot - reference)).norm() < 1e-9, "the task moved");
    assert!(report.constrained && !report.task_yielded);
    // The least change: along n only.
    let change = qdot - reference;
    assert!((change - n * n.dot(&change)).norm() < 1e-9);
}

#[test]
fn the_task_gives_way_only_when_the_null_space_cannot_and_then_least() {
    let j = jacobian_at(Q0);
    let reference = V7::zeros();
    // A row orthogonal to the null space: only a task motion can meet it.
    let v = V7::from([0.2, 0.4, -0.1, 0.3, 0.2, -0.5, 0.1]);
    let g = (v - null_space_projection(&j, &v)).normalize();
    let settings = GuardSettings::default();
    let rows = [(g, approach(settings.margin, 0.01))];
    let (qdot, report) = solve(reference, &j, &rows, &open_box(reference), &settings);
    assert!(report.task_yielded);
    assert!(report.violation < 1e-6, "{}", report.violation);
    assert!(g.dot(&qdot) >= 0.01 - 1e-6);
    assert!(qdot.amax() <= 0.1 + 1e-12);
    // Least in the metric: no other point on the row's boundary has a smaller |J·Θ̇|² + ε|Θ̇|².
    let cost = |x: &V7| (j * x).norm_squared() + 1e-3 * x.norm_squared();
    let best = cost(&qdot);
    let mut seed = 7u64;
    for _ in 0..200 {
        let mut r = V7::zeros();
        for x in r.iter_mut() {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            *x = ((seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5) * 0.02;
        }
        // Move along the boundary gᵀx = 0.01 (and stay in the box).
        let x = qdot + (r - g * g.dot(&r));
        if x.amax() <= 0.1 {
            assert!(cost(&x) >= best - 1e-12, "{} < {best}", cost(&x));
        }
    }
}

#[test]
fn the_box_of_rates_and_accelerations_always_holds() {
    let j = jacobian_at(Q0);
    let reference = V7::from_element(0.3); // beyond the rate limits
    let previous = V7::from_element(0.05);
    let rate_box = RateBox {
        previous,
        limits: Some(V7::from_element(0.1)),
        max_acceleration: Some(0.5),
        dt: 0.01,
        stops: None,
    };
    let (qdot, _) = solve(reference, &j, &[], &rate_box, &GuardSettings::default());
    for i in 0..7 {
        assert!(qdot[i] <= 0.1 + 1e-12 && (qdot[i] - previous[i]).abs() <= 0.005 + 1e-12);
    }
}

fn one_joint(previous: f64, limit: Option<f64>, a_max: Option<f64>) -> RateBox<1> {
    RateBox {
        previous: SVector::from([previous]),
        limits: limit.map(|l| SVector::from([l])),
        max_acceleration: a_max,
        dt: 0.01,
        stops: None,
    }
}

fn head_on(g: f64, closing: f64, distance: f64, b: &RateBox<1>, window: f64) -> Escape {
    let v = Vector3::new(-closing, 0.0, 0.0);
    escape(
        &SVector::from([g]),
        (&Vector3::x(), &v),
        distance,
        b,
        window,
    )
}

#[test]
fn escape_matches_the_closed_form_of_one_joint() {
    // g = 2 m/rad, at rest, a = 0.5 rad/s², v = 0.1 rad/s: e(t) = min(t, 0.2)·1.0 m/s.
    let b = one_joint(0.0, Some(0.1), Some(0.5));
    // Closing at 0.1 m/s: e reaches it at t* = 0.1 s, having lost 0.1·0.1 − ½·1·0.01 = 0.005 m.
    let e = head_on(2.0, 0.1, 0.006, &b, 10.0);
    assert!(
        (e.time_to_escape - 0.1).abs() < 1e-9,
        "{}",
        e.time_to_escape
    );
    assert!(e.time_to_contact.is_none());
    let e = head_on(2.0, 0.1, 0.004, &b, 10.0);
    // 0.004 = 0.1·t − ½·t²  ⇒  t = 0.1 − √(0.01 − 0.008).
    let expected = 0.1 - (0.01f64 - 0.008).sqrt();
    assert!((e.time_to_contact.unwrap() - expected).abs() < 1e-12);
    // Faster than the joint can ever open the gap (0.3 m/s > 2·0.1): contact, never an escape.
    let e = head_on(2.0, 0.3, 1.0, &b, 20.0);
    assert_eq!(e.time_to_escape, f64::INFINITY);
    // 1.0 = 0.3·t − (0.2·t − 0.02)  (a ramp of 0.2 s, then 0.2 m/s)  ⇒  t = 9.8 s.
    assert!((e.time_to_contact.unwrap() - 9.8).abs() < 1e-9);
    // ... but not within a shorter alarm horizon.
    assert!(head_on(2.0, 0.3, 1.0, &b, 9.0).time_to_contact.is_none());
    // Without a rate limit the joint escapes any closing speed, eventually: e(t) = t.
    let free = one_joint(0.0, None, Some(0.5));
    let e = head_on(2.0, 3.0, 100.0, &free, 10.0);
    assert!((e.time_to_escape - 3.0).abs() < 1e-6);
    // Without an acceleration bound the best rate is there at once.
    let jump = one_joint(0.0, Some(0.1), None);
    assert!(head_on(2.0, 0.1, 0.01, &jump, 10.0).time_to_escape < 1e-9);
    // A point the joints cannot move (g = 0) cannot escape anything that closes.
    let fixed = head_on(0.0, 0.01, 0.05, &b, 10.0);
    assert!((fixed.time_to_contact.unwrap() - 5.0).abs() < 1e-9);
}
