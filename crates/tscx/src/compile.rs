//! `tscx compile`: a spec compiled once into a plan for the run time (`tscx_plan`).

use crate::args::{spec_path, Common, Error, EXIT_OK, EXIT_SPEC};
use crate::spec::{self, Loaded, Need};

pub fn run(c: &Common) -> Result<u8, Error> {
    let path = spec_path(c)?;
    let out = c
        .out
        .as_deref()
        .ok_or_else(|| "compile needs --out FILE.tscp".to_string())?;
    if !tscx_plan::is_plan(out) {
        return Err(format!("--out {out}: a plan's file name ends in .tscp").into());
    }
    if tscx_plan::is_plan(path) {
        return Err(format!("{path} is a plan already: compile its spec").into());
    }
    let run = match spec::load(path, &c.params, false, Need::Run)? {
        Loaded::SpecErrors => return Ok(EXIT_SPEC),
        Loaded::Run(r) => r,
    };
    let plan = tscx_plan::Plan::new(&run, path, &c.params);
    let bytes = plan.to_bytes();
    // Written beside its place and renamed, so that a reader never meets half a plan.
    let tmp = format!("{out}.part");
    std::fs::write(&tmp, &bytes)
        .and_then(|()| std::fs::rename(&tmp, out))
        .map_err(|e| {
            let _ = std::fs::remove_file(&tmp);
            format!("cannot write `{out}`: {e}")
        })?;
    eprintln!(
        "{out}: plan of {} ({} explanations, {} implied nodes, {} bytes)",
        run.file.name(),
        run.model.explanations.len(),
        plan.facts.implied.len(),
        bytes.len()
    );
    Ok(EXIT_OK)
}
