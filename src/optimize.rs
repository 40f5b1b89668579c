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
