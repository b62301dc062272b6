//! hpdc: a compiler and toolchain for `.hpd` planning domains, after
//! "Learning to Plan Hierarchically from Curriculum" (Morere, Ott, Ramos,
//! RA-L 2019). The modules are the pipeline, in order; ARCHITECTURE.md
//! describes each stage and the invariants at its boundary.

/// The paper's baselines (MCTS, RRT, Q-learning, DQN, goal regression).
pub mod baselines;
/// AST → diagnostics: name resolution across `use`, every contract check.
pub mod check;
/// The command line.
pub mod cli;
/// Methods × domains × seeds, against the paper's Table II (`hpdc bench`).
pub mod compare;
/// The semantic difference of two libraries or domains (`hpdc diff`).
pub mod diff;
/// External environments: the protocol client and `hpdc env`'s server.
pub mod env;
/// Learned library → canonical `.hpd` source.
pub mod export;
/// AST → canonical `.hpd` text (`hpdc fmt`, and export).
pub mod format;
/// Domain generators (`hpdc gen random`).
pub mod gen;
/// The compact bitset IR.
pub mod ir;
/// Learning: skills from curriculum, refinement (Algorithm 2), conditions.
pub mod learn;
/// The skill library the planner chooses from: primitives, written and learned composites.
pub mod library;
/// Checked AST → IR.
pub mod lower;
/// The language server (`hpdc lsp`): the checker's knowledge in editors.
pub mod lsp;
/// Portable `exp` and `ln` (the same bits on every machine).
pub mod math;
/// Writing output files atomically, safely (fmt, export, gen -o).
pub mod outfile;
/// PDDL in (`import pddl`), PDDL and HDDL out, plans in PDDL's words.
pub mod pddl;
/// Algorithm 1: hierarchical goal regression, lazy plans, the executor.
pub mod plan;
/// A learning session: the typed run spec, its profiles, and the one
/// function that runs it (`run`, `run --env`, the bench's hierarchical rows).
pub mod session;
/// The environment: the paper's transition `T = g ∘ f`.
pub mod sim;
/// Mean and sample standard deviation of a series, for reports.
pub mod stats;
/// Source text → AST, with every syntax error (never fails).
pub mod syntax;
/// Plain-text tables for reports.
pub mod table;
/// Test oracles and comparison switches (never used by the agent).
pub mod testing;
