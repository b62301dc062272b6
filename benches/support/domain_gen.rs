//! Fixture builder for the checker's benchmark and scale tests: a valid
//! `.hpd` domain with `skills` primitive skills over `vars` variables, two
//! literals per precondition, a composite every 100 skills, a curriculum
//! and a goal. Every goal is reachable, so the file checks clean.
//!
//! Deterministic: the same arguments give the same text, byte for byte.

use std::fmt::Write;

/// Write the domain. `vars` is clamped to `1..=skills`.
pub fn domain(skills: usize, vars: usize) -> String {
    let vars = vars.clamp(1, skills.max(1));
    let mut s = String::with_capacity(skills * 64 + vars * 10);
    let _ = writeln!(s, "// generated: {skills} skills over {vars} variables");
    let _ = writeln!(s, "domain generated\n");
    s.push_str("state {\n");
    for v in 0..vars {
        let _ = writeln!(s, "    x{v},");
    }
    s.push_str("}\n\n");
    // Skill i sets x(i mod vars); its precondition needs two variables
    // with smaller indices, so by induction everything is reachable.
    let mut h: u64 = 0x9E37_79B9_7F4A_7C15;
    for i in 0..skills {
        let v = i % vars;
        h ^= h << 13;
        h ^= h >> 7;
        h ^= h << 17;
        match v {
            0 => {
                let _ = writeln!(s, "skill s{i} {{ effect x0 }}");
            }
            1 => {
                let _ = writeln!(s, "skill s{i} {{ pre x0  effect x1 }}");
            }
            _ => {
                let a = v - 1;
                let b = (h % (v as u64 - 1)) as usize;
                let _ = writeln!(s, "skill s{i} {{ pre x{a} & x{b}  effect x{v} }}");
            }
        }
        if i % 100 == 99 {
            let _ = writeln!(s, "skill c{i} {{ plan s{}, s{i} }}", i - 1);
        }
    }
    s.push_str("\ncurriculum { ");
    let mut first = true;
    for v in (0..vars).step_by((vars / 4).max(1)) {
        if !first {
            s.push_str(", ");
        }
        first = false;
        let _ = write!(s, "x{v}");
    }
    s.push_str(" }\n");
    let _ = writeln!(s, "goal x{}", vars - 1);
    s
}
