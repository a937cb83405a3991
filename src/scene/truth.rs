//! Ground truth of a scene: the taught faces' planes, the true edge between them (clipped to
//! both faces), and per frame each hand's fingertip, gesture and whether it is raised.

use super::operator;
use super::render::Scene;
use crate::io::session::{Truth, TruthFrame, TruthHand, TruthPlane};

impl Scene {
    /// A named face's plane in the camera frame (`normal·p + d = 0`, normal out of the object).
    pub fn face_plane(&self, name: &str) -> Option<TruthPlane> {
        let f = self.faces.get(name)?;
        let n = self.rot * f.normal;
        let p = self.to_camera(f.corners[0]);
        Some(TruthPlane {
            normal: n.to_array(),
            d: -n.dot(p),
            name: name.into(),
        })
    }

    /// The names of every face (for error messages and tools).
    pub fn face_names(&self) -> Vec<String> {
        self.faces.keys().cloned().collect()
    }

    /// The true edge between the two taught faces: the planes' intersection line clipped to both
    /// face rectangles; start is the end further left in the image.
    pub fn true_edge(&self) -> Option<([f64; 3], [f64; 3])> {
        let [a, b] = [self.cfg.teach_faces.first()?, self.cfg.teach_faces.get(1)?];
        self.true_edge_between(a, b)
    }

    /// The true seam through the teach faces (three or more) in the scene's seam mode: its
    /// edges clipped to their faces, its corners where three true planes meet. A teach face
    /// `"a~b"` is face `a` confirmed near its edge with face `b` (out of view): an outline
    /// edge, whose boundary plane is `b`'s.
    pub fn true_seam(&self) -> Option<crate::seam::Seam> {
        let names = &self.cfg.teach_faces;
        if names.len() < 3 {
            return None;
        }
        let mode = self.cfg.seam.unwrap_or_default();
        let plane = |n: &str| {
            self.face_plane(n).map(|p| crate::plane::Plane {
                normal: p.normal,
                d: p.d,
            })
        };
        let planes = names
            .iter()
            .map(|n| plane(outline_face(n).0))
            .collect::<Option<Vec<_>>>()?;
        let pieces = (0..names.len() - 1)
            .map(|i| {
                let [a, b] = crate::seam::edge_faces(mode, i);
                let (fa, (fb, beyond)) = (outline_face(&names[a]).0, outline_face(&names[b]));
                let (s, e, outline) = match beyond {
                    Some(y) => {
                        let (s, e) = self.true_edge_between(fb, y)?;
                        (s, e, Some(plane(y)?))
                    }
                    None => {
                        let (s, e) = self.true_edge_between(fa, fb)?;
                        (s, e, None)
                    }
                };
                Some(crate::seam::Piece {
                    start: s,
                    end: e,
                    outline,
                })
            })
            .collect::<Option<Vec<_>>>()?;
        crate::seam::assemble(mode, planes, &pieces)
    }

    /// A seed on face `name` for teaching: deep inside it ([`Scene::face_seed`]), or for an
    /// outline entry `"a~b"` on face `a` 4 cm in from the middle of its edge with `b`.
    pub fn teach_seed(&self, name: &str, clean_m: &[f32]) -> Option<(i64, i64)> {
        let (face, beyond) = outline_face(name);
        let Some(b) = beyond else {
            return self.face_seed(face, clean_m);
        };
        let (s, e) = self.true_edge_between(face, b)?;
        let nb = glam::DVec3::from(self.face_plane(b)?.normal);
        let mid = (glam::DVec3::from(s) + glam::DVec3::from(e)) * 0.5 - nb * 0.04;
        let [u, v] = self.intrinsics.project(mid.to_array())?;
        let w = self.intrinsics.width as i64;
        self.face_pixels(face, clean_m)
            .into_iter()
            .map(|i| (i as i64 % w, i as i64 / w))
            .min_by(|a, b| {
                let d = |p: &(i64, i64)| (p.0 as f64 - u).powi(2) + (p.1 as f64 - v).powi(2);
                d(a).total_cmp(&d(b))
            })
    }

    /// The pixels of a clean render (`clean_m`, per-pixel depth in metres) that show the named
    /// face: on its plane within 6 mm (a pixel at a grazing wall spans centimetres of depth) and
    /// inside its rectangle.
    pub fn face_pixels(&self, name: &str, clean_m: &[f32]) -> Vec<usize> {
        let (Some(f), Some(pl)) = (self.faces.get(name), self.face_plane(name)) else {
            return Vec::new();
        };
        let k = self.intrinsics;
        let corners: Vec<glam::DVec3> = f.corners.iter().map(|c| self.to_camera(*c)).collect();
        let n = glam::DVec3::from(pl.normal);
        let inside = |p: glam::DVec3| {
            (0..4).all(|i| {
                let (c0, c1) = (corners[i], corners[(i + 1) % 4]);
                n.cross(c1 - c0).dot(p - c0) >= -1e-4
            })
        };
        let w = k.width as usize;
        (0..clean_m.len())
            .filter(|&i| {
                let z = clean_m[i] as f64;
                if !(z > 0.0) {
                    return false;
                }
                let (u, v) = ((i % w) as f64, (i / w) as f64);
                let p = glam::DVec3::new((u - k.cx) / k.fx * z, (v - k.cy) / k.fy * z, z);
                (n.dot(p) + pl.d).abs() < 0.006 && inside(p)
            })
            .collect()
    }

    /// A seed deep inside the named face as a clean render shows it: among its pixels whose
    /// 5×5 neighbourhood is all on the face, the one nearest the face pixels' median.
    pub fn face_seed(&self, name: &str, clean_m: &[f32]) -> Option<(i64, i64)> {
        let px = self.face_pixels(name, clean_m);
        let (w, h) = (self.intrinsics.width as i64, self.intrinsics.height as i64);
        let mut on = vec![false; clean_m.len()];
        for &i in &px {
            on[i] = true;
        }
        let med = |mut v: Vec<i64>| {
            v.sort_unstable();
            v.get(v.len() / 2).copied()
        };
        let mu = med(px.iter().map(|&i| i as i64 % w).collect())?;
        let mv = med(px.iter().map(|&i| i as i64 / w).collect())?;
        px.iter()
            .map(|&i| (i as i64 % w, i as i64 / w))
            .filter(|&(x, y)| {
                (-2..=2).all(|dy| {
                    (-2..=2).all(|dx| {
                        let (xx, yy) = (x + dx, y + dy);
                        xx >= 0 && yy >= 0 && xx < w && yy < h && on[(yy * w + xx) as usize]
                    })
                })
            })
            .min_by_key(|&(x, y)| (x - mu).pow(2) + (y - mv).pow(2))
    }

    /// The true edge between two named faces (see [`Scene::true_edge`]).
    pub fn true_edge_between(&self, a: &str, b: &str) -> Option<([f64; 3], [f64; 3])> {
        let (fa, fb) = (self.faces.get(a)?, self.faces.get(b)?);
        let dir = fa.normal.cross(fb.normal);
        if dir.length() < 1e-6 {
            return None;
        }
        let dir = dir.normalize();
        // A point on both planes: solve in the span of the normals.
        let (na, nb) = (fa.normal, fb.normal);
        let (da, db) = (na.dot(fa.corners[0]), nb.dot(fb.corners[0]));
        let nn = na.dot(nb);
        let det = 1.0 - nn * nn;
        let p0 = na * ((da - db * nn) / det) + nb * ((db - da * nn) / det);
        let (mut t0, mut t1) = (f64::NEG_INFINITY, f64::INFINITY);
        for f in [fa, fb] {
            for k in 0..4 {
                let (c0, c1) = (f.corners[k], f.corners[(k + 1) % 4]);
                // Inside when (n × (c1 − c0)) · (p − c0) ≥ 0, linear in t. Face edges parallel to
                // the line (the shared edge itself) only need the line not to lie outside them.
                let e = f.normal.cross(c1 - c0);
                let (g0, g1) = (e.dot(p0 - c0), e.dot(dir));
                if g1.abs() < 1e-9 * e.length() {
                    if g0 < -1e-7 * e.length() {
                        return None;
                    }
                    continue;
                }
                let t = -g0 / g1;
                if g1 > 0.0 {
                    t0 = t0.max(t);
                } else {
                    t1 = t1.min(t);
                }
            }
        }
        if !(t0 < t1) || !t0.is_finite() || !t1.is_finite() {
            return None;
        }
        let (s, e) = (self.to_camera(p0 + dir * t0), self.to_camera(p0 + dir * t1));
        let us = self
            .intrinsics
            .project(s.to_array())
            .map(|p| p[0])
            .unwrap_or(0.0);
        let ue = self
            .intrinsics
            .project(e.to_array())
            .map(|p| p[0])
            .unwrap_or(0.0);
        Some(if us <= ue {
            (s.to_array(), e.to_array())
        } else {
            (e.to_array(), s.to_array())
        })
    }

    /// Truth without frames: the taught planes and the true edge end points.
    pub fn truth_header(&self) -> Truth {
        let planes = self
            .cfg
            .teach_faces
            .iter()
            .filter_map(|f| self.face_plane(f))
            .collect();
        let (start, end) = self.true_edge().unwrap_or(([0.0; 3], [0.0; 3]));
        let seam = self.true_seam().map(|s| crate::io::session::TruthSeam {
            corners: s.points(),
            kinds: s.edges.iter().map(|e| e.kind).collect(),
            closed: s.closed,
        });
        Truth {
            planes,
            start,
            end,
            frames: Vec::new(),
            seam,
        }
    }

    /// The truth of frame `i` alone (hand poses, fingertips, gestures), without ray casting
    /// (`tip_visible` is false: nothing was rendered to see it).
    pub fn render_truth_only(&self, i: usize) -> TruthFrame {
        let t = i as f64 / self.cfg.fps;
        let hands = match self
            .cfg
            .operator
            .as_ref()
            .map(|o| operator::pose(o, t, self.cam))
        {
            Some(op) => op
                .hands
                .iter()
                .map(|(hp, hm)| self.truth_hand(hp, hm, &op))
                .collect(),
            None => Vec::new(),
        };
        TruthFrame {
            index: i as u32,
            hands,
        }
    }

    /// A hand's truth: the fingertip on the visible surface of its end cap (moved toward the
    /// camera by the cap radius), its pixel, gesture and whether it is above the navel.
    pub(super) fn truth_hand(
        &self,
        hp: &operator::HandPose,
        hm: &operator::HandModel,
        op: &operator::OperatorPose,
    ) -> TruthHand {
        let spine_mid_z = op
            .joints
            .iter()
            .find(|(n, _)| *n == "SpineMid")
            .map(|j| j.1.z)
            .unwrap_or(0.0);
        let cap = self.to_camera(hm.tip);
        let tip_c = cap - cap.normalize() * hm.tip_radius;
        TruthHand {
            side: hp.side.name().into(),
            tip_px: self
                .intrinsics
                .project(tip_c.to_array())
                .unwrap_or([-1.0, -1.0]),
            tip: tip_c.to_array(),
            gesture: hp.gesture.name().into(),
            fingers: hp.gesture.fingers(),
            palm: self.to_camera(hp.palm).to_array(),
            raised: hp.palm.z > spine_mid_z,
            tip_visible: false,
            hand_visible: false,
        }
    }
}

/// A teach face entry as (face, the face out of view beyond its outline edge): `"a~b"` is
/// face `a` near its edge with `b`; a plain name has none.
pub fn outline_face(name: &str) -> (&str, Option<&str>) {
    match name.split_once('~') {
        Some((a, b)) => (a, Some(b)),
        None => (name, None),
    }
}
