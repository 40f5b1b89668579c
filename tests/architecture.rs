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
            // `cpu` (instruction-set dispatch) sits below everything.
            "cpu" => &["cpu"],
            "kinematics" => &["kinematics", "cpu"],
            "parallel" => &["parallel"],
            "analysis" => &["analysis", "kinematics", "parallel", "cpu"],
            "sim" => &["sim", "kinematics", "parallel", "cpu"],
            "plot" => &["plot", "analysis", "kinematics", "cpu"],
            _ => &["app", "plot", "sim", "analysis", "kinematics", "parallel", "cpu"],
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

/// The project stands on its own: every shipped file cites only pages the
/// repository holds. Two rules, neither naming a page: an upper-case
/// markdown name (`README.md`, `ARCHITECTURE.md`, ...) must exist at the
/// root or in `docs/`; a relative path that climbs, in a page, a comment or
/// an include, must stay inside the repository and exist. What the code
/// relies on is in `docs/`.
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
    let path_char = |c: char| c.is_ascii_alphanumeric() || "_-./".contains(c);
    for f in files {
        let text = std::fs::read_to_string(&f).unwrap();
        let dir = f.parent().unwrap();
        for (n, line) in text.lines().enumerate() {
            let at = || format!("{}:{}", f.display(), n + 1);
            // Upper-case page names.
            for (i, _) in line.match_indices(".md") {
                let name: String = line[..i]
                    .chars()
                    .rev()
                    .take_while(|c| c.is_ascii_uppercase() || c.is_ascii_digit() || *c == '-' || *c == '_')
                    .collect::<Vec<_>>()
                    .into_iter()
                    .rev()
                    .collect();
                if name.chars().next().is_some_and(|c| c.is_ascii_uppercase()) {
                    let page = format!("{name}.md");
                    assert!(
                        root.join(&page).exists() || root.join("docs").join(&page).exists(),
                        "{}: cites {page}, which the repository does not hold",
                        at()
                    );
                }
            }
            // Relative paths that climb, where a file cites or includes one
            // (string data such as a test's bad input is not a citation).
            let cites = f.extension().is_none_or(|x| x != "rs")
                || line.trim_start().starts_with("//")
                || line.contains("include_")
                || line.contains("#[path");
            for (i, _) in line.match_indices("../").filter(|_| cites) {
                // Only where a path starts, not inside a doubled climb.
                if line[..i].chars().next_back().is_some_and(path_char) {
                    continue;
                }
                let rel: String = line[i..].chars().take_while(|&c| path_char(c)).collect();
                let mut resolved = dir.to_path_buf();
                for part in rel.split('/').filter(|p| !p.is_empty() && *p != ".") {
                    if part == ".." {
                        resolved.pop();
                    } else {
                        resolved.push(part);
                    }
                }
                assert!(
                    resolved.starts_with(root) && resolved.exists(),
                    "{}: {rel} points outside the repository",
                    at()
                );
            }
        }
    }
}
