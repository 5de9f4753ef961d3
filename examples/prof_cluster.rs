fn main() {
    let slots: usize = std::env::args()
        .nth(1)
        .and_then(|s| s.parse().ok())
        .unwrap_or(6400);
    let pings = sonarwall::perf::scan_pings(slots, 500);
    let mut e = sonarwall::engine::Engine::new(Default::default()).unwrap();
    sonarwall::perf::feed(&mut e, &pings);
    let reps = 20000 / slots.max(1) * 10;
    let t = std::time::Instant::now();
    for _ in 0..reps {
        e.reprocess();
    }
    let s = e.snapshot();
    eprintln!(
        "{:?} fits {} accepted {} clusters {} walls {}",
        t.elapsed() / reps as u32,
        s.fits.len(),
        s.accepted_fits(),
        s.clusters.len(),
        s.walls.len()
    );
    for w in &s.walls {
        eprintln!(
            "  {:.3} {:.2} {} rms {:.3}",
            w.line.rho_m, w.line.alpha_deg, w.points, w.rms_m
        );
    }
    let t = std::time::Instant::now();
    for (p, h) in pings.iter().take(100) {
        let _ = e.push(&sonarwall::perf::ping_in(p, *h));
    }
    eprintln!(
        "push {:?} timings {:?}",
        t.elapsed() / 100,
        e.snapshot().timings
    );
}
