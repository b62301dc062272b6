//! The protocol's messages as serde types (shared/design/environment.md):
//! JSON objects, one per line.
//!
//! A request is an object with one key naming it (`hello`, `reset`, `step`,
//! `set_state`, `close`); a reply is an object with optional fields, of
//! which each request reads the ones it needs. Unknown reply fields are
//! ignored, so environments may say more than hpdc reads.
//!
//! What it must never do: allocate per message what can be borrowed from
//! the line (the step loop runs tens of thousands of times a second), or
//! accept a state in any form but the two the contract names.

use serde::{Deserialize, Serialize};
use serde_json::value::RawValue;
use std::borrow::Cow;

/// hpdc → environment.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum Request<'a> {
    /// Once, first.
    #[serde(borrow)]
    Hello(Hello<'a>),
    /// At the start of every episode.
    Reset(Reset),
    /// Execute a primitive skill, by name.
    #[serde(borrow)]
    Step(Cow<'a, str>),
    /// Put the world in the state whose true variables these are (only
    /// with the `set_state` capability).
    #[serde(borrow)]
    SetState(Vec<Cow<'a, str>>),
    /// Last; no reply.
    Close(bool),
}

/// The `hello` request: who hpdc is and what the domain names.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Hello<'a> {
    pub protocol: u32,
    #[serde(borrow)]
    pub domain: Cow<'a, str>,
    /// The domain's variables, in declaration order (the order of
    /// `state_bits`).
    #[serde(borrow)]
    pub variables: Vec<Cow<'a, str>>,
    /// The domain's primitive skills, in declaration order.
    #[serde(borrow)]
    pub skills: Vec<Cow<'a, str>>,
}

/// The `reset` request.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct Reset {
    /// Episodes of this connection, from 0.
    pub episode: u64,
}

/// The capability that lets hpdc put the world in a state.
pub const SET_STATE: &str = "set_state";

/// environment → hpdc: every field a reply may carry.
#[derive(Debug, Default, Serialize, Deserialize)]
pub struct Reply<'a> {
    /// The reply to `hello`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ready: Option<bool>,
    #[serde(default, borrow, skip_serializing_if = "Option::is_none")]
    pub capabilities: Option<Vec<Cow<'a, str>>>,
    /// The names of the variables that are true (all others are false).
    #[serde(default, borrow, skip_serializing_if = "Option::is_none")]
    pub state: Option<Vec<Cow<'a, str>>>,
    /// One `0`/`1` per variable in the hello order, instead of `state`.
    #[serde(default, borrow, skip_serializing_if = "Option::is_none")]
    pub state_bits: Option<Cow<'a, str>>,
    /// Free-form; kept as written, for the interaction log.
    #[serde(default, borrow, skip_serializing_if = "Option::is_none")]
    pub info: Option<&'a RawValue>,
    /// Instead of a state: the run stops with this text.
    #[serde(default, borrow, skip_serializing_if = "Option::is_none")]
    pub error: Option<Cow<'a, str>>,
}

/// One request as its line (with the `\n`).
pub fn line(request: &Request<'_>) -> Vec<u8> {
    // A request holds only strings and numbers: serialising cannot fail.
    let mut out = serde_json::to_vec(request).unwrap_or_default();
    out.push(b'\n');
    out
}

/// `state_bits` for a state of `n` variables.
pub fn state_bits(state: &crate::ir::State, n: usize) -> String {
    let mut out = String::with_capacity(n);
    for i in 0..n {
        out.push(if state.get(i) { '1' } else { '0' });
    }
    out
}

/// A state from `state_bits`, or why not.
pub fn parse_state_bits(bits: &str, n: usize) -> Result<crate::ir::State, String> {
    let b = bits.as_bytes();
    if b.len() != n {
        return Err(format!(
            "`state_bits` has {} characters, the domain {n} variables",
            b.len()
        ));
    }
    if let Some(p) = b.iter().position(|&c| c != b'0' && c != b'1') {
        return Err(format!(
            "`state_bits` has `{}` at position {p}; only 0 and 1 are allowed",
            String::from_utf8_lossy(&b[p..p + 1])
        ));
    }
    // 64 characters make one word of the state.
    let mut s = crate::ir::Bits::zeros(n);
    for (word, chunk) in s.words_mut().iter_mut().zip(b.chunks(64)) {
        for (j, &c) in chunk.iter().enumerate() {
            *word |= u64::from(c == b'1') << j;
        }
    }
    Ok(s)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn requests_are_the_contracts_objects() {
        let hello = Request::Hello(Hello {
            protocol: 1,
            domain: "crafting".into(),
            variables: vec!["wood".into(), "stone".into()],
            skills: vec!["get_wood".into()],
        });
        assert_eq!(
            String::from_utf8(line(&hello)).unwrap(),
            "{\"hello\":{\"protocol\":1,\"domain\":\"crafting\",\"variables\":[\"wood\",\"stone\"],\
             \"skills\":[\"get_wood\"]}}\n"
        );
        let cases: [(Request, &str); 4] = [
            (
                Request::Reset(Reset { episode: 0 }),
                r#"{"reset":{"episode":0}}"#,
            ),
            (Request::Step("get_wood".into()), r#"{"step":"get_wood"}"#),
            (
                Request::SetState(vec!["wood".into()]),
                r#"{"set_state":["wood"]}"#,
            ),
            (Request::Close(true), r#"{"close":true}"#),
        ];
        for (r, text) in cases {
            assert_eq!(serde_json::to_string(&r).unwrap(), text);
            let back: Request = serde_json::from_str(text).unwrap();
            assert_eq!(back, r);
        }
    }

    #[test]
    fn replies_read_every_field_and_ignore_others() {
        let r: Reply =
            serde_json::from_str(r#"{"state":["a"],"info":{"t":[1,2]},"extra":5}"#).unwrap();
        assert_eq!(r.state.unwrap(), vec![Cow::Borrowed("a")]);
        assert_eq!(r.info.unwrap().get(), r#"{"t":[1,2]}"#);
        let r: Reply =
            serde_json::from_str(r#"{"ready":true,"capabilities":["set_state"]}"#).unwrap();
        assert_eq!(r.ready, Some(true));
        assert!(serde_json::from_str::<Reply>(r#"{"state":"a"}"#).is_err());
        assert!(serde_json::from_str::<Reply>("[1]").is_err());
    }

    #[test]
    fn state_bits_round_trip_across_words() {
        let n = 130;
        let s = crate::ir::Bits::from_indices(n, [0, 63, 64, 127, 129]);
        let text = state_bits(&s, n);
        assert_eq!(text.len(), n);
        assert_eq!(parse_state_bits(&text, n).unwrap(), s);
        assert!(parse_state_bits("01", 3)
            .unwrap_err()
            .contains("2 characters"));
        assert!(parse_state_bits("0x1", 3)
            .unwrap_err()
            .contains("`x` at position 1"));
    }
}
