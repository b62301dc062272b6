//! `hpdc plan`, `hpdc explain` and `hpdc graph` on the shipped examples:
//! insta snapshots of their output (run through the binary), and the plan
//! validator on what `plan` prints.

use crate::bin::hpdc;
use std::path::PathBuf;

#[test]
fn plan_snapshots() {
    for (name, args) in [
        (
            "crafting_expert",
            vec![
                "plan",
                "--profile",
                "paper",
                "examples/crafting.hpd",
                "--skills",
                "examples/crafting-expert.hpd",
            ],
        ),
        (
            "baking_expert",
            vec![
                "plan",
                "--profile",
                "paper",
                "examples/baking.hpd",
                "--skills",
                "examples/baking-expert.hpd",
            ],
        ),
        (
            "drawer",
            vec!["plan", "--profile", "paper", "examples/drawer.hpd"],
        ),
        (
            "crafting_flat",
            vec![
                "plan",
                "--profile",
                "paper",
                "examples/crafting.hpd",
                "--rec-max",
                "100",
            ],
        ),
        (
            "crafting_stone_pickaxe",
            vec![
                "plan",
                "--profile",
                "paper",
                "examples/crafting.hpd",
                "--goal",
                "stone_pickaxe",
            ],
        ),
        // The default profile plans with the complete search: the plan
        // `run` follows with known conditions, one flat level.
        ("crafting_search", vec!["plan", "examples/crafting.hpd"]),
        ("drawer_search", vec!["plan", "examples/drawer.hpd"]),
        // "1 step", not "1 steps".
        ("one_step", vec!["plan", "tests/fixtures/explain/swap.hpd"]),
    ] {
        let (code, out, err) = hpdc(&args);
        assert_eq!(code, 0, "{name}: {err}");
        assert!(out.contains("The goal is reached"), "{name}: {out}");
        insta::assert_snapshot!(format!("plan_{name}"), out);
    }
}

#[test]
fn plan_prints_the_optimal_flattened_plan_with_expert_skills() {
    for (name, optimal) in [("crafting", 13), ("baking", 24)] {
        let file = format!("examples/{name}.hpd");
        let lib = format!("examples/{name}-expert.hpd");
        let (_, out, _) = hpdc(&["plan", &file, "--skills", &lib]);
        assert!(
            out.contains(&format!("Flattened plan ({optimal} steps)")),
            "{out}"
        );
        assert!(!out.contains("fails"), "{out}");
        // Replay the printed flattened plan with the validator.
        let loaded = hpdc::lower::load(&PathBuf::from(env!("CARGO_MANIFEST_DIR")).join(&file), &[])
            .expect("loads");
        let d = loaded.domain;
        let steps: Vec<usize> = out
            .lines()
            .skip_while(|l| !l.starts_with("Flattened plan"))
            .skip(1)
            .take_while(|l| !l.trim().is_empty())
            .filter_map(|l| l.split_once(". ").and_then(|(_, s)| d.skill_id(s.trim())))
            .collect();
        assert_eq!(steps.len(), optimal);
        let goal = d.goal.clone().expect("goal");
        assert!(hpdc::testing::validate_plan(&d, &d.start, &steps, &goal).is_valid());
    }
}

#[test]
fn explain_snapshots() {
    for (name, file, goal) in [
        (
            "crafting_stone_pickaxe",
            "examples/crafting.hpd",
            "stone_pickaxe",
        ),
        ("crafting_necklace", "examples/crafting.hpd", "necklace"),
        ("baking", "examples/baking.hpd", "sultana_cookies"),
        (
            "drawer",
            "examples/drawer.hpd",
            "drawer_closed & !drawer_open",
        ),
        ("random_any", "examples/random100-any.hpd", "v20"),
        // The outsider's audit: the delete-relaxed order is said to be one
        // when a step undoes what a later one needs, and one skill that
        // achieves two goal literals is listed once.
        (
            "undo_oven",
            "tests/fixtures/explain/oven.hpd",
            "cookies_baked & !oven_door_open",
        ),
        (
            "undo_lamp",
            "tests/fixtures/explain/lamp.hpd",
            "room_lit & !lamp_on",
        ),
        (
            "one_skill_two_literals",
            "tests/fixtures/explain/swap.hpd",
            "a & !b",
        ),
    ] {
        let (code, out, err) = hpdc(&["explain", file, goal]);
        assert_eq!(code, 0, "{name}: {err}");
        insta::assert_snapshot!(format!("explain_{name}"), out);
    }
    let (code, _, err) = hpdc(&["explain", "examples/crafting.hpd", "unobtainium"]);
    assert_eq!(code, 1);
    assert!(err.contains("undefined variable"), "{err}");
}

#[test]
fn graph_snapshots_and_determinism() {
    for (name, args) in [
        ("crafting", vec!["graph", "examples/crafting.hpd"]),
        ("drawer", vec!["graph", "examples/drawer.hpd"]),
        (
            "crafting_expert",
            vec![
                "graph",
                "examples/crafting.hpd",
                "--skills",
                "examples/crafting-expert.hpd",
            ],
        ),
    ] {
        let (code, out, err) = hpdc(&args);
        assert_eq!(code, 0, "{name}: {err}");
        assert!(out.starts_with("digraph"));
        let (_, again, _) = hpdc(&args);
        assert_eq!(out, again);
        insta::assert_snapshot!(format!("graph_{name}"), out);
    }
    let (_, out, _) = hpdc(&[
        "graph",
        "examples/crafting.hpd",
        "--skills",
        "examples/crafting-expert.hpd",
    ]);
    assert!(out.contains("subgraph \"cluster_make_stick_kit\""));
    // Each plan step is joined to the skill it uses (a primitive, or a
    // composite's box), and a legend says what shapes and edges mean.
    assert!(out.contains("\"make_stick_kit/1\" -> \"get_wood\" [style=dashed"));
    assert!(out.contains("\"make_stone_pickaxe_kit/1\" -> \"make_stick_kit\" [style=dashed"));
    assert!(out.contains("subgraph \"cluster_legend\""));
    let (_, plain, _) = hpdc(&["graph", "examples/crafting.hpd"]);
    assert!(!plain.contains("legend"), "no composites, no legend");
    // Curriculum goals in bold; an edge per condition literal.
    assert!(
        out.contains("\"make_stick\" [label=\"make_stick\", style=bold]"),
        "{out}"
    );
    assert!(
        out.contains("\"get_wood\" -> \"make_stick\" [label=\"wood\"]"),
        "{out}"
    );
}

#[test]
fn help_has_examples() {
    for cmd in ["plan", "run", "explain", "graph"] {
        let (code, out, _) = hpdc(&[cmd, "--help"]);
        assert_eq!(code, 0);
        assert!(out.contains("Examples:"), "{cmd}: {out}");
    }
}
