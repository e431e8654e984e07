//! Encode then decode: any header the encoder takes comes back equal from
//! both decoders (owned when the scenario is valid, in place always), and
//! the posts come back bit for bit.
#![no_main]

use arbitrary::Arbitrary;
use libfuzzer_sys::fuzz_target;
use scarab_core::blob::{self, BlobHeader};
use scarab_core::cost::{CostKind, Weights};
use scarab_core::encoding::Encoding;
use scarab_core::scenario::{Dynamics, Limits, Params, Point};
use scarab_core::terrain::{GridSpec, Lookup};
use scarab_core::threat::Threat;

#[derive(Arbitrary, Debug)]
struct Input {
    name: String,
    nx: u8,
    ny: u8,
    f: [f32; 24],
    posts: Vec<u16>,
    waypoints: u8,
    threats: u8,
    kind: u8,
}

fuzz_target!(|i: Input| {
    let (nx, ny) = (2 + i.nx as u32 % 16, 2 + i.ny as u32 % 16);
    let n = (nx * ny) as usize;
    let mut posts: Vec<u16> = i.posts.iter().copied().take(n).collect();
    posts.resize(n, 7);
    let f = i.f;
    let mut name = heapless::String::new();
    for c in i.name.chars().take(32) {
        if name.push(c).is_err() {
            break;
        }
    }
    let mut threats = heapless::Vec::new();
    for k in 0..(i.threats % 5) as usize {
        let _ = threats.push(Threat {
            x: f[k],
            y: f[k + 1],
            z: f[k + 2],
            radius: f[k + 3],
            half_height: f[k + 4],
            exponent: f[k + 5],
        });
    }
    let h = BlobHeader {
        name,
        spec: GridSpec {
            nx,
            ny,
            x0: f[0],
            y0: f[1],
            dx: f[2],
            dy: f[3],
            scale: f[4],
            offset: f[5],
            excess: f[6],
        },
        params: Params {
            start: Point { x: f[7], y: f[8], z_agl: f[9] },
            goal: Point { x: f[10], y: f[11], z_agl: f[12] },
            waypoints: i.waypoints % 17,
            limits: Limits {
                z_min: f[13],
                z_max: f[14],
                turn_max: f[15],
                climb_max: f[16],
                leg_min: f[17],
                length_max: f[18],
            },
            dynamics: Dynamics::PAPER,
            lookup: if i.kind & 1 == 0 { Lookup::Bilinear } else { Lookup::Nearest },
        },
        threats,
        georef: None,
        cost: [CostKind::Paper, CostKind::Weighted, CostKind::Spso][(i.kind as usize >> 1) % 3],
        encoding: if i.kind & 8 == 0 { Encoding::Spherical } else { Encoding::Cartesian },
        weights: Weights { alpha1: f[19], alpha2: f[20], w: [f[21], f[22], f[23], 0.1] },
    };
    let mut out = vec![0u8; blob::encoded_len_bound(nx, ny)];
    let Ok(len) = blob::encode(&h, &posts, &mut out) else {
        return;
    };
    out.truncate(len);
    let mut buf = out.clone();
    match blob::decode_in_place(&mut buf) {
        Ok((back, range)) => {
            // NaN fields compare unequal: compare the canonical bytes instead.
            let mut a = [0u8; 4096];
            let mut b = [0u8; 4096];
            assert_eq!(
                postcard_bytes(&h, &mut a),
                postcard_bytes(&back, &mut b)
            );
            let got: Vec<u16> = buf[range]
                .chunks_exact(2)
                .map(|c| u16::from_ne_bytes([c[0], c[1]]))
                .collect();
            assert_eq!(got, posts);
        }
        // Only what validation refuses (weights) may fail.
        Err(e) => assert!(matches!(e, blob::BlobError::Invalid(_) | blob::BlobError::Malformed), "{e:?}"),
    }
    let mut p2 = vec![0u16; n];
    if let Ok((back, _)) = blob::decode(&out, &mut p2) {
        assert_eq!(back, h);
        assert_eq!(p2, posts);
    }
});

fn postcard_bytes<'a>(h: &BlobHeader, out: &'a mut [u8]) -> &'a [u8] {
    postcard::to_slice(h, out).expect("a header fits 4096 bytes")
}
