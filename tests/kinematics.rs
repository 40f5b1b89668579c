//! Mathematics of the analytic core: the Jacobians against finite
//! differences of the inverse kinematics, the symmetries the geometry
//! implies (120° rotation, the mirrors that map mode k to mode k+4), the
//! isotropic pose of the paper, and the statics against the nonlinear spring
//! mechanism they linearise.
//!
//! A failure names the pose and mode; FD tolerances are derived from the
//! step size (truncation h²·|rho'''| and rounding eps·|rho|/h), so a failure
//! beyond them is a wrong formula, not noise.

use isoloci::kinematics::geometry::{V2, rails};
use isoloci::kinematics::statics::{Statics, actuator_forces};
use isoloci::{Design, Jacobians, Pose, WorkingMode};
use nalgebra::{Matrix3, Vector3};
use proptest::prelude::*;
use proptest::test_runner::FileFailurePersistence;

fn designs() -> Vec<Design> {
    vec![
        Design::new(1.0, 2.0, 1.0).unwrap(),
        Design::new(1.0, 2.0, 2.0).unwrap(),
        Design::new(1.0, 1.5, 0.5).unwrap(),
        Design::new(0.25, 0.6, 0.5).unwrap(),
    ]
}

/// A pose in the box [-d - r, d + r]² × (-pi, pi] from unit-interval samples.
fn pose_in(design: &Design, s: [f64; 3]) -> Pose {
    let w = design.paper().unwrap().d + design.paper().unwrap().r;
    Pose::new(
        (2.0 * s[0] - 1.0) * w,
        (2.0 * s[1] - 1.0) * w,
        (2.0 * s[2] - 1.0) * std::f64::consts::PI,
    )
}

proptest! {
    #![proptest_config(ProptestConfig {
        cases: 400,
        failure_persistence: Some(Box::new(FileFailurePersistence::Direct("proptest-regressions/kinematics.txt"))),
        ..ProptestConfig::default()
    })]

    /// J·K = I wherever both exist (J from the library's A⁻¹B).
    #[test]
    fn j_times_k_is_identity(di in 0usize..4, mi in 0usize..8, s in prop::array::uniform3(0.0f64..1.0)) {
        let design = &designs()[di];
        let mode = WorkingMode::ALL[mi];
        let Ok(q) = design.inverse(pose_in(design, s), mode) else { return Ok(()) };
        let jac = Jacobians::new(&q, design.char_len());
        prop_assume!(jac.kappa_a() > 1e-3 && jac.kappa_b() > 1e-3);
        let (k, j) = (jac.k_matrix().unwrap(), jac.j_matrix().unwrap());
        // Rounding in the inverse grows like 1/kappa: 1e-3 leaves ~1e-12.
        prop_assert!((j * k - Matrix3::identity()).norm() < 1e-10);
        // Kbar = K·T⁻¹... i.e. the third column of K divided by L.
        let kbar = jac.kbar().unwrap();
        let mut want = k;
        want.set_column(2, &(k.column(2) / design.char_len()));
        prop_assert!((kbar - want).norm() <= 1e-14 * want.norm());
    }

    /// Rotating the whole mechanism by 120° and relabelling legs i -> i+1:
    /// P -> R·P, theta unchanged (the platform turns with its labels), the
    /// mode's signs move with the legs, rho and every kappa are carried over.
    #[test]
    fn rotation_by_120_degrees_is_a_symmetry(di in 0usize..4, mi in 0usize..8, s in prop::array::uniform3(0.0f64..1.0)) {
        let design = &designs()[di];
        let mode = WorkingMode::ALL[mi];
        let pose = pose_in(design, s);
        let Ok(q) = design.inverse(pose, mode) else { return Ok(()) };
        let (sn, cs) = (2.0 * std::f64::consts::PI / 3.0).sin_cos();
        let p2 = V2::new(cs * pose.x - sn * pose.y, sn * pose.x + cs * pose.y);
        let mode2 = mode.permuted([1, 2, 0]);
        let q2 = design.inverse(Pose::new(p2.x, p2.y, pose.theta), mode2).expect("rotated pose is reachable");
        for i in 0..3 {
            prop_assert!((q2.q[(i + 1) % 3] - q.q[i]).abs() <= 1e-12 * design.scale());
        }
        let k1 = Jacobians::new(&q, design.char_len()).kappas();
        let k2 = Jacobians::new(&q2, design.char_len()).kappas();
        for (a, b) in k1.iter().zip(&k2) {
            // Both matrices carry rounding of ~eps relative; that moves
            // kappa by ~eps/kappa relative, i.e. ~eps absolute at any kappa.
            prop_assert!((a - b).abs() <= 1e-12, "{k1:?} vs {k2:?}");
        }
    }

    /// The mirror about the axis through O along n_j maps rail j to itself
    /// (e_j -> -e_j) and swaps the other two (e_i -> -e_sigma(i)). The mirrored
    /// pose is (M_j·P, -theta); every m_i changes sign, so mode k maps to the
    /// mode with all signs flipped and legs relabelled — mode k+4 when j is
    /// the odd leg of mode k (j = 1 for WM1, WM2; 2 for WM3; 3 for WM4).
    /// rho_sigma(i) = -rho_i, and all kappas agree.
    #[test]
    fn mirror_maps_mode_k_to_k_plus_4(di in 0usize..4, k in 1i64..=8, s in prop::array::uniform3(0.0f64..1.0)) {
        let design = &designs()[di];
        let mode = WorkingMode::new(k).unwrap();
        let j = match (k - 1) % 4 { 0 | 1 => 0, 2 => 1, _ => 2 };
        let sigma: [usize; 3] = match j { 0 => [0, 2, 1], 1 => [2, 1, 0], _ => [1, 0, 2] };
        let pose = pose_in(design, s);
        let Ok(q) = design.inverse(pose, mode) else { return Ok(()) };
        let n = rails(1.0)[j].n;
        let mirror = |v: V2| n * (2.0 * n.dot(&v)) - v;
        let p2 = mirror(pose.p());
        let mode2 = mode.flipped().permuted(sigma);
        prop_assert_eq!(mode2.number() as i64, if k <= 4 { k + 4 } else { k - 4 });
        let q2 = design.inverse(Pose::new(p2.x, p2.y, -pose.theta), mode2).expect("mirrored pose is reachable");
        for (i, &si) in sigma.iter().enumerate() {
            prop_assert!((q2.q[si] + q.q[i]).abs() <= 1e-12 * design.scale());
            prop_assert!((q2.diag_b[si] + q.diag_b[i]).abs() <= 1e-12 * design.scale());
        }
        let k1 = Jacobians::new(&q, design.char_len()).kappas();
        let k2 = Jacobians::new(&q2, design.char_len()).kappas();
        for (a, b) in k1.iter().zip(&k2) {
            prop_assert!((a - b).abs() <= 1e-12, "{k1:?} vs {k2:?}");
        }
    }

    /// The linear statics is the linearisation of the spring mechanism: with
    /// U(x) = ½·Σ k_i (rho_i(x) - rho_i0)² - wᵀx, the gradient at
    /// x0 + C·w is O(|w|²). Shrinking w tenfold must shrink the residual
    /// gradient (relative to |w|) about tenfold; the FD gradient (h = 1e-6)
    /// is exact to ~1e-9 relative, far below the residuals compared.
    #[test]
    fn compliance_linearises_the_spring_mechanism(mi in 0usize..8, s in prop::array::uniform3(0.0f64..1.0), wdir in prop::array::uniform3(-1.0f64..1.0)) {
        let design = &designs()[0];
        let mode = WorkingMode::ALL[mi];
        let pose = pose_in(design, s);
        let Ok(q) = design.inverse(pose, mode) else { return Ok(()) };
        let jac = Jacobians::new(&q, design.char_len());
        prop_assume!(jac.kappa_a() > 0.05 && jac.kappa_b() > 0.2);
        let kk = [1e4, 2e4, 1.5e4];
        let st = Statics::new(&jac, kk).unwrap();
        // The compliance is J·diag(1/k)·Jᵀ and is the inverse of Kᵀ·diag(k)·K.
        prop_assert!((st.compliance * st.stiffness - Matrix3::identity()).norm() < 1e-8);
        let rho0 = Vector3::from(q.q);
        let energy_grad = |x: Vector3<f64>, w: Vector3<f64>| -> Option<Vector3<f64>> {
            let u = |x: Vector3<f64>| -> Option<f64> {
                let r = Vector3::from(design.inverse(Pose::new(x[0], x[1], x[2]), mode).ok()?.q) - rho0;
                Some(0.5 * (0..3).map(|i| kk[i] * r[i] * r[i]).sum::<f64>() - w.dot(&x))
            };
            let h = 1e-6;
            let mut g = Vector3::zeros();
            for j in 0..3 {
                let mut e = Vector3::zeros();
                e[j] = h;
                g[j] = (u(x + e)? - u(x - e)?) / (2.0 * h);
            }
            Some(g)
        };
        let wd = Vector3::from(wdir);
        prop_assume!(wd.norm() > 0.1);
        let x0 = Vector3::new(pose.x, pose.y, pose.theta);
        // The central difference of the energy has an error of h²/6 times
        // its third derivative, which does not depend on the load (k·K·K',
        // up to ~1e7 here, so ~1e-6 N): measure it at the unloaded pose,
        // where the exact gradient is 0, and take it out (it varies by
        // O(|dx|) over the displacement, far below the residual).
        let floor = energy_grad(x0, Vector3::zeros()).unwrap();
        let mut rel = Vec::new();
        for scale in [1e1, 1e0] {
            let w = wd * scale;
            let g = energy_grad(x0 + st.displacement(w), w).unwrap() - floor;
            rel.push(g.norm() / w.norm());
        }
        prop_assert!(rel[1] < 0.2 * rel[0] || rel[1] < 1e-9, "gradient residual did not scale as |w|: {rel:?}");
        // Actuator forces: virtual work fᵀ·drho + wᵀ·dx = 0 for any dx.
        let w = wd * 3.0;
        let f = actuator_forces(&jac, w).unwrap();
        let k = jac.k_matrix().unwrap();
        for dx in [Vector3::x(), Vector3::y(), Vector3::z()] {
            let work = f.dot(&(k * dx)) + w.dot(&dx);
            prop_assert!(work.abs() < 1e-9 * (f.norm() + w.norm()));
        }
    }
}

#[path = "common/rng.rs"]
mod rng;
use rng::Rng;

/// K = B⁻¹A is the derivative of rho(x, y, theta), checked against a
/// fourth-order central difference at 4000 random reachable poses in all
/// modes and four designs, where kappa(B) >= 0.05. The step is
/// h = 2e-3·m²/(2l) with m = min|m_i|: rho_i has a square-root branch point
/// where |h_i| = l, at least m²/(2l) away, which bounds the radius of
/// convergence of its Taylor series. Error budget: truncation ~(2e-3)⁴
/// ~ 2e-11 relative, rounding ~1.5·eps·scale/h <= ~5e-10 (m >= 0.05·l);
/// the tolerance 1e-8 on the normalised Frobenius error leaves two orders of
/// margin, while a wrong sign or a missing term gives O(1).
#[test]
fn k_matches_finite_differences() {
    let mut rng = Rng(7);
    let (mut worst, mut tested) = (0.0f64, 0);
    while tested < 4000 {
        let design = &designs()[(rng.next() * 4.0) as usize];
        let mode = WorkingMode::ALL[(rng.next() * 8.0) as usize];
        let pose = pose_in(design, [rng.next(), rng.next(), rng.next()]);
        let Ok(q) = design.inverse(pose, mode) else { continue };
        let jac = Jacobians::new(&q, design.char_len());
        if jac.kappa_b() < 0.05 {
            continue;
        }
        // rho_i has a square-root branch point where |h_i| = l, a distance
        // l - |h_i| = m_i²/(l + |h_i|) >= m_i²/(2l) away: rho's Taylor series
        // converges within that radius.
        let m_min = q.diag_b.iter().fold(f64::INFINITY, |a, m| a.min(m.abs()));
        let h = 2e-3 * m_min * m_min / (2.0 * design.paper().unwrap().l);
        let at = |j: usize, t: f64| {
            let mut x = [pose.x, pose.y, pose.theta];
            x[j] += t;
            design
                .inverse(Pose::new(x[0], x[1], x[2]), mode)
                .ok()
                .map(|q| Vector3::from(q.q))
        };
        let mut fd = Matrix3::zeros();
        let mut ok = true;
        for j in 0..3 {
            match (at(j, -2.0 * h), at(j, -h), at(j, h), at(j, 2.0 * h)) {
                (Some(m2), Some(m1), Some(p1), Some(p2)) => {
                    fd.set_column(j, &((m2 - p2 + (p1 - m1) * 8.0) / (12.0 * h)));
                }
                _ => ok = false,
            }
        }
        if !ok {
            continue;
        }
        let k = jac.k_matrix().unwrap();
        // Columns of K have units 1, 1, m: compare with the third scaled.
        let t = Matrix3::from_diagonal(&Vector3::new(1.0, 1.0, 1.0 / design.scale()));
        let err = ((fd - k) * t).norm() / (k * t).norm();
        assert!(err < 1e-8, "FD mismatch {err:e} at {pose:?} {mode}: K = {k}, FD = {fd}");
        worst = worst.max(err);
        tested += 1;
    }
    println!("K vs 4th-order central differences: worst normalised error {worst:.3e} over {tested} poses");
}

/// The paper's isotropic configuration: with r = rail offset (R = 2r under
/// the circumradius reading), P = O and theta = 0 the legs lie along the
/// rails and Abar, Kbar are isotropic for L = sqrt(2)·r, in WM1 and WM5
/// (and indeed every mode: only the signs of m_i differ).
#[test]
fn isotropic_pose_at_the_centre() {
    for r in [0.5, 1.0, 3.0] {
        let design = Design::new(r, 2.0 * r, r).unwrap();
        for mode in WorkingMode::ALL {
            let q = design.inverse(Pose::new(0.0, 0.0, 0.0), mode).unwrap();
            let [ka, kb, kk] = Jacobians::new(&q, design.char_len()).kappas();
            assert!((ka - 1.0).abs() < 1e-14, "{mode}: kappa(Abar) = {ka}");
            assert!((kb - 1.0).abs() < 1e-14, "{mode}: kappa(B) = {kb}");
            assert!((kk - 1.0).abs() < 1e-14, "{mode}: kappa(Kbar) = {kk}");
        }
        // Any other L breaks the isotropy.
        let other = design.with_char_len(1.2 * design.char_len()).unwrap();
        let q = other.inverse(Pose::new(0.0, 0.0, 0.0), WorkingMode::ALL[0]).unwrap();
        assert!(Jacobians::new(&q, other.char_len()).kappa_k() < 0.99);
    }
}

/// The isotropy search finds the pose above, with gamma = 90 degrees and the
/// paper's L = sqrt(2)·r·sin(gamma) = sqrt(2)·r, and prefers it (legs along
/// the rails, serial margin 1) over other isotropic poses.
#[test]
fn isotropy_search_recovers_the_paper_pose() {
    let design = Design::new(1.0, 2.0, 1.0).unwrap();
    for mode in [WorkingMode::ALL[0], WorkingMode::ALL[4]] {
        let best = design.best_conditioned(mode).unwrap();
        assert!(best.isotropic, "{best:?}");
        assert!(best.pose.p().norm() < 1e-6 && best.pose.theta.abs() < 1e-6, "{best:?}");
        assert!((best.serial_margin - 1.0).abs() < 1e-9);
        for (g, l) in best.gamma.iter().zip(&best.paper_l) {
            assert!((g - std::f64::consts::FRAC_PI_2).abs() < 1e-6);
            assert!((l - 2f64.sqrt()).abs() < 1e-9);
        }
    }
    // Under the inradius reading (d = R = 2r) an isotropic pose still exists
    // at O, with legs perpendicular to B_iP but not along the rails.
    let inr = Design::with_big_r(1.0, 2.0, 2.0, isoloci::RReading::Inradius).unwrap();
    let best = inr.best_conditioned(WorkingMode::ALL[0]).unwrap();
    assert!(best.isotropic, "{best:?}");
    assert!(best.pose.p().norm() < 1e-6);
    assert!(best.serial_margin < 0.99);
}

/// The paired kernel used by the map loops gives the same bits as two
/// single evaluations.
#[test]
fn paired_kappas_equal_single_kappas_bitwise() {
    let mut rng = Rng(11);
    let design = &designs()[1];
    let mut n = 0;
    while n < 2000 {
        let mode = WorkingMode::ALL[(rng.next() * 8.0) as usize];
        let a = pose_in(design, [rng.next(), rng.next(), rng.next()]);
        let b = pose_in(design, [rng.next(), rng.next(), rng.next()]);
        let pair = design.kappas_pair([a, b], mode);
        assert_eq!(
            pair[0].map(|k| k.map(f64::to_bits)),
            design.kappas(a, mode).map(|k| k.map(f64::to_bits))
        );
        assert_eq!(
            pair[1].map(|k| k.map(f64::to_bits)),
            design.kappas(b, mode).map(|k| k.map(f64::to_bits))
        );
        n += 1;
    }
}
