//! The Foxglove bridge's start: loopback unless allowed, and a client's handshake gets
//! the server info (client publish, json) and the advertised channels. The driving is
//! checked end to end against the real binary in `web/tests/foxglove.test.js`.

use futures_util::StreamExt;
use odocab_model::Vehicle;
use odocab_runtime::link::link;
use odocab_runtime::{telemetry, Catalogue, RuntimeSettings};
use odocab_server::{FoxgloveSettings, Limits, Server, ServerError, ServerSettings, VehicleLink};
use serde_json::Value;
use std::time::Duration;
use tokio_tungstenite::tungstenite::client::IntoClientRequest;
use tokio_tungstenite::tungstenite::http::HeaderValue;
use tokio_tungstenite::tungstenite::Message;

async fn server() -> Server {
    let (station, _onboard) = link();
    let (_writer, reader) = telemetry();
    let link = VehicleLink {
        station,
        telemetry: reader,
        catalogue: Catalogue::shipped().expect("catalogue"),
        limits: Limits::of(&Vehicle::cycab()),
        command_timeout: RuntimeSettings::default().command_timeout,
    };
    let settings = ServerSettings {
        bind: "127.0.0.1:0".parse().expect("address"),
        ..ServerSettings::with_token("token")
    };
    Server::bind(settings, link).await.expect("bound")
}

#[tokio::test]
async fn a_non_loopback_foxglove_address_needs_allow_remote() {
    let s = server().await;
    let remote = FoxgloveSettings {
        bind: "0.0.0.0:0".parse().expect("address"),
        allow_remote: false,
    };
    let refused = s.start_foxglove(remote, &Vehicle::cycab()).await;
    assert!(matches!(refused, Err(ServerError::RemoteFoxglove { .. })));
    let e = refused.err().map(|e| e.to_string()).unwrap_or_default();
    assert!(e.contains("--allow-remote"), "{e}");
}

#[tokio::test]
async fn a_client_gets_the_server_info_and_the_channels() {
    let s = server().await;
    let settings = FoxgloveSettings {
        bind: "127.0.0.1:0".parse().expect("address"),
        allow_remote: false,
    };
    let addr = s
        .start_foxglove(settings, &Vehicle::cycab())
        .await
        .expect("started");
    assert_ne!(addr.port(), 0);
    let mut request = format!("ws://{addr}")
        .into_client_request()
        .expect("request");
    request.headers_mut().insert(
        "sec-websocket-protocol",
        HeaderValue::from_static("foxglove.sdk.v1"),
    );
    let (mut ws, _) = tokio_tungstenite::connect_async(request)
        .await
        .expect("handshake");
    let mut info = None;
    let mut topics = Vec::new();
    let deadline = tokio::time::Instant::now() + Duration::from_secs(5);
    while info.is_none() || !topics.iter().any(|t| t == "/odocab/dashboard") {
        let m = tokio::time::timeout_at(deadline, ws.next())
            .await
            .expect("messages within 5 s")
            .expect("open")
            .expect("a message");
        let Message::Text(text) = m else { continue };
        let v: Value = serde_json::from_str(text.as_str()).expect("JSON");
        match v["op"].as_str() {
            Some("serverInfo") => info = Some(v),
            Some("advertise") => topics.extend(
                v["channels"]
                    .as_array()
                    .into_iter()
                    .flatten()
                    .filter_map(|c| c["topic"].as_str().map(String::from)),
            ),
            _ => {}
        }
    }
    let info = info.unwrap_or_default();
    assert!(info["capabilities"]
        .as_array()
        .is_some_and(|c| c.iter().any(|c| c == "clientPublish")));
    assert_eq!(info["supportedEncodings"], serde_json::json!(["json"]));
    for t in ["/tf", "/odocab/vehicle", "/odocab/log"] {
        assert!(topics.iter().any(|x| x == t), "{t} in {topics:?}");
    }
}
