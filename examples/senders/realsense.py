#!/usr/bin/env python3
"""Intel RealSense (pyrealsense2) → pointpath-stream/1. RealSense tracks no skeleton: teach
with `pointpath teach --listen HOST:PORT --no-skeleton` (no safety gate; see the README).

    python3 examples/senders/realsense.py --to 127.0.0.1:5600
    python3 examples/senders/realsense.py --replay SESSION --to -     # no camera needed
"""
import sys

import pointpath_stream as pps


def options(p):
    p.add_argument("--width", type=int, default=848)
    p.add_argument("--height", type=int, default=480)
    p.add_argument("--fps", type=int, default=30)


def capture(args):
    try:
        import numpy as np
        import pyrealsense2 as rs
    except ImportError as e:
        raise pps.StreamError("%s (pip install pyrealsense2 numpy); --replay SESSION works without a camera" % e)
    pipe, cfg = rs.pipeline(), rs.config()
    cfg.enable_stream(rs.stream.depth, args.width, args.height, rs.format.z16, args.fps)
    prof = pipe.start(cfg)
    to_mm = prof.get_device().first_depth_sensor().get_depth_scale() * 1000.0
    i = prof.get_stream(rs.stream.depth).as_video_stream_profile().get_intrinsics()
    k = pps.intrinsics(i.width, i.height, i.fx, i.fy, i.ppx, i.ppy)

    def frames():
        running, t0, n = pps.until(args.seconds), None, 0
        try:
            while running():
                d = pipe.wait_for_frames().get_depth_frame()
                if not d:
                    continue
                t0 = d.get_timestamp() if t0 is None else t0
                z = np.asanyarray(d.get_data())
                if abs(to_mm - 1.0) > 1e-9:  # e.g. SR305: 1/8 mm units
                    z = np.clip(np.rint(z * to_mm), 0, 65535)
                yield n, d.get_timestamp() - t0, z.astype("<u2"), []
                n += 1
        finally:
            pipe.stop()

    return k, frames()


if __name__ == "__main__":
    sys.exit(pps.run("RealSense", capture, options=options))
