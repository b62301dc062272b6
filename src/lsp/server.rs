//! The main loop: buffers, generations, the check worker, and dispatch of
//! requests to the feature modules.
//!
//! What it must never do: wait for a check (requests about a buffer whose
//! check is not done are parked and answered when it is, or cancelled),
//! answer from a check of text older than the buffer's, or stop on
//! anything but `exit` or the end of its input.

use super::index::Analyzed;
use super::position::{Encoding, LineIndex};
use super::transport::{self, Incoming};
use super::{complete, diag, edit, hover, navigate, tokens};
use crate::check::{FileId, LoadOptions, Overlay};
use crossbeam_channel::{select, Receiver, Sender};
use lsp_server::{ErrorCode, Message, Notification, Request, RequestId, Response};
use lsp_types as lt;
use serde_json::Value;
use std::collections::BTreeMap;
use std::io::{BufRead, Write};
use std::path::PathBuf;
use std::sync::{Arc, Mutex};

/// How the server loads files (the command line's `--root`,
/// `--allow-outside-root`).
#[derive(Debug, Clone, Default)]
pub struct Options {
    pub load: LoadOptions,
}

/// An error reply: code and message.
pub type Fail = (ErrorCode, String);

pub fn invalid(msg: impl Into<String>) -> Fail {
    (ErrorCode::InvalidParams, msg.into())
}

struct Doc {
    text: Arc<str>,
    path: PathBuf,
    lines: LineIndex,
    /// Bumped by every edit (of this buffer or of one it reads).
    generation: u64,
    analyzed: Option<(u64, Arc<Analyzed>)>,
}

impl Doc {
    fn current(&self) -> Option<&Arc<Analyzed>> {
        self.analyzed
            .as_ref()
            .filter(|(g, _)| *g == self.generation)
            .map(|(_, a)| a)
    }
}

struct Job {
    uri: String,
    generation: u64,
    path: PathBuf,
    options: LoadOptions,
}

struct Done {
    uri: String,
    generation: u64,
    analyzed: Arc<Analyzed>,
}

type Latest = Arc<Mutex<BTreeMap<String, u64>>>;

struct Server<'o> {
    out: &'o mut dyn Write,
    docs: BTreeMap<String, Doc>,
    encoding: Encoding,
    options: Options,
    next_generation: u64,
    latest: Latest,
    jobs: Sender<Job>,
    parked: Vec<Request>,
    shutdown: bool,
}

/// Serve one client on `input`/`output` until `exit` or end of input.
/// Returns whether the client asked for `shutdown` before leaving (the
/// protocol's exit code 0; else 1).
pub fn serve(
    input: impl BufRead + Send + 'static,
    output: &mut dyn Write,
    options: Options,
) -> bool {
    let (in_tx, in_rx) = crossbeam_channel::unbounded();
    let reader = std::thread::Builder::new()
        .name("hpdc-lsp-reader".into())
        .spawn(move || transport::read_loop(input, in_tx));
    if reader.is_err() {
        return false;
    }
    let (job_tx, job_rx) = crossbeam_channel::unbounded::<Job>();
    let (done_tx, done_rx) = crossbeam_channel::unbounded::<Done>();
    let latest: Latest = Arc::default();
    let mut server = Server {
        out: output,
        docs: BTreeMap::new(),
        encoding: Encoding::Utf16,
        options,
        next_generation: 0,
        latest: latest.clone(),
        jobs: job_tx,
        parked: Vec::new(),
        shutdown: false,
    };
    let Some(encoding) = server.initialize(&in_rx) else {
        return false;
    };
    server.encoding = encoding;
    let worker = std::thread::Builder::new()
        .name("hpdc-lsp-check".into())
        .spawn(move || work(job_rx, done_tx, latest, encoding));
    if worker.is_err() {
        return false;
    }
    loop {
        select! {
            recv(in_rx) -> m => match m {
                Ok(Incoming::Message(Message::Notification(n))) if n.method == "exit" => {
                    return server.shutdown;
                }
                Ok(Incoming::Message(m)) => server.message(m),
                Ok(Incoming::Malformed(r)) => server.send(Message::Response(r)),
                // The client went away without `exit`.
                Err(_) => return server.shutdown,
            },
            recv(done_rx) -> d => if let Ok(d) = d { server.done(d) },
        }
    }
}

/// The check worker: the newest job per buffer, skipping superseded ones.
fn work(jobs: Receiver<Job>, done: Sender<Done>, latest: Latest, encoding: Encoding) {
    while let Ok(first) = jobs.recv() {
        let mut batch: BTreeMap<String, Job> = BTreeMap::new();
        batch.insert(first.uri.clone(), first);
        for j in jobs.try_iter() {
            batch.insert(j.uri.clone(), j);
        }
        for (_, j) in batch {
            let current = |j: &Job| {
                latest
                    .lock()
                    .map(|l| l.get(&j.uri) == Some(&j.generation))
                    .unwrap_or(false)
            };
            if !current(&j) {
                continue;
            }
            let analysis = crate::check::check_keeping_files(&j.path, &[], &j.options);
            let analyzed = Arc::new(Analyzed::new(analysis, encoding));
            if !current(&j) {
                continue;
            }
            let d = Done {
                uri: j.uri,
                generation: j.generation,
                analyzed,
            };
            if done.send(d).is_err() {
                return;
            }
        }
    }
}

fn capabilities(encoding: Encoding) -> lt::ServerCapabilities {
    lt::ServerCapabilities {
        position_encoding: Some(match encoding {
            Encoding::Utf8 => lt::PositionEncodingKind::UTF8,
            Encoding::Utf16 => lt::PositionEncodingKind::UTF16,
        }),
        text_document_sync: Some(lt::TextDocumentSyncCapability::Options(
            lt::TextDocumentSyncOptions {
                open_close: Some(true),
                change: Some(lt::TextDocumentSyncKind::INCREMENTAL),
                ..Default::default()
            },
        )),
        hover_provider: Some(lt::HoverProviderCapability::Simple(true)),
        definition_provider: Some(lt::OneOf::Left(true)),
        references_provider: Some(lt::OneOf::Left(true)),
        rename_provider: Some(lt::OneOf::Right(lt::RenameOptions {
            prepare_provider: Some(true),
            work_done_progress_options: Default::default(),
        })),
        completion_provider: Some(lt::CompletionOptions {
            trigger_characters: Some(vec![",".into(), "!".into()]),
            ..Default::default()
        }),
        document_symbol_provider: Some(lt::OneOf::Left(true)),
        workspace_symbol_provider: Some(lt::OneOf::Left(true)),
        folding_range_provider: Some(lt::FoldingRangeProviderCapability::Simple(true)),
        document_formatting_provider: Some(lt::OneOf::Left(true)),
        document_range_formatting_provider: Some(lt::OneOf::Left(true)),
        code_action_provider: Some(lt::CodeActionProviderCapability::Options(
            lt::CodeActionOptions {
                code_action_kinds: Some(vec![lt::CodeActionKind::QUICKFIX]),
                ..Default::default()
            },
        )),
        semantic_tokens_provider: Some(
            lt::SemanticTokensServerCapabilities::SemanticTokensOptions(
                lt::SemanticTokensOptions {
                    legend: tokens::legend(),
                    full: Some(lt::SemanticTokensFullOptions::Bool(true)),
                    ..Default::default()
                },
            ),
        ),
        inlay_hint_provider: Some(lt::OneOf::Left(true)),
        ..Default::default()
    }
}

impl Server<'_> {
    fn send(&mut self, m: Message) {
        // A closed output means the client is gone; the next read ends.
        let _ = transport::write(self.out, &m);
    }

    fn reply(&mut self, id: RequestId, r: Result<Value, Fail>) {
        let resp = match r {
            Ok(v) => Response {
                id,
                result: Some(v),
                error: None,
            },
            Err((code, msg)) => Response::new_err(id, code as i32, msg),
        };
        self.send(Message::Response(resp));
    }

    /// Wait for `initialize` (answering anything else with an error) and
    /// agree on the position encoding. `None` if the client left first.
    fn initialize(&mut self, rx: &Receiver<Incoming>) -> Option<Encoding> {
        loop {
            match rx.recv().ok()? {
                Incoming::Malformed(r) => self.send(Message::Response(r)),
                Incoming::Message(Message::Request(r)) if r.method == "initialize" => {
                    let params: lt::InitializeParams =
                        match serde_json::from_value(r.params.clone()) {
                            Ok(p) => p,
                            Err(e) => {
                                self.reply(r.id, Err(invalid(format!("bad initialize: {e}"))));
                                continue;
                            }
                        };
                    let offers_utf8 = params
                        .capabilities
                        .general
                        .and_then(|g| g.position_encodings)
                        .is_some_and(|e| e.contains(&lt::PositionEncodingKind::UTF8));
                    let encoding = if offers_utf8 {
                        Encoding::Utf8
                    } else {
                        Encoding::Utf16
                    };
                    let result = lt::InitializeResult {
                        capabilities: capabilities(encoding),
                        server_info: Some(lt::ServerInfo {
                            name: "hpdc".into(),
                            version: Some(env!("CARGO_PKG_VERSION").into()),
                        }),
                    };
                    let v = serde_json::to_value(result).unwrap_or(Value::Null);
                    self.reply(r.id, Ok(v));
                    return Some(encoding);
                }
                Incoming::Message(Message::Request(r)) => self.reply(
                    r.id,
                    Err((
                        ErrorCode::ServerNotInitialized,
                        "the first request must be `initialize`".into(),
                    )),
                ),
                Incoming::Message(Message::Notification(n)) if n.method == "exit" => return None,
                Incoming::Message(_) => {}
            }
        }
    }

    fn message(&mut self, m: Message) {
        match m {
            Message::Request(r) => self.request(r),
            Message::Notification(n) => self.notification(n),
            Message::Response(_) => {}
        }
    }

    fn notification(&mut self, n: Notification) {
        match n.method.as_str() {
            "textDocument/didOpen" => {
                if let Ok(p) = serde_json::from_value::<lt::DidOpenTextDocumentParams>(n.params) {
                    self.open(p.text_document.uri, p.text_document.text);
                }
            }
            "textDocument/didChange" => {
                if let Ok(p) = serde_json::from_value::<lt::DidChangeTextDocumentParams>(n.params) {
                    self.change(p);
                }
            }
            "textDocument/didClose" => {
                if let Ok(p) = serde_json::from_value::<lt::DidCloseTextDocumentParams>(n.params) {
                    let key = p.text_document.uri.to_string();
                    if let Some(d) = self.docs.remove(&key) {
                        self.publish(&p.text_document.uri, Vec::new());
                        self.edited(&d.path);
                    }
                    self.parked
                        .retain(|r| uri_of(r).as_deref() != Some(key.as_str()));
                }
            }
            "$/cancelRequest" => {
                if let Ok(p) = serde_json::from_value::<lt::CancelParams>(n.params) {
                    let id: RequestId = match p.id {
                        lt::NumberOrString::Number(n) => n.into(),
                        lt::NumberOrString::String(s) => s.into(),
                    };
                    if let Some(i) = self.parked.iter().position(|r| r.id == id) {
                        let r = self.parked.remove(i);
                        self.reply(r.id, Err((ErrorCode::RequestCanceled, "cancelled".into())));
                    }
                }
            }
            _ => {}
        }
    }

    fn open(&mut self, uri: lt::Url, text: String) {
        let Ok(path) = uri.to_file_path() else {
            return;
        };
        let text: Arc<str> = Arc::from(text);
        let doc = Doc {
            lines: LineIndex::new(&text, self.encoding),
            text,
            path: path.clone(),
            generation: 0,
            analyzed: None,
        };
        self.docs.insert(uri.to_string(), doc);
        self.edited(&path);
    }

    fn change(&mut self, p: lt::DidChangeTextDocumentParams) {
        let key = p.text_document.uri.to_string();
        let Some(doc) = self.docs.get_mut(&key) else {
            return;
        };
        for c in p.content_changes {
            let new = match c.range {
                None => c.text,
                Some(r) => {
                    let (Some(s), Some(e)) = (
                        doc.lines.offset(&doc.text, r.start),
                        doc.lines.offset(&doc.text, r.end),
                    ) else {
                        continue;
                    };
                    let (s, e) = (s.min(e), s.max(e));
                    let mut t = String::with_capacity(doc.text.len() + c.text.len());
                    t.push_str(&doc.text[..s]);
                    t.push_str(&c.text);
                    t.push_str(&doc.text[e..]);
                    t
                }
            };
            doc.text = Arc::from(new);
            doc.lines = LineIndex::new(&doc.text, self.encoding);
        }
        let path = doc.path.clone();
        self.edited(&path);
    }

    /// A buffer at `path` changed (or opened, or closed): every open
    /// buffer that reads it, and itself, is checked again.
    fn edited(&mut self, path: &std::path::Path) {
        let mut overlay = BTreeMap::new();
        for d in self.docs.values() {
            let key = std::fs::canonicalize(&d.path).unwrap_or_else(|_| d.path.clone());
            overlay.insert(key, d.text.clone());
        }
        let mut options = self.options.load.clone();
        options.overlay = Overlay(Arc::new(overlay));
        let mut stale = Vec::new();
        for (uri, d) in &self.docs {
            let reads = d.path == path
                || d.analyzed
                    .as_ref()
                    .is_some_and(|(_, a)| a.file_of(path).is_some());
            if reads {
                stale.push(uri.clone());
            }
        }
        for uri in stale {
            self.next_generation += 1;
            let g = self.next_generation;
            let Some(d) = self.docs.get_mut(&uri) else {
                continue;
            };
            d.generation = g;
            if let Ok(mut l) = self.latest.lock() {
                l.insert(uri.clone(), g);
            }
            let _ = self.jobs.send(Job {
                uri,
                generation: g,
                path: d.path.clone(),
                options: options.clone(),
            });
        }
    }

    fn done(&mut self, d: Done) {
        let Some(doc) = self.docs.get_mut(&d.uri) else {
            return;
        };
        if doc.generation != d.generation {
            return;
        }
        doc.analyzed = Some((d.generation, d.analyzed.clone()));
        if let Ok(uri) = lt::Url::parse(&d.uri) {
            let diags = diag::for_root(&d.analyzed);
            self.publish(&uri, diags);
        }
        let parked = std::mem::take(&mut self.parked);
        for r in parked {
            self.request(r);
        }
    }

    fn publish(&mut self, uri: &lt::Url, diagnostics: Vec<lt::Diagnostic>) {
        let p = lt::PublishDiagnosticsParams::new(uri.clone(), diagnostics, None);
        self.send(Message::Notification(Notification::new(
            "textDocument/publishDiagnostics".into(),
            p,
        )));
    }

    fn request(&mut self, r: Request) {
        if self.shutdown {
            let e = (
                ErrorCode::InvalidRequest,
                "the server is shutting down".into(),
            );
            return self.reply(r.id, Err(e));
        }
        match r.method.as_str() {
            "shutdown" => {
                self.shutdown = true;
                self.reply(r.id, Ok(Value::Null));
            }
            "initialize" => self.reply(
                r.id,
                Err((ErrorCode::InvalidRequest, "already initialized".into())),
            ),
            "workspace/symbol" => {
                let result = navigate::workspace_symbols(
                    self.docs
                        .values()
                        .filter_map(|d| d.analyzed.as_ref().map(|a| &*a.1)),
                    r.params,
                );
                self.reply(r.id, result);
            }
            "textDocument/formatting" | "textDocument/rangeFormatting" => {
                let result = self.with_text(&r, |text, lines| edit::format(text, lines, &r));
                self.reply(r.id.clone(), result);
            }
            m if FEATURES.contains(&m) => {
                let Some(uri) = uri_of(&r) else {
                    return self.reply(r.id, Err(invalid("no textDocument.uri")));
                };
                let Some(doc) = self.docs.get(&uri) else {
                    let e = invalid(format!(
                        "`{uri}` is not open (send textDocument/didOpen first)"
                    ));
                    return self.reply(r.id, Err(e));
                };
                let Some(a) = doc.current().cloned() else {
                    // Its check is running: answer when it is done.
                    self.parked.push(r);
                    return;
                };
                let result = if r.method == "textDocument/rename" {
                    self.rename(&a, &r)
                } else {
                    feature(&a, &r)
                };
                self.reply(r.id, result);
            }
            m => {
                let e = (ErrorCode::MethodNotFound, format!("unknown method `{m}`"));
                self.reply(r.id, Err(e));
            }
        }
    }

    /// Rename in the buffer's domain, then in every other open buffer's
    /// domain that reads the file declaring the name (the workspace the
    /// editor has open), refusing if the new name clashes in any.
    fn rename(&self, a: &Analyzed, r: &Request) -> Result<Value, Fail> {
        let (renaming, mut changes) = navigate::rename(a, params(r)?)?;
        if let Some(decl) = &renaming.declared_in {
            for d in self.docs.values() {
                let Some(other) = d.current() else { continue };
                if std::ptr::eq(&**other, a) || other.file_of(decl).is_none() {
                    continue;
                }
                navigate::rename_in(other, &renaming, &mut changes)?;
            }
        }
        navigate::workspace_edit(changes)
    }

    fn with_text(
        &self,
        r: &Request,
        f: impl FnOnce(&str, &LineIndex) -> Result<Value, Fail>,
    ) -> Result<Value, Fail> {
        let uri = uri_of(r).ok_or_else(|| invalid("no textDocument.uri"))?;
        let doc = self
            .docs
            .get(&uri)
            .ok_or_else(|| invalid(format!("`{uri}` is not open")))?;
        f(&doc.text, &doc.lines)
    }
}

/// The requests answered from a buffer's check.
const FEATURES: &[&str] = &[
    "textDocument/hover",
    "textDocument/definition",
    "textDocument/references",
    "textDocument/prepareRename",
    "textDocument/rename",
    "textDocument/completion",
    "textDocument/documentSymbol",
    "textDocument/foldingRange",
    "textDocument/codeAction",
    "textDocument/semanticTokens/full",
    "textDocument/inlayHint",
];

fn uri_of(r: &Request) -> Option<String> {
    r.params
        .get("textDocument")?
        .get("uri")?
        .as_str()
        .and_then(|u| lt::Url::parse(u).ok())
        .map(|u| u.to_string())
}

/// The params of `r` as `P`, or an InvalidParams reply.
pub fn params<P: serde::de::DeserializeOwned>(r: &Request) -> Result<P, Fail> {
    serde_json::from_value(r.params.clone())
        .map_err(|e| invalid(format!("bad params for `{}`: {e}", r.method)))
}

/// The byte offset of a position in the root buffer, or an error reply.
pub fn offset(a: &Analyzed, pos: lt::Position) -> Result<usize, Fail> {
    a.offset(a.root(), pos).ok_or_else(|| {
        invalid(format!(
            "position {}:{} is outside the text ({} lines)",
            pos.line,
            pos.character,
            a.lines[a.root().0 as usize].line_count()
        ))
    })
}

pub fn json<T: serde::Serialize>(v: T) -> Result<Value, Fail> {
    serde_json::to_value(v).map_err(|e| (ErrorCode::InternalError, e.to_string()))
}

fn feature(a: &Analyzed, r: &Request) -> Result<Value, Fail> {
    let root: FileId = a.root();
    match r.method.as_str() {
        "textDocument/hover" => {
            let p: lt::HoverParams = params(r)?;
            let at = offset(a, p.text_document_position_params.position)?;
            json(hover::hover(a, root, at).map(|(text, span)| lt::Hover {
                contents: lt::HoverContents::Markup(lt::MarkupContent {
                    kind: lt::MarkupKind::Markdown,
                    value: text,
                }),
                range: Some(a.range(root, span)),
            }))
        }
        "textDocument/definition" => navigate::definition(a, params(r)?),
        "textDocument/references" => navigate::references(a, params(r)?),
        "textDocument/prepareRename" => navigate::prepare_rename(a, params(r)?),
        "textDocument/completion" => complete::completion(a, params(r)?),
        "textDocument/documentSymbol" => navigate::document_symbols(a),
        "textDocument/foldingRange" => tokens::folding(a),
        "textDocument/codeAction" => edit::code_actions(a, params(r)?),
        "textDocument/semanticTokens/full" => tokens::semantic(a),
        "textDocument/inlayHint" => tokens::inlay_hints(a, params(r)?),
        m => Err((ErrorCode::MethodNotFound, format!("unknown method `{m}`"))),
    }
}
