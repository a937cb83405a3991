//! Overlay pictures: the paper's Fig. 5 (regions, edge points, seeds, the segment), its Fig. 3
//! (hand contour, Voronoi edges, palm and arm circles, cone, candidates, tips) and normal maps.

use super::Canvas;

/// Colours a normal map for people: (n + 1) / 2 as RGB, black where invalid.
pub fn normal_picture(normals: &[[f32; 4]]) -> Vec<u8> {
    let mut rgb = Vec::with_capacity(normals.len() * 3);
    for n in normals {
        if n[3] > 0.0 {
            rgb.extend(
                n[..3]
                    .iter()
                    .map(|c| ((c * 0.5 + 0.5) * 255.0).round().clamp(0.0, 255.0) as u8),
            );
        } else {
            rgb.extend_from_slice(&[0, 0, 0]);
        }
    }
    rgb
}

/// Draws the paper's Fig. 5: the two regions tinted, edge points red, seeds and the segment.
pub fn edge_overlay(
    nf: &crate::plane::NormalFrame,
    regions: &[crate::plane::Region],
    e: Option<&crate::edge::EdgeResult>,
    m: crate::edge::Method,
    seeds: [(i64, i64); 2],
) -> Canvas {
    let k = nf.k;
    let mm: Vec<u16> = nf
        .depth_mm
        .iter()
        .map(|v| v.round().clamp(0.0, 65535.0) as u16)
        .collect();
    let mut c = Canvas::from_depth(k.width, k.height, &mm);
    // Grey background, regions in blue and green.
    for i in 0..k.len() {
        let px = &mut c.rgb[i * 3..i * 3 + 3];
        let g = ((px[0] as u32 + px[1] as u32 + px[2] as u32) / 6) as u8;
        // Blue, green, then orange, violet, cyan for the further faces of a seam.
        const TINTS: [[u8; 3]; 5] = [
            [0, 0, 200],
            [0, 190, 0],
            [230, 140, 0],
            [170, 60, 220],
            [0, 190, 190],
        ];
        let tint = match regions.iter().position(|r| r.mask[i]) {
            Some(n) => {
                let t = TINTS[n % TINTS.len()];
                [t[0].max(g / 2), t[1].max(g / 2), t[2].max(g / 2)]
            }
            None => [g, g, g],
        };
        px.copy_from_slice(&tint);
    }
    if let Some(e) = e {
        for &i in &e.edge_pixels {
            c.put(
                (i % k.width as usize) as i64,
                (i / k.width as usize) as i64,
                [255, 0, 0],
            );
        }
        let s = e.segment(m);
        if let (Some(a), Some(b)) = (k.project(s.start), k.project(s.end)) {
            c.line(a, b, [255, 255, 0]);
            c.circle(a, 5.0, [255, 255, 0]);
            c.circle(b, 5.0, [255, 255, 0]);
        }
    }
    for (u, v) in seeds {
        c.dot([u as f64, v as f64], 2, [255, 0, 255]);
    }
    c
}

/// Draws the paper's Fig. 3 for one hand: contour, Voronoi edges, palm circle, the arm
/// circle, the 110° cone, hull candidates (kept green, dropped grey), fingertips, pointed pixel.
pub fn hand_overlay(
    c: &mut Canvas,
    d: &crate::hand::HandDetection,
    p: &crate::hand::HandParams,
    depth: &[u16],
    w: usize,
) {
    let inside = |x: f64, y: f64| {
        let (xi, yi) = (x.round() as i64, y.round() as i64);
        xi >= 0 && yi >= 0 && (xi as usize) < w && (yi as u32) < c.height && {
            let i = yi as usize * w + xi as usize;
            depth[i] > 0
                && d.contour
                    .iter()
                    .any(|&(cx, cy)| (cx as i64 - xi).abs() <= 40 && (cy as i64 - yi).abs() <= 40)
        }
    };
    for (a, b) in crate::hand::palm::voronoi_edges(&d.contour, |x, y| {
        (x - d.palm.cx).hypot(y - d.palm.cy) < p.arm_circle_px(d.palm.r) && inside(x, y)
    }) {
        c.line(a, b, [0, 160, 200]);
    }
    for &(x, y) in &d.contour {
        c.put(x as i64, y as i64, [255, 255, 255]);
    }
    let ctr = [d.palm.cx, d.palm.cy];
    c.circle(ctr, d.palm.r, [0, 255, 0]);
    c.circle(ctr, p.arm_circle_px(d.palm.r), [255, 255, 0]);
    let base = d.wrist_dir[1].atan2(d.wrist_dir[0]);
    for s in [-1.0, 1.0] {
        let a = base + s * p.max_angle_deg.to_radians();
        let l = p.arm_circle_px(d.palm.r);
        c.line(
            ctr,
            [ctr[0] + l * a.cos(), ctr[1] + l * a.sin()],
            [255, 0, 255],
        );
    }
    for &((x, y), kept) in &d.candidates {
        c.dot(
            [x as f64, y as f64],
            1,
            if kept { [0, 200, 0] } else { [110, 110, 110] },
        );
    }
    for t in &d.tips {
        c.dot(t.px, 2, [255, 0, 0]);
    }
    if let Some(px) = d.pointed_px {
        c.circle(px, 4.0, [255, 128, 0]);
        if let Some(t) = d.pointing {
            c.line(t.px, px, [255, 128, 0]);
        }
    }
}

/// Draws a seam's polyline (camera-frame corners) in yellow with a circle at every corner.
pub fn polyline(c: &mut Canvas, k: &crate::frame::Intrinsics, pts: &[[f64; 3]]) {
    let px: Vec<Option<[f64; 2]>> = pts.iter().map(|p| k.project(*p)).collect();
    for w in px.windows(2) {
        if let (Some(a), Some(b)) = (w[0], w[1]) {
            c.line(a, b, [255, 255, 0]);
        }
    }
    for p in px.iter().flatten() {
        c.circle(*p, 5.0, [255, 255, 0]);
    }
}
