//! Random scenario files, valid and invalid, bounded in cost (tiny grids,
//! few poses, short runs): `check` never panics, and every file it accepts
//! runs to completion: what `run` would fail on for a reason the input
//! decides (a walk towards a singularity that cannot be built), `check`
//! refuses. A failure prints the file.

use isoloci::app::keys::Range;
use isoloci::app::run::{RunOptions, run};
use isoloci::app::scenario::Scenario;
use isoloci::parallel::Parallelism;
use proptest::prelude::*;
use std::path::Path;

/// Candidate values of a key: the first (valid) one four times in five,
/// else any of them (the others are invalid, or valid in another way).
fn pick(options: &'static [&'static str]) -> impl Strategy<Value = String> {
    prop_oneof![
        4 => Just(options[0].to_string()),
        1 => proptest::sample::select(options).prop_map(str::to_string),
    ]
}

fn design() -> impl Strategy<Value = String> {
    (
        pick(&["1.0", "0.5", "-1.0", "0.0", "1e308", "nan", "\"one\""]),
        pick(&["2.0", "1.0", "0.01", "1e-300", "3.0"]),
        pick(&[
            "R = 2.0",
            "R = 1.0",
            "R = 20.0",
            "rail_offset = 1.0",
            "R = 2.0\nrail_offset = 1.0",
            "",
        ]),
        pick(&["", "R_is = \"inradius\"", "R_is = \"circumradius\"", "R_is = \"x\""]),
        pick(&["", "L = 1.0", "L = -2.0"]),
        pick(&[
            "",
            "stroke = [-3.0, 3.0]",
            "stroke = [3.0, -3.0]",
            "stroke = [-3.0, 0.0, 3.0]",
        ]),
    )
        .prop_map(|(r, l, big_r, r_is, cl, stroke)| {
            format!("[design]\nr = {r}\nl = {l}\n{big_r}\n{r_is}\n{cl}\n{stroke}\n")
        })
}

/// A study table of a cheap kind with some of its keys, some of them bad.
fn study(i: usize) -> impl Strategy<Value = String> {
    let name = pick(&["a", "b", "summary", "a_wm1", "x y", "fig"]).prop_map(move |n| format!("{n}{i}"));
    let kind_and_keys = prop_oneof![
        (pick(&["[[0.0, 0.0, 0.0]]", "[[0.1, 0.2, 0.3], [5.0, 5.0, 0.0]]", "[]", "[[0.1, 0.0]]", "[[1e300, 0, 0]]"]),
         pick(&["", "modes = [1, 2]", "modes = [9]", "modes = [1, 1]"]),
         pick(&["", "k = 1e4", "k = [1e4, 2e4, 3e4]", "k = \"1e4\"", "k = -1.0"]),
         pick(&["", "wrench = [1.0, 0.0, 0.0]", "wrench = [1.0, 0.0]"]))
            .prop_map(|(p, m, k, w)| format!("kind = \"poses\"\nposes = {p}\n{m}\n{k}\n{w}\n")),
        pick(&["[[2.0, 2.0, 2.0]]", "[[0.3, -0.4, 1.1], [1e6, 0, 0]]", "[]", "[[1, 2]]"])
            .prop_map(|r| format!("kind = \"direct_kinematics\"\nrho = {r}\n")),
        (pick(&["\"A\"", "\"B\"", "\"K\"", "\"Q\""]), pick(&["1", "2", "5", "0"]),
         pick(&["resolution = 5", "resolution = 1", "resolution = 7", ""]),
         pick(&["", "box = [-1.0, 1.0, -1.0, 1.0]", "box = [1.0, -1.0, 0.0, 1.0]", "box = [-1e308, 1e308, 0.0, 1.0]", "box = [30.0, 31.0, 30.0, 31.0]"]),
         pick(&["", "samples = 8", "samples = 2"]))
            .prop_map(|(m, w, r, b, s)| format!("kind = \"kappa_map\"\nmatrix = {m}\nmode = {w}\n{r}\n{b}\n{s}\n")),
        (pick(&["theta = 0.2", "theta_deg = 10.0", "", "theta = 0.1\ntheta_deg = 3.0"]), pick(&["resolution = 9", "resolution = 5"]))
            .prop_map(|(t, r)| format!("kind = \"singularity_loci\"\n{t}\n{r}\n")),
        (pick(&["\"K\"", "\"A\""]), pick(&["resolution = 6", "resolution = 4"]), pick(&["", "convergence = true"]))
            .prop_map(|(m, r, c)| format!("kind = \"global_indices\"\nmatrix = {m}\nmode = 1\n{r}\n{c}\n")),
        (pick(&["1.5", "[1.5, 2.5, 0.5]", "[0.0, 1.0, 0.5]", "[2.5, 1.5, 0.5]"]), pick(&["", "l_over_r = 2.0", "l_over_r = [1.5, 2.0, 0.5]"]))
            .prop_map(|(rr, lr)| format!("kind = \"sweep\"\nR_over_r = {rr}\n{lr}\nresolution = 4\nmatrices = [\"K\"]\nmodes = [1]\n")),
        Just("kind = \"workspace\"\n".to_string()),
        (pick(&["[[0.2, 0.1, 0.3]]", "[[9.0, 9.0, 0.0]]", "[[0.0, 2.0, 0.0]]"]), pick(&["k = 1e4", "k = 1e-300", "k = [1e4, 1e4]"]),
         pick(&["sim = { jacobian = false, max_steps = 200 }", "sim = { omega = 0.0 }", "sim = { max_steps = 0 }", "sim = { tolerance = 1e-300, max_steps = 50 }"]))
            .prop_map(|(p, k, s)| format!("kind = \"sim_probe\"\nposes = {p}\nmode = 1\n{k}\n{s}\n")),
        (pick(&["segment = { from = [0.0, 0.0, 0.0], to = [0.02, 0.0, 0.0] }", "segment = { from = [0.0, 0.0, 0.0], to = [0.0, 3.0, 0.0] }", "waypoints = [[0.0, 0.0, 0.0]]", "circle = { centre = [0.0, 0.0], radius = 0.0 }", ""]),
         pick(&["speed = 0.2", "speed = 0.0", "speed = 1e-12"]),
         pick(&["sim = { ramp_time = 0.05, dt = 0.01 }", "sim = { ramp_time = 0.0 }", "sim = { dt = 0.01, ramp_time = 0.05, actuation = \"kinematic\" }"]))
            .prop_map(|(p, v, s)| format!("kind = \"sim_trajectory\"\nmode = 1\n{p}\n{v}\n{s}\n")),
        (pick(&["resolution = 3", "resolution = 2", "resolution = 500"]), pick(&["theta = 0.1", ""]))
            .prop_map(|(r, t)| format!("kind = \"sim_map\"\nmode = 1\nk = 1e4\n{r}\n{t}\nsim = {{ jacobian = false, max_steps = 300 }}\n")),
        (pick(&["kappa_min = 0.05", "kappa_min = 1e-300", "kappa_min = 2.0"]), pick(&["per_decade = 1", "per_decade = 50"]), pick(&["leg = 1", "leg = 4"]))
            .prop_map(|(k, p, l)| format!("kind = \"singularity_approach\"\nmode = 1\nk = 1e4\n{k}\n{p}\n{l}\nsim = {{ jacobian = false, max_steps = 300 }}\n")),
    ];
    (name, kind_and_keys).prop_map(|(n, body)| format!("[[study]]\nname = \"{n}\"\n{body}"))
}

fn scenario() -> impl Strategy<Value = String> {
    (design(), proptest::collection::vec(0..3usize, 0..3)).prop_flat_map(|(d, idx)| {
        let studies: Vec<_> = idx.iter().enumerate().map(|(i, _)| study(i)).collect();
        (Just(d), studies).prop_map(|(d, s)| d + &s.join(""))
    })
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 96, ..ProptestConfig::default() })]

    #[test]
    fn check_never_panics_and_what_it_accepts_runs(text in scenario()) {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("s.toml");
        std::fs::write(&path, &text).unwrap();
        let parsed = std::panic::catch_unwind(|| Scenario::parse(Path::new("s.toml"), &text));
        prop_assert!(parsed.is_ok(), "check panicked on:\n{}", text);
        if let Ok(Ok(s)) = parsed {
            let par = Parallelism::threads(2).unwrap();
            let options = RunOptions { par: &par, progress: &isoloci::app::progress::Silent };
            let out = dir.path().join("out");
            match run(&s, &out, &options, |_| {}) {
                Ok(summary) => prop_assert_eq!(summary.studies.len(), s.studies.len()),
                Err(e) => prop_assert!(false, "check accepted, run failed:\n{}\n{}", text, e),
            }
        }
    }
}

proptest! {
    #[test]
    fn a_range_never_goes_past_its_stop_and_ends_on_it(
        start in 1e-3..10.0f64,
        span in 0.0..100.0f64,
        steps in 1u32..2000,
        jitter in -1e-4..1e-4f64,
    ) {
        // Steps that land on stop give or take rounding and a little more
        // (0.333334 for 1/3), as people write them.
        let stop = start + span;
        let step = (span / steps as f64) * (1.0 + jitter) + 1e-9;
        let range = Range::Steps([start, stop, step]);
        prop_assume!(range.check("R_over_r").is_ok());
        let v = range.values();
        prop_assert_eq!(v[0], start);
        prop_assert!(v.windows(2).all(|w| w[0] < w[1]), "{:?}", v);
        prop_assert!(v.iter().all(|&x| x <= stop), "past stop {}: {:?}", stop, &v[v.len().saturating_sub(3)..]);
        // The last is stop when the steps land within step/1000 of it.
        let k = ((stop - start) / step).round();
        if (start + k * step - stop).abs() <= step / 1000.0 {
            prop_assert_eq!(*v.last().unwrap(), stop);
        }
    }
}

#[test]
fn ranges_people_write_end_on_their_stop() {
    for ([a, b, h], n) in [
        ([1.0, 2.0, 0.333334], 4),
        ([1.0, 2.0, 0.33333334], 4),
        ([0.25, 4.0, 0.05], 76),
        ([0.5, 4.0, 0.5], 8),
    ] {
        let v = Range::Steps([a, b, h]).values();
        assert_eq!(v.len(), n, "{v:?}");
        assert_eq!(*v.last().unwrap(), b, "{v:?}");
    }
    // The point past stop is not made, so a range up to the largest ratio
    // stays within it.
    let v = Range::Steps([0.001, 1e6, 100.0]).values();
    assert_eq!(*v.last().unwrap(), 1e6);
    assert!(v.iter().all(|&x| x <= 1e6));
}
