#!/usr/bin/env python3
"""ROS 2 MCAP recordings written by an independent writer (the `mcap` and `mcap-ros2-support`
Python packages, not pointpath), from a pointpath session directory.

    make_ros.py fixtures SESSION OUTDIR   the small test fixtures (10 frames, every 4th pixel)
    make_ros.py session SESSION OUT.mcap [--encoding 16UC1|32FC1]   a whole session, full size

Topics, as the Azure Kinect ROS driver names them: /depth/image_raw (sensor_msgs/msg/Image),
/depth/camera_info (sensor_msgs/msg/CameraInfo), /body_tracking_data
(visualization_msgs/msg/MarkerArray: one sphere per joint, id = body * 100 + k4abt joint, in
metres in the depth camera's optical frame; joints that are not tracked are left out).
Chunks are zstd-compressed with CRCs (plain16.mcap: uncompressed). realsense.bag is a ROS 1
bag in the RealSense viewer's layout, written by `rosbags`.
Needs: pip install mcap mcap-ros2-support rosbags numpy
"""
import argparse
import json
import os
import struct
import sys

sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "..", "..", "examples", "senders"))
from pointpath_stream import read_depth_png  # noqa: E402

from mcap.writer import CompressionType  # noqa: E402
from mcap_ros2.writer import Writer  # noqa: E402

TIME = "int32 sec\nuint32 nanosec\n"
HEADER = "builtin_interfaces/Time stamp\nstring frame_id\n"
SEP = "=" * 80 + "\n"


def msgdef(main, deps):
    return main + "".join(SEP + "MSG: %s\n%s" % (n, t) for n, t in deps)


IMAGE = msgdef(
    "std_msgs/Header header\nuint32 height\nuint32 width\nstring encoding\nuint8 is_bigendian\n"
    "uint32 step\nuint8[] data\n",
    [("std_msgs/Header", HEADER), ("builtin_interfaces/Time", TIME)],
)
CAMERA_INFO = msgdef(
    "std_msgs/Header header\nuint32 height\nuint32 width\nstring distortion_model\nfloat64[] d\n"
    "float64[9] k\nfloat64[9] r\nfloat64[12] p\nuint32 binning_x\nuint32 binning_y\n"
    "sensor_msgs/RegionOfInterest roi\n",
    [
        ("std_msgs/Header", HEADER),
        ("builtin_interfaces/Time", TIME),
        ("sensor_msgs/RegionOfInterest",
         "uint32 x_offset\nuint32 y_offset\nuint32 height\nuint32 width\nbool do_rectify\n"),
    ],
)
MARKER_ARRAY = msgdef(
    "visualization_msgs/Marker[] markers\n",
    [
        ("visualization_msgs/Marker",
         "std_msgs/Header header\nstring ns\nint32 id\nint32 type\nint32 action\n"
         "geometry_msgs/Pose pose\ngeometry_msgs/Vector3 scale\nstd_msgs/ColorRGBA color\n"
         "builtin_interfaces/Duration lifetime\nbool frame_locked\ngeometry_msgs/Point[] points\n"
         "std_msgs/ColorRGBA[] colors\nstring texture_resource\n"
         "sensor_msgs/CompressedImage texture\nvisualization_msgs/UVCoordinate[] uv_coordinates\n"
         "string text\nstring mesh_resource\nvisualization_msgs/MeshFile mesh_file\n"
         "bool mesh_use_embedded_materials\n"),
        ("std_msgs/Header", HEADER),
        ("builtin_interfaces/Time", TIME),
        ("builtin_interfaces/Duration", TIME),
        ("geometry_msgs/Pose", "geometry_msgs/Point position\ngeometry_msgs/Quaternion orientation\n"),
        ("geometry_msgs/Point", "float64 x\nfloat64 y\nfloat64 z\n"),
        ("geometry_msgs/Quaternion", "float64 x\nfloat64 y\nfloat64 z\nfloat64 w\n"),
        ("geometry_msgs/Vector3", "float64 x\nfloat64 y\nfloat64 z\n"),
        ("std_msgs/ColorRGBA", "float32 r\nfloat32 g\nfloat32 b\nfloat32 a\n"),
        ("sensor_msgs/CompressedImage", "std_msgs/Header header\nstring format\nuint8[] data\n"),
        ("visualization_msgs/UVCoordinate", "float32 u\nfloat32 v\n"),
        ("visualization_msgs/MeshFile", "string filename\nuint8[] data\n"),
    ],
)

# pointpath (Kinect v2) joint names -> Azure Kinect Body Tracking joint ids.
KINECT_V2_TO_K4ABT = {
    "SpineBase": 0, "SpineMid": 1, "SpineShoulder": 2, "Neck": 3, "ShoulderLeft": 5,
    "ElbowLeft": 6, "WristLeft": 7, "HandLeft": 8, "HandTipLeft": 9, "ThumbLeft": 10,
    "ShoulderRight": 12, "ElbowRight": 13, "WristRight": 14, "HandRight": 15,
    "HandTipRight": 16, "ThumbRight": 17, "HipLeft": 18, "KneeLeft": 19, "AnkleLeft": 20,
    "FootLeft": 21, "HipRight": 22, "KneeRight": 23, "AnkleRight": 24, "FootRight": 25,
    "Head": 26,
}


def header(t_ns, frame="depth_camera_link"):
    return {"stamp": {"sec": t_ns // 1_000_000_000, "nanosec": t_ns % 1_000_000_000},
            "frame_id": frame}


def camera_info(t_ns, w, h, fx, fy, cx, cy):
    return {"header": header(t_ns), "height": h, "width": w, "distortion_model": "plumb_bob",
            "d": [0.0] * 5, "k": [fx, 0.0, cx, 0.0, fy, cy, 0.0, 0.0, 1.0],
            "r": [1.0, 0, 0, 0, 1.0, 0, 0, 0, 1.0], "p": [fx, 0, cx, 0, 0, fy, cy, 0, 0, 0, 1.0, 0],
            "binning_x": 0, "binning_y": 0,
            "roi": {"x_offset": 0, "y_offset": 0, "height": 0, "width": 0, "do_rectify": False}}


def image(t_ns, w, h, mm, encoding="16UC1", big=False):
    """mm: row-major list of millimetre depths."""
    e = ">" if big else "<"
    if encoding in ("16UC1", "mono16"):
        data, step = struct.pack(e + "%dH" % len(mm), *mm), 2 * w
    elif encoding == "32FC1":
        data = struct.pack(e + "%df" % len(mm), *[v / 1000.0 if v else float("nan") for v in mm])
        step = 4 * w
    else:  # rgb8: a colour image where depth is expected
        data, step = bytes(3 * w * h), 3 * w
    return {"header": header(t_ns), "height": h, "width": w, "encoding": encoding,
            "is_bigendian": 1 if big else 0, "step": step, "data": data}


def markers(t_ns, bodies):
    out = []
    for b in bodies:
        for name, j in sorted(b["joints"].items()):
            if name not in KINECT_V2_TO_K4ABT or j["state"] == "not_tracked":
                continue
            x, y, z = j["p"]
            out.append({
                "header": header(t_ns), "ns": "", "id": b["id"] * 100 + KINECT_V2_TO_K4ABT[name],
                "type": 2, "action": 0,
                "pose": {"position": {"x": x, "y": y, "z": z},
                         "orientation": {"x": 0.0, "y": 0.0, "z": 0.0, "w": 1.0}},
                "scale": {"x": 0.05, "y": 0.05, "z": 0.05},
                "color": {"r": 1.0, "g": 0.0, "b": 0.0, "a": 1.0},
                "lifetime": {"sec": 0, "nanosec": 250_000_000}, "frame_locked": False,
                "points": [], "colors": [], "texture_resource": "",
                "texture": {"header": header(0), "format": "", "data": b""},
                "uv_coordinates": [], "text": "", "mesh_resource": "",
                "mesh_file": {"filename": "", "data": b""}, "mesh_use_embedded_materials": False,
            })
    return {"markers": out}


def load_session(session, step=1, limit=None):
    with open(os.path.join(session, "session.json")) as f:
        doc = json.load(f)
    k = doc["intrinsics"]
    frames = []
    for e in doc["frames"][:limit]:
        w, h, raw = read_depth_png(os.path.join(session, e["depth"]))
        mm = struct.unpack("<%dH" % (w * h), raw)
        if step > 1:
            mm = [mm[y * w + x] for y in range(0, h, step) for x in range(0, w, step)]
        frames.append((e["t_ms"], mm, e.get("bodies", [])))
    w, h = (k["width"] + step - 1) // step, (k["height"] + step - 1) // step
    kk = (k["fx"] / step, k["fy"] / step, k["cx"] / step, k["cy"] / step)
    return w, h, kk, frames


T0_NS = 1_700_000_000_000_000_000


def write(path, w, h, kk, frames, encoding="16UC1", big=False, info="ok", bodies=True,
          stamps=None, second_depth=False, compression=CompressionType.ZSTD):
    with open(path, "wb") as f:
        wr = Writer(f, compression=compression)
        s_img = wr.register_msgdef("sensor_msgs/msg/Image", IMAGE)
        s_info = wr.register_msgdef("sensor_msgs/msg/CameraInfo", CAMERA_INFO)
        s_body = wr.register_msgdef("visualization_msgs/msg/MarkerArray", MARKER_ARRAY)
        for i, (t_ms, mm, bs) in enumerate(frames):
            t = T0_NS + int(round((stamps[i] if stamps else t_ms) * 1e6))
            wr.write_message("/depth/image_raw", s_img, image(t, w, h, mm, encoding, big),
                             log_time=t, publish_time=t, sequence=i)
            if second_depth:
                wr.write_message("/other/depth/image_raw", s_img, image(t, w, h, mm),
                                 log_time=t, publish_time=t, sequence=i)
            if info != "none":
                fx, fy, cx, cy = kk if info == "ok" else (0.0, 0.0, 0.0, 0.0)
                wr.write_message("/depth/camera_info", s_info, camera_info(t, w, h, fx, fy, cx, cy),
                                 log_time=t, publish_time=t, sequence=i)
            if bodies:
                wr.write_message("/body_tracking_data", s_body, markers(t, bs),
                                 log_time=t, publish_time=t, sequence=i)
        wr.finish()


def write_realsense_bag(path, w, h, kk, frames, units_m=0.0005):
    """A ROS 1 bag laid out as the RealSense viewer records it (librealsense's rosbag format):
    depth in `units_m` metres per unit on /device_0/sensor_0/Depth_0/image/data (mono16), its
    CameraInfo, the Depth Units option, and a colour stream's CameraInfo beside it. Written by
    the `rosbags` package (ROS 1 serialization, lz4 chunks)."""
    import numpy as np
    from rosbags.rosbag1 import Writer as Bag1
    from rosbags.typesys import Stores, get_typestore
    ts = get_typestore(Stores.ROS1_NOETIC)
    T = ts.types
    Time = T["builtin_interfaces/msg/Time"]
    Hdr = T["std_msgs/msg/Header"]
    Roi = T["sensor_msgs/msg/RegionOfInterest"]
    if os.path.exists(path):
        os.remove(path)
    bag = Bag1(path)
    bag.set_compression(Bag1.CompressionFormat.LZ4)
    bag.open()
    c_ver = bag.add_connection("/file_version", "std_msgs/msg/UInt32", typestore=ts)
    c_img = bag.add_connection("/device_0/sensor_0/Depth_0/image/data", "sensor_msgs/msg/Image", typestore=ts)
    c_inf = bag.add_connection("/device_0/sensor_0/Depth_0/info/camera_info", "sensor_msgs/msg/CameraInfo", typestore=ts)
    c_col = bag.add_connection("/device_0/sensor_1/Color_0/info/camera_info", "sensor_msgs/msg/CameraInfo", typestore=ts)
    c_unit = bag.add_connection("/device_0/sensor_0/option/Depth Units/value", "std_msgs/msg/Float32", typestore=ts)

    def info(t, ww, hh, fx, fy, cx, cy):
        return T["sensor_msgs/msg/CameraInfo"](
            header=Hdr(seq=0, stamp=t, frame_id="0"), height=hh, width=ww,
            distortion_model="Brown Conrady", D=np.zeros(5), K=np.array([fx, 0, cx, 0, fy, cy, 0, 0, 1.0]),
            R=np.eye(3).ravel(), P=np.array([fx, 0, cx, 0, 0, fy, cy, 0, 0, 0, 1.0, 0]),
            binning_x=0, binning_y=0,
            roi=Roi(x_offset=0, y_offset=0, height=0, width=0, do_rectify=False))

    t0 = T0_NS
    st = Time(sec=t0 // 1_000_000_000, nanosec=t0 % 1_000_000_000)
    bag.write(c_ver, t0, ts.serialize_ros1(T["std_msgs/msg/UInt32"](data=3), "std_msgs/msg/UInt32"))
    bag.write(c_unit, t0, ts.serialize_ros1(T["std_msgs/msg/Float32"](data=units_m), "std_msgs/msg/Float32"))
    fx, fy, cx, cy = kk
    bag.write(c_inf, t0, ts.serialize_ros1(info(st, w, h, fx, fy, cx, cy), "sensor_msgs/msg/CameraInfo"))
    bag.write(c_col, t0, ts.serialize_ros1(info(st, 640, 480, 600.0, 600.0, 320.0, 240.0), "sensor_msgs/msg/CameraInfo"))
    for i, (t_ms, mm, _) in enumerate(frames):
        t = t0 + int(round(t_ms * 1e6))
        raw = [int(round(v / (units_m * 1000.0))) for v in mm]
        img = T["sensor_msgs/msg/Image"](
            header=Hdr(seq=i, stamp=Time(sec=t // 1_000_000_000, nanosec=t % 1_000_000_000), frame_id="0"),
            height=h, width=w, encoding="mono16", is_bigendian=0, step=2 * w,
            data=np.frombuffer(struct.pack("<%dH" % len(raw), *raw), dtype=np.uint8))
        bag.write(c_img, t, ts.serialize_ros1(img, "sensor_msgs/msg/Image"))
    bag.close()


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sub = ap.add_subparsers(dest="cmd", required=True)
    a = sub.add_parser("fixtures")
    a.add_argument("session")
    a.add_argument("outdir")
    b = sub.add_parser("session")
    b.add_argument("session")
    b.add_argument("out")
    b.add_argument("--encoding", default="16UC1", choices=["16UC1", "32FC1"])
    o = ap.parse_args()
    if o.cmd == "session":
        w, h, kk, frames = load_session(o.session)
        write(o.out, w, h, kk, frames, o.encoding)
        return
    os.makedirs(o.outdir, exist_ok=True)
    w, h, kk, frames = load_session(o.session, step=4, limit=10)
    p = lambda n: os.path.join(o.outdir, n)  # noqa: E731
    write(p("depth16.mcap"), w, h, kk, frames)
    write(p("depth32.mcap"), w, h, kk, frames, "32FC1", big=True)
    write(p("rgb8.mcap"), w, h, kk, frames[:2], "rgb8", bodies=False)
    write(p("no_info.mcap"), w, h, kk, frames[:2], info="none", bodies=False)
    write(p("zero_info.mcap"), w, h, kk, frames[:2], info="zero", bodies=False)
    stamps = [t for t, _, _ in frames[:4]]
    stamps[2] = stamps[0]  # the third frame goes back in time
    write(p("backwards.mcap"), w, h, kk, frames[:4], bodies=False, stamps=stamps)
    write(p("two_depth.mcap"), w, h, kk, frames[:2], bodies=False, second_depth=True)
    write_realsense_bag(p("realsense.bag"), w, h, kk, frames)
    # Uncompressed chunks, so that a flipped byte fails the chunk's CRC, not decompression.
    write(p("plain16.mcap"), w, h, kk, frames[:2], bodies=False, compression=CompressionType.NONE)


if __name__ == "__main__":
    main()
