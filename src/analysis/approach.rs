//! Walks towards a singularity: poses on a straight line (at fixed
//! orientation) from a well-conditioned start to a parallel singularity
//! (det A = 0) or to a serial singularity of one leg (m_i = 0), spaced so
//! that kappa(Kbar) falls geometrically.
//!
//! - **Parallel.** The direction (unless given) is the one, among 360
//!   directions of the plane, along which det A first changes sign while
//!   every leg still reaches and every |m_i| is at least l/4 (the det A = 0
//!   curves end on the serial ones, where both kinds would mix); the crossing is bracketed by marching and then
//!   bisected to the last bit. Near it kappa falls linearly with the
//!   distance.
//! - **Serial, leg i.** `m_i = 0` where `|h_i| = l`, and
//!   `h_i = n_i·p - d + r·cos(theta)` is linear in p: moving P along
//!   `sign(h_i)·n_i` reaches it at the distance `l - |h_i|`, in closed form.
//!   Near it kappa falls as the square root of the distance
//!   (`m_i = sqrt(l² - h_i²)`). If det A changes sign on the way (in WM1
//!   the det A = 0 curve surrounds the isotropic pose inside the serial
//!   boundary), the walk starts beyond the last crossing, at the best
//!   kappa(Kbar) on the rest of the line, so that it meets the serial
//!   singularity alone.
//!
//! In both cases the points are the solutions of `kappa(Kbar)(t) = target_j`
//! with `target_j = kappa_0·10^(-j/per_decade)`, found by bisection on the
//! segment between the previous point and the singular end (where kappa is
//! 0), so the list is ordered from the start towards the singularity.

use crate::analysis::optimize::brent_max;
use crate::kinematics::design::{Design, Legs};
use crate::kinematics::error::number;
use crate::kinematics::geometry::{Pose, V2};
use crate::kinematics::mode::WorkingMode;

/// Which singularity to walk towards.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Target {
    /// det A = 0.
    Parallel,
    /// m_i = 0 of leg `leg` (0-based).
    Serial {
        /// The leg, 0-based.
        leg: usize,
    },
}

/// One point of an approach.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ApproachPoint {
    /// The pose.
    pub pose: Pose,
    /// kappa(Kbar) there.
    pub kappa_k: f64,
    /// kappa(Abar) there.
    pub kappa_a: f64,
    /// det A (m³... in the units of A's rows: m, m, m²).
    pub det_a: f64,
    /// The diagonal of B (m_i for a 3-PRR, m).
    pub diag_b: [f64; 3],
    /// Distance from P to the singular point along the line (m).
    pub distance: f64,
}

/// A walk towards a singularity.
#[derive(Debug, Clone, PartialEq)]
pub struct Approach {
    /// What it walks towards.
    pub target: Target,
    /// The start pose: the requested one, or for a serial walk whose line
    /// crosses det A = 0 first, the best-conditioned pose on the line beyond
    /// the last crossing (so the walk sees the serial singularity alone).
    pub start: Pose,
    /// Distance from the requested start to the last det A = 0 crossing on
    /// the line, when a serial walk had to start beyond it (m).
    pub parallel_crossing: Option<f64>,
    /// Unit direction of the walk in the plane.
    pub direction: [f64; 2],
    /// The singular pose at the end of the line.
    pub singular: Pose,
    /// The points, from the start (kappa_0) down to the smallest kappa.
    pub points: Vec<ApproachPoint>,
}

/// Why no approach could be built.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ApproachError {
    /// The start pose cannot be assembled in the mode.
    #[error("start pose ({x}, {y}, {theta}) is not reachable in {mode}", x = number(pose.x), y = number(pose.y), theta = number(pose.theta))]
    Unreachable {
        /// The start.
        pose: Pose,
        /// The mode.
        mode: WorkingMode,
    },
    /// No singularity of the kind on any line through the start (parallel),
    /// or the line to it leaves the workspace first (serial, or a given
    /// parallel direction).
    #[error("{0}")]
    NotFound(String),
    /// A parameter out of range.
    #[error("{0}")]
    Invalid(String),
}

/// The smallest `kappa_min` a walk may go down to: with at most
/// [`MAX_PER_DECADE`] points per decade, a walk has at most 240 points.
pub const KAPPA_MIN_FLOOR: f64 = 1e-12;

/// The most points per factor 10 of kappa.
pub const MAX_PER_DECADE: usize = 20;

/// Checks where a walk stops and how densely: `kappa_min` in
/// [[`KAPPA_MIN_FLOOR`], 1), `per_decade` in 1..=[`MAX_PER_DECADE`].
pub fn check_walk(kappa_min: f64, per_decade: usize) -> Result<(), String> {
    if !(KAPPA_MIN_FLOOR..1.0).contains(&kappa_min) {
        return Err(format!(
            "kappa_min = {}: expected {KAPPA_MIN_FLOOR:e} <= kappa_min < 1",
            number(kappa_min)
        ));
    }
    if !(1..=MAX_PER_DECADE).contains(&per_decade) {
        return Err(format!(
            "per_decade = {per_decade}: expected 1..{MAX_PER_DECADE} points per decade"
        ));
    }
    Ok(())
}

/// Largest |component| of a walk direction `[dx, dy]` (it need not be a
/// unit vector, only point somewhere).
pub const DIRECTION_LIMIT: f64 = 1e6;

/// Smallest length of a walk direction.
pub const DIRECTION_MIN: f64 = 1e-6;

/// Checks a walk direction `[dx, dy]`: finite, each |component| at most
/// [`DIRECTION_LIMIT`], of length at least [`DIRECTION_MIN`] (computed
/// with `hypot`, which neither overflows nor underflows). Returns it
/// normalised. The scenario's `direction` and the walk take this one rule.
pub fn check_direction([dx, dy]: [f64; 2]) -> Result<V2, String> {
    let n = dx.hypot(dy);
    if dx.is_finite() && dy.is_finite() && dx.abs().max(dy.abs()) <= DIRECTION_LIMIT && n >= DIRECTION_MIN {
        Ok(V2::new(dx / n, dy / n))
    } else {
        Err(format!(
            "[{}, {}] (expected [dx, dy] with each |component| <= {DIRECTION_LIMIT:e} and length >= {DIRECTION_MIN:e}; it need not be a unit vector)",
            number(dx),
            number(dy)
        ))
    }
}

/// Smallest |m_i|/l at the parallel crossing for it to count as clear of
/// the serial singularities.
const SERIAL_CLEARANCE: f64 = 0.25;

/// Steps of the march along a line that brackets the first det A sign change.
const CROSSING_MARCH: usize = 2000;
/// Points at which a serial line is checked to stay in the workspace.
const SERIAL_REACH_CHECKS: usize = 200;
/// Directions of the plane tried for a parallel walk (1° apart).
const PARALLEL_DIRECTIONS: usize = 360;
/// Samples of det A along a serial line, to find its last sign change.
const DET_SCAN: usize = 4000;
/// Samples of kappa beyond that sign change, before Brent's refinement.
const KAPPA_SCAN: usize = 400;
/// Bisection steps for the last crossing of a serial line (far more than
/// the ~52 that exhaust f64).
const CROSSING_BISECTIONS: usize = 100;
/// Bisection steps placing each point of a walk at its target kappa.
const POINT_BISECTIONS: usize = 200;

/// The size of |b_i| far from a serial singularity: l (3-PRR), l1·l2
/// (3-RRR), 1 (3-RPR): |b_i| divided by it is in [0, 1].
fn lever(design: &Design) -> f64 {
    match design.legs() {
        Legs::Prr(l) => l.iter().map(|g| g.l).fold(0.0, f64::max),
        Legs::Rrr(l) => l.iter().map(|g| g.l1 * g.l2).fold(0.0, f64::max),
        Legs::Rpr(_) => 1.0,
    }
}

fn eval(design: &Design, mode: WorkingMode, pose: Pose) -> Option<(f64, f64, f64, [f64; 3])> {
    let j = design.jacobians_at(pose, mode)?;
    let k = j.kappas();
    Some((k[2], k[0], j.det_a(), j.diag_b))
}

fn at(start: Pose, dir: V2, t: f64) -> Pose {
    Pose::new(start.x + t * dir.x, start.y + t * dir.y, start.theta)
}

/// The first sign change of det A along `start + t·dir`, t in (0, t_max],
/// while every leg reaches; bisected to adjacent floating-point values.
fn parallel_crossing(design: &Design, mode: WorkingMode, start: Pose, dir: V2, t_max: f64) -> Option<f64> {
    let (_, _, det0, _) = eval(design, mode, start)?;
    let n = CROSSING_MARCH;
    let h = t_max / n as f64;
    let mut lo = 0.0;
    for k in 1..=n {
        let t = k as f64 * h;
        let (_, _, det, _) = eval(design, mode, at(start, dir, t))?; // left the workspace: none on this line
        if det == 0.0 || det.signum() != det0.signum() {
            let mut hi = t;
            while hi - lo > f64::EPSILON * hi.abs().max(1e-300) * 2.0 {
                let mid = 0.5 * (lo + hi);
                if mid <= lo || mid >= hi {
                    break;
                }
                match eval(design, mode, at(start, dir, mid)) {
                    Some((_, _, d, _)) if d != 0.0 && d.signum() == det0.signum() => lo = mid,
                    _ => hi = mid,
                }
            }
            return Some(hi);
        }
        lo = t;
    }
    None
}

/// The line of a serial walk of `leg`: `sign(h_i)·n_i`, and the distance
/// `l - |h_i|` to m_i = 0 (every point before it must keep the other legs
/// reaching).
fn serial_line(design: &Design, mode: WorkingMode, start: Pose, leg: usize) -> Result<(V2, f64), ApproachError> {
    if leg > 2 {
        return Err(ApproachError::Invalid(format!("leg {}: expected 1..3", leg + 1)));
    }
    let q = design
        .inverse(start, mode)
        .map_err(|_| ApproachError::Unreachable { pose: start, mode })?;
    // The line along which b_i falls to 0 at unit rate in the distance.
    let (dir, t_end, what) = match design.legs() {
        Legs::Prr(l) => {
            // h_i is linear in P along n_i: m_i = 0 where |h_i| = l_i.
            let h = match design.paper() {
                Some(p) => design.h_at(p, leg, start.x, start.y, start.theta.cos()),
                None => q.h[leg],
            };
            let s = if h < 0.0 { -1.0 } else { 1.0 };
            let sign = if s < 0.0 { "-" } else { "+" };
            (l[leg].rail.n * s, l[leg].l - h.abs(), format!("{sign}n_{}", leg + 1))
        }
        Legs::Rrr(l) => {
            // |B_i - A_i| changes at unit rate along A_iB_i: straight at
            // l1 + l2, folded at |l1 - l2|; walk to the nearer.
            let d = q.b[leg] - q.a[leg];
            let dist = d.norm();
            let (to_straight, to_folded) = (l[leg].l1 + l[leg].l2 - dist, dist - (l[leg].l1 - l[leg].l2).abs());
            if to_straight <= to_folded {
                (d / dist, to_straight, format!("A_{0}B_{0} (leg {0} straight)", leg + 1))
            } else {
                (-d / dist, to_folded, format!("B_{0}A_{0} (leg {0} folded)", leg + 1))
            }
        }
        Legs::Rpr(_) => {
            return Err(ApproachError::NotFound(
                "a 3-RPR has no serial singularity inside its stroke".into(),
            ));
        }
    };
    for k in 1..=SERIAL_REACH_CHECKS {
        let t = t_end * k as f64 / SERIAL_REACH_CHECKS as f64 * (1.0 - 1e-12);
        if eval(design, mode, at(start, dir, t)).is_none() {
            return Err(ApproachError::NotFound(format!(
                "the line from the start along {what} leaves the workspace (another leg out of reach) at {t:.4} m, before b_{} = 0 at {t_end:.4} m",
                leg + 1,
            )));
        }
    }
    Ok((dir, t_end))
}

/// The line of a parallel walk: along `direction` if given, else the
/// nearest crossing that is clear of the serial singularities (min |m_i| >=
/// SERIAL_CLEARANCE·l there), so the walk sees the parallel singularity
/// alone; failing that, the clearest one.
fn parallel_line(
    design: &Design,
    mode: WorkingMode,
    start: Pose,
    direction: Option<[f64; 2]>,
) -> Result<(V2, f64), ApproachError> {
    let reach = design.scale();
    if let Some(d) = direction {
        let dir = check_direction(d).map_err(|m| ApproachError::Invalid(format!("direction {m}")))?;
        let t = parallel_crossing(design, mode, start, dir, 2.0 * reach).ok_or_else(|| {
            ApproachError::NotFound(format!(
                "no parallel singularity along [{:.4}, {:.4}] from the start before the line leaves the workspace",
                dir.x, dir.y
            ))
        })?;
        return Ok((dir, t));
    }
    let mut near: Option<(V2, f64)> = None;
    let mut clearest: Option<(V2, f64, f64)> = None;
    for k in 0..PARALLEL_DIRECTIONS {
        let a = (k as f64 * 360.0 / PARALLEL_DIRECTIONS as f64).to_radians();
        let dir = V2::new(a.cos(), a.sin());
        let Some(t) = parallel_crossing(design, mode, start, dir, 2.0 * reach) else {
            continue;
        };
        let margin = design.jacobians_at(at(start, dir, t), mode).map_or(0.0, |j| {
            j.diag_b.iter().fold(f64::INFINITY, |a, m| a.min(m.abs())) / lever(design)
        });
        if margin >= SERIAL_CLEARANCE && near.is_none_or(|b| t < b.1) {
            near = Some((dir, t));
        }
        if clearest.is_none_or(|c| margin > c.2) {
            clearest = Some((dir, t, margin));
        }
    }
    near.or(clearest.map(|c| (c.0, c.1))).ok_or_else(|| {
        ApproachError::NotFound(format!(
            "no parallel singularity on any line through the start at theta = {:.4} in {mode}",
            start.theta
        ))
    })
}

/// A serial walk must not pass a parallel singularity on its way: if det A
/// changes sign on the line, the walk starts beyond the last sign change,
/// at the best kappa(Kbar) there. Returns the start, the remaining distance
/// to the singular end, kappa at the start and the crossing's distance.
#[allow(clippy::too_many_arguments)]
fn beyond_last_crossing(
    design: &Design,
    mode: WorkingMode,
    start: Pose,
    dir: V2,
    t_end: f64,
    kappa0: f64,
    kappa_min: f64,
    leg: usize,
) -> Result<(Pose, f64, f64, Option<f64>), ApproachError> {
    let n = DET_SCAN;
    let det = |t: f64| eval(design, mode, at(start, dir, t)).map(|e| e.2);
    let mut last_change = None;
    let mut prev = det(0.0);
    for k in 1..n {
        let t = t_end * k as f64 / n as f64;
        let cur = det(t);
        if let (Some(a), Some(b)) = (prev, cur)
            && a.signum() != b.signum()
        {
            last_change = Some((t_end * (k - 1) as f64 / n as f64, t));
        }
        prev = cur;
    }
    let Some((lo, hi)) = last_change else {
        return Ok((start, t_end, kappa0, None));
    };
    // Bisect the crossing, then maximise kappa beyond it.
    let (mut lo, mut hi) = (lo, hi);
    let s0 = det(lo).map_or(0.0, f64::signum);
    for _ in 0..CROSSING_BISECTIONS {
        let mid = 0.5 * (lo + hi);
        if det(mid).is_some_and(|d| d.signum() == s0) {
            lo = mid
        } else {
            hi = mid
        }
    }
    let kap = |t: f64| eval(design, mode, at(start, dir, t)).map_or(0.0, |e| e.0);
    let m = KAPPA_SCAN;
    let (mut bt, mut bk) = (hi, 0.0);
    for k in 1..m {
        let t = hi + (t_end - hi) * k as f64 / m as f64;
        let v = kap(t);
        if v > bk {
            (bt, bk) = (t, v);
        }
    }
    let h = (t_end - hi) / m as f64;
    let (t_best, k_best) = brent_max(kap, (bt - h).max(hi), (bt + h).min(t_end), bt, bk, 1e-12 * t_end);
    if k_best.is_nan() || k_best <= kappa_min {
        return Err(ApproachError::NotFound(format!(
            "the line along n_{} crosses det A = 0 at {hi:.4} m, and beyond it kappa(Kbar) stays below kappa_min = {kappa_min}",
            leg + 1
        )));
    }
    Ok((at(start, dir, t_best), t_end - t_best, k_best, Some(hi)))
}

/// The points of a walk: the solutions of `kappa(Kbar)(t) = target_j` on
/// the line, `target_j = kappa_0·10^(-j/per_decade)`, down to `kappa_min`.
#[allow(clippy::too_many_arguments)]
fn walk_points(
    design: &Design,
    mode: WorkingMode,
    start: Pose,
    dir: V2,
    t_end: f64,
    kappa0: f64,
    kappa_min: f64,
    per_decade: usize,
) -> Vec<ApproachPoint> {
    let mut points = Vec::new();
    let mut lo = 0.0;
    let mut j = 0;
    loop {
        let goal = kappa0 * 10f64.powf(-(j as f64) / per_decade as f64);
        if goal < kappa_min * (1.0 - 1e-12) {
            break;
        }
        let t = if j == 0 {
            0.0
        } else {
            // kappa(lo) > goal, kappa(t_end) = 0 (or unreachable: treated as 0).
            let mut a = lo;
            let mut b = t_end;
            for _ in 0..POINT_BISECTIONS {
                let mid = 0.5 * (a + b);
                if mid <= a || mid >= b {
                    break;
                }
                match eval(design, mode, at(start, dir, mid)) {
                    Some((k, ..)) if k > goal => a = mid,
                    _ => b = mid,
                }
            }
            a
        };
        let pose = at(start, dir, t);
        let Some((kappa_k, kappa_a, det_a, m)) = eval(design, mode, pose) else {
            break;
        };
        // Floating point has run out of room between the last point and the
        // singular end: kappa cannot be placed at the goal any more.
        if j > 0 && (kappa_k / goal - 1.0).abs() > 1e-3 {
            break;
        }
        points.push(ApproachPoint {
            pose,
            kappa_k,
            kappa_a,
            det_a,
            diag_b: m,
            distance: t_end - t,
        });
        lo = t;
        j += 1;
    }
    points
}

/// Builds the approach. `direction` (need not be unit) fixes the line for a
/// parallel approach; for a serial one it is always `sign(h_i)·n_i`.
/// `kappa_min` in (0, kappa_0) is where the points stop; `per_decade` >= 1
/// points per factor 10 of kappa.
pub fn approach(
    design: &Design,
    mode: WorkingMode,
    start: Pose,
    target: Target,
    direction: Option<[f64; 2]>,
    kappa_min: f64,
    per_decade: usize,
) -> Result<Approach, ApproachError> {
    check_walk(kappa_min, per_decade).map_err(ApproachError::Invalid)?;
    let Some((kappa0, _, _, _)) = eval(design, mode, start) else {
        return Err(ApproachError::Unreachable { pose: start, mode });
    };
    let ((dir, t_end), crossing) = match target {
        Target::Serial { leg } => {
            let (dir, t_end) = serial_line(design, mode, start, leg)?;
            let (s, t, k, crossing) = beyond_last_crossing(design, mode, start, dir, t_end, kappa0, kappa_min, leg)?;
            ((dir, t_end), Some((s, t, k, crossing)))
        }
        Target::Parallel => (parallel_line(design, mode, start, direction)?, None),
    };
    let (start, t_end, kappa0, parallel_crossing) = crossing.unwrap_or((start, t_end, kappa0, None));
    if kappa0.is_nan() || kappa0 <= kappa_min {
        return Err(ApproachError::Invalid(format!(
            "kappa(Kbar) at the start is {kappa0:.3e}, not above kappa_min = {kappa_min}"
        )));
    }
    Ok(Approach {
        target,
        start,
        parallel_crossing,
        direction: [dir.x, dir.y],
        singular: at(start, dir, t_end),
        points: walk_points(design, mode, start, dir, t_end, kappa0, kappa_min, per_decade),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn paper() -> Design {
        Design::new(1.0, 2.0, 1.0).unwrap()
    }

    #[test]
    fn serial_walk_ends_where_the_leg_is_perpendicular_to_its_rail() {
        let d = paper();
        let wm1 = WorkingMode::new(1).unwrap();
        let a = approach(
            &d,
            wm1,
            Pose::new(0.0, 0.0, 0.0),
            Target::Serial { leg: 0 },
            None,
            1e-4,
            2,
        )
        .unwrap();
        // From O at theta = 0 (h = 0) along n_1: m_1 = 0 after exactly l.
        let l = d.paper().unwrap().l;
        assert!((a.singular.p() - d.rails().unwrap()[0].n * l).norm() < 1e-12);
        // From the best kappa beyond the crossing (about 0.03) down to 1e-4.
        assert!(a.points.len() >= 5, "{} points", a.points.len());
        for w in a.points.windows(2) {
            assert!(w[1].kappa_k < w[0].kappa_k && w[1].distance < w[0].distance);
            // In WM1 the det A = 0 curve lies between O and m_1 = 0 (it crosses
            // the y axis near 1.9): the walk starts beyond it and det A keeps
            // one sign along it.
            let crossing = a.parallel_crossing.expect("WM1 line from O crosses det A = 0");
            assert!((1.8..1.95).contains(&crossing), "{crossing}");
            let signs: Vec<f64> = a.points.iter().map(|p| p.det_a.signum()).collect();
            assert!(signs.iter().all(|&s| s == signs[0]), "{signs:?}");
            // A factor sqrt(10) per point (2 per decade), to bisection accuracy.
            assert!((w[0].kappa_k / w[1].kappa_k - 10f64.sqrt()).abs() < 1e-6, "{:?}", w);
        }
        // m_1 -> 0 like sqrt(distance): m_1² = l² - h² = (l - h)(l + h).
        for p in &a.points[1..] {
            let want = (p.distance * (2.0 * l - p.distance)).sqrt();
            assert!(
                (p.diag_b[0].abs() - want).abs() <= 1e-9 * l,
                "{} vs {want}",
                p.diag_b[0]
            );
        }
    }

    #[test]
    fn parallel_walk_ends_on_det_a_zero() {
        let d = paper();
        for mode in [1, 2] {
            let mode = WorkingMode::new(mode).unwrap();
            let start = d.best_conditioned(mode).unwrap().pose;
            let a = approach(&d, mode, start, Target::Parallel, None, 1e-4, 1).unwrap();
            let last = a.points.last().unwrap();
            // One point per decade, down to kappa_min = 1e-4.
            assert!(last.kappa_k >= 0.999e-4 && last.kappa_k < 1.001e-3, "{}", last.kappa_k);
            for (j, p) in a.points.iter().enumerate() {
                let want = a.points[0].kappa_k * 10f64.powi(-(j as i32));
                assert!(
                    (p.kappa_k / want - 1.0).abs() < 1e-6,
                    "point {j}: {} vs {want}",
                    p.kappa_k
                );
            }
            // det A changes sign across the singular end.
            let dir = V2::new(a.direction[0], a.direction[1]);
            let t = (a.singular.p() - start.p()).norm();
            let before = d.jacobians_at(at(start, dir, t * (1.0 - 1e-9)), mode).unwrap().det_a();
            let after = d
                .jacobians_at(at(start, dir, t * (1.0 + 1e-9)), mode)
                .map(|j| j.det_a());
            assert!(
                after.is_none_or(|a| a.signum() != before.signum()),
                "{before} {after:?}"
            );
            // Near the end kappa falls linearly with the distance.
            let n = a.points.len();
            let (p, q) = (&a.points[n - 2], &a.points[n - 1]);
            let ratio = (p.kappa_k / q.kappa_k) / (p.distance / q.distance);
            assert!((ratio - 1.0).abs() < 0.01, "kappa ratio / distance ratio = {ratio}");
        }
    }

    #[test]
    fn bad_parameters_are_errors() {
        let d = paper();
        let wm1 = WorkingMode::new(1).unwrap();
        let o = Pose::new(0.0, 0.0, 0.0);
        assert!(approach(&d, wm1, o, Target::Parallel, None, 0.0, 2).is_err());
        assert!(approach(&d, wm1, o, Target::Serial { leg: 3 }, None, 1e-3, 2).is_err());
        assert!(approach(&d, wm1, Pose::new(9.0, 9.0, 0.0), Target::Parallel, None, 1e-3, 2).is_err());
        assert!(approach(&d, wm1, o, Target::Parallel, Some([0.0, 0.0]), 1e-3, 2).is_err());
    }

    #[test]
    fn a_direction_is_checked_and_normalised_without_overflow() {
        // hypot: no overflow to infinity, no underflow to zero.
        let v = check_direction([1e6, 1e6]).unwrap();
        assert!((v.x - std::f64::consts::FRAC_1_SQRT_2).abs() < 1e-15 && (v.y - v.x).abs() < 1e-15);
        let v = check_direction([1e-6, 0.0]).unwrap();
        assert_eq!((v.x, v.y), (1.0, 0.0));
        for bad in [[1e300, 1e300], [1e-200, 0.0], [0.0, 0.0], [f64::NAN, 1.0], [2e6, 0.0]] {
            let e = check_direction(bad).unwrap_err();
            assert!(e.contains("(expected [dx, dy]") && !e.contains("00000000000"), "{e}");
        }
        // The walk takes the same rule.
        let d = paper();
        let wm1 = WorkingMode::new(1).unwrap();
        let o = Pose::new(0.0, 0.0, 0.0);
        assert!(approach(&d, wm1, o, Target::Parallel, Some([1e-200, 0.0]), 1e-3, 2).is_err());
        let a = approach(&d, wm1, o, Target::Parallel, Some([3e5, -4e5]), 1e-3, 2).unwrap();
        assert!((a.direction[0] - 0.6).abs() < 1e-15 && (a.direction[1] + 0.8).abs() < 1e-15);
    }
}
