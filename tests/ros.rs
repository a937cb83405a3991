//! ROS recordings written by independent writers (Python `mcap` + `mcap-ros2-support` for ROS 2
//! MCAP, `rosbags` for a ROS 1 bag; see tests/data/ros/README.md): the same frames, intrinsics and
//! skeletons whatever the depth encoding, the teach-in on an MCAP of the built-in scene equal to
//! the one on the session, and clear errors (or counted skips) for bad recordings.

use pointpath::io::{Input, InputOptions};
use std::path::{Path, PathBuf};
use std::process::Command;

fn fixture(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data/ros")
        .join(name)
}

fn open(name: &str, topic: Option<&str>) -> Result<Input, String> {
    Input::open(
        &fixture(name),
        InputOptions {
            topic: topic.map(String::from),
            ..InputOptions::default()
        },
    )
    .map_err(|e| e.to_string())
}

#[test]
fn a_16uc1_and_a_big_endian_32fc1_stream_give_the_same_frames_intrinsics_and_skeletons() {
    let (a, b) = (
        open("depth16.mcap", None).unwrap(),
        open("depth32.mcap", None).unwrap(),
    );
    assert_eq!(a.kind, "mcap");
    assert_eq!((a.len(), b.len()), (10, 10));
    let k = a.intrinsics.unwrap();
    assert_eq!(k, b.intrinsics.unwrap());
    // The session's Kinect v2 intrinsics divided by 4 (every 4th pixel).
    assert_eq!((k.width, k.height), (128, 106));
    assert!((k.fx - 365.456 / 4.0).abs() < 1e-9 && (k.cy - 205.395 / 4.0).abs() < 1e-9);
    let mut t_prev = -1.0;
    for i in 0..10 {
        let (fa, fb) = (a.load(i).unwrap(), b.load(i).unwrap());
        assert_eq!(fa.depth, fb.depth, "frame {i}");
        assert!(fa.depth.contains(&0), "no-data pixels survive as 0");
        // Header stamps, relative to the first: the scene's 30 frames/s.
        assert!(
            (fa.t_ms - i as f64 * 1000.0 / 30.0).abs() < 1e-3,
            "{}",
            fa.t_ms
        );
        assert!(fa.t_ms > t_prev);
        t_prev = fa.t_ms;
        assert_eq!(fa.bodies, fb.bodies);
    }
    // The MarkerArray skeleton: Kinect v2 names, positions in metres, the gate's joints there.
    assert!(a.has_bodies());
    let f = a.load(0).unwrap();
    let body = &f.bodies[0];
    for j in ["SpineMid", "HandRight", "HandLeft", "ElbowRight", "Head"] {
        assert!(
            body.tracked(j).is_some(),
            "{j} missing: {:?}",
            body.joints.keys()
        );
    }
    let hand = body.joints["HandRight"].p;
    assert!(hand[2] > 0.8 && hand[2] < 3.0, "{hand:?}");
    assert!(!body.joints.contains_key("Nose") && body.joints.len() <= 25);
}

#[test]
fn a_realsense_viewer_ros1_bag_gives_the_same_frames_and_intrinsics_as_the_mcaps() {
    // The same content read three ways: ROS 2 16UC1, ROS 2 32FC1, and a ROS 1 bag in the
    // RealSense viewer's layout (mono16 in 0.5 mm units, the Depth Units option beside it, and
    // a colour stream's CameraInfo that must not be taken for the depth's).
    let (a, c) = (
        open("depth16.mcap", None).unwrap(),
        open("realsense.bag", None).unwrap(),
    );
    assert_eq!(c.kind, "rosbag");
    assert_eq!(c.intrinsics, a.intrinsics);
    assert_eq!(c.len(), a.len());
    for i in 0..a.len() {
        let (fa, fc) = (a.load(i).unwrap(), c.load(i).unwrap());
        assert_eq!(fa.depth, fc.depth, "frame {i}");
        assert!((fa.t_ms - fc.t_ms).abs() < 1e-3);
    }
    let r = c.recording().unwrap();
    assert_eq!(r.depth_topic, "/device_0/sensor_0/Depth_0/image/data");
    assert_eq!(
        r.info_topic.as_deref(),
        Some("/device_0/sensor_0/Depth_0/info/camera_info")
    );
    assert!(!c.has_bodies());
}

#[test]
fn bad_recordings_are_refused_with_the_file_the_topic_and_the_problem() {
    let err = |name: &str, topic: Option<&str>| open(name, topic).unwrap_err();
    let e = err("rgb8.mcap", None);
    assert!(
        e.contains("rgb8.mcap") && e.contains("no depth image topic"),
        "{e}"
    );
    let e = err("rgb8.mcap", Some("/depth/image_raw"));
    assert!(
        e.contains("'/depth/image_raw'") && e.contains("encoding 'rgb8'"),
        "{e}"
    );
    let e = err("depth16.mcap", Some("/camera/nope"));
    assert!(
        e.contains("no topic '/camera/nope'") && e.contains("/depth/image_raw"),
        "{e}"
    );
    let e = err("depth16.mcap", Some("/depth/camera_info"));
    assert!(e.contains("not a sensor_msgs/msg/Image"), "{e}");
    let e = err("realsense.bag", Some("/file_version"));
    assert!(
        e.contains("realsense.bag") && e.contains("not a sensor_msgs/msg/Image"),
        "{e}"
    );
    let e = err("no_info.mcap", None);
    assert!(
        e.contains("no sensor_msgs/msg/CameraInfo") && e.contains("--intrinsics"),
        "{e}"
    );
    let e = err("zero_info.mcap", None);
    assert!(
        e.contains("/depth/camera_info") && e.contains("focal lengths"),
        "{e}"
    );
    let e = err("two_depth.mcap", None);
    assert!(
        e.contains("several depth image topics") && e.contains("--topic"),
        "{e}"
    );
    assert_eq!(
        open("two_depth.mcap", Some("/other/depth/image_raw"))
            .unwrap()
            .len(),
        2
    );
    // --intrinsics stands in for a missing CameraInfo.
    let i = Input::open(
        &fixture("no_info.mcap"),
        InputOptions {
            intrinsics: Some([90.0, 90.0, 64.0, 53.0]),
            ..InputOptions::default()
        },
    )
    .unwrap();
    assert_eq!(i.intrinsics.unwrap().fx, 90.0);
}

#[test]
fn a_frame_going_back_in_time_is_skipped_and_counted() {
    let i = open("backwards.mcap", None).unwrap();
    let r = i.recording().unwrap();
    assert_eq!(
        i.len(),
        3,
        "4 frames, the third stamped at the first's time"
    );
    assert!(
        r.notes
            .iter()
            .any(|n| n.contains("1 frame(s) stamped at or before")),
        "{:?}",
        r.notes
    );
    let t: Vec<f64> = (0..3).map(|k| i.load(k).unwrap().t_ms).collect();
    assert!(t.windows(2).all(|w| w[1] > w[0]), "{t:?}");
}

#[test]
fn truncated_and_corrupted_recordings_are_refused_never_a_panic() {
    let dir = tempfile::tempdir().unwrap();
    let whole = std::fs::read(fixture("plain16.mcap")).unwrap();
    let write = |name: &str, b: &[u8]| {
        let p = dir.path().join(name);
        std::fs::write(&p, b).unwrap();
        p
    };
    for cut in [0, 8, 100, whole.len() / 2, whole.len() - 10] {
        let p = write("cut.mcap", &whole[..cut]);
        let e = Input::open(&p, InputOptions::default())
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("cut.mcap") && e.contains("MCAP"),
            "cut at {cut}: {e}"
        );
    }
    // A byte flipped inside an uncompressed chunk's records: the chunk's CRC fails.
    let mut bad = whole.clone();
    bad[whole.len() / 3] ^= 0x5a;
    let p = write("crc.mcap", &bad);
    let e = Input::open(&p, InputOptions::default())
        .unwrap_err()
        .to_string();
    assert!(e.contains("crc.mcap") && e.contains("CRC"), "{e}");
    // A ROS 1 bag cut short.
    let bag = std::fs::read(fixture("realsense.bag")).unwrap();
    for cut in [0, 13, 200, bag.len() / 2] {
        let p = write("cut.bag", &bag[..cut]);
        let e = Input::open(&p, InputOptions::default())
            .unwrap_err()
            .to_string();
        assert!(e.contains("cut.bag"), "cut at {cut}: {e}");
    }
    // The zstd fixture damaged likewise.
    let mut z = std::fs::read(fixture("depth16.mcap")).unwrap();
    let n = z.len();
    z[n / 2] ^= 0xff;
    let p = write("z.mcap", &z);
    assert!(Input::open(&p, InputOptions::default()).is_err());
}

fn python() -> String {
    std::env::var("POINTPATH_PYTHON").unwrap_or_else(|_| "python3".into())
}

fn run(cmd: &mut Command) -> String {
    let out = cmd.output().expect("run");
    assert!(
        out.status.success(),
        "{:?}: {}{}",
        cmd,
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout).into_owned()
}

#[test]
fn teaching_from_an_mcap_of_the_built_in_scene_gives_the_path_of_the_session() {
    // The session rendered by pointpath, converted by the independent writer, taught twice.
    let dir = tempfile::tempdir().unwrap();
    let (session, mcap) = (dir.path().join("s"), dir.path().join("s.mcap"));
    let bin = env!("CARGO_BIN_EXE_pointpath");
    run(Command::new(bin)
        .args(["render", "cardboard_box", "--out"])
        .arg(&session));
    run(Command::new(python())
        .arg(fixture("make_ros.py"))
        .arg("session")
        .arg(&session)
        .arg(&mcap));
    let teach = |input: &Path, out: &str| {
        let o = dir.path().join(out);
        run(Command::new(bin)
            .args(["teach", "--backend", "cpu"])
            .arg(input)
            .arg("--out")
            .arg(&o));
        let doc: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(o.join("path.json")).unwrap()).unwrap();
        ["approach", "start", "end", "retreat"].map(|k| doc[k].clone())
    };
    let (a, b) = (teach(&session, "a"), teach(&mcap, "b"));
    assert!(a.iter().all(|p| p.is_object()), "{a:?}");
    assert_eq!(a, b, "the same path from the session and from the MCAP");
}

#[test]
fn the_mcap_output_is_read_back_by_the_python_reader_with_path_markers_and_schemas() {
    // teach --mcap with a calibration; the independent reader (mcap + mcap-ros2-support)
    // decodes every message with the embedded schemas alone.
    let dir = tempfile::tempdir().unwrap();
    let calib = dir.path().join("calib.json");
    std::fs::write(
        &calib,
        r#"{"translation": [0.5, -0.2, -0.5], "quaternion": [0.0, 0.0, 0.7071067811865476, 0.7071067811865476]}"#,
    )
    .unwrap();
    let (out, mcap) = (dir.path().join("out"), dir.path().join("teach.mcap"));
    let bin = env!("CARGO_BIN_EXE_pointpath");
    let text = run(Command::new(bin)
        .args(["teach", "--backend", "cpu", "--calib"])
        .arg(&calib)
        .arg("--out")
        .arg(&out)
        .arg("--mcap")
        .arg(&mcap));
    assert!(text.contains("recorded"), "{text}");
    assert!(!dir.path().join("teach.mcap.partial").exists());
    let script = r#"
import json, sys
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory
out = {"topics": {}, "schemas": {}}
with open(sys.argv[1], "rb") as f:
    r = make_reader(f, decoder_factories=[DecoderFactory()])
    for schema, channel, message, msg in r.iter_decoded_messages():
        t = channel.topic
        out["topics"][t] = out["topics"].get(t, 0) + 1
        out["schemas"][t] = [schema.name, schema.encoding, channel.message_encoding]
        if t == "/pointpath/edge":
            out["edge"] = [[p.x, p.y, p.z] for p in msg.markers[0].points]
        if t == "/pointpath/planes":
            out["planes"] = len(msg.markers)
        if t == "/pointpath/path_base":
            out["path_base"] = [[p.pose.position.x, p.pose.position.y, p.pose.position.z] for p in msg.poses]
            out["path_frame"] = msg.header.frame_id
        if t == "/tf_static":
            tr = msg.transforms[0]
            out["tf"] = [tr.header.frame_id, tr.child_frame_id, tr.transform.translation.x]
        if t == "/pointpath/depth" and "depth" not in out:
            out["depth"] = [msg.width, msg.height, msg.encoding, len(msg.data)]
print(json.dumps(out))
"#;
    let got: serde_json::Value = serde_json::from_str(&run(Command::new(python())
        .arg("-c")
        .arg(script)
        .arg(&mcap)))
    .unwrap();
    let path: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("path.json")).unwrap()).unwrap();
    // Every frame's depth as read, with its schema embedded.
    assert_eq!(got["topics"]["/pointpath/depth"], 150);
    assert_eq!(
        got["depth"],
        serde_json::json!([512, 424, "16UC1", 512 * 424 * 2])
    );
    assert_eq!(
        got["schemas"]["/pointpath/path_base"],
        serde_json::json!(["nav_msgs/msg/Path", "ros2msg", "cdr"])
    );
    for t in [
        "/pointpath/hand",
        "/pointpath/display",
        "/pointpath/events",
        "/pointpath/gate",
    ] {
        assert!(
            got["topics"][t].as_u64().unwrap_or(0) > 0,
            "{t}: {}",
            got["topics"]
        );
    }
    assert_eq!(got["planes"], 2);
    // The path in the base frame is the one in path.json, pose for pose.
    let want: Vec<[f64; 3]> = ["approach", "start", "end", "retreat"]
        .iter()
        .map(|k| {
            let p = &path[k]["position"];
            [0, 1, 2].map(|i| p[i].as_f64().unwrap())
        })
        .collect();
    let base = got["path_base"].as_array().unwrap();
    assert_eq!(base.len(), 4);
    for (b, w) in base.iter().zip(&want) {
        for i in 0..3 {
            assert!((b[i].as_f64().unwrap() - w[i]).abs() < 1e-9, "{b} vs {w:?}");
        }
    }
    assert_eq!(got["path_frame"], "base");
    assert_eq!(
        got["tf"],
        serde_json::json!(["base", "pointpath_camera", 0.5])
    );
    // A path the safety check refuses writes nothing, the recording neither.
    let refused = dir.path().join("refused.mcap");
    let o = Command::new(bin)
        .args(["teach", "--backend", "cpu", "--workspace", "0.1", "--out"])
        .arg(dir.path().join("o2"))
        .arg("--mcap")
        .arg(&refused)
        .output()
        .unwrap();
    assert!(!o.status.success());
    assert!(!refused.exists() && !dir.path().join("refused.mcap.partial").exists());
    // The edge line strip in the camera frame: the edge's ends.
    let edge = got["edge"].as_array().unwrap();
    assert_eq!(edge.len(), 2, "{}", got["edge"]);
    for (e, k) in edge.iter().zip(["start", "end"]) {
        let c = &path["camera"][k];
        for i in 0..3 {
            assert!(
                (e[i].as_f64().unwrap() - c[i].as_f64().unwrap()).abs() < 1e-9,
                "{e} vs {c}"
            );
        }
    }
}

#[test]
fn random_damage_to_a_bag_or_an_mcap_gives_errors_or_frames_never_a_panic() {
    // 150 random byte flips and cuts per fixture: every open either fails with the file named
    // or yields frames of the recording's size.
    let dir = tempfile::tempdir().unwrap();
    let mut state = 0x9E37_79B9_7F4A_7C15u64;
    let mut next = || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        state
    };
    for name in ["realsense.bag", "plain16.mcap", "depth16.mcap"] {
        let whole = std::fs::read(fixture(name)).unwrap();
        let p = dir.path().join(name);
        for _ in 0..150 {
            let mut b = whole.clone();
            for _ in 0..1 + next() % 4 {
                let i = (next() % b.len() as u64) as usize;
                b[i] ^= 1 << (next() % 8);
            }
            if next() % 4 == 0 {
                b.truncate((next() % b.len() as u64) as usize);
            }
            std::fs::write(&p, &b).unwrap();
            match Input::open(&p, InputOptions::default()) {
                Ok(i) => {
                    let k = i.intrinsics.unwrap();
                    for f in 0..i.len() {
                        let fr = i.load(f).unwrap();
                        assert_eq!(fr.depth.len(), (k.width * k.height) as usize);
                    }
                }
                Err(e) => assert!(e.to_string().contains(name), "{e}"),
            }
        }
    }
}

#[test]
fn convert_turns_an_mcap_into_a_session_and_back_with_frames_intrinsics_and_skeletons() {
    let dir = tempfile::tempdir().unwrap();
    let bin = env!("CARGO_BIN_EXE_pointpath");
    let (s, m) = (dir.path().join("s"), dir.path().join("back.mcap"));
    run(Command::new(bin)
        .arg("convert")
        .arg(fixture("depth16.mcap"))
        .arg(&s));
    run(Command::new(bin).arg("convert").arg(&s).arg(&m));
    let a = open("depth16.mcap", None).unwrap();
    for p in [&s, &m] {
        let b = Input::open(p, InputOptions::default()).unwrap();
        assert_eq!(b.intrinsics, a.intrinsics, "{}", p.display());
        assert_eq!(b.len(), a.len());
        for i in 0..a.len() {
            let (fa, fb) = (a.load(i).unwrap(), b.load(i).unwrap());
            assert_eq!(fa.depth, fb.depth);
            assert!((fa.t_ms - fb.t_ms).abs() < 1e-3);
            assert_eq!(fa.bodies.len(), fb.bodies.len());
            for (x, y) in fa.bodies.iter().zip(&fb.bodies) {
                assert_eq!(
                    x.joints.keys().collect::<Vec<_>>(),
                    y.joints.keys().collect::<Vec<_>>()
                );
                for (k, j) in &x.joints {
                    let d = (0..3)
                        .map(|c| (j.p[c] - y.joints[k].p[c]).abs())
                        .fold(0.0, f64::max);
                    assert!(d < 1e-3, "{k}: {:?} vs {:?}", j.p, y.joints[k].p);
                }
            }
        }
    }
}

#[test]
fn convert_writes_a_ros1_bag_that_the_rosbags_reader_and_pointpath_read_back() {
    let dir = tempfile::tempdir().unwrap();
    let bin = env!("CARGO_BIN_EXE_pointpath");
    let bag = dir.path().join("c.bag");
    run(Command::new(bin)
        .arg("convert")
        .arg(fixture("depth16.mcap"))
        .arg(&bag));
    assert!(!dir.path().join("c.bag.partial").exists());
    // pointpath reads it back: the same frames, intrinsics and skeletons.
    let (a, b) = (
        open("depth16.mcap", None).unwrap(),
        Input::open(&bag, InputOptions::default()).unwrap(),
    );
    assert_eq!(
        (b.kind, b.len(), b.intrinsics),
        ("rosbag", a.len(), a.intrinsics)
    );
    for i in 0..a.len() {
        let (fa, fb) = (a.load(i).unwrap(), b.load(i).unwrap());
        assert_eq!(fa.depth, fb.depth);
        assert!((fa.t_ms - fb.t_ms).abs() < 1e-3);
        assert_eq!(fa.bodies.len(), fb.bodies.len());
        assert_eq!(fa.bodies[0].joints.len(), fb.bodies[0].joints.len());
    }
    // The independent reader: every connection's MD5 is ROS's own for its type, every
    // message deserializes with its ROS 1 type store, and the depth is the same bytes.
    let script = r#"
import json, sys, struct
from rosbags.rosbag1 import Reader
from rosbags.typesys import Stores, get_typestore
ts = get_typestore(Stores.ROS1_NOETIC)
out = {"digests": {}, "count": 0}
with Reader(sys.argv[1]) as r:
    for c in r.connections:
        out["digests"][c.topic] = [c.digest, ts.generate_msgdef(c.msgtype)[1]]
    for con, t, raw in r.messages():
        m = ts.deserialize_ros1(raw, con.msgtype)
        out["count"] += 1
        if con.topic == "/depth/image_raw" and "first" not in out:
            out["first"] = list(struct.unpack("<8H", bytes(m.data[:16])))
            out["size"] = [m.width, m.height, m.encoding]
        if con.topic == "/body_tracking_data" and "joints" not in out:
            out["joints"] = len(m.markers)
print(json.dumps(out))
"#;
    let got: serde_json::Value =
        serde_json::from_str(&run(Command::new(python()).arg("-c").arg(script).arg(&bag))).unwrap();
    assert_eq!(got["count"], 30, "{got}");
    for (topic, d) in got["digests"].as_object().unwrap() {
        assert_eq!(d[0], d[1], "{topic}: md5 {} but ROS's is {}", d[0], d[1]);
    }
    assert_eq!(got["size"], serde_json::json!([128, 106, "16UC1"]));
    let first: Vec<u64> = a.load(0).unwrap().depth[..8]
        .iter()
        .map(|&d| d as u64)
        .collect();
    assert_eq!(got["first"], serde_json::json!(first));
    assert_eq!(
        got["joints"].as_u64().unwrap() as usize,
        a.load(0).unwrap().bodies[0].joints.len()
    );
}

#[test]
fn edge_and_hand_write_mcap_recordings_with_their_markers() {
    let dir = tempfile::tempdir().unwrap();
    let bin = env!("CARGO_BIN_EXE_pointpath");
    let (h, s) = (dir.path().join("hand.mcap"), dir.path().join("s"));
    run(Command::new(bin)
        .args(["hand", "--backend", "cpu"])
        .arg(fixture("depth16.mcap"))
        .arg("--mcap")
        .arg(&h));
    let count = |p: &Path| -> std::collections::BTreeMap<String, u64> {
        let i = Input::open(p, InputOptions::default()).unwrap();
        let r = i.recording().unwrap();
        r.topics
            .iter()
            .map(|t| (t.topic.clone(), t.messages))
            .collect()
    };
    let c = count(&h);
    for t in ["/pointpath/depth", "/pointpath/display", "/pointpath/hand"] {
        assert_eq!(c[t], 10, "{t}: {c:?}");
    }
    // Nobody gestures in these frames (the cardboard box scene's first 10: both hands lowered,
    // hidden behind the box), so there is no gesture event. (The detector once read a `fist`
    // here: a 10 cm "palm" at the hidden hand's joint, the box's surface, which a palm over
    // `hand::MAX_PALM_R_M` no longer is.)
    assert_eq!(c.get("/pointpath/events"), None, "{c:?}");
    // The gestures scene's first second: its hands raise and a gesture is published, an event.
    let g = dir.path().join("g");
    run(Command::new(bin)
        .args(["render", "gestures", "--frames", "30", "--out"])
        .arg(&g));
    let gm = dir.path().join("gestures.mcap");
    run(Command::new(bin)
        .args(["hand", "--backend", "cpu"])
        .arg(&g)
        .arg("--mcap")
        .arg(&gm));
    let c = count(&gm);
    assert_eq!(c["/pointpath/hand"], 30, "{c:?}");
    assert!(c["/pointpath/events"] >= 1, "the gesture published: {c:?}");
    // edge on a session of the built-in scene: the averaged frames, the picture, planes, edge.
    run(Command::new(bin)
        .args(["render", "cardboard_box", "--frames", "5", "--out"])
        .arg(&s));
    let e = dir.path().join("edge.mcap");
    run(Command::new(bin)
        .args([
            "edge",
            "--backend",
            "cpu",
            "--seed",
            "250,120",
            "--seed",
            "260,200",
        ])
        .arg(&s)
        .arg("--mcap")
        .arg(&e));
    let c = count(&e);
    assert_eq!(c["/pointpath/depth"], 5);
    assert_eq!(c["/pointpath/display"], 1);
    assert_eq!((c["/pointpath/planes"], c["/pointpath/edge"]), (1, 1));
}
