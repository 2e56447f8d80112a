//! `crl replay`: one self-contained HTML page that replays a recorded dyad in any browser, with
//! no server and no network (data, script and styles inline; a Content-Security-Policy forbids
//! every external request).
//!
//! The trajectories come from `trajectories/CONDITION-dyadK.csv` (recorded by `crl run --record
//! CONDITION:K` or `cargo xtask conventions`), the round facts from `rounds.csv`, the condition's
//! model and payoffs from `summary.json`.

use std::path::{Path, PathBuf};

use serde::Serialize;

use crate::schema::RoundRow;
use crate::{ResultsError, TrajectoryError, read_trajectory, trajectory_path};

/// The page template; `__TITLE__` and `__DATA__` are filled in.
const TEMPLATE: &str = include_str!("replay.html");

#[derive(Serialize)]
struct Arena {
    top: [f64; 2],
    bottom: [f64; 2],
    reach_radius: f64,
    tie_radius: f64,
    body_radius: f64,
}

#[derive(Serialize)]
struct Payoff {
    high: f64,
    low: f64,
}

/// One round of the page: its facts from `rounds.csv` (read as [`RoundRow`]), completed with
/// the recorded steps.
#[derive(Serialize)]
struct RoundOut {
    round: u32,
    high_at: String,
    action_1: String,
    action_2: String,
    state_1: String,
    state_2: String,
    payoff_1: f64,
    payoff_2: f64,
    outcome: String,
    timeout: bool,
    /// Per step: x1, y1, hx1, hy1, x2, y2, hx2, hy2, step.
    steps: Vec<[f64; 9]>,
}

impl From<RoundRow<'_>> for RoundOut {
    fn from(r: RoundRow<'_>) -> Self {
        Self {
            round: r.round,
            high_at: r.high_at.into_owned(),
            action_1: r.action_1.into_owned(),
            action_2: r.action_2.into_owned(),
            state_1: r.state_1.into_owned(),
            state_2: r.state_2.into_owned(),
            payoff_1: r.payoff_1,
            payoff_2: r.payoff_2,
            outcome: r.outcome.into_owned(),
            timeout: r.timeout,
            steps: Vec::new(),
        }
    }
}

/// What can go wrong making a replay page.
#[derive(Debug, thiserror::Error)]
pub enum ReplayError {
    /// The dyad's trajectory was not recorded.
    #[error(
        "{path}: not found; trajectories are recorded only for the dyads asked for: rerun with `crl run ... --record {condition}:{dyad}`"
    )]
    NotRecorded {
        /// The trajectory file looked for.
        path: PathBuf,
        /// The condition.
        condition: String,
        /// The dyad.
        dyad: u32,
    },
    /// The trajectory is not one the directory's manifest lists (left from another run).
    #[error(
        "{path}: not in {results}'s manifest (left from another run); rerun with `crl run ... --record {condition}:{dyad}`"
    )]
    NotListed {
        /// The trajectory file.
        path: PathBuf,
        /// The results directory.
        results: PathBuf,
        /// The condition.
        condition: String,
        /// The dyad.
        dyad: u32,
    },
    /// The trajectory's SHA-256 is not the manifest's.
    #[error("{0}: its SHA-256 does not match the manifest's (the file was changed)")]
    HashMismatch(PathBuf),
    /// The results directory could not be read.
    #[error(transparent)]
    Results(#[from] ResultsError),
    /// The trajectory file could not be read.
    #[error(transparent)]
    Trajectory(#[from] TrajectoryError),
    /// The rounds, trajectory and summary do not fit together.
    #[error("{path}: {message}")]
    Mismatch {
        /// The file.
        path: PathBuf,
        /// What does not fit.
        message: String,
    },
    /// The page could not be written.
    #[error("{path}: {source}")]
    Write {
        /// The page.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
}

fn mismatch(path: &Path, message: impl Into<String>) -> ReplayError {
    ReplayError::Mismatch {
        path: path.to_owned(),
        message: message.into(),
    }
}

#[derive(Serialize)]
struct Data {
    condition: String,
    dyad: u32,
    model: String,
    seed: u64,
    dt: f64,
    payoff: Payoff,
    arena: Arena,
    rounds: Vec<RoundOut>,
}

fn round5(x: f64) -> f64 {
    (x * 1e5).round() / 1e5
}

/// Write the replay page of dyad `dyad` of `condition` in `results` to `out`.
pub fn write_replay(
    results: &Path,
    condition: &str,
    dyad: u32,
    out: &Path,
) -> Result<(), ReplayError> {
    let traj = trajectory_path(results, condition, dyad);
    if !traj.exists() {
        return Err(ReplayError::NotRecorded {
            path: traj,
            condition: condition.into(),
            dyad,
        });
    }
    // The trajectory must be the one this directory's manifest lists: a file left by another
    // run (or an edited one) is refused rather than mixed with these rounds.
    let m = crate::Manifest::read(results)?;
    let key = format!(
        "{}/{}",
        crate::layout::TRAJECTORIES,
        traj.file_name().unwrap_or_default().to_string_lossy()
    );
    let Some(want) = m.files.get(&key) else {
        return Err(ReplayError::NotListed {
            path: traj,
            results: results.to_owned(),
            condition: condition.into(),
            dyad,
        });
    };
    let got = crate::file_hash(&traj)?;
    if &got != want {
        return Err(ReplayError::HashMismatch(traj));
    }
    let t = read_trajectory(&traj)?;
    let arena = Arena {
        top: t.top,
        bottom: t.bottom,
        reach_radius: t.reach_radius,
        tie_radius: t.tie_radius,
        body_radius: t.body_radius,
    };
    let dt = t.dt;
    // The rounds table in the format the manifest lists (CSV or Parquet).
    let format = crate::Format::of_listed(m.files.keys());
    let rounds_csv = results.join(format.file("rounds"));
    let mut rounds: Vec<RoundOut> = Vec::new();
    for row in crate::rows::<RoundRow>(&rounds_csv)? {
        let r = row?;
        if r.condition == condition && r.dyad == dyad {
            rounds.push(r.into());
        }
    }
    if rounds.is_empty() {
        return Err(mismatch(
            &rounds_csv,
            format!("no rounds of condition `{condition}` dyad {dyad}"),
        ));
    }
    for f in &t.rows {
        let round = f[0] as u32;
        let r = rounds
            .iter_mut()
            .find(|r| r.round == round)
            .ok_or_else(|| mismatch(&traj, format!("round {round} is not in rounds.csv")))?;
        r.steps.push([
            round5(f[2]),
            round5(f[3]),
            round5(f[4]),
            round5(f[5]),
            round5(f[6]),
            round5(f[7]),
            round5(f[8]),
            round5(f[9]),
            f[1],
        ]);
    }
    if let Some(r) = rounds.iter().find(|r| r.steps.is_empty()) {
        return Err(mismatch(
            &traj,
            format!("no trajectory for round {}", r.round),
        ));
    }
    let summary_path = results.join("summary.json");
    let text = std::fs::read_to_string(&summary_path).map_err(|source| ResultsError::Io {
        path: summary_path.clone(),
        source,
    })?;
    let summary: serde_json::Value =
        serde_json::from_str(&text).map_err(|e| mismatch(&summary_path, e.to_string()))?;
    let cond = summary["conditions"]
        .as_array()
        .and_then(|a| a.iter().find(|c| c["name"] == condition))
        .ok_or_else(|| mismatch(&summary_path, format!("no condition `{condition}`")))?;
    let data = Data {
        condition: condition.to_string(),
        dyad,
        model: cond["model"].as_str().unwrap_or("?").to_string(),
        seed: summary["seed"].as_u64().unwrap_or(0),
        dt,
        payoff: Payoff {
            high: cond["payoff"]["high"].as_f64().unwrap_or(f64::NAN),
            low: cond["payoff"]["low"].as_f64().unwrap_or(f64::NAN),
        },
        arena,
        rounds,
    };
    // `</` cannot appear inside a script element.
    let json = serde_json::to_string(&data)
        .map_err(|e| mismatch(out, e.to_string()))?
        .replace("</", "<\\/");
    let title = format!("{condition}, dyad {dyad}");
    let page = TEMPLATE
        .replace("__TITLE__", &title)
        .replace("__DATA__", &json);
    crate::write_all(out, page.as_bytes()).map_err(|source| ReplayError::Write {
        path: out.to_owned(),
        source,
    })
}
