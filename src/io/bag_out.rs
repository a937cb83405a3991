//! `pointpath convert … OUT.bag`: a recording as a ROS 1 bag (format 2.0, the one `rosbag
//! record` writes), laid out as the Azure Kinect ROS driver records: `/depth/image_raw`
//! (`sensor_msgs/Image` 16UC1), `/depth/camera_info`, `/body_tracking_data`
//! (`visualization_msgs/MarkerArray`). The `rosbag` crate only reads, so the records are
//! written here, following the format's specification (wiki.ros.org/Bags/Format/2.0):
//! the version line; the bag header record padded to 4096 bytes (rewritten at the end with
//! the index position and the counts); uncompressed chunks of connection and message records,
//! each followed by its index records; then every connection record and one chunk-info record
//! per chunk. Messages are serialized with `serde_rosmsg`; the connections carry ROS's own
//! message definitions and MD5 sums (the tests check them against the `rosbags` package). The
//! file is written to `OUT.bag.partial` and renamed when complete.

use super::ros_msg::*;
use super::IoError;
use crate::frame::{Frame, Intrinsics};
use std::collections::BTreeMap;
use std::io::{Seek, SeekFrom, Write};
use std::path::{Path, PathBuf};

const VERSION: &[u8] = b"#ROSBAG V2.0\n";
const HEADER_LEN: u64 = 4096;
const CHUNK_BYTES: usize = 768 * 1024;

const SEP: &str =
    "================================================================================\n";
const HEADER1: &str = "MSG: std_msgs/Header\nuint32 seq\ntime stamp\nstring frame_id\n";

/// (type, MD5 sum, full definition) of each message type written.
fn types() -> [(&'static str, &'static str, String); 3] {
    [
        (
            "sensor_msgs/Image",
            "060021388200f6f0f447d0fcd9c64743",
            format!(
                "std_msgs/Header header\nuint32 height\nuint32 width\nstring encoding\nuint8 is_bigendian\nuint32 step\nuint8[] data\n{SEP}{HEADER1}"
            ),
        ),
        (
            "sensor_msgs/CameraInfo",
            "c9a58c1b0b154e0e6da7578cb991d214",
            format!(
                "std_msgs/Header header\nuint32 height\nuint32 width\nstring distortion_model\nfloat64[] D\nfloat64[9] K\nfloat64[9] R\nfloat64[12] P\nuint32 binning_x\nuint32 binning_y\nsensor_msgs/RegionOfInterest roi\n{SEP}{HEADER1}{SEP}MSG: sensor_msgs/RegionOfInterest\nuint32 x_offset\nuint32 y_offset\nuint32 height\nuint32 width\nbool do_rectify\n"
            ),
        ),
        (
            "visualization_msgs/MarkerArray",
            "d155b9ce5188fbaf89745847fd5882d7",
            format!(
                "visualization_msgs/Marker[] markers\n{SEP}MSG: visualization_msgs/Marker\nuint8 ARROW=0\nuint8 CUBE=1\nuint8 SPHERE=2\nuint8 CYLINDER=3\nuint8 LINE_STRIP=4\nuint8 LINE_LIST=5\nuint8 CUBE_LIST=6\nuint8 SPHERE_LIST=7\nuint8 POINTS=8\nuint8 TEXT_VIEW_FACING=9\nuint8 MESH_RESOURCE=10\nuint8 TRIANGLE_LIST=11\nuint8 ADD=0\nuint8 MODIFY=0\nuint8 DELETE=2\nuint8 DELETEALL=3\nstd_msgs/Header header\nstring ns\nint32 id\nint32 type\nint32 action\ngeometry_msgs/Pose pose\ngeometry_msgs/Vector3 scale\nstd_msgs/ColorRGBA color\nduration lifetime\nbool frame_locked\ngeometry_msgs/Point[] points\nstd_msgs/ColorRGBA[] colors\nstring text\nstring mesh_resource\nbool mesh_use_embedded_materials\n{SEP}{HEADER1}{SEP}MSG: geometry_msgs/Pose\ngeometry_msgs/Point position\ngeometry_msgs/Quaternion orientation\n{SEP}MSG: geometry_msgs/Point\nfloat64 x\nfloat64 y\nfloat64 z\n{SEP}MSG: geometry_msgs/Quaternion\nfloat64 x\nfloat64 y\nfloat64 z\nfloat64 w\n{SEP}MSG: geometry_msgs/Vector3\nfloat64 x\nfloat64 y\nfloat64 z\n{SEP}MSG: std_msgs/ColorRGBA\nfloat32 r\nfloat32 g\nfloat32 b\nfloat32 a\n"
            ),
        ),
    ]
}

const TOPICS: [(&str, usize); 3] = [
    ("/depth/image_raw", 0),
    ("/depth/camera_info", 1),
    ("/body_tracking_data", 2),
];

/// Fields `name=value`, each with its u32 length (a record's header, a connection's header).
fn fields(list: &[(&str, &[u8])]) -> Vec<u8> {
    let mut h = Vec::new();
    for (name, value) in list {
        h.extend_from_slice(&((name.len() + 1 + value.len()) as u32).to_le_bytes());
        h.extend_from_slice(name.as_bytes());
        h.push(b'=');
        h.extend_from_slice(value);
    }
    h
}

/// One record: its header fields, then the data, each with its u32 length.
fn record(list: &[(&str, &[u8])], data: &[u8]) -> Vec<u8> {
    let h = fields(list);
    let mut r = Vec::with_capacity(8 + h.len() + data.len());
    r.extend_from_slice(&(h.len() as u32).to_le_bytes());
    r.extend_from_slice(&h);
    r.extend_from_slice(&(data.len() as u32).to_le_bytes());
    r.extend_from_slice(data);
    r
}

/// A ROS time: seconds then nanoseconds, u32 each.
fn time(ns: u64) -> [u8; 8] {
    let mut t = [0u8; 8];
    t[..4].copy_from_slice(&((ns / 1_000_000_000) as u32).to_le_bytes());
    t[4..].copy_from_slice(&((ns % 1_000_000_000) as u32).to_le_bytes());
    t
}

/// The stamp of frame time `t_ms`: from a fixed epoch (ROS 1 times are unsigned seconds).
const EPOCH_NS: u64 = 1_700_000_000_000_000_000;

struct ChunkInfo {
    pos: u64,
    start: u64,
    end: u64,
    counts: BTreeMap<u32, u32>,
}

/// Writes frames as a ROS 1 bag.
pub struct BagWriter {
    f: Option<std::io::BufWriter<std::fs::File>>,
    partial: PathBuf,
    out: PathBuf,
    k: Intrinsics,
    pos: u64,
    chunk: Vec<u8>,
    in_chunk: BTreeMap<u32, Vec<(u64, u32)>>,
    chunks: Vec<ChunkInfo>,
    seq: u32,
}

impl BagWriter {
    pub fn create(out: &Path, k: Intrinsics) -> Result<BagWriter, IoError> {
        let mut partial = out.as_os_str().to_owned();
        partial.push(".partial");
        let partial = PathBuf::from(partial);
        let f = std::fs::File::create(&partial).map_err(|e| IoError::os(&partial, e))?;
        let mut w = BagWriter {
            f: Some(std::io::BufWriter::new(f)),
            partial,
            out: out.into(),
            k,
            pos: 0,
            chunk: Vec::new(),
            in_chunk: BTreeMap::new(),
            chunks: Vec::new(),
            seq: 0,
        };
        w.put(VERSION)?;
        let h = w.bag_header(0, 0, 0);
        w.put(&h)?;
        Ok(w)
    }

    fn put(&mut self, b: &[u8]) -> Result<(), IoError> {
        self.pos += b.len() as u64;
        self.f
            .as_mut()
            .expect("open until finish")
            .write_all(b)
            .map_err(|e| IoError::os(&self.partial, e))
    }

    /// The bag header record, padded with spaces to 4096 bytes.
    fn bag_header(&self, index_pos: u64, conns: u32, chunks: u32) -> Vec<u8> {
        let fields: [(&str, &[u8]); 4] = [
            ("op", &[0x03]),
            ("index_pos", &index_pos.to_le_bytes()),
            ("conn_count", &conns.to_le_bytes()),
            ("chunk_count", &chunks.to_le_bytes()),
        ];
        let bare = record(&fields, &[]).len();
        let pad = HEADER_LEN as usize - VERSION.len() - bare;
        record(&fields, &vec![b' '; pad])
    }

    fn connection(&self, id: u32) -> Vec<u8> {
        let (topic, ty) = TOPICS[id as usize];
        let (name, md5, def) = &types()[ty];
        let body = fields(&[
            ("topic", topic.as_bytes()),
            ("type", name.as_bytes()),
            ("md5sum", md5.as_bytes()),
            ("message_definition", def.as_bytes()),
        ]);
        record(
            &[
                ("op", &[0x07]),
                ("conn", &id.to_le_bytes()),
                ("topic", topic.as_bytes()),
            ],
            &body,
        )
    }

    fn message<T: serde::Serialize>(&mut self, conn: u32, ns: u64, msg: &T) -> Result<(), IoError> {
        let mut data = serde_rosmsg::to_vec(msg)
            .map_err(|e| IoError::format(&self.out, format!("encoding a ROS 1 message: {e}")))?;
        data.drain(..4); // the bag stores the message without its length prefix
        if !self.in_chunk.contains_key(&conn) {
            let c = self.connection(conn);
            self.chunk.extend_from_slice(&c);
            self.in_chunk.insert(conn, Vec::new());
        }
        let offset = self.chunk.len() as u32;
        let t = time(ns);
        let r = record(
            &[("op", &[0x02]), ("conn", &conn.to_le_bytes()), ("time", &t)],
            &data,
        );
        self.chunk.extend_from_slice(&r);
        self.in_chunk
            .get_mut(&conn)
            .expect("added")
            .push((ns, offset));
        if self.chunk.len() >= CHUNK_BYTES {
            self.flush_chunk()?;
        }
        Ok(())
    }

    fn flush_chunk(&mut self) -> Result<(), IoError> {
        if self.chunk.is_empty() {
            return Ok(());
        }
        let pos = self.pos;
        let data = std::mem::take(&mut self.chunk);
        let size = data.len() as u32;
        let r = record(
            &[
                ("op", &[0x05]),
                ("compression", b"none"),
                ("size", &size.to_le_bytes()),
            ],
            &data,
        );
        self.put(&r)?;
        let entries = std::mem::take(&mut self.in_chunk);
        let (mut start, mut end) = (u64::MAX, 0u64);
        let mut counts = BTreeMap::new();
        for (conn, list) in &entries {
            let mut d = Vec::with_capacity(list.len() * 12);
            for &(ns, off) in list {
                d.extend_from_slice(&time(ns));
                d.extend_from_slice(&off.to_le_bytes());
                start = start.min(ns);
                end = end.max(ns);
            }
            let n = list.len() as u32;
            let r = record(
                &[
                    ("op", &[0x04]),
                    ("ver", &1u32.to_le_bytes()),
                    ("conn", &conn.to_le_bytes()),
                    ("count", &n.to_le_bytes()),
                ],
                &d,
            );
            self.put(&r)?;
            counts.insert(*conn, n);
        }
        self.chunks.push(ChunkInfo {
            pos,
            start,
            end,
            counts,
        });
        Ok(())
    }

    /// One frame: depth, CameraInfo, and the bodies as the driver's MarkerArray.
    pub fn write(&mut self, f: &Frame) -> Result<(), IoError> {
        let ns = EPOCH_NS + (f.t_ms.max(0.0) * 1e6).round() as u64;
        let stamp = Time {
            sec: (ns / 1_000_000_000) as i32,
            nanosec: (ns % 1_000_000_000) as u32,
        };
        self.seq += 1;
        let seq = self.seq;
        let header = || Header1 {
            seq,
            stamp: Time {
                sec: stamp.sec,
                nanosec: stamp.nanosec,
            },
            frame_id: "depth_camera_link".into(),
        };
        let img = super::mcap_out::depth_image(0, "", f);
        self.message(
            0,
            ns,
            &Image1 {
                header: header(),
                height: img.height,
                width: img.width,
                encoding: img.encoding,
                is_bigendian: 0,
                step: img.step,
                data: img.data,
            },
        )?;
        let ci = super::mcap_out::camera_info(0, "", &self.k);
        let info = CameraInfo1 {
            header: header(),
            height: ci.height,
            width: ci.width,
            distortion_model: ci.distortion_model,
            d: ci.d,
            k: ci.k,
            r: ci.r,
            p: ci.p,
            binning_x: 0,
            binning_y: 0,
            roi: ci.roi,
        };
        self.message(1, ns, &info)?;
        let markers: Vec<Marker1> = super::mcap_out::body_markers(0, "", f)
            .into_iter()
            .map(|m| Marker1 {
                header: header(),
                ns: m.ns,
                id: m.id,
                kind: m.kind,
                action: m.action,
                pose: m.pose,
                scale: m.scale,
                color: m.color,
                lifetime: m.lifetime,
                frame_locked: false,
                points: Vec::new(),
                colors: Vec::new(),
                text: String::new(),
                mesh_resource: String::new(),
                mesh_use_embedded_materials: false,
            })
            .collect();
        self.message(2, ns, &markers)
    }

    /// Writes the index section, the final bag header, and moves the bag into place.
    pub fn finish(mut self) -> Result<PathBuf, IoError> {
        self.flush_chunk()?;
        let index_pos = self.pos;
        let used: std::collections::BTreeSet<u32> = self
            .chunks
            .iter()
            .flat_map(|c| c.counts.keys().copied())
            .collect();
        for &id in &used {
            let c = self.connection(id);
            self.put(&c)?;
        }
        let infos = std::mem::take(&mut self.chunks);
        for c in &infos {
            let mut d = Vec::new();
            for (conn, n) in &c.counts {
                d.extend_from_slice(&conn.to_le_bytes());
                d.extend_from_slice(&n.to_le_bytes());
            }
            let r = record(
                &[
                    ("op", &[0x06]),
                    ("ver", &1u32.to_le_bytes()),
                    ("chunk_pos", &c.pos.to_le_bytes()),
                    ("start_time", &time(c.start)),
                    ("end_time", &time(c.end)),
                    ("count", &(c.counts.len() as u32).to_le_bytes()),
                ],
                &d,
            );
            self.put(&r)?;
        }
        let h = self.bag_header(index_pos, used.len() as u32, infos.len() as u32);
        let mut f = self.f.take().expect("open until finish");
        let io = |e: std::io::Error| IoError::os(&self.partial, e);
        f.seek(SeekFrom::Start(VERSION.len() as u64)).map_err(io)?;
        f.write_all(&h).map_err(io)?;
        f.flush().map_err(io)?;
        drop(f);
        std::fs::rename(&self.partial, &self.out).map_err(|e| IoError::os(&self.out, e))?;
        Ok(self.out.clone())
    }
}

impl Drop for BagWriter {
    /// An unfinished bag is removed: no half-written file.
    fn drop(&mut self) {
        if self.f.take().is_some() {
            let _ = std::fs::remove_file(&self.partial);
        }
    }
}
