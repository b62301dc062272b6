//! A grounded problem → `.hpd` source: readable, stable, clash-free names,
//! a structured comment per skill naming its PDDL action, a curriculum.
//!
//! What it is for: the text `hpdc import pddl` writes (then put through
//! the formatter, so it is canonical). Names are the atom's or action's
//! PDDL words joined by `_` (`at_ball1_rooma`, `pick_ball1_rooma_left`),
//! characters `.hpd` does not allow replaced by `_`, a keyword or a clash
//! given a `_2`, `_3` suffix in order. The comment `// pddl: (pick ball1
//! rooma left)` above each skill is how `--plan-out` writes the plan in
//! the PDDL's own words, so no name has to be reversible.
//!
//! What it must never do: depend on hash order (everything is numbered in
//! sorted order before it gets here), or write a name twice.

use super::compile::Task;
use super::ground::{GCond, Ground};
use crate::ir::hash::FastSet;
use crate::syntax::KEYWORDS;
use std::fmt::Write as _;

/// The prefix of the per-skill comment that names the PDDL action.
pub const ACTION_COMMENT: &str = "pddl:";

/// Hands out unique identifiers.
#[derive(Default)]
pub struct Namer {
    used: FastSet<String>,
}

/// `parts` joined by `_` with every character outside `[A-Za-z0-9_]`
/// replaced, starting with a letter or `_`.
pub fn identifier(parts: &[&str]) -> String {
    let mut s = String::new();
    for (i, p) in parts.iter().enumerate() {
        if i > 0 {
            s.push('_');
        }
        s.extend(p.chars().map(|c| {
            if c.is_ascii_alphanumeric() || c == '_' {
                c
            } else {
                '_'
            }
        }));
    }
    if s.is_empty() || s.starts_with(|c: char| c.is_ascii_digit()) {
        s.insert(0, '_');
    }
    s
}

impl Namer {
    pub fn fresh(&mut self, base: String) -> String {
        let base = if KEYWORDS.contains(&base.as_str()) {
            base + "_"
        } else {
            base
        };
        if self.used.insert(base.clone()) {
            return base;
        }
        (2..)
            .map(|k| format!("{base}_{k}"))
            .find(|n| self.used.insert(n.clone()))
            .unwrap_or(base)
    }
}

/// What the curriculum is made of.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Curriculum {
    /// Each goal literal alone, by relaxed planning-graph depth, then the
    /// whole goal.
    Goals,
    None,
}

/// The first layer of the relaxed planning graph at which each literal
/// `(v, value)` holds: `[v][value]`, `None` if never.
pub fn depths(g: &Ground) -> Vec<[Option<usize>; 2]> {
    let mut d: Vec<[Option<usize>; 2]> = g
        .start
        .iter()
        .map(|&s| if s { [None, Some(0)] } else { [Some(0), None] })
        .collect();
    let mut fired = vec![false; g.actions.len()];
    let mut layer = 0;
    loop {
        let now: Vec<usize> = (0..g.actions.len())
            .filter(|&a| !fired[a] && holds(&g.actions[a].pre, &d))
            .collect();
        if now.is_empty() {
            return d;
        }
        layer += 1;
        for a in now {
            fired[a] = true;
            for &(v, val) in &g.actions[a].effect {
                d[v][usize::from(val)].get_or_insert(layer);
            }
        }
    }
}

fn holds(c: &GCond, d: &[[Option<usize>; 2]]) -> bool {
    match c {
        GCond::True => true,
        GCond::False => false,
        GCond::Lit(v, val) => d[*v][usize::from(*val)].is_some(),
        GCond::And(cs) => cs.iter().all(|c| holds(c, d)),
        GCond::Or(cs) => cs.iter().any(|c| holds(c, d)),
    }
}

/// Where the text came from, for its header.
pub struct Header<'a> {
    pub domain_file: &'a str,
    pub problem_file: &'a str,
}

fn cond(out: &mut String, c: &GCond, names: &[String], in_and: bool) {
    match c {
        GCond::True => out.push_str("none"),
        // Dropped before emitting; written so it would never hold.
        GCond::False => out.push_str("none"),
        GCond::Lit(v, val) => {
            if !val {
                out.push('!');
            }
            out.push_str(&names[*v]);
        }
        GCond::And(cs) => {
            for (i, c) in cs.iter().enumerate() {
                if i > 0 {
                    out.push_str(" & ");
                }
                cond(out, c, names, true);
            }
        }
        GCond::Or(cs) => {
            if in_and {
                out.push('(');
            }
            for (i, c) in cs.iter().enumerate() {
                if i > 0 {
                    out.push_str(" | ");
                }
                cond(out, c, names, false);
            }
            if in_and {
                out.push(')');
            }
        }
    }
}

/// The `.hpd` source (not yet formatted) for `g` with goal literals
/// `goal` (in the problem's order).
pub fn hpd_text(
    task: &Task,
    g: &Ground,
    goal: &[(usize, bool)],
    curriculum: Curriculum,
    header: &Header<'_>,
) -> String {
    let words = |key: &[u32]| -> Vec<&str> {
        std::iter::once(task.preds[key[0] as usize].as_str())
            .chain(key[1..].iter().map(|&o| task.objects[o as usize].as_str()))
            .collect()
    };
    let mut vars = Namer::default();
    let var_names: Vec<String> = g
        .vars
        .iter()
        .map(|k| vars.fresh(identifier(&words(k))))
        .collect();
    let mut out = String::new();
    let _ = writeln!(out, "// Imported by `hpdc import pddl`");
    let _ = writeln!(
        out,
        "//   domain  {} ({})",
        task.domain_name, header.domain_file
    );
    let _ = writeln!(
        out,
        "//   problem {} ({})",
        task.problem_name, header.problem_file
    );
    let _ = writeln!(
        out,
        "// Grounded by relaxed reachability: {} skills over {} variables.",
        g.actions.len(),
        g.vars.len()
    );
    let _ = writeln!(
        out,
        "// The comment above each skill is the PDDL action it is (`--plan-out`)."
    );
    let _ = writeln!(out, "domain {}\n", identifier(&[&task.problem_name]));
    let _ = writeln!(out, "state {{ {} }}\n", var_names.join(", "));
    let start: Vec<&str> = (0..g.vars.len())
        .filter(|&v| g.start[v])
        .map(|v| var_names[v].as_str())
        .collect();
    if !start.is_empty() {
        let _ = writeln!(out, "start {{ {} }}\n", start.join(", "));
    }
    let mut skills = Namer::default();
    for a in &g.actions {
        let schema = &task.schemas[a.schema].name;
        let args: Vec<&str> = a
            .args
            .iter()
            .map(|&o| task.objects[o as usize].as_str())
            .collect();
        let mut parts = vec![schema.as_str()];
        parts.extend(&args);
        let name = skills.fresh(identifier(&parts));
        let _ = writeln!(out, "// {ACTION_COMMENT} ({})", parts.join(" "));
        let _ = write!(out, "skill {name} {{");
        if a.pre != GCond::True {
            out.push_str(" pre ");
            cond(&mut out, &a.pre, &var_names, false);
        }
        out.push_str(" effect ");
        let effect: Vec<String> = a
            .effect
            .iter()
            .map(|&(v, val)| format!("{}{}", if val { "" } else { "!" }, var_names[v]))
            .collect();
        out.push_str(&effect.join(", "));
        out.push_str(" }\n\n");
    }
    let lit = |&(v, val): &(usize, bool)| format!("{}{}", if val { "" } else { "!" }, var_names[v]);
    let whole: Vec<String> = goal.iter().map(lit).collect();
    if curriculum == Curriculum::Goals {
        let d = depths(g);
        let mut steps: Vec<(usize, usize)> = goal
            .iter()
            .enumerate()
            .filter(|(_, &(v, val))| g.start[v] != val)
            .map(|(i, &(v, val))| (d[v][usize::from(val)].unwrap_or(usize::MAX), i))
            .collect();
        steps.sort_unstable();
        let mut entries: Vec<String> = steps.iter().map(|&(_, i)| lit(&goal[i])).collect();
        if goal.len() > 1 || entries.is_empty() {
            entries.push(whole.join(" & "));
        }
        let _ = writeln!(out, "curriculum {{ {} }}", entries.join(", "));
    }
    let _ = writeln!(out, "goal {}", whole.join(" & "));
    out
}
