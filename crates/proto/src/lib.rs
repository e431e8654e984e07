//! # scarab-proto: the serial protocol between a companion board and its host
//!
//! Two layers, kept apart as smoltcp keeps wire formats from logic:
//!
//! - [`frame`]: bytes on the wire. A frame is
//!   `COBS(payload ++ CRC-32C(payload) as u32 LE) ++ 0x00`; the zero byte ends
//!   every frame, so a receiver that lost sync (noise, a truncated frame, an
//!   oversize one) resynchronizes at the next zero. [`frame::Deframer`] does
//!   that byte by byte in a fixed buffer and never panics.
//! - [`message`]: what a payload means: a postcard [`message::Envelope`] with
//!   the protocol version, a sequence number and a request or a response.
//!
//! [`client`] and [`qemu`] (feature `std`) are a blocking client and an
//! emulated-board launcher for the console and the tests.
//!
//! The firmware serves requests between optimizer iterations, so a `Ping`,
//! `GetStatus` or `Cancel` is answered while a plan runs; `Progress` events are
//! pushed while it runs, with sequence number 0.

#![cfg_attr(not(any(test, feature = "std")), no_std)]
#![deny(unsafe_code)]
#![warn(missing_docs)]

pub mod frame;
pub mod message;

#[cfg(feature = "std")]
pub mod client;
#[cfg(feature = "std")]
pub mod qemu;

pub use frame::{Deframer, FrameError, MAX_FRAME};
pub use message::{Envelope, Request, Response};
