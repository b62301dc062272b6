//! `hpdc env` (serve a file's simulator over the environment protocol) and
//! the `--env` options of `hpdc run` (learn from an external environment).
//!
//! What it is for: glue between the command line and `crate::env`: reading
//! `--env`, `--env-timeout` and `--env-log`, running the paper's loop in an
//! [`ExternalEnvironment`] (its failure is [`CliError::Environment`], exit
//! 4), and serving a domain on standard input and output or TCP.
//!
//! What it must never do: panic on a closed pipe (`hpdc env` writes through
//! `out`: a closed output ends it quietly), or leave an environment process
//! behind (it is closed, or dropped and so ended, on every path).

use super::args::{Diagnostics, SourceArgs};
use super::error::CliError;
use super::{load, out};
use crate::env::server::{serve, ServeOptions, Served};
use crate::env::{EnvSpec, ExternalEnvironment, StderrSink};
use crate::ir::{Cube, Domain};
use crate::learn::curriculum::Progress;
use crate::session::{self, RunSpec, Session, World};
use crate::sim::SimError;
use std::io::{self, BufReader, BufWriter};
use std::net::TcpListener;
use std::path::PathBuf;
use std::sync::{Arc, Mutex};
use std::time::Duration;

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
    #[arg(long, default_value_t = 0, allow_negative_numbers = true)]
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
    #[command(flatten)]
    pub diagnostics: Diagnostics,
    #[command(flatten)]
    pub source: SourceArgs,
}

/// `hpdc env`.
pub fn run(a: Args) -> Result<(), CliError> {
    // The file's conditions are the truth served: `pre ?` has none, and is
    // the same located diagnostic as in `run` without `--env`.
    let input = load::load(
        &a.file,
        &[],
        &a.source,
        &a.diagnostics,
        load::Purpose::Simulate,
    )
    .map_err(served_help)?;
    let opts = ServeOptions {
        seed: a.seed,
        state_bits: a.state_bits,
    };
    match &a.listen {
        None => {
            let served = serve(
                &input.domain,
                opts,
                io::stdin().lock(),
                out::protocol_stdout(),
            );
            match served {
                Ok(served) => say_served("", served),
                // The agent went away: nothing to say to it.
                Err(e) if e.kind() == io::ErrorKind::BrokenPipe => Ok(()),
                Err(e) => Err(out::failed(out::Stream::Stdout, e)),
            }
        }
        Some(addr) => listen(&input.domain, opts, addr),
    }
}

/// `hpd::unknown_condition_needs_env` as `hpdc env` means it: the help of
/// `run` (give `--env`) would point back here.
fn served_help(mut e: CliError) -> CliError {
    if let CliError::Diagnostics { failure, .. } = &mut e {
        for d in &mut failure.diagnostics.0 {
            if d.code == crate::check::codes::UNKNOWN_CONDITION_NEEDS_ENV {
                d.help = Some(
                    "`hpdc env` serves the file's conditions as the truth; write this one, or \
                     serve the domain from an environment of your own that implements it \
                     (docs/environment.md)"
                        .to_string(),
                );
            }
        }
    }
    e
}

/// The environment's log line at the end of a connection.
fn say_served(peer: &str, served: Served) -> Result<(), CliError> {
    let n = |k, what: &str| format!("{k} {what}{}", if k == 1 { "" } else { "s" });
    out::status(&format!(
        "hpdc env:{peer} served {}, {}",
        n(served.episodes, "episode"),
        n(served.steps, "step")
    ))
}

/// A server's log line: a closed or full standard error must not stop it
/// serving, so the error is dropped.
fn log(text: &str) {
    let _ = out::status(text);
}

/// Serve TCP connections one at a time, forever.
fn listen(domain: &Domain, opts: ServeOptions, addr: &str) -> Result<(), CliError> {
    let listener =
        TcpListener::bind(addr).map_err(|e| CliError::usage(format!("--listen {addr}: {e}")))?;
    match listener.local_addr() {
        Ok(local) => out::status(&format!("hpdc env: listening on {local}"))?,
        Err(_) => out::status(&format!("hpdc env: listening on {addr}"))?,
    }
    for conn in listener.incoming() {
        let stream = match conn {
            Ok(s) => s,
            Err(e) => {
                log(&format!("hpdc env: accept: {e}"));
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
                log(&format!("hpdc env: {peer}: {e}"));
                continue;
            }
        };
        match serve(domain, opts, reader, BufWriter::new(stream)) {
            Ok(served) => {
                let _ = say_served(&format!(" {peer}"), served);
            }
            Err(e) => log(&format!("hpdc env: {peer}: {e}")),
        }
    }
    Ok(())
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
    /// How long to wait for each reply of the environment (above 0, at
    /// most 10⁶ seconds) [default: 60].
    #[arg(long, value_name = "SECONDS", allow_negative_numbers = true, value_parser = super::args::seconds)]
    pub env_timeout: Option<f64>,
    /// Write the environment's standard error to FILE instead of hpdc's.
    #[arg(long, value_name = "FILE")]
    pub env_log: Option<PathBuf>,
}

impl EnvOptions {
    /// The environment to learn from, `None` for the built-in simulator.
    pub fn spec(&self) -> Result<Option<EnvSpec>, CliError> {
        let Some(text) = &self.env else {
            if self.env_log.is_some() {
                return Err(CliError::usage("--env-log needs --env"));
            }
            if self.env_timeout.is_some() {
                return Err(CliError::usage("--env-timeout needs --env"));
            }
            return Ok(None);
        };
        let stderr = match &self.env_log {
            None => StderrSink::Inherit,
            Some(path) => match std::fs::File::create(path) {
                Ok(f) => StderrSink::File(Arc::new(Mutex::new(f))),
                Err(e) => {
                    return Err(CliError::usage(format!(
                        "--env-log {}: {e}",
                        path.display()
                    )))
                }
            },
        };
        EnvSpec::parse(
            text,
            Duration::from_secs_f64(self.env_timeout.unwrap_or(crate::env::DEFAULT_TIMEOUT_S)),
            stderr,
        )
        .map(Some)
        .map_err(CliError::usage)
    }
}

/// The session `run` once, acting in the environment of `spec` (started
/// for this run and closed after it, on every path). Fails with exit 4
/// when the environment does, with a usage error when the run needs a
/// capability it did not declare.
pub fn run_in_environment<'d>(
    spec: &EnvSpec,
    run: &RunSpec,
    domain: &'d Domain,
    goal: &Cube,
    progress: &mut dyn FnMut(Progress),
    recorder: &super::record::Recorder,
) -> Result<Session<'d>, CliError> {
    let mut env = ExternalEnvironment::start(spec, domain)
        .map_err(|e| CliError::from(SimError::Environment(Box::new(e))))?;
    let needs = [
        (run.experiments() > 0, "--experiments"),
        (run.random_start().is_some(), "--random-start"),
    ];
    if let Some((_, flag)) = needs.iter().find(|(on, _)| *on) {
        if !crate::sim::Environment::can_set_state(&env) {
            let declared = env.capabilities().join(", ");
            env.close();
            return Err(CliError::usage(format!(
                "{flag} puts the world in chosen states, and the environment `{}` does not \
                 declare the `set_state` capability (it declared: {})",
                spec.name,
                if declared.is_empty() {
                    "none"
                } else {
                    &declared
                }
            )));
        }
    }
    // Observed (logs, checkpoints, Ctrl-C: `cli::record`); on any error
    // the environment is dropped, which closes it and reaps its child.
    let session = session::run_with(
        run,
        domain,
        goal,
        World::External(&mut env),
        progress,
        |p| recorder.drive(p),
    )?;
    env.close();
    Ok(session)
}
