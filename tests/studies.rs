//! The issue-3 study kinds end to end on tiny grids: the files each writes,
//! their formats, and relations the geometry implies between them.

mod common;

use common::DESIGN;
use std::path::{Path, PathBuf};

fn run(text: &str) -> (tempfile::TempDir, PathBuf, serde_json::Value) {
    run_on(text, 2)
}

fn run_on(text: &str, threads: usize) -> (tempfile::TempDir, PathBuf, serde_json::Value) {
    let (dir, out) = common::run_scenario(text, threads);
    let summary = serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    (dir, out, summary)
}

fn csv(path: &Path) -> (Vec<String>, Vec<Vec<String>>) {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let mut lines = text.lines();
    let header = lines.next().unwrap().split(',').map(str::to_string).collect();
    (
        header,
        lines.map(|l| l.split(',').map(str::to_string).collect()).collect(),
    )
}

fn col(header: &[String], name: &str) -> usize {
    header
        .iter()
        .position(|h| h == name)
        .unwrap_or_else(|| panic!("no column {name} in {header:?}"))
}

#[test]
fn every_new_kind_writes_its_files_and_the_report_shows_every_figure() {
    let text = format!(
        "{DESIGN}
[[study]]
name = \"map\"
kind = \"kappa_map\"
matrix = \"K\"
mode = 1
resolution = 21

[[study]]
name = \"panels\"
kind = \"kappa_map_panels\"
matrix = \"B\"
resolution = 21

[[study]]
name = \"fixed\"
kind = \"fixed_orientation_map\"
matrix = \"A\"
mode = 2
theta_deg = 10.0
resolution = 21

[[study]]
name = \"loci\"
kind = \"singularity_loci\"
theta = 0.2
resolution = 41

[[study]]
name = \"idx\"
kind = \"global_indices\"
matrix = \"A\"
mode = 1
resolution = 15
convergence = true

[[study]]
name = \"sw\"
kind = \"sweep\"
R_over_r = [1.5, 2.5, 0.5]
modes = [1, 2]
matrices = [\"A\", \"B\"]
resolution = 11

[[study]]
name = \"claims\"
kind = \"paper_claims\"
resolution = 15
R_over_r = [1.5, 2.5, 0.5]
"
    );
    let (_tmp, out, summary) = run(&text);
    let studies = summary["studies"].as_array().unwrap();
    assert_eq!(studies.len(), 7);
    let report = std::fs::read_to_string(out.join("report.md")).unwrap();
    for st in studies {
        for f in st["files"].as_array().unwrap() {
            let f = f.as_str().unwrap();
            assert!(std::fs::metadata(out.join(f)).unwrap().len() > 0, "{f} empty");
            if f.ends_with(".png") {
                assert!(report.contains(&format!("]({f})")), "report.md does not show {f}");
                assert!(out.join(f).with_extension("svg").exists(), "{f} has no SVG twin");
            }
        }
    }

    // A map's CSV: the documented header, one row per cell, NaN outside the
    // workspace, kappa in [0, 1].
    let (h, rows) = csv(&out.join("map.csv"));
    assert_eq!(h, ["x", "y", "kappa", "theta_opt"]);
    assert_eq!(rows.len(), 21 * 21);
    let k: Vec<f64> = rows.iter().map(|r| r[2].parse::<f64>().unwrap()).collect();
    assert!(k.iter().any(|v| v.is_nan()) && k.iter().any(|v| v.is_finite()));
    assert!(k.iter().filter(|v| v.is_finite()).all(|&v| (0.0..=1.0).contains(&v)));

    // B is the same in WM1 and WM2 (only the signs of m_i differ).
    let (_, b1) = csv(&out.join("panels_wm1.csv"));
    let (_, b2) = csv(&out.join("panels_wm2.csv"));
    for (a, b) in b1.iter().zip(&b2) {
        let (ka, kb) = (a[2].parse::<f64>().unwrap(), b[2].parse::<f64>().unwrap());
        assert!(
            ka.is_nan() && kb.is_nan() || (ka - kb).abs() <= 1e-12,
            "B maps differ: {ka} vs {kb}"
        );
    }

    // The sweep: one row per (R/r, l/r, mode, matrix), the documented
    // columns, S the same for every mode and matrix at one R/r.
    let (h, rows) = csv(&out.join("sw.csv"));
    assert_eq!(&h[..6], ["R_over_r", "l_over_r", "mode", "matrix", "S", "kappa_mean"]);
    assert_eq!(rows.len(), 3 * 2 * 2);
    let (rr, s) = (col(&h, "R_over_r"), col(&h, "S"));
    for r in &rows {
        let same: Vec<&Vec<String>> = rows.iter().filter(|o| o[rr] == r[rr]).collect();
        assert!(same.iter().all(|o| o[s] == r[s]));
    }

    // Claims: both readings of every claim, each with a verdict from the
    // three allowed and its evidence.
    let claims: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("claims.json")).unwrap()).unwrap();
    let claims = claims.as_array().unwrap();
    assert!(claims.len() >= 24);
    for c in claims {
        for key in ["id", "claim", "reading", "verdict", "evidence"] {
            assert!(c.get(key).is_some(), "claim without {key}: {c}");
        }
        assert!(["holds", "fails", "inconclusive"].contains(&c["verdict"].as_str().unwrap()));
        assert!(c["evidence"]["rule"].is_string(), "claim {} states no rule", c["id"]);
    }
    for reading in ["circumradius", "inradius"] {
        assert_eq!(
            claims.iter().filter(|c| c["reading"] == reading).count(),
            claims.len() / 2
        );
    }
    // Claims whose verdicts follow from exact relations hold under both
    // readings, whatever the grid: B is mode-independent and L = sqrt(2) r
    // makes the best-conditioned pose isotropic.
    for id in [
        "B_maps_WM1_WM2_identical",
        "mean_kappa_B_same_WM1_WM2",
        "L_sqrt2_r_isotropic",
        "mode_symmetries",
    ] {
        for c in claims.iter().filter(|c| c["id"] == id) {
            assert_eq!(c["verdict"], "holds", "{id} under {}: {}", c["reading"], c["evidence"]);
        }
    }
    // The isotropy claim "r = R/2" is a statement about how R is read: it
    // holds for the circumradius and fails for the inradius (docs/model.md, "The two readings of R").
    let iso = |reading: &str| {
        claims
            .iter()
            .find(|c| c["id"] == "isotropy_r_is_R_over_2" && c["reading"] == reading)
            .unwrap()["verdict"]
            .clone()
    };
    assert_eq!(iso("circumradius"), "holds");
    assert_eq!(iso("inradius"), "fails");
    assert!(out.join("claims.md").exists());
}

#[test]
fn a_study_can_read_r_its_own_way() {
    let base = "[design]\nr = 1.0\nl = 2.0\nR = 2.0\nR_is = \"inradius\"\n";
    let map = "\n[[study]]\nname = \"m\"\nkind = \"kappa_map\"\nmatrix = \"A\"\nmode = 1\nresolution = 17\n";
    let (_a, direct, _) = run(&format!("{base}{map}"));
    let (_b, overridden, _) = run(&format!("{DESIGN}{map}R_is = \"inradius\"\n"));
    assert_eq!(
        std::fs::read_to_string(direct.join("m.csv")).unwrap(),
        std::fs::read_to_string(overridden.join("m.csv")).unwrap()
    );
    let (_c, circum, _) = run(&format!("{DESIGN}{map}"));
    assert_ne!(
        std::fs::read_to_string(direct.join("m.csv")).unwrap(),
        std::fs::read_to_string(circum.join("m.csv")).unwrap()
    );
}

#[test]
fn a_run_writes_the_same_bytes_on_one_thread_and_on_three() {
    let text = format!(
        "{DESIGN}
[[study]]
name = \"sw\"
kind = \"sweep\"
R_over_r = [1.0, 3.0, 1.0]
resolution = 13

[[study]]
name = \"map\"
kind = \"kappa_map\"
matrix = \"A\"
mode = 2
resolution = 23
"
    );
    let (_a, one, _) = run_on(&text, 1);
    let (_b, three, _) = run_on(&text, 3);
    for f in ["sw.csv", "map.csv", "map.json"] {
        assert_eq!(
            std::fs::read(one.join(f)).unwrap(),
            std::fs::read(three.join(f)).unwrap(),
            "{f} depends on the thread count"
        );
    }
}

#[test]
fn studies_sharing_a_map_write_what_each_writes_alone() {
    // Eight studies over one grid (three kappa_map, panels of both modes,
    // the global indices at the map's resolution, a map of another grid,
    // two sweeps): the
    // run computes each (mode, grid) once for every matrix asked, and each
    // study's files must be byte for byte those of the study run alone.
    // (A kappa_map's box makes its grid; the indices use the default box,
    // so `shared` below shares with them through the default box too.)
    // The sweeps read only means: the sweep's design at R/r = 2 is the
    // indices' (and its error estimates' coarser grids are theirs). (That
    // the sharing happens is `studies_of_a_run_are_served_what_earlier_ones_
    // computed`, with the claims.)
    let studies = [
        "name = \"a1\"\nkind = \"kappa_map\"\nmatrix = \"A\"\nmode = 1\nresolution = 17",
        "name = \"k1\"\nkind = \"kappa_map\"\nmatrix = \"K\"\nmode = 1\nresolution = 17",
        "name = \"panels\"\nkind = \"kappa_map_panels\"\nmatrix = \"B\"\nresolution = 17",
        "name = \"gi\"\nkind = \"global_indices\"\nmatrix = \"K\"\nmode = 2\nresolution = 17",
        "name = \"other\"\nkind = \"kappa_map\"\nmatrix = \"A\"\nmode = 1\nresolution = 13",
        "name = \"a2\"\nkind = \"kappa_map\"\nmatrix = \"A\"\nmode = 2\nresolution = 17",
        "name = \"sw\"\nkind = \"sweep\"\nR_over_r = [1.0, 2.0, 1.0]\nresolution = 17",
        "name = \"sw_b\"\nkind = \"sweep\"\nR_over_r = [1.0, 2.0, 1.0]\nmatrices = [\"B\"]\nmodes = [1]\nerror_estimate = false\nresolution = 17",
    ];
    let all: String = studies.iter().map(|s| format!("\n[[study]]\n{s}\n")).collect();
    let (_d, together, _) = run(&format!("{DESIGN}{all}"));
    for s in studies {
        let (_d, alone, summary) = run(&format!("{DESIGN}\n[[study]]\n{s}\n"));
        let files = summary["studies"][0]["files"].as_array().unwrap().clone();
        assert!(files.len() >= 2, "{s}: {files:?}");
        for f in files {
            let f = f.as_str().unwrap();
            let (a, b) = (
                std::fs::read(alone.join(f)).unwrap(),
                std::fs::read(together.join(f)).unwrap(),
            );
            assert!(
                a == b,
                "{f} differs between the study alone and in the run that shares its maps"
            );
        }
    }
    // The sweep's estimated error at R/r = 2 is the indices' (same design,
    // mode, matrix, grids and formula).
    let gi: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(together.join("gi.json")).unwrap()).unwrap();
    let (h, rows) = csv(&together.join("sw.csv"));
    let row = rows
        .iter()
        .find(|r| r[col(&h, "R_over_r")] == "2" && r[col(&h, "mode")] == "2" && r[col(&h, "matrix")] == "K")
        .expect("the sweep's row at R/r = 2, WM2, Kbar");
    let num = |s: &str| s.parse::<f64>().unwrap();
    assert_eq!(
        num(&row[col(&h, "kappa_mean")]),
        gi["at"]["kappa_mean"].as_f64().unwrap()
    );
    let est = num(&row[col(&h, "kappa_mean_error")]);
    assert!(est > 0.0 && est.is_finite(), "{est}");
    assert_eq!(est, gi["error_estimate"]["kappa_mean"].as_f64().unwrap());
    assert_eq!(
        num(&row[col(&h, "kappa_mean_xyt_error")]),
        gi["error_estimate"]["kappa_mean_xyt"].as_f64().unwrap()
    );
    // Without estimates, no error columns.
    let (h, _) = csv(&together.join("sw_b.csv"));
    assert!(!h.iter().any(|c| c.ends_with("_error")), "{h:?}");
}

/// The sharing happens: a sweep, then the paper's claims over the same
/// R/r, the global indices of the sweep's design at R/r = 2 first. Counted
/// in `summary.json`: the sweep takes its R/r = 2 means in WM2 (at n and
/// the two coarser grids) from the indices, and the claims take the means
/// of their circumradius sweep (2 designs × 2 modes) and their two maps
/// from the studies before; nothing of the inradius reading is shared.
#[test]
fn studies_of_a_run_are_served_what_earlier_ones_computed() {
    let text = format!(
        "{DESIGN}
[[study]]
name = \"gi\"
kind = \"global_indices\"
matrix = \"K\"
mode = 2
resolution = 17

[[study]]
name = \"sw\"
kind = \"sweep\"
R_over_r = [1.0, 2.0, 1.0]
resolution = 17

[[study]]
name = \"cl\"
kind = \"paper_claims\"
R_over_r = [1.0, 2.0, 1.0]
resolution = 17
"
    );
    let (_d, _out, summary) = run(&text);
    let sets = |k: usize| summary["studies"][k]["kappa_star_sets"].clone();
    let counts = |c: u64, f: u64| serde_json::json!({"computed": c, "from_cache": f});
    // Indices: n, and the two coarser grids.
    assert_eq!(sets(0), counts(3, 0));
    // Sweep: 2 designs × 2 modes × 3 grids, 3 of them the indices'.
    assert_eq!(sets(1), counts(9, 3));
    // Claims: per reading 2 maps and 2 × 2 sweep means (and the 2n checks):
    // the circumradius ones all served.
    assert_eq!(sets(2)["from_cache"], 6, "{}", sets(2));
}

/// The estimated error beside each mean of `global_indices` (the larger of
/// `|v_n − v_m| / (n/m − 1)` for the same mean at m ≈ n/2 and 2n/3) against the
/// error it estimates: the mean at 101² against a 4× finer grid (404²,
/// itself about 8 times closer, at the observed order ~1.5), the paper's
/// design, both modes, the three matrices. Measured (2026-12-20): the
/// estimate is 1.7 to 7 times the error (Abar WM1, whose error is only
/// 3e-5, 7×). Over n = 6..=60, 75, 101, 121, 151, 201, two designs and both
/// modes (720 cases, against 801²) it fell below the error in 121 cases and
/// below a third of it in 8; from the half-resolution mean alone, 206 and
/// 49 (docs/model.md). So an indicator of the order, not a bound: the test
/// asks for a factor within [1/3, 10] at 101².
#[test]
fn the_error_estimate_of_each_mean_is_of_the_order_of_its_error() {
    use isoloci::analysis::grid::Grid;
    use isoloci::analysis::maps::{Search, kappa_star_maps};
    use isoloci::kinematics::workspace::default_box;
    use isoloci::parallel::Parallelism;
    use isoloci::{Design, RReading, WorkingMode};
    let d = Design::with_big_r(1.0, 2.0, 2.0, RReading::Circumradius).unwrap();
    let par = Parallelism::all_cores().unwrap();
    let [x0, x1, y0, y1] = default_box(&d);
    for mode in [1, 2] {
        let wm = WorkingMode::new(mode).unwrap();
        let fine = kappa_star_maps(
            &d,
            wm,
            Grid::new(x0, x1, y0, y1, 404, 404),
            &Search::default(),
            &par,
            &|_| {},
        )
        .unwrap()
        .mean_kappa_star();
        for (s, m) in ["A", "B", "K"].iter().enumerate() {
            let text = format!(
                "[design]\nr = 1.0\nl = 2.0\nR = 2.0\nR_is = \"circumradius\"\n\n[[study]]\nname = \"g\"\nkind = \"global_indices\"\nmatrix = \"{m}\"\nmode = {mode}\nresolution = 101\n"
            );
            let (_dir, out) = common::run_scenario(&text, 2);
            let j: serde_json::Value =
                serde_json::from_str(&std::fs::read_to_string(out.join("g.json")).unwrap()).unwrap();
            let mean = j["at"]["kappa_mean"].as_f64().unwrap();
            let est = j["error_estimate"]["kappa_mean"].as_f64().unwrap();
            assert_eq!(j["error_estimate"]["from_resolutions"], serde_json::json!([51, 68]));
            let err = (mean - fine[s]).abs();
            println!(
                "WM{mode} {m}: mean {mean:.7}, 404² {:.7}, error {err:.2e}, estimate {est:.2e} ({:.2}×)",
                fine[s],
                est / err
            );
            assert!(
                est >= err / 3.0 && est <= err * 10.0,
                "WM{mode} {m}: estimate {est:.2e} against an error of {err:.2e}"
            );
        }
    }
}
