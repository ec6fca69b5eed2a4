//! The language server's stdio transport: LSP's `Content-Length` framing,
//! with the message size checked against [`MAX_LSP_MESSAGE_BYTES`] before
//! anything is allocated for it. A frame whose body is not a JSON-RPC
//! message is skipped (the connection stays up); a broken header or an
//! oversized message cannot be resynchronised, so the reader stops with an
//! error and the server shuts down cleanly.

use crossbeam_channel::{bounded, Receiver, Sender};
use lsp_server::{Connection, Message};
use std::io::{self, BufRead, Read, Write};
use std::thread::JoinHandle;

use missionc_diagnostics::limits::MAX_HEADER_BYTES;
pub use missionc_diagnostics::limits::MAX_LSP_MESSAGE_BYTES;

fn invalid(why: impl Into<String>) -> io::Error {
    io::Error::new(io::ErrorKind::InvalidData, why.into())
}

/// What one frame held.
#[derive(Debug)]
pub enum Frame {
    /// A JSON-RPC message.
    Message(Message),
    /// A well-framed body that is not one, and why.
    Garbage(String),
}

/// Reads one frame; `None` at the end of the input.
pub fn read_frame(inp: &mut impl BufRead, max: usize) -> io::Result<Option<Frame>> {
    let mut size: Option<usize> = None;
    let mut any = false;
    loop {
        let mut line = Vec::new();
        let n = inp
            .by_ref()
            .take(MAX_HEADER_BYTES)
            .read_until(b'\n', &mut line)?;
        if n == 0 {
            return if any {
                Err(invalid("the input ended inside a header"))
            } else {
                Ok(None)
            };
        }
        any = true;
        let Some(line) = line.strip_suffix(b"\r\n") else {
            return Err(invalid(format!(
                "a header line is not ended by CRLF within {MAX_HEADER_BYTES} bytes"
            )));
        };
        if line.is_empty() {
            break;
        }
        let text = std::str::from_utf8(line).map_err(|_| invalid("a header is not UTF-8"))?;
        let (name, value) = text
            .split_once(':')
            .ok_or_else(|| invalid(format!("malformed header `{}`", clip(text))))?;
        if name.trim().eq_ignore_ascii_case("Content-Length") {
            let v: u64 = value
                .trim()
                .parse()
                .map_err(|_| invalid(format!("bad Content-Length `{}`", clip(value))))?;
            if v > max as u64 {
                return Err(invalid(format!(
                    "a message of {v} bytes is over the limit of {max} (MAX_LSP_MESSAGE_BYTES)"
                )));
            }
            size = Some(v as usize);
        }
    }
    let size = size.ok_or_else(|| invalid("a message without Content-Length"))?;
    let mut body = vec![0u8; size];
    inp.read_exact(&mut body)?;
    Ok(Some(match serde_json::from_slice::<Message>(&body) {
        Ok(m) => Frame::Message(m),
        Err(e) => Frame::Garbage(format!("not a JSON-RPC message: {e}")),
    }))
}

fn clip(s: &str) -> String {
    s.chars().take(40).collect()
}

/// The reader and writer threads of [`stdio`].
pub struct Transport {
    reader: JoinHandle<io::Result<()>>,
    writer: JoinHandle<io::Result<()>>,
}

impl Transport {
    /// Waits for both threads; the reader's error, if any, first.
    pub fn join(self) -> io::Result<()> {
        let r = self
            .reader
            .join()
            .unwrap_or_else(|_| Err(io::Error::other("the reader thread panicked")));
        let w = self
            .writer
            .join()
            .unwrap_or_else(|_| Err(io::Error::other("the writer thread panicked")));
        r.and(w)
    }
}

/// A connection over stdin/stdout with capped frames.
pub fn stdio() -> (Connection, Transport) {
    let (to_client, outgoing): (Sender<Message>, Receiver<Message>) = bounded(0);
    let (incoming, from_client) = bounded::<Message>(0);
    let writer = std::thread::spawn(move || {
        let mut out = io::stdout().lock();
        for m in outgoing {
            m.write(&mut out)?;
            out.flush()?;
        }
        Ok(())
    });
    let reader = std::thread::spawn(move || {
        let mut inp = io::stdin().lock();
        while let Some(frame) = read_frame(&mut inp, MAX_LSP_MESSAGE_BYTES)? {
            match frame {
                Frame::Message(m) => {
                    let exit = matches!(&m, Message::Notification(n) if n.method == "exit");
                    if incoming.send(m).is_err() || exit {
                        break;
                    }
                }
                Frame::Garbage(why) => eprintln!("missionc lsp: skipped a frame: {why}"),
            }
        }
        Ok(())
    });
    (
        Connection {
            sender: to_client,
            receiver: from_client,
        },
        Transport { reader, writer },
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    fn frames(bytes: &[u8]) -> Vec<Result<String, String>> {
        let mut inp = io::BufReader::new(bytes);
        let mut out = Vec::new();
        loop {
            match read_frame(&mut inp, 1024) {
                Ok(None) => break,
                Ok(Some(Frame::Message(m))) => out.push(Ok(format!("{m:?}"))),
                Ok(Some(Frame::Garbage(why))) => out.push(Ok(format!("garbage: {why}"))),
                Err(e) => {
                    out.push(Err(e.to_string()));
                    break;
                }
            }
        }
        out
    }

    #[test]
    fn frames_are_read_and_garbage_is_skipped() {
        let ok = r#"{"jsonrpc":"2.0","method":"exit"}"#;
        let text = format!(
            "Content-Length: {}\r\n\r\n{ok}Content-Length: 5\r\n\r\n[1,2]content-length: {}\r\n\r\n{ok}",
            ok.len(),
            ok.len()
        );
        let got = frames(text.as_bytes());
        assert_eq!(got.len(), 3, "{got:?}");
        assert!(got[0].as_ref().unwrap().contains("exit"));
        assert!(got[1].as_ref().unwrap().starts_with("garbage"));
        assert!(got[2].as_ref().unwrap().contains("exit"));
    }

    #[test]
    fn a_huge_or_broken_header_is_an_error_before_any_allocation() {
        for header in [
            "Content-Length: 18446744073709551615\r\n\r\n",
            "Content-Length: 99999999999999999999999\r\n\r\n",
            "Content-Length: 1025\r\n\r\n",
            "Content-Length: -1\r\n\r\n",
            "Content-Length: 3\n\n",
            "\r\n",
            "X: 1\r\nContent-Length",
        ] {
            let got = frames(header.as_bytes());
            assert!(matches!(got.last(), Some(Err(_))), "{header:?}: {got:?}");
        }
        // A header line with no end within the cap.
        let long = format!("Content-Length: {}", "1".repeat(100_000));
        assert!(matches!(frames(long.as_bytes()).last(), Some(Err(_))));
        // A body shorter than announced.
        assert!(matches!(
            frames(b"Content-Length: 10\r\n\r\n{}").last(),
            Some(Err(_))
        ));
    }
}
