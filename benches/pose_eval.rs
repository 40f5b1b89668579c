//! One full pose evaluation: inverse kinematics and the three kappas
//! (kappa(Abar), kappa(B), kappa(Kbar)) — the inner loop of every map.
//! Target (issue 2): >= 10 million evaluations per second on one core.
//!
//! History (Intel Xeon, Sapphire Rapids, 2 cores, KVM; `cargo bench --bench pose_eval`):
//! - 2026-12-13: single 5.5 M poses/s (181 ns); paired 10.6 M poses/s (94 ns).
//! - 2026-12-20, a busier machine, alternating with the old build: old paired
//!   (target-cpu=native) 3.8–4.7 M/s; batch 4.9–5.1 M/s on AVX-512,
//!   3.8–4.0 on AVX2+FMA, 1.5–1.7 on the baseline (libm fma).
//! - 2026-12-21, alternating with the old build: old paired 5.4–5.6 M/s;
//!   batch 6.5–7.1 M/s on AVX-512, 5.0–5.5 on AVX2+FMA, 2.1–2.3 on the
//!   baseline. The 10 M/s target is not met on today's machine, on which
//!   the maps' code of 2026-12-15 runs about half as fast as it did then
//!   (benches/maps.rs).

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use isoloci::cpu::Isa;
use isoloci::{Design, Pose, WorkingMode};
use std::hint::black_box;

fn poses(design: &Design, n: usize) -> Vec<(Pose, WorkingMode)> {
    // A deterministic spread of reachable poses in all modes.
    let mut out = Vec::with_capacity(n);
    let mut k = 0u64;
    while out.len() < n {
        k += 1;
        let f = |s: u64| ((k.wrapping_mul(s) % 1000) as f64 / 1000.0) * 2.0 - 1.0;
        let pose = Pose::new(0.8 * f(7919), 0.8 * f(104_729), 1.5 * f(1_299_709));
        // Consecutive pairs share a mode (the paired benchmark needs it).
        let mode = WorkingMode::ALL[(out.len() / 2) % 8];
        if design.inverse(pose, mode).is_ok() {
            out.push((pose, mode));
        }
    }
    out
}

fn bench(c: &mut Criterion) {
    let design = Design::new(1.0, 2.0, 1.0).unwrap();
    let set = poses(&design, 4096);
    let mut g = c.benchmark_group("pose_eval");
    g.throughput(Throughput::Elements(set.len() as u64));
    g.bench_function("ik_and_three_kappas", |b| {
        b.iter(|| {
            let mut acc = 0.0;
            for &(pose, mode) in &set {
                let k = design.kappas(black_box(pose), mode).unwrap();
                acc += k[0] + k[1] + k[2];
            }
            black_box(acc)
        })
    });
    // The map loops evaluate poses two at a time (same numbers).
    g.bench_function("ik_and_three_kappas_paired", |b| {
        b.iter(|| {
            let mut acc = 0.0;
            for w in set.chunks_exact(2) {
                let (p1, m1) = w[0];
                let (p2, _) = w[1];
                for k in design
                    .kappas_pair([black_box(p1), black_box(p2)], m1)
                    .into_iter()
                    .flatten()
                {
                    acc += k[0] + k[1] + k[2];
                }
            }
            black_box(acc)
        })
    });
    // The kernel the maps use now: P poses per call through the widest
    // instruction set here (src/cpu.rs), one mode per batch; and each
    // instruction set by name. The paired path above is the old kernel,
    // kept as the reference: compare this build's batch with the paired
    // figure of a build with `-C target-cpu=native` (README, "Performance").
    let by_mode: Vec<(WorkingMode, Vec<Pose>)> = WorkingMode::ALL
        .iter()
        .map(|&m| (m, set.iter().filter(|p| p.1 == m).map(|p| p.0).collect()))
        .collect();
    for isa in Isa::available() {
        g.bench_function(format!("ik_and_three_kappas_batch_{}", isa.name()), |b| {
            b.iter(|| {
                let mut acc = 0.0;
                for (mode, poses) in &by_mode {
                    for k in design
                        .kappas_batch_on(isa, black_box(poses), *mode, [true; 3])
                        .into_iter()
                        .flatten()
                    {
                        acc += k[0] + k[1] + k[2];
                    }
                }
                black_box(acc)
            })
        });
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
