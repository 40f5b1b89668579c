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

use crate::analysis::grid::Grid;
use crate::analysis::maps::{MapSet, Search};
use crate::kinematics::design::Design;
use crate::kinematics::mode::WorkingMode;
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
        self.mode == o.mode && format!("{self:?}") == format!("{o:?}")
    }
}

/// A study's request: the maps of `which` (`[Abar, B, Kbar]`) at `key`.
#[derive(Debug, Clone, PartialEq)]
pub struct MapNeed {
    /// What the maps depend on.
    pub key: MapKey,
    /// The matrices asked for.
    pub which: [bool; 3],
}

/// The cache of one run.
#[derive(Debug, Default)]
pub struct MapCache {
    /// (study index, request), in study order.
    plan: Vec<(usize, MapNeed)>,
    /// The study running now.
    current: AtomicUsize,
    /// Sets computed and still needed by a later study.
    kept: Mutex<Vec<(MapKey, MapSet)>>,
}

impl MapCache {
    /// A cache for studies whose requests are `needs[i]` for study i.
    pub fn new(needs: Vec<Vec<MapNeed>>) -> MapCache {
        MapCache {
            plan: needs
                .into_iter()
                .enumerate()
                .flat_map(|(i, v)| v.into_iter().map(move |n| (i, n)))
                .collect(),
            ..MapCache::default()
        }
    }

    /// Study `index` (0-based) starts: sets no later study needs are dropped.
    pub fn enter(&self, index: usize) {
        self.current.store(index, Ordering::SeqCst);
        let mut kept = self.kept.lock().unwrap_or_else(|e| e.into_inner());
        kept.retain(|(k, _)| self.needed_from(index, k));
    }

    /// Whether study `from` or a later one plans to ask for `key`.
    fn needed_from(&self, from: usize, key: &MapKey) -> bool {
        self.plan.iter().any(|(i, n)| *i >= from && n.key == *key)
    }

    /// The kept set of `key`, if it holds every matrix of `which`.
    pub fn get(&self, key: &MapKey, which: [bool; 3]) -> Option<MapSet> {
        let kept = self.kept.lock().unwrap_or_else(|e| e.into_inner());
        kept.iter()
            .find(|(k, s)| k == key && (0..3).all(|m| !which[m] || s.has(m)))
            .map(|(_, s)| s.only(which))
    }

    /// The matrices to compute for a request of `which` at `key` by the
    /// current study: `which` and those the later studies will ask for.
    pub fn to_compute(&self, key: &MapKey, which: [bool; 3]) -> [bool; 3] {
        let now = self.current.load(Ordering::SeqCst);
        let mut all = which;
        for (_, n) in self.plan.iter().filter(|(i, n)| *i > now && n.key == *key) {
            (0..3).for_each(|m| all[m] |= n.which[m]);
        }
        all
    }

    /// Keeps `set`, computed for `key`, if a later study will ask for it,
    /// and returns the current study's part of it (`which`): one copy of
    /// the maps while it is kept, none otherwise.
    pub fn keep(&self, key: MapKey, set: MapSet, which: [bool; 3]) -> MapSet {
        let now = self.current.load(Ordering::SeqCst);
        if !self.needed_from(now + 1, &key) {
            return set.into_only(which);
        }
        let asked = set.only(which);
        let mut kept = self.kept.lock().unwrap_or_else(|e| e.into_inner());
        kept.retain(|(k, _)| *k != key);
        kept.push((key, set));
        asked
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
        let need = |n, which| MapNeed { key: key(n), which };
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
}
