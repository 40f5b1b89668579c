//! `kind = "isotropy"`: the best-conditioned pose of each working mode.

use super::poses::{check_mode_list, modes_or_all};
use super::{Common, Ctx, Shared, Spec, StudyError, StudyOutput, files};
use crate::app::format::{IsotropicPoseDef, Mode, ser};
use crate::app::keys::KeyError;
use crate::app::output::{Csv, flag, num, write_json};
use crate::kinematics::design::{Design, Family};
use serde::Deserialize;

/// A best pose whose serial margin (the smallest |b_i| relative to its
/// largest possible value) is below this sits near a serial singularity,
/// which the study warns about.
const NEAR_SERIAL: f64 = 1e-3;

/// `kind = "isotropy"`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Isotropy {
    /// Working modes to search (default all the family has).
    #[serde(default)]
    pub modes: Option<Vec<Mode>>,
}

impl Spec for Isotropy {
    const KIND: &'static str = "isotropy";
    const SHARED: Shared = Shared::NONE;

    fn validate(&self, _: &Common, design: &Design) -> Result<(), KeyError> {
        check_mode_list(&self.modes, design)
    }

    fn outputs(&self, common: &Common) -> Vec<String> {
        files(&common.name, &["csv", "json"])
    }

    fn run(&self, ctx: &Ctx, common: &Common) -> Result<StudyOutput, StudyError> {
        run(ctx, &common.name, self)
    }
}

fn run(ctx: &Ctx, name: &str, spec: &Isotropy) -> Result<StudyOutput, StudyError> {
    let (design, dir) = (ctx.design, ctx.dir);
    let modes = modes_or_all(&spec.modes, design);
    let found: Vec<_> = modes.iter().filter_map(|&m| design.best_conditioned(m)).collect();
    let mut csv = Csv::new(&[
        "mode",
        "x",
        "y",
        "theta",
        "kappa_K",
        "kappa_A",
        "kappa_B",
        "isotropic",
        "gamma1",
        "gamma2",
        "gamma3",
        "paper_L1",
        "paper_L2",
        "paper_L3",
        "serial_margin",
    ]);
    let margin = match design.family() {
        Family::Prr => "min abs(m_i)/l",
        Family::Rpr => "serial margin (none: 1)",
        Family::Rrr => "min abs(sin(C_i))",
    };
    let mut table = format!(
        "| mode | x | y | theta | kappa(Kbar) | isotropic | gamma (deg) | sqrt(2)·r·sin(gamma) | {margin} |\n|---|---|---|---|---|---|---|---|---|\n",
    );
    for f in &found {
        let mut cells = vec![
            f.mode.number().to_string(),
            num(f.pose.x),
            num(f.pose.y),
            num(f.pose.theta),
        ];
        cells.extend([num(f.kappa_k), num(f.kappa_a), num(f.kappa_b), flag(f.isotropic)]);
        cells.extend(f.gamma.iter().chain(&f.paper_l).map(|&v| num(v)));
        cells.push(num(f.serial_margin));
        csv.row(&cells);
        table += &format!(
            "| {} | {:.6} | {:.6} | {:.6} | {:.10} | {} | {:.3} {:.3} {:.3} | {:.6} {:.6} {:.6} | {:.4} |\n",
            f.mode.number(),
            f.pose.x,
            f.pose.y,
            f.pose.theta,
            f.kappa_k,
            f.isotropic,
            f.gamma[0].to_degrees(),
            f.gamma[1].to_degrees(),
            f.gamma[2].to_degrees(),
            f.paper_l[0],
            f.paper_l[1],
            f.paper_l[2],
            f.serial_margin
        );
    }
    let (csv_name, json_name) = (format!("{name}.csv"), format!("{name}.json"));
    csv.write(&dir.join(&csv_name))?;
    let records: Vec<_> = found.iter().map(ser::<IsotropicPoseDef, _>).collect();
    write_json(&dir.join(&json_name), &records)?;
    let iso = found.iter().filter(|f| f.isotropic).count();
    let mut warnings: Vec<String> = modes
        .iter()
        .filter(|&&m| !found.iter().any(|f| f.mode == m))
        .map(|m| format!("no reachable pose found in {m}"))
        .collect();
    // kappa(Kbar) = kappa(B⁻¹·Abar) is blind to a common scale of B: with
    // every leg near its serial singularity at once it can still be high.
    for f in found.iter().filter(|f| f.serial_margin < NEAR_SERIAL) {
        warnings.push(format!(
            "the best pose of {} has serial margin {:.1e}: a leg is that close to its serial singularity (its kappa(B) is {:.3}; kappa(Kbar) does not change when all b_i shrink together, so it cannot see every leg approaching a serial singularity at once)",
            f.mode, f.serial_margin, f.kappa_b
        ));
    }
    Ok(StudyOutput {
        agreement: Vec::new(),
        warnings,
        files: vec![csv_name, json_name],
        summary: format!(
            "{iso} of {} modes have an isotropic pose (L = {} m)",
            modes.len(),
            design.char_len()
        ),
        report: format!(
            "## {name} (isotropy)\n\nBest kappa(Kbar) per working mode with L = {} m, and the characteristic length the paper's L = sqrt(2)·r·sin(gamma) gives there.\n\n{table}",
            design.char_len()
        ),
    })
}
