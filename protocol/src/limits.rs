//! Size bounds. A peer's message larger than its bound is rejected before it is decoded, and
//! the decoder refuses to allocate past it, so a malformed length prefix cannot make the
//! receiver allocate gigabytes.

/// Largest encoded request (a job: one canonical subsystem case plus settings; a few KiB in
/// practice).
pub const MAX_REQUEST_BYTES: usize = 4 << 20;

/// Largest encoded response (a result: certificate, controller, verification record).
pub const MAX_RESPONSE_BYTES: usize = 16 << 20;

/// Longest text field (reasons, content keys, run ids) a peer may send.
pub const MAX_TEXT_BYTES: usize = 64 << 10;
