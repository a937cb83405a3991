//! Building a scene from its file: the camera pose, materials, objects as camera-frame shapes,
//! their named faces and the concave creases that multipath pulls.

use super::config::{Material, ObjectConfig, SceneConfig};
use super::geom::Shape;
use super::operator;
use super::render::{Face, HitKind, Prim, Scene};
use super::SceneError;
use crate::frame::Intrinsics;
use glam::{DMat3, DVec3};
use std::collections::BTreeMap;
use std::path::Path;

fn yaw(deg: f64) -> DMat3 {
    DMat3::from_rotation_z(deg.to_radians())
}

/// A box's faces by name, its axis and the side along it (the box's own frame).
pub(super) const BOX_FACES: [(&str, usize, f64); 6] = [
    ("right", 0, 1.0),
    ("left", 0, -1.0),
    ("back", 1, 1.0),
    ("front", 1, -1.0),
    ("top", 2, 1.0),
    ("bottom", 2, -1.0),
];

/// The corners of the face of a box (centre `c`, rotation `r`, half sizes `h`) on axis `ax`,
/// side `sign`, and its outward normal. The corners run first along the next axis
/// (`(ax + 1) % 3`), then along the one after; their winding is not fixed.
pub(super) fn box_face(c: DVec3, r: DMat3, h: DVec3, ax: usize, sign: f64) -> ([DVec3; 4], DVec3) {
    let n = r.col(ax) * sign;
    let (a1, a2) = ((ax + 1) % 3, (ax + 2) % 3);
    let fc = c + n * h[ax];
    let u = r.col(a1) * h[a1];
    let v = r.col(a2) * h[a2];
    ([fc - u - v, fc + u - v, fc + u + v, fc - u + v], n)
}

fn box_faces(c: DVec3, r: DMat3, h: DVec3) -> Vec<(&'static str, Face)> {
    let mut out = Vec::new();
    for (name, ax, sign) in BOX_FACES {
        let (mut corners, n) = box_face(c, r, h, ax, sign);
        if (corners[1] - corners[0])
            .cross(corners[2] - corners[1])
            .dot(n)
            < 0.0
        {
            corners.swap(1, 3);
        }
        out.push((name, Face { corners, normal: n }));
    }
    out
}

impl Scene {
    /// Parses and checks a scene from TOML text; `path` names it in errors.
    pub fn from_toml(text: &str, path: &Path) -> Result<Scene, SceneError> {
        let cfg: SceneConfig = toml::from_str(text).map_err(|e| SceneError::Parse {
            path: path.into(),
            msg: e.to_string(),
        })?;
        let mut s = Scene::from_config(cfg, path)?;
        s.source_toml = text.to_string();
        Ok(s)
    }

    /// Checks and builds a scene from its configuration; `path` names it in errors.
    pub fn from_config(cfg: SceneConfig, path: &Path) -> Result<Scene, SceneError> {
        let text = toml::to_string(&cfg).unwrap_or_default();
        let invalid = |msg: String| SceneError::Invalid {
            path: path.into(),
            msg,
        };
        cfg.validate().map_err(invalid)?;
        let intrinsics = cfg.camera.intrinsics.unwrap_or(Intrinsics::KINECT_V2);
        let cam = DVec3::from(cfg.camera.position);
        let zc = (DVec3::from(cfg.camera.look_at) - cam)
            .try_normalize()
            .ok_or_else(|| invalid("camera look_at equals its position".into()))?;
        let xc = zc
            .cross(DVec3::Z)
            .try_normalize()
            .ok_or_else(|| invalid("camera looks straight up or down".into()))?;
        let yc = zc.cross(xc);
        let rot = DMat3::from_cols(xc, yc, zc).transpose();
        let mut materials = Vec::new();
        let mut mat_index = BTreeMap::new();
        for (name, m) in &cfg.materials {
            mat_index.insert(name.clone(), materials.len());
            materials.push(m.clone());
        }
        let mut statics = Vec::new();
        let mut faces = BTreeMap::new();
        let mut creases_w: Vec<(DVec3, DVec3)> = Vec::new();
        // Every box (centre, rotation, half size, name) for the creases where one rests on
        // another.
        let mut solids: Vec<(DVec3, DMat3, DVec3, String)> = Vec::new();
        let table_h = cfg.objects.iter().find_map(|o| match o {
            ObjectConfig::Table { height, .. } => Some(*height),
            _ => None,
        });
        let to_cam = |p: DVec3| rot * (p - cam);
        for (oi, obj) in cfg.objects.iter().enumerate() {
            let mat = match mat_index.get(obj.material()) {
                Some(&m) => m,
                None if obj.material() == "matte" => {
                    materials.push(Material::matte());
                    mat_index.insert("matte".into(), materials.len() - 1);
                    materials.len() - 1
                }
                None => {
                    return Err(invalid(format!(
                        "object '{}' uses undefined material '{}'",
                        obj.name(),
                        obj.material()
                    )))
                }
            };
            let kind = HitKind::Object(oi as u16);
            let mut boxes: Vec<(DVec3, DMat3, DVec3)> = Vec::new();
            match obj {
                ObjectConfig::Box {
                    size,
                    position,
                    yaw_deg,
                    name,
                    ..
                } => {
                    let r = yaw(*yaw_deg);
                    let h = DVec3::from(*size) * 0.5;
                    if h.min_element() <= 0.0 {
                        return Err(invalid(format!("box '{name}' has a non-positive size")));
                    }
                    let c = DVec3::from(*position) + DVec3::Z * h.z;
                    boxes.push((c, r, h));
                    solids.push((c, r, h, name.clone()));
                    for (fname, f) in box_faces(c, r, h) {
                        faces.insert(format!("{name}.{fname}"), f);
                    }
                    if table_h.is_some_and(|t| (position[2] - t).abs() < 1e-3) {
                        let f = &faces[&format!("{name}.bottom")];
                        for k in 0..4 {
                            creases_w.push((f.corners[k], f.corners[(k + 1) % 4]));
                        }
                    }
                }
                ObjectConfig::Angle {
                    name,
                    length,
                    flange,
                    web,
                    thickness,
                    position,
                    yaw_deg,
                    ..
                } => {
                    let r = yaw(*yaw_deg);
                    let p0 = DVec3::from(*position);
                    let (l, fw, wh, t) = (*length, *flange, *web, *thickness);
                    if l <= 0.0 || fw <= t || wh <= t || t <= 0.0 {
                        return Err(invalid(format!(
                            "angle '{name}' needs length > 0 and flange, web > thickness > 0"
                        )));
                    }
                    // Local frame: x along the length, y from the open front (−) to the web (+), z up.
                    let flange_c = p0 + r * DVec3::new(0.0, 0.0, t * 0.5);
                    let flange_h = DVec3::new(l * 0.5, fw * 0.5, t * 0.5);
                    let web_c = p0 + r * DVec3::new(0.0, fw * 0.5 - t * 0.5, t + (wh - t) * 0.5);
                    let web_h = DVec3::new(l * 0.5, t * 0.5, (wh - t) * 0.5);
                    boxes.push((flange_c, r, flange_h));
                    boxes.push((web_c, r, web_h));
                    let x = r.col(0) * (l * 0.5);
                    let y_in = r * DVec3::new(0.0, fw * 0.5 - t, 0.0);
                    let crease_a = p0 + y_in + DVec3::Z * t;
                    let front = p0 - r * DVec3::new(0.0, fw * 0.5, 0.0) + DVec3::Z * t;
                    let top = crease_a + DVec3::Z * (wh - t);
                    let ccw = |c: [DVec3; 4], n: DVec3| {
                        let mut c = c;
                        if (c[1] - c[0]).cross(c[2] - c[1]).dot(n) < 0.0 {
                            c.swap(1, 3);
                        }
                        Face {
                            corners: c,
                            normal: n,
                        }
                    };
                    faces.insert(
                        format!("{name}.flange_top"),
                        ccw([front - x, front + x, crease_a + x, crease_a - x], DVec3::Z),
                    );
                    let nweb = -r.col(1);
                    faces.insert(
                        format!("{name}.web_front"),
                        ccw([crease_a - x, crease_a + x, top + x, top - x], nweb),
                    );
                    creases_w.push((crease_a - x, crease_a + x));
                }
                ObjectConfig::Table {
                    height,
                    name,
                    size: None,
                    ..
                } => {
                    let n = rot * DVec3::Z;
                    let p = to_cam(DVec3::new(0.0, 0.0, *height));
                    statics.push(Prim {
                        shape: Shape::Plane { n, d: -n.dot(p) },
                        material: mat,
                        kind,
                    });
                    // The top as a face for teaching a face–table edge: a 20 m square.
                    let c = |x: f64, y: f64| DVec3::new(x, y, *height);
                    faces.insert(
                        format!("{name}.top"),
                        Face {
                            corners: [
                                c(-10.0, -10.0),
                                c(10.0, -10.0),
                                c(10.0, 10.0),
                                c(-10.0, 10.0),
                            ],
                            normal: DVec3::Z,
                        },
                    );
                }
                ObjectConfig::Table {
                    height,
                    name,
                    size: Some(sz),
                    position,
                    yaw_deg,
                    ..
                } => {
                    // A solid bench from the floor to its top.
                    let r = yaw(*yaw_deg);
                    let h = DVec3::new(sz[0] * 0.5, sz[1] * 0.5, *height * 0.5);
                    let c = DVec3::new(position[0], position[1], *height * 0.5);
                    boxes.push((c, r, h));
                    for (fname, f) in box_faces(c, r, h) {
                        faces.insert(format!("{name}.{fname}"), f);
                    }
                }
                ObjectConfig::Wall { y, .. } => {
                    let n = rot * DVec3::NEG_Y;
                    let p = to_cam(DVec3::new(0.0, *y, 0.0));
                    statics.push(Prim {
                        shape: Shape::Plane { n, d: -n.dot(p) },
                        material: mat,
                        kind,
                    });
                }
            }
            for (c, r, h) in boxes {
                statics.push(Prim {
                    shape: Shape::Box {
                        c: to_cam(c),
                        r: rot * r,
                        h,
                    },
                    material: mat,
                    kind,
                });
            }
        }
        if let Some(op) = &cfg.operator {
            operator::validate(op, cam).map_err(|m| invalid(format!("operator: {m}")))?;
        }
        if !cfg.teach_faces.is_empty() {
            if cfg.teach_faces.len() < 2 {
                return Err(invalid("teach_faces must name at least two faces".into()));
            }
            for (i, entry) in cfg.teach_faces.iter().enumerate() {
                let (face, beyond) = super::truth::outline_face(entry);
                if beyond.is_some() && i < 2 {
                    return Err(invalid(format!(
                        "teach face '{entry}': an outline ('face~beyond') cannot be the first edge; teach it after an edge between two faces"
                    )));
                }
                for f in std::iter::once(face).chain(beyond) {
                    if !faces.contains_key(f) {
                        return Err(invalid(format!(
                            "teach face '{f}' does not exist (faces: {})",
                            faces.keys().cloned().collect::<Vec<_>>().join(", ")
                        )));
                    }
                }
            }
        }
        // A box resting on another: its bottom edges that lie inside the lower box's top are
        // concave creases (flush edges are not).
        for (ca, _, ha, na) in &solids {
            for (cb, rb, hb, nb) in &solids {
                if na == nb || ((ca.z - ha.z) - (cb.z + hb.z)).abs() > 1e-3 {
                    continue;
                }
                let f = &faces[&format!("{na}.bottom")];
                for k in 0..4 {
                    let (p, q) = (f.corners[k], f.corners[(k + 1) % 4]);
                    let m = rb.transpose() * ((p + q) * 0.5 - *cb);
                    if m.x.abs() < hb.x - 1e-3 && m.y.abs() < hb.y - 1e-3 {
                        creases_w.push((p, q));
                    }
                }
            }
        }
        let creases = creases_w
            .iter()
            .map(|&(a, b)| (to_cam(a), to_cam(b)))
            .collect();
        let n = intrinsics.len();
        let seed = cfg.seed;
        Ok(Scene {
            cfg,
            source_toml: text,
            intrinsics,
            path: path.into(),
            rot,
            cam,
            materials,
            statics,
            creases,
            faces,
            seed,
            zbuf: vec![0.0; n],
            hit: vec![(u32::MAX, HitKind::Nothing); n],
        })
    }
}
