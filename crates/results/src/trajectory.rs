//! Trajectory files (`trajectories/CONDITION-dyadK.csv`, written for the dyads a run records):
//! a plain CSV of [`TrajectoryRow`]s, one per step, that any CSV reader takes as it is. The
//! arena the dyad was recorded in is repeated on every row, so the file draws on its own.

use std::path::Path;

use crate::schema::TrajectoryRow;
use crate::{ResultsError, io};
use crl_sim::agent::TrajectoryRecorder;
use crl_sim::world::World;

pub use crate::error::TrajectoryError;

/// A recorded trajectory file read back: the arena it was recorded in and every row.
#[derive(Clone, Debug, PartialEq)]
pub struct Trajectory {
    /// Top spot centre.
    pub top: [f64; 2],
    /// Bottom spot centre.
    pub bottom: [f64; 2],
    /// Reach radius.
    pub reach_radius: f64,
    /// Tie radius.
    pub tie_radius: f64,
    /// Body radius.
    pub body_radius: f64,
    /// Time step, s.
    pub dt: f64,
    /// Rows: round, step, x1, y1, hx1, hy1, x2, y2, hx2, hy2.
    pub rows: Vec<[f64; 10]>,
}

fn arena_of(r: &TrajectoryRow) -> [f64; 8] {
    [
        r.top_x,
        r.top_y,
        r.bottom_x,
        r.bottom_y,
        r.reach_radius,
        r.tie_radius,
        r.body_radius,
        r.dt,
    ]
}

/// Read a trajectory file written by a run with `--record`; errors name the file and line.
pub fn read_trajectory(path: &Path) -> Result<Trajectory, TrajectoryError> {
    let f = std::fs::File::open(path).map_err(|source| TrajectoryError::Read {
        path: path.to_owned(),
        source,
    })?;
    let mut reader = csv::Reader::from_reader(std::io::BufReader::new(f));
    let mut arena: Option<[f64; 8]> = None;
    let mut rows = Vec::new();
    for (i, row) in reader.deserialize::<TrajectoryRow>().enumerate() {
        let r = row.map_err(|source| TrajectoryError::Row {
            path: path.to_owned(),
            source,
        })?;
        let a = arena_of(&r);
        match arena {
            None => arena = Some(a),
            // Bit equality: every row is written from the same values.
            Some(first) if first.map(f64::to_bits) != a.map(f64::to_bits) => {
                return Err(TrajectoryError::ArenaChanged {
                    path: path.to_owned(),
                    line: i as u64 + 2,
                });
            }
            Some(_) => {}
        }
        rows.push([
            r.round as f64,
            r.step as f64,
            r.x1,
            r.y1,
            r.hx1,
            r.hy1,
            r.x2,
            r.y2,
            r.hx2,
            r.hy2,
        ]);
    }
    let a = arena.ok_or_else(|| TrajectoryError::Empty(path.to_owned()))?;
    Ok(Trajectory {
        top: [a[0], a[1]],
        bottom: [a[2], a[3]],
        reach_radius: a[4],
        tie_radius: a[5],
        body_radius: a[6],
        dt: a[7],
        rows,
    })
}

/// Write the trajectory of dyad `dyad` of `condition` recorded in `world` into the results
/// directory `out` ([`crate::trajectory_path`]).
pub fn write_trajectory(
    out: &Path,
    condition: &str,
    dyad: u32,
    world: &World,
    rec: &TrajectoryRecorder,
) -> Result<(), ResultsError> {
    let path = crate::trajectory_path(out, condition, dyad);
    let dir = path.parent().expect("has a parent");
    std::fs::create_dir_all(dir).map_err(io(dir))?;
    let a = &world.arena;
    let mut w = csv::Writer::from_writer(Vec::with_capacity(rec.rows.len() * 160));
    for (round, step, p) in &rec.rows {
        w.serialize(TrajectoryRow {
            round: *round,
            step: *step,
            x1: p[0].position.x,
            y1: p[0].position.y,
            hx1: p[0].heading.x,
            hy1: p[0].heading.y,
            x2: p[1].position.x,
            y2: p[1].position.y,
            hx2: p[1].heading.x,
            hy2: p[1].heading.y,
            top_x: a.top.x,
            top_y: a.top.y,
            bottom_x: a.bottom.x,
            bottom_y: a.bottom.y,
            reach_radius: a.reach_radius,
            tie_radius: a.tie_radius,
            body_radius: world.contact_distance / 2.0,
            dt: world.dt,
        })
        .map_err(crate::csv_err(&path))?;
    }
    let bytes = w
        .into_inner()
        .map_err(|e| io(&path)(std::io::Error::other(e.to_string())))?;
    crate::write_all(&path, &bytes).map_err(io(&path))
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::PathBuf;

    fn tmp(name: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("crl-traj-{}-{name}", std::process::id()));
        std::fs::create_dir_all(&d).unwrap();
        d.join("t.csv")
    }

    fn row(round: u32, step: u32, dt: f64) -> TrajectoryRow {
        TrajectoryRow {
            round,
            step,
            x1: 0.5,
            top_y: 1.0,
            bottom_y: -1.0,
            reach_radius: 0.2,
            tie_radius: 0.1,
            body_radius: 0.05,
            dt,
            ..Default::default()
        }
    }

    fn write(p: &Path, rows: &[TrajectoryRow]) {
        let mut w = csv::Writer::from_path(p).unwrap();
        for r in rows {
            w.serialize(r).unwrap();
        }
        w.flush().unwrap();
    }

    #[test]
    fn a_trajectory_reads_back_with_its_arena() {
        let p = tmp("ok");
        write(&p, &[row(1, 0, 0.1), row(1, 1, 0.1)]);
        // A plain CSV: the first line is the header, not a comment.
        let text = std::fs::read_to_string(&p).unwrap();
        assert!(text.starts_with("round,step,x1,"), "{text}");
        let t = read_trajectory(&p).unwrap();
        assert_eq!(t.top, [0.0, 1.0]);
        assert_eq!(t.bottom, [0.0, -1.0]);
        assert_eq!(
            (t.reach_radius, t.tie_radius, t.body_radius, t.dt),
            (0.2, 0.1, 0.05, 0.1)
        );
        assert_eq!(t.rows.len(), 2);
        assert_eq!(t.rows[1][..3], [1.0, 1.0, 0.5]);
        std::fs::remove_dir_all(p.parent().unwrap()).unwrap();
    }

    #[test]
    fn a_trajectory_whose_arena_changes_or_that_is_empty_is_refused() {
        let p = tmp("bad");
        write(&p, &[row(1, 0, 0.1), row(1, 1, 0.2)]);
        let e = read_trajectory(&p).unwrap_err();
        assert!(
            matches!(e, TrajectoryError::ArenaChanged { line: 3, .. }),
            "{e}"
        );
        std::fs::write(&p, "round,step\n").unwrap();
        assert!(matches!(
            read_trajectory(&p),
            Err(TrajectoryError::Empty(_))
        ));
        std::fs::write(&p, "# top=0,1\nround,step\n").unwrap();
        assert!(matches!(
            read_trajectory(&p),
            Err(TrajectoryError::Row { .. })
        ));
        std::fs::remove_dir_all(p.parent().unwrap()).unwrap();
    }
}
