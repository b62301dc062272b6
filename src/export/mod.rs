//! Stage `export`: a learned skill library → canonical `.hpd` source.
//!
//! What it is for: writing what a run learned — its learned skills, and
//! with learned conditions what the agent believes about each primitive —
//! as a `.hpd` skill library that `hpdc check` accepts, `--skills` reads
//! back, and code review can diff. The file `use`s the domain it was
//! learned on (path relative to the library's own directory), declares the
//! same `domain` name (the library convention), and holds one composite
//! skill per learned skill in the index: its intended effect, the `pre` its
//! plan derives, and its plan by name. The file is canonical
//! (`export::names`): skills after the skills they use, then by name;
//! names say what a skill achieves (`achieve_stone_pickaxe`); beliefs in
//! declaration order; no run-to-run statistics unless asked
//! (`--export-stats`). The header (`export::header`) says where the
//! library came from: hpdc's version, the domain's path and fingerprint,
//! the command that regenerates it and every effective setting.
//!
//! What it must never do: depend on hash order, time or addresses (same
//! input and seed, byte-identical file), leave a partial file behind (it
//! writes a temporary file in the same directory and renames it), or
//! write a file `hpdc check` would reject.

mod checked;
mod header;
mod names;

use crate::ir::{Condition, Cube, Domain, SkillId, State};
use crate::library::facts::SkillFacts;
use crate::library::{CompositeId, ConditionModel, Origin, SkillLibrary, SkillRef};
use crate::syntax::{self, ast};
use checked::{ensures, exported_as_learned, CheckerView};
use std::collections::{BTreeMap, BTreeSet};
use std::fmt::Write as _;
use std::path::{Component, Path};

/// What the exported file says about where it came from.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct ExportOptions {
    /// The command that regenerates the file, run in the library's folder,
    /// for the header comment (`hpdc run ../examples/crafting.hpd --seed 0
    /// --export FILE`, FILE standing for this file): it must not name the output path, so that
    /// the same run exported to two places gives the same file.
    pub command: Option<String>,
    /// The `use` path of the domain file, relative to the library's
    /// directory, with `/` separators ([`relative_path`] computes it).
    pub use_path: String,
    /// Skills with this id and above came from `--skills` libraries (the
    /// loader puts them last); their composites are exported again beside
    /// the learned ones, so export → import → export is the identity.
    /// `None`: every skill of the domain is the domain's own.
    pub library_skills_from: Option<SkillId>,
    /// The profile and every effective setting of the run, in the order
    /// given, for the header (`("seed", "5")`).
    pub settings: Vec<(String, String)>,
    /// [`crate::format::fingerprint`] of the domain file, for the header;
    /// `hpdc check` warns when the domain no longer has it.
    pub domain_fingerprint: Option<String>,
    /// `--export-stats`: the condition model's sample counts, which change
    /// from run to run, in one comment block at the end of the file.
    pub stats: bool,
}

impl ExportOptions {
    /// Options for writing a library to `library_file` that uses
    /// `domain_file` (both as the user named them).
    pub fn new(domain_file: &Path, library_file: &Path, command: Option<String>) -> ExportOptions {
        let dir = library_file.parent().unwrap_or(Path::new(""));
        ExportOptions {
            command,
            use_path: relative_path(dir, domain_file),
            ..ExportOptions::default()
        }
    }

    /// The same options with the run's profile and effective settings for
    /// the header.
    pub fn with_settings(mut self, settings: &[(String, String)]) -> ExportOptions {
        self.settings = settings.to_vec();
        self
    }
}

/// Why a library could not be written.
#[derive(Debug, thiserror::Error)]
pub enum ExportError {
    #[error("cannot write the skill library: {0}")]
    Write(#[from] crate::outfile::WriteError),
    #[error("the domain's path `{0}` cannot be written in a `use` (a `.hpd` string has no escapes for `\"` or line breaks)")]
    UnwritablePath(String),
}

/// Hint shown with an [`ExportError`].
impl ExportError {
    pub fn help(&self) -> &'static str {
        match self {
            ExportError::Write(e) => e.help(),
            ExportError::UnwritablePath(_) => {
                "rename the domain file or its directories; nothing was written"
            }
        }
    }
}

/// `to` relative to directory `from_dir`, lexically (neither needs to
/// exist), with `/` separators. Relative inputs are taken from the current
/// directory.
pub fn relative_path(from_dir: &Path, to: &Path) -> String {
    let cwd = std::env::current_dir().unwrap_or_default();
    let abs = |p: &Path| -> Vec<String> {
        let joined = if p.is_absolute() {
            p.to_path_buf()
        } else {
            cwd.join(p)
        };
        let mut parts: Vec<String> = Vec::new();
        for c in joined.components() {
            match c {
                Component::Prefix(p) => parts.push(p.as_os_str().to_string_lossy().into_owned()),
                Component::RootDir => parts.push(String::new()),
                Component::CurDir => {}
                Component::ParentDir => {
                    if parts.len() > 1 {
                        parts.pop();
                    }
                }
                Component::Normal(s) => parts.push(s.to_string_lossy().into_owned()),
            }
        }
        parts
    };
    let from = abs(from_dir);
    let to = abs(to);
    let common = from.iter().zip(&to).take_while(|(a, b)| a == b).count();
    if common == 0 {
        // Different roots (another drive): only an absolute path works.
        return to.join("/");
    }
    let mut out: Vec<String> = vec!["..".to_string(); from.len() - common];
    out.extend(to[common..].iter().cloned());
    out.join("/")
}

/// The library as an AST: the parse of [`library_source`], so every span
/// points into the text that is written and every comment is in place.
pub fn library_ast(
    domain: &Domain,
    library: &SkillLibrary,
    conditions: Option<&dyn ConditionModel>,
    opts: &ExportOptions,
) -> ast::File {
    syntax::parse(&library_source(domain, library, conditions, opts)).file
}

/// The library as canonical `.hpd` text: generated, parsed (so comments
/// are attached by position as for any file) and printed by the canonical
/// printer, the same as `hpdc fmt` would.
pub fn library_source(
    domain: &Domain,
    library: &SkillLibrary,
    conditions: Option<&dyn ConditionModel>,
    opts: &ExportOptions,
) -> String {
    let text = render(domain, library, conditions, opts);
    let parsed = syntax::parse(&text);
    debug_assert!(
        parsed.errors.is_empty(),
        "export generated text that does not parse:\n{text}\n{:?}",
        parsed.errors
    );
    crate::format::print(&parsed.file)
}

/// Only the learned skills of [`library_source`], as the export writes
/// them (same names, same canonical order), for `hpdc run`'s report: no
/// header, no `use` block of beliefs, no notes.
pub fn skills_source(
    domain: &Domain,
    library: &SkillLibrary,
    conditions: Option<&dyn ConditionModel>,
) -> String {
    let mut file = library_ast(domain, library, conditions, &ExportOptions::default());
    file.items
        .retain(|i| matches!(i.kind, ast::ItemKind::Skill(_)));
    let inside = |c: &ast::Comment| {
        file.items
            .iter()
            .any(|i| i.span.start <= c.span.start && c.span.end <= i.span.end)
    };
    let comments: Vec<ast::Comment> = file
        .comments
        .iter()
        .filter(|c| inside(c))
        .cloned()
        .collect();
    file.comments = comments;
    crate::format::print(&file)
}

/// Write the library to `path` atomically: a temporary file in the same
/// directory, then a rename. On error nothing is left behind.
pub fn write_library(
    path: &Path,
    domain: &Domain,
    library: &SkillLibrary,
    conditions: Option<&dyn ConditionModel>,
    opts: &ExportOptions,
) -> Result<(), ExportError> {
    if opts.use_path.contains(['"', '\n', '\r']) {
        return Err(ExportError::UnwritablePath(opts.use_path.clone()));
    }
    let text = library_source(domain, library, conditions, opts);
    write_atomically(path, text.as_bytes())
}

/// Write `bytes` to `path` the one way hpdc writes files
/// ([`crate::outfile::write`]: a temporary sibling and a rename).
pub fn write_atomically(path: &Path, bytes: &[u8]) -> Result<(), ExportError> {
    Ok(crate::outfile::write(path, bytes)?)
}

/// One exported composite.
struct Entry {
    /// Learning order: library skills first (by id), then learned ones.
    order: (u8, usize),
    name: String,
    /// Entries this one's plan refers to.
    deps: Vec<usize>,
    body: Body,
}

enum Body {
    /// A composite from a `--skills` library, written back as read.
    Written(SkillId),
    /// A learned composite.
    Learned(CompositeId),
}

/// Names a learned skill must not take.
fn reserved(domain: &Domain) -> BTreeSet<String> {
    let mut r: BTreeSet<String> = syntax::KEYWORDS.iter().map(|s| s.to_string()).collect();
    r.extend(domain.vars.iter().cloned());
    r.extend(domain.skills.iter().map(|s| s.name.clone()));
    r
}

/// `achieve_stick`, `achieve_not_drawer_open`, `achieve_iron_and_not_furnace_lit`.
fn base_name(domain: &Domain, effect: &Cube) -> String {
    if effect.is_empty() {
        return "achieve_nothing".to_string();
    }
    let parts: Vec<String> = effect
        .literals()
        .map(|(v, val)| {
            if val {
                domain.vars[v].clone()
            } else {
                format!("not_{}", domain.vars[v])
            }
        })
        .collect();
    format!("achieve_{}", parts.join("_and_"))
}

/// The effect a learned skill is named after and states: its index key,
/// else its whole effect.
fn intended(domain: &Domain, library: &SkillLibrary, c: CompositeId) -> Cube {
    let skill = &library.composites[c];
    match skill.key {
        Some(k) => Cube::from_literals(domain.num_vars(), [k]),
        None => skill.effect.clone(),
    }
}

/// A condition from what the agent believes: the model's summary with
/// learned conditions, else the file's `pre` (or a library's belief).
fn believed(
    domain: &Domain,
    conditions: Option<&dyn ConditionModel>,
    k: SkillId,
) -> Option<Condition> {
    match conditions {
        Some(m) => m.summary(k).condition,
        None => domain.believed(k).cloned(),
    }
}

fn lit_text(domain: &Domain, v: usize, val: bool) -> String {
    if val {
        domain.vars[v].clone()
    } else {
        format!("!{}", domain.vars[v])
    }
}

fn cube_text(domain: &Domain, c: &Cube) -> String {
    domain.cube_to_string(c)
}

/// Generate the library text (canonical form).
fn render(
    domain: &Domain,
    library: &SkillLibrary,
    conditions: Option<&dyn ConditionModel>,
    opts: &ExportOptions,
) -> String {
    let n = domain.num_vars();
    let mut facts = SkillFacts::new(library, domain);

    // --- which composites: learned ones in the index, whatever they use,
    // and the `--skills` libraries' own composites.
    let mut entries: Vec<Entry> = Vec::new();
    let mut by_written: BTreeMap<SkillId, usize> = BTreeMap::new();
    let mut by_learned: BTreeMap<CompositeId, usize> = BTreeMap::new();
    if let Some(from) = opts.library_skills_from {
        for sid in from..domain.skills.len() {
            if domain.skills[sid].is_primitive() {
                continue;
            }
            by_written.insert(sid, entries.len());
            entries.push(Entry {
                order: (0, sid),
                name: domain.skills[sid].name.clone(),
                deps: Vec::new(),
                body: Body::Written(sid),
            });
        }
    }
    let mut todo: Vec<CompositeId> = library.learned();
    todo.sort_unstable();
    todo.dedup();
    let mut queued: BTreeSet<CompositeId> = todo.iter().copied().collect();
    let mut i = 0;
    while i < todo.len() {
        let c = todo[i];
        i += 1;
        for &r in library.composites[c].plan() {
            if let SkillRef::Composite(d) = r {
                if exported_as_learned(domain, library, d) && queued.insert(d) {
                    todo.push(d);
                }
            }
        }
    }
    todo.sort_unstable();
    for &c in &todo {
        by_learned.insert(c, entries.len());
        entries.push(Entry {
            order: (1, c),
            name: String::new(),
            deps: Vec::new(),
            body: Body::Learned(c),
        });
    }
    // Dependencies.
    for e in entries.iter_mut() {
        e.deps = match e.body {
            Body::Written(sid) => match domain.skills[sid].as_composite() {
                Some(k) => k
                    .plan
                    .iter()
                    .filter_map(|p| by_written.get(p).copied())
                    .collect(),
                None => Vec::new(),
            },
            Body::Learned(c) => library.composites[c]
                .plan()
                .iter()
                .filter_map(|r| match *r {
                    SkillRef::Composite(d) if exported_as_learned(domain, library, d) => {
                        by_learned.get(&d).copied()
                    }
                    SkillRef::Composite(d) => match library.composites.get(d).map(|k| &k.origin) {
                        Some(Origin::Written(sid)) => by_written.get(sid).copied(),
                        _ => None,
                    },
                    SkillRef::Primitive(_) => None,
                })
                .collect(),
        };
    }

    // --- order: stable topological, ties by learning order. A cycle
    // (which refinement never makes) is broken by emitting the rest in
    // learning order; the checker then reports it.
    let keys: Vec<(u8, usize)> = entries.iter().map(|e| e.order).collect();
    let deps: Vec<&[usize]> = entries.iter().map(|e| e.deps.as_slice()).collect();
    let mut order = emit_order(&keys, &deps);

    // --- a learned skill whose plan `hpdc check` would find cannot run
    // (refinement may put a step before one whose need it undoes, or a
    // noise flip made a trajectory succeed) is left out, with the skills
    // whose plans use it; a note says so. Entries come after their
    // dependencies, so one pass in output order suffices.
    let mut view = CheckerView::new(domain, library);
    let mut left_out: Vec<String> = Vec::new();
    let mut dropped = vec![false; entries.len()];
    for &e in &order {
        let Body::Learned(c) = entries[e].body else {
            continue;
        };
        let why = if entries[e].deps.iter().any(|&d| dropped[d]) {
            Some("a skill its plan uses is left out".to_string())
        } else {
            match view.derived(c, 0).and_then(|d| d.blocked) {
                None => None,
                Some(b) => {
                    let what = if b.by_effect { "sets" } else { "needs" };
                    Some(format!(
                        "its plan cannot run: step {} needs `{}`, but step {} before it {what} `{}`",
                        b.step + 1,
                        lit_text(domain, b.needs.0, b.needs.1),
                        b.by + 1,
                        lit_text(domain, b.needs.0, !b.needs.1)
                    ))
                }
            }
        };
        if let Some(why) = why {
            dropped[e] = true;
            let what = cube_text(domain, &intended(domain, library, c));
            left_out.push(format!("a learned skill for `{what}` is left out: {why}"));
        }
    }
    order.retain(|&e| !dropped[e]);
    left_out.sort();

    // --- names from what each skill achieves, told apart by content;
    // then the canonical order: dependencies first, then by name.
    let mut taken = reserved(domain);
    let learned_entries: Vec<usize> = order
        .iter()
        .copied()
        .filter(|&e| matches!(entries[e].body, Body::Learned(_)))
        .collect();
    let wanted: Vec<(String, String)> = learned_entries
        .iter()
        .map(|&e| {
            let Body::Learned(c) = entries[e].body else {
                unreachable!("filtered to learned entries")
            };
            let effect = intended(domain, library, c);
            let flat: Vec<&str> = library
                .flatten(SkillRef::Composite(c))
                .into_iter()
                .map(|k| domain.skills[k].name.as_str())
                .collect();
            (
                base_name(domain, &effect),
                format!("{}|{}", flat.join(","), cube_text(domain, &effect)),
            )
        })
        .collect();
    for (&e, name) in learned_entries
        .iter()
        .zip(names::unique_names(&wanted, &mut taken))
    {
        entries[e].name = name;
    }
    let all_names: Vec<String> = entries.iter().map(|e| e.name.clone()).collect();
    let all_deps: Vec<Vec<usize>> = entries.iter().map(|e| e.deps.clone()).collect();
    let order = names::canonical_order(&order, &all_names, &all_deps);
    let ref_name = |r: SkillRef| -> String {
        match r {
            SkillRef::Primitive(k) => domain.skills[k].name.clone(),
            SkillRef::Composite(d) if exported_as_learned(domain, library, d) => by_learned
                .get(&d)
                .map(|&e| entries[e].name.clone())
                .unwrap_or_default(),
            SkillRef::Composite(d) => match library.composites.get(d).map(|k| &k.origin) {
                Some(Origin::Written(sid)) => domain.skills[*sid].name.clone(),
                _ => String::new(),
            },
        }
    };

    // --- text.
    let mut out = header::header(domain, opts);
    let _ = writeln!(out, "domain {}", domain.name);
    out.push('\n');

    // Beliefs about primitives, in declaration order: with learned
    // conditions, every primitive's; otherwise those a used library
    // already stated. Sample counts change from run to run: only with
    // `--export-stats`, and then in one block at the end.
    let mut beliefs: Vec<(String, String)> = Vec::new();
    let mut stats: Vec<String> = Vec::new();
    for k in domain.primitives() {
        let name = domain.skills[k].name.clone();
        match conditions {
            Some(m) => {
                let s = m.summary(k);
                let cond = s
                    .condition
                    .as_ref()
                    .map_or_else(|| "none".to_string(), |c| domain.condition_to_string(c));
                let mut note = format!("{name}: {} samples, {} succeeded", s.samples, s.successes);
                if !s.ready {
                    note.push_str(", not ready");
                }
                stats.push(note);
                beliefs.push((name, cond));
            }
            None => {
                if let Some(b) = domain.skills[k]
                    .as_primitive()
                    .and_then(|p| p.belief.as_ref())
                {
                    beliefs.push((name, domain.condition_to_string(b)));
                }
            }
        }
    }
    if beliefs.is_empty() {
        let _ = writeln!(out, "use \"{}\"", opts.use_path);
    } else {
        let _ = writeln!(out, "use \"{}\" {{", opts.use_path);
        for (name, cond) in &beliefs {
            let _ = writeln!(out, "    pre {name}: {cond}");
        }
        out.push_str("}\n");
    }

    for note in &left_out {
        out.push('\n');
        let _ = writeln!(out, "// {note}");
    }
    for &e in &order {
        let entry = &entries[e];
        let mut clauses: Vec<String> = Vec::new();
        let mut notes: Vec<String> = Vec::new();
        match entry.body {
            Body::Written(sid) => {
                let Some(k) = domain.skills[sid].as_composite() else {
                    continue;
                };
                let pre = match &k.stated_pre {
                    Some(p) => domain.condition_to_string(p),
                    None => cube_text(domain, &k.derived_pre),
                };
                clauses.push(format!("pre {pre}"));
                if let Some(eff) = &k.stated_effect {
                    clauses.push(format!("effect {}", domain.effect_to_string(eff)));
                }
                let plan: Vec<String> = k
                    .plan
                    .iter()
                    .map(|&p| domain.skills[p].name.clone())
                    .collect();
                clauses.push(format!("plan {}", plan.join(", ")));
            }
            Body::Learned(c) => {
                let r = SkillRef::Composite(c);
                let start: State = domain.start.clone();
                let mut oracle = |k: SkillId, s: &State| -> Cube {
                    believed(domain, conditions, k)
                        .and_then(|cond| cond.closest_cube(s).cloned())
                        .unwrap_or_else(|| Cube::empty(n))
                };
                let pre = facts.condition(r, &start, &mut oracle).ok();
                let plan = library.composites[c].plan();
                let checked = view.parts(plan, 1);
                match pre {
                    Some(pre) if ensures(&pre, checked.as_deref()) => {
                        clauses.push(format!("pre {}", cube_text(domain, &pre)))
                    }
                    Some(pre) => {
                        // A belief the true conditions contradict: the
                        // checker would reject it as a stated `pre`, so it
                        // is kept as a note and the checker derives `pre`.
                        notes.push(format!("believed pre: {}", cube_text(domain, &pre)));
                    }
                    None => {}
                }
                // The intended effect, as far as the plan really ends there.
                let achieved = facts
                    .effect(r)
                    .map(|e| e.as_cube())
                    .unwrap_or_else(|_| Cube::empty(n));
                let stated: Vec<String> = intended(domain, library, c)
                    .literals()
                    .filter(|&(v, val)| achieved.value_of(v) == Some(val))
                    .map(|(v, val)| lit_text(domain, v, val))
                    .collect();
                if !stated.is_empty() {
                    clauses.push(format!("effect {}", stated.join(", ")));
                }
                let plan: Vec<String> = library.composites[c]
                    .plan()
                    .iter()
                    .map(|&r| ref_name(r))
                    .collect();
                clauses.push(format!("plan {}", plan.join(", ")));
            }
        }
        out.push('\n');
        for note in notes {
            let _ = writeln!(out, "// {note}");
        }
        let _ = writeln!(out, "skill {} {{", entry.name);
        for c in clauses {
            let _ = writeln!(out, "    {c}");
        }
        out.push_str("}\n");
    }
    if opts.stats && !stats.is_empty() {
        out.push('\n');
        out.push_str(&header::stats_block(&stats));
    }
    out
}

/// The export's order of entries: stable topological (an entry after the
/// entries its `deps` name, a dependency on itself ignored), ties by `key`
/// and then by position; when none is ready (a cycle, which refinement
/// never makes), the unplaced entry of least key. Kahn's algorithm with a
/// heap of the ready entries: the same order as scanning every entry for
/// the least ready one per entry placed ([`emit_order_plain`]), which at
/// 10,000 learned skills was quadratic (issue #21, eleventh session).
fn emit_order(key: &[(u8, usize)], deps: &[&[usize]]) -> Vec<usize> {
    use std::cmp::Reverse;
    let n = key.len();
    let mut waiting = vec![0usize; n];
    let mut users: Vec<Vec<usize>> = vec![Vec::new(); n];
    for (e, ds) in deps.iter().enumerate() {
        for &d in ds.iter() {
            if d != e {
                waiting[e] += 1;
                users[d].push(e);
            }
        }
    }
    let mut ready: std::collections::BinaryHeap<Reverse<((u8, usize), usize)>> = (0..n)
        .filter(|&e| waiting[e] == 0)
        .map(|e| Reverse((key[e], e)))
        .collect();
    let mut placed = vec![false; n];
    let mut order: Vec<usize> = Vec::with_capacity(n);
    while order.len() < n {
        let e = match ready.pop() {
            Some(Reverse((_, e))) => e,
            None => match (0..n).filter(|&e| !placed[e]).min_by_key(|&e| key[e]) {
                Some(e) => e,
                None => break,
            },
        };
        placed[e] = true;
        order.push(e);
        for &u in &users[e] {
            waiting[u] -= 1;
            if waiting[u] == 0 && !placed[u] {
                ready.push(Reverse((key[u], u)));
            }
        }
    }
    order
}

/// [`emit_order`] as it was computed before: per entry placed, a scan of
/// every entry for the least ready one. The plain computation the tests
/// compare against.
#[cfg(test)]
fn emit_order_plain(key: &[(u8, usize)], deps: &[&[usize]]) -> Vec<usize> {
    let mut placed = vec![false; key.len()];
    let mut order: Vec<usize> = Vec::with_capacity(key.len());
    while order.len() < key.len() {
        let next = (0..key.len())
            .filter(|&e| !placed[e])
            .filter(|&e| deps[e].iter().all(|&d| placed[d] || d == e))
            .min_by_key(|&e| key[e])
            .or_else(|| {
                (0..key.len())
                    .filter(|&e| !placed[e])
                    .min_by_key(|&e| key[e])
            });
        let Some(e) = next else { break };
        placed[e] = true;
        order.push(e);
    }
    order
}

#[cfg(test)]
mod order_tests {
    use super::{emit_order, emit_order_plain};

    /// Random dependency lists (duplicates, self-dependencies, cycles,
    /// equal keys) ordered both ways.
    #[test]
    fn emit_order_agrees_with_the_plain_scan() {
        let mut x: u64 = 99;
        let mut next = |n: u64| {
            x = x
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (x >> 33) % n
        };
        for round in 0..400 {
            let n = 1 + next(40) as usize;
            let key: Vec<(u8, usize)> = (0..n)
                .map(|_| {
                    (
                        next(2) as u8,
                        next(if round % 3 == 0 { 4 } else { 60 }) as usize,
                    )
                })
                .collect();
            let acyclic = round % 2 == 0;
            let deps: Vec<Vec<usize>> = (0..n)
                .map(|e| {
                    (0..next(4))
                        .filter_map(|_| {
                            if acyclic {
                                (e > 0).then(|| next(e as u64) as usize)
                            } else {
                                Some(next(n as u64) as usize)
                            }
                        })
                        .collect()
                })
                .collect();
            let deps: Vec<&[usize]> = deps.iter().map(|d| d.as_slice()).collect();
            assert_eq!(
                emit_order(&key, &deps),
                emit_order_plain(&key, &deps),
                "round {round}"
            );
        }
    }
}
