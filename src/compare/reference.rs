//! Domains from the reference's JSON description
//! (shared/data/reference-domains.json).
//!
//! What it is for: building the paper's four benchmark domains as IR
//! without the `.hpd` front end, so that baselines can be tested (and
//! benchmarked) against the reference's own facts about them, and so that a
//! shipped example can be cross-checked against them.
//!
//! What it must never do: panic on a malformed file (every lookup is
//! checked and reported).

use crate::ir::{Bits, Condition, Cube, Domain, Effect, Precondition, Primitive, Skill, SkillKind};
use serde_json::Value;

/// The names of the domains in a reference JSON text, in file order.
pub fn names(json: &str) -> Result<Vec<String>, String> {
    let v: Value = serde_json::from_str(json).map_err(|e| e.to_string())?;
    let d = v
        .get("domains")
        .and_then(Value::as_object)
        .ok_or("no `domains` object")?;
    Ok(d.keys().cloned().collect())
}

/// Domain `name` of a reference JSON text, with its test goal as `goal`.
pub fn domain(json: &str, name: &str) -> Result<Domain, String> {
    let v: Value = serde_json::from_str(json).map_err(|e| e.to_string())?;
    let d = v
        .get("domains")
        .and_then(|d| d.get(name))
        .ok_or_else(|| format!("no domain `{name}`"))?;
    let strs = |key: &str| -> Result<Vec<String>, String> {
        d.get(key)
            .and_then(Value::as_array)
            .ok_or_else(|| format!("`{name}`: no `{key}` list"))?
            .iter()
            .map(|x| {
                x.as_str()
                    .map(str::to_string)
                    .ok_or_else(|| format!("`{name}.{key}`: not a string"))
            })
            .collect()
    };
    let vars = strs("vars")?;
    let n = vars.len();
    let var = |s: &str| -> Result<usize, String> {
        vars.iter()
            .position(|v| v == s)
            .ok_or_else(|| format!("`{name}`: unknown variable `{s}`"))
    };
    let any = match d.get("pre_mode").and_then(Value::as_str) {
        Some("any") => true,
        Some("all") | None => false,
        Some(m) => return Err(format!("`{name}`: unknown pre_mode `{m}`")),
    };
    let mut skills = Vec::new();
    for s in d
        .get("skills")
        .and_then(Value::as_array)
        .ok_or_else(|| format!("`{name}`: no `skills` list"))?
    {
        let sname = s
            .get("name")
            .and_then(Value::as_str)
            .ok_or_else(|| format!("`{name}`: a skill without a name"))?;
        let eff = var(s
            .get("effect")
            .and_then(Value::as_str)
            .ok_or_else(|| format!("`{name}.{sname}`: no effect"))?)?;
        let mut pre = Vec::new();
        for p in s.get("pre").and_then(Value::as_array).into_iter().flatten() {
            pre.push(var(p
                .as_str()
                .ok_or_else(|| format!("`{name}.{sname}`: bad pre"))?)?);
        }
        let cond = if pre.is_empty() {
            Condition::always(n)
        } else if any {
            Condition {
                cubes: pre
                    .iter()
                    .map(|&p| Cube::from_literals(n, [(p, true)]))
                    .collect(),
            }
        } else {
            Condition::from_cube(Cube::from_literals(n, pre.iter().map(|&p| (p, true))))
        };
        skills.push(Skill {
            name: sname.to_string(),
            kind: SkillKind::Primitive(Primitive {
                pre: Precondition::Known(cond),
                effect: Effect::from_literals(n, [(eff, true)]),
                fail: 0.0,
                belief: None,
            }),
        });
    }
    let unit = |v: usize| Cube::from_literals(n, [(v, true)]);
    let curriculum = strs("curriculum")?
        .iter()
        .map(|c| var(c).map(unit))
        .collect::<Result<Vec<_>, _>>()?;
    let goal = match d.get("test_goal").and_then(Value::as_str) {
        Some(g) => Some(unit(var(g)?)),
        None => None,
    };
    Ok(Domain {
        name: name.to_string(),
        vars,
        skills,
        noise: d.get("noise").and_then(Value::as_f64).unwrap_or(0.0),
        start: Bits::zeros(n),
        curriculum,
        goal,
    })
}
