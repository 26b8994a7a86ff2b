//! Cache keys.

use relievo_value::ContentHash;

/// Version of the key layout; bump to invalidate every cache entry at once.
pub const KEY_SCHEMA: &str = "relievo-key-v1";

/// The cache key of one node evaluation.
///
/// blake3 over a length-prefixed, canonical encoding of: [`KEY_SCHEMA`], the kind name, the
/// node version, the canonical parameter bytes, each connected input as (port name, content
/// hash) in declaration order, and each read file as (path as written, content hash). Paths
/// enter as written in the graph, never absolute, so keys are the same on every machine.
#[must_use]
pub fn node_key(
    kind: &str,
    version: u32,
    params: &[u8],
    inputs: &[(&str, ContentHash)],
    reads: &[(&str, ContentHash)],
) -> ContentHash {
    let mut h = blake3::Hasher::new();
    let mut put = |b: &[u8]| {
        h.update(&(b.len() as u64).to_le_bytes());
        h.update(b);
    };
    put(KEY_SCHEMA.as_bytes());
    put(kind.as_bytes());
    put(&version.to_le_bytes());
    put(params);
    put(&(inputs.len() as u64).to_le_bytes());
    for (port, hash) in inputs {
        put(port.as_bytes());
        put(&hash.0);
    }
    put(&(reads.len() as u64).to_le_bytes());
    for (path, hash) in reads {
        put(path.as_bytes());
        put(&hash.0);
    }
    ContentHash(*h.finalize().as_bytes())
}

#[cfg(test)]
mod tests {
    use super::*;
    use relievo_value::hash_bytes;

    #[test]
    fn every_part_changes_the_key() {
        let a = hash_bytes(b"a");
        let base = node_key("k.x", 1, b"{}", &[("in", a)], &[]);
        assert_ne!(base, node_key("k.y", 1, b"{}", &[("in", a)], &[]));
        assert_ne!(base, node_key("k.x", 2, b"{}", &[("in", a)], &[]));
        assert_ne!(base, node_key("k.x", 1, b"{\"a\":1}", &[("in", a)], &[]));
        assert_ne!(
            base,
            node_key("k.x", 1, b"{}", &[("in", hash_bytes(b"b"))], &[])
        );
        assert_ne!(base, node_key("k.x", 1, b"{}", &[("in2", a)], &[]));
        assert_ne!(base, node_key("k.x", 1, b"{}", &[("in", a)], &[("f", a)]));
        // Length prefixes: moving bytes between fields changes the key.
        assert_ne!(
            node_key("ab", 1, b"c", &[], &[]),
            node_key("a", 1, b"bc", &[], &[])
        );
    }

    #[test]
    fn golden() {
        // Pinned across machines and releases; a change here invalidates every user's cache.
        let k = node_key(
            "image.load",
            1,
            b"{\"path\":\"a.png\"}",
            &[],
            &[("a.png", hash_bytes(b"png"))],
        );
        assert_eq!(
            k.to_hex(),
            "f96b2d487f1e0f1710181c2308227f5698af26ad4b1d77909b4487eff9b841af"
        );
    }
}
