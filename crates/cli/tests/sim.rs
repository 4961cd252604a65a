//! `odocab sim --headless` and `odocab procedure` end to end: the JSON contract, the
//! checker's exit status, bad input in one line with exit status 2.

mod common;

use common::{fails_with_one_line, json, odocab};
use std::process::Command;

#[test]
fn a_headless_scenario_in_lockstep_reports_the_runtime_and_the_estimators() {
    let doc = json(&[
        "sim",
        "--headless",
        "--lockstep",
        "--procedure",
        "umbmark-ccw",
        "--calibration",
        "nominal",
        "--json",
    ]);
    assert_eq!(doc["outcome"], "done");
    assert!(doc["cycles"].as_u64().expect("cycles") > 10_000);
    assert_eq!(doc["deadline_misses"], 0);
    for k in ["p50", "p99", "max"] {
        assert!(doc["jitter_us"][k].is_number(), "{k}");
    }
    assert_eq!(doc["exceptions"]["type3"], 0);
    let ekf = &doc["estimators"]["ekf"];
    assert!(ekf["end_error"]["x_m"].is_number() && ekf["ate_m"]["median"].is_number());
    assert!(doc["estimators"]["odometry"]["nees"].is_null());
}

#[test]
fn an_injected_fatal_fault_ends_the_run_failed() {
    let doc = json(&[
        "sim",
        "--headless",
        "--lockstep",
        "--procedure",
        "straight50",
        "--calibration",
        "nominal",
        "--fault",
        "encoder_dropout:rr@5",
        "--json",
    ]);
    assert_eq!(doc["outcome"], "failed");
    assert!(doc["exceptions"]["by_event"]["sensor_fault"].as_u64() > Some(0));
}

#[test]
fn procedure_check_passes_the_shipped_and_fails_an_unsafe_file() {
    let out = odocab(&["procedure", "check"]);
    assert!(out.status.success());
    let text = String::from_utf8_lossy(&out.stdout);
    assert_eq!(text.matches("holds").count(), 4 * 9, "{text}");
    let dir = std::env::temp_dir().join(format!("odocab-proc-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("dir");
    let file = dir.join("unsafe.toml");
    std::fs::write(
        &file,
        "name = \"unsafe\"\n[[step]]\nlabel = \"wait\"\nawait = \"driver_live\"\n[[step]]\ntasks = [\"drive\"]\n[[rule]]\non = \"driver_lost\"\ndo = \"report\"\n",
    )
    .expect("write");
    let path = file.to_str().expect("path");
    let out = odocab(&["procedure", "check", path]);
    assert_eq!(out.status.code(), Some(1));
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(text.contains("live_source   FAILS"), "{text}");
    // And the runtime refuses to run it.
    let out = odocab(&["sim", "--headless", "--lockstep", "--procedure", path]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("live_source"));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn bad_input_is_one_line_and_status_2() {
    for (args, needle) in [
        (
            &["sim", "--headless", "--procedure", "nowhere"][..],
            "no procedure",
        ),
        (&["sim", "--headless", "--fault", "melt@3"][..], "melt"),
        (&["sim", "--headless", "--duration", "0"][..], "--duration"),
        (
            &["sim", "--headless", "--faults", "/no/such.toml"][..],
            "/no/such.toml",
        ),
        (&["procedure", "show", "nowhere"][..], "no procedure"),
    ] {
        fails_with_one_line(args, needle);
    }
}

/// `GET path` on `addr`: the status line and the body.
fn http_get(addr: &str, path: &str) -> (String, String) {
    use std::io::{Read, Write};
    let mut s = std::net::TcpStream::connect(addr).expect("connect");
    s.set_read_timeout(Some(std::time::Duration::from_secs(10)))
        .expect("timeout");
    write!(
        s,
        "GET {path} HTTP/1.1\r\nHost: {addr}\r\nConnection: close\r\n\r\n"
    )
    .expect("request");
    let mut raw = String::new();
    s.read_to_string(&mut raw).expect("response");
    let (head, body) = raw.split_once("\r\n\r\n").expect("head and body");
    (
        head.lines().next().unwrap_or("").to_string(),
        body.to_string(),
    )
}

#[test]
fn the_dashboard_prints_its_url_and_token_serves_and_stops_braked_on_ctrl_c() {
    use std::io::{BufRead, BufReader};
    use std::process::Stdio;
    let mut child = Command::new(env!("CARGO_BIN_EXE_odocab"))
        .args(["sim", "--bind", "127.0.0.1:0", "--calibration", "nominal"])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("the binary runs");
    let mut lines = BufReader::new(child.stdout.take().expect("stdout")).lines();
    let url = lines.next().expect("a line").expect("text");
    let token = lines.next().expect("a line").expect("text");
    let addr = url
        .strip_prefix("dashboard: http://")
        .and_then(|r| r.strip_suffix('/'))
        .unwrap_or_else(|| panic!("{url:?}"))
        .to_string();
    assert!(
        addr.starts_with("127.0.0.1:") && !addr.ends_with(":0"),
        "{addr}"
    );
    let token = token.strip_prefix("driver token: ").expect("token line");
    assert_eq!(token.len(), 32, "128 bits in hex: {token}");
    assert!(token.chars().all(|c| c.is_ascii_hexdigit()));

    let (status, body) = http_get(&addr, "/api/telemetry");
    assert!(status.contains("200"), "{status}");
    let t: serde_json::Value = serde_json::from_str(&body).expect("JSON");
    assert_eq!(t["type"], "telemetry");
    assert_eq!(t["procedure"], "manual");
    let (status, _) = http_get(&addr, "/");
    assert!(status.contains("200"), "{status}");

    // Ctrl-C.
    let killed = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .expect("kill");
    assert!(killed.success());
    let out = child.wait_with_output().expect("exits");
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{stderr}");
    assert!(stderr.contains("vehicle braked"), "{stderr}");
    assert!(lines.next().is_none(), "nothing more on stdout");
}

#[test]
fn the_dashboard_refuses_a_remote_address_without_allow_remote() {
    let out = odocab(&["sim", "--bind", "0.0.0.0:0", "--calibration", "nominal"]);
    assert_eq!(out.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(stderr.contains("--allow-remote"), "{stderr}");
    assert_eq!(stderr.trim_end().lines().count(), 1, "{stderr}");
}
