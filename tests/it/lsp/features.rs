//! Each feature on the shipped examples (crafting and its expert library,
//! which `use`s it) and on broken files.

use super::*;

#[test]
fn the_examples_check_clean_and_every_feature_answers() {
    let (mut c, init) = Client::init(false);
    assert_eq!(init["capabilities"]["positionEncoding"], "utf-16");
    let (expert_uri, expert) = example("crafting-expert.hpd");
    let (craft_uri, craft) = example("crafting.hpd");
    c.open(&expert_uri, &expert);
    let d = c.diagnostics(&expert_uri);
    assert!(d.iter().all(|d| d["severity"] != 1), "{d:?}");

    // Hover on a composite: the derived condition and the flattened plan.
    let h = c.at(
        "textDocument/hover",
        &expert_uri,
        pos16(&expert, "smelt_gold_kit", 0),
        json!({}),
    );
    let text = h["contents"]["value"].as_str().unwrap();
    assert!(
        text.contains("(composite)") && text.contains("derived pre:"),
        "{text}"
    );
    assert!(text.contains("flattened: get_wood, make_stick"), "{text}");
    // On a primitive of the used file, named in a plan.
    let h = c.at(
        "textDocument/hover",
        &expert_uri,
        pos16(&expert, "get_gold_ore", 0),
        json!({}),
    );
    let text = h["contents"]["value"].as_str().unwrap();
    assert!(
        text.contains("(primitive)") && text.contains("effect: `gold_ore`"),
        "{text}"
    );
    assert!(
        text.contains("needed by:") && text.contains("`smelt_gold`"),
        "{text}"
    );
    // On a variable.
    let h = c.at(
        "textDocument/hover",
        &expert_uri,
        pos16(&expert, "furnace_lit", 0),
        json!({}),
    );
    let text = h["contents"]["value"].as_str().unwrap();
    assert!(
        text.contains("set by:") && text.contains("`light_furnace`"),
        "{text}"
    );

    // Definition across the `use`: a step of a plan → crafting.hpd.
    let d = c.at(
        "textDocument/definition",
        &expert_uri,
        pos16(&expert, "get_gold_ore", 0),
        json!({}),
    );
    assert_eq!(d["uri"], craft_uri);
    assert_eq!(
        start_of(&d["range"]),
        pos16(&craft, "skill get_gold_ore", 0).add(6)
    );
    // References of a variable in both files.
    let refs = c.at(
        "textDocument/references",
        &expert_uri,
        pos16(&expert, "furnace_lit", 0),
        json!({"context": {"includeDeclaration": true}}),
    );
    let refs = refs.as_array().unwrap();
    let in_craft = refs.iter().filter(|r| r["uri"] == craft_uri).count();
    let in_expert = refs.iter().filter(|r| r["uri"] == expert_uri).count();
    assert_eq!(in_craft, code_count(&craft, "furnace_lit"));
    assert_eq!(in_expert, code_count(&expert, "furnace_lit"));

    // Rename a skill: every file, and a clash refused with the reason.
    let e = c.at(
        "textDocument/rename",
        &expert_uri,
        pos16(&expert, "make_stick_kit", 0),
        json!({"newName": "stick_kit"}),
    );
    let edits = &e["changes"][&expert_uri];
    assert_eq!(
        edits.as_array().unwrap().len(),
        expert.matches("make_stick_kit").count()
    );
    let id = c.send_request(
        "textDocument/rename",
        json!({"textDocument": {"uri": expert_uri}, "position": pos_json(pos16(&expert, "make_stick_kit", 0)), "newName": "get_wood"}),
    );
    let r = c.reply(&json!(id));
    let msg = r["error"]["message"].as_str().unwrap();
    assert!(
        msg.contains("already") && msg.contains("crafting.hpd"),
        "{msg}"
    );
    let (code, msg) = c.error(
        "textDocument/rename",
        json!({"textDocument": {"uri": expert_uri}, "position": pos_json(pos16(&expert, "make_stick_kit", 0)), "newName": "plan"}),
    );
    assert_eq!(code, -32602, "{msg}");

    // Renaming a primitive from the file that declares it reaches the
    // library too once both are open.
    c.open(&craft_uri, &craft);
    let _ = c.diagnostics(&craft_uri);
    let e = c.at(
        "textDocument/rename",
        &craft_uri,
        pos16(&craft, "skill get_wood", 0).add(6),
        json!({"newName": "chop"}),
    );
    assert_eq!(
        e["changes"][&craft_uri].as_array().unwrap().len(),
        code_count(&craft, "get_wood")
    );
    assert_eq!(
        e["changes"][&expert_uri].as_array().unwrap().len(),
        code_count(&expert, "get_wood")
    );

    // Completion: skills after `plan`, variables after `pre`; never the
    // skill whose plan it is (that would be `hpd::plan_cycle`).
    let plan_at = pos16(&expert, "plan   get_wood", 0).add(7);
    let items = c.at("textDocument/completion", &expert_uri, plan_at, json!({}));
    let labels: Vec<&str> = items["items"]
        .as_array()
        .unwrap()
        .iter()
        .map(|i| i["label"].as_str().unwrap())
        .collect();
    assert!(
        labels.contains(&"get_wood") && labels.contains(&"make_necklace_kit"),
        "{labels:?}"
    );
    assert!(
        !labels.contains(&"make_stick_kit"),
        "the plan's own skill offered: {labels:?}"
    );
    assert!(
        !labels.contains(&"wood"),
        "a variable offered after plan: {labels:?}"
    );
    let pre_at = pos16(&craft, "pre    wood", 0).add(7);
    let items = c.at("textDocument/completion", &craft_uri, pre_at, json!({}));
    let labels: Vec<&str> = items["items"]
        .as_array()
        .unwrap()
        .iter()
        .map(|i| i["label"].as_str().unwrap())
        .collect();
    assert!(
        labels.contains(&"wood") && !labels.contains(&"get_wood"),
        "{labels:?}"
    );

    // Outline, folding, semantic tokens, inlay hints.
    let syms = c.request(
        "textDocument/documentSymbol",
        json!({"textDocument": {"uri": expert_uri}}),
    );
    let names: Vec<&str> = syms
        .as_array()
        .unwrap()
        .iter()
        .map(|s| s["name"].as_str().unwrap())
        .collect();
    assert!(names.contains(&"make_necklace_kit"), "{names:?}");
    let ws = c.request("workspace/symbol", json!({"query": "necklace"}));
    assert!(
        ws.as_array()
            .unwrap()
            .iter()
            .any(|s| s["name"] == "make_necklace"),
        "{ws}"
    );
    let folds = c.request(
        "textDocument/foldingRange",
        json!({"textDocument": {"uri": craft_uri}}),
    );
    let state_line = pos16(&craft, "state {", 0).0;
    assert!(
        folds
            .as_array()
            .unwrap()
            .iter()
            .any(|f| f["startLine"] == state_line),
        "{folds}"
    );
    let toks = c.request(
        "textDocument/semanticTokens/full",
        json!({"textDocument": {"uri": craft_uri}}),
    );
    let data = toks["data"].as_array().unwrap();
    assert_eq!(data.len() % 5, 0);
    // Token types used: keyword (0), skill (1) and variable (2) all occur.
    let types: std::collections::BTreeSet<u64> =
        data.chunks(5).map(|t| t[3].as_u64().unwrap()).collect();
    assert!(
        types.contains(&0) && types.contains(&1) && types.contains(&2),
        "{types:?}"
    );
    let hints = c.request(
        "textDocument/inlayHint",
        json!({"textDocument": {"uri": expert_uri}, "range": {"start": {"line": 0, "character": 0}, "end": {"line": 999, "character": 0}}}),
    );
    let hints = hints.as_array().unwrap();
    assert_eq!(hints.len(), expert.matches("\nskill ").count());
    assert!(
        hints[0]["label"].as_str().unwrap().contains("effect"),
        "{hints:?}"
    );

    // Closing a buffer clears its diagnostics.
    c.notify(
        "textDocument/didClose",
        json!({"textDocument": {"uri": craft_uri}}),
    );
    assert!(c.diagnostics(&craft_uri).is_empty());
    assert!(c.finish().success());
}

/// Occurrences of `word` outside `//` comments.
fn code_count(text: &str, word: &str) -> usize {
    text.lines()
        .map(|l| l.split("//").next().unwrap_or("").matches(word).count())
        .sum()
}

fn pos_json(p: (u32, u32)) -> Value {
    json!({"line": p.0, "character": p.1})
}

trait Add {
    fn add(self, n: u32) -> Self;
}
impl Add for (u32, u32) {
    fn add(self, n: u32) -> Self {
        (self.0, self.1 + n)
    }
}

const MAIN: &str = "domain d
use \"lib.hpd\"
state { wood, stone }
skill get_wood { effect wood }
skill get_stone { pre wod effect stone }
skill both { plan get_wood, get_ston }
skill spare { plan get_wood }
goal stone
";

const LIB: &str = "domain d
skill broken { pre effect }
";

#[test]
fn broken_files_get_every_diagnostic_and_quick_fixes_then_recover() {
    let dir = project("broken", &[("main.hpd", MAIN), ("lib.hpd", LIB)]);
    let main_uri = uri(&dir.join("main.hpd"));
    let (mut c, _) = Client::init(false);
    c.open(&main_uri, MAIN);
    let d = c.diagnostics(&main_uri);
    let cs = codes(&d);
    assert!(
        cs.contains(&"hpd::undefined_variable".to_string()),
        "{cs:?}"
    );
    assert!(cs.contains(&"hpd::undefined_skill".to_string()), "{cs:?}");
    // The used file's syntax error is shown at the `use`, pointing there.
    let at_use = d
        .iter()
        .find(|d| d["message"].as_str().unwrap().starts_with("in `"))
        .unwrap_or_else(|| panic!("no diagnostic at the use: {d:?}"));
    assert_eq!(start_of(&at_use["range"]), pos16(MAIN, "\"lib.hpd\"", 0));
    let related = &at_use["relatedInformation"][0]["location"];
    assert_eq!(related["uri"], uri(&dir.join("lib.hpd")));
    // Help is in the message; the typo's range is the typo.
    let typo = d
        .iter()
        .find(|d| d["code"] == "hpd::undefined_variable")
        .unwrap();
    assert!(
        typo["message"]
            .as_str()
            .unwrap()
            .contains("did you mean `wood`"),
        "{typo}"
    );
    assert_eq!(start_of(&typo["range"]), pos16(MAIN, "wod", 0));

    // Quick fixes: "did you mean", "declare variable".
    let p = pos16(MAIN, "wod", 0);
    let actions = c.request(
        "textDocument/codeAction",
        json!({"textDocument": {"uri": main_uri}, "range": {"start": pos_json(p), "end": pos_json(p)}, "context": {"diagnostics": []}}),
    );
    let titles: Vec<&str> = actions
        .as_array()
        .unwrap()
        .iter()
        .map(|a| a["title"].as_str().unwrap())
        .collect();
    assert!(titles.contains(&"Replace `wod` with `wood`"), "{titles:?}");
    assert!(titles.contains(&"Declare variable `wod`"), "{titles:?}");
    let declare = actions
        .as_array()
        .unwrap()
        .iter()
        .find(|a| a["title"] == "Declare variable `wod`")
        .unwrap();
    let edit = &declare["edit"]["changes"][&main_uri][0];
    assert_eq!(edit["newText"], ", wod");
    assert_eq!(
        start_of(&edit["range"]),
        pos16(MAIN, " }\nskill get_wood", 0)
    );
    let p = pos16(MAIN, "get_ston ", 0);
    let actions = c.request(
        "textDocument/codeAction",
        json!({"textDocument": {"uri": main_uri}, "range": {"start": pos_json(p), "end": pos_json(p)}, "context": {"diagnostics": []}}),
    );
    let fix = &actions[0]["edit"]["changes"][&main_uri][0];
    assert_eq!(fix["newText"], "get_stone");

    // Formatting a file with syntax errors changes nothing.
    let lib_uri = uri(&dir.join("lib.hpd"));
    c.open(&lib_uri, LIB);
    let _ = c.diagnostics(&lib_uri);
    let f = c.request(
        "textDocument/formatting",
        json!({"textDocument": {"uri": lib_uri}, "options": {"tabSize": 4, "insertSpaces": true}}),
    );
    assert_eq!(f, json!([]));

    // Fix the library in its buffer (unsaved): main's check reads the
    // buffer, not the disk.
    c.change(
        &lib_uri,
        2,
        "domain d\nstate { iron }\nskill get_iron { effect iron }\n",
    );
    let _ = c.diagnostics(&lib_uri);
    let fixed = MAIN
        .replace("wod", "wood")
        .replace("get_ston ", "get_stone ")
        .replace("get_ston\n", "get_stone\n");
    c.change(&main_uri, 2, &fixed);
    let mut d = c.diagnostics(&main_uri);
    // The library's change may have published once more for main first.
    while d.iter().any(|d| d["code"] == "hpd::undefined_variable") {
        d = c.diagnostics(&main_uri);
    }
    assert!(
        d.iter().all(|d| d["severity"] == 2),
        "only warnings left: {d:?}"
    );
    // A composite nothing needs (a file without `use`: one that uses
    // another is a library, whose composites are for others).
    let fixed = "domain d\nstate { wood, gold }\nskill get_wood { effect wood }\nskill get_gold { effect gold }\nskill spare { plan get_gold }\ngoal wood\n";
    c.change(&main_uri, 3, fixed);
    let d = c.diagnostics(&main_uri);
    let unused = d
        .iter()
        .find(|d| d["code"] == "hpd::unused_composite")
        .unwrap_or_else(|| panic!("spare is unused: {d:?}"));
    let p = start_of(&unused["range"]);
    let actions = c.request(
        "textDocument/codeAction",
        json!({"textDocument": {"uri": main_uri}, "range": {"start": pos_json(p), "end": pos_json(p)}, "context": {"diagnostics": []}}),
    );
    let remove = actions
        .as_array()
        .unwrap()
        .iter()
        .find(|a| {
            a["title"]
                .as_str()
                .unwrap()
                .starts_with("Remove unused composite")
        })
        .expect("a removal");
    let edit = &remove["edit"]["changes"][&main_uri][0];
    assert_eq!(edit["newText"], "");
    assert_eq!(start_of(&edit["range"]), pos16(fixed, "skill spare", 0));
    assert_eq!(edit["range"]["end"]["line"], pos16(fixed, "goal", 0).0);

    // Formatting: whole document, and a range that touches one line.
    let messy = "domain  d\nstate {a}\nskill  x {effect a}\n";
    c.change(&main_uri, 4, messy);
    let _ = c.diagnostics(&main_uri);
    let f = c.request(
        "textDocument/formatting",
        json!({"textDocument": {"uri": main_uri}, "options": {"tabSize": 4, "insertSpaces": true}}),
    );
    let want = hpdc::format::format_source(messy).unwrap();
    assert_eq!(f[0]["newText"], want);
    let f = c.request(
        "textDocument/rangeFormatting",
        json!({"textDocument": {"uri": main_uri}, "range": {"start": {"line": 0, "character": 0}, "end": {"line": 0, "character": 3}}, "options": {"tabSize": 4, "insertSpaces": true}}),
    );
    let edits = f.as_array().unwrap();
    assert!(!edits.is_empty(), "the first line is not canonical");
    assert!(
        edits.iter().all(|e| e["range"]["start"]["line"] == 0),
        "{edits:?}"
    );
    assert!(c.finish().success());
    let _ = std::fs::remove_dir_all(&dir);
}

/// Non-ASCII comments, a non-ASCII character where a name should be,
/// CRLF line ends and no final newline: the same places in UTF-16 and in
/// UTF-8.
#[test]
fn positions_are_right_in_both_encodings() {
    let text = "domain d // é🍞\r\nstate { wood } // ünïcödé 🍞🍞\r\nskill a { effect wood } // 🍞\r\nskill b { pre wod effect wood } // ✓\r\nskill c { effect wöod }";
    let dir = project("pos", &[("p.hpd", text)]);
    let u = uri(&dir.join("p.hpd"));
    for utf8 in [false, true] {
        let (mut c, init) = Client::init(utf8);
        assert_eq!(
            init["capabilities"]["positionEncoding"],
            if utf8 { "utf-8" } else { "utf-16" }
        );
        let pos = |needle: &str| {
            if utf8 {
                pos8(text, needle, 0)
            } else {
                pos16(text, needle, 0)
            }
        };
        c.open(&u, text);
        let d = c.diagnostics(&u);
        assert!(!d.is_empty());
        for diag in &d {
            let (line, ch) = start_of(&diag["range"]);
            assert!(line <= 4, "{diag}");
            // Every range starts on a character of its line.
            let l = text
                .split('\n')
                .nth(line as usize)
                .unwrap()
                .trim_end_matches('\r');
            let units = if utf8 {
                l.len()
            } else {
                l.encode_utf16().count()
            } as u32;
            assert!(ch <= units, "{diag}");
        }
        let typo = d
            .iter()
            .find(|d| d["code"] == "hpd::undefined_variable")
            .expect("wod");
        assert_eq!(start_of(&typo["range"]), pos("wod"));
        assert_eq!(
            typo["range"]["end"]["character"].as_u64().unwrap() as u32,
            pos("wod").1 + 3
        );
        // Hover on `wood` after the emoji-bearing lines, and at the last
        // (unterminated) line.
        let h = c.at("textDocument/hover", &u, pos("wood }"), json!({}));
        assert_eq!(start_of(&h["range"]), pos("wood }"));
        let sym = c.request(
            "textDocument/documentSymbol",
            json!({"textDocument": {"uri": u}}),
        );
        let last = sym.as_array().unwrap().last().unwrap();
        assert_eq!(last["name"], "c");
        let end = &last["range"]["end"];
        let last_line = text.split('\n').next_back().unwrap();
        let units = if utf8 {
            last_line.len()
        } else {
            last_line.encode_utf16().count()
        };
        assert_eq!(
            (
                end["line"].as_u64().unwrap(),
                end["character"].as_u64().unwrap()
            ),
            (4, units as u64)
        );
        assert!(c.finish().success());
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// A library's belief about a primitive, shown with the skill's own
/// condition when hovering the skill in the `use` block.
#[test]
fn hover_shows_a_librarys_belief_and_the_stated_condition() {
    let p = PathBuf::from("tests/fixtures/check/ok/library.hpd");
    let (u, text) = (uri(&p), std::fs::read_to_string(&p).unwrap());
    let (mut c, _) = Client::init(false);
    c.open(&u, &text);
    let d = c.diagnostics(&u);
    assert!(d.iter().all(|d| d["severity"] != 1), "{d:?}");
    let h = c.at(
        "textDocument/hover",
        &u,
        pos16(&text, "get_iron:", 0),
        json!({}),
    );
    let hover = h["contents"]["value"].as_str().unwrap();
    assert!(
        hover.contains("belief (a library's `use` block): `stick`"),
        "{hover}"
    );
    assert!(hover.contains("the skill's own condition: `"), "{hover}");
    assert!(c.finish().success());
}

/// A skill whose body has an error (an undeclared name in `pre`) is
/// hovered as incomplete, not as if its condition were "none"; a clean
/// skill beside it is not.
#[test]
fn hover_says_a_skill_with_errors_is_incomplete() {
    let text = "domain d\nstate { a, b }\nskill broken { pre ghost effect a }\nskill fine { pre a effect b }\nstart { }\ngoal b\n";
    let dir = project("hover-partial", &[("d.hpd", text)]);
    let u = uri(&dir.join("d.hpd"));
    let (mut c, _) = Client::init(false);
    c.open(&u, text);
    let d = c.diagnostics(&u);
    assert!(d.iter().any(|d| d["severity"] == 1), "{d:?}");
    let hover = |c: &mut Client, needle| {
        let h = c.at("textDocument/hover", &u, pos16(text, needle, 0), json!({}));
        h["contents"]["value"].as_str().unwrap().to_string()
    };
    let broken = hover(&mut c, "broken");
    assert!(
        broken.contains("**incomplete**: this skill has 1 error"),
        "{broken}"
    );
    let fine = hover(&mut c, "fine");
    assert!(!fine.contains("incomplete"), "{fine}");
    assert!(fine.contains("- pre: `a`"), "{fine}");
    assert!(c.finish().success());
    let _ = std::fs::remove_dir_all(&dir);
}
