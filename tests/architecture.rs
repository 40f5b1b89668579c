//! The layering of `ARCHITECTURE.md`, checked on the sources: each folder
//! imports only the layers below it, and each external crate appears only in
//! its home. A failure names the file and the line that breaks the rule.

use std::path::{Path, PathBuf};

fn sources(dir: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        if p.is_dir() {
            out.extend(sources(&p));
        } else if p.extension().is_some_and(|x| x == "rs") {
            out.push(p);
        }
    }
    out.sort();
    out
}

fn src() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("src")
}

/// The top-level module a file belongs to: `kinematics`, `app`, `main`, ...
fn layer(file: &Path) -> String {
    let rel = file.strip_prefix(src()).unwrap();
    let first = rel
        .components()
        .next()
        .unwrap()
        .as_os_str()
        .to_string_lossy()
        .into_owned();
    first.trim_end_matches(".rs").to_string()
}

/// Lines of code (comments and doc comments left out).
fn code_lines(file: &Path) -> Vec<(usize, String)> {
    std::fs::read_to_string(file)
        .unwrap()
        .lines()
        .enumerate()
        .filter(|(_, l)| !l.trim_start().starts_with("//"))
        .map(|(i, l)| (i + 1, l.to_string()))
        .collect()
}

#[test]
fn each_layer_imports_only_the_layers_below() {
    let allowed = |from: &str| -> &'static [&'static str] {
        match from {
            "kinematics" => &["kinematics"],
            "parallel" => &["parallel"],
            "analysis" => &["analysis", "kinematics", "parallel"],
            "sim" => &["sim", "kinematics", "parallel"],
            "plot" => &["plot", "analysis", "kinematics"],
            _ => &["app", "plot", "sim", "analysis", "kinematics", "parallel"],
        }
    };
    let mut bad = Vec::new();
    for f in sources(&src()) {
        let from = layer(&f);
        for (n, line) in code_lines(&f) {
            for (k, _) in line.match_indices("crate::") {
                let rest = &line[k + "crate::".len()..];
                let to: String = rest
                    .chars()
                    .take_while(|c| c.is_ascii_alphanumeric() || *c == '_')
                    .collect();
                if !to.is_empty() && to.chars().next().unwrap().is_lowercase() && !allowed(&from).contains(&to.as_str())
                {
                    bad.push(format!("{}:{n}: {from} uses crate::{to}", f.display()));
                }
            }
        }
    }
    assert!(bad.is_empty(), "imports against the layering:\n{}", bad.join("\n"));
}

#[test]
fn each_external_crate_stays_in_its_home() {
    // (crate path as written, the files or folders allowed to use it)
    let homes: [(&str, &[&str]); 11] = [
        ("rapier2d_f64", &["sim/"]),
        ("plotters", &["plot/"]),
        ("rayon", &["parallel.rs"]),
        ("contour::", &["analysis/contour.rs"]),
        ("clap", &["main.rs"]),
        ("indicatif", &["app/progress.rs"]),
        ("signal_hook", &["app/output.rs"]),
        ("serde", &["app/", "main.rs"]),
        ("serde_json", &["app/", "main.rs"]),
        ("toml::", &["app/"]),
        ("anyhow", &["main.rs"]),
    ];
    let mut bad = Vec::new();
    for f in sources(&src()) {
        let rel = f.strip_prefix(src()).unwrap().to_string_lossy().replace('\\', "/");
        for (n, line) in code_lines(&f) {
            for (krate, home) in homes {
                let used = line.contains(&format!("use {krate}"))
                    || line.contains(&format!("{krate}::"))
                    || line.contains(&format!("{krate}("));
                if used && !home.iter().any(|h| rel.starts_with(h)) {
                    bad.push(format!("{rel}:{n}: uses {krate} outside {home:?}"));
                }
            }
        }
    }
    assert!(
        bad.is_empty(),
        "external crates out of their homes:\n{}",
        bad.join("\n")
    );
}

#[test]
fn no_source_file_is_over_1000_lines() {
    for f in sources(&src()) {
        let n = std::fs::read_to_string(&f).unwrap().lines().count();
        assert!(n <= 1000, "{} has {n} lines", f.display());
    }
}

/// The project stands on its own: no shipped file points at design notes
/// outside the repository (`../` paths or the team's design pages); what
/// the code relies on is in `docs/`.
#[test]
fn no_file_points_outside_the_repository() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut files = Vec::new();
    for dir in ["src", "tests", "benches", "docs", "scenarios"] {
        let mut stack = vec![root.join(dir)];
        while let Some(d) = stack.pop() {
            for e in std::fs::read_dir(&d).unwrap() {
                let p = e.unwrap().path();
                if p.is_dir() {
                    stack.push(p);
                } else if p.extension().is_some_and(|x| x == "rs" || x == "md" || x == "toml") {
                    files.push(p);
                }
            }
        }
    }
    files.extend(["README.md", "ARCHITECTURE.md", "Cargo.toml"].map(|f| root.join(f)));
    // Spelled in pieces so that this file does not match itself.
    let banned = [
        ["../", "sh", "ared"].concat(),
        ["MODEL", ".md"].concat(),
        ["FAMILIES", ".md"].concat(),
        ["HOUSE", ".md"].concat(),
        ["RAPIER-NOTES", ".md"].concat(),
    ];
    for f in files {
        let text = std::fs::read_to_string(&f).unwrap();
        for (n, line) in text.lines().enumerate() {
            for b in &banned {
                assert!(
                    !line.contains(b.as_str()),
                    "{}:{}: points outside the repository ({b})",
                    f.display(),
                    n + 1
                );
            }
        }
    }
}
