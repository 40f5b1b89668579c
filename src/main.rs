//! The `isoloci` command line: parses arguments, calls the library, prints.
//! Exit status: 0 success, 2 bad input (arguments, files, scenarios),
//! 1 a failure while running (e.g. results could not be written).

use anyhow::anyhow;
use clap::{Parser, Subcommand};
use isoloci::analysis::grid::Matrix;
use isoloci::analysis::maps::{Indices, Search, coarser_resolutions, global_indices, mean_error_estimate};
use isoloci::app::eval::{Load, evaluate};
use isoloci::app::format::{AssemblyOut, IndicesDef, MatrixKey, Mode, ser};
use isoloci::app::keys::{self, ANGLE_LIMIT, MAX_RESOLUTION};
use isoloci::app::progress::Bar;
use isoloci::app::run::{Event, RunError, RunOptions, default_out_dir, design_warnings};
use isoloci::app::scenario::{Scenario, load_design};
use isoloci::app::text;
use isoloci::kinematics::workspace::exact_area;
use isoloci::parallel::{MAX_THREADS, Parallelism};
use isoloci::{Pose, WorkingMode};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

#[derive(Parser)]
#[command(
    name = "isoloci",
    version,
    about = "Kinetostatic analysis of planar three-leg parallel manipulators: 3-PRR, 3-RPR and 3-RRR"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Evaluate one pose: inverse kinematics, Jacobians, kappas, statics.
    Eval {
        /// TOML file with a [design] or [mechanism] table (a scenario file works).
        #[arg(long)]
        design: PathBuf,
        /// The design to take from a file with named designs ([designs.NAME] or [mechanisms.NAME]).
        #[arg(long)]
        name: Option<String>,
        /// Pose X,Y,THETA (m, m, rad).
        #[arg(long, value_parser = pose, allow_hyphen_values = true)]
        pose: [f64; 3],
        /// Working mode 1..8 (1 for a 3-RPR).
        #[arg(long, value_parser = mode, allow_hyphen_values = true)]
        mode: WorkingMode,
        /// Actuator stiffness K or K1,K2,K3 (N/m, or N·m/rad for a 3-RRR), for the compliance.
        #[arg(long, value_parser = stiffness, allow_hyphen_values = true)]
        k: Option<[f64; 3]>,
        /// Wrench FX,FY,MZ at P (N, N, N·m), for actuator forces.
        #[arg(long, value_parser = wrench, allow_hyphen_values = true)]
        wrench: Option<[f64; 3]>,
        /// Print one JSON object instead of text.
        #[arg(long)]
        json: bool,
    },
    /// Direct kinematics: every assembly mode for given joint coordinates.
    Dk {
        /// TOML file with a [design] or [mechanism] table (a scenario file works).
        #[arg(long)]
        design: PathBuf,
        /// The design to take from a file with named designs ([designs.NAME] or [mechanisms.NAME]).
        #[arg(long)]
        name: Option<String>,
        /// Joint coordinates Q1,Q2,Q3 (m, or rad for a 3-RRR; --rho is the same).
        #[arg(long, visible_alias = "rho", value_parser = joints, allow_hyphen_values = true)]
        q: [f64; 3],
        /// Print JSON instead of text.
        #[arg(long)]
        json: bool,
    },
    /// Global indices of one matrix and mode: workspace area S, the mean of
    /// kappa* over S and the mean of kappa over (x, y, theta), with their estimated errors.
    Indices {
        /// TOML file with a [design] or [mechanism] table (a scenario file works).
        #[arg(long)]
        design: PathBuf,
        /// The design to take from a file with named designs ([designs.NAME] or [mechanisms.NAME]).
        #[arg(long)]
        name: Option<String>,
        /// Matrix: A (Abar), B or K (Kbar), as a scenario's `matrix`.
        #[arg(long, value_parser = matrix)]
        matrix: Matrix,
        /// Working mode 1..8 (1 for a 3-RPR).
        #[arg(long, value_parser = mode, allow_hyphen_values = true)]
        mode: WorkingMode,
        /// Cells per side of the grid.
        #[arg(long, default_value_t = 101, allow_hyphen_values = true, value_parser = clap::value_parser!(u32).range(2..=MAX_RESOLUTION as i64))]
        resolution: u32,
        /// Also compute at twice the resolution and report the change.
        #[arg(long)]
        convergence: bool,
        /// Worker threads, 1..256 (default: all cores; results are the same).
        #[arg(long, allow_hyphen_values = true, value_parser = clap::value_parser!(u16).range(1..=MAX_THREADS as i64))]
        threads: Option<u16>,
        /// Print JSON instead of text.
        #[arg(long)]
        json: bool,
    },
    /// Validate a scenario file and say what is wrong, where.
    Check {
        /// Scenario file.
        file: PathBuf,
    },
    /// Run every study of a scenario.
    Run {
        /// Scenario file.
        file: PathBuf,
        /// Output folder (default results/<scenario file stem>/).
        #[arg(long)]
        out: Option<PathBuf>,
        /// No progress output.
        #[arg(long, short)]
        quiet: bool,
        /// Worker threads for maps, sweeps and probes, 1..256 (default: all
        /// cores; results are the same whatever the number).
        #[arg(long, allow_hyphen_values = true, value_parser = clap::value_parser!(u16).range(1..=MAX_THREADS as i64))]
        threads: Option<u16>,
    },
}

fn triple(s: &str) -> Result<[f64; 3], String> {
    let parts: Vec<&str> = s.split(',').map(str::trim).collect();
    let bad = || format!("expected three comma-separated numbers like 0.1,-0.2,0.3, got {s:?}");
    if parts.len() != 3 {
        return Err(bad());
    }
    let mut out = [0.0; 3];
    for (o, p) in out.iter_mut().zip(&parts) {
        *o = p.parse::<f64>().map_err(|_| bad())?;
        if !o.is_finite() {
            return Err(format!("{p:?} is not a finite number (in {s:?})"));
        }
    }
    Ok(out)
}

/// A pose X,Y,THETA: the rule of a scenario's poses.
fn pose(s: &str) -> Result<[f64; 3], String> {
    let p = triple(s)?;
    keys::check_pose("--pose", None, &p).map_err(|e| e.message)?;
    Ok(p)
}

/// Joint coordinates Q1,Q2,Q3: the rule of a scenario's `q` for lengths
/// (the widest); `dk` checks a 3-RRR's angles once the design is known.
fn joints(s: &str) -> Result<[f64; 3], String> {
    let q = triple(s)?;
    keys::check_joints("--q", None, &q, isoloci::Family::Prr).map_err(|e| e.message)?;
    Ok(q)
}

/// A wrench FX,FY,MZ: the rule of a scenario's `wrench`.
fn wrench(s: &str) -> Result<[f64; 3], String> {
    let w = triple(s)?;
    keys::check_wrench("--wrench", &w).map_err(|e| e.message)?;
    Ok(w)
}

/// A stiffness K or K1,K2,K3: the rule of a scenario's `k`.
fn stiffness(s: &str) -> Result<[f64; 3], String> {
    let k = if s.contains(',') {
        let parts = s.split(',').count();
        if parts != 3 {
            return Err(format!(
                "expected one stiffness or three (K or K1,K2,K3, in N/m), got {parts} values in {s:?}"
            ));
        }
        keys::Stiffness::Three(triple(s)?)
    } else {
        keys::Stiffness::One(s.trim().parse().map_err(|_| {
            format!("expected one stiffness or three (K or K1,K2,K3, in N/m, or N·m/rad for a 3-RRR), got {s:?}")
        })?)
    };
    k.check().map_err(|e| e.message)?;
    Ok(k.values())
}

/// A matrix as a scenario's `matrix` names it.
fn matrix(s: &str) -> Result<Matrix, String> {
    match s {
        "A" => Ok(Matrix::A),
        "B" => Ok(Matrix::B),
        "K" => Ok(Matrix::K),
        _ => Err(format!(
            "expected A, B or K (the scenario key matrix's spelling: A for Abar, K for Kbar), got {s:?}"
        )),
    }
}

fn mode(s: &str) -> Result<WorkingMode, String> {
    let n: i64 = s
        .parse()
        .map_err(|_| format!("expected a working mode 1..8, got {s:?}"))?;
    WorkingMode::new(n).map_err(|e| e.to_string())
}

enum Failure {
    Input(anyhow::Error),
    Runtime(anyhow::Error),
}

fn main() -> ExitCode {
    if let Err(e) = isoloci::app::output::remove_staging_on_signals() {
        eprintln!("warning: cannot install signal handlers ({e}): an interrupted run may leave a staging folder");
    }
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) if !e.use_stderr() => e.exit(), // --help, --version
        Err(e) => {
            // clap's first paragraph names the argument and what was
            // expected; its usage block and tips follow a blank line.
            let text = e.render().to_string();
            let first = text.split("\n\n").next().unwrap_or(&text).replace('\n', " ");
            eprintln!("{} (see --help)", first.trim());
            return ExitCode::from(2);
        }
    };
    let outcome = execute(cli.command);
    if outcome.is_err() && isoloci::app::output::interrupted() {
        // A signal is removing the unfinished results, which is what made
        // this fail (a file vanished under a worker): the handler says so
        // and ends the process.
        loop {
            std::thread::park();
        }
    }
    match outcome {
        Ok(()) => ExitCode::SUCCESS,
        Err(Failure::Input(e)) => {
            eprintln!("error: {e:#}");
            ExitCode::from(2)
        }
        Err(Failure::Runtime(e)) => {
            eprintln!("error: {e:#}");
            ExitCode::from(1)
        }
    }
}

fn json(v: &impl serde::Serialize) -> Result<(), Failure> {
    let s = serde_json::to_string_pretty(v).map_err(|e| Failure::Runtime(e.into()))?;
    println!("{s}");
    Ok(())
}

fn execute(cmd: Command) -> Result<(), Failure> {
    match cmd {
        Command::Eval {
            design,
            name,
            pose,
            mode,
            k,
            wrench,
            json: as_json,
        } => eval((&design, name.as_deref()), pose, mode, Load { k, wrench }, as_json),
        Command::Dk {
            design,
            name,
            q,
            json: as_json,
        } => dk((&design, name.as_deref()), q, as_json),
        Command::Indices {
            design,
            name,
            matrix,
            mode,
            resolution,
            convergence,
            threads,
            json: as_json,
        } => indices(
            (&design, name.as_deref()),
            matrix,
            mode,
            resolution as usize,
            convergence,
            threads,
            as_json,
        ),
        Command::Check { file } => check(&file),
        Command::Run {
            file,
            out,
            quiet,
            threads,
        } => run(&file, out, quiet, threads),
    }
}

fn input(e: impl Into<anyhow::Error>) -> Failure {
    Failure::Input(e.into())
}

fn pool(threads: Option<u16>) -> Result<Parallelism, Failure> {
    Parallelism::new(threads.map(usize::from)).map_err(|e| Failure::Input(anyhow!(e).context("--threads")))
}

/// Refuses a working mode the design's family does not have.
fn family_mode(d: &isoloci::Design, mode: WorkingMode) -> Result<(), Failure> {
    if d.modes().contains(&mode) {
        Ok(())
    } else {
        Err(input(anyhow!(
            "--mode {}: a 3-{} has one working mode, 1",
            mode.number(),
            d.family().as_str()
        )))
    }
}

/// `--design FILE` and `--name NAME`.
type DesignArg<'a> = (&'a Path, Option<&'a str>);

fn eval(design: DesignArg, pose: [f64; 3], mode: WorkingMode, load: Load, as_json: bool) -> Result<(), Failure> {
    let d = load_design(design.0, design.1).map_err(input)?;
    family_mode(&d, mode)?;
    let pose = Pose::new(pose[0], pose[1], pose[2]);
    match evaluate(&d, pose, mode, Some(load)) {
        Ok(ev) if as_json => json(&ev)?,
        Ok(ev) => print!("{}", text::evaluation(&d, &ev)),
        Err(why) if as_json => json(&serde_json::json!({
            "reachable": false, "x": pose.x, "y": pose.y, "theta": pose.theta,
            "mode": Mode(mode), "why": why.to_string(),
        }))?,
        Err(why) => print!("{}", text::unreachable(&d, pose, mode, &why)),
    }
    Ok(())
}

fn dk(design: DesignArg, rho: [f64; 3], as_json: bool) -> Result<(), Failure> {
    let d = load_design(design.0, design.1).map_err(input)?;
    let family = d.family();
    if family == isoloci::Family::Rrr && !rho.iter().all(|v| v.abs() <= ANGLE_LIMIT) {
        return Err(input(anyhow!(
            "--q {},{},{}: expected angles within ±{ANGLE_LIMIT:e} rad",
            rho[0],
            rho[1],
            rho[2]
        )));
    }
    let sols = d
        .direct(rho)
        .map_err(|e| Failure::Input(anyhow!(e).context(format!("--q {},{},{}", rho[0], rho[1], rho[2]))))?;
    if as_json {
        let sols: Vec<_> = sols.iter().map(|a| AssemblyOut::of(family, a)).collect();
        let joints = if family == isoloci::Family::Rrr { "q" } else { "rho" };
        json(&serde_json::json!({ (joints): rho, "q": rho, "solutions": sols }))?;
    } else {
        print!("{}", text::assemblies(&d, rho, &sols));
    }
    Ok(())
}

fn indices(
    design: DesignArg,
    matrix: Matrix,
    mode: WorkingMode,
    n: usize,
    convergence: bool,
    threads: Option<u16>,
    as_json: bool,
) -> Result<(), Failure> {
    let d = load_design(design.0, design.1).map_err(input)?;
    family_mode(&d, mode)?;
    if convergence && 2 * n > MAX_RESOLUTION {
        return Err(Failure::Input(anyhow!(
            "--resolution {n} with --convergence: the check computes a {0} × {0} grid (expected --resolution at most {1}, so that it stays within {MAX_RESOLUTION} × {MAX_RESOLUTION} cells)",
            2 * n,
            MAX_RESOLUTION / 2
        )));
    }
    let search = Search::default();
    let par = pool(threads)?;
    let at = |n: usize| {
        global_indices(&d, matrix, mode, n, &search, &par, &|_| {})
            .map_err(|e| Failure::Input(anyhow!(e).context(design.0.display().to_string())))
    };
    let first = at(n)?;
    let second = if convergence { Some(at(2 * n)?) } else { None };
    // The estimated errors of the means, as the global_indices study
    // states them (from the same means at two coarser resolutions).
    let errors = match coarser_resolutions(n) {
        Some(ms) => {
            let coarse = [at(ms[0])?, at(ms[1])?];
            let of = |f: fn(&Indices) -> f64| {
                let c: Vec<(f64, usize)> = coarse.iter().map(|i| (f(i), i.resolution)).collect();
                mean_error_estimate(f(&first), n, &c)
            };
            Some((ms, of(|i| i.kappa_mean), of(|i| i.kappa_mean_xyt)))
        }
        None => None,
    };
    let s_exact = exact_area(&d);
    // The estimate where S is not a polygon, as the global_indices study.
    let estimate = s_exact.is_none().then(|| {
        isoloci::kinematics::workspace::area_estimate(&d, mode, isoloci::kinematics::workspace::AREA_TOLERANCE)
    });
    // A degenerate result is a warning on stderr, as `run` says it.
    let mut warnings = design_warnings(None, &d);
    if warnings.is_empty() && !first.kappa_mean.is_finite() {
        warnings.push(format!(
            "no cell of the {n} × {n} grid is reachable in {mode}: the mean of kappa* is undefined (NaN; null in JSON)"
        ));
    }
    for w in &warnings {
        eprintln!("warning: {w}");
    }
    if as_json {
        json(&serde_json::json!({
            "matrix": MatrixKey(matrix), "mode": Mode(mode), "S_exact": s_exact,
            "S": estimate.map(|e| e.area), "S_error": estimate.map(|e| e.error),
            "at": ser::<IndicesDef, _>(&first), "at_double": second.as_ref().map(ser::<IndicesDef, _>),
            "change_kappa_mean": second.map(|s| s.kappa_mean - first.kappa_mean),
            "change_kappa_mean_xyt": second.map(|s| s.kappa_mean_xyt - first.kappa_mean_xyt),
            "error_estimate": errors.map(|(ms, k, kx)| serde_json::json!({
                "from_resolutions": ms, "kappa_mean": k, "kappa_mean_xyt": kx,
            })),
        }))
    } else {
        let s = s_exact.map(|s| (s, None)).or(estimate.map(|e| (e.area, Some(e.error))));
        print!(
            "{}",
            text::indices(&d, matrix, mode, s, &first, second.as_ref(), errors)
        );
        Ok(())
    }
}

fn check(file: &Path) -> Result<(), Failure> {
    let s = Scenario::load(file).map_err(input)?;
    println!("{}: ok", file.display());
    for d in &s.designs {
        match &d.name {
            None => println!("design   {}", text::design_line(&d.design)),
            Some(n) => println!("design {n:?}   {}", text::design_line(&d.design)),
        }
    }
    for (i, st) in s.studies.iter().enumerate() {
        match &st.common().design_name {
            None => println!("study {:>2}  {:<24} kind = {}", i + 1, st.name(), st.kind()),
            Some(n) => println!(
                "study {:>2}  {:<24} kind = {}, design = {n:?}",
                i + 1,
                st.name(),
                st.kind()
            ),
        }
    }
    if s.studies.is_empty() {
        println!("(no [[study]] tables: `run` would only write the summary)");
    }
    Ok(())
}

fn run(file: &Path, out: Option<PathBuf>, quiet: bool, threads: Option<u16>) -> Result<(), Failure> {
    let s = Scenario::load(file).map_err(input)?;
    let out = out.unwrap_or_else(|| default_out_dir(&s));
    let bar = Bar::new(!quiet);
    let par = pool(threads)?;
    let options = RunOptions {
        par: &par,
        progress: &bar,
    };
    let summary = isoloci::app::run::run(&s, &out, &options, |event| match event {
        // Start-up notes (stale folders of killed runs) are said even when quiet.
        Event::Note(note) => eprintln!("note: {note}"),
        Event::Warning(w) => eprintln!("warning: {w}"),
        Event::Study { index, of, name } if !quiet => eprintln!("[{index}/{of}] {name}"),
        Event::Study { .. } => {}
    })
    .map_err(|e| match e {
        RunError::Refused(r) => Failure::Input(anyhow!(r).context("--out")),
        other => Failure::Runtime(anyhow!(other).context(format!("running {}", file.display()))),
    })?;
    if !quiet {
        for st in &summary.studies {
            eprintln!("  {:<24} {:>8.3} s  {}", st.name, st.seconds, st.output.summary);
        }
    }
    // Warnings are said even when quiet: a degenerate result is not a success.
    for w in &summary.warnings {
        eprintln!("warning: {w}");
    }
    for st in &summary.studies {
        for w in &st.output.warnings {
            eprintln!("warning: study {:?}: {w}", st.name);
        }
    }
    if !quiet {
        eprintln!("results in {}", out.display());
    }
    if let Some(sig) = isoloci::app::output::late_signal() {
        eprintln!(
            "note: interrupted (signal {sig}) after the results were written to {}: they are complete",
            out.display()
        );
    }
    Ok(())
}
