//! The committed API documents against the code.

use nullspace::server::openapi;
use nullspace::server::types::{CLIENT_MESSAGE_TYPES, EVENT_KINDS, SERVER_MESSAGE_TYPES};

const UPDATE: &str = "cargo run -q -- openapi > api/openapi.json";

#[test]
fn committed_openapi_matches_the_generated_spec() {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/api/openapi.json");
    let generated = openapi::spec_json();
    if std::env::var_os("UPDATE_OPENAPI").is_some() {
        std::fs::write(path, &generated).unwrap();
    }
    let committed = std::fs::read_to_string(path).unwrap_or_default();
    assert!(
        committed == generated,
        "api/openapi.json differs from the generated spec; update it with `{UPDATE}` (or UPDATE_OPENAPI=1 cargo test --test server_openapi)"
    );
}

#[test]
fn spec_is_openapi_3_1_and_every_ref_resolves() {
    let spec = openapi::spec();
    assert!(spec["openapi"].as_str().unwrap().starts_with("3.1"));
    let text = spec.to_string();
    let schemas = spec["components"]["schemas"].as_object().unwrap();
    for part in text.split("\"$ref\":\"").skip(1) {
        let r = &part[..part.find('"').unwrap()];
        let name = r.strip_prefix("#/components/schemas/").expect(r);
        assert!(schemas.contains_key(name), "unresolved {r}");
    }
    // Every operation documents its error body.
    for (path, item) in spec["paths"].as_object().unwrap() {
        for (method, op) in item.as_object().unwrap() {
            let responses = op["responses"].as_object().unwrap();
            if path.starts_with("/api/v1/") && path != "/api/v1/openapi.json" {
                assert!(responses.contains_key("401"), "{method} {path} lacks 401");
            }
        }
    }
}

#[test]
fn asyncapi_lists_every_message_type() {
    let text =
        std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/api/asyncapi.yaml")).unwrap();
    let doc: serde_yaml::Value = serde_yaml::from_str(&text).expect("valid YAML");
    assert_eq!(doc["asyncapi"].as_str(), Some("3.0.0"));
    let messages = doc["components"]["messages"].as_mapping().unwrap();
    for t in CLIENT_MESSAGE_TYPES.iter().chain(&SERVER_MESSAGE_TYPES) {
        let m = messages
            .get(*t)
            .unwrap_or_else(|| panic!("asyncapi lacks message {t}"));
        assert_eq!(
            m["payload"]["properties"]["type"]["const"].as_str(),
            Some(*t)
        );
    }
    let events: Vec<_> = messages.get("event").unwrap()["payload"]["properties"]["event"]["enum"]
        .as_sequence()
        .unwrap()
        .iter()
        .map(|v| v.as_str().unwrap().to_string())
        .collect();
    for e in EVENT_KINDS {
        assert!(events.iter().any(|x| x == e), "asyncapi lacks event {e}");
    }
}

#[test]
fn every_client_message_type_parses() {
    // CLIENT_MESSAGE_TYPES is the list of ClientMessage tags: each parses with its fields.
    use nullspace::server::types::ClientMessage;
    let samples = [
        r#"{"type":"subscribe","every":2}"#,
        r#"{"type":"play"}"#,
        r#"{"type":"pause"}"#,
        r#"{"type":"reset"}"#,
        r#"{"type":"speed","speed":2}"#,
        r#"{"type":"step","steps":1}"#,
        r#"{"type":"obstacle_put","id":"a","obstacle":{}}"#,
        r#"{"type":"obstacle_patch","id":"a"}"#,
        r#"{"type":"obstacle_delete","id":"a"}"#,
        r#"{"type":"target","target":{"pose":{}}}"#,
        r#"{"type":"planner","planner":{}}"#,
        r#"{"type":"joints","q":[0,0,0,0,0,0,0]}"#,
    ];
    assert_eq!(samples.len(), CLIENT_MESSAGE_TYPES.len());
    for (s, t) in samples.iter().zip(CLIENT_MESSAGE_TYPES) {
        assert!(s.contains(&format!("\"{t}\"")));
        serde_json::from_str::<ClientMessage>(s).unwrap_or_else(|e| panic!("{s}: {e}"));
    }
}
