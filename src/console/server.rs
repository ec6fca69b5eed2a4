//! The console's HTTP and websocket server (axum on tokio, in its own
//! thread): `GET /?token=…` is the page, `GET /ws?token=…` its websocket.
//! Every request without the token, or with another, is refused (403).

use super::protocol::{self, Request};
use super::{Shared, MAX_MESSAGE_BYTES};
use axum::extract::ws::{Message, WebSocket, WebSocketUpgrade};
use axum::extract::{Query, State};
use axum::http::{header, StatusCode};
use axum::response::{IntoResponse, Response};
use axum::routing::get;
use axum::Router;
use missionc_compiler::CheckedMission;
use std::collections::HashMap;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Arc;

/// What every request handler sees.
#[derive(Clone)]
pub(crate) struct App {
    pub(crate) m: Arc<CheckedMission>,
    pub(crate) shared: Arc<Shared>,
    pub(crate) token: Arc<String>,
    pub(crate) steerable: Arc<Vec<bool>>,
    pub(crate) hello: Arc<String>,
    pub(crate) page: Arc<String>,
    pub(crate) next_conn: Arc<AtomicU64>,
}

fn authorised(app: &App, q: &HashMap<String, String>) -> bool {
    // Compared in full whatever the first difference: no timing hint.
    let given = q.get("token").map_or(&[][..], |s| s.as_bytes());
    let want = app.token.as_bytes();
    given.len() == want.len()
        && given
            .iter()
            .zip(want)
            .fold(0u8, |acc, (a, b)| acc | (a ^ b))
            == 0
}

fn forbidden() -> Response {
    (
        StatusCode::FORBIDDEN,
        "missionc console: this page needs the access token printed when the console started (`?token=…`)\n",
    )
        .into_response()
}

async fn page(State(app): State<App>, Query(q): Query<HashMap<String, String>>) -> Response {
    if !authorised(&app, &q) {
        return forbidden();
    }
    (
        [
            (header::CONTENT_TYPE, "text/html; charset=utf-8"),
            (header::CACHE_CONTROL, "no-store"),
        ],
        app.page.as_str().to_owned(),
    )
        .into_response()
}

async fn ws(
    State(app): State<App>,
    Query(q): Query<HashMap<String, String>>,
    upgrade: Result<WebSocketUpgrade, axum::extract::ws::rejection::WebSocketUpgradeRejection>,
) -> Response {
    if !authorised(&app, &q) {
        return forbidden();
    }
    let upgrade = match upgrade {
        Ok(u) => u,
        Err(e) => return e.into_response(),
    };
    // The transport takes up to 16 times a message's limit, so that a
    // message too long is answered with its reason; past that the
    // connection is closed (the run goes on).
    upgrade
        .max_message_size(16 * MAX_MESSAGE_BYTES)
        .max_frame_size(16 * MAX_MESSAGE_BYTES)
        .on_upgrade(move |socket| session(app, socket))
}

/// One page's connection: `hello`, then snapshots as they come; its
/// requests answered one by one. A refused request is answered with its
/// reason and changes nothing.
async fn session(app: App, mut socket: WebSocket) {
    let conn = app.next_conn.fetch_add(1, Ordering::Relaxed);
    if socket
        .send(Message::Text(app.hello.as_str().into()))
        .await
        .is_err()
    {
        return;
    }
    // With no agent to steer there is nothing to wait for: the run starts
    // with the first page; otherwise with the first `take`.
    if !app.steerable.iter().any(|&s| s) {
        app.shared.started.send_replace(true);
    }
    let mut frames = app.shared.frames.subscribe();
    loop {
        tokio::select! {
            changed = frames.changed() => {
                if changed.is_err() {
                    break;
                }
                let frame = frames.borrow_and_update().clone();
                if !frame.is_empty() && socket.send(Message::Text(frame.as_str().into())).await.is_err() {
                    break;
                }
            }
            msg = socket.recv() => {
                let text = match msg {
                    Some(Ok(Message::Text(t))) => t.to_string(),
                    Some(Ok(Message::Binary(_))) => {
                        let _ = socket.send(Message::Text(protocol::refused("binary messages are not read: send JSON text").into())).await;
                        continue;
                    }
                    Some(Ok(Message::Ping(_) | Message::Pong(_))) => continue,
                    // Closed, or a frame past the size limit.
                    Some(Ok(Message::Close(_))) | Some(Err(_)) | None => break,
                };
                let reply = answer(&app, conn, &text);
                if socket.send(Message::Text(reply.into())).await.is_err() {
                    break;
                }
            }
        }
    }
    app.shared.release(None, conn);
}

/// The reply to one request.
fn answer(app: &App, conn: u64, text: &str) -> String {
    match protocol::request(&app.m, &app.steerable, text) {
        Err(why) => protocol::refused(&why),
        Ok(Request::Take(j)) => match app.shared.take(j, conn) {
            Ok(()) => {
                app.shared.started.send_replace(true);
                protocol::grant(&app.m, "granted", j)
            }
            Err(_) => protocol::refused(&format!(
                "agent `{}` already has an operator (another page); one agent, one operator",
                app.m.agents[j].name
            )),
        },
        Ok(Request::Release(j)) => {
            app.shared.release(Some(j), conn);
            protocol::grant(&app.m, "released", j)
        }
        Ok(Request::Input(j, u)) => {
            if !app.shared.holds(j, conn) {
                return protocol::refused(&format!(
                    "take the controls of `{}` first (`take`)",
                    app.m.agents[j].name
                ));
            }
            app.shared.input(j, u);
            serde_json::json!({"type": "accepted", "agent": app.m.agents[j].name, "t": app.shared.now()})
                .to_string()
        }
    }
}

/// The routes.
pub(crate) fn router(app: App) -> Router {
    Router::new()
        .route("/", get(page))
        .route("/ws", get(ws))
        .with_state(app)
}
