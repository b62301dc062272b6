//! Bad input gets error replies and the server goes on; a check is
//! superseded by the next edit and a parked request can be cancelled; a
//! client that leaves without `shutdown` ends the server.

use super::*;

#[test]
fn bad_messages_get_error_replies_and_the_server_goes_on() {
    let (mut c, _) = Client::init(false);
    // Not JSON: a parse error with id null.
    c.raw(b"{this is not json");
    let m = c.next();
    assert_eq!(m["error"]["code"], -32700, "{m}");
    assert_eq!(m["id"], Value::Null);
    // JSON, but no message.
    c.raw(b"[1, 2]");
    assert_eq!(c.next()["error"]["code"], -32600);
    let (craft_uri, craft) = example("crafting.hpd");
    // A request about a file never opened.
    let (code, msg) = c.error(
        "textDocument/hover",
        json!({"textDocument": {"uri": craft_uri}, "position": {"line": 0, "character": 0}}),
    );
    assert_eq!(code, -32602);
    assert!(msg.contains("not open"), "{msg}");
    // Unknown method; bad params.
    assert_eq!(c.error("textDocument/teleport", json!({})).0, -32601);
    c.open(&craft_uri, &craft);
    let _ = c.diagnostics(&craft_uri);
    let (code, _) = c.error(
        "textDocument/hover",
        json!({"textDocument": {"uri": craft_uri}, "position": "here"}),
    );
    assert_eq!(code, -32602);
    // A position past the last line.
    let (code, msg) = c.error(
        "textDocument/hover",
        json!({"textDocument": {"uri": craft_uri}, "position": {"line": 100000, "character": 0}}),
    );
    assert_eq!(code, -32602);
    assert!(msg.contains("outside the text"), "{msg}");
    // A change whose range is outside the text is ignored, not applied.
    c.notify(
        "textDocument/didChange",
        json!({"textDocument": {"uri": craft_uri, "version": 2}, "contentChanges": [{"range": {"start": {"line": 9999, "character": 0}, "end": {"line": 9999, "character": 1}}, "text": "x"}]}),
    );
    let _ = c.diagnostics(&craft_uri);
    // Still answering.
    let h = c.at(
        "textDocument/hover",
        &craft_uri,
        pos16(&craft, "get_wood", 0),
        json!({}),
    );
    assert!(h["contents"]["value"]
        .as_str()
        .unwrap()
        .contains("get_wood"));
    // A file with every kind of error, then a good one: still answering.
    let awful = "domain\nuse \"nowhere.hpd\"\nstate { a, a, \u{1F35E} }\nskill s { pre b effect a fail 7 plan t }\nskill t { plan s }\nskill u { effect ((((a\ngoal\n";
    let dir = project("awful", &[("awful.hpd", awful)]);
    let awful_uri = uri(&dir.join("awful.hpd"));
    c.open(&awful_uri, awful);
    let d = c.diagnostics(&awful_uri);
    assert!(d.len() >= 3, "{d:?}");
    for method in [
        "textDocument/documentSymbol",
        "textDocument/foldingRange",
        "textDocument/semanticTokens/full",
    ] {
        c.request(method, json!({"textDocument": {"uri": awful_uri}}));
    }
    for (line, ch) in [(0, 0), (3, 12), (5, 20), (6, 0)] {
        c.at("textDocument/hover", &awful_uri, (line, ch), json!({}));
        c.at("textDocument/completion", &awful_uri, (line, ch), json!({}));
        c.at("textDocument/definition", &awful_uri, (line, ch), json!({}));
    }
    // Requests after shutdown are refused; exit ends it with 0.
    c.request("shutdown", Value::Null);
    assert_eq!(c.error("textDocument/hover", json!({})).0, -32600);
    c.notify("exit", Value::Null);
    assert!(c.wait().success());
    let _ = std::fs::remove_dir_all(&dir);
}

/// A domain big enough that its check takes a while.
fn big_domain(n: usize) -> String {
    let mut s = String::from("domain big\nstate {\n");
    for i in 0..n {
        s.push_str(&format!("    v{i},\n"));
    }
    s.push_str("}\n");
    for i in 0..n {
        let pre = if i == 0 {
            "none".to_string()
        } else {
            format!("v{}", i - 1)
        };
        s.push_str(&format!(
            "skill s{i} {{\n    pre    {pre}\n    effect v{i}\n}}\n"
        ));
    }
    s.push_str(&format!("goal v{}\n", n - 1));
    s
}

#[test]
fn edits_supersede_checks_and_parked_requests_can_be_cancelled() {
    let (mut c, _) = Client::init(false);
    let dir = project("big", &[]);
    let u = uri(&dir.join("big.hpd"));
    let text = big_domain(20_000);
    c.open(&u, &text);
    // At once: a hover (parked until the check is done), its cancel.
    let id = c.send_request(
        "textDocument/hover",
        json!({"textDocument": {"uri": u}, "position": {"line": 3, "character": 5}}),
    );
    c.notify("$/cancelRequest", json!({"id": id}));
    let r = c.reply(&json!(id));
    assert_eq!(r["error"]["code"], -32800, "{r}");
    // Five quick edits: what is published last is the last text's check,
    // whose one error names the last typo.
    for v in 0..5 {
        let t = text.replacen("pre    v0\n", &format!("pre    typo{v}\n"), 1);
        c.change(&u, v + 2, &t);
    }
    let start = Instant::now();
    let last = loop {
        let d = c.diagnostics(&u);
        if d.iter()
            .any(|d| d["message"].as_str().unwrap().contains("typo4"))
        {
            break d;
        }
        assert!(
            start.elapsed() < WAIT,
            "never published the last edit's check"
        );
    };
    assert!(last
        .iter()
        .all(|d| !d["message"].as_str().unwrap().contains("typo3")));
    // Requests wait for the current text's check, not an older one.
    let t4 = text.replacen("pre    v0\n", "pre    typo4\n", 1);
    let h = c.at("textDocument/hover", &u, pos16(&t4, "typo4", 0), json!({}));
    let text4 = h["contents"]["value"].as_str().unwrap_or("");
    assert!(
        text4.contains("`typo4`") && text4.contains("not declared"),
        "{h}"
    );
    assert!(c.finish().success());
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_client_that_leaves_without_shutdown_ends_the_server() {
    let (mut c, _) = Client::init(false);
    let (u, t) = example("crafting.hpd");
    c.open(&u, &t);
    let _ = c.diagnostics(&u);
    drop(c.stdin.take());
    let status = c.wait();
    assert_eq!(
        status.code(),
        Some(1),
        "no shutdown: exit 1 (the protocol's)"
    );
}
