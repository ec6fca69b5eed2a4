//! The `.mission` language server (`missionc lsp`), on `lsp-server`
//! (rust-analyzer's synchronous scaffold). [`serve`] speaks to a
//! `Connection`, a pair of message channels; this crate does no IO (the
//! binary connects it to stdin/stdout, tests to memory channels).
//!
//! Threads: the main loop ([`server`]) owns the documents and the latest
//! [`Analysis`] of each, and answers every request; one worker thread
//! ([`worker`]) analyses. On every change the main loop applies the edit
//! (UTF-16 ranges, incremental sync), records it, and queues the new text;
//! the worker coalesces queued versions of a document to the newest, runs
//! the language stage and sends it back (the main loop answers the requests
//! that waited for it, and publishes its diagnostics at once if they have
//! errors, else after [`EARLY_DIAGNOSTICS`] if the model stage is not done
//! by then), then runs the model stage (transition systems and the
//! feasibility search) unless a newer version is already queued, and sends
//! the complete diagnostics, which are published.
//!
//! Requests never wait for the model stage. Hover, definition, references
//! and completion on a document whose current version is not analysed yet
//! are answered from the last analysis through the recorded edits when that
//! is exact ([`view`]), and otherwise wait for the current language stage;
//! the outline and semantic tokens wait for it.

pub mod analysis;
pub mod features;
mod files;
#[doc(hidden)]
pub mod fuzzing;
pub mod index;
pub mod outline;
pub mod reparse;
mod server;
pub mod transport;
pub mod view;
mod worker;

pub use analysis::Analysis;
use crossbeam_channel::select;
use lsp_server::{Connection, ErrorCode, Message, ProtocolError, Response};
use lsp_types as lsp;
use lsp_types::notification::Notification as _;
use lsp_types::request::Request as _;
use server::Server;

/// The notification sent after the complete diagnostics of a version were
/// published: `{"uri": …, "version": …}`.
pub const CHECKED: &str = "$/missionc/checked";

/// How long the model stage of a version may take before the language
/// stage's diagnostics are published on their own (they are published at
/// once when they have errors, since no model stage follows). Within it a
/// version gets one, complete, publication. The client may set it with
/// `initializationOptions.earlyDiagnosticsMs`.
pub const EARLY_DIAGNOSTICS: std::time::Duration = std::time::Duration::from_millis(50);

/// Stack of the analysis thread, as the CLI's pipeline thread (trees are
/// depth-limited, so this is a margin, not a requirement).
const ANALYSIS_STACK_BYTES: usize = 64 * 1024 * 1024;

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
        rename_provider: Some(lsp::OneOf::Right(lsp::RenameOptions {
            prepare_provider: Some(true),
            work_done_progress_options: Default::default(),
        })),
        code_action_provider: Some(lsp::CodeActionProviderCapability::Options(
            lsp::CodeActionOptions {
                code_action_kinds: Some(vec![lsp::CodeActionKind::QUICKFIX]),
                ..Default::default()
            },
        )),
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

/// How long `shutdown` waits for the analyses that requests before it
/// wait on; past it they are answered with an error.
pub const SHUTDOWN_GRACE: std::time::Duration = std::time::Duration::from_secs(5);

/// Serves one client on `connection`: the handshake, then messages until
/// `shutdown` and `exit`. An `exit` without `shutdown` is an error (LSP
/// asks for exit code 1 then).
pub fn serve(connection: &Connection) -> Result<(), String> {
    let init = serde_json::json!({
        "capabilities": capabilities(),
        "serverInfo": {"name": "missionc", "version": env!("CARGO_PKG_VERSION")},
    });
    let (id, params) = connection.initialize_start().map_err(protocol)?;
    let grace = params
        .get("initializationOptions")
        .and_then(|o| o.get("earlyDiagnosticsMs"))
        .and_then(serde_json::Value::as_u64)
        .map_or(EARLY_DIAGNOSTICS, std::time::Duration::from_millis);
    let roots = files::workspace_roots(&params);
    connection.initialize_finish(id, init).map_err(protocol)?;
    let (jobs, job_rx) = crossbeam_channel::unbounded();
    let (done_tx, done) = crossbeam_channel::unbounded();
    let running = worker::Running::default();
    std::thread::Builder::new()
        .name("missionc-analysis".into())
        .stack_size(ANALYSIS_STACK_BYTES)
        .spawn({
            let running = running.clone();
            move || worker::worker(&job_rx, &done_tx, &running, &roots)
        })
        .map_err(|e| format!("cannot start the analysis thread: {e}"))?;
    let mut server = Server::new(connection.sender.clone(), jobs, running, grace);
    // After `shutdown`, only `exit` (or the end of the input) is expected;
    // other requests get InvalidRequest, as LSP asks.
    let mut shut_down = false;
    loop {
        let timer = match server.next_deadline() {
            Some(at) => crossbeam_channel::at(at),
            None => crossbeam_channel::never(),
        };
        select! {
            recv(connection.receiver) -> msg => {
                let Ok(msg) = msg else {
                    return if shut_down {
                        Ok(())
                    } else {
                        Err("the client disconnected without shutdown".to_string())
                    };
                };
                match msg {
                    Message::Request(req) if req.method == lsp::request::Shutdown::METHOD => {
                        // Every request before it is answered first: from
                        // the analyses under way, for at most
                        // SHUTDOWN_GRACE, and then with an error.
                        shut_down = true;
                        let until = std::time::Instant::now() + SHUTDOWN_GRACE;
                        while server.has_waiting() {
                            match done.recv_deadline(until) {
                                Ok(d) => server.done(d),
                                Err(_) => break,
                            }
                        }
                        server.refuse_waiting("the server is shutting down");
                        let _ = connection.sender.send(Response::new_ok(req.id, ()).into());
                    }
                    Message::Request(req) if shut_down => {
                        let refused = Response::new_err(
                            req.id,
                            ErrorCode::InvalidRequest as i32,
                            "the server is shutting down".to_string(),
                        );
                        let _ = connection.sender.send(refused.into());
                    }
                    Message::Request(req) => server.request(req),
                    Message::Notification(n) if n.method == lsp::notification::Exit::METHOD => {
                        return if shut_down {
                            Ok(())
                        } else {
                            Err("exit before shutdown".to_string())
                        };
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
            recv(timer) -> _ => server.expire(),
        }
    }
}

fn protocol(e: ProtocolError) -> String {
    e.to_string()
}
