//! Decodes every frame of a video and does nothing else: the floors under `glidelab track`'s time,
//! as whole processes (benches/track_vs_decode.sh). By default through OpenCV's `VideoCapture`, to
//! BGR, as an OpenCV-based tracker reads video; with `--grey` through glidelab's own reader, to
//! grey, as `glidelab track` reads it.
//! `cargo run --example decode_only [--grey] VIDEO`
fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let grey = args.iter().any(|a| a == "--grey");
    let Some(path) = args.iter().find(|a| *a != "--grey") else {
        eprintln!("usage: decode_only [--grey] VIDEO");
        std::process::exit(2);
    };
    let decoded = if grey {
        glidelab::track::decode_grey_only(path.as_ref())
    } else {
        glidelab::track::decode_only(path.as_ref())
    };
    match decoded {
        Ok(n) => println!("{n} frames decoded from {path}"),
        Err(e) => {
            eprintln!("decode_only: {e}");
            std::process::exit(1);
        }
    }
}
