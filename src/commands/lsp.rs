//! `missionc lsp`: the language server on stdin/stdout.

use crate::ctx::{Ctx, Exit, Stop};
use crate::{EXIT_INPUT, EXIT_OK};

/// The flags of `missionc lsp` (its `--help`; the subcommand's own line
/// is the doc comment of `Command::Lsp`).
#[derive(clap::Args, Debug)]
pub struct LspArgs {
    /// Accepted for editor clients that pass it; stdio is the only
    /// transport.
    #[arg(long)]
    pub stdio: bool,
}

/// Runs the subcommand.
pub(crate) fn command(cx: &Ctx, _: LspArgs) -> Exit {
    lsp(cx)
}

/// `missionc lsp`: serves on stdin/stdout until the client shuts the server
/// down (exit 0), or exits 1 when the client leaves without `shutdown` (as
/// LSP asks).
pub(crate) fn lsp(cx: &Ctx) -> Exit {
    // Our transport caps each message before allocating for it
    // (`missionc_lsp::transport::MAX_LSP_MESSAGE_BYTES`).
    let (connection, io) = missionc_lsp::transport::stdio();
    let served = missionc_lsp::serve(&connection);
    drop(connection);
    let joined = io.join().map_err(|e| e.to_string());
    // The transport's error (an oversized or broken frame) says more than
    // the disconnection the server saw because of it.
    match joined.and(served) {
        Ok(()) => Ok(EXIT_OK),
        Err(e) => {
            cx.err(&format!("missionc lsp: {e}\n"));
            Err(Stop(EXIT_INPUT))
        }
    }
}
