//! A desk for the operator's requests that come with a file (`run JOB.toml`, `gains FILE`;
//! `bus::operator_files`): what the file says is read, parsed and checked on a thread of the
//! process beside its loop, since that allocates; only the ready result crosses to the loop.
//!
//! The thread has its own server on the operator service, owning one request kind, so its
//! answers are logged and recorded like every other. For each request it takes the file off
//! its shelf, `prepare`s it (refused with the reason if that fails) and hands the result to the
//! loop through a wait-free ring ([`FileDesk::serve`], once per tick): the loop decides from
//! its state (accepted, or refused with the reason), and its answer goes back to the client.
//! A result the loop let go of (refused, or replaced) goes back to the thread to be dropped
//! there: the loop neither allocates nor frees. A result the loop did not take within
//! [`LOOP_WAIT`] is refused to the client and, when the loop comes to it later, refused again
//! by the loop (past its deadline): never applied without the client being told.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use bus::Bus;
use bus::clock::monotonic_ns;
use bus::messages::Role;
use bus::operator::{OperatorAnswer, OperatorRequest, OperatorServer};
use bus::operator_files::{FileShelf, named_file};

/// How long the thread waits for the loop's verdict.
pub const LOOP_WAIT: Duration = Duration::from_secs(1);
/// How long the thread waits for a request's file to arrive (it is normally there already).
pub const FILE_WAIT: Duration = Duration::from_millis(200);
/// How often the thread looks for requests: a file request waits up to this long to be taken
/// (its file is read and checked in milliseconds anyway), and the thread wakes 100 times a
/// second, not 1000, beside the set's loops.
pub const POLL: Duration = Duration::from_millis(10);
/// Results under way between the thread and the loop, either way.
const RING: usize = 4;

/// A prepared result on its way to the loop.
pub struct Prepared<T> {
    /// The request it answers.
    pub request: OperatorRequest,
    /// What the file said, ready.
    pub item: Box<T>,
    /// After this (the loop's clock), the client has been told no: the loop refuses it.
    t_deadline_ns: u64,
}

/// The loop's verdict, with whatever it let go of.
struct Decided<T> {
    answer: Option<OperatorAnswer>,
    /// Held only to be dropped on the thread.
    _retired: Option<Box<T>>,
}

/// The loop's end of a file desk.
pub struct FileDesk<T: Send + 'static> {
    to_loop: rtrb::Consumer<Prepared<T>>,
    from_loop: rtrb::Producer<Decided<T>>,
    /// The loop's tick, for the thread's own refusals.
    tick: Arc<AtomicU64>,
    stop: Arc<AtomicBool>,
    thread: Option<JoinHandle<()>>,
}

impl<T: Send + 'static> FileDesk<T> {
    /// Starts the desk's thread on system `system` (its own node, `<system>-<node>`), owning
    /// requests of `kind` for `role`; `prepare` turns a file's bytes into a result, or into
    /// the reason it is refused in the answer's few words (it logs the whole reason itself).
    pub fn start(
        system: &str,
        node: &str,
        role: Role,
        kind: u32,
        prepare: impl FnMut(&[u8]) -> Result<T, String> + Send + 'static,
    ) -> anyhow::Result<Self> {
        let (to_loop_tx, to_loop) = rtrb::RingBuffer::new(RING);
        let (from_loop, from_loop_rx) = rtrb::RingBuffer::new(RING);
        let stop = Arc::new(AtomicBool::new(false));
        let tick = Arc::new(AtomicU64::new(0));
        // The ports are made on the thread (iceoryx2's are not Send); it says when they are up.
        let (up_tx, up_rx) = std::sync::mpsc::channel::<Result<(), String>>();
        let desk = Desk {
            role,
            kind,
            to_loop: to_loop_tx,
            from_loop: from_loop_rx,
            tick: Arc::clone(&tick),
        };
        let thread = {
            let (system, node, stop) = (system.to_owned(), node.to_owned(), Arc::clone(&stop));
            std::thread::Builder::new()
                .name(format!("{node}-desk"))
                .spawn(move || desk.run(&system, &node, &stop, prepare, &up_tx))?
        };
        match up_rx.recv() {
            Ok(Ok(())) => {}
            Ok(Err(e)) => anyhow::bail!("{e}"),
            Err(_) => anyhow::bail!("the {node} desk's thread ended while starting"),
        }
        Ok(Self {
            to_loop,
            from_loop,
            tick,
            stop,
            thread: Some(thread),
        })
    }

    /// Once per tick, at the loop's `tick`: a prepared result, if one is waiting, goes to
    /// `decide`, which answers it and may hand back a result to drop; past its deadline it is
    /// refused without `decide`. Allocates nothing, waits for nothing.
    pub fn serve(
        &mut self,
        tick: u64,
        decide: impl FnOnce(&OperatorRequest, Box<T>) -> (OperatorAnswer, Option<Box<T>>),
    ) {
        self.tick.store(tick, Ordering::Relaxed);
        let Ok(p) = self.to_loop.pop() else {
            return;
        };
        if monotonic_ns() > p.t_deadline_ns {
            self.give_back(None, Some(p.item));
            return;
        }
        let (answer, retired) = decide(&p.request, p.item);
        self.give_back(Some(answer), retired);
    }

    /// Sends a result the loop let go of to the thread, to be dropped there.
    pub fn retire(&mut self, item: Box<T>) {
        self.give_back(None, Some(item));
    }

    fn give_back(&mut self, answer: Option<OperatorAnswer>, retired: Option<Box<T>>) {
        // A full ring (the thread stalled): the result is dropped here rather than lost.
        let _ = self.from_loop.push(Decided {
            answer,
            _retired: retired,
        });
    }
}

impl<T: Send + 'static> Drop for FileDesk<T> {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::Relaxed);
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

/// The thread's end.
struct Desk<T> {
    role: Role,
    kind: u32,
    tick: Arc<AtomicU64>,
    to_loop: rtrb::Producer<Prepared<T>>,
    from_loop: rtrb::Consumer<Decided<T>>,
}

impl<T> Desk<T> {
    fn run(
        mut self,
        system: &str,
        node: &str,
        stop: &AtomicBool,
        mut prepare: impl FnMut(&[u8]) -> Result<T, String>,
        up: &std::sync::mpsc::Sender<Result<(), String>>,
    ) {
        bus::realtime::leave_realtime();
        let ports = Bus::join(system, node).and_then(|bus| {
            let server = OperatorServer::new(&bus)?;
            let shelf = FileShelf::new(&bus, self.kind)?;
            Ok((bus, server, shelf))
        });
        let (_bus, server, mut shelf) = match ports {
            Ok(p) => {
                let _ = up.send(Ok(()));
                p
            }
            Err(e) => {
                let _ = up.send(Err(format!("the {node} desk: {e}")));
                return;
            }
        };
        while !stop.load(Ordering::Relaxed) {
            let taken = server.take(|request| {
                (request.kind == self.kind)
                    .then(|| self.answer(request, &mut shelf, &mut prepare, stop))
            });
            if let Err(e) = taken {
                tracing::warn!("the {node} desk: {e}; it stops taking files");
                return;
            }
            self.drop_retired();
            std::thread::sleep(POLL);
        }
    }

    /// The answer to one request: the file, prepared, decided by the loop.
    fn answer(
        &mut self,
        request: &OperatorRequest,
        shelf: &mut FileShelf,
        prepare: &mut impl FnMut(&[u8]) -> Result<T, String>,
        stop: &AtomicBool,
    ) -> OperatorAnswer {
        let tick = self.tick.load(Ordering::Relaxed);
        let refuse = |why: &str| OperatorAnswer {
            tick,
            ..OperatorAnswer::new(self.role, request, false, why)
        };
        let Some((id, len)) = named_file(&request.args) else {
            return refuse("the request names no file (args[0] its id, args[1] its length)");
        };
        let Some(bytes) = wait_for(FILE_WAIT, || shelf.take(id, len)) else {
            return refuse("its file did not arrive (sent on scara/<system>/operator_files?)");
        };
        let item = match prepare(&bytes) {
            Ok(item) => Box::new(item),
            Err(why) => return refuse(&why),
        };
        let t_deadline_ns = monotonic_ns() + LOOP_WAIT.as_nanos() as u64;
        if self
            .to_loop
            .push(Prepared {
                request: *request,
                item,
                t_deadline_ns,
            })
            .is_err()
        {
            return refuse("busy: another file request is under way");
        }
        // The loop's verdict, or none by the deadline (and a little after: the loop may have
        // taken it just before).
        let verdict = wait_for(LOOP_WAIT + Duration::from_millis(100), || {
            if stop.load(Ordering::Relaxed) {
                return Some(None);
            }
            let d = self.from_loop.pop().ok()?;
            d.answer.filter(|a| a.seq == request.seq).map(Some)
        });
        match verdict.flatten() {
            Some(a) => a,
            None => refuse("the loop did not take it in time (is the set running?)"),
        }
    }

    fn drop_retired(&mut self) {
        while self.from_loop.pop().is_ok() {}
    }
}

/// Polls `f` every 200 µs until it gives something, for up to `timeout`.
fn wait_for<R>(timeout: Duration, mut f: impl FnMut() -> Option<R>) -> Option<R> {
    let deadline = Instant::now() + timeout;
    loop {
        if let Some(r) = f() {
            return Some(r);
        }
        if Instant::now() >= deadline {
            return None;
        }
        std::thread::sleep(Duration::from_micros(200));
    }
}
