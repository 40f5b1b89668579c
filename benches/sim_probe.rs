//! The physics model: one rapier step (steps per second), one world build,
//! and a static probe at one pose (stiffness only: 3 directions × 2 signs;
//! and the full probe with the Jacobian: 12 settles).
//! Target (issue): a stiffness probe in under 50 ms on one core at the
//! accuracy of `tests/sim.rs`.
//!
//! History (Intel Xeon, 2 cores, KVM; `cargo bench --bench sim_probe`):
//! - 2026-12-15: step with the probe settings (1 substep × 32 PGS) 12.4 µs
//!   (80 k steps/s); step with the default dynamics (1 kHz, 1 × 4) 8.1 µs
//!   (123 k steps/s); world build 7.4 µs; stiffness probe 1.58 ms at pose
//!   (0.2, 0.1, 0.3) and 1.57 ms at kappa(Kbar) = 0.105; full probe 3.14 ms.
//!   The whole bench runs in ~20 s.

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use isoloci::sim::{Mechanism, ProbeSettings, SimSettings, probe};
use isoloci::{Design, Pose, WorkingMode};
use std::hint::black_box;
use std::time::Duration;

fn bench(c: &mut Criterion) {
    let design = Design::new(1.0, 2.0, 1.0).unwrap();
    let mode = WorkingMode::new(1).unwrap();
    let pose = Pose::new(0.2, 0.1, 0.3);
    let probe_settings = ProbeSettings::default();

    let mut g = c.benchmark_group("sim_step");
    g.sample_size(10)
        .warm_up_time(Duration::from_millis(500))
        .measurement_time(Duration::from_secs(2));
    g.throughput(Throughput::Elements(1));
    for (name, settings) in [
        ("probe_settings_1x32", probe_settings.resolved(&design)),
        ("default_dynamics_1kHz_1x4", SimSettings::default()),
    ] {
        let mut m = Mechanism::new(&design, pose, mode, &settings).unwrap();
        m.set_wrench([1e-3, 0.0, 0.0]);
        g.bench_function(name, |b| b.iter(|| m.step()));
    }
    g.finish();

    let mut g = c.benchmark_group("sim_build");
    g.sample_size(10)
        .warm_up_time(Duration::from_millis(500))
        .measurement_time(Duration::from_secs(1));
    g.bench_function("mechanism", |b| {
        b.iter(|| Mechanism::new(&design, black_box(pose), mode, &SimSettings::default()).unwrap())
    });
    g.finish();

    let mut g = c.benchmark_group("sim_probe");
    g.sample_size(10)
        .warm_up_time(Duration::from_millis(500))
        .measurement_time(Duration::from_secs(3));
    let stiffness = ProbeSettings {
        jacobian: false,
        ..probe_settings
    };
    g.bench_function("stiffness_probe", |b| {
        b.iter(|| probe(&design, black_box(pose), mode, &stiffness))
    });
    g.bench_function("full_probe", |b| {
        b.iter(|| probe(&design, black_box(pose), mode, &probe_settings))
    });
    let conditioned = Pose::new(0.0, -0.75, 1.1);
    g.bench_function("stiffness_probe_kappa_0.105", |b| {
        b.iter(|| probe(&design, black_box(conditioned), mode, &stiffness))
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
