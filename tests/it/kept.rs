//! `kept` in `run --json`: what a run holds at its end, which the memory
//! report sets against peak memory (issue #21). Each figure is checked
//! against a count made independently of the learner: the interaction log
//! (`--log`) for the condition learner's samples, the exported library
//! and the learned skills for the library's trajectories.

use crate::bin::{output, text};
use std::collections::BTreeSet;

fn run_json(args: &[&str]) -> serde_json::Value {
    let o = output(args);
    assert!(o.status.success(), "{args:?}: {}", text(&o.stderr));
    serde_json::from_slice(&o.stdout).expect("json")
}

#[test]
fn condition_samples_are_the_distinct_steps_of_the_interaction_log() {
    let dir = tempfile::tempdir().expect("tempdir");
    for (file, learner) in [
        ("examples/crafting.hpd", "version-space"),
        ("examples/drawer.hpd", "omp-gmm"),
    ] {
        let log = dir.path().join(format!("{learner}.jsonl"));
        let log_s = log.to_string_lossy().to_string();
        let v = run_json(&[
            "run",
            file,
            "--learn-conditions",
            "--condition-learner",
            learner,
            "--seed",
            "3",
            "--log",
            &log_s,
            "--json",
        ]);
        // Every executed step, training and test, is one sample: the
        // learner keeps each (skill, start state, outcome) once.
        let mut distinct = BTreeSet::new();
        let mut steps = 0;
        for line in std::fs::read_to_string(&log).expect("log").lines() {
            let d: serde_json::Value = serde_json::from_str(line).expect("a JSON line");
            if d["kind"] != "step" {
                continue;
            }
            steps += 1;
            let mut before: Vec<String> = d["before"]
                .as_array()
                .expect("before")
                .iter()
                .map(|x| x.as_str().expect("a name").to_string())
                .collect();
            before.sort();
            distinct.insert((
                d["skill"].as_str().expect("skill").to_string(),
                before,
                d["success"].as_bool().expect("success"),
            ));
        }
        let kept = &v["kept"];
        assert_eq!(
            kept["condition_samples"].as_u64(),
            Some(distinct.len() as u64),
            "{file} {learner}: {kept} against {} distinct of {steps} logged steps",
            distinct.len()
        );
        assert!(distinct.len() < steps, "{file}: some step repeats");
    }
}

#[test]
fn known_conditions_keep_no_samples_and_the_library_holds_its_trajectories() {
    let v = run_json(&["run", "examples/baking.hpd", "--seed", "1", "--json"]);
    let kept = &v["kept"];
    assert!(kept.get("condition_samples").is_none(), "{kept}");
    let trajectories = kept["trajectories"].as_u64().expect("trajectories");
    let steps = kept["library_steps"].as_u64().expect("library_steps");
    // Every learned skill was learned from a trajectory of at least one
    // step, and the steps held are at least one per trajectory.
    let learned = v["learned_skills"].as_u64().expect("learned_skills");
    assert!(learned > 0 && trajectories > 0, "{v}");
    assert!(steps >= trajectories, "{kept}");
    // The library keeps no more trajectories than training had episodes.
    let episodes = v["train_episodes"].as_u64().expect("train_episodes");
    assert!(trajectories <= episodes, "{kept} with {episodes} episodes");
}
