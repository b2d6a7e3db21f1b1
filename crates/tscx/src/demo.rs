use crate::cli::{Common, Error};
pub fn run(_c: &Common) -> Result<u8, Error> {
    Err("demo: not yet".to_string().into())
}
