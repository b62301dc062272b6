//! `hpdc graph`: the skill dependency graph as Graphviz DOT.
//!
//! What it is for: the paper's Figures 2 and 3 — a node per skill, an edge
//! per condition literal from the skill that achieves the variable to the
//! skill that needs it (labelled by the literal), curriculum goals in bold,
//! the test goal with a double border; composite skills (written or from a
//! `--skills` library) as clusters holding their plan, each step joined by
//! a dashed edge to the skill it uses, and then a legend.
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
    // Each plan step uses a skill: a primitive's node, or a composite's box.
    let mut any_composite = false;
    for skill in &domain.skills {
        let Some(c) = skill.as_composite() else {
            continue;
        };
        any_composite = true;
        for (i, &step) in c.plan.iter().enumerate() {
            let _ = writeln!(
                out,
                "    {} -> {} [style=dashed, color=gray50, arrowhead=open, constraint=false];",
                quote(&format!("{}/{}", skill.name, i + 1)),
                quote(&domain.skills[step].name)
            );
        }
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
    if any_composite {
        legend(&mut out);
    }
    let _ = writeln!(out, "}}");
    out
}

/// What the shapes and edges mean (node names hold a `/`, which no skill
/// name can, so they never clash).
fn legend(out: &mut String) {
    let lines = [
        "    subgraph \"cluster_legend\" {",
        "        label=\"legend\";",
        "        style=solid;",
        "        \"legend/primitive\" [shape=ellipse, label=\"primitive skill\"];",
        "        \"legend/curriculum\" [shape=ellipse, style=bold, label=\"achieves a curriculum goal\"];",
        "        \"legend/goal\" [shape=ellipse, peripheries=2, label=\"achieves the test goal\"];",
        "        \"legend/composite\" [shape=box, label=\"composite ⇒ its effect\"];",
        "        \"legend/step\" [shape=plaintext, label=\"1. a plan step\"];",
        "        \"legend/primitive\" -> \"legend/goal\" [label=\"condition literal\"];",
        "        \"legend/step\" -> \"legend/primitive\" [style=dashed, color=gray50, arrowhead=open, label=\"step uses skill\"];",
        "    }",
    ];
    for l in lines {
        out.push_str(l);
        out.push('\n');
    }
}
