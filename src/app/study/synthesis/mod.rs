//! `kind = "synthesis"`: Pareto fronts of a symmetric design family
//! (`docs/model.md`, "Design synthesis"). NSGA-II
//! ([`crate::analysis::pareto`]) varies numeric keys of the study's
//! `[design]` within bounds; each design is scored on two or three of
//!
//! | objective | what | computed as |
//! |---|---|---|
//! | `rdw` | the regular dexterous workspace's size (m) | [`crate::analysis::dexterous::rdw`], as `dexterous_workspace` |
//! | `S` | workspace area (m²) | as `global_indices` (exact polygon, or the refined estimate) |
//! | `kappa_mean` | mean kappa* of `matrix` | as `global_indices` at the study's `resolution` |
//! | `footprint` | π·R_f² (m²) | [`crate::analysis::dexterous::footprint`] |
//! | `max_force` | largest \|f_i\| over the RDW's sample poses under (1 N, 0, 0), (0, 1 N, 0), (0, 0, L·1 N) | `eval` at those poses |
//! | `max_compliance` | largest eigenvalue of T·C·T, T = diag(1, 1, L), over the same poses (m/N) | `eval` with the study's `k` |
//!
//! with constraints (`"rdw >= 0.5"`). The front is the non-dominated
//! feasible set of every design evaluated, thinned to `front_size` (default
//! the population) by NSGA-II's survival. During the search the RDW is computed
//! to `search_accuracy` (default 3e-3) of the design size, a guaranteed
//! lower bound all the same; the front is then recomputed at 1e-4 (as
//! `dexterous_workspace` does) and its non-dominated designs kept, so that
//! every number written for the front is what the ordinary studies give.

mod figures;
mod front;
mod out;

use figures::{short, what_goals};

use super::design_vary::{variable_keys, vary};
use super::dexterous_workspace::{ShapeKey, rdw_figure, rdw_picture, rdw_title, task_of};
use super::figures::{grid_for, md_images, search, written};
use super::kappa_map::STAR_MAP;
pub(super) use super::objectives::{Objective, objective_names};
use super::objectives::{effort, names};
use super::{Common, Ctx, RunsOn, Shared, Spec, StudyError, StudyOutput, files};
use crate::analysis::dexterous::{Task, footprint, footprint_radius, rdw, rdw_with_budget, tolerance};
use crate::analysis::grid::Matrix;
use crate::analysis::maps::{Indices, kappa_star_maps_for};
use crate::analysis::pareto::{self, Evaluation};
use crate::app::format::{MatrixKey, Mode};
use crate::app::keys::{Fixed, KeyError, MapRule, OrientationRule, Stiffness, check_map_cost_of};
use crate::app::output::{Csv, num, write_json};
use crate::kinematics::design::Design;
use crate::kinematics::workspace::{AREA_TOLERANCE, area_estimate, exact_area};
use crate::plot::{self, Marker, Series};
use front::Chosen;
use out::{Fixed2, FrontRow, Out};
use serde::Deserialize;
use std::collections::{BTreeMap, HashMap};
use std::sync::Mutex;

/// One objective and its sense.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Goal {
    obj: Objective,
    maximise: bool,
}

/// A constraint `name >= value` or `name <= value`.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Constraint {
    obj: Objective,
    at_least: bool,
    value: f64,
}

/// `kind = "synthesis"`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Synthesis {
    /// Design keys and their bounds `[lo, hi]`.
    pub variables: BTreeMap<String, Fixed<2>>,
    /// `"max:NAME"` or `"min:NAME"`, two or three.
    pub objectives: Vec<String>,
    /// Working mode of the RDW and the indices.
    pub mode: Mode,
    /// Matrix of the RDW and of kappa_mean.
    pub matrix: MatrixKey,
    /// The RDW's least kappa.
    pub kappa_min: f64,
    /// The RDW's orientation range (degrees).
    pub theta_range_deg: Fixed<2>,
    /// The RDW's centre (m), default O.
    #[serde(default)]
    pub centre: Option<Fixed<2>>,
    /// `"disk"` (default) or `"square"`.
    #[serde(default)]
    pub shape: Option<ShapeKey>,
    /// Population (even, default 48).
    #[serde(default)]
    pub population: Option<usize>,
    /// Generations after the first (default 40).
    #[serde(default)]
    pub generations: Option<usize>,
    /// Seed (default 1).
    #[serde(default)]
    pub seed: Option<u64>,
    /// `"NAME >= value"` or `"NAME <= value"`.
    #[serde(default)]
    pub constraints: Vec<String>,
    /// Actuator stiffness for max_compliance (default 1e4).
    #[serde(default)]
    pub k: Option<Stiffness>,
    /// RDW sample poses for the effort objectives: `[rings, orientations]`
    /// (default [4, 5]).
    #[serde(default)]
    pub effort_samples: Option<[usize; 2]>,
    /// The RDW's accuracy during the search, relative to the design size
    /// (default 3e-3; the front is recomputed at 1e-4).
    #[serde(default)]
    pub search_accuracy: Option<f64>,
    /// The most designs the front may have (default: the population where
    /// the RDW is recomputed at 1e-4, all of them otherwise): the candidates
    /// beyond it are thinned by crowding distance.
    #[serde(default)]
    pub front_size: Option<usize>,
}

/// The most evaluations a study may ask for: the front's selection compares
/// every pair of designs (4e8 comparisons at this limit), and an RDW costs
/// about 50 ms (20 000 of them: about 8 minutes on 2 cores).
const MAX_EVALUATIONS: usize = 20_000;
const DEFAULT_K: f64 = 1e4;
const FRONT_ACCURACY: f64 = 1e-4;
/// The RDW's accuracy during the search, relative to R_f: the ranking
/// needs less than the front's 1e-4, and the search's cost is about
/// inversely proportional to it.
const DEFAULT_SEARCH_ACCURACY: f64 = 3e-3;
/// Boxes one RDW search may examine during the search (about 0.7 s): a
/// design whose RDW is that costly is ranked by the guaranteed lower bound
/// reached. The front is recomputed with the full budget of
/// `dexterous_workspace` ([`crate::analysis::dexterous::MAX_BOXES`]).
const SEARCH_BOXES: usize = 200_000;

impl Synthesis {
    fn task(&self, design: &Design) -> Result<Task, KeyError> {
        task_of(
            design,
            self.mode,
            self.matrix,
            self.kappa_min,
            self.theta_range_deg,
            self.centre,
            self.shape,
        )
    }

    fn goals(&self) -> Result<Vec<Goal>, KeyError> {
        if !(2..=3).contains(&self.objectives.len()) {
            return Err(KeyError::new(
                "objectives",
                format!(
                    "{} objectives (expected two or three, each \"max:NAME\" or \"min:NAME\", NAME one of {})",
                    self.objectives.len(),
                    names()
                ),
            ));
        }
        let mut goals: Vec<Goal> = Vec::new();
        for o in &self.objectives {
            let (sense, name) = o.split_once(':').unwrap_or(("", o));
            let maximise = match sense.trim() {
                "max" => true,
                "min" => false,
                _ => {
                    return Err(KeyError::new(
                        "objectives",
                        format!("{o:?} (expected \"max:NAME\" or \"min:NAME\")"),
                    ));
                }
            };
            let obj = Objective::of(name.trim()).ok_or_else(|| {
                KeyError::new(
                    "objectives",
                    format!(
                        "{o:?}: unknown objective {:?} (expected one of {})",
                        name.trim(),
                        names()
                    ),
                )
            })?;
            if goals.iter().any(|g| g.obj == obj) {
                return Err(KeyError::new("objectives", format!("{} is named twice", obj.name())));
            }
            goals.push(Goal { obj, maximise });
        }
        Ok(goals)
    }

    fn constraints(&self) -> Result<Vec<Constraint>, KeyError> {
        self.constraints
            .iter()
            .map(|c| {
                let bad = || {
                    KeyError::new(
                        "constraints",
                        format!(
                            "{c:?} (expected \"NAME >= value\" or \"NAME <= value\", NAME one of {})",
                            names()
                        ),
                    )
                };
                let (name, at_least, value) = if let Some((a, b)) = c.split_once(">=") {
                    (a, true, b)
                } else if let Some((a, b)) = c.split_once("<=") {
                    (a, false, b)
                } else {
                    return Err(bad());
                };
                let obj = Objective::of(name.trim()).ok_or_else(bad)?;
                let value: f64 = value.trim().parse().map_err(|_| bad())?;
                if !value.is_finite() {
                    return Err(bad());
                }
                Ok(Constraint { obj, at_least, value })
            })
            .collect()
    }

    fn population(&self) -> usize {
        self.population.unwrap_or(48)
    }

    fn generations(&self) -> usize {
        self.generations.unwrap_or(40)
    }

    fn effort_samples(&self) -> [usize; 2] {
        self.effort_samples.unwrap_or([4, 5])
    }

    fn search_accuracy(&self) -> f64 {
        self.search_accuracy.unwrap_or(DEFAULT_SEARCH_ACCURACY)
    }

    fn k(&self) -> [f64; 3] {
        self.k.map_or([DEFAULT_K; 3], Stiffness::values)
    }
}

impl Spec for Synthesis {
    const KIND: &'static str = "synthesis";
    const SHARED: Shared = Shared {
        r_is: true,
        map: Some(MapRule {
            resolution: 41,
            bounds: false,
            ..STAR_MAP
        }),
        orientation: OrientationRule::None,
    };
    const RUNS_ON: RunsOn = RunsOn::Symmetric;

    fn validate(&self, common: &Common, design: &Design) -> Result<(), KeyError> {
        self.task(design)?;
        let goals = self.goals()?;
        self.constraints()?;
        let allowed = variable_keys(design);
        if self.variables.is_empty() {
            return Err(KeyError::new(
                "variables",
                format!(
                    "none given (expected {{ KEY = [lo, hi] }}, KEY one of {})",
                    allowed.join(", ")
                ),
            ));
        }
        for (k, b) in &self.variables {
            if !allowed.contains(&k.as_str()) {
                return Err(KeyError::new(
                    "variables",
                    format!(
                        "{k:?} is not a numeric key of {} (expected one of {})",
                        super::what_design(design),
                        allowed.join(", ")
                    ),
                ));
            }
            let [lo, hi] = b.0;
            if !(lo.is_finite() && hi.is_finite() && lo < hi) {
                return Err(KeyError::new(
                    "variables",
                    format!("{k} = [{lo}, {hi}] (expected finite bounds [lo, hi] with lo < hi)"),
                ));
            }
            // Each end, the other keys as the design gives them, must make
            // a design (combinations that cannot are infeasible at run time).
            for v in [lo, hi] {
                if let Err(e) = vary(design, std::slice::from_ref(k), &[v]) {
                    return Err(KeyError::new(
                        "variables",
                        format!("{k} = [{lo}, {hi}]: at {k} = {v} the design cannot be built ({e})"),
                    ));
                }
            }
        }
        let (np, ng) = (self.population(), self.generations());
        if !(4..=10_000).contains(&np) || np % 2 != 0 {
            return Err(KeyError::new(
                "population",
                format!("{np} (expected an even number in 4..=10000)"),
            ));
        }
        if ng > 100_000 || np * (ng + 1) > MAX_EVALUATIONS {
            return Err(KeyError::new(
                "generations",
                format!(
                    "{ng} generations of {np} designs: {} evaluations (expected at most {MAX_EVALUATIONS})",
                    np * (ng + 1)
                ),
            ));
        }
        if let Some(fs) = self.front_size
            && !(3..=MAX_EVALUATIONS).contains(&fs)
        {
            return Err(KeyError::new(
                "front_size",
                format!("{fs} (expected a number of designs in 3..={MAX_EVALUATIONS})"),
            ));
        }
        let [rings, thetas] = self.effort_samples();
        if !(1..=50).contains(&rings) || !(1..=50).contains(&thetas) {
            return Err(KeyError::new(
                "effort_samples",
                format!("[{rings}, {thetas}] (expected [rings, orientations], each in 1..=50)"),
            ));
        }
        let acc = self.search_accuracy();
        if !(FRONT_ACCURACY..=0.1).contains(&acc) {
            return Err(KeyError::new(
                "search_accuracy",
                format!("{acc} (expected a fraction of the design size in [1e-4, 0.1])"),
            ));
        }
        if let Some(k) = self.k {
            k.check()?;
        }
        if goals.iter().any(|g| g.obj == Objective::KappaMean)
            || self.constraints()?.iter().any(|c| c.obj == Objective::KappaMean)
        {
            let map = common.map();
            check_map_cost_of(map.samples_of((np * (ng + 1)) as f64), map.cost_key())?;
        }
        Ok(())
    }

    fn provides(&self, _: &Common) -> Vec<String> {
        let mut v: Vec<String> = self.variables.keys().cloned().collect();
        let goals = self.goals().unwrap_or_default();
        let cons = self.constraints().unwrap_or_default();
        let needs = |o: Objective| goals.iter().any(|g| g.obj == o) || cons.iter().any(|c| c.obj == o);
        v.extend(goals.iter().map(|g| g.obj.name().to_string()));
        v.extend(
            Objective::ALL
                .into_iter()
                .filter(|&o| needs(o) && !goals.iter().any(|g| g.obj == o))
                .map(|o| o.name().to_string()),
        );
        if Objective::ALL.into_iter().any(|o| o.needs_rdw() && needs(o)) {
            v.push("rdw_upper".into());
        }
        if needs(Objective::KappaMean) {
            v.push("kappa_mean_error".into());
        }
        v
    }

    fn outputs(&self, common: &Common) -> Vec<String> {
        let name = &common.name;
        let mut v = files(name, &["csv", "json"]);
        v.push(format!("{name}_all.csv"));
        let n = self.objectives.len();
        for (a, b) in pairs(n) {
            v.extend(files(&format!("{name}_front_{a}_{b}"), &["png", "svg"]));
        }
        v.extend(files(&format!("{name}_front"), &["png", "svg"]));
        for r in REPRESENTATIVES {
            v.extend(files(&format!("{name}_{r}"), &["png", "svg"]));
        }
        v.extend(files(&format!("{name}_representatives"), &["png", "svg"]));
        v
    }

    fn run(&self, ctx: &Ctx, common: &Common) -> Result<StudyOutput, StudyError> {
        run(ctx, common, self)
    }
}

/// A design's variables as bits: the key of its score.
fn bits(x: &[f64]) -> Vec<u64> {
    x.iter().map(|v| v.to_bits()).collect()
}

const REPRESENTATIVES: [&str; 3] = ["extreme1", "knee", "extreme2"];

/// Objective index pairs of the pairwise front figures (three objectives).
fn pairs(n: usize) -> Vec<(usize, usize)> {
    // Objectives 1 and 2 are `<name>_front`.
    if n == 3 { vec![(1, 3), (2, 3)] } else { Vec::new() }
}

/// What one design scored: every objective computed (NaN where not), the
/// RDW's bracket, and why it is infeasible when it is.
#[derive(Debug, Clone, PartialEq)]
struct Scored {
    values: [f64; 6],
    rdw_upper: f64,
    /// Whether the RDW search stopped at its box budget.
    rdw_exhausted: bool,
    /// The estimated error of kappa_mean (front designs only, else NaN).
    kappa_mean_error: f64,
    failure: Option<String>,
}

struct Evaluator<'a> {
    base: &'a Design,
    keys: Vec<String>,
    goals: Vec<Goal>,
    constraints: Vec<Constraint>,
    task: Task,
    resolution: usize,
    samples: Option<usize>,
    k: [f64; 3],
    effort: [usize; 2],
    par: &'a crate::parallel::Parallelism,
}

impl Evaluator<'_> {
    fn needs(&self, o: Objective) -> bool {
        self.goals.iter().any(|g| g.obj == o) || self.constraints.iter().any(|c| c.obj == o)
    }

    fn score(&self, x: &[f64], accuracy: f64) -> Scored {
        let mut values = [f64::NAN; 6];
        let mut out = Scored {
            values,
            rdw_upper: f64::NAN,
            rdw_exhausted: false,
            kappa_mean_error: f64::NAN,
            failure: None,
        };
        let design = match vary(self.base, &self.keys, x) {
            Ok(d) => d,
            Err(e) => {
                out.failure = Some(format!("the design cannot be built: {e}"));
                return out;
            }
        };
        let fail = |mut out: Scored, why: String| {
            out.failure = Some(why);
            out
        };
        if self.needs(Objective::Footprint) {
            match footprint(&design) {
                Some(f) => values[Objective::Footprint.slot()] = f,
                None => return fail(out, "no footprint: two rails are parallel".into()),
            }
        }
        if self.needs(Objective::S) {
            values[Objective::S.slot()] =
                exact_area(&design).unwrap_or_else(|| area_estimate(&design, self.task.mode, AREA_TOLERANCE).area);
        }
        if self.needs(Objective::KappaMean) {
            let grid = grid_for(&design, None, self.resolution);
            let which = Matrix::ALL.map(|m| m == self.task.matrix);
            match kappa_star_maps_for(
                &design,
                self.task.mode,
                grid,
                &search(self.samples),
                self.par,
                &|_| {},
                which,
            ) {
                Ok(set) => values[Objective::KappaMean.slot()] = Indices::of(&set, self.task.matrix).kappa_mean,
                Err(e) => return fail(out, format!("the map failed: {e}")),
            }
        }
        if [Objective::Rdw, Objective::MaxForce, Objective::MaxCompliance]
            .iter()
            .any(|&o| self.needs(o))
        {
            let tol = accuracy * footprint_radius(&design).unwrap_or_else(|| design.scale());
            let r = if accuracy == FRONT_ACCURACY {
                rdw(&design, &self.task, tol)
            } else {
                rdw_with_budget(&design, &self.task, tol, SEARCH_BOXES)
            };
            out.rdw_exhausted = r.budget_exhausted;
            values[Objective::Rdw.slot()] = r.radius;
            out.rdw_upper = r.upper;
            if (self.needs(Objective::MaxForce) || self.needs(Objective::MaxCompliance)) && r.radius <= 0.0 {
                out.values = values;
                return fail(out, "the RDW is empty: no effort to measure".into());
            }
            if self.needs(Objective::MaxForce) || self.needs(Objective::MaxCompliance) {
                match effort(&design, &self.task, r.radius, self.effort, self.k) {
                    Some((f, c)) => {
                        values[Objective::MaxForce.slot()] = f;
                        values[Objective::MaxCompliance.slot()] = c;
                    }
                    None => {
                        out.values = values;
                        return fail(out, "the RDW is empty: no effort to measure".into());
                    }
                }
            }
        }
        out.values = values;
        out
    }

    fn evaluation(&self, s: &Scored) -> Evaluation {
        self.evaluation_as(s, None)
    }

    /// [`Self::evaluation`] with the RDW anywhere in its bracket `[rdw,
    /// rdw_upper]`: at the end best for each goal and constraint (`best`),
    /// or the worst. (The effort objectives are taken as computed, at the
    /// RDW's lower bound.)
    fn bracket_evaluation(&self, s: &Scored, best: bool) -> Evaluation {
        self.evaluation_as(s, Some(best))
    }

    fn evaluation_as(&self, s: &Scored, bracket: Option<bool>) -> Evaluation {
        let lo = s.values[Objective::Rdw.slot()];
        // No bad pose found (a search stopped early): unbounded.
        let up = if s.rdw_upper == f64::INFINITY {
            1e300
        } else if s.rdw_upper.is_nan() {
            lo
        } else {
            s.rdw_upper.max(lo)
        };
        // The value of `o` for a quantity that prefers it large (or small).
        let value = |o: Objective, large: bool| match (o, bracket) {
            (Objective::Rdw, Some(best)) => {
                if best == large {
                    up
                } else {
                    lo
                }
            }
            _ => s.values[o.slot()],
        };
        let objectives: Vec<f64> = self
            .goals
            .iter()
            .map(|g| {
                let v = value(g.obj, g.maximise);
                if !v.is_finite() {
                    0.0
                } else if g.maximise {
                    -v
                } else {
                    v
                }
            })
            .collect();
        if s.failure.is_some() || self.goals.iter().any(|g| !s.values[g.obj.slot()].is_finite()) {
            // Worse than any constraint's shortfall can be.
            return Evaluation {
                objectives,
                violation: 1e300,
            };
        }
        let violation = self
            .constraints
            .iter()
            .map(|c| {
                let v = value(c.obj, c.at_least);
                let short = if c.at_least { c.value - v } else { v - c.value };
                if v.is_nan() {
                    1e6
                } else {
                    short.max(0.0) / c.value.abs().max(1e-12)
                }
            })
            .sum();
        Evaluation { objectives, violation }
    }
}

fn run(ctx: &Ctx, common: &Common, spec: &Synthesis) -> Result<StudyOutput, StudyError> {
    let name = &common.name;
    let invalid = |e: KeyError| StudyError::Invalid(format!("{}: {}", e.key, e.message));
    let task = spec.task(ctx.design).map_err(invalid)?;
    let goals = spec.goals().map_err(invalid)?;
    let constraints = spec.constraints().map_err(invalid)?;
    let keys: Vec<String> = spec.variables.keys().cloned().collect();
    let bounds: Vec<(f64, f64)> = spec.variables.values().map(|b| (b.0[0], b.0[1])).collect();
    let map = common.map();
    let ev = Evaluator {
        base: ctx.design,
        keys: keys.clone(),
        goals: goals.clone(),
        constraints,
        task,
        resolution: map.resolution,
        samples: map.samples,
        k: spec.k(),
        effort: spec.effort_samples(),
        par: ctx.par,
    };
    let settings = pareto::Settings {
        population: spec.population(),
        generations: spec.generations(),
        seed: spec.seed.unwrap_or(1),
        ..pareto::Settings::default()
    };
    let accuracy = spec.search_accuracy();
    // What each design scored, by its variables' bits (the optimiser keeps
    // only the minimised objectives).
    let scored: Mutex<HashMap<Vec<u64>, Scored>> = Mutex::new(HashMap::new());
    ctx.progress.start(name, settings.generations as u64 + 2);
    let run = pareto::nsga2(
        &bounds,
        &|x| {
            let s = ev.score(x, accuracy);
            let e = ev.evaluation(&s);
            scored.lock().expect("no panics while held").insert(bits(x), s);
            e
        },
        &settings,
        ctx.par,
        &|_| ctx.progress.advance(1),
    );
    let scored = scored.into_inner().expect("no panics while held");
    // The front again at the RDW accuracy of `dexterous_workspace`, in
    // parallel, and its non-dominated designs.
    let rdw_based = Objective::ALL.into_iter().any(|o| o.needs_rdw() && ev.needs(o));
    // By default a front recomputed at 1e-4 (the RDW's) is thinned to the
    // population, and a front of exact values is kept whole.
    let front_size = spec
        .front_size
        .unwrap_or(if rdw_based { settings.population } else { usize::MAX });
    let Chosen {
        mut front,
        candidates: open_count,
        kept: candidates,
    } = front::choose(&ev, &scored, &run.all, accuracy, front_size, rdw_based, ctx.par);
    ctx.progress.advance(1);
    let g0 = goals[0];
    front.sort_by(|a, b| a.1.values[g0.obj.slot()].total_cmp(&b.1.values[g0.obj.slot()]));
    let reps = pareto::extremes_and_knee(&front.iter().map(|f| ev.evaluation(&f.1).objectives).collect::<Vec<_>>());

    // Files.
    let mut header: Vec<String> = keys.clone();
    header.extend(goals.iter().map(|g| g.obj.name().to_string()));
    let extra: Vec<Objective> = Objective::ALL
        .into_iter()
        .filter(|&o| ev.needs(o) && !goals.iter().any(|g| g.obj == o))
        .collect();
    header.extend(extra.iter().map(|o| o.name().to_string()));
    let has_rdw = rdw_based;
    if has_rdw {
        header.push("rdw_upper".into());
    }
    let row_of = |x: &[f64], s: &Scored| -> Vec<f64> {
        let mut r: Vec<f64> = x.to_vec();
        r.extend(goals.iter().map(|g| s.values[g.obj.slot()]));
        r.extend(extra.iter().map(|o| s.values[o.slot()]));
        if has_rdw {
            r.push(s.rdw_upper);
        }
        r
    };
    let hdr: Vec<&str> = header.iter().map(String::as_str).collect();
    let has_err = ev.needs(Objective::KappaMean);
    let mut csv = Csv::new(&[hdr.as_slice(), if has_err { &["kappa_mean_error"] } else { &[] }].concat());
    for (ind, s) in &front {
        csv.nums(
            &[
                row_of(&ind.x, s),
                has_err.then_some(s.kappa_mean_error).into_iter().collect(),
            ]
            .concat(),
        );
    }
    let csv_name = format!("{name}.csv");
    csv.write(&ctx.dir.join(&csv_name))?;
    let mut all_hdr = hdr.clone();
    all_hdr.extend(["generation", "feasible"]);
    let mut all = Csv::new(&all_hdr);
    let mut infeasible = 0;
    for ind in &run.all {
        let s = &scored[&bits(&ind.x)];
        let feasible = ind.eval.violation == 0.0;
        infeasible += usize::from(!feasible);
        let mut cells: Vec<String> = row_of(&ind.x, s).into_iter().map(num).collect();
        cells.push(ind.generation.to_string());
        cells.push(crate::app::csv::flag(feasible));
        all.row(&cells);
    }
    let all_name = format!("{name}_all.csv");
    all.write(&ctx.dir.join(&all_name))?;

    let front_rows: Vec<FrontRow> = front
        .iter()
        .map(|(ind, s)| FrontRow {
            variables: keys.iter().cloned().zip(ind.x.iter().copied()).collect(),
            objectives: goals
                .iter()
                .map(|g| g.obj)
                .chain(extra.iter().copied())
                .map(|o| (o.name(), s.values[o.slot()]))
                .collect(),
            rdw_upper: has_rdw.then_some(s.rdw_upper),
            kappa_mean_error: has_err.then_some(s.kappa_mean_error),
            generation: ind.generation,
        })
        .collect();
    let out = Out {
        variables: &spec.variables.iter().map(|(k, v)| (k.clone(), Fixed2(v.0))).collect(),
        objectives: &spec.objectives,
        constraints: &spec.constraints,
        mode: i64::from(task.mode.number()),
        matrix: task.matrix.to_string(),
        r_is: ctx.design.paper().map(|p| p.reading.as_str()),
        kappa_min: task.kappa_min,
        theta_range_deg: task.theta.map(f64::to_degrees),
        centre: task.centre,
        shape: task.shape.as_str(),
        population: settings.population,
        generations: settings.generations,
        seed: settings.seed,
        k: ev.k,
        effort_samples: ev.effort,
        search_accuracy: accuracy,
        front_accuracy: FRONT_ACCURACY,
        front_size: (front_size < usize::MAX).then_some(front_size),
        candidates: open_count,
        resolution: ev.resolution,
        evaluations: run.all.len(),
        infeasible,
        front: front_rows,
        representatives: if front.is_empty() {
            BTreeMap::new()
        } else {
            REPRESENTATIVES.iter().copied().zip(reps.iter().copied()).collect()
        },
    };
    let json_name = format!("{name}.json");
    write_json(&ctx.dir.join(&json_name), &out)?;
    let mut files = vec![csv_name, json_name, all_name];

    // The representatives' designs and RDWs: the same search as the
    // refinement's (the same radius), and its witness for the figures.
    let mut chosen = Vec::new();
    for (label, &i) in REPRESENTATIVES.iter().zip(&reps) {
        let Some((ind, s)) = front.get(i) else { continue };
        let design = vary(ctx.design, &keys, &ind.x).map_err(StudyError::Invalid)?;
        let r = rdw(&design, &task, tolerance(&design));
        chosen.push((*label, i, ind, s, design, r));
    }
    let thumbs: Vec<plot::Thumb> = chosen
        .iter()
        .map(|(label, _, ind, _, design, r)| figures::thumbnail(label, &keys, &ind.x, design, &task, r))
        .collect();
    // The front figure(s).
    let value = |i: usize, o: Objective| front[i].1.values[o.slot()];
    let figure = |a: usize, b: usize, stem: String| -> Result<Vec<String>, StudyError> {
        let (oa, ob) = (goals[a].obj, goals[b].obj);
        let mut idx: Vec<usize> = (0..front.len()).collect();
        idx.sort_by(|&i, &j| value(i, oa).total_cmp(&value(j, oa)));
        let series = vec![Series {
            name: format!("front ({} designs)", front.len()),
            x: idx.iter().map(|&i| value(i, oa)).collect(),
            y: idx.iter().map(|&i| value(i, ob)).collect(),
        }];
        let markers: Vec<Marker> = REPRESENTATIVES
            .iter()
            .zip(&reps)
            .map(|(label, &i)| Marker {
                x: value(i, oa),
                label: label.to_string(),
                claimed: false,
            })
            .collect();
        let mut title = format!(
            "{name}: Pareto front, {} — {} over {}",
            what_goals(&goals),
            super::what_design(ctx.design),
            keys.join(", ")
        );
        if goals.len() > 2 {
            title += &format!(" ({} against {})", ob.name(), oa.name());
        }
        // The thumbnails in the chart's order, left to right.
        let mut order: Vec<usize> = (0..thumbs.len()).collect();
        order.sort_by(|&p, &q| value(chosen[p].1, oa).total_cmp(&value(chosen[q].1, oa)));
        let sorted: Vec<plot::Thumb> = order.iter().map(|&k| thumbs[k].clone()).collect();
        written(
            plot::pareto_front(
                &series,
                &oa.label(Some(ctx.design.family())),
                &ob.label(Some(ctx.design.family())),
                &title,
                &markers,
                goals.len() > 2,
                &sorted,
                &ctx.dir.join(stem),
            ),
            ctx.dir,
        )
    };
    if !front.is_empty() {
        files.extend(figure(0, 1, format!("{name}_front"))?);
        for (a, b) in pairs(goals.len()) {
            files.extend(figure(a - 1, b - 1, format!("{name}_front_{a}_{b}"))?);
        }
    }
    // The representatives' RDW over their worst-kappa maps.
    let mut rep_rows = String::new();
    let mut rep_images = String::new();
    let mut panels = Vec::new();
    for (label, _, ind, s, design, r) in &chosen {
        let (design, r) = (design.clone(), *r);
        let title = format!("{name} {label}: {}", rdw_title(&design, &task));
        let grid = grid_for(&design, None, 101);
        let f = rdw_figure(ctx, &design, &task, &r, grid, &format!("{name}_{label}"), &title)?;
        let (map, overlays) = rdw_picture(ctx, &design, &task, &r, grid_for(&design, None, 61));
        panels.push((map, overlays, format!("{label}: {}", figures::sizes(&keys, &ind.x))));
        rep_images += &md_images(&f, &format!("{name} {label}"));
        files.extend(f);
        rep_rows += &format!(
            "| {label} | {} | {} |\n",
            keys.iter()
                .zip(&ind.x)
                .map(|(k, v)| format!("{k} = {v:.4}"))
                .collect::<Vec<_>>()
                .join(", "),
            goals
                .iter()
                .map(|g| g.obj)
                .chain(extra.iter().copied())
                .map(|o| match o {
                    Objective::KappaMean if s.kappa_mean_error.is_finite() =>
                        format!("{} = {:.6} ± {:.1e}", o.name(), s.values[o.slot()], s.kappa_mean_error),
                    _ => format!("{} = {:.6}", o.name(), s.values[o.slot()]),
                })
                .collect::<Vec<_>>()
                .join(", ")
        );
    }
    if !panels.is_empty() {
        // The three representatives side by side: the mechanism drawn at
        // its best pose over its worst-kappa map, with its RDW.
        let maps: Vec<&crate::analysis::grid::KappaMap> = panels.iter().map(|p| &p.0).collect();
        let overlays: Vec<Vec<plot::Overlay>> = panels.iter().map(|p| p.1.clone()).collect();
        let titles: Vec<String> = panels.iter().map(|p| p.2.clone()).collect();
        let title = format!(
            "{name}: the front's extremes and knee, min over theta of kappa({}) with the RDW",
            task.matrix.paper_name()
        );
        let f = written(
            plot::kappa_map_panels_with(
                &maps,
                &titles,
                &overlays,
                &title,
                &ctx.dir.join(format!("{name}_representatives")),
            ),
            ctx.dir,
        )?;
        rep_images = md_images(&f, &format!("{name} representatives")) + &rep_images;
        files.extend(f);
    }
    ctx.progress.advance(1);
    ctx.progress.finish();

    let mut warnings = Vec::new();
    let empty = front
        .iter()
        .filter(|f| rdw_based && f.1.values[Objective::Rdw.slot()] <= 0.0)
        .count();
    if empty > 0 {
        warnings.push(format!(
            "{empty} front designs have an empty RDW (their centre is bad at some orientation): a constraint such as \"rdw >= 0.1\" keeps them out"
        ));
    }
    let loose = front.iter().filter(|f| f.1.rdw_exhausted).count();
    if loose > 0 {
        warnings.push(format!(
            "{loose} front designs have an RDW known less well than 1e-4 of R_f: the search stopped at its box budget (the rdw written is still a guaranteed lower bound; rdw_upper brackets it)"
        ));
    }
    if front.is_empty() {
        warnings.push(format!(
            "no feasible design in {} evaluations: the front is empty (widen the bounds or relax the constraints)",
            run.all.len()
        ));
    }
    if let Some(f) = run.all.iter().find_map(|ind| scored[&bits(&ind.x)].failure.clone()) {
        let n = run
            .all
            .iter()
            .filter(|ind| scored[&bits(&ind.x)].failure.is_some())
            .count();
        warnings.push(format!(
            "{n} of {} designs could not be scored; the first: {f}",
            run.all.len()
        ));
    }
    let range = |o: Objective| {
        let vals = front.iter().map(|f| f.1.values[o.slot()]);
        let lo = vals.clone().fold(f64::INFINITY, f64::min);
        let hi = vals.fold(f64::NEG_INFINITY, f64::max);
        format!("{} {} to {}", o.name(), short(lo), short(hi))
    };
    let thinned = if open_count > candidates.len() {
        format!(", thinned from {open_count} candidates")
    } else {
        String::new()
    };
    let summary = if front.is_empty() {
        format!("empty front ({} evaluations)", run.all.len())
    } else {
        format!(
            "{} designs on the front{thinned}, {} ({} evaluations)",
            front.len(),
            goals.iter().map(|g| range(g.obj)).collect::<Vec<_>>().join(", "),
            run.all.len()
        )
    };
    let report = format!(
        "## {name} (synthesis)\n\nNSGA-II over {vars} of {what} ({np} designs, {ng} generations, seed {seed}: {ne} evaluations, {infeasible} infeasible), {goals_txt}; the RDW is the {shape} centred at ({cx}, {cy}) m with kappa({m}) >= {kmin} for theta in [{t0}°, {t1}°] in {mode}, known to 1e-4 of R_f on the front (unless a warning says otherwise). {nf} designs on the front{thinned} (`{name}.csv`; every design in `{name}_all.csv`).\n\n| design | variables | objectives |\n|---|---|---|\n{rep_rows}\n{front_img}{rep_images}",
        vars = keys.join(", "),
        what = super::what_design(ctx.design),
        np = settings.population,
        ng = settings.generations,
        seed = settings.seed,
        ne = run.all.len(),
        goals_txt = what_goals(&goals),
        shape = task.shape.as_str(),
        cx = task.centre[0],
        cy = task.centre[1],
        m = task.matrix.paper_name(),
        kmin = task.kappa_min,
        t0 = task.theta[0].to_degrees(),
        t1 = task.theta[1].to_degrees(),
        mode = ctx.design.mode_label(task.mode),
        nf = front.len(),
        front_img = md_images(
            &files
                .iter()
                .filter(|f| f.contains("_front"))
                .cloned()
                .collect::<Vec<_>>(),
            "Pareto front"
        ),
    );
    Ok(StudyOutput {
        agreement: Vec::new(),
        warnings,
        files,
        summary,
        report,
    })
}
