//! Pins the direct kinematics `Design::direct` (docs/model.md, "Direct
//! kinematics") against the inverse kinematics and an independent dense
//! scan. (1) DK(IK(pose)) contains the pose, in all eight working modes and
//! four designs, within `C_POSE·1e-16·scale/kappa(Abar)` (derived at
//! `C_POSE`), with the mode and the sign of det A it was generated with;
//! (2) the same for poses near parallel singularities (kappa(Abar) = 1e-3
//! ... 1e-7, by bisection on det A along segments) and near serial ones
//! (|m_i|/l = 1e-2 ... 0); (3) every returned solution closes all three legs
//! to 1e-10·scale (legs recomputed here from docs/model.md, not with the crate's
//! geometry), reports consistent m and mode, no two are the same pose
//! (`SAME_POSE`), and their number is even (a lost or duplicated root shows
//! as an odd count); (4) never more than six solutions (histograms printed
//! with `--nocapture`), a six-solution example, the count and place of the
//! solutions agreeing with a 200 000-sample sign-change scan of two
//! eliminated univariate functions, and the architecture singularity
//! (slider triangle congruent to the platform: a continuum) reported as
//! `DkError::Degenerate`; (5) non-finite rho is an error, not a panic.
//! Reading a failure: every message names the design `(r, l, d)` and rho in
//! full precision (`{:?}` round-trips), the expected pose with its kappa_a,
//! the tolerance, and every solution returned, so one call to
//! `Design::direct` replays it. "missed" = the nearest solution is another
//! assembly mode (typically the partner across a fold, other sign of det
//! A): a root was lost (dk.rs: Aberth estimates, the unit-circle band, or
//! Newton sending both starts of a close pair to one root). "inaccurate" =
//! same mode, further than the tolerance (polishing). "odd number" or "same
//! pose" = an unmerged copy of a root or a non-converged iterate accepted
//! (dk.rs: `polish` stopping rule, `ACCEPT_RESIDUAL`, `SAME_SOLUTION`). "not
//! genuine" = a returned pose does not close the legs. The round-trip tests
//! count all failures and print them before failing.

use isoloci::kinematics::dk::{Assembly, DkError};
use isoloci::kinematics::geometry::angle_diff;
use isoloci::{Design, Jacobians, Pose, Posture, Unreachable, WorkingMode};
use std::f64::consts::PI;

/// The unit of the pose tolerance, about half a rounding error (f64 eps is
/// 2.2e-16): a round number, so that C_POSE counts in these units.
const UNIT: f64 = 1e-16;

/// Pose tolerance constant: the matching solution must lie within
/// `C_POSE·UNIT·scale/kappa(Abar)` (in `|dp| + r·|dtheta|`) of the pose.
///
/// Derivation (first order, t = (x, y, L·theta), g_i = (|l_i|² - l²)/2).
/// The IK rounds each rho_i to within about two ulps of `scale` (|rho_i| <=
/// scale, ulp <= 2.2e-16·scale): |δrho|₂ <= sqrt(3)·4.4e-16·scale ≈
/// 7.7·UNIT·scale. The solver stops Newton once every leg closes to
/// 1e-15·scale (dk.rs, `polish`): |δg|₂ <= sqrt(3)·l·1e-15·scale. Then
/// δt = Abar⁻¹·(B·δrho + δg), and with |B| = max|m_i| <= l and
/// sigma_max(Abar) >= l (each row holds l_i, of norm l), |Abar⁻¹| <=
/// 1/(kappa·l), so |δt| <= (7.7 + 17.3)·UNIT·scale/kappa. The metric
/// `|dp| + r·|dtheta|` is at most sqrt(2)·|δt| (r < L = sqrt(2)·r): 35 units.
/// C_POSE = 40; the second-order term matters only below kappa ~ 1e-8 (not
/// tested). Measured worst: see the printed "DK worst error" lines.
const C_POSE: f64 = 40.0;

/// A returned solution must close every leg to this, relative to the scale
/// (looser than the solver's own `dk::ACCEPT_RESIDUAL`, 1e-14, so this is an
/// independent check of genuineness); a genuine polished root closes to ~1e-16. It cannot tell a
/// stalled iterate next to a fold (residual ~ distance², e.g. 1.5e-13 at
/// ~1e-7 from the roots) from a root: the parity and same-pose checks do.
const LEG_TOL: f64 = 1e-10;

/// Two returned solutions are the same pose if they are closer than
/// `SAME_POSE·scale` (the solver's own merge distance, dk.rs
/// `SAME_SOLUTION`), or if they share the sign of det A and the working mode
/// and are closer than `C_POSE·UNIT·scale/kappa` (kappa the smaller of
/// their kappa(Abar)): that is how far a copy of a root may sit from the
/// root (see C_POSE), so two copies of one root can be that far apart. The
/// det A sign keeps the two genuine solutions of a fold apart: they lie on
/// either side of det A = 0, only ~0.4·kappa·scale apart (measured), which at
/// kappa = 1e-7 is no more than the worst-case copy spread.
const SAME_POSE: f64 = 1e-8;

/// The designs `(r, l, d)` exercised.
const DESIGNS: [(f64, f64, f64); 4] = [(1.0, 2.0, 1.0), (1.0, 2.0, 2.0), (1.0, 1.5, 0.5), (0.25, 0.6, 0.5)];

/// SplitMix64: a tiny seeded generator, so that every run sees the same cases.
struct Rng(u64);

impl Rng {
    fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in `[a, b)`.
    fn uniform(&mut self, a: f64, b: f64) -> f64 {
        a + (b - a) * ((self.next_u64() >> 11) as f64 / (1u64 << 53) as f64)
    }
}

fn design(rld: (f64, f64, f64)) -> Design {
    Design::new(rld.0, rld.1, rld.2).expect("valid design")
}

fn name(des: &Design) -> String {
    format!(
        "design (r, l, d) = ({:?}, {:?}, {:?})",
        des.paper().unwrap().r,
        des.paper().unwrap().l,
        des.paper().unwrap().d
    )
}

// ---------------------------------------------------------------------------
// Geometry recomputed from docs/model.md ("Frames and geometry"), independently of
// src/kinematics/geometry.rs: alpha_i = pi + (i-1)·2pi/3, e_i = (cos, sin) alpha_i,
// n_i = (sin alpha_i, -cos alpha_i), c_i = d·n_i, a_i = c_i + rho_i·e_i,
// b_i = p + r·(cos, sin)(theta + psi_i) with psi_i = alpha_i - pi/2.

/// `(e_i, n_i, c_i)` of rail i (0-based).
fn rail(des: &Design, i: usize) -> ([f64; 2], [f64; 2], [f64; 2]) {
    let alpha = PI + i as f64 * 2.0 * PI / 3.0;
    let (s, c) = alpha.sin_cos();
    let d = des.paper().unwrap().d;
    ([c, s], [s, -c], [d * s, -d * c])
}

fn slider(des: &Design, rho: [f64; 3], i: usize) -> [f64; 2] {
    let (e, _, c) = rail(des, i);
    [c[0] + rho[i] * e[0], c[1] + rho[i] * e[1]]
}

fn platform_point(des: &Design, pose: &Pose, i: usize) -> [f64; 2] {
    let psi = PI + i as f64 * 2.0 * PI / 3.0 - PI / 2.0;
    let (s, c) = (pose.theta + psi).sin_cos();
    [pose.x + des.paper().unwrap().r * c, pose.y + des.paper().unwrap().r * s]
}

/// `l_i = b_i - a_i`.
fn leg(des: &Design, rho: [f64; 3], pose: &Pose, i: usize) -> [f64; 2] {
    let a = slider(des, rho, i);
    let b = platform_point(des, pose, i);
    [b[0] - a[0], b[1] - a[1]]
}

/// Max over legs of `||b_i - a_i| - l|` (m).
fn leg_error(des: &Design, rho: [f64; 3], pose: &Pose) -> f64 {
    (0..3)
        .map(|i| {
            let v = leg(des, rho, pose, i);
            (v[0].hypot(v[1]) - des.paper().unwrap().l).abs()
        })
        .fold(0.0, f64::max)
}

/// `|dp| + r·|dtheta|` (m), theta compared modulo 2pi.
fn pose_dist(des: &Design, a: &Pose, b: &Pose) -> f64 {
    (a.x - b.x).hypot(a.y - b.y) + des.paper().unwrap().r * angle_diff(a.theta, b.theta).abs()
}

fn kappa_a(des: &Design, q: &Posture) -> f64 {
    Jacobians::new(q, des.char_len()).kappa_a()
}

fn det_a(des: &Design, q: &Posture) -> f64 {
    Jacobians::new(q, des.char_len()).det_a()
}

fn show(sols: &[Assembly]) -> String {
    sols.iter()
        .map(|s| {
            format!(
                "\n    {:?} {} residual {:e} kappa_a {:e} det_a {:e} m {:?}",
                s.pose, s.mode, s.residual, s.kappa_a, s.det_a, s.diag_b
            )
        })
        .collect()
}

/// A uniformly drawn pose (P in the box `[-scale, scale]²`, theta in
/// `[-pi, pi)`) that every leg reaches (reachability is mode-independent).
fn random_pose(des: &Design, rng: &mut Rng) -> Pose {
    let s = des.scale();
    loop {
        let pose = Pose::new(rng.uniform(-s, s), rng.uniform(-s, s), rng.uniform(-PI, PI));
        if des.inverse(pose, WorkingMode::ALL[0]).is_ok() {
            return pose;
        }
    }
}

/// Runs the DK and checks requirement 3 on everything it returns: each
/// solution closes its legs (recomputed here), reports theta in (-pi, pi],
/// `m_i = l_i·e_i` and a mode matching the signs of m, and no two solutions
/// are the same pose; never more than six.
fn direct_checked(des: &Design, rho: [f64; 3]) -> Vec<Assembly> {
    let sols = des
        .direct(rho)
        .unwrap_or_else(|e| panic!("{}, rho {rho:?}: unexpected error {e}", name(des)));
    let scale = des.scale();
    assert!(
        sols.len() <= 6,
        "{}, rho {rho:?}: {} solutions (at most 6 exist):{}",
        name(des),
        sols.len(),
        show(&sols)
    );
    // The real roots of the eliminated function F(theta) (dk.rs) are sign
    // changes of a periodic function, so there is an even number of them
    // unless two merge into a double root, which is a parallel singularity
    // (det A = 0). An odd count with every kappa(Abar) >= 1e-9 is a lost or
    // a duplicated root.
    if sols.iter().all(|s| s.kappa_a >= 1e-9) {
        assert!(
            sols.len().is_multiple_of(2),
            "{}, rho {rho:?}: odd number of solutions ({}) away from a parallel singularity (a root lost or duplicated):{}",
            name(des),
            sols.len(),
            show(&sols)
        );
    }
    for s in &sols {
        let err = leg_error(des, rho, &s.pose);
        assert!(
            err <= LEG_TOL * scale,
            "{}, rho {rho:?}: solution not genuine, leg error {err:e} > {:e}:{}",
            name(des),
            LEG_TOL * scale,
            show(&sols)
        );
        assert!(
            s.pose.theta > -PI && s.pose.theta <= PI,
            "{}, rho {rho:?}: theta outside (-pi, pi]:{}",
            name(des),
            show(&sols)
        );
        for (i, sign) in s.mode.signs().into_iter().enumerate() {
            let (e, _, _) = rail(des, i);
            let v = leg(des, rho, &s.pose, i);
            let m = v[0] * e[0] + v[1] * e[1];
            // m is recomputed from the same pose: only rounding differs.
            assert!(
                (m - s.diag_b[i]).abs() <= 1e-13 * scale,
                "{}, rho {rho:?}: reported m_{} = {:e}, recomputed {m:e}:{}",
                name(des),
                i + 1,
                s.diag_b[i],
                show(&sols)
            );
            // The mode is the sign pattern of m (a rounding-size m may go either way).
            if m.abs() > 1e-13 * scale {
                assert_eq!(
                    sign,
                    m.signum(),
                    "{}, rho {rho:?}: mode {} does not match m_{} = {m:e}:{}",
                    name(des),
                    s.mode,
                    i + 1,
                    show(&sols)
                );
            }
        }
    }
    for (j, s) in sols.iter().enumerate() {
        for t in &sols[j + 1..] {
            let dist = pose_dist(des, &s.pose, &t.pose);
            let kappa = s.kappa_a.min(t.kappa_a);
            let same_side = s.det_a.signum() == t.det_a.signum() && s.mode == t.mode;
            let spread = if same_side { C_POSE * UNIT / kappa } else { 0.0 };
            assert!(
                dist > SAME_POSE.max(spread) * scale,
                "{}, rho {rho:?}: two solutions {dist:e} apart are the same pose:{}",
                name(des),
                show(&sols)
            );
        }
    }
    sols
}

/// The worst pose error seen, in units of `UNIT·scale/kappa`.
#[derive(Debug, Default)]
struct Worst {
    ratio: f64,
    kappa: f64,
    what: String,
}

impl Worst {
    fn record(&mut self, ratio: f64, kappa: f64, what: impl FnOnce() -> String) {
        if ratio > self.ratio {
            *self = Worst {
                ratio,
                kappa,
                what: what(),
            };
        }
    }
}

fn panic_message(e: &(dyn std::any::Any + Send)) -> String {
    e.downcast_ref::<String>()
        .cloned()
        .or_else(|| e.downcast_ref::<&str>().map(|s| s.to_string()))
        .unwrap_or_else(|| "(no message)".into())
}

/// The outcome of many round trips: the worst error and every failure, so
/// that one run reports how many poses fail rather than only the first.
#[derive(Default)]
struct Tally {
    worst: Worst,
    tested: usize,
    failures: Vec<String>,
}

impl Tally {
    /// [`check_round_trip`], with a failed check recorded instead of
    /// ending the test (the panic message is kept; the default hook also
    /// prints it as it happens).
    fn round_trip(&mut self, des: &Design, pose: Pose, mode: WorkingMode) -> Option<Vec<Assembly>> {
        self.tested += 1;
        let worst = &mut self.worst;
        match std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
            check_round_trip(des, pose, mode, worst)
        })) {
            Ok(sols) => Some(sols),
            Err(e) => {
                self.failures.push(panic_message(&*e));
                None
            }
        }
    }

    /// [`direct_checked`] alone, a failure recorded like a round trip's.
    fn checked(&mut self, des: &Design, rho: [f64; 3]) {
        self.tested += 1;
        if let Err(e) = std::panic::catch_unwind(|| direct_checked(des, rho)) {
            self.failures.push(panic_message(&*e));
        }
    }

    /// Prints the worst error (in units and as a fraction of the
    /// tolerance) and the failure count; fails listing the first failures.
    fn finish(&self, label: &str) {
        let w = &self.worst;
        println!(
            "DK worst error [{label}, {} poses]: {:.3} units of 1e-16·scale/kappa_a = {:.3} of the tolerance (C_POSE = {C_POSE}), at kappa_a {:e}: {}",
            self.tested,
            w.ratio,
            w.ratio / C_POSE,
            w.kappa,
            w.what
        );
        println!(
            "DK failures [{label}]: {} of {} poses",
            self.failures.len(),
            self.tested
        );
        assert!(
            self.failures.is_empty(),
            "{} of {} poses failed [{label}]; the first ones:\n{}",
            self.failures.len(),
            self.tested,
            self.failures.iter().take(3).cloned().collect::<Vec<_>>().join("\n\n")
        );
    }
}

/// IK of `pose` in `mode`, DK of the resulting rho, and the checks of
/// requirement 1: the pose is among the solutions within the tolerance,
/// with its mode (legs with |m_i| above the tolerance) and its sign of det A.
/// Returns the DK solutions; records the error in `worst`.
fn check_round_trip(des: &Design, pose: Pose, mode: WorkingMode, worst: &mut Worst) -> Vec<Assembly> {
    let q = des.inverse(pose, mode).expect("reachable pose");
    let rho = q.q;
    let sols = direct_checked(des, rho);
    let scale = des.scale();
    let kappa = kappa_a(des, &q);
    let unit = UNIT * scale / kappa;
    let tol = C_POSE * unit;
    let pose = pose.wrapped();
    let ctx = || {
        format!(
            "{}, rho {rho:?}: pose {pose:?} in {mode} (m {:?}, kappa_a {kappa:e}, det_a {:e}, tol {tol:e}); returned:{}",
            name(des),
            q.diag_b,
            det_a(des, &q),
            show(&sols)
        )
    };
    let Some((k, err)) = sols
        .iter()
        .map(|s| pose_dist(des, &s.pose, &pose))
        .enumerate()
        .min_by(|a, b| a.1.total_cmp(&b.1))
    else {
        panic!("missed (no solution at all): {}", ctx());
    };
    // A solution further than tol is either a lost root (the nearest one is
    // another assembly mode, e.g. the partner across a fold, with the other
    // sign of det A) or an inaccurate one (same side, just too far).
    let other = sols[k].det_a.signum() != det_a(des, &q).signum() || sols[k].mode != mode || err > 1e-6 * scale;
    assert!(
        err <= tol,
        "{} {err:e} = {:.3e}·tol: {}",
        if other {
            "missed (the nearest solution is another assembly mode), at"
        } else {
            "inaccurate, at"
        },
        err / tol,
        ctx()
    );
    worst.record(err / unit, kappa, || {
        format!("{}, pose {pose:?}, {mode}, err {err:e} m", name(des))
    });
    let s = &sols[k];
    // m at the DK solution differs from the IK's by at most the pose error
    // (m_i = (b_i - a_i)·e_i is 1-Lipschitz in b_i with a_i fixed) plus the
    // rounding of rho, both inside tol: only legs with |m_i| <= tol may flip.
    let want = mode.signs();
    let got = s.mode.signs();
    for i in 0..3 {
        if q.diag_b[i].abs() > tol {
            assert_eq!(want[i], got[i], "wrong mode on leg {}: {}", i + 1, ctx());
        }
    }
    // det A moves by |grad det A|·err, far below |det A| ~ kappa·|A|³ here.
    assert_eq!(
        s.det_a.signum(),
        det_a(des, &q).signum(),
        "wrong sign of det A: {}",
        ctx()
    );
    sols
}

fn print_histogram(label: &str, hist: &[usize; 8]) {
    let total: usize = hist.iter().sum();
    println!(
        "DK histogram [{label}] over {total} rho: 0:{} 1:{} 2:{} 3:{} 4:{} 5:{} 6:{} >6:{}",
        hist[0], hist[1], hist[2], hist[3], hist[4], hist[5], hist[6], hist[7]
    );
}

// ---------------------------------------------------------------------------
// 1. DK(IK(pose)) contains the pose.

#[test]
fn dk_of_ik_contains_the_pose_in_every_mode() {
    let mut rng = Rng(0x5eed_0001);
    let mut tally = Tally::default();
    let mut hist = [0usize; 8];
    for rld in DESIGNS {
        let des = design(rld);
        for _ in 0..300 {
            let pose = random_pose(&des, &mut rng);
            for mode in WorkingMode::ALL {
                if let Some(sols) = tally.round_trip(&des, pose, mode) {
                    hist[sols.len().min(7)] += 1;
                }
            }
        }
    }
    print_histogram("rho = IK(random reachable pose), all 8 modes", &hist);
    tally.finish("random poses");
    assert_eq!(hist[7], 0);
}

// ---------------------------------------------------------------------------
// 2. Near-singular poses.

/// Pose at `t` on the segment from `p0` to `p1` (theta interpolated as is).
fn lerp(p0: &Pose, p1: &Pose, t: f64) -> Pose {
    Pose::new(
        p0.x + t * (p1.x - p0.x),
        p0.y + t * (p1.y - p0.y),
        p0.theta + t * (p1.theta - p0.theta),
    )
}

/// Bisection on `[lo, hi]` for a change of the predicate `f` (`f(lo)` false,
/// `f(hi)` true), down to adjacent floats.
fn bisect(mut lo: f64, mut hi: f64, f: impl Fn(f64) -> bool) -> (f64, f64) {
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if mid == lo || mid == hi {
            break;
        }
        if f(mid) {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    (lo, hi)
}

#[test]
fn dk_contains_poses_near_parallel_singularities() {
    let targets = [1e-3, 1e-4, 1e-5, 1e-6, 1e-7];
    let mut rng = Rng(0x5eed_0002);
    let mut tally = Tally::default();
    let mut smallest = 1.0f64;
    for rld in DESIGNS {
        let des = design(rld);
        for mode in WorkingMode::ALL {
            // Two segments per mode whose ends have opposite signs of det A
            // and that stay reachable (checked on 65 points) in between.
            let mut found = 0;
            for _ in 0..2000 {
                if found == 2 {
                    break;
                }
                let p0 = random_pose(&des, &mut rng);
                let p1 = random_pose(&des, &mut rng);
                if (0..=64).any(|k| des.inverse(lerp(&p0, &p1, k as f64 / 64.0), mode).is_err()) {
                    continue;
                }
                let det_at = |t: f64| des.inverse(lerp(&p0, &p1, t), mode).map(|q| det_a(&des, &q));
                let kappa_at = |t: f64| des.inverse(lerp(&p0, &p1, t), mode).map(|q| kappa_a(&des, &q));
                let (Ok(d0), Ok(d1)) = (det_at(0.0), det_at(1.0)) else {
                    continue;
                };
                if d0.signum() == d1.signum() {
                    continue;
                }
                // A point t* of the segment on the locus det A = 0 (to a float);
                // a pose that bisection steps onto unreachable counts as "past".
                let (t_lo, t_hi) = bisect(0.0, 1.0, |t| det_at(t).map_or(true, |d| d.signum() != d0.signum()));
                found += 1;
                for target in targets {
                    // On each side of t*, a pose with kappa(Abar) = target:
                    // kappa is continuous, ~0 at t* and larger at the end
                    // (skip an end that is itself more singular than target).
                    for (from, to) in [(t_lo, 0.0), (t_hi, 1.0)] {
                        if kappa_at(to).map_or(true, |k| k <= target) {
                            continue;
                        }
                        let (a, b) = bisect(0.0, 1.0, |s| {
                            kappa_at(from + s * (to - from)).map_or(true, |k| k > target)
                        });
                        let s = 0.5 * (a + b);
                        let pose = lerp(&p0, &p1, from + s * (to - from));
                        let Ok(q) = des.inverse(pose, mode) else { continue };
                        let k = kappa_a(&des, &q);
                        smallest = smallest.min(k);
                        tally.round_trip(&des, pose, mode);
                    }
                }
            }
            assert!(found > 0, "{}: no sign change of det A found in {mode}", name(&des));
        }
    }
    let tested = tally.tested;
    // 4 designs x 8 modes x at least one segment x 5 targets x ~2 sides.
    assert!(tested >= 4 * 8 * 5, "only {tested} near-singular poses built");
    assert!(smallest < 2e-7, "no pose reached kappa 1e-7 (smallest {smallest:e})");
    tally.finish(&format!("near parallel singularities, smallest kappa_a {smallest:e}"));
}

/// Three failures of the searches above (the third from a longer run of the
/// parallel one), pinned so that a change to dk.rs can be checked on them
/// directly. The outcome is sensitive to the last bit of rho, so rho is
/// given as found (the IK, in full precision, of a pose in WM7, WM5, WM7).
#[test]
fn pinned_near_fold_cases() {
    let cases = [
        // Lost root (kappa_a 1e-7): the Aberth pair for the two close roots
        // comes out complex, both with arguments between the roots, and all
        // Newton starts reach the partner (det A > 0); this pose is missing.
        (
            (1.0, 2.0, 2.0),
            [-0.7434774459315555, 2.6339257932846287, -1.2740607037115812],
            Some((
                Pose::new(0.4517067444363342, -0.4115183865430305, 0.8105835223727573),
                WorkingMode::ALL[6],
            )),
        ),
        // Unmerged copy (kappa_a 1e-7): an unpolished start already meets
        // Newton's 1e-15·scale stop and sits 5.35e-8 (> the 5e-8 merge
        // distance) from the polished copy of the same root: 3 solutions.
        (
            (1.0, 2.0, 2.0),
            [-2.7212727601643216, -2.1486943115988684, -1.5649638770124903],
            None,
        ),
        // Stalled iterate (kappa_a 1e-6): Newton from a far start converges
        // linearly towards the fold pair, runs out of its 60 steps with
        // residual 1.5e-13 (~(1e-7 m)²) and is accepted (1e-10): 3 solutions.
        (
            (0.25, 0.6, 0.5),
            [-0.6446515321804912, 0.48578633801975, -0.26852354848030474],
            None,
        ),
    ];
    let mut tally = Tally::default();
    for (rld, rho, pose) in cases {
        let des = design(rld);
        match pose {
            Some((pose, mode)) => {
                let q = des.inverse(pose, mode).expect("reachable");
                assert_eq!(q.q, rho, "the IK of the pinned pose moved");
                tally.round_trip(&des, pose, mode);
            }
            None => tally.checked(&des, rho),
        }
    }
    tally.finish("pinned near-fold cases");
}

#[test]
fn dk_contains_poses_near_serial_singularities() {
    // |m_i| / l, down to an exact serial singularity (|h_i| = l, m_i = 0).
    let targets = [1e-2, 1e-4, 1e-6, 1e-7, 0.0];
    let mut rng = Rng(0x5eed_0003);
    let mut tally = Tally::default();
    let mut smallest = f64::INFINITY;
    for rld in DESIGNS {
        let des = design(rld);
        let l = des.paper().unwrap().l;
        for mode in WorkingMode::ALL {
            for i in 0..3 {
                for target in targets {
                    // Move P along n_i until h_i = ±sqrt(l² - m²), keeping
                    // theta; retry with another pose if another leg drops out.
                    for _ in 0..200 {
                        let pose = random_pose(&des, &mut rng);
                        let q = des.inverse(pose, mode).expect("reachable");
                        let (_, n, _) = rail(&des, i);
                        let m = target * l;
                        let h = q.h[i].signum() * ((l - m) * (l + m)).sqrt();
                        let mut pose =
                            Pose::new(pose.x + (h - q.h[i]) * n[0], pose.y + (h - q.h[i]) * n[1], pose.theta);
                        // Rounding may put |h_i| an ulp above l: step back in.
                        let mut q2 = des.inverse(pose, mode);
                        for _ in 0..4 {
                            if !matches!(q2, Err(Unreachable::TooFar { leg, .. }) if leg == i + 1) {
                                break;
                            }
                            pose.x -= q.h[i].signum() * n[0] * f64::EPSILON * des.scale();
                            pose.y -= q.h[i].signum() * n[1] * f64::EPSILON * des.scale();
                            q2 = des.inverse(pose, mode);
                        }
                        let Ok(q2) = q2 else { continue };
                        smallest = smallest.min(q2.diag_b[i].abs() / l);
                        tally.round_trip(&des, pose, mode);
                        break;
                    }
                }
            }
        }
    }
    let tested = tally.tested;
    assert!(
        tested >= 4 * 8 * 3 * 5 * 9 / 10,
        "only {tested} near-serial poses built"
    );
    assert!(
        smallest < 1e-7,
        "no pose got |m_i| below 1e-7·l (smallest {smallest:e})"
    );
    tally.finish(&format!("near serial singularities, smallest |m_i|/l {smallest:e}"));
}

// ---------------------------------------------------------------------------
// 4. Solution counts.

#[test]
fn random_rho_never_has_more_than_six_solutions() {
    let mut rng = Rng(0x5eed_0004);
    let mut total = [0usize; 8];
    for rld in DESIGNS {
        let des = design(rld);
        let s = des.scale();
        let mut hist = [0usize; 8];
        for _ in 0..5000 {
            // rho_i = e_i·a_i (e_i ⊥ c_i) and |a_i| <= scale at every
            // reachable pose (`Design::scale`): the box holds every rho
            // that has a solution, and many that have none.
            let rho = [s, s, s].map(|v| rng.uniform(-v, v));
            let sols = direct_checked(&des, rho);
            hist[sols.len().min(7)] += 1;
        }
        print_histogram(&format!("uniform rho in [-scale, scale]³, {}", name(&des)), &hist);
        for (t, h) in total.iter_mut().zip(hist) {
            *t += h;
        }
    }
    print_histogram("uniform rho in [-scale, scale]³, all designs", &total);
    assert_eq!(total[7], 0);
}

/// Where the scans below find roots, and whether they could resolve them.
struct Scan {
    /// theta (rad) and P (m) of each root (P only for the branch scan).
    roots: Vec<(f64, Option<[f64; 2]>)>,
    /// A near-tangency the sampling cannot resolve (two roots may hide
    /// between two samples, or a root may sit where the branches join).
    ambiguous: bool,
}

const SCAN_SAMPLES: usize = 200_000;

fn scan_theta(k: usize) -> f64 {
    -PI + 2.0 * PI * k as f64 / SCAN_SAMPLES as f64
}

/// `q_i(theta) = r·u_i(theta) - a_i`, so that leg i reads `|p + q_i| = l`.
fn q_vectors(des: &Design, a: &[[f64; 2]; 3], theta: f64) -> [[f64; 2]; 3] {
    std::array::from_fn(|i| {
        let b = platform_point(des, &Pose::new(0.0, 0.0, theta), i);
        [b[0] - a[i][0], b[1] - a[i][1]]
    })
}

/// A sampled function unresolved at sample k: |f| has a local minimum there
/// with no sign change on either side, and is within reach of zero given
/// the local curvature (|f_k| <= 8·|second difference|, i.e. two roots
/// closer than ~8 sample spacings, or a double root, would look like this).
fn unresolved(fm: f64, f0: f64, fp: f64) -> bool {
    let no_change = fm.signum() == f0.signum() && f0.signum() == fp.signum();
    no_change && f0.abs() <= fm.abs() && f0.abs() <= fp.abs() && f0.abs() <= 8.0 * (fp - 2.0 * f0 + fm).abs()
}

/// Scan of the eliminated function of dk.rs, written again from its
/// definition: subtracting leg 1 from legs 2, 3 gives `M·p = v`, and
/// `F = |adj(M)·v + det(M)·q_1|² - l²·det(M)²`. Real roots of F are the
/// assembly modes (F > 0 where det M = 0 unless adj(M)·v = 0 too, which
/// random rho avoids).
fn scan_resultant(des: &Design, rho: [f64; 3]) -> Scan {
    let a: [[f64; 2]; 3] = std::array::from_fn(|i| slider(des, rho, i));
    let l = des.paper().unwrap().l;
    let f: Vec<f64> = (0..SCAN_SAMPLES)
        .map(|k| {
            let q = q_vectors(des, &a, scan_theta(k));
            let n = q.map(|v| v[0] * v[0] + v[1] * v[1]);
            let d2 = [q[1][0] - q[0][0], q[1][1] - q[0][1]];
            let d3 = [q[2][0] - q[0][0], q[2][1] - q[0][1]];
            let (v2, v3) = (-(n[1] - n[0]) / 2.0, -(n[2] - n[0]) / 2.0);
            let det = d2[0] * d3[1] - d2[1] * d3[0];
            let adj_v = [d3[1] * v2 - d2[1] * v3, -d3[0] * v2 + d2[0] * v3];
            let w = [adj_v[0] + det * q[0][0], adj_v[1] + det * q[0][1]];
            w[0] * w[0] + w[1] * w[1] - l * l * det * det
        })
        .collect();
    let n = SCAN_SAMPLES;
    let mut roots = Vec::new();
    let mut ambiguous = false;
    for k in 0..n {
        let (fm, f0, fp) = (f[(k + n - 1) % n], f[k], f[(k + 1) % n]);
        if f0 == 0.0 || unresolved(fm, f0, fp) {
            ambiguous = true;
        }
        if f0.signum() != fp.signum() {
            let t = f0 / (f0 - fp);
            roots.push((scan_theta(k) + t * 2.0 * PI / n as f64, None));
        }
    }
    Scan { roots, ambiguous }
}

/// An independent elimination: for each theta intersect the circles of legs
/// 1 and 2 (centres `-q_1`, `-q_2`, radius l), giving the two branches
/// `p± = mid ± h·perp`, and evaluate leg 3, `G± = |p± + q_3|² - l²`. Where
/// the circles stop meeting the branches join (G+ = G-), so the two branches
/// form closed loops: sign changes are counted along each branch and across
/// each junction (G+ vs G- at the last sample before it).
fn scan_branches(des: &Design, rho: [f64; 3]) -> Scan {
    let a: [[f64; 2]; 3] = std::array::from_fn(|i| slider(des, rho, i));
    let l = des.paper().unwrap().l;
    let n = SCAN_SAMPLES;
    // Per sample: None where the circles miss, else (G+, G-, p+, p-).
    type Branches = Option<([f64; 2], [[f64; 2]; 2])>;
    let g: Vec<Branches> = (0..n)
        .map(|k| {
            let q = q_vectors(des, &a, scan_theta(k));
            let (c1, c2) = ([-q[0][0], -q[0][1]], [-q[1][0], -q[1][1]]);
            let dv = [c2[0] - c1[0], c2[1] - c1[1]];
            let dist = dv[0].hypot(dv[1]);
            let h2 = l * l - dist * dist / 4.0;
            if h2 < 0.0 || dist == 0.0 {
                return None;
            }
            let h = h2.sqrt();
            let mid = [c1[0] + dv[0] / 2.0, c1[1] + dv[1] / 2.0];
            let perp = [-dv[1] / dist, dv[0] / dist];
            let p = [1.0, -1.0].map(|s| [mid[0] + s * h * perp[0], mid[1] + s * h * perp[1]]);
            let val = p.map(|p| {
                let w = [p[0] + q[2][0], p[1] + q[2][1]];
                w[0] * w[0] + w[1] * w[1] - l * l
            });
            Some((val, p))
        })
        .collect();
    let mut roots = Vec::new();
    let mut ambiguous = false;
    for k in 0..n {
        let (km, kp) = ((k + n - 1) % n, (k + 1) % n);
        let Some((v0, p0)) = g[k] else { continue };
        match g[kp] {
            Some((v1, p1)) => {
                for b in 0..2 {
                    if v0[b] == 0.0 {
                        ambiguous = true;
                    }
                    if v0[b].signum() != v1[b].signum() {
                        let t = v0[b] / (v0[b] - v1[b]);
                        let p = [
                            p0[b][0] + t * (p1[b][0] - p0[b][0]),
                            p0[b][1] + t * (p1[b][1] - p0[b][1]),
                        ];
                        roots.push((scan_theta(k) + t * 2.0 * PI / n as f64, Some(p)));
                    }
                    if let Some((vm, _)) = g[km]
                        && unresolved(vm[b], v0[b], v1[b])
                    {
                        ambiguous = true;
                    }
                }
            }
            None => junction(v0, p0, scan_theta(k), &mut roots, &mut ambiguous),
        }
        if g[km].is_none() {
            junction(v0, p0, scan_theta(k), &mut roots, &mut ambiguous);
        }
    }
    Scan { roots, ambiguous }
}

/// The loop passes from branch + to branch - through the junction next to
/// this sample: a sign change there is one root (at about this theta, with
/// P between the branches). Two roots in the sliver, or one very near the
/// junction, cannot be told apart from none: flag when zero is within the
/// branches' spread.
fn junction(v: [f64; 2], p: [[f64; 2]; 2], theta: f64, roots: &mut Vec<(f64, Option<[f64; 2]>)>, amb: &mut bool) {
    let mid = [(p[0][0] + p[1][0]) / 2.0, (p[0][1] + p[1][1]) / 2.0];
    if v[0].signum() != v[1].signum() {
        roots.push((theta, Some(mid)));
    } else if v[0].abs().min(v[1].abs()) <= (v[0] - v[1]).abs() {
        *amb = true;
    }
}

/// Compares the solver's solutions for `rho` with a scan: same number, and
/// each solution paired with its own root (theta within 3 sample spacings;
/// P, when the scan has it, within the linear interpolation's error).
/// Returns false (and checks nothing) when the scan is ambiguous.
fn agrees_with_scan(des: &Design, rho: [f64; 3], sols: &[Assembly], scan: &Scan, label: &str) -> bool {
    if scan.ambiguous {
        return false;
    }
    let ctx = || {
        format!(
            "{}, rho {rho:?}: {label} scan finds {} roots at {:?}; solver returned:{}",
            name(des),
            scan.roots.len(),
            scan.roots,
            show(sols)
        )
    };
    assert_eq!(scan.roots.len(), sols.len(), "{}", ctx());
    let spacing = 2.0 * PI / SCAN_SAMPLES as f64;
    let mut used = vec![false; scan.roots.len()];
    for s in sols {
        let cost = |r: &(f64, Option<[f64; 2]>)| {
            let dp = r.1.map_or(0.0, |p| (p[0] - s.pose.x).hypot(p[1] - s.pose.y));
            angle_diff(r.0, s.pose.theta).abs() + dp / des.scale()
        };
        let best = (0..scan.roots.len())
            .filter(|&j| !used[j])
            .min_by(|&i, &j| cost(&scan.roots[i]).total_cmp(&cost(&scan.roots[j])))
            .expect("as many roots as solutions");
        used[best] = true;
        let r = &scan.roots[best];
        assert!(angle_diff(r.0, s.pose.theta).abs() <= 3.0 * spacing, "theta: {}", ctx());
        if let Some(p) = r.1 {
            // Linear interpolation of P over a spacing, or the mid-point of
            // the branches at a junction (~sqrt(spacing) away): 1e-2·scale.
            let dp = (p[0] - s.pose.x).hypot(p[1] - s.pose.y);
            assert!(dp <= 1e-2 * des.scale(), "P: {}", ctx());
        }
    }
    true
}

/// The six-solution example: design (1, 2, 1), rho = (0.319, 1.978, 0.01),
/// found by a search over rho rounded to 1e-3 for the largest smallest
/// kappa(Abar) among its six solutions (about 0.38), so that it stays a
/// clean six-root case.
#[test]
fn six_real_assembly_modes() {
    let des = design((1.0, 2.0, 1.0));
    let rho = [0.319, 1.978, 0.01];
    let sols = direct_checked(&des, rho);
    println!("DK six-solution example, {}, rho {rho:?}:{}", name(&des), show(&sols));
    assert_eq!(sols.len(), 6, "{}, rho {rho:?}:{}", name(&des), show(&sols));
    for s in &sols {
        // Well away from singularities: kappa >= 0.3, every |m_i| >= 0.1·l.
        assert!(s.kappa_a > 0.3, "{}", show(&sols));
        assert!(
            s.diag_b.iter().all(|m| m.abs() > 0.1 * des.paper().unwrap().l),
            "{}",
            show(&sols)
        );
        // The IK of each solution in its own mode gives back rho.
        let q = des.inverse(s.pose, s.mode).expect("reachable");
        for i in 0..3 {
            assert!((q.q[i] - rho[i]).abs() <= 1e-13 * des.scale(), "{:?} vs {rho:?}", q.q);
        }
    }
    for (scan, label) in [
        (scan_resultant(&des, rho), "resultant"),
        (scan_branches(&des, rho), "branch"),
    ] {
        assert!(
            agrees_with_scan(&des, rho, &sols, &scan, label),
            "{label} scan ambiguous"
        );
    }
}

/// Requirement 4's cross-check: the number of solutions agrees with dense
/// scans of two eliminated functions for a few dozen rho (half uniform in
/// the box, half from the IK of random poses, so that 2, 4 and 6 occur).
/// Cases where a scan is ambiguous (near-tangency) are skipped and counted.
#[test]
fn solution_count_matches_a_dense_scan() {
    let mut rng = Rng(0x5eed_0005);
    let mut checked = 0usize;
    let mut skipped = 0usize;
    let mut seen = [0usize; 8];
    for rld in DESIGNS {
        let des = design(rld);
        let s = des.scale();
        for k in 0..10 {
            let rho = if k % 2 == 0 {
                [s, s, s].map(|v| rng.uniform(-v, v))
            } else {
                let pose = random_pose(&des, &mut rng);
                des.inverse(pose, WorkingMode::ALL[k % 8]).expect("reachable").q
            };
            let sols = direct_checked(&des, rho);
            let ok_f = agrees_with_scan(&des, rho, &sols, &scan_resultant(&des, rho), "resultant");
            let ok_g = agrees_with_scan(&des, rho, &sols, &scan_branches(&des, rho), "branch");
            if ok_f && ok_g {
                checked += 1;
                seen[sols.len().min(7)] += 1;
            } else {
                skipped += 1;
            }
        }
    }
    print_histogram(
        &format!("scan cross-check: {checked} agreed, {skipped} skipped as ambiguous"),
        &seen,
    );
    assert!(checked >= 30, "only {checked} of 40 scans were unambiguous");
}

/// The architecture singularity. When the slider triangle is congruent to
/// the platform triangle, `a_i = t + r·R(phi)·n_i`, every pose with
/// theta = phi and `|p - t| = l` closes all three legs: a continuum, which
/// `DkError::Degenerate` exists to report. With every `a_i` on its rail,
/// `n_i·a_i = d` forces t = 0 and `r·cos(phi) = d`, so it happens for r >= d
/// at `rho = ±sqrt(r² - d²)·(1, 1, 1)`: rho = 0 for the paper's design
/// (1, 2, 1). Near it (rho moved by 1e-3 or 1e-6, kappa ~ 3e-4 or 3e-7 at
/// every solution) the solutions are isolated again and the usual rules hold
/// (at most six, an even number, genuine, distinct: `direct_checked`).
#[test]
fn architecture_singular_rho_is_degenerate() {
    for rld in [(1.0, 2.0, 1.0), (1.0, 1.5, 0.5)] {
        let des = design(rld);
        let s = ((des.paper().unwrap().r - des.paper().unwrap().d) * (des.paper().unwrap().r + des.paper().unwrap().d))
            .sqrt();
        for sign in [1.0, -1.0] {
            let rho = [sign * s; 3];
            // The continuum itself: theta = phi, P anywhere on |p| = l.
            let phi = sign * s.atan2(des.paper().unwrap().d);
            for k in 0..8 {
                let ang = k as f64 * PI / 4.0;
                let pose = Pose::new(
                    des.paper().unwrap().l * ang.cos(),
                    des.paper().unwrap().l * ang.sin(),
                    phi,
                );
                let err = leg_error(&des, rho, &pose);
                // Only rounding of the trigonometry: a few ulps of the scale.
                assert!(
                    err <= 1e-14 * des.scale(),
                    "{}, rho {rho:?}: {pose:?} off by {err:e}",
                    name(&des)
                );
            }
            for eps in [1e-3, 1e-6] {
                let near = [rho[0] + eps, rho[1] - 0.3 * eps, rho[2]];
                direct_checked(&des, near);
            }
            let r = des.direct(rho);
            assert!(
                matches!(r, Err(DkError::Degenerate)),
                "{}, rho {rho:?} (slider triangle congruent to the platform): expected Err(Degenerate), got {}",
                name(&des),
                match &r {
                    Ok(sols) => format!("{} solutions:{}", sols.len(), show(sols)),
                    Err(e) => format!("{e:?}"),
                }
            );
        }
    }
}

// ---------------------------------------------------------------------------
// 5. Bad input.

#[test]
fn non_finite_rho_is_an_error_not_a_panic() {
    for rld in DESIGNS {
        let des = design(rld);
        for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            for i in 0..3 {
                let mut rho = [0.1, -0.2, 0.3];
                rho[i] = bad;
                let r = des.direct(rho);
                assert!(
                    matches!(r, Err(DkError::Input(Unreachable::NotFinite))),
                    "{}, rho {rho:?}: {r:?}",
                    name(&des)
                );
            }
        }
        // Huge but finite rho: no leg reaches, and F overflows; an empty
        // list or an error, never a panic or a bogus pose.
        for big in [1e150, 1e300, f64::MAX] {
            if let Ok(sols) = des.direct([big, -big, big]) {
                assert!(sols.is_empty(), "{}, rho {big:e}: {sols:?}", name(&des));
            }
        }
    }
}

/// Legs 1 and 2 stretched along the platform side B_1B_2 (a parallel
/// singularity on the boundary of the triangle inequality |A_1 - A_2| <=
/// 2l + r·sqrt(3)): the pose must not be lost to the rounding of that
/// bound (an early-return test without a margin dropped 102 of 272 such
/// joint vectors, found by review).
#[test]
fn stretched_leg_pairs_are_not_lost() {
    let des = Design::new(1.0, 2.0, 1.0).unwrap();
    let (r, l, d) = (1.0, 2.0, 1.0);
    let rails = des.rails().unwrap();
    let (mut tested, mut worst) = (0, 0.0f64);
    for k in 0..601 {
        let th = -3.0 + 6.0 * k as f64 / 600.0;
        let (s, c) = f64::sin_cos(th);
        let rot = |v: isoloci::kinematics::geometry::V2| {
            isoloci::kinematics::geometry::V2::new(c * v.x - s * v.y, s * v.x + c * v.y)
        };
        let u = [rot(rails[0].n), rot(rails[1].n), rot(rails[2].n)];
        let w = (u[0] - u[1]).normalize();
        // A_1 = B_1 + l·w on rail 1 and A_2 = B_2 - l·w on rail 2: two
        // linear equations n_i·A_i = d for P.
        let (n1, n2) = (rails[0].n, rails[1].n);
        let b1 = d - r * n1.dot(&u[0]) - l * n1.dot(&w);
        let b2 = d - r * n2.dot(&u[1]) + l * n2.dot(&w);
        let det = n1.x * n2.y - n1.y * n2.x;
        let p = isoloci::kinematics::geometry::V2::new((b1 * n2.y - n1.y * b2) / det, (n1.x * b2 - b1 * n2.x) / det);
        let pose = Pose::new(p.x, p.y, th);
        for mode in WorkingMode::ALL {
            let Ok(q) = des.inverse(pose, mode) else { continue };
            // Only the branch with the legs stretched.
            let a1 = q.a[0] - (q.b[0] + w * l);
            if a1.norm() > 1e-9 {
                continue;
            }
            let sols = des.direct(q.q).unwrap();
            let err = sols
                .iter()
                .map(|a| pose_dist(&des, &a.pose, &pose.wrapped()))
                .fold(f64::INFINITY, f64::min);
            assert!(
                err <= 1e-6 * des.scale(),
                "theta {th}, {mode}: nearest solution {err:e} away: {}",
                show(&sols)
            );
            worst = worst.max(err);
            tested += 1;
        }
    }
    assert!(tested > 100, "{tested} stretched poses");
    println!("stretched leg pairs: {tested} joint vectors, worst pose error {worst:e} m");
}
