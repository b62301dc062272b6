//! `hpdc learn FILE --from LOG.jsonl` (shared/design/cli.md): learn
//! conditions, and skills where the log holds learned-from curriculum
//! episodes, from logged interaction without any environment.
//!
//! What it is for: a robot's data, collected once with `run --log`, can be
//! learned again later with another learner or other settings. Every
//! logged step is shown to the condition learner in order, as the executor
//! showed it online (state before, skill, success), so with the settings of
//! the run that wrote the log the conditions learned are the run's. Each
//! learned-from training episode becomes a learned skill and every skill is
//! refined, as at the end of a training episode.
//!
//! What it must never do: start or need an environment, or skip a line it
//! cannot read (a malformed line is an error naming the file and line).

use super::args::{self, Diagnostics, Learner, SourceArgs};
use super::error::CliError;
use super::{load, out};
use crate::learn::conditions::{new_learner, LearnerKind, LearnerParams};
use crate::learn::curriculum::Trainer;
use crate::learn::log::{Entry, Reader};
use crate::learn::report::{condition_table, ConditionRow};
use crate::library::SkillLibrary;
use crate::sim::{rng_for, stream};
use std::io::BufRead;
use std::path::PathBuf;

/// Arguments of `hpdc learn`.
#[derive(clap::Args, Debug)]
#[command(after_help = "Examples:
  hpdc run examples/crafting.hpd --learn-conditions --log crafting.jsonl
  hpdc learn examples/crafting.hpd --from crafting.jsonl --export crafting-learned.hpd
  hpdc learn examples/crafting.hpd --from a.jsonl --from b.jsonl --condition-learner version-space

The log format is described in docs/checkpoint.md.")]
pub struct Args {
    /// The domain file the log was written against.
    pub file: PathBuf,
    /// An interaction log (`hpdc run --log`); repeatable, read in order.
    #[arg(long = "from", value_name = "LOG.jsonl", required = true)]
    pub from: Vec<PathBuf>,
    /// The condition learner.
    #[arg(long, value_enum, default_value = "omp-gmm")]
    pub condition_learner: Learner,
    /// Gaussian mixture components K of the omp-gmm learner (1 to 64).
    #[arg(long, default_value_t = 3, allow_negative_numbers = true, value_parser = args::usize_in::<1, 64>)]
    pub gmm_components: usize,
    /// OMP residual tolerance of the omp-gmm learner (0 to 10⁶).
    #[arg(long, default_value_t = 3.0, allow_negative_numbers = true, value_parser = args::tolerance)]
    pub omp_tolerance: f64,
    /// Distinct successes omp-gmm needs before it fits its mixture.
    #[arg(long, default_value_t = 2, allow_negative_numbers = true, value_parser = args::usize_in::<1, 1_000_000>)]
    pub gmm_min_successes: usize,
    /// omp-gmm learns from every step, repeated states included.
    #[arg(long)]
    pub every_sample: bool,
    /// version-space: the rate at which an outcome may be mislabelled
    /// (`hpdc run --label-noise`); the default is `run`'s default
    /// profile's, 0 (exact outcomes). A log of a `--profile paper` or
    /// `reference` run learns as online with 0.002. 0 to 0.5.
    #[arg(long, value_name = "RATE", default_value_t = 0.0, allow_negative_numbers = true, value_parser = args::label_noise)]
    pub label_noise: f64,
    /// Learn conditions only: ignore the log's learned-from episodes.
    #[arg(long)]
    pub no_learn_skills: bool,
    /// Seed of the learner's and skill learning's random choices (the
    /// run's `--seed`).
    #[arg(long, default_value_t = 0, allow_negative_numbers = true)]
    pub seed: u64,
    /// Write the learned skills and conditions as a `.hpd` library.
    #[arg(long, value_name = "LIB")]
    pub export: Option<PathBuf>,
    /// Print one JSON object instead of the human report.
    #[arg(long)]
    pub json: bool,
    #[command(flatten)]
    pub diagnostics: Diagnostics,
    #[command(flatten)]
    pub source: SourceArgs,
}

impl Args {
    pub fn error_format(&self) -> crate::check::MessageFormat {
        self.diagnostics.format_or(if self.json {
            crate::check::MessageFormat::Json
        } else {
            crate::check::MessageFormat::Human
        })
    }
}

/// `hpdc learn --json`.
#[derive(serde::Serialize)]
struct Learned {
    domain: String,
    steps: usize,
    episodes_learned_from: usize,
    learned_skills: usize,
    conditions: Vec<ConditionRow>,
}

pub fn run(a: Args) -> Result<(), CliError> {
    // A log may be of a world with `pre ?`: nothing here simulates.
    let input = load::load(&a.file, &[], &a.source, &a.diagnostics, load::Purpose::Read)?;
    if let Some(path) = &a.export {
        load::check_output("--export", path, &load::input_paths(&input))?;
    }
    let domain = &input.domain;
    let params = LearnerParams {
        components: a.gmm_components,
        omp_tolerance: a.omp_tolerance,
        min_successes: a.gmm_min_successes,
        every_sample: a.every_sample,
        seed: a.seed,
        noise_rate: a.label_noise,
        ..LearnerParams::default()
    };
    let kind = match a.condition_learner {
        Learner::OmpGmm => LearnerKind::OmpGmm,
        Learner::VersionSpace => LearnerKind::VersionSpace,
    };
    super::memory::check_learner(kind, domain, &a.file.display().to_string(), true)?;
    let mut model = new_learner(kind, domain, &params);
    let mut library = SkillLibrary::from_domain(domain);
    let mut trainer = Trainer::for_model(&*model);
    let mut rng = rng_for(a.seed, stream::AGENT);
    let mut counts = [0; 4];
    let reader = Reader::new(domain);
    let (mut steps, mut episodes) = (0, 0);
    for path in &a.from {
        let name = path.display().to_string();
        // A log is a regular file: a device or pipe could block forever
        // (`/dev/stdin`) or never end (`/dev/zero`, `/dev/full`).
        if std::fs::metadata(path).is_ok_and(|m| !m.is_file()) {
            return Err(CliError::input(
                "hpd::log_unreadable",
                format!("cannot read {name}: it is not a regular file (a device, pipe or socket)"),
            )
            .in_file(&name));
        }
        let file = std::fs::File::open(path).map_err(|e| {
            CliError::input("hpd::log_unreadable", format!("cannot read {name}: {e}"))
                .in_file(&name)
        })?;
        for (i, line) in std::io::BufReader::new(file).lines().enumerate() {
            let line = line.map_err(|e| {
                CliError::input(
                    "hpd::log_unreadable",
                    format!("{name}:{}: cannot read: {e}", i + 1),
                )
                .in_file(&name)
            })?;
            let entry = reader.line(&line).map_err(|why| {
                CliError::input("hpd::bad_log_line", format!("{name}:{}: {why}", i + 1))
                    .in_file(&name)
                    .with_help(
                        "every line of an interaction log is one JSON object as `hpdc run \
                         --log` writes it (docs/checkpoint.md), against this domain",
                    )
            })?;
            match entry {
                None | Some(Entry::Episode) => {}
                Some(Entry::Step {
                    skill,
                    before,
                    success,
                }) => {
                    model.observe(skill, &before, success);
                    steps += 1;
                }
                Some(Entry::Learned {
                    goal,
                    start,
                    steps: learned,
                }) => {
                    if !a.no_learn_skills {
                        trainer.learn_steps(
                            domain,
                            &mut library,
                            &*model,
                            &start,
                            &goal,
                            &learned,
                            &mut rng,
                            &mut counts,
                        );
                        episodes += 1;
                    }
                }
            }
        }
    }
    let conditions = condition_table(domain, &*model);
    if let Some(path) = &a.export {
        let library_dir = path.parent().unwrap_or(std::path::Path::new(""));
        let learner = match a.condition_learner {
            Learner::OmpGmm => "omp-gmm",
            Learner::VersionSpace => "version-space",
        };
        let logs: Vec<String> = a
            .from
            .iter()
            .map(|p| crate::export::relative_path(library_dir, p))
            .collect();
        let settings: Vec<(String, String)> = [
            ("seed", a.seed.to_string()),
            ("from", logs.join(", ")),
            ("condition-learner", learner.to_string()),
            ("gmm-components", a.gmm_components.to_string()),
            ("omp-tolerance", a.omp_tolerance.to_string()),
            ("gmm-min-successes", a.gmm_min_successes.to_string()),
            (
                "every-sample",
                if a.every_sample { "on" } else { "off" }.to_string(),
            ),
            (
                "learn-skills",
                if a.no_learn_skills { "off" } else { "on" }.to_string(),
            ),
        ]
        .into_iter()
        .map(|(k, v)| (k.to_string(), v))
        .collect();
        let mut opts =
            crate::export::ExportOptions::new(&a.file, path, None).with_settings(&settings);
        let quote =
            |x: &str| shlex::try_quote(x).map_or_else(|_| x.to_string(), |q| q.into_owned());
        let mut cmd = vec![
            "hpdc".to_string(),
            "learn".to_string(),
            quote(&opts.use_path),
        ];
        for log in &logs {
            cmd.extend(["--from".to_string(), quote(log)]);
        }
        cmd.extend(["--condition-learner".to_string(), learner.to_string()]);
        cmd.extend(["--seed".to_string(), a.seed.to_string()]);
        if a.no_learn_skills {
            cmd.push("--no-learn-skills".to_string());
        }
        cmd.extend(["--export".to_string(), "FILE".to_string()]);
        opts.command = Some(cmd.join(" "));
        let parsed = crate::syntax::parse(&input.sources.get(input.root).text);
        opts.domain_fingerprint = Some(crate::format::fingerprint(&parsed.file));
        crate::export::write_library(path, domain, &library, Some(&*model), &opts).map_err(
            |e| match e {
                crate::export::ExportError::Write(w) => CliError::Write(w),
                other => {
                    CliError::input("hpd::export_failed", other.to_string()).with_help(other.help())
                }
            },
        )?;
        out::note(&format!("wrote {}", path.display()))?;
    }
    let result = Learned {
        domain: domain.name.clone(),
        steps,
        episodes_learned_from: episodes,
        learned_skills: crate::learn::report::skill_table(domain, &library).len(),
        conditions,
    };
    let text = if a.json {
        serde_json::to_string_pretty(&result)
            .map(|s| s + "\n")
            .map_err(|e| CliError::input("hpd::internal", format!("cannot write JSON: {e}")))?
    } else {
        human(&result)
    };
    out::stdout(&text)
}

fn human(r: &Learned) -> String {
    let n = |k: usize, what: &str| format!("{k} {what}{}", if k == 1 { "" } else { "s" });
    let mut out = format!(
        "learned from {} and {} of `{}`: {}\n\n\
         Learned conditions (* where they differ from the truth):\n",
        n(r.steps, "logged step"),
        n(r.episodes_learned_from, "learned-from episode"),
        r.domain,
        n(r.learned_skills, "skill")
    );
    let rows: Vec<Vec<String>> = r
        .conditions
        .iter()
        .map(|c| {
            vec![
                if c.differs { "*".into() } else { String::new() },
                c.skill.clone(),
                c.learned.clone(),
                c.truth.clone(),
            ]
        })
        .collect();
    out.push_str(&crate::table::render(
        &["", "skill", "learned", "true"],
        &rows,
        crate::table::Style {
            indent: "  ",
            rule: true,
        },
    ));
    out
}
