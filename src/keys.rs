//! The keys that let a participant in (docs/api.md, Keys): how they are
//! made, how they are stored, and how a given one is checked.
//!
//! - A session key is 256 bits from the operating system's random source,
//!   URL-safe base64; only its SHA-256 digest is stored.
//! - A scenario keeps a secret of 256 bits from the same source. Its join
//!   key is the HMAC-SHA-256 of the key's generation under that secret, so
//!   that the operator can be shown the current one again while the store
//!   holds only its digest; replacing it moves the generation on.
//! - A participant id is published as the HMAC-SHA-256 of it under a key
//!   derived from the same secret.
//! - The operator's token is compared through the digests of both sides
//!   in constant time, so neither its length nor its first wrong byte shows
//!   in the time an answer takes.

use base64::engine::general_purpose::URL_SAFE_NO_PAD;
use base64::Engine;
use hmac::{Hmac, Mac};
use rand::rngs::OsRng;
use rand::RngCore;
use sha2::{Digest, Sha256};
use subtle::ConstantTimeEq;

type HmacSha256 = Hmac<Sha256>;

/// Bytes of randomness in a key and in a scenario's secret.
const KEY_BYTES: usize = 32;

/// A key as given to its holder, with the digest the store keeps of it.
#[derive(Clone)]
pub struct IssuedKey {
    /// What the holder sends as `Authorization: Bearer <key>`.
    pub key: String,
    /// The hex SHA-256 of the key: what the store keeps.
    pub digest: String,
}

impl std::fmt::Debug for IssuedKey {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        // The key itself never goes into a log line.
        write!(f, "IssuedKey({})", self.digest)
    }
}

impl IssuedKey {
    /// A new random key.
    pub fn random() -> Self {
        let mut bytes = [0u8; KEY_BYTES];
        OsRng.fill_bytes(&mut bytes);
        Self::of(URL_SAFE_NO_PAD.encode(bytes))
    }

    fn of(key: String) -> Self {
        let digest = digest(&key);
        IssuedKey { key, digest }
    }
}

/// The hex SHA-256 of a key: how a given key is looked up.
pub fn digest(key: &str) -> String {
    hex(&Sha256::digest(key.as_bytes()))
}

/// A new scenario secret, hex.
pub fn new_secret() -> String {
    let mut bytes = [0u8; KEY_BYTES];
    OsRng.fill_bytes(&mut bytes);
    hex(&bytes)
}

fn mac(secret: &str, message: &[u8]) -> [u8; 32] {
    let mut mac =
        HmacSha256::new_from_slice(secret.as_bytes()).expect("HMAC takes a key of any length");
    mac.update(message);
    mac.finalize().into_bytes().into()
}

/// The seed of block `block`'s order of conditions in a scenario with
/// `secret`: drawn anew for each block, the same on every process.
pub fn block_seed(secret: &str, block: u64) -> [u8; 32] {
    mac(secret, format!("condition-block/{block}").as_bytes())
}

/// The join key of generation `generation` of a scenario with `secret`.
pub fn join_key(secret: &str, generation: i64) -> IssuedKey {
    let bytes = mac(secret, format!("join-key/{generation}").as_bytes());
    IssuedKey::of(URL_SAFE_NO_PAD.encode(bytes))
}

/// The published form of a participant id in a scenario with `secret`:
/// stable within the scenario, meaningless outside it.
pub fn pseudonym(secret: &str, participant: &str) -> String {
    let key = hex(&mac(secret, b"participants"));
    hex(&mac(&key, participant.as_bytes()))
}

/// Whether `given` is the operator's token `expected`, in constant time.
pub fn is_token(given: &str, expected: &str) -> bool {
    let (given, expected) = (
        Sha256::digest(given.as_bytes()),
        Sha256::digest(expected.as_bytes()),
    );
    given.ct_eq(&expected).into()
}

fn hex(bytes: &[u8]) -> String {
    use std::fmt::Write;
    bytes.iter().fold(String::with_capacity(64), |mut out, b| {
        let _ = write!(out, "{b:02x}");
        out
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn random_keys_carry_256_bits_and_are_stored_as_their_digest() {
        let (a, b) = (IssuedKey::random(), IssuedKey::random());
        assert_ne!(a.key, b.key);
        assert_eq!(URL_SAFE_NO_PAD.decode(&a.key).unwrap().len(), 32);
        assert!(a
            .key
            .bytes()
            .all(|c| c.is_ascii_alphanumeric() || c == b'-' || c == b'_'));
        assert_eq!(a.digest, digest(&a.key));
        assert_eq!(a.digest.len(), 64);
        assert!(!format!("{a:?}").contains(&a.key));
    }

    #[test]
    fn digests_are_sha256() {
        // SHA-256("abc"), FIPS 180-2's example.
        assert_eq!(
            digest("abc"),
            "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad"
        );
    }

    #[test]
    fn join_keys_follow_their_generation() {
        let secret = new_secret();
        assert_eq!(join_key(&secret, 0).key, join_key(&secret, 0).key);
        assert_ne!(join_key(&secret, 0).key, join_key(&secret, 1).key);
        assert_ne!(join_key(&secret, 0).key, join_key(&new_secret(), 0).key);
        assert_eq!(
            URL_SAFE_NO_PAD
                .decode(join_key(&secret, 3).key)
                .unwrap()
                .len(),
            32
        );
    }

    #[test]
    fn pseudonyms_are_stable_per_scenario() {
        let (one, other) = (new_secret(), new_secret());
        assert_eq!(pseudonym(&one, "p1"), pseudonym(&one, "p1"));
        assert_ne!(pseudonym(&one, "p1"), pseudonym(&one, "p2"));
        assert_ne!(pseudonym(&one, "p1"), pseudonym(&other, "p1"));
        assert_eq!(pseudonym(&one, "p1").len(), 64);
    }

    #[test]
    fn tokens_compare_whole() {
        assert!(is_token("s3cret", "s3cret"));
        assert!(!is_token("s3cre", "s3cret"));
        assert!(!is_token("s3creT", "s3cret"));
        assert!(!is_token("", "s3cret"));
    }
}
