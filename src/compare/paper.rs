//! The paper's Table II, transcribed.
//!
//! What it is for: the figure `hpdc bench` prints beside each measured cell.
//! Source: Morere, Ott, Ramos, "Learning to Plan Hierarchically from
//! Curriculum", RA-L 2019, Table II ("Results in terms of plan length |π|,
//! number of training episodes n_train, and planning time t_plan in
//! seconds"), as recorded in shared/data/paper-results.csv (copied to
//! tests/fixtures/bench/paper-results.csv; a test checks this table against
//! it). Method names are hpdc's (`baselines::NAMES`); the three
//! "Hierarchical" rows are told apart by the paper's "Learning skills" /
//! "Learning transitions" columns.
//!
//! What it must never do: hold anything but the paper's numbers ("--" in the
//! paper is `None`).

/// One cell group of Table II: a method on a domain.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PaperRow {
    pub method: &'static str,
    /// `crafting`, `baking` or `random100`.
    pub domain: &'static str,
    pub n_train: Option<f64>,
    pub plan_length: Option<f64>,
    pub t_plan_s: Option<f64>,
}

/// Table II, row by row, in the paper's order.
#[rustfmt::skip]
pub const TABLE_II: &[PaperRow] = &[
    PaperRow { method: "mcts-100", domain: "crafting", n_train: None, plan_length: Some(38.9), t_plan_s: Some(21.3) },
    PaperRow { method: "mcts-300", domain: "crafting", n_train: None, plan_length: Some(24.5), t_plan_s: Some(34.2) },
    PaperRow { method: "mcts-1000", domain: "crafting", n_train: None, plan_length: Some(27.2), t_plan_s: Some(115.6) },
    PaperRow { method: "rrt-1000", domain: "crafting", n_train: None, plan_length: Some(65.4), t_plan_s: Some(23.1) },
    PaperRow { method: "rrt-10000", domain: "crafting", n_train: None, plan_length: Some(45.4), t_plan_s: Some(123.6) },
    PaperRow { method: "q-learning", domain: "crafting", n_train: Some(580.0), plan_length: Some(70.9), t_plan_s: Some(0.039) },
    PaperRow { method: "dqn", domain: "crafting", n_train: Some(5000.0), plan_length: Some(94.9), t_plan_s: Some(0.480) },
    PaperRow { method: "goal-regression", domain: "crafting", n_train: None, plan_length: Some(24.1), t_plan_s: Some(0.0082) },
    PaperRow { method: "hierarchical-given", domain: "crafting", n_train: None, plan_length: Some(13.0), t_plan_s: Some(0.0384) },
    PaperRow { method: "hierarchical-learn-skills", domain: "crafting", n_train: Some(10.0), plan_length: Some(13.1), t_plan_s: Some(0.0328) },
    PaperRow { method: "hierarchical-learn-all", domain: "crafting", n_train: Some(62.8), plan_length: Some(13.7), t_plan_s: Some(0.1376) },
    PaperRow { method: "mcts-100", domain: "baking", n_train: None, plan_length: Some(73.0), t_plan_s: Some(68.1) },
    PaperRow { method: "mcts-300", domain: "baking", n_train: None, plan_length: Some(55.9), t_plan_s: Some(135.08) },
    PaperRow { method: "mcts-1000", domain: "baking", n_train: None, plan_length: Some(48.4), t_plan_s: Some(362.1) },
    PaperRow { method: "rrt-1000", domain: "baking", n_train: None, plan_length: Some(42.4), t_plan_s: Some(16.9) },
    PaperRow { method: "rrt-10000", domain: "baking", n_train: None, plan_length: Some(29.0), t_plan_s: Some(86.6) },
    PaperRow { method: "q-learning", domain: "baking", n_train: Some(5000.0), plan_length: Some(88.7), t_plan_s: Some(0.057) },
    PaperRow { method: "dqn", domain: "baking", n_train: Some(5000.0), plan_length: None, t_plan_s: None },
    PaperRow { method: "goal-regression", domain: "baking", n_train: None, plan_length: Some(39.5), t_plan_s: Some(0.0183) },
    PaperRow { method: "hierarchical-given", domain: "baking", n_train: None, plan_length: Some(24.0), t_plan_s: Some(0.104) },
    PaperRow { method: "hierarchical-learn-skills", domain: "baking", n_train: Some(17.0), plan_length: Some(25.0), t_plan_s: Some(0.0978) },
    PaperRow { method: "hierarchical-learn-all", domain: "baking", n_train: Some(96.0), plan_length: Some(29.3), t_plan_s: Some(0.3714) },
    PaperRow { method: "mcts-100", domain: "random100", n_train: None, plan_length: Some(44.0), t_plan_s: Some(65.3) },
    PaperRow { method: "mcts-300", domain: "random100", n_train: None, plan_length: Some(85.3), t_plan_s: Some(318.1) },
    PaperRow { method: "mcts-1000", domain: "random100", n_train: None, plan_length: Some(75.3), t_plan_s: Some(8584.0) },
    PaperRow { method: "rrt-1000", domain: "random100", n_train: None, plan_length: Some(64.8), t_plan_s: Some(12.7) },
    PaperRow { method: "rrt-10000", domain: "random100", n_train: None, plan_length: Some(45.7), t_plan_s: Some(87.1) },
    PaperRow { method: "q-learning", domain: "random100", n_train: Some(5000.0), plan_length: Some(51.7), t_plan_s: Some(0.129) },
    PaperRow { method: "dqn", domain: "random100", n_train: Some(5000.0), plan_length: None, t_plan_s: None },
    PaperRow { method: "goal-regression", domain: "random100", n_train: None, plan_length: Some(73.67), t_plan_s: Some(0.063) },
    PaperRow { method: "hierarchical-learn-skills", domain: "random100", n_train: Some(17.0), plan_length: Some(25.3), t_plan_s: Some(0.109) },
    PaperRow { method: "hierarchical-learn-all", domain: "random100", n_train: Some(96.1), plan_length: Some(28.7), t_plan_s: Some(0.340) },
];

/// The paper's figures for `method` on the paper's column `domain`.
pub fn lookup(method: &str, domain: &str) -> Option<&'static PaperRow> {
    TABLE_II
        .iter()
        .find(|r| r.method == method && r.domain == domain)
}
