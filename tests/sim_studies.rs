//! `sim_probe` and `sim_trajectory` end to end: the files, their columns,
//! the simulated numbers against the closed-form statics, and bad input.

mod common;

use common::DESIGN;
use isoloci::{Design, Jacobians, Pose, WorkingMode};

#[test]
fn sim_probe_writes_the_documented_files_and_matches_the_statics() {
    let text = format!(
        "{DESIGN}
[[study]]
name = \"p\"
kind = \"sim_probe\"
poses = [[0.2, 0.1, 0.3], [5.0, 5.0, 0.0], [-0.85, 0.45, 1.1]]
mode = 1
k = 2.0e4
"
    );
    let (_tmp, out) = common::run_scenario(&text, 2);
    let csv = std::fs::read_to_string(out.join("p.csv")).unwrap();
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    assert_eq!(
        &header[..11],
        [
            "x",
            "y",
            "theta",
            "mode",
            "kappa_K",
            "kappa_K_sim",
            "compliance_rel_err",
            "force_rel_err",
            "jacobian_rel_err",
            "steps",
            "converged"
        ]
    );
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    assert_eq!(rows.len(), 3);
    // The unreachable pose is flagged, not fatal, and gives no numbers.
    assert_eq!(rows[1][10], "false");
    assert_eq!(rows[1][5], "NaN");

    let json: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(out.join("p.json")).unwrap()).unwrap();
    let design = Design::new(1.0, 2.0, 1.0).unwrap();
    let mode = WorkingMode::new(1).unwrap();
    for (i, e) in json.as_array().unwrap().iter().enumerate() {
        for key in ["x", "y", "theta", "mode", "converged", "compliance_sim", "force_sim"] {
            assert!(e.get(key).is_some(), "entry {i} lacks {key}");
        }
        if i == 1 {
            assert_eq!(e["converged"], false);
            assert!(e["compliance_sim"].is_null());
            continue;
        }
        assert_eq!(e["converged"], true, "{e}");
        let pose = Pose::new(
            e["x"].as_f64().unwrap(),
            e["y"].as_f64().unwrap(),
            e["theta"].as_f64().unwrap(),
        );
        let q = design.inverse(pose, mode).unwrap();
        let jac = Jacobians::new(&q, design.char_len());
        let k_mat = jac.k_matrix().unwrap();
        let j_mat = jac.j_matrix().unwrap();
        // C = J diag(1/k) J^T (SI) and F = -K^-T, column j for the unit
        // wrench along F_x, F_y, M_z (docs/model.md, "Statics").
        let c = j_mat * j_mat.transpose() / 2.0e4;
        let f = -k_mat.try_inverse().unwrap().transpose();
        let get = |key: &str, r: usize, col: usize| e[key][r][col].as_f64().unwrap();
        let (mut dc, mut df) = (0.0f64, 0.0f64);
        for r in 0..3 {
            for col in 0..3 {
                dc += (get("compliance_sim", r, col) - c[(r, col)]).powi(2);
                df += (get("force_sim", r, col) - f[(r, col)]).powi(2);
            }
        }
        // The probe accuracy targets of issue 4 at kappa(Kbar) >= 0.05
        // (tests/sim.rs measures them at the library level; here the files
        // must carry the same numbers).
        assert!(dc.sqrt() / c.norm() < 1e-5, "compliance error {}", dc.sqrt() / c.norm());
        assert!(df.sqrt() / f.norm() < 1e-6, "force error {}", df.sqrt() / f.norm());
    }
}

#[test]
fn sim_trajectory_records_every_step_with_the_documented_columns() {
    let text = format!(
        "{DESIGN}
[[study]]
name = \"t\"
kind = \"sim_trajectory\"
mode = 1
segment = {{ from = [0.0, 0.0, 0.0], to = [0.02, 0.01, 0.0] }}
speed = 0.1
sim = {{ ramp_time = 0.1, hold = 0.5 }}
"
    );
    let (_tmp, out) = common::run_scenario(&text, 2);
    let csv = std::fs::read_to_string(out.join("t.csv")).unwrap();
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    assert_eq!(
        &header[..14],
        [
            "t",
            "x",
            "y",
            "theta",
            "x_cmd",
            "y_cmd",
            "theta_cmd",
            "rho1",
            "rho2",
            "rho3",
            "f1",
            "f2",
            "f3",
            "constraint_violation"
        ]
    );
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    assert!(rows.len() > 100);
    let last = rows.last().unwrap();
    // The commanded pose ends at the segment's end; after the 0.5 s hold the
    // simulated one has settled onto it: the actuators (k = 1e4 N/m,
    // c = 200 N·s/m, ~1 kg) are near critically damped at ~100 rad/s, so the
    // 1e-4 m overshoot of the stop has decayed by e^-50.
    assert!((last[4] - 0.02).abs() < 1e-12 && (last[5] - 0.01).abs() < 1e-12);
    assert!(
        (last[1] - 0.02).abs() < 1e-8 && (last[2] - 0.01).abs() < 1e-8,
        "{last:?}"
    );
    let json: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(out.join("t.json")).unwrap()).unwrap();
    assert_eq!(json["result"]["status"], "completed");
    assert_eq!(json["result"]["final"]["same_assembly_as_commanded"], true);
    assert!(out.join("t_tracking.png").exists() && out.join("t_forces.svg").exists());
}

#[test]
fn bad_sim_keys_are_refused_naming_them() {
    let dir = tempfile::tempdir().unwrap();
    let check = |body: &str, fragments: &[&str]| {
        let file = dir.path().join("bad.toml");
        std::fs::write(&file, format!("{DESIGN}[[study]]\nname = \"s\"\n{body}")).unwrap();
        let e = isoloci::app::scenario::Scenario::load(&file)
            .expect_err(body)
            .to_string();
        for f in fragments {
            assert!(e.contains(f), "{body}: {e} lacks {f}");
        }
    };
    check(
        "kind = \"sim_probe\"\nposes = [[0.0, 0.0, 0.0]]\nmode = 1\nk = 1e4\nsim = { dtt = 0.1 }\n",
        &["dtt"],
    );
    check(
        "kind = \"sim_probe\"\nposes = [[0.0, 0.0, 0.0]]\nmode = 1\nk = -1.0\n",
        &["study[1].k", "N/m"],
    );
    check(
        "kind = \"sim_probe\"\nposes = [[0.0, 0.0, 0.0]]\nmode = 1\nk = 1e4\nsim = { dt = -0.1 }\n",
        &["study[1].sim", "dt"],
    );
    check(
        "kind = \"sim_trajectory\"\nmode = 1\n",
        &["study[1].segment", "exactly one of"],
    );
    check(
        "kind = \"sim_trajectory\"\nmode = 1\nwaypoints = [[0.0, 0.0, 0.0]]\n",
        &["study[1].waypoints", "1 entry", "at least 2 poses"],
    );
    check(
        "kind = \"sim_trajectory\"\nmode = 1\ncircle = { centre = [0.0, 0.0], radius = 0.0 }\n",
        &["study[1].circle", "radius"],
    );
}

#[test]
fn a_probe_that_runs_out_of_steps_says_not_converged_in_the_csv_and_the_json() {
    // Settles take 19 to 44 steps at the defaults: 5 are too few.
    let text = format!(
        "{DESIGN}
[[study]]
name = \"p\"
kind = \"sim_probe\"
poses = [[0.2, 0.1, 0.3]]
mode = 1
k = 1.0e4
sim = {{ max_steps = 5 }}
"
    );
    let (_tmp, out) = common::run_scenario(&text, 1);
    let csv = std::fs::read_to_string(out.join("p.csv")).unwrap();
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let row: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |name: &str| row[header.iter().position(|h| *h == name).unwrap()];
    assert_eq!(col("status"), "not_converged", "{csv}");
    assert_eq!(col("converged"), "false", "{csv}");
    let json: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(out.join("p.json")).unwrap()).unwrap();
    assert_eq!(json[0]["probe"]["status"], "not_converged", "{json}");
}
