//! Pins the accuracy claim of `isoloci::kinematics::conditioning::kappa` ("a relative
//! error of a few ulps of the exact kappa of the f64 matrix given, down to
//! kappa = 1e-8"), and of `Jacobians::kappa_a`, `kappa_k` and `kappas`, which
//! run the same kernel, against an independent reference: a one-sided Jacobi
//! SVD in double-double (~106-bit) arithmetic of the f64 matrix exactly as
//! passed, so every error is measured against the exact kappa of *that*
//! matrix, never against the spectrum it was built from. The `reference_*`
//! tests validate the yardstick (exact diagonal, closed-form and exactly
//! known dense integer matrices, self-consistency); if one fails, every other
//! verdict is void. Each `claim_*` test takes one matrix family (random,
//! double/triple/nearly-double spectra, corank-2-ish, widely scaled, exact
//! dense, and Abar/Kbar near parallel and serial singularities of two
//! designs) and asserts two bands: first the project's hard requirement
//! (relative error <= 1e-9 for kappa >= 1e-6), then the documented claim
//! (`CLAIM_TOL` = 64 ulps for kappa >= 1e-8). Reading a failure: the message
//! names the family and the band, prints the worst matrix (all nine entries
//! in `{:e}`, i.e. exactly), the library's kappa, the reference kappa and the
//! error in ulps and in units of eps/kappa; `cargo test --release --test
//! kappa_accuracy -- --nocapture` prints, per family, the worst error in each
//! decade of kappa. An error that grows tenfold per decade (a roughly
//! constant eps/kappa figure) means some step perturbs the matrix or det M by
//! ~eps *absolutely* rather than relatively; a flat error of tens of ulps
//! points at the largest-eigenvalue step instead.

use isoloci::kinematics::conditioning::kappa;
use isoloci::{Design, Jacobians, Pose, WorkingMode};
use nalgebra::{Matrix3, SymmetricEigen, Vector3};
use std::cmp::Ordering;
use std::ops::{Add, Div, Mul, Neg, Sub};
use std::sync::OnceLock;

/// The project's hard requirement: relative error <= 1e-9 for kappa >= 1e-6.
const HARD_TOL: f64 = 1e-9;
const HARD_KAPPA: f64 = 1e-6;

/// The documented claim of `conditioning.rs`: "a relative error of a few ulps
/// of the exact kappa ... down to kappa = 1e-8".
const CLAIM_KAPPA: f64 = 1e-8;

/// "A few ulps", made a number: 64 ulps of 1 (64·eps = 1.4e-14). Where it
/// comes from: a sound kernel rounds det M about once, forms two Gram
/// matrices (a few ulps each in lambda_max, halved by the square roots), and
/// its largest-eigenvalue step amplifies rounding where the top two
/// eigenvalues nearly coincide (the trigonometric formula near its switch,
/// ~20x by its own comment, and the Jacobi fallback). Measured on these
/// seeded samples with det M made relatively accurate (a scratch copy of the
/// kernel, not the code under test): <= 4 ulps where lambda_max is well
/// separated, up to 29 ulps on exactly double spectra (Jacobi fallback with
/// its two-sided update), ~10 ulps with Rutishauser's update. 64 ulps keeps
/// a 2x margin over the worst of those, and is six orders of magnitude below
/// eps/kappa (2.2e-8 at kappa = 1e-8), the size of error an absolute rather
/// than relative perturbation of det M or of the matrix causes.
const CLAIM_TOL: f64 = 64.0 * f64::EPSILON;

// ---------------------------------------------------------------------------
// Double-double arithmetic: an unevaluated sum hi + lo with |lo| <= ulp(hi)/2.
// ---------------------------------------------------------------------------

#[derive(Clone, Copy, Debug, Default, PartialEq)]
struct Dd {
    hi: f64,
    lo: f64,
}

/// `a + b` exactly (Knuth).
fn two_sum(a: f64, b: f64) -> Dd {
    let s = a + b;
    let bb = s - a;
    Dd {
        hi: s,
        lo: (a - (s - bb)) + (b - bb),
    }
}

/// `a + b` exactly, given `|a| >= |b|` (Dekker).
fn quick_two_sum(a: f64, b: f64) -> Dd {
    let s = a + b;
    Dd { hi: s, lo: b - (s - a) }
}

/// `a·b` exactly (FMA).
fn two_prod(a: f64, b: f64) -> Dd {
    let p = a * b;
    Dd {
        hi: p,
        lo: a.mul_add(b, -p),
    }
}

impl Dd {
    const ZERO: Dd = Dd { hi: 0.0, lo: 0.0 };
    const ONE: Dd = Dd { hi: 1.0, lo: 0.0 };

    fn new(x: f64) -> Dd {
        Dd { hi: x, lo: 0.0 }
    }

    /// Nearest f64 (hi is already fl(hi + lo) for a normalised pair).
    fn f64(self) -> f64 {
        self.hi
    }

    fn abs(self) -> Dd {
        if self.hi < 0.0 { -self } else { self }
    }

    fn sqrt(self) -> Dd {
        assert!(self.hi >= 0.0, "sqrt of negative double-double {self:?}");
        if self.hi == 0.0 {
            return Dd::ZERO;
        }
        // Two Newton steps from the f64 root: 53 -> 106+ bits.
        let mut x = Dd::new(self.hi.sqrt());
        for _ in 0..2 {
            x = x + (self - x * x) / (x * Dd::new(2.0));
        }
        x
    }
}

impl Neg for Dd {
    type Output = Dd;
    fn neg(self) -> Dd {
        Dd {
            hi: -self.hi,
            lo: -self.lo,
        }
    }
}

impl Add for Dd {
    type Output = Dd;
    /// Bailey's accurate ("IEEE") addition: relative error ~2^-104 of the result.
    fn add(self, b: Dd) -> Dd {
        let s = two_sum(self.hi, b.hi);
        let t = two_sum(self.lo, b.lo);
        let u = quick_two_sum(s.hi, s.lo + t.hi);
        quick_two_sum(u.hi, u.lo + t.lo)
    }
}

impl Sub for Dd {
    type Output = Dd;
    fn sub(self, b: Dd) -> Dd {
        self + (-b)
    }
}

impl Mul for Dd {
    type Output = Dd;
    fn mul(self, b: Dd) -> Dd {
        let p = two_prod(self.hi, b.hi);
        let lo = p.lo + self.hi.mul_add(b.lo, self.lo * b.hi);
        quick_two_sum(p.hi, lo)
    }
}

impl Div for Dd {
    type Output = Dd;
    /// Long division, three f64 quotient digits.
    fn div(self, b: Dd) -> Dd {
        let q1 = self.hi / b.hi;
        let r = self - b * Dd::new(q1);
        let q2 = r.hi / b.hi;
        let r = r - b * Dd::new(q2);
        let q3 = r.hi / b.hi;
        quick_two_sum(q1, q2) + Dd::new(q3)
    }
}

impl PartialOrd for Dd {
    fn partial_cmp(&self, b: &Dd) -> Option<Ordering> {
        match self.hi.partial_cmp(&b.hi)? {
            Ordering::Equal => self.lo.partial_cmp(&b.lo),
            ord => Some(ord),
        }
    }
}

// ---------------------------------------------------------------------------
// Reference SVD: one-sided (Hestenes) Jacobi on the columns, in double-double.
// ---------------------------------------------------------------------------

/// 2^k exactly, for -1022 <= k <= 1023.
fn pow2(k: i32) -> f64 {
    assert!((-1022..=1023).contains(&k));
    f64::from_bits(((1023 + k) as u64) << 52)
}

/// `x·2^k` exactly (unless the result leaves the normal range), in two
/// steps so that each factor is representable.
fn scale_pow2(x: f64, k: i32) -> f64 {
    let k1 = k / 2;
    x * pow2(k1) * pow2(k - k1)
}

fn dot(a: &[Dd; 3], b: &[Dd; 3]) -> Dd {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// Stop rotating the pair (p, q) once `|w_p·w_q| <= JACOBI_TOL·|w_p|·|w_q|`:
/// columns that far from orthogonal move each singular value by about
/// `JACOBI_TOL` relative (Demmel-Veselić), below the rounding floor.
const JACOBI_TOL: f64 = 1e-30;

/// Singular values of `m` (descending), computed from the f64 entries exactly
/// as given. Each Jacobi rotation has a backward error of ~2^-106·|M|, so
/// `s_k` is good to ~1e-31·s_1/s_k relative (the largest to ~1e-31, the
/// smallest at kappa = 1e-8 to ~1e-23): see [`ref_tol`].
fn reference_singular_values(m: &Matrix3<f64>) -> [Dd; 3] {
    let (s, e) = scaled_singular_values(m);
    s.map(|x| Dd {
        hi: scale_pow2(x.hi, e),
        lo: scale_pow2(x.lo, e),
    })
}

/// The singular values of `m·2^-e` and `e`, for the exponent `e` that brings
/// the largest entry of `m` to [1, 2). Scaling by a power of two is exact and
/// changes kappa not at all; it keeps the double-double products (and their
/// low parts, ~1e-32 of the high parts) away from overflow and underflow,
/// which matters for entries near 1e±300.
fn scaled_singular_values(m: &Matrix3<f64>) -> ([Dd; 3], i32) {
    assert!(m.iter().all(|v| v.is_finite()), "non-finite matrix {m}");
    let big = m.iter().fold(0.0f64, |a, v| a.max(v.abs()));
    if big == 0.0 {
        return ([Dd::ZERO; 3], 0);
    }
    let e = big.log2().floor() as i32;
    // Columns w[j][i] = m[(i, j)] · 2^-e, exact.
    let mut w: [[Dd; 3]; 3] = std::array::from_fn(|j| std::array::from_fn(|i| Dd::new(scale_pow2(m[(i, j)], -e))));
    let mut converged = false;
    for _sweep in 0..64 {
        let mut rotated = false;
        for (p, q) in [(0, 1), (0, 2), (1, 2)] {
            let alpha = dot(&w[p], &w[p]);
            let beta = dot(&w[q], &w[q]);
            let gamma = dot(&w[p], &w[q]);
            if gamma.hi == 0.0 || gamma.abs() <= (alpha * beta).sqrt() * Dd::new(JACOBI_TOL) {
                continue;
            }
            rotated = true;
            // Rotate columns p, q by [[c, s], [-s, c]] so that they become
            // orthogonal: t = tan of the angle, the smaller root of
            // t² + 2·zeta·t - 1 = 0.
            let zeta = (beta - alpha) / (gamma * Dd::new(2.0));
            let root = (Dd::ONE + zeta * zeta).sqrt();
            let t = if zeta.hi >= 0.0 {
                Dd::ONE / (zeta + root)
            } else {
                -(Dd::ONE / (root - zeta))
            };
            let c = Dd::ONE / (Dd::ONE + t * t).sqrt();
            let s = c * t;
            let [wp, wq] = w.get_disjoint_mut([p, q]).unwrap();
            for (x, y) in wp.iter_mut().zip(wq.iter_mut()) {
                (*x, *y) = (c * *x - s * *y, s * *x + c * *y);
            }
        }
        if !rotated {
            converged = true;
            break;
        }
    }
    assert!(converged, "reference Jacobi SVD did not converge on {m}");
    let mut s = w.map(|col| dot(&col, &col).sqrt());
    s.sort_by(|a, b| b.partial_cmp(a).unwrap());
    (s, e)
}

/// Relative accuracy of the reference for a value `ratio` times s_1
/// (a singular value s_k with ratio = s_k/s_1, or kappa itself): the
/// backward error 2^-106·|M| of the double-double Jacobi, with a 10x margin.
fn ref_tol(ratio: f64) -> f64 {
    1e-30 + 1e-31 / ratio
}

/// Reference kappa `s_min/s_max` in double-double.
fn kappa_ref(m: &Matrix3<f64>) -> Dd {
    let (s, _) = scaled_singular_values(m);
    if s[0].hi == 0.0 { Dd::ZERO } else { s[2] / s[0] }
}

/// `|x - reference| / reference`, evaluated in double-double.
fn rel_err(x: f64, reference: Dd) -> f64 {
    ((Dd::new(x) - reference) / reference).abs().f64()
}

/// The nine entries, each printed exactly (shortest round-trip `{:e}`).
fn entries(m: &Matrix3<f64>) -> String {
    let row = |i: usize| format!("[{:e}, {:e}, {:e}]", m[(i, 0)], m[(i, 1)], m[(i, 2)]);
    format!("[{}, {}, {}]", row(0), row(1), row(2))
}

// ---------------------------------------------------------------------------
// Seeded RNG (SplitMix64) and test-matrix builders.
// ---------------------------------------------------------------------------

struct Rng(u64);

impl Rng {
    fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in [0, 1).
    fn uniform(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }

    fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.uniform()
    }

    fn log_uniform(&mut self, lo: f64, hi: f64) -> f64 {
        self.range(lo.ln(), hi.ln()).exp().clamp(lo, hi)
    }

    /// Standard normal (Box-Muller).
    fn normal(&mut self) -> f64 {
        let u1 = 1.0 - self.uniform();
        let u2 = self.uniform();
        (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
    }

    fn unit3(&mut self) -> Vector3<f64> {
        loop {
            let v = Vector3::new(self.normal(), self.normal(), self.normal());
            if v.norm() > 1e-3 {
                return v.normalize();
            }
        }
    }

    /// A random orthogonal matrix (uniform rotation from a unit quaternion,
    /// times a reflection half of the time).
    fn orthogonal(&mut self) -> Matrix3<f64> {
        let (a, b, c, d) = loop {
            let q = [self.normal(), self.normal(), self.normal(), self.normal()];
            let n = q.iter().map(|v| v * v).sum::<f64>().sqrt();
            if n > 1e-3 {
                break (q[0] / n, q[1] / n, q[2] / n, q[3] / n);
            }
        };
        let r = Matrix3::new(
            a * a + b * b - c * c - d * d,
            2.0 * (b * c - a * d),
            2.0 * (b * d + a * c),
            2.0 * (b * c + a * d),
            a * a - b * b + c * c - d * d,
            2.0 * (c * d - a * b),
            2.0 * (b * d - a * c),
            2.0 * (c * d + a * b),
            a * a - b * b - c * c + d * d,
        );
        if self.uniform() < 0.5 {
            r * Matrix3::from_diagonal(&Vector3::new(1.0, 1.0, -1.0))
        } else {
            r
        }
    }

    /// `U·diag(s)·Vᵀ` in f64 with random orthogonal U, V (the f64 product is
    /// *not* exactly of spectrum `s`; only the reference of the result counts).
    fn usv(&mut self, s: [f64; 3]) -> Matrix3<f64> {
        let u = self.orthogonal();
        let v = self.orthogonal();
        u * Matrix3::from_diagonal(&Vector3::from(s)) * v.transpose()
    }
}

/// Integer matrices `d·Q` with Q rational orthogonal, and their denominators d.
fn integer_orthogonals() -> Vec<([[i64; 3]; 3], i64)> {
    let q1 = [[1, 2, 2], [2, 1, -2], [2, -2, 1]]; // /3
    let q2 = [[2, 3, 6], [3, -6, 2], [6, 2, -3]]; // /7
    let q3 = [[3, 4, 0], [-4, 3, 0], [0, 0, 5]]; // /5
    let perm = [[0, 1, 0], [0, 0, -1], [1, 0, 0]]; // /1
    let mul = |a: [[i64; 3]; 3], b: [[i64; 3]; 3]| -> [[i64; 3]; 3] {
        std::array::from_fn(|i| std::array::from_fn(|j| (0..3).map(|k| a[i][k] * b[k][j]).sum()))
    };
    vec![
        (q1, 3),
        (q2, 7),
        (q3, 5),
        (perm, 1),
        (mul(q1, q2), 21),
        (mul(q2, q3), 35),
        (mul(q3, q1), 15),
    ]
}

/// `Ũ·diag(2^-e)·Ṽᵀ` for integer `Ũ = du·U`, `Ṽ = dv·V` (U, V orthogonal),
/// formed exactly in integers: its singular values are exactly
/// `du·dv·2^-e_k`, so kappa is exactly `2^-(max e - min e)`.
fn exact_dense(u: &[[i64; 3]; 3], v: &[[i64; 3]; 3], e: [u32; 3]) -> Matrix3<f64> {
    let top = *e.iter().max().unwrap();
    Matrix3::from_fn(|i, j| {
        let n: i64 = (0..3).map(|k| (u[i][k] * v[j][k]) << (top - e[k])).sum();
        assert!(n.unsigned_abs() < 1 << 53, "entry not exact in f64");
        scale_pow2(n as f64, -(top as i32))
    })
}

// ---------------------------------------------------------------------------
// Measurement.
// ---------------------------------------------------------------------------

/// One library evaluation: the f64 matrix passed, what the library returned,
/// and the reference kappa of that matrix.
#[derive(Clone, Debug)]
struct Sample {
    m: Matrix3<f64>,
    lib: f64,
    kref: Dd,
    err: f64,
}

impl Sample {
    fn new(m: Matrix3<f64>, lib: f64) -> Sample {
        let kref = kappa_ref(&m);
        Sample {
            m,
            lib,
            kref,
            err: rel_err(lib, kref),
        }
    }

    fn of(m: Matrix3<f64>) -> Sample {
        Sample::new(m, kappa(&m))
    }

    fn describe(&self) -> String {
        format!(
            "matrix = {}\n  library kappa = {:e}\n  reference kappa = {:e} (+ {:e})\n  relative error = {:.3e} \
             = {:.1} eps = {:.2} eps/kappa",
            entries(&self.m),
            self.lib,
            self.kref.hi,
            self.kref.lo,
            self.err,
            self.err / f64::EPSILON,
            self.err * self.kref.f64() / f64::EPSILON
        )
    }
}

struct Family {
    name: &'static str,
    samples: Vec<Sample>,
}

impl Family {
    fn tol(&self, _kappa: f64) -> f64 {
        CLAIM_TOL
    }

    /// The sample with the largest error relative to its tolerance.
    fn worst_above(&self, kappa_min: f64) -> Option<&Sample> {
        self.samples
            .iter()
            .filter(|s| s.kref.f64() >= kappa_min)
            .max_by(|a, b| (a.err / self.tol(a.kref.f64())).total_cmp(&(b.err / self.tol(b.kref.f64()))))
    }

    const HEADER: &str = "family                                             samples | worst relative error in kappa decade \
                          (1e-1,1] ... (1e-8,1e-7] | worst (relative to its tolerance) for kappa >= 1e-8";

    /// One line per family: count, worst error per decade of kappa.
    fn table(&self) -> String {
        let mut out = format!("{:<50} n={:>5} |", self.name, self.samples.len());
        for dec in 0..8 {
            let (hi, lo) = (10f64.powi(-dec), 10f64.powi(-dec - 1));
            let w = self
                .samples
                .iter()
                .filter(|s| {
                    let k = s.kref.f64();
                    k > lo && k <= hi
                })
                .map(|s| s.err)
                .fold(f64::NAN, f64::max);
            out += &format!(" {w:8.1e}");
        }
        if let Some(w) = self.worst_above(CLAIM_KAPPA) {
            out += &format!(
                " | {:.2e} = {:.1} eps at kappa {:.2e} ({:.2} eps/kappa)",
                w.err,
                w.err / f64::EPSILON,
                w.kref.f64(),
                w.err * w.kref.f64() / f64::EPSILON
            );
        }
        out
    }

    fn check(&self) {
        println!("{}\n{}", Family::HEADER, self.table());
        let n_claim = self.samples.iter().filter(|s| s.kref.f64() >= CLAIM_KAPPA).count();
        assert!(
            n_claim >= 10,
            "{}: only {n_claim} samples with kappa >= {CLAIM_KAPPA:e}",
            self.name
        );
        let hard = self.samples.iter().filter(|s| s.kref.f64() >= HARD_KAPPA);
        if let Some(w) = hard.max_by(|a, b| a.err.total_cmp(&b.err)) {
            assert!(
                w.err <= HARD_TOL,
                "{}: HARD requirement (rel. error <= {HARD_TOL:e} for kappa >= {HARD_KAPPA:e}) violated\n  {}",
                self.name,
                w.describe()
            );
        }
        let w = self.worst_above(CLAIM_KAPPA).unwrap();
        let bad = self
            .samples
            .iter()
            .filter(|s| s.kref.f64() >= CLAIM_KAPPA && s.err > self.tol(s.kref.f64()))
            .count();
        assert!(
            w.err <= self.tol(w.kref.f64()),
            "{}: documented claim (rel. error <= {:e} for kappa >= {CLAIM_KAPPA:e}) violated by {bad} of \
             {n_claim} samples; worst:\n  {}",
            self.name,
            self.tol(w.kref.f64()),
            w.describe()
        );
    }
}

fn families() -> &'static Vec<Family> {
    static F: OnceLock<Vec<Family>> = OnceLock::new();
    F.get_or_init(build_families)
}

fn family(name: &str) -> &'static Family {
    families().iter().find(|f| f.name == name).unwrap()
}

fn build_families() -> Vec<Family> {
    let mut rng = Rng(0x0150_10C1);
    let mut out = Vec::new();
    let mut fam = |name: &'static str, samples: Vec<Sample>| out.push(Family { name, samples });

    // Random spectra: kappa log-uniform in [1e-8, 1], middle value
    // log-uniform in between, overall scale log-uniform in [1e-3, 1e3].
    let v = (0..6000)
        .map(|_| {
            let k = rng.log_uniform(CLAIM_KAPPA, 1.0);
            let s2 = rng.log_uniform(k, 1.0);
            let c = rng.log_uniform(1e-3, 1e3);
            Sample::of(rng.usv([c, c * s2, c * k]))
        })
        .collect();
    fam("random log-uniform", v);

    let v = (0..2000)
        .map(|_| {
            let k = rng.log_uniform(CLAIM_KAPPA, 1.0);
            Sample::of(rng.usv([1.0, 1.0, k]))
        })
        .collect();
    fam("double top s1 = s2 > s3", v);

    let v = (0..2000)
        .map(|_| {
            let k = rng.log_uniform(CLAIM_KAPPA, 1.0);
            Sample::of(rng.usv([1.0, k, k]))
        })
        .collect();
    fam("double bottom s1 > s2 = s3", v);

    let mut v = Vec::new();
    for s in [
        [1.0, 1.0, 1.0],
        [1.0, 1.0, 1.0 - 1e-12],
        [1.0, 1.0 - 1e-12, 1.0 - 1e-12],
        [1.0, 1.0 - 1e-12, 1.0 - 2e-12],
        [1.0, 1.0 - 1e-15, 1.0 - 1e-15],
        [1.0, 1.0, 1.0 - 1e-15],
        [1.0, 1.0 - 1e-9, 1.0 - 2e-9],
        [1.0, 1.0 - 1e-6, 1.0 - 1e-6],
        [1.0, 1.0 - 1e-4, 1.0 - 3e-4],
    ] {
        for _ in 0..100 {
            v.push(Sample::of(rng.usv(s)));
        }
    }
    // Exactly isotropic matrices (kappa = 1 exactly): scaled rotations.
    for _ in 0..100 {
        let m = rng.orthogonal() * pow2(rng.range(-20.0, 20.0) as i32);
        v.push(Sample::of(m));
    }
    fam("triple / isotropic s1 ~ s2 ~ s3", v);

    // s2 = s1(1 - g) with g log-uniform over [1e-16, 0.1]: sweeps across the
    // trigonometric/Jacobi switch of lambda_max_sym, plus g = 1e-9 exactly.
    let v = (0..3000)
        .map(|i| {
            let g = if i % 3 == 0 { 1e-9 } else { rng.log_uniform(1e-16, 0.1) };
            let k = rng.log_uniform(CLAIM_KAPPA, 1.0 - g);
            Sample::of(rng.usv([1.0, 1.0 - g, k]))
        })
        .collect();
    fam("nearly double top s2 = s1(1 - g)", v);

    // The same for adj M: its top pair s1·s2, s1·s3 nearly coincide.
    let v = (0..2000)
        .map(|_| {
            let g = rng.log_uniform(1e-16, 0.1);
            let k = rng.log_uniform(CLAIM_KAPPA, 0.5);
            Sample::of(rng.usv([1.0, k * (1.0 + g), k]))
        })
        .collect();
    fam("nearly double bottom s2 = s3(1 + g)", v);

    let v = (0..2000)
        .map(|i| {
            let s2 = if i % 2 == 0 { 1e-4 } else { rng.log_uniform(1e-6, 1e-3) };
            let k = rng.log_uniform(CLAIM_KAPPA, s2);
            Sample::of(rng.usv([1.0, s2, k]))
        })
        .collect();
    fam("corank-2-ish s2/s1 ~ 1e-4, s3 < s2", v);

    let v = (0..2000)
        .map(|i| {
            let c = [1.234_567e-150, 9.876_543e149, 3.3e-300, 2.2e300][i % 4] * rng.range(1.0, 2.0);
            let k = rng.log_uniform(CLAIM_KAPPA, 1.0);
            let s2 = rng.log_uniform(k, 1.0);
            Sample::of(rng.usv([1.0, s2, k]) * c)
        })
        .collect();
    fam("widely scaled (entries ~1e±150, ~1e±300)", v);

    let mut v = Vec::new();
    let orth = integer_orthogonals();
    for (iu, (u, _)) in orth.iter().enumerate() {
        for (v_mat, _) in &orth[iu..] {
            for top in [0u32, 1, 3, 7, 10, 13, 17, 20, 23, 26] {
                for e in [[0, 0, top], [0, top, top], [0, top / 2, top], [top, 0, top / 3]] {
                    v.push(Sample::of(exact_dense(u, v_mat, e)));
                }
            }
        }
    }
    fam("exact dense (integer, kappa = 2^-k)", v);

    // The mechanism.
    let mech = mechanism_samples(&mut rng);
    for (name, samples) in mech {
        fam(name, samples);
    }
    out
}

fn jacobians(d: &Design, pose: Pose, mode: WorkingMode) -> Option<Jacobians> {
    d.inverse(pose, mode).ok().map(|q| Jacobians::new(&q, d.char_len()))
}

fn lerp(a: Pose, b: Pose, t: f64) -> Pose {
    Pose::new(
        a.x + t * (b.x - a.x),
        a.y + t * (b.y - a.y),
        a.theta + t * (b.theta - a.theta),
    )
}

fn offset(p: Pose, dir: Vector3<f64>, delta: f64) -> Pose {
    Pose::new(p.x + delta * dir.x, p.y + delta * dir.y, p.theta + delta * dir.z)
}

/// A random pose with P in the square of half-side d.scale()/2 (the
/// reachable region lies well inside it).
fn random_pose(rng: &mut Rng, d: &Design) -> Pose {
    let h = 0.5 * d.scale();
    Pose::new(
        rng.range(-h, h),
        rng.range(-h, h),
        rng.range(-std::f64::consts::PI, std::f64::consts::PI),
    )
}

/// Appends to `par` postures near parallel singularities of `d` (det A = 0,
/// bisection on det A along a segment, then random offsets from the point
/// found) and to `ser` postures near serial ones (some m_i = 0).
fn singular_neighbourhoods(rng: &mut Rng, d: &Design, par: &mut Vec<Jacobians>, ser: &mut Vec<Jacobians>) {
    let mut found = 0;
    let mut tries = 0;
    while found < 24 && tries < 100_000 {
        tries += 1;
        let mode = WorkingMode::new(1 + (rng.next_u64() % 8) as i64).unwrap();
        let p0 = random_pose(rng, d);
        let p1 = offset(p0, rng.unit3(), 0.5);
        let (Some(j0), Some(j1)) = (jacobians(d, p0, mode), jacobians(d, p1, mode)) else {
            continue;
        };
        if j0.det_a().signum() == j1.det_a().signum() {
            continue;
        }
        let pos = j0.det_a() > 0.0;
        let (mut lo, mut hi) = (0.0, 1.0);
        let mut trail = Vec::new();
        let mut ok = true;
        for _ in 0..60 {
            let t = 0.5 * (lo + hi);
            let Some(j) = jacobians(d, lerp(p0, p1, t), mode) else {
                ok = false;
                break;
            };
            trail.push(j);
            if (j.det_a() > 0.0) == pos {
                lo = t;
            } else {
                hi = t;
            }
        }
        if !ok {
            continue;
        }
        found += 1;
        par.extend(trail);
        let star = lerp(p0, p1, lo);
        for _ in 0..40 {
            let delta = rng.log_uniform(1e-10, 1e-1);
            if let Some(j) = jacobians(d, offset(star, rng.unit3(), delta), mode) {
                par.push(j);
            }
        }
    }
    assert!(found >= 12, "found only {found} parallel singularities");

    let mut found = 0;
    let mut tries = 0;
    while found < 24 && tries < 100_000 {
        tries += 1;
        let mode = WorkingMode::new(1 + (rng.next_u64() % 8) as i64).unwrap();
        let p0 = random_pose(rng, d);
        let p1 = offset(p0, rng.unit3(), 1.0);
        if jacobians(d, p0, mode).is_none() || jacobians(d, p1, mode).is_some() {
            continue;
        }
        let (mut lo, mut hi) = (0.0, 1.0);
        for _ in 0..60 {
            let t = 0.5 * (lo + hi);
            if jacobians(d, lerp(p0, p1, t), mode).is_some() {
                lo = t;
            } else {
                hi = t;
            }
        }
        let star = lerp(p0, p1, lo);
        let j = jacobians(d, star, mode).unwrap();
        if j.diag_b.iter().fold(f64::INFINITY, |a, m| a.min(m.abs())) > 1e-6 {
            continue;
        }
        found += 1;
        ser.push(j);
        for _ in 0..60 {
            let delta = rng.log_uniform(1e-17, 1e-1);
            if let Some(j) = jacobians(d, offset(star, rng.unit3(), delta), mode) {
                ser.push(j);
            }
        }
    }
    assert!(found >= 12, "found only {found} serial singularities");
}

/// Abar and Kbar samples near parallel singularities (det A = 0, found by
/// bisection on det A along a segment) and near serial ones (some m_i = 0,
/// found by bisection between a reachable and an unreachable pose), on the
/// design of the brief (r, l, d) = (1, 2, 1) and on one whose lengths are
/// not powers of two, so that no scaling inside the library is exact by luck.
fn mechanism_samples(rng: &mut Rng) -> Vec<(&'static str, Vec<Sample>)> {
    let mut par: Vec<Jacobians> = Vec::new();
    let mut ser: Vec<Jacobians> = Vec::new();
    for d in [Design::new(1.0, 2.0, 1.0).unwrap(), Design::new(0.7, 1.3, 0.9).unwrap()] {
        singular_neighbourhoods(rng, &d, &mut par, &mut ser);
    }

    // kappa_a / kappa_k one at a time, and kappas() (which evaluates both in
    // one lock-step call), against the reference of abar() / kbar().
    let abar = |js: &[Jacobians]| js.iter().map(|j| Sample::new(j.abar(), j.kappa_a())).collect();
    let abar_pair = |js: &[Jacobians]| js.iter().map(|j| Sample::new(j.abar(), j.kappas()[0])).collect();
    let kbar_k = |js: &[Jacobians]| {
        js.iter()
            .filter_map(|j| j.kbar().map(|k| Sample::new(k, j.kappa_k())))
            .collect()
    };
    let kbar_pair = |js: &[Jacobians]| {
        js.iter()
            .filter_map(|j| j.kbar().map(|k| Sample::new(k, j.kappas()[2])))
            .collect()
    };
    let kbar_direct = |js: &[Jacobians]| js.iter().filter_map(|j| j.kbar().map(Sample::of)).collect();
    vec![
        ("mech parallel: kappa_a vs ref(abar)", abar(&par)),
        ("mech parallel: kappas()[0] vs ref(abar)", abar_pair(&par)),
        ("mech parallel: kappa(kbar) vs ref(kbar)", kbar_direct(&par)),
        ("mech parallel: kappa_k vs ref(kbar)", kbar_k(&par)),
        ("mech parallel: kappas()[2] = kappa_k vs ref(kbar)", kbar_pair(&par)),
        ("mech serial: kappa_a vs ref(abar)", abar(&ser)),
        ("mech serial: kappas()[0] vs ref(abar)", abar_pair(&ser)),
        ("mech serial: kappa(kbar) vs ref(kbar)", kbar_direct(&ser)),
        ("mech serial: kappa_k vs ref(kbar)", kbar_k(&ser)),
        ("mech serial: kappas()[2] = kappa_k vs ref(kbar)", kbar_pair(&ser)),
    ]
}

// ---------------------------------------------------------------------------
// The yardstick first.
// ---------------------------------------------------------------------------

fn assert_dd_close(got: Dd, want: Dd, tol: f64, what: &str) {
    let err = if want.hi == 0.0 {
        got.abs().f64()
    } else {
        ((got - want) / want).abs().f64()
    };
    assert!(err <= tol, "{what}: got {got:?}, want {want:?}, rel. err {err:e}");
}

#[test]
fn reference_double_double_arithmetic() {
    // 1/3·3 = 1, sqrt(2)² = 2, to ~1e-32.
    let third = Dd::ONE / Dd::new(3.0);
    assert_dd_close(third * Dd::new(3.0), Dd::ONE, 1e-31, "1/3·3");
    let r2 = Dd::new(2.0).sqrt();
    assert_dd_close(r2 * r2, Dd::new(2.0), 1e-31, "sqrt(2)²");
    // sqrt(2) = 1.41421356237309504880168872420969807856967...: hi is the
    // f64 nearest, lo = 2^-52-ish tail, checked against the known next digits.
    assert_eq!(r2.hi, std::f64::consts::SQRT_2);
    assert!((r2.lo - (-9.667_293_313_452_913e-17)).abs() < 1e-31, "{r2:?}");
    // Cancellation is exact: (1 + 2^-60) - 1 = 2^-60.
    let x = Dd::ONE + Dd::new(pow2(-60));
    assert_eq!((x - Dd::ONE).f64(), pow2(-60));
    assert!(Dd::new(1.0) + Dd::new(1e-20) > Dd::ONE);
    assert!(Dd::ONE - Dd::new(1e-20) < Dd::ONE);
}

#[test]
fn reference_is_exact_on_signed_permuted_diagonals() {
    let perms = [[0, 1, 2], [0, 2, 1], [1, 0, 2], [1, 2, 0], [2, 0, 1], [2, 1, 0]];
    for d in [
        [2.0, -1e-7, 0.5],
        [1.0, 1.0, 1.0],
        [3.0, 3.0, 1e-9],
        [1e150, 3.1e149, 7e141],
        [1e-150, -2e-151, 1.5e-158],
        [0.1, 0.7, 0.3],
    ] {
        let mut sorted = d.map(f64::abs);
        sorted.sort_by(|a, b| b.total_cmp(a));
        for p in perms {
            for signs in 0..8 {
                let m = Matrix3::from_fn(|i, j| {
                    if p[i] == j {
                        let sgn = if signs >> i & 1 == 1 { -1.0 } else { 1.0 };
                        sgn * d[i]
                    } else {
                        0.0
                    }
                });
                let s = reference_singular_values(&m);
                for (got, want) in s.iter().zip(sorted) {
                    // No rotation happens: exact up to the final square root.
                    assert_dd_close(*got, Dd::new(want), 1e-31, "diagonal singular value");
                }
                assert_dd_close(
                    kappa_ref(&m),
                    Dd::new(sorted[2]) / Dd::new(sorted[0]),
                    1e-31,
                    "diagonal kappa",
                );
            }
        }
    }
}

#[test]
fn reference_matches_closed_forms() {
    // [[1, 1], [0, 1]] ⊕ [t]: singular values phi, 1/phi (phi the golden
    // ratio) and |t|; with t = 1, kappa = 1/phi² = (3 - sqrt 5)/2.
    let sqrt5 = Dd::new(5.0).sqrt();
    let phi = (Dd::ONE + sqrt5) / Dd::new(2.0);
    for t in [1.0, 0.25, 3.0, -1e-5] {
        let m = Matrix3::new(1.0, 1.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, t);
        let mut want = [phi, Dd::ONE / phi, Dd::new(t).abs()];
        want.sort_by(|a, b| b.partial_cmp(a).unwrap());
        let s = reference_singular_values(&m);
        for (got, want) in s.iter().zip(&want) {
            let tol = ref_tol((*want / s[0]).f64());
            assert_dd_close(*got, *want, tol, "golden-ratio singular value");
        }
    }
    let m = Matrix3::new(1.0, 1.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0);
    assert_dd_close(kappa_ref(&m), (Dd::new(3.0) - sqrt5) / Dd::new(2.0), 1e-30, "1/phi²");

    // Dense integer matrices Ũ·diag(2^-e)·Ṽᵀ: singular values exactly
    // du·dv·2^-e_k, whatever the multiplicities.
    let orth = integer_orthogonals();
    for (u, du) in &orth {
        for (v, dv) in &orth {
            for e in [[0, 0, 0], [0, 0, 26], [0, 26, 26], [0, 9, 26], [5, 0, 30], [0, 1, 2]] {
                let m = exact_dense(u, v, e);
                let s = reference_singular_values(&m);
                let mut want = e.map(|k| Dd::new((du * dv) as f64 * pow2(-(k as i32))));
                want.sort_by(|a, b| b.partial_cmp(a).unwrap());
                for (got, want) in s.iter().zip(&want) {
                    let tol = ref_tol((*want / s[0]).f64());
                    assert_dd_close(*got, *want, tol, "exact dense singular value");
                }
                let top = *e.iter().max().unwrap() - *e.iter().min().unwrap();
                let k = pow2(-(top as i32));
                assert_dd_close(kappa_ref(&m), Dd::new(k), ref_tol(k), "exact dense kappa");
            }
        }
    }
}

/// det M in double-double by the Leibniz formula (each triple product has a
/// relative error ~1e-32, so the absolute error is ~1e-32·max|m|³).
fn det_dd(m: &Matrix3<f64>) -> Dd {
    let e = |i: usize, j: usize| Dd::new(m[(i, j)]);
    let t = |a: (usize, usize), b: (usize, usize), c: (usize, usize)| e(a.0, a.1) * e(b.0, b.1) * e(c.0, c.1);
    t((0, 0), (1, 1), (2, 2)) + t((0, 1), (1, 2), (2, 0)) + t((0, 2), (1, 0), (2, 1))
        - t((0, 2), (1, 1), (2, 0))
        - t((0, 0), (1, 2), (2, 1))
        - t((0, 1), (1, 0), (2, 2))
}

#[test]
fn reference_is_self_consistent_on_random_matrices() {
    // On the families below: s1²+s2²+s3² = |M|_F², s1·s2·s3 = |det M|, the
    // reference of Mᵀ (a different Jacobi run) agrees, and s1 agrees with
    // nalgebra's f64 SVD (sigma_max is well conditioned).
    let mut rng = Rng(0xDD);
    for i in 0..1500 {
        let k = rng.log_uniform(1e-10, 1.0);
        let s = match i % 3 {
            0 => [1.0, rng.log_uniform(k, 1.0), k],
            1 => [1.0, 1.0, k],
            _ => [1.0, k, k],
        };
        let m = rng.usv(s) * rng.log_uniform(1e-5, 1e5);
        let r = reference_singular_values(&m);
        let fro = m.iter().fold(Dd::ZERO, |a, &v| a + two_prod(v, v));
        assert_dd_close(r[0] * r[0] + r[1] * r[1] + r[2] * r[2], fro, 1e-30, "Frobenius");
        let det = det_dd(&m).abs();
        let s1 = r[0].f64();
        let prod = r[0] * r[1] * r[2];
        let err = (prod - det).abs().f64() / (s1 * s1 * s1);
        assert!(err <= 1e-29, "s1·s2·s3 vs det: {err:e} of s1³ for {}", entries(&m));
        let kr = kappa_ref(&m);
        let kt = kappa_ref(&m.transpose());
        assert_dd_close(kt, kr, 2.0 * ref_tol(kr.f64()), "kappa_ref(Mᵀ) vs kappa_ref(M)");
        let s_nalg = m.singular_values().max();
        assert!((s_nalg - s1).abs() <= 1e-14 * s1, "s1 {s1:e} vs nalgebra {s_nalg:e}");
    }
}

// ---------------------------------------------------------------------------
// The library, family by family.
// ---------------------------------------------------------------------------

#[test]
fn claim_random_log_uniform() {
    family("random log-uniform").check();
}

#[test]
fn claim_double_top() {
    family("double top s1 = s2 > s3").check();
}

#[test]
fn claim_double_bottom() {
    family("double bottom s1 > s2 = s3").check();
}

#[test]
fn claim_triple_isotropic() {
    family("triple / isotropic s1 ~ s2 ~ s3").check();
}

#[test]
fn claim_nearly_double_top() {
    family("nearly double top s2 = s1(1 - g)").check();
}

#[test]
fn claim_nearly_double_bottom() {
    family("nearly double bottom s2 = s3(1 + g)").check();
}

#[test]
fn claim_corank_two_ish() {
    family("corank-2-ish s2/s1 ~ 1e-4, s3 < s2").check();
}

#[test]
fn claim_widely_scaled() {
    family("widely scaled (entries ~1e±150, ~1e±300)").check();
}

#[test]
fn claim_exact_dense() {
    family("exact dense (integer, kappa = 2^-k)").check();
}

#[test]
fn claim_mechanism_parallel_abar() {
    family("mech parallel: kappa_a vs ref(abar)").check();
    family("mech parallel: kappas()[0] vs ref(abar)").check();
}

#[test]
fn claim_mechanism_parallel_kbar() {
    family("mech parallel: kappa(kbar) vs ref(kbar)").check();
    family("mech parallel: kappa_k vs ref(kbar)").check();
    family("mech parallel: kappas()[2] = kappa_k vs ref(kbar)").check();
}

#[test]
fn claim_mechanism_serial_abar() {
    family("mech serial: kappa_a vs ref(abar)").check();
    family("mech serial: kappas()[0] vs ref(abar)").check();
}

#[test]
fn claim_mechanism_serial_kbar() {
    family("mech serial: kappa(kbar) vs ref(kbar)").check();
    family("mech serial: kappa_k vs ref(kbar)").check();
    family("mech serial: kappas()[2] = kappa_k vs ref(kbar)").check();
}

#[test]
fn print_all_families() {
    println!("{}", Family::HEADER);
    for f in families() {
        println!("{}", f.table());
    }
}

#[test]
fn kappa_is_exactly_invariant_under_power_of_two_scaling() {
    let mut rng = Rng(7);
    for _ in 0..200 {
        let k = rng.log_uniform(CLAIM_KAPPA, 1.0);
        let s2 = rng.log_uniform(k, 1.0);
        let m = rng.usv([1.0, s2, k]);
        let base = kappa(&m);
        for e in [-1000, -500, -150, -1, 1, 150, 500, 1000] {
            assert_eq!(
                kappa(&(m * pow2(e))).to_bits(),
                base.to_bits(),
                "2^{e} · {}",
                entries(&m)
            );
        }
    }
}

#[test]
fn naive_gram_eigenvalue_method_fails_at_kappa_1e6() {
    // Dense, exactly known: kappa = 2^-20 ~ 9.5e-7 exactly.
    let orth = integer_orthogonals();
    let m = exact_dense(&orth[4].0, &orth[5].0, [0, 10, 20]);
    let want = Dd::new(pow2(-20));
    assert_dd_close(kappa_ref(&m), want, ref_tol(want.f64()), "reference at 2^-20");

    // The textbook route: sqrt(lambda_min / lambda_max) of MᵀM. lambda_min
    // ~ 1e-12·lambda_max carries an absolute error ~eps·lambda_max.
    let eig = SymmetricEigen::new(m.transpose() * m).eigenvalues;
    let naive = (eig.min().max(0.0) / eig.max()).sqrt();
    let naive_err = rel_err(naive, want);
    let lib_err = rel_err(kappa(&m), want);
    println!("kappa = 2^-20: naive rel. error {naive_err:.3e}, library {lib_err:.3e}");
    assert!(
        naive_err > 1e-6,
        "the naive method was unexpectedly accurate ({naive_err:e}) on {}",
        entries(&m)
    );
    assert!(lib_err <= HARD_TOL, "library rel. error {lib_err:e} on {}", entries(&m));
}
