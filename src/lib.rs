//! hpdc: a compiler and toolchain for `.hpd` planning domains, after
//! "Learning to Plan Hierarchically from Curriculum" (Morere, Ott, Ramos,
//! RA-L 2019). The modules are the pipeline, in order; ARCHITECTURE.md
//! describes each stage and the invariants at its boundary.

/// Source text → AST, with every syntax error (never fails).
pub mod syntax;
/// AST → diagnostics: name resolution across `use`, every contract check.
pub mod check;
/// AST → canonical `.hpd` text (`hpdc fmt`, and export).
pub mod format;
/// Checked AST → IR.
pub mod lower;
/// The compact bitset IR.
pub mod ir;
/// The environment: the paper's transition `T = g ∘ f`.
pub mod sim;
/// The skill library the planner chooses from: primitives, written and learned composites.
pub mod library;
/// Algorithm 1: hierarchical goal regression, lazy plans, the executor.
pub mod plan;
/// Learning: skills from curriculum, refinement (Algorithm 2), conditions.
pub mod learn;
/// Learned library → canonical `.hpd` source.
pub mod export;
/// The paper's baselines (MCTS, RRT, Q-learning, DQN, goal regression).
pub mod baselines;
/// Domain generators (`hpdc gen random`).
pub mod gen;
/// Methods × domains × seeds, against the paper's Table II (`hpdc bench`).
pub mod compare;
/// The command line.
pub mod cli;
