"""Unit tests of the senders' shared module (run by tests/senders.rs: python3 -m unittest)."""
import io
import math
import random
import struct
import unittest
import zlib

import pointpath_stream as pps


def encode_png16(w, h, samples, filters):
    """A 16-bit greyscale PNG whose row y uses filter filters[y % len(filters)]."""
    raw = bytearray()
    prev = bytearray(w * 2)
    for y in range(h):
        row = bytearray()
        for v in samples[y * w:(y + 1) * w]:
            row += struct.pack(">H", v)
        f = filters[y % len(filters)]
        out = bytearray(len(row))
        for i in range(len(row)):
            a = row[i - 2] if i >= 2 else 0
            b = prev[i]
            c = prev[i - 2] if i >= 2 else 0
            pred = [0, a, b, (a + b) >> 1, pps._paeth(a, b, c)][f]
            out[i] = (row[i] - pred) & 255
        raw += bytes([f]) + out
        prev = row

    def chunk(kind, data):
        return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data))

    return (b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", w, h, 16, 0, 0, 0, 0))
            + chunk(b"IDAT", zlib.compress(bytes(raw))) + chunk(b"IEND", b""))


class Png(unittest.TestCase):
    def test_every_filter_decodes_to_the_samples(self):
        rng = random.Random(7)
        w, h = 37, 23
        samples = [rng.randrange(0, 65536) if rng.random() < 0.7 else 0 for _ in range(w * h)]
        png = encode_png16(w, h, samples, [0, 1, 2, 3, 4])
        dw, dh, data = pps.decode_png16(png)
        self.assertEqual((dw, dh), (w, h))
        self.assertEqual(list(struct.unpack("<%dH" % (w * h), data)), samples)
        try:
            from PIL import Image
        except ImportError:
            return
        im = Image.open(io.BytesIO(png))
        self.assertEqual(im.convert("I;16").tobytes() if im.mode != "I;16" else im.tobytes(), data)

    def test_bad_pngs_are_named_errors(self):
        with self.assertRaisesRegex(pps.StreamError, "not a PNG"):
            pps.decode_png16(b"GIF89a....", "x.png")
        good = encode_png16(4, 3, list(range(12)), [0])
        with self.assertRaises((pps.StreamError, zlib.error)):
            pps.decode_png16(good[:40], "cut.png")


class Writer(unittest.TestCase):
    k = pps.intrinsics(4, 3, 5.0, 5.0, 2.0, 1.5)

    def test_the_bytes_are_the_documented_layout(self):
        out = io.BytesIO()
        w = pps.StreamWriter(out, self.k)
        depth = struct.pack("<12H", *range(1000, 1012))
        b = pps.body(3, {"HandRight": (0.1, -0.2, 1.5, "tracked")})
        w.frame(7, 233.5, depth, [b])
        buf = out.getvalue()
        self.assertEqual(buf[:8], b"PPSTREAM")
        ver, n = struct.unpack("<II", buf[8:16])
        self.assertEqual(ver, 1)
        import json
        self.assertEqual(json.loads(buf[16:16 + n]), self.k)
        f = buf[16 + n:]
        self.assertEqual(f[:4], b"PPFR")
        idx, t, nd, nb = struct.unpack("<IdII", f[4:24])
        self.assertEqual((idx, t, nd), (7, 233.5, 24))
        self.assertEqual(f[24:48], depth)
        self.assertEqual(json.loads(f[48:48 + nb])[0]["joints"]["HandRight"]["p"], [0.1, -0.2, 1.5])
        self.assertEqual(len(f), 48 + nb)

    def test_what_the_receiver_would_reject_is_refused_here(self):
        w = pps.StreamWriter(io.BytesIO(), self.k)
        with self.assertRaisesRegex(pps.StreamError, "depth bytes"):
            w.frame(0, 0.0, b"\0" * 10)
        with self.assertRaisesRegex(pps.StreamError, "not finite"):
            w.frame(0, math.nan, b"\0" * 24)
        with self.assertRaisesRegex(pps.StreamError, "unknown joint"):
            pps.body(0, {"Nose": (0, 0, 1, "tracked")})
        with self.assertRaisesRegex(pps.StreamError, "positive"):
            pps.intrinsics(0, 3, 5, 5, 1, 1)


class BodyTracking(unittest.TestCase):
    def test_azure_joints_map_to_kinect_v2_names_in_metres(self):
        joints = [(float(i), 2.0 * i, 1000.0 + i, 2) for i in range(32)]
        joints[15] = (100.0, -200.0, 1500.0, 1)  # HAND_RIGHT, low confidence
        joints[1] = (0.0, 0.0, 0.0, 0)  # SPINE_NAVEL, none
        b = pps.k4abt_body(4, joints)["joints"]
        self.assertEqual(b["HandRight"], {"p": [0.1, -0.2, 1.5], "state": "inferred"})
        self.assertEqual(b["SpineMid"]["state"], "not_tracked")
        self.assertEqual(b["Head"]["p"], [0.026, 0.052, 1.026])
        self.assertEqual(set(b), set(pps.K4ABT_TO_KINECT_V2.values()))
        self.assertTrue(set(b) <= set(pps.JOINT_NAMES))
        with self.assertRaises(pps.StreamError):
            pps.k4abt_body(0, joints[:20])


if __name__ == "__main__":
    unittest.main()
