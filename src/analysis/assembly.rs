//! Assembly-mode changes in joint space, analytically.
//!
//! A 3-RPR can be *cuspidal*: its parallel-singularity curve in a slice of
//! joint space (q_1 fixed) has cusp points, and a joint-space loop around a
//! cusp can take the platform from one assembly mode to another without
//! ever crossing det A = 0 (Innocenti and Parenti-Castelli; Zein, Wenger and
//! Chablat, Mechanism and Machine Theory 2008). This module
//!
//! - follows a platform pose along a joint-space path by continuation
//!   (Newton on the leg equations from the previous pose, [`track`]),
//!   recording det A at every step, so that a sign change cannot hide;
//! - finds the cusp points of the singular curve in the slice q_1 fixed
//!   ([`cusps`]).
//!
//! **Cusps.** Fix q_1. The poses with leg 1 at length q_1 form a surface,
//! parametrised here by the direction `alpha` of leg 1 and the platform
//! angle `phi`: `B_1 = A_1 + q_1·(cos alpha, sin alpha)`, theta = phi. On it
//! the parallel singularities are the curve det A = 0, and its image in
//! (q_2, q_3) is the singular curve of the slice. That image has a cusp where
//! the curve's tangent in pose space lies in the kernel of A (then dq = A·dx
//! vanishes to first order along it): with k the kernel vector of A, where
//! `grad det A · k = 0`. So a cusp solves two equations in (alpha, phi):
//! `det A = 0` and `c = grad det A · k = 0`. They are solved by Newton's
//! method from every cell of an (alpha, phi) grid where both change sign,
//! with derivatives by central differences.

use crate::kinematics::design::{Design, Legs};
use crate::kinematics::geometry::{Pose, V2, wrap_angle};
use crate::kinematics::mode::WorkingMode;
use nalgebra::{Matrix3, Vector3};

/// A pose followed along a joint-space path.
#[derive(Debug, Clone)]
pub struct Track {
    /// The path parameter of each step, 0 to 1.
    pub u: Vec<f64>,
    /// The pose at each step.
    pub poses: Vec<Pose>,
    /// det A at each step (unit leg rows for a 3-RPR).
    pub det_a: Vec<f64>,
    /// The largest joint residual after Newton, over the steps (m or rad).
    pub max_residual: f64,
}

impl Track {
    /// Whether det A kept one sign along the whole track (no step at zero).
    pub fn det_keeps_its_sign(&self) -> bool {
        let s = self.det_a[0].signum();
        self.det_a.iter().all(|d| d.signum() == s && *d != 0.0)
    }

    /// The smallest |det A| along the track.
    pub fn min_abs_det(&self) -> f64 {
        self.det_a.iter().map(|d| d.abs()).fold(f64::INFINITY, f64::min)
    }
}

/// Why a track stopped.
#[derive(Debug, Clone, PartialEq)]
pub struct Lost {
    /// The path parameter where Newton failed.
    pub u: f64,
    /// The joint residual there (NaN where the inverse kinematics failed).
    pub residual: f64,
}

impl std::fmt::Display for Lost {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "the track was lost at u = {} (residual {:e}): the path meets a fold of the direct kinematics, a singularity or the reach",
            self.u, self.residual
        )
    }
}

/// Follows `start` (a pose reaching `path(0)` in `mode`) along the joint
/// path `path(u)`, u from 0 to 1 in `steps` equal steps: at each step,
/// Newton on `q(x) = path(u)` from the previous pose, to `1e-12·scale`.
/// Fails where Newton does not converge within 30 iterations (the path
/// meets a fold of the direct kinematics, a parallel singularity, or leaves
/// the reach).
pub fn track(
    design: &Design,
    mode: WorkingMode,
    start: Pose,
    path: &dyn Fn(f64) -> [f64; 3],
    steps: usize,
) -> Result<Track, Lost> {
    let tol = 1e-12 * design.scale();
    let mut x = start;
    let mut out = Track {
        u: Vec::with_capacity(steps + 1),
        poses: Vec::with_capacity(steps + 1),
        det_a: Vec::with_capacity(steps + 1),
        max_residual: 0.0,
    };
    for k in 0..=steps {
        let u = k as f64 / steps as f64;
        let target = path(u);
        let (pose, res) = newton(design, mode, x, target, tol).ok_or(Lost { u, residual: f64::NAN })?;
        if res > tol {
            return Err(Lost { u, residual: res });
        }
        let jac = design.jacobians_at(pose, mode).ok_or(Lost { u, residual: res })?;
        x = pose;
        out.u.push(u);
        out.poses.push(pose);
        out.det_a.push(jac.det_a());
        out.max_residual = out.max_residual.max(res);
    }
    Ok(out)
}

/// Newton's method on `q(x) = target` from `x0`: `A·dx = B·(target - q)`.
/// The pose and its residual, None where the inverse kinematics fails.
fn newton(design: &Design, mode: WorkingMode, x0: Pose, target: [f64; 3], tol: f64) -> Option<(Pose, f64)> {
    let mut x = x0;
    for _ in 0..30 {
        let q = design.inverse(x, mode).ok()?;
        let r = Vector3::from_fn(|i, _| target[i] - q.q[i]);
        let res = r.amax();
        if res <= tol {
            return Some((x, res));
        }
        let jac = design.jacobians_at(x, mode)?;
        let a = jac.a();
        let b = Vector3::from_fn(|i, _| jac.diag_b[i] * r[i]);
        let dx = a.lu().solve(&b)?;
        x = Pose::new(x.x + dx[0], x.y + dx[1], x.theta + dx[2]);
    }
    let q = design.inverse(x, mode).ok()?;
    Some((x, (0..3).map(|i| (target[i] - q.q[i]).abs()).fold(0.0, f64::max)))
}

/// A cusp of the singular curve in the slice q_1 fixed.
#[derive(Debug, Clone, Copy)]
pub struct Cusp {
    /// Its joint coordinates (q_1 as given).
    pub q: [f64; 3],
    /// The platform pose there.
    pub pose: Pose,
    /// |det A| and |grad det A · k| there (both ~0).
    pub residual: [f64; 2],
}

/// The cusps of a 3-RPR's singular curve in the slice q_1 = `q1`, found
/// from an `n × n` grid over (alpha, phi) (see the module doc), sorted by
/// q_2 and merged where closer than 1e-6·scale in joint space. Only
/// 3-RPRs: None for another family.
pub fn cusps(design: &Design, q1: f64, n: usize) -> Option<Vec<Cusp>> {
    let Legs::Rpr(legs) = design.legs() else { return None };
    let a1 = legs[0].a;
    let beta1 = design.platform().points()[0];
    let mode = WorkingMode::ALL[0];
    let pose_of = |alpha: f64, phi: f64| -> Pose {
        let (s, c) = phi.sin_cos();
        let b1 = a1 + V2::new(alpha.cos(), alpha.sin()) * q1;
        let p = b1 - V2::new(c * beta1.x - s * beta1.y, s * beta1.x + c * beta1.y);
        Pose::new(p.x, p.y, phi)
    };
    let scale = design.scale();
    let h = 1e-5;
    // det A and grad det A · k at (alpha, phi), None where a leg is out of reach.
    let f = |alpha: f64, phi: f64| -> Option<[f64; 2]> {
        let pose = pose_of(alpha, phi);
        let det = |p: Pose| design.jacobians_at(p, mode).map(|j| j.det_a());
        let jac = design.jacobians_at(pose, mode)?;
        let a = jac.a();
        let k = kernel(&a);
        let hs = [h * scale, h * scale, h];
        let mut grad = Vector3::zeros();
        for i in 0..3 {
            let mut d = [0.0; 3];
            d[i] = hs[i];
            let plus = det(Pose::new(pose.x + d[0], pose.y + d[1], pose.theta + d[2]))?;
            let minus = det(Pose::new(pose.x - d[0], pose.y - d[1], pose.theta - d[2]))?;
            grad[i] = (plus - minus) / (2.0 * hs[i]);
        }
        Some([jac.det_a(), grad.dot(&k)])
    };
    let step = 2.0 * std::f64::consts::PI / n as f64;
    let at = |i: usize, j: usize| {
        f(
            -std::f64::consts::PI + i as f64 * step,
            -std::f64::consts::PI + j as f64 * step,
        )
    };
    let values: Vec<Option<[f64; 2]>> = (0..=n)
        .flat_map(|j| (0..=n).map(move |i| (i, j)))
        .map(|(i, j)| at(i, j))
        .collect();
    let value = |i: usize, j: usize| values[j * (n + 1) + i];
    let mut found: Vec<Cusp> = Vec::new();
    for j in 0..n {
        for i in 0..n {
            let corners = [value(i, j), value(i + 1, j), value(i, j + 1), value(i + 1, j + 1)];
            let Some(c) = corners.into_iter().collect::<Option<Vec<_>>>() else {
                continue;
            };
            let changes = |k: usize| c.iter().any(|v| v[k] > 0.0) && c.iter().any(|v| v[k] < 0.0);
            if !(changes(0) && changes(1)) {
                continue;
            }
            let x0 = [
                -std::f64::consts::PI + (i as f64 + 0.5) * step,
                -std::f64::consts::PI + (j as f64 + 0.5) * step,
            ];
            let Some((alpha, phi)) = newton2(&f, x0) else { continue };
            let pose = pose_of(alpha, phi);
            let Ok(q) = design.inverse(pose, mode) else { continue };
            let Some(r) = f(alpha, phi) else { continue };
            let cusp = Cusp {
                q: q.q,
                pose: Pose::new(pose.x, pose.y, wrap_angle(pose.theta)),
                residual: [r[0].abs(), r[1].abs()],
            };
            let near = |o: &Cusp| (0..3).map(|k| (o.q[k] - cusp.q[k]).abs()).fold(0.0, f64::max) < 1e-6 * scale;
            if !found.iter().any(near) {
                found.push(cusp);
            }
        }
    }
    found.sort_by(|a, b| a.q[1].total_cmp(&b.q[1]));
    Some(found)
}

/// A unit vector spanning the kernel of A where det A = 0: the cross
/// product of rows 2 and 3 (a smooth choice, so that `grad det A · k` is
/// smooth for Newton; picking the largest of the three cross products would
/// flip its sign from cell to cell). It vanishes only where legs 2 and 3
/// lie on one line, a set apart from the cusps.
fn kernel(a: &Matrix3<f64>) -> Vector3<f64> {
    let r = |i: usize| Vector3::new(a[(i, 0)], a[(i, 1)], a[(i, 2)]);
    let c = r(1).cross(&r(2));
    c / c.norm()
}

/// Newton's method on a function of two variables with two values, with
/// a central-difference Jacobian; the root, None when it does not converge
/// (to 1e-12 in the step) within 50 iterations.
fn newton2(f: &dyn Fn(f64, f64) -> Option<[f64; 2]>, x0: [f64; 2]) -> Option<(f64, f64)> {
    let (mut a, mut p) = (x0[0], x0[1]);
    let h = 1e-6;
    for _ in 0..50 {
        let v = f(a, p)?;
        let fa = (f(a + h, p)?, f(a - h, p)?);
        let fp = (f(a, p + h)?, f(a, p - h)?);
        let j = [
            [(fa.0[0] - fa.1[0]) / (2.0 * h), (fp.0[0] - fp.1[0]) / (2.0 * h)],
            [(fa.0[1] - fa.1[1]) / (2.0 * h), (fp.0[1] - fp.1[1]) / (2.0 * h)],
        ];
        let det = j[0][0] * j[1][1] - j[0][1] * j[1][0];
        if det == 0.0 || !det.is_finite() {
            return None;
        }
        let da = (j[1][1] * v[0] - j[0][1] * v[1]) / det;
        let dp = (j[0][0] * v[1] - j[1][0] * v[0]) / det;
        a -= da;
        p -= dp;
        if da.abs().max(dp.abs()) < 1e-12 {
            return Some((a, p));
        }
    }
    None
}

/// A retiming of a joint path by the motion it makes: `sigma` in [0, 1] is
/// the fraction of the combined length `|dq| + |(dx, dy, L·dtheta)|`
/// travelled along `track` (the continuation of the path), so that a
/// uniform `sigma` moves the platform at a bounded speed even where the
/// direct kinematics nearly folds (near a cusp, a small joint motion swings
/// the platform far). Returns the path parameter u for each sigma, by
/// linear interpolation between the track's steps.
pub fn retime(track: &Track, path: &dyn Fn(f64) -> [f64; 3], char_len: f64) -> impl Fn(f64) -> f64 + use<> {
    let mut s = vec![0.0; track.u.len()];
    for k in 1..track.u.len() {
        let (a, b) = (track.poses[k - 1], track.poses[k]);
        let (qa, qb) = (path(track.u[k - 1]), path(track.u[k]));
        let dq = ((qb[0] - qa[0]).powi(2) + (qb[1] - qa[1]).powi(2) + (qb[2] - qa[2]).powi(2)).sqrt();
        let dx =
            crate::kinematics::geometry::normalised_norm(b.x - a.x, b.y - a.y, wrap_angle(b.theta - a.theta), char_len);
        s[k] = s[k - 1] + dq + dx;
    }
    let total = s.last().copied().unwrap_or(0.0);
    let u = track.u.clone();
    move |sigma: f64| {
        if total <= 0.0 || u.len() < 2 {
            return sigma.clamp(0.0, 1.0);
        }
        let target = sigma.clamp(0.0, 1.0) * total;
        let k = s.partition_point(|&v| v < target).clamp(1, s.len() - 1);
        let span = s[k] - s[k - 1];
        let f = if span > 0.0 { (target - s[k - 1]) / span } else { 0.0 };
        u[k - 1] + f * (u[k] - u[k - 1])
    }
}

/// The parallel-singularity curve of a 3-RPR in the slice q_1 = `q1`, as
/// polylines in (q_2, q_3): the level-0 contour of det A over an `n × n`
/// grid of (alpha, phi) (the parametrisation of the module doc), each
/// vertex mapped through the inverse kinematics. None for another family.
pub fn singular_curve(design: &Design, q1: f64, n: usize) -> Option<Vec<Vec<(f64, f64)>>> {
    use crate::analysis::contour::contour_lines;
    use crate::analysis::grid::Grid;
    let Legs::Rpr(legs) = design.legs() else { return None };
    let a1 = legs[0].a;
    let beta1 = design.platform().points()[0];
    let mode = WorkingMode::ALL[0];
    let pi = std::f64::consts::PI;
    let pose_of = |alpha: f64, phi: f64| -> Pose {
        let (s, c) = phi.sin_cos();
        let b1 = a1 + V2::new(alpha.cos(), alpha.sin()) * q1;
        let p = b1 - V2::new(c * beta1.x - s * beta1.y, s * beta1.x + c * beta1.y);
        Pose::new(p.x, p.y, phi)
    };
    let grid = Grid::new(-pi, pi, -pi, pi, n, n);
    let (dx, dy) = (grid.dx(), 2.0 * pi / n as f64);
    let mut values = vec![f64::NAN; n * n];
    for j in 0..n {
        for i in 0..n {
            let pose = pose_of(-pi + (i as f64 + 0.5) * dx, -pi + (j as f64 + 0.5) * dy);
            values[grid.index(i, j)] = design.jacobians_at(pose, mode).map_or(f64::NAN, |jac| jac.det_a());
        }
    }
    let lines = contour_lines(&grid, &values, 0.0);
    Some(
        lines
            .into_iter()
            .map(|line| {
                line.into_iter()
                    .filter_map(|(alpha, phi)| {
                        let q = design.inverse(pose_of(alpha, phi), mode).ok()?;
                        Some((q.q[1], q.q[2]))
                    })
                    .collect::<Vec<_>>()
            })
            .filter(|l| l.len() >= 2)
            .collect(),
    )
}
