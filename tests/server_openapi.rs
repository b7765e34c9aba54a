//! The committed API documents against the code.

use nullspace::server::events::{asyncapi_schemas, event_kinds};
use nullspace::server::messages::{CLIENT_MESSAGE_TYPES, SERVER_MESSAGE_TYPES};
use nullspace::server::openapi;
use nullspace::sim::{Frame, scenario_schema_json, schema};
use serde_json::Value;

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
        // Payloads are named schemas (#18): follow the $ref.
        let name = m["payload"]["$ref"].as_str().unwrap_or_default();
        let payload =
            &doc["components"]["schemas"][name.trim_start_matches("#/components/schemas/")];
        assert_eq!(payload["properties"]["type"]["const"].as_str(), Some(*t));
    }
    // `subscribe`'s `fields` are the Frame's members.
    let fields = &doc["components"]["schemas"]["SubscribeMessage"]["properties"]["fields"];
    let names: Vec<&str> = fields["items"]["enum"]
        .as_sequence()
        .map(|s| s.iter().filter_map(|v| v.as_str()).collect())
        .unwrap_or_default();
    assert_eq!(names, Frame::MEMBERS, "SubscribeMessage.fields.items.enum");
    // The event payload is generated from `server::events::Event` (checked below): every
    // kind the enum has is one of the EventMessage's variants in the document.
    let schema = serde_json::to_value(&doc["components"]["schemas"]["EventMessage"]).unwrap();
    let text = schema.to_string();
    let kinds = event_kinds();
    assert_eq!(kinds.len(), 10, "{kinds:?}");
    for e in kinds {
        assert!(
            text.contains(&format!("\"const\":\"{e}\"")),
            "asyncapi lacks event {e}"
        );
    }
}

const ASYNCAPI_BEGIN: &str = "    # BEGIN generated from server::events (UPDATE_ASYNCAPI=1 cargo test --test server_openapi)\n";
const ASYNCAPI_END: &str = "    # END generated from server::events\n";

/// The generated event schemas as the YAML lines `components/schemas` holds them (indent 4).
fn generated_event_schemas() -> String {
    let yaml = serde_yaml::to_string(&asyncapi_schemas()).unwrap();
    yaml.lines().map(|l| format!("    {l}\n")).collect()
}

#[test]
fn committed_asyncapi_event_schemas_are_the_generated_ones() {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/api/asyncapi.yaml");
    let committed = std::fs::read_to_string(path).unwrap();
    let begin = committed.find(ASYNCAPI_BEGIN).expect("the BEGIN marker") + ASYNCAPI_BEGIN.len();
    let end = committed.find(ASYNCAPI_END).expect("the END marker");
    let generated = generated_event_schemas();
    let fresh = format!("{}{generated}{}", &committed[..begin], &committed[end..]);
    if std::env::var_os("UPDATE_ASYNCAPI").is_some() {
        std::fs::write(path, &fresh).unwrap();
    }
    let committed = std::fs::read_to_string(path).unwrap();
    assert!(
        committed == fresh,
        "api/asyncapi.yaml's event schemas differ from server::events; update them with \
         UPDATE_ASYNCAPI=1 cargo test --test server_openapi"
    );
    // The document is still one YAML document with the generated schemas in it.
    let doc: serde_yaml::Value = serde_yaml::from_str(&committed).expect("valid YAML");
    for name in asyncapi_schemas().keys() {
        assert!(
            doc["components"]["schemas"].get(name.as_str()).is_some(),
            "{name} not under components/schemas"
        );
    }
}

#[test]
fn every_client_message_type_parses() {
    // CLIENT_MESSAGE_TYPES is the list of ClientMessage tags: each parses with its fields.
    use nullspace::server::messages::ClientMessage;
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

/// Every schema object in `value`, with its JSON pointer.
fn schemas_in<'a>(value: &'a Value, pointer: String, out: &mut Vec<(String, &'a Value)>) {
    match value {
        Value::Object(object) => {
            out.push((pointer.clone(), value));
            for (key, child) in object {
                if !matches!(key.as_str(), "example" | "examples" | "default" | "const") {
                    schemas_in(child, format!("{pointer}/{key}"), out);
                }
            }
        }
        Value::Array(items) => {
            for (i, child) in items.iter().enumerate() {
                schemas_in(child, format!("{pointer}/{i}"), out);
            }
        }
        _ => {}
    }
}

/// What a client generator needs from a schema document: string enums as `enum`, every inline
/// `oneOf` branch named, and descriptions that do not point into the Rust source.
fn assert_generator_friendly(document: &Value, name: &str) {
    let mut objects = Vec::new();
    schemas_in(document, String::new(), &mut objects);
    for (pointer, object) in objects {
        if let Some(branches) = object.get("oneOf").and_then(Value::as_array) {
            assert!(
                !branches
                    .iter()
                    .all(|b| b.get("const").is_some_and(Value::is_string)),
                "{name}{pointer}: a oneOf of string consts (emit an enum)"
            );
            for (i, branch) in branches.iter().enumerate() {
                let named = branch.get("title").is_some()
                    || !branch.as_object().is_some_and(schema::needs_title);
                assert!(named, "{name}{pointer}/oneOf/{i}: untitled branch");
            }
        }
        if let Some(text) = object.get("description").and_then(Value::as_str) {
            for internal in ["crate::", "super::", "DESIGN §", "[`"] {
                assert!(
                    !text.contains(internal),
                    "{name}{pointer}: description mentions {internal:?}: {text}"
                );
            }
        }
    }
}

#[test]
fn operation_ids_are_unique() {
    let spec = openapi::spec();
    let mut seen = std::collections::BTreeMap::new();
    for (path, item) in spec["paths"].as_object().unwrap() {
        for (method, op) in item.as_object().unwrap() {
            let id = op["operationId"]
                .as_str()
                .unwrap_or_else(|| panic!("{method} {path} has no operationId"));
            if let Some(other) = seen.insert(id.to_string(), format!("{method} {path}")) {
                panic!("operationId {id:?} on both {other} and {method} {path}");
            }
        }
    }
}

#[test]
fn documents_are_what_client_generators_accept() {
    assert_generator_friendly(&openapi::spec(), "api/openapi.json");
    let scenario: Value = serde_json::from_str(&scenario_schema_json()).unwrap();
    assert_generator_friendly(&scenario, "api/scenario.schema.json");
}

/// The limits the server enforces, as the schema states them (utoipa takes literals only, so
/// this ties each one to the constant the server checks against).
#[test]
fn the_schema_states_the_limits_the_server_enforces() {
    use nullspace::server::types::{MAX_SPEED_FACTOR, MAX_STEPS_PER_REQUEST};
    let spec = openapi::spec();
    let s = &spec["components"]["schemas"];
    for (schema, field) in [("CreateSession", "speed"), ("ControlRequest", "speed")] {
        let p = &s[schema]["properties"][field];
        assert_eq!(p["exclusiveMinimum"], 0.0, "{schema}.{field}");
        assert_eq!(p["maximum"], MAX_SPEED_FACTOR, "{schema}.{field}");
    }
    let steps = &s["StepRequest"]["properties"]["steps"];
    assert_eq!(steps["minimum"], 1);
    assert_eq!(steps["maximum"], MAX_STEPS_PER_REQUEST);
    let q = &s["JointsRequest"]["properties"]["q"];
    assert_eq!(
        (q["minItems"].as_u64(), q["maxItems"].as_u64()),
        (Some(6), Some(12))
    );
    let duration = &s["Scenario"]["properties"]["duration"];
    assert_eq!(duration["exclusiveMinimum"], 0.0);
    assert_eq!(duration["maximum"], nullspace::sim::scenario::MAX_DURATION);
    let t = &s["ObstaclePatch"]["properties"]["t"];
    assert_eq!(t["minimum"].as_f64(), Some(0.0));
    assert_eq!(
        t["maximum"].as_f64(),
        Some(nullspace::sim::scenario::MAX_DURATION)
    );
    let id_len = format!("{{1,{}}}$", nullspace::sim::scenario::MAX_ID_LEN);
    let pattern = s["ObstacleSpec"]["properties"]["id"]["pattern"].as_str();
    assert!(pattern.is_some_and(|p| p.ends_with(&id_len)), "{pattern:?}");
    let oid = spec["paths"]["/api/v1/sessions/{id}/obstacles/{oid}"]["put"]["parameters"][1]
        ["schema"]["pattern"]
        .as_str();
    assert_eq!(oid, pattern);
    let per_segment = &s["SamplingSpec"]["oneOf"][1]["properties"]["per_segment"];
    assert_eq!(
        per_segment["maximum"].as_u64(),
        Some(nullspace::kinematics::MAX_SAMPLES_PER_SEGMENT as u64)
    );
}
