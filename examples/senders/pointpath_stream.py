"""pointpath-stream/1 for camera senders: the one module every sender in this folder uses.

Writes the stream that `pointpath teach --listen HOST:PORT` (or `--listen -`) reads:

    header:  b"PPSTREAM", u32 version = 1, u32 n, n bytes of JSON intrinsics
             {"width","height","fx","fy","cx","cy"}
    frame:   b"PPFR", u32 index, f64 t_ms, u32 depth_bytes (= width*height*2),
             u32 bodies_bytes (<= 1 MiB), the depth as u16 millimetres row-major (0 = no data),
             the bodies as JSON ([] for none; joints named as Kinect v2's, metres, optical
             camera frame: x right, y down, z forward)

all integers little-endian. Standard library only; Pillow, when installed, decodes depth PNGs
faster in --replay. `--replay SESSION` sends a pointpath session recording instead of a
camera, so the part of every sender that needs no camera is tested (tests/senders.rs).
"""

import argparse
import json
import os
import socket
import struct
import sys
import time
import zlib

STREAM_MAGIC = b"PPSTREAM"
FRAME_MAGIC = b"PPFR"
STREAM_VERSION = 1
MAX_BODIES_BYTES = 1 << 20

# The 25 Kinect v2 joint names (pointpath's skeleton).
JOINT_NAMES = [
    "SpineBase", "SpineMid", "Neck", "Head", "ShoulderLeft", "ElbowLeft", "WristLeft",
    "HandLeft", "ShoulderRight", "ElbowRight", "WristRight", "HandRight", "HipLeft",
    "KneeLeft", "AnkleLeft", "FootLeft", "HipRight", "KneeRight", "AnkleRight", "FootRight",
    "SpineShoulder", "HandTipLeft", "ThumbLeft", "HandTipRight", "ThumbRight",
]
STATES = ("tracked", "inferred", "not_tracked")


class StreamError(Exception):
    """A frame or header that the receiver would reject."""


def intrinsics(width, height, fx, fy, cx, cy):
    """The header's camera, checked."""
    k = {"width": int(width), "height": int(height), "fx": float(fx), "fy": float(fy),
         "cx": float(cx), "cy": float(cy)}
    if k["width"] <= 0 or k["height"] <= 0 or not (k["fx"] > 0 and k["fy"] > 0):
        raise StreamError("intrinsics need a positive size and focal lengths: %r" % (k,))
    return k


def body(body_id, joints):
    """A body from {joint name: (x, y, z metres, state)}; unknown names are an error."""
    out = {}
    for name, (x, y, z, state) in joints.items():
        if name not in JOINT_NAMES:
            raise StreamError("unknown joint %r (pointpath uses Kinect v2's names)" % name)
        if state not in STATES:
            raise StreamError("joint %s: state %r is not one of %s" % (name, state, STATES))
        out[name] = {"p": [float(x), float(y), float(z)], "state": state}
    return {"id": int(body_id), "joints": out}


class StreamWriter:
    """Writes the header on creation, then one frame per call to frame()."""

    def __init__(self, out, k):
        self.out = out
        self.k = k
        head = json.dumps(k).encode()
        self.out.write(STREAM_MAGIC + struct.pack("<II", STREAM_VERSION, len(head)) + head)
        self.frames = 0

    def frame(self, index, t_ms, depth, bodies=()):
        """depth: bytes of little-endian u16, an array('H'), or a numpy uint16 array."""
        if hasattr(depth, "astype"):  # numpy
            depth = depth.astype("<u2", copy=False).tobytes()
        elif not isinstance(depth, (bytes, bytearray, memoryview)):
            if sys.byteorder != "little":
                depth = type(depth)(depth)
                depth.byteswap()
            depth = depth.tobytes()
        want = self.k["width"] * self.k["height"] * 2
        if len(depth) != want:
            raise StreamError("frame %d: %d depth bytes, the camera's %dx%d needs %d"
                              % (index, len(depth), self.k["width"], self.k["height"], want))
        t_ms = float(t_ms)
        if t_ms != t_ms or t_ms in (float("inf"), float("-inf")):
            raise StreamError("frame %d: timestamp %r is not finite" % (index, t_ms))
        js = json.dumps(list(bodies)).encode()
        if len(js) > MAX_BODIES_BYTES:
            raise StreamError("frame %d: %d bytes of bodies, at most %d"
                              % (index, len(js), MAX_BODIES_BYTES))
        self.out.write(FRAME_MAGIC + struct.pack("<IdII", index, t_ms, len(depth), len(js)))
        self.out.write(depth)
        self.out.write(js)
        self.frames += 1


class _Socket:
    def __init__(self, s):
        self.s = s

    def write(self, b):
        self.s.sendall(b)

    def flush(self):
        pass

    def close(self):
        self.s.close()


def open_output(to, wait_s=30.0):
    """'-': standard output; 'HOST:PORT': a TCP connection (retried while teach starts)."""
    if to == "-":
        return sys.stdout.buffer
    host, _, port = to.rpartition(":")
    if not host or not port.isdigit():
        raise StreamError("--to %r: give HOST:PORT or -" % to)
    t0 = time.monotonic()
    while True:
        try:
            s = socket.create_connection((host, int(port)), timeout=10)
            s.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
            return _Socket(s)
        except OSError as e:
            if time.monotonic() - t0 > wait_s:
                raise StreamError("--to %s: cannot connect: %s" % (to, e))
            time.sleep(0.05)


def _paeth(a, b, c):
    p = a + b - c
    pa, pb, pc = abs(p - a), abs(p - b), abs(p - c)
    if pa <= pb and pa <= pc:
        return a
    return b if pb <= pc else c


def decode_png16(data, name="png"):
    """A 16-bit greyscale PNG as (width, height, little-endian u16 bytes), standard library only."""
    if data[:8] != b"\x89PNG\r\n\x1a\n":
        raise StreamError("%s: not a PNG" % name)
    pos, idat, ihdr = 8, [], None
    while pos + 8 <= len(data):
        n, kind = struct.unpack(">I4s", data[pos:pos + 8])
        body_ = data[pos + 8:pos + 8 + n]
        if len(body_) != n:
            raise StreamError("%s: truncated" % name)
        if kind == b"IHDR":
            ihdr = struct.unpack(">IIBBBBB", body_)
        elif kind == b"IDAT":
            idat.append(body_)
        elif kind == b"IEND":
            break
        pos += 12 + n
    if ihdr is None:
        raise StreamError("%s: no IHDR" % name)
    w, h, bits, colour, _, _, interlace = ihdr
    if bits != 16 or colour != 0 or interlace != 0:
        raise StreamError("%s: not 16-bit greyscale, non-interlaced (bits %d, colour type %d)"
                          % (name, bits, colour))
    raw = zlib.decompress(b"".join(idat))
    stride, bpp = w * 2, 2
    if len(raw) != h * (stride + 1):
        raise StreamError("%s: %d bytes of pixel data, %dx%d needs %d"
                          % (name, len(raw), w, h, h * (stride + 1)))
    prev = bytearray(stride)
    out = bytearray()
    for y in range(h):
        f = raw[y * (stride + 1)]
        row = bytearray(raw[y * (stride + 1) + 1:(y + 1) * (stride + 1)])
        if f == 1:
            for i in range(bpp, stride):
                row[i] = (row[i] + row[i - bpp]) & 255
        elif f == 2:
            row = bytearray((a + b) & 255 for a, b in zip(row, prev))
        elif f == 3:
            for i in range(stride):
                left = row[i - bpp] if i >= bpp else 0
                row[i] = (row[i] + ((left + prev[i]) >> 1)) & 255
        elif f == 4:
            for i in range(bpp):
                row[i] = (row[i] + prev[i]) & 255
            for i in range(bpp, stride):
                a, b, c = row[i - bpp], prev[i], prev[i - bpp]
                p = a + b - c
                pa, pb, pc = abs(p - a), abs(p - b), abs(p - c)
                row[i] = (row[i] + (a if pa <= pb and pa <= pc else b if pb <= pc else c)) & 255
        elif f != 0:
            raise StreamError("%s: row %d has filter type %d" % (name, y, f))
        out += row
        prev = row
    # PNG stores big-endian samples.
    out[0::2], out[1::2] = out[1::2], out[0::2]
    return w, h, bytes(out)


def read_depth_png(path):
    """A depth PNG as (width, height, little-endian u16 bytes); Pillow when installed."""
    with open(path, "rb") as f:
        data = f.read()
    if not os.environ.get("POINTPATH_STREAM_PURE_PNG"):
        try:
            import io
            from PIL import Image
            im = Image.open(io.BytesIO(data))
            if im.mode in ("I;16", "I;16B", "I;16L", "I"):
                im = im.convert("I;16") if im.mode != "I;16" else im
                return im.width, im.height, im.tobytes()
        except ImportError:
            pass
    return decode_png16(data, path)


def session_frames(session):
    """(intrinsics, frames) of a pointpath session directory; frames yields
    (index, t_ms, depth bytes, bodies)."""
    path = os.path.join(session, "session.json")
    try:
        with open(path) as f:
            doc = json.load(f)
    except (OSError, ValueError) as e:
        raise StreamError("%s: %s" % (path, e))
    if doc.get("format") != "pointpath-session/1":
        raise StreamError("%s: format %r, expected pointpath-session/1" % (path, doc.get("format")))
    ki = doc["intrinsics"]
    k = intrinsics(ki["width"], ki["height"], ki["fx"], ki["fy"], ki["cx"], ki["cy"])

    def frames():
        for e in doc["frames"]:
            w, h, depth = read_depth_png(os.path.join(session, e["depth"]))
            if (w, h) != (k["width"], k["height"]):
                raise StreamError("%s: %dx%d, the session's camera is %dx%d"
                                  % (e["depth"], w, h, k["width"], k["height"]))
            yield e["index"], e["t_ms"], depth, e.get("bodies", [])

    return k, frames()


def send(k, frames, to, realtime=False):
    """Sends (index, t_ms, depth, bodies) frames; with realtime, each at its timestamp after the
    first's. Returns the number sent."""
    out = open_output(to)
    w = StreamWriter(out, k)
    t0, first = time.monotonic(), None
    for index, t_ms, depth, bodies in frames:
        if realtime:
            first = t_ms if first is None else first
            wait = (t_ms - first) / 1000.0 - (time.monotonic() - t0)
            if wait > 0:
                time.sleep(wait)
        w.frame(index, t_ms, depth, bodies)
    out.flush()
    return w.frames


def parser(camera):
    """The command line every sender shares: --to, --replay, --realtime, --seconds."""
    p = argparse.ArgumentParser(
        description="Stream %s depth (and bodies where the camera tracks them) to "
                    "`pointpath teach --listen`, as pointpath-stream/1." % camera)
    p.add_argument("--to", required=True, help="HOST:PORT of `pointpath teach --listen`, or - for standard output")
    p.add_argument("--replay", metavar="SESSION", help="send this pointpath session recording instead of the camera")
    p.add_argument("--realtime", action="store_true", help="with --replay: send each frame at its timestamp")
    p.add_argument("--seconds", type=float, default=0.0, help="stop after this long (0: until Ctrl-C)")
    return p


# Azure Kinect Body Tracking's 32 joints (k4abt_joint_id_t order) → pointpath's names; the
# face joints (nose, eyes, ears) and clavicles have no Kinect v2 counterpart.
K4ABT_TO_KINECT_V2 = {
    0: "SpineBase", 1: "SpineMid", 2: "SpineShoulder", 3: "Neck", 5: "ShoulderLeft",
    6: "ElbowLeft", 7: "WristLeft", 8: "HandLeft", 9: "HandTipLeft", 10: "ThumbLeft",
    12: "ShoulderRight", 13: "ElbowRight", 14: "WristRight", 15: "HandRight",
    16: "HandTipRight", 17: "ThumbRight", 18: "HipLeft", 19: "KneeLeft", 20: "AnkleLeft",
    21: "FootLeft", 22: "HipRight", 23: "KneeRight", 24: "AnkleRight", 25: "FootRight",
    26: "Head",
}
# k4abt_joint_confidence_level_t: none, low, medium, high.
K4ABT_STATES = ("not_tracked", "inferred", "tracked", "tracked")


def k4abt_body(body_id, joints):
    """A body from Azure Kinect Body Tracking joints: 32 (x, y, z millimetres in the depth
    camera's frame, confidence level 0..3). That frame is already pointpath's optical one."""
    if len(joints) != 32:
        raise StreamError("body %d: %d joints, Azure Kinect Body Tracking has 32" % (body_id, len(joints)))
    out = {}
    for i, name in K4ABT_TO_KINECT_V2.items():
        x, y, z, conf = joints[i]
        out[name] = (x / 1000.0, y / 1000.0, z / 1000.0, K4ABT_STATES[max(0, min(3, int(conf)))])
    return body(body_id, out)


def run(camera, capture, argv=None, options=None):
    """Parses the command line (options(parser) adds the camera's own arguments); replays a
    session or runs capture(args) -> (k, frames)."""
    p = parser(camera)
    if options:
        options(p)
    args = p.parse_args(argv)
    try:
        if args.replay:
            k, frames = session_frames(args.replay)
            realtime = args.realtime
        else:
            k, frames = capture(args)
            realtime = False  # a camera delivers at its own rate
        n = send(k, frames, args.to, realtime)
        print("%s sender: sent %d frames to %s" % (camera, n, args.to), file=sys.stderr)
        return 0
    except StreamError as e:
        print("%s sender: error: %s" % (camera, e), file=sys.stderr)
        return 2
    except (BrokenPipeError, ConnectionError) as e:
        print("%s sender: the receiver went away: %s" % (camera, e), file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        return 130


def until(seconds):
    """A clock for capture loops: True while `seconds` (0: forever) have not passed."""
    t0 = time.monotonic()
    return lambda: seconds <= 0 or time.monotonic() - t0 < seconds
