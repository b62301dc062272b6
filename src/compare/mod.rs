//! `hpdc bench`: methods × domains × seeds, against the paper's Table II.
//!
//! What it is for: resolving domain names to the shipped examples (or any
//! `.hpd` path), running every (method, domain, run) cell — in parallel on a
//! local rayon pool — and summarising each (method, domain) as the paper
//! does: success rate, n_train over all runs, |π| and t_plan (the test
//! episode's wall time) over the successful runs, each mean ± sd, with the
//! paper's figure beside it ([`paper`]).
//!
//! What it must never do: let a cell's result depend on anything but its
//! method, domain and seed (no shared generator, no scheduling effects: the
//! same command gives the same numbers whatever `--jobs`), or print in hash
//! order.

pub mod paper;
pub mod reference;

use crate::baselines::{self, Config, MethodResult};
use crate::ir::{Condition, Cube, Domain, Precondition, SkillKind};
use rayon::prelude::*;
use serde::Serialize;
use std::path::{Path, PathBuf};

/// The domain names `hpdc bench` knows, with their example files and the
/// paper's column they are compared with.
///
/// `random100` is the reference's own setup behind the paper's random
/// column: the simulator evaluates each condition as "any parent true"
/// (random100-any.hpd) while the agent is handed "all parents true"
/// (random100-all.hpd) as its belief (shared/design/reference-behaviour.md,
/// "Domains and noise"). `random100-any` and `random100-all` are each
/// consistent on their own.
pub const DOMAINS: &[(&str, &str, Option<&str>)] = &[
    ("crafting", "crafting.hpd", Some("crafting")),
    ("baking", "baking.hpd", Some("baking")),
    ("drawer", "drawer.hpd", None),
    ("random100", "random100-any.hpd", Some("random100")),
    ("random100-any", "random100-any.hpd", Some("random100")),
    ("random100-all", "random100-all.hpd", Some("random100")),
];

/// A domain ready to bench.
#[derive(Debug, Clone)]
pub struct BenchDomain {
    /// As given on the command line.
    pub name: String,
    /// The paper's Table II column it is compared with, if any.
    pub paper_column: Option<&'static str>,
    pub domain: Domain,
    /// The domain with its expert library (`<stem>-expert.hpd` beside the
    /// file, loaded as `--skills`), for `hierarchical-given`; `None` when
    /// there is no such file.
    pub with_expert: Option<Domain>,
}

/// Why a domain name could not be turned into a domain.
#[derive(Debug)]
pub enum DomainError {
    /// Not a known name and not a `.hpd` path: a usage error.
    Unknown(String),
    /// The file could not be loaded: its diagnostics.
    Load(Box<crate::lower::Failure>),
}

/// The valid names, for usage errors.
pub fn domain_names() -> Vec<&'static str> {
    DOMAINS.iter().map(|d| d.0).collect()
}

/// Where the shipped examples are: `--examples DIR`, else `./examples` if
/// it holds the file, else the crate's own `examples/` (compile-time path).
pub fn example_path(file: &str, examples: Option<&Path>) -> PathBuf {
    if let Some(dir) = examples {
        return dir.join(file);
    }
    let local = Path::new("examples").join(file);
    if local.exists() {
        return local;
    }
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("examples")
        .join(file)
}

/// Resolve a `--domains` entry: a known name or a path to a `.hpd` file.
pub fn resolve_domain(name: &str, examples: Option<&Path>) -> Result<BenchDomain, DomainError> {
    let (path, column) = if let Some(&(_, file, column)) = DOMAINS.iter().find(|d| d.0 == name) {
        (example_path(file, examples), column)
    } else if name.ends_with(".hpd") || name.contains(std::path::MAIN_SEPARATOR) {
        (PathBuf::from(name), None)
    } else {
        return Err(DomainError::Unknown(name.to_string()));
    };
    let mut domain = load_domain(&path)?;
    if name == "random100" {
        let believed = load_domain(&example_path("random100-all.hpd", examples))?;
        domain = with_beliefs(domain, &believed);
    }
    let expert = path
        .file_stem()
        .map(|s| path.with_file_name(format!("{}-expert.hpd", s.to_string_lossy())))
        .filter(|p| p.exists() && path.exists());
    let with_expert = match expert {
        Some(lib) => Some(
            crate::lower::load(&path, &[lib])
                .and_then(crate::lower::Loaded::for_simulation)
                .map(|l| l.domain)
                .map_err(|f| DomainError::Load(Box::new(f)))?,
        ),
        None => None,
    };
    Ok(BenchDomain {
        name: name.to_string(),
        paper_column: column,
        domain,
        with_expert,
    })
}

/// Load a `.hpd` file as IR with `lower::load`, for the simulator (a
/// `pre ?` is an error).
fn load_domain(path: &Path) -> Result<Domain, DomainError> {
    crate::lower::load(path, &[])
        .and_then(crate::lower::Loaded::for_simulation)
        .map(|l| l.domain)
        .map_err(|f| DomainError::Load(Box::new(f)))
}

/// `truth` with every primitive's agent-side belief set to `believed`'s
/// precondition of the skill of the same name (the simulator keeps
/// `truth`'s).
pub fn with_beliefs(mut truth: Domain, believed: &Domain) -> Domain {
    for s in &mut truth.skills {
        let Some(b) = believed.skills.iter().find(|b| b.name == s.name) else {
            continue;
        };
        if let (SkillKind::Primitive(p), Some(bp)) = (&mut s.kind, b.as_primitive()) {
            if let Precondition::Known(c) = &bp.pre {
                p.belief = Some(c.clone());
            }
        }
    }
    truth
}

/// The same graph with every disjunction of single literals read as their
/// conjunction (the paper's "all" semantics).
pub fn as_conjunctive(mut d: Domain) -> Domain {
    let n = d.num_vars();
    for s in &mut d.skills {
        if let SkillKind::Primitive(p) = &mut s.kind {
            if let Precondition::Known(c) = &p.pre {
                let mut all = Cube::empty(n);
                for k in &c.cubes {
                    all = all.union(k);
                }
                p.pre = Precondition::Known(Condition::from_cube(all));
            }
        }
    }
    d
}

/// One (method, domain, run) of the bench.
#[derive(Debug, Clone, Serialize)]
pub struct Cell {
    pub method: String,
    pub domain: String,
    pub seed: u64,
    pub result: Result<MethodResult, String>,
}

/// Run every cell: for each domain, each method, runs with seeds
/// `seed..seed + runs`. `jobs` threads (1 = in this thread); the order of
/// the result is the order of the loops, whatever the scheduling.
pub fn run_cells(
    methods: &[String],
    domains: &[BenchDomain],
    runs: usize,
    seed: u64,
    config: &Config,
    jobs: usize,
    on_done: &(dyn Fn() + Sync),
) -> Vec<Cell> {
    let mut plan = Vec::new();
    for (di, _) in domains.iter().enumerate() {
        for m in methods {
            for r in 0..runs as u64 {
                plan.push((di, m.as_str(), seed.wrapping_add(r)));
            }
        }
    }
    let run_one = |&(di, m, s): &(usize, &str, u64)| -> Cell {
        let d = &domains[di];
        // Only our method with given skills plans with the expert library.
        let domain = if m == "hierarchical-given" {
            d.with_expert.as_ref()
        } else {
            Some(&d.domain)
        };
        let result = match (baselines::by_name(m, config), domain) {
            (Some(method), Some(domain)) => method.run(domain, s).map_err(|e| e.to_string()),
            (Some(_), None) => Err(format!(
                "no expert library ({}-expert.hpd) for `{}`",
                d.name, d.name
            )),
            (None, _) => Err(format!("unknown method `{m}`")),
        };
        on_done();
        Cell {
            method: m.to_string(),
            domain: d.name.clone(),
            seed: s,
            result,
        }
    };
    if jobs <= 1 {
        return plan.iter().map(run_one).collect();
    }
    match rayon::ThreadPoolBuilder::new().num_threads(jobs).build() {
        Ok(pool) => pool.install(|| plan.par_iter().map(run_one).collect()),
        Err(_) => plan.iter().map(run_one).collect(),
    }
}

/// Mean and sample standard deviation.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Stat {
    pub mean: f64,
    pub sd: f64,
}

impl Stat {
    pub fn of(xs: &[f64]) -> Option<Stat> {
        if xs.is_empty() {
            return None;
        }
        let n = xs.len() as f64;
        let mean = xs.iter().sum::<f64>() / n;
        let sd = if xs.len() > 1 {
            (xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0)).sqrt()
        } else {
            0.0
        };
        Some(Stat { mean, sd })
    }
}

/// The paper's figures for a summary row.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct PaperFigures {
    pub n_train: Option<f64>,
    pub plan_length: Option<f64>,
    pub t_plan_s: Option<f64>,
}

/// One (method, domain) of the table.
#[derive(Debug, Clone, Serialize)]
pub struct Summary {
    pub method: String,
    pub domain: String,
    pub runs: usize,
    pub successes: usize,
    pub success_rate: f64,
    /// Over every run that reports it.
    pub n_train: Option<Stat>,
    /// Over the successful runs.
    pub plan_length: Option<Stat>,
    /// The test episode's wall time, over the successful runs (the paper's
    /// t_plan).
    pub t_plan_s: Option<Stat>,
    /// Time spent choosing skills in it, over the successful runs.
    pub plan_time_s: Option<Stat>,
    pub paper: Option<PaperFigures>,
    /// Why the method could not run here (e.g. not available yet).
    pub error: Option<String>,
}

/// Group cells by (method, domain), in cell order.
pub fn summarise(cells: &[Cell], domains: &[BenchDomain]) -> Vec<Summary> {
    let mut out: Vec<Summary> = Vec::new();
    let mut groups: Vec<(String, String, Vec<&Cell>)> = Vec::new();
    for c in cells {
        match groups.last_mut() {
            Some((m, d, v)) if *m == c.method && *d == c.domain => v.push(c),
            _ => groups.push((c.method.clone(), c.domain.clone(), vec![c])),
        }
    }
    for (method, domain, cs) in groups {
        let ok: Vec<&MethodResult> = cs
            .iter()
            .filter_map(|c| c.result.as_ref().ok())
            .filter(|r| r.goal_reached)
            .collect();
        let all: Vec<&MethodResult> = cs.iter().filter_map(|c| c.result.as_ref().ok()).collect();
        let error = cs.iter().find_map(|c| c.result.as_ref().err().cloned());
        let column = domains
            .iter()
            .find(|d| d.name == domain)
            .and_then(|d| d.paper_column);
        let paper = column
            .and_then(|col| paper::lookup(&method, col))
            .map(|r| PaperFigures {
                n_train: r.n_train,
                plan_length: r.plan_length,
                t_plan_s: r.t_plan_s,
            });
        let pick =
            |f: fn(&MethodResult) -> f64| Stat::of(&ok.iter().map(|r| f(r)).collect::<Vec<_>>());
        out.push(Summary {
            runs: cs.len(),
            successes: ok.len(),
            success_rate: ok.len() as f64 / cs.len().max(1) as f64,
            n_train: Stat::of(&all.iter().filter_map(|r| r.n_train).collect::<Vec<_>>()),
            plan_length: pick(|r| r.plan_length),
            t_plan_s: pick(|r| r.episode_time_s),
            plan_time_s: pick(|r| r.plan_time_s),
            paper,
            error,
            method,
            domain,
        });
    }
    out
}

fn fmt_count(s: Option<Stat>) -> String {
    s.map_or("-".to_string(), |s| format!("{:.1} ± {:.1}", s.mean, s.sd))
}

fn fmt_secs(t: f64) -> String {
    if t == 0.0 {
        "0".to_string()
    } else if t >= 1.0 {
        format!("{t:.2}")
    } else if t >= 1e-3 {
        format!("{t:.4}")
    } else {
        format!("{t:.1e}")
    }
}

fn fmt_time(s: Option<Stat>) -> String {
    s.map_or("-".to_string(), |s| {
        format!("{} ± {}", fmt_secs(s.mean), fmt_secs(s.sd))
    })
}

fn fmt_paper(x: Option<f64>) -> String {
    x.map_or("-".to_string(), |x| format!("{x}"))
}

/// The human table: one line per (method, domain), paper figures beside.
pub fn table(summaries: &[Summary]) -> String {
    let header = [
        "method",
        "domain",
        "ok",
        "n_train",
        "paper",
        "|π|",
        "paper",
        "t_plan (s)",
        "paper",
    ];
    let mut rows: Vec<Vec<String>> = vec![header.iter().map(|s| s.to_string()).collect()];
    let mut notes = Vec::new();
    for s in summaries {
        let p = s.paper;
        if let Some(e) = &s.error {
            if s.successes == 0 && s.n_train.is_none() {
                notes.push(format!("{} on {}: {e}", s.method, s.domain));
            }
        }
        rows.push(vec![
            s.method.clone(),
            s.domain.clone(),
            format!("{}/{}", s.successes, s.runs),
            fmt_count(s.n_train),
            fmt_paper(p.and_then(|p| p.n_train)),
            fmt_count(s.plan_length),
            fmt_paper(p.and_then(|p| p.plan_length)),
            fmt_time(s.t_plan_s),
            fmt_paper(p.and_then(|p| p.t_plan_s)),
        ]);
    }
    let cols = header.len();
    let widths: Vec<usize> = (0..cols)
        .map(|c| rows.iter().map(|r| r[c].chars().count()).max().unwrap_or(0))
        .collect();
    let mut out = String::new();
    for r in &rows {
        let line: Vec<String> = r
            .iter()
            .enumerate()
            .map(|(c, x)| format!("{x}{}", " ".repeat(widths[c] - x.chars().count())))
            .collect();
        out.push_str(line.join("  ").trim_end());
        out.push('\n');
    }
    if !notes.is_empty() {
        out.push('\n');
        for n in notes {
            out.push_str(&n);
            out.push('\n');
        }
    }
    out.push_str(
        "\nn_train over all runs; |π| and t_plan (wall time of the test episode) over the \
         successful runs; paper: Table II of Morere et al. (RA-L 2019).\n",
    );
    out
}

/// CSV: one line per (method, domain).
pub fn csv(summaries: &[Summary]) -> String {
    let mut out = String::from(
        "method,domain,runs,successes,n_train_mean,n_train_sd,plan_length_mean,plan_length_sd,\
         t_plan_s_mean,t_plan_s_sd,plan_time_s_mean,paper_n_train,paper_plan_length,paper_t_plan_s,error\n",
    );
    let num = |x: Option<f64>| x.map_or(String::new(), |x| format!("{x}"));
    for s in summaries {
        let p = s.paper;
        let e = s.error.as_deref().unwrap_or("").replace('"', "'");
        out.push_str(&format!(
            "{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}\n",
            s.method,
            s.domain,
            s.runs,
            s.successes,
            num(s.n_train.map(|x| x.mean)),
            num(s.n_train.map(|x| x.sd)),
            num(s.plan_length.map(|x| x.mean)),
            num(s.plan_length.map(|x| x.sd)),
            num(s.t_plan_s.map(|x| x.mean)),
            num(s.t_plan_s.map(|x| x.sd)),
            num(s.plan_time_s.map(|x| x.mean)),
            num(p.and_then(|p| p.n_train)),
            num(p.and_then(|p| p.plan_length)),
            num(p.and_then(|p| p.t_plan_s)),
            if e.is_empty() {
                String::new()
            } else {
                format!("\"{e}\"")
            },
        ));
    }
    out
}

/// The JSON report: settings, summaries, and every run.
#[derive(Debug, Serialize)]
pub struct Report<'a> {
    pub runs: usize,
    pub seed: u64,
    pub quick: bool,
    pub config: &'a Config,
    pub results: &'a [Summary],
    pub cells: Vec<JsonCell<'a>>,
}

/// One run in the JSON report.
#[derive(Debug, Serialize)]
pub struct JsonCell<'a> {
    pub method: &'a str,
    pub domain: &'a str,
    pub seed: u64,
    #[serde(flatten)]
    pub result: Option<&'a MethodResult>,
    pub error: Option<&'a str>,
}

pub fn json_cells(cells: &[Cell]) -> Vec<JsonCell<'_>> {
    cells
        .iter()
        .map(|c| JsonCell {
            method: &c.method,
            domain: &c.domain,
            seed: c.seed,
            result: c.result.as_ref().ok(),
            error: c.result.as_ref().err().map(String::as_str),
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn stat_is_mean_and_sample_sd() {
        let s = Stat::of(&[1.0, 2.0, 3.0]).unwrap();
        assert!((s.mean - 2.0).abs() < 1e-12 && (s.sd - 1.0).abs() < 1e-12);
        assert_eq!(Stat::of(&[]), None);
    }

    #[test]
    fn reference_domains_build() {
        let json = std::fs::read_to_string(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/tests/fixtures/bench/reference-domains.json"
        ))
        .unwrap();
        for name in ["crafting", "baking", "drawer", "random100"] {
            let d = reference::domain(&json, name).unwrap();
            assert_eq!(d.skills.len(), d.num_vars(), "{name}");
            assert!(d.goal.is_some());
        }
    }
}
