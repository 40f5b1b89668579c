//! Which designs make the front (`docs/model.md`, "Synthesis"): the
//! candidates no design surely beats, thinned to `front_size`, recomputed at
//! the RDW accuracy of `dexterous_workspace`, and their non-dominated
//! feasible designs less any that a design evaluated surely beats.

use super::super::design_vary::vary;
use super::super::figures::{coarser, error_estimate, grid_for, search};
use super::{Evaluator, FRONT_ACCURACY, Objective, Scored, bits};
use crate::analysis::grid::Matrix;
use crate::analysis::maps::kappa_star_maps_for;
use crate::analysis::pareto::{self, Evaluation, Individual};
use crate::parallel::Parallelism;
use std::collections::HashMap;

/// The estimated error of `at`, the kappa_mean of the design of
/// variables `x` at the evaluator's resolution, from the same mean at the
/// two coarser resolutions of `global_indices` (NaN below 6 cells or where
/// a map fails).
fn kappa_mean_error(ev: &Evaluator, x: &[f64], at: f64) -> f64 {
    let (Some(ms), Ok(design)) = (coarser(ev.resolution), vary(ev.base, &ev.keys, x)) else {
        return f64::NAN;
    };
    let which = Matrix::ALL.map(|m| m == ev.task.matrix);
    let mut coarse = Vec::new();
    for m in ms {
        let grid = grid_for(&design, None, m);
        match kappa_star_maps_for(&design, ev.task.mode, grid, &search(ev.samples), ev.par, &|_| {}, which) {
            Ok(set) => coarse.push((set.mean_kappa_star()[ev.task.matrix.slot()], m)),
            Err(_) => return f64::NAN,
        }
    }
    error_estimate(at, ev.resolution, &coarse)
}

/// The front and how it was drawn.
pub(super) struct Chosen<'a> {
    /// Its designs with their scores (unsorted).
    pub(super) front: Vec<(Individual, Scored)>,
    /// The candidates: designs no other surely beats (the feasible
    /// non-dominated ones where nothing is recomputed).
    pub(super) candidates: usize,
    /// The designs kept after the thinning (recomputed where the RDW is).
    pub(super) kept: Vec<&'a Individual>,
}

/// The front of the designs `all` scored as `scored` during a search at
/// `accuracy` (module docs).
#[allow(clippy::too_many_arguments)]
pub(super) fn choose<'a>(
    ev: &Evaluator,
    scored: &HashMap<Vec<u64>, Scored>,
    all: &'a [Individual],
    accuracy: f64,
    front_size: usize,
    rdw_based: bool,
    par: &Parallelism,
) -> Chosen<'a> {
    let goals = &ev.goals;
    // The candidates: every design evaluated (once each) that no other
    // dominates when its RDW is given the benefit of the doubt (the best
    // end of its bracket): the true front among them survives the search's
    // accuracy.
    let mut seen = std::collections::HashSet::new();
    let distinct: Vec<&Individual> = all.iter().filter(|ind| seen.insert(bits(&ind.x))).collect();
    let scores: Vec<&Scored> = distinct.iter().map(|ind| &scored[&bits(&ind.x)]).collect();
    let refine = accuracy > FRONT_ACCURACY && rdw_based;
    // Each design's objectives with its RDW at the end of its bracket worst
    // for each goal and constraint (as ranked), and at the best end (the
    // benefit of the doubt).
    let pessimistic: Vec<Evaluation> = scores.iter().map(|s| ev.bracket_evaluation(s, false)).collect();
    let (candidates, open_count): (Vec<&Individual>, usize) = if refine {
        // A design can be on the true front only if no design is surely
        // better: none whose worst case dominates its best case.
        let optimistic: Vec<Evaluation> = scores.iter().map(|s| ev.bracket_evaluation(s, true)).collect();
        let open: Vec<usize> = (0..distinct.len())
            .filter(|&i| pessimistic[i].violation == 0.0 || optimistic[i].violation == 0.0)
            .filter(|&i| !(0..distinct.len()).any(|j| j != i && pareto::dominates(&pessimistic[j], &optimistic[i])))
            .collect();
        // Too many to recompute (a dense front: every design within the
        // search's accuracy of it): `front_size` of them, spread along the
        // front by crowding distance on the search's values, always with
        // those the search's values rank unfairly: the best in each
        // objective given the benefit of the doubt, and any whose search
        // found no bad pose.
        let mut forced: Vec<usize> = (0..goals.len())
            .filter_map(|k| {
                (0..open.len())
                    .filter(|&o| optimistic[open[o]].violation == 0.0)
                    .min_by(|&a, &b| {
                        optimistic[open[a]].objectives[k]
                            .total_cmp(&optimistic[open[b]].objectives[k])
                            .then(a.cmp(&b))
                    })
            })
            .collect();
        forced.extend((0..open.len()).filter(|&o| scores[open[o]].rdw_upper == f64::INFINITY));
        let kept = pareto::thin(
            &open.iter().map(|&i| &pessimistic[i]).collect::<Vec<_>>(),
            front_size,
            &forced,
        );
        (kept.into_iter().map(|k| distinct[open[k]]).collect(), open.len())
    } else {
        // The feasible designs no design dominates (a filter, not the full
        // sort: its lists of dominated designs grow as the square).
        let first: Vec<usize> = (0..distinct.len())
            .filter(|&i| pessimistic[i].violation == 0.0)
            .filter(|&i| !(0..distinct.len()).any(|j| pareto::dominates(&pessimistic[j], &pessimistic[i])))
            .collect();
        let kept = pareto::thin(
            &first.iter().map(|&i| &pessimistic[i]).collect::<Vec<_>>(),
            front_size,
            &[],
        );
        (kept.into_iter().map(|k| distinct[first[k]]).collect(), first.len())
    };
    // Then at the RDW accuracy of `dexterous_workspace`, in parallel, and
    // their non-dominated feasible designs.
    let refined: Vec<Scored> = if refine {
        par.map(candidates.len(), |i| {
            let fine = ev.score(&candidates[i].x, FRONT_ACCURACY);
            // A refinement that stopped at its box budget may end below the
            // search's own bound: both are guaranteed lower bounds, so the
            // better one is kept (with the tighter upper bound). Where the
            // refinement converged its value is kept as it is, as
            // `dexterous_workspace` gives it.
            let coarse = &scored[&bits(&candidates[i].x)];
            let slot = Objective::Rdw.slot();
            if fine.rdw_exhausted && coarse.values[slot] > fine.values[slot] {
                let mut s = coarse.clone();
                s.rdw_upper = s.rdw_upper.min(fine.rdw_upper);
                s.rdw_exhausted = true;
                s
            } else {
                fine
            }
        })
    } else {
        candidates.iter().map(|ind| scored[&bits(&ind.x)].clone()).collect()
    };
    let evals: Vec<Evaluation> = refined.iter().map(|s| ev.evaluation(s)).collect();
    let refs: Vec<&Evaluation> = evals.iter().collect();
    let refined_worst: Vec<Evaluation> = refined.iter().map(|s| ev.bracket_evaluation(s, false)).collect();
    let first = pareto::fronts(&refs).into_iter().next().unwrap_or_default();
    // Thinned, the front may hold a design that a design left out surely
    // beats (both near the front, within the search's accuracy): such a
    // design is dropped, so that no design evaluated surely beats a front
    // design (its worst cases, from the search or recomputed, against the
    // front design's best case, with the tighter of the two searches' upper
    // bounds).
    let surely_beaten = |i: usize| -> bool {
        let coarse = &scored[&bits(&candidates[i].x)];
        let mut s = refined[i].clone();
        s.rdw_upper = s.rdw_upper.min(coarse.rdw_upper);
        let up = ev.bracket_evaluation(&s, true);
        pessimistic
            .iter()
            .chain(&refined_worst)
            .any(|p| pareto::dominates(p, &up))
    };
    let mut front: Vec<(Individual, Scored)> = first
        .into_iter()
        .filter(|&i| evals[i].violation == 0.0)
        .filter(|&i| !refine || !surely_beaten(i))
        .map(|i| (candidates[i].clone(), refined[i].clone()))
        .collect();
    if ev.needs(Objective::KappaMean) {
        for (ind, s) in &mut front {
            s.kappa_mean_error = kappa_mean_error(ev, &ind.x, s.values[Objective::KappaMean.slot()]);
        }
    }
    Chosen {
        front,
        candidates: open_count,
        kept: candidates,
    }
}
