//! Running the `relievo` binary from a test, with the environment a user's shell would not
//! leak into it (no shared cache, no fault injection).

use std::path::Path;
use std::process::{Command, Output};

/// The binary under test.
pub const BIN: &str = env!("CARGO_BIN_EXE_relievo");

/// Runs `relievo ARGS` in `cwd` and waits for it.
pub fn relievo(args: &[&str], cwd: &Path) -> Output {
    Command::new(BIN)
        .args(args)
        .current_dir(cwd)
        .env_remove("RELIEVO_CACHE")
        .env_remove("RELIEVO_FAULT_SLOW_WRITE_MS")
        .output()
        .unwrap()
}

/// What it printed on stderr.
pub fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// What it printed on stdout.
pub fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}
