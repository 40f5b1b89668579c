//! The physics model (`isoloci::sim`) against the analytic core.
//!
//! What is pinned: the assembled model closes every loop at t = 0; a static
//! load settles to the analytic displacement `C·w` and actuator forces
//! `f = -K⁻ᵀ·w` (units N, sign of `docs/model.md`); the probe reproduces the
//! compliance, the force transmission, the Jacobian and kappa(Kbar) at poses
//! with kappa(Kbar) >= 0.1 to the tolerances on three designs;
//! degenerate poses and settings come back flagged, never as a panic; a batch
//! is bit-identical on 1 and 2 threads; a 0.1 m segment tracks to 1e-4 m at
//! the default settings.
//!
//! Reading a failure: the accuracy tolerances are the targets, and
//! the measured values sit two or more orders below them (module docs of
//! `isoloci::sim`), so a failure means the model or the probe changed, not
//! noise. `--ignored report` prints the tables quoted in the module docs.

use isoloci::kinematics::statics::{Statics, actuator_forces};
use isoloci::parallel::Parallelism;
use isoloci::sim::{
    Actuation, Mechanism, Path, ProbeMasses, ProbeSettings, ProbeStatus, SimError, SimSettings, Topology,
    TrajectorySettings, TrajectoryStatus, drive, probe, probe_batch,
};
use isoloci::{Design, Jacobians, Pose, RReading, WorkingMode};
use nalgebra::Vector3;

fn paper() -> Design {
    // scenarios/quick.toml: r = 1, l = 2, R = 2 read as the circumradius (d = 1).
    Design::with_big_r(1.0, 2.0, 2.0, RReading::Circumradius).unwrap()
}

fn wm(n: i64) -> WorkingMode {
    WorkingMode::new(n).unwrap()
}

/// Pose with m_1 = mu·l on the paper design in WM1 (leg 1 nearly
/// perpendicular to rail 1): h_1 = y + r·cos(theta) - d = l·sqrt(1 - mu²).
fn near_serial(mu: f64) -> Pose {
    let theta: f64 = -1.2;
    Pose::new(0.0, 2.0 * (1.0 - mu * mu).sqrt() - theta.cos() + 1.0, theta)
}

fn poses_at_least_0_1() -> Vec<(&'static str, Design, Pose, WorkingMode)> {
    let inradius = Design::with_big_r(1.0, 2.0, 2.0, RReading::Inradius).unwrap();
    let prototype = Design::new(0.25, 0.6, 0.5).unwrap();
    vec![
        ("paper, isotropic home, WM1", paper(), Pose::new(0.0, 0.0, 0.0), wm(1)),
        ("paper, (0.2, 0.1, 0.3), WM1", paper(), Pose::new(0.2, 0.1, 0.3), wm(1)),
        ("paper, kappa 0.105, WM1", paper(), Pose::new(0.0, -0.75, 1.1), wm(1)),
        (
            "paper, near serial (m_1 = 0.02 l, kappa 0.097), WM1",
            paper(),
            near_serial(0.02),
            wm(1),
        ),
        (
            "paper, (0.1, -0.2, 0.4), WM2",
            paper(),
            Pose::new(0.1, -0.2, 0.4),
            wm(2),
        ),
        (
            "inradius reading, (0.3, 0.2, -0.2), WM1",
            inradius,
            Pose::new(0.3, 0.2, -0.2),
            wm(1),
        ),
        (
            "prototype design, (0.05, -0.03, 0.2), WM5",
            prototype,
            Pose::new(0.05, -0.03, 0.2),
            wm(5),
        ),
    ]
}

#[test]
fn the_assembled_model_closes_every_loop_at_t0() {
    // 1e-12 m: the build places every body from the inverse kinematics, so
    // only rounding (~1e-16 m per coordinate) is left.
    let d = paper();
    for topology in [Topology::PlatformRooted, Topology::GroundRooted, Topology::AllImpulse] {
        for (pose, mode) in [
            (Pose::new(0.0, 0.0, 0.0), wm(1)),
            (Pose::new(0.2, 0.1, 0.3), wm(1)),
            (Pose::new(-0.3, 0.2, -0.5), wm(2)),
            (Pose::new(0.1, -0.4, 0.9), wm(7)),
            (near_serial(1e-3), wm(1)),
        ] {
            let s = SimSettings {
                topology,
                ..SimSettings::default()
            };
            let m = Mechanism::new(&d, pose, mode, &s).unwrap();
            let q = d.inverse(pose, mode).unwrap();
            assert!(
                m.constraint_violation() <= 1e-12,
                "{topology:?} {pose:?}: {:e}",
                m.constraint_violation()
            );
            let p = m.pose();
            assert!((p.x - pose.x).abs() + (p.y - pose.y).abs() + (p.theta - pose.theta).abs() <= 1e-12);
            for i in 0..3 {
                assert!((m.q()[i] - q.q[i]).abs() <= 1e-12, "{topology:?}: rho_{i}");
            }
        }
    }
}

#[test]
fn a_static_load_settles_to_the_analytic_displacement_and_forces() {
    // The default (physical) model under ±w, 1 s each (the transient is
    // gone after ~0.3 s at this pose); half the difference removes the
    // second-order geometric terms, which a one-sided 1 N load shows at the
    // 3e-5 level. The forces read from rapier's motor impulses are N, along
    // +e_i on the slider, f = -K⁻ᵀ·w, and so is the motor law: measured
    // 3e-10, against the 1e-6. The displacement matches C·w to
    // 2e-9 (the compliance target is 1e-5).
    let d = paper();
    let pose = Pose::new(0.2, 0.1, 0.3);
    let q = d.inverse(pose, wm(1)).unwrap();
    let jac = Jacobians::new(&q, d.char_len());
    let s = SimSettings::default();
    let w = Vector3::new(1.0, -0.5, 0.2) * 1e-2;
    let settled = |sign: f64| {
        let mut m = Mechanism::new(&d, pose, wm(1), &s).unwrap();
        m.set_wrench([sign * w.x, sign * w.y, sign * w.z]);
        for _ in 0..1000 {
            m.step();
        }
        let p = m.pose();
        (
            Vector3::from(m.actuator_forces()),
            Vector3::from(m.motor_law_forces()),
            Vector3::new(p.x - pose.x, p.y - pose.y, m.rotation_since_build()),
        )
    };
    let (fp, lp, xp) = settled(1.0);
    let (fm, lm, xm) = settled(-1.0);
    let (f, law, dx) = ((fp - fm) / 2.0, (lp - lm) / 2.0, (xp - xm) / 2.0);
    let f_an = actuator_forces(&jac, w).unwrap();
    let rel = |a: Vector3<f64>, b: Vector3<f64>| (a - b).norm() / b.norm();
    assert!(rel(f, f_an) <= 1e-6, "{f} vs {f_an}");
    assert!(rel(law, f_an) <= 1e-6, "motor law {law} vs {f_an}");
    let c = Statics::new(&jac, s.k).unwrap().compliance;
    assert!(rel(dx, c * w) <= 1e-5, "{dx} vs {}", c * w);
}

#[test]
fn probes_meet_the_accuracy_targets_where_kappa_is_at_least_0_1() {
    // Targets of the issue. Measured (module docs): compliance <= 3e-9,
    // forces <= 2e-9, Jacobian <= 1e-9, kappa <= 2e-10 at these poses; the
    // floors are the third-order terms of the ±load central difference
    // (~12·(amplitude/kappa)²) and the equilibrium tolerance (residual 1e-7).
    let ps = ProbeSettings::default();
    for (name, d, pose, mode) in poses_at_least_0_1() {
        let kappa = d.kappas(pose, mode).unwrap()[2];
        assert!(kappa >= 0.09, "{name}: test pose has kappa(Kbar) = {kappa}");
        let r = probe(&d, pose, mode, &ps);
        assert_eq!(r.status, ProbeStatus::Converged, "{name}: {:?}", r.message);
        assert!(r.converged);
        let c = r.compliance_rel_err.unwrap();
        let f = r.forces_rel_err.unwrap();
        let j = r.jacobian_rel_err.unwrap();
        let k = r.kappa_k_abs_err.unwrap();
        assert!(c <= 1e-5, "{name}: compliance error {c:e}");
        assert!(f <= 1e-6, "{name}: force error {f:e}");
        assert!(j <= 1e-5, "{name}: jacobian error {j:e}");
        assert!(k <= 1e-5, "{name}: kappa error {k:e}");
        // Equal k: sqrt(kappa(Kbar_x)) is kappa(Kbar) (docs/model.md, "Statics").
        assert!((r.kappa_kx_sqrt.unwrap() - kappa).abs() <= 1e-12, "{name}");
        assert!(
            r.peak_constraint_violation <= 1e-9,
            "{name}: {:e}",
            r.peak_constraint_violation
        );
    }
}

#[test]
fn degenerate_poses_and_settings_are_flagged_not_panicking() {
    let d = paper();
    let ps = ProbeSettings::default();
    // Unreachable: B_1 three metres from rail 1.
    let r = probe(&d, Pose::new(3.0, 3.0, 0.0), wm(1), &ps);
    assert_eq!(r.status, ProbeStatus::Unreachable);
    assert!(
        r.message.as_deref().unwrap().contains("leg 1 cannot reach"),
        "{:?}",
        r.message
    );
    assert!(r.compliance_sim.is_none());
    // Exactly at a serial singularity (m_1 = 0): no analytic compliance.
    let r = probe(&d, near_serial(0.0), wm(1), &ps);
    assert_eq!(r.status, ProbeStatus::Singular, "{:?}", r.message);
    assert_eq!(r.kappa_k, Some(0.0));
    // Too few steps to settle: not converged, with its residual.
    let short = ProbeSettings { max_steps: 3, ..ps };
    let r = probe(&d, Pose::new(0.2, 0.1, 0.3), wm(1), &short);
    assert_eq!(r.status, ProbeStatus::NotConverged);
    assert!(!r.converged && r.residual > short.tolerance, "{}", r.residual);
    assert!(r.message.unwrap().contains("not settled within 3 steps"));
    // Light bodies on impulse joints blow up: diverged, and said so.
    let mut wild = ps;
    wild.sim.topology = Topology::AllImpulse;
    let r = probe(&d, Pose::new(0.0, -0.75, 1.1), wm(1), &wild);
    assert_eq!(r.status, ProbeStatus::Diverged, "{:?}", r.message);
    assert!(r.compliance_sim.is_none() && r.message.unwrap().contains("diverged"));
    // Refused settings.
    let mut bad = ps;
    bad.sim.dt = -1.0;
    let r = probe(&d, Pose::new(0.0, 0.0, 0.0), wm(1), &bad);
    assert_eq!(r.status, ProbeStatus::InvalidSettings);
    assert!(r.message.unwrap().contains("dt"));
    let mut kin = ps;
    kin.sim.actuation = Actuation::Kinematic;
    assert_eq!(
        probe(&d, Pose::new(0.0, 0.0, 0.0), wm(1), &kin).status,
        ProbeStatus::InvalidSettings
    );
    assert!(matches!(
        Mechanism::new(&d, Pose::new(0.0, 0.0, f64::NAN), wm(1), &SimSettings::default()),
        Err(SimError::Unreachable(_))
    ));
}

fn batch_poses() -> Vec<(Pose, WorkingMode)> {
    vec![
        (Pose::new(0.0, 0.0, 0.0), wm(1)),
        (Pose::new(3.0, 3.0, 0.0), wm(1)), // unreachable
        (Pose::new(0.2, 0.1, 0.3), wm(2)),
        (near_serial(0.0), wm(1)), // singular
        (Pose::new(-0.85, 0.45, 1.1), wm(1)),
        (Pose::new(0.1, -0.2, 0.4), wm(5)),
    ]
}

#[test]
fn a_batch_is_bit_identical_on_one_and_two_threads_and_keeps_going_past_bad_poses() {
    let d = paper();
    let ps = ProbeSettings {
        jacobian: false,
        ..ProbeSettings::default()
    };
    let poses = batch_poses();
    let strip = |rs: Vec<isoloci::sim::ProbeResult>| -> Vec<String> {
        rs.into_iter()
            .map(|mut r| {
                r.timing = Default::default();
                // Debug prints every f64 in its shortest round-trip form:
                // equal text is equal bits.
                format!("{r:?}")
            })
            .collect()
    };
    let one = probe_batch(&d, &poses, &ps, &Parallelism::threads(1).unwrap(), &|_| {});
    let statuses: Vec<ProbeStatus> = one.iter().map(|r| r.status).collect();
    use ProbeStatus::*;
    assert_eq!(
        statuses,
        [Converged, Unreachable, Converged, Singular, Converged, Converged]
    );
    let two = probe_batch(&d, &poses, &ps, &Parallelism::threads(2).unwrap(), &|_| {});
    assert_eq!(strip(one), strip(two));
}

#[test]
fn a_short_segment_tracks_to_1e_4_at_the_default_settings() {
    // 0.1 m along x from the isotropic pose at 0.1 m/s with 0.5 s ramps
    // (peak acceleration 0.31 m/s²). The error left is the inertial
    // deflection of the compliant actuators, C·M·a ≈ 5e-5 m: it is the same
    // within 7 % at 500 Hz and at 240 Hz × 4 substeps (module docs), so it is
    // physics, not integration error; 1e-4 is the target.
    let d = paper();
    let path = Path::Segment {
        from: Pose::new(0.0, 0.0, 0.0),
        to: Pose::new(0.1, 0.0, 0.0),
    };
    let ts = TrajectorySettings::default();
    let run = drive(&d, wm(1), &path, &ts).unwrap();
    assert_eq!(run.status, TrajectoryStatus::Completed);
    assert!(run.max_tracking_error <= 1e-4, "{:e}", run.max_tracking_error);
    assert!(
        run.max_constraint_violation <= 1e-8,
        "{:e}",
        run.max_constraint_violation
    );
    let last = run.rows.last().unwrap();
    assert!((last.commanded.x - 0.1).abs() < 1e-15 && (last.t - run.duration).abs() < 1e-9);
    assert_eq!(run.rows.len() as u64, run.steps);
    // Held for 1 s after the end, the platform comes to rest on target and
    // the actuators unload (measured 5e-15 m and 1e-14 N; 1e-9 m and 1e-6 N
    // allow for a slower-decaying pose without hiding a real offset).
    let held = drive(&d, wm(1), &path, &TrajectorySettings { hold: 1.0, ..ts }).unwrap();
    let last = held.rows.last().unwrap();
    assert!(last.tracking_error <= 1e-9, "{:e}", last.tracking_error);
    assert!(last.forces.iter().all(|f| f.abs() < 1e-6), "{:?}", last.forces);
}

#[test]
fn targets_sampled_at_the_substep_starts_leave_no_cruise_lag() {
    // Cruising at 0.1 m/s (no acceleration, so no inertial deflection), the
    // feed-forward sampled at the start of each step (one substep) leaves
    // 1.5e-7 m of error at 1 kHz; sampling at the end of the step would
    // leave v·dt = 1e-4 m. 1e-6 separates the two by two decades.
    let d = paper();
    let path = Path::Segment {
        from: Pose::new(-0.25, 0.0, 0.0),
        to: Pose::new(0.25, 0.0, 0.0),
    };
    let run = drive(&d, wm(1), &path, &TrajectorySettings::default()).unwrap();
    let mid = run.rows[run.rows.len() / 2];
    assert!(
        (mid.pose.x - mid.commanded.x).abs() <= 1e-6,
        "{:e}",
        mid.pose.x - mid.commanded.x
    );
}

#[test]
fn ideal_actuators_track_kinematically() {
    // Kinematic sliders: only the loop-closing impulse joints can lag
    // (measured 8e-8 m on this circle); 1e-6 m is the pure-kinematics target
    // a throwaway prototype measured (docs/model.md), with margin.
    let d = paper();
    let path = Path::Circle {
        centre: [0.0, 0.0],
        radius: 0.1,
        start: 0.0,
        sweep: std::f64::consts::PI,
        theta: 0.0,
    };
    let mut ts = TrajectorySettings::default();
    ts.sim.actuation = Actuation::Kinematic;
    let run = drive(&d, wm(1), &path, &ts).unwrap();
    assert_eq!(run.status, TrajectoryStatus::Completed);
    assert!(run.max_tracking_error <= 1e-6, "{:e}", run.max_tracking_error);
    assert!(run.rows[0].forces.iter().all(|f| f.is_nan()));
}

#[test]
fn bad_paths_are_errors_and_blow_ups_are_flagged() {
    let d = paper();
    let ts = TrajectorySettings::default();
    let far = Path::Segment {
        from: Pose::new(0.0, 0.0, 0.0),
        to: Pose::new(3.0, 3.0, 0.0),
    };
    let e = drive(&d, wm(1), &far, &ts).unwrap_err();
    assert!(matches!(e, SimError::PathUnreachable { .. }), "{e}");
    assert!(e.to_string().contains("cannot reach"), "{e}");
    let one = Path::Waypoints {
        poses: vec![Pose::new(0.0, 0.0, 0.0)],
    };
    assert!(matches!(drive(&d, wm(1), &one, &ts), Err(SimError::BadPath { .. })));
    // Light links on loop-closing impulse joints at a coarse step blow up.
    let mut wild = ts;
    wild.sim.topology = Topology::AllImpulse;
    wild.sim.dt = 0.1;
    wild.sim.masses.link_mass = 1e-5;
    wild.sim.masses.platform_mass = 1e-5;
    wild.sim.masses.slider_mass = 11.0;
    let path = Path::Segment {
        from: Pose::new(0.0, -0.75, 1.1),
        to: Pose::new(0.1, -0.75, 1.1),
    };
    let run = drive(&d, wm(1), &path, &wild).unwrap();
    assert_eq!(run.status, TrajectoryStatus::Diverged);
    assert!(run.message.unwrap().contains("diverged at t ="));
    assert!(!run.rows.is_empty() && run.rows.len() < 15);
}

/// The tables of the module docs: `cargo test --release --test sim -- --ignored --nocapture report`.
#[test]
#[ignore]
fn report() {
    let d = paper();
    let ps = ProbeSettings::default();
    let stiff_only = ProbeSettings { jacobian: false, ..ps };
    println!(
        "| pose | kappa(Kbar) | status | C err | F err | J err | kappa err | steps (max) | probe ms (stiffness only) |"
    );
    let line = |name: &str, pose: Pose, mode: WorkingMode| {
        let r = probe(&d, pose, mode, &ps);
        let s = probe(&d, pose, mode, &stiff_only);
        println!(
            "| {name} | {:.3e} | {:?} | {:.1e} | {:.1e} | {:.1e} | {:.1e} | {} ({}) | {:.1} ({:.1}) |",
            r.kappa_k.unwrap_or(f64::NAN),
            r.status,
            r.compliance_rel_err.unwrap_or(f64::NAN),
            r.forces_rel_err.unwrap_or(f64::NAN),
            r.jacobian_rel_err.unwrap_or(f64::NAN),
            r.kappa_k_abs_err.unwrap_or(f64::NAN),
            r.steps,
            r.steps_max,
            r.timing.wall_s * 1e3,
            s.timing.wall_s * 1e3,
        );
    };
    line("(a) (0.2, 0.1, 0.3) WM1", Pose::new(0.2, 0.1, 0.3), wm(1));
    line("(0, -0.75, 1.1) WM1", Pose::new(0.0, -0.75, 1.1), wm(1));
    line("(b) (-0.85, 0.45, 1.1) WM1", Pose::new(-0.85, 0.45, 1.1), wm(1));
    line("(c) near serial, m_1 = 0.02 l", near_serial(0.02), wm(1));
    line("(c) near serial, m_1 = 1e-3 l", near_serial(1e-3), wm(1));
    // Towards the parallel singularity beyond (b): the first pose along the
    // line where kappa(Kbar) drops below the target, refined by bisection.
    let at = |s: f64| Pose::new(-0.85 - 0.25 * s, 0.45 + 0.2 * s, 1.1);
    let kappa_at = |s: f64| d.kappas(at(s), wm(1)).map_or(0.0, |k| k[2]);
    for target in [1e-2, 1e-3, 3e-4, 1e-4] {
        let i = (1..=1000).find(|&i| kappa_at(i as f64 / 1000.0) < target).unwrap();
        let (mut lo, mut hi) = ((i - 1) as f64 / 1000.0, i as f64 / 1000.0);
        for _ in 0..60 {
            let mid = 0.5 * (lo + hi);
            if kappa_at(mid) < target { hi = mid } else { lo = mid }
        }
        line(&format!("near parallel, kappa {target:.0e}"), at(lo), wm(1));
    }

    println!("\n| topology | settings | pose | C err | F err | slowest settle (steps) | us/step | status |");
    println!("(physical rows: tolerance 1e-10, at most 20000 steps)");
    for topology in [Topology::PlatformRooted, Topology::GroundRooted, Topology::AllImpulse] {
        for (name, quasi, hz, sub, pgs, c) in [
            ("quasi-static, 10 Hz, 1x32", true, 10.0, 1, 32, 0.0),
            ("physical, 240 Hz, 4x4", false, 240.0, 4, 4, 200.0),
            ("physical, 240 Hz, 4x16", false, 240.0, 4, 16, 200.0),
            ("physical, 1 kHz, 1x4", false, 1000.0, 1, 4, 200.0),
        ] {
            let mut s = stiff_only;
            s.sim.topology = topology;
            s.sim.dt = 1.0 / hz;
            s.sim.substeps = sub;
            s.sim.pgs_iterations = pgs;
            s.sim.c = [c; 3];
            s.max_steps = 20_000;
            if !quasi {
                // Slow physical settles: run them to their floor.
                s.masses = ProbeMasses::Model;
                s.tolerance = 1e-10;
            }
            for (pn, pose) in [
                ("(a)", Pose::new(0.2, 0.1, 0.3)),
                ("kappa 0.105", Pose::new(0.0, -0.75, 1.1)),
            ] {
                let r = probe(&d, pose, wm(1), &s);
                println!(
                    "| {topology:?} | {name} | {pn} | {:.1e} | {:.1e} | {} | {:.1} | {:?} |",
                    r.compliance_rel_err.unwrap_or(f64::NAN),
                    r.forces_rel_err.unwrap_or(f64::NAN),
                    r.steps_max,
                    r.timing.wall_s * 1e6 / r.steps.max(1) as f64,
                    r.status
                );
            }
        }
    }

    println!("\n| path | settings | max tracking error (m) | max violation (m) | steps | ms |");
    let seg = Path::Segment {
        from: Pose::new(0.0, 0.0, 0.0),
        to: Pose::new(0.1, 0.0, 0.0),
    };
    let seg_k = Path::Segment {
        from: Pose::new(0.0, -0.75, 1.1),
        to: Pose::new(0.1, -0.75, 1.1),
    };
    for (pname, path) in [("0.1 m at home", &seg), ("0.1 m at kappa 0.105", &seg_k)] {
        for (name, hz, sub, act) in [
            ("1 kHz x1 (default)", 1000.0, 1, Actuation::Spring),
            ("500 Hz x1", 500.0, 1, Actuation::Spring),
            ("240 Hz x4", 240.0, 4, Actuation::Spring),
            ("1 kHz x1 kinematic", 1000.0, 1, Actuation::Kinematic),
        ] {
            let mut ts = TrajectorySettings::default();
            ts.sim.dt = 1.0 / hz;
            ts.sim.substeps = sub;
            ts.sim.actuation = act;
            let t0 = std::time::Instant::now();
            let r = drive(&d, wm(1), path, &ts).unwrap();
            println!(
                "| {pname} | {name} | {:.2e} | {:.1e} | {} | {:.1} |",
                r.max_tracking_error,
                r.max_constraint_violation,
                r.steps,
                t0.elapsed().as_secs_f64() * 1e3
            );
        }
    }
}
