//! ROS 2 bags read and written, schemas, and CDR decoding on damaged payloads. One test binary for the crate, so that linking costs once.

mod bags;
mod robust;
