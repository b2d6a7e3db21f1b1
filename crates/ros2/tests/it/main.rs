//! ROS 2 bags read and written, schemas, decoding plans against the tree decoder, and CDR decoding on damaged payloads. One test binary for the crate, so that linking costs once.

mod bags;
mod plan;
mod robust;
