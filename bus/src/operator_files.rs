//! Files that go with an operator's request (`run JOB.toml`, `gains FILE`): the request itself is
//! 56 bytes, so the file's bytes travel beside it on `scara/<system>/operator_files`
//! (publish/subscribe of a byte slice, at most [`MAX_FILE_BYTES`], with a [`FileHeader`]).
//!
//! A client publishes the file, then sends the request with the file's [`file_id`] and length in
//! its `args[0..2]` ([`file_args`]); it keeps its publisher until the answer came. The process
//! that owns the request reads the file on a thread of its own, never in its loop
//! ([`FileShelf`]): iceoryx2 has delivered the file into the subscriber's queue before the
//! request is sent, so the file is there when the request is taken. The id is the bytes' FNV-1a
//! hash cut to 52 bits (exact in an `f64` argument): a file is named by what it holds, so two
//! clients cannot mix up their files, and a changed byte is a different file.

use core::fmt::Debug;
use std::collections::VecDeque;

use iceoryx2::port::publisher::Publisher as IoxPublisher;
use iceoryx2::port::subscriber::Subscriber as IoxSubscriber;
use iceoryx2::prelude::*;
use iceoryx2::service::port_factory::publish_subscribe::PortFactory;

use crate::messages::LAYOUT_VERSION;
use crate::operator::MAX_CLIENTS;
use crate::{Bus, BusError};

/// The suffix of the service's name after `scara/<system>/`.
pub const OPERATOR_FILES_SERVICE: &str = "operator_files";
/// Largest file accepted, bytes: a job of [`MAX_FILE_BYTES`] holds hundreds of segments.
pub const MAX_FILE_BYTES: usize = 64 * 1024;
/// Most readers: the planner's and the controller's file desks, and two spare.
pub const MAX_FILE_READERS: usize = 4;
/// Files a reader's queue holds before the oldest is overwritten.
pub const FILE_QUEUE: usize = 4;

/// What goes before a file's bytes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, ZeroCopySend)]
#[type_name("scara::FileHeader")]
#[repr(C)]
pub struct FileHeader {
    /// [`LAYOUT_VERSION`].
    pub layout_version: u32,
    /// The [`crate::operator::request_kind`] of the request the file goes with.
    pub kind: u32,
    /// [`file_id`] of the bytes.
    pub id: u64,
}

/// Why a file cannot be sent.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum FileError {
    /// Larger than [`MAX_FILE_BYTES`].
    #[error("{len} bytes: more than the {MAX_FILE_BYTES} a request's file may have")]
    TooLarge {
        /// Its length.
        len: usize,
    },
    /// The bus failed.
    #[error("{0}")]
    Bus(String),
}

/// The id of a file: FNV-1a 64 of its bytes, cut to 52 bits.
pub fn file_id(bytes: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in bytes {
        h ^= u64::from(*b);
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    h & ((1 << 52) - 1)
}

/// The request's arguments naming `bytes`: its id and its length, then NaN.
pub fn file_args(bytes: &[u8]) -> [f64; 4] {
    [
        file_id(bytes) as f64,
        bytes.len() as f64,
        f64::NAN,
        f64::NAN,
    ]
}

/// The id and length a request's arguments name (`None` when they name no file).
pub fn named_file(args: &[f64; 4]) -> Option<(u64, usize)> {
    let whole = |v: f64| v.is_finite() && v >= 0.0 && v.fract() == 0.0 && v < (1u64 << 53) as f64;
    (whole(args[0]) && whole(args[1])).then(|| (args[0] as u64, args[1] as usize))
}

type Factory = PortFactory<ipc::Service, [u8], FileHeader>;

fn open(bus: &Bus) -> Result<(Factory, String), BusError> {
    let (service_name, name) = crate::operator::service_name(bus, OPERATOR_FILES_SERVICE)?;
    let factory = bus
        .node()
        .service_builder(&service_name)
        .publish_subscribe::<[u8]>()
        .user_header::<FileHeader>()
        .max_publishers(MAX_CLIENTS)
        .max_subscribers(MAX_FILE_READERS)
        .max_nodes(crate::services::MAX_NODES)
        .subscriber_max_buffer_size(FILE_QUEUE)
        .history_size(0)
        .enable_safe_overflow(true)
        .open_or_create()
        .map_err(|e| BusError::new(&name, format!("{e:?}")))?;
    Ok((factory, name))
}

/// A client's sender of files. Keep it until the request's answer came: the reader's copy of
/// the file lives in the sender's memory until it is read.
pub struct FileSender {
    _factory: Factory,
    publisher: IoxPublisher<ipc::Service, [u8], FileHeader>,
    name: String,
}

impl FileSender {
    /// A sender on `bus`'s file service.
    pub fn new(bus: &Bus) -> Result<Self, BusError> {
        let (factory, name) = open(bus)?;
        let publisher = factory
            .publisher_builder()
            .initial_max_slice_len(MAX_FILE_BYTES)
            .max_loaned_samples(1)
            .create()
            .map_err(|e| BusError::new(&name, format!("cannot create a publisher: {e:?}")))?;
        Ok(Self {
            _factory: factory,
            publisher,
            name,
        })
    }

    /// Publishes `bytes` for a request of `kind`; returns the request's arguments naming it.
    pub fn send(&self, kind: u32, bytes: &[u8]) -> Result<[f64; 4], FileError> {
        if bytes.len() > MAX_FILE_BYTES {
            return Err(FileError::TooLarge { len: bytes.len() });
        }
        let bus = |e: &dyn Debug| FileError::Bus(format!("{}: {e:?}", self.name));
        let mut sample = self
            .publisher
            .loan_slice_uninit(bytes.len())
            .map_err(|e| bus(&e))?;
        *sample.user_header_mut() = FileHeader {
            layout_version: LAYOUT_VERSION,
            kind,
            id: file_id(bytes),
        };
        sample.write_from_slice(bytes).send().map_err(|e| bus(&e))?;
        Ok(file_args(bytes))
    }
}

/// A reader of the files sent with requests of one kind: the last few, by id. Reads and copies
/// (allocates): for a thread beside the loop, never the loop itself.
pub struct FileShelf {
    _factory: Factory,
    subscriber: IoxSubscriber<ipc::Service, [u8], FileHeader>,
    kind: u32,
    files: VecDeque<(u64, Vec<u8>)>,
}

impl FileShelf {
    /// A reader of `bus`'s file service keeping the files of requests of `kind`.
    pub fn new(bus: &Bus, kind: u32) -> Result<Self, BusError> {
        let (factory, name) = open(bus)?;
        let subscriber = factory
            .subscriber_builder()
            .create()
            .map_err(|e| BusError::new(&name, format!("cannot create a subscriber: {e:?}")))?;
        Ok(Self {
            _factory: factory,
            subscriber,
            kind,
            files: VecDeque::with_capacity(FILE_QUEUE + 1),
        })
    }

    /// The file of `id` and `len`, if it has arrived: taken off the shelf.
    pub fn take(&mut self, id: u64, len: usize) -> Option<Vec<u8>> {
        self.receive();
        let at = self
            .files
            .iter()
            .position(|(i, bytes)| *i == id && bytes.len() == len)?;
        self.files.remove(at).map(|(_, bytes)| bytes)
    }

    /// Moves what arrived onto the shelf (of this kind and layout, whole), the newest
    /// [`FILE_QUEUE`] kept.
    fn receive(&mut self) {
        while let Ok(Some(sample)) = self.subscriber.receive() {
            let h = *sample.user_header();
            let bytes = sample.payload();
            if h.layout_version != LAYOUT_VERSION || h.kind != self.kind || file_id(bytes) != h.id {
                continue;
            }
            if self.files.len() == FILE_QUEUE {
                self.files.pop_front();
            }
            self.files.push_back((h.id, bytes.to_vec()));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_file_is_named_by_its_bytes_exactly_in_an_f64() {
        let a = file_args(b"start_xy_m = [0.3, 0.2]");
        let b = file_args(b"start_xy_m = [0.3, 0.3]");
        assert_ne!(a[0].to_bits(), b[0].to_bits());
        assert_eq!(
            named_file(&a),
            Some((file_id(b"start_xy_m = [0.3, 0.2]"), 23))
        );
        assert_eq!(named_file(&[f64::NAN, 3.0, 0.0, 0.0]), None);
        assert_eq!(named_file(&[1.5, 3.0, 0.0, 0.0]), None);
        assert_eq!(named_file(&[-1.0, 3.0, 0.0, 0.0]), None);
    }
}
