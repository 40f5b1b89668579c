//! kappa* maps: the optimum over orientations is right, not approximately
//! right. Each point's kappa* is compared with a brute-force scan of 100 000
//! orientations that also evaluates the interval ends exactly (the leg
//! pinned at |h_i| = l, where kappa(Abar) has its square-root cusp); the
//! optimiser must never be below the scan and at most 1e-6 above it. Maps
//! are bit-identical whatever the thread count; global indices converge.

use isoloci::analysis::grid::Grid;
use isoloci::analysis::maps::{MapSet, Search, kappa_star_at, kappa_star_maps, kappa_star_maps_on};
use isoloci::cpu::Isa;
use isoloci::kinematics::geometry::wrap_angle;
use isoloci::kinematics::workspace::{default_box, exact_area, reach_at};
use isoloci::parallel::Parallelism;
use isoloci::{Design, Pose, RReading, WorkingMode};

#[path = "common/designs.rs"]
mod designs;

#[path = "common/rng.rs"]
mod rng;
use rng::Rng;

/// Brute force: 100 000 orientations over (-pi, pi] plus the exact interval
/// ends, pinned; per matrix the best sample, then (since a scan misses a
/// kinked maximum by ~slope·spacing/2, up to ~3e-5 here) that sample polished
/// by plain golden-section search between its two neighbours. Returns
/// `(raw scan max, polished max)` per matrix.
fn brute(design: &Design, mode: WorkingMode, x: f64, y: f64) -> [(f64, f64); 3] {
    let n = 100_000;
    let pin = 1e-12 * design.scale();
    let two_pi = 2.0 * std::f64::consts::PI;
    let eval = |t: f64| {
        design
            .jacobians_pinned(Pose::new(x, y, wrap_angle(t)), mode, pin)
            .map(|j| j.kappas())
    };
    let mut best = [(f64::NEG_INFINITY, 0.0); 3];
    let mut take = |t: f64| {
        if let Some(k) = eval(t) {
            for s in 0..3 {
                if k[s] > best[s].0 {
                    best[s] = (k[s], t);
                }
            }
        }
    };
    for k in 0..n {
        take(-std::f64::consts::PI + (k as f64 + 0.5) * two_pi / n as f64);
    }
    if let Some(o) = reach_at(design, mode, x, y) {
        for iv in o.intervals {
            take(iv.t0);
            take(iv.t1);
        }
    }
    let h = two_pi / n as f64;
    std::array::from_fn(|s| {
        let f = |t: f64| eval(t).map_or(f64::NEG_INFINITY, |k| k[s]);
        let (mut a, mut b) = (best[s].1 - h, best[s].1 + h);
        let g = 0.618_033_988_749_894_8;
        let (mut c, mut d) = (b - g * (b - a), a + g * (b - a));
        let (mut fc, mut fd) = (f(c), f(d));
        for _ in 0..80 {
            if fc > fd {
                b = d;
                (d, fd) = (c, fc);
                c = b - g * (b - a);
                fc = f(c);
            } else {
                a = c;
                (c, fc) = (d, fd);
                d = a + g * (b - a);
                fd = f(d);
            }
        }
        (best[s].0, best[s].0.max(fc).max(fd))
    })
}

#[test]
fn kappa_star_agrees_with_a_100k_brute_force_scan() {
    let designs = [
        Design::new(1.0, 2.0, 1.0).unwrap(),
        Design::with_big_r(1.0, 2.0, 2.0, RReading::Inradius).unwrap(),
        Design::new(1.0, 2.0, 0.5).unwrap(),
        Design::new(1.0, 1.5, 1.6).unwrap(),
    ];
    let mut rng = Rng(3);
    let search = Search::default();
    let mut worst = [0.0f64; 3];
    let mut worst_raw = [0.0f64; 3];
    let mut tested = 0;
    while tested < 160 {
        let d = &designs[tested % designs.len()];
        let mode = WorkingMode::ALL[(rng.next() * 8.0) as usize];
        let [x0, x1, y0, y1] = default_box(d);
        let (x, y) = (x0 + rng.next() * (x1 - x0), y0 + rng.next() * (y1 - y0));
        let Some(r) = kappa_star_at(d, mode, x, y, &search) else {
            continue;
        };
        let b = brute(d, mode, x, y);
        for s in 0..3 {
            let (raw, polished) = b[s];
            let diff = r.best[s].0 - polished;
            let what = |v: f64| {
                format!("matrix {s} at ({x}, {y}) {mode}: optimiser {v}, scan {raw}, polished scan {polished}")
            };
            assert!(diff >= -1e-6, "below the brute force: {}", what(r.best[s].0));
            assert!(diff <= 1e-6, "above the brute force: {}", what(r.best[s].0));
            assert!(r.best[s].0 >= raw - 1e-12, "below the raw scan: {}", what(r.best[s].0));
            worst[s] = worst[s].max(diff.abs());
            worst_raw[s] = worst_raw[s].max(r.best[s].0 - raw);
            // The reported theta gives the reported kappa.
            let k = d
                .jacobians_pinned(Pose::new(x, y, r.best[s].1), mode, 1e-12 * d.scale())
                .map(|j| j.kappas()[s]);
            assert!(
                k.is_some_and(|k| (k - r.best[s].0).abs() < 1e-12),
                "theta_opt does not reproduce kappa*"
            );
        }
        tested += 1;
    }
    println!(
        "kappa* vs polished 100k brute force: worst |difference| A {:.2e}, B {:.2e}, K {:.2e}",
        worst[0], worst[1], worst[2]
    );
    println!(
        "kappa* above the raw 100k scan by at most: A {:.2e}, B {:.2e}, K {:.2e}",
        worst_raw[0], worst_raw[1], worst_raw[2]
    );
}

/// Whole maps, not sampled points: every cell of a 101² map at the default
/// search against the same search at 400 samples per interval, and the
/// worst cell against the brute force above. These are the three maps where
/// a 48-sample scan with Brent's refinement of the sampled maxima fell
/// furthest short (by 6.3e-4, 1.6e-4 and 1.0e-6; found by comparing 1.06
/// million cells of ten designs): peaks between two samples on their
/// flanks, near isotropy, which the probes of the cells near the top find
/// (`docs/model.md`, "Search per point").
#[test]
fn no_cell_of_a_map_misses_a_peak_between_samples() {
    let par = Parallelism::all_cores().unwrap();
    let cases = [
        ("l = 2.5, d = 0.75, Kbar", Design::new(1.0, 2.5, 0.75).unwrap(), 1, 2),
        ("asymmetric PRR, Kbar", designs::asymmetric_prr(), 8, 2),
        ("paper, B", Design::new(1.0, 2.0, 1.0).unwrap(), 1, 1),
    ];
    for (name, d, mode, s) in cases {
        let mode = WorkingMode::new(mode).unwrap();
        let [x0, x1, y0, y1] = default_box(&d);
        let grid = Grid::new(x0, x1, y0, y1, 101, 101);
        let which = std::array::from_fn(|m| m == s);
        let dense = Search {
            samples: 400,
            ..Search::default()
        };
        let map = |search: &Search| {
            kappa_star_maps_on(Isa::best(), &d, mode, grid, search, &par, &|_| {}, which)
                .unwrap()
                .maps[s]
                .clone()
        };
        let (got, reference) = (map(&Search::default()), map(&dense));
        // The cell furthest below the reference (or least above it).
        let mut worst = (f64::NEG_INFINITY, usize::MAX);
        for c in 0..grid.len() {
            let (a, b) = (got.kappa[c], reference.kappa[c]);
            assert_eq!(
                a.is_finite(),
                b.is_finite(),
                "{name}: cell {c} reachable in one map only"
            );
            if a.is_finite() && b - a > worst.0 {
                worst = (b - a, c);
            }
        }
        assert!(worst.1 < grid.len(), "{name}: nothing reachable");
        let (i, j) = (worst.1 % grid.nx, worst.1 / grid.nx);
        let (x, y) = grid.centre(i, j);
        let (_, polished) = brute(&d, mode, x, y)[s];
        println!(
            "{name}: worst cell {:.2e} below 400 samples, at ({x:.4}, {y:.4}); {:.2e} from the brute force",
            worst.0,
            got.kappa[worst.1] - polished
        );
        assert!(
            worst.0 <= 1e-6,
            "{name}: a cell {:.3e} below the denser search at ({x}, {y})",
            worst.0
        );
        assert!(
            (got.kappa[worst.1] - polished).abs() <= 1e-6,
            "{name}: off the brute force at ({x}, {y})"
        );
    }
}

/// The same exactness for every family: asymmetric 3-PRR (with and
/// without strokes, whose reach depends on the working mode), 3-RPR and
/// 3-RRR, symmetric and not. 40 reachable points per design, random modes.
#[test]
fn kappa_star_is_exact_for_every_family() {
    let search = Search::default();
    let mut rng = Rng(11);
    for (name, d) in designs::every_family() {
        let modes = d.modes();
        let [x0, x1, y0, y1] = default_box(&d);
        let (mut tested, mut tries) = (0, 0);
        let mut worst = [0.0f64; 3];
        while tested < 40 {
            tries += 1;
            assert!(tries < 100_000, "{name}: too few reachable points in the default box");
            let mode = modes[(rng.next() * modes.len() as f64) as usize];
            let (x, y) = (x0 + rng.next() * (x1 - x0), y0 + rng.next() * (y1 - y0));
            let Some(r) = kappa_star_at(&d, mode, x, y, &search) else {
                continue;
            };
            let b = brute(&d, mode, x, y);
            for s in 0..3 {
                let (raw, polished) = b[s];
                let diff = r.best[s].0 - polished;
                let what = format!(
                    "{name}, matrix {s} at ({x}, {y}) {mode}: optimiser {}, scan {raw}, polished scan {polished}",
                    r.best[s].0
                );
                assert!(diff.abs() <= 1e-6, "{what}");
                assert!(r.best[s].0 >= raw - 1e-12, "below the raw scan: {what}");
                worst[s] = worst[s].max(diff.abs());
                let k = d
                    .jacobians_pinned(Pose::new(x, y, r.best[s].1), mode, 1e-12 * d.scale())
                    .map(|j| j.kappas()[s]);
                assert!(
                    k.is_some_and(|k| (k - r.best[s].0).abs() < 1e-12),
                    "{name}: theta_opt does not reproduce kappa*"
                );
            }
            tested += 1;
        }
        println!(
            "{name}: kappa* vs polished brute force, worst |difference| A {:.2e}, B {:.2e}, K {:.2e}",
            worst[0], worst[1], worst[2]
        );
    }
}

#[test]
fn maps_are_bit_identical_whatever_the_thread_count() {
    let d = Design::new(1.0, 2.0, 1.0).unwrap();
    let [x0, x1, y0, y1] = default_box(&d);
    let grid = Grid::new(x0, x1, y0, y1, 24, 24);
    let one = kappa_star_maps(
        &d,
        WorkingMode::ALL[1],
        grid,
        &Search::default(),
        &Parallelism::threads(1).unwrap(),
        &|_| {},
    )
    .unwrap();
    let two = kappa_star_maps(
        &d,
        WorkingMode::ALL[1],
        grid,
        &Search::default(),
        &Parallelism::threads(2).unwrap(),
        &|_| {},
    )
    .unwrap();
    for s in 0..3 {
        let a: Vec<u64> = one.maps[s].kappa.iter().map(|v| v.to_bits()).collect();
        let b: Vec<u64> = two.maps[s].kappa.iter().map(|v| v.to_bits()).collect();
        assert_eq!(a, b);
    }
    assert_eq!(
        one.mean_kappa_xyt().map(f64::to_bits),
        two.mean_kappa_xyt().map(f64::to_bits)
    );
}

/// The bits of every map, theta map and integral of a set.
fn bits(set: &MapSet) -> Vec<u64> {
    set.to_bits()
}

#[test]
fn maps_are_bit_identical_on_every_instruction_set_and_whatever_else_is_asked() {
    // Every family (the paper's 3-PRR takes the closed-form reach, the
    // others the bands), every instruction set this CPU runs (8, 4 and 2
    // poses per kernel call), and each matrix alone against all three:
    // the same bits, as src/cpu.rs argues.
    let par = Parallelism::threads(2).unwrap();
    let isas = Isa::available();
    println!(
        "instruction sets here: {:?}",
        isas.iter().map(|i| i.name()).collect::<Vec<_>>()
    );
    for (name, d) in designs::every_family() {
        let [x0, x1, y0, y1] = default_box(&d);
        let grid = Grid::new(x0, x1, y0, y1, 15, 13);
        let mode = *d.modes().last().expect("a design has a working mode");
        let all = kappa_star_maps_on(
            Isa::BASELINE,
            &d,
            mode,
            grid,
            &Search::default(),
            &par,
            &|_| {},
            [true; 3],
        )
        .unwrap();
        assert!(
            all.maps[0].kappa.iter().any(|k| k.is_finite()),
            "{name}: nothing reachable"
        );
        for &isa in &isas {
            let set = kappa_star_maps_on(isa, &d, mode, grid, &Search::default(), &par, &|_| {}, [true; 3]).unwrap();
            assert_eq!(bits(&set), bits(&all), "{name} on {}", isa.name());
            for m in 0..3 {
                let which = std::array::from_fn(|s| s == m);
                let one = kappa_star_maps_on(isa, &d, mode, grid, &Search::default(), &par, &|_| {}, which).unwrap();
                assert_eq!(
                    bits(&one),
                    bits(&all.only(which)),
                    "{name} on {}, matrix {m} alone",
                    isa.name()
                );
                assert!(one.maps[(m + 1) % 3].kappa.iter().all(|k| k.is_nan()));
            }
        }
    }
}

#[test]
fn grid_area_converges_to_the_exact_workspace_area() {
    let d = Design::new(1.0, 2.0, 1.0).unwrap();
    let exact = exact_area(&d).unwrap();
    let [x0, x1, y0, y1] = default_box(&d);
    let mut errs = Vec::new();
    for n in [25, 50] {
        let grid = Grid::new(x0, x1, y0, y1, n, n);
        let set = kappa_star_maps(
            &d,
            WorkingMode::ALL[0],
            grid,
            &Search::default(),
            &Parallelism::all_cores().unwrap(),
            &|_| {},
        )
        .unwrap();
        errs.push((set.grid_area() - exact).abs() / exact);
    }
    // A cell-centred count errs by ~perimeter·cell/2: halving the cell
    // roughly halves the error.
    assert!(errs[1] < 0.7 * errs[0] + 1e-3 && errs[1] < 0.02, "{errs:?}");
}

#[test]
fn the_batch_kernel_gives_each_pose_what_one_pose_alone_gives() {
    // Runs of poses mixing reachable, unreachable and serially singular
    // ones (a leg at |h_i| = l: Kbar undefined), at every offset within a
    // chunk, on every instruction set, for every subset of the matrices:
    // each pose's kappas are Design::kappas's, bit for bit (NaN for what
    // was not asked).
    let d = Design::new(1.0, 2.0, 1.0).unwrap();
    let mut rng = Rng(5);
    let mode = WorkingMode::ALL[0];
    let mut poses = Vec::new();
    for k in 0..200 {
        let pose = match k % 5 {
            // Far out of reach.
            0 => Pose::new(9.0, -9.0, 0.3),
            // Leg 1 exactly at its reach: theta = 0, n_1·p - d + r = l.
            1 => Pose::new(0.0, 2.0, 0.0),
            _ => Pose::new(2.0 * rng.next() - 1.0, 2.0 * rng.next() - 1.0, 3.0 * rng.next() - 1.5),
        };
        poses.push(pose);
    }
    let singular = d
        .jacobians_at(Pose::new(0.0, 2.0, 0.0), mode)
        .expect("at the reach limit");
    assert_eq!(singular.kappa_b(), 0.0, "the test pose must be serially singular");
    for isa in Isa::available() {
        for mask in 0..8u8 {
            let which = [mask & 1 != 0, mask & 2 != 0, mask & 4 != 0];
            for start in 0..9 {
                let got = d.kappas_batch_on(isa, &poses[start..], mode, which);
                for (p, g) in poses[start..].iter().zip(&got) {
                    let want = d
                        .kappas(*p, mode)
                        .map(|k| std::array::from_fn::<f64, 3, _>(|s| if which[s] { k[s] } else { f64::NAN }));
                    assert_eq!(
                        g.map(|k| k.map(f64::to_bits)),
                        want.map(|k| k.map(f64::to_bits)),
                        "{} which {which:?} at {p:?}",
                        isa.name()
                    );
                }
            }
        }
    }
}

/// The plain mean of matrix slot `s`'s map over the cells whose centre is
/// reachable (what `MapSet::mean_kappa_star` gives without boundary cells).
fn plain(set: &MapSet, s: usize) -> f64 {
    let v: Vec<f64> = set.maps[s].kappa.iter().copied().filter(|k| k.is_finite()).collect();
    v.iter().sum::<f64>() / v.len() as f64
}

/// The three kappa* maps of `d` in `mode` on n×n cells over its default box.
fn maps_on_box(d: &Design, mode: WorkingMode, n: usize, par: &Parallelism) -> MapSet {
    let [x0, x1, y0, y1] = default_box(d);
    kappa_star_maps(
        d,
        mode,
        Grid::new(x0, x1, y0, y1, n, n),
        &Search::default(),
        par,
        &|_| {},
    )
    .unwrap()
}

#[test]
fn the_area_weighted_mean_kappa_star_is_closer_to_the_fine_grid_than_the_plain_mean() {
    // The paper's design (R/r = 2, l/r = 2, R the circumradius), both
    // modes, the three matrices: the mean at 101² against a 4× finer grid
    // (404²). The area-weighted rule (cells crossed by the polygon's
    // boundary evaluated at the centroid of their part inside, weighted by
    // its area) against the plain mean over the cells whose centre is
    // reachable, which counts a boundary cell whole or not at all.
    // Measured (2026-12-20): area-weighted |101² - 404²| 3.0e-5 (Abar, WM1)
    // to 6.0e-4 (B), the plain mean 1.4e-4 to 2.9e-3: 3 to 5 times closer,
    // but not the 1e-4 of issue 11 for B and Kbar, whose kappa* falls like
    // a square root towards the boundary (a leg at its reach: m_i -> 0),
    // which the midpoint rule on the cells next to it over-estimates (the
    // error is one-signed, ~h^1.5).
    let d = Design::with_big_r(1.0, 2.0, 2.0, RReading::Circumradius).unwrap();
    let par = Parallelism::all_cores().unwrap();
    for mode in [WorkingMode::ALL[0], WorkingMode::ALL[1]] {
        let at = |n| maps_on_box(&d, mode, n, &par);
        let (coarse, fine) = (at(101), at(404));
        assert!(
            coarse.edges.as_ref().is_some_and(|e| e.len() > 100),
            "the polygon's boundary cells"
        );
        for s in 0..3 {
            let (c, f) = (coarse.mean_kappa_star()[s], fine.mean_kappa_star()[s]);
            println!(
                "{mode} matrix {s}: area-weighted 101² {c:.7}, 404² {f:.7}, |diff| {:.1e}; plain mean 101² {:.7}, 404² {:.7}, |diff| {:.1e}",
                (c - f).abs(),
                plain(&coarse, s),
                plain(&fine, s),
                (plain(&coarse, s) - plain(&fine, s)).abs()
            );
            let plain_error = (plain(&coarse, s) - plain(&fine, s)).abs();
            assert!(
                (c - f).abs() * 2.5 <= plain_error,
                "{mode} matrix {s}: the area-weighted mean is off by {:.1e}, the plain one by {plain_error:.1e}",
                (c - f).abs()
            );
            if s == 0 && mode == WorkingMode::ALL[0] {
                assert!((c - f).abs() <= 1e-4, "Abar, WM1: {c} at 101² against {f} at 404²");
            }
        }
    }
}

#[test]
fn the_sub_sampled_mean_kappa_star_of_a_3_rpr_is_closer_to_the_fine_grid_than_the_plain_mean() {
    // A 3-RPR's workspace ends where a leg reaches the end of its stroke,
    // where kappa* does not fall to 0 (B is the identity), and at coarse
    // grids what the plain mean gets wrong is mostly the area of the
    // boundary cells (whole or nothing). Each cut cell sub-sampled 8×8 and
    // evaluated at the centroid of its reachable samples
    // (`analysis::edges`) against the plain mean, each at 51² against
    // itself at 204². Measured (2026-12-21): 4.4e-4 against 2.2e-3
    // (symmetric), 1.0e-4 against 2.4e-3 (asymmetric); against one shared
    // 816² reference the gain is 4.5 and 13 times at 51², 2 and 50 at 101²,
    // and gone from 204² on, where both are within 1e-4 (docs/model.md,
    // "Means").
    // (The same rule on the 3-PRR and 3-RRR, whose boundary is a serial
    // singularity, was 2 to 4 times further off than the plain mean for
    // B and Kbar; they keep the plain mean: docs/model.md.)
    let par = Parallelism::all_cores().unwrap();
    for (name, d) in [
        ("symmetric RPR", designs::symmetric_rpr()),
        ("asymmetric RPR", designs::asymmetric_rpr()),
    ] {
        let mode = d.modes()[0];
        let at = |n| maps_on_box(&d, mode, n, &par);
        let (coarse, fine) = (at(51), at(204));
        assert!(
            coarse.edges.as_ref().is_some_and(|e| e.len() > 100),
            "{name}: the sub-sampled boundary cells"
        );
        // Kbar = Abar for a 3-RPR (B = I): one matrix checked.
        {
            let s = 0;
            let (c, f) = (coarse.mean_kappa_star()[s], fine.mean_kappa_star()[s]);
            let plain_error = (plain(&coarse, s) - plain(&fine, s)).abs();
            println!(
                "{name} matrix {s}: sub-sampled 51² {c:.7}, 204² {f:.7}, |diff| {:.1e}; plain |diff| {plain_error:.1e}",
                (c - f).abs()
            );
            assert!(
                (c - f).abs() * 2.5 <= plain_error,
                "{name} matrix {s}: the sub-sampled mean is off by {:.1e}, the plain one by {plain_error:.1e}",
                (c - f).abs()
            );
        }
        // Properties of the family, not of the rule: kappa(B) = 1 and Kbar
        // = Abar, so their means are 1 and Abar's.
        let m = coarse.mean_kappa_star();
        assert_eq!(m[1], 1.0, "{name}: kappa(B) of a 3-RPR");
        assert_eq!(m[2], m[0], "{name}: Kbar = Abar for a 3-RPR");
    }
}
