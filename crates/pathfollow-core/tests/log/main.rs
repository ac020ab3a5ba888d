//! The MCAP log: round trip, schemas, size, crash safety, damaged and cut files.
//!
//! One test binary per area of the core (one link instead of one per file); each module is
//! one topic.

mod channels;
mod crash;
mod damage;
mod descriptors;
#[path = "../log_support/mod.rs"]
mod log_support;
mod roundtrip;
mod size;
mod truncation;
