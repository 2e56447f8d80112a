//! `crl replay`: one self-contained HTML page that replays a recorded dyad in any browser, with
//! no server and no network (data, script and styles inline; a Content-Security-Policy forbids
//! every external request and allows only the page's own script and style, by their SHA-256, so
//! no injected handler or tag could run).
//!
//! The trajectories come from `trajectories/CONDITION-dyadK.csv` (recorded by `crl run --record
//! CONDITION:K` or `cargo xtask conventions`), the round facts from `rounds.csv`, the condition's
//! model and payoffs from `summary.json`.

use std::path::{Path, PathBuf};

use serde::Serialize;

use crate::schema::RoundRow;
use crate::{ResultsError, TrajectoryError, read_trajectory, trajectory_path};

/// The page template; `__CSP__`, `__TITLE__` and `__DATA__` are filled in, once, by [`fill`].
const TEMPLATE: &str = include_str!("replay.html");

/// The placeholders of [`TEMPLATE`].
const FIELDS: [&str; 3] = ["__CSP__", "__TITLE__", "__DATA__"];

/// Fill the template's placeholders in one pass over the template: a value is never scanned for
/// placeholders again (a condition named `__DATA__` stays a name). `values` are in
/// [`FIELDS`] order, each already escaped for where it goes.
fn fill(template: &str, values: [&str; 3]) -> String {
    let mut out =
        String::with_capacity(template.len() + values.iter().map(|v| v.len()).sum::<usize>());
    let mut rest = template;
    loop {
        let next = FIELDS
            .iter()
            .enumerate()
            .filter_map(|(i, f)| rest.find(f).map(|at| (at, i)))
            .min();
        let Some((at, i)) = next else {
            out.push_str(rest);
            return out;
        };
        out.push_str(&rest[..at]);
        out.push_str(values[i]);
        rest = &rest[at + FIELDS[i].len()..];
    }
}

/// Text for an HTML element's content or a quoted attribute value.
fn escape_html(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&#39;"),
            c => out.push(c),
        }
    }
    out
}

/// JSON for the inside of a `<script type="application/json">` element: `<`, `>` and `&` only
/// occur inside JSON strings, where their `\u` escapes mean the same characters, so no `</script>`
/// or `<!--` can end or change the element.
fn escape_script_json(json: &str) -> String {
    json.replace('<', "\\u003c")
        .replace('>', "\\u003e")
        .replace('&', "\\u0026")
}

/// Standard base64 (RFC 4648, padded), for the CSP's hashes.
fn base64(bytes: &[u8]) -> String {
    const A: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    let mut out = String::with_capacity(bytes.len().div_ceil(3) * 4);
    for chunk in bytes.chunks(3) {
        let b = [
            chunk[0],
            *chunk.get(1).unwrap_or(&0),
            *chunk.get(2).unwrap_or(&0),
        ];
        let n = (u32::from(b[0]) << 16) | (u32::from(b[1]) << 8) | u32::from(b[2]);
        for k in 0..4 {
            if k <= chunk.len() {
                out.push(A[((n >> (18 - 6 * k)) & 63) as usize] as char);
            } else {
                out.push('=');
            }
        }
    }
    out
}

/// The text of the first element `<open>...</close>` of `page`.
fn element<'a>(page: &'a str, open: &str, close: &str) -> &'a str {
    page.split_once(open)
        .and_then(|(_, rest)| rest.split_once(close))
        .map(|(inside, _)| inside)
        .unwrap_or("")
}

/// The page's Content-Security-Policy: nothing external, and only the template's own inline
/// script and style, named by their SHA-256 (no `'unsafe-inline'`).
fn csp() -> String {
    use sha2::{Digest, Sha256};
    let script = element(TEMPLATE, "<script>", "</script>");
    let style = element(TEMPLATE, "<style>", "</style>");
    format!(
        "default-src 'none'; script-src 'sha256-{}'; style-src 'sha256-{}'; img-src data:",
        base64(&Sha256::digest(script.as_bytes())),
        base64(&Sha256::digest(style.as_bytes()))
    )
}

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
    let m = crate::Manifest::read_sealed(results)?;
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
    // The other files the page is made of, as `crl verify` checks them.
    let format = crate::Format::of_listed(m.files.keys());
    m.check_file(results, &format.file("rounds"))?;
    m.check_file(results, "summary.json")?;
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
    let json = serde_json::to_string(&data).map_err(|e| mismatch(out, e.to_string()))?;
    let title = escape_html(&format!("{condition}, dyad {dyad}"));
    let page = fill(TEMPLATE, [&csp(), &title, &escape_script_json(&json)]);
    crate::write_all(out, page.as_bytes()).map_err(|source| ReplayError::Write {
        path: out.to_owned(),
        source,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_template_is_filled_once_so_a_value_is_never_a_placeholder() {
        let page = fill(
            "<t>__TITLE__</t><h>__TITLE__</h><d>__DATA__</d>",
            ["", "__DATA__", "{}"],
        );
        assert_eq!(page, "<t>__DATA__</t><h>__DATA__</h><d>{}</d>");
        // Every placeholder of the template is filled, each where it stands.
        let page = fill(TEMPLATE, ["C", "T", "D"]);
        for f in FIELDS {
            assert!(!page.contains(f), "{f} left in the page");
        }
        assert!(page.contains("content=\"C\""));
        assert!(page.contains("<title>crl replay — T</title>"));
        assert!(page.contains("<h1>T</h1>"));
        assert!(page.contains("type=\"application/json\">D</script>"));
    }

    #[test]
    fn fields_are_escaped_for_where_they_go() {
        let name = "<img src=x onerror=alert(1)> & \"q\" 'a'";
        assert_eq!(
            escape_html(name),
            "&lt;img src=x onerror=alert(1)&gt; &amp; &quot;q&quot; &#39;a&#39;"
        );
        let json = serde_json::to_string(
            &serde_json::json!({ "model": "</script><script>alert(1)</script><!--" }),
        )
        .unwrap();
        let inside = escape_script_json(&json);
        assert!(!inside.contains('<') && !inside.contains('>'), "{inside}");
        // The escapes are JSON: the page's script reads the same string back.
        let back: serde_json::Value = serde_json::from_str(&inside).unwrap();
        assert_eq!(back["model"], "</script><script>alert(1)</script><!--");
    }

    #[test]
    fn base64_is_rfc_4648() {
        for (plain, b64) in [
            ("", ""),
            ("f", "Zg=="),
            ("fo", "Zm8="),
            ("foo", "Zm9v"),
            ("foob", "Zm9vYg=="),
            ("fooba", "Zm9vYmE="),
            ("foobar", "Zm9vYmFy"),
        ] {
            assert_eq!(base64(plain.as_bytes()), b64);
        }
    }

    #[test]
    fn the_policy_allows_only_the_pages_own_script_and_style() {
        use sha2::{Digest, Sha256};
        let p = csp();
        assert!(!p.contains("unsafe"), "{p}");
        let page = fill(TEMPLATE, [&p, "t", "{}"]);
        // The one executable script and the one style element of the page, hashed as a browser
        // hashes them; no inline handler or style attribute is left (they would be blocked).
        let script = element(&page, "<script>", "</script>");
        let style = element(&page, "<style>", "</style>");
        assert!(script.contains("JSON.parse") && style.contains("body {"));
        for (kind, text) in [("script-src", script), ("style-src", style)] {
            let want = format!(
                "{kind} 'sha256-{}'",
                base64(&Sha256::digest(text.as_bytes()))
            );
            assert!(p.contains(&want), "{want} not in {p}");
        }
        assert_eq!(
            page.matches("<script").count(),
            2,
            "the data and the script"
        );
        assert_eq!(page.matches("<style").count(), 1);
        for attr in [" style=\"", " onclick=", " onload=", " onerror="] {
            assert!(!page.contains(attr), "{attr} in the page");
        }
    }
}
