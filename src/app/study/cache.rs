//! The run-level cache of kappa* maps: studies of one run that ask for the
//! maps of the same design, mode, grid and search share one computation.
//!
//! Before the run, every study says which maps it will ask for
//! ([`super::Spec::map_needs`]); the plan is their list, in study order.
//! When a study asks for a map that no earlier study computed, the map is
//! computed once for the union of the matrices that this study and every
//! later study with the same key will ask for, and kept while a later study
//! still needs it. A study is handed the maps it asked for and nothing
//! more ([`MapSet::only`]): what it receives is, bit for bit, what
//! computing it alone gives (each matrix's kappa* is computed independently
//! of the others; `tests/studies.rs` checks the files). A plan that misses
//! a request costs only time: the request is computed as asked.
//!
//! A study that reads only a set's means (a sweep, global indices) asks
//! for them alone ([`MapNeed::means_only`]): the cache then keeps the means
//! of a set ([`Means`], a few numbers) instead of its maps, so that a long
//! sweep shared by two studies costs one computation and no memory to
//! speak of.

use crate::analysis::grid::Grid;
use crate::analysis::grid::Matrix;
use crate::analysis::maps::{MapSet, Search};
use crate::kinematics::design::Design;
use crate::kinematics::mode::WorkingMode;
use std::collections::HashMap;
use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};

/// What a kappa* computation depends on: the cache's key. Two keys are
/// equal when every number in them has the same bits (their `Debug` forms
/// are equal: shortest round-trip digits and the sign, so 0.0 and -0.0
/// differ, where `==` on f64 would let them share).
#[derive(Debug, Clone)]
pub struct MapKey {
    /// The design (as the study reads it).
    pub design: Design,
    /// The working mode.
    pub mode: WorkingMode,
    /// The grid.
    pub grid: Grid,
    /// The orientation search.
    pub search: Search,
}

impl PartialEq for MapKey {
    fn eq(&self, o: &MapKey) -> bool {
        self.mode == o.mode && self.id() == o.id()
    }
}

impl MapKey {
    /// The key's identity: its `Debug` form (made once per lookup; a
    /// sweep's plan holds thousands of keys).
    fn id(&self) -> String {
        format!("{self:?}")
    }
}

/// A study's request: the maps of `which` (`[Abar, B, Kbar]`) at `key`,
/// or only their means.
#[derive(Debug, Clone, PartialEq)]
pub struct MapNeed {
    /// What the maps depend on.
    pub key: MapKey,
    /// The matrices asked for.
    pub which: [bool; 3],
    /// Only the means of the maps ([`Means`]), not the maps.
    pub means_only: bool,
}

/// What a study that reads only the means of a set gets: per matrix
/// (`[Abar, B, Kbar]`, NaN for those not asked for), bit for bit what the
/// set computed for those matrices alone gives.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Means {
    /// The matrices whose means these are.
    pub which: [bool; 3],
    /// [`MapSet::mean_kappa_star`].
    pub kappa_star: [f64; 3],
    /// [`MapSet::mean_kappa_xyt`].
    pub kappa_xyt: [f64; 3],
    /// [`MapSet::grid_area`] (m²).
    pub s_grid: f64,
    /// The grid area of every subset of `which`, by bit mask (a cell counts
    /// where a map of the subset has a value: see [`MapSet::grid_area_of`]).
    s_grid_of: [f64; 8],
}

/// The bit mask of `which` (Abar 1, B 2, Kbar 4).
fn mask(which: [bool; 3]) -> usize {
    (0..3).filter(|&m| which[m]).map(|m| 1 << m).sum()
}

impl Means {
    /// The means of `set`'s matrices `which` (each computed by `set`), as
    /// `set.only(which)` would give them.
    pub fn of(set: &MapSet, which: [bool; 3]) -> Means {
        Means::all(set).only(which)
    }

    /// The means of every matrix `set` computed (each matrix's means are
    /// its own, so picking some of them is computing those alone).
    fn all(set: &MapSet) -> Means {
        let s_grid_of = std::array::from_fn(|b| {
            let sub = [b & 1 != 0, b & 2 != 0, b & 4 != 0];
            if b & !mask(set.which) == 0 {
                set.grid_area_of(sub)
            } else {
                f64::NAN
            }
        });
        Means {
            which: set.which,
            kappa_star: set.mean_kappa_star(),
            kappa_xyt: set.mean_kappa_xyt(),
            s_grid: s_grid_of[mask(set.which)],
            s_grid_of,
        }
    }

    /// These means for `which` only (a subset of `self.which`).
    fn only(&self, which: [bool; 3]) -> Means {
        debug_assert!((0..3).all(|m| !which[m] || self.which[m]));
        let pick = |v: [f64; 3]| std::array::from_fn(|m| if which[m] { v[m] } else { f64::NAN });
        Means {
            which,
            kappa_star: pick(self.kappa_star),
            kappa_xyt: pick(self.kappa_xyt),
            s_grid: self.s_grid_of[mask(which)],
            s_grid_of: self.s_grid_of,
        }
    }

    /// The mean kappa* of `m` (NaN if not asked for).
    pub fn kappa_star_of(&self, m: Matrix) -> f64 {
        self.kappa_star[m.slot()]
    }

    /// The mean kappa over (x, y, theta) of `m` (NaN if not asked for).
    pub fn kappa_xyt_of(&self, m: Matrix) -> f64 {
        self.kappa_xyt[m.slot()]
    }
}

/// The cache of one run.
#[derive(Debug, Default)]
pub struct MapCache {
    /// Per key id, its requests in study order (a sweep's plan holds
    /// thousands of keys: lookups are by id, and a request is kept as a
    /// few flags, not its key).
    plan: HashMap<String, Vec<Request>>,
    /// The study running now.
    current: AtomicUsize,
    /// Sets computed and still needed by a later study, with their key ids.
    kept: Mutex<Vec<(String, MapSet)>>,
    /// Means of sets computed and still needed by a later study, whose
    /// maps no later study needs.
    kept_means: Mutex<HashMap<String, Means>>,
    /// Sets the current study computed, and those it was served from the
    /// cache (maps or means).
    computed: AtomicUsize,
    served: AtomicUsize,
}

/// How many kappa* sets (one design, mode, grid and search each) a study
/// computed and how many it was served from the run's cache.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
pub struct SetCounts {
    /// Computed by the study (for it and for later studies).
    pub computed: usize,
    /// Served from what an earlier study computed.
    pub from_cache: usize,
}

/// One planned request of a key: by which study, for which matrices, maps
/// or means only.
#[derive(Debug, Clone, Copy)]
struct Request {
    study: usize,
    which: [bool; 3],
    means_only: bool,
}

/// Whether a set of `has` holds every matrix of `which`.
fn covers(has: [bool; 3], which: [bool; 3]) -> bool {
    (0..3).all(|m| !which[m] || has[m])
}

impl MapCache {
    /// A cache for studies whose requests are `needs[i]` for study i.
    pub fn new(needs: Vec<Vec<MapNeed>>) -> MapCache {
        let mut plan: HashMap<String, Vec<Request>> = HashMap::new();
        for (study, v) in needs.into_iter().enumerate() {
            for n in v {
                plan.entry(n.key.id()).or_default().push(Request {
                    study,
                    which: n.which,
                    means_only: n.means_only,
                });
            }
        }
        MapCache {
            plan,
            ..MapCache::default()
        }
    }

    /// Counts a set the current study computed (`served` false) or was
    /// served from the cache.
    pub fn count(&self, served: bool) {
        let c = if served { &self.served } else { &self.computed };
        c.fetch_add(1, Ordering::SeqCst);
    }

    /// What the current study computed and was served so far.
    pub fn counts(&self) -> SetCounts {
        SetCounts {
            computed: self.computed.load(Ordering::SeqCst),
            from_cache: self.served.load(Ordering::SeqCst),
        }
    }

    /// The requests of key `id`.
    fn requests(&self, id: &str) -> &[Request] {
        self.plan.get(id).map_or(&[], Vec::as_slice)
    }

    /// Study `index` (0-based) starts: sets no later study needs are
    /// dropped, and those whose means only are needed give way to them.
    pub fn enter(&self, index: usize) {
        self.current.store(index, Ordering::SeqCst);
        self.computed.store(0, Ordering::SeqCst);
        self.served.store(0, Ordering::SeqCst);
        let mut kept = self.kept.lock().unwrap_or_else(|e| e.into_inner());
        let mut means = self.kept_means.lock().unwrap_or_else(|e| e.into_inner());
        for (id, set) in std::mem::take(&mut *kept) {
            if self.needed_from(index, &id, false) {
                kept.push((id, set));
            } else if self.needed_from(index, &id, true) {
                means.insert(id, Means::all(&set));
            }
        }
        means.retain(|id, _| self.needed_from(index, id, true));
    }

    /// Whether study `from` or a later one plans to ask for the maps of
    /// key `id` (or, with `means_too`, for their maps or their means).
    fn needed_from(&self, from: usize, id: &str, means_too: bool) -> bool {
        self.requests(id)
            .iter()
            .any(|r| r.study >= from && (means_too || !r.means_only))
    }

    /// The kept set of `key`, if it holds every matrix of `which`.
    pub fn get(&self, key: &MapKey, which: [bool; 3]) -> Option<MapSet> {
        let id = key.id();
        let kept = self.kept.lock().unwrap_or_else(|e| e.into_inner());
        kept.iter()
            .find(|(k, s)| *k == id && covers(s.which, which))
            .map(|(_, s)| s.only(which))
    }

    /// The kept means of `key` (from its kept set, or kept alone), if they
    /// hold every matrix of `which`.
    pub fn get_means(&self, key: &MapKey, which: [bool; 3]) -> Option<Means> {
        let id = key.id();
        let kept = self.kept.lock().unwrap_or_else(|e| e.into_inner());
        if let Some((_, s)) = kept.iter().find(|(k, s)| *k == id && covers(s.which, which)) {
            return Some(Means::of(s, which));
        }
        let means = self.kept_means.lock().unwrap_or_else(|e| e.into_inner());
        means.get(&id).filter(|m| covers(m.which, which)).map(|m| m.only(which))
    }

    /// The matrices to compute for a request of `which` at `key` by the
    /// current study: `which` and those the later studies will ask for.
    pub fn to_compute(&self, key: &MapKey, which: [bool; 3]) -> [bool; 3] {
        let now = self.current.load(Ordering::SeqCst);
        let id = key.id();
        let mut all = which;
        for r in self.requests(&id).iter().filter(|r| r.study > now) {
            (0..3).for_each(|m| all[m] |= r.which[m]);
        }
        all
    }

    /// Keeps `set`, computed for `key`, if a later study will ask for it
    /// (its means alone if no later study asks for its maps), and returns
    /// the current study's part of it (`which`): one copy of the maps
    /// while it is kept, none otherwise.
    pub fn keep(&self, key: MapKey, set: MapSet, which: [bool; 3]) -> MapSet {
        let now = self.current.load(Ordering::SeqCst);
        let id = key.id();
        if !self.needed_from(now + 1, &id, false) {
            self.keep_means(id, &set);
            return set.into_only(which);
        }
        let asked = set.only(which);
        self.keep_set(id, set);
        asked
    }

    /// Keeps the whole `set` (key `id`), in place of an earlier one.
    fn keep_set(&self, id: String, set: MapSet) {
        let mut kept = self.kept.lock().unwrap_or_else(|e| e.into_inner());
        kept.retain(|(k, _)| *k != id);
        kept.push((id, set));
    }

    /// [`MapCache::keep`] for a request of the means only: the means of
    /// `which`.
    pub fn keep_for_means(&self, key: MapKey, set: MapSet, which: [bool; 3]) -> Means {
        let means = Means::of(&set, which);
        let now = self.current.load(Ordering::SeqCst);
        let id = key.id();
        if self.needed_from(now + 1, &id, false) {
            self.keep_set(id, set);
        } else {
            self.keep_means(id, &set);
        }
        means
    }

    /// Keeps the means of `set` (key `id`) if a later study asks for them.
    fn keep_means(&self, id: String, set: &MapSet) {
        let now = self.current.load(Ordering::SeqCst);
        if self.needed_from(now + 1, &id, true) {
            let mut means = self.kept_means.lock().unwrap_or_else(|e| e.into_inner());
            means.insert(id, Means::all(set));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::analysis::maps::kappa_star_maps_for;
    use crate::parallel::Parallelism;

    fn bits(set: &MapSet) -> Vec<u64> {
        set.to_bits()
    }

    #[test]
    fn a_map_is_computed_once_for_every_later_request_and_dropped_after_the_last() {
        let design = Design::new(1.0, 2.0, 1.0).unwrap();
        let key = |n| MapKey {
            design: design.clone(),
            mode: WorkingMode::ALL[0],
            grid: Grid::new(-1.0, 1.0, -1.0, 1.0, n, n),
            search: Search::default(),
        };
        let need = |n, which| MapNeed {
            key: key(n),
            which,
            means_only: false,
        };
        let a = [true, false, false];
        let k = [false, false, true];
        // Studies 0 and 2 ask for the same key, study 1 for another grid.
        let cache = MapCache::new(vec![vec![need(3, a)], vec![need(4, a)], vec![need(3, k)]]);
        cache.enter(0);
        assert!(cache.get(&key(3), a).is_none());
        let both = cache.to_compute(&key(3), a);
        assert_eq!(both, [true, false, true]);
        let par = Parallelism::threads(1).unwrap();
        let alone = |which| {
            kappa_star_maps_for(
                &design,
                key(3).mode,
                key(3).grid,
                &Search::default(),
                &par,
                &|_| {},
                which,
            )
            .unwrap()
        };
        let set = alone(both);
        let mine = cache.keep(key(3), set, a);
        assert_eq!(bits(&mine), bits(&alone(a)));
        cache.enter(1);
        // Study 1's key was never computed; its own request is all it gets.
        assert!(cache.get(&key(4), a).is_none());
        assert_eq!(cache.to_compute(&key(4), a), a);
        cache.enter(2);
        let got = cache.get(&key(3), k).expect("kept for study 2");
        assert_eq!(got.which, k);
        // What study 2 receives is, bit for bit, what computing it alone gives.
        assert_eq!(bits(&got), bits(&alone(k)));
        // A key differing only in the sign of a zero is another key.
        let mut minus = key(3);
        minus.grid.x0 = -0.0;
        let mut plus = key(3);
        plus.grid.x0 = 0.0;
        assert!(minus != plus && key(3) == key(3));
        // Nothing later needs it: gone.
        cache.enter(3);
        assert!(cache.get(&key(3), k).is_none());
    }

    #[test]
    fn means_asked_alone_are_kept_without_the_maps_and_are_what_computing_alone_gives() {
        let design = Design::new(1.0, 2.0, 1.0).unwrap();
        let key = MapKey {
            design: design.clone(),
            mode: WorkingMode::ALL[1],
            grid: Grid::new(-1.5, 1.5, -1.5, 1.5, 9, 9),
            search: Search::default(),
        };
        let need = |which, means_only| MapNeed {
            key: key.clone(),
            which,
            means_only,
        };
        let (a, k, ak) = ([true, false, false], [false, false, true], [true, false, true]);
        let par = Parallelism::threads(1).unwrap();
        let alone =
            |which| kappa_star_maps_for(&design, key.mode, key.grid, &key.search, &par, &|_| {}, which).unwrap();
        let same = |x: Means, y: Means| {
            let bits = |m: Means| {
                let mut v: Vec<u64> = m.kappa_star.iter().chain(&m.kappa_xyt).map(|f| f.to_bits()).collect();
                v.push(m.s_grid.to_bits());
                v
            };
            x.which == y.which && bits(x) == bits(y)
        };
        // Maps, then means of two matrices, then of one: after study 0 only
        // the means are kept.
        let cache = MapCache::new(vec![vec![need(a, false)], vec![need(ak, true)], vec![need(k, true)]]);
        cache.enter(0);
        assert_eq!(cache.to_compute(&key, a), ak);
        let _ = cache.keep(key.clone(), alone(ak), a);
        assert!(cache.kept.lock().unwrap().is_empty(), "no later study needs the maps");
        cache.enter(1);
        assert!(cache.get(&key, a).is_none());
        let m = cache.get_means(&key, ak).expect("kept for study 1");
        assert!(same(m, Means::of(&alone(ak), ak)));
        cache.enter(2);
        let m = cache.get_means(&key, k).expect("kept for study 2");
        assert!(same(m, Means::of(&alone(k), k)));
        assert!(same(m, Means::of(&alone(k).only(k), k)));
        cache.enter(3);
        assert!(cache.get_means(&key, k).is_none());
        // Maps needed by study 1 and means by study 2: the set is kept for
        // study 1, and its means only when study 2 starts.
        let cache = MapCache::new(vec![vec![need(a, true)], vec![need(a, false)], vec![need(a, true)]]);
        cache.enter(0);
        let m = cache.keep_for_means(key.clone(), alone(a), a);
        assert!(same(m, Means::of(&alone(a), a)));
        cache.enter(1);
        assert!(cache.get(&key, a).is_some());
        cache.enter(2);
        assert!(cache.kept.lock().unwrap().is_empty());
        assert!(same(cache.get_means(&key, a).expect("means kept"), m));
    }
}
