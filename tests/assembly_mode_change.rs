//! A non-singular assembly-mode change of a cuspidal 3-RPR, analytically
//! (`analysis::assembly`): Gosselin's 3-RPR (the six-mode design of
//! `tests/families.rs`), the slice rho_1 = 14.98 of its joint space.
//!
//! - The cusps of its singular curve in that slice are found, and each is
//!   a cusp: the direct kinematics counts 4 and 6 solutions on a small
//!   circle around it (a wedge with the tip there).
//! - A loop in (rho_2, rho_3) around a cusp, from and back to
//!   rho = (14.98, 15.38, 12), followed by continuation from one assembly
//!   mode, ends in another (matched to the DK solutions), with det A of one
//!   sign all along.
//! - The counter-example: a loop from the same point that does not go
//!   around the cusp returns to the assembly mode it started in.

use isoloci::analysis::assembly::{cusps, track};
use isoloci::kinematics::geometry::wrap_angle;
use isoloci::{Design, Pose, WorkingMode};

#[path = "common/designs.rs"]
mod designs;

const START: [f64; 3] = [14.98, 15.38, 12.0];

/// The start's assembly mode: the DK solution of START at theta = 0.585673
/// (det A < 0).
fn start_pose(sols: &[isoloci::kinematics::dk::Assembly]) -> Pose {
    sols.iter()
        .find(|s| (s.pose.theta - 0.585673).abs() < 1e-5)
        .expect("the start's assembly mode")
        .pose
}

fn same(d: &Design, a: &Pose, b: &Pose) -> bool {
    (a.p() - b.p()).norm() + d.platform().max_radius() * wrap_angle(a.theta - b.theta).abs() < 1e-8 * d.scale()
}

/// A circle in (rho_2, rho_3) with rho_1 = START[0], through START, around
/// `centre`, counter-clockwise.
fn circle(centre: [f64; 2]) -> impl Fn(f64) -> [f64; 3] {
    let (dx, dy) = (START[1] - centre[0], START[2] - centre[1]);
    let (r, t0) = ((dx * dx + dy * dy).sqrt(), dy.atan2(dx));
    move |u: f64| {
        let t = t0 + 2.0 * std::f64::consts::PI * u;
        [START[0], centre[0] + r * t.cos(), centre[1] + r * t.sin()]
    }
}

#[test]
fn the_slice_rho1_14_98_has_cusps_and_each_is_a_wedge_tip() {
    let d = designs::six_mode_rpr();
    let found = cusps(&d, START[0], 360).unwrap();
    for c in &found {
        println!(
            "cusp at rho = ({:.5}, {:.5}, {:.5}), pose ({:.5}, {:.5}, {:.5}), residuals {:.1e} {:.1e}",
            c.q[0], c.q[1], c.q[2], c.pose.x, c.pose.y, c.pose.theta, c.residual[0], c.residual[1]
        );
    }
    // The one the loop goes around: an independent derivation (continuation
    // of the same equations in another language, before this code) put it
    // at (13.85146, 6.26010).
    let c = found
        .iter()
        .find(|c| (c.q[1] - 13.85146).abs() < 1e-3 && (c.q[2] - 6.26010).abs() < 1e-3)
        .unwrap_or_else(|| panic!("no cusp near (13.85, 6.26) among {found:?}"));
    // Around it the DK count takes both values of a cusp's wedge.
    let mut counts = std::collections::BTreeSet::new();
    for k in 0..720 {
        let t = k as f64 * std::f64::consts::PI / 360.0;
        let q = [START[0], c.q[1] + 0.2 * t.cos(), c.q[2] + 0.2 * t.sin()];
        counts.insert(d.direct(q).unwrap().len());
    }
    assert_eq!(counts.into_iter().collect::<Vec<_>>(), vec![4, 6]);
}

#[test]
fn a_loop_around_a_cusp_changes_the_assembly_mode_without_a_singularity() {
    let d = designs::six_mode_rpr();
    let wm1 = WorkingMode::ALL[0];
    let sols = d.direct(START).unwrap();
    assert_eq!(sols.len(), 6);
    // The start: the assembly at theta = 0.585673 (det A < 0).
    let start = start_pose(&sols);
    let path = circle([13.85146, 9.0]);
    let t = track(&d, wm1, start, &path, 8000).unwrap_or_else(|e| panic!("{e}"));
    let end = *t.poses.last().unwrap();
    // Back at START in joint space, in another of its six assembly modes.
    let k = sols
        .iter()
        .position(|s| same(&d, &s.pose, &end))
        .expect("the end is a DK solution");
    assert!(
        !same(&d, &start, &end),
        "the loop returned to the start's assembly mode"
    );
    assert!(t.det_keeps_its_sign(), "det A changed sign");
    println!(
        "loop around the cusp: from {start:?} to DK solution {} {:?}; det A in [{:.1}, {:.1}], min |det A| {:.1}, max residual {:.1e}",
        k + 1,
        end,
        t.det_a.iter().copied().fold(f64::INFINITY, f64::min),
        t.det_a.iter().copied().fold(f64::NEG_INFINITY, f64::max),
        t.min_abs_det(),
        t.max_residual
    );
    assert!(t.min_abs_det() > 1e-3 * t.det_a[0].abs());
}

#[test]
fn a_loop_that_does_not_go_around_the_cusp_returns_to_its_assembly_mode() {
    let d = designs::six_mode_rpr();
    let wm1 = WorkingMode::ALL[0];
    let sols = d.direct(START).unwrap();
    let start = start_pose(&sols);
    // A circle of radius 0.5 through START, centred above it, far from the
    // cusp at (13.85, 6.26). (START is within about 0.6 of folds of the
    // direct kinematics: wider circles about it meet one and the track is
    // lost there, as it must be.)
    let path = circle([START[1], START[2] + 0.5]);
    let t = track(&d, wm1, start, &path, 4000).unwrap_or_else(|e| panic!("{e}"));
    let end = *t.poses.last().unwrap();
    assert!(same(&d, &start, &end), "ended at {end:?}, started at {start:?}");
    assert!(t.det_keeps_its_sign());
}

/// The tracker never jumps between assembly modes: a circle of radius 1
/// above START meets a fold of the direct kinematics (det A -> 0, two
/// assemblies merge), and the track is lost there instead of continuing on
/// another branch.
#[test]
fn a_loop_through_a_fold_is_lost_not_jumped() {
    let d = designs::six_mode_rpr();
    let sols = d.direct(START).unwrap();
    let start = start_pose(&sols);
    let path = circle([START[1], START[2] + 1.0]);
    let lost = track(&d, WorkingMode::ALL[0], start, &path, 4000).unwrap_err();
    assert!(lost.u > 0.0 && lost.u < 1.0, "{lost}");
    // Just before it, the pose is near a parallel singularity.
    let before = track(&d, WorkingMode::ALL[0], start, &|u| path(u * (lost.u - 2e-4)), 4000).unwrap();
    assert!(
        before.min_abs_det() < 0.05 * before.det_a[0].abs(),
        "min |det A| {}",
        before.min_abs_det()
    );
}

/// The same two loops driven in the simulator (rapier2d-f64, spring
/// actuators, physical masses): only the joints are commanded, and the
/// simulated platform ends in another assembly mode after the loop around
/// the cusp, in the same one after the other loop; det A at the simulated
/// pose keeps its sign at every step; the actuator forces stay bounded.
/// Coarse (10 s per loop at 1 kHz, timed by the analytic motion);
/// `scenarios/assembly_mode_change.toml` drives the full one.
#[test]
fn the_simulated_mechanism_changes_assembly_mode_around_the_cusp_only() {
    use isoloci::sim::{JointDriveSettings, drive_joints};
    let d = designs::six_mode_rpr();
    let wm1 = WorkingMode::ALL[0];
    let sols = d.direct(START).unwrap();
    let start = start_pose(&sols);
    let s = JointDriveSettings {
        duration: 10.0,
        hold: 0.3,
        ..JointDriveSettings::default()
    };
    for (centre, changes) in [([13.85146, 9.0], true), ([START[1], START[2] + 0.5], false)] {
        let path = circle(centre);
        // Timed by the motion the analysis predicts, so that the platform's
        // swing near the cusp is not a whip.
        let tr = track(&d, wm1, start, &path, 4000).unwrap();
        let u_of = isoloci::analysis::assembly::retime(&tr, &path, d.char_len());
        let timed = |sigma: f64| path(u_of(sigma));
        let run = drive_joints(&d, wm1, start, &timed, &s).unwrap();
        let end = run.end;
        let nearest = sols
            .iter()
            .enumerate()
            .min_by(|a, b| {
                let dist = |p: &Pose| (p.p() - end.p()).norm() + wrap_angle(p.theta - end.theta).abs();
                dist(&a.1.pose).total_cmp(&dist(&b.1.pose))
            })
            .unwrap();
        let gap = (nearest.1.pose.p() - end.p()).norm() + wrap_angle(nearest.1.pose.theta - end.theta).abs();
        println!(
            "loop about {centre:?}: {:?}, ends at {end:?}, DK solution {} (gap {gap:.2e}); det A {:?}, flips {}, peak force {:.3e} N, joint error {:.2e} m, violation {:.2e} m",
            run.status,
            nearest.0 + 1,
            run.det_a,
            run.det_a_sign_flips,
            run.peak_force,
            run.max_joint_error,
            run.max_constraint_violation
        );
        assert_eq!(run.det_a_sign_flips, 0, "det A changed sign");
        assert!(gap < 1e-3 * d.scale(), "the end is no DK solution of START");
        assert_eq!(!same_loose(&nearest.1.pose, &start), changes);
        // Bounded: no external load, so the forces are the inertial and
        // damping loads of the motion (measured 297 and 352 N at 10 s, 105
        // and 143 N at 20 s; they fall as the drive slows).
        assert!(run.peak_force < 1e3, "peak force {}", run.peak_force);
    }
}

fn same_loose(a: &Pose, b: &Pose) -> bool {
    (a.p() - b.p()).norm() + wrap_angle(a.theta - b.theta).abs() < 1e-6
}
