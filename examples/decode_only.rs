//! Decodes every frame of a video and does nothing else: the floor under `glidelab track`'s time,
//! as a whole process with the same OpenCV (benches/track_vs_decode.sh).
//! `cargo run --example decode_only VIDEO`
fn main() {
    let path = std::env::args().nth(1).expect("usage: decode_only VIDEO");
    match glidelab::track::decode_only(path.as_ref()) {
        Ok(n) => println!("{n} frames decoded from {path}"),
        Err(e) => {
            eprintln!("decode_only: {e}");
            std::process::exit(1);
        }
    }
}
