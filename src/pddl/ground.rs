//! Grounding by relaxed reachability: only the actions that can ever apply
//! from the initial state when deletes are ignored.
//!
//! What it is for: a problem with many objects grounds to the actions that
//! matter, not to every tuple of objects. The fixpoint is semi-naive: each
//! newly reached atom triggers only the schemas with a precondition literal
//! of its predicate, bound from the atom, and the rest of the schema's
//! top-level positive literals are joined against the reached atoms through
//! an index by (predicate, argument position, object). Negative literals
//! are relaxed to true (exact for static predicates, which only `:init`
//! decides); a precondition with a disjunction that fails now is kept and
//! asked again when the queue runs dry. Then each ground action's
//! precondition is simplified (static atoms, equality, atoms never
//! reached) to a condition over the reached fluent atoms, which become the
//! `.hpd` variables.
//!
//! What it must never do: enumerate the full product of parameter domains
//! where a precondition literal can bind a parameter, iterate a hash map
//! into output (atoms and actions are sorted before numbering), or panic.

use super::compile::{CForm, CLit, CTerm, Task};
use crate::ir::hash::{FastMap, FastSet};

/// A condition over variables (indices into [`Ground::vars`]).
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum GCond {
    True,
    False,
    Lit(usize, bool),
    And(Vec<GCond>),
    Or(Vec<GCond>),
}

#[derive(Debug, Clone)]
pub struct GroundAction {
    pub schema: usize,
    pub args: Vec<u32>,
    pub pre: GCond,
    /// `(variable, value)`, by ascending variable.
    pub effect: Vec<(usize, bool)>,
}

/// The grounded problem.
#[derive(Debug, Clone)]
pub struct Ground {
    /// Each variable's atom `[pred, args...]`, sorted.
    pub vars: Vec<Vec<u32>>,
    pub start: Vec<bool>,
    pub actions: Vec<GroundAction>,
    /// The goal over variables, simplified.
    pub goal: GCond,
    /// Goal atoms that are fluent but never reached (`[pred, args...]`).
    pub unreached_goal: Vec<Vec<u32>>,
}

struct Fix<'t> {
    task: &'t Task,
    ids: FastMap<Vec<u32>, u32>,
    atoms: Vec<Vec<u32>>,
    reached: Vec<bool>,
    init: Vec<bool>,
    by_pred: Vec<Vec<u32>>,
    by_arg: FastMap<(u32, u32, u32), Vec<u32>>,
    queue: Vec<u32>,
    seen: FastSet<Vec<u32>>,
    accepted: Vec<Vec<u32>>,
    pending: Vec<Vec<u32>>,
    /// Per schema, the top-level positive literals (joined).
    positives: Vec<Vec<CLit>>,
    /// Per predicate, `(schema, index into positives)` it triggers.
    triggers: Vec<Vec<(usize, usize)>>,
}

fn bind(t: &CTerm, b: &[Option<u32>]) -> Option<u32> {
    match *t {
        CTerm::Obj(o) => Some(o),
        CTerm::Param(i) => b[i],
    }
}

impl<'t> Fix<'t> {
    fn id(&mut self, key: Vec<u32>) -> u32 {
        if let Some(&i) = self.ids.get(&key) {
            return i;
        }
        let i = self.atoms.len() as u32;
        self.ids.insert(key.clone(), i);
        self.atoms.push(key);
        self.reached.push(false);
        self.init.push(false);
        i
    }

    fn reach(&mut self, a: u32) {
        if std::mem::replace(&mut self.reached[a as usize], true) {
            return;
        }
        let key = &self.atoms[a as usize];
        let pred = key[0];
        self.by_pred[pred as usize].push(a);
        for (pos, &o) in key[1..].iter().enumerate() {
            self.by_arg
                .entry((pred, pos as u32, o))
                .or_default()
                .push(a);
        }
        if self.task.fluent[pred as usize] {
            self.queue.push(a);
        }
    }

    fn lookup(&self, pred: u32, args: impl Iterator<Item = u32>) -> Option<u32> {
        // Asked for every literal of every candidate action: the key is
        // built on the stack (a heap `Vec` per call was most of the time).
        let mut buf = [0u32; 16];
        buf[0] = pred;
        let mut n = 1;
        let mut rest = Vec::new();
        for a in args {
            if n < buf.len() {
                buf[n] = a;
                n += 1;
            } else {
                rest.push(a);
            }
        }
        if rest.is_empty() {
            self.ids.get(&buf[..n]).copied()
        } else {
            let mut key = buf.to_vec();
            key.extend(rest);
            self.ids.get(&key).copied()
        }
    }

    /// Relaxed truth of `f` under a full binding.
    fn relaxed(&self, f: &CForm, b: &[Option<u32>]) -> bool {
        match f {
            CForm::True => true,
            CForm::Eq(x, y, pos) => (bind(x, b) == bind(y, b)) == *pos,
            CForm::Lit(l) => {
                let a = self.lookup(l.pred, l.args.iter().map(|t| bind(t, b).unwrap_or(0)));
                if self.task.fluent[l.pred as usize] {
                    !l.positive || a.is_some_and(|a| self.reached[a as usize])
                } else {
                    a.is_some_and(|a| self.init[a as usize]) == l.positive
                }
            }
            CForm::And(fs) => fs.iter().all(|g| self.relaxed(g, b)),
            CForm::Or(fs) => fs.iter().any(|g| self.relaxed(g, b)),
        }
    }

    /// Every full binding extending `b` that satisfies the positive
    /// literals `todo` (indices into the schema's positives).
    fn join(
        &self,
        s: usize,
        todo: &mut Vec<usize>,
        b: &mut Vec<Option<u32>>,
        out: &mut Vec<Vec<u32>>,
    ) {
        let schema = &self.task.schemas[s];
        let Some(pick) = (0..todo.len()).max_by_key(|&k| {
            let l = &self.positives[s][todo[k]];
            l.args.iter().filter(|t| bind(t, b).is_some()).count() * 2
                + usize::from(l.args.iter().all(|t| bind(t, b).is_some()))
        }) else {
            // Every literal holds: the free parameters range over their
            // types.
            let free: Vec<usize> = (0..b.len()).filter(|&i| b[i].is_none()).collect();
            self.product(s, &free, 0, b, out);
            return;
        };
        let li = todo.swap_remove(pick);
        let l = &self.positives[s][li];
        let bound: Vec<Option<u32>> = l.args.iter().map(|t| bind(t, b)).collect();
        let candidates: &[u32] = match bound
            .iter()
            .enumerate()
            .find_map(|(p, o)| o.map(|o| (p, o)))
        {
            Some((p, o)) => self
                .by_arg
                .get(&(l.pred, p as u32, o))
                .map_or(&[], Vec::as_slice),
            None => &self.by_pred[l.pred as usize],
        };
        for &a in candidates {
            let key = &self.atoms[a as usize];
            let mut newly = Vec::new();
            let mut ok = true;
            for (k, t) in l.args.iter().enumerate() {
                let o = key[k + 1];
                ok = match *t {
                    CTerm::Obj(c) => c == o,
                    CTerm::Param(i) => match b[i] {
                        Some(v) => v == o,
                        None if !schema.allowed[i][o as usize] => false,
                        None => {
                            b[i] = Some(o);
                            newly.push(i);
                            true
                        }
                    },
                };
                if !ok {
                    break;
                }
            }
            if ok {
                self.join(s, todo, b, out);
            }
            for &j in &newly {
                b[j] = None;
            }
        }
        todo.push(li);
        let last = todo.len() - 1;
        todo.swap(pick, last);
    }

    fn product(
        &self,
        s: usize,
        free: &[usize],
        k: usize,
        b: &mut Vec<Option<u32>>,
        out: &mut Vec<Vec<u32>>,
    ) {
        if k == free.len() {
            let mut key = vec![s as u32];
            key.extend(b.iter().map(|o| o.unwrap_or(0)));
            out.push(key);
            return;
        }
        for &o in &self.task.schemas[s].domain[free[k]] {
            b[free[k]] = Some(o);
            self.product(s, free, k + 1, b, out);
        }
        b[free[k]] = None;
    }

    fn consider(&mut self, key: Vec<u32>) {
        if self.seen.contains(&key) {
            return;
        }
        self.seen.insert(key.clone());
        let s = key[0] as usize;
        let b: Vec<Option<u32>> = key[1..].iter().map(|&o| Some(o)).collect();
        let schema = &self.task.schemas[s];
        if self.relaxed(&schema.pre, &b) {
            self.accept(key);
        } else if schema.pre.has_or() {
            self.pending.push(key);
        }
    }

    fn accept(&mut self, key: Vec<u32>) {
        let s = key[0] as usize;
        let task = self.task;
        for l in task.schemas[s].effect.iter().filter(|l| l.positive) {
            let mut atom = vec![l.pred];
            atom.extend(l.args.iter().map(|t| match *t {
                CTerm::Obj(o) => o,
                CTerm::Param(i) => key[1 + i],
            }));
            let a = self.id(atom);
            self.reach(a);
        }
        self.accepted.push(key);
    }
}

/// Ground `task` by relaxed reachability.
pub fn ground(task: &Task) -> Ground {
    let mut positives = Vec::new();
    let mut triggers = vec![Vec::new(); task.preds.len()];
    for (s, schema) in task.schemas.iter().enumerate() {
        let mut top = Vec::new();
        schema.pre.top_literals(&mut top);
        let pos: Vec<CLit> = top.into_iter().filter(|l| l.positive).cloned().collect();
        for (k, l) in pos.iter().enumerate() {
            if task.fluent[l.pred as usize] {
                triggers[l.pred as usize].push((s, k));
            }
        }
        positives.push(pos);
    }
    let mut fix = Fix {
        task,
        ids: FastMap::default(),
        atoms: Vec::new(),
        reached: Vec::new(),
        init: Vec::new(),
        by_pred: vec![Vec::new(); task.preds.len()],
        by_arg: FastMap::default(),
        queue: Vec::new(),
        seen: FastSet::default(),
        accepted: Vec::new(),
        pending: Vec::new(),
        positives,
        triggers,
    };
    for key in &task.init {
        let a = fix.id(key.clone());
        fix.init[a as usize] = true;
        fix.reach(a);
    }
    // Schemas no fluent atom can trigger: joined once, on static atoms.
    for s in 0..task.schemas.len() {
        if fix.positives[s]
            .iter()
            .all(|l| !task.fluent[l.pred as usize])
        {
            let mut out = Vec::new();
            let mut todo: Vec<usize> = (0..fix.positives[s].len()).collect();
            let mut b = vec![None; task.schemas[s].allowed.len()];
            fix.join(s, &mut todo, &mut b, &mut out);
            for k in out {
                fix.consider(k);
            }
        }
    }
    let mut head = 0;
    loop {
        while head < fix.queue.len() {
            let a = fix.queue[head];
            head += 1;
            let key = fix.atoms[a as usize].clone();
            let pred = key[0] as usize;
            let mut out = Vec::new();
            for &(s, k) in &fix.triggers[pred] {
                let l = &fix.positives[s][k];
                let mut b = vec![None; task.schemas[s].allowed.len()];
                let mut ok = true;
                for (j, t) in l.args.iter().enumerate() {
                    let o = key[j + 1];
                    match *t {
                        CTerm::Obj(c) => ok &= c == o,
                        CTerm::Param(i) => match b[i] {
                            Some(v) => ok &= v == o,
                            None => {
                                ok &= task.schemas[s].allowed[i][o as usize];
                                b[i] = Some(o);
                            }
                        },
                    }
                }
                if ok {
                    let mut todo: Vec<usize> =
                        (0..fix.positives[s].len()).filter(|&x| x != k).collect();
                    fix.join(s, &mut todo, &mut b, &mut out);
                }
            }
            for k in out {
                fix.consider(k);
            }
        }
        let pending = std::mem::take(&mut fix.pending);
        let before = fix.accepted.len();
        for key in pending {
            let s = key[0] as usize;
            let b: Vec<Option<u32>> = key[1..].iter().map(|&o| Some(o)).collect();
            if fix.relaxed(&task.schemas[s].pre, &b) {
                fix.accept(key);
            } else {
                fix.pending.push(key);
            }
        }
        if fix.accepted.len() == before {
            break;
        }
    }
    finish(fix)
}

/// Number the reached fluent atoms, simplify every accepted action.
fn finish(mut fix: Fix<'_>) -> Ground {
    let task = fix.task;
    let mut vars: Vec<Vec<u32>> = (0..fix.atoms.len())
        .filter(|&a| fix.reached[a] && task.fluent[fix.atoms[a][0] as usize])
        .map(|a| fix.atoms[a].clone())
        .collect();
    vars.sort_unstable();
    let mut var_of: Vec<Option<usize>> = vec![None; fix.atoms.len()];
    for (v, key) in vars.iter().enumerate() {
        var_of[fix.ids[key] as usize] = Some(v);
    }
    let start = vars.iter().map(|k| fix.init[fix.ids[k] as usize]).collect();
    let mut accepted = std::mem::take(&mut fix.accepted);
    accepted.sort_unstable();
    let simp = |f: &CForm, b: &[Option<u32>]| simplify(&fix, &var_of, f, b);
    let mut actions = Vec::with_capacity(accepted.len());
    for key in accepted {
        let s = key[0] as usize;
        let b: Vec<Option<u32>> = key[1..].iter().map(|&o| Some(o)).collect();
        let pre = simp(&task.schemas[s].pre, &b);
        if pre == GCond::False {
            continue;
        }
        let mut effect: Vec<(usize, bool)> = Vec::new();
        for l in &task.schemas[s].effect {
            let v = fix
                .lookup(l.pred, l.args.iter().map(|t| bind(t, &b).unwrap_or(0)))
                .and_then(|a| var_of[a as usize]);
            // A delete of an atom never reached changes nothing.
            if let Some(v) = v {
                effect.push((v, l.positive));
            }
        }
        // PDDL applies deletes before adds: an atom both added and deleted
        // ends up true.
        effect.sort_unstable_by_key(|&(v, pos)| (v, std::cmp::Reverse(pos)));
        effect.dedup_by_key(|e| e.0);
        // An action that changes nothing wherever it applies is no skill.
        let mut implied = Vec::new();
        top_lits(&pre, &mut implied);
        if effect.iter().all(|e| implied.contains(e)) {
            continue;
        }
        actions.push(GroundAction {
            schema: s,
            args: key[1..].to_vec(),
            pre,
            effect,
        });
    }
    let goal = simp(&task.goal, &[]);
    let mut unreached_goal = Vec::new();
    let mut goal_lits = Vec::new();
    task.goal.top_literals(&mut goal_lits);
    for l in goal_lits {
        if l.positive && task.fluent[l.pred as usize] {
            let mut key = vec![l.pred];
            key.extend(l.args.iter().map(|t| bind(t, &[]).unwrap_or(0)));
            if fix
                .ids
                .get(&key)
                .map_or(true, |&a| !fix.reached[a as usize])
            {
                unreached_goal.push(key);
            }
        }
    }
    Ground {
        vars,
        start,
        actions,
        goal,
        unreached_goal,
    }
}

fn top_lits(c: &GCond, out: &mut Vec<(usize, bool)>) {
    match c {
        GCond::Lit(v, p) => out.push((*v, *p)),
        GCond::And(cs) => cs.iter().for_each(|c| top_lits(c, out)),
        _ => {}
    }
}

fn simplify(fix: &Fix<'_>, var_of: &[Option<usize>], f: &CForm, b: &[Option<u32>]) -> GCond {
    match f {
        CForm::True => GCond::True,
        CForm::Eq(x, y, pos) => {
            if (bind(x, b) == bind(y, b)) == *pos {
                GCond::True
            } else {
                GCond::False
            }
        }
        CForm::Lit(l) => {
            let a = fix.lookup(l.pred, l.args.iter().map(|t| bind(t, b).unwrap_or(0)));
            let truth = if fix.task.fluent[l.pred as usize] {
                match a.and_then(|a| var_of[a as usize]) {
                    Some(v) => return GCond::Lit(v, l.positive),
                    // Never reached: always false.
                    None => false,
                }
            } else {
                a.is_some_and(|a| fix.init[a as usize])
            };
            if truth == l.positive {
                GCond::True
            } else {
                GCond::False
            }
        }
        CForm::And(fs) => {
            let mut parts = Vec::new();
            for g in fs {
                match simplify(fix, var_of, g, b) {
                    GCond::True => {}
                    GCond::False => return GCond::False,
                    GCond::And(inner) => parts.extend(inner),
                    other => {
                        if !parts.contains(&other) {
                            parts.push(other);
                        }
                    }
                }
            }
            // `(and (on ?a) (not (on ?b)))` bound with ?a = ?b can never
            // hold: that ground action is never applicable, not a skill
            // with an unsatisfiable condition (which `hpdc check` rejects).
            let contradictory = parts
                .iter()
                .any(|p| matches!(p, GCond::Lit(v, pos) if parts.contains(&GCond::Lit(*v, !*pos))));
            if contradictory {
                return GCond::False;
            }
            match parts.len() {
                0 => GCond::True,
                1 => parts.pop().unwrap_or(GCond::True),
                _ => GCond::And(parts),
            }
        }
        CForm::Or(fs) => {
            let mut parts = Vec::new();
            for g in fs {
                match simplify(fix, var_of, g, b) {
                    GCond::False => {}
                    GCond::True => return GCond::True,
                    GCond::Or(inner) => parts.extend(inner),
                    other => {
                        if !parts.contains(&other) {
                            parts.push(other);
                        }
                    }
                }
            }
            match parts.len() {
                0 => GCond::False,
                1 => parts.pop().unwrap_or(GCond::False),
                _ => GCond::Or(parts),
            }
        }
    }
}
