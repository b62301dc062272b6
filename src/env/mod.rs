//! External environments: the protocol by which hpdc, the agent, learns
//! from a world it does not simulate (shared/design/environment.md, for
//! users docs/environment.md).
//!
//! What it is for: [`ExternalEnvironment`] speaks the protocol to a child
//! process (over its standard input and output) or to a TCP peer, and
//! implements [`crate::sim::Environment`], so the executor and trainer act
//! in it exactly as in the built-in simulator. [`server`] is the other side:
//! the built-in simulator served over the same protocol (`hpdc env`).
//!
//! What it must never do: hang (every reply has a timeout, and waiting is
//! blocking, never spinning), leave a child process behind (closed, or
//! killed and reaped, on every path: [`Drop`] included), let a fault of the
//! environment become a panic (each is an [`EnvError`] naming the
//! environment and the exchange), or let the world's randomness and the
//! agent's share a stream (the agent's draws never depend on what the
//! environment draws).

mod client;
mod error;
pub mod protocol;
pub mod server;
mod transport;

pub use client::{EnvSpec, Exchange, ExternalEnvironment, StderrSink, Target};
pub use error::{EnvError, EnvErrorKind};

/// The protocol version hpdc speaks (`hello.protocol`).
pub const PROTOCOL: u32 = 1;

/// The default reply timeout (`--env-timeout`).
pub const DEFAULT_TIMEOUT_S: f64 = 60.0;
