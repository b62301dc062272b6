//! Domain generators: random task graphs in the paper's manner
//! (`hpdc gen random`).
//!
//! What it is for: the paper's "Randomly generated problems" (Sec. V-C):
//! variable `v{i}` is set by skill `s{i}`, whose condition mentions
//! Poisson(λ) distinct earlier variables (fewer when `i` is small), combined
//! as a conjunction (`all`, the paper's text) or a disjunction (`any`, what
//! the authors' reference environment evaluates). The curriculum orders the
//! non-root variables by ancestor count and keeps every second one plus the
//! last, which is also the goal. The result is either `.hpd` source (with a
//! header comment holding the command that regenerates it) or an
//! [`ir::Domain`](crate::ir::Domain) built directly, for benchmarks.
//!
//! What it must never do: draw from anything but `sim::rng_for(seed,
//! stream::GENERATOR)` (the same arguments give the same file byte for
//! byte), or recurse over the graph (100,000 variables must not overflow the
//! stack).

use crate::ir::{Bits, Condition, Cube, Domain, Effect, Precondition, Primitive, Skill, SkillKind};
use crate::sim::{rng_for, stream};
use rand_distr::{Distribution, Poisson};
use std::fmt;
use std::fmt::Write as _;

/// How a variable's condition combines its parents.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Semantics {
    /// Every parent must be true (a conjunction): the paper's text.
    All,
    /// At least one parent must be true (a disjunction): what the reference
    /// environment evaluates.
    Any,
}

impl Semantics {
    pub fn as_str(self) -> &'static str {
        match self {
            Semantics::All => "all",
            Semantics::Any => "any",
        }
    }
}

/// What to generate.
#[derive(Debug, Clone, PartialEq)]
pub struct RandomParams {
    pub vars: usize,
    pub lambda: f64,
    pub noise: f64,
    pub semantics: Semantics,
    pub seed: u64,
}

impl Default for RandomParams {
    /// The paper's random domain: 100 variables, λ = 2, noise 0.2.
    fn default() -> Self {
        RandomParams {
            vars: 100,
            lambda: 2.0,
            noise: 0.2,
            semantics: Semantics::All,
            seed: 0,
        }
    }
}

/// The largest mean number of parents: Poisson sampling slows down with
/// λ (and never ends near `f64::MAX`), and a variable cannot have more
/// parents than there are variables before it anyway.
pub const MAX_LAMBDA: f64 = 1000.0;

/// The most variables: a 1,000,000-variable file is about 60 MB.
pub const MAX_VARS: usize = 1_000_000;

/// Parameters that describe no domain.
#[derive(Debug, Clone, PartialEq)]
pub enum GenError {
    NoVariables,
    TooManyVariables(usize),
    BadLambda(f64),
    BadNoise(f64),
}

impl fmt::Display for GenError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            GenError::NoVariables => write!(f, "--vars must be at least 1"),
            GenError::TooManyVariables(n) => {
                write!(f, "--vars must be at most {MAX_VARS} (got {n})")
            }
            GenError::BadLambda(l) => {
                write!(
                    f,
                    "--lambda must be a number from 0 to {MAX_LAMBDA} (got {l})"
                )
            }
            GenError::BadNoise(p) => write!(f, "--noise must be a probability in [0, 1] (got {p})"),
        }
    }
}

impl std::error::Error for GenError {}

/// A generated task graph: for each variable its parents (ascending), and
/// the curriculum as variable indices (its last entry is the goal).
#[derive(Debug, Clone, PartialEq)]
pub struct RandomDomain {
    pub params: RandomParams,
    pub parents: Vec<Vec<usize>>,
    pub curriculum: Vec<usize>,
}

/// Generate a random domain.
pub fn random(params: &RandomParams) -> Result<RandomDomain, GenError> {
    if params.vars == 0 {
        return Err(GenError::NoVariables);
    }
    if params.vars > MAX_VARS {
        return Err(GenError::TooManyVariables(params.vars));
    }
    if !(params.lambda.is_finite() && (0.0..=MAX_LAMBDA).contains(&params.lambda)) {
        return Err(GenError::BadLambda(params.lambda));
    }
    if !(0.0..=1.0).contains(&params.noise) {
        return Err(GenError::BadNoise(params.noise));
    }
    let n = params.vars;
    let mut rng = rng_for(params.seed, stream::GENERATOR);
    // λ = 0 is a legal (if dull) request; rand_distr rejects it.
    let poisson = if params.lambda > 0.0 {
        Poisson::new(params.lambda).ok()
    } else {
        None
    };
    let mut parents = Vec::with_capacity(n);
    parents.push(Vec::new());
    for i in 1..n {
        let k = poisson.as_ref().map_or(0.0, |p| p.sample(&mut rng));
        // k is a non-negative whole number; the cast saturates on huge draws.
        let k = (k as usize).min(i);
        let mut ps = rand::seq::index::sample(&mut rng, i, k).into_vec();
        ps.sort_unstable();
        parents.push(ps);
    }
    let curriculum = curriculum(&parents);
    Ok(RandomDomain {
        params: params.clone(),
        parents,
        curriculum,
    })
}

/// The reference's ancestor count: each parent contributes one plus its own
/// count, so an ancestor reached along several paths counts once per path.
/// This is the measure that reproduces the reference random domain's
/// curriculum (shared/data/reference-domains.json). Saturating, because on
/// very large graphs the path count can exceed `u64`.
pub fn ancestor_counts(parents: &[Vec<usize>]) -> Vec<u64> {
    let mut counts = vec![0u64; parents.len()];
    // Parents always have smaller indices, so one forward pass suffices.
    for i in 0..parents.len() {
        let mut c = 0u64;
        for &p in &parents[i] {
            c = c.saturating_add(1).saturating_add(counts[p]);
        }
        counts[i] = c;
    }
    counts
}

/// Non-root variables by ascending ancestor count (ties by index), every
/// second one, plus the last. When every variable is a root there is no
/// such order; the last variable alone is then the curriculum.
pub fn curriculum(parents: &[Vec<usize>]) -> Vec<usize> {
    let counts = ancestor_counts(parents);
    let mut order: Vec<usize> = (0..parents.len()).filter(|&i| counts[i] > 0).collect();
    order.sort_by_key(|&i| (counts[i], i));
    let Some(&last) = order.last() else {
        return vec![parents.len() - 1];
    };
    let mut cur: Vec<usize> = order[..order.len() - 1]
        .iter()
        .step_by(2)
        .copied()
        .collect();
    cur.push(last);
    cur
}

impl RandomDomain {
    pub fn goal(&self) -> usize {
        // `curriculum` is never empty (see [`curriculum`]).
        self.curriculum.last().copied().unwrap_or(0)
    }

    /// The domain's name: `random{N}_{all|any}`.
    pub fn name(&self) -> String {
        format!(
            "random{}_{}",
            self.params.vars,
            self.params.semantics.as_str()
        )
    }

    /// The command line that regenerates this domain.
    pub fn command(&self) -> String {
        let p = &self.params;
        format!(
            "hpdc gen random --vars {} --lambda {} --noise {} --semantics {} --seed {}",
            p.vars,
            p.lambda,
            p.noise,
            p.semantics.as_str(),
            p.seed
        )
    }

    /// The domain as canonical `.hpd` source: written plainly, then put
    /// through the canonical printer (`format`), so that `hpdc fmt --check`
    /// accepts it.
    pub fn to_source(&self) -> String {
        let raw = self.plain_source();
        // The plain text always parses; should the printer ever refuse it,
        // the plain text is still a valid file.
        crate::format::format_source(&raw).unwrap_or(raw)
    }

    fn plain_source(&self) -> String {
        let n = self.params.vars;
        let mut out = String::with_capacity(64 * n + 256);
        let sem = match self.params.semantics {
            Semantics::All => "all of its parents (a conjunction, as the paper's text)",
            Semantics::Any => "any of its parents (a disjunction, as the reference environment)",
        };
        let _ = writeln!(out, "// Generated by `{}`.", self.command());
        let _ = writeln!(
            out,
            "// A random task graph in the manner of the paper (Sec. V-C): skill s<i> sets v<i>"
        );
        let _ = writeln!(out, "// and needs {sem}.");
        let _ = writeln!(out, "domain {}", self.name());
        out.push('\n');
        out.push_str("state {\n");
        for i in 0..n {
            let _ = writeln!(out, "    v{i},");
        }
        out.push_str("}\n\n");
        let op = match self.params.semantics {
            Semantics::All => " & ",
            Semantics::Any => " | ",
        };
        for (i, ps) in self.parents.iter().enumerate() {
            if ps.is_empty() {
                let _ = writeln!(out, "skill s{i} {{ effect v{i} }}");
            } else {
                let cond = ps
                    .iter()
                    .map(|p| format!("v{p}"))
                    .collect::<Vec<_>>()
                    .join(op);
                let _ = writeln!(out, "skill s{i} {{\n    pre    {cond}\n    effect v{i}\n}}");
            }
        }
        out.push('\n');
        if self.params.noise > 0.0 {
            let _ = writeln!(out, "noise flip {}", self.params.noise);
            out.push('\n');
        }
        out.push_str("curriculum {\n");
        for &c in &self.curriculum {
            let _ = writeln!(out, "    v{c},");
        }
        out.push_str("}\n");
        let _ = writeln!(out, "goal v{}", self.goal());
        out
    }

    /// The domain as IR, without going through source (benchmarks, tests).
    pub fn to_domain(&self) -> Domain {
        let n = self.params.vars;
        let skills = self
            .parents
            .iter()
            .enumerate()
            .map(|(i, ps)| {
                let cond = if ps.is_empty() {
                    Condition::always(n)
                } else {
                    match self.params.semantics {
                        Semantics::All => Condition::from_cube(Cube::from_literals(
                            n,
                            ps.iter().map(|&p| (p, true)),
                        )),
                        Semantics::Any => Condition {
                            cubes: ps
                                .iter()
                                .map(|&p| Cube::from_literals(n, [(p, true)]))
                                .collect(),
                        },
                    }
                };
                Skill {
                    name: format!("s{i}"),
                    kind: SkillKind::Primitive(Primitive {
                        pre: Precondition::Known(cond),
                        effect: Effect::from_literals(n, [(i, true)]),
                        fail: 0.0,
                        belief: None,
                    }),
                }
            })
            .collect();
        Domain {
            name: self.name(),
            vars: (0..n).map(|i| format!("v{i}")).collect(),
            skills,
            noise: self.params.noise,
            start: Bits::zeros(n),
            curriculum: self
                .curriculum
                .iter()
                .map(|&c| Cube::from_literals(n, [(c, true)]))
                .collect(),
            goal: Some(Cube::from_literals(n, [(self.goal(), true)])),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parents_are_distinct_earlier_variables() {
        let d = random(&RandomParams {
            vars: 300,
            seed: 3,
            ..RandomParams::default()
        })
        .unwrap();
        assert!(d.parents[0].is_empty());
        for (i, ps) in d.parents.iter().enumerate() {
            assert!(ps.windows(2).all(|w| w[0] < w[1]), "sorted, distinct");
            assert!(ps.iter().all(|&p| p < i));
        }
        let mean = d.parents.iter().map(Vec::len).sum::<usize>() as f64 / 300.0;
        assert!((mean - 2.0).abs() < 0.3, "mean parents {mean}");
    }

    #[test]
    fn curriculum_is_every_second_by_ancestor_count_plus_last() {
        // v0 root; v1 <- v0 (1); v2 <- v1 (2); v3 <- v0, v2 (1 + 3 = 4);
        // v4 <- v0 (1).
        let parents = vec![vec![], vec![0], vec![1], vec![0, 2], vec![0]];
        assert_eq!(ancestor_counts(&parents), vec![0, 1, 2, 4, 1]);
        // order: v1, v4, v2, v3 → every second of [v1, v4, v2] + last.
        assert_eq!(curriculum(&parents), vec![1, 2, 3]);
        assert_eq!(curriculum(&[vec![], vec![]]), vec![1]);
    }

    #[test]
    fn bad_parameters_are_errors() {
        let bad = |f: fn(&mut RandomParams)| {
            let mut p = RandomParams::default();
            f(&mut p);
            random(&p).unwrap_err()
        };
        assert_eq!(bad(|p| p.vars = 0), GenError::NoVariables);
        assert!(matches!(bad(|p| p.lambda = -1.0), GenError::BadLambda(_)));
        assert!(matches!(
            bad(|p| p.lambda = f64::NAN),
            GenError::BadLambda(_)
        ));
        assert!(matches!(bad(|p| p.noise = 1.5), GenError::BadNoise(_)));
    }

    #[test]
    fn ir_matches_semantics() {
        let mut p = RandomParams {
            vars: 50,
            seed: 1,
            ..RandomParams::default()
        };
        for sem in [Semantics::All, Semantics::Any] {
            p.semantics = sem;
            let g = random(&p).unwrap();
            let d = g.to_domain();
            for (i, ps) in g.parents.iter().enumerate() {
                let Some(prim) = d.skills[i].as_primitive() else {
                    panic!("primitive")
                };
                let Precondition::Known(c) = &prim.pre else {
                    panic!("known")
                };
                if ps.len() >= 2 {
                    let one = Bits::from_indices(50, [ps[0]]);
                    assert_eq!(c.holds(&one), sem == Semantics::Any);
                    assert!(c.holds(&Bits::from_indices(50, ps.iter().copied())));
                }
            }
        }
    }
}
