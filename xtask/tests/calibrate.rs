//! `cargo xtask calibrate`: killed with SIGKILL part-way, the same command carries on and ends
//! with the bytes of an uninterrupted calibration; a bad file is refused, naming the file and key.

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::{Duration, Instant};

const PATTERNS: &str = r#"
[[pattern]]
name = "reactive-only-less-efficient"
role = "calibrate"
source = "CLAIMS 5"
less = { a = "ablation/high-reactive-only/efficiency", b = "ablation/high-crl/efficiency" }

[[pattern]]
name = "adaptive-only-less-efficient"
role = "calibrate"
source = "CLAIMS 5"
less = { a = "ablation/high-adaptive-only/efficiency", b = "ablation/high-crl/efficiency" }

[[pattern]]
name = "crl-fairer-than-half"
role = "validate"
source = "a test"
within = { output = "ablation/high-crl/fairness", interval = [0.5, 1.0] }
"#;

fn setup(name: &str, patterns: &str) -> (PathBuf, PathBuf) {
    let dir = std::env::temp_dir().join(format!("crl-xtask-cal-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let abl = Path::new(env!("CARGO_MANIFEST_DIR")).join("../experiments/ablation.toml");
    std::fs::write(dir.join("patterns.toml"), patterns).unwrap();
    let spec = dir.join("calibrate.toml");
    std::fs::write(
        &spec,
        format!(
            "[study]\nexperiments = [{:?}]\npatterns = \"patterns.toml\"\nseeds = \"1..2\"\n\
             samples = 6\nrefine_rounds = 1\nelite = 2\nper_elite = 2\n\n\
             [[anchor]]\nname = \"ref-2017\"\n\n\
             [[factor]]\nkey = \"reactive.avoid.k\"\nrange = [2.0, 8.0]\nscale = \"log\"\n\n\
             [[factor]]\nkey = \"body.drive\"\nvalues = [\"settled\", \"damped\"]\n",
            abl.display().to_string()
        ),
    )
    .unwrap();
    (dir, spec)
}

fn study(spec: &Path, out: &Path) -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_xtask"));
    c.args(["calibrate", "--dyads", "3", "--threads", "2", "--spec"])
        .arg(spec)
        .arg("--out")
        .arg(out);
    c
}

fn journals(out: &Path) -> usize {
    std::fs::read_dir(out.join("runs"))
        .map(|d| {
            d.filter_map(Result::ok)
                .filter(|e| e.path().join("holds.json").exists())
                .count()
        })
        .unwrap_or(0)
}

fn read(p: &Path) -> Vec<u8> {
    std::fs::read(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

#[test]
fn a_killed_calibration_resumes_to_the_same_bytes() {
    let (dir, spec) = setup("kill", PATTERNS);
    let whole = dir.join("whole");
    let st = study(&spec, &whole).output().unwrap();
    assert!(
        st.status.success(),
        "{}",
        String::from_utf8_lossy(&st.stderr)
    );
    let out = String::from_utf8_lossy(&st.stdout);
    // 1 anchor + 6 + 1 round x 2 elite x 2 = 11 settings, 2 seeds, one experiment each.
    assert!(
        out.contains("11 settings x 2 seeds: 22 runs (22 now)"),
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
        !cut.join("calibrate.json").exists(),
        "the calibration finished before it could be killed"
    );
    let done = journals(&cut);
    assert!((3..22).contains(&done), "{done} journals");

    let st = study(&spec, &cut).output().unwrap();
    assert!(
        st.status.success(),
        "{}",
        String::from_utf8_lossy(&st.stderr)
    );
    let again = String::from_utf8_lossy(&st.stdout);
    assert!(
        again.contains("11 settings x 2 seeds: 22 runs") && !again.contains("(22 now)"),
        "{again}"
    );
    for f in [
        "plan.json",
        "settings.csv",
        "region.csv",
        "validate.csv",
        "tension.csv",
        "figures/region.svg",
    ] {
        assert_eq!(read(&whole.join(f)), read(&cut.join(f)), "{f}");
    }
    for p in 1..=11 {
        for s in 1..=2 {
            let run = format!("runs/p{p:04}-s{s}");
            assert_eq!(
                read(&whole.join(&run).join("holds.json")),
                read(&cut.join(&run).join("holds.json")),
                "{run}"
            );
            let f = format!("{run}/ablation/rounds.csv");
            assert_eq!(read(&whole.join(&f)), read(&cut.join(&f)), "{f}");
        }
    }
    // A finished calibration is kept unless --force.
    let st = study(&spec, &cut).output().unwrap();
    assert!(!st.status.success());
    assert!(String::from_utf8_lossy(&st.stderr).contains("--force"));
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_bad_pattern_or_factor_is_refused_naming_the_file_and_the_key() {
    let (dir, spec) = setup(
        "bad",
        &PATTERNS.replace("ablation/high-crl/fairness", "ablation/high-crl/happiness"),
    );
    let st = study(&spec, &dir.join("out")).output().unwrap();
    assert!(!st.status.success());
    let e = String::from_utf8_lossy(&st.stderr);
    assert!(
        e.contains(
            "patterns.toml: pattern `crl-fairer-than-half`: no output `ablation/high-crl/happiness`"
        ),
        "{e}"
    );
    assert!(
        !dir.join("out").exists(),
        "nothing is written before the files are checked"
    );

    std::fs::write(dir.join("patterns.toml"), PATTERNS).unwrap();
    let text = std::fs::read_to_string(&spec).unwrap();
    std::fs::write(
        &spec,
        text.replace("range = [2.0, 8.0]", "range = [2.0, 200.0]"),
    )
    .unwrap();
    let st = study(&spec, &dir.join("out")).output().unwrap();
    let e = String::from_utf8_lossy(&st.stderr);
    assert!(!st.status.success());
    assert!(
        e.contains("calibrate.toml: factor 1 (`reactive.avoid.k`): at 200:"),
        "{e}"
    );
    std::fs::write(&spec, text.replace("seeds = \"1..2\"", "seeds = \"2..1\"")).unwrap();
    let st = study(&spec, &dir.join("out")).output().unwrap();
    let e = String::from_utf8_lossy(&st.stderr);
    assert!(e.contains("calibrate.toml: [study] seeds"), "{e}");
    std::fs::remove_dir_all(&dir).unwrap();
}
