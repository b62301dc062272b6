//! Stage `diff`: the semantic difference of two skill libraries (or two
//! domains), for `hpdc diff OLD NEW` and git's diff driver.
//!
//! What it is for: telling a reviewer what was learned differently and
//! nothing else — skills added, removed, renamed (the same flattened plan
//! and effect under a new name) and changed (plan, derived condition,
//! effect, side effects; a primitive's `pre`, effect, `fail`), beliefs
//! changed (old → new condition), variables added or removed, and the
//! domain's fingerprint changed. Everything is read from the lowered IR,
//! whose derived conditions and effects the checker computed with
//! `ir::compose`: no rule is implemented here a second time. Layout,
//! comments, order and run statistics are not semantic and never show.
//!
//! What it must never do: print (rendering is `diff::render`, output the
//! command line's), depend on hash order, or call two files different
//! when only their text differs.

pub mod render;

use crate::ir::Domain;
use serde::Serialize;
use std::collections::{BTreeMap, BTreeSet};

/// One side of a diff: a loaded file and the domain it stands for.
#[derive(Debug)]
pub struct Side {
    pub name: String,
    pub domain: Domain,
    /// The fingerprint of the domain the file is about: the one its
    /// export header records (what it was learned on), else that of the
    /// file it `use`s, else its own (a domain).
    pub fingerprint: String,
}

impl Side {
    /// `root` is the file's text; `used` that of the file its first `use`
    /// names, if any.
    pub fn new(name: &str, domain: Domain, root: &str, used: Option<&str>) -> Side {
        let parsed = crate::syntax::parse(root);
        let fingerprint = crate::format::recorded_fingerprint(&parsed.file.comments)
            .map(|(f, _)| f)
            .or_else(|| used.map(|u| crate::format::fingerprint(&crate::syntax::parse(u).file)))
            .unwrap_or_else(|| crate::format::fingerprint(&parsed.file));
        Side {
            name: name.to_string(),
            domain,
            fingerprint,
        }
    }
}

/// A value before and after.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct Change {
    pub old: String,
    pub new: String,
}

/// One changed property of a skill present on both sides.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct Field {
    /// `plan`, `pre` (a composite's derived condition, a primitive's
    /// stated one), `effect`, `side effects`, `fail`, `kind`.
    pub what: String,
    pub old: String,
    pub new: String,
}

/// A skill as the diff shows an added or removed one.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct SkillView {
    pub name: String,
    /// `primitive` or `composite`.
    pub kind: &'static str,
    /// The plan by name (composites).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub plan: Option<String>,
    pub pre: String,
    pub effect: String,
}

#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct Renamed {
    pub old: String,
    pub new: String,
}

#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct Changed {
    pub skill: String,
    pub changes: Vec<Field>,
}

#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct Belief {
    pub skill: String,
    pub old: String,
    pub new: String,
}

/// Everything semantic that differs, each list by name.
#[derive(Debug, Clone, PartialEq, Eq, Default, Serialize)]
pub struct Report {
    pub old: String,
    pub new: String,
    /// The domain's fingerprint, when it changed.
    pub domain: Option<Change>,
    pub variables_added: Vec<String>,
    pub variables_removed: Vec<String>,
    pub added: Vec<SkillView>,
    pub removed: Vec<SkillView>,
    pub renamed: Vec<Renamed>,
    pub changed: Vec<Changed>,
    pub beliefs: Vec<Belief>,
}

impl Report {
    /// Whether anything semantic changed (`hpdc diff` exits 1 then).
    pub fn has_changes(&self) -> bool {
        self.domain.is_some()
            || !self.variables_added.is_empty()
            || !self.variables_removed.is_empty()
            || !self.added.is_empty()
            || !self.removed.is_empty()
            || !self.renamed.is_empty()
            || !self.changed.is_empty()
            || !self.beliefs.is_empty()
    }
}

/// What the diff compares of one skill, as `.hpd` text.
#[derive(Debug, Clone, PartialEq, Eq)]
struct Facts {
    composite: bool,
    /// Plan by name (composites).
    plan: Vec<String>,
    /// A composite's derived condition; a primitive's stated `pre`.
    pre: String,
    effect: String,
    side_effects: String,
    fail: String,
    /// A primitive's belief (`use` block), `none stated` without one.
    belief: Option<String>,
    /// The flattened plan (primitive names), what a rename keeps.
    flat: Vec<String>,
}

fn facts(d: &Domain) -> BTreeMap<String, Facts> {
    let mut flat_memo: BTreeMap<usize, Vec<String>> = BTreeMap::new();
    fn flatten(
        d: &Domain,
        k: usize,
        memo: &mut BTreeMap<usize, Vec<String>>,
        depth: usize,
    ) -> Vec<String> {
        if let Some(f) = memo.get(&k) {
            return f.clone();
        }
        let out = match d.skills[k].as_composite() {
            // Lowering refuses cycles; the depth bound is for safety only.
            Some(c) if depth < 64 => c
                .plan
                .iter()
                .flat_map(|&p| flatten(d, p, memo, depth + 1))
                .collect(),
            _ => vec![d.skills[k].name.clone()],
        };
        memo.insert(k, out.clone());
        out
    }
    let effect = |e: &crate::ir::Effect| {
        let t = d.effect_to_string(e);
        if t.is_empty() {
            "none".to_string()
        } else {
            t
        }
    };
    let mut out = BTreeMap::new();
    for (k, s) in d.skills.iter().enumerate() {
        let f = match (s.as_primitive(), s.as_composite()) {
            (Some(p), _) => Facts {
                composite: false,
                plan: Vec::new(),
                pre: match &p.pre {
                    crate::ir::Precondition::Known(c) => d.condition_to_string(c),
                    crate::ir::Precondition::Unknown => "?".to_string(),
                },
                effect: effect(&p.effect),
                side_effects: "none".to_string(),
                fail: format!("{}", p.fail),
                belief: p.belief.as_ref().map(|b| d.condition_to_string(b)),
                flat: vec![s.name.clone()],
            },
            (None, Some(c)) => Facts {
                composite: true,
                plan: c.plan.iter().map(|&p| d.skills[p].name.clone()).collect(),
                pre: d.cube_to_string(&c.derived_pre),
                effect: match &c.stated_effect {
                    Some(e) => effect(e),
                    None => effect(&c.derived_effect),
                },
                side_effects: effect(&c.side_effects),
                fail: "0".to_string(),
                belief: None,
                flat: flatten(d, k, &mut flat_memo, 0),
            },
            (None, None) => continue,
        };
        out.insert(s.name.clone(), f);
    }
    out
}

fn view(name: &str, f: &Facts) -> SkillView {
    SkillView {
        name: name.to_string(),
        kind: if f.composite {
            "composite"
        } else {
            "primitive"
        },
        plan: f.composite.then(|| f.plan.join(", ")),
        pre: f.pre.clone(),
        effect: f.effect.clone(),
    }
}

/// The semantic difference from `old` to `new`.
pub fn diff(old: &Side, new: &Side) -> Report {
    let mut r = Report {
        old: old.name.clone(),
        new: new.name.clone(),
        ..Report::default()
    };
    if old.fingerprint != new.fingerprint {
        r.domain = Some(Change {
            old: old.fingerprint.clone(),
            new: new.fingerprint.clone(),
        });
    }
    let ov: BTreeSet<&String> = old.domain.vars.iter().collect();
    let nv: BTreeSet<&String> = new.domain.vars.iter().collect();
    r.variables_added = nv.difference(&ov).map(|s| s.to_string()).collect();
    r.variables_removed = ov.difference(&nv).map(|s| s.to_string()).collect();

    let of = facts(&old.domain);
    let nf = facts(&new.domain);
    let gone: Vec<&String> = of.keys().filter(|k| !nf.contains_key(*k)).collect();
    let came: Vec<&String> = nf.keys().filter(|k| !of.contains_key(*k)).collect();
    // Renames: a composite that left and one that came with the same
    // flattened plan and effect, paired in name order.
    let mut renamed: BTreeMap<String, String> = BTreeMap::new();
    let mut taken: BTreeSet<&String> = BTreeSet::new();
    for g in &gone {
        let fo = &of[*g];
        if !fo.composite {
            continue;
        }
        if let Some(c) = came.iter().find(|c| {
            !taken.contains(**c)
                && nf[**c].composite
                && nf[**c].flat == fo.flat
                && nf[**c].effect == fo.effect
        }) {
            taken.insert(c);
            renamed.insert((*g).clone(), (*c).clone());
        }
    }
    for g in &gone {
        if !renamed.contains_key(*g) {
            r.removed.push(view(g, &of[*g]));
        }
    }
    for c in &came {
        if !taken.contains(*c) {
            r.added.push(view(c, &nf[*c]));
        }
    }
    r.renamed = renamed
        .iter()
        .map(|(o, n)| Renamed {
            old: o.clone(),
            new: n.clone(),
        })
        .collect();

    // Skills on both sides (a renamed one compared under its new name).
    let pairs = of
        .iter()
        .filter_map(|(name, fo)| {
            let to = renamed.get(name).unwrap_or(name);
            nf.get(to).map(|fnew| (to.clone(), (fo, fnew)))
        })
        .collect::<BTreeMap<String, (&Facts, &Facts)>>();
    for (name, (fo, fnew)) in &pairs {
        let mut changes = Vec::new();
        let mut push = |what: &str, a: &str, b: &str| {
            if a != b {
                changes.push(Field {
                    what: what.to_string(),
                    old: a.to_string(),
                    new: b.to_string(),
                });
            }
        };
        if fo.composite != fnew.composite {
            let kind = |c: bool| if c { "composite" } else { "primitive" };
            push("kind", kind(fo.composite), kind(fnew.composite));
        }
        // Plans compared through renames: a step renamed is the same step.
        let old_plan: Vec<&String> = fo
            .plan
            .iter()
            .map(|p| renamed.get(p).unwrap_or(p))
            .collect();
        let old_plan: Vec<String> = old_plan.into_iter().cloned().collect();
        push("plan", &old_plan.join(", "), &fnew.plan.join(", "));
        push("pre", &fo.pre, &fnew.pre);
        push("effect", &fo.effect, &fnew.effect);
        push("side effects", &fo.side_effects, &fnew.side_effects);
        push("fail", &fo.fail, &fnew.fail);
        if !changes.is_empty() {
            r.changed.push(Changed {
                skill: name.clone(),
                changes,
            });
        }
        if !fo.composite && !fnew.composite && fo.belief != fnew.belief {
            let text =
                |b: &Option<String>| b.clone().unwrap_or_else(|| "(none stated)".to_string());
            r.beliefs.push(Belief {
                skill: name.clone(),
                old: text(&fo.belief),
                new: text(&fnew.belief),
            });
        }
    }
    r
}
