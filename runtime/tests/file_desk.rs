//! The file desk (`runtime::file_desk`) between a client and a loop: a request with a file is
//! read on the desk's thread, handed to the loop, and answered with the loop's verdict; a bad
//! file is refused by the desk with its reason; a file that never came is refused; and a result
//! the loop did not take in time is refused to the client and never handed to the loop after.
#![allow(clippy::unwrap_used)] // tests: a failed unwrap is a failed test

use std::time::{Duration, Instant};

use bus::Bus;
use bus::messages::Role;
use bus::operator::{OperatorAnswer, OperatorClient, request_kind};
use bus::operator_files::{FileSender, file_args};
use runtime::file_desk::{FileDesk, LOOP_WAIT};

fn system(tag: &str) -> String {
    format!("t{}-{tag}", std::process::id())
}

/// A desk whose files are numbers: "7" is 7, anything else is refused saying why.
fn number_desk(system: &str) -> FileDesk<u32> {
    FileDesk::start(
        system,
        "test-desk",
        Role::Planner,
        request_kind::RUN,
        |bytes| {
            std::str::from_utf8(bytes)
                .ok()
                .and_then(|t| t.trim().parse::<u32>().ok())
                .ok_or_else(|| "not a number".to_owned())
        },
    )
    .unwrap()
}

/// Serves the desk as a loop would, every millisecond, until `done` says so or 5 s pass.
fn serve_until(
    desk: &mut FileDesk<u32>,
    mut decide: impl FnMut(u32) -> bool,
    done: impl Fn() -> bool,
) {
    let deadline = Instant::now() + Duration::from_secs(5);
    let mut tick = 0;
    while !done() && Instant::now() < deadline {
        desk.serve(tick, |r, item| {
            let ok = decide(*item);
            (
                OperatorAnswer::new(Role::Planner, r, ok, "decided by the loop"),
                Some(item),
            )
        });
        tick += 1;
        std::thread::sleep(Duration::from_millis(1));
    }
}

#[test]
fn a_file_goes_through_the_desk_to_the_loop_and_back() {
    let system = system("desk");
    let mut desk = number_desk(&system);
    let bus = Bus::join(&system, "test-client").unwrap();
    let sender = FileSender::new(&bus).unwrap();
    // The request's arguments naming `bytes`, sent on the file service first if `send`.
    let ask = |bytes: &[u8], send: bool| {
        if send {
            sender.send(request_kind::RUN, bytes).unwrap()
        } else {
            file_args(bytes)
        }
    };
    let mut client = OperatorClient::new(&bus).unwrap();
    let answer = std::sync::Arc::new(std::sync::Mutex::new(None));

    // The loop takes it: the client (on a thread of its own, as the loop runs here) gets the
    // loop's verdict.
    let args = ask(b"7", true);
    let a2 = std::sync::Arc::clone(&answer);
    let system2 = system.clone();
    let asker = std::thread::spawn(move || {
        let bus = Bus::join(&system2, "test-asker").unwrap();
        let mut c = OperatorClient::new(&bus).unwrap();
        *a2.lock().unwrap() = Some(c.ask(request_kind::RUN, args, Duration::from_secs(3)));
    });
    let mut seen = Vec::new();
    serve_until(
        &mut desk,
        |n| {
            seen.push(n);
            true
        },
        || answer.lock().unwrap().is_some(),
    );
    asker.join().unwrap();
    let a = answer.lock().unwrap().take().unwrap().unwrap();
    assert!(
        a.accepted() && a.reason_text() == "decided by the loop",
        "{}",
        a.reason_text()
    );
    assert_eq!(seen, vec![7]);

    // A file the desk cannot read: refused by the desk, with its reason; the loop sees nothing.
    let args = ask(b"seven", true);
    let a = client
        .ask(request_kind::RUN, args, Duration::from_secs(3))
        .unwrap();
    assert!(
        !a.accepted() && a.reason_text() == "not a number",
        "{}",
        a.reason_text()
    );
    // A request naming a file that was never sent.
    let a = client
        .ask(
            request_kind::RUN,
            ask(b"12345", false),
            Duration::from_secs(3),
        )
        .unwrap();
    assert!(
        !a.accepted() && a.reason_text().contains("did not arrive"),
        "{}",
        a.reason_text()
    );
    let mut called = false;
    desk.serve(0, |r, item| {
        called = true;
        (OperatorAnswer::new(Role::Planner, r, true, ""), Some(item))
    });
    assert!(!called, "nothing reached the loop");
}

#[test]
fn a_result_the_loop_did_not_take_in_time_is_refused_and_never_applied() {
    let system = system("late");
    let mut desk = number_desk(&system);
    let bus = Bus::join(&system, "test-client").unwrap();
    let sender = FileSender::new(&bus).unwrap();
    let mut client = OperatorClient::new(&bus).unwrap();
    let args = sender.send(request_kind::RUN, b"9").unwrap();
    // Nobody serves the loop's end: the desk gives up after LOOP_WAIT.
    let a = client
        .ask(request_kind::RUN, args, LOOP_WAIT + Duration::from_secs(2))
        .unwrap();
    assert!(
        !a.accepted() && a.reason_text().contains("did not take it in time"),
        "{}",
        a.reason_text()
    );
    // The loop comes to it later: past its deadline, refused without the loop deciding.
    let mut called = false;
    desk.serve(1, |r, item| {
        called = true;
        (OperatorAnswer::new(Role::Planner, r, true, ""), Some(item))
    });
    assert!(!called, "a late result is never applied");
}
