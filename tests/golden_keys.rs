//! Cache keys of a fixed graph are golden values: the same on every run, at every thread
//! count, and on every machine (they hash a canonical encoding, never `std::hash` or paths).
//! Regenerate with `REGENERATE=1 cargo test --test golden_keys` after an intended change (and
//! say why in the commit: it invalidates every user's cache).

mod common;
use common::{Harness, repo};
use relievo::exec::{ExecOptions, SilentReporter, execute};

fn keys(jobs: usize) -> String {
    let h = Harness::new();
    std::fs::copy(
        repo().join("tests/fixtures/tiny.png"),
        h.path().join("tiny.png"),
    )
    .unwrap();
    let src = std::fs::read_to_string(repo().join("tests/fixtures/golden.ron")).unwrap();
    let g = h.load(&src).unwrap();
    let r = execute(
        &g,
        &h.store,
        &ExecOptions {
            jobs,
            ..Default::default()
        },
        &SilentReporter,
    );
    assert!(r.ok());
    let mut out = String::new();
    for n in &r.nodes {
        out.push_str(&format!("{} key {}\n", n.id, n.key.unwrap().to_hex()));
        for (port, hash) in &n.outputs {
            out.push_str(&format!("{}.{port} {}\n", n.id, hash.to_hex()));
        }
    }
    out
}

#[test]
fn keys_are_golden_and_independent_of_thread_count() {
    let one = keys(1);
    let two = keys(2);
    assert_eq!(one, two, "keys depend on the thread count");
    assert_eq!(one, keys(2), "keys differ between runs");
    let golden = repo().join("tests/golden/keys.txt");
    if std::env::var_os("REGENERATE").is_some() {
        std::fs::write(&golden, &one).unwrap();
    }
    let expected =
        std::fs::read_to_string(&golden).expect("tests/golden/keys.txt (REGENERATE=1 writes it)");
    assert_eq!(
        one, expected,
        "cache keys changed; if intended, REGENERATE=1 and explain in the commit"
    );
}
