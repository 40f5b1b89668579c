//! The issue-3 performance targets, on the paper's design (r = 1, l = 2,
//! R = 2 read as the circumradius):
//! - `figure_set`: the kappa* maps of Abar, B and Kbar in WM1 and WM2 on
//!   201×201 cells, kappa accurate to 1e-6 (the default search); target
//!   < 1 s wall on the 2-core machine.
//! - `r_over_r_sweep`: R/r from 0.25 to 4 by 0.05, WM1 and WM2, all three
//!   matrices, 101×101 cells, plus the exact workspace area; target < 20 s.
//!
//! Both use one pool of all cores, as `isoloci run` does.
//!
//! - `figure_set_end_to_end`: the figure set as a user runs it, six
//!   `kappa_map` studies (`benches/figure_set.toml`) with every file written.
//!
//! History (Intel Xeon, Sapphire Rapids, 2 cores, KVM; `cargo bench --bench maps`):
//! - 2026-12-15: figure set 641 ms (target < 1 s); sweep 11.4 s (target < 20 s).
//! - 2026-12-20, a busier machine, old and new builds alternating: figure set
//!   1.58–1.98 s (a443d81, target-cpu=native) and 1.33–1.46 s (run-time
//!   dispatch, AVX-512 here); end to end 1.96 s.
//! - 2026-12-21, alternating with a443d81 (target-cpu=native): figure set
//!   1.24–1.28 s (a443d81) and 1.12–1.15 s (this build, with the probes of
//!   the cells near the top and the exact-area boundary cells, which the
//!   old build did not have). The commit that measured 641 ms (34ec6c6)
//!   took 1.37–1.60 s beside them, in a busier hour: the machine is about
//!   twice as slow as on 2026-12-15, and the targets above are not met on
//!   it (the sweep's < 20 s is, at 18–19 s).

use criterion::{Criterion, criterion_group, criterion_main};
use isoloci::analysis::grid::Grid;
use isoloci::analysis::maps::{Search, kappa_star_maps};
use isoloci::app::progress::Silent;
use isoloci::app::run::{RunOptions, run};
use isoloci::app::scenario::Scenario;
use isoloci::kinematics::workspace::{default_box, exact_area};
use isoloci::parallel::Parallelism;
use isoloci::{Design, RReading, WorkingMode};
use std::hint::black_box;
use std::time::Duration;

fn grid(design: &Design, n: usize) -> Grid {
    let [x0, x1, y0, y1] = default_box(design);
    Grid::new(x0, x1, y0, y1, n, n)
}

fn figure_set(c: &mut Criterion) {
    let design = Design::with_big_r(1.0, 2.0, 2.0, RReading::Circumradius).unwrap();
    let g = grid(&design, 201);
    let search = Search::default();
    let par = Parallelism::all_cores().unwrap();
    let mut group = c.benchmark_group("maps");
    group.sample_size(10).measurement_time(Duration::from_secs(10));
    group.bench_function("figure_set_3x2_201", |b| {
        b.iter(|| {
            let mut acc = 0.0;
            for mode in [WorkingMode::ALL[0], WorkingMode::ALL[1]] {
                let set = kappa_star_maps(&design, mode, g, &search, &par, &|_| {}).unwrap();
                acc += set.mean_kappa_star().iter().sum::<f64>();
            }
            black_box(acc)
        })
    });
    group.finish();
}

fn sweep(c: &mut Criterion) {
    let search = Search::default();
    let par = Parallelism::all_cores().unwrap();
    let designs: Vec<Design> = (0..=75)
        .map(|k| Design::with_big_r(1.0, 2.0, 0.25 + 0.05 * k as f64, RReading::Circumradius).unwrap())
        .collect();
    let mut group = c.benchmark_group("maps");
    group.sample_size(10).measurement_time(Duration::from_secs(120));
    group.bench_function("r_over_r_sweep_76x2x3_101", |b| {
        b.iter(|| {
            let mut acc = 0.0;
            for d in &designs {
                acc += exact_area(d).expect("the paper's design has an exact area");
                for mode in [WorkingMode::ALL[0], WorkingMode::ALL[1]] {
                    let set = kappa_star_maps(d, mode, grid(d, 101), &search, &par, &|_| {}).unwrap();
                    acc += set.mean_kappa_star().iter().sum::<f64>();
                }
            }
            black_box(acc)
        })
    });
    group.finish();
}

/// The figure set as a user runs it: `isoloci run benches/figure_set.toml`,
/// six kappa_map studies with every file written.
fn figure_set_end_to_end(c: &mut Criterion) {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("benches/figure_set.toml");
    let scenario = Scenario::load(&path).expect("the benchmark's scenario loads");
    let dir = tempfile::tempdir().expect("a temporary folder");
    let out = dir.path().join("figure_set");
    let par = Parallelism::all_cores().unwrap();
    let options = RunOptions {
        par: &par,
        progress: &Silent,
    };
    let mut group = c.benchmark_group("maps");
    group.sample_size(10).measurement_time(Duration::from_secs(20));
    group.bench_function("figure_set_end_to_end", |b| {
        b.iter(|| black_box(run(&scenario, &out, &options, |_| {}).expect("the run completes")))
    });
    group.finish();
}

criterion_group!(benches, figure_set, figure_set_end_to_end, sweep);
criterion_main!(benches);
