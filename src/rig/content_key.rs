//! The key faplay's caches name their files by (automatic feature points, hidden backs).

/// FNV-1a (64 bit) over `chunks` in order, as if they were one byte string. Not
/// cryptographic: a cache keyed by it checks what it reads back where a collision would hurt.
pub(super) fn content_key<'a>(chunks: impl IntoIterator<Item = &'a [u8]>) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for &b in chunks.into_iter().flatten() {
        h ^= b as u64;
        h = h.wrapping_mul(0x0100_0000_01b3);
    }
    h
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_cache_key_follows_the_content() {
        assert_ne!(
            content_key([&b"v 0 0 0"[..]]),
            content_key([&b"v 0 0 1"[..]])
        );
    }

    #[test]
    fn fnv1a_of_the_bytes_whatever_the_chunks() {
        // FNV-1a's published test vectors (Fowler, Noll, Vo): "" and "a".
        assert_eq!(content_key([]), 0xcbf2_9ce4_8422_2325);
        assert_eq!(content_key([&b"a"[..]]), 0xaf63_dc4c_8601_ec8c);
        assert_eq!(content_key([&b"fo"[..], b"o"]), content_key([&b"foo"[..]]));
    }
}
