//! The JSON form of a synthesis study (`<name>.json`).

use serde::Serialize;
use std::collections::BTreeMap;

/// One row of the front, as written.
#[derive(Debug, Clone, Serialize)]
pub(super) struct FrontRow {
    pub(super) variables: BTreeMap<String, f64>,
    pub(super) objectives: BTreeMap<&'static str, f64>,
    /// The RDW's size lies in [rdw, rdw_upper] (m).
    pub(super) rdw_upper: Option<f64>,
    /// The estimated error of its kappa_mean, where it is an objective or
    /// a constraint (`docs/model.md`, "Estimated errors").
    #[serde(skip_serializing_if = "Option::is_none")]
    pub(super) kappa_mean_error: Option<f64>,
    pub(super) generation: usize,
}

#[derive(Serialize)]
pub(super) struct Out<'a> {
    pub(super) variables: &'a BTreeMap<String, Fixed2>,
    pub(super) objectives: &'a [String],
    pub(super) constraints: &'a [String],
    pub(super) mode: i64,
    pub(super) matrix: String,
    #[serde(rename = "R_is", skip_serializing_if = "Option::is_none")]
    pub(super) r_is: Option<&'static str>,
    pub(super) kappa_min: f64,
    pub(super) theta_range_deg: [f64; 2],
    pub(super) centre: [f64; 2],
    pub(super) shape: &'static str,
    pub(super) population: usize,
    pub(super) generations: usize,
    pub(super) seed: u64,
    pub(super) k: [f64; 3],
    pub(super) effort_samples: [usize; 2],
    pub(super) search_accuracy: f64,
    pub(super) front_accuracy: f64,
    /// None: the front kept whole.
    pub(super) front_size: Option<usize>,
    /// Designs evaluated that no other surely beats (before the front is
    /// thinned to `front_size` and recomputed).
    pub(super) candidates: usize,
    pub(super) resolution: usize,
    pub(super) evaluations: usize,
    pub(super) infeasible: usize,
    pub(super) front: Vec<FrontRow>,
    /// Indices into `front` (empty with the front).
    pub(super) representatives: BTreeMap<&'static str, usize>,
}

#[derive(Serialize)]
pub(super) struct Fixed2(pub(super) [f64; 2]);
