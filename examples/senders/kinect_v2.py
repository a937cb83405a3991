#!/usr/bin/env python3
"""Kinect v2 (libfreenect2 through pylibfreenect2) → pointpath-stream/1. libfreenect2 has no
skeleton: teach with `pointpath teach --listen HOST:PORT --no-skeleton` (no safety gate), or
record with the Kinect SDK on Windows for the gate.

    python3 examples/senders/kinect_v2.py --to 127.0.0.1:5600
    python3 examples/senders/kinect_v2.py --replay SESSION --to -     # no camera needed
"""
import sys
import time

import pointpath_stream as pps


def options(p):
    p.add_argument("--mirror", action="store_true",
                   help="flip the image left-right (if your libfreenect2 build delivers it mirrored)")


def capture(args):
    try:
        import numpy as np
        from pylibfreenect2 import CpuPacketPipeline, Freenect2, FrameType, SyncMultiFrameListener
    except ImportError as e:
        raise pps.StreamError("%s (pip install pylibfreenect2 numpy); --replay SESSION works without a camera" % e)
    fn = Freenect2()
    if fn.enumerateDevices() == 0:
        raise pps.StreamError("no Kinect v2 found")
    dev = fn.openDevice(fn.getDeviceSerialNumber(0), pipeline=CpuPacketPipeline())
    listener = SyncMultiFrameListener(FrameType.Depth)
    dev.setIrAndDepthFrameListener(listener)
    dev.startStreams(rgb=False, depth=True)
    ir = dev.getIrCameraParams()
    k = pps.intrinsics(512, 424, ir.fx, ir.fy, ir.cx, ir.cy)

    def frames():
        running, t0, n = pps.until(args.seconds), time.monotonic(), 0
        try:
            while running():
                fs = listener.waitForNewFrame()
                z = fs["depth"].asarray(np.float32)  # millimetres, 0 = no data
                listener.release(fs)
                if args.mirror:
                    z = z[:, ::-1]
                z = np.clip(np.rint(z), 0, 65535).astype("<u2")
                yield n, (time.monotonic() - t0) * 1000.0, np.ascontiguousarray(z), []
                n += 1
        finally:
            dev.stop()
            dev.close()

    return k, frames()


if __name__ == "__main__":
    sys.exit(pps.run("Kinect v2", capture, options=options))
