#!/usr/bin/env python3
"""Azure Kinect (pyk4a) → pointpath-stream/1, with bodies from Azure Kinect Body Tracking
(pykinect_azure) where it is installed; without it, teach with `--no-skeleton` (no gate).

    python3 examples/senders/azure_kinect.py --to 127.0.0.1:5600 [--bodies]
    python3 examples/senders/azure_kinect.py --replay SESSION --to -     # no camera needed
"""
import sys

import pointpath_stream as pps


def options(p):
    p.add_argument("--bodies", action="store_true",
                   help="track bodies with Azure Kinect Body Tracking (pykinect_azure) for the safety gate")


def _with_bodies(args):
    """Depth and bodies from pykinect_azure (one device handle for both)."""
    import pykinect_azure as pk
    pk.initialize_libraries(track_body=True)
    cfg = pk.default_configuration
    cfg.depth_mode = pk.K4A_DEPTH_MODE_NFOV_UNBINNED
    cfg.color_resolution = pk.K4A_COLOR_RESOLUTION_OFF
    dev = pk.start_device(config=cfg)
    tracker = pk.start_body_tracker()
    c = dev.calibration.depth_params
    w, h = dev.calibration.depth_camera_calibration.resolution_width, dev.calibration.depth_camera_calibration.resolution_height
    k = pps.intrinsics(w, h, c.fx, c.fy, c.cx, c.cy)

    def frames():
        running, t0, n = pps.until(args.seconds), None, 0
        while running():
            cap = dev.update()
            ok, z = cap.get_depth_image()
            if not ok:
                continue
            bf = tracker.update()
            bodies = []
            for b in range(bf.get_num_bodies()):
                sk = bf.get_body_skeleton(b)
                js = [(j.position.x, j.position.y, j.position.z, j.confidence_level) for j in sk.joints]
                bodies.append(pps.k4abt_body(bf.get_body_id(b), js))
            ts = cap.get_depth_image_object().get_device_timestamp_usec() / 1000.0
            t0 = ts if t0 is None else t0
            yield n, ts - t0, z.astype("<u2"), bodies
            n += 1

    return k, frames()


def capture(args):
    if args.bodies:
        try:
            return _with_bodies(args)
        except ImportError as e:
            raise pps.StreamError("%s: --bodies needs pykinect_azure and the Body Tracking SDK" % e)
    try:
        from pyk4a import CalibrationType, ColorResolution, Config, DepthMode, FPS, PyK4A
    except ImportError as e:
        raise pps.StreamError("%s (pip install pyk4a); --replay SESSION works without a camera" % e)
    dev = PyK4A(Config(color_resolution=ColorResolution.OFF, depth_mode=DepthMode.NFOV_UNBINNED,
                       camera_fps=FPS.FPS_30, synchronized_images_only=False))
    dev.start()
    m = dev.calibration.get_camera_matrix(CalibrationType.DEPTH)
    first = dev.get_capture().depth
    k = pps.intrinsics(first.shape[1], first.shape[0], m[0][0], m[1][1], m[0][2], m[1][2])

    def frames():
        running, t0, n = pps.until(args.seconds), None, 0
        try:
            while running():
                cap = dev.get_capture()
                if cap.depth is None:
                    continue
                ts = cap.depth_timestamp_usec / 1000.0
                t0 = ts if t0 is None else t0
                yield n, ts - t0, cap.depth.astype("<u2"), []
                n += 1
        finally:
            dev.stop()

    return k, frames()


if __name__ == "__main__":
    sys.exit(pps.run("Azure Kinect", capture, options=options))
