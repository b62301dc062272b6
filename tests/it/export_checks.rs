//! Every export passes `hpdc check`: a property over generated domains and
//! skill libraries. Small domains (a few variables, primitives with
//! negative effects and disjunctive conditions, noise), optionally with a
//! `--skills` library of random composites, are trained on with known and
//! with learned conditions, exported, and the export is checked (as
//! `hpdc check LIB` does: the library with the domain it uses). Before the
//! derivation core, 46 of 119 such exports failed: composites whose plans
//! cannot run passed the checker, export wrote their derived `pre`, and
//! the checker then rejected the library.

use hpdc::export::{write_library, ExportOptions};
use hpdc::learn::conditions::{new_learner, LearnerKind, LearnerParams};
use hpdc::learn::curriculum::{TrainConfig, Trainer};
use hpdc::library::{ConditionModel, KnownConditions, SkillLibrary};
use proptest::prelude::*;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};

/// A literal over variable `v0..` as source text.
fn lit(v: usize, value: bool) -> String {
    if value {
        format!("v{v}")
    } else {
        format!("!v{v}")
    }
}

/// A conjunction of distinct variables' literals (`none` when empty).
fn conj(lits: &[(usize, bool)]) -> String {
    let mut seen = Vec::new();
    let parts: Vec<String> = lits
        .iter()
        .filter(|(v, _)| {
            let new = !seen.contains(v);
            seen.push(*v);
            new
        })
        .map(|&(v, x)| lit(v, x))
        .collect();
    parts.join(" & ")
}

#[derive(Debug, Clone)]
struct Prim {
    pre: Vec<(usize, bool)>,
    alternative: Option<(usize, bool)>,
    effect: Vec<(usize, bool)>,
}

#[derive(Debug, Clone)]
struct Case {
    vars: usize,
    prims: Vec<Prim>,
    /// Plans of the `--skills` library's composites (primitive indices).
    library: Vec<Vec<usize>>,
    goals: Vec<Vec<(usize, bool)>>,
    seed: u64,
}

impl Case {
    fn domain_text(&self) -> String {
        let vars: Vec<String> = (0..self.vars).map(|v| format!("v{v}")).collect();
        let mut out = format!("domain d\nstate {{ {} }}\n", vars.join(", "));
        for (i, p) in self.prims.iter().enumerate() {
            let mut pre = conj(&p.pre);
            if let (false, Some((v, x))) = (pre.is_empty(), p.alternative) {
                pre = format!("{pre} | {}", lit(v, x));
            }
            let pre = if pre.is_empty() {
                String::new()
            } else {
                format!("pre {pre} ")
            };
            let effect = conj(&p.effect).replace(" & ", ", ");
            out.push_str(&format!("skill p{i} {{ {pre}effect {effect} }}\n"));
        }
        let goals: Vec<String> = self.goals.iter().map(|g| conj(g)).collect();
        out.push_str(&format!("curriculum {{ {} }}\n", goals.join(", ")));
        out.push_str(&format!("goal {}\n", goals[goals.len() - 1]));
        out.push_str("noise flip 0.1\n");
        out
    }

    fn library_text(&self) -> String {
        let mut out = "domain d\nuse \"d.hpd\"\n".to_string();
        for (i, plan) in self.library.iter().enumerate() {
            let steps: Vec<String> = plan.iter().map(|k| format!("p{k}")).collect();
            out.push_str(&format!("skill l{i} {{ plan {} }}\n", steps.join(", ")));
        }
        out
    }
}

fn case() -> impl Strategy<Value = Case> {
    (3usize..7).prop_flat_map(|vars| {
        let literal = (0..vars, any::<bool>());
        let prim = (
            proptest::collection::vec(literal.clone(), 0..3),
            proptest::option::weighted(0.3, literal.clone()),
            proptest::collection::vec(literal.clone(), 1..3),
        )
            .prop_map(|(pre, alternative, effect)| Prim {
                pre,
                alternative,
                effect,
            });
        (3usize..8).prop_flat_map(move |n| {
            let literal = (0..vars, any::<bool>());
            (
                proptest::collection::vec(prim.clone(), n),
                proptest::collection::vec(proptest::collection::vec(0..n, 2..4), 0..4),
                proptest::collection::vec(proptest::collection::vec(literal, 1..3), 1..4),
                any::<u64>(),
            )
                .prop_map(move |(prims, library, goals, seed)| Case {
                    vars,
                    prims,
                    library,
                    goals,
                    seed: seed % 1000,
                })
        })
    })
}

static DIRS: AtomicUsize = AtomicUsize::new(0);

fn scratch() -> PathBuf {
    let n = DIRS.fetch_add(1, Ordering::Relaxed);
    let dir = std::env::temp_dir().join(format!("hpdc-export-checks-{}-{n}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// Train on `domain_file` (with `libraries`), export next to it, and
/// check the export; `Err` with what the checker said.
fn export_checks(
    domain_file: &Path,
    libraries: &[PathBuf],
    seed: u64,
    learn_conditions: bool,
) -> Result<(), String> {
    let own = hpdc::lower::load(domain_file, &[]).map_err(|f| f.to_string())?;
    let d = hpdc::lower::load(domain_file, libraries)
        .map_err(|f| f.to_string())?
        .domain;
    let goal = d.goal.clone().unwrap();
    let mut known = KnownConditions { domain: &d };
    let mut learner;
    let model: &mut dyn ConditionModel = if learn_conditions {
        let params = LearnerParams {
            seed,
            ..LearnerParams::default()
        };
        learner = new_learner(LearnerKind::OmpGmm, &d, &params);
        learner.as_mut()
    } else {
        &mut known
    };
    let cfg = match learn_conditions {
        true => TrainConfig::learning_conditions(seed),
        false => TrainConfig::known_conditions(seed),
    };
    let out = Trainer::for_model(&*model)
        .run(
            &d,
            SkillLibrary::from_domain(&d),
            model,
            &cfg,
            &goal,
            &mut |_| {},
        )
        .map_err(|e| e.to_string())?;
    let lib_file = domain_file.with_file_name("lib.hpd");
    let mut opts = ExportOptions::new(domain_file, &lib_file, None);
    if !libraries.is_empty() {
        opts.library_skills_from = Some(own.domain.skills.len());
    }
    let conds: Option<&dyn ConditionModel> = learn_conditions.then_some(&*model);
    write_library(&lib_file, &d, &out.library, conds, &opts).map_err(|e| e.to_string())?;
    let text = std::fs::read_to_string(&lib_file).unwrap();
    hpdc::lower::load(&lib_file, &[])
        .map(|_| ())
        .map_err(|f| format!("{}\n--- export:\n{text}", f.render_plain()))
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    #[test]
    fn every_export_passes_check(c in case()) {
        let dir = scratch();
        let domain_file = dir.join("d.hpd");
        std::fs::write(&domain_file, c.domain_text()).unwrap();
        // Only domains the checker accepts are trained on (a generated
        // goal may be unreachable, an effect contradictory).
        if hpdc::lower::load(&domain_file, &[]).is_ok() {
            let library_file = dir.join("lib0.hpd");
            std::fs::write(&library_file, c.library_text()).unwrap();
            let mut variants: Vec<Vec<PathBuf>> = vec![Vec::new()];
            if !c.library.is_empty()
                && hpdc::lower::load(&domain_file, std::slice::from_ref(&library_file)).is_ok()
            {
                variants.push(vec![library_file]);
            }
            for libraries in &variants {
                for learn in [false, true] {
                    let r = export_checks(&domain_file, libraries, c.seed, learn);
                    prop_assert!(
                        r.is_ok(),
                        "learn conditions: {learn}, libraries: {libraries:?}\n--- domain:\n{}\n--- library:\n{}\n{}",
                        c.domain_text(),
                        c.library_text(),
                        r.unwrap_err()
                    );
                }
            }
        }
        let _ = std::fs::remove_dir_all(&dir);
    }
}

/// The generator is not vacuous: over fixed seeds, most cases train, and
/// `--skills` libraries with plans that cannot run are rejected by the
/// checker rather than exported.
#[test]
fn generated_cases_train_and_blocked_libraries_are_rejected() {
    use proptest::strategy::ValueTree;
    use proptest::test_runner::{Config, TestRunner};
    let mut runner = TestRunner::new_with_rng(
        Config::default(),
        proptest::test_runner::TestRng::deterministic_rng(
            proptest::test_runner::RngAlgorithm::ChaCha,
        ),
    );
    let (mut valid, mut blocked) = (0, 0);
    for _ in 0..60 {
        let c = case().new_tree(&mut runner).unwrap().current();
        let dir = scratch();
        let domain_file = dir.join("d.hpd");
        std::fs::write(&domain_file, c.domain_text()).unwrap();
        if hpdc::lower::load(&domain_file, &[]).is_ok() {
            valid += 1;
            let library_file = dir.join("lib0.hpd");
            std::fs::write(&library_file, c.library_text()).unwrap();
            if let Err(f) = hpdc::lower::load(&domain_file, &[library_file]) {
                blocked += usize::from(f.render_plain().contains("hpd::plan_cannot_run"));
            }
        }
        let _ = std::fs::remove_dir_all(&dir);
    }
    assert!(valid >= 20, "only {valid} of 60 generated domains check");
    assert!(
        blocked >= 3,
        "only {blocked} libraries with plans that cannot run"
    );
}
