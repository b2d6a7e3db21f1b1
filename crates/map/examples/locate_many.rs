//! Locate N points along a map's first road, for counting instructions:
//! `locate_many MAP.xodr N`.
fn main() {
    let args: Vec<String> = std::env::args().collect();
    let net = tscx_map::load(std::path::Path::new(&args[1])).expect("map");
    let n: usize = args[2].parse().expect("N");
    let len = net.road(0).length;
    let pts: Vec<(f64, f64)> = (0..1000)
        .map(|k| {
            net.to_map(
                0,
                len * (k as f64 + 0.5) / 1000.0,
                -1.6 - (k % 7) as f64 * 0.5,
            )
        })
        .collect();
    let mut acc = 0.0;
    for i in 0..n {
        let (x, y) = pts[i % 1000];
        if let Some(p) = net.locate(x, y) {
            acc += p.s;
        }
    }
    println!("{acc}");
}
