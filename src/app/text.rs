//! Output for people: aligned, labelled, with units (what the CLI prints
//! without `--json`).

use crate::analysis::grid::Matrix;
use crate::analysis::maps::Indices;
use crate::app::eval::Evaluation;
use crate::kinematics::design::{Design, Family};
use crate::kinematics::dk::Assembly;
use crate::kinematics::error::Unreachable;
use crate::kinematics::geometry::Pose;
use crate::kinematics::mode::WorkingMode;
use std::fmt::Write as _;

/// One line describing a design (for the terminal).
pub fn design_line(d: &Design) -> String {
    match d.paper() {
        Some(p) => format!(
            "r = {} m, l = {} m, R = {} m ({}; rail offset d = {} m), L = {} m{}",
            p.r,
            p.l,
            p.big_r(),
            p.reading.as_str(),
            p.d,
            fmt_g(d.char_len()),
            p.stroke
                .map_or_else(|| ", rails unlimited".into(), |[a, b]| format!(", stroke [{a}, {b}] m"))
        ),
        None => general_design(d),
    }
}

/// A design as a sentence (for the report's header).
pub fn design_sentence(d: &Design) -> String {
    match d.paper() {
        Some(p) => format!(
            "r = {} m, l = {} m, R = {} m read as the {} (rail offset d = {} m), L = {} m{}",
            p.r,
            p.l,
            p.big_r(),
            p.reading.as_str(),
            p.d,
            d.char_len(),
            p.stroke
                .map_or_else(String::new, |[a, b]| format!(", stroke [{a}, {b}] m"))
        ),
        None => general_design(d),
    }
}

/// A symmetric 3-RPR or 3-RRR, or a mechanism leg by leg.
fn general_design(d: &Design) -> String {
    use crate::kinematics::design::{Legs, Origin, Shorthand};
    let pt = |v: crate::kinematics::geometry::V2| format!("({}, {})", fmt_g(v.x), fmt_g(v.y));
    let l = fmt_g(d.char_len());
    match d.origin() {
        Origin::Shorthand(Shorthand::Rpr {
            r,
            big_r,
            stroke,
            offset,
            ..
        }) => format!(
            "symmetric 3-RPR, r = {r} m, R = {big_r} m (base pivots), stroke [{}, {}] m, offset {} deg, L = {l} m",
            stroke[0],
            stroke[1],
            fmt_g(offset.to_degrees())
        ),
        Origin::Shorthand(Shorthand::Rrr {
            r,
            big_r,
            lengths,
            offset,
            ..
        }) => format!(
            "symmetric 3-RRR, r = {r} m, R = {big_r} m (base pivots), l1 = {} m, l2 = {} m, offset {} deg, L = {l} m",
            lengths[0],
            lengths[1],
            fmt_g(offset.to_degrees())
        ),
        _ => {
            let beta = d.platform().points();
            let legs: Vec<String> = match d.legs() {
                Legs::Prr(g) => g
                    .iter()
                    .map(|g| {
                        format!(
                            "rail through {} at {} deg, l = {} m{}",
                            pt(g.rail.c),
                            fmt_g(g.rail.angle.to_degrees()),
                            fmt_g(g.l),
                            g.stroke
                                .map_or_else(String::new, |[a, b]| format!(", stroke [{a}, {b}] m"))
                        )
                    })
                    .collect(),
                Legs::Rpr(g) => g
                    .iter()
                    .map(|g| format!("pivot {}, stroke [{}, {}] m", pt(g.a), g.stroke[0], g.stroke[1]))
                    .collect(),
                Legs::Rrr(g) => g
                    .iter()
                    .map(|g| format!("pivot {}, l1 = {} m, l2 = {} m", pt(g.a), fmt_g(g.l1), fmt_g(g.l2)))
                    .collect(),
            };
            format!(
                "3-{} mechanism, platform {} {} {}; leg 1: {}; leg 2: {}; leg 3: {}; L = {l} m",
                d.family().as_str(),
                pt(beta[0]),
                pt(beta[1]),
                pt(beta[2]),
                legs[0],
                legs[1],
                legs[2]
            )
        }
    }
}

/// A number with 6 significant digits, switching to exponent form when tiny
/// or huge.
pub fn fmt_g(v: f64) -> String {
    if v == 0.0 || !v.is_finite() {
        return format!("{v}");
    }
    let a = v.abs();
    if (1e-3..1e6).contains(&a) {
        let digits = (5 - a.log10().floor() as i32).clamp(0, 9) as usize;
        format!("{v:.digits$}")
    } else {
        format!("{v:.5e}")
    }
}

fn vec3(v: &[f64; 3]) -> String {
    format!("{:>14} {:>14} {:>14}", fmt_g(v[0]), fmt_g(v[1]), fmt_g(v[2]))
}

fn yes_no(b: bool) -> &'static str {
    if b { "YES" } else { "no" }
}

/// The units of one family's quantities, for labels.
struct Units {
    k_i: &'static str,
    det_a: &'static str,
    det_b: &'static str,
    stiffness: &'static str,
    forces: &'static str,
}

impl Units {
    fn of(f: Family) -> Units {
        match f {
            Family::Prr => Units {
                k_i: "m²",
                det_a: "m⁴",
                det_b: "m³",
                stiffness: "N/m",
                forces: "N (on each slider along +e_i)",
            },
            Family::Rpr => Units {
                k_i: "m",
                det_a: "m",
                det_b: "(B = I)",
                stiffness: "N/m",
                forces: "N (along each leg, extending)",
            },
            Family::Rrr => Units {
                k_i: "m²",
                det_a: "m⁴",
                det_b: "m⁶",
                stiffness: "N·m/rad",
                forces: "N·m (on each base revolute, counter-clockwise)",
            },
        }
    }
}

/// The full evaluation of a pose.
pub fn evaluation(d: &Design, e: &Evaluation) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "design        {}", design_line(d));
    let _ = writeln!(
        s,
        "pose          x = {} m, y = {} m, theta = {} rad ({}°), {}",
        e.x,
        e.y,
        e.theta,
        fmt_g(e.theta.to_degrees()),
        d.mode_label(e.mode)
    );
    let _ = writeln!(s, "                         leg 1          leg 2          leg 3");
    let u = Units::of(d.family());
    match (e.rho, e.m) {
        (Some(rho), Some(m)) => {
            let _ = writeln!(s, "rho (m)       {}", vec3(&rho));
            let _ = writeln!(s, "m = l·e (m)   {}", vec3(&m));
        }
        (Some(rho), None) => {
            let _ = writeln!(s, "rho (m)       {}", vec3(&rho));
            let _ = writeln!(s, "b (1)         {}", vec3(&e.b_diag));
        }
        _ => {
            let _ = writeln!(s, "q (rad)       {}", vec3(&e.q));
            let _ = writeln!(s, "b (m²)        {}", vec3(&e.b_diag));
        }
    }
    let _ = writeln!(s, "{:<14}{}", format!("k ({})", u.k_i), vec3(&e.k_i));
    let _ = writeln!(s, "det A         {} {}", fmt_g(e.det_a), u.det_a);
    let _ = writeln!(s, "det B         {} {}", fmt_g(e.det_b), u.det_b);
    let _ = writeln!(s, "kappa(Abar)   {}", fmt_g(e.kappa_a));
    let _ = writeln!(s, "kappa(B)      {}", fmt_g(e.kappa_b));
    let _ = writeln!(s, "kappa(Kbar)   {}", fmt_g(e.kappa_k));
    let _ = writeln!(
        s,
        "singular      parallel: {}, serial: {}",
        yes_no(e.parallel_singular),
        yes_no(e.serial_singular)
    );
    if let Some(st) = &e.statics {
        if let Some(k) = st.k {
            let _ = writeln!(s, "stiffness k   {} {}", vec3(&k), u.stiffness);
        }
        if let Some(w) = st.wrench {
            let _ = writeln!(s, "wrench w      {}   (N, N, N·m)", vec3(&w));
        }
        match st.compliance {
            Some(c) => {
                let _ = writeln!(s, "compliance C  {}   (m/N, m/N, m/(N·m))", vec3(&c[0]));
                let _ = writeln!(s, "              {}   (m/N, m/N, m/(N·m))", vec3(&c[1]));
                let _ = writeln!(s, "              {}   (rad/N, rad/N, rad/(N·m))", vec3(&c[2]));
            }
            None if st.k.is_some() => {
                let _ = writeln!(s, "compliance C  unbounded (singular configuration)");
            }
            None => {}
        }
        match st.actuator_forces {
            Some(f) => {
                let _ = writeln!(s, "forces f      {}   {}", vec3(&f), u.forces);
            }
            None if st.wrench.is_some() => {
                let _ = writeln!(s, "forces f      unbounded (parallel singularity)");
            }
            None => {}
        }
        if let Some(dx) = st.displacement {
            let _ = writeln!(s, "displacement  {}   (m, m, rad)", vec3(&dx));
        }
    }
    s
}

/// An unreachable pose.
pub fn unreachable(d: &Design, pose: Pose, mode: WorkingMode, why: &Unreachable) -> String {
    format!(
        "design        {}\npose          x = {} m, y = {} m, theta = {} rad, {}\nreachable     no: {why}\n",
        design_line(d),
        pose.x,
        pose.y,
        pose.theta,
        d.mode_label(mode)
    )
}

/// The assembly modes of one joint vector.
pub fn assemblies(d: &Design, rho: [f64; 3], sols: &[Assembly]) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "design   {}", design_line(d));
    match d.family() {
        Family::Rrr => {
            let _ = writeln!(s, "q        {} rad", vec3(&rho));
        }
        _ => {
            let _ = writeln!(s, "rho      {} m", vec3(&rho));
        }
    }
    let _ = writeln!(
        s,
        "{} assembly mode{}",
        sols.len(),
        if sols.len() == 1 { "" } else { "s" }
    );
    if !sols.is_empty() {
        let _ = writeln!(
            s,
            "  #        x (m)        y (m)  theta (rad)  theta (°)  mode            det A ({})  kappa(Abar)  residual (m)",
            Units::of(d.family()).det_a
        );
    }
    for (i, a) in sols.iter().enumerate() {
        let _ = writeln!(
            s,
            "{:>3} {:>12} {:>12} {:>12} {:>10}  {:<14} {:>11} {:>12} {:>13.2e}",
            i + 1,
            fmt_g(a.pose.x),
            fmt_g(a.pose.y),
            fmt_g(a.pose.theta),
            format!("{:.3}", a.pose.theta.to_degrees()),
            d.mode_label(a.mode),
            fmt_g(a.det_a),
            fmt_g(a.kappa_a),
            a.residual
        );
    }
    s
}

/// The global indices at one resolution, and at twice it when given.
pub fn indices(
    d: &Design,
    matrix: Matrix,
    mode: WorkingMode,
    area: Option<(f64, Option<f64>)>,
    first: &Indices,
    second: Option<&Indices>,
    errors: Option<([usize; 2], f64, f64)>,
) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "{} in {}, {}",
        matrix.paper_name(),
        d.mode_label(mode),
        design_line(d)
    );
    match area {
        Some((a, None)) => {
            let _ = writeln!(s, "S (exact)            {a:>12.6} m²");
        }
        Some((a, Some(e))) => {
            let _ = writeln!(s, "S (estimate)         {a:>12.6} m² ± {e:.2e}");
        }
        None => {}
    }
    let _ = writeln!(
        s,
        "{:<20} {:>12} {:>14} {:>14}",
        "resolution", "S grid (m²)", "mean kappa*", "mean kappa xyt"
    );
    for i in std::iter::once(first).chain(second) {
        let _ = writeln!(
            s,
            "{:<20} {:>12.6} {:>14.6} {:>14.6}",
            format!("{0}×{0}", i.resolution),
            i.s_grid,
            i.kappa_mean,
            i.kappa_mean_xyt
        );
    }
    if let Some(d2) = second {
        let _ = writeln!(
            s,
            "{:<20} {:>12.2e} {:>14.2e} {:>14.2e}",
            "change at 2n",
            d2.s_grid - first.s_grid,
            d2.kappa_mean - first.kappa_mean,
            d2.kappa_mean_xyt - first.kappa_mean_xyt
        );
    }
    if let Some((ms, k, kx)) = errors {
        let _ = writeln!(s, "{:<20} {:>12} {:>14.2e} {:>14.2e}", "estimated error", "", k, kx);
        let _ = writeln!(
            s,
            "(of the means at {0}×{0}: the larger of |v({0}) − v(m)| / ({0}/m − 1) for m = {1} and {2}; an indicator of its order, not a bound)",
            first.resolution, ms[0], ms[1]
        );
    }
    s
}
