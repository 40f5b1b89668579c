//! Design synthesis end to end: the front of a two-variable 3-PRR problem
//! against a brute-force grid's non-dominated set (IGD), the front's
//! objectives re-evaluated through the ordinary studies (exactly equal),
//! the front non-dominated, and the same front on 1 and 2 threads.

#[path = "common/mod.rs"]
mod common;

use isoloci::analysis::dexterous::{Shape, Task, sample_poses};
use isoloci::analysis::grid::{Grid, Matrix};
use isoloci::analysis::maps::{Indices, Search, kappa_star_maps_for};
use isoloci::analysis::pareto::{Evaluation, dominates, fronts, igd};
use isoloci::app::eval::{Load, evaluate};
use isoloci::kinematics::workspace::{default_box, exact_area};
use isoloci::parallel::Parallelism;
use isoloci::{Design, RReading, WorkingMode};
use std::path::Path;

/// A CSV this crate wrote: header and rows of numbers (NaN where a cell is
/// not a number).
fn read_csv(path: &Path) -> (Vec<String>, Vec<Vec<f64>>) {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let mut lines = text.lines();
    let header = lines.next().unwrap().split(',').map(String::from).collect();
    let rows = lines
        .map(|l| l.split(',').map(|c| c.parse().unwrap_or(f64::NAN)).collect())
        .collect();
    (header, rows)
}

/// The number after `"key":` in a JSON text, parsed by Rust (serde_json's
/// default float parser may be an ulp off, and the comparison is exact).
fn json_num(text: &str, key: &str) -> f64 {
    let at = text.find(&format!("\"{key}\":")).unwrap_or_else(|| panic!("no {key}")) + key.len() + 3;
    let rest = text[at..].trim_start();
    let end = rest.find([',', '\n', '}']).unwrap_or(rest.len());
    rest[..end].trim().parse().unwrap_or_else(|e| panic!("{key}: {e}"))
}

fn col(header: &[String], name: &str) -> usize {
    header
        .iter()
        .position(|h| h == name)
        .unwrap_or_else(|| panic!("no column {name} in {header:?}"))
}

fn paper(l: f64, big_r: f64) -> Design {
    Design::with_big_r(1.0, l, big_r, RReading::Circumradius).unwrap()
}

/// The workspace area against the mean conditioning of Abar over (R, l):
/// a real trade-off (longer legs reach further but condition worse at the
/// edges). The NSGA-II front (population 32, 30 generations, the front of
/// every design evaluated kept whole: `front_size = 1000`, which is also
/// the default of a front without the RDW) against the
/// non-dominated set of a 31 × 31 grid, both computed independently (the
/// grid from the core: exact polygon area, kappa* maps at the same
/// resolution): IGD in objectives normalised by the grid front's ranges
/// below 0.03 (measured 4.1e-3; NSGA-II's last population alone gave
/// 1.5e-2, thin on a far segment, S 38 to 40 m², where kappa_mean is
/// nearly flat; the front thinned to 32 designs spread by crowding
/// distance gave 1.6e-2, about a quarter of its spacing), and no grid
/// design better than a front design in both
/// objectives by more than 0.5 % of the ranges (measured 1.5e-3: the front
/// is the non-dominated set of every design evaluated, and keeps some of
/// the early generations' where it is sparse).
#[test]
fn the_front_matches_a_brute_force_grid() {
    let (_dir, out) = common::run_scenario(
        r#"
[design]
r = 1.0
l = 2.0
R = 2.0

[[study]]
name = "f"
kind = "synthesis"
variables = { R = [1.0, 3.0], l = [1.2, 3.0] }
objectives = ["max:S", "max:kappa_mean"]
mode = 1
matrix = "A"
kappa_min = 0.3
theta_range_deg = [0.0, 0.0]
resolution = 15
population = 32
generations = 30
seed = 3
front_size = 1000
"#,
        2,
    );
    let (h, rows) = read_csv(&out.join("f.csv"));
    let (cs, ck) = (col(&h, "S"), col(&h, "kappa_mean"));
    let front: Vec<Vec<f64>> = rows.iter().map(|r| vec![-r[cs], -r[ck]]).collect();
    assert!(front.len() >= 10, "{} designs on the front", front.len());
    // The grid, from the core alone.
    let par = Parallelism::threads(2).unwrap();
    let n = 31;
    let mode = WorkingMode::new(1).unwrap();
    let mut grid_objs = Vec::new();
    for i in 0..n {
        for j in 0..n {
            let big_r = 1.0 + 2.0 * i as f64 / (n - 1) as f64;
            let l = 1.2 + 1.8 * j as f64 / (n - 1) as f64;
            let d = paper(l, big_r);
            let s = exact_area(&d).unwrap();
            let [x0, x1, y0, y1] = default_box(&d);
            let set = kappa_star_maps_for(
                &d,
                mode,
                Grid::new(x0, x1, y0, y1, 15, 15),
                &Search::default(),
                &par,
                &|_| {},
                [true, false, false],
            )
            .unwrap();
            let k = Indices::of(&set, Matrix::A).kappa_mean;
            grid_objs.push(vec![-s, -k]);
        }
    }
    let evals: Vec<Evaluation> = grid_objs
        .iter()
        .map(|o| Evaluation {
            objectives: o.clone(),
            violation: 0.0,
        })
        .collect();
    let refs: Vec<&Evaluation> = evals.iter().collect();
    let reference: Vec<Vec<f64>> = fronts(&refs)[0].iter().map(|&i| grid_objs[i].clone()).collect();
    let range = |k: usize| {
        let lo = reference.iter().map(|o| o[k]).fold(f64::INFINITY, f64::min);
        let hi = reference.iter().map(|o| o[k]).fold(f64::NEG_INFINITY, f64::max);
        (lo, hi - lo)
    };
    let (r0, r1) = (range(0), range(1));
    let norm = |v: &Vec<Vec<f64>>| -> Vec<Vec<f64>> {
        v.iter()
            .map(|o| vec![(o[0] - r0.0) / r0.1, (o[1] - r1.0) / r1.1])
            .collect()
    };
    let d = igd(&norm(&reference), &norm(&front));
    if std::env::var("SYN_DUMP").is_ok() {
        for o in &reference {
            eprintln!("REF {} {}", -o[0], -o[1]);
        }
        for (o, r) in front.iter().zip(&rows) {
            eprintln!("GA {} {} R={} l={}", -o[0], -o[1], r[col(&h, "R")], r[col(&h, "l")]);
        }
    }
    // How far the grid beats the front anywhere: the largest margin by
    // which a grid design dominates a front design (normalised; <= 0 when
    // none dominates).
    let (nr, nf) = (norm(&reference), norm(&front));
    let beaten = nf
        .iter()
        .map(|f| {
            nr.iter()
                .map(|g| (f[0] - g[0]).min(f[1] - g[1]))
                .fold(f64::NEG_INFINITY, f64::max)
        })
        .fold(f64::NEG_INFINITY, f64::max);
    eprintln!(
        "IGD {d:.3e}, largest margin of a grid design over a front design {beaten:.1e} ({} grid-front points, {} designs on the front)",
        reference.len(),
        front.len()
    );
    assert!(d < 0.03, "IGD {d}");
    assert!(beaten < 5e-3, "a grid design beats a front design by {beaten}");
}

/// A small synthesis over every RDW-based objective; each number written
/// for the front is what the ordinary studies give for that design:
/// `dexterous_workspace` for rdw, `global_indices` for S and kappa_mean,
/// `eval` at the RDW's sample poses for the forces and compliances. The
/// front is non-dominated.
#[test]
fn front_objectives_are_what_the_ordinary_studies_give() {
    let (_dir, out) = common::run_scenario(
        r#"
[design]
r = 1.0
l = 2.0
R = 2.0

[[study]]
name = "f"
kind = "synthesis"
variables = { R = [1.5, 2.5], l = [1.8, 2.6] }
objectives = ["max:rdw", "min:max_force", "max:kappa_mean"]
constraints = ["S >= 1.0", "max_compliance <= 1.0", "footprint <= 30"]
mode = 1
matrix = "K"
kappa_min = 0.5
theta_range_deg = [-10.0, 10.0]
resolution = 11
population = 8
generations = 2
seed = 5
k = 2.0e4
"#,
        2,
    );
    let (h, rows) = read_csv(&out.join("f.csv"));
    assert!(!rows.is_empty(), "an empty front");
    let c = |n: &str| col(&h, n);
    let mode = WorkingMode::new(1).unwrap();
    for r in &rows {
        let (big_r, l) = (r[c("R")], r[c("l")]);
        // rdw and S, kappa_mean through the studies, on this design.
        let text = format!(
            "[design]\nr = 1.0\nl = {l:?}\nR = {big_r:?}\n\n\
             [[study]]\nname = \"w\"\nkind = \"dexterous_workspace\"\nmode = 1\nmatrix = \"K\"\nkappa_min = 0.5\ntheta_range_deg = [-10.0, 10.0]\nresolution = 5\n\n\
             [[study]]\nname = \"g\"\nkind = \"global_indices\"\nmatrix = \"K\"\nmode = 1\nresolution = 11\n"
        );
        let (_d2, o2) = common::run_scenario(&text, 1);
        let w = std::fs::read_to_string(o2.join("w.json")).unwrap();
        let (gh, g) = read_csv(&o2.join("g.csv"));
        let radius = json_num(&w, "radius");
        assert_eq!(r[c("rdw")], radius, "rdw of R = {big_r}, l = {l}");
        assert_eq!(r[c("rdw_upper")], json_num(&w, "radius_upper"));
        assert_eq!(r[c("S")], g[0][col(&gh, "S_exact")]);
        assert_eq!(r[c("kappa_mean")], g[0][col(&gh, "kappa_mean")]);
        assert_eq!(r[c("footprint")], json_num(&w, "footprint"));
        // Forces and compliances through eval at the RDW's sample poses.
        let d = paper(l, big_r);
        let task = Task {
            mode,
            matrix: Matrix::K,
            kappa_min: 0.5,
            theta: [-10f64.to_radians(), 10f64.to_radians()],
            centre: [0.0, 0.0],
            shape: Shape::Disk,
        };
        let len = d.char_len();
        let (mut f, mut cmax) = (0.0f64, 0.0f64);
        for p in sample_poses(&task, radius, 4, 5) {
            for w in [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, len]] {
                let e = evaluate(
                    &d,
                    p,
                    mode,
                    Some(Load {
                        k: Some([2.0e4; 3]),
                        wrench: Some(w),
                    }),
                )
                .unwrap();
                let st = e.statics.unwrap();
                f = f.max(st.actuator_forces.unwrap().iter().fold(0.0, |m, v| m.max(v.abs())));
                let cc = st.compliance.unwrap();
                let t = nalgebra::Matrix3::from_diagonal(&nalgebra::Vector3::new(1.0, 1.0, len));
                let m = t * nalgebra::Matrix3::from_fn(|a, b| cc[a][b]) * t;
                cmax = cmax.max(m.symmetric_eigen().eigenvalues.max());
            }
        }
        assert_eq!(r[c("max_force")], f, "max_force of R = {big_r}, l = {l}");
        assert_eq!(r[c("max_compliance")], cmax, "max_compliance of R = {big_r}, l = {l}");
        // Constraints hold on the front.
        assert!(r[c("S")] >= 1.0 && r[c("max_compliance")] <= 1.0 && r[c("footprint")] <= 30.0);
    }
    // Non-dominated (objectives as minimised).
    let objs: Vec<Evaluation> = rows
        .iter()
        .map(|r| Evaluation {
            objectives: vec![-r[c("rdw")], r[c("max_force")], -r[c("kappa_mean")]],
            violation: 0.0,
        })
        .collect();
    for a in &objs {
        for b in &objs {
            assert!(!dominates(a, b), "{a:?} dominates {b:?}");
        }
    }
    // Every evaluated design is in the _all file, flagged.
    let (ha, all) = read_csv(&out.join("f_all.csv"));
    assert_eq!(all.len(), 8 * 3);
    assert!(ha.iter().any(|h| h == "generation") && ha.iter().any(|h| h == "feasible"));
}

/// The same seed gives the same files on 1 and 2 threads.
#[test]
fn the_same_seed_gives_the_same_front_on_any_thread_count() {
    let text = r#"
[designs.rrr]
family = "RRR"
r = 0.5
R = 2.0
lengths = [1.2, 1.2]

[[study]]
name = "f"
design = "rrr"
kind = "synthesis"
variables = { "lengths[0]" = [0.8, 1.6], "lengths[1]" = [0.8, 1.6] }
objectives = ["max:rdw", "min:footprint"]
mode = 1
matrix = "K"
kappa_min = 0.2
theta_range_deg = [-5.0, 5.0]
population = 8
generations = 3
seed = 11
"#;
    let (_a, o1) = common::run_scenario(text, 1);
    let (_b, o2) = common::run_scenario(text, 2);
    for f in ["f.csv", "f_all.csv", "f.json"] {
        let (x, y) = (std::fs::read(o1.join(f)).unwrap(), std::fs::read(o2.join(f)).unwrap());
        assert!(x == y, "{f} differs between 1 and 2 threads");
    }
}

/// The front's `kappa_mean_error` is what `global_indices` states beside
/// the same design's mean: the same formula on the same coarser grids (and
/// the same mean, bit for bit).
#[test]
fn a_front_designs_kappa_mean_error_is_the_global_indices_estimate() {
    let (_dir, out) = common::run_scenario(
        r#"
[design]
r = 1.0
l = 2.0
R = 2.0

[[study]]
name = "f"
kind = "synthesis"
variables = { R = [1.5, 3.0] }
objectives = ["max:kappa_mean", "min:footprint"]
mode = 1
matrix = "K"
kappa_min = 0.2
theta_range_deg = [0.0, 0.0]
resolution = 13
population = 8
generations = 2
seed = 5
"#,
        2,
    );
    let text = std::fs::read_to_string(out.join("f.csv")).unwrap();
    let header: Vec<&str> = text.lines().next().unwrap().split(',').collect();
    assert_eq!(header.last(), Some(&"kappa_mean_error"), "{header:?}");
    let row: Vec<&str> = text.lines().nth(1).expect("a front design").split(',').collect();
    let at = |name: &str| row[header.iter().position(|h| *h == name).unwrap()];
    let (_d2, gi) = common::run_scenario(
        &format!(
            "[design]\nr = 1.0\nl = 2.0\nR = {}\n\n[[study]]\nname = \"g\"\nkind = \"global_indices\"\nmatrix = \"K\"\nmode = 1\nresolution = 13\n",
            at("R")
        ),
        2,
    );
    let j: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(gi.join("g.json")).unwrap()).unwrap();
    let num = |s: &str| s.parse::<f64>().unwrap();
    assert_eq!(num(at("kappa_mean")), j["at"]["kappa_mean"].as_f64().unwrap());
    let est = num(at("kappa_mean_error"));
    assert!(est.is_finite() && est > 0.0, "{est}");
    assert_eq!(est, j["error_estimate"]["kappa_mean"].as_f64().unwrap());
    // And in the JSON's front.
    let f: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(out.join("f.json")).unwrap()).unwrap();
    assert_eq!(f["front"][0]["kappa_mean_error"].as_f64(), Some(est));
    // Not in the file of every design (its designs are not all estimated).
    let all = std::fs::read_to_string(out.join("f_all.csv")).unwrap();
    assert!(!all.lines().next().unwrap().contains("kappa_mean_error"));
}
