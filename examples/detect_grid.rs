//! Runs the board detector on the images of a synthetic campaign and compares with the truth
//! (truth/calib_corners.csv):
//! `cargo run --example detect_grid -- CAMPAIGN_DIR [IMAGE_NAMES...] [--csv ERRORS.csv]`
//! Without image names every image in calib/ is measured. Indices of a line grid found only in
//! part are relative: they are matched to the board by the offset that fits best.
use glidelab::table::{column_f64, column_str, read_frame};
use std::io::Write;

fn main() {
    let mut args: Vec<String> = std::env::args().skip(1).collect();
    let csv = args.iter().position(|a| a == "--csv").map(|k| {
        let p = args[k + 1].clone();
        args.drain(k..k + 2);
        std::fs::File::create(p).unwrap()
    });
    let dir = std::path::PathBuf::from(&args[0]);
    let board = glidelab::calib::load_board(&dir.join("calib/board.toml")).unwrap();
    let truth = read_frame(&dir.join("truth/calib_corners.csv")).unwrap();
    let names = column_str(&truth, "image").unwrap();
    let (u, v) = (column_f64(&truth, "u_px").unwrap(), column_f64(&truth, "v_px").unwrap());
    let (nx, nz) = (board.corner_grid().0 as i32, board.corner_grid().1 as i32);
    let mut images: Vec<String> = args[1..].to_vec();
    if images.is_empty() {
        images = std::fs::read_dir(dir.join("calib"))
            .unwrap()
            .filter_map(|e| e.ok()?.file_name().into_string().ok())
            .filter(|n| n.ends_with(".png"))
            .collect();
        images.sort();
    }
    let mut out = csv.map(|mut f| {
        writeln!(f, "image,i,j,u,v,du,dv").unwrap();
        f
    });
    let rms = |x: &[f64]| (x.iter().map(|e| e * e).sum::<f64>() / x.len().max(1) as f64).sqrt();
    for name in &images {
        let img = opencv::imgcodecs::imread(
            dir.join("calib").join(name).to_str().unwrap(),
            opencv::imgcodecs::IMREAD_GRAYSCALE,
        )
        .unwrap();
        let rows: Vec<usize> = (0..names.len())
            .filter(|&i| names[i].as_deref() == Some(name.as_str()))
            .collect();
        let d = match glidelab::calib::detect(&img, &board, glidelab::calib::ChessMethod::Classic) {
            Ok(d) => d,
            Err(e) => {
                println!("{name}: {e}");
                continue;
            }
        };
        let err = |(oi, oj): (i32, i32), i: i32, j: i32, p: &opencv::core::Point2f| -> Option<(f64, f64)> {
            let (a, b) = (i + oi, j + oj);
            if a < 0 || b < 0 || a >= nx || b >= nz {
                return None;
            }
            let r = rows[(b * nx + a) as usize];
            Some((p.x as f64 - u[r].unwrap(), p.y as f64 - v[r].unwrap()))
        };
        let total = |o: (i32, i32)| -> f64 {
            d.pixels
                .iter()
                .zip(&d.ids)
                .map(|(p, &(i, j))| err(o, i, j, p).map(|e| e.0.hypot(e.1)).unwrap_or(f64::INFINITY))
                .sum()
        };
        let offset = if d.complete {
            (0, 0)
        } else {
            (-nx..=nx)
                .flat_map(|a| (-nz..=nz).map(move |b| (a, b)))
                .min_by(|&a, &b| total(a).total_cmp(&total(b)))
                .unwrap()
        };
        let (mut all, mut inner, mut mean) = (Vec::new(), Vec::new(), (0.0, 0.0));
        for (p, &(i, j)) in d.pixels.iter().zip(&d.ids) {
            let Some((du, dv)) = err(offset, i, j, p) else { continue };
            let (a, b) = (i + offset.0, j + offset.1);
            all.push(du.hypot(dv));
            if a > 0 && b > 0 && a < nx - 1 && b < nz - 1 {
                inner.push(du.hypot(dv));
            }
            mean = (mean.0 + du, mean.1 + dv);
            if let Some(f) = out.as_mut() {
                writeln!(f, "{name},{a},{b},{},{},{du},{dv}", p.x, p.y).unwrap();
            }
        }
        let n = all.len() as f64;
        let note = if d.complete {
            ""
        } else {
            " (partial: indices matched by offset)"
        };
        println!(
            "{name}: {} points, RMS {:.3} px ({:.3} px inside the border), mean ({:.3}, {:.3}){note}",
            all.len(),
            rms(&all),
            rms(&inner),
            mean.0 / n,
            mean.1 / n
        );
    }
}
