//! The PCD reader and writer against other implementations: PCL's own test files, and the
//! `pcd-rs` crate (an independent reader and writer with its own LZF codec) in all three
//! encodings, with extra fields of several types and sizes around x, y, z and NaN points.

use pcd_rs::{DataKind, DynReader, DynRecord, DynWriter, Field, Schema, ValueKind, WriterInit};
use pointpath::io::pcd::{self, Cloud, Encoding};
use std::path::Path;

fn data(name: &str) -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data/pcl")
        .join(name)
}

#[test]
fn pcl_test_files_read_as_pcl_wrote_them() {
    let c = pcd::read(&data("v07_organized.pcd")).unwrap();
    assert_eq!((c.width, c.height), (2, 2));
    assert_eq!(
        c.points,
        vec![
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [0.0, 1.0, 0.0],
            [1.0, 1.0, 0.0]
        ]
    );
    // Normals and a COUNT 2 field after x, y, z.
    let c = pcd::read(&data("v07_multi_count.pcd")).unwrap();
    assert_eq!((c.width, c.height), (2, 1));
    assert_eq!(c.points, vec![[0.0, 0.0, 0.0], [1.0, 1.0, 1.0]]);
}

/// A 7×5 organized cloud: a tilted plane with a hole of NaN points.
fn points() -> Vec<[f32; 3]> {
    (0..35)
        .map(|i| {
            let (u, v) = ((i % 7) as f32, (i / 7) as f32);
            if (2..4).contains(&(i % 7)) && (1..3).contains(&(i / 7)) {
                [f32::NAN; 3]
            } else {
                [
                    u * 0.01 - 0.03,
                    v * 0.012 - 0.02,
                    1.0 + u * 0.003 + v * 0.001,
                ]
            }
        })
        .collect()
}

fn same(a: &[[f32; 3]], b: &[[f32; 3]]) -> bool {
    a.len() == b.len()
        && a.iter().zip(b).all(|(p, q)| {
            p.iter()
                .zip(q)
                .all(|(x, y)| (x.is_nan() && y.is_nan()) || x == y)
        })
}

#[test]
fn clouds_written_by_pcd_rs_read_the_same_in_every_encoding() {
    let tmp = tempfile::tempdir().unwrap();
    let pts = points();
    // An intensity byte before x, an F8 field between y and z, a COUNT 3 field after: the reader
    // must find x, y, z by name and stride over the rest.
    let schema: Schema = vec![
        ("intensity", ValueKind::U8, 1),
        ("x", ValueKind::F32, 1),
        ("y", ValueKind::F32, 1),
        ("t", ValueKind::F64, 1),
        ("z", ValueKind::F32, 1),
        ("rgb3", ValueKind::U16, 3),
    ]
    .into_iter()
    .collect();
    for (kind, name) in [
        (DataKind::Ascii, "ascii"),
        (DataKind::Binary, "binary"),
        (DataKind::BinaryCompressed, "binary_compressed"),
    ] {
        let p = tmp.path().join(format!("{name}.pcd"));
        let mut w: DynWriter<_> = WriterInit {
            width: 7,
            height: 5,
            viewpoint: Default::default(),
            data_kind: kind,
            schema: Some(schema.clone()),
            version: None,
        }
        .create(&p)
        .unwrap();
        for (i, q) in pts.iter().enumerate() {
            w.push(&DynRecord(vec![
                Field::U8(vec![(i * 7) as u8]),
                Field::F32(vec![q[0]]),
                Field::F32(vec![q[1]]),
                Field::F64(vec![i as f64 * 0.5]),
                Field::F32(vec![q[2]]),
                Field::U16(vec![i as u16, 2, 3]),
            ]))
            .unwrap();
        }
        w.finish().unwrap();
        let c = pcd::read(&p).unwrap_or_else(|e| panic!("{name}: {e}"));
        assert_eq!((c.width, c.height), (7, 5), "{name}");
        assert!(same(&c.points, &pts), "{name}: points differ");
    }
}

#[test]
fn clouds_written_here_read_the_same_in_pcd_rs() {
    let tmp = tempfile::tempdir().unwrap();
    let pts = points();
    let cloud = Cloud {
        width: 7,
        height: 5,
        points: pts.clone(),
    };
    for enc in [
        Encoding::Ascii,
        Encoding::Binary,
        Encoding::BinaryCompressed,
    ] {
        let p = tmp.path().join("c.pcd");
        pcd::write(&p, &cloud, enc).unwrap();
        let r = DynReader::open(&p).unwrap_or_else(|e| panic!("{enc:?}: {e}"));
        let got: Vec<[f32; 3]> = r.map(|rec| rec.unwrap().to_xyz::<f32>().unwrap()).collect();
        assert!(same(&got, &pts), "{enc:?}: pcd-rs reads other points");
        // And back through our reader.
        assert!(same(&pcd::read(&p).unwrap().points, &pts));
    }
}
