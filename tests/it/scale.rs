//! Scale: a domain too large for the chosen condition learner's memory is
//! refused before training, with an estimate and the option to use
//! instead (`hpd::learner_memory`, exit 1), and one that fits is not.
//! The limit is set with `HPDC_MEMORY_LIMIT` (MiB) so the test does not
//! depend on the machine's memory.

use std::path::PathBuf;
use std::time::{Duration, Instant};

/// `hpdc ARGS` under a memory limit of `limit_mib`: exit code, stdout,
/// stderr, and how long it took.
fn hpdc_limited(limit_mib: u64, args: &[&str]) -> (i32, String, String, Duration) {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let start = Instant::now();
    let out = crate::bin::command()
        .args(args)
        .current_dir(&root)
        .env("NO_COLOR", "1")
        .env("HPDC_MEMORY_LIMIT", limit_mib.to_string())
        .output()
        .expect("run hpdc");
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
        start.elapsed(),
    )
}

/// 300 variables and 300 primitives (`hpdc gen random --vars 300 --seed
/// 5`): omp-gmm needs at least 300 × 300 × 48 bytes (4.1 MiB),
/// version-space 300 × 300 × 17 (1.5 MiB).
const BIG: &str = "tests/fixtures/scale/random300.hpd";

#[test]
fn omp_gmm_over_the_limit_is_refused_and_version_space_offered() {
    let (code, out, err, took) =
        hpdc_limited(3, &["run", BIG, "--profile", "paper", "--learn-conditions"]);
    assert_eq!(code, 1, "input error exit: {err}");
    assert!(out.is_empty(), "nothing trained, nothing reported: {out}");
    assert!(err.contains("hpd::learner_memory"), "{err}");
    assert!(err.contains("omp-gmm condition learner"), "{err}");
    assert!(err.contains("4.1 MiB"), "the estimate: {err}");
    assert!(err.contains("3.0 MiB"), "the limit: {err}");
    assert!(
        err.contains("--condition-learner version-space"),
        "the learner that fits is offered: {err}"
    );
    // Refused up front: training this domain takes minutes.
    assert!(took < Duration::from_secs(30), "{took:?}");
}

#[test]
fn both_learners_over_the_limit_point_to_known_conditions() {
    for learner in ["omp-gmm", "version-space"] {
        let (code, _, err, _) = hpdc_limited(
            1,
            &[
                "run",
                BIG,
                "--learn-conditions",
                "--condition-learner",
                learner,
            ],
        );
        assert_eq!(code, 1, "{learner}: {err}");
        assert!(
            err.contains(&format!("{learner} condition learner")),
            "{err}"
        );
        assert!(err.contains("without --learn-conditions"), "{err}");
    }
}

#[test]
fn the_refusal_is_a_json_diagnostic_with_its_code() {
    let (code, out, err, _) = hpdc_limited(
        1,
        &["run", BIG, "--learn-conditions", "--message-format", "json"],
    );
    assert_eq!(code, 1, "{err}");
    let line = err
        .lines()
        .chain(out.lines())
        .find(|l| l.contains("learner_memory"))
        .unwrap_or_else(|| panic!("no diagnostic: {err}"));
    let v: serde_json::Value = serde_json::from_str(line).expect("one JSON object");
    assert_eq!(v["code"], "hpd::learner_memory");
    assert!(v["help"]
        .as_str()
        .is_some_and(|h| h.contains("HPDC_MEMORY_LIMIT")));
}

#[test]
fn a_domain_that_fits_trains_as_before() {
    // crafting: a few dozen variables, far under 1 MiB.
    let (code, out, err, _) = hpdc_limited(
        1,
        &["run", "examples/crafting.hpd", "--learn-conditions", "-q"],
    );
    assert!(code == 0 || code == 3, "ran to the end: {code} {err}");
    assert!(!err.contains("learner_memory"), "{err}");
    assert!(out.contains("training episodes"), "{out}");
}
