//! Direct kinematics: every assembly mode for given joint coordinates
//! (`docs/model.md`, "Direct kinematics").
//!
//! With the sliders fixed at `a_i`, the platform must satisfy
//! `|p + q_i(theta)|² = l²` with `q_i = r·u_i(theta) - a_i`. Subtracting the
//! first equation from the other two leaves a 2×2 linear system
//! `M(theta)·p = v(theta)`; substituting `p = adj(M)·v / det M` into the first
//! equation and clearing the denominator gives
//!
//! ```text
//! F(theta) = |adj(M)·v + det(M)·q_1|² - l²·det(M)² = 0,
//! ```
//!
//! a trigonometric polynomial of degree at most 4 in theta (M and det M are
//! of degree 1, `adj(M)·v` of degree 2). Its coefficients come from an exact
//! 16-point DFT; the real roots are the unit-circle roots of the degree-8
//! polynomial `z⁴·F`, found all at once by the Aberth–Ehrlich iteration.
//! Every candidate theta (with p from the linear system and from
//! circle–circle intersections, which stay valid where det M vanishes) is
//! then polished by Newton's method on the three leg equations, whose
//! Jacobian is exactly A. A solution is kept only if its residual is below
//! [`ACCEPT_RESIDUAL`] (relative to the design's size).
//!
//! Near a parallel singularity two assembly modes nearly coincide (a fold):
//! Aberth may return the pair as complex roots whose arguments both lie
//! between the real ones, and Newton from both lands on one root. Every
//! solution with a nearly singular A is therefore also used to start a
//! search for its partner along A's null direction (quadratic model of the
//! leg equations). At an architecture singularity (slider triangle congruent
//! to the platform) there is a continuum of poses: reported as
//! [`DkError::Degenerate`].

use crate::kinematics::design::{Design, Family, Legs};
use crate::kinematics::error::Unreachable;
use crate::kinematics::geometry::{Pose, V2, wrap_angle};
use crate::kinematics::ik::platform_dirs;
use crate::kinematics::jacobian::Jacobians;
use crate::kinematics::mode::WorkingMode;
use nalgebra::{Complex, Matrix3, Vector3};

/// Residual (max over legs of `||b_i - a_i| - l|`, relative to
/// [`Design::scale`]) below which a polished candidate counts as a solution.
///
/// A converged Newton iterate closes the legs to a few ulps (~1e-16) even
/// next to a fold; a looser threshold accepts points that are not roots:
/// at distance δ from a fold the residual is only ~δ², so 1e-10 admitted
/// points ~1e-6 from any solution (e.g. a stalled iterate at 1.5e-13).
pub const ACCEPT_RESIDUAL: f64 = 1e-14;

/// Aberth starts: the roots of unity turned by this fraction of a step, so
/// that no start sits on a symmetry of the polynomial (a real root at ±1).
const ABERTH_PHASE: f64 = 0.37;

/// Aberth iterations at most (cubic convergence: a few dozen suffice).
const ABERTH_ITERATIONS: usize = 500;

/// Two solutions closer than this (relative to the scale, in
/// `|dp| + r·|dtheta|`) are one.
const SAME_SOLUTION: f64 = 1e-8;

/// One assembly mode.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Assembly {
    /// Platform pose, theta in (-pi, pi].
    pub pose: Pose,
    /// Max over legs of `||b_i - a_i| - l|` (m).
    pub residual: f64,
    /// Working mode: the signs of `m_i` at this solution.
    pub mode: WorkingMode,
    /// The diagonal of B at this solution: `m_i = l_i·e_i` (m) for a
    /// 3-PRR, b_i for the others.
    pub diag_b: [f64; 3],
    /// det A (m⁴): its sign tells the two sides of a parallel singularity apart.
    pub det_a: f64,
    /// kappa(Abar) at this solution.
    pub kappa_a: f64,
}

/// Why the direct kinematics has no answer.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum DkError {
    /// A joint coordinate is outside the stroke or not finite.
    #[error(transparent)]
    Input(#[from] Unreachable),
    /// `F(theta)` vanishes identically: the slider triangle and the platform
    /// are congruent so that a continuum of poses exists (architecture
    /// singularity); no finite list of assembly modes describes it.
    #[error("degenerate: the leg equations have a continuum of solutions for this rho (F(theta) = 0 for all theta)")]
    Degenerate,
}

/// The three-circle problem: the platform point i on the circle of centre
/// `a[i]` and radius `lam[i]`.
struct Problem<'a> {
    design: &'a Design,
    /// Circle centres C_i (m).
    a: [V2; 3],
    /// Circle radii lambda_i (m).
    lam: [f64; 3],
    /// Platform radii |beta_i| (m).
    radius: [f64; 3],
    /// The largest |beta_i| (m): weighs rotations in step lengths.
    r: f64,
}

impl Problem<'_> {
    fn q(&self, theta: f64) -> [V2; 3] {
        let (s, c) = theta.sin_cos();
        let u = platform_dirs(self.design, c, s);
        std::array::from_fn(|i| u[i] * self.radius[i] - self.a[i])
    }

    /// `(F(theta), adj(M)·v, det M)`.
    fn eliminate(&self, theta: f64) -> (f64, V2, f64) {
        let q = self.q(theta);
        let d2 = q[1] - q[0];
        let d3 = q[2] - q[0];
        let n1 = q[0].norm_squared();
        let lam = &self.lam;
        // lambda_j² - lambda_1²: exactly 0 for equal radii (the 3-PRR).
        let (dl2, dl3) = (lam[1] * lam[1] - lam[0] * lam[0], lam[2] * lam[2] - lam[0] * lam[0]);
        let v2 = -(q[1].norm_squared() - n1 - dl2) / 2.0;
        let v3 = -(q[2].norm_squared() - n1 - dl3) / 2.0;
        let det = d2.x * d3.y - d2.y * d3.x;
        let adj_v = V2::new(d3.y * v2 - d2.y * v3, -d3.x * v2 + d2.x * v3);
        let l = lam[0];
        let f = (adj_v + q[0] * det).norm_squared() - l * l * det * det;
        (f, adj_v, det)
    }

    /// A bound on the size of the terms F is formed from at `theta`, with
    /// every difference replaced by a sum: F is zero when it is below this
    /// times a few ulp. (F scales as triangle size⁴ times the squared
    /// radii, not as a power of one design size.)
    fn term_size(&self, theta: f64) -> f64 {
        let q = self.q(theta);
        let (d2, d3) = (q[1].norm() + q[0].norm(), q[2].norm() + q[0].norm());
        let lam2 = self.lam.map(|l| l * l);
        let n0 = q[0].norm_squared();
        let v2 = (q[1].norm_squared() + n0 + lam2[1] + lam2[0]) / 2.0;
        let v3 = (q[2].norm_squared() + n0 + lam2[2] + lam2[0]) / 2.0;
        let det = d2 * d3;
        let adj = d3 * v2 + d2 * v3;
        (adj + q[0].norm() * det).powi(2) + lam2[0] * det * det
    }

    /// Leg residuals `(|b_i - a_i|² - lambda_i²)/2` at `x = (px, py, theta)`.
    fn residual(&self, x: Vector3<f64>) -> Vector3<f64> {
        let q = self.q(x[2]);
        let p = V2::new(x[0], x[1]);
        Vector3::from_fn(|i, _| ((p + q[i]).norm_squared() - self.lam[i] * self.lam[i]) / 2.0)
    }

    /// Jacobian of [`Self::residual`]: rows `[l_iᵀ, l_iᵀ·E·(b_i - p)]`, i.e. A.
    fn jacobian(&self, x: Vector3<f64>) -> Matrix3<f64> {
        let q = self.q(x[2]);
        let p = V2::new(x[0], x[1]);
        let (s, c) = x[2].sin_cos();
        let u = platform_dirs(self.design, c, s);
        let mut j = Matrix3::zeros();
        for i in 0..3 {
            let li = p + q[i];
            let db = V2::new(-u[i].y, u[i].x) * self.radius[i]; // d b_i / d theta = E (b_i - p)
            j[(i, 0)] = li.x;
            j[(i, 1)] = li.y;
            j[(i, 2)] = li.dot(&db);
        }
        j
    }

    /// Newton's method on the leg equations from `x0`; the polished point
    /// and its residual (m).
    fn polish(&self, x0: Vector3<f64>) -> Option<(Vector3<f64>, f64)> {
        let scale = self.design.scale();
        let mut x = x0;
        let mut best: Option<(Vector3<f64>, f64)> = None;
        let mut settled = 0;
        // Near a fold Newton first converges linearly (halving the distance
        // per step), so allow more than the quadratic phase needs.
        for _ in 0..100 {
            let g = self.residual(x);
            let res = self.leg_error(x);
            if !res.is_finite() {
                break;
            }
            if best.is_none_or(|(_, b)| res < b) {
                best = Some((x, res));
            }
            // The residual test alone stops too early near a parallel
            // singularity: a point with residual 1e-15·scale may still be
            // ~1e-15·scale/kappa from the root (5e-8 at kappa = 1e-7, more
            // than SAME_SOLUTION), leaving unmerged copies of one root. Take
            // two more steps once it is met; `best` keeps the smallest.
            if res <= 1e-15 * scale {
                settled += 1;
                if settled > 2 {
                    break;
                }
            }
            let Some(step) = self.jacobian(x).lu().solve(&(-g)) else {
                break;
            };
            // Limit the step to the mechanism's size: Newton near a fold
            // without a solution would otherwise jump far away.
            let n = step.xy().norm() + self.r * step[2].abs();
            let step = if n > 0.5 * scale {
                step * (0.5 * scale / n)
            } else {
                step
            };
            x += step;
            if n <= 1e-17 * scale {
                break;
            }
        }
        best
    }

    /// `H_i[v, v]`: second derivative of [`Self::residual`] along `v`.
    fn hessian_vv(&self, x: Vector3<f64>, v: Vector3<f64>) -> Vector3<f64> {
        let q = self.q(x[2]);
        let p = V2::new(x[0], x[1]);
        let (s, c) = x[2].sin_cos();
        let u = platform_dirs(self.design, c, s);
        let vp = V2::new(v[0], v[1]);
        Vector3::from_fn(|i, _| {
            let r = self.radius[i];
            let li = p + q[i];
            let db = V2::new(-u[i].y, u[i].x) * r;
            vp.norm_squared() + 2.0 * v[2] * vp.dot(&db) + v[2] * v[2] * (r * r - r * li.dot(&u[i]))
        })
    }

    /// Near a fold (A nearly singular at the root `x`) the other root of
    /// the pair lies along the null direction v of A: the quadratic model
    /// `s·sigma_min·u + s²/2·H[v, v] = 0` projected on the left null vector
    /// u gives `s = -2·sigma_min / (uᵀ·H[v, v])`. None away from a fold.
    fn partner_start(&self, x: Vector3<f64>) -> Option<Vector3<f64>> {
        let svd = self.jacobian(x).svd(true, true);
        let (uu, vt) = (svd.u?, svd.v_t?);
        let k = svd.singular_values.imin();
        let smin = svd.singular_values[k];
        if smin >= 1e-2 * svd.singular_values.max() {
            return None;
        }
        let v: Vector3<f64> = vt.row(k).transpose();
        let u: Vector3<f64> = uu.column(k).into();
        let curv = u.dot(&self.hessian_vv(x, v));
        if curv == 0.0 || !curv.is_finite() {
            return None;
        }
        Some(x + v * (-2.0 * smin / curv))
    }

    /// Max over legs of `||b_i - a_i| - lambda_i|` (m).
    fn leg_error(&self, x: Vector3<f64>) -> f64 {
        let q = self.q(x[2]);
        let p = V2::new(x[0], x[1]);
        (0..3)
            .map(|i| ((p + q[i]).norm() - self.lam[i]).abs())
            .fold(0.0, f64::max)
    }

    /// Starting points for theta: p from the eliminated linear system and
    /// from the intersections of the circles of legs (1,2) and (1,3).
    fn starts(&self, theta: f64) -> Vec<Vector3<f64>> {
        let mut out = Vec::with_capacity(5);
        let (_, adj_v, det) = self.eliminate(theta);
        if det != 0.0 {
            let p = adj_v / det;
            if p.iter().all(|v| v.is_finite()) {
                out.push(Vector3::new(p.x, p.y, theta));
            }
        }
        let q = self.q(theta);
        let l = self.lam[0];
        for j in [1, 2] {
            // Circle i: centre -q_i, radius lambda_i.
            let (c1, c2) = (-q[0], -q[j]);
            let dv = c2 - c1;
            let dist = dv.norm();
            if dist == 0.0 {
                continue;
            }
            let along = if self.lam[j] == l {
                dist / 2.0
            } else {
                (dist * dist + l * l - self.lam[j] * self.lam[j]) / (2.0 * dist)
            };
            let h2 = l * l - along * along;
            let h = if h2 > 0.0 { h2.sqrt() } else { 0.0 };
            let mid = c1 + dv * (along / dist);
            let perp = V2::new(-dv.y, dv.x) / dist;
            for sgn in [-1.0, 1.0] {
                let p = mid + perp * (sgn * h);
                out.push(Vector3::new(p.x, p.y, theta));
            }
        }
        out
    }
}

/// The circles of a joint vector: the centres C_i and radii lambda_i.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Circles {
    /// Centres C_i (m): the sliders of a 3-PRR, the base pivots of a
    /// 3-RPR, the elbows of a 3-RRR.
    pub centre: [V2; 3],
    /// Radii lambda_i (m).
    pub radius: [f64; 3],
    /// The base pivots A_i of a 3-RRR (its branch signs need them); the
    /// centres otherwise.
    pub base: [V2; 3],
}

impl Design {
    /// The circles the platform points lie on for joint coordinates `q`
    /// (m, or rad for a 3-RRR), checked against the strokes.
    pub fn circles(&self, q: [f64; 3]) -> Result<Circles, Unreachable> {
        for (i, &v) in q.iter().enumerate() {
            if !v.is_finite() {
                return Err(Unreachable::NotFinite);
            }
            self.check_stroke(i, v)?;
        }
        Ok(match self.legs() {
            Legs::Prr(l) => {
                let c = std::array::from_fn(|i| l[i].rail.point(q[i]));
                Circles {
                    centre: c,
                    radius: l.map(|g| g.l),
                    base: c,
                }
            }
            Legs::Rpr(l) => Circles {
                centre: l.map(|g| g.a),
                radius: q,
                base: l.map(|g| g.a),
            },
            Legs::Rrr(l) => Circles {
                centre: std::array::from_fn(|i| {
                    let (s, c) = q[i].sin_cos();
                    l[i].a + V2::new(c, s) * l[i].l1
                }),
                radius: l.map(|g| g.l2),
                base: l.map(|g| g.a),
            },
        })
    }

    /// Slider points `a_i` of a 3-PRR for joint coordinates `rho` (m),
    /// checked against the stroke (the centres of [`Design::circles`]).
    pub fn slider_points(&self, rho: [f64; 3]) -> Result<[V2; 3], Unreachable> {
        Ok(self.circles(rho)?.centre)
    }

    /// Every assembly mode for joint coordinates `q` (m, or rad for a
    /// 3-RRR), sorted by theta.
    pub fn direct(&self, q: [f64; 3]) -> Result<Vec<Assembly>, DkError> {
        let circles = self.circles(q)?;
        let (a, lam) = (circles.centre, circles.radius);
        let radius = self.platform().radius;
        // No assembly can exist if two circle centres are further apart
        // than the two radii and the platform side between the points
        // (triangle inequality), by more than two legs' accepted residuals
        // (a stretched pair is exactly on the bound, and rounding may put it
        // 1e-15 beyond): the answer is exact, and it keeps far-away centres
        // from overflowing the elimination below.
        let beta = self.platform().points();
        let margin = 4.0 * ACCEPT_RESIDUAL * self.scale();
        for (i, j) in [(0, 1), (0, 2), (1, 2)] {
            if (a[i] - a[j]).norm() > lam[i] + lam[j] + (beta[i] - beta[j]).norm() + margin {
                return Ok(Vec::new());
            }
        }
        if self.architecture_singular(&a, &lam) {
            return Err(DkError::Degenerate);
        }
        let prob = Problem {
            design: self,
            a,
            lam,
            radius,
            r: self.platform().max_radius(),
        };
        let scale = self.scale();

        let thetas = theta_candidates(&prob)?;

        let mut sols: Vec<Assembly> = Vec::new();
        for theta in thetas {
            for x0 in prob.starts(theta) {
                let Some((x, res)) = prob.polish(x0) else { continue };
                if res > ACCEPT_RESIDUAL * scale {
                    continue;
                }
                self.merge(&mut sols, &circles, x, res);
            }
        }
        // A root next to a fold: Newton from the Aberth estimates (which
        // may sit between the two close roots, or be a complex pair with
        // the same argument) can land on one root of the pair only. Look
        // for the partner along A's null direction.
        let found: Vec<Pose> = sols.iter().map(|s| s.pose).collect();
        for pose in found {
            let Some(x0) = prob.partner_start(Vector3::new(pose.x, pose.y, pose.theta)) else {
                continue;
            };
            let Some((x, res)) = prob.polish(x0) else { continue };
            if res > ACCEPT_RESIDUAL * scale {
                continue;
            }
            self.merge(&mut sols, &circles, x, res);
        }
        sols.sort_by(|s, t| s.pose.theta.total_cmp(&t.pose.theta));
        Ok(sols)
    }

    /// Architecture singularity: the centre triangle congruent to the
    /// platform triangle, C_i = t + R(phi)·beta_i, with equal radii. Every
    /// pose with theta = phi and |p - t| = lambda closes the legs. F does
    /// not vanish identically there (only at theta = phi, to high order,
    /// where M(phi) = 0), so the test on F in [`theta_candidates`] never
    /// sees it.
    fn architecture_singular(&self, a: &[V2; 3], lam: &[f64; 3]) -> bool {
        let beta = self.platform().points();
        if !(lam[0] == lam[1] && lam[1] == lam[2]) {
            return false;
        }
        {
            let abar = (a[0] + a[1] + a[2]) / 3.0;
            let bbar = (beta[0] + beta[1] + beta[2]) / 3.0;
            let (mut sn, mut cs) = (0.0, 0.0);
            for i in 0..3 {
                let (w, v) = (a[i] - abar, beta[i] - bbar);
                sn += v.x * w.y - v.y * w.x;
                cs += v.dot(&w);
            }
            let phi = sn.atan2(cs);
            let (s, c) = phi.sin_cos();
            let dev = (0..3)
                .map(|i| {
                    let v = beta[i] - bbar;
                    (a[i] - abar - V2::new(c * v.x - s * v.y, s * v.x + c * v.y)).norm()
                })
                .fold(0.0, f64::max);
            dev <= 1e-12 * self.scale()
        }
    }

    /// Adds the solution `x` with residual `res` to `sols`, or keeps the
    /// better of it and the copy already there.
    fn merge(&self, sols: &mut Vec<Assembly>, circles: &Circles, x: Vector3<f64>, res: f64) {
        let pose = Pose::new(x[0], x[1], wrap_angle(x[2]));
        match sols.iter().position(|s| same(self, &s.pose, &pose)) {
            Some(k) if res < sols[k].residual => sols[k] = self.assembly(circles, pose, res),
            Some(_) => {}
            None => sols.push(self.assembly(circles, pose, res)),
        }
    }

    fn assembly(&self, circles: &Circles, pose: Pose, residual: f64) -> Assembly {
        let (s, c) = pose.theta.sin_cos();
        let u = platform_dirs(self, c, s);
        let p = pose.p();
        let radius = self.platform().radius;
        let a = &circles.centre;
        let b: [V2; 3] = std::array::from_fn(|i| p + u[i] * radius[i]);
        // The row vectors of A and the entries of B at this pose (the same
        // rule as the legs' own, from the circles rather than the joints).
        let (l, diag_b, h): ([V2; 3], [f64; 3], [f64; 3]) = match self.legs() {
            Legs::Prr(g) => (
                std::array::from_fn(|i| b[i] - a[i]),
                std::array::from_fn(|i| (b[i] - a[i]).dot(&g[i].rail.e)),
                std::array::from_fn(|i| g[i].rail.n.dot(&(b[i] - g[i].rail.c))),
            ),
            Legs::Rpr(_) => (
                std::array::from_fn(|i| (b[i] - a[i]) / (b[i] - a[i]).norm()),
                [1.0; 3],
                [0.0; 3],
            ),
            Legs::Rrr(_) => (
                std::array::from_fn(|i| b[i] - a[i]),
                std::array::from_fn(|i| crate::kinematics::geometry::cross(a[i] - circles.base[i], b[i] - a[i])),
                [0.0; 3],
            ),
        };
        let mode = match self.family() {
            Family::Rpr => WorkingMode::ALL[0],
            _ => WorkingMode::from_signs(diag_b),
        };
        let q = match self.legs() {
            Legs::Prr(g) => std::array::from_fn(|i| g[i].rail.e.dot(&(a[i] - g[i].rail.c))),
            Legs::Rpr(_) => circles.radius,
            Legs::Rrr(_) => std::array::from_fn(|i| {
                let d = a[i] - circles.base[i];
                d.y.atan2(d.x)
            }),
        };
        let posture = crate::kinematics::ik::Posture {
            pose,
            mode,
            q,
            a: circles.base,
            c: *a,
            b,
            u,
            h,
            diag_b,
            l,
        };
        let jac = Jacobians::new(&posture, self.char_len());
        Assembly {
            pose,
            residual,
            mode,
            diag_b,
            det_a: jac.det_a(),
            kappa_a: jac.kappa_a(),
        }
    }
}

fn same(design: &Design, a: &Pose, b: &Pose) -> bool {
    let dp = (a.p() - b.p()).norm()
        + design.platform().max_radius() * crate::kinematics::geometry::angle_diff(a.theta, b.theta).abs();
    dp <= SAME_SOLUTION * design.scale()
}

/// All complex roots of `sum_m c[m]·z^m` (leading coefficient non-zero) by the
/// Aberth–Ehrlich simultaneous iteration, started on the unit circle where
/// the roots of interest lie.
fn aberth_roots(c: &[Complex<f64>]) -> Vec<Complex<f64>> {
    let n = c.len() - 1;
    let eval = |z: Complex<f64>| {
        let mut p = c[n];
        let mut dp = Complex::new(0.0, 0.0);
        for k in (0..n).rev() {
            dp = dp * z + p;
            p = p * z + c[k];
        }
        (p, dp)
    };
    let mut z: Vec<Complex<f64>> = (0..n)
        .map(|k| Complex::from_polar(1.0, 2.0 * std::f64::consts::PI * (k as f64 + ABERTH_PHASE) / n as f64))
        .collect();
    let mut done = vec![false; n];
    for _ in 0..ABERTH_ITERATIONS {
        let mut all = true;
        for k in 0..n {
            if done[k] {
                continue;
            }
            let (p, dp) = eval(z[k]);
            if p.norm() == 0.0 {
                done[k] = true;
                continue;
            }
            let ratio = p / dp;
            let mut sum = Complex::new(0.0, 0.0);
            for j in 0..n {
                if j != k {
                    sum += Complex::new(1.0, 0.0) / (z[k] - z[j]);
                }
            }
            let w = ratio / (Complex::new(1.0, 0.0) - ratio * sum);
            if !w.re.is_finite() || !w.im.is_finite() {
                done[k] = true;
                continue;
            }
            z[k] -= w;
            if w.norm() <= 1e-15 * z[k].norm().max(1e-300) {
                done[k] = true;
            } else {
                all = false;
            }
        }
        if all {
            break;
        }
    }
    z
}

/// The candidate orientations of the assemblies: the arguments of the roots
/// of F near the unit circle (refined by Newton afterwards).
fn theta_candidates(prob: &Problem) -> Result<Vec<f64>, DkError> {
    // Fourier coefficients g_0..g_4 of F by a 16-point DFT (exact for
    // degree 4 up to rounding; aliasing would need degree >= 8).
    const N: usize = 16;
    let samples: [f64; N] = std::array::from_fn(|j| prob.eliminate(2.0 * std::f64::consts::PI * j as f64 / N as f64).0);
    let g: [Complex<f64>; 5] = std::array::from_fn(|k| {
        let mut acc = Complex::new(0.0, 0.0);
        for (j, &f) in samples.iter().enumerate() {
            let ang = -2.0 * std::f64::consts::PI * (k * j) as f64 / N as f64;
            acc += Complex::from_polar(f, ang);
        }
        acc / N as f64
    });
    let big = g.iter().map(|c| c.norm()).fold(0.0, f64::max);
    // F is zero when its coefficients are rounding noise of its terms.
    let terms = (0..N)
        .map(|j| prob.term_size(2.0 * std::f64::consts::PI * j as f64 / N as f64))
        .fold(0.0, f64::max);
    if big <= 1e-13 * terms {
        return Err(DkError::Degenerate);
    }
    let kmax = (0..5).rev().find(|&k| g[k].norm() > 1e-12 * big).unwrap_or(0);
    let mut thetas: Vec<f64> = Vec::new();
    if kmax > 0 {
        // z^kmax·F(z) = sum_{m=0}^{2kmax} g_{m-kmax} z^m, g_{-k} = conj(g_k).
        let coeffs: Vec<Complex<f64>> = (0..=2 * kmax)
            .map(|m| {
                let k = m as i64 - kmax as i64;
                if k >= 0 {
                    g[k as usize] / big
                } else {
                    g[(-k) as usize].conj() / big
                }
            })
            .collect();
        for z in aberth_roots(&coeffs) {
            // Roots come in pairs z, 1/conj(z); real solutions sit on the
            // circle. A near-double real root may split off it by
            // ~sqrt(eps): keep a wide band and let Newton decide.
            if (z.norm() - 1.0).abs() < 1e-3 {
                thetas.push(z.arg());
            }
        }
    }
    Ok(thetas)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn aberth_finds_roots_of_unity_and_a_real_pair() {
        // (z^2 - 1)(z - 2)(z - 0.5) = z^4 - 2.5 z^3 + 0 z^2 + 2.5 z - 1
        let c: Vec<Complex<f64>> = [-1.0, 2.5, 0.0, -2.5, 1.0]
            .iter()
            .map(|&v| Complex::new(v, 0.0))
            .collect();
        let mut r: Vec<f64> = aberth_roots(&c).iter().map(|z| z.re).collect();
        r.sort_by(f64::total_cmp);
        for (got, want) in r.iter().zip([-1.0, 0.5, 1.0, 2.0]) {
            assert!((got - want).abs() < 1e-12, "{r:?}");
        }
    }
}
