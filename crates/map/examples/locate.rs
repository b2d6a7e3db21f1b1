//! Print the road coordinates of map points: `locate MAP.xodr X Y [X Y]…`.

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let Some(path) = args.first() else {
        eprintln!("usage: locate MAP.xodr X Y [X Y]…");
        std::process::exit(2);
    };
    let net = match tscx_map::load(std::path::Path::new(path)) {
        Ok(n) => n,
        Err(e) => {
            eprintln!("{e}");
            std::process::exit(1);
        }
    };
    println!(
        "{} roads, {:.1} km of reference line",
        net.road_count(),
        net.length / 1000.0
    );
    for xy in args[1..].chunks(2) {
        let (Ok(x), Ok(y)) = (
            xy[0].parse::<f64>(),
            xy.get(1).map_or(Ok(f64::NAN), |s| s.parse()),
        ) else {
            eprintln!("not a point: {xy:?}");
            continue;
        };
        match net.locate(x, y) {
            Some(p) => println!(
                "({x}, {y}): road {} lane {} s {:.3} t {:.3}; chain {} s {:.3} t {:.3}",
                net.road(p.road).id,
                p.lane,
                p.s,
                p.t,
                p.chain,
                p.chain_s,
                p.chain_t
            ),
            None => println!("({x}, {y}): on no road"),
        }
    }
}
