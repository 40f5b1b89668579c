//! Bad and extreme input, as a user meets it: every case below runs the
//! binary and asserts its exit status, that it did not panic, that the
//! message names the culprit (the key as written, or the argument), that a
//! refused run leaves no file behind (no results, no staging folder) and
//! that files that were there before are untouched.
//!
//! Each `check` case is also run with `run`: `check` and `run` refuse the
//! same inputs, with the same message, before any work.

use assert_cmd::Command;
use std::path::{Path, PathBuf};

const DESIGN: &str = "[design]\nr = 1.0\nl = 2.0\nR = 2.0\n";

fn isoloci() -> Command {
    Command::cargo_bin("isoloci").unwrap()
}

/// Every entry below `dir` (relative paths, sorted), with file contents.
fn snapshot(dir: &Path) -> Vec<(PathBuf, Vec<u8>)> {
    let mut out = Vec::new();
    fn walk(base: &Path, dir: &Path, out: &mut Vec<(PathBuf, Vec<u8>)>) {
        let mut entries: Vec<_> = std::fs::read_dir(dir).unwrap().map(|e| e.unwrap().path()).collect();
        entries.sort();
        for p in entries {
            let rel = p.strip_prefix(base).unwrap().to_path_buf();
            if p.is_dir() {
                out.push((rel, Vec::new()));
                walk(base, &p, out);
            } else {
                out.push((rel, std::fs::read(&p).unwrap()));
            }
        }
    }
    walk(dir, dir, &mut out);
    out
}

/// Runs `args` in `dir`, expects exit `code` and every fragment in stderr;
/// a refusal (exit 2) must leave `dir` exactly as it was.
fn expect(dir: &Path, args: &[&str], code: i32, fragments: &[&str]) -> String {
    let before = snapshot(dir);
    let out = isoloci().current_dir(dir).args(args).output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr).into_owned();
    assert_eq!(out.status.code(), Some(code), "args {args:?}: stderr {err}");
    assert!(
        !err.contains("panicked") && !err.contains("RUST_BACKTRACE"),
        "args {args:?} panicked: {err}"
    );
    for f in fragments {
        assert!(err.contains(f), "args {args:?}: stderr lacks {f:?}: {err}");
    }
    if code == 2 {
        assert_eq!(snapshot(dir), before, "args {args:?} changed the folder");
    }
    err
}

/// The cases: a scenario body (after a `[design]`, unless it has its own)
/// and the fragments its refusal must name.
fn scenario_cases() -> Vec<(&'static str, String, Vec<&'static str>)> {
    let poses =
        |extra: &str| format!("{DESIGN}[[study]]\nname = \"p\"\nkind = \"poses\"\nposes = [[0.1, 0.0, 0.0]]\n{extra}");
    let map = |extra: &str| {
        format!("{DESIGN}[[study]]\nname = \"m\"\nkind = \"kappa_map\"\nmatrix = \"K\"\nmode = 1\n{extra}")
    };
    let probe = |extra: &str| {
        format!("{DESIGN}[[study]]\nname = \"s\"\nkind = \"sim_probe\"\nposes = [[0.2, 0.1, 0.3]]\nmode = 1\n{extra}")
    };
    let traj = |extra: &str| {
        format!(
            "{DESIGN}[[study]]\nname = \"t\"\nkind = \"sim_trajectory\"\nmode = 1\nsegment = {{ from = [0.0, 0.0, 0.0], to = [0.1, 0.0, 0.0] }}\n{extra}"
        )
    };
    let approach = |extra: &str| {
        format!("{DESIGN}[[study]]\nname = \"a\"\nkind = \"singularity_approach\"\nmode = 1\nk = 1.0e4\n{extra}")
    };
    let design = |body: &str| format!("[design]\n{body}\n[[study]]\nname = \"i\"\nkind = \"isotropy\"\n");
    vec![
        // TOML and structure
        ("syntax", "[design\nr = 1.0\n".into(), vec!["s.toml:1:"]),
        (
            "no design",
            "[[study]]\nname = \"a\"\nkind = \"isotropy\"\n".into(),
            vec!["[design]"],
        ),
        ("top-level key", format!("{DESIGN}colour = 3\n"), vec!["colour"]),
        ("study not a table", format!("{DESIGN}study = 3\n"), vec!["study"]),
        (
            "no kind",
            format!("{DESIGN}[[study]]\nname = \"a\"\n"),
            vec!["study[1].kind", "missing"],
        ),
        (
            "kind not a string",
            format!("{DESIGN}[[study]]\nname = \"a\"\nkind = 3\n"),
            vec!["study[1].kind"],
        ),
        (
            "unknown kind",
            format!("{DESIGN}[[study]]\nname = \"a\"\nkind = \"mapp\"\n"),
            vec!["\"mapp\"", "poses"],
        ),
        (
            "no name",
            format!("{DESIGN}[[study]]\nkind = \"isotropy\"\n"),
            vec!["name"],
        ),
        ("unknown study key", poses("resolutoin = 3\n"), vec!["resolutoin"]),
        (
            "shared key not taken",
            poses("resolution = 3\n"),
            vec!["unknown field `resolution`"],
        ),
        // The design
        (
            "negative r",
            design("r = -1.0\nl = 2.0\nR = 2.0"),
            vec!["design.r", "-1"],
        ),
        (
            "huge l",
            design("r = 1.0\nl = 1e308\nR = 2.0"),
            vec!["design.l", "1e308"],
        ),
        (
            "tiny l",
            design("r = 1.0\nl = 1e-300\nR = 2.0"),
            vec!["design.l", "1e-300"],
        ),
        ("NaN R", design("r = 1.0\nl = 2.0\nR = nan"), vec!["design.R"]),
        ("inf L", design("r = 1.0\nl = 2.0\nR = 2.0\nL = inf"), vec!["design.L"]),
        (
            "R and rail_offset",
            design("r = 1.0\nl = 2.0\nR = 2.0\nrail_offset = 1.0"),
            vec!["design.rail_offset"],
        ),
        ("no R", design("r = 1.0\nl = 2.0"), vec!["design.R", "missing"]),
        (
            "R_is without R",
            design("r = 1.0\nl = 2.0\nrail_offset = 1.0\nR_is = \"inradius\""),
            vec!["design.R_is"],
        ),
        (
            "bad R_is",
            design("r = 1.0\nl = 2.0\nR = 2.0\nR_is = \"diameter\""),
            vec!["diameter", "circumradius"],
        ),
        (
            "stroke reversed",
            design("r = 1.0\nl = 2.0\nR = 2.0\nstroke = [1.0, -1.0]"),
            vec!["design.stroke"],
        ),
        (
            "stroke of 3",
            design("r = 1.0\nl = 2.0\nR = 2.0\nstroke = [-1.0, 0.0, 1.0]"),
            vec!["exactly 2 numbers"],
        ),
        (
            "stroke huge",
            design("r = 1.0\nl = 2.0\nR = 2.0\nstroke = [-1e300, 1e300]"),
            vec!["design.stroke"],
        ),
        (
            "r a string",
            design("r = \"one\"\nl = 2.0\nR = 2.0"),
            vec!["r = \"one\""],
        ),
        // Names and collisions
        (
            "bad name",
            format!("{DESIGN}[[study]]\nname = \"a b\"\nkind = \"isotropy\"\n"),
            vec!["study[1].name", "100"],
        ),
        (
            "long name",
            format!(
                "{DESIGN}[[study]]\nname = \"{}\"\nkind = \"isotropy\"\n",
                "a".repeat(101)
            ),
            vec!["study[1].name"],
        ),
        (
            "name with a dot",
            format!("{DESIGN}[[study]]\nname = \"../x\"\nkind = \"isotropy\"\n"),
            vec!["study[1].name"],
        ),
        (
            "duplicate names",
            format!(
                "{DESIGN}[[study]]\nname = \"a\"\nkind = \"isotropy\"\n[[study]]\nname = \"a\"\nkind = \"isotropy\"\n"
            ),
            vec!["study[2].name", "unique"],
        ),
        (
            "study named summary",
            format!("{DESIGN}[[study]]\nname = \"summary\"\nkind = \"isotropy\"\n"),
            vec!["summary.json"],
        ),
        (
            "study named report",
            format!("{DESIGN}[[study]]\nname = \"report\"\nkind = \"paper_claims\"\n"),
            vec!["report.md"],
        ),
        (
            "panel file collision",
            format!(
                "{DESIGN}[[study]]\nname = \"a\"\nkind = \"kappa_map_panels\"\nmatrix = \"K\"\nresolution = 5\n[[study]]\nname = \"a_wm1\"\nkind = \"kappa_map\"\nmatrix = \"K\"\nmode = 1\nresolution = 5\n"
            ),
            vec!["study[2].name", "a_wm1.csv"],
        ),
        // Array lengths
        (
            "pose of 5",
            format!("{DESIGN}[[study]]\nname = \"p\"\nkind = \"poses\"\nposes = [[0.1, 0, 0, 7, 8]]\n"),
            vec!["exactly 3 numbers"],
        ),
        (
            "pose of 2",
            format!("{DESIGN}[[study]]\nname = \"p\"\nkind = \"poses\"\nposes = [[0.1, 0]]\n"),
            vec!["exactly 3 numbers"],
        ),
        (
            "wrench of 4",
            poses("wrench = [1, 2, 3, 4]\n"),
            vec!["exactly 3 numbers"],
        ),
        ("box of 5", map("box = [-1, 1, -1, 1, 0]\n"), vec!["exactly 4 numbers"]),
        ("k of 4", probe("k = [1e4, 1e4, 1e4, 1e4]\n"), vec!["stiffness"]),
        (
            "rho of 4",
            format!("{DESIGN}[[study]]\nname = \"d\"\nkind = \"direct_kinematics\"\nrho = [[1, 2, 3, 4]]\n"),
            vec!["exactly 3 numbers"],
        ),
        (
            "range of 4",
            format!("{DESIGN}[[study]]\nname = \"w\"\nkind = \"sweep\"\nR_over_r = [1, 2, 0.5, 7]\n"),
            vec!["[start, stop, step]"],
        ),
        // Values and ranges
        (
            "empty poses",
            format!("{DESIGN}[[study]]\nname = \"p\"\nkind = \"poses\"\nposes = []\n"),
            vec!["study[1].poses", "empty"],
        ),
        (
            "pose out of range",
            format!("{DESIGN}[[study]]\nname = \"p\"\nkind = \"poses\"\nposes = [[1e300, 0, 0]]\n"),
            vec!["study[1].poses", "1e7"],
        ),
        ("mode 9", poses("modes = [9]\n"), vec!["working mode 9"]),
        ("mode twice", poses("modes = [1, 1]\n"), vec!["study[1].modes", "twice"]),
        (
            "wrench huge",
            poses("wrench = [1e300, 0, 0]\n"),
            vec!["study[1].wrench"],
        ),
        ("k as a string", probe("k = \"1e4\"\n"), vec!["stiffness in N/m"]),
        ("k tiny", probe("k = 1e-300\n"), vec!["study[1].k", "N/m"]),
        ("k negative", poses("k = -5.0\n"), vec!["study[1].k"]),
        (
            "resolution 1",
            map("resolution = 1\n"),
            vec!["study[1].resolution", "2..4001"],
        ),
        (
            "resolution huge",
            map("resolution = 100000\n"),
            vec!["study[1].resolution"],
        ),
        ("samples 2", map("samples = 2\n"), vec!["study[1].samples"]),
        (
            "map too costly",
            map("resolution = 4001\nsamples = 100000\n"),
            vec!["study[1].samples", "orientations"],
        ),
        (
            "box huge",
            map("box = [-1e308, 1e308, -1e308, 1e308]\n"),
            vec!["study[1].box"],
        ),
        ("box reversed", map("box = [1, -1, -1, 1]\n"), vec!["study[1].box"]),
        (
            "box degenerate",
            map("box = [0, 1e-300, 0, 1e-300]\n"),
            vec!["study[1].box"],
        ),
        (
            "theta and theta_deg",
            format!(
                "{DESIGN}[[study]]\nname = \"f\"\nkind = \"fixed_orientation_map\"\nmatrix = \"A\"\nmode = 1\ntheta = 0.1\ntheta_deg = 5.0\n"
            ),
            vec!["study[1].theta_deg"],
        ),
        (
            "theta missing",
            format!("{DESIGN}[[study]]\nname = \"f\"\nkind = \"singularity_loci\"\n"),
            vec!["study[1].theta", "missing"],
        ),
        (
            "theta huge",
            format!("{DESIGN}[[study]]\nname = \"f\"\nkind = \"singularity_loci\"\ntheta = 1e300\n"),
            vec!["study[1].theta"],
        ),
        (
            "matrix Q",
            map("").replace("\"K\"", "\"Q\""),
            vec!["unknown variant `Q`"],
        ),
        (
            "sweep range 0",
            format!("{DESIGN}[[study]]\nname = \"w\"\nkind = \"sweep\"\nR_over_r = 0.0\n"),
            vec!["study[1].R_over_r"],
        ),
        (
            // 3751 × 3001 designs: refused from the count alone, before
            // any design is built (building them took 11 s and 1.6 GB).
            "sweep too costly",
            format!(
                "{DESIGN}[[study]]\nname = \"w\"\nkind = \"sweep\"\nR_over_r = [0.25, 4.0, 0.001]\nl_over_r = [1.0, 4.0, 0.001]\n"
            ),
            vec!["study[1]", "orientations"],
        ),
        (
            // Within the limit alone, beyond it with its error estimates'
            // coarser maps: the key to turn off is named.
            "sweep too costly with its error estimates",
            format!(
                "{DESIGN}[[study]]\nname = \"w\"\nkind = \"sweep\"\nR_over_r = [0.25, 4.0, 0.05]\nresolution = 401\n"
            ),
            vec!["study[1].error_estimate", "orientations", "error_estimate = false"],
        ),
        (
            "sweep too long",
            format!("{DESIGN}[[study]]\nname = \"w\"\nkind = \"sweep\"\nR_over_r = [0.1, 1000.0, 0.001]\n"),
            vec!["study[1].R_over_r", "10 000"],
        ),
        (
            "matrix twice",
            format!("{DESIGN}[[study]]\nname = \"w\"\nkind = \"sweep\"\nR_over_r = 2.0\nmatrices = [\"A\", \"A\"]\n"),
            vec!["study[1].matrices", "twice"],
        ),
        // The simulator
        (
            "omega 0",
            probe("k = 1e4\nsim = { omega = 0.0 }\n"),
            vec!["study[1].sim.omega: 0 (expected"],
        ),
        (
            "max_steps huge",
            probe("k = 1e4\nsim = { max_steps = 100000000000, tolerance = 1e-300 }\n"),
            vec!["study[1].sim"],
        ),
        (
            "tolerance tiny",
            probe("k = 1e4\nsim = { tolerance = 1e-300 }\n"),
            vec!["study[1].sim.tolerance: 1e-300 (expected"],
        ),
        (
            "dt 0",
            probe("k = 1e4\nsim = { dt = 0.0 }\n"),
            vec!["study[1].sim.dt: 0 (expected"],
        ),
        (
            "unknown sim key",
            probe("k = 1e4\nsim = { omgea = 3.0 }\n"),
            vec!["omgea"],
        ),
        (
            "topology",
            probe("k = 1e4\nsim = { topology = \"tree\" }\n"),
            vec!["tree", "platform_rooted"],
        ),
        (
            "ramp_time 0",
            traj("sim = { ramp_time = 0.0 }\n"),
            vec!["study[1].sim.ramp_time: 0 (expected"],
        ),
        ("speed tiny", traj("speed = 1e-12\n"), vec!["study[1].speed"]),
        (
            "too many steps",
            traj("speed = 1e-8\n"),
            vec!["study[1].speed", "steps", "solver units"],
        ),
        (
            "record_every 0",
            traj("sim = { record_every = 0 }\n"),
            vec!["study[1].sim.record_every: 0 (expected"],
        ),
        (
            "two paths",
            traj("waypoints = [[0.0, 0.0, 0.0], [0.1, 0.0, 0.0]]\n"),
            vec!["study[1].segment", "exactly one"],
        ),
        (
            "path out of reach",
            format!(
                "{DESIGN}[[study]]\nname = \"t\"\nkind = \"sim_trajectory\"\nmode = 1\nsegment = {{ from = [0.0, 0.0, 0.0], to = [0.0, 3.0, 0.0] }}\n"
            ),
            vec!["study[1].segment", "t ="],
        ),
        (
            "kappa_min tiny",
            approach("kappa_min = 1e-300\n"),
            vec!["study[1].kappa_min", "1e-300"],
        ),
        (
            "per_decade 50",
            approach("per_decade = 50\n"),
            vec!["study[1].per_decade", "1..20"],
        ),
        ("leg 4", approach("leg = 4\n"), vec!["study[1].leg"]),
        (
            "direction 0",
            approach("direction = [0.0, 0.0]\n"),
            vec!["study[1].direction"],
        ),
        (
            "sim_map resolution",
            format!("{DESIGN}[[study]]\nname = \"s\"\nkind = \"sim_map\"\nmode = 1\nk = 1e4\nresolution = 500\n"),
            vec!["study[1].resolution", "one probe per cell"],
        ),
        // The simulation work counts the solver's work per step, for probes
        // and trajectories alike, and names the key that made it large.
        (
            "sim_map solver too costly",
            format!(
                "{DESIGN}[[study]]\nname = \"s\"\nkind = \"sim_map\"\nmode = 1\nk = 1e4\nresolution = 25\nsim = {{ pgs_iterations = 1024 }}\n"
            ),
            vec!["study[1].sim.pgs_iterations", "solver units", "4e9"],
        ),
        (
            "sim_map too many probes",
            format!("{DESIGN}[[study]]\nname = \"s\"\nkind = \"sim_map\"\nmode = 1\nk = 1e4\nresolution = 60\n"),
            vec!["study[1].resolution", "3600 probes", "solver units"],
        ),
        (
            "trajectory solver too costly",
            traj("sim = { substeps = 64, pgs_iterations = 1024, hold = 1000.0 }\n"),
            vec!["study[1].sim.hold", "solver units", "4e9"],
        ),
        (
            "trajectory rows",
            traj("sim = { hold = 2000.0 }\n"),
            vec!["study[1].sim.record_every", "1000000 recorded rows"],
        ),
        // check refuses what run would fail on.
        (
            "calm_steps above max_steps",
            probe("k = 1e4\nsim = { calm_steps = 1000, max_steps = 10 }\n"),
            vec!["study[1].sim.calm_steps", "at most max_steps = 10"],
        ),
        (
            "tolerance below the rounding floor",
            probe("k = 1e4\nsim = { tolerance = 1e-12 }\n"),
            vec!["study[1].sim.tolerance", "eps/amplitude = 2.2e-10"],
        ),
        (
            "slider mass",
            traj("sim = { slider_mass = 0.0 }\n"),
            vec!["study[1].sim.slider_mass: 0 (expected a value in [1e-12, 1e6] kg)"],
        ),
        (
            "start unreachable",
            approach("start = [5.0, 5.0, 0.0]\n"),
            vec!["study[1].start", "[5, 5, 0] is not reachable in WM1"],
        ),
        (
            "start singular",
            approach("start = [0.0, 2.0, 0.0]\n"),
            vec!["study[1].start", "not above kappa_min"],
        ),
        (
            "direction huge",
            approach("direction = [1e300, 1e300]\n"),
            vec!["study[1].direction", "[1e300, 1e300]", "<= 1e6"],
        ),
        (
            "direction tiny",
            approach("direction = [1e-200, 0.0]\n"),
            vec!["study[1].direction", "[1e-200, 0]", ">= 1e-6"],
        ),
        (
            "one waypoint",
            format!(
                "{DESIGN}[[study]]\nname = \"t\"\nkind = \"sim_trajectory\"\nmode = 1\nwaypoints = [[0.0, 0.0, 0.0]]\n"
            ),
            vec!["study[1].waypoints", "1 entry", "at least 2 poses"],
        ),
        (
            "theta_deg huge",
            format!(
                "{DESIGN}[[study]]\nname = \"f\"\nkind = \"fixed_orientation_map\"\nmatrix = \"A\"\nmode = 1\ntheta_deg = 6e7\n"
            ),
            vec!["s.toml:10:", "study[1].theta_deg: 60000000", "5.7e7"],
        ),
        // Names: `report` for any kind, case, and names checked first.
        (
            "study named report without a report file",
            format!("{DESIGN}[[study]]\nname = \"report\"\nkind = \"workspace\"\n"),
            vec!["s.toml:6:", "study[1].name", "report.md"],
        ),
        (
            "study named Summary",
            format!("{DESIGN}[[study]]\nname = \"Summary\"\nkind = \"isotropy\"\n"),
            vec!["study[1].name", "summary.json"],
        ),
        (
            "names differing in case",
            format!(
                "{DESIGN}[[study]]\nname = \"A\"\nkind = \"isotropy\"\n[[study]]\nname = \"a\"\nkind = \"isotropy\"\n"
            ),
            vec!["s.toml:9:", "study[2].name", "whatever their case"],
        ),
        (
            "files differing in case",
            format!(
                "{DESIGN}[[study]]\nname = \"a\"\nkind = \"kappa_map_panels\"\nmatrix = \"K\"\nresolution = 5\n[[study]]\nname = \"A_WM1\"\nkind = \"kappa_map\"\nmatrix = \"K\"\nmode = 1\nresolution = 5\n"
            ),
            vec!["study[2].name", "A_WM1.csv", "whatever the case"],
        ),
        (
            "a bad name before a later bad key",
            format!(
                "{DESIGN}[[study]]\nname = \"a b\"\nkind = \"isotropy\"\n[[study]]\nname = \"m\"\nkind = \"kappa_map\"\nmatrix = \"K\"\nmode = 1\nresolution = 1\n"
            ),
            vec!["s.toml:6:", "study[1].name"],
        ),
        (
            "convergence grid",
            format!(
                "{DESIGN}[[study]]\nname = \"g\"\nkind = \"global_indices\"\nmatrix = \"K\"\nmode = 1\nresolution = 2001\nconvergence = true\n"
            ),
            vec!["study[1].resolution", "4002 × 4002"],
        ),
        (
            "claims grid",
            format!("{DESIGN}[[study]]\nname = \"c\"\nkind = \"paper_claims\"\nresolution = 2001\n"),
            vec!["study[1].resolution", "4002 × 4002"],
        ),
        (
            "map samples too costly",
            map("resolution = 1001\nsamples = 2000\n"),
            vec!["study[1].samples", "orientations", "1.5e9"],
        ),
    ]
}

#[test]
fn malformed_and_extreme_scenarios_are_refused_by_check_and_run_alike() {
    let cases = scenario_cases();
    assert!(cases.len() >= 60, "{} cases", cases.len());
    for (label, text, fragments) in &cases {
        let dir = tempfile::tempdir().unwrap();
        std::fs::write(dir.path().join("s.toml"), text).unwrap();
        let mut with_file = fragments.clone();
        with_file.push("s.toml");
        let from_check = expect(dir.path(), &["check", "s.toml"], 2, &with_file);
        let from_run = expect(dir.path(), &["run", "s.toml", "--out", "out", "-q"], 2, &with_file);
        assert_eq!(from_check, from_run, "{label}: check and run differ");
        assert!(from_check.starts_with("error:"), "{label}: {from_check}");
        assert_eq!(
            from_check.trim_end().lines().count(),
            1,
            "{label}: not one line: {from_check}"
        );
    }
}

#[test]
fn malformed_command_lines_are_refused_naming_the_argument() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    std::fs::write(d.join("d.toml"), DESIGN).unwrap();
    let eval = |extra: &[&'static str]| -> Vec<&'static str> {
        let mut v = vec!["eval", "--design", "d.toml"];
        v.extend_from_slice(extra);
        v
    };
    let cases: Vec<(Vec<&str>, &[&str])> = vec![
        (eval(&["--pose", "0,0", "--mode", "1"]), &["--pose"]),
        (eval(&["--pose", "1e300,0,0", "--mode", "1"]), &["--pose", "1e7"]),
        (eval(&["--pose", "nan,0,0", "--mode", "1"]), &["--pose"]),
        (eval(&["--pose", "0,0,0", "--mode", "9"]), &["--mode"]),
        (eval(&["--pose", "0,0,0", "--mode", "1", "--k", "1e-300"]), &["--k"]),
        (
            eval(&["--pose", "0,0,0", "--mode", "1", "--wrench", "1e300,0,0"]),
            &["--wrench"],
        ),
        (
            vec!["dk", "--design", "d.toml", "--rho", "1e300,1e300,1e300"],
            &["--q", "1e7"],
        ),
        (
            vec!["dk", "--design", "missing.toml", "--rho", "1,1,1"],
            &["missing.toml"],
        ),
        (
            vec![
                "indices",
                "--design",
                "d.toml",
                "--matrix",
                "K",
                "--mode",
                "1",
                "--resolution",
                "4002",
            ],
            &["--resolution"],
        ),
        (
            vec![
                "indices",
                "--design",
                "d.toml",
                "--matrix",
                "K",
                "--mode",
                "1",
                "--threads",
                "0",
            ],
            &["--threads"],
        ),
        (vec!["run", "d.toml", "--threads", "65535"], &["--threads", "256"]),
        (vec!["check", "missing.toml"], &["missing.toml", "cannot read"]),
    ];
    for (args, fragments) in &cases {
        expect(d, args, 2, fragments);
    }
}

#[test]
fn out_is_written_only_where_nothing_would_be_lost() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let scenario =
        format!("{DESIGN}[[study]]\nname = \"p\"\nkind = \"poses\"\nposes = [[0.0, 0.0, 0.0]]\nmodes = [1]\n");
    std::fs::write(d.join("s.toml"), &scenario).unwrap();
    // A folder holding a user's file.
    std::fs::create_dir(d.join("notes")).unwrap();
    std::fs::write(d.join("notes/NOTES"), "mine").unwrap();
    expect(
        d,
        &["run", "s.toml", "--out", "notes"],
        2,
        &["notes", "did not write", "NOTES"],
    );
    // The folder holding the scenario itself.
    std::fs::create_dir(d.join("here")).unwrap();
    std::fs::write(d.join("here/s.toml"), &scenario).unwrap();
    expect(d, &["run", "here/s.toml", "--out", "here"], 2, &["here", "s.toml"]);
    // A file, an empty folder, a device, a link, a path through a file.
    std::fs::write(d.join("file.txt"), "x").unwrap();
    expect(
        d,
        &["run", "s.toml", "--out", "file.txt"],
        2,
        &["file.txt", "is a file"],
    );
    std::fs::create_dir(d.join("empty")).unwrap();
    expect(d, &["run", "s.toml", "--out", "empty"], 2, &["empty", "did not make"]);
    expect(d, &["run", "s.toml", "--out", "/dev/null"], 2, &["/dev/null", "device"]);
    #[cfg(unix)]
    {
        std::os::unix::fs::symlink(d.join("notes"), d.join("link")).unwrap();
        expect(d, &["run", "s.toml", "--out", "link"], 2, &["link", "symbolic link"]);
    }
    expect(
        d,
        &["run", "s.toml", "--out", "file.txt/sub"],
        2,
        &["file.txt is not a folder"],
    );
    // A folder an earlier run made is replaced, whole and only it.
    expect(d, &["run", "s.toml", "--out", "new/out", "-q"], 0, &[]);
    let marker = std::fs::read_to_string(d.join("new/out/.isoloci-results")).unwrap();
    assert!(marker.contains("p.csv") && marker.contains("summary.json"), "{marker}");
    expect(d, &["run", "s.toml", "--out", "new/out", "-q"], 0, &[]);
    // ... unless a file of someone else's appeared in it.
    std::fs::write(d.join("new/out/mine.txt"), "mine").unwrap();
    expect(d, &["run", "s.toml", "--out", "new/out"], 2, &["mine.txt"]);
    assert_eq!(std::fs::read_to_string(d.join("new/out/mine.txt")).unwrap(), "mine");
    assert_eq!(std::fs::read_to_string(d.join("notes/NOTES")).unwrap(), "mine");
}

#[test]
fn degenerate_results_are_warnings_not_successes() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    // l = 0.01 with R = 20: no point is reachable.
    std::fs::write(
        d.join("e.toml"),
        "[design]\nr = 1.0\nl = 0.01\nR = 20.0\n[[study]]\nname = \"m\"\nkind = \"kappa_map\"\nmatrix = \"K\"\nmode = 1\nresolution = 5\n[[study]]\nname = \"g\"\nkind = \"global_indices\"\nmatrix = \"K\"\nmode = 1\nresolution = 5\n[[study]]\nname = \"s\"\nkind = \"sim_map\"\nmode = 1\nk = 1e4\nresolution = 3\n",
    )
    .unwrap();
    let err = expect(d, &["run", "e.toml", "--out", "out", "-q"], 0, &["warning:", "empty"]);
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(d.join("out/summary.json")).unwrap()).unwrap();
    assert!(
        summary["warnings"][0].as_str().unwrap().contains("workspace is empty"),
        "{err}"
    );
    for st in summary["studies"].as_array().unwrap() {
        assert!(!st["warnings"].as_array().unwrap().is_empty(), "{st}");
    }
    let report = std::fs::read_to_string(d.join("out/report.md")).unwrap();
    assert!(report.contains("**Warning:**"), "{report}");
    // A sim_map whose box misses the workspace: nothing probed, and said.
    std::fs::write(
        d.join("b.toml"),
        format!("{DESIGN}[[study]]\nname = \"s\"\nkind = \"sim_map\"\nmode = 1\nk = 1e4\nresolution = 3\nbox = [30.0, 31.0, 30.0, 31.0]\n"),
    )
    .unwrap();
    expect(d, &["run", "b.toml", "--out", "out2", "-q"], 0, &["nothing was probed"]);
    let report = std::fs::read_to_string(d.join("out2/report.md")).unwrap();
    assert!(report.contains("no cell probed"), "{report}");
}

/// Entries of `dir` whose names contain `part`.
#[cfg(unix)]
fn leftovers(dir: &Path, part: &str) -> Vec<String> {
    std::fs::read_dir(dir)
        .unwrap()
        .filter_map(|e| e.ok())
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| n.contains(part))
        .collect()
}

#[cfg(unix)]
#[test]
fn interrupted_runs_leave_no_staging_folder_and_killed_ones_are_cleaned_up() {
    use std::time::{Duration, Instant};
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    // A sweep of a few seconds: long enough to be interrupted while it works.
    std::fs::write(
        d.join("long.toml"),
        format!("{DESIGN}[[study]]\nname = \"w\"\nkind = \"sweep\"\nR_over_r = [0.5, 4.0, 0.01]\nmodes = [1, 2]\nresolution = 81\n"),
    )
    .unwrap();
    let bin = assert_cmd::cargo::cargo_bin("isoloci");
    let start = |out: &str| {
        std::process::Command::new(&bin)
            .current_dir(d)
            .args(["run", "long.toml", "--out", out, "-q", "--threads", "1"])
            .stderr(std::process::Stdio::piped())
            .spawn()
            .unwrap()
    };
    // Wait until the staging folder exists (the run is under way).
    let wait_for_staging = || {
        let t0 = Instant::now();
        while leftovers(d, ".partial-").is_empty() {
            assert!(t0.elapsed() < Duration::from_secs(20), "no staging folder appeared");
            std::thread::sleep(Duration::from_millis(20));
        }
    };
    for (signal, code) in [("-INT", 130), ("-TERM", 143)] {
        let child = start("out");
        wait_for_staging();
        std::process::Command::new("kill")
            .args([signal, &child.id().to_string()])
            .status()
            .unwrap();
        let out = child.wait_with_output().unwrap();
        assert_eq!(
            out.status.code(),
            Some(code),
            "{signal}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        assert!(
            leftovers(d, ".partial-").is_empty(),
            "{signal} left {:?}",
            leftovers(d, ".partial-")
        );
        assert!(!d.join("out").exists());
    }
    // SIGKILL cannot be caught: the next run into the same folder cleans up.
    let mut child = start("out");
    wait_for_staging();
    child.kill().unwrap();
    child.wait().unwrap();
    assert_eq!(leftovers(d, ".partial-").len(), 1);
    std::fs::write(
        d.join("quick.toml"),
        format!("{DESIGN}[[study]]\nname = \"p\"\nkind = \"poses\"\nposes = [[0.0, 0.0, 0.0]]\nmodes = [1]\n"),
    )
    .unwrap();
    let out = isoloci()
        .current_dir(d)
        .args(["run", "quick.toml", "--out", "out", "-q"])
        .output()
        .unwrap();
    assert!(out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("note: removed") && err.contains("killed"), "{err}");
    assert!(leftovers(d, ".partial-").is_empty());
    // A folder of the same pattern that isoloci did not make is left alone.
    std::fs::create_dir(d.join(".out.partial-999999")).unwrap();
    std::fs::write(d.join(".out.partial-999999/mine"), "mine").unwrap();
    let out = isoloci()
        .current_dir(d)
        .args(["run", "quick.toml", "--out", "out", "-q"])
        .output()
        .unwrap();
    assert!(out.status.success());
    assert_eq!(
        std::fs::read_to_string(d.join(".out.partial-999999/mine")).unwrap(),
        "mine"
    );
}

/// A scenario that runs in well under a second.
#[cfg(unix)]
const QUICK: &str = "[design]\nr = 1.0\nl = 2.0\nR = 2.0\n[[study]]\nname = \"p\"\nkind = \"poses\"\nposes = [[0.0, 0.0, 0.0]]\nmodes = [1]\n";

#[cfg(unix)]
#[test]
fn marked_folders_holding_links_or_read_only_are_refused_before_any_work() {
    use std::os::unix::fs::PermissionsExt;
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    std::fs::write(d.join("s.toml"), QUICK).unwrap();
    std::fs::write(d.join("victim.txt"), "mine").unwrap();
    expect(d, &["run", "s.toml", "--out", "md", "-q"], 0, &[]);
    // A symbolic link put in place of a listed file is the user's: refused,
    // like a folder in its place, and left as it is.
    std::fs::remove_file(d.join("md/p.csv")).unwrap();
    std::os::unix::fs::symlink("../victim.txt", d.join("md/p.csv")).unwrap();
    expect(
        d,
        &["run", "s.toml", "--out", "md"],
        2,
        &["--out", "md", "p.csv, a symbolic link"],
    );
    assert!(
        std::fs::symlink_metadata(d.join("md/p.csv"))
            .unwrap()
            .file_type()
            .is_symlink()
    );
    assert_eq!(std::fs::read_to_string(d.join("victim.txt")).unwrap(), "mine");
    // A read-only results folder cannot be replaced: refused up front, not
    // replaced with a leftover that blocks every later run.
    expect(d, &["run", "s.toml", "--out", "ro", "-q"], 0, &[]);
    std::fs::set_permissions(d.join("ro"), std::fs::Permissions::from_mode(0o555)).unwrap();
    expect(d, &["run", "s.toml", "--out", "ro"], 2, &["--out", "ro", "read-only"]);
    std::fs::set_permissions(d.join("ro"), std::fs::Permissions::from_mode(0o755)).unwrap();
    expect(d, &["run", "s.toml", "--out", "ro", "-q"], 0, &[]);
    assert!(leftovers(d, ".ro.").is_empty(), "{:?}", leftovers(d, ".ro."));
    // A marker isoloci did not write is said as such.
    std::fs::write(d.join("ro/.isoloci-results"), "hello\n").unwrap();
    expect(
        d,
        &["run", "s.toml", "--out", "ro"],
        2,
        &["not a marker isoloci wrote (bad header)"],
    );
}

/// `args` run as the unprivileged user `nobody` (root may write anywhere),
/// or None when that cannot be arranged.
#[cfg(unix)]
fn as_nobody(dir: &Path, args: &[&str]) -> Option<std::process::Output> {
    let bin = assert_cmd::cargo::cargo_bin("isoloci");
    let root = std::process::Command::new("id").arg("-u").output().ok()?;
    let mut cmd = if String::from_utf8_lossy(&root.stdout).trim() == "0" {
        let mut c = std::process::Command::new("setpriv");
        c.args(["--reuid=65534", "--regid=65534", "--clear-groups"]).arg(&bin);
        c
    } else {
        std::process::Command::new(&bin)
    };
    let out = cmd.current_dir(dir).args(args).output().ok()?;
    // setpriv missing or not permitted: nothing was run.
    let err = String::from_utf8_lossy(&out.stderr);
    (!err.contains("setpriv:")).then_some(out)
}

#[cfg(unix)]
#[test]
fn an_out_folder_that_cannot_be_written_is_an_input_error_said_once() {
    use std::os::unix::fs::PermissionsExt;
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    std::fs::set_permissions(d, std::fs::Permissions::from_mode(0o755)).unwrap();
    std::fs::write(d.join("s.toml"), QUICK).unwrap();
    std::fs::create_dir(d.join("ro")).unwrap();
    std::fs::set_permissions(d.join("ro"), std::fs::Permissions::from_mode(0o555)).unwrap();
    for out in ["ro/x", "ro/deep/x"] {
        let Some(o) = as_nobody(d, &["run", "s.toml", "--out", out, "-q"]) else {
            eprintln!("skipped: cannot run as an unprivileged user");
            return;
        };
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{out}: {err}");
        assert!(err.starts_with("error: --out: ") && err.contains(out), "{err}");
        assert_eq!(err.matches("ermission denied").count(), 1, "said twice: {err}");
        assert!(std::fs::read_dir(d.join("ro")).unwrap().next().is_none());
    }
}

#[test]
fn an_io_error_is_said_once() {
    use std::error::Error;
    let e = isoloci::app::output::IoError {
        path: PathBuf::from("out/x.csv"),
        error: std::io::Error::from(std::io::ErrorKind::PermissionDenied),
    };
    let text = e.to_string();
    assert!(text.starts_with("out/x.csv: "), "{text}");
    // The cause is in the message, so it is not also its source: a chain
    // printer (anyhow's `{:#}`) would say it twice.
    assert!(e.source().is_none(), "{text}");
}

/// The child's stderr, once it exited, and its status code.
#[cfg(unix)]
fn finish(child: std::process::Child) -> (Option<i32>, String) {
    let out = child.wait_with_output().unwrap();
    (out.status.code(), String::from_utf8_lossy(&out.stderr).into_owned())
}

#[cfg(unix)]
fn kill(child: &std::process::Child, signal: &str) {
    std::process::Command::new("kill")
        .args([signal, &child.id().to_string()])
        .status()
        .unwrap();
}

/// Waits until a staging folder `.NAME.partial-PID` of `d` holds its final
/// marker (the run is in its final replace), or merely exists.
#[cfg(unix)]
fn wait_for(d: &Path, final_marker: bool) {
    use std::time::{Duration, Instant};
    let t0 = Instant::now();
    loop {
        let ready = leftovers(d, ".partial-").iter().any(|p| {
            !final_marker
                || std::fs::read_to_string(d.join(p).join(".isoloci-results"))
                    .is_ok_and(|m| !m.contains("(being written)"))
        });
        if ready {
            return;
        }
        assert!(t0.elapsed() < Duration::from_secs(30), "the run did not get there");
        std::thread::sleep(Duration::from_millis(10));
    }
}

#[cfg(unix)]
#[test]
fn a_signal_during_the_final_replace_waits_for_it_and_the_run_says_what_happened() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    std::fs::write(d.join("s.toml"), QUICK).unwrap();
    let bin = assert_cmd::cargo::cargo_bin("isoloci");
    let start = || {
        std::process::Command::new(&bin)
            .current_dir(d)
            .args(["run", "s.toml", "--out", "out", "-q"])
            .env("ISOLOCI_TEST_COMMIT_PAUSE_MS", "1500")
            .stderr(std::process::Stdio::piped())
            .spawn()
            .unwrap()
    };
    // First into a new folder, then replacing the results of the first.
    for round in 0..2 {
        let child = start();
        wait_for(d, true);
        kill(&child, "-TERM");
        let (code, err) = finish(child);
        assert_eq!(code, Some(0), "round {round}: {err}");
        assert!(
            err.contains("interrupted (signal 15) after the results were written to out"),
            "round {round}: {err}"
        );
        assert!(
            !err.contains("error") && !err.contains("removed the unfinished"),
            "{err}"
        );
        let marker = std::fs::read_to_string(d.join("out/.isoloci-results")).unwrap();
        for f in ["p.csv", "p.json", "summary.json", "report.md"] {
            assert!(
                marker.contains(f) && d.join("out").join(f).is_file(),
                "round {round}: {f}"
            );
        }
        let hidden = leftovers(d, ".out.");
        assert!(hidden.is_empty(), "round {round} left {hidden:?}");
    }
}

#[cfg(unix)]
#[test]
fn every_terminating_signal_removes_the_staging_folder_and_never_a_folder_of_the_users() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    std::fs::write(
        d.join("long.toml"),
        format!("{DESIGN}[[study]]\nname = \"w\"\nkind = \"sweep\"\nR_over_r = [0.5, 4.0, 0.01]\nmodes = [1, 2]\nresolution = 81\n"),
    )
    .unwrap();
    // Empty folders with the names the old code renamed onto (rename(2)
    // silently replaces an empty folder): the user's, and kept.
    std::fs::create_dir(d.join(".out.discarded")).unwrap();
    std::fs::create_dir(d.join(".out.old")).unwrap();
    let bin = assert_cmd::cargo::cargo_bin("isoloci");
    for (signal, code) in [
        ("-USR1", 138),
        ("-QUIT", 131),
        ("-USR2", 140),
        ("-ALRM", 142),
        ("-INT", 130),
    ] {
        let child = std::process::Command::new(&bin)
            .current_dir(d)
            .args(["run", "long.toml", "--out", "out", "-q", "--threads", "1"])
            .stderr(std::process::Stdio::piped())
            .spawn()
            .unwrap();
        wait_for(d, false);
        std::thread::sleep(std::time::Duration::from_millis(100));
        kill(&child, signal);
        let (got, err) = finish(child);
        assert_eq!(got, Some(code), "{signal}: {err}");
        // The note only: no write error of a worker whose folder vanished.
        assert!(
            err.starts_with("interrupted: removed the unfinished results"),
            "{signal}: {err}"
        );
        assert!(!err.contains("error"), "{signal}: {err}");
        let mut left = leftovers(d, ".out.");
        left.sort();
        assert_eq!(left, [".out.discarded", ".out.old"], "{signal}");
        assert!(!d.join("out").exists());
    }
}

#[cfg(unix)]
#[test]
fn leftovers_of_killed_runs_are_removed_by_the_next_run_whatever_their_stage() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    std::fs::write(d.join("s.toml"), QUICK).unwrap();
    expect(d, &["run", "s.toml", "--out", "out", "-q"], 0, &[]);
    // A killed run's folders: being deleted (marker kept, per the rule that
    // it goes last), and previous results moved aside.
    for tag in ["trash", "old"] {
        let p = d.join(format!(".out.{tag}-999999"));
        std::fs::create_dir(&p).unwrap();
        std::fs::write(p.join(".isoloci-results"), "# isoloci results\n").unwrap();
        std::fs::write(p.join("p.csv"), "x").unwrap();
    }
    let err = expect(d, &["run", "s.toml", "--out", "out", "-q"], 0, &["note: removed"]);
    assert_eq!(err.matches("note: removed").count(), 2, "{err}");
    assert!(leftovers(d, ".out.").is_empty(), "{:?}", leftovers(d, ".out."));
}

#[test]
fn results_drawn_from_nothing_are_warnings_too() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let empty = "[design]\nr = 1.0\nl = 0.01\nR = 20.0\n";
    // An empty workspace: said once, at the top, not again by the workspace
    // study; the claims have nothing to be judged on; no walk has a start.
    std::fs::write(
        d.join("e.toml"),
        format!(
            "{empty}[[study]]\nname = \"w\"\nkind = \"workspace\"\n[[study]]\nname = \"c\"\nkind = \"paper_claims\"\nresolution = 5\nR_over_r = [19.0, 20.0, 1.0]\n[[study]]\nname = \"a\"\nkind = \"singularity_approach\"\nmode = 1\nk = 1e4\n"
        ),
    )
    .unwrap();
    let err = expect(d, &["run", "e.toml", "--out", "out", "-q"], 0, &["warning:"]);
    assert_eq!(err.matches("workspace is empty").count(), 1, "{err}");
    assert!(
        err.contains("warning: study \"c\": R read as the circumradius:") && err.contains("no reachable point"),
        "{err}"
    );
    assert!(err.contains("warning: study \"a\": no reachable pose in WM1"), "{err}");
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(d.join("out/summary.json")).unwrap()).unwrap();
    assert_eq!(summary["warnings"].as_array().unwrap().len(), 1, "{summary}");
    assert!(summary["studies"][0]["warnings"].as_array().unwrap().is_empty());
    let claims: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(d.join("out/c.json")).unwrap()).unwrap();
    let claims = claims.as_array().unwrap();
    assert_eq!(claims.len(), 24);
    for c in claims {
        assert_eq!(c["verdict"], "inconclusive", "{c}");
    }
    // Loci in a box that misses the workspace; trajectories that do not
    // move: a mechanism too soft and heavy to follow, a path of no length,
    // a step longer than the path.
    let traj = |name: &str, extra: &str| {
        format!(
            "[[study]]\nname = \"{name}\"\nkind = \"sim_trajectory\"\nmode = 1\nsegment = {{ from = [0.0, 0.0, 0.0], to = [{}, 0.0, 0.0] }}\n{extra}\n",
            if name == "still" { "0.0" } else { "0.1" }
        )
    };
    std::fs::write(
        d.join("n.toml"),
        format!(
            "{DESIGN}[[study]]\nname = \"l\"\nkind = \"singularity_loci\"\ntheta = 0.0\nresolution = 11\nbox = [30.0, 31.0, 30.0, 31.0]\n{}{}{}{}",
            traj("soft", "k = 1e-3\nsim = { slider_mass = 1e6, link_mass = 1e6, platform_mass = 1e6 }"),
            traj("still", ""),
            traj("coarse", "sim = { dt = 10.0 }"),
            traj("fine", ""),
        ),
    )
    .unwrap();
    let err = expect(d, &["run", "n.toml", "--out", "out2", "-q"], 0, &[]);
    for (study, says) in [
        ("l", "WM1 (-,-,-): no reachable cell in the box [30, 31] × [30, 31] m"),
        ("soft", "the mechanism did not follow the path"),
        ("still", "the path has zero length"),
        ("coarse", "only 1 step(s) of dt = 10 s"),
    ] {
        assert!(
            err.contains(&format!("warning: study \"{study}\": {says}")),
            "{study}: {err}"
        );
    }
    assert!(!err.contains("study \"fine\""), "{err}");
}
