//! Polynomial segments and the spline.

use proptest::prelude::*;
use trajectory::{JointSegment, JointSpline, Limits, Poly, Profile};

/// Dense sampled peak of |q'| and |q''| of joint `j`.
fn sampled_peaks(s: &JointSegment, j: usize) -> (f64, f64) {
    let (mut v, mut a) = (0.0f64, 0.0f64);
    for i in 0..=20_000 {
        let st = s.state_at(s.period() * f64::from(i) / 20_000.0);
        v = v.max(st.qd[j].abs());
        a = a.max(st.qdd[j].abs());
    }
    (v, a)
}

#[test]
fn paper_cubic_coefficients_are_eq_15() {
    // Eq. 15: a3 = q0, a2 = 0, a1 = 3 dq / T^2, a0 = -2 dq / T^3.
    let (q0, q1, t) = (0.3, 1.1, 5.0);
    let s = JointSegment::rest_to_rest(&[q0], &[q1], Profile::Cubic, t).unwrap();
    let c = s.polynomials()[0].0;
    let dq = q1 - q0;
    let want = [q0, 0.0, 3.0 * dq / (t * t), -2.0 * dq / t.powi(3), 0.0, 0.0];
    for (a, b) in c.iter().zip(want) {
        assert!((a - b).abs() < 1e-15, "{c:?}");
    }
    // Peak velocity 1.5 dq / T at mid period; acceleration 6 dq / T^2 at the ends.
    assert!((s.peak_velocity()[0] - 1.5 * dq / t).abs() < 1e-14);
    assert!((s.peak_acceleration()[0] - 6.0 * dq / (t * t)).abs() < 1e-14);
    assert!((s.state_at(0.0).qdd[0] - 6.0 * dq / (t * t)).abs() < 1e-14);
}

#[test]
fn quintic_starts_and_ends_without_acceleration() {
    let s = JointSegment::rest_to_rest(&[0.0, 1.0], &[2.0, -1.0], Profile::Quintic, 3.0).unwrap();
    for t in [0.0, 3.0] {
        let st = s.state_at(t);
        assert!(
            st.qd.iter().chain(&st.qdd).all(|v| v.abs() < 1e-12),
            "{st:?}"
        );
    }
    let peak = s.peak_acceleration()[0];
    assert!(
        (peak - 10.0 / 3f64.sqrt() * 2.0 / 9.0).abs() < 1e-12,
        "{peak}"
    );
}

#[test]
fn synchronised_period_is_the_tightest_limit() {
    let lim = Limits {
        position: vec![(-10.0, 10.0); 3],
        velocity: vec![0.5, 1.0, 0.2],
        acceleration: vec![1.0, 0.1, 1.0],
    };
    let (q0, q1) = ([0.0, 0.0, 0.0], [1.0, 0.3, -0.1]);
    for profile in [Profile::Cubic, Profile::Quintic] {
        let s = JointSegment::synchronised(&q0, &q1, profile, &lim).unwrap();
        let mut tight = false;
        for j in 0..3 {
            let (v, a) = sampled_peaks(&s, j);
            assert!(
                v <= lim.velocity[j] * (1.0 + 1e-12) && a <= lim.acceleration[j] * (1.0 + 1e-12)
            );
            tight |= (v / lim.velocity[j]).max(a / lim.acceleration[j]) > 1.0 - 1e-6;
        }
        assert!(
            tight,
            "{profile:?}: no joint at its limit, so T is not the shortest"
        );
        // 1 % shorter breaks a limit.
        let faster = JointSegment::rest_to_rest(&q0, &q1, profile, 0.99 * s.period()).unwrap();
        let over = (0..3).any(|j| {
            faster.peak_velocity()[j] > lim.velocity[j]
                || faster.peak_acceleration()[j] > lim.acceleration[j]
        });
        assert!(over);
    }
    let hold = JointSegment::synchronised(&q0, &q0, Profile::Cubic, &lim).unwrap();
    assert_eq!(hold.period(), 0.0);
}

#[test]
fn bad_segments_are_errors() {
    assert!(JointSegment::cubic(&[0.0], &[1.0], &[0.0], &[0.0], 0.0).is_err());
    assert!(JointSegment::cubic(&[0.0], &[1.0], &[0.0], &[0.0], f64::NAN).is_err());
    assert!(JointSegment::cubic(&[0.0], &[f64::INFINITY], &[0.0], &[0.0], 1.0).is_err());
    assert!(JointSegment::cubic(&[0.0], &[1.0, 2.0], &[0.0], &[0.0], 1.0).is_err());
    let lim = Limits::uniform(1, 0.0, 1.0);
    let e = JointSegment::synchronised(&[0.0], &[1.0], Profile::Cubic, &lim).unwrap_err();
    assert!(e.to_string().contains("positive"), "{e}");
    assert!(
        JointSegment::synchronised(
            &[0.0, 1.0],
            &[1.0, 0.0],
            Profile::Cubic,
            &Limits::uniform(1, 1.0, 1.0)
        )
        .is_err()
    );
}

#[test]
fn roots_and_peaks_of_polynomials() {
    // (t - 0.2)(t - 0.5)(t - 0.9) = t^3 - 1.6 t^2 + 0.73 t - 0.09
    let p = Poly([-0.09, 0.73, -1.6, 1.0, 0.0, 0.0]);
    let r = p.roots_in(0.0, 1.0);
    assert_eq!(r.len(), 3);
    for (a, b) in r.iter().zip([0.2, 0.5, 0.9]) {
        assert!((a - b).abs() < 1e-12, "{r:?}");
    }
    assert!(p.roots_in(0.95, 2.0).is_empty());
}

#[test]
fn spline_is_c2_and_exact_on_quadratics() {
    // A quadratic satisfies the spline equations and the one-sided end slopes
    // exactly, so it is reproduced with its derivatives.
    let f = |s: f64| 0.5 - s + 2.0 * s * s;
    let w: Vec<Vec<f64>> = (0..11).map(|k| vec![f(f64::from(k) / 10.0)]).collect();
    let sp = JointSpline::through(&w).unwrap();
    for i in 0..=100 {
        let s = f64::from(i) / 100.0;
        let (q, dq, ddq) = sp.eval(s);
        assert!((q[0] - f(s)).abs() < 1e-12 && (dq[0] - (4.0 * s - 1.0)).abs() < 1e-10);
        assert!((ddq[0] - 4.0).abs() < 1e-8, "{s} {}", ddq[0]);
    }
    assert!(JointSpline::through(&w[..1]).is_err());
    assert!(JointSpline::through(&[vec![0.0], vec![f64::NAN]]).is_err());
}

proptest! {
    #[test]
    fn segments_meet_their_boundary_conditions(
        q0 in prop::collection::vec(-3.0..3.0f64, 5),
        q1 in prop::collection::vec(-3.0..3.0f64, 5),
        v0 in prop::collection::vec(-1.0..1.0f64, 5),
        v1 in prop::collection::vec(-1.0..1.0f64, 5),
        a0 in prop::collection::vec(-1.0..1.0f64, 5),
        a1 in prop::collection::vec(-1.0..1.0f64, 5),
        t in 0.1..10.0f64,
    ) {
        let c = JointSegment::cubic(&q0, &q1, &v0, &v1, t).unwrap();
        let q = JointSegment::quintic(&q0, &q1, &v0, &v1, &a0, &a1, t).unwrap();
        let tol = |x: f64| 1e-9 * (1.0 + x.abs());
        for (s, accel) in [(&c, false), (&q, true)] {
            let (b, e) = (s.state_at(0.0), s.state_at(t));
            for j in 0..5 {
                prop_assert!((b.q[j] - q0[j]).abs() < tol(q0[j]) && (e.q[j] - q1[j]).abs() < tol(q1[j]) * 10.0);
                prop_assert!((b.qd[j] - v0[j]).abs() < 1e-9 && (e.qd[j] - v1[j]).abs() < 1e-8 * (1.0 + 1.0 / t));
                if accel {
                    prop_assert!((b.qdd[j] - a0[j]).abs() < 1e-9 && (e.qdd[j] - a1[j]).abs() < 1e-7 * (1.0 + 1.0 / (t * t)));
                }
            }
            // The exact peaks bound dense samples and are reached by them.
            let (pv, pa) = (s.peak_velocity(), s.peak_acceleration());
            for j in 0..5 {
                let mut sv = 0.0f64;
                let mut sa = 0.0f64;
                for i in 0..=2000 {
                    let st = s.state_at(t * f64::from(i) / 2000.0);
                    sv = sv.max(st.qd[j].abs());
                    sa = sa.max(st.qdd[j].abs());
                }
                prop_assert!(sv <= pv[j] * (1.0 + 1e-9) + 1e-12 && sv >= pv[j] * (1.0 - 1e-4) - 1e-12);
                prop_assert!(sa <= pa[j] * (1.0 + 1e-9) + 1e-12 && sa >= pa[j] * (1.0 - 1e-3) - 1e-12);
            }
        }
    }

    #[test]
    fn synchronised_segments_stay_within_limits(
        q0 in prop::collection::vec(-3.0..3.0f64, 4),
        q1 in prop::collection::vec(-3.0..3.0f64, 4),
        v in prop::collection::vec(0.05..3.0f64, 4),
        a in prop::collection::vec(0.05..3.0f64, 4),
        quintic in any::<bool>(),
    ) {
        let lim = Limits { position: vec![(-3.0, 3.0); 4], velocity: v.clone(), acceleration: a.clone() };
        let profile = if quintic { Profile::Quintic } else { Profile::Cubic };
        let s = JointSegment::synchronised(&q0, &q1, profile, &lim).unwrap();
        let (pv, pa) = (s.peak_velocity(), s.peak_acceleration());
        for j in 0..4 {
            prop_assert!(pv[j] <= v[j] * (1.0 + 1e-12) && pa[j] <= a[j] * (1.0 + 1e-12));
        }
        let e = s.state_at(s.period());
        for (j, want) in q1.iter().enumerate() {
            prop_assert!((e.q[j] - want).abs() < 1e-9 && e.qd[j].abs() < 1e-9);
        }
    }
}

#[test]
fn non_finite_polynomials_have_no_roots_and_do_not_hang() {
    assert!(
        Poly([f64::NAN, 1.0, 1.0, 0.0, 0.0, 0.0])
            .roots_in(0.0, 1.0)
            .is_empty()
    );
    assert!(
        Poly([-0.5, 1.0, 0.0, 0.0, 0.0, 0.0])
            .roots_in(f64::NAN, 1.0)
            .is_empty()
    );
    assert!(
        Poly([-0.5, 1.0, 1.0, 0.0, 0.0, 0.0])
            .roots_in(0.0, f64::INFINITY)
            .is_empty()
    );
    let s = JointSegment::hold(&[f64::NAN], 1.0);
    assert!(s.peak_velocity()[0].is_nan() || s.peak_velocity()[0] == 0.0);
}
