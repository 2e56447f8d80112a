//! `cargo xtask sensitivity` killed with SIGKILL part-way carries on with the same command and
//! ends with the bytes of an uninterrupted study.

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::{Duration, Instant};

fn setup(name: &str) -> (PathBuf, PathBuf) {
    let dir = std::env::temp_dir().join(format!("crl-xtask-sens-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let abl = Path::new(env!("CARGO_MANIFEST_DIR")).join("../experiments/ablation.toml");
    let spec = dir.join("sensitivity.toml");
    std::fs::write(
        &spec,
        format!(
            "[study]\nexperiments = [{:?}]\nmethod = \"morris\"\ntrajectories = 6\nlevels = 4\n\n\
             [[factor]]\nkey = \"reactive.avoid.k\"\nrange = [2.0, 8.0]\nscale = \"log\"\n\n\
             [[factor]]\nkey = \"rounds.timeout_policy\"\nvalues = [\"tie\", \"replay\"]\n",
            abl.display().to_string()
        ),
    )
    .unwrap();
    (dir, spec)
}

fn study(spec: &Path, out: &Path) -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_xtask"));
    c.args([
        "sensitivity",
        "--quiet",
        "--dyads",
        "3",
        "--threads",
        "2",
        "--spec",
    ])
    .arg(spec)
    .arg("--out")
    .arg(out);
    c
}

fn journals(out: &Path) -> usize {
    std::fs::read_dir(out.join("runs"))
        .map(|d| {
            d.filter_map(Result::ok)
                .filter(|e| e.path().join("outputs.json").exists())
                .count()
        })
        .unwrap_or(0)
}

fn read(p: &Path) -> Vec<u8> {
    std::fs::read(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

#[test]
fn a_killed_study_resumes_to_the_same_bytes() {
    let (dir, spec) = setup("kill");
    let whole = dir.join("whole");
    let st = study(&spec, &whole).output().unwrap();
    assert!(
        st.status.success(),
        "{}",
        String::from_utf8_lossy(&st.stderr)
    );
    let out = String::from_utf8_lossy(&st.stdout);
    assert!(
        out.contains("18 design points x 1 seeds: 18 runs (18 now)"),
        "{out}"
    );

    let cut = dir.join("cut");
    let mut child = study(&spec, &cut).spawn().unwrap();
    let t0 = Instant::now();
    while journals(&cut) < 3 && t0.elapsed() < Duration::from_secs(120) {
        std::thread::sleep(Duration::from_millis(5));
    }
    child.kill().unwrap(); // SIGKILL
    child.wait().unwrap();
    assert!(
        !cut.join("sensitivity.json").exists(),
        "the study finished before it could be killed"
    );
    let done = journals(&cut);
    assert!((3..18).contains(&done), "{done} journals");

    let st = study(&spec, &cut).output().unwrap();
    assert!(
        st.status.success(),
        "{}",
        String::from_utf8_lossy(&st.stderr)
    );
    let again = String::from_utf8_lossy(&st.stdout);
    assert!(
        again.contains("18 design points x 1 seeds: 18 runs") && !again.contains("(18 now)"),
        "{again}"
    );
    for f in ["design.csv", "replicates.csv", "indices.csv", "plan.json"] {
        assert_eq!(read(&whole.join(f)), read(&cut.join(f)), "{f}");
    }
    for p in 1..=18 {
        let run = format!("runs/p{p:04}-s1/ablation");
        for f in ["rounds.csv", "dyads.csv", "summary.json"] {
            assert_eq!(
                read(&whole.join(&run).join(f)),
                read(&cut.join(&run).join(f)),
                "{run}/{f}"
            );
        }
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn slurm_writes_the_plan_and_a_shard_array() {
    let (dir, spec) = setup("slurm");
    let slurm = dir.join("slurm");
    let st = Command::new(env!("CARGO_BIN_EXE_xtask"))
        .args(["sensitivity", "--quiet", "--dyads", "3", "--spec"])
        .arg(&spec)
        .arg("--slurm")
        .arg(&slurm)
        .args(["--shards", "3", "--cpus", "2"])
        .output()
        .unwrap();
    assert!(
        st.status.success(),
        "{}",
        String::from_utf8_lossy(&st.stderr)
    );
    let array = String::from_utf8_lossy(&read(&slurm.join("array.sbatch"))).into_owned();
    let merge = String::from_utf8_lossy(&read(&slurm.join("merge.sbatch"))).into_owned();
    assert!(array.contains("#SBATCH --array=1-3"), "{array}");
    assert!(array.contains("--shard \"$I/3\""), "{array}");
    assert!(
        array.contains("'--dyads' '3'") && array.contains("'--threads' '2'"),
        "{array}"
    );
    assert!(!merge.contains("--shard"), "{merge}");
    assert!(slurm.join("study/plan.json").exists());
    assert!(
        !slurm.join("study/runs").exists(),
        "nothing runs before submission"
    );
    // What the array and the merge job run, here: the three shards, then the plain command.
    let line = |shard: Option<&str>| {
        let mut c = study(&spec, &slurm.join("study"));
        if let Some(s) = shard {
            c.args(["--shard", s]);
        }
        let o = c.output().unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        String::from_utf8_lossy(&o.stdout).into_owned()
    };
    for s in ["1/3", "2/3", "3/3"] {
        assert!(line(Some(s)).contains(&format!("shard {s}")));
    }
    assert!(line(None).contains("18 runs (0 now)"));
    std::fs::remove_dir_all(&dir).unwrap();
}
