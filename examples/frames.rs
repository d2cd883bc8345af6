//! Writes chosen frames of a video as PNG images (what a track's bad stretch looks like).
//! `cargo run --example frames -- VIDEO OUT_PREFIX FRAME...`; with `CROP=x,y,w,h` in the
//! environment, that rectangle of each, enlarged four times; with `ROW=y,x0,x1`, also prints the
//! grey levels of that stretch of row y.

use opencv::core::Vector;
use opencv::core::{Rect, Size};
use opencv::prelude::*;
use opencv::{imgcodecs, imgproc, videoio};

fn main() -> opencv::Result<()> {
    let args: Vec<String> = std::env::args().collect();
    let mut cap = videoio::VideoCapture::from_file(&args[1], videoio::CAP_FFMPEG)?;
    let wanted: Vec<usize> = args[3..].iter().map(|a| a.parse().expect("frame numbers")).collect();
    let mut frame = Mat::default();
    let mut i = 0usize;
    while cap.read(&mut frame)? && i <= *wanted.iter().max().unwrap_or(&0) {
        if wanted.contains(&i) {
            if let Ok(r) = std::env::var("ROW") {
                let v: Vec<i32> = r.split(',').map(|x| x.parse().expect("ROW=y,x0,x1")).collect();
                let mut g = Mat::default();
                imgproc::cvt_color_def(&frame, &mut g, imgproc::COLOR_BGR2GRAY)?;
                let vals: Vec<u8> = (v[1]..v[2]).map(|x| *g.at_2d::<u8>(v[0], x).unwrap()).collect();
                println!("frame {i} row {}: {vals:?}", v[0]);
            }
            let mut out = frame.clone();
            if let Ok(c) = std::env::var("CROP") {
                let v: Vec<i32> = c.split(',').map(|x| x.parse().expect("CROP=x,y,w,h")).collect();
                let roi = Mat::roi(&frame, Rect::new(v[0], v[1], v[2], v[3]))?.try_clone()?;
                imgproc::resize(
                    &roi,
                    &mut out,
                    Size::new(4 * v[2], 4 * v[3]),
                    0.0,
                    0.0,
                    imgproc::INTER_NEAREST,
                )?;
            }
            imgcodecs::imwrite(format!("{}{i:04}.png", args[2]).as_str(), &out, &Vector::new())?;
        }
        i += 1;
    }
    Ok(())
}
