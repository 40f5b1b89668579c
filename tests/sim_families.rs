//! The physics model of every family against the analytic core: the
//! asymmetric 3-PRR, the symmetric 3-RPR and the 3-RRR of
//! `scenarios/families.toml` (and `scenarios/validation_families.toml`).
//!
//! What is pinned: each family's model, in every topology and working mode
//! tried, closes every loop at t = 0 to 1e-12 and reads back the
//! inverse-kinematics joint coordinates; at poses with kappa(Kbar) >= 0.1
//! the default probe meets the targets (compliance 1e-5, forces
//! 1e-6, |kappa_sim - kappa| 1e-5) in every family; near the RRR's serial
//! singularity and at kappa(Kbar) ~ 0.05 it still settles. The targets are
//! the 3-PRR's; measured values sit two to four orders below them (table in
//! the module docs of `isoloci::sim`; `--ignored report_families` prints it).

use isoloci::kinematics::geometry::angle_diff;
use isoloci::sim::{Mechanism, ProbeMasses, ProbeSettings, ProbeStatus, SimSettings, Topology, probe};
use isoloci::{Design, Pose, WorkingMode};

#[path = "common/designs.rs"]
mod designs;

fn prr() -> Design {
    designs::asymmetric_prr()
}

fn rpr() -> Design {
    designs::symmetric_rpr()
}

fn rrr() -> Design {
    designs::asymmetric_rrr()
}

fn wm(n: i64) -> WorkingMode {
    WorkingMode::new(n).unwrap()
}

/// `(label, design, pose, mode)`: poses of each family with kappa(Kbar)
/// >= 0.1 (found on a 0.05 m × 0.1 rad grid; the value is asserted).
fn well_conditioned() -> Vec<(&'static str, Design, Pose, WorkingMode)> {
    vec![
        ("PRR best", prr(), Pose::new(0.1, 0.0, -0.1), wm(1)),
        ("PRR WM2", prr(), Pose::new(0.0, 0.1, 0.2), wm(2)),
        ("RPR best", rpr(), Pose::new(0.0, 0.0, 0.9), wm(1)),
        ("RPR kappa 0.1", rpr(), Pose::new(-1.05, 1.1, -0.6), wm(1)),
        ("RPR (-0.4, -0.4, 0)", rpr(), Pose::new(-0.4, -0.4, 0.0), wm(1)),
        ("RRR best", rrr(), Pose::new(-0.1, -0.05, -1.5), wm(1)),
        ("RRR kappa 0.1 WM2", rrr(), Pose::new(0.15, 0.35, 0.6), wm(2)),
        ("RRR (-0.4, -0.4, 0.2)", rrr(), Pose::new(-0.4, -0.4, 0.2), wm(1)),
    ]
}

#[test]
fn every_family_assembles_closed_at_t0_in_every_topology() {
    for (label, d, pose, mode) in well_conditioned() {
        let q = d.inverse(pose, mode).unwrap();
        for topology in [Topology::PlatformRooted, Topology::GroundRooted, Topology::AllImpulse] {
            let s = SimSettings {
                topology,
                ..SimSettings::default()
            };
            let m = Mechanism::new(&d, pose, mode, &s).unwrap();
            let v = m.constraint_violation();
            assert!(v <= 1e-12, "{label}, {topology:?}: violation {v:e} m");
            for i in 0..3 {
                let gap = angle_diff(m.q()[i], q.q[i]).abs();
                assert!(gap <= 1e-12, "{label}, {topology:?}: q_{i} off by {gap:e}");
            }
            let p = m.pose();
            assert!((p.x - pose.x).abs() + (p.y - pose.y).abs() + (p.theta - pose.theta).abs() <= 1e-12);
            // And it is an equilibrium of the model as built: unloaded, with
            // the targets at the build coordinates, ten steps move nothing
            // and open no joint (a wrong joint frame would).
            let mut m = m;
            for _ in 0..10 {
                m.step();
            }
            let p = m.pose();
            let moved = (p.x - pose.x).abs() + (p.y - pose.y).abs() + (p.theta - pose.theta).abs();
            let v = m.constraint_violation();
            assert!(
                moved <= 1e-12 && v <= 1e-12,
                "{label}, {topology:?}: moved {moved:e}, violation {v:e}"
            );
        }
    }
}

/// The force sign and scale of every family in every topology: the default
/// physical model (64 PGS iterations, so that every cut settles) under ±w
/// for 2 s; half the difference of the forces read back (motor impulses, or
/// the motor law for multibody motors), and of the motor law itself,
/// against f = -K⁻ᵀ·w (N, or N·m for the 3-RRR, generalised along +q_i).
#[test]
fn static_loads_give_the_analytic_forces_in_every_family_and_topology() {
    use isoloci::Jacobians;
    use isoloci::kinematics::statics::actuator_forces;
    use nalgebra::Vector3;
    for (label, d, pose, mode) in [
        ("PRR", prr(), Pose::new(0.1, 0.0, -0.1), wm(1)),
        ("RPR", rpr(), Pose::new(-0.4, -0.4, 0.0), wm(1)),
        ("RRR", rrr(), Pose::new(-0.4, -0.4, 0.2), wm(1)),
    ] {
        let q = d.inverse(pose, mode).unwrap();
        let f_an = actuator_forces(&Jacobians::new(&q, d.char_len()), Vector3::new(1.0, -0.5, 0.2) * 1e-2).unwrap();
        for topology in [Topology::PlatformRooted, Topology::GroundRooted, Topology::AllImpulse] {
            let s = SimSettings {
                topology,
                pgs_iterations: 64,
                ..SimSettings::default()
            };
            let settled = |sign: f64| {
                let mut m = Mechanism::new(&d, pose, mode, &s).unwrap();
                m.set_wrench([sign * 1e-2, -sign * 0.5e-2, sign * 0.2e-2]);
                for _ in 0..2000 {
                    m.step();
                }
                (Vector3::from(m.actuator_forces()), Vector3::from(m.motor_law_forces()))
            };
            let ((fp, lp), (fm, lm)) = (settled(1.0), settled(-1.0));
            let rel = |a: Vector3<f64>| (a - f_an).norm() / f_an.norm();
            let (e_read, e_law) = (rel((fp - fm) / 2.0), rel((lp - lm) / 2.0));
            println!("{label} {topology:?}: read back {e_read:.1e}, motor law {e_law:.1e}");
            assert!(
                e_read <= 1e-6,
                "{label}, {topology:?}: forces read back off by {e_read:e}"
            );
            assert!(e_law <= 1e-6, "{label}, {topology:?}: motor law off by {e_law:e}");
        }
    }
}

/// A 3-RRR trajectory whose q_3 crosses ±pi (the segment of
/// `scenarios/stress_families.toml`): the motor targets are unwrapped, so
/// the platform tracks (measured 2.6e-4 m; it went 1 m off before).
#[test]
fn a_rrr_trajectory_crossing_pi_in_a_joint_tracks() {
    use isoloci::sim::{Path, TrajectorySettings, TrajectoryStatus, drive};
    let d = rrr();
    let (from, to) = (Pose::new(-0.1, -0.05, -1.5), Pose::new(0.0, -0.05, -1.5));
    let (q0, q1) = (d.inverse(from, wm(1)).unwrap().q[2], d.inverse(to, wm(1)).unwrap().q[2]);
    assert!(q0 > 3.0 && q1 < -3.0, "q_3 from {q0} to {q1}: does not cross pi");
    let s = TrajectorySettings {
        sim: SimSettings {
            k: [1e3; 3],
            ..SimSettings::default()
        },
        ..TrajectorySettings::default()
    };
    let t = drive(&d, wm(1), &Path::Segment { from, to }, &s).unwrap();
    assert_eq!(t.status, TrajectoryStatus::Completed);
    assert!(t.max_tracking_error < 1e-3, "tracking error {} m", t.max_tracking_error);
}

#[test]
fn probes_meet_the_targets_in_every_family_at_kappa_at_least_0_1() {
    let ps = ProbeSettings::default();
    for (label, d, pose, mode) in well_conditioned() {
        let r = probe(&d, pose, mode, &ps);
        let kappa = r.kappa_k.unwrap();
        assert!(kappa >= 0.1, "{label}: kappa(Kbar) = {kappa} (not a >= 0.1 pose)");
        assert_eq!(r.status, ProbeStatus::Converged, "{label}: {:?}", r.message);
        let (c, f, k) = (
            r.compliance_rel_err.unwrap(),
            r.forces_rel_err.unwrap(),
            r.kappa_k_abs_err.unwrap(),
        );
        println!(
            "{label}: kappa {kappa:.4}, C {c:.1e}, F {f:.1e}, kappa err {k:.1e}, steps {}",
            r.steps_max
        );
        assert!(c <= 1e-5, "{label}: compliance error {c:e}");
        assert!(f <= 1e-6, "{label}: force error {f:e}");
        assert!(k <= 1e-5, "{label}: kappa error {k:e}");
        assert!(r.jacobian_rel_err.unwrap() <= 1e-5, "{label}: Jacobian error");
    }
}

/// Below the targets' range: the RRR near its serial singularity (the
/// smallest |b_i|/(l1·l2) 0.03) and poses at kappa(Kbar) ~ 0.05 still settle
/// and stay within the 0.1 targets.
#[test]
fn probes_settle_near_the_serial_singularity_and_at_kappa_0_05() {
    let ps = ProbeSettings::default();
    for (label, d, pose, mode) in [
        ("RRR near serial", rrr(), Pose::new(-0.15, 0.05, 1.8), wm(1)),
        ("RRR kappa 0.05 WM3", rrr(), Pose::new(-0.3, -0.05, 0.8), wm(3)),
        ("RPR kappa 0.05", rpr(), Pose::new(0.9, -0.05, -0.3), wm(1)),
    ] {
        let r = probe(&d, pose, mode, &ps);
        assert_eq!(r.status, ProbeStatus::Converged, "{label}: {:?}", r.message);
        let (c, f) = (r.compliance_rel_err.unwrap(), r.forces_rel_err.unwrap());
        println!("{label}: kappa {:.4}, C {c:.1e}, F {f:.1e}", r.kappa_k.unwrap());
        assert!(c <= 1e-5 && f <= 1e-6, "{label}: C {c:e}, F {f:e}");
    }
}

/// The table of the module docs: every family, topology and mass model.
#[test]
#[ignore]
fn report_families() {
    let poses = [
        ("PRR best", prr(), Pose::new(0.1, 0.0, -0.1), wm(1)),
        ("RPR best", rpr(), Pose::new(0.0, 0.0, 0.9), wm(1)),
        ("RPR kappa 0.1", rpr(), Pose::new(-1.05, 1.1, -0.6), wm(1)),
        ("RPR kappa 0.05", rpr(), Pose::new(0.9, -0.05, -0.3), wm(1)),
        ("RRR best", rrr(), Pose::new(-0.1, -0.05, -1.5), wm(1)),
        ("RRR kappa 0.1 WM2", rrr(), Pose::new(0.2, 0.35, 0.6), wm(2)),
        ("RRR kappa 0.05 WM3", rrr(), Pose::new(-0.3, -0.05, 0.8), wm(3)),
        ("RRR near serial", rrr(), Pose::new(-0.15, 0.05, 1.8), wm(1)),
    ];
    println!("| pose | kappa(Kbar) | topology | masses | C err | F err | J err | kappa err | steps | ms |");
    for (label, d, pose, mode) in poses {
        for topology in [Topology::PlatformRooted, Topology::GroundRooted, Topology::AllImpulse] {
            for physical in [false, true] {
                let mut ps = ProbeSettings {
                    sim: SimSettings {
                        topology,
                        ..ProbeSettings::default().sim
                    },
                    ..ProbeSettings::default()
                };
                if physical {
                    ps.sim = SimSettings {
                        topology,
                        dt: 1.0 / 240.0,
                        substeps: 4,
                        pgs_iterations: 16,
                        ..SimSettings::default()
                    };
                    ps.masses = ProbeMasses::Model;
                    ps.tolerance = 3e-10;
                    ps.max_steps = 20_000;
                }
                let r = probe(&d, pose, mode, &ps);
                println!(
                    "| {label} | {:.3} | {topology:?} | {} | {:.1e} | {:.1e} | {:.1e} | {:.1e} | {} | {:.1} |",
                    r.kappa_k.unwrap_or(f64::NAN),
                    if physical {
                        "physical 240 Hz 4×16"
                    } else {
                        "quasi-static"
                    },
                    r.compliance_rel_err.unwrap_or(f64::NAN),
                    r.forces_rel_err.unwrap_or(f64::NAN),
                    r.jacobian_rel_err.unwrap_or(f64::NAN),
                    r.kappa_k_abs_err.unwrap_or(f64::NAN),
                    r.steps_max,
                    r.timing.wall_s * 1e3
                );
            }
        }
    }
}

/// Poses towards each family's parallel singularity (kappa(Kbar) 1e-2, 1e-3,
/// 3e-4 along the line through a kappa ~ 0.05 pose), and towards the RRR's
/// serial one: the inputs of `scenarios/stress_families.toml`.
#[test]
#[ignore]
fn stress_poses() {
    for (label, d, from, to, mode) in [
        (
            "rpr",
            rpr(),
            Pose::new(0.0, 0.0, 0.9),
            Pose::new(0.9, -0.05, -0.3),
            wm(1),
        ),
        (
            "rrr",
            rrr(),
            Pose::new(-0.4, -0.4, 0.2),
            Pose::new(-0.3, -0.05, 0.8),
            wm(3),
        ),
    ] {
        let at = |s: f64| {
            Pose::new(
                from.x + s * (to.x - from.x),
                from.y + s * (to.y - from.y),
                from.theta + s * (to.theta - from.theta),
            )
        };
        let kappa = |s: f64| d.kappas(at(s), mode).map_or(0.0, |k| k[2]);
        for target in [1e-2, 1e-3, 3e-4] {
            let Some(i) = (1..=4000).find(|&i| kappa(i as f64 / 1000.0) < target) else {
                println!("{label}: no pose below {target}");
                continue;
            };
            let (mut lo, mut hi) = ((i - 1) as f64 / 1000.0, i as f64 / 1000.0);
            for _ in 0..60 {
                let mid = 0.5 * (lo + hi);
                if kappa(mid) < target { hi = mid } else { lo = mid }
            }
            let p = at(lo);
            println!(
                "{label} kappa {target:e}: [{:.9}, {:.9}, {:.9}] (kappa {:.3e})",
                p.x,
                p.y,
                p.theta,
                kappa(lo)
            );
        }
    }
}

/// The serial walk of the 3-RRR (leg 1 straightened, b_1 -> 0) and the
/// parallel walk of the 3-RPR (det A -> 0), probed point by point: every
/// probe settles, and the compliance and force transmission stay within
/// the well-conditioned targets (1e-5, 1e-6) down to kappa(Kbar) = 1e-3
/// (measured at most 6.1e-8 and 4.1e-8).
#[test]
fn walks_towards_the_families_singularities_stay_accurate() {
    use isoloci::analysis::approach::{Target, approach};
    let ps = ProbeSettings::default();
    for (label, d, start, mode, target) in [
        (
            "RRR serial, leg 1",
            rrr(),
            Pose::new(-0.1, -0.05, -1.5),
            wm(1),
            Target::Serial { leg: 0 },
        ),
        (
            "RPR parallel",
            rpr(),
            Pose::new(0.9, -0.05, -0.3),
            wm(1),
            Target::Parallel,
        ),
    ] {
        let walk = approach(&d, mode, start, target, None, 1e-3, 2).unwrap();
        assert!(walk.points.len() >= 4, "{label}: {} points", walk.points.len());
        for p in &walk.points {
            let r = probe(&d, p.pose, mode, &ps);
            assert_eq!(
                r.status,
                ProbeStatus::Converged,
                "{label} at kappa {}: {:?}",
                p.kappa_k,
                r.message
            );
            let (c, f) = (r.compliance_rel_err.unwrap(), r.forces_rel_err.unwrap());
            println!("{label}: kappa {:.2e}, C {c:.1e}, F {f:.1e}", p.kappa_k);
            assert!(
                c <= 1e-5 && f <= 1e-6,
                "{label} at kappa {:.2e}: C {c:e}, F {f:e}",
                p.kappa_k
            );
        }
    }
}
