//! The ROS 2 messages pointpath reads and writes, as serde structs in field order (CDR is
//! positional), with their `ros2msg` schema texts for MCAP (so that Foxglove decodes them
//! without a ROS install).

use serde::{Deserialize, Serialize};

#[derive(Serialize, Deserialize)]
pub struct Time {
    pub sec: i32,
    pub nanosec: u32,
}

#[derive(Serialize, Deserialize)]
pub struct Header {
    pub stamp: Time,
    pub frame_id: String,
}

/// A CDR byte sequence read and written in one piece.
#[derive(Default)]
pub struct Bytes(pub Vec<u8>);

impl Serialize for Bytes {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_bytes(&self.0)
    }
}

impl<'de> Deserialize<'de> for Bytes {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> serde::de::Visitor<'de> for V {
            type Value = Bytes;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("a byte sequence")
            }
            fn visit_byte_buf<E>(self, v: Vec<u8>) -> Result<Bytes, E> {
                Ok(Bytes(v))
            }
            fn visit_bytes<E>(self, v: &[u8]) -> Result<Bytes, E> {
                Ok(Bytes(v.to_vec()))
            }
            fn visit_seq<A: serde::de::SeqAccess<'de>>(self, mut a: A) -> Result<Bytes, A::Error> {
                let mut v = Vec::with_capacity(a.size_hint().unwrap_or(0).min(1 << 26));
                while let Some(b) = a.next_element::<u8>()? {
                    v.push(b);
                }
                Ok(Bytes(v))
            }
        }
        d.deserialize_byte_buf(V)
    }
}

/// `sensor_msgs/Image`; `H` is the header (ROS 2's [`Header`], ROS 1's [`Header1`]).
#[derive(Serialize, Deserialize)]
pub struct Image<H = Header> {
    pub header: H,
    pub height: u32,
    pub width: u32,
    pub encoding: String,
    pub is_bigendian: u8,
    pub step: u32,
    pub data: Bytes,
}

#[derive(Serialize, Deserialize)]
pub struct RegionOfInterest {
    pub x_offset: u32,
    pub y_offset: u32,
    pub height: u32,
    pub width: u32,
    pub do_rectify: bool,
}

/// `sensor_msgs/CameraInfo`; `H` as for [`Image`].
#[derive(Serialize, Deserialize)]
pub struct CameraInfo<H = Header> {
    pub header: H,
    pub height: u32,
    pub width: u32,
    pub distortion_model: String,
    pub d: Vec<f64>,
    pub k: [f64; 9],
    pub r: [f64; 9],
    pub p: [f64; 12],
    pub binning_x: u32,
    pub binning_y: u32,
    pub roi: RegionOfInterest,
}

#[derive(Serialize, Deserialize)]
pub struct Point {
    pub x: f64,
    pub y: f64,
    pub z: f64,
}

#[derive(Serialize, Deserialize)]
pub struct Quaternion {
    pub x: f64,
    pub y: f64,
    pub z: f64,
    pub w: f64,
}

#[derive(Serialize, Deserialize)]
pub struct Pose {
    pub position: Point,
    pub orientation: Quaternion,
}

#[derive(Serialize, Deserialize)]
pub struct Color {
    pub r: f32,
    pub g: f32,
    pub b: f32,
    pub a: f32,
}

#[derive(Serialize, Deserialize)]
pub struct CompressedImage {
    pub header: Header,
    pub format: String,
    pub data: Bytes,
}

#[derive(Serialize, Deserialize)]
pub struct Uv {
    pub u: f32,
    pub v: f32,
}

#[derive(Serialize, Deserialize)]
pub struct MeshFile {
    pub filename: String,
    pub data: Bytes,
}

/// `visualization_msgs/msg/Marker` as ROS 2 Humble and later define it (with the texture and
/// mesh-file fields).
#[derive(Serialize, Deserialize)]
pub struct Marker {
    pub header: Header,
    pub ns: String,
    pub id: i32,
    pub kind: i32,
    pub action: i32,
    pub pose: Pose,
    pub scale: Point,
    pub color: Color,
    pub lifetime: Time,
    pub frame_locked: bool,
    pub points: Vec<Point>,
    pub colors: Vec<Color>,
    pub texture_resource: String,
    pub texture: CompressedImage,
    pub uv_coordinates: Vec<Uv>,
    pub text: String,
    pub mesh_resource: String,
    pub mesh_file: MeshFile,
    pub mesh_use_embedded_materials: bool,
}

/// The same before Humble (Foxy, Galactic): no texture or mesh-file fields.
#[derive(Serialize, Deserialize)]
pub struct MarkerFoxy<H = Header> {
    pub header: H,
    pub ns: String,
    pub id: i32,
    pub kind: i32,
    pub action: i32,
    pub pose: Pose,
    pub scale: Point,
    pub color: Color,
    pub lifetime: Time,
    pub frame_locked: bool,
    pub points: Vec<Point>,
    pub colors: Vec<Color>,
    pub text: String,
    pub mesh_resource: String,
    pub mesh_use_embedded_materials: bool,
}

/// `visualization_msgs/msg/MarkerArray`.
#[derive(Serialize, Deserialize)]
pub struct MarkerArray {
    pub markers: Vec<Marker>,
}

/// `rcl_interfaces/msg/Log` (Foxglove's log panel).
#[derive(Serialize, Deserialize)]
pub struct Log {
    pub stamp: Time,
    pub level: u8,
    pub name: String,
    pub msg: String,
    pub file: String,
    pub function: String,
    pub line: u32,
}

#[derive(Serialize, Deserialize)]
pub struct PoseStamped {
    pub header: Header,
    pub pose: Pose,
}

/// `nav_msgs/msg/Path`.
#[derive(Serialize, Deserialize)]
pub struct NavPath {
    pub header: Header,
    pub poses: Vec<PoseStamped>,
}

/// `geometry_msgs/msg/PoseArray`.
#[derive(Serialize, Deserialize)]
pub struct PoseArray {
    pub header: Header,
    pub poses: Vec<Pose>,
}

#[derive(Serialize, Deserialize)]
pub struct Transform {
    pub translation: Point,
    pub rotation: Quaternion,
}

#[derive(Serialize, Deserialize)]
pub struct TransformStamped {
    pub header: Header,
    pub child_frame_id: String,
    pub transform: Transform,
}

/// `tf2_msgs/msg/TFMessage`.
#[derive(Serialize, Deserialize)]
pub struct TfMessage {
    pub transforms: Vec<TransformStamped>,
}

const SEP: &str =
    "================================================================================\n";

/// A `ros2msg` schema: the message's own definition, then each dependency after a separator.
fn msgdef(main: &str, deps: &[(&str, &str)]) -> String {
    let mut s = main.to_string();
    for (name, text) in deps {
        s += SEP;
        s += &format!("MSG: {name}\n{text}");
    }
    s
}

const TIME: &str = "int32 sec\nuint32 nanosec\n";
const HEADER: &str = "builtin_interfaces/Time stamp\nstring frame_id\n";
const POINT: &str = "float64 x\nfloat64 y\nfloat64 z\n";
const QUATERNION: &str = "float64 x\nfloat64 y\nfloat64 z\nfloat64 w\n";
const POSE: &str = "geometry_msgs/Point position\ngeometry_msgs/Quaternion orientation\n";

/// The schema text of a message type pointpath writes.
pub fn schema(name: &str) -> Option<String> {
    let header = [
        ("std_msgs/Header", HEADER),
        ("builtin_interfaces/Time", TIME),
    ];
    let pose = [
        ("geometry_msgs/Pose", POSE),
        ("geometry_msgs/Point", POINT),
        ("geometry_msgs/Quaternion", QUATERNION),
    ];
    Some(match name {
        "sensor_msgs/msg/Image" => msgdef(
            "std_msgs/Header header\nuint32 height\nuint32 width\nstring encoding\nuint8 is_bigendian\nuint32 step\nuint8[] data\n",
            &header,
        ),
        "sensor_msgs/msg/CameraInfo" => msgdef(
            "std_msgs/Header header\nuint32 height\nuint32 width\nstring distortion_model\nfloat64[] d\nfloat64[9] k\nfloat64[9] r\nfloat64[12] p\nuint32 binning_x\nuint32 binning_y\nsensor_msgs/RegionOfInterest roi\n",
            &[
                header[0],
                header[1],
                (
                    "sensor_msgs/RegionOfInterest",
                    "uint32 x_offset\nuint32 y_offset\nuint32 height\nuint32 width\nbool do_rectify\n",
                ),
            ],
        ),
        "visualization_msgs/msg/MarkerArray" => msgdef(
            "visualization_msgs/Marker[] markers\n",
            &[
                (
                    "visualization_msgs/Marker",
                    "std_msgs/Header header\nstring ns\nint32 id\nint32 type\nint32 action\ngeometry_msgs/Pose pose\ngeometry_msgs/Vector3 scale\nstd_msgs/ColorRGBA color\nbuiltin_interfaces/Duration lifetime\nbool frame_locked\ngeometry_msgs/Point[] points\nstd_msgs/ColorRGBA[] colors\nstring texture_resource\nsensor_msgs/CompressedImage texture\nvisualization_msgs/UVCoordinate[] uv_coordinates\nstring text\nstring mesh_resource\nvisualization_msgs/MeshFile mesh_file\nbool mesh_use_embedded_materials\n",
                ),
                header[0],
                header[1],
                ("builtin_interfaces/Duration", TIME),
                pose[0],
                pose[1],
                pose[2],
                ("geometry_msgs/Vector3", POINT),
                ("std_msgs/ColorRGBA", "float32 r\nfloat32 g\nfloat32 b\nfloat32 a\n"),
                (
                    "sensor_msgs/CompressedImage",
                    "std_msgs/Header header\nstring format\nuint8[] data\n",
                ),
                ("visualization_msgs/UVCoordinate", "float32 u\nfloat32 v\n"),
                ("visualization_msgs/MeshFile", "string filename\nuint8[] data\n"),
            ],
        ),
        "rcl_interfaces/msg/Log" => msgdef(
            "byte DEBUG=10\nbyte INFO=20\nbyte WARN=30\nbyte ERROR=40\nbyte FATAL=50\nbuiltin_interfaces/Time stamp\nuint8 level\nstring name\nstring msg\nstring file\nstring function\nuint32 line\n",
            &[("builtin_interfaces/Time", TIME)],
        ),
        "nav_msgs/msg/Path" => msgdef(
            "std_msgs/Header header\ngeometry_msgs/PoseStamped[] poses\n",
            &[
                ("geometry_msgs/PoseStamped", "std_msgs/Header header\ngeometry_msgs/Pose pose\n"),
                header[0],
                header[1],
                pose[0],
                pose[1],
                pose[2],
            ],
        ),
        "geometry_msgs/msg/PoseArray" => msgdef(
            "std_msgs/Header header\ngeometry_msgs/Pose[] poses\n",
            &[header[0], header[1], pose[0], pose[1], pose[2]],
        ),
        "tf2_msgs/msg/TFMessage" => msgdef(
            "geometry_msgs/TransformStamped[] transforms\n",
            &[
                (
                    "geometry_msgs/TransformStamped",
                    "std_msgs/Header header\nstring child_frame_id\ngeometry_msgs/Transform transform\n",
                ),
                header[0],
                header[1],
                (
                    "geometry_msgs/Transform",
                    "geometry_msgs/Vector3 translation\ngeometry_msgs/Quaternion rotation\n",
                ),
                ("geometry_msgs/Vector3", POINT),
                pose[2],
            ],
        ),
        _ => return None,
    })
}

/// ROS 1 `std_msgs/Header` (with its sequence number; `time` is two u32, read as [`Time`]).
#[derive(Serialize, Deserialize)]
pub struct Header1 {
    pub seq: u32,
    pub stamp: Time,
    pub frame_id: String,
}

/// ROS 1 `sensor_msgs/Image`.
pub type Image1 = Image<Header1>;
/// ROS 1 `sensor_msgs/CameraInfo`.
pub type CameraInfo1 = CameraInfo<Header1>;
/// ROS 1 `visualization_msgs/Marker` (Noetic: as ROS 2 before Humble).
pub type Marker1 = MarkerFoxy<Header1>;
