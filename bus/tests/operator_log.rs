//! The operator log (`bus::operator`): an answer sent through `OperatorServer::take` also arrives
//! on `scara/<system>/operator_log` with its request's and its own fields; a request nobody owns
//! has no entry there, but a watcher (a recorder's server that never answers) sees it; a reader
//! of the log that is full, or none at all, never holds the server up.

#![allow(clippy::unwrap_used)] // tests: a failed unwrap is a failed test

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc;
use std::thread::JoinHandle;
use std::time::Duration;

use bus::Bus;
use bus::messages::{LAYOUT_VERSION, Role};
use bus::operator::{
    AskError, OperatorAnswer, OperatorClient, OperatorLogEntry, OperatorRequest, OperatorServer,
    OperatorWatcher, request_kind, verdict,
};

const WAIT: Duration = Duration::from_secs(5);

fn system(tag: &str) -> String {
    format!("test-oplog-{tag}-{}", std::process::id())
}

/// A server on `system` in its own thread (its own node), answering with `decide` until
/// stopped; it returns its `unlogged()` counts when it ends.
struct Served {
    stop: Arc<AtomicBool>,
    thread: Option<JoinHandle<(u64, u64)>>,
}

impl Served {
    fn start(
        system: &str,
        decide: impl FnMut(&OperatorRequest) -> Option<OperatorAnswer> + Send + 'static,
    ) -> Self {
        let stop = Arc::new(AtomicBool::new(false));
        let (ready, up) = mpsc::channel();
        let thread = {
            let (system, stop) = (system.to_owned(), Arc::clone(&stop));
            std::thread::spawn(move || {
                let mut decide = decide;
                let bus = Bus::join(&system, "plant").unwrap();
                // The plant side's server: its e-stop service, then the operator service.
                let server = OperatorServer::for_plant_side(&bus).unwrap();
                ready.send(()).unwrap();
                while !stop.load(Ordering::Relaxed) {
                    server.take_estops(&mut decide).unwrap();
                    server.take(&mut decide).unwrap();
                    std::thread::sleep(Duration::from_micros(200));
                }
                server.unlogged()
            })
        };
        up.recv_timeout(WAIT).unwrap();
        Self {
            stop,
            thread: Some(thread),
        }
    }

    fn end(mut self) -> (u64, u64) {
        self.stop.store(true, Ordering::Relaxed);
        self.thread.take().unwrap().join().unwrap()
    }
}

impl Drop for Served {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::Relaxed);
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

/// The entries of `log` until `enough` says so (or [`WAIT`] has passed).
fn receive_until(
    log: &bus::Subscriber<OperatorLogEntry>,
    enough: impl Fn(&[OperatorLogEntry]) -> bool,
) -> Vec<OperatorLogEntry> {
    let deadline = std::time::Instant::now() + WAIT;
    let mut entries = Vec::new();
    while !enough(&entries) && std::time::Instant::now() < deadline {
        match log.receive().unwrap() {
            Some(e) => entries.push(e),
            None => std::thread::sleep(Duration::from_millis(1)),
        }
    }
    // Anything more that came meanwhile counts too.
    while let Some(e) = log.receive().unwrap() {
        entries.push(e);
    }
    entries
}

#[test]
fn an_answer_sent_through_take_arrives_on_the_log_with_the_requests_and_the_answers_fields() {
    let sys = system("fields");
    let bus = Bus::join(&sys, "recorder").unwrap();
    let log = bus.subscriber::<OperatorLogEntry>(16).unwrap();
    let watcher = OperatorWatcher::new(&bus).unwrap();
    // The plant side's way: an accepted e-stop with its tick and stamps; a refused reset whose
    // stamps the server fills in; a pause it does not own.
    let served = Served::start(&sys, |r| match r.kind {
        request_kind::ESTOP => {
            let mut a = OperatorAnswer::new(Role::Plant, r, true, "e-stop latched");
            a.tick = 4242;
            a.t_arrived_ns = bus::clock::monotonic_ns();
            a.t_answered_ns = bus::clock::monotonic_ns();
            Some(a)
        }
        request_kind::RESET => Some(OperatorAnswer::new(
            Role::Plant,
            r,
            false,
            "nothing to reset: no e-stop or fault latched",
        )),
        _ => None,
    });
    let client_bus = Bus::join(&sys, "ctl").unwrap();
    let mut client = OperatorClient::new(&client_bus).unwrap();

    let estop = client
        .ask(request_kind::ESTOP, [1.5, -2.0, 0.25, 8.0], WAIT)
        .unwrap();
    let estop_sent = client.last_sent().unwrap();
    let reset = client.ask(request_kind::RESET, [0.0; 4], WAIT).unwrap();
    let reset_sent = client.last_sent().unwrap();
    let pause = client.ask(request_kind::PAUSE, [0.0; 4], Duration::from_millis(300));
    assert_eq!(pause, Err(AskError::NoAnswer(Duration::from_millis(300))));
    let pause_sent = client.last_sent().unwrap();
    // Read while the server lives (a gone publisher's samples go with it).
    let entries = receive_until(&log, |e| e.len() >= 2);
    let (unpublished, dropped) = served.end();
    assert_eq!((unpublished, dropped), (0, 0));
    assert_eq!(
        entries.len(),
        2,
        "one entry per answer, none for the pause: {entries:?}"
    );
    // Each entry is its request and the answer the client got, field for field.
    assert_eq!(entries[0], OperatorLogEntry::answered(&estop_sent, &estop));
    assert_eq!(entries[1], OperatorLogEntry::answered(&reset_sent, &reset));
    let e = &entries[0];
    assert_eq!(e.layout_version, LAYOUT_VERSION);
    assert_eq!((e.kind, e.seq), (request_kind::ESTOP, 1));
    assert_eq!(e.args, [1.5, -2.0, 0.25, 8.0]);
    assert_eq!(e.t_sent_ns, estop_sent.t_sent_ns);
    assert_eq!(
        (e.role, e.verdict, e.tick),
        (Role::Plant as u32, verdict::ACCEPTED, 4242)
    );
    assert_eq!(e.reason_text(), "e-stop latched");
    assert!(e.is_of(&estop_sent) && !e.is_of(&reset_sent));
    let r = &entries[1];
    assert_eq!(
        (r.kind, r.seq, r.verdict),
        (request_kind::RESET, 2, verdict::REFUSED)
    );
    assert_eq!(
        r.reason_text(),
        "nothing to reset: no e-stop or fault latched"
    );
    // The stamps the answer left at 0 were filled in by the server, in order.
    assert!(
        r.t_sent_ns <= r.t_arrived_ns && r.t_arrived_ns <= r.t_answered_ns && r.t_sent_ns > 0,
        "{r:?}"
    );
    assert_eq!(
        (reset.t_arrived_ns, reset.t_answered_ns),
        (r.t_arrived_ns, r.t_answered_ns)
    );

    // The watcher saw every request of the operator service, the pause nobody answered too, and
    // answered none; the e-stop went on its own service, served by the plant side alone (its
    // answer is on the log above).
    let mut seen = Vec::new();
    watcher.take(|r| seen.push(*r)).unwrap();
    assert_eq!(seen, [reset_sent, pause_sent]);
}

#[test]
fn a_full_or_absent_reader_of_the_log_never_holds_the_server_up() {
    let sys = system("full");
    let answer = |r: &OperatorRequest| Some(OperatorAnswer::new(Role::Plant, r, true, "done"));
    let client_bus = Bus::join(&sys, "ctl").unwrap();
    // No reader at all.
    let served = Served::start(&sys, answer);
    let mut client = OperatorClient::new(&client_bus).unwrap();
    for _ in 0..5 {
        assert!(
            client
                .ask(request_kind::ESTOP, [0.0; 4], WAIT)
                .unwrap()
                .accepted()
        );
    }
    assert_eq!(served.end(), (0, 0));
    // A reader whose one-entry buffer is never read: every request is answered, the reader
    // keeps the newest entry (safe overflow).
    let bus = Bus::join(&sys, "recorder").unwrap();
    let log = bus.subscriber::<OperatorLogEntry>(1).unwrap();
    let served = Served::start(&sys, answer);
    let mut last = None;
    for _ in 0..20 {
        let a = client.ask(request_kind::RESET, [0.0; 4], WAIT).unwrap();
        assert!(a.accepted());
        last = Some(a.seq);
    }
    let kept = receive_until(&log, |e| e.last().map(|e| e.seq) == last);
    assert_eq!(kept.last().map(|e| e.seq), last, "{kept:?}");
    // At most the entry the one-entry buffer held when the last came: the others overwritten.
    assert!(kept.len() <= 2, "{kept:?}");
    assert_eq!(served.end(), (0, 0), "every answer was published");
}
