//! ROS 2 recordings: MCAP files (`ros2 bag record -s mcap`) with CDR-encoded messages, read with
//! the `mcap` crate and decoded with the `cdr` crate.
//!
//! - Depth: `sensor_msgs/msg/Image`, encoding `16UC1` or `mono16` (millimetres) or `32FC1`
//!   (metres; NaN, ±∞ and non-positive values are no data), either byte order, any row step.
//!   `--topic` picks the depth topic; without it, the one Image topic whose first message has a
//!   depth encoding (more than one is an error that lists them).
//! - Intrinsics: `sensor_msgs/msg/CameraInfo`, `k` = [fx 0 cx; 0 fy cy; 0 0 1]: the CameraInfo
//!   topic beside the depth topic (same namespace), else the only one; `--intrinsics` overrides.
//! - Frame times: the depth messages' header stamps, relative to the first. A frame stamped at
//!   or before the one before it is skipped and counted (so is one of another size); a gap
//!   longer than three frame periods is counted, not refused.
//! - Skeletons: the Azure Kinect ROS driver's `visualization_msgs/msg/MarkerArray` on
//!   `/body_tracking_data`: one sphere per joint, `id = body × 100 + joint` in Azure Kinect Body
//!   Tracking's order (`k4abt_joint_id_t`), positions in metres in the depth camera's optical
//!   frame (x right, y down, z forward, as pointpath's camera frame). [`K4ABT_TO_KINECT_V2`]
//!   maps the 32 joints to the session format's 25 names: the clavicles and the face joints
//!   (nose, eyes, ears) have no counterpart; `SpineShoulder` is the chest joint. The driver
//!   publishes no confidence, so every joint is `tracked`. Each depth frame takes the marker
//!   array stamped nearest it within 50 ms.

use super::IoError;
use crate::frame::{Body, Frame, Intrinsics, Joint, TrackingState};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// Azure Kinect Body Tracking joint index → Kinect v2 joint name.
pub const K4ABT_TO_KINECT_V2: [(usize, &str); 25] = [
    (0, "SpineBase"),
    (1, "SpineMid"),
    (2, "SpineShoulder"),
    (3, "Neck"),
    (5, "ShoulderLeft"),
    (6, "ElbowLeft"),
    (7, "WristLeft"),
    (8, "HandLeft"),
    (9, "HandTipLeft"),
    (10, "ThumbLeft"),
    (12, "ShoulderRight"),
    (13, "ElbowRight"),
    (14, "WristRight"),
    (15, "HandRight"),
    (16, "HandTipRight"),
    (17, "ThumbRight"),
    (18, "HipLeft"),
    (19, "KneeLeft"),
    (20, "AnkleLeft"),
    (21, "FootLeft"),
    (22, "HipRight"),
    (23, "KneeRight"),
    (24, "AnkleRight"),
    (25, "FootRight"),
    (26, "Head"),
];

/// The schema names read (ROS 2 spelling).
pub const IMAGE: &str = "sensor_msgs/msg/Image";
pub const CAMERA_INFO: &str = "sensor_msgs/msg/CameraInfo";
pub const MARKER_ARRAY: &str = "visualization_msgs/msg/MarkerArray";
pub const FLOAT32: &str = "std_msgs/msg/Float32";

/// How a recording's messages are serialized.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Wire {
    /// ROS 2: CDR with its encapsulation header (MCAP `cdr`).
    Cdr,
    /// ROS 1: little-endian, unaligned, u32 lengths.
    Ros1,
}

impl Wire {
    fn name(self) -> &'static str {
        match self {
            Wire::Cdr => "cdr",
            Wire::Ros1 => "ros1",
        }
    }
}

/// Every topic of a recording and the messages of those pointpath reads.
struct Raw {
    wire: Wire,
    topics: BTreeMap<u32, TopicInfo>,
    msgs: BTreeMap<u32, Vec<Vec<u8>>>,
    schema_text: BTreeMap<u32, String>,
}

impl Raw {
    fn new(wire: Wire) -> Raw {
        Raw {
            wire,
            topics: BTreeMap::new(),
            msgs: BTreeMap::new(),
            schema_text: BTreeMap::new(),
        }
    }

    fn add(
        &mut self,
        id: u32,
        topic: &str,
        schema: &str,
        encoding: &str,
        text: impl FnOnce() -> String,
        data: Vec<u8>,
    ) {
        let t = self.topics.entry(id).or_insert_with(|| TopicInfo {
            topic: topic.into(),
            schema: schema.into(),
            encoding: encoding.into(),
            messages: 0,
        });
        t.messages += 1;
        let wanted = matches!(
            t.schema.as_str(),
            IMAGE | CAMERA_INFO | MARKER_ARRAY | FLOAT32
        ) && t.encoding == self.wire.name();
        if wanted {
            self.schema_text.entry(id).or_insert_with(text);
            self.msgs.entry(id).or_default().push(data);
        }
    }
}

/// A ROS 1 type name in ROS 2 spelling: `sensor_msgs/Image` → `sensor_msgs/msg/Image`.
fn ros2_name(t: &str) -> String {
    match t.split_once('/') {
        Some((pkg, name)) if !name.contains('/') => format!("{pkg}/msg/{name}"),
        _ => t.into(),
    }
}

/// One topic of a recording.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct TopicInfo {
    pub topic: String,
    pub schema: String,
    pub encoding: String,
    pub messages: u64,
}

/// A decoded recording: the depth frames of one topic with their intrinsics and skeletons.
#[derive(Debug)]
pub struct Recording {
    pub path: PathBuf,
    pub topics: Vec<TopicInfo>,
    pub depth_topic: String,
    pub info_topic: Option<String>,
    pub body_topic: Option<String>,
    pub intrinsics: Intrinsics,
    /// Frames: time (ms from the first), depth in mm, bodies.
    frames: Vec<(f64, Vec<u16>, Vec<Body>)>,
    /// Counted skips and irregularities, for people.
    pub notes: Vec<String>,
}

use super::ros_msg::*;

/// A CDR message of `len` bytes: the limit keeps a corrupt length from reading past it.
fn decode<T: serde::de::DeserializeOwned>(data: &[u8]) -> Result<T, String> {
    cdr::deserialize_from::<_, T, _>(data, cdr::Bounded(data.len() as u64 + 8))
        .map_err(|e| format!("not a valid CDR message: {e}"))
}

/// A chunk's records fit inside it: its uncompressed size is within the size limit, it
/// decompresses to that size, and every record's length (opcode u8, length u64) stays within
/// what is left of it.
fn check_chunk(h: &mcap::records::ChunkHeader, data: &[u8]) -> Result<(), String> {
    let size = h.uncompressed_size;
    if size > crate::limits::MAX_FILE_BYTES {
        return Err(format!("it claims {size} uncompressed bytes"));
    }
    let plain: std::borrow::Cow<[u8]> = match h.compression.as_str() {
        "" => data.into(),
        "zstd" => zstd::bulk::decompress(data, size as usize)
            .map_err(|e| format!("zstd: {e}"))?
            .into(),
        "lz4" => {
            use std::io::Read;
            let mut out = Vec::with_capacity(size as usize);
            lz4::Decoder::new(data)
                .map_err(|e| format!("lz4: {e}"))?
                .take(size)
                .read_to_end(&mut out)
                .map_err(|e| format!("lz4: {e}"))?;
            out.into()
        }
        other => return Err(format!("unknown compression '{other}'")),
    };
    if plain.len() as u64 != size {
        return Err(format!(
            "{} bytes uncompressed, {size} claimed",
            plain.len()
        ));
    }
    let mut at = 0usize;
    while at < plain.len() {
        let Some(len) = plain.get(at + 1..at + 9) else {
            return Err("a record header cut short".into());
        };
        let len = u64::from_le_bytes(len.try_into().expect("8 bytes"));
        if len > (plain.len() - at - 9) as u64 {
            return Err(format!(
                "a record of {len} bytes where {} are left",
                plain.len() - at - 9
            ));
        }
        at += 9 + len as usize;
    }
    Ok(())
}

/// A ROS 1 message (the bag stores it without the length prefix the decoder expects).
fn decode1<T: serde::de::DeserializeOwned>(data: &[u8]) -> Result<T, String> {
    let mut v = Vec::with_capacity(data.len() + 4);
    v.extend_from_slice(&(data.len() as u32).to_le_bytes());
    v.extend_from_slice(data);
    serde_rosmsg::from_slice(&v).map_err(|e| format!("not a valid ROS 1 message: {e}"))
}

fn image(wire: Wire, data: &[u8]) -> Result<Image, String> {
    match wire {
        Wire::Cdr => decode(data),
        Wire::Ros1 => decode1::<Image1>(data).map(|i| Image {
            header: Header {
                stamp: i.header.stamp,
                frame_id: i.header.frame_id,
            },
            height: i.height,
            width: i.width,
            encoding: i.encoding,
            is_bigendian: i.is_bigendian,
            step: i.step,
            data: i.data,
        }),
    }
}

/// (width, height, K) of a CameraInfo.
fn camera_info(wire: Wire, data: &[u8]) -> Result<(u32, u32, [f64; 9]), String> {
    match wire {
        Wire::Cdr => decode::<CameraInfo>(data).map(|c| (c.width, c.height, c.k)),
        Wire::Ros1 => decode1::<CameraInfo1>(data).map(|c| (c.width, c.height, c.k)),
    }
}

fn float32(wire: Wire, data: &[u8]) -> Result<f32, String> {
    match wire {
        Wire::Cdr => decode::<f32>(data),
        Wire::Ros1 => decode1::<f32>(data),
    }
}

/// A marker's id and position.
type JointMarker = (i32, [f64; 3]);

/// A MarkerArray's stamp (its first marker's) and (id, position) per marker.
fn marker_array(wire: Wire, foxy: bool, data: &[u8]) -> Result<(f64, Vec<JointMarker>), String> {
    let pick = |h: &Time, id: i32, p: &Point| (stamp_ms(h), id, [p.x, p.y, p.z]);
    let v: Vec<(f64, i32, [f64; 3])> = match (wire, foxy) {
        (Wire::Cdr, false) => decode::<Vec<Marker>>(data)?
            .iter()
            .map(|m| pick(&m.header.stamp, m.id, &m.pose.position))
            .collect(),
        (Wire::Cdr, true) => decode::<Vec<MarkerFoxy>>(data)?
            .iter()
            .map(|m| pick(&m.header.stamp, m.id, &m.pose.position))
            .collect(),
        (Wire::Ros1, _) => decode1::<Vec<Marker1>>(data)?
            .iter()
            .map(|m| pick(&m.header.stamp, m.id, &m.pose.position))
            .collect(),
    };
    let t = v.first().map_or(f64::NAN, |m| m.0);
    Ok((t, v.into_iter().map(|(_, id, p)| (id, p)).collect()))
}

fn stamp_ms(t: &Time) -> f64 {
    t.sec as f64 * 1000.0 + t.nanosec as f64 / 1e6
}

/// The depth of an Image as millimetres, or why not.
fn depth_mm(img: &Image) -> Result<Vec<u16>, String> {
    let (w, h) = (img.width as usize, img.height as usize);
    crate::limits::check_size(w as u64, h as u64)?;
    let bpp = match img.encoding.as_str() {
        "16UC1" | "mono16" => 2,
        "32FC1" => 4,
        other => {
            return Err(format!(
                "encoding '{other}' is no depth image (16UC1, mono16 or 32FC1 are)"
            ))
        }
    };
    let step = img.step as usize;
    if step < w * bpp || img.data.0.len() < step * h.saturating_sub(1) + w * bpp {
        return Err(format!(
            "{} bytes of data for {w}×{h} {} with a row step of {step}",
            img.data.0.len(),
            img.encoding
        ));
    }
    let big = img.is_bigendian != 0;
    let mut out = Vec::with_capacity(w * h);
    for y in 0..h {
        let row = &img.data.0[y * step..y * step + w * bpp];
        for px in row.chunks_exact(bpp) {
            out.push(if bpp == 2 {
                let b = [px[0], px[1]];
                if big {
                    u16::from_be_bytes(b)
                } else {
                    u16::from_le_bytes(b)
                }
            } else {
                let b = [px[0], px[1], px[2], px[3]];
                let m = if big {
                    f32::from_be_bytes(b)
                } else {
                    f32::from_le_bytes(b)
                };
                if m.is_finite() && m > 0.0 {
                    (m as f64 * 1000.0).round().min(u16::MAX as f64) as u16
                } else {
                    0
                }
            });
        }
    }
    Ok(out)
}

/// The bodies of one MarkerArray (see the module doc).
fn bodies_of(markers: &[(i32, [f64; 3])]) -> Vec<Body> {
    let mut by_body: BTreeMap<u32, BTreeMap<String, Joint>> = BTreeMap::new();
    for &(id, p) in markers {
        if id < 0 || !p.iter().all(|c| c.is_finite()) {
            continue;
        }
        let (body, joint) = ((id / 100) as u32, (id % 100) as usize);
        if let Some((_, name)) = K4ABT_TO_KINECT_V2.iter().find(|(j, _)| *j == joint) {
            by_body.entry(body).or_default().insert(
                name.to_string(),
                Joint {
                    p,
                    state: TrackingState::Tracked,
                },
            );
        }
    }
    by_body
        .into_iter()
        .map(|(id, joints)| Body { id, joints })
        .collect()
}

impl Recording {
    /// Opens an MCAP file; `topic` picks the depth topic, `intrinsics` (fx, fy, cx, cy)
    /// replaces a missing CameraInfo.
    pub fn open_mcap(
        path: &Path,
        topic: Option<&str>,
        intrinsics: Option<[f64; 4]>,
    ) -> Result<Recording, IoError> {
        let bytes = crate::limits::read_capped(path, crate::limits::MAX_FILE_BYTES)
            .map_err(|e| IoError::os(path, e))?;
        let bad = |m: String| IoError::format(path, m);
        let mcap_err = |e: mcap::McapError| {
            bad(format!(
                "not a readable MCAP file ({e}); a recording cut short or damaged?"
            ))
        };
        // First the records whole (lengths bounded by the file), each chunk's records checked
        // to fit inside it: the streaming reader allocates whatever length a damaged record
        // claims, so such a file must be refused before it reads.
        for rec in mcap::read::LinearReader::new(&bytes).map_err(mcap_err)? {
            if let mcap::records::Record::Chunk { header, data } = rec.map_err(mcap_err)? {
                check_chunk(&header, &data).map_err(|m| bad(format!("a damaged chunk: {m}")))?;
            }
        }
        // Every message once: channels as they come, messages kept per channel id.
        let mut raw = Raw::new(Wire::Cdr);
        let checked = mcap::read::Options::ValidateChunkCrcs.into();
        for m in mcap::MessageStream::new_with_options(&bytes, checked).map_err(mcap_err)? {
            let m = m.map_err(mcap_err)?;
            let ch = &m.channel;
            raw.add(
                ch.id as u32,
                &ch.topic,
                ch.schema
                    .as_ref()
                    .map(|s| s.name.as_str())
                    .unwrap_or_default(),
                &ch.message_encoding,
                || {
                    ch.schema
                        .as_ref()
                        .map(|s| String::from_utf8_lossy(&s.data).into_owned())
                        .unwrap_or_default()
                },
                m.data.into_owned(),
            );
        }
        Self::build(path, raw, topic, intrinsics)
    }

    /// Opens a ROS 1 bag (`rosbag record`, the RealSense viewer); as [`Recording::open_mcap`].
    pub fn open_bag(
        path: &Path,
        topic: Option<&str>,
        intrinsics: Option<[f64; 4]>,
    ) -> Result<Recording, IoError> {
        let md = std::fs::metadata(path).map_err(|e| IoError::os(path, e))?;
        if md.len() > crate::limits::MAX_FILE_BYTES {
            return Err(IoError::format(
                path,
                format!("larger than {} bytes", crate::limits::MAX_FILE_BYTES),
            ));
        }
        let bad = |e: String| {
            IoError::format(
                path,
                format!("not a readable ROS 1 bag ({e}); a recording cut short or damaged?"),
            )
        };
        // The reader slices the file up to the header's index position unchecked: a bag cut
        // short (or never closed, index position 0) must be refused before it.
        let head = {
            use std::io::Read;
            let mut b = Vec::new();
            std::fs::File::open(path)
                .and_then(|f| f.take(4096).read_to_end(&mut b))
                .map_err(|e| IoError::os(path, e))?;
            b
        };
        let key = b"index_pos=";
        let index_pos = head
            .windows(key.len())
            .position(|w| w == key)
            .and_then(|i| head.get(i + key.len()..i + key.len() + 8))
            .map(|b| u64::from_le_bytes(b.try_into().expect("8 bytes")));
        match index_pos {
            None => return Err(bad("no bag header".into())),
            Some(0) => {
                return Err(bad(
                    "the bag was never closed (no index); run `rosbag reindex` on it".into(),
                ))
            }
            Some(i) if i > md.len() || i < 13 => {
                return Err(bad(format!(
                    "its index starts at byte {i}, but the file has {} bytes",
                    md.len()
                )))
            }
            Some(_) => {}
        }
        let bag = rosbag::RosBag::new(path).map_err(|e| bad(e.to_string()))?;
        let mut raw = Raw::new(Wire::Ros1);
        let mut conns: BTreeMap<u32, (String, String, String)> = BTreeMap::new();
        for rec in bag.chunk_records() {
            let rosbag::ChunkRecord::Chunk(chunk) = rec.map_err(|e| bad(e.to_string()))? else {
                continue;
            };
            for m in chunk.messages() {
                match m.map_err(|e| bad(e.to_string()))? {
                    rosbag::MessageRecord::Connection(c) => {
                        conns.insert(
                            c.id,
                            (
                                c.topic.to_string(),
                                c.tp.to_string(),
                                c.message_definition.to_string(),
                            ),
                        );
                    }
                    rosbag::MessageRecord::MessageData(d) => {
                        let Some((topic, tp, def)) = conns.get(&d.conn_id) else {
                            return Err(bad(format!(
                                "a message on connection {} before its definition",
                                d.conn_id
                            )));
                        };
                        raw.add(
                            d.conn_id,
                            topic,
                            &ros2_name(tp),
                            "ros1",
                            || def.clone(),
                            d.data.to_vec(),
                        );
                    }
                }
            }
        }
        Self::build(path, raw, topic, intrinsics)
    }

    fn build(
        path: &Path,
        raw: Raw,
        topic: Option<&str>,
        intrinsics: Option<[f64; 4]>,
    ) -> Result<Recording, IoError> {
        let bad = |m: String| IoError::format(path, m);
        let Raw {
            wire,
            topics,
            msgs,
            schema_text,
        } = raw;
        let list: Vec<TopicInfo> = topics.values().cloned().collect();
        let names = || {
            list.iter()
                .map(|t| format!("{} ({})", t.topic, t.schema))
                .collect::<Vec<_>>()
                .join(", ")
        };
        if list.is_empty() {
            return Err(bad("the MCAP file holds no messages".into()));
        }
        // The depth topic.
        let images: Vec<u32> = topics
            .iter()
            .filter(|(_, t)| t.schema == IMAGE && t.encoding == wire.name())
            .map(|(id, _)| *id)
            .collect();
        let depth_id = match topic {
            Some(want) => {
                let (id, t) = topics
                    .iter()
                    .find(|(_, t)| t.topic == want)
                    .ok_or_else(|| bad(format!("no topic '{want}' (topics: {})", names())))?;
                if t.schema != IMAGE || t.encoding != wire.name() {
                    return Err(bad(format!(
                        "topic '{want}' is {} ({}), not a sensor_msgs/msg/Image",
                        t.schema, t.encoding
                    )));
                }
                *id
            }
            None => {
                let depth: Vec<u32> = images
                    .iter()
                    .copied()
                    .filter(|id| {
                        msgs.get(id)
                            .and_then(|v| v.first())
                            .and_then(|d| image(wire, d).ok())
                            .is_some_and(|i| {
                                matches!(i.encoding.as_str(), "16UC1" | "mono16" | "32FC1")
                            })
                    })
                    .collect();
                match depth.as_slice() {
                    [one] => *one,
                    [] => {
                        return Err(bad(format!(
                            "no depth image topic (sensor_msgs/msg/Image in 16UC1, mono16 or 32FC1; topics: {})",
                            names()
                        )))
                    }
                    many => {
                        return Err(bad(format!(
                            "several depth image topics ({}): pass --topic",
                            many.iter()
                                .map(|id| topics[id].topic.clone())
                                .collect::<Vec<_>>()
                                .join(", ")
                        )))
                    }
                }
            }
        };
        let depth_topic = topics[&depth_id].topic.clone();
        let on = |m: String| bad(format!("topic '{depth_topic}': {m}"));
        // Decode the depth frames in stamp order as recorded.
        let mut frames: Vec<(f64, u32, u32, Vec<u16>)> = Vec::new();
        let (mut backwards, mut resized) = (0usize, 0usize);
        for (i, data) in msgs.get(&depth_id).into_iter().flatten().enumerate() {
            let img: Image = image(wire, data).map_err(|e| on(format!("message {i}: {e}")))?;
            let d = depth_mm(&img).map_err(|e| on(format!("message {i}: {e}")))?;
            let t = stamp_ms(&img.header.stamp);
            if let Some(&(t0, w0, h0, _)) = frames.last() {
                if (img.width, img.height) != (w0, h0) {
                    resized += 1;
                    continue;
                }
                if t <= t0 {
                    backwards += 1;
                    continue;
                }
            }
            frames.push((t, img.width, img.height, d));
            if frames.len() > crate::limits::MAX_FRAMES {
                return Err(on(format!(
                    "more than {} frames",
                    crate::limits::MAX_FRAMES
                )));
            }
        }
        // A RealSense bag's depth unit (metres per unit; 1 mm unless the option says so).
        let unit = topics
            .iter()
            .find(|(_, t)| t.schema == FLOAT32 && t.topic.ends_with("option/Depth Units/value"))
            .and_then(|(id, _)| msgs.get(id)?.first())
            .and_then(|d| float32(wire, d).ok())
            .filter(|u| u.is_finite() && *u > 0.0 && *u < 1.0);
        if let Some(u) = unit {
            let f = u as f64 * 1000.0;
            if (f - 1.0).abs() > 1e-9 {
                for fr in &mut frames {
                    for d in &mut fr.3 {
                        *d = (*d as f64 * f).round().min(u16::MAX as f64) as u16;
                    }
                }
            }
        }
        let Some(&(_, w, h, _)) = frames.first() else {
            return Err(on("no depth frames".into()));
        };
        let mut notes = Vec::new();
        if backwards > 0 {
            notes.push(format!(
                "{backwards} frame(s) stamped at or before the frame before skipped"
            ));
        }
        if resized > 0 {
            notes.push(format!("{resized} frame(s) of another size skipped"));
        }
        // Intrinsics: CameraInfo beside the depth topic, else the only one.
        let infos: Vec<u32> = topics
            .iter()
            .filter(|(_, t)| t.schema == CAMERA_INFO && t.encoding == wire.name())
            .map(|(id, _)| *id)
            .collect();
        // The CameraInfo sharing the longest leading path with the depth topic
        // (`/camera/depth/camera_info` beside `/camera/depth/image_raw`; a RealSense bag's
        // `/device_0/sensor_0/Depth_0/info/camera_info`, not the colour stream's).
        let shared = |t: &str| {
            depth_topic
                .split('/')
                .zip(t.split('/'))
                .take_while(|(a, b)| a == b)
                .count()
        };
        let best = infos.iter().map(|id| shared(&topics[id].topic)).max();
        let info_id = infos
            .iter()
            .copied()
            .filter(|id| Some(shared(&topics[id].topic)) == best)
            .fold(None, |acc: Option<Option<u32>>, id| match acc {
                None => Some(Some(id)),
                Some(_) => Some(None), // a tie: ambiguous
            })
            .flatten();
        let info_topic = info_id.map(|id| topics[&id].topic.clone());
        let k = match (intrinsics, info_id) {
            (Some([fx, fy, cx, cy]), _) => Intrinsics {
                width: w,
                height: h,
                fx,
                fy,
                cx,
                cy,
            },
            (None, Some(id)) => {
                let t = &topics[&id].topic;
                let data = msgs[&id]
                    .first()
                    .ok_or_else(|| bad(format!("CameraInfo topic '{t}' has no message")))?;
                let (cw, ch, ck) =
                    camera_info(wire, data).map_err(|e| bad(format!("topic '{t}': {e}")))?;
                if (cw, ch) != (w, h) {
                    return Err(bad(format!(
                        "topic '{t}': CameraInfo is {}×{}, the depth images on '{depth_topic}' are {w}×{h}",
                        cw, ch
                    )));
                }
                Intrinsics {
                    width: w,
                    height: h,
                    fx: ck[0],
                    fy: ck[4],
                    cx: ck[2],
                    cy: ck[5],
                }
            }
            (None, None) => {
                return Err(bad(format!(
                "no sensor_msgs/msg/CameraInfo for '{depth_topic}': pass --intrinsics fx,fy,cx,cy"
            )))
            }
        };
        k.validate().map_err(|m| {
            bad(format!(
                "intrinsics from {}: {m}",
                info_topic.as_deref().unwrap_or("--intrinsics")
            ))
        })?;
        // Skeletons.
        let body_id = topics
            .iter()
            .filter(|(_, t)| t.schema == MARKER_ARRAY && t.encoding == wire.name())
            .map(|(id, _)| *id)
            .find(|id| topics[id].topic.contains("body_tracking"));
        let body_topic = body_id.map(|id| topics[&id].topic.clone());
        let mut arrays: Vec<(f64, Vec<Body>)> = Vec::new();
        if let Some(id) = body_id {
            let t = &topics[&id].topic;
            let foxy = !schema_text
                .get(&id)
                .is_some_and(|s| s.contains("texture_resource"));
            for (i, data) in msgs[&id].iter().enumerate() {
                let parsed = marker_array(wire, foxy, data);
                let (stamp, markers) =
                    parsed.map_err(|e| bad(format!("topic '{t}': message {i}: {e}")))?;
                if stamp.is_finite() {
                    arrays.push((stamp, bodies_of(&markers)));
                }
            }
            arrays.sort_by(|a, b| a.0.total_cmp(&b.0));
        }
        let t0 = frames[0].0;
        let mut gaps = 0;
        let period = if frames.len() > 1 {
            (frames[frames.len() - 1].0 - t0) / (frames.len() - 1) as f64
        } else {
            0.0
        };
        let mut prev = t0;
        let out: Vec<(f64, Vec<u16>, Vec<Body>)> = frames
            .into_iter()
            .map(|(t, _, _, d)| {
                if period > 0.0 && t - prev > 3.0 * period {
                    gaps += 1;
                }
                prev = t;
                let bodies = nearest(&arrays, t, 50.0).unwrap_or_default();
                (t - t0, d, bodies)
            })
            .collect();
        if gaps > 0 {
            notes.push(format!(
                "{gaps} gap(s) longer than three frame periods ({period:.1} ms)"
            ));
        }
        Ok(Recording {
            path: path.into(),
            topics: list,
            depth_topic,
            info_topic,
            body_topic,
            intrinsics: k,
            frames: out,
            notes,
        })
    }

    /// Number of depth frames.
    pub fn len(&self) -> usize {
        self.frames.len()
    }

    /// True when there is no frame (never, once opened).
    pub fn is_empty(&self) -> bool {
        self.frames.is_empty()
    }

    /// True when some frame has a skeleton.
    pub fn has_bodies(&self) -> bool {
        self.frames.iter().any(|f| !f.2.is_empty())
    }

    /// Frame `i`.
    pub fn load(&self, i: usize) -> Result<Frame, IoError> {
        let (t, d, b) = self
            .frames
            .get(i)
            .ok_or_else(|| IoError::format(&self.path, format!("no frame {i}")))?;
        Ok(Frame {
            index: i as u32,
            t_ms: *t,
            width: self.intrinsics.width,
            height: self.intrinsics.height,
            depth: d.clone(),
            bodies: b.clone(),
        })
    }
}

/// The bodies of the array stamped nearest `t` within `tol` ms.
fn nearest(arrays: &[(f64, Vec<Body>)], t: f64, tol: f64) -> Option<Vec<Body>> {
    let i = arrays.partition_point(|a| a.0 < t);
    [i.checked_sub(1), Some(i)]
        .into_iter()
        .flatten()
        .filter_map(|j| arrays.get(j))
        .filter(|a| (a.0 - t).abs() <= tol)
        .min_by(|a, b| (a.0 - t).abs().total_cmp(&(b.0 - t).abs()))
        .map(|a| a.1.clone())
}
