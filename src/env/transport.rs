//! How request and reply lines travel: a child process's standard input and
//! output, or a TCP connection.
//!
//! What it is for: sending one line and receiving one line within a
//! deadline, and, when that fails, saying how (for a child: its exit
//! status and the last lines of its standard error).
//!
//! What it must never do: spin while waiting (a child's output is read by
//! a thread that blocks on it and hands lines over a channel, received
//! with a timeout; a socket has its own read timeout), or leave a child
//! process running or unreaped once [`Transport::close`] has returned or
//! the transport is dropped.

use super::error::EnvErrorKind;
use std::collections::VecDeque;
use std::io::{self, BufRead, BufReader, Read, Write};
use std::net::{TcpStream, ToSocketAddrs};
use std::process::{Child, ChildStdin, Command, ExitStatus, Stdio};
use std::sync::mpsc::{self, Receiver, RecvTimeoutError};
use std::sync::{Arc, Mutex};
use std::thread;
use std::time::{Duration, Instant};

/// The longest reply line accepted (a state of 10⁶ variables as
/// `state_bits` is 1 MB).
pub(crate) const MAX_LINE: usize = 64 << 20;

/// Lines of a child's standard error kept for error messages.
const STDERR_TAIL: usize = 10;

/// Why a line did not arrive.
#[derive(Debug)]
pub(crate) enum Fault {
    Timeout,
    /// End of stream: the child closed its output (or exited), or the peer
    /// closed the connection.
    Eof,
    TooLong,
    Io(String),
}

/// One connection to an environment.
pub(crate) trait Transport {
    /// Send `line` (with its `\n`).
    fn send(&mut self, line: &[u8]) -> Result<(), Fault>;
    /// The next line (without its `\n`) into `buf`, waiting at most
    /// `timeout`.
    fn recv(&mut self, buf: &mut Vec<u8>, timeout: Duration) -> Result<(), Fault>;
    /// What `fault` means on this transport, e.g. that the child exited.
    fn diagnose(&mut self, fault: Fault, timeout: Duration) -> EnvErrorKind;
    /// Send `close` (best effort) and end the connection; a child gets
    /// `grace` to exit and is then killed. Always reaps. Idempotent.
    fn close(&mut self, close_line: &[u8], grace: Duration);
}

/// Where a child's standard error goes, besides the tail kept for errors.
#[derive(Clone)]
pub enum StderrSink {
    /// hpdc's own standard error.
    Inherit,
    /// A file (`--env-log`), shared by every run.
    File(Arc<Mutex<std::fs::File>>),
}

/// A child process speaking on its standard input and output.
pub(crate) struct ChildProcess {
    child: Child,
    stdin: Option<ChildStdin>,
    lines: Receiver<Result<Vec<u8>, Fault>>,
    /// The child's output has ended (the reader thread said so).
    eof: bool,
    tail: Arc<Mutex<VecDeque<String>>>,
    stderr_done: Receiver<()>,
    status: Option<ExitStatus>,
    /// hpdc killed it (it did not exit within its grace).
    killed: bool,
}

impl ChildProcess {
    pub(crate) fn spawn(argv: &[String], sink: StderrSink) -> Result<ChildProcess, String> {
        let (program, args) = argv.split_first().ok_or("the command is empty")?;
        let mut child = Command::new(program)
            .args(args)
            .stdin(Stdio::piped())
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .map_err(|e| e.to_string())?;
        let stdin = child.stdin.take();
        let (Some(stdout), Some(stderr)) = (child.stdout.take(), child.stderr.take()) else {
            let _ = child.kill();
            let _ = child.wait();
            return Err("its standard output or error could not be opened".into());
        };
        let (tx, lines) = mpsc::sync_channel(64);
        let reader = thread::Builder::new()
            .name("env-stdout".into())
            .spawn(move || read_lines(stdout, tx));
        let tail = Arc::new(Mutex::new(VecDeque::new()));
        let (done_tx, stderr_done) = mpsc::sync_channel(1);
        let t = Arc::clone(&tail);
        let copier = thread::Builder::new()
            .name("env-stderr".into())
            .spawn(move || {
                copy_stderr(stderr, &sink, &t);
                let _ = done_tx.send(());
            });
        if let Err(e) = reader.and(copier) {
            let _ = child.kill();
            let _ = child.wait();
            return Err(format!("cannot start a thread to read it: {e}"));
        }
        Ok(ChildProcess {
            child,
            stdin,
            lines,
            eof: false,
            tail,
            stderr_done,
            status: None,
            killed: false,
        })
    }

    /// The child's process id (tests check it is reaped).
    pub(crate) fn id(&self) -> u32 {
        self.child.id()
    }

    /// Wait up to `grace` for the child to exit on its own (its output
    /// ending is the signal, so this blocks rather than polls), then kill
    /// it; either way reap it.
    fn reap(&mut self, grace: Duration) -> ExitStatus {
        if let Some(s) = self.status {
            return s;
        }
        let deadline = Instant::now() + grace;
        while !self.eof {
            let left = deadline.saturating_duration_since(Instant::now());
            match self.lines.recv_timeout(left) {
                Ok(Ok(_)) => {}
                Ok(Err(_)) | Err(RecvTimeoutError::Disconnected) => self.eof = true,
                Err(RecvTimeoutError::Timeout) => break,
            }
        }
        // Output ended: the process is exiting, or closed its output and
        // goes on; a few milliseconds tell which.
        let status = self
            .exited_within(if self.eof {
                Duration::from_millis(100)
            } else {
                Duration::ZERO
            })
            .unwrap_or_else(|| {
                self.killed = true;
                let _ = self.child.kill();
                self.child.wait().ok()
            });
        let status = status.unwrap_or_else(|| {
            // wait() itself failed (the child was reaped elsewhere):
            // nothing is left to reap.
            std::os::unix::process::ExitStatusExt::from_raw(0)
        });
        self.status = Some(status);
        status
    }

    /// The exit status if the child exits within `within`.
    fn exited_within(&mut self, within: Duration) -> Option<Option<ExitStatus>> {
        let deadline = Instant::now() + within;
        loop {
            match self.child.try_wait() {
                Ok(Some(s)) => return Some(Some(s)),
                Ok(None) if Instant::now() < deadline => thread::sleep(Duration::from_millis(2)),
                Ok(None) => return None,
                Err(_) => return Some(None),
            }
        }
    }

    /// The last lines of the child's standard error, once the copier has
    /// read all of it (bounded wait: a grandchild may hold it open).
    fn stderr_tail(&mut self) -> Vec<String> {
        let _ = self.stderr_done.recv_timeout(Duration::from_millis(500));
        let tail = self.tail.lock().unwrap_or_else(|e| e.into_inner());
        tail.iter().cloned().collect()
    }
}

/// The reader thread: every line of the child's output, then `Eof`.
fn read_lines(stdout: impl Read, tx: mpsc::SyncSender<Result<Vec<u8>, Fault>>) {
    let mut r = BufReader::with_capacity(1 << 16, stdout);
    loop {
        let mut line = Vec::new();
        let got = r
            .by_ref()
            .take(MAX_LINE as u64 + 1)
            .read_until(b'\n', &mut line);
        let msg = match got {
            Ok(0) => Err(Fault::Eof),
            Ok(_) if line.last() == Some(&b'\n') => {
                line.pop();
                Ok(line)
            }
            Ok(_) if line.len() > MAX_LINE => Err(Fault::TooLong),
            // The last line, without its `\n`.
            Ok(_) => Ok(line),
            Err(e) if e.kind() == io::ErrorKind::Interrupted => continue,
            Err(e) => Err(Fault::Io(e.to_string())),
        };
        let end = msg.is_err();
        if tx.send(msg).is_err() || end {
            return;
        }
    }
}

/// The stderr thread: copy every line to the sink, keep the last few.
fn copy_stderr(stderr: impl Read, sink: &StderrSink, tail: &Mutex<VecDeque<String>>) {
    let mut r = BufReader::new(stderr);
    let mut line = Vec::new();
    loop {
        line.clear();
        match r.by_ref().take(1 << 20).read_until(b'\n', &mut line) {
            Ok(0) => return,
            Ok(_) => {}
            Err(e) if e.kind() == io::ErrorKind::Interrupted => continue,
            Err(_) => return,
        }
        // A closed or full log must not stop the environment: errors are
        // dropped here, as a terminal would drop them.
        match sink {
            StderrSink::Inherit => {
                let _ = io::stderr().lock().write_all(&line);
            }
            StderrSink::File(f) => {
                let mut f = f.lock().unwrap_or_else(|e| e.into_inner());
                let _ = f.write_all(&line);
            }
        }
        let text = String::from_utf8_lossy(&line).trim_end().to_string();
        let mut t = tail.lock().unwrap_or_else(|e| e.into_inner());
        if t.len() == STDERR_TAIL {
            t.pop_front();
        }
        t.push_back(text);
    }
}

/// How an exit status reads in an error.
fn describe_status(s: ExitStatus) -> String {
    use std::os::unix::process::ExitStatusExt;
    match (s.code(), s.signal()) {
        (Some(c), _) => format!("exit status {c}"),
        (None, Some(sig)) => format!("killed by signal {sig}"),
        _ => s.to_string(),
    }
}

impl Transport for ChildProcess {
    fn send(&mut self, line: &[u8]) -> Result<(), Fault> {
        let Some(stdin) = &mut self.stdin else {
            return Err(Fault::Eof);
        };
        stdin.write_all(line).map_err(|e| {
            if e.kind() == io::ErrorKind::BrokenPipe {
                Fault::Eof
            } else {
                Fault::Io(e.to_string())
            }
        })
    }

    fn recv(&mut self, buf: &mut Vec<u8>, timeout: Duration) -> Result<(), Fault> {
        if self.eof {
            return Err(Fault::Eof);
        }
        match self.lines.recv_timeout(timeout) {
            Ok(Ok(line)) => {
                *buf = line;
                Ok(())
            }
            Ok(Err(f)) => {
                self.eof = true;
                Err(f)
            }
            Err(RecvTimeoutError::Timeout) => Err(Fault::Timeout),
            Err(RecvTimeoutError::Disconnected) => {
                self.eof = true;
                Err(Fault::Eof)
            }
        }
    }

    fn diagnose(&mut self, fault: Fault, timeout: Duration) -> EnvErrorKind {
        match fault {
            Fault::Timeout => EnvErrorKind::Timeout(timeout),
            Fault::TooLong => EnvErrorKind::LineTooLong { limit: MAX_LINE },
            Fault::Eof | Fault::Io(_) => {
                // Its output ended or its input broke: it exited, or is
                // about to. A second for it to finish, then it is killed.
                let status = self.reap(Duration::from_secs(1));
                let status = if self.killed {
                    "it closed its output and hpdc killed it".to_string()
                } else {
                    describe_status(status)
                };
                EnvErrorKind::Exited {
                    status,
                    stderr: self.stderr_tail(),
                }
            }
        }
    }

    fn close(&mut self, close_line: &[u8], grace: Duration) {
        if self.status.is_some() {
            return;
        }
        if let Some(mut stdin) = self.stdin.take() {
            let _ = stdin.write_all(close_line);
            // Dropping it ends the child's input: a child that reads to
            // the end exits even if it ignored `close`.
        }
        self.reap(grace);
        // Its last words reach the log before hpdc goes on (or exits).
        let _ = self.stderr_done.recv_timeout(Duration::from_millis(500));
    }
}

impl Drop for ChildProcess {
    fn drop(&mut self) {
        // Every path (an error, an early return, a panic) ends here: the
        // child is asked to close, then killed, and always reaped.
        self.close(b"{\"close\":true}\n", Duration::from_millis(500));
    }
}

/// A TCP connection to an environment that is already running.
pub(crate) struct Tcp {
    writer: TcpStream,
    reader: BufReader<TcpStream>,
    /// A partial line read before a timeout.
    pending: Vec<u8>,
    closed: bool,
}

impl Tcp {
    pub(crate) fn connect(addr: &str, timeout: Duration) -> Result<Tcp, String> {
        let addrs: Vec<_> = addr
            .to_socket_addrs()
            .map_err(|e| format!("cannot resolve `{addr}`: {e}"))?
            .collect();
        let mut last = format!("`{addr}` names no address");
        for a in addrs {
            match TcpStream::connect_timeout(&a, timeout) {
                Ok(s) => {
                    let _ = s.set_nodelay(true);
                    let reader = s.try_clone().map_err(|e| e.to_string())?;
                    return Ok(Tcp {
                        writer: s,
                        reader: BufReader::with_capacity(1 << 16, reader),
                        pending: Vec::new(),
                        closed: false,
                    });
                }
                Err(e) => last = format!("{a}: {e}"),
            }
        }
        Err(last)
    }
}

impl Transport for Tcp {
    fn send(&mut self, line: &[u8]) -> Result<(), Fault> {
        self.writer.write_all(line).map_err(|e| match e.kind() {
            io::ErrorKind::BrokenPipe | io::ErrorKind::ConnectionReset => Fault::Eof,
            _ => Fault::Io(e.to_string()),
        })
    }

    fn recv(&mut self, buf: &mut Vec<u8>, timeout: Duration) -> Result<(), Fault> {
        let deadline = Instant::now() + timeout;
        loop {
            let left = deadline.saturating_duration_since(Instant::now());
            if left.is_zero() {
                return Err(Fault::Timeout);
            }
            // The socket's own timeout bounds each read; the deadline
            // bounds the reply.
            let _ = self.reader.get_ref().set_read_timeout(Some(left));
            let limit = (MAX_LINE + 1).saturating_sub(self.pending.len()) as u64;
            match self
                .reader
                .by_ref()
                .take(limit)
                .read_until(b'\n', &mut self.pending)
            {
                Ok(0) if limit == 0 => return Err(Fault::TooLong),
                Ok(0) => return Err(Fault::Eof),
                Ok(_) if self.pending.last() == Some(&b'\n') => {
                    self.pending.pop();
                    std::mem::swap(buf, &mut self.pending);
                    self.pending.clear();
                    return Ok(());
                }
                Ok(_) if self.pending.len() > MAX_LINE => return Err(Fault::TooLong),
                // The peer closed the connection in the middle of a line.
                Ok(_) => return Err(Fault::Eof),
                Err(e)
                    if matches!(
                        e.kind(),
                        io::ErrorKind::WouldBlock
                            | io::ErrorKind::TimedOut
                            | io::ErrorKind::Interrupted
                    ) => {}
                Err(e) if e.kind() == io::ErrorKind::ConnectionReset => return Err(Fault::Eof),
                Err(e) => return Err(Fault::Io(e.to_string())),
            }
        }
    }

    fn diagnose(&mut self, fault: Fault, timeout: Duration) -> EnvErrorKind {
        match fault {
            Fault::Timeout => EnvErrorKind::Timeout(timeout),
            Fault::TooLong => EnvErrorKind::LineTooLong { limit: MAX_LINE },
            Fault::Eof => EnvErrorKind::Closed,
            Fault::Io(e) => EnvErrorKind::Send(e),
        }
    }

    fn close(&mut self, close_line: &[u8], _grace: Duration) {
        if std::mem::replace(&mut self.closed, true) {
            return;
        }
        let _ = self.writer.write_all(close_line);
        let _ = self.writer.shutdown(std::net::Shutdown::Both);
    }
}

impl Drop for Tcp {
    fn drop(&mut self) {
        self.close(b"{\"close\":true}\n", Duration::ZERO);
    }
}
