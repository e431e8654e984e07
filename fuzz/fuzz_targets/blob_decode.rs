//! Blob decoders, owned and in place, on mutated bytes whose CRC is fixed
//! afterwards so that the parser behind the CRC gate is reached. They must
//! agree, never panic, and an accepted scenario must evaluate without a NaN
//! passing as feasible.
#![no_main]

use libfuzzer_sys::fuzz_target;
use scarab_core::blob::{self, BlobError, Capacity};
use scarab_core::cost::{AnyCost, CostKind, CostModel};
use scarab_core::path::Path;

fuzz_target!(|data: &[u8]| {
    let mut b = data.to_vec();
    if b.len() >= 4 {
        let n = b.len() - 4;
        let c = blob::crc32c(&b[..n]);
        b[n..].copy_from_slice(&c.to_le_bytes());
    }
    let mut posts = vec![0u16; 1 << 16];
    let owned = blob::decode(&b, &mut posts);
    let mut buf = b.clone();
    let inplace = blob::decode_in_place(&mut buf);
    match (&owned, &inplace) {
        (Ok((h, _)), Ok((h2, _))) => assert_eq!(h, h2),
        (Err(BlobError::Invalid(_)), Ok(_)) => {}
        (Err(BlobError::CapacityExceeded { what: Capacity::Posts }), _) => {}
        (Err(x), Err(y)) => assert_eq!(x, y),
        (x, y) => panic!("owned {x:?}, in place {y:?}"),
    }
    if let Ok((h, sc)) = owned {
        // The straight line and a zig-zag, in every cost model.
        let p = sc.params();
        let n = sc.waypoints();
        for zig in [0.0f32, 50.0] {
            let mut path = Path::<f32>::new();
            path.fill(&sc, n, |i| {
                let t = (i + 1) as f32 / (n + 1) as f32;
                let side = if i % 2 == 0 { zig } else { -zig };
                (
                    p.start.x + (p.goal.x - p.start.x) * t + side,
                    p.start.y + (p.goal.y - p.start.y) * t,
                    p.start.z_agl,
                )
            });
            for kind in [CostKind::Paper, CostKind::Weighted, CostKind::Spso] {
                let mut c = AnyCost::<f32>::with_weights(kind, &sc, 8, &h.weights);
                let e = c.evaluate(&sc, &path);
                assert!(!(e.fitness.is_feasible() && e.fitness.cost.is_nan()));
                assert!(
                    e.violations.as_array().iter().all(|v| !(*v < 0.0)),
                    "{kind:?} {:?}",
                    e.violations
                );
            }
        }
    }
});
