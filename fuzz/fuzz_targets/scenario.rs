//! The scenario parser, both ways a scenario comes in: `nullspace simulate`'s `parse_scenario`
//! (text) and `POST /sessions`' strict `parse_json` of the body followed by `validate`. Any input
//! must give a value or an error, never a panic (overflow checks on: `cargo fuzz` builds with
//! debug assertions).
#![no_main]

use libfuzzer_sys::fuzz_target;
use nullspace::server::error::parse_json;
use nullspace::server::types::CreateSession;
use nullspace::sim::{Scenario, parse_scenario};

fuzz_target!(|data: &[u8]| {
    if let Ok(text) = std::str::from_utf8(data) {
        let _ = parse_scenario(text);
    }
    if let Ok(scenario) = parse_json::<Scenario>(data) {
        let _ = scenario.validate();
    }
    if let Ok(body) = parse_json::<CreateSession>(data) {
        let _ = body.validate();
    }
});
