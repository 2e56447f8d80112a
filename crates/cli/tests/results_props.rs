//! Property tests over the results directory: mutated manifests, checkpoints and shard sets are
//! refused (never a panic, never a pass with other contents), or give the bytes of an
//! untouched run.

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use crl::Registry;
use crl::results::{Checkpoint, Manifest, Shard};
use crl::run::{RunOptions, run_experiment};
use proptest::prelude::*;

const OUTPUTS: [&str; 5] = [
    "rounds.csv",
    "dyads.csv",
    "policies.csv",
    "summary.json",
    "report.md",
];

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("crl-props-rd-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

fn experiment() -> crl::Experiment {
    let cfg = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../experiments/paper.toml");
    let mut exp = crl::Experiment::load(&cfg, &[]).unwrap();
    exp.humans = None;
    for c in &mut exp.conditions {
        c.human = None;
        c.rounds = 6;
    }
    exp.set_dyads(3);
    exp
}

fn run_into(out: &Path, shard: Shard, resume: bool) -> Result<(), crl::RunError> {
    let mut o = RunOptions::new(out);
    o.threads = 1;
    o.shard = shard;
    o.resume = resume;
    o.batch = 2;
    run_experiment(&experiment(), &Registry::builtin(), &o).map(|_| ())
}

fn copy_dir(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).unwrap();
    for e in std::fs::read_dir(from).unwrap() {
        let e = e.unwrap();
        if e.path().is_file() {
            std::fs::copy(e.path(), to.join(e.file_name())).unwrap();
        }
    }
}

fn same_outputs(a: &Path, b: &Path) -> bool {
    OUTPUTS
        .iter()
        .all(|f| std::fs::read(a.join(f)).ok() == std::fs::read(b.join(f)).ok())
}

/// A complete single run, its three shards (the middle one of a 3-dyad run in 3 shards holds
/// one dyad per condition), and an interrupted run (every dyad written, out of disk at the
/// finish).
struct Fixture {
    single: PathBuf,
    shards: Vec<PathBuf>,
    interrupted: PathBuf,
}

fn fixture() -> &'static Fixture {
    static F: OnceLock<Fixture> = OnceLock::new();
    F.get_or_init(|| {
        let single = tmp("single");
        run_into(&single, Shard::ALL, false).unwrap();
        let shards: Vec<PathBuf> = (1..=3)
            .map(|i| {
                let d = tmp(&format!("shard{i}"));
                run_into(&d, Shard { index: i, count: 3 }, false).unwrap();
                d
            })
            .collect();
        // The interrupted run: the binary, with a full disk injected at the finish.
        let interrupted = tmp("interrupted");
        let exp = experiment();
        let cfg = tmp("cfg.toml");
        std::fs::write(&cfg, exp.to_toml()).unwrap();
        let o = std::process::Command::new(env!("CARGO_BIN_EXE_crl"))
            .args(["run", cfg.to_str().unwrap(), "--out"])
            .arg(&interrupted)
            .args(["--quiet", "--threads", "1", "--batch", "2"])
            .env("CRL_FAULT", "fail:report.md.part")
            .output()
            .unwrap();
        assert_eq!(
            o.status.code(),
            Some(1),
            "{}",
            String::from_utf8_lossy(&o.stderr)
        );
        assert!(Checkpoint::read(&interrupted).unwrap().is_some());
        Fixture {
            single,
            shards,
            interrupted,
        }
    })
}

fn case_dir(tag: &str) -> PathBuf {
    static N: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);
    let n = N.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    tmp(&format!("{tag}-{n}"))
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 1024, ..ProptestConfig::default() })]

    /// Any change of bytes in manifest.json: refused, or the same manifest as before.
    #[test]
    fn a_mutated_manifest_never_passes_with_other_contents(
        edits in prop::collection::vec((any::<prop::sample::Index>(), any::<u8>(), 0u8..3), 1..4)
    ) {
        let f = fixture();
        let d = case_dir("manifest");
        copy_dir(&f.single, &d);
        let p = Manifest::path(&d);
        let original = Manifest::read(&d).unwrap();
        let mut bytes = std::fs::read(&p).unwrap();
        for (at, b, kind) in edits {
            let i = at.index(bytes.len().max(1));
            let last = bytes.len() - 1;
            match kind {
                0 => bytes[i.min(last)] = b,
                1 => { bytes.remove(i.min(last)); }
                _ => bytes.insert(i, b),
            }
            if bytes.is_empty() { bytes.push(b'{'); }
        }
        std::fs::write(&p, &bytes).unwrap();
        if crl::results::verify(&d).is_ok() {
            prop_assert_eq!(Manifest::read(&d).unwrap(), original);
        }
        let _ = std::fs::remove_dir_all(&d);
    }

    /// Resealed edits of the fields that describe the rows: refused unless nothing changed.
    #[test]
    fn a_resealed_manifest_edit_is_refused_by_the_rows(
        seed in prop_oneof![Just(1u64), any::<u64>()],
        count in 1u32..5,
        index in 1u32..5,
        name in prop_oneof![Just("paper".to_string()), "[a-z]{1,8}"],
        drop_file in prop::option::of(0usize..5),
    ) {
        let f = fixture();
        let d = case_dir("reseal");
        copy_dir(&f.single, &d);
        let mut m = Manifest::read(&d).unwrap();
        let original = m.clone();
        m.seed = seed;
        m.shard = Shard { index: index.min(count), count };
        m.experiment = name;
        if let Some(k) = drop_file {
            m.files.remove(OUTPUTS[k]);
        }
        m.digest = m.compute_digest();
        std::fs::write(Manifest::path(&d), m.to_json().unwrap()).unwrap();
        let unchanged = m == { let mut o = original.clone(); o.digest = m.digest.clone(); o };
        prop_assert_eq!(crl::results::verify(&d).is_ok(), unchanged);
        let _ = std::fs::remove_dir_all(&d);
    }

    /// Any checkpoint, sealed or not: `--resume` refuses it, or finishes with the bytes of an
    /// uninterrupted run.
    #[test]
    fn a_tampered_checkpoint_is_refused_or_resumes_to_the_same_bytes(
        job in prop_oneof![Just(None), (0usize..6).prop_map(Some), any::<usize>().prop_map(Some)],
        next in prop_oneof![Just(None), (0u32..5).prop_map(Some), any::<u32>().prop_map(Some)],
        lengths in prop::option::of(prop::array::uniform3(prop_oneof![0u64..400, any::<u64>()])),
        keep_hashes in any::<bool>(),
        reseal in any::<bool>(),
    ) {
        let f = fixture();
        let d = case_dir("checkpoint");
        copy_dir(&f.interrupted, &d);
        let c = Checkpoint::read(&d).unwrap().unwrap();
        let hashes = if keep_hashes { c.hashes.clone() } else { Default::default() };
        let mut t = Checkpoint::new(
            &c.config_hash,
            c.seed,
            c.shard,
            job.unwrap_or(c.job),
            next.unwrap_or(c.next_dyad),
            lengths.unwrap_or(c.lengths),
            hashes,
        );
        if !reseal {
            t.digest = c.digest.clone();
        }
        t.write(&d).unwrap();
        match run_into(&d, Shard::ALL, true) {
            Ok(()) => prop_assert!(same_outputs(&f.single, &d), "resumed to other bytes: {:?}", t),
            Err(e) => prop_assert!(!d.join("manifest.json").exists(), "{e}"),
        }
        let _ = std::fs::remove_dir_all(&d);
    }

    /// Any list of the shards, with at most one byte of one file changed: the merge refuses,
    /// or it was all three shards untouched and gives the single run's bytes.
    #[test]
    fn a_shard_set_merges_only_when_whole_and_untouched(
        picks in prop::collection::vec(0usize..3, 0..5),
        change in prop::option::of((0usize..3, 0usize..3, any::<prop::sample::Index>(), any::<u8>())),
    ) {
        let f = fixture();
        let mut dirs: Vec<PathBuf> = picks.iter().map(|&i| f.shards[i].clone()).collect();
        let mut changed = false;
        let copy = case_dir("shard-copy");
        if let Some((s, file, at, b)) = change
            && !dirs.is_empty()
        {
            let s = s % dirs.len();
            copy_dir(&dirs[s], &copy);
            let p = copy.join(OUTPUTS[file]);
            let mut bytes = std::fs::read(&p).unwrap();
            let i = at.index(bytes.len());
            changed = bytes[i] != b;
            bytes[i] = b;
            std::fs::write(&p, bytes).unwrap();
            dirs[s] = copy.clone();
        }
        let out = case_dir("merged");
        let whole = {
            let mut p = picks.clone();
            p.sort();
            p == vec![0, 1, 2]
        };
        match crl::results::merge(&out, &dirs, false) {
            Ok(_) => {
                prop_assert!(whole && !changed, "merged {:?} (changed: {})", picks, changed);
                prop_assert!(same_outputs(&f.single, &out));
                prop_assert!(crl::results::verify(&out).is_ok());
            }
            Err(_) => prop_assert!(!whole || changed, "refused a whole, untouched set {:?}", picks),
        }
        let _ = std::fs::remove_dir_all(&out);
        let _ = std::fs::remove_dir_all(&copy);
    }
}
