//! Property tests: the RON parser and the graph loader take any bytes — random, RON-like, deeply
//! nested, or a shipped graph with random edits — without a panic or a stack overflow (either
//! would abort this test process), in bounded time, and every error they return is located
//! inside the text.

mod common;
use common::repo;
use proptest::prelude::*;
use relievo::graph::load_str;
use std::path::Path;
use std::sync::OnceLock;
use std::time::{Duration, Instant};

/// Generous for a debug build on a loaded 2-core machine; a quadratic blow-up would exceed it.
const BOUND: Duration = Duration::from_secs(2);

fn registry() -> &'static relievo::node::Registry {
    static R: OnceLock<relievo::node::Registry> = OnceLock::new();
    R.get_or_init(relievo::registry)
}

/// The shipped graphs and the golden fixture: the seeds the mutations start from.
fn seeds() -> &'static [String] {
    static S: OnceLock<Vec<String>> = OnceLock::new();
    S.get_or_init(|| {
        let mut v: Vec<String> = std::fs::read_dir(repo().join("graphs"))
            .unwrap()
            .flatten()
            .map(|e| e.path())
            .filter(|p| p.extension().is_some_and(|x| x == "ron"))
            .map(|p| std::fs::read_to_string(p).unwrap())
            .collect();
        v.push(std::fs::read_to_string(repo().join("tests/fixtures/golden.ron")).unwrap());
        v.sort();
        assert!(v.len() >= 5);
        v
    })
}

fn parse_checked(text: &str) {
    let t0 = Instant::now();
    let r = relievo_ron::parse(text);
    assert!(t0.elapsed() < BOUND, "parse took {:?}", t0.elapsed());
    if let Err(e) = r {
        assert!(
            e.span.start <= text.len() && e.span.end <= text.len() + 4,
            "{e:?}"
        );
        assert!(!e.message.is_empty());
    }
}

fn load_checked(text: &str) {
    let t0 = Instant::now();
    let r = load_str(text, "fuzz.ron", Path::new("."), registry(), &[]);
    assert!(t0.elapsed() < BOUND, "load took {:?}", t0.elapsed());
    if let Err(errors) = r {
        assert!(!errors.is_empty());
        for e in errors {
            assert_eq!(e.file, "fuzz.ron");
            assert!(e.line >= 1 && e.col >= 1, "{e:?}");
            assert!(e.span.start <= text.len(), "{e:?}");
        }
    }
}

/// A random edit: (where, as a fraction of the text; what; payload).
fn edit() -> impl Strategy<Value = (f64, u8, String)> {
    (
        0.0..1.0f64,
        0u8..5,
        prop_oneof![
            Just(String::new()),
            "[(){}\\[\\],:\"'#/*\\\\]{1,4}",
            "[a-zA-Z_0-9.]{1,12}",
            Just("NaN".to_string()),
            Just("1e400".to_string()),
            Just("-0".to_string()),
            Just("\u{feff}".to_string()),
            Just("\u{0}".to_string()),
            Just("é".to_string()),
        ],
    )
}

fn apply(text: &str, edits: &[(f64, u8, String)]) -> String {
    let mut chars: Vec<char> = text.chars().collect();
    for (at, op, payload) in edits {
        let n = chars.len();
        let i = ((*at * n as f64) as usize).min(n);
        let span = (payload.len() + 1).min(n - i);
        match op {
            0 => {
                chars.drain(i..i + span);
            }
            1 => {
                chars.splice(i..i, payload.chars());
            }
            2 => {
                chars.splice(i..i + span, payload.chars());
            }
            3 => {
                let dup: Vec<char> = chars[i..(i + 40).min(n)].to_vec();
                chars.splice(i..i, dup);
            }
            _ => {
                if n > 1 {
                    let j = (i + payload.len() * 7) % n;
                    chars.swap(i.min(n - 1), j);
                }
            }
        }
    }
    chars.into_iter().collect()
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, ..ProptestConfig::default() })]

    #[test]
    fn the_parser_takes_random_bytes(bytes in proptest::collection::vec(any::<u8>(), 0..4096)) {
        let text = String::from_utf8_lossy(&bytes);
        parse_checked(&text);
        load_checked(&text);
    }

    #[test]
    fn the_parser_takes_ron_like_text(text in "[ \n(){}\\[\\],:\"'#!/*\\\\a-zA-Z0-9_.+-]{0,1024}") {
        parse_checked(&text);
        load_checked(&text);
    }

    #[test]
    fn deep_nesting_is_an_error_not_a_stack_overflow(
        opens in proptest::collection::vec(prop_oneof![Just("("), Just("["), Just("{"), Just("Some("), Just("A("), Just("(a: ")], 0..3000),
        close in any::<bool>(),
    ) {
        let mut text: String = opens.concat();
        text.push('1');
        if close {
            for o in opens.iter().rev() {
                text.push(match *o { "[" => ']', "{" => '}', _ => ')' });
            }
        }
        parse_checked(&text);
        load_checked(&format!("Graph(nodes: {{\"a\": (kind: \"image.load\", params: {text})}})"));
    }

    #[test]
    fn the_loader_takes_shipped_graphs_with_random_edits(
        seed in 0usize..64,
        edits in proptest::collection::vec(edit(), 1..10),
    ) {
        let seeds = seeds();
        let text = apply(&seeds[seed % seeds.len()], &edits);
        parse_checked(&text);
        load_checked(&text);
    }
}

#[test]
fn the_seeds_themselves_load() {
    for s in seeds() {
        // Shipped graphs refer to files relative to graphs/; loading only checks the text.
        load_str(s, "seed.ron", &repo().join("graphs"), registry(), &[])
            .unwrap_or_else(|e| panic!("{e:?}"));
    }
}
