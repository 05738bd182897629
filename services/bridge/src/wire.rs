//! A message as bytes on the link and back. horizon's messages are
//! `#[repr(C)]`, fixed-size and made only of integers, floats and arrays of
//! them with explicit padding (`horizon_messages`' layout rules), so their
//! bytes are the whole wire format: the same on both hosts (little-endian;
//! a big-endian build is refused at compile time below) and any bit
//! pattern of the right length is a value of the type.

use horizon_messages::iceoryx2::port::publisher::Publisher;
use horizon_messages::iceoryx2::service::Service;
use horizon_messages::{Header, Message};

const _: () = assert!(cfg!(target_endian = "little"), "the wire format is the little-endian layout");

/// Why a received payload was not published.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Reject {
    /// Its length is not the message's size (another type, a truncated or
    /// padded payload, another version of the message).
    Size,
    /// The right size, but its header's sequence number is 0: "never
    /// published", no publisher sends it.
    Unpublished,
}

/// The bytes of `msg` as they travel.
pub fn bytes_of<M: Message>(msg: &M) -> &[u8] {
    // SAFETY: M is a repr(C) message without implicit padding (the
    // layout rules, pinned by horizon_messages' compile-time asserts), so
    // every one of its size_of bytes is initialised.
    unsafe { core::slice::from_raw_parts((msg as *const M).cast::<u8>(), core::mem::size_of::<M>()) }
}

/// The header of a payload of `M`'s size (every message starts with it).
pub fn header_of(payload: &[u8]) -> Header {
    let mut h = Header::default();
    let n = core::mem::size_of::<Header>().min(payload.len());
    // SAFETY: Header is three u64s; any bytes are a value of it.
    unsafe { core::ptr::copy_nonoverlapping(payload.as_ptr(), (&mut h as *mut Header).cast::<u8>(), n) };
    h
}

/// Checks a received payload of `len` bytes whose first bytes are `head`
/// (at least the header, when the length is right) as an `M`.
pub fn check<M: Message>(len: usize, head: &[u8]) -> Result<Header, Reject> {
    if len != core::mem::size_of::<M>() || head.len() < core::mem::size_of::<Header>() {
        return Err(Reject::Size);
    }
    let h = header_of(head);
    if h.seq == 0 {
        return Err(Reject::Unpublished);
    }
    Ok(h)
}

/// Publishes the payload given as `slices` (their total length checked to
/// be `size_of::<M>()` by the caller) by copying it into a loaned sample:
/// no message is built on the stack (a `Horizon` is 157 kB). Returns
/// whether it was sent.
pub fn publish_bytes<'a, S: Service, M: Message>(
    publisher: &Publisher<S, M, ()>,
    slices: impl Iterator<Item = &'a [u8]>,
) -> bool {
    let Ok(mut sample) = publisher.loan_uninit() else { return false };
    let size = core::mem::size_of::<M>();
    let dst = sample.payload_mut().as_mut_ptr().cast::<u8>();
    let mut at = 0;
    for s in slices {
        let n = s.len().min(size - at);
        // SAFETY: dst has size bytes; at + n <= size.
        unsafe { core::ptr::copy_nonoverlapping(s.as_ptr(), dst.add(at), n) };
        at += n;
    }
    if at != size {
        return false;
    }
    // SAFETY: all size bytes were written, and any bytes are a value of M
    // (the layout rules above).
    let sample = unsafe { sample.assume_init() };
    sample.send().is_ok()
}
