//! Every integration test in one binary: one link of the crate and its
//! dependencies instead of one per file (see README, "Tests"). Each module
//! is one former `tests/NAME.rs`; the fixtures stay in `tests/fixtures/`.

mod advance;
mod baselines;
mod bench_cli;
/// How every module runs the built binary.
mod bin;
mod check;
mod ckpt;
mod cli_check;
mod cli_fuzz;
mod cli_io;
mod cond1k;
mod cond_learning;
mod conditions;
mod diff;
mod editors;
mod env;
mod explain_graph;
mod explore_known;
mod export;
mod export_checks;
mod fail1k;
mod format;
mod gen;
mod hpdc_profile;
mod kept;
mod layers;
mod lower;
mod lsp;
mod no_panic;
mod normal_form;
mod pddl;
mod plan;
mod profiles;
/// Shared by `plan` and `export`: the paper's domains built in code.
#[path = "../fixtures/plan/reference_domains.rs"]
mod reference_domains;
mod refine;
mod refine_memo;
mod run;
mod scale;
mod search;
mod steps;
mod syntax;
