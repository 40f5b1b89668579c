//! The Jacobian matrices A, B and their normalised forms (`docs/model.md`,
//! "Jacobian matrices"; the paper's eqs. 5a-b and §3).
//!
//! Twist `t = (xdot, ydot, thetadot)`, joint rates `rhodot`: `A·t = B·rhodot`,
//! row i of A is `[l_iᵀ, -k_i]` with `k_i = l_iᵀ·E·(p - b_i)`, and
//! `B = diag(m_i)`. `Abar` divides A's third column by L; `Kbar = B⁻¹·Abar`
//! maps the normalised twist `(xdot, ydot, L·thetadot)` to `rhodot`;
//! physical `K = B⁻¹·A` and `J = K⁻¹`.

use crate::kinematics::conditioning::{inverse_power_of_two, kappa_diag, kappa_rows, kappa_unit};

use crate::cpu::{Isa, multiversion};
use crate::kinematics::design::Design;
use crate::kinematics::geometry::{Pose, cross, from_rows};
use crate::kinematics::ik::Posture;
use crate::kinematics::mode::WorkingMode;
use nalgebra::{Matrix3, Vector3};

type Rows2 = ([[f64; 3]; 3], Option<[[f64; 3]; 3]>);

/// Kappa at or below which a matrix is flagged singular. Near a parallel
/// singularity kappa(Abar) falls linearly with the distance, so 1e-9 flags
/// poses within ~1e-9 of the mechanism's size of the locus.
pub const SINGULAR_KAPPA: f64 = 1e-9;

/// The Jacobian matrices at one posture.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Jacobians {
    /// Rows `[l_ix, l_iy, -k_i]`: A (m, m, m²).
    pub a_rows: [[f64; 3]; 3],
    /// Diagonal of B: b_i (`m_i` for a 3-PRR, m; 1 for a 3-RPR).
    pub diag_b: [f64; 3],
    /// Characteristic length L (m).
    pub char_len: f64,
}

impl Jacobians {
    /// A, B at `q` with characteristic length `char_len` (m).
    #[inline]
    pub fn new(q: &Posture, char_len: f64) -> Jacobians {
        let p = q.pose.p();
        Jacobians {
            a_rows: [
                a_row(q.l[0], p, q.b[0]),
                a_row(q.l[1], p, q.b[1]),
                a_row(q.l[2], p, q.b[2]),
            ],
            diag_b: q.diag_b,
            char_len,
        }
    }

    /// `k_i = l_iᵀ·E·(p - b_i)` (m²).
    pub fn k(&self) -> [f64; 3] {
        self.a_rows.map(|r| -r[2])
    }

    /// A (direct-kinematics matrix).
    pub fn a(&self) -> Matrix3<f64> {
        from_rows(&self.a_rows)
    }

    /// B = diag(m_i).
    pub fn b(&self) -> Matrix3<f64> {
        Matrix3::from_diagonal(&Vector3::from(self.diag_b))
    }

    /// Rows of Abar: A with the third column divided by L (all in m).
    #[inline(always)]
    pub fn abar_rows(&self) -> [[f64; 3]; 3] {
        self.a_rows.map(|r| [r[0], r[1], r[2] / self.char_len])
    }

    /// Abar = A·diag(1, 1, 1/L).
    pub fn abar(&self) -> Matrix3<f64> {
        from_rows(&self.abar_rows())
    }

    /// Kbar = B⁻¹·Abar (dimensionless), None at a serial singularity.
    pub fn kbar(&self) -> Option<Matrix3<f64>> {
        let ab = self.abar_rows();
        self.row_scaled(&ab).map(|r| from_rows(&r))
    }

    /// Physical K = B⁻¹·A (rows: 1, 1, m), None at a serial singularity.
    pub fn k_matrix(&self) -> Option<Matrix3<f64>> {
        self.row_scaled(&self.a_rows).map(|r| from_rows(&r))
    }

    /// Physical J = K⁻¹ = A⁻¹·B, None at a parallel or serial singularity.
    pub fn j_matrix(&self) -> Option<Matrix3<f64>> {
        self.k_matrix()?.try_inverse()
    }

    fn row_scaled(&self, rows: &[[f64; 3]; 3]) -> Option<[[f64; 3]; 3]> {
        if self.diag_b.contains(&0.0) {
            return None;
        }
        Some(std::array::from_fn(|i| rows[i].map(|v| v / self.diag_b[i])))
    }

    /// det A (m⁴).
    pub fn det_a(&self) -> f64 {
        self.a().determinant()
    }

    /// det B = m_1·m_2·m_3 (m³).
    pub fn det_b(&self) -> f64 {
        self.diag_b[0] * self.diag_b[1] * self.diag_b[2]
    }

    /// kappa(Abar).
    #[inline(always)]
    pub fn kappa_a(&self) -> f64 {
        kappa_rows(&self.abar_rows())
    }

    /// kappa(B) = min|m_i| / max|m_i|.
    #[inline(always)]
    pub fn kappa_b(&self) -> f64 {
        kappa_diag(self.diag_b)
    }

    /// kappa(Kbar); 0 at a serial singularity.
    ///
    /// Rows are scaled by `m_min/m_i` rather than `1/m_i`: the same matrix up
    /// to a factor, so the same kappa, with no overflow as `m_i -> 0`.
    #[inline(always)]
    pub fn kappa_k(&self) -> f64 {
        // A match, not a closure: see `crate::cpu` on what closures lose.
        match self.kbar_scaled_rows() {
            Some(rows) => kappa_rows(&rows),
            None => 0.0,
        }
    }

    /// Rows of Kbar scaled by a power of two; None at a serial singularity.
    #[inline(always)]
    fn kbar_scaled_rows(&self) -> Option<[[f64; 3]; 3]> {
        self.kbar_scaled_rows_of(&self.abar_rows())
    }

    #[inline(always)]
    fn kbar_scaled_rows_of(&self, ab: &[[f64; 3]; 3]) -> Option<[[f64; 3]; 3]> {
        let a = self.diag_b.map(f64::abs);
        let m_min = a[0].min(a[1]).min(a[2]);
        if m_min == 0.0 {
            return None;
        }
        // Kbar = B⁻¹·Abar row by row, times an exact power of two near m_min
        // (entries then at most ~2): `(ab·2^e)/m_i` is exactly `2^e·fl(ab/m_i)`,
        // so this is the f64 matrix `kbar()` returns, scaled, with no
        // overflow as m_min -> 0.
        let s = 1.0 / inverse_power_of_two(m_min);
        let row = |i: usize| {
            [
                ab[i][0] * s / self.diag_b[i],
                ab[i][1] * s / self.diag_b[i],
                ab[i][2] * s / self.diag_b[i],
            ]
        };
        Some([row(0), row(1), row(2)])
    }

    /// The three kappas `[kappa(Abar), kappa(B), kappa(Kbar)]`, with
    /// kappa(Abar) and kappa(Kbar) computed together (about twice as fast as
    /// separately; the same numbers).
    #[inline(always)]
    pub fn kappas(&self) -> [f64; 3] {
        match self.unit_rows() {
            Some((ab, Some(kb))) => {
                let [ka, kk] = kappa_unit::<2, 4>([&ab, &kb]);
                [ka, self.kappa_b(), kk]
            }
            Some((ab, None)) => [kappa_unit::<1, 2>([&ab])[0], self.kappa_b(), 0.0],
            None => [f64::NAN, self.kappa_b(), f64::NAN],
        }
    }

    /// [`Jacobians::kappas`] of two postures at once: twice the work in
    /// lock-step (same numbers as two calls). The map loops' kernel before
    /// [`Jacobians::kappas_many`]; kept as the benchmarks' reference.
    #[inline]
    pub fn kappas_pair(j1: &Jacobians, j2: &Jacobians) -> [[f64; 3]; 2] {
        match (j1.unit_rows(), j2.unit_rows()) {
            (Some((a1, Some(k1))), Some((a2, Some(k2)))) => {
                let [ka1, kk1, ka2, kk2] = kappa_unit::<4, 8>([&a1, &k1, &a2, &k2]);
                [[ka1, j1.kappa_b(), kk1], [ka2, j2.kappa_b(), kk2]]
            }
            _ => [j1.kappas(), j2.kappas()],
        }
    }

    /// The kappas flagged in `which` (`[Abar, B, Kbar]`) of P postures at
    /// once; the others are NaN. `L` must be `2·P`. The postures' Abar (and
    /// Kbar) run in lock-step lanes of one kernel call, each lane the same
    /// operations as [`Jacobians::kappas`]: the same bits, whatever P, and
    /// a matrix not asked for costs nothing. This is the map loops' kernel;
    /// [`Jacobians::kappas_pair`] is the one it replaced, kept as the
    /// benchmarks' reference.
    #[inline(always)]
    pub fn kappas_many<const P: usize, const L: usize>(js: &[Jacobians; P], which: [bool; 3]) -> [[f64; 3]; P] {
        let mut out = [[f64::NAN; 3]; P];
        if which[1] {
            for p in 0..P {
                out[p][1] = js[p].kappa_b();
            }
        }
        let (want_a, want_k) = (which[0], which[2]);
        if !(want_a || want_k) {
            return out;
        }
        // A lane whose matrix is missing (non-finite entries; Kbar at a
        // serial singularity) runs the identity in its place and takes its
        // known answer afterwards: what `kappas` gives it, without taking
        // the other lanes out of the wide kernel.
        const STAND_IN: [[f64; 3]; 3] = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
        let mut ab = [STAND_IN; P];
        let mut kb = [STAND_IN; P];
        let mut has = [(false, false); P];
        for p in 0..P {
            // Kbar's rows (nine divisions) only when Kbar is asked for.
            if let Some(a) = js[p].unit_abar() {
                ab[p] = a;
                has[p].0 = true;
                if let Some(k) = want_k.then(|| js[p].kbar_scaled_rows_of(&a)).flatten() {
                    kb[p] = k;
                    has[p].1 = true;
                }
            }
        }
        if want_a {
            let refs: [&[[f64; 3]; 3]; P] = std::array::from_fn(|p| &ab[p]);
            let k = kappa_unit::<P, L>(refs);
            for p in 0..P {
                out[p][0] = if has[p].0 { k[p] } else { f64::NAN };
            }
        }
        if want_k {
            let refs: [&[[f64; 3]; 3]; P] = std::array::from_fn(|p| &kb[p]);
            let k = kappa_unit::<P, L>(refs);
            for p in 0..P {
                out[p][2] = match has[p] {
                    (true, true) => k[p],
                    (true, false) => 0.0,
                    (false, _) => f64::NAN,
                };
            }
        }
        out
    }

    /// Abar and m_min·Kbar scaled exactly to order one; None if not finite.
    ///
    /// Every entry of Abar (and of m_min·Kbar) is at most l in size
    /// (|l_i| = l, |k_i|/L <= r·l/L); a power of two near 1/l is an exact
    /// scaling that suits the unscaled kernel.
    #[inline(always)]
    fn unit_rows(&self) -> Option<Rows2> {
        let ab = self.unit_abar()?;
        let kb = self.kbar_scaled_rows_of(&ab);
        Some((ab, kb))
    }

    /// The Abar part of [`Jacobians::unit_rows`].
    #[inline(always)]
    fn unit_abar(&self) -> Option<[[f64; 3]; 3]> {
        let a = &self.a_rows;
        // max(|l_x|, |l_y|) of leg 1 is within a factor sqrt(2) of l.
        let l = a[0][0].abs().max(a[0][1].abs());
        let s = inverse_power_of_two(l);
        // (a·s)/L = fl(a/L)·s exactly: the same Abar as `abar_rows`, scaled.
        let cl = self.char_len;
        let ab = [
            [a[0][0] * s, a[0][1] * s, a[0][2] * s / cl],
            [a[1][0] * s, a[1][1] * s, a[1][2] * s / cl],
            [a[2][0] * s, a[2][1] * s, a[2][2] * s / cl],
        ];
        // Loops, not iterator closures, on the hot path (`crate::cpu`).
        let mut finite = l != 0.0;
        for row in &ab {
            for v in row {
                finite &= v.is_finite();
            }
        }
        finite.then_some(ab)
    }

    /// det A = 0 (to [`SINGULAR_KAPPA`] in kappa(Abar)).
    pub fn parallel_singular(&self) -> bool {
        self.kappa_a() <= SINGULAR_KAPPA
    }

    /// Some m_i = 0 (to [`SINGULAR_KAPPA`] in kappa(B)).
    pub fn serial_singular(&self) -> bool {
        self.kappa_b() <= SINGULAR_KAPPA
    }
}

/// Row i of A: `[l_iᵀ, -k_i]`, with `k_i = l_iᵀ E (p - b_i) = -(l_i × (p - b_i))`
/// in 2-D cross notation.
#[inline(always)]
pub(crate) fn a_row(
    l: crate::kinematics::geometry::V2,
    p: crate::kinematics::geometry::V2,
    b: crate::kinematics::geometry::V2,
) -> [f64; 3] {
    [l.x, l.y, cross(l, p - b)]
}

impl Design {
    /// The three kappas `[kappa(Abar), kappa(B), kappa(Kbar)]` of `pose` in
    /// `mode`, None when unreachable: the lean path used by maps and benches
    /// (the same arithmetic as [`Design::inverse`] and [`Jacobians::new`],
    /// so the same bits, without building a [`Posture`]).
    #[inline]
    pub fn kappas(&self, pose: Pose, mode: WorkingMode) -> Option<[f64; 3]> {
        Some(self.jacobians_at(pose, mode)?.kappas())
    }

    /// [`Design::kappas`] of two poses at once (same numbers as two calls,
    /// about 1.5 times the throughput).
    #[inline]
    pub fn kappas_pair(&self, poses: [Pose; 2], mode: WorkingMode) -> [Option<[f64; 3]>; 2] {
        match (self.jacobians_at(poses[0], mode), self.jacobians_at(poses[1], mode)) {
            (Some(j1), Some(j2)) => {
                let [k1, k2] = Jacobians::kappas_pair(&j1, &j2);
                [Some(k1), Some(k2)]
            }
            (j1, j2) => [j1.map(|j| j.kappas()), j2.map(|j| j.kappas())],
        }
    }

    /// [`Design::kappas`] of many poses in one mode, restricted to the
    /// matrices flagged in `which` (`[Abar, B, Kbar]`; the others NaN),
    /// through the kernel of the widest instruction set this CPU runs
    /// ([`crate::cpu`]; the same bits on every one).
    pub fn kappas_batch(&self, poses: &[Pose], mode: WorkingMode, which: [bool; 3]) -> Vec<Option<[f64; 3]>> {
        self.kappas_batch_on(Isa::best(), poses, mode, which)
    }

    /// [`Design::kappas_batch`] compiled for `isa`.
    pub fn kappas_batch_on(
        &self,
        isa: Isa,
        poses: &[Pose],
        mode: WorkingMode,
        which: [bool; 3],
    ) -> Vec<Option<[f64; 3]>> {
        let mut out = Vec::with_capacity(poses.len());
        batch_on(isa, self, poses, mode, which, &mut out);
        out
    }

    /// A and B at `pose` in `mode`, None when unreachable.
    #[inline(always)]
    pub fn jacobians_at(&self, pose: Pose, mode: WorkingMode) -> Option<Jacobians> {
        self.jacobians_pinned(pose, mode, 0.0)
    }

    /// [`Design::jacobians_at`], accepting legs that miss their reach by at
    /// most `pin` (m) as exactly at the limit: for the ends of the reachable
    /// orientation intervals.
    #[inline(always)]
    pub fn jacobians_pinned(&self, pose: Pose, mode: WorkingMode, pin: f64) -> Option<Jacobians> {
        let (b, _, g) = self.legs_at(pose, mode, pin).ok()?;
        let p = pose.p();
        Some(Jacobians {
            a_rows: [a_row(g[0].u, p, b[0]), a_row(g[1].u, p, b[1]), a_row(g[2].u, p, b[2])],
            diag_b: [g[0].b, g[1].b, g[2].b],
            char_len: self.char_len(),
        })
    }
}

multiversion!(fn batch_on => batch(design: &Design, poses: &[Pose], mode: WorkingMode, which: [bool; 3], out: &mut Vec<Option<[f64; 3]>>) -> ());

#[inline(always)]
fn batch<const P: usize, const L: usize>(
    design: &Design,
    poses: &[Pose],
    mode: WorkingMode,
    which: [bool; 3],
    out: &mut Vec<Option<[f64; 3]>>,
) {
    kappas_chunked::<P, L>(design, mode, 0.0, poses.len(), |k| poses[k], which, |v| out.push(v));
}

/// The kappas of `which` at the n poses `pose(0..n)` in `mode` (legs
/// missing their reach by at most `pin` pinned, as in
/// [`Design::jacobians_pinned`]), P per kernel call, handed to `sink` in
/// order (None where unreachable). The chunk logic of the map scans and of
/// [`Design::kappas_batch`]; `pose` and `sink` must be small (a closure's
/// body is compiled for the baseline: `crate::cpu`).
#[allow(clippy::too_many_arguments)]
#[inline(always)]
pub(crate) fn kappas_chunked<const P: usize, const L: usize>(
    design: &Design,
    mode: WorkingMode,
    pin: f64,
    n: usize,
    pose: impl Fn(usize) -> Pose,
    which: [bool; 3],
    mut sink: impl FnMut(Option<[f64; 3]>),
) {
    let mut k0 = 0;
    while k0 < n {
        let len = P.min(n - k0);
        // The lanes past the last pose, and an unreachable pose, take a
        // reachable pose of the chunk: computed, not kept (lanes never mix,
        // so the others' bits do not change).
        // (The padding lanes are not solved again: they take the stand-in.)
        let mut js = [None; P];
        let mut stand_in = None;
        for (p, j) in js.iter_mut().enumerate().take(len) {
            *j = design.jacobians_pinned(pose(k0 + p), mode, pin);
            stand_in = stand_in.or(*j);
        }
        match stand_in {
            Some(s) => {
                let mut ok = [s; P];
                for p in 0..P {
                    if let Some(j) = js[p] {
                        ok[p] = j;
                    }
                }
                let k = Jacobians::kappas_many::<P, L>(&ok, which);
                for p in 0..len {
                    sink(js[p].map(|_| k[p]));
                }
            }
            None => (0..len).for_each(|_| sink(None)),
        }
        k0 += len;
    }
}
