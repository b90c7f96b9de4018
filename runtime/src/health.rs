//! Heartbeats: every process publishes who it is, what it got from the kernel and what it counted,
//! at about 10 Hz from inside its loop and at once on every change of state. [`Peers`] is the
//! other side: the latest heartbeat of each role.

use bus::alloc_counter;
use bus::clock::{monotonic_ns, process_cpu_ns};
use bus::messages::{HEALTH_COUNTERS, Health, LAYOUT_VERSION, LifeState, Role};
use bus::realtime::RealtimeReport;
use bus::{PortError, Publisher, Subscriber};

/// Ticks between two heartbeats from a loop (100 ms at 1 kHz).
pub const HEARTBEAT_TICKS: u64 = 100;

/// Publishes a process's heartbeat.
pub struct HealthReporter {
    publisher: Publisher<Health>,
    msg: Health,
    allocation_baseline: Option<(u64, u64)>,
    last_sent_tick: Option<u64>,
}

impl HealthReporter {
    /// A reporter for `role`, with what the kernel granted.
    pub fn new(publisher: Publisher<Health>, role: Role, rt: &RealtimeReport) -> Self {
        Self {
            publisher,
            msg: Health {
                layout_version: LAYOUT_VERSION,
                role: role as u32,
                pid: std::process::id(),
                state: LifeState::Starting as u32,
                core: rt.core,
                policy: rt.policy,
                priority: rt.priority,
                memory_locked: u32::from(rt.memory_locked),
                ..Health::default()
            },
            allocation_baseline: None,
            last_sent_tick: None,
        }
    }

    /// Records what the kernel granted (after the real-time setup).
    pub fn set_realtime(&mut self, rt: &RealtimeReport) {
        self.msg.core = rt.core;
        self.msg.policy = rt.policy;
        self.msg.priority = rt.priority;
        self.msg.memory_locked = u32::from(rt.memory_locked);
    }

    /// Ticks in the run, as far as this process knows.
    pub fn set_run_ticks(&mut self, ticks: u64) {
        self.msg.run_ticks = ticks;
    }

    /// Changes the state and says so at once.
    pub fn set_state(&mut self, state: LifeState) -> Result<(), PortError> {
        self.msg.state = state as u32;
        self.send()
    }

    /// The loop has ended: the allocation counts stop here (what shutdown allocates — a last log
    /// line — is not the loop's).
    pub fn loop_ended(&mut self) {
        alloc_counter::trace_heap_allocations(false);
        self.refresh_allocations();
        self.allocation_baseline = None;
    }

    /// The loop has reached steady state: allocations are counted from here on (and, with
    /// `SCARA_TRACE_ALLOC` set, each one prints its backtrace).
    pub fn steady(&mut self) {
        if std::env::var_os("SCARA_TRACE_ALLOC").is_some() {
            alloc_counter::trace_heap_allocations(true);
        }
        self.allocation_baseline = Some((
            alloc_counter::thread_allocations(),
            alloc_counter::thread_pooled(),
        ));
    }

    /// Called every tick of the loop; publishes every [`HEARTBEAT_TICKS`].
    pub fn tick(&mut self, tick: u64, counters: [u64; HEALTH_COUNTERS]) -> Result<(), PortError> {
        self.msg.tick = tick;
        self.msg.counters = counters;
        let due = self
            .last_sent_tick
            .is_none_or(|last| tick.saturating_sub(last) >= HEARTBEAT_TICKS);
        if due {
            self.last_sent_tick = Some(tick);
            self.send()?;
        }
        Ok(())
    }

    /// Publishes now, with the latest figures.
    pub fn send(&mut self) -> Result<(), PortError> {
        self.msg.t_ns = monotonic_ns();
        self.msg.cpu_time_ns = process_cpu_ns();
        self.refresh_allocations();
        self.publisher.send(self.msg)?;
        self.msg.seq += 1;
        Ok(())
    }

    fn refresh_allocations(&mut self) {
        if let Some((heap, pooled)) = self.allocation_baseline {
            self.msg.loop_allocations = alloc_counter::thread_allocations().saturating_sub(heap);
            self.msg.loop_pooled_blocks = alloc_counter::thread_pooled().saturating_sub(pooled);
        }
    }

    /// The counters last reported.
    pub fn counters(&self) -> [u64; HEALTH_COUNTERS] {
        self.msg.counters
    }
}

/// The latest heartbeat of every role seen on the bus.
pub struct Peers {
    subscriber: Subscriber<Health>,
    latest: PerRole<Option<Health>>,
}

/// One value per role, looked up by the role itself.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PerRole<T>([T; Role::ALL.len()]);

impl<T: Copy> PerRole<T> {
    /// `value` for every role.
    pub fn new(value: T) -> Self {
        Self([value; Role::ALL.len()])
    }
}

impl<T: Default> Default for PerRole<T> {
    fn default() -> Self {
        Self(std::array::from_fn(|_| T::default()))
    }
}

impl<T> std::ops::Index<Role> for PerRole<T> {
    type Output = T;
    fn index(&self, role: Role) -> &T {
        &self.0[role.index()]
    }
}

impl<T> std::ops::IndexMut<Role> for PerRole<T> {
    fn index_mut(&mut self, role: Role) -> &mut T {
        &mut self.0[role.index()]
    }
}

impl Peers {
    /// Watches the health stream through `subscriber`.
    pub fn new(subscriber: Subscriber<Health>) -> Self {
        Self {
            subscriber,
            latest: PerRole::new(None),
        }
    }

    /// Reads every heartbeat that arrived.
    pub fn update(&mut self) -> Result<(), PortError> {
        while let Some(h) = self.subscriber.receive()? {
            if h.layout_version == LAYOUT_VERSION
                && let Some(role) = Role::from_code(h.role)
            {
                self.latest[role] = Some(h);
            }
        }
        Ok(())
    }

    /// The latest heartbeat of `role`.
    pub fn get(&self, role: Role) -> Option<&Health> {
        self.latest[role].as_ref()
    }

    /// Whether `role` has reported `state` or a later one (a fault counts only as itself).
    pub fn reached(&self, role: Role, state: LifeState) -> bool {
        match self.get(role).and_then(|h| LifeState::from_code(h.state)) {
            None => false,
            Some(LifeState::Faulted) => state == LifeState::Faulted,
            Some(s) => s >= state,
        }
    }
}

#[cfg(test)]
mod per_role_tests {
    use super::*;

    #[test]
    fn every_role_has_its_own_slot() {
        let mut t = PerRole::new(0u32);
        for r in Role::ALL {
            t[r] = r as u32 * 10;
        }
        for r in Role::ALL {
            assert_eq!(t[r], r as u32 * 10, "{}", r.name());
        }
        assert_eq!(PerRole::<u8>::default(), PerRole::new(0));
    }
}
