//! `cargo xtask calibrate`: the pattern-oriented calibration (logic in
//! `crl_studies::calibrate`, where it is tested).

use std::path::PathBuf;

use std::fmt::Write as _;

use clap::Args;
use crl_studies::calibrate::{CalibrateArgs, calibrate};

use crl_cli::{CliError, say};

use crate::{Common, options, root};

#[derive(Args)]
pub(crate) struct CalibrateCli {
    #[command(flatten)]
    common: Common,
    /// The search space (experiments, patterns file, factors, anchors, search sizes).
    #[arg(long, default_value = "experiments/calibrate.toml")]
    spec: PathBuf,
    /// Replicate experiment seeds: A..B, A,B,... or A (default: the search file's).
    #[arg(long)]
    seeds: Option<String>,
    /// Points of the first, space-filling design.
    #[arg(long)]
    samples: Option<usize>,
    /// Refinement rounds after it.
    #[arg(long)]
    refine_rounds: Option<usize>,
    /// Also write the recommended preset here (e.g. experiments/presets/calibrated.toml).
    #[arg(long, value_name = "FILE")]
    preset_out: Option<PathBuf>,
}

/// The commit the calibration ran at, with `-dirty` when the work tree has changes.
fn git_commit() -> String {
    let git = |args: &[&str]| {
        std::process::Command::new("git")
            .args(args)
            .current_dir(root())
            .output()
            .ok()
            .filter(|o| o.status.success())
            .map(|o| String::from_utf8_lossy(&o.stdout).trim().to_owned())
    };
    let head = git(&["rev-parse", "HEAD"]).unwrap_or_else(|| "unknown".into());
    let dirty =
        git(&["status", "--porcelain", "--untracked-files=no"]).is_some_and(|s| !s.is_empty());
    if dirty { format!("{head}-dirty") } else { head }
}

pub(crate) fn run(c: &CalibrateCli, registry: &crl::Registry) -> Result<(), CliError> {
    let abs = |p: &PathBuf| {
        if p.is_absolute() {
            p.clone()
        } else {
            root().join(p)
        }
    };
    let command: Vec<String> = std::iter::once("cargo xtask".to_string())
        .chain(std::env::args().skip(1))
        .collect();
    let args = CalibrateArgs {
        spec: abs(&c.spec),
        seeds: c.seeds.clone(),
        samples: c.samples,
        refine_rounds: c.refine_rounds,
        preset_out: c.preset_out.as_ref().map(abs),
        provenance: vec![
            format!("Command: {}", command.join(" ")),
            format!("Git commit: {}", git_commit()),
        ],
    };
    let mut o = options("calibrate", &c.common, false);
    o.progress = None;
    let r = calibrate(&args, &o, registry)?;
    let mut text = String::new();
    {
        for (name, role, n) in &r.patterns {
            writeln!(text, "{name} ({role:?}): met by {n} design settings")
                .expect("writing to a String cannot fail");
        }
        for (a, met) in &r.anchors {
            writeln!(
                text,
                "anchor {a}: meets {}",
                if met.is_empty() {
                    "none".into()
                } else {
                    met.join(", ")
                }
            )
            .expect("writing to a String cannot fail");
        }
        if r.region == 0 {
            writeln!(
                text,
                "no setting meets every calibrate pattern; in tension (never met together): {}",
                if r.in_tension.is_empty() {
                    "none pairwise (see tension.csv)".into()
                } else {
                    r.in_tension
                        .iter()
                        .map(|(a, b)| format!("{a} / {b}"))
                        .collect::<Vec<_>>()
                        .join(", ")
                }
            )
            .expect("writing to a String cannot fail");
        }
        match &r.recommended {
            Some(set) => writeln!(
                text,
                "{} settings meet every calibrate pattern; recommended ({:?}): setting {} ({}), not meeting {}",
                r.region,
                r.recommend,
                r.recommended_setting.unwrap_or(0),
                set.join(" "),
                if r.recommended_unmet.is_empty() {
                    "none".to_string()
                } else {
                    r.recommended_unmet.join(", ")
                }
            ),
            None => writeln!(
                text,
                "no recommended setting (recommend = {:?} needs a setting meeting every calibrate pattern)",
                r.recommend
            ),
        }
        .expect("writing to a String cannot fail");
        writeln!(
            text,
            "{} settings x {} seeds: {} runs ({} now), {} dyad-runs, {:.1} s",
            r.settings,
            r.seeds.len(),
            r.runs,
            r.runs_done_now,
            r.dyad_runs,
            r.seconds
        )
        .expect("writing to a String cannot fail");
        writeln!(text,
                "results in {} (settings.csv, region.csv, validate.csv, tension.csv, figures/region.svg{}, calibrate.json)",
                r.out.display(),
                if r.recommended.is_some() {
                    ", calibrated.toml"
                } else {
                    ""
                }
            ).expect("writing to a String cannot fail");
    }
    say(&text)
}
