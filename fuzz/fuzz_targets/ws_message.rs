//! WebSocket client messages through the server's own entry point, `parse_client_message`
//! (strict parse, field paths, the checks made before the session sees the message), and the
//! error body the client would get. Any input must give a request or an error, never a panic.
#![no_main]

use libfuzzer_sys::fuzz_target;
use nullspace::server::ws::parse_client_message;

fuzz_target!(|data: &[u8]| {
    if let Err(e) = parse_client_message(data) {
        let body = e.body();
        assert!(!body.error.code.is_empty());
    }
});
