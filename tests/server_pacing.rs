//! The session actor's realtime pacing under tokio's paused clock: ticks follow the wall clock
//! (Δt/speed each), a pause stops them, and a wake that finds a backlog takes at most
//! MAX_CATCH_UP ticks and drops the rest. The arithmetic itself is unit-tested in
//! `src/server/sessions/clock.rs`.

mod common;

use std::time::Duration;

use nullspace::server::command::{Op, Reply};
use nullspace::server::sessions::{Limits, MAX_CATCH_UP, Registry, SessionHandle};
use nullspace::server::types::{Action, CreateSession};
use serde_json::json;

/// A realtime session of the test scenario (Δt = 10 ms, 10 s) at `speed`, playing.
async fn playing(registry: &Registry, speed: f64) -> std::sync::Arc<SessionHandle> {
    let mut scenario = common::scenario();
    scenario["planner"] = json!({"dt": 0.01});
    let req: CreateSession =
        serde_json::from_value(json!({"scenario": scenario, "mode": "realtime", "speed": speed}))
            .unwrap();
    let session = registry.create(req).await.unwrap();
    registry.get(session.id).unwrap()
}

async fn control(h: &SessionHandle, action: Action) {
    h.call(Op::Control {
        action,
        speed: None,
    })
    .await
    .unwrap();
}

#[tokio::test(start_paused = true)]
async fn ticks_follow_the_paused_clock_and_stop_on_pause() {
    let registry = Registry::new(None, Limits::default());
    let one = playing(&registry, 1.0).await;
    let two = playing(&registry, 2.0).await;
    // Wakes at 10, 20, …, 1000 ms (every 5 ms at ×2); 2 ms of slack so the last one has run.
    tokio::time::sleep(Duration::from_millis(1002)).await;
    assert_eq!(one.summary().steps, 100);
    assert_eq!(two.summary().steps, 200);
    control(&one, Action::Pause).await;
    tokio::time::sleep(Duration::from_secs(3)).await;
    assert_eq!(one.summary().steps, 100, "a paused session does not tick");
    // Played again, it counts from the play, not from the start: the pause is not made up.
    control(&one, Action::Play).await;
    tokio::time::sleep(Duration::from_millis(502)).await;
    assert_eq!(one.summary().steps, 150);
}

#[tokio::test(start_paused = true)]
async fn a_late_wake_takes_at_most_the_catch_up_and_drops_the_rest() {
    let registry = Registry::new(None, Limits::default());
    let h = playing(&registry, 1.0).await;
    tokio::time::sleep(Duration::from_millis(105)).await;
    assert_eq!(h.summary().steps, 10);
    // The clock jumps 1 s with no wake in between (as if the executor had stalled): 100 ticks
    // are due. The interval first yields the deadline it missed (110 ms: one tick due then),
    // then, skipping to the next period, a wake that takes MAX_CATCH_UP at once and drops the
    // other 89: the session then lags the wall clock instead of bursting through the backlog.
    tokio::time::advance(Duration::from_secs(1)).await;
    tokio::time::sleep(Duration::from_millis(15)).await;
    let caught = h.summary().steps;
    assert!(
        (10 + 1 + MAX_CATCH_UP..=10 + 2 + MAX_CATCH_UP).contains(&caught),
        "{caught} ticks after the jump"
    );
    tokio::time::sleep(Duration::from_millis(500)).await;
    let later = h.summary().steps;
    assert!(
        (caught + 49..=caught + 51).contains(&later),
        "back on time: one tick per 10 ms ({caught} → {later})"
    );
}

/// The events of `rx` so far, as JSON, named `name`.
fn events_named(
    rx: &mut tokio::sync::broadcast::Receiver<nullspace::server::sessions::SentEvent>,
    name: &str,
    into: &mut Vec<serde_json::Value>,
) {
    while let Ok(e) = rx.try_recv() {
        let v: serde_json::Value = serde_json::from_str(&e.json).unwrap();
        if v["event"] == name {
            into.push(v["detail"].clone());
        }
    }
}

/// A stall of 1 s (the clock jumps with no wake): the ticks after it start late, more than a
/// period (10 ms) for the first ten: one overrun, reported once at its start and once at its
/// end, a second of on-time ticks later; the frames carry their lateness, the ticks on time 0.
#[tokio::test(start_paused = true)]
async fn a_stall_is_one_overrun_with_an_event_at_each_end() {
    let registry = Registry::new(None, Limits::default());
    let h = playing(&registry, 1.0).await;
    let mut rx = h.events();
    let (mut started, mut ended) = (Vec::new(), Vec::new());
    tokio::time::sleep(Duration::from_millis(105)).await;
    events_named(&mut rx, "overrun_started", &mut started);
    assert!(started.is_empty(), "on time: {started:?}");
    tokio::time::advance(Duration::from_secs(1)).await;
    tokio::time::sleep(Duration::from_millis(15)).await;
    events_named(&mut rx, "overrun_started", &mut started);
    assert_eq!(started.len(), 1, "{started:?}");
    // The first tick after the stall (frame step 10, due at 110 ms) started ≈ 1 s late.
    assert_eq!(started[0]["step"], 10);
    assert_eq!(started[0]["period"], 0.01);
    let late = started[0]["max_late"].as_f64().unwrap();
    assert!((0.99..1.0).contains(&late), "{late}");
    // Still overrun until a second on time has passed since the last late tick.
    tokio::time::sleep(Duration::from_millis(900)).await;
    let mut rx_end = h.events();
    events_named(&mut rx, "overrun_ended", &mut ended);
    assert!(ended.is_empty(), "{ended:?}");
    tokio::time::sleep(Duration::from_millis(300)).await;
    events_named(&mut rx_end, "overrun_ended", &mut ended);
    events_named(&mut rx, "overrun_started", &mut started);
    assert_eq!(
        (started.len(), ended.len()),
        (1, 1),
        "{started:?} {ended:?}"
    );
    let end = &ended[0];
    // The stalled wake's tick and the next wake's catch-up (10 ticks, due 90 … 0 ms before it,
    // the 89 beyond them dropped) less the one on time.
    assert!((9..=11).contains(&end["ticks"].as_u64().unwrap()), "{end}");
    assert!(
        (88..=90).contains(&end["dropped"].as_u64().unwrap()),
        "{end}"
    );
    assert_eq!(end["max_late"].as_f64().unwrap(), late);
    // The frames: as late as their tick, 0 on time.
    let Reply::History(history) = h.call(Op::History).await.unwrap() else {
        panic!("history")
    };
    let late_of = |step: u64| history.frames.iter().find(|f| f.step == step).unwrap().late;
    assert!(late_of(9) < 1e-9, "{}", late_of(9));
    assert_eq!(late_of(10), late);
    let last = history.frames.last().unwrap();
    assert!(last.step > 100 && last.late < 1e-9, "{last:?}");
}
