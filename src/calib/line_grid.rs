//! The line grid's detector (dark lines on a light board, which OpenCV has no detector for): the
//! light cells between the lines are found as convex quadrilaterals in an illumination-normalised
//! image; their corners cluster around the intersections; the grid's topology is grown from cell
//! to cell across shared edges; each intersection is then refined by fitting the centres of both
//! lines on profiles across them near the crossing (a parabola where the line runs on both sides,
//! which follows the bow that lens distortion gives it) and intersecting the two. Cells hidden by
//! the image edge or by clutter simply drop out, so a partly visible board still gives its visible
//! intersections, with indices relative to the part found. Principal type: the light [`Cell`]s;
//! the result is a [`Detection`].

use std::collections::HashMap;

use opencv::core::{self as cvcore, Mat, Point, Point2f, Size, Vector};
use opencv::imgproc;
use opencv::prelude::*;

use super::board::BoardSpec;
use super::detect::Detection;
use crate::error::{Error, Result};

/// A light cell of a line grid: its four corners in cyclic image order.
struct Cell {
    corners: [Point2f; 4],
}

fn union_find_root(parent: &mut [usize], mut i: usize) -> usize {
    while parent[i] != i {
        parent[i] = parent[parent[i]];
        i = parent[i];
    }
    i
}

/// Light cells of a line grid with closing kernel `k` (px, larger than the line width).
fn find_cells(gray: &Mat, k: i32) -> Result<(Vec<Cell>, Mat)> {
    let mut g32 = Mat::default();
    gray.convert_to(&mut g32, cvcore::CV_32F, 1.0, 0.0)?;
    // Closing removes the thin dark lines and leaves the local light level: dividing by it undoes
    // uneven illumination.
    let kernel = imgproc::get_structuring_element_def(imgproc::MORPH_RECT, Size::new(k, k))?;
    let mut closed = Mat::default();
    imgproc::morphology_ex_def(&g32, &mut closed, imgproc::MORPH_CLOSE, &kernel)?;
    let mut smooth = Mat::default();
    // Only a light blur: the closing keeps the edge of the light plate where it is, and a wide blur
    // would shade the lines next to it.
    imgproc::gaussian_blur(
        &closed,
        &mut smooth,
        Size::new(0, 0),
        1.0,
        0.0,
        cvcore::BORDER_REPLICATE,
    )?;
    let mut norm = Mat::default();
    cvcore::divide2(&g32, &smooth, &mut norm, 1.0, -1)?;
    let mut mask = Mat::default();
    imgproc::threshold(&norm, &mut mask, 0.75, 255.0, imgproc::THRESH_BINARY)?;
    let mut mask8 = Mat::default();
    mask.convert_to(&mut mask8, cvcore::CV_8U, 1.0, 0.0)?;
    let mut contours = Vector::<Vector<Point>>::new();
    imgproc::find_contours_def(&mask8, &mut contours, imgproc::RETR_LIST, imgproc::CHAIN_APPROX_SIMPLE)?;
    let image_area = (gray.cols() * gray.rows()) as f64;
    let mut cells = Vec::new();
    for c in contours.iter() {
        let area = imgproc::contour_area_def(&c)?;
        if area < 12.0 || area > image_area / 20.0 {
            continue;
        }
        // A cell cut by the image's edge is a quadrilateral too, but not one of the grid's.
        let bb = imgproc::bounding_rect(&c)?;
        if bb.x <= 1 || bb.y <= 1 || bb.x + bb.width >= gray.cols() - 1 || bb.y + bb.height >= gray.rows() - 1 {
            continue;
        }
        let perimeter = imgproc::arc_length(&c, true)?;
        let mut approx = Vector::<Point>::new();
        imgproc::approx_poly_dp(&c, &mut approx, 0.06 * perimeter, true)?;
        if approx.len() != 4 || !imgproc::is_contour_convex(&approx)? {
            continue;
        }
        let quad_area = imgproc::contour_area_def(&approx)?;
        if area / quad_area < 0.8 {
            continue;
        }
        let p: Vec<Point2f> = approx.iter().map(|q| Point2f::new(q.x as f32, q.y as f32)).collect();
        cells.push(Cell {
            corners: [p[0], p[1], p[2], p[3]],
        });
    }
    // Keep cells of the common size (the grid), not stray light specks or the board margin.
    if cells.len() >= 4 {
        let mut areas: Vec<f64> = cells.iter().map(|c| quad_area(&c.corners)).collect();
        areas.sort_by(f64::total_cmp);
        let median = areas[areas.len() / 2];
        cells.retain(|c| {
            let a = quad_area(&c.corners);
            a > 0.25 * median && a < 4.0 * median
        });
    }
    Ok((cells, norm))
}

fn quad_area(c: &[Point2f; 4]) -> f64 {
    let mut a = 0.0;
    for i in 0..4 {
        let (p, q) = (c[i], c[(i + 1) % 4]);
        a += (p.x * q.y - q.x * p.y) as f64;
    }
    0.5 * a.abs()
}

fn winding(c: &[Point2f; 4]) -> f32 {
    let (a, b, d) = (c[0], c[1], c[2]);
    ((b.x - a.x) * (d.y - b.y) - (b.y - a.y) * (d.x - b.x)).signum()
}

/// Detects a line grid; see the module documentation.
pub(crate) fn detect_line_grid(gray: &Mat, board: &BoardSpec) -> Result<Detection> {
    let mut best: Option<Detection> = None;
    let mut last_err = String::from("no grid cells found");
    let base = (gray.cols().max(gray.rows()) / 200).max(2);
    for k in [2 * base + 1, 4 * base + 1, 8 * base + 1] {
        match detect_line_grid_with(gray, board, k) {
            Ok(d) => {
                if best.as_ref().map(|b| d.pixels.len() > b.pixels.len()).unwrap_or(true) {
                    best = Some(d);
                }
            }
            Err(e) => last_err = e.chain(),
        }
    }
    best.ok_or(Error::input(last_err))
}

/// The line grid's intersections in one image, with the closing kernel `k` of [`find_cells`]: the
/// light cells' corners clustered around the intersections, the grid's indices grown from cell to
/// cell, oriented along the image, and each intersection refined on the grid lines.
fn detect_line_grid_with(gray: &Mat, board: &BoardSpec, k: i32) -> Result<Detection> {
    let (cells, norm) = find_cells(gray, k)?;
    if cells.len() < 4 {
        return Err(Error::input(format!("only {} grid cells found", cells.len())));
    }
    let (cells, side) = oriented_cells(cells);
    let (pts, cluster) = cluster_corners(&cells);
    let label = grow_labels(&cells, &pts, &cluster)?;
    let mut items = labelled_points(&pts, &label, &cluster);
    orient_along_image(&mut items);
    let complete = index_from_zero(&mut items, board)?;
    items.sort_by_key(|i| (i.0 .1, i.0 .0));
    let refined = refine_intersections(&items, &GreyF32::new(&norm)?, board, side)?;
    let mut pixels = Vec::new();
    let mut ids = Vec::new();
    for (l, _) in &items {
        if let Some(r) = refined.get(l) {
            pixels.push(*r);
            ids.push(*l);
        }
    }
    if pixels.len() < 6 {
        return Err(Error::input(format!("only {} grid intersections found", pixels.len())));
    }
    Ok(Detection { pixels, ids, complete })
}

/// Every cell's quad in positive winding (in image coordinates, y down), and the median cell's
/// side (px). The seed's labels (see [`grow_labels`]) run (0,0), (1,0), (1,1), (0,1), also
/// positive in grid coordinates, so the grid is never mirrored: a board seen from the front keeps
/// its handedness in the image.
fn oriented_cells(cells: Vec<Cell>) -> (Vec<Cell>, f64) {
    let cells: Vec<Cell> = cells
        .into_iter()
        .map(|mut c| {
            if winding(&c.corners) < 0.0 {
                c.corners.reverse();
            }
            c
        })
        .collect();
    let mut sides: Vec<f64> = cells.iter().map(|c| quad_area(&c.corners).sqrt()).collect();
    sides.sort_by(f64::total_cmp);
    let side = sides[sides.len() / 2];
    (cells, side)
}

/// The cells' corners (four per cell, in order) and the cluster each belongs to: corners of
/// neighbouring cells surround the same intersection.
fn cluster_corners(cells: &[Cell]) -> (Vec<Point2f>, Vec<usize>) {
    let pts: Vec<Point2f> = cells.iter().flat_map(|c| c.corners).collect();
    // Corners of one cell are a side apart, those around one crossing about a line width: half the
    // smaller of the two cells' sides separates the two (perspective makes cells differ in size).
    let cell_side: Vec<f32> = cells.iter().map(|c| quad_area(&c.corners).sqrt() as f32).collect();
    let mut parent: Vec<usize> = (0..pts.len()).collect();
    for i in 0..pts.len() {
        for j in i + 1..pts.len() {
            if i / 4 == j / 4 {
                continue;
            }
            let r = 0.5 * cell_side[i / 4].min(cell_side[j / 4]);
            let (dx, dy) = (pts[i].x - pts[j].x, pts[i].y - pts[j].y);
            if dx * dx + dy * dy < r * r {
                let (a, b) = (union_find_root(&mut parent, i), union_find_root(&mut parent, j));
                if a != b {
                    parent[a] = b;
                }
            }
        }
    }
    let cluster: Vec<usize> = (0..pts.len()).map(|i| union_find_root(&mut parent, i)).collect();
    (pts, cluster)
}

/// Grid labels for the corner clusters, grown from the cell nearest the centre of all cells
/// across shared edges. A corner cluster may hold at most one corner of each cell (else the cells
/// are too small); an error where too many cells conflict.
fn grow_labels(cells: &[Cell], pts: &[Point2f], cluster: &[usize]) -> Result<HashMap<usize, (i32, i32)>> {
    let n = cells.len();
    let centre = pts.iter().fold((0.0f32, 0.0f32), |a, p| (a.0 + p.x, a.1 + p.y));
    let centre = (centre.0 / pts.len() as f32, centre.1 / pts.len() as f32);
    let seed = (0..n)
        .min_by(|&a, &b| {
            let d = |i: usize| {
                let c = cells[i].corners;
                let (x, y) = ((c[0].x + c[2].x) / 2.0, (c[0].y + c[2].y) / 2.0);
                (x - centre.0).powi(2) + (y - centre.1).powi(2)
            };
            d(a).total_cmp(&d(b))
        })
        .ok_or_else(|| Error::input("no grid cells found"))?;
    let mut label: HashMap<usize, (i32, i32)> = HashMap::new();
    let seed_labels = [(0, 0), (1, 0), (1, 1), (0, 1)];
    for (q, l) in seed_labels.iter().enumerate() {
        label.insert(cluster[seed * 4 + q], *l);
    }
    // Winding of the seed in grid coordinates: every cell has the same.
    let s = 1;
    let mut done = vec![false; n];
    done[seed] = true;
    let mut conflicts = 0;
    loop {
        let mut progressed = false;
        for c in 0..n {
            if done[c] {
                continue;
            }
            let ids: Vec<usize> = (0..4).map(|q| cluster[c * 4 + q]).collect();
            // Find two consecutive corners that carry labels one step apart.
            let mut fixed = None;
            for q in 0..4 {
                if let (Some(&a), Some(&b)) = (label.get(&ids[q]), label.get(&ids[(q + 1) % 4])) {
                    if (a.0 - b.0).abs() + (a.1 - b.1).abs() == 1 {
                        fixed = Some((q, a, b));
                        break;
                    }
                }
            }
            let Some((q, a, b)) = fixed else { continue };
            let e = (b.0 - a.0, b.1 - a.1);
            let perp = (-s * e.1, s * e.0);
            let want = [a, b, (b.0 + perp.0, b.1 + perp.1), (a.0 + perp.0, a.1 + perp.1)];
            // A cell whose corners already carry other labels (a quad found wrongly, or two
            // intersections merged) is left out rather than spoiling the grid.
            let fits = want
                .iter()
                .enumerate()
                .all(|(m, w)| label.get(&ids[(q + m) % 4]).map(|l| l == w).unwrap_or(true));
            if fits {
                for (m, w) in want.iter().enumerate() {
                    label.entry(ids[(q + m) % 4]).or_insert(*w);
                }
            } else {
                conflicts += 1;
            }
            done[c] = true;
            progressed = true;
        }
        if !progressed {
            break;
        }
    }
    if conflicts * 10 > n {
        return Err(Error::input(format!(
            "the grid's cells do not fit together ({conflicts} of {n} cells conflict)"
        )));
    }
    Ok(label)
}

/// The mean position of the corners that carry each label (the corners of one intersection can
/// fall into two clusters when small cells give imprecise quads).
fn labelled_points(
    pts: &[Point2f],
    label: &HashMap<usize, (i32, i32)>,
    cluster: &[usize],
) -> Vec<((i32, i32), Point2f)> {
    let mut sum: HashMap<(i32, i32), (f32, f32, u32)> = HashMap::new();
    for (i, p) in pts.iter().enumerate() {
        if let Some(&l) = label.get(&cluster[i]) {
            let e = sum.entry(l).or_insert((0.0, 0.0, 0));
            e.0 += p.x;
            e.1 += p.y;
            e.2 += 1;
        }
    }
    sum.into_iter()
        .map(|(l, (x, y, c))| (l, Point2f::new(x / c as f32, y / c as f32)))
        .collect()
}

/// The labels rotated (a multiple of 90 deg, never a mirror) so that the grid's +x runs along the
/// image's +x, and the grid's +y along the image's +y.
fn orient_along_image(items: &mut [((i32, i32), Point2f)]) {
    let dir = |items: &[((i32, i32), Point2f)], axis: (i32, i32)| -> (f32, f32) {
        let map: HashMap<(i32, i32), Point2f> = items.iter().cloned().collect();
        let mut acc = (0.0, 0.0);
        for (l, p) in items {
            if let Some(q) = map.get(&(l.0 + axis.0, l.1 + axis.1)) {
                acc.0 += q.x - p.x;
                acc.1 += q.y - p.y;
            }
        }
        acc
    };
    let rot = |l: (i32, i32), r: i32| match r {
        0 => l,
        1 => (-l.1, l.0),
        2 => (-l.0, -l.1),
        _ => (l.1, -l.0),
    };
    let best_r = (0..4)
        .max_by(|&a, &b| {
            let score = |r: i32| {
                let rotated: Vec<_> = items.iter().map(|(l, p)| (rot(*l, r), *p)).collect();
                let dx = dir(&rotated, (1, 0));
                let dy = dir(&rotated, (0, 1));
                dx.0 + dy.1
            };
            score(a).total_cmp(&score(b))
        })
        .unwrap_or(0);
    for it in items.iter_mut() {
        it.0 = rot(it.0, best_r);
    }
}

/// The labels shifted to start at (0, 0); an error where the grid found is larger than the
/// board. True where it spans the whole board (its indices are then absolute).
fn index_from_zero(items: &mut [((i32, i32), Point2f)], board: &BoardSpec) -> Result<bool> {
    let (Some(min_i), Some(min_j)) = (items.iter().map(|i| i.0 .0).min(), items.iter().map(|i| i.0 .1).min()) else {
        return Err(Error::input("no grid intersections found"));
    };
    for it in items.iter_mut() {
        it.0 = (it.0 .0 - min_i, it.0 .1 - min_j);
    }
    let (nx, nz) = board.corner_grid();
    let span_i = items.iter().map(|i| i.0 .0).max().unwrap_or(0) + 1;
    let span_j = items.iter().map(|i| i.0 .1).max().unwrap_or(0) + 1;
    if span_i > nx as i32 || span_j > nz as i32 {
        return Err(Error::input(format!(
            "found a grid of {span_i} x {span_j} intersections, larger than the board's {nx} x {nz}"
        )));
    }
    Ok(span_i == nx as i32 && span_j == nz as i32)
}

/// Sub-pixel refinement: the centre lines of both grid lines fitted near each intersection. A
/// second pass adds the neighbouring intersections of the first pass as points of the same lines,
/// which anchors the lines that exist on one side only (at the board's border). An intersection
/// that moves by more than 0.3 of a cell's side (`side`, px) is dropped.
fn refine_intersections(
    items: &[((i32, i32), Point2f)],
    img: &GreyF32,
    board: &BoardSpec,
    side: f64,
) -> Result<HashMap<(i32, i32), Point2f>> {
    let width = (board.line_width_m / board.cell_m) as f32;
    let mut pos: HashMap<(i32, i32), Point2f> = items.iter().cloned().collect();
    let mut refined: HashMap<(i32, i32), Point2f> = HashMap::new();
    for pass in 0..2 {
        let mut next = HashMap::new();
        for (l, p0) in items {
            let p = *pos.get(l).unwrap_or(p0);
            let axis = |d: (i32, i32)| -> Option<(f32, f32)> {
                let fwd = pos.get(&(l.0 + d.0, l.1 + d.1));
                let back = pos.get(&(l.0 - d.0, l.1 - d.1));
                let v = match (fwd, back) {
                    (Some(f), Some(b)) => ((f.x - b.x) / 2.0, (f.y - b.y) / 2.0),
                    (Some(f), None) => (f.x - p.x, f.y - p.y),
                    (None, Some(b)) => (p.x - b.x, p.y - b.y),
                    (None, None) => return None,
                };
                Some(v)
            };
            let (Some(ax), Some(az)) = (axis((1, 0)), axis((0, 1))) else {
                continue;
            };
            let anchors = |d: (i32, i32)| -> Vec<Point2f> {
                if pass == 0 {
                    return vec![];
                }
                [(d.0, d.1), (-d.0, -d.1)]
                    .iter()
                    .filter_map(|e| refined.get(&(l.0 + e.0, l.1 + e.1)).copied())
                    .collect()
            };
            if let Some(r) = refine_crossing(img, p, ax, az, width, &anchors((1, 0)), &anchors((0, 1))) {
                if (r.x - p0.x).hypot(r.y - p0.y) < 0.3 * side as f32 {
                    next.insert(*l, r);
                }
            }
        }
        refined = next;
        for (l, r) in &refined {
            pos.insert(*l, *r);
        }
    }
    Ok(refined)
}

/// A single-channel f32 image with bilinear sampling.
struct GreyF32 {
    w: usize,
    h: usize,
    data: Vec<f32>,
}

impl GreyF32 {
    fn new(m: &Mat) -> Result<Self> {
        let data = m.data_typed::<f32>()?.to_vec();
        Ok(GreyF32 {
            w: m.cols() as usize,
            h: m.rows() as usize,
            data,
        })
    }
    fn at(&self, x: f32, y: f32) -> Option<f32> {
        if !(x >= 0.0 && y >= 0.0 && x < (self.w - 1) as f32 && y < (self.h - 1) as f32) {
            return None;
        }
        let (x0, y0) = (x.floor() as usize, y.floor() as usize);
        let (fx, fy) = (x - x0 as f32, y - y0 as f32);
        let i = y0 * self.w + x0;
        let d = &self.data;
        Some(
            d[i] * (1.0 - fx) * (1.0 - fy)
                + d[i + 1] * fx * (1.0 - fy)
                + d[i + self.w] * (1.0 - fx) * fy
                + d[i + self.w + 1] * fx * fy,
        )
    }
}

/// Offset along `n` of the centre of a dark line crossing the point `q`, searched within +-`h` px:
/// the centroid of the part of the profile darker than 15 % of its depth, re-centred twice. None where
/// no clear line is there (too shallow, or its darkest point at the window's edge).
fn line_centre(img: &GreyF32, q: (f32, f32), n: (f32, f32), h: f32) -> Option<f32> {
    const STEP: f32 = 0.2;
    let mut c = 0.0f32;
    let steps = (2.0 * h / STEP).ceil() as usize;
    let mut prof = vec![0.0f32; steps + 1];
    for _ in 0..3 {
        for (k, v) in prof.iter_mut().enumerate() {
            let t = c - h + k as f32 * STEP;
            *v = img.at(q.0 + t * n.0, q.1 + t * n.1)?;
        }
        let (kmin, vmin) = prof
            .iter()
            .enumerate()
            .fold((0, f32::INFINITY), |a, (k, &v)| if v < a.1 { (k, v) } else { a });
        if vmin > 0.8 || kmin == 0 || kmin == steps {
            return None;
        }
        let base = prof[0].max(prof[steps]).max(0.9);
        // Weights from 15 % of the line's depth down: thin lines (a pixel or two) sampled at a
        // threshold of half their depth lock onto the pixel grid (0.08 px on 11 px cells).
        let mid = base - 0.15 * (base - vmin);
        // Only the connected dark run around the minimum counts.
        let (mut lo, mut hi) = (kmin, kmin);
        while lo > 0 && prof[lo - 1] < mid {
            lo -= 1;
        }
        while hi < steps && prof[hi + 1] < mid {
            hi += 1;
        }
        if lo == 0 || hi == steps {
            return None;
        }
        let (mut sw, mut st) = (0.0f32, 0.0f32);
        for (k, &v) in prof.iter().enumerate().take(hi + 1).skip(lo) {
            let d = mid - v;
            sw += d;
            st += d * (c - h + k as f32 * STEP);
        }
        c = st / sw;
    }
    Some(c)
}

/// Least-squares line c = a + b s through (s, c) points: (a, b).
fn fit_line(pts: &[(f32, f32)]) -> Option<(f32, f32)> {
    let m = pts.len() as f32;
    let (ss, cs) = (
        pts.iter().map(|q| q.0).sum::<f32>() / m,
        pts.iter().map(|q| q.1).sum::<f32>() / m,
    );
    let var = pts.iter().map(|q| (q.0 - ss).powi(2)).sum::<f32>();
    let b = if var > 0.0 {
        pts.iter().map(|q| (q.0 - ss) * (q.1 - cs)).sum::<f32>() / var
    } else {
        0.0
    };
    Some((cs - b * ss, b))
}

/// Least-squares parabola c = a + b s + q s^2 through (s, c) points: its value and slope at s = 0.
fn fit_parabola(pts: &[(f32, f32)]) -> Option<(f32, f32)> {
    let a = nalgebra::DMatrix::from_fn(pts.len(), 3, |r, c| (pts[r].0 as f64).powi(c as i32));
    let y = nalgebra::DVector::from_iterator(pts.len(), pts.iter().map(|q| q.1 as f64));
    let x = a.svd(true, true).solve(&y, 1e-12).ok()?;
    Some((x[0] as f32, x[1] as f32))
}

/// One grid line near a crossing `p`, in the frame of its approximate direction: the points
/// `p + s along + (offset + slope s) normal`.
struct LineFit {
    along: (f32, f32),
    normal: (f32, f32),
    offset: f32,
    slope: f32,
}

/// Intersection of the two grid lines through the approximate crossing `p`, whose neighbours lie
/// at `p + ax` and `p + az`, for lines `width` cells wide: each line's centre is found on profiles
/// across it on either side of the crossing (clear of the other line), fitted by a straight line,
/// and the two lines intersected.
fn refine_crossing(
    img: &GreyF32,
    p: Point2f,
    ax: (f32, f32),
    az: (f32, f32),
    width: f32,
    anchors_x: &[Point2f],
    anchors_z: &[Point2f],
) -> Option<Point2f> {
    let s_min = (0.5 * width + 0.15).clamp(0.2, 0.42);
    let fit = |u: (f32, f32), across: (f32, f32), anchors: &[Point2f]| -> Option<LineFit> {
        let len = u.0.hypot(u.1);
        let uu = (u.0 / len, u.1 / len);
        let n = (-uu.1, uu.0);
        // Wide enough for the line and its blur, short of the next parallel line: that one lies a
        // step of the other axis away (much less than `len` on a foreshortened board).
        let gap = (across.0 * n.0 + across.1 * n.1).abs();
        let h = (0.5 * width * gap + 2.5).max(0.25 * gap).min((0.9 - width) * 0.5 * gap);
        let mut pts = Vec::new();
        let fs: Vec<f32> = (0..4).map(|i| s_min + (0.46 - s_min) * i as f32 / 3.0).collect();
        for f in fs.iter().map(|f| -f).chain(fs.iter().copied()) {
            let s = f * len;
            if let Some(c) = line_centre(img, (p.x + s * uu.0, p.y + s * uu.1), n, h) {
                pts.push((s, c));
            }
        }
        if pts.len() < 3 {
            return None;
        }
        // Known points of the same line (refined neighbours), counted as several profiles each.
        for q in anchors {
            let (dx, dy) = (q.x - p.x, q.y - p.y);
            for _ in 0..3 {
                pts.push((dx * uu.0 + dy * uu.1, dx * n.0 + dy * n.1));
            }
        }
        // Least squares c = a + b s (+ q s^2). Lens distortion bends the image of a line: a straight
        // fit through points on both sides of the crossing would cut the bow's chord, off the
        // crossing by about q <s^2> (0.02 px on the test campaigns, the same sign over a whole
        // view, which the distortion fit then absorbs). Where the points reach well out on both
        // sides the parabola is fitted; else (a line that ends at the board's border) the line.
        let reach = 0.3 * len;
        let both = pts.iter().any(|q| q.0 < -reach) && pts.iter().any(|q| q.0 > reach);
        let (offset, slope) = if both { fit_parabola(&pts)? } else { fit_line(&pts)? };
        Some(LineFit {
            along: uu,
            normal: n,
            offset,
            slope,
        })
    };
    let LineFit {
        along: u1,
        normal: n1,
        offset: a1,
        slope: b1,
    } = fit(ax, az, anchors_x)?;
    let LineFit {
        along: u2,
        normal: n2,
        offset: a2,
        slope: b2,
    } = fit(az, ax, anchors_z)?;
    // p + s (u1 + b1 n1) + a1 n1 = p + t (u2 + b2 n2) + a2 n2
    let d1 = (u1.0 + b1 * n1.0, u1.1 + b1 * n1.1);
    let d2 = (u2.0 + b2 * n2.0, u2.1 + b2 * n2.1);
    let rhs = (a2 * n2.0 - a1 * n1.0, a2 * n2.1 - a1 * n1.1);
    let det = d1.0 * (-d2.1) - (-d2.0) * d1.1;
    if det.abs() < 1e-6 {
        return None;
    }
    let s = (rhs.0 * (-d2.1) - (-d2.0) * rhs.1) / det;
    Some(Point2f::new(p.x + s * d1.0 + a1 * n1.0, p.y + s * d1.1 + a1 * n1.1))
}
