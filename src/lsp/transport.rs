//! The wire: `Content-Length` framed JSON-RPC messages read on a thread of
//! their own into a channel, and written by the main loop.
//!
//! Why not `lsp-server`'s own reader: it ends the connection on the first
//! malformed message (bad header, bad JSON), and the server must answer
//! such a message with a JSON-RPC error and keep going. The message types
//! and the writer are `lsp-server`'s.
//!
//! What it must never do: panic or stop on bad input (only end of input
//! or a read error ends it), or buffer a body larger than
//! [`MAX_MESSAGE_BYTES`].

use crossbeam_channel::Sender;
use lsp_server::{ErrorCode, Message, RequestId, Response};
use std::io::{BufRead, Read};

/// The largest message read: far above a 100,000-skill buffer sent whole.
pub const MAX_MESSAGE_BYTES: usize = 256 << 20;

/// What the reader hands the main loop.
#[derive(Debug)]
pub enum Incoming {
    Message(Message),
    /// A message that could not be read as one: reply with this error
    /// (id `null` when the message had none).
    Malformed(Response),
}

fn malformed(id: Option<RequestId>, code: ErrorCode, message: String) -> Incoming {
    // JSON-RPC: a reply to a message whose id is unknown has id null,
    // which lsp-server's `RequestId` cannot hold; the writer maps this
    // reserved string id to null.
    let id = id.unwrap_or_else(|| RequestId::from(NULL_ID.to_string()));
    Incoming::Malformed(Response::new_err(id, code as i32, message))
}

/// The placeholder id the writer turns into `null`.
pub const NULL_ID: &str = "\u{0}hpdc-null-id";

/// Read messages until end of input, sending each to `tx`. Returns when
/// the input ends or the receiver is gone.
pub fn read_loop(mut input: impl BufRead, tx: Sender<Incoming>) {
    loop {
        let item = match read_one(&mut input) {
            Ok(Some(item)) => item,
            Ok(None) | Err(_) => return,
        };
        if tx.send(item).is_err() {
            return;
        }
    }
}

/// One framed message, `None` at end of input, `Err` when input fails.
fn read_one(input: &mut impl BufRead) -> std::io::Result<Option<Incoming>> {
    let mut length: Option<Result<usize, String>> = None;
    let mut line = String::new();
    loop {
        line.clear();
        let mut raw = Vec::new();
        if input.take(64 << 10).read_until(b'\n', &mut raw)? == 0 {
            return Ok(None);
        }
        line.push_str(&String::from_utf8_lossy(&raw));
        let l = line.trim_end_matches(['\r', '\n']);
        if l.is_empty() {
            break;
        }
        match l.split_once(':') {
            Some((name, value)) if name.trim().eq_ignore_ascii_case("content-length") => {
                length = Some(
                    value
                        .trim()
                        .parse::<usize>()
                        .map_err(|_| format!("bad Content-Length `{}`", value.trim())),
                );
            }
            Some(_) => {}
            None => length = Some(Err(format!("malformed header line `{l}`"))),
        }
    }
    let n = match length {
        None => {
            return Ok(Some(malformed(
                None,
                ErrorCode::ParseError,
                "message without a Content-Length header".into(),
            )))
        }
        Some(Err(e)) => return Ok(Some(malformed(None, ErrorCode::ParseError, e))),
        Some(Ok(n)) if n > MAX_MESSAGE_BYTES => {
            // Skip the body without holding it.
            std::io::copy(&mut input.take(n as u64), &mut std::io::sink())?;
            return Ok(Some(malformed(
                None,
                ErrorCode::ParseError,
                format!("message of {n} bytes is over the limit of {MAX_MESSAGE_BYTES}"),
            )));
        }
        Some(Ok(n)) => n,
    };
    let mut body = vec![0; n];
    input.read_exact(&mut body)?;
    let value: serde_json::Value = match serde_json::from_slice(&body) {
        Ok(v) => v,
        Err(e) => {
            return Ok(Some(malformed(
                None,
                ErrorCode::ParseError,
                format!("not JSON: {e}"),
            )))
        }
    };
    if !value.is_object() {
        return Ok(Some(malformed(
            None,
            ErrorCode::InvalidRequest,
            "a JSON-RPC message is an object".into(),
        )));
    }
    let id: Option<RequestId> = value
        .get("id")
        .and_then(|v| serde_json::from_value(v.clone()).ok());
    match serde_json::from_value::<Message>(value) {
        Ok(m) => Ok(Some(Incoming::Message(m))),
        Err(e) => Ok(Some(malformed(
            id,
            ErrorCode::InvalidRequest,
            format!("not a JSON-RPC request, response or notification: {e}"),
        ))),
    }
}

/// Write one message; a reply to an unknown id gets id `null`.
pub fn write(out: &mut dyn std::io::Write, msg: &Message) -> std::io::Result<()> {
    if let Message::Response(r) = msg {
        if r.id == RequestId::from(NULL_ID.to_string()) {
            let mut v = serde_json::to_value(r)?;
            v["id"] = serde_json::Value::Null;
            v["jsonrpc"] = "2.0".into();
            let text = serde_json::to_string(&v)?;
            write!(out, "Content-Length: {}\r\n\r\n{text}", text.len())?;
            return out.flush();
        }
    }
    let mut w = WriteRef(out);
    msg.write(&mut w)
}

struct WriteRef<'a>(&'a mut dyn std::io::Write);

impl std::io::Write for WriteRef<'_> {
    fn write(&mut self, b: &[u8]) -> std::io::Result<usize> {
        self.0.write(b)
    }
    fn flush(&mut self) -> std::io::Result<()> {
        self.0.flush()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn read_all(input: &str) -> Vec<Incoming> {
        let (tx, rx) = crossbeam_channel::unbounded();
        read_loop(std::io::Cursor::new(input.as_bytes().to_vec()), tx);
        rx.try_iter().collect()
    }

    #[test]
    fn bad_messages_become_error_replies_and_reading_goes_on() {
        let good = r#"{"jsonrpc":"2.0","method":"initialized","params":{}}"#;
        let input = format!(
            "Content-Length: 5\r\n\r\n{{bad}}X-Nothing\r\n\r\nContent-Length: 2\r\n\r\n[]Content-Length: {}\r\n\r\n{good}",
            good.len()
        );
        let got = read_all(&input);
        assert_eq!(got.len(), 4, "{got:?}");
        let code = |i: &Incoming| match i {
            Incoming::Malformed(r) => r.error.as_ref().map(|e| e.code),
            Incoming::Message(_) => None,
        };
        assert_eq!(code(&got[0]), Some(ErrorCode::ParseError as i32));
        assert_eq!(code(&got[1]), Some(ErrorCode::ParseError as i32));
        assert_eq!(code(&got[2]), Some(ErrorCode::InvalidRequest as i32));
        assert!(
            matches!(&got[3], Incoming::Message(Message::Notification(n)) if n.method == "initialized")
        );
    }
}
