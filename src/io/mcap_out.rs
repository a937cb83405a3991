//! `--mcap OUT.mcap`: a teach-in as a ROS 2 MCAP file for Foxglove (or `ros2 bag play`). The
//! schemas (`ros2msg`) are embedded and the messages are CDR, so Foxglove decodes them without
//! a ROS install. Chunks are zstd-compressed. The file is written to `OUT.mcap.partial` and
//! renamed when complete: a run that fails leaves no half-written recording.
//!
//! Topics (frame `pointpath_camera`: the optical camera frame, x right, y down, z forward;
//! `base`: the robot base, with a calibration):
//! - `/pointpath/depth` `sensor_msgs/msg/Image` (16UC1, mm) and `/pointpath/camera_info`, every
//!   frame, as read;
//! - `/pointpath/display` `sensor_msgs/msg/Image` (rgb8): the operator display's picture;
//! - `/pointpath/hand` `visualization_msgs/msg/MarkerArray`: the followed hand's contour (a
//!   line strip at the palm's depth), palm and fingertip;
//! - `/pointpath/events` and `/pointpath/gate` `rcl_interfaces/msg/Log`: every event, and the
//!   gate's pauses and resumptions;
//! - at the end: `/pointpath/planes` (one flat cube per saved plane over its region),
//!   `/pointpath/edge` (the edge or the seam's polyline as a line strip, corners as spheres),
//!   `/pointpath/path` (approach → … → retreat as a line strip, camera frame), and with a
//!   calibration `/pointpath/path_base` `nav_msgs/msg/Path`, `/pointpath/poses`
//!   `geometry_msgs/msg/PoseArray` in `base`, and `/tf_static` (`base` → `pointpath_camera`).

use super::ros_msg::*;
use super::IoError;
use crate::frame::{Frame, Intrinsics};
use std::collections::BTreeMap;
use std::io::BufWriter;
use std::path::{Path, PathBuf};

/// The camera's frame id.
pub const CAMERA_FRAME: &str = "pointpath_camera";
/// The robot base's frame id.
pub const BASE_FRAME: &str = "base";

const TOPICS: [(&str, &str); 12] = [
    ("/pointpath/depth", "sensor_msgs/msg/Image"),
    ("/pointpath/camera_info", "sensor_msgs/msg/CameraInfo"),
    ("/pointpath/display", "sensor_msgs/msg/Image"),
    ("/pointpath/hand", "visualization_msgs/msg/MarkerArray"),
    ("/pointpath/events", "rcl_interfaces/msg/Log"),
    ("/pointpath/gate", "rcl_interfaces/msg/Log"),
    ("/pointpath/planes", "visualization_msgs/msg/MarkerArray"),
    ("/pointpath/edge", "visualization_msgs/msg/MarkerArray"),
    ("/pointpath/path", "visualization_msgs/msg/MarkerArray"),
    ("/pointpath/path_base", "nav_msgs/msg/Path"),
    ("/pointpath/poses", "geometry_msgs/msg/PoseArray"),
    ("/tf_static", "tf2_msgs/msg/TFMessage"),
];

/// An MCAP file being written: its channels by topic, written to `OUT.partial` and moved into
/// place by [`Out::finish`] (dropped unfinished, the partial file is removed).
struct Out {
    w: Option<mcap::Writer<BufWriter<std::fs::File>>>,
    partial: PathBuf,
    out: PathBuf,
    channels: BTreeMap<&'static str, u16>,
    seq: u32,
    last_ns: u64,
}

impl Out {
    fn create(out: &Path, topics: &[(&'static str, &str)]) -> Result<Out, IoError> {
        let mut partial = out.as_os_str().to_owned();
        partial.push(".partial");
        let partial = PathBuf::from(partial);
        let f = std::fs::File::create(&partial).map_err(|e| IoError::os(&partial, e))?;
        let mut o = Out {
            w: None,
            partial,
            out: out.into(),
            channels: BTreeMap::new(),
            seq: 0,
            last_ns: 0,
        };
        let err = |e: mcap::McapError| IoError::format(out, format!("writing MCAP: {e}"));
        let mut w = mcap::WriteOptions::new()
            .compression(Some(mcap::Compression::Zstd))
            .profile("ros2")
            .library(concat!("pointpath ", env!("CARGO_PKG_VERSION")))
            .create(BufWriter::new(f))
            .map_err(err)?;
        let mut schemas: BTreeMap<&str, u16> = BTreeMap::new();
        for &(topic, ty) in topics {
            let sid = match schemas.get(ty) {
                Some(&id) => id,
                None => {
                    let text = schema(ty).expect("every written type has a schema");
                    let id = w.add_schema(ty, "ros2msg", text.as_bytes()).map_err(err)?;
                    schemas.insert(ty, id);
                    id
                }
            };
            let cid = w
                .add_channel(sid, topic, "cdr", &BTreeMap::new())
                .map_err(err)?;
            o.channels.insert(topic, cid);
        }
        o.w = Some(w);
        Ok(o)
    }

    fn put<T: serde::Serialize>(&mut self, topic: &str, ns: u64, msg: &T) -> Result<(), IoError> {
        let data = cdr::serialize::<_, _, cdr::CdrLe>(msg, cdr::Infinite)
            .map_err(|e| IoError::format(&self.out, format!("encoding {topic}: {e}")))?;
        let channel_id = self.channels[topic];
        self.seq += 1;
        self.last_ns = self.last_ns.max(ns);
        let w = self.w.as_mut().expect("open until finish");
        w.write_to_known_channel(
            &mcap::records::MessageHeader {
                channel_id,
                sequence: self.seq,
                log_time: ns,
                publish_time: ns,
            },
            &data,
        )
        .map_err(|e| IoError::format(&self.out, format!("writing MCAP: {e}")))
    }

    fn finish(mut self) -> Result<PathBuf, IoError> {
        let mut w = self.w.take().expect("open until finish");
        w.finish()
            .map_err(|e| IoError::format(&self.out, format!("writing MCAP: {e}")))?;
        drop(w);
        std::fs::rename(&self.partial, &self.out).map_err(|e| IoError::os(&self.out, e))?;
        Ok(self.out.clone())
    }
}

impl Drop for Out {
    /// An unfinished file is removed: no half-written recording.
    fn drop(&mut self) {
        if self.w.take().is_some() {
            let _ = std::fs::remove_file(&self.partial);
        }
    }
}

/// Writes a teach-in as it runs.
pub struct Recorder {
    o: Out,
    k: Intrinsics,
}

fn time(ns: u64) -> Time {
    Time {
        sec: (ns / 1_000_000_000) as i32,
        nanosec: (ns % 1_000_000_000) as u32,
    }
}

fn header(ns: u64, frame: &str) -> Header {
    Header {
        stamp: time(ns),
        frame_id: frame.into(),
    }
}

fn pt(p: [f64; 3]) -> Point {
    Point {
        x: p[0],
        y: p[1],
        z: p[2],
    }
}

fn color(c: [f32; 4]) -> Color {
    Color {
        r: c[0],
        g: c[1],
        b: c[2],
        a: c[3],
    }
}

/// Marker types and actions (visualization_msgs/Marker).
const CUBE: i32 = 1;
const SPHERE: i32 = 2;
const LINE_STRIP: i32 = 4;
const SPHERE_LIST: i32 = 7;
const DELETEALL: i32 = 3;

#[allow(clippy::too_many_arguments)]
fn marker(
    ns: u64,
    space: &str,
    id: i32,
    kind: i32,
    pose: ([f64; 3], [f64; 4]),
    scale: [f64; 3],
    c: [f32; 4],
    points: Vec<[f64; 3]>,
) -> Marker {
    Marker {
        header: header(ns, CAMERA_FRAME),
        ns: space.into(),
        id,
        kind,
        action: 0,
        pose: Pose {
            position: pt(pose.0),
            orientation: Quaternion {
                x: pose.1[0],
                y: pose.1[1],
                z: pose.1[2],
                w: pose.1[3],
            },
        },
        scale: pt(scale),
        color: color(c),
        lifetime: Time { sec: 0, nanosec: 0 },
        frame_locked: false,
        points: points.into_iter().map(pt).collect(),
        colors: Vec::new(),
        texture_resource: String::new(),
        texture: CompressedImage {
            header: header(0, ""),
            format: String::new(),
            data: Bytes::default(),
        },
        uv_coordinates: Vec::new(),
        text: String::new(),
        mesh_resource: String::new(),
        mesh_file: MeshFile {
            filename: String::new(),
            data: Bytes::default(),
        },
        mesh_use_embedded_materials: false,
    }
}

const IDENTITY: [f64; 4] = [0.0, 0.0, 0.0, 1.0];

/// The quaternion (x, y, z, w) turning +z onto the unit vector `n`.
fn z_onto(n: [f64; 3]) -> [f64; 4] {
    let (a, b) = (nalgebra::Vector3::z(), nalgebra::Vector3::from(n));
    let q = nalgebra::UnitQuaternion::rotation_between(&a, &b).unwrap_or_else(|| {
        nalgebra::UnitQuaternion::from_euler_angles(std::f64::consts::PI, 0.0, 0.0)
    });
    [q.i, q.j, q.k, q.w]
}

impl Recorder {
    /// Starts `out` (written as `out.partial` until [`Recorder::finish`]).
    pub fn create(out: &Path, k: Intrinsics) -> Result<Recorder, IoError> {
        Ok(Recorder {
            o: Out::create(out, &TOPICS)?,
            k,
        })
    }

    fn put<T: serde::Serialize>(&mut self, topic: &str, ns: u64, msg: &T) -> Result<(), IoError> {
        self.o.put(topic, ns, msg)
    }

    /// One frame: its depth and intrinsics, the display picture, the followed hand.
    pub fn frame(
        &mut self,
        f: &Frame,
        picture: Option<(u32, u32, &[u8])>,
        hand: Option<&crate::hand::HandDetection>,
    ) -> Result<(), IoError> {
        let ns = (f.t_ms.max(0.0) * 1e6) as u64;
        let k = self.k;
        self.put("/pointpath/depth", ns, &depth_image(ns, CAMERA_FRAME, f))?;
        self.put(
            "/pointpath/camera_info",
            ns,
            &camera_info(ns, CAMERA_FRAME, &k),
        )?;
        if let Some((w, h, rgb)) = picture {
            self.put(
                "/pointpath/display",
                ns,
                &Image {
                    header: header(ns, CAMERA_FRAME),
                    height: h,
                    width: w,
                    encoding: "rgb8".into(),
                    is_bigendian: 0,
                    step: w * 3,
                    data: Bytes(rgb.to_vec()),
                },
            )?;
        }
        let mut markers = vec![marker(
            ns,
            "hand",
            0,
            0,
            ([0.0; 3], IDENTITY),
            [0.0; 3],
            [0.0; 4],
            vec![],
        )];
        markers[0].action = DELETEALL;
        if let Some(hd) = hand {
            let z = hd.palm_p[2];
            let mut contour: Vec<[f64; 3]> = hd
                .contour
                .iter()
                .map(|&(u, v)| k.deproject(u as f64, v as f64, z))
                .collect();
            if let Some(&first) = contour.first() {
                contour.push(first);
            }
            markers.push(marker(
                ns,
                "hand",
                1,
                LINE_STRIP,
                ([0.0; 3], IDENTITY),
                [0.004, 0.0, 0.0],
                [0.1, 0.9, 0.9, 1.0],
                contour,
            ));
            let r = hd.palm_r_m * 2.0;
            markers.push(marker(
                ns,
                "hand",
                2,
                SPHERE,
                (hd.palm_p, IDENTITY),
                [r, r, r],
                [0.9, 0.9, 0.1, 0.5],
                vec![],
            ));
            if let Some(t) = &hd.pointing {
                markers.push(marker(
                    ns,
                    "hand",
                    3,
                    SPHERE,
                    (t.p, IDENTITY),
                    [0.02, 0.02, 0.02],
                    [1.0, 0.2, 0.2, 1.0],
                    vec![],
                ));
            }
        }
        self.put("/pointpath/hand", ns, &MarkerArray { markers })
    }

    /// Events as log lines (the gate's pauses and resumptions also on `/pointpath/gate`).
    pub fn events(&mut self, events: &[crate::teach::Event]) -> Result<(), IoError> {
        for e in events {
            let ns = (e.t_ms.max(0.0) * 1e6) as u64;
            let level = match e.kind.as_str() {
                "error" => 40,
                "warning" | "paused" => 30,
                _ => 20,
            };
            let log = Log {
                stamp: time(ns),
                level,
                name: "pointpath".into(),
                msg: if e.detail.is_null() {
                    e.kind.clone()
                } else {
                    format!("{} {}", e.kind, e.detail)
                },
                file: String::new(),
                function: String::new(),
                line: 0,
            };
            self.put("/pointpath/events", ns, &log)?;
            if matches!(e.kind.as_str(), "paused" | "resumed") {
                self.put("/pointpath/gate", ns, &log)?;
            }
        }
        Ok(())
    }

    /// What was taught, stamped after the last frame: planes, edge or seam, path.
    pub fn result(
        &mut self,
        r: &crate::teach::run::TeachResult,
        calib: Option<&crate::robot::Transform>,
    ) -> Result<(), IoError> {
        let planes: Vec<(crate::plane::Plane, &[bool])> = r
            .planes
            .iter()
            .map(|p| {
                (
                    crate::plane::Plane {
                        normal: p.normal,
                        d: p.d,
                    },
                    &p.region.mask[..],
                )
            })
            .collect();
        let line = match (&r.seam, &r.edge) {
            (Some(s), _) => s.points(),
            (None, Some(e)) => {
                let s = e.segment(crate::edge::Method::Accurate);
                vec![s.start, s.end]
            }
            _ => Vec::new(),
        };
        self.planes_and_edge(r.normal_frame.as_ref(), &planes, line)?;
        let ns = self.o.last_ns;
        // The path: the seam's waypoints, else the edge's four poses (camera frame first).
        let poses: Vec<crate::robot::pose::Pose> = match (&r.seam_path, &r.path) {
            (Some(sp), _) => sp.waypoints.iter().map(|w| w.pose).collect(),
            (None, Some(p)) => vec![p.approach, p.start, p.end, p.retreat],
            _ => Vec::new(),
        };
        // Base → camera: p_cam = Rᵀ (p − t).
        let to_cam = |p: [f64; 3]| match calib {
            Some(c) => {
                let q = c.r.transpose() * (nalgebra::Vector3::from(p) - c.t);
                [q.x, q.y, q.z]
            }
            None => p,
        };
        let cam: Vec<[f64; 3]> = poses.iter().map(|p| to_cam(p.position)).collect();
        let mut path = Vec::new();
        if !cam.is_empty() {
            path.push(marker(
                ns,
                "path",
                0,
                LINE_STRIP,
                ([0.0; 3], IDENTITY),
                [0.003, 0.0, 0.0],
                [0.2, 1.0, 0.2, 1.0],
                cam,
            ));
        }
        self.put("/pointpath/path", ns, &MarkerArray { markers: path })?;
        if let Some(c) = calib {
            let to_ros = |p: &crate::robot::pose::Pose| Pose {
                position: pt(p.position),
                orientation: Quaternion {
                    x: p.quaternion[0],
                    y: p.quaternion[1],
                    z: p.quaternion[2],
                    w: p.quaternion[3],
                },
            };
            self.put(
                "/pointpath/path_base",
                ns,
                &NavPath {
                    header: header(ns, BASE_FRAME),
                    poses: poses
                        .iter()
                        .map(|p| PoseStamped {
                            header: header(ns, BASE_FRAME),
                            pose: to_ros(p),
                        })
                        .collect(),
                },
            )?;
            self.put(
                "/pointpath/poses",
                ns,
                &PoseArray {
                    header: header(ns, BASE_FRAME),
                    poses: poses.iter().map(to_ros).collect(),
                },
            )?;
            let q = nalgebra::UnitQuaternion::from_matrix(&c.r);
            self.put(
                "/tf_static",
                0,
                &TfMessage {
                    transforms: vec![TransformStamped {
                        header: header(0, BASE_FRAME),
                        child_frame_id: CAMERA_FRAME.into(),
                        transform: Transform {
                            translation: Point {
                                x: c.t.x,
                                y: c.t.y,
                                z: c.t.z,
                            },
                            rotation: Quaternion {
                                x: q.i,
                                y: q.j,
                                z: q.k,
                                w: q.w,
                            },
                        },
                    }],
                },
            )?;
        }
        Ok(())
    }

    /// Planes (flat cubes over their regions) and an edge or seam polyline, stamped after the
    /// last frame.
    pub fn planes_and_edge(
        &mut self,
        nf: Option<&crate::plane::NormalFrame>,
        planes: &[(crate::plane::Plane, &[bool])],
        line: Vec<[f64; 3]>,
    ) -> Result<(), IoError> {
        let ns = self.o.last_ns;
        let markers = match nf {
            Some(nf) => planes
                .iter()
                .enumerate()
                .filter_map(|(i, (p, m))| plane_marker(ns, i as i32, nf, p, m))
                .collect(),
            None => Vec::new(),
        };
        self.put("/pointpath/planes", ns, &MarkerArray { markers })?;
        let mut edge = Vec::new();
        if !line.is_empty() {
            edge.push(marker(
                ns,
                "edge",
                0,
                LINE_STRIP,
                ([0.0; 3], IDENTITY),
                [0.006, 0.0, 0.0],
                [1.0, 0.5, 0.0, 1.0],
                line.clone(),
            ));
            edge.push(marker(
                ns,
                "edge",
                1,
                SPHERE_LIST,
                ([0.0; 3], IDENTITY),
                [0.015, 0.015, 0.015],
                [1.0, 1.0, 1.0, 1.0],
                line,
            ));
        }
        self.put("/pointpath/edge", ns, &MarkerArray { markers: edge })
    }

    /// A log line on `/pointpath/events` at `t_ms`.
    pub fn log(&mut self, t_ms: f64, msg: &str) -> Result<(), IoError> {
        let ns = (t_ms.max(0.0) * 1e6) as u64;
        self.put(
            "/pointpath/events",
            ns,
            &Log {
                stamp: time(ns),
                level: 20,
                name: "pointpath".into(),
                msg: msg.into(),
                file: String::new(),
                function: String::new(),
                line: 0,
            },
        )
    }

    /// Completes the file and moves it into place.
    pub fn finish(self) -> Result<PathBuf, IoError> {
        self.o.finish()
    }
}

/// A flat cube over a saved plane's region: centred on its points, oriented by the plane's
/// normal, as large as their extent along two in-plane axes.
fn plane_marker(
    ns: u64,
    id: i32,
    nf: &crate::plane::NormalFrame,
    plane: &crate::plane::Plane,
    mask: &[bool],
) -> Option<Marker> {
    let pts: Vec<nalgebra::Vector3<f64>> = mask
        .iter()
        .enumerate()
        .filter(|&(i, &m)| m && nf.vertices[i][3] > 0.0)
        .map(|(i, _)| {
            let q = nf.vertices[i];
            nalgebra::Vector3::new(q[0] as f64, q[1] as f64, q[2] as f64)
        })
        .collect();
    if pts.len() < 3 {
        return None;
    }
    let n = nalgebra::Vector3::from(plane.normal).normalize();
    let q = z_onto([n.x, n.y, n.z]);
    let rot = nalgebra::UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(
        q[3], q[0], q[1], q[2],
    ));
    let (ax, ay) = (rot * nalgebra::Vector3::x(), rot * nalgebra::Vector3::y());
    let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
    let c0 = pts[0];
    for x in &pts {
        let d = x - c0;
        for (k, a) in [ax, ay].iter().enumerate() {
            let t = d.dot(a);
            lo[k] = lo[k].min(t);
            hi[k] = hi[k].max(t);
        }
    }
    let mid = c0 + ax * (lo[0] + hi[0]) / 2.0 + ay * (lo[1] + hi[1]) / 2.0;
    // Onto the plane.
    let mid = mid - n * (n.dot(&mid) + plane.d);
    let hue = [
        [0.2, 0.5, 1.0],
        [1.0, 0.4, 0.4],
        [0.4, 1.0, 0.4],
        [1.0, 0.9, 0.3],
        [0.8, 0.4, 1.0],
    ][id as usize % 5];
    Some(marker(
        ns,
        "planes",
        id,
        CUBE,
        ([mid.x, mid.y, mid.z], q),
        [hi[0] - lo[0], hi[1] - lo[1], 0.002],
        [hue[0], hue[1], hue[2], 0.5],
        vec![],
    ))
}

/// The topics of a recording written by `pointpath convert`, as the Azure Kinect ROS driver
/// names them (so that pointpath, and the driver's own tools, read it back with the skeleton).
const RECORDING_TOPICS: [(&str, &str); 3] = [
    ("/depth/image_raw", "sensor_msgs/msg/Image"),
    ("/depth/camera_info", "sensor_msgs/msg/CameraInfo"),
    ("/body_tracking_data", "visualization_msgs/msg/MarkerArray"),
];

/// Writes frames as a ROS 2 recording: depth (16UC1), CameraInfo, and the bodies as the Azure
/// Kinect ROS driver's MarkerArray (one sphere per joint, `id = body × 100 + k4abt joint`; joints
/// without a k4abt counterpart and joints not tracked are left out). Frame times are the header
/// stamps and log times, from 0.
pub struct RecordingWriter {
    o: Out,
    k: Intrinsics,
}

impl RecordingWriter {
    pub fn create(out: &Path, k: Intrinsics) -> Result<RecordingWriter, IoError> {
        Ok(RecordingWriter {
            o: Out::create(out, &RECORDING_TOPICS)?,
            k,
        })
    }

    pub fn write(&mut self, f: &Frame) -> Result<(), IoError> {
        let ns = (f.t_ms.max(0.0) * 1e6).round() as u64;
        let k = self.k;
        let frame = "depth_camera_link";
        self.o
            .put("/depth/image_raw", ns, &depth_image(ns, frame, f))?;
        self.o
            .put("/depth/camera_info", ns, &camera_info(ns, frame, &k))?;
        let markers = body_markers(ns, frame, f);
        self.o
            .put("/body_tracking_data", ns, &MarkerArray { markers })
    }

    pub fn finish(self) -> Result<PathBuf, IoError> {
        self.o.finish()
    }
}

/// A frame's bodies as the Azure Kinect ROS driver's markers: a sphere per joint,
/// `id = body × 100 + k4abt joint`, joints without a counterpart or not tracked left out.
pub(crate) fn body_markers(ns: u64, frame: &str, f: &Frame) -> Vec<Marker> {
    let mut markers = Vec::new();
    for b in &f.bodies {
        for (j, name) in super::ros::K4ABT_TO_KINECT_V2 {
            let Some(p) = b.tracked(name) else { continue };
            let mut m = marker(
                ns,
                "",
                (b.id * 100 + j as u32) as i32,
                SPHERE,
                (p.p, IDENTITY),
                [0.05, 0.05, 0.05],
                [0.9, 0.3, 0.3, 1.0],
                vec![],
            );
            m.header.frame_id = frame.into();
            m.lifetime = Time {
                sec: 0,
                nanosec: 250_000_000,
            };
            markers.push(m);
        }
    }
    markers
}

/// A frame's depth as a 16UC1 Image (millimetres, little-endian).
pub(crate) fn depth_image(ns: u64, frame: &str, f: &Frame) -> Image {
    let mut data = Vec::with_capacity(f.depth.len() * 2);
    for d in &f.depth {
        data.extend_from_slice(&d.to_le_bytes());
    }
    Image {
        header: header(ns, frame),
        height: f.height,
        width: f.width,
        encoding: "16UC1".into(),
        is_bigendian: 0,
        step: f.width * 2,
        data: Bytes(data),
    }
}

/// A CameraInfo for pinhole intrinsics `k` (no distortion).
pub(crate) fn camera_info(ns: u64, frame: &str, k: &Intrinsics) -> CameraInfo {
    CameraInfo {
        header: header(ns, frame),
        height: k.height,
        width: k.width,
        distortion_model: "plumb_bob".into(),
        d: vec![0.0; 5],
        k: [k.fx, 0.0, k.cx, 0.0, k.fy, k.cy, 0.0, 0.0, 1.0],
        r: [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0],
        p: [
            k.fx, 0.0, k.cx, 0.0, 0.0, k.fy, k.cy, 0.0, 0.0, 0.0, 1.0, 0.0,
        ],
        binning_x: 0,
        binning_y: 0,
        roi: RegionOfInterest {
            x_offset: 0,
            y_offset: 0,
            height: 0,
            width: 0,
            do_rectify: false,
        },
    }
}
