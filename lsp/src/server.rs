//! The main loop's state: open documents, their latest analyses, and the
//! requests waiting for an analysis.

use crate::analysis::Analysis;
use crate::features;
use crate::view::{self, Edit, View};
use crate::worker::{Done, Job, Running};
use crate::CHECKED;
use crossbeam_channel::Sender;
use lsp_server::{ErrorCode, Message, Notification, Request, Response};
use lsp_types as lsp;
use lsp_types::notification::Notification as _;
use missionc_diagnostics::LineIndex;
use std::collections::HashMap;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::time::{Duration, Instant};

/// The requests answered from a previous analysis through the edits made
/// since, when that is exact (the others wait for the current one).
const MAPPED: [&str; 4] = [
    "textDocument/hover",
    "textDocument/definition",
    "textDocument/references",
    "textDocument/completion",
];

/// An open document as the client has it.
struct Doc {
    uri: lsp::Uri,
    /// Which opening of the document this is.
    generation: u64,
    /// The client's version number (published with diagnostics).
    version: i32,
    /// Changes applied since the document was opened: the server's own
    /// version count, which a client's numbering cannot confuse.
    revision: u64,
    /// The text, with its line starts.
    lines: LineIndex,
    /// The edits since the text of the document's analysis, oldest first,
    /// with the revision each produced.
    edits: Vec<(u64, Edit)>,
}

/// Why a request has no answer yet, or an error one.
enum Failure {
    /// The view's analysis cannot answer exactly: wait for the current one.
    Stale,
    /// The error response to send.
    Error(ErrorCode, String),
}

fn refused(r: features::Refused) -> Failure {
    Failure::Error(ErrorCode::InvalidParams, r.0)
}

impl From<view::Stale> for Failure {
    fn from(_: view::Stale) -> Failure {
        Failure::Stale
    }
}

pub(crate) struct Server {
    out: Sender<Message>,
    jobs: Sender<Job>,
    /// The model stage running now, cancelled when its document changes.
    running: Running,
    docs: HashMap<String, Doc>,
    analyses: HashMap<String, Analysis>,
    /// Requests waiting for the language stage of their document's version.
    waiting: Vec<(String, Request)>,
    /// Documents opened so far (the next generation).
    opened: u64,
    /// Where replaced analyses go to be dropped: freeing the tree of a
    /// 60,000-region mission takes 20 ms, which the main loop does not wait for.
    janitor: Sender<Analysis>,
    /// How long a model stage may take before the language stage's
    /// diagnostics are published alone.
    grace: Duration,
    /// Revisions whose language-stage diagnostics are held back, and until when.
    held: Vec<(String, u64, Instant)>,
}

fn decode<P: serde::de::DeserializeOwned>(v: &serde_json::Value) -> serde_json::Result<P> {
    P::deserialize(v)
}

fn params<P: serde::de::DeserializeOwned>(v: &serde_json::Value) -> Option<P> {
    decode(v).ok()
}

/// A request's result as JSON.
fn json(r: impl serde::Serialize) -> Result<serde_json::Value, Failure> {
    serde_json::to_value(r).map_err(|e| Failure::Error(ErrorCode::InternalError, e.to_string()))
}

/// The document a request is about.
fn request_uri(req: &Request) -> Option<String> {
    req.params
        .get("textDocument")
        .and_then(|t| t.get("uri"))
        .and_then(|u| u.as_str())
        .map(str::to_string)
}

/// Applies one change event (a range in UTF-16 positions, or the whole
/// text) to a document's text and returns it as an [`Edit`]. The line index
/// is updated in place, so a change with many events (multi-cursor edits)
/// on a large file costs a text move per event, not a scan.
fn apply(lines: &mut LineIndex, change: lsp::TextDocumentContentChangeEvent) -> Edit {
    let (start, end) = match change.range {
        Some(r) => {
            let start = features::offset(lines, r.start);
            (start, features::offset(lines, r.end).max(start))
        }
        None => (0, lines.text().len()),
    };
    let (start, end) = lines.replace(start, end, &change.text);
    Edit {
        start,
        end,
        len: change.text.len(),
    }
}

impl Server {
    pub(crate) fn new(
        out: Sender<Message>,
        jobs: Sender<Job>,
        running: Running,
        grace: Duration,
    ) -> Server {
        let (janitor, garbage) = crossbeam_channel::unbounded::<Analysis>();
        // If the thread cannot start, analyses are dropped where they are.
        let _ = std::thread::Builder::new()
            .name("missionc-janitor".into())
            .spawn(move || garbage.into_iter().for_each(drop));
        Server {
            out,
            jobs,
            running,
            docs: HashMap::new(),
            analyses: HashMap::new(),
            waiting: Vec::new(),
            opened: 0,
            janitor,
            grace,
            held: Vec::new(),
        }
    }

    fn send(&self, m: impl Into<Message>) {
        // A closed channel means the client is gone; the main loop sees it.
        let _ = self.out.send(m.into());
    }

    pub(crate) fn notification(&mut self, n: Notification) {
        use lsp::notification::{DidChangeTextDocument, DidCloseTextDocument, DidOpenTextDocument};
        match n.method.as_str() {
            DidOpenTextDocument::METHOD => {
                let Some(p) = params::<lsp::DidOpenTextDocumentParams>(&n.params) else {
                    return;
                };
                let key = p.text_document.uri.as_str().to_string();
                self.opened += 1;
                let doc = Doc {
                    uri: p.text_document.uri,
                    generation: self.opened,
                    version: p.text_document.version,
                    revision: 0,
                    lines: LineIndex::new(&p.text_document.text),
                    edits: Vec::new(),
                };
                self.docs.insert(key.clone(), doc);
                // A reopened document starts afresh.
                self.discard(&key);
                self.analyse(&key);
            }
            DidChangeTextDocument::METHOD => {
                let Some(p) = params::<lsp::DidChangeTextDocumentParams>(&n.params) else {
                    return;
                };
                let key = p.text_document.uri.as_str().to_string();
                let Some(doc) = self.docs.get_mut(&key) else {
                    return;
                };
                doc.revision += 1;
                for change in p.content_changes {
                    let edit = apply(&mut doc.lines, change);
                    doc.edits.push((doc.revision, edit));
                }
                doc.version = p.text_document.version;
                self.analyse(&key);
            }
            DidCloseTextDocument::METHOD => {
                let Some(p) = params::<lsp::DidCloseTextDocumentParams>(&n.params) else {
                    return;
                };
                let key = p.text_document.uri.as_str().to_string();
                self.docs.remove(&key);
                self.discard(&key);
                self.held.retain(|(u, _, _)| *u != key);
                self.publish_raw(p.text_document.uri, Vec::new(), None);
                for req in self.take_waiting(&key) {
                    self.send(Response::new_ok(req.id, serde_json::Value::Null));
                }
            }
            "$/cancelRequest" => {
                let Some(id) = n.params.get("id").cloned() else {
                    return;
                };
                let (cancelled, kept): (Vec<_>, Vec<_>) = std::mem::take(&mut self.waiting)
                    .into_iter()
                    .partition(|(_, r)| serde_json::to_value(&r.id).ok().as_ref() == Some(&id));
                self.waiting = kept;
                for (_, req) in cancelled {
                    self.send(Response::new_err(
                        req.id,
                        ErrorCode::RequestCanceled as i32,
                        "cancelled".to_string(),
                    ));
                }
            }
            _ => {}
        }
    }

    fn discard(&mut self, key: &str) {
        if let Some(old) = self.analyses.remove(key) {
            let _ = self.janitor.send(old);
        }
    }

    /// Whether a request still waits for an analysis.
    pub(crate) fn has_waiting(&self) -> bool {
        !self.waiting.is_empty()
    }

    /// Answers every waiting request with an error (the server is going
    /// away, and every request gets a response).
    pub(crate) fn refuse_waiting(&mut self, why: &str) {
        for (_, req) in std::mem::take(&mut self.waiting) {
            self.send(Response::new_err(
                req.id,
                ErrorCode::RequestCanceled as i32,
                why.to_string(),
            ));
        }
    }

    fn take_waiting(&mut self, key: &str) -> Vec<Request> {
        let (now, later): (Vec<_>, Vec<_>) = std::mem::take(&mut self.waiting)
            .into_iter()
            .partition(|(u, _)| u == key);
        self.waiting = later;
        now.into_iter().map(|(_, r)| r).collect()
    }

    fn analyse(&self, key: &str) {
        if let Some(doc) = self.docs.get(key) {
            // An older version's model stage would be thrown away: stop it.
            // Before the new job is sent, so that the stage cancelled is
            // never the new version's own (the worker may take the job and
            // start its model stage at once); a job the worker took before
            // it published its flag is caught by the worker itself.
            if let Ok(r) = self.running.lock() {
                if let Some((uri, cancel)) = r.as_ref() {
                    if uri == key {
                        cancel.cancel();
                    }
                }
            }
            let _ = self.jobs.send(Job {
                uri: key.to_string(),
                generation: doc.generation,
                version: doc.version,
                revision: doc.revision,
                text: doc.lines.text().to_string(),
            });
        }
    }

    pub(crate) fn done(&mut self, d: Done) {
        match d {
            Done::Language {
                uri,
                generation,
                analysis,
            } => {
                let Some(doc) = self
                    .docs
                    .get_mut(&uri)
                    .filter(|d| d.generation == generation)
                else {
                    return;
                };
                let newer = self
                    .analyses
                    .get(&uri)
                    .is_none_or(|a| a.revision < analysis.revision);
                if !newer {
                    return;
                }
                // Kept even if the document moved on: requests are answered
                // from it through the edits made since.
                doc.edits.retain(|(r, _)| *r > analysis.revision);
                let current = doc.revision == analysis.revision;
                self.held.retain(|(u, _, _)| *u != uri);
                if current && analysis.complete {
                    self.publish(&uri, &analysis);
                    self.checked(&uri, analysis.version);
                } else if current {
                    let until = Instant::now() + self.grace;
                    self.held.push((uri.clone(), analysis.revision, until));
                }
                if let Some(old) = self.analyses.insert(uri.clone(), *analysis) {
                    let _ = self.janitor.send(old);
                }
                if current {
                    for req in self.take_waiting(&uri) {
                        self.answer(req);
                    }
                }
            }
            Done::Models {
                uri,
                generation,
                revision,
                diagnostics,
            } => {
                if self
                    .docs
                    .get(&uri)
                    .is_none_or(|d| d.generation != generation)
                {
                    return;
                }
                let Some(a) = self.analyses.get_mut(&uri) else {
                    return;
                };
                if a.revision != revision {
                    return;
                }
                a.diagnostics = diagnostics;
                a.complete = true;
                let current = self.docs.get(&uri).is_some_and(|d| d.revision == revision);
                self.held.retain(|(u, _, _)| *u != uri);
                if let (Some(a), true) = (self.analyses.get(&uri), current) {
                    self.publish(&uri, a);
                    self.checked(&uri, a.version);
                }
            }
        }
    }

    /// When the next held-back publication is due.
    pub(crate) fn next_deadline(&self) -> Option<Instant> {
        self.held.iter().map(|(_, _, at)| *at).min()
    }

    /// Publishes the language-stage diagnostics whose model stage is late.
    pub(crate) fn expire(&mut self) {
        let now = Instant::now();
        let (due, later): (Vec<_>, Vec<_>) = std::mem::take(&mut self.held)
            .into_iter()
            .partition(|(_, _, at)| *at <= now);
        self.held = later;
        for (uri, revision, _) in due {
            let current = self.docs.get(&uri).is_some_and(|d| d.revision == revision);
            if let (Some(a), true) = (self.analyses.get(&uri), current) {
                if a.revision == revision && !a.complete {
                    self.publish(&uri, a);
                }
            }
        }
    }

    /// Tells the client that the diagnostics just published for `version`
    /// are complete (both stages ran). `$/` notifications may be ignored by
    /// clients (LSP 3.17 "$ Notifications"); tests and benchmarks wait for it.
    fn checked(&self, key: &str, version: i32) {
        if let Some(doc) = self.docs.get(key) {
            self.send(Notification::new(
                CHECKED.to_string(),
                serde_json::json!({"uri": doc.uri, "version": version}),
            ));
        }
    }

    fn publish(&self, key: &str, a: &Analysis) {
        let Some(doc) = self.docs.get(key) else {
            return;
        };
        let diagnostics = a
            .diagnostics
            .iter()
            .map(|d| features::diagnostic(&doc.uri, &a.lines, d))
            .collect();
        self.publish_raw(doc.uri.clone(), diagnostics, Some(a.version));
    }

    fn publish_raw(&self, uri: lsp::Uri, diagnostics: Vec<lsp::Diagnostic>, version: Option<i32>) {
        let p = lsp::PublishDiagnosticsParams {
            uri,
            diagnostics,
            version,
        };
        self.send(Notification::new(
            lsp::notification::PublishDiagnostics::METHOD.to_string(),
            p,
        ));
    }

    /// Answers at once when the document's analysis is current, or when the
    /// answer maps exactly from the last analysis through the edits since
    /// ([`MAPPED`] requests); otherwise the request waits for the language
    /// stage of the current version.
    pub(crate) fn request(&mut self, req: Request) {
        let Some(uri) = request_uri(&req) else {
            self.answer(req);
            return;
        };
        let Some(doc) = self.docs.get(&uri) else {
            self.answer(req); // not open: answered with nothing
            return;
        };
        let Some(a) = self.analyses.get(&uri) else {
            self.waiting.push((uri, req));
            return;
        };
        if doc.revision == a.revision {
            self.answer(req);
            return;
        }
        if !MAPPED.contains(&req.method.as_str()) {
            self.waiting.push((uri, req));
            return;
        }
        let edits: Vec<Edit> = doc.edits.iter().map(|(_, e)| *e).collect();
        let view = View {
            analysis: a,
            current: &doc.lines,
            edits: &edits,
        };
        match self.attempt(&req, Some(&view)) {
            Err(Failure::Stale) => self.waiting.push((uri, req)),
            result => self.respond(req, result),
        }
    }

    /// Answers from the document's current analysis (with nothing for a
    /// document that is not open).
    fn answer(&self, req: Request) {
        let a = request_uri(&req).and_then(|u| self.analyses.get(&u));
        let view = a.map(View::current);
        let result = self.attempt(&req, view.as_ref());
        self.respond(req, result);
    }

    fn attempt(
        &self,
        req: &Request,
        view: Option<&View<'_>>,
    ) -> Result<serde_json::Value, Failure> {
        // A bug in one feature answers that request with an error; the
        // server goes on.
        catch_unwind(AssertUnwindSafe(|| self.result(req, view))).unwrap_or_else(|_| {
            Err(Failure::Error(
                ErrorCode::InternalError,
                format!("internal error answering `{}`", req.method),
            ))
        })
    }

    fn respond(&self, req: Request, result: Result<serde_json::Value, Failure>) {
        let response = match result {
            Ok(v) => Response::new_ok(req.id, v),
            Err(Failure::Error(code, message)) => Response::new_err(req.id, code as i32, message),
            // A current view is never stale; nothing to say.
            Err(Failure::Stale) => Response::new_ok(req.id, serde_json::Value::Null),
        };
        self.send(response);
    }

    fn result(&self, req: &Request, view: Option<&View<'_>>) -> Result<serde_json::Value, Failure> {
        use lsp::request::*;
        let bad = |e: serde_json::Error| Failure::Error(ErrorCode::InvalidParams, e.to_string());
        let doc_uri = request_uri(req)
            .and_then(|u| self.docs.get(&u))
            .map(|d| &d.uri);
        let with_uri = view.zip(doc_uri);
        match req.method.as_str() {
            HoverRequest::METHOD => {
                let p: lsp::HoverParams = decode(&req.params).map_err(bad)?;
                let pos = p.text_document_position_params.position;
                let r = match view {
                    Some(v) => features::hover(v, pos)?,
                    None => None,
                };
                json(r)
            }
            GotoDefinition::METHOD => {
                let p: lsp::GotoDefinitionParams = decode(&req.params).map_err(bad)?;
                let pos = p.text_document_position_params.position;
                let r = match with_uri {
                    Some((v, u)) => features::definition(v, u, pos)?,
                    None => None,
                };
                json(r.map(lsp::GotoDefinitionResponse::Array))
            }
            References::METHOD => {
                let p: lsp::ReferenceParams = decode(&req.params).map_err(bad)?;
                let pos = p.text_document_position.position;
                let decl = p.context.include_declaration;
                let r = match with_uri {
                    Some((v, u)) => features::references(v, u, pos, decl)?,
                    None => None,
                };
                json(r)
            }
            Completion::METHOD => {
                let p: lsp::CompletionParams = decode(&req.params).map_err(bad)?;
                let pos = p.text_document_position.position;
                let r = view.map(|v| lsp::CompletionResponse::List(features::completion(v, pos)));
                json(r)
            }
            DocumentSymbolRequest::METHOD => {
                let r =
                    view.map(|v| lsp::DocumentSymbolResponse::Nested(v.analysis.outline.clone()));
                json(r)
            }
            PrepareRenameRequest::METHOD => {
                let p: lsp::TextDocumentPositionParams = decode(&req.params).map_err(bad)?;
                let r = match view {
                    Some(v) => features::prepare_rename(v.analysis, p.position).map_err(refused)?,
                    None => None,
                };
                json(r)
            }
            Rename::METHOD => {
                let p: lsp::RenameParams = decode(&req.params).map_err(bad)?;
                let pos = p.text_document_position.position;
                let r = match with_uri {
                    Some((v, u)) => {
                        features::rename(v.analysis, u, pos, &p.new_name).map_err(refused)?
                    }
                    None => None,
                };
                json(r)
            }
            CodeActionRequest::METHOD => {
                let p: lsp::CodeActionParams = decode(&req.params).map_err(bad)?;
                let r = with_uri.map(|(v, u)| features::code_actions(v.analysis, u, p.range));
                json(r)
            }
            SemanticTokensFullRequest::METHOD => {
                let r = view.map(|v| {
                    lsp::SemanticTokensResult::Tokens(features::semantic_tokens(v.analysis))
                });
                json(r)
            }
            m => Err(Failure::Error(
                ErrorCode::MethodNotFound,
                format!("`{m}` is not supported"),
            )),
        }
    }
}
