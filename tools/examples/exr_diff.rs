//! Numerical comparison of two folders of renders (as `tools/render-all.sh`
//! writes them): per file present in both, the largest absolute difference
//! of a channel and how many pixels differ, for restructures that are meant
//! to move results by rounding only.
//!
//!   cargo run --release -p deferlight-cli --example exr_diff -- BEFORE_DIR AFTER_DIR
use std::path::Path;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let (Some(a), Some(b)) = (args.get(1), args.get(2)) else {
        eprintln!("usage: exr_diff BEFORE_DIR AFTER_DIR");
        std::process::exit(2);
    };
    let mut names: Vec<_> = std::fs::read_dir(a)
        .unwrap_or_else(|e| panic!("{a}: {e}"))
        .filter_map(|e| e.ok().map(|e| e.file_name()))
        .collect();
    names.sort();
    let mut worst = (0.0f32, String::new());
    for name in names {
        let (pa, pb) = (Path::new(a).join(&name), Path::new(b).join(&name));
        let (Ok(ia), Ok(ib)) = (image::open(&pa), image::open(&pb)) else {
            continue;
        };
        let (ia, ib) = (ia.to_rgba32f(), ib.to_rgba32f());
        if ia.dimensions() != ib.dimensions() {
            println!("{}: sizes differ", name.to_string_lossy());
            continue;
        }
        let mut max = 0.0f32;
        let mut differ = 0usize;
        for (x, y) in ia.pixels().zip(ib.pixels()) {
            let d = (0..4).map(|c| (x[c] - y[c]).abs()).fold(0.0f32, f32::max);
            max = max.max(d);
            differ += (d > 0.0) as usize;
        }
        println!(
            "{:70} max abs {max:.3e}, {differ} pixels differ",
            name.to_string_lossy()
        );
        if max > worst.0 {
            worst = (max, name.to_string_lossy().into_owned());
        }
    }
    println!("largest: {:.3e} in {}", worst.0, worst.1);
}
