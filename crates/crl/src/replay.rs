//! `crl replay`: one self-contained HTML page that replays a recorded dyad in any browser, with
//! no server and no network (data, script and styles inline; a Content-Security-Policy forbids
//! every external request).
//!
//! The trajectories come from `trajectories/CONDITION-dyadK.csv` (recorded by `crl run --record
//! CONDITION:K` or `cargo xtask conventions`), the round facts from `rounds.csv`, the condition's
//! model and payoffs from `summary.json`.

use std::path::Path;

use serde::Serialize;

use crate::run::trajectory_path;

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

/// One round of the page, read from `rounds.csv` (its other columns are ignored) and completed
/// with the recorded steps.
#[derive(Serialize, serde::Deserialize)]
struct RoundOut {
    #[serde(skip_serializing)]
    condition: String,
    #[serde(skip_serializing)]
    dyad: u32,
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
    #[serde(default, skip_deserializing)]
    steps: Vec<[f64; 9]>,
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
pub fn write_replay(results: &Path, condition: &str, dyad: u32, out: &Path) -> Result<(), String> {
    let traj = trajectory_path(results, condition, dyad);
    if !traj.exists() {
        return Err(format!(
            "{}: not found; trajectories are recorded only for the dyads asked for: rerun with `crl run ... --record {condition}:{dyad}`",
            traj.display()
        ));
    }
    // The trajectory must be the one this directory's manifest lists: a file left by another
    // run (or an edited one) is refused rather than mixed with these rounds.
    let m = crate::results::Manifest::read(results).map_err(|e| e.to_string())?;
    let key = format!(
        "{}/{}",
        crate::outdir::TRAJECTORIES,
        traj.file_name().unwrap_or_default().to_string_lossy()
    );
    let want = m.files.get(&key).ok_or_else(|| {
        format!(
            "{}: not in {}'s manifest (left from another run); rerun with `crl run ... --record {condition}:{dyad}`",
            traj.display(),
            results.display()
        )
    })?;
    let got = crate::results::file_hash(&traj).map_err(|e| e.to_string())?;
    if &got != want {
        return Err(format!(
            "{}: its SHA-256 does not match the manifest's (the file was changed)",
            traj.display()
        ));
    }
    let t = crate::run::read_trajectory(&traj)?;
    let arena = Arena {
        top: t.top,
        bottom: t.bottom,
        reach_radius: t.reach_radius,
        tie_radius: t.tie_radius,
        body_radius: t.body_radius,
    };
    let dt = t.dt;
    let rounds_csv = results.join("rounds.csv");
    let mut reader = csv::Reader::from_path(&rounds_csv)
        .map_err(|e| format!("{}: {e}", rounds_csv.display()))?;
    let mut rounds: Vec<RoundOut> = Vec::new();
    for row in reader.deserialize::<RoundOut>() {
        let r = row.map_err(|e| format!("{}: {e}", rounds_csv.display()))?;
        if r.condition == condition && r.dyad == dyad {
            rounds.push(r);
        }
    }
    if rounds.is_empty() {
        return Err(format!(
            "{}: no rounds of condition `{condition}` dyad {dyad}",
            rounds_csv.display()
        ));
    }
    for f in &t.rows {
        let round = f[0] as u32;
        let r = rounds
            .iter_mut()
            .find(|r| r.round == round)
            .ok_or_else(|| format!("{}: round {round} is not in rounds.csv", traj.display()))?;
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
        return Err(format!(
            "{}: no trajectory for round {}",
            traj.display(),
            r.round
        ));
    }
    let summary_path = results.join("summary.json");
    let summary: serde_json::Value = std::fs::read_to_string(&summary_path)
        .map_err(|e| format!("{}: {e}", summary_path.display()))
        .and_then(|t| {
            serde_json::from_str(&t).map_err(|e| format!("{}: {e}", summary_path.display()))
        })?;
    let cond = summary["conditions"]
        .as_array()
        .and_then(|a| a.iter().find(|c| c["name"] == condition))
        .ok_or_else(|| format!("{}: no condition `{condition}`", summary_path.display()))?;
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
        .map_err(|e| e.to_string())?
        .replace("</", "<\\/");
    let title = format!("{condition}, dyad {dyad}");
    let page = TEMPLATE
        .replace("__TITLE__", &title)
        .replace("__DATA__", &json);
    crate::run::write_all(out, page.as_bytes()).map_err(|e| format!("{}: {e}", out.display()))
}
