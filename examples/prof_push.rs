fn main() {
    let pings = sonarwall::perf::scan_pings(200, 500);
    let mut e = sonarwall::engine::Engine::new(Default::default()).unwrap();
    sonarwall::perf::feed(&mut e, &pings);
    let t = std::time::Instant::now();
    for _ in 0..200 {
        for (p, h) in pings.iter() {
            let _ = e.push(&sonarwall::perf::ping_in(p, *h));
        }
    }
    eprintln!("{:?}", t.elapsed() / 40000);
}
