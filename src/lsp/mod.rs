//! `hpdc lsp`: a language server over stdio, so that every editor gets the
//! checker's diagnostics and what it knows of each name (hover, go to
//! definition, references, rename, completion, symbols, formatting, quick
//! fixes, semantic tokens, inlay hints).
//!
//! How: open buffers are an [`Overlay`](crate::check::Overlay) the checker's own loader reads
//! before the disk, so a buffer and the files it `use`s go through the
//! same loader, checker, formatter and lowering as the command line. Each
//! edit bumps the buffer's generation and queues a check on the worker
//! thread; a check that a later edit superseded is skipped (if not begun)
//! or its result dropped (if running), and requests about a buffer wait,
//! without blocking the loop, for the check of its current text.
//!
//! What it must never do: implement a rule of the language (names,
//! derivation, formatting are the checker's and printer's), block the main
//! loop on a check, panic or stop on a bad message (it is answered with a
//! JSON-RPC error), or write anywhere but the protocol stream.

mod complete;
mod diag;
mod edit;
mod hover;
pub mod index;
mod navigate;
pub mod position;
mod server;
mod tokens;
pub mod transport;

pub use server::{serve, Options};
