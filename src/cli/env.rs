//! `hpdc env` (serve a file's simulator over the environment protocol) and
//! the `--env` options of `hpdc run` (learn from an external environment).
//!
//! What it is for: glue between the command line and `crate::env`: reading
//! `--env`, `--env-timeout` and `--env-log`, running the paper's loop in an
//! [`ExternalEnvironment`] with exit code 4 when the environment fails, and
//! serving a domain on standard input and output or TCP.
//!
//! What it must never do: panic on a closed pipe (`hpdc env`'s output is
//! written with errors handled, and a closed output ends it quietly), or
//! leave an environment process behind (it is closed on every path).

use super::exit;
use crate::env::server::{serve, ServeOptions, Served};
use crate::env::{EnvSpec, ExternalEnvironment, StderrSink};
use crate::ir::{Cube, Domain};
use crate::learn::curriculum::{self, Progress, RunOutcome, TrainConfig};
use crate::library::{ConditionModel, SkillLibrary};
use crate::sim::{SimError, Simulator};
use std::io::{self, BufReader, BufWriter, Write};
use std::net::TcpListener;
use std::path::PathBuf;
use std::sync::{Arc, Mutex};
use std::time::Duration;

/// Exit code: the external environment failed (shared/design/cli.md).
pub const ENVIRONMENT_FAILED: u8 = 4;

/// Arguments of `hpdc env`.
#[derive(clap::Args, Debug)]
#[command(after_help = "Examples:
  hpdc env examples/crafting.hpd --seed 3
  hpdc run examples/crafting.hpd --seed 3 --env 'hpdc env examples/crafting.hpd --seed 3'
  hpdc env examples/crafting.hpd --listen 127.0.0.1:7000

The protocol is described in docs/environment.md.")]
pub struct Args {
    /// The domain file; its conditions are the truth (`pre ?` is an error).
    pub file: PathBuf,
    /// Seed of the simulator's random stream (the one `hpdc run --seed N`
    /// uses in its built-in simulator).
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Serve on TCP at HOST:PORT instead of standard input and output, one
    /// connection at a time, each with a fresh simulator (port 0: any free
    /// port; the address is printed on standard error).
    #[arg(long, value_name = "HOST:PORT")]
    pub listen: Option<String>,
    /// Reply with `state_bits` (one 0/1 per variable) instead of the names
    /// of the true variables: cheaper for large domains.
    #[arg(long)]
    pub state_bits: bool,
}

/// `hpdc env`.
pub fn run(a: Args) -> u8 {
    let domain = match super::run::load_domain(&a.file, &[]) {
        Ok(d) => d,
        Err(code) => return code,
    };
    if let Err(e) = Simulator::validate(&domain) {
        eprintln!(
            "error: {e}\n  help: `hpdc env` serves the file's conditions as the truth; an \
             environment of your own can implement `pre ?` skills (docs/environment.md)"
        );
        return exit::INPUT;
    }
    let opts = ServeOptions {
        seed: a.seed,
        state_bits: a.state_bits,
    };
    match &a.listen {
        None => {
            let input = io::stdin().lock();
            let output = BufWriter::new(io::stdout().lock());
            match serve(&domain, opts, input, output) {
                Ok(served) => {
                    say_served("", served);
                    exit::OK
                }
                // The agent went away: nothing to say to it.
                Err(e) if e.kind() == io::ErrorKind::BrokenPipe => exit::OK,
                Err(e) => {
                    eprintln!("error: hpdc env: {e}");
                    exit::INPUT
                }
            }
        }
        Some(addr) => listen(&domain, opts, addr),
    }
}

/// The environment's log line at the end of a connection.
fn say_served(peer: &str, served: Served) {
    // A closed standard error must not end the server with a panic.
    let _ = writeln!(
        io::stderr(),
        "hpdc env:{peer} served {} episodes, {} steps",
        served.episodes,
        served.steps
    );
}

/// Serve TCP connections one at a time, forever.
fn listen(domain: &Domain, opts: ServeOptions, addr: &str) -> u8 {
    let listener = match TcpListener::bind(addr) {
        Ok(l) => l,
        Err(e) => return super::usage_error(format!("--listen {addr}: {e}")),
    };
    match listener.local_addr() {
        Ok(local) => eprintln!("hpdc env: listening on {local}"),
        Err(_) => eprintln!("hpdc env: listening on {addr}"),
    }
    for conn in listener.incoming() {
        let stream = match conn {
            Ok(s) => s,
            Err(e) => {
                eprintln!("hpdc env: accept: {e}");
                continue;
            }
        };
        let _ = stream.set_nodelay(true);
        let peer = stream
            .peer_addr()
            .map_or_else(|_| "?".to_string(), |p| p.to_string());
        let reader = match stream.try_clone() {
            Ok(r) => BufReader::new(r),
            Err(e) => {
                eprintln!("hpdc env: {peer}: {e}");
                continue;
            }
        };
        match serve(domain, opts, reader, BufWriter::new(stream)) {
            Ok(served) => say_served(&format!(" {peer}"), served),
            Err(e) => eprintln!("hpdc env: {peer}: {e}"),
        }
    }
    exit::OK
}

/// The `--env` options of `hpdc run`.
#[derive(clap::Args, Debug, Clone)]
pub struct EnvOptions {
    /// Learn from an external environment instead of the built-in
    /// simulator: a command (split like a shell would, no shell involved;
    /// it speaks the protocol on its standard input and output) or
    /// tcp://HOST:PORT. See docs/environment.md.
    #[arg(long, value_name = "CMD")]
    pub env: Option<String>,
    /// How long to wait for each reply of the environment.
    #[arg(long, value_name = "SECONDS", default_value_t = crate::env::DEFAULT_TIMEOUT_S)]
    pub env_timeout: f64,
    /// Write the environment's standard error to FILE instead of hpdc's.
    #[arg(long, value_name = "FILE")]
    pub env_log: Option<PathBuf>,
}

impl EnvOptions {
    /// The environment to learn from, `None` for the built-in simulator;
    /// `Err` is the usage exit code (the message is printed).
    pub fn spec(&self) -> Result<Option<EnvSpec>, u8> {
        let Some(text) = &self.env else {
            if self.env_log.is_some() {
                return Err(super::usage_error("--env-log needs --env"));
            }
            return Ok(None);
        };
        let t = self.env_timeout;
        if !(t.is_finite() && t > 0.0 && t <= 1e6) {
            return Err(super::usage_error(
                "--env-timeout takes a number of seconds in (0, 1000000]",
            ));
        }
        let stderr = match &self.env_log {
            None => StderrSink::Inherit,
            Some(path) => match std::fs::File::create(path) {
                Ok(f) => StderrSink::File(Arc::new(Mutex::new(f))),
                Err(e) => {
                    return Err(super::usage_error(format!(
                        "--env-log {}: {e}",
                        path.display()
                    )))
                }
            },
        };
        EnvSpec::parse(text, Duration::from_secs_f64(t), stderr)
            .map(Some)
            .map_err(super::usage_error)
    }
}

/// Why a run stopped, with its exit code.
#[derive(Debug)]
pub struct Failure {
    pub code: u8,
    pub message: String,
}

impl From<String> for Failure {
    fn from(message: String) -> Failure {
        Failure {
            code: exit::INPUT,
            message,
        }
    }
}

impl From<SimError> for Failure {
    fn from(e: SimError) -> Failure {
        let code = match e {
            SimError::Environment(_) => ENVIRONMENT_FAILED,
            _ => exit::INPUT,
        };
        Failure {
            code,
            message: e.to_string(),
        }
    }
}

/// The paper's loop once, acting in the environment of `spec` (started
/// for this run and closed after it, on every path).
pub fn run_in_environment(
    spec: &EnvSpec,
    domain: &Domain,
    library: SkillLibrary,
    model: &mut dyn ConditionModel,
    cfg: &TrainConfig,
    goal: &Cube,
    progress: &mut dyn FnMut(Progress),
) -> Result<RunOutcome, Failure> {
    let mut env = ExternalEnvironment::start(spec, domain)
        .map_err(|e| Failure::from(SimError::Environment(Box::new(e))))?;
    let needs = [
        (cfg.experiments > 0, "--experiments"),
        (cfg.random_start.is_some(), "--random-start"),
    ];
    if let Some((_, flag)) = needs.iter().find(|(on, _)| *on) {
        if !crate::sim::Environment::can_set_state(&env) {
            let declared = env.capabilities().join(", ");
            env.close();
            return Err(Failure {
                code: exit::USAGE,
                message: format!(
                    "{flag} puts the world in chosen states, and the environment `{}` does not \
                     declare the `set_state` capability (it declared: {})",
                    spec.name,
                    if declared.is_empty() {
                        "none"
                    } else {
                        &declared
                    }
                ),
            });
        }
    }
    let outcome = curriculum::Trainer::for_model(&*model)
        .run_in(domain, library, model, cfg, goal, progress, &mut env, None)?;
    env.close();
    Ok(outcome)
}
