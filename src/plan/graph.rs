//! `hpdc graph`: the skill dependency graph as Graphviz DOT.
//!
//! What it is for: the paper's Figures 2 and 3 — a node per skill, an edge
//! per condition literal from the skill that achieves the variable to the
//! skill that needs it (labelled by the literal), curriculum goals in bold,
//! the test goal with a double border; composite skills (written or from a
//! `--skills` library) as clusters holding their plan.
//!
//! What it must never do: depend on hash order: nodes and edges are emitted
//! in skill order, so the output is byte-identical for the same input.

use super::explain::achievers;
use crate::ir::{Cube, Domain, SkillId, VarId};
use petgraph::graph::{DiGraph, NodeIndex};
use std::fmt::Write as _;

/// The dependency graph: node weights are skill ids, edge weights the
/// literal that links them.
pub fn dependency_graph(domain: &Domain) -> DiGraph<SkillId, (VarId, bool)> {
    let mut g = DiGraph::new();
    let nodes: Vec<NodeIndex> = (0..domain.skills.len()).map(|id| g.add_node(id)).collect();
    for (id, skill) in domain.skills.iter().enumerate() {
        let cond: Option<Cube> = match skill.as_composite() {
            Some(c) => Some(c.derived_pre.clone()),
            None => domain.believed(id).map(|c| {
                // Every literal of every alternative is a dependency.
                c.cubes
                    .iter()
                    .fold(Cube::empty(domain.num_vars()), |acc, k| acc.union(k))
            }),
        };
        let Some(cond) = cond else { continue };
        for (v, val) in cond.literals() {
            if domain.start.get(v) == val && achievers(domain, v, val).is_empty() {
                continue;
            }
            for a in achievers(domain, v, val) {
                g.add_edge(nodes[a], nodes[id], (v, val));
            }
        }
    }
    g
}

fn quote(s: &str) -> String {
    format!("\"{}\"", s.replace('\\', "\\\\").replace('"', "\\\""))
}

/// The DOT text of [`dependency_graph`].
pub fn to_dot(domain: &Domain) -> String {
    let g = dependency_graph(domain);
    let achieves = |id: SkillId, c: &Cube| {
        let e = domain.skills[id].effect();
        c.literals()
            .any(|(v, val)| if val { e.set.get(v) } else { e.clear.get(v) })
    };
    let mut out = String::new();
    let _ = writeln!(out, "digraph {} {{", quote(&domain.name));
    let _ = writeln!(out, "    rankdir=LR;");
    let _ = writeln!(out, "    node [shape=ellipse];");
    for (id, skill) in domain.skills.iter().enumerate() {
        if !skill.is_primitive() {
            continue;
        }
        let mut attrs = vec![format!("label={}", quote(&skill.name))];
        if domain.curriculum.iter().any(|c| achieves(id, c)) {
            attrs.push("style=bold".into());
        }
        if domain.goal.as_ref().is_some_and(|c| achieves(id, c)) {
            attrs.push("peripheries=2".into());
        }
        let _ = writeln!(out, "    {} [{}];", quote(&skill.name), attrs.join(", "));
    }
    for (id, skill) in domain.skills.iter().enumerate() {
        let Some(c) = skill.as_composite() else {
            continue;
        };
        let _ = writeln!(
            out,
            "    subgraph {} {{",
            quote(&format!("cluster_{}", skill.name))
        );
        let _ = writeln!(out, "        label={};", quote(&skill.name));
        let _ = writeln!(out, "        style=dashed;");
        let _ = writeln!(
            out,
            "        {} [shape=box, label={}];",
            quote(&skill.name),
            quote(&format!(
                "{} ⇒ {}",
                skill.name,
                domain.effect_to_string(c.effect())
            ))
        );
        for (i, &step) in c.plan.iter().enumerate() {
            let node = format!("{}/{}", skill.name, i + 1);
            let _ = writeln!(
                out,
                "        {} [shape=plaintext, label={}];",
                quote(&node),
                quote(&format!("{}. {}", i + 1, domain.skills[step].name))
            );
        }
        for i in 1..c.plan.len() {
            let _ = writeln!(
                out,
                "        {} -> {} [style=dotted, arrowhead=none];",
                quote(&format!("{}/{}", skill.name, i)),
                quote(&format!("{}/{}", skill.name, i + 1))
            );
        }
        let _ = writeln!(out, "    }}");
        let _ = id;
    }
    for e in g.edge_indices() {
        let Some((a, b)) = g.edge_endpoints(e) else {
            continue;
        };
        let (v, val) = g[e];
        let label = if val {
            domain.vars[v].clone()
        } else {
            format!("!{}", domain.vars[v])
        };
        let _ = writeln!(
            out,
            "    {} -> {} [label={}];",
            quote(&domain.skills[g[a]].name),
            quote(&domain.skills[g[b]].name),
            quote(&label)
        );
    }
    let _ = writeln!(out, "}}");
    out
}
