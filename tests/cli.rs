//! The command line as a user meets it: every kind of bad input gives a
//! one-paragraph message naming the file, key or argument, and exit status 2
//! (never a panic); `--json` output carries the documented keys; `run`
//! never leaves a half-written result in place of a good one.

use assert_cmd::Command;
use predicates::prelude::*;
use std::path::{Path, PathBuf};

fn isoloci() -> Command {
    Command::cargo_bin("isoloci").unwrap()
}

fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

const DESIGN: &str = "[design]\nr = 1.0\nl = 2.0\nR = 2.0\n";

/// Runs `args`, expects exit status 2 and a stderr that mentions every
/// fragment, is one paragraph (no blank line inside) and has no backtrace.
fn rejects(args: &[&str], fragments: &[&str]) {
    let out = isoloci().args(args).output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(
        out.status.code(),
        Some(2),
        "args {args:?}: status {:?}, stderr {err}",
        out.status
    );
    for f in fragments {
        assert!(err.contains(f), "args {args:?}: stderr lacks {f:?}: {err}");
    }
    assert!(!err.contains("panicked") && !err.contains("RUST_BACKTRACE"), "{err}");
    assert!(err.starts_with("error:"), "{err}");
}

#[test]
fn bad_scenarios_are_refused_naming_file_key_and_expectation() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let cases: Vec<(&str, String, Vec<&str>)> = vec![
        (
            "syntax.toml",
            "[design\nr = 1.0\n".into(),
            vec!["syntax.toml:1:", "expected `]`"],
        ),
        (
            "unknown.toml",
            format!("{DESIGN}colour = 3\n"),
            vec!["unknown.toml:5:", "unknown field `colour`", "expected one of"],
        ),
        (
            "type.toml",
            "[design]\nr = \"one\"\nl = 2.0\nR = 2.0\n".into(),
            vec!["type.toml:2:", "r = \"one\"", "expected a number"],
        ),
        (
            "negative.toml",
            "[design]\nr = -1.0\nl = 2.0\nR = 2.0\n".into(),
            vec!["negative.toml", "design.r", "-1", "[1e-6, 1e6] m"],
        ),
        (
            "both.toml",
            format!("{DESIGN}rail_offset = 1.0\n"),
            vec!["both.toml", "design.rail_offset", "not both"],
        ),
        (
            "stroke.toml",
            format!("{DESIGN}stroke = [1.0, -1.0]\n"),
            vec!["stroke.toml", "design.stroke", "rho_min < rho_max"],
        ),
        (
            "nodesign.toml",
            "[[study]]\nname = \"a\"\nkind = \"isotropy\"\n".into(),
            vec!["nodesign.toml", "[design]"],
        ),
        (
            "kind.toml",
            format!("{DESIGN}[[study]]\nname = \"a\"\nkind = \"mapp\"\n"),
            vec!["kind.toml:7:", "study[1].kind", "\"mapp\"", "poses"],
        ),
        (
            "study_key.toml",
            format!("{DESIGN}[[study]]\nname = \"a\"\nkind = \"poses\"\nposes = [[0.0, 0.0, 0.0]]\nmode = 1\n"),
            vec!["study_key.toml:9:", "unknown field `mode`", "modes"],
        ),
        (
            "study_type.toml",
            format!("{DESIGN}[[study]]\nname = \"a\"\nkind = \"poses\"\nposes = [[0.0, 0.0]]\n"),
            vec!["study_type.toml:8:", "poses = [[0.0, 0.0]]", "exactly 3 numbers"],
        ),
        (
            "mode9.toml",
            format!("{DESIGN}[[study]]\nname = \"a\"\nkind = \"isotropy\"\nmodes = [1, 9]\n"),
            vec!["mode9.toml:8:", "working mode 9", "1..8"],
        ),
        (
            "dup.toml",
            format!(
                "{DESIGN}[[study]]\nname = \"a\"\nkind = \"isotropy\"\n[[study]]\nname = \"a\"\nkind = \"isotropy\"\n"
            ),
            vec!["dup.toml", "study[2].name", "unique"],
        ),
    ];
    for (name, text, fragments) in &cases {
        let p = write(d, name, text);
        let p = p.to_str().unwrap();
        rejects(&["check", p], fragments);
        rejects(&["run", p, "--out", d.join("out").to_str().unwrap()], fragments);
    }
    rejects(
        &["check", d.join("missing.toml").to_str().unwrap()],
        &["missing.toml", "cannot read"],
    );
    // A design file with an error is refused by eval and dk too.
    let neg = d.join("negative.toml");
    rejects(
        &[
            "eval",
            "--design",
            neg.to_str().unwrap(),
            "--pose",
            "0,0,0",
            "--mode",
            "1",
        ],
        &["design.r"],
    );
    rejects(
        &["dk", "--design", neg.to_str().unwrap(), "--rho", "0,0,0"],
        &["design.r"],
    );
}

#[test]
fn bad_arguments_are_refused_naming_the_argument() {
    let dir = tempfile::tempdir().unwrap();
    let f = write(dir.path(), "d.toml", DESIGN);
    let f = f.to_str().unwrap();
    rejects(
        &["eval", "--design", f, "--pose", "0,0", "--mode", "1"],
        &["--pose", "three comma-separated numbers"],
    );
    rejects(
        &["eval", "--design", f, "--pose", "0,a,0", "--mode", "1"],
        &["--pose", "\"0,a,0\""],
    );
    rejects(
        &["eval", "--design", f, "--pose", "0,nan,0", "--mode", "1"],
        &["--pose", "finite"],
    );
    rejects(
        &["eval", "--design", f, "--pose", "0,0,0", "--mode", "9"],
        &["--mode", "working mode 9"],
    );
    rejects(
        &["eval", "--design", f, "--pose", "0,0,0", "--mode", "1", "--k", "-5"],
        &["--k", "[1e-3, 1e12] N/m"],
    );
    rejects(
        &[
            "eval", "--design", f, "--pose", "0,0,0", "--mode", "1", "--wrench", "1,2",
        ],
        &["--wrench"],
    );
    // --rho is an alias of --q, which clap names.
    rejects(&["dk", "--design", f, "--rho", "1,2"], &["--q"]);
    rejects(&["eval", "--pose", "0,0,0", "--mode", "1"], &["--design"]);
}

#[test]
fn eval_json_has_the_documented_keys() {
    let dir = tempfile::tempdir().unwrap();
    let f = write(dir.path(), "d.toml", DESIGN);
    let out = isoloci()
        .args([
            "eval",
            "--design",
            f.to_str().unwrap(),
            "--pose=-0.1,0.2,0.3",
            "--mode",
            "2",
        ])
        .args(["--k", "1e4", "--wrench", "1,0,0.5", "--json"])
        .output()
        .unwrap();
    assert!(out.status.success());
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    for key in [
        "reachable",
        "rho",
        "m",
        "det_A",
        "det_B",
        "kappa_A",
        "kappa_B",
        "kappa_K",
        "L",
        "parallel_singular",
        "serial_singular",
        "compliance",
        "actuator_forces",
        "displacement",
    ] {
        assert!(v.get(key).is_some_and(|x| !x.is_null()), "missing {key}: {v}");
    }
    assert_eq!(v["reachable"], true);
    assert_eq!(v["compliance"].as_array().unwrap().len(), 3);
    // The displacement is C·w with the C printed.
    let c: Vec<Vec<f64>> = serde_json::from_value(v["compliance"].clone()).unwrap();
    let d: Vec<f64> = serde_json::from_value(v["displacement"].clone()).unwrap();
    let w = [1.0, 0.0, 0.5];
    for i in 0..3 {
        let cw: f64 = (0..3).map(|j| c[i][j] * w[j]).sum();
        assert!((cw - d[i]).abs() <= 1e-12 * cw.abs().max(1e-12));
    }
    // An unreachable pose is an answer, not an error.
    let out = isoloci()
        .args([
            "eval",
            "--design",
            f.to_str().unwrap(),
            "--pose",
            "9,9,0",
            "--mode",
            "1",
            "--json",
        ])
        .output()
        .unwrap();
    assert!(out.status.success());
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["reachable"], false);
    assert!(v["why"].as_str().unwrap().contains("leg"));
}

#[test]
fn dk_json_lists_every_solution_with_its_mode() {
    let dir = tempfile::tempdir().unwrap();
    let f = write(dir.path(), "d.toml", DESIGN);
    let out = isoloci()
        .args(["dk", "--design", f.to_str().unwrap(), "--rho=0.3,-0.4,1.1", "--json"])
        .output()
        .unwrap();
    assert!(out.status.success());
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let sols = v["solutions"].as_array().unwrap();
    assert!(!sols.is_empty());
    for s in sols {
        for key in ["x", "y", "theta", "mode", "det_A", "residual"] {
            assert!(s.get(key).is_some(), "missing {key}: {s}");
        }
        assert!(s["residual"].as_f64().unwrap() < 1e-9);
    }
    // The text form is labelled, with units.
    isoloci()
        .args(["dk", "--design", f.to_str().unwrap(), "--rho", "2,2,2"])
        .assert()
        .success()
        .stdout(predicate::str::contains("assembly mode").and(predicate::str::contains("x (m)")));
}

#[test]
fn a_failed_run_keeps_the_previous_results() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let good = write(
        d,
        "s.toml",
        &format!("{DESIGN}[[study]]\nname = \"p\"\nkind = \"poses\"\nposes = [[0.0, 0.0, 0.0]]\nmodes = [1]\n"),
    );
    let out = d.join("results");
    isoloci()
        .args(["run", good.to_str().unwrap(), "--out", out.to_str().unwrap(), "-q"])
        .assert()
        .success();
    let summary = std::fs::read_to_string(out.join("summary.json")).unwrap();
    assert!(out.join("p.csv").exists() && out.join("p.json").exists() && out.join("report.md").exists());
    // The same file made invalid: refused, and the old results stay whole.
    std::fs::write(&good, format!("{DESIGN}[[study]]\nname = \"p\"\nkind = \"poses\"\n")).unwrap();
    isoloci()
        .args(["run", good.to_str().unwrap(), "--out", out.to_str().unwrap()])
        .assert()
        .code(2);
    assert_eq!(std::fs::read_to_string(out.join("summary.json")).unwrap(), summary);
    // An output folder that cannot be made (its parent is a file): refused
    // before any work, as an input error.
    let blocker = write(d, "blocker", "not a folder");
    let out2 = blocker.join("sub");
    std::fs::write(
        &good,
        format!("{DESIGN}[[study]]\nname = \"p\"\nkind = \"poses\"\nposes = [[0.0, 0.0, 0.0]]\n"),
    )
    .unwrap();
    let o = isoloci()
        .args(["run", good.to_str().unwrap(), "--out", out2.to_str().unwrap()])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(String::from_utf8_lossy(&o.stderr).contains("blocker is not a folder"));
    // No staging folders are left behind.
    let leftovers: Vec<_> = std::fs::read_dir(d)
        .unwrap()
        .filter_map(|e| e.ok())
        .filter(|e| e.file_name().to_string_lossy().contains(".partial-"))
        .collect();
    assert!(leftovers.is_empty(), "{leftovers:?}");
}

#[test]
fn indices_reports_the_convergence_check() {
    let dir = tempfile::tempdir().unwrap();
    let f = write(dir.path(), "d.toml", DESIGN);
    let f = f.to_str().unwrap();
    let out = isoloci()
        .args([
            "indices",
            "--design",
            f,
            "--matrix",
            "K",
            "--mode",
            "1",
            "--resolution",
            "61",
            "--convergence",
            "--json",
        ])
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let exact = v["S_exact"].as_f64().unwrap();
    for key in ["at", "at_double"] {
        let i = &v[key];
        // The grid area converges to the exact polygon area: at 61 cells the
        // boundary cells (about 4·61 of 61², each half in) bound the error
        // near 3 %.
        let s = i["S_grid"].as_f64().unwrap();
        assert!((s - exact).abs() < 0.03 * exact, "{key}: S_grid {s} vs exact {exact}");
        let k = i["kappa_mean"].as_f64().unwrap();
        assert!(k > 0.0 && k < 1.0);
    }
    assert_eq!(v["at_double"]["resolution"], 122);
    let change = v["change_kappa_mean"].as_f64().unwrap();
    let direct = v["at_double"]["kappa_mean"].as_f64().unwrap() - v["at"]["kappa_mean"].as_f64().unwrap();
    assert_eq!(change, direct);
    // The estimated errors are the global_indices study's, to the bit.
    let scenario = write(
        dir.path(),
        "s.toml",
        &format!(
            "{DESIGN}\n[[study]]\nname = \"g\"\nkind = \"global_indices\"\nmatrix = \"K\"\nmode = 1\nresolution = 61\n"
        ),
    );
    let out_dir = dir.path().join("out");
    let run = isoloci()
        .args([
            "run",
            scenario.to_str().unwrap(),
            "--quiet",
            "--out",
            out_dir.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    assert!(run.status.success(), "{}", String::from_utf8_lossy(&run.stderr));
    let g: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(out_dir.join("g.json")).unwrap()).unwrap();
    assert_eq!(v["error_estimate"]["from_resolutions"], serde_json::json!([31, 41]));
    for k in ["kappa_mean", "kappa_mean_xyt"] {
        let e = v["error_estimate"][k].as_f64().unwrap();
        assert!(e > 0.0 && e.is_finite(), "{k}: {e}");
        assert_eq!(v["error_estimate"][k], g["error_estimate"][k], "{k}");
    }
    rejects(
        &["indices", "--design", f, "--matrix", "Q", "--mode", "1"],
        &["--matrix", "A, B or K"],
    );
    rejects(&["indices", "--design", f, "--matrix", "A", "--mode", "9"], &["--mode"]);
    rejects(
        &[
            "indices",
            "--design",
            f,
            "--matrix",
            "A",
            "--mode",
            "1",
            "--resolution",
            "1",
        ],
        &["--resolution"],
    );
}

#[test]
fn a_path_out_of_the_workspace_is_refused_by_check_and_run_once_clearly() {
    let dir = tempfile::tempdir().unwrap();
    let f = write(
        dir.path(),
        "t.toml",
        &format!(
            "{DESIGN}[[study]]\nname = \"t\"\nkind = \"sim_trajectory\"\nmode = 1\nsegment = {{ from = [0.0, 0.0, 0.0], to = [0.0, 3.0, 0.0] }}\n"
        ),
    );
    let out_dir = dir.path().join("out");
    let out = isoloci()
        .args([
            "run",
            f.to_str().unwrap(),
            "--out",
            out_dir.to_str().unwrap(),
            "--quiet",
        ])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    // An input error, found before any work: the study's key, the time and
    // the pose where the path fails, said once.
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(
        err.contains("study[1].segment") && err.contains("serial singularity at t ="),
        "{err}"
    );
    assert_eq!(err.matches("serial singularity").count(), 1, "{err}");
    assert!(!out_dir.exists(), "a refused run left {}", out_dir.display());
    // check refuses it the same way.
    let check = isoloci().args(["check", f.to_str().unwrap()]).output().unwrap();
    assert_eq!(check.status.code(), Some(2));
    assert_eq!(String::from_utf8_lossy(&check.stderr), err);
}

#[test]
fn command_line_values_take_the_scenario_rules_and_spellings() {
    let dir = tempfile::tempdir().unwrap();
    let f = write(dir.path(), "d.toml", DESIGN);
    let f = f.to_str().unwrap();
    let indices = |extra: &[&'static str]| -> Vec<String> {
        let mut v: Vec<String> = ["indices", "--design", f, "--mode", "1"].map(String::from).to_vec();
        v.extend(extra.iter().map(|s| s.to_string()));
        v
    };
    // One spelling of a matrix, the scenario's.
    for m in ["Kbar", "Abar", "k"] {
        let args = indices(&["--matrix", m]);
        let args: Vec<&str> = args.iter().map(String::as_str).collect();
        rejects(
            &args,
            &["--matrix", "expected A, B or K (the scenario key matrix's spelling"],
        );
    }
    // The rules and messages of the scenario keys rho, wrench and k.
    rejects(
        &["dk", "--design", f, "--rho", "1e300,0,0"],
        &["--q", "[1e300, 0, 0] (expected joint coordinates within ±1e7 m)"],
    );
    rejects(
        &[
            "eval",
            "--design",
            f,
            "--pose",
            "0,0,0",
            "--mode",
            "1",
            "--wrench",
            "1e300,0,0",
        ],
        &["--wrench", "(expected [F_x, F_y, M_z] in N, N, N·m, each within ±1e12)"],
    );
    rejects(
        &["eval", "--design", f, "--pose", "0,0,0", "--mode", "1", "--k", "1,2"],
        &["--k", "one stiffness or three"],
    );
    // A negative number is a value out of range, not an unknown flag.
    for (arg, v, says) in [
        ("--mode", "-1", "1..8"),
        ("--resolution", "-3", "2..=4001"),
        ("--threads", "-1", "1..=256"),
    ] {
        let args = indices(&["--matrix", "K", arg, v]);
        let mut args: Vec<&str> = args.iter().map(String::as_str).collect();
        if arg == "--mode" {
            // indices() gave a mode already; this one replaces it.
            args.drain(3..5);
        }
        rejects(&args, &[arg, v, says]);
    }
    // The convergence check computes at twice the resolution.
    let args = indices(&["--matrix", "K", "--convergence", "--resolution", "2001"]);
    let args: Vec<&str> = args.iter().map(String::as_str).collect();
    rejects(&args, &["--resolution 2001 with --convergence", "at most 2000"]);
}

#[test]
fn indices_says_what_is_degenerate_and_names_design_keys() {
    let dir = tempfile::tempdir().unwrap();
    // No point is reachable: the mean is undefined, and said on stderr.
    let empty = write(dir.path(), "e.toml", "[design]\nr = 1.0\nl = 0.01\nR = 20.0\n");
    let out = isoloci()
        .args([
            "indices",
            "--design",
            empty.to_str().unwrap(),
            "--matrix",
            "K",
            "--mode",
            "1",
        ])
        .args(["--resolution", "5"])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{err}");
    assert_eq!(err.matches("warning:").count(), 1, "{err}");
    assert!(err.contains("warning: the design's workspace is empty"), "{err}");
    // A stroke makes S a curved region: estimated, with its error stated
    // (text and JSON, as the global_indices study).
    let stroke = write(dir.path(), "s.toml", &format!("{DESIGN}stroke = [-3.0, 3.0]\n"));
    let args = [
        "indices",
        "--design",
        stroke.to_str().unwrap(),
        "--matrix",
        "K",
        "--mode",
        "1",
        "--resolution",
        "21",
    ];
    let out = isoloci().args(args).output().unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    assert!(text.contains("S (estimate)") && text.contains("m² ±"), "{text}");
    let out = isoloci().args(args).arg("--json").output().unwrap();
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let (s, e) = (v["S"].as_f64().unwrap(), v["S_error"].as_f64().unwrap());
    assert!(v["S_exact"].is_null() && s > 0.0 && e > 0.0 && e <= 1e-3 * s, "{v}");
}

/// `--name` picks one design of a file with named designs (the shipped
/// families scenario); without it, or with a name the file lacks, the
/// refusal says what to write.
#[test]
fn name_picks_a_named_design() {
    let f = concat!(env!("CARGO_MANIFEST_DIR"), "/scenarios/families.toml");
    let out = isoloci()
        .args([
            "eval", "--design", f, "--name", "rrr", "--pose", "0,0,0", "--mode", "1", "--json",
        ])
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["reachable"], true);
    assert!(v.get("rho").is_none(), "a 3-RRR has no rho: {v}");
    // A 3-RPR's legs have no branches: its one mode is WM1, without signs.
    let out = isoloci()
        .args([
            "eval", "--design", f, "--name", "rpr", "--pose", "0,0,0.9", "--mode", "1",
        ])
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(text.contains("WM1") && !text.contains("(-,-,-)"), "{text}");
    rejects(
        &["eval", "--design", f, "--pose", "0,0,0", "--mode", "1"],
        &["--name NAME", "rrr"],
    );
    rejects(
        &["dk", "--design", f, "--name", "zz", "--q", "1,1,1"],
        &["--name \"zz\"", "prr, rpr, rrr, six"],
    );
}
