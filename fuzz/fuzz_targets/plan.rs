//! Plan files of any bytes: reading never panics, never allocates for a count the bytes
//! cannot hold, and what reads back is written again byte for byte. The input is a
//! plan's body (after the magic): the target closes it with the magic and a checksum,
//! so that the fuzzer explores the fields, not only the checksum's refusal.
#![no_main]

use libfuzzer_sys::fuzz_target;
use tscx_plan::{fnv1a, format, Plan};

fuzz_target!(|data: &[u8]| {
    let mut bytes = format::MAGIC.to_vec();
    bytes.extend_from_slice(data);
    let sum = fnv1a(&bytes);
    bytes.extend_from_slice(&sum.to_le_bytes());
    if let Ok(plan) = Plan::from_bytes("fuzz.tscp", &bytes) {
        assert_eq!(plan.to_bytes(), bytes, "a plan reads back as it was written");
    }
    // The raw bytes too: a file that is no plan, or a damaged one.
    let _ = Plan::from_bytes("fuzz.tscp", data);
});
