//! NSGA-II (`analysis::pareto`) on the ZDT test problems (Zitzler, Deb and
//! Thiele, Evolutionary Computation 8(2), 2000), whose Pareto fronts are
//! known in closed form: ZDT1 `f2 = 1 - sqrt(f1)` (convex), ZDT2
//! `f2 = 1 - f1²` (concave), ZDT3 `f2 = 1 - sqrt(f1) - f1·sin(10·pi·f1)`
//! restricted to its non-dominated pieces (disconnected). 30 variables in
//! [0, 1], population 100, 250 generations (25 000 evaluations, the budget
//! of Deb et al. 2002).
//!
//! Tolerances: the IGD against 1000 points of the true front. Published
//! NSGA-II runs at this budget reach IGD about 4e-3 to 6e-3 on ZDT1–ZDT3
//! (e.g. Zhang and Li's MOEA/D comparison, IEEE TEC 2007); the thresholds
//! are 1e-2, so a broken operator fails (measured: crowding removed from the
//! survival step, IGD 1.9e-2; SBX unbounded, non-finite), while seed-to-seed
//! scatter (4.8e-3 to 5.5e-3 here) passes. Also: the front is mutually
//! non-dominated, the run is a deterministic function of the seed on 1 and
//! 2 threads, and the 2-D hypervolume and IGD helpers are checked on
//! hand-made sets.

use isoloci::analysis::pareto::{Evaluation, Settings, dominates, hypervolume_2d, igd, nsga2};
use isoloci::parallel::Parallelism;

fn zdt(which: u8, x: &[f64]) -> Evaluation {
    let f1 = x[0];
    let g = 1.0 + 9.0 * x[1..].iter().sum::<f64>() / (x.len() - 1) as f64;
    let h = match which {
        1 => 1.0 - (f1 / g).sqrt(),
        2 => 1.0 - (f1 / g).powi(2),
        _ => 1.0 - (f1 / g).sqrt() - f1 / g * (10.0 * std::f64::consts::PI * f1).sin(),
    };
    Evaluation {
        objectives: vec![f1, g * h],
        violation: 0.0,
    }
}

/// 1000 points of the true front (for ZDT3, the non-dominated samples of
/// the curve at g = 1).
fn true_front(which: u8) -> Vec<Vec<f64>> {
    let n = if which == 3 { 20_000 } else { 1000 };
    let pts: Vec<Vec<f64>> = (0..n)
        .map(|i| {
            let f1 = i as f64 / (n - 1) as f64;
            let mut x = vec![0.0; 30];
            x[0] = f1;
            zdt(which, &x).objectives
        })
        .collect();
    if which != 3 {
        return pts;
    }
    let e: Vec<Evaluation> = pts
        .iter()
        .map(|p| Evaluation {
            objectives: p.clone(),
            violation: 0.0,
        })
        .collect();
    let nd: Vec<Vec<f64>> = pts
        .iter()
        .enumerate()
        .filter(|(i, _)| !e.iter().any(|o| dominates(o, &e[*i])))
        .map(|(_, p)| p.clone())
        .collect();
    let step = (nd.len() / 1000).max(1);
    nd.into_iter().step_by(step).collect()
}

fn run(which: u8, seed: u64, threads: usize) -> Vec<Vec<f64>> {
    let bounds = vec![(0.0, 1.0); 30];
    let s = Settings {
        population: 100,
        generations: 250,
        seed,
        ..Settings::default()
    };
    let par = Parallelism::threads(threads).unwrap();
    let r = nsga2(&bounds, &|x| zdt(which, x), &s, &par, &|_| {});
    assert_eq!(r.all.len(), 100 * 251);
    r.front.into_iter().map(|i| i.eval.objectives).collect()
}

#[test]
fn nsga2_finds_the_zdt_fronts() {
    for which in [1u8, 2, 3] {
        let reference = true_front(which);
        for seed in [1u64, 2] {
            let front = run(which, seed, 2);
            let d = igd(&reference, &front);
            println!("ZDT{which}, seed {seed}: {} points, IGD {d:.2e}", front.len());
            assert!(d < 1e-2, "ZDT{which}, seed {seed}: IGD {d}");
            // Mutually non-dominated.
            let ev: Vec<Evaluation> = front
                .iter()
                .map(|o| Evaluation {
                    objectives: o.clone(),
                    violation: 0.0,
                })
                .collect();
            for a in &ev {
                assert!(
                    !ev.iter().any(|b| dominates(b, a)),
                    "ZDT{which}: a dominated front point"
                );
            }
        }
    }
}

#[test]
fn nsga2_is_a_function_of_the_seed_whatever_the_threads() {
    let a = run(1, 7, 1);
    let b = run(1, 7, 2);
    assert_eq!(a, b);
    let c = run(1, 8, 2);
    assert_ne!(a, c, "another seed gave the same front");
}

#[test]
fn hypervolume_and_igd_of_hand_made_sets() {
    // Staircase of (0, 1), (0.5, 0.5), (1, 0) against (2, 2):
    // 2·1 + 1.5·0.5 + 1·0.5 = 3.25.
    let f = vec![vec![0.0, 1.0], vec![0.5, 0.5], vec![1.0, 0.0]];
    assert!((hypervolume_2d(&f, [2.0, 2.0]) - 3.25).abs() < 1e-15);
    // A dominated point adds nothing; a point beyond the reference neither.
    let mut g = f.clone();
    g.push(vec![0.6, 0.6]);
    g.push(vec![3.0, -1.0]);
    assert!((hypervolume_2d(&g, [2.0, 2.0]) - 3.25).abs() < 1e-15);
    assert_eq!(igd(&f, &f), 0.0);
    // Constraint domination: feasible beats infeasible whatever the
    // objectives; two infeasible compare by violation; Pareto otherwise.
    let e = |o: [f64; 2], v: f64| Evaluation {
        objectives: o.to_vec(),
        violation: v,
    };
    assert!(dominates(&e([9.0, 9.0], 0.0), &e([0.0, 0.0], 1e-9)));
    assert!(dominates(&e([9.0, 9.0], 0.1), &e([0.0, 0.0], 0.2)));
    assert!(dominates(&e([0.0, 1.0], 0.0), &e([0.0, 2.0], 0.0)));
    assert!(!dominates(&e([0.0, 1.0], 0.0), &e([1.0, 0.0], 0.0)));
    assert!(!dominates(&e([1.0, 1.0], 0.0), &e([1.0, 1.0], 0.0)));
    assert!((igd(&[vec![0.0, 0.0]], &[vec![3.0, 4.0]]) - 5.0).abs() < 1e-15);
}
