//! Go to definition, find references, rename, and the outline (document
//! and workspace symbols): all from the occurrence index and the model's
//! declarations.
//!
//! What it must never do: rename to a name the language does not accept
//! (the parser is asked) or one that is declared already (the model is
//! asked), or edit a file the check did not read.

use super::index::{Analyzed, Kind, Occurrence};
use super::server::{invalid, json, offset, Fail};
use crate::check::FileId;
use crate::syntax::ast::ItemKind;
use lsp_types as lt;
use serde_json::Value;
use std::collections::BTreeMap;

fn occurrence_at(a: &Analyzed, pos: lt::Position) -> Result<Option<&Occurrence>, Fail> {
    Ok(a.at(a.root(), offset(a, pos)?))
}

pub fn definition(a: &Analyzed, p: lt::GotoDefinitionParams) -> Result<Value, Fail> {
    let pos = p.text_document_position_params.position;
    let at = offset(a, pos)?;
    let root = a.root();
    if let Some(o) = a.at(root, at) {
        let loc = a
            .declaration(o.kind, &o.name)
            .and_then(|(f, s)| a.location(f, s));
        return json(loc.map(lt::GotoDefinitionResponse::Scalar));
    }
    // On a `use` path: the file it names.
    let target = a.analysis.files[root.0 as usize].as_ref().and_then(|info| {
        info.uses
            .iter()
            .find(|e| e.span.start <= at && at <= e.span.end)
            .and_then(|e| e.target)
    });
    let loc = target.and_then(|t| a.uri(t).map(|u| lt::Location::new(u, lt::Range::default())));
    json(loc.map(lt::GotoDefinitionResponse::Scalar))
}

pub fn references(a: &Analyzed, p: lt::ReferenceParams) -> Result<Value, Fail> {
    let Some(o) = occurrence_at(a, p.text_document_position.position)? else {
        return json(Vec::<lt::Location>::new());
    };
    let with_decl = p.context.include_declaration;
    let locs: Vec<lt::Location> = a
        .all(o.kind, &o.name)
        .into_iter()
        .filter(|(_, r)| with_decl || !r.declaration)
        .filter_map(|(f, r)| a.location(f, r.span))
        .collect();
    json(locs)
}

pub fn prepare_rename(a: &Analyzed, p: lt::TextDocumentPositionParams) -> Result<Value, Fail> {
    match occurrence_at(a, p.position)? {
        Some(o) if a.declaration(o.kind, &o.name).is_some() => {
            json(lt::PrepareRenameResponse::Range(a.range(a.root(), o.span)))
        }
        Some(o) => Err(invalid(format!(
            "`{}` is not declared: nothing to rename",
            o.name
        ))),
        None => Err(invalid("no skill or variable name here")),
    }
}

/// Whether `name` is one identifier the language accepts, asked of the
/// parser (keywords and punctuation are not).
fn valid_name(name: &str) -> bool {
    let parsed = crate::syntax::parse(&format!("domain d\nstate {{ {name} }}\n"));
    parsed.errors.is_empty()
        && parsed
            .file
            .items
            .iter()
            .any(|i| matches!(&i.kind, ItemKind::State(v) if v.len() == 1 && v[0].name == name))
}

fn kind_word(k: Kind) -> &'static str {
    match k {
        Kind::Skill => "skill",
        Kind::Variable => "variable",
    }
}

/// Edits by file address: the address, then its edits.
pub type Changes = BTreeMap<String, (lt::Url, Vec<lt::TextEdit>)>;

/// What a rename renames, once checked: the kind, the old and new name,
/// and the path of the file that declares it.
pub struct Renaming {
    pub kind: Kind,
    pub old: String,
    pub new: String,
    pub declared_in: Option<std::path::PathBuf>,
}

pub fn rename(a: &Analyzed, p: lt::RenameParams) -> Result<(Renaming, Changes), Fail> {
    let Some(o) = occurrence_at(a, p.text_document_position.position)? else {
        return Err(invalid("no skill or variable name here"));
    };
    let new = p.new_name.trim();
    if !valid_name(new) {
        return Err(invalid(format!(
            "`{new}` is not a name: a letter or `_`, then letters, digits or `_`, and not a keyword"
        )));
    }
    let Some((decl_file, _)) = a.declaration(o.kind, &o.name) else {
        return Err(invalid(format!(
            "`{}` is not declared: nothing to rename",
            o.name
        )));
    };
    let r = Renaming {
        kind: o.kind,
        old: o.name.clone(),
        new: new.to_string(),
        declared_in: a.paths[decl_file.0 as usize].clone(),
    };
    let mut changes = Changes::new();
    rename_in(a, &r, &mut changes)?;
    Ok((r, changes))
}

/// Add the edits of renaming `r` in the files of `a` not edited yet,
/// refusing a name declared already in `a`'s domain.
pub fn rename_in(a: &Analyzed, r: &Renaming, changes: &mut Changes) -> Result<(), Fail> {
    if r.new != r.old {
        if let Some((f, s)) = a.declaration(r.kind, &r.new) {
            let src = a.analysis.checked.sources.get(f);
            let (line, col) = src.line_col(s.start);
            return Err(invalid(format!(
                "cannot rename to `{}`: a {} of that name is declared already at {}:{line}:{col}",
                r.new,
                kind_word(r.kind),
                src.name
            )));
        }
    }
    let mut here = Changes::new();
    for (f, o) in a.all(r.kind, &r.old) {
        let Some(uri) = a.uri(f) else { continue };
        if changes.contains_key(uri.as_str()) {
            continue;
        }
        here.entry(uri.to_string())
            .or_insert_with(|| (uri, Vec::new()))
            .1
            .push(lt::TextEdit::new(a.range(f, o.span), r.new.clone()));
    }
    changes.extend(here);
    Ok(())
}

pub fn workspace_edit(changes: Changes) -> Result<Value, Fail> {
    let changes: std::collections::HashMap<lt::Url, Vec<lt::TextEdit>> =
        changes.into_values().collect();
    json(lt::WorkspaceEdit {
        changes: Some(changes),
        ..Default::default()
    })
}

/// One outline entry: name, kind, the item's span and the name's span,
/// a detail and children.
struct Entry<'n> {
    name: &'n str,
    kind: lt::SymbolKind,
    full: crate::syntax::ast::Span,
    sel: crate::syntax::ast::Span,
    detail: Option<String>,
    children: Option<Vec<lt::DocumentSymbol>>,
}

#[allow(deprecated)] // `DocumentSymbol::deprecated` must be written to build one.
fn symbol(a: &Analyzed, f: FileId, e: Entry<'_>) -> lt::DocumentSymbol {
    lt::DocumentSymbol {
        name: e.name.to_string(),
        detail: e.detail,
        kind: e.kind,
        tags: None,
        deprecated: None,
        range: a.range(f, e.full),
        selection_range: a.range(f, e.sel),
        children: e.children,
    }
}

/// The outline: the domain, the state block with its variables, each
/// skill (primitive or composite), start, curriculum and goal.
pub fn document_symbols(a: &Analyzed) -> Result<Value, Fail> {
    let root = a.root();
    let Some(Some(info)) = a.analysis.files.get(root.0 as usize) else {
        return json(Vec::<lt::DocumentSymbol>::new());
    };
    let mut out = Vec::new();
    for item in &info.ast.items {
        let s = match &item.kind {
            ItemKind::Domain(d) => symbol(
                a,
                root,
                Entry {
                    name: &d.name,
                    kind: lt::SymbolKind::MODULE,
                    full: item.span,
                    sel: d.span,
                    detail: Some("domain".into()),
                    children: None,
                },
            ),
            ItemKind::State(vars) => {
                let children = vars
                    .iter()
                    .map(|v| {
                        symbol(
                            a,
                            root,
                            Entry {
                                name: &v.name,
                                kind: lt::SymbolKind::VARIABLE,
                                full: v.span,
                                sel: v.span,
                                detail: None,
                                children: None,
                            },
                        )
                    })
                    .collect();
                symbol(
                    a,
                    root,
                    Entry {
                        name: "state",
                        kind: lt::SymbolKind::NAMESPACE,
                        full: item.span,
                        sel: item.span,
                        detail: None,
                        children: Some(children),
                    },
                )
            }
            ItemKind::Skill(s) => {
                let composite = s.plan().is_some();
                let detail = if composite { "composite" } else { "primitive" };
                let kind = if composite {
                    lt::SymbolKind::CLASS
                } else {
                    lt::SymbolKind::FUNCTION
                };
                symbol(
                    a,
                    root,
                    Entry {
                        name: &s.name.name,
                        kind,
                        full: item.span,
                        sel: s.name.span,
                        detail: Some(detail.into()),
                        children: None,
                    },
                )
            }
            ItemKind::Use(u) => symbol(
                a,
                root,
                Entry {
                    name: &format!("use \"{}\"", u.path),
                    kind: lt::SymbolKind::FILE,
                    full: item.span,
                    sel: u.span,
                    detail: None,
                    children: None,
                },
            ),
            ItemKind::Start(_) => symbol(
                a,
                root,
                Entry {
                    name: "start",
                    kind: lt::SymbolKind::OBJECT,
                    full: item.span,
                    sel: item.span,
                    detail: None,
                    children: None,
                },
            ),
            ItemKind::Curriculum(_) => symbol(
                a,
                root,
                Entry {
                    name: "curriculum",
                    kind: lt::SymbolKind::ARRAY,
                    full: item.span,
                    sel: item.span,
                    detail: None,
                    children: None,
                },
            ),
            ItemKind::Goal(_) => symbol(
                a,
                root,
                Entry {
                    name: "goal",
                    kind: lt::SymbolKind::EVENT,
                    full: item.span,
                    sel: item.span,
                    detail: None,
                    children: None,
                },
            ),
            ItemKind::Noise(_) => symbol(
                a,
                root,
                Entry {
                    name: "noise",
                    kind: lt::SymbolKind::CONSTANT,
                    full: item.span,
                    sel: item.span,
                    detail: None,
                    children: None,
                },
            ),
        };
        out.push(s);
    }
    json(out)
}

/// Every declared skill and variable of every open buffer's domain whose
/// name holds the query (case-insensitive), each once.
#[allow(deprecated)] // `SymbolInformation::deprecated` must be written to build one.
pub fn workspace_symbols<'a>(
    checks: impl Iterator<Item = &'a Analyzed>,
    params: Value,
) -> Result<Value, Fail> {
    let p: lt::WorkspaceSymbolParams =
        serde_json::from_value(params).map_err(|e| invalid(format!("bad params: {e}")))?;
    let q = p.query.to_lowercase();
    let mut seen = BTreeMap::new();
    for a in checks {
        for (i, occ) in a.occurrences.iter().enumerate() {
            let f = FileId(i as u32);
            for o in occ
                .iter()
                .filter(|o| o.declaration && o.name.to_lowercase().contains(&q))
            {
                let Some(location) = a.location(f, o.span) else {
                    continue;
                };
                let key = (location.uri.to_string(), o.span.start);
                let kind = match o.kind {
                    Kind::Skill => lt::SymbolKind::FUNCTION,
                    Kind::Variable => lt::SymbolKind::VARIABLE,
                };
                seen.entry(key).or_insert(lt::SymbolInformation {
                    name: o.name.clone(),
                    kind,
                    tags: None,
                    deprecated: None,
                    location,
                    container_name: Some(a.analysis.checked.model.name.clone()),
                });
            }
        }
    }
    json(seen.into_values().collect::<Vec<_>>())
}
