//! The entry point of the language server's fuzz target (`fuzz/`), also
//! replayed on stable by `tests/fuzz_regressions.rs`.

use crate::transport::{read_frame, Frame, MAX_LSP_MESSAGE_BYTES};
use lsp_server::{Connection, Message, Notification, Request, RequestId};

/// A whole session on arbitrary framed input: the handshake, every frame of
/// `data` the transport reads (garbage frames skipped, as the server does;
/// reading stops at the first broken header, as the server's does), then
/// `shutdown` and `exit`. Returns when the server has stopped; a panic of
/// the server is the finding. Returns how many messages the server sent.
pub fn session(data: &[u8]) -> usize {
    let (server, client) = Connection::memory();
    let handle = std::thread::spawn(move || crate::serve(&server));
    let responses = client.receiver.clone();
    let drain = std::thread::spawn(move || responses.iter().count());
    let send = |m: Message| {
        let _ = client.sender.send(m);
    };
    send(Message::Request(Request::new(
        RequestId::from("fuzz-initialize".to_string()),
        "initialize".into(),
        serde_json::json!({"capabilities": {}, "initializationOptions": {"earlyDiagnosticsMs": 0}}),
    )));
    send(Message::Notification(Notification::new(
        "initialized".into(),
        serde_json::json!({}),
    )));
    let mut input = std::io::BufReader::new(data);
    while let Ok(Some(frame)) = read_frame(&mut input, MAX_LSP_MESSAGE_BYTES) {
        if let Frame::Message(m) = frame {
            send(m);
        }
    }
    send(Message::Request(Request::new(
        RequestId::from("fuzz-shutdown".to_string()),
        "shutdown".into(),
        serde_json::Value::Null,
    )));
    send(Message::Notification(Notification::new(
        "exit".into(),
        serde_json::Value::Null,
    )));
    drop(client);
    let result = handle.join();
    assert!(result.is_ok(), "the language server panicked");
    drain.join().unwrap_or(0)
}
