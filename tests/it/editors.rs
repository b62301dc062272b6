//! The editor grammar stays in step with the grammar of record: its JSON
//! parses, and every keyword of grammar/hpd.pest is coloured as a keyword.

fn json(path: &str) -> serde_json::Value {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{path}: {e}"));
    serde_json::from_str(&text).unwrap_or_else(|e| panic!("{path} is not JSON: {e}"))
}

/// The words of the `keyword` rule of grammar/hpd.pest.
fn pest_keywords() -> Vec<String> {
    let grammar = std::fs::read_to_string("grammar/hpd.pest").unwrap();
    let start = grammar
        .find("\nkeyword = @{")
        .expect("grammar has a keyword rule");
    let body = &grammar[start..];
    let end = body
        .find("~ !ident_char")
        .expect("keyword rule ends with ~ !ident_char");
    body[..end]
        .split('"')
        .skip(1)
        .step_by(2)
        .map(str::to_string)
        .collect()
}

/// Every regex of the grammar whose scope names a keyword or constant.
fn keyword_patterns(v: &serde_json::Value, out: &mut Vec<String>) {
    match v {
        serde_json::Value::Object(m) => {
            let scope = m.get("name").and_then(|n| n.as_str()).unwrap_or("");
            let captured_keyword = m
                .get("captures")
                .map(|c| c.to_string().contains("keyword."))
                .unwrap_or(false);
            if scope.starts_with("keyword.")
                || scope.starts_with("constant.language")
                || captured_keyword
            {
                if let Some(re) = m.get("match").and_then(|r| r.as_str()) {
                    out.push(re.to_string());
                }
            }
            m.values().for_each(|x| keyword_patterns(x, out));
        }
        serde_json::Value::Array(a) => a.iter().for_each(|x| keyword_patterns(x, out)),
        _ => {}
    }
}

#[test]
fn editor_files_are_json() {
    json("editors/vscode/package.json");
    let conf = json("editors/vscode/language-configuration.json");
    assert_eq!(conf["comments"]["lineComment"], "//");
    let grammar = json("editors/vscode/syntaxes/hpd.tmLanguage.json");
    assert_eq!(grammar["scopeName"], "source.hpd");
}

#[test]
fn every_keyword_has_a_keyword_scope() {
    let keywords = pest_keywords();
    assert_eq!(keywords.len(), hpdc::syntax::KEYWORDS.len(), "{keywords:?}");
    for k in hpdc::syntax::KEYWORDS {
        assert!(
            keywords.iter().any(|w| w == k),
            "`{k}` missing from grammar/hpd.pest"
        );
    }
    let mut patterns = Vec::new();
    keyword_patterns(
        &json("editors/vscode/syntaxes/hpd.tmLanguage.json"),
        &mut patterns,
    );
    for k in &keywords {
        let word = |re: &String| {
            re.split(|c: char| !c.is_ascii_alphanumeric() && c != '_')
                .any(|w| w == k)
        };
        assert!(
            patterns.iter().any(word),
            "keyword `{k}` has no keyword scope"
        );
    }
}

#[test]
fn comment_scope_matches_comments() {
    let grammar = json("editors/vscode/syntaxes/hpd.tmLanguage.json");
    assert_eq!(grammar["repository"]["comment"]["match"], "//.*$");
}

/// The VS Code extension starts `hpdc lsp` from its entry point, has the
/// binary-path setting, and its lock file pins the client library it
/// declares.
#[test]
fn the_vscode_extension_is_a_client_of_hpdc_lsp() {
    let pkg = json("editors/vscode/package.json");
    let main = pkg["main"].as_str().expect("an entry point");
    let entry = std::fs::read_to_string(std::path::Path::new("editors/vscode").join(main)).unwrap();
    assert!(
        entry.contains("\"lsp\"") && entry.contains("hpd.server"),
        "{entry}"
    );
    let setting = &pkg["contributes"]["configuration"]["properties"]["hpd.server.path"];
    assert_eq!(setting["default"], "hpdc");
    assert!(
        entry.contains(".get(\"path\")"),
        "the entry point reads the path setting"
    );
    let lock = json("editors/vscode/package-lock.json");
    let want = pkg["dependencies"]["vscode-languageclient"]
        .as_str()
        .unwrap();
    assert_eq!(
        lock["packages"]["node_modules/vscode-languageclient"]["version"],
        want
    );
    assert_eq!(lock["packages"][""]["dependencies"], pkg["dependencies"]);
}

/// The Helix configuration names the server command and the file type.
#[test]
fn the_helix_config_starts_hpdc_lsp() {
    let text = std::fs::read_to_string("editors/helix/languages.toml").unwrap();
    assert!(text.contains("[language-server.hpdc]"));
    assert!(text.contains("command = \"hpdc\"") && text.contains("args = [\"lsp\"]"));
    assert!(
        text.contains("file-types = [\"hpd\"]") && text.contains("language-servers = [\"hpdc\"]")
    );
}
