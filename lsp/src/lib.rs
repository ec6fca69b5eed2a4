//! The `.mission` language server (`missionc lsp`): LSP over stdio with
//! `lsp-server` (rust-analyzer's synchronous scaffold).
//!
//! Threads: the main loop owns the documents and the latest [`Analysis`] of
//! each, and answers every request; one worker thread analyses. On every
//! change the main loop applies the edit (UTF-16 ranges, incremental sync)
//! and queues the new text; the worker coalesces queued versions of a
//! document to the newest, runs the language stage, sends it back (the main
//! loop publishes its diagnostics and answers the requests that waited for
//! this version), then runs the model stage (transition systems and the
//! feasibility search) unless a newer version is already queued, and sends
//! the complete diagnostics. Requests on a document wait for the language
//! stage of its current version, never for the model stage, so hover and
//! navigation stay exact and quick while a large mission is re-planned.

pub mod analysis;
pub mod features;
pub mod index;

use analysis::Analysis;
use crossbeam_channel::{select, Receiver, Sender};
use lsp_server::{Connection, ErrorCode, Message, Notification, ProtocolError, Request, Response};
use lsp_types as lsp;
use lsp_types::notification::Notification as _;
use missionc_diagnostics::{Diagnostic, LineIndex};
use std::collections::HashMap;
use std::panic::{catch_unwind, AssertUnwindSafe};

/// The notification sent after the complete diagnostics of a version were
/// published: `{"uri": …, "version": …}`.
pub const CHECKED: &str = "$/missionc/checked";

/// Runs the server on stdin/stdout until the client shuts it down.
pub fn run_stdio() -> Result<(), String> {
    let (connection, io) = Connection::stdio();
    let served = serve(&connection);
    drop(connection);
    io.join().map_err(|e| e.to_string())?;
    served
}

/// The capabilities the server announces.
pub fn capabilities() -> lsp::ServerCapabilities {
    lsp::ServerCapabilities {
        position_encoding: Some(lsp::PositionEncodingKind::UTF16),
        text_document_sync: Some(lsp::TextDocumentSyncCapability::Options(
            lsp::TextDocumentSyncOptions {
                open_close: Some(true),
                change: Some(lsp::TextDocumentSyncKind::INCREMENTAL),
                ..Default::default()
            },
        )),
        hover_provider: Some(lsp::HoverProviderCapability::Simple(true)),
        definition_provider: Some(lsp::OneOf::Left(true)),
        references_provider: Some(lsp::OneOf::Left(true)),
        document_symbol_provider: Some(lsp::OneOf::Left(true)),
        completion_provider: Some(lsp::CompletionOptions {
            trigger_characters: Some(vec!["_".into()]),
            ..Default::default()
        }),
        semantic_tokens_provider: Some(
            lsp::SemanticTokensServerCapabilities::SemanticTokensOptions(
                lsp::SemanticTokensOptions {
                    legend: lsp::SemanticTokensLegend {
                        token_types: features::TOKEN_TYPES.to_vec(),
                        token_modifiers: features::token_modifiers(),
                    },
                    full: Some(lsp::SemanticTokensFullOptions::Bool(true)),
                    range: None,
                    ..Default::default()
                },
            ),
        ),
        ..Default::default()
    }
}

/// Serves one client on `connection`: the handshake, then messages until
/// `shutdown` and `exit`. An `exit` without `shutdown` is an error (LSP
/// asks for exit code 1 then).
pub fn serve(connection: &Connection) -> Result<(), String> {
    let init = serde_json::json!({
        "capabilities": capabilities(),
        "serverInfo": {"name": "missionc", "version": env!("CARGO_PKG_VERSION")},
    });
    let (id, _params) = connection.initialize_start().map_err(protocol)?;
    connection.initialize_finish(id, init).map_err(protocol)?;
    let (jobs, job_rx) = crossbeam_channel::unbounded();
    let (done_tx, done) = crossbeam_channel::unbounded();
    std::thread::Builder::new()
        .name("missionc-analysis".into())
        .spawn(move || worker(&job_rx, &done_tx))
        .map_err(|e| format!("cannot start the analysis thread: {e}"))?;
    let mut server = Server {
        out: connection.sender.clone(),
        jobs,
        docs: HashMap::new(),
        analyses: HashMap::new(),
        waiting: Vec::new(),
    };
    loop {
        select! {
            recv(connection.receiver) -> msg => {
                let Ok(msg) = msg else {
                    return Err("the client disconnected without exit".to_string());
                };
                match msg {
                    Message::Request(req) => {
                        if connection.handle_shutdown(&req).map_err(protocol)? {
                            return Ok(());
                        }
                        server.request(req);
                    }
                    Message::Notification(n) if n.method == lsp::notification::Exit::METHOD => {
                        return Err("exit before shutdown".to_string());
                    }
                    Message::Notification(n) => server.notification(n),
                    Message::Response(_) => {}
                }
            }
            recv(done) -> d => {
                if let Ok(d) = d {
                    server.done(d);
                }
            }
        }
    }
}

fn protocol(e: ProtocolError) -> String {
    e.to_string()
}

/// An open document as the client has it.
struct Doc {
    uri: lsp::Uri,
    version: i32,
    text: String,
}

/// A version to analyse.
struct Job {
    uri: String,
    version: i32,
    text: String,
}

/// What the worker sends back.
enum Done {
    /// The language stage of a version.
    Language {
        uri: String,
        analysis: Box<Analysis>,
    },
    /// The complete diagnostics of a version.
    Models {
        uri: String,
        version: i32,
        diagnostics: Vec<Diagnostic>,
    },
}

struct Server {
    out: Sender<Message>,
    jobs: Sender<Job>,
    docs: HashMap<String, Doc>,
    analyses: HashMap<String, Analysis>,
    /// Requests waiting for the language stage of their document's version.
    waiting: Vec<(String, Request)>,
}

fn worker(jobs: &Receiver<Job>, done: &Sender<Done>) {
    let mut queue: Vec<Job> = Vec::new();
    let take = |queue: &mut Vec<Job>, job: Job| {
        queue.retain(|q| q.uri != job.uri);
        queue.push(job);
    };
    loop {
        if queue.is_empty() {
            match jobs.recv() {
                Ok(j) => queue.push(j),
                Err(_) => return,
            }
        }
        while let Ok(j) = jobs.try_recv() {
            take(&mut queue, j);
        }
        let job = queue.remove(0);
        let stage = catch_unwind(AssertUnwindSafe(|| {
            analysis::language(&job.text, job.version)
        }));
        let (analysis, mission) = match stage {
            Ok(s) => s,
            Err(_) => (empty(&job), None),
        };
        let first = analysis.diagnostics.clone();
        if done
            .send(Done::Language {
                uri: job.uri.clone(),
                analysis: Box::new(analysis),
            })
            .is_err()
        {
            return;
        }
        let Some(mission) = mission else { continue };
        while let Ok(j) = jobs.try_recv() {
            take(&mut queue, j);
        }
        if queue.iter().any(|q| q.uri == job.uri) {
            continue; // superseded: its model stage would be thrown away
        }
        let diagnostics = catch_unwind(AssertUnwindSafe(|| {
            analysis::models(&job.text, &mission, first.clone())
        }))
        .unwrap_or(first);
        let sent = done.send(Done::Models {
            uri: job.uri,
            version: job.version,
            diagnostics,
        });
        if sent.is_err() {
            return;
        }
    }
}

/// The analysis of a version whose analysis failed: no symbols, no
/// diagnostics (the failure is a bug, reported on stderr by the panic hook).
fn empty(job: &Job) -> Analysis {
    Analysis {
        version: job.version,
        lines: LineIndex::new(&job.text),
        ast: None,
        index: index::Index::default(),
        diagnostics: Vec::new(),
        complete: true,
    }
}

fn params<P: serde::de::DeserializeOwned>(v: &serde_json::Value) -> Option<P> {
    serde_json::from_value(v.clone()).ok()
}

/// The document a request is about.
fn request_uri(req: &Request) -> Option<String> {
    req.params
        .get("textDocument")
        .and_then(|t| t.get("uri"))
        .and_then(|u| u.as_str())
        .map(str::to_string)
}

impl Server {
    fn send(&self, m: impl Into<Message>) {
        // A closed channel means the client is gone; the main loop sees it.
        let _ = self.out.send(m.into());
    }

    fn notification(&mut self, n: Notification) {
        use lsp::notification::{DidChangeTextDocument, DidCloseTextDocument, DidOpenTextDocument};
        match n.method.as_str() {
            DidOpenTextDocument::METHOD => {
                let Some(p) = params::<lsp::DidOpenTextDocumentParams>(&n.params) else {
                    return;
                };
                let doc = Doc {
                    uri: p.text_document.uri.clone(),
                    version: p.text_document.version,
                    text: p.text_document.text,
                };
                let key = p.text_document.uri.as_str().to_string();
                self.docs.insert(key.clone(), doc);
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
                for change in p.content_changes {
                    apply(&mut doc.text, change);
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
                self.analyses.remove(&key);
                self.publish_raw(p.text_document.uri, Vec::new(), None);
                let (now, later): (Vec<_>, Vec<_>) = std::mem::take(&mut self.waiting)
                    .into_iter()
                    .partition(|(u, _)| *u == key);
                self.waiting = later;
                for (_, req) in now {
                    self.send(Response::new_ok(req.id, serde_json::Value::Null));
                }
            }
            _ => {}
        }
    }

    fn analyse(&self, key: &str) {
        if let Some(doc) = self.docs.get(key) {
            let _ = self.jobs.send(Job {
                uri: key.to_string(),
                version: doc.version,
                text: doc.text.clone(),
            });
        }
    }

    fn done(&mut self, d: Done) {
        match d {
            Done::Language { uri, analysis } => {
                let Some(doc) = self.docs.get(&uri) else {
                    return;
                };
                if doc.version != analysis.version {
                    return; // a newer version is queued
                }
                self.publish(&uri, &analysis);
                if analysis.complete {
                    self.checked(&uri, analysis.version);
                }
                self.analyses.insert(uri.clone(), *analysis);
                let (now, later): (Vec<_>, Vec<_>) = std::mem::take(&mut self.waiting)
                    .into_iter()
                    .partition(|(u, _)| *u == uri);
                self.waiting = later;
                for (_, req) in now {
                    self.answer(req);
                }
            }
            Done::Models {
                uri,
                version,
                diagnostics,
            } => {
                let Some(a) = self.analyses.get_mut(&uri) else {
                    return;
                };
                if a.version != version {
                    return;
                }
                a.diagnostics = diagnostics;
                a.complete = true;
                if let Some(a) = self.analyses.get(&uri) {
                    self.publish(&uri, a);
                }
                self.checked(&uri, version);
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

    fn request(&mut self, req: Request) {
        let Some(uri) = request_uri(&req) else {
            self.answer(req);
            return;
        };
        let current = match (self.docs.get(&uri), self.analyses.get(&uri)) {
            (Some(doc), Some(a)) => doc.version == a.version,
            (Some(_), None) => false,
            (None, _) => true, // not open: answered (with nothing) at once
        };
        if current {
            self.answer(req);
        } else {
            self.waiting.push((uri, req));
        }
    }

    fn answer(&self, req: Request) {
        // A bug in one feature answers that request with an error; the
        // server goes on.
        let result = catch_unwind(AssertUnwindSafe(|| self.result(&req))).unwrap_or_else(|_| {
            Err((
                ErrorCode::InternalError,
                format!("internal error answering `{}`", req.method),
            ))
        });
        let response = match result {
            Ok(v) => Response::new_ok(req.id, v),
            Err((code, message)) => Response::new_err(req.id, code as i32, message),
        };
        self.send(response);
    }

    fn result(&self, req: &Request) -> Result<serde_json::Value, (ErrorCode, String)> {
        use lsp::request::*;
        let bad = |e: serde_json::Error| (ErrorCode::InvalidParams, e.to_string());
        let value = |v: serde_json::Result<serde_json::Value>| {
            v.map_err(|e| (ErrorCode::InternalError, e.to_string()))
        };
        let analysis = || request_uri(req).and_then(|u| self.analyses.get(&u));
        let doc_uri = || {
            request_uri(req)
                .and_then(|u| self.docs.get(&u))
                .map(|d| &d.uri)
        };
        match req.method.as_str() {
            HoverRequest::METHOD => {
                let p: lsp::HoverParams =
                    serde_json::from_value(req.params.clone()).map_err(bad)?;
                let pos = p.text_document_position_params.position;
                value(serde_json::to_value(
                    analysis().and_then(|a| features::hover(a, pos)),
                ))
            }
            GotoDefinition::METHOD => {
                let p: lsp::GotoDefinitionParams =
                    serde_json::from_value(req.params.clone()).map_err(bad)?;
                let pos = p.text_document_position_params.position;
                let r = analysis()
                    .zip(doc_uri())
                    .and_then(|(a, u)| features::definition(a, u, pos))
                    .map(lsp::GotoDefinitionResponse::Array);
                value(serde_json::to_value(r))
            }
            References::METHOD => {
                let p: lsp::ReferenceParams =
                    serde_json::from_value(req.params.clone()).map_err(bad)?;
                let pos = p.text_document_position.position;
                let decl = p.context.include_declaration;
                let r = analysis()
                    .zip(doc_uri())
                    .and_then(|(a, u)| features::references(a, u, pos, decl));
                value(serde_json::to_value(r))
            }
            DocumentSymbolRequest::METHOD => {
                let r = analysis()
                    .map(|a| lsp::DocumentSymbolResponse::Nested(features::document_symbols(a)));
                value(serde_json::to_value(r))
            }
            Completion::METHOD => {
                let p: lsp::CompletionParams =
                    serde_json::from_value(req.params.clone()).map_err(bad)?;
                let pos = p.text_document_position.position;
                let r =
                    analysis().map(|a| lsp::CompletionResponse::List(features::completion(a, pos)));
                value(serde_json::to_value(r))
            }
            SemanticTokensFullRequest::METHOD => {
                let r = analysis()
                    .map(|a| lsp::SemanticTokensResult::Tokens(features::semantic_tokens(a)));
                value(serde_json::to_value(r))
            }
            m => Err((ErrorCode::MethodNotFound, format!("`{m}` is not supported"))),
        }
    }
}

/// Applies one change event (a range in UTF-16 positions, or the whole text).
fn apply(text: &mut String, change: lsp::TextDocumentContentChangeEvent) {
    let Some(r) = change.range else {
        *text = change.text;
        return;
    };
    let lines = LineIndex::new(text);
    let start = features::offset(&lines, r.start);
    let end = features::offset(&lines, r.end).max(start);
    text.replace_range(start..end, &change.text);
}
