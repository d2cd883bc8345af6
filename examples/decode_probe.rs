use opencv::prelude::*;
use opencv::{core, imgproc, videoio};
fn main() {
    let path = std::env::args().nth(1).unwrap();
    for mode in 0..4 {
        let mut cap = videoio::VideoCapture::from_file(&path, videoio::CAP_FFMPEG).unwrap();
        if mode == 3 { cap.set(videoio::CAP_PROP_CONVERT_RGB, 0.0).unwrap(); }
        let t = std::time::Instant::now();
        let mut f = Mat::default();
        let mut g = Mat::default();
        let mut n = 0;
        while cap.read(&mut f).unwrap() {
            match mode {
                1 => imgproc::cvt_color_def(&f, &mut g, imgproc::COLOR_BGR2GRAY).unwrap(),
                2 => core::extract_channel(&f, &mut g, 1).unwrap(),
                _ => {}
            }
            n += 1;
        }
        println!("mode {mode}: {n} frames {:.1} fps channels {}", n as f64 / t.elapsed().as_secs_f64(), f.channels());
    }
}
