//! `hpdc gen` (shared/design/cli.md): write generated domains as `.hpd`.

use crate::gen::{self, RandomParams, Semantics};
use std::io::Write as _;
use std::path::{Path, PathBuf};

/// Arguments of `hpdc gen`.
#[derive(clap::Args, Debug)]
#[command(
    after_help = "Example:\n  hpdc gen random --vars 100 --lambda 2 --noise 0.2 --semantics all --seed 0 -o random100-all.hpd"
)]
pub struct Args {
    #[command(subcommand)]
    pub kind: Kind,
}

#[derive(clap::Subcommand, Debug)]
pub enum Kind {
    /// A random task graph in the paper's manner (Sec. V-C).
    Random(RandomArgs),
}

/// Arguments of `hpdc gen random`.
#[derive(clap::Args, Debug)]
#[command(
    after_help = "Example:\n  hpdc gen random --vars 100 --semantics any --seed 0 -o random100-any.hpd"
)]
pub struct RandomArgs {
    /// Number of variables (and skills), at least 1.
    #[arg(long)]
    pub vars: usize,
    /// Mean number of parents of a variable (Poisson), >= 0.
    #[arg(long, default_value_t = 2.0, allow_negative_numbers = true)]
    pub lambda: f64,
    /// Probability of the paper's noise g after every step, in [0, 1].
    #[arg(long, default_value_t = 0.2, allow_negative_numbers = true)]
    pub noise: f64,
    /// `all`: a conjunction of the parents (the paper's text); `any`: a
    /// disjunction (the reference environment).
    #[arg(long, value_enum, default_value_t = Semantics::All)]
    pub semantics: Semantics,
    /// Every random choice derives from it.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Write here (atomically) instead of stdout.
    #[arg(short, long)]
    pub output: Option<PathBuf>,
}

pub fn run(args: Args) -> u8 {
    match args.kind {
        Kind::Random(a) => run_random(a),
    }
}

fn run_random(a: RandomArgs) -> u8 {
    let params = RandomParams {
        vars: a.vars,
        lambda: a.lambda,
        noise: a.noise,
        semantics: a.semantics,
        seed: a.seed,
    };
    let domain = match gen::random(&params) {
        Ok(d) => d,
        Err(e) => return super::usage_error(e),
    };
    let text = domain.to_source();
    match &a.output {
        None => {
            let mut out = std::io::stdout().lock();
            if out
                .write_all(text.as_bytes())
                .and_then(|_| out.flush())
                .is_err()
            {
                // A closed pipe (`| head`) is not an error of ours.
                return super::exit::OK;
            }
            super::exit::OK
        }
        Some(path) => match write_atomically(path, text.as_bytes()) {
            Ok(()) => super::exit::OK,
            Err(e) => {
                eprintln!("error: cannot write {}: {e}", path.display());
                super::exit::INPUT
            }
        },
    }
}

/// Write to a temporary file beside `path`, then rename over it, so a
/// reader never sees half a file and an old file is never lost to a failed
/// write.
pub fn write_atomically(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    };
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "out".to_string());
    let tmp = dir.join(format!(".{name}.tmp-{}", std::process::id()));
    let result = (|| {
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()?;
        std::fs::rename(&tmp, path)
    })();
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result
}
