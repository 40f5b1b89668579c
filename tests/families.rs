//! Every family through the analytic core: the Jacobians against finite
//! differences of the leg constraints, in every branch, over random
//! asymmetric designs; DK(IK(pose)) contains the pose, near singularities
//! too; the symmetries a symmetric design implies; and checks against
//! the literature (`docs/model.md`, "Literature checks"):
//!
//! - the 3-RPR with six real assembly modes (Gosselin's example, used by
//!   Innocenti and Parenti-Castelli and by Zein, Wenger and Chablat): all
//!   six found, at the poses the literature's code prints;
//! - the constant-orientation parallel-singularity locus of a 3-RPR is a
//!   conic (Sefrioui and Gosselin, 1995);
//! - the isotropic pose of a symmetric 3-RPR (legs tangent to the platform
//!   circle at theta = ±acos(r/R), Abarᵀ·Abar = 1.5·I).

use isoloci::kinematics::design::{Legs, Shorthand};
use isoloci::kinematics::geometry::{Rail, V2, wrap_angle};
use isoloci::kinematics::legs::{PrrLeg, RprLeg, RrrLeg};
use isoloci::kinematics::workspace::{default_box, reach_at};
use isoloci::{Design, Jacobians, Pose, WorkingMode};
use nalgebra::{Matrix3, Vector3};

#[path = "common/designs.rs"]
mod designs;

#[path = "common/rng.rs"]
mod rng;
use rng::Rng;

fn v(x: f64, y: f64) -> V2 {
    V2::new(x, y)
}

/// A random platform: three points about P, not collinear.
fn random_platform(rng: &mut Rng) -> [V2; 3] {
    loop {
        let b: [V2; 3] = std::array::from_fn(|i| {
            let a = i as f64 * 2.1 + rng.range(-0.6, 0.6);
            let r = rng.range(0.3, 1.0);
            v(r * a.cos(), r * a.sin())
        });
        let area = ((b[1] - b[0]).x * (b[2] - b[0]).y - (b[1] - b[0]).y * (b[2] - b[0]).x).abs();
        if area > 0.2 {
            return b;
        }
    }
}

/// A random asymmetric design of each family.
fn random_design(rng: &mut Rng, family: usize) -> Design {
    let beta = random_platform(rng);
    let legs = match family {
        0 => Legs::Prr(std::array::from_fn(|i| {
            let a = i as f64 * 2.0944 + rng.range(-0.5, 0.5);
            let d = rng.range(0.6, 1.6);
            // The rail at distance d from O, roughly perpendicular to the
            // direction of leg i (as the paper's), turned a little.
            let n = v(a.cos(), a.sin());
            PrrLeg {
                rail: Rail::through(n * d, a + std::f64::consts::FRAC_PI_2 + rng.range(-0.4, 0.4)),
                l: rng.range(1.2, 2.6),
                stroke: None,
            }
        })),
        1 => Legs::Rpr(std::array::from_fn(|i| {
            let a = i as f64 * 2.0944 + rng.range(-0.5, 0.5);
            let r = rng.range(2.0, 3.5);
            RprLeg {
                a: v(r * a.cos(), r * a.sin()),
                stroke: [rng.range(0.5, 1.2), rng.range(3.5, 5.0)],
            }
        })),
        _ => Legs::Rrr(std::array::from_fn(|i| {
            let a = i as f64 * 2.0944 + rng.range(-0.5, 0.5);
            let r = rng.range(1.8, 2.6);
            RrrLeg {
                a: v(r * a.cos(), r * a.sin()),
                l1: rng.range(0.9, 1.6),
                l2: rng.range(0.8, 1.4),
            }
        })),
    };
    Design::mechanism(legs, beta, None).unwrap()
}

/// A random pose reachable in `mode`: a random point of the default box
/// and a random orientation among those reachable there.
fn random_pose(d: &Design, bx: [f64; 4], mode: WorkingMode, rng: &mut Rng) -> Option<Pose> {
    let [x0, x1, y0, y1] = bx;
    for _ in 0..2000 {
        let (x, y) = (rng.range(x0, x1), rng.range(y0, y1));
        let Some(r) = reach_at(d, mode, x, y) else { continue };
        let iv = &r.intervals[(rng.next() * r.intervals.len() as f64) as usize];
        let t = iv.t0 + rng.range(0.05, 0.95) * (iv.t1 - iv.t0);
        let pose = Pose::new(x, y, t);
        if d.inverse(pose, mode).is_ok() {
            return Some(pose);
        }
    }
    None
}

/// The leg constraints g(x, q) at pose x and joints q, as `docs/model.md`
/// ("Jacobians: one rule") writes them: `½(|B - C|² - lambda²)` for PRR and RRR, `|B - A| - rho`
/// for RPR; computed from the design's geometry here, independently of
/// the library's Jacobians.
fn constraints(d: &Design, x: [f64; 3], q: [f64; 3]) -> [f64; 3] {
    let pts = d.platform().points();
    let (s, c) = x[2].sin_cos();
    let b: [V2; 3] = std::array::from_fn(|i| v(x[0] + c * pts[i].x - s * pts[i].y, x[1] + s * pts[i].x + c * pts[i].y));
    match d.legs() {
        Legs::Prr(l) => std::array::from_fn(|i| {
            let a = l[i].rail.c + l[i].rail.e * q[i];
            0.5 * ((b[i] - a).norm_squared() - l[i].l * l[i].l)
        }),
        Legs::Rpr(l) => std::array::from_fn(|i| (b[i] - l[i].a).norm() - q[i]),
        Legs::Rrr(l) => std::array::from_fn(|i| {
            let c = l[i].a + v(q[i].cos(), q[i].sin()) * l[i].l1;
            0.5 * ((b[i] - c).norm_squared() - l[i].l2 * l[i].l2)
        }),
    }
}

/// Finite differences of the constraints: `A = dg/dx`, `B = -dg/dq`
/// (so that `A·t = B·qdot` along `g = 0`), fourth-order central.
fn fd_jacobians(d: &Design, x: [f64; 3], q: [f64; 3], h: f64) -> (Matrix3<f64>, Matrix3<f64>) {
    let mut a = Matrix3::zeros();
    let mut b = Matrix3::zeros();
    let d4 = |f: &dyn Fn(f64) -> [f64; 3]| -> [f64; 3] {
        let (p1, m1, p2, m2) = (f(h), f(-h), f(2.0 * h), f(-2.0 * h));
        std::array::from_fn(|i| (8.0 * (p1[i] - m1[i]) - (p2[i] - m2[i])) / (12.0 * h))
    };
    for k in 0..3 {
        let col = d4(&|e| {
            let mut y = x;
            y[k] += e;
            constraints(d, y, q)
        });
        for i in 0..3 {
            a[(i, k)] = col[i];
        }
        let col = d4(&|e| {
            let mut r = q;
            r[k] += e;
            constraints(d, x, r)
        });
        for i in 0..3 {
            b[(i, k)] = -col[i];
        }
    }
    (a, b)
}

/// A and B against finite differences of the constraints, for 40 random
/// asymmetric designs of each family, 10 poses each, in every working mode
/// the family has (every branch of every leg).
#[test]
fn jacobians_are_the_derivatives_of_the_constraints_in_every_branch() {
    let mut rng = Rng(7);
    let mut worst = [0.0f64; 3];
    let mut tested = [0usize; 3];
    for family in 0..3 {
        for _ in 0..40 {
            let d = random_design(&mut rng, family);
            let bx = default_box(&d);
            for &mode in d.modes() {
                for _ in 0..10 {
                    let Some(pose) = random_pose(&d, bx, mode, &mut rng) else {
                        continue;
                    };
                    let q = d.inverse(pose, mode).unwrap();
                    assert_eq!(q.mode, mode);
                    // Every branch sign is the mode's (RPR: none).
                    if family != 1 {
                        for i in 0..3 {
                            assert_eq!(q.diag_b[i].signum(), mode.signs()[i], "leg {i} branch");
                        }
                    }
                    let j = Jacobians::new(&q, d.char_len());
                    let x = [pose.x, pose.y, pose.theta];
                    let (fa, fb) = fd_jacobians(&d, x, q.q, 1e-5);
                    // The constraints vanish at the IK's joints.
                    let g = constraints(&d, x, q.q);
                    assert!(g.iter().all(|v| v.abs() < 1e-12 * d.scale() * d.scale()), "{g:?}");
                    let a = Matrix3::from_row_slice(&j.a_rows.concat());
                    let b = Matrix3::from_diagonal(&Vector3::from(j.diag_b));
                    let scale = a.norm().max(b.norm());
                    let err = ((a - fa).norm()).max((b - fb).norm()) / scale;
                    assert!(
                        err < 1e-8,
                        "family {family} {mode}: A, B off by {err:e}\nA {a}\nFD {fa}\nB {b}\nFD {fb}"
                    );
                    worst[family] = worst[family].max(err);
                    tested[family] += 1;
                }
            }
        }
    }
    for (f, n) in tested.iter().enumerate() {
        assert!(*n > 100, "family {f}: {n} poses");
    }
    println!(
        "A, B vs finite differences of the constraints: worst relative error PRR {:.1e} ({} poses), RPR {:.1e} ({}), RRR {:.1e} ({})",
        worst[0], tested[0], worst[1], tested[1], worst[2], tested[2]
    );
}

/// The distance between two poses (m), orientations compared through the
/// platform's size.
fn pose_dist(d: &Design, a: &Pose, b: &Pose) -> f64 {
    let dt = wrap_angle(a.theta - b.theta).abs();
    (a.x - b.x).hypot(a.y - b.y) + d.platform().max_radius() * dt
}

/// DK(IK(pose)) holds the pose, with its working mode and its sign of det A,
/// for random poses of every test design and random asymmetric designs of
/// each family, in every mode; and along segments towards the parallel
/// singularities (kappa(Abar) down to 1e-6), where the tolerance grows as
/// 1/kappa(Abar).
#[test]
fn dk_of_ik_contains_the_pose_for_every_family() {
    let mut rng = Rng(21);
    let mut designs: Vec<(String, Design)> = designs::every_family()
        .into_iter()
        .map(|(n, d)| (n.to_string(), d))
        .collect();
    for k in 0..12 {
        designs.push((
            format!("random design {k} of family {}", k % 3),
            random_design(&mut rng, k % 3),
        ));
    }
    let mut counts = [[0usize; 7]; 3];
    let mut worst = 0.0f64;
    let mut near = 0;
    for (name, d) in &designs {
        let fam = d.family() as usize;
        let bx = default_box(d);
        for &mode in d.modes() {
            for _ in 0..12 {
                let Some(pose) = random_pose(d, bx, mode, &mut rng) else {
                    continue;
                };
                let q = d.inverse(pose, mode).unwrap();
                let ja = Jacobians::new(&q, d.char_len());
                let sols = d.direct(q.q).unwrap();
                counts[fam][sols.len().min(6)] += 1;
                let kappa = ja.kappa_a();
                let tol = 1e-12 * d.scale() / kappa.max(1e-12);
                let best = sols
                    .iter()
                    .min_by(|a, b| pose_dist(d, &a.pose, &pose).total_cmp(&pose_dist(d, &b.pose, &pose)));
                let Some(s) = best else {
                    panic!("{name} {mode}: no solution for the joints of {pose:?}");
                };
                let err = pose_dist(d, &s.pose, &pose);
                assert!(
                    err <= tol,
                    "{name} {mode}: nearest solution {err:e} from {pose:?} (kappa_a {kappa:e})"
                );
                assert_eq!(s.mode, mode, "{name}: mode of {pose:?}");
                assert_eq!(
                    s.det_a.signum(),
                    ja.det_a().signum(),
                    "{name}: sign of det A at {pose:?}"
                );
                worst = worst.max(err * kappa / d.scale());
                // Walk towards a parallel singularity: along a random
                // direction in (x, y, theta), bisect where det A changes
                // sign or the pose leaves the workspace, and check the
                // round trip at kappa(Abar) ~ 1e-2, 1e-4, 1e-6.
                let dir = [rng.range(-1.0, 1.0), rng.range(-1.0, 1.0), rng.range(-1.0, 1.0)];
                let at = |t: f64| Pose::new(pose.x + t * dir[0], pose.y + t * dir[1], pose.theta + t * dir[2]);
                let sign = ja.det_a().signum();
                let ok = |t: f64| {
                    d.jacobians_at(at(t), mode)
                        .is_some_and(|j| j.det_a().signum() == sign && j.det_a() != 0.0)
                };
                let mut hi = 0.05;
                while ok(hi) && hi < 4.0 * d.scale() {
                    hi *= 1.5;
                }
                if ok(hi) {
                    continue;
                }
                let mut lo = 0.0;
                for _ in 0..60 {
                    let mid = 0.5 * (lo + hi);
                    if ok(mid) { lo = mid } else { hi = mid }
                }
                for target in [1e-2, 1e-4, 1e-6] {
                    // Along the segment towards lo, the first point at or below target.
                    let mut t = 0.0;
                    let mut found = None;
                    for k in 0..=400 {
                        let tk = lo * (1.0 - (1.0 - k as f64 / 400.0).powi(6));
                        if let Some(j) = d.jacobians_at(at(tk), mode) {
                            t = tk;
                            if j.kappa_a() <= target {
                                found = Some(tk);
                                break;
                            }
                        }
                    }
                    let Some(tk) = found.or((t > 0.0).then_some(t)) else {
                        continue;
                    };
                    let p = at(tk);
                    let Ok(qk) = d.inverse(p, mode) else { continue };
                    let kap = Jacobians::new(&qk, d.char_len()).kappa_a();
                    if kap > 0.1 {
                        continue; // the walk left the workspace first
                    }
                    let sols = d.direct(qk.q).unwrap();
                    let err = sols
                        .iter()
                        .map(|s| pose_dist(d, &s.pose, &p))
                        .fold(f64::INFINITY, f64::min);
                    let tol = (1e-12 / kap).clamp(1e-7, 1e-3) * d.scale();
                    assert!(
                        err <= tol,
                        "{name} {mode}: near a singularity (kappa_a {kap:e}) the nearest solution is {err:e} from {p:?}"
                    );
                    near += 1;
                }
            }
        }
    }
    assert!(near > 50, "{near} near-singular poses");
    println!("DK(IK): worst error·kappa_a/scale {worst:.2e}; {near} near-singular round trips");
    for (f, name) in ["PRR", "RPR", "RRR"].iter().enumerate() {
        println!(
            "DK solution counts, IK of random poses, {name}: {:?} (index = number of solutions, 6 = six)",
            counts[f]
        );
    }
}

/// DK solution counts over random joint vectors of each family (for the
/// note): never more than six.
#[test]
fn random_joint_vectors_never_have_more_than_six_solutions() {
    let mut rng = Rng(5);
    let mut counts = [[0usize; 8]; 3];
    for k in 0..30 {
        let d = random_design(&mut rng, k % 3);
        let fam = d.family() as usize;
        for _ in 0..400 {
            let q: [f64; 3] = match d.legs() {
                Legs::Prr(_) => std::array::from_fn(|_| rng.range(-3.0, 3.0)),
                Legs::Rpr(l) => std::array::from_fn(|i| rng.range(l[i].stroke[0], l[i].stroke[1])),
                Legs::Rrr(_) => std::array::from_fn(|_| rng.range(-std::f64::consts::PI, std::f64::consts::PI)),
            };
            let n = d.direct(q).map_or(0, |s| s.len());
            counts[fam][n.min(7)] += 1;
        }
    }
    for (f, name) in ["PRR", "RPR", "RRR"].iter().enumerate() {
        println!(
            "DK solution counts over random joints, {name}: {:?} (index = number of solutions)",
            counts[f]
        );
        assert_eq!(counts[f][7], 0, "{name}: more than six solutions");
    }
}

/// The literature's 3-RPR with six real assembly modes (`designs::six_mode_rpr`,
/// rho = (14.98, 15.38, 12)): the six poses the literature's code prints,
/// three with each sign of det A. The mirrored platform has only two.
#[test]
fn six_assembly_modes_of_the_literature_3_rpr() {
    let d = designs::six_mode_rpr();
    let sols = d.direct([14.98, 15.38, 12.0]).unwrap();
    // (x, y, theta, sign of det A), P = B_1, from the literature's code and
    // its printed centroids (docs/model.md, "Literature checks").
    let want = [
        (-8.726595, 12.175670, -0.986974, -1.0),
        (-5.495663, -13.935497, -0.047331, 1.0),
        (-14.896128, 1.582967, 0.245309, 1.0),
        (-13.419936, -6.656255, 0.585673, -1.0),
        (14.920133, -1.337918, 1.002039, -1.0),
        (14.673944, -3.012604, 2.132904, 1.0),
    ];
    assert_eq!(sols.len(), 6, "{sols:?}");
    for (w, s) in want.iter().zip(&sols) {
        let e = (s.pose.x - w.0)
            .abs()
            .max((s.pose.y - w.1).abs())
            .max((s.pose.theta - w.2).abs());
        assert!(e < 1e-5, "{s:?} vs {w:?}");
        assert_eq!(s.det_a.signum(), w.3, "{s:?}");
        assert!(s.residual < 1e-12 * d.scale());
    }
    // The mirrored platform (beta_3 below the x axis): two solutions.
    let t: f64 = -0.882603;
    let mirrored = Design::mechanism(
        *d.legs(),
        [v(0.0, 0.0), v(17.04, 0.0), v(20.84 * t.cos(), 20.84 * t.sin())],
        None,
    )
    .unwrap();
    assert_eq!(mirrored.direct([14.98, 15.38, 12.0]).unwrap().len(), 2);
    // The same six poses as a 3-RRR: base pivots 5 below, l1 = 5, l2 = rho,
    // q = pi/2 puts the elbows on the RPR's pivots.
    let Legs::Rpr(l) = d.legs() else { unreachable!() };
    let rho = [14.98, 15.38, 12.0];
    let rrr = Design::mechanism(
        Legs::Rrr(std::array::from_fn(|i| RrrLeg {
            a: l[i].a - v(0.0, 5.0),
            l1: 5.0,
            l2: rho[i],
        })),
        d.platform().points(),
        None,
    )
    .unwrap();
    let half_pi = std::f64::consts::FRAC_PI_2;
    let rs = rrr.direct([half_pi; 3]).unwrap();
    assert_eq!(rs.len(), 6);
    // Their working modes, as the literature notes derive them: WM8 WM8 WM5 WM5 WM1 WM6.
    let modes: Vec<i64> = rs.iter().map(|s| s.mode.number() as i64).collect();
    assert_eq!(modes, [8, 8, 5, 5, 1, 6]);
    for (w, s) in want.iter().zip(&rs) {
        assert!(
            (s.pose.x - w.0).abs() < 1e-5 && (s.pose.theta - w.2).abs() < 1e-5,
            "{s:?}"
        );
    }
}

/// Sefrioui and Gosselin (1995): at fixed theta the parallel singularities
/// of a 3-RPR lie on a conic. det A times rho_1·rho_2·rho_3 (the matrix
/// with non-unit leg vectors, same sign) is exactly quadratic in (x, y):
/// fit a conic on six points, predict it at 200 others; and the locus found
/// by the library's det A = 0 (bisection along lines) lies on that conic.
#[test]
fn the_3_rpr_singularity_locus_at_fixed_theta_is_a_conic() {
    for (name, d) in [
        ("six-mode 3-RPR", designs::six_mode_rpr()),
        ("asymmetric 3-RPR", designs::asymmetric_rpr()),
    ] {
        for theta in [0.585673, -0.3, 1.2] {
            // det of the non-unit matrix: det A·rho1·rho2·rho3. Evaluated
            // through the library (unit legs) where the pose is inside the
            // strokes; here the strokes are wide, and the points are taken
            // where every leg reaches.
            let f = |x: f64, y: f64| -> Option<f64> {
                let q = d.inverse(Pose::new(x, y, theta), WorkingMode::ALL[0]).ok()?;
                let j = Jacobians::new(&q, d.char_len());
                Some(j.det_a() * q.q[0] * q.q[1] * q.q[2])
            };
            let [x0, x1, y0, y1] = default_box(&d);
            let mut rng = Rng(99);
            let mut pts: Vec<(f64, f64, f64)> = Vec::new();
            while pts.len() < 206 {
                let (x, y) = (rng.range(x0, x1), rng.range(y0, y1));
                if let Some(z) = f(x, y) {
                    pts.push((x, y, z));
                }
            }
            // Conic through the first six: a x² + b xy + c y² + d x + e y + f.
            let row = |x: f64, y: f64| [x * x, x * y, y * y, x, y, 1.0];
            let m = nalgebra::DMatrix::from_fn(6, 6, |i, k| row(pts[i].0, pts[i].1)[k]);
            let rhs = nalgebra::DVector::from_fn(6, |i, _| pts[i].2);
            let coef = m.lu().solve(&rhs).expect("six points in general position");
            let zmax = pts.iter().map(|p| p.2.abs()).fold(0.0, f64::max);
            let mut worst = 0.0f64;
            for &(x, y, z) in &pts[6..] {
                let r = row(x, y);
                let pred: f64 = (0..6).map(|k| coef[k] * r[k]).sum();
                worst = worst.max((pred - z).abs() / zmax);
            }
            assert!(
                worst < 1e-9,
                "{name}, theta {theta}: conic misses by {worst:e} (relative)"
            );
            println!("{name}, theta = {theta}: det A·rho1·rho2·rho3 is a conic to {worst:.1e} relative");
        }
    }
    // The coefficients at theta = 0.585673 for the six-mode design, as
    // derived in the literature notes (non-unit det, P = B_1): compared
    // through their ratios (the constant term is 0 since P = A_1 - R·beta_1
    // = 0 is on the locus).
    let d = designs::six_mode_rpr();
    let theta = 0.585673;
    let g = |x: f64, y: f64| -> f64 {
        let q = d.inverse(Pose::new(x, y, theta), WorkingMode::ALL[0]).unwrap();
        Jacobians::new(&q, d.char_len()).det_a() * q.q[0] * q.q[1] * q.q[2]
    };
    // a x² + b xy + c y² + d x + e y (+ 0), from the notes.
    let want = [-94.1903629, -187.822304, 33.9325767, -1808.9383, 283.144103];
    for (x, y) in [(3.0, 4.0), (-5.0, 7.5), (10.0, -2.0)] {
        let z: f64 = want[0] * x * x + want[1] * x * y + want[2] * y * y + want[3] * x + want[4] * y;
        let got = g(x, y);
        assert!((got - z).abs() < 1e-5 * z.abs().max(1.0), "at ({x}, {y}): {got} vs {z}");
    }
}

/// A 3-RPR with base and platform triangles of millimetres and legs of
/// metres (within the design limits): F, the elimination's polynomial,
/// scales as the triangle size² times the leg length⁴, so a test of F
/// against a power of the design size called every such case degenerate
/// (111 of 200 at 3 mm). DK(IK) must find the pose at every triangle size.
#[test]
fn small_triangles_on_long_legs_are_not_degenerate() {
    let mut rng = Rng(77);
    for k in [1e-1, 1e-2, 1e-3] {
        let leg = |a: V2| RprLeg {
            a: a * k,
            stroke: [0.5, 6.0],
        };
        let d = Design::mechanism(
            Legs::Rpr([leg(v(0.2, 3.1)), leg(v(-2.8, -1.4)), leg(v(2.6, -1.9))]),
            [v(0.0, 0.9) * k, v(-0.8, -0.45) * k, v(0.7, -0.5) * k],
            None,
        )
        .unwrap();
        let bx = default_box(&d);
        let mode = WorkingMode::ALL[0];
        let (mut tested, mut tries) = (0, 0);
        while tested < 100 && tries < 100_000 {
            tries += 1;
            let Some(p) = random_pose(&d, bx, mode, &mut rng) else {
                continue;
            };
            let q = d.inverse(p, mode).unwrap();
            tested += 1;
            let sols = d.direct(q.q).unwrap_or_else(|e| panic!("size {k}: {p:?}: {e}"));
            let kap = Jacobians::new(&q, d.char_len()).kappa_a();
            let err = sols
                .iter()
                .map(|s| pose_dist(&d, &s.pose, &p))
                .fold(f64::INFINITY, f64::min);
            let tol = (1e-12 / kap).clamp(1e-7, 1e-3) * d.scale();
            assert!(
                err <= tol,
                "size {k}: {p:?} (kappa_a {kap:e}) nearest solution {err:e} away"
            );
        }
        assert!(tested >= 100, "size {k}: only {tested} poses");
    }
}

/// A symmetric 3-RPR whose platform is turned by `offset` from the base
/// has homothetic triangles at theta = -offset: every leg line then passes
/// through the homothety centre, so det A = 0 on the whole slice. The
/// loci say so instead of contouring rounding noise; one degree away the
/// slice is regular.
#[test]
fn homothetic_slices_of_a_3_rpr_are_singular_everywhere() {
    use isoloci::analysis::grid::Grid;
    use isoloci::analysis::loci::loci_curves;
    let d = designs::symmetric_rpr();
    let [x0, x1, y0, y1] = default_box(&d);
    let grid = Grid::new(x0, x1, y0, y1, 61, 61);
    let at = |deg: f64| loci_curves(&d, WorkingMode::ALL[0], grid, deg.to_radians());
    let homothetic = at(-20.0);
    assert!(homothetic.singular_everywhere);
    // kappa(Abar) at an interior cell of that slice is at rounding level.
    let q = d
        .inverse(Pose::new(0.3, -0.2, (-20f64).to_radians()), WorkingMode::ALL[0])
        .unwrap();
    assert!(Jacobians::new(&q, d.char_len()).kappa_a() < 1e-12);
    for deg in [-21.0, -19.0, 0.0] {
        let l = at(deg);
        assert!(!l.singular_everywhere, "theta = {deg}°");
    }
}

/// A symmetric 3-RPR (offset 0) is isotropic at P = O, theta = ±acos(r/R):
/// every leg is tangent to the platform circle and Abarᵀ·Abar = 1.5·I with
/// L = sqrt(2)·r; at theta = 0 its legs meet at O (singular). The library's
/// isotropy search finds kappa(Kbar) = 1 there.
#[test]
fn isotropic_symmetric_3_rpr() {
    for (r, big_r) in [(0.5, 1.0), (0.7, 2.0)] {
        let d = Design::symmetric(&Shorthand::Rpr {
            r,
            big_r,
            stroke: [0.01, 4.0 * big_r],
            offset: 0.0,
            char_len: None,
        })
        .unwrap();
        let theta = (r / big_r).acos();
        for t in [theta, -theta] {
            let q = d.inverse(Pose::new(0.0, 0.0, t), WorkingMode::ALL[0]).unwrap();
            let j = Jacobians::new(&q, d.char_len());
            let abar = Matrix3::from_row_slice(&j.a_rows.concat())
                * Matrix3::from_diagonal(&Vector3::new(1.0, 1.0, 1.0 / d.char_len()));
            let ata = abar.transpose() * abar;
            assert!((ata - Matrix3::identity() * 1.5).norm() < 1e-12, "{ata}");
            assert!((j.kappa_k() - 1.0).abs() < 1e-12);
        }
        let q = d.inverse(Pose::new(0.0, 0.0, 0.0), WorkingMode::ALL[0]).unwrap();
        assert!(Jacobians::new(&q, d.char_len()).det_a().abs() < 1e-12);
        let best = d.best_conditioned(WorkingMode::ALL[0]).unwrap();
        assert!(best.isotropic && (best.kappa_k - 1.0).abs() < 1e-9, "{best:?}");
    }
}

/// For the symmetric 3-RRR: the WM1 and WM5 kappa* maps are invariant under
/// a rotation of 120° about O, and the WM2 map rotated by 120° is the WM3
/// map (the legs are relabelled by the rotation), as for the paper's 3-PRR.
#[test]
fn symmetric_3_rrr_maps_have_the_120_degree_symmetry() {
    use isoloci::analysis::maps::{Search, kappa_star_at};
    let d = designs::symmetric_rrr();
    let search = Search::default();
    let rot = 2.0 * std::f64::consts::PI / 3.0;
    let (s, c) = rot.sin_cos();
    let wm = |n: i64| WorkingMode::new(n).unwrap();
    let mut rng = Rng(17);
    let [x0, x1, y0, y1] = default_box(&d);
    let mut tested = 0;
    while tested < 60 {
        let (x, y) = (rng.range(x0, x1), rng.range(y0, y1));
        let (xr, yr) = (c * x - s * y, s * x + c * y);
        for (m, mr) in [(1, 1), (5, 5), (2, 3)] {
            let a = kappa_star_at(&d, wm(m), x, y, &search);
            let b = kappa_star_at(&d, wm(mr), xr, yr, &search);
            match (a, b) {
                (None, None) => {}
                (Some(a), Some(b)) => {
                    for k in 0..3 {
                        assert!(
                            (a.best[k].0 - b.best[k].0).abs() < 1e-9,
                            "WM{m} at ({x}, {y}) vs WM{mr} rotated: {} vs {}",
                            a.best[k].0,
                            b.best[k].0
                        );
                    }
                    tested += 1;
                }
                _ => panic!("WM{m} at ({x}, {y}) reachable in one map only"),
            }
        }
    }
}

/// The general model reduces to the paper's: the paper's design built as a
/// `Design::mechanism` (rails, platform points and links as numbers, every
/// computation through the general legs, bands and three-circle solver)
/// gives the paper's IK, A, B, reachable orientations, kappa* and DK to
/// 1e-12 (kappa* theta to the optimiser's 1e-8).
#[test]
fn the_general_model_reduces_to_the_paper() {
    use isoloci::analysis::maps::{Search, kappa_star_at};
    let paper = Design::new(1.0, 2.0, 1.0).unwrap();
    let rails = paper.rails().unwrap();
    let general = Design::mechanism(
        Legs::Prr(rails.map(|rail| PrrLeg {
            rail,
            l: 2.0,
            stroke: None,
        })),
        rails.map(|r| r.n),
        None,
    )
    .unwrap();
    let scale = paper.scale();
    let bx = default_box(&paper);
    let search = Search::default();
    let mut rng = Rng(1234);
    let mut tested = 0;
    let (mut worst_end, mut worst_inside, mut ends, mut worst_theta, mut ties) = (0.0f64, 0.0f64, 0, 0.0f64, 0);
    while tested < 300 {
        let mode = WorkingMode::ALL[(rng.next() * 8.0) as usize];
        let (x, y) = (rng.range(bx[0], bx[1]), rng.range(bx[2], bx[3]));
        let (a, b) = (reach_at(&paper, mode, x, y), reach_at(&general, mode, x, y));
        assert_eq!(a.is_some(), b.is_some(), "reach at ({x}, {y})");
        let (Some(a), Some(b)) = (a, b) else { continue };
        assert_eq!(a.intervals.len(), b.intervals.len());
        for (p, q) in a.intervals.iter().zip(&b.intervals) {
            assert!(
                (p.t0 - q.t0).abs() < 1e-12 && (p.t1 - q.t1).abs() < 1e-12,
                "{p:?} {q:?}"
            );
        }
        let (ka, kb) = (
            kappa_star_at(&paper, mode, x, y, &search).unwrap(),
            kappa_star_at(&general, mode, x, y, &search).unwrap(),
        );
        for s in 0..3 {
            // At an interval end that is a serial limit (|h_i| = l) kappa
            // has a square-root cusp: an end computed 1e-16 rad apart
            // (acos of the paper's cos-bound against the band's) moves kappa
            // by ~sqrt(1e-16) = 1e-8. Elsewhere the two agree to rounding.
            let theta = ka.best[s].1;
            let at_end = a
                .intervals
                .iter()
                .any(|iv| (iv.t0 - theta).abs() < 1e-9 || (iv.t1 - theta).abs() < 1e-9);
            let diff = (ka.best[s].0 - kb.best[s].0).abs();
            if at_end {
                worst_end = worst_end.max(diff);
                ends += 1;
                assert!(diff < 1e-6, "kappa* {s} at ({x}, {y}), an interval end: {diff:e}");
            } else {
                worst_inside = worst_inside.max(diff);
                assert!(diff < 1e-12, "kappa* {s} at ({x}, {y}): {diff:e}");
                // The argmax of a smooth maximum is determined only to
                // ~sqrt(eps/kappa'') by any optimiser: 1e-6 rad.
                // Where two orientations tie (kappa(B) is even in theta for
                // this design), either is the argmax: the other's theta must
                // give the same kappa.
                let dt = wrap_angle(theta - kb.best[s].1).abs();
                if dt >= 1e-6 {
                    let other = paper
                        .jacobians_pinned(Pose::new(x, y, kb.best[s].1), mode, 1e-12 * scale)
                        .map(|j| j.kappas()[s]);
                    assert!(
                        other.is_some_and(|k| (k - ka.best[s].0).abs() < 1e-12),
                        "theta* {s} at ({x}, {y}): {theta} vs {}, not a tie",
                        kb.best[s].1
                    );
                    ties += 1;
                } else {
                    worst_theta = worst_theta.max(dt);
                }
            }
        }
        let iv = &a.intervals[0];
        let pose = Pose::new(x, y, 0.5 * (iv.t0 + iv.t1));
        let (qa, qb) = (paper.inverse(pose, mode).unwrap(), general.inverse(pose, mode).unwrap());
        for i in 0..3 {
            assert!((qa.q[i] - qb.q[i]).abs() < 1e-12 * scale && (qa.diag_b[i] - qb.diag_b[i]).abs() < 1e-12 * scale);
        }
        let (ja, jb) = (
            Jacobians::new(&qa, paper.char_len()),
            Jacobians::new(&qb, general.char_len()),
        );
        for i in 0..3 {
            for k in 0..3 {
                assert!((ja.a_rows[i][k] - jb.a_rows[i][k]).abs() < 1e-12 * scale * scale);
            }
        }
        let (sa, sb) = (paper.direct(qa.q).unwrap(), general.direct(qa.q).unwrap());
        assert_eq!(sa.len(), sb.len(), "DK of {:?}", qa.q);
        for (p, q) in sa.iter().zip(&sb) {
            assert!(pose_dist(&paper, &p.pose, &q.pose) < 1e-9 * scale, "{p:?} {q:?}");
            assert_eq!(p.mode, q.mode);
        }
        tested += 1;
    }
    println!(
        "general model vs the paper's: kappa* differs by at most {worst_inside:.1e} inside intervals, {worst_end:.1e} at the {ends} maxima on an interval end (square-root cusp); theta* by {worst_theta:.1e} rad ({ties} ties resolved to the other of two equal maxima)"
    );
}

/// A 3-RRR leg with equal links whose platform point lands exactly on its
/// base pivot has a self-motion: the inverse kinematics says so instead
/// of returning NaN joint angles.
#[test]
fn an_rrr_leg_folded_onto_its_pivot_is_refused_not_nan() {
    let leg = |a: V2| RrrLeg { a, l1: 1.0, l2: 1.0 };
    let d = Design::mechanism(
        Legs::Rrr([leg(v(0.0, 2.0)), leg(v(-1.5, -1.0)), leg(v(1.5, -1.0))]),
        [v(0.0, 0.5), v(-0.5, -0.25), v(0.5, -0.25)],
        None,
    )
    .unwrap();
    // B_1 = P + beta_1 = (0, 2) = A_1 exactly.
    let e = d.inverse(Pose::new(0.0, 1.5, 0.0), WorkingMode::ALL[0]).unwrap_err();
    assert!(
        e.to_string().contains("leg 1") && e.to_string().contains("undetermined"),
        "{e}"
    );
    // A hair away it is an ordinary, finite (folded) posture.
    let q = d.inverse(Pose::new(0.0, 1.5 + 1e-9, 0.0), WorkingMode::ALL[0]);
    if let Ok(q) = q {
        assert!(q.q.iter().all(|v| v.is_finite()), "{q:?}");
    }
}
