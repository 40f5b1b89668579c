//! Small derivative-free minimisers used by the analysis (no external
//! optimisation crate: the problems are 1-D or 3-D and need exact control of
//! the stopping rules).

/// Result of a minimisation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Minimum<const N: usize> {
    /// Best point found.
    pub x: [f64; N],
    /// Objective there.
    pub f: f64,
    /// Objective evaluations spent.
    pub evals: usize,
}

/// Nelder–Mead simplex minimisation of `f` from `x0` with initial steps
/// `step` along each axis, until the simplex's objective spread is below
/// `ftol` and its size below `xtol` (in the units of `step`), or `max_evals`.
/// Non-finite objective values count as +inf (a way to mark infeasible
/// points). Restarts once from the best point, which guards against the
/// method's known premature collapse.
pub fn nelder_mead<const N: usize>(
    mut f: impl FnMut(&[f64; N]) -> f64,
    x0: [f64; N],
    step: [f64; N],
    ftol: f64,
    xtol: f64,
    max_evals: usize,
) -> Minimum<N> {
    let mut evals = 0;
    let mut eval = |x: &[f64; N], evals: &mut usize| {
        *evals += 1;
        let v = f(x);
        if v.is_finite() { v } else { f64::INFINITY }
    };
    let mut best = Minimum {
        x: x0,
        f: eval(&x0, &mut evals),
        evals: 0,
    };
    for _restart in 0..2 {
        let mut simplex: Vec<([f64; N], f64)> = Vec::with_capacity(N + 1);
        simplex.push((best.x, best.f));
        for i in 0..N {
            let mut x = best.x;
            x[i] += step[i];
            let v = eval(&x, &mut evals);
            simplex.push((x, v));
        }
        // Standard coefficients: reflection 1, expansion 2, contraction 1/2, shrink 1/2.
        while evals < max_evals {
            simplex.sort_by(|a, b| a.1.total_cmp(&b.1));
            let (lo, hi) = (simplex[0].1, simplex[N].1);
            let size = (1..=N)
                .map(|k| {
                    (0..N)
                        .map(|i| ((simplex[k].0[i] - simplex[0].0[i]) / step[i]).abs())
                        .fold(0.0, f64::max)
                })
                .fold(0.0, f64::max);
            if (hi - lo).abs() <= ftol && size <= xtol {
                break;
            }
            let mut centroid = [0.0; N];
            for (x, _) in simplex.iter().take(N) {
                for i in 0..N {
                    centroid[i] += x[i] / N as f64;
                }
            }
            let worst = simplex[N].0;
            let along = |t: f64| -> [f64; N] { std::array::from_fn(|i| centroid[i] + t * (worst[i] - centroid[i])) };
            let xr = along(-1.0);
            let fr = eval(&xr, &mut evals);
            if fr < simplex[0].1 {
                let xe = along(-2.0);
                let fe = eval(&xe, &mut evals);
                simplex[N] = if fe < fr { (xe, fe) } else { (xr, fr) };
            } else if fr < simplex[N - 1].1 {
                simplex[N] = (xr, fr);
            } else {
                let (xc, fc) = if fr < simplex[N].1 {
                    let x = along(-0.5);
                    (x, eval(&x, &mut evals))
                } else {
                    let x = along(0.5);
                    (x, eval(&x, &mut evals))
                };
                if fc < simplex[N].1.min(fr) {
                    simplex[N] = (xc, fc);
                } else {
                    let x0 = simplex[0].0;
                    for s in simplex.iter_mut().skip(1) {
                        let x: [f64; N] = std::array::from_fn(|i| x0[i] + 0.5 * (s.0[i] - x0[i]));
                        *s = (x, eval(&x, &mut evals));
                    }
                }
            }
        }
        simplex.sort_by(|a, b| a.1.total_cmp(&b.1));
        if simplex[0].1 <= best.f {
            best.x = simplex[0].0;
            best.f = simplex[0].1;
        }
    }
    best.evals = evals;
    best
}

/// Maximum of `f` on `[a, b]` by Brent's method (golden section with
/// parabolic steps), started at `x0` inside with `f(x0) = f0`, to an interval
/// width of about `xtol`. Returns `(x, f(x))`, the best point evaluated
/// (never worse than `x0`). Works on kinked (non-smooth) maxima too, at the
/// golden-section rate. Always inlined: it runs inside the map rows'
/// instruction-set versions (`crate::cpu`).
#[inline(always)]
pub fn brent_max(f: impl FnMut(f64) -> f64, a: f64, b: f64, x0: f64, f0: f64, xtol: f64) -> (f64, f64) {
    brent_max_of(f, a, b, x0, f0, xtol)
}

/// A function of one variable, for [`brent_max_of`]. A closure is one; a
/// type of its own with an `#[inline(always)]` [`Objective::at`] is compiled
/// into the caller's instruction-set version (`crate::cpu`: a closure's
/// body is compiled on its own, for the baseline).
pub trait Objective {
    /// The value at `x`.
    fn at(&mut self, x: f64) -> f64;
}

impl<F: FnMut(f64) -> f64> Objective for F {
    #[inline(always)]
    fn at(&mut self, x: f64) -> f64 {
        self(x)
    }
}

/// [`brent_max`] of an [`Objective`]: [`Brent`] driven one evaluation at a
/// time.
#[inline(always)]
pub fn brent_max_of(mut f: impl Objective, a: f64, b: f64, x0: f64, f0: f64, xtol: f64) -> (f64, f64) {
    let mut search = Brent::new(a, b, x0, f0, xtol);
    while let Some(u) = search.next_point() {
        search.tell(f.at(u));
    }
    search.best()
}

/// Brent's maximisation ([`brent_max`]) as a state machine: it asks for
/// the objective at one point ([`Brent::next_point`]) and is told the value
/// ([`Brent::tell`]), so that many searches can run in lock-step, their
/// points evaluated together by a wide kernel (`crate::analysis::maps`).
/// Each search takes the same steps, to the bit, as when it runs alone.
#[derive(Debug, Clone, Copy)]
pub struct Brent {
    a: f64,
    b: f64,
    x: f64,
    w: f64,
    v: f64,
    // The objective is -f (Brent minimises).
    fx: f64,
    fw: f64,
    fv: f64,
    d: f64,
    e: f64,
    u: f64,
    xtol: f64,
    steps: u32,
}

impl Brent {
    const CGOLD: f64 = 0.381_966_011_250_105_1;
    const MAX_STEPS: u32 = 200;

    /// A search for the maximum on `[a, b]` from `x0` inside, where the
    /// objective is `f0`, to an interval width of about `xtol`.
    #[inline(always)]
    pub fn new(a: f64, b: f64, x0: f64, f0: f64, xtol: f64) -> Brent {
        Brent {
            a: a.min(b),
            b: a.max(b),
            x: x0,
            w: x0,
            v: x0,
            fx: -f0,
            fw: -f0,
            fv: -f0,
            d: 0.0,
            e: 0.0,
            u: f64::NAN,
            xtol,
            steps: 0,
        }
    }

    /// The next point at which the objective is wanted, None once the
    /// search has converged (or taken its 200 steps). After Some, call
    /// [`Brent::tell`] with the objective there before asking again.
    #[inline(always)]
    pub fn next_point(&mut self) -> Option<f64> {
        if self.steps >= Self::MAX_STEPS {
            return None;
        }
        self.steps += 1;
        let (a, b, x) = (self.a, self.b, self.x);
        let xm = 0.5 * (a + b);
        let tol1 = self.xtol * 0.5 + 1e-15 * x.abs();
        let tol2 = 2.0 * tol1;
        if (x - xm).abs() <= tol2 - 0.5 * (b - a) {
            self.steps = Self::MAX_STEPS;
            return None;
        }
        let mut golden = true;
        if self.e.abs() > tol1 {
            let (w, v) = (self.w, self.v);
            let r = (x - w) * (self.fx - self.fv);
            let mut q = (x - v) * (self.fx - self.fw);
            let mut p = (x - v) * q - (x - w) * r;
            q = 2.0 * (q - r);
            if q > 0.0 {
                p = -p;
            }
            q = q.abs();
            let etemp = self.e;
            self.e = self.d;
            if p.abs() < (0.5 * q * etemp).abs() && p > q * (a - x) && p < q * (b - x) {
                self.d = p / q;
                let u = x + self.d;
                if u - a < tol2 || b - u < tol2 {
                    self.d = tol1.copysign(xm - x);
                }
                golden = false;
            }
        }
        if golden {
            self.e = if x >= xm { a - x } else { b - x };
            self.d = Self::CGOLD * self.e;
        }
        let d = self.d;
        self.u = if d.abs() >= tol1 { x + d } else { x + tol1.copysign(d) };
        Some(self.u)
    }

    /// The objective at the point [`Brent::next_point`] gave last (NaN
    /// counts as the worst value).
    #[inline(always)]
    pub fn tell(&mut self, f: f64) {
        let u = self.u;
        let fu = -f;
        let fu = if fu.is_nan() { f64::INFINITY } else { fu };
        if fu <= self.fx {
            if u >= self.x {
                self.a = self.x;
            } else {
                self.b = self.x;
            }
            (self.v, self.fv, self.w, self.fw, self.x, self.fx) = (self.w, self.fw, self.x, self.fx, u, fu);
        } else {
            if u < self.x {
                self.a = u;
            } else {
                self.b = u;
            }
            if fu <= self.fw || self.w == self.x {
                (self.v, self.fv, self.w, self.fw) = (self.w, self.fw, u, fu);
            } else if fu <= self.fv || self.v == self.x || self.v == self.w {
                (self.v, self.fv) = (u, fu);
            }
        }
    }

    /// The best point evaluated and the objective there, `(x, f(x))`.
    #[inline(always)]
    pub fn best(&self) -> (f64, f64) {
        (self.x, -self.fx)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nelder_mead_finds_the_rosenbrock_minimum() {
        let m = nelder_mead(
            |x: &[f64; 2]| (1.0 - x[0]).powi(2) + 100.0 * (x[1] - x[0] * x[0]).powi(2),
            [-1.2, 1.0],
            [0.1, 0.1],
            1e-20,
            1e-10,
            20_000,
        );
        assert!((m.x[0] - 1.0).abs() < 1e-6 && (m.x[1] - 1.0).abs() < 1e-6, "{m:?}");
    }

    #[test]
    fn brent_finds_smooth_and_kinked_maxima() {
        let (x, f) = brent_max(|t| -(t - 0.3).powi(2), -1.0, 1.0, 0.0, -0.09, 1e-12);
        assert!((x - 0.3).abs() < 1e-7 && f > -1e-14, "{x} {f}");
        let (x, f) = brent_max(|t| 1.0 - (t - 0.123_456).abs(), 0.0, 1.0, 0.5, 0.623_456, 1e-12);
        assert!((x - 0.123_456).abs() < 1e-10 && (f - 1.0).abs() < 1e-10, "{x} {f}");
    }

    #[test]
    fn nelder_mead_finds_a_cone_tip() {
        // Non-smooth minimum, like 1 - kappa at an isotropic pose.
        let m = nelder_mead(
            |x: &[f64; 3]| (x[0] - 0.3).abs() + (x[1] + 0.2).abs() + x[2].abs(),
            [0.0; 3],
            [0.1; 3],
            1e-15,
            1e-12,
            20_000,
        );
        assert!(m.f < 1e-10, "{m:?}");
    }
}
