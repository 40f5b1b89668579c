//! Frames, rails and poses of the 3-PRR (`docs/model.md`, "Frames and
//! geometry").
//!
//! Base frame: origin O at the centre of the rail triangle, x right, y up,
//! angles counter-clockwise. Rail i (1-based in every user-facing place,
//! 0-based in arrays) has direction `alpha_i = pi + (i-1)·2pi/3`, unit vector
//! `e_i = (cos alpha_i, sin alpha_i)`, outward normal
//! `n_i = (sin alpha_i, -cos alpha_i)` and mid-point `c_i = d·n_i`, with `d`
//! the rail offset. The platform point B_i sits at
//! `b_i = p + r·R(theta)·n_i` (the paper's `psi_i = alpha_i - pi/2`).

use nalgebra::{Matrix2, Matrix3, Vector2};
use std::f64::consts::PI;

/// A 2-vector in the base frame, metres unless said otherwise.
pub type V2 = Vector2<f64>;

/// `E = [[0, -1], [1, 0]]`: rotation by +90 degrees (the paper's E).
pub fn e_matrix() -> Matrix2<f64> {
    Matrix2::new(0.0, -1.0, 1.0, 0.0)
}

/// `E·v`, without building the matrix.
#[inline]
pub fn perp(v: V2) -> V2 {
    V2::new(-v.y, v.x)
}

/// The 2-D cross product `a.x·b.y - a.y·b.x` (= `-aᵀ·E·b`).
#[inline]
pub fn cross(a: V2, b: V2) -> f64 {
    a.x * b.y - a.y * b.x
}

/// Rail direction angle `alpha_i` (rad) for the 0-based leg index.
pub fn rail_angle(leg: usize) -> f64 {
    PI + leg as f64 * 2.0 * PI / 3.0
}

/// One rail: the line `{ c + s·e }`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Rail {
    /// Direction angle alpha_i (rad): `e = (cos alpha, sin alpha)`.
    pub angle: f64,
    /// Unit direction `e_i` (positive rho moves A_i along it).
    pub e: V2,
    /// Outward unit normal `n_i` (also the platform direction `psi_i`).
    pub n: V2,
    /// Mid-point `c_i = d·n_i` (m), where `rho_i = 0`.
    pub c: V2,
}

impl Rail {
    /// Rail `leg` (0-based) at offset `d` (m) from O.
    pub fn new(leg: usize, d: f64) -> Rail {
        let angle = rail_angle(leg);
        let (s, c) = angle.sin_cos();
        let e = V2::new(c, s);
        let n = V2::new(s, -c);
        Rail { angle, e, n, c: n * d }
    }

    /// The rail through `point` (where rho = 0) with direction angle
    /// `angle` (rad).
    pub fn through(point: V2, angle: f64) -> Rail {
        let (s, c) = angle.sin_cos();
        Rail {
            angle,
            e: V2::new(c, s),
            n: V2::new(s, -c),
            c: point,
        }
    }

    /// Point of the rail at joint coordinate `rho` (m).
    #[inline]
    pub fn point(&self, rho: f64) -> V2 {
        self.c + self.e * rho
    }
}

/// The three rails at offset `d`.
pub fn rails(d: f64) -> [Rail; 3] {
    [Rail::new(0, d), Rail::new(1, d), Rail::new(2, d)]
}

/// Platform pose: the operation point P = (x, y) in metres and the
/// orientation theta in radians (counter-clockwise, theta = 0 puts each B_i
/// facing the middle of its own rail).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pose {
    /// x of P (m).
    pub x: f64,
    /// y of P (m).
    pub y: f64,
    /// Orientation (rad).
    pub theta: f64,
}

impl Pose {
    /// A pose from its three coordinates (m, m, rad).
    pub const fn new(x: f64, y: f64, theta: f64) -> Pose {
        Pose { x, y, theta }
    }

    /// The position of P as a vector (m).
    pub fn p(&self) -> V2 {
        V2::new(self.x, self.y)
    }

    /// The same pose with theta wrapped into (-pi, pi].
    pub fn wrapped(&self) -> Pose {
        Pose {
            theta: wrap_angle(self.theta),
            ..*self
        }
    }
}

/// Wraps an angle (rad) into (-pi, pi].
#[inline]
pub fn wrap_angle(a: f64) -> f64 {
    if !a.is_finite() {
        return a;
    }
    // |a| < 2pi (every orientation the maps scan): `rem_euclid` is a (fmod
    // of such an a is exact) or fl(a + 2pi) for a < 0; the same bits
    // without the fmod call.
    let mut t = if a.abs() < 2.0 * PI {
        if a < 0.0 { a + 2.0 * PI } else { a }
    } else {
        a.rem_euclid(2.0 * PI) // [0, 2pi)
    };
    if t > PI {
        t -= 2.0 * PI;
    }
    t
}

/// Signed difference `a - b` of two angles, wrapped into (-pi, pi].
pub fn angle_diff(a: f64, b: f64) -> f64 {
    wrap_angle(a - b)
}

/// The normalised length `sqrt(dx² + dy² + (L·dtheta)²)` (m) of a small
/// platform displacement, with the characteristic length L (m): the metric
/// in which path lengths, tracking errors and probe displacements are
/// measured.
#[inline]
pub fn normalised_norm(dx: f64, dy: f64, dtheta: f64, char_len: f64) -> f64 {
    (dx.powi(2) + dy.powi(2) + (char_len * dtheta).powi(2)).sqrt()
}

/// A 3×3 matrix as its rows (the form results and files carry).
pub type Rows = [[f64; 3]; 3];

/// The rows of `m`.
pub fn to_rows(m: &Matrix3<f64>) -> Rows {
    std::array::from_fn(|i| std::array::from_fn(|j| m[(i, j)]))
}

/// The matrix with rows `r`.
pub fn from_rows(r: &Rows) -> Matrix3<f64> {
    Matrix3::from_fn(|i, j| r[i][j])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rail_one_is_the_line_y_equals_d() {
        let r = Rail::new(0, 0.7);
        assert!((r.e - V2::new(-1.0, 0.0)).norm() < 1e-15);
        assert!((r.c - V2::new(0.0, 0.7)).norm() < 1e-15);
    }

    #[test]
    fn rails_bound_an_equilateral_triangle() {
        // Each rail at distance d from O, normals 120 degrees apart; e = -E n.
        let rs = rails(1.3);
        for (i, r) in rs.iter().enumerate() {
            assert!((r.c.norm() - 1.3).abs() < 1e-15);
            assert!((perp(r.n) - r.e).norm() < 1e-15, "E n_i = e_i for rail {i}");
            assert!((r.e.dot(&r.n)).abs() < 1e-15);
        }
        assert!((rs[0].n.dot(&rs[1].n) + 0.5).abs() < 1e-15);
    }

    #[test]
    fn wrap_angle_gives_the_bits_of_rem_euclid() {
        let old = |a: f64| {
            let mut t = a.rem_euclid(2.0 * PI);
            if t > PI {
                t -= 2.0 * PI;
            }
            t
        };
        let mut x = 0x2545_f491_4f6c_dd1du64;
        for k in 0..200_000 {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            let u = (x >> 11) as f64 / (1u64 << 53) as f64;
            let a = match k % 4 {
                0 => (u - 0.5) * 4.0 * PI,
                1 => (u - 0.5) * 40.0,
                2 => 2.0 * PI * if u < 0.5 { -1.0 } else { 1.0 } * (1.0 - u * 1e-15),
                _ => f64::from_bits(x) % 100.0,
            };
            if a.is_finite() {
                assert_eq!(wrap_angle(a).to_bits(), old(a).to_bits(), "{a:e}");
            }
        }
        for a in [
            0.0,
            -0.0,
            PI,
            -PI,
            2.0 * PI,
            -2.0 * PI,
            f64::MIN_POSITIVE,
            -f64::MIN_POSITIVE,
        ] {
            assert_eq!(wrap_angle(a).to_bits(), old(a).to_bits(), "{a:e}");
        }
    }

    #[test]
    fn wrap_angle_lands_in_half_open_interval() {
        assert!((wrap_angle(-PI) - PI).abs() < 1e-15);
        assert!((wrap_angle(3.0 * PI) - PI).abs() < 1e-12);
        assert!((wrap_angle(0.5) - 0.5).abs() < 1e-15);
        assert!((wrap_angle(-0.5 - 4.0 * PI) + 0.5).abs() < 1e-12);
    }
}
