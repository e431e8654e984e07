//! The scenario blob: round trip, each typed error, and 100,000 random and
//! mutated blobs that the decoder must refuse or accept without panicking.

mod common;

use scarab_core::blob::{self, BlobError, BlobHeader, Capacity};
use scarab_core::cost::CostKind;
use scarab_core::encoding::Encoding;
use scarab_core::rng::Rng;
use scarab_core::scenario::ScenarioError;
use scarab_core::threat::Threat;

fn header() -> BlobHeader {
    let mut threats = heapless::Vec::new();
    threats
        .push(Threat::standing(450.0, 300.0, 100.0, 60.0, 300.0))
        .unwrap();
    BlobHeader {
        name: heapless::String::try_from("unit").unwrap(),
        spec: common::spec(100.0),
        params: common::params(3),
        threats,
        georef: None,
        cost: CostKind::Paper,
        encoding: Encoding::Spherical,
        weights: Default::default(),
    }
}

fn encoded(h: &BlobHeader) -> Vec<u8> {
    let posts = common::ridge(4, 30);
    let mut out = vec![0u8; blob::encoded_len_bound(10, 10)];
    let n = blob::encode(h, &posts, &mut out).unwrap();
    out.truncate(n);
    out
}

#[test]
fn round_trip_keeps_every_field_and_post() {
    let h = header();
    let b = encoded(&h);
    let info = blob::peek(&b).unwrap();
    assert_eq!(
        (info.nx, info.ny, info.threats, info.waypoints, info.len),
        (10, 10, 1, 3, b.len())
    );
    let mut posts = [0u16; 100];
    let (back, sc) = blob::decode(&b, &mut posts).unwrap();
    assert_eq!(back, h);
    assert_eq!(sc.threats().len(), 1);
    assert_eq!(sc.terrain().posts(), Some(&common::ridge(4, 30)[..]));
}

#[test]
fn each_fault_gets_its_error() {
    let b = encoded(&header());
    let mut posts = [0u16; 100];
    assert_eq!(
        blob::decode(&b[..10], &mut posts).unwrap_err(),
        BlobError::Truncated
    );
    assert_eq!(
        blob::decode(&b[..b.len() - 1], &mut posts).unwrap_err(),
        BlobError::Truncated
    );
    let mut long = b.clone();
    long.push(0);
    assert_eq!(
        blob::decode(&long, &mut posts).unwrap_err(),
        BlobError::TrailingBytes
    );
    let mut m = b.clone();
    m[0] = b'X';
    assert_eq!(
        blob::decode(&m, &mut posts).unwrap_err(),
        BlobError::BadMagic
    );
    let mut m = b.clone();
    m[4] = 9;
    assert_eq!(
        blob::decode(&m, &mut posts).unwrap_err(),
        BlobError::UnknownVersion(9)
    );
    let mut m = b.clone();
    m[5] = 7;
    assert_eq!(
        blob::decode(&m, &mut posts).unwrap_err(),
        BlobError::UnknownKind(7)
    );
    let mut m = b.clone();
    let mid = m.len() / 2;
    m[mid] ^= 0x40;
    assert_eq!(blob::decode(&m, &mut posts).unwrap_err(), BlobError::BadCrc);
    let mut small = [0u16; 99];
    assert_eq!(
        blob::decode(&b, &mut small).unwrap_err(),
        BlobError::CapacityExceeded {
            what: Capacity::Posts
        }
    );
    // Byte-wise fine, but the start is underground.
    let mut h = header();
    h.params.start.z_agl = -3.0;
    let bad = encoded(&h);
    assert_eq!(
        blob::decode(&bad, &mut posts).unwrap_err(),
        BlobError::Invalid(ScenarioError::StartUnderground)
    );
    // And inside a threat.
    let mut h = header();
    h.threats[0] = Threat::standing(0.0, 0.0, 100.0, 60.0, 300.0);
    assert_eq!(
        blob::decode(&encoded(&h), &mut posts).unwrap_err(),
        BlobError::Invalid(ScenarioError::StartInThreat(0))
    );
    // An output buffer that is too small.
    let mut tiny = [0u8; 40];
    assert_eq!(
        blob::encode(&header(), &common::flat(), &mut tiny).unwrap_err(),
        BlobError::BufferTooSmall
    );
}

#[test]
fn a_hundred_thousand_random_and_mutated_blobs_never_panic() {
    let good = encoded(&header());
    let mut rng = Rng::new(2026);
    let mut posts = [0u16; 100];
    let mut accepted = 0;
    for i in 0..100_000u32 {
        let mut b = if i % 4 == 0 {
            // Random bytes, sometimes with a valid prefix so deeper checks run.
            let n = rng.below(good.len() + 64);
            let mut v: Vec<u8> = (0..n).map(|_| rng.next_u64() as u8).collect();
            if i % 8 == 0 && n >= 8 {
                v[..8].copy_from_slice(&good[..8]);
            }
            v
        } else {
            good.clone()
        };
        if i % 4 != 0 {
            // Flip, overwrite, cut or extend.
            match rng.below(4) {
                0 => {
                    let k = rng.below(b.len());
                    b[k] ^= 1 << rng.below(8);
                }
                1 => {
                    for _ in 0..1 + rng.below(8) {
                        let k = rng.below(b.len());
                        b[k] = rng.next_u64() as u8;
                    }
                }
                2 => b.truncate(rng.below(b.len())),
                _ => b.extend((0..1 + rng.below(16)).map(|_| rng.next_u64() as u8)),
            }
        }
        if blob::decode(&b, &mut posts).is_ok() {
            accepted += 1;
        }
        // A single flipped bit is always caught (CRC-32C detects every 1-bit error).
        if i % 4 != 0 && b.len() == good.len() && b != good {
            let diff = b.iter().zip(&good).filter(|(x, y)| x != y).count();
            if diff == 1 {
                assert!(blob::decode(&b, &mut posts).is_err());
            }
        }
    }
    // Random overwrites can restore the original byte; nothing else gets through.
    assert!(accepted < 1000, "{accepted} corrupted blobs accepted");
}

/// Rewrites the CRC of `b` so that a mutation reaches the parser behind it.
fn fix_crc(b: &mut [u8]) {
    if b.len() >= 4 {
        let n = b.len() - 4;
        let c = blob::crc32c(&b[..n]);
        b[n..].copy_from_slice(&c.to_le_bytes());
    }
}

/// Mutations with the CRC fixed afterwards, so that they get past the CRC
/// gate and into the length checks, postcard and scenario validation; the
/// owned and in-place decoders must agree on every one.
#[test]
fn a_hundred_thousand_mutated_blobs_with_valid_crcs_never_panic() {
    let good = encoded(&header());
    let mut rng = Rng::new(9);
    let mut posts = [0u16; 100];
    let (mut accepted, mut past_crc) = (0, 0);
    for _ in 0..100_000u32 {
        let mut b = good.clone();
        for _ in 0..1 + rng.below(4) {
            match rng.below(5) {
                0 => {
                    let k = rng.below(b.len());
                    b[k] ^= 1 << rng.below(8);
                }
                1 => {
                    // Inside the fixed part and the header, where the parser is.
                    let k = rng.below(b.len().min(200));
                    b[k] = rng.next_u64() as u8;
                }
                2 if b.len() >= 28 => {
                    let k = 8 + 4 * rng.below(5);
                    let v = [
                        0u32,
                        1,
                        2,
                        0xFFFF,
                        0x7FFF_FFFF,
                        0xFFFF_FFFF,
                        rng.next_u64() as u32,
                    ];
                    b[k..k + 4].copy_from_slice(&v[rng.below(v.len())].to_le_bytes());
                }
                3 => b.truncate(rng.below(b.len()).max(1)),
                _ => b.extend((0..1 + rng.below(16)).map(|_| rng.next_u64() as u8)),
            }
        }
        fix_crc(&mut b);
        let owned = blob::decode(&b, &mut posts);
        if !matches!(owned, Err(BlobError::BadCrc | BlobError::Truncated)) {
            past_crc += 1;
        }
        let mut buf = b.clone();
        let inplace = blob::decode_in_place(&mut buf);
        match (&owned, &inplace) {
            (Ok((h, _)), Ok((h2, _))) => assert_eq!(h, h2),
            // The in-place decoder does not validate the scenario (no terrain yet).
            (Err(BlobError::Invalid(_)), Ok(_)) => {}
            (
                Err(BlobError::CapacityExceeded {
                    what: Capacity::Posts,
                }),
                _,
            ) => {}
            (Err(a), Err(b)) => assert_eq!(a, b),
            (a, b) => panic!("owned {a:?} but in place {b:?}"),
        }
        if owned.is_ok() {
            accepted += 1;
        }
    }
    assert!(
        past_crc > 50_000,
        "only {past_crc} mutations reached the parser"
    );
    assert!(
        accepted > 0,
        "some harmless mutations (posts, names) decode"
    );
}

/// Lengths that wrap a 32-bit sum: posts of 0xFFFF_FFFE bytes with a small
/// header made a 169-byte blob pass the length check on the board.
#[test]
fn declared_lengths_cannot_wrap() {
    let good = encoded(&header());
    let mut b = good[..169].to_vec();
    b[8..12].copy_from_slice(&0x7FFF_FFFFu32.to_le_bytes());
    b[12..16].copy_from_slice(&1u32.to_le_bytes());
    b[24..28].copy_from_slice(&0xFFFF_FFFEu32.to_le_bytes());
    // 28 + 139 + 0xFFFF_FFFE + 4 is 169 modulo 2^32.
    b[20..24].copy_from_slice(&139u32.to_le_bytes());
    fix_crc(&mut b);
    assert_eq!(blob::peek(&b).unwrap_err(), BlobError::Truncated);
    let mut buf = b.clone();
    assert_eq!(
        blob::decode_in_place(&mut buf).unwrap_err(),
        BlobError::Truncated
    );
}

/// A posts length that `2 nx ny` matches only modulo 2^64: (2^32 - 1) x
/// (2^31 + 1) posts of two bytes wrap to 0xFFFF_FFFE. A wrapping product
/// let it past the length check (and panicked with overflow checks on).
#[test]
fn a_posts_length_matched_only_by_a_wrapped_product_is_refused() {
    let mut b = encoded(&header());
    b[8..12].copy_from_slice(&0xFFFF_FFFFu32.to_le_bytes());
    b[12..16].copy_from_slice(&0x8000_0001u32.to_le_bytes());
    b[24..28].copy_from_slice(&0xFFFF_FFFEu32.to_le_bytes());
    fix_crc(&mut b);
    assert_eq!(blob::peek(&b).unwrap_err(), BlobError::BadLength);
    let mut buf = b.clone();
    assert_eq!(
        blob::decode_in_place(&mut buf).unwrap_err(),
        BlobError::BadLength
    );
}

/// postcard accepts over-long varints; the blob refuses them, so a scenario
/// has exactly one encoding.
#[test]
fn non_canonical_headers_are_refused() {
    let good = encoded(&header());
    // The header starts with the name's length, 4 ("unit"): as 0x84 0x00.
    assert_eq!(good[28], 4);
    let mut b = good[..28].to_vec();
    b.extend_from_slice(&[0x84, 0x00]);
    b.extend_from_slice(&good[29..]);
    let hlen = u32::from_le_bytes(b[20..24].try_into().unwrap()) + 1;
    b[20..24].copy_from_slice(&hlen.to_le_bytes());
    fix_crc(&mut b);
    let mut posts = [0u16; 100];
    assert_eq!(
        blob::decode(&b, &mut posts).unwrap_err(),
        BlobError::NonCanonical
    );
    assert!(blob::decode(&good, &mut posts).is_ok());
}
