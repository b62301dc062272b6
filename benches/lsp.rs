//! `hpdc lsp` response times, the real binary over pipes as an editor
//! sees them: diagnostics after one keystroke (an incremental change
//! until its `publishDiagnostics` arrives), hover and completion (request
//! until reply), on crafting and on a generated 10,000-skill domain
//! (benches/support/domain_gen.rs). Targets: under 20 ms on crafting,
//! under 200 ms on 10,000 skills.

use criterion::{criterion_group, criterion_main, Criterion};
use serde_json::{json, Value};
use std::io::{BufRead, BufReader, Read, Write};
use std::process::{Child, ChildStdin, ChildStdout, Command, Stdio};
use std::time::{Duration, Instant};

#[path = "support/domain_gen.rs"]
mod domain_gen;

struct Server {
    child: Child,
    stdin: ChildStdin,
    stdout: BufReader<ChildStdout>,
    id: i64,
}

impl Server {
    fn start() -> Server {
        let mut child = Command::new(env!("CARGO_BIN_EXE_hpdc"))
            .arg("lsp")
            .stdin(Stdio::piped())
            .stdout(Stdio::piped())
            .stderr(Stdio::null())
            .spawn()
            .expect("start hpdc lsp");
        let stdin = child.stdin.take().unwrap();
        let stdout = BufReader::new(child.stdout.take().unwrap());
        let mut s = Server {
            child,
            stdin,
            stdout,
            id: 0,
        };
        s.request("initialize", json!({"capabilities": {}}));
        s.send(json!({"jsonrpc": "2.0", "method": "initialized", "params": {}}));
        s
    }

    fn send(&mut self, v: Value) {
        let b = v.to_string();
        write!(self.stdin, "Content-Length: {}\r\n\r\n{b}", b.len()).unwrap();
        self.stdin.flush().unwrap();
    }

    fn read(&mut self) -> Value {
        let mut len = 0;
        loop {
            let mut line = String::new();
            self.stdout.read_line(&mut line).unwrap();
            let l = line.trim_end();
            if l.is_empty() {
                break;
            }
            if let Some(v) = l.strip_prefix("Content-Length: ") {
                len = v.parse().unwrap();
            }
        }
        let mut body = vec![0; len];
        self.stdout.read_exact(&mut body).unwrap();
        serde_json::from_slice(&body).unwrap()
    }

    fn request(&mut self, method: &str, params: Value) -> Value {
        self.id += 1;
        let id = self.id;
        self.send(json!({"jsonrpc": "2.0", "id": id, "method": method, "params": params}));
        loop {
            let m = self.read();
            if m["id"] == id {
                assert!(m.get("error").is_none(), "{m}");
                return m;
            }
        }
    }

    fn wait_diagnostics(&mut self) -> Value {
        loop {
            let m = self.read();
            if m["method"] == "textDocument/publishDiagnostics" {
                return m;
            }
        }
    }
}

impl Drop for Server {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

/// The (line, column) of the end of `needle`'s first occurrence (ASCII).
fn after(text: &str, needle: &str) -> Value {
    let at = text.find(needle).unwrap() + needle.len();
    let line = text[..at].matches('\n').count();
    let col = at - text[..at].rfind('\n').map_or(0, |i| i + 1);
    json!({"line": line, "character": col})
}

/// Hover just after `hover`, complete just after `complete`.
fn bench_domain(c: &mut Criterion, name: &str, text: &str, hover: &str, complete: &str) {
    let dir = std::env::temp_dir().join(format!("hpdc-bench-lsp-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("hpdc.toml"), "").unwrap();
    let path = dir.join(format!("{name}.hpd"));
    std::fs::write(&path, text).unwrap();
    let uri = format!("file://{}", std::fs::canonicalize(&path).unwrap().display());
    let mut s = Server::start();
    s.send(json!({"jsonrpc": "2.0", "method": "textDocument/didOpen", "params": {"textDocument": {"uri": uri, "languageId": "hpd", "version": 1, "text": text}}}));
    s.wait_diagnostics();
    // The keystroke: a space typed at the end of the first line, then
    // deleted, so the text stays the same across iterations.
    let end = text.lines().next().unwrap().len() as u32;
    let mut version = 1;
    let mut g = c.benchmark_group(format!("lsp/{name}"));
    g.sample_size(20);
    g.bench_function("diagnostics after a keystroke", |b| {
        b.iter_custom(|iters| {
            let mut total = Duration::ZERO;
            for _ in 0..iters {
                version += 1;
                let (range, t) = if version % 2 == 0 {
                    (json!({"start": {"line": 0, "character": end}, "end": {"line": 0, "character": end}}), " ")
                } else {
                    (json!({"start": {"line": 0, "character": end}, "end": {"line": 0, "character": end + 1}}), "")
                };
                let start = Instant::now();
                s.send(json!({"jsonrpc": "2.0", "method": "textDocument/didChange", "params": {"textDocument": {"uri": uri, "version": version}, "contentChanges": [{"range": range, "text": t}]}}));
                s.wait_diagnostics();
                total += start.elapsed();
            }
            total
        })
    });
    let (hover_at, complete_at) = (after(text, hover), after(text, complete));
    g.bench_function("hover", |b| {
        b.iter(|| {
            s.request(
                "textDocument/hover",
                json!({"textDocument": {"uri": uri}, "position": hover_at}),
            )
        })
    });
    g.bench_function("completion", |b| {
        b.iter(|| {
            s.request(
                "textDocument/completion",
                json!({"textDocument": {"uri": uri}, "position": complete_at}),
            )
        })
    });
    g.finish();
}

fn bench(c: &mut Criterion) {
    let crafting = std::fs::read_to_string("examples/crafting.hpd").unwrap();
    // Hover on a variable in a condition (its setters, clearers and
    // needers over every skill); complete a condition's first literal.
    bench_domain(
        c,
        "crafting",
        &crafting,
        "pre    iron_ore & furnace",
        "pre    ",
    );
    let big = domain_gen::domain(10_000, 10_000);
    bench_domain(c, "10k-skills", &big, "{ pre x0  effect x", "{ pre x");
}

criterion_group!(benches, bench);
criterion_main!(benches);
