//! Real captures from tests/data/real (copied from the shared data, with provenance): every file is summarised by `pointpath info`.

use pointpath::cli::info;
use pointpath::io::{Input, InputOptions};
use std::path::PathBuf;

fn real() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/data/real")
}

#[test]
fn info_works_on_every_real_capture() {
    let root = real();
    assert!(root.exists(), "{} is missing", root.display());
    let mut seen = 0;
    for sub in ["pcl_box_on_carpet", "sr305_open_palm"] {
        let dir = root.join(sub);
        let unit = if sub == "sr305_open_palm" {
            Some(0.125)
        } else {
            None
        };
        let opts = InputOptions {
            intrinsics: None,
            depth_unit_mm: unit,
            ..InputOptions::default()
        };
        let text = info(&dir, opts.clone()).unwrap();
        assert!(
            text.contains("png folder") && text.contains("640×480"),
            "{text}"
        );
        for e in std::fs::read_dir(&dir).unwrap() {
            let p = e.unwrap().path();
            let text = info(&p, opts.clone()).unwrap();
            if p.extension().is_some_and(|x| x == "png") {
                assert!(text.contains("640×480"), "{text}");
                seen += 1;
            } else {
                assert!(text.contains("not a depth input"), "{text}");
            }
        }
    }
    assert_eq!(seen, 12);
}

#[test]
fn real_depth_ranges_match_the_provenance() {
    let opts = InputOptions {
        intrinsics: Some([525.0, 525.0, 319.5, 239.5]),
        depth_unit_mm: None,
        ..InputOptions::default()
    };
    let i = Input::open(&real().join("pcl_box_on_carpet"), opts).unwrap();
    assert_eq!(i.len(), 3);
    let f = i.load(0).unwrap();
    let (lo, hi) = f.depth_range().unwrap();
    assert!(lo > 600 && lo < 750 && hi > 1600 && hi < 1800, "{lo}..{hi}");
    assert!((f.valid_share() - 0.88).abs() < 0.03);
    // SR305: 0.125 mm units, capture limited to 1.5 m.
    let i = Input::open(
        &real().join("sr305_open_palm"),
        InputOptions {
            intrinsics: None,
            depth_unit_mm: Some(0.125),
            ..InputOptions::default()
        },
    )
    .unwrap();
    assert_eq!(i.len(), 8);
    let (_, hi) = i.load(0).unwrap().depth_range().unwrap();
    assert!(hi <= 1600, "{hi}");
}
