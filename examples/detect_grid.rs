//! Runs the board detector on images of a synthetic campaign and compares with the truth:
//! `cargo run --example detect_grid -- CAMPAIGN_DIR IMAGE_NAMES...`
use glidelab::table::{column_f64, column_str, read_frame};
fn main() {
    let args: Vec<String> = std::env::args().collect();
    let dir = std::path::Path::new(&args[1]);
    let board = glidelab::calib::load_board(&dir.join("calib/board.toml")).unwrap();
    let truth = read_frame(&dir.join("truth/calib_corners.csv")).unwrap();
    let names = column_str(&truth, "image").unwrap();
    let (u, v) = (column_f64(&truth, "u_px").unwrap(), column_f64(&truth, "v_px").unwrap());
    let nx = board.corner_grid().0 as i32;
    for name in &args[2..] {
        let img = opencv::imgcodecs::imread(dir.join("calib").join(name).to_str().unwrap(), opencv::imgcodecs::IMREAD_GRAYSCALE).unwrap();
        let rows: Vec<usize> = (0..names.len()).filter(|&i| names[i].as_deref() == Some(name.as_str())).collect();
        match glidelab::calib::detect(&img, &board, glidelab::calib::ChessMethod::Classic) {
            Ok(d) => {
                let mut errs: Vec<(f64, (i32, i32))> = Vec::new();
                let mut sq = 0.0;
                let mut mean = (0.0, 0.0);
                for (p, &(i, j)) in d.pixels.iter().zip(&d.ids) {
                    let r = rows[(j * nx + i) as usize];
                    let (ex, ey) = (p.x as f64 - u[r].unwrap(), p.y as f64 - v[r].unwrap());
                    sq += ex * ex + ey * ey;
                    errs.push(((ex * ex + ey * ey).sqrt(), (i, j)));
                    mean.0 += ex;
                    mean.1 += ey;
                }
                let n = d.pixels.len() as f64;
                let nz = board.corner_grid().1 as i32;
                let inner: Vec<f64> = errs.iter().filter(|e| e.1 .0 > 0 && e.1 .1 > 0 && e.1 .0 < nx - 1 && e.1 .1 < nz - 1).map(|e| e.0).collect();
                println!("  interior RMS {:.3} px over {}", (inner.iter().map(|x| x * x).sum::<f64>() / inner.len() as f64).sqrt(), inner.len());
                let mut edge = [(0.0, 0.0, 0); 4];
                for (p, &(i, j)) in d.pixels.iter().zip(&d.ids) {
                    let r = rows[(j * nx + i) as usize];
                    let (ex, ey) = (p.x as f64 - u[r].unwrap(), p.y as f64 - v[r].unwrap());
                    for (k, on) in [j == 0, j == nz - 1, i == 0, i == nx - 1].iter().enumerate() {
                        if *on { edge[k].0 += ex; edge[k].1 += ey; edge[k].2 += 1; }
                    }
                }
                if std::env::var_os("TOPROW").is_some() {
                    for (p, &(i, j)) in d.pixels.iter().zip(&d.ids) {
                        if j == 0 || i == 0 { let r = rows[(j * nx + i) as usize]; println!("    ({i},{j}) err ({:.3}, {:.3})", p.x as f64 - u[r].unwrap(), p.y as f64 - v[r].unwrap()); }
                    }
                }
                println!("  edge bias top/bottom/left/right: {:?}", edge.iter().map(|e| ((e.0 / e.2 as f64 * 1000.0).round() / 1000.0, (e.1 / e.2 as f64 * 1000.0).round() / 1000.0)).collect::<Vec<_>>());
                errs.sort_by(|a, b| b.0.total_cmp(&a.0));
                if std::env::var_os("WORST").is_some() { println!("worst: {:?}", &errs[..8.min(errs.len())]); }
                let note = if d.complete { "" } else { " (partial: indices relative)" };
                println!("{name}: {} points, complete {}, RMS {:.3} px, mean ({:.3}, {:.3}){note}", d.pixels.len(), d.complete, (sq / n).sqrt(), mean.0 / n, mean.1 / n);
            }
            Err(e) => println!("{name}: {e}"),
        }
    }
}
