//! Export of learned skill libraries as canonical `.hpd`.
//!
//! Snapshots of libraries built by hand (learned and refined the way the
//! trainer does) and learned by the trainer on crafting at seed 0; that two
//! exports are byte-identical; that a failed write leaves nothing; that
//! every export passes the checker (`lower::load` with it as a `--skills`
//! library) and that export → import → export is the identity.

use crate::reference_domains;

use hpdc::export::{
    self, library_ast, library_source, relative_path, write_library, ExportOptions,
};
use hpdc::ir::{Condition, Cube, Domain, SkillId, State};
use hpdc::learn::refine::{refine, RefineCache};
use hpdc::library::{ConditionModel, ConditionSummary, KnownConditions, SkillLibrary};
use hpdc::sim::{rng_for, Rng64};
use std::path::{Path, PathBuf};

const DOMAIN_FILE: &str = "examples/crafting.hpd";
const EXPERT_FILE: &str = "examples/crafting-expert.hpd";

fn crafting() -> Domain {
    reference_domains::reference_domain("crafting", false)
}

/// Episodes of the crafting curriculum's first goals, with exploration
/// steps, learned and refined as the trainer does after each episode.
fn hand_made_library(d: &Domain, model: &dyn ConditionModel) -> SkillLibrary {
    let mut lib = SkillLibrary::from_domain(d);
    let mut rng = rng_for(0, 2);
    let episodes: [(&str, &[&str]); 4] = [
        ("stick", &["get_string", "get_wood", "make_stick"]),
        (
            "stone_pickaxe",
            &["get_wood", "get_stone", "make_stick", "make_stone_pickaxe"],
        ),
        (
            "coal",
            &[
                "get_stone",
                "get_wood",
                "make_stick",
                "make_stone_pickaxe",
                "get_coal",
            ],
        ),
        (
            "furnace_lit",
            &[
                "get_wood",
                "make_stick",
                "get_stone",
                "make_stone_pickaxe",
                "get_coal",
                "light_furnace",
            ],
        ),
    ];
    for (goal, steps) in episodes {
        let g = Cube::from_literals(d.num_vars(), [(d.var_id(goal).unwrap(), true)]);
        let ids: Vec<SkillId> = steps.iter().map(|s| d.skill_id(s).unwrap()).collect();
        lib.learn_trajectory(&d.start, &g, &ids, model, &mut rng);
        for c in lib.learned() {
            refine(&mut lib, c, d, model, &mut rng, &mut RefineCache::default());
        }
    }
    lib
}

fn opts() -> ExportOptions {
    ExportOptions {
        command: Some("hpdc run crafting.hpd --seed 0 --export FILE".into()),
        use_path: "crafting.hpd".into(),
        library_skills_from: None,
        settings: vec![
            ("profile".into(), "paper".into()),
            ("seed".into(), "0".into()),
        ],
        domain_fingerprint: Some("fnv1a64:0123456789abcdef".into()),
        stats: false,
    }
}

#[test]
fn hand_made_library_snapshot() {
    let d = crafting();
    let model = KnownConditions { domain: &d };
    let lib = hand_made_library(&d, &model);
    let text = library_source(&d, &lib, None, &opts());
    insta::assert_snapshot!(text);
    // Byte-identical across exports and across rebuilding the library.
    let again = library_source(&d, &hand_made_library(&d, &model), None, &opts());
    assert_eq!(text, again);
    // The AST is what the parser makes of the text, without errors, and
    // the text is already canonical: `hpdc fmt` leaves it as it is.
    let file = library_ast(&d, &lib, None, &opts());
    let parsed = hpdc::syntax::parse(&text);
    assert!(parsed.errors.is_empty(), "{:?}", parsed.errors);
    assert_eq!(file, parsed.file);
    assert_eq!(hpdc::format::print(&file), text);
    assert_eq!(hpdc::format::format_source(&text).unwrap(), text);
}

/// What a condition learner might believe after some training: right for
/// some skills, wrong (missing a literal) for one, nothing for another.
struct Learned<'d> {
    known: KnownConditions<'d>,
}

impl ConditionModel for Learned<'_> {
    fn condition(&self, skill: SkillId, s: &State, _rng: &mut Rng64) -> Cube {
        self.summary(skill)
            .condition
            .and_then(|c| c.closest_cube(s).cloned())
            .unwrap_or_else(|| Cube::empty(self.known.domain.num_vars()))
    }
    fn fails_in(&self, skill: SkillId, s: &State) -> bool {
        self.known.fails_in(skill, s)
    }
    fn is_ready(&self, skill: SkillId) -> bool {
        self.summary(skill).ready
    }
    fn observe(&mut self, _skill: SkillId, _s: &State, _success: bool) {}
    fn summary(&self, skill: SkillId) -> ConditionSummary {
        let d = self.known.domain;
        let name = d.skills[skill].name.as_str();
        let mut s = self.known.summary(skill);
        s.samples = 3 + skill;
        s.successes = 1 + skill / 2;
        match name {
            // Believed without `stick`: the true conditions contradict it.
            "make_stone_pickaxe" => {
                s.condition = Some(Condition::from_cube(Cube::from_literals(
                    d.num_vars(),
                    [(d.var_id("stone").unwrap(), true)],
                )));
            }
            "get_coal" => {
                s.condition = None;
                s.ready = false;
            }
            _ => {}
        }
        s
    }
}

#[test]
fn learned_conditions_snapshot() {
    let d = crafting();
    let model = Learned {
        known: KnownConditions { domain: &d },
    };
    let lib = hand_made_library(&d, &model);
    let text = library_source(&d, &lib, Some(&model), &opts());
    // The stone_pickaxe skill was refined believing make_stone_pickaxe needs
    // only stone, so its plan dropped the stick; the true conditions
    // contradict the `pre` that belief derives, which is kept as a note.
    assert!(
        text.contains("// believed pre: none\nskill achieve_stone_pickaxe {"),
        "{text}"
    );
    insta::assert_snapshot!(text);
    assert_eq!(text, library_source(&d, &lib, Some(&model), &opts()));
    assert!(hpdc::syntax::parse(&text).errors.is_empty());
    assert_eq!(hpdc::format::format_source(&text).unwrap(), text);
}

#[test]
fn names_are_unique_and_avoid_domain_names() {
    let mut d = crafting();
    // A skill already named like the export would name the stick skill.
    let necklace = d.skill_id("make_necklace").unwrap();
    d.skills[necklace].name = "achieve_stick".into();
    let model = KnownConditions { domain: &d };
    let mut lib = hand_made_library(&d, &model);
    // Two learned skills for the same effect.
    let stick = lib.learned()[0];
    let mut twin = lib.composites[stick].clone();
    twin.refined = None;
    lib.composites.push(twin);
    let key = lib.composites[stick].key.unwrap();
    let id = lib.composites.len() - 1;
    lib.push_under(key, hpdc::library::SkillRef::Composite(id));
    let text = library_source(&d, &lib, None, &opts());
    assert!(text.contains("skill achieve_stick_2 {"), "{text}");
    assert!(text.contains("skill achieve_stick_3 {"), "{text}");
    assert!(!text.contains("skill achieve_stick {"), "{text}");
}

#[test]
fn negative_and_multi_variable_names() {
    use hpdc::library::{CompositeSkill, Origin, SkillRef, Trajectory};
    let d = crafting();
    let n = d.num_vars();
    let mut lib = SkillLibrary::from_domain(&d);
    let lit = |v: &str, val: bool| (d.var_id(v).unwrap(), val);
    let prim = |s: &str| SkillRef::Primitive(d.skill_id(s).unwrap());
    let learned = |effect: Cube, steps: Vec<SkillRef>| CompositeSkill {
        name: None,
        effect,
        trajectories: vec![std::sync::Arc::new(Trajectory {
            steps,
            start: d.start.clone().into(),
        })],
        refined: None,
        origin: Origin::Learned,
        key: None,
    };
    // Outside the index, but used by an indexed skill's plan: named after
    // its whole effect.
    lib.composites.push(learned(
        Cube::from_literals(n, [lit("wood", true), lit("stick", true)]),
        vec![prim("get_wood"), prim("make_stick")],
    ));
    let both = lib.composites.len() - 1;
    let mut pick = learned(
        Cube::from_literals(n, [lit("stone_pickaxe", true)]),
        vec![
            prim("get_wood"),
            prim("make_stick"),
            prim("get_stone"),
            prim("make_stone_pickaxe"),
        ],
    );
    pick.refined = Some(vec![
        SkillRef::Composite(both),
        prim("get_stone"),
        prim("make_stone_pickaxe"),
    ]);
    lib.add_composite(pick);
    // A copy indexed under `!stick` whose plan does not end with `!stick`.
    lib.add_composite(learned(
        Cube::from_literals(n, [lit("stick", false)]),
        vec![prim("get_wood"), prim("make_stick")],
    ));
    // Clause keywords are padded; compare with single spaces.
    let text = library_source(&d, &lib, None, &opts())
        .lines()
        .map(|l| l.split_whitespace().collect::<Vec<_>>().join(" "))
        .collect::<Vec<_>>()
        .join("\n");
    let at = |s: &str| {
        text.find(s)
            .unwrap_or_else(|| panic!("no `{s}` in\n{text}"))
    };
    assert!(at("skill achieve_wood_and_stick {") < at("skill achieve_stone_pickaxe {"));
    assert!(
        text.contains("plan achieve_wood_and_stick, get_stone, make_stone_pickaxe"),
        "{text}"
    );
    // Named after what it is meant to achieve; no `effect` is stated that
    // its plan contradicts.
    at("skill achieve_not_stick {");
    assert!(!text.contains("effect !stick"), "{text}");
}

#[test]
fn relative_use_paths() {
    assert_eq!(
        relative_path(Path::new("out"), Path::new("examples/crafting.hpd")),
        "../examples/crafting.hpd"
    );
    assert_eq!(
        relative_path(Path::new(""), Path::new("examples/crafting.hpd")),
        "examples/crafting.hpd"
    );
    assert_eq!(
        relative_path(Path::new("examples"), Path::new("examples/crafting.hpd")),
        "crafting.hpd"
    );
    assert_eq!(
        relative_path(Path::new("/a/b/c"), Path::new("/a/d/e.hpd")),
        "../../d/e.hpd"
    );
    assert_eq!(
        relative_path(Path::new("./x/../y"), Path::new("y/./z.hpd")),
        "z.hpd"
    );
    let o = ExportOptions::new(
        Path::new("examples/crafting.hpd"),
        Path::new("libs/crafting-skills.hpd"),
        None,
    );
    assert_eq!(o.use_path, "../examples/crafting.hpd");
}

fn scratch_dir(name: &str) -> PathBuf {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR"))
        .join(format!("export-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

#[test]
fn failed_write_leaves_nothing() {
    let d = crafting();
    let model = KnownConditions { domain: &d };
    let lib = hand_made_library(&d, &model);
    let dir = scratch_dir("fail");
    let missing = dir.join("no-such-dir").join("lib.hpd");
    let err = write_library(&missing, &d, &lib, None, &opts()).unwrap_err();
    assert!(err.to_string().contains("no-such-dir"), "{err}");
    assert!(!dir.join("no-such-dir").exists());
    // A directory in the way: the rename fails, the temporary file goes.
    let blocked = dir.join("blocked.hpd");
    std::fs::create_dir(&blocked).unwrap();
    std::fs::write(blocked.join("keep"), "x").unwrap();
    assert!(write_library(&blocked, &d, &lib, None, &opts()).is_err());
    let left: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(left, vec![std::ffi::OsString::from("blocked.hpd")]);
    // A good write replaces an existing file whole.
    let ok = dir.join("lib.hpd");
    std::fs::write(&ok, "old").unwrap();
    write_library(&ok, &d, &lib, None, &opts()).unwrap();
    assert_eq!(
        std::fs::read_to_string(&ok).unwrap(),
        library_source(&d, &lib, None, &opts())
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// Export next to a copy of the domain file (with `--skills` libraries
/// from `skills`), check it, load it as a `--skills` library, import it and
/// export again: the same bytes.
fn round_trip(name: &str, skills: &[&str], lib_of: impl Fn(&Domain) -> SkillLibrary) -> String {
    let dir = scratch_dir(name);
    let domain_file = dir.join("crafting.hpd");
    std::fs::copy(DOMAIN_FILE, &domain_file).unwrap();
    let own = hpdc::lower::load(&domain_file, &[]).unwrap_or_else(|f| panic!("{f}"));
    let own_skills = own.domain.skills.len();
    let mut libraries = Vec::new();
    for s in skills {
        let copy = dir.join(Path::new(s).file_name().unwrap());
        std::fs::copy(s, &copy).unwrap();
        libraries.push(copy);
    }
    let loaded = hpdc::lower::load(&domain_file, &libraries).unwrap_or_else(|f| panic!("{f}"));
    let d = loaded.domain;
    let lib = lib_of(&d);
    let lib_file = dir.join("out").join("crafting-skills.hpd");
    std::fs::create_dir_all(lib_file.parent().unwrap()).unwrap();
    let mut o = ExportOptions::new(
        &domain_file,
        &lib_file,
        Some("hpdc run ../crafting.hpd --seed 0 --export FILE".into()),
    );
    assert_eq!(o.use_path, "../crafting.hpd");
    if !skills.is_empty() {
        o.library_skills_from = Some(own_skills);
    }
    write_library(&lib_file, &d, &lib, None, &o).unwrap();
    let first = std::fs::read_to_string(&lib_file).unwrap();
    // `hpdc check` on the library, and loading it with the domain.
    let checked = hpdc::lower::load(&lib_file, &[]);
    assert!(checked.is_ok(), "{}\n{first}", checked.unwrap_err());
    let with = hpdc::lower::load(&domain_file, std::slice::from_ref(&lib_file))
        .unwrap_or_else(|f| panic!("{f}\n{first}"));
    o.library_skills_from = Some(own_skills);
    let imported = SkillLibrary::from_domain(&with.domain);
    let second = library_source(&with.domain, &imported, None, &o);
    assert_eq!(first, second);
    let _ = std::fs::remove_dir_all(&dir);
    first
}

#[test]
fn hand_made_export_checks_and_round_trips() {
    round_trip("hand", &[], |d| {
        hand_made_library(d, &KnownConditions { domain: d })
    });
}

/// The library the trainer learns on crafting at seed 0 (the paper's
/// Table I), exported.
#[test]
fn trained_crafting_library() {
    let text = round_trip("trained", &[], |d| {
        let mut model = KnownConditions { domain: d };
        let cfg = hpdc::learn::curriculum::TrainConfig::known_conditions(0);
        let goal = d.goal.clone().unwrap();
        let out = hpdc::learn::curriculum::Trainer::for_model(&model)
            .run(
                d,
                SkillLibrary::from_domain(d),
                &mut model,
                &cfg,
                &goal,
                &mut |_| {},
            )
            .unwrap();
        out.library
    });
    insta::assert_snapshot!(text);
}

#[test]
fn export_error_has_help() {
    let err = export::write_atomically(Path::new("/nonexistent-dir-hpdc/x.hpd"), b"x").unwrap_err();
    assert!(!err.help().is_empty());
}

/// With learned conditions the export carries the beliefs; it passes
/// `hpdc check` (the binary), and importing it gives the primitives those
/// beliefs, which a re-export writes back (without the sample counts, which
/// the import does not carry).
#[test]
fn learned_conditions_export_checks_and_imports() {
    let dir = scratch_dir("beliefs");
    let domain_file = dir.join("crafting.hpd");
    std::fs::copy(DOMAIN_FILE, &domain_file).unwrap();
    let d = hpdc::lower::load(&domain_file, &[])
        .unwrap_or_else(|f| panic!("{f}"))
        .domain;
    let model = Learned {
        known: KnownConditions { domain: &d },
    };
    let lib = hand_made_library(&d, &model);
    let lib_file = dir.join("crafting-skills.hpd");
    let o = ExportOptions::new(&domain_file, &lib_file, None);
    write_library(&lib_file, &d, &lib, Some(&model), &o).unwrap();
    let first = std::fs::read_to_string(&lib_file).unwrap();
    let status = crate::bin::command()
        .arg("check")
        .arg(&lib_file)
        .output()
        .unwrap();
    assert!(
        status.status.success(),
        "{}\n{}",
        String::from_utf8_lossy(&status.stderr),
        first
    );
    let with = hpdc::lower::load(&domain_file, std::slice::from_ref(&lib_file))
        .unwrap_or_else(|f| panic!("{f}"));
    let pick = with.domain.skill_id("make_stone_pickaxe").unwrap();
    let belief = with.domain.skills[pick]
        .as_primitive()
        .unwrap()
        .belief
        .clone();
    assert_eq!(
        belief.map(|b| with.domain.condition_to_string(&b)),
        Some("stone".to_string())
    );
    let mut o2 = o.clone();
    o2.library_skills_from = Some(d.skills.len());
    let second = library_source(
        &with.domain,
        &SkillLibrary::from_domain(&with.domain),
        None,
        &o2,
    );
    let beliefs = |t: &str| -> Vec<String> {
        t.lines()
            .filter(|l| l.trim_start().starts_with("pre ") && l.contains(':'))
            .map(str::to_string)
            .collect()
    };
    assert_eq!(beliefs(&first), beliefs(&second));
    let _ = std::fs::remove_dir_all(&dir);
}

fn trained(d: &Domain) -> SkillLibrary {
    let mut model = KnownConditions { domain: d };
    let cfg = hpdc::learn::curriculum::TrainConfig::known_conditions(0);
    let goal = d.goal.clone().unwrap();
    hpdc::learn::curriculum::Trainer::for_model(&model)
        .run(
            d,
            SkillLibrary::from_domain(d),
            &mut model,
            &cfg,
            &goal,
            &mut |_| {},
        )
        .unwrap()
        .library
}

/// Trained with the expert library given (`--skills crafting-expert.hpd`):
/// the export holds the expert skills again (so it stands alone) and the
/// skills learned on top of them, which refer to them by name.
#[test]
fn trained_with_expert_library() {
    let text = round_trip("expert", &[EXPERT_FILE], trained);
    for expert in [
        "make_stick_kit",
        "make_stone_pickaxe_kit",
        "light_furnace_kit",
    ] {
        assert!(text.contains(&format!("skill {expert} {{")), "{text}");
    }
    insta::assert_snapshot!(text);
}

#[test]
fn unwritable_use_path_is_an_error() {
    let d = crafting();
    let lib = SkillLibrary::from_domain(&d);
    let dir = scratch_dir("quote");
    let o = ExportOptions {
        use_path: "a\"b.hpd".into(),
        ..ExportOptions::default()
    };
    let path = dir.join("lib.hpd");
    let err = write_library(&path, &d, &lib, None, &o).unwrap_err();
    assert!(err.to_string().contains("a\"b.hpd"), "{err}");
    assert!(!path.exists());
    let _ = std::fs::remove_dir_all(&dir);
}
