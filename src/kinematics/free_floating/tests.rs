//! Invariants of the free-floating model: two derivations of J_g agree, J_g matches the simulated
//! end-effector motion, momentum stays zero, a heavy base gives the fixed-base Jacobian.

use super::*;
use nalgebra::{DMatrix, Quaternion, Rotation3};
use proptest::prelude::*;

/// max |a − b| / max(|b|, 1) over entries (the vectors' comparison).
fn rel_err<const R: usize, const C: usize>(a: &SMatrix<f64, R, C>, b: &SMatrix<f64, R, C>) -> f64 {
    a.iter()
        .zip(b.iter())
        .map(|(x, y)| (x - y).abs() / y.abs().max(1.0))
        .fold(0.0, f64::max)
}

/// max |a − b| / max |b|.
fn rel_to_max<const R: usize, const C: usize>(
    a: &SMatrix<f64, R, C>,
    b: &SMatrix<f64, R, C>,
) -> f64 {
    (a - b).amax() / b.amax()
}

/// SplitMix64: reproducible random numbers from a proptest seed.
struct Rng(u64);

impl Rng {
    fn next_f64(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
    }
    fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.next_f64()
    }
    fn vec3(&mut self, lo: f64, hi: f64) -> Vector3<f64> {
        Vector3::new(
            self.uniform(lo, hi),
            self.uniform(lo, hi),
            self.uniform(lo, hi),
        )
    }
    fn rotation(&mut self) -> UnitQuaternion<f64> {
        let q = Quaternion::new(
            self.uniform(-1.0, 1.0),
            self.uniform(-1.0, 1.0),
            self.uniform(-1.0, 1.0),
            self.uniform(-1.0, 1.0),
        );
        UnitQuaternion::from_quaternion(q + Quaternion::new(1e-3, 0.0, 0.0, 0.0))
    }
    /// A uniform box with random edges and random axes, CoM at `com`.
    fn body(
        &mut self,
        mass: f64,
        edge_lo: f64,
        edge_hi: f64,
        com: Vector3<f64>,
    ) -> RigidBodyInertia {
        let b = RigidBodyInertia::uniform_box(
            mass,
            [
                self.uniform(edge_lo, edge_hi),
                self.uniform(edge_lo, edge_hi),
                self.uniform(edge_lo, edge_hi),
            ],
        );
        let r = self.rotation().to_rotation_matrix().into_inner();
        RigidBodyInertia::new(mass, com, r * b.inertia * r.transpose())
    }
    fn model(&mut self) -> FreeFloatingModel<7> {
        let m0 = self.uniform(200.0, 5000.0);
        let base = self.body(m0, 1.0, 3.0, Vector3::zeros());
        let links = std::array::from_fn(|_| {
            let m = self.uniform(5.0, 200.0);
            let c = self.vec3(-1.5, 1.5);
            self.body(m, 0.1, 3.0, c)
        });
        let mount = Pose::from_parts(Translation3::from(self.vec3(-2.0, 2.0)), self.rotation());
        FreeFloatingModel {
            base,
            pose_base_mount: mount,
            links,
        }
    }
    fn pose(&mut self) -> Pose {
        Pose::from_parts(Translation3::from(self.vec3(-5.0, 5.0)), self.rotation())
    }
    fn joints(&mut self, lo: f64, hi: f64) -> SVector<f64, 7> {
        SVector::from_fn(|_, _| self.uniform(lo, hi))
    }
}

/// The paper's defaults or a random physical model, by seed.
fn model_for(seed: u64, rng: &mut Rng) -> FreeFloatingModel<7> {
    if seed.is_multiple_of(3) {
        FreeFloatingModel::paper_default()
    } else {
        rng.model()
    }
}

#[test]
fn paper_defaults_are_valid_and_match_their_rationale() {
    let m = FreeFloatingModel::paper_default();
    m.validate().unwrap();
    let arm_mass: f64 = m.links.iter().map(|l| l.mass).sum();
    assert!(
        (arm_mass - 557.6090333601264).abs() < 1e-9,
        "arm mass {arm_mass}"
    );
    assert!((m.links[0].mass - 76.24224511343253).abs() < 1e-12);
    assert_eq!(m.links[0].com, Vector3::new(0.0, 0.5885, 0.0));
    assert_eq!(m.links[6].com, Vector3::new(0.0, 0.0, -0.5885));
    assert!((m.links[6].inertia[(2, 2)] - 1.715450515052232).abs() < 1e-12);
    assert!((m.links[0].inertia[(0, 0)] - 9.659441355921649).abs() < 1e-12);
    assert_eq!(
        m.base.inertia,
        Matrix3::from_diagonal(&Vector3::new(3690.0, 3690.0, 2880.0))
    );
    assert_eq!(
        m.pose_base_mount.translation.vector,
        Vector3::new(0.0, 0.0, 1.5)
    );
}

#[test]
fn validation_names_the_field() {
    let good = FreeFloatingModel::paper_default();
    let field_of = |m: &FreeFloatingModel<7>| match m.validate() {
        Err(FreeFloatingError::Invalid { field, .. }) => field,
        other => panic!("expected an Invalid error, got {other:?}"),
    };
    let mut m = good;
    m.links[3].mass = -1.0;
    assert_eq!(field_of(&m), "links[3].mass");
    let mut m = good;
    m.links[3].com.y = f64::NAN;
    assert_eq!(field_of(&m), "links[3].com");
    let mut m = good;
    m.links[3].inertia = Matrix3::from_diagonal(&Vector3::new(1.0, 1.0, 2.5)); // 2.5 > 1 + 1
    assert_eq!(field_of(&m), "links[3].inertia");
    let mut m = good;
    m.links[2].inertia[(0, 1)] = 0.5; // not symmetric
    assert_eq!(field_of(&m), "links[2].inertia");
    let mut m = good;
    m.links[1].inertia = Matrix3::from_diagonal(&Vector3::new(1.0, 1.0, 0.0)); // a rod: singular
    assert_eq!(field_of(&m), "links[1].inertia");
    let mut m = good;
    m.base.inertia[(2, 2)] = -1.0;
    assert_eq!(field_of(&m), "base.inertia");
    let mut m = good;
    m.base.com = Vector3::new(0.0, 0.0, 0.1);
    assert_eq!(field_of(&m), "base.com");
    // The planar limit I_z = I_x + I_y is physical.
    let plate = RigidBodyInertia::new(
        1.0,
        Vector3::zeros(),
        Matrix3::from_diagonal(&Vector3::new(1.0, 2.0, 3.0)),
    );
    plate.validate("plate").unwrap();
}

#[test]
fn h_matrices_reproduce_the_momentum_of_the_moving_bodies() {
    // h = H_b t₀ + H_bm Θ̇ for an arbitrary t₀, against the velocities propagated along the chain.
    let arm = Arm::paper();
    let mut rng = Rng(5);
    for seed in 0..20 {
        let model = model_for(seed, &mut rng);
        let (pose, q, qdot) = (rng.pose(), rng.joints(-3.1, 3.1), rng.joints(-0.1, 0.1));
        let t0 = Vector6::from_fn(|_, _| rng.uniform(-0.1, 0.1));
        let cfg = model.configuration(&arm, &pose, &q);
        let (h_b, h_bm) = model.momentum_matrices(&cfg);
        let h = h_b * t0 + h_bm * qdot;
        let mom = model.momentum(&cfg, &t0, &qdot);
        let expect = Vector6::new(
            mom.linear.x,
            mom.linear.y,
            mom.linear.z,
            mom.angular_about_base_com.x,
            mom.angular_about_base_com.y,
            mom.angular_about_base_com.z,
        );
        let scale = mom.max_body_linear.max(mom.max_body_angular);
        assert!(
            (h - expect).amax() <= 1e-12 * scale,
            "seed {seed}: {h} vs {expect}"
        );
        assert!(
            (h_b - h_b.transpose()).amax() <= 1e-12 * h_b.amax(),
            "H_b must be symmetric"
        );
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn two_derivations_of_jg_agree(seed in any::<u64>()) {
        let arm = Arm::paper();
        let mut rng = Rng(seed);
        let model = model_for(seed, &mut rng);
        let (pose, q) = (rng.pose(), rng.joints(-3.1, 3.1));
        let a = model.jacobians(&arm, &pose, &q).unwrap();
        let (j_g, base_map) = model.generalized_jacobian_by_momentum(&arm, &pose, &q).unwrap();
        prop_assert!(rel_err(&a.j_g, &j_g) <= 1e-10, "J_g: {}", rel_err(&a.j_g, &j_g));
        prop_assert!(rel_err(&a.base_map, &base_map) <= 1e-10, "base map: {}", rel_err(&a.base_map, &base_map));
        // and the explicit formula J_m − J_b·H_b⁻¹·H_bm with a dense general inverse
        let h_b_inv = DMatrix::from_column_slice(6, 6, a.h_b.as_slice()).try_inverse().unwrap();
        let h_b_inv = Matrix6::from_column_slice(h_b_inv.as_slice());
        let explicit = a.j_m - a.j_b * h_b_inv * a.h_bm;
        prop_assert!(rel_err(&a.j_g, &explicit) <= 1e-10, "explicit: {}", rel_err(&a.j_g, &explicit));
    }

    #[test]
    fn total_momentum_is_zero_with_the_models_base_twist(seed in any::<u64>()) {
        let arm = Arm::paper();
        let mut rng = Rng(seed);
        let model = model_for(seed, &mut rng);
        let (pose, q, qdot) = (rng.pose(), rng.joints(-3.1, 3.1), rng.joints(-0.1, 0.1));
        let t0 = model.base_twist(&arm, &pose, &q, &qdot).unwrap();
        let cfg = model.configuration(&arm, &pose, &q);
        let m = model.momentum(&cfg, &t0, &qdot);
        prop_assert!(m.linear.norm() <= 1e-9 * m.max_body_linear, "P = {} vs {}", m.linear.norm(), m.max_body_linear);
        prop_assert!(m.angular_about_base_com.norm() <= 1e-9 * m.max_body_angular, "L = {} vs {}", m.angular_about_base_com.norm(), m.max_body_angular);
        // Guard: a fixed base (t₀ = 0) does not conserve momentum, so the check above is not vacuous.
        let fixed = model.momentum(&cfg, &Vector6::zeros(), &qdot);
        prop_assert!(fixed.linear.norm() > 1e-6 * fixed.max_body_linear || fixed.angular_about_base_com.norm() > 1e-6 * fixed.max_body_angular);
    }

    #[test]
    fn jg_does_not_depend_on_the_base_position(seed in any::<u64>()) {
        let arm = Arm::paper();
        let mut rng = Rng(seed);
        let model = model_for(seed, &mut rng);
        let (pose, q) = (rng.pose(), rng.joints(-3.1, 3.1));
        let moved = Pose::from_parts(Translation3::from(rng.vec3(-50.0, 50.0)), pose.rotation);
        let a = model.jacobians(&arm, &pose, &q).unwrap();
        let b = model.jacobians(&arm, &moved, &q).unwrap();
        prop_assert!(rel_err(&a.j_g, &b.j_g) <= 1e-10);
    }
}

/// The simulated state: base CoM position, base attitude (quaternion as a 4-vector), joints.
#[derive(Clone, Copy)]
struct State {
    r0: Vector3<f64>,
    quat: nalgebra::Vector4<f64>,
    q: SVector<f64, 7>,
}

impl State {
    fn pose(&self) -> Pose {
        let q = UnitQuaternion::from_quaternion(Quaternion::from(self.quat));
        Pose::from_parts(Translation3::from(self.r0), q)
    }
    fn axpy(&self, h: f64, d: &State) -> State {
        State {
            r0: self.r0 + d.r0 * h,
            quat: self.quat + d.quat * h,
            q: self.q + d.q * h,
        }
    }
}

/// d/dt of the state under zero momentum: ṙ₀ = v₀, q̇uat = ½ [0; ω₀] ⊗ quat (ω₀ in world axes), Θ̇.
/// The base twist comes from the momentum route, so the simulation does not share H_b, H_bm with
/// the J_g under test.
fn rate(model: &FreeFloatingModel<7>, arm: &Arm<7>, s: &State, qdot: &SVector<f64, 7>) -> State {
    let (_, base_map) = model
        .generalized_jacobian_by_momentum(arm, &s.pose(), &s.q)
        .unwrap();
    let t0 = base_map * qdot;
    let w = Quaternion::new(0.0, t0[3], t0[4], t0[5]);
    let dq = w * Quaternion::from(s.quat) * 0.5;
    State {
        r0: t0.fixed_rows::<3>(0).into_owned(),
        quat: dq.coords,
        q: *qdot,
    }
}

/// RK4 from `s` over `duration` (negative: backwards) in `steps` steps.
fn simulate(
    model: &FreeFloatingModel<7>,
    arm: &Arm<7>,
    s: &State,
    qdot: &SVector<f64, 7>,
    duration: f64,
    steps: usize,
) -> State {
    let h = duration / steps as f64;
    let mut s = *s;
    for _ in 0..steps {
        let k1 = rate(model, arm, &s, qdot);
        let k2 = rate(model, arm, &s.axpy(h / 2.0, &k1), qdot);
        let k3 = rate(model, arm, &s.axpy(h / 2.0, &k2), qdot);
        let k4 = rate(model, arm, &s.axpy(h, &k3), qdot);
        s = State {
            r0: s.r0 + (k1.r0 + k2.r0 * 2.0 + k3.r0 * 2.0 + k4.r0) * (h / 6.0),
            quat: s.quat + (k1.quat + k2.quat * 2.0 + k3.quat * 2.0 + k4.quat) * (h / 6.0),
            q: s.q + (k1.q + k2.q * 2.0 + k3.q * 2.0 + k4.q) * (h / 6.0),
        };
    }
    s
}

#[test]
fn jg_matches_finite_differences_of_the_simulated_motion() {
    let arm = Arm::paper();
    let mut rng = Rng(17);
    for seed in 0..9u64 {
        let model = model_for(seed, &mut rng);
        let pose = rng.pose();
        let start = State {
            r0: pose.translation.vector,
            quat: pose.rotation.coords,
            q: rng.joints(-3.1, 3.1),
        };
        let qdot = rng.joints(-0.1, 0.1);
        let dt = 1e-3;
        let ee = |s: &State| {
            let cfg = model.configuration(&arm, &s.pose(), &s.q);
            (cfg.position_world_ee(), cfg.rotation_world_ee())
        };
        let (p_plus, r_plus) = ee(&simulate(&model, &arm, &start, &qdot, dt, 10));
        let (p_minus, r_minus) = ee(&simulate(&model, &arm, &start, &qdot, -dt, 10));
        let v_fd = (p_plus - p_minus) / (2.0 * dt);
        let w_fd = Rotation3::from_matrix_unchecked(r_plus * r_minus.transpose()).scaled_axis()
            / (2.0 * dt);
        let fd = Vector6::new(v_fd.x, v_fd.y, v_fd.z, w_fd.x, w_fd.y, w_fd.z);
        let ff = model.jacobians(&arm, &start.pose(), &start.q).unwrap();
        let te = ff.ee_twist(&qdot);
        let err = (te - fd).amax() / te.amax();
        assert!(
            err <= 1e-7,
            "seed {seed}: J_g Θ̇ {te} vs simulated {fd} (rel {err:e})"
        );
        // The fixed-base Jacobian does not describe this motion (so the check can fail).
        let fixed = ff.j_m * qdot;
        assert!(
            (fixed - fd).amax() / te.amax() > 1e-3,
            "seed {seed}: J_m would pass too"
        );
    }
}

#[test]
fn heavy_base_gives_the_fixed_base_jacobian() {
    let arm = Arm::paper();
    let mut rng = Rng(23);
    for seed in 0..12u64 {
        let model = model_for(seed, &mut rng);
        let (pose, q) = (rng.pose(), rng.joints(-3.1, 3.1));
        // The fixed-base J of kinematics, expressed in W: blkdiag(R_w0, R_w0)·J.
        let r_w0 = (pose * model.pose_base_mount)
            .rotation
            .to_rotation_matrix()
            .into_inner();
        let j = arm.jacobian(&arm.frames(&q));
        let mut j_world = Jacobian::<7>::zeros();
        j_world
            .fixed_view_mut::<3, 7>(0, 0)
            .copy_from(&(r_w0 * j.fixed_view::<3, 7>(0, 0)));
        j_world
            .fixed_view_mut::<3, 7>(3, 0)
            .copy_from(&(r_w0 * j.fixed_view::<3, 7>(3, 0)));
        let gap = |scale: f64| {
            let ff = model
                .with_base_scaled(scale)
                .jacobians(&arm, &pose, &q)
                .unwrap();
            rel_to_max(&ff.j_g, &j_world)
        };
        let (g1, g6, g9) = (gap(1.0), gap(1e6), gap(1e9));
        assert!(g1 > 1e-3, "seed {seed}: a real base must move ({g1:e})");
        assert!(
            g9 <= 1e-6 && g9 < g6 * 1e-2,
            "seed {seed}: J_g → J: {g1:e}, {g6:e}, {g9:e}"
        );
    }
}
