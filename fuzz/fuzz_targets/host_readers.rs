//! The host library's readers fed arbitrary bytes, the first byte picking
//! which: a GeoTIFF, an ESRI ASCII grid, a zones GeoJSON, a field GeoJSON
//! (placed on a small grid), a plan record (JSON, then through the export's
//! safety gate and, if it passes, written as a mission), or a scenario file
//! (TOML, over a small ASCII grid beside it). Each must answer with a value
//! or an error: no panic, no hang, no allocation past its bounds.
#![no_main]

use std::io::Cursor;
use std::path::PathBuf;
use std::sync::OnceLock;

use libfuzzer_sys::fuzz_target;
use scarab_core::geo::{Crs, Georef};
use scarab_core::terrain::{GridSpec, Terrain};
use scarab_host::io::dem::{asc, geotiff};
use scarab_host::io::field::{self, FieldCrs};
use scarab_host::io::zones;
use scarab_host::mission::{self, MissionOptions, gate};
use scarab_host::record::PlanRecord;
use scarab_host::scenario::file as scenario_file;

/// A folder with a small DEM a fuzzed scenario file can name (`d.asc`).
fn dir() -> &'static PathBuf {
    static DIR: OnceLock<PathBuf> = OnceLock::new();
    DIR.get_or_init(|| {
        let d = std::env::temp_dir().join(format!("scarab-fuzz-readers-{}", std::process::id()));
        std::fs::create_dir_all(&d).unwrap();
        let mut asc = String::from(
            "ncols 16\nnrows 16\nxllcorner 566900\nyllcorner 8839400\ncellsize 10\nNODATA_value -9999\n",
        );
        for r in 0..16 {
            let row: Vec<String> = (0..16).map(|c| format!("{}", 100 + r * 3 + c)).collect();
            asc.push_str(&row.join(" "));
            asc.push('\n');
        }
        std::fs::write(d.join("d.asc"), asc).unwrap();
        d
    })
}

fuzz_target!(|data: &[u8]| {
    let Some((&k, rest)) = data.split_first() else {
        return;
    };
    let text = std::str::from_utf8(rest).ok();
    match k % 6 {
        0 => {
            let _ = geotiff::read(Cursor::new(rest), "fuzz.tif");
        }
        1 => {
            let _ = asc::read(rest, "fuzz.asc");
        }
        2 => {
            if let Some(t) = text {
                let _ = zones::parse(t, "fuzz.geojson");
            }
        }
        3 => {
            let Some(t) = text else { return };
            let spec = GridSpec {
                nx: 8,
                ny: 8,
                x0: 0.0,
                y0: 0.0,
                dx: 10.0,
                dy: 10.0,
                scale: 0.1,
                offset: 0.0,
                excess: 0.0,
            };
            let posts = [1000u16; 64];
            let Ok(terrain) = Terrain::new(spec, &posts) else {
                return;
            };
            let g = Georef {
                crs: Crs::Utm {
                    zone: 48,
                    south: true,
                },
                e0: 566_900.0,
                ex: 1.0,
                n0: 8_839_400.0,
                ny: 1.0,
            };
            let _ = field::parse(t, "fuzz.geojson", &g, None, &terrain, FieldCrs::Auto);
        }
        4 => {
            let Ok(r) = serde_json::from_slice::<PlanRecord>(rest) else {
                return;
            };
            if let Ok(c) = gate::check(r, false) {
                let _ = mission::qgc_plan(&c, MissionOptions::default());
            }
        }
        _ => {
            let Some(t) = text else { return };
            let f = dir().join("s.toml");
            if std::fs::write(&f, t).is_ok() {
                let _ = scenario_file::load(&f);
            }
        }
    }
});
