//! Families through the scenario layer: a 3-PRR `[mechanism]` built from the
//! paper's design gives every output of the `[design]` file to 1e-12
//! (`docs/scenarios.md`, "`[mechanism]`"); named
//! designs; the symmetric shorthands, `vary` sweeps and the refusals of
//! `[mechanism]` tables.

mod common;

use common::run_scenario;
use std::path::Path;

/// The studies both files run (every analysis kind that takes any design).
const STUDIES: &str = r#"
[[study]]
name = "poses"
kind = "poses"
poses = [[0.0, 0.0, 0.0], [0.2, 0.1, 0.3], [0.5, -0.3, -0.4], [3.0, 3.0, 0.0]]
k = 1.0e4
wrench = [1.0, -0.5, 0.2]

[[study]]
name = "dk"
kind = "direct_kinematics"
rho = [[2.0, 2.0, 2.0], [1.7, 2.2, 1.9], [0.3, -0.4, 1.1]]

[[study]]
name = "iso"
kind = "isotropy"
modes = [1, 2, 5]

[[study]]
name = "map"
kind = "kappa_map"
matrix = "K"
mode = 2
resolution = 31

[[study]]
name = "panels"
kind = "kappa_map_panels"
matrix = "A"
modes = [1, 6]
resolution = 25

[[study]]
name = "fixed"
kind = "fixed_orientation_map"
matrix = "B"
mode = 3
theta_deg = 20.0
resolution = 25

[[study]]
name = "loci"
kind = "singularity_loci"
theta = 0.3
resolution = 61

[[study]]
name = "indices"
kind = "global_indices"
matrix = "K"
mode = 1
resolution = 25
"#;

const PAPER: &str = "[design]\nr = 1.0\nl = 2.0\nR = 2.0\n";

/// The paper's design as a `[mechanism]`: rail i through d·n_i with angle
/// alpha_i = 180°, 300°, 60°, platform points r·n_i, links l.
fn mechanism() -> String {
    let mut s = String::from("[mechanism]\nfamily = \"PRR\"\n");
    let n = |deg: f64| {
        let a = deg.to_radians();
        (a.sin(), -a.cos())
    };
    let angles = [180.0, 300.0, 60.0];
    let pts: Vec<String> = angles
        .iter()
        .map(|&a| {
            let (x, y) = n(a);
            format!("[{x:?}, {y:?}]")
        })
        .collect();
    s += &format!("platform = [{}]\n", pts.join(", "));
    for a in angles {
        let (x, y) = n(a);
        s += &format!("[[mechanism.leg]]\nrail_point = [{x:?}, {y:?}]\nrail_angle_deg = {a:?}\nlength = 2.0\n");
    }
    s
}

/// Splits text into alternating non-number and number tokens.
fn tokens(s: &str) -> Vec<(bool, String)> {
    let mut out: Vec<(bool, String)> = Vec::new();
    let b = s.as_bytes();
    let mut i = 0;
    while i < b.len() {
        let starts_number = b[i].is_ascii_digit()
            || (b[i] == b'-'
                && i + 1 < b.len()
                && b[i + 1].is_ascii_digit()
                && (i == 0 || !b[i - 1].is_ascii_alphanumeric()));
        if starts_number {
            let mut j = i + 1;
            while j < b.len()
                && (b[j].is_ascii_digit()
                    || b[j] == b'.'
                    || b[j] == b'e'
                    || b[j] == b'E'
                    || ((b[j] == b'-' || b[j] == b'+') && (b[j - 1] == b'e' || b[j - 1] == b'E')))
            {
                j += 1;
            }
            out.push((true, s[i..j].to_string()));
            i = j;
        } else {
            let mut j = i + 1;
            while j < b.len() && !(b[j].is_ascii_digit() || b[j] == b'-') {
                j += 1;
            }
            match out.last_mut() {
                Some((false, t)) => t.push_str(&s[i..j]),
                _ => out.push((false, s[i..j].to_string())),
            }
            i = j;
        }
    }
    out
}

/// Compares two output files number by number: relative 1e-12, absolute
/// 1e-12·`scale` near zero (every quantity here is at most of order
/// scale⁴, and differences are rounding of ~1e-16 relative). Returns the
/// worst relative difference, or what differs.
fn compare(a: &str, b: &str, scale: f64) -> Result<f64, String> {
    let (ta, tb) = (tokens(a), tokens(b));
    if ta.len() != tb.len() {
        return Err(format!("{} vs {} tokens", ta.len(), tb.len()));
    }
    let mut worst = 0.0f64;
    for ((na, sa), (nb, sb)) in ta.iter().zip(&tb) {
        if na != nb || (!na && sa != sb) {
            return Err(format!("{sa:?} vs {sb:?}"));
        }
        if *na && sa != sb {
            let (x, y): (f64, f64) = (sa.parse().unwrap(), sb.parse().unwrap());
            let d = (x - y).abs() / x.abs().max(y.abs()).max(scale);
            if d > 1e-12 {
                return Err(format!("{sa} vs {sb} ({d:e})"));
            }
            worst = worst.max(d);
        }
    }
    Ok(worst)
}

#[test]
fn a_prr_mechanism_from_the_paper_design_gives_every_output_to_1e12() {
    let (_k1, paper) = run_scenario(&format!("{PAPER}{STUDIES}"), 2);
    let (_k2, mech) = run_scenario(&format!("{}{STUDIES}", mechanism()), 2);
    let mut files: Vec<String> = std::fs::read_dir(&paper)
        .unwrap()
        .filter_map(|e| e.ok())
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|f| (f.ends_with(".csv") || f.ends_with(".json")) && f != "summary.json")
        .collect();
    files.sort();
    assert!(files.len() >= 12, "{files:?}");
    let mut worst = 0.0f64;
    for f in &files {
        let a = std::fs::read_to_string(paper.join(f)).unwrap();
        let b = std::fs::read_to_string(mech.join(f)).unwrap_or_else(|e| panic!("{f}: {e}"));
        match compare(&a, &b, 1.0) {
            Ok(w) => worst = worst.max(w),
            Err(e) => panic!("{f}: {e}"),
        }
    }
    println!(
        "[mechanism] vs [design]: {} files, worst relative difference {worst:e}",
        files.len()
    );
    // The mechanism was recognised as the paper's design: its table is
    // echoed as written, its report states the paper's parameters.
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(mech.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["design"]["family"], "PRR");
    assert_eq!(summary["rail_offset"], 1.0);
    // The study summaries agree too (numbers rounded to 6 digits).
    let s = |dir: &Path| -> serde_json::Value {
        serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap()
    };
    let (sa, sb) = (s(&paper), s(&mech));
    for (x, y) in sa["studies"]
        .as_array()
        .unwrap()
        .iter()
        .zip(sb["studies"].as_array().unwrap())
    {
        let (ta, tb) = (x["summary"].as_str().unwrap(), y["summary"].as_str().unwrap());
        assert!(compare(ta, tb, 1.0).is_ok(), "{ta} vs {tb}");
    }
}

#[test]
fn named_designs_run_side_by_side() {
    let text = r#"
[designs.paper]
r = 1.0
l = 2.0
R = 2.0

[designs.rrr]
family = "RRR"
r = 0.5
R = 2.0
lengths = [1.2, 1.0]

[mechanisms.rpr]
family = "RPR"
platform = [[0.0, 0.9], [-0.8, -0.45], [0.7, -0.5]]
[[mechanisms.rpr.leg]]
base = [0.2, 3.1]
stroke = [1.2, 4.0]
[[mechanisms.rpr.leg]]
base = [-2.8, -1.4]
stroke = [0.9, 3.6]
[[mechanisms.rpr.leg]]
base = [2.6, -1.9]
stroke = [1.4, 4.4]

[[study]]
name = "paper_map"
kind = "kappa_map"
design = "paper"
matrix = "K"
mode = 1
resolution = 21

[[study]]
name = "rrr_map"
kind = "kappa_map_panels"
design = "rrr"
matrix = "K"
modes = [1, 2]
resolution = 21

[[study]]
name = "rpr_poses"
kind = "poses"
design = "rpr"
poses = [[0.0, 0.0, 0.0], [0.3, 0.2, 0.4]]

[[study]]
name = "rrr_sweep"
kind = "sweep"
design = "rrr"
vary = { R = [1.8, 2.2, 0.2], "lengths[0]" = [1.1, 1.3, 0.2] }
matrices = ["K"]
modes = [1]
resolution = 11

[[study]]
name = "rpr_indices"
kind = "global_indices"
design = "rpr"
matrix = "K"
mode = 1
resolution = 21
"#;
    let (_keep, out) = run_scenario(text, 2);
    // An estimated S comes with its error, in the CSV as in the JSON.
    let indices = std::fs::read_to_string(out.join("rpr_indices.csv")).unwrap();
    assert!(indices.starts_with("resolution,S,S_error,S_grid,"), "{indices}");
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    // The named designs are echoed, and each study names its own.
    let designs = summary["designs"].as_object().unwrap();
    assert_eq!(designs.len(), 3);
    assert_eq!(designs["rrr"]["family"], "RRR");
    assert_eq!(summary["studies"][1]["design"], "rrr");
    assert!(summary.get("design").is_none());
    // The RPR's poses: q, b = 1, no m columns.
    let poses = std::fs::read_to_string(out.join("rpr_poses.csv")).unwrap();
    let header: Vec<&str> = poses.lines().next().unwrap().split(',').collect();
    assert!(header.contains(&"rho1") && !header.contains(&"m1") && header.contains(&"b3"));
    // A 3-RPR has one working mode.
    assert!(poses.lines().count() == 3, "{poses}");
    // The sweep: two varied keys as columns, one S figure per lengths[0].
    let sweep = std::fs::read_to_string(out.join("rrr_sweep.csv")).unwrap();
    assert!(sweep.starts_with("R,lengths[0],mode,matrix,S,S_error,"), "{sweep}");
    assert_eq!(sweep.lines().count(), 1 + 3 * 2);
    // The varied values as written (1.1 + 0.2 is 1.3000000000000003 in
    // floating point; the sweep rounds to 12 digits).
    for line in sweep.lines().skip(1) {
        let l1 = line.split(',').nth(1).unwrap();
        assert!(l1 == "1.1" || l1 == "1.3", "{line}");
    }
    for l1 in ["1.1", "1.3"] {
        assert!(
            out.join(format!("rrr_sweep_lengths0_{l1}_S.png")).exists(),
            "lengths[0] = {l1}"
        );
    }
    // Every S estimate states its error, within the tolerance.
    for line in sweep.lines().skip(1) {
        let c: Vec<f64> = line.split(',').map(|v| v.parse().unwrap_or(f64::NAN)).collect();
        assert!(c[5] > 0.0 && c[5] <= 1e-3 * c[4], "{line}");
    }
}

#[test]
fn mechanism_tables_are_refused_with_the_key_named() {
    let check = |text: &str| -> String {
        let dir = tempfile::tempdir().unwrap();
        let f = dir.path().join("s.toml");
        std::fs::write(&f, format!("{text}\n[[study]]\nname = \"a\"\nkind = \"isotropy\"\n")).unwrap();
        match isoloci::app::scenario::Scenario::load(&f) {
            Ok(_) => "accepted".into(),
            Err(e) => e.to_string(),
        }
    };
    let rpr_leg = |b: &str, s: &str| format!("[[mechanism.leg]]\nbase = {b}\nstroke = {s}\n");
    let rpr = |legs: &[String]| {
        format!(
            "[mechanism]\nfamily = \"RPR\"\nplatform = [[0.0, 0.9], [-0.8, -0.45], [0.7, -0.5]]\n{}",
            legs.concat()
        )
    };
    let good = [
        rpr_leg("[0.2, 3.1]", "[1.2, 4.0]"),
        rpr_leg("[-2.8, -1.4]", "[0.9, 3.6]"),
        rpr_leg("[2.6, -1.9]", "[1.4, 4.4]"),
    ];
    assert_eq!(check(&rpr(&good)), "accepted");
    let cases: Vec<(String, &str)> = vec![
        (rpr(&good[..2]), "mechanism.leg"),
        (
            rpr(&[
                good[0].clone(),
                format!("{}rail_point = [0.0, 1.0]\n", good[1]),
                good[2].clone(),
            ]),
            "mechanism.leg[2].rail_point",
        ),
        (
            rpr(&[good[0].clone(), rpr_leg("[-2.8, -1.4]", "[0.0, 3.6]"), good[2].clone()]),
            "mechanism.leg[2].stroke",
        ),
        (
            rpr(&[
                good[0].clone(),
                good[1].clone(),
                "[[mechanism.leg]]\nbase = [2.6, -1.9]\n".into(),
            ]),
            "mechanism.leg[3].stroke",
        ),
        (
            rpr(&good).replace(
                "[[0.0, 0.9], [-0.8, -0.45], [0.7, -0.5]]",
                "[[0.0, 0.0], [1.0, 1.0], [2.0, 2.0]]",
            ),
            "mechanism.platform",
        ),
        (rpr(&good).replace("\"RPR\"", "\"RRP\""), "\"PRR\", \"RPR\" or \"RRR\""),
        (format!("{PAPER}{}", rpr(&good)), "mechanism"),
        (
            "[design]\nfamily = \"RRR\"\nr = 0.5\nR = 2.0\nlengths = [1.2, 1.0]\nR_is = \"inradius\"\n".into(),
            "design.R_is",
        ),
        ("[design]\nfamily = \"RPR\"\nr = 0.5\nR = 2.0\n".into(), "design.stroke"),
        (
            "[design]\nfamily = \"RPR\"\nr = 0.5\nR = 2.0\nstroke = [1.0, 3.0]\nlengths = [1.0, 1.0]\n".into(),
            "design.lengths",
        ),
        (
            "[design]\nfamily = \"RRR\"\nr = 0.5\nR = 2.0\nlengths = [1.2, -1.0]\n".into(),
            "design.lengths[1]",
        ),
    ];
    for (text, key) in cases {
        let e = check(&text);
        let named = e.contains(&format!("{key}:")) || (key.starts_with('"') && e.contains(key));
        assert!(named, "expected {key}, got: {e}\n{text}");
    }
    // A mode the family does not have; a kind the design cannot run.
    let e = check(&format!(
        "{}\n[[study]]\nname = \"b\"\nkind = \"kappa_map\"\nmatrix = \"K\"\nmode = 2\n",
        rpr(&good)
    ));
    assert!(e.contains("study[1].mode") && e.contains("working mode 2"), "{e}");
    let e = check(&format!(
        "{}\n[[study]]\nname = \"b\"\nkind = \"workspace\"\n",
        rpr(&good)
    ));
    assert!(e.contains("study[1].design") && e.contains("3-PRR"), "{e}");
    // Named designs: a study must say which.
    let e = check("[designs.a]\nr = 1.0\nl = 2.0\nR = 2.0\n");
    assert!(e.contains("study[1].design") && e.contains("\"a\""), "{e}");
}

/// A symmetric 3-RPR turned by 20°: at theta = -20° its base and platform
/// are homothetic and every pose of the slice is singular. The loci and the
/// fixed-orientation map say so; one degree away neither warns.
#[test]
fn a_slice_singular_everywhere_is_said() {
    let design = "[design]\nfamily = \"RPR\"\nr = 1.0\nR = 3.0\nstroke = [1.0, 4.0]\noffset_deg = 20.0\n";
    let mut text = design.to_string();
    for (name, deg) in [("at", -20.0), ("off", -21.0)] {
        text += &format!(
            "[[study]]\nname = \"loci_{name}\"\nkind = \"singularity_loci\"\ntheta_deg = {deg:?}\nresolution = 41\n\
             [[study]]\nname = \"map_{name}\"\nkind = \"fixed_orientation_map\"\nmatrix = \"K\"\ntheta_deg = {deg:?}\nresolution = 41\nmode = 1\n"
        );
    }
    let (_dir, out) = run_scenario(&text, 2);
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    for s in summary["studies"].as_array().unwrap() {
        let name = s["name"].as_str().unwrap();
        let warned = s["warnings"]
            .as_array()
            .unwrap()
            .iter()
            .any(|w| w.as_str().unwrap().contains("singular everywhere"));
        assert_eq!(warned, name.ends_with("_at"), "{name}: {}", s["warnings"]);
    }
}
