//! A flood of operator requests costs a server's loop a bounded amount per call: `take` takes at
//! most `MAX_TAKEN_PER_CALL` requests; the rest wait for the next calls and none is lost while
//! they fit the clients' queues.
#![allow(clippy::unwrap_used)] // tests: a failed unwrap is a failed test

use bus::Bus;
use bus::operator::{
    MAX_ACTIVE_REQUESTS_PER_CLIENT, MAX_TAKEN_PER_CALL, OperatorClient, OperatorServer,
    request_kind,
};

#[test]
fn take_takes_a_bounded_number_of_requests_per_call_and_the_rest_later() {
    let system = format!("test-operator-flood-{}", std::process::id());
    let server_bus = Bus::join(&system, "server").unwrap();
    let server = OperatorServer::new(&server_bus).unwrap();
    let mut clients: Vec<(Bus, OperatorClient)> = (0..2)
        .map(|c| {
            let bus = Bus::join(&system, &format!("client-{c}")).unwrap();
            let client = OperatorClient::new(&bus).unwrap();
            (bus, client)
        })
        .collect();
    // Each client keeps its requests under way (the pending answers held), as many as it may.
    let sent = clients.len() * MAX_ACTIVE_REQUESTS_PER_CLIENT;
    let mut sent_ok = 0;
    for (_, client) in &mut clients {
        for _ in 0..MAX_ACTIVE_REQUESTS_PER_CLIENT {
            sent_ok += usize::from(client.send_and_forget(request_kind::RESUME, [0.0; 4]));
        }
    }
    assert_eq!(sent_ok, sent, "every request was taken by the service");
    let mut per_call = Vec::new();
    loop {
        let mut n = 0;
        server
            .take(|_| {
                n += 1;
                None
            })
            .unwrap();
        if n == 0 {
            break;
        }
        per_call.push(n);
    }
    assert!(
        per_call.iter().all(|n| *n <= MAX_TAKEN_PER_CALL),
        "{per_call:?}"
    );
    assert!(
        per_call.len() > 1,
        "more than one call's worth: {per_call:?}"
    );
    assert_eq!(per_call.iter().sum::<usize>(), sent, "{per_call:?}");
}
